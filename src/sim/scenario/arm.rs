//! The arm and its base in a scenario: the DH chain or URDF of 6 to 12 joints with its anchors,
//! link radii and rate limits; the base, fixed or free-floating with its mass properties.

use std::sync::OnceLock;

use super::*;
use crate::kinematics::Rigid;

#[path = "mesh.rs"]
mod mesh;
#[path = "urdf.rs"]
mod urdf;
pub use urdf::{MAX_URDF_BYTES, UrdfArm, UrdfSpec};

/// Fewest joints of an arm: a 6-D task needs six.
pub const MIN_JOINTS: usize = 6;
/// Most joints of an arm.
pub const MAX_JOINTS: usize = 12;

/// The arm: a DH chain of 6 to 12 revolute joints and the anchors its link segments join. A
/// 7-joint chain keeps the paper's anchors O S E1 E2 W T (five segments, even for another
/// 7-row table); any other chain gets anchors from its table: the base O, then the origin oᵢ of
/// every frame that moves away from the last, preceded by the bend eᵢ = o_{i−1} + dᵢ·z_{i−1}
/// of a link with both d and a (`link_names` lists the segments: O-o1, o1-o2…). A URDF arm
/// (`urdf`, instead of `dh`) takes its chain, capsules and limits from the document
/// (docs/urdf.md).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// DH rows, base to tool: 6 to 12 of them, one per joint. Default: the paper's Table 1 (7).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub dh: Option<Vec<DhRowSpec>>,
    /// The arm as URDF (instead of `dh`): the chain from `base_link` to `tip_link`, its
    /// collision capsules and its joints' velocity limits (the rate limits unless
    /// `joint_rate_limits` is given).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub urdf: Option<UrdfSpec>,
    /// The URDF read once.
    #[serde(skip)]
    #[schemars(skip)]
    parsed: Parsed,
    /// Key-point sampling. Default `{"per_segment": 3}`.
    #[serde(default)]
    pub key_points: SamplingSpec,
    /// Capsule radius of each link segment, m, for the exact clearance, each in [0, 10]: one per
    /// segment between consecutive anchors (5 for the paper's: O-S, S-E1, E1-E2, E2-W, W-T).
    /// Default 0 (the segments themselves). A URDF arm takes its radii from its capsules.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(inner(range(min = 0.0, max = MAX_LINK_RADIUS)))]
    pub link_radii: Option<Vec<f64>>,
    /// |θ̇ᵢ| limits, rad/s, one per joint, each in (0, 1e3]; Θ̇ is scaled uniformly to meet
    /// them. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    #[schemars(inner(range(min = 5e-324, max = MAX_SPEED)))] // > 0
    pub joint_rate_limits: Option<Vec<f64>>,
    /// Position limits, one entry per joint: `{"lower": rad, "upper": rad}` (finite, within
    /// ±100, lower < upper) or `null` for an unlimited (continuous) joint. The planner keeps every
    /// joint inside: a null-space term near the stops and a hard stop on Θ̇ (docs/guarantees.md).
    /// `initial_joints` must lie inside. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub joint_limits: Option<Vec<Option<JointLimitSpec>>>,
}

/// The position limits of one joint, rad.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct JointLimitSpec {
    /// q⁻, rad, within ±100.
    #[schemars(range(min = -MAX_JOINT_ANGLE, max = MAX_JOINT_ANGLE))]
    pub lower: f64,
    /// q⁺, rad, within ±100 and above `lower`.
    #[schemars(range(min = -MAX_JOINT_ANGLE, max = MAX_JOINT_ANGLE))]
    pub upper: f64,
}

/// A cache that compares equal whatever it holds (two specs are equal by their fields).
#[derive(Debug, Clone, Default)]
struct Parsed(OnceLock<Result<UrdfArm, ValidationError>>);

impl PartialEq for Parsed {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl ArmSpec {
    /// An arm from a URDF.
    pub fn from_urdf(urdf: UrdfSpec) -> Self {
        Self {
            urdf: Some(urdf),
            ..Self::default()
        }
    }

