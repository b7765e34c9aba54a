//! Redundancy resolution: pseudo-distances to every obstacle, the objective and its analytic
//! gradient, the adaptive gain, and the gradient-projection step.
//!
//! For obstacle i with (predicted) pose (Rᵢ, cᵢ) and key points p_k in the base frame:
//!
//! ```text
//! d̃ᵢ = min_k min_j S_ij(R_offᵀ(Rᵢᵀ(p_k − cᵢ) − p_off)) − d_sᵢ        [paper 29–31]
//! d̂ᵢ = d̃ᵢ / wᵢ,    H(Θ) = d̂_min = minᵢ d̂ᵢ                              [paper 32, 33]
//! ∇H = (1/w)·J_p(k*)ᵀ·Rᵢ·R_off·∇S(x*)       at the active (i, k*, j*)   [paper 35]
//! k  = 0 if d̂_min ≥ λ;  k_m (d̂_min − λ)²/λ² if 0 < d̂_min < λ;  k_m if d̂_min ≤ 0   [paper 36]
//! Θ̇ = J⁺ẋₑ + k(I − J⁺J)∇H = J⁺(ẋₑ − k·J∇H) + k∇H                      [paper 34]
//! ```
//!
//! J⁺ = Jᵀ(JJᵀ + μ²I)⁻¹ through the Cholesky factorisation of the 6×6 JJᵀ + μ²I in its U·D·Uᵀ form
//! and substitutions (module `spd`).
//! μ = 0 (the exact Moore–Penrose inverse) while the smallest singular value σ_min of J is at least
//! `sigma_threshold`; below it, damped least squares with μ² = (1 − (σ_min/ε)²)·μ_max², which is
//! continuous at σ_min = ε. σ_min² is λ_min(JJᵀ) = s + 1/λ_max((JJᵀ − sI)⁻¹), found by power
//! iteration with s just below the previous step's value and the previous eigenvector as the
//! start (Rayleigh quotient converged to 2e-13 relative; s = 0 when there is no previous value or
//! λ_min fell below it) — and only when it matters: σ_min ≥ 1/√tr((JJᵀ)⁻¹) settles "no damping"
//! for almost every configuration without it, and [`Planner::sigma_min`] computes it on demand
//! for reports.
//! Joint-rate limits scale Θ̇ uniformly, so its direction (and with it the ratio of primary to
//! secondary task) is kept. Joint position limits (module [`limits`]) add their term to the drive
//! near the stops; their hard stop is applied by the caller, after the guard and the acceleration
//! bound.
//!
//! A moving base (free-floating robot, [`Planner::step`]): the tool Jacobian J is
//! supplied (J_g in the arm's base axes, paper 3), and every point Jacobian used for ∇H gains the
//! velocity the base motion induces at that point, with V, Ω (3×N) the arm frame's origin velocity
//! and angular velocity per unit Θ̇, in its own axes:
//!
//! ```text
//! J_p,moving(p) = J_p(p) + V − [p]×Ω       so   J_p,movingᵀ·g = J_pᵀ·g + Vᵀ·g + Ωᵀ·(p × g)
//! ```
//!
//! Ties are broken toward the first index: obstacle, then key point, then primitive.
//! With no obstacles, k = 0, d̂_min is `None` and ∇H = 0.

mod coverage;
pub mod guard;
pub mod limits;
pub mod safety;
mod spd;

use nalgebra::{SMatrix, SVector, Vector3, Vector6};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use crate::frames::Pose;
use crate::geometry::ObstacleShape;
use crate::geometry::wide::Batches;
use crate::kinematics::{Arm, Frames, Jacobian, Posed};
pub use limits::{JointLimits, LimitSettings};

/// How the pseudo-inverse behaves near singularities; a scenario's `planner.singularity`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(default, deny_unknown_fields)]
#[schemars(rename = "SingularitySpec")]
pub struct Singularity {
    /// ε: below this σ_min of J damped least squares takes over, m (for the paper's metre-scale
    /// arm). Default 0.02; 0 keeps the exact pseudo-inverse everywhere (the paper's behaviour).
    #[schemars(range(min = 0.0, max = Singularity::MAX_SIGMA_THRESHOLD))]
    pub sigma_threshold: f64,
    /// μ_max: the damping reached at σ_min = 0. Default 0.05.
    #[schemars(range(min = 0.0, max = Singularity::MAX_DAMPING))]
    pub max_damping: f64,
}

impl Default for Singularity {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl Singularity {
    /// The defaults: the one source of the scenario's `planner.singularity` defaults too.
    pub const DEFAULT: Singularity = Singularity {
        sigma_threshold: 0.02,
        max_damping: 0.05,
    };

    /// The largest σ threshold a scenario may set, m.
    pub const MAX_SIGMA_THRESHOLD: f64 = 10.0;
    /// The largest damping a scenario may set.
    pub const MAX_DAMPING: f64 = 10.0;

