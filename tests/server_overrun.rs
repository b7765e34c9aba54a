//! Issue #19 item 1, through the real server on 127.0.0.1:0: a long step request no longer
//! holds its session (a GET and a DELETE are answered between its ticks; a cancel or pause
//! stops it and it answers the ticks it took; its progress shows), and a realtime session too
//! heavy for its period says so (`Frame.late`, the overrun metrics, `overrun_started` /
//! `overrun_ended`). The overrun state machine under tokio's paused clock is in
//! `tests/server_pacing.rs`, its arithmetic in `sessions::overrun` and `sessions::clock`.

mod common;

use std::time::{Duration, Instant};

use common::TestServer;
use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

/// Far more than any of these tests lets a step request take.
const ENDLESS: u32 = 100_000;
/// What "answered between ticks" may take on a loaded 2-core host: a chunk (5 ms), a tick
/// (≈ 9 ms on the heaviest session here) and the request itself, with generous slack.
const BETWEEN_TICKS: Duration = Duration::from_millis(500);

/// A scenario of `n` obstacles of `m` spheres each, near enough to the arm to be evaluated:
/// 1000 × 32 takes ≈ 9 ms a tick in the dev build (AMD EPYC, 2 cores), a 400-step request
/// ≈ 3.6 s.
fn heavy(n: usize, m: usize) -> Value {
    let obstacles: Vec<Value> = (0..n)
        .map(|i| {
            let primitives: Vec<Value> = (0..m)
                .map(|j| {
                    json!({"shape": {"type": "sphere", "radius": 0.05},
                           "offset": {"position": [0.01 * j as f64, 0.0, 0.0]}})
                })
                .collect();
            json!({"id": format!("o{i}"), "primitives": primitives,
                   "pose": {"position": [3.0 + 0.01 * i as f64, 3.0, 3.0]}})
        })
        .collect();
    let mut sc = common::scenario();
    sc["obstacles"] = json!(obstacles);
    sc["duration"] = json!(5_000.0);
    sc
}

async fn create(srv: &TestServer, scenario: Value, extra: Value) -> String {
    let mut body = json!({"scenario": scenario});
    body.as_object_mut()
        .unwrap()
        .extend(extra.as_object().unwrap().clone());
    let (s, v) = srv.post("/api/v1/sessions", &body).await;
    assert_eq!(s, 201, "{v}");
    v["id"].as_str().unwrap().to_string()
}

/// A step request of `steps` sent now, answered by the returned task.
fn step(srv: &TestServer, id: &str, steps: u32) -> tokio::task::JoinHandle<(u16, Value)> {
    let client = srv.client.clone();
    let url = srv.url(&format!("/api/v1/sessions/{id}/step"));
    tokio::spawn(async move {
        let r = client
            .post(url)
            .json(&json!({"steps": steps}))
            .send()
            .await
            .expect("step");
        let status = r.status().as_u16();
        (status, r.json().await.expect("json"))
    })
}

/// What a GET of the session takes while nothing runs (its answer holds the whole scenario:
/// megabytes for the heavy ones, so its own cost on a loaded host), the slower of two.
async fn idle_get(srv: &TestServer, id: &str) -> Duration {
    let mut slowest = Duration::ZERO;
    for _ in 0..2 {
        let asked = Instant::now();
        let (s, _) = srv.get(&format!("/api/v1/sessions/{id}")).await;
        assert_eq!(s, 200);
        slowest = slowest.max(asked.elapsed());
    }
    slowest
}

