//! The serial chain: DH parameters or general link transforms, forward kinematics of every frame,
//! the tool Jacobian, and the key points on the links with their position Jacobians.
//!
//! Standard DH convention, one row per revolute joint:
//!
//! ```text
//! ⁱ⁻¹Aᵢ = Rz(θᵢ + offsetᵢ)·Tz(dᵢ)·Tx(aᵢ)·Rx(αᵢ)          ⁰Tᵢ = ⁰A₁·¹A₂···ⁱ⁻¹Aᵢ      [paper Table 1]
//! ```
//!
//! A chain read from a URDF ([`Arm::from_links`]) has the same form with any constant transform
//! Cᵢ in place of Tz(dᵢ)·Tx(aᵢ)·Rx(αᵢ), and a constant frame 0 = C₀ in the arm's base frame:
//! ⁰Tᵢ = C₀·Rz(θ₁)·C₁···Rz(θᵢ)·Cᵢ. Either way joint i turns about z_{i−1} through o_{i−1}, and
//! everything below holds for both. The tool Jacobian in the base frame [1]:
//!
//! ```text
//! J = [ z₀×(o_n − o₀) … z_{n−1}×(o_n − o_{n−1}) ]    rows [v; ω], 6×n
//!     [ z₀            … z_{n−1}                 ]
//! ```
//!
//! Key points [22]–[25] are affine combinations of *anchors*: an anchor is a point fixed in a link
//! frame f, at `offset` in its coordinates (o_f + R_f·offset; a DH chain's lie on z_f). An anchor
//! moves with joints 1..f only, so
//!
//! ```text
//! J_p(anchor) = [ z₀×(p − o₀) … z_{f−1}×(p − o_{f−1})  0 … 0 ],   J_p((1−s)·a + s·b) = (1−s)·J_p(a) + s·J_p(b)
//! ```
//!
//! The paper's arm is the default ([`Arm::paper`]): anchors O = o₀, S = o₂, E₁ = o₃, E₂ = o₃ + d₄·z₃,
//! W = o₅, T = o₇; key points O S E₁ E₂ W T and the midpoints M₀ = (O+S)/2, M₁ = (S+E₁)/2,
//! M₂ = (E₂+W)/2, M₃ = (W+T)/2, in that order. With [`KeyPointSampling::PerSegment`] the anchors are
//! followed by n evenly spaced interior points of every segment between consecutive anchors.

use crate::lane;
use nalgebra::{Matrix3, SMatrix, SVector, Vector3};

pub mod free_floating;

/// One revolute joint's standard DH row. Lengths in metres, angles in radians.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DhRow {
    /// Link length a (along x_i), m.
    pub a: f64,
    /// Link twist α (about x_i), rad.
    pub alpha: f64,
    /// Link offset d (along z_{i−1}), m.
    pub d: f64,
    /// Joint angle offset added to θ, rad.
    pub offset: f64,
}

/// A constant rigid transform x ↦ R·x + t (a link of a general chain, frame 0 of the arm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rigid {
    /// R, a rotation matrix.
    pub rotation: Matrix3<f64>,
    /// t, m.
    pub translation: Vector3<f64>,
}