    /// The paper's exact pseudo-inverse (damping only if JJᵀ is singular to rounding).
    pub const EXACT: Singularity = Singularity {
        sigma_threshold: 0.0,
        max_damping: 1e-9,
    };
}

/// Which objective drives the null space; a scenario's `planner.objective`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[schemars(rename = "ObjectiveSpec")]
pub enum Objective {
    /// Every threat acts: the drive is Σ k(d̂_p)·∇d̂_p over every pair p inside λ — each obstacle,
    /// and with continuous coverage each (obstacle, link segment). It is ∇ of Σ K(d̂_p) with K' = k
    /// (K = k_m (d̂ − λ)³ / 3λ² inside the band), so a point that the null space cannot move no longer
    /// blinds the others, and since k and k' vanish at d̂ = λ, pairs enter and leave without a jump.
    #[default]
    Barrier,
    /// The paper's H = d̂_min: only the single closest (obstacle, point) acts, with gain k(d̂_min).
    Paper,
}

/// Where along the links the pseudo-distance is measured; a scenario's `planner.coverage`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[schemars(rename = "CoverageSpec")]
pub enum Coverage {
    /// Also the minimum of S along every link segment within reach of the band (module `coverage`):
    /// exact for superquadrics (convex along a line), a local refinement for cones.
    #[default]
    Continuous,
    /// At the key points only (the paper's).
    Samples,
}

/// Settings of the step. Each field's unit and default are given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlannerSettings<const N: usize> {
    /// k_m: the largest null-space gain (rad/s per unit of ∇H). Default 0.1.
    pub k_max: f64,
    /// λ: the pseudo-distance below which avoidance engages (dimensionless, like S). Default 5.
    pub lambda: f64,
    /// Pseudo-inverse near singularities.
    pub singularity: Singularity,
    /// |θ̇ᵢ| limits in rad/s; Θ̇ is scaled uniformly to respect them. Default: none (infinite).
    pub joint_rate_limits: Option<SVector<f64, N>>,
    /// Whether the null-space term is applied at all. Default true.
    pub avoidance: bool,
    /// The objective. Default [`Objective::Barrier`] (the paper's is [`Objective::Paper`]).
    pub objective: Objective,
    /// The coverage of the links. Default [`Coverage::Continuous`] (the paper's is [`Coverage::Samples`]).
    pub coverage: Coverage,
    /// Joint position limits, rad (module [`limits`]). Default: none (every joint continuous).
    pub joint_limits: Option<JointLimits<N>>,
    /// The null-space joint-limit term, acting with `joint_limits`. Default [`LimitSettings::default`].
    pub limit_term: LimitSettings,
}

impl<const N: usize> PlannerSettings<N> {
    /// The paper's method exactly: min objective at the key points, exact pseudo-inverse.
    pub fn paper() -> Self {
        Self {
            singularity: Singularity::EXACT,
            objective: Objective::Paper,
            coverage: Coverage::Samples,
            ..Self::default()
        }
    }
}

/// k_m's default (the scenario's `planner.k_max` too).
pub const DEFAULT_K_MAX: f64 = 0.1;
/// λ's default (the scenario's `planner.lambda` too).
pub const DEFAULT_LAMBDA: f64 = 5.0;

impl<const N: usize> Default for PlannerSettings<N> {
    fn default() -> Self {
        Self {
            k_max: DEFAULT_K_MAX,
            lambda: DEFAULT_LAMBDA,
            singularity: Singularity::default(),
            joint_rate_limits: None,
            avoidance: true,
            objective: Objective::default(),
            coverage: Coverage::default(),
            joint_limits: None,
            limit_term: LimitSettings::default(),
        }
    }
}

/// One threat: an obstacle and where on the arm it is closest (a key point, or the minimiser on a
/// link segment with continuous coverage).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pair {
    /// Obstacle index.
    pub obstacle: usize,
    /// Link segment (between anchors `segment` and `segment + 1`).
    pub segment: usize,
    /// Position along the segment, 0..=1.
    pub s: f64,
    /// Primitive index.
    pub primitive: usize,
    /// d̂ of this pair.
    pub d_hat: f64,
}

/// The active (obstacle, key point, primitive) triple of the objective.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Active {
    /// Obstacle index.
    pub obstacle: usize,
    /// Key point index.
    pub point: usize,
    /// Primitive index within the obstacle.
    pub primitive: usize,
}

