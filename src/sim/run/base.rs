//! The arm's base: fixed (the arm's base frame A is the inertial frame W) or free-floating (A
//! moves with a base that reacts to the arm under zero total momentum; module doc of `run`).

use nalgebra::{SMatrix, SVector, Vector3, Vector6};

use crate::frames::{self, Pose};
use crate::kinematics::Arm;
use crate::kinematics::free_floating::{FreeFloatingJacobians, FreeFloatingModel};
use crate::planner::MovingBase;
use crate::sim::frame::BaseFrame;
use crate::sim::scenario::{PoseSpec, TwistSpec};

/// Where the arm's base frame A is at a tick, and what maps into it.
#[derive(Debug, Clone, Copy)]
pub(super) struct ArmFrame {
    /// ᵂT_A.
    pub pose_world_arm: Pose,
    pose_arm_world: Pose,
    /// A = W: every map is the identity (and exactly so, bit for bit).
    fixed: bool,
}

impl ArmFrame {
    /// A at ᵂT_A = `pose_world_arm`; `fixed` when the base does not move.
    pub fn new(pose_world_arm: Pose, fixed: bool) -> Self {
        Self {
            pose_world_arm,
            pose_arm_world: pose_world_arm.inverse(),
            fixed,
        }
    }

    /// A pose from W into A.
    pub fn pose_in_arm(&self, p: &Pose) -> Pose {
        if self.fixed {
            *p
        } else {
            self.pose_arm_world * p
        }
    }

    /// A twist's axes from W to A.
    pub fn twist_in_arm(&self, w: frames::Twist) -> frames::Twist {
        if self.fixed {
            w
        } else {
            let r = self.pose_arm_world.rotation;
            frames::Twist::new(r * w.linear, r * w.angular)
        }
    }

    /// A vector's axes from W to A.
    pub fn vector_in_arm(&self, v: &Vector3<f64>) -> Vector3<f64> {
        self.pose_arm_world.rotation * v
    }

    /// A point from A into W.
    pub fn point_in_world(&self, p: nalgebra::Point3<f64>) -> nalgebra::Point3<f64> {
        if self.fixed {
            p
        } else {
            self.pose_world_arm * p
        }
    }
}

/// What the planner and the base's own advance need of a free-floating base at a tick: the base
/// map (base twist per Θ̇, W axes), the lever o_A − r₀ (W), and the planner's view in A.
pub(super) type FloatingView<const N: usize> = (SMatrix<f64, 6, N>, Vector3<f64>, MovingBase<N>);

/// The state of a free-floating base.
#[derive(Debug, Clone)]
pub(super) struct FloatingBase<const N: usize> {
    pub model: FreeFloatingModel<N>,
    /// ᵂT_B: the base CoM frame in the inertial frame.
    pub pose_world_base: Pose,
    /// Velocity of the arm frame's origin and its angular velocity at the last tick (W axes),
    /// for the closing speeds of the next.
    pub arm_frame_velocity: (Vector3<f64>, Vector3<f64>),
}

impl<const N: usize> FloatingBase<N> {
    /// Step 2b of a tick: J_g and the base map at (ᵂT_B, Θ), the arm frame's motion per Θ̇ (in
    /// A); `None` at a configuration where the system inertia cannot be inverted.
    pub fn planner_view(
        &self,
        arm: &Arm<N>,
        q: &SVector<f64, N>,
        pose_world_arm: &Pose,
    ) -> Option<FloatingView<N>> {
        let jac = self.model.jacobians(arm, &self.pose_world_base, q).ok()?;
        let lever = pose_world_arm.translation.vector - self.pose_world_base.translation.vector;
        Some((
            jac.base_map,
            lever,
            moving_base(&jac, &self.pose_world_base, pose_world_arm),
        ))
    }

    /// The arm frame's velocity and angular velocity at the last tick, in A's axes.
    pub fn frame_velocity(&self, a: &ArmFrame) -> (Vector3<f64>, Vector3<f64>) {
        (
            a.vector_in_arm(&self.arm_frame_velocity.0),
            a.vector_in_arm(&self.arm_frame_velocity.1),
        )
    }

    /// The base by its twist t₀ = base_map·Θ̇ to t + Δt (exact exponential on the attitude); the
    /// Frame's entry for the base at t. Without a view (a singular tick) the base coasts still,
    /// and so it does when the step would leave it non-finite or farther than
    /// [`MAX_BASE_DISTANCE`] from the origin: with zero momentum the system's centre of mass does
    /// not move, so only a numerical failure (mass properties so degenerate that the system
    /// inertia is all but singular) takes it there, and every pose after it would be NaN.
    pub fn advance(
        &mut self,
        view: Option<&FloatingView<N>>,
        qdot: &SVector<f64, N>,
        dt: f64,
    ) -> BaseFrame {
        let (t0, lever): (Vector6<f64>, Vector3<f64>) = view
            .map_or((Vector6::zeros(), Vector3::zeros()), |(m, l, _)| {
                (m * qdot, *l)
            });
        let mut twist = frames::Twist::new(
            t0.fixed_rows::<3>(0).into_owned(),
            t0.fixed_rows::<3>(3).into_owned(),
        );
        let pose = self.pose_world_base;
        let next = frames::predict_pose_exact(&pose, &twist, dt);
        // A non-finite twist leaves the next pose non-finite: the one check covers both.
        if within_reach(&next) {
            self.pose_world_base = next;
        } else {
            twist = frames::Twist::default();
        }
        self.arm_frame_velocity = (twist.linear + twist.angular.cross(&lever), twist.angular);
        BaseFrame {
            pose: PoseSpec::from_pose(&pose),
            twist: TwistSpec::from_twist(&twist),
        }
    }
}

