//! The task of one session: it owns the session's [`Core`] and answers its [`Op`]s one at a
//! time, ticks it on the realtime [`Clock`] while it plays, publishes each frame into the
//! `watch` and each [`Event`] into the `broadcast`, keeps the [`History`], and records progress
//! and snapshots in the store.
//!
//! Everything a client changes is an [`Update`]: resolved, logged, then applied by
//! [`Core::apply`], which a rebuild from the store replays, so the two paths cannot diverge.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use tokio::sync::{broadcast, mpsc, watch};
use tokio::time::{Instant, MissedTickBehavior};
use uuid::Uuid;

use super::clock::{Clock, wake_period};
use super::handle::{Cmd, Published, SentEvent, SessionHandle, Shared};
use crate::server::command::{Op, Reply, Update};
use crate::server::error::ApiError;
use crate::server::events::{
    AlarmDetail, Event, EventMessage, ObstacleChange, ObstaclesChangedDetail, SessionDeletedDetail,
    StateChangedDetail, TargetChangedDetail,
};
use crate::server::history::{History, SessionHistory};
use crate::server::metrics::METRICS;
use crate::server::replay::Core;
use crate::server::store::{Store, StoredSession, store_unavailable};
use crate::server::types::{
    Action, CreateSession, Mode, RunState, Session, check_speed, check_steps,
};

/// Long step requests yield to the executor this often.
const YIELD_EVERY: u64 = 256;
/// Realtime progress is written to the store this often while playing.
const CHECKPOINT_EVERY: Duration = Duration::from_secs(2);
/// A snapshot replaces the progress record this often (and always on pause, finish, shutdown):
/// what a rebuild after a crash replays is at most this much of a session's ticks.
const SNAPSHOT_EVERY: Duration = Duration::from_secs(10);

/// One session's task (see the module).
pub(super) struct SessionTask {
    id: Uuid,
    name: String,
    mode: Mode,
    state: RunState,
    speed: f64,
    core: Core,
    store: Option<Arc<Store>>,
    frames: watch::Sender<Option<Published>>,
    events: broadcast::Sender<SentEvent>,
    shared: Arc<Shared>,
    last_alarm: bool,
    /// While playing: the instant play started and the clock started then.
    clock: Option<(Instant, Clock)>,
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
    /// The task of the session `handle` is the handle of, starting in `state` at `speed`.
    pub(super) fn new(
        handle: &SessionHandle,
        state: RunState,
        speed: f64,
        core: Core,
        store: Option<Arc<Store>>,
        frames: watch::Sender<Option<Published>>,
    ) -> Self {
        Self {
            id: handle.id,
            name: handle.name.clone(),
            mode: handle.mode,
            state,
            speed,
            core,
            store,
            frames,
            events: handle.events.clone(),
            shared: handle.shared.clone(),
            last_alarm: false,
            clock: None,
            last_checkpoint: Instant::now(),
            last_snapshot: None,
            history: History::default(),
        }
    }

