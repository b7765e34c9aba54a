//! REST through the real interface: a server on 127.0.0.1:0, reqwest.

mod common;

use common::{TestServer, example, scenario};
use nullspace::server::Config;
use nullspace::server::sessions::Limits;
use serde_json::{Value, json};

fn assert_error(status: u16, body: &Value, want_status: u16, code: &str) {
    assert_eq!(status, want_status, "{body}");
    assert_eq!(body["error"]["code"], code, "{body}");
    assert!(body["error"]["message"].is_string(), "{body}");
}

#[tokio::test]
async fn lifecycle_create_list_get_step_delete() {
    let srv = TestServer::plain().await;
    let r = srv
        .client
        .post(srv.url("/api/v1/sessions"))
        .json(&json!({"scenario": scenario(), "mode": "lockstep"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let location = r.headers()["location"].to_str().unwrap().to_string();
    let s: Value = r.json().await.unwrap();
    let id = s["id"].as_str().unwrap();
    assert_eq!(location, format!("/api/v1/sessions/{id}"));
    assert_eq!(s["mode"], "lockstep");
    assert_eq!(s["state"], "paused");
    assert_eq!(s["frame"], Value::Null);
    assert_eq!(s["links"].as_array().unwrap().len(), 5);
    let n_key = s["key_points"].as_array().unwrap().len();

    let (st, list) = srv.get("/api/v1/sessions").await;
    assert_eq!(st, 200);
    assert_eq!(list["sessions"][0]["id"], id);
    assert!(list["sessions"][0].get("scenario").is_none());

    let (st, step) = srv
        .post(&format!("/api/v1/sessions/{id}/step"), &json!({"steps": 5}))
        .await;
    assert_eq!(st, 200, "{step}");
    let f = &step["frame"];
    assert_eq!(f["step"], 4);
    assert_eq!(f["key_points"].as_array().unwrap().len(), n_key);
    assert_eq!(f["link_points"].as_array().unwrap().len(), 6);

    let (st, got) = srv.get(&location).await;
    assert_eq!(st, 200);
    assert_eq!(got["steps"], 5);
    assert_eq!(&got["frame"], f);

    let (st, _) = srv.delete(&location).await;
    assert_eq!(st, 204);
    let (st, body) = srv.get(&location).await;
    assert_error(st, &body, 404, "not_found");
    srv.stop().await;
}

#[tokio::test]
async fn realtime_play_pause_reset_and_step_conflict() {
    let srv = TestServer::plain().await;
    let (st, s) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": scenario(), "speed": 10.0}),
        )
        .await;
    assert_eq!(st, 201);
    let id = s["id"].as_str().unwrap().to_string();
    assert_eq!(s["state"], "playing");
    let path = format!("/api/v1/sessions/{id}");
    // It advances by itself (bounded polling, no timing assertion).
    let mut steps = 0;
    for _ in 0..200 {
        steps = srv.get(&path).await.1["steps"].as_u64().unwrap();
        if steps > 3 {
            break;
        }
        tokio::time::sleep(std::time::Duration::from_millis(20)).await;
    }
    assert!(steps > 3);
    let (st, body) = srv
        .post(&format!("{path}/step"), &json!({"steps": 1}))
        .await;
    assert_error(st, &body, 409, "conflict");
    let (st, s) = srv
        .post(&format!("{path}/control"), &json!({"action": "pause"}))
        .await;
    assert_eq!(st, 200);
    assert_eq!(s["state"], "paused");
    let (st, _) = srv
        .post(&format!("{path}/step"), &json!({"steps": 2}))
        .await;
    assert_eq!(st, 200);
    let (st, s) = srv
        .post(&format!("{path}/control"), &json!({"action": "reset"}))
        .await;
    assert_eq!(st, 200);
    assert_eq!(s["steps"], 0);
    assert_eq!(s["frame"], Value::Null);
    srv.stop().await;
}

#[tokio::test]
async fn obstacle_update_shows_in_the_next_frame() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let p = format!("/api/v1/sessions/{id}");
    srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    // PATCH the pose: the next frame has it.
    let (st, o) = srv
        .patch(
            &format!("{p}/obstacles/ball"),
            &json!({"pose": {"position": [1.0, 2.0, 3.0]}}),
        )
        .await;
    assert_eq!(st, 200, "{o}");
    assert_eq!(o["obstacle"]["pose"]["position"], json!([1.0, 2.0, 3.0]));
    let (_, step) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    assert_eq!(
        step["frame"]["obstacles"]["ball"]["position"],
        json!([1.0, 2.0, 3.0])
    );
    // PUT a new one (id omitted): 201, then 200 on replace; it is in the next frame.
    let new = json!({"primitives": [{"shape": {"type": "cuboid", "half_extents": [0.2, 0.2, 0.2]}}], "pose": {"position": [2.0, 2.0, 2.0]}});
    let (st, o) = srv.put(&format!("{p}/obstacles/box"), &new).await;
    assert_eq!(st, 201, "{o}");
    assert_eq!(o["obstacle"]["id"], "box");
    let (st, _) = srv.put(&format!("{p}/obstacles/box"), &new).await;
    assert_eq!(st, 200);
    let (_, step) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    assert!(step["frame"]["d_hat"]["box"].is_number());
    assert_eq!(
        step["frame"]["obstacles"]["box"]["position"],
        json!([2.0, 2.0, 2.0])
    );
    // DELETE: gone from the next frame and from the configuration.
    let (st, _) = srv.delete(&format!("{p}/obstacles/box")).await;
    assert_eq!(st, 204);
    let (_, step) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    assert!(step["frame"]["d_hat"].get("box").is_none());
    let (_, s) = srv.get(&p).await;
    assert_eq!(s["scenario"]["obstacles"].as_array().unwrap().len(), 1);
    // Target, planner, joints.
    let (st, s) = srv
        .put(
            &format!("{p}/target"),
            &json!({"pose": {"position": [0.5, 0.5, 5.0]}}),
        )
        .await;
    assert_eq!(st, 200);
    assert_eq!(
        s["scenario"]["target"]["pose"]["position"],
        json!([0.5, 0.5, 5.0])
    );
    let (st, s) = srv
        .patch(
            &format!("{p}/planner"),
            &json!({"k_max": 0.3, "sampling": "paper"}),
        )
        .await;
    assert_eq!(st, 200, "{s}");
    assert_eq!(s["scenario"]["planner"]["k_max"], 0.3);
    assert_eq!(s["key_points"].as_array().unwrap().len(), 10);
    let q = [0.1, 1.0, 0.0, -1.4, 0.0, -0.8, 1.5];
    let (st, _) = srv.put(&format!("{p}/joints"), &json!({"q": q})).await;
    assert_eq!(st, 202);
    let (_, step) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    assert_eq!(step["frame"]["q"], json!(q));
    assert_eq!(step["frame"]["target"]["position"], json!([0.5, 0.5, 5.0]));
    assert_eq!(step["frame"]["key_points"].as_array().unwrap().len(), 10);
    srv.stop().await;
}

#[tokio::test]
async fn pose_only_patch_estimates_the_twist() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let p = format!("/api/v1/sessions/{id}/obstacles/ball");
    srv.patch(
        &p,
        &json!({"pose": {"position": [0.0, 4.0, 2.0]}, "t": 1.0}),
    )
    .await;
    let (st, o) = srv
        .patch(
            &p,
            &json!({"pose": {"position": [0.5, 4.0, 2.0]}, "t": 3.0}),
        )
        .await;
    assert_eq!(st, 200);
    let lin = o["obstacle"]["motion"]["linear"].as_array().unwrap();
    assert!((lin[0].as_f64().unwrap() - 0.25).abs() < 1e-12, "{o}");
    srv.stop().await;
}

