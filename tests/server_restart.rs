//! Persistence through the real binary: SIGKILL mid-stream, restart on the same data dir.

use std::io::{BufRead, BufReader};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

use serde_json::{Value, json};

struct Server {
    child: Child,
    base: String,
}

fn start(data: &std::path::Path) -> Server {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["serve", "--addr", "127.0.0.1:0", "--no-demo", "--data"])
        .arg(data)
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .stderr(Stdio::null())
        .spawn()
        .expect("spawn");
    let stdout = child.stdout.take().expect("stdout");
    let mut line = String::new();
    let mut reader = BufReader::new(stdout);
    let base = loop {
        line.clear();
        if reader.read_line(&mut line).expect("read") == 0 {
            panic!("server exited");
        }
        if let Some(rest) = line.strip_prefix("nullspace listening on ") {
            let addr = rest.split(';').next().expect("addr").trim();
            break format!("http://{addr}");
        }
    };
    // Keep draining stdout so the server never blocks on it.
    std::thread::spawn(move || for _ in reader.lines() {});
    Server { child, base }
}

async fn call(
    c: &reqwest::Client,
    m: reqwest::Method,
    url: String,
    body: Option<Value>,
) -> (u16, Value) {
    let mut rb = c.request(m, url);
    if let Some(b) = body {
        rb = rb.json(&b);
    }
    let r = rb.send().await.expect("request");
    let st = r.status().as_u16();
    let text = r.text().await.unwrap_or_default();
    (st, serde_json::from_str(&text).unwrap_or(Value::Null))
}

