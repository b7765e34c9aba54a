//! The x86-64 instances of [`Lane`]: AVX2 (two 256-bit registers) and AVX-512 (one).
//!
//! Their operations call the intrinsics unsafely: by [`Lane`]'s contract they run only inside
//! [`run_avx2`] or [`run_avx512`], which have the features and were entered after detection.

use super::{Lane, Simd, WIDTH, Wide};
use std::arch::x86_64::*;

/// `op`'s body compiled for AVX2 and FMA.
///
/// # Safety
///
/// The processor has AVX2 and FMA.
#[target_feature(enable = "avx2,fma")]
pub(super) unsafe fn run_avx2<S: Simd>(op: S) -> S::Output {
    op.run::<Avx2>()
}

/// `op`'s body compiled for AVX-512F, AVX-512DQ and FMA.
///
/// # Safety
///
/// The processor has AVX-512F, AVX-512DQ and FMA.
#[target_feature(enable = "avx512f,avx512dq,fma")]
pub(super) unsafe fn run_avx512<S: Simd>(op: S) -> S::Output {
    op.run::<Avx512>()
}

/// Eight lanes in two AVX2 registers (lanes 0–3, 4–7).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Avx2([__m256d; 2]);

/// The intrinsic `f` on each half of `a` and `b` (written out: intrinsics called through a
/// closure are left as calls).
macro_rules! halves {
    ($f:ident, $a:expr, $b:expr) => {{
        let (a, b) = ($a, $b);
        // SAFETY: `Lane`'s contract (the module's docs).
        unsafe { Avx2([$f(a.0[0], b.0[0]), $f(a.0[1], b.0[1])]) }
    }};
}

/// The AVX2 comparison `P` of each half (all ones where true).
macro_rules! cmp256 {
    ($a:expr, $b:expr, $p:ident) => {{
        let (a, b) = ($a, $b);
        // SAFETY: `Lane`'s contract (the module's docs).
        unsafe {
            Avx2([
                _mm256_cmp_pd::<$p>(a.0[0], b.0[0]),
                _mm256_cmp_pd::<$p>(a.0[1], b.0[1]),
            ])
        }
    }};
}

