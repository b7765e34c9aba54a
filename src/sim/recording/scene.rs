//! The recording's 3-D content of one Frame: the transform tree (`/tf`) and the scene (`/scene`).
//!
//! ```text
//! frames   world ─┬─ base            the free-floating base's CoM pose (identity for a fixed base)
//!                 ├─ link/<name>     origin at the segment's first anchor, z along the segment
//!                 ├─ ee, target      the end-effector and target poses
//!                 └─ obstacle/<id>   each obstacle's body frame
//! entities (all in world)
//!   arm            a cylinder per link segment between consecutive link points (O S E1 E2 W T)
//!                  and a sphere at each anchor: capsules of the link radius (≥ 3 cm)
//!   key_points     a sphere per key point, hue 120°·clamp(d̂/λ, 0, 1): red at d̂ ≤ 0, green ≥ λ
//!   obstacle/<id>  its true solids: ball, ellipsoid → sphere; cylinder, (truncated) cone →
//!                  cylinder with face scales; cuboid → cube; superquadric → its bounding box
//! ```
//!
//! Everything is in the Frame's world frame (the base frame of a fixed base, the inertial frame
//! of a free-floating one), from what the Frame carries: `link_points`, `key_points`, `ee`,
//! `target`, `obstacles`, `base`. A key point's d̂ is the Frame's when the Frame names it the
//! closest point of some obstacle (`d_hat_point`); the others are evaluated here with the
//! planner's own S at the obstacle poses of time t: d̂ = min over obstacles of
//! (min over primitives S − d_s) / w [29]–[32] — as the viewer colours them. Positions are
//! rounded to 1 µm, quaternion components to 1e-9 and colour channels to 1e-4: far below what a
//! view shows, and a few digits per number instead of seventeen. The exact values are in the
//! Frame's channels (`/joint_states`, `/d_hat`, …), unrounded.

use nalgebra::{Point3, UnitQuaternion, Vector3 as V3};

use super::foxglove::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, Pose, Quaternion,
    SceneEntity, SceneEntityDeletion, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use crate::frames::Pose as Iso;
use crate::geometry::{ObstacleShape, Solid};
use crate::sim::frame::Frame;
use crate::sim::scenario::{PoseSpec, Scenario};
use crate::sim::states::scenario_solids;

/// The root frame's id.
pub const WORLD: &str = "world";

/// Links thinner than this are drawn at it, m (the viewer's least thickness, 6 cm).
pub const MIN_LINK_VISUAL_RADIUS_M: f64 = 0.03;

/// Diameter of a key point's sphere, m.
pub const KEY_POINT_DIAMETER_M: f64 = 0.08;

/// One colour per obstacle in scenario order (the viewer's palette, `web/colors.js`).
const OBSTACLE_COLORS: [u32; 10] = [
    0x4e9af1, 0xf1a14e, 0x59c27a, 0xc77dde, 0xe8d15a, 0x5ad1d8, 0xe07aa6, 0x9aa6b8, 0xb3e05a,
    0xd98b5f,
];

/// An obstacle as the scene draws it.
#[derive(Debug, Clone)]
struct SceneObstacle {
    id: String,
    color: Color,
    /// Its true solids with their poses in the body frame.
    solids: Vec<(Solid, Iso)>,
    /// Its superquadrics under its envelope, for the key points' d̂ (None if it does not build).
    shape: Option<ObstacleShape>,
}

/// What the scene needs beyond the Frames: link names and radii, key point names, λ, the
/// obstacles' shapes. Obstacles are matched to a Frame's by id; an id the description lacks
/// gets a transform but no solids.
#[derive(Debug, Clone)]
pub struct SceneDescription {
    links: Vec<String>,
    link_radii: Vec<f64>,
    key_points: Vec<String>,
    lambda: f64,
    obstacles: Vec<SceneObstacle>,
}