/// A twist without a pose sets a waypoint obstacle off from where its waypoints have brought
/// it; the session's scenario, which holds that pose, is still one the server takes (so that a
/// snapshot of it restores).
#[tokio::test]
async fn a_twist_sets_a_waypoint_obstacle_off_and_the_scenario_stays_valid() {
    let srv = TestServer::plain().await;
    let mut sc = scenario();
    sc["obstacles"].as_array_mut().unwrap().push(json!({
        "id": "wp",
        "primitives": [{"shape": {"type": "sphere", "radius": 0.2}}],
        "motion": {"type": "waypoints", "waypoints": [
            {"t": 0, "pose": {"position": [1, 4, 3]}}, {"t": 5, "pose": {"position": [2, 4, 3]}}]}
    }));
    let id = srv.create(sc, "lockstep").await;
    let p = format!("/api/v1/sessions/{id}");
    srv.post(&format!("{p}/step"), &json!({"steps": 100})).await;
    let (st, o) = srv
        .patch(
            &format!("{p}/obstacles/wp"),
            &json!({"twist": {"linear": [0.0, 0.0, 0.5]}}),
        )
        .await;
    assert_eq!(st, 200, "{o}");
    let position = &o["obstacle"]["pose"]["position"];
    for (got, want) in [(0, 1.2), (1, 4.0), (2, 3.0)] {
        assert!(
            (position[got].as_f64().unwrap() - want).abs() < 1e-12,
            "{o}"
        );
    }
    let (_, step) = srv.post(&format!("{p}/step"), &json!({"steps": 11})).await;
    let z = step["frame"]["obstacles"]["wp"]["position"][2]
        .as_f64()
        .unwrap();
    assert!((z - 3.05).abs() < 1e-12, "{step}");
    let (_, session) = srv.get(&p).await;
    let (st, again) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": session["scenario"], "mode": "lockstep"}),
        )
        .await;
    assert_eq!(st, 201, "{again}");
    srv.stop().await;
}

