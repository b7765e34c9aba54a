//! The free-floating space robot: mass properties, momentum matrices and the generalised
//! Jacobian of paper eq. (3), in the conventions of `../shared/vectors/ff_vectors_shared.json`.
//!
//! # Frames and conventions
//!
//! ```text
//! W        inertial (world) frame; every twist, momentum, Jacobian and inertia this module returns is in W axes
//! B        base centre-of-mass frame: pose_world_base = (R₀, r₀), r₀ = world position of the base CoM
//! 0        DH frame 0 (the arm's mount): pose_world_0 = pose_world_base · pose_base_mount
//! i        DH frame i (1..=N), ᵂTᵢ = ᵂT₀·⁰A₁···ⁱ⁻¹Aᵢ; link i is rigidly attached to frame i
//! t₀ = [v₀; ω₀]   base twist: v₀ = ṙ₀ (velocity of the base CoM), ω₀ with Ṙ₀ = [ω₀]× R₀
//! tₑ = [vₑ; ωₑ]   end-effector twist: velocity of o_N (no tool offset) and angular velocity of frame N
//! ```
//!
//! Mass properties: the base has mass m₀ and inertia I₀ about its CoM in B axes; link i has mass mᵢ,
//! CoM cᵢ in frame-i coordinates and inertia Iᵢ about that CoM in frame-i axes. Joints are massless.
//! In W: rᵢ = oᵢ + Rᵢ cᵢ, Iᵢᵂ = Rᵢ Iᵢ Rᵢᵀ, aᵢ = rᵢ − r₀.
//!
//! # Momentum about the base CoM
//!
//! ```text
//! h = [P; L] = H_b·t₀ + H_bm·Θ̇,   P = Σ mᵢ vᵢ,   L = Σ (Iᵢᵂ ωᵢ + mᵢ aᵢ × vᵢ)    (base + N links)
//!
//! H_b = ⎡ M·I₃       −[M·c]× ⎤      M = Σ mᵢ,  M·c = Σ mᵢ aᵢ  (c = r_g − r₀, system CoM),
//!       ⎣ [M·c]×      H_w    ⎦      H_w = I₀ᵂ + Σ (Iᵢᵂ + mᵢ [aᵢ]×ᵀ[aᵢ]×)                 (6×6, symmetric)
//!
//! H_bm column j (links j..N turn about z_{j−1} through o_{j−1}, base at rest), with the composite
//! sums over links k ≥ j   M_j = Σ m_k,  h_j = Σ m_k a_k,  Ī_j = Σ (I_kᵂ + m_k [a_k]×ᵀ[a_k]×),  d = o_{j−1} − r₀:
//!     P_j = z_{j−1} × (h_j − M_j·d)
//!     L_j = Ī_j·z_{j−1} − h_j × (z_{j−1} × d)                                            (6×N)
//! ```
//!
//! # End effector and the generalised Jacobian   [paper 3]
//!
//! ```text
//! tₑ = J_b·t₀ + J_m·Θ̇,    J_b = ⎡ I₃  −[pₑ − r₀]× ⎤,   J_m col j = ⎡ z_{j−1} × (pₑ − o_{j−1}) ⎤
//!                              ⎣ 0    I₃        ⎦                 ⎣ z_{j−1}                  ⎦
//! zero total momentum (h = 0):   t₀ = −H_b⁻¹·H_bm·Θ̇ = base_map·Θ̇
//!                                J_g = J_m − J_b·H_b⁻¹·H_bm                (SpaceDyn / SPART form)
//! ```
//!
//! `H_b⁻¹` is applied by blocks: with I_g = H_w + M[c]×[c]× (the system inertia about its CoM,
//! positive definite for a valid model; Cholesky), `ω₀ = I_g⁻¹(L − c × P)`, `v₀ = P/M + c × ω₀`.
//! J_g depends on R₀ and the mount, not on r₀.
//!
//! An independent derivation ([`FreeFloatingModel::generalized_jacobian_by_momentum`]) builds the
//! total momentum about the *world origin* from each body's CoM velocity and angular velocity,
//! `A_b·t₀ + A_m·Θ̇ = 0`, and solves it by LU; the tests require the two to agree to 1e-10.
//!
//! The hot functions ([`FreeFloatingModel::jacobians`], [`FreeFloatingModel::base_twist`]) use
//! fixed-size nalgebra types only and allocate nothing.

use nalgebra::{
    Cholesky, Matrix3, Matrix6, SMatrix, SVector, Translation3, Unit, UnitQuaternion, Vector3,
    Vector6,
};

