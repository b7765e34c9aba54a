//! The scenario: serde types of the JSON that `nullspace simulate` reads and `POST /sessions`
//! takes (DESIGN §3), their JSON Schema (schemars, from the same types) and their validation.
//!
//! Every type rejects unknown fields. Deserialisation goes through `serde_path_to_error`, and
//! [`Scenario::validate`] checks every number, so every error names its JSON path:
//! `obstacles[1].primitives[0].shape.radius: must be > 0 and <= 10000 m, got -1`.
//!
//! Units are SI: metres, seconds, radians. Orientations are one tagged object,
//! `{"quaternion": {"w","x","y","z"}}` | `{"euler_xyz": [α,β,γ]}` (R = Rx·Ry·Rz) |
//! `{"euler_zyx": [z,y,x]}` (R = Rz·Ry·Rx); output always uses the quaternion.

use std::collections::HashSet;

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};
use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

use super::strict::{self, Strict};
use crate::frames::{self, Pose, Twist};
use crate::geometry::{Envelope, GeometryError, MAX_SIZE, Primitive};
use crate::kinematics::free_floating::{FreeFloatingError, FreeFloatingModel, RigidBodyInertia};
use crate::kinematics::{Arm, DhRow, KeyPointSampling, MAX_SAMPLES_PER_SEGMENT};

/// Most obstacles in one scenario.
pub const MAX_OBSTACLES: usize = 1000;
/// Most primitives in one obstacle.
pub const MAX_PRIMITIVES: usize = 64;
/// Most control periods in one run (duration / dt).
pub const MAX_STEPS: f64 = 1e6;
/// Largest obstacle margin d_s, m.
pub const MAX_MARGIN: f64 = 999.0;
/// Largest obstacle weight w.
pub const MAX_WEIGHT: f64 = 1e6;
/// Longest scenario, s.
pub const MAX_DURATION: f64 = 1e9;
/// Smallest and largest control period, s.
pub const DT_RANGE_S: (f64, f64) = (1e-5, 10.0);
/// Most segments or waypoints in one scripted motion.
pub const MAX_SCRIPT_LEN: usize = 10_000;
/// Largest k_m.
pub const MAX_K_MAX: f64 = 1e3;
/// Largest λ.
pub const MAX_LAMBDA: f64 = 1e6;
/// Largest speed accepted anywhere, m/s (linear) and rad/s (angular).
pub const MAX_SPEED: f64 = 1e3;
/// Largest joint angle accepted, rad.
pub const MAX_JOINT_ANGLE: f64 = 100.0;
/// Longest obstacle id (ids are `[A-Za-z0-9_.-]+`, they name CSV columns).
pub const MAX_ID_LEN: usize = 64;

/// A validation error: the JSON path of the offending value and what is wrong with it.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{path}: {message}")]
pub struct ValidationError {
    /// JSON path (`obstacles[1].primitives[0].shape.radius`), empty for the document itself.
    pub path: String,
    /// What is wrong.
    pub message: String,
}

impl ValidationError {
    /// An error at `path`.
    pub fn new(path: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            path: path.into(),
            message: message.into(),
        }
    }

    /// The same error under a prefix (`obstacles[2]` + `.` + path).
    pub fn under(self, prefix: &str) -> Self {
        let path = if self.path.is_empty() {
            prefix.to_string()
        } else if prefix.is_empty() {
            self.path
        } else if self.path.starts_with('[') {
            format!("{prefix}{}", self.path)
        } else {
            format!("{prefix}.{}", self.path)
        };
        Self {
            path,
            message: self.message,
        }
    }

    /// A geometry error whose field is relative to `prefix`.
    pub fn from_geometry(error: &GeometryError, prefix: &str) -> Self {
        let field = match error {
            GeometryError::NotFinite { field }
            | GeometryError::BadSize { field, .. }
            | GeometryError::BadExponent { field, .. }
            | GeometryError::Invalid { field, .. } => field.clone(),
        };
        let text = error.to_string();
        let message = text
            .strip_prefix(&format!("{field}: "))
            .unwrap_or(&text)
            .to_string();
        Self::new(field, message).under(prefix)
    }
}

/// Parse a scenario from JSON text and validate it; errors carry the JSON path.
pub fn parse_scenario(text: &str) -> Result<Scenario, ValidationError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    let scenario: Scenario = serde_path_to_error::deserialize(Strict(de)).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        ValidationError::new(path, e.into_inner().to_string())
    })?;
    scenario.validate()?;
    Ok(scenario)
}

/// The JSON Schema of [`Scenario`], pretty-printed (what `api/scenario.schema.json` holds).
pub fn scenario_schema_json() -> String {
    let mut schema = schemars::schema_for!(Scenario).to_value();
    super::schema::tidy(&mut schema);
    let mut text = serde_json::to_string_pretty(&schema).unwrap_or_default();
    text.push('\n');
    text
}

// ---------------------------------------------------------------------------------------------
// Types

/// A whole simulation: the arm, its start, the target, the obstacles, the planner and the duration.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// A short name (reports, figure titles).
    pub name: String,
    /// Free text: what the scenario shows, what its source does not give.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The arm. Default: the paper's 7-DOF arm.
    #[serde(default)]
    pub arm: ArmSpec,
    /// The base. Default: fixed.
    #[serde(default)]
    pub base: BaseSpec,
    /// Θ0, rad, each within ±100.
    #[schemars(inner(range(min = -MAX_JOINT_ANGLE, max = MAX_JOINT_ANGLE)))]
    pub initial_joints: [f64; 7],
    /// What the end-effector follows.
    pub target: TargetSpec,
    /// The obstacles, in report order.
    #[serde(default)]
    pub obstacles: Vec<ObstacleSpec>,
    /// Planner settings.
    #[serde(default)]
    pub planner: PlannerSpec,
    /// Simulated time, s, in (0, 1e9] (and at most 10⁶ ticks of `planner.dt`).
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_DURATION))]
    pub duration: f64,
}

/// Largest quaternion component accepted (it is normalised).
pub const MAX_QUATERNION_COMPONENT: f64 = 1e6;

/// A unit quaternion (normalised on input; any size up to 1e6 a component, not zero).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(extend("not" = {"properties": {"w": {"const": 0}, "x": {"const": 0}, "y": {"const": 0}, "z": {"const": 0}}}))]
pub struct QuaternionSpec {
    /// Scalar part.
    #[schemars(range(min = -MAX_QUATERNION_COMPONENT, max = MAX_QUATERNION_COMPONENT))]
    pub w: f64,
    /// x of the vector part.
    #[schemars(range(min = -MAX_QUATERNION_COMPONENT, max = MAX_QUATERNION_COMPONENT))]
    pub x: f64,
    /// y of the vector part.
    #[schemars(range(min = -MAX_QUATERNION_COMPONENT, max = MAX_QUATERNION_COMPONENT))]
    pub y: f64,
    /// z of the vector part.
    #[schemars(range(min = -MAX_QUATERNION_COMPONENT, max = MAX_QUATERNION_COMPONENT))]
    pub z: f64,
}

