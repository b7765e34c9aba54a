//! Continuous link coverage: the minimum of S along a whole link segment, not only at samples.
//!
//! A segment a–b of the arm, seen in a primitive's frame, is the line x(s) = A + s·(B − A),
//! s ∈ [0, 1]. For a superquadric every term |xᵢ(s)/hᵢ|^eᵢ is a convex function of s (eᵢ ≥ 1
//! composed with an affine map), so S(x(s)) is convex along the segment: its global minimum lies in
//! the bracket [s_{j−1}, s_{j+1}] around the best of evenly spaced samples, and golden-section
//! search in that bracket converges to it (|Δs| ≤ 1e-9). The paper's cone is not convex; for it the
//! same search is a local refinement of the best sample. Because ∂S/∂s = 0 at an interior minimiser
//! (and s is fixed at an end), the gradient of the segment minimum with respect to Θ is the
//! gradient at fixed s* (envelope theorem):
//!
//! ```text
//! ∂/∂Θ min_s S = ∇ₓS(x*)ᵀ·(R·R_off)ᵀ·J_p(s*),   J_p(s*) = (1 − s*)·J_p(a) + s*·J_p(b)
//! ```
//!
//! Two bounds skip segments that cannot reach the band S ≤ band before any search: the band region
//! lies inside a ball about the primitive's origin (`Implicit::level_radius`), so a segment outside that ball
//! is out; and for a (convex) superquadric, the samples' secants bound S from below between them
//! (`convex_lower_bound`). Spheres and ellipsoids need no search at all: S is quadratic along the
//! segment (`quadratic_min`).

use nalgebra::{Matrix3, Vector3};

use crate::geometry::{Implicit, ObstacleShape};

/// Evenly spaced samples that seed the search (bracket width 2/SEEDS).
const SEEDS: usize = 8;
/// Golden-section iterations: 0.618^44 · (2/8) < 1e-9.
const GOLDEN_ITERATIONS: usize = 44;

/// The minimum of one obstacle's S along one segment.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentMin {
    /// Position along the segment, 0..=1.
    pub s: f64,
    /// min S there.
    pub value: f64,
    /// The primitive reaching it.
    pub primitive: usize,
    /// ∇S in the base frame at the minimiser.
    pub gradient_base: Vector3<f64>,
}

fn distance_point_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (a + ab * s - p).norm()
}

/// [`Implicit::level_radius`] of every primitive of `shape` at `band` (at most 64), computed once per
/// obstacle and tick.
pub fn band_radii(shape: &ObstacleShape, band: f64) -> [f64; 64] {
    let mut out = [f64::INFINITY; 64];
    for (slot, prim) in out.iter_mut().zip(shape.primitives()) {
        *slot = prim.implicit().level_radius(band);
    }
    out
}

/// [`band_radii`] of every obstacle, kept between ticks: recomputed for an obstacle only when its
/// geometry or its band changed (a tick's level radii cost about as much as the rest of its
/// coverage bounds). Grows with the obstacle count, never shrinks: no allocation in steady state.
#[derive(Debug, Clone, Default)]
pub struct BandRadii {
    /// Per obstacle: (geometry id, band, radii).
    entries: Vec<(u64, f64, [f64; 64])>,
}

impl BandRadii {
    /// [`band_radii`]`(shape, band)` for obstacle `i`.
    pub fn get(&mut self, i: usize, shape: &ObstacleShape, band: f64) -> &[f64; 64] {
        if self.entries.len() <= i {
            // NaN bands never compare equal: the new entries are computed below.
            self.entries
                .resize(i + 1, (0, f64::NAN, [f64::INFINITY; 64]));
        }
        let entry = &mut self.entries[i];
        if entry.0 != shape.geometry_id() || entry.1 != band {
            *entry = (shape.geometry_id(), band, band_radii(shape, band));
        }
        &entry.2
    }
}

