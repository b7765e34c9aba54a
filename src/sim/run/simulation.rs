//! [`Simulation`]: a [`Run`] of whatever joint count its scenario's arm has (6 to 12), behind
//! one type. Every method forwards to the run; only [`Simulation::arm`] and
//! [`Simulation::free_floating_model`] name the count, as a type parameter the caller asks for.

use std::any::Any;

use super::{PlannerPatch, Run, SimError, SimState};
use crate::frames::Pose;
use crate::geometry::ObstacleShape;
use crate::kinematics::Arm;
use crate::kinematics::free_floating::FreeFloatingModel;
use crate::sim::ValidationError;
use crate::sim::frame::{Frame, Label, ObstacleId};
use crate::sim::joints::with_joints;
use crate::sim::scenario::{ObstacleSpec, PlannerSpec, PoseSpec, Scenario, TargetSpec, TwistSpec};

/// A running simulation (a [`Run`] of the scenario's joint count).
#[derive(Debug, Clone)]
pub struct Simulation(Joints);

// One per session: the bytes a smaller arm leaves unused cost less than a box's indirection.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
enum Joints {
    J6(Run<6>),
    J7(Run<7>),
    J8(Run<8>),
    J9(Run<9>),
    J10(Run<10>),
    J11(Run<11>),
    J12(Run<12>),
}

/// `each!(joints, run => expr)`: `expr` on the run, whatever its joint count.
macro_rules! each {
    ($joints:expr, $run:ident => $body:expr) => {
        match $joints {
            Joints::J6($run) => $body,
            Joints::J7($run) => $body,
            Joints::J8($run) => $body,
            Joints::J9($run) => $body,
            Joints::J10($run) => $body,
            Joints::J11($run) => $body,
            Joints::J12($run) => $body,
        }
    };
}

/// `Joints::from(run)` for every joint count.
macro_rules! variants {
    ($($variant:ident($n:literal)),*) => {
        $(impl From<Run<$n>> for Joints {
            fn from(run: Run<$n>) -> Self {
                Joints::$variant(run)
            }
        })*
    };
}
variants!(J6(6), J7(7), J8(8), J9(9), J10(10), J11(11), J12(12));

impl Simulation {
    /// Validates `scenario` and builds the simulation at t = 0.
    pub fn new(scenario: &Scenario) -> Result<Self, ValidationError> {
        scenario.validate()?;
        with_joints!(scenario.arm.joint_count(), N => Ok(Self(Run::<N>::new(scenario)?.into())))
    }

    /// The simulation of `scenario` (its current configuration: every obstacle, target and
    /// planner update applied) at `state`, taken by [`Simulation::state`] from a run of it. An
    /// error when the scenario is invalid or the state does not fit it (another joint or
    /// obstacle count, base or link set), never a panic.
    pub fn resume(scenario: &Scenario, state: SimState) -> Result<Self, ValidationError> {
        scenario.validate()?;
        with_joints!(scenario.arm.joint_count(), N => {
            Ok(Self(Run::<N>::resume(scenario, state)?.into()))
        })
    }

    /// The state between this tick and the next (see [`SimState`]).
    pub fn state(&self) -> SimState {
        each!(&self.0, s => s.state())
    }

    /// The number of joints.
    pub fn joint_count(&self) -> usize {
        each!(&self.0, s => s.q.len())
    }

    /// The N-joint arm (with its current key-point sampling); `None` when the arm has another
    /// number of joints than N.
    pub fn arm<const N: usize>(&self) -> Option<&Arm<N>> {
        each!(&self.0, s => (s as &dyn Any).downcast_ref::<Run<N>>().map(|r| &r.arm))
    }

    /// The free-floating model (mass properties) of an N-joint arm; `None` for a fixed base or
    /// another joint count.
    pub fn free_floating_model<const N: usize>(&self) -> Option<&FreeFloatingModel<N>> {
        each!(&self.0, s => (s as &dyn Any).downcast_ref::<Run<N>>()?.free_floating_model())
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        each!(&self.0, s => s.name())
    }

    /// The scenario as the simulation now is: the one it was built from with every update
    /// applied (obstacles, target, planner settings, key-point sampling). The one source of a
    /// session's configuration: [`Simulation::resume`] of it at [`Simulation::state`] continues
    /// this run, and a new simulation of it is the run's reset.
    pub fn scenario(&self) -> Scenario {
        each!(&self.0, s => s.scenario())
    }

    /// Each obstacle's spec with every update applied, in order.
    pub fn obstacle_specs(&self) -> impl Iterator<Item = &ObstacleSpec> {
        each!(&self.0, s => s.world.obstacles.as_slice())
            .iter()
            .map(|o| &o.spec)
    }

    /// Current time t = step·Δt, s.
    pub fn time(&self) -> f64 {
        each!(&self.0, s => s.time())
    }

    /// Control period Δt, s.
    pub fn dt(&self) -> f64 {
        each!(&self.0, s => s.dt())
    }

    /// Ticks taken so far.
    pub fn steps_taken(&self) -> u64 {
        each!(&self.0, s => s.steps_taken())
    }

    /// Ticks in the scenario's duration (⌈duration/Δt⌉).
    pub fn total_steps(&self) -> u64 {
        each!(&self.0, s => s.total_steps())
    }

