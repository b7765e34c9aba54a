//! True obstacle solids and the exact Euclidean clearance between a link capsule and one of them.
//!
//! The planner steers on superquadric *pseudo*-distances; this module answers the question the
//! pseudo-distance only approximates: how many metres of free space separate a link (a capsule,
//! the set of points within `radius` of a segment a–b) from an obstacle's true solid ([`Solid`]).
//! It owns the solid descriptions, their support functions and point projections, and the
//! distance query (parry3d's shapes, point queries, GJK and EPA, plus our own code for the solids
//! parry lacks).
//!
//! # Conventions
//! - Every solid is described in its own frame, centred at the frame origin; the axis of symmetry
//!   of the round solids (cylinder, truncated cone) is the local **z** axis. `pose_world_solid`
//!   maps solid-frame coordinates to world coordinates.
//! - Lengths are metres. Negative or NaN lengths are read as 0 and superquadric exponents below 2
//!   (or NaN) as 2, so a degenerate description is a flat or point-like solid, never an error.
//! - The query runs in the solid frame, scaled by an exact power of two so that the problem has
//!   unit size (no overflow; parry's absolute tolerances become relative ones); the result is
//!   scaled back and mapped to the world frame. nalgebra types are used at the boundary; the
//!   only nalgebra ↔ glam conversions are `to_parry` and `from_parry`.
//! - parry's `Cylinder` and `Cone` have their axis along local **y** (the cone's apex at +y).
//!   They are used through the exact coordinate permutation (x, y, z) ↦ (y, s z, s x), s = ±1, a
//!   rotation taking the solid's s·z axis to parry's y axis (s = −1 for a cone with its apex at
//!   the bottom).
//!
//! # Support functions (used under penetration, by GJK/EPA and the translation depths)
//! For a direction d, s(d) = argmax_{x ∈ S} d·x:
//! - ball of radius R: s = R d/|d|; cuboid with half extents h: s_i = sign(d_i) h_i;
//! - cylinder (radius R, half height H): s = (R d_xy/|d_xy|, sign(d_z) H);
//! - truncated cone (radius r_b at z = −H, r_t at z = +H): the better of the two rim points
//!   (r_t d_xy/|d_xy|, +H) and (r_b d_xy/|d_xy|, −H), i.e. the top one iff
//!   r_t |d_xy| + H d_z ≥ r_b |d_xy| − H d_z (d_xy = 0 gives the disc centres);
//! - ellipsoid with semi-axes h (A = diag h): s = A² d / |A d|;
//! - convex superquadric Σ |x_i/h_i|^{e_i} ≤ 1, e_i ≥ 2: Lagrange's condition for maximising d·x on
//!   the surface gives x_i = sign(d_i) h_i (|d_i| h_i / (μ e_i))^{1/(e_i−1)}. With
//!   a_i = |d_i| h_i / e_i, q_i = e_i/(e_i−1) and σ = −ln μ the constraint reads
//!   G(σ) = ln Σ_i exp(q_i (ln a_i + σ)) = 0, a convex increasing log-sum-exp, solved by Newton's
//!   method from a point where G ≥ 0 (monotone, quadratic, to machine precision); then
//!   x_i = sign(d_i) h_i exp((ln a_i + σ)/(e_i − 1)). Components with d_i = 0 or h_i = 0 give
//!   x_i = 0; equal exponents make G affine (one Newton step).
//!
//! # Point projections (used for the distance)
//! - cuboid, cylinder, cone: parry's exact `PointQuery`;
//! - truncated cone: in the meridian half-plane (ρ = |p_xy|, z) the solid is the trapezoid
//!   0 ≤ ρ ≤ r(z) = r_b + (r_t − r_b)(z + H)/(2H), |z| ≤ H; an outside point projects on the
//!   nearest of its top, bottom and slanted edges;
//! - ellipsoid: x_i = h_i² p_i / (t + h_i²) with t ≥ 0 the root of Σ (h_i p_i / (t + h_i²))² = 1
//!   (convex, decreasing: Newton from t₀ = max(0, max_i h_i |p_i| − h_i²) ≤ t, monotone);
//! - superquadric: by symmetry p ≥ 0; with y_i = x_i/h_i, π_i = p_i/h_i, the KKT conditions of
//!   min Σ h_i² (y_i − π_i)² s.t. Σ y_i^{e_i} = 1 are y_i + μ (e_i/h_i²) y_i^{e_i−1} = π_i. For a
//!   given μ each y_i is the root of a convex increasing function of ln y_i (Newton, which
//!   converges from any start; warm-started); the outer equation Σ y_i(μ)^{e_i} = 1, decreasing
//!   in μ, is solved by Newton on ln μ inside a bisection bracket.
//!
//! # The distance
//! A capsule is a segment dilated by a ball, so its signed distance to a convex solid is exactly
//! the segment's signed distance minus `radius` (apart and under penetration alike, penetration
//! depth being the minimum translation distance). For the segment p(s) = a + s(b − a):
//! - ball: parry's analytic ball–convex contact (the centre projected on the segment), exact;
//! - other solids, segment outside: f(s) = dist(p(s), S) is convex with
//!   f′(s) = (p − proj p)·(b − a)/f; its minimum is at an end, or at the root of f′, found by a
//!   bracketing Illinois regula falsi stopped when the convexity bound
//!   min(−f′(lo), f′(hi))·(hi − lo) on the excess of the best evaluated f falls below 1e-15 of the
//!   problem size and the best sample's |f′| below 1e-12 (so the witnesses converge too; the
//!   tests certify them with the separating plane). The reported distance is an evaluated f(s),
//!   i.e. the exact distance between the two reported points, within rounding of the minimum
//!   (measured ≤ 1e-12 m on unit-size scenes);
//! - segment entering the solid (an evaluation lands inside): the distance is −D − radius with
//!   D the penetration depth of the segment, min over unit u of the translation distance along u
//!   that separates it, D(u) = h_seg(u) + h_S(−u) (support functions; u points from the link
//!   into the solid). D(u) is evaluated exactly for the best of a few candidate directions
//!   (the normal from parry's GJK + EPA, the direction toward the solid's centre, its horizontal
//!   part, ±x, ±y, ±z of the solid frame) and polished by a compass search on the sphere
//!   (rotations of 0.1 rad down to 1e-10 rad about two generic tangent axes, about z and z × u,
//!   about the segment and across it: the kinks of the support functions run along those).
//!   Every D(u) is a translation that does separate, so D is never below the true depth: the
//!   reported distance never understates a penetration. It is the true depth wherever the
//!   search reaches the minimising direction (measured: to 1e-15 in balls, ellipsoids, cuboids
//!   and cylinders, 1e-10 at a frustum's slanted side); the search is local, so on a solid with
//!   several competing exits it may stop at a deeper one. The ball uses parry's exact analytic
//!   depth instead.
//!
//! parry's GJK and EPA are not used for the values themselves: on curved shapes GJK's
//! stagnation exit returns distances up to ~1e-5 relative off and EPA (capped at 100
//! iterations, and degenerate when GJK ends on a segment simplex) returns depths off by up to
//! the whole depth (measured with parry 0.31.1 on segment–ball, point–ball and
//! segment–cylinder pairs), far from the 1e-9 m this module guarantees.
use std::cell::Cell;

use nalgebra::{Isometry3, Point3, Vector3};
use parry3d_f64::math::{Pose, Rot3, Vector};
use parry3d_f64::query::{
    self, PointQuery, details::closest_points_support_map_support_map_with_params, epa::EPA,
    gjk::GJKResult, gjk::VoronoiSimplex,
};
use parry3d_f64::shape::{Ball, Cone, Cuboid, Cylinder, Segment, SupportMap};

/// Segment minima (unit-scaled) at or below this are handed to GJK/EPA as possible contacts.
const TOUCH_DISTANCE: f64 = 1.0e-13;

/// Stop the search along the segment when the best evaluated distance provably exceeds the
/// minimum by less than this (unit-scaled problem).
const SEGMENT_TOLERANCE: f64 = 1.0e-15;

/// The search along the segment also waits until the witness's slope d distance / d s is below
/// this times (1 + |b − a|), so that the witness, not only the distance, is converged.
const SLOPE_TOLERANCE: f64 = 1.0e-12;

/// The true (not superquadric) solid of an obstacle primitive, in its own frame; axis z; centred
/// at the origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Solid {
    /// Ball |x| <= radius.
    Ball {
        /// Radius in metres.
        radius: f64,
    },
    /// Ellipsoid Σ (x_i/h_i)² <= 1.
    Ellipsoid {
        /// Semi-axes h along x, y, z in metres.
        semi_axes: Vector3<f64>,
    },
    /// Circular cylinder x² + y² <= radius², |z| <= half_height.
    Cylinder {
        /// Radius in metres.
        radius: f64,
        /// Half of the length along z in metres.
        half_height: f64,
    },
    /// Box |x_i| <= half_extents_i.
    Cuboid {
        /// Half extents along x, y, z in metres.
        half_extents: Vector3<f64>,
    },
    /// Frustum between z = -half_height (radius r_bottom) and z = +half_height (radius r_top);
    /// either radius may be 0 (a cone).
    TruncatedCone {
        /// Radius of the bottom disc (z = -half_height) in metres.
        r_bottom: f64,
        /// Radius of the top disc (z = +half_height) in metres.
        r_top: f64,
        /// Half of the length along z in metres.
        half_height: f64,
    },
    /// Convex superquadric |x/h1|^e1 + |y/h2|^e2 + |z/h3|^e3 <= 1 with every exponent e >= 2 (not
    /// limited to integers).
    Superquadric {
        /// Semi-axes h along x, y, z in metres.
        semi_axes: Vector3<f64>,
        /// Exponents e along x, y, z (each >= 2; smaller values are read as 2).
        exponents: Vector3<f64>,
    },
}

/// Result of a link–solid distance query.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clearance {
    /// Euclidean distance in metres between the capsule surface and the solid; <= 0 means contact,
    /// and then it is minus the penetration depth.
    ///
    /// Precisely the signed distance: while the capsule's core segment stays outside the solid,
    /// exact (to rounding), also when negative (depth = radius − core distance); when the segment
    /// itself enters the solid, −D − radius with D >= the segment's penetration depth (equal to
    /// it up to a local search, see the module doc).
    pub distance: f64,
    /// Closest point on the link capsule's surface, world frame. Under penetration, the capsule's
    /// deepest point along the penetration direction.
    pub point_on_link: Point3<f64>,
    /// Closest point on the solid, world frame. Under penetration, the point `-distance` behind
    /// `point_on_link` along the penetration direction, on the solid's supporting plane
    /// orthogonal to it (on the solid itself in the minimising direction). In every case
    /// `|point_on_link − point_on_solid| = |distance|` up to rounding.
    pub point_on_solid: Point3<f64>,
}

