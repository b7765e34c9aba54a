//! Request and response bodies of the REST API and the WebSocket protocol (docs/api.md).
//! Scenario, ObstacleSpec, TargetSpec, PlannerPatch, PoseSpec, TwistSpec and Frame are sim's
//! types, used as they are; every request body rejects unknown fields.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use uuid::Uuid;

use super::error::{ApiError, ErrorDetail};
use crate::sim::scenario::{MAX_JOINT_ANGLE, ObstacleSpec, PoseSpec, TargetSpec, TwistSpec};
use crate::sim::strict;
use crate::sim::trace::Summary;
use crate::sim::{Frame, PlannerPatch, Scenario};

/// Largest speed factor of a realtime session.
pub const MAX_SPEED_FACTOR: f64 = 100.0;
/// Most ticks in one step request.
pub const MAX_STEPS_PER_REQUEST: u32 = 100_000;

/// How a session advances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Mode {
    /// One tick every Δt of wall clock × speed.
    #[default]
    Realtime,
    /// Only on step requests.
    Lockstep,
}

/// Where a session is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum RunState {
    /// Ticking (realtime only).
    Playing,
    /// Not ticking (lockstep sessions are always paused until their duration is reached).
    Paused,
    /// The scenario's duration has been simulated (a lockstep session may step further).
    Finished,
}

fn default_speed() -> f64 {
    1.0
}

/// `POST /sessions`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct CreateSession {
    /// The scenario (as `nullspace simulate` reads it).
    pub scenario: Scenario,
    /// Default `realtime`.
    #[serde(default)]
    pub mode: Mode,
    /// Wall-clock speed factor in (0, 100]. Default 1.
    #[serde(default = "default_speed")]
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub speed: f64,
    /// Start paused (realtime). Default false.
    #[serde(default)]
    pub paused: bool,
}

impl CreateSession {
    /// Checks the speed and the scenario (paths from the body's root).
    pub fn validate(&self) -> Result<(), ApiError> {
        check_speed(self.speed, "speed")?;
        self.scenario
            .validate()
            .map_err(|e| ApiError::from_validation(e, "scenario"))
    }
}

/// Checks a speed factor.
pub fn check_speed(speed: f64, field: &str) -> Result<(), ApiError> {
    if speed.is_finite() && speed > 0.0 && speed <= MAX_SPEED_FACTOR {
        Ok(())
    } else {
        Err(ApiError::invalid(
            field,
            format!("must be in (0, {MAX_SPEED_FACTOR}], got {speed}"),
        ))
    }
}

/// A session: configuration, state and latest frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct Session {
    /// UUID v4.
    pub id: Uuid,
    /// The scenario's name ("demo" for the demo session).
    pub name: String,
    /// Realtime or lockstep.
    pub mode: Mode,
    /// Playing, paused or finished.
    pub state: RunState,
    /// Speed factor.
    pub speed: f64,
    /// Session time of the next tick, s.
    pub t: f64,
    /// Ticks taken.
    pub steps: u64,
    /// WebSocket subscribers now.
    pub subscribers: u32,
    /// The current configuration, with every applied update.
    pub scenario: Scenario,
    /// Key point names, in the order of `Frame.key_points`.
    pub key_points: Vec<String>,
    /// Link segment names (O-S, S-E1, E1-E2, E2-W, W-T): `Frame.link_points` consecutive pairs.
    pub links: Vec<String>,
    /// The latest frame (null before the first tick).
    pub frame: Option<Frame>,
}

/// A session without its scenario and frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SessionSummary {
    /// UUID v4.
    pub id: Uuid,
    /// Name.
    pub name: String,
    /// Realtime or lockstep.
    pub mode: Mode,
    /// Playing, paused or finished.
    pub state: RunState,
    /// Speed factor.
    pub speed: f64,
    /// Session time, s.
    pub t: f64,
    /// Ticks taken.
    pub steps: u64,
    /// WebSocket subscribers now.
    pub subscribers: u32,
    /// Key point names.
    pub key_points: Vec<String>,
    /// Link segment names.
    pub links: Vec<String>,
}