#[tokio::test]
async fn lockstep_sessions_are_deterministic() {
    let srv = TestServer::plain().await;
    let a = srv.create(example("stress-crossing"), "lockstep").await;
    let b = srv.create(example("stress-crossing"), "lockstep").await;
    for (n, patch) in [(50, true), (30, false), (20, false)] {
        let mut frames = Vec::new();
        for id in [&a, &b] {
            if patch {
                srv.patch(
                    &format!("/api/v1/sessions/{id}/obstacles/sphere"),
                    &json!({"twist": {"linear": [0.01, -0.02, 0.0]}}),
                )
                .await;
            }
            let r = srv
                .client
                .post(srv.url(&format!("/api/v1/sessions/{id}/step")))
                .json(&json!({"steps": n}))
                .send()
                .await
                .unwrap();
            frames.push(r.text().await.unwrap());
        }
        assert_eq!(frames[0], frames[1]);
    }
    srv.stop().await;
}

#[tokio::test]
async fn every_error_class() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let p = format!("/api/v1/sessions/{id}");

    // 400: not JSON, wrong content type.
    let r = srv
        .client
        .post(srv.url("/api/v1/sessions"))
        .header("content-type", "application/json")
        .body("{not json")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 400);
    let b: Value = r.json().await.unwrap();
    assert_eq!(b["error"]["code"], "malformed_json");
    let r = srv
        .client
        .post(srv.url("/api/v1/sessions"))
        .header("content-type", "text/plain")
        .body("{}")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 400);

    // 422: unknown field, with its path.
    let mut sc = scenario();
    sc["planner"] = json!({"kmax": 1});
    let (st, b) = srv.post("/api/v1/sessions", &json!({"scenario": sc})).await;
    assert_error(st, &b, 422, "invalid");
    assert!(
        b["error"]["field"]
            .as_str()
            .unwrap()
            .starts_with("scenario.planner"),
        "{b}"
    );
    // 422: validation with the JSON path.
    let mut sc = scenario();
    sc["obstacles"][0]["primitives"][0]["shape"]["radius"] = json!(-1);
    let (st, b) = srv.post("/api/v1/sessions", &json!({"scenario": sc})).await;
    assert_error(st, &b, 422, "invalid");
    assert_eq!(
        b["error"]["field"],
        "scenario.obstacles[0].primitives[0].shape.radius"
    );
    // 422: non-finite (1e999 reads as out of range), naming the field.
    for (path, body) in [
        ("/api/v1/sessions".to_string(), r#"{"scenario": {"name": "x", "initial_joints": [0,0,0,0,0,0,1e999], "target": {"pose": {}}, "duration": 1}}"#.to_string()),
        (format!("{p}/obstacles/ball"), r#"{"pose": {"position": [1e999, 0, 0]}}"#.to_string()),
        (format!("{p}/joints"), r#"{"q": [0, 0, -1e999, 0, 0, 0, 0]}"#.to_string()),
    ] {
        let method = if path.ends_with("sessions") { reqwest::Method::POST } else if path.ends_with("joints") { reqwest::Method::PUT } else { reqwest::Method::PATCH };
        let r = srv.client.request(method, srv.url(&path)).header("content-type", "application/json").body(body).send().await.unwrap();
        assert_eq!(r.status(), 422, "{path}");
        let b: Value = r.json().await.unwrap();
        assert_eq!(b["error"]["code"], "invalid");
        let field = b["error"]["field"].as_str().unwrap();
        assert!(field.contains("initial_joints[6]") || field.contains("position[0]") || field == "q[2]", "{b}");
    }
    // 422: absurd sizes and speeds.
    let (st, b) = srv
        .put(
            &format!("{p}/obstacles/huge"),
            &json!({"primitives": [{"shape": {"type": "sphere", "radius": 1e12}}], "pose": {}}),
        )
        .await;
    assert_error(st, &b, 422, "invalid");
    assert_eq!(b["error"]["field"], "primitives[0].shape.radius");
    let (st, b) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": scenario(), "speed": 1000}),
        )
        .await;
    assert_error(st, &b, 422, "invalid");
    assert_eq!(b["error"]["field"], "speed");
    let (st, b) = srv.post(&format!("{p}/step"), &json!({"steps": 0})).await;
    assert_error(st, &b, 422, "invalid");
    let (st, b) = srv
        .post(&format!("{p}/step"), &json!({"steps": 1000001}))
        .await;
    assert_error(st, &b, 422, "invalid");
    let (st, b) = srv
        .put(
            &format!("{p}/obstacles/other"),
            &json!({"id": "ball", "primitives": []}),
        )
        .await;
    assert_error(st, &b, 422, "invalid");
    assert_eq!(b["error"]["field"], "id");

    // 404: unknown ids, routes, examples.
    for path in [
        "/api/v1/sessions/00000000-0000-4000-8000-000000000000".to_string(),
        "/api/v1/sessions/not-a-uuid".to_string(),
        "/api/v1/nothing".to_string(),
        "/api/v1/examples/nope".to_string(),
    ] {
        let (st, b) = srv.get(&path).await;
        assert_error(st, &b, 404, "not_found");
    }
    let (st, b) = srv.delete(&format!("{p}/obstacles/nope")).await;
    assert_error(st, &b, 404, "not_found");
    let (st, b) = srv
        .patch(&format!("{p}/obstacles/nope"), &json!({"twist": {}}))
        .await;
    assert_error(st, &b, 404, "not_found");

    // 409: play on lockstep.
    let (st, b) = srv
        .post(&format!("{p}/control"), &json!({"action": "play"}))
        .await;
    assert_error(st, &b, 409, "conflict");

    // 413: over 4 MiB.
    let big = format!("{{\"name\": \"{}\"}}", "x".repeat(5 << 20));
    let r = srv
        .client
        .post(srv.url("/api/v1/sessions"))
        .header("content-type", "application/json")
        .body(big)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 413);
    let b: Value = r.json().await.unwrap();
    assert_eq!(b["error"]["code"], "payload_too_large");

    // The session is unharmed.
    let (st, _) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    assert_eq!(st, 200);
    srv.stop().await;
}

