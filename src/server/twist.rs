//! The twist of an obstacle estimated from two pose updates, for a pose-only PATCH: v = Δp/Δt,
//! ω = log(R_new·R_oldᵀ)/Δt. Pure; [`Core::resolve`](super::replay::Core::resolve) checks the
//! result against the speed limit and stores it resolved in the input log.

use crate::frames::{Pose, Twist};

/// The constant twist that carries `p0` at `t0` to `p1` at `t1` (s, session time); `None` when
/// `t1 − t0 ≤ 0` (the twist is then kept as it was).
pub fn estimate(t0: f64, p0: &Pose, t1: f64, p1: &Pose) -> Option<Twist> {
    let dt = t1 - t0;
    if dt <= 0.0 || dt.is_nan() {
        return None;
    }
    let v = (p1.translation.vector - p0.translation.vector) / dt;
    let w = (p1.rotation * p0.rotation.inverse()).scaled_axis() / dt;
    Some(Twist::new(v, w))
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion, Vector3};

    fn pose(x: f64, yaw: f64) -> Pose {
        Pose::from_parts(
            Translation3::new(x, 0.0, 0.0),
            UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw),
        )
    }

    #[test]
    fn velocity_is_displacement_over_time() {
        let tw = estimate(1.0, &pose(0.0, 0.0), 3.0, &pose(1.0, 0.5)).unwrap();
        assert!((tw.linear - Vector3::new(0.5, 0.0, 0.0)).norm() < 1e-12);
        assert!((tw.angular - Vector3::new(0.0, 0.0, 0.25)).norm() < 1e-12);
    }

    #[test]
    fn no_estimate_without_elapsed_time() {
        assert!(estimate(2.0, &pose(0.0, 0.0), 2.0, &pose(1.0, 0.0)).is_none());
        assert!(estimate(2.0, &pose(0.0, 0.0), 1.0, &pose(1.0, 0.0)).is_none());
    }
}