impl QuaternionSpec {
    /// The largest |component|.
    fn largest(&self) -> f64 {
        [self.w, self.x, self.y, self.z]
            .into_iter()
            .fold(0.0, |m, c| m.max(c.abs()))
    }
}

/// An orientation, one of three tagged forms (radians).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum Orientation {
    /// A unit quaternion.
    Quaternion(QuaternionSpec),
    /// X-Y-Z Euler angles (α, β, γ): R = Rx(α)·Ry(β)·Rz(γ).
    EulerXyz([f64; 3]),
    /// Z-Y-X Euler angles (z, y, x): R = Rz(z)·Ry(y)·Rx(x).
    EulerZyx([f64; 3]),
}

impl Default for Orientation {
    fn default() -> Self {
        Orientation::Quaternion(QuaternionSpec {
            w: 1.0,
            x: 0.0,
            y: 0.0,
            z: 0.0,
        })
    }
}

impl Orientation {
    /// The quaternion form of a rotation.
    pub fn from_quaternion(q: &UnitQuaternion<f64>) -> Self {
        let c = q.coords; // (x, y, z, w)
        Orientation::Quaternion(QuaternionSpec {
            w: c.w,
            x: c.x,
            y: c.y,
            z: c.z,
        })
    }

    fn validate(&self) -> Result<(), ValidationError> {
        match self {
            Orientation::Quaternion(q) => {
                for (v, f) in [(q.w, "w"), (q.x, "x"), (q.y, "y"), (q.z, "z")] {
                    bounded(v, MAX_QUATERNION_COMPONENT, &format!("quaternion.{f}"))?;
                }
                if q.largest() == 0.0 {
                    return Err(ValidationError::new(
                        "quaternion",
                        "must not be zero (it is normalised)",
                    ));
                }
                Ok(())
            }
            Orientation::EulerXyz(a) => angles(a, "euler_xyz"),
            Orientation::EulerZyx(a) => angles(a, "euler_zyx"),
        }
    }

    /// The rotation (call after validation).
    pub fn to_quaternion(&self) -> UnitQuaternion<f64> {
        match self {
            Orientation::Quaternion(q) => {
                // A tiny quaternion is scaled up first, so that its squared norm cannot
                // underflow; any other is normalised as given (the same bits as before).
                let m = q.largest();
                let s = if m < 1e-100 { m } else { 1.0 };
                UnitQuaternion::from_quaternion(Quaternion::new(q.w / s, q.x / s, q.y / s, q.z / s))
            }
            Orientation::EulerXyz(a) => {
                frames::quaternion_from_matrix(&frames::rotation_from_euler_xyz(&Vector3::from(*a)))
            }
            Orientation::EulerZyx(a) => {
                frames::quaternion_from_matrix(&frames::rotation_from_euler_zyx(&Vector3::from(*a)))
            }
        }
    }
}

/// A pose: position (m) and orientation, in the base frame unless said otherwise.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PoseSpec {
    /// Position, m, each coordinate within 10 km.
    #[serde(default)]
    #[schemars(inner(range(min = -MAX_SIZE, max = MAX_SIZE)))]
    pub position: [f64; 3],
    /// Orientation. Default: identity.
    #[serde(default)]
    pub orientation: Orientation,
}

impl PoseSpec {
    /// The output form of a pose (orientation as a quaternion).
    pub fn from_pose(pose: &Pose) -> Self {
        let t = pose.translation.vector;
        Self {
            position: [t.x, t.y, t.z],
            orientation: Orientation::from_quaternion(&pose.rotation),
        }
    }

    /// The pose (call after validation).
    pub fn to_pose(&self) -> Pose {
        Isometry3::from_parts(
            Translation3::from(Vector3::from(self.position)),
            self.orientation.to_quaternion(),
        )
    }

    /// Checks the position (finite, within [`MAX_SIZE`]) and the orientation; paths relative to the pose.
    pub fn validate(&self) -> Result<(), ValidationError> {
        for (i, x) in self.position.iter().enumerate() {
            let path = format!("position[{i}]");
            finite(*x, &path)?;
            if x.abs() > MAX_SIZE {
                return Err(ValidationError::new(
                    path,
                    format!("must be within {MAX_SIZE} m of the origin"),
                ));
            }
        }
        self.orientation
            .validate()
            .map_err(|e| e.under("orientation"))
    }
}

/// Linear (m/s) and angular (rad/s) velocity, both in the base frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TwistSpec {
    /// Velocity of the body origin, m/s. Default 0.
    #[serde(default)]
    pub linear: [f64; 3],
    /// Angular velocity, rad/s. Default 0.
    #[serde(default)]
    pub angular: [f64; 3],
}

impl TwistSpec {
    /// The twist.
    pub fn to_twist(&self) -> Twist {
        Twist::new(Vector3::from(self.linear), Vector3::from(self.angular))
    }

    /// The JSON form of a twist.
    pub fn from_twist(t: &Twist) -> Self {
        Self {
            linear: t.linear.into(),
            angular: t.angular.into(),
        }
    }

    /// Checks both parts (finite, at most [`MAX_SPEED`]).
    pub fn validate(&self) -> Result<(), ValidationError> {
        for (part, v) in [("linear", &self.linear), ("angular", &self.angular)] {
            for (i, x) in v.iter().enumerate() {
                let path = format!("{part}[{i}]");
                finite(*x, &path)?;
                if x.abs() > MAX_SPEED {
                    return Err(ValidationError::new(
                        path,
                        format!("must be within ±{MAX_SPEED}"),
                    ));
                }
            }
        }
        Ok(())
    }
}

/// One standard DH row (m, rad).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DhRowSpec {
    /// Link length a, m.
    #[serde(default)]
    pub a: f64,
    /// Link twist α, rad.
    #[serde(default)]
    pub alpha: f64,
    /// Link offset d, m.
    #[serde(default)]
    pub d: f64,
    /// Joint angle offset, rad.
    #[serde(default)]
    pub offset: f64,
}

/// Key-point sampling: `"paper"` (the ten points O S E1 E2 W T M0–M3) or `{"per_segment": n}`
/// (the six anchors plus n evenly spaced points on each of the five segments).
///
/// The default is `{"per_segment": 3}`: with the paper's ten points a sphere of radius 0.5 m can
/// slip between S and M1 (1.47 m apart) without any key point seeing it (`stress-crossing.json`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum SamplingSpec {
    /// The paper's ten key points.
    Paper,
    /// The anchors and n interior points per segment.
    PerSegment(#[schemars(range(max = MAX_SAMPLES_PER_SEGMENT))] usize),
}

