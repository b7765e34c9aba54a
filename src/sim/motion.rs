//! Motion models of obstacles and targets: at rest, constant twist, piecewise-constant twist,
//! time-stamped waypoints.
//!
//! ```text
//! constant twist (exact):  p(t+Δt) = p + v·Δt,   R(t+Δt) = exp([ω]×Δt)·R
//! constant twist (paper):  p(t+Δt) = p + v·Δt,   ψ(t+Δt) = ψ + N(ψ)⁻¹·ω·Δt       [paper 26–28]
//! piecewise:               the same, the step split at segment starts
//! waypoints:               p linear, R slerp between the two waypoints around t (held outside)
//! ```
//!
//! Twist-driven bodies carry their pose as state and advance it by one Δt per tick (so a pose or a
//! twist can be replaced mid-run); waypoint bodies are evaluated in closed form at each time.

use nalgebra::{Isometry3, Translation3, Vector3};

use super::scenario::{MotionSpec, TwistSegment, Waypoint};
use crate::frames::{self, Pose, Prediction, Twist};

/// A motion model, built from a validated [`MotionSpec`].
#[derive(Debug, Clone, PartialEq)]
pub enum Motion {
    /// At rest.
    Static,
    /// A constant twist.
    Twist(Twist),
    /// Piecewise-constant twist: (start time s, twist), starts increasing, the first at 0.
    Piecewise(Vec<(f64, Twist)>),
    /// Time-stamped poses.
    Waypoints(Vec<(f64, Pose)>),
}

impl Motion {
    /// The model of a validated spec.
    pub fn from_spec(spec: &MotionSpec) -> Self {
        match spec {
            MotionSpec::Static => Motion::Static,
            MotionSpec::Twist { linear, angular } => {
                Motion::Twist(Twist::new(Vector3::from(*linear), Vector3::from(*angular)))
            }
            MotionSpec::Piecewise { segments } => Motion::Piecewise(
                segments
                    .iter()
                    .map(|s: &TwistSegment| {
                        (
                            s.start,
                            Twist::new(Vector3::from(s.linear), Vector3::from(s.angular)),
                        )
                    })
                    .collect(),
            ),
            MotionSpec::Waypoints { waypoints } => Motion::Waypoints(
                waypoints
                    .iter()
                    .map(|w: &Waypoint| (w.t, w.pose.to_pose()))
                    .collect(),
            ),
        }
    }

    /// The twist at time `t` (for waypoints, the segment's mean twist: Δp/Δt and log(R₁R₀ᵀ)/Δt).
    pub fn twist_at(&self, t: f64) -> Twist {
        match self {
            Motion::Static => Twist::default(),
            Motion::Twist(tw) => *tw,
            Motion::Piecewise(segs) => segs[segment_index(segs, t)].1,
            Motion::Waypoints(wps) => {
                if wps.len() < 2 || t < wps[0].0 || t >= wps[wps.len() - 1].0 {
                    return Twist::default();
                }
                let i = wps.partition_point(|w| w.0 <= t).saturating_sub(1);
                let (t0, p0) = &wps[i];
                let (t1, p1) = &wps[i + 1];
                let dt = t1 - t0;
                Twist::new(
                    (p1.translation.vector - p0.translation.vector) / dt,
                    frames::rotation_error(&p0.rotation, &p1.rotation) / dt,
                )
            }
        }
    }

    /// How long after `t` the twist of [`Motion::twist_at`] holds, s (∞ if for ever).
    pub fn twist_holds_for(&self, t: f64) -> f64 {
        let next = match self {
            Motion::Static | Motion::Twist(_) => None,
            Motion::Piecewise(segs) => segs.get(segment_index(segs, t) + 1).map(|s| s.0),
            Motion::Waypoints(wps) => wps.iter().map(|w| w.0).find(|&w| w > t),
        };
        next.map_or(f64::INFINITY, |n| n - t)
    }

    /// The pose at time `t` of a waypoint motion (`None` for the twist-driven kinds).
    pub fn waypoint_pose_at(&self, t: f64) -> Option<Pose> {
        let Motion::Waypoints(wps) = self else {
            return None;
        };
        let first = wps.first()?;
        if t <= first.0 {
            return Some(first.1);
        }
        let last = wps.last()?;
        if t >= last.0 {
            return Some(last.1);
        }
        let i = wps.partition_point(|w| w.0 <= t).saturating_sub(1);
        let (t0, p0) = &wps[i];
        let (t1, p1) = &wps[i + 1];
        let s = (t - t0) / (t1 - t0);
        let position = p0.translation.vector.lerp(&p1.translation.vector, s);
        let rotation = p0
            .rotation
            .try_slerp(&p1.rotation, s, 1e-12)
            .unwrap_or(p1.rotation);
        Some(Isometry3::from_parts(
            Translation3::from(position),
            rotation,
        ))
    }

