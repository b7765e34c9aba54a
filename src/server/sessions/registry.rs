//! All live sessions: create, look up, list, delete, rebuild from the store, shut down.
//!
//! The session limit is kept by the map itself: a create takes a [`Reservation`] under the map's
//! lock (live sessions + reservations < the limit, checked and counted in one critical
//! section) and turns it into the entry under the same lock, so concurrent creates at the limit
//! cannot pass it together; a create that fails or is dropped half-way (its request cancelled)
//! gives its reservation back when the guard drops.
//!
//! The memory budget is kept the same way: in the same critical section the create reserves
//! its session's estimate ([`budget::session_bytes`]) as a [`Charge`] (507 when it does not
//! fit), which the session holds until it is deleted. Sessions rebuilt from the store are
//! charged without refusal (they existed; the log says when they exceed the budget).

use std::collections::HashMap;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, RwLock, RwLockReadGuard, RwLockWriteGuard};

use tokio::sync::{broadcast, mpsc, watch};
use uuid::Uuid;

use super::actor::SessionTask;
use super::handle::{SessionHandle, Shared, Status};
use crate::server::budget::{self, Budget, Charge};
use crate::server::command::Op;
use crate::server::error::ApiError;
use crate::server::metrics::METRICS;
use crate::server::replay::Core;
use crate::server::store::{BUILD, Store, StoreError, StoredSession, store_unavailable};
use crate::server::types::{CreateSession, Mode, RunState, Session};

/// Commands queued per session before senders wait.
const COMMAND_QUEUE: usize = 64;
/// Events queued per subscriber before the oldest are dropped.
const EVENT_QUEUE: usize = 64;

/// Limits of the registry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Limits {
    /// Most live sessions (default 2000).
    pub max_sessions: usize,
    /// Most WebSocket subscribers per session (default 256).
    pub max_subscribers: u32,
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            max_sessions: 2000,
            max_subscribers: 256,
        }
    }
}

/// The live sessions, by id with their creation sequence, and the creates under way.
#[derive(Debug, Default)]
struct Map {
    live: HashMap<Uuid, (u64, Arc<SessionHandle>)>,
    /// Creates that passed the limit and have not yet inserted (or given up).
    reserved: usize,
}

/// All live sessions. The map's `std::sync::RwLock` is held only to clone, count or insert.
#[derive(Debug)]
pub struct Registry {
    map: RwLock<Map>,
    store: Option<Arc<Store>>,
    /// Where the session tasks (the planning) run; `None`: the caller's runtime.
    planning: Option<tokio::runtime::Handle>,
    limits: Limits,
    budget: Arc<Budget>,
    seq: AtomicU64,
}

/// A place under the session limit, taken by [`Registry::reserve`]; given back on drop unless
/// [`Registry::insert`] filled it.
#[derive(Debug)]
#[must_use]
struct Reservation<'a> {
    registry: &'a Registry,
    filled: bool,
}

impl Drop for Reservation<'_> {
    fn drop(&mut self) {
        if !self.filled {
            self.registry.write().reserved -= 1;
        }
    }
}

impl Registry {
    /// An empty registry, persisting into `store` when given.
    pub fn new(store: Option<Arc<Store>>, limits: Limits) -> Self {
        let seq = store.as_ref().and_then(|s| s.next_seq().ok()).unwrap_or(1);
        Self {
            map: RwLock::new(Map::default()),
            store,
            planning: None,
            limits,
            budget: Arc::new(Budget::new(budget::default_budget())),
            seq: AtomicU64::new(seq),
        }
    }

    /// Runs the session tasks, and so every tick's planning, on `planning` (a runtime of their
    /// own, so that no amount of planning delays the HTTP and WebSocket side).
    pub fn with_planning(mut self, planning: tokio::runtime::Handle) -> Self {
        self.planning = Some(planning);
        self
    }

    /// Sets the memory budget of the sessions, bytes (default [`budget::default_budget`]).
    pub fn with_memory_budget(mut self, bytes: u64) -> Self {
        self.budget = Arc::new(Budget::new(bytes));
        self
    }