impl SceneDescription {
    /// From a (validated) scenario and the names of the Frames' key points and link segments
    /// (`Simulation::key_point_names`, `link_names`; a session's `key_points`, `links`).
    pub fn new(scenario: &Scenario, key_points: Vec<String>, links: Vec<String>) -> Self {
        let envelope = scenario.planner.envelope;
        let solids = scenario_solids(scenario);
        let obstacles = scenario
            .obstacles
            .iter()
            .zip(solids)
            .enumerate()
            .map(|(i, (spec, solids))| {
                let prims = spec.placed_primitives();
                let env = spec.envelope_or(envelope);
                SceneObstacle {
                    id: spec.id.clone(),
                    color: hex(OBSTACLE_COLORS[i % OBSTACLE_COLORS.len()], 0.6),
                    solids: solids.solids,
                    shape: ObstacleShape::new(&prims, spec.margin, spec.weight, env).ok(),
                }
            })
            .collect();
        Self {
            links,
            link_radii: scenario.arm.link_radii(),
            key_points,
            lambda: scenario.planner.lambda,
            obstacles,
        }
    }

    /// λ of the scenario.
    pub fn lambda(&self) -> f64 {
        self.lambda
    }

    /// The name of link segment `i` (`link<i>` past the names given).
    fn link_name(&self, i: usize) -> String {
        self.links
            .get(i)
            .cloned()
            .unwrap_or_else(|| format!("link{i}"))
    }

    /// Every transform of `f`.
    pub fn transforms(&self, f: &Frame, ts: Timestamp) -> FrameTransforms {
        let tf = |child: String, translation: Vector3, rotation: Quaternion| FrameTransform {
            timestamp: ts,
            parent_frame_id: WORLD.to_string(),
            child_frame_id: child,
            translation,
            rotation,
        };
        let from_spec = |child: String, p: &PoseSpec| {
            let pose = pose_of(&p.to_pose());
            tf(child, pose.position, pose.orientation)
        };
        let mut out = Vec::with_capacity(3 + f.link_points.len() + f.obstacles.len());
        match &f.base {
            Some(b) => out.push(from_spec("base".into(), &b.pose)),
            None => out.push(tf("base".into(), Vector3::default(), Quaternion::default())),
        }
        for (i, w) in f.link_points.windows(2).enumerate() {
            let pose = segment_pose(&w[0], &w[1]);
            out.push(tf(
                format!("link/{}", self.link_name(i)),
                vec3(&w[0]),
                quat(&pose),
            ));
        }
        out.push(from_spec("ee".into(), &f.ee));
        out.push(from_spec("target".into(), &f.target));
        for (id, p) in f.obstacles.iter() {
            out.push(from_spec(format!("obstacle/{id}"), p));
        }
        FrameTransforms { transforms: out }
    }

    /// The scene of `f`; `previous` are the obstacle ids of the last scene, deleted when gone.
    pub fn scene(&self, f: &Frame, ts: Timestamp, previous: &[String]) -> SceneUpdate {
        let mut entities = vec![self.arm(f, ts), self.key_points(f, ts)];
        for (id, p) in f.obstacles.iter() {
            let mut e = SceneEntity::new(ts, WORLD, &format!("obstacle/{id}"));
            if let Some(o) = self.obstacles.iter().find(|o| o.id == id.as_str()) {
                let contact = f.clearance.get(id.as_str()).is_some_and(|c| *c <= 0.0);
                let color = if contact { hex(0xff2a2a, 0.8) } else { o.color };
                let pose_world_body = p.to_pose();
                for (solid, pose_body_solid) in &o.solids {
                    draw_solid(&mut e, solid, &(pose_world_body * pose_body_solid), color);
                }
            }
            entities.push(e);
        }
        let deletions = previous
            .iter()
            .filter(|id| f.obstacles.get(id).is_none())
            .map(|id| SceneEntityDeletion {
                timestamp: ts,
                kind: 0,
                id: format!("obstacle/{id}"),
            })
            .collect();
        SceneUpdate {
            deletions,
            entities,
        }
    }

