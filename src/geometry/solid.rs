//! Placeholder until the exact-clearance module lands (being written in parallel).
use nalgebra::{Point3, Vector3};
/// True solid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    /// Ball.
    Ball {
        /// r
        radius: f64,
    },
    /// Ellipsoid.
    Ellipsoid {
        /// axes
        semi_axes: Vector3<f64>,
    },
    /// Cylinder.
    Cylinder {
        /// r
        radius: f64,
        /// h
        half_height: f64,
    },
    /// Cuboid.
    Cuboid {
        /// h
        half_extents: Vector3<f64>,
    },
    /// Frustum.
    TruncatedCone {
        /// r
        r_bottom: f64,
        /// r
        r_top: f64,
        /// h
        half_height: f64,
    },
    /// SQ.
    Superquadric {
        /// a
        semi_axes: Vector3<f64>,
        /// e
        exponents: Vector3<f64>,
    },
}
/// Clearance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// d
    pub distance: f64,
    /// p
    pub point_on_link: Point3<f64>,
    /// p
    pub point_on_solid: Point3<f64>,
}
impl Solid {
    /// r
    pub fn bounding_radius(&self) -> f64 {
        match *self {
            Solid::Ball { radius } => radius,
            Solid::Ellipsoid { semi_axes } => semi_axes.max(),
            Solid::Cylinder {
                radius,
                half_height,
            } => radius.hypot(half_height),
            Solid::Cuboid { half_extents } => half_extents.norm(),
            Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } => r_bottom.max(r_top).hypot(half_height),
            Solid::Superquadric { semi_axes, .. } => semi_axes.norm(),
        }
    }
}

// TEMPORARY (sim worktree): crude bodies so the simulation compiles until the exact
// parry3d-based versions land. Both return the distance between the capsule and the solid's
// bounding ball (exact for balls, a lower bound otherwise).
fn segment_point_distance(a: &Point3<f64>, b: &Point3<f64>, p: &Point3<f64>) -> (f64, Point3<f64>) {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let c = a + ab * s;
    ((p - c).norm(), c)
}

/// Clearance between the capsule (a, b, radius) and `solid` at `pose_world_solid` (TEMPORARY: bounding-ball distance).
pub fn clearance_capsule_solid(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    solid: &Solid,
    pose_world_solid: &nalgebra::Isometry3<f64>,
) -> Clearance {
    let centre = Point3::from(pose_world_solid.translation.vector);
    let (d, c) = segment_point_distance(a, b, &centre);
    let dir = if d > 0.0 {
        (centre - c) / d
    } else {
        Vector3::z()
    };
    let r = solid.bounding_radius();
    Clearance {
        distance: d - r - radius,
        point_on_link: c + dir * radius,
        point_on_solid: centre - dir * r,
    }
}

/// A lower bound of [`clearance_capsule_solid`] (TEMPORARY: the same bounding-ball distance).
pub fn clearance_lower_bound(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    solid: &Solid,
    pose_world_solid: &nalgebra::Isometry3<f64>,
) -> f64 {
    let centre = Point3::from(pose_world_solid.translation.vector);
    segment_point_distance(a, b, &centre).0 - solid.bounding_radius() - radius
}