/// `GET /sessions`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SessionList {
    /// In creation order.
    pub sessions: Vec<SessionSummary>,
}

/// A control action.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum Action {
    /// Start ticking (realtime).
    Play,
    /// Stop ticking.
    Pause,
    /// Back to t = 0 with the current configuration (updates kept), paused.
    Reset,
}

/// `POST /sessions/{id}/control`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ControlRequest {
    /// What to do.
    pub action: Action,
    /// A new speed factor, (0, 100].
    #[serde(default)]
    #[schema(exclusive_minimum = 0.0, maximum = 100.0)]
    pub speed: Option<f64>,
}

/// `POST /sessions/{id}/step`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct StepRequest {
    /// Ticks to take, 1..=100000.
    #[schema(minimum = 1, maximum = 100000)]
    pub steps: u32,
}

/// Checks a step count.
pub fn check_steps(steps: u32, field: &str) -> Result<(), ApiError> {
    if (1..=MAX_STEPS_PER_REQUEST).contains(&steps) {
        Ok(())
    } else {
        Err(ApiError::invalid(
            field,
            format!("must be in 1..={MAX_STEPS_PER_REQUEST}, got {steps}"),
        ))
    }
}

/// The answer of a step request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct StepResponse {
    /// The last frame.
    pub frame: Frame,
}

/// An obstacle as it is now configured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ObstacleResponse {
    /// The spec (pose and motion as last given).
    pub obstacle: ObstacleSpec,
}

/// `PATCH …/obstacles/{oid}`: a new pose and/or twist, at session time `t`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct ObstaclePatch {
    /// The pose at `t` (a pose without a twist estimates the twist from the previous pose).
    #[serde(default)]
    pub pose: Option<PoseSpec>,
    /// A constant twist from now on.
    #[serde(default)]
    pub twist: Option<TwistSpec>,
    /// Session time of the pose, s, in [0, 1e9] (default: the session's current time).
    #[serde(default)]
    #[schema(minimum = 0.0, maximum = 1e9)]
    pub t: Option<f64>,
}

/// `PUT /sessions/{id}/joints`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JointsRequest {
    /// Measured Θ, rad, used from the next tick; each within ±100.
    #[schema(schema_with = joint_angles)]
    pub q: [f64; 7],
}

/// Seven joint angles, each within ±[`MAX_JOINT_ANGLE`] rad (what the server checks).
fn joint_angles() -> utoipa::openapi::schema::Array {
    use utoipa::openapi::schema::{ArrayBuilder, KnownFormat, ObjectBuilder, SchemaFormat, Type};
    let angle = ObjectBuilder::new()
        .schema_type(Type::Number)
        .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double)))
        .minimum(Some(-MAX_JOINT_ANGLE))
        .maximum(Some(MAX_JOINT_ANGLE));
    ArrayBuilder::new()
        .items(angle)
        .min_items(Some(7))
        .max_items(Some(7))
        .description(Some(
            "Measured Θ, rad, used from the next tick; each within ±100.",
        ))
        .build()
}

/// An empty object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
pub struct Empty {}

/// `POST /simulate`.
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SimulateResponse {
    /// The run's summary.
    pub summary: Summary,
    /// Every frame.
    pub frames: Vec<Frame>,
}

/// One built-in example.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct ExampleInfo {
    /// File name without `.json`, unique across groups: `GET /examples/{name}` fetches it.
    pub name: String,
    /// The scenario's `name`.
    pub title: String,
    /// The scenario's `description`, whole; absent when it has none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub description: Option<String>,
    /// The subfolder of `api/examples/` the file is in (`adversarial`); absent for the top level.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub group: Option<String>,
}

/// `GET /examples`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct ExampleList {
    /// The top level first, then each group; sorted by name within each.
    pub examples: Vec<ExampleInfo>,
}

/// `GET /healthz`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct Health {
    /// `ok`.
    pub status: String,
}

