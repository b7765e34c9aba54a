//! One session's Foxglove channel set, and each Frame as the messages of its channels.
//!
//! ```text
//! /sessions/{id}/joint_states   json      nullspace.JointState   sensor_msgs/JointState's name, position (rad), velocity (rad/s)
//! /sessions/{id}/tf             protobuf  foxglove.FrameTransforms  {id}/base → {id}/ee, {id}/target, {id}/obstacle/{oid}
//! /sessions/{id}/ee_pose        protobuf  foxglove.PoseInFrame   the end-effector pose in {id}/base
//! /sessions/{id}/target_pose    protobuf  foxglove.PoseInFrame   the target pose in {id}/base
//! /sessions/{id}/safety         json      nullspace.Safety       t, step, d̂ per obstacle, d̂_min, k, clearance (m), alarm, safety state
//! ```
//!
//! Every pose is in the arm's base frame (the inertial frame for a free-floating base), metres
//! and unit quaternions; the frame ids carry the session id so that several sessions can share
//! one 3D panel. Message times are session time (s since the session's t = 0) as nanoseconds.

use std::sync::Arc;

use foxglove::messages::{FrameTransform, FrameTransforms, Pose, PoseInFrame, Quaternion, Vector3};
use foxglove::{Channel, ChannelBuilder, Context, RawChannel, Schema};
use serde::Serialize;
use uuid::Uuid;

use crate::sim::Frame;
use crate::sim::frame::{EeError, IdMap, JointLimitFrame, SafetyFrame};
use crate::sim::joints::JointNames;
use crate::sim::scenario::PoseSpec;
use crate::sim::scenario::{MAX_JOINTS, MIN_JOINTS};

/// The prefix of the joint names `joint1`…`jointn`, in the order of `Frame.q`
/// (sensor_msgs/JointState's `name`).
pub const JOINT_PREFIX: &str = "joint";

/// The topic prefix of session `id`'s channels.
pub fn topic_prefix(id: Uuid) -> String {
    format!("/sessions/{id}/")
}

/// The base frame id of session `id` (the parent of every transform and pose).
pub fn base_frame(id: Uuid) -> String {
    format!("{id}/base")
}

/// The channels of one session. Dropping it does not close them: [`SessionChannels::close`] does.
pub struct SessionChannels {
    joint_states: Arc<RawChannel>,
    tf: Channel<FrameTransforms>,
    ee_pose: Channel<PoseInFrame>,
    target_pose: Channel<PoseInFrame>,
    safety: Arc<RawChannel>,
    base: String,
    ee: String,
    target: String,
    obstacle_prefix: String,
}

/// The JSON Schema of `/sessions/{id}/joint_states`.
pub fn joint_state_schema() -> serde_json::Value {
    let stamp = serde_json::json!({
        "type": "object",
        "properties": {"sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}},
        "required": ["sec", "nsec"]
    });
    let numbers = |what: &str| serde_json::json!({"type": "array", "items": {"type": "number"}, "description": what});
    serde_json::json!({
        "title": "nullspace.JointState",
        "description": "The arm's joints, as sensor_msgs/JointState: name, position (rad), velocity (rad/s); effort is not modelled (empty).",
        "type": "object",
        "properties": {
            "header": {
                "type": "object",
                "properties": {"stamp": stamp, "frame_id": {"type": "string"}},
                "required": ["stamp", "frame_id"]
            },
            "name": {"type": "array", "items": {"type": "string"}, "minItems": MIN_JOINTS, "maxItems": MAX_JOINTS},
            "position": numbers("Θ, rad, in the order of name"),
            "velocity": numbers("Θ̇ decided at this tick, rad/s"),
            "effort": numbers("empty: the planner does not model torques")
        },
        "required": ["header", "name", "position", "velocity", "effort"]
    })
}

/// The JSON Schema of `/sessions/{id}/safety`.
pub fn safety_schema() -> serde_json::Value {
    let per_obstacle = |what: &str| serde_json::json!({"type": "object", "additionalProperties": {"type": "number"}, "description": what});
    let opt = |t: &str| serde_json::json!({"type": [t, "null"]});
    serde_json::json!({
        "title": "nullspace.Safety",
        "description": "The planner's view of the obstacles at one tick (a subset of the server's Frame, docs/sim.md).",
        "type": "object",
        "properties": {
            "t": {"type": "number", "description": "session time, s"},
            "step": {"type": "integer", "minimum": 0},
            "d_hat": per_obstacle("normalised pseudo-distance d̂ per obstacle id"),
            "d_min": {"type": ["number", "null"], "description": "least d̂; null with no obstacles"},
            "k": {"type": "number", "description": "adaptive null-space gain [36]"},
            "clearance": per_obstacle("exact Euclidean clearance per obstacle id, m"),
            "alarm": {"type": "boolean"},
            "alarm_reason": opt("string"),
            "sigma_min": {"type": "number", "description": "least singular value of J"},
            "damping": {"type": "number", "description": "damped-least-squares μ"},
            "rate_scale": {"type": "number", "description": "joint-rate limit scale, ≤ 1"},
            "ee_error": {
                "type": "object",
                "properties": {"position": {"type": "number", "description": "m"}, "rotation": {"type": "number", "description": "rad"}},
                "required": ["position", "rotation"]
            },
            "safety": {
                "type": "object",
                "properties": {
                    "state": {"type": "string", "enum": ["ok", "avoiding", "decelerating", "halted", "collision"]},
                    "task_scale": {"type": "number"},
                    "obstacle": opt("string"),
                    "link": opt("string"),
                    "clearance": opt("number"),
                    "closing_speed": opt("number"),
                    "reason": opt("string")
                },
                "required": ["state", "task_scale"]
            },
            "joint_limit": {
                "type": "object",
                "description": "the joint closest to its position limit; absent without limits",
                "properties": {
                    "joint": {"type": "integer", "minimum": 0, "description": "index in q"},
                    "margin": {"type": "number", "description": "distance to the nearer limit, rad"},
                    "held": {"type": ["integer", "null"], "description": "joint whose stop cut the planned rate"}
                },
                "required": ["joint", "margin", "held"]
            }
        },
        "required": ["t", "step", "d_hat", "d_min", "k", "clearance", "alarm", "safety"]
    })
}

#[derive(Serialize)]
struct Stamp {
    sec: u32,
    nsec: u32,
}

#[derive(Serialize)]
struct Header<'a> {
    stamp: Stamp,
    frame_id: &'a str,
}

