//! The primary task: the end-effector velocity the planner must realise. The paper does not say
//! how ẋₑ is formed; ours is a feed-forward of the target's twist plus a proportional correction:
//!
//! ```text
//! e_p = p_target − p_ee                    e_R = log(R_target·R_eeᵀ)   (rotation vector, base frame)
//! v   = v_target + K_p·e_p                 ω   = ω_target + K_R·e_R
//! v  ← v·min(1, v_max/|v|)                 ω  ← ω·min(1, ω_max/|ω|)
//! ẋₑ = [v; ω]
//! ```

use nalgebra::{Vector3, Vector6};

use super::scenario::TrackingSpec;
use crate::frames::{self, Pose, Twist};

/// The tracking error of one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrackingError {
    /// e_p, m (base frame).
    pub position: Vector3<f64>,
    /// e_R, rotation vector, rad (base frame).
    pub rotation: Vector3<f64>,
}

/// ẋₑ for the end-effector at `pose_base_ee` following `pose_base_target` moving with `twist_target`.
pub fn primary_task(
    pose_base_ee: &Pose,
    pose_base_target: &Pose,
    twist_target: &Twist,
    tracking: &TrackingSpec,
) -> (Vector6<f64>, TrackingError) {
    let position = pose_base_target.translation.vector - pose_base_ee.translation.vector;
    let rotation = frames::rotation_error(&pose_base_ee.rotation, &pose_base_target.rotation);
    let v = clamp_norm(
        twist_target.linear + position * tracking.position_gain,
        tracking.max_linear_speed,
    );
    let w = clamp_norm(
        twist_target.angular + rotation * tracking.rotation_gain,
        tracking.max_angular_speed,
    );
    (
        Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z),
        TrackingError { position, rotation },
    )
}

fn clamp_norm(v: Vector3<f64>, max: f64) -> Vector3<f64> {
    let n = v.norm();
    if n > max { v * (max / n) } else { v }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::{Isometry3, Translation3, UnitQuaternion};

    #[test]
    fn correction_points_at_the_target_and_is_limited() {
        let ee = Isometry3::identity();
        let target = Isometry3::from_parts(
            Translation3::new(10.0, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.0, 0.0, 0.2),
        );
        let spec = TrackingSpec {
            position_gain: 0.1,
            rotation_gain: 0.5,
            max_linear_speed: 0.5,
            max_angular_speed: 1.0,
        };
        let (x, e) = primary_task(&ee, &target, &Twist::default(), &spec);
        assert_relative_eq!(e.position.x, 10.0);
        assert_relative_eq!(e.rotation.z, 0.2, epsilon = 1e-12);
        assert_relative_eq!(x[0], 0.5, epsilon = 1e-12); // 1.0 m/s clamped to 0.5
        assert_relative_eq!(x[5], 0.1, epsilon = 1e-12);
    }

    #[test]
    fn on_target_the_task_is_the_feed_forward() {
        let p = Isometry3::from_parts(
            Translation3::new(1.0, 2.0, 3.0),
            UnitQuaternion::from_euler_angles(0.1, 0.2, 0.3),
        );
        let tw = Twist::new(
            Vector3::new(0.01, 0.0, -0.02),
            Vector3::new(0.0, 0.003, 0.0),
        );
        let (x, e) = primary_task(&p, &p, &tw, &TrackingSpec::default());
        assert!(e.position.norm() < 1e-15 && e.rotation.norm() < 1e-15);
        assert_relative_eq!(
            x,
            Vector6::new(0.01, 0.0, -0.02, 0.0, 0.003, 0.0),
            epsilon = 1e-15
        );
    }
}
