//! The planner's settings in a scenario: prediction, envelope, objective, coverage, tracking,
//! singularity handling, safety, and the [`PlannerSpec`] that holds them. The prediction, the
//! envelope, the objective, the coverage and the singularity handling are the core's own types
//! ([`Prediction`], [`Envelope`], [`Objective`], [`Coverage`], [`Singularity`]): their defaults, documentation and
//! JSON are written there once.

use super::*;
// The core's settings types, read and written by scenarios as they are.
pub use crate::frames::Prediction;
pub use crate::geometry::Envelope;
pub use crate::planner::{Coverage, Objective, Singularity};

// The limits of the planner settings: validation and the schema both read these.

/// Largest tracking gain, 1/s.
pub const MAX_GAIN: f64 = 1e3;
/// Largest clearance range, m.
pub const MAX_CLEARANCE_RANGE: f64 = 1e4;
/// Largest guard horizon, s.
pub const MAX_HORIZON: f64 = 1e3;
/// Largest alarm horizon, s.
pub const MAX_ALARM_HORIZON: f64 = 1e4;
/// Largest lookahead, s.
pub const MAX_LOOKAHEAD: f64 = 1e3;
/// Largest stop distance, m.
pub const MAX_STOP_DISTANCE: f64 = 100.0;
/// Largest slow margin, m.
pub const MAX_SLOW_MARGIN: f64 = 100.0;
/// Largest slow time, s.
pub const MAX_SLOW_TIME: f64 = 1e4;
/// Largest recovery rate, 1/s.
pub const MAX_RECOVERY_RATE: f64 = 1e3;
/// Largest joint acceleration bound, rad/s².
pub const MAX_JOINT_ACCELERATION: f64 = 1e4;

/// The primary task ẋₑ = target twist + K·(pose error), with speed limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct TrackingSpec {
    /// K on the position error, 1/s. Default 0.5.
    #[serde(default = "default_gain")]
    #[schemars(range(min = 0.0, max = MAX_GAIN))]
    pub position_gain: f64,
    /// K on the rotation error (log map), 1/s. Default 0.5.
    #[serde(default = "default_gain")]
    #[schemars(range(min = 0.0, max = MAX_GAIN))]
    pub rotation_gain: f64,
    /// Largest |v| of ẋₑ, m/s. Default 1.
    #[serde(default = "default_speed")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_SPEED))]
    pub max_linear_speed: f64,
    /// Largest |ω| of ẋₑ, rad/s. Default 1.
    #[serde(default = "default_speed")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_SPEED))]
    pub max_angular_speed: f64,
}

fn default_gain() -> f64 {
    0.5
}
fn default_speed() -> f64 {
    1.0
}

impl Default for TrackingSpec {
    fn default() -> Self {
        Self {
            position_gain: default_gain(),
            rotation_gain: default_gain(),
            max_linear_speed: default_speed(),
            max_angular_speed: default_speed(),
        }
    }
}

/// How the clearance is kept beyond the paper's null-space term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum SafetyMode {
    /// Velocity dampers on the clearance predicted `horizon` ahead, held by the null space first
    /// and by the task only where the null space cannot (`planner::guard`); the alarm as soon as
    /// a contact is unavoidable.
    #[default]
    Predictive,
    /// The earlier default: the task slowed and halted by the closing speed (`planner::safety`).
    Supervisor,
}

/// Beyond the paper: the predictive guard or the supervisor, and acceleration bounds
/// (`planner::guard`, `planner::safety`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct SafetySpec {
    /// Whether either acts. Default true (false = the paper's behaviour).
    #[serde(default = "default_true")]
    pub enabled: bool,
    /// `"predictive"` (default) or `"supervisor"`.
    #[serde(default)]
    pub mode: SafetyMode,
    /// Predictive: the horizon T over which the clearance is predicted, s. Default 2.
    #[serde(default = "default_horizon")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_HORIZON))]
    pub horizon: f64,
    /// Predictive: how far ahead an unavoidable contact is announced, s. Default 10.
    #[serde(default = "default_alarm_horizon")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_ALARM_HORIZON))]
    pub alarm_horizon: f64,
    /// Predictive: how far ahead the self-motion is rolled out to take the null space's better
    /// side early (`sim::lookahead`), s; 0 = off. Default 40: the null space at the default rate
    /// limits needs tens of seconds to carry a link out of a trap.
    #[serde(default = "default_lookahead")]
    #[schemars(range(min = 0.0, max = MAX_LOOKAHEAD))]
    pub lookahead: f64,
    /// The clearance kept (predictive), or at which the task halts while an obstacle still closes
    /// (supervisor), m. Default 0.05.
    #[serde(default = "default_stop_distance")]
    #[schemars(range(min = 0.0, max = MAX_STOP_DISTANCE))]
    pub stop_distance: f64,
    /// Slowing starts this far beyond the stop distance, m. Default 0.25.
    #[serde(default = "default_slow_margin")]
    #[schemars(range(min = 0.0, max = MAX_SLOW_MARGIN))]
    pub slow_margin: f64,
    /// ... and farther by closing speed × this, s. Default 8.
    #[serde(default = "default_slow_time")]
    #[schemars(range(min = 0.0, max = MAX_SLOW_TIME))]
    pub slow_time: f64,
    /// How fast the task scale may rise again, 1/s. Default 0.25.
    #[serde(default = "default_recovery_rate")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_RECOVERY_RATE))]
    pub recovery_rate: f64,
    /// Bound on every joint acceleration, rad/s²; null = unbounded. Default 0.5.
    #[serde(default = "default_max_joint_acceleration")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_JOINT_ACCELERATION))]
    pub max_joint_acceleration: Option<f64>,
}

