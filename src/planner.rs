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
//! J⁺ = Jᵀ(JJᵀ + μ²I)⁻¹ through a Cholesky factorisation of the 6×6 JJᵀ + μ²I. μ = 0 (the exact
//! Moore–Penrose inverse) while the smallest singular value σ_min of J is at least
//! `sigma_threshold`; below it, damped least squares with μ² = (1 − (σ_min/ε)²)·μ_max², which is
//! continuous at σ_min = ε. σ_min is found by inverse iteration on the Cholesky factor (Rayleigh
//! quotient, converged to 1e-12 relative). Joint-rate limits scale Θ̇ uniformly, so its direction
//! (and with it the ratio of primary to secondary task) is kept.
//!
//! Ties are broken toward the first index: obstacle, then key point, then primitive.
//! With no obstacles, k = 0, d̂_min is `None` and ∇H = 0.

use nalgebra::{Cholesky, Const, SMatrix, SVector, Vector3, Vector6};

use crate::frames::Pose;
use crate::geometry::ObstacleShape;
use crate::kinematics::{Arm, Frames, Jacobian};

/// How the pseudo-inverse behaves near singularities.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Singularity {
    /// ε: below this σ_min of J, damped least squares takes over (m, for the paper's metre-scale arm). Default 0.02.
    /// 0 keeps the exact pseudo-inverse everywhere (the paper's behaviour).
    pub sigma_threshold: f64,
    /// μ_max: the damping reached at σ_min = 0. Default 0.05.
    pub max_damping: f64,
}

impl Default for Singularity {
    fn default() -> Self {
        Self { sigma_threshold: 0.02, max_damping: 0.05 }
    }
}

impl Singularity {
    /// The paper's exact pseudo-inverse (damping only if JJᵀ is singular to rounding).
    pub const EXACT: Singularity = Singularity { sigma_threshold: 0.0, max_damping: 1e-9 };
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
}

impl<const N: usize> Default for PlannerSettings<N> {
    fn default() -> Self {
        Self { k_max: 0.1, lambda: 5.0, singularity: Singularity::default(), joint_rate_limits: None, avoidance: true }
    }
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
    /// Frames of the arm at q.
    pub frames: Frames<N>,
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
    /// ∇H (rad⁻¹), zero without obstacles.
    pub grad_h: SVector<f64, N>,
    /// The adaptive gain k.
    pub k: f64,
    /// σ_min of J.
    pub sigma_min: f64,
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
            frames: Frames {
                rotations: [nalgebra::Matrix3::identity(); N],
                origins: [Vector3::zeros(); N],
            },
            jacobian: Jacobian::<N>::zeros(),
            key_points: Vec::new(),
            d_tilde: Vec::new(),
            d_hat: Vec::new(),
            closest: Vec::new(),
            d_hat_min: None,
            active: None,
            grad_h: SVector::zeros(),
            k: 0.0,
            sigma_min: 0.0,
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

/// Pseudo-distances of every obstacle at the given key points (base frame): fills `report.d_tilde`,
/// `d_hat`, `closest`, `d_hat_min` and `active`.
pub fn pseudo_distances<const N: usize>(
    key_points: &[Vector3<f64>],
    shapes: &[ObstacleShape],
    poses_base_body: &[Pose],
    report: &mut StepReport<N>,
) {
    report.d_tilde.clear();
    report.d_hat.clear();
    report.closest.clear();
    report.d_hat_min = None;
    report.active = None;
    let mut best = f64::INFINITY;
    for (i, (shape, pose)) in shapes.iter().zip(poses_base_body).enumerate() {
        let rotation = pose.rotation.to_rotation_matrix();
        let r = rotation.matrix();
        let c = pose.translation.vector;
        let mut s_min = f64::INFINITY;
        let mut arg = (0, 0);
        for (k, p) in key_points.iter().enumerate() {
            let p_body = r.tr_mul(&(p - c));
            let (s, j) = shape.value(&p_body);
            if s < s_min {
                s_min = s;
                arg = (k, j);
            }
        }
        let d_tilde = s_min - shape.margin;
        let d_hat = d_tilde / shape.weight;
        report.d_tilde.push(d_tilde);
        report.d_hat.push(d_hat);
        report.closest.push(arg);
        if d_hat < best {
            best = d_hat;
            report.d_hat_min = Some(d_hat);
            report.active = Some(Active { obstacle: i, point: arg.0, primitive: arg.1 });
        }
    }
}

/// ∇H at the active triple: (1/w)·J_p(k*)ᵀ·Rᵢ·R_off·∇S.
pub fn objective_gradient<const N: usize>(
    arm: &Arm<N>,
    frames: &Frames<N>,
    key_point: &Vector3<f64>,
    active: Active,
    shape: &ObstacleShape,
    pose_base_body: &Pose,
) -> SVector<f64, N> {
    let rotation = pose_base_body.rotation.to_rotation_matrix();
    let r = rotation.matrix();
    let p_body = r.tr_mul(&(key_point - pose_base_body.translation.vector));
    let grad_base = r * shape.gradient_body(active.primitive, &p_body) / shape.weight;
    let jp = arm.key_point_jacobian(frames, active.point);
    jp.tr_mul(&grad_base)
}

/// Smallest eigenvalue of the SPD matrix L·Lᵀ by inverse iteration with the Rayleigh quotient.
fn smallest_eigenvalue(chol: &Cholesky<f64, Const<6>>) -> f64 {
    let mut x = Vector6::new(1.0, 0.83, 0.71, 0.62, 0.55, 0.49).normalize();
    let mut estimate = f64::INFINITY;
    for _ in 0..200 {
        let y = chol.solve(&x);
        let norm = y.norm();
        if !(norm.is_finite() && norm > 0.0) {
            return 0.0;
        }
        // Rayleigh quotient of A⁻¹ at x: xᵀA⁻¹x; λ_min ≈ 1 / that.
        let rq = x.dot(&y);
        let next = 1.0 / rq;
        x = y / norm;
        if (next - estimate).abs() <= 1e-13 * next.abs() {
            return next.max(0.0);
        }
        estimate = next;
    }
    estimate.max(0.0)
}

/// The step's linear algebra: J⁺ applied through a Cholesky of JJᵀ + μ²I.
struct PseudoInverse<'a, const N: usize> {
    jacobian: &'a Jacobian<N>,
    chol: Cholesky<f64, Const<6>>,
}

