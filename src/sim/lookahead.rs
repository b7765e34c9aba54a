//! Self-motion lookahead: the null space chosen ahead of time. The predictive guard
//! (`planner::guard`) keeps the clearance predicted a few seconds ahead, which is enough to dodge
//! but not to escape a trap that takes the slow null space tens of seconds to leave (three
//! obstacles closing on one link from three sides: their pushes cancel in the null space, and by
//! the time a row is due the way out is closed).
//!
//! With a redundancy of one (N = 7, a 6-D task) the self-motion is one curve through Θ; with more
//! (N > 7) the rollout follows the one through n̂, the last direction carried on, and with none
//! (N = 6) there is no self-motion and the lookahead stays out. Every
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
use crate::kinematics::{Arm, Frames};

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

/// The lookahead's state across ticks (serialised in a session snapshot).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Lookahead {
    /// n̂ at the last tick, one entry per joint (empty or zero before the first).
    direction: Vec<f64>,
    /// The side taken: −1, 0 or +1.
    side: f64,
    /// When the choice is made again, s.
    next_choice: f64,
    /// Rollout scratch: link anchors.
    #[serde(skip)]
    anchors: Vec<Point3<f64>>,
}

/// How far beyond the trigger an obstacle is still taken into a rollout, m: the links' sweep
/// along the self-motion is not bounded here (the guard holds every pair in any case).
const ARM_SWEEP: f64 = 1.0;

impl Lookahead {
    /// The side taken (−1, 0, +1), for the Frame.
    pub fn side(&self) -> f64 {
        self.side
    }

