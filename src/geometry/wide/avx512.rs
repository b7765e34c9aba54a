//! The AVX-512 kernels of [`super`]: batched and point-major.

use super::{
    Batch, CONE_PARAMS, CodedPoint, Isometry3, Kind, Placement, SlotLanes, TERM_CAP, Vector3,
    WIDTH, Wide,
};
use std::arch::x86_64::*;

#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn load(w: &Wide) -> __m512d {
    // SAFETY: `w` holds WIDTH = 8 f64.
    unsafe { _mm512_loadu_pd(w.as_ptr()) }
}

/// `load` of every lane array (written as a loop: through `map`'s closure the loads were
/// left as calls).
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn loads<const K: usize>(w: &[Wide; K]) -> [__m512d; K] {
    let mut out = [_mm512_setzero_pd(); K];
    for k in 0..K {
        out[k] = load(&w[k]);
    }
    out
}

/// a − b per coordinate.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn sub3(a: &[__m512d; 3], b: &[__m512d; 3]) -> [__m512d; 3] {
    [
        _mm512_sub_pd(a[0], b[0]),
        _mm512_sub_pd(a[1], b[1]),
        _mm512_sub_pd(a[2], b[2]),
    ]
}

#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn store(v: __m512d) -> Wide {
    let mut out: Wide = [0.0; WIDTH];
    // SAFETY: `out` holds WIDTH = 8 f64.
    unsafe { _mm512_storeu_pd(out.as_mut_ptr(), v) };
    out
}

#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn store_i64(v: __m512i) -> [i64; WIDTH] {
    let mut out = [0; WIDTH];
    // SAFETY: `out` holds WIDTH = 8 i64.
    unsafe { _mm512_storeu_epi64(out.as_mut_ptr(), v) };
    out
}

/// (min S, code) of a batch: [`super::batch_min_kernel`] in AVX-512 intrinsics, the same
/// operations in the same order (LLVM turns the lane loops' selects into mask shuffles, so
/// it is written out here), with the single-primitive sphere, cylinder and cuboid batches
/// and the cylinder + cone stack compiled for their structure.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn batch_min(
    batch: &Batch,
    poses: &[Isometry3<f64>],
    points: &[CodedPoint],
) -> (__m512d, __m512d) {
    let (q, c) = super::gather_poses_avx512(batch, poses);
    if batch.ball {
        return ball(&c, &batch.slots[0].1, points);
    }
    let r = rotation(&q);
    match batch.slots.as_slice() {
        [(slot, lanes)] if slot.placement == Placement::Origin => match slot.kind {
            Kind::Superquadric([2, 2, 2]) => single::<2, 2, 2>(&r, &c, lanes, points),
            Kind::Superquadric([2, 2, 8]) => single::<2, 2, 8>(&r, &c, lanes, points),
            Kind::Superquadric([8, 8, 8]) => single::<8, 8, 8>(&r, &c, lanes, points),
            _ => general(batch, &r, &c, points),
        },
        [(base, base_lanes), (top, top_lanes)] if super::is_cylinder_cone(base, top) => {
            cylinder_cone(&r, &c, base_lanes, top_lanes, points)
        }
        _ => general(batch, &r, &c, points),
    }
}

/// nalgebra's `UnitQuaternion::to_rotation_matrix`, lane-wise; entry (i, j) at 3i + j.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn rotation(q: &[__m512d; 4]) -> [__m512d; 9] {
    let [i, j, k, w] = *q;
    let two = _mm512_set1_pd(2.0);
    let (mul, add, sub) = (_mm512_mul_pd, _mm512_add_pd, _mm512_sub_pd);
    let (ww, ii, jj, kk) = (mul(w, w), mul(i, i), mul(j, j), mul(k, k));
    let (ij, wk, wj) = (
        mul(mul(i, j), two),
        mul(mul(w, k), two),
        mul(mul(w, j), two),
    );
    let (ik, jk, wi) = (
        mul(mul(i, k), two),
        mul(mul(j, k), two),
        mul(mul(w, i), two),
    );
    [
        sub(sub(add(ww, ii), jj), kk),
        sub(ij, wk),
        add(wj, ik),
        add(wk, ij),
        sub(add(sub(ww, ii), jj), kk),
        sub(jk, wi),
        sub(ik, wj),
        add(wi, jk),
        add(sub(sub(ww, ii), jj), kk),
    ]
}