use super::{Arm, Jacobian};
use crate::frames::{Pose, skew};

/// A 6×n matrix mapping joint rates to a momentum or a twist (H_bm, the base map).
pub type MomentumMatrix<const N: usize> = SMatrix<f64, 6, N>;

/// Errors of the free-floating model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FreeFloatingError {
    /// A mass property or a pose is out of range; `field` names it (`links[3].inertia`).
    #[error("{field}: {reason}")]
    Invalid {
        /// Path of the offending value.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// The system inertia about its centre of mass could not be factorised (non-finite input or
    /// mass properties far outside any physical range).
    #[error("the system inertia about its centre of mass is not positive definite")]
    SingularInertia,
}

fn invalid(field: String, reason: impl Into<String>) -> FreeFloatingError {
    FreeFloatingError::Invalid {
        field,
        reason: reason.into(),
    }
}

/// Relative tolerance of the symmetry and triangle-inequality checks of an inertia tensor.
pub const INERTIA_TOLERANCE: f64 = 1e-9;

/// Mass, centre of mass and inertia of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidBodyInertia {
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass in the body's frame, m (the base's must be zero: its frame is its CoM frame).
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, in the body frame's axes, kg·m² (symmetric,
    /// positive definite, principal moments obeying the triangle inequality).
    pub inertia: Matrix3<f64>,
}

impl RigidBodyInertia {
    /// A body from its mass, CoM and inertia about the CoM (not validated; see [`Self::validate`]).
    pub fn new(mass: f64, com: Vector3<f64>, inertia: Matrix3<f64>) -> Self {
        Self { mass, com, inertia }
    }

    /// A uniform box with the given edge lengths along its frame's axes, CoM at the origin:
    /// I = m/12·diag(b²+c², a²+c², a²+b²).
    pub fn uniform_box(mass: f64, edges: [f64; 3]) -> Self {
        let [a, b, c] = edges.map(|e| e * e);
        let k = mass / 12.0;
        Self {
            mass,
            com: Vector3::zeros(),
            inertia: Matrix3::from_diagonal(&Vector3::new(k * (b + c), k * (a + c), k * (a + b))),
        }
    }

    /// A thin-walled tube of radius `radius` and length `length` along the unit `axis`, CoM at `com`:
    /// I_axial = m·R², I_transverse = m·(R²/2 + L²/12).
    pub fn thin_tube(
        mass: f64,
        radius: f64,
        length: f64,
        axis: &Unit<Vector3<f64>>,
        com: Vector3<f64>,
    ) -> Self {
        let axial = mass * radius * radius;
        let transverse = mass * (radius * radius / 2.0 + length * length / 12.0);
        let uu = axis.into_inner() * axis.transpose();
        Self {
            mass,
            com,
            inertia: Matrix3::identity() * transverse + uu * (axial - transverse),
        }
    }

    /// The same body with mass and inertia multiplied by `factor` (CoM unchanged).
    pub fn scaled(&self, factor: f64) -> Self {
        Self {
            mass: self.mass * factor,
            com: self.com,
            inertia: self.inertia * factor,
        }
    }

