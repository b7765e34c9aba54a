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
//! J⁺ = Jᵀ(JJᵀ + μ²I)⁻¹ through a Cholesky factorisation of the 6×6 JJᵀ + μ²I (module `spd`).
//! μ = 0 (the exact Moore–Penrose inverse) while the smallest singular value σ_min of J is at least
//! `sigma_threshold`; below it, damped least squares with μ² = (1 − (σ_min/ε)²)·μ_max², which is
//! continuous at σ_min = ε. σ_min is the square root of 1/λ_max((JJᵀ)⁻¹), found by power
//! iteration warm-started from the previous step (Rayleigh quotient converged to 1e-13 relative). Joint-rate limits scale Θ̇ uniformly, so its direction
//! (and with it the ratio of primary to secondary task) is kept.
//!
//! Ties are broken toward the first index: obstacle, then key point, then primitive.
//! With no obstacles, k = 0, d̂_min is `None` and ∇H = 0.

mod spd;

use nalgebra::{SMatrix, SVector, Vector3, Vector6};

use crate::frames::Pose;
use crate::geometry::ObstacleShape;
use crate::geometry::batch::{PointsSoa, min_value_at_points};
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
        Self {
            sigma_threshold: 0.02,
            max_damping: 0.05,
        }
    }
}

impl Singularity {
    /// The paper's exact pseudo-inverse (damping only if JJᵀ is singular to rounding).
    pub const EXACT: Singularity = Singularity {
        sigma_threshold: 0.0,
        max_damping: 1e-9,
    };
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
        Self {
            k_max: 0.1,
            lambda: 5.0,
            singularity: Singularity::default(),
            joint_rate_limits: None,
            avoidance: true,
        }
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
    key_points: &PointsSoa,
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
        let m = min_value_at_points(
            shape,
            rotation.matrix(),
            &pose.translation.vector,
            key_points,
        );
        let d_tilde = m.value - shape.margin;
        let d_hat = d_tilde / shape.weight;
        report.d_tilde.push(d_tilde);
        report.d_hat.push(d_hat);
        report.closest.push((m.point, m.primitive));
        if d_hat < best {
            best = d_hat;
            report.d_hat_min = Some(d_hat);
            report.active = Some(Active {
                obstacle: i,
                point: m.point,
                primitive: m.primitive,
            });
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

/// J⁺ = Jᵀ(JJᵀ + μ²I)⁻¹ with the (σ_min, μ) it was built with.
struct PseudoInverse<'a, const N: usize> {
    jacobian: &'a Jacobian<N>,
    /// JJᵀ + μ²I.
    normal: spd::M6,
    inverse: spd::M6,
    sigma_min: f64,
    damping: f64,
}

impl<const N: usize> PseudoInverse<'_, N> {
    /// J⁺·y = Jᵀ(JJᵀ + μ²I)⁻¹·y, with one step of iterative refinement on the 6×6 solve (it
    /// brings the explicit inverse back to the accuracy of triangular solves near singularities).
    fn apply(&self, y: &Vector6<f64>) -> SVector<f64, N> {
        let y = [y[0], y[1], y[2], y[3], y[4], y[5]];
        let mut w = spd::mul(&self.inverse, &y);
        let aw = spd::mul(&self.normal, &w);
        let residual: [f64; 6] = std::array::from_fn(|i| y[i] - aw[i]);
        let correction = spd::mul(&self.inverse, &residual);
        w.iter_mut().zip(correction).for_each(|(wi, ci)| *wi += ci);
        self.jacobian.tr_mul(&Vector6::from(w))
    }
}

