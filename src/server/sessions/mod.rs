//! The live sessions: the [`Registry`] and one tokio task per session, which owns its
//! simulation.
//!
//! ```text
//! handlers ──Cmd (bounded mpsc, 64)──▶ session task ──watch<Published>──▶ subscribers (newest frame)
//!          ◀──────── oneshot reply ───┘            └──broadcast<SentEvent> (64)──▶ subscribers
//! ```
//!
//! - [`registry`]: create (under the atomic session limit), look up, list, delete, rebuild
//!   from the store, shut down.
//! - [`handle`]: what a handler holds of a session: its command queue, frames, events, status.
//! - `actor`: the session's task: realtime ticks, frames, events, history, the store's
//!   records and the rebuild from them; `actor/ops.rs`: how it answers each `Op`.
//! - [`clock`]: the realtime clock as pure arithmetic (ticks due at a wall time, and when).
//! - [`overrun`]: when a realtime session's overrun starts and ends (pure, fed each tick's
//!   lateness).
//!
//! Frames go out through a `tokio::sync::watch`: it holds only the newest frame, so a slow
//! subscriber can never grow a queue; it counts what it missed from the frame's `step`. A frame
//! is serialised once per tick, and only while someone is subscribed. Each [`Published`] carries
//! its publication instant and the session's period, for the stream's freshness gate
//! (`server::in_flight`: a frame goes only once the subscriber has taken the one before).
//!
//! Realtime ticking: a `tokio::time::interval` of period max(Δt/speed, 1 ms) with
//! `MissedTickBehavior::Skip` wakes the task; each wake takes every tick due by the wall clock
//! (`floor(elapsed·speed/Δt)`), at most [`MAX_CATCH_UP`] at once. A backlog beyond that is
//! dropped: session time then falls behind the wall clock instead of bursting. Each tick's
//! lateness (its start past [`clock::Clock::due_at`]) is `Frame.late`; more than the wake period
//! is an overrun (metrics, and `overrun_started` / `overrun_ended` events).
//!
//! A step request of n ticks is queued and taken a few ms of computing at a time, the mailbox
//! read in between: commands are answered between ticks, and a cancel, pause, reset or DELETE
//! ends the request, which answers the ticks it took.
//!
//! Every tick (live or replayed from the store) also goes into the task's history, the
//! thinned frames `GET /sessions/{id}/history` answers; a reset clears it.

mod actor;
pub mod clock;
pub mod handle;
pub mod overrun;
pub mod registry;

pub use clock::MAX_CATCH_UP;
pub use handle::{Published, SentEvent, SessionHandle, SubscriberGuard};
pub use registry::{Limits, Registry, Restored};
