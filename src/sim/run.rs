//! The stepping loop. Each control period Δt, at time t_k = k·Δt, [`Run::step`] calls in order:
//!
//! ```text
//! 0. where the arm's base frame A is: W, or moving with a free-floating base   (base::ArmFrame)
//! 1. obstacles predicted to t_k + Δt by their motion models, in A  [paper 26–29] (World::predict)
//! 2. ẋₑ = target twist + K·(pose error) (see `task`); a free-floating base's J_g (FloatingBase)
//! 3. exact clearance of the link capsules at Θ_k to the true solids at t_k, broad phase first
//!    (World::measure_clearances)
//! 4. Θ̇_k = planner step at Θ_k against the obstacles at t_k + Δt and ẋₑ [paper 34–36], with the
//!    supervisor or the predictive guard, and the acceleration bound  (Controller::decide)
//! 5. the Frame, from the decision
//! 6. Θ_{k+1} = Θ_k + Θ̇_k·Δt (explicit Euler, as the paper writes it) — or the measured Θ given
//!    by `set_measured_joints`, which replaces it from the next tick; obstacles, target and base
//!    to t_k + Δt (World::advance, FloatingBase::advance)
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
//! take effect at the next tick. [`Run::replan`] computes that tick's Frame at once, without
//! taking it (the same steps, then the state put back as [`SimState`] holds it). A non-finite Θ̇ (which the core should never produce) is replaced
//! by zero, so a Frame never holds NaN.

use nalgebra::{Point3, SVector, Vector3};

pub use super::clearance::{ObstacleClearance, PlacedSolid, clearance_obstacle};
use super::frame::{Frame, Label, ObstacleId, TrackingRecord};
use super::scenario::{
    ArmSpec, BaseSpec, Envelope, MAX_JOINT_ANGLE, ObstacleSpec, PlannerSpec, PoseSpec,
    SamplingSpec, Scenario, TargetSpec, TwistSpec, ValidationError, joint_count,
};
use super::task::primary_task;
use crate::frames::{self, Pose};
use crate::kinematics::free_floating::FreeFloatingModel;
use crate::kinematics::{Arm, MAX_SAMPLES_PER_SEGMENT};
use crate::planner::guard::GuardSettings;
use crate::planner::{LimitSettings, PlannerSettings, Singularity};

mod base;
mod controller;
mod publish;
mod simulation;
use super::world::World;
pub use base::moving_base;
use base::{ArmFrame, FloatingBase};
use controller::Controller;
use publish::{Tick, publish};
mod snapshot;
pub use simulation::Simulation;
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
    pub envelope: Option<Envelope>,
    /// Null-space avoidance on or off.
    #[serde(default)]
    pub avoidance: Option<bool>,
}

/// A running simulation of an N-joint arm: owns the arm, the obstacles, the target, the planner
/// and its last Frame ([`Simulation`] holds one of any joint count).
#[derive(Debug, Clone)]
pub struct Run<const N: usize> {
    name: String,
    /// The parts of the scenario no update changes (beside `name`), for [`Run::scenario`].
    description: Option<String>,
    base_spec: BaseSpec,
    initial_joints: Vec<f64>,
    duration: f64,
    /// The arm as given (its `key_points` are `sampling`'s now).
    arm_spec: ArmSpec,
    sampling: SamplingSpec,
    arm: Arm<N>,
    key_point_labels: Vec<Label>,
    link_labels: Vec<Label>,
    link_radii: Vec<f64>,
    planner_spec: PlannerSpec,
    q: SVector<f64, N>,
    measured: Option<SVector<f64, N>>,
    step: u64,
    total_steps: u64,
    /// The obstacles and the target.
    world: World,
    anchors: Vec<Point3<f64>>,
    frame: Frame,
    /// The Frame of the last [`Run::replan`] (kept for its allocations).
    replanned: Frame,
    /// The planner and the safety layer.
    controller: Controller<N>,
    /// The free-floating base; `None` for a fixed one.
    floating: Option<FloatingBase<N>>,
    tracking: TrackingRecord,
}

