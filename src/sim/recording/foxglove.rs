//! The Foxglove message types a recording emits, as JSON (schema encoding `jsonschema`): the
//! subset of `foxglove.FrameTransforms` and `foxglove.SceneUpdate` we write.
//!
//! Field names and meanings are those of the published Foxglove schemas (checked against the
//! `foxglove` crate 0.30.3 and `@foxglove/schemas` 2.1.0): every field those schemas require is
//! written, the primitive lists we never fill (arrows, lines, triangles, texts, models) as empty
//! arrays. The JSON Schema of each channel is derived from these types, so the schema and the
//! messages cannot drift apart.
//!
//! ```text
//! Timestamp {sec, nsec}   Vector3 {x, y, z}   Quaternion {x, y, z, w}   Color {r, g, b, a} ∈ [0, 1]
//! FrameTransform {timestamp, parent_frame_id, child_frame_id, translation, rotation}
//!   the pose of child in parent: p_parent = rotation · p_child + translation
//! SceneEntity {timestamp, frame_id, id, lifetime (0 = until replaced), frame_locked, metadata,
//!              arrows, cubes, spheres, cylinders, lines, triangles, texts, models}
//! sizes are full extents (a sphere's size is its diameter); cylinders stand on z, centred
//! ```

use schemars::JsonSchema;
use serde::Serialize;

/// A time since the recording's epoch (t = 0 of the run).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, JsonSchema)]
pub struct Timestamp {
    /// Whole seconds.
    pub sec: u32,
    /// Nanoseconds, in [0, 999 999 999].
    #[schemars(range(max = 999_999_999))]
    pub nsec: u32,
}

impl Timestamp {
    /// From nanoseconds (seconds saturate at `u32::MAX`).
    pub fn from_ns(ns: u64) -> Self {
        Self {
            sec: u32::try_from(ns / 1_000_000_000).unwrap_or(u32::MAX),
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

/// A length of time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, JsonSchema)]
pub struct Duration {
    /// Whole seconds.
    pub sec: i32,
    /// Nanoseconds, in [0, 999 999 999].
    #[schemars(range(max = 999_999_999))]
    pub nsec: u32,
}

/// A vector or a point, m.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, JsonSchema)]
pub struct Vector3 {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
}

/// A unit quaternion.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct Quaternion {
    /// x.
    pub x: f64,
    /// y.
    pub y: f64,
    /// z.
    pub z: f64,
    /// w.
    pub w: f64,
}

impl Default for Quaternion {
    fn default() -> Self {
        Self {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }
    }
}

/// A pose: position and orientation in the entity's frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, JsonSchema)]
pub struct Pose {
    /// Position, m.
    pub position: Vector3,
    /// Orientation.
    pub orientation: Quaternion,
}

/// A colour, each channel in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, JsonSchema)]
pub struct Color {
    /// Red.
    pub r: f64,
    /// Green.
    pub g: f64,
    /// Blue.
    pub b: f64,
    /// Alpha (1 = opaque).
    pub a: f64,
}

/// The pose of one frame in another.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct FrameTransform {
    /// When.
    pub timestamp: Timestamp,
    /// The frame the pose is given in.
    pub parent_frame_id: String,
    /// The frame whose pose this is.
    pub child_frame_id: String,
    /// The child's origin in the parent frame, m.
    pub translation: Vector3,
    /// The child's orientation in the parent frame.
    pub rotation: Quaternion,
}

/// `foxglove.FrameTransforms`: every transform of one tick.
#[derive(Debug, Clone, PartialEq, Default, Serialize, JsonSchema)]
#[schemars(title = "foxglove.FrameTransforms")]
pub struct FrameTransforms {
    /// The transforms.
    pub transforms: Vec<FrameTransform>,
}

/// A sphere or an ellipsoid.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct SpherePrimitive {
    /// Its centre and orientation.
    pub pose: Pose,
    /// Diameters along its axes, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// A box.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct CubePrimitive {
    /// Its centre and orientation.
    pub pose: Pose,
    /// Edge lengths along its axes, m.
    pub size: Vector3,
    /// Colour.
    pub color: Color,
}

/// A cylinder or a truncated cone along its z axis.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct CylinderPrimitive {
    /// Its centre and orientation (flat faces normal to z).
    pub pose: Pose,
    /// Its bounding box, m.
    pub size: Vector3,
    /// Diameter of the face at −z over the box's, in [0, 1].
    pub bottom_scale: f64,
    /// Diameter of the face at +z over the box's, in [0, 1].
    pub top_scale: f64,
    /// Colour.
    pub color: Color,
}

/// A key and a value.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, JsonSchema)]
pub struct KeyValuePair {
    /// Key.
    pub key: String,
    /// Value.
    pub value: String,
}

/// A kind of primitive a recording never emits: its list is always empty.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
pub enum Unused {}

/// One drawn thing: the arm, the key points, an obstacle.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct SceneEntity {
    /// When.
    pub timestamp: Timestamp,
    /// The frame the primitives' poses are in.
    pub frame_id: String,
    /// Replaces the earlier entity of the same id on the topic.
    pub id: String,
    /// Removed this long after `timestamp`; zero: kept until replaced or deleted.
    pub lifetime: Duration,
    /// Whether it follows `frame_id` when later transforms move that frame.
    pub frame_locked: bool,
    /// Notes on the entity.
    pub metadata: Vec<KeyValuePair>,
    /// Always empty.
    #[schemars(length(max = 0))]
    pub arrows: Vec<Unused>,
    /// Boxes.
    pub cubes: Vec<CubePrimitive>,
    /// Spheres and ellipsoids.
    pub spheres: Vec<SpherePrimitive>,
    /// Cylinders and truncated cones.
    pub cylinders: Vec<CylinderPrimitive>,
    /// Always empty.
    #[schemars(length(max = 0))]
    pub lines: Vec<Unused>,
    /// Always empty.
    #[schemars(length(max = 0))]
    pub triangles: Vec<Unused>,
    /// Always empty.
    #[schemars(length(max = 0))]
    pub texts: Vec<Unused>,
    /// Always empty.
    #[schemars(length(max = 0))]
    pub models: Vec<Unused>,
}

impl SceneEntity {
    /// An entity with no primitives yet, in `frame_id`, kept until replaced.
    pub fn new(timestamp: Timestamp, frame_id: &str, id: &str) -> Self {
        Self {
            timestamp,
            frame_id: frame_id.to_string(),
            id: id.to_string(),
            lifetime: Duration::default(),
            frame_locked: false,
            metadata: Vec::new(),
            arrows: Vec::new(),
            cubes: Vec::new(),
            spheres: Vec::new(),
            cylinders: Vec::new(),
            lines: Vec::new(),
            triangles: Vec::new(),
            texts: Vec::new(),
            models: Vec::new(),
        }
    }
}

/// Removes an earlier entity.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct SceneEntityDeletion {
    /// Entities older than this are removed.
    pub timestamp: Timestamp,
    /// 0 = the entity with `id`, 1 = every entity of the topic.
    #[serde(rename = "type")]
    #[schemars(range(max = 1))]
    pub kind: u8,
    /// The entity's id (for type 0).
    pub id: String,
}

/// `foxglove.SceneUpdate`: entities removed, entities added or replaced.
#[derive(Debug, Clone, PartialEq, Default, Serialize, JsonSchema)]
#[schemars(title = "foxglove.SceneUpdate")]
pub struct SceneUpdate {
    /// Removed.
    pub deletions: Vec<SceneEntityDeletion>,
    /// Added or replaced.
    pub entities: Vec<SceneEntity>,
}
