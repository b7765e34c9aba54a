//! The stepping loop. Each control period Δt, at time t_k = k·Δt:
//!
//! ```text
//! 1. obstacles predicted to t_k + Δt by their motion models            [paper 26–29]
//! 2. ẋₑ = target twist + K·(pose error)  (see `task`)
//! 3. Θ̇_k = planner::step(arm, Θ_k, obstacles(t_k + Δt), ẋₑ)            [paper 34–36]
//! 4. exact clearance of the link capsules at Θ_k to the true solids at t_k (broad phase first)
//! 5. Frame published; then Θ_{k+1} = Θ_k + Θ̇_k·Δt (explicit Euler, as the paper writes it)
//!    — or the measured Θ given by `set_measured_joints`, which replaces it from the next tick.
//! ```
//!
//! Free-floating base (`base.mode = "free_floating"`; docs/free_floating_sim.md): obstacles and the
//! target live in the inertial frame W; the planner stays in the arm's base frame A = DH frame 0,
//! whose pose is ᵂT_A = ᵂT_B·T_b_mount (B the base CoM frame). Each tick:
//!
//! ```text
//! poses_A_obstacle = ᵂT_A⁻¹ · ᵂT_obstacle(t + Δt),   T_A_target = ᵂT_A⁻¹ · ᵂT_target   (current A)
//! J = blockdiag(R_AW, R_AW)·J_g      V, Ω = R_AW·(base_map_v + base_map_ω × (o_A − r₀)), R_AW·base_map_ω
//! Θ̇ = planner::step_moving_base(..., J, V, Ω)                                         [paper 3, 34]
//! t₀ = base_map·Θ̇,   ᵂT_B ← (r₀ + v₀Δt, exp(ω₀Δt)·R₀)                      (zero total momentum)
//! ```
//!
//! Mutations (obstacles, target, planner settings, measured joints) are validated when made and
//! take effect at the next tick. A non-finite Θ̇ (which the core should never produce) is replaced
//! by zero, so a Frame never holds NaN.

use nalgebra::{Isometry3, Point3, SVector, Translation3, UnitQuaternion, Vector3, Vector6};

use super::clearance::approaches_obstacle;
pub use super::clearance::{ObstacleClearance, PlacedSolid, clearance_obstacle};
use super::frame::{
    ActivePoint, BaseFrame, EeError, Frame, Label, ObstacleId, SafetyFrame, TrackingRecord,
};
use super::lookahead::{Ahead, Lookahead};
use super::motion::Motion;
use super::scenario::{
    ArmSpec, CoverageSpec, EnvelopeSpec, LINK_NAMES, MAX_JOINT_ANGLE, MAX_OBSTACLES, ObjectiveSpec,
    ObstacleSpec, PlannerSpec, PoseSpec, PredictionSpec, SamplingSpec, Scenario, TargetSpec,
    TwistSpec, ValidationError,
};
use super::task::primary_task;
use crate::frames::{self, Pose};
use crate::geometry::{self, ObstacleShape};
use crate::kinematics::free_floating::{FreeFloatingJacobians, FreeFloatingModel};
use crate::kinematics::{Arm, MAX_SAMPLES_PER_SEGMENT};
use crate::planner::guard::{Approach, GuardSettings, RateBox};
use crate::planner::safety::{self, SafetySettings, SafetyState, Supervisor, Threat};
use crate::planner::{
    Coverage, MovingBase, Objective, Planner, PlannerSettings, Singularity, StepInput,
};

mod snapshot;
pub use snapshot::SimState;

/// 1, or a part in 10⁹ more in the build with the `altered-numerics` feature (Cargo.toml): the
/// stand-in for an upgrade that changes the numerics, in the store's upgrade test.
const ALTERED: f64 = if cfg!(feature = "altered-numerics") {
    1.0 + 1e-9
} else {
    1.0
};

/// Errors of the mutation methods.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A value is invalid; the path is relative to the argument (`primitives[0].shape.radius`).
    #[error("{0}")]
    Invalid(#[from] ValidationError),
    /// No obstacle has this id.
    #[error("no obstacle with id {id:?}")]
    UnknownObstacle {
        /// The id asked for.
        id: String,
    },
}

/// A partial update of the planner settings; `None` leaves a setting as it is.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Default,
    serde::Serialize,
    serde::Deserialize,
    schemars::JsonSchema,
)]
#[serde(deny_unknown_fields)]
pub struct PlannerPatch {
    /// k_m, in [0, 1000].
    #[serde(default)]
    #[schemars(range(min = 0.0, max = crate::sim::scenario::MAX_K_MAX))]
    pub k_max: Option<f64>,
    /// λ, in (0, 1e6].
    #[serde(default)]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::sim::scenario::MAX_LAMBDA))]
    pub lambda: Option<f64>,
    /// Key-point sampling.
    #[serde(default)]
    pub sampling: Option<SamplingSpec>,
    /// Envelope (for every obstacle without its own).
    #[serde(default)]
    pub envelope: Option<EnvelopeSpec>,
    /// Null-space avoidance on or off.
    #[serde(default)]
    pub avoidance: Option<bool>,
}

