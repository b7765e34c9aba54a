//! The contact query of a link segment and a true solid: parry's closest points or penetration
//! for the bare segment in the solid's scaled frame (its own shapes where parry has none), then
//! the capsule's radius taken off.

use super::*;

/// What the core query found for the bare segment (radius 0), in the scaled solid frame.
pub(super) enum CoreContact {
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
pub(super) fn core_contact(segment: &Segment, solid: &Solid) -> CoreContact {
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
pub(super) trait Projector {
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
pub(super) fn finish(core: CoreContact, segment: &Segment, radius: f64) -> (f64, Vector, Vector) {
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
