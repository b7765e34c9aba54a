//! What a session is between two ticks, and the one path every change takes: an [`Update`]
//! resolved by [`Core::resolve`] and applied by [`Core::apply`], live and on rebuild from the
//! store alike, so the two cannot diverge; and the [`CoreSnapshot`] a rebuild starts from
//! instead of the creation request.
//!
//! The session's configuration is the simulation's: [`Simulation::scenario`] answers it with
//! every update applied (the patch rules live in `sim::world`), so the server keeps no copy of
//! its own to patch alongside.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::command::Update;
use super::error::ApiError;
use super::twist;
use crate::frames::Pose;
use crate::sim::scenario::{
    MAX_DURATION, MAX_OBSTACLES, MAX_SPEED, ObstacleSpec, Scenario, TwistSpec,
};
use crate::sim::{SimState, Simulation};

/// A [`Core`] between two ticks: the scenario with every update applied, the simulation's state
/// and the pose updates the next twist estimate starts from.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoreSnapshot {
    scenario: Scenario,
    sim: SimState,
    /// (obstacle id, t, pose), by id.
    last_pose: Vec<(String, f64, Pose)>,
}

impl CoreSnapshot {
    /// Ticks taken when it was taken.
    pub fn steps_taken(&self) -> u64 {
        self.sim.steps_taken()
    }
}

/// The replayable state of a session: the simulation (which answers for its configuration),
/// and the last pose update per obstacle (for the pose-only twist estimate).
#[derive(Debug, Clone)]
pub struct Core {
    /// The simulation.
    pub sim: Simulation,
    last_pose: HashMap<String, (f64, Pose)>,
}

impl Core {
    /// The current spec of obstacle `id` (with every applied update).
    pub fn obstacle(&self, id: &str) -> Result<ObstacleSpec, ApiError> {
        self.sim
            .obstacle_spec(id)
            .cloned()
            .ok_or(ApiError::Internal)
    }

    /// The scenario with every applied update ([`Simulation::scenario`]).
    pub fn scenario(&self) -> Scenario {
        self.sim.scenario()
    }

    /// A core at t = 0 (the scenario must be valid; paths relative to it).
    pub fn new(scenario: &Scenario) -> Result<Self, ApiError> {
        let sim =
            Simulation::new(scenario).map_err(|e| ApiError::from_validation(e, "scenario"))?;
        Ok(Self {
            sim,
            last_pose: HashMap::new(),
        })
    }

    /// Resolves an update at the current time into what is logged and applied: an obstacle's
    /// spec validated (field paths relative to it); a patch of a known obstacle with its `t`
    /// (default now) and, for a pose without a twist, the twist estimated from the previous pose
    /// update ([`twist::estimate`]; the twist is kept when there is none, or Δt ≤ 0). Field paths
    /// relative to the patch body. The others pass as they are (sim validates them in `apply`).
    pub fn resolve(&self, update: Update) -> Result<Update, ApiError> {
        let Update::ObstaclePatch { id, pose, twist, t } = update else {
            if let Update::ObstaclePut { obstacle } = &update {
                obstacle
                    .validate()
                    .map_err(|e| ApiError::from_validation(e, ""))?;
            }
            return Ok(update);
        };
        if self.sim.obstacle_spec(&id).is_none() {
            return Err(ApiError::NotFound(format!("no obstacle with id {id:?}")));
        }
        let t = t.unwrap_or_else(|| self.sim.time());
        if !(t.is_finite() && (0.0..=MAX_DURATION).contains(&t)) {
            return Err(ApiError::invalid(
                "t",
                "must be a finite time in [0, 1e9] s",
            ));
        }
        if let Some(p) = &pose {
            p.validate()
                .map_err(|e| ApiError::from_validation(e, "pose"))?;
        }
        if let Some(tw) = &twist {
            tw.validate()
                .map_err(|e| ApiError::from_validation(e, "twist"))?;
        }
        let mut twist = twist;
        if let (Some(p1), None) = (&pose, twist)
            && let Some((t0, p0)) = self.last_pose.get(&id)
            && let Some(est) = twist::estimate(*t0, p0, t, &p1.to_pose())
        {
            let est = TwistSpec::from_twist(&est);
            est.validate().map_err(|_| {
                ApiError::invalid(
                    "pose",
                    format!(
                        "the twist estimated from the previous pose ({} s earlier) exceeds \
                         ±{MAX_SPEED}; send a twist or a later t",
                        t - t0
                    ),
                )
            })?;
            twist = Some(est);
        }
        Ok(Update::ObstaclePatch {
            id,
            pose,
            twist,
            t: Some(t),
        })
    }

