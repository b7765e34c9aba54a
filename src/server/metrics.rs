//! Prometheus metrics, hand-written: a few process-wide atomics and two fixed-bucket histograms,
//! rendered in the text exposition format at `GET /metrics`. (A hand-written exposition keeps
//! the dependency tree small; the metrics crates would add a recorder and a registry for the
//! same dozen series.)
//!
//! Series: `nullspace_sessions`, `nullspace_ws_clients`, `nullspace_store_quarantined_sessions`,
//! `nullspace_sessions_overrun`, `nullspace_memory_reserved_bytes`, `nullspace_memory_budget_bytes`
//! (gauges; the last two `server::budget`); `nullspace_ticks_total`, `nullspace_ticks_overrun_total`,
//! `nullspace_ticks_dropped_total`, `nullspace_replans_total`, `nullspace_frames_sent_total`, `nullspace_frames_dropped_total`,
//! `nullspace_connections_refused_total`, `nullspace_memory_refused_total` (counters);
//! `nullspace_step_seconds` (CPU time of one `Simulation::step`), `nullspace_replan_seconds` (of
//! one `Simulation::replan`),
//! `nullspace_tick_lateness_seconds` (how late each realtime tick started: `Frame.late`) and
//! `nullspace_frame_take_seconds` (a frame's publication to its subscriber's pong, the bound of
//! its age when taken: `in_flight`), histograms.

use std::fmt::Write;
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};

/// Upper bounds of the histogram buckets, s.
const BUCKETS_S: [f64; 14] = [
    1e-5, 2.5e-5, 5e-5, 1e-4, 2.5e-4, 5e-4, 1e-3, 2.5e-3, 5e-3, 1e-2, 2.5e-2, 5e-2, 0.1, 1.0,
];

/// A histogram with fixed buckets (cumulative only when rendered).
#[derive(Debug)]
pub struct Histogram {
    counts: [AtomicU64; BUCKETS_S.len() + 1],
    sum_ns: AtomicU64,
    count: AtomicU64,
}

impl Histogram {
    const fn new() -> Self {
        Self {
            counts: [const { AtomicU64::new(0) }; BUCKETS_S.len() + 1],
            sum_ns: AtomicU64::new(0),
            count: AtomicU64::new(0),
        }
    }

    /// Records one observation, s.
    pub fn observe(&self, seconds: f64) {
        let s = if seconds.is_finite() {
            seconds.max(0.0)
        } else {
            0.0
        };
        let i = BUCKETS_S
            .iter()
            .position(|b| s <= *b)
            .unwrap_or(BUCKETS_S.len());
        self.counts[i].fetch_add(1, Ordering::Relaxed);
        self.sum_ns.fetch_add((s * 1e9) as u64, Ordering::Relaxed);
        self.count.fetch_add(1, Ordering::Relaxed);
    }

    fn render(&self, name: &str, help: &str, out: &mut String) {
        let _ = writeln!(out, "# HELP {name} {help}\n# TYPE {name} histogram");
        let mut cumulative = 0;
        for (i, b) in BUCKETS_S.iter().enumerate() {
            cumulative += self.counts[i].load(Ordering::Relaxed);
            let _ = writeln!(out, "{name}_bucket{{le=\"{b}\"}} {cumulative}");
        }
        cumulative += self.counts[BUCKETS_S.len()].load(Ordering::Relaxed);
        let _ = writeln!(out, "{name}_bucket{{le=\"+Inf\"}} {cumulative}");
        let _ = writeln!(
            out,
            "{name}_sum {}",
            self.sum_ns.load(Ordering::Relaxed) as f64 * 1e-9
        );
        let _ = writeln!(out, "{name}_count {}", self.count.load(Ordering::Relaxed));
    }
}

/// The process's metrics.
#[derive(Debug)]
pub struct Metrics {
    /// Live sessions.
    pub sessions: AtomicI64,
    /// Open WebSocket connections.
    pub ws_clients: AtomicI64,
    /// Stored sessions left unread at start (quarantined).
    pub store_quarantined: AtomicI64,
    /// Realtime sessions in an overrun now (`sessions::overrun`).
    pub sessions_overrun: AtomicI64,
    /// Ticks taken by all sessions.
    pub ticks: AtomicU64,
    /// Realtime ticks that started more than their session's period late.
    pub ticks_overrun: AtomicU64,
    /// Realtime ticks the clock dropped (a backlog past the catch-up limit).
    pub ticks_dropped: AtomicU64,
    /// Re-plans: frames computed between ticks to answer an update (`sessions::actor`).
    pub replans: AtomicU64,
    /// Frame messages sent to subscribers.
    pub frames_sent: AtomicU64,
    /// Frames a subscriber never got because a newer one replaced them.
    pub frames_dropped: AtomicU64,
    /// Connections closed at accept: their client address had as many open as it may.
    pub connections_refused: AtomicU64,
    /// Bytes the live sessions have reserved under the memory budget (their estimates).
    pub memory_reserved: AtomicU64,
    /// The memory budget, bytes.
    pub memory_budget: AtomicU64,
    /// Requests refused because the memory budget could not take them (507).
    pub memory_refused: AtomicU64,
    /// CPU time of one step, s.
    pub step_seconds: Histogram,
    /// CPU time of one re-plan, s.
    pub replan_seconds: Histogram,
    /// Lateness of realtime ticks, s.
    pub tick_lateness_seconds: Histogram,
    /// From a frame's publication until its subscriber took it (its pong came back), s.
    pub frame_take_seconds: Histogram,
}

