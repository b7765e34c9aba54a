//! Runs the planning step a fixed number of times (for instruction counts under callgrind):
//! `cargo run --release --example step_loop -- N_OBSTACLES STEPS [paper]` (`paper`: the paper's
//! settings, as in `benches/step.rs`; default: the planner's defaults).
use nalgebra::{Isometry3, SVector, Translation3, UnitQuaternion, Vector6};
use nullspace::geometry::{Envelope, ObstacleShape, Primitive};
use nullspace::kinematics::Arm;
use nullspace::planner::{Planner, PlannerSettings};

fn main() {
    let args: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (n, steps) = (
        args.first().copied().unwrap_or(2),
        args.get(1).copied().unwrap_or(10_000),
    );
    let arm = Arm::paper();
    let mut seed = 42u64;
    let mut rnd = |lo: f64, hi: f64| {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((seed >> 11) as f64 / (1u64 << 53) as f64)
    };
    // The bench's shapes: a sphere, a cylinder + truncated cone stack, a cuboid; cycled.
    let shapes: Vec<ObstacleShape> = (0..n)
        .map(|i| {
            let single = |p| ObstacleShape::single(p, 0.1, 1.0, Envelope::Enclosing);
            match i % 3 {
                0 => single(Primitive::Sphere { radius: 0.5 }),
                1 => ObstacleShape::new(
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
                ),
                _ => single(Primitive::Cuboid {
                    half_extents: [0.3, 0.2, 0.4],
                }),
            }
            .expect("valid")
        })
        .collect();
    let poses: Vec<Isometry3<f64>> = (0..n)
        .map(|_| {
            Isometry3::from_parts(
                Translation3::new(rnd(-6.0, 6.0), rnd(-6.0, 6.0), rnd(-2.0, 8.0)),
                UnitQuaternion::from_euler_angles(rnd(-3.0, 3.0), rnd(-1.5, 1.5), rnd(-3.0, 3.0)),
            )
        })
        .collect();
    let qs: Vec<SVector<f64, 7>> = (0..256)
        .map(|_| SVector::from_fn(|_, _| rnd(-3.0, 3.0)))
        .collect();
    let xdot = Vector6::new(-0.01, -0.002, -0.009, 0.0002, 0.007, 0.005);
    let settings = if std::env::args().any(|a| a == "paper") {
        PlannerSettings::<7>::paper()
    } else {
        PlannerSettings::<7>::default()
    };
    let mut planner = Planner::new();
    let mut sum = 0.0;
    let start = std::time::Instant::now();
    for i in 0..steps {
        sum += planner
            .step(&arm, &qs[i & 255], &shapes, &poses, &xdot, &settings)
            .qdot
            .sum();
    }
    let ns = start.elapsed().as_nanos() as f64 / steps as f64;
    println!("{n} obstacles: {ns:.0} ns/step ({sum:.3})");
}
