//! Task relaxation and halting: scale the primary task down when an obstacle closes in faster than
//! avoidance can open the gap, halt it before contact, and bound joint accelerations.
//!
//! For every obstacle the caller gives the exact clearance d (m) and the closing speed
//! c = −ḋ = −n·(v_obstacle − v_link) at the closest points (n from link to obstacle); c > 0 approaches.
//! A velocity damper that knows approach from retreat (not only distance, the limitation of
//! MoveIt Servo's collision check discussed in moveit2#409):
//!
//! ```text
//! d_slow(c) = d_stop + d_margin + c·t_slow                      (farther for faster threats)
//! αᵢ = 1                                        if c ≤ 0 (receding or still) or d ≥ d_slow
//! αᵢ = clamp((d − d_stop) / (d_slow − d_stop), 0, 1)            otherwise
//! α  = minᵢ αᵢ, falling at once, rising at most `recovery_rate`/s  (no chatter when a threat recedes)
//! ```
//!
//! The planner applies α as Θ̇ = α·J⁺ẋₑ + (I − α·J⁺J)·drive: as α falls the avoidance drive leaves
//! the null space and can move even the points that the end-effector pose pins. States, in the
//! order they are checked: `collision` (d ≤ 0 for some obstacle), `halted` (α = 0: the task is
//! suspended and the arm only evades), `decelerating` (0 < α < 1), `avoiding` (k > 0), `ok`.
//!
//! Joint accelerations are bounded by scaling the change of Θ̇ uniformly:
//! Θ̇ₖ = Θ̇ₖ₋₁ + s·(Θ̇_cmd − Θ̇ₖ₋₁), s = min(1, a_max·Δt / maxᵢ|Θ̇_cmd,i − Θ̇ₖ₋₁,i|).

use nalgebra::SVector;

/// Settings of the supervisor. Distances in metres, times in seconds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SafetySettings {
    /// Whether the supervisor acts at all (false = the paper's behaviour: the task is never relaxed). Default true.
    pub enabled: bool,
    /// d_stop: clearance at which the task is halted while the obstacle still closes. Default 0.05 m.
    pub stop_distance: f64,
    /// d_margin: slowing starts this far beyond d_stop even for slow threats. Default 0.25 m.
    pub slow_margin: f64,
    /// t_slow: slowing starts c·t_slow farther out for a threat closing at c. Default 8 s.
    pub slow_time: f64,
    /// How fast α may rise again, 1/s. Default 0.25.
    pub recovery_rate: f64,
    /// a_max: bound on every |θ̈ᵢ|, rad/s²; `None` = unbounded. Default 0.5.
    pub max_joint_acceleration: Option<f64>,
}

impl Default for SafetySettings {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl SafetySettings {
    /// The defaults: the one source of the scenario's `planner.safety` defaults too.
    pub const DEFAULT: SafetySettings = SafetySettings {
        enabled: true,
        stop_distance: 0.05,
        slow_margin: 0.25,
        slow_time: 8.0,
        recovery_rate: 0.25,
        max_joint_acceleration: Some(0.5),
    };

    /// The paper's behaviour: no relaxation, no acceleration bound.
    pub const OFF: SafetySettings = SafetySettings {
        enabled: false,
        max_joint_acceleration: None,
        ..Self::DEFAULT
    };
}

/// One obstacle as the supervisor sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threat {
    /// Exact clearance, m (≤ 0 is contact).
    pub distance: f64,
    /// −ḋ at the closest points, m/s (> 0 approaching).
    pub closing_speed: f64,
}

/// What the supervisor decided.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum SafetyState {
    /// Nothing inside the band.
    #[default]
    Ok,
    /// Avoidance active, the task at full speed.
    Avoiding,
    /// The task is scaled down (0 < α < 1).
    Decelerating,
    /// The task is suspended (α = 0); the arm only evades.
    Halted,
    /// Some clearance is ≤ 0.
    Collision,
}

/// The supervisor's output for one tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Assessment {
    /// α applied to the primary task.
    pub task_scale: f64,
    /// Index of the threat that set α (the one with the least αᵢ, else the closest), if any.
    pub limiting: Option<usize>,
}

/// The supervisor: its only state is the last α (for the rate-limited recovery).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Supervisor {
    alpha: f64,
}

impl Default for Supervisor {
    fn default() -> Self {
        Self { alpha: 1.0 }
    }
}

/// αᵢ for one threat.
pub fn threat_scale(threat: &Threat, settings: &SafetySettings) -> f64 {
    if !(threat.distance.is_finite() && threat.closing_speed.is_finite()) {
        return if threat.distance.is_nan() || threat.closing_speed.is_nan() {
            0.0
        } else {
            1.0
        };
    }
    if threat.closing_speed <= 0.0 {
        return 1.0;
    }
    let d_slow =
        settings.stop_distance + settings.slow_margin + threat.closing_speed * settings.slow_time;
    if threat.distance >= d_slow {
        return 1.0;
    }
    ((threat.distance - settings.stop_distance) / (d_slow - settings.stop_distance)).clamp(0.0, 1.0)
}

impl Supervisor {
    /// A supervisor with α = 1.
    pub fn new() -> Self {
        Self::default()
    }

    /// The last α.
    pub fn task_scale(&self) -> f64 {
        self.alpha
    }

    /// A supervisor resuming from the last α of another ([`Supervisor::task_scale`]).
    pub fn resume(alpha: f64) -> Self {
        Self { alpha }
    }

