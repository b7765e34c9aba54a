//! min S over points for many obstacles at once, and the pseudo-distances from it.
//!
//! Obstacles of one structure are packed [`WIDTH`] to a batch, one obstacle per SIMD lane, every
//! key point broadcast across the lanes: each batch holds obstacles whose primitives have the
//! same kinds, exponents and placement flags (their sizes and offsets may differ; superquadrics
//! whose exponents are all 2, 4, 6 or 8 share a structure whatever they are, see [`EVEN`]), so the
//! dispatch happens once per batch and everything else — the pose's matrix from its quaternion,
//! Rᵀ(p − c), the terms, the minimum over primitives and points — is one SIMD operation for
//! eight obstacles. A group too small to fill a batch (a batch costs about as much as three
//! obstacles alone) is evaluated obstacle by obstacle, point-major: the obstacle packed alone,
//! eight key points to a register.
//!
//! Both are one generic body ([`kernel`]) over the [`Lane`]s of [`crate::lane`],
//! compiled for AVX-512, AVX2 and the portable baseline and run on the instruction set of
//! [`crate::cpu::isa`] (`NULLSPACE_ISA` forces one). They evaluate the scalar definitions'
//! expressions in the same order, so every instance and layout gives the same bits as
//! [`ObstacleShape::value`] at [`super::inverse_transform`] of the point (tests compare them):
//! an obstacle's d̂ does not depend on the processor nor on which others share its batch. One
//! exception to the scalar: a lone sphere at its body origin ([`ObstacleShape::ball`]) is
//! evaluated from the squared distance to its centre in every kernel (no rotation), equal to the
//! scalar value to rounding.
//!
//! Exponents 2, 4, 6 and 8 (every shape of the paper) are unrolled products, chosen per lane by
//! selections where a batch mixes them; other integers use `powi`, non-integers `powf`, lane by
//! lane — a slower path that the even shapes never pay for.
//!
//! [`Batches`] caches the packing between steps and rebuilds it when the obstacles'
//! [`ObstacleShape::geometry_id`]s change; in steady state a step allocates nothing.

use nalgebra::{Isometry3, Vector3};

use super::{Exponent, Implicit, ObstacleShape, inverse_transform};
use crate::lane::{self, Lane, Simd, WIDTH, Wide};

mod kernel;

/// The minimum of an obstacle's S over points: value, point index, primitive index.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinValue {
    /// min S.
    pub value: f64,
    /// Index of the point where it is reached.
    pub point: usize,
    /// Index of the primitive.
    pub primitive: usize,
}
/// A group smaller than this is left to the point-major kernel (a batch costs about as much as
/// three obstacles there).
const MIN_BATCH: usize = 3;

/// Per-lane constants of a cone slot (a superquadric uses the first six).
const CONE_PARAMS: usize = 7;

/// The exponent code of a superquadric term that is not 2, 4, 6 or 8: its exponent is per lane
/// in the slot's parameters.
const GENERAL: u8 = 0;

/// The exponent code of a superquadric term that is 2, 4, 6 or 8 but may differ between the
/// lanes: its exponent is per lane in the slot's parameters, as [`GENERAL`]'s. A superquadric's
/// exponents are coded so when they are all even and at most 8 but not one of the
/// [`SPECIALISED`] triples, so that such obstacles share batches whatever their exponents.
const EVEN: u8 = 1;

/// The exponent triples that the batch kernels compile a kernel of their own for (their terms
/// need no selection): the arms of `kernel::batch_min`, and (2, 2, 8) the cylinder that
/// [`is_cylinder_cone`] looks for.
const SPECIALISED: [[u8; 3]; 3] = [[2, 2, 2], [2, 2, 8], [8, 8, 8]];