/// One obstacle's state besides its shape and pose (kept in parallel Vecs for the planner).
#[derive(Debug, Clone)]
struct ObstacleState {
    id: ObstacleId,
    spec: ObstacleSpec,
    motion: Motion,
    /// True solids with their pose in the body frame.
    solids: Vec<PlacedSolid>,
    /// Radius of a ball about the body origin that holds every solid, m.
    reach: f64,
}

/// The state of a free-floating base.
#[derive(Debug, Clone)]
struct FloatingBase {
    model: FreeFloatingModel<7>,
    /// ᵂT_B: the base CoM frame in the inertial frame.
    pose_world_base: Pose,
    /// Velocity of the arm frame's origin and its angular velocity at the last tick (W axes),
    /// for the closing speeds of the next.
    arm_frame_velocity: (Vector3<f64>, Vector3<f64>),
}

/// A running simulation: owns the arm, the obstacles, the target, the planner and its last Frame.
#[derive(Debug, Clone)]
pub struct Simulation {
    name: String,
    arm_spec: ArmSpec,
    sampling: SamplingSpec,
    arm: Arm<7>,
    key_point_labels: Vec<Label>,
    link_labels: [Label; 5],
    link_radii: [f64; 5],
    planner_spec: PlannerSpec,
    settings: PlannerSettings<7>,
    planner: Planner<7>,
    q: SVector<f64, 7>,
    measured: Option<SVector<f64, 7>>,
    step: u64,
    total_steps: u64,
    target_motion: Motion,
    target_pose: Pose,
    obstacles: Vec<ObstacleState>,
    shapes: Vec<ObstacleShape>,
    poses: Vec<Pose>,
    poses_next: Vec<Pose>,
    anchors: Vec<Point3<f64>>,
    prediction_fallbacks: u64,
    frame: Frame,
    safety: SafetySettings,
    supervisor: Supervisor,
    /// Θ̇ of the last tick (acceleration bound, closing speeds).
    qdot_prev: SVector<f64, 7>,
    clearances: Vec<ObstacleClearance>,
    threats: Vec<Threat>,
    /// The free-floating base; `None` for a fixed one.
    floating: Option<FloatingBase>,
    /// Obstacle poses at t and t + Δt in the arm's base frame (= `poses`, `poses_next` when fixed).
    poses_arm: Vec<Pose>,
    poses_next_arm: Vec<Pose>,
    /// The predictive guard's settings (`None`: the supervisor, or neither).
    guard: Option<GuardSettings>,
    /// The pairs the guard constrains this tick.
    approaches: Vec<Approach>,
    /// Obstacle twists at t in the arm's base frame.
    twists_arm: Vec<frames::Twist>,
    tracking: TrackingRecord,
    /// The self-motion chosen ahead of time (with the guard).
    lookahead: Lookahead,
}

fn planner_settings(spec: &PlannerSpec, arm: &ArmSpec) -> PlannerSettings<7> {
    PlannerSettings {
        k_max: spec.k_max,
        lambda: spec.lambda,
        singularity: if spec.singularity.sigma_threshold == 0.0 {
            Singularity::EXACT
        } else {
            Singularity {
                sigma_threshold: spec.singularity.sigma_threshold,
                max_damping: spec.singularity.max_damping,
            }
        },
        joint_rate_limits: arm.joint_rate_limits.map(SVector::from),
        avoidance: spec.avoidance,
        objective: match spec.objective {
            ObjectiveSpec::Barrier => Objective::Barrier,
            ObjectiveSpec::Paper => Objective::Paper,
        },
        coverage: match spec.coverage {
            CoverageSpec::Continuous => Coverage::Continuous,
            CoverageSpec::Samples => Coverage::Samples,
        },
    }
}

fn body_pose(pose: &Option<PoseSpec>, motion: &Motion, t: f64) -> Pose {
    motion
        .waypoint_pose_at(t)
        .or_else(|| pose.map(|p| p.to_pose()))
        .unwrap_or_else(Isometry3::identity)
}

