//! The recording's own JSON channels — d̂, clearance, gain, safety — one message per Frame, each
//! with a JSON Schema derived from its type (so schema and messages cannot drift apart).
//!
//! ```text
//! /d_hat      nullspace.DHat       d̂ per obstacle, d̂_min, the active pair, closest key points, λ
//! /clearance  nullspace.Clearance  exact clearance per obstacle (m) and the link it is least to
//! /gain       nullspace.Gain       k [36], σ_min, damping μ, rate scale, tracking error
//! /safety     nullspace.Safety     the supervisor's state, α, the limiting threat, the alarm
//! ```
//!
//! Values are the Frame's, unrounded; `t` is the Frame's time, s.

use schemars::JsonSchema;
use serde::Serialize;

use super::foxglove::Timestamp;
use crate::sim::frame::{
    ActivePoint, EeError, Frame, IdMap, JointLimitFrame, Label, SafetyStateName,
};

/// `/d_hat`: the pseudo-distances of one tick (against the obstacles predicted to t + Δt).
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(title = "nullspace.DHat")]
pub struct DHat<'a> {
    /// The Frame's time.
    pub timestamp: Timestamp,
    /// Time, s.
    pub t: f64,
    /// Index of the control period.
    pub step: u64,
    /// d̂ per obstacle, in scenario order.
    pub d_hat: &'a IdMap<f64>,
    /// d̂_min; null without obstacles.
    pub d_min: Option<f64>,
    /// The obstacle with the least d̂ and its closest key point; null without obstacles.
    pub active: Option<&'a ActivePoint>,
    /// Per obstacle: the key point closest in the pseudo-distance sense.
    pub d_hat_point: &'a IdMap<Label>,
    /// λ: avoidance acts where d̂ < λ.
    pub lambda: f64,
}

/// `/clearance`: exact clearance between the link capsules and the true solids, m.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(title = "nullspace.Clearance")]
pub struct Clearance<'a> {
    /// The Frame's time.
    pub timestamp: Timestamp,
    /// Time, s.
    pub t: f64,
    /// Index of the control period.
    pub step: u64,
    /// Per obstacle, m (values at or above the planner's clearance range are lower bounds).
    pub clearance: &'a IdMap<f64>,
    /// Per obstacle: the link segment of the least clearance.
    pub clearance_link: &'a IdMap<Label>,
}

/// `/gain`: the step's gain and conditioning.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(title = "nullspace.Gain")]
pub struct Gain {
    /// The Frame's time.
    pub timestamp: Timestamp,
    /// Time, s.
    pub t: f64,
    /// Index of the control period.
    pub step: u64,
    /// The adaptive gain k [36].
    pub k: f64,
    /// σ_min of the tool Jacobian.
    pub sigma_min: f64,
    /// Damping μ of the pseudo-inverse (0 = exact).
    pub damping: f64,
    /// Factor (≤ 1) applied to Θ̇ for the joint-rate limits.
    pub rate_scale: f64,
    /// Tracking error norms (m, rad).
    pub ee_error: EeError,
}

/// `/safety`: what the supervisor decided this tick.
#[derive(Debug, Serialize, JsonSchema)]
#[schemars(title = "nullspace.Safety")]
pub struct Safety<'a> {
    /// The Frame's time.
    pub timestamp: Timestamp,
    /// Time, s.
    pub t: f64,
    /// Index of the control period.
    pub step: u64,
    /// `ok` | `avoiding` | `decelerating` | `halted` | `collision`.
    pub state: SafetyStateName,
    /// α applied to the primary task (1 = full).
    pub task_scale: f64,
    /// The limiting threat's obstacle; null when nothing is near.
    pub obstacle: Option<&'a str>,
    /// The link segment it is closest to.
    pub link: Option<&'a str>,
    /// Its clearance, m.
    pub clearance: Option<f64>,
    /// How fast it closes in, m/s (> 0 approaching).
    pub closing_speed: Option<f64>,
    /// A sentence for operators (null when `ok`).
    pub reason: Option<&'a str>,
    /// Contact, or a contact no motion can avoid any more.
    pub alarm: bool,
    /// Why the alarm is raised; null without one.
    pub alarm_reason: Option<&'a str>,
    /// The joint closest to its position limit; absent when the arm has no limits.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint_limit: Option<JointLimitFrame>,
}

impl<'a> DHat<'a> {
    /// The message of `f`.
    pub fn of(f: &'a Frame, timestamp: Timestamp, lambda: f64) -> Self {
        Self {
            timestamp,
            t: f.t,
            step: f.step,
            d_hat: &f.d_hat,
            d_min: f.d_min,
            active: f.active.as_ref(),
            d_hat_point: &f.d_hat_point,
            lambda,
        }
    }
}

impl<'a> Clearance<'a> {
    /// The message of `f`.
    pub fn of(f: &'a Frame, timestamp: Timestamp) -> Self {
        Self {
            timestamp,
            t: f.t,
            step: f.step,
            clearance: &f.clearance,
            clearance_link: &f.clearance_link,
        }
    }
}

impl Gain {
    /// The message of `f`.
    pub fn of(f: &Frame, timestamp: Timestamp) -> Self {
        Self {
            timestamp,
            t: f.t,
            step: f.step,
            k: f.k,
            sigma_min: f.sigma_min,
            damping: f.damping,
            rate_scale: f.rate_scale,
            ee_error: f.ee_error,
        }
    }
}

impl<'a> Safety<'a> {
    /// The message of `f`.
    pub fn of(f: &'a Frame, timestamp: Timestamp) -> Self {
        let s = &f.safety;
        Self {
            timestamp,
            t: f.t,
            step: f.step,
            state: s.state,
            task_scale: s.task_scale,
            obstacle: s.obstacle.as_ref().map(|o| o.as_str()),
            link: s.link.as_ref().map(|l| l.as_str()),
            clearance: s.clearance,
            closing_speed: s.closing_speed,
            reason: s.reason.as_deref(),
            alarm: f.alarm,
            alarm_reason: f.alarm_reason.as_deref(),
            joint_limit: f.joint_limit,
        }
    }
}