impl Rigid {
    /// The identity.
    pub const IDENTITY: Rigid = Rigid {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// self·other (apply `other` first).
    pub fn then(&self, other: &Rigid) -> Rigid {
        Rigid {
            rotation: self.rotation * other.rotation,
            translation: self.translation + self.rotation * other.translation,
        }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Rigid {
        let rt = self.rotation.transpose();
        Rigid {
            rotation: rt,
            translation: -(rt * self.translation),
        }
    }

    /// R·p + t.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }
}

/// A point fixed in link frame `frame` (0 = base), at `offset` in that frame's coordinates (for
/// a DH chain's anchors only along z).
#[derive(Debug, Clone, PartialEq)]
pub struct Anchor {
    /// Name used in reports (`"S"`, `"E1"`…).
    pub name: String,
    /// Link frame index, 0..=n.
    pub frame: usize,
    /// Offset in that frame, m.
    pub offset: Vector3<f64>,
}

impl Anchor {
    /// An anchor `z_offset` metres along z of `frame`.
    pub fn on_z(name: impl Into<String>, frame: usize, z_offset: f64) -> Self {
        Self {
            name: name.into(),
            frame,
            offset: Vector3::new(0.0, 0.0, z_offset),
        }
    }
}

/// How key points are placed along the chain of anchors.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum KeyPointSampling {
    /// The paper's ten points O S E₁ E₂ W T M₀ M₁ M₂ M₃ (for the paper's arm; for another arm: the
    /// anchors and the midpoint of every segment).
    #[default]
    Paper,
    /// The anchors, then n interior points at j/(n+1), j = 1..n, of every segment between consecutive anchors.
    PerSegment(usize),
}

/// A key point: the affine combination (1−s)·anchor_a + s·anchor_b.
#[derive(Debug, Clone, PartialEq)]
pub struct KeyPoint {
    /// Name in reports: the anchor's name, `M0`…, or `S-E1@0.333`.
    pub name: String,
    /// Index of the first anchor.
    pub anchor_a: usize,
    /// Index of the second anchor.
    pub anchor_b: usize,
    /// Position along the segment, 0..=1.
    pub s: f64,
    /// Index of the link segment (between anchors i and i+1) the point lies on.
    pub segment: usize,
}

/// Errors in an arm definition.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// A number is not finite.
    #[error("{field}: must be a finite number")]
    NotFinite {
        /// Path of the offending value.
        field: String,
    },
    /// The DH table has the wrong number of rows for this arm type.
    #[error("dh: the chain has {rows} rows, this arm needs {expected}")]
    WrongLength {
        /// Rows given.
        rows: usize,
        /// Rows expected (the const parameter N).
        expected: usize,
    },
    /// The chain is shorter than 6 joints (it could not follow a 6-D task).
    #[error("dh: a chain needs at least 6 joints, got {rows}")]
    TooShort {
        /// Rows given.
        rows: usize,
    },
    /// An anchor refers to a frame past the tool.
    #[error("{field}: frame {frame} does not exist (0..={max})")]
    NoSuchFrame {
        /// Path of the offending value.
        field: String,
        /// Frame asked for.
        frame: usize,
        /// Largest frame index.
        max: usize,
    },
    /// Too few anchors to make a segment, or too many samples.
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the offending value.
        field: String,
        /// What is wrong.
        reason: String,
    },
}

/// The most interior samples per segment accepted (keeps the point count and the step cost sane).
pub const MAX_SAMPLES_PER_SEGMENT: usize = 64;

/// How frame i follows from frame i − 1 after the joint's Rz(θᵢ).
#[derive(Debug, Clone, PartialEq)]
enum Chain<const N: usize> {
    /// Standard DH rows, with cos and sin of α per row precomputed for FK.
    Dh {
        rows: [DhRow; N],
        cos_sin_alpha: [(f64, f64); N],
    },
    /// Frame 0 = `base`, then Cᵢ = `links[i − 1]`.
    Links { base: Rigid, links: [Rigid; N] },
}

/// A serial arm of N revolute joints with its key points.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm<const N: usize> {
    chain: Chain<N>,
    anchors: Vec<Anchor>,
    /// Where each anchor is, decided once (see [`Place`]).
    places: Vec<Place>,
    key_points: Vec<KeyPoint>,
    sampling: KeyPointSampling,
}

/// The paper's 7-DOF S-R-S arm.
pub type Arm7 = Arm<7>;

/// The 6×n tool Jacobian, rows [v; ω].
pub type Jacobian<const N: usize> = SMatrix<f64, 6, N>;
/// A 3×n position Jacobian of a point.
pub type PointJacobian<const N: usize> = SMatrix<f64, 3, N>;