/// Rᵀ(x − t), R's entry (i, j) at 3i + j: [`super::super::inverse_transform`] lane-wise.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn transform(r: &[__m512d; 9], t: &[__m512d; 3], x: &[__m512d; 3]) -> [__m512d; 3] {
    let [dx, dy, dz] = sub3(x, t);
    // Written out: through a closure the intrinsics were left as calls.
    [
        _mm512_fmadd_pd(r[6], dz, _mm512_fmadd_pd(r[3], dy, _mm512_mul_pd(r[0], dx))),
        _mm512_fmadd_pd(r[7], dz, _mm512_fmadd_pd(r[4], dy, _mm512_mul_pd(r[1], dx))),
        _mm512_fmadd_pd(r[8], dz, _mm512_fmadd_pd(r[5], dy, _mm512_mul_pd(r[2], dx))),
    ]
}

/// [`super::super::clamped`] lane-wise: min(sum, cap) − 1 (a NaN sum gives the cap, as
/// `f64::min` does: the instruction returns its second operand then).
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn clamped(sum: __m512d) -> __m512d {
    _mm512_sub_pd(
        _mm512_min_pd(sum, _mm512_set1_pd(TERM_CAP)),
        _mm512_set1_pd(1.0),
    )
}

/// The point in every lane.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn broadcast(p: &Vector3<f64>) -> [__m512d; 3] {
    [
        _mm512_set1_pd(p.x),
        _mm512_set1_pd(p.y),
        _mm512_set1_pd(p.z),
    ]
}

/// A point's code of primitive `j` (0 or 1) in every lane.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn code(p: &CodedPoint, j: usize) -> __m512d {
    _mm512_set1_pd(p.codes[j])
}

/// encode(point, 0) for the eight points of chunk `index` of the point-major kernels, lane by
/// lane.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn chunk_codes(index: usize) -> __m512d {
    let lane_points = _mm512_set_pd(7.0, 6.0, 5.0, 4.0, 3.0, 2.0, 1.0, 0.0);
    let first = _mm512_set1_pd((index * WIDTH) as f64);
    _mm512_mul_pd(
        _mm512_add_pd(first, lane_points),
        _mm512_set1_pd(super::PRIMITIVE_CODES),
    )
}

/// A superquadric slot's 1/h per axis.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn inv_h(lanes: &SlotLanes) -> [__m512d; 3] {
    [
        load(&lanes.params[0]),
        load(&lanes.params[1]),
        load(&lanes.params[2]),
    ]
}

/// (best, code) ← (here, here_code) in the lanes where here < best (ties keep the earlier).
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn keep_least(best: &mut __m512d, code: &mut __m512d, here: __m512d, here_code: __m512d) {
    let better = _mm512_cmp_pd_mask::<_CMP_LT_OQ>(here, *best);
    *best = _mm512_mask_blend_pd(better, *best, here);
    *code = _mm512_mask_blend_pd(better, *code, here_code);
}

/// |t|^e for t = u·inv_h: [`super::super::power`] lane-wise (t² = |t|² exactly);
/// e ∈ {2, 4, 6, 8}.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn term(u: __m512d, inv_h: __m512d, e: u8) -> __m512d {
    let mul = _mm512_mul_pd;
    let t = mul(u, inv_h);
    let a2 = mul(t, t);
    match e {
        2 => a2,
        4 => mul(a2, a2),
        6 => mul(mul(a2, a2), a2),
        _ => {
            let a4 = mul(a2, a2);
            mul(a4, a4)
        }
    }
}

/// S of a superquadric: its terms summed in order (the scalar's 0 + t₀ is t₀ exactly), then
/// clamped.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn superquadric(local: &[__m512d; 3], inv_h: &[__m512d; 3], e: [u8; 3]) -> __m512d {
    let s = term(local[0], inv_h[0], e[0]);
    let s = _mm512_add_pd(s, term(local[1], inv_h[1], e[1]));
    clamped(_mm512_add_pd(s, term(local[2], inv_h[2], e[2])))
}

/// The cone form up to its division: S = min(min(radial / r² + axial, cap), TERM_CAP) − 1
/// where r(z) > 0, min(sentinel, min(cap, TERM_CAP) − 1) elsewhere:
/// [`super::super::cone_sum`] and [`super::super::cone_value`] lane-wise.
pub(super) struct ConeTerms {
    radial: __m512d,
    r2: __m512d,
    axial: __m512d,
    /// The apex cap's sum (never NaN).
    cap: __m512d,
    positive: __mmask8,
}

