//! An arm read from URDF: the serial chain from a named base link to a named tip link, each
//! joint's limits, and one collision capsule per collision element of the chain's links.
//!
//! The chain becomes the core's general form ([`Arm::from_links`]): frame 0 is the first moving
//! joint's frame (its z along the joint's axis), frame i that of joint i + 1, frame n the tip link.
//! Fixed joints fold into the links around them; revolute and continuous joints move; any other
//! joint type on the path is refused by name. A collision element becomes a capsule (a segment
//! and a radius) in the frame of its link:
//!
//! | geometry | capsule | approximation |
//! |---|---|---|
//! | `capsule` | its own axis and radius | exact |
//! | `sphere` | a segment of zero length at the centre | exact |
//! | `cylinder` | its axis, length l, its radius | adds a half-ball of radius r beyond each end face |
//! | `box` | its longest edge a; radius the half-diagonal of the other two | covers the box; at most √2·r beyond the faces |
//! | `mesh` (STL, `scale`) | fitted to the vertices: principal axis, radius the farthest vertex from it, ends moved in while every vertex stays inside (`mesh.rs`) | covers the mesh's hull; no point more than 2·r from it |
//!
//! A mesh `filename` is a path relative to the URDF file's folder ([`UrdfSpec::mesh_dir`], set
//! by `nullspace simulate` when it reads `file`) or `file:///…`; `package://` is refused (no ROS
//! package path), and so is any mesh of an inline URDF (the server reads no files).
//!
//! The capsules of the links along the chain, base to tip (a link's fixed children after it),
//! form the arm's chain of anchors: consecutive capsules are joined by a bare segment (radius 0)
//! unless they meet at a point that stays common for every Θ (on every joint axis between them),
//! where they share the anchor.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use nalgebra::{Matrix3, Rotation3, Vector3};
use urdf_rs::{Geometry, JointType, Robot};

use super::mesh;
use super::*;
use crate::kinematics::Rigid;

/// Largest URDF document accepted, bytes.
pub const MAX_URDF_BYTES: usize = 1 << 20;

/// An arm given as URDF.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct UrdfSpec {
    /// The URDF document (XML text, at most 1 MiB).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub inline: Option<String>,
    /// `nullspace simulate` only: the URDF file, relative to the scenario file; read into
    /// `inline` when the scenario is loaded (the server reads no files).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<String>,
    /// The link the chain starts from (fixed in the arm's base frame).
    pub base_link: String,
    /// The link whose frame is the tool (the task's end-effector).
    pub tip_link: String,
    /// The folder of the URDF file, where its `<mesh>` files are found: set by `nullspace
    /// simulate` when it reads `file` (never from JSON: an inline URDF has no meshes).
    #[serde(skip)]
    #[schemars(skip)]
    pub mesh_dir: Option<PathBuf>,
}

/// A URDF chain in the core's terms.
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfArm {
    /// The moving joints' names, base to tip.
    pub joint_names: Vec<String>,
    /// Frame 0 in the base link's frame.
    pub base: Rigid,
    /// Cᵢ of every moving joint.
    pub links: Vec<Rigid>,
    /// The capsules' end points, base to tip.
    pub anchors: Vec<Anchor>,
    /// The radius of every segment between consecutive anchors, m.
    pub radii: Vec<f64>,
    /// Position limits (lower, upper) per joint, rad; `None` for a continuous joint.
    pub position_limits: Vec<Option<(f64, f64)>>,
    /// Velocity limit per joint, rad/s, when the URDF gives one (> 0).
    pub rate_limits: Vec<Option<f64>>,
}

fn error(field: &str, message: impl Into<String>) -> ValidationError {
    ValidationError::new(field, message)
}

/// R = Rz(yaw)·Ry(pitch)·Rx(roll), URDF's fixed-axis roll-pitch-yaw.
fn pose(origin: &urdf_rs::Pose) -> Rigid {
    let [roll, pitch, yaw] = origin.rpy.0;
    Rigid {
        rotation: frames::rotation_from_euler_zyx(&Vector3::new(yaw, pitch, roll)),
        translation: Vector3::from(origin.xyz.0),
    }
}