// SAFETY: AVX2 and FMA instructions, run only under `run_avx2` (the module's docs).
unsafe impl Lane for Avx2 {
    type Mask = Avx2;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: the module's docs.
        let v = unsafe { _mm256_set1_pd(x) };
        Avx2([v, v])
    }
    #[inline(always)]
    fn load(w: &Wide) -> Self {
        // SAFETY: `w` holds eight f64; the module's docs.
        unsafe {
            Avx2([
                _mm256_loadu_pd(w.as_ptr()),
                _mm256_loadu_pd(w.as_ptr().add(4)),
            ])
        }
    }
    #[inline(always)]
    fn store(self) -> Wide {
        let mut out = [0.0; WIDTH];
        // SAFETY: `out` holds eight f64; the module's docs.
        unsafe {
            _mm256_storeu_pd(out.as_mut_ptr(), self.0[0]);
            _mm256_storeu_pd(out.as_mut_ptr().add(4), self.0[1]);
        }
        out
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        halves!(_mm256_add_pd, self, b)
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        halves!(_mm256_sub_pd, self, b)
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        halves!(_mm256_mul_pd, self, b)
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        halves!(_mm256_div_pd, self, b)
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        // SAFETY: the module's docs.
        unsafe {
            Avx2([
                _mm256_fmadd_pd(self.0[0], b.0[0], c.0[0]),
                _mm256_fmadd_pd(self.0[1], b.0[1], c.0[1]),
            ])
        }
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        halves!(_mm256_min_pd, self, b)
    }
    #[inline(always)]
    fn lt(self, b: Self) -> Self::Mask {
        cmp256!(self, b, _CMP_LT_OQ)
    }
    #[inline(always)]
    fn gt(self, b: Self) -> Self::Mask {
        cmp256!(self, b, _CMP_GT_OQ)
    }
    #[inline(always)]
    fn eq(self, b: Self) -> Self::Mask {
        cmp256!(self, b, _CMP_EQ_OQ)
    }
    #[inline(always)]
    fn ge(self, b: Self) -> Self::Mask {
        cmp256!(self, b, _CMP_GE_OQ)
    }
    #[inline(always)]
    fn not_ge(self, b: Self) -> Self::Mask {
        cmp256!(self, b, _CMP_NGE_UQ)
    }
    #[inline(always)]
    fn not_gt(self, b: Self) -> Self::Mask {
        cmp256!(self, b, _CMP_NGT_UQ)
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        halves!(_mm256_and_pd, a, b)
    }
    #[inline(always)]
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        halves!(_mm256_or_pd, a, b)
    }
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        // SAFETY: the module's docs.
        unsafe { _mm256_movemask_pd(_mm256_or_pd(m.0[0], m.0[1])) != 0 }
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        // SAFETY: the module's docs.
        unsafe {
            Avx2([
                _mm256_blendv_pd(b.0[0], a.0[0], m.0[0]),
                _mm256_blendv_pd(b.0[1], a.0[1], m.0[1]),
            ])
        }
    }
    /// Per half (rows 0–3, rows 4–7): f64 0–3 and f64 3–6 of each row in a register, each
    /// group transposed 4 × 4.
    #[inline(always)]
    fn transposed(rows: &[&[f64; 7]; WIDTH]) -> [Self; 7] {
        // SAFETY: the loads read f64 0–3 and 3–6 of each row's seven; the module's docs.
        unsafe {
            let zero = _mm256_setzero_pd();
            let mut out = [Avx2([zero; 2]); 7];
            for half in 0..2 {
                let (mut head, mut tail) = ([zero; 4], [zero; 4]);
                for r in 0..4 {
                    let row = rows[4 * half + r].as_ptr();
                    head[r] = _mm256_loadu_pd(row);
                    tail[r] = _mm256_loadu_pd(row.add(3));
                }
                let [c0, c1, c2, c3] = transpose4(head);
                let [_, c4, c5, c6] = transpose4(tail);
                for (lane, column) in out.iter_mut().zip([c0, c1, c2, c3, c4, c5, c6]) {
                    lane.0[half] = column;
                }
            }
            out
        }
    }
}

/// The 4 × 4 transposition of four rows: pairs of rows within 128-bit halves, then the halves.
#[inline(always)]
fn transpose4(r: [__m256d; 4]) -> [__m256d; 4] {
    // SAFETY: the module's docs.
    unsafe {
        let (even01, odd01) = (
            _mm256_unpacklo_pd(r[0], r[1]),
            _mm256_unpackhi_pd(r[0], r[1]),
        );
        let (even23, odd23) = (
            _mm256_unpacklo_pd(r[2], r[3]),
            _mm256_unpackhi_pd(r[2], r[3]),
        );
        [
            _mm256_permute2f128_pd::<0x20>(even01, even23),
            _mm256_permute2f128_pd::<0x20>(odd01, odd23),
            _mm256_permute2f128_pd::<0x31>(even01, even23),
            _mm256_permute2f128_pd::<0x31>(odd01, odd23),
        ]
    }
}

/// Eight lanes in one AVX-512 register.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Avx512(__m512d);

// SAFETY: AVX-512F, AVX-512DQ and FMA instructions, run only under `run_avx512` (the module's
// docs).
unsafe impl Lane for Avx512 {
    type Mask = __mmask8;