    /// The limits.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// The memory budget and what the sessions have reserved under it.
    pub fn budget(&self) -> &Budget {
        &self.budget
    }

    /// A session by id.
    pub fn get(&self, id: Uuid) -> Option<Arc<SessionHandle>> {
        self.read().live.get(&id).map(|(_, h)| h.clone())
    }

    /// A session by its id in text (unknown or malformed ids are 404s).
    pub fn find(&self, id: &str) -> Result<Arc<SessionHandle>, ApiError> {
        Uuid::parse_str(id)
            .ok()
            .and_then(|id| self.get(id))
            .ok_or_else(|| ApiError::NotFound(format!("no session with id {id:?}")))
    }

    fn read(&self) -> RwLockReadGuard<'_, Map> {
        self.map.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> RwLockWriteGuard<'_, Map> {
        self.map.write().unwrap_or_else(|e| e.into_inner())
    }

    /// Every session in creation order.
    pub fn list(&self) -> Vec<Arc<SessionHandle>> {
        let mut all: Vec<_> = self.read().live.values().cloned().collect();
        all.sort_by_key(|(seq, _)| *seq);
        all.into_iter().map(|(_, h)| h).collect()
    }

    /// Number of live sessions.
    pub fn len(&self) -> usize {
        self.read().live.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A place under the limit and `bytes` under the memory budget: checked and counted under
    /// one write lock (429 when the sessions are as many as allowed, 507 when the bytes do not
    /// fit).
    fn reserve(&self, bytes: u64) -> Result<(Reservation<'_>, Charge), ApiError> {
        let max = self.limits.max_sessions;
        let mut map = self.write();
        if map.live.len() + map.reserved >= max {
            return Err(ApiError::TooMany(format!("at most {max} sessions")));
        }
        let charge = Charge::take(&self.budget, bytes, "scenario")?;
        map.reserved += 1;
        Ok((
            Reservation {
                registry: self,
                filled: false,
            },
            charge,
        ))
    }

    /// Puts a session in the map: in the place `reservation` holds, or (a rebuild from the
    /// store, which the limit does not refuse) beside the others.
    fn insert(&self, seq: u64, handle: Arc<SessionHandle>, reservation: Option<Reservation<'_>>) {
        let mut map = self.write();
        if let Some(mut r) = reservation {
            r.filled = true;
            map.reserved -= 1;
        }
        map.live.insert(handle.id, (seq, handle));
        METRICS.sessions.fetch_add(1, Ordering::Relaxed);
    }

    /// Creates a session (validated; stored before it is acknowledged).
    pub async fn create(&self, req: CreateSession) -> Result<Session, ApiError> {
        req.validate()?;
        let core = Core::new(&req.scenario)?;
        let (reservation, charge) = self.reserve(budget::session_bytes(&core))?;
        let id = Uuid::new_v4();
        let seq = self.seq.fetch_add(1, Ordering::Relaxed);
        if let Some(store) = &self.store
            && let Err(e) = store.create(id, seq, &req).await
        {
            tracing::error!(error = %e, "store: create");
            return Err(store_unavailable(&e));
        }
        let state = if req.mode == Mode::Lockstep || req.paused {
            RunState::Paused
        } else {
            RunState::Playing
        };
        let handle = self.spawn(id, seq, req, core, state, None, (Some(reservation), charge));
        tracing::info!(session = %id, name = %handle.name, mode = ?handle.mode, "session created");
        handle.session().await
    }

    #[allow(clippy::too_many_arguments)]
    fn spawn(
        &self,
        id: Uuid,
        seq: u64,
        req: CreateSession,
        core: Core,
        state: RunState,
        replay: Option<StoredSession>,
        (reservation, charge): (Option<Reservation<'_>>, Charge),
    ) -> Arc<SessionHandle> {
        let (cmd_tx, cmd_rx) = mpsc::channel(COMMAND_QUEUE);
        let (frames_tx, frames_rx) = watch::channel(None);
        let (events_tx, _) = broadcast::channel(EVENT_QUEUE);
        let shared = Arc::new(Shared {
            status: Mutex::new(Status {
                state,
                speed: req.speed,
                t: 0.0,
                steps: 0,
                key_points: Arc::new(core.key_point_names()),
                links: Arc::new(core.link_names()),
            }),
            subscribers: AtomicU32::new(0),
            selections: Mutex::new(Vec::new()),
        });
        let handle = Arc::new(SessionHandle {
            id,
            name: req.scenario.name.clone(),
            mode: req.mode,
            cmd: cmd_tx,
            frames: frames_rx,
            events: events_tx,
            shared,
            charge: Arc::new(charge),
        });
        let task = SessionTask::new(
            &handle,
            state,
            req.speed,
            core,
            self.store.clone(),
            frames_tx,
        );
        self.insert(seq, handle.clone(), reservation);
        let task = task.run(cmd_rx, replay);
        match &self.planning {
            Some(planning) => drop(planning.spawn(task)),
            None => drop(tokio::spawn(task)),
        }
        handle
    }

    /// Deletes a session.
    pub async fn delete(&self, id: &str) -> Result<(), ApiError> {
        let handle = self.find(id)?;
        let removed = self.write().live.remove(&handle.id).is_some();
        if removed {
            METRICS.sessions.fetch_sub(1, Ordering::Relaxed);
            handle.charge.release();
        }
        handle.call(Op::Delete).await.map(|_| ())
    }

    /// Rebuilds every stored session (realtime ones paused at their last time, finished ones
    /// finished). Replays run in the sessions' own tasks, so the server answers while they catch
    /// up. A store that cannot be read is an error; a session that cannot be is quarantined.
    pub fn restore(&self) -> Result<Restored, StoreError> {
        let Some(store) = &self.store else {
            return Ok(Restored::default());
        };
        let loaded = store.load()?;
        let mut out = Restored {
            sessions: 0,
            quarantined: loaded.quarantined,
        };
        for (i, mut s) in loaded.sessions.into_iter().enumerate() {
            let core = match s.snapshot.take() {
                Some((snapshot, build)) => {
                    if build != BUILD {
                        tracing::info!(session = %s.id, written_by = %build, "restoring a snapshot of another build: its state exactly, the ticks after it by this build");
                    }
                    Core::resume(*snapshot)
                }
                None => Core::new(&s.create.scenario),
            };
            let core = match core {
                Ok(c) => c,
                Err(e) => {
                    tracing::warn!(session = %s.id, error = %e, "stored session quarantined: its scenario or snapshot is no longer valid; left in the store, not rebuilt");
                    out.quarantined += 1;
                    continue;
                }
            };
            let mut req = s.create.clone();
            req.speed = s.speed;
            let seq = self.seq.fetch_add(1, Ordering::Relaxed).max(i as u64);
            let charge = Charge::force(&self.budget, budget::session_bytes(&core));
            if self.budget.reserved() > self.budget.limit() {
                tracing::warn!(session = %s.id, reserved = self.budget.reserved(), budget = self.budget.limit(), "stored session rebuilt beyond the memory budget: new sessions are refused until some are deleted");
            }
            self.spawn(
                s.id,
                seq,
                req,
                core,
                RunState::Paused,
                Some(s),
                (None, charge),
            );
            out.sessions += 1;
        }
        METRICS
            .store_quarantined
            .store(out.quarantined as i64, Ordering::Relaxed);
        Ok(out)
    }

    /// Records every session's progress and stops their tasks.
    pub async fn shutdown(&self) {
        let all = self.list();
        for h in all {
            let _ = h.call(Op::Shutdown).await;
        }
        if let Some(store) = &self.store
            && let Err(e) = store.flush().await
        {
            tracing::error!(error = %e, "store: the last progress records");
        }
    }
}

/// What [`Registry::restore`] rebuilt.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub struct Restored {
    /// Sessions rebuilt.
    pub sessions: usize,
    /// Sessions left in the store unread (their row, an input or their scenario does not parse).
    pub quarantined: usize,
}