/// An anchor's offset in its frame, sorted once so that [`Arm::anchor_position`] does not test
/// the offset's coordinates every time.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Place {
    /// At the frame's origin.
    Origin(usize),
    /// Along the frame's z by this much.
    Axial(usize, f64),
    /// Anywhere else in the frame.
    Offset(usize, Vector3<f64>),
}

impl Place {
    fn of(anchor: &Anchor) -> Place {
        let (frame, o) = (anchor.frame, anchor.offset);
        match (o.x == 0.0 && o.y == 0.0, o.z == 0.0) {
            (true, true) => Place::Origin(frame),
            (true, false) => Place::Axial(frame, o.z),
            (false, _) => Place::Offset(frame, o),
        }
    }

    /// The anchor's frame.
    fn frame(self) -> usize {
        match self {
            Place::Origin(f) | Place::Axial(f, _) | Place::Offset(f, _) => f,
        }
    }
}

/// A point as a blend of anchors, with their positions: anchor a, or (1 − s)·a + s·b.
struct Blend {
    a: (usize, Vector3<f64>),
    b: Option<(usize, Vector3<f64>, f64)>,
}

/// Rotation and origin of every frame 0..=n in the base frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frames<const N: usize> {
    /// Frame 0 (the identity for a DH chain).
    pub base: Rigid,
    /// R of frames 1..=n (index i−1).
    pub rotations: [Matrix3<f64>; N],
    /// Origin of frames 1..=n (index i−1).
    pub origins: [Vector3<f64>; N],
}

/// An arm at one configuration: Θ and its forward kinematics, made together by [`Arm::posed`]
/// and read-only after, so the frames a computation borrows are always those of its Θ (the
/// planner's step and guard take one; nothing is cached behind the caller's back).
#[derive(Debug, Clone)]
pub struct Posed<'a, const N: usize> {
    arm: &'a Arm<N>,
    q: SVector<f64, N>,
    frames: Frames<N>,
}

impl<'a, const N: usize> Posed<'a, N> {
    /// The arm.
    pub fn arm(&self) -> &'a Arm<N> {
        self.arm
    }

    /// Θ, rad.
    pub fn q(&self) -> &SVector<f64, N> {
        &self.q
    }

    /// The frames at Θ.
    pub fn frames(&self) -> &Frames<N> {
        &self.frames
    }
}

impl<const N: usize> Frames<N> {
    /// z axis of frame i (0..=n) in the base frame.
    #[inline]
    pub fn z(&self, i: usize) -> Vector3<f64> {
        if i == 0 {
            self.base.rotation.column(2).into_owned()
        } else {
            self.rotations[i - 1].column(2).into_owned()
        }
    }

    /// Origin of frame i (0..=n) in the base frame.
    #[inline]
    pub fn origin(&self, i: usize) -> Vector3<f64> {
        if i == 0 {
            self.base.translation
        } else {
            self.origins[i - 1]
        }
    }

    /// Rotation of frame i (0..=n) in the base frame.
    #[inline]
    pub fn rotation(&self, i: usize) -> Matrix3<f64> {
        if i == 0 {
            self.base.rotation
        } else {
            self.rotations[i - 1]
        }
    }

    /// The tool (last) frame's origin.
    #[inline]
    pub fn tool_position(&self) -> Vector3<f64> {
        self.origins[N - 1]
    }

    /// The tool (last) frame's rotation.
    #[inline]
    pub fn tool_rotation(&self) -> Matrix3<f64> {
        self.rotations[N - 1]
    }

    /// ⁰Tᵢ as a row-major homogeneous 4×4, i = 1..=n.
    pub fn homogeneous(&self, i: usize) -> [[f64; 4]; 4] {
        let (r, o) = (self.rotation(i), self.origin(i));
        [
            [r[(0, 0)], r[(0, 1)], r[(0, 2)], o.x],
            [r[(1, 0)], r[(1, 1)], r[(1, 2)], o.y],
            [r[(2, 0)], r[(2, 1)], r[(2, 2)], o.z],
            [0.0, 0.0, 0.0, 1.0],
        ]
    }
}

