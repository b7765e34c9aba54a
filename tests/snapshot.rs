//! `Simulation::state` / `Simulation::resume`: a run stopped at any tick, written out as JSON and
//! resumed continues bit for bit as the run itself does — on every shipped example (the guard,
//! the lookahead, the supervisor, a free-floating base, the paper's method) — and a state that
//! does not fit its scenario is refused, never a panic.

use nullspace::sim::scenario::SamplingSpec;
use nullspace::sim::{Scenario, SimState, Simulation, parse_scenario};

fn scenarios() -> Vec<(String, Scenario)> {
    let dir = format!("{}/api/examples", env!("CARGO_MANIFEST_DIR"));
    let mut out = Vec::new();
    for sub in ["", "/adversarial"] {
        let mut paths: Vec<_> = std::fs::read_dir(format!("{dir}{sub}"))
            .unwrap()
            .map(|e| e.unwrap().path())
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        paths.sort();
        for p in paths {
            let s = parse_scenario(&std::fs::read_to_string(&p).unwrap()).unwrap();
            out.push((p.file_name().unwrap().to_string_lossy().into_owned(), s));
        }
    }
    assert!(out.len() >= 16, "the examples are missing");
    let (name, mut paper) = out[1].clone();
    paper.arm.key_points = SamplingSpec::Paper;
    paper.planner.safety.enabled = false;
    out.push((format!("{name} (paper method)"), paper));
    out
}

/// The state through its JSON text, as the store keeps it.
fn through_json(state: SimState) -> SimState {
    let text = serde_json::to_string(&state).unwrap();
    serde_json::from_str(&text).unwrap()
}

#[test]
fn a_resumed_run_continues_bit_for_bit() {
    for (name, scenario) in scenarios() {
        let mut run = Simulation::new(&scenario).unwrap();
        let total = run.total_steps();
        // Three stops: at the start, in the approach, and where the obstacles are near (the
        // guard's multipliers and the lookahead's choice are live).
        for stop in [0, total / 3, total / 2] {
            while run.steps_taken() < stop {
                run.step();
            }
            let mut resumed = Simulation::resume(&scenario, through_json(run.state())).unwrap();
            assert_eq!(resumed.steps_taken(), stop);
            assert_eq!(resumed.frame().to_json(), run.frame().to_json(), "{name}");
            let mut twin = run.clone();
            for _ in 0..300.min(total - stop) {
                let a = twin.step().to_json();
                let b = resumed.step().to_json();
                assert_eq!(
                    a,
                    b,
                    "{name}: resumed at tick {stop}, differs at tick {}",
                    twin.steps_taken()
                );
            }
        }
    }
}

#[test]
fn a_measured_joint_update_not_yet_taken_is_kept() {
    let (_, scenario) = scenarios().remove(1);
    let mut run = Simulation::new(&scenario).unwrap();
    for _ in 0..50 {
        run.step();
    }
    let mut q = run.joints();
    q[2] += 0.01;
    run.set_measured_joints(&q).unwrap();
    let mut resumed = Simulation::resume(&scenario, through_json(run.state())).unwrap();
    assert_eq!(resumed.joints(), q);
    assert_eq!(resumed.step().to_json(), run.step().to_json());
}