/// Samples per segment of the default sampling.
pub const DEFAULT_SAMPLES_PER_SEGMENT: usize = 3;

impl Default for SamplingSpec {
    fn default() -> Self {
        SamplingSpec::PerSegment(DEFAULT_SAMPLES_PER_SEGMENT)
    }
}

impl SamplingSpec {
    /// The kinematics form.
    pub fn to_sampling(self) -> KeyPointSampling {
        match self {
            SamplingSpec::Paper => KeyPointSampling::Paper,
            SamplingSpec::PerSegment(n) => KeyPointSampling::PerSegment(n),
        }
    }
}

/// The arm: a 7-joint DH chain with the paper's anchors (O S E1 E2 W T).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ArmSpec {
    /// DH rows, base to tool (7 of them). Default: the paper's Table 1.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dh: Option<Vec<DhRowSpec>>,
    /// Key-point sampling. Default `{"per_segment": 3}`.
    #[serde(default)]
    pub key_points: SamplingSpec,
    /// Capsule radius of each of the 5 link segments (O-S, S-E1, E1-E2, E2-W, W-T), m, for the
    /// exact clearance. Default 0 (the segments themselves).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub link_radii: Option<Vec<f64>>,
    /// |θ̇ᵢ| limits, rad/s; Θ̇ is scaled uniformly to meet them. Default: none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub joint_rate_limits: Option<[f64; 7]>,
}

/// Names of the five link segments between the paper's anchors.
pub const LINK_NAMES: [&str; 5] = ["O-S", "S-E1", "E1-E2", "E2-W", "W-T"];

impl ArmSpec {
    /// The DH rows (the paper's by default).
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

    /// The capsule radius per link segment (zeros by default).
    pub fn link_radii(&self) -> [f64; 5] {
        let mut out = [0.0; 5];
        if let Some(r) = &self.link_radii {
            for (o, x) in out.iter_mut().zip(r) {
                *o = *x;
            }
        }
        out
    }

    /// Builds the arm with a key-point sampling (call after validation).
    pub fn build(&self, sampling: SamplingSpec) -> Result<Arm<7>, ValidationError> {
        let rows = self.dh_rows();
        let d4 = rows.get(3).map(|r| r.d).unwrap_or(0.0);
        Arm::<7>::from_rows(
            &rows,
            crate::kinematics::paper_anchors(d4),
            sampling.to_sampling(),
        )
        .map_err(|e| ValidationError::new("arm", e.to_string()))
    }

