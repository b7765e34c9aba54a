//! The predictive guard: the default avoidance beyond the paper. It keeps the clearance predicted
//! over a horizon above a margin, moving in the null space first, letting the task give way only
//! when the null space cannot, and says at once when no motion within the arm's limits can avoid
//! a contact.
//!
//! For every (obstacle, link segment) pair near the arm ([`Approach`]): exact clearance d, unit
//! normal n from the link's closest point p to the obstacle's, v_o the obstacle's velocity at its
//! closest point, J_p the 3×N Jacobian of p (with a moving base's term, `planner` module doc):
//!
//! ```text
//! ḋ = nᵀv_o − nᵀJ_p·Θ̇                                  (the gap's rate)
//! d + T·ḋ ≥ d_s   ⇔   gᵀΘ̇ ≥ h,   g = −J_pᵀn,   h = −nᵀv_o − (d − d_s)/T     (velocity damper)
//! ```
//!
//! i.e. the clearance predicted T ahead with today's velocities stays above the margin d_s: a pair
//! is constrained only once it could close the gap within the horizon, and the faster it closes the
//! earlier (Faverjon & Tournassoud 1987; Kanehiro et al. 2008). Every joint rate stays in the box
//! of the rate limits and of what the acceleration bound allows from the last rate:
//! lo = max(−v, Θ̇ₖ₋₁ − a·Δt), hi = min(v, Θ̇ₖ₋₁ + a·Δt), intersected with the joint stops'
//! intervals when the arm has position limits (module `limits`: hard, like the rest of the box, so
//! that where a stop and a clearance cannot both hold the clearance row yields). Θ̇_ref is the planner's step (the task
//! J⁺ẋₑ plus the null-space drive), brought into the box first as the plain step does (scaled
//! into the rate limits, its change scaled to the acceleration bound), so that the stages move
//! it only for the rows. Then, lexicographically:
//!
//! ```text
//! 1. null space:  Θ̇ = Θ̇_ref + δ,  δ ∈ ker J,   min |δ|²                 s.t. every row    (task exact)
//! 2. if 1 is infeasible:  min |J(Θ̇ − Θ̇_ref)|² + ε|Θ̇ − Θ̇_ref|² + ρ|s|²   s.t. gᵢᵀΘ̇ + sᵢ ≥ hᵢ, box
//! ```
//!
//! Stage 2 lets the task give way by as little as its metric allows (ε = 10⁻³: a joint rate in the
//! null space costs a thousandth of the same rate in task space); the slack s (penalty ρ = 10⁶)
//! keeps it feasible when even the whole joint space cannot hold a row, which then gives way
//! least. Both are solved by Hildreth's dual coordinate ascent (exact for these small strictly
//! convex QPs; `hildreth`): stage 1 in joint space with the rows projected by I − J⁺J, stage 2 in
//! the coordinates w = Lᵀ(Θ̇ − Θ̇_ref) of Q = JᵀJ + εI = L·Lᵀ. The result is clamped into the box.
//!
//! **Escape.** A pair is unavoidable when, even if every joint turns toward the rate that opens the
//! gap fastest (θ̇ⱼ → sign(gⱼ)·vⱼ at the acceleration bound, ignoring the task), the gap predicted
//! with the obstacle's closing speed reaches zero:
//!
//! ```text
//! e(t) = Σⱼ gⱼ·θ̇ⱼ(t) (non-decreasing),   d(t) = d − c·t + ∫₀ᵗ e,  c = −nᵀv_o   (convex in t)
//! ```
//!
//! Its minimiser t* is the arm's time to escape (the gap stops closing); the pair is announced
//! when d(t) ≤ 0 for some t within the alarm horizon and the time the obstacle keeps its
//! velocity, with the time to contact.

use nalgebra::{SMatrix, SVector, Vector3};