#[test]
fn a_state_that_does_not_fit_its_scenario_is_refused() {
    let all = scenarios();
    let with_obstacles = all.iter().find(|(_, s)| !s.obstacles.is_empty()).unwrap();
    let mut run = Simulation::new(&with_obstacles.1).unwrap();
    run.step();
    let mut fewer = with_obstacles.1.clone();
    fewer.obstacles.pop();
    let e = Simulation::resume(&fewer, run.state()).unwrap_err();
    assert_eq!(e.path, "state");
    assert!(e.message.contains("obstacle"), "{e}");

    let floating = all
        .iter()
        .find(|(n, _)| n.starts_with("free-floating"))
        .unwrap();
    let fixed = all
        .iter()
        .find(|(n, _)| n.starts_with("paper-5-2"))
        .unwrap();
    let mut f = Simulation::new(&floating.1).unwrap();
    f.step();
    let mut fixed_scenario = fixed.1.clone();
    fixed_scenario.obstacles = floating.1.obstacles.clone();
    let e = Simulation::resume(&fixed_scenario, f.state()).unwrap_err();
    assert!(e.message.contains("base"), "{e}");

    // A state edited by hand: a link index past the five, a NaN joint.
    let mut text: serde_json::Value = serde_json::to_value(run.state()).unwrap();
    text["clearances"][0]["segment"] = 9.into();
    let edited: SimState = serde_json::from_value(text).unwrap();
    let e = Simulation::resume(&with_obstacles.1, edited).unwrap_err();
    assert!(e.message.contains("links"), "{e}");
    let mut text: serde_json::Value = serde_json::to_value(run.state()).unwrap();
    text["q"][0] = serde_json::Value::Null;
    assert!(serde_json::from_value::<SimState>(text).is_err());
}

/// `Simulation::replan` plans the next tick without taking it: the state after it is the state
/// before, the next tick publishes the same Frame, and a run re-planned before every tick is the
/// run itself, bit for bit (what the server's re-plan on an update relies on for its replay).
#[test]
fn a_replan_is_the_next_tick_and_changes_nothing() {
    for (name, scenario) in scenarios() {
        let mut run = Simulation::new(&scenario).unwrap();
        let mut twin = run.clone();
        let total = run.total_steps();
        for stop in [0, total / 2] {
            while run.steps_taken() < stop {
                run.step();
                twin.step();
            }
            for _ in 0..200.min(total - stop) {
                let before = serde_json::to_string(&run.state()).unwrap();
                let planned = run.replan().to_json();
                assert_eq!(
                    serde_json::to_string(&run.state()).unwrap(),
                    before,
                    "{name}: the re-plan at tick {} changed the state",
                    run.steps_taken()
                );
                let taken = run.step().to_json();
                assert_eq!(planned, taken, "{name}: tick {}", run.steps_taken());
                assert_eq!(taken, twin.step().to_json(), "{name}");
            }
        }
    }
}

