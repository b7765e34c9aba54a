//! min S over points: the one body of [`super`]'s kernels, generic over the [`Lane`]s and
//! compiled for each instruction set ([`crate::lane::run`]). Batched (a lane per
//! obstacle, each point broadcast) and point-major (one obstacle, a lane per point).
//!
//! Each function is the scalar definition of [`crate::geometry`] lane-wise, the same operations
//! in the same order, so every instance gives the scalar's bits: Rᵀ(p − c) as
//! [`crate::geometry::inverse_transform`], the terms as [`crate::geometry::power`] (t² = |t|²
//! exactly), the sums from the first term (the scalar's 0 + t₀ is t₀ exactly), the clamp as
//! [`crate::geometry::clamped`], a cone as [`crate::geometry::cone_sum`] and
//! [`crate::geometry::cone_value`], a ball as [`crate::geometry::ball_value`] of
//! the squared distance fma(d_z, d_z, fma(d_y, d_y, d_x·d_x)), the matrix as nalgebra's
//! `UnitQuaternion::to_rotation_matrix`.
//!
//! Specialised instances of the same body: the single superquadrics of the paper (exponents
//! (2, 2, 2), (2, 2, 8), (8, 8, 8)), any other single superquadric of even exponents up to 8
//! (chosen per lane, [`EVEN`]) and the paper's cylinder + cone stack, with their structure as
//! constants.

// Lane loops index arrays in step; iterators would take closures (see `loads`).
#![allow(clippy::needless_range_loop)]

use super::{
    Batch, CONE_PARAMS, CodedPoint, EVEN, GENERAL, Isometry3, Kind, PRIMITIVE_CODES, Placement,
    SlotLanes, Vector3,
};
use crate::geometry::{CONE_APEX_SENTINEL, TERM_CAP, power};
use crate::lane::{Lane, WIDTH, Wide};

/// `load` of every lane array. Lane operations are never called through closures here: a
/// closure is compiled without the instruction set's target features, so its intrinsics would
/// be left as calls.
#[inline(always)]
fn loads<L: Lane, const K: usize>(w: &[Wide; K]) -> [L; K] {
    let mut out = [L::splat(0.0); K];
    for k in 0..K {
        out[k] = L::load(&w[k]);
    }
    out
}

/// a − b per coordinate.
#[inline(always)]
fn sub3<L: Lane>(a: &[L; 3], b: &[L; 3]) -> [L; 3] {
    [a[0].sub(b[0]), a[1].sub(b[1]), a[2].sub(b[2])]
}

/// The point in every lane.
#[inline(always)]
fn broadcast<L: Lane>(p: &Vector3<f64>) -> [L; 3] {
    [L::splat(p.x), L::splat(p.y), L::splat(p.z)]
}

/// nalgebra's `UnitQuaternion::to_rotation_matrix` of (i, j, k, w), lane-wise; entry (i, j) at
/// 3i + j.
#[inline(always)]
fn rotation<L: Lane>(q: &[L; 4]) -> [L; 9] {
    let [i, j, k, w] = *q;
    let two = L::splat(2.0);
    let (ww, ii, jj, kk) = (w.mul(w), i.mul(i), j.mul(j), k.mul(k));
    let (ij, wk, wj) = (i.mul(j).mul(two), w.mul(k).mul(two), w.mul(j).mul(two));
    let (ik, jk, wi) = (i.mul(k).mul(two), j.mul(k).mul(two), w.mul(i).mul(two));
    [
        ww.add(ii).sub(jj).sub(kk),
        ij.sub(wk),
        wj.add(ik),
        wk.add(ij),
        ww.sub(ii).add(jj).sub(kk),
        jk.sub(wi),
        ik.sub(wj),
        wi.add(jk),
        ww.sub(ii).sub(jj).add(kk),
    ]
}

/// Rᵀ(x − t), R's entry (i, j) at 3i + j: [`crate::geometry::inverse_transform`] lane-wise.
#[inline(always)]
fn transform<L: Lane>(r: &[L; 9], t: &[L; 3], x: &[L; 3]) -> [L; 3] {
    let [dx, dy, dz] = sub3(x, t);
    [
        r[6].mul_add(dz, r[3].mul_add(dy, r[0].mul(dx))),
        r[7].mul_add(dz, r[4].mul_add(dy, r[1].mul(dx))),
        r[8].mul_add(dz, r[5].mul_add(dy, r[2].mul(dx))),
    ]
}