    /// Replays what the store holds of it (if anything), then answers commands and ticks until
    /// deleted or shut down.
    pub(super) async fn run(
        mut self,
        mut commands: mpsc::Receiver<Cmd>,
        replay: Option<StoredSession>,
    ) {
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

    /// The wall time between wakes ([`wake_period`]).
    fn period(&self) -> Duration {
        wake_period(self.core.sim.dt(), self.speed)
    }

    fn start_clock(&mut self) -> tokio::time::Interval {
        let now = Instant::now();
        let clock = Clock::start(self.core.sim.steps_taken(), self.core.sim.dt() / self.speed);
        self.clock = Some((now, clock));
        let mut i = tokio::time::interval_at(now + self.period(), self.period());
        i.set_missed_tick_behavior(MissedTickBehavior::Skip);
        i
    }

    fn realtime_tick(&mut self, now: Instant, interval: &mut Option<tokio::time::Interval>) {
        let Some((epoch, clock)) = &mut self.clock else {
            *interval = None;
            return;
        };
        let n = clock.due(
            now.saturating_duration_since(*epoch),
            self.core.sim.steps_taken(),
        );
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
            let detail = AlarmDetail {
                step: f.step,
                d_min: f.d_min,
                active: f.active.clone(),
            };
            self.event(if alarm {
                Event::AlarmRaised(detail)
            } else {
                Event::AlarmCleared(detail)
            });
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

    /// Sends an event to every subscriber, at the session's time.
    fn event(&self, event: Event) {
        let last = matches!(event, Event::SessionDeleted(_));
        let json = EventMessage::new(self.core.sim.time(), event).to_json();
        let _ = self.events.send(SentEvent {
            json: json.into(),
            last,
        });
    }

    fn state_changed(&self, reset: bool) {
        self.event(Event::StateChanged(StateChangedDetail {
            state: self.state,
            speed: self.speed,
            reset,
        }));
    }

    fn obstacle_changed(&self, id: &str, change: ObstacleChange) {
        self.event(Event::ObstaclesChanged(ObstaclesChangedDetail {
            id: id.to_string(),
            change,
        }));
    }

    fn set_state(&mut self, state: RunState) {
        if self.state != state {
            self.state = state;
            self.state_changed(false);
        }
    }

    fn update_status(&self) {
        let mut s = self.shared.lock();
        s.state = self.state;
        s.speed = self.speed;
        s.t = self.core.sim.time();
        s.steps = self.core.sim.steps_taken();
    }

    fn update_names(&self) {
        let mut s = self.shared.lock();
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

    /// Logs, then applies a resolved update: one the store cannot take changes nothing live
    /// (503), one the session refuses is taken out of the log again (and, should that fail, is
    /// refused the same way on replay).
    async fn input(&mut self, input: &Update) -> Result<(), ApiError> {
        let tick = self.core.sim.steps_taken();
        let logged = match &self.store {
            Some(store) => match store.append(self.id, tick, input).await {
                Ok(row) => Some((store, row)),
                Err(e) => {
                    tracing::error!(session = %self.id, error = %e, "store: append");
                    return Err(store_unavailable(&e));
                }
            },
            None => None,
        };
        let applied = self.core.apply(input);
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
                self.state_changed(false);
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
                        self.state_changed(true);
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
            Op::Update(update) => self.update(update).await?,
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
                self.event(Event::SessionDeleted(SessionDeletedDetail {
                    id: self.id.to_string(),
                }));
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

    /// Resolves, logs and applies an update; tells the subscribers; answers what the route
    /// answers (the obstacle for PUT and PATCH, the session for target and planner).
    async fn update(&mut self, update: Update) -> Result<Reply, ApiError> {
        let update = self.core.resolve(update)?;
        let created = match &update {
            Update::ObstaclePut { obstacle } => self.core.sim.obstacle_spec(&obstacle.id).is_none(),
            _ => false,
        };
        self.input(&update).await?;
        Ok(match update {
            Update::ObstaclePut { obstacle } => {
                let change = if created {
                    ObstacleChange::Added
                } else {
                    ObstacleChange::Replaced
                };
                self.obstacle_changed(&obstacle.id, change);
                Reply::Obstacle {
                    created,
                    spec: Box::new(self.core.obstacle(&obstacle.id)?),
                }
            }
            Update::ObstaclePatch { id, .. } => {
                self.obstacle_changed(&id, ObstacleChange::Patched);
                Reply::Obstacle {
                    created: false,
                    spec: Box::new(self.core.obstacle(&id)?),
                }
            }
            Update::ObstacleDelete { id } => {
                self.obstacle_changed(&id, ObstacleChange::Removed);
                Reply::Done
            }
            Update::Target { .. } => {
                self.event(Event::TargetChanged(TargetChangedDetail {}));
                Reply::Session(Box::new(self.session()))
            }
            Update::Planner { planner } => {
                self.update_names();
                self.event(Event::SettingsChanged(planner));
                Reply::Session(Box::new(self.session()))
            }
            Update::Joints { .. } => Reply::Done,
        })
    }
}