/// Settings of the guard. Distances in metres, times in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GuardSettings {
    /// T: the horizon over which the clearance is predicted. Default 2 s.
    pub horizon: f64,
    /// d_s: the clearance kept, m. Default 0.05.
    pub margin: f64,
    /// How far ahead an unavoidable contact is announced. Default 10 s.
    pub alarm_horizon: f64,
}

impl GuardSettings {
    /// The defaults, as a constant.
    pub const DEFAULT: GuardSettings = GuardSettings {
        horizon: 2.0,
        // One `stop_distance` for both safety modes (the scenario's `planner.safety`).
        margin: super::safety::SafetySettings::DEFAULT.stop_distance,
        alarm_horizon: 10.0,
    };
}

impl Default for GuardSettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

/// One (obstacle, link segment) pair near the arm, in the arm's base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Approach {
    /// Obstacle index.
    pub obstacle: usize,
    /// Link segment (anchors `segment`, `segment + 1`).
    pub segment: usize,
    /// Position of the link's closest point along the segment, 0..=1.
    pub s: f64,
    /// The link's closest point (on the segment's axis), m.
    pub point: Vector3<f64>,
    /// Unit normal from the link to the obstacle.
    pub normal: Vector3<f64>,
    /// Exact clearance, m (≤ 0 is contact).
    pub distance: f64,
    /// Velocity of the obstacle's closest point, m/s.
    pub obstacle_velocity: Vector3<f64>,
    /// How long the obstacle keeps that velocity by its motion model, s (∞: for ever); the
    /// escape looks no further.
    pub velocity_holds_for: f64,
}

/// The joint-rate box of one tick: rate limits and the acceleration bound from the last rate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RateBox<const N: usize> {
    /// Θ̇ of the last tick, rad/s.
    pub previous: SVector<f64, N>,
    /// |θ̇ᵢ| limits, rad/s (`None`: unbounded).
    pub limits: Option<SVector<f64, N>>,
    /// a_max, rad/s² (`None`: unbounded).
    pub max_acceleration: Option<f64>,
    /// Δt, s.
    pub dt: f64,
    /// The joint stops' rate intervals of this tick (lo ≤ 0 ≤ hi, [`super::limits::stop_bounds`]);
    /// `None` without position limits.
    pub stops: Option<(SVector<f64, N>, SVector<f64, N>)>,
}

impl<const N: usize> RateBox<N> {
    /// (lo, hi) per joint; never empty (the last rate is clamped into the limits first). With
    /// stops, their interval is intersected in; where the last rate is too fast to brake into it
    /// (lo > hi), the stop wins over the acceleration bound: the joint's rate is the stop's bound.
    pub fn bounds(&self) -> (SVector<f64, N>, SVector<f64, N>) {
        let mut lo = SVector::<f64, N>::from_element(f64::NEG_INFINITY);
        let mut hi = SVector::<f64, N>::from_element(f64::INFINITY);
        for j in 0..N {
            let v = self.limits.map_or(f64::INFINITY, |l| l[j]);
            let p = self.previous[j].clamp(-v, v);
            let step = self.max_acceleration.map_or(f64::INFINITY, |a| a * self.dt);
            lo[j] = (-v).max(p - step);
            hi[j] = v.min(p + step);
            if let Some((stop_lo, stop_hi)) = &self.stops {
                if hi[j] < stop_lo[j] {
                    (lo[j], hi[j]) = (stop_lo[j], stop_lo[j]);
                } else if lo[j] > stop_hi[j] {
                    (lo[j], hi[j]) = (stop_hi[j], stop_hi[j]);
                } else {
                    lo[j] = lo[j].max(stop_lo[j]);
                    hi[j] = hi[j].min(stop_hi[j]);
                }
            }
        }
        (lo, hi)
    }

