//! Many obstacles at once: obstacles of one structure packed [`WIDTH`] to a batch, one obstacle per
//! SIMD lane, every key point broadcast across the lanes.
//!
//! The point-major kernel of [`super::batch`] fills its lanes with the ten key points of one
//! obstacle; with hundreds of obstacles the per-obstacle set-up (quaternion to matrix, the shape's
//! dispatch, the reduction over lanes) costs as much as the arithmetic. Here the lanes are
//! obstacles: each batch holds obstacles whose primitives have the same kinds, exponents and
//! placement flags (their sizes and offsets may differ), so the dispatch happens once per batch
//! and everything else — the pose's matrix from its quaternion, Rᵀ(p − c), the terms, the minimum
//! over primitives and points — is one SIMD operation for eight obstacles.
//!
//! Only exponents 2, 4, 6 and 8 (every shape of the paper) are batched; other exponents, and
//! groups too small to fill a batch, go through the point-major kernel. Both evaluate the same
//! expressions in the same order as the point-major kernels of [`super::batch`] (the transform
//! with fused multiply-adds, balls from the squared distance), and the matrix is nalgebra's
//! `UnitQuaternion::to_rotation_matrix` formula term for term, so every kernel gives the same bits
//! (tests compare them): an obstacle's d̂ does not depend on which others share its batch.
//!
//! [`Batches`] caches the packing between steps and rebuilds it when the obstacles'
//! [`ObstacleShape::geometry_id`]s change; in steady state a step allocates nothing.

// Lane loops index several arrays in step; iterators would obscure that they are one SIMD op.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Isometry3, Vector3};

use super::batch::{MinValue, PointsSoa, min_value_at_points};
use super::{
    ApexCap, Exponent, Implicit, ObstacleShape, TERM_CAP, ball_value, clamped, cone_sum,
    cone_value, power, pseudo_distance, squared_distance,
};

/// Obstacles per batch (eight f64 fill one AVX-512 register).
pub const WIDTH: usize = 8;
/// A group smaller than this is left to the point-major kernel (a batch costs about as much as
/// three obstacles there).
const MIN_BATCH: usize = 3;

type Wide = [f64; WIDTH];

/// Per-lane constants of a cone slot (a superquadric uses the first three).
const CONE_PARAMS: usize = 7;

/// A primitive's part of a batch's structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// Superquadric with these exponents (each 2, 4, 6 or 8).
    Superquadric([u8; 3]),
    /// The cone form.
    Cone,
}

/// Where a primitive sits in its body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Placement {
    /// At the origin, unrotated: no second transform.
    Origin,
    /// Offset, unrotated: x − p_off (equal to R_offᵀ(x − p_off) with R_off = I up to the sign
    /// of zeros, which S never sees: every coordinate enters squared or through |·|).
    Translated,
    /// Offset and rotated.
    Posed,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Slot {
    kind: Kind,
    placement: Placement,
}

/// Per-lane constants of one primitive slot.
#[derive(Debug, Clone, Default)]
struct SlotLanes {
    /// Superquadric: 1/h per axis; cone: r_mid, slope, radial_scale, 1/c and its cap's z, 1/ρ²,
    /// offset ([`super::ApexCap`]).
    params: [Wide; CONE_PARAMS],
    /// R_off, entry (i, j) at 3i + j (used when `Posed`).
    rotation: [Wide; 9],
    /// p_off.
    translation: [Wide; 3],
}

/// Up to [`WIDTH`] obstacles of one structure.
#[derive(Debug, Clone)]
struct Batch {
    slots: Vec<(Slot, SlotLanes)>,
    /// Obstacle index per lane; lanes past `count` repeat the last one (their results are dropped).
    obstacles: [usize; WIDTH],
    /// The obstacles' indices counted in f64s of the poses (for the AVX-512 gather).
    strided: [i64; WIDTH],
    count: usize,
    /// Per lane: the obstacle's margin and weight.
    margin: Wide,
    weight: Wide,
    /// Every obstacle is one sphere at its body origin ([`ObstacleShape::ball`]): S from the
    /// squared distance to the centre, 1/R in the slot's first parameter.
    ball: bool,
}

/// The obstacles packed for the wide kernel, with the buffers its calls reuse.
#[derive(Debug, Clone, Default)]
pub struct Batches {
    ids: Vec<u64>,
    batches: Vec<Batch>,
    /// Obstacles evaluated one at a time by the point-major kernel.
    single: Vec<usize>,
    /// Of those, the ones with a batch structure, each packed alone (every lane the same
    /// obstacle) for the AVX-512 point-major kernel.
    single_packed: Vec<Batch>,
    /// The points, [`WIDTH`] per chunk, lane-wise (the last chunk padded with its last point).
    chunks: Vec<[Wide; 3]>,
    /// The points packed for the point-major kernel of [`super::batch`] (filled when used).
    soa: PointsSoa,
    /// The points with their codes, for the AVX-512 batches (filled when used).
    coded: Vec<CodedPoint>,
}

/// The output rows of [`Batches::pseudo_distances`], and the least d̂ written.
struct Rows<'a> {
    d_tilde: &'a mut [f64],
    d_hat: &'a mut [f64],
    closest: &'a mut [(usize, usize)],
    least: Least,
}

impl Rows<'_> {
    #[inline(always)]
    fn set(&mut self, i: usize, (d_tilde, d_hat): (f64, f64), m: MinValue) {
        self.d_tilde[i] = d_tilde;
        self.d_hat[i] = d_hat;
        self.closest[i] = (m.point, m.primitive);
        self.least.offer(d_hat, i);
    }
}

/// The least d̂ offered so far and its obstacle: ties go to the lesser index, NaN is never kept.
#[derive(Debug, Clone, Copy)]
struct Least {
    value: f64,
    index: usize,
}

impl Least {
    fn new() -> Self {
        Self {
            value: f64::INFINITY,
            index: usize::MAX,
        }
    }

    #[inline(always)]
    fn offer(&mut self, value: f64, index: usize) {
        if value < self.value || (value == self.value && index < self.index) {
            *self = Self { value, index };
        }
    }

    /// The obstacle of the least d̂, `None` if none was below +∞.
    fn index(&self) -> Option<usize> {
        (self.value < f64::INFINITY).then_some(self.index)
    }
}

