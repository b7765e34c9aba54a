//! The WebSocket stream through the real interface: tokio-tungstenite against 127.0.0.1:0.

mod common;

use std::time::Duration;

use common::{TestServer, scenario};
use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

async fn connect(srv: &TestServer, id: &str) -> Ws {
    let (ws, _) = tokio_tungstenite::connect_async(srv.ws_url(id))
        .await
        .expect("connect");
    ws
}

/// The next JSON text message (generous timeout; no timing assertion).
async fn next(ws: &mut Ws) -> Option<Value> {
    loop {
        let msg = tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .ok()??
            .ok()?;
        match msg {
            Message::Text(t) => return serde_json::from_str(&t).ok(),
            Message::Close(_) => return None,
            _ => continue,
        }
    }
}

async fn next_of(ws: &mut Ws, kind: &str) -> Value {
    loop {
        let m = next(ws)
            .await
            .unwrap_or_else(|| panic!("stream ended waiting for {kind}"));
        if m["type"] == kind {
            return m;
        }
    }
}

async fn send(ws: &mut Ws, v: Value) {
    ws.send(Message::Text(v.to_string().into()))
        .await
        .expect("send");
}

#[tokio::test]
async fn hello_then_frames_and_client_messages_mirror_rest() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let mut ws = connect(&srv, &id).await;
    let hello = next(&mut ws).await.unwrap();
    assert_eq!(hello["type"], "hello");
    assert_eq!(hello["session"]["id"], id.as_str());

    send(&mut ws, json!({"type": "step", "steps": 1})).await;
    let f = next_of(&mut ws, "frame").await;
    assert_eq!(f["frame"]["step"], 0);
    assert_eq!(f["missed"], 0);

    // An obstacle update over the socket shows in the next frame.
    send(
        &mut ws,
        json!({"type": "obstacle_patch", "id": "ball", "pose": {"position": [1.5, 2.5, 3.5]}}),
    )
    .await;
    let e = next_of(&mut ws, "event").await;
    assert_eq!(e["event"], "obstacles_changed");
    send(&mut ws, json!({"type": "step", "steps": 1})).await;
    let f = next_of(&mut ws, "frame").await;
    assert_eq!(
        f["frame"]["obstacles"]["ball"]["position"],
        json!([1.5, 2.5, 3.5])
    );

    send(&mut ws, json!({"type": "obstacle_put", "id": "b2", "obstacle": {"primitives": [{"shape": {"type": "sphere", "radius": 0.2}}], "pose": {"position": [3, 3, 3]}}})).await;
    assert_eq!(next_of(&mut ws, "event").await["detail"]["change"], "added");
    send(
        &mut ws,
        json!({"type": "planner", "planner": {"avoidance": false}}),
    )
    .await;
    assert_eq!(next_of(&mut ws, "event").await["event"], "settings_changed");
    send(
        &mut ws,
        json!({"type": "target", "target": {"pose": {"position": [0.6, 0.5, 5.5]}}}),
    )
    .await;
    assert_eq!(next_of(&mut ws, "event").await["event"], "target_changed");
    send(&mut ws, json!({"type": "obstacle_delete", "id": "b2"})).await;
    assert_eq!(
        next_of(&mut ws, "event").await["detail"]["change"],
        "removed"
    );

    // Bad messages: an error, and the socket stays open.
    send(
        &mut ws,
        json!({"type": "joints", "q": [0, 0, 0, 0, 0, 0, 1e300 ]}),
    )
    .await;
    let e = next_of(&mut ws, "error").await;
    assert_eq!(e["error"]["code"], "invalid");
    assert_eq!(e["error"]["field"], "q[6]");
    ws.send(Message::Text("{\"type\": \"obstacle_put\", \"id\": \"x\", \"obstacle\": {\"primitives\": [{\"shape\": {\"type\": \"sphere\", \"radius\": -2}}], \"pose\": {}}}".into())).await.unwrap();
    let e = next_of(&mut ws, "error").await;
    assert_eq!(e["error"]["field"], "obstacle.primitives[0].shape.radius");
    ws.send(Message::Text("nope".into())).await.unwrap();
    assert_eq!(
        next_of(&mut ws, "error").await["error"]["code"],
        "malformed_json"
    );
    send(&mut ws, json!({"type": "dance"})).await;
    assert_eq!(next_of(&mut ws, "error").await["error"]["code"], "invalid");
    send(&mut ws, json!({"type": "play"})).await;
    assert_eq!(next_of(&mut ws, "error").await["error"]["code"], "conflict");

    // Every k-th frame.
    send(&mut ws, json!({"type": "subscribe", "every": 2})).await;
    send(&mut ws, json!({"type": "step", "steps": 1})).await;
    send(&mut ws, json!({"type": "step", "steps": 1})).await;
    let f = next_of(&mut ws, "frame").await;
    assert_eq!(f["frame"]["step"], 3);

    // Deletion: the event, then the socket closes.
    let (st, _) = srv.delete(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(st, 204);
    let e = next_of(&mut ws, "event").await;
    assert_eq!(e["event"], "session_deleted");
    assert!(next(&mut ws).await.is_none());
    srv.stop().await;
}