    fn validate(&self) -> Result<(), ValidationError> {
        if let Some(rows) = &self.dh {
            if rows.len() != 7 {
                return Err(ValidationError::new(
                    "dh",
                    format!(
                        "the simulation supports 7-joint chains, got {} rows",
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
            if radii.len() != 5 {
                return Err(ValidationError::new(
                    "link_radii",
                    format!(
                        "needs one radius per link segment ({}), got {}",
                        LINK_NAMES.join(", "),
                        radii.len()
                    ),
                ));
            }
            for (i, r) in radii.iter().enumerate() {
                range(*r, 0.0, 10.0, &format!("link_radii[{i}]"))?;
            }
        }
        if let Some(limits) = &self.joint_rate_limits {
            for (i, l) in limits.iter().enumerate() {
                positive(*l, MAX_SPEED, &format!("joint_rate_limits[{i}]"))?;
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
    /// Links 1..7 in order (exactly 7). Default: the thin-tube links of the paper default.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub links: Option<Vec<LinkMassSpec>>,
}

/// The base body: its frame is its centre-of-mass frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct BaseBodySpec {
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Inertia tensor about the CoM, base axes, kg·m² (rows; symmetric, positive definite,
    /// triangle inequality).
    pub inertia: [[f64; 3]; 3],
}

/// One link: rigidly attached to DH frame i.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct LinkMassSpec {
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass in DH frame i, m.
    pub com: [f64; 3],
    /// Inertia tensor about the CoM, frame-i axes, kg·m² (rows; symmetric, positive definite,
    /// triangle inequality).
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
    pub fn to_model(&self) -> Result<FreeFloatingModel<7>, ValidationError> {
        let mut model = FreeFloatingModel::paper_default();
        if let Some(b) = &self.base {
            mass_and_inertia(b.mass, &b.inertia).map_err(|e| e.under("base"))?;
            model.base = RigidBodyInertia::new(b.mass, Vector3::zeros(), matrix3(&b.inertia));
        }
        if let Some(m) = &self.mount {
            m.validate().map_err(|e| e.under("mount"))?;
            model.pose_base_mount = m.to_pose();
        }
        if let Some(links) = &self.links {
            if links.len() != 7 {
                return Err(ValidationError::new(
                    "links",
                    format!("must list 7 links (one per joint), got {}", links.len()),
                ));
            }
            for (i, (l, slot)) in links.iter().zip(model.links.iter_mut()).enumerate() {
                let path = format!("links[{i}]");
                mass_and_inertia(l.mass, &l.inertia).map_err(|e| e.under(&path))?;
                for (k, x) in l.com.iter().enumerate() {
                    bounded(*x, MAX_SIZE, &format!("{path}.com[{k}]"))?;
                }
                *slot = RigidBodyInertia::new(l.mass, Vector3::from(l.com), matrix3(&l.inertia));
            }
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
    /// Checks the mass properties and the initial pose; paths relative to `base`.
    pub fn validate(&self) -> Result<(), ValidationError> {
        self.free_floating().map(|_| ())
    }

    /// For a free-floating base, its model and the initial pose of the base CoM frame in the
    /// inertial frame; `None` for a fixed base.
    pub fn free_floating(&self) -> Result<Option<(FreeFloatingModel<7>, Pose)>, ValidationError> {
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
            .map(|m| m.to_model())
            .transpose()
            .map_err(|e| e.under("mass_properties"))?
            .unwrap_or_else(FreeFloatingModel::paper_default);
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

/// One time-stamped segment of a piecewise-constant twist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TwistSegment {
    /// Start time, s (the first segment starts at 0; strictly increasing).
    pub start: f64,
    /// Velocity of the body origin from `start` on, m/s.
    #[serde(default)]
    pub linear: [f64; 3],
    /// Angular velocity from `start` on, rad/s.
    #[serde(default)]
    pub angular: [f64; 3],
}

/// A time-stamped pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time, s (strictly increasing).
    pub t: f64,
    /// The pose at `t`.
    pub pose: PoseSpec,
}

/// How a body (obstacle or target) moves from its `pose`.
// Deserialize: see `impl Tagged` below (a field of another kind is refused, not dropped).
#[derive(Debug, Clone, PartialEq, Default, Serialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum MotionSpec {
    /// At rest.
    #[default]
    Static,
    /// A constant twist (the paper's case).
    Twist {
        /// m/s, base frame.
        #[serde(default)]
        linear: [f64; 3],
        /// rad/s, base frame.
        #[serde(default)]
        angular: [f64; 3],
    },
    /// A piecewise-constant twist; the last segment lasts forever.
    Piecewise {
        /// Segments in time order, the first at t = 0.
        #[schemars(length(min = 1, max = MAX_SCRIPT_LEN))]
        segments: Vec<TwistSegment>,
    },
    /// Time-stamped poses, linear in position and slerp in rotation between them; held before the
    /// first and after the last. `pose` of the body is then not used (it may be omitted).
    Waypoints {
        /// At least one, times strictly increasing.
        #[schemars(length(min = 1, max = MAX_SCRIPT_LEN))]
        waypoints: Vec<Waypoint>,
    },
}

/// The `type` of a [`MotionSpec`].
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MotionKind {
    /// [`MotionSpec::Static`].
    Static,
    /// [`MotionSpec::Twist`].
    Twist,
    /// [`MotionSpec::Piecewise`].
    Piecewise,
    /// [`MotionSpec::Waypoints`].
    Waypoints,
}

/// Every field of every [`MotionSpec`], as read.
#[derive(Debug, Default)]
pub struct MotionFields {
    linear: Option<[f64; 3]>,
    angular: Option<[f64; 3]>,
    segments: Option<Vec<TwistSegment>>,
    waypoints: Option<Vec<Waypoint>>,
}

impl strict::Tagged for MotionSpec {
    type Kind = MotionKind;
    type Fields = MotionFields;
    const FIELDS: &'static [&'static str] = &["linear", "angular", "segments", "waypoints"];
    const EXPECTING: &'static str = "a motion";

    fn kind_name(kind: MotionKind) -> &'static str {
        match kind {
            MotionKind::Static => "static",
            MotionKind::Twist => "twist",
            MotionKind::Piecewise => "piecewise",
            MotionKind::Waypoints => "waypoints",
        }
    }

    fn takes(kind: MotionKind) -> &'static [&'static str] {
        match kind {
            MotionKind::Static => &[],
            MotionKind::Twist => &["linear", "angular"],
            MotionKind::Piecewise => &["segments"],
            MotionKind::Waypoints => &["waypoints"],
        }
    }

    fn read<'de, A: serde::de::MapAccess<'de>>(
        f: &mut MotionFields,
        i: usize,
        map: &mut A,
    ) -> Result<(), A::Error> {
        match i {
            0 => f.linear = Some(map.next_value()?),
            1 => f.angular = Some(map.next_value()?),
            2 => f.segments = Some(map.next_value()?),
            _ => f.waypoints = Some(map.next_value()?),
        }
        Ok(())
    }

    fn build<E: serde::de::Error>(kind: MotionKind, f: MotionFields) -> Result<Self, E> {
        Ok(match kind {
            MotionKind::Static => MotionSpec::Static,
            MotionKind::Twist => MotionSpec::Twist {
                linear: f.linear.unwrap_or_default(),
                angular: f.angular.unwrap_or_default(),
            },
            MotionKind::Piecewise => MotionSpec::Piecewise {
                segments: strict::required(f.segments, "segments")?,
            },
            MotionKind::Waypoints => MotionSpec::Waypoints {
                waypoints: strict::required(f.waypoints, "waypoints")?,
            },
        })
    }
}

impl<'de> Deserialize<'de> for MotionSpec {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        strict::deserialize_tagged(deserializer)
    }
}

impl MotionSpec {
    fn validate(&self) -> Result<(), ValidationError> {
        match self {
            MotionSpec::Static => Ok(()),
            MotionSpec::Twist { linear, angular } => TwistSpec {
                linear: *linear,
                angular: *angular,
            }
            .validate(),
            MotionSpec::Piecewise { segments } => {
                if segments.is_empty() || segments.len() > MAX_SCRIPT_LEN {
                    return Err(ValidationError::new(
                        "segments",
                        format!("needs 1 to {MAX_SCRIPT_LEN} segments"),
                    ));
                }
                let mut last = f64::NEG_INFINITY;
                for (i, s) in segments.iter().enumerate() {
                    let p = format!("segments[{i}]");
                    range(s.start, 0.0, 1e9, &format!("{p}.start"))?;
                    if i == 0 && s.start != 0.0 {
                        return Err(ValidationError::new(
                            format!("{p}.start"),
                            "the first segment must start at 0",
                        ));
                    }
                    if s.start <= last {
                        return Err(ValidationError::new(
                            format!("{p}.start"),
                            "start times must increase strictly",
                        ));
                    }
                    last = s.start;
                    TwistSpec {
                        linear: s.linear,
                        angular: s.angular,
                    }
                    .validate()
                    .map_err(|e| e.under(&p))?;
                }
                Ok(())
            }
            MotionSpec::Waypoints { waypoints } => {
                if waypoints.is_empty() || waypoints.len() > MAX_SCRIPT_LEN {
                    return Err(ValidationError::new(
                        "waypoints",
                        format!("needs 1 to {MAX_SCRIPT_LEN} waypoints"),
                    ));
                }
                let mut last = f64::NEG_INFINITY;
                for (i, w) in waypoints.iter().enumerate() {
                    let p = format!("waypoints[{i}]");
                    range(w.t, 0.0, 1e9, &format!("{p}.t"))?;
                    if w.t <= last {
                        return Err(ValidationError::new(
                            format!("{p}.t"),
                            "times must increase strictly",
                        ));
                    }
                    last = w.t;
                    w.pose
                        .validate()
                        .map_err(|e| e.under(&format!("{p}.pose")))?;
                }
                Ok(())
            }
        }
    }

    fn is_waypoints(&self) -> bool {
        matches!(self, MotionSpec::Waypoints { .. })
    }
}

/// What the end-effector follows: a pose that moves (constant twist, piecewise, or waypoints).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
// The schema says what `body_validate` checks: a pose unless the motion is waypoints.
#[schemars(extend(
    "if" = {"required": ["motion"], "properties": {"motion": {"required": ["type"], "properties": {"type": {"const": "waypoints"}}}}},
    "else" = {"required": ["pose"], "properties": {"pose": {"type": "object"}}}
))]
pub struct TargetSpec {
    /// The pose at t = 0 (required unless `motion` is waypoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<PoseSpec>,
    /// How it moves. Default static.
    #[serde(default)]
    pub motion: MotionSpec,
}

