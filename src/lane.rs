//! The lane abstraction of the SIMD kernels: eight f64 lanes ([`WIDTH`]) and the few operations
//! the kernels need, implemented once per instruction set, so that every kernel is one generic
//! body compiled for each: min S over points ([`crate::geometry`]'s `wide::kernel`) and the
//! joints' sines and cosines ([`sin_cos`], module `trig`).
//!
//! Instances: [`Portable`] (an array; the compiler vectorises it for the baseline, SSE2 on
//! x86-64 and NEON on aarch64), and on x86-64 `Avx2` (two 256-bit registers) and `Avx512` (one
//! 512-bit register). [`run`] calls a [`Simd`] operation's body compiled for the chosen
//! [`Isa`]: the body and every lane operation are `#[inline(always)]`, so they are inlined into
//! a function with the instruction set's target features and compiled with them.
//!
//! Every operation is one IEEE operation per lane, the same on every instance (no contraction:
//! `mul_add` is the fused multiply-add, exactly rounded everywhere; `min` is the x86 minimum,
//! the second operand where either is NaN), so every instance gives the same bits.

use crate::cpu::Isa;

/// Lanes of a kernel register (eight f64 fill one AVX-512 register).
pub(crate) const WIDTH: usize = 8;

/// One f64 per lane, in memory.
pub(crate) type Wide = [f64; WIDTH];

/// Eight f64 lanes.
///
/// # Safety
///
/// An implementation may use instructions that the baseline lacks: its operations run only in
/// the body of a [`Simd`] operation that [`run`] started for the instruction set it needs (which
/// [`Isa`] only names when the processor has it).
pub(crate) unsafe trait Lane: Copy {
    /// A lane-wise condition.
    type Mask: Copy;
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// The lanes from memory.
    fn load(w: &Wide) -> Self;
    /// The lanes to memory.
    fn store(self) -> Wide;
    /// self + b.
    fn add(self, b: Self) -> Self;
    /// self − b.
    fn sub(self, b: Self) -> Self;
    /// self · b.
    fn mul(self, b: Self) -> Self;
    /// self / b.
    fn div(self, b: Self) -> Self;
    /// self · b + c, fused (rounded once).
    fn mul_add(self, b: Self, c: Self) -> Self;
    /// self where self < b, else b (so b where either is NaN).
    fn min(self, b: Self) -> Self;
    /// self < b (false where either is NaN).
    fn lt(self, b: Self) -> Self::Mask;
    /// self > b (false where either is NaN).
    fn gt(self, b: Self) -> Self::Mask;
    /// self = b (false where either is NaN).
    fn eq(self, b: Self) -> Self::Mask;
    /// self ≥ b (false where either is NaN).
    fn ge(self, b: Self) -> Self::Mask;
    /// Not self ≥ b (true where either is NaN).
    fn not_ge(self, b: Self) -> Self::Mask;
    /// Not self > b (true where either is NaN).
    fn not_gt(self, b: Self) -> Self::Mask;
    /// Both conditions.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Either condition.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Whether the condition holds in some lane.
    fn any(m: Self::Mask) -> bool;
    /// a where `m`, else b.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// An estimate of 1/self with a relative error below 2⁻¹⁴, where the instruction set has
    /// one (the kernels then bound a division before doing it); `None` elsewhere.
    #[inline(always)]
    fn recip_estimate(self) -> Option<Self> {
        None
    }
    /// Eight rows of seven f64 (a pose each) transposed: lane l of output k is `rows[l][k]`.
    #[allow(clippy::needless_range_loop)]
    #[inline(always)]
    fn transposed(rows: &[&[f64; 7]; WIDTH]) -> [Self; 7] {
        let mut columns = [[0.0; WIDTH]; 7];
        for l in 0..WIDTH {
            for k in 0..7 {
                columns[k][l] = rows[l][k];
            }
        }
        let mut out = [Self::splat(0.0); 7];
        for k in 0..7 {
            out[k] = Self::load(&columns[k]);
        }
        out
    }
    /// `f` of each lane of `self` and `b`.
    #[inline(always)]
    fn zip_map(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        let (a, b) = (self.store(), b.store());
        Self::load(&std::array::from_fn(|l| f(a[l], b[l])))
    }
}

/// An operation whose body is generic over the lanes, for [`run`].
pub(crate) trait Simd {
    /// What it gives.
    type Output;
    /// The body (`#[inline(always)]`, so that it is compiled for the instruction set).
    fn run<L: Lane>(self) -> Self::Output;
}

/// `op`'s body on the instruction set `isa`.
#[inline(always)]
pub(crate) fn run<S: Simd>(isa: Isa, op: S) -> S::Output {
    match isa {
        Isa::Portable => op.run::<Portable>(),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Isa` names AVX2 only where the processor has it.
        Isa::Avx2 => unsafe { x86::run_avx2(op) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: an `Isa` names AVX-512 only where the processor has it.
        Isa::Avx512 => unsafe { x86::run_avx512(op) },
    }
}

/// The lanes as an array (each operation a loop over it).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Portable(Wide);

impl Portable {
    #[inline(always)]
    fn zip(self, b: Self, f: impl Fn(f64, f64) -> f64) -> Self {
        Portable(std::array::from_fn(|l| f(self.0[l], b.0[l])))
    }

    #[inline(always)]
    fn test(self, b: Self, f: impl Fn(f64, f64) -> bool) -> [bool; WIDTH] {
        std::array::from_fn(|l| f(self.0[l], b.0[l]))
    }
}

// SAFETY: baseline operations only.
unsafe impl Lane for Portable {
    type Mask = [bool; WIDTH];

    #[inline(always)]
    fn splat(x: f64) -> Self {
        Portable([x; WIDTH])
    }
    #[inline(always)]
    fn load(w: &Wide) -> Self {
        Portable(*w)
    }
    #[inline(always)]
    fn store(self) -> Wide {
        self.0
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        self.zip(b, |x, y| x + y)
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        self.zip(b, |x, y| x - y)
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        self.zip(b, |x, y| x * y)
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        self.zip(b, |x, y| x / y)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        Portable(std::array::from_fn(|l| self.0[l].mul_add(b.0[l], c.0[l])))
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        self.zip(b, |x, y| if x < y { x } else { y })
    }
    #[inline(always)]
    fn lt(self, b: Self) -> Self::Mask {
        self.test(b, |x, y| x < y)
    }
    #[inline(always)]
    fn gt(self, b: Self) -> Self::Mask {
        self.test(b, |x, y| x > y)
    }
    #[inline(always)]
    fn eq(self, b: Self) -> Self::Mask {
        self.test(b, |x, y| x == y)
    }
    #[inline(always)]
    fn ge(self, b: Self) -> Self::Mask {
        self.test(b, |x, y| x >= y)
    }
    // The negation is the point: true where either is NaN.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    #[inline(always)]
    fn not_ge(self, b: Self) -> Self::Mask {
        self.test(b, |x, y| !(x >= y))
    }
    // The negation is the point: true where either is NaN.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    #[inline(always)]
    fn not_gt(self, b: Self) -> Self::Mask {
        self.test(b, |x, y| !(x > y))
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        std::array::from_fn(|l| a[l] & b[l])
    }
    #[inline(always)]
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        std::array::from_fn(|l| a[l] | b[l])
    }
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        m.iter().fold(false, |a, &b| a | b)
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        Portable(std::array::from_fn(|l| if m[l] { a.0[l] } else { b.0[l] }))
    }
}

mod trig;
pub(crate) use trig::sin_cos;

#[cfg(target_arch = "x86_64")]
mod x86;
