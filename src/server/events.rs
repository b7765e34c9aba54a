//! What a session tells its subscribers: the typed [`Event`], sent as an `event` message of the
//! stream, and the JSON Schemas of that message for `api/asyncapi.yaml`.
//!
//! The committed AsyncAPI document holds [`asyncapi_schemas`] between two marker comments;
//! `tests/server_openapi.rs` fails when they differ from what this module generates
//! (`UPDATE_ASYNCAPI=1 cargo test --test server_openapi` rewrites them). Types the OpenAPI
//! document already describes (Frame's `ActivePoint`, `RunState`, `PlannerPatch`) are referred
//! to there, as the document's other messages do.
//!
//! A leaf module: it uses only types and sim's specs.

use schemars::generate::SchemaSettings;
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use serde::Serialize;

use super::types::RunState;
use crate::sim::PlannerPatch;
use crate::sim::frame::ActivePoint;

/// Something that changed in a session, with its detail.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[serde(tag = "event", content = "detail", rename_all = "snake_case")]
pub enum Event {
    /// The alarm (clearance below the envelope) went on, at this tick.
    #[schemars(title = "AlarmRaisedEvent")]
    AlarmRaised(AlarmDetail),
    /// The alarm went off, at this tick.
    #[schemars(title = "AlarmClearedEvent")]
    AlarmCleared(AlarmDetail),
    /// Played, paused, finished, reset, or a new speed.
    #[schemars(title = "StateChangedEvent")]
    StateChanged(StateChangedDetail),
    /// The session was deleted; the socket closes after this event (1000).
    #[schemars(title = "SessionDeletedEvent")]
    SessionDeleted(SessionDeletedDetail),
    /// Planner settings changed: the patch as sent.
    #[schemars(title = "SettingsChangedEvent")]
    SettingsChanged(#[schemars(schema_with = "planner_patch")] PlannerPatch),
    /// An obstacle was added, replaced, patched or removed.
    #[schemars(title = "ObstaclesChangedEvent")]
    ObstaclesChanged(ObstaclesChangedDetail),
    /// The target was replaced.
    #[schemars(title = "TargetChangedEvent")]
    TargetChanged(TargetChangedDetail),
    /// A realtime tick started more than a period behind its schedule, the first of an
    /// overrun (the session computes slower than it plays); `overrun_ended` follows.
    #[schemars(title = "OverrunStartedEvent")]
    OverrunStarted(OverrunDetail),
    /// The ticks have been on schedule for a second again (or the session stopped playing).
    #[schemars(title = "OverrunEndedEvent")]
    OverrunEnded(OverrunDetail),
    /// How far a step request is (every 100 ms of its computing); its answer ends it.
    #[schemars(title = "StepProgressEvent")]
    StepProgress(StepProgressDetail),
}

/// `overrun_started`, `overrun_ended`: an overrun so far (at its start: its first tick).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct OverrunDetail {
    /// The frame's step: the first overrun tick's, or the last tick's at the end.
    pub step: u64,
    /// The period a tick may start late by, s: max(Δt/speed, 1 ms).
    pub period: f64,
    /// The largest lateness of a tick in the overrun (`Frame.late`), s.
    pub max_late: f64,
    /// Ticks that started more than `period` late.
    pub ticks: u64,
    /// Ticks the clock dropped (not taken) in it, as the catch-up limit gave them up.
    pub dropped: u64,
}

/// `step_progress`: a step request under way.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
pub struct StepProgressDetail {
    /// The current frame's step.
    pub step: u64,
    /// Ticks the request has taken.
    pub taken: u32,
    /// Ticks it asked for.
    pub requested: u32,
}

/// `alarm_raised`, `alarm_cleared`: the tick where the alarm changed.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct AlarmDetail {
    /// The frame's step.
    pub step: u64,
    /// The frame's least clearance, m (null without obstacles).
    pub d_min: Option<f64>,
    /// The frame's active pair (null without obstacles).
    #[serde(default)]
    #[schemars(schema_with = "active_point")]
    pub active: Option<ActivePoint>,
}

/// `state_changed`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, JsonSchema)]
pub struct StateChangedDetail {
    /// The state now.
    #[schemars(schema_with = "run_state")]
    pub state: RunState,
    /// The speed factor now.
    pub speed: f64,
    /// Present (true) only when the session was reset to t = 0.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub reset: bool,
}

/// `session_deleted`.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct SessionDeletedDetail {
    /// The session's id.
    pub id: String,
}

/// `obstacles_changed`.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
pub struct ObstaclesChangedDetail {
    /// The obstacle's id.
    pub id: String,
    /// What happened to it.
    pub change: ObstacleChange,
}

/// What happened to an obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ObstacleChange {
    /// PUT of a new id.
    Added,
    /// PUT of an existing id.
    Replaced,
    /// PATCH.
    Patched,
    /// DELETE.
    Removed,
}

/// `target_changed`: no detail (`{}`); the session has the new target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
pub struct TargetChangedDetail {}

/// `{"type": "event", "event": …, "t": …, "detail": …}`.
#[derive(Debug, Clone, PartialEq, Serialize, JsonSchema)]
#[schemars(title = "EventMessage")]
pub struct EventMessage {
    /// Always `event`.
    #[serde(rename = "type")]
    #[schemars(schema_with = "event_tag")]
    pub kind: EventTag,
    /// Session time, s.
    pub t: f64,
    /// The event and its detail.
    #[serde(flatten)]
    pub event: Event,
}

