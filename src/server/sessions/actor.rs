//! The task of one session: it owns the session's [`Core`] and answers its [`Op`]s one at a
//! time, ticks it on the realtime [`Clock`] while it plays, publishes each frame into the
//! `watch` and each [`Event`] into the `broadcast`, keeps the [`History`], and records progress
//! and snapshots in the store.
//!
//! A step request does not hold the task for all its ticks: it is queued (`actor/steps.rs`) and
//! taken [`STEP_CHUNK`] of computing at a time, the mailbox read between chunks, so a GET, an
//! update, a pause or a DELETE is answered between two ticks of the longest step.
//!
//! Realtime ticks carry their lateness (`Frame.late`, against [`Clock::due_at`]); the task
//! records it in the simulation's own frame ([`Simulation::set_late`](crate::sim::Simulation::set_late):
//! the simulation knows nothing of wall time), which is the frame it publishes, keeps, answers
//! and snapshots. Overruns go to the metrics and, through [`OverrunWatch`], as one event at
//! their start and one at their end.
//!
//! Everything a client changes is an [`Update`](crate::server::command::Update): resolved,
//! logged, then applied by [`Core::apply`], which a rebuild from the store replays, so the two
//! paths cannot diverge.
//!
//! Re-plan on demand: a realtime session that plays would show an update only at its next
//! tick, up to a period later. Instead, once the mailbox is empty after an applied update (a
//! burst of them costs one re-plan), the task plans the next tick now against the world as now
//! known ([`Simulation::replan`](crate::sim::Simulation::replan): the tick's own steps, the
//! state then put back bit for bit) and publishes that frame marked as a re-plan. It is a
//! re-plan of the current instant, not a tick: its `t` and `step` are the next tick's (the
//! session's `t`), its Θ the state the tick starts from, its Θ̇ what that tick will command
//! unless more changes; the clock, the state, the history and the store never see it, so a
//! rebuild's replay is unchanged, and the tick, when due, publishes the same step again (the
//! frame that counts). A tick due before the re-plan makes it unneeded.

use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

mod ops;
mod steps;

use tokio::sync::{broadcast, mpsc, watch};
use tokio::time::{Instant, MissedTickBehavior};
use uuid::Uuid;

use super::clock::{Clock, wake_period};
use super::handle::{Cmd, Published, SentEvent, SessionHandle, Shared};
use super::overrun::OverrunWatch;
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
use crate::sim::text::{Digits, Text};
use crate::sim::{Frame, FrameMembers};