    /// Check that every number is finite, the mass positive and the inertia physical; errors name
    /// `{field}.mass`, `{field}.com` or `{field}.inertia`.
    pub fn validate(&self, field: &str) -> Result<(), FreeFloatingError> {
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(invalid(
                format!("{field}.mass"),
                format!("must be a finite number > 0 kg, got {}", self.mass),
            ));
        }
        if !self.com.iter().all(|x| x.is_finite()) {
            return Err(invalid(format!("{field}.com"), "must be finite"));
        }
        let i = &self.inertia;
        let f = format!("{field}.inertia");
        if !i.iter().all(|x| x.is_finite()) {
            return Err(invalid(f, "must be finite"));
        }
        let scale = i.amax();
        if (i - i.transpose()).amax() > INERTIA_TOLERANCE * scale {
            return Err(invalid(f, "must be symmetric"));
        }
        let sym = (i + i.transpose()) * 0.5;
        let moments = sym.symmetric_eigenvalues();
        let (lo, sum) = (moments.min(), moments.sum());
        if !(lo > INERTIA_TOLERANCE * scale && lo > 0.0) {
            return Err(invalid(
                f,
                format!(
                    "must be positive definite (principal moments {:?} kg m^2)",
                    moments.as_slice()
                ),
            ));
        }
        for k in 0..3 {
            // I_k ≤ I_i + I_j for every permutation; equality is the planar-body limit.
            if moments[k] > sum - moments[k] + INERTIA_TOLERANCE * sum {
                return Err(invalid(
                    f,
                    format!(
                        "principal moments {:?} kg m^2 violate the triangle inequality",
                        moments.as_slice()
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// Mass properties of a free-floating base carrying an N-joint arm.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeFloatingModel<const N: usize> {
    /// The base: mass, inertia about its CoM in base (B) axes; `com` must be zero (B is the base
    /// CoM frame).
    pub base: RigidBodyInertia,
    /// Pose of DH frame 0 in the base CoM frame (`T_b_mount` of the vectors).
    pub pose_base_mount: Pose,
    /// Link i (index i−1): mass, CoM in DH frame i, inertia about the CoM in frame-i axes.
    pub links: [RigidBodyInertia; N],
}

/// Parameters of the default mass properties ([`FreeFloatingModel::paper_default`]).
pub mod paper_defaults {
    /// Link tube radius, m.
    pub const TUBE_RADIUS_M: f64 = 0.15;
    /// CFRP wall thickness, m.
    pub const TUBE_WALL_M: f64 = 0.006;
    /// CFRP density, kg/m³.
    pub const TUBE_DENSITY_KG_M3: f64 = 1600.0;
    /// Harness and thermal blanket per metre of link, kg/m.
    pub const PARASITIC_KG_PER_M: f64 = 9.0;
    /// Joint actuator mass carried by each link, kg.
    pub const JOINT_MASS_KG: f64 = 55.0;
    /// Shortest link tube (the d = 0 links 2 and 6 are joint housings of this length), m.
    pub const MIN_LINK_LENGTH_M: f64 = 0.4;
    /// Base (servicer) mass, kg.
    pub const BASE_MASS_KG: f64 = 3000.0;
    /// Base box edges, m.
    pub const BASE_BOX_M: [f64; 3] = [2.4, 2.4, 3.0];
    /// Mount position (centre of the base's +z face) in the base CoM frame, m.
    pub const MOUNT_P_M: [f64; 3] = [0.0, 0.0, 1.5];
}

impl FreeFloatingModel<7> {
    /// Default mass properties for the paper's arm (the paper gives none; these are the
    /// `meta.suggested_defaults` of `ff_vectors_shared.json`, a plausible proposal, not the
    /// paper's numbers).
    ///
    /// Rationale: the arm is ERA-class (ERA ≈ 11.3 m, 630 kg, CFRP limbs; SSRMS ≈ 17.6 m, 1.6–1.8 t);
    /// the paper's arm is Σd = 8.78 m long, so ≈ 60 kg/m gives ≈ 558 kg. Link i is one thin-walled
    /// tube along its joint axis z_{i−1}, from o_{i−1} to o_i, of length Lᵢ = max(dᵢ, 0.4 m) (the d = 0
    /// links 2 and 6 are 0.4 m joint housings centred on oᵢ); its CoM is the tube mid-point
    /// cᵢ = −(dᵢ/2)·uᵢ with uᵢ = z_{i−1} in frame i = (0, sin αᵢ, cos αᵢ). Tube: R = 0.15 m, CFRP wall
    /// 6 mm at 1600 kg/m³ (2πRtρ = 9.05 kg/m) plus 9 kg/m harness/thermal, plus a 55 kg joint
    /// actuator per link smeared into the tube (I_axial = mR², I_transverse = m(R²/2 + L²/12)).
    /// Base: a 3000 kg servicer, uniform box 2.4 × 2.4 × 3.0 m, arm mounted at the centre of its
    /// +z face (T_b_mount = translation (0, 0, 1.5) m, no rotation). Arm/base mass ratio ≈ 0.19,
    /// so the base reaction is significant.
    pub fn paper_default() -> Self {
        use paper_defaults::*;
        let per_metre =
            2.0 * std::f64::consts::PI * TUBE_RADIUS_M * TUBE_WALL_M * TUBE_DENSITY_KG_M3
                + PARASITIC_KG_PER_M;
        let links = Arm::<7>::PAPER_DH.map(|row| {
            let length = row.d.max(MIN_LINK_LENGTH_M);
            let (s, c) = row.alpha.sin_cos();
            // z_{i−1} in frame i coordinates: Rx(α)ᵀ·e_z. Snap the ±1/0 of the paper's right angles.
            let axis = Unit::new_normalize(Vector3::new(0.0, s.round_if_near(), c.round_if_near()));
            let mass = per_metre * length + JOINT_MASS_KG;
            RigidBodyInertia::thin_tube(
                mass,
                TUBE_RADIUS_M,
                length,
                &axis,
                -axis.into_inner() * (row.d / 2.0),
            )
        });
        Self {
            base: RigidBodyInertia::uniform_box(BASE_MASS_KG, BASE_BOX_M),
            pose_base_mount: Pose::from_parts(
                Translation3::from(Vector3::from(MOUNT_P_M)),
                UnitQuaternion::identity(),
            ),
            links,
        }
    }
}

trait RoundIfNear {
    fn round_if_near(self) -> Self;
}

impl RoundIfNear for f64 {
    /// cos(π/2) = 6e-17: treat values within 1e-12 of an integer as that integer.
    fn round_if_near(self) -> Self {
        if (self - self.round()).abs() < 1e-12 {
            self.round()
        } else {
            self
        }
    }
}

impl Default for FreeFloatingModel<7> {
    /// [`FreeFloatingModel::paper_default`].
    fn default() -> Self {
        Self::paper_default()
    }
}

/// One configuration of the free-floating robot, every quantity in world (W) axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorldConfiguration<const N: usize> {
    /// R₀: base attitude (base axes → world).
    pub rotation_world_base: Matrix3<f64>,
    /// r₀: world position of the base CoM, m.
    pub position_world_base: Vector3<f64>,
    /// I₀ᵂ = R₀ I₀ R₀ᵀ: base inertia about its CoM in world axes, kg·m².
    pub inertia_world_base: Matrix3<f64>,
    /// Rotation of DH frame 0 (the mount) in W.
    pub rotation_world_frame0: Matrix3<f64>,
    /// Origin o₀ of DH frame 0 in W, m.
    pub position_world_frame0: Vector3<f64>,
    /// Rotations of DH frames 1..=N in W (index i−1).
    pub rotations_world_frames: [Matrix3<f64>; N],
    /// Origins o₁..o_N in W (index i−1), m.
    pub positions_world_frames: [Vector3<f64>; N],
    /// CoM rᵢ of links 1..=N in W (index i−1), m.
    pub positions_world_link_com: [Vector3<f64>; N],
    /// Inertia Iᵢᵂ of links 1..=N about their CoM in W axes (index i−1), kg·m².
    pub inertias_world_links: [Matrix3<f64>; N],
}

impl<const N: usize> WorldConfiguration<N> {
    /// z axis of DH frame i (0..=N) in W.
    #[inline]
    pub fn z(&self, i: usize) -> Vector3<f64> {
        if i == 0 {
            self.rotation_world_frame0.column(2).into_owned()
        } else {
            self.rotations_world_frames[i - 1].column(2).into_owned()
        }
    }

    /// Origin of DH frame i (0..=N) in W, m.
    #[inline]
    pub fn origin(&self, i: usize) -> Vector3<f64> {
        if i == 0 {
            self.position_world_frame0
        } else {
            self.positions_world_frames[i - 1]
        }
    }

    /// pₑ = o_N, the end-effector position in W, m.
    #[inline]
    pub fn position_world_ee(&self) -> Vector3<f64> {
        self.positions_world_frames[N - 1]
    }

    /// Rotation of DH frame N in W.
    #[inline]
    pub fn rotation_world_ee(&self) -> Matrix3<f64> {
        self.rotations_world_frames[N - 1]
    }

    /// J_b = [[I₃, −[pₑ − r₀]×], [0, I₃]] (6×6): the end-effector twist produced by the base twist.
    pub fn j_b(&self) -> Matrix6<f64> {
        let mut j = Matrix6::identity();
        j.fixed_view_mut::<3, 3>(0, 3).copy_from(&-skew(
            &(self.position_world_ee() - self.position_world_base),
        ));
        j
    }

    /// J_m (6×N): the fixed-base geometric Jacobian at the current base pose, in W axes.
    pub fn j_m(&self) -> Jacobian<N> {
        let tip = self.position_world_ee();
        let mut j = Jacobian::<N>::zeros();
        for c in 0..N {
            let z = self.z(c);
            j.fixed_view_mut::<3, 1>(0, c)
                .copy_from(&z.cross(&(tip - self.origin(c))));
            j.fixed_view_mut::<3, 1>(3, c).copy_from(&z);
        }
        j
    }
}

/// Every free-floating quantity at one configuration (world axes, twists [v; ω]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FreeFloatingJacobians<const N: usize> {
    /// H_b (6×6): momentum about the base CoM per unit base twist.
    pub h_b: Matrix6<f64>,
    /// H_bm (6×N): momentum about the base CoM per unit joint rate, base at rest.
    pub h_bm: MomentumMatrix<N>,
    /// J_b (6×6): end-effector twist per unit base twist.
    pub j_b: Matrix6<f64>,
    /// J_m (6×N): fixed-base Jacobian in W at the current base pose.
    pub j_m: Jacobian<N>,
    /// J_g = J_m − J_b·H_b⁻¹·H_bm (6×N), the generalised Jacobian [paper 3].
    pub j_g: Jacobian<N>,
    /// −H_b⁻¹·H_bm (6×N): the base twist t₀ per unit joint rate under zero momentum.
    pub base_map: MomentumMatrix<N>,
    /// pₑ: end-effector position in W, m.
    pub position_world_ee: Vector3<f64>,
    /// Rotation of DH frame N in W.
    pub rotation_world_ee: Matrix3<f64>,
    /// r_g: the system centre of mass in W, m.
    pub position_world_system_com: Vector3<f64>,
    /// M: total mass of base and links, kg.
    pub total_mass: f64,
}

impl<const N: usize> FreeFloatingJacobians<N> {
    /// t₀ = [v₀; ω₀] = base_map·Θ̇: base CoM velocity and base angular velocity in W.
    pub fn base_twist(&self, qdot: &SVector<f64, N>) -> Vector6<f64> {
        self.base_map * qdot
    }

    /// tₑ = [vₑ; ωₑ] = J_g·Θ̇: velocity of o_N and angular velocity of frame N in W.
    pub fn ee_twist(&self, qdot: &SVector<f64, N>) -> Vector6<f64> {
        self.j_g * qdot
    }
}

/// Total momentum of base and links, with the largest single-body momenta as a scale.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Momentum {
    /// P = Σ mᵢ vᵢ in W, N·s.
    pub linear: Vector3<f64>,
    /// L about the base CoM r₀ in W, N·m·s.
    pub angular_about_base_com: Vector3<f64>,
    /// max over bodies of |mᵢ vᵢ|, N·s.
    pub max_body_linear: f64,
    /// max over bodies of |Iᵢᵂ ωᵢ + mᵢ aᵢ × vᵢ| (about r₀), N·m·s.
    pub max_body_angular: f64,
}

/// Rotate every link's mass properties into W and sum the composite terms.
struct Composite<const N: usize> {
    h_b: Matrix6<f64>,
    h_bm: MomentumMatrix<N>,
    total_mass: f64,
    /// Σ mᵢ aᵢ = M·(r_g − r₀).
    first_moment: Vector3<f64>,
}

impl<const N: usize> FreeFloatingModel<N> {
    /// A model from its parts, validated ([`Self::validate`]).
    pub fn new(
        base: RigidBodyInertia,
        pose_base_mount: Pose,
        links: [RigidBodyInertia; N],
    ) -> Result<Self, FreeFloatingError> {
        let model = Self {
            base,
            pose_base_mount,
            links,
        };
        model.validate()?;
        Ok(model)
    }

    /// Check every body ([`RigidBodyInertia::validate`], fields `base.…`, `links[i].…` with i the
    /// 0-based index), that `base.com` is zero and that the mount pose is finite.
    pub fn validate(&self) -> Result<(), FreeFloatingError> {
        self.base.validate("base")?;
        if self.base.com != Vector3::zeros() {
            return Err(invalid(
                "base.com".into(),
                "must be [0, 0, 0]: the base frame is its centre-of-mass frame",
            ));
        }
        for (i, link) in self.links.iter().enumerate() {
            link.validate(&format!("links[{i}]"))?;
        }
        let p = &self.pose_base_mount;
        if !(p.translation.vector.iter().all(|x| x.is_finite())
            && p.rotation.coords.iter().all(|x| x.is_finite()))
        {
            return Err(invalid("pose_base_mount".into(), "must be finite"));
        }
        Ok(())
    }

    /// Total mass of base and links, kg.
    pub fn total_mass(&self) -> f64 {
        self.base.mass + self.links.iter().map(|l| l.mass).sum::<f64>()
    }

    /// The same model with the base's mass and inertia multiplied by `factor`.
    pub fn with_base_scaled(&self, factor: f64) -> Self {
        Self {
            base: self.base.scaled(factor),
            ..*self
        }
    }

    /// Every frame, link CoM and link inertia in W for base pose `pose_world_base` (of the base CoM
    /// frame) and joint angles `q`.
    pub fn configuration(
        &self,
        arm: &Arm<N>,
        pose_world_base: &Pose,
        q: &SVector<f64, N>,
    ) -> WorldConfiguration<N> {
        let rotation_world_base = pose_world_base.rotation.to_rotation_matrix().into_inner();
        let position_world_base = pose_world_base.translation.vector;
        let pose_world_0 = pose_world_base * self.pose_base_mount;
        let r_w0 = pose_world_0.rotation.to_rotation_matrix().into_inner();
        let o_w0 = pose_world_0.translation.vector;
        let f = arm.frames(q);
        let mut rotations = [Matrix3::zeros(); N];
        let mut origins = [Vector3::zeros(); N];
        let mut coms = [Vector3::zeros(); N];
        let mut inertias = [Matrix3::zeros(); N];
        for i in 0..N {
            let r = r_w0 * f.rotations[i];
            let o = o_w0 + r_w0 * f.origins[i];
            let link = &self.links[i];
            rotations[i] = r;
            origins[i] = o;
            coms[i] = o + r * link.com;
            inertias[i] = r * link.inertia * r.transpose();
        }
        WorldConfiguration {
            rotation_world_base,
            position_world_base,
            inertia_world_base: rotation_world_base
                * self.base.inertia
                * rotation_world_base.transpose(),
            rotation_world_frame0: r_w0,
            position_world_frame0: o_w0,
            rotations_world_frames: rotations,
            positions_world_frames: origins,
            positions_world_link_com: coms,
            inertias_world_links: inertias,
        }
    }

    fn composite(&self, cfg: &WorldConfiguration<N>) -> Composite<N> {
        let r0 = cfg.position_world_base;
        // Suffix sums over links j..N: mass, first moment about r₀, second moment about r₀.
        let mut mass = 0.0;
        let mut first = Vector3::zeros();
        let mut second = Matrix3::zeros();
        let mut h_bm = MomentumMatrix::<N>::zeros();
        for j in (0..N).rev() {
            let m = self.links[j].mass;
            let a = cfg.positions_world_link_com[j] - r0;
            mass += m;
            first += a * m;
            // Iᵂ + m [a]×ᵀ[a]× = Iᵂ + m (|a|² I − a aᵀ)
            second += cfg.inertias_world_links[j]
                + (Matrix3::identity() * a.norm_squared() - a * a.transpose()) * m;
            let z = cfg.z(j);
            let d = cfg.origin(j) - r0;
            let p = z.cross(&(first - d * mass));
            let l = second * z - first.cross(&z.cross(&d));
            h_bm.fixed_view_mut::<3, 1>(0, j).copy_from(&p);
            h_bm.fixed_view_mut::<3, 1>(3, j).copy_from(&l);
        }
        let total_mass = self.base.mass + mass;
        let hx = skew(&first);
        let mut h_b = Matrix6::zeros();
        h_b.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * total_mass));
        h_b.fixed_view_mut::<3, 3>(0, 3).copy_from(&-hx);
        h_b.fixed_view_mut::<3, 3>(3, 0).copy_from(&hx);
        h_b.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&(cfg.inertia_world_base + second));
        Composite {
            h_b,
            h_bm,
            total_mass,
            first_moment: first,
        }
    }

    /// (H_b, H_bm): the momentum about the base CoM is h = H_b·t₀ + H_bm·Θ̇ (see the module doc).
    pub fn momentum_matrices(
        &self,
        cfg: &WorldConfiguration<N>,
    ) -> (Matrix6<f64>, MomentumMatrix<N>) {
        let c = self.composite(cfg);
        (c.h_b, c.h_bm)
    }

    /// H_b, H_bm, J_b, J_m, J_g and the base map at base pose `pose_world_base` and joints `q`.
    ///
    /// ```
    /// use nalgebra::SVector;
    /// use nullspace::frames::Pose;
    /// use nullspace::kinematics::{Arm, free_floating::FreeFloatingModel};
    /// let (arm, model) = (Arm::paper(), FreeFloatingModel::paper_default());
    /// let ff = model.jacobians(&arm, &Pose::identity(), &SVector::zeros()).unwrap();
    /// let qdot = SVector::<f64, 7>::repeat(0.01);
    /// // The end effector moves less than with a fixed base: the base recoils.
    /// assert!((ff.j_g * qdot).norm() < (ff.j_m * qdot).norm());
    /// ```
    pub fn jacobians(
        &self,
        arm: &Arm<N>,
        pose_world_base: &Pose,
        q: &SVector<f64, N>,
    ) -> Result<FreeFloatingJacobians<N>, FreeFloatingError> {
        let cfg = self.configuration(arm, pose_world_base, q);
        let comp = self.composite(&cfg);
        let base_map = -solve_h_b(&comp, &comp.h_bm)?;
        let j_b = cfg.j_b();
        let j_m = cfg.j_m();
        // J_b·X = [X_v − (pₑ − r₀) × X_ω ; X_ω], applied without forming the 6×6 product.
        let mut j_g = j_m + base_map;
        let lever = cfg.position_world_ee() - cfg.position_world_base;
        for c in 0..N {
            let w = base_map.fixed_view::<3, 1>(3, c).into_owned();
            let mut col = j_g.fixed_view_mut::<3, 1>(0, c);
            col += w.cross(&lever);
        }
        Ok(FreeFloatingJacobians {
            h_b: comp.h_b,
            h_bm: comp.h_bm,
            j_b,
            j_m,
            j_g,
            base_map,
            position_world_ee: cfg.position_world_ee(),
            rotation_world_ee: cfg.rotation_world_ee(),
            position_world_system_com: cfg.position_world_base
                + comp.first_moment / comp.total_mass,
            total_mass: comp.total_mass,
        })
    }

    /// t₀ = −H_b⁻¹·H_bm·Θ̇: the base twist [v₀; ω₀] (W) under zero total momentum.
    pub fn base_twist(
        &self,
        arm: &Arm<N>,
        pose_world_base: &Pose,
        q: &SVector<f64, N>,
        qdot: &SVector<f64, N>,
    ) -> Result<Vector6<f64>, FreeFloatingError> {
        let cfg = self.configuration(arm, pose_world_base, q);
        let comp = self.composite(&cfg);
        Ok(-solve_h_b(&comp, &(comp.h_bm * qdot))?)
    }

    /// Total momentum of base and links for base twist `base_twist` = [v₀; ω₀] and joint rates
    /// `qdot`, from each body's velocity propagated along the chain (ωᵢ = ωᵢ₋₁ + z_{i−1}θ̇ᵢ,
    /// v(oᵢ) = v(oᵢ₋₁) + ωᵢ × (oᵢ − oᵢ₋₁), v(rᵢ) = v(oᵢ) + ωᵢ × (rᵢ − oᵢ)).
    pub fn momentum(
        &self,
        cfg: &WorldConfiguration<N>,
        base_twist: &Vector6<f64>,
        qdot: &SVector<f64, N>,
    ) -> Momentum {
        let r0 = cfg.position_world_base;
        let v0 = base_twist.fixed_rows::<3>(0).into_owned();
        let w0 = base_twist.fixed_rows::<3>(3).into_owned();
        let mut linear = v0 * self.base.mass;
        let mut angular = cfg.inertia_world_base * w0;
        let (mut max_lin, mut max_ang) = (linear.norm(), angular.norm());
        let mut omega = w0;
        let mut prev = cfg.position_world_frame0;
        let mut v_origin = v0 + w0.cross(&(prev - r0));
        for i in 0..N {
            omega += cfg.z(i) * qdot[i];
            let o = cfg.positions_world_frames[i];
            v_origin += omega.cross(&(o - prev));
            prev = o;
            let rc = cfg.positions_world_link_com[i];
            let p = (v_origin + omega.cross(&(rc - o))) * self.links[i].mass;
            let l = cfg.inertias_world_links[i] * omega + (rc - r0).cross(&p);
            linear += p;
            angular += l;
            max_lin = max_lin.max(p.norm());
            max_ang = max_ang.max(l.norm());
        }
        Momentum {
            linear,
            angular_about_base_com: angular,
            max_body_linear: max_lin,
            max_body_angular: max_ang,
        }
    }

    /// J_g and the base map by a second, independent route (a cross-check, not the fast path):
    /// each body's CoM velocity vᵢ = v₀ + ω₀ × (rᵢ − r₀) + Σ_{j≤i} z_{j−1} × (rᵢ − o_{j−1})·θ̇ⱼ and
    /// angular velocity ωᵢ = ω₀ + Σ_{j≤i} z_{j−1}·θ̇ⱼ give the total momentum about the *world
    /// origin*, P = Σ mᵢvᵢ, L_O = Σ (Iᵢᵂωᵢ + mᵢ rᵢ × vᵢ), as A_b·t₀ + A_m·Θ̇ = 0; t₀ = −A_b⁻¹A_m·Θ̇ (LU),
    /// and tₑ = E_b·t₀ + E_m·Θ̇ from the end effector's own point and angular Jacobians.
    /// Returns (J_g, base map).
    pub fn generalized_jacobian_by_momentum(
        &self,
        arm: &Arm<N>,
        pose_world_base: &Pose,
        q: &SVector<f64, N>,
    ) -> Result<(Jacobian<N>, MomentumMatrix<N>), FreeFloatingError> {
        let cfg = self.configuration(arm, pose_world_base, q);
        let r0 = cfg.position_world_base;
        let mut a_b = Matrix6::zeros();
        let mut a_m = MomentumMatrix::<N>::zeros();
        // body (mass, CoM, world inertia, number of joints moving it)
        let bodies = (0..=N).map(|k| {
            if k == 0 {
                (self.base.mass, r0, cfg.inertia_world_base, 0)
            } else {
                (
                    self.links[k - 1].mass,
                    cfg.positions_world_link_com[k - 1],
                    cfg.inertias_world_links[k - 1],
                    k,
                )
            }
        });
        for (m, r, inertia, moved_by) in bodies {
            // v = T_b t₀ + T_m Θ̇,  ω = R_b t₀ + R_m Θ̇
            let mut t_b = SMatrix::<f64, 3, 6>::zeros();
            t_b.fixed_view_mut::<3, 3>(0, 0)
                .copy_from(&Matrix3::identity());
            t_b.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&-skew(&(r - r0)));
            let mut r_b = SMatrix::<f64, 3, 6>::zeros();
            r_b.fixed_view_mut::<3, 3>(0, 3)
                .copy_from(&Matrix3::identity());
            let mut t_m = SMatrix::<f64, 3, N>::zeros();
            let mut r_m = SMatrix::<f64, 3, N>::zeros();
            for j in 0..moved_by {
                let z = cfg.z(j);
                t_m.set_column(j, &z.cross(&(r - cfg.origin(j))));
                r_m.set_column(j, &z);
            }
            let rx = skew(&r);
            let mut rows = a_b.fixed_view_mut::<3, 6>(0, 0);
            rows += t_b * m;
            let mut rows = a_b.fixed_view_mut::<3, 6>(3, 0);
            rows += inertia * r_b + rx * t_b * m;
            let mut rows = a_m.fixed_view_mut::<3, N>(0, 0);
            rows += t_m * m;
            let mut rows = a_m.fixed_view_mut::<3, N>(3, 0);
            rows += inertia * r_m + rx * t_m * m;
        }
        let base_map = -a_b
            .lu()
            .solve(&a_m)
            .ok_or(FreeFloatingError::SingularInertia)?;
        let pe = cfg.position_world_ee();
        let mut e_b = Matrix6::zeros();
        e_b.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&Matrix3::identity());
        e_b.fixed_view_mut::<3, 3>(0, 3)
            .copy_from(&-skew(&(pe - r0)));
        e_b.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&Matrix3::identity());
        let mut e_m = Jacobian::<N>::zeros();
        for j in 0..N {
            let z = cfg.z(j);
            e_m.fixed_view_mut::<3, 1>(0, j)
                .copy_from(&z.cross(&(pe - cfg.origin(j))));
            e_m.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
        }
        Ok((e_b * base_map + e_m, base_map))
    }
}