impl Simulation {
    /// Validates `scenario` and builds the simulation at t = 0.
    pub fn new(scenario: &Scenario) -> Result<Self, ValidationError> {
        scenario.validate()?;
        let sampling = scenario.arm.key_points;
        let arm = scenario.arm.build(sampling).map_err(|e| e.under(""))?;
        let dt = scenario.planner.dt;
        let total_steps = (scenario.duration / dt - 1e-9).ceil().max(0.0) as u64;
        let target_motion = Motion::from_spec(&scenario.target.motion);
        let target_pose = body_pose(&scenario.target.pose, &target_motion, 0.0);
        let floating = scenario
            .base
            .free_floating()
            .map_err(|e| e.under("base"))?
            .map(|(model, pose_world_base)| FloatingBase {
                model,
                pose_world_base,
                arm_frame_velocity: (Vector3::zeros(), Vector3::zeros()),
            });
        let mut sim = Self {
            name: scenario.name.clone(),
            arm_spec: scenario.arm.clone(),
            sampling,
            key_point_labels: arm
                .key_points()
                .iter()
                .map(|k| Label::from(k.name.as_str()))
                .collect(),
            arm,
            link_labels: LINK_NAMES.map(Label::from),
            link_radii: scenario.arm.link_radii(),
            planner_spec: scenario.planner,
            settings: planner_settings(&scenario.planner, &scenario.arm),
            planner: Planner::new(),
            q: SVector::from(scenario.initial_joints),
            measured: None,
            step: 0,
            total_steps,
            target_motion,
            target_pose,
            obstacles: Vec::with_capacity(scenario.obstacles.len()),
            shapes: Vec::with_capacity(scenario.obstacles.len()),
            poses: Vec::with_capacity(scenario.obstacles.len()),
            poses_next: Vec::with_capacity(scenario.obstacles.len()),
            anchors: Vec::with_capacity(6),
            prediction_fallbacks: 0,
            frame: Frame::default(),
            safety: scenario.planner.safety.to_settings(),
            supervisor: Supervisor::new(),
            qdot_prev: SVector::zeros(),
            clearances: Vec::with_capacity(scenario.obstacles.len()),
            threats: Vec::with_capacity(scenario.obstacles.len()),
            floating,
            poses_arm: Vec::with_capacity(scenario.obstacles.len()),
            poses_next_arm: Vec::with_capacity(scenario.obstacles.len()),
            guard: None,
            approaches: Vec::new(),
            twists_arm: Vec::with_capacity(scenario.obstacles.len()),
            tracking: TrackingRecord::default(),
            lookahead: Lookahead::default(),
        };
        sim.guard = sim.guard_settings();
        for (i, o) in scenario.obstacles.iter().enumerate() {
            sim.upsert_obstacle(o.clone()).map_err(|e| match e {
                SimError::Invalid(v) => v.under(&format!("obstacles[{i}]")),
                SimError::UnknownObstacle { id } => {
                    ValidationError::new(format!("obstacles[{i}].id"), id)
                }
            })?;
        }
        Ok(sim)
    }

    /// The predictive guard's settings when it acts: with avoidance on (it is avoidance: off is
    /// the paper's "traditional" planning) and a fixed base (a free-floating base keeps the
    /// supervisor for now).
    fn guard_settings(&self) -> Option<GuardSettings> {
        let spec = &self.planner_spec;
        (spec.avoidance && self.floating.is_none())
            .then(|| spec.safety.guard())
            .flatten()
    }

    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Current time t = step·Δt, s.
    pub fn time(&self) -> f64 {
        self.step as f64 * self.planner_spec.dt
    }

    /// Control period Δt, s.
    pub fn dt(&self) -> f64 {
        self.planner_spec.dt
    }

    /// Ticks taken so far.
    pub fn steps_taken(&self) -> u64 {
        self.step
    }

    /// Ticks in the scenario's duration (⌈duration/Δt⌉).
    pub fn total_steps(&self) -> u64 {
        self.total_steps
    }

    /// Whether the scenario's duration has been simulated (stepping further still works).
    pub fn done(&self) -> bool {
        self.step >= self.total_steps
    }

    /// Θ that the next tick starts from, rad.
    pub fn joints(&self) -> [f64; 7] {
        self.measured.unwrap_or(self.q).into()
    }

    /// The arm (with its current key-point sampling).
    pub fn arm(&self) -> &Arm<7> {
        &self.arm
    }

    /// Current planner settings.
    pub fn planner_spec(&self) -> &PlannerSpec {
        &self.planner_spec
    }

    /// Obstacle ids, in order.
    pub fn obstacle_ids(&self) -> impl Iterator<Item = &ObstacleId> {
        self.obstacles.iter().map(|o| &o.id)
    }

    /// Each obstacle's id and the shape the planner evaluates (envelope applied), in order.
    pub fn obstacle_shapes(&self) -> impl Iterator<Item = (&ObstacleId, &ObstacleShape)> {
        self.obstacles.iter().map(|o| &o.id).zip(&self.shapes)
    }

    /// The spec an obstacle was last given (its pose as given then, not its current pose).
    pub fn obstacle_spec(&self, id: &str) -> Option<&ObstacleSpec> {
        self.obstacles
            .iter()
            .find(|o| o.id.as_str() == id)
            .map(|o| &o.spec)
    }

    /// Key point names, in the order of [`Frame::key_points`].
    pub fn key_point_names(&self) -> &[Label] {
        &self.key_point_labels
    }

    /// Link segment names (O-S, S-E1, E1-E2, E2-W, W-T).
    pub fn link_names(&self) -> &[Label; 5] {
        &self.link_labels
    }

    /// Ticks at which the paper's Euler prediction hit β = ±90° and the exact rule was used.
    pub fn prediction_fallbacks(&self) -> u64 {
        self.prediction_fallbacks
    }

    /// The last Frame (the default Frame before the first step).
    pub fn frame(&self) -> &Frame {
        &self.frame
    }

    /// ᵂT_A: the pose of the arm's base frame (DH frame 0, where `q`, the key points and the
    /// planner live) in the inertial frame at the current time; identity for a fixed base.
    pub fn pose_world_arm(&self) -> Pose {
        self.floating.as_ref().map_or_else(Pose::identity, |b| {
            b.pose_world_base * b.model.pose_base_mount
        })
    }

    /// ᵂT_B: the pose of the free-floating base's CoM frame in the inertial frame; `None` when fixed.
    pub fn pose_world_base(&self) -> Option<Pose> {
        self.floating.as_ref().map(|b| b.pose_world_base)
    }

    /// The free-floating model (mass properties); `None` for a fixed base.
    pub fn free_floating_model(&self) -> Option<&FreeFloatingModel<7>> {
        self.floating.as_ref().map(|b| &b.model)
    }