#[tokio::test]
async fn session_limit_is_a_429() {
    let srv = TestServer::start(Config {
        limits: Limits {
            max_sessions: 2,
            max_subscribers: 256,
        },
        ..Config::default()
    })
    .await;
    srv.create(scenario(), "lockstep").await;
    srv.create(scenario(), "lockstep").await;
    let (st, b) = srv
        .post("/api/v1/sessions", &json!({"scenario": scenario()}))
        .await;
    assert_error(st, &b, 429, "too_many");
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn concurrent_creates_at_the_limit_pass_it_exactly() {
    // The limit's check and the insert are one critical section: of 40 creates racing for 5
    // places exactly 5 are made, the rest are the same 429 a create over the limit gets.
    const LIMIT: usize = 5;
    let srv = std::sync::Arc::new(
        TestServer::start(Config {
            limits: Limits {
                max_sessions: LIMIT,
                max_subscribers: 256,
            },
            ..Config::default()
        })
        .await,
    );
    let barrier = std::sync::Arc::new(tokio::sync::Barrier::new(40));
    let tasks: Vec<_> = (0..40)
        .map(|_| {
            let (srv, barrier) = (srv.clone(), barrier.clone());
            tokio::spawn(async move {
                barrier.wait().await;
                srv.post(
                    "/api/v1/sessions",
                    &json!({"scenario": scenario(), "mode": "lockstep"}),
                )
                .await
            })
        })
        .collect();
    let mut created = 0;
    for t in tasks {
        let (st, b) = t.await.unwrap();
        if st == 201 {
            created += 1;
        } else {
            assert_error(st, &b, 429, "too_many");
            assert_eq!(b["error"]["message"], format!("at most {LIMIT} sessions"));
        }
    }
    assert_eq!(created, LIMIT);
    let (_, list) = srv.get("/api/v1/sessions").await;
    let ids: Vec<String> = list["sessions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|s| s["id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(ids.len(), LIMIT);
    // A deletion gives its place back, once.
    let (st, _) = srv.delete(&format!("/api/v1/sessions/{}", ids[0])).await;
    assert_eq!(st, 204);
    let body = json!({"scenario": scenario(), "mode": "lockstep"});
    assert_eq!(srv.post("/api/v1/sessions", &body).await.0, 201);
    let (st, b) = srv.post("/api/v1/sessions", &body).await;
    assert_error(st, &b, 429, "too_many");
    std::sync::Arc::try_unwrap(srv)
        .ok()
        .expect("no clone left")
        .stop()
        .await;
}

/// The frames and summary steps of a local run of `scenario`, as JSON values.
fn local_run(scenario: &Value) -> (Vec<Value>, u64) {
    let sc: nullspace::sim::Scenario = serde_json::from_value(scenario.clone()).unwrap();
    let mut sim = nullspace::sim::Simulation::new(&sc).unwrap();
    let mut frames = Vec::new();
    let (summary, _) = nullspace::sim::output::run_to_end(
        &mut sim,
        sc.planner.avoidance,
        |f| {
            frames.push(serde_json::to_value(f).unwrap());
            Ok(())
        },
        |_, _| {},
    )
    .unwrap();
    (frames, summary.steps)
}

#[tokio::test]
async fn simulate_streams_the_frames_of_a_local_run_as_json_and_json_lines() {
    let srv = TestServer::plain().await;
    let mut sc = scenario();
    sc["duration"] = json!(0.3);
    let (frames, steps) = local_run(&sc);
    let (st, out) = srv.post("/api/v1/simulate", &sc).await;
    assert_eq!(st, 200);
    assert_eq!(out["frames"].as_array().unwrap(), &frames);
    assert_eq!(out["summary"]["steps"], steps);
    let r = srv
        .client
        .post(srv.url("/api/v1/simulate"))
        .header("accept", "application/x-ndjson")
        .json(&sc)
        .send()
        .await
        .unwrap();
    assert_eq!(r.headers()["content-type"], "application/x-ndjson");
    let text = r.text().await.unwrap();
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), frames.len() + 2);
    assert_eq!(lines[0]["header"]["steps"], steps, "{}", lines[0]);
    assert_eq!(
        lines[0]["header"]["key_points"].as_array().unwrap().len(),
        21
    );
    assert_eq!(&lines[1..=frames.len()], &frames[..]);
    assert_eq!(lines[frames.len() + 1]["summary"]["steps"], steps);
    // Checks still come before the first byte: a 422 with its JSON body.
    sc["duration"] = json!(1e6);
    let (st, b) = srv.post("/api/v1/simulate", &sc).await;
    assert_error(st, &b, 422, "invalid");
    assert_eq!(b["error"]["field"], "duration");
    srv.stop().await;
}