    /// The link capsules: a cylinder per segment, a sphere per anchor.
    fn arm(&self, f: &Frame, ts: Timestamp) -> SceneEntity {
        let mut e = SceneEntity::new(ts, WORLD, "arm");
        let radius = |i: usize| {
            self.link_radii
                .get(i)
                .copied()
                .unwrap_or(0.0)
                .max(MIN_LINK_VISUAL_RADIUS_M)
        };
        let color = hex(0xb8c0cc, 1.0);
        for (i, w) in f.link_points.windows(2).enumerate() {
            let (a, b) = (V3::from(w[0]), V3::from(w[1]));
            let r = radius(i);
            let length = (b - a).norm();
            let mid = (a + b) / 2.0;
            e.cylinders.push(CylinderPrimitive {
                pose: Pose {
                    position: vec3(&[mid.x, mid.y, mid.z]),
                    orientation: quat(&segment_pose(&w[0], &w[1])),
                },
                size: Vector3 {
                    x: round_m(2.0 * r),
                    y: round_m(2.0 * r),
                    z: round_m(length),
                },
                bottom_scale: 1.0,
                top_scale: 1.0,
                color,
            });
        }
        let n = f.link_points.len();
        for (i, p) in f.link_points.iter().enumerate() {
            // As thick as the thicker adjacent link.
            let before = if i > 0 { radius(i - 1) } else { 0.0 };
            let after = if i + 1 < n { radius(i) } else { 0.0 };
            let d = round_m(2.0 * before.max(after).max(MIN_LINK_VISUAL_RADIUS_M));
            e.spheres.push(SpherePrimitive {
                pose: Pose {
                    position: vec3(p),
                    orientation: Quaternion::default(),
                },
                size: Vector3 { x: d, y: d, z: d },
                color,
            });
        }
        e
    }

    /// The key points coloured by d̂ (see the module docs).
    fn key_points(&self, f: &Frame, ts: Timestamp) -> SceneEntity {
        let mut e = SceneEntity::new(ts, WORLD, "key_points");
        let poses: Vec<(Option<&ObstacleShape>, Iso)> = f
            .obstacles
            .iter()
            .map(|(id, p)| {
                let shape = self
                    .obstacles
                    .iter()
                    .find(|o| o.id == id.as_str())
                    .and_then(|o| o.shape.as_ref());
                (shape, p.to_pose())
            })
            .collect();
        for (i, p) in f.key_points.iter().enumerate() {
            let name = self.key_points.get(i).map(String::as_str);
            let named = f
                .d_hat_point
                .iter()
                .filter(|(_, label)| Some(label.as_str()) == name)
                .filter_map(|(id, _)| f.d_hat.get(id.as_str()).copied())
                .reduce(f64::min);
            let d_hat = named.or_else(|| {
                poses
                    .iter()
                    .filter_map(|(shape, pose)| {
                        let shape = (*shape)?;
                        let p_body = pose.inverse_transform_point(&Point3::from(*p));
                        Some(shape.pseudo_distance(shape.value(&p_body.coords).0).1)
                    })
                    .reduce(f64::min)
                    .or(f.d_min)
            });
            let d = KEY_POINT_DIAMETER_M;
            e.spheres.push(SpherePrimitive {
                pose: Pose {
                    position: vec3(p),
                    orientation: Quaternion::default(),
                },
                size: Vector3 { x: d, y: d, z: d },
                color: pseudo_distance_color(d_hat, self.lambda),
            });
        }
        e
    }
}

/// Adds the primitive that draws `solid` at `pose` (world frame).
fn draw_solid(e: &mut SceneEntity, solid: &Solid, pose: &Iso, color: Color) {
    let pose = pose_of(pose);
    let size = |x: f64, y: f64, z: f64| Vector3 {
        x: round_m(x),
        y: round_m(y),
        z: round_m(z),
    };
    match *solid {
        Solid::Ball { radius } => e.spheres.push(SpherePrimitive {
            pose,
            size: size(2.0 * radius, 2.0 * radius, 2.0 * radius),
            color,
        }),
        Solid::Ellipsoid { semi_axes: h } => e.spheres.push(SpherePrimitive {
            pose,
            size: size(2.0 * h.x, 2.0 * h.y, 2.0 * h.z),
            color,
        }),
        Solid::Cylinder {
            radius,
            half_height,
        } => e.cylinders.push(CylinderPrimitive {
            pose,
            size: size(2.0 * radius, 2.0 * radius, 2.0 * half_height),
            bottom_scale: 1.0,
            top_scale: 1.0,
            color,
        }),
        Solid::TruncatedCone {
            r_bottom,
            r_top,
            half_height,
        } => {
            let r = r_bottom.max(r_top).max(f64::MIN_POSITIVE);
            e.cylinders.push(CylinderPrimitive {
                pose,
                size: size(2.0 * r, 2.0 * r, 2.0 * half_height),
                bottom_scale: r_bottom / r,
                top_scale: r_top / r,
                color,
            });
        }
        Solid::Cuboid { half_extents: h } | Solid::Superquadric { semi_axes: h, .. } => {
            e.cubes.push(CubePrimitive {
                pose,
                size: size(2.0 * h.x, 2.0 * h.y, 2.0 * h.z),
                color,
            })
        }
    }
}