impl ConeTerms {
    #[target_feature(enable = "avx512f,fma")]
    #[inline]
    pub(super) fn new(local: &[__m512d; 3], params: &[__m512d; CONE_PARAMS]) -> Self {
        let (mul, add, sub) = (_mm512_mul_pd, _mm512_add_pd, _mm512_sub_pd);
        let [
            r_mid,
            slope,
            radial_scale,
            inv_c,
            cap_z,
            cap_inv_r2,
            cap_offset,
        ] = *params;
        let [x, y, z] = *local;
        let r = mul(radial_scale, add(r_mid, mul(slope, z)));
        let radial = add(mul(x, x), mul(y, y));
        let dz = sub(z, cap_z);
        Self {
            radial,
            r2: mul(r, r),
            axial: term(z, inv_c, 8),
            cap: add(mul(add(radial, mul(dz, dz)), cap_inv_r2), cap_offset),
            positive: _mm512_cmp_pd_mask::<_CMP_GT_OQ>(r, _mm512_setzero_pd()),
        }
    }

    /// S from the radial ratio `ratio` (radial / r² or less). The minimum takes the cap's
    /// sum second: the instruction returns its second operand when either is NaN, as
    /// `f64::min` returns the number (only the cone's sum can be NaN).
    #[target_feature(enable = "avx512f,fma")]
    #[inline]
    fn value(&self, ratio: __m512d) -> __m512d {
        let value = clamped(_mm512_min_pd(_mm512_add_pd(ratio, self.axial), self.cap));
        let past = _mm512_min_pd(
            _mm512_set1_pd(super::super::CONE_APEX_SENTINEL),
            clamped(self.cap),
        );
        _mm512_mask_blend_pd(self.positive, past, value)
    }

    /// S, as the scalar form computes it.
    #[target_feature(enable = "avx512f,fma")]
    #[inline]
    pub(super) fn exact(&self) -> __m512d {
        self.value(_mm512_div_pd(self.radial, self.r2))
    }

    /// A lower bound of [`exact`](Self::exact) lane by lane, without the division: the ratio
    /// from the 14-bit reciprocal, lowered by 2⁻¹² (more than the reciprocal's error and its
    /// three roundings together), is below the rounded quotient; the steps after it round
    /// monotonically, so S from it is below S (the minimum with the cap too). Past the apex it
    /// is S itself; where a term is below 1e-250 (subnormal products lose the relative
    /// bound), −∞.
    #[target_feature(enable = "avx512f,fma")]
    #[inline]
    pub(super) fn lower_bound(&self) -> __m512d {
        let tiny = _mm512_set1_pd(1e-250);
        let normal = _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.radial, tiny)
            & _mm512_cmp_pd_mask::<_CMP_GE_OQ>(self.r2, tiny);
        let ratio = _mm512_mul_pd(
            _mm512_mul_pd(self.radial, _mm512_rcp14_pd(self.r2)),
            _mm512_set1_pd(1.0 - 1.0 / 4096.0),
        );
        _mm512_mask_blend_pd(
            normal | !self.positive,
            _mm512_set1_pd(f64::NEG_INFINITY),
            self.value(ratio),
        )
    }
}

/// [`super::super::ball_value`] lane-wise.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn ball_value(q: __m512d, inv_r: __m512d) -> __m512d {
    let scaled = _mm512_mul_pd(q, _mm512_mul_pd(inv_r, inv_r));
    _mm512_sub_pd(
        _mm512_min_pd(scaled, _mm512_set1_pd(TERM_CAP)),
        _mm512_set1_pd(1.0),
    )
}

/// [`super::super::squared_distance`] lane-wise.
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn squared_distance(p: &[__m512d; 3], c: &[__m512d; 3]) -> __m512d {
    let [dx, dy, dz] = sub3(p, c);
    _mm512_fmadd_pd(dz, dz, _mm512_fmadd_pd(dy, dy, _mm512_mul_pd(dx, dx)))
}

