//! Simulation: scenarios (serde types, validation, JSON Schema), motion models of obstacles and
//! targets, the primary task, the stepping loop and its Frames, traces and figures.
//!
//! - [`scenario`]: the JSON a simulation starts from, validated with JSON paths in every error.
//! - [`motion`]: constant twist (exact or the paper's prediction), piecewise twist, waypoints.
//! - [`task`]: ẋₑ = target twist + K·(pose error), speed-limited.
//! - [`run`]: [`Simulation`] — predict, plan, measure clearance, publish a [`Frame`], integrate
//!   Θ with explicit Euler.
//! - `world`: the obstacles and the target, their motion and clearance, kept aligned.
//! - [`frame`]: the Frame of DESIGN §3.
//! - [`joints`]: the run-time joint count (6 to 12) to the core's compile-time one.
//! - [`implicit`]: the obstacles' implicit surfaces (S's parameters, envelope applied) for drawing.
//! - [`trace`]: CSV and JSON Lines traces, the run summary.
//! - [`strict`]: serde adapter that takes structs from JSON objects only, at every depth.
//! - [`schema`]: the emitted JSON Schemas as client generators need them (enums, titles, docs).
//! - [`text`]: numbers and names as trace text (shortest round-trip digits, JSON strings).
//! - [`figures`]: SVG line charts (joint rates, d̂ per obstacle with λ, clearance).
//! - [`states`]: `states.svg` — the arm and the obstacles' true solids at typical moments
//!   (paper Figs. 11 and 14), orthographic views.
//! - [`svg_text`]: text widths, wrapping and truncation for the figures (no font at hand).
//! - [`output`]: `nullspace simulate` — a run written to a directory.
//! - [`recording`]: MCAP recordings of Frames (ROS 2 JointState, Foxglove transforms and scene,
//!   JSON channels) for `simulate --mcap` and the server's `recording.mcap`.

pub mod clearance;
pub mod frame;
pub mod implicit;
pub mod joints;
pub mod lookahead;
pub mod motion;
pub mod run;
pub mod scenario;
pub mod schema;
pub mod strict;
pub mod task;
pub mod text;

pub use frame::{ActivePoint, EeError, Frame, FrameMembers, IdMap, JsonFields, Label, ObstacleId};
pub use run::{PlannerPatch, SimError, SimState, Simulation};
pub use scenario::{
    Scenario, ValidationError, parse_scenario, parse_scenario_file, scenario_schema_json,
};
pub mod figures;
pub mod output;
pub mod recording;
pub mod states;
pub mod svg_text;
pub mod trace;
mod world;