#[derive(Serialize)]
struct JointState<'a> {
    header: Header<'a>,
    name: JointNames<'static>,
    position: &'a [f64],
    velocity: &'a [f64],
    effort: [f64; 0],
}

#[derive(Serialize)]
struct Safety<'a> {
    t: f64,
    step: u64,
    d_hat: &'a IdMap<f64>,
    d_min: Option<f64>,
    k: f64,
    clearance: &'a IdMap<f64>,
    alarm: bool,
    alarm_reason: Option<&'a str>,
    sigma_min: f64,
    damping: f64,
    rate_scale: f64,
    ee_error: &'a EeError,
    safety: &'a SafetyFrame,
    #[serde(skip_serializing_if = "Option::is_none")]
    joint_limit: Option<JointLimitFrame>,
}

/// Session time `t` (s, finite, in [0, 1e9]) as a timestamp; 0 for anything else.
fn timestamp(t: f64) -> foxglove::messages::Timestamp {
    use foxglove::messages::Timestamp;
    if !(t.is_finite() && t >= 0.0 && t < f64::from(u32::MAX)) {
        return Timestamp::MIN;
    }
    let sec = t.floor();
    let nsec = ((t - sec) * 1e9).round().min(999_999_999.0);
    Timestamp::new_checked(sec as u32, nsec as u32).unwrap_or(Timestamp::MIN)
}

fn pose(spec: &PoseSpec) -> Pose {
    let p = spec.to_pose();
    let t = p.translation.vector;
    let q = p.rotation.coords; // [i, j, k, w]
    Pose {
        position: Some(Vector3 {
            x: t.x,
            y: t.y,
            z: t.z,
        }),
        orientation: Some(Quaternion {
            x: q[0],
            y: q[1],
            z: q[2],
            w: q[3],
        }),
    }
}

fn json_channel(
    ctx: &Arc<Context>,
    topic: String,
    schema_name: &str,
    schema: serde_json::Value,
) -> Result<Arc<RawChannel>, foxglove::FoxgloveError> {
    ChannelBuilder::new(topic)
        .context(ctx)
        .message_encoding("json")
        .schema(Schema::new(
            schema_name,
            "jsonschema",
            schema.to_string().into_bytes(),
        ))
        .build_raw()
}

impl SessionChannels {
    /// Advertises session `id`'s channels on `ctx`.
    pub fn new(ctx: &Arc<Context>, id: Uuid) -> Result<Self, foxglove::FoxgloveError> {
        let prefix = topic_prefix(id);
        let typed = |name: &str| ChannelBuilder::new(format!("{prefix}{name}")).context(ctx);
        Ok(Self {
            joint_states: json_channel(
                ctx,
                format!("{prefix}joint_states"),
                "nullspace.JointState",
                joint_state_schema(),
            )?,
            tf: typed("tf").build::<FrameTransforms>(),
            ee_pose: typed("ee_pose").build::<PoseInFrame>(),
            target_pose: typed("target_pose").build::<PoseInFrame>(),
            safety: json_channel(
                ctx,
                format!("{prefix}safety"),
                "nullspace.Safety",
                safety_schema(),
            )?,
            base: base_frame(id),
            ee: format!("{id}/ee"),
            target: format!("{id}/target"),
            obstacle_prefix: format!("{id}/obstacle/"),
        })
    }

