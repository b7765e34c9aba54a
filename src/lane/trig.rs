//! sin θ and cos θ of a whole joint vector at once, one angle per lane: the forward kinematics'
//! only transcendental functions, one body over the [`Lane`]s like the kernels.
//!
//! The method is the classic one (Cody–Waite reduction, minimax polynomials on [−π/4, π/4]):
//!
//! - n = round(θ·2/π); r = θ − n·π/2 as a double-double hi + lo, with π/2 in three parts
//!   P₁ + P₂ + P₃ (159 bits). r₁ = θ − n·P₁ is exact (one fused operation: the exact difference
//!   is a multiple of min(ulp θ, 2⁻⁵²) below 2 in magnitude, which a double holds); hi is
//!   r₁ − n·P₂ rounded, lo its exact error (a two-sum, n·P₂ with the exact error of the product)
//!   less n·P₃. |lo| ≪ |hi| however far r cancels below |θ| ≤ 10⁶, which is all the kernels
//!   need (hi is not renormalised: it is ready sooner).
//! - sin and cos of hi + lo by the minimax polynomials of fdlibm's `__kernel_sin` and
//!   `__kernel_cos` (Sun Microsystems, 1993: relative error below 2⁻⁵⁸ on the interval), lo
//!   entering to first order. The leading terms, which decide the rounding (hi + S₁·hi³ and
//!   1 − hi²/2), are summed as double-doubles with the exact errors of their products, the
//!   rest added to the low part; the quadrant (n mod 4) swaps and negates the two.
//! - |θ| < 2⁻²⁷ (±0 and subnormals among them) gives sin = θ and cos = 1, both correctly
//!   rounded; |θ| > 10⁶ (far past any joint's range, where the cancellation in θ − n·π/2 may
//!   need more of π/2 than three parts hold), ±∞ and NaN go to the standard library.
//!
//! Within 1 ulp of the exact value, and the correctly rounded one for about 99 % of angles (the
//! polynomials' own error decides the rest): tested against the C library, which is within 1 ulp
//! too and nearly always correctly rounded. Every operation is one IEEE operation per lane
//! (`mul_add` fused on every instance), so every instruction set gives the same bits, and they do
//! not depend on the platform's libm.

use super::{Lane, Simd, WIDTH, Wide, run};
use crate::cpu::isa;

/// π/2 rounded to a double (0x3FF921FB54442D18).
const PIO2_1: f64 = f64::from_bits(0x3FF9_21FB_5444_2D18);
/// π/2 − P₁ rounded (0x3C91A62633145C07).
const PIO2_2: f64 = f64::from_bits(0x3C91_A626_3314_5C07);
/// π/2 − P₁ − P₂ rounded (0xB91F1976B7ED8FBC); what remains is below 10⁻⁴⁹.
const PIO2_3: f64 = f64::from_bits(0xB91F_1976_B7ED_8FBC);
/// Adding and subtracting 1.5·2⁵² rounds a double below 2⁵¹ in magnitude to an integer (ties to
/// even).
const ROUNDER: f64 = 6_755_399_441_055_744.0;
/// Beyond this |θ| the standard library reduces (n ≤ 636,620 < 2²⁰ below it).
const REDUCED_UP_TO: f64 = 1.0e6;
/// Below this |θ|, sin θ rounds to θ and cos θ to 1.
const TINY: f64 = 1.0 / 134_217_728.0;

/// fdlibm's sine coefficients (the shortest decimals of its doubles): sin r ≈ r + r³·(S₁ +
/// r²·S₂ + … + r¹⁰·S₆).
const S: [f64; 6] = [
    -1.666_666_666_666_663_2e-1,
    8.333_333_333_322_49e-3,
    -1.984_126_982_985_795e-4,
    2.755_731_370_707_006_8e-6,
    -2.505_076_025_340_686_3e-8,
    1.589_690_995_211_55e-10,
];
/// fdlibm's cosine coefficients: cos r ≈ 1 − r²/2 + r⁴·(C₁ + r²·C₂ + … + r¹⁰·C₆).
const C: [f64; 6] = [
    4.166_666_666_666_66e-2,
    -1.388_888_888_887_411e-3,
    2.480_158_728_947_673e-5,
    -2.755_731_435_139_066_3e-7,
    2.087_572_321_298_175e-9,
    -1.135_964_755_778_819_5e-11,
];

/// (sin θᵢ, cos θᵢ) of every angle, on this process's instruction set.
pub(crate) fn sin_cos<const N: usize>(angles: &[f64; N]) -> ([f64; N], [f64; N]) {
    run(isa(), SinCos(angles))
}

/// The angles, for [`run`].
pub(crate) struct SinCos<'a, const N: usize>(pub(crate) &'a [f64; N]);

