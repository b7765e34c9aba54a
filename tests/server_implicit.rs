//! `Session.implicits` through the real interface: for every shape type and both envelopes, each
//! primitive's implicit parameters equal [`Primitive::implicit`]'s, they follow a planner patch of
//! the envelope (an obstacle's own envelope wins), the WebSocket's hello carries them, `POST
//! /implicits` answers the same for a scenario, and a Session's scenario posted back is taken
//! (the implicits are a response-only field beside it, never part of a request body).

mod common;

use common::{TestServer, scenario};
use futures_util::StreamExt;
use nullspace::geometry::{Envelope, Implicit, Primitive};
use serde_json::{Value, json};

/// One obstacle per shape type (cones with the apex outside and inside |z| ≤ c), and the
/// geometry form of each shape.
fn shapes() -> Vec<(Value, Primitive)> {
    vec![
        (
            json!({"type": "sphere", "radius": 0.5}),
            Primitive::Sphere { radius: 0.5 },
        ),
        (
            json!({"type": "ellipsoid", "semi_axes": [0.3, 0.4, 0.5]}),
            Primitive::Ellipsoid {
                semi_axes: [0.3, 0.4, 0.5],
            },
        ),
        (
            json!({"type": "cylinder", "radius": 0.3, "half_height": 0.4}),
            Primitive::Cylinder {
                radius: 0.3,
                half_height: 0.4,
            },
        ),
        (
            json!({"type": "cuboid", "half_extents": [0.2, 0.3, 0.4]}),
            Primitive::Cuboid {
                half_extents: [0.2, 0.3, 0.4],
            },
        ),
        (
            json!({"type": "superquadric", "semi_axes": [0.3, 0.2, 0.4], "half_exponents": [1.0, 2.5, 4.0]}),
            Primitive::Superquadric {
                semi_axes: [0.3, 0.2, 0.4],
                half_exponents: [1.0, 2.5, 4.0],
            },
        ),
        (
            json!({"type": "cone_paper", "d": 0.1, "c": 0.3}),
            Primitive::ConePaper { d: 0.1, c: 0.3 },
        ),
        (
            json!({"type": "truncated_cone", "r_mid": 0.225, "slope": -0.375, "half_height": 0.2}),
            Primitive::TruncatedCone {
                r_mid: 0.225,
                slope: -0.375,
                half_height: 0.2,
            },
        ),
    ]
}

/// The JSON the server must send for `implicit`, written from its fields.
fn expected(implicit: &Implicit) -> Value {
    match implicit {
        Implicit::Superquadric { inv_h, exponents } => json!({
            "kind": "superquadric",
            "semi_axes": inv_h.map(|x| 1.0 / x),
            "exponents": exponents.map(|e| e.value()),
        }),
        Implicit::Cone {
            r_mid,
            slope,
            radial_scale,
            inv_c,
            cap,
        } => json!({
            "kind": "cone",
            "r_mid": r_mid,
            "slope": slope,
            "radial_scale": radial_scale,
            "half_height": 1.0 / inv_c,
            "apex_cap": if cap.radius().is_finite() {
                json!({"z": cap.z, "radius": cap.radius()})
            } else {
                Value::Null
            },
        }),
    }
}

/// The scenario: obstacle `o{i}` has shape i (and a sphere offset beside it, so that obstacles
/// of two primitives are covered); `own` keeps its own enclosing envelope whatever the planner's.
fn shapes_scenario() -> Value {
    let mut sc = scenario();
    let mut obstacles: Vec<Value> = shapes()
        .into_iter()
        .enumerate()
        .map(|(i, (shape, _))| {
            json!({
                "id": format!("o{i}"),
                "primitives": [
                    {"shape": shape},
                    {"shape": {"type": "sphere", "radius": 0.1}, "offset": {"position": [0.0, 0.0, 0.6]}},
                ],
                "pose": {"position": [3.0 + i as f64, 0.0, 1.0]},
            })
        })
        .collect();
    obstacles.push(json!({
        "id": "own",
        "primitives": [{"shape": {"type": "cylinder", "radius": 0.3, "half_height": 0.4}}],
        "pose": {"position": [-3.0, 0.0, 1.0]},
        "envelope": "enclosing",
    }));
    sc["obstacles"] = Value::Array(obstacles);
    sc
}