/// The `type` of an [`EventMessage`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum EventTag {
    /// `event`.
    Event,
}

impl EventMessage {
    /// The message at session time `t`.
    pub fn new(t: f64, event: Event) -> Self {
        Self {
            kind: EventTag::Event,
            t,
            event,
        }
    }

    /// The message as sent: keys in alphabetical order at every level (as the `json!` values
    /// before this type were), so the bytes are what subscribers always got.
    pub fn to_json(&self) -> String {
        serde_json::to_value(self)
            .map(|v| v.to_string())
            .unwrap_or_default()
    }
}

fn openapi_ref(name: &str) -> Schema {
    json_schema!({"$ref": format!("openapi.json#/components/schemas/{name}")})
}

fn event_tag(_: &mut SchemaGenerator) -> Schema {
    json_schema!({"const": "event"})
}

fn planner_patch(_: &mut SchemaGenerator) -> Schema {
    openapi_ref("PlannerPatch")
}

fn run_state(_: &mut SchemaGenerator) -> Schema {
    openapi_ref("RunState")
}

fn active_point(_: &mut SchemaGenerator) -> Schema {
    json_schema!({"oneOf": [openapi_ref("ActivePoint"), {"type": "null"}]})
}

/// Where the schemas of the AsyncAPI document live.
const COMPONENTS: &str = "/components/schemas";

/// The schemas of the `event` message, by name, as `api/asyncapi.yaml` holds them under
/// `components/schemas`: `EventMessage` and the types it refers to.
pub fn asyncapi_schemas() -> serde_json::Map<String, serde_json::Value> {
    let generator = SchemaSettings::draft07()
        .with(|s| {
            s.definitions_path = COMPONENTS.into();
            s.meta_schema = None;
        })
        .into_generator();
    let root = generator.into_root_schema_for::<EventMessage>();
    let mut root = root.to_value();
    let mut out = serde_json::Map::new();
    if let Some(defs) = root.pointer_mut(COMPONENTS).and_then(|d| d.as_object_mut()) {
        out.append(defs);
    }
    if let Some(obj) = root.as_object_mut() {
        obj.remove("components");
    }
    out.insert("EventMessage".into(), root);
    // Every named schema titled, for model generators (api/asyncapi.yaml names them all).
    for (name, schema) in &mut out {
        if let Some(obj) = schema.as_object_mut() {
            obj.entry("title")
                .or_insert_with(|| serde_json::Value::String(name.clone()));
        }
    }
    out
}

/// The names of every [`Event`], from its schema (nothing kept by hand).
pub fn event_kinds() -> Vec<String> {
    let schemas = asyncapi_schemas();
    let mut kinds = Vec::new();
    collect_consts(&schemas["EventMessage"], "event", &mut kinds);
    kinds
}

fn collect_consts(v: &serde_json::Value, key: &str, out: &mut Vec<String>) {
    match v {
        serde_json::Value::Object(map) => {
            if let Some(c) = map
                .get("properties")
                .and_then(|p| p.get(key))
                .and_then(|p| p.get("const"))
                .and_then(|c| c.as_str())
            {
                out.push(c.to_string());
            }
            for (k, v) in map {
                if k != "properties" {
                    collect_consts(v, key, out);
                }
            }
        }
        serde_json::Value::Array(items) => items.iter().for_each(|v| collect_consts(v, key, out)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bytes_are_those_of_the_json_values_before() {
        let m = EventMessage::new(
            1.5,
            Event::ObstaclesChanged(ObstaclesChangedDetail {
                id: "ball".into(),
                change: ObstacleChange::Patched,
            }),
        );
        let old = serde_json::json!({
            "type": "event", "event": "obstacles_changed", "t": 1.5,
            "detail": {"id": "ball", "change": "patched"},
        });
        assert_eq!(m.to_json(), old.to_string());
        let reset = EventMessage::new(
            0.0,
            Event::StateChanged(StateChangedDetail {
                state: RunState::Paused,
                speed: 2.0,
                reset: true,
            }),
        );
        let old = serde_json::json!({"type": "event", "event": "state_changed", "t": 0.0,
            "detail": {"state": "paused", "speed": 2.0, "reset": true}});
        assert_eq!(reset.to_json(), old.to_string());
        let target = EventMessage::new(3.0, Event::TargetChanged(TargetChangedDetail {}));
        let old =
            serde_json::json!({"type": "event", "event": "target_changed", "t": 3.0, "detail": {}});
        assert_eq!(target.to_json(), old.to_string());
    }

    #[test]
    fn every_event_is_in_the_schema() {
        let kinds = event_kinds();
        for k in [
            "alarm_raised",
            "alarm_cleared",
            "state_changed",
            "session_deleted",
            "settings_changed",
            "obstacles_changed",
            "target_changed",
            "overrun_started",
            "overrun_ended",
            "step_progress",
        ] {
            assert!(kinds.iter().any(|x| x == k), "{k} not in {kinds:?}");
        }
        assert_eq!(kinds.len(), 10);
    }
}
