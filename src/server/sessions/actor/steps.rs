//! Step requests: queued in the order they come, the first taken [`STEP_CHUNK`] of computing at
//! a time by the task's loop (which reads the mailbox between chunks), with a `step_progress`
//! event every [`PROGRESS_EVERY`]; a cancel, pause, reset, DELETE or shutdown stops them all, and
//! each answers the ticks it took.

use tokio::sync::oneshot;

use super::{PROGRESS_EVERY, STEP_CHUNK, SessionTask};
use crate::server::command::Reply;
use crate::server::error::ApiError;
use crate::server::events::{Event, StepProgressDetail};
use crate::server::types::{
    RunState, StepCancelResponse, StepProgress, StepResponse, StepStopped, check_steps,
};

/// A step request, under way or waiting.
pub(super) struct StepJob {
    requested: u32,
    taken: u32,
    reply: oneshot::Sender<Result<Reply, ApiError>>,
    /// When it last sent `step_progress` (or started). Wall time of computing, so `std`'s clock.
    last_progress: Option<std::time::Instant>,
}

impl SessionTask {
    /// Queues a step request of `n` ticks; refused at once (422, 409) if it cannot run.
    pub(super) fn queue_step(&mut self, n: u32, reply: oneshot::Sender<Result<Reply, ApiError>>) {
        let refused = check_steps(n, "steps").err().or_else(|| {
            (self.state == RunState::Playing).then(|| {
                ApiError::Conflict("step needs a lockstep session or a paused realtime one".into())
            })
        });
        if let Some(e) = refused {
            let _ = reply.send(Err(e));
            return;
        }
        self.steps.push_back(StepJob {
            requested: n,
            taken: 0,
            reply,
            last_progress: None,
        });
    }

    /// Whether a step request is under way or waiting.
    pub(super) fn stepping(&self) -> Option<StepProgress> {
        let job = self.steps.front()?;
        Some(StepProgress {
            taken: job.taken,
            requested: job.requested,
            queued: u32::try_from(self.steps.len() - 1).unwrap_or(u32::MAX),
        })
    }

    /// Takes ticks of the first step request for up to [`STEP_CHUNK`] (at least one); answers
    /// it once it has taken them all.
    pub(super) fn step_chunk(&mut self) {
        let Some(job) = self.steps.front_mut() else {
            return;
        };
        let (requested, mut taken) = (job.requested, job.taken);
        let started = std::time::Instant::now();
        let last_progress = *job.last_progress.get_or_insert(started);
        while taken < requested {
            self.step_once(0.0);
            taken += 1;
            if started.elapsed() >= STEP_CHUNK {
                break;
            }
        }
        if let Some(job) = self.steps.front_mut() {
            job.taken = taken;
        }
        if taken == requested {
            if let Some(job) = self.steps.pop_front() {
                self.step_done(job, None);
            }
        } else if last_progress.elapsed() >= PROGRESS_EVERY {
            if let Some(job) = self.steps.front_mut() {
                job.last_progress = Some(std::time::Instant::now());
            }
            self.event(Event::StepProgress(StepProgressDetail {
                step: self.core.sim.frame().step,
                taken,
                requested,
            }));
        }
        self.update_status();
    }

    /// Stops every step request (the one under way answers what it took, those waiting 0).
    pub(super) fn stop_steps(&mut self, why: StepStopped) -> StepCancelResponse {
        let mut out = StepCancelResponse {
            cancelled: 0,
            taken: 0,
        };
        while let Some(job) = self.steps.pop_front() {
            out.cancelled += 1;
            out.taken += job.taken;
            self.step_done(job, Some(why));
        }
        out
    }

    /// Answers a step request that ended: its last frame published, progress recorded.
    fn step_done(&mut self, job: StepJob, stopped: Option<StepStopped>) {
        if job.taken > 0 {
            self.publish();
            self.checkpoint(self.core.sim.done());
            if self.core.sim.done() && self.state != RunState::Finished {
                self.set_state(RunState::Finished);
            }
        }
        let reply = StepResponse {
            frame: self.frame().clone(),
            taken: job.taken,
            requested: job.requested,
            stopped,
        };
        let _ = job.reply.send(Ok(Reply::Step(Box::new(reply))));
    }
}
