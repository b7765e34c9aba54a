//! The store as an operator meets its failures, through the real binary: a second server on the
//! same directory, a truncated or corrupted file, a damaged row or snapshot, a full disk, a
//! read-only file system; and the session limit under concurrent creates. Each case asserts how
//! many sessions and inputs are kept.

mod common;

use std::path::{Path, PathBuf};

use common::{Binary, TestServer};
use nullspace::server::Config;
use nullspace::server::sessions::Limits;
use serde_json::{Value, json};

const PAGE: u64 = 4096;

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("nullspace-store-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

fn path_arg(dir: &Path) -> &str {
    dir.to_str().expect("utf-8 path")
}

fn obstacle(id: &str, i: usize, primitives: usize) -> Value {
    let shapes: Vec<Value> = (0..primitives)
        .map(|k| {
            json!({"shape": {"type": "sphere", "radius": 0.1},
                   "offset": {"position": [0.01 * k as f64, 0.0, 0.0]}})
        })
        .collect();
    json!({"id": id, "primitives": shapes,
           "pose": {"position": [3.0 + i as f64, 3.0, 3.0]}, "motion": {"type": "static"}})
}

/// A store of four lockstep sessions (the stress example: several pages), each with one
/// obstacle added; the server stopped gracefully, so the WAL is folded into the file.
async fn four_sessions(dir: &Path) -> Vec<String> {
    let server = Binary::serve(&["--no-demo", "--data", path_arg(dir)]);
    let client = TestServer::attach(server.addr, None);
    let mut ids = Vec::new();
    for i in 0..4 {
        let id = client
            .create(common::example("stress-crossing"), "lockstep")
            .await;
        let (status, body) = client
            .put(
                &format!("/api/v1/sessions/{id}/obstacles/o{i}"),
                &obstacle(&format!("o{i}"), i, 1),
            )
            .await;
        assert_eq!(status, 201, "{body}");
        ids.push(id);
    }
    server.stop();
    ids
}

async fn session_ids(client: &TestServer) -> Vec<String> {
    let (status, list) = client.get("/api/v1/sessions").await;
    assert_eq!(status, 200, "{list}");
    list["sessions"]
        .as_array()
        .expect("sessions")
        .iter()
        .map(|s| s["id"].as_str().expect("id").to_string())
        .collect()
}

fn overwrite_page(file: &Path, page: u64) {
    use std::io::{Seek, SeekFrom, Write};
    let mut f = std::fs::OpenOptions::new()
        .write(true)
        .open(file)
        .expect("open");
    f.seek(SeekFrom::Start(page * PAGE)).expect("seek");
    f.write_all(&[0xA5; PAGE as usize]).expect("write");
}

#[tokio::test]
async fn a_second_server_on_the_same_directory_refuses() {
    let dir = temp_dir("lock");
    let first = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    let second = Binary::try_serve(&["--no-demo", "--data", path_arg(&dir)]);
    let Err(out) = second else {
        panic!("a second server started on the same directory");
    };
    assert!(
        out.contains("in use by another nullspace server") && out.contains("nullspace.lock"),
        "{out}"
    );
    first.stop();
    // Once the first is gone (even killed), the directory is free again.
    let again = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    again.kill();
    let after_kill = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    after_kill.stop();
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test]
async fn a_truncated_or_corrupted_file_is_refused_naming_it() {
    let dir = temp_dir("damaged");
    four_sessions(&dir).await;
    let file = dir.join("nullspace.sqlite3");
    let good = std::fs::read(&file).expect("read");
    let pages = good.len() as u64 / PAGE;
    assert!(
        pages >= 6,
        "{pages} pages: too few to corrupt one in the middle"
    );
    type Damage = Box<dyn Fn(&Path)>;
    let cases: [(&str, Damage, &str); 3] = [
        (
            "truncated to 0 bytes",
            Box::new(|f| std::fs::write(f, b"").expect("truncate")),
            "empty",
        ),
        (
            "garbage in a middle page",
            Box::new(move |f| overwrite_page(f, pages / 2)),
            "malformed|quick_check",
        ),
        (
            "garbage in the last page",
            Box::new(move |f| overwrite_page(f, pages - 1)),
            "malformed|quick_check",
        ),
    ];
    for (what, damage, says) in cases {
        std::fs::write(&file, &good).expect("restore");
        damage(&file);
        let damaged = std::fs::read(&file).expect("read");
        let Err(out) = Binary::try_serve(&["--no-demo", "--data", path_arg(&dir)]) else {
            panic!("{what}: the server started");
        };
        assert!(
            out.contains("nullspace.sqlite3") && says.split('|').any(|s| out.contains(s)),
            "{what}: {out}"
        );
        // Refusing changed nothing: the file is as it was found, for whoever looks at it.
        assert_eq!(
            std::fs::read(&file).expect("read"),
            damaged,
            "{what}: the file was changed"
        );
    }
    // The undamaged file still serves all four.
    std::fs::write(&file, &good).expect("restore");
    let server = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    let client = TestServer::attach(server.addr, None);
    assert_eq!(session_ids(&client).await.len(), 4);
    server.stop();
    let _ = std::fs::remove_dir_all(&dir);
}

#[tokio::test]
async fn a_damaged_row_is_quarantined_and_the_rest_served() {
    let dir = temp_dir("row");
    let ids = four_sessions(&dir).await;
    let db = dir.join("nullspace.sqlite3");
    {
        let conn = rusqlite::Connection::open(&db).expect("open");
        let n = conn
            .execute(
                "UPDATE sessions SET create_json = '{\"scenario\": ' WHERE id = ?1",
                [&ids[1]],
            )
            .expect("damage a row");
        assert_eq!(n, 1);
        // The graceful stop left a snapshot per session (holding its input): damage one, and
        // give another a logged input after its snapshot that no longer parses.
        let n = conn
            .execute(
                "UPDATE snapshots SET state_json = '{\"scenario\": 1}' WHERE session = ?1",
                [&ids[2]],
            )
            .expect("damage a snapshot");
        assert_eq!(n, 1);
        conn.execute(
            "INSERT INTO inputs (session, tick, input_json) VALUES (?1, 0, '{\"kind\": \"no_such\"}')",
            [&ids[3]],
        )
        .expect("damage an input");
    }
    let server = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    let server_lines = server.printed.clone();
    assert!(
        server
            .printed
            .iter()
            .any(|l| l.contains("warning: 3 stored session(s) could not be read and were left in")),
        "{:?}",
        server.printed
    );
    let client = TestServer::attach(server.addr, None);
    let mut served = session_ids(&client).await;
    served.sort();
    let intact = vec![ids[0].clone()];
    assert_eq!(served, intact);
    // Each intact session has its input back.
    for id in &intact {
        let (_, s) = client.get(&format!("/api/v1/sessions/{id}")).await;
        assert_eq!(s["scenario"]["obstacles"].as_array().map(Vec::len), Some(3));
    }
    let metrics = client
        .client
        .get(client.url("/metrics"))
        .send()
        .await
        .expect("metrics")
        .text()
        .await
        .expect("text");
    assert!(
        metrics.contains("nullspace_store_quarantined_sessions 3"),
        "{metrics}"
    );
    server.stop();
    // The log (stdout) names each quarantined session and why.
    for id in &ids[1..] {
        assert!(
            server_said(&server_lines, id, "quarantined"),
            "{server_lines:?}"
        );
    }
    // Quarantined rows stay in the file untouched.
    let conn = rusqlite::Connection::open(&db).expect("open");
    let rows: i64 = conn
        .query_row("SELECT COUNT(*) FROM sessions", [], |r| r.get(0))
        .expect("count");
    assert_eq!(rows, 4);
    let _ = std::fs::remove_dir_all(&dir);
}

fn server_said(lines: &[String], id: &str, what: &str) -> bool {
    lines.iter().any(|l| l.contains(id) && l.contains(what))
}

/// Unmounts its directory when dropped (also when the test fails).
struct Mounted(PathBuf);

impl Drop for Mounted {
    fn drop(&mut self) {
        let _ = std::process::Command::new("umount").arg(&self.0).status();
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Mounts a tmpfs of `size` at `dir`; None (with a note) where this process may not mount.
fn mount_tmpfs(dir: &Path, size: &str) -> Option<Mounted> {
    let ok = std::process::Command::new("mount")
        .args(["-t", "tmpfs", "-o", &format!("size={size}"), "tmpfs"])
        .arg(dir)
        .status()
        .is_ok_and(|s| s.success());
    if !ok {
        assert!(
            std::env::var_os("NULLSPACE_REQUIRE_TMPFS").is_none(),
            "cannot mount a tmpfs"
        );
        eprintln!("skipped: cannot mount a tmpfs here (needs root)");
    }
    ok.then(|| Mounted(dir.to_path_buf()))
}

#[tokio::test]
async fn a_full_disk_refuses_inputs_and_applies_none_of_them() {
    let dir = temp_dir("full");
    let Some(_mounted) = mount_tmpfs(&dir, "400k") else {
        return;
    };
    let server = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    let client = TestServer::attach(server.addr, None);
    let id = client.create(common::scenario(), "lockstep").await;
    let mut accepted = 0;
    let mut refused = 0;
    for i in 0..400 {
        let (status, body) = client
            .put(
                &format!("/api/v1/sessions/{id}/obstacles/f{i}"),
                &obstacle(&format!("f{i}"), i, 48),
            )
            .await;
        match status {
            201 => accepted += 1,
            503 => {
                assert!(
                    body["error"]["message"]
                        .as_str()
                        .is_some_and(|m| m.contains("nothing was changed")),
                    "{body}"
                );
                refused += 1;
                if refused == 5 {
                    break;
                }
            }
            _ => panic!("{status}: {body}"),
        }
    }
    assert!(
        accepted > 0 && refused == 5,
        "{accepted} accepted, {refused} refused"
    );
    // Live: exactly the accepted ones (plus the scenario's own).
    let (_, s) = client.get(&format!("/api/v1/sessions/{id}")).await;
    let live = s["scenario"]["obstacles"]
        .as_array()
        .expect("obstacles")
        .len();
    assert_eq!(live, 1 + accepted);
    // A create on the full disk is refused too, and no session appears.
    let (status, body) = client
        .post(
            "/api/v1/sessions",
            &json!({"scenario": common::example("stress-crossing"), "mode": "lockstep"}),
        )
        .await;
    assert_eq!(status, 503, "{body}");
    assert_eq!(session_ids(&client).await, vec![id.clone()]);
    server.kill();
    // With room again, the restart brings back what was live: every accepted input, no other.
    let remounted = std::process::Command::new("mount")
        .args(["-o", "remount,size=8m"])
        .arg(&dir)
        .status()
        .is_ok_and(|s| s.success());
    assert!(remounted);
    let server = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    let client = TestServer::attach(server.addr, None);
    let (_, s) = client.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(
        s["scenario"]["obstacles"].as_array().map(Vec::len),
        Some(1 + accepted)
    );
    server.stop();
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn the_session_limit_holds_under_concurrent_creates() {
    let server = TestServer::start(Config {
        limits: Limits {
            max_sessions: 10,
            ..Limits::default()
        },
        ..Config::default()
    })
    .await;
    for _ in 0..8 {
        server.create(common::scenario(), "lockstep").await;
    }
    let body = json!({"scenario": common::example("stress-crossing"), "mode": "lockstep"});
    let creates: Vec<_> = (0..24)
        .map(|_| {
            let (client, url, body) = (
                server.client.clone(),
                server.url("/api/v1/sessions"),
                body.clone(),
            );
            tokio::spawn(async move {
                let r = client.post(url).json(&body).send().await.expect("send");
                r.status().as_u16()
            })
        })
        .collect();
    let mut statuses = Vec::new();
    for c in creates {
        statuses.push(c.await.expect("task"));
    }
    assert_eq!(
        statuses.iter().filter(|s| **s == 201).count(),
        2,
        "{statuses:?}"
    );
    assert_eq!(
        statuses.iter().filter(|s| **s == 429).count(),
        22,
        "{statuses:?}"
    );
    assert_eq!(session_ids(&server).await.len(), 10);
    server.stop().await;
}

#[tokio::test]
async fn a_read_only_store_is_refused_and_kept_whole() {
    let dir = temp_dir("readonly");
    let Some(_mounted) = mount_tmpfs(&dir, "8m") else {
        return;
    };
    let ids = four_sessions(&dir).await;
    let file = dir.join("nullspace.sqlite3");
    let stored = std::fs::read(&file).expect("read");
    let remount = |how: &str| {
        let ok = std::process::Command::new("mount")
            .args(["-o", &format!("remount,{how}")])
            .arg(&dir)
            .status()
            .is_ok_and(|s| s.success());
        assert!(ok, "remount {how}");
    };
    remount("ro");
    let Err(out) = Binary::try_serve(&["--no-demo", "--data", path_arg(&dir)]) else {
        panic!("the server started on a read-only store");
    };
    assert!(
        out.contains(path_arg(&dir)) && out.contains("Read-only file system"),
        "{out}"
    );
    assert_eq!(std::fs::read(&file).expect("read"), stored);
    // Writable again: all four sessions, each with its input.
    remount("rw");
    let server = Binary::serve(&["--no-demo", "--data", path_arg(&dir)]);
    let client = TestServer::attach(server.addr, None);
    let mut served = session_ids(&client).await;
    served.sort();
    let mut all = ids.clone();
    all.sort();
    assert_eq!(served, all);
    for id in &ids {
        let (_, s) = client.get(&format!("/api/v1/sessions/{id}")).await;
        assert_eq!(s["scenario"]["obstacles"].as_array().map(Vec::len), Some(3));
    }
    server.stop();
}