/// (min S, code) for balls ([`Batch::ball`]): the least squared distance, then its S.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn ball(
    c: &[__m512d; 3],
    lanes: &SlotLanes,
    points: &[CodedPoint],
) -> (__m512d, __m512d) {
    let mut best = _mm512_set1_pd(f64::INFINITY);
    let mut best_code = _mm512_setzero_pd();
    for p in points {
        let q = squared_distance(&broadcast(&p.at), c);
        keep_least(&mut best, &mut best_code, q, code(p, 0));
    }
    (ball_value(best, load(&lanes.params[0])), best_code)
}

/// [`ball`] of one ball, its points in the lanes (as [`point_major`]).
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn ball_point_major(c: &[__m512d; 3], inv_r: f64, chunks: &[[Wide; 3]]) -> (f64, f64) {
    let mut best = _mm512_set1_pd(f64::INFINITY);
    let mut best_code = _mm512_setzero_pd();
    for (index, chunk) in chunks.iter().enumerate() {
        let q = squared_distance(&loads(chunk), c);
        keep_least(&mut best, &mut best_code, q, chunk_codes(index));
    }
    let (q, code) = least_across_lanes(best, best_code);
    (super::super::ball_value(q, inv_r), code)
}

/// Across lanes: the least value, ties to the least code (first point, then primitive).
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn least_across_lanes(best: __m512d, best_code: __m512d) -> (f64, f64) {
    let (value, code) = (store(best), store(best_code));
    let mut out = (value[0], code[0]);
    for l in 1..WIDTH {
        if value[l] < out.0 || (value[l] == out.0 && code[l] < out.1) {
            out = (value[l], code[l]);
        }
    }
    out
}

/// (min S, code of its point and primitive) for one superquadric at the body origin.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn single<const E0: u8, const E1: u8, const E2: u8>(
    r: &[__m512d; 9],
    c: &[__m512d; 3],
    lanes: &SlotLanes,
    points: &[CodedPoint],
) -> (__m512d, __m512d) {
    let inv_h = inv_h(lanes);
    let mut best = _mm512_set1_pd(f64::INFINITY);
    let mut best_code = _mm512_setzero_pd();
    for p in points {
        let s = superquadric(&transform(r, c, &broadcast(&p.at)), &inv_h, [E0, E1, E2]);
        keep_least(&mut best, &mut best_code, s, code(p, 0));
    }
    (best, best_code)
}

/// min over the batch's primitives of S at `body` (body frame, lane-wise), with the code of
/// the winner; `point_code` is encode(point, 0) per lane. The result is kept where it is
/// below `best`, the least so far: a cone whose bound is not below it in any lane is not
/// evaluated (it could not be kept).
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn slots_min(
    batch: &Batch,
    body: &[__m512d; 3],
    point_code: __m512d,
    best: __m512d,
) -> (__m512d, __m512d) {
    let mut here = _mm512_set1_pd(f64::INFINITY);
    let mut here_code = _mm512_setzero_pd();
    for (slot_index, (slot, lanes)) in batch.slots.iter().enumerate() {
        let local = match slot.placement {
            Placement::Origin => *body,
            Placement::Translated => sub3(body, &loads(&lanes.translation)),
            Placement::Posed => {
                let rotation = loads(&lanes.rotation);
                let translation = loads(&lanes.translation);
                transform(&rotation, &translation, body)
            }
        };
        let s = match slot.kind {
            Kind::Superquadric(e) => superquadric(&local, &inv_h(lanes), e),
            Kind::Cone => {
                let terms = ConeTerms::new(&local, &loads(&lanes.params));
                let least = _mm512_min_pd(here, best);
                if _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(terms.lower_bound(), least) == 0 {
                    continue;
                }
                terms.exact()
            }
        };
        let code = _mm512_add_pd(point_code, _mm512_set1_pd(slot_index as f64));
        keep_least(&mut here, &mut here_code, s, code);
    }
    (here, here_code)
}

/// The constants of a cylinder (exponents 2, 2, 8) at the body origin with a cone offset
/// along it (translated, unrotated), in registers.
struct Stack {
    inv_h: [__m512d; 3],
    cone_params: [__m512d; CONE_PARAMS],
    offset: [__m512d; 3],
}

impl Stack {
    #[target_feature(enable = "avx512f,fma")]
    #[inline]
    fn load(base: &SlotLanes, top: &SlotLanes) -> Self {
        Self {
            inv_h: inv_h(base),
            cone_params: loads(&top.params),
            offset: loads(&top.translation),
        }
    }

