//! The session registry and one tokio task per session, which owns its [`Simulation`].
//!
//! ```text
//! handlers ──Cmd (bounded mpsc, 64)──▶ session task ──watch<Published>──▶ subscribers (newest frame)
//!          ◀──────── oneshot reply ───┘            └──broadcast<event> (64)──▶ subscribers
//! ```
//!
//! Frames go out through a `tokio::sync::watch`: it holds only the newest frame, so a slow
//! subscriber can never grow a queue; it counts what it missed from the frame's `step`. A frame
//! is serialised once per tick, and only while someone is subscribed.
//!
//! Realtime ticking: a `tokio::time::interval` of period max(Δt/speed, 1 ms) with
//! `MissedTickBehavior::Skip` wakes the task; each wake takes every tick due by the wall clock
//! (`floor(elapsed·speed/Δt)`), at most [`MAX_CATCH_UP`] at once. A backlog beyond that is
//! dropped: session time then falls behind the wall clock instead of bursting.
//!
//! Everything a client changes is an [`Input`], applied by [`Core::apply`] both live and on
//! rebuild from the store, so the two paths cannot diverge.
//!
//! Every tick (live or replayed from the store) also goes into the task's [`History`], the
//! thinned frames `GET /sessions/{id}/history` answers; a reset clears it.

use std::collections::HashMap;
use std::sync::atomic::{AtomicU32, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, RwLock};
use std::time::Duration;

use tokio::sync::{broadcast, mpsc, oneshot, watch};
use tokio::time::{Instant, MissedTickBehavior};
use uuid::Uuid;

use super::error::ApiError;
use super::history::{History, SessionHistory};
use super::metrics::METRICS;
pub use super::replay::{Core, Input};
use super::store::{BUILD, Store, StoreError, StoredSession};
use super::types::{
    Action, CreateSession, Mode, ObstaclePatch, RunState, Session, SessionSummary, check_speed,
    check_steps,
};
use crate::sim::scenario::{ObstacleSpec, TargetSpec};
use crate::sim::{Frame, PlannerPatch};

/// Most ticks one realtime wake takes to catch up.
pub const MAX_CATCH_UP: u64 = 10;
/// Commands queued per session before senders wait.
const COMMAND_QUEUE: usize = 64;
/// Events queued per subscriber before the oldest are dropped.
const EVENT_QUEUE: usize = 64;
/// Long step requests yield to the executor this often.
const YIELD_EVERY: u64 = 256;
/// Realtime progress is written to the store this often while playing.
const CHECKPOINT_EVERY: Duration = Duration::from_secs(2);
/// A snapshot replaces the progress record this often (and always on pause, finish, shutdown):
/// what a rebuild after a crash replays is at most this much of a session's ticks.
const SNAPSHOT_EVERY: Duration = Duration::from_secs(10);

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

/// The newest frame of a session, serialised once for every subscriber.
#[derive(Debug, Clone)]
pub struct Published {
    /// The frame's step.
    pub step: u64,
    /// The Frame as JSON.
    pub json: Arc<str>,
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
    /// Take ticks.
    Step(u32),
    /// Add or replace an obstacle (the path's id is in the spec).
    PutObstacle(ObstacleSpec),
    /// Patch an obstacle.
    PatchObstacle(String, ObstaclePatch),
    /// Remove an obstacle.
    DeleteObstacle(String),
    /// Replace the target.
    Target(TargetSpec),
    /// Planner settings.
    Planner(PlannerPatch),
    /// Measured joints.
    Joints([f64; 7]),
    /// The kept frame history.
    History,
    /// Delete the session (subscribers get `session_deleted`).
    Delete,
    /// Record progress and stop (server shutdown).
    Shutdown,
}