    /// Whether the scenario's duration has been simulated (stepping further still works).
    pub fn done(&self) -> bool {
        each!(&self.0, s => s.done())
    }

    /// Θ that the next tick starts from, rad, one per joint.
    pub fn joints(&self) -> Vec<f64> {
        each!(&self.0, s => s.joints())
    }

    /// Current planner settings.
    pub fn planner_spec(&self) -> &PlannerSpec {
        each!(&self.0, s => s.planner_spec())
    }

    /// Obstacle ids, in order.
    pub fn obstacle_ids(&self) -> impl Iterator<Item = &ObstacleId> {
        each!(&self.0, s => s.world.obstacles.as_slice())
            .iter()
            .map(|o| &o.id)
    }

    /// Each obstacle's id and the shape the planner evaluates (envelope applied), in order.
    pub fn obstacle_shapes(&self) -> impl Iterator<Item = (&ObstacleId, &ObstacleShape)> {
        let (obstacles, shapes) =
            each!(&self.0, s => (s.world.obstacles.as_slice(), s.world.shapes.as_slice()));
        obstacles.iter().map(|o| &o.id).zip(shapes)
    }

    /// The spec of obstacle `id` with every update applied (a patch's pose and twist in it; not
    /// its current pose, which its motion has moved on).
    pub fn obstacle_spec(&self, id: &str) -> Option<&ObstacleSpec> {
        each!(&self.0, s => s.obstacle_spec(id))
    }

    /// Key point names, in the order of [`Frame::key_points`].
    pub fn key_point_names(&self) -> &[Label] {
        each!(&self.0, s => s.key_point_names())
    }

    /// Link segment names (O-S, S-E1, E1-E2, E2-W, W-T for the paper's anchors).
    pub fn link_names(&self) -> &[Label] {
        each!(&self.0, s => s.link_names())
    }

    /// The capsule radius of every link segment, m (the scenario's `link_radii`, or a URDF's).
    pub fn link_radii(&self) -> &[f64] {
        each!(&self.0, s => s.link_radii())
    }

    /// Ticks at which the paper's Euler prediction hit β = ±90° and the exact rule was used.
    pub fn prediction_fallbacks(&self) -> u64 {
        each!(&self.0, s => s.prediction_fallbacks())
    }

    /// The last Frame (the default Frame before the first step).
    pub fn frame(&self) -> &Frame {
        each!(&self.0, s => s.frame())
    }

    /// ᵂT_A: the pose of the arm's base frame (DH frame 0) in the inertial frame; identity for
    /// a fixed base.
    pub fn pose_world_arm(&self) -> Pose {
        each!(&self.0, s => s.pose_world_arm())
    }

    /// ᵂT_B: the pose of the free-floating base's CoM frame in the inertial frame; `None` when fixed.
    pub fn pose_world_base(&self) -> Option<Pose> {
        each!(&self.0, s => s.pose_world_base())
    }

    /// Adds an obstacle, or replaces the one with the same id (keeping its place in the order).
    pub fn upsert_obstacle(&mut self, spec: ObstacleSpec) -> Result<(), SimError> {
        each!(&mut self.0, s => s.upsert_obstacle(spec))
    }

    /// Replaces an obstacle's current pose and/or gives it a constant twist from now on.
    pub fn patch_obstacle(
        &mut self,
        id: &str,
        pose: Option<PoseSpec>,
        twist: Option<TwistSpec>,
    ) -> Result<(), SimError> {
        each!(&mut self.0, s => s.patch_obstacle(id, pose, twist))
    }

    /// Removes an obstacle.
    pub fn remove_obstacle(&mut self, id: &str) -> Result<(), SimError> {
        each!(&mut self.0, s => s.remove_obstacle(id))
    }

    /// Replaces the target.
    pub fn set_target(&mut self, target: TargetSpec) -> Result<(), SimError> {
        each!(&mut self.0, s => s.set_target(target))
    }

    /// Changes planner settings.
    pub fn set_planner(&mut self, patch: PlannerPatch) -> Result<(), SimError> {
        each!(&mut self.0, s => s.set_planner(patch))
    }

    /// Uses these measured joint angles (rad, one per joint) instead of the integrated ones at
    /// the next tick.
    pub fn set_measured_joints(&mut self, q: &[f64]) -> Result<(), SimError> {
        each!(&mut self.0, s => s.set_measured_joints(q))
    }

    /// Records how late (s) the caller started the last tick against its schedule in the last
    /// Frame's `late` (a realtime server's measure; the simulation keeps no time of its own).
    pub fn set_late(&mut self, late: f64) {
        let late = if late.is_finite() { late.max(0.0) } else { 0.0 };
        each!(&mut self.0, s => s.frame.late = late)
    }

    /// The Frame the next tick would publish, planned now against the world as it is, without
    /// taking the tick: the state stays as it was (bit for bit), and [`Simulation::step`]
    /// publishes this same Frame unless something changes in between. [`Simulation::frame`]
    /// stays the last tick's.
    pub fn replan(&mut self) -> &Frame {
        each!(&mut self.0, s => s.replan())
    }

    /// One control period: plan at the current time, publish the Frame, advance the state.
    pub fn step(&mut self) -> &Frame {
        each!(&mut self.0, s => s.step())
    }
}