    fn index_of(&self, id: &str) -> Option<usize> {
        self.obstacles.iter().position(|o| o.id.as_str() == id)
    }

    fn envelope_of(&self, spec: &ObstacleSpec) -> geometry::Envelope {
        spec.envelope
            .unwrap_or(self.planner_spec.envelope)
            .to_envelope()
    }

    /// Adds an obstacle, or replaces the one with the same id (keeping its place in the order).
    /// Its pose is the spec's (or its waypoint pose at the current time).
    pub fn upsert_obstacle(&mut self, spec: ObstacleSpec) -> Result<(), SimError> {
        spec.validate()?;
        let existing = self.index_of(&spec.id);
        if existing.is_none() && self.obstacles.len() >= MAX_OBSTACLES {
            return Err(
                ValidationError::new("id", format!("at most {MAX_OBSTACLES} obstacles")).into(),
            );
        }
        let prims: Vec<_> = spec
            .primitives
            .iter()
            .map(|p| (p.shape.to_primitive(), p.offset.to_pose()))
            .collect();
        let shape = ObstacleShape::new(&prims, spec.margin, spec.weight, self.envelope_of(&spec))
            .map_err(|e| ValidationError::from_geometry(&e, ""))?;
        let solids: Vec<PlacedSolid> = prims
            .iter()
            .map(|(prim, offset)| {
                let (solid, z) = prim.true_solid();
                PlacedSolid {
                    bounding_radius: solid.bounding_radius(),
                    solid,
                    pose_body_solid: offset
                        * Isometry3::from_parts(
                            Translation3::new(0.0, 0.0, z),
                            UnitQuaternion::identity(),
                        ),
                }
            })
            .collect();
        let motion = Motion::from_spec(&spec.motion);
        let pose = body_pose(&spec.pose, &motion, self.time());
        let reach = solids
            .iter()
            .map(|p: &PlacedSolid| p.pose_body_solid.translation.vector.norm() + p.bounding_radius)
            .fold(0.0, f64::max);
        let state = ObstacleState {
            id: ObstacleId::from(spec.id.as_str()),
            spec,
            motion,
            solids,
            reach,
        };
        match existing {
            Some(i) => {
                self.obstacles[i] = state;
                self.shapes[i] = shape;
                self.poses[i] = pose;
            }
            None => {
                self.obstacles.push(state);
                self.shapes.push(shape);
                self.poses.push(pose);
            }
        }
        Ok(())
    }

    /// Replaces an obstacle's current pose and/or gives it a constant twist from now on. A pose
    /// without a twist on a waypoint obstacle stops it there.
    pub fn patch_obstacle(
        &mut self,
        id: &str,
        pose: Option<PoseSpec>,
        twist: Option<TwistSpec>,
    ) -> Result<(), SimError> {
        let i = self
            .index_of(id)
            .ok_or_else(|| SimError::UnknownObstacle { id: id.to_string() })?;
        if let Some(p) = &pose {
            p.validate().map_err(|e| e.under("pose"))?;
        }
        if let Some(t) = &twist {
            t.validate().map_err(|e| e.under("twist"))?;
        }
        if let Some(p) = pose {
            self.poses[i] = p.to_pose();
            if matches!(self.obstacles[i].motion, Motion::Waypoints(_)) {
                self.obstacles[i].motion = Motion::Static;
            }
        }
        if let Some(t) = twist {
            self.obstacles[i].motion = Motion::Twist(t.to_twist());
        }
        Ok(())
    }

    /// Removes an obstacle.
    pub fn remove_obstacle(&mut self, id: &str) -> Result<(), SimError> {
        let i = self
            .index_of(id)
            .ok_or_else(|| SimError::UnknownObstacle { id: id.to_string() })?;
        self.obstacles.remove(i);
        self.shapes.remove(i);
        self.poses.remove(i);
        if i < self.clearances.len() {
            self.clearances.remove(i); // the warm starts of the obstacles after it keep theirs
        }
        Ok(())
    }

    /// Replaces the target (its pose is the spec's, or its waypoint pose at the current time).
    pub fn set_target(&mut self, target: TargetSpec) -> Result<(), SimError> {
        target.validate()?;
        self.target_motion = Motion::from_spec(&target.motion);
        self.target_pose = body_pose(&target.pose, &self.target_motion, self.time());
        Ok(())
    }

    /// Changes planner settings.
    pub fn set_planner(&mut self, patch: PlannerPatch) -> Result<(), SimError> {
        let mut spec = self.planner_spec;
        spec.k_max = patch.k_max.unwrap_or(spec.k_max);
        spec.lambda = patch.lambda.unwrap_or(spec.lambda);
        spec.envelope = patch.envelope.unwrap_or(spec.envelope);
        spec.avoidance = patch.avoidance.unwrap_or(spec.avoidance);
        spec.validate()?;
        let sampling = patch.sampling.unwrap_or(self.sampling);
        if let SamplingSpec::PerSegment(n) = sampling
            && n > MAX_SAMPLES_PER_SEGMENT
        {
            return Err(ValidationError::new(
                "sampling.per_segment",
                format!("must be at most {MAX_SAMPLES_PER_SEGMENT}"),
            )
            .into());
        }
        if sampling != self.sampling {
            self.arm = self.arm_spec.build(sampling)?;
            self.key_point_labels = self
                .arm
                .key_points()
                .iter()
                .map(|k| Label::from(k.name.as_str()))
                .collect();
            self.sampling = sampling;
        }
        let envelope_changed = spec.envelope != self.planner_spec.envelope;
        self.planner_spec = spec;
        self.settings = planner_settings(&spec, &self.arm_spec);
        self.guard = self.guard_settings();
        if envelope_changed {
            for (o, shape) in self.obstacles.iter().zip(self.shapes.iter_mut()) {
                *shape =
                    shape.with_envelope(o.spec.envelope.unwrap_or(spec.envelope).to_envelope());
            }
        }
        Ok(())
    }