    /// The null-space rate to add to this tick's plan at Θ = `q` with J = `jacobian` (zero when
    /// staying is safe). `obstacles` is asked for only when the choice is due.
    #[allow(clippy::too_many_arguments)]
    pub fn bias<'a, const N: usize>(
        &mut self,
        t: f64,
        arm: &Arm<N>,
        (q, jacobian): (&SVector<f64, N>, &SMatrix<f64, 6, N>),
        radii: &[f64],
        rate_limits: Option<&SVector<f64, N>>,
        obstacles: impl FnOnce() -> Vec<Ahead<'a>>,
        settings: &LookaheadSettings,
    ) -> SVector<f64, N> {
        let due = t >= self.next_choice;
        if settings.horizon <= 0.0 || !due && self.side == 0.0 {
            return SVector::zeros();
        }
        let Some(n) = null_direction(*jacobian, &self.direction()) else {
            return SVector::zeros();
        };
        self.direction.clear();
        self.direction.extend_from_slice(n.as_slice());
        if due {
            self.next_choice = t + settings.period;
            self.side = self.choose(arm, q, radii, rate_limits, &obstacles(), settings);
        }
        n * (self.side * self_motion_speed(&n, rate_limits))
    }

    /// n̂ at the last tick (zero when none fits N).
    fn direction<const N: usize>(&self) -> SVector<f64, N> {
        if self.direction.len() == N {
            SVector::from_column_slice(&self.direction)
        } else {
            SVector::zeros()
        }
    }

    fn choose<const N: usize>(
        &mut self,
        arm: &Arm<N>,
        q: &SVector<f64, N>,
        radii: &[f64],
        rate_limits: Option<&SVector<f64, N>>,
        obstacles: &[Ahead<'_>],
        settings: &LookaheadSettings,
    ) -> f64 {
        // Staying, the arm is still: an obstacle farther than its own travel over the horizon
        // cannot come within the trigger. Moving, the arm sweeps too: `ARM_SWEEP` more.
        let near: Vec<&Ahead<'_>> = obstacles
            .iter()
            .filter(|o| o.clearance - settings.horizon * o.speed() < settings.trigger + ARM_SWEEP)
            .collect();
        if near.is_empty() {
            return 0.0;
        }
        let stay = self.rollout_still(arm, q, radii, &near, settings);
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

    /// The least clearance over the horizon with the arm held at `q`. An obstacle whose clearance
    /// now, less its travel since, is not below the least so far is skipped (exact: the clearance
    /// changes no faster than the obstacle's points move).
    fn rollout_still<const N: usize>(
        &mut self,
        arm: &Arm<N>,
        q: &SVector<f64, N>,
        radii: &[f64],
        obstacles: &[&Ahead<'_>],
        settings: &LookaheadSettings,
    ) -> f64 {
        self.place(arm, q);
        let mut least = f64::INFINITY;
        for k in 0..=steps(settings) {
            let tau = k as f64 * settings.step;
            for o in obstacles {
                let moving = tau.min(o.holds_for);
                if o.clearance - moving * o.speed() >= least.min(settings.trigger) {
                    continue;
                }
                least = least.min(self.clearance(radii, o, moving, least));
            }
            if least <= 0.0 {
                break;
            }
        }
        least
    }

    /// The least clearance along the self-motion at σ = side·σ_max from `q`.
    #[allow(clippy::too_many_arguments)]
    fn rollout<const N: usize>(
        &mut self,
        arm: &Arm<N>,
        q: &SVector<f64, N>,
        radii: &[f64],
        rate_limits: Option<&SVector<f64, N>>,
        obstacles: &[&Ahead<'_>],
        side: f64,
        settings: &LookaheadSettings,
    ) -> f64 {
        let mut q = *q;
        let mut n = self.direction();
        let mut least = f64::INFINITY;
        for k in 0..=steps(settings) {
            let tau = k as f64 * settings.step;
            let frames = self.place(arm, &q);
            for o in obstacles {
                least = least.min(self.clearance(radii, o, tau.min(o.holds_for), least));
            }
            let Some(next) = null_direction(arm.jacobian(&frames), &n) else {
                break;
            };
            if least <= 0.0 {
                break;
            }
            n = next;
            q += n * (side * self_motion_speed(&n, rate_limits) * settings.step);
        }
        least
    }

    /// The link anchors at `q` into the scratch; the frames.
    fn place<const N: usize>(&mut self, arm: &Arm<N>, q: &SVector<f64, N>) -> Frames<N> {
        let frames = arm.frames(q);
        self.anchors.clear();
        self.anchors.extend(
            (0..arm.anchors().len()).map(|a| Point3::from(arm.anchor_position(&frames, a))),
        );
        frames
    }

    /// The clearance of `o`, `moving` seconds on, to the placed links (exact below `range`).
    fn clearance(&self, radii: &[f64], o: &Ahead<'_>, moving: f64, range: f64) -> f64 {
        let pose = frames::predict_pose_exact(&o.pose, &o.twist, moving);
        clearance_obstacle(&self.anchors, radii, o.solids, &pose, range, (0, 0)).distance
    }
}

impl Ahead<'_> {
    /// A bound on how fast any of its points moves, m/s.
    fn speed(&self) -> f64 {
        self.twist.linear.norm() + self.twist.angular.norm() * self.reach
    }
}

fn steps(settings: &LookaheadSettings) -> usize {
    (settings.horizon / settings.step).ceil() as usize
}

/// σ_max: 0.8 of the largest self-motion speed within the rate limits (1 rad/s without limits).
fn self_motion_speed<const N: usize>(
    n: &SVector<f64, N>,
    rate_limits: Option<&SVector<f64, N>>,
) -> f64 {
    let limit = rate_limits.map_or(1.0, |v| {
        v.iter()
            .zip(n.iter())
            .map(|(v, n)| v / n.abs().max(1e-12))
            .fold(f64::INFINITY, f64::min)
    });
    0.8 * limit
}

/// n̂ ∈ ker J, unit, on the side of `previous` (or of the joint axis most in the null space when
/// there is none yet); `None` at a singularity (JJᵀ not positive definite).
fn null_direction<const N: usize>(
    j: SMatrix<f64, 6, N>,
    previous: &SVector<f64, N>,
) -> Option<SVector<f64, N>> {
    let chol = (j * j.transpose()).cholesky()?;
    let project = |v: &SVector<f64, N>| v - j.transpose() * chol.solve(&(j * v));
    let n = if previous.norm_squared() > 0.0 {
        project(previous)
    } else {
        (0..N)
            .map(|i| {
                project(&SVector::<f64, N>::from_fn(|r, _| {
                    f64::from(u8::from(r == i))
                }))
            })
            .max_by(|a, b| a.norm_squared().total_cmp(&b.norm_squared()))?
    };
    let norm = n.norm();
    (norm > 1e-9).then(|| n / norm)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// n̂ is a unit vector of ker J, and carried along a path it keeps its side.
    #[test]
    fn the_null_direction_is_unit_in_the_kernel_and_continuous() {
        let arm = Arm::paper();
        let mut q = SVector::<f64, 7>::from([0.0, 1.15, 0.0, -1.47, 0.0, -0.87, 1.57]);
        let mut previous = SVector::zeros();
        for k in 0..200 {
            let j = arm.jacobian(&arm.frames(&q));
            let n = null_direction(j, &previous).expect("regular here");
            assert!((n.norm() - 1.0).abs() < 1e-12, "tick {k}");
            assert!(
                (j * n).norm() < 1e-12,
                "tick {k}: |J n̂| = {}",
                (j * n).norm()
            );
            if k > 0 {
                assert!(n.dot(&previous) > 0.99, "tick {k}: the side flipped");
            }
            previous = n;
            q += n * 0.01;
        }
    }

    /// σ_max keeps every joint within 80 % of its limit.
    #[test]
    fn the_self_motion_speed_respects_every_rate_limit() {
        let n = SVector::<f64, 7>::from([0.5, -0.5, 0.1, 0.0, 0.7, -0.1, 0.0]).normalize();
        let limits = SVector::<f64, 7>::from([0.1, 0.2, 0.1, 0.1, 0.05, 0.1, 0.1]);
        let rates = n * self_motion_speed(&n, Some(&limits));
        let worst = (0..7)
            .map(|j| rates[j].abs() / limits[j])
            .fold(0.0, f64::max);
        assert!((worst - 0.8).abs() < 1e-12, "{worst}");
    }
}