/// Client → server WebSocket messages (the same updates as REST).
// Deserialize: see `impl Tagged` below, so that every field keeps its JSON path in errors, and a
// field of another type (`{"type": "pause", "speed": 2}`) is refused rather than dropped.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum ClientMessage {
    /// Every k-th frame.
    Subscribe {
        /// k in 1..=1000000; default 1.
        every: u32,
    },
    /// Start ticking.
    Play,
    /// Stop ticking.
    Pause,
    /// Back to t = 0.
    Reset,
    /// A new speed factor.
    Speed {
        /// (0, 100].
        speed: f64,
    },
    /// Take ticks (lockstep or paused).
    Step {
        /// 1..=100000.
        steps: u32,
    },
    /// Add or replace an obstacle.
    ObstaclePut {
        /// The obstacle's id.
        id: String,
        /// The spec (its `id` may be omitted).
        obstacle: serde_json::Value,
    },
    /// Change an obstacle's pose and/or twist.
    ObstaclePatch {
        /// The obstacle's id.
        id: String,
        /// New pose.
        pose: Option<PoseSpec>,
        /// New twist.
        twist: Option<TwistSpec>,
        /// Session time of the pose.
        t: Option<f64>,
    },
    /// Remove an obstacle.
    ObstacleDelete {
        /// The obstacle's id.
        id: String,
    },
    /// Replace the target.
    Target {
        /// The new target.
        target: TargetSpec,
    },
    /// Change planner settings.
    Planner {
        /// The patch.
        planner: PlannerPatch,
    },
    /// Measured joint angles.
    Joints {
        /// Θ, rad.
        q: [f64; 7],
    },
}

/// The `type` of a [`ClientMessage`] (names in [`CLIENT_MESSAGE_TYPES`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ClientMessageKind {
    /// [`ClientMessage::Subscribe`].
    Subscribe,
    /// [`ClientMessage::Play`].
    Play,
    /// [`ClientMessage::Pause`].
    Pause,
    /// [`ClientMessage::Reset`].
    Reset,
    /// [`ClientMessage::Speed`].
    Speed,
    /// [`ClientMessage::Step`].
    Step,
    /// [`ClientMessage::ObstaclePut`].
    ObstaclePut,
    /// [`ClientMessage::ObstaclePatch`].
    ObstaclePatch,
    /// [`ClientMessage::ObstacleDelete`].
    ObstacleDelete,
    /// [`ClientMessage::Target`].
    Target,
    /// [`ClientMessage::Planner`].
    Planner,
    /// [`ClientMessage::Joints`].
    Joints,
}

/// Every field of every [`ClientMessage`], as read.
#[derive(Debug, Default)]
pub struct ClientMessageFields {
    every: Option<u32>,
    speed: Option<f64>,
    steps: Option<u32>,
    id: Option<String>,
    obstacle: Option<serde_json::Value>,
    pose: Option<PoseSpec>,
    twist: Option<TwistSpec>,
    t: Option<f64>,
    target: Option<TargetSpec>,
    planner: Option<PlannerPatch>,
    q: Option<[f64; 7]>,
}

