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