fn planner_settings<const N: usize>(spec: &PlannerSpec, arm: &ArmSpec) -> PlannerSettings<N> {
    PlannerSettings {
        k_max: spec.k_max,
        lambda: spec.lambda,
        singularity: if spec.singularity.sigma_threshold == 0.0 {
            Singularity::EXACT
        } else {
            spec.singularity
        },
        joint_rate_limits: arm.rate_limits().as_deref().map(SVector::from_column_slice),
        avoidance: spec.avoidance,
        objective: spec.objective,
        coverage: spec.coverage,
        joint_limits: arm.to_joint_limits::<N>(),
        limit_term: LimitSettings::default(),
    }
}

/// The predictive guard's settings when it acts: with avoidance on (it is avoidance: off is the
/// paper's "traditional" planning) and a fixed base (a free-floating base keeps the supervisor
/// for now).
fn guard_settings(spec: &PlannerSpec, fixed_base: bool) -> Option<GuardSettings> {
    (spec.avoidance && fixed_base)
        .then(|| spec.safety.guard())
        .flatten()
}

impl<const N: usize> Run<N> {
    /// Builds the simulation of a validated `scenario` of an N-joint arm at t = 0.
    pub(super) fn new(scenario: &Scenario) -> Result<Self, ValidationError> {
        let sampling = scenario.arm.key_points;
        let arm = scenario.arm.build(sampling).map_err(|e| e.under(""))?;
        let dt = scenario.planner.dt;
        let total_steps = (scenario.duration / dt - 1e-9).ceil().max(0.0) as u64;
        let floating = scenario
            .base
            .free_floating::<N>()
            .map_err(|e| e.under("base"))?
            .map(|(model, pose_world_base)| FloatingBase {
                model,
                pose_world_base,
                arm_frame_velocity: (Vector3::zeros(), Vector3::zeros()),
            });
        let mut sim = Self {
            name: scenario.name.clone(),
            description: scenario.description.clone(),
            base_spec: scenario.base.clone(),
            initial_joints: scenario.initial_joints.clone(),
            duration: scenario.duration,
            arm_spec: scenario.arm.clone(),
            sampling,
            key_point_labels: arm
                .key_points()
                .iter()
                .map(|k| Label::from(k.name.as_str()))
                .collect(),
            arm,
            link_labels: scenario
                .arm
                .link_names()
                .iter()
                .map(|n| Label::from(n.as_str()))
                .collect(),
            link_radii: scenario.arm.link_radii(),
            planner_spec: scenario.planner,
            q: SVector::from_column_slice(&scenario.initial_joints),
            measured: None,
            step: 0,
            total_steps,
            world: World::new(&scenario.target, scenario.obstacles.len()),
            anchors: Vec::with_capacity(6),
            frame: Frame::default(),
            replanned: Frame::default(),
            controller: Controller::new(
                planner_settings(&scenario.planner, &scenario.arm),
                scenario.planner.safety.to_settings(),
                guard_settings(&scenario.planner, floating.is_none()),
                scenario.obstacles.len(),
            ),
            floating,
            tracking: TrackingRecord::default(),
        };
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

    /// The scenario's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The scenario as the run now is: the one it was built from with every update applied
    /// (obstacles added, replaced, patched and removed, the target, the planner settings and the
    /// key-point sampling). What a run resumed from it at its [`Run::state`] continues.
    pub fn scenario(&self) -> Scenario {
        let mut arm = self.arm_spec.clone();
        arm.key_points = self.sampling;
        Scenario {
            name: self.name.clone(),
            description: self.description.clone(),
            arm,
            base: self.base_spec.clone(),
            initial_joints: self.initial_joints.clone(),
            target: self.world.target_spec.clone(),
            obstacles: self.obstacle_specs().cloned().collect(),
            planner: self.planner_spec,
            duration: self.duration,
        }
    }

    /// Each obstacle's spec with every update applied, in order.
    pub fn obstacle_specs(&self) -> impl Iterator<Item = &ObstacleSpec> {
        self.world.obstacles.iter().map(|o| &o.spec)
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
    pub fn joints(&self) -> Vec<f64> {
        self.measured.unwrap_or(self.q).as_slice().to_vec()
    }

    /// The arm (with its current key-point sampling).
    pub fn arm(&self) -> &Arm<N> {
        &self.arm
    }

    /// Current planner settings.
    pub fn planner_spec(&self) -> &PlannerSpec {
        &self.planner_spec
    }

    /// Obstacle ids, in order.
    pub fn obstacle_ids(&self) -> impl Iterator<Item = &ObstacleId> {
        self.world.obstacles.iter().map(|o| &o.id)
    }

    /// The spec of obstacle `id` with every update applied (a patch's pose as its pose, a
    /// patch's twist as its motion; not its current pose, which its motion has moved on).
    pub fn obstacle_spec(&self, id: &str) -> Option<&ObstacleSpec> {
        self.world
            .obstacles
            .iter()
            .find(|o| o.id.as_str() == id)
            .map(|o| &o.spec)
    }

    /// Key point names, in the order of [`Frame::key_points`].
    pub fn key_point_names(&self) -> &[Label] {
        &self.key_point_labels
    }

    /// Link segment names (O-S, S-E1, E1-E2, E2-W, W-T for the paper's anchors).
    pub fn link_names(&self) -> &[Label] {
        &self.link_labels
    }

    /// The capsule radius of every link segment, m.
    pub fn link_radii(&self) -> &[f64] {
        &self.link_radii
    }

    /// Ticks at which the paper's Euler prediction hit β = ±90° and the exact rule was used.
    pub fn prediction_fallbacks(&self) -> u64 {
        self.world.prediction_fallbacks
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
    pub fn free_floating_model(&self) -> Option<&FreeFloatingModel<N>> {
        self.floating.as_ref().map(|b| &b.model)
    }

    /// Adds an obstacle, or replaces the one with the same id (keeping its place in the order).
    /// Its pose is the spec's (or its waypoint pose at the current time).
    pub fn upsert_obstacle(&mut self, spec: ObstacleSpec) -> Result<(), SimError> {
        let envelope = self.planner_spec.envelope;
        self.world.upsert(spec, envelope, self.time())
    }

    /// Replaces an obstacle's current pose and/or gives it a constant twist from now on. A pose
    /// without a twist on a waypoint obstacle stops it there.
    pub fn patch_obstacle(
        &mut self,
        id: &str,
        pose: Option<PoseSpec>,
        twist: Option<TwistSpec>,
    ) -> Result<(), SimError> {
        self.world.patch(id, pose, twist)
    }

    /// Removes an obstacle.
    pub fn remove_obstacle(&mut self, id: &str) -> Result<(), SimError> {
        self.world.remove(id)
    }

    /// Replaces the target (its pose is the spec's, or its waypoint pose at the current time).
    pub fn set_target(&mut self, target: TargetSpec) -> Result<(), SimError> {
        self.world.set_target(target, self.time())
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
        self.controller.settings = planner_settings(&spec, &self.arm_spec);
        self.controller.guard = guard_settings(&spec, self.floating.is_none());
        if envelope_changed {
            self.world.set_envelope(spec.envelope);
        }
        Ok(())
    }

    /// Uses these measured joint angles (rad) instead of the integrated ones at the next tick;
    /// refused outside the arm's position limits.
    pub fn set_measured_joints(&mut self, q: &[f64]) -> Result<(), SimError> {
        joint_count(q.len(), N, "")?;
        for (i, x) in q.iter().enumerate() {
            if !x.is_finite() || x.abs() > MAX_JOINT_ANGLE {
                return Err(ValidationError::new(
                    format!("[{i}]"),
                    format!("must be finite and within ±{MAX_JOINT_ANGLE} rad"),
                )
                .into());
            }
        }
        self.arm_spec.check_within_limits(q)?;
        self.measured = Some(SVector::from_column_slice(q));
        Ok(())
    }

    /// The Frame the next tick would publish, planned now against the world as it is (every
    /// update so far applied), without taking the tick: the state is left as it was, bit for
    /// bit, so [`Run::step`] then publishes this same Frame unless something changes in between.
    /// What a server answers an update with between two ticks (`t` and `step` are the next
    /// tick's: the current time).
    pub fn replan(&mut self) -> &Frame {
        // The tick itself, then everything it handed on put back (`carry` clones no Frame).
        let carry = self.carry();
        std::mem::swap(&mut self.frame, &mut self.replanned);
        self.step();
        std::mem::swap(&mut self.frame, &mut self.replanned);
        self.restore(carry);
        &self.replanned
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
        let a = ArmFrame::new(self.pose_world_arm(), self.floating.is_none());

        // 1. Obstacles at t + Δt (inertial), and both poses and the twists in A.
        self.world.predict(
            (t, dt),
            prediction,
            |p| a.pose_in_arm(p),
            |w| a.twist_in_arm(w),
        );

        // 2. Primary task from the current end-effector pose (in A; the target twist rotated into A).
        // FK once: the planner's step below reads these frames.
        let at = self.arm.posed(&self.q);
        let fk = at.frames();
        let pose_base_ee = frames::pose_from_parts(&fk.tool_position(), &fk.tool_rotation());
        let twist_target = a.twist_in_arm(self.world.target_motion.twist_at(t));
        let (xdot_e, err) = primary_task(
            &pose_base_ee,
            &a.pose_in_arm(&self.world.target_pose),
            &twist_target,
            &self.planner_spec.tracking,
        );

        // 2b. Free-floating: J_g and the base map at (ᵂT_B, Θ), the arm frame's motion per Θ̇ (in A).
        let floating = self
            .floating
            .as_ref()
            .and_then(|b| b.planner_view(&self.arm, &self.q, &a.pose_world_arm));
        let (frame_v, frame_w) = self
            .floating
            .as_ref()
            .map_or((Vector3::zeros(), Vector3::zeros()), |b| {
                b.frame_velocity(&a)
            });

        // 3. Exact clearance at Θ_k against the solids at t_k, and how fast each obstacle closes in.
        self.anchors.clear();
        for a in 0..self.arm.anchors().len() {
            self.anchors
                .push(Point3::from(self.arm.anchor_position(fk, a)));
        }
        self.world.measure_clearances(
            &self.anchors,
            &self.link_radii,
            self.planner_spec.clearance_range,
        );

        // 4. Plan, with the task scaled by the supervisor; or the predictive guard on the plan.
        let decision = self.controller.decide(
            &at,
            &self.world,
            (&self.anchors, &self.link_radii),
            xdot_e,
            floating.as_ref().map(|f| &f.2),
            (&frame_v, &frame_w),
            &self.planner_spec.safety.lookahead(),
            (t, dt),
        );
        let qdot = decision.qdot;
        let report = self.controller.planner.report();

        // 5. The Frame, from the decision.
        self.tracking.observe(t, dt, err.position.norm());
        publish(
            &mut self.frame,
            &Tick {
                t,
                step: self.step,
                q: &self.q,
                report,
                decision: &decision,
                world: &self.world,
                key_points: &self.key_point_labels,
                links: &self.link_labels,
                anchors: &self.anchors,
                arm_frame: &a,
                pose_base_ee: &pose_base_ee,
                error: &err,
                threats: &self.controller.threats,
                approaches: self.controller.approaches(),
                tracking: self.tracking,
            },
        );

        // 6. Advance: explicit Euler on Θ, obstacles and target to t + Δt; the base by its twist
        //    t₀ = base_map·Θ̇ (exact exponential on the attitude).
        self.frame.base = self
            .floating
            .as_mut()
            .map(|b| b.advance(floating.as_ref(), &qdot, dt));
        self.q += qdot * (dt * ALTERED);
        self.world.advance(t, dt);
        self.step += 1;
        &self.frame
    }
}

/// `x`, or `fallback` when `x` is not finite (no Frame holds NaN or ±∞).
fn finite_or(x: f64, fallback: f64) -> f64 {
    if x.is_finite() { x } else { fallback }
}
