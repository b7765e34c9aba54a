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

use super::Run;
use crate::frames::Pose;
use crate::planner::WarmStart;
use crate::planner::safety::Supervisor;
use crate::sim::clearance::ObstacleClearance;
use crate::sim::frame::{Frame, TrackingRecord};
use crate::sim::lookahead::Lookahead;
use crate::sim::scenario::{Scenario, ValidationError};

/// A simulation's state between two ticks (module doc).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SimState {
    step: u64,
    q: Vec<f64>,
    measured: Option<Vec<f64>>,
    qdot_prev: Vec<f64>,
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

impl<const N: usize> Run<N> {
    /// The state between this tick and the next (module doc).
    pub fn state(&self) -> SimState {
        SimState {
            frame: self.frame.clone(),
            ..self.carry()
        }
    }

    /// [`Run::state`] without the last Frame (a default one in its place, which allocates
    /// nothing): what [`Run::replan`] puts back after its tick.
    pub(super) fn carry(&self) -> SimState {
        let warm = self.controller.planner.warm_start();
        SimState {
            step: self.step,
            q: self.q.as_slice().to_vec(),
            measured: self.measured.map(|m| m.as_slice().to_vec()),
            qdot_prev: self.controller.qdot_prev.as_slice().to_vec(),
            obstacle_poses: self.world.poses.clone(),
            target_pose: self.world.target_pose,
            clearances: self.world.clearances.clone(),
            task_scale: self.controller.supervisor.task_scale(),
            lookahead: self.controller.lookahead.clone(),
            tracking: self.tracking,
            base: self.floating.as_ref().map(|b| BaseState {
                pose_world_base: b.pose_world_base,
                arm_frame_velocity: b.arm_frame_velocity,
            }),
            prediction_fallbacks: self.world.prediction_fallbacks,
            guard_multipliers: warm.guard_multipliers,
            guard_pairs: warm.guard_pairs,
            sigma_vector: warm.sigma_vector,
            sigma_lambda: warm.sigma_lambda,
            frame: Frame::default(),
        }
    }

    /// The simulation of a validated `scenario` (its current configuration: every obstacle,
    /// target and planner update applied) at `state`, taken by [`Run::state`] from a run of it.
    /// An error when the state does not fit the scenario (another joint or obstacle count, base
    /// or link set), never a panic.
    pub(super) fn resume(scenario: &Scenario, state: SimState) -> Result<Self, ValidationError> {
        let mut sim = Self::new(scenario)?;
        let misfit = |what: &str| Err(ValidationError::new("state", what.to_string()));
        if state.obstacle_poses.len() != sim.world.obstacles.len() {
            return misfit(
                "holds another number of obstacle poses than the scenario has obstacles",
            );
        }
        if state.clearances.len() > sim.world.obstacles.len()
            || state.clearances.iter().enumerate().any(|(i, c)| {
                c.segment >= sim.link_labels.len() || c.solid >= sim.world.obstacles[i].solids.len()
            })
        {
            return misfit("holds clearances of solids or links the scenario does not have");
        }
        if state.base.is_some() != sim.floating.is_some() {
            return misfit("is of another kind of base than the scenario's");
        }
        let joints = |v: &[f64]| v.len() == N;
        if !(joints(&state.q)
            && joints(&state.qdot_prev)
            && state.measured.as_deref().is_none_or(joints))
        {
            return misfit("holds another number of joints than the scenario's arm");
        }
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&state.q)
            && finite(&state.qdot_prev)
            && state.measured.as_deref().is_none_or(finite))
        {
            return misfit("holds joint angles or rates that are not finite");
        }
        sim.frame = sim.restore(state);
        Ok(sim)
    }

    /// Puts a fitting `state` (checked by [`Run::resume`], or taken by [`Run::carry`] from this
    /// run) in place of everything a tick hands to the next; answers its Frame, which the caller
    /// places.
    pub(super) fn restore(&mut self, state: SimState) -> Frame {
        self.step = state.step;
        self.q = SVector::from_column_slice(&state.q);
        self.measured = state.measured.as_deref().map(SVector::from_column_slice);
        self.controller.qdot_prev = SVector::from_column_slice(&state.qdot_prev);
        self.world.poses = state.obstacle_poses;
        self.world.target_pose = state.target_pose;
        self.world.clearances = state.clearances;
        self.controller.supervisor = Supervisor::resume(state.task_scale);
        self.controller.lookahead = state.lookahead;
        self.tracking = state.tracking;
        if let (Some(b), Some(s)) = (self.floating.as_mut(), state.base) {
            b.pose_world_base = s.pose_world_base;
            b.arm_frame_velocity = s.arm_frame_velocity;
        }
        self.world.prediction_fallbacks = state.prediction_fallbacks;
        self.controller.planner.set_warm_start(WarmStart {
            guard_multipliers: state.guard_multipliers,
            guard_pairs: state.guard_pairs,
            sigma_vector: state.sigma_vector,
            sigma_lambda: state.sigma_lambda,
        });
        state.frame
    }
}
