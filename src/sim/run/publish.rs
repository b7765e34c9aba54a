//! Step 5 of a tick: the Frame written from what the tick measured and decided (the Frame's
//! fields: `sim::frame`). Nothing here decides; every value is copied, mapped into the inertial
//! frame or named. Allocation-free once the Frame has its sizes.

use nalgebra::{Point3, SVector};

use super::base::ArmFrame;
use super::controller::{Alarm, Decision};
use super::finite_or;
use crate::frames::Pose;
use crate::planner::StepReport;
use crate::planner::guard::Approach;
use crate::planner::safety::{SafetyState, Threat};
use crate::sim::frame::{
    ActivePoint, EeError, Frame, JointLimitFrame, Label, ObstacleId, SafetyFrame, TrackingRecord,
};
use crate::sim::scenario::PoseSpec;
use crate::sim::task::TrackingError;
use crate::sim::world::World;

/// What a tick hands to its Frame.
pub(super) struct Tick<'a, const N: usize> {
    pub t: f64,
    pub step: u64,
    /// Θ_k.
    pub q: &'a SVector<f64, N>,
    pub report: &'a StepReport<N>,
    pub decision: &'a Decision<N>,
    pub world: &'a World,
    /// Key point and link segment names.
    pub key_points: &'a [Label],
    pub links: &'a [Label],
    /// The link anchors at Θ_k in A.
    pub anchors: &'a [Point3<f64>],
    pub arm_frame: &'a ArmFrame,
    /// The end-effector in A, and its error to the target.
    pub pose_base_ee: &'a Pose,
    pub error: &'a TrackingError,
    pub threats: &'a [Threat],
    pub approaches: &'a [Approach],
    pub tracking: TrackingRecord,
}

/// Writes the Frame of tick `k` into `f` (the base's entry is the base's own advance).
pub(super) fn publish<const N: usize>(f: &mut Frame, k: &Tick<'_, N>) {
    let (report, world, a, err) = (k.report, k.world, k.arm_frame, k.error);
    let (t, qdot) = (k.t, &k.decision.qdot);
    f.t = t;
    f.step = k.step;
    f.q.clear();
    f.q.extend_from_slice(k.q.as_slice());
    f.qdot.clear();
    f.qdot.extend_from_slice(qdot.as_slice());
    f.k = if report.k.is_finite() { report.k } else { 0.0 };
    f.sigma_min = finite_or(k.decision.sigma_min, 0.0);
    f.damping = finite_or(report.damping, 0.0);
    f.rate_scale = finite_or(report.rate_scale, 1.0);
    f.d_min = report.d_hat_min.map(|d| finite_or(d, f64::MAX));
    match (&mut f.active, report.active) {
        (Some(active), Some(a)) => {
            active.obstacle.assign(&world.obstacles[a.obstacle].id);
            active.key_point.assign(&k.key_points[a.point]);
        }
        (slot, a) => {
            *slot = a.map(|a| ActivePoint {
                obstacle: world.obstacles[a.obstacle].id.clone(),
                key_point: k.key_points[a.point].clone(),
            })
        }
    }
    let ids = || world.obstacles.iter().map(|o| &o.id);
    let set = |slot: &mut f64, v: f64| *slot = v;
    let d_hat = report.d_hat.iter().map(|d| finite_or(*d, f64::MAX));
    f.d_hat.refill(ids().zip(d_hat), set, |v| v);
    let labels = report.closest.iter().map(|c| &k.key_points[c.0]);
    f.d_hat_point
        .refill(ids().zip(labels), Label::assign, Label::clone);
    let poses = world.poses.iter().map(PoseSpec::from_pose);
    f.obstacles
        .refill(ids().zip(poses), |slot, v| *slot = v, |v| v);
    f.ee = PoseSpec::from_pose(&(a.pose_world_arm * k.pose_base_ee));
    f.target = PoseSpec::from_pose(&world.target_pose);
    f.ee_error = EeError {
        position: err.position.norm(),
        rotation: err.rotation.norm(),
    };
    // Drawing data: key points and anchors at Θ_k, in the inertial frame (the anchors were filled,
    // in the arm's base frame, before planning).
    let to_world = |p: Point3<f64>| a.point_in_world(p);
    f.key_points.clear();
    f.key_points.extend(report.key_points.iter().map(|p| {
        let w = to_world(Point3::from(*p));
        [w.x, w.y, w.z]
    }));
    f.link_points.clear();
    f.link_points.extend(k.anchors.iter().map(|p| {
        let w = to_world(*p);
        [w.x, w.y, w.z]
    }));
    let distances = world.clearances.iter().map(|c| c.distance);
    f.clearance.refill(ids().zip(distances), set, |v| v);
    let links = world.clearances.iter().map(|c| &k.links[c.segment]);
    f.clearance_link
        .refill(ids().zip(links), Label::assign, Label::clone);
    let (state, task_scale) = (k.decision.state, k.decision.task_scale);
    let limiting = k
        .decision
        .limiting
        .map(|i| (i, k.threats[i], &world.clearances[i]));
    f.safety = SafetyFrame::new(
        state,
        task_scale,
        limiting.map(|(i, threat, c)| {
            (
                world.obstacles[i].id.clone(),
                k.links[c.segment].clone(),
                threat.distance,
                finite_or(threat.closing_speed, 0.0),
            )
        }),
    );
    f.alarm = k.decision.alarm.is_some();
    f.alarm_reason = match k.decision.alarm {
        Some(Alarm::Contact(i)) => {
            let c = &world.clearances[i];
            Some(format!(
                "contact: {} touches {} ({:.3} m)",
                world.obstacles[i].id, k.links[c.segment], c.distance
            ))
        }
        Some(Alarm::Unavoidable(pair, escape)) => {
            let a = &k.approaches[pair];
            Some(unavoidable_reason(
                &world.obstacles[a.obstacle].id,
                &k.links[a.segment],
                a,
                &escape,
            ))
        }
        Some(Alarm::Stop(j)) => Some(format!(
            "joint {j} is held at its stop: the clearance gives way (a joint cannot pass its stop)"
        )),
        Some(Alarm::Supervisor) | None => None,
    };
    if let Some(reason) = &f.alarm_reason
        && state != SafetyState::Collision
        && f.safety.reason.is_none()
    {
        f.safety.reason = Some(reason.clone());
    }
    f.tracking = k.tracking;
    f.joint_limit = k.decision.joint_limit.map(|l| JointLimitFrame {
        joint: l.closest.joint,
        margin: finite_or(l.closest.margin, 0.0),
        held: l.held,
    });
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