impl strict::Tagged for ClientMessage {
    type Kind = ClientMessageKind;
    type Fields = ClientMessageFields;
    const FIELDS: &'static [&'static str] = &[
        "every", "speed", "steps", "id", "obstacle", "pose", "twist", "t", "target", "planner", "q",
    ];
    const EXPECTING: &'static str = "a client message";

    fn kind_name(kind: ClientMessageKind) -> &'static str {
        CLIENT_MESSAGE_TYPES[kind as usize]
    }

    fn takes(kind: ClientMessageKind) -> &'static [&'static str] {
        use ClientMessageKind as K;
        match kind {
            K::Subscribe => &["every"],
            K::Play | K::Pause | K::Reset => &[],
            K::Speed => &["speed"],
            K::Step => &["steps"],
            K::ObstaclePut => &["id", "obstacle"],
            K::ObstaclePatch => &["id", "pose", "twist", "t"],
            K::ObstacleDelete => &["id"],
            K::Target => &["target"],
            K::Planner => &["planner"],
            K::Joints => &["q"],
        }
    }

    fn read<'de, A: serde::de::MapAccess<'de>>(
        f: &mut ClientMessageFields,
        i: usize,
        map: &mut A,
    ) -> Result<(), A::Error> {
        // The optional fields of obstacle_patch take null for "not given", as REST's PATCH does.
        match i {
            0 => f.every = Some(map.next_value()?),
            1 => f.speed = Some(map.next_value()?),
            2 => f.steps = Some(map.next_value()?),
            3 => f.id = Some(map.next_value()?),
            4 => f.obstacle = Some(map.next_value()?),
            5 => f.pose = map.next_value()?,
            6 => f.twist = map.next_value()?,
            7 => f.t = map.next_value()?,
            8 => f.target = Some(map.next_value()?),
            9 => f.planner = Some(map.next_value()?),
            _ => f.q = Some(map.next_value()?),
        }
        Ok(())
    }

    fn build<E: serde::de::Error>(
        kind: ClientMessageKind,
        f: ClientMessageFields,
    ) -> Result<Self, E> {
        use ClientMessageKind as K;
        use strict::required as req;
        Ok(match kind {
            K::Subscribe => ClientMessage::Subscribe {
                every: f.every.unwrap_or(1),
            },
            K::Play => ClientMessage::Play,
            K::Pause => ClientMessage::Pause,
            K::Reset => ClientMessage::Reset,
            K::Speed => ClientMessage::Speed {
                speed: req(f.speed, "speed")?,
            },
            K::Step => ClientMessage::Step {
                steps: req(f.steps, "steps")?,
            },
            K::ObstaclePut => ClientMessage::ObstaclePut {
                id: req(f.id, "id")?,
                obstacle: req(f.obstacle, "obstacle")?,
            },
            K::ObstaclePatch => ClientMessage::ObstaclePatch {
                id: req(f.id, "id")?,
                pose: f.pose,
                twist: f.twist,
                t: f.t,
            },
            K::ObstacleDelete => ClientMessage::ObstacleDelete {
                id: req(f.id, "id")?,
            },
            K::Target => ClientMessage::Target {
                target: req(f.target, "target")?,
            },
            K::Planner => ClientMessage::Planner {
                planner: req(f.planner, "planner")?,
            },
            K::Joints => ClientMessage::Joints { q: req(f.q, "q")? },
        })
    }
}

impl<'de> Deserialize<'de> for ClientMessage {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        strict::deserialize_tagged(deserializer)
    }
}

/// The `type` tags of [`ClientMessage`] (checked against `api/asyncapi.yaml` by a test).
pub const CLIENT_MESSAGE_TYPES: [&str; 12] = [
    "subscribe",
    "play",
    "pause",
    "reset",
    "speed",
    "step",
    "obstacle_put",
    "obstacle_patch",
    "obstacle_delete",
    "target",
    "planner",
    "joints",
];

/// Server → client message types (`hello`, `frame`, `event`, `lagged`, `error`).
pub const SERVER_MESSAGE_TYPES: [&str; 5] = ["hello", "frame", "event", "lagged", "error"];

/// Events a subscriber may receive.
pub const EVENT_KINDS: [&str; 7] = [
    "alarm_raised",
    "alarm_cleared",
    "state_changed",
    "session_deleted",
    "settings_changed",
    "obstacles_changed",
    "target_changed",
];

/// `{"type": "error", "error": …}` — for a bad client message.
#[derive(Debug, Clone, Serialize)]
pub struct ErrorMessage<'a> {
    /// Always `error`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The error.
    pub error: &'a ErrorDetail,
}

/// `{"type": "hello", "session": …}`.
#[derive(Debug, Clone, Serialize)]
pub struct HelloMessage<'a> {
    /// Always `hello`.
    #[serde(rename = "type")]
    pub kind: &'static str,
    /// The session as it is.
    pub session: &'a Session,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::strict::Tagged;

    #[test]
    fn kind_names_are_the_message_types() {
        for name in CLIENT_MESSAGE_TYPES {
            let kind: ClientMessageKind = serde_json::from_value(name.into()).unwrap();
            assert_eq!(ClientMessage::kind_name(kind), name);
            for field in ClientMessage::takes(kind) {
                assert!(ClientMessage::FIELDS.contains(field), "{name}: {field}");
            }
        }
    }
}