/// Every intermediate of one step, reused between steps (no allocation once warmed up).
#[derive(Debug, Clone)]
pub struct StepReport<const N: usize> {
    /// Tool Jacobian at q.
    pub jacobian: Jacobian<N>,
    /// Key points in the base frame, in the arm's order.
    pub key_points: Vec<Vector3<f64>>,
    /// d̃ᵢ per obstacle.
    pub d_tilde: Vec<f64>,
    /// d̂ᵢ per obstacle.
    pub d_hat: Vec<f64>,
    /// (key point, primitive) at which each obstacle's minimum is reached.
    pub closest: Vec<(usize, usize)>,
    /// d̂_min, `None` without obstacles.
    pub d_hat_min: Option<f64>,
    /// The active triple, `None` without obstacles.
    pub active: Option<Active>,
    /// ∇d̂_min (rad⁻¹) at the active pair, zero without obstacles.
    pub grad_h: SVector<f64, N>,
    /// Where the active pair's minimum lies with continuous coverage (segment, s); `None` when it is a key point.
    pub active_on_segment: Option<(usize, f64)>,
    /// Threats refined along the link segments (continuous coverage), in (obstacle, segment) order.
    pub pairs: Vec<Pair>,
    /// The vector projected into the null space (rad/s): k·∇d̂_min (paper) or Σ k(d̂_p)·∇d̂_p (barrier).
    pub null_drive: SVector<f64, N>,
    /// The primary-task scale α applied (1 = the full task).
    pub task_scale: f64,
    /// The adaptive gain k.
    pub k: f64,
    /// μ used in J⁺ (0 = exact pseudo-inverse).
    pub damping: f64,
    /// Θ̇ before rate limiting, rad/s.
    pub qdot_unlimited: SVector<f64, N>,
    /// Factor (≤ 1) applied to meet the joint-rate limits.
    pub rate_scale: f64,
    /// Θ̇, rad/s.
    pub qdot: SVector<f64, N>,
}

impl<const N: usize> Default for StepReport<N> {
    fn default() -> Self {
        Self {
            jacobian: Jacobian::<N>::zeros(),
            key_points: Vec::new(),
            d_tilde: Vec::new(),
            d_hat: Vec::new(),
            closest: Vec::new(),
            d_hat_min: None,
            active: None,
            grad_h: SVector::zeros(),
            active_on_segment: None,
            pairs: Vec::new(),
            null_drive: SVector::zeros(),
            task_scale: 1.0,
            k: 0.0,
            damping: 0.0,
            qdot_unlimited: SVector::zeros(),
            rate_scale: 1.0,
            qdot: SVector::zeros(),
        }
    }
}

/// The adaptive gain k(d̂_min; k_m, λ) [36].
#[inline]
pub fn adaptive_gain(d_hat_min: f64, k_max: f64, lambda: f64) -> f64 {
    if d_hat_min >= lambda {
        0.0
    } else if d_hat_min > 0.0 {
        let r = (d_hat_min - lambda) / lambda;
        k_max * r * r
    } else {
        k_max
    }
}

/// Pseudo-distances of every obstacle at the key points `report.key_points` (base frame): fills `report.d_tilde`, `d_hat`, `closest`, `d_hat_min` and `active`.
pub(crate) fn pseudo_distances<const N: usize>(
    batches: &mut Batches,
    shapes: &[ObstacleShape],
    poses_base_body: &[Pose],
    report: &mut StepReport<N>,
) {
    // Shapes and poses pair up; extra entries of either are ignored (as every zip here does).
    let best = batches.pseudo_distances(
        shapes,
        poses_base_body,
        &report.key_points,
        &mut report.d_tilde,
        &mut report.d_hat,
        &mut report.closest,
    );
    (report.d_hat_min, report.active) = match best {
        Some(i) => {
            let (point, primitive) = report.closest[i];
            let active = Active {
                obstacle: i,
                point,
                primitive,
            };
            (Some(report.d_hat[i]), Some(active))
        }
        None => (None, None), // no obstacles (or no points)
    };
}

/// ∇H at the active triple: (1/w)·J_p(k*)ᵀ·Rᵢ·R_off·∇S, with a moving base's term (module
/// doc) when there is one.
pub fn objective_gradient<const N: usize>(
    arm: &Arm<N>,
    frames: &Frames<N>,
    key_point: &Vector3<f64>,
    active: Active,
    shape: &ObstacleShape,
    pose_base_body: &Pose,
    moving: Option<&MovingBase<N>>,
) -> SVector<f64, N> {
    let rotation = pose_base_body.rotation.to_rotation_matrix();
    let r = rotation.matrix();
    let p_body = r.tr_mul(&(key_point - pose_base_body.translation.vector));
    let grad_base = r * shape.gradient_body(active.primitive, &p_body) / shape.weight();
    let grad = arm.key_point_jacobian_tr_mul(frames, active.point, &grad_base);
    with_base_motion(grad, key_point, &grad_base, moving)
}

/// J⁺ = Jᵀ(JJᵀ + μ²I)⁻¹, rebuilt in place every step ([`Solver::build`]), with σ_min of J on
/// demand: 1/√λ_max((JJᵀ)⁻¹), by power iteration warm-started from the previous eigenvector (a
/// control loop needs 2–3 iterations).
#[derive(Debug, Clone)]
struct Solver {
    /// JJᵀ.
    normal: spd::M6,
    /// JJᵀ = U·D·Uᵀ; meaningless when `singular`.
    ldl: spd::Ldl,
    /// L⁻¹ of JJᵀ = L·Lᵀ (for tr((JJᵀ)⁻¹) and σ_min), once `factor_ready`; meaningless when
    /// `singular`.
    factor: spd::M6,
    /// `factor` is that of the current `ldl` (it is computed only when asked for: the exact
    /// pseudo-inverse needs neither the trace nor σ_min).
    factor_ready: bool,
    /// JJᵀ is not positive definite to rounding (σ_min = 0).
    singular: bool,
    /// JJᵀ + μ²I and its factor, used when `damping` > 0.
    damped_normal: spd::M6,
    damped_ldl: spd::Ldl,
    /// μ used in J⁺ (0 = the exact pseudo-inverse).
    damping: f64,
    /// σ_min of the last J once computed.
    sigma: Option<f64>,
    /// Eigenvector of (JJᵀ)⁻¹ of the last σ_min computation.
    vector: [f64; 6],
    /// σ_min² of the last computation (0: none yet).
    last_lambda: f64,
}