    /// Whether any client subscribes to one of them.
    pub fn has_sinks(&self) -> bool {
        self.joint_states.has_sinks()
            || self.tf.has_sinks()
            || self.ee_pose.has_sinks()
            || self.target_pose.has_sinks()
            || self.safety.has_sinks()
    }

    /// Logs `frame` on every channel someone subscribes to.
    pub fn log(&self, frame: &Frame) {
        let stamp = timestamp(frame.t);
        let nanos = stamp.total_nanos();
        if self.joint_states.has_sinks() {
            let msg = JointState {
                header: Header {
                    stamp: Stamp {
                        sec: stamp.sec(),
                        nsec: stamp.nsec(),
                    },
                    frame_id: &self.base,
                },
                name: JointNames {
                    prefix: JOINT_PREFIX,
                    count: frame.q.len(),
                },
                position: &frame.q,
                velocity: &frame.qdot,
                effort: [],
            };
            self.log_json(&self.joint_states, &msg, nanos);
        }
        if self.tf.has_sinks() {
            let transform = |child: String, spec: &PoseSpec| {
                let p = pose(spec);
                FrameTransform {
                    timestamp: Some(stamp),
                    parent_frame_id: self.base.clone(),
                    child_frame_id: child,
                    translation: p.position,
                    rotation: p.orientation,
                }
            };
            let mut transforms = vec![
                transform(self.ee.clone(), &frame.ee),
                transform(self.target.clone(), &frame.target),
            ];
            for (oid, spec) in frame.obstacles.iter() {
                transforms.push(transform(format!("{}{oid}", self.obstacle_prefix), spec));
            }
            self.tf
                .log_with_time(&FrameTransforms { transforms }, nanos);
        }
        for (channel, spec) in [
            (&self.ee_pose, &frame.ee),
            (&self.target_pose, &frame.target),
        ] {
            if channel.has_sinks() {
                let msg = PoseInFrame {
                    timestamp: Some(stamp),
                    frame_id: self.base.clone(),
                    pose: Some(pose(spec)),
                };
                channel.log_with_time(&msg, nanos);
            }
        }
        if self.safety.has_sinks() {
            let msg = Safety {
                t: frame.t,
                step: frame.step,
                d_hat: &frame.d_hat,
                d_min: frame.d_min,
                k: frame.k,
                clearance: &frame.clearance,
                alarm: frame.alarm,
                alarm_reason: frame.alarm_reason.as_deref(),
                sigma_min: frame.sigma_min,
                damping: frame.damping,
                rate_scale: frame.rate_scale,
                ee_error: &frame.ee_error,
                safety: &frame.safety,
                joint_limit: frame.joint_limit,
            };
            self.log_json(&self.safety, &msg, nanos);
        }
    }

    fn log_json(&self, channel: &RawChannel, msg: &impl Serialize, nanos: u64) {
        match serde_json::to_vec(msg) {
            Ok(bytes) => channel.log_with_meta(
                &bytes,
                foxglove::PartialMetadata {
                    log_time: Some(nanos),
                },
            ),
            Err(e) => {
                tracing::warn!(topic = channel.topic(), error = %e, "foxglove: cannot encode")
            }
        }
    }

    /// Unadvertises every channel (clients get `unadvertise`; their subscriptions end).
    pub fn close(&self) {
        self.joint_states.close();
        self.tf.close();
        self.ee_pose.close();
        self.target_pose.close();
        self.safety.close();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamp_splits_seconds_and_nanoseconds() {
        let s = timestamp(12.25);
        assert_eq!((s.sec(), s.nsec()), (12, 250_000_000));
        assert_eq!(timestamp(-1.0).total_nanos(), 0);
        assert_eq!(timestamp(f64::NAN).total_nanos(), 0);
        // Rounding up to a whole second carries into the seconds, never past 999_999_999 ns.
        let s = timestamp(1.999_999_999_9);
        assert!(s.nsec() <= 999_999_999);
    }

    #[test]
    fn pose_keeps_the_quaternion() {
        let spec: PoseSpec = serde_json::from_value(serde_json::json!({
            "position": [1.0, 2.0, 3.0],
            "orientation": {"quaternion": {"w": 0.0, "x": 0.0, "y": 0.0, "z": 1.0}}
        }))
        .expect("pose");
        let p = pose(&spec);
        let v = p.position.expect("position");
        assert_eq!((v.x, v.y, v.z), (1.0, 2.0, 3.0));
        let q = p.orientation.expect("orientation");
        assert!(
            (q.z.abs() - 1.0).abs() < 1e-12 && q.w.abs() < 1e-12,
            "{q:?}"
        );
    }

    #[test]
    fn schemas_are_objects_with_their_titles() {
        assert_eq!(joint_state_schema()["title"], "nullspace.JointState");
        assert_eq!(safety_schema()["title"], "nullspace.Safety");
        assert_eq!(
            joint_state_schema()["required"],
            serde_json::json!(["header", "name", "position", "velocity", "effort"])
        );
    }
}
