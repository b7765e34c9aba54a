//! A handle on a live session: the command queue into its task, its frame `watch` and event
//! `broadcast`, and the status the task shares for listings without a round trip.

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use tokio::sync::{broadcast, mpsc, oneshot, watch};
use tokio::time::Instant;
use uuid::Uuid;

use crate::server::budget::Charge;
use crate::server::command::{Op, Reply};
use crate::server::error::ApiError;
use crate::server::types::{Mode, RunState, Session, SessionSummary};
use crate::sim::FrameMembers;

/// The newest frame of a session, serialised once for every subscriber: once per selection of
/// members that a subscriber asked for.
#[derive(Debug, Clone)]
pub struct Published {
    /// The frame's step.
    pub step: u64,
    /// The Frame as JSON, for each selection subscribed when it was published
    /// ([`FrameMembers::ALL`]: the whole Frame).
    pub texts: Arc<[(FrameMembers, Arc<str>)]>,
    /// When it was published (right after its tick): a frame's age is measured from it.
    pub at: Instant,
    /// Wall time between the session's frames while it plays in realtime (Δt/speed, ≥ 1 ms);
    /// `None` for a frame of a step request (lockstep, or a paused realtime session).
    pub period: Option<Duration>,
    /// Whether it is a re-plan: the next tick's frame, planned at once to answer an update
    /// (its `step` is the tick's to come; the tick publishes that step again when it runs).
    pub replan: bool,
}

impl Published {
    /// The Frame as JSON with these members, when a subscriber had asked for them.
    pub fn text(&self, members: FrameMembers) -> Option<&Arc<str>> {
        self.texts
            .iter()
            .find(|(m, _)| *m == members)
            .map(|(_, t)| t)
    }

    /// The whole Frame as JSON: there while a subscriber takes whole frames.
    pub fn json(&self) -> Option<&Arc<str>> {
        self.text(FrameMembers::ALL)
    }
}

/// An event message, serialised once for every subscriber.
#[derive(Debug, Clone)]
pub struct SentEvent {
    /// The `event` message as JSON.
    pub json: Arc<str>,
    /// Whether it is `session_deleted`, the last a session sends.
    pub last: bool,
}

/// One request to a session task and where its answer goes.
pub(super) struct Cmd {
    pub(super) op: Op,
    pub(super) reply: oneshot::Sender<Result<Reply, ApiError>>,
}

/// What the task reports of itself for [`SessionHandle::summary`].
#[derive(Debug, Clone)]
pub(super) struct Status {
    pub(super) state: RunState,
    pub(super) speed: f64,
    pub(super) t: f64,
    pub(super) steps: u64,
    pub(super) key_points: Arc<Vec<String>>,
    pub(super) links: Arc<Vec<String>>,
}

/// What the task and its handle share. The status mutex is taken for a copy and released at
/// once (no `.await` inside), which a `std::sync::Mutex` does best.
#[derive(Debug)]
pub(super) struct Shared {
    pub(super) status: Mutex<Status>,
    pub(super) subscribers: AtomicU32,
    /// The selections of Frame members subscribed, with how many subscribers take each.
    pub(super) selections: Mutex<Vec<(FrameMembers, u32)>>,
}

impl Shared {
    pub(super) fn status(&self) -> Status {
        self.lock().clone()
    }

    pub(super) fn lock(&self) -> std::sync::MutexGuard<'_, Status> {
        self.status.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The selections subscribed now.
    pub(super) fn selections(&self) -> std::sync::MutexGuard<'_, Vec<(FrameMembers, u32)>> {
        self.selections.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// One more subscriber of `members`.
    fn select(&self, members: FrameMembers) {
        let mut all = self.selections();
        match all.iter_mut().find(|(m, _)| *m == members) {
            Some(entry) => entry.1 += 1,
            None => all.push((members, 1)),
        }
    }

    /// One subscriber fewer of `members`.
    fn deselect(&self, members: FrameMembers) {
        let mut all = self.selections();
        if let Some(i) = all.iter().position(|(m, _)| *m == members) {
            all[i].1 -= 1;
            if all[i].1 == 0 {
                all.swap_remove(i);
            }
        }
    }
}

/// A handle on a live session.
#[derive(Debug)]
pub struct SessionHandle {
    /// Its id.
    pub id: Uuid,
    /// Its name.
    pub name: String,
    /// Its mode.
    pub mode: Mode,
    pub(super) cmd: mpsc::Sender<Cmd>,
    pub(super) frames: watch::Receiver<Option<Published>>,
    pub(super) events: broadcast::Sender<SentEvent>,
    pub(super) shared: Arc<Shared>,
    /// Its reservation under the memory budget (the task resizes it as obstacles come and go).
    pub(super) charge: Arc<Charge>,
}

impl SessionHandle {
    /// Asks the task; 503 if it has stopped.
    pub async fn call(&self, op: impl Into<Op>) -> Result<Reply, ApiError> {
        let (tx, rx) = oneshot::channel();
        self.cmd
            .send(Cmd {
                op: op.into(),
                reply: tx,
            })
            .await
            .map_err(|_| ApiError::Unavailable("the session has stopped".into()))?;
        rx.await
            .map_err(|_| ApiError::Unavailable("the session has stopped".into()))?
    }

    /// The session as it is (from its task).
    pub async fn session(&self) -> Result<Session, ApiError> {
        match self.call(Op::Get).await? {
            Reply::Session(s) => Ok(*s),
            _ => Err(ApiError::Internal),
        }
    }

    /// The summary (without asking the task).
    pub fn summary(&self) -> SessionSummary {
        let s = self.shared.status();
        SessionSummary {
            id: self.id,
            name: self.name.clone(),
            mode: self.mode,
            state: s.state,
            speed: s.speed,
            t: s.t,
            steps: s.steps,
            subscribers: self.shared.subscribers.load(Ordering::Relaxed),
            memory_bytes: self.charge.bytes(),
            key_points: s.key_points.to_vec(),
            links: s.links.to_vec(),
        }
    }

    /// A new frame receiver (newest-frame semantics).
    pub fn frames(&self) -> watch::Receiver<Option<Published>> {
        self.frames.clone()
    }

    /// A new event receiver.
    pub fn events(&self) -> broadcast::Receiver<SentEvent> {
        self.events.subscribe()
    }

    /// Counts a subscriber of whole frames in, up to `max`; `None` when full. The guard counts
    /// it out.
    pub fn add_subscriber(self: &Arc<Self>, max: u32) -> Option<SubscriberGuard> {
        self.shared
            .subscribers
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
                (n < max).then_some(n + 1)
            })
            .ok()?;
        self.shared.select(FrameMembers::ALL);
        Some(SubscriberGuard {
            shared: self.shared.clone(),
            members: FrameMembers::ALL,
        })
    }
}

/// Counts one subscriber, and the selection of Frame members it takes, while alive.
#[derive(Debug)]
pub struct SubscriberGuard {
    shared: Arc<Shared>,
    members: FrameMembers,
}

impl SubscriberGuard {
    /// From the next frame on, the session publishes these members for this subscriber.
    pub fn select(&mut self, members: FrameMembers) {
        if members != self.members {
            self.shared.select(members);
            self.shared.deselect(self.members);
            self.members = members;
        }
    }
}

impl Drop for SubscriberGuard {
    fn drop(&mut self) {
        self.shared.deselect(self.members);
        self.shared.subscribers.fetch_sub(1, Ordering::AcqRel);
    }
}
