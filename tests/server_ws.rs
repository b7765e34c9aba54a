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
        // A loaded host may make this 1 ms-period session overrun: `overrun_*` events may come.
        if m["type"] == "event" && m["event"] == "state_changed" {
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

/// Sends raw text and returns the `error` the server answers with.
async fn error_for(ws: &mut Ws, text: &str) -> Value {
    ws.send(Message::Text(text.into())).await.expect("send");
    next_of(ws, "error").await["error"].clone()
}

#[tokio::test]
async fn client_messages_are_strict_and_errors_name_the_field() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let mut ws = connect(&srv, &id).await;
    next_of(&mut ws, "hello").await;
    // (code, field) for each message; raw text so that the order of the keys is the test's.
    let cases = [
        // Unknown fields in every type, the unit ones included (accepted before #18).
        (r#"{"type": "pause", "extra": 1}"#, "extra"),
        (r#"{"type": "play", "extra": 1}"#, "extra"),
        (r#"{"type": "reset", "extra": 1}"#, "extra"),
        (r#"{"type": "subscribe", "every": 1, "extra": 1}"#, "extra"),
        (r#"{"type": "step", "steps": 1, "extra": 1}"#, "extra"),
        (
            r#"{"type": "obstacle_delete", "id": "ball", "extra": 1}"#,
            "extra",
        ),
        // A field of another type is refused, not dropped: at the field, or at `type` after it.
        (r#"{"type": "pause", "speed": 2}"#, "speed"),
        (r#"{"speed": 2, "type": "pause"}"#, "type"),
        // Shape errors name the field (they all had field "" before #18).
        (r#"{"type": "step", "steps": "one"}"#, "steps"),
        (r#"{"type": "speed", "speed": [1]}"#, "speed"),
        (r#"{"type": "joints", "q": [0, 0, 0]}"#, "q"),
        (
            r#"{"type": "obstacle_patch", "id": "ball", "pose": {"position": [0, "x", 0]}}"#,
            "pose.position[1]",
        ),
        (
            r#"{"type": "target", "target": {"pose": {}, "motion": {"type": "static", "linear": [1, 0, 0]}}}"#,
            "target.motion.linear",
        ),
        (
            r#"{"type": "obstacle_put", "id": "b", "obstacle": {"primitives": [{"shape": {"type": "sphere", "radius": 1, "semi_axes": [1, 1, 1]}}], "pose": {}}}"#,
            "obstacle.primitives[0].shape.type",
        ),
        (
            r#"{"type": "obstacle_put", "id": "b", "obstacle": {"primitives": [], "pose": {}, "motion": {"type": "static", "linear": [1, 0, 0]}}}"#,
            "obstacle.motion.type",
        ),
        // (`obstacle` is a JSON value until the id is checked, and re-serialised with sorted
        // keys: there, `type` always comes last.)
        // No array for an object, at any depth.
        (r#"["pause"]"#, ""),
        (r#"["speed", 2]"#, ""),
        (r#"{"type": "planner", "planner": [0.3]}"#, "planner"),
        (r#"{"type": "planner", "planner": [null, null]}"#, "planner"),
        (
            r#"{"type": "target", "target": [null, {"type": "static"}]}"#,
            "target",
        ),
        (
            r#"{"type": "obstacle_patch", "id": "ball", "pose": [[1, 2, 3]]}"#,
            "pose",
        ),
        (r#"{"type": "subscribe", "every": 0}"#, "every"),
        (r#"{"type": "dance"}"#, "type"),
        (r#"{"steps": 1}"#, ""),
    ];
    for (text, field) in cases {
        let e = error_for(&mut ws, text).await;
        assert_eq!(e["code"], "invalid", "{text}: {e}");
        assert_eq!(e["field"], field, "{text}: {e}");
    }
    // The socket is still open and the session untouched.
    let (_, s) = srv.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(
        s["scenario"]["planner"]["k_max"],
        scenario_k_max(&srv).await
    );
    assert_eq!(s["steps"], 0);
    srv.stop().await;
}

/// The k_max of a fresh session of the test scenario.
async fn scenario_k_max(srv: &TestServer) -> Value {
    let id = srv.create(scenario(), "lockstep").await;
    srv.get(&format!("/api/v1/sessions/{id}")).await.1["scenario"]["planner"]["k_max"].clone()
}

#[tokio::test]
async fn subscribe_without_every_means_every_frame() {
    // docs/api.md: "every k-th frame (default 1)"; before #18 a missing `every` was an error.
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let mut ws = connect(&srv, &id).await;
    next_of(&mut ws, "hello").await;
    send(&mut ws, json!({"type": "subscribe", "every": 3})).await;
    send(&mut ws, json!({"type": "subscribe"})).await;
    for step in 0..3 {
        send(&mut ws, json!({"type": "step", "steps": 1})).await;
        let m = next(&mut ws).await.expect("a frame");
        assert_eq!(m["type"], "frame", "{m}");
        assert_eq!(m["frame"]["step"], step);
    }
    srv.stop().await;
}

/// `subscribe` with `fields`: that subscriber's frames carry those members of the Frame (and
/// `t`) with the values of the whole Frame, which a second subscriber beside it still gets; an
/// unknown name is an error naming its place; a `subscribe` without `fields` takes whole frames
/// again.
#[tokio::test]
async fn a_subscription_with_fields_gets_those_members_only() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let (mut lean, mut whole) = (connect(&srv, &id).await, connect(&srv, &id).await);
    next_of(&mut lean, "hello").await;
    next_of(&mut whole, "hello").await;
    let e = error_for(
        &mut lean,
        r#"{"type": "subscribe", "fields": ["q", "speed"]}"#,
    )
    .await;
    assert_eq!(e["field"], "fields[1]", "{e}");
    assert!(e["message"].as_str().unwrap().contains("qdot"), "{e}");
    let fields = ["q", "qdot", "d_min", "late"];
    send(&mut lean, json!({"type": "subscribe", "fields": fields})).await;
    for step in 0..3 {
        send(&mut lean, json!({"type": "step", "steps": 1})).await;
        let m = next_of(&mut lean, "frame").await;
        let full = next_of(&mut whole, "frame").await;
        assert_eq!(full["frame"]["step"], step);
        let f = m["frame"].as_object().unwrap();
        let mut keys: Vec<&str> = f.keys().map(String::as_str).collect();
        keys.sort_unstable();
        assert_eq!(keys, ["d_min", "late", "q", "qdot", "t"], "{m}");
        for k in keys {
            assert_eq!(f[k], full["frame"][k], "{k}");
        }
    }
    send(&mut lean, json!({"type": "subscribe"})).await;
    send(&mut lean, json!({"type": "step", "steps": 1})).await;
    let m = next_of(&mut lean, "frame").await;
    assert_eq!(m["frame"]["step"], 3);
    assert!(m["frame"]["safety"].is_object(), "whole again: {m}");
    srv.stop().await;
}

/// The close frame the server ends with (`None` if the stream ended without one).
async fn close_frame(ws: &mut Ws) -> Option<(u16, String)> {
    loop {
        let msg = tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .expect("the server closes within 20 s")?;
        match msg {
            Ok(Message::Close(Some(f))) => return Some((f.code.into(), f.reason.to_string())),
            Ok(Message::Close(None)) => return Some((1005, String::new())),
            Ok(_) => continue,
            Err(_) => return None,
        }
    }
}

#[tokio::test]
async fn an_oversize_message_is_closed_with_1009_and_a_reason() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let mut ws = connect(&srv, &id).await;
    next_of(&mut ws, "hello").await;
    let big = format!(
        "{{\"type\": \"obstacle_delete\", \"id\": \"{}\"}}",
        "x".repeat(nullspace::server::ws::MAX_MESSAGE_BYTES)
    );
    ws.send(Message::Text(big.into())).await.expect("send");
    let (code, reason) = close_frame(&mut ws)
        .await
        .expect("a close frame, not a bare 1006");
    assert_eq!(code, 1009);
    assert!(reason.contains("1048576"), "{reason}");
    srv.stop().await;
}

#[tokio::test]
async fn a_client_close_is_answered_with_a_close_frame() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let mut ws = connect(&srv, &id).await;
    next_of(&mut ws, "hello").await;
    ws.close(Some(tokio_tungstenite::tungstenite::protocol::CloseFrame {
        code: tokio_tungstenite::tungstenite::protocol::frame::coding::CloseCode::Normal,
        reason: "bye".into(),
    }))
    .await
    .expect("close");
    let (code, _) = close_frame(&mut ws)
        .await
        .expect("the server's close frame");
    assert_eq!(code, 1000);
    // The subscriber is counted out.
    let path = format!("/api/v1/sessions/{id}");
    for _ in 0..500 {
        if srv.get(&path).await.1["subscribers"] == 0 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    assert_eq!(srv.get(&path).await.1["subscribers"], 0);
    srv.stop().await;
}

#[tokio::test]
async fn a_deleted_session_closes_with_1000() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let mut ws = connect(&srv, &id).await;
    next_of(&mut ws, "hello").await;
    srv.delete(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(next_of(&mut ws, "event").await["event"], "session_deleted");
    let (code, reason) = close_frame(&mut ws).await.expect("a close frame");
    assert_eq!((code, reason.as_str()), (1000, "session deleted"));
    srv.stop().await;
}

#[tokio::test]
async fn events_a_slow_subscriber_missed_are_counted() {
    // Before #18, events more than 64 behind were dropped without notice.
    let srv = TestServer::plain().await;
    let mut sc = scenario();
    sc["duration"] = json!(1000.0);
    let (_, s) = srv
        .post("/api/v1/sessions", &json!({"scenario": sc, "speed": 100}))
        .await;
    let id = s["id"].as_str().unwrap().to_string();
    let mut slow = connect(&srv, &id).await;
    next_of(&mut slow, "hello").await;
    // Do not read, but answer every ping ahead (a pong of the last frame there will ever be):
    // the server takes its frames as taken, they fill the socket's buffers and its send side
    // waits on them.
    slow.send(Message::Pong(u64::MAX.to_be_bytes().to_vec().into()))
        .await
        .expect("pong");
    let path = format!("/api/v1/sessions/{id}");
    let start = srv.get(&path).await.1["steps"].as_u64().unwrap();
    for _ in 0..3000 {
        let now = srv.get(&path).await.1["steps"].as_u64().unwrap();
        if now > start + 30000 {
            break;
        }
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // Meanwhile 200 events (each patch is one obstacles_changed), more than the queue of 64.
    for i in 0..200 {
        let (st, _) = srv
            .patch(
                &format!("{path}/obstacles/ball"),
                &json!({"pose": {"position": [0.0, 4.1, 2.6 + f64::from(i) * 1e-3]}}),
            )
            .await;
        assert_eq!(st, 200);
    }
    srv.post(&format!("{path}/control"), &json!({"action": "pause"}))
        .await;
    // Read: every event is either received or counted in a `lagged` message.
    let (mut received, mut missed) = (0u64, 0u64);
    while received + missed < 200 {
        let m = next(&mut slow).await.expect("messages");
        match m["type"].as_str() {
            Some("event") if m["event"] == "obstacles_changed" => received += 1,
            Some("lagged") => missed += m["missed_events"].as_u64().unwrap(),
            _ => {}
        }
    }
    assert!(missed > 0, "the test did not make the subscriber lag");
    srv.stop().await;
}

/// Every object schema under `value` (not through `$ref`), with its path.
fn object_schemas<'a>(
    value: &'a serde_yaml::Value,
    path: String,
    out: &mut Vec<(String, &'a serde_yaml::Value)>,
) {
    if let Some(map) = value.as_mapping() {
        if map.get("type").and_then(|t| t.as_str()) == Some("object") {
            out.push((path.clone(), value));
        }
        for (k, v) in map {
            let k = k.as_str().unwrap_or_default();
            if !matches!(k, "const" | "default" | "examples" | "description") {
                object_schemas(v, format!("{path}/{k}"), out);
            }
        }
    }
}

#[test]
fn asyncapi_messages_and_payloads_are_named() {
    // Model generators name an untitled inline schema `AnonymousSchema_<n>` (#18).
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/api/asyncapi.yaml")).unwrap();
    let doc: serde_yaml::Value = serde_yaml::from_str(&text).expect("valid YAML");
    let messages = doc["components"]["messages"].as_mapping().unwrap();
    for (key, m) in messages {
        let key = key.as_str().unwrap();
        assert_eq!(
            m["name"].as_str(),
            Some(key),
            "message {key} lacks its name"
        );
        assert!(m["title"].as_str().is_some(), "message {key} lacks a title");
        let payload = m["payload"]["$ref"].as_str().unwrap_or_default();
        let schema = payload
            .strip_prefix("#/components/schemas/")
            .unwrap_or_else(|| {
                panic!("message {key}: the payload is not a named schema of components/schemas")
            });
        assert!(
            doc["components"]["schemas"].get(schema).is_some(),
            "{key}: no schema {schema}"
        );
    }
    let mut objects = Vec::new();
    object_schemas(&doc["components"]["schemas"], String::new(), &mut objects);
    assert!(objects.len() > messages.len());
    for (path, o) in objects {
        assert!(
            o["title"].as_str().is_some(),
            "components/schemas{path}: untitled object"
        );
    }
    // The client messages are as strict as the server: no field besides those listed.
    for t in nullspace::server::messages::CLIENT_MESSAGE_TYPES {
        let name = messages.get(t).unwrap()["payload"]["$ref"]
            .as_str()
            .unwrap();
        let schema =
            &doc["components"]["schemas"][name.trim_start_matches("#/components/schemas/")];
        assert_eq!(schema["additionalProperties"].as_bool(), Some(false), "{t}");
    }
}

/// Session time now (`t` of `GET /sessions/{id}`): the present a frame's age is measured against.
async fn session_t(srv: &TestServer, id: &str) -> f64 {
    srv.get(&format!("/api/v1/sessions/{id}")).await.1["t"]
        .as_f64()
        .expect("t")
}

/// What one reader saw: frames, their largest age (session t − frame t when it took them, s),
/// and whether every frame's `missed` accounts for the steps between it and the one before.
#[derive(Debug, Default)]
struct Taken {
    frames: u64,
    missed: u64,
    max_age_s: f64,
    missed_accounts: bool,
}

/// Takes frames from `ws` until `until`, one every `pause` (`Duration::ZERO`: as fast as they
/// come), measuring each one's age against the session's present.
async fn take_frames(
    srv: &TestServer,
    id: &str,
    ws: &mut Ws,
    pause: Duration,
    until: tokio::time::Instant,
) -> Taken {
    let mut taken = Taken {
        missed_accounts: true,
        ..Taken::default()
    };
    let mut last_step: Option<u64> = None;
    while tokio::time::Instant::now() < until {
        let m = next_of(ws, "frame").await;
        let now_t = session_t(srv, id).await;
        let step = m["frame"]["step"].as_u64().expect("step");
        let missed = m["missed"].as_u64().expect("missed");
        let age = now_t - m["frame"]["t"].as_f64().expect("t");
        taken.max_age_s = taken.max_age_s.max(age);
        if let Some(last) = last_step
            && step != last + missed + 1
        {
            taken.missed_accounts = false;
        }
        last_step = Some(step);
        taken.frames += 1;
        taken.missed += missed;
        tokio::time::sleep(pause).await;
    }
    taken
}

/// Issue #19 item 3: a reader slower than the session, and one that stalls, get frames no older
/// than the bound (two periods, 20 ms at 100 Hz) plus a generous slack for a loaded host; what
/// they skipped is in `missed`. Before the fix they read from a backlog in the socket buffers:
/// the slow reader fell seconds behind, the stalled one read three seconds of old frames.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn slow_and_stalled_readers_get_fresh_frames() {
    const BOUND_PLUS_SLACK_S: f64 = 0.02 + 0.25;
    let srv = TestServer::plain().await;
    let mut sc = scenario();
    sc["duration"] = json!(1000.0);
    let (_, s) = srv
        .post("/api/v1/sessions", &json!({"scenario": sc, "speed": 1}))
        .await;
    let id = s["id"].as_str().unwrap().to_string();
    let mut slow = connect(&srv, &id).await;
    let mut stalled = connect(&srv, &id).await;
    let hello = next_of(&mut slow, "hello").await;
    assert_eq!(
        hello["session"]["scenario"]["planner"]["dt"], 0.01,
        "100 Hz"
    );
    next_of(&mut stalled, "hello").await;
    let metrics_before = dropped_total(&srv).await;
    let start = tokio::time::Instant::now();
    let end = start + Duration::from_secs(6);
    let slow_task = take_frames(&srv, &id, &mut slow, Duration::from_millis(33), end);
    let stalled_task = async {
        // One frame, then nothing for 3 s, then read as fast as frames come.
        next_of(&mut stalled, "frame").await;
        tokio::time::sleep(Duration::from_secs(3)).await;
        take_frames(&srv, &id, &mut stalled, Duration::ZERO, end).await
    };
    let (slow_seen, stalled_seen) = tokio::join!(slow_task, stalled_task);
    for (who, seen) in [("slow", &slow_seen), ("stalled", &stalled_seen)] {
        assert!(seen.frames > 10, "{who}: {seen:?}");
        assert!(
            seen.max_age_s < BOUND_PLUS_SLACK_S,
            "{who}: a frame {:.3} s old: {seen:?}",
            seen.max_age_s
        );
        assert!(seen.missed_accounts, "{who}: {seen:?}");
    }
    // 6 s at 100 Hz and 30 reads a second: most frames were skipped, and counted.
    assert!(slow_seen.missed > 200, "{slow_seen:?}");
    assert!(stalled_seen.missed > 200, "{stalled_seen:?}");
    assert!(dropped_total(&srv).await >= metrics_before + slow_seen.missed + stalled_seen.missed);
    srv.stop().await;
}

/// `nullspace_frames_dropped_total` of `/metrics`.
async fn dropped_total(srv: &TestServer) -> u64 {
    let text = srv
        .client
        .get(srv.url("/metrics"))
        .send()
        .await
        .expect("metrics")
        .text()
        .await
        .expect("text");
    text.lines()
        .find_map(|l| l.strip_prefix("nullspace_frames_dropped_total "))
        .and_then(|v| v.parse::<f64>().ok())
        .expect("nullspace_frames_dropped_total") as u64
}

/// The next frame message, skipping events.
async fn next_frame(ws: &mut Ws) -> Value {
    next_of(ws, "frame").await
}

/// An obstacle update between two realtime ticks is answered at once by a re-plan frame (the
/// next tick planned now): it shows the obstacle where the update put it, at the session's
/// current time, and the tick, when due, publishes the same step with the same Θ̇. The ticks
/// here are 1 s apart, so only a re-plan can answer within that; the latency is printed, not
/// asserted.
#[tokio::test]
async fn an_obstacle_update_is_answered_by_a_replan_frame_before_the_tick() {
    let srv = TestServer::plain().await;
    let (_, s) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": scenario(), "paused": true, "speed": 0.01}),
        )
        .await;
    let id = s["id"].as_str().unwrap().to_string();
    let mut ws = connect(&srv, &id).await;
    next_of(&mut ws, "hello").await;
    send(&mut ws, json!({"type": "play"})).await;
    let first = next_frame(&mut ws).await;
    assert!(first.get("replan").is_none(), "a tick's frame: {first}");
    let step = first["frame"]["step"].as_u64().unwrap();

    let sent = std::time::Instant::now();
    send(
        &mut ws,
        json!({"type": "obstacle_patch", "id": "ball", "pose": {"position": [0.25, 3.5, 2.6]}}),
    )
    .await;
    let replan = next_frame(&mut ws).await;
    eprintln!(
        "update → re-plan frame: {:.3} ms",
        sent.elapsed().as_secs_f64() * 1e3
    );
    assert_eq!(replan["replan"], true, "{replan}");
    assert_eq!(replan["missed"], 0);
    let f = &replan["frame"];
    assert_eq!(f["step"].as_u64(), Some(step + 1), "the next tick's step");
    assert_eq!(f["obstacles"]["ball"]["position"], json!([0.25, 3.5, 2.6]));
    assert!(f["clearance"]["ball"].as_f64().is_some(), "{f}");
    assert_eq!(f["late"], 0.0);

    // The tick, when due, plans the same instant again: the frame that counts.
    let tick = next_frame(&mut ws).await;
    assert!(tick.get("replan").is_none(), "{tick}");
    assert_eq!(tick["missed"], 0);
    assert_eq!(tick["frame"]["step"], f["step"]);
    assert_eq!(tick["frame"]["qdot"], f["qdot"]);
    assert_eq!(tick["frame"]["obstacles"]["ball"], f["obstacles"]["ball"]);
    assert_eq!(tick["frame"]["clearance"], f["clearance"]);

    // A subscriber at a tenth of the rate still gets the answer to its update at once.
    send(&mut ws, json!({"type": "subscribe", "every": 10})).await;
    send(
        &mut ws,
        json!({"type": "obstacle_patch", "id": "ball", "pose": {"position": [0.5, 3.5, 2.6]}}),
    )
    .await;
    let replan = next_frame(&mut ws).await;
    assert_eq!(replan["replan"], true, "{replan}");
    assert_eq!(
        replan["frame"]["obstacles"]["ball"]["position"],
        json!([0.5, 3.5, 2.6])
    );
    let session = srv.get(&format!("/api/v1/sessions/{id}")).await.1;
    assert_eq!(
        session["frame"]["step"].as_u64(),
        replan["frame"]["step"].as_u64().map(|s| s - 1),
        "GET answers the last tick's frame; the re-plan is the stream's"
    );
    srv.stop().await;
}