#[tokio::test]
async fn realtime_events_and_play_pause_over_the_socket() {
    let srv = TestServer::plain().await;
    let (_, s) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": scenario(), "paused": true, "speed": 20}),
        )
        .await;
    let id = s["id"].as_str().unwrap().to_string();
    let mut ws = connect(&srv, &id).await;
    next_of(&mut ws, "hello").await;
    send(&mut ws, json!({"type": "play"})).await;
    let e = next_of(&mut ws, "event").await;
    assert_eq!(e["event"], "state_changed");
    assert_eq!(e["detail"]["state"], "playing");
    let a = next_of(&mut ws, "frame").await["frame"]["step"]
        .as_u64()
        .unwrap();
    let b = next_of(&mut ws, "frame").await["frame"]["step"]
        .as_u64()
        .unwrap();
    assert!(b > a);
    send(&mut ws, json!({"type": "pause"})).await;
    loop {
        let m = next(&mut ws).await.unwrap();
        if m["type"] == "event" {
            assert_eq!(m["detail"]["state"], "paused");
            break;
        }
    }
    srv.stop().await;
}

#[tokio::test]
async fn a_hundred_concurrent_subscribers() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let mut sockets = Vec::new();
    for _ in 0..100 {
        let mut ws = connect(&srv, &id).await;
        next_of(&mut ws, "hello").await;
        sockets.push(ws);
    }
    let (_, s) = srv.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(s["subscribers"], 100);
    let (st, _) = srv
        .post(&format!("/api/v1/sessions/{id}/step"), &json!({"steps": 3}))
        .await;
    assert_eq!(st, 200);
    let frames =
        futures_util::future::join_all(sockets.iter_mut().map(|ws| next_of(ws, "frame"))).await;
    for f in &frames {
        assert_eq!(f["frame"]["step"], 2);
        assert_eq!(f["frame"], frames[0]["frame"]);
    }
    drop(sockets);
    // Subscribers are counted out when they leave.
    let mut n = 100;
    for _ in 0..500 {
        n = srv.get(&format!("/api/v1/sessions/{id}")).await.1["subscribers"]
            .as_u64()
            .unwrap();
        if n == 0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert_eq!(n, 0);
    srv.stop().await;
}

#[tokio::test]
async fn subscriber_limit_is_a_429() {
    let srv = TestServer::start(nullspace::server::Config {
        limits: nullspace::server::sessions::Limits {
            max_sessions: 10,
            max_subscribers: 1,
        },
        ..Default::default()
    })
    .await;
    let id = srv.create(scenario(), "lockstep").await;
    let _first = connect(&srv, &id).await;
    let err = tokio_tungstenite::connect_async(srv.ws_url(&id))
        .await
        .unwrap_err();
    match err {
        tokio_tungstenite::tungstenite::Error::Http(r) => assert_eq!(r.status(), 429),
        other => panic!("{other}"),
    }
    let err = tokio_tungstenite::connect_async(srv.ws_url("00000000-0000-4000-8000-000000000000"))
        .await
        .unwrap_err();
    match err {
        tokio_tungstenite::tungstenite::Error::Http(r) => assert_eq!(r.status(), 404),
        other => panic!("{other}"),
    }
    srv.stop().await;
}

#[tokio::test]
async fn a_slow_consumer_gets_the_newest_frame_and_a_missed_count() {
    let srv = TestServer::plain().await;
    let mut sc = scenario();
    sc["duration"] = json!(1000.0);
    let (_, s) = srv
        .post("/api/v1/sessions", &json!({"scenario": sc, "speed": 100}))
        .await;
    let id = s["id"].as_str().unwrap().to_string();
    let mut slow = connect(&srv, &id).await;
    next_of(&mut slow, "hello").await;
    // Do not read for a while: the server keeps at most the newest frame for this subscriber
    // (plus what the socket buffers hold), whatever the number of ticks meanwhile.
    let path = format!("/api/v1/sessions/{id}");
    let start = srv.get(&path).await.1["steps"].as_u64().unwrap();
    for _ in 0..1000 {
        let now = srv.get(&path).await.1["steps"].as_u64().unwrap();
        if now > start + 3000 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    srv.post(&format!("{path}/control"), &json!({"action": "pause"}))
        .await;
    let last = srv.get(&path).await.1["steps"].as_u64().unwrap() - 1;
    // Read what is there: some missed > 0, and it ends with the newest frame.
    let mut missed_total = 0;
    let mut newest = 0;
    while newest < last {
        let m = next(&mut slow).await.expect("frames");
        if m["type"] == "frame" {
            missed_total += m["missed"].as_u64().unwrap();
            newest = m["frame"]["step"].as_u64().unwrap();
        }
    }
    assert_eq!(newest, last);
    assert!(missed_total > 0);
    srv.stop().await;
}