/// A primitive's part of a batch's structure.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Kind {
    /// Superquadric with these exponents (each 2, 4, 6, 8, [`EVEN`] or [`GENERAL`]).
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
    /// Superquadric: 1/h per axis, then the exponent per axis; cone: r_mid, slope, radial_scale, 1/c and its cap's z, 1/ρ²,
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
    /// The obstacle indices as f64 (exact), for the least d̂ lane-wise.
    index: Wide,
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
    /// Obstacles evaluated one at a time, in index order.
    single: Vec<usize>,
    /// Of those, the ones with a batch structure, each packed alone (every lane the same
    /// obstacle) for the point-major kernel; the others (more primitives than a code holds)
    /// go through the scalar [`ObstacleShape::value`].
    single_packed: Vec<Batch>,
    /// The points, [`WIDTH`] per chunk, lane-wise (the last chunk padded with its last point).
    chunks: Vec<[Wide; 3]>,
    /// The points with their codes, for the batches.
    coded: Vec<CodedPoint>,
    /// The frames of the group of batches in progress ([`FRAME_GROUP`]).
    frames: Vec<kernel::Frame>,
    /// The instruction set to run on instead of [`crate::cpu::isa`] (the tests compare them).
    isa: Option<crate::cpu::Isa>,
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
        self.write(i, (d_tilde, d_hat), m);
        self.least.offer(d_hat, i);
    }

    /// Row `i`, without offering it to `least`.
    #[inline(always)]
    fn write(&mut self, i: usize, (d_tilde, d_hat): (f64, f64), m: MinValue) {
        debug_assert!(i < self.d_tilde.len() && i < self.d_hat.len() && i < self.closest.len());
        // SAFETY: every index written is an obstacle's, below the count the rows are sized to
        // (`pseudo_distances` resizes them; the batches were packed from those shapes).
        unsafe {
            *self.d_tilde.get_unchecked_mut(i) = d_tilde;
            *self.d_hat.get_unchecked_mut(i) = d_hat;
            *self.closest.get_unchecked_mut(i) = (m.point, m.primitive);
        }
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
    /// and primitives, the same values whether batched or alone) and the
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
        if !self.single_packed.is_empty() {
            fill_chunks(points, &mut self.chunks);
        }
        if !self.batches.is_empty() {
            CodedPoint::fill(points, &mut self.coded);
        }
        // Two operations, so that each kernel is compiled as a function of its own per
        // instruction set rather than both in one.
        let isa = self.isa.unwrap_or_else(crate::cpu::isa);
        let poses = poses_base_body;
        let mut frames = std::mem::take(&mut self.frames);
        let this = &*self;
        lane::run(
            isa,
            Singles {
                batches: this,
                shapes,
                poses,
                points,
                rows: &mut rows,
            },
        );
        lane::run(
            isa,
            Batched {
                batches: this,
                poses,
                frames: &mut frames,
                rows: &mut rows,
            },
        );
        self.frames = frames;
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

/// The obstacles evaluated one at a time, for [`lane::run`].
struct Singles<'a, 'r> {
    batches: &'a Batches,
    shapes: &'a [ObstacleShape],
    poses: &'a [Isometry3<f64>],
    points: &'a [Vector3<f64>],
    rows: &'a mut Rows<'r>,
}

impl Simd for Singles<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn run<L: Lane>(self) {
        let Singles {
            batches,
            shapes,
            poses,
            points,
            rows,
        } = self;
        let mut packed = batches.single_packed.iter().peekable();
        for &i in &batches.single {
            let m = match packed.next_if(|b| b.obstacles[0] == i) {
                Some(batch) => {
                    let (value, code) = kernel::point_major::<L>(batch, poses, &batches.chunks);
                    decode(value, code)
                }
                None => scalar_min(&shapes[i], &poses[i], points),
            };
            rows.set(i, shapes[i].pseudo_distance(m.value), m);
        }
    }
}

/// The batches' rows, for [`lane::run`].
struct Batched<'a, 'r> {
    batches: &'a Batches,
    poses: &'a [Isometry3<f64>],
    frames: &'a mut Vec<kernel::Frame>,
    rows: &'a mut Rows<'r>,
}

/// Batches whose frames are computed together before their points ([`kernel::batch_frame`]):
/// enough for the pose reads and rotations to overlap, few enough for the frames (768 bytes
/// each) to stay in the first-level cache until their points read them.
const FRAME_GROUP: usize = 8;

impl Simd for Batched<'_, '_> {
    type Output = ();

    #[inline(always)]
    fn run<L: Lane>(self) {
        let Batched {
            batches,
            poses,
            frames,
            rows,
        } = self;
        if batches.batches.is_empty() {
            return;
        }
        // The least d̂ and its obstacle lane-wise, as `Least::offer` (lanes past a batch's
        // count repeat its last obstacle, so they change nothing).
        let mut least = L::splat(f64::INFINITY);
        let mut least_index = L::splat(f64::INFINITY);
        for group in batches.batches.chunks(FRAME_GROUP) {
            frames.clear();
            for batch in group {
                frames.push(kernel::batch_frame::<L>(batch, poses));
            }
            for (batch, frame) in group.iter().zip(frames.iter()) {
                let (value, code) = kernel::batch_min::<L>(batch, frame, &batches.coded);
                // d̃ and d̂ of every lane: `pseudo_distance` (x / 1 = x exactly).
                let d_tilde = value.sub(L::load(&batch.margin));
                let d_hat = d_tilde.div(L::load(&batch.weight));
                let index = L::load(&batch.index);
                let tied = L::and(d_hat.eq(least), index.lt(least_index));
                let better = L::or(d_hat.lt(least), tied);
                least = L::select(better, d_hat, least);
                least_index = L::select(better, index, least_index);
                let (value, code) = (value.store(), code.store());
                let (d_tilde, d_hat) = (d_tilde.store(), d_hat.store());
                for lane in 0..batch.count {
                    let m = decode(value[lane], code[lane]);
                    rows.write(batch.obstacles[lane], (d_tilde[lane], d_hat[lane]), m);
                }
            }
        }
        let (least, least_index) = (least.store(), least_index.store());
        for lane in 0..WIDTH {
            if least_index[lane] < f64::INFINITY {
                rows.least.offer(least[lane], least_index[lane] as usize);
            }
        }
    }
}

