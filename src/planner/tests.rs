use super::*;
use crate::frames::{pose_from_parts, rotation_from_euler_xyz};
use crate::geometry::{Envelope, Primitive};
use crate::kinematics::{Arm, KeyPointSampling};
use approx::assert_relative_eq;
use nalgebra::{Isometry3, Rotation3, Translation3, UnitQuaternion};
use proptest::prelude::*;

fn joints() -> impl Strategy<Value = SVector<f64, 7>> {
    proptest::array::uniform7(-3.0..3.0f64).prop_map(SVector::from)
}

fn twist6() -> impl Strategy<Value = Vector6<f64>> {
    proptest::array::uniform6(-0.2..0.2f64).prop_map(Vector6::from)
}

fn scene() -> (Vec<ObstacleShape>, Vec<Pose>) {
    let cyl = ObstacleShape::new(
        &[
            (
                Primitive::Cylinder {
                    radius: 0.3,
                    half_height: 0.4,
                },
                Isometry3::identity(),
            ),
            (
                Primitive::TruncatedCone {
                    r_mid: 0.225,
                    slope: -0.1875,
                    half_height: 0.2,
                },
                Isometry3::translation(0.0, 0.0, 0.6),
            ),
        ],
        0.1,
        1.0,
        Envelope::Enclosing,
    )
    .unwrap();
    let ball = ObstacleShape::single(
        Primitive::Sphere { radius: 0.5 },
        0.1,
        1.0,
        Envelope::Enclosing,
    )
    .unwrap();
    let box_ = ObstacleShape::single(
        Primitive::Cuboid {
            half_extents: [0.3, 0.2, 0.4],
        },
        0.05,
        2.0,
        Envelope::Paper,
    )
    .unwrap();
    let poses = vec![
        pose_from_parts(
            &Vector3::new(0.5, 1.3, 2.4),
            &rotation_from_euler_xyz(&Vector3::new(0.1, 0.2, 0.3)),
        ),
        pose_from_parts(
            &Vector3::new(0.0, 4.1, 2.6),
            &rotation_from_euler_xyz(&Vector3::new(-0.4, 0.0, 0.9)),
        ),
        pose_from_parts(
            &Vector3::new(2.0, -1.0, 4.0),
            &rotation_from_euler_xyz(&Vector3::new(0.7, -0.3, 0.2)),
        ),
    ];
    (vec![cyl, ball, box_], poses)
}

fn d_hat_min_at(
    arm: &Arm<7>,
    q: &SVector<f64, 7>,
    shapes: &[ObstacleShape],
    poses: &[Pose],
) -> (f64, Option<Active>) {
    let mut planner = Planner::new();
    let r = planner.step(
        &arm.posed(q),
        &StepInput::new(shapes, poses, Vector6::zeros()),
        &PlannerSettings::default(),
    );
    (r.d_hat_min.unwrap(), r.active)
}

