//! The planning step on the paper's arm: FK + key points + Jacobian, and the full step for
//! N = 1 … 1000 obstacles of the paper's integer-exponent shapes (`step/obstacles`) and for the
//! C++ anchor's scene of superquadrics (`step/superquadrics`), over random configurations.

mod fixtures;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use fixtures::{Lcg, configurations, obstacles, paper_stack, superquadrics};
use nalgebra::{Isometry3, SVector, Vector6};
use nullspace::geometry::Primitive;
use nullspace::kinematics::Arm;
use nullspace::planner::{Planner, PlannerSettings, StepInput};
use std::hint::black_box;

fn bench_fk(c: &mut Criterion) {
    let arm = Arm::paper();
    let qs = configurations(&mut Lcg(7), 256);
    let mut points = Vec::with_capacity(16);
    let mut i = 0;
    c.bench_function("fk_jacobian", |b| {
        b.iter(|| {
            i = (i + 1) & 255;
            let f = arm.frames(black_box(&qs[i]));
            let j = arm.jacobian(&f);
            arm.key_point_positions(&f, &mut points);
            black_box((j, &points));
        })
    });
}

fn bench_step(c: &mut Criterion) {
    let arm = Arm::paper();
    let mut rng = Lcg(42);
    let qs = configurations(&mut rng, 256);
    let xdot = Vector6::new(-0.01, -0.002, -0.009, 0.0002, 0.007, 0.005);
    // The paper's method (min objective at the 10 key points, exact pseudo-inverse) is what the
    // hand-tuned figures of the issue measure; `objective` below compares it with the defaults.
    let settings = PlannerSettings::<7>::paper();
    let mut group = c.benchmark_group("step");
    // `obstacles`: the paper's shapes; `superquadrics`: the anchor's scene, the same step.
    let scenes = [1usize, 2, 10, 100, 1000]
        .map(|n| ("obstacles", n, obstacles(&mut rng, n)))
        .into_iter()
        .chain([2, 1000].map(|n| ("superquadrics", n, superquadrics(&mut Lcg(1234), n))));
    for (scene, n, (shapes, poses)) in scenes {
        let mut planner = Planner::new();
        let mut i = 0;
        group.bench_with_input(BenchmarkId::new(scene, n), &n, |b, _| {
            b.iter(|| {
                i = (i + 1) & 255;
                let r = planner.step(
                    &arm.posed(black_box(&qs[i])),
                    &StepInput::new(&shapes, &poses, xdot),
                    &settings,
                );
                black_box(r.qdot);
            })
        });
    }
    group.finish();

    // The same step along a smooth trajectory (a control loop: q moves by ≤ 1 mrad per tick), where
    // σ_min's power iteration starts from the previous eigenvector.
    let mut group = c.benchmark_group("step_trajectory");
    for n in [2usize, 100] {
        let (shapes, poses) = obstacles(&mut rng, n);
        let mut planner = Planner::new();
        let q0 = SVector::<f64, 7>::from([0.0, 1.15, 0.0, -1.47, 0.0, -0.87, 1.57]);
        let mut tick = 0u32;
        group.bench_with_input(BenchmarkId::new("obstacles", n), &n, |b, _| {
            b.iter(|| {
                tick = tick.wrapping_add(1);
                let phase = f64::from(tick % 10_000) * 1e-3;
                let q = q0 + SVector::<f64, 7>::from_fn(|i, _| 0.3 * (phase + i as f64).sin());
                let r = planner.step(
                    &arm.posed(black_box(&q)),
                    &StepInput::new(&shapes, &poses, xdot),
                    &settings,
                );
                black_box(r.qdot);
            })
        });
    }
    group.finish();
}