    /// Uses these measured joint angles (rad) instead of the integrated ones at the next tick.
    pub fn set_measured_joints(&mut self, q: [f64; 7]) -> Result<(), SimError> {
        for (i, x) in q.iter().enumerate() {
            if !x.is_finite() || x.abs() > MAX_JOINT_ANGLE {
                return Err(ValidationError::new(
                    format!("[{i}]"),
                    format!("must be finite and within ±{MAX_JOINT_ANGLE} rad"),
                )
                .into());
            }
        }
        self.measured = Some(SVector::from(q));
        Ok(())
    }

    /// One control period: plan at the current time, publish the Frame, advance the state.
    pub fn step(&mut self) -> &Frame {
        if let Some(q) = self.measured.take() {
            self.q = q;
        }
        let dt = self.planner_spec.dt;
        let t = self.time();
        let prediction = self.planner_spec.prediction;

        // 0. Where the arm's base frame A is (free-floating: it moves; fixed: A = W).
        let pose_world_arm = self.pose_world_arm();
        let pose_arm_world = pose_world_arm.inverse();
        let rotation_arm_world = pose_arm_world.rotation;
        let fixed = self.floating.is_none();
        let to_arm = |p: &Pose| if fixed { *p } else { pose_arm_world * p };

        // 1. Obstacles at t + Δt (inertial), and both poses in A.
        self.poses_next.clear();
        self.poses_arm.clear();
        self.poses_next_arm.clear();
        // The world moves exactly; only the planner's view of t + Δt follows `prediction`.
        for (o, pose) in self.obstacles.iter().zip(&self.poses) {
            let (next, _) = o.motion.advance(pose, t, dt, PredictionSpec::Exact);
            let predicted = if prediction == PredictionSpec::Exact {
                next
            } else {
                let (p, fell_back) = o.motion.advance(pose, t, dt, prediction);
                self.prediction_fallbacks += u64::from(fell_back);
                p
            };
            self.poses_next.push(next);
            self.poses_arm.push(to_arm(pose));
            self.poses_next_arm.push(to_arm(&predicted));
        }

        // 2. Primary task from the current end-effector pose (in A; the target twist rotated into A).
        // FK once: the planner's step below reads these frames.
        let at = self.arm.posed(&self.q);
        let fk = at.frames();
        let pose_base_ee = frames::pose_from_parts(&fk.tool_position(), &fk.tool_rotation());
        let twist_world_target = self.target_motion.twist_at(t);
        let twist_target = if fixed {
            twist_world_target
        } else {
            frames::Twist::new(
                rotation_arm_world * twist_world_target.linear,
                rotation_arm_world * twist_world_target.angular,
            )
        };
        let (xdot_e, err) = primary_task(
            &pose_base_ee,
            &to_arm(&self.target_pose),
            &twist_target,
            &self.planner_spec.tracking,
        );

        // 2b. Free-floating: J_g and the base map at (ᵂT_B, Θ), the arm frame's motion per Θ̇ (in A).
        let floating = self.floating.as_ref().and_then(|b| {
            let jac = b
                .model
                .jacobians(&self.arm, &b.pose_world_base, &self.q)
                .ok()?;
            let lever = pose_world_arm.translation.vector - b.pose_world_base.translation.vector;
            Some((
                jac.base_map,
                lever,
                moving_base(&jac, &b.pose_world_base, &pose_world_arm),
            ))
        });
        let (frame_v, frame_w) =
            self.floating
                .as_ref()
                .map_or((Vector3::zeros(), Vector3::zeros()), |b| {
                    (
                        rotation_arm_world * b.arm_frame_velocity.0,
                        rotation_arm_world * b.arm_frame_velocity.1,
                    )
                });

        // 3. Exact clearance at Θ_k against the solids at t_k, and how fast each obstacle closes in.
        self.anchors.clear();
        for a in 0..self.arm.anchors().len() {
            self.anchors
                .push(Point3::from(self.arm.anchor_position(fk, a)));
        }
        let range = self.planner_spec.clearance_range;
        self.threats.clear();
        self.twists_arm.clear();
        self.clearances.truncate(self.obstacles.len());
        for (i, (o, pose)) in self.obstacles.iter().zip(&self.poses_arm).enumerate() {
            // Last tick's winner first (the clearances are overwritten in place).
            let hint = self
                .clearances
                .get(i)
                .map_or((0, 0), |c| (c.solid, c.segment));
            let c = clearance_obstacle(
                &self.anchors,
                &self.link_radii,
                &o.solids,
                pose,
                range,
                hint,
            );
            let twist = o.motion.twist_at(t);
            let twist = if fixed {
                twist
            } else {
                frames::Twist::new(
                    rotation_arm_world * twist.linear,
                    rotation_arm_world * twist.angular,
                )
            };
            self.twists_arm.push(twist);
            let closing_speed = closing_speed(
                &self.arm,
                fk,
                &self.anchors,
                &c,
                pose,
                &twist,
                &self.qdot_prev,
                (&frame_v, &frame_w),
            );
            self.threats.push(Threat {
                distance: c.distance,
                closing_speed,
            });
            match self.clearances.get_mut(i) {
                Some(slot) => *slot = c,
                None => self.clearances.push(c),
            }
        }
        let assessment = match self.guard {
            None => self.supervisor.assess(&self.threats, &self.safety, dt),
            Some(_) => safety::Assessment {
                task_scale: 1.0,
                limiting: closest_threat(&self.threats),
            },
        };

        // 4. Plan, with the task scaled by the supervisor; or the predictive guard on the plan.
        let moving = floating.as_ref().map(|f| &f.2);
        let input = StepInput {
            task_scale: assessment.task_scale,
            moving,
            ..StepInput::new(&self.shapes, &self.poses_next_arm, xdot_e)
        };
        self.planner.step(&at, &input, &self.settings);
        let guarded = self.guard.map(|g| {
            self.approaches.clear();
            for (i, o) in self.obstacles.iter().enumerate() {
                let twist = &self.twists_arm[i];
                let speed = twist.linear.norm() + twist.angular.norm() * o.reach;
                let reach = g.margin + g.horizon * (speed + ARM_SPEED_BOUND);
                if self.clearances[i].distance < reach {
                    approaches_obstacle(
                        i,
                        &self.anchors,
                        &self.link_radii,
                        &o.solids,
                        &self.poses_arm[i],
                        (twist, o.motion.twist_holds_for(t)),
                        reach,
                        &mut self.approaches,
                    );
                }
            }
            let rate_box = RateBox {
                previous: self.qdot_prev,
                limits: self.settings.joint_rate_limits,
                max_acceleration: self.safety.max_joint_acceleration,
                dt,
            };
            let bias = self.lookahead.bias(
                t,
                &self.arm,
                (&self.q, &self.planner.report().jacobian),
                &self.link_radii,
                self.settings.joint_rate_limits.as_ref(),
                || {
                    self.obstacles
                        .iter()
                        .enumerate()
                        .map(|(i, o)| Ahead {
                            solids: &o.solids,
                            pose: self.poses_arm[i],
                            twist: self.twists_arm[i],
                            holds_for: o.motion.twist_holds_for(t),
                            clearance: self.clearances[i].distance,
                            reach: o.reach,
                        })
                        .collect()
                },
                &self.planner_spec.safety.lookahead(),
            );
            let reference = self.planner.report().qdot_unlimited;
            let outcome = self
                .planner
                .guard(&at, &self.approaches, &rate_box, &g, moving, &bias);
            (outcome, reference)
        });
        let sigma_min = self.planner.sigma_min();
        let report = self.planner.report();
        let mut qdot = safety::limit_acceleration(
            &report.qdot,
            &self.qdot_prev,
            self.safety.max_joint_acceleration,
            dt,
        );
        if !qdot.iter().all(|x| x.is_finite()) {
            qdot = SVector::zeros();
        }

        // 5. Frame.
        let f = &mut self.frame;
        f.t = t;
        f.step = self.step;
        f.q = self.q.into();
        f.qdot = qdot.into();
        f.k = if report.k.is_finite() { report.k } else { 0.0 };
        f.sigma_min = finite_or(sigma_min, 0.0);
        f.damping = finite_or(report.damping, 0.0);
        f.rate_scale = finite_or(report.rate_scale, 1.0);
        f.d_min = report.d_hat_min.map(|d| finite_or(d, f64::MAX));
        match (&mut f.active, report.active) {
            (Some(active), Some(a)) => {
                active.obstacle.assign(&self.obstacles[a.obstacle].id);
                active.key_point.assign(&self.key_point_labels[a.point]);
            }
            (slot, a) => {
                *slot = a.map(|a| ActivePoint {
                    obstacle: self.obstacles[a.obstacle].id.clone(),
                    key_point: self.key_point_labels[a.point].clone(),
                })
            }
        }
        let ids = || self.obstacles.iter().map(|o| &o.id);
        let set = |slot: &mut f64, v: f64| *slot = v;
        let d_hat = report.d_hat.iter().map(|d| finite_or(*d, f64::MAX));
        f.d_hat.refill(ids().zip(d_hat), set, |v| v);
        let labels = report.closest.iter().map(|c| &self.key_point_labels[c.0]);
        f.d_hat_point
            .refill(ids().zip(labels), Label::assign, Label::clone);
        let poses = self.poses.iter().map(PoseSpec::from_pose);
        f.obstacles
            .refill(ids().zip(poses), |slot, v| *slot = v, |v| v);
        f.ee = PoseSpec::from_pose(&(pose_world_arm * pose_base_ee));
        f.target = PoseSpec::from_pose(&self.target_pose);
        f.ee_error = EeError {
            position: err.position.norm(),
            rotation: err.rotation.norm(),
        };
        // Drawing data: key points and anchors at Θ_k, in the inertial frame (the anchors were filled,
        // in the arm's base frame, before planning).
        let to_world = |p: Point3<f64>| if fixed { p } else { pose_world_arm * p };
        f.key_points.clear();
        f.key_points.extend(report.key_points.iter().map(|p| {
            let w = to_world(Point3::from(*p));
            [w.x, w.y, w.z]
        }));
        f.link_points.clear();
        f.link_points.extend(self.anchors.iter().map(|p| {
            let w = to_world(*p);
            [w.x, w.y, w.z]
        }));
        let min_clearance = self.clearances.iter().map(|c| c.distance).reduce(f64::min);
        let distances = self.clearances.iter().map(|c| c.distance);
        f.clearance.refill(ids().zip(distances), set, |v| v);
        let links = self.clearances.iter().map(|c| &self.link_labels[c.segment]);
        f.clearance_link
            .refill(ids().zip(links), Label::assign, Label::clone);
        let (state, task_scale) = match &guarded {
            None => (
                safety::classify(assessment.task_scale, report.k, min_clearance),
                assessment.task_scale,
            ),
            Some((outcome, reference)) => {
                let scale = task_fraction(&report.jacobian, &qdot, reference);
                let state = if min_clearance.is_some_and(|d| d <= 0.0) {
                    SafetyState::Collision
                } else if outcome.task_yielded && scale < TASK_KEPT {
                    SafetyState::Decelerating
                } else if outcome.constrained || report.k > 0.0 {
                    SafetyState::Avoiding
                } else {
                    SafetyState::Ok
                };
                (state, scale)
            }
        };
        let limiting = assessment
            .limiting
            .map(|i| (i, self.threats[i], &self.clearances[i]));
        f.safety = SafetyFrame::new(
            state,
            task_scale,
            limiting.map(|(i, threat, c)| {
                (
                    self.obstacles[i].id.clone(),
                    self.link_labels[c.segment].clone(),
                    threat.distance,
                    finite_or(threat.closing_speed, 0.0),
                )
            }),
        );
        f.alarm_reason = None;
        match &guarded {
            None => {
                f.alarm = f.d_min.is_some_and(|d| d <= 0.0)
                    || matches!(state, SafetyState::Collision | SafetyState::Halted);
            }
            Some((outcome, _)) => {
                let contact = self
                    .clearances
                    .iter()
                    .position(|c| c.distance <= 0.0)
                    .map(|i| (i, self.clearances[i].segment));
                f.alarm = contact.is_some() || outcome.unavoidable.is_some();
                if let Some((i, segment)) = contact {
                    f.alarm_reason = Some(format!(
                        "contact: {} touches {} ({:.3} m)",
                        self.obstacles[i].id,
                        self.link_labels[segment],
                        self.clearances[i].distance
                    ));
                } else if let Some((k, escape)) = outcome.unavoidable {
                    let a = &self.approaches[k];
                    f.alarm_reason = Some(unavoidable_reason(
                        &self.obstacles[a.obstacle].id,
                        &self.link_labels[a.segment],
                        a,
                        &escape,
                    ));
                }
            }
        }
        if let Some(reason) = &f.alarm_reason
            && state != SafetyState::Collision
            && f.safety.reason.is_none()
        {
            f.safety.reason = Some(reason.clone());
        }
        self.tracking.observe(t, dt, f.ee_error.position);
        f.tracking = self.tracking;
        self.qdot_prev = qdot;

        // 5. Advance: explicit Euler on Θ, obstacles and target to t + Δt; the base by its twist
        //    t₀ = base_map·Θ̇ (exact exponential on the attitude).
        f.base = None;
        if let Some(b) = self.floating.as_mut() {
            let (base_map, lever, _) = floating.map_or(
                (
                    nalgebra::SMatrix::<f64, 6, 7>::zeros(),
                    Vector3::zeros(),
                    None,
                ),
                |(m, l, mv)| (m, l, Some(mv)),
            );
            let t0: Vector6<f64> = base_map * qdot;
            let twist = frames::Twist::new(
                t0.fixed_rows::<3>(0).into_owned(),
                t0.fixed_rows::<3>(3).into_owned(),
            );
            f.base = Some(BaseFrame {
                pose: PoseSpec::from_pose(&b.pose_world_base),
                twist: TwistSpec::from_twist(&twist),
            });
            b.arm_frame_velocity = (twist.linear + twist.angular.cross(&lever), twist.angular);
            b.pose_world_base = frames::predict_pose_exact(&b.pose_world_base, &twist, dt);
        }
        self.q += qdot * (dt * ALTERED);
        std::mem::swap(&mut self.poses, &mut self.poses_next);
        let (target_next, _) =
            self.target_motion
                .advance(&self.target_pose, t, dt, PredictionSpec::Exact);
        self.target_pose = target_next;
        self.step += 1;
        &self.frame
    }
}

