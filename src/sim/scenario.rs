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

use super::joints::with_joints;
use super::strict::{self, Strict};
use crate::frames::{self, Pose, Twist};
use crate::geometry::{GeometryError, MAX_SIZE, Primitive};
use crate::kinematics::free_floating::{FreeFloatingError, FreeFloatingModel, RigidBodyInertia};
use crate::kinematics::{
    Anchor, Arm, DhRow, KeyPointSampling, MAX_SAMPLES_PER_SEGMENT, dh_anchors, paper_anchors,
};
use crate::planner::JointLimits;

/// Most obstacles in one scenario.
pub const MAX_OBSTACLES: usize = 1000;
/// Most primitives in one obstacle.
pub const MAX_PRIMITIVES: usize = 64;
/// Most control periods in one run (duration / dt).
pub const MAX_STEPS: f64 = 1e6;
/// Largest obstacle margin d_s, m: the geometry's.
pub use crate::geometry::MAX_MARGIN;
/// Largest obstacle weight w.
pub const MAX_WEIGHT: f64 = 1e6;
/// Longest scenario, s.
pub const MAX_DURATION: f64 = 1e9;
/// The largest |Euler angle| accepted, rad.
pub const MAX_EULER_ANGLE: f64 = 100.0;
/// The largest link capsule radius, m.
pub const MAX_LINK_RADIUS: f64 = 10.0;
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
/// Longest scenario name, in characters (Unicode scalar values, as JSON Schema's `maxLength`
/// counts them).
pub const MAX_NAME_CHARS: u32 = 200;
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
    let scenario = deserialize_scenario(text)?;
    scenario.validate()?;
    Ok(scenario)
}

/// Parse a scenario file and validate it, reading a URDF `arm.urdf.file` (relative to the
/// scenario's folder) into `arm.urdf.inline`; the URDF's `<mesh>` files are read from its folder.
pub fn parse_scenario_file(
    path: &std::path::Path,
    text: &str,
) -> Result<Scenario, ValidationError> {
    let mut scenario = deserialize_scenario(text)?;
    if let Some(urdf) = &mut scenario.arm.urdf
        && let Some(file) = urdf.file.take()
    {
        let full = path
            .parent()
            .unwrap_or(std::path::Path::new(""))
            .join(&file);
        let text = std::fs::read_to_string(&full).map_err(|e| {
            ValidationError::new(
                "arm.urdf.file",
                format!("cannot read {}: {e}", full.display()),
            )
        })?;
        // Nothing has read the URDF yet (its parse is cached): both are set before it is.
        urdf.inline = Some(text);
        urdf.mesh_dir = Some(
            full.parent()
                .unwrap_or(std::path::Path::new(""))
                .to_path_buf(),
        );
    }
    scenario.validate()?;
    Ok(scenario)
}