/// How far from the inertial origin a free-floating base may get, m: far beyond any arm's reach
/// (a hundred times the largest position a scenario may give) from where its centre of mass stays.
pub const MAX_BASE_DISTANCE: f64 = 1e6;

/// A pose that is finite and within [`MAX_BASE_DISTANCE`] of the origin (NaN compares false).
fn within_reach(p: &Pose) -> bool {
    p.translation
        .vector
        .iter()
        .all(|x| x.abs() <= MAX_BASE_DISTANCE)
        && p.rotation.coords.iter().all(|x| x.is_finite())
}

/// The planner's view of a free-floating base (module doc): J_g and the motion of the arm frame A
/// per unit Θ̇, both in A's axes, from the free-floating quantities (W axes) at ᵂT_B
/// (`pose_world_base`) and ᵂT_A (`pose_world_arm` = ᵂT_B·T_b_mount):
///
/// ```text
/// J = blockdiag(R_AW, R_AW)·J_g,   V = R_AW·(base_map_v + base_map_ω × (o_A − r₀)),   Ω = R_AW·base_map_ω
/// ```
pub fn moving_base<const N: usize>(
    jac: &FreeFloatingJacobians<N>,
    pose_world_base: &Pose,
    pose_world_arm: &Pose,
) -> MovingBase<N> {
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
    for c in 0..N {
        let v = jac.base_map.fixed_view::<3, 1>(0, c).into_owned();
        let w = jac.base_map.fixed_view::<3, 1>(3, c).into_owned();
        let jv = jac.j_g.fixed_view::<3, 1>(0, c).into_owned();
        let jw = jac.j_g.fixed_view::<3, 1>(3, c).into_owned();
        let put = |m: &mut nalgebra::SMatrix<f64, 6, N>, row: usize, x: Vector3<f64>| {
            m.fixed_view_mut::<3, 1>(row, c).copy_from(&(r * x));
        };
        put(&mut moving.jacobian, 0, jv);
        put(&mut moving.jacobian, 3, jw);
        put(&mut moving.frame_motion, 0, v + w.cross(&lever));
        put(&mut moving.frame_motion, 3, w);
    }
    moving
}

#[cfg(test)]
mod tests {
    use super::*;

    fn base() -> FloatingBase<7> {
        FloatingBase {
            model: FreeFloatingModel::paper_default(),
            pose_world_base: Pose::identity(),
            arm_frame_velocity: (Vector3::zeros(), Vector3::zeros()),
        }
    }

    /// A view whose base map is `scale` everywhere (no real model gives one this large).
    fn view(scale: f64) -> FloatingView<7> {
        let m = SMatrix::<f64, 6, 7>::repeat(scale);
        let moving = MovingBase {
            jacobian: SMatrix::zeros(),
            frame_motion: m,
        };
        (m, Vector3::new(0.0, 0.0, 1.5), moving)
    }

    #[test]
    fn the_base_moves_by_its_twist() {
        let mut b = base();
        let frame = b.advance(Some(&view(0.1)), &SVector::repeat(1.0), 0.5);
        assert_eq!(frame.pose.position, [0.0; 3], "the entry is the pose at t");
        assert!((frame.twist.linear[0] - 0.7).abs() < 1e-12);
        assert!((b.pose_world_base.translation.x - 0.35).abs() < 1e-12);
    }

    /// A twist that would carry the base out of reach (or to ∞ and NaN) is a numerical failure:
    /// the base holds where it is, and every entry stays finite.
    #[test]
    fn a_runaway_base_holds_and_stays_finite() {
        for scale in [1e300, f64::INFINITY, f64::NAN, MAX_BASE_DISTANCE] {
            let mut b = base();
            let frame = b.advance(Some(&view(scale)), &SVector::repeat(1.0), 0.5);
            assert_eq!(b.pose_world_base, Pose::identity(), "{scale}");
            assert_eq!(frame.twist.linear, [0.0; 3], "{scale}");
            assert_eq!(frame.twist.angular, [0.0; 3], "{scale}");
            assert_eq!(b.arm_frame_velocity, (Vector3::zeros(), Vector3::zeros()));
        }
    }
}