    /// The URDF arm, parsed (once), if the arm is given as URDF.
    pub fn urdf_arm(&self) -> Option<Result<&UrdfArm, ValidationError>> {
        let spec = self.urdf.as_ref()?;
        Some(
            self.parsed
                .0
                .get_or_init(|| spec.parse())
                .as_ref()
                .map_err(|e| e.clone().under("urdf")),
        )
    }

    /// The DH rows (the paper's by default; none for a URDF arm).
    pub fn dh_rows(&self) -> Vec<DhRow> {
        match &self.dh {
            None => Arm::PAPER_DH.to_vec(),
            Some(rows) => rows
                .iter()
                .map(|r| DhRow {
                    a: r.a,
                    alpha: r.alpha,
                    d: r.d,
                    offset: r.offset,
                })
                .collect(),
        }
    }

    /// The number of joints (0 for a URDF that does not parse: validation refuses it).
    pub fn joint_count(&self) -> usize {
        match self.urdf_arm() {
            Some(urdf) => urdf.map_or(0, |u| u.joint_names.len()),
            None => self.dh.as_ref().map_or(Arm::PAPER_DH.len(), Vec::len),
        }
    }

    /// The anchors the link segments join, base to tool (type doc).
    pub fn anchors(&self) -> Vec<Anchor> {
        if let Some(urdf) = self.urdf_arm() {
            return urdf.map_or_else(|_| Vec::new(), |u| u.anchors.clone());
        }
        let rows = self.dh_rows();
        if rows.len() == Arm::PAPER_DH.len() {
            paper_anchors(rows[3].d)
        } else {
            dh_anchors(&rows)
        }
    }

    /// The link segments' names (`O-S`…): consecutive anchors.
    pub fn link_names(&self) -> Vec<String> {
        self.anchors()
            .windows(2)
            .map(|w| format!("{}-{}", w[0].name, w[1].name))
            .collect()
    }

    /// The capsule radius per link segment (zeros by default).
    pub fn link_radii(&self) -> Vec<f64> {
        match (&self.link_radii, self.urdf_arm()) {
            (Some(r), _) => r.clone(),
            (None, Some(urdf)) => urdf.map_or_else(|_| Vec::new(), |u| u.radii.clone()),
            (None, None) => vec![0.0; self.anchors().len().saturating_sub(1)],
        }
    }

    /// |θ̇ᵢ| limits, rad/s: `joint_rate_limits`, or a URDF's velocity limits when it gives any
    /// (a joint without one is unlimited).
    pub fn rate_limits(&self) -> Option<Vec<f64>> {
        if let Some(limits) = &self.joint_rate_limits {
            return Some(limits.clone());
        }
        let urdf = self.urdf_arm()?.ok()?;
        urdf.rate_limits.iter().any(Option::is_some).then(|| {
            urdf.rate_limits
                .iter()
                .map(|l| l.unwrap_or(f64::INFINITY))
                .collect()
        })
    }

    /// The position limits (lower, upper) per joint, `None` for an unlimited one:
    /// `joint_limits`, or a URDF's revolute limits when it gives any.
    pub fn position_limits(&self) -> Option<Vec<Option<(f64, f64)>>> {
        if let Some(given) = &self.joint_limits {
            return Some(
                given
                    .iter()
                    .map(|l| l.as_ref().map(|l| (l.lower, l.upper)))
                    .collect(),
            );
        }
        let urdf = self.urdf_arm()?.ok()?;
        urdf.position_limits
            .iter()
            .any(Option::is_some)
            .then(|| urdf.position_limits.clone())
    }

    /// The position limits as the planner's core type (±∞ for an unlimited joint); `None`
    /// without limits. Call after validation, with N the [`joint_count`](Self::joint_count) (a
    /// list of another length gives `None`).
    pub fn to_joint_limits<const N: usize>(&self) -> Option<JointLimits<N>> {
        let given = self.position_limits()?;
        if given.len() != N {
            return None;
        }
        let mut limits = JointLimits::<N>::default();
        for (i, l) in given.iter().enumerate() {
            if let Some((lower, upper)) = l {
                (limits.lower[i], limits.upper[i]) = (*lower, *upper);
            }
        }
        Some(limits)
    }