    /// `reference` brought into the box the way the plain step does it, keeping directions: scaled
    /// into the rate limits, then its change from the last rate (clamped into the limits) scaled
    /// to the acceleration bound. In the box by convexity.
    pub fn uniform(&self, reference: &SVector<f64, N>) -> SVector<f64, N> {
        let limited = reference * super::rate_scale(reference, self.limits.as_ref());
        super::safety::limit_acceleration(&limited, &self.start(), self.max_acceleration, self.dt)
    }

    /// The last rate clamped into the rate limits: where every motion of this tick starts.
    pub fn start(&self) -> SVector<f64, N> {
        SVector::<f64, N>::from_fn(|j, _| {
            let v = self.limits.map_or(f64::INFINITY, |l| l[j]);
            self.previous[j].clamp(-v, v)
        })
    }
}

/// How a pair could escape (module doc, **Escape**).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Escape {
    /// t*: the time the arm needs before the gap stops closing, s (∞ if it never does).
    pub time_to_escape: f64,
    /// When the gap closes despite the best escape, s; `None` if it does not within the horizon.
    pub time_to_contact: Option<f64>,
}

/// What the guard did in one tick.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct GuardReport {
    /// Some clearance row was binding (the guard changed Θ̇_ref for it).
    pub constrained: bool,
    /// The task had to give way (stage 2).
    pub task_yielded: bool,
    /// The largest row violation left, m/s (0: every clearance row held).
    pub violation: f64,
    /// The pair announced as unavoidable (index into the approaches) and its escape, the soonest
    /// contact first.
    pub unavoidable: Option<(usize, Escape)>,
}

/// A row mᵀw ≥ b of a QP in Hildreth's form, with its softness 1/ρ (0 = hard).
#[derive(Debug, Clone, Copy)]
struct Row<const N: usize> {
    m: SVector<f64, N>,
    b: f64,
    soft: f64,
}

/// The guard's reusable buffers.
#[derive(Debug, Clone, Default)]
pub struct Guard<const N: usize> {
    rows: Vec<Row<N>>,
    /// Each stage's multipliers, kept for the next tick's warm start while its pairs are the
    /// same (`keys`).
    multipliers: [Vec<f64>; 2],
    keys: [Vec<(usize, usize)>; 2],
    /// (g, h) of every approach, in order, then the crossing rows.
    constraints: Vec<(SVector<f64, N>, f64)>,
    pairs: Vec<(usize, usize)>,
    last_stage: usize,
}

/// Each stage's multipliers and the pairs they belong to ([`Guard::warm_start`]).
pub(crate) type GuardWarmStart = ([Vec<f64>; 2], [Vec<(usize, usize)>; 2]);

/// ε of stage 2's metric (module doc).
const NULL_WEIGHT: f64 = 1e-3;
/// 1/ρ of the soft rows.
const SOFTNESS: f64 = 1e-6;
/// Row violations below this are met, m/s or rad/s.
const TOLERANCE: f64 = 1e-9;
/// Sweeps of Hildreth's method at the most.
const SWEEPS: usize = 400;

/// min ½|w|² s.t. mᵢᵀw + softᵢ·λᵢ ≥ bᵢ by dual coordinate ascent (Hildreth 1957): w = Σ λᵢ·mᵢ,
/// each λᵢ ≥ 0 maximised in turn until no multiplier moves; returns w and whether it converged.
///
/// `lambda` starts from the values it holds when it has one per row (the last tick's, for the
/// same rows: a warm start, since the active rows change little from tick to tick), else from 0.
fn hildreth<const N: usize>(rows: &[Row<N>], lambda: &mut Vec<f64>) -> (SVector<f64, N>, bool) {
    if lambda.len() != rows.len() {
        lambda.clear();
        lambda.resize(rows.len(), 0.0);
    }
    let mut w = SVector::<f64, N>::zeros();
    for (row, l) in rows.iter().zip(lambda.iter()) {
        w += row.m * *l;
    }
    for _ in 0..SWEEPS {
        let mut moved: f64 = 0.0;
        for (row, l) in rows.iter().zip(lambda.iter_mut()) {
            let norm2 = row.m.norm_squared() + row.soft;
            if norm2 <= 0.0 {
                continue;
            }
            let residual = row.b - row.m.dot(&w) - row.soft * *l;
            let next = (*l + residual / norm2).max(0.0);
            let change = next - *l;
            if change != 0.0 {
                w += row.m * change;
                *l = next;
                moved = moved.max(change.abs() * norm2.sqrt());
            }
        }
        if moved <= TOLERANCE * 1e-3 {
            return (w, true);
        }
    }
    (w, false)
}