/// A rotation taking z to the unit vector `axis`.
fn z_to(axis: &Vector3<f64>) -> Matrix3<f64> {
    Rotation3::rotation_between(&Vector3::z(), axis)
        .unwrap_or_else(|| Rotation3::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI))
        .into_inner()
}

/// A capsule in its link's frame: end points and radius.
struct Capsule {
    name: String,
    frame: usize,
    a: Vector3<f64>,
    b: Vector3<f64>,
    radius: f64,
}

fn capsule(
    geometry: &Geometry,
    field: &str,
    mesh_dir: Option<&Path>,
) -> Result<(Vector3<f64>, Vector3<f64>, f64), ValidationError> {
    let positive = |v: f64, what: &str| {
        if (0.0..=MAX_SIZE).contains(&v) {
            Ok(v)
        } else {
            Err(error(
                "",
                format!("{field}: {what} must be in [0, {MAX_SIZE}] m, got {v}"),
            ))
        }
    };
    let along_z = |half: f64| (Vector3::new(0.0, 0.0, -half), Vector3::new(0.0, 0.0, half));
    Ok(match geometry {
        Geometry::Capsule { radius, length } | Geometry::Cylinder { radius, length } => {
            let (a, b) = along_z(positive(*length, "length")? / 2.0);
            (a, b, positive(*radius, "radius")?)
        }
        Geometry::Sphere { radius } => (
            Vector3::zeros(),
            Vector3::zeros(),
            positive(*radius, "radius")?,
        ),
        Geometry::Box { size } => {
            let s = size.0;
            for v in s {
                positive(v, "size")?;
            }
            let long = (0..3).max_by(|&i, &j| s[i].total_cmp(&s[j])).unwrap_or(2);
            let mut b = Vector3::zeros();
            b[long] = s[long] / 2.0;
            let others: f64 = (0..3)
                .filter(|&i| i != long)
                .map(|i| (s[i] / 2.0).powi(2))
                .sum();
            (-b, b, others.sqrt())
        }
        Geometry::Mesh { filename, scale } => {
            let fitted = mesh::resolve_mesh_path(filename, mesh_dir)
                .and_then(|path| {
                    let scale = scale.as_ref().map_or([1.0; 3], |s| s.0);
                    if !scale.iter().all(|s| s.is_finite()) {
                        return Err(format!("mesh {filename:?}: the scale must be finite"));
                    }
                    mesh::read_mesh_vertices(&path, scale)
                        .map_err(|e| format!("mesh {filename:?}: {e}"))
                })
                .map(|vertices| mesh::fit_capsule_points(&vertices))
                .map_err(|e| error("", format!("{field}: {e}")))?
                .ok_or_else(|| error("", format!("{field}: mesh {filename:?} has no vertices")))?;
            let what = format!("mesh {filename:?}: the fitted capsule's");
            positive(fitted.radius, &format!("{what} radius"))?;
            positive((fitted.b - fitted.a).norm(), &format!("{what} length"))?;
            positive(
                fitted.a.norm().max(fitted.b.norm()),
                &format!("{what} distance from the link's origin"),
            )?;
            (fitted.a, fitted.b, fitted.radius)
        }
    })
}

impl UrdfSpec {
    /// The chain, its limits and capsules (module doc); errors name the URDF element.
    pub fn parse(&self) -> Result<UrdfArm, ValidationError> {
        let text = match (&self.inline, &self.file) {
            (Some(text), _) => text,
            (None, Some(_)) => {
                return Err(error(
                    "file",
                    "the file is read by `nullspace simulate` only; give the URDF as `inline`",
                ));
            }
            (None, None) => return Err(error("inline", "give the URDF document")),
        };
        if text.len() > MAX_URDF_BYTES {
            return Err(error("inline", format!("at most {MAX_URDF_BYTES} bytes")));
        }
        let robot = urdf_rs::read_from_string(text)
            .map_err(|e| error("inline", format!("not a URDF document: {e}")))?;
        self.chain(&robot)
    }