    #[inline(always)]
    fn splat(x: f64) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_set1_pd(x) })
    }
    #[inline(always)]
    fn load(w: &Wide) -> Self {
        // SAFETY: `w` holds eight f64; the module's docs.
        Avx512(unsafe { _mm512_loadu_pd(w.as_ptr()) })
    }
    #[inline(always)]
    fn store(self) -> Wide {
        let mut out = [0.0; WIDTH];
        // SAFETY: `out` holds eight f64; the module's docs.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), self.0) };
        out
    }
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_add_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_sub_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_mul_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_div_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn mul_add(self, b: Self, c: Self) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_fmadd_pd(self.0, b.0, c.0) })
    }
    #[inline(always)]
    fn min(self, b: Self) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_min_pd(self.0, b.0) })
    }
    #[inline(always)]
    fn lt(self, b: Self) -> Self::Mask {
        // SAFETY: the module's docs.
        unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn gt(self, b: Self) -> Self::Mask {
        // SAFETY: the module's docs.
        unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn eq(self, b: Self) -> Self::Mask {
        // SAFETY: the module's docs.
        unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn ge(self, b: Self) -> Self::Mask {
        // SAFETY: the module's docs.
        unsafe { _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn not_ge(self, b: Self) -> Self::Mask {
        // SAFETY: the module's docs.
        unsafe { _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn not_gt(self, b: Self) -> Self::Mask {
        // SAFETY: the module's docs.
        unsafe { _mm512_cmp_pd_mask::<_CMP_NGT_UQ>(self.0, b.0) }
    }
    #[inline(always)]
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        a & b
    }
    #[inline(always)]
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        a | b
    }
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        m != 0
    }
    #[inline(always)]
    fn select(m: Self::Mask, a: Self, b: Self) -> Self {
        // SAFETY: the module's docs.
        Avx512(unsafe { _mm512_mask_blend_pd(m, b.0, a.0) })
    }
    #[inline(always)]
    fn recip_estimate(self) -> Option<Self> {
        // SAFETY: the module's docs.
        Some(Avx512(unsafe { _mm512_rcp14_pd(self.0) }))
    }
    /// A row per register (masked to its seven f64), then an 8 × 8 transposition in three
    /// rounds: pairs of rows within 128-bit blocks, blocks across pairs, blocks across halves.
    #[inline(always)]
    fn transposed(rows: &[&[f64; 7]; WIDTH]) -> [Self; 7] {
        // SAFETY: the load reads the row's seven f64 only (the eighth is masked off and cannot
        // fault); the module's docs.
        unsafe {
            let mut r = [_mm512_setzero_pd(); WIDTH];
            for (register, row) in r.iter_mut().zip(rows) {
                *register = _mm512_maskz_loadu_pd(0x7f, row.as_ptr());
            }
            // Rows (2m, 2m + 1): columns 0, 2, 4, 6 in `even[m]` and 1, 3, 5, 7 in `odd[m]`,
            // a column per 128-bit block. (No closures: they would be compiled without this
            // function's target features.)
            let mut even = [_mm512_setzero_pd(); 4];
            let mut odd = [_mm512_setzero_pd(); 4];
            for m in 0..4 {
                even[m] = _mm512_unpacklo_pd(r[2 * m], r[2 * m + 1]);
                odd[m] = _mm512_unpackhi_pd(r[2 * m], r[2 * m + 1]);
            }
            // Rows 0–3 and rows 4–7: columns c and c + 4 (blocks 0 and 2), c + 2 and c + 6
            // (blocks 1 and 3).
            let (c04, c26) = (blocks::<0x88>(&even), blocks::<0xdd>(&even));
            let (c15, c37) = (blocks::<0x88>(&odd), blocks::<0xdd>(&odd));
            // The same across the halves: column c, then c + 4.
            [
                _mm512_shuffle_f64x2::<0x88>(c04[0], c04[1]),
                _mm512_shuffle_f64x2::<0x88>(c15[0], c15[1]),
                _mm512_shuffle_f64x2::<0x88>(c26[0], c26[1]),
                _mm512_shuffle_f64x2::<0x88>(c37[0], c37[1]),
                _mm512_shuffle_f64x2::<0xdd>(c04[0], c04[1]),
                _mm512_shuffle_f64x2::<0xdd>(c15[0], c15[1]),
                _mm512_shuffle_f64x2::<0xdd>(c26[0], c26[1]),
            ]
            .map(Avx512)
        }
    }
}

/// 128-bit blocks 0 and 2 (`B` = 0x88) or 1 and 3 (0xdd) of `v[0]` then `v[1]`, and of `v[2]`
/// then `v[3]`.
#[inline(always)]
fn blocks<const B: i32>(v: &[__m512d; 4]) -> [__m512d; 2] {
    // SAFETY: the module's docs.
    unsafe {
        [
            _mm512_shuffle_f64x2::<B>(v[0], v[1]),
            _mm512_shuffle_f64x2::<B>(v[2], v[3]),
        ]
    }
}
