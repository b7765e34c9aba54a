//! Joint position limits (`arm.joint_limits`, issue #22 item 3) through the real interfaces: the
//! null space that swerves the 8-joint arm past a joint's limit keeps it inside once the limit is
//! given (`simulate`, its trace and summary), the Frame's `joint_limit` in every representation,
//! and the limits' errors named by field in the scenario and on the server.

mod common;

use common::{TestServer, example};
use nullspace::sim::frame::Frame;
use nullspace::sim::{Scenario, Simulation, parse_scenario};
use serde_json::{Value, json};

/// The limited joint of `arms/eight-joint-limits.json` and its limits, rad.
const JOINT: usize = 0;
const LOWER: f64 = -0.6;
const UPPER: f64 = 0.6;

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nullspace-limits-{}-{name}", std::process::id()))
}

/// Runs `simulate` on an example; its trace.csv rows as maps, and its summary.
fn simulate(name: &str) -> (Vec<std::collections::HashMap<String, String>>, Value) {
    let out = temp(name);
    let file = format!(
        "{}/api/examples/arms/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    );
    let summary = common::simulate(std::path::Path::new(&file), &out);
    let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<String> = lines
        .next()
        .unwrap()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), header.len(), "{name}: a row has every column");
            header
                .iter()
                .cloned()
                .zip(cells.iter().map(|c| c.to_string()))
                .collect()
        })
        .collect();
    let _ = std::fs::remove_dir_all(&out);
    (rows, summary)
}

fn column(rows: &[std::collections::HashMap<String, String>], name: &str) -> Vec<f64> {
    rows.iter().map(|r| r[name].parse().unwrap()).collect()
}

fn range(xs: &[f64]) -> (f64, f64) {
    xs.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), x| {
            (lo.min(*x), hi.max(*x))
        })
}

#[test]
fn the_stop_keeps_a_joint_that_avoidance_drives_past_its_limit() {
    let q = format!("q{}", JOINT + 1);
    // Without limits, the null space turns the joint far past where the limit will be.
    let (free, summary) = simulate("eight-joint");
    let (lo, _) = range(&column(&free, &q));
    println!("without limits: {q} reaches {lo:.4} rad");
    assert!(
        lo < LOWER - 0.5,
        "{q} down to {lo}: the scenario must cross the limit"
    );
    assert!(
        !free[0].contains_key("joint_limit_margin"),
        "no limit columns"
    );
    assert_eq!(summary["first_contact"], Value::Null);

    // With them, it stays inside at every tick, reaches the stop, and the arm keeps clear.
    let (limited, summary) = simulate("eight-joint-limits");
    let angles = column(&limited, &q);
    let (lo, hi) = range(&angles);
    println!("with limits [{LOWER}, {UPPER}]: {q} in [{lo:.6}, {hi:.6}] rad");
    assert!(LOWER <= lo && hi <= UPPER, "{q} in [{lo}, {hi}]");
    assert!(
        lo < LOWER + 1e-3,
        "the avoidance still drives it to the stop: {lo}"
    );
    let margins = column(&limited, "joint_limit_margin");
    assert!(margins.iter().all(|m| *m >= 0.0));
    for (r, a) in limited.iter().zip(&angles) {
        assert_eq!(r["joint_limit_joint"], JOINT.to_string());
        let m: f64 = r["joint_limit_margin"].parse().unwrap();
        assert_eq!(m, (a - LOWER).min(UPPER - a));
    }
    let held = limited
        .iter()
        .filter(|r| r["joint_limit_held"] == JOINT.to_string())
        .count();
    assert!(held > 0, "the stop acted");
    // The braking profile: no joint ever changes its rate faster than the 0.5 rad/s² bound.
    let dt = column(&limited, "t")[1];
    for j in 1..=8 {
        let rates = column(&limited, &format!("qd{j}"));
        let worst = rates
            .windows(2)
            .map(|w| (w[1] - w[0]).abs() / dt)
            .fold(0.0, f64::max);
        assert!(worst <= 0.5 * (1.0 + 1e-9), "joint {j}: {worst} rad/s²");
    }
    // The clearance gives way to the stop, but the guard still keeps a positive one.
    assert_eq!(summary["first_contact"], Value::Null, "{summary}");
    let clearance = summary["obstacles"]["ball"]["min_clearance"]
        .as_f64()
        .unwrap();
    println!(
        "min clearance with limits {clearance:.4} m, max tracking error {} m",
        summary["max_ee_error_position"]
    );
    assert!(clearance > 0.0, "{clearance}");
}

fn eight_joint_limits() -> Scenario {
    serde_json::from_value(example("arms/eight-joint-limits")).unwrap()
}