fn deserialize_scenario(text: &str) -> Result<Scenario, ValidationError> {
    let de = &mut serde_json::Deserializer::from_str(text);
    serde_path_to_error::deserialize(Strict(de)).map_err(|e| {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        ValidationError::new(path, e.into_inner().to_string())
    })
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
    /// A short name (reports, figure titles), at most 200 characters.
    #[schemars(length(max = MAX_NAME_CHARS))]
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
    /// Θ0, rad, one per joint of the arm, each within ±100.
    #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
    #[schemars(inner(range(min = -MAX_JOINT_ANGLE, max = MAX_JOINT_ANGLE)))]
    pub initial_joints: Vec<f64>,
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
    /// X-Y-Z Euler angles (α, β, γ): R = Rx(α)·Ry(β)·Rz(γ); each in [-100, 100] rad.
    EulerXyz(#[schemars(inner(range(min = -MAX_EULER_ANGLE, max = MAX_EULER_ANGLE)))] [f64; 3]),
    /// Z-Y-X Euler angles (z, y, x): R = Rz(z)·Ry(y)·Rx(x); each in [-100, 100] rad.
    EulerZyx(#[schemars(inner(range(min = -MAX_EULER_ANGLE, max = MAX_EULER_ANGLE)))] [f64; 3]),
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
    /// Velocity of the body origin, m/s, each component within ±1e3. Default 0.
    #[serde(default)]
    #[schemars(inner(range(min = -MAX_SPEED, max = MAX_SPEED)))]
    pub linear: [f64; 3],
    /// Angular velocity, rad/s, each component within ±1e3. Default 0.
    #[serde(default)]
    #[schemars(inner(range(min = -MAX_SPEED, max = MAX_SPEED)))]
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
    /// Link length a, m, within ±1e4.
    #[serde(default)]
    #[schemars(range(min = -MAX_SIZE, max = MAX_SIZE))]
    pub a: f64,
    /// Link twist α, rad, within ±100.
    #[serde(default)]
    #[schemars(range(min = -MAX_JOINT_ANGLE, max = MAX_JOINT_ANGLE))]
    pub alpha: f64,
    /// Link offset d, m, within ±1e4.
    #[serde(default)]
    #[schemars(range(min = -MAX_SIZE, max = MAX_SIZE))]
    pub d: f64,
    /// Joint angle offset, rad, within ±100.
    #[serde(default)]
    #[schemars(range(min = -MAX_JOINT_ANGLE, max = MAX_JOINT_ANGLE))]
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

mod arm;
pub use arm::*;

/// One time-stamped segment of a piecewise-constant twist.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TwistSegment {
    /// Start time, s, in [0, 1e9] (the first segment starts at 0; strictly increasing).
    #[schemars(range(min = 0.0, max = MAX_DURATION))]
    pub start: f64,
    /// Velocity of the body origin from `start` on, m/s, each component within ±1e3.
    #[serde(default)]
    #[schemars(inner(range(min = -MAX_SPEED, max = MAX_SPEED)))]
    pub linear: [f64; 3],
    /// Angular velocity from `start` on, rad/s, each component within ±1e3.
    #[serde(default)]
    #[schemars(inner(range(min = -MAX_SPEED, max = MAX_SPEED)))]
    pub angular: [f64; 3],
}

/// A time-stamped pose.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Waypoint {
    /// Time, s, in [0, 1e9] (strictly increasing).
    #[schemars(range(min = 0.0, max = MAX_DURATION))]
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
        /// m/s, base frame, each component within ±1e3.
        #[serde(default)]
        #[schemars(inner(range(min = -MAX_SPEED, max = MAX_SPEED)))]
        linear: [f64; 3],
        /// rad/s, base frame, each component within ±1e3.
        #[serde(default)]
        #[schemars(inner(range(min = -MAX_SPEED, max = MAX_SPEED)))]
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
                    range(s.start, 0.0, MAX_DURATION, &format!("{p}.start"))?;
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
                    range(w.t, 0.0, MAX_DURATION, &format!("{p}.t"))?;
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

mod shape;
pub use shape::*;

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
    pub envelope: Option<Envelope>,
}

fn default_margin() -> f64 {
    0.1
}
fn default_weight() -> f64 {
    1.0
}

impl ObstacleSpec {
    /// Its primitives in the core's form, each with its offset in the body frame.
    pub fn placed_primitives(&self) -> Vec<(Primitive, Pose)> {
        self.primitives
            .iter()
            .map(|p| (p.shape.to_primitive(), p.offset.to_pose()))
            .collect()
    }

    /// The envelope in force: its own, else `default` (the planner's).
    pub fn envelope_or(&self, default: Envelope) -> Envelope {
        self.envelope.unwrap_or(default)
    }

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

mod planner;
pub use planner::*;

impl Scenario {
    /// Checks every value; the error names the JSON path of the first offending one.
    pub fn validate(&self) -> Result<(), ValidationError> {
        if self.name.chars().count() > MAX_NAME_CHARS as usize {
            return Err(ValidationError::new(
                "name",
                format!("must be at most {MAX_NAME_CHARS} characters"),
            ));
        }
        self.arm.validate().map_err(|e| e.under("arm"))?;
        if self.arm.urdf.is_some() && self.base.mode == BaseMode::FreeFloating {
            return Err(ValidationError::new(
                "base.mode",
                "a free-floating base needs a DH arm (a URDF's inertials are not read yet)",
            ));
        }
        self.base
            .validate(self.arm.joint_count())
            .map_err(|e| e.under("base"))?;
        joint_count(
            self.initial_joints.len(),
            self.arm.joint_count(),
            "initial_joints",
        )?;
        for (i, q) in self.initial_joints.iter().enumerate() {
            bounded(*q, MAX_JOINT_ANGLE, &format!("initial_joints[{i}]"))?;
        }
        self.arm
            .check_within_limits(&self.initial_joints)
            .map_err(|e| e.under("initial_joints"))?;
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

/// A list of one value per joint must have as many as the arm has joints.
pub fn joint_count(given: usize, joints: usize, path: &str) -> Result<(), ValidationError> {
    if given == joints {
        Ok(())
    } else {
        Err(ValidationError::new(
            path,
            format!("needs one value per joint of the arm ({joints}), got {given}"),
        ))
    }
}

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
        bounded(*x, MAX_EULER_ANGLE, &format!("{path}[{i}]"))?;
    }
    Ok(())
}