/// The planner's view of a free-floating base (module doc): J_g and the motion of the arm frame A
/// per unit Θ̇, both in A's axes, from the free-floating quantities (W axes) at ᵂT_B
/// (`pose_world_base`) and ᵂT_A (`pose_world_arm` = ᵂT_B·T_b_mount):
///
/// ```text
/// J = blockdiag(R_AW, R_AW)·J_g,   V = R_AW·(base_map_v + base_map_ω × (o_A − r₀)),   Ω = R_AW·base_map_ω
/// ```
pub fn moving_base(
    jac: &FreeFloatingJacobians<7>,
    pose_world_base: &Pose,
    pose_world_arm: &Pose,
) -> MovingBase<7> {
    let r = pose_world_arm
        .rotation
        .inverse()
        .to_rotation_matrix()
        .into_inner();
    let lever = pose_world_arm.translation.vector - pose_world_base.translation.vector;
    let mut moving = MovingBase {
        jacobian: jac.j_g,
        frame_motion: jac.base_map,
    };
    for c in 0..7 {
        let v = jac.base_map.fixed_view::<3, 1>(0, c).into_owned();
        let w = jac.base_map.fixed_view::<3, 1>(3, c).into_owned();
        let jv = jac.j_g.fixed_view::<3, 1>(0, c).into_owned();
        let jw = jac.j_g.fixed_view::<3, 1>(3, c).into_owned();
        let put = |m: &mut nalgebra::SMatrix<f64, 6, 7>, row: usize, x: Vector3<f64>| {
            m.fixed_view_mut::<3, 1>(row, c).copy_from(&(r * x));
        };
        put(&mut moving.jacobian, 0, jv);
        put(&mut moving.jacobian, 3, jw);
        put(&mut moving.frame_motion, 0, v + w.cross(&lever));
        put(&mut moving.frame_motion, 3, w);
    }
    moving
}

