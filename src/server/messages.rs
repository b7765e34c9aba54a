//! The WebSocket's own messages (api/asyncapi.yaml): what a client sends, parsed strictly
//! (every field keeps its JSON path in errors), and the envelopes of what the server sends
//! besides frames and events ([`super::events`]).

use serde::{Deserialize, Serialize};

use super::command::Update;
use super::error::ErrorDetail;
use super::types::Session;
use crate::sim::PlannerPatch;
use crate::sim::scenario::{PoseSpec, TargetSpec, TwistSpec};
use crate::sim::strict;

/// Client → server WebSocket messages: the stream's own (`subscribe`), the controls, and the
/// same updates as REST as the [`Update`] they are (an `obstacle_put` keeps the spec as raw
/// JSON beside its id, as `PUT …/obstacles/{oid}` does, until `ws::parse_client_message`).
// Deserialize: see `impl Tagged` below, so that every field keeps its JSON path in errors, and a
// field of another type (`{"type": "pause", "speed": 2}`) is refused rather than dropped.
#[derive(Debug, Clone, PartialEq)]
pub enum ClientMessage {
    /// Every k-th frame.
    Subscribe {
        /// k in 1..=1000000; default 1.
        every: u32,
        /// The Frame members to send (`t` always); every member when absent.
        fields: Option<Vec<String>>,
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
    /// `obstacle_patch`, `obstacle_delete`, `target`, `planner`, `joints`.
    Update(Update),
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
    /// [`Update::ObstaclePatch`].
    ObstaclePatch,
    /// [`Update::ObstacleDelete`].
    ObstacleDelete,
    /// [`Update::Target`].
    Target,
    /// [`Update::Planner`].
    Planner,
    /// [`Update::Joints`].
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
    q: Option<Vec<f64>>,
    fields: Option<Vec<String>>,
}

impl strict::Tagged for ClientMessage {
    type Kind = ClientMessageKind;
    type Fields = ClientMessageFields;
    const FIELDS: &'static [&'static str] = &[
        "every", "speed", "steps", "id", "obstacle", "pose", "twist", "t", "target", "planner",
        "q", "fields",
    ];
    const EXPECTING: &'static str = "a client message";

    fn kind_name(kind: ClientMessageKind) -> &'static str {
        CLIENT_MESSAGE_TYPES[kind as usize]
    }

    fn takes(kind: ClientMessageKind) -> &'static [&'static str] {
        use ClientMessageKind as K;
        match kind {
            K::Subscribe => &["every", "fields"],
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
            10 => f.q = Some(map.next_value()?),
            _ => f.fields = Some(map.next_value()?),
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
                fields: f.fields,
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
            K::ObstaclePatch => ClientMessage::Update(Update::ObstaclePatch {
                id: req(f.id, "id")?,
                pose: f.pose,
                twist: f.twist,
                t: f.t,
            }),
            K::ObstacleDelete => ClientMessage::Update(Update::ObstacleDelete {
                id: req(f.id, "id")?,
            }),
            K::Target => ClientMessage::Update(Update::Target {
                target: req(f.target, "target")?,
            }),
            K::Planner => ClientMessage::Update(Update::Planner {
                planner: req(f.planner, "planner")?,
            }),
            K::Joints => ClientMessage::Update(Update::Joints { q: req(f.q, "q")? }),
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
