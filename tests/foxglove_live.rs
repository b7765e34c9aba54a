//! The Foxglove bridge end to end: the real `nullspace serve --foxglove 127.0.0.1:0`.
//!
//! - With Node.js: `tests/foxglove/client.mjs`, a client on `@foxglove/ws-protocol` as Foxglove
//!   and Lichtblick are, receives a session's channels, subscribes, checks a message of each
//!   against the frame REST answers, publishes obstacle poses (a bad one is answered with a
//!   status), reads the good one back over REST, and sees channels come and go with sessions;
//!   then the handshakes of Foxglove's offer (`foxglove.sdk.v1`) and of an old client's
//!   (`foxglove.websocket.v1` only: HTTP 400). Without `node` or the npm packages (`npm ci` in
//!   `tests/foxglove/` when `npm` is there) it prints that it skipped and passes, unless
//!   `NULLSPACE_REQUIRE_NODE=1` (set by `.ci/run`): then that is a failure.
//! - Without Node: the handshakes from Rust (tokio-tungstenite), and the refusal of a Foxglove
//!   address off loopback.
#![cfg(feature = "foxglove")]

mod common;

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use common::{Binary, TestServer};
use serde_json::json;
use tokio_tungstenite::tungstenite;

/// Writes to the real stderr: libtest captures `eprintln!` of passing tests, and a skip must be seen.
fn say(text: &str) {
    let _ = writeln!(std::io::stderr(), "foxglove_live: {text}");
}

fn required() -> bool {
    std::env::var("NULLSPACE_REQUIRE_NODE").is_ok_and(|v| v == "1")
}

