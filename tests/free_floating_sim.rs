//! The free-floating base end to end: the planner on J_g, the base pose integrated from momentum
//! conservation, Frames in the inertial frame, the heavy-base limit and the validation of mass
//! properties (`base.mode = "free_floating"`, docs/free_floating_sim.md).

use nalgebra::{SVector, Vector3, Vector6};
use nullspace::frames::Pose;
use nullspace::geometry::{Envelope, ObstacleShape, Primitive};
use nullspace::kinematics::Arm;
use nullspace::kinematics::free_floating::FreeFloatingModel;
use nullspace::planner::{MovingBase, Planner, PlannerSettings, StepInput};
use nullspace::sim::scenario::SafetyMode;
use nullspace::sim::{Frame, Scenario, Simulation, parse_scenario};
use serde_json::Value;

fn example(name: &str) -> String {
    let path = format!("{}/api/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn free_floating() -> Scenario {
    parse_scenario(&example("free-floating-5-2")).unwrap()
}

fn edited(f: impl FnOnce(&mut Value)) -> String {
    let mut v: Value = serde_json::from_str(&example("free-floating-5-2")).unwrap();
    f(&mut v);
    v.to_string()
}

fn pose(f: &Frame) -> Pose {
    f.base
        .expect("a free-floating Frame carries the base")
        .pose
        .to_pose()
}

fn run(s: &Scenario) -> Vec<Frame> {
    let mut sim = Simulation::new(s).unwrap();
    let mut frames = Vec::with_capacity(sim.total_steps() as usize);
    while !sim.done() {
        frames.push(sim.step().clone());
    }
    frames
}

#[test]
fn fixed_base_frames_have_no_base_and_free_floating_ones_do() {
    let mut fixed = Simulation::new(&parse_scenario(&example("paper-5-2")).unwrap()).unwrap();
    assert!(fixed.step().base.is_none());
    assert_eq!(fixed.pose_world_arm(), Pose::identity());
    let mut sim = Simulation::new(&free_floating()).unwrap();
    let f = sim.step().clone();
    // The default initial pose puts the mount at the inertial origin: the base CoM 1.5 m below.
    let b = f.base.unwrap();
    assert_eq!(b.pose.position, [0.0, 0.0, -1.5]);
    assert!(
        Vector3::from(b.twist.angular).norm() > 1e-4,
        "the base recoils"
    );
    assert_ne!(
        sim.pose_world_arm(),
        Pose::identity(),
        "the mount has moved after one tick"
    );
}

/// The end effector's displacement over one tick is J_g·Θ̇·Δt (to the tick's second-order term),
/// not the fixed-base J_m·Θ̇·Δt, in the inertial frame.
#[test]
fn ee_moves_by_j_g_times_qdot_over_one_tick() {
    // The check is first order in Θ̇·Δt; its 2e-3 holds at the rates of a 0.1/s tracking gain (at
    // the default 0.5/s the residual grows with |Θ̇|·Δt, to 0.8 % in the first seconds).
    let s = parse_scenario(&edited(|v| {
        v["planner"]["tracking"] = serde_json::json!({"position_gain": 0.1, "rotation_gain": 0.1});
    }))
    .unwrap();
    let model = FreeFloatingModel::paper_default();
    let arm = Arm::paper();
    let mut sim = Simulation::new(&s).unwrap();
    let dt = sim.dt();
    for tick in 0..3000 {
        let f0 = sim.step().clone();
        let f1 = sim.step().clone();
        if tick % 500 != 0 {
            continue;
        }
        let q = SVector::from_column_slice(&f0.q);
        let qdot = SVector::from_column_slice(&f0.qdot);
        let jac = model.jacobians(&arm, &pose(&f0), &q).unwrap();
        let moved = Vector3::from(f1.ee.position) - Vector3::from(f0.ee.position);
        let by_j_g = (jac.j_g * qdot).fixed_rows::<3>(0) * dt;
        let by_j_m = (jac.j_m * qdot).fixed_rows::<3>(0) * dt;
        let scale = by_j_g.norm();
        assert!(scale > 1e-7, "t = {}: the arm moves", f0.t);
        assert!(
            (moved - by_j_g).norm() < 2e-3 * scale,
            "t = {}: moved {moved:?}, J_g·Θ̇·Δt {by_j_g:?}",
            f0.t
        );
        assert!(
            (moved - by_j_m).norm() > 20.0 * (moved - by_j_g).norm(),
            "t = {}: the fixed-base J would predict it as well",
            f0.t
        );
        // Rotation too: the angle between the two ee orientations is |ω_e|·Δt.
        let r0 = f0.ee.orientation.to_quaternion();
        let r1 = f1.ee.orientation.to_quaternion();
        let turned = (r1 * r0.inverse()).scaled_axis();
        let w = (jac.j_g * qdot).fixed_rows::<3>(3) * dt;
        assert!(
            (turned - w).norm() < 2e-3 * w.norm().max(1e-9),
            "t = {}",
            f0.t
        );
    }
}

/// Over the whole 320 s example the total linear and angular momentum of base + links stays zero
/// (≤ 1e-9 relative to the largest body momentum), and the system centre of mass stays put.
#[test]
fn momentum_stays_zero_and_the_system_com_stays_put_over_320_s() {
    let s = free_floating();
    let model = FreeFloatingModel::paper_default();
    let arm = Arm::paper();
    let frames = run(&s);
    assert_eq!(frames.len(), 32_000);
    let (mut worst_p, mut worst_l) = (0.0f64, 0.0f64);
    let mut com0 = None;
    let mut com_drift = 0.0f64;
    for f in &frames {
        let b = f.base.unwrap();
        let cfg = model.configuration(&arm, &b.pose.to_pose(), &SVector::from_column_slice(&f.q));
        let t0 = Vector6::from_iterator(b.twist.linear.into_iter().chain(b.twist.angular));
        let h = model.momentum(&cfg, &t0, &SVector::from_column_slice(&f.qdot));
        if h.max_body_linear > 0.0 {
            worst_p = worst_p.max(h.linear.norm() / h.max_body_linear);
        }
        if h.max_body_angular > 0.0 {
            worst_l = worst_l.max(h.angular_about_base_com.norm() / h.max_body_angular);
        }
        let com = model
            .jacobians(&arm, &b.pose.to_pose(), &SVector::from_column_slice(&f.q))
            .unwrap()
            .position_world_system_com;
        let c0 = *com0.get_or_insert(com);
        com_drift = com_drift.max((com - c0).norm());
    }
    eprintln!("momentum: linear {worst_p:.2e}, angular {worst_l:.2e}; CoM drift {com_drift:.2e} m");
    assert!(worst_p <= 1e-9, "linear momentum {worst_p:e}");
    assert!(worst_l <= 1e-9, "angular momentum {worst_l:e}");
    // Explicit Euler on Θ with the base twist of the tick's start: O(Δt) drift of the CoM.
    assert!(com_drift < 1e-3, "system CoM drifted {com_drift} m");
}

fn scaled_base(factor: f64) -> Scenario {
    let model = FreeFloatingModel::paper_default();
    let m = model.base.mass * factor;
    let i = model.base.inertia * factor;
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|r| (0..3).map(|c| i[(r, c)]).collect())
        .collect();
    parse_scenario(&edited(|v| {
        v["base"]["mass_properties"] = serde_json::json!({"base": {"mass": m, "inertia": rows}});
    }))
    .unwrap()
}