/// The memory budget's estimate of a session of `scenario` (what it reserves).
fn estimate(scenario: &Value) -> u64 {
    let sc = serde_json::from_value(scenario.clone()).unwrap();
    nullspace::server::budget::session_bytes(&nullspace::server::replay::Core::new(&sc).unwrap())
}

#[tokio::test(flavor = "multi_thread", worker_threads = 4)]
async fn memory_budget_refuses_creates_beyond_it_with_the_figures() {
    // Room for three sessions and a half: of 40 creates racing, exactly three are made (the
    // reservation is one compare-and-swap under the registry's lock); the others are 507 with
    // the figures, each seeing the three reserved.
    let e = estimate(&scenario());
    let budget = 3 * e + e / 2;
    let srv = std::sync::Arc::new(
        TestServer::start(Config {
            memory_budget: Some(budget),
            ..Config::default()
        })
        .await,
    );
    let barrier = std::sync::Arc::new(tokio::sync::Barrier::new(40));
    let tasks: Vec<_> = (0..40)
        .map(|_| {
            let (srv, barrier) = (srv.clone(), barrier.clone());
            tokio::spawn(async move {
                barrier.wait().await;
                let body = json!({"scenario": scenario(), "mode": "lockstep"});
                srv.post("/api/v1/sessions", &body).await
            })
        })
        .collect();
    let mut ids = Vec::new();
    for t in tasks {
        let (st, b) = t.await.unwrap();
        if st == 201 {
            assert_eq!(b["memory_bytes"], e, "{b}");
            ids.push(b["id"].as_str().unwrap().to_string());
        } else {
            assert_error(st, &b, 507, "insufficient_storage");
            assert_eq!(b["error"]["field"], "scenario", "{b}");
            let figures =
                json!({"requested_bytes": e, "reserved_bytes": 3 * e, "budget_bytes": budget});
            assert_eq!(b["error"]["memory"], figures, "{b}");
        }
    }
    assert_eq!(ids.len(), 3);
    let (_, list) = srv.get("/api/v1/sessions").await;
    assert_eq!(list["sessions"][0]["memory_bytes"], e, "{list}");
    let body = json!({"scenario": scenario(), "mode": "lockstep"});
    // A deletion gives its reservation back, at once.
    assert_eq!(
        srv.delete(&format!("/api/v1/sessions/{}", ids[0])).await.0,
        204
    );
    let (st, b) = srv.post("/api/v1/sessions", &body).await;
    assert_eq!(st, 201, "{b}");
    ids[0] = b["id"].as_str().unwrap().to_string();
    assert_eq!(srv.post("/api/v1/sessions", &body).await.0, 507);
    // Obstacles added grow the reservation until the half session left is spent.
    let per_obstacle = nullspace::server::budget::obstacle_bytes(1);
    let fit = (budget - 3 * e) / per_obstacle;
    let p = format!("/api/v1/sessions/{}", ids[1]);
    let ball = json!({"primitives": [{"shape": {"type": "sphere", "radius": 0.1}}],
                      "pose": {"position": [2.0, 2.0, 2.0]}});
    for i in 0..fit {
        let (st, b) = srv.put(&format!("{p}/obstacles/extra{i}"), &ball).await;
        assert_eq!(st, 201, "{b}");
    }
    let (st, b) = srv.put(&format!("{p}/obstacles/one-too-many"), &ball).await;
    assert_error(st, &b, 507, "insufficient_storage");
    assert_eq!(b["error"]["memory"]["requested_bytes"], per_obstacle, "{b}");
    let (_, s) = srv.get(&p).await;
    assert_eq!(s["memory_bytes"], e + fit * per_obstacle, "{s}");
    assert!(s["scenario"]["obstacles"].as_array().unwrap().len() as u64 == 1 + fit);
    // Removing one makes room for another; replacing one in place needs nothing more.
    assert_eq!(srv.delete(&format!("{p}/obstacles/extra0")).await.0, 204);
    assert_eq!(srv.put(&format!("{p}/obstacles/again"), &ball).await.0, 201);
    assert_eq!(srv.put(&format!("{p}/obstacles/again"), &ball).await.0, 200);
    std::sync::Arc::try_unwrap(srv)
        .ok()
        .expect("no clone left")
        .stop()
        .await;
}