/// Skip (print, pass) or, when Node is required, fail.
fn skip(reason: &str) {
    assert!(
        !required(),
        "foxglove_live: {reason}, and NULLSPACE_REQUIRE_NODE=1 makes that a failure"
    );
    say(&format!(
        "SKIPPED: {reason} (set NULLSPACE_REQUIRE_NODE=1 to make this a failure)"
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

/// The server with the bridge on a free loopback port, and the bridge's address.
fn serve() -> (Binary, String) {
    let server = Binary::serve(&["--no-demo", "--no-persist", "--foxglove", "127.0.0.1:0"]);
    let ws = server
        .printed
        .iter()
        .find_map(|l| l.strip_prefix("foxglove bridge on "))
        .and_then(|rest| rest.split_whitespace().next())
        .unwrap_or_else(|| panic!("no bridge address in {:?}", server.printed))
        .to_string();
    assert!(ws.starts_with("ws://127.0.0.1:"), "{ws}");
    (server, ws)
}

/// Node and the npm packages of `tests/foxglove/`, installed if missing; `false` = skipped.
fn node_ready(dir: &Path) -> bool {
    if !runs("node", "--version") {
        skip("no node");
        return false;
    }
    if !dir.join("node_modules/@foxglove/ws-protocol").exists() {
        if !runs("npm", "--version") {
            skip("no npm to install @foxglove/ws-protocol");
            return false;
        }
        let ok = Command::new("npm")
            .args(["ci", "--no-audit", "--no-fund"])
            .current_dir(dir)
            .status()
            .is_ok_and(|s| s.success());
        if !ok {
            skip("`npm ci` in tests/foxglove failed");
            return false;
        }
    }
    true
}

/// Runs `node client.mjs ARGS` in `dir`; answers its output, failing the test if it failed.
fn node(dir: &Path, args: &[&str]) -> String {
    let out = Command::new("node")
        .arg("client.mjs")
        .args(args)
        .current_dir(dir)
        .output()
        .expect("run node tests/foxglove/client.mjs");
    let log = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(out.status.success(), "client.mjs {args:?} failed:\n{log}");
    log
}

#[tokio::test]
async fn a_foxglove_client_follows_and_moves_a_session() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/foxglove");
    if !node_ready(&dir) {
        return;
    }
    let (server, ws) = serve();
    let api = TestServer::attach(server.addr, None);
    let id = api.create(common::scenario(), "lockstep").await;
    let base = format!("http://{}/api/v1", server.addr);
    let log = node(
        &dir,
        &[
            "live",
            "--ws",
            &ws,
            "--api",
            &base,
            "--session",
            &id,
            "--obstacle",
            "ball",
        ],
    );
    println!("{log}");
    // What the client published is the session's, as a PATCH would have made it.
    let (status, s) = api.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(status, 200, "{s}");
    let ball = s["scenario"]["obstacles"]
        .as_array()
        .and_then(|o| o.iter().find(|o| o["id"] == "ball"))
        .expect("the ball");
    assert_eq!(ball["pose"]["position"], json!([0.2, 3.9, 2.5]), "{ball}");
    assert_eq!(
        s["frame"]["obstacles"]["ball"]["position"],
        json!([0.2, 3.9, 2.5])
    );
    assert_eq!(s["steps"], 2, "the client stepped twice");
    // The client has gone: the bridge no longer holds the session's frames open. (Eventually: the
    // SDK reports the disconnect on its own task; the bound only keeps a broken build from hanging.)
    let mut subscribers = s["subscribers"].clone();
    for _ in 0..600 {
        if subscribers == 0 {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(50)).await;
        subscribers = api.get(&format!("/api/v1/sessions/{id}")).await.1["subscribers"].clone();
    }
    assert_eq!(
        subscribers, 0,
        "the bridge still subscribes after its client left"
    );

    // Foxglove's offer is taken; an old client's is not (the SDK answers HTTP 400).
    for (offer, expect) in [
        ("foxglove.sdk.v1", "foxglove.sdk.v1"),
        ("foxglove.websocket.v1,foxglove.sdk.v1", "foxglove.sdk.v1"),
        ("foxglove.websocket.v1", "400"),
    ] {
        let log = node(
            &dir,
            &[
                "handshake",
                "--ws",
                &ws,
                "--subprotocols",
                offer,
                "--expect",
                expect,
            ],
        );
        println!("{log}");
    }
    server.stop();
    say("passed");
}

/// The handshake answer to a client offering `protocols`: the subprotocol chosen, or the status.
async fn handshake(ws: &str, protocols: &str) -> Result<String, u16> {
    use tungstenite::client::IntoClientRequest;
    let mut request = ws.into_client_request().expect("request");
    request.headers_mut().insert(
        "sec-websocket-protocol",
        protocols.parse().expect("header value"),
    );
    match tokio_tungstenite::connect_async(request).await {
        Ok((mut socket, response)) => {
            let _ = socket.close(None).await;
            Ok(response
                .headers()
                .get("sec-websocket-protocol")
                .and_then(|v| v.to_str().ok())
                .unwrap_or_default()
                .to_string())
        }
        Err(tungstenite::Error::Http(response)) => Err(response.status().as_u16()),
        Err(e) => panic!("handshake offering {protocols}: {e}"),
    }
}

#[tokio::test]
async fn the_bridge_takes_foxglove_sdk_v1_and_refuses_websocket_v1_alone() {
    let (server, ws) = serve();
    assert_eq!(
        handshake(&ws, "foxglove.sdk.v1").await,
        Ok("foxglove.sdk.v1".into())
    );
    assert_eq!(
        handshake(&ws, "foxglove.websocket.v1, foxglove.sdk.v1").await,
        Ok("foxglove.sdk.v1".into())
    );
    assert_eq!(handshake(&ws, "foxglove.websocket.v1").await, Err(400));
    // The REST server is not the Foxglove one: its port has no such protocol.
    let rest = format!("ws://{}/", server.addr);
    assert!(handshake(&rest, "foxglove.sdk.v1").await.is_err());
    server.stop();
}

#[test]
fn a_foxglove_address_off_loopback_is_refused() {
    let out = Binary::try_serve(&["--no-demo", "--no-persist", "--foxglove", "0.0.0.0:0"])
        .err()
        .expect("the server must refuse to start");
    assert!(out.contains("not loopback"), "{out}");
}
