//! Poses, twists and rotations: the conventions every other module relies on.
//!
//! Units are SI (metres, seconds, radians). Rotations are stored as unit quaternions inside
//! [`Pose`] (nalgebra's `Isometry3`) and as 3×3 matrices in hot loops.
//!
//! Two Euler conventions are used by the paper and by our JSON:
//!
//! ```text
//! euler_xyz (α, β, γ):  R = Rx(α)·Ry(β)·Rz(γ)      (obstacle attitude, paper eq. 12–15)
//! euler_zyx (z, y, x):  R = Rz(z)·Ry(y)·Rx(x)      (end-effector attitude, paper eq. 39)
//! ```
//!
//! The X-Y-Z rate map of the paper [28] relates Euler rates to the angular velocity in the base frame:
//!
//! ```text
//! ω = N(ψ)·ψ̇,   N(ψ) = ⎡1   0      sβ   ⎤
//!                      ⎢0   cα  −sα·cβ  ⎥
//!                      ⎣0   sα   cα·cβ  ⎦      singular where cβ = 0 (β = ±90°)
//! ```
//!
//! Prediction one control period ahead (obstacles move with a constant twist, `v` the velocity of
//! the body-frame origin and `ω` the angular velocity, both in the base frame):
//!
//! ```text
//! exact:  p' = p + v·Δt,   R' = exp([ω]× Δt)·R
//! paper:  p' = p + v·Δt,   ψ' = ψ + N(ψ)⁻¹·ω·Δt        [paper 26–28]
//! ```
//!
//! The paper's rule is first-order in Δt; the two agree to O(Δt²).

use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// A rigid pose (position + unit quaternion); `pose_a_b` maps coordinates in frame b to frame a.
pub type Pose = Isometry3<f64>;

/// Below this |cos β| the X-Y-Z rate map N(ψ) is treated as singular (β within ~0.06° of ±90°).
pub const EULER_SINGULAR_COS: f64 = 1e-3;

/// Errors of the frame conversions.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum FrameError {
    /// The X-Y-Z Euler rate map N(ψ) cannot be inverted at this attitude.
    #[error(
        "X-Y-Z Euler rates are singular at beta = {beta_rad} rad (|cos beta| < {EULER_SINGULAR_COS})"
    )]
    EulerSingular {
        /// The middle angle β in radians.
        beta_rad: f64,
    },
}

/// Linear and angular velocity of a frame, both expressed in the base frame.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Velocity of the frame's origin, m/s.
    pub linear: Vector3<f64>,
    /// Angular velocity, rad/s.
    pub angular: Vector3<f64>,
}

impl Twist {
    /// A twist from its linear and angular parts.
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }
}

/// `R = Rx(α)·Ry(β)·Rz(γ)` for `psi = (α, β, γ)`.
pub fn rotation_from_euler_xyz(psi: &Vector3<f64>) -> Matrix3<f64> {
    let (sa, ca) = psi.x.sin_cos();
    let (sb, cb) = psi.y.sin_cos();
    let (sg, cg) = psi.z.sin_cos();
    Matrix3::new(
        cb * cg,
        -cb * sg,
        sb,
        ca * sg + sa * sb * cg,
        ca * cg - sa * sb * sg,
        -sa * cb,
        sa * sg - ca * sb * cg,
        sa * cg + ca * sb * sg,
        ca * cb,
    )
}

/// The X-Y-Z Euler angles of `r`, with β ∈ [−π/2, π/2] (at β = ±π/2, γ is set to 0).
pub fn euler_xyz_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let sb = r[(0, 2)].clamp(-1.0, 1.0);
    let beta = sb.asin();
    if (1.0 - sb.abs()) < 1e-15 {
        // Gimbal lock: only α ± γ is defined; put it all in α.
        let alpha = r[(2, 1)].atan2(r[(1, 1)]);
        return Vector3::new(alpha, beta, 0.0);
    }
    Vector3::new(
        (-r[(1, 2)]).atan2(r[(2, 2)]),
        beta,
        (-r[(0, 1)]).atan2(r[(0, 0)]),
    )
}

/// `R = Rz(z)·Ry(y)·Rx(x)` for `angles = (z, y, x)`.
pub fn rotation_from_euler_zyx(angles: &Vector3<f64>) -> Matrix3<f64> {
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), angles.x);
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), angles.y);
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), angles.z);
    (rz * ry * rx).into_inner()
}

