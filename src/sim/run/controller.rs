//! The controller: what a tick decides against the world it measured — how fast each obstacle
//! closes in, the supervisor's or the predictive guard's assessment, the planner's Θ̇ (with the
//! lookahead's self-motion and the guard's constraints), the acceleration bound, and the safety
//! state and alarm that follow. Its result is in core types; the Frame is written from it.

use nalgebra::{Point3, SVector, Vector3};

use super::finite_or;
use crate::frames::{self, Pose};
use crate::kinematics::{Arm, Posed};
use crate::planner::guard::{Approach, Escape, GuardSettings, RateBox};
use crate::planner::limits::{self, ClosestLimit};
use crate::planner::safety::{self, SafetySettings, SafetyState, Supervisor, Threat};
use crate::planner::{MovingBase, Planner, PlannerSettings, StepInput};
use crate::sim::clearance::{ObstacleClearance, approaches_obstacle};
use crate::sim::lookahead::{Ahead, Lookahead, LookaheadSettings};
use crate::sim::world::World;

/// The planner and the safety layer around it, with what they carry from tick to tick.
#[derive(Debug, Clone)]
pub(super) struct Controller<const N: usize> {
    pub settings: PlannerSettings<N>,
    pub planner: Planner<N>,
    pub safety: SafetySettings,
    pub supervisor: Supervisor,
    /// The predictive guard's settings (`None`: the supervisor, or neither).
    pub guard: Option<GuardSettings>,
    /// The self-motion chosen ahead of time (with the guard).
    pub lookahead: Lookahead,
    /// Θ̇ of the last tick (acceleration bound, closing speeds).
    pub qdot_prev: SVector<f64, N>,
    /// Per obstacle this tick: its clearance and closing speed.
    pub threats: Vec<Threat>,
    /// The pairs the guard constrains this tick.
    approaches: Vec<Approach>,
}

/// Why a tick raises the alarm.
#[derive(Debug, Clone, Copy)]
pub(super) enum Alarm {
    /// The supervisor's: d̂_min ≤ 0, a collision or a halt.
    Supervisor,
    /// Obstacle i touches a link.
    Contact(usize),
    /// Approach k cannot be avoided within the arm's limits.
    Unavoidable(usize, Escape),
    /// The guard cannot keep a clearance because joint j's stop holds it (the stop wins).
    Stop(usize),
}

/// The joint limits in a tick: the joint closest to its limit at Θ_k, and the joint whose stop
/// cut the planned rate (the first), if any.
#[derive(Debug, Clone, Copy)]
pub(super) struct LimitStatus {
    pub closest: ClosestLimit,
    pub held: Option<usize>,
}

/// What a tick decided.
#[derive(Debug, Clone, Copy)]
pub(super) struct Decision<const N: usize> {
    /// Θ̇, rad/s (finite: zero if the core ever gave otherwise).
    pub qdot: SVector<f64, N>,
    /// σ_min of the tool Jacobian.
    pub sigma_min: f64,
    pub state: SafetyState,
    /// The fraction of the task kept (the supervisor's scale, or what the guard left of it).
    pub task_scale: f64,
    /// The obstacle that limits the motion (the Frame's safety entry).
    pub limiting: Option<usize>,
    pub alarm: Option<Alarm>,
    /// `None` without position limits.
    pub joint_limit: Option<LimitStatus>,
}

impl<const N: usize> Controller<N> {
    /// A controller at rest (Θ̇ = 0).
    pub fn new(
        settings: PlannerSettings<N>,
        safety: SafetySettings,
        guard: Option<GuardSettings>,
        obstacles: usize,
    ) -> Self {
        Self {
            settings,
            planner: Planner::new(),
            safety,
            supervisor: Supervisor::new(),
            guard,
            lookahead: Lookahead::default(),
            qdot_prev: SVector::zeros(),
            threats: Vec::with_capacity(obstacles),
            approaches: Vec::new(),
        }
    }

    /// The pairs the guard constrained this tick.
    pub fn approaches(&self) -> &[Approach] {
        &self.approaches
    }