/// [`crate::geometry::clamped`] lane-wise: min(sum, cap) − 1 (a NaN sum gives the cap).
#[inline(always)]
fn clamped<L: Lane>(sum: L) -> L {
    sum.min(L::splat(TERM_CAP)).sub(L::splat(1.0))
}

/// |t|^e for t = u·inv_h: [`power`] lane-wise; e ∈ {2, 4, 6, 8}, or [`EVEN`] or [`GENERAL`]
/// with the exponent per lane in `e_lanes`.
#[inline(always)]
fn term<L: Lane>(u: L, inv_h: L, e: u8, e_lanes: L) -> L {
    let t = u.mul(inv_h);
    let a2 = t.mul(t);
    match e {
        2 => a2,
        4 => a2.mul(a2),
        6 => a2.mul(a2).mul(a2),
        8 => {
            let a4 = a2.mul(a2);
            a4.mul(a4)
        }
        EVEN => {
            // a2 · 1, a4 · 1, a4 · a2 or a4 · a4: `power`'s products, the factor 1 exact. The
            // conditions are the same at every point, so they are computed once per call.
            let a4 = a2.mul(a2);
            let first = L::select(e_lanes.ge(L::splat(4.0)), a4, a2);
            let second = L::select(e_lanes.eq(L::splat(8.0)), a4, a2);
            first.mul(L::select(e_lanes.ge(L::splat(6.0)), second, L::splat(1.0)))
        }
        _ => t.zip_map(e_lanes, |t, e| power(t.abs(), e)),
    }
}

/// S of a superquadric: its terms summed in order, then clamped.
#[inline(always)]
fn superquadric<L: Lane>(local: &[L; 3], lanes: &SlotLanes, e: [u8; 3]) -> L {
    let p = &lanes.params;
    let s = term(local[0], L::load(&p[0]), e[0], exponent(lanes, e, 0));
    let s = s.add(term(local[1], L::load(&p[1]), e[1], exponent(lanes, e, 1)));
    clamped(s.add(term(local[2], L::load(&p[2]), e[2], exponent(lanes, e, 2))))
}

/// The exponent of axis `a` per lane where it is [`EVEN`] or [`GENERAL`] (else unused).
#[inline(always)]
fn exponent<L: Lane>(lanes: &SlotLanes, e: [u8; 3], a: usize) -> L {
    if e[a] == EVEN || e[a] == GENERAL {
        L::load(&lanes.params[3 + a])
    } else {
        L::splat(0.0)
    }
}

/// The cone form up to its division: S = min(min(radial / r² + axial, cap), TERM_CAP) − 1
/// where r(z) > 0, min(sentinel, min(cap, TERM_CAP) − 1) elsewhere:
/// [`crate::geometry::cone_sum`] and [`crate::geometry::cone_value`] lane-wise.
pub(super) struct ConeTerms<L: Lane> {
    radial: L,
    r2: L,
    axial: L,
    /// The apex cap's sum (never NaN).
    cap: L,
    positive: L::Mask,
    /// Not r(z) > 0 (past the apex, or r NaN).
    past: L::Mask,
}

impl<L: Lane> ConeTerms<L> {
    #[inline(always)]
    pub(super) fn new(local: &[L; 3], params: &[L; CONE_PARAMS]) -> Self {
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
        let r = radial_scale.mul(r_mid.add(slope.mul(z)));
        let radial = x.mul(x).add(y.mul(y));
        let dz = z.sub(cap_z);
        Self {
            radial,
            r2: r.mul(r),
            axial: term(z, inv_c, 8, L::splat(0.0)),
            cap: radial.add(dz.mul(dz)).mul(cap_inv_r2).add(cap_offset),
            positive: r.gt(L::splat(0.0)),
            past: r.not_gt(L::splat(0.0)),
        }
    }