fn check_finite(value: f64, field: impl FnOnce() -> String) -> Result<(), KinematicsError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(KinematicsError::NotFinite { field: field() })
    }
}

impl Arm<7> {
    /// The paper's DH table [Table 1]: α = (−90, 90, −90, 90, −90, 90, 0)°, a = 0,
    /// d = (1.177, 0, 2.93, 0.55, 2.93, 0, 1.177) m.
    pub const PAPER_DH: [DhRow; 7] = {
        const H: f64 = std::f64::consts::FRAC_PI_2;
        const fn row(alpha: f64, d: f64) -> DhRow {
            DhRow {
                a: 0.0,
                alpha,
                d,
                offset: 0.0,
            }
        }
        [
            row(-H, 1.177),
            row(H, 0.0),
            row(-H, 2.93),
            row(H, 0.55),
            row(-H, 2.93),
            row(H, 0.0),
            row(0.0, 1.177),
        ]
    };

    /// The paper's arm with its ten key points.
    pub fn paper() -> Self {
        Self::paper_with(KeyPointSampling::Paper)
    }

    /// The paper's arm with the given key-point sampling.
    pub fn paper_with(sampling: KeyPointSampling) -> Self {
        let d4 = Self::PAPER_DH[3].d;
        Arm::new(Self::PAPER_DH, paper_anchors(d4), sampling).expect("the paper's arm is valid") // constant input, checked by a test
    }
}

/// The paper's anchors O S E₁ E₂ W T [22]; `d4` is the elbow offset.
pub fn paper_anchors(d4: f64) -> Vec<Anchor> {
    let a = Anchor::on_z;
    vec![
        a("O", 0, 0.0),
        a("S", 2, 0.0),
        a("E1", 3, 0.0),
        a("E2", 3, d4),
        a("W", 5, 0.0),
        a("T", 7, 0.0),
    ]
}

/// Default anchors of a generic chain: the base origin and the origin of every frame 1..=n.
pub fn frame_origin_anchors(n: usize) -> Vec<Anchor> {
    (0..=n)
        .map(|frame| Anchor::on_z(format!("o{frame}"), frame, 0.0))
        .collect()
}

/// Anchors that follow a DH chain's links: `O` (the base origin), then for every row i whose
/// frame origin moves away from the last (dᵢ ≠ 0 or aᵢ ≠ 0) the origin `oᵢ`, preceded by the
/// bend `eᵢ` = o_{i−1} + dᵢ·z_{i−1} when the link has both an offset and a length (the link runs
/// along z_{i−1} by dᵢ, then along xᵢ by aᵢ). Coincident origins (dᵢ = aᵢ = 0: the axes of a
/// spherical wrist) add no anchor, so no link segment has zero length. For the paper's arm these
/// are the points of [`paper_anchors`] (o₁ = o₂ = S, o₄ = E₂), under other names.
pub fn dh_anchors(rows: &[DhRow]) -> Vec<Anchor> {
    let a = Anchor::on_z;
    let mut anchors = vec![a("O".to_string(), 0, 0.0)];
    for (i, row) in rows.iter().enumerate() {
        if row.d != 0.0 && row.a != 0.0 {
            anchors.push(a(format!("e{}", i + 1), i, row.d));
        }
        if row.d != 0.0 || row.a != 0.0 {
            anchors.push(a(format!("o{}", i + 1), i + 1, 0.0));
        }
    }
    anchors
}

