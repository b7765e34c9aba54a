//! Request and response bodies of the REST API (docs/api.md); the WebSocket's own messages are
//! in [`super::messages`], its events in [`super::events`].
//! Scenario, ObstacleSpec, TargetSpec, PlannerPatch, PoseSpec, TwistSpec and Frame are sim's
//! types, used as they are; every request body rejects unknown fields.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;
use uuid::Uuid;

use super::error::ApiError;
use crate::sim::implicit::ObstacleImplicit;
use crate::sim::scenario::{
    MAX_JOINT_ANGLE, MAX_JOINTS, MIN_JOINTS, ObstacleSpec, PoseSpec, TwistSpec,
};
use crate::sim::trace::Summary;
use crate::sim::{Frame, IdMap, Scenario};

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
    /// The estimate of the memory it holds once its history is full, bytes: what it reserves
    /// under the memory budget (docs/server.md "Memory budget").
    pub memory_bytes: u64,
    /// The current configuration, with every applied update.
    pub scenario: Scenario,
    /// Per obstacle id (scenario order), the implicit surfaces the planner evaluates under the
    /// envelope in force, one per primitive; derived, so no request takes it.
    #[schema(value_type = std::collections::HashMap<String, ObstacleImplicit>)]
    pub implicits: IdMap<ObstacleImplicit>,
    /// Key point names, in the order of `Frame.key_points`.
    pub key_points: Vec<String>,
    /// Link segment names (O-S, S-E1, E1-E2, E2-W, W-T): `Frame.link_points` consecutive pairs.
    pub links: Vec<String>,
    /// The capsule radius of each link segment, m (`arm.link_radii`, or a URDF arm's capsules).
    pub link_radii: Vec<f64>,
    /// The latest frame (null before the first tick).
    pub frame: Option<Frame>,
    /// The step request under way, if any (absent when none is).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stepping: Option<StepProgress>,
}

/// How far the step request under way is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct StepProgress {
    /// Ticks it has taken.
    pub taken: u32,
    /// Ticks it asked for.
    pub requested: u32,
    /// Step requests waiting behind it (each runs after the one before, as sent).
    pub queued: u32,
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
    /// Its reservation under the memory budget, bytes (as `Session.memory_bytes`).
    pub memory_bytes: u64,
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
    /// Ticks taken: `requested`, unless the request was stopped.
    pub taken: u32,
    /// Ticks asked for.
    pub requested: u32,
    /// Why it ended before `requested` ticks (null when it took them all).
    pub stopped: Option<StepStopped>,
}

/// What ended a step request early.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
#[serde(rename_all = "snake_case")]
pub enum StepStopped {
    /// `POST /sessions/{id}/step/cancel`.
    Cancelled,
    /// A pause.
    Paused,
    /// A reset (the frame is the last before it).
    Reset,
    /// The session was deleted (the frame is its last).
    Deleted,
    /// The server is shutting down.
    Shutdown,
}

/// The answer of `POST /sessions/{id}/step/cancel`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, ToSchema)]
pub struct StepCancelResponse {
    /// Step requests stopped (the one under way and those waiting; 0 when there was none).
    pub cancelled: u32,
    /// Ticks they had taken.
    pub taken: u32,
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
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields)]
pub struct JointsRequest {
    /// Measured Θ, rad, one per joint of the session's arm, used from the next tick; each
    /// within ±100.
    #[schema(schema_with = joint_angles)]
    pub q: Vec<f64>,
}

/// One angle per joint (6 to 12), each within ±[`MAX_JOINT_ANGLE`] rad (what the server checks;
/// the count must be the session's arm's).
fn joint_angles() -> utoipa::openapi::schema::Array {
    use utoipa::openapi::schema::{ArrayBuilder, KnownFormat, ObjectBuilder, SchemaFormat, Type};
    let angle = ObjectBuilder::new()
        .schema_type(Type::Number)
        .format(Some(SchemaFormat::KnownFormat(KnownFormat::Double)))
        .minimum(Some(-MAX_JOINT_ANGLE))
        .maximum(Some(MAX_JOINT_ANGLE));
    ArrayBuilder::new()
        .items(angle)
        .min_items(Some(MIN_JOINTS))
        .max_items(Some(MAX_JOINTS))
        .description(Some(
            "Measured Θ, rad, one per joint of the session's arm, used from the next tick; \
             each within ±100.",
        ))
        .build()
}

/// An empty object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, ToSchema)]
pub struct Empty {}

/// `POST /simulate` (streamed: the frames come first, the summary last).
#[derive(Debug, Clone, PartialEq, Serialize, ToSchema)]
pub struct SimulateResponse {
    /// The run's summary.
    pub summary: Summary,
    /// Every frame.
    pub frames: Vec<Frame>,
}

/// The first line of a `POST /simulate` answer in JSON Lines (`{"header": …}`): what the
/// Frame lines after it hold.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SimulateHeader {
    /// The scenario's name.
    pub name: String,
    /// Ticks the run takes (Frame lines that follow).
    pub steps: u64,
    /// Control period, s.
    pub dt: f64,
    /// Key point names, in the order of `Frame.key_points`.
    pub key_points: Vec<String>,
    /// Link segment names: `Frame.link_points` consecutive pairs.
    pub links: Vec<String>,
}

/// `POST /implicits`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct ImplicitsResponse {
    /// As `Session.implicits`: per obstacle id (scenario order), one per primitive.
    #[schema(value_type = std::collections::HashMap<String, ObstacleImplicit>)]
    pub implicits: IdMap<ObstacleImplicit>,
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