impl<const N: usize> Simd for SinCos<'_, N> {
    type Output = ([f64; N], [f64; N]);

    #[inline(always)]
    fn run<L: Lane>(self) -> Self::Output {
        let (mut sin, mut cos) = ([0.0; N], [0.0; N]);
        for start in (0..N).step_by(WIDTH) {
            let len = (N - start).min(WIDTH);
            let mut theta: Wide = [0.0; WIDTH];
            theta[..len].copy_from_slice(&self.0[start..start + len]);
            let (s, c) = lanes(L::load(&theta));
            let (s, c) = (s.store(), c.store());
            for l in 0..len {
                (sin[start + l], cos[start + l]) = if theta[l].abs() <= REDUCED_UP_TO {
                    (s[l], c[l])
                } else {
                    theta[l].sin_cos()
                };
            }
        }
        (sin, cos)
    }
}

/// sin and cos of every lane (meaningful for |θ| ≤ [`REDUCED_UP_TO`]; the module's docs).
#[inline(always)]
fn lanes<L: Lane>(theta: L) -> (L, L) {
    let splat = L::splat;
    let rounder = splat(ROUNDER);
    let n = theta
        .mul(splat(std::f64::consts::FRAC_2_PI))
        .add(rounder)
        .sub(rounder);
    // r = θ − n·π/2 = hi + lo (the module's docs).
    let r1 = n.mul_add(splat(-PIO2_1), theta);
    let (q, q_err) = two_product(n, splat(-PIO2_2));
    let (hi, hi_err) = two_sum(r1, q);
    let lo = n.mul_add(splat(-PIO2_3), hi_err.add(q_err));

    // z = hi² = z + z_lo exactly.
    let (z, z_lo) = two_product(hi, hi);
    let one = splat(1.0);
    let half = splat(0.5);

    // sin(hi + lo) = hi + S₁·hi³ + hi⁵·(S₂ + …) + lo·(1 − z/2): hi + S₁·hi³ (the terms that
    // decide the rounding) as a double-double, the rest added to its low part.
    let (u, u_lo) = two_product(hi, splat(S[0]));
    let (cube, cube_err) = two_product(u, z);
    let cube_lo = cube_err.add(u.mul(z_lo).add(u_lo.mul(z)));
    let (sum, sum_err) = two_sum(hi, cube);
    let tail = z.mul_add(splat(S[5]), splat(S[4]));
    let tail = z.mul_add(tail, splat(S[3]));
    let tail = z.mul_add(tail, splat(S[2]));
    let tail = z.mul_add(tail, splat(S[1]));
    let small = z.mul(z).mul(hi).mul(tail).add(lo.mul(one.sub(half.mul(z))));
    let sin = sum.add(sum_err.add(cube_lo).add(small));

    // cos(hi + lo) = 1 − z/2 − z_lo/2 − hi·lo + z²·(C₁ + …): w = 1 − z/2 and its exact
    // error, the rest added to it.
    let tail = z.mul_add(splat(C[5]), splat(C[4]));
    let tail = z.mul_add(tail, splat(C[3]));
    let tail = z.mul_add(tail, splat(C[2]));
    let tail = z.mul_add(tail, splat(C[1]));
    let tail = z.mul_add(tail, splat(C[0]));
    let half_z = half.mul(z);
    let w = one.sub(half_z);
    let w_err = one.sub(w).sub(half_z);
    let cos = w.add(
        w_err
            .sub(half.mul(z_lo))
            .add(z.mul(z).mul(tail).sub(hi.mul(lo))),
    );

    // n mod 4 as m = n − 4·round(n/4) ∈ {−2, …, 2}.
    let m = n
        .mul(splat(0.25))
        .add(rounder)
        .sub(rounder)
        .mul_add(splat(-4.0), n);
    let is = |k: f64| m.eq(splat(k));
    let odd = L::or(is(1.0), is(-1.0));
    let (s, c) = (L::select(odd, cos, sin), L::select(odd, sin, cos));
    let minus = splat(-1.0);
    let s = L::select(L::or(is(2.0), L::or(is(-2.0), is(-1.0))), s.mul(minus), s);
    let c = L::select(L::or(is(1.0), L::or(is(2.0), is(-2.0))), c.mul(minus), c);

    let tiny = L::and(theta.lt(splat(TINY)), theta.gt(splat(-TINY)));
    (L::select(tiny, theta, s), L::select(tiny, one, c))
}

/// a·b as its rounded value and the exact error of the rounding (one fused operation).
#[inline(always)]
fn two_product<L: Lane>(a: L, b: L) -> (L, L) {
    let p = a.mul(b);
    (p, a.mul_add(b, L::splat(0.0).sub(p)))
}

/// a + b as its rounded value and the exact error of the rounding (Knuth's two-sum).
#[inline(always)]
fn two_sum<L: Lane>(a: L, b: L) -> (L, L) {
    let s = a.add(b);
    let back = s.sub(a);
    (s, a.sub(s.sub(back)).add(b.sub(back)))
}

#[cfg(test)]
mod tests;
