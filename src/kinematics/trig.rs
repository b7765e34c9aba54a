//! sin and cos of the joint angles, eight at a time.
//!
//! ```text
//! x = k·π/2 + r,  k = round(x·2/π),  |r| ≤ π/4 (+ rounding)
//! r = (x − k·P₁) − (k·P₂ + k·P₃)       P₁ + P₂ + P₃ = π/2 to 160 bits (Cody–Waite, fused)
//! sin r = r + r³·Σ (−1)ʲ r²ʲ⁻²/(2j+1)!  (to r¹⁷)    cos r = 1 + r²·Σ (−1)ʲ r²ʲ⁻²/(2j)!  (to r¹⁶)
//! (sin x, cos x) = (sin r, cos r), (cos r, −sin r), (−sin r, −cos r), (−cos r, sin r)  for k mod 4
//! ```
//!
//! The Taylor tails are below 10⁻¹⁹ of the value on |r| ≤ π/4, so the error is the rounding of
//! the last operations: within about one unit in the last place of libm's (which is nearly
//! correctly rounded; the tests bound the difference). Every operation is a single IEEE one or a
//! fused multiply-add, so the AVX-512, AVX2 and portable builds give the same bits. Libm's
//! seven `sincos` calls were 15 % of the step with two obstacles; the lanes take one tenth of
//! that. |x| > [`LIMIT`] (where the two-word reduction would lose digits) and non-finite angles
//! go to libm, as does a processor without FMA (where `mul_add` would be a slow library call).

/// Lanes per kernel call.
const LANES: usize = 8;

/// Beyond this |x| (rad) the reduction's error would grow past an ulp of small results: libm.
pub const LIMIT: f64 = 1.0e5;

/// 1.5·2⁵²: adding it rounds to an integer, which then sits in the low bits of the mantissa.
const SHIFTER: f64 = 6_755_399_441_055_744.0;
const P1: f64 = std::f64::consts::FRAC_PI_2;
const P2: f64 = 6.123_233_995_736_766e-17;
const P3: f64 = -1.497_384_904_859_169_8e-33;

/// (−1)ʲ/(2j+1)!, j = 1…8.
const SIN: [f64; 8] = [
    -0.166_666_666_666_666_66,
    0.008_333_333_333_333_333,
    -0.000_198_412_698_412_698_4,
    2.755_731_922_398_589_3e-6,
    -2.505_210_838_544_172e-8,
    1.605_904_383_682_161_3e-10,
    -7.647_163_731_819_816e-13,
    2.811_457_254_345_520_6e-15,
];

/// (−1)ʲ/(2j)!, j = 1…8.
const COS: [f64; 8] = [
    -0.5,
    0.041_666_666_666_666_664,
    -0.001_388_888_888_888_889,
    2.480_158_730_158_73e-5,
    -2.755_731_922_398_589e-7,
    2.087_675_698_786_81e-9,
    -1.147_074_559_772_972_5e-11,
    4.779_477_332_387_385e-14,
];

/// Σ c[j]·zʲ by Horner's rule, fused.
#[inline(always)]
fn horner(z: f64, c: &[f64; 8]) -> f64 {
    let mut p = c[7];
    for &cj in c[..7].iter().rev() {
        p = p.mul_add(z, cj);
    }
    p
}

/// (sin x, cos x) for |x| ≤ [`LIMIT`] (other lanes are left to the caller).
#[inline(always)]
fn sin_cos_reduced(x: f64) -> (f64, f64) {
    let t = x.mul_add(std::f64::consts::FRAC_2_PI, SHIFTER);
    let k = t - SHIFTER;
    let quadrant = t.to_bits();
    // x − k·P₁ first (exact for moderate k), then the two small words together: −0 stays −0.
    let r = (-k).mul_add(P1, x) - k.mul_add(P3, k * P2);
    let z = r * r;
    // sin r has the sign of r (the product's sign would flip a zero's).
    let s = (r * z).mul_add(horner(z, &SIN), r).copysign(r);
    let c = z.mul_add(horner(z, &COS), 1.0);
    let (a, b) = if quadrant & 1 == 0 { (s, c) } else { (c, s) };
    // Sign bits: sin for k mod 4 ∈ {2, 3}, cos for k mod 4 ∈ {1, 2}.
    let sin = f64::from_bits(a.to_bits() ^ ((quadrant & 2) << 62));
    let cos = f64::from_bits(b.to_bits() ^ ((quadrant.wrapping_add(1) & 2) << 62));
    (sin, cos)
}