    /// Applies a resolved update (validated by sim; paths relative to the update's value).
    pub fn apply(&mut self, update: &Update) -> Result<(), ApiError> {
        match update {
            Update::ObstaclePut { obstacle } => {
                let exists = self.sim.obstacle_spec(&obstacle.id).is_some();
                if !exists && self.sim.obstacle_ids().count() >= MAX_OBSTACLES {
                    return Err(ApiError::TooMany(format!(
                        "at most {MAX_OBSTACLES} obstacles per session"
                    )));
                }
                self.sim
                    .upsert_obstacle(obstacle.clone())
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                self.last_pose.remove(&obstacle.id);
            }
            Update::ObstaclePatch { id, pose, twist, t } => {
                self.sim
                    .patch_obstacle(id, *pose, *twist)
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                if let Some(p) = pose {
                    let t = t.unwrap_or_else(|| self.sim.time());
                    self.last_pose.insert(id.clone(), (t, p.to_pose()));
                }
            }
            Update::ObstacleDelete { id } => {
                self.sim
                    .remove_obstacle(id)
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                self.last_pose.remove(id);
            }
            Update::Target { target } => {
                self.sim
                    .set_target(target.clone())
                    .map_err(|e| ApiError::from_sim(e, ""))?;
            }
            Update::Planner { planner } => {
                self.sim
                    .set_planner(*planner)
                    .map_err(|e| ApiError::from_sim(e, ""))?;
            }
            Update::Joints { q } => {
                self.sim
                    .set_measured_joints(q)
                    .map_err(|e| ApiError::from_sim(e, "q"))?;
            }
        }
        Ok(())
    }

    /// The state between this tick and the next, for a snapshot.
    pub fn snapshot(&self) -> CoreSnapshot {
        let mut last_pose: Vec<_> = self
            .last_pose
            .iter()
            .map(|(id, (t, pose))| (id.clone(), *t, *pose))
            .collect();
        last_pose.sort_by(|a, b| a.0.cmp(&b.0));
        CoreSnapshot {
            scenario: self.sim.scenario(),
            sim: self.sim.state(),
            last_pose,
        }
    }

    /// The core a [`Core::snapshot`] was taken of, exactly, without stepping; an error when the
    /// snapshot does not fit its own scenario (`state`) or that scenario no longer validates.
    pub fn resume(snapshot: CoreSnapshot) -> Result<Self, ApiError> {
        let sim = Simulation::resume(&snapshot.scenario, snapshot.sim)
            .map_err(|e| ApiError::from_validation(e, "snapshot"))?;
        Ok(Self {
            sim,
            last_pose: snapshot
                .last_pose
                .into_iter()
                .map(|(id, t, pose)| (id, (t, pose)))
                .collect(),
        })
    }

    /// Key point names, in the Frame's order.
    pub fn key_point_names(&self) -> Vec<String> {
        self.sim
            .key_point_names()
            .iter()
            .map(|l| l.to_string())
            .collect()
    }

    /// Link segment names.
    pub fn link_names(&self) -> Vec<String> {
        self.sim
            .link_names()
            .iter()
            .map(|l| l.to_string())
            .collect()
    }
}