/// Polls the session until its step request has taken at least `ticks`; answers its
/// `stepping`. Every GET is itself answered between ticks: within twice what it takes idle
/// plus [`BETWEEN_TICKS`].
async fn stepping(srv: &TestServer, id: &str, ticks: u64, idle: Duration) -> Value {
    let give_up = Instant::now() + Duration::from_secs(30);
    loop {
        let bound = 2 * idle + BETWEEN_TICKS;
        let asked = Instant::now();
        let (s, v) = tokio::time::timeout(bound, srv.get(&format!("/api/v1/sessions/{id}")))
            .await
            .unwrap_or_else(|_| panic!("a GET during a step: no answer within {bound:?}"));
        let took = asked.elapsed();
        assert_eq!(s, 200, "{v}");
        assert!(
            took < bound,
            "a GET during a step took {took:?} ({idle:?} idle)"
        );
        if v["stepping"]["taken"].as_u64().is_some_and(|t| t >= ticks) {
            return v["stepping"].clone();
        }
        assert!(Instant::now() < give_up, "no progress: {}", v["stepping"]);
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

async fn connect(srv: &TestServer, id: &str) -> Ws {
    let (mut ws, _) = tokio_tungstenite::connect_async(srv.ws_url(id))
        .await
        .expect("connect");
    assert_eq!(next(&mut ws).await["type"], "hello");
    ws
}

async fn next(ws: &mut Ws) -> Value {
    loop {
        let msg = tokio::time::timeout(Duration::from_secs(20), ws.next())
            .await
            .expect("a message within 20 s")
            .expect("open")
            .expect("readable");
        if let Message::Text(t) = msg {
            return serde_json::from_str(&t).expect("json");
        }
    }
}

/// The next `event` named `name` (frames and other events skipped).
async fn next_event(ws: &mut Ws, name: &str) -> Value {
    loop {
        let m = next(ws).await;
        if m["type"] == "event" && m["event"] == name {
            return m;
        }
    }
}

/// A series of `/metrics`, summed over its lines (no labels on these).
async fn metric(srv: &TestServer, name: &str) -> f64 {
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
        .find_map(|l| l.strip_prefix(&format!("{name} ")))
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("{name} in {text}"))
}

/// The measurement: a DELETE sent during a 400-step request on a heavy session was
/// answered after 7.2 s (and a GET after 2.9 s on this host), when the request ended. Now both
/// are answered between two ticks, and the step request answers what it took.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_get_and_a_delete_during_a_long_step_are_answered_between_ticks() {
    let srv = TestServer::plain().await;
    let id = create(&srv, heavy(1000, 32), json!({"mode": "lockstep"})).await;
    let idle = idle_get(&srv, &id).await;
    let started = Instant::now();
    let request = step(&srv, &id, ENDLESS);
    let progress = stepping(&srv, &id, 20, idle).await;
    assert_eq!(progress["requested"], ENDLESS);
    let asked = Instant::now();
    let (s, v) = tokio::time::timeout(BETWEEN_TICKS, srv.delete(&format!("/api/v1/sessions/{id}")))
        .await
        .expect("a DELETE during a step: no answer within the bound");
    let delete_took = asked.elapsed();
    assert_eq!(s, 204, "{v}");
    let (s, answer) = request.await.unwrap();
    assert_eq!(s, 200, "{answer}");
    let taken = answer["taken"].as_u64().unwrap();
    let per_tick = started.elapsed() / taken as u32;
    eprintln!(
        "DELETE answered in {delete_took:?} after {taken} ticks ({per_tick:?} a tick: a 400-step request takes {:?}; a GET {idle:?} idle)",
        per_tick * 400
    );
    assert!(
        delete_took < BETWEEN_TICKS,
        "DELETE during a step took {delete_took:?}"
    );
    assert_eq!(answer["stopped"], "deleted");
    assert_eq!(answer["requested"], ENDLESS);
    assert!((20..u64::from(ENDLESS)).contains(&taken), "{taken}");
    assert_eq!(answer["frame"]["step"], taken - 1);
    let (s, _) = srv.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(s, 404);
    srv.stop().await;
}

