//! The free-floating generalised Jacobian of the paper's arm: J_g (with H_b, H_bm, J_b, J_m and the
//! base map) and the Θ̇ → base twist map. Target ≤ 2 µs each.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::{SVector, Translation3, UnitQuaternion, Vector3};
use nullspace::frames::Pose;
use nullspace::kinematics::Arm;
use nullspace::kinematics::free_floating::FreeFloatingModel;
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

criterion_group!(benches, free_floating);
criterion_main!(benches);