/// min S over `points` of `shape` at `pose` by the scalar [`ObstacleShape::value`], for the
/// obstacles without a batch structure.
fn scalar_min(shape: &ObstacleShape, pose: &Isometry3<f64>, points: &[Vector3<f64>]) -> MinValue {
    let rotation = pose.rotation.to_rotation_matrix();
    let mut out = MinValue {
        value: f64::INFINITY,
        point: 0,
        primitive: 0,
    };
    for (k, p) in points.iter().enumerate() {
        let (s, j) = shape.value(&inverse_transform(
            rotation.matrix(),
            &pose.translation.vector,
            p,
        ));
        if s < out.value {
            out = MinValue {
                value: s,
                point: k,
                primitive: j,
            };
        }
    }
    out
}

/// The points, [`WIDTH`] per chunk, lane-wise, in `chunks` (the last chunk padded with the last
/// point, which can never win: ties go to the first index).
// The lane loop indexes three arrays in step.
#[allow(clippy::needless_range_loop)]
fn fill_chunks(points: &[Vector3<f64>], chunks: &mut Vec<[Wide; 3]>) {
    let Some(last) = points.last() else {
        chunks.clear();
        return;
    };
    // Written in place, lane by lane (every entry of every chunk is overwritten).
    chunks.resize(points.len().div_ceil(WIDTH), [[0.0; WIDTH]; 3]);
    for (k, chunk) in chunks.iter_mut().enumerate() {
        for l in 0..WIDTH {
            let p = points.get(k * WIDTH + l).unwrap_or(last);
            chunk[0][l] = p.x;
            chunk[1][l] = p.y;
            chunk[2][l] = p.z;
        }
    }
}

/// The batch structure of a shape, `None` if it has more primitives than a code holds.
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
                            _ => GENERAL,
                        };
                    }
                    if !SPECIALISED.contains(&e) && !e.contains(&GENERAL) {
                        e = [EVEN; 3];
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
                    Implicit::Superquadric { inv_h, exponents } => {
                        let e = exponents.map(|e| e.value());
                        [inv_h[0], inv_h[1], inv_h[2], e[0], e[1], e[2], 0.0]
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
    Batch {
        slots,
        index: obstacles.map(|i| i as f64),
        obstacles,
        count: members.len(),
        margin: obstacles.map(|i| shapes[i].margin()),
        weight: obstacles.map(|i| shapes[i].weight()),
        ball: shapes[last].ball().is_some(),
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

/// A point and the codes of its primitives 0 and 1 ([`encode`]), for the batch kernels:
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

/// The paper's hybrid: a cylinder (exponents 2, 2, 8) at the body origin with a cone offset
/// along it (translated, unrotated).
fn is_cylinder_cone(base: &Slot, top: &Slot) -> bool {
    base.kind == Kind::Superquadric([2, 2, 8])
        && base.placement == Placement::Origin
        && top.kind == Kind::Cone
        && top.placement == Placement::Translated
}

/// min S over `points` of `shape` at `pose` by the point-major kernel (the obstacle packed
/// alone), on every instruction set the processor runs, which must agree to the bit (+∞
/// without points); `None` for a shape without a batch structure.
#[cfg(test)]
pub(crate) fn point_major_everywhere(
    shape: &ObstacleShape,
    pose: &Isometry3<f64>,
    points: &[Vector3<f64>],
) -> Option<MinValue> {
    struct PointMajor<'a>(&'a Batch, &'a [Isometry3<f64>], &'a [[Wide; 3]]);
    impl Simd for PointMajor<'_> {
        type Output = (f64, f64);
        #[inline(always)]
        fn run<L: Lane>(self) -> (f64, f64) {
            kernel::point_major::<L>(self.0, self.1, self.2)
        }
    }
    let shapes = std::slice::from_ref(shape);
    let batch = pack(shapes, &structure(shape)?, &[0]);
    let mut chunks = Vec::new();
    fill_chunks(points, &mut chunks);
    let poses = std::slice::from_ref(pose);
    let mut out: Option<MinValue> = None;
    for isa in crate::cpu::Isa::supported() {
        let (value, code) = lane::run(isa, PointMajor(&batch, poses, &chunks));
        // Without points, +∞ (as `pseudo_distances` gives).
        let m = if points.is_empty() {
            MinValue {
                value: f64::INFINITY,
                point: 0,
                primitive: 0,
            }
        } else {
            decode(value, code)
        };
        if let Some(first) = out {
            assert_eq!(
                (m.value.to_bits(), m.point, m.primitive),
                (first.value.to_bits(), first.point, first.primitive),
                "{} against portable",
                isa.name()
            );
        }
        out.get_or_insert(m);
    }
    out
}

#[cfg(test)]
mod tests;