impl<const N: usize> Guard<N> {
    /// Θ̇ from `reference` (module doc). `project(v)` is (I − J⁺J)·v with the planner's J⁺;
    /// `point_jacobian_t(a, u)` is J_pᵀ·u at approach `a`'s link point (with a moving base's term).
    #[allow(clippy::too_many_arguments)]
    pub fn solve(
        &mut self,
        reference: &SVector<f64, N>,
        jacobian: &SMatrix<f64, 6, N>,
        approaches: &[Approach],
        mut point_jacobian_t: impl FnMut(&Approach, &Vector3<f64>) -> SVector<f64, N>,
        project: impl Fn(&SVector<f64, N>) -> SVector<f64, N>,
        rate_box: &RateBox<N>,
        settings: &GuardSettings,
    ) -> (SVector<f64, N>, GuardReport) {
        let mut report = GuardReport::default();
        let (lo, hi) = rate_box.bounds();
        // Into the box first, as the plain step does: the stages then move Θ̇ only for the rows
        // (projecting an out-of-box plan in the task metric turns joints against it tick after
        // tick while the task catches up: a sawtooth).
        let reference = &rate_box.uniform(reference);
        let horizon = settings.horizon.max(1e-6);
        self.constraints.clear();
        for a in approaches {
            let g = -point_jacobian_t(a, &a.normal);
            let h = -a.normal.dot(&a.obstacle_velocity) - (a.distance - settings.margin) / horizon;
            // A point no joint moves (on the base, or on the first joints' axes): no rate can
            // serve its row, so it must not make the task give way for the others; the escape
            // check still announces it.
            let h = if g.iter().all(|x| *x == 0.0) {
                h.min(0.0)
            } else {
                h
            };
            self.constraints.push((g, h));
        }
        report.unavoidable = self.unavoidable(approaches, rate_box, settings);
        self.pairs.clear();
        self.pairs
            .extend(approaches.iter().map(|a| (a.obstacle, a.segment)));
        // Pairs closing on one link from opposite sides: the way out is across the plane of their
        // normals, which no row sees to first order. A row asks for it (module doc).
        for (u, speed, a) in self.crossings(approaches, settings) {
            let mut g = point_jacobian_t(a, &u);
            let along = g.dot(&rate_box.previous);
            if along < 0.0 || along == 0.0 && g.dot(reference) < 0.0 {
                g = -g; // keep going the way the link already moves
            }
            self.constraints.push((g, speed));
        }

        let violation = |x: &SVector<f64, N>, constraints: &[(SVector<f64, N>, f64)]| {
            let rows = constraints.iter().map(|(g, h)| h - g.dot(x));
            let bounds = (0..N).map(|j| (lo[j] - x[j]).max(x[j] - hi[j]));
            rows.chain(bounds).fold(0.0, f64::max)
        };
        if violation(reference, &self.constraints) <= TOLERANCE {
            return (*reference, report);
        }

        // 1. In the null space.
        self.rows.clear();
        for (g, h) in &self.constraints {
            self.rows.push(Row {
                m: project(g),
                b: h - g.dot(reference),
                soft: 0.0,
            });
        }
        for j in 0..N {
            let e = project(&SVector::<f64, N>::from_fn(|i, _| {
                f64::from(u8::from(i == j))
            }));
            self.push_bounds(e, lo[j] - reference[j], reference[j] - hi[j]);
        }
        let (delta, converged) = self.solve_stage(0);
        let candidate = reference + delta;
        report.constrained = self.binding(approaches.len());
        if converged && violation(&candidate, &self.constraints) <= TOLERANCE {
            return (clamp(&candidate, &lo, &hi), report);
        }

        // 2. The task gives way: w = Lᵀ(Θ̇ − Θ̇_ref), Q = JᵀJ + εI = L·Lᵀ.
        let q = jacobian.tr_mul(jacobian) + SMatrix::<f64, N, N>::identity() * NULL_WEIGHT;
        let Some(chol) = q.cholesky() else {
            return (clamp(reference, &lo, &hi), report);
        };
        let l = chol.l();
        let to_w = |v: &SVector<f64, N>| l.solve_lower_triangular(v).unwrap_or(*v);
        self.rows.clear();
        for (g, h) in &self.constraints {
            self.rows.push(Row {
                m: to_w(g),
                b: h - g.dot(reference),
                soft: SOFTNESS,
            });
        }
        for j in 0..N {
            let e = to_w(&SVector::<f64, N>::from_fn(|i, _| {
                f64::from(u8::from(i == j))
            }));
            self.push_bounds(e, lo[j] - reference[j], reference[j] - hi[j]);
        }
        let (w, _) = self.solve_stage(1);
        let step = l.transpose().solve_upper_triangular(&w).unwrap_or(w);
        let qdot = clamp(&(reference + step), &lo, &hi);
        report.constrained = self.binding(approaches.len());
        report.task_yielded = (jacobian * step).norm() > TOLERANCE;
        report.violation = self
            .constraints
            .iter()
            .map(|(g, h)| h - g.dot(&qdot))
            .fold(0.0, f64::max);
        (qdot, report)
    }

