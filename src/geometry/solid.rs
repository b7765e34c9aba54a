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