    fn chain(&self, robot: &Robot) -> Result<UrdfArm, ValidationError> {
        let has_link = |name: &str| robot.links.iter().any(|l| l.name == name);
        for (name, field) in [(&self.base_link, "base_link"), (&self.tip_link, "tip_link")] {
            if !has_link(name) {
                return Err(error(field, format!("the URDF has no link named {name:?}")));
            }
        }
        let parent_joint: HashMap<&str, &urdf_rs::Joint> = robot
            .joints
            .iter()
            .map(|j| (j.child.link.as_str(), j))
            .collect();
        // The path tip → base, then reversed.
        let mut path = Vec::new();
        let mut link = self.tip_link.as_str();
        while link != self.base_link {
            let joint = parent_joint.get(link).ok_or_else(|| {
                error(
                    "tip_link",
                    format!(
                        "{:?} is not below base_link {:?}",
                        self.tip_link, self.base_link
                    ),
                )
            })?;
            if path.len() > robot.joints.len() {
                return Err(error("inline", "the joints form a loop"));
            }
            path.push(*joint);
            link = joint.parent.link.as_str();
        }
        path.reverse();

        // Walk base → tip (module doc): `acc` takes the current chain frame (after its joint's
        // Rz(θ)) to the current link; `placed` keeps every link's frame index and `acc`.
        let mut base = None;
        let mut links = Vec::new();
        let mut joint_names = Vec::new();
        let mut position_limits = Vec::new();
        let mut rate_limits = Vec::new();
        let mut acc = Rigid::IDENTITY;
        let mut placed = vec![(self.base_link.as_str(), 0usize, acc)];
        for joint in &path {
            let field = format!("joint {:?}", joint.name);
            let origin = pose(&joint.origin);
            match joint.joint_type {
                JointType::Fixed => acc = acc.then(&origin),
                JointType::Revolute | JointType::Continuous => {
                    if joint.mimic.is_some() {
                        return Err(error(
                            "inline",
                            format!("{field}: mimic joints are not supported"),
                        ));
                    }
                    let axis = Vector3::from(joint.axis.xyz.0);
                    let norm = axis.norm();
                    if !(norm.is_finite() && norm > 1e-12) {
                        return Err(error(
                            "inline",
                            format!("{field}: the axis has no direction"),
                        ));
                    }
                    let q = z_to(&(axis / norm));
                    let pre = acc.then(&origin).then(&Rigid {
                        rotation: q,
                        translation: Vector3::zeros(),
                    });
                    match base {
                        None => base = Some(pre),
                        Some(_) => links.push(pre),
                    }
                    acc = Rigid {
                        rotation: q.transpose(),
                        translation: Vector3::zeros(),
                    };
                    joint_names.push(joint.name.clone());
                    let limit = &joint.limit;
                    position_limits.push(match joint.joint_type {
                        JointType::Revolute => {
                            if limit.lower.is_finite() && limit.upper.is_finite() {
                                if limit.lower >= limit.upper {
                                    return Err(error(
                                        "inline",
                                        format!("{field}: limit lower must be below upper"),
                                    ));
                                }
                                Some((limit.lower, limit.upper))
                            } else {
                                None
                            }
                        }
                        _ => None,
                    });
                    rate_limits.push(
                        (limit.velocity.is_finite() && limit.velocity > 0.0)
                            .then_some(limit.velocity),
                    );
                }
                ref other => {
                    return Err(error(
                        "inline",
                        format!(
                            "{field} is {}; a chain takes revolute, continuous and fixed joints",
                            format!("{other:?}").to_lowercase()
                        ),
                    ));
                }
            }
            placed.push((joint.child.link.as_str(), joint_names.len(), acc));
        }
        links.push(acc);
        let n = joint_names.len();
        if !(MIN_JOINTS..=MAX_JOINTS).contains(&n) {
            return Err(error(
                "inline",
                format!(
                    "the chain from {:?} to {:?} has {n} moving joints; an arm needs {MIN_JOINTS} to {MAX_JOINTS}",
                    self.base_link, self.tip_link
                ),
            ));
        }
        let base = base.unwrap_or(Rigid::IDENTITY);

        // A link's pose in its chain frame f: C_f⁻¹·acc (frame f = turned·C_f; frame 0 = base).
        let frame_of = |f: usize| if f == 0 { base } else { links[f - 1] };
        let on_path: Vec<&str> = placed.iter().map(|p| p.0).collect();
        let mut capsules = Vec::new();
        for &(name, f, acc) in &placed {
            let to_frame = frame_of(f).inverse().then(&acc);
            // The link, then its fixed children off the path (depth first).
            let mut stack = vec![(name, to_frame)];
            while let Some((link_name, pose_in_frame)) = stack.pop() {
                let Some(link) = robot.links.iter().find(|l| l.name == link_name) else {
                    continue;
                };
                for (e, c) in link.collision.iter().enumerate() {
                    let field = format!("link {link_name:?} collision[{e}]");
                    let (a, b, radius) = capsule(&c.geometry, &field, self.mesh_dir.as_deref())
                        .map_err(|e| e.under("inline"))?;
                    let element = pose_in_frame.then(&pose(&c.origin));
                    let label = if link.collision.len() == 1 {
                        link_name.to_string()
                    } else {
                        format!("{link_name}#{e}")
                    };
                    capsules.push(Capsule {
                        name: label,
                        frame: f,
                        a: element.apply(&a),
                        b: element.apply(&b),
                        radius,
                    });
                }
                for j in robot.joints.iter().filter(|j| {
                    j.parent.link == link_name
                        && j.joint_type == JointType::Fixed
                        && !on_path.contains(&j.child.link.as_str())
                }) {
                    stack.push((j.child.link.as_str(), pose_in_frame.then(&pose(&j.origin))));
                }
            }
        }
        if capsules.is_empty() {
            return Err(error(
                "inline",
                format!(
                    "no link from {:?} to {:?} has collision geometry (the capsules kept clear)",
                    self.base_link, self.tip_link
                ),
            ));
        }
        // At Θ = 0 every Rz is the identity: frame k = C₀·C₁···C_k.
        let mut zero = vec![base];
        for link in &links {
            zero.push(zero[zero.len() - 1].then(link));
        }
        let (anchors, radii) = join(&capsules, &zero);
        Ok(UrdfArm {
            joint_names,
            base,
            links,
            anchors,
            radii,
            position_limits,
            rate_limits,
        })
    }
}