    /// For every link segment closed in on by two or more pairs from opposite sides (normals
    /// that span a plane and nearly cancel), each due within twice the horizon: the unit u across
    /// that plane, signed away from the obstacles, the fastest of their closing speeds, and an
    /// approach whose link point it moves.
    fn crossings<'a>(
        &self,
        approaches: &'a [Approach],
        settings: &GuardSettings,
    ) -> Vec<(Vector3<f64>, f64, &'a Approach)> {
        let closing = |a: &Approach| -a.normal.dot(&a.obstacle_velocity);
        let due = |a: &Approach| {
            closing(a) > 0.0 && a.distance - settings.margin < 2.0 * settings.horizon * closing(a)
        };
        let mut out = Vec::new();
        let mut segments: Vec<usize> = approaches
            .iter()
            .filter(|a| due(a))
            .map(|a| a.segment)
            .collect();
        segments.sort_unstable();
        segments.dedup();
        for segment in segments {
            let pairs: Vec<&Approach> = approaches
                .iter()
                .filter(|a| a.segment == segment && due(a))
                .collect();
            if pairs.len() < 2 {
                continue;
            }
            let mut scatter = nalgebra::Matrix3::<f64>::zeros();
            let mut sum = Vector3::zeros();
            let mut speed: f64 = 0.0;
            for a in &pairs {
                scatter += a.normal * a.normal.transpose();
                sum += a.normal;
                speed = speed.max(closing(a));
            }
            if sum.norm() > 0.5 * pairs.len() as f64 {
                continue; // not opposed: moving away from them all is a first-order motion
            }
            let eigen = scatter.symmetric_eigen();
            let small = (0..3)
                .min_by(|&i, &j| eigen.eigenvalues[i].total_cmp(&eigen.eigenvalues[j]))
                .unwrap_or(0);
            let u: Vector3<f64> = eigen.eigenvectors.column(small).into_owned();
            out.push((u, speed, pairs[0]));
        }
        out
    }

    /// The box rows eᵀw ≥ lo − r and −eᵀw ≥ r − hi (infinite bounds need no row).
    fn push_bounds(&mut self, e: SVector<f64, N>, lower: f64, upper: f64) {
        if lower.is_finite() {
            self.rows.push(Row {
                m: e,
                b: lower,
                soft: 0.0,
            });
        }
        if upper.is_finite() {
            self.rows.push(Row {
                m: -e,
                b: upper,
                soft: 0.0,
            });
        }
    }

    /// Hildreth's method on `rows` for `stage` (0: null space, 1: the task gives way), warm
    /// started when the pairs are those of the stage's last solve.
    fn solve_stage(&mut self, stage: usize) -> (SVector<f64, N>, bool) {
        let crossings = self.constraints.len() - self.pairs.len();
        self.pairs.push((usize::MAX, crossings));
        if self.keys[stage] != self.pairs {
            self.keys[stage].clone_from(&self.pairs);
            self.multipliers[stage].clear();
        }
        self.pairs.pop();
        self.last_stage = stage;
        hildreth(&self.rows, &mut self.multipliers[stage])
    }

    /// What the guard carries to the next tick: each stage's multipliers (Hildreth's warm
    /// start) and the pairs they were solved for.
    pub(crate) fn warm_start(&self) -> GuardWarmStart {
        (self.multipliers.clone(), self.keys.clone())
    }

    /// Resumes from a [`Guard::warm_start`].
    pub(crate) fn set_warm_start(&mut self, (multipliers, pairs): GuardWarmStart) {
        self.multipliers = multipliers;
        self.keys = pairs;
    }

    /// Whether a clearance row (the first `count`) has a positive multiplier in the last solve.
    fn binding(&self, count: usize) -> bool {
        self.multipliers[self.last_stage]
            .iter()
            .take(count)
            .any(|l| *l > 0.0)
    }

    /// The soonest unavoidable contact among the approaches (module doc, **Escape**).
    fn unavoidable(
        &self,
        approaches: &[Approach],
        rate_box: &RateBox<N>,
        settings: &GuardSettings,
    ) -> Option<(usize, Escape)> {
        let mut soonest: Option<(usize, Escape)> = None;
        let start = rate_box.start();
        for (i, (a, (g, _))) in approaches.iter().zip(&self.constraints).enumerate() {
            let window = settings.alarm_horizon.min(a.velocity_holds_for);
            let path = (&a.normal, &a.obstacle_velocity);
            // The gap is at least d − (c − e(0))·t (e never decreases): a pair that cannot
            // close within the window is not searched.
            let closing = -a.normal.dot(&a.obstacle_velocity) - g.dot(&start);
            if a.distance > 0.0 && (closing <= 0.0 || a.distance > closing * window) {
                continue;
            }
            let escape = escape(g, path, a.distance, rate_box, window);
            if let Some(t) = escape.time_to_contact
                && soonest.is_none_or(|(_, e)| e.time_to_contact.is_some_and(|s| t < s))
            {
                soonest = Some((i, escape));
            }
        }
        soonest
    }
}