    /// Step 4 of a tick at `at` (Θ_k and its FK in A) against `world` as measured (step 3) with
    /// the links `(anchors, radii)` in A: ẋₑ the primary task, `moving` a free-floating base's
    /// view and `frame_motion` the arm frame's velocity (zero when fixed).
    #[allow(clippy::too_many_arguments)]
    pub fn decide(
        &mut self,
        at: &Posed<'_, N>,
        world: &World,
        (anchors, radii): (&[Point3<f64>], &[f64]),
        xdot_e: nalgebra::Vector6<f64>,
        moving: Option<&MovingBase<N>>,
        frame_motion: (&Vector3<f64>, &Vector3<f64>),
        lookahead: &LookaheadSettings,
        (t, dt): (f64, f64),
    ) -> Decision<N> {
        self.threats.clear();
        for (i, c) in world.clearances.iter().enumerate() {
            let closing_speed = closing_speed(
                at.arm(),
                at.frames(),
                anchors,
                c,
                &world.poses_arm[i],
                &world.twists_arm[i],
                &self.qdot_prev,
                frame_motion,
            );
            self.threats.push(Threat {
                distance: c.distance,
                closing_speed,
            });
        }
        let assessment = match self.guard {
            None => self.supervisor.assess(&self.threats, &self.safety, dt),
            Some(_) => safety::Assessment {
                task_scale: 1.0,
                limiting: closest_threat(&self.threats),
            },
        };

        let input = StepInput {
            task_scale: assessment.task_scale,
            moving,
            ..StepInput::new(&world.shapes, &world.poses_next_arm, xdot_e)
        };
        self.planner.step(at, &input, &self.settings);
        // The joint stops' rate intervals of this tick (module `planner::limits`).
        let stops = self
            .settings
            .joint_limits
            .map(|l| limits::stop_bounds(at.q(), &l, self.safety.max_joint_acceleration, dt));
        let rates = self.settings.joint_rate_limits;
        let guarded = self.guard.map(|g| {
            self.approaches.clear();
            for (i, o) in world.obstacles.iter().enumerate() {
                let twist = &world.twists_arm[i];
                let speed = twist.linear.norm() + twist.angular.norm() * o.reach;
                let reach = g.margin + g.horizon * (speed + ARM_SPEED_BOUND);
                if world.clearances[i].distance < reach {
                    approaches_obstacle(
                        i,
                        anchors,
                        radii,
                        &o.solids,
                        &world.poses_arm[i],
                        (twist, o.motion.twist_holds_for(t)),
                        reach,
                        &mut self.approaches,
                    );
                }
            }
            let rate_box = RateBox {
                previous: self.qdot_prev,
                limits: self.settings.joint_rate_limits,
                max_acceleration: self.safety.max_joint_acceleration,
                dt,
                stops,
            };
            let bias = self.lookahead.bias(
                t,
                at.arm(),
                (at.q(), &self.planner.report().jacobian),
                radii,
                self.settings.joint_rate_limits.as_ref(),
                || {
                    world
                        .obstacles
                        .iter()
                        .enumerate()
                        .map(|(i, o)| Ahead {
                            solids: &o.solids,
                            pose: world.poses_arm[i],
                            twist: world.twists_arm[i],
                            holds_for: o.motion.twist_holds_for(t),
                            clearance: world.clearances[i].distance,
                            reach: o.reach,
                        })
                        .collect()
                },
                lookahead,
            );
            let reference = self.planner.report().qdot_unlimited;
            let outcome = self
                .planner
                .guard(at, &self.approaches, &rate_box, &g, moving, &bias);
            (outcome, reference)
        });
        let sigma_min = self.planner.sigma_min();
        let report = self.planner.report();
        // The stops come first (module `planner::limits`): the guard held them in its box; the
        // plain step saturates the joints that would cross; after the acceleration bound they
        // clamp Θ̇ once more.
        let mut planned = report.qdot;
        let mut held = None;
        if let Some((lo, hi)) = &stops {
            let wanted = match &guarded {
                Some((_, reference)) => {
                    reference * crate::planner::rate_scale(reference, rates.as_ref())
                }
                None => report.qdot,
            };
            held = (0..N).find(|&j| wanted[j] < lo[j] || wanted[j] > hi[j]);
            if guarded.is_none() && held.is_some() {
                let (lo, hi) = rate_box_of(lo, hi, rates.as_ref());
                let damping = self.settings.singularity.max_damping;
                planned = limits::saturate(&report.qdot, &report.jacobian, (&lo, &hi), damping).0;
            }
        }
        let mut qdot = safety::limit_acceleration(
            &planned,
            &self.qdot_prev,
            self.safety.max_joint_acceleration,
            dt,
        );
        if !qdot.iter().all(|x| x.is_finite()) {
            qdot = SVector::zeros();
        }
        if let Some((lo, hi)) = &stops {
            let (stopped, cut) = limits::hard_stop(&qdot, (lo, hi));
            qdot = stopped;
            held = held.or(cut);
        }
        self.qdot_prev = qdot;
        let joint_limit = self.settings.joint_limits.and_then(|l| {
            l.closest(at.q())
                .map(|closest| LimitStatus { closest, held })
        });

        let min_clearance = world.clearances.iter().map(|c| c.distance).reduce(f64::min);
        let (state, task_scale, alarm) = match &guarded {
            None => {
                let state = safety::classify(assessment.task_scale, report.k, min_clearance);
                let d_min = report.d_hat_min.map(|d| finite_or(d, f64::MAX));
                let alarm = d_min.is_some_and(|d| d <= 0.0)
                    || matches!(state, SafetyState::Collision | SafetyState::Halted);
                (
                    state,
                    assessment.task_scale,
                    alarm.then_some(Alarm::Supervisor),
                )
            }
            Some((outcome, reference)) => {
                let scale = task_fraction(&report.jacobian, &qdot, reference);
                let state = if min_clearance.is_some_and(|d| d <= 0.0) {
                    SafetyState::Collision
                } else if outcome.task_yielded && scale < TASK_KEPT {
                    SafetyState::Decelerating
                } else if outcome.constrained || report.k > 0.0 {
                    SafetyState::Avoiding
                } else {
                    SafetyState::Ok
                };
                let contact = world.clearances.iter().position(|c| c.distance <= 0.0);
                // A stop that holds the arm while a clearance row is left unmet: the stop won.
                let stopped = held.filter(|_| outcome.violation > STOP_VIOLATION);
                let alarm = match (contact, outcome.unavoidable, stopped) {
                    (Some(i), _, _) => Some(Alarm::Contact(i)),
                    (None, Some((k, escape)), _) => Some(Alarm::Unavoidable(k, escape)),
                    (None, None, Some(j)) => Some(Alarm::Stop(j)),
                    (None, None, None) => None,
                };
                (state, scale, alarm)
            }
        };
        Decision {
            qdot,
            sigma_min,
            state,
            task_scale,
            limiting: assessment.limiting,
            alarm,
            joint_limit,
        }
    }
}