/// A rebuild's replay yields to the executor this often.
const YIELD_EVERY: u64 = 256;
/// A step request computes this long at most before the task reads its mailbox again (and
/// yields to the executor); at least one tick.
const STEP_CHUNK: Duration = Duration::from_millis(5);
/// A step request under way sends `step_progress` this often (of wall time).
const PROGRESS_EVERY: Duration = Duration::from_millis(100);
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
    overrun: OverrunWatch,
    /// The step request under way first, then those waiting.
    steps: std::collections::VecDeque<steps::StepJob>,
    /// The session's reservation under the memory budget, resized as obstacles come and go.
    charge: Arc<Charge>,
    /// An update was applied since the last frame published: re-plan once the mailbox is empty.
    replan_pending: bool,
    /// The buffer frames are written in, and the numbers' memory, kept from tick to tick.
    json: (Text, Digits),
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
            overrun: OverrunWatch::default(),
            steps: Default::default(),
            charge: handle.charge.clone(),
            replan_pending: false,
            json: Default::default(),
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
                    match cmd.op {
                        Op::Step(n) => self.queue_step(n, cmd.reply),
                        op => {
                            let result = self.handle(op, &mut interval).await;
                            let _ = cmd.reply.send(result);
                        }
                    }
                    if stop {
                        break;
                    }
                }
                now = tick(&mut interval) => {
                    self.realtime_tick(now, &mut interval);
                }
                // After the commands queued (a burst of updates is answered by one re-plan) and
                // a tick due (which answers them itself).
                () = std::future::ready(()), if self.replan_pending => self.replan(),
                () = std::future::ready(()), if !self.steps.is_empty() => {
                    self.step_chunk();
                    // Other sessions on this worker get their turn between chunks.
                    tokio::task::yield_now().await;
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
        let skipped = clock.skipped;
        let n = clock.due(
            now.saturating_duration_since(*epoch),
            self.core.sim.steps_taken(),
        );
        let (epoch, clock) = (*epoch, *clock);
        let dropped = clock.skipped - skipped;
        if dropped > 0 {
            METRICS.ticks_dropped.fetch_add(dropped, Ordering::Relaxed);
            self.overrun.dropped(dropped);
        }
        if n == 0 {
            return;
        }
        let period_s = self.period().as_secs_f64();
        for _ in 0..n {
            if self.core.sim.done() {
                break;
            }
            let start = Instant::now();
            let due = epoch.checked_add(clock.due_at(self.core.sim.steps_taken() + 1));
            let late = due.map_or(0.0, |d| start.saturating_duration_since(d).as_secs_f64());
            METRICS.tick_lateness_seconds.observe(late);
            self.step_once(late);
            if late > period_s {
                METRICS.ticks_overrun.fetch_add(1, Ordering::Relaxed);
            }
            if let Some(d) = self
                .overrun
                .tick(self.core.sim.frame().step, late, period_s, start)
            {
                METRICS.sessions_overrun.fetch_add(1, Ordering::Relaxed);
                tracing::warn!(session = %self.id, step = d.step, late_s = late, period_s, "overrun: a tick started more than a period late");
                self.event(Event::OverrunStarted(d));
            }
        }
        if let Some(d) = self
            .overrun
            .settle(self.core.sim.frame().step, Instant::now())
        {
            self.overrun_ended(d);
        }
        self.publish();
        if self.core.sim.done() {
            *interval = None;
            self.clock = None;
            self.end_overrun();
            self.set_state(RunState::Finished);
            self.checkpoint(true);
        } else if self.last_checkpoint.elapsed() >= CHECKPOINT_EVERY {
            self.checkpoint(false);
        }
        self.update_status();
    }

    /// Ends the overrun under way, if any (the session stops playing).
    fn end_overrun(&mut self) {
        if let Some(d) = self.overrun.end(self.core.sim.frame().step) {
            self.overrun_ended(d);
        }
    }

    fn overrun_ended(&self, d: crate::server::events::OverrunDetail) {
        METRICS.sessions_overrun.fetch_sub(1, Ordering::Relaxed);
        tracing::info!(session = %self.id, ticks = d.ticks, dropped = d.dropped, max_late_s = d.max_late, "overrun ended");
        self.event(Event::OverrunEnded(d));
    }

    /// The current frame: the last tick's, as the simulation holds it (`late` in it).
    fn frame(&self) -> &Frame {
        self.core.sim.frame()
    }

    /// One tick that started `late` s behind its schedule.
    fn step_once(&mut self, late: f64) {
        let start = std::time::Instant::now();
        self.core.sim.step();
        METRICS.step_seconds.observe(start.elapsed().as_secs_f64());
        // In the simulation's own frame, which the task publishes and a snapshot keeps.
        self.core.sim.set_late(late);
        let frame = self.core.sim.frame();
        let alarm = frame.alarm;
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
        // This frame's tick planned against every update so far.
        self.replan_pending = false;
        if self.shared.subscribers.load(Ordering::Relaxed) == 0 {
            return;
        }
        let f = self.core.sim.frame();
        let texts = texts(&self.shared, f, &mut self.json);
        self.frames.send_replace(Some(Published {
            step: f.step,
            texts,
            at: Instant::now(),
            period: self.clock.is_some().then(|| self.period()),
            replan: false,
        }));
    }

    /// Answers the updates applied since the last frame at once, while the session plays in
    /// realtime and someone subscribes: the next tick planned now (`Simulation::replan`), at the
    /// current time, published as a re-plan frame. Nothing else sees it: the simulation's state,
    /// the history, the store and the clock stay as they were, and the tick, when due, plans
    /// again (with any later update) and advances.
    fn replan(&mut self) {
        self.replan_pending = false;
        if self.state != RunState::Playing
            || self.clock.is_none()
            || self.shared.subscribers.load(Ordering::Relaxed) == 0
        {
            return;
        }
        let start = std::time::Instant::now();
        let frame = self.core.sim.replan();
        METRICS
            .replan_seconds
            .observe(start.elapsed().as_secs_f64());
        METRICS.replans.fetch_add(1, Ordering::Relaxed);
        let (step, texts) = (frame.step, texts(&self.shared, frame, &mut self.json));
        self.frames.send_replace(Some(Published {
            step,
            texts,
            at: Instant::now(),
            period: Some(self.period()),
            replan: true,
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

/// A frame's JSON for each selection of members subscribed.
fn texts(shared: &Shared, f: &Frame, json: &mut (Text, Digits)) -> Arc<[(FrameMembers, Arc<str>)]> {
    let selections = shared.selections();
    selections
        .iter()
        .map(|(members, _)| (*members, f.json_in(*members, json).into()))
        .collect()
}