    /// S from the radial ratio `ratio` (radial / r² or less). The minimum takes the cap's sum
    /// second: it is the result where either is NaN, as `f64::min` returns the number (only the
    /// cone's sum can be NaN).
    #[inline(always)]
    fn value(&self, ratio: L) -> L {
        let value = clamped(ratio.add(self.axial).min(self.cap));
        let past = L::splat(CONE_APEX_SENTINEL).min(clamped(self.cap));
        L::select(self.positive, value, past)
    }

    /// S, as the scalar form computes it.
    #[inline(always)]
    pub(super) fn exact(&self) -> L {
        self.value(self.radial.div(self.r2))
    }

    /// A lower bound of [`exact`](Self::exact) lane by lane without the division, where the
    /// lanes have a reciprocal estimate: the ratio from it, lowered by 2⁻¹² (more than the
    /// estimate's error and its three roundings together), is below the rounded quotient; the
    /// steps after it round monotonically, so S from it is below S (the minimum with the cap
    /// too). Past the apex it is S itself; where a term is below 1e-250 (subnormal products
    /// lose the relative bound), −∞.
    #[inline(always)]
    pub(super) fn lower_bound(&self) -> Option<L> {
        let recip = self.r2.recip_estimate()?;
        let tiny = L::splat(1e-250);
        let normal = L::and(self.radial.ge(tiny), self.r2.ge(tiny));
        let ratio = self.radial.mul(recip).mul(L::splat(1.0 - 1.0 / 4096.0));
        let keep = L::or(normal, self.past);
        Some(L::select(
            keep,
            self.value(ratio),
            L::splat(f64::NEG_INFINITY),
        ))
    }

    /// Whether S could be below `least` in some lane (always, without a bound).
    #[inline(always)]
    fn may_win(&self, least: L) -> bool {
        match self.lower_bound() {
            Some(bound) => L::any(bound.not_ge(least)),
            None => true,
        }
    }
}

/// [`crate::geometry::ball_value`] lane-wise.
#[inline(always)]
fn ball_value<L: Lane>(q: L, inv_r: L) -> L {
    q.mul(inv_r.mul(inv_r))
        .min(L::splat(TERM_CAP))
        .sub(L::splat(1.0))
}

/// |p − c|² as [`crate::geometry::ball_value`] takes it, lane-wise.
#[inline(always)]
fn squared_distance<L: Lane>(p: &[L; 3], c: &[L; 3]) -> L {
    let [dx, dy, dz] = sub3(p, c);
    dz.mul_add(dz, dy.mul_add(dy, dx.mul(dx)))
}

/// (best, code) ← (here, here_code) in the lanes where here < best (ties keep the earlier).
#[inline(always)]
fn keep_least<L: Lane>(best: &mut L, code: &mut L, here: L, here_code: L) {
    // min(here, best) is select(here < best, here, best) (`Lane::min`), off the compare's
    // path: the loop-carried chain is one minimum, not a compare and a blend.
    let better = here.lt(*best);
    *best = here.min(*best);
    *code = L::select(better, here_code, *code);
}

/// encode(point, 0) for the eight points of chunk `index` of the point-major kernels.
#[inline(always)]
fn chunk_codes<L: Lane>(index: usize) -> L {
    let lane_points = L::load(&std::array::from_fn(|l| l as f64));
    let first = L::splat((index * WIDTH) as f64);
    first.add(lane_points).mul(L::splat(PRIMITIVE_CODES))
}

/// Across lanes: the least value, ties to the least code (first point, then primitive).
///
/// Without a branch: the least value, then the least code of the lanes that hold it (the lanes
/// never hold NaN: [`keep_least`] keeps `best` where `here` is NaN), which is the winner of a
/// scan lane by lane; a scan's data-dependent branches cost it a misprediction a call. Each
/// minimum is a tree of pairs (three deep, not seven), the left one kept on a tie as a scan
/// keeps the first.
#[inline(always)]
fn least_across_lanes<L: Lane>(best: L, best_code: L) -> (f64, f64) {
    let (value, code) = (best.store(), best_code.store());
    let least = least_of(value);
    let holders = std::array::from_fn(|l| {
        if value[l] == least {
            code[l]
        } else {
            f64::INFINITY
        }
    });
    (least, least_of(holders))
}