/// The stops' intervals intersected with the rate limits ±v.
fn rate_box_of<const N: usize>(
    lo: &SVector<f64, N>,
    hi: &SVector<f64, N>,
    rates: Option<&SVector<f64, N>>,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let v = |j: usize| rates.map_or(f64::INFINITY, |r| r[j]);
    (
        SVector::from_fn(|j, _| lo[j].max(-v(j))),
        SVector::from_fn(|j, _| hi[j].min(v(j))),
    )
}

/// A clearance row unmet by more than this (m/s) while a stop holds a joint raises the stop's
/// alarm.
const STOP_VIOLATION: f64 = 1e-6;

/// The task counts as kept (the state not `decelerating`) while this fraction of it is: what a
/// Frame's reason prints as 100 %.
const TASK_KEPT: f64 = 0.9995;

/// Link points move at most this fast for the guard's reach, m/s: a pair farther than
/// d_s + T·(obstacle speed + this) cannot close within the horizon.
const ARM_SPEED_BOUND: f64 = 1.0;

/// The closest threat (for the Frame's safety entry when the guard acts).
fn closest_threat(threats: &[Threat]) -> Option<usize> {
    let mut best = (f64::INFINITY, None);
    for (i, t) in threats.iter().enumerate() {
        if t.distance < best.0 {
            best = (t.distance, Some(i));
        }
    }
    best.1
}

/// How much of the planned task Θ̇ keeps: the component of J·Θ̇ along J·Θ̇_ref, in [0, 1].
fn task_fraction<const N: usize>(
    jacobian: &crate::kinematics::Jacobian<N>,
    qdot: &SVector<f64, N>,
    reference: &SVector<f64, N>,
) -> f64 {
    let planned = jacobian * reference;
    let norm2 = planned.norm_squared();
    if norm2.is_nan() || norm2 <= 1e-24 {
        return 1.0;
    }
    finite_or((jacobian * qdot).dot(&planned) / norm2, 1.0).clamp(0.0, 1.0)
}

/// −ḋ for one obstacle: the relative velocity of its closest point and the link's, along the
/// normal from link to obstacle (> 0 approaching). Without exact closest points (far obstacles),
/// the normal points from the closest point of the link axis to the obstacle's origin.
/// `frame_v`, `frame_w`: the arm frame's own motion (a free-floating base; zero when fixed).
#[allow(clippy::too_many_arguments)]
fn closing_speed<const N: usize>(
    arm: &Arm<N>,
    fk: &crate::kinematics::Frames<N>,
    anchors: &[Point3<f64>],
    c: &ObstacleClearance,
    pose_base_body: &Pose,
    twist: &frames::Twist,
    qdot: &SVector<f64, N>,
    (frame_v, frame_w): (&Vector3<f64>, &Vector3<f64>),
) -> f64 {
    let (a, b) = (anchors[c.segment], anchors[c.segment + 1]);
    let ab = b - a;
    let centre = Point3::from(pose_base_body.translation.vector);
    let (p_link, p_obstacle) = c.points.unwrap_or_else(|| {
        let len2 = ab.norm_squared();
        let s = if len2 > 0.0 {
            ((centre - a).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (a + ab * s, centre)
    });
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p_link - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut n = p_obstacle - p_link;
    if c.distance < 0.0 {
        n = -n; // penetrating: the closest points swap sides
    }
    let Some(n) = frames::unit(&n) else {
        return 0.0;
    };
    // Inertial velocity of the link point (A axes): the arm's own motion plus the base frame's.
    let v_link = arm.segment_point_jacobian(fk, c.segment, s) * qdot
        + frame_v
        + frame_w.cross(&p_link.coords);
    let v_obstacle = twist.linear + twist.angular.cross(&(p_obstacle - centre));
    -n.dot(&(v_obstacle - v_link))
}
