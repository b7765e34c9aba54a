//! Arms of other joint counts than the paper's seven, end to end: the 6- and 8-joint DH arms of
//! `api/examples/arms/` through `simulate` (trace, figures), a snapshot, and the server (REST,
//! measured joints, the store across a restart).

mod common;

use std::process::Command;

use common::{Binary, TestServer, example};
use nullspace::sim::{Scenario, SimState, Simulation};
use serde_json::{Value, json};

/// The two example arms and their joint counts.
const ARMS: [(&str, usize); 2] = [("six-joint", 6), ("eight-joint", 8)];

fn scenario(name: &str) -> Value {
    example(&format!("arms/{name}"))
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nullspace-joints-{}-{name}", std::process::id()))
}

#[test]
fn simulate_runs_a_six_and_an_eight_joint_arm() {
    for (name, n) in ARMS {
        let out = temp(name);
        let file = format!(
            "{}/api/examples/arms/{name}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let status = Command::new(env!("CARGO_BIN_EXE_nullspace"))
            .args(["simulate", &file, "--out", out.to_str().unwrap(), "--quiet"])
            .status()
            .unwrap();
        assert!(status.success(), "{name}");
        let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let q: Vec<String> = (1..=n).map(|i| format!("q{i}")).collect();
        let qd: Vec<String> = (1..=n).map(|i| format!("qd{i}")).collect();
        assert_eq!(header[1..=n], q, "{name}");
        assert_eq!(header[n + 1..=2 * n], qd, "{name}");
        let row: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(row.len(), header.len(), "{name}: a row has every column");
        let rates = std::fs::read_to_string(out.join("joint_rates.svg")).unwrap();
        assert!(rates.contains(&format!("θ̇{n}")), "{name}: θ̇{n} plotted");
        assert!(
            !rates.contains(&format!("θ̇{}", n + 1)),
            "{name}: no θ̇{}",
            n + 1
        );
        assert!(out.join("states.svg").exists());

        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap())
                .unwrap();
        assert_eq!(summary["first_contact"], Value::Null, "{name}: {summary}");
        let clearance = summary["obstacles"]["ball"]["min_clearance"]
            .as_f64()
            .unwrap();
        assert!(clearance > 0.0, "{name}: {clearance}");
        let final_error = summary["final_ee_error"]["position"].as_f64().unwrap();
        assert!(
            final_error < 0.01,
            "{name}: back on the target, {final_error} m"
        );
        if n > 6 {
            // Redundant: the null space swerves the arm and the task is kept throughout.
            let worst = summary["max_ee_error_position"].as_f64().unwrap();
            assert!(worst < 0.01, "{name}: {worst} m off the target");
        }
        let _ = std::fs::remove_dir_all(&out);
    }
}

#[test]
fn a_snapshot_of_an_eight_joint_run_resumes_bit_for_bit() {
    let s: Scenario = serde_json::from_value(scenario("eight-joint")).unwrap();
    let mut run = Simulation::new(&s).unwrap();
    for _ in 0..1500 {
        run.step();
    }
    let state: SimState = serde_json::from_str(&serde_json::to_string(&run.state()).unwrap())
        .expect("the state round-trips through JSON");
    let mut resumed = Simulation::resume(&s, state).unwrap();
    for _ in 0..200 {
        assert_eq!(run.step(), resumed.step());
    }
    assert_eq!(run.joint_count(), 8);
    assert!(run.arm::<8>().is_some() && run.arm::<7>().is_none());
    // A state of another joint count does not fit.
    let six: Scenario = serde_json::from_value(scenario("six-joint")).unwrap();
    let e = Simulation::resume(&six, run.state()).unwrap_err();
    assert_eq!(e.path, "state", "{e}");
}

#[tokio::test]
async fn the_server_takes_sessions_of_six_and_eight_joints() {
    let srv = TestServer::plain().await;
    for (name, n) in ARMS {
        let id = srv.create(scenario(name), "lockstep").await;
        let p = format!("/api/v1/sessions/{id}");
        let (st, step) = srv.post(&format!("{p}/step"), &json!({"steps": 20})).await;
        assert_eq!(st, 200, "{step}");
        let f = &step["frame"];
        assert_eq!(f["q"].as_array().unwrap().len(), n, "{name}");
        assert_eq!(f["qdot"].as_array().unwrap().len(), n, "{name}");
        let (_, s) = srv.get(&p).await;
        let links = s["links"].as_array().unwrap();
        assert_eq!(links.len(), f["link_points"].as_array().unwrap().len() - 1);
        assert!(
            links[0].as_str().unwrap().starts_with("O-"),
            "{name}: {links:?}"
        );

        // Measured joints: one per joint, the count named when wrong.
        let (st, e) = srv
            .put(&format!("{p}/joints"), &json!({"q": vec![0.1; 7]}))
            .await;
        let wrong = if n == 7 { 202 } else { 422 };
        assert_eq!(st, wrong, "{e}");
        assert!(e.to_string().contains(&format!("({n}), got 7")), "{e}");
        let q: Vec<f64> = (0..n).map(|i| 0.05 * i as f64).collect();
        let (st, e) = srv.put(&format!("{p}/joints"), &json!({ "q": q })).await;
        assert_eq!(st, 202, "{e}");
        let (_, step) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
        assert_eq!(step["frame"]["q"], json!(q), "{name}");
    }
    srv.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn an_eight_joint_session_comes_back_after_a_restart() {
    let data = temp("store");
    let _ = std::fs::remove_dir_all(&data);
    let args = ["--no-demo", "--data", data.to_str().unwrap()];
    let first = Binary::serve(&args);
    let srv = TestServer::attach(first.addr, None);
    let id = srv.create(scenario("eight-joint"), "lockstep").await;
    let p = format!("/api/v1/sessions/{id}");
    srv.post(&format!("{p}/step"), &json!({"steps": 30})).await;
    let q: Vec<f64> = (0..8).map(|i| 0.1 * i as f64).collect();
    let (st, e) = srv.put(&format!("{p}/joints"), &json!({ "q": q })).await;
    assert_eq!(st, 202, "{e}");
    let (_, before) = srv.post(&format!("{p}/step"), &json!({"steps": 5})).await;
    first.stop();

    let second = Binary::serve(&args);
    let srv = TestServer::attach(second.addr, None);
    let (st, after) = srv.get(&p).await;
    assert_eq!(st, 200, "{after}");
    assert_eq!(
        after["frame"], before["frame"],
        "the restored frame is the last one"
    );
    let (_, next) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    assert_eq!(next["frame"]["q"].as_array().unwrap().len(), 8);
    second.stop();
    let _ = std::fs::remove_dir_all(&data);
}