impl Default for Solver {
    fn default() -> Self {
        Self {
            normal: [[0.0; 6]; 6],
            ldl: spd::Ldl::IDENTITY,
            factor: [[0.0; 6]; 6],
            factor_ready: false,
            singular: true,
            damped_normal: [[0.0; 6]; 6],
            damped_ldl: spd::Ldl::IDENTITY,
            damping: 0.0,
            sigma: None,
            vector: SIGMA_START,
            last_lambda: 0.0,
        }
    }
}

/// JJᵀ, its upper triangle computed and mirrored: entry (i, j) is Σₖ JᵢₖJⱼₖ summed in the order of
/// k from its first product, as `J * Jᵀ` sums it, so both halves hold the same bits as the full
/// product (a product commutes exactly) for about half its multiplications.
fn normal_matrix<const N: usize>(jacobian: &Jacobian<N>) -> [[f64; 6]; 6] {
    let mut out = [[0.0; 6]; 6];
    for i in 0..6 {
        for j in i..6 {
            let mut s = jacobian[(i, 0)] * jacobian[(j, 0)];
            for k in 1..N {
                s += jacobian[(i, k)] * jacobian[(j, k)];
            }
            out[i][j] = s;
            out[j][i] = s;
        }
    }
    out
}

impl Solver {
    /// Builds J⁺ of `jacobian` per [`Singularity`].
    ///
    /// σ_min is needed only to choose the damping, and rarely even then: λ_max((JJᵀ)⁻¹) ≤
    /// tr((JJᵀ)⁻¹) gives σ_min ≥ 1/√tr((JJᵀ)⁻¹), so whenever that bound clears ε the exact
    /// pseudo-inverse is chosen without it (as it always is with ε = 0).
    fn build<const N: usize>(&mut self, jacobian: &Jacobian<N>, singularity: &Singularity) {
        self.normal = normal_matrix(jacobian);
        self.sigma = None;
        self.damping = 0.0;
        self.singular = !self.ldl.factor(&self.normal);
        self.factor_ready = false;
        let epsilon = singularity.sigma_threshold;
        let mu = if self.singular {
            // σ_min = 0: full damping (at least a tiny one).
            singularity.max_damping.max(1e-9)
        } else {
            let clear =
                epsilon <= 0.0 || spd::trace_of_inverse(self.factor()) * epsilon * epsilon <= 1.0;
            if clear || self.sigma_min() >= epsilon {
                return;
            }
            let ratio = self.sigma_min() / epsilon;
            singularity.max_damping * (1.0 - ratio * ratio).max(0.0).sqrt()
        };
        self.damped_normal = self.normal;
        for i in 0..6 {
            self.damped_normal[i][i] += mu * mu;
        }
        if self.damped_ldl.factor(&self.damped_normal) {
            self.damping = mu;
        } else if self.singular {
            // Not even the damped matrix factors (non-finite J): J⁺ = Jᵀ.
            self.damped_ldl = spd::Ldl::IDENTITY;
            self.damping = mu;
        }
    }

    /// J⁺·y = Jᵀ(JJᵀ + μ²I)⁻¹·y, the 6×6 solve by substitutions (backward stable: see
    /// [`spd`]).
    fn apply<const N: usize>(&self, jacobian: &Jacobian<N>, y: &Vector6<f64>) -> SVector<f64, N> {
        let ldl = if self.damping > 0.0 {
            &self.damped_ldl
        } else {
            &self.ldl
        };
        let w = ldl.solve(&[y[0], y[1], y[2], y[3], y[4], y[5]]);
        jacobian.tr_mul(&Vector6::from(w))
    }

    /// L⁻¹ of the last [`Solver::build`]'s JJᵀ (not singular), computed at the first call.
    fn factor(&mut self) -> &spd::M6 {
        if !self.factor_ready {
            self.ldl.inverse_factor(&mut self.factor);
            self.factor_ready = true;
        }
        &self.factor
    }

    /// σ_min of the J of the last [`Solver::build`].
    fn sigma_min(&mut self) -> f64 {
        if let Some(v) = self.sigma {
            return v;
        }
        let v = if self.singular {
            0.0
        } else {
            let lambda = self.shifted_lambda_min().unwrap_or_else(|| {
                self.factor();
                1.0 / spd::largest_eigenvalue_of_inverse(&self.factor, &mut self.vector)
            });
            self.last_lambda = lambda;
            lambda.max(0.0).sqrt()
        };
        self.sigma = Some(v);
        v
    }