/// The Z-Y-X Euler angles `(z, y, x)` of `r`, with y ∈ [−π/2, π/2].
pub fn euler_zyx_from_rotation(r: &Matrix3<f64>) -> Vector3<f64> {
    let sy = (-r[(2, 0)]).clamp(-1.0, 1.0);
    let y = sy.asin();
    if (1.0 - sy.abs()) < 1e-15 {
        let z = (-r[(0, 1)]).atan2(r[(1, 1)]);
        return Vector3::new(z, y, 0.0);
    }
    Vector3::new(r[(1, 0)].atan2(r[(0, 0)]), y, r[(2, 1)].atan2(r[(2, 2)]))
}

/// The paper's rate map N(ψ) for X-Y-Z Euler angles: ω = N(ψ)·ψ̇ [28].
pub fn rate_map_xyz(psi: &Vector3<f64>) -> Matrix3<f64> {
    let (sa, ca) = psi.x.sin_cos();
    let (sb, cb) = psi.y.sin_cos();
    Matrix3::new(1.0, 0.0, sb, 0.0, ca, -sa * cb, 0.0, sa, ca * cb)
}

/// X-Y-Z Euler rates ψ̇ = N(ψ)⁻¹·ω, in closed form; an error where N is singular.
pub fn euler_xyz_rates(
    psi: &Vector3<f64>,
    omega: &Vector3<f64>,
) -> Result<Vector3<f64>, FrameError> {
    let (sa, ca) = psi.x.sin_cos();
    let (sb, cb) = psi.y.sin_cos();
    if cb.abs() < EULER_SINGULAR_COS {
        return Err(FrameError::EulerSingular { beta_rad: psi.y });
    }
    let gamma_dot = (-sa * omega.y + ca * omega.z) / cb;
    let beta_dot = ca * omega.y + sa * omega.z;
    let alpha_dot = omega.x - sb * gamma_dot;
    Ok(Vector3::new(alpha_dot, beta_dot, gamma_dot))
}

/// A pose from a position and a rotation matrix (re-orthonormalised through the quaternion).
pub fn pose_from_parts(position: &Vector3<f64>, rotation: &Matrix3<f64>) -> Pose {
    let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation));
    Isometry3::from_parts(Translation3::from(*position), q)
}

/// How obstacles are predicted one Δt ahead (DESIGN §2); a scenario's `planner.prediction`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
#[schemars(rename = "PredictionSpec")]
pub enum Prediction {
    /// R' = exp([ω]×Δt)·R.
    #[default]
    Exact,
    /// Through X-Y-Z Euler angles, ψ' = ψ + N(ψ)⁻¹ω·Δt [26–28] (falls back to exact at β = ±90°).
    Paper,
}

impl Prediction {
    /// The pose `dt` after `pose` under a constant `twist`, and whether the paper's prediction
    /// fell back to the exact one (at β = ±90°, where N(ψ) is singular).
    pub fn predict(self, pose: &Pose, twist: &Twist, dt: f64) -> (Pose, bool) {
        match self {
            Prediction::Exact => (predict_pose_exact(pose, twist, dt), false),
            Prediction::Paper => match predict_pose_paper(pose, twist, dt) {
                Ok(p) => (p, false),
                Err(_) => (predict_pose_exact(pose, twist, dt), true),
            },
        }
    }
}

/// Exact constant-twist prediction: p' = p + v·Δt, R' = exp([ω]×Δt)·R.
pub fn predict_pose_exact(pose: &Pose, twist: &Twist, dt: f64) -> Pose {
    let rotation = UnitQuaternion::from_scaled_axis(twist.angular * dt) * pose.rotation;
    Isometry3::from_parts(
        Translation3::from(pose.translation.vector + twist.linear * dt),
        rotation,
    )
}

/// The paper's prediction of an attitude given as X-Y-Z Euler angles: ψ' = ψ + N(ψ)⁻¹·ω·Δt [27, 28].
pub fn predict_euler_xyz_paper(
    psi: &Vector3<f64>,
    omega: &Vector3<f64>,
    dt: f64,
) -> Result<Vector3<f64>, FrameError> {
    Ok(psi + euler_xyz_rates(psi, omega)? * dt)
}

/// The paper's prediction of a pose [26–28]: the attitude goes through its X-Y-Z Euler angles
/// (β taken in [−π/2, π/2]).
pub fn predict_pose_paper(pose: &Pose, twist: &Twist, dt: f64) -> Result<Pose, FrameError> {
    let psi = euler_xyz_from_rotation(pose.rotation.to_rotation_matrix().matrix());
    let psi_next = predict_euler_xyz_paper(&psi, &twist.angular, dt)?;
    Ok(pose_from_parts(
        &(pose.translation.vector + twist.linear * dt),
        &rotation_from_euler_xyz(&psi_next),
    ))
}

