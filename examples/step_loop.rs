//! Runs the planning step a fixed number of times (for instruction counts under callgrind):
//! `cargo run --release --example step_loop -- N_OBSTACLES STEPS [paper] [superquadrics]`
//! (`paper`: the paper's settings, as in `benches/step.rs`; default: the planner's defaults).
//! The scene is the bench's: `step/obstacles`, or `step/superquadrics` (the anchor's).

#[path = "../benches/fixtures/mod.rs"]
mod fixtures;

use fixtures::{Lcg, configurations, obstacles, superquadrics};
use nalgebra::Vector6;
use nullspace::kinematics::Arm;
use nullspace::planner::{Planner, PlannerSettings, StepInput};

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
    let mut rng = Lcg(42);
    let qs = configurations(&mut rng, 256);
    let (shapes, poses) = if std::env::args().any(|a| a == "superquadrics") {
        superquadrics(&mut Lcg(1234), n)
    } else {
        obstacles(&mut rng, n)
    };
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
            .step(
                &arm.posed(&qs[i & 255]),
                &StepInput::new(&shapes, &poses, xdot),
                &settings,
            )
            .qdot
            .sum();
    }
    let ns = start.elapsed().as_nanos() as f64 / steps as f64;
    println!("{n} obstacles: {ns:.0} ns/step ({sum:.3})");
}