    /// λ_min(JJᵀ) by power iteration on (JJᵀ − s·I)⁻¹ with s just below the last λ_min (same
    /// eigenvectors, ratio (λ_min − s)/(λ₂ − s) instead of λ_min/λ₂: two or three solves when J
    /// moved little); `None` when there is no last value or JJᵀ − s·I is not positive definite
    /// (λ_min fell below s).
    fn shifted_lambda_min(&mut self) -> Option<f64> {
        let shift = 0.99 * self.last_lambda;
        if !(shift > 0.0 && shift.is_finite()) {
            return None;
        }
        let mut shifted = self.normal;
        for (i, row) in shifted.iter_mut().enumerate() {
            row[i] -= shift;
        }
        let mut ldl = spd::Ldl::IDENTITY;
        if !ldl.factor(&shifted) {
            return None;
        }
        let mut factor = [[0.0; 6]; 6];
        ldl.inverse_factor(&mut factor);
        Some(shift + 1.0 / spd::largest_eigenvalue_of_inverse(&factor, &mut self.vector))
    }
}

/// A fixed unit start vector for σ_min's power iteration (any vector with no special structure).
const SIGMA_START: [f64; 6] = [0.5476, 0.4545, 0.3888, 0.3395, 0.3012, 0.2683];

/// How the arm's base frame moves with the joints (a free-floating robot), for
/// [`Planner::step`]. Every quantity in the arm's base-frame axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MovingBase<const N: usize> {
    /// The tool Jacobian to plan with instead of the fixed-base one: J_g (tool twist in the
    /// inertial frame per unit Θ̇, expressed in base-frame axes).
    pub jacobian: Jacobian<N>,
    /// Rows 0..3: V, the velocity of the base frame's origin per unit Θ̇ (m/rad); rows 3..6: Ω, its
    /// angular velocity per unit Θ̇ (inertial, base-frame axes).
    pub frame_motion: SMatrix<f64, 6, N>,
}

/// ∇ through a point Jacobian J_p: J_pᵀ·g, plus the moving base's Vᵀ·g + Ωᵀ·(p × g).
#[inline]
fn with_base_motion<const N: usize>(
    grad: SVector<f64, N>,
    point: &Vector3<f64>,
    g: &Vector3<f64>,
    moving: Option<&MovingBase<N>>,
) -> SVector<f64, N> {
    match moving {
        None => grad,
        Some(m) => {
            let v = m.frame_motion.fixed_view::<3, N>(0, 0);
            let w = m.frame_motion.fixed_view::<3, N>(3, 0);
            grad + v.tr_mul(g) + w.tr_mul(&point.cross(g))
        }
    }
}

/// What a [`Planner`] carries from one tick to the next: the guard's multipliers (Hildreth's warm
/// start) with the pairs they belong to, and σ_min's last eigenvector and λ_min (its shifted
/// power iteration starts there).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct WarmStart {
    /// The guard's stage 1 and stage 2 multipliers.
    pub guard_multipliers: [Vec<f64>; 2],
    /// The (obstacle, segment) pairs, then (usize::MAX, crossing rows), they were solved for.
    pub guard_pairs: [Vec<(usize, usize)>; 2],
    /// The last σ_min computation's eigenvector of (JJᵀ)⁻¹.
    pub sigma_vector: [f64; 6],
    /// Its λ_min = σ_min² (0: none yet).
    pub sigma_lambda: f64,
}

/// What one [`Planner::step`] plans against besides the arm: the obstacles, the task, and how
/// the base moves.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a, const N: usize> {
    /// The obstacles' shapes.
    pub shapes: &'a [ObstacleShape],
    /// Their poses in the arm's base frame (already predicted to the step's end); shapes and
    /// poses pair up, extra entries of either are ignored.
    pub poses_base_body: &'a [Pose],
    /// The primary task: [v; ω] of the tool, base frame.
    pub xdot_e: Vector6<f64>,
    /// α ∈ [0, 1] applied to the primary task (1 = the paper's step; out of range is clamped,
    /// not finite is 0).
    pub task_scale: f64,
    /// How the base frame moves with the joints (a free-floating robot); `None` for a fixed base.
    pub moving: Option<&'a MovingBase<N>>,
}

impl<'a, const N: usize> StepInput<'a, N> {
    /// The paper's step: the full task, a fixed base.
    pub fn new(
        shapes: &'a [ObstacleShape],
        poses_base_body: &'a [Pose],
        xdot_e: Vector6<f64>,
    ) -> Self {
        Self {
            shapes,
            poses_base_body,
            xdot_e,
            task_scale: 1.0,
            moving: None,
        }
    }
}

/// The redundancy-resolution step, owning its reusable report.
#[derive(Debug, Clone)]
pub struct Planner<const N: usize> {
    report: StepReport<N>,
    solver: Solver,
    batches: Batches,
    band_radii: coverage::BandRadii,
    guard: guard::Guard<N>,
}

