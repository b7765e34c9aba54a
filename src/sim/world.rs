//! The world a simulation's arm moves in: the obstacles (one struct each, and the planner's view
//! of them index for index) and the target, how they move, and what each tick measures of them.
//! Every Vec here is indexed by obstacle and changed only by this module's methods, which keep
//! them aligned: an obstacle's shape, pose, twist and clearance warm start go with it.
//!
//! The world also answers for its part of the scenario: each obstacle's spec and the target's
//! as the updates left them (the rules are here once: a patch's pose becomes the spec's pose and
//! stops a waypoint motion, its twist becomes a constant-twist motion, from the pose the
//! waypoints have reached when there was no other), so that a simulation's current configuration
//! is read from it, not kept beside it, and is always a valid scenario again.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

use super::SimError;
use super::clearance::{ObstacleClearance, PlacedSolid, clearance_obstacle};
use super::frame::ObstacleId;
use super::motion::Motion;
use super::scenario::{
    MAX_OBSTACLES, MotionSpec, ObstacleSpec, PoseSpec, TargetSpec, TwistSpec, ValidationError,
};
use crate::frames::{self, Pose, Prediction};
use crate::geometry::{Envelope, ObstacleShape};

/// One obstacle besides the planner's view of it (its shape, in [`World::shapes`]).
#[derive(Debug, Clone)]
pub(super) struct Obstacle {
    pub id: ObstacleId,
    /// The spec as given, with every patch since applied (module doc).
    pub spec: ObstacleSpec,
    pub motion: Motion,
    /// True solids with their pose in the body frame.
    pub solids: Vec<PlacedSolid>,
    /// Radius of a ball about the body origin that holds every solid, m.
    pub reach: f64,
}

/// The obstacles and the target (module doc).
#[derive(Debug, Clone)]
pub(super) struct World {
    pub obstacles: Vec<Obstacle>,
    /// The planner's view of each obstacle.
    pub shapes: Vec<ObstacleShape>,
    /// Each obstacle's pose at t (inertial frame).
    pub poses: Vec<Pose>,
    /// After [`World::predict`]: each pose at t + Δt (inertial; the true motion), the poses at t
    /// and the planner's prediction of t + Δt in the arm's base frame A, and the twist at t in A.
    pub poses_next: Vec<Pose>,
    pub poses_arm: Vec<Pose>,
    pub poses_next_arm: Vec<Pose>,
    pub twists_arm: Vec<frames::Twist>,
    /// Each obstacle's clearance at the last tick (the next one's warm start; may be shorter).
    pub clearances: Vec<ObstacleClearance>,
    /// The target's spec as last given.
    pub target_spec: TargetSpec,
    pub target_motion: Motion,
    /// The target's pose at t (inertial frame).
    pub target_pose: Pose,
    /// Ticks at which the paper's Euler prediction hit β = ±90° and the exact rule was used.
    pub prediction_fallbacks: u64,
}

/// A body's pose at `t`: its waypoint pose, else the given one, else the identity.
pub(super) fn body_pose(pose: &Option<PoseSpec>, motion: &Motion, t: f64) -> Pose {
    motion
        .waypoint_pose_at(t)
        .or_else(|| pose.map(|p| p.to_pose()))
        .unwrap_or_else(Isometry3::identity)
}

impl World {
    /// A world with the target of `target` at t = 0 and no obstacle (room for `obstacles`).
    pub fn new(target: &TargetSpec, obstacles: usize) -> Self {
        let target_motion = Motion::from_spec(&target.motion);
        let target_pose = body_pose(&target.pose, &target_motion, 0.0);
        Self {
            obstacles: Vec::with_capacity(obstacles),
            shapes: Vec::with_capacity(obstacles),
            poses: Vec::with_capacity(obstacles),
            poses_next: Vec::with_capacity(obstacles),
            poses_arm: Vec::with_capacity(obstacles),
            poses_next_arm: Vec::with_capacity(obstacles),
            twists_arm: Vec::with_capacity(obstacles),
            clearances: Vec::with_capacity(obstacles),
            target_spec: target.clone(),
            target_motion,
            target_pose,
            prediction_fallbacks: 0,
        }
    }