/// The task counts as kept (the state not `decelerating`) while this fraction of it is: what a
/// Frame's reason prints as 100 %.
const TASK_KEPT: f64 = 0.9995;

/// Link points move at most this fast for the guard's reach, m/s: a pair farther than
/// d_s + T·(obstacle speed + this) cannot close within the horizon.
const ARM_SPEED_BOUND: f64 = 1.0;

/// The closest threat (for the Frame's safety entry when the guard acts).
fn closest_threat(threats: &[Threat]) -> Option<usize> {
    let mut best = (f64::INFINITY, None);
    for (i, t) in threats.iter().enumerate() {
        if t.distance < best.0 {
            best = (t.distance, Some(i));
        }
    }
    best.1
}

/// How much of the planned task Θ̇ keeps: the component of J·Θ̇ along J·Θ̇_ref, in [0, 1].
fn task_fraction(
    jacobian: &crate::kinematics::Jacobian<7>,
    qdot: &SVector<f64, 7>,
    reference: &SVector<f64, 7>,
) -> f64 {
    let planned = jacobian * reference;
    let norm2 = planned.norm_squared();
    if norm2.is_nan() || norm2 <= 1e-24 {
        return 1.0;
    }
    finite_or((jacobian * qdot).dot(&planned) / norm2, 1.0).clamp(0.0, 1.0)
}