/// The least lane, the first of equals, by a tree of pairs.
#[inline(always)]
fn least_of(w: Wide) -> f64 {
    const { assert!(WIDTH == 8, "a tree of eight lanes") };
    let pick = |a: f64, b: f64| if b < a { b } else { a };
    let quads: [f64; WIDTH / 2] = std::array::from_fn(|i| pick(w[2 * i], w[2 * i + 1]));
    pick(pick(quads[0], quads[1]), pick(quads[2], quads[3]))
}

/// A batch's poses lane-wise: R (entry (i, j) at 3i + j, from the quaternion; unused for
/// balls) and then the translation.
pub(super) type Frame = [Wide; 12];

/// The [`Frame`] of a batch. The frames of a group of batches are computed in a pass of their
/// own before the group's points: the poses' transposition and the rotations of the group
/// overlap there, and no batch waits for its own.
#[inline(always)]
pub(super) fn batch_frame<L: Lane>(batch: &Batch, poses: &[Isometry3<f64>]) -> Frame {
    let rows = batch.obstacles.map(|i| pose_row(&poses[i]));
    let [i, j, k, w, x, y, z] = L::transposed(&rows);
    let mut out = [[0.0; WIDTH]; 12];
    for (row, lane) in out[9..].iter_mut().zip([x, y, z]) {
        *row = lane.store();
    }
    if !batch.ball {
        for (row, lane) in out.iter_mut().zip(rotation(&[i, j, k, w])) {
            *row = lane.store();
        }
    }
    out
}

// A pose is its quaternion (i, j, k, w) and its translation, seven f64 in a row.
const _: () = {
    assert!(std::mem::size_of::<Isometry3<f64>>() == 7 * 8);
    assert!(std::mem::offset_of!(Isometry3<f64>, rotation) == 0);
    assert!(std::mem::offset_of!(Isometry3<f64>, translation) == 4 * 8);
};

/// A pose's seven f64: i, j, k, w, x, y, z.
#[inline(always)]
fn pose_row(pose: &Isometry3<f64>) -> &[f64; 7] {
    // SAFETY: `Isometry3<f64>` is `repr(C)` of a quaternion (`repr(C)`, four f64) and a
    // translation (`repr(C)`, three f64), without padding (asserted above).
    unsafe { &*(pose as *const Isometry3<f64>).cast::<[f64; 7]>() }
}

/// (min S, code) of a batch at its [`Frame`], one obstacle per lane, every point broadcast.
#[inline(always)]
pub(super) fn batch_min<L: Lane>(batch: &Batch, frame: &Frame, points: &[CodedPoint]) -> (L, L) {
    let c: [L; 3] = loads(&[frame[9], frame[10], frame[11]]);
    if batch.ball {
        return ball(&c, &batch.slots[0].1, points);
    }
    let r: [L; 9] = loads(frame[..9].try_into().expect("nine rows"));
    match batch.slots.as_slice() {
        [(slot, lanes)] if slot.placement == Placement::Origin => match slot.kind {
            Kind::Superquadric([2, 2, 2]) => single::<L, 2, 2, 2>(&r, &c, lanes, points),
            Kind::Superquadric([2, 2, 8]) => single::<L, 2, 2, 8>(&r, &c, lanes, points),
            Kind::Superquadric([8, 8, 8]) => single::<L, 8, 8, 8>(&r, &c, lanes, points),
            Kind::Superquadric([EVEN, EVEN, EVEN]) => {
                single::<L, EVEN, EVEN, EVEN>(&r, &c, lanes, points)
            }
            _ => general(batch, &r, &c, points),
        },
        [(base, base_lanes), (top, top_lanes)] if super::is_cylinder_cone(base, top) => {
            cylinder_cone(&r, &c, base_lanes, top_lanes, points)
        }
        _ => general(batch, &r, &c, points),
    }
}