/// For all-quadratic superquadrics (spheres, ellipsoids) S(x(s)) = |u(s)|² − 1 with u = x/h, a
/// quadratic in s: its minimiser is the closest point of the scaled segment to the origin.
fn quadratic_min(implicit: &Implicit, a: &Vector3<f64>, b: &Vector3<f64>) -> Option<f64> {
    let Implicit::Superquadric { inv_h, exponents } = implicit else {
        return None;
    };
    if exponents.iter().any(|e| e.value() != 2.0) {
        return None;
    }
    let ua = a.component_mul(&Vector3::from(*inv_h));
    let ub = b.component_mul(&Vector3::from(*inv_h));
    let d = ub - ua;
    let len2 = d.norm_squared();
    Some(if len2 > 0.0 {
        (-ua.dot(&d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    })
}

/// A lower bound of a convex f on [0, 1] from its samples f_k = f(k/n): on the interval between
/// samples k and k+1, f lies above the secant of the interval to its left, extended (L), and above
/// that of the interval to its right, extended (R); max(L, R) is convex, so its least value on the
/// interval is at an end or where the two lines cross.
fn convex_lower_bound(f: &[f64; SEEDS + 1]) -> f64 {
    let mut bound = f64::INFINITY;
    for k in 0..SEEDS {
        // In t ∈ [0, 1] across the interval: L(t) = f_k + s_l·t, R(t) = f_{k+1} + s_r·(t − 1).
        let left = (k >= 1).then(|| (f[k], f[k] - f[k - 1]));
        let right = (k + 2 <= SEEDS).then(|| (f[k + 1], f[k + 2] - f[k + 1]));
        let line_l = |t: f64| left.map_or(f64::NEG_INFINITY, |(v, sl)| v + sl * t);
        let line_r = |t: f64| right.map_or(f64::NEG_INFINITY, |(v, sr)| v + sr * (t - 1.0));
        let g = |t: f64| line_l(t).max(line_r(t));
        let mut least = g(0.0).min(g(1.0));
        if let (Some((vl, sl)), Some((vr, sr))) = (left, right)
            && sl != sr
        {
            let t = ((vr - sr - vl) / (sl - sr)).clamp(0.0, 1.0);
            least = least.min(g(t));
        }
        bound = bound.min(least);
    }
    bound
}

/// min over the segment a–b (base frame) of the obstacle's S at pose (r, c), or `None` when the
/// bounds prove S > `band` on the whole segment for every primitive.
pub fn segment_min(
    shape: &ObstacleShape,
    r_base_body: &Matrix3<f64>,
    c_base_body: &Vector3<f64>,
    a_base: &Vector3<f64>,
    b_base: &Vector3<f64>,
    band: f64,
    band_radii: &[f64; 64],
) -> Option<SegmentMin> {
    let a_body = r_base_body.tr_mul(&(a_base - c_base_body));
    let b_body = r_base_body.tr_mul(&(b_base - c_base_body));
    let mut best: Option<SegmentMin> = None;
    for (j, prim) in shape.primitives().iter().enumerate() {
        let a = prim.to_primitive(&a_body);
        let b = prim.to_primitive(&b_body);
        let implicit = prim.implicit();
        if distance_point_segment(&Vector3::zeros(), &a, &b)
            > band_radii.get(j).copied().unwrap_or(f64::INFINITY)
        {
            continue;
        }
        let ab = b - a;
        let f = |s: f64| implicit.value(&(a + ab * s));
        let s_best = match quadratic_min(implicit, &a, &b) {
            Some(s) => s,
            None => {
                let samples: [f64; SEEDS + 1] = std::array::from_fn(|k| f(k as f64 / SEEDS as f64));
                let convex = matches!(implicit, Implicit::Superquadric { .. });
                if convex && convex_lower_bound(&samples) > band {
                    continue;
                }
                let k_best = (0..=SEEDS).fold(
                    0,
                    |best, k| if samples[k] < samples[best] { k } else { best },
                );
                let step = 1.0 / SEEDS as f64;
                let lo = (k_best as f64 * step - step).max(0.0);
                let hi = (k_best as f64 * step + step).min(1.0);
                refine(&f, lo, hi, k_best as f64 * step, samples[k_best])
            }
        };
        let (value, g) = implicit.value_gradient(&(a + ab * s_best));
        if best.is_none_or(|m| value < m.value) {
            let gradient_base = r_base_body * (prim.rotation_body_primitive() * g);
            best = Some(SegmentMin {
                s: s_best,
                value,
                primitive: j,
                gradient_base,
            });
        }
    }
    best
}

/// Golden-section search of f on [lo, hi] (f convex there, or refined locally), starting from the best sample.
fn refine(f: &impl Fn(f64) -> f64, mut lo: f64, mut hi: f64, s0: f64, v0: f64) -> f64 {
    let (mut s_best, mut v_best) = (s0, v0);
    let ratio = (5f64.sqrt() - 1.0) / 2.0;
    let mut x1 = hi - ratio * (hi - lo);
    let mut x2 = lo + ratio * (hi - lo);
    let (mut f1, mut f2) = (f(x1), f(x2));
    for _ in 0..GOLDEN_ITERATIONS {
        if hi - lo < 1e-10 {
            break;
        }
        if f1 <= f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - ratio * (hi - lo);
            f1 = f(x1);
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + ratio * (hi - lo);
            f2 = f(x2);
        }
    }
    for (s, v) in [(x1, f1), (x2, f2)] {
        if v < v_best {
            (s_best, v_best) = (s, v);
        }
    }
    s_best
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_convex_bound_is_below_every_convex_function_sampled() {
        // Random convex functions (sums of |a·s + b|^e and a quadratic), dense check of the bound.
        let mut seed = 7u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let (a1, b1, a2, b2, c) = (
                rnd() * 5.0,
                rnd() * 3.0,
                rnd() * 5.0,
                rnd() * 3.0,
                rnd().abs() * 4.0,
            );
            let e = 2.0 + (rnd().abs() * 6.0).floor();
            let f = |s: f64| {
                (a1 * s + b1).abs().powf(e) + (a2 * s + b2).powi(2) + c * (s - 0.3).powi(2) - 1.0
            };
            let samples: [f64; SEEDS + 1] = std::array::from_fn(|k| f(k as f64 / SEEDS as f64));
            let bound = convex_lower_bound(&samples);
            let least = (0..=10_000)
                .map(|i| f(i as f64 / 10_000.0))
                .fold(f64::INFINITY, f64::min);
            assert!(
                bound <= least + 1e-9 * least.abs().max(1.0),
                "bound {bound} > min {least}"
            );
        }
    }
    use crate::geometry::{Envelope, Primitive};
    use nalgebra::Isometry3;

    #[test]
    fn finds_the_minimum_between_samples() {
        // A segment passing beside a ball: the closest point is at s = 0.37, between any samples.
        let ball =
            ObstacleShape::single(Primitive::Sphere { radius: 0.5 }, 0.0, 1.0, Envelope::Paper)
                .unwrap();
        let a = Vector3::new(-0.37, 0.6, 0.0);
        let b = Vector3::new(0.63, 0.6, 0.0);
        let m = segment_min(
            &ball,
            &Matrix3::identity(),
            &Vector3::zeros(),
            &a,
            &b,
            1e9,
            &band_radii(&ball, 1e9),
        )
        .unwrap();
        assert!((m.s - 0.37).abs() < 1e-7, "s* = {}", m.s);
        assert!((m.value - ((0.6f64 / 0.5).powi(2) - 1.0)).abs() < 1e-12);
    }

    #[test]
    fn gradient_is_that_of_the_minimiser() {
        let cyl = ObstacleShape::new(
            &[(
                Primitive::Cylinder {
                    radius: 0.3,
                    half_height: 0.4,
                },
                Isometry3::translation(0.1, 0.0, 0.2),
            )],
            0.0,
            1.0,
            Envelope::Enclosing,
        )
        .unwrap();
        let r = crate::frames::rotation_from_euler_xyz(&Vector3::new(0.3, -0.2, 0.5));
        let c = Vector3::new(0.2, 0.1, -0.1);
        let a = Vector3::new(-1.0, 0.9, 0.3);
        let b = Vector3::new(1.2, 0.5, 0.6);
        let m = segment_min(&cyl, &r, &c, &a, &b, 1e9, &band_radii(&cyl, 1e9)).unwrap();
        // Moving the whole segment by δ changes min S by ∇S·δ (the minimiser's own shift is second order).
        let h = 1e-6;
        for axis in 0..3 {
            let mut d = Vector3::zeros();
            d[axis] = h;
            let plus = segment_min(
                &cyl,
                &r,
                &c,
                &(a + d),
                &(b + d),
                1e9,
                &band_radii(&cyl, 1e9),
            )
            .unwrap()
            .value;
            let minus = segment_min(
                &cyl,
                &r,
                &c,
                &(a - d),
                &(b - d),
                1e9,
                &band_radii(&cyl, 1e9),
            )
            .unwrap()
            .value;
            let fd = (plus - minus) / (2.0 * h);
            assert!((fd - m.gradient_base[axis]).abs() < 1e-5 * m.gradient_base.norm().max(1.0));
        }
    }

    #[test]
    fn broad_phase_skips_only_what_cannot_reach_the_band() {
        let ball =
            ObstacleShape::single(Primitive::Sphere { radius: 0.5 }, 0.0, 1.0, Envelope::Paper)
                .unwrap();
        let far = (Vector3::new(-1.0, 10.0, 0.0), Vector3::new(1.0, 10.0, 0.0));
        assert!(
            segment_min(
                &ball,
                &Matrix3::identity(),
                &Vector3::zeros(),
                &far.0,
                &far.1,
                5.0,
                &band_radii(&ball, 5.0),
            )
            .is_none()
        );
        // S at distance 10 is 399: within a band of 500 it must be found.
        let m = segment_min(
            &ball,
            &Matrix3::identity(),
            &Vector3::zeros(),
            &far.0,
            &far.1,
            500.0,
            &band_radii(&ball, 500.0),
        )
        .unwrap();
        assert!((m.value - 399.0).abs() < 1e-9);
    }
}
