//! The viewer end to end: the real `nullspace serve` on loopback, driven through Debian's headless
//! Chromium by playwright-core (`tests/e2e/viewer.mjs`, which says what it checks).
//!
//! Needs `chromium` (or `$CHROMIUM`), `node` and `npm` (for `npm ci` in `tests/e2e/` when its
//! `node_modules` is missing). Without them the test prints that it skipped and passes, unless
//! `NULLSPACE_REQUIRE_BROWSER=1` (set by `.ci/run`): then a missing piece is a failure, never a skip.
//! The screenshot goes to `target/viewer.png`; with `UPDATE_SCREENSHOT=1` it is also copied to
//! `docs/viewer.png` (the README's picture), so a normal run leaves the work tree clean.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// Writes to the real stderr: libtest captures `eprintln!` of passing tests, and a skip must be seen.
fn say(text: &str) {
    let _ = writeln!(std::io::stderr(), "viewer_e2e: {text}");
}

fn required() -> bool {
    std::env::var("NULLSPACE_REQUIRE_BROWSER").is_ok_and(|v| v == "1")
}

/// Skip (print, pass) or, when the browser test is required, fail.
fn skip(reason: &str) {
    assert!(
        !required(),
        "viewer_e2e: {reason}, and NULLSPACE_REQUIRE_BROWSER=1 makes that a failure"
    );
    say(&format!(
        "SKIPPED: {reason} (set NULLSPACE_REQUIRE_BROWSER=1 to make this a failure)"
    ));
}

fn runs(program: &str, arg: &str) -> bool {
    Command::new(program)
        .arg(arg)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success())
}

fn find_chromium() -> Option<PathBuf> {
    if let Ok(p) = std::env::var("CHROMIUM") {
        return Some(PathBuf::from(p)).filter(|p| p.exists());
    }
    ["/usr/bin/chromium", "/usr/bin/chromium-browser"]
        .iter()
        .map(PathBuf::from)
        .find(|p| p.exists())
}

/// The server child, killed when the test ends however it ends.
struct Server(Child);

impl Drop for Server {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A free loopback port (bound then released; the server binds it a moment later).
fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("bind a loopback port")
}

/// `GET /healthz` answers 200 (plain HTTP/1.0 over std, no client crate needed).
fn healthy(addr: &str) -> bool {
    let Ok(mut s) = TcpStream::connect(addr) else {
        return false;
    };
    let _ = s.set_read_timeout(Some(Duration::from_secs(2)));
    if s.write_all(b"GET /healthz HTTP/1.0\r\nHost: localhost\r\n\r\n")
        .is_err()
    {
        return false;
    }
    let mut answer = String::new();
    let _ = s.read_to_string(&mut answer);
    answer.starts_with("HTTP/1.1 200") || answer.starts_with("HTTP/1.0 200")
}

fn target_dir(root: &Path) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root.join("target"))
}

/// Runs `nullspace simulate` on paper-5-3-oscillating cut to 2 s, into `dir/sim`; answers the
/// paths of its `trace.jsonl` and of the scenario it ran.
fn simulate_trace(root: &Path, dir: &Path) -> (PathBuf, PathBuf) {
    let text = std::fs::read_to_string(root.join("api/examples/paper-5-3-oscillating.json"))
        .expect("read the example");
    let mut scenario: serde_json::Value = serde_json::from_str(&text).expect("example JSON");
    scenario["duration"] = serde_json::json!(2.0);
    let out = dir.join("sim");
    std::fs::create_dir_all(&out).expect("create the simulate dir");
    let file = dir.join("short-scenario.json");
    std::fs::write(&file, scenario.to_string()).expect("write the scenario");
    let ok = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .arg("simulate")
        .arg(&file)
        .arg("--out")
        .arg(&out)
        .arg("--quiet")
        .status()
        .is_ok_and(|s| s.success());
    assert!(ok, "nullspace simulate failed");
    (out.join("trace.jsonl"), file)
}

#[test]
fn viewer_in_headless_chromium() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let e2e = root.join("tests/e2e");

    let Some(chromium) = find_chromium() else {
        skip("no Chromium (apt-get install -y chromium, or set CHROMIUM)");
        return;
    };
    if !runs("node", "--version") {
        skip("no node");
        return;
    }
    if !e2e.join("node_modules/playwright-core").exists() {
        if !runs("npm", "--version") {
            skip("no npm to install playwright-core");
            return;
        }
        let ok = Command::new("npm")
            .args(["ci", "--no-audit", "--no-fund"])
            .current_dir(&e2e)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            skip("`npm ci` in tests/e2e failed");
            return;
        }
    }

    let addr = format!("127.0.0.1:{}", free_port());
    let data = std::env::temp_dir().join(format!("nullspace-e2e-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&data);
    let child = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .arg("serve")
        .arg("--addr")
        .arg(&addr)
        .arg("--data")
        .arg(&data)
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start nullspace serve");
    let _server = Server(child);
    let start = Instant::now();
    while !healthy(&addr) {
        assert!(
            start.elapsed() < Duration::from_secs(30),
            "the server did not answer /healthz on {addr} within 30 s"
        );
        std::thread::sleep(Duration::from_millis(100));
    }

    let target = target_dir(root);
    std::fs::create_dir_all(&target).expect("create target/");
    let shot = target.join("viewer.png");
    // A real trace for the replay: `simulate` on a 2 s cut of the example, as a user would.
    let (trace, trace_scenario) = simulate_trace(root, &data);
    let out = Command::new("node")
        .arg("viewer.mjs")
        .current_dir(&e2e)
        .env("NULLSPACE_URL", format!("http://{addr}"))
        .env("CHROMIUM", &chromium)
        .env("SCREENSHOT", &shot)
        .env("NULLSPACE_TRACE", &trace)
        .env("NULLSPACE_TRACE_SCENARIO", &trace_scenario)
        .output()
        .expect("run node tests/e2e/viewer.mjs");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&data);
    assert!(out.status.success(), "the browser test failed:\n{log}");
    println!("{log}");
    assert!(shot.exists(), "no screenshot at {}", shot.display());
    if std::env::var("UPDATE_SCREENSHOT").is_ok_and(|v| v == "1") {
        std::fs::copy(&shot, root.join("docs/viewer.png")).expect("copy to docs/viewer.png");
    }
    say(&format!("passed; screenshot {}", shot.display()));
}
