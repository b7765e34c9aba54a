//! The planner's hot path allocates nothing once its report is warmed up (a counting allocator);
//! the memory budget's estimate of a session is close to what its state allocates.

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
    /// Bytes allocated less bytes freed while counting, on this thread.
    static LIVE: Cell<i64> = const { Cell::new(0) };
}

fn note() {
    if COUNT_HERE.with(Cell::get) {
        COUNT.with(|c| c.set(c.get() + 1));
    }
}

fn live(delta: i64) {
    if COUNT_HERE.with(Cell::get) {
        LIVE.with(|l| l.set(l.get() + delta));
    }
}

fn allocations() -> usize {
    COUNT.with(Cell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        live(layout.size() as i64);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        live(-(layout.size() as i64));
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        live(new_size as i64 - layout.size() as i64);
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

/// A scenario of the paper's arm with `n` obstacles of `p` spheres each.
fn scenario_of(n: usize, p: usize) -> nullspace::sim::Scenario {
    let obstacles: Vec<serde_json::Value> = (0..n)
        .map(|i| {
            let primitives: Vec<serde_json::Value> = (0..p)
                .map(|j| {
                    serde_json::json!({"shape": {"type": "sphere", "radius": 0.05},
                    "offset": {"position": [0.01 * j as f64, 0.0, 0.0]}})
                })
                .collect();
            serde_json::json!({"id": format!("o{i}"), "primitives": primitives,
                "pose": {"position": [3.0 + 0.01 * i as f64, 4.1, 2.6]},
                "motion": {"type": "twist", "linear": [0.0, -0.035, 0.0]}})
        })
        .collect();
    serde_json::from_value(serde_json::json!({
        "name": "budget",
        "initial_joints": [0.0, 1.151917306316258, 0.0, -1.466076571675237, 0.0, -0.872664625997165, std::f64::consts::FRAC_PI_2],
        "target": {"pose": {"position": [0.68, 0.55, 5.6]}},
        "obstacles": obstacles,
        "duration": 100.0
    }))
    .expect("scenario")
}

/// The estimate (less its fixed part for the task, channels and handle, which this does not
/// build) is within 20 % of what a session's core, planner state and full history allocate.
#[test]
fn the_memory_estimate_is_close_to_what_a_session_allocates() {
    use nullspace::server::budget::{SESSION_BYTES, session_bytes};
    use nullspace::server::history::History;
    use nullspace::server::replay::Core;
    for (n, p) in [(0, 1), (20, 1), (100, 8)] {
        let scenario = scenario_of(n, p);
        LIVE.with(|l| l.set(0));
        COUNT_HERE.with(|c| c.set(true));
        let mut core = Core::new(&scenario).expect("core");
        let mut history = History::default();
        // One real step (the planner's per-obstacle state), then a full history of its frame.
        let mut frame = core.sim.step().clone();
        for step in 0..3000 {
            frame.step = step;
            history.record(&frame);
        }
        drop(frame);
        let allocated = LIVE.with(Cell::get);
        COUNT_HERE.with(|c| c.set(false));
        let estimate = (session_bytes(&core) - SESSION_BYTES) as f64;
        let ratio = allocated as f64 / estimate;
        assert!(
            (0.8..=1.2).contains(&ratio),
            "{n} obstacles × {p}: allocated {allocated} B, estimated {estimate} B"
        );
        drop((core, history));
    }
}