/// Checks every obstacle's implicits in `implicits` against the geometry under `envelope`
/// (`own` always enclosing).
fn check(implicits: &Value, envelope: Envelope, name: &str) {
    let obj = implicits.as_object().expect("implicits is an object");
    let ids: Vec<&str> = obj.keys().map(String::as_str).collect();
    let mut want_ids: Vec<String> = (0..shapes().len()).map(|i| format!("o{i}")).collect();
    want_ids.push("own".into());
    assert_eq!(
        ids, want_ids,
        "{name}: one entry per obstacle, in scenario order"
    );
    let env_name = |e: Envelope| match e {
        Envelope::Enclosing => "enclosing",
        Envelope::Paper => "paper",
    };
    for (i, (_, prim)) in shapes().iter().enumerate() {
        let o = &implicits[format!("o{i}")];
        assert_eq!(o["envelope"], env_name(envelope), "{name}: o{i}");
        let ball = Primitive::Sphere { radius: 0.1 };
        let want = json!([
            expected(&prim.implicit(envelope)),
            expected(&ball.implicit(envelope))
        ]);
        assert_eq!(o["primitives"], want, "{name}: o{i} ({prim:?})");
    }
    let own = Primitive::Cylinder {
        radius: 0.3,
        half_height: 0.4,
    };
    assert_eq!(implicits["own"]["envelope"], "enclosing", "{name}: own");
    assert_eq!(
        implicits["own"]["primitives"],
        json!([expected(&own.implicit(Envelope::Enclosing))]),
        "{name}: own"
    );
}

#[tokio::test]
async fn session_implicits_are_the_geometrys_under_the_envelope_in_force() {
    let srv = TestServer::plain().await;
    let sc = shapes_scenario();
    let (st, created) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": sc, "mode": "lockstep"}),
        )
        .await;
    assert_eq!(st, 201, "{created}");
    check(&created["implicits"], Envelope::Enclosing, "created");
    // The two envelopes differ where they should (else the checks below could not fail).
    assert_ne!(
        expected(
            &Primitive::Cylinder {
                radius: 0.3,
                half_height: 0.4
            }
            .implicit(Envelope::Paper)
        ),
        created["implicits"]["o2"]["primitives"][0]
    );
    let id = created["id"].as_str().unwrap().to_string();
    let path = format!("/api/v1/sessions/{id}");

    // A scenario alone gets the same answer as the session it would start.
    let (st, alone) = srv.post("/api/v1/implicits", &sc).await;
    assert_eq!(st, 200, "{alone}");
    assert_eq!(alone["implicits"], created["implicits"]);
    let mut bad = sc.clone();
    bad["obstacles"][2]["primitives"][0]["shape"]["radius"] = json!(-1.0);
    let (st, body) = srv.post("/api/v1/implicits", &bad).await;
    assert_eq!(st, 422, "{body}");
    assert_eq!(
        body["error"]["field"],
        "obstacles[2].primitives[0].shape.radius"
    );

    // The planner's envelope patched: every obstacle without its own follows.
    let (st, patched) = srv
        .patch(&format!("{path}/planner"), &json!({"envelope": "paper"}))
        .await;
    assert_eq!(st, 200, "{patched}");
    check(&patched["implicits"], Envelope::Paper, "patched");
    let (st, got) = srv.get(&path).await;
    assert_eq!(st, 200);
    check(&got["implicits"], Envelope::Paper, "GET after the patch");

    // The stream's hello is the same Session.
    let (mut ws, _) = tokio_tungstenite::connect_async(srv.ws_url(&id))
        .await
        .expect("connect");
    let hello = loop {
        let msg = tokio::time::timeout(std::time::Duration::from_secs(20), ws.next())
            .await
            .expect("a message within 20 s")
            .expect("the stream is open")
            .expect("a message");
        if let tokio_tungstenite::tungstenite::Message::Text(t) = msg {
            break serde_json::from_str::<Value>(&t).unwrap();
        }
    };
    assert_eq!(hello["type"], "hello");
    check(&hello["session"]["implicits"], Envelope::Paper, "hello");

    // A replaced obstacle is sent with its new shape.
    let (st, _) = srv
        .put(
            &format!("{path}/obstacles/o0"),
            &json!({"primitives": [{"shape": {"type": "sphere", "radius": 0.7}}], "pose": {"position": [3.0, 0.0, 1.0]}}),
        )
        .await;
    assert_eq!(st, 200);
    let (_, got) = srv.get(&path).await;
    assert_eq!(
        got["implicits"]["o0"]["primitives"],
        json!([expected(
            &Primitive::Sphere { radius: 0.7 }.implicit(Envelope::Paper)
        )])
    );

    // Read-only: the Session's scenario, posted back, starts a session (it carries no implicits),
    // and a scenario that does carry them is refused (no request body takes the field).
    assert!(got["scenario"]["obstacles"][0].get("implicits").is_none());
    let (st, again) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": got["scenario"], "mode": "lockstep"}),
        )
        .await;
    assert_eq!(st, 201, "{again}");
    assert_eq!(again["implicits"], got["implicits"]);
    let mut with = got["scenario"].clone();
    with["implicits"] = got["implicits"].clone();
    let (st, body) = srv
        .post(
            "/api/v1/sessions",
            &json!({"scenario": with, "mode": "lockstep"}),
        )
        .await;
    assert_eq!(st, 422, "{body}");
    srv.stop().await;
}