/// Builds J⁺ per [`Singularity`]; `warm` is the eigenvector guess for σ_min (updated).
fn pseudo_inverse<'a, const N: usize>(
    jacobian: &'a Jacobian<N>,
    singularity: &Singularity,
    warm: &mut [f64; 6],
) -> PseudoInverse<'a, N> {
    let jjt: SMatrix<f64, 6, 6> = jacobian * jacobian.transpose();
    let damped = |mu2: f64| -> spd::M6 {
        std::array::from_fn(|i| {
            std::array::from_fn(|j| jjt[(i, j)] + if i == j { mu2 } else { 0.0 })
        })
    };
    let identity: spd::M6 =
        std::array::from_fn(|i| std::array::from_fn(|j| if i == j { 1.0 } else { 0.0 }));
    let normal = damped(0.0);
    match spd::inverse(&normal) {
        Some(inverse) => {
            let sigma_min = (1.0 / spd::largest_eigenvalue(&inverse, warm))
                .max(0.0)
                .sqrt();
            if sigma_min >= singularity.sigma_threshold {
                return PseudoInverse {
                    jacobian,
                    normal,
                    inverse,
                    sigma_min,
                    damping: 0.0,
                };
            }
            let ratio = sigma_min / singularity.sigma_threshold;
            let mu = singularity.max_damping * (1.0 - ratio * ratio).max(0.0).sqrt();
            let normal_damped = damped(mu * mu);
            match spd::inverse(&normal_damped) {
                Some(inverse) => PseudoInverse {
                    jacobian,
                    normal: normal_damped,
                    inverse,
                    sigma_min,
                    damping: mu,
                },
                None => PseudoInverse {
                    jacobian,
                    normal,
                    inverse,
                    sigma_min,
                    damping: 0.0,
                },
            }
        }
        None => {
            // JJᵀ is singular to rounding: σ_min = 0, full damping (at least a tiny one).
            let mu = singularity.max_damping.max(1e-9);
            let normal = damped(mu * mu);
            let inverse = spd::inverse(&normal).unwrap_or(identity);
            PseudoInverse {
                jacobian,
                normal,
                inverse,
                sigma_min: 0.0,
                damping: mu,
            }
        }
    }
}

/// A fixed unit start vector for σ_min's power iteration (any vector with no special structure).
const SIGMA_START: [f64; 6] = [0.5476, 0.4545, 0.3888, 0.3395, 0.3012, 0.2683];

/// The redundancy-resolution step, owning its reusable report.
#[derive(Debug, Clone)]
pub struct Planner<const N: usize> {
    report: StepReport<N>,
    /// Eigenvector of (JJᵀ)⁻¹ for σ_min at the last step (warm start of the next).
    sigma_vector: [f64; 6],
    points: PointsSoa,
}

impl<const N: usize> Default for Planner<N> {
    fn default() -> Self {
        Self {
            report: StepReport::default(),
            sigma_vector: SIGMA_START,
            points: PointsSoa::default(),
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
        self.points.fill(&report.key_points);
        pseudo_distances(&self.points, shapes, poses_base_body, report);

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

        let pinv = pseudo_inverse(
            &report.jacobian,
            &settings.singularity,
            &mut self.sigma_vector,
        );
        report.sigma_min = pinv.sigma_min;
        report.damping = pinv.damping;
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
pub fn null_space_projection<const N: usize>(
    jacobian: &Jacobian<N>,
    v: &SVector<f64, N>,
) -> SVector<f64, N> {
    let pinv = pseudo_inverse(jacobian, &Singularity::EXACT, &mut SIGMA_START.clone());
    v - pinv.apply(&(jacobian * v))
}

/// J⁺·y with the settings' singularity handling, and the (σ_min, μ) used.
pub fn pseudo_inverse_apply<const N: usize>(
    jacobian: &Jacobian<N>,
    y: &Vector6<f64>,
    singularity: &Singularity,
) -> (SVector<f64, N>, f64, f64) {
    let pinv = pseudo_inverse(jacobian, singularity, &mut SIGMA_START.clone());
    (pinv.apply(y), pinv.sigma_min, pinv.damping)
}

#[cfg(test)]
mod tests;
