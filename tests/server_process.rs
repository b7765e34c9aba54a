//! The real binary as an operator runs it: the token rule for public addresses, and a graceful
//! shutdown on SIGTERM and SIGINT.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

fn nullspace() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_nullspace"));
    c.env_remove("NULLSPACE_TOKEN").env("RUST_LOG", "warn");
    c
}

#[test]
fn a_public_address_without_a_token_is_refused() {
    let out = nullspace()
        .args(["serve", "--addr", "0.0.0.0:0", "--no-demo", "--no-persist"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("token is required"), "{stderr}");
}

/// Starts `serve` with `args`, waits for its "listening" line, sends `signal`, and returns how it exited.
fn run_until_signal(args: &[&str], signal: &str) -> std::process::ExitStatus {
    let mut child = nullspace()
        .arg("serve")
        .args(args)
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let mut reader = BufReader::new(child.stdout.take().expect("stdout"));
    let mut line = String::new();
    loop {
        line.clear();
        assert!(
            reader.read_line(&mut line).expect("read") > 0,
            "the server exited before listening"
        );
        if line.starts_with("nullspace listening on ") {
            break;
        }
    }
    std::thread::spawn(move || for _ in reader.lines() {});
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let deadline = Instant::now() + Duration::from_secs(30);
    loop {
        if let Some(status) = child.try_wait().expect("wait") {
            return status;
        }
        assert!(
            Instant::now() < deadline,
            "no shutdown within 30 s of {signal}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn sigterm_and_sigint_shut_down_gracefully() {
    let data = std::env::temp_dir().join(format!("nullspace-signal-{}", std::process::id()));
    for signal in ["-TERM", "-INT"] {
        let status = run_until_signal(
            &[
                "--addr",
                "127.0.0.1:0",
                "--data",
                data.to_str().expect("utf-8 path"),
            ],
            signal,
        );
        assert!(status.success(), "{signal}: {status:?}");
    }
    // With a token, a public address is accepted (and shut down the same way).
    let status = run_until_signal(
        &[
            "--addr",
            "0.0.0.0:0",
            "--token",
            "t0k",
            "--no-demo",
            "--no-persist",
        ],
        "-TERM",
    );
    assert!(status.success(), "{status:?}");
    let _ = std::fs::remove_dir_all(&data);
}

/// The children of `pid` as (pid, state, command name), from `/proc/*/stat`.
#[cfg(target_os = "linux")]
fn children_of(pid: u32) -> Vec<(u32, char, String)> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").expect("/proc").flatten() {
        let Ok(child) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        // "pid (comm) state ppid …": comm may hold spaces and parentheses, so split at the last ')'.
        let Ok(stat) = std::fs::read_to_string(entry.path().join("stat")) else {
            continue;
        };
        let (Some(open), Some(close)) = (stat.find('('), stat.rfind(')')) else {
            continue;
        };
        let mut rest = stat[close + 1..].split_whitespace();
        let state = rest.next().and_then(|s| s.chars().next()).unwrap_or('?');
        if rest.next().and_then(|p| p.parse::<u32>().ok()) == Some(pid) {
            out.push((child, state, stat[open + 1..close].to_string()));
        }
    }
    out
}

/// `serve --open` where xdg-open fails (no browser: it exits 3): one warning naming the URL,
/// and no zombie xdg-open kept for the server's lifetime.
#[cfg(target_os = "linux")]
#[test]
fn open_without_a_browser_warns_with_the_url_and_leaves_no_zombie() {
    use std::os::unix::fs::PermissionsExt;
    let bin = std::env::temp_dir().join(format!("nullspace-no-browser-{}", std::process::id()));
    std::fs::create_dir_all(&bin).expect("temp dir");
    let script = bin.join("xdg-open");
    std::fs::write(&script, "#!/bin/sh\nexit 3\n").expect("script");
    std::fs::set_permissions(&script, std::fs::Permissions::from_mode(0o755)).expect("chmod");
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let mut server = nullspace()
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--no-demo",
            "--no-persist",
            "--open",
        ])
        .env("PATH", path)
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let (tx, rx) = std::sync::mpsc::channel();
    for out in [
        Box::new(server.stdout.take().expect("stdout")) as Box<dyn std::io::Read + Send>,
        Box::new(server.stderr.take().expect("stderr")),
    ] {
        let tx = tx.clone();
        std::thread::spawn(move || {
            for line in BufReader::new(out).lines().map_while(Result::ok) {
                let _ = tx.send(line);
            }
        });
    }
    let deadline = Instant::now() + Duration::from_secs(30);
    let mut seen = Vec::new();
    let warning = loop {
        let left = deadline.saturating_duration_since(Instant::now());
        match rx.recv_timeout(left) {
            Ok(line) if line.contains("could not open a browser") => break line,
            Ok(line) => seen.push(line),
            Err(_) => {
                let _ = server.kill();
                let _ = server.wait();
                panic!("no warning within 30 s; the server said: {seen:#?}");
            }
        }
    };
    // The warning comes after the child was waited for: nothing of it may remain.
    let children = children_of(server.id());
    let _ = server.kill();
    let _ = server.wait();
    let _ = std::fs::remove_dir_all(&bin);
    let url = seen
        .iter()
        .find_map(|l| l.split("viewer ").nth(1))
        .and_then(|rest| rest.split_whitespace().next())
        .expect("the listening line names the viewer's URL");
    assert!(
        warning.contains(&format!("open {url}")) && warning.contains("exit status: 3"),
        "{warning}"
    );
    assert!(children.is_empty(), "children left: {children:?}");
}