fn clamp<const N: usize>(
    x: &SVector<f64, N>,
    lo: &SVector<f64, N>,
    hi: &SVector<f64, N>,
) -> SVector<f64, N> {
    SVector::<f64, N>::from_fn(|j, _| x[j].clamp(lo[j], hi[j]))
}

/// The best escape of one pair (module doc): ∂d/∂Θ = `g`, the obstacle's closest point moving
/// with `velocity`, `distance` away along `normal`, within `rate_box`, looked at over `window`
/// seconds. The gap
///
/// ```text
/// d(t) = d − c·t + ∫₀ᵗ e,   c = −nᵀv_o        (the obstacle closing along n; the arm's best opening)
/// ```
///
/// is convex in t (the integral of a non-decreasing rate), so its least value on [0, window] is
/// found by a ternary search, and contact where it is ≤ 0.
pub fn escape<const N: usize>(
    g: &SVector<f64, N>,
    (normal, velocity): (&Vector3<f64>, &Vector3<f64>),
    distance: f64,
    rate_box: &RateBox<N>,
    window: f64,
) -> Escape {
    if distance <= 0.0 {
        return Escape {
            time_to_escape: 0.0,
            time_to_contact: Some(0.0),
        };
    }
    let profile = EscapeProfile::new(g, rate_box);
    let closing = -normal.dot(velocity);
    let gap = |t: f64| distance - closing * t + profile.travel(t);
    let window = if window.is_finite() { window } else { 1e4 };
    let (mut lo, mut hi) = (0.0, window.max(0.0));
    for _ in 0..100 {
        let (a, b) = (lo + (hi - lo) / 3.0, hi - (hi - lo) / 3.0);
        if gap(a) <= gap(b) { hi = b } else { lo = a }
    }
    let least_at = 0.5 * (lo + hi);
    let time_to_escape = if least_at < window * (1.0 - 1e-9) {
        least_at
    } else {
        f64::INFINITY
    };
    if gap(least_at) > 0.0 {
        return Escape {
            time_to_escape,
            time_to_contact: None,
        };
    }
    // The gap falls on [0, least_at]: bisect for where it reaches zero.
    let (mut lo, mut hi) = (0.0, least_at);
    for _ in 0..64 {
        let mid = 0.5 * (lo + hi);
        if gap(mid) > 0.0 { lo = mid } else { hi = mid }
    }
    Escape {
        time_to_escape,
        time_to_contact: Some(hi),
    }
}