/// The one instance.
pub static METRICS: Metrics = Metrics {
    sessions: AtomicI64::new(0),
    ws_clients: AtomicI64::new(0),
    store_quarantined: AtomicI64::new(0),
    sessions_overrun: AtomicI64::new(0),
    ticks: AtomicU64::new(0),
    ticks_overrun: AtomicU64::new(0),
    ticks_dropped: AtomicU64::new(0),
    replans: AtomicU64::new(0),
    frames_sent: AtomicU64::new(0),
    frames_dropped: AtomicU64::new(0),
    connections_refused: AtomicU64::new(0),
    memory_reserved: AtomicU64::new(0),
    memory_budget: AtomicU64::new(0),
    memory_refused: AtomicU64::new(0),
    step_seconds: Histogram::new(),
    replan_seconds: Histogram::new(),
    tick_lateness_seconds: Histogram::new(),
    frame_take_seconds: Histogram::new(),
};

/// The text exposition of every series.
pub fn render() -> String {
    let m = &METRICS;
    let mut out = String::with_capacity(4096);
    for (name, kind, help, v) in [
        (
            "nullspace_sessions",
            "gauge",
            "Live sessions.",
            m.sessions.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_ws_clients",
            "gauge",
            "Open WebSocket connections.",
            m.ws_clients.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_store_quarantined_sessions",
            "gauge",
            "Stored sessions left in the store unread at start (their row, an input or their scenario does not parse).",
            m.store_quarantined.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_sessions_overrun",
            "gauge",
            "Realtime sessions in an overrun now: a tick started more than a period late, and not a second on schedule since.",
            m.sessions_overrun.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_ticks_total",
            "counter",
            "Control periods simulated by all sessions.",
            m.ticks.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_ticks_overrun_total",
            "counter",
            "Realtime ticks that started more than their session's period, max(dt/speed, 1 ms), behind schedule.",
            m.ticks_overrun.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_ticks_dropped_total",
            "counter",
            "Realtime ticks never taken: a backlog beyond the catch-up limit (10 a wake) is dropped.",
            m.ticks_dropped.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_replans_total",
            "counter",
            "Frames planned between two realtime ticks to answer an update at once (not ticks: the state does not advance).",
            m.replans.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_frames_sent_total",
            "counter",
            "Frame messages sent to WebSocket subscribers.",
            m.frames_sent.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_frames_dropped_total",
            "counter",
            "Frames a subscriber never got: a newer one replaced them before it had taken the one before.",
            m.frames_dropped.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_connections_refused_total",
            "counter",
            "Connections closed at accept because their client address had as many open as it may.",
            m.connections_refused.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_memory_reserved_bytes",
            "gauge",
            "Memory the live sessions have reserved under the budget: the sum of their estimates (docs/server.md \"Memory budget\").",
            m.memory_reserved.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_memory_budget_bytes",
            "gauge",
            "The memory budget of the sessions (serve --memory-budget).",
            m.memory_budget.load(Ordering::Relaxed) as f64,
        ),
        (
            "nullspace_memory_refused_total",
            "counter",
            "Creates and obstacle additions refused with 507: the memory budget could not take their estimate.",
            m.memory_refused.load(Ordering::Relaxed) as f64,
        ),
    ] {
        let _ = writeln!(
            out,
            "# HELP {name} {help}\n# TYPE {name} {kind}\n{name} {v}"
        );
    }
    m.step_seconds.render(
        "nullspace_step_seconds",
        "Wall time of one simulation step.",
        &mut out,
    );
    m.replan_seconds.render(
        "nullspace_replan_seconds",
        "Wall time of one re-plan (the next tick planned without taking it).",
        &mut out,
    );
    m.tick_lateness_seconds.render(
        "nullspace_tick_lateness_seconds",
        "How long after its due time each realtime tick started (Frame.late).",
        &mut out,
    );
    m.frame_take_seconds.render(
        "nullspace_frame_take_seconds",
        "From a frame's publication until its WebSocket subscriber took it (answered the ping after it).",
        &mut out,
    );
    out
}
