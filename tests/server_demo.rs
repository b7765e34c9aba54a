//! The demo session as `serve` runs it: live on every start, restarted whenever it finishes,
//! and reused (played again, from t = 0 if it had finished) by the next server on the same store.

mod common;

use std::process::Command;
use std::time::{Duration, Instant};

use common::{Binary, TestServer};

/// `serve` with `args`; answers the server and the demo session's id.
fn serve(args: &[&str]) -> (Binary, String) {
    let server = Binary::serve(args);
    let demo = server
        .printed
        .iter()
        .find_map(|l| l.strip_prefix("demo session "))
        .and_then(|rest| rest.split_whitespace().next())
        .expect("a demo session line before listening")
        .to_string();
    (server, demo)
}

/// Polls the session every 20 ms until `pred(state, t)` holds; answers the session, or panics
/// with what was seen after `within`.
async fn wait_for(
    server: &TestServer,
    id: &str,
    within: Duration,
    what: &str,
    pred: impl Fn(&str, f64) -> bool,
) -> serde_json::Value {
    let deadline = Instant::now() + within;
    loop {
        let (status, s) = server.get(&format!("/api/v1/sessions/{id}")).await;
        assert_eq!(status, 200, "{s}");
        let state = s["state"].as_str().expect("state").to_string();
        let t = s["t"].as_f64().expect("t");
        if pred(&state, t) {
            return s;
        }
        assert!(
            Instant::now() < deadline,
            "{what}: still {state} at t = {t}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

#[tokio::test]
async fn the_demo_restarts_when_it_finishes() {
    // fast-wrist lasts 20 s: 2 s of wall time at ×10.
    let (binary, id) = serve(&["--no-persist", "--demo", "fast-wrist", "--demo-speed", "10"]);
    let server = TestServer::attach(binary.addr, None);
    let s = wait_for(&server, &id, Duration::from_secs(5), "playing", |st, _| {
        st == "playing"
    })
    .await;
    assert_eq!(s["name"], "demo");
    assert_eq!(s["speed"], 10.0);
    wait_for(
        &server,
        &id,
        Duration::from_secs(30),
        "finished",
        |st, _| st == "finished",
    )
    .await;
    // It shows its end for a while, then plays again from the start.
    let finished_at = Instant::now();
    wait_for(
        &server,
        &id,
        Duration::from_secs(30),
        "restarted",
        |st, t| st == "playing" && t < 20.0,
    )
    .await;
    let held = finished_at.elapsed();
    assert!(
        held >= nullspace::server::DEMO_HOLD.mul_f64(0.9),
        "restarted after {held:?}"
    );
    binary.stop();
}

#[tokio::test]
async fn a_finished_demo_in_the_store_plays_again_on_the_next_serve() {
    let data = std::env::temp_dir().join(format!("nullspace-demo-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&data);
    let data_arg = data.to_str().expect("utf-8 path");
    let (binary, id) = serve(&[
        "--data",
        data_arg,
        "--demo",
        "fast-wrist",
        "--demo-speed",
        "100",
    ]);
    let server = TestServer::attach(binary.addr, None);
    wait_for(
        &server,
        &id,
        Duration::from_secs(30),
        "finished",
        |st, _| st == "finished",
    )
    .await;
    binary.stop();

    // The same session, live again at the new speed (20 s at ×1: still playing when asked).
    let (binary, again) = serve(&["--data", data_arg, "--demo", "fast-wrist"]);
    assert_eq!(again, id, "the stored demo is reused");
    let server = TestServer::attach(binary.addr, None);
    let s = wait_for(&server, &id, Duration::from_secs(5), "playing", |st, t| {
        st == "playing" && t < 20.0
    })
    .await;
    assert_eq!(s["speed"], 1.0);
    let (_, list) = server.get("/api/v1/sessions").await;
    assert_eq!(list["sessions"].as_array().map(Vec::len), Some(1), "{list}");
    binary.stop();
    let _ = std::fs::remove_dir_all(&data);
}

#[test]
fn an_unknown_demo_or_speed_is_refused() {
    let out = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["serve", "--no-persist", "--demo-speed", "0"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("--demo-speed") && stderr.contains("(0, 100]"),
        "{stderr}"
    );
    let out = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["serve", "--no-persist", "--demo", "no-such-example"])
        .output()
        .expect("run");
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no-such-example") && stderr.contains("stress-crossing"),
        "{stderr}"
    );
}