/// A session task's answer.
#[derive(Debug)]
pub enum Reply {
    /// The session.
    Session(Box<Session>),
    /// The last frame of a step request.
    Frame(Box<Frame>),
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

struct Cmd {
    op: Op,
    reply: oneshot::Sender<Result<Reply, ApiError>>,
}

#[derive(Debug, Clone)]
struct Status {
    state: RunState,
    speed: f64,
    t: f64,
    steps: u64,
    key_points: Arc<Vec<String>>,
    links: Arc<Vec<String>>,
}

/// What the task and its handle share. The status mutex is taken for a copy and released at
/// once (no `.await` inside), which a `std::sync::Mutex` does best.
#[derive(Debug)]
struct Shared {
    status: Mutex<Status>,
    subscribers: AtomicU32,
}

impl Shared {
    fn status(&self) -> Status {
        self.status
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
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
    cmd: mpsc::Sender<Cmd>,
    frames: watch::Receiver<Option<Published>>,
    events: broadcast::Sender<Arc<str>>,
    shared: Arc<Shared>,
}

impl SessionHandle {
    /// Asks the task; 503 if it has stopped.
    pub async fn call(&self, op: Op) -> Result<Reply, ApiError> {
        let (tx, rx) = oneshot::channel();
        self.cmd
            .send(Cmd { op, reply: tx })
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
            key_points: s.key_points.to_vec(),
            links: s.links.to_vec(),
        }
    }

    /// A new frame receiver (newest-frame semantics).
    pub fn frames(&self) -> watch::Receiver<Option<Published>> {
        self.frames.clone()
    }

    /// A new event receiver.
    pub fn events(&self) -> broadcast::Receiver<Arc<str>> {
        self.events.subscribe()
    }

    /// Counts a subscriber in, up to `max`; `None` when full. The guard counts it out.
    pub fn add_subscriber(self: &Arc<Self>, max: u32) -> Option<SubscriberGuard> {
        self.shared
            .subscribers
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
                (n < max).then_some(n + 1)
            })
            .ok()
            .map(|_| SubscriberGuard(self.shared.clone()))
    }
}

/// Counts one subscriber while alive.
#[derive(Debug)]
pub struct SubscriberGuard(Arc<Shared>);

impl Drop for SubscriberGuard {
    fn drop(&mut self) {
        self.0.subscribers.fetch_sub(1, Ordering::AcqRel);
    }
}

/// All live sessions. The map's `std::sync::RwLock` is held only to clone or insert an `Arc`.
#[derive(Debug)]
pub struct Registry {
    sessions: RwLock<HashMap<Uuid, (u64, Arc<SessionHandle>)>>,
    store: Option<Arc<Store>>,
    limits: Limits,
    seq: AtomicU64,
    /// Live sessions plus those being created (the limit is kept on this).
    slots: AtomicUsize,
}

impl Registry {
    /// An empty registry, persisting into `store` when given.
    pub fn new(store: Option<Arc<Store>>, limits: Limits) -> Self {
        let seq = store.as_ref().and_then(|s| s.next_seq().ok()).unwrap_or(1);
        Self {
            sessions: RwLock::new(HashMap::new()),
            store,
            limits,
            seq: AtomicU64::new(seq),
            slots: AtomicUsize::new(0),
        }
    }

    /// The limits.
    pub fn limits(&self) -> Limits {
        self.limits
    }

    /// A session by id.
    pub fn get(&self, id: Uuid) -> Option<Arc<SessionHandle>> {
        self.read().get(&id).map(|(_, h)| h.clone())
    }

    /// A session by its id in text (unknown or malformed ids are 404s).
    pub fn find(&self, id: &str) -> Result<Arc<SessionHandle>, ApiError> {
        Uuid::parse_str(id)
            .ok()
            .and_then(|id| self.get(id))
            .ok_or_else(|| ApiError::NotFound(format!("no session with id {id:?}")))
    }