impl TargetSpec {
    /// Checks the pose and motion; paths relative to the target.
    pub fn validate(&self) -> Result<(), ValidationError> {
        body_validate(&self.pose, &self.motion)
    }
}

fn body_validate(pose: &Option<PoseSpec>, motion: &MotionSpec) -> Result<(), ValidationError> {
    match pose {
        Some(p) => p.validate().map_err(|e| e.under("pose"))?,
        None if !motion.is_waypoints() => {
            return Err(ValidationError::new(
                "pose",
                "required unless motion is waypoints",
            ));
        }
        None => {}
    }
    motion.validate().map_err(|e| e.under("motion"))
}

/// A primitive shape in its own frame (axis of symmetry z). Lengths in metres.
// Deserialize: see `impl Tagged` below (a field of another kind is refused, not dropped).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ShapeSpec {
    /// Ball.
    Sphere {
        /// Radius, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        radius: f64,
    },
    /// Ellipsoid.
    Ellipsoid {
        /// Semi-axes along x, y, z, m, each in (0, 1e4].
        #[schemars(inner(range(min = 5e-324, max = crate::geometry::MAX_SIZE)))] // > 0
        semi_axes: [f64; 3],
    },
    /// Cylinder along z.
    Cylinder {
        /// Radius, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        radius: f64,
        /// Half-height, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        half_height: f64,
    },
    /// Box.
    Cuboid {
        /// Half-extents, m, each in (0, 1e4].
        #[schemars(inner(range(min = 5e-324, max = crate::geometry::MAX_SIZE)))] // > 0
        half_extents: [f64; 3],
    },
    /// |x/h₁|^(2m) + |y/h₂|^(2n) + |z/h₃|^(2p) ≤ 1.
    Superquadric {
        /// h₁ h₂ h₃, m, each in (0, 1e4].
        #[schemars(inner(range(min = 5e-324, max = crate::geometry::MAX_SIZE)))] // > 0
        semi_axes: [f64; 3],
        /// (m, n, p), each in [1, MAX_EXPONENT/2].
        #[schemars(inner(range(min = 1.0, max = crate::geometry::MAX_EXPONENT / 2.0)))]
        half_exponents: [f64; 3],
    },
    /// The paper's cone [10]: r(z) = z + d, |z| ≤ c.
    ConePaper {
        /// Radius at z = 0, m (d + c > 0: a positive radius somewhere).
        d: f64,
        /// Half-height, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        c: f64,
    },
    /// r(z) = r_mid + slope·z, |z| ≤ half_height.
    TruncatedCone {
        /// Radius at z = 0, m.
        r_mid: f64,
        /// dr/dz (negative narrows toward +z).
        slope: f64,
        /// Half-height, m, in (0, 1e4].
        #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = crate::geometry::MAX_SIZE))]
        half_height: f64,
    },
}

/// The `type` of a [`ShapeSpec`].
#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeKind {
    /// [`ShapeSpec::Sphere`].
    Sphere,
    /// [`ShapeSpec::Ellipsoid`].
    Ellipsoid,
    /// [`ShapeSpec::Cylinder`].
    Cylinder,
    /// [`ShapeSpec::Cuboid`].
    Cuboid,
    /// [`ShapeSpec::Superquadric`].
    Superquadric,
    /// [`ShapeSpec::ConePaper`].
    ConePaper,
    /// [`ShapeSpec::TruncatedCone`].
    TruncatedCone,
}

/// Every field of every [`ShapeSpec`], as read (numbers in `FIELDS` order: radius, half_height,
/// d, c, r_mid, slope; triples: semi_axes, half_extents, half_exponents).
#[derive(Debug, Default)]
pub struct ShapeFields {
    numbers: [Option<f64>; 6],
    triples: [Option<[f64; 3]>; 3],
}

impl strict::Tagged for ShapeSpec {
    type Kind = ShapeKind;
    type Fields = ShapeFields;
    const FIELDS: &'static [&'static str] = &[
        "radius",
        "half_height",
        "d",
        "c",
        "r_mid",
        "slope",
        "semi_axes",
        "half_extents",
        "half_exponents",
    ];
    const EXPECTING: &'static str = "a shape";

    fn kind_name(kind: ShapeKind) -> &'static str {
        match kind {
            ShapeKind::Sphere => "sphere",
            ShapeKind::Ellipsoid => "ellipsoid",
            ShapeKind::Cylinder => "cylinder",
            ShapeKind::Cuboid => "cuboid",
            ShapeKind::Superquadric => "superquadric",
            ShapeKind::ConePaper => "cone_paper",
            ShapeKind::TruncatedCone => "truncated_cone",
        }
    }

    fn takes(kind: ShapeKind) -> &'static [&'static str] {
        match kind {
            ShapeKind::Sphere => &["radius"],
            ShapeKind::Ellipsoid => &["semi_axes"],
            ShapeKind::Cylinder => &["radius", "half_height"],
            ShapeKind::Cuboid => &["half_extents"],
            ShapeKind::Superquadric => &["semi_axes", "half_exponents"],
            ShapeKind::ConePaper => &["d", "c"],
            ShapeKind::TruncatedCone => &["r_mid", "slope", "half_height"],
        }
    }

    fn read<'de, A: serde::de::MapAccess<'de>>(
        f: &mut ShapeFields,
        i: usize,
        map: &mut A,
    ) -> Result<(), A::Error> {
        if i < 6 {
            f.numbers[i] = Some(map.next_value()?);
        } else {
            f.triples[i - 6] = Some(map.next_value()?);
        }
        Ok(())
    }

    fn build<E: serde::de::Error>(kind: ShapeKind, f: ShapeFields) -> Result<Self, E> {
        let [radius, half_height, d, c, r_mid, slope] = f.numbers;
        let [semi_axes, half_extents, half_exponents] = f.triples;
        use strict::required as req;
        Ok(match kind {
            ShapeKind::Sphere => ShapeSpec::Sphere {
                radius: req(radius, "radius")?,
            },
            ShapeKind::Ellipsoid => ShapeSpec::Ellipsoid {
                semi_axes: req(semi_axes, "semi_axes")?,
            },
            ShapeKind::Cylinder => ShapeSpec::Cylinder {
                radius: req(radius, "radius")?,
                half_height: req(half_height, "half_height")?,
            },
            ShapeKind::Cuboid => ShapeSpec::Cuboid {
                half_extents: req(half_extents, "half_extents")?,
            },
            ShapeKind::Superquadric => ShapeSpec::Superquadric {
                semi_axes: req(semi_axes, "semi_axes")?,
                half_exponents: req(half_exponents, "half_exponents")?,
            },
            ShapeKind::ConePaper => ShapeSpec::ConePaper {
                d: req(d, "d")?,
                c: req(c, "c")?,
            },
            ShapeKind::TruncatedCone => ShapeSpec::TruncatedCone {
                r_mid: req(r_mid, "r_mid")?,
                slope: req(slope, "slope")?,
                half_height: req(half_height, "half_height")?,
            },
        })
    }
}