proptest! {
    /// The mirrored triangle is the full product bit for bit (signed zeros and all), for 6, 7 and
    /// 8 joints, entries of any sign and magnitude including zeros.
    #[test]
    fn the_normal_matrix_is_the_full_product_bit_for_bit(
        entries in proptest::collection::vec(prop_oneof![-1e3..1e3f64, Just(0.0), Just(-0.0)], 48)
    ) {
        fn check<const N: usize>(entries: &[f64]) -> Result<(), TestCaseError> {
            let j = Jacobian::<N>::from_fn(|r, c| entries[r * 8 + c]);
            let full: SMatrix<f64, 6, 6> = j * j.transpose();
            let mirrored = normal_matrix(&j);
            for r in 0..6 {
                for c in 0..6 {
                    prop_assert_eq!(mirrored[r][c].to_bits(), full[(r, c)].to_bits(), "({}, {}) of a 6×{}", r, c, N);
                }
            }
            Ok(())
        }
        check::<6>(&entries)?;
        check::<7>(&entries)?;
        check::<8>(&entries)?;
    }

    #[test]
    fn null_space_motion_leaves_the_tool_twist_unchanged(q in joints(), v in proptest::array::uniform7(-1.0..1.0f64)) {
        let arm = Arm::paper();
        let j = arm.jacobian(&arm.frames(&q));
        let (_, sigma_min, _) = pseudo_inverse_apply(&j, &Vector6::zeros(), &Singularity::EXACT);
        prop_assume!(sigma_min > 1e-3);
        let projected = null_space_projection(&j, &SVector::from(v));
        prop_assert!((j * projected).norm() < 1e-10, "J (I − J⁺J) v = {}", (j * projected).norm());
    }

    #[test]
    fn without_avoidance_the_step_realises_the_task(q in joints(), xdot in twist6()) {
        let arm = Arm::paper();
        let (shapes, poses) = scene();
        let mut planner = Planner::new();
        let settings = PlannerSettings { avoidance: false, ..PlannerSettings::default() };
        planner.step(&arm.posed(&q), &StepInput::new(&shapes, &poses, xdot), &settings);
        prop_assume!(planner.sigma_min() > settings.singularity.sigma_threshold);
        let r = planner.report();
        prop_assert_eq!(r.k, 0.0);
        prop_assert!((r.jacobian * r.qdot - xdot).norm() < 1e-10);
    }

    #[test]
    fn with_avoidance_the_task_is_still_met(q in joints(), xdot in twist6()) {
        // The null-space term does not disturb the end-effector: J·Θ̇ = ẋ for any k.
        let arm = Arm::paper();
        let (shapes, mut poses) = scene();
        // Put the ball right at the elbow so that k > 0.
        let elbow = arm.frames(&q).origin(3);
        poses[1] = Isometry3::from_parts(Translation3::from(elbow + Vector3::new(0.0, 0.0, 0.9)), UnitQuaternion::identity());
        let mut planner = Planner::new();
        let settings = PlannerSettings::default();
        planner.step(&arm.posed(&q), &StepInput::new(&shapes, &poses, xdot), &settings);
        prop_assume!(planner.sigma_min() > settings.singularity.sigma_threshold);
        let r = planner.report();
        prop_assert!(r.k > 0.0);
        prop_assert!((r.jacobian * r.qdot - xdot).norm() < 1e-10);
    }

    #[test]
    fn gradient_matches_central_differences(q in joints(), n in 0usize..3) {
        let sampling = if n == 0 { KeyPointSampling::Paper } else { KeyPointSampling::PerSegment(n) };
        let arm = Arm::paper_with(sampling);
        let (shapes, poses) = scene();
        let mut planner = Planner::new();
        let r = planner.step(&arm.posed(&q), &StepInput::new(&shapes, &poses, Vector6::zeros()), &PlannerSettings::default());
        let (grad, active) = (r.grad_h, r.active);
        let h = 1e-6;
        for c in 0..7 {
            let mut qp = q;
            qp[c] += h;
            let mut qm = q;
            qm[c] -= h;
            let (fp, ap) = d_hat_min_at(&arm, &qp, &shapes, &poses);
            let (fm, am) = d_hat_min_at(&arm, &qm, &shapes, &poses);
            // H is a minimum: only differentiable where the active triple does not change.
            prop_assume!(ap == active && am == active);
            let fd = (fp - fm) / (2.0 * h);
            prop_assert!((grad[c] - fd).abs() <= 1e-5 * grad.norm().max(1.0), "joint {c}: {} vs {fd}", grad[c]);
        }
    }

    #[test]
    fn pseudo_distance_is_unchanged_when_arm_and_obstacles_move_together(q in joints(), delta in -3.0..3.0f64) {
        // Turning joint 1 turns the whole arm about the base z axis; turn the obstacles with it.
        let arm = Arm::paper();
        let (shapes, poses) = scene();
        let turn = Isometry3::rotation(Vector3::z() * delta);
        let turned: Vec<Pose> = poses.iter().map(|p| turn * p).collect();
        let mut q2 = q;
        q2[0] += delta;
        let mut a = Planner::new();
        let mut b = Planner::new();
        let ra = a.step(&arm.posed(&q), &StepInput::new(&shapes, &poses, Vector6::zeros()), &PlannerSettings::default());
        let rb = b.step(&arm.posed(&q2), &StepInput::new(&shapes, &turned, Vector6::zeros()), &PlannerSettings::default());
        for (x, y) in ra.d_hat.iter().zip(&rb.d_hat) {
            prop_assert!((x - y).abs() <= 1e-9 * x.abs().max(1.0), "{x} vs {y}");
        }
        prop_assert_eq!(ra.active, rb.active);
    }
}

