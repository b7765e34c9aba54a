//! What a session is between two ticks, and the one path every change takes: an [`Input`]
//! applied by [`Core::apply`], live and on rebuild from the store alike, so the two cannot
//! diverge; and the [`CoreSnapshot`] a rebuild starts from instead of the creation request.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use super::error::ApiError;
use super::types::ObstaclePatch;
use crate::frames::{Pose, Twist};
use crate::sim::scenario::{
    MAX_DURATION, MAX_OBSTACLES, MAX_SPEED, MotionSpec, ObstacleSpec, PoseSpec, Scenario,
    TargetSpec, TwistSpec,
};
use crate::sim::{PlannerPatch, SimState, Simulation};

/// A change a client makes to a session; what the store logs and a rebuild replays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Input {
    /// Add or replace an obstacle.
    ObstaclePut {
        /// The validated spec.
        obstacle: ObstacleSpec,
    },
    /// New pose and/or twist (a twist estimated from poses is stored resolved).
    ObstaclePatch {
        /// Obstacle id.
        id: String,
        /// New pose.
        pose: Option<PoseSpec>,
        /// New twist.
        twist: Option<TwistSpec>,
        /// Session time of the pose, s.
        t: f64,
    },
    /// Remove an obstacle.
    ObstacleDelete {
        /// Obstacle id.
        id: String,
    },
    /// Replace the target.
    Target {
        /// The new target.
        target: TargetSpec,
    },
    /// Planner settings.
    Planner {
        /// The patch.
        planner: PlannerPatch,
    },
    /// Measured joints.
    Joints {
        /// Θ, rad.
        q: [f64; 7],
    },
}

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

/// The replayable state of a session: the simulation, its current configuration, and the last
/// pose update per obstacle (for the pose-only twist estimate).
#[derive(Debug, Clone)]
pub struct Core {
    /// The simulation.
    pub sim: Simulation,
    /// The scenario with every applied update.
    pub scenario: Scenario,
    last_pose: HashMap<String, (f64, Pose)>,
}

impl Core {
    /// The current spec of obstacle `id` (with every applied update).
    pub fn obstacle(&self, id: &str) -> Result<ObstacleSpec, ApiError> {
        self.scenario
            .obstacles
            .iter()
            .find(|o| o.id == id)
            .cloned()
            .ok_or(ApiError::Internal)
    }

    /// A core at t = 0 (the scenario must be valid; paths relative to it).
    pub fn new(scenario: &Scenario) -> Result<Self, ApiError> {
        let sim =
            Simulation::new(scenario).map_err(|e| ApiError::from_validation(e, "scenario"))?;
        Ok(Self {
            sim,
            scenario: scenario.clone(),
            last_pose: HashMap::new(),
        })
    }

    /// Resolves an obstacle patch at the current time: a pose without a twist estimates the
    /// twist from the previous pose update, v = Δp/Δt and ω = log(R_new·R_oldᵀ)/Δt (keeps the
    /// twist when there is none, or Δt ≤ 0). Field paths relative to the patch body.
    pub fn resolve_patch(&self, id: &str, patch: ObstaclePatch) -> Result<Input, ApiError> {
        if self.sim.obstacle_spec(id).is_none() {
            return Err(ApiError::NotFound(format!("no obstacle with id {id:?}")));
        }
        let t = patch.t.unwrap_or_else(|| self.sim.time());
        if !(t.is_finite() && (0.0..=MAX_DURATION).contains(&t)) {
            return Err(ApiError::invalid(
                "t",
                "must be a finite time in [0, 1e9] s",
            ));
        }
        if let Some(p) = &patch.pose {
            p.validate()
                .map_err(|e| ApiError::from_validation(e, "pose"))?;
        }
        if let Some(tw) = &patch.twist {
            tw.validate()
                .map_err(|e| ApiError::from_validation(e, "twist"))?;
        }
        let mut twist = patch.twist;
        if let (Some(pose), None) = (&patch.pose, twist)
            && let Some((t0, p0)) = self.last_pose.get(id)
            && t - t0 > 0.0
        {
            let p1 = pose.to_pose();
            let dt = t - t0;
            let v = (p1.translation.vector - p0.translation.vector) / dt;
            let w = (p1.rotation * p0.rotation.inverse()).scaled_axis() / dt;
            let est = TwistSpec::from_twist(&Twist::new(v, w));
            est.validate().map_err(|_| {
                ApiError::invalid(
                    "pose",
                    format!(
                        "the twist estimated from the previous pose ({dt} s earlier) exceeds \
                         ±{MAX_SPEED}; send a twist or a later t"
                    ),
                )
            })?;
            twist = Some(est);
        }
        Ok(Input::ObstaclePatch {
            id: id.to_string(),
            pose: patch.pose,
            twist,
            t,
        })
    }

    /// Applies an input (validated by sim; paths relative to the input's value).
    pub fn apply(&mut self, input: &Input) -> Result<(), ApiError> {
        match input {
            Input::ObstaclePut { obstacle } => {
                let exists = self.sim.obstacle_spec(&obstacle.id).is_some();
                if !exists && self.sim.obstacle_ids().count() >= MAX_OBSTACLES {
                    return Err(ApiError::TooMany(format!(
                        "at most {MAX_OBSTACLES} obstacles per session"
                    )));
                }
                self.sim
                    .upsert_obstacle(obstacle.clone())
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                match self
                    .scenario
                    .obstacles
                    .iter_mut()
                    .find(|o| o.id == obstacle.id)
                {
                    Some(o) => *o = obstacle.clone(),
                    None => self.scenario.obstacles.push(obstacle.clone()),
                }
                self.last_pose.remove(&obstacle.id);
            }
            Input::ObstaclePatch { id, pose, twist, t } => {
                self.sim
                    .patch_obstacle(id, *pose, *twist)
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                if let Some(o) = self.scenario.obstacles.iter_mut().find(|o| &o.id == id) {
                    if let Some(p) = pose {
                        o.pose = Some(*p);
                        if matches!(o.motion, MotionSpec::Waypoints { .. }) {
                            o.motion = MotionSpec::Static;
                        }
                    }
                    if let Some(tw) = twist {
                        o.motion = MotionSpec::Twist {
                            linear: tw.linear,
                            angular: tw.angular,
                        };
                    }
                }
                if let Some(p) = pose {
                    self.last_pose.insert(id.clone(), (*t, p.to_pose()));
                }
            }
            Input::ObstacleDelete { id } => {
                self.sim
                    .remove_obstacle(id)
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                self.scenario.obstacles.retain(|o| &o.id != id);
                self.last_pose.remove(id);
            }
            Input::Target { target } => {
                self.sim
                    .set_target(target.clone())
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                self.scenario.target = target.clone();
            }
            Input::Planner { planner } => {
                self.sim
                    .set_planner(*planner)
                    .map_err(|e| ApiError::from_sim(e, ""))?;
                let spec = *self.sim.planner_spec();
                self.scenario.planner = spec;
                if let Some(s) = planner.sampling {
                    self.scenario.arm.key_points = s;
                }
            }
            Input::Joints { q } => {
                self.sim
                    .set_measured_joints(*q)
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
            scenario: self.scenario.clone(),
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
            scenario: snapshot.scenario,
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