impl<const N: usize> Default for Planner<N> {
    fn default() -> Self {
        Self {
            report: StepReport::default(),
            solver: Solver::default(),
            batches: Batches::default(),
            band_radii: coverage::BandRadii::default(),
            guard: guard::Guard::default(),
        }
    }
}

impl<const N: usize> Planner<N> {
    /// A planner with an empty report.
    pub fn new() -> Self {
        Self::default()
    }

    /// The report of the last step.
    pub fn report(&self) -> &StepReport<N> {
        &self.report
    }

    /// What the planner carries from one tick to the next, for a caller that stops and resumes
    /// a run; everything else it holds is rebuilt by the next step.
    pub fn warm_start(&self) -> WarmStart {
        let (guard_multipliers, guard_pairs) = self.guard.warm_start();
        WarmStart {
            guard_multipliers,
            guard_pairs,
            sigma_vector: self.solver.vector,
            sigma_lambda: self.solver.last_lambda,
        }
    }

    /// Resumes from a [`Planner::warm_start`].
    pub fn set_warm_start(&mut self, warm: WarmStart) {
        self.guard
            .set_warm_start((warm.guard_multipliers, warm.guard_pairs));
        self.solver.vector = warm.sigma_vector;
        self.solver.last_lambda = warm.sigma_lambda;
    }

    /// σ_min of the last step's J (0 if JJᵀ was singular to rounding; 0 before any step).
    /// Computed on the first call after a step, unless the step needed it to choose the damping.
    pub fn sigma_min(&mut self) -> f64 {
        self.solver.sigma_min()
    }

    /// One step [34]: joint rates that realise the input's `xdot_e` ([v; ω] of the tool, base
    /// frame) while the null space moves the arm away from the obstacles at their (already
    /// predicted) poses, with the primary task scaled by α ∈ [0, 1] (task relaxation):
    ///
    /// ```text
    /// Θ̇ = α·J⁺ẋₑ + (I − α·J⁺J)·drive
    /// ```
    ///
    /// α = 1 is the paper's step; as α falls the task gives way and the avoidance drive, no longer
    /// confined to the null space, moves even the points that the end-effector pose pins (W, T);
    /// α = 0 abandons the task and only evades.
    ///
    /// With a moving base (a free-floating robot) the step plans with `moving.jacobian` (J_g)
    /// and adds the base motion to every point Jacobian of ∇H (module doc); the obstacles' poses
    /// and `xdot_e` are then in the arm's *current* base frame.
    pub fn step(
        &mut self,
        at: &Posed<N>,
        input: &StepInput<N>,
        settings: &PlannerSettings<N>,
    ) -> &StepReport<N> {
        let StepInput {
            shapes,
            poses_base_body,
            xdot_e,
            task_scale,
            moving,
        } = *input;
        let (arm, frames) = (at.arm(), at.frames());
        let alpha = if task_scale.is_finite() {
            task_scale.clamp(0.0, 1.0)
        } else {
            0.0
        };
        let report = &mut self.report;
        match moving {
            Some(m) => report.jacobian = m.jacobian,
            None => arm.jacobian_into(frames, &mut report.jacobian),
        }
        arm.key_point_positions(frames, &mut report.key_points);
        pseudo_distances(&mut self.batches, shapes, poses_base_body, report);

        report.grad_h = SVector::zeros();
        report.null_drive = SVector::zeros();
        report.active_on_segment = None;
        report.pairs.clear();
        report.k = 0.0;
        if settings.coverage == Coverage::Continuous && !shapes.is_empty() {
            refine_along_segments(
                at,
                shapes,
                poses_base_body,
                settings.lambda,
                &mut self.band_radii,
                report,
            );
        }
        if let (Some(d_min), Some(active)) = (report.d_hat_min, report.active) {
            report.grad_h = match report.active_on_segment {
                Some((segment, s)) => {
                    let pair = report
                        .pairs
                        .iter()
                        .find(|p| p.obstacle == active.obstacle && p.segment == segment);
                    let pair = pair.copied().unwrap_or(Pair {
                        obstacle: active.obstacle,
                        segment,
                        s,
                        primitive: active.primitive,
                        d_hat: d_min,
                    });
                    pair_gradient(
                        at,
                        &pair,
                        &shapes[pair.obstacle],
                        &poses_base_body[pair.obstacle],
                        moving,
                    )
                }
                None => objective_gradient(
                    arm,
                    frames,
                    &report.key_points[active.point],
                    active,
                    &shapes[active.obstacle],
                    &poses_base_body[active.obstacle],
                    moving,
                ),
            };
            report.k = adaptive_gain(d_min, settings.k_max, settings.lambda);
            if settings.avoidance {
                report.null_drive = match settings.objective {
                    Objective::Paper => report.grad_h * report.k,
                    Objective::Barrier => {
                        barrier_drive(at, shapes, poses_base_body, settings, report, moving)
                    }
                };
            }
        }
        if !settings.avoidance {
            report.k = 0.0;
        }
        // The joint-limit term (module `limits`): zero, and not added, away from the stops.
        if let Some(limits) = &settings.joint_limits {
            let (drive, any) = limits::limit_drive(at.q(), limits, &settings.limit_term);
            if any {
                report.null_drive += drive;
            }
        }

        let solver = &mut self.solver;
        solver.build(&report.jacobian, &settings.singularity);
        report.damping = solver.damping;
        report.task_scale = alpha;
        let drive = report.null_drive;
        let qdot = if drive.iter().all(|x| *x == 0.0) {
            solver.apply(&report.jacobian, &(xdot_e * alpha))
        } else {
            solver.apply(
                &report.jacobian,
                &((xdot_e - report.jacobian * drive) * alpha),
            ) + drive
        };
        report.qdot_unlimited = qdot;
        report.rate_scale = rate_scale(&qdot, settings.joint_rate_limits.as_ref());
        report.qdot = qdot * report.rate_scale;
        &self.report
    }
}