impl Solid {
    /// The support point s(d) = argmax { x · d : x ∈ S } of the (sanitised) solid, in its own
    /// frame, for a direction `d_solid` in its frame (any length; 0 gives a point of the solid).
    ///
    /// Every solid here is convex, so the support points for the directions in a plane trace the
    /// outline of its orthographic projection onto that plane (what `sim::states` draws).
    ///
    /// ```
    /// use nalgebra::Vector3;
    /// use nullspace::geometry::Solid;
    /// let cube = Solid::Cuboid { half_extents: Vector3::new(1.0, 2.0, 3.0) };
    /// assert_eq!(cube.support_point(&Vector3::new(1.0, -1.0, 1.0)), Vector3::new(1.0, -2.0, 3.0));
    /// ```
    pub fn support_point(&self, d_solid: &Vector3<f64>) -> Vector3<f64> {
        let dir = to_parry(d_solid);
        let x = match self.sanitized() {
            Solid::Ball { radius } => Ball::new(radius).local_support_point(dir),
            Solid::Ellipsoid { semi_axes } => EllipsoidShape {
                semi_axes: to_parry(&semi_axes),
            }
            .local_support_point(dir),
            Solid::Cylinder {
                radius,
                half_height,
            } => AxisZ::up(Cylinder::new(half_height, radius)).local_support_point(dir),
            Solid::Cuboid { half_extents } => {
                Cuboid::new(to_parry(&half_extents)).local_support_point(dir)
            }
            Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } => FrustumShape {
                r_bottom,
                r_top,
                half_height,
            }
            .local_support_point(dir),
            Solid::Superquadric {
                semi_axes,
                exponents,
            } => SuperquadricShape::new(to_parry(&semi_axes), to_parry(&exponents))
                .local_support_point(dir),
        };
        from_parry(x)
    }

    /// Radius of the smallest origin-centred ball that contains it.
    ///
    /// For the superquadric this is the square root of max Σ h_i² u_i^{2/e_i} over the simplex
    /// u_i = |x_i/h_i|^{e_i} ≥ 0, Σ u_i = 1 (a concave maximisation, solved through its KKT
    /// conditions by a 1-D Newton iteration).
    pub fn bounding_radius(&self) -> f64 {
        match self.sanitized() {
            Solid::Ball { radius } => radius,
            Solid::Ellipsoid { semi_axes } => semi_axes.max(),
            Solid::Cylinder {
                radius,
                half_height,
            } => radius.hypot(half_height),
            Solid::Cuboid { half_extents } => {
                half_extents.x.hypot(half_extents.y).hypot(half_extents.z)
            }
            Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } => r_bottom.max(r_top).hypot(half_height),
            Solid::Superquadric {
                semi_axes,
                exponents,
            } => {
                let largest = semi_axes.max();
                if largest > 0.0 {
                    largest * superquadric_bounding_radius(&(semi_axes / largest), &exponents)
                } else {
                    0.0
                }
            }
        }
    }

    /// The same solid with negative or NaN lengths replaced by 0 and exponents below 2 (or NaN)
    /// replaced by 2.
    fn sanitized(&self) -> Solid {
        fn len(x: f64) -> f64 {
            if x > 0.0 { x } else { 0.0 }
        }
        fn exponent(e: f64) -> f64 {
            if e > 2.0 { e } else { 2.0 }
        }
        match *self {
            Solid::Ball { radius } => Solid::Ball {
                radius: len(radius),
            },
            Solid::Ellipsoid { semi_axes } => Solid::Ellipsoid {
                semi_axes: semi_axes.map(len),
            },
            Solid::Cylinder {
                radius,
                half_height,
            } => Solid::Cylinder {
                radius: len(radius),
                half_height: len(half_height),
            },
            Solid::Cuboid { half_extents } => Solid::Cuboid {
                half_extents: half_extents.map(len),
            },
            Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } => Solid::TruncatedCone {
                r_bottom: len(r_bottom),
                r_top: len(r_top),
                half_height: len(half_height),
            },
            Solid::Superquadric {
                semi_axes,
                exponents,
            } => Solid::Superquadric {
                semi_axes: semi_axes.map(len),
                exponents: exponents.map(exponent),
            },
        }
    }

    /// The same solid with every length multiplied by `scale` (exponents unchanged).
    fn scaled(&self, scale: f64) -> Solid {
        match *self {
            Solid::Ball { radius } => Solid::Ball {
                radius: radius * scale,
            },
            Solid::Ellipsoid { semi_axes } => Solid::Ellipsoid {
                semi_axes: semi_axes * scale,
            },
            Solid::Cylinder {
                radius,
                half_height,
            } => Solid::Cylinder {
                radius: radius * scale,
                half_height: half_height * scale,
            },
            Solid::Cuboid { half_extents } => Solid::Cuboid {
                half_extents: half_extents * scale,
            },
            Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } => Solid::TruncatedCone {
                r_bottom: r_bottom * scale,
                r_top: r_top * scale,
                half_height: half_height * scale,
            },
            Solid::Superquadric {
                semi_axes,
                exponents,
            } => Solid::Superquadric {
                semi_axes: semi_axes * scale,
                exponents,
            },
        }
    }

    /// Whether every number in the description is finite.
    fn is_finite(&self) -> bool {
        match *self {
            Solid::Ball { radius } => radius.is_finite(),
            Solid::Ellipsoid { semi_axes } => semi_axes.iter().all(|x| x.is_finite()),
            Solid::Cylinder {
                radius,
                half_height,
            } => radius.is_finite() && half_height.is_finite(),
            Solid::Cuboid { half_extents } => half_extents.iter().all(|x| x.is_finite()),
            Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } => r_bottom.is_finite() && r_top.is_finite() && half_height.is_finite(),
            Solid::Superquadric {
                semi_axes,
                exponents,
            } => semi_axes
                .iter()
                .chain(exponents.iter())
                .all(|x| x.is_finite()),
        }
    }
}

