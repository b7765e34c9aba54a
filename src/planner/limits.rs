//! Joint position limits: the core type, the null-space term that keeps joints off their stops,
//! the hard stop that never lets Θ_k + Θ̇·Δt leave [q⁻, q⁺], and the joint closest to its limit.
//!
//! Distances to the stops d⁺ᵢ = q⁺ᵢ − qᵢ, d⁻ᵢ = qᵢ − q⁻ᵢ, rad. The null-space term acts only in a
//! band β of each joint's range near its stops (so that far from them the step is bit-for-bit the
//! one without limits), with the same profile as the obstacle gain [paper 36]:
//!
//! ```text
//! β_i = b·(q⁺ᵢ − q⁻ᵢ)                                   b: `LimitSettings::band` (default 0.1)
//! κ(d) = 0 if d ≥ β;  k_q (β − d)²/β² if 0 < d < β;  k_q if d ≤ 0      k_q: `LimitSettings::gain`
//! W(q) = Σᵢ K(d⁺ᵢ) + K(d⁻ᵢ),   K' = κ:   K(d) = −k_q (β − d)³/(3β²) in the band, 0 beyond,
//!                                            K(d) = k_q (d − β/3) below 0                 (C¹)
//! ∂W/∂qᵢ = κ(d⁻ᵢ) − κ(d⁺ᵢ)                     (rad/s: added to the step's null-space drive)
//! ```
//!
//! W rises as the joints leave their stops, like the obstacle barrier (`Objective::Barrier`), and
//! its gradient joins the drive that the step projects with (I − J⁺J): a joint-limit avoidance in
//! the null space in the manner of Liégeois (1977) and Chan & Dubey (1995), but zero outside the
//! band instead of everywhere non-zero.
//!
//! **Hard stop.** Whatever the step and the guard decide, each joint's rate is kept in the interval
//! from which it can still stop before its limit under the acceleration bound a (δ = a·Δt, the
//! most a rate may change per tick; explicit Euler, Θ_{k+1} = Θ_k + Θ̇_k·Δt). Braking from v by δ
//! per tick travels Δt·δ·(f + 1)(m − f/2), m = v/δ, f = ⌊m⌋, so the fastest rate that can still
//! stop within d is
//!
//! ```text
//! v_b(d) = δ·m,   m = X/(f + 1) + f/2,   f = ⌊(√(1 + 8X) − 1)/2⌋,   X = d/(Δt·δ)   (v_b ≤ d/Δt)
//! v_b(d) = d/Δt                                                    without an acceleration bound
//! ```
//!
//! and v ≤ v_b(d) implies v − δ ≤ v_b(d − v·Δt): a rate on the curve can follow it without ever
//! braking harder than a. The rate interval of joint i is [−v_b(d⁻ᵢ), v_b(d⁺ᵢ)] ([`stop_bounds`]),
//! rounded down so that qᵢ + θ̇ᵢ·Δt stays inside in floating point. A joint already past a stop
//! (a measured Θ) may move back but not further.
//!
//! **Precedence** (module `guard` and `sim::run::controller`): a joint cannot pass its stop, so the
//! stop comes first. The guard holds the stop intervals as hard bounds of its box (the clearance
//! rows yield through their slack, then the task); the supervisor's plain step saturates the
//! joints that would cross and gives their share of the task to the others ([`saturate`], the
//! "saturation in the null space" of Flacco, De Luca & Khatib 2012, without its task scaling);
//! and after the acceleration bound the intervals clamp Θ̇ once more. When a stop and the
//! acceleration bound cannot both hold (a rate already too fast to brake in time: a measured Θ, or
//! a stop reached at a rate the curve did not allow), the stop wins.

use nalgebra::{Matrix6, SMatrix, SVector, Vector6};

/// Position limits of every joint, rad: q⁻ᵢ < q⁺ᵢ, with −∞ / +∞ for an unlimited side (a
/// continuous joint is (−∞, +∞)). Plain data: validate at the edge (finite where given, lower <
/// upper).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointLimits<const N: usize> {
    /// q⁻, rad (−∞: no lower limit).
    pub lower: SVector<f64, N>,
    /// q⁺, rad (+∞: no upper limit).
    pub upper: SVector<f64, N>,
}

impl<const N: usize> Default for JointLimits<N> {
    /// Every joint continuous.
    fn default() -> Self {
        Self {
            lower: SVector::from_element(f64::NEG_INFINITY),
            upper: SVector::from_element(f64::INFINITY),
        }
    }
}

/// The joint closest to its limit, and how far it is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosestLimit {
    /// Joint index (0-based).
    pub joint: usize,
    /// min(q − q⁻, q⁺ − q) of that joint, rad (< 0 past a stop).
    pub margin: f64,
}

impl<const N: usize> JointLimits<N> {
    /// Whether q⁻ ≤ q ≤ q⁺ for every joint.
    ///
    /// ```
    /// use nalgebra::SVector;
    /// use nullspace::planner::limits::JointLimits;
    /// let mut limits = JointLimits::<6>::default();
    /// limits.upper[2] = 1.0;
    /// assert!(limits.contains(&SVector::zeros()));
    /// assert!(!limits.contains(&SVector::from([0.0, 0.0, 1.5, 0.0, 0.0, 0.0])));
    /// ```
    pub fn contains(&self, q: &SVector<f64, N>) -> bool {
        (0..N).all(|i| q[i] >= self.lower[i] && q[i] <= self.upper[i])
    }