/// (min S, code) of the batch's one obstacle (every lane holds it) at its pose, eight points to
/// a lane group: `chunks` are the points, lane-wise, the last one padded by repeating its last
/// point.
#[inline(always)]
pub(super) fn point_major<L: Lane>(
    batch: &Batch,
    poses: &[Isometry3<f64>],
    chunks: &[[Wide; 3]],
) -> (f64, f64) {
    // One obstacle: its pose broadcast.
    let pose = &poses[batch.obstacles[0]];
    let c = broadcast(&pose.translation.vector);
    if batch.ball {
        return ball_point_major(&c, batch.slots[0].1.params[0][0], chunks);
    }
    let q = pose.rotation.coords;
    let r = rotation(&[
        L::splat(q[0]),
        L::splat(q[1]),
        L::splat(q[2]),
        L::splat(q[3]),
    ]);
    match batch.slots.as_slice() {
        [(base, base_lanes), (top, top_lanes)] if super::is_cylinder_cone(base, top) => {
            cylinder_cone_point_major(&r, &c, base_lanes, top_lanes, chunks)
        }
        _ => general_point_major(batch, &r, &c, chunks),
    }
}

/// (min S, code) for balls ([`Batch::ball`]): the least squared distance, then its S.
#[inline(always)]
fn ball<L: Lane>(c: &[L; 3], lanes: &SlotLanes, points: &[CodedPoint]) -> (L, L) {
    let mut best = L::splat(f64::INFINITY);
    let mut best_code = L::splat(0.0);
    for p in points {
        let q = squared_distance(&broadcast(&p.at), c);
        keep_least(&mut best, &mut best_code, q, L::splat(p.codes[0]));
    }
    (ball_value(best, L::load(&lanes.params[0])), best_code)
}

/// [`ball`] of one ball, its points in the lanes.
#[inline(always)]
fn ball_point_major<L: Lane>(c: &[L; 3], inv_r: f64, chunks: &[[Wide; 3]]) -> (f64, f64) {
    let mut best = L::splat(f64::INFINITY);
    let mut best_code = L::splat(0.0);
    for (index, chunk) in chunks.iter().enumerate() {
        let q = squared_distance(&loads(chunk), c);
        keep_least(&mut best, &mut best_code, q, chunk_codes(index));
    }
    let (q, code) = least_across_lanes(best, best_code);
    (crate::geometry::ball_value(q, inv_r), code)
}

/// (min S, code of its point and primitive) for one superquadric at the body origin.
#[inline(always)]
fn single<L: Lane, const E0: u8, const E1: u8, const E2: u8>(
    r: &[L; 9],
    c: &[L; 3],
    lanes: &SlotLanes,
    points: &[CodedPoint],
) -> (L, L) {
    let mut best = L::splat(f64::INFINITY);
    let mut best_code = L::splat(0.0);
    for p in points {
        let local = transform(r, c, &broadcast(&p.at));
        let s = superquadric(&local, lanes, [E0, E1, E2]);
        keep_least(&mut best, &mut best_code, s, L::splat(p.codes[0]));
    }
    (best, best_code)
}

/// min over the batch's primitives of S at `body` (body frame, lane-wise), with the code of
/// the winner; `point_code` is encode(point, 0) per lane. The result is kept where it is below
/// `best`, the least so far: a cone whose bound is not below it in any lane is not evaluated
/// (it could not be kept).
#[inline(always)]
fn slots_min<L: Lane>(batch: &Batch, body: &[L; 3], point_code: L, best: L) -> (L, L) {
    let mut here = L::splat(f64::INFINITY);
    let mut here_code = L::splat(0.0);
    for (slot_index, (slot, lanes)) in batch.slots.iter().enumerate() {
        let local = match slot.placement {
            Placement::Origin => *body,
            Placement::Translated => sub3(body, &loads(&lanes.translation)),
            Placement::Posed => {
                transform(&loads(&lanes.rotation), &loads(&lanes.translation), body)
            }
        };
        let s = match slot.kind {
            Kind::Superquadric(e) => superquadric(&local, lanes, e),
            Kind::Cone => {
                let terms = ConeTerms::new(&local, &loads(&lanes.params));
                if !terms.may_win(here.min(best)) {
                    continue;
                }
                terms.exact()
            }
        };
        let code = point_code.add(L::splat(slot_index as f64));
        keep_least(&mut here, &mut here_code, s, code);
    }
    (here, here_code)
}

/// The constants of a cylinder (exponents 2, 2, 8) at the body origin with a cone offset along
/// it (translated, unrotated).
struct Stack<'a, L: Lane> {
    base: &'a SlotLanes,
    cone_params: [L; CONE_PARAMS],
    offset: [L; 3],
}