impl<const N: usize> Arm<N> {
    /// An arm from its DH rows, anchors (the skeleton the key points lie on, in order from base to
    /// tool) and key-point sampling. Checks every number and index.
    pub fn new(
        dh: [DhRow; N],
        anchors: Vec<Anchor>,
        sampling: KeyPointSampling,
    ) -> Result<Self, KinematicsError> {
        for (i, row) in dh.iter().enumerate() {
            check_finite(row.a, || format!("dh[{i}].a"))?;
            check_finite(row.alpha, || format!("dh[{i}].alpha"))?;
            check_finite(row.d, || format!("dh[{i}].d"))?;
            check_finite(row.offset, || format!("dh[{i}].offset"))?;
        }
        let cos_sin_alpha = dh.map(|row| {
            let (s, c) = row.alpha.sin_cos();
            (c, s)
        });
        let chain = Chain::Dh {
            rows: dh,
            cos_sin_alpha,
        };
        Self::with_chain(chain, anchors, sampling)
    }

    /// An arm from general link transforms (module doc): frame 0 = `base` in the arm's base frame,
    /// then frame i = frame i−1 · Rz(θᵢ) · `links[i − 1]`. Every rotation must be orthonormal
    /// (to 1e-9) with determinant +1.
    pub fn from_links(
        base: Rigid,
        links: [Rigid; N],
        anchors: Vec<Anchor>,
        sampling: KeyPointSampling,
    ) -> Result<Self, KinematicsError> {
        for (i, link) in std::iter::once(&base).chain(&links).enumerate() {
            let field = if i == 0 {
                "base".to_string()
            } else {
                format!("links[{}]", i - 1)
            };
            let r = &link.rotation;
            if r.iter()
                .chain(link.translation.iter())
                .any(|v| !v.is_finite())
            {
                return Err(KinematicsError::NotFinite { field });
            }
            if (r.transpose() * r - Matrix3::identity()).amax() > 1e-9 || r.determinant() < 0.0 {
                return Err(KinematicsError::Invalid {
                    field,
                    reason: "the rotation is not a proper rotation matrix".into(),
                });
            }
        }
        Self::with_chain(Chain::Links { base, links }, anchors, sampling)
    }

    fn with_chain(
        chain: Chain<N>,
        anchors: Vec<Anchor>,
        sampling: KeyPointSampling,
    ) -> Result<Self, KinematicsError> {
        if N < 6 {
            return Err(KinematicsError::TooShort { rows: N });
        }
        if anchors.len() < 2 {
            return Err(KinematicsError::Invalid {
                field: "key_points.anchors".into(),
                reason: "needs at least 2 anchors".into(),
            });
        }
        for (i, anchor) in anchors.iter().enumerate() {
            if anchor.frame > N {
                return Err(KinematicsError::NoSuchFrame {
                    field: format!("key_points.anchors[{i}].frame"),
                    frame: anchor.frame,
                    max: N,
                });
            }
            for v in anchor.offset.iter() {
                check_finite(*v, || format!("key_points.anchors[{i}].offset"))?;
            }
        }
        if let KeyPointSampling::PerSegment(n) = sampling
            && n > MAX_SAMPLES_PER_SEGMENT
        {
            return Err(KinematicsError::Invalid {
                field: "key_points.samples_per_segment".into(),
                reason: format!("must be at most {MAX_SAMPLES_PER_SEGMENT}"),
            });
        }
        let key_points = layout_key_points(&anchors, sampling);
        Ok(Self {
            chain,
            places: anchors.iter().map(Place::of).collect(),
            anchors,
            key_points,
            sampling,
        })
    }

    /// An arm from a DH table given as a slice; its length must be N.
    pub fn from_rows(
        rows: &[DhRow],
        anchors: Vec<Anchor>,
        sampling: KeyPointSampling,
    ) -> Result<Self, KinematicsError> {
        let dh: [DhRow; N] = rows.try_into().map_err(|_| KinematicsError::WrongLength {
            rows: rows.len(),
            expected: N,
        })?;
        Self::new(dh, anchors, sampling)
    }

    /// The same arm with another key-point sampling.
    pub fn with_sampling(&self, sampling: KeyPointSampling) -> Result<Self, KinematicsError> {
        Self::with_chain(self.chain.clone(), self.anchors.clone(), sampling)
    }