/// X = H_b⁻¹·B by blocks: for each column [P; L], ω = I_g⁻¹(L − c × P), v = P/M + c × ω, with
/// c = r_g − r₀ and I_g = H_w + M[c]×[c]× (inertia about the system CoM; Cholesky).
fn solve_h_b<const N: usize, const K: usize>(
    comp: &Composite<N>,
    rhs: &SMatrix<f64, 6, K>,
) -> Result<SMatrix<f64, 6, K>, FreeFloatingError> {
    let m = comp.total_mass;
    let c = comp.first_moment / m;
    let cx = skew(&c);
    let h_w = comp.h_b.fixed_view::<3, 3>(3, 3).into_owned();
    let i_g = h_w + cx * cx * m;
    let chol = Cholesky::new(i_g).ok_or(FreeFloatingError::SingularInertia)?;
    let p = rhs.fixed_view::<3, K>(0, 0);
    let l = rhs.fixed_view::<3, K>(3, 0);
    let w = chol.solve(&(l - cx * p));
    let v = p / m + cx * w;
    let mut out = SMatrix::<f64, 6, K>::zeros();
    out.fixed_view_mut::<3, K>(0, 0).copy_from(&v);
    out.fixed_view_mut::<3, K>(3, 0).copy_from(&w);
    Ok(out)
}

#[cfg(test)]
mod tests;