    /// Checks that joint angles `q` (one per joint, rad) lie within the position limits; the
    /// error's path is `[i]`, relative to the list.
    pub fn check_within_limits(&self, q: &[f64]) -> Result<(), ValidationError> {
        let Some(limits) = self.position_limits() else {
            return Ok(());
        };
        let source = |i: usize| match self.joint_limits {
            Some(_) => format!("arm.joint_limits[{i}]"),
            None => "the URDF's".to_string(),
        };
        for (i, (x, l)) in q.iter().zip(&limits).enumerate() {
            if let Some((lower, upper)) = l
                && !(lower <= x && x <= upper)
            {
                return Err(ValidationError::new(
                    format!("[{i}]"),
                    format!(
                        "{x} rad is outside joint {i}'s limits [{lower}, {upper}] ({})",
                        source(i)
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Builds the N-joint arm with a key-point sampling (call after validation, with N the
    /// [`joint_count`](Self::joint_count)).
    pub fn build<const N: usize>(&self, sampling: SamplingSpec) -> Result<Arm<N>, ValidationError> {
        let sampling = sampling.to_sampling();
        let arm = match self.urdf_arm() {
            Some(urdf) => {
                let urdf = urdf?;
                let links: [Rigid; N] = urdf
                    .links
                    .as_slice()
                    .try_into()
                    .map_err(|_| super::super::joints::unsupported(urdf.links.len()))?;
                Arm::<N>::from_links(urdf.base, links, urdf.anchors.clone(), sampling)
            }
            None => Arm::<N>::from_rows(&self.dh_rows(), self.anchors(), sampling),
        };
        arm.map_err(|e| ValidationError::new("arm", e.to_string()))
    }

    pub(super) fn validate(&self) -> Result<(), ValidationError> {
        if let Some(urdf) = self.urdf_arm() {
            if self.dh.is_some() {
                return Err(ValidationError::new(
                    "urdf",
                    "give the arm either as `dh` or as `urdf`, not both",
                ));
            }
            if self.link_radii.is_some() {
                return Err(ValidationError::new(
                    "link_radii",
                    "a URDF arm takes its radii from its collision capsules",
                ));
            }
            urdf?;
        }
        let joints = self.joint_count();
        if let Some(rows) = &self.dh {
            if !(MIN_JOINTS..=MAX_JOINTS).contains(&rows.len()) {
                return Err(ValidationError::new(
                    "dh",
                    format!(
                        "needs {MIN_JOINTS} to {MAX_JOINTS} rows (one per joint), got {}",
                        rows.len()
                    ),
                ));
            }
            for (i, r) in rows.iter().enumerate() {
                for (v, f) in [(r.a, "a"), (r.d, "d")] {
                    bounded(v, MAX_SIZE, &format!("dh[{i}].{f}"))?;
                }
                for (v, f) in [(r.alpha, "alpha"), (r.offset, "offset")] {
                    bounded(v, MAX_JOINT_ANGLE, &format!("dh[{i}].{f}"))?;
                }
            }
            if self.anchors().len() < 2 {
                return Err(ValidationError::new(
                    "dh",
                    "every row has d = a = 0: the chain has no link to keep clear",
                ));
            }
        }
        if let SamplingSpec::PerSegment(n) = self.key_points
            && n > MAX_SAMPLES_PER_SEGMENT
        {
            return Err(ValidationError::new(
                "key_points.per_segment",
                format!("must be at most {MAX_SAMPLES_PER_SEGMENT}"),
            ));
        }
        if let Some(radii) = &self.link_radii {
            let names = self.link_names();
            if radii.len() != names.len() {
                return Err(ValidationError::new(
                    "link_radii",
                    format!(
                        "needs one radius per link segment ({}), got {}",
                        names.join(", "),
                        radii.len()
                    ),
                ));
            }
            for (i, r) in radii.iter().enumerate() {
                range(*r, 0.0, MAX_LINK_RADIUS, &format!("link_radii[{i}]"))?;
            }
        }
        if let Some(limits) = &self.joint_rate_limits {
            joint_count(limits.len(), joints, "joint_rate_limits")?;
            for (i, l) in limits.iter().enumerate() {
                positive(*l, MAX_SPEED, &format!("joint_rate_limits[{i}]"))?;
            }
        }
        if let Some(limits) = &self.joint_limits {
            joint_count(limits.len(), joints, "joint_limits")?;
            for (i, l) in limits.iter().enumerate() {
                let Some(l) = l else { continue };
                let path = format!("joint_limits[{i}]");
                bounded(l.lower, MAX_JOINT_ANGLE, &format!("{path}.lower"))?;
                bounded(l.upper, MAX_JOINT_ANGLE, &format!("{path}.upper"))?;
                if l.lower >= l.upper {
                    return Err(ValidationError::new(
                        path,
                        format!("lower ({}) must be below upper ({})", l.lower, l.upper),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// The base of the arm: fixed, or free-floating (a space robot whose base moves in reaction to
/// the arm under zero total momentum, paper eq. 3; see docs/free_floating_sim.md).
// A struct with a `mode` (not a tagged enum) so that errors inside `mass_properties` keep their
// full JSON path; the free-floating loop is in `sim::run`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseSpec {
    /// `fixed` (default) or `free_floating`.
    pub mode: BaseMode,
    /// Free-floating only: mass properties of base and links. Default: the paper's model.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass_properties: Option<MassPropertiesSpec>,
    /// Free-floating only: initial pose of the base centre-of-mass frame in the inertial frame.
    /// Default: the pose that puts the arm's mount (DH frame 0) at the inertial origin, unrotated,
    /// so that a fixed-base scenario's coordinates mean the same at t = 0.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub initial_pose: Option<PoseSpec>,
}

/// How the base moves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum BaseMode {
    /// The base does not move; the inertial frame is DH frame 0.
    #[default]
    Fixed,
    /// The base floats freely: the planner uses the generalised Jacobian J_g and the base pose is
    /// integrated from momentum conservation.
    FreeFloating,
}

/// The schema of a row of an inertia tensor: three entries within ±[`MAX_INERTIA_KG_M2`].
fn inertia_row_schema() -> serde_json::Value {
    serde_json::json!({
        "type": "array",
        "items": {"type": "number", "minimum": -MAX_INERTIA_KG_M2, "maximum": MAX_INERTIA_KG_M2},
        "minItems": 3,
        "maxItems": 3
    })
}

/// Largest mass accepted for a body, kg (a base scaled far beyond any spacecraft is still a test).
pub const MAX_MASS_KG: f64 = 1e15;
/// Largest |entry| accepted in an inertia tensor, kg·m².
pub const MAX_INERTIA_KG_M2: f64 = 1e18;

/// Mass properties of a free-floating robot; every part defaults to the paper default's.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MassPropertiesSpec {
    /// The base body. Default: 3000 kg uniform box 2.4 × 2.4 × 3.0 m.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub base: Option<BaseBodySpec>,
    /// Pose of the arm's mount (DH frame 0) in the base centre-of-mass frame (`T_b_mount`).
    /// Default: position (0, 0, 1.5) m, no rotation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mount: Option<PoseSpec>,
    /// Links 1..n in order, one per joint. Default (the paper's 7-joint arm only): the
    /// thin-tube links of the paper default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    pub links: Option<Vec<LinkMassSpec>>,
}

/// The base body: its frame is its centre-of-mass frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseBodySpec {
    /// Mass, kg, in (0, 1e15].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_MASS_KG))]
    pub mass: f64,
    /// Inertia tensor about the CoM, base axes, kg·m² (rows, entries within ±1e18; symmetric,
    /// positive definite, triangle inequality).
    #[schemars(extend("items" = inertia_row_schema()))]
    pub inertia: [[f64; 3]; 3],
}

/// One link: rigidly attached to DH frame i.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkMassSpec {
    /// Mass, kg, in (0, 1e15].
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_MASS_KG))]
    pub mass: f64,
    /// Centre of mass in DH frame i, m, each coordinate within ±1e4.
    #[schemars(inner(range(min = -MAX_SIZE, max = MAX_SIZE)))]
    pub com: [f64; 3],
    /// Inertia tensor about the CoM, frame-i axes, kg·m² (rows, entries within ±1e18;
    /// symmetric, positive definite, triangle inequality).
    #[schemars(extend("items" = inertia_row_schema()))]
    pub inertia: [[f64; 3]; 3],
}

fn matrix3(rows: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::from_fn(|r, c| rows[r][c])
}

fn mass_and_inertia(mass: f64, inertia: &[[f64; 3]; 3]) -> Result<(), ValidationError> {
    positive(mass, MAX_MASS_KG, "mass")?;
    for (r, row) in inertia.iter().enumerate() {
        for (c, x) in row.iter().enumerate() {
            bounded(*x, MAX_INERTIA_KG_M2, &format!("inertia[{r}][{c}]"))?;
        }
    }
    Ok(())
}

impl MassPropertiesSpec {
    /// The model (defaults filled in) after the range checks; the physical checks of
    /// [`FreeFloatingModel::validate`] name `base.…`, `links[i].…` or `mount`.
    /// `N` is the arm's joint count: without `links`, only the paper's 7-joint arm has defaults.
    pub fn to_model<const N: usize>(&self) -> Result<FreeFloatingModel<N>, ValidationError> {
        let paper = FreeFloatingModel::paper_default();
        let links = match &self.links {
            Some(links) => {
                joint_count(links.len(), N, "links")?;
                let mut out = [paper.links[0]; N];
                for (i, (l, slot)) in links.iter().zip(out.iter_mut()).enumerate() {
                    let path = format!("links[{i}]");
                    mass_and_inertia(l.mass, &l.inertia).map_err(|e| e.under(&path))?;
                    for (k, x) in l.com.iter().enumerate() {
                        bounded(*x, MAX_SIZE, &format!("{path}.com[{k}]"))?;
                    }
                    *slot =
                        RigidBodyInertia::new(l.mass, Vector3::from(l.com), matrix3(&l.inertia));
                }
                out
            }
            None => paper.links.as_slice().try_into().map_err(|_| {
                ValidationError::new(
                    "links",
                    format!(
                        "required for an arm of {N} joints (the defaults are the paper's 7 links)"
                    ),
                )
            })?,
        };
        let mut model = FreeFloatingModel {
            base: paper.base,
            pose_base_mount: paper.pose_base_mount,
            links,
        };
        if let Some(b) = &self.base {
            mass_and_inertia(b.mass, &b.inertia).map_err(|e| e.under("base"))?;
            model.base = RigidBodyInertia::new(b.mass, Vector3::zeros(), matrix3(&b.inertia));
        }
        if let Some(m) = &self.mount {
            m.validate().map_err(|e| e.under("mount"))?;
            model.pose_base_mount = m.to_pose();
        }
        model.validate().map_err(|e| match e {
            FreeFloatingError::Invalid { field, reason } => {
                let field = if field == "pose_base_mount" {
                    "mount".to_string()
                } else {
                    field
                };
                ValidationError::new(field, reason)
            }
            FreeFloatingError::SingularInertia => {
                ValidationError::new("", "the system inertia is not positive definite")
            }
        })?;
        Ok(model)
    }
}

impl BaseSpec {
    /// Checks the mass properties (for an arm of `joints` joints) and the initial pose; paths
    /// relative to `base`.
    pub fn validate(&self, joints: usize) -> Result<(), ValidationError> {
        with_joints!(joints, N => self.free_floating::<N>().map(|_| ()))
    }

    /// For a free-floating base, its model and the initial pose of the base CoM frame in the
    /// inertial frame; `None` for a fixed base.
    pub fn free_floating<const N: usize>(
        &self,
    ) -> Result<Option<(FreeFloatingModel<N>, Pose)>, ValidationError> {
        if self.mode == BaseMode::Fixed {
            for (given, path) in [
                (self.mass_properties.is_some(), "mass_properties"),
                (self.initial_pose.is_some(), "initial_pose"),
            ] {
                if given {
                    return Err(ValidationError::new(
                        path,
                        "only for \"mode\": \"free_floating\"",
                    ));
                }
            }
            return Ok(None);
        }
        let model = self
            .mass_properties
            .as_ref()
            .unwrap_or(&MassPropertiesSpec::default())
            .to_model::<N>()
            .map_err(|e| e.under("mass_properties"))?;
        let pose = match &self.initial_pose {
            Some(p) => {
                p.validate().map_err(|e| e.under("initial_pose"))?;
                p.to_pose()
            }
            None => model.pose_base_mount.inverse(),
        };
        Ok(Some((model, pose)))
    }
}