    /// Forget the history (after a reset).
    pub fn reset(&mut self) {
        self.alpha = 1.0;
    }

    /// α for this tick of length `dt` from every obstacle's threat.
    pub fn assess(&mut self, threats: &[Threat], settings: &SafetySettings, dt: f64) -> Assessment {
        if !settings.enabled {
            self.alpha = 1.0;
            return Assessment {
                task_scale: 1.0,
                limiting: None,
            };
        }
        let mut target: f64 = 1.0;
        let mut limiting = None;
        let mut closest = (f64::INFINITY, None);
        for (i, threat) in threats.iter().enumerate() {
            let a = threat_scale(threat, settings);
            if a < target {
                target = a;
                limiting = Some(i);
            }
            if threat.distance < closest.0 {
                closest = (threat.distance, Some(i));
            }
        }
        self.alpha = if target < self.alpha {
            target
        } else {
            (self.alpha + settings.recovery_rate * dt).min(target)
        };
        Assessment {
            task_scale: self.alpha,
            limiting: limiting.or(closest.1),
        }
    }
}

/// The state reported for a tick.
pub fn classify(task_scale: f64, k: f64, min_clearance: Option<f64>) -> SafetyState {
    if min_clearance.is_some_and(|d| d <= 0.0) {
        SafetyState::Collision
    } else if task_scale <= 0.0 {
        SafetyState::Halted
    } else if task_scale < 1.0 {
        SafetyState::Decelerating
    } else if k > 0.0 {
        SafetyState::Avoiding
    } else {
        SafetyState::Ok
    }
}

/// Θ̇ with every |θ̈ᵢ| ≤ a_max: the change from `previous` scaled uniformly.
pub fn limit_acceleration<const N: usize>(
    command: &SVector<f64, N>,
    previous: &SVector<f64, N>,
    max_acceleration: Option<f64>,
    dt: f64,
) -> SVector<f64, N> {
    let Some(a_max) = max_acceleration else {
        return *command;
    };
    let change = command - previous;
    let largest = change.amax();
    let allowed = a_max * dt;
    if largest <= allowed || largest == 0.0 {
        *command
    } else {
        previous + change * (allowed / largest)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn receding_threats_never_slow_the_task() {
        let s = SafetySettings::default();
        assert_eq!(
            threat_scale(
                &Threat {
                    distance: 0.06,
                    closing_speed: -0.1
                },
                &s
            ),
            1.0
        );
        assert_eq!(
            threat_scale(
                &Threat {
                    distance: 0.06,
                    closing_speed: 0.0
                },
                &s
            ),
            1.0
        );
    }

    #[test]
    fn approaching_threats_slow_then_halt() {
        let s = SafetySettings::default();
        let c = 0.05;
        let d_slow = s.stop_distance + s.slow_margin + c * s.slow_time;
        assert_eq!(
            threat_scale(
                &Threat {
                    distance: d_slow + 0.01,
                    closing_speed: c
                },
                &s
            ),
            1.0
        );
        let mid = threat_scale(
            &Threat {
                distance: 0.5 * (d_slow + s.stop_distance),
                closing_speed: c,
            },
            &s,
        );
        assert!((mid - 0.5).abs() < 1e-12);
        assert_eq!(
            threat_scale(
                &Threat {
                    distance: s.stop_distance,
                    closing_speed: c
                },
                &s
            ),
            0.0
        );
        // A faster threat is slowed for from farther away.
        let fast = threat_scale(
            &Threat {
                distance: 1.0,
                closing_speed: 0.5,
            },
            &s,
        );
        let slow = threat_scale(
            &Threat {
                distance: 1.0,
                closing_speed: 0.05,
            },
            &s,
        );
        assert!(fast < slow);
    }

    #[test]
    fn alpha_falls_at_once_and_recovers_slowly() {
        let s = SafetySettings::default();
        let mut sup = Supervisor::new();
        let near = [Threat {
            distance: 0.05,
            closing_speed: 0.1,
        }];
        assert_eq!(sup.assess(&near, &s, 0.01).task_scale, 0.0);
        let gone = [Threat {
            distance: 0.05,
            closing_speed: -0.1,
        }];
        let a = sup.assess(&gone, &s, 0.01).task_scale;
        assert!((a - s.recovery_rate * 0.01).abs() < 1e-15);
        assert_eq!(classify(a, 0.1, Some(0.05)), SafetyState::Decelerating);
        assert_eq!(classify(0.0, 0.1, Some(0.05)), SafetyState::Halted);
        assert_eq!(classify(1.0, 0.1, Some(-0.01)), SafetyState::Collision);
        assert_eq!(classify(1.0, 0.0, None), SafetyState::Ok);
    }

    #[test]
    fn accelerations_are_bounded_uniformly() {
        let prev = SVector::<f64, 3>::new(0.0, 0.1, 0.0);
        let cmd = SVector::<f64, 3>::new(1.0, 0.1, -0.5);
        let out = limit_acceleration(&cmd, &prev, Some(0.5), 0.01);
        assert!(((out - prev).amax() - 0.005).abs() < 1e-15);
        let dir = (out - prev).normalize();
        assert!((dir - (cmd - prev).normalize()).norm() < 1e-12);
        assert_eq!(limit_acceleration(&cmd, &prev, None, 0.01), cmd);
    }
}