impl<'de> Deserialize<'de> for ShapeSpec {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        strict::deserialize_tagged(deserializer)
    }
}

impl ShapeSpec {
    /// The geometry form.
    pub fn to_primitive(&self) -> Primitive {
        match *self {
            ShapeSpec::Sphere { radius } => Primitive::Sphere { radius },
            ShapeSpec::Ellipsoid { semi_axes } => Primitive::Ellipsoid { semi_axes },
            ShapeSpec::Cylinder {
                radius,
                half_height,
            } => Primitive::Cylinder {
                radius,
                half_height,
            },
            ShapeSpec::Cuboid { half_extents } => Primitive::Cuboid { half_extents },
            ShapeSpec::Superquadric {
                semi_axes,
                half_exponents,
            } => Primitive::Superquadric {
                semi_axes,
                half_exponents,
            },
            ShapeSpec::ConePaper { d, c } => Primitive::ConePaper { d, c },
            ShapeSpec::TruncatedCone {
                r_mid,
                slope,
                half_height,
            } => Primitive::TruncatedCone {
                r_mid,
                slope,
                half_height,
            },
        }
    }
}

/// One primitive of an obstacle, at a fixed pose in the obstacle's body frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PrimitiveSpec {
    /// The shape.
    pub shape: ShapeSpec,
    /// Pose of the primitive in the body frame. Default identity.
    #[serde(default)]
    pub offset: PoseSpec,
}

/// An obstacle: a rigid body of primitives [11] with its motion, margin and weight.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
// As for `TargetSpec`: a pose unless the motion is waypoints.
#[schemars(extend(
    "if" = {"required": ["motion"], "properties": {"motion": {"required": ["type"], "properties": {"type": {"const": "waypoints"}}}}},
    "else" = {"required": ["pose"], "properties": {"pose": {"type": "object"}}}
))]
pub struct ObstacleSpec {
    /// Unique id, `[A-Za-z0-9_.-]{1,64}` (it names CSV columns).
    #[schemars(regex(pattern = r"^[A-Za-z0-9_.-]{1,64}$"))]
    pub id: String,
    /// 1 to 64 primitives.
    #[schemars(length(min = 1, max = MAX_PRIMITIVES))]
    pub primitives: Vec<PrimitiveSpec>,
    /// Pose of the body frame at t = 0 (required unless `motion` is waypoints).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pose: Option<PoseSpec>,
    /// How it moves. Default static.
    #[serde(default)]
    pub motion: MotionSpec,
    /// Security margin d_s subtracted from S [31], m, in [0, 999]. Default 0.1.
    #[serde(default = "default_margin")]
    #[schemars(range(min = 0.0, max = MAX_MARGIN))]
    pub margin: f64,
    /// Normalising weight w [32], in (0, 1e6]. Default 1.
    #[serde(default = "default_weight")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_WEIGHT))]
    pub weight: f64,
    /// Envelope of this obstacle's superquadrics; default: the planner's.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub envelope: Option<EnvelopeSpec>,
}

fn default_margin() -> f64 {
    0.1
}
fn default_weight() -> f64 {
    1.0
}

impl ObstacleSpec {
    /// Checks everything about one obstacle except the uniqueness of its id; paths relative to it.
    pub fn validate(&self) -> Result<(), ValidationError> {
        validate_id(&self.id).map_err(|e| e.under("id"))?;
        if self.primitives.is_empty() || self.primitives.len() > MAX_PRIMITIVES {
            return Err(ValidationError::new(
                "primitives",
                format!("needs 1 to {MAX_PRIMITIVES} primitives"),
            ));
        }
        for (j, p) in self.primitives.iter().enumerate() {
            let prefix = format!("primitives[{j}]");
            p.shape
                .to_primitive()
                .validate()
                .map_err(|e| ValidationError::from_geometry(&e, &format!("{prefix}.shape")))?;
            p.offset
                .validate()
                .map_err(|e| e.under(&format!("{prefix}.offset")))?;
        }
        range(self.margin, 0.0, MAX_MARGIN, "margin")?;
        positive(self.weight, MAX_WEIGHT, "weight")?;
        body_validate(&self.pose, &self.motion)
    }
}

fn validate_id(id: &str) -> Result<(), ValidationError> {
    let ok = !id.is_empty()
        && id.len() <= MAX_ID_LEN
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(ValidationError::new(
            "",
            format!("must be 1 to {MAX_ID_LEN} characters of [A-Za-z0-9_.-]"),
        ))
    }
}

/// How obstacles are predicted one Δt ahead (DESIGN §2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum PredictionSpec {
    /// R' = exp([ω]×Δt)·R.
    #[default]
    Exact,
    /// Through X-Y-Z Euler angles, ψ' = ψ + N(ψ)⁻¹ω·Δt [26–28] (falls back to exact at β = ±90°).
    Paper,
}

/// Which superquadric stands for a true solid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum EnvelopeSpec {
    /// Scaled to contain the true solid.
    #[default]
    Enclosing,
    /// The paper's exponents as they are.
    Paper,
}

impl EnvelopeSpec {
    /// The geometry form.
    pub fn to_envelope(self) -> Envelope {
        match self {
            EnvelopeSpec::Enclosing => Envelope::Enclosing,
            EnvelopeSpec::Paper => Envelope::Paper,
        }
    }
}

/// The primary task ẋₑ = target twist + K·(pose error), with speed limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackingSpec {
    /// K on the position error, 1/s. Default 0.5.
    #[serde(default = "default_gain")]
    pub position_gain: f64,
    /// K on the rotation error (log map), 1/s. Default 0.5.
    #[serde(default = "default_gain")]
    pub rotation_gain: f64,
    /// Largest |v| of ẋₑ, m/s. Default 1.
    #[serde(default = "default_speed")]
    pub max_linear_speed: f64,
    /// Largest |ω| of ẋₑ, rad/s. Default 1.
    #[serde(default = "default_speed")]
    pub max_angular_speed: f64,
}

fn default_gain() -> f64 {
    0.5
}
fn default_speed() -> f64 {
    1.0
}

impl Default for TrackingSpec {
    fn default() -> Self {
        Self {
            position_gain: default_gain(),
            rotation_gain: default_gain(),
            max_linear_speed: 1.0,
            max_angular_speed: 1.0,
        }
    }
}