    /// The DH rows, for a DH chain.
    pub fn dh(&self) -> Option<&[DhRow; N]> {
        match &self.chain {
            Chain::Dh { rows, .. } => Some(rows),
            Chain::Links { .. } => None,
        }
    }

    /// The anchors, base to tool.
    pub fn anchors(&self) -> &[Anchor] {
        &self.anchors
    }

    /// The key points, in report order.
    pub fn key_points(&self) -> &[KeyPoint] {
        &self.key_points
    }

    /// The key-point sampling.
    pub fn sampling(&self) -> KeyPointSampling {
        self.sampling
    }

    /// The arm at `q`: Θ with its forward kinematics, made together (see [`Posed`]).
    pub fn posed(&self, q: &SVector<f64, N>) -> Posed<'_, N> {
        Posed {
            arm: self,
            q: *q,
            frames: self.frames(q),
        }
    }

    /// Forward kinematics of every frame.
    pub fn frames(&self, q: &SVector<f64, N>) -> Frames<N> {
        // R·Rz(θ) by columns (c₀ c₁ c₂ the columns of R): u = cθ·c₀ + sθ·c₁, v = cθ·c₁ − sθ·c₀.
        match &self.chain {
            Chain::Dh {
                rows,
                cos_sin_alpha,
            } => {
                // Every sine and cosine first, all at once (`lane::sin_cos`); the chains below
                // then keep their columns in registers. The arrays are built in place, each
                // frame once.
                let angles: [f64; N] = std::array::from_fn(|i| q[i] + rows[i].offset);
                let (sin, cos) = lane::sin_cos(&angles);
                // Then ·Tz(d)·Tx(a)·Rx(α): columns (u, cα·v + sα·c₂, cα·c₂ − sα·v) ...
                let (mut c0, mut c1, mut c2) = (Vector3::x(), Vector3::y(), Vector3::z());
                let rotations = std::array::from_fn(|i| {
                    let (st, ct) = (sin[i], cos[i]);
                    let (ca, sa) = cos_sin_alpha[i];
                    let u = c0 * ct + c1 * st;
                    let v = c1 * ct - c0 * st;
                    (c0, c1, c2) = (u, v * ca + c2 * sa, c2 * ca - v * sa);
                    Matrix3::from_columns(&[c0, c1, c2])
                });
                // ... and o += R·(a·cθ, a·sθ, d) = a·u + d·c₂ (c₂ of the frame before).
                let mut o = Vector3::zeros();
                let origins = std::array::from_fn(|i| {
                    let z_before = if i == 0 {
                        Vector3::z()
                    } else {
                        rotations[i - 1].column(2).into_owned()
                    };
                    o += rotations[i].column(0) * rows[i].a + z_before * rows[i].d;
                    o
                });
                Frames {
                    base: Rigid::IDENTITY,
                    rotations,
                    origins,
                }
            }
            Chain::Links { base, links } => {
                let (mut r, mut o) = (base.rotation, base.translation);
                let mut origins = [Vector3::zeros(); N];
                let (sin, cos) = lane::sin_cos::<N>(&std::array::from_fn(|i| q[i]));
                let rotations = std::array::from_fn(|i| {
                    let (st, ct) = (sin[i], cos[i]);
                    let (c0, c1) = (r.column(0), r.column(1));
                    let u = c0 * ct + c1 * st;
                    let v = c1 * ct - c0 * st;
                    let turned = Matrix3::from_columns(&[u, v, r.column(2).into_owned()]);
                    o += turned * links[i].translation;
                    r = turned * links[i].rotation;
                    origins[i] = o;
                    r
                });
                Frames {
                    base: *base,
                    rotations,
                    origins,
                }
            }
        }
    }

    /// The 6×n tool Jacobian [v; ω] in the base frame.
    pub fn jacobian(&self, frames: &Frames<N>) -> Jacobian<N> {
        let mut j = Jacobian::<N>::zeros();
        self.jacobian_into(frames, &mut j);
        j
    }

    /// [`Arm::jacobian`] written into `out`.
    pub fn jacobian_into(&self, frames: &Frames<N>, out: &mut Jacobian<N>) {
        let tip = frames.tool_position();
        for c in 0..N {
            let z = frames.z(c);
            let lin = z.cross(&(tip - frames.origin(c)));
            out.fixed_view_mut::<3, 1>(0, c).copy_from(&lin);
            out.fixed_view_mut::<3, 1>(3, c).copy_from(&z);
        }
    }

    /// Position of anchor `i` in the base frame. Inlined always: returned through memory, its
    /// three coordinates were read back wider than written, which stalls the loads.
    #[inline(always)]
    pub fn anchor_position(&self, frames: &Frames<N>, i: usize) -> Vector3<f64> {
        match self.places[i] {
            Place::Origin(f) => frames.origin(f),
            Place::Axial(f, z) => frames.origin(f) + z * frames.z(f),
            Place::Offset(f, offset) => frames.origin(f) + frames.rotation(f) * offset,
        }
    }

    /// 3×n position Jacobian of anchor `i`.
    pub fn anchor_jacobian(&self, frames: &Frames<N>, i: usize) -> PointJacobian<N> {
        self.blended_jacobian(frames, i, None)
    }

    /// The anchors of a blend: anchor `a`, or (1 − s)·anchor a + s·anchor b.
    #[inline(always)]
    fn blend_of(&self, frames: &Frames<N>, a: usize, b: Option<(usize, f64)>) -> Blend {
        Blend {
            a: (a, self.anchor_position(frames, a)),
            b: b.map(|(b, s)| (b, self.anchor_position(frames, b), s)),
        }
    }

    /// Column `c` of the position Jacobian of a blend of anchors: an anchor's column is
    /// z_c × (p − o_c) for the joints before its frame, 0 for the others; a blend's is
    /// (1 − s)·column_a + s·column_b.
    #[inline(always)]
    fn blended_column(&self, frames: &Frames<N>, blend: &Blend, c: usize) -> Vector3<f64> {
        let column = |i: usize, p: &Vector3<f64>| {
            if c < self.places[i].frame() {
                frames.z(c).cross(&(p - frames.origin(c)))
            } else {
                Vector3::zeros()
            }
        };
        let (a, pa) = &blend.a;
        match &blend.b {
            None => column(*a, pa),
            Some((b, pb, s)) => column(*a, pa) * (1.0 - s) + column(*b, pb) * *s,
        }
    }

    /// The 3×n position Jacobian of anchor `a`, or of (1 − s)·anchor a + s·anchor b.
    fn blended_jacobian(
        &self,
        frames: &Frames<N>,
        a: usize,
        b: Option<(usize, f64)>,
    ) -> PointJacobian<N> {
        let blend = self.blend_of(frames, a, b);
        let columns: [Vector3<f64>; N] =
            std::array::from_fn(|c| self.blended_column(frames, &blend, c));
        PointJacobian::from_columns(&columns)
    }

    /// Jᵀ·v for J = [`Arm::blended_jacobian`], column by column without forming J (the same
    /// bits as `blended_jacobian(…).tr_mul(v)`: each entry is its column's dot product with v).
    #[inline]
    fn blended_jacobian_tr_mul(
        &self,
        frames: &Frames<N>,
        a: usize,
        b: Option<(usize, f64)>,
        v: &Vector3<f64>,
    ) -> SVector<f64, N> {
        let blend = self.blend_of(frames, a, b);
        SVector::from_fn(|c, _| self.blended_column(frames, &blend, c).dot(v))
    }

    /// Position of key point `k` in the base frame.
    #[inline(always)]
    pub fn key_point_position(&self, frames: &Frames<N>, k: usize) -> Vector3<f64> {
        let kp = &self.key_points[k];
        let a = self.anchor_position(frames, kp.anchor_a);
        if kp.s == 0.0 {
            return a;
        }
        let b = self.anchor_position(frames, kp.anchor_b);
        a + kp.s * (b - a)
    }

    /// Positions of every key point, written into `out` (resized to the key-point count).
    pub fn key_point_positions(&self, frames: &Frames<N>, out: &mut Vec<Vector3<f64>>) {
        out.clear();
        out.extend((0..self.key_points.len()).map(|k| self.key_point_position(frames, k)));
    }

    /// 3×n position Jacobian of key point `k`.
    pub fn key_point_jacobian(&self, frames: &Frames<N>, k: usize) -> PointJacobian<N> {
        let (a, b) = self.key_point_blend(k);
        self.blended_jacobian(frames, a, b)
    }

    /// Jᵀ·v for J the [`Arm::key_point_jacobian`] of key point `k`, without forming J (the same
    /// bits).
    pub fn key_point_jacobian_tr_mul(
        &self,
        frames: &Frames<N>,
        k: usize,
        v: &Vector3<f64>,
    ) -> SVector<f64, N> {
        let (a, b) = self.key_point_blend(k);
        self.blended_jacobian_tr_mul(frames, a, b, v)
    }

    /// Key point `k` as a blend of anchors (an anchor itself where s = 0).
    fn key_point_blend(&self, k: usize) -> (usize, Option<(usize, f64)>) {
        let kp = &self.key_points[k];
        let b = (kp.s != 0.0).then_some((kp.anchor_b, kp.s));
        (kp.anchor_a, b)
    }

    /// 3×n position Jacobian of the point (1−s)·anchor(seg) + s·anchor(seg+1) on segment `seg`.
    pub fn segment_point_jacobian(
        &self,
        frames: &Frames<N>,
        seg: usize,
        s: f64,
    ) -> PointJacobian<N> {
        self.blended_jacobian(frames, seg, Some((seg + 1, s)))
    }

    /// Jᵀ·v for J the [`Arm::segment_point_jacobian`], without forming J (the same bits).
    pub fn segment_point_jacobian_tr_mul(
        &self,
        frames: &Frames<N>,
        seg: usize,
        s: f64,
        v: &Vector3<f64>,
    ) -> SVector<f64, N> {
        self.blended_jacobian_tr_mul(frames, seg, Some((seg + 1, s)), v)
    }

    /// Number of link segments (consecutive anchor pairs).
    pub fn segment_count(&self) -> usize {
        self.anchors.len() - 1
    }
}

