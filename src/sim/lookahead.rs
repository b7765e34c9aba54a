//! Self-motion lookahead: the null space chosen ahead of time. The predictive guard
//! (`planner::guard`) keeps the clearance predicted a few seconds ahead, which is enough to dodge
//! but not to escape a trap that takes the slow null space tens of seconds to leave (three
//! obstacles closing on one link from three sides: their pushes cancel in the null space, and by
//! the time a row is due the way out is closed).
//!
//! With a redundancy of one (N = 7, a 6-D task) the self-motion is one curve through Θ. Every
//! `period`, when some obstacle could come close within the `horizon`, the arm's future is rolled
//! out along it with the end-effector held, at σ = 0, +σ_max and −σ_max, against the obstacles
//! moving on with today's twists (for as long as they are known to hold, then standing):
//!
//! ```text
//! Θ(τ + Δτ) = Θ(τ) + σ·n̂(Θ(τ))·Δτ,   n̂ ∈ ker J(Θ), |n̂| = 1,   σ_max = 0.8·minⱼ vⱼ/|n̂ⱼ|
//! score(σ) = min over τ ≤ horizon and obstacles of the exact clearance
//! ```
//!
//! n̂ is carried along by projecting the last one, n̂ ← (I − Jᵀ(JJᵀ)⁻¹J)·n̂, so its sign is
//! continuous. When staying (σ = 0) would bring the clearance below `trigger`, the arm swivels
//! toward the better side (if it is better by `gain` at least) until staying is safe again: the
//! plan gets σ·n̂ added before the guard, which still holds every constraint and the limits.

use nalgebra::{Point3, SMatrix, SVector};

use super::clearance::{PlacedSolid, clearance_obstacle};
use crate::frames::{self, Pose, Twist};
use crate::kinematics::Arm;

/// Settings of the lookahead. Times in seconds, distances in metres.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LookaheadSettings {
    /// How far ahead the self-motion is rolled out (0: off).
    pub horizon: f64,
    /// Rollout step Δτ.
    pub step: f64,
    /// How often the choice is made again.
    pub period: f64,
    /// Staying is unsafe when its predicted clearance falls below this.
    pub trigger: f64,
    /// A side must beat staying by this much to be taken.
    pub gain: f64,
}

/// One obstacle as the rollout sees it (arm's base frame).
pub struct Ahead<'a> {
    /// Its solids.
    pub solids: &'a [PlacedSolid],
    /// Its pose now.
    pub pose: Pose,
    /// Its twist now.
    pub twist: Twist,
    /// How long the twist is known to hold, s.
    pub holds_for: f64,
    /// Its clearance now, m.
    pub clearance: f64,
    /// Radius of a ball about its origin holding its solids, m.
    pub reach: f64,
}

/// The lookahead's state across ticks.
#[derive(Debug, Clone, Default)]
pub struct Lookahead {
    /// n̂ at the last tick (zero before the first).
    direction: SVector<f64, 7>,
    /// The side taken: −1, 0 or +1.
    side: f64,
    /// When the choice is made again, s.
    next_choice: f64,
    /// Rollout scratch: link anchors.
    anchors: Vec<Point3<f64>>,
}

/// Upper bound on how fast a link point can move in the rollout, m/s (σ_max ≤ 0.8·v, links ≤ 3 m).
const ARM_SWEEP: f64 = 1.0;

impl Lookahead {
    /// The side taken (−1, 0, +1), for the Frame.
    pub fn side(&self) -> f64 {
        self.side
    }