    /// (best, code) ← the stack's S at `body` where less: primitive 0, then 1 where
    /// strictly better (the same winner as the least over the primitives first: ties to the
    /// first primitive, then to the first point). With `SKIP_CONE`, the cone only where its
    /// bound is below the least so far in some lane.
    #[target_feature(enable = "avx512f,fma")]
    #[inline]
    fn keep_least<const SKIP_CONE: bool>(
        &self,
        body: &[__m512d; 3],
        [code0, code1]: [__m512d; 2],
        best: &mut __m512d,
        code: &mut __m512d,
    ) {
        let s0 = superquadric(body, &self.inv_h, [2, 2, 8]);
        keep_least(best, code, s0, code0);
        let terms = ConeTerms::new(&sub3(body, &self.offset), &self.cone_params);
        if !SKIP_CONE || _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(terms.lower_bound(), *best) != 0 {
            keep_least(best, code, terms.exact(), code1);
        }
    }
}

/// (min S, code) for a batch of cylinder + cone [`Stack`]s: [`general`] with the structure
/// fixed, every constant in a register. The cone is always divided here: skipping it where
/// its bound cannot win (as the point-major kernels do) spares ~90 % of the divisions but
/// mispredicts across eight obstacles, and measured 1 % slower at N = 1000.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn cylinder_cone(
    r: &[__m512d; 9],
    c: &[__m512d; 3],
    base: &SlotLanes,
    top: &SlotLanes,
    points: &[CodedPoint],
) -> (__m512d, __m512d) {
    let stack = Stack::load(base, top);
    let mut best = _mm512_set1_pd(f64::INFINITY);
    let mut best_code = _mm512_setzero_pd();
    for p in points {
        let body = transform(r, c, &broadcast(&p.at));
        let codes = [code(p, 0), code(p, 1)];
        stack.keep_least::<false>(&body, codes, &mut best, &mut best_code);
    }
    (best, best_code)
}

/// [`point_major`] for one cylinder + cone [`Stack`], the cone skipped where its bound
/// cannot win (as in [`slots_min`]).
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn cylinder_cone_point_major(
    r: &[__m512d; 9],
    c: &[__m512d; 3],
    base: &SlotLanes,
    top: &SlotLanes,
    chunks: &[[Wide; 3]],
) -> (f64, f64) {
    let stack = Stack::load(base, top);
    let mut best = _mm512_set1_pd(f64::INFINITY);
    let mut code = _mm512_setzero_pd();
    for (index, chunk) in chunks.iter().enumerate() {
        let body = transform(r, c, &loads(chunk));
        let code0 = chunk_codes(index);
        let codes = [code0, _mm512_add_pd(code0, _mm512_set1_pd(1.0))];
        stack.keep_least::<true>(&body, codes, &mut best, &mut code);
    }
    least_across_lanes(best, code)
}

/// (min S, code) for any batch, one obstacle per lane.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn general(
    batch: &Batch,
    r: &[__m512d; 9],
    c: &[__m512d; 3],
    points: &[CodedPoint],
) -> (__m512d, __m512d) {
    let mut best = _mm512_set1_pd(f64::INFINITY);
    let mut best_code = _mm512_setzero_pd();
    for p in points {
        let body = transform(r, c, &broadcast(&p.at));
        let (here, here_code) = slots_min(batch, &body, code(p, 0), best);
        keep_least(&mut best, &mut best_code, here, here_code);
    }
    (best, best_code)
}

/// (min S, code) of one obstacle (every lane of `batch` holds it), eight points per lane
/// group: `chunks` are the points, lane-wise, the last one padded by repeating its last point.
#[target_feature(enable = "avx512f,fma")]
#[inline]
pub(super) fn point_major(
    batch: &Batch,
    r: &[__m512d; 9],
    c: &[__m512d; 3],
    chunks: &[[Wide; 3]],
) -> (f64, f64) {
    let mut best = _mm512_set1_pd(f64::INFINITY);
    let mut best_code = _mm512_setzero_pd();
    for (index, chunk) in chunks.iter().enumerate() {
        let body = transform(r, c, &loads(chunk));
        let (here, here_code) = slots_min(batch, &body, chunk_codes(index), best);
        keep_least(&mut best, &mut best_code, here, here_code);
    }
    least_across_lanes(best, best_code)
}