    /// Whether joint i has a limit on either side.
    pub fn is_limited(&self, i: usize) -> bool {
        self.lower[i].is_finite() || self.upper[i].is_finite()
    }

    /// The joint closest to a limit (ties to the first); `None` when no joint is limited.
    pub fn closest(&self, q: &SVector<f64, N>) -> Option<ClosestLimit> {
        let mut best: Option<ClosestLimit> = None;
        for i in 0..N {
            if !self.is_limited(i) {
                continue;
            }
            let margin = (q[i] - self.lower[i]).min(self.upper[i] - q[i]);
            if best.is_none_or(|b| margin < b.margin) {
                best = Some(ClosestLimit { joint: i, margin });
            }
        }
        best
    }
}

/// Settings of the null-space joint-limit term (module doc).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitSettings {
    /// k_q: the largest rate the term asks of a joint, rad/s (reached at the stop). Default 0.1
    /// (the paper's joint rates). 0 turns the term off; the hard stop still holds.
    pub gain: f64,
    /// b: the band near each stop in which the term acts, as a fraction of the joint's range.
    /// Default 0.1.
    pub band: f64,
}

impl Default for LimitSettings {
    fn default() -> Self {
        Self {
            gain: 0.1,
            band: 0.1,
        }
    }
}

/// κ(d): the term's rate away from a stop d rad away, in a band β (module doc).
#[inline]
pub fn limit_gain(distance: f64, band: f64, gain: f64) -> f64 {
    if distance >= band || distance.is_nan() {
        0.0
    } else if distance > 0.0 {
        let r = (band - distance) / band;
        gain * r * r
    } else {
        gain
    }
}

/// K(d), whose derivative is [`limit_gain`] (module doc).
pub fn limit_potential_one(distance: f64, band: f64, gain: f64) -> f64 {
    if distance >= band {
        0.0
    } else if distance > 0.0 {
        let r = band - distance;
        -gain * r * r * r / (3.0 * band * band)
    } else {
        gain * (distance - band / 3.0)
    }
}

/// The band β of joint i (0 for a joint not limited on both sides: no term).
#[inline]
fn band_of<const N: usize>(limits: &JointLimits<N>, settings: &LimitSettings, i: usize) -> f64 {
    let range = limits.upper[i] - limits.lower[i];
    if range.is_finite() && range > 0.0 {
        settings.band * range
    } else {
        0.0
    }
}

/// W(q) (module doc): ≤ 0, and 0 with every joint outside its bands.
pub fn limit_potential<const N: usize>(
    q: &SVector<f64, N>,
    limits: &JointLimits<N>,
    settings: &LimitSettings,
) -> f64 {
    (0..N)
        .map(|i| {
            let band = band_of(limits, settings, i);
            if band > 0.0 {
                limit_potential_one(limits.upper[i] - q[i], band, settings.gain)
                    + limit_potential_one(q[i] - limits.lower[i], band, settings.gain)
            } else {
                0.0
            }
        })
        .sum()
}

/// ∇W (rad/s), and whether any entry is non-zero (module doc).
pub fn limit_drive<const N: usize>(
    q: &SVector<f64, N>,
    limits: &JointLimits<N>,
    settings: &LimitSettings,
) -> (SVector<f64, N>, bool) {
    let mut drive = SVector::<f64, N>::zeros();
    let mut any = false;
    for i in 0..N {
        let band = band_of(limits, settings, i);
        if band > 0.0 {
            let up = limit_gain(limits.upper[i] - q[i], band, settings.gain);
            let down = limit_gain(q[i] - limits.lower[i], band, settings.gain);
            if up != 0.0 || down != 0.0 {
                drive[i] = down - up;
                any = true;
            }
        }
    }
    (drive, any)
}

/// v_b(d): the fastest rate toward a stop `distance` rad away from which the joint still stops in
/// time, braking by at most `max_acceleration`·Δt per tick (module doc); 0 at or past the stop.
pub fn braking_speed(distance: f64, max_acceleration: Option<f64>, dt: f64) -> f64 {
    if !(distance > 0.0 && dt > 0.0) {
        return 0.0;
    }
    let direct = distance / dt;
    let delta = max_acceleration.map_or(f64::INFINITY, |a| a * dt);
    if !(delta.is_finite() && delta > 0.0) {
        return direct;
    }
    let x = distance / (dt * delta);
    if !x.is_finite() {
        return direct;
    }
    let mut f = (((1.0 + 8.0 * x).sqrt() - 1.0) / 2.0).floor().max(0.0);
    // ⌊·⌋ may land one off at a triangular number: f(f + 1)/2 ≤ X < (f + 1)(f + 2)/2.
    while f > 0.0 && f * (f + 1.0) / 2.0 > x {
        f -= 1.0;
    }
    while (f + 1.0) * (f + 2.0) / 2.0 <= x {
        f += 1.0;
    }
    let m = x / (f + 1.0) + f / 2.0;
    (delta * m).min(direct)
}