impl<const N: usize> Planner<N> {
    /// The predictive guard (module [`guard`]) applied to the last step: Θ̇ from the step's
    /// Θ̇ before rate limiting, kept inside `rate_box` and the approaches' velocity dampers, the
    /// null space first. Replaces the report's `qdot` (and `rate_scale`, now 1: the box holds the
    /// limits joint by joint). `at` and `moving` are the step's. `bias` is added to that Θ̇
    /// first: a null-space rate chosen ahead of time (zero for none).
    pub fn guard(
        &mut self,
        at: &Posed<N>,
        approaches: &[guard::Approach],
        rate_box: &guard::RateBox<N>,
        settings: &guard::GuardSettings,
        moving: Option<&MovingBase<N>>,
        bias: &SVector<f64, N>,
    ) -> guard::GuardReport {
        let report = &mut self.report;
        let reference = report.qdot_unlimited + bias;
        let solver = &self.solver;
        let jacobian = report.jacobian;
        let (arm, frames) = (at.arm(), at.frames());
        let point_term = |a: &guard::Approach, u: &Vector3<f64>| {
            let grad = arm.segment_point_jacobian_tr_mul(frames, a.segment, a.s, u);
            with_base_motion(grad, &a.point, u, moving)
        };
        let project = |v: &SVector<f64, N>| v - solver.apply(&jacobian, &(jacobian * v));
        let (qdot, outcome) = self.guard.solve(
            &reference, &jacobian, approaches, point_term, project, rate_box, settings,
        );
        report.qdot = qdot;
        report.rate_scale = 1.0;
        outcome
    }
}

/// Continuous coverage: the minimum of every obstacle's S along every link segment that can reach
/// the band (fills `report.pairs`); where it is below the key-point value it becomes the obstacle's
/// d̂ (and the active pair moves onto the segment).
fn refine_along_segments<const N: usize>(
    at: &Posed<N>,
    shapes: &[ObstacleShape],
    poses_base_body: &[Pose],
    lambda: f64,
    band_radii: &mut coverage::BandRadii,
    report: &mut StepReport<N>,
) {
    let arm = at.arm();
    let segments = arm.segment_count();
    let mut anchors = [Vector3::zeros(); 16];
    let count = arm.anchors().len().min(anchors.len());
    for (a, slot) in anchors.iter_mut().enumerate().take(count) {
        *slot = arm.anchor_position(at.frames(), a);
    }
    // At most one pair per (obstacle, segment): reserving that once keeps later steps allocation-free.
    report.pairs.reserve(shapes.len() * segments);
    let mut best = report.d_hat_min.unwrap_or(f64::INFINITY);
    for (i, (shape, pose)) in shapes.iter().zip(poses_base_body).enumerate() {
        let rotation = pose.rotation.to_rotation_matrix();
        let c = pose.translation.vector;
        // S below this puts the pair inside the band d̂ < λ.
        let band = lambda * shape.weight() + shape.margin();
        let radii = band_radii.get(i, shape, band);
        for seg in 0..segments.min(count - 1) {
            let Some(m) = coverage::segment_min(
                shape,
                rotation.matrix(),
                &c,
                &anchors[seg],
                &anchors[seg + 1],
                band,
                radii,
            ) else {
                continue;
            };
            let (d_tilde, d_hat) = shape.pseudo_distance(m.value);
            report.pairs.push(Pair {
                obstacle: i,
                segment: seg,
                s: m.s,
                primitive: m.primitive,
                d_hat,
            });
            if d_hat < report.d_hat[i] {
                report.d_hat[i] = d_hat;
                report.d_tilde[i] = d_tilde;
                report.closest[i] = (nearest_key_point(arm, seg, m.s), m.primitive);
            }
            if d_hat < best {
                best = d_hat;
                report.d_hat_min = Some(d_hat);
                report.active = Some(Active {
                    obstacle: i,
                    point: nearest_key_point(arm, seg, m.s),
                    primitive: m.primitive,
                });
                report.active_on_segment = Some((seg, m.s));
            }
        }
    }
}

