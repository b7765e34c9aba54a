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
//! A broad phase skips superquadrics that cannot reach the band: with eᵢ ≥ 2 and the segment at
//! distance D ≥ √3·h_max from the primitive's centre, some |xᵢ| ≥ D/√3 at every point, so
//! S ≥ (D / (√3·h_max))² − 1 everywhere on it. Cones (whose radius grows along z) are always searched.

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

/// Whether S > `band` on the whole segment a–b (primitive frame) follows from the bound above.
fn out_of_band(implicit: &Implicit, a: &Vector3<f64>, b: &Vector3<f64>, band: f64) -> bool {
    let Implicit::Superquadric { inv_h, .. } = implicit else {
        return false;
    };
    let h = inv_h.iter().map(|x| 1.0 / x).fold(0.0, f64::max) * 3f64.sqrt();
    let d = distance_point_segment(&Vector3::zeros(), a, b);
    d >= h && (d / h).powi(2) - 1.0 > band
}

/// min over the segment a–b (base frame) of the obstacle's S at pose (r, c), or `None` when the
/// broad phase proves S > `band` on the whole segment for every primitive.
pub fn segment_min(
    shape: &ObstacleShape,
    r_base_body: &Matrix3<f64>,
    c_base_body: &Vector3<f64>,
    a_base: &Vector3<f64>,
    b_base: &Vector3<f64>,
    band: f64,
) -> Option<SegmentMin> {
    let a_body = r_base_body.tr_mul(&(a_base - c_base_body));
    let b_body = r_base_body.tr_mul(&(b_base - c_base_body));
    let mut best: Option<SegmentMin> = None;
    for (j, prim) in shape.primitives().iter().enumerate() {
        let a = prim.to_primitive(&a_body);
        let b = prim.to_primitive(&b_body);
        let implicit = prim.implicit();
        if out_of_band(implicit, &a, &b, band) {
            continue;
        }
        let ab = b - a;
        let f = |s: f64| implicit.value(&(a + ab * s));
        // Seeds, then golden section in the bracket around the best one.
        let (mut s_best, mut v_best) = (0.0, f(0.0));
        for k in 1..=SEEDS {
            let s = k as f64 / SEEDS as f64;
            let v = f(s);
            if v < v_best {
                (s_best, v_best) = (s, v);
            }
        }
        let step = 1.0 / SEEDS as f64;
        let (mut lo, mut hi) = ((s_best - step).max(0.0), (s_best + step).min(1.0));
        let ratio = (5f64.sqrt() - 1.0) / 2.0;
        let mut x1 = hi - ratio * (hi - lo);
        let mut x2 = lo + ratio * (hi - lo);
        let (mut f1, mut f2) = (f(x1), f(x2));
        for _ in 0..GOLDEN_ITERATIONS {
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
        if best.is_none_or(|m| v_best < m.value) {
            let (_, g) = implicit.value_gradient(&(a + ab * s_best));
            let gradient_base = r_base_body * (prim.rotation_body_primitive() * g);
            best = Some(SegmentMin {
                s: s_best,
                value: v_best,
                primitive: j,
                gradient_base,
            });
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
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
        let m = segment_min(&ball, &Matrix3::identity(), &Vector3::zeros(), &a, &b, 1e9).unwrap();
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
        let m = segment_min(&cyl, &r, &c, &a, &b, 1e9).unwrap();
        // Moving the whole segment by δ changes min S by ∇S·δ (the minimiser's own shift is second order).
        let h = 1e-6;
        for axis in 0..3 {
            let mut d = Vector3::zeros();
            d[axis] = h;
            let plus = segment_min(&cyl, &r, &c, &(a + d), &(b + d), 1e9)
                .unwrap()
                .value;
            let minus = segment_min(&cyl, &r, &c, &(a - d), &(b - d), 1e9)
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
                5.0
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
        )
        .unwrap();
        assert!((m.value - 399.0).abs() < 1e-9);
    }
}