fn max_joint_difference(a: &[Frame], b: &[Frame]) -> f64 {
    a.iter()
        .zip(b)
        .flat_map(|(x, y)| x.q.iter().zip(&y.q).map(|(p, q)| (p - q).abs()))
        .fold(0.0, f64::max)
}

/// As the base's mass and inertia grow, the free-floating run approaches the fixed-base one (both
/// with the supervisor: a free-floating base does not take the predictive guard yet).
#[test]
fn a_heavy_base_approaches_the_fixed_base_run() {
    let mut fixed = parse_scenario(&example("paper-5-2")).unwrap();
    fixed.duration = 120.0;
    fixed.planner.safety.mode = SafetyMode::Supervisor;
    let fixed = run(&fixed);
    let mut diffs = Vec::new();
    for factor in [1.0, 1e4, 1e8] {
        let mut s = scaled_base(factor);
        s.duration = 120.0;
        diffs.push(max_joint_difference(&run(&s), &fixed));
    }
    eprintln!("max |Θ_ff − Θ_fixed| for base ×1, ×1e4, ×1e8: {diffs:?}");
    assert!(
        diffs[0] > 1e-2,
        "the default base recoils visibly: {diffs:?}"
    );
    assert!(diffs[1] < diffs[0] * 1e-2, "{diffs:?}");
    assert!(diffs[2] < 1e-6, "×1e8: {diffs:?}");
}