    /// The index of obstacle `id`.
    pub fn index_of(&self, id: &str) -> Option<usize> {
        self.obstacles.iter().position(|o| o.id.as_str() == id)
    }

    /// Adds an obstacle, or replaces the one with the same id (keeping its place in the order).
    /// Its pose is the spec's (or its waypoint pose at the current time).
    /// `envelope`: the planner's, for an obstacle without its own; `t`: now.
    pub fn upsert(
        &mut self,
        spec: ObstacleSpec,
        envelope: Envelope,
        t: f64,
    ) -> Result<(), SimError> {
        spec.validate()?;
        let existing = self.index_of(&spec.id);
        if existing.is_none() && self.obstacles.len() >= MAX_OBSTACLES {
            return Err(
                ValidationError::new("id", format!("at most {MAX_OBSTACLES} obstacles")).into(),
            );
        }
        let prims = spec.placed_primitives();
        let shape =
            ObstacleShape::new(&prims, spec.margin, spec.weight, spec.envelope_or(envelope))
                .map_err(|e| ValidationError::from_geometry(&e, ""))?;
        let solids: Vec<PlacedSolid> = prims
            .iter()
            .map(|(prim, offset)| {
                let (solid, z) = prim.true_solid();
                PlacedSolid {
                    bounding_radius: solid.bounding_radius(),
                    solid,
                    pose_body_solid: offset
                        * Isometry3::from_parts(
                            Translation3::new(0.0, 0.0, z),
                            UnitQuaternion::identity(),
                        ),
                }
            })
            .collect();
        let motion = Motion::from_spec(&spec.motion);
        let pose = body_pose(&spec.pose, &motion, t);
        let reach = solids
            .iter()
            .map(|p: &PlacedSolid| p.pose_body_solid.translation.vector.norm() + p.bounding_radius)
            .fold(0.0, f64::max);
        let state = Obstacle {
            id: ObstacleId::from(spec.id.as_str()),
            spec,
            motion,
            solids,
            reach,
        };
        match existing {
            Some(i) => {
                self.obstacles[i] = state;
                self.shapes[i] = shape;
                self.poses[i] = pose;
            }
            None => {
                self.obstacles.push(state);
                self.shapes.push(shape);
                self.poses.push(pose);
            }
        }
        Ok(())
    }

    /// Replaces an obstacle's current pose and/or gives it a constant twist from now on. A pose
    /// without a twist on a waypoint obstacle stops it there; a twist without a pose sets it off
    /// from where its waypoints have brought it. The spec follows (module doc).
    pub fn patch(
        &mut self,
        id: &str,
        pose: Option<PoseSpec>,
        twist: Option<TwistSpec>,
    ) -> Result<(), SimError> {
        let i = self
            .index_of(id)
            .ok_or_else(|| SimError::UnknownObstacle { id: id.to_string() })?;
        if let Some(p) = &pose {
            p.validate().map_err(|e| e.under("pose"))?;
        }
        if let Some(t) = &twist {
            t.validate().map_err(|e| e.under("twist"))?;
        }
        let o = &mut self.obstacles[i];
        if let Some(p) = pose {
            self.poses[i] = p.to_pose();
            o.spec.pose = Some(p);
            if matches!(o.motion, Motion::Waypoints(_)) {
                o.motion = Motion::Static;
                o.spec.motion = MotionSpec::Static;
            }
        }
        if let Some(t) = twist {
            // A waypoint motion is the pose: the twist carries on from where it has brought
            // the obstacle, which the spec now holds (a twist needs a pose to start from).
            if matches!(o.motion, Motion::Waypoints(_)) {
                o.spec.pose = Some(PoseSpec::from_pose(&self.poses[i]));
            }
            o.motion = Motion::Twist(t.to_twist());
            o.spec.motion = MotionSpec::Twist {
                linear: t.linear,
                angular: t.angular,
            };
        }
        Ok(())
    }