impl<'a, L: Lane> Stack<'a, L> {
    #[inline(always)]
    fn load(base: &'a SlotLanes, top: &SlotLanes) -> Self {
        Self {
            base,
            cone_params: loads(&top.params),
            offset: loads(&top.translation),
        }
    }

    /// (best, code) ← the stack's S at `body` where less: primitive 0, then 1 where strictly
    /// better (the same winner as the least over the primitives first: ties to the first
    /// primitive, then to the first point). With `SKIP_CONE`, the cone only where it may win.
    #[inline(always)]
    fn keep_least<const SKIP_CONE: bool>(
        &self,
        body: &[L; 3],
        [code0, code1]: [L; 2],
        best: &mut L,
        code: &mut L,
    ) {
        let s0 = superquadric(body, self.base, [2, 2, 8]);
        keep_least(best, code, s0, code0);
        let terms = ConeTerms::new(&sub3(body, &self.offset), &self.cone_params);
        if !SKIP_CONE || terms.may_win(*best) {
            keep_least(best, code, terms.exact(), code1);
        }
    }
}

/// (min S, code) for a batch of cylinder + cone [`Stack`]s: [`general`] with the structure
/// fixed. The cone is always divided here: skipping it where it cannot win mispredicts across
/// eight obstacles.
#[inline(always)]
fn cylinder_cone<L: Lane>(
    r: &[L; 9],
    c: &[L; 3],
    base: &SlotLanes,
    top: &SlotLanes,
    points: &[CodedPoint],
) -> (L, L) {
    let stack = Stack::load(base, top);
    let mut best = L::splat(f64::INFINITY);
    let mut best_code = L::splat(0.0);
    for p in points {
        let body = transform(r, c, &broadcast(&p.at));
        let codes = [L::splat(p.codes[0]), L::splat(p.codes[1])];
        stack.keep_least::<false>(&body, codes, &mut best, &mut best_code);
    }
    (best, best_code)
}

/// [`point_major`] for one cylinder + cone [`Stack`], the cone skipped where it cannot win.
#[inline(always)]
fn cylinder_cone_point_major<L: Lane>(
    r: &[L; 9],
    c: &[L; 3],
    base: &SlotLanes,
    top: &SlotLanes,
    chunks: &[[Wide; 3]],
) -> (f64, f64) {
    let stack = Stack::load(base, top);
    let mut best = L::splat(f64::INFINITY);
    let mut code = L::splat(0.0);
    for (index, chunk) in chunks.iter().enumerate() {
        let body = transform(r, c, &loads(chunk));
        let code0 = chunk_codes::<L>(index);
        let codes = [code0, code0.add(L::splat(1.0))];
        stack.keep_least::<true>(&body, codes, &mut best, &mut code);
    }
    least_across_lanes(best, code)
}

/// (min S, code) for any batch, one obstacle per lane.
#[inline(always)]
fn general<L: Lane>(batch: &Batch, r: &[L; 9], c: &[L; 3], points: &[CodedPoint]) -> (L, L) {
    let mut best = L::splat(f64::INFINITY);
    let mut best_code = L::splat(0.0);
    for p in points {
        let body = transform(r, c, &broadcast(&p.at));
        let (here, here_code) = slots_min(batch, &body, L::splat(p.codes[0]), best);
        keep_least(&mut best, &mut best_code, here, here_code);
    }
    (best, best_code)
}

/// (min S, code) of any one obstacle, its points in the lanes.
#[inline(always)]
fn general_point_major<L: Lane>(
    batch: &Batch,
    r: &[L; 9],
    c: &[L; 3],
    chunks: &[[Wide; 3]],
) -> (f64, f64) {
    let mut best = L::splat(f64::INFINITY);
    let mut best_code = L::splat(0.0);
    for (index, chunk) in chunks.iter().enumerate() {
        let body = transform(r, c, &loads(chunk));
        let (here, here_code) = slots_min(batch, &body, chunk_codes(index), best);
        keep_least(&mut best, &mut best_code, here, here_code);
    }
    least_across_lanes(best, best_code)
}
