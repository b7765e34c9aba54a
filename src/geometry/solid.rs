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

mod contact;
use contact::{Projector, core_contact, finish};

mod shapes;
use shapes::{
    AxisZ, EllipsoidShape, FrustumShape, SuperquadricShape, superquadric_bounding_radius,
};

#[cfg(test)]
mod tests;
