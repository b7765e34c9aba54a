//! Exact clearance between the link capsules and an obstacle's true solids: the least over the
//! link segments (what a Frame reports), and per segment the closest points, the normal and the
//! obstacle's velocity there (the approaches the predictive guard constrains, `planner::guard`).
//!
//! A link segment s is the capsule of radius rₛ around anchors[s]–anchors[s+1]; a solid's
//! clearance is measured only where its bounding-ball bound, then its axis bound, could beat the
//! best so far (or the reach asked for).

use nalgebra::Point3;

use crate::frames::{self, Pose, Twist};
use crate::geometry::{self, Solid};
use crate::planner::guard::Approach;

/// A true solid placed in its obstacle's body frame, with its bounding radius (broad phase).
#[derive(Debug, Clone)]
pub struct PlacedSolid {
    /// The solid.
    pub solid: Solid,
    /// Its pose in the body frame.
    pub pose_body_solid: Pose,
    /// [`Solid::bounding_radius`].
    pub bounding_radius: f64,
}

/// The least clearance between one obstacle and the link capsules.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObstacleClearance {
    /// Clearance, m (≤ 0 is contact; at or above the range, a broad-phase lower bound).
    pub distance: f64,
    /// The solid (index in the obstacle's) where it is reached.
    pub solid: usize,
    /// The link segment where it is reached.
    pub segment: usize,
    /// Closest points (link, solid) in the base frame, when measured exactly.
    pub points: Option<(Point3<f64>, Point3<f64>)>,
}

/// The least clearance between the link capsules (anchors[s]–anchors[s+1], radius radii[s]) and
/// the solids of one obstacle at `pose_base_body`, and the link segment where it is reached.
///
/// Pairs are tried from `hint` (last tick's winning (solid, segment): motion is continuous, so it
/// usually wins again and sets a tight best at once), then in order; a pair is measured only if
/// its bounding-ball bound, and then its axis bound, are below the best found. Pairs whose bound
/// exceeds `range` report that bound instead of an exact distance. The result is the minimum over
/// all pairs whatever the order (every skipped pair's distance is at least its bound); on exact
/// ties the earlier pair tried keeps it.
pub fn clearance_obstacle(
    anchors: &[Point3<f64>],
    radii: &[f64],
    solids: &[PlacedSolid],
    pose_base_body: &Pose,
    range: f64,
    hint: (usize, usize),
) -> ObstacleClearance {
    let mut best = ObstacleClearance {
        distance: f64::INFINITY,
        solid: 0,
        segment: 0,
        points: None,
    };
    let segments = anchors.len().saturating_sub(1).min(radii.len());
    let hinted = (hint.0 < solids.len() && hint.1 < segments).then_some(hint);
    let mut try_pair = |j: usize, s: usize, pose_world_solid: &Pose| {
        let placed = &solids[j];
        let (a, b, r) = (&anchors[s], &anchors[s + 1], radii[s]);
        let ball =
            geometry::solid::ball_lower_bound(a, b, r, placed.bounding_radius, pose_world_solid);
        if ball.is_nan() || ball >= best.distance {
            return;
        }
        let lb =
            geometry::solid::tighten_lower_bound(a, b, r, &placed.solid, pose_world_solid, ball);
        if lb.is_nan() || lb >= best.distance {
            return;
        }
        let (d, points) = if lb > range {
            (lb, None)
        } else {
            let c =
                geometry::solid::clearance_capsule_solid(a, b, r, &placed.solid, pose_world_solid);
            (c.distance, Some((c.point_on_link, c.point_on_solid)))
        };
        if d < best.distance {
            best = ObstacleClearance {
                distance: d,
                solid: j,
                segment: s,
                points,
            };
        }
    };
    if let Some((j, s)) = hinted {
        try_pair(j, s, &(pose_base_body * solids[j].pose_body_solid));
    }
    for (j, placed) in solids.iter().enumerate() {
        let pose_world_solid = pose_base_body * placed.pose_body_solid;
        for s in (0..segments).filter(|&s| Some((j, s)) != hinted) {
            try_pair(j, s, &pose_world_solid);
        }
    }
    if !best.distance.is_finite() {
        best.distance = f64::MAX;
    }
    best
}

/// The approaches of one obstacle (index `obstacle`, at `pose_base_body`, moving with `twist`
/// in the same axes, for `holds_for` seconds): for every link segment whose clearance is below `reach`, its closest points
/// to the nearest solid, the normal from link to obstacle and the obstacle's velocity there.
#[allow(clippy::too_many_arguments)]
pub fn approaches_obstacle(
    obstacle: usize,
    anchors: &[Point3<f64>],
    radii: &[f64],
    solids: &[PlacedSolid],
    pose_base_body: &Pose,
    (twist, holds_for): (&Twist, f64),
    reach: f64,
    out: &mut Vec<Approach>,
) {
    let segments = anchors.len().saturating_sub(1).min(radii.len());
    let centre = Point3::from(pose_base_body.translation.vector);
    for s in 0..segments {
        let (a, b, r) = (&anchors[s], &anchors[s + 1], radii[s]);
        let mut best: Option<geometry::Clearance> = None;
        for placed in solids {
            let pose_base_solid = pose_base_body * placed.pose_body_solid;
            let bound = best.as_ref().map_or(reach, |c| c.distance.min(reach));
            let ball = geometry::solid::ball_lower_bound(
                a,
                b,
                r,
                placed.bounding_radius,
                &pose_base_solid,
            );
            if ball.is_nan() || ball >= bound {
                continue;
            }
            let c =
                geometry::solid::clearance_capsule_solid(a, b, r, &placed.solid, &pose_base_solid);
            if c.distance < bound {
                best = Some(c);
            }
        }
        let Some(c) = best else { continue };
        let mut n = c.point_on_solid - c.point_on_link;
        if c.distance < 0.0 {
            n = -n; // penetrating: the closest points swap sides
        }
        let Some(normal) = frames::unit(&n) else {
            continue;
        };
        let ab = b - a;
        let len2 = ab.norm_squared();
        let along = if len2 > 0.0 {
            ((c.point_on_link - a).dot(&ab) / len2).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lever = c.point_on_solid - centre;
        out.push(Approach {
            obstacle,
            segment: s,
            s: along,
            point: (a + ab * along).coords,
            normal: normal.into_inner(),
            distance: c.distance,
            obstacle_velocity: twist.linear + twist.angular.cross(&lever),
            velocity_holds_for: holds_for,
        });
    }
}