impl Batches {
    /// The pseudo-distance of every obstacle at its pose (base frame) from the points [29–31], in
    /// the obstacles' order: d̃ᵢ and d̂ᵢ ([`ObstacleShape::pseudo_distance`] of min S over points
    /// and primitives — the same values as [`min_value_at_points`] obstacle by obstacle) and the
    /// (point, primitive) reaching it. Returns the obstacle of the least d̂ (ties to the first),
    /// `None` when there is none below +∞ (no obstacles or no points). Shapes and poses pair up;
    /// extra entries of either are ignored.
    pub fn pseudo_distances(
        &mut self,
        shapes: &[ObstacleShape],
        poses_base_body: &[Isometry3<f64>],
        points: &[Vector3<f64>],
        d_tilde: &mut Vec<f64>,
        d_hat: &mut Vec<f64>,
        closest: &mut Vec<(usize, usize)>,
    ) -> Option<usize> {
        let n = shapes.len().min(poses_base_body.len());
        let (shapes, poses_base_body) = (&shapes[..n], &poses_base_body[..n]);
        self.sync(shapes);
        // Every entry is written below (each obstacle is in `single` or in a batch).
        d_tilde.resize(n, f64::INFINITY);
        d_hat.resize(n, f64::INFINITY);
        closest.resize(n, (0, 0));
        let mut rows = Rows {
            d_tilde,
            d_hat,
            closest,
            least: Least::new(),
        };
        if points.is_empty() {
            rows.d_tilde.fill(f64::INFINITY);
            rows.d_hat.fill(f64::INFINITY);
            rows.closest.fill((0, 0));
            return None;
        }
        let mut packed = self.single_packed.iter().peekable();
        #[cfg(target_arch = "x86_64")]
        let avx512 = crate::cpu::has_avx512();
        #[cfg(not(target_arch = "x86_64"))]
        let avx512 = false;
        if avx512 && !self.single_packed.is_empty() {
            // Written in place, lane by lane (every entry of every chunk is overwritten).
            self.chunks
                .resize(points.len().div_ceil(WIDTH), [[0.0; WIDTH]; 3]);
            let last = points[points.len() - 1];
            for (k, chunk) in self.chunks.iter_mut().enumerate() {
                for l in 0..WIDTH {
                    let p = points.get(k * WIDTH + l).unwrap_or(&last);
                    chunk[0][l] = p.x;
                    chunk[1][l] = p.y;
                    chunk[2][l] = p.z;
                }
            }
        }
        let mut soa_filled = false;
        for &i in &self.single {
            let batch = packed.next_if(|b| b.obstacles[0] == i);
            #[cfg(target_arch = "x86_64")]
            if let Some(batch) = batch
                && avx512
            {
                // SAFETY: the processor has AVX-512F and FMA (checked above).
                let (value, code) =
                    unsafe { point_major_avx512(batch, poses_base_body, &self.chunks) };
                let m = decode(value, code);
                rows.set(i, shapes[i].pseudo_distance(m.value), m);
                continue;
            }
            let _ = batch;
            if !soa_filled {
                self.soa.fill(points);
                soa_filled = true;
            }
            let pose = &poses_base_body[i];
            let rotation = pose.rotation.to_rotation_matrix();
            let m = min_value_at_points(
                &shapes[i],
                rotation.matrix(),
                &pose.translation.vector,
                &self.soa,
            );
            rows.set(i, shapes[i].pseudo_distance(m.value), m);
        }
        #[cfg(all(target_arch = "x86_64", target_pointer_width = "64"))]
        if avx512 {
            if !self.batches.is_empty() {
                CodedPoint::fill(points, &mut self.coded);
                // SAFETY: the processor has AVX-512F, AVX-512DQ and FMA (checked above).
                unsafe { batches_avx512(&self.batches, poses_base_body, &self.coded, &mut rows) };
            }
            return rows.least.index();
        }
        batches_portable(&self.batches, poses_base_body, points, &mut rows);
        rows.least.index()
    }

    /// Rebuilds the packing when the obstacles' geometry changed.
    fn sync(&mut self, shapes: &[ObstacleShape]) {
        let same = self.ids.len() == shapes.len()
            && self
                .ids
                .iter()
                .zip(shapes)
                .all(|(id, s)| *id == s.geometry_id());
        if same {
            return;
        }
        self.ids.clear();
        self.ids
            .extend(shapes.iter().map(ObstacleShape::geometry_id));
        self.batches.clear();
        self.single.clear();
        self.single_packed.clear();
        // (structure, balls?) and the members.
        type Group = ((Vec<Slot>, bool), Vec<usize>);
        let mut groups: Vec<Group> = Vec::new();
        for (i, shape) in shapes.iter().enumerate() {
            let Some(structure) = structure(shape) else {
                self.single.push(i);
                continue;
            };
            let structure = (structure, shape.ball().is_some());
            match groups.iter_mut().find(|(s, _)| *s == structure) {
                Some((_, members)) => members.push(i),
                None => groups.push((structure, vec![i])),
            }
        }
        for ((structure, _), members) in groups {
            for chunk in members.chunks(WIDTH) {
                if chunk.len() < MIN_BATCH {
                    self.single.extend_from_slice(chunk);
                } else {
                    self.batches.push(pack(shapes, &structure, chunk));
                }
            }
        }
        self.single.sort_unstable();
        for &i in &self.single {
            if let Some(structure) = structure(&shapes[i]) {
                self.single_packed.push(pack(shapes, &structure, &[i]));
            }
        }
    }
}

/// The rows of every batch by [`batch_min`], lane by lane.
fn batches_portable(
    batches: &[Batch],
    poses: &[Isometry3<f64>],
    points: &[Vector3<f64>],
    rows: &mut Rows,
) {
    for batch in batches {
        let (value, code) = batch_min(batch, poses, points);
        for lane in 0..batch.count {
            let (margin, weight) = (batch.margin[lane], batch.weight[lane]);
            let m = decode(value[lane], code[lane]);
            rows.set(
                batch.obstacles[lane],
                pseudo_distance(m.value, margin, weight),
                m,
            );
        }
    }
}

/// The batch structure of a shape, `None` if it has an exponent the wide kernel does not unroll.
fn structure(shape: &ObstacleShape) -> Option<Vec<Slot>> {
    if shape.primitives().len() >= PRIMITIVE_CODES as usize {
        return None;
    }
    shape
        .primitives()
        .iter()
        .map(|p| {
            let kind = match p.implicit {
                Implicit::Superquadric { exponents, .. } => {
                    let mut e = [0u8; 3];
                    for (slot, x) in e.iter_mut().zip(exponents) {
                        *slot = match x.e {
                            Exponent::Two => 2,
                            Exponent::Int(n @ (4 | 6 | 8)) => n as u8,
                            _ => return None,
                        };
                    }
                    Kind::Superquadric(e)
                }
                Implicit::Cone { .. } => Kind::Cone,
            };
            let placement = if p.identity {
                Placement::Origin
            } else if p.is_unrotated() {
                Placement::Translated
            } else {
                Placement::Posed
            };
            Some(Slot { kind, placement })
        })
        .collect()
}