/// The defaults beside the paper's method: barrier objective + continuous coverage.
fn bench_objective(c: &mut Criterion) {
    let arm = Arm::paper();
    let mut rng = Lcg(99);
    let qs = configurations(&mut rng, 256);
    let xdot = Vector6::new(-0.01, -0.002, -0.009, 0.0002, 0.007, 0.005);
    let mut group = c.benchmark_group("objective");
    for n in [2usize, 100] {
        // Obstacles within reach of the arm, so that the band is populated.
        let (shapes, poses) = obstacles(&mut rng, n);
        for (label, settings) in [
            ("paper", PlannerSettings::<7>::paper()),
            ("barrier_continuous", PlannerSettings::<7>::default()),
        ] {
            let mut planner = Planner::new();
            let mut i = 0;
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter(|| {
                    i = (i + 1) & 255;
                    let r = planner.step(
                        &arm.posed(black_box(&qs[i])),
                        &StepInput::new(&shapes, &poses, xdot),
                        &settings,
                    );
                    black_box(r.qdot);
                })
            });
        }
    }
    group.finish();
}

/// Exact clearance of the five link capsules (radius 0.1 m) to the paper's two obstacles (the ball
/// and the cylinder + truncated cone stack, at their 5.2 starting poses), over random configurations:
/// every (segment, solid) pair measured, and the loop's broad phase (bounds first, last winner first).
fn bench_clearance(c: &mut Criterion) {
    use nalgebra::Point3;
    use nullspace::geometry::solid::clearance_capsule_solid;
    use nullspace::sim::run::{PlacedSolid, clearance_obstacle};
    let arm = Arm::paper();
    let qs = configurations(&mut Lcg(5), 256);
    let stack = paper_stack();
    let obstacles: Vec<(Vec<PlacedSolid>, Isometry3<f64>)> = [
        (
            vec![(Primitive::Sphere { radius: 0.5 }, Isometry3::identity())],
            Isometry3::translation(0.0, 4.1, 2.6),
        ),
        (stack.to_vec(), Isometry3::translation(0.5, 1.3, 2.4)),
    ]
    .into_iter()
    .map(|(prims, pose)| {
        let solids = prims
            .iter()
            .map(|(p, offset)| {
                let (solid, z) = p.true_solid();
                PlacedSolid {
                    bounding_radius: solid.bounding_radius(),
                    solid,
                    pose_body_solid: offset * Isometry3::translation(0.0, 0.0, z),
                }
            })
            .collect();
        (solids, pose)
    })
    .collect();
    let radii = [0.1; 5];
    let anchors = |q: &SVector<f64, 7>| -> Vec<Point3<f64>> {
        let f = arm.frames(q);
        (0..arm.anchors().len())
            .map(|a| Point3::from(arm.anchor_position(&f, a)))
            .collect()
    };
    let per_config: Vec<Vec<Point3<f64>>> = qs.iter().map(anchors).collect();
    let mut group = c.benchmark_group("clearance");
    let mut i = 0;
    group.bench_function("exact_all_pairs/2", |b| {
        b.iter(|| {
            i = (i + 1) & 255;
            let a = &per_config[i];
            let mut least = [f64::INFINITY; 2];
            for (o, (solids, pose)) in obstacles.iter().enumerate() {
                for placed in solids {
                    let pose_solid = pose * placed.pose_body_solid;
                    for s in 0..5 {
                        let d = clearance_capsule_solid(
                            &a[s],
                            &a[s + 1],
                            radii[s],
                            &placed.solid,
                            &pose_solid,
                        );
                        least[o] = least[o].min(d.distance);
                    }
                }
            }
            black_box(least);
        })
    });
    let mut hints = [(0, 0); 2];
    group.bench_function("broad_phase/2", |b| {
        b.iter(|| {
            i = (i + 1) & 255;
            let a = &per_config[i];
            for (o, (solids, pose)) in obstacles.iter().enumerate() {
                let c = clearance_obstacle(a, &radii, solids, pose, 2.0, hints[o]);
                hints[o] = (c.solid, c.segment);
                black_box(c.distance);
            }
        })
    });
    group.finish();
}

criterion_group!(
    benches,
    bench_fk,
    bench_step,
    bench_objective,
    bench_clearance
);
criterion_main!(benches);
