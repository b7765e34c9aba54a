//! The free-floating generalised Jacobian of the paper's arm: J_g (with H_b, H_bm, J_b, J_m and the
//! base map) and the Θ̇ → base twist map. Target ≤ 2 µs each. And `free_floating_step`: the
//! planning step of a free-floating robot with N = 2 obstacles (paper 5.2), as the simulation
//! takes it each tick — J_g and the base map, the arm frame's motion, the obstacles moved into the
//! current base frame, `Planner::step_moving_base` — beside the fixed-base step on the same scene.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SVector, Translation3, UnitQuaternion, Vector3};
use nullspace::frames::Pose;
use nullspace::geometry::{Envelope, ObstacleShape, Primitive};
use nullspace::kinematics::Arm;
use nullspace::kinematics::free_floating::FreeFloatingModel;
use nullspace::planner::{Planner, PlannerSettings, StepInput};
use nullspace::sim::run::moving_base;
use std::hint::black_box;

fn free_floating(c: &mut Criterion) {
    let arm = Arm::paper();
    let model = FreeFloatingModel::paper_default();
    let pose_world_base = Pose::from_parts(
        Translation3::new(0.3, -1.2, 2.0),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.4, -0.2, 0.9)),
    );
    let q = SVector::<f64, 7>::from([0.1, 0.5, -0.3, 1.2, 0.4, -0.8, 0.2]);
    let qdot = SVector::<f64, 7>::from([0.02, -0.05, 0.04, 0.01, -0.03, 0.06, -0.02]);
    c.bench_function(
        "free_floating/jacobians (J_g, base map, H_b, H_bm, J_b, J_m)",
        |b| b.iter(|| model.jacobians(&arm, black_box(&pose_world_base), black_box(&q))),
    );
    c.bench_function("free_floating/base_twist (Θ̇ → t₀)", |b| {
        b.iter(|| {
            model.base_twist(
                &arm,
                black_box(&pose_world_base),
                black_box(&q),
                black_box(&qdot),
            )
        })
    });
    c.bench_function("free_floating/by_momentum (the cross-check route)", |b| {
        b.iter(|| {
            model.generalized_jacobian_by_momentum(&arm, black_box(&pose_world_base), black_box(&q))
        })
    });
}

/// The two obstacles of paper 5.2 at t = 0 (inertial frame), enclosing envelopes.
fn paper_5_2_obstacles() -> (Vec<ObstacleShape>, Vec<Pose>) {
    let shapes = vec![
        ObstacleShape::single(
            Primitive::Sphere { radius: 0.5 },
            0.1,
            1.0,
            Envelope::Enclosing,
        )
        .expect("valid"),
        ObstacleShape::new(
            &[
                (
                    Primitive::Cylinder {
                        radius: 0.3,
                        half_height: 0.4,
                    },
                    Pose::identity(),
                ),
                (
                    Primitive::TruncatedCone {
                        r_mid: 0.225,
                        slope: -0.375,
                        half_height: 0.2,
                    },
                    Pose::translation(0.0, 0.0, 0.6),
                ),
            ],
            0.1,
            1.0,
            Envelope::Enclosing,
        )
        .expect("valid"),
    ];
    let poses = vec![
        Pose::translation(0.0, 4.1, 2.6),
        Pose::translation(0.5, 1.3, 2.4),
    ];
    (shapes, poses)
}

fn free_floating_step(c: &mut Criterion) {
    let arm = Arm::paper();
    let model = FreeFloatingModel::paper_default();
    let pose_world_base = Pose::from_parts(
        Translation3::new(0.02, -0.01, -1.45),
        UnitQuaternion::from_scaled_axis(Vector3::new(0.05, -0.1, 0.03)),
    );
    let q = SVector::<f64, 7>::from([
        0.0,
        1.1519,
        0.0,
        -1.4661,
        0.0,
        -0.8727,
        std::f64::consts::FRAC_PI_2,
    ]);
    let xdot_e = nalgebra::Vector6::new(0.05, 0.02, 0.01, 0.002, -0.003, 0.001);
    let (shapes, poses_world) = paper_5_2_obstacles();
    // λ = 5 (the example's: the obstacles outside the band) and λ = 50 (inside: the gradient,
    // the continuous coverage and the null-space drive are all computed).
    for lambda in [5.0, 50.0] {
        let settings = PlannerSettings::<7> {
            lambda,
            ..PlannerSettings::default()
        };
        let mut poses_arm = poses_world.clone();
        let mut planner = Planner::new();
        c.bench_function(
            &format!("free_floating_step (J_g + base frame + step, N = 2, λ = {lambda})"),
            |b| {
                b.iter(|| {
                    let pose = black_box(&pose_world_base);
                    let jac = model.jacobians(&arm, pose, black_box(&q)).expect("valid");
                    let pose_world_arm = pose * model.pose_base_mount;
                    let pose_arm_world = pose_world_arm.inverse();
                    for (a, w) in poses_arm.iter_mut().zip(&poses_world) {
                        *a = pose_arm_world * w;
                    }
                    let moving = moving_base(&jac, pose, &pose_world_arm);
                    planner
                        .step(
                            &arm.posed(&q),
                            &StepInput {
                                moving: Some(&moving),
                                ..StepInput::new(&shapes, &poses_arm, xdot_e)
                            },
                            &settings,
                        )
                        .qdot
                })
            },
        );
        let mut planner = Planner::new();
        c.bench_function(
            &format!("fixed_base_step (same scene, N = 2, λ = {lambda})"),
            |b| {
                b.iter(|| {
                    planner
                        .step(
                            &arm.posed(black_box(&q)),
                            &StepInput::new(&shapes, &poses_world, xdot_e),
                            &settings,
                        )
                        .qdot
                })
            },
        );
    }
}

criterion_group!(benches, free_floating, free_floating_step);
criterion_main!(benches);