    /// The pose at `t + dt` of a body at `pose` at time `t`, with the given prediction rule.
    /// Returns the pose and whether the paper's rule had to fall back to the exact one (β = ±90°).
    pub fn advance(&self, pose: &Pose, t: f64, dt: f64, prediction: Prediction) -> (Pose, bool) {
        match self {
            Motion::Static => (*pose, false),
            Motion::Twist(tw) => prediction.predict(pose, tw, dt),
            Motion::Piecewise(segs) => {
                let end = t + dt;
                let mut now = t;
                let mut p = *pose;
                let mut fell_back = false;
                let mut i = segment_index(segs, t);
                loop {
                    let until = segs.get(i + 1).map_or(end, |s| s.0.min(end));
                    if until > now {
                        let (next, fb) = prediction.predict(&p, &segs[i].1, until - now);
                        p = next;
                        fell_back |= fb;
                    }
                    now = until;
                    if now >= end {
                        break;
                    }
                    i += 1;
                }
                (p, fell_back)
            }
            Motion::Waypoints(_) => (self.waypoint_pose_at(t + dt).unwrap_or(*pose), false),
        }
    }
}

/// Index of the segment active at `t` (the last whose start ≤ t; the first before 0).
fn segment_index(segs: &[(f64, Twist)], t: f64) -> usize {
    segs.partition_point(|s| s.0 <= t).saturating_sub(1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use nalgebra::UnitQuaternion;

    fn pose(x: f64, y: f64, z: f64) -> Pose {
        Isometry3::from_parts(Translation3::new(x, y, z), UnitQuaternion::identity())
    }

    #[test]
    fn constant_twist_stepping_matches_the_closed_form() {
        let tw = Twist::new(
            Vector3::new(0.001, -0.035, 0.005),
            Vector3::new(0.3, -0.2, 0.1),
        );
        let m = Motion::Twist(tw);
        let mut p = pose(0.0, 4.1, 2.6);
        for k in 0..1000 {
            p = m.advance(&p, k as f64 * 0.01, 0.01, Prediction::Exact).0;
        }
        let closed = frames::predict_pose_exact(&pose(0.0, 4.1, 2.6), &tw, 10.0);
        assert_relative_eq!(
            p.translation.vector,
            closed.translation.vector,
            epsilon = 1e-10
        );
        assert!(p.rotation.angle_to(&closed.rotation) < 1e-10);
    }

    #[test]
    fn piecewise_splits_the_step_at_a_segment_start() {
        let v = Vector3::new(1.0, 0.0, 0.0);
        let m = Motion::Piecewise(vec![
            (0.0, Twist::new(v, Vector3::zeros())),
            (1.05, Twist::new(-v, Vector3::zeros())),
        ]);
        // From t = 1.0 to 1.1: +0.05 then −0.05.
        let (p, _) = m.advance(&pose(0.0, 0.0, 0.0), 1.0, 0.1, Prediction::Exact);
        assert_relative_eq!(p.translation.x, 0.0, epsilon = 1e-12);
        let (p, _) = m.advance(&pose(0.0, 0.0, 0.0), 2.0, 0.1, Prediction::Exact);
        assert_relative_eq!(p.translation.x, -0.1, epsilon = 1e-12);
        assert_eq!(m.twist_at(0.5).linear, v);
        assert_eq!(m.twist_at(1.05).linear, -v);
    }

    #[test]
    fn waypoints_interpolate_and_hold() {
        let r1 = UnitQuaternion::from_euler_angles(0.0, 0.0, 1.0);
        let m = Motion::Waypoints(vec![
            (1.0, pose(0.0, 0.0, 0.0)),
            (
                3.0,
                Isometry3::from_parts(Translation3::new(2.0, 0.0, 0.0), r1),
            ),
        ]);
        let mid = m.waypoint_pose_at(2.0).unwrap();
        assert_relative_eq!(mid.translation.x, 1.0, epsilon = 1e-12);
        assert_relative_eq!(mid.rotation.angle(), 0.5, epsilon = 1e-12);
        assert_eq!(m.waypoint_pose_at(0.0).unwrap().translation.x, 0.0);
        assert_eq!(m.waypoint_pose_at(9.0).unwrap().translation.x, 2.0);
        let tw = m.twist_at(2.0);
        assert_relative_eq!(tw.linear.x, 1.0, epsilon = 1e-12);
        assert_relative_eq!(tw.angular.z, 0.5, epsilon = 1e-12);
        assert_eq!(m.twist_at(5.0), Twist::default());
    }

    #[test]
    fn paper_prediction_falls_back_at_the_euler_singularity() {
        let r = frames::quaternion_from_matrix(&frames::rotation_from_euler_xyz(&Vector3::new(
            0.0,
            std::f64::consts::FRAC_PI_2,
            0.0,
        )));
        let p = Isometry3::from_parts(Translation3::new(0.0, 0.0, 0.0), r);
        let m = Motion::Twist(Twist::new(Vector3::zeros(), Vector3::new(0.0, 0.0, 1.0)));
        let (next, fell_back) = m.advance(&p, 0.0, 0.01, Prediction::Paper);
        assert!(fell_back);
        assert!(next.rotation.coords.iter().all(|x| x.is_finite()));
    }
}
