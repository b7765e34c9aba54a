//! The memory budget: an estimate of what each session holds, from its scenario, and one
//! budget for all of them; a create (or an obstacle added) beyond it is refused with 507 and
//! the figures, never an out-of-memory kill.
//!
//! ```text
//! session_bytes = SESSION_BYTES
//!               + Σ_obstacles (OBSTACLE_BYTES + PRIMITIVE_BYTES · primitives)
//!               + HISTORY_FRAMES · frame_bytes
//! frame_bytes   = FRAME_BYTES + FRAME_KEY_POINT_BYTES · key_points
//!               + FRAME_JOINT_BYTES · joints + FRAME_OBSTACLE_BYTES · obstacles
//! ```
//!
//! The history is counted full from the start ([`HISTORY_FRAMES`]: the kept frames and their
//! spares, `server::history`): a session grows into it as it runs, and a budget that counted
//! only what a new session holds would let a thousand paused sessions in that later outgrow
//! the machine. It dominates: ≈ 200 B per obstacle per frame, so ≈ 205 KiB per obstacle.
//!
//! The constants were measured (docs/server.md "Memory budget"): the bytes a session's core,
//! first step and full history allocate (a counting allocator, `tests/no_alloc.rs`, which
//! keeps the estimate within 20 % of them), then the server's resident set after sessions of
//! a few sizes ran until their histories were full (0.93 to 0.98 of the estimate). Not
//! counted: what a request holds while it is answered (a `GET …/history` copies the history
//! once more), `POST /simulate`'s stream (flat: a few [`CHUNK_BYTES`](super::chunked::CHUNK_BYTES)),
//! the store.
//!
//! The budget is one atomic counter of reserved bytes: a reservation is a compare-and-swap
//! that checks `reserved + bytes ≤ budget`, so concurrent creates cannot pass it together; the
//! registry takes it under its map's lock with the session count. Each session holds a
//! [`Charge`]: its bytes, given back when it is deleted (or dropped).

use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use super::error::{ApiError, MemoryFigures};
use super::history::HISTORY_CAPACITY;
use super::metrics::METRICS;
use super::replay::Core;

/// What a session holds whatever its scenario: its task, handle, channels (64 commands, 64
/// events), the latest frame's JSON, its status, bytes.
pub const SESSION_BYTES: u64 = 64 << 10;
/// Per obstacle: its spec, solid, envelope and prediction in the core (≈ 1.6 KiB measured),
/// the planner's per-obstacle state after a step (≈ 1.2 KiB), its share of the published
/// frame's JSON (≈ 0.2 KiB), bytes.
pub const OBSTACLE_BYTES: u64 = 3 << 10;
/// Per primitive: its shape, implicit and broad-phase data (≈ 610 B measured in the core,
/// ≈ 150 B in the planner's state), bytes.
pub const PRIMITIVE_BYTES: u64 = 800;
/// Frames the history holds at most: kept and spare together (`server::history`).
pub const HISTORY_FRAMES: u64 = HISTORY_CAPACITY as u64 + 1;
/// A frame without its per-key-point, per-joint and per-obstacle parts (pose, target, error,
/// safety record, the Vec headers), bytes (≈ 1.3 KiB measured).
pub const FRAME_BYTES: u64 = 1400;
/// Per key point per frame: its position (3 × f64), bytes.
pub const FRAME_KEY_POINT_BYTES: u64 = 24;
/// Per joint per frame: Θ and Θ̇ (2 × f64), bytes.
pub const FRAME_JOINT_BYTES: u64 = 16;
/// Per obstacle per frame: d̂, clearance, the closest key point and link, the pose (five
/// entries of the frame's per-obstacle maps, ids shared), bytes (≈ 194 B measured).
pub const FRAME_OBSTACLE_BYTES: u64 = 200;
/// The share of the machine's memory the default budget is ([`default_budget`]), percent.
pub const DEFAULT_SHARE_PERCENT: u64 = 50;
/// The default budget where the machine's memory cannot be read (not Linux), bytes (4 GiB).
pub const FALLBACK_BUDGET: u64 = 4 << 30;

/// The estimate of one obstacle of `primitives` primitives: its state and its share of every
/// frame of the history.
pub fn obstacle_bytes(primitives: usize) -> u64 {
    OBSTACLE_BYTES + PRIMITIVE_BYTES * primitives as u64 + HISTORY_FRAMES * FRAME_OBSTACLE_BYTES
}