impl<const N: usize> PseudoInverse<'_, N> {
    /// J⁺·y = Jᵀ(JJᵀ + μ²I)⁻¹·y.
    fn apply(&self, y: &Vector6<f64>) -> SVector<f64, N> {
        self.jacobian.tr_mul(&self.chol.solve(y))
    }
}

fn pseudo_inverse<'a, const N: usize>(jacobian: &'a Jacobian<N>, singularity: &Singularity) -> (PseudoInverse<'a, N>, f64, f64) {
    let jjt: SMatrix<f64, 6, 6> = jacobian * jacobian.transpose();
    let factor = |mu2: f64| {
        let mut a = jjt;
        for i in 0..6 {
            a[(i, i)] += mu2;
        }
        Cholesky::new(a)
    };
    match factor(0.0) {
        Some(chol) => {
            let sigma_min = smallest_eigenvalue(&chol).sqrt();
            if sigma_min >= singularity.sigma_threshold {
                return (PseudoInverse { jacobian, chol }, sigma_min, 0.0);
            }
            let ratio = sigma_min / singularity.sigma_threshold;
            let mu = singularity.max_damping * (1.0 - ratio * ratio).max(0.0).sqrt();
            let chol = factor(mu * mu).unwrap_or(chol);
            (PseudoInverse { jacobian, chol }, sigma_min, mu)
        }
        None => {
            // JJᵀ is singular to rounding: σ_min = 0, full damping (at least a tiny one).
            let mu = singularity.max_damping.max(1e-9);
            let chol = factor(mu * mu).unwrap_or_else(|| {
                Cholesky::new(SMatrix::<f64, 6, 6>::identity()).expect("the identity is SPD")
            });
            (PseudoInverse { jacobian, chol }, 0.0, mu)
        }
    }
}

/// The redundancy-resolution step, owning its reusable report.
#[derive(Debug, Clone, Default)]
pub struct Planner<const N: usize> {
    report: StepReport<N>,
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

    /// One step [34]: joint rates that realise `xdot_e` ([v; ω] of the tool, base frame) while the
    /// null space moves the arm away from the obstacles at their (already predicted) poses.
    pub fn step(
        &mut self,
        arm: &Arm<N>,
        q: &SVector<f64, N>,
        shapes: &[ObstacleShape],
        poses_base_body: &[Pose],
        xdot_e: &Vector6<f64>,
        settings: &PlannerSettings<N>,
    ) -> &StepReport<N> {
        let report = &mut self.report;
        report.frames = arm.frames(q);
        report.jacobian = arm.jacobian(&report.frames);
        arm.key_point_positions(&report.frames, &mut report.key_points);
        // Moved out and back (no allocation) so the distances can be written beside them.
        let key_points = std::mem::take(&mut report.key_points);
        pseudo_distances(&key_points, shapes, poses_base_body, report);
        report.key_points = key_points;

        report.grad_h = SVector::zeros();
        report.k = 0.0;
        if let (Some(d_min), Some(active)) = (report.d_hat_min, report.active) {
            report.grad_h = objective_gradient(
                arm,
                &report.frames,
                &report.key_points[active.point],
                active,
                &shapes[active.obstacle],
                &poses_base_body[active.obstacle],
            );
            if settings.avoidance {
                report.k = adaptive_gain(d_min, settings.k_max, settings.lambda);
            }
        }

        let (pinv, sigma_min, damping) = pseudo_inverse(&report.jacobian, &settings.singularity);
        report.sigma_min = sigma_min;
        report.damping = damping;
        let qdot = if report.k > 0.0 {
            let null_drive = report.grad_h * report.k;
            pinv.apply(&(xdot_e - report.jacobian * null_drive)) + null_drive
        } else {
            pinv.apply(xdot_e)
        };
        report.qdot_unlimited = qdot;
        report.rate_scale = rate_scale(&qdot, settings.joint_rate_limits.as_ref());
        report.qdot = qdot * report.rate_scale;
        &self.report
    }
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
pub fn null_space_projection<const N: usize>(jacobian: &Jacobian<N>, v: &SVector<f64, N>) -> SVector<f64, N> {
    let (pinv, _, _) = pseudo_inverse(jacobian, &Singularity::EXACT);
    v - pinv.apply(&(jacobian * v))
}

/// J⁺·y with the settings' singularity handling, and the (σ_min, μ) used.
pub fn pseudo_inverse_apply<const N: usize>(
    jacobian: &Jacobian<N>,
    y: &Vector6<f64>,
    singularity: &Singularity,
) -> (SVector<f64, N>, f64, f64) {
    let (pinv, sigma_min, mu) = pseudo_inverse(jacobian, singularity);
    (pinv.apply(y), sigma_min, mu)
}

#[cfg(test)]
mod tests;