/// Pseudo-inverse near singularities.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SingularitySpec {
    /// Below this σ_min of J damped least squares takes over, m. Default 0.02; 0 = exact everywhere.
    #[serde(default = "default_sigma")]
    pub sigma_threshold: f64,
    /// Damping μ reached at σ_min = 0. Default 0.05.
    #[serde(default = "default_damping")]
    pub max_damping: f64,
}

fn default_sigma() -> f64 {
    0.02
}
fn default_damping() -> f64 {
    0.05
}

impl Default for SingularitySpec {
    fn default() -> Self {
        Self {
            sigma_threshold: 0.02,
            max_damping: 0.05,
        }
    }
}

/// Which objective drives the null space (`planner::Objective`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObjectiveSpec {
    /// Σ k(d̂)·∇d̂ over every pair inside λ: every threat acts.
    #[default]
    Barrier,
    /// The paper's H = d̂_min: only the closest pair acts.
    Paper,
}

/// Where along the links the pseudo-distance is measured (`planner::Coverage`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum CoverageSpec {
    /// Key points plus the minimum along every link segment.
    #[default]
    Continuous,
    /// Key points only (the paper's).
    Samples,
}

/// How the clearance is kept beyond the paper's null-space term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SafetyMode {
    /// Velocity dampers on the clearance predicted `horizon` ahead, held by the null space first
    /// and by the task only where the null space cannot (`planner::guard`); the alarm as soon as
    /// a contact is unavoidable.
    #[default]
    Predictive,
    /// The earlier default: the task slowed and halted by the closing speed (`planner::safety`).
    Supervisor,
}

/// Beyond the paper: the predictive guard or the supervisor, and acceleration bounds
/// (`planner::guard`, `planner::safety`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// Whether either acts. Default true (false = the paper's behaviour).
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// `"predictive"` (default) or `"supervisor"`.
    #[serde(default)]
    pub mode: SafetyMode,
    /// Predictive: the horizon T over which the clearance is predicted, s. Default 2.
    #[serde(default = "default_horizon")]
    pub horizon: f64,
    /// Predictive: how far ahead an unavoidable contact is announced, s. Default 10.
    #[serde(default = "default_alarm_horizon")]
    pub alarm_horizon: f64,
    /// Predictive: how far ahead the self-motion is rolled out to take the null space's better
    /// side early (`sim::lookahead`), s; 0 = off. Default 40: the null space at the default rate
    /// limits needs tens of seconds to carry a link out of a trap.
    #[serde(default = "default_lookahead")]
    pub lookahead: f64,
    /// The clearance kept (predictive), or at which the task halts while an obstacle still closes
    /// (supervisor), m. Default 0.05.
    #[serde(default = "default_stop_distance")]
    pub stop_distance: f64,
    /// Slowing starts this far beyond the stop distance, m. Default 0.25.
    #[serde(default = "default_slow_margin")]
    pub slow_margin: f64,
    /// ... and farther by closing speed × this, s. Default 8.
    #[serde(default = "default_slow_time")]
    pub slow_time: f64,
    /// How fast the task scale may rise again, 1/s. Default 0.25.
    #[serde(default = "default_recovery_rate")]
    pub recovery_rate: f64,
    /// Bound on every joint acceleration, rad/s²; null = unbounded. Default 0.5.
    #[serde(default = "default_max_joint_acceleration")]
    pub max_joint_acceleration: Option<f64>,
}

fn default_horizon() -> f64 {
    crate::planner::guard::GuardSettings::DEFAULT.horizon
}
fn default_alarm_horizon() -> f64 {
    crate::planner::guard::GuardSettings::DEFAULT.alarm_horizon
}
fn default_lookahead() -> f64 {
    40.0
}
fn default_stop_distance() -> f64 {
    0.05
}
fn default_slow_margin() -> f64 {
    0.25
}
fn default_slow_time() -> f64 {
    8.0
}
fn default_recovery_rate() -> f64 {
    0.25
}
fn default_max_joint_acceleration() -> Option<f64> {
    Some(0.5)
}

impl Default for SafetySpec {
    fn default() -> Self {
        Self {
            enabled: true,
            mode: SafetyMode::default(),
            horizon: default_horizon(),
            alarm_horizon: default_alarm_horizon(),
            lookahead: default_lookahead(),
            stop_distance: default_stop_distance(),
            slow_margin: default_slow_margin(),
            slow_time: default_slow_time(),
            recovery_rate: default_recovery_rate(),
            max_joint_acceleration: default_max_joint_acceleration(),
        }
    }
}

impl SafetySpec {
    /// The planner's settings.
    pub fn to_settings(&self) -> crate::planner::safety::SafetySettings {
        crate::planner::safety::SafetySettings {
            enabled: self.enabled,
            stop_distance: self.stop_distance,
            slow_margin: self.slow_margin,
            slow_time: self.slow_time,
            recovery_rate: self.recovery_rate,
            max_joint_acceleration: self.max_joint_acceleration,
        }
    }

    /// The predictive guard's settings; `None` unless it acts.
    pub fn guard(&self) -> Option<crate::planner::guard::GuardSettings> {
        (self.enabled && self.mode == SafetyMode::Predictive).then_some(
            crate::planner::guard::GuardSettings {
                horizon: self.horizon,
                margin: self.stop_distance,
                alarm_horizon: self.alarm_horizon,
            },
        )
    }

    /// The self-motion lookahead's settings (its horizon 0 when off).
    pub fn lookahead(&self) -> crate::sim::lookahead::LookaheadSettings {
        crate::sim::lookahead::LookaheadSettings {
            horizon: self.lookahead,
            step: 1.0,
            period: 1.0,
            trigger: 2.0 * self.stop_distance,
            gain: 0.02,
        }
    }

    fn validate(&self) -> Result<(), ValidationError> {
        positive(self.horizon, 1e3, "horizon")?;
        range(self.lookahead, 0.0, 1e3, "lookahead")?;
        positive(self.alarm_horizon, 1e4, "alarm_horizon")?;
        range(self.stop_distance, 0.0, 100.0, "stop_distance")?;
        range(self.slow_margin, 0.0, 100.0, "slow_margin")?;
        range(self.slow_time, 0.0, 1e4, "slow_time")?;
        positive(self.recovery_rate, 1e3, "recovery_rate")?;
        if let Some(a) = self.max_joint_acceleration {
            positive(a, 1e4, "max_joint_acceleration")?;
        }
        Ok(())
    }
}