/// The estimate of the memory a session of `core` holds once its history is full, bytes (see
/// the module docs).
pub fn session_bytes(core: &Core) -> u64 {
    let obstacles: u64 = core
        .sim
        .obstacle_specs()
        .map(|o| obstacle_bytes(o.primitives.len()))
        .sum();
    let frame = FRAME_BYTES
        + FRAME_KEY_POINT_BYTES * core.sim.key_point_names().len() as u64
        + FRAME_JOINT_BYTES * core.sim.joints().len() as u64;
    SESSION_BYTES + obstacles + HISTORY_FRAMES * frame
}

/// The default budget: [`DEFAULT_SHARE_PERCENT`] of the machine's memory, which is the least of
/// `MemTotal` (`/proc/meminfo`) and the cgroup's `memory.max` (a container's limit);
/// [`FALLBACK_BUDGET`] when neither can be read. The other half is left to what requests hold
/// while they are answered and to the rest of the machine.
pub fn default_budget() -> u64 {
    let total = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| meminfo_total(&text));
    let cgroup = std::fs::read_to_string("/sys/fs/cgroup/memory.max")
        .ok()
        .and_then(|text| text.trim().parse::<u64>().ok());
    match total.into_iter().chain(cgroup).min() {
        Some(bytes) => bytes / 100 * DEFAULT_SHARE_PERCENT,
        None => FALLBACK_BUDGET,
    }
}

/// `MemTotal` of a `/proc/meminfo` text, bytes.
fn meminfo_total(text: &str) -> Option<u64> {
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: u64 = line
        .trim_start_matches("MemTotal:")
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    kib.checked_mul(1024)
}

/// The budget and the bytes reserved under it.
#[derive(Debug)]
pub struct Budget {
    limit: u64,
    reserved: AtomicU64,
}

impl Budget {
    /// A budget of `limit` bytes, nothing reserved.
    pub fn new(limit: u64) -> Self {
        METRICS.memory_budget.store(limit, Ordering::Relaxed);
        Self {
            limit,
            reserved: AtomicU64::new(0),
        }
    }

    /// The budget, bytes.
    pub fn limit(&self) -> u64 {
        self.limit
    }

    /// Reserved now, bytes.
    pub fn reserved(&self) -> u64 {
        self.reserved.load(Ordering::Acquire)
    }

    /// Reserves `bytes` if they fit (one compare-and-swap); else a 507 naming `field`.
    fn take(&self, bytes: u64, field: Option<&str>, what: &str) -> Result<(), ApiError> {
        let fits = |r: u64| r.checked_add(bytes).filter(|n| *n <= self.limit);
        match self
            .reserved
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, fits)
        {
            Ok(_) => {
                METRICS.memory_reserved.fetch_add(bytes, Ordering::Relaxed);
                Ok(())
            }
            Err(reserved) => {
                METRICS.memory_refused.fetch_add(1, Ordering::Relaxed);
                Err(ApiError::InsufficientStorage {
                    message: format!(
                        "{what} needs an estimated {} MiB; {} MiB of the memory budget of {} MiB \
                         are reserved (serve --memory-budget; docs/server.md \"Memory budget\")",
                        mib(bytes),
                        mib(reserved),
                        mib(self.limit)
                    ),
                    field: field.map(str::to_string),
                    figures: MemoryFigures {
                        requested_bytes: bytes,
                        reserved_bytes: reserved,
                        budget_bytes: self.limit,
                    },
                })
            }
        }
    }

    /// Reserves `bytes` whether or not they fit (a session rebuilt from the store).
    fn force(&self, bytes: u64) {
        self.reserved.fetch_add(bytes, Ordering::AcqRel);
        METRICS.memory_reserved.fetch_add(bytes, Ordering::Relaxed);
    }

    fn give(&self, bytes: u64) {
        // Never below zero, whatever the order of the calls.
        let _ = self
            .reserved
            .fetch_update(Ordering::AcqRel, Ordering::Acquire, |r| {
                Some(r.saturating_sub(bytes))
            });
        let _ = METRICS
            .memory_reserved
            .fetch_update(Ordering::Relaxed, Ordering::Relaxed, |r| {
                Some(r.saturating_sub(bytes))
            });
    }
}

/// MiB with one decimal, for messages.
fn mib(bytes: u64) -> String {
    format!("{:.1}", bytes as f64 / f64::from(1 << 20))
}

/// What one session has reserved; given back by [`Charge::release`] or on drop. The mutex is
/// held only to read or change the count (no `.await` inside).
#[derive(Debug)]
pub struct Charge {
    budget: Arc<Budget>,
    /// `None` once released: a resize after that reserves nothing.
    bytes: Mutex<Option<u64>>,
}