fn default_horizon() -> f64 {
    crate::planner::guard::GuardSettings::DEFAULT.horizon
}
fn default_alarm_horizon() -> f64 {
    crate::planner::guard::GuardSettings::DEFAULT.alarm_horizon
}
fn default_lookahead() -> f64 {
    40.0
}
// The supervisor's settings are the planner's own defaults.
const SAFETY: crate::planner::safety::SafetySettings =
    crate::planner::safety::SafetySettings::DEFAULT;

fn default_stop_distance() -> f64 {
    SAFETY.stop_distance
}
fn default_slow_margin() -> f64 {
    SAFETY.slow_margin
}
fn default_slow_time() -> f64 {
    SAFETY.slow_time
}
fn default_recovery_rate() -> f64 {
    SAFETY.recovery_rate
}
fn default_max_joint_acceleration() -> Option<f64> {
    SAFETY.max_joint_acceleration
}

impl Default for SafetySpec {
    fn default() -> Self {
        Self {
            enabled: SAFETY.enabled,
            mode: SafetyMode::default(),
            horizon: default_horizon(),
            alarm_horizon: default_alarm_horizon(),
            lookahead: default_lookahead(),
            stop_distance: default_stop_distance(),
            slow_margin: default_slow_margin(),
            slow_time: default_slow_time(),
            recovery_rate: default_recovery_rate(),
            max_joint_acceleration: default_max_joint_acceleration(),
        }
    }
}

impl SafetySpec {
    /// The planner's settings.
    pub fn to_settings(&self) -> crate::planner::safety::SafetySettings {
        crate::planner::safety::SafetySettings {
            enabled: self.enabled,
            stop_distance: self.stop_distance,
            slow_margin: self.slow_margin,
            slow_time: self.slow_time,
            recovery_rate: self.recovery_rate,
            max_joint_acceleration: self.max_joint_acceleration,
        }
    }

    /// The predictive guard's settings; `None` unless it acts.
    pub fn guard(&self) -> Option<crate::planner::guard::GuardSettings> {
        (self.enabled && self.mode == SafetyMode::Predictive).then_some(
            crate::planner::guard::GuardSettings {
                horizon: self.horizon,
                margin: self.stop_distance,
                alarm_horizon: self.alarm_horizon,
            },
        )
    }

    /// The self-motion lookahead's settings (its horizon 0 when off).
    pub fn lookahead(&self) -> crate::sim::lookahead::LookaheadSettings {
        crate::sim::lookahead::LookaheadSettings {
            horizon: self.lookahead,
            step: 1.0,
            period: 1.0,
            trigger: 2.0 * self.stop_distance,
            gain: 0.02,
        }
    }

    fn validate(&self) -> Result<(), ValidationError> {
        positive(self.horizon, MAX_HORIZON, "horizon")?;
        range(self.lookahead, 0.0, MAX_LOOKAHEAD, "lookahead")?;
        positive(self.alarm_horizon, MAX_ALARM_HORIZON, "alarm_horizon")?;
        range(self.stop_distance, 0.0, MAX_STOP_DISTANCE, "stop_distance")?;
        range(self.slow_margin, 0.0, MAX_SLOW_MARGIN, "slow_margin")?;
        range(self.slow_time, 0.0, MAX_SLOW_TIME, "slow_time")?;
        positive(self.recovery_rate, MAX_RECOVERY_RATE, "recovery_rate")?;
        if let Some(a) = self.max_joint_acceleration {
            positive(a, MAX_JOINT_ACCELERATION, "max_joint_acceleration")?;
        }
        Ok(())
    }
}