#[test]
fn adaptive_gain_follows_eq_36() {
    let (k_m, lambda) = (0.1, 5.0);
    assert_eq!(adaptive_gain(5.0, k_m, lambda), 0.0);
    assert_eq!(adaptive_gain(7.0, k_m, lambda), 0.0);
    assert_relative_eq!(adaptive_gain(2.5, k_m, lambda), 0.1 * 0.25, epsilon = 1e-16);
    assert_eq!(adaptive_gain(0.0, k_m, lambda), k_m);
    assert_eq!(adaptive_gain(-3.0, k_m, lambda), k_m);
    // Continuous at both ends of the band.
    assert!((adaptive_gain(1e-12, k_m, lambda) - k_m).abs() < 1e-12);
    assert!(adaptive_gain(lambda - 1e-9, k_m, lambda) < 1e-18);
}

#[test]
fn no_obstacles_gives_no_gain_and_no_distance() {
    let arm = Arm::paper();
    let mut planner = Planner::new();
    let xdot = Vector6::new(0.01, 0.0, -0.02, 0.0, 0.01, 0.0);
    let r = planner.step(
        &arm.posed(&SVector::from([0.1; 7])),
        &StepInput::new(&[], &[], xdot),
        &PlannerSettings::default(),
    );
    assert_eq!(r.k, 0.0);
    assert_eq!(r.d_hat_min, None);
    assert_eq!(r.active, None);
    assert!(r.d_hat.is_empty());
    assert!(r.qdot.iter().all(|v| v.is_finite()));
    assert_relative_eq!(r.jacobian * r.qdot, xdot, epsilon = 1e-12);
}

#[test]
fn joint_rate_limits_scale_uniformly() {
    let arm = Arm::paper();
    let mut planner = Planner::new();
    let xdot = Vector6::new(0.5, -0.3, 0.2, 0.1, 0.0, 0.2);
    let q = SVector::from([0.3, 1.0, -0.2, -1.2, 0.4, -0.8, 1.0]);
    let free = planner
        .step(
            &arm.posed(&q),
            &StepInput::new(&[], &[], xdot),
            &PlannerSettings::default(),
        )
        .qdot;
    let limit = free.amax() / 4.0;
    let settings = PlannerSettings {
        joint_rate_limits: Some(SVector::from([limit; 7])),
        ..PlannerSettings::default()
    };
    let r = planner.step(&arm.posed(&q), &StepInput::new(&[], &[], xdot), &settings);
    assert_relative_eq!(r.rate_scale, 0.25, epsilon = 1e-12);
    assert_relative_eq!(r.qdot, free * 0.25, epsilon = 1e-14);
    assert!(r.qdot.amax() <= limit * (1.0 + 1e-12));
}

#[test]
fn sigma_min_along_a_trajectory_matches_the_svd() {
    // The planner's σ_min is warm (shifted by the last value): it must stay exact as J moves,
    // slowly and in jumps, including toward and away from the singular stretch q = 0.
    let arm = Arm::paper();
    let mut planner = Planner::new();
    let settings = PlannerSettings::<7>::paper();
    for tick in 0..400 {
        let t = f64::from(tick);
        let scale = if tick % 50 == 49 { 3.0 } else { 1.0 } * (1.0 - t / 400.0);
        let q = SVector::<f64, 7>::from_fn(|i, _| scale * (0.8 + 0.01 * t + i as f64).sin());
        planner.step(
            &arm.posed(&q),
            &StepInput::new(&[], &[], Vector6::zeros()),
            &settings,
        );
        let svd_min = planner
            .report()
            .jacobian
            .svd(false, false)
            .singular_values
            .min();
        assert_relative_eq!(
            planner.sigma_min(),
            svd_min,
            max_relative = 1e-9,
            epsilon = 1e-12
        );
    }
}

