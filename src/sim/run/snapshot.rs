//! A simulation's state between two ticks, for a session snapshot: everything one tick hands to
//! the next, so that [`Simulation::resume`] continues exactly as the run it was taken from would
//! have (bit for bit), and without stepping — what a restore shows does not depend on the
//! numerics of the build that restores it.
//!
//! What a tick carries: Θ (and a measured Θ not yet taken), the tick count, Θ̇ of the last tick
//! (acceleration bound, closing speeds), each obstacle's and the target's pose (twist-driven
//! bodies carry it as state), the clearance warm starts, the supervisor's α, the lookahead's
//! choice, the tracking record, a free-floating base's pose and frame velocity, the planner's warm
//! starts (the guard's multipliers, σ_min's eigenvector), the prediction fallback count and the last Frame. Everything else is rebuilt
//! from the scenario (the caller's current one: with every update applied) or by the next tick.

use nalgebra::{SVector, Vector3};
use serde::{Deserialize, Serialize};

use super::Simulation;
use crate::frames::Pose;
use crate::planner::WarmStart;
use crate::planner::safety::Supervisor;
use crate::sim::clearance::ObstacleClearance;
use crate::sim::frame::{Frame, TrackingRecord};
use crate::sim::lookahead::Lookahead;
use crate::sim::scenario::{LINK_NAMES, Scenario, ValidationError};

/// A simulation's state between two ticks (module doc).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimState {
    step: u64,
    q: SVector<f64, 7>,
    measured: Option<SVector<f64, 7>>,
    qdot_prev: SVector<f64, 7>,
    /// In the order of the scenario's obstacles.
    obstacle_poses: Vec<Pose>,
    target_pose: Pose,
    clearances: Vec<ObstacleClearance>,
    task_scale: f64,
    lookahead: Lookahead,
    tracking: TrackingRecord,
    base: Option<BaseState>,
    prediction_fallbacks: u64,
    guard_multipliers: [Vec<f64>; 2],
    guard_pairs: [Vec<(usize, usize)>; 2],
    sigma_vector: [f64; 6],
    sigma_lambda: f64,
    frame: Frame,
}

/// A free-floating base between two ticks.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct BaseState {
    pose_world_base: Pose,
    arm_frame_velocity: (Vector3<f64>, Vector3<f64>),
}

impl SimState {
    /// Ticks taken when the state was taken.
    pub fn steps_taken(&self) -> u64 {
        self.step
    }
}

impl Simulation {
    /// The state between this tick and the next (module doc).
    pub fn state(&self) -> SimState {
        let warm = self.planner.warm_start();
        SimState {
            step: self.step,
            q: self.q,
            measured: self.measured,
            qdot_prev: self.qdot_prev,
            obstacle_poses: self.poses.clone(),
            target_pose: self.target_pose,
            clearances: self.clearances.clone(),
            task_scale: self.supervisor.task_scale(),
            lookahead: self.lookahead.clone(),
            tracking: self.tracking,
            base: self.floating.as_ref().map(|b| BaseState {
                pose_world_base: b.pose_world_base,
                arm_frame_velocity: b.arm_frame_velocity,
            }),
            prediction_fallbacks: self.prediction_fallbacks,
            guard_multipliers: warm.guard_multipliers,
            guard_pairs: warm.guard_pairs,
            sigma_vector: warm.sigma_vector,
            sigma_lambda: warm.sigma_lambda,
            frame: self.frame.clone(),
        }
    }

    /// The simulation of `scenario` (its current configuration: every obstacle, target and
    /// planner update applied) at `state`, taken by [`Simulation::state`] from a run of it. An
    /// error when the scenario is invalid or the state does not fit it (another obstacle count,
    /// base or link set), never a panic.
    pub fn resume(scenario: &Scenario, state: SimState) -> Result<Self, ValidationError> {
        let mut sim = Self::new(scenario)?;
        let misfit = |what: &str| Err(ValidationError::new("state", what.to_string()));
        if state.obstacle_poses.len() != sim.obstacles.len() {
            return misfit(
                "holds another number of obstacle poses than the scenario has obstacles",
            );
        }
        if state.clearances.len() > sim.obstacles.len()
            || state.clearances.iter().enumerate().any(|(i, c)| {
                c.segment >= LINK_NAMES.len() || c.solid >= sim.obstacles[i].solids.len()
            })
        {
            return misfit("holds clearances of solids or links the scenario does not have");
        }
        if state.base.is_some() != sim.floating.is_some() {
            return misfit("is of another kind of base than the scenario's");
        }
        let finite = |v: &SVector<f64, 7>| v.iter().all(|x| x.is_finite());
        if !(finite(&state.q)
            && finite(&state.qdot_prev)
            && state.measured.is_none_or(|m| finite(&m)))
        {
            return misfit("holds joint angles or rates that are not finite");
        }
        sim.step = state.step;
        sim.q = state.q;
        sim.measured = state.measured;
        sim.qdot_prev = state.qdot_prev;
        sim.poses = state.obstacle_poses;
        sim.target_pose = state.target_pose;
        sim.clearances = state.clearances;
        sim.supervisor = Supervisor::resume(state.task_scale);
        sim.lookahead = state.lookahead;
        sim.tracking = state.tracking;
        if let (Some(b), Some(s)) = (sim.floating.as_mut(), state.base) {
            b.pose_world_base = s.pose_world_base;
            b.arm_frame_velocity = s.arm_frame_velocity;
        }
        sim.prediction_fallbacks = state.prediction_fallbacks;
        sim.planner.set_warm_start(WarmStart {
            guard_multipliers: state.guard_multipliers,
            guard_pairs: state.guard_pairs,
            sigma_vector: state.sigma_vector,
            sigma_lambda: state.sigma_lambda,
        });
        sim.frame = state.frame;
        Ok(sim)
    }
}