/// The anchors and segment radii of consecutive capsules (module doc), each oriented to start
/// nearer the last anchor, at Θ = 0 (`zero`: every frame's pose there).
fn join(capsules: &[Capsule], zero: &[Rigid]) -> (Vec<Anchor>, Vec<f64>) {
    let world = |frame: usize, p: &Vector3<f64>| zero[frame].apply(p);
    // A point of frame f1 stays with one of frame f2 > f1 when it lies on the axes of joints
    // f1 + 1 ..= f2 (z of frames f1 .. f2 − 1 through their origins).
    let common = |f1: usize, f2: usize, p: &Vector3<f64>| {
        (f1..f2).all(|f| {
            let d = p - zero[f].translation;
            d.cross(&zero[f].rotation.column(2)).norm() < 1e-9
        })
    };
    let mut anchors: Vec<Anchor> = Vec::new();
    let mut radii = Vec::new();
    for c in capsules {
        let (mut a, mut b) = (c.a, c.b);
        if let Some(last) = anchors.last() {
            let last_world = world(last.frame, &last.offset);
            if (world(c.frame, &b) - last_world).norm() < (world(c.frame, &a) - last_world).norm() {
                std::mem::swap(&mut a, &mut b);
            }
            let start = world(c.frame, &a);
            if (start - last_world).norm() < 1e-9 && common(last.frame, c.frame, &last_world) {
                // Shared: the segment starts at the last anchor.
            } else {
                radii.push(0.0);
                anchors.push(anchor(&c.name, "a", c.frame, a));
            }
        } else {
            anchors.push(anchor(&c.name, "a", c.frame, a));
        }
        radii.push(c.radius);
        anchors.push(anchor(&c.name, "b", c.frame, b));
    }
    (anchors, radii)
}

fn anchor(link: &str, end: &str, frame: usize, offset: Vector3<f64>) -> Anchor {
    Anchor {
        name: format!("{link}.{end}"),
        frame,
        offset,
    }
}
