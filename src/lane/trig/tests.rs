use super::*;
use crate::cpu::Isa;
use proptest::prelude::*;

/// Steps between two doubles of the same sign (0 for the same bits).
fn ulps(a: f64, b: f64) -> u64 {
    assert_eq!(
        a.is_sign_negative(),
        b.is_sign_negative(),
        "{a:e} against {b:e}"
    );
    a.to_bits().abs_diff(b.to_bits())
}

/// (sin, cos) of every angle on every instruction set the processor runs, which must agree to
/// the bit.
fn everywhere(angles: &[f64]) -> Vec<(f64, f64)> {
    let mut out = Vec::with_capacity(angles.len());
    for chunk in angles.chunks(WIDTH) {
        let mut theta = [0.0; WIDTH];
        theta[..chunk.len()].copy_from_slice(chunk);
        let (s, c) = run(Isa::Portable, SinCos(&theta));
        for isa in Isa::supported() {
            let (si, ci) = run(isa, SinCos(&theta));
            for l in 0..WIDTH {
                assert_eq!(
                    (si[l].to_bits(), ci[l].to_bits()),
                    (s[l].to_bits(), c[l].to_bits()),
                    "{isa:?} at {:e}",
                    theta[l]
                );
            }
        }
        out.extend(s.into_iter().zip(c).take(chunk.len()));
    }
    out
}

/// The largest distance from the C library's sin and cos, in ulps, and the share of angles where
/// either differs at all.
fn against_libm(angles: &[f64]) -> (u64, f64) {
    let (mut worst, mut differ) = (0, 0);
    for (theta, (s, c)) in angles.iter().zip(everywhere(angles)) {
        let (ls, lc) = (theta.sin(), theta.cos());
        let d = ulps(s, ls).max(ulps(c, lc));
        worst = worst.max(d);
        differ += usize::from(d > 0);
    }
    (worst, differ as f64 / angles.len() as f64)
}

/// A small deterministic generator of doubles in [lo, hi).
fn uniform(seed: u64, count: usize, lo: f64, hi: f64) -> Vec<f64> {
    let mut x = seed;
    (0..count)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            lo + (hi - lo) * ((x >> 11) as f64 / (1u64 << 53) as f64)
        })
        .collect()
}

#[test]
fn within_an_ulp_of_the_c_library_over_joint_ranges() {
    for (lo, hi) in [(-4.0, 4.0), (-40.0, 40.0), (-REDUCED_UP_TO, REDUCED_UP_TO)] {
        let (worst, differ) = against_libm(&uniform(7, 200_000, lo, hi));
        assert!(worst <= 1, "[{lo}, {hi}): {worst} ulps");
        // Both are within an ulp of the exact value, and nearly always the correctly rounded one.
        assert!(differ < 0.03, "[{lo}, {hi}): {differ} differ");
    }
}

#[test]
fn within_an_ulp_next_to_the_multiples_of_a_right_angle() {
    // Where r = θ − n·π/2 cancels: the doubles next to n·π/2 (every n to 2,000, then sparser up
    // to the reduction's limit), where one of sin and cos is tiny and needs every bit of the
    // reduction.
    let mut angles = Vec::new();
    let mut n = 1.0f64;
    while n * std::f64::consts::FRAC_PI_2 < REDUCED_UP_TO {
        let at = n * std::f64::consts::FRAC_PI_2;
        let mut x = at;
        for _ in 0..4 {
            angles.extend([x, -x]);
            x = f64::from_bits(x.to_bits() + 1);
        }
        x = at;
        for _ in 0..4 {
            x = f64::from_bits(x.to_bits() - 1);
            angles.extend([x, -x]);
        }
        n = if n < 2000.0 {
            n + 1.0
        } else {
            (n * 1.37).ceil()
        };
    }
    let (worst, _) = against_libm(&angles);
    assert!(worst <= 1, "{worst} ulps");
    // And sin π rounds to 1.2246467991473532e-16 (the exact sin of the double nearest π).
    let (s, c) = sin_cos(&[std::f64::consts::PI]);
    assert_eq!((s[0], c[0]), (1.2246467991473532e-16, -1.0));
}

#[test]
fn small_and_special_angles() {
    let tiny = [
        0.0,
        -0.0,
        f64::MIN_POSITIVE,
        -f64::MIN_POSITIVE / 8.0,
        1e-300,
        TINY,
        -TINY,
        f64::from_bits(TINY.to_bits() - 1),
        f64::from_bits(TINY.to_bits() + 1),
    ];
    let got = everywhere(&tiny);
    for (theta, (s, c)) in tiny.iter().zip(&got) {
        assert_eq!(s.to_bits(), theta.sin().to_bits(), "sin {theta:e}");
        assert_eq!(c.to_bits(), theta.cos().to_bits(), "cos {theta:e}");
    }
    // Past the reduction's limit and the non-finite: the standard library's own.
    let far = [
        REDUCED_UP_TO,
        -REDUCED_UP_TO,
        f64::from_bits(REDUCED_UP_TO.to_bits() + 1),
        1e7,
        -3e15,
        1e300,
        f64::MAX,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
    ];
    let (s, c) = sin_cos(&far);
    for (i, theta) in far.iter().enumerate() {
        let (ls, lc) = theta.sin_cos();
        if theta.is_finite() {
            assert!(ulps(s[i], ls).max(ulps(c[i], lc)) <= 1, "{theta:e}");
        } else {
            assert!(s[i].is_nan() && c[i].is_nan(), "{theta:e}");
        }
    }
}

#[test]
fn any_number_of_angles() {
    // A chunk of eight, and what is left in a second one.
    let angles: [f64; 12] = std::array::from_fn(|i| 0.7 * i as f64 - 3.0);
    let (s, c) = sin_cos(&angles);
    for i in 0..12 {
        let (ls, lc) = angles[i].sin_cos();
        assert!(ulps(s[i], ls).max(ulps(c[i], lc)) <= 1, "{}", angles[i]);
    }
    assert_eq!(sin_cos(&[]), ([], []));
}

proptest! {
    #[test]
    fn sin_squared_plus_cos_squared_is_one(theta in -REDUCED_UP_TO..REDUCED_UP_TO) {
        let (s, c) = sin_cos(&[theta]);
        prop_assert!((s[0] * s[0] + c[0] * c[0] - 1.0).abs() <= 4.0 * f64::EPSILON);
        // Odd and even, to the bit.
        let (sn, cn) = sin_cos(&[-theta]);
        prop_assert_eq!((sn[0].to_bits(), cn[0].to_bits()), ((-s[0]).to_bits(), c[0].to_bits()));
    }
}