fn pack(shapes: &[ObstacleShape], structure: &[Slot], members: &[usize]) -> Batch {
    let last = *members.last().expect("a batch has members");
    let obstacles: [usize; WIDTH] = std::array::from_fn(|l| *members.get(l).unwrap_or(&last));
    let slots = structure
        .iter()
        .enumerate()
        .map(|(j, &slot)| {
            let mut lanes = SlotLanes::default();
            for (l, &i) in obstacles.iter().enumerate() {
                let placed = &shapes[i].primitives()[j];
                let params = match placed.implicit {
                    Implicit::Superquadric { inv_h, .. } => {
                        [inv_h[0], inv_h[1], inv_h[2], 0.0, 0.0, 0.0, 0.0]
                    }
                    Implicit::Cone {
                        r_mid,
                        slope,
                        radial_scale,
                        inv_c,
                        cap,
                    } => [
                        r_mid,
                        slope,
                        radial_scale,
                        inv_c,
                        cap.z,
                        cap.inv_r2,
                        cap.offset,
                    ],
                };
                for (w, v) in lanes.params.iter_mut().zip(params) {
                    w[l] = v;
                }
                let r = &placed.rotation_body_primitive;
                for a in 0..3 {
                    for b in 0..3 {
                        lanes.rotation[3 * a + b][l] = r[(a, b)];
                    }
                }
                let t = placed.pose_body_primitive.translation.vector;
                for a in 0..3 {
                    lanes.translation[a][l] = t[a];
                }
            }
            (slot, lanes)
        })
        .collect();
    const { assert!(std::mem::size_of::<Isometry3<f64>>().is_multiple_of(8)) };
    let pose_len = std::mem::size_of::<Isometry3<f64>>() / 8;
    Batch {
        slots,
        strided: obstacles.map(|i| (i * pose_len) as i64),
        obstacles,
        count: members.len(),
        margin: obstacles.map(|i| shapes[i].margin()),
        weight: obstacles.map(|i| shapes[i].weight()),
        ball: shapes[last].ball().is_some(),
    }
}

/// (min S, code) of a batch on a processor without AVX-512 (which [`batches_avx512`] serves).
fn batch_min(batch: &Batch, poses: &[Isometry3<f64>], points: &[Vector3<f64>]) -> (Wide, Wide) {
    #[cfg(target_arch = "x86_64")]
    {
        if crate::cpu::has_avx2() {
            // SAFETY: the processor has AVX2 and FMA (checked just above).
            return unsafe { batch_min_avx2(batch, poses, points) };
        }
    }
    batch_min_kernel(batch, poses, points)
}

