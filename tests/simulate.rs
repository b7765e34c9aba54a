//! The loop end to end on the shipped examples: acceptance (issue 3 §7), Frames, mutations, outputs.

use nullspace::sim::output::{RunOptions, run_to_end, simulate_to_dir};
use nullspace::sim::scenario::{
    Coverage, MotionSpec, Objective, ObstacleSpec, PoseSpec, PrimitiveSpec, SamplingSpec,
    ShapeSpec, TwistSpec,
};
use nullspace::sim::{PlannerPatch, Scenario, SimError, Simulation, parse_scenario};

fn example(name: &str) -> Scenario {
    let path = format!("{}/api/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    parse_scenario(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// The paper's method exactly: its ten key points, min objective, key points only, no task relaxation.
fn paper_method(s: &mut Scenario) {
    s.arm.key_points = SamplingSpec::Paper;
    s.planner.objective = Objective::Paper;
    s.planner.coverage = Coverage::Samples;
    s.planner.safety.enabled = false;
    s.planner.safety.max_joint_acceleration = None;
}

fn run(s: &Scenario) -> nullspace::sim::trace::Summary {
    let mut sim = Simulation::new(s).unwrap();
    run_to_end(
        &mut sim,
        s.planner.avoidance,
        |f| {
            assert!(frame_is_finite(f), "non-finite Frame at t = {}", f.t);
            Ok(())
        },
        |_, _| {},
    )
    .unwrap()
    .0
}

/// Every number of a Frame is finite (serde_json would write NaN as null, so check the values).
fn frame_is_finite(f: &nullspace::sim::Frame) -> bool {
    let poses = std::iter::once(&f.ee)
        .chain(std::iter::once(&f.target))
        .chain(f.obstacles.iter().map(|(_, p)| p));
    let pose_ok = poses
        .into_iter()
        .all(|p| p.position.iter().all(|x| x.is_finite()));
    let scalars = [
        f.t,
        f.k,
        f.sigma_min,
        f.damping,
        f.rate_scale,
        f.ee_error.position,
        f.ee_error.rotation,
    ];
    pose_ok
        && scalars
            .iter()
            .chain(&f.q)
            .chain(&f.qdot)
            .all(|x| x.is_finite())
        && f.d_hat
            .iter()
            .chain(f.clearance.iter())
            .all(|(_, x)| x.is_finite())
        && f.d_min.is_none_or(f64::is_finite)
}

/// Full length (320 s, 32,000 ticks): the acceptance run. With the defaults the clearance stays
/// positive; without avoidance the sphere hits the upper arm and the summary says when and where.
#[test]
fn stress_crossing_full_length_stays_clear_with_defaults_and_collides_without_avoidance() {
    let s = example("stress-crossing");
    let with = run(&s);
    assert_eq!(with.steps, 32_000);
    assert!(with.first_contact.is_none(), "{:?}", with.first_contact);
    let sphere = with.obstacles.get("sphere").unwrap();
    assert!(
        sphere.min_clearance > 0.1,
        "min clearance {}",
        sphere.min_clearance
    );
    assert!(with.engaged_steps > 0);

    let mut plain = s.clone();
    plain.planner.avoidance = false;
    let without = run(&plain);
    let contact = without
        .first_contact
        .expect("the sphere must hit the arm without avoidance");
    assert_eq!(contact.obstacle.as_str(), "sphere");
    assert_eq!(contact.link.as_str(), "S-E1");
    assert!(
        (100.0..120.0).contains(&contact.t),
        "contact at {}",
        contact.t
    );
    assert_eq!(without.engaged_steps, 0);
}

/// The paper's ten key points let the sphere slip between S and M1: d̂ stays > 0 while the true
/// clearance goes negative — the reason the default sampling is 3 points per segment.
#[test]
fn paper_key_points_miss_the_crossing_sphere() {
    let mut s = example("stress-crossing");
    paper_method(&mut s);
    s.duration = 115.0;
    let summary = run(&s);
    let sphere = summary.obstacles.get("sphere").unwrap();
    assert!(sphere.min_d_hat > 0.0);
    assert!(
        sphere.min_clearance < 0.0,
        "min clearance {}",
        sphere.min_clearance
    );
}

#[test]
fn paper_5_2_shortened_stays_clear_and_never_engages() {
    let mut s = example("paper-5-2");
    s.duration = 160.0;
    let summary = run(&s);
    assert!(summary.first_contact.is_none());
    for (_, o) in summary.obstacles.iter() {
        assert!(o.min_clearance > 1.0, "{o:?}");
        assert!(o.min_d_hat > s.planner.lambda, "{o:?}");
    }
    assert_eq!(summary.engaged_steps, 0);
    assert!(
        summary.final_ee_error.position < 0.05,
        "{:?}",
        summary.final_ee_error
    );
}

#[test]
fn paper_5_3_closest_approach_is_at_the_wrist_near_293_s() {
    // Shortened: from 280 s to 300 s is where the oscillating sphere comes closest; start there by
    // running at a coarser Δt up to it would change the path, so run the whole at Δt = 0.05 s.
    let mut s = example("paper-5-3-oscillating");
    paper_method(&mut s);
    s.planner.dt = 0.05;
    let summary = run(&s);
    assert!(summary.first_contact.is_none());
    let sphere = summary.obstacles.get("sphere").unwrap();
    assert!(
        sphere.min_clearance > 0.0 && sphere.min_clearance < 0.2,
        "{sphere:?}"
    );
    assert!(
        (285.0..300.0).contains(&sphere.min_clearance_t),
        "{sphere:?}"
    );
    assert_eq!(sphere.min_d_hat_point.as_str(), "W");
}

#[test]
fn no_obstacles_gives_null_d_min_and_no_alarm() {
    let mut s = example("paper-5-2");
    s.obstacles.clear();
    s.duration = 1.0;
    let mut sim = Simulation::new(&s).unwrap();
    let f = sim.step();
    assert!(f.d_min.is_none() && f.active.is_none() && !f.alarm && f.k == 0.0);
    let v: serde_json::Value = serde_json::to_value(f).unwrap();
    assert!(v["d_min"].is_null());
    assert_eq!(v["d_hat"], serde_json::json!({}));
    assert!(v["ee"]["orientation"]["quaternion"]["w"].is_number());
}

#[test]
fn frame_maps_are_keyed_by_id_in_scenario_order() {
    let mut sim = Simulation::new(&example("paper-5-2")).unwrap();
    let text = serde_json::to_string(sim.step()).unwrap();
    let sphere = text.find("\"sphere\":").unwrap();
    let hybrid = text.find("\"hybrid\":").unwrap();
    assert!(sphere < hybrid);
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["active"]["obstacle"], "hybrid"); // at t = 0 the hybrid is the nearer
    assert!(v["clearance"]["hybrid"].as_f64().unwrap() > 0.5);
    let back: nullspace::sim::Frame = serde_json::from_str(&text).unwrap();
    assert_eq!(back.d_hat.0.len(), 2);
}

fn ball(id: &str, at: [f64; 3]) -> ObstacleSpec {
    ObstacleSpec {
        id: id.into(),
        primitives: vec![PrimitiveSpec {
            shape: ShapeSpec::Sphere { radius: 0.3 },
            offset: PoseSpec::default(),
        }],
        pose: Some(PoseSpec {
            position: at,
            ..PoseSpec::default()
        }),
        motion: MotionSpec::Static,
        margin: 0.1,
        weight: 1.0,
        envelope: None,
    }
}

#[test]
fn mutations_are_validated_and_take_effect_at_the_next_tick() {
    let mut sim = Simulation::new(&example("paper-5-2")).unwrap();
    sim.step();
    // A ball right on the elbow: the alarm goes up at the next tick.
    let elbow = {
        let f = sim.step();
        assert!(!f.alarm);
        f.q.clone()
    };
    let _ = elbow;
    let frames = sim
        .arm::<7>()
        .unwrap()
        .frames(&nalgebra::SVector::from_column_slice(&sim.joints()));
    let e1 = frames.origin(3);
    sim.upsert_obstacle(ball("probe", [e1.x, e1.y, e1.z]))
        .unwrap();
    let f = sim.step();
    assert!(f.alarm);
    assert!(f.clearance.get("probe").unwrap() < &0.0);
    assert!(
        f.clearance_link
            .get("probe")
            .unwrap()
            .as_str()
            .contains("E1")
    );

    // Move it away, then give it a twist.
    sim.patch_obstacle(
        "probe",
        Some(PoseSpec {
            position: [20.0, 20.0, 20.0],
            ..PoseSpec::default()
        }),
        None,
    )
    .unwrap();
    assert!(!sim.step().alarm);
    sim.patch_obstacle(
        "probe",
        None,
        Some(TwistSpec {
            linear: [1.0, 0.0, 0.0],
            angular: [0.0; 3],
        }),
    )
    .unwrap();
    let x0 = sim.step().obstacles.get("probe").unwrap().position[0];
    let x1 = sim.step().obstacles.get("probe").unwrap().position[0];
    assert!((x1 - x0 - sim.dt()).abs() < 1e-12);

    // Errors.
    assert!(matches!(
        sim.patch_obstacle("nope", None, None),
        Err(SimError::UnknownObstacle { .. })
    ));
    let mut bad = ball("bad", [0.0; 3]);
    bad.primitives[0].shape = ShapeSpec::Sphere { radius: -1.0 };
    match sim.upsert_obstacle(bad) {
        Err(SimError::Invalid(e)) => assert_eq!(e.path, "primitives[0].shape.radius"),
        other => panic!("{other:?}"),
    }
    assert!(
        sim.set_planner(PlannerPatch {
            lambda: Some(-1.0),
            ..PlannerPatch::default()
        })
        .is_err()
    );
    assert!(sim.set_measured_joints(&[f64::NAN; 7]).is_err());

    sim.remove_obstacle("probe").unwrap();
    assert!(sim.step().clearance.get("probe").is_none());

    // Planner patch: sampling and avoidance.
    sim.set_planner(PlannerPatch {
        sampling: Some(SamplingSpec::Paper),
        avoidance: Some(false),
        ..PlannerPatch::default()
    })
    .unwrap();
    assert_eq!(sim.arm::<7>().unwrap().key_points().len(), 10);
    assert_eq!(sim.step().k, 0.0);

    // Measured joints replace the integrated ones at the next tick.
    let q = [0.1, 0.2, 0.3, -0.4, 0.5, -0.6, 0.7];
    sim.set_measured_joints(&q).unwrap();
    assert_eq!(sim.step().q, q);
}

/// One run's CSV and JSON Lines traces (20 ticks of stress-crossing): the header, and every cell
/// equal to its Frame's value (shortest round-trip forms: the same numbers exactly).
fn check_trace_pair(csv: &str, jsonl: &str, avoidance: bool) {
    let header = csv.lines().next().unwrap();
    assert_eq!(
        header,
        "t,q1,q2,q3,q4,q5,q6,q7,qd1,qd2,qd3,qd4,qd5,qd6,qd7,d_hat_sphere,d_hat_hybrid,d_min,k,\
         clearance_sphere,clearance_hybrid,ee_err_pos,ee_err_rot,alarm,\
         safety_state,task_scale,sigma_min,damping,rate_scale,\
         ee_x,ee_y,ee_z,ee_qw,ee_qx,ee_qy,ee_qz,\
         tracking_max_error,tracking_time_off_task,tracking_time_to_recover,\
         tracking_off_task_since"
    );
    assert_eq!(csv.lines().count(), 21);
    assert!(csv.lines().skip(1).all(|l| l.split(',').count() == 40));
    assert_eq!(jsonl.lines().count(), 20);
    let mut states = std::collections::BTreeSet::new();
    for (row, line) in csv.lines().skip(1).zip(jsonl.lines()) {
        let cells: Vec<&str> = row.split(',').collect();
        // A number cell; an empty one stands for null.
        let num = |i: usize| -> Option<f64> {
            (!cells[i].is_empty()).then(|| cells[i].parse().expect(cells[i]))
        };
        let frame: serde_json::Value = serde_json::from_str(line).unwrap();
        assert!(frame.get("key_points").is_none() && frame.get("link_points").is_none());
        assert_eq!(num(0), frame["t"].as_f64());
        for i in 0..7 {
            assert_eq!(num(1 + i), frame["q"][i].as_f64(), "{row}");
            assert_eq!(num(8 + i), frame["qdot"][i].as_f64(), "{row}");
        }
        assert_eq!(num(15), frame["d_hat"]["sphere"].as_f64());
        assert_eq!(num(16), frame["d_hat"]["hybrid"].as_f64());
        assert_eq!(num(17), frame["d_min"].as_f64());
        assert_eq!(num(18), frame["k"].as_f64());
        assert_eq!(num(19), frame["clearance"]["sphere"].as_f64());
        assert_eq!(num(20), frame["clearance"]["hybrid"].as_f64());
        assert_eq!(num(21), frame["ee_error"]["position"].as_f64());
        assert_eq!(num(22), frame["ee_error"]["rotation"].as_f64());
        assert_eq!(
            num(23),
            Some(f64::from(u8::from(frame["alarm"].as_bool().unwrap())))
        );
        assert_eq!(Some(cells[24]), frame["safety"]["state"].as_str(), "{row}");
        states.insert(cells[24].to_string());
        assert_eq!(num(25), frame["safety"]["task_scale"].as_f64());
        assert_eq!(num(26), frame["sigma_min"].as_f64());
        assert_eq!(num(27), frame["damping"].as_f64());
        assert_eq!(num(28), frame["rate_scale"].as_f64());
        for i in 0..3 {
            assert_eq!(num(29 + i), frame["ee"]["position"][i].as_f64(), "{row}");
        }
        // The quaternion, signed so that w ≥ 0 (q and −q are the same rotation).
        let q = &frame["ee"]["orientation"]["quaternion"];
        let q: Vec<f64> = ["w", "x", "y", "z"].map(|c| q[c].as_f64().unwrap()).into();
        let sign = if q[0] < 0.0 { -1.0 } else { 1.0 };
        assert!(num(32).unwrap() >= 0.0, "{row}");
        for (i, c) in q.iter().enumerate() {
            assert_eq!(num(32 + i).unwrap(), sign * c + 0.0, "{row}");
        }
        let norm: f64 = (0..4).map(|i| num(32 + i).unwrap().powi(2)).sum();
        assert!((norm - 1.0).abs() < 1e-12, "{row}");
        let t = &frame["tracking"];
        assert_eq!(num(36), t["max_error"].as_f64());
        assert_eq!(num(37), t["time_off_task"].as_f64());
        assert_eq!(num(38), t["time_to_recover"].as_f64());
        assert_eq!(num(39), t["off_task_since"].as_f64());
    }
    // Stress-crossing starts with both obstacles far: the supervisor reports `ok`.
    assert!(states.contains("ok"), "avoidance {avoidance}: {states:?}");
}

#[test]
fn simulate_writes_traces_summary_and_figures() {
    let mut s = example("stress-crossing");
    s.duration = 2.0;
    s.planner.dt = 0.1;
    let dir = std::env::temp_dir().join(format!("nullspace-sim-test-{}", std::process::id()));
    let summary = simulate_to_dir(
        &s,
        &dir,
        RunOptions {
            compare: true,
            progress: false,
            arm_points: false,
        },
    )
    .unwrap();
    assert_eq!(summary.run.steps, 20);
    assert!(summary.no_avoidance.is_some());
    // Both runs' traces: the same columns, the run without avoidance beside the other.
    for (csv_name, jsonl_name, avoidance) in [
        ("trace.csv", "trace.jsonl", true),
        ("trace_no_avoidance.csv", "trace_no_avoidance.jsonl", false),
    ] {
        let csv = std::fs::read_to_string(dir.join(csv_name)).unwrap();
        let jsonl = std::fs::read_to_string(dir.join(jsonl_name)).unwrap();
        check_trace_pair(&csv, &jsonl, avoidance);
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert!(summary["obstacles"]["sphere"]["min_clearance"].is_number());
    assert!(summary["no_avoidance"]["steps"].is_number());
    assert_eq!(summary["traces"]["csv"], "trace.csv");
    assert_eq!(summary["traces"]["jsonl"], "trace.jsonl");
    assert_eq!(
        summary["no_avoidance"]["traces"]["csv"],
        "trace_no_avoidance.csv"
    );
    assert_eq!(
        summary["no_avoidance"]["traces"]["jsonl"],
        "trace_no_avoidance.jsonl"
    );
    assert_eq!(summary["no_avoidance"]["avoidance"], false);
    for f in [
        "joint_rates.svg",
        "joint_rates_no_avoidance.svg",
        "d_hat_sphere.svg",
        "d_hat_hybrid.svg",
        "clearance.svg",
    ] {
        let svg = std::fs::read_to_string(dir.join(f)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<polyline"), "{f}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}