/// A cancel stops the step under way and those queued behind it, each answering the ticks it
/// took; progress shows on the stream and in the session; a pause stops a step too, and play
/// is refused while one runs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn cancel_and_pause_stop_a_step_with_the_ticks_it_took() {
    let srv = TestServer::plain().await;
    let id = create(&srv, heavy(200, 32), json!({"mode": "lockstep"})).await;
    let idle = idle_get(&srv, &id).await;
    let mut ws = connect(&srv, &id).await;
    let first = step(&srv, &id, ENDLESS);
    let p = next_event(&mut ws, "step_progress").await;
    assert_eq!(p["detail"]["requested"], ENDLESS);
    assert!(p["detail"]["taken"].as_u64().unwrap() > 0, "{p}");
    let second = step(&srv, &id, 5);
    let give_up = Instant::now() + Duration::from_secs(10);
    while stepping(&srv, &id, 1, idle).await["queued"] != 1 {
        assert!(Instant::now() < give_up, "the second step never queued");
    }
    let (s, cancel) = srv
        .post(&format!("/api/v1/sessions/{id}/step/cancel"), &json!(null))
        .await;
    assert_eq!(s, 200, "{cancel}");
    assert_eq!(cancel["cancelled"], 2);
    let (s, a) = first.await.unwrap();
    assert_eq!(s, 200, "{a}");
    assert_eq!(
        (&a["stopped"], a["requested"].as_u64()),
        (&json!("cancelled"), Some(u64::from(ENDLESS)))
    );
    let taken = a["taken"].as_u64().unwrap();
    assert_eq!(cancel["taken"], taken);
    assert!((1..u64::from(ENDLESS)).contains(&taken), "{a}");
    let (s, b) = second.await.unwrap();
    assert_eq!(
        (s, &b["taken"], &b["stopped"]),
        (200, &json!(0), &json!("cancelled"))
    );
    // The session is where the request stopped; nothing is under way any more.
    let (_, v) = srv.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(v["steps"], taken);
    assert!(v.get("stepping").is_none(), "{}", v["stepping"]);
    let (s, again) = srv
        .post(&format!("/api/v1/sessions/{id}/step/cancel"), &json!(null))
        .await;
    assert_eq!((s, again), (200, json!({"cancelled": 0, "taken": 0})));
    // A short step still runs to its end and answers as before.
    let (s, done) = step(&srv, &id, 3).await.unwrap();
    assert_eq!(
        (s, &done["taken"], &done["stopped"]),
        (200, &json!(3), &Value::Null)
    );
    assert_eq!(done["frame"]["step"], taken + 2);

    // A paused realtime session: play is refused while a step runs, pause stops it.
    let rt = create(&srv, heavy(200, 32), json!({"paused": true})).await;
    let request = step(&srv, &rt, ENDLESS);
    stepping(&srv, &rt, 1, idle).await;
    let control = format!("/api/v1/sessions/{rt}/control");
    let (s, e) = srv.post(&control, &json!({"action": "play"})).await;
    assert_eq!(s, 409, "{e}");
    assert!(
        e["error"]["message"]
            .as_str()
            .unwrap()
            .contains("step request"),
        "{e}"
    );
    let asked = Instant::now();
    let (s, v) = srv.post(&control, &json!({"action": "pause"})).await;
    assert_eq!(s, 200, "{v}");
    assert!(
        asked.elapsed() < BETWEEN_TICKS,
        "pause took {:?}",
        asked.elapsed()
    );
    let (s, a) = request.await.unwrap();
    assert_eq!((s, &a["stopped"]), (200, &json!("paused")));
    assert_eq!(v["steps"], a["taken"]);
    srv.stop().await;
}

/// A realtime session that computes slower than it plays: 200 × 32 spheres (≈ 2 ms a tick)
/// at speed 100 (a tick every 0.1 ms, wakes every 1 ms) falls behind from its first wake.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_realtime_session_too_heavy_for_its_period_reports_its_overrun() {
    let srv = TestServer::plain().await;
    let id = create(&srv, heavy(200, 32), json!({"speed": 100, "paused": true})).await;
    let mut ws = connect(&srv, &id).await;
    let overrun_before = metric(&srv, "nullspace_ticks_overrun_total").await;
    ws.send(Message::Text(json!({"type": "play"}).to_string().into()))
        .await
        .unwrap();
    let started = next_event(&mut ws, "overrun_started").await;
    let d = &started["detail"];
    assert_eq!(d["period"], 0.001, "{started}");
    assert!(d["max_late"].as_f64().unwrap() > 0.001, "{started}");
    assert_eq!(d["ticks"], 1);
    // The frames say how late their tick started.
    let late = loop {
        let m = next(&mut ws).await;
        if m["type"] == "frame" && m["frame"]["late"].as_f64().unwrap() > 0.001 {
            break m["frame"]["late"].as_f64().unwrap();
        }
    };
    assert!(metric(&srv, "nullspace_ticks_overrun_total").await > overrun_before);
    assert!(metric(&srv, "nullspace_sessions_overrun").await >= 1.0);
    assert!(metric(&srv, "nullspace_tick_lateness_seconds_count").await > 0.0);
    // One event at the start, one at the end (here: the pause), however many ticks overran.
    let (s, _) = srv
        .post(
            &format!("/api/v1/sessions/{id}/control"),
            &json!({"action": "pause"}),
        )
        .await;
    assert_eq!(s, 200);
    let mut starts = 0;
    let ended = loop {
        let m = next(&mut ws).await;
        if m["event"] == "overrun_started" {
            starts += 1;
        }
        if m["event"] == "overrun_ended" {
            break m;
        }
    };
    assert_eq!(starts, 0, "a second overrun_started before the end");
    let d = &ended["detail"];
    assert!(d["ticks"].as_u64().unwrap() >= 1, "{ended}");
    assert!(
        d["max_late"].as_f64().unwrap() >= late,
        "{ended} after a frame {late} s late"
    );
    srv.stop().await;
}