/// The kernel: every lane through [`sin_cos_reduced`] (a loop that LLVM vectorises), then libm
/// for the lanes out of its range.
#[inline(always)]
fn lanes(x: &[f64; LANES], sin: &mut [f64; LANES], cos: &mut [f64; LANES]) {
    for l in 0..LANES {
        (sin[l], cos[l]) = sin_cos_reduced(x[l]);
    }
    for l in 0..LANES {
        if x[l].is_nan() || x[l].abs() > LIMIT {
            (sin[l], cos[l]) = x[l].sin_cos();
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
fn lanes_avx512(x: &[f64; LANES], sin: &mut [f64; LANES], cos: &mut [f64; LANES]) {
    lanes(x, sin, cos);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn lanes_avx2(x: &[f64; LANES], sin: &mut [f64; LANES], cos: &mut [f64; LANES]) {
    lanes(x, sin, cos);
}

/// One chunk of up to eight angles (the rest of the lanes are zeros).
#[inline]
fn chunk(x: &[f64; LANES], sin: &mut [f64; LANES], cos: &mut [f64; LANES]) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx512() {
            // SAFETY: the processor has AVX-512F and FMA (checked just above).
            return unsafe { lanes_avx512(x, sin, cos) };
        }
        if crate::cpu::has_avx2() {
            // SAFETY: the processor has AVX2 and FMA (checked just above).
            return unsafe { lanes_avx2(x, sin, cos) };
        }
        for l in 0..LANES {
            (sin[l], cos[l]) = x[l].sin_cos();
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    lanes(x, sin, cos);
}

/// (sin xᵢ, cos xᵢ) of every angle.
pub fn sin_cos<const N: usize>(x: &[f64; N]) -> ([f64; N], [f64; N]) {
    let (mut sin, mut cos) = ([0.0; N], [0.0; N]);
    for start in (0..N).step_by(LANES) {
        let n = LANES.min(N - start);
        let mut lane_x = [0.0; LANES];
        let (mut lane_sin, mut lane_cos) = ([0.0; LANES], [0.0; LANES]);
        lane_x[..n].copy_from_slice(&x[start..start + n]);
        chunk(&lane_x, &mut lane_sin, &mut lane_cos);
        sin[start..start + n].copy_from_slice(&lane_sin[..n]);
        cos[start..start + n].copy_from_slice(&lane_cos[..n]);
    }
    (sin, cos)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Units in the last place of `reference` between the two (an ulp of 2⁻¹⁰²² at least).
    fn ulps(value: f64, reference: f64) -> f64 {
        let ulp = f64::from_bits(reference.abs().max(f64::MIN_POSITIVE).to_bits() + 1)
            - reference.abs().max(f64::MIN_POSITIVE);
        (value - reference).abs() / ulp
    }

    fn worst(xs: impl Iterator<Item = f64>) -> (f64, f64) {
        let xs: Vec<f64> = xs.collect();
        let mut worst = (0.0_f64, 0.0_f64);
        for chunk in xs.chunks(5) {
            let mut x = [0.0; 5];
            x[..chunk.len()].copy_from_slice(chunk);
            let (s, c) = sin_cos(&x);
            for i in 0..chunk.len() {
                let (ls, lc) = x[i].sin_cos();
                worst.0 = worst.0.max(ulps(s[i], ls));
                worst.1 = worst.1.max(ulps(c[i], lc));
            }
        }
        worst
    }

    #[test]
    fn within_an_ulp_of_libm_over_the_joint_range() {
        // 10⁶ angles over ±4π (joint angles with their offsets), and the reduction's edges.
        let n = 1_000_000;
        let span = (0..n).map(|i| {
            -4.0 * std::f64::consts::PI + 8.0 * std::f64::consts::PI * i as f64 / n as f64
        });
        let (s, c) = worst(span);
        eprintln!("over ±4π: sin {s} ulp, cos {c} ulp");
        assert!(s <= 1.0 && c <= 1.0, "sin {s} ulp, cos {c} ulp");
        let edges = (-16..=16).flat_map(|k| {
            let m = f64::from(k) * std::f64::consts::FRAC_PI_4;
            [m, m.next_up(), m.next_down(), m + 1e-9, m - 1e-9]
        });
        let (s, c) = worst(edges);
        assert!(s <= 1.0 && c <= 1.0, "edges: sin {s} ulp, cos {c} ulp");
    }

    #[test]
    fn large_angles_stay_accurate_and_beyond_the_limit_are_libm() {
        let (s, c) = worst((0..100_000).map(|i| -LIMIT + 2.0 * LIMIT * f64::from(i) / 1e5));
        eprintln!("over ±LIMIT: sin {s} ulp, cos {c} ulp");
        assert!(s <= 1.0 && c <= 1.0, "sin {s} ulp, cos {c} ulp");
        for x in [LIMIT * 1.5, -1e300, 1e18] {
            let (s, c) = sin_cos(&[x]);
            assert_eq!((s[0], c[0]), x.sin_cos());
        }
        let (s, c) = sin_cos(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]);
        assert!(s.iter().chain(&c).all(|v| v.is_nan()));
    }

    #[test]
    fn exact_at_zero_and_odd() {
        let (s, c) = sin_cos(&[0.0, -0.0, 1e-300]);
        assert_eq!(s[0].to_bits(), 0.0_f64.to_bits());
        assert_eq!(s[1].to_bits(), (-0.0_f64).to_bits());
        assert_eq!((s[2], c[0], c[2]), (1e-300, 1.0, 1.0));
        let xs: [f64; 9] = std::array::from_fn(|i| 0.37 * i as f64 - 1.1);
        let neg = xs.map(|x| -x);
        let (s, c) = sin_cos(&xs);
        let (sn, cn) = sin_cos(&neg);
        for i in 0..9 {
            assert_eq!(s[i], -sn[i]);
            assert_eq!(c[i], cn[i]);
        }
    }

    #[test]
    fn every_build_gives_the_same_bits() {
        let x: [f64; LANES] = std::array::from_fn(|i| 1.3 * i as f64 - 4.7);
        let (mut s, mut c) = ([0.0; LANES], [0.0; LANES]);
        lanes(&x, &mut s, &mut c);
        #[cfg(target_arch = "x86_64")]
        {
            let (mut s2, mut c2) = ([0.0; LANES], [0.0; LANES]);
            if crate::cpu::has_avx512() {
                // SAFETY: checked just above.
                unsafe { lanes_avx512(&x, &mut s2, &mut c2) };
                assert_eq!((s, c), (s2, c2));
            }
            if crate::cpu::has_avx2() {
                // SAFETY: checked just above.
                unsafe { lanes_avx2(&x, &mut s2, &mut c2) };
                assert_eq!((s, c), (s2, c2));
            }
        }
    }
}