    fn read(&self) -> std::sync::RwLockReadGuard<'_, HashMap<Uuid, (u64, Arc<SessionHandle>)>> {
        self.sessions.read().unwrap_or_else(|e| e.into_inner())
    }

    fn write(&self) -> std::sync::RwLockWriteGuard<'_, HashMap<Uuid, (u64, Arc<SessionHandle>)>> {
        self.sessions.write().unwrap_or_else(|e| e.into_inner())
    }

    /// Every session in creation order.
    pub fn list(&self) -> Vec<Arc<SessionHandle>> {
        let mut all: Vec<_> = self.read().values().cloned().collect();
        all.sort_by_key(|(seq, _)| *seq);
        all.into_iter().map(|(_, h)| h).collect()
    }

    /// Number of live sessions.
    pub fn len(&self) -> usize {
        self.read().len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Creates a session (validated; stored before it is acknowledged).
    pub async fn create(&self, req: CreateSession) -> Result<Session, ApiError> {
        req.validate()?;
        let core = Core::new(&req.scenario)?;
        // The slot is taken before anything is made, so concurrent creates cannot pass the
        // limit together; every early return gives it back.
        let max = self.limits.max_sessions;
        self.slots
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |n| {
                (n < max).then_some(n + 1)
            })
            .map_err(|_| ApiError::TooMany(format!("at most {max} sessions")))?;
        let id = Uuid::new_v4();
        let seq = self.seq.fetch_add(1, Ordering::Relaxed);
        if let Some(store) = &self.store
            && let Err(e) = store.create(id, seq, &req).await
        {
            self.slots.fetch_sub(1, Ordering::AcqRel);
            tracing::error!(error = %e, "store: create");
            return Err(store_unavailable(&e));
        }
        let state = if req.mode == Mode::Lockstep || req.paused {
            RunState::Paused
        } else {
            RunState::Playing
        };
        let handle = self.spawn(id, seq, req, core, state, None);
        tracing::info!(session = %id, name = %handle.name, mode = ?handle.mode, "session created");
        handle.session().await
    }

    fn spawn(
        &self,
        id: Uuid,
        seq: u64,
        req: CreateSession,
        core: Core,
        state: RunState,
        replay: Option<StoredSession>,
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
        });
        let handle = Arc::new(SessionHandle {
            id,
            name: req.scenario.name.clone(),
            mode: req.mode,
            cmd: cmd_tx,
            frames: frames_rx,
            events: events_tx.clone(),
            shared: shared.clone(),
        });
        let task = SessionTask {
            id,
            name: handle.name.clone(),
            mode: req.mode,
            state,
            speed: req.speed,
            core,
            store: self.store.clone(),
            frames: frames_tx,
            events: events_tx,
            shared,
            last_alarm: false,
            clock: None,
            last_checkpoint: Instant::now(),
            last_snapshot: None,
            history: History::default(),
        };
        self.write().insert(id, (seq, handle.clone()));
        METRICS.sessions.fetch_add(1, Ordering::Relaxed);
        tokio::spawn(task.run(cmd_rx, replay));
        handle
    }

    /// Deletes a session.
    pub async fn delete(&self, id: &str) -> Result<(), ApiError> {
        let handle = self.find(id)?;
        let removed = self.write().remove(&handle.id).is_some();
        if removed {
            METRICS.sessions.fetch_sub(1, Ordering::Relaxed);
            self.slots.fetch_sub(1, Ordering::AcqRel);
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
            self.slots.fetch_add(1, Ordering::AcqRel);
            self.spawn(s.id, seq, req, core, RunState::Paused, Some(s));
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

/// The answer to a request the store could not record: nothing was changed.
fn store_unavailable(e: &StoreError) -> ApiError {
    ApiError::Unavailable(format!(
        "the session store cannot be written ({e}); nothing was changed"
    ))
}

/// Wall-clock anchor of a playing realtime session.
#[derive(Debug, Clone, Copy)]
struct Clock {
    epoch: Instant,
    epoch_step: u64,
    /// Ticks dropped after falling too far behind.
    skipped: u64,
}

struct SessionTask {
    id: Uuid,
    name: String,
    mode: Mode,
    state: RunState,
    speed: f64,
    core: Core,
    store: Option<Arc<Store>>,
    frames: watch::Sender<Option<Published>>,
    events: broadcast::Sender<Arc<str>>,
    shared: Arc<Shared>,
    last_alarm: bool,
    clock: Option<Clock>,
    last_checkpoint: Instant,
    /// When the last snapshot was written (`None`: not by this task yet).
    last_snapshot: Option<Instant>,
    history: History,
}

async fn tick(interval: &mut Option<tokio::time::Interval>) -> Instant {
    match interval {
        Some(i) => i.tick().await,
        None => std::future::pending().await,
    }
}

impl SessionTask {
    async fn run(mut self, mut commands: mpsc::Receiver<Cmd>, replay: Option<StoredSession>) {
        if let Some(s) = replay {
            self.replay(s).await;
        }
        let mut interval = None;
        if self.state == RunState::Playing {
            interval = Some(self.start_clock());
        }
        loop {
            tokio::select! {
                biased;
                cmd = commands.recv() => {
                    let Some(cmd) = cmd else { break };
                    let stop = matches!(cmd.op, Op::Delete | Op::Shutdown);
                    let result = self.handle(cmd.op, &mut interval).await;
                    let _ = cmd.reply.send(result);
                    if stop {
                        break;
                    }
                }
                now = tick(&mut interval) => {
                    self.realtime_tick(now, &mut interval);
                }
            }
        }
        tracing::debug!(session = %self.id, "session task stopped");
    }

    async fn replay(&mut self, stored: StoredSession) {
        if self.core.sim.steps_taken() > 0 {
            self.history.record(self.core.sim.frame()); // the snapshot's
        }
        let last_tick = stored.inputs.iter().map(|(t, _)| *t).max().unwrap_or(0);
        let target = stored.steps.max(last_tick);
        for (tick, input) in &stored.inputs {
            self.step_to(*tick).await;
            if let Err(e) = self.core.apply(input) {
                tracing::warn!(session = %self.id, error = %e, "replayed input rejected");
            }
        }
        self.step_to(target).await;
        if self.core.sim.done() {
            self.state = RunState::Finished;
        }
        self.update_status();
        tracing::info!(session = %self.id, name = %self.name, steps = target, "session rebuilt");
    }

    async fn step_to(&mut self, tick: u64) {
        while self.core.sim.steps_taken() < tick {
            self.history.record(self.core.sim.step());
            if self.core.sim.steps_taken().is_multiple_of(YIELD_EVERY) {
                tokio::task::yield_now().await;
            }
        }
        self.last_alarm = self.core.sim.frame().alarm;
    }

    /// The wall time between wakes: Δt/speed, at least 1 ms, at most a day (a speed as small as
    /// 5e-324 is valid and must neither overflow the Duration nor the clock's Instant).
    fn period(&self) -> Duration {
        Duration::from_secs_f64((self.core.sim.dt() / self.speed).clamp(1e-3, 86_400.0))
    }

    fn start_clock(&mut self) -> tokio::time::Interval {
        let now = Instant::now();
        self.clock = Some(Clock {
            epoch: now,
            epoch_step: self.core.sim.steps_taken(),
            skipped: 0,
        });
        let mut i = tokio::time::interval_at(now + self.period(), self.period());
        i.set_missed_tick_behavior(MissedTickBehavior::Skip);
        i
    }

    fn realtime_tick(&mut self, now: Instant, interval: &mut Option<tokio::time::Interval>) {
        let Some(mut clock) = self.clock else {
            *interval = None;
            return;
        };
        let tick_s = self.core.sim.dt() / self.speed;
        let elapsed = now.saturating_duration_since(clock.epoch).as_secs_f64();
        // `now` is the interval's deadline, k·period exactly: the epsilon keeps k·period/period
        // from flooring to k − 1 in floating point.
        let due_total = (elapsed / tick_s + 1e-6).floor() as u64;
        let target = (clock.epoch_step + due_total).saturating_sub(clock.skipped);
        let taken = self.core.sim.steps_taken();
        let mut n = target.saturating_sub(taken);
        if n > MAX_CATCH_UP {
            clock.skipped += n - MAX_CATCH_UP;
            n = MAX_CATCH_UP;
        }
        self.clock = Some(clock);
        if n == 0 {
            return;
        }
        for _ in 0..n {
            if self.core.sim.done() {
                break;
            }
            self.step_once();
        }
        // Lateness: wall time past the instant this wake was scheduled for (the interval's
        // deadline, aligned with the tick schedule when Δt/speed ≥ 1 ms), after the ticks ran.
        METRICS
            .tick_lateness_seconds
            .observe(Instant::now().saturating_duration_since(now).as_secs_f64());
        self.publish();
        if self.core.sim.done() {
            *interval = None;
            self.clock = None;
            self.set_state(RunState::Finished);
            self.checkpoint(true);
        } else if self.last_checkpoint.elapsed() >= CHECKPOINT_EVERY {
            self.checkpoint(false);
        }
        self.update_status();
    }

    fn step_once(&mut self) {
        let start = std::time::Instant::now();
        let frame = self.core.sim.step();
        let alarm = frame.alarm;
        METRICS.step_seconds.observe(start.elapsed().as_secs_f64());
        self.history.record(frame);
        METRICS.ticks.fetch_add(1, Ordering::Relaxed);
        if alarm != self.last_alarm {
            self.last_alarm = alarm;
            let f = self.core.sim.frame();
            let detail = serde_json::json!({
                "step": f.step,
                "d_min": f.d_min,
                "active": f.active,
            });
            self.event(
                if alarm {
                    "alarm_raised"
                } else {
                    "alarm_cleared"
                },
                detail,
            );
        }
    }

    fn publish(&mut self) {
        if self.shared.subscribers.load(Ordering::Relaxed) == 0 {
            return;
        }
        let f = self.core.sim.frame();
        self.frames.send_replace(Some(Published {
            step: f.step,
            json: f.to_json().into(),
        }));
    }

    fn event(&self, kind: &str, detail: serde_json::Value) {
        let msg = serde_json::json!({
            "type": "event",
            "event": kind,
            "t": self.core.sim.time(),
            "detail": detail,
        });
        let _ = self.events.send(msg.to_string().into());
    }

    fn set_state(&mut self, state: RunState) {
        if self.state != state {
            self.state = state;
            self.event(
                "state_changed",
                serde_json::json!({"state": state, "speed": self.speed}),
            );
        }
    }

    fn update_status(&self) {
        let mut s = self.shared.status.lock().unwrap_or_else(|e| e.into_inner());
        s.state = self.state;
        s.speed = self.speed;
        s.t = self.core.sim.time();
        s.steps = self.core.sim.steps_taken();
    }

    fn update_names(&self) {
        let mut s = self.shared.status.lock().unwrap_or_else(|e| e.into_inner());
        s.key_points = Arc::new(self.core.key_point_names());
    }

    /// Records progress: a snapshot when `force`d (pause, finish, shutdown) or due
    /// ([`SNAPSHOT_EVERY`]), else the tick count and speed.
    fn checkpoint(&mut self, force: bool) {
        let now = Instant::now();
        self.last_checkpoint = now;
        let Some(store) = &self.store else { return };
        let steps = self.core.sim.steps_taken();
        if force || self.last_snapshot.is_none_or(|t| now - t >= SNAPSHOT_EVERY) {
            self.last_snapshot = Some(now);
            store.snapshot(self.id, steps, self.speed, self.core.snapshot());
        } else {
            store.progress(self.id, steps, self.speed);
        }
    }

    fn session(&self) -> Session {
        let steps = self.core.sim.steps_taken();
        Session {
            id: self.id,
            name: self.name.clone(),
            mode: self.mode,
            state: self.state,
            speed: self.speed,
            t: self.core.sim.time(),
            steps,
            subscribers: self.shared.subscribers.load(Ordering::Relaxed),
            scenario: self.core.scenario.clone(),
            key_points: self.core.key_point_names(),
            links: self.core.link_names(),
            frame: (steps > 0).then(|| self.core.sim.frame().clone()),
        }
    }

    /// Logs, then applies an input: one the store cannot take changes nothing live (503), one
    /// the session refuses is taken out of the log again (and, should that fail, is refused the
    /// same way on replay).
    async fn input(&mut self, input: Input) -> Result<(), ApiError> {
        let tick = self.core.sim.steps_taken();
        let logged = match &self.store {
            Some(store) => match store.append(self.id, tick, &input).await {
                Ok(row) => Some((store, row)),
                Err(e) => {
                    tracing::error!(session = %self.id, error = %e, "store: append");
                    return Err(store_unavailable(&e));
                }
            },
            None => None,
        };
        let applied = self.core.apply(&input);
        if applied.is_err()
            && let Some((store, row)) = logged
            && let Err(e) = store.retract(row).await
        {
            tracing::warn!(session = %self.id, error = %e, "store: a refused input stays in the log (replays refuse it too)");
        }
        applied
    }

    fn set_speed(&mut self, speed: f64, interval: &mut Option<tokio::time::Interval>) {
        self.speed = speed;
        if interval.is_some() {
            *interval = Some(self.start_clock());
        }
        self.checkpoint(false);
    }

    async fn handle(
        &mut self,
        op: Op,
        interval: &mut Option<tokio::time::Interval>,
    ) -> Result<Reply, ApiError> {
        let reply = match op {
            Op::Get => Reply::Session(Box::new(self.session())),
            Op::Speed(speed) => {
                check_speed(speed, "speed")?;
                self.set_speed(speed, interval);
                self.event(
                    "state_changed",
                    serde_json::json!({"state": self.state, "speed": self.speed}),
                );
                Reply::Session(Box::new(self.session()))
            }
            Op::Control { action, speed } => {
                if let Some(s) = speed {
                    check_speed(s, "speed")?;
                }
                match action {
                    Action::Play => {
                        if self.mode == Mode::Lockstep {
                            return Err(ApiError::Conflict(
                                "a lockstep session advances only on step requests".into(),
                            ));
                        }
                        if self.state == RunState::Finished {
                            return Err(ApiError::Conflict(
                                "the session has finished; reset it first".into(),
                            ));
                        }
                        if let Some(s) = speed {
                            self.speed = s;
                        }
                        if self.state != RunState::Playing {
                            *interval = Some(self.start_clock());
                            self.set_state(RunState::Playing);
                        } else if speed.is_some() {
                            self.set_speed(self.speed, interval);
                        }
                    }
                    Action::Pause => {
                        if let Some(s) = speed {
                            self.speed = s;
                        }
                        *interval = None;
                        self.clock = None;
                        if self.state == RunState::Playing {
                            self.set_state(RunState::Paused);
                        }
                        self.checkpoint(true);
                    }
                    Action::Reset => {
                        if let Some(s) = speed {
                            self.speed = s;
                        }
                        *interval = None;
                        self.clock = None;
                        let core = Core::new(&self.core.scenario)?;
                        self.core = core;
                        self.history.clear();
                        self.last_alarm = false;
                        if let Some(store) = &self.store {
                            let req = CreateSession {
                                scenario: self.core.scenario.clone(),
                                mode: self.mode,
                                speed: self.speed,
                                paused: true,
                            };
                            store.reset(self.id, &req).await.map_err(|e| {
                                tracing::error!(session = %self.id, error = %e, "store: reset");
                                ApiError::Internal
                            })?;
                        }
                        self.state = RunState::Paused;
                        self.event(
                            "state_changed",
                            serde_json::json!({"state": self.state, "speed": self.speed, "reset": true}),
                        );
                        self.update_names();
                    }
                }
                if action != Action::Reset {
                    self.checkpoint(false);
                }
                Reply::Session(Box::new(self.session()))
            }
            Op::Step(n) => {
                check_steps(n, "steps")?;
                if self.state == RunState::Playing {
                    return Err(ApiError::Conflict(
                        "step needs a lockstep session or a paused realtime one".into(),
                    ));
                }
                for i in 0..u64::from(n) {
                    self.step_once();
                    if (i + 1).is_multiple_of(YIELD_EVERY) {
                        tokio::task::yield_now().await;
                    }
                }
                self.publish();
                self.checkpoint(self.core.sim.done());
                if self.core.sim.done() && self.state != RunState::Finished {
                    self.set_state(RunState::Finished);
                }
                Reply::Frame(Box::new(self.core.sim.frame().clone()))
            }
            Op::PutObstacle(spec) => {
                spec.validate()
                    .map_err(|e| ApiError::from_validation(e, ""))?;
                let created = self.core.sim.obstacle_spec(&spec.id).is_none();
                let id = spec.id.clone();
                self.input(Input::ObstaclePut { obstacle: spec }).await?;
                self.event(
                    "obstacles_changed",
                    serde_json::json!({"id": id, "change": if created { "added" } else { "replaced" }}),
                );
                let spec = self.core.obstacle(&id)?;
                Reply::Obstacle {
                    created,
                    spec: Box::new(spec),
                }
            }
            Op::PatchObstacle(id, patch) => {
                let input = self.core.resolve_patch(&id, patch)?;
                self.input(input).await?;
                self.event(
                    "obstacles_changed",
                    serde_json::json!({"id": id, "change": "patched"}),
                );
                let spec = self.core.obstacle(&id)?;
                Reply::Obstacle {
                    created: false,
                    spec: Box::new(spec),
                }
            }
            Op::DeleteObstacle(id) => {
                self.input(Input::ObstacleDelete { id: id.clone() }).await?;
                self.event(
                    "obstacles_changed",
                    serde_json::json!({"id": id, "change": "removed"}),
                );
                Reply::Done
            }
            Op::Target(target) => {
                self.input(Input::Target { target }).await?;
                self.event("target_changed", serde_json::json!({}));
                Reply::Session(Box::new(self.session()))
            }
            Op::Planner(planner) => {
                self.input(Input::Planner { planner }).await?;
                self.update_names();
                self.event(
                    "settings_changed",
                    serde_json::to_value(planner).unwrap_or_default(),
                );
                Reply::Session(Box::new(self.session()))
            }
            Op::Joints(q) => {
                self.input(Input::Joints { q }).await?;
                Reply::Done
            }
            Op::History => {
                let steps = self.core.sim.steps_taken();
                let current = (steps > 0).then(|| self.core.sim.frame());
                Reply::History(Box::new(SessionHistory {
                    stride: self.history.stride(),
                    capacity: u32::try_from(self.history.capacity()).unwrap_or(u32::MAX),
                    steps,
                    frames: self.history.frames_with(current),
                }))
            }
            Op::Delete => {
                *interval = None;
                if let Some(store) = &self.store
                    && let Err(e) = store.delete(self.id).await
                {
                    tracing::error!(session = %self.id, error = %e, "store: delete");
                }
                self.event("session_deleted", serde_json::json!({"id": self.id}));
                tracing::info!(session = %self.id, "session deleted");
                Reply::Done
            }
            Op::Shutdown => {
                *interval = None;
                self.checkpoint(true);
                Reply::Done
            }
        };
        self.update_status();
        Ok(reply)
    }
}