/// Closed form for a ball at the solid frame's origin: the closest point of the axis to the centre,
/// d = |c − p| − r_link − r_ball (the general path below gives the same to rounding; this one is ~20×
/// cheaper and balls are the common obstacle).
fn clearance_capsule_ball(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    ball_radius: f64,
    pose_world_solid: &Isometry3<f64>,
) -> Clearance {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let s = if len2 > 0.0 {
        (-a.coords.dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let axis_point = a + ab * s;
    let gap = axis_point.coords.norm();
    // Unit normal from the centre toward the axis (any direction when the axis passes through it).
    let n = if gap > 0.0 {
        axis_point.coords / gap
    } else {
        let perpendicular = ab.cross(&Vector3::x());
        let perpendicular = if perpendicular.norm_squared() > 0.0 {
            perpendicular
        } else {
            ab.cross(&Vector3::y())
        };
        perpendicular.try_normalize(0.0).unwrap_or_else(Vector3::z)
    };
    let point_on_solid = Point3::from(n * ball_radius);
    let point_on_link = axis_point - n * radius;
    Clearance {
        distance: gap - radius - ball_radius,
        point_on_link: pose_world_solid * point_on_link,
        point_on_solid: pose_world_solid * point_on_solid,
    }
}

/// Distance between the capsule around the segment a–b (world frame) with `radius` >= 0 (0 = a
/// bare segment) and `solid` placed at `pose_world_solid`.
///
/// `a == b` is allowed (the capsule is then a ball); a negative or NaN `radius` is read as 0.
/// Never panics; finite inputs give finite results (non-finite inputs give NaN fields).
pub fn clearance_capsule_solid(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    solid: &Solid,
    pose_world_solid: &Isometry3<f64>,
) -> Clearance {
    let radius = if radius > 0.0 { radius } else { 0.0 };
    let p_solid_a = pose_world_solid.inverse_transform_point(a);
    let p_solid_b = pose_world_solid.inverse_transform_point(b);
    let inputs_finite = p_solid_a
        .iter()
        .chain(p_solid_b.iter())
        .all(|x| x.is_finite())
        && radius.is_finite()
        && solid.is_finite();
    if !inputs_finite {
        let nan = Point3::new(f64::NAN, f64::NAN, f64::NAN);
        return Clearance {
            distance: f64::NAN,
            point_on_link: nan,
            point_on_solid: nan,
        };
    }
    let solid = solid.sanitized();
    if let Solid::Ball {
        radius: ball_radius,
    } = solid
    {
        // The closed form squares lengths: keep it to sizes where that cannot overflow or underflow.
        let size = p_solid_a
            .coords
            .amax()
            .max(p_solid_b.coords.amax())
            .max(radius)
            .max(ball_radius);
        if size > 1e-100 && size < 1e100 {
            return clearance_capsule_ball(
                &p_solid_a,
                &p_solid_b,
                radius,
                ball_radius,
                pose_world_solid,
            );
        }
    }

    // Exact power-of-two scaling to a unit-size problem.
    let size = p_solid_a
        .coords
        .amax()
        .max(p_solid_b.coords.amax())
        .max(radius)
        .max(solid.bounding_radius());
    if size == 0.0 {
        // Everything sits at the solid's centre: a point touching a point.
        let p_world = pose_world_solid * Point3::origin();
        return Clearance {
            distance: 0.0,
            point_on_link: p_world,
            point_on_solid: p_world,
        };
    }
    let exponent = size.log2().floor().clamp(-1000.0, 1000.0) as i32;
    let scale = 2f64.powi(-exponent);
    let unscale = 2f64.powi(exponent);

    let segment = Segment::new(
        to_parry(&p_solid_a.coords) * scale,
        to_parry(&p_solid_b.coords) * scale,
    );
    let solid_scaled = solid.scaled(scale);
    let (distance, p_link, p_on_solid) = finish(
        core_contact(&segment, &solid_scaled),
        &segment,
        radius * scale,
    );

    let to_world = |p: Vector| pose_world_solid * Point3::from(from_parry(p) * unscale);
    let clearance = Clearance {
        distance: distance * unscale,
        point_on_link: to_world(p_link),
        point_on_solid: to_world(p_on_solid),
    };
    if clearance.distance.is_finite()
        && clearance.point_on_link.iter().all(|x| x.is_finite())
        && clearance.point_on_solid.iter().all(|x| x.is_finite())
    {
        clearance
    } else {
        // Not reached for finite inputs; kept so that no NaN can leak out. Contact is the
        // conservative answer.
        let p_world = pose_world_solid * Point3::origin();
        Clearance {
            distance: 0.0,
            point_on_link: p_world,
            point_on_solid: p_world,
        }
    }
}

/// A cheap lower bound on the same distance (bounding spheres), for a broad phase that skips far
/// pairs.
///
/// It is the exact signed distance from the capsule to the solid's bounding ball,
/// |c − p| − radius − [`Solid::bounding_radius`] with c the solid's centre and p the point of
/// a–b nearest to it. It can be negative and never exceeds [`clearance_capsule_solid`]'s distance.
pub fn clearance_lower_bound(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    solid: &Solid,
    pose_world_solid: &Isometry3<f64>,
) -> f64 {
    clearance_lower_bound_within(
        a,
        b,
        radius,
        solid,
        solid.bounding_radius(),
        pose_world_solid,
    )
}

/// [`clearance_lower_bound`] with the solid's [`Solid::bounding_radius`] given (a broad phase
/// that runs every tick keeps it beside the solid).
pub fn clearance_lower_bound_within(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    solid: &Solid,
    bounding_radius: f64,
    pose_world_solid: &Isometry3<f64>,
) -> f64 {
    let ball = ball_lower_bound(a, b, radius, bounding_radius, pose_world_solid);
    tighten_lower_bound(a, b, radius, solid, pose_world_solid, ball)
}

/// The bounding-ball part of [`clearance_lower_bound`]: |c − p| − radius − `bounding_radius`
/// (the cheap first test of a broad phase).
pub fn ball_lower_bound(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    bounding_radius: f64,
    pose_world_solid: &Isometry3<f64>,
) -> f64 {
    let radius = if radius > 0.0 { radius } else { 0.0 };
    let p_world_centre = Point3::from(pose_world_solid.translation.vector);
    let centre_distance = |scale: f64| -> f64 {
        let (a, b, c) = (
            a.coords * scale,
            b.coords * scale,
            p_world_centre.coords * scale,
        );
        let ab = b - a;
        let length_sq = ab.norm_squared();
        let t = if length_sq > 0.0 {
            ((c - a).dot(&ab) / length_sq).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (c - (a + ab * t)).norm() / scale
    };
    let mut distance = centre_distance(1.0);
    if !distance.is_finite() {
        // Squares overflowed (coordinates beyond ~1e150): redo at a safe scale.
        let size = a
            .coords
            .amax()
            .max(b.coords.amax())
            .max(p_world_centre.coords.amax());
        if size.is_finite() && size > 0.0 {
            let exponent = size.log2().floor().clamp(-1000.0, 1000.0) as i32;
            distance = centre_distance(2f64.powi(-exponent));
        }
    }
    distance - radius - bounding_radius
}

/// `bound` ([`ball_lower_bound`]) tightened where the solid has an axis: cylinders and frusta
/// sit inside the capsule around their axis with their largest radius, and the segment–segment
/// distance to that axis is a much tighter bound beside them.
pub fn tighten_lower_bound(
    a: &Point3<f64>,
    b: &Point3<f64>,
    radius: f64,
    solid: &Solid,
    pose_world_solid: &Isometry3<f64>,
    bound: f64,
) -> f64 {
    let radius = if radius > 0.0 { radius } else { 0.0 };
    let axis = match solid {
        Solid::Cylinder {
            radius: r,
            half_height,
        } => Some((*r, *half_height)),
        Solid::TruncatedCone {
            r_bottom,
            r_top,
            half_height,
        } => Some((r_bottom.max(*r_top), *half_height)),
        _ => None,
    };
    match axis {
        Some((axis_radius, half_height)) if bound.is_finite() && bound.abs() < 1e100 => {
            let z = pose_world_solid.rotation * Vector3::z() * half_height.max(0.0);
            let centre = pose_world_solid.translation.vector;
            let d = distance_segment_segment(&a.coords, &b.coords, &(centre - z), &(centre + z));
            bound.max(d - radius - axis_radius.max(0.0))
        }
        _ => bound,
    }
}

/// Distance between the segments p0–p1 and q0–q1 (closest points by clamped parameters).
fn distance_segment_segment(
    p0: &Vector3<f64>,
    p1: &Vector3<f64>,
    q0: &Vector3<f64>,
    q1: &Vector3<f64>,
) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    let (s, t) = if a <= f64::MIN_POSITIVE && e <= f64::MIN_POSITIVE {
        (0.0, 0.0)
    } else if a <= f64::MIN_POSITIVE {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= f64::MIN_POSITIVE {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > 0.0 {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

/// nalgebra → parry (glam) vector.
fn to_parry(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x, v.y, v.z)
}

/// parry (glam) → nalgebra vector.
fn from_parry(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x, v.y, v.z)
}

/// What the core query found for the bare segment (radius 0), in the scaled solid frame.
enum CoreContact {
    /// The segment is outside the solid (or touching it): closest points on both.
    Separated {
        p_on_segment: Vector,
        p_on_solid: Vector,
        /// Unit direction segment → solid, used only when the points coincide.
        normal: Vector,
    },
    /// The segment enters the solid by `depth` >= 0 along `normal` (unit, segment → solid).
    Penetrating {
        depth: f64,
        p_on_segment: Vector,
        p_on_solid: Vector,
        normal: Vector,
    },
    /// parry's ball query returned nothing (not observed): treated as touching.
    Unresolved,
}

/// Dispatch on the solid: parry's shapes where they exist, ours otherwise.
fn core_contact(segment: &Segment, solid: &Solid) -> CoreContact {
    match *solid {
        Solid::Ball { radius } => ball_contact(segment, &Ball::new(radius)),
        Solid::Ellipsoid { semi_axes } => convex_contact(
            segment,
            &EllipsoidShape {
                semi_axes: to_parry(&semi_axes),
            },
        ),
        Solid::Cylinder {
            radius,
            half_height,
        } => convex_contact(segment, &AxisZ::up(Cylinder::new(half_height, radius))),
        Solid::Cuboid { half_extents } => {
            convex_contact(segment, &Cuboid::new(to_parry(&half_extents)))
        }
        Solid::TruncatedCone {
            r_bottom,
            r_top,
            half_height,
        } => {
            if r_bottom == r_top {
                convex_contact(segment, &AxisZ::up(Cylinder::new(half_height, r_top)))
            } else if r_top == 0.0 {
                convex_contact(segment, &AxisZ::up(Cone::new(half_height, r_bottom)))
            } else if r_bottom == 0.0 {
                convex_contact(segment, &AxisZ::down(Cone::new(half_height, r_top)))
            } else {
                convex_contact(
                    segment,
                    &FrustumShape {
                        r_bottom,
                        r_top,
                        half_height,
                    },
                )
            }
        }
        Solid::Superquadric {
            semi_axes,
            exponents,
        } => convex_contact(
            segment,
            &SuperquadricShape::new(to_parry(&semi_axes), to_parry(&exponents)),
        ),
    }
}

/// Segment against a ball through parry's analytic ball–convex contact (exact, also inside).
fn ball_contact(segment: &Segment, ball: &Ball) -> CoreContact {
    match query::contact(&Pose::IDENTITY, segment, &Pose::IDENTITY, ball, f64::MAX) {
        Ok(Some(contact)) if contact.dist > 0.0 => CoreContact::Separated {
            p_on_segment: contact.point1,
            p_on_solid: contact.point2,
            normal: contact.normal1,
        },
        Ok(Some(contact)) => CoreContact::Penetrating {
            depth: -contact.dist,
            p_on_segment: contact.point1,
            p_on_solid: contact.point2,
            normal: contact.normal1,
        },
        _ => CoreContact::Unresolved,
    }
}

/// Exact projection onto a solid, in its (scaled) frame.
trait Projector {
    /// The closest point of the solid to `p`, or `None` if `p` is inside or on the boundary.
    fn project_outside(&self, p: Vector) -> Option<Vector>;
}

/// One evaluation of the distance along the segment.
#[derive(Clone, Copy)]
struct SegmentSample {
    s: f64,
    p_on_segment: Vector,
    p_on_solid: Vector,
    distance: f64,
    /// d distance / d s.
    slope: f64,
}

/// Outcome of the search along the segment.
enum SegmentSearch {
    /// The segment stays outside; the sample nearest the solid.
    Outside(SegmentSample),
    /// A point of the segment is inside the solid (or on its boundary).
    Inside,
}

/// Minimises the convex f(s) = dist(a + s(b − a), S) over [0, 1] (see the module doc).
fn search_segment<P: Projector>(segment: &Segment, shape: &P) -> SegmentSearch {
    let ab = segment.b - segment.a;
    let sample = |s: f64| -> Option<SegmentSample> {
        let p_on_segment = if s >= 1.0 {
            segment.b
        } else {
            segment.a + ab * s
        };
        let p_on_solid = shape.project_outside(p_on_segment)?;
        let (direction, distance) = (p_on_segment - p_on_solid).normalize_and_length();
        if distance.is_nan() || distance <= 0.0 {
            return None;
        }
        Some(SegmentSample {
            s,
            p_on_segment,
            p_on_solid,
            distance,
            slope: direction.dot(ab),
        })
    };
    let run = || -> Option<SegmentSample> {
        let start = sample(0.0)?;
        if ab.length_squared() == 0.0 || start.slope >= 0.0 {
            return Some(start);
        }
        let end = sample(1.0)?;
        if end.slope <= 0.0 {
            return Some(end);
        }
        let (mut lo, mut hi) = (start, end);
        let mut best = if start.distance <= end.distance {
            start
        } else {
            end
        };
        // Illinois regula falsi on the monotone slope, slopes of a retained end halved.
        let (mut slope_lo, mut slope_hi) = (lo.slope, hi.slope);
        let mut last_side = 0_i8;
        for _ in 0..200 {
            // Done when the distance is certified and the witness is stationary (its slope, the
            // component of the normal along the segment, vanishes to 1e-12).
            let excess_bound = (hi.s - lo.s) * (-lo.slope).min(hi.slope);
            let stationary = best.slope.abs() <= SLOPE_TOLERANCE * (1.0 + ab.length());
            if (excess_bound <= SEGMENT_TOLERANCE && stationary) || hi.s - lo.s <= f64::EPSILON {
                break;
            }
            let mut s = lo.s - slope_lo * (hi.s - lo.s) / (slope_hi - slope_lo);
            if !(s > lo.s && s < hi.s) {
                s = 0.5 * (lo.s + hi.s);
            }
            let next = sample(s)?;
            // Nearer, or as near to rounding and more stationary.
            let noise = 4.0 * f64::EPSILON * best.distance;
            if next.distance < best.distance - noise
                || (next.distance <= best.distance + noise && next.slope.abs() < best.slope.abs())
            {
                best = next;
            }
            if next.slope < 0.0 {
                lo = next;
                slope_lo = next.slope;
                if last_side == -1 {
                    slope_hi *= 0.5;
                }
                last_side = -1;
            } else if next.slope > 0.0 {
                hi = next;
                slope_hi = next.slope;
                if last_side == 1 {
                    slope_lo *= 0.5;
                }
                last_side = 1;
            } else {
                return Some(next);
            }
        }
        Some(best)
    };
    match run() {
        Some(sample) => SegmentSearch::Outside(sample),
        None => SegmentSearch::Inside,
    }
}

/// Segment against a solid with an exact projection (distance) and a support map (depth).
fn convex_contact<S: SupportMap + Projector>(segment: &Segment, shape: &S) -> CoreContact {
    let separated = match search_segment(segment, shape) {
        SegmentSearch::Outside(sample) => {
            let separated = CoreContact::Separated {
                p_on_segment: sample.p_on_segment,
                p_on_solid: sample.p_on_solid,
                normal: (sample.p_on_solid - sample.p_on_segment)
                    .try_normalize()
                    .unwrap_or(Vector::X),
            };
            if sample.distance > TOUCH_DISTANCE {
                return separated;
            }
            Some(separated)
        }
        SegmentSearch::Inside => None,
    };

    // Contact: parry's GJK (from the direction segment midpoint → solid centre), then EPA for a
    // first penetration direction.
    let init_dir = (-(segment.a + segment.b) * 0.5)
        .try_normalize()
        .unwrap_or(Vector::X);
    let mut simplex = VoronoiSimplex::new();
    let epa_normal = match closest_points_support_map_support_map_with_params(
        &Pose::IDENTITY,
        segment,
        shape,
        f64::MAX,
        &mut simplex,
        Some(init_dir),
    ) {
        GJKResult::Intersection => EPA::new()
            .closest_points(&Pose::IDENTITY, segment, shape, &simplex)
            .and_then(|(_, _, normal)| normal.try_normalize()),
        // GJK sees no overlap: a grazing contact; keep the exact sample if there is one.
        _ => match separated {
            Some(separated) => return separated,
            None => None,
        },
    };
    penetration(segment, shape, epa_normal)
}

/// Translation distance along the unit direction `u` (segment → solid) that separates the
/// segment from the solid: h_seg(u) + h_S(−u). Never below the penetration depth, equal to it in
/// the minimum-translation direction.
fn translation_depth<S: SupportMap>(segment: &Segment, shape: &S, u: Vector) -> f64 {
    segment.a.dot(u).max(segment.b.dot(u)) - u.dot(shape.local_support_point(-u))
}

/// Penetration of the segment into the solid: the smallest [`translation_depth`] over candidate
/// directions (EPA's normal, toward the centre, its horizontal part, the axes), polished by a
/// compass search of rotations on the sphere (see the module doc).
fn penetration<S: SupportMap>(
    segment: &Segment,
    shape: &S,
    epa_normal: Option<Vector>,
) -> CoreContact {
    let depth_along = |u: Vector| translation_depth(segment, shape, u);
    let q = closest_point_on_segment(segment, Vector::ZERO);
    let ab = segment.b - segment.a;
    // Toward the centre (or, if the segment passes through it, across the segment): a depth at
    // most the bounding ball's, which keeps the result above `clearance_lower_bound`.
    let toward_centre = (-q)
        .try_normalize()
        .or_else(|| ab.try_normalize().map(|d| d.any_orthonormal_vector()))
        .unwrap_or(Vector::X);
    let candidates = [
        epa_normal,
        Some(toward_centre),
        Vector::new(-q.x, -q.y, 0.0).try_normalize(),
        Some(Vector::X),
        Some(-Vector::X),
        Some(Vector::Y),
        Some(-Vector::Y),
        Some(Vector::Z),
        Some(-Vector::Z),
    ];
    let (mut u, mut depth) = (Vector::Z, depth_along(Vector::Z));
    for candidate in candidates.into_iter().flatten() {
        let d = depth_along(candidate);
        if d < depth {
            (u, depth) = (candidate, d);
        }
    }
    // Compass search by rotations: about two generic tangent axes; about z and about z × u
    // (azimuth and polar angle: the kinks of the round solids' support functions lie on cones
    // about z); about the segment and across it (the segment's kink is the great circle
    // u ⊥ b − a). Rotations, unlike tangent steps, keep the angle to the axis exactly.
    let mut step = 0.1;
    let mut evaluations = 0;
    while step > 1e-10 && evaluations < 3000 {
        let (e1, e2) = u.any_orthonormal_pair();
        let axes = [
            Some(e1),
            Some(e2),
            Some(Vector::Z),
            Vector::Z.cross(u).try_normalize(),
            ab.try_normalize(),
            ab.cross(u).try_normalize(),
        ];
        let mut improved = false;
        'axes: for axis in axes.into_iter().flatten() {
            for angle in [step, -step] {
                let candidate = (Rot3::from_axis_angle(axis, angle) * u).normalize_or(u);
                let d = depth_along(candidate);
                evaluations += 1;
                if d < depth {
                    (u, depth) = (candidate, d);
                    improved = true;
                    break 'axes;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    let depth = depth.max(0.0);
    // The segment's extreme point along u and the point `depth` behind it, on the solid's
    // supporting plane orthogonal to u. When the segment is (nearly) orthogonal to u, the point
    // of it above the solid's extreme point, s_S(−u) + depth·u (where they meet in the
    // minimising direction).
    let (ua, ub) = (segment.a.dot(u), segment.b.dot(u));
    let p_on_segment = if (ua - ub).abs() <= 1e-8 * ab.length() {
        closest_point_on_segment(segment, shape.local_support_point(-u) + u * depth)
    } else if ua > ub {
        segment.a
    } else {
        segment.b
    };
    CoreContact::Penetrating {
        depth,
        p_on_segment,
        p_on_solid: p_on_segment - u * depth,
        normal: u,
    }
}

/// Turns the core result into (signed distance, point on the capsule, point on the solid), all in
/// the scaled solid frame.
fn finish(core: CoreContact, segment: &Segment, radius: f64) -> (f64, Vector, Vector) {
    match core {
        CoreContact::Separated {
            p_on_segment,
            p_on_solid,
            normal,
        } => {
            let (direction, core_distance) = (p_on_solid - p_on_segment).normalize_and_length();
            let direction = if core_distance > 0.0 && direction.is_finite() {
                direction
            } else {
                normal
            };
            (
                core_distance - radius,
                p_on_segment + direction * radius,
                p_on_solid,
            )
        }
        CoreContact::Penetrating {
            depth,
            p_on_segment,
            p_on_solid,
            normal,
        } => (-depth - radius, p_on_segment + normal * radius, p_on_solid),
        CoreContact::Unresolved => {
            // Best effort: the segment touches the solid, depth unknown. Report the segment point
            // nearest the centre, on both sides.
            let q = closest_point_on_segment(segment, Vector::ZERO);
            let toward_centre = (-q).try_normalize().unwrap_or(Vector::X);
            (-radius, q + toward_centre * radius, q)
        }
    }
}

/// Closest point of the segment to `p`.
fn closest_point_on_segment(segment: &Segment, p: Vector) -> Vector {
    let ab = segment.b - segment.a;
    let length_sq = ab.length_squared();
    if length_sq > 0.0 {
        let t = ((p - segment.a).dot(ab) / length_sq).clamp(0.0, 1.0);
        segment.a + ab * t
    } else {
        segment.a
    }
}

/// A parry shape whose axis is its local y, seen in a frame whose axis is z (or −z).
///
/// The solid → parry map (x, y, z) ↦ (y, s z, s x), s = ±1, is a rotation (a permutation with
/// determinant +1) taking s·z to y, and is exact in floating point.
struct AxisZ<S> {
    inner: S,
    sign: f64,
}

impl<S> AxisZ<S> {
    /// Shape's +y along the solid's +z.
    fn up(inner: S) -> Self {
        AxisZ { inner, sign: 1.0 }
    }
    /// Shape's +y along the solid's −z.
    fn down(inner: S) -> Self {
        AxisZ { inner, sign: -1.0 }
    }
    fn to_shape(&self, v_solid: Vector) -> Vector {
        let s = self.sign;
        Vector::new(v_solid.y, s * v_solid.z, s * v_solid.x)
    }
    fn to_solid(&self, v_shape: Vector) -> Vector {
        let s = self.sign;
        Vector::new(s * v_shape.z, v_shape.x, s * v_shape.y)
    }
}

impl<S: SupportMap> SupportMap for AxisZ<S> {
    fn local_support_point(&self, d_solid: Vector) -> Vector {
        self.to_solid(self.inner.local_support_point(self.to_shape(d_solid)))
    }
}

impl<S: PointQuery> Projector for AxisZ<S> {
    fn project_outside(&self, p_solid: Vector) -> Option<Vector> {
        let projection = self.inner.project_local_point(self.to_shape(p_solid), true);
        (!projection.is_inside).then(|| self.to_solid(projection.point))
    }
}

impl Projector for Cuboid {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let projection = self.project_local_point(p, true);
        (!projection.is_inside).then_some(projection.point)
    }
}

/// The truncated cone (both radii may be anything >= 0).
struct FrustumShape {
    r_bottom: f64,
    r_top: f64,
    half_height: f64,
}

impl SupportMap for FrustumShape {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let rho = (dir.x * dir.x + dir.y * dir.y).sqrt();
        let (ux, uy) = if rho > 0.0 {
            (dir.x / rho, dir.y / rho)
        } else {
            (0.0, 0.0)
        };
        let reach_top = self.r_top * rho + self.half_height * dir.z;
        let reach_bottom = self.r_bottom * rho - self.half_height * dir.z;
        if reach_top >= reach_bottom {
            Vector::new(self.r_top * ux, self.r_top * uy, self.half_height)
        } else {
            Vector::new(self.r_bottom * ux, self.r_bottom * uy, -self.half_height)
        }
    }
}

impl Projector for FrustumShape {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let (r_b, r_t, h) = (self.r_bottom, self.r_top, self.half_height);
        let rho = (p.x * p.x + p.y * p.y).sqrt();
        if p.z.abs() <= h {
            let r_at_z = if h > 0.0 {
                r_b + (r_t - r_b) * (p.z + h) / (2.0 * h)
            } else {
                r_b.max(r_t)
            };
            if rho <= r_at_z {
                return None;
            }
        }
        // Nearest point of the meridian edges: top, bottom, slanted side.
        let edges = [
            ((0.0, h), (r_t, h)),
            ((0.0, -h), (r_b, -h)),
            ((r_b, -h), (r_t, h)),
        ];
        let mut best = (f64::INFINITY, 0.0, 0.0);
        for ((ar, az), (br, bz)) in edges {
            let (er, ez) = (br - ar, bz - az);
            let length_sq = er * er + ez * ez;
            let t = if length_sq > 0.0 {
                (((rho - ar) * er + (p.z - az) * ez) / length_sq).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let (qr, qz) = (ar + er * t, az + ez * t);
            let distance_sq = (rho - qr) * (rho - qr) + (p.z - qz) * (p.z - qz);
            if distance_sq < best.0 {
                best = (distance_sq, qr, qz);
            }
        }
        let (ux, uy) = if rho > 0.0 {
            (p.x / rho, p.y / rho)
        } else {
            (1.0, 0.0)
        };
        Some(Vector::new(best.1 * ux, best.1 * uy, best.2))
    }
}

/// The ellipsoid with the given semi-axes.
struct EllipsoidShape {
    semi_axes: Vector,
}

impl SupportMap for EllipsoidShape {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let a_dir = self.semi_axes * dir;
        let norm = a_dir.length();
        if norm > 0.0 && norm.is_finite() {
            self.semi_axes * a_dir / norm
        } else {
            Vector::ZERO
        }
    }
}

impl Projector for EllipsoidShape {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let h = self.semi_axes.to_array();
        let p = p.to_array();
        let level: f64 = (0..3)
            .map(|i| match (p[i] == 0.0, h[i] > 0.0) {
                (true, _) => 0.0,
                (false, true) => (p[i] / h[i]) * (p[i] / h[i]),
                (false, false) => f64::INFINITY,
            })
            .sum();
        if level <= 1.0 {
            return None;
        }
        // φ(t) = Σ (h_i p_i / (t + h_i²))² − 1, convex decreasing; Newton from the left.
        let mut t = (0..3)
            .map(|i| h[i] * p[i].abs() - h[i] * h[i])
            .fold(0.0, f64::max);
        for _ in 0..100 {
            let (mut phi, mut dphi) = (-1.0, 0.0);
            for i in 0..3 {
                if h[i] > 0.0 {
                    let ratio = h[i] * p[i] / (t + h[i] * h[i]);
                    phi += ratio * ratio;
                    dphi -= 2.0 * ratio * ratio / (t + h[i] * h[i]);
                }
            }
            let step = -phi / dphi;
            if !step.is_finite() || step <= 0.0 {
                break;
            }
            t += step;
            if step <= 1e-16 * t {
                break;
            }
        }
        let x: [f64; 3] = std::array::from_fn(|i| {
            if h[i] > 0.0 {
                h[i] * h[i] * p[i] / (t + h[i] * h[i])
            } else {
                0.0
            }
        });
        Some(Vector::from_array(x))
    }
}

/// The convex superquadric (exponents >= 2).
struct SuperquadricShape {
    semi_axes: Vector,
    exponents: Vector,
    /// ln μ of the previous projection, to warm-start the next one (NaN: none yet).
    last_ln_mu: Cell<f64>,
    /// (ln y_i, d ln y_i / d ln μ) of the previous axis solves, at ln μ = `last_axis_ln_mu`: their
    /// warm starts (NaN: none yet).
    last_axis: [Cell<(f64, f64)>; 3],
    /// ln μ of the previous axis solves.
    last_axis_ln_mu: Cell<f64>,
}

impl SuperquadricShape {
    fn new(semi_axes: Vector, exponents: Vector) -> Self {
        SuperquadricShape {
            semi_axes,
            exponents,
            last_ln_mu: Cell::new(f64::NAN),
            last_axis: std::array::from_fn(|_| Cell::new((f64::NAN, 0.0))),
            last_axis_ln_mu: Cell::new(0.0),
        }
    }
}

impl SupportMap for SuperquadricShape {
    fn local_support_point(&self, dir: Vector) -> Vector {
        let d = dir.to_array();
        let h = self.semi_axes.to_array();
        let e = self.exponents.to_array();
        // ln a_i, a_i = |d_i| h_i / e_i; inactive components (a_i = 0) are None.
        let ln_a: [Option<f64>; 3] = std::array::from_fn(|i| {
            let a = d[i].abs() * h[i] / e[i];
            (a > 0.0 && a.is_finite()).then(|| a.ln())
        });
        let Some(ln_a_max) = ln_a.iter().flatten().copied().reduce(f64::max) else {
            return Vector::ZERO;
        };
        let q: [f64; 3] = std::array::from_fn(|i| e[i] / (e[i] - 1.0));
        // t_i = ln a_i − max ln a ≤ 0; unknown τ = σ + max ln a, from 0 where G ≥ 0.
        let t: [Option<f64>; 3] = std::array::from_fn(|i| ln_a[i].map(|l| l - ln_a_max));
        let mut tau = 0.0_f64;
        for _ in 0..64 {
            let (mut f, mut df) = (0.0, 0.0);
            for i in 0..3 {
                if let Some(t_i) = t[i] {
                    let w = (q[i] * (t_i + tau)).exp();
                    f += w;
                    df += q[i] * w;
                }
            }
            // G = ln F, G' = F'/F; Newton from the right of the root.
            let step = f.ln() * f / df;
            if !step.is_finite() || step <= 0.0 {
                break;
            }
            tau -= step;
            if step <= 1e-16 * (1.0 + tau.abs()) {
                break;
            }
        }
        let x: [f64; 3] = std::array::from_fn(|i| match t[i] {
            Some(t_i) => d[i].signum() * h[i] * ((t_i + tau) / (e[i] - 1.0)).exp(),
            None => 0.0,
        });
        Vector::from_array(x)
    }
}

impl Projector for SuperquadricShape {
    fn project_outside(&self, p: Vector) -> Option<Vector> {
        let h = self.semi_axes.to_array();
        let e = self.exponents.to_array();
        let p = p.to_array();
        let level: f64 = (0..3)
            .map(|i| match (p[i] == 0.0, h[i] > 0.0) {
                (true, _) => 0.0,
                (false, true) => (p[i].abs() / h[i]).powf(e[i]),
                (false, false) => f64::INFINITY,
            })
            .sum();
        if level <= 1.0 {
            return None;
        }
        // Active axes: π_i = |p_i|/h_i > 0, k_i = e_i/h_i²; the others have x_i = 0.
        // Active axes: (π_i, k_i, ln π_i, ln k_i).
        let active: [Option<(f64, f64, f64, f64)>; 3] = std::array::from_fn(|i| {
            (h[i] > 0.0 && p[i] != 0.0).then(|| {
                let (pi, k) = (p[i].abs() / h[i], e[i] / (h[i] * h[i]));
                (pi, k, pi.ln(), k.ln())
            })
        });
        // With zero semi-axes the solid is flat: if p lies over it, drop the flat coordinates.
        let level_active: f64 = active
            .iter()
            .zip(e)
            .filter_map(|(axis, e_i)| axis.map(|(pi, ..)| pi.powf(e_i)))
            .sum();
        if level_active <= 1.0 {
            let x: [f64; 3] = std::array::from_fn(|i| if h[i] > 0.0 { p[i] } else { 0.0 });
            return Some(Vector::from_array(x));
        }
        // For ν = ln μ: ln y_i(μ), ln C(ν) with C = Σ y_i^{e_i}, and d ln C / dν.
        let evaluate = |ln_mu: f64| -> ([f64; 3], f64, f64) {
            let mut ln_y = [f64::NEG_INFINITY; 3];
            let (mut c, mut dc) = (0.0, 0.0);
            for i in 0..3 {
                if let Some((_, _, ln_pi, ln_k)) = active[i] {
                    let ln_s = ln_k + ln_mu;
                    // Warm start: the previous root moved to first order in ν.
                    let (w_last, slope_last) = self.last_axis[i].get();
                    let w_start = w_last + slope_last * (ln_mu - self.last_axis_ln_mu.get());
                    let w = superquadric_axis_root(ln_s, ln_pi, e[i], w_start);
                    ln_y[i] = w;
                    let y_e = (e[i] * w).exp();
                    // A = s y^{e−2}: dw/dν = −A / (1 + (e − 1) A), d(y^e)/dν = e y^e dw/dν.
                    let a = (ln_s + (e[i] - 2.0) * w).exp();
                    let slope = if a.is_finite() {
                        -a / (1.0 + (e[i] - 1.0) * a)
                    } else {
                        -1.0 / (e[i] - 1.0)
                    };
                    self.last_axis[i].set((w, slope));
                    c += y_e;
                    dc += e[i] * y_e * slope;
                }
            }
            self.last_axis_ln_mu.set(ln_mu);
            (ln_y, c.ln(), dc / c)
        };
        // Initial ln μ: warm start, else the one-axis estimate μ = (π − 1) h²/e.
        let mut ln_mu = self.last_ln_mu.get();
        if !ln_mu.is_finite() {
            let estimate = active
                .iter()
                .flatten()
                .map(|&(pi, k, ..)| (pi - 1.0) / k)
                .fold(0.0, f64::max);
            ln_mu = if estimate > 0.0 {
                estimate.ln()
            } else {
                let k_max = active
                    .iter()
                    .flatten()
                    .map(|&(_, k, ..)| k)
                    .fold(0.0, f64::max);
                (0.1 / k_max).ln()
            };
        }
        // Newton on ln C(ν) = 0 inside the bracket [lo, hi] (ln C > 0 at lo, < 0 at hi), steps
        // clamped to ±4 (a factor 55 in μ) while the bracket is open, bisection as the fallback.
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut ln_y = [f64::NEG_INFINITY; 3];
        let mut converged = false;
        for _ in 0..300 {
            let (y, ln_c, d_ln_c) = evaluate(ln_mu);
            ln_y = y;
            if ln_c.abs() <= 4.0 * f64::EPSILON {
                converged = true;
                break;
            }
            if ln_c > 0.0 || ln_c.is_nan() {
                lo = ln_mu;
            } else {
                hi = ln_mu;
            }
            let newton = (ln_mu - ln_c / d_ln_c).clamp(ln_mu - 4.0, ln_mu + 4.0);
            let next = if newton > lo && newton < hi {
                newton
            } else if lo.is_finite() && hi.is_finite() {
                0.5 * (lo + hi)
            } else if lo.is_finite() {
                lo + 4.0
            } else {
                hi - 4.0
            };
            if (next - ln_mu).abs() <= 1e-15 * (1.0 + ln_mu.abs()) {
                ln_mu = next;
                ln_y = evaluate(ln_mu).0;
                converged = true;
                break;
            }
            ln_mu = next;
        }
        self.last_ln_mu
            .set(if converged { ln_mu } else { f64::NAN });
        let x: [f64; 3] = std::array::from_fn(|i| {
            if active[i].is_some() {
                p[i].signum() * h[i] * ln_y[i].exp()
            } else {
                0.0
            }
        });
        Some(Vector::from_array(x))
    }
}

/// ln y for the root y > 0 of y + s·y^{e−1} = π (s > 0, π > 0, e >= 2), given ln s and ln π.
///
/// In w = ln y the equation is G(w) = w + softplus(ln s + (e − 2) w) − ln π = 0 with G convex
/// and increasing (G' ≥ 1), so Newton's method converges from any start (after at most one step
/// it approaches from the right, monotonically, and quadratically). `w_start` is a warm start (NaN: none, then
/// w₀ = min(ln π, (ln π − ln s)/(e − 1)), where G ≥ 0).
fn superquadric_axis_root(ln_s: f64, ln_pi: f64, e: f64, w_start: f64) -> f64 {
    if e == 2.0 {
        return ln_pi - ln_s.exp().ln_1p();
    }
    let mut w = if w_start.is_finite() {
        w_start
    } else {
        ln_pi.min((ln_pi - ln_s) / (e - 1.0))
    };
    for _ in 0..60 {
        let z = ln_s + (e - 2.0) * w;
        let (softplus, sigmoid) = if z > 0.0 {
            let ez = (-z).exp();
            (z + ez.ln_1p(), 1.0 / (1.0 + ez))
        } else {
            let ez = z.exp();
            (ez.ln_1p(), ez / (1.0 + ez))
        };
        let step = (w + softplus - ln_pi) / (1.0 + (e - 2.0) * sigmoid);
        if !step.is_finite() {
            break;
        }
        w -= step;
        // Newton's error after this step is at most (e − 2)²/8 · step² (G'' ≤ (e − 2)²/4, G' ≥ 1),
        // below 1e-16 once |step| (e − 1) ≤ 1e-8.
        if step.abs() * (e - 1.0) <= 1e-8 * (1.0 + w.abs()) {
            break;
        }
    }
    w
}

/// Smallest origin-centred ball around the convex superquadric (see [`Solid::bounding_radius`]),
/// for semi-axes of order 1.
///
/// With c_i = h_i², p_i = 2/e_i ∈ (0, 1]: maximise Σ c_i u_i^{p_i} on the simplex. KKT: the
/// terms with e_i = 2 are linear (only the largest such c, `c_lin`, can carry mass, and then the
/// multiplier λ equals it); a curved term carries u_i(λ) = (c_i p_i / λ)^{1/(1−p_i)}. If the
/// curved terms at λ = c_lin need at most the whole unit mass, the rest goes to the linear term;
/// otherwise Σ u_i(λ) = 1 is solved for λ by Newton on its logarithm in τ = −ln λ (convex,
/// increasing), from the right.
fn superquadric_bounding_radius(semi_axes: &Vector3<f64>, exponents: &Vector3<f64>) -> f64 {
    let mut c_lin = 0.0_f64;
    // (ln(c_i p_i), b_i = 1/(1 − p_i), c_i, p_i) of the curved terms.
    let mut curved = [None; 3];
    for i in 0..3 {
        let c = semi_axes[i] * semi_axes[i];
        if c <= 0.0 {
            continue;
        }
        let e = exponents[i];
        if e <= 2.0 {
            c_lin = c_lin.max(c);
        } else {
            let p = 2.0 / e;
            curved[i] = Some(((c * p).ln(), e / (e - 2.0), c, p));
        }
    }
    // (Σ u_i, Σ c_i u_i^{p_i}) with ln u_i = b_i (ln(c_i p_i) + τ).
    let mass_and_value = |tau: f64| -> (f64, f64) {
        let (mut mass, mut value) = (0.0, 0.0);
        for &(ln_cp, b, c, p) in curved.iter().flatten() {
            let ln_u = b * (ln_cp + tau);
            mass += ln_u.exp();
            value += c * (p * ln_u).exp();
        }
        (mass, value)
    };
    if curved.iter().all(Option::is_none) {
        return c_lin.sqrt();
    }
    if c_lin > 0.0 {
        let (mass, value) = mass_and_value(-c_lin.ln());
        if mass <= 1.0 {
            return (value + (1.0 - mass) * c_lin).sqrt();
        }
    }
    // Start where one term alone has unit mass (so the total is >= 1), then Newton leftward.
    let mut tau = curved
        .iter()
        .flatten()
        .map(|&(ln_cp, ..)| -ln_cp)
        .fold(f64::INFINITY, f64::min);
    for _ in 0..200 {
        let (mut mass, mut d_mass) = (0.0, 0.0);
        for &(ln_cp, b, ..) in curved.iter().flatten() {
            let u = (b * (ln_cp + tau)).exp();
            mass += u;
            d_mass += b * u;
        }
        let step = mass.ln() * mass / d_mass;
        if !step.is_finite() || step <= 0.0 {
            break;
        }
        tau -= step;
        if step <= 1e-16 * (1.0 + tau.abs()) {
            break;
        }
    }
    mass_and_value(tau).1.sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Translation3, UnitQuaternion};

    /// SplitMix64: deterministic pseudo-random numbers without a dependency.
    struct Rng(u64);

    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        /// Uniform in [lo, hi).
        fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
            let unit = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * unit
        }
        fn vector(&mut self, half_width: f64) -> Vector3<f64> {
            Vector3::new(
                self.uniform(-half_width, half_width),
                self.uniform(-half_width, half_width),
                self.uniform(-half_width, half_width),
            )
        }
        fn point(&mut self, half_width: f64) -> Point3<f64> {
            Point3::from(self.vector(half_width))
        }
        fn pose(&mut self, half_width: f64) -> Isometry3<f64> {
            let axis_angle = self.vector(std::f64::consts::PI);
            Isometry3::from_parts(
                Translation3::from(self.vector(half_width)),
                UnitQuaternion::from_scaled_axis(axis_angle),
            )
        }
        fn solid(&mut self) -> Solid {
            match self.next_u64() % 8 {
                0 => Solid::Ball {
                    radius: self.uniform(0.05, 1.0),
                },
                1 => Solid::Ellipsoid {
                    semi_axes: self.positive_vector(0.05, 1.0),
                },
                2 => Solid::Cylinder {
                    radius: self.uniform(0.05, 1.0),
                    half_height: self.uniform(0.05, 1.0),
                },
                3 => Solid::Cuboid {
                    half_extents: self.positive_vector(0.05, 1.0),
                },
                4 => Solid::TruncatedCone {
                    r_bottom: self.uniform(0.05, 1.0),
                    r_top: self.uniform(0.05, 1.0),
                    half_height: self.uniform(0.05, 1.0),
                },
                5 => Solid::TruncatedCone {
                    r_bottom: self.uniform(0.05, 1.0),
                    r_top: 0.0,
                    half_height: self.uniform(0.05, 1.0),
                },
                6 => Solid::TruncatedCone {
                    r_bottom: 0.0,
                    r_top: self.uniform(0.05, 1.0),
                    half_height: self.uniform(0.05, 1.0),
                },
                _ => Solid::Superquadric {
                    semi_axes: self.positive_vector(0.05, 1.0),
                    exponents: self.positive_vector(2.0, 12.0),
                },
            }
        }
        fn positive_vector(&mut self, lo: f64, hi: f64) -> Vector3<f64> {
            Vector3::new(
                self.uniform(lo, hi),
                self.uniform(lo, hi),
                self.uniform(lo, hi),
            )
        }
    }

    const TOL: f64 = 1e-9;

    fn identity() -> Isometry3<f64> {
        Isometry3::identity()
    }

    fn clearance_point(p: &Point3<f64>, radius: f64, solid: &Solid) -> Clearance {
        clearance_capsule_solid(p, p, radius, solid, &identity())
    }

    fn assert_close(actual: f64, expected: f64, tol: f64, what: &str) {
        assert!(
            (actual - expected).abs() <= tol,
            "{what}: got {actual:.15e}, expected {expected:.15e}, diff {:.3e}",
            (actual - expected).abs()
        );
    }

    /// Point–segment distance, nalgebra.
    fn point_segment_distance(p: &Point3<f64>, a: &Point3<f64>, b: &Point3<f64>) -> f64 {
        let ab = b - a;
        let t = if ab.norm_squared() > 0.0 {
            ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        (p - (a + ab * t)).norm()
    }

    /// Unsigned distance from a point (solid frame) to the solid's boundary, for the solids with
    /// a closed form; for the ellipsoid and superquadric, |gauge − 1| times the point's radius
    /// (zero exactly on the surface).
    fn distance_to_boundary(p: &Point3<f64>, solid: &Solid) -> f64 {
        match *solid {
            Solid::Ball { radius } => (p.coords.norm() - radius).abs(),
            Solid::Cuboid { half_extents } => {
                let q = p.coords.abs() - half_extents;
                let outside = q.map(|x| x.max(0.0)).norm();
                let inside = q.max().min(0.0);
                (outside + inside).abs()
            }
            Solid::Cylinder {
                radius,
                half_height,
            } => rect_boundary_distance(p.x.hypot(p.y), p.z, radius, radius, half_height),
            Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height,
            } => rect_boundary_distance(p.x.hypot(p.y), p.z, r_bottom, r_top, half_height),
            Solid::Ellipsoid { semi_axes } => {
                let gauge = p.coords.component_div(&semi_axes).norm();
                (gauge - 1.0).abs() * p.coords.norm()
            }
            Solid::Superquadric {
                semi_axes,
                exponents,
            } => {
                // Gauge g: Σ |x_i/(g h_i)|^{e_i} = 1, by bisection on g.
                let f = |g: f64| -> f64 {
                    (0..3)
                        .map(|i| (p[i] / (g * semi_axes[i])).abs().powf(exponents[i]))
                        .sum()
                };
                let (mut lo, mut hi) = (1e-12, 1e6);
                for _ in 0..200 {
                    let mid = 0.5 * (lo + hi);
                    if f(mid) > 1.0 { lo = mid } else { hi = mid }
                }
                (0.5 * (lo + hi) - 1.0).abs() * p.coords.norm()
            }
        }
    }

    /// Distance to the boundary of the meridian trapezoid {0 <= ρ <= r(z), |z| <= H} in (ρ, z),
    /// r linear from r_b at −H to r_t at +H.
    fn rect_boundary_distance(rho: f64, z: f64, r_b: f64, r_t: f64, h: f64) -> f64 {
        let seg = |p: (f64, f64), a: (f64, f64), b: (f64, f64)| -> f64 {
            let ab = (b.0 - a.0, b.1 - a.1);
            let ap = (p.0 - a.0, p.1 - a.1);
            let l2 = ab.0 * ab.0 + ab.1 * ab.1;
            let t = if l2 > 0.0 {
                ((ap.0 * ab.0 + ap.1 * ab.1) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (ap.0 - ab.0 * t).hypot(ap.1 - ab.1 * t)
        };
        let p = (rho, z);
        let top = seg(p, (0.0, h), (r_t, h));
        let bottom = seg(p, (0.0, -h), (r_b, -h));
        let side = seg(p, (r_b, -h), (r_t, h));
        top.min(bottom).min(side)
    }

    #[test]
    fn segment_vs_ball_is_point_line_distance_minus_radius() {
        let mut rng = Rng(1);
        for _ in 0..500 {
            let radius = rng.uniform(0.1, 1.0);
            let link_radius = rng.uniform(0.0, 0.2);
            let pose = rng.pose(2.0);
            let (a, b) = (rng.point(3.0), rng.point(3.0));
            let c = clearance_capsule_solid(&a, &b, link_radius, &Solid::Ball { radius }, &pose);
            let centre = Point3::from(pose.translation.vector);
            let expected = point_segment_distance(&centre, &a, &b) - radius - link_radius;
            assert_close(c.distance, expected, 1e-12, "segment vs ball");
        }
    }

    #[test]
    fn segment_parallel_to_cylinder_axis() {
        let solid = Solid::Cylinder {
            radius: 0.4,
            half_height: 0.6,
        };
        let mut rng = Rng(2);
        for _ in 0..200 {
            let pose = rng.pose(1.0);
            let angle = rng.uniform(0.0, std::f64::consts::TAU);
            let rho = rng.uniform(0.41, 2.0);
            let link_radius = rng.uniform(0.0, 0.01);
            let (cx, cy) = (rho * angle.cos(), rho * angle.sin());
            // Beside the side: axial overlap, distance ρ − R − r.
            let (z0, z1) = (rng.uniform(-1.0, 0.5), rng.uniform(0.0, 1.5));
            let a = pose * Point3::new(cx, cy, z0);
            let b = pose * Point3::new(cx, cy, z1);
            let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
            assert_close(c.distance, rho - 0.4 - link_radius, TOL, "beside the side");
            // Above the top: distance to the rim, hypot(ρ − R, gap) − r.
            let gap = rng.uniform(0.01, 1.0);
            let a = pose * Point3::new(cx, cy, 0.6 + gap);
            let b = pose * Point3::new(cx, cy, 0.6 + gap + 0.5);
            let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
            let expected = (rho - 0.4).hypot(gap) - link_radius;
            assert_close(c.distance, expected, TOL, "above the rim");
        }
    }

    #[test]
    fn point_vs_cuboid_face_edge_corner() {
        let h = Vector3::new(0.3, 0.5, 0.7);
        let solid = Solid::Cuboid { half_extents: h };
        let r = 0.05;
        // Face region.
        let c = clearance_point(&Point3::new(0.1, -0.2, 1.0), r, &solid);
        assert_close(c.distance, 0.3 - r, TOL, "face");
        // Edge region (x and y outside, z inside).
        let c = clearance_point(&Point3::new(0.6, -0.9, 0.1), r, &solid);
        assert_close(c.distance, (0.3_f64).hypot(0.4) - r, TOL, "edge");
        // Corner region.
        let c = clearance_point(&Point3::new(-0.5, 0.8, -1.1), r, &solid);
        let expected = Vector3::new(0.2, 0.3, 0.4).norm() - r;
        assert_close(c.distance, expected, TOL, "corner");
        // Same, under arbitrary poses, and with random points.
        let mut rng = Rng(3);
        for _ in 0..300 {
            let pose = rng.pose(1.0);
            let p_solid = rng.point(1.5);
            let q = p_solid.coords.abs() - h;
            if q.max() <= 0.0 {
                continue;
            }
            let expected = q.map(|x| x.max(0.0)).norm();
            let p_world = pose * p_solid;
            let c = clearance_capsule_solid(&p_world, &p_world, 0.0, &solid, &pose);
            assert_close(c.distance, expected, TOL, "random point vs cuboid");
        }
    }

    #[test]
    fn point_on_axis_beyond_truncated_cone_discs() {
        for (r_bottom, r_top) in [(0.8, 0.3), (0.3, 0.8), (0.8, 0.0), (0.0, 0.8), (0.5, 0.5)] {
            let solid = Solid::TruncatedCone {
                r_bottom,
                r_top,
                half_height: 0.4,
            };
            for gap in [1e-3, 0.1, 2.0] {
                let c = clearance_point(&Point3::new(0.0, 0.0, 0.4 + gap), 0.0, &solid);
                assert_close(c.distance, gap, TOL, "above the top");
                let c = clearance_point(&Point3::new(0.0, 0.0, -0.4 - gap), 0.0, &solid);
                assert_close(c.distance, gap, TOL, "below the bottom");
            }
        }
    }

    #[test]
    fn point_beside_frustum_slanted_side() {
        // Generator from (ρ, z) = (1, −1) to (0.5, 1); point (1.5, 0.2) projects inside it.
        // Distance to the line: |(P − A) × u| = |0.5·2 − 1.2·(−0.5)| / √4.25 = 1.6 / √4.25.
        let solid = Solid::TruncatedCone {
            r_bottom: 1.0,
            r_top: 0.5,
            half_height: 1.0,
        };
        let expected = 1.6 / 4.25_f64.sqrt();
        let mut rng = Rng(4);
        for _ in 0..100 {
            let pose = rng.pose(1.0);
            let angle = rng.uniform(0.0, std::f64::consts::TAU);
            let link_radius = rng.uniform(0.0, 0.3);
            let p = pose * Point3::new(1.5 * angle.cos(), 1.5 * angle.sin(), 0.2);
            let c = clearance_capsule_solid(&p, &p, link_radius, &solid, &pose);
            assert_close(c.distance, expected - link_radius, TOL, "slanted side");
        }
        // A segment along the circle direction through that point is closest at its midpoint.
        let tangent = Vector3::new(0.0, 1.0, 0.0);
        let p = Point3::new(1.5, 0.0, 0.2);
        let c = clearance_capsule_solid(&(p - tangent), &(p + tangent), 0.0, &solid, &identity());
        assert_close(c.distance, expected, TOL, "segment beside the slanted side");
        assert!((c.point_on_link - p).norm() < 1e-6);
    }

    #[test]
    fn ellipsoid_with_equal_axes_is_a_ball() {
        let mut rng = Rng(5);
        for _ in 0..300 {
            let radius = rng.uniform(0.05, 1.0);
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(2.5), rng.point(2.5));
            let link_radius = rng.uniform(0.0, 0.1);
            let ball = clearance_capsule_solid(&a, &b, link_radius, &Solid::Ball { radius }, &pose);
            if ball.distance <= 0.0 {
                continue;
            }
            let ellipsoid = Solid::Ellipsoid {
                semi_axes: Vector3::repeat(radius),
            };
            let c = clearance_capsule_solid(&a, &b, link_radius, &ellipsoid, &pose);
            assert_close(c.distance, ball.distance, TOL, "ellipsoid = ball");
        }
    }

    #[test]
    fn superquadric_with_exponents_two_is_the_ellipsoid() {
        let mut rng = Rng(6);
        for _ in 0..300 {
            let semi_axes = rng.positive_vector(0.05, 1.0);
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(2.5), rng.point(2.5));
            let ellipsoid =
                clearance_capsule_solid(&a, &b, 0.0, &Solid::Ellipsoid { semi_axes }, &pose);
            if ellipsoid.distance <= 0.0 {
                continue;
            }
            let superquadric = Solid::Superquadric {
                semi_axes,
                exponents: Vector3::repeat(2.0),
            };
            let c = clearance_capsule_solid(&a, &b, 0.0, &superquadric, &pose);
            assert_close(c.distance, ellipsoid.distance, TOL, "superquadric(2,2,2)");
        }
    }

    #[test]
    fn superquadric_with_large_exponents_approaches_the_cuboid() {
        let h = Vector3::new(0.3, 0.5, 0.7);
        let e = 1000.0;
        let superquadric = Solid::Superquadric {
            semi_axes: h,
            exponents: Vector3::repeat(e),
        };
        let cuboid = Solid::Cuboid { half_extents: h };
        // Box scaled by 3^{-1/e} ⊂ superquadric ⊂ box, so the distances differ by at most:
        let bound = (1.0 - 3f64.powf(-1.0 / e)) * h.norm();
        let mut rng = Rng(7);
        for _ in 0..300 {
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(2.5), rng.point(2.5));
            let to_box = clearance_capsule_solid(&a, &b, 0.0, &cuboid, &pose);
            if to_box.distance <= 0.0 {
                continue;
            }
            let to_sq = clearance_capsule_solid(&a, &b, 0.0, &superquadric, &pose);
            assert!(to_sq.distance >= to_box.distance - TOL);
            assert!(to_sq.distance <= to_box.distance + bound + TOL);
        }
        // On an axis the two surfaces touch: identical distances.
        let c = clearance_point(&Point3::new(0.0, 0.0, 1.0), 0.0, &superquadric);
        assert_close(c.distance, 0.3, TOL, "superquadric on axis");
    }

    #[test]
    fn rigid_motion_leaves_the_distance_unchanged() {
        let mut rng = Rng(8);
        for _ in 0..500 {
            let solid = rng.solid();
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(2.5), rng.point(2.5));
            let link_radius = rng.uniform(0.0, 0.2);
            let motion = rng.pose(5.0);
            let before = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
            let after = clearance_capsule_solid(
                &(motion * a),
                &(motion * b),
                link_radius,
                &solid,
                &(motion * pose),
            );
            if before.distance <= 0.0 {
                // Under penetration EPA's depth is only required to keep its sign.
                assert!(after.distance <= TOL);
                continue;
            }
            assert_close(after.distance, before.distance, TOL, "rigid motion");
        }
    }

    #[test]
    fn contact_gives_a_non_positive_distance() {
        let mut rng = Rng(9);
        for _ in 0..300 {
            let solid = rng.solid();
            let pose = rng.pose(1.0);
            let centre = Point3::from(pose.translation.vector);
            // Through the centre.
            let dir = rng.vector(1.0);
            let c = clearance_capsule_solid(
                &(centre - dir),
                &(centre + dir),
                rng.uniform(0.0, 0.1),
                &solid,
                &pose,
            );
            assert!(c.distance <= 0.0, "{solid:?}: {}", c.distance);
            assert_close(
                (c.point_on_link - c.point_on_solid).norm(),
                -c.distance,
                1e-9,
                "points vs depth",
            );
        }
        // A capsule whose core is 0.1 away with radius 0.25 penetrates by exactly 0.15.
        let solid = Solid::Cuboid {
            half_extents: Vector3::new(0.5, 0.5, 0.5),
        };
        let (a, b) = (Point3::new(0.6, -0.2, 0.0), Point3::new(0.6, 0.2, 0.1));
        let c = clearance_capsule_solid(&a, &b, 0.25, &solid, &identity());
        assert_close(c.distance, -0.15, TOL, "capsule penetration");
        // A point inside the box: EPA's depth is the distance to the nearest face.
        let c = clearance_point(&Point3::new(0.35, 0.1, -0.2), 0.0, &solid);
        assert_close(c.distance, -0.15, 1e-9, "point inside a box");
        // A point inside a ball: exact.
        let c = clearance_point(
            &Point3::new(0.1, 0.2, 0.0),
            0.1,
            &Solid::Ball { radius: 1.0 },
        );
        assert_close(
            c.distance,
            -(1.0 - 5f64.sqrt() * 0.1) - 0.1,
            1e-12,
            "in a ball",
        );
    }

    #[test]
    fn penetration_depth_is_the_distance_to_the_boundary() {
        let mut rng = Rng(16);
        let ball_like = Solid::Ellipsoid {
            semi_axes: Vector3::repeat(0.4),
        };
        let solids = [
            ball_like,
            Solid::Cuboid {
                half_extents: Vector3::new(0.3, 0.4, 0.5),
            },
            Solid::Cylinder {
                radius: 0.3,
                half_height: 0.5,
            },
            Solid::TruncatedCone {
                r_bottom: 0.4,
                r_top: 0.2,
                half_height: 0.5,
            },
            Solid::TruncatedCone {
                r_bottom: 0.4,
                r_top: 0.0,
                half_height: 0.5,
            },
        ];
        for solid in solids {
            let mut checked = 0;
            for _ in 0..400 {
                let pose = rng.pose(1.0);
                let p_solid = rng.point(0.5);
                // For a point, the penetration depth is the distance to the boundary.
                let inside = clearance_point(&p_solid, 0.0, &solid).distance < 0.0;
                if !inside {
                    continue;
                }
                checked += 1;
                let link_radius = rng.uniform(0.0, 0.1);
                let p_world = pose * p_solid;
                let c = clearance_capsule_solid(&p_world, &p_world, link_radius, &solid, &pose);
                let depth = match solid {
                    Solid::Ellipsoid { semi_axes } => semi_axes.x - p_solid.coords.norm(),
                    _ => distance_to_boundary(&p_solid, &solid),
                };
                assert_close(
                    c.distance,
                    -depth - link_radius,
                    TOL,
                    &format!("depth of a point {solid:?} {p_solid}"),
                );
                assert_close(
                    (c.point_on_link - c.point_on_solid).norm(),
                    -c.distance,
                    TOL,
                    "points vs depth",
                );
            }
            assert!(checked > 20, "{solid:?}");
        }
        // A segment skewering a ball-like ellipsoid: depth R − distance(centre, segment).
        for _ in 0..200 {
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(1.0), rng.point(1.0));
            let centre = Point3::from(pose.translation.vector);
            let core = point_segment_distance(&centre, &a, &b);
            if core >= 0.4 {
                continue;
            }
            let c = clearance_capsule_solid(&a, &b, 0.05, &ball_like, &pose);
            assert_close(c.distance, core - 0.4 - 0.05, TOL, "segment through a ball");
        }
    }

    #[test]
    fn projections_are_the_nearest_surface_points() {
        fn check<S: SupportMap + Projector>(shape: &S, solid: &Solid, rng: &mut Rng) {
            for _ in 0..100 {
                let p = to_parry(&rng.vector(2.0));
                let Some(q) = shape.project_outside(p) else {
                    continue;
                };
                let nearest = (p - q).length();
                let q_na = Point3::from(from_parry(q));
                assert!(
                    distance_to_boundary(&q_na, solid) < 1e-12,
                    "{solid:?}: projection off the surface"
                );
                // Support points are surface points; none may be nearer.
                for _ in 0..300 {
                    let y = shape.local_support_point(to_parry(&rng.vector(1.0)));
                    assert!(
                        (p - y).length() >= nearest - 1e-12,
                        "{solid:?}: not nearest"
                    );
                }
            }
        }
        let mut rng = Rng(17);
        for _ in 0..10 {
            let (r, h) = (rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
            let (r_b, r_t) = (rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
            let semi_axes = rng.positive_vector(0.1, 1.0);
            let exponents = rng.positive_vector(2.0, 12.0);
            check(
                &AxisZ::up(Cylinder::new(h, r)),
                &Solid::Cylinder {
                    radius: r,
                    half_height: h,
                },
                &mut rng,
            );
            check(
                &AxisZ::up(Cone::new(h, r)),
                &Solid::TruncatedCone {
                    r_bottom: r,
                    r_top: 0.0,
                    half_height: h,
                },
                &mut rng,
            );
            check(
                &AxisZ::down(Cone::new(h, r)),
                &Solid::TruncatedCone {
                    r_bottom: 0.0,
                    r_top: r,
                    half_height: h,
                },
                &mut rng,
            );
            check(
                &FrustumShape {
                    r_bottom: r_b,
                    r_top: r_t,
                    half_height: h,
                },
                &Solid::TruncatedCone {
                    r_bottom: r_b,
                    r_top: r_t,
                    half_height: h,
                },
                &mut rng,
            );
            check(
                &Cuboid::new(to_parry(&semi_axes)),
                &Solid::Cuboid {
                    half_extents: semi_axes,
                },
                &mut rng,
            );
            check(
                &EllipsoidShape {
                    semi_axes: to_parry(&semi_axes),
                },
                &Solid::Ellipsoid { semi_axes },
                &mut rng,
            );
            check(
                &SuperquadricShape::new(to_parry(&semi_axes), to_parry(&exponents)),
                &Solid::Superquadric {
                    semi_axes,
                    exponents,
                },
                &mut rng,
            );
        }
    }

    #[test]
    fn closest_points_lie_on_the_surfaces() {
        let mut rng = Rng(10);
        let mut checked = 0;
        for _ in 0..800 {
            let solid = rng.solid();
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(2.5), rng.point(2.5));
            let link_radius = rng.uniform(0.0, 0.2);
            let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
            if c.distance <= 0.0 {
                continue;
            }
            checked += 1;
            assert_close(
                (c.point_on_link - c.point_on_solid).norm(),
                c.distance,
                TOL,
                "witness distance",
            );
            assert_close(
                point_segment_distance(&c.point_on_link, &a, &b),
                link_radius,
                TOL,
                "point on the capsule",
            );
            let p_solid = pose.inverse_transform_point(&c.point_on_solid);
            assert!(
                distance_to_boundary(&p_solid, &solid) < TOL,
                "{solid:?}: off the surface by {:e}",
                distance_to_boundary(&p_solid, &solid)
            );
        }
        assert!(checked > 300);
    }

    /// Support point of a (sanitised) solid in its frame, through the shapes the query uses.
    fn support(solid: &Solid, dir: Vector) -> Vector {
        to_parry(&solid.support_point(&from_parry(dir)))
    }

    #[test]
    fn separating_plane_certifies_the_distance() {
        // With u the unit direction solid → link at the witnesses, every point of the capsule is
        // at least min(u·a, u·b) − r and every point of the solid at most h_S(u) along u, so
        // L = min(u·a, u·b) − r − h_S(u) <= true distance <= reported distance.
        let mut rng = Rng(18);
        let mut checked = 0;
        for i in 0..3000 {
            let mut solid = rng.solid();
            if i % 4 == 0 {
                // Flat and needle-like solids too.
                solid = match solid {
                    Solid::Cuboid { half_extents } => Solid::Cuboid {
                        half_extents: Vector3::new(half_extents.x, 0.0, half_extents.z),
                    },
                    Solid::Ellipsoid { semi_axes } => Solid::Ellipsoid {
                        semi_axes: Vector3::new(0.0, semi_axes.y, semi_axes.z),
                    },
                    Solid::Superquadric {
                        semi_axes,
                        exponents,
                    } => Solid::Superquadric {
                        semi_axes: Vector3::new(semi_axes.x, 0.0, semi_axes.z),
                        exponents,
                    },
                    Solid::Cylinder { half_height, .. } => Solid::Cylinder {
                        radius: 0.0,
                        half_height,
                    },
                    other => other,
                };
            }
            let pose = rng.pose(1.0);
            let (a, b) = if i % 5 == 0 {
                let p = rng.point(2.0);
                (p, p)
            } else {
                (rng.point(2.0), rng.point(2.0))
            };
            let link_radius = rng.uniform(0.0, 0.2);
            let c = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose);
            if c.distance <= 1e-6 {
                continue;
            }
            checked += 1;
            let u_world = (c.point_on_link - c.point_on_solid).normalize();
            let u = to_parry(&pose.inverse_transform_vector(&u_world));
            let (a_solid, b_solid) = (
                to_parry(&pose.inverse_transform_point(&a).coords),
                to_parry(&pose.inverse_transform_point(&b).coords),
            );
            let lower =
                a_solid.dot(u).min(b_solid.dot(u)) - link_radius - support(&solid, u).dot(u);
            assert!(
                lower <= c.distance + 1e-12,
                "{solid:?}: {lower} > {}",
                c.distance
            );
            assert!(
                c.distance - lower <= TOL,
                "{solid:?}: not certified, gap {:e}",
                c.distance - lower
            );
        }
        assert!(checked > 1500);
    }

    #[test]
    fn lower_bound_never_exceeds_the_distance() {
        let mut rng = Rng(11);
        for _ in 0..1000 {
            let solid = rng.solid();
            let pose = rng.pose(2.0);
            let (a, b) = (rng.point(3.0), rng.point(3.0));
            let link_radius = rng.uniform(0.0, 0.3);
            let exact = clearance_capsule_solid(&a, &b, link_radius, &solid, &pose).distance;
            let bound = clearance_lower_bound(&a, &b, link_radius, &solid, &pose);
            assert!(bound <= exact + 1e-12, "{solid:?}: {bound} > {exact}");
        }
    }

    #[test]
    fn frustum_support_agrees_with_parry_cone_and_cylinder() {
        // Nearly-degenerate frusta go through our support map; the limits through parry's shapes.
        let mut rng = Rng(12);
        for _ in 0..200 {
            let pose = rng.pose(1.0);
            let (a, b) = (rng.point(2.5), rng.point(2.5));
            let (r, h) = (rng.uniform(0.1, 1.0), rng.uniform(0.1, 1.0));
            let pairs = [
                ((r, 0.0), (r, 1e-13)),
                ((0.0, r), (1e-13, r)),
                ((r, r), (r, r * (1.0 + 1e-13))),
            ];
            for ((rb0, rt0), (rb1, rt1)) in pairs {
                let exact = Solid::TruncatedCone {
                    r_bottom: rb0,
                    r_top: rt0,
                    half_height: h,
                };
                let near = Solid::TruncatedCone {
                    r_bottom: rb1,
                    r_top: rt1,
                    half_height: h,
                };
                let d0 = clearance_capsule_solid(&a, &b, 0.0, &exact, &pose).distance;
                let d1 = clearance_capsule_solid(&a, &b, 0.0, &near, &pose).distance;
                if d0 > 0.0 {
                    assert_close(d1, d0, TOL, "frustum vs parry shape");
                }
            }
        }
    }

    #[test]
    fn superquadric_support_is_on_the_surface_and_maximal() {
        let mut rng = Rng(13);
        for _ in 0..200 {
            let h = rng.positive_vector(0.1, 1.0);
            let e = rng.positive_vector(2.0, 20.0);
            let support = SuperquadricShape::new(to_parry(&h), to_parry(&e));
            let dir = to_parry(&rng.vector(1.0));
            let x = support.local_support_point(dir);
            let level: f64 = (0..3).map(|i| (x[i] / h[i]).abs().powf(e[i])).sum();
            assert_close(level, 1.0, 1e-13, "support on the surface");
            // No other surface point (pushed radially onto the surface) does better.
            for _ in 0..50 {
                let y = rng.vector(1.0);
                let level_y: f64 = (0..3).map(|i| (y[i] / h[i]).abs().powf(e[i])).sum();
                let gauge_guess = level_y.powf(1.0 / e.min());
                let y_on = y / gauge_guess;
                let level_on: f64 = (0..3).map(|i| (y_on[i] / h[i]).abs().powf(e[i])).sum();
                if level_on <= 1.0 {
                    assert!(to_parry(&y_on).dot(dir) <= x.dot(dir) + 1e-12);
                }
            }
        }
        // Zero direction components give zero coordinates.
        let support =
            SuperquadricShape::new(Vector::new(0.3, 0.5, 0.7), Vector::new(2.5, 4.0, 7.0));
        let x = support.local_support_point(Vector::new(0.0, -2.0, 0.0));
        assert_eq!(x, Vector::new(0.0, -0.5, 0.0));
    }

    #[test]
    fn bounding_radius_values() {
        assert_close(
            Solid::Ball { radius: 0.5 }.bounding_radius(),
            0.5,
            1e-15,
            "ball",
        );
        let cyl = Solid::Cylinder {
            radius: 0.3,
            half_height: 0.4,
        };
        assert_close(cyl.bounding_radius(), 0.5, 1e-15, "cylinder");
        let cone = Solid::TruncatedCone {
            r_bottom: 0.3,
            r_top: 0.1,
            half_height: 0.4,
        };
        assert_close(cone.bounding_radius(), 0.5, 1e-15, "frustum");
        let sq = Solid::Superquadric {
            semi_axes: Vector3::repeat(1.0),
            exponents: Vector3::repeat(4.0),
        };
        // Equal axes and exponents: the farthest point is on the diagonal, |x| = √3 · 3^{-1/4}.
        assert_close(
            sq.bounding_radius(),
            3f64.sqrt() * 3f64.powf(-0.25),
            1e-12,
            "sq",
        );
        let ellipsoid_like = Solid::Superquadric {
            semi_axes: Vector3::new(0.2, 0.9, 0.4),
            exponents: Vector3::repeat(2.0),
        };
        assert_close(ellipsoid_like.bounding_radius(), 0.9, 1e-15, "sq(2,2,2)");
        // Mixed exponents: compare with the farthest of many support points.
        let mut rng = Rng(14);
        for _ in 0..30 {
            let h = rng.positive_vector(0.1, 1.0);
            let e = Vector3::new(2.0, rng.uniform(2.0, 8.0), rng.uniform(2.0, 30.0));
            let radius = Solid::Superquadric {
                semi_axes: h,
                exponents: e,
            }
            .bounding_radius();
            let support = SuperquadricShape::new(to_parry(&h), to_parry(&e));
            let mut farthest = 0.0_f64;
            for _ in 0..20000 {
                let d = to_parry(&rng.vector(1.0));
                farthest = farthest.max(support.local_support_point(d).length());
            }
            assert!(farthest <= radius + 1e-12, "{farthest} > {radius}");
            assert!(farthest >= radius * (1.0 - 1e-3), "{farthest} << {radius}");
        }
    }

    #[test]
    fn degenerate_inputs_stay_finite() {
        let solids = [
            Solid::Ball { radius: 0.0 },
            Solid::Ellipsoid {
                semi_axes: Vector3::new(0.5, 0.0, 0.2),
            },
            Solid::Cylinder {
                radius: 0.0,
                half_height: 0.5,
            },
            Solid::Cylinder {
                radius: 0.5,
                half_height: 0.0,
            },
            Solid::Cuboid {
                half_extents: Vector3::new(0.5, 0.5, 0.0),
            },
            Solid::Cuboid {
                half_extents: Vector3::zeros(),
            },
            Solid::TruncatedCone {
                r_bottom: 0.0,
                r_top: 0.0,
                half_height: 0.5,
            },
            Solid::TruncatedCone {
                r_bottom: -1.0,
                r_top: 0.3,
                half_height: -0.5,
            },
            Solid::Superquadric {
                semi_axes: Vector3::new(0.5, 0.0, 0.3),
                exponents: Vector3::new(1.0, 2.0, 1e300),
            },
            Solid::Superquadric {
                semi_axes: Vector3::new(0.5, 0.4, 0.3),
                exponents: Vector3::new(2.0, 2.0 + 1e-12, 1e6),
            },
        ];
        let mut rng = Rng(15);
        let segments = [
            (Point3::origin(), Point3::origin()),
            (Point3::new(0.0, 0.0, -1.0), Point3::new(0.0, 0.0, 1.0)),
            (Point3::new(-1.0, 0.0, 0.0), Point3::new(1.0, 0.0, 0.0)),
            (Point3::new(0.2, 0.1, 0.0), Point3::new(0.2, 0.1, 0.0)),
            (Point3::new(3.0, 0.0, 0.0), Point3::new(3.0, 0.0, 0.0)),
        ];
        for solid in solids {
            for (a, b) in segments {
                for radius in [0.0, 0.1] {
                    for scale in [1.0, 1e-200, 1e200, 1e300] {
                        let solid = solid.scaled(scale);
                        let (a, b) = (a * scale, b * scale);
                        let c =
                            clearance_capsule_solid(&a, &b, radius * scale, &solid, &identity());
                        assert!(c.distance.is_finite(), "{solid:?} {a} {b}");
                        assert!(c.point_on_link.iter().all(|x| x.is_finite()));
                        assert!(c.point_on_solid.iter().all(|x| x.is_finite()));
                        let lb = clearance_lower_bound(&a, &b, radius * scale, &solid, &identity());
                        assert!(lb.is_finite());
                    }
                }
            }
            for _ in 0..50 {
                let pose = rng.pose(1.0);
                let (a, b) = (rng.point(1.5), rng.point(1.5));
                let c = clearance_capsule_solid(&a, &b, 0.05, &solid, &pose);
                assert!(c.distance.is_finite(), "{solid:?}");
            }
        }
        // Non-finite input: NaN out, no panic.
        let c = clearance_capsule_solid(
            &Point3::new(f64::NAN, 0.0, 0.0),
            &Point3::origin(),
            0.1,
            &Solid::Ball { radius: 1.0 },
            &identity(),
        );
        assert!(c.distance.is_nan());
    }
}