/// The rotation taking z onto the segment a → b (identity for a zero-length segment).
fn segment_pose(a: &[f64; 3], b: &[f64; 3]) -> UnitQuaternion<f64> {
    let d = V3::from(*b) - V3::from(*a);
    if d.norm() <= 1e-12 {
        return UnitQuaternion::identity();
    }
    UnitQuaternion::rotation_between(&V3::z(), &d).unwrap_or_else(|| {
        // Antiparallel to z: half a turn about x.
        UnitQuaternion::from_axis_angle(&V3::x_axis(), std::f64::consts::PI)
    })
}

/// Rounds to 1 µm.
fn round_m(x: f64) -> f64 {
    let r = (x * 1e6).round() / 1e6;
    // `0 + r`: a rounded −0.0 reads as 0.
    0.0 + r
}

fn vec3(p: &[f64; 3]) -> Vector3 {
    Vector3 {
        x: round_m(p[0]),
        y: round_m(p[1]),
        z: round_m(p[2]),
    }
}

fn quat(q: &UnitQuaternion<f64>) -> Quaternion {
    let r = |x: f64| 0.0 + (x * 1e9).round() / 1e9;
    let c = q.coords;
    Quaternion {
        x: r(c.x),
        y: r(c.y),
        z: r(c.z),
        w: r(c.w),
    }
}

fn pose_of(p: &Iso) -> Pose {
    let t = p.translation.vector;
    Pose {
        position: vec3(&[t.x, t.y, t.z]),
        orientation: quat(&p.rotation),
    }
}

/// A colour channel rounded to 1e-4 (finer than 8 bits; four digits instead of seventeen).
fn channel(x: f64) -> f64 {
    (x.clamp(0.0, 1.0) * 1e4).round() / 1e4
}

/// `0xRRGGBB` with an alpha.
fn hex(rgb: u32, a: f64) -> Color {
    let c = |shift: u32| channel(f64::from((rgb >> shift) & 0xff) / 255.0);
    Color {
        r: c(16),
        g: c(8),
        b: c(0),
        a,
    }
}

/// The viewer's ramp: hue 120°·clamp(d̂/λ, 0, 1), saturation 0.9, lightness 0.55; green when
/// d̂ is unknown.
pub fn pseudo_distance_color(d_hat: Option<f64>, lambda: f64) -> Color {
    let t = match d_hat {
        Some(d) if d.is_finite() => (d / lambda.max(1e-9)).clamp(0.0, 1.0),
        _ => 1.0,
    };
    let (r, g, b) = hsl_to_rgb(120.0 * t, 0.9, 0.55);
    Color {
        r: channel(r),
        g: channel(g),
        b: channel(b),
        a: 1.0,
    }
}

/// HSL (hue in degrees) to RGB in [0, 1].
fn hsl_to_rgb(h: f64, s: f64, l: f64) -> (f64, f64, f64) {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = (h.rem_euclid(360.0)) / 60.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    (r + m, g + m, b + m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ramp_is_red_at_contact_and_green_beyond_lambda() {
        let red = pseudo_distance_color(Some(-1.0), 5.0);
        let green = pseudo_distance_color(Some(9.0), 5.0);
        assert!(red.r > 0.9 && red.g < 0.15 && red.b < 0.15, "{red:?}");
        assert!(
            green.g > 0.9 && green.r < 0.15 && green.b < 0.15,
            "{green:?}"
        );
        let mid = pseudo_distance_color(Some(2.5), 5.0); // hue 60°: yellow
        assert!((mid.r - mid.g).abs() < 1e-4 && mid.b < 0.15, "{mid:?}");
    }

    #[test]
    fn a_segment_frame_has_z_along_the_segment() {
        for (a, b) in [
            ([0.0, 0.0, 0.0], [1.0, 2.0, 3.0]),
            ([1.0, 1.0, 1.0], [1.0, 1.0, -4.0]),
            ([0.0, 0.0, 0.0], [0.0, 0.0, 2.0]),
        ] {
            let q = segment_pose(&a, &b);
            let z = q * V3::z();
            let d = (V3::from(b) - V3::from(a)).normalize();
            assert!((z - d).norm() < 1e-12, "{a:?} → {b:?}: {z:?}");
        }
        assert_eq!(
            segment_pose(&[1.0; 3], &[1.0; 3]),
            UnitQuaternion::identity()
        );
    }
}
