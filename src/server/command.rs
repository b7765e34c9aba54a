//! The one vocabulary of what a client asks of a session, whichever way it comes in.
//!
//! - [`Update`]: a change to a session's configuration. REST routes, WebSocket messages, the
//!   rosbridge and Foxglove bridges all build one; the session actor resolves it
//!   ([`Core::resolve`](super::replay::Core::resolve)), the store logs it as it is serialised
//!   here (`{"kind": "obstacle_patch", …}`, format 2), and [`Core::apply`](super::replay::Core::apply)
//!   applies it live and on rebuild alike. A new mutation is a variant here and an arm in `apply`.
//! - [`Op`]: what a handler asks of a session task: an [`Update`], or play/pause/reset, speed,
//!   step, and the queries that change nothing.
//!
//! The wire shapes that differ stay adapters of their own: the WebSocket's strict
//! `ClientMessage` (tagged by `type`, an obstacle's spec as raw JSON beside its id) converts into
//! an [`Op`] in `ws::parse_client_message`.
//!
//! A leaf module: it uses only types, errors and sim's specs.

use serde::{Deserialize, Serialize};

use super::error::{ApiError, parse_json};
use super::history::SessionHistory;
use super::types::{Action, ObstaclePatch, Session, StepCancelResponse, StepResponse};
use crate::sim::PlannerPatch;
use crate::sim::scenario::{ObstacleSpec, PoseSpec, TargetSpec, TwistSpec};

/// A change a client makes to a session's configuration; what the store logs and a rebuild
/// replays.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Update {
    /// Add or replace an obstacle.
    ObstaclePut {
        /// The spec (validated when resolved).
        obstacle: ObstacleSpec,
    },
    /// New pose and/or twist. As logged, resolved: `t` given, and a twist estimated from the
    /// previous pose update when only a pose was sent.
    ObstaclePatch {
        /// Obstacle id.
        id: String,
        /// New pose.
        pose: Option<PoseSpec>,
        /// New twist.
        twist: Option<TwistSpec>,
        /// Session time of the pose, s (default: the session's time when it is resolved).
        t: Option<f64>,
    },
    /// Remove an obstacle.
    ObstacleDelete {
        /// Obstacle id.
        id: String,
    },
    /// Replace the target.
    Target {
        /// The new target.
        target: TargetSpec,
    },
    /// Planner settings.
    Planner {
        /// The patch.
        planner: PlannerPatch,
    },
    /// Measured joints.
    Joints {
        /// Θ, rad, one per joint.
        q: Vec<f64>,
    },
}

impl Update {
    /// The patch of obstacle `id` as a REST body gives it.
    pub fn patch(id: impl Into<String>, patch: ObstaclePatch) -> Self {
        Self::ObstaclePatch {
            id: id.into(),
            pose: patch.pose,
            twist: patch.twist,
            t: patch.t,
        }
    }

    /// The field of the message an error of this update is under, as the WebSocket names it
    /// (`obstacle.…`, `target.…`, `planner.…`; the others' fields are at the top).
    pub fn field(&self) -> &'static str {
        match self {
            Self::ObstaclePut { .. } => "obstacle",
            Self::Target { .. } => "target",
            Self::Planner { .. } => "planner",
            _ => "",
        }
    }
}

/// What a handler asks of a session task.
#[derive(Debug)]
pub enum Op {
    /// The session as it is.
    Get,
    /// Play, pause or reset; maybe a new speed.
    Control {
        /// The action.
        action: Action,
        /// New speed factor.
        speed: Option<f64>,
    },
    /// Only change the speed.
    Speed(f64),
    /// Take ticks: queued behind a step request under way, taken a few ms of computing at a
    /// time with the other commands answered in between.
    Step(u32),
    /// Stop the step requests under way and waiting (each answers what it took).
    StepCancel,
    /// Change the configuration (validated, logged, then applied).
    Update(Update),
    /// The kept frame history.
    History,
    /// Delete the session (subscribers get `session_deleted`).
    Delete,
    /// Record progress and stop (server shutdown).
    Shutdown,
}

impl From<Update> for Op {
    fn from(u: Update) -> Self {
        Op::Update(u)
    }
}

/// A session task's answer.
#[derive(Debug)]
pub enum Reply {
    /// The session.
    Session(Box<Session>),
    /// The answer of a step request.
    Step(Box<StepResponse>),
    /// The answer of a cancel.
    StepCancelled(StepCancelResponse),
    /// An obstacle after PUT (`created`) or PATCH.
    Obstacle {
        /// Whether PUT added it.
        created: bool,
        /// Its spec now.
        spec: Box<ObstacleSpec>,
    },
    /// The kept frame history.
    History(Box<SessionHistory>),
    /// Done, nothing to return.
    Done,
}

/// An ObstacleSpec from a JSON value whose `id` may be omitted (if present it must equal `id`):
/// the body of `PUT …/obstacles/{oid}` and the `obstacle` of an `obstacle_put` message.
pub fn obstacle_from_value(
    id: &str,
    mut value: serde_json::Value,
) -> Result<ObstacleSpec, ApiError> {
    let Some(obj) = value.as_object_mut() else {
        return Err(ApiError::invalid("", "an obstacle must be a JSON object"));
    };
    match obj.get("id") {
        None => {
            obj.insert("id".into(), serde_json::Value::String(id.to_string()));
        }
        Some(serde_json::Value::String(s)) if s == id => {}
        Some(_) => {
            return Err(ApiError::invalid(
                "id",
                format!("must equal the id of the path ({id:?}) or be omitted"),
            ));
        }
    }
    let text = serde_json::to_vec(&value).map_err(|_| ApiError::Internal)?;
    parse_json(&text)
}
