//! How a session task answers each [`Op`]: the controls (play, pause, reset, speed, step),
//! the [`Update`]s (resolved, logged, then applied, with their event), and the queries.

use std::sync::atomic::Ordering;

use super::SessionTask;
use crate::server::budget;
use crate::server::command::{Op, Reply, Update};
use crate::server::error::ApiError;
use crate::server::events::{Event, ObstacleChange, SessionDeletedDetail, TargetChangedDetail};
use crate::server::history::SessionHistory;
use crate::server::replay::Core;
use crate::server::store::store_unavailable;
use crate::server::types::{
    Action, CreateSession, Mode, RunState, Session, StepStopped, check_speed,
};
use crate::sim::implicit::implicits;

impl SessionTask {
    fn session(&self) -> Session {
        let steps = self.core.sim.steps_taken();
        let frame = (steps > 0).then(|| self.frame().clone());
        Session {
            id: self.id,
            name: self.name.clone(),
            mode: self.mode,
            state: self.state,
            speed: self.speed,
            t: self.core.sim.time(),
            steps,
            subscribers: self.shared.subscribers.load(Ordering::Relaxed),
            memory_bytes: self.charge.bytes(),
            scenario: self.core.scenario(),
            implicits: implicits(&self.core.sim),
            key_points: self.core.key_point_names(),
            links: self.core.link_names(),
            link_radii: self.core.sim.link_radii().to_vec(),
            frame,
            stepping: self.stepping(),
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

    pub(super) async fn handle(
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
                        if let Some(p) = self.stepping() {
                            return Err(ApiError::Conflict(format!(
                                "a step request is under way ({} of {} ticks); wait for its answer or cancel it",
                                p.taken, p.requested
                            )));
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
                        self.stop_steps(StepStopped::Paused);
                        if let Some(s) = speed {
                            self.speed = s;
                        }
                        *interval = None;
                        self.clock = None;
                        self.end_overrun();
                        if self.state == RunState::Playing {
                            self.set_state(RunState::Paused);
                        }
                        self.checkpoint(true);
                    }
                    Action::Reset => {
                        self.stop_steps(StepStopped::Reset);
                        if let Some(s) = speed {
                            self.speed = s;
                        }
                        *interval = None;
                        self.clock = None;
                        self.end_overrun();
                        let scenario = self.core.scenario();
                        self.core = Core::new(&scenario)?;
                        self.history.clear();
                        self.last_alarm = false;
                        if let Some(store) = &self.store {
                            let req = CreateSession {
                                scenario,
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
            // Queued by the task's loop (`queue_step`), never answered here.
            Op::Step(_) => return Err(ApiError::Internal),
            Op::StepCancel => Reply::StepCancelled(self.stop_steps(StepStopped::Cancelled)),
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
                self.stop_steps(StepStopped::Deleted);
                *interval = None;
                self.end_overrun();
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
                self.stop_steps(StepStopped::Shutdown);
                *interval = None;
                self.end_overrun();
                self.checkpoint(true);
                Reply::Done
            }
        };
        self.update_status();
        Ok(reply)
    }

    /// Reserves what an obstacle added or grown adds to the session's estimate (507 when the
    /// memory budget cannot take it); other updates change the estimate little, and are
    /// charged once applied.
    fn reserve_for(&self, update: &Update) -> Result<(), ApiError> {
        let Update::ObstaclePut { obstacle } = update else {
            return Ok(());
        };
        let old = self
            .core
            .sim
            .obstacle_spec(&obstacle.id)
            .map_or(0, |o| budget::obstacle_bytes(o.primitives.len()));
        let new = budget::obstacle_bytes(obstacle.primitives.len());
        if new <= old {
            return Ok(());
        }
        let bytes = self.charge.bytes().saturating_sub(old) + new;
        let what = format!("obstacle {:?}", obstacle.id);
        self.charge.try_resize(bytes, Some(""), &what)
    }

    /// Resolves, logs and applies an update; tells the subscribers; answers what the route
    /// answers (the obstacle for PUT and PATCH, the session for target and planner).
    async fn update(&mut self, update: Update) -> Result<Reply, ApiError> {
        let update = self.core.resolve(update)?;
        let created = match &update {
            Update::ObstaclePut { obstacle } => self.core.sim.obstacle_spec(&obstacle.id).is_none(),
            _ => false,
        };
        self.reserve_for(&update)?;
        let applied = self.input(&update).await;
        // Exact again (also after a refusal, which changed nothing, or a planner update that
        // changed the key points); applied updates are never undone for the budget.
        self.charge.resize(budget::session_bytes(&self.core));
        applied?;
        self.replan_pending = true;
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