/// The alarm's sentence for a contact that no motion within the limits avoids.
fn unavoidable_reason(
    id: &ObstacleId,
    link: &Label,
    a: &Approach,
    escape: &crate::planner::guard::Escape,
) -> String {
    let contact = escape.time_to_contact.unwrap_or(0.0);
    let escape_text = if escape.time_to_escape.is_finite() {
        format!("the arm needs {:.2} s to escape", escape.time_to_escape)
    } else {
        "faster than the arm can ever move away".to_string()
    };
    format!(
        "unavoidable: {id} reaches {link} in {contact:.2} s ({:.3} m away, closing at {:.3} m/s); {escape_text}",
        a.distance,
        -a.normal.dot(&a.obstacle_velocity)
    )
}

fn finite_or(x: f64, fallback: f64) -> f64 {
    if x.is_finite() { x } else { fallback }
}

/// −ḋ for one obstacle: the relative velocity of its closest point and the link's, along the
/// normal from link to obstacle (> 0 approaching). Without exact closest points (far obstacles),
/// the normal points from the closest point of the link axis to the obstacle's origin.
/// `frame_v`, `frame_w`: the arm frame's own motion (a free-floating base; zero when fixed).
#[allow(clippy::too_many_arguments)]
fn closing_speed(
    arm: &Arm<7>,
    fk: &crate::kinematics::Frames<7>,
    anchors: &[Point3<f64>],
    c: &ObstacleClearance,
    pose_base_body: &Pose,
    twist: &frames::Twist,
    qdot: &SVector<f64, 7>,
    (frame_v, frame_w): (&Vector3<f64>, &Vector3<f64>),
) -> f64 {
    let (a, b) = (anchors[c.segment], anchors[c.segment + 1]);
    let ab = b - a;
    let centre = Point3::from(pose_base_body.translation.vector);
    let (p_link, p_obstacle) = c.points.unwrap_or_else(|| {
        let len2 = ab.norm_squared();
        let s = if len2 > 0.0 {
            ((centre - a).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a + ab * s, centre)
    });
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p_link - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut n = p_obstacle - p_link;
    if c.distance < 0.0 {
        n = -n; // penetrating: the closest points swap sides
    }
    let Some(n) = frames::unit(&n) else {
        return 0.0;
    };
    // Inertial velocity of the link point (A axes): the arm's own motion plus the base frame's.
    let v_link = arm.segment_point_jacobian(fk, c.segment, s) * qdot
        + frame_v
        + frame_w.cross(&p_link.coords);
    let v_obstacle = twist.linear + twist.angular.cross(&(p_obstacle - centre));
    -n.dot(&(v_obstacle - v_link))
}