fn err(text: &str) -> nullspace::sim::ValidationError {
    match parse_scenario(text) {
        Ok(_) => panic!("accepted: {text}"),
        Err(e) => e,
    }
}

#[test]
fn bad_mass_properties_name_their_field() {
    let link = serde_json::json!({"mass": 60.0, "com": [0, 0, 0],
        "inertia": [[2, 0, 0], [0, 2, 0], [0, 0, 1]]});
    let links = |f: &dyn Fn(&mut Value)| {
        let mut l = vec![link.clone(); 7];
        f(&mut l[3]);
        Value::from(l)
    };
    let cases: Vec<(String, &str, &str)> = vec![
        (
            edited(|v| {
                v["base"]["mass_properties"] =
                    serde_json::json!({"links": links(&|l| l["inertia"][0][1] = 1.0.into())})
            }),
            "base.mass_properties.links[3].inertia",
            "symmetric",
        ),
        (
            edited(|v| {
                v["base"]["mass_properties"] = serde_json::json!({"links": links(&|l| {
                    l["inertia"] = serde_json::json!([[1, 0, 0], [0, 1, 0], [0, 0, 5]])
                })})
            }),
            "base.mass_properties.links[3].inertia",
            "triangle",
        ),
        (
            edited(|v| {
                v["base"]["mass_properties"] =
                    serde_json::json!({"links": links(&|l| l["mass"] = (-1.0).into())})
            }),
            "base.mass_properties.links[3].mass",
            "> 0",
        ),
        (
            edited(|v| {
                v["base"]["mass_properties"] = serde_json::json!({"links": vec![link.clone(); 6]})
            }),
            "base.mass_properties.links",
            "(7), got 6",
        ),
        (
            edited(|v| {
                v["arm"] = serde_json::json!({"dh": vec![serde_json::json!({"d": 1.0}); 8]});
                v["initial_joints"] = serde_json::json!(vec![0.0; 8]);
            }),
            "base.mass_properties.links",
            "required for an arm of 8 joints",
        ),
        (
            edited(|v| {
                v["base"]["mass_properties"] = serde_json::json!({"base": {"mass": 100.0,
                    "inertia": [[-1, 0, 0], [0, 1, 0], [0, 0, 1]]}})
            }),
            "base.mass_properties.base.inertia",
            "positive definite",
        ),
        (
            edited(|v| {
                v["base"]["mass_properties"] = serde_json::json!({"base": {"mass": 0.0,
                    "inertia": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}})
            }),
            "base.mass_properties.base.mass",
            "> 0",
        ),
        (
            edited(|v| {
                v["base"]["mass_properties"] =
                    serde_json::json!({"mount": {"position": [0, 0, 1e300]}})
            }),
            "base.mass_properties.mount.position[2]",
            "within",
        ),
        (
            edited(|v| {
                v["base"]["mode"] = "free_floating".into();
                v["base"]["initial_pose"] = serde_json::json!({"orientation": {"quaternion": {"w": 0, "x": 0, "y": 0, "z": 0}}})
            }),
            "base.initial_pose.orientation.quaternion",
            "norm",
        ),
        (
            edited(|v| v["base"]["mass_properties"] = serde_json::json!({"bass": {}})),
            "base.mass_properties.bass",
            "unknown field",
        ),
        (
            edited(|v| v["base"]["mode"] = "floating".into()),
            "base.mode",
            "unknown variant",
        ),
        (
            edited(|v| v["base"] = serde_json::json!({"mode": "fixed", "initial_pose": {}})),
            "base.initial_pose",
            "only for",
        ),
    ];
    for (text, path, message) in cases {
        let e = err(&text);
        assert_eq!(e.path, path, "{e}");
        assert!(e.message.contains(message), "{e}");
    }
    // A valid set of other links is accepted.
    let ok = edited(|v| {
        v["base"]["mass_properties"] = serde_json::json!({"links": vec![link.clone(); 7]})
    });
    assert!(parse_scenario(&ok).is_ok());
}