#[test]
fn sigma_min_matches_the_svd() {
    let arm = Arm::paper();
    for q in [
        [0.1, 0.7, -0.3, -1.1, 0.5, -0.9, 1.2],
        [0.0, 1e-3, 0.0, -1.0, 0.0, 6e-4, 0.0],
        [2.0, -1.0, 0.5, 0.3, -2.0, 1.0, 0.1],
    ] {
        let j = arm.jacobian(&arm.frames(&SVector::from(q)));
        let svd_min = j.svd(false, false).singular_values.min();
        let (_, sigma_min, _) = pseudo_inverse_apply(&j, &Vector6::zeros(), &Singularity::EXACT);
        assert_relative_eq!(sigma_min, svd_min, max_relative = 1e-9);
    }
}

#[test]
fn near_a_singularity_damping_engages_and_rates_stay_finite() {
    let arm = Arm::paper();
    let mut planner = Planner::new();
    let xdot = Vector6::new(0.05, 0.05, 0.0, 0.0, 0.0, 0.1);
    // Shoulder and wrist aligned (q2 = q6 = 0) with the elbow straight: a singular stretch.
    for q in [[0.0; 7], [0.0, 1e-7, 0.0, 0.0, 0.0, 1e-7, 0.0]] {
        planner.step(
            &arm.posed(&SVector::from(q)),
            &StepInput::new(&[], &[], xdot),
            &PlannerSettings::default(),
        );
        assert!(planner.sigma_min() < 0.02);
        let r = planner.report();
        assert!(r.damping > 0.0);
        assert!(r.qdot.iter().all(|v| v.is_finite()));
        assert!(
            r.qdot.norm() < 100.0,
            "damped rates stay bounded: {}",
            r.qdot.norm()
        );
    }
}

#[test]
fn damping_is_continuous_at_the_threshold() {
    let arm = Arm::paper();
    let j = arm.jacobian(&arm.frames(&SVector::from([0.1, 0.7, -0.3, -1.1, 0.5, -0.9, 1.2])));
    let (_, sigma, _) = pseudo_inverse_apply(&j, &Vector6::zeros(), &Singularity::EXACT);
    let just_below = Singularity {
        sigma_threshold: sigma * (1.0 + 1e-9),
        max_damping: 0.05,
    };
    let (_, _, mu) = pseudo_inverse_apply(&j, &Vector6::zeros(), &just_below);
    assert!(mu < 1e-5, "μ = {mu} just below the threshold");
}

#[test]
fn the_active_point_is_the_one_that_sees_the_obstacle() {
    // A ball placed right beside the elbow point E1 makes E1 (index 2) the active point.
    let arm = Arm::paper();
    let q = SVector::from([0.0, 1.15, 0.0, -1.47, 0.0, -0.87, 1.57]);
    let f = arm.frames(&q);
    let e1 = arm.key_point_position(&f, 2);
    let ball = ObstacleShape::single(Primitive::Sphere { radius: 0.3 }, 0.1, 1.0, Envelope::Paper)
        .unwrap();
    let pose = Isometry3::from_parts(
        Translation3::from(e1 + Vector3::new(0.5, 0.0, 0.0)),
        Rotation3::identity().into(),
    );
    let mut planner = Planner::new();
    let r = planner.step(
        &arm.posed(&q),
        &StepInput::new(&[ball], &[pose], Vector6::zeros()),
        &PlannerSettings::default(),
    );
    assert_eq!(
        r.active,
        Some(Active {
            obstacle: 0,
            point: 2,
            primitive: 0
        })
    );
    assert!(r.k > 0.0);
    // S at E1 = (0.5/0.3)² − 1, minus the margin.
    assert_relative_eq!(
        r.d_hat_min.unwrap(),
        (0.5f64 / 0.3).powi(2) - 1.0 - 0.1,
        epsilon = 1e-9
    );
}