    /// The null-space rate to add to this tick's plan at Θ = `q` (zero when staying is safe).
    #[allow(clippy::too_many_arguments)]
    pub fn bias<'a>(
        &mut self,
        t: f64,
        arm: &Arm<7>,
        q: &SVector<f64, 7>,
        radii: &[f64; 5],
        rate_limits: Option<&SVector<f64, 7>>,
        obstacles: impl FnOnce() -> Vec<Ahead<'a>>,
        settings: &LookaheadSettings,
    ) -> SVector<f64, 7> {
        if settings.horizon <= 0.0 {
            return SVector::zeros();
        }
        let Some(n) = null_direction(arm, q, &self.direction) else {
            return SVector::zeros();
        };
        self.direction = n;
        let speed = self_motion_speed(&n, rate_limits);
        if t >= self.next_choice {
            self.next_choice = t + settings.period;
            self.side = self.choose(arm, q, radii, rate_limits, &obstacles(), settings);
        }
        n * (self.side * speed)
    }

    fn choose(
        &mut self,
        arm: &Arm<7>,
        q: &SVector<f64, 7>,
        radii: &[f64; 5],
        rate_limits: Option<&SVector<f64, 7>>,
        obstacles: &[Ahead<'_>],
        settings: &LookaheadSettings,
    ) -> f64 {
        let near: Vec<&Ahead<'_>> = obstacles
            .iter()
            .filter(|o| {
                let speed = o.twist.linear.norm() + o.twist.angular.norm() * o.reach;
                o.clearance < settings.trigger + settings.horizon * (speed + ARM_SWEEP)
            })
            .collect();
        if near.is_empty() {
            return 0.0;
        }
        let stay = self.rollout(arm, q, radii, rate_limits, &near, 0.0, settings);
        if stay >= settings.trigger {
            return 0.0;
        }
        let mut best = (stay + settings.gain, 0.0);
        // The side already taken first, so that an exact tie keeps it.
        let sides = if self.side < 0.0 {
            [-1.0, 1.0]
        } else {
            [1.0, -1.0]
        };
        for side in sides {
            let score = self.rollout(arm, q, radii, rate_limits, &near, side, settings);
            if score > best.0 {
                best = (score, side);
            }
        }
        best.1
    }

    /// The least clearance along the self-motion at σ = side·σ_max from `q`.
    #[allow(clippy::too_many_arguments)]
    fn rollout(
        &mut self,
        arm: &Arm<7>,
        q: &SVector<f64, 7>,
        radii: &[f64; 5],
        rate_limits: Option<&SVector<f64, 7>>,
        obstacles: &[&Ahead<'_>],
        side: f64,
        settings: &LookaheadSettings,
    ) -> f64 {
        let mut q = *q;
        let mut n = self.direction;
        let mut least = f64::INFINITY;
        let steps = (settings.horizon / settings.step).ceil() as usize;
        for k in 0..=steps {
            let tau = k as f64 * settings.step;
            let frames = arm.frames(&q);
            self.anchors.clear();
            self.anchors.extend(
                (0..arm.anchors().len()).map(|a| Point3::from(arm.anchor_position(&frames, a))),
            );
            for o in obstacles {
                let moving = tau.min(o.holds_for);
                let pose = frames::predict_pose_exact(&o.pose, &o.twist, moving);
                let c = clearance_obstacle(&self.anchors, radii, o.solids, &pose, least, (0, 0));
                least = least.min(c.distance);
            }
            if least <= 0.0 || side == 0.0 && k > 0 && obstacles.iter().all(|o| is_still(o, tau)) {
                break;
            }
            if side != 0.0 {
                let Some(next) = null_direction(arm, &q, &n) else {
                    break;
                };
                n = next;
                q += n * (side * self_motion_speed(&n, rate_limits) * settings.step);
            }
        }
        least
    }
}

/// An obstacle that stands from `tau` on.
fn is_still(o: &Ahead<'_>, tau: f64) -> bool {
    tau >= o.holds_for || o.twist.linear.norm() + o.twist.angular.norm() == 0.0
}

/// σ_max: 0.8 of the largest self-motion speed within the rate limits (1 rad/s without limits).
fn self_motion_speed(n: &SVector<f64, 7>, rate_limits: Option<&SVector<f64, 7>>) -> f64 {
    let limit = rate_limits.map_or(1.0, |v| {
        v.iter()
            .zip(n.iter())
            .map(|(v, n)| v / n.abs().max(1e-12))
            .fold(f64::INFINITY, f64::min)
    });
    0.8 * limit
}

/// n̂ ∈ ker J(q), unit, on the side of `previous` (or of the joint axis most in the null space
/// when there is none yet); `None` at a singularity (JJᵀ not positive definite).
fn null_direction(
    arm: &Arm<7>,
    q: &SVector<f64, 7>,
    previous: &SVector<f64, 7>,
) -> Option<SVector<f64, 7>> {
    let j: SMatrix<f64, 6, 7> = arm.jacobian(&arm.frames(q));
    let chol = (j * j.transpose()).cholesky()?;
    let project = |v: &SVector<f64, 7>| v - j.transpose() * chol.solve(&(j * v));
    let n = if previous.norm_squared() > 0.0 {
        project(previous)
    } else {
        (0..7)
            .map(|i| {
                project(&SVector::<f64, 7>::from_fn(|r, _| {
                    f64::from(u8::from(r == i))
                }))
            })
            .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))?
    };
    let norm = n.norm();
    (norm > 1e-9).then(|| n / norm)
}