/// The largest v ≤ `v` with `q + v·dt ≤ upper` in floating point (0 when even that fails).
fn fit_upper(q: f64, v: f64, dt: f64, upper: f64) -> f64 {
    let mut v = v;
    for _ in 0..4 {
        let over = (q + v * dt) - upper;
        if over <= 0.0 {
            return v;
        }
        v = (v - 2.0 * over / dt).max(0.0);
    }
    if q + v * dt <= upper { v } else { 0.0 }
}

/// The rate interval (lo, hi) of every joint for this tick: θ̇ᵢ ∈ [−v_b(d⁻ᵢ), v_b(d⁺ᵢ)] (module
/// doc), so that qᵢ + θ̇ᵢ·Δt ∈ [q⁻ᵢ, q⁺ᵢ] in floating point and the joint can still brake in time;
/// ±∞ for an unlimited side. lo ≤ 0 ≤ hi.
pub fn stop_bounds<const N: usize>(
    q: &SVector<f64, N>,
    limits: &JointLimits<N>,
    max_acceleration: Option<f64>,
    dt: f64,
) -> (SVector<f64, N>, SVector<f64, N>) {
    let mut lo = SVector::<f64, N>::from_element(f64::NEG_INFINITY);
    let mut hi = SVector::<f64, N>::from_element(f64::INFINITY);
    for i in 0..N {
        if limits.upper[i].is_finite() {
            let v = braking_speed(limits.upper[i] - q[i], max_acceleration, dt);
            hi[i] = fit_upper(q[i], v, dt, limits.upper[i]);
        }
        if limits.lower[i].is_finite() {
            // The mirror image: −q + v·dt ≤ −q⁻.
            let v = braking_speed(q[i] - limits.lower[i], max_acceleration, dt);
            lo[i] = -fit_upper(-q[i], v, dt, -limits.lower[i]);
        }
    }
    (lo, hi)
}

/// Θ̇ clamped into the stop intervals joint by joint, and the first joint it changed.
pub fn hard_stop<const N: usize>(
    qdot: &SVector<f64, N>,
    (lo, hi): (&SVector<f64, N>, &SVector<f64, N>),
) -> (SVector<f64, N>, Option<usize>) {
    let mut out = *qdot;
    let mut held = None;
    for i in 0..N {
        let v = qdot[i].clamp(lo[i], hi[i]);
        if v != qdot[i] {
            out[i] = v;
            held.get_or_insert(i);
        }
    }
    (out, held)
}

/// Saturation in the null space (module doc): the joints of `plan` outside [lo, hi] are held at
/// their bound and the task velocity they no longer give is asked of the others, by the least
/// change of theirs: Θ̇ = Θ̇_sat + J_F⁺·J·(Θ̇_plan − Θ̇_sat), J_F = J with the held columns zeroed,
/// repeated while that pushes another joint out. J_F⁺ = J_Fᵀ(J_F J_Fᵀ + μ²I)⁻¹ with μ = 0 while
/// J_F J_Fᵀ is positive definite, else `damping` (fewer than six free joints, or a singular J_F:
/// the task then gives way by what the free joints cannot make up). The result is clamped into
/// the box; the count of held joints is returned (0: `plan` unchanged).
pub fn saturate<const N: usize>(
    plan: &SVector<f64, N>,
    jacobian: &SMatrix<f64, 6, N>,
    (lo, hi): (&SVector<f64, N>, &SVector<f64, N>),
    damping: f64,
) -> (SVector<f64, N>, usize) {
    let outside = |v: &SVector<f64, N>, i: usize| v[i] < lo[i] || v[i] > hi[i];
    if !(0..N).any(|i| outside(plan, i)) {
        return (*plan, 0);
    }
    let mut held = [false; N];
    let mut qdot = *plan;
    for _ in 0..N {
        let mut more = false;
        for (i, h) in held.iter_mut().enumerate() {
            if !*h && outside(&qdot, i) {
                *h = true;
                more = true;
            }
        }
        if !more {
            break;
        }
        let saturated = SVector::<f64, N>::from_fn(|i, _| {
            if held[i] {
                plan[i].clamp(lo[i], hi[i])
            } else {
                plan[i]
            }
        });
        let lost: Vector6<f64> = jacobian * (plan - saturated);
        let mut free = *jacobian;
        for (i, h) in held.iter().enumerate() {
            if *h {
                free.column_mut(i).fill(0.0);
            }
        }
        let normal: Matrix6<f64> = free * free.transpose();
        let solved = normal.cholesky().or_else(|| {
            let mu2 = damping.max(1e-9).powi(2);
            (normal + Matrix6::identity() * mu2).cholesky()
        });
        qdot = match solved {
            Some(chol) => saturated + free.tr_mul(&chol.solve(&lost)),
            None => saturated,
        };
    }
    let count = held.iter().filter(|h| **h).count();
    let (clamped, _) = hard_stop(&qdot, (lo, hi));
    (clamped, count)
}

#[cfg(test)]
mod tests;