/// Planner and loop settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    /// Control period Δt, s. Default 0.01.
    #[serde(default = "default_dt")]
    pub dt: f64,
    /// k_m, the largest null-space gain, in [0, 1000]. Default 0.1.
    #[serde(default = "default_k_max")]
    #[schemars(range(min = 0.0, max = MAX_K_MAX))]
    pub k_max: f64,
    /// λ, the pseudo-distance below which avoidance engages, in (0, 1e6]. Default 5.
    #[serde(default = "default_lambda")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_LAMBDA))]
    pub lambda: f64,
    /// Obstacle prediction. Default `"exact"`.
    #[serde(default)]
    pub prediction: PredictionSpec,
    /// Superquadric envelope of the true solids. Default `"enclosing"`.
    #[serde(default)]
    pub envelope: EnvelopeSpec,
    /// Whether the null-space term is applied. Default true (false = the paper's "traditional" planning).
    #[serde(default = "default_true")]
    pub avoidance: bool,
    /// The primary task.
    #[serde(default)]
    pub tracking: TrackingSpec,
    /// Singularity handling.
    #[serde(default)]
    pub singularity: SingularitySpec,
    /// Obstacles whose broad-phase lower bound exceeds this are not measured exactly: the reported
    /// clearance is then that lower bound (≥ this value), m. Default 2.
    #[serde(default = "default_clearance_range")]
    pub clearance_range: f64,
    /// Objective. Default `"barrier"` (the paper's: `"paper"`).
    #[serde(default)]
    pub objective: ObjectiveSpec,
    /// Link coverage. Default `"continuous"` (the paper's: `"samples"`).
    #[serde(default)]
    pub coverage: CoverageSpec,
    /// Task relaxation, halting, acceleration bounds.
    #[serde(default)]
    pub safety: SafetySpec,
}

fn default_dt() -> f64 {
    0.01
}
fn default_k_max() -> f64 {
    0.1
}
fn default_lambda() -> f64 {
    5.0
}
fn default_true() -> bool {
    true
}
fn default_clearance_range() -> f64 {
    2.0
}

impl Default for PlannerSpec {
    fn default() -> Self {
        Self {
            dt: default_dt(),
            k_max: default_k_max(),
            lambda: default_lambda(),
            prediction: PredictionSpec::Exact,
            envelope: EnvelopeSpec::Enclosing,
            avoidance: true,
            tracking: TrackingSpec::default(),
            singularity: SingularitySpec::default(),
            clearance_range: default_clearance_range(),
            objective: ObjectiveSpec::default(),
            coverage: CoverageSpec::default(),
            safety: SafetySpec::default(),
        }
    }
}

impl PlannerSpec {
    /// Checks every setting; paths relative to `planner`.
    pub fn validate(&self) -> Result<(), ValidationError> {
        range(self.dt, DT_RANGE_S.0, DT_RANGE_S.1, "dt")?;
        range(self.k_max, 0.0, MAX_K_MAX, "k_max")?;
        positive(self.lambda, MAX_LAMBDA, "lambda")?;
        let t = &self.tracking;
        for (v, f) in [
            (t.position_gain, "position_gain"),
            (t.rotation_gain, "rotation_gain"),
        ] {
            range(v, 0.0, 1e3, &format!("tracking.{f}"))?;
            if v * self.dt > 1.0 {
                return Err(ValidationError::new(
                    format!("tracking.{f}"),
                    format!(
                        "gain × dt must be <= 1 for a stable explicit-Euler loop (dt = {} s)",
                        self.dt
                    ),
                ));
            }
        }
        positive(t.max_linear_speed, MAX_SPEED, "tracking.max_linear_speed")?;
        positive(t.max_angular_speed, MAX_SPEED, "tracking.max_angular_speed")?;
        range(
            self.singularity.sigma_threshold,
            0.0,
            10.0,
            "singularity.sigma_threshold",
        )?;
        range(
            self.singularity.max_damping,
            0.0,
            10.0,
            "singularity.max_damping",
        )?;
        range(self.clearance_range, 0.0, 1e4, "clearance_range")?;
        self.safety.validate().map_err(|e| e.under("safety"))?;
        Ok(())
    }
}

impl Scenario {
    /// Checks every value; the error names the JSON path of the first offending one.
    pub fn validate(&self) -> Result<(), ValidationError> {
        if self.name.len() > 200 {
            return Err(ValidationError::new("name", "must be at most 200 bytes"));
        }
        self.arm.validate().map_err(|e| e.under("arm"))?;
        self.base.validate().map_err(|e| e.under("base"))?;
        for (i, q) in self.initial_joints.iter().enumerate() {
            bounded(*q, MAX_JOINT_ANGLE, &format!("initial_joints[{i}]"))?;
        }
        self.target.validate().map_err(|e| e.under("target"))?;
        if self.obstacles.len() > MAX_OBSTACLES {
            return Err(ValidationError::new(
                "obstacles",
                format!("at most {MAX_OBSTACLES} obstacles"),
            ));
        }
        let mut ids = HashSet::new();
        for (i, o) in self.obstacles.iter().enumerate() {
            let p = format!("obstacles[{i}]");
            o.validate().map_err(|e| e.under(&p))?;
            if !ids.insert(o.id.as_str()) {
                return Err(ValidationError::new(
                    format!("{p}.id"),
                    format!("duplicate id {:?}", o.id),
                ));
            }
        }
        self.planner.validate().map_err(|e| e.under("planner"))?;
        positive(self.duration, MAX_DURATION, "duration")?;
        let steps = (self.duration / self.planner.dt).ceil();
        if steps > MAX_STEPS {
            return Err(ValidationError::new(
                "duration",
                format!("duration / planner.dt = {steps} steps, at most {MAX_STEPS} allowed"),
            ));
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Number checks

fn finite(v: f64, path: &str) -> Result<(), ValidationError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ValidationError::new(path, "must be a finite number"))
    }
}

fn bounded(v: f64, max_abs: f64, path: &str) -> Result<(), ValidationError> {
    finite(v, path)?;
    if v.abs() > max_abs {
        return Err(ValidationError::new(
            path,
            format!("must be within ±{max_abs}, got {v}"),
        ));
    }
    Ok(())
}

fn range(v: f64, lo: f64, hi: f64, path: &str) -> Result<(), ValidationError> {
    finite(v, path)?;
    if !(lo..=hi).contains(&v) {
        return Err(ValidationError::new(
            path,
            format!("must be in [{lo}, {hi}], got {v}"),
        ));
    }
    Ok(())
}

fn positive(v: f64, hi: f64, path: &str) -> Result<(), ValidationError> {
    finite(v, path)?;
    if !(v > 0.0 && v <= hi) {
        return Err(ValidationError::new(
            path,
            format!("must be > 0 and <= {hi}, got {v}"),
        ));
    }
    Ok(())
}

fn angles(a: &[f64; 3], path: &str) -> Result<(), ValidationError> {
    for (i, x) in a.iter().enumerate() {
        bounded(*x, 100.0, &format!("{path}[{i}]"))?;
    }
    Ok(())
}