#[test]
fn frames_carry_the_closest_joint_in_every_representation() {
    let mut sim = Simulation::new(&eight_joint_limits()).unwrap();
    let mut unlimited =
        Simulation::new(&serde_json::from_value::<Scenario>(example("arms/eight-joint")).unwrap())
            .unwrap();
    for _ in 0..1200 {
        let f = sim.step().clone();
        // The hand-written writer is serde's to the byte, and reads back.
        let text = f.to_json();
        assert_eq!(text, serde_json::to_string(&f).unwrap());
        let back: Frame = serde_json::from_str(&text).unwrap();
        assert_eq!(back.joint_limit, f.joint_limit);
        let l = f.joint_limit.expect("an arm with limits reports them");
        assert_eq!(l.joint, JOINT);
        assert!(l.margin >= 0.0 && l.margin.is_finite());
        // Without limits the field is absent (the golden traces stay as they are).
        let g = unlimited.step();
        assert!(g.joint_limit.is_none());
        assert!(!g.to_json().contains("joint_limit"));
    }
}

fn scenario_error(edit: impl FnOnce(&mut Value)) -> nullspace::sim::scenario::ValidationError {
    let mut v = example("arms/eight-joint-limits");
    edit(&mut v);
    parse_scenario(&v.to_string()).expect_err("refused")
}

#[test]
fn bad_limits_are_refused_naming_the_field() {
    let e = scenario_error(|v| v["arm"]["joint_limits"] = json!([null, null]));
    assert_eq!(e.path, "arm.joint_limits", "{e}");
    assert!(e.message.contains("(8), got 2"), "{e}");
    let e = scenario_error(|v| v["arm"]["joint_limits"][2] = json!({"lower": 1.0, "upper": 1.0}));
    assert_eq!(e.path, "arm.joint_limits[2]", "{e}");
    let e = scenario_error(|v| v["arm"]["joint_limits"][3] = json!({"lower": -1e3, "upper": 1.0}));
    assert_eq!(e.path, "arm.joint_limits[3].lower", "{e}");
    let e = scenario_error(|v| v["arm"]["joint_limits"][3] = json!({"lower": 0.0}));
    assert!(e.path.starts_with("arm.joint_limits[3]"), "{e}");
    let e = scenario_error(|v| {
        v["arm"]["joint_limits"][1] = json!({"lower": 0.0, "upper": 1.0, "speed": 2});
    });
    assert!(e.path.starts_with("arm.joint_limits[1]"), "{e}");
    let e = scenario_error(|v| v["initial_joints"][0] = json!(0.7));
    assert_eq!(e.path, "initial_joints[0]", "{e}");
    assert!(e.message.contains("arm.joint_limits[0]"), "{e}");
    // At the limit is inside.
    let mut v = example("arms/eight-joint-limits");
    v["initial_joints"][0] = json!(UPPER);
    parse_scenario(&v.to_string()).unwrap();
}

#[tokio::test]
async fn the_server_refuses_bad_limits_and_joints_outside_them() {
    let srv = TestServer::plain().await;
    let mut bad = example("arms/eight-joint-limits");
    bad["arm"]["joint_limits"][4] = json!({"lower": 2.0, "upper": -2.0});
    let (st, b) = srv
        .post("/api/v1/sessions", &json!({"scenario": bad}))
        .await;
    assert_eq!(st, 422, "{b}");
    assert_eq!(b["error"]["field"], "scenario.arm.joint_limits[4]", "{b}");
    let mut bad = example("arms/eight-joint-limits");
    bad["initial_joints"][0] = json!(-0.61);
    let (st, b) = srv
        .post("/api/v1/sessions", &json!({"scenario": bad}))
        .await;
    assert_eq!(st, 422, "{b}");
    assert_eq!(b["error"]["field"], "scenario.initial_joints[0]", "{b}");

    let id = srv
        .create(example("arms/eight-joint-limits"), "lockstep")
        .await;
    let p = format!("/api/v1/sessions/{id}");
    let (st, step) = srv.post(&format!("{p}/step"), &json!({"steps": 3})).await;
    assert_eq!(st, 200, "{step}");
    let l = &step["frame"]["joint_limit"];
    assert_eq!(l["joint"], JOINT, "{step}");
    assert!(l["margin"].as_f64().unwrap() > 0.0, "{l}");
    let (_, s) = srv.get(&p).await;
    assert_eq!(s["frame"]["joint_limit"]["joint"], JOINT, "{s}");

    // Measured joints outside the limits: 422 naming the element; inside: taken.
    let mut q = vec![0.0; 8];
    q[0] = 0.7;
    let (st, e) = srv.put(&format!("{p}/joints"), &json!({ "q": q })).await;
    assert_eq!(st, 422, "{e}");
    assert_eq!(e["error"]["field"], "q[0]", "{e}");
    q[0] = 0.55;
    let (st, e) = srv.put(&format!("{p}/joints"), &json!({ "q": q })).await;
    assert_eq!(st, 202, "{e}");
    let (_, step) = srv.post(&format!("{p}/step"), &json!({"steps": 1})).await;
    assert_eq!(step["frame"]["q"], json!(q));
    let margin = step["frame"]["joint_limit"]["margin"].as_f64().unwrap();
    assert!((margin - 0.05).abs() < 1e-12, "{margin}");

    // An arm without limits: no field.
    let id = srv.create(example("arms/eight-joint"), "lockstep").await;
    let (_, step) = srv
        .post(&format!("/api/v1/sessions/{id}/step"), &json!({"steps": 1}))
        .await;
    assert!(step["frame"].get("joint_limit").is_none(), "{step}");
    srv.stop().await;
}
