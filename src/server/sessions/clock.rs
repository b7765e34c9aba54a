//! The realtime clock of a playing session, as pure arithmetic: given the wall time since play
//! (pauses never count: the clock is started anew on every play), the wall time of one tick and
//! the ticks already taken, how many ticks are due now. The session actor only feeds it
//! `tokio::time::Instant`s; the tests here feed it numbers.

use std::time::Duration;

/// Most ticks one realtime wake takes to catch up; a backlog beyond that is dropped.
pub const MAX_CATCH_UP: u64 = 10;

/// The wall time between wakes for a tick of `dt` s at `speed`: Δt/speed, at least 1 ms, at
/// most a day (a speed as small as 5e-324 is valid and must overflow neither the Duration nor
/// an Instant).
pub fn wake_period(dt: f64, speed: f64) -> Duration {
    Duration::from_secs_f64((dt / speed).clamp(1e-3, 86_400.0))
}

/// The wall-clock anchor of a playing realtime session.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    /// Wall time of one tick, s (Δt/speed).
    pub tick_s: f64,
    /// Ticks taken when play started.
    pub epoch_step: u64,
    /// Ticks dropped after falling more than [`MAX_CATCH_UP`] behind.
    pub skipped: u64,
}

impl Clock {
    /// A clock started now, `steps` ticks into the run, ticking every `tick_s` s of wall time.
    pub fn start(steps: u64, tick_s: f64) -> Self {
        Self {
            tick_s,
            epoch_step: steps,
            skipped: 0,
        }
    }

    /// How many ticks to take at `elapsed` wall time since [`Clock::start`] with `taken` ticks
    /// taken: every tick due, `floor(elapsed / tick_s)`, less those taken and those dropped,
    /// at most [`MAX_CATCH_UP`]; what is beyond is dropped for good (session time then lags the
    /// wall clock rather than bursting) and counted in `skipped`.
    pub fn due(&mut self, elapsed: Duration, taken: u64) -> u64 {
        // A wake lands on k·period exactly: the epsilon keeps k·period/period from flooring to
        // k − 1 in floating point.
        let due_total = (elapsed.as_secs_f64() / self.tick_s + 1e-6).floor() as u64;
        let target = (self.epoch_step + due_total).saturating_sub(self.skipped);
        let n = target.saturating_sub(taken);
        if n > MAX_CATCH_UP {
            self.skipped += n - MAX_CATCH_UP;
            MAX_CATCH_UP
        } else {
            n
        }
    }

    /// When the tick that makes `steps` ticks taken became due, as wall time since
    /// [`Clock::start`]: `(steps − epoch_step + skipped)·tick_s`, the schedule [`Clock::due`]
    /// follows (dropped ticks shift it: a tick is late against the schedule it could still
    /// keep, not against ticks given up). Zero for a tick taken before the clock started.
    pub fn due_at(&self, steps: u64) -> Duration {
        let ticks = (steps + self.skipped).saturating_sub(self.epoch_step);
        Duration::try_from_secs_f64(ticks as f64 * self.tick_s).unwrap_or(Duration::MAX)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ms(n: u64) -> Duration {
        Duration::from_millis(n)
    }

    #[test]
    fn one_tick_per_period_on_time() {
        let mut c = Clock::start(0, 0.01);
        let mut taken = 0;
        for k in 1..=500u64 {
            let n = c.due(ms(10 * k), taken);
            assert_eq!(n, 1, "wake {k}");
            taken += n;
        }
        assert_eq!(c.skipped, 0);
    }

    #[test]
    fn nothing_due_before_the_first_period() {
        let mut c = Clock::start(7, 0.01);
        assert_eq!(c.due(ms(0), 7), 0);
        assert_eq!(c.due(ms(9), 7), 0);
        assert_eq!(c.due(ms(10), 7), 1);
    }

    #[test]
    fn a_late_wake_catches_up_to_the_limit_and_drops_the_rest() {
        let mut c = Clock::start(100, 0.01);
        // 25 ticks due at once: 10 taken, 15 dropped for good.
        assert_eq!(c.due(ms(250), 100), MAX_CATCH_UP);
        assert_eq!(c.skipped, 15);
        // Back on time: one per period, shifted by the dropped ticks.
        assert_eq!(c.due(ms(260), 110), 1);
        assert_eq!(c.due(ms(270), 111), 1);
    }

    #[test]
    fn a_small_backlog_is_taken_whole() {
        let mut c = Clock::start(0, 0.01);
        assert_eq!(c.due(ms(40), 0), 4);
        assert_eq!(c.skipped, 0);
    }

    #[test]
    fn speed_scales_the_tick() {
        // Δt = 10 ms at ×2: a tick every 5 ms of wall time.
        let mut c = Clock::start(0, 0.01 / 2.0);
        assert_eq!(c.due(ms(100), 0), MAX_CATCH_UP);
        let mut c = Clock::start(0, 0.01 / 2.0);
        assert_eq!(c.due(ms(50), 0), 10);
    }

    #[test]
    fn due_at_is_the_instant_due_counted_the_tick() {
        let mut c = Clock::start(5, 0.01);
        // The tick making 6 taken was due after one period; 7 after two.
        assert_eq!(c.due_at(6), ms(10));
        assert_eq!(c.due_at(7), ms(20));
        assert_eq!(c.due_at(5), ms(0));
        // After 15 dropped, the 10 taken at 250 ms were due at 160 … 250 ms.
        let mut c2 = Clock::start(0, 0.01);
        assert_eq!(c2.due(ms(250), 0), MAX_CATCH_UP);
        assert!((c2.due_at(1).as_secs_f64() - 0.16).abs() < 1e-9);
        assert!((c2.due_at(10).as_secs_f64() - 0.25).abs() < 1e-9);
        // Each is due exactly when `due` first counts it.
        for k in 1..=20u64 {
            let at = c.due_at(5 + k);
            assert_eq!(c.due(at, 5 + k - 1), 1, "tick {k}");
        }
    }

    #[test]
    fn wake_period_is_clamped() {
        assert_eq!(wake_period(0.01, 1.0), ms(10));
        assert_eq!(wake_period(0.01, 100.0), ms(1));
        assert_eq!(wake_period(0.01, 5e-324), Duration::from_secs(86_400));
    }
}