/// The key point nearest to position s on segment `seg` (for naming a segment minimiser).
fn nearest_key_point<const N: usize>(arm: &Arm<N>, seg: usize, s: f64) -> usize {
    let mut best = (f64::INFINITY, 0);
    for (k, kp) in arm.key_points().iter().enumerate() {
        let at = if kp.anchor_a == kp.anchor_b {
            match kp.anchor_a {
                a if a == seg => Some(0.0),
                a if a == seg + 1 => Some(1.0),
                _ => None,
            }
        } else if kp.anchor_a == seg && kp.anchor_b == seg + 1 {
            Some(kp.s)
        } else {
            None
        };
        if let Some(at) = at
            && (at - s).abs() < best.0
        {
            best = ((at - s).abs(), k);
        }
    }
    best.1
}

/// ∇d̂ of a pair on a segment: (1/w)·J_p(s*)ᵀ·R·R_off·∇S(x*) (envelope theorem, module `coverage`).
fn pair_gradient<const N: usize>(
    at: &Posed<N>,
    pair: &Pair,
    shape: &ObstacleShape,
    pose_base_body: &Pose,
    moving: Option<&MovingBase<N>>,
) -> SVector<f64, N> {
    let (arm, frames) = (at.arm(), at.frames());
    let rotation = pose_base_body.rotation.to_rotation_matrix();
    let a = arm.anchor_position(frames, pair.segment);
    let b = arm.anchor_position(frames, pair.segment + 1);
    let p = a + (b - a) * pair.s;
    let p_body = rotation
        .matrix()
        .tr_mul(&(p - pose_base_body.translation.vector));
    let grad_base =
        rotation.matrix() * shape.gradient_body(pair.primitive, &p_body) / shape.weight();
    let grad = arm.segment_point_jacobian_tr_mul(frames, pair.segment, pair.s, &grad_base);
    with_base_motion(grad, &p, &grad_base, moving)
}

/// Σ k(d̂_p)·∇d̂_p over the pairs inside λ: with continuous coverage every (obstacle, segment) pair
/// found, else every obstacle at its closest key point.
fn barrier_drive<const N: usize>(
    at: &Posed<N>,
    shapes: &[ObstacleShape],
    poses_base_body: &[Pose],
    settings: &PlannerSettings<N>,
    report: &StepReport<N>,
    moving: Option<&MovingBase<N>>,
) -> SVector<f64, N> {
    let mut drive = SVector::<f64, N>::zeros();
    if settings.coverage == Coverage::Continuous {
        for pair in &report.pairs {
            let k = adaptive_gain(pair.d_hat, settings.k_max, settings.lambda);
            if k > 0.0 {
                drive += pair_gradient(
                    at,
                    pair,
                    &shapes[pair.obstacle],
                    &poses_base_body[pair.obstacle],
                    moving,
                ) * k;
            }
        }
    }
    // Obstacles with no pair on a segment (samples coverage, or not refined) act at their closest key point.
    for (i, &d_hat) in report.d_hat.iter().enumerate() {
        let refined = settings.coverage == Coverage::Continuous
            && report.pairs.iter().any(|p| p.obstacle == i);
        let k = adaptive_gain(d_hat, settings.k_max, settings.lambda);
        if refined || k == 0.0 {
            continue;
        }
        let (point, primitive) = report.closest[i];
        let active = Active {
            obstacle: i,
            point,
            primitive,
        };
        drive += objective_gradient(
            at.arm(),
            at.frames(),
            &report.key_points[point],
            active,
            &shapes[i],
            &poses_base_body[i],
            moving,
        ) * k;
    }
    drive
}

/// The largest factor s ≤ 1 with |s·θ̇ᵢ| ≤ limitᵢ for every joint.
pub fn rate_scale<const N: usize>(qdot: &SVector<f64, N>, limits: Option<&SVector<f64, N>>) -> f64 {
    let Some(limits) = limits else { return 1.0 };
    let mut scale: f64 = 1.0;
    for i in 0..N {
        let rate = qdot[i].abs();
        if rate > limits[i] {
            scale = scale.min(limits[i] / rate);
        }
    }
    scale
}

/// J⁺ and the projector: (I − J⁺J)·v for a vector v, with the exact pseudo-inverse (for tests and tools).
pub fn null_space_projection<const N: usize>(
    jacobian: &Jacobian<N>,
    v: &SVector<f64, N>,
) -> SVector<f64, N> {
    let mut solver = Solver::default();
    solver.build(jacobian, &Singularity::EXACT);
    v - solver.apply(jacobian, &(jacobian * v))
}

/// J⁺·y with the settings' singularity handling, and the (σ_min, μ) used.
pub fn pseudo_inverse_apply<const N: usize>(
    jacobian: &Jacobian<N>,
    y: &Vector6<f64>,
    singularity: &Singularity,
) -> (SVector<f64, N>, f64, f64) {
    let mut solver = Solver::default();
    solver.build(jacobian, singularity);
    let (qdot, damping) = (solver.apply(jacobian, y), solver.damping);
    (qdot, solver.sigma_min(), damping)
}

#[cfg(test)]
mod tests;