/// ∇d̂ with a moving base: the derivative of d̂ along Θ when every joint step also moves the arm's
/// base frame by (V, Ω)·δΘ, the obstacle fixed in the inertial frame — a finite-difference oracle.
#[test]
fn moving_base_gradient_matches_finite_differences() {
    let arm = Arm::paper();
    let model = FreeFloatingModel::paper_default();
    let q = SVector::<f64, 7>::from([0.1, 1.0, -0.2, -1.3, 0.3, -0.8, 1.4]);
    let shape = ObstacleShape::single(
        Primitive::Sphere { radius: 0.5 },
        0.1,
        1.0,
        Envelope::Enclosing,
    )
    .unwrap();
    let obstacle = Pose::translation(1.5, 1.2, 3.0);
    // The arm frame's motion per unit Θ̇ at the identity base-frame pose (A = W here).
    let pose_world_base = model.pose_base_mount.inverse();
    let jac = model.jacobians(&arm, &pose_world_base, &q).unwrap();
    let lever = -pose_world_base.translation.vector;
    let mut frame_motion = jac.base_map;
    for c in 0..7 {
        let w = jac.base_map.fixed_view::<3, 1>(3, c).into_owned();
        let v = jac.base_map.fixed_view::<3, 1>(0, c) + w.cross(&lever);
        frame_motion.fixed_view_mut::<3, 1>(0, c).copy_from(&v);
    }
    let moving = MovingBase {
        jacobian: jac.j_g,
        frame_motion,
    };
    let settings = PlannerSettings::<7>::paper();
    let mut planner = Planner::new();
    let shapes = [shape];
    let grad = planner
        .step(
            &arm.posed(&q),
            &StepInput {
                moving: Some(&moving),
                ..StepInput::new(&shapes, &[obstacle], Vector6::zeros())
            },
            &settings,
        )
        .grad_h;
    let fixed_grad = planner
        .step(
            &arm.posed(&q),
            &StepInput::new(&shapes, &[obstacle], Vector6::zeros()),
            &settings,
        )
        .grad_h;
    let d_at = |planner: &mut Planner<7>, dq: &SVector<f64, 7>| -> f64 {
        // The arm frame after δΘ: origin moved by V·δΘ, turned by Ω·δΘ; the obstacle seen from it.
        let t = frame_motion * dq;
        let frame = Pose::from_parts(
            nalgebra::Translation3::from(t.fixed_rows::<3>(0).into_owned()),
            nalgebra::UnitQuaternion::from_scaled_axis(t.fixed_rows::<3>(3).into_owned()),
        );
        let seen = frame.inverse() * obstacle;
        planner
            .step(
                &arm.posed(&(q + dq)),
                &StepInput::new(&shapes, &[seen], Vector6::zeros()),
                &settings,
            )
            .d_hat_min
            .unwrap()
    };
    let h = 1e-6;
    let mut worst = 0.0f64;
    for j in 0..7 {
        let mut e = SVector::<f64, 7>::zeros();
        e[j] = h;
        let fd = (d_at(&mut planner, &e) - d_at(&mut planner, &-e)) / (2.0 * h);
        worst = worst.max((fd - grad[j]).abs());
    }
    // The rotation is a second-order term in δΘ, so the central difference sees only the linear one.
    assert!(
        worst < 1e-5 * grad.norm(),
        "worst {worst}, |∇| {}",
        grad.norm()
    );
    assert!(
        (grad - fixed_grad).norm() > 1e-2 * grad.norm(),
        "the base term matters here"
    );
}
