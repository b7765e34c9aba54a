//! Strict request bodies through the real interface (#18): no JSON array is taken for an object.

mod common;

use common::{TestServer, scenario};
use serde_json::json;

#[tokio::test]
async fn an_array_body_is_a_422_not_a_struct() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let p = format!("/api/v1/sessions/{id}");
    let k_max = srv.get(&p).await.1["scenario"]["planner"]["k_max"].clone();
    // Before #18: [null, null] → 200, [0.3] set k_max to 0.3, [5] took 5 steps.
    for (method, path, body) in [
        ("PATCH", format!("{p}/planner"), json!([null, null])),
        ("PATCH", format!("{p}/planner"), json!([0.3])),
        ("POST", format!("{p}/step"), json!([5])),
        ("POST", format!("{p}/control"), json!(["pause"])),
        ("PUT", format!("{p}/joints"), json!([[0, 0, 0, 0, 0, 0, 0]])),
        (
            "PATCH",
            format!("{p}/obstacles/ball"),
            json!([{"position": [0, 0, 0]}]),
        ),
    ] {
        let (st, b) = match method {
            "PATCH" => srv.patch(&path, &body).await,
            "PUT" => srv.put(&path, &body).await,
            _ => srv.post(&path, &body).await,
        };
        assert_eq!(st, 422, "{method} {path} {body}: {b}");
        assert_eq!(b["error"]["code"], "invalid");
        assert_eq!(b["error"]["field"], "", "{b}");
        assert!(
            b["error"]["message"]
                .as_str()
                .unwrap()
                .contains("expected a JSON object"),
            "{b}"
        );
    }
    let s = srv.get(&p).await.1;
    assert_eq!(s["scenario"]["planner"]["k_max"], k_max);
    assert_eq!(s["steps"], 0);

    // Nested: the field is named.
    let (st, b) = srv
        .patch(
            &format!("{p}/obstacles/ball"),
            &json!({"pose": [[0, 0, 0]]}),
        )
        .await;
    assert_eq!((st, b["error"]["field"].as_str()), (422, Some("pose")));
    let mut sc = scenario();
    sc["planner"] = json!([0.3]);
    let (st, b) = srv.post("/api/v1/sessions", &json!({"scenario": sc})).await;
    assert_eq!(
        (st, b["error"]["field"].as_str()),
        (422, Some("scenario.planner"))
    );
    srv.stop().await;
}

#[tokio::test]
async fn a_static_obstacle_with_a_velocity_is_refused_naming_it() {
    // Before #18 this was a 201 with the velocity dropped.
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;
    let (st, b) = srv
        .put(
            &format!("/api/v1/sessions/{id}/obstacles/wall"),
            &json!({
                "primitives": [{"shape": {"type": "sphere", "radius": 0.2}}],
                "pose": {"position": [3, 3, 3]},
                "motion": {"type": "static", "linear": [0, 0, -0.1]}
            }),
        )
        .await;
    assert_eq!(st, 422, "{b}");
    let message = b["error"]["message"].as_str().unwrap();
    assert!(message.contains("`linear`"), "{b}");
    // json! sorts keys: `type` follows `linear`, so the error sits at the type.
    assert_eq!(b["error"]["field"], "motion.type");
    srv.stop().await;
}
