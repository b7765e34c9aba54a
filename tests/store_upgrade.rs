//! An upgrade that changes the numerics restores exactly what the store holds.
//!
//! A store is written by this build (sessions stepped through an avoidance, with inputs, on a
//! fixed and a free-floating base, and a realtime one paused), then opened by a build whose
//! numerics differ (the `altered-numerics` feature: the Euler step off by a part in 10⁹). Every
//! session comes back with the same tick, time, Frame and scenario, to the last bit — it is
//! resumed from its snapshot, not recomputed — and steps on in the new build; the same requests
//! sent to the new build from scratch give other numbers, so the test can tell.
//!
//! The altered binary is built by `.ci/run` and given as `NULLSPACE_ALTERED_BIN`:
//!
//! ```sh
//! cargo build --features altered-numerics && cp target/debug/nullspace target/ci/nullspace-altered
//! cargo build && NULLSPACE_ALTERED_BIN=$PWD/target/ci/nullspace-altered cargo test --test store_upgrade
//! ```
//!
//! Without it the test is skipped, unless `NULLSPACE_REQUIRE_ALTERED` is set (CI sets it).

mod common;

use std::path::PathBuf;
use std::time::Duration;

use common::{Binary, TestServer};
use serde_json::{Value, json};

fn altered_binary() -> Option<PathBuf> {
    match std::env::var_os("NULLSPACE_ALTERED_BIN") {
        Some(p) => Some(PathBuf::from(p)),
        None => {
            assert!(
                std::env::var_os("NULLSPACE_REQUIRE_ALTERED").is_none(),
                "NULLSPACE_ALTERED_BIN is required: the binary built with --features altered-numerics"
            );
            eprintln!("skipped: no NULLSPACE_ALTERED_BIN (see the module doc)");
            None
        }
    }
}

async fn step(client: &TestServer, id: &str, steps: u32) -> Value {
    let (status, frame) = client
        .post(
            &format!("/api/v1/sessions/{id}/step"),
            &json!({"steps": steps}),
        )
        .await;
    assert_eq!(status, 200, "{frame}");
    frame["frame"].clone()
}

/// What a restore must give back: the session as served, without the live fields.
async fn stored_view(client: &TestServer, id: &str) -> Value {
    let (status, mut s) = client.get(&format!("/api/v1/sessions/{id}")).await;
    assert_eq!(status, 200, "{s}");
    let o = s.as_object_mut().expect("session");
    o.remove("subscribers");
    s
}

#[tokio::test]
async fn an_altered_build_restores_the_stored_state_exactly() {
    let Some(altered) = altered_binary() else {
        return;
    };
    let dir = std::env::temp_dir().join(format!("nullspace-upgrade-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let data = dir.to_str().expect("utf-8 path");

    // This build writes the store.
    let server = Binary::serve(&["--no-demo", "--data", data]);
    let client = TestServer::attach(server.addr, None);
    let stress = client
        .create(common::example("stress-crossing"), "lockstep")
        .await;
    let reference = step(&client, &stress, 400).await;
    let (status, body) = client
        .put(
            &format!("/api/v1/sessions/{stress}/obstacles/late"),
            &json!({"id": "late", "primitives": [{"shape": {"type": "sphere", "radius": 0.3}}],
                    "pose": {"position": [2.0, 1.0, 3.0]},
                    "motion": {"type": "twist", "linear": [0.0, 0.0, -0.05]}}),
        )
        .await;
    assert_eq!(status, 201, "{body}");
    let (status, body) = client
        .patch(
            &format!("/api/v1/sessions/{stress}/planner"),
            &json!({"k_max": 0.2}),
        )
        .await;
    assert_eq!(status, 200, "{body}");
    step(&client, &stress, 300).await;
    let floating = client
        .create(common::example("free-floating-5-2"), "lockstep")
        .await;
    step(&client, &floating, 500).await;
    let realtime = client
        .create(common::example("paper-5-2"), "realtime")
        .await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (status, body) = client
        .post(
            &format!("/api/v1/sessions/{realtime}/control"),
            &json!({"action": "pause"}),
        )
        .await;
    assert_eq!(status, 200, "{body}");
    let ids = [stress.clone(), floating, realtime];
    let mut before = Vec::new();
    for id in &ids {
        before.push(stored_view(&client, id).await);
    }
    assert!(before[2]["steps"].as_u64().unwrap() > 0, "{}", before[2]);
    server.stop();

    // The altered build restores each exactly, and steps on.
    let server = Binary::serve_binary(&altered, &["--no-demo", "--data", data]);
    let client = TestServer::attach(server.addr, None);
    for (id, was) in ids.iter().zip(&before) {
        let now = stored_view(&client, id).await;
        assert_eq!(now["steps"], was["steps"], "{id}");
        assert_eq!(now["t"], was["t"], "{id}");
        assert_eq!(now["frame"], was["frame"], "{id}: the Frame changed");
        assert_eq!(
            now["scenario"], was["scenario"],
            "{id}: the scenario changed"
        );
        assert_eq!(now["state"], "paused", "{id}");
    }
    let next = step(&client, &stress, 10).await;
    assert_eq!(next["step"], before[0]["steps"].as_u64().unwrap() + 9);

    // The same requests from scratch give other numbers in this build: it is another one.
    let twin = client
        .create(common::example("stress-crossing"), "lockstep")
        .await;
    let other = step(&client, &twin, 400).await;
    assert_eq!(other["step"], reference["step"]);
    assert_ne!(
        other["q"], reference["q"],
        "the altered build computes what this one does: the test cannot tell"
    );
    server.stop();
    let _ = std::fs::remove_dir_all(&dir);
}