/// Planner and loop settings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct PlannerSpec {
    /// Control period Δt, s, in [1e-5, 10]. Default 0.01.
    #[serde(default = "default_dt")]
    #[schemars(range(min = DT_RANGE_S.0, max = DT_RANGE_S.1))]
    pub dt: f64,
    /// k_m, the largest null-space gain, in [0, 1000]. Default 0.1.
    #[serde(default = "default_k_max")]
    #[schemars(range(min = 0.0, max = MAX_K_MAX))]
    pub k_max: f64,
    /// λ, the pseudo-distance below which avoidance engages, in (0, 1e6]. Default 5.
    #[serde(default = "default_lambda")]
    #[schemars(extend("exclusiveMinimum" = 0.0, "maximum" = MAX_LAMBDA))]
    pub lambda: f64,
    /// Obstacle prediction. Default `"exact"`.
    #[serde(default)]
    pub prediction: Prediction,
    /// Superquadric envelope of the true solids. Default `"enclosing"`.
    #[serde(default)]
    pub envelope: Envelope,
    /// Whether the null-space term is applied. Default true (false = the paper's "traditional" planning).
    #[serde(default = "default_true")]
    pub avoidance: bool,
    /// The primary task.
    #[serde(default)]
    pub tracking: TrackingSpec,
    /// Singularity handling.
    #[serde(default)]
    pub singularity: Singularity,
    /// Obstacles whose broad-phase lower bound exceeds this are not measured exactly: the reported
    /// clearance is then that lower bound (≥ this value), m. Default 2.
    #[serde(default = "default_clearance_range")]
    #[schemars(range(min = 0.0, max = MAX_CLEARANCE_RANGE))]
    pub clearance_range: f64,
    /// Objective. Default `"barrier"` (the paper's: `"paper"`).
    #[serde(default)]
    pub objective: Objective,
    /// Link coverage. Default `"continuous"` (the paper's: `"samples"`).
    #[serde(default)]
    pub coverage: Coverage,
    /// Task relaxation, halting, acceleration bounds.
    #[serde(default)]
    pub safety: SafetySpec,
}

fn default_dt() -> f64 {
    0.01
}
fn default_k_max() -> f64 {
    crate::planner::DEFAULT_K_MAX
}
fn default_lambda() -> f64 {
    crate::planner::DEFAULT_LAMBDA
}
fn default_true() -> bool {
    true
}
fn default_clearance_range() -> f64 {
    2.0
}

impl Default for PlannerSpec {
    fn default() -> Self {
        Self {
            dt: default_dt(),
            k_max: default_k_max(),
            lambda: default_lambda(),
            prediction: Prediction::default(),
            envelope: Envelope::default(),
            avoidance: default_true(),
            tracking: TrackingSpec::default(),
            singularity: Singularity::default(),
            clearance_range: default_clearance_range(),
            objective: Objective::default(),
            coverage: Coverage::default(),
            safety: SafetySpec::default(),
        }
    }
}

impl PlannerSpec {
    /// Checks every setting; paths relative to `planner`.
    pub fn validate(&self) -> Result<(), ValidationError> {
        range(self.dt, DT_RANGE_S.0, DT_RANGE_S.1, "dt")?;
        range(self.k_max, 0.0, MAX_K_MAX, "k_max")?;
        positive(self.lambda, MAX_LAMBDA, "lambda")?;
        let t = &self.tracking;
        for (v, f) in [
            (t.position_gain, "position_gain"),
            (t.rotation_gain, "rotation_gain"),
        ] {
            range(v, 0.0, MAX_GAIN, &format!("tracking.{f}"))?;
            if v * self.dt > 1.0 {
                return Err(ValidationError::new(
                    format!("tracking.{f}"),
                    format!(
                        "gain × dt must be <= 1 for a stable explicit-Euler loop (dt = {} s)",
                        self.dt
                    ),
                ));
            }
        }
        positive(t.max_linear_speed, MAX_SPEED, "tracking.max_linear_speed")?;
        positive(t.max_angular_speed, MAX_SPEED, "tracking.max_angular_speed")?;
        range(
            self.singularity.sigma_threshold,
            0.0,
            Singularity::MAX_SIGMA_THRESHOLD,
            "singularity.sigma_threshold",
        )?;
        range(
            self.singularity.max_damping,
            0.0,
            Singularity::MAX_DAMPING,
            "singularity.max_damping",
        )?;
        range(
            self.clearance_range,
            0.0,
            MAX_CLEARANCE_RANGE,
            "clearance_range",
        )?;
        self.safety.validate().map_err(|e| e.under("safety"))?;
        Ok(())
    }
}