fn layout_key_points(anchors: &[Anchor], sampling: KeyPointSampling) -> Vec<KeyPoint> {
    let mut points: Vec<KeyPoint> = anchors
        .iter()
        .enumerate()
        .map(|(i, a)| KeyPoint {
            name: a.name.clone(),
            anchor_a: i,
            anchor_b: i,
            s: 0.0,
            segment: i.min(anchors.len() - 2),
        })
        .collect();
    let segments = anchors.len() - 1;
    match sampling {
        KeyPointSampling::Paper => {
            let paper = anchors
                .iter()
                .map(|a| a.name.as_str())
                .eq(["O", "S", "E1", "E2", "W", "T"]);
            // The paper skips the E1–E2 segment (its length is the small elbow offset d4).
            let mids: Vec<usize> = if paper {
                vec![0, 1, 3, 4]
            } else {
                (0..segments).collect()
            };
            for (m, seg) in mids.into_iter().enumerate() {
                points.push(KeyPoint {
                    name: format!("M{m}"),
                    anchor_a: seg,
                    anchor_b: seg + 1,
                    s: 0.5,
                    segment: seg,
                });
            }
        }
        KeyPointSampling::PerSegment(n) => {
            for seg in 0..segments {
                for j in 1..=n {
                    let s = j as f64 / (n + 1) as f64;
                    points.push(KeyPoint {
                        name: format!("{}-{}@{:.3}", anchors[seg].name, anchors[seg + 1].name, s),
                        anchor_a: seg,
                        anchor_b: seg + 1,
                        s,
                        segment: seg,
                    });
                }
            }
        }
    }
    points
}

#[cfg(test)]
mod tests;
