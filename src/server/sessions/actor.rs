//! The task of one session: it owns the session's [`Core`] and answers its [`Op`]s one at a
//! time, ticks it on the realtime [`Clock`] while it plays, publishes each frame into the
//! `watch` and each [`Event`] into the `broadcast`, keeps the [`History`], and records progress
//! and snapshots in the store.
//!
//! Everything a client changes is an [`Update`](crate::server::command::Update): resolved,
//! logged, then applied by [`Core::apply`], which a rebuild from the store replays, so the two
//! paths cannot diverge.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

mod ops;

use tokio::sync::{broadcast, mpsc, watch};
use tokio::time::{Instant, MissedTickBehavior};
use uuid::Uuid;

use super::clock::{Clock, wake_period};
use super::handle::{Cmd, Published, SentEvent, SessionHandle, Shared};
use crate::server::budget::Charge;
use crate::server::command::Op;
use crate::server::events::{
    AlarmDetail, Event, EventMessage, ObstacleChange, ObstaclesChangedDetail, StateChangedDetail,
};
use crate::server::history::History;
use crate::server::metrics::METRICS;
use crate::server::replay::Core;
use crate::server::store::{Store, StoredSession};
use crate::server::types::{Mode, RunState};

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
    /// The session's reservation under the memory budget, resized as obstacles come and go.
    charge: Arc<Charge>,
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
            charge: handle.charge.clone(),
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
        let json = f.to_json().into();
        self.frames.send_replace(Some(Published {
            step: f.step,
            json,
            at: Instant::now(),
            period: self.clock.is_some().then(|| self.period()),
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
}