/// The rows of every batch by [`avx512::batch_min`], with d̃, d̂, the codes' decoding and the
/// least d̂ lane-wise: the same values as [`Rows::set`] of [`pseudo_distance`] (every lane divided)
/// and [`decode`]. It loads the batches' obstacle indices as i64 lanes, hence 64-bit pointers.
#[cfg(all(target_arch = "x86_64", target_pointer_width = "64"))]
#[target_feature(enable = "avx512f,avx512dq,fma")]
unsafe fn batches_avx512(
    batches: &[Batch],
    poses: &[Isometry3<f64>],
    points: &[CodedPoint],
    rows: &mut Rows,
) {
    use avx512::{load, store, store_i64};
    use std::arch::x86_64::*;
    let mut least = _mm512_set1_pd(f64::INFINITY);
    let mut least_index = _mm512_set1_epi64(i64::MAX);
    for batch in batches {
        let (value, code) = avx512::batch_min(batch, poses, points);
        let d_tilde = _mm512_sub_pd(value, load(&batch.margin));
        let d_hat = _mm512_div_pd(d_tilde, load(&batch.weight));
        let code = _mm512_cvttpd_epi64(code);
        // `decode` lane-wise.
        let point = _mm512_srli_epi64::<PRIMITIVE_BITS>(code);
        let primitive = _mm512_and_si512(code, _mm512_set1_epi64(PRIMITIVE_MASK));
        // Ties to the lesser obstacle index (batches are not in index order); lanes past
        // `count` repeat an obstacle and are left out.
        // SAFETY: eight usizes of 64 bits (the function's cfg).
        let index = unsafe { _mm512_loadu_epi64(batch.obstacles.as_ptr().cast()) };
        let tied = _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(d_hat, least)
            & _mm512_cmplt_epi64_mask(index, least_index);
        let better = (_mm512_cmp_pd_mask::<_CMP_LT_OQ>(d_hat, least) | tied)
            & ((1u16 << batch.count) - 1) as __mmask8;
        least = _mm512_mask_blend_pd(better, least, d_hat);
        least_index = _mm512_mask_blend_epi64(better, least_index, index);
        let (d_tilde, d_hat) = (store(d_tilde), store(d_hat));
        let (point, primitive) = (store_i64(point), store_i64(primitive));
        for lane in 0..batch.count {
            let i = batch.obstacles[lane];
            debug_assert!(i < rows.d_tilde.len() && i < rows.d_hat.len() && i < rows.closest.len());
            // SAFETY: the batches were packed from the shapes that the rows are sized to (every
            // obstacle index is below their count).
            unsafe {
                *rows.d_tilde.get_unchecked_mut(i) = d_tilde[lane];
                *rows.d_hat.get_unchecked_mut(i) = d_hat[lane];
                *rows.closest.get_unchecked_mut(i) =
                    (point[lane] as usize, primitive[lane] as usize);
            }
        }
    }
    let (least, least_index) = (store(least), store_i64(least_index));
    for lane in 0..WIDTH {
        rows.least.offer(least[lane], least_index[lane] as usize);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx512 {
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
    pub(super) fn ball_point_major(
        c: &[__m512d; 3],
        inv_r: f64,
        chunks: &[[Wide; 3]],
    ) -> (f64, f64) {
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
}

/// (point, primitive) as one f64 lane (exact: both below 2²⁰ · 2³³).
#[inline(always)]
fn encode(point: usize, primitive: usize) -> f64 {
    (point as f64) * PRIMITIVE_CODES + primitive as f64
}

/// Bits of a code below its point: the primitive's index.
const PRIMITIVE_BITS: u32 = 20;
const PRIMITIVE_CODES: f64 = (1u64 << PRIMITIVE_BITS) as f64;
const PRIMITIVE_MASK: i64 = (1 << PRIMITIVE_BITS) - 1;

/// A point and the codes of its primitives 0 and 1 ([`encode`]), for the AVX-512 batch kernels:
/// they broadcast the codes from memory instead of counting them in a register.
#[derive(Debug, Clone, Copy)]
struct CodedPoint {
    at: Vector3<f64>,
    codes: [f64; 2],
}

impl CodedPoint {
    /// The points with their codes, in `out` (cleared first).
    fn fill(points: &[Vector3<f64>], out: &mut Vec<CodedPoint>) {
        out.clear();
        out.extend(points.iter().enumerate().map(|(k, p)| CodedPoint {
            at: *p,
            codes: [encode(k, 0), encode(k, 1)],
        }));
    }
}

#[inline(always)]
fn decode(value: f64, code: f64) -> MinValue {
    // SAFETY: every code is `encode` of a point and a primitive index (or 0): a non-negative
    // integer below 2⁶³ (fewer than 2⁴³ points fit in memory) — the bare conversion instruction,
    // without `as`'s saturation checks.
    let code: i64 = unsafe { code.to_int_unchecked() };
    MinValue {
        value,
        point: (code >> PRIMITIVE_BITS) as usize,
        primitive: (code & PRIMITIVE_MASK) as usize,
    }
}

/// [`avx512::point_major`] with the pose of the batch's obstacle.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
unsafe fn point_major_avx512(
    batch: &Batch,
    poses: &[Isometry3<f64>],
    chunks: &[[Wide; 3]],
) -> (f64, f64) {
    use avx512::*;
    use std::arch::x86_64::_mm512_set1_pd;
    // One obstacle: its pose broadcast (no gather).
    let pose = &poses[batch.obstacles[0]];
    let c = broadcast(&pose.translation.vector);
    if batch.ball {
        return ball_point_major(&c, batch.slots[0].1.params[0][0], chunks);
    }
    let q = pose.rotation.coords;
    let r = rotation(&[
        _mm512_set1_pd(q[0]),
        _mm512_set1_pd(q[1]),
        _mm512_set1_pd(q[2]),
        _mm512_set1_pd(q[3]),
    ]);
    match batch.slots.as_slice() {
        [(base, base_lanes), (top, top_lanes)] if is_cylinder_cone(base, top) => {
            cylinder_cone_point_major(&r, &c, base_lanes, top_lanes, chunks)
        }
        _ => point_major(batch, &r, &c, chunks),
    }
}

/// The paper's hybrid: a cylinder (exponents 2, 2, 8) at the body origin with a cone offset
/// along it (translated, unrotated).
fn is_cylinder_cone(base: &Slot, top: &Slot) -> bool {
    base.kind == Kind::Superquadric([2, 2, 8])
        && base.placement == Placement::Origin
        && top.kind == Kind::Cone
        && top.placement == Placement::Translated
}

/// [`gather_poses`] by the processor's gather, one per component (measured: 1 % faster at
/// N = 1000 than building the lanes one by one, and 1.5 % faster than a load-and-transpose).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,fma")]
#[inline]
fn gather_poses_avx512(
    batch: &Batch,
    poses: &[Isometry3<f64>],
) -> (
    [std::arch::x86_64::__m512d; 4],
    [std::arch::x86_64::__m512d; 3],
) {
    use std::arch::x86_64::*;
    // Where the quaternion's and the translation's f64s sit in a pose.
    let first = &poses[0];
    let start = first as *const Isometry3<f64> as usize;
    let q_at = (first.rotation.coords.as_ptr() as usize - start) / 8;
    let c_at = (first.translation.vector.as_ptr() as usize - start) / 8;
    let base = poses.as_ptr().cast::<f64>();
    // SAFETY: eight i64s.
    let index = unsafe { _mm512_loadu_epi64(batch.strided.as_ptr()) };
    // SAFETY: every obstacle index is below `poses.len()` (the batch was packed for these
    // shapes, paired with as many poses), so every address is inside the slice.
    let at = |k: usize| unsafe { _mm512_i64gather_pd::<8>(index, base.add(k)) };
    (
        [at(q_at), at(q_at + 1), at(q_at + 2), at(q_at + 3)],
        [at(c_at), at(c_at + 1), at(c_at + 2)],
    )
}

/// The batch's quaternions (i, j, k, w) and translations, lane-wise.
#[inline(always)]
fn gather_poses(batch: &Batch, poses: &[Isometry3<f64>]) -> ([Wide; 4], [Wide; 3]) {
    let mut q = [[0.0; WIDTH]; 4];
    let mut c = [[0.0; WIDTH]; 3];
    for (l, &i) in batch.obstacles.iter().enumerate() {
        let pose = &poses[i];
        for a in 0..4 {
            q[a][l] = pose.rotation.coords[a];
        }
        for a in 0..3 {
            c[a][l] = pose.translation.vector[a];
        }
    }
    (q, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn batch_min_avx2(
    batch: &Batch,
    poses: &[Isometry3<f64>],
    points: &[Vector3<f64>],
) -> (Wide, Wide) {
    batch_min_kernel(batch, poses, points)
}

/// x' = Rᵀ(x − t) per lane, R's entry (i, j) at 3i + j — the expression order of the point-major
/// kernel's `transform`.
#[inline(always)]
fn transform(r: &[Wide; 9], t: &[Wide; 3], x: &[Wide; 3]) -> [Wide; 3] {
    let mut out = [[0.0; WIDTH]; 3];
    for l in 0..WIDTH {
        let (dx, dy, dz) = (x[0][l] - t[0][l], x[1][l] - t[1][l], x[2][l] - t[2][l]);
        for a in 0..3 {
            out[a][l] = r[6 + a][l].mul_add(dz, r[3 + a][l].mul_add(dy, r[a][l] * dx));
        }
    }
    out
}

/// s += |u·inv_h|^e per lane; e ∈ {2, 4, 6, 8}.
#[inline(always)]
fn add_term(s: &mut Wide, u: &Wide, inv_h: &Wide, e: u8) {
    macro_rules! lanes {
        ($e:expr) => {{
            for l in 0..WIDTH {
                s[l] += power((u[l] * inv_h[l]).abs(), $e);
            }
        }};
    }
    match e {
        2 => lanes!(2.0),
        4 => lanes!(4.0),
        6 => lanes!(6.0),
        _ => lanes!(8.0),
    }
}

#[inline(always)]
fn batch_min_kernel(
    batch: &Batch,
    poses: &[Isometry3<f64>],
    points: &[Vector3<f64>],
) -> (Wide, Wide) {
    // The poses, lane-wise: translation and nalgebra's quaternion-to-matrix formula.
    let (q, c) = gather_poses(batch, poses);
    if batch.ball {
        let mut best: Wide = [f64::INFINITY; WIDTH];
        let mut best_code: Wide = [0.0; WIDTH];
        for (k, p) in points.iter().enumerate() {
            for l in 0..WIDTH {
                let centre = Vector3::new(c[0][l], c[1][l], c[2][l]);
                let q = squared_distance(p, &centre);
                if q < best[l] {
                    best[l] = q;
                    best_code[l] = encode(k, 0);
                }
            }
        }
        let inv_r = &batch.slots[0].1.params[0];
        return (
            std::array::from_fn(|l| ball_value(best[l], inv_r[l])),
            best_code,
        );
    }
    let mut r = [[0.0; WIDTH]; 9];
    for l in 0..WIDTH {
        let (i, j, k, w) = (q[0][l], q[1][l], q[2][l], q[3][l]);
        let (ww, ii, jj, kk) = (w * w, i * i, j * j, k * k);
        let (ij, wk, wj) = (i * j * 2.0, w * k * 2.0, w * j * 2.0);
        let (ik, jk, wi) = (i * k * 2.0, j * k * 2.0, w * i * 2.0);
        r[0][l] = ww + ii - jj - kk;
        r[1][l] = ij - wk;
        r[2][l] = wj + ik;
        r[3][l] = wk + ij;
        r[4][l] = ww - ii + jj - kk;
        r[5][l] = jk - wi;
        r[6][l] = ik - wj;
        r[7][l] = wi + jk;
        r[8][l] = ww - ii - jj + kk;
    }
    let mut best: Wide = [f64::INFINITY; WIDTH];
    let mut best_code: Wide = [0.0; WIDTH];
    for (k, p) in points.iter().enumerate() {
        let broadcast = [[p.x; WIDTH], [p.y; WIDTH], [p.z; WIDTH]];
        let body = transform(&r, &c, &broadcast);
        let mut here: Wide = [f64::INFINITY; WIDTH];
        let mut here_code: Wide = [0.0; WIDTH];
        for (j, (slot, lanes)) in batch.slots.iter().enumerate() {
            let local = match slot.placement {
                Placement::Origin => body,
                Placement::Translated => {
                    let t = &lanes.translation;
                    std::array::from_fn(|a| std::array::from_fn(|l| body[a][l] - t[a][l]))
                }
                Placement::Posed => transform(&lanes.rotation, &lanes.translation, &body),
            };
            let mut s: Wide = [0.0; WIDTH];
            match slot.kind {
                Kind::Superquadric(e) => {
                    add_term(&mut s, &local[0], &lanes.params[0], e[0]);
                    add_term(&mut s, &local[1], &lanes.params[1], e[1]);
                    add_term(&mut s, &local[2], &lanes.params[2], e[2]);
                    s = s.map(clamped);
                }
                Kind::Cone => {
                    let [
                        r_mid,
                        slope,
                        radial_scale,
                        inv_c,
                        cap_z,
                        cap_inv_r2,
                        cap_offset,
                    ] = &lanes.params;
                    for l in 0..WIDTH {
                        let cap = ApexCap {
                            z: cap_z[l],
                            inv_r2: cap_inv_r2[l],
                            offset: cap_offset[l],
                        };
                        let (r, sum, cap_sum) = cone_sum(
                            local[0][l],
                            local[1][l],
                            local[2][l],
                            r_mid[l],
                            slope[l],
                            radial_scale[l],
                            inv_c[l],
                            &cap,
                        );
                        s[l] = cone_value(r, sum, cap_sum);
                    }
                }
            }
            let code = encode(k, j);
            for l in 0..WIDTH {
                let better = s[l] < here[l];
                here[l] = if better { s[l] } else { here[l] };
                here_code[l] = if better { code } else { here_code[l] };
            }
        }
        for l in 0..WIDTH {
            let better = here[l] < best[l];
            best[l] = if better { here[l] } else { best[l] };
            best_code[l] = if better { here_code[l] } else { best_code[l] };
        }
    }
    (best, best_code)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::{Envelope, Primitive, TERM_CAP, inverse_transform};
    use nalgebra::{Translation3, UnitQuaternion};

    /// What [`Batches::pseudo_distances`] gives.
    #[derive(Debug, Default, PartialEq)]
    struct Output {
        d_tilde: Vec<f64>,
        d_hat: Vec<f64>,
        closest: Vec<(usize, usize)>,
        best: Option<usize>,
    }

    impl Output {
        fn of(
            batches: &mut Batches,
            shapes: &[ObstacleShape],
            poses: &[Isometry3<f64>],
            points: &[Vector3<f64>],
        ) -> Output {
            let mut rows = Output::default();
            rows.best = batches.pseudo_distances(
                shapes,
                poses,
                points,
                &mut rows.d_tilde,
                &mut rows.d_hat,
                &mut rows.closest,
            );
            rows
        }
    }

    /// The portable kernel's (min S, code) of `batch` are the AVX2 and the AVX-512 kernels' (those
    /// that the processor runs), to the bit.
    fn assert_kernels_agree(batch: &Batch, poses: &[Isometry3<f64>], points: &[Vector3<f64>]) {
        let portable = batch_min_kernel(batch, poses, points);
        #[cfg(target_arch = "x86_64")]
        {
            if crate::cpu::has_avx2() {
                // SAFETY: the processor has AVX2 and FMA (checked just above).
                assert_eq!(portable, unsafe { batch_min_avx2(batch, poses, points) });
            }
            if crate::cpu::has_avx512() {
                #[target_feature(enable = "avx512f,fma")]
                fn wide(
                    batch: &Batch,
                    poses: &[Isometry3<f64>],
                    points: &[Vector3<f64>],
                ) -> [Wide; 2] {
                    let mut coded = Vec::new();
                    CodedPoint::fill(points, &mut coded);
                    let (best, code) = avx512::batch_min(batch, poses, &coded);
                    [avx512::store(best), avx512::store(code)]
                }
                // SAFETY: the processor has AVX-512F and FMA (checked just above).
                assert_eq!([portable.0, portable.1], unsafe {
                    wide(batch, poses, points)
                });
            }
        }
    }

    /// A cylinder with a truncated cone stacked off its axis, the cone tilted by `tilt` about x
    /// (0: only translated, the cylinder + cone kernel; else the general one).
    fn stack(r: f64, tilt: f64) -> ObstacleShape {
        let primitives = crate::geometry::tests::cylinder_and_cone(r, tilt);
        ObstacleShape::new(&primitives, 0.1, 1.0, Envelope::Enclosing).unwrap()
    }

    fn shapes() -> Vec<ObstacleShape> {
        // Weights of 1 (d̂ = d̃) and not (the division) in the same batches.
        let mut count = 0;
        let mut single = |p: Primitive| {
            count += 1;
            let weight = if count % 3 == 0 { 1.7 } else { 1.0 };
            ObstacleShape::single(p, 0.1, weight, Envelope::Paper).unwrap()
        };
        (0..29)
            .map(|i| match i % 5 {
                0 => single(Primitive::Sphere {
                    radius: 0.2 + 0.01 * i as f64,
                }),
                1 => stack(0.2 + 0.005 * i as f64, 0.1),
                4 => stack(0.2 + 0.005 * i as f64, 0.0),
                2 => single(Primitive::Cuboid {
                    half_extents: [0.3, 0.2, 0.1 + 0.01 * i as f64],
                }),
                // Non-integer exponents: always the point-major kernel.
                _ => single(Primitive::Superquadric {
                    semi_axes: [0.2, 0.3, 0.4],
                    half_exponents: [1.5, 1.0, 2.0],
                }),
            })
            .collect()
    }

    #[test]
    fn batches_agree_with_the_point_major_kernel_to_the_bit() {
        let shapes = shapes();
        let poses: Vec<Isometry3<f64>> = (0..shapes.len())
            .map(|i| {
                let f = i as f64;
                Isometry3::from_parts(
                    Translation3::new((f * 0.37).sin(), (f * 0.91).cos(), 0.05 * f),
                    UnitQuaternion::from_euler_angles(0.3 * f, -0.2 * f, 0.7 * f),
                )
            })
            .collect();
        let mut batches = Batches::default();
        for n in [0usize, 1, 4, 10, 16] {
            let points: Vec<Vector3<f64>> = (0..n)
                .map(|k| {
                    let k = k as f64;
                    Vector3::new((k * 0.7).sin(), (k * 1.3).cos(), 0.1 * k)
                })
                .collect();
            let mut soa = PointsSoa::default();
            soa.fill(&points);
            for count in [shapes.len(), 2, 12] {
                let got = Output::of(&mut batches, &shapes[..count], &poses[..count], &points);
                let mut want = Output::default();
                for (i, shape) in shapes[..count].iter().enumerate() {
                    let rotation = poses[i].rotation.to_rotation_matrix();
                    let m = min_value_at_points(
                        shape,
                        rotation.matrix(),
                        &poses[i].translation.vector,
                        &soa,
                    );
                    let (d_tilde, d_hat) = shape.pseudo_distance(m.value);
                    want.d_tilde.push(d_tilde);
                    want.d_hat.push(d_hat);
                    want.closest.push((m.point, m.primitive));
                }
                // The least d̂, the first of equals (obstacles 0 and 5 are the same sphere at
                // different poses, never tied; the order is checked by `ties_go_to_the_first`).
                want.best = want
                    .d_hat
                    .iter()
                    .enumerate()
                    .fold(None, |best: Option<(usize, f64)>, (i, &d)| match best {
                        Some((_, b)) if d >= b => best,
                        _ if d < f64::INFINITY => Some((i, d)),
                        _ => best,
                    })
                    .map(|(i, _)| i);
                assert_eq!(got, want, "{count} obstacles, {n} points");
                // Every kernel this processor runs (the dispatch above takes AVX-512 where it
                // can), and the portable rows: the batched ones cleared, then written again
                // (with points: without, every row is +∞ before any kernel runs).
                for batch in &batches.batches {
                    assert_kernels_agree(batch, &poses[..count], &points);
                }
                if points.is_empty() {
                    continue;
                }
                let mut again = Output {
                    d_tilde: got.d_tilde.clone(),
                    d_hat: got.d_hat.clone(),
                    closest: got.closest.clone(),
                    best: None,
                };
                let mut rows = Rows {
                    d_tilde: &mut again.d_tilde,
                    d_hat: &mut again.d_hat,
                    closest: &mut again.closest,
                    least: Least::new(),
                };
                for &i in &batches.single {
                    rows.least.offer(rows.d_hat[i], i);
                }
                for batch in &batches.batches {
                    for &i in &batch.obstacles {
                        (rows.d_tilde[i], rows.d_hat[i], rows.closest[i]) = (0.0, 0.0, (9, 9));
                    }
                }
                batches_portable(&batches.batches, &poses[..count], &points, &mut rows);
                again.best = rows.least.index();
                assert_eq!(again, got, "portable rows, {count} obstacles, {n} points");
            }
        }
        // Every batched structure was used: spheres, stacks with a rotated and with a translated
        // cone, cuboids (6, 6, 5, 6); the 6 non-integer superquadrics went one by one.
        Output::of(&mut batches, &shapes, &poses, &[]);
        let placements: Vec<Vec<Placement>> = batches
            .batches
            .iter()
            .map(|b| b.slots.iter().map(|(s, _)| s.placement).collect())
            .collect();
        use Placement::*;
        assert_eq!(
            placements,
            [
                vec![Origin],
                vec![Origin, Posed],
                vec![Origin],
                vec![Origin, Translated]
            ]
        );
        assert_eq!(batches.single.len(), 6);
    }

    /// The AVX-512 general and point-major kernels skip a cone where its bound shows it cannot
    /// win: around the cones (on the axis, at the surface, past the apex where r(z) ≤ 0, far
    /// out), batched and one by one, every result is the portable kernel's and the scalar S's,
    /// to the bit, and both primitives win somewhere.
    #[test]
    fn cones_are_skipped_only_where_they_cannot_win() {
        // Eight translated cones (the cylinder + cone kernel), four rotated (the general one);
        // one obstacle alone goes to the point-major kernel.
        let shapes: Vec<ObstacleShape> = (0..12)
            .map(|i| stack(0.25 + 0.01 * i as f64, if i < 8 { 0.0 } else { 0.2 }))
            .collect();
        let poses: Vec<Isometry3<f64>> = (0..shapes.len())
            .map(|i| {
                let f = i as f64;
                Isometry3::from_parts(
                    Translation3::new(0.3 * (f * 0.37).sin(), 0.2 * (f * 0.91).cos(), 0.02 * f),
                    UnitQuaternion::from_euler_angles(0.05 * f, -0.03 * f, 0.1 * f),
                )
            })
            .collect();
        // Points about the cone of obstacle 0 (cone frame: apex at z = 1): on the axis, near
        // the surface, beyond the apex, and far away.
        let mut points = Vec::new();
        for k in 0..120 {
            let f = k as f64;
            let a = [0.0, 0.05, 0.15, 0.3, 1.5][k % 5];
            let z = -1.0 + 3.0 * ((f * 0.618).fract());
            let local = Vector3::new(a * (f * 1.3).cos(), 0.1 + a * (f * 1.3).sin(), 0.7 + z);
            points.push(poses[0] * nalgebra::Point3::from(local));
        }
        let points: Vec<Vector3<f64>> = points.iter().map(|p| p.coords).collect();
        let mut batches = Batches::default();
        let mut soa = PointsSoa::default();
        let mut winners = [0usize; 2];
        for set in points.chunks(10) {
            soa.fill(set);
            for count in [shapes.len(), 1] {
                let got = Output::of(&mut batches, &shapes[..count], &poses[..count], set);
                for (i, shape) in shapes[..count].iter().enumerate() {
                    let rotation = poses[i].rotation.to_rotation_matrix();
                    let m = min_value_at_points(
                        shape,
                        rotation.matrix(),
                        &poses[i].translation.vector,
                        &soa,
                    );
                    assert_eq!(got.d_tilde[i], shape.pseudo_distance(m.value).0);
                    assert_eq!(got.closest[i], (m.point, m.primitive));
                    winners[m.primitive] += 1;
                }
                for batch in &batches.batches {
                    assert_kernels_agree(batch, &poses[..count], set);
                }
            }
        }
        assert!(winners[0] > 10 && winners[1] > 10, "{winners:?}");
    }

    /// The cone's bound without the division is below S in every lane (−∞ allowed where a
    /// term is tiny) and within 2⁻¹¹ of it where it applies: on the axis, at tiny and huge
    /// scales, past the apex, with either slope, with and without the apex cap.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_cone_bound_is_below_its_value_and_close_to_it() {
        if !crate::cpu::has_avx512() {
            return;
        }
        #[target_feature(enable = "avx512f,fma")]
        fn check() {
            use super::avx512::{ConeTerms, load, store};
            let mut state = 0x2545_f491_4f6c_dd1du64;
            let mut uniform = move || {
                state = state
                    .wrapping_mul(6_364_136_223_846_793_005)
                    .wrapping_add(1_442_695_040_888_963_407);
                (state >> 11) as f64 / (1u64 << 53) as f64
            };
            let (mut bounded, mut unbounded) = (0, 0);
            for round in 0..20_000 {
                let scale = [1.0, 1e-3, 1e-130, 1e-200, 1e100, 1e150][round % 6];
                let mut lanes = [[0.0; WIDTH]; 10];
                for l in 0..WIDTH {
                    let axis = l == 0 || uniform() < 0.1;
                    lanes[0][l] = if axis {
                        0.0
                    } else {
                        scale * (2.0 * uniform() - 1.0)
                    };
                    lanes[1][l] = if axis {
                        0.0
                    } else {
                        scale * (2.0 * uniform() - 1.0)
                    };
                    lanes[2][l] = 3.0 * (2.0 * uniform() - 1.0);
                    lanes[3][l] = 0.05 + 0.3 * uniform();
                    lanes[4][l] = 0.4 * (2.0 * uniform() - 1.0);
                    lanes[5][l] = 0.8 + 0.4 * uniform();
                    lanes[6][l] = 1.0 / (0.1 + uniform());
                    // The apex cap: on (offset 0) or off (+∞).
                    lanes[7][l] = 0.4 * (2.0 * uniform() - 1.0);
                    lanes[8][l] = 1.0 / (0.01 + uniform()).powi(2);
                    lanes[9][l] = if uniform() < 0.5 { 0.0 } else { f64::INFINITY };
                }
                let local = [load(&lanes[0]), load(&lanes[1]), load(&lanes[2])];
                let params = [
                    load(&lanes[3]),
                    load(&lanes[4]),
                    load(&lanes[5]),
                    load(&lanes[6]),
                    load(&lanes[7]),
                    load(&lanes[8]),
                    load(&lanes[9]),
                ];
                let terms = ConeTerms::new(&local, &params);
                let (exact, bound) = (store(terms.exact()), store(terms.lower_bound()));
                for l in 0..WIDTH {
                    let (s, b) = (exact[l], bound[l]);
                    assert!(b <= s, "bound {b:e} above S {s:e}, lane {lanes:?} {l}");
                    if b == f64::NEG_INFINITY {
                        unbounded += 1;
                    } else {
                        assert!(s - b <= (s.abs() + 1.0) / 2048.0, "{b:e} far below {s:e}");
                        bounded += 1;
                    }
                }
            }
            // The bound applies to most lanes (not on the axis nor at the two tiny scales).
            assert!(bounded > unbounded, "{bounded} {unbounded}");
        }
        // SAFETY: the processor has AVX-512F and FMA (checked above).
        unsafe { check() }
    }

    #[test]
    fn shapes_and_poses_pair_up_whatever_their_lengths() {
        let shapes = shapes();
        let poses = vec![Isometry3::translation(0.0, 0.0, 2.0); 11];
        let points = [Vector3::zeros(), Vector3::x()];
        let mut batches = Batches::default();
        let rows = Output::of(&mut batches, &shapes, &poses, &points);
        assert_eq!(
            (rows.d_tilde.len(), rows.d_hat.len(), rows.closest.len()),
            (11, 11, 11)
        );
        assert_eq!(
            Output::of(&mut batches, &shapes[..4], &poses, &points)
                .d_hat
                .len(),
            4
        );
        let none = Output::of(&mut batches, &[], &poses, &points);
        assert!(none.d_hat.is_empty() && none.best.is_none());
        // No points: every obstacle infinitely far, none the least.
        let far = Output::of(&mut batches, &shapes, &poses, &[]);
        assert!(far.d_hat.iter().all(|d| *d == f64::INFINITY) && far.best.is_none());
    }

    #[test]
    fn balls_skip_the_rotation_and_agree_with_the_scalar_value() {
        let sphere = |radius: f64, envelope| {
            ObstacleShape::single(Primitive::Sphere { radius }, 0.1, 1.0, envelope).unwrap()
        };
        assert!(sphere(0.4, Envelope::Paper).ball().is_some());
        assert!(sphere(0.4, Envelope::Enclosing).ball().is_some());
        let ellipsoid = Primitive::Ellipsoid {
            semi_axes: [0.4, 0.4, 0.5],
        };
        let offset_sphere = (
            Primitive::Sphere { radius: 0.4 },
            Isometry3::translation(0.1, 0.0, 0.0),
        );
        let not_balls = [
            ObstacleShape::single(ellipsoid, 0.1, 1.0, Envelope::Paper).unwrap(),
            ObstacleShape::new(&[offset_sphere], 0.1, 1.0, Envelope::Paper).unwrap(),
            ObstacleShape::new(
                &[
                    (Primitive::Sphere { radius: 0.4 }, Isometry3::identity()),
                    offset_sphere,
                ],
                0.1,
                1.0,
                Envelope::Paper,
            )
            .unwrap(),
        ];
        assert!(not_balls.iter().all(|s| s.ball().is_none()));
        // Ten balls (batched) and one alone, against S of the rotated point term by term.
        let shapes: Vec<ObstacleShape> = (0..11)
            .map(|i| sphere(0.2 + 0.05 * i as f64, Envelope::Paper))
            .collect();
        let poses: Vec<Isometry3<f64>> = (0..11)
            .map(|i| {
                let f = i as f64;
                Isometry3::from_parts(
                    Translation3::new(f.sin(), 0.3 * f, f.cos()),
                    UnitQuaternion::from_euler_angles(0.4 * f, 0.1, -0.3 * f),
                )
            })
            .collect();
        let points: Vec<Vector3<f64>> = (0..10)
            .map(|k| Vector3::new(0.3 * k as f64, (k as f64).cos(), 1.0))
            .collect();
        let mut batches = Batches::default();
        for count in [11, 1] {
            let got = Output::of(&mut batches, &shapes[..count], &poses[..count], &points);
            for (i, shape) in shapes[..count].iter().enumerate() {
                let r = poses[i].rotation.to_rotation_matrix().into_inner();
                let c = poses[i].translation.vector;
                let (want, point) = points
                    .iter()
                    .enumerate()
                    .map(|(k, p)| (shape.value(&inverse_transform(&r, &c, p)).0, k))
                    .fold((f64::INFINITY, 0), |a, b| if b.0 < a.0 { b } else { a });
                let d_tilde = want - shape.margin();
                assert!(
                    (got.d_tilde[i] - d_tilde).abs() <= 1e-14 * d_tilde.abs().max(1.0),
                    "ball {i} of {count}: {} vs {d_tilde}",
                    got.d_tilde[i]
                );
                assert_eq!(got.closest[i], (point, 0), "ball {i} of {count}");
            }
        }
    }

    #[test]
    fn ties_go_to_the_first_obstacle() {
        // Ten equal spheres at one pose, batched: every d̂ equal, the least is obstacle 0.
        let sphere =
            ObstacleShape::single(Primitive::Sphere { radius: 0.3 }, 0.1, 1.0, Envelope::Paper)
                .unwrap();
        let mut shapes = vec![sphere.clone(); 10];
        let poses = vec![Isometry3::translation(1.0, 0.0, 0.0); 10];
        let points = [Vector3::zeros(), Vector3::z()];
        let mut batches = Batches::default();
        assert_eq!(
            Output::of(&mut batches, &shapes, &poses, &points).best,
            Some(0)
        );
        // A different obstacle first (alone: the point-major path), equal to the rest.
        shapes[0] = ObstacleShape::single(
            Primitive::Sphere { radius: 0.3 },
            0.1,
            1.0,
            Envelope::Enclosing,
        )
        .unwrap();
        let rows = Output::of(&mut batches, &shapes, &poses, &points);
        assert!(rows.d_hat.iter().all(|d| *d == rows.d_hat[1]));
        assert_eq!(rows.best, Some(0));

        // Across batches, lanes and structures: a ball of radius 0.5 and an ellipsoid (0.5, 0.5,
        // 1) both give S = 3 exactly at a point 1 m along x. The ellipsoids' batch (obstacles 0,
        // 4, 5, 6) is evaluated before the balls' (1, 2, 3): obstacles 4 and 2 share a lane, 5
        // and 3 another, and all four tie for the least. The least index, 2, wins.
        let ellipsoid = Primitive::Ellipsoid {
            semi_axes: [0.5, 0.5, 1.0],
        };
        let ellipsoid = ObstacleShape::single(ellipsoid, 0.1, 1.0, Envelope::Paper).unwrap();
        let ball =
            ObstacleShape::single(Primitive::Sphere { radius: 0.5 }, 0.1, 1.0, Envelope::Paper)
                .unwrap();
        let mut shapes = vec![ellipsoid; 7];
        shapes[1..4].fill(ball);
        let poses: Vec<Isometry3<f64>> = (0..7)
            .map(|i| Isometry3::translation(if (2..6).contains(&i) { 1.0 } else { 50.0 }, 0.0, 0.0))
            .collect();
        let rows = Output::of(&mut batches, &shapes, &poses, &[Vector3::zeros()]);
        assert_eq!((batches.batches.len(), batches.single.len()), (2, 0));
        assert!((2..6).all(|i| rows.d_hat[i] == 3.0 - 0.1));
        assert_eq!(rows.best, Some(2));
    }

    /// Far out, where the terms overflow and S is clamped (or nearly), every kernel gives the
    /// scalar S to the bit: batched (the dispatched kernel, and each against the portable one),
    /// alone, and point by point (d̃ is S − 0.1).
    #[test]
    fn far_points_are_clamped_alike_in_every_kernel() {
        let shapes = shapes();
        let poses: Vec<Isometry3<f64>> = (0..shapes.len())
            .map(|i| Isometry3::rotation(Vector3::new(0.1 * i as f64, 0.3, -0.2)))
            .collect();
        let mut batches = Batches::default();
        let mut capped = 0;
        for scale in [
            1e3,
            1e18,
            1e37,
            1e38,
            1e75,
            1e76,
            1e150,
            1e151,
            1e300,
            f64::MAX / 4.0,
        ] {
            for direction in [
                Vector3::x(),
                Vector3::new(0.6, -0.8, 0.0),
                Vector3::new(0.1, 0.2, -1.0),
            ] {
                let point = direction * scale;
                for count in [shapes.len(), 1] {
                    let got = Output::of(&mut batches, &shapes[..count], &poses[..count], &[point]);
                    for (i, shape) in shapes[..count].iter().enumerate() {
                        let r = poses[i].rotation.to_rotation_matrix();
                        let t = poses[i].translation.vector;
                        let s = shape.value(&inverse_transform(r.matrix(), &t, &point)).0;
                        assert!(s.is_finite() && s <= TERM_CAP);
                        // Spheres: from the squared distance, equal to rounding only.
                        if shape.ball().is_none() {
                            assert_eq!(got.d_tilde[i], s - 0.1, "{i}: {scale:e} {direction:?}");
                        }
                        capped += usize::from(s == TERM_CAP);
                    }
                    for batch in &batches.batches {
                        assert_kernels_agree(batch, &poses[..count], &[point]);
                    }
                }
            }
        }
        assert!(capped > 100, "{capped}");
    }

    /// An obstacle changed anywhere — batched, alone, the last, two swapped — rebuilds the
    /// packing: the results are those of a fresh packing, to the bit.
    #[test]
    fn a_changed_obstacle_anywhere_rebuilds_the_packing() {
        let original = shapes();
        let mut shapes = original.clone();
        let poses: Vec<Isometry3<f64>> = (0..shapes.len())
            .map(|i| Isometry3::translation(0.1 * i as f64, 0.0, 2.0))
            .collect();
        let points = [Vector3::zeros(), Vector3::new(0.5, 0.2, 1.0)];
        let mut reused = Batches::default();
        let fresh =
            |shapes: &[ObstacleShape]| Output::of(&mut Batches::default(), shapes, &poses, &points);
        assert_eq!(
            Output::of(&mut reused, &shapes, &poses, &points),
            fresh(&shapes)
        );
        let ball = |r: f64| {
            ObstacleShape::single(Primitive::Sphere { radius: r }, 0.1, 1.0, Envelope::Paper)
                .unwrap()
        };
        let last = shapes.len() - 1;
        // A sphere of a batch, a lone superquadric, a stack, the last obstacle, then a swap.
        for (k, r) in [(5, 0.9), (3, 0.7), (1, 0.6), (last, 1.1)] {
            shapes[k] = ball(r);
            let got = Output::of(&mut reused, &shapes, &poses, &points);
            assert_eq!(got, fresh(&shapes), "obstacle {k} changed");
        }
        shapes.swap(2, 3);
        assert_eq!(
            Output::of(&mut reused, &shapes, &poses, &points),
            fresh(&shapes)
        );
        // Fewer obstacles, then as many again.
        let fewer = &shapes[..7];
        assert_eq!(
            Output::of(&mut reused, fewer, &poses, &points),
            fresh(fewer)
        );
        assert_eq!(
            Output::of(&mut reused, &shapes, &poses, &points),
            fresh(&shapes)
        );
        // The paper's two: each obstacle alone, packed for the point-major kernel; the stack
        // replaced by a wider one, then the two swapped.
        let mut two = vec![original[0].clone(), original[1].clone()];
        assert_eq!(Output::of(&mut reused, &two, &poses, &points), fresh(&two));
        two[1] = original[6].clone();
        assert_eq!(Output::of(&mut reused, &two, &poses, &points), fresh(&two));
        two.swap(0, 1);
        assert_eq!(Output::of(&mut reused, &two, &poses, &points), fresh(&two));
    }

    #[test]
    fn a_new_shape_in_the_same_place_rebuilds_the_packing() {
        let mut shapes = shapes();
        let poses = vec![Isometry3::translation(0.0, 0.0, 2.0); shapes.len()];
        let points = [Vector3::zeros()];
        let mut soa = PointsSoa::default();
        soa.fill(&points);
        let mut batches = Batches::default();
        let before = Output::of(&mut batches, &shapes, &poses, &points).d_tilde[0];
        shapes[0] =
            ObstacleShape::single(Primitive::Sphere { radius: 1.5 }, 0.1, 1.0, Envelope::Paper)
                .unwrap();
        let after = Output::of(&mut batches, &shapes, &poses, &points).d_tilde[0];
        assert!(after < before);
        // (0, 0, 2) from the centre, radius 1.5: S = (2/1.5)² − 1, less the margin.
        assert!((after - (4.0 / 2.25 - 1.0 - 0.1)).abs() < 1e-15);
    }
}
