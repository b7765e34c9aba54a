//! The planner's hot path allocates nothing once its report is warmed up (a counting allocator).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use nalgebra::{Isometry3, SVector, Vector6};
use nullspace::geometry::{Envelope, ObstacleShape, Primitive};
use nullspace::kinematics::{Arm, KeyPointSampling};
use nullspace::planner::{Planner, PlannerSettings, StepInput};

/// Counts allocations made by the thread under test only (the test harness allocates on its own threads).
struct Counting;

thread_local! {
    static COUNT_HERE: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    if COUNT_HERE.with(Cell::get) {
        COUNT.with(|c| c.set(c.get() + 1));
    }
}

fn allocations() -> usize {
    COUNT.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn the_counter_sees_an_allocation() {
    COUNT_HERE.with(|c| c.set(true));
    let before = allocations();
    let v = std::hint::black_box(vec![1u8; 64]);
    let after = allocations();
    COUNT_HERE.with(|c| c.set(false));
    assert_eq!(v.len(), 64);
    assert!(after > before);
}

#[test]
fn the_step_allocates_nothing_after_warm_up() {
    let shapes: Vec<ObstacleShape> = (0..50)
        .map(|i| {
            let p = match i % 3 {
                0 => Primitive::Sphere { radius: 0.4 },
                1 => Primitive::Cylinder {
                    radius: 0.3,
                    half_height: 0.4,
                },
                _ => Primitive::Cuboid {
                    half_extents: [0.2, 0.3, 0.4],
                },
            };
            ObstacleShape::single(p, 0.1, 1.0, Envelope::Enclosing).unwrap()
        })
        .collect();
    let poses: Vec<_> = (0..50)
        .map(|i| Isometry3::translation(1.0 + 0.1 * i as f64, 2.0, 0.05 * i as f64))
        .collect();
    for sampling in [KeyPointSampling::Paper, KeyPointSampling::PerSegment(3)] {
        let arm = Arm::paper_with(sampling);
        let mut planner = Planner::<7>::new();
        let settings = PlannerSettings {
            joint_rate_limits: Some(SVector::from([0.1; 7])),
            ..PlannerSettings::default()
        };
        let xdot = Vector6::new(0.01, -0.01, 0.0, 0.0, 0.01, 0.0);
        let q0 = SVector::from([0.0, 1.15, 0.0, -1.47, 0.0, -0.87, 1.57]);
        planner.step(
            &arm.posed(&q0),
            &StepInput::new(&shapes, &poses, xdot),
            &settings,
        );
        let before = allocations();
        COUNT_HERE.with(|c| c.set(true));
        let mut sum = 0.0;
        for k in 0..1000 {
            let q = q0 + SVector::from([1e-3 * k as f64; 7]);
            let r = planner.step(
                &arm.posed(&q),
                &StepInput::new(&shapes, &poses, xdot),
                &settings,
            );
            sum += r.qdot.sum() + r.d_hat_min.unwrap_or(0.0);
        }
        COUNT_HERE.with(|c| c.set(false));
        let after = allocations();
        assert!(sum.is_finite());
        assert_eq!(
            after - before,
            0,
            "{sampling:?}: {} allocations in 1000 steps",
            after - before
        );
    }
}