/// Rotation error as a rotation vector in the base frame: `log(R_target·R_currentᵀ)`, so that
/// rotating `current` by it about the base axes gives `target`. Its norm is in [0, π].
pub fn rotation_error(
    rotation_current: &UnitQuaternion<f64>,
    rotation_target: &UnitQuaternion<f64>,
) -> Vector3<f64> {
    (rotation_target * rotation_current.inverse()).scaled_axis()
}

/// The unit quaternion of a rotation matrix that is orthonormal to rounding.
pub fn quaternion_from_matrix(rotation: &Matrix3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*rotation))
}

/// Skew-symmetric matrix `[v]×` with `[v]×·w = v × w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// A unit vector along `v`, or `None` for a (near-)zero vector.
pub fn unit(v: &Vector3<f64>) -> Option<Unit<Vector3<f64>>> {
    Unit::try_new(*v, 1e-300)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn angle() -> impl Strategy<Value = f64> {
        -3.1..3.1f64
    }

    #[test]
    fn euler_xyz_is_rx_ry_rz() {
        let psi = Vector3::new(0.3, -0.7, 1.9);
        let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), psi.x);
        let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), psi.y);
        let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), psi.z);
        assert_relative_eq!(
            rotation_from_euler_xyz(&psi),
            (rx * ry * rz).into_inner(),
            epsilon = 1e-15
        );
    }

    #[test]
    fn rate_map_inverse_matches_closed_form() {
        let psi = Vector3::new(0.4, 1.1, -2.0);
        let omega = Vector3::new(0.01, -0.02, 0.03);
        let rates = euler_xyz_rates(&psi, &omega).unwrap();
        assert_relative_eq!(rate_map_xyz(&psi) * rates, omega, epsilon = 1e-16);
    }

    #[test]
    fn rate_map_singular_at_beta_90_degrees_is_detected() {
        let psi = Vector3::new(0.2, std::f64::consts::FRAC_PI_2, 0.1);
        let err = euler_xyz_rates(&psi, &Vector3::new(0.0, 0.0, 1.0)).unwrap_err();
        assert!(matches!(err, FrameError::EulerSingular { .. }));
    }

    proptest! {
        #[test]
        fn euler_xyz_round_trip(a in angle(), b in -1.5..1.5f64, g in angle()) {
            let psi = Vector3::new(a, b, g);
            let back = euler_xyz_from_rotation(&rotation_from_euler_xyz(&psi));
            prop_assert!((back - psi).norm() < 1e-12);
        }

        #[test]
        fn euler_zyx_round_trip(z in angle(), y in -1.5..1.5f64, x in angle()) {
            let e = Vector3::new(z, y, x);
            let back = euler_zyx_from_rotation(&rotation_from_euler_zyx(&e));
            prop_assert!((back - e).norm() < 1e-12);
        }

        #[test]
        fn quaternion_round_trip(a in angle(), b in -1.5..1.5f64, g in angle()) {
            let r = rotation_from_euler_xyz(&Vector3::new(a, b, g));
            let q = quaternion_from_matrix(&r);
            prop_assert!((q.to_rotation_matrix().into_inner() - r).norm() < 1e-14);
        }

        #[test]
        fn exact_and_paper_prediction_agree_to_second_order(
            a in angle(), b in -1.2..1.2f64, g in angle(),
            wx in -1.0..1.0f64, wy in -1.0..1.0f64, wz in -1.0..1.0f64,
        ) {
            let pose = pose_from_parts(&Vector3::new(1.0, 2.0, 3.0), &rotation_from_euler_xyz(&Vector3::new(a, b, g)));
            let twist = Twist::new(Vector3::new(0.1, -0.2, 0.3), Vector3::new(wx, wy, wz));
            // Halving Δt must divide the discrepancy by ~4 (second order).
            let gap = |dt: f64| {
                let e = predict_pose_exact(&pose, &twist, dt);
                let p = predict_pose_paper(&pose, &twist, dt).unwrap();
                e.rotation.angle_to(&p.rotation) + (e.translation.vector - p.translation.vector).norm()
            };
            let (g1, g2) = (gap(1e-2), gap(5e-3));
            let bound = 10.0 * (1.0 + twist.angular.norm()).powi(2) * 1e-4 / (b.cos().powi(2));
            prop_assert!(g1 <= bound, "gap {g1} > {bound}");
            prop_assert!(g2 <= g1 / 3.0 + 1e-13, "not second order: {g1} then {g2}");
        }
    }
}