#[tokio::test]
async fn auth_on_and_off() {
    let srv = TestServer::start(Config {
        token: Some("s3cret".into()),
        ..Config::default()
    })
    .await;
    let r = srv
        .client
        .get(srv.url("/api/v1/sessions"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    let b: Value = r.json().await.unwrap();
    assert_eq!(b["error"]["code"], "unauthorized");
    let r = srv
        .client
        .get(srv.url("/api/v1/sessions"))
        .bearer_auth("wrong")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    let (st, _) = srv.get("/api/v1/sessions").await; // with the token
    assert_eq!(st, 200);
    // A query token is for the WebSocket upgrade only (tests/server_security.rs).
    let r = srv
        .client
        .get(srv.url("/api/v1/sessions?token=s3cret"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    // Outside /api: no token.
    for path in ["/healthz", "/metrics", "/", "/api/v1/openapi.json"] {
        let r = srv.client.get(srv.url(path)).send().await.unwrap();
        assert_eq!(r.status(), 200, "{path}");
    }
    srv.stop().await;

    let srv = TestServer::plain().await;
    let r = srv
        .client
        .get(srv.url("/api/v1/sessions"))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    srv.stop().await;
}

#[tokio::test]
async fn examples_simulate_health_metrics_docs() {
    let srv = TestServer::plain().await;
    let (st, list) = srv.get("/api/v1/examples").await;
    assert_eq!(st, 200);
    let names: Vec<_> = list["examples"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e["name"].as_str().unwrap().to_string())
        .collect();
    assert!(names.contains(&"stress-crossing".to_string()), "{list}");
    let (st, ex) = srv.get("/api/v1/examples/paper-5-2").await;
    assert_eq!(st, 200);
    assert_eq!(ex, example("paper-5-2"));
    // The adversarial subfolder is listed as a group, with descriptions, and fetched by its name.
    let adv = list["examples"]
        .as_array()
        .unwrap()
        .iter()
        .find(|e| e["name"] == "back-and-forth")
        .unwrap_or_else(|| panic!("adversarial example not listed: {list}"));
    assert_eq!(adv["group"], "adversarial", "{adv}");
    assert!(
        adv["description"].as_str().is_some_and(|d| !d.is_empty()),
        "{adv}"
    );
    let (st, ex) = srv.get("/api/v1/examples/back-and-forth").await;
    assert_eq!(st, 200);
    assert_eq!(ex["name"], "back-and-forth");

    let mut sc = scenario();
    sc["duration"] = json!(0.5);
    let (st, out) = srv.post("/api/v1/simulate", &sc).await;
    assert_eq!(st, 200);
    assert_eq!(out["frames"].as_array().unwrap().len(), 50);
    assert_eq!(out["summary"]["steps"], 50);
    let r = srv
        .client
        .post(srv.url("/api/v1/simulate"))
        .header("accept", "text/csv")
        .json(&sc)
        .send()
        .await
        .unwrap();
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/csv")
    );
    let text = r.text().await.unwrap();
    assert!(text.starts_with("t,q1"));
    assert_eq!(text.lines().count(), 51);

    let (st, h) = srv.get("/healthz").await;
    assert_eq!((st, h), (200, json!({"status": "ok"})));
    let m = srv
        .client
        .get(srv.url("/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    for series in [
        "nullspace_sessions",
        "nullspace_ticks_total",
        "nullspace_step_seconds_bucket",
        "nullspace_frames_dropped_total",
        "nullspace_ws_clients",
    ] {
        assert!(m.contains(series), "{series}");
    }
    let r = srv.client.get(srv.url("/docs/")).send().await.unwrap();
    assert_eq!(r.status(), 200);
    let r = srv.client.get(srv.url("/")).send().await.unwrap();
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("text/html")
    );
    srv.stop().await;
}

#[tokio::test]
async fn history_keeps_the_whole_run_thinned_evenly() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let path = format!("/api/v1/sessions/{id}");
    // Before the first tick: nothing.
    let (st, h) = srv.get(&format!("{path}/history")).await;
    assert_eq!(st, 200, "{h}");
    assert_eq!(h["frames"], json!([]));
    assert_eq!(h["steps"], 0);
    assert_eq!(h["stride"], 1);
    let capacity = h["capacity"].as_u64().unwrap();
    assert_eq!(capacity, 1024);

    // A short run: every frame, the last the session's own.
    srv.post(&format!("{path}/step"), &json!({"steps": 5}))
        .await;
    let (_, h) = srv.get(&format!("{path}/history")).await;
    let steps: Vec<u64> = h["frames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["step"].as_u64().unwrap())
        .collect();
    assert_eq!(steps, vec![0, 1, 2, 3, 4]);
    let (_, s) = srv.get(&path).await;
    assert_eq!(h["frames"][4], s["frame"]);
    assert_eq!(h["frames"][0]["link_points"].as_array().unwrap().len(), 6);

    // A run longer than the capacity: thinned to an even stride from step 0, ending with the
    // current frame, bounded, and never a NaN.
    srv.post(&format!("{path}/step"), &json!({"steps": 3001}))
        .await;
    let r = srv
        .client
        .get(srv.url(&format!("{path}/history")))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    assert!(
        r.headers()["content-type"]
            .to_str()
            .unwrap()
            .starts_with("application/json")
    );
    let text = r.text().await.unwrap();
    assert!(
        !text.contains("NaN") && !text.contains("Infinity"),
        "non-finite number"
    );
    let h: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(h["steps"], 3006);
    let stride = h["stride"].as_u64().unwrap();
    assert_eq!(stride, 4, "3006 ticks in at most 1024 frames");
    let frames = h["frames"].as_array().unwrap();
    assert!(frames.len() as u64 <= capacity + 1);
    let steps: Vec<u64> = frames.iter().map(|f| f["step"].as_u64().unwrap()).collect();
    let (last, kept) = steps.split_last().unwrap();
    assert_eq!(*last, 3005);
    assert!(
        kept.iter()
            .enumerate()
            .all(|(i, s)| *s == i as u64 * stride)
    );
    assert_eq!(*kept.last().unwrap(), 3004);
    let (_, s) = srv.get(&path).await;
    assert_eq!(frames.last().unwrap(), &s["frame"]);

    // Reset clears it.
    srv.post(&format!("{path}/control"), &json!({"action": "reset"}))
        .await;
    let (_, h) = srv.get(&format!("{path}/history")).await;
    assert_eq!(h["frames"], json!([]));
    assert_eq!(h["stride"], 1);

    // Unknown and malformed ids: the usual 404.
    for bad in [uuid_like(), "not-a-uuid".to_string()] {
        let (st, body) = srv.get(&format!("/api/v1/sessions/{bad}/history")).await;
        assert_error(st, &body, 404, "not_found");
    }
    srv.stop().await;
}

fn uuid_like() -> String {
    "00000000-0000-4000-8000-000000000000".to_string()
}

/// The smallest speed the contract allows (any f64 in (0, 100]) plays without killing the
/// session (found by schemathesis: Δt/5e-324 overflowed the tick period).
#[tokio::test]
async fn the_tiniest_speed_is_a_session_that_hardly_ticks() {
    let server = TestServer::plain().await;
    let (status, s) = server
        .post(
            "/api/v1/sessions",
            &json!({"scenario": common::scenario(), "mode": "realtime", "speed": 5e-324}),
        )
        .await;
    assert_eq!(status, 201, "{s}");
    let id = s["id"].as_str().expect("id");
    tokio::time::sleep(std::time::Duration::from_millis(50)).await;
    let (status, s) = server.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(status, 200, "{s}");
    assert_eq!(
        (s["state"].as_str(), s["steps"].as_u64()),
        (Some("playing"), Some(0))
    );
    let (status, s) = server
        .post(
            &format!("/api/v1/sessions/{id}/control"),
            &json!({"action": "play", "speed": 5e-324}),
        )
        .await;
    assert_eq!(status, 200, "{s}");
    server.stop().await;
}