impl Charge {
    /// Reserves `bytes` for a new session (507 naming `field` when they do not fit).
    pub fn take(budget: &Arc<Budget>, bytes: u64, field: &str) -> Result<Self, ApiError> {
        budget.take(bytes, Some(field), "this session")?;
        Ok(Self {
            budget: budget.clone(),
            bytes: Mutex::new(Some(bytes)),
        })
    }

    /// Reserves `bytes` whether or not they fit (a session rebuilt from the store: it existed).
    pub fn force(budget: &Arc<Budget>, bytes: u64) -> Self {
        budget.force(bytes);
        Self {
            budget: budget.clone(),
            bytes: Mutex::new(Some(bytes)),
        }
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, Option<u64>> {
        self.bytes.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Reserved now, bytes (0 once released).
    pub fn bytes(&self) -> u64 {
        self.lock().unwrap_or(0)
    }

    /// Becomes `bytes`: a growth must fit (507 naming `field`, `what` in the message), a
    /// shrink gives back at once.
    pub fn try_resize(&self, bytes: u64, field: Option<&str>, what: &str) -> Result<(), ApiError> {
        let mut held = self.lock();
        let Some(old) = *held else { return Ok(()) };
        if bytes > old {
            self.budget.take(bytes - old, field, what)?;
        } else {
            self.budget.give(old - bytes);
        }
        *held = Some(bytes);
        Ok(())
    }

    /// Becomes `bytes`, fitting or not (the estimate after an update that was applied).
    pub fn resize(&self, bytes: u64) {
        let mut held = self.lock();
        let Some(old) = *held else { return };
        if bytes > old {
            self.budget.force(bytes - old);
        } else {
            self.budget.give(old - bytes);
        }
        *held = Some(bytes);
    }

    /// Gives everything back (the session is deleted); later resizes reserve nothing.
    pub fn release(&self) {
        if let Some(bytes) = self.lock().take() {
            self.budget.give(bytes);
        }
    }
}

impl Drop for Charge {
    fn drop(&mut self) {
        self.release();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_reservation_beyond_the_budget_is_refused_with_the_figures() {
        let budget = Arc::new(Budget::new(1000));
        let a = Charge::take(&budget, 600, "scenario").unwrap();
        let e = Charge::take(&budget, 500, "scenario").unwrap_err();
        match &e {
            ApiError::InsufficientStorage { field, figures, .. } => {
                assert_eq!(field.as_deref(), Some("scenario"));
                assert_eq!(
                    *figures,
                    MemoryFigures {
                        requested_bytes: 500,
                        reserved_bytes: 600,
                        budget_bytes: 1000
                    }
                );
            }
            other => panic!("{other:?}"),
        }
        assert_eq!(e.status().as_u16(), 507);
        drop(a);
        assert_eq!(budget.reserved(), 0);
        let _b = Charge::take(&budget, 1000, "scenario").unwrap();
    }

    #[test]
    fn resizes_and_release_keep_the_count() {
        let budget = Arc::new(Budget::new(1000));
        let c = Charge::take(&budget, 100, "scenario").unwrap();
        c.try_resize(900, None, "x").unwrap();
        assert!(c.try_resize(1001, None, "x").is_err());
        assert_eq!(budget.reserved(), 900);
        c.try_resize(50, None, "x").unwrap();
        assert_eq!(budget.reserved(), 50);
        c.resize(2000);
        assert_eq!(budget.reserved(), 2000);
        c.release();
        c.resize(10);
        assert_eq!((budget.reserved(), c.bytes()), (0, 0));
        drop(c);
        assert_eq!(budget.reserved(), 0);
        let forced = Charge::force(&budget, 5000);
        assert_eq!(budget.reserved(), 5000);
        drop(forced);
        assert_eq!(budget.reserved(), 0);
    }

    #[test]
    fn concurrent_takes_never_pass_the_budget() {
        let budget = Arc::new(Budget::new(10_000));
        let kept: Vec<Charge> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..8)
                .map(|_| {
                    let budget = &budget;
                    s.spawn(move || {
                        (0..100)
                            .filter_map(|_| Charge::take(budget, 300, "scenario").ok())
                            .collect::<Vec<_>>()
                    })
                })
                .collect();
            handles
                .into_iter()
                .flat_map(|h| h.join().unwrap())
                .collect()
        });
        assert_eq!(kept.len(), 33);
        assert_eq!(budget.reserved(), 9900);
    }

    #[test]
    fn meminfo_total_is_read_in_bytes() {
        let text = "MemTotal:       16318540 kB\nMemFree:         1234 kB\n";
        assert_eq!(meminfo_total(text), Some(16318540 * 1024));
        assert_eq!(meminfo_total("nothing"), None);
        assert!(default_budget() > 0);
    }
}