fn scenario() -> Value {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/api/examples/stress-crossing.json"
    ))
    .unwrap();
    serde_json::from_str(&text).unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn sessions_survive_sigkill_and_lockstep_rebuilds_bit_identical() {
    use reqwest::Method as M;
    let dir = std::env::temp_dir().join(format!("nullspace-restart-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let c = reqwest::Client::new();
    let mut srv = start(&dir);
    let b = srv.base.clone();

    // A lockstep session with updates interleaved with steps, and its twin that goes further.
    let mut ids = Vec::new();
    for _ in 0..2 {
        let (st, s) = call(
            &c,
            M::POST,
            format!("{b}/api/v1/sessions"),
            Some(json!({"scenario": scenario(), "mode": "lockstep"})),
        )
        .await;
        assert_eq!(st, 201);
        ids.push(s["id"].as_str().unwrap().to_string());
    }
    let mut last = Vec::new();
    for id in &ids {
        let p = format!("{b}/api/v1/sessions/{id}");
        call(&c, M::POST, format!("{p}/step"), Some(json!({"steps": 40}))).await;
        call(
            &c,
            M::PATCH,
            format!("{p}/obstacles/sphere"),
            Some(json!({"pose": {"position": [0.1, 3.9, 2.5]}, "t": 0.4})),
        )
        .await;
        call(&c, M::POST, format!("{p}/step"), Some(json!({"steps": 7}))).await;
        call(
            &c,
            M::PATCH,
            format!("{p}/obstacles/sphere"),
            Some(json!({"pose": {"position": [0.1, 3.8, 2.5]}, "t": 0.47})),
        )
        .await;
        let (st, _) = call(&c, M::PUT, format!("{p}/obstacles/extra"), Some(json!({"primitives": [{"shape": {"type": "sphere", "radius": 0.3}}], "pose": {"position": [2, 2, 2]}}))).await;
        assert_eq!(st, 201);
        call(&c, M::PUT, format!("{p}/target"), Some(json!({"pose": {"position": [3.9, 1.6, 5.9]}, "motion": {"type": "twist", "linear": [-0.01, 0, 0]}}))).await;
        call(
            &c,
            M::PATCH,
            format!("{p}/planner"),
            Some(json!({"k_max": 0.2})),
        )
        .await;
        call(
            &c,
            M::PUT,
            format!("{p}/joints"),
            Some(json!({"q": [0.0, 1.15, 0.0, -1.46, 0.0, -0.87, 1.57]})),
        )
        .await;
        let r = c
            .post(format!("{p}/step"))
            .json(&json!({"steps": 13}))
            .send()
            .await
            .unwrap();
        last.push(r.text().await.unwrap());
    }
    assert_eq!(last[0], last[1]);
    let twin = format!("{b}/api/v1/sessions/{}", ids[1]);
    let r = c
        .post(format!("{twin}/step"))
        .json(&json!({"steps": 25}))
        .send()
        .await
        .unwrap();
    let twin_frame: Value =
        serde_json::from_str::<Value>(&r.text().await.unwrap()).unwrap()["frame"].clone();

    // A realtime session, playing, with a subscriber mid-stream.
    let (_, rt) = call(
        &c,
        M::POST,
        format!("{b}/api/v1/sessions"),
        Some(json!({"scenario": scenario(), "speed": 5})),
    )
    .await;
    let rt_id = rt["id"].as_str().unwrap().to_string();
    let (mut ws, _) = tokio_tungstenite::connect_async(format!(
        "ws://{}/api/v1/sessions/{rt_id}/stream",
        &b[7..]
    ))
    .await
    .unwrap();
    use futures_util::StreamExt;
    for _ in 0..5 {
        tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .unwrap();
    }
    call(
        &c,
        M::PATCH,
        format!("{b}/api/v1/sessions/{rt_id}/obstacles/hybrid"),
        Some(json!({"twist": {"linear": [0.0, 0.0, 0.01]}})),
    )
    .await;
    let before = call(&c, M::GET, format!("{b}/api/v1/sessions/{}", ids[0]), None)
        .await
        .1;
    let history_before = call(
        &c,
        M::GET,
        format!("{b}/api/v1/sessions/{}/history", ids[0]),
        None,
    )
    .await
    .1;
    assert_eq!(history_before["frames"].as_array().unwrap().len(), 60);

    // SIGKILL (Child::kill on Unix), then restart on the same data.
    srv.child.kill().unwrap();
    srv.child.wait().unwrap();
    drop(ws);
    let mut srv = start(&dir);
    let b = srv.base.clone();

    let (_, list) = call(&c, M::GET, format!("{b}/api/v1/sessions"), None).await;
    assert_eq!(list["sessions"].as_array().unwrap().len(), 3, "{list}");
    // Lockstep: configuration and frame back bit-identical (poll while the replay runs).
    let p = format!("{b}/api/v1/sessions/{}", ids[0]);
    let mut after = Value::Null;
    for _ in 0..400 {
        after = call(&c, M::GET, p.clone(), None).await.1;
        if after["steps"] == before["steps"] {
            break;
        }
        tokio::time::sleep(Duration::from_millis(25)).await;
    }
    assert_eq!(after["frame"], before["frame"]);
    assert_eq!(after["scenario"], before["scenario"]);
    assert_eq!(after["scenario"]["planner"]["k_max"], 0.2);
    assert!(
        after["scenario"]["obstacles"]
            .as_array()
            .unwrap()
            .iter()
            .any(|o| o["id"] == "extra")
    );
    // The history starts again at the snapshot the rebuild started from (docs/server.md): what
    // it holds is what the session showed at those ticks, ending at the same frame.
    let (_, history_after) = call(&c, M::GET, format!("{p}/history"), None).await;
    let (kept, all) = (
        history_after["frames"].as_array().unwrap(),
        history_before["frames"].as_array().unwrap(),
    );
    assert!(!kept.is_empty() && kept.len() <= all.len());
    assert_eq!(kept[..], all[all.len() - kept.len()..]);
    assert_eq!(history_after["steps"], history_before["steps"]);
    // And it goes on exactly as its twin did without a restart.
    let r = c
        .post(format!("{p}/step"))
        .json(&json!({"steps": 25}))
        .send()
        .await
        .unwrap();
    let frame: Value =
        serde_json::from_str::<Value>(&r.text().await.unwrap()).unwrap()["frame"].clone();
    assert_eq!(
        serde_json::to_string(&frame).unwrap(),
        serde_json::to_string(&twin_frame).unwrap()
    );

    // Realtime: back paused, with its update.
    let (_, rt) = call(&c, M::GET, format!("{b}/api/v1/sessions/{rt_id}"), None).await;
    assert_eq!(rt["state"], "paused");
    assert_eq!(rt["speed"], 5.0);
    let hybrid = rt["scenario"]["obstacles"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["id"] == "hybrid")
        .unwrap()
        .clone();
    assert_eq!(hybrid["motion"]["linear"], json!([0.0, 0.0, 0.01]));

    srv.child.kill().unwrap();
    srv.child.wait().unwrap();
    let _ = std::fs::remove_dir_all(&dir);
}
