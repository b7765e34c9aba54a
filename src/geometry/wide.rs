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
mod avx512;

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
mod tests;