    /// Removes an obstacle.
    pub fn remove(&mut self, id: &str) -> Result<(), SimError> {
        let i = self
            .index_of(id)
            .ok_or_else(|| SimError::UnknownObstacle { id: id.to_string() })?;
        self.obstacles.remove(i);
        self.shapes.remove(i);
        self.poses.remove(i);
        if i < self.clearances.len() {
            self.clearances.remove(i); // the warm starts of the obstacles after it keep theirs
        }
        Ok(())
    }

    /// Replaces the target (its pose is the spec's, or its waypoint pose at the current time).
    pub fn set_target(&mut self, target: TargetSpec, t: f64) -> Result<(), SimError> {
        target.validate()?;
        self.target_motion = Motion::from_spec(&target.motion);
        self.target_pose = body_pose(&target.pose, &self.target_motion, t);
        self.target_spec = target;
        Ok(())
    }

    /// The envelope for every obstacle without its own changed to `default`.
    pub fn set_envelope(&mut self, default: Envelope) {
        for (o, shape) in self.obstacles.iter().zip(self.shapes.iter_mut()) {
            *shape = shape.with_envelope(o.spec.envelope_or(default));
        }
    }

    /// Step 1 of a tick at `t`: every obstacle's pose at t + Δt (the world moves exactly; only
    /// the planner's view of t + Δt follows `prediction`), and the poses and twists in the arm's
    /// base frame A (`to_arm`: a pose from W into A; `twist_to_arm`: a twist's axes from W to A).
    pub fn predict(
        &mut self,
        (t, dt): (f64, f64),
        prediction: Prediction,
        to_arm: impl Fn(&Pose) -> Pose,
        twist_to_arm: impl Fn(frames::Twist) -> frames::Twist,
    ) {
        self.poses_next.clear();
        self.poses_arm.clear();
        self.poses_next_arm.clear();
        self.twists_arm.clear();
        for (o, pose) in self.obstacles.iter().zip(&self.poses) {
            let (next, _) = o.motion.advance(pose, t, dt, Prediction::Exact);
            let predicted = if prediction == Prediction::Exact {
                next
            } else {
                let (p, fell_back) = o.motion.advance(pose, t, dt, prediction);
                self.prediction_fallbacks += u64::from(fell_back);
                p
            };
            self.poses_next.push(next);
            self.poses_arm.push(to_arm(pose));
            self.poses_next_arm.push(to_arm(&predicted));
            self.twists_arm.push(twist_to_arm(o.motion.twist_at(t)));
        }
    }

    /// Step 3 of a tick: the exact clearance of every obstacle at t (its solids at `poses_arm`)
    /// to the link capsules (`anchors` in A, `radii`), exact below `range`; last tick's closest
    /// pair tried first.
    pub fn measure_clearances(&mut self, anchors: &[Point3<f64>], radii: &[f64], range: f64) {
        self.clearances.truncate(self.obstacles.len());
        for (i, (o, pose)) in self.obstacles.iter().zip(&self.poses_arm).enumerate() {
            let hint = self
                .clearances
                .get(i)
                .map_or((0, 0), |c| (c.solid, c.segment));
            let c = clearance_obstacle(anchors, radii, &o.solids, pose, range, hint);
            match self.clearances.get_mut(i) {
                Some(slot) => *slot = c,
                None => self.clearances.push(c),
            }
        }
    }

    /// The last step of a tick at `t`: obstacles and target to t + Δt.
    pub fn advance(&mut self, t: f64, dt: f64) {
        std::mem::swap(&mut self.poses, &mut self.poses_next);
        let (target_next, _) =
            self.target_motion
                .advance(&self.target_pose, t, dt, Prediction::Exact);
        self.target_pose = target_next;
    }
}
