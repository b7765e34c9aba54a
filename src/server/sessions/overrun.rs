//! Overruns of a realtime session, as a pure state machine: fed each tick's lateness, it says
//! when an overrun starts and when it ends, so a session that stays overloaded sends two events,
//! not one per tick.
//!
//! ```text
//! late(tick)  = start(tick) − due(tick)        (due: Clock::due_at, the schedule kept after drops)
//! overrun     ⇔ late(tick) > period            (period = max(Δt/speed, 1 ms), the wake period)
//! starts:       the first overrun tick while none is under way
//! ends:         no overrun tick for OVERRUN_QUIET of wall time, or the session stops playing
//! ```
//!
//! A tick due between two wakes waits for the next one, so a session that keeps up starts its
//! ticks up to one wake period late: more than that means it could not start a tick before the
//! next wake was due, i.e. it computes slower than it plays.

use std::time::Duration;

use tokio::time::Instant;

use crate::server::events::OverrunDetail;

/// An overrun ends once the ticks have been on schedule this long.
pub const OVERRUN_QUIET: Duration = Duration::from_secs(1);

/// An overrun under way.
#[derive(Debug, Clone, Copy)]
struct Episode {
    detail: OverrunDetail,
    last_over: Instant,
}

/// A session's overrun state.
#[derive(Debug, Default)]
pub struct OverrunWatch {
    episode: Option<Episode>,
}

impl OverrunWatch {
    /// Whether an overrun is under way.
    pub fn active(&self) -> bool {
        self.episode.is_some()
    }

    /// Ticks dropped by the clock: counted into the overrun under way, if any.
    pub fn dropped(&mut self, n: u64) {
        if let Some(e) = &mut self.episode {
            e.detail.dropped += n;
        }
    }

    /// A tick (frame `step`) started `late_s` behind at `now`; `period_s` is the session's wake
    /// period. Answers the detail of an overrun it starts.
    pub fn tick(
        &mut self,
        step: u64,
        late_s: f64,
        period_s: f64,
        now: Instant,
    ) -> Option<OverrunDetail> {
        if late_s <= period_s {
            return None;
        }
        match &mut self.episode {
            Some(e) => {
                e.detail.ticks += 1;
                e.detail.max_late = e.detail.max_late.max(late_s);
                e.detail.period = period_s;
                e.last_over = now;
                None
            }
            None => {
                let detail = OverrunDetail {
                    step,
                    period: period_s,
                    max_late: late_s,
                    ticks: 1,
                    dropped: 0,
                };
                self.episode = Some(Episode {
                    detail,
                    last_over: now,
                });
                Some(detail)
            }
        }
    }

    /// After a wake's ticks, at `now` with frame `step`: the detail of the overrun that ends
    /// because no tick overran for [`OVERRUN_QUIET`].
    pub fn settle(&mut self, step: u64, now: Instant) -> Option<OverrunDetail> {
        let quiet = self
            .episode
            .is_some_and(|e| now.saturating_duration_since(e.last_over) >= OVERRUN_QUIET);
        if quiet { self.end(step) } else { None }
    }

    /// The session stopped playing at frame `step`: the detail of the overrun that ends.
    pub fn end(&mut self, step: u64) -> Option<OverrunDetail> {
        self.episode
            .take()
            .map(|e| OverrunDetail { step, ..e.detail })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    #[test]
    fn late_within_a_period_is_no_overrun() {
        let mut w = OverrunWatch::default();
        let t0 = Instant::now();
        assert_eq!(w.tick(1, 0.01, 0.01, t0), None);
        assert_eq!(w.tick(2, 0.0, 0.01, t0), None);
        assert!(!w.active());
        assert_eq!(w.settle(2, t0 + ms(5000)), None);
    }

    #[test]
    fn one_start_and_one_end_however_many_ticks_overrun() {
        let mut w = OverrunWatch::default();
        let t0 = Instant::now();
        let start = w.tick(7, 0.05, 0.01, t0).expect("starts");
        assert_eq!((start.step, start.ticks, start.max_late), (7, 1, 0.05));
        for k in 0..100 {
            assert_eq!(
                w.tick(8 + k, 0.02 + k as f64 * 1e-3, 0.01, t0 + ms(k)),
                None
            );
        }
        w.dropped(15);
        // On time, but not yet for OVERRUN_QUIET since the last overrun tick (at 99 ms).
        assert_eq!(w.tick(200, 0.0, 0.01, t0 + ms(500)), None);
        assert_eq!(w.settle(200, t0 + ms(1098)), None);
        let end = w.settle(210, t0 + ms(1099)).expect("ends");
        assert_eq!((end.step, end.ticks, end.dropped), (210, 101, 15));
        assert!((end.max_late - 0.119).abs() < 1e-12);
        assert!(!w.active());
        // A new overrun starts anew.
        assert_eq!(
            w.tick(300, 0.5, 0.01, t0 + ms(2000)).map(|d| d.ticks),
            Some(1)
        );
    }

    #[test]
    fn stopping_ends_an_overrun_under_way_only() {
        let mut w = OverrunWatch::default();
        assert_eq!(w.end(3), None);
        w.tick(4, 1.0, 0.01, Instant::now());
        assert_eq!(w.end(9).map(|d| (d.step, d.ticks)), Some((9, 1)));
        assert_eq!(w.end(9), None);
    }
}