#[test]
fn a_replan_answers_an_update_before_its_tick() {
    use nullspace::sim::scenario::PoseSpec;
    let (_, scenario) = scenarios().remove(1);
    let mut run = Simulation::new(&scenario).unwrap();
    for _ in 0..50 {
        run.step();
    }
    let id = run.obstacle_ids().next().unwrap().to_string();
    let pose: PoseSpec = serde_json::from_str(r#"{"position": [0.5, 4.1, 2.6]}"#).unwrap();
    run.patch_obstacle(&id, Some(pose), None).unwrap();
    let mut q = run.joints();
    q[2] += 0.01;
    run.set_measured_joints(&q).unwrap();
    let planned = run.replan().clone();
    assert_eq!(planned.step, 50, "the next tick's, at the current time");
    assert_eq!(
        planned.obstacles.get(&id).unwrap().position,
        [0.5, 4.1, 2.6]
    );
    assert_eq!(planned.q, q, "planned from the measured joints");
    assert_eq!(run.frame().step, 49, "the last tick's Frame stays");
    assert_eq!(run.joints(), q, "the measured joints are still to be taken");
    assert_eq!(run.step().to_json(), planned.to_json());
}

/// The simulation answers for its scenario: every update shows in `Simulation::scenario` (a
/// patch's pose as the spec's pose, stopping a waypoint motion; its twist as a constant-twist
/// motion, from the pose a waypoint motion has reached; the target; planner settings and sampling; obstacles added and removed), and a new
/// simulation of that scenario resumed at the run's state continues the run bit for bit.
#[test]
fn the_simulation_answers_for_its_scenario() {
    use nullspace::sim::PlannerPatch;
    use nullspace::sim::scenario::{MotionSpec, PoseSpec, TwistSpec};
    let (_, scenario) = scenarios().remove(1);
    let mut run = Simulation::new(&scenario).unwrap();
    assert_eq!(
        serde_json::to_string(&run.scenario()).unwrap(),
        serde_json::to_string(&scenario).unwrap(),
        "before any update: the scenario as given"
    );
    for _ in 0..20 {
        run.step();
    }
    let pose: PoseSpec = serde_json::from_str(r#"{"position": [0.5, 4.1, 2.6]}"#).unwrap();
    let waypoints: MotionSpec = serde_json::from_str(
        r#"{"type": "waypoints", "waypoints": [{"t": 0, "pose": {"position": [1, 4, 3]}}, {"t": 5, "pose": {"position": [2, 4, 3]}}]}"#,
    )
    .unwrap();
    let mut moving = scenario.obstacles[0].clone();
    moving.id = "moving".into();
    moving.pose = None;
    moving.motion = waypoints;
    let mut set_off = moving.clone();
    set_off.id = "set-off".into();
    run.upsert_obstacle(moving).unwrap();
    run.upsert_obstacle(set_off).unwrap();
    for _ in 0..20 {
        run.step();
    }
    // Where the waypoints have brought it: from x = 1 at t = 0 to x = 2 at t = 5.
    let reached = [1.0 + run.time() / 5.0, 4.0, 3.0];
    let first = scenario.obstacles[0].id.clone();
    let twist = TwistSpec {
        linear: [0.0, -0.01, 0.0],
        angular: [0.0; 3],
    };
    run.patch_obstacle(&first, Some(pose), Some(twist)).unwrap();
    run.patch_obstacle("moving", Some(pose), None).unwrap();
    run.patch_obstacle("set-off", None, Some(twist)).unwrap();
    let mut target = scenario.target.clone();
    target.motion = MotionSpec::Static;
    run.set_target(target.clone()).unwrap();
    run.set_planner(PlannerPatch {
        k_max: Some(2.5),
        sampling: Some(SamplingSpec::Paper),
        ..PlannerPatch::default()
    })
    .unwrap();
    for _ in 0..20 {
        run.step();
    }

    let now = run.scenario();
    let spec = |id: &str| now.obstacles.iter().find(|o| o.id == id).unwrap();
    assert_eq!(spec(&first).pose, Some(pose));
    assert_eq!(
        spec(&first).motion,
        MotionSpec::Twist {
            linear: twist.linear,
            angular: twist.angular
        }
    );
    assert_eq!(spec("moving").pose, Some(pose));
    assert_eq!(
        spec("moving").motion,
        MotionSpec::Static,
        "a pose stops waypoints"
    );
    let set_off_pose = spec("set-off")
        .pose
        .expect("a twist sets waypoints off from a pose");
    for (got, want) in set_off_pose.position.iter().zip(reached) {
        assert!((got - want).abs() < 1e-12, "{set_off_pose:?}, {reached:?}");
    }
    assert_eq!(
        spec("set-off").motion,
        MotionSpec::Twist {
            linear: twist.linear,
            angular: twist.angular
        }
    );
    now.validate()
        .expect("the scenario with every update is a valid scenario");
    assert_eq!(now.target, target);
    assert_eq!(now.planner.k_max, 2.5);
    assert_eq!(now.arm.key_points, SamplingSpec::Paper);
    assert_eq!(now.obstacles.len(), scenario.obstacles.len() + 2);

    let mut resumed = Simulation::resume(&now, through_json(run.state())).unwrap();
    assert_eq!(resumed.frame().to_json(), run.frame().to_json());
    for _ in 0..50 {
        assert_eq!(resumed.step().to_json(), run.step().to_json());
    }
    run.remove_obstacle("moving").unwrap();
    run.remove_obstacle("set-off").unwrap();
    assert_eq!(run.scenario().obstacles.len(), scenario.obstacles.len());
}

/// One update of a live session, as the server applies them.
#[derive(Debug, Clone)]
enum Update {
    Steps(usize),
    /// A pose, a twist or both for the obstacle at this index (modulo the count).
    Patch {
        obstacle: usize,
        position: Option<[f64; 3]>,
        linear: Option<[f64; 3]>,
    },
    /// A new obstacle moving by waypoints, or (when the id exists) one replaced by it.
    Waypoints {
        id: usize,
        from: [f64; 3],
    },
    Remove {
        obstacle: usize,
    },
}

fn update() -> impl proptest::strategy::Strategy<Value = Update> {
    use proptest::prelude::*;
    let point = || proptest::array::uniform3(-5.0..5.0f64);
    prop_oneof![
        (1..15usize).prop_map(Update::Steps),
        (
            0..4usize,
            proptest::option::of(point()),
            proptest::option::of(point())
        )
            .prop_map(|(obstacle, position, linear)| Update::Patch {
                obstacle,
                position,
                linear: linear.map(|v| v.map(|x| x / 10.0)),
            }),
        (0..3usize, point()).prop_map(|(id, from)| Update::Waypoints { id, from }),
        (0..4usize).prop_map(|obstacle| Update::Remove { obstacle }),
    ]
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config::with_cases(48))]
    /// Whatever updates a session takes, in whatever order, the scenario it answers with is a
    /// valid scenario, and a simulation resumed from it and the run's state continues the run
    /// bit for bit — what the store restores a session from after a restart.
    #[test]
    fn every_sequence_of_updates_leaves_a_scenario_that_resumes(
        updates in proptest::collection::vec(update(), 1..12)
    ) {
        use nullspace::sim::scenario::{ObstacleSpec, PoseSpec, TwistSpec};
        let text = std::fs::read_to_string(format!(
            "{}/api/examples/stress-crossing.json",
            env!("CARGO_MANIFEST_DIR")
        ))
        .unwrap();
        let scenario = parse_scenario(&text).unwrap();
        let mut run = Simulation::new(&scenario).unwrap();
        let pose = |p: [f64; 3]| -> PoseSpec {
            serde_json::from_value(serde_json::json!({"position": p})).unwrap()
        };
        for u in &updates {
            let ids: Vec<String> = run.obstacle_ids().map(|i| i.to_string()).collect();
            match *u {
                Update::Steps(n) => (0..n).for_each(|_| { run.step(); }),
                Update::Patch { obstacle, position, linear } if !ids.is_empty() => {
                    let twist = linear.map(|linear| TwistSpec { linear, angular: [0.0; 3] });
                    run.patch_obstacle(&ids[obstacle % ids.len()], position.map(pose), twist)
                        .unwrap();
                }
                Update::Waypoints { id, from } => {
                    let spec: ObstacleSpec = serde_json::from_value(serde_json::json!({
                        "id": format!("wp{id}"),
                        "primitives": [{"shape": {"type": "sphere", "radius": 0.3}}],
                        "motion": {"type": "waypoints", "waypoints": [
                            {"t": 0, "pose": {"position": from}},
                            {"t": 30, "pose": {"position": [from[0] + 1.0, from[1], from[2]]}}]}
                    }))
                    .unwrap();
                    run.upsert_obstacle(spec).unwrap();
                }
                Update::Remove { obstacle } if !ids.is_empty() => {
                    run.remove_obstacle(&ids[obstacle % ids.len()]).unwrap();
                }
                _ => {}
            }
        }
        let now = run.scenario();
        proptest::prop_assert!(now.validate().is_ok(), "{:?}", now.validate());
        let mut resumed = Simulation::resume(&now, through_json(run.state())).unwrap();
        for _ in 0..3 {
            proptest::prop_assert_eq!(resumed.step().to_json(), run.step().to_json());
        }
    }
}