/// Every joint turning from its last rate p toward the rate that opens the gap fastest,
/// sign(gⱼ)·vⱼ, at ±a: θ̇ⱼ(t) = pⱼ + rⱼ·min(t, tⱼ), rⱼ = sign(gⱼ)·a, tⱼ = |sign(gⱼ)·vⱼ − pⱼ|/a.
struct EscapeProfile<const N: usize> {
    g: SVector<f64, N>,
    start: SVector<f64, N>,
    ramp: SVector<f64, N>,
    until: SVector<f64, N>,
    /// The best rate of every joint reached at once (no acceleration bound).
    jump: Option<SVector<f64, N>>,
}

impl<const N: usize> EscapeProfile<N> {
    fn new(g: &SVector<f64, N>, rate_box: &RateBox<N>) -> Self {
        let a = rate_box.max_acceleration.unwrap_or(f64::INFINITY);
        let p = rate_box.start();
        let mut best = SVector::<f64, N>::zeros();
        let mut ramp = SVector::<f64, N>::zeros();
        let mut until = SVector::<f64, N>::zeros();
        for j in 0..N {
            let v = rate_box.limits.map_or(f64::INFINITY, |l| l[j]);
            let sign = if g[j] > 0.0 {
                1.0
            } else if g[j] < 0.0 {
                -1.0
            } else {
                0.0
            };
            best[j] = if sign == 0.0 { p[j] } else { sign * v };
            ramp[j] = sign * a;
            until[j] = if sign == 0.0 {
                0.0
            } else {
                (best[j] - p[j]).abs() / a
            };
        }
        Self {
            g: *g,
            start: p,
            ramp,
            until,
            jump: a.is_infinite().then_some(best),
        }
    }

    /// ∫₀ᵗ e: how far the arm opens the gap by t.
    fn travel(&self, t: f64) -> f64 {
        if let Some(best) = &self.jump {
            return self.g.dot(best) * t;
        }
        (0..N)
            .map(|j| {
                let (r, tj) = (self.ramp[j], self.until[j]);
                let ramping = t.min(tj);
                let held = if t > tj { (t - tj) * r * tj } else { 0.0 };
                self.g[j] * (self.start[j] * t + 0.5 * r * ramping * ramping + held)
            })
            .sum()
    }
}

#[cfg(test)]
mod tests;
