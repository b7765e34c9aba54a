//! The Frame: what one control period reports (DESIGN §3), a WebSocket message and a JSON Lines row.
//!
//! Maps keyed by obstacle id are ordered Vecs serialised as JSON objects in scenario order
//! ([`IdMap`]); names are shared `Arc<str>`, so filling a Frame allocates nothing once warmed up.

use std::fmt;
use std::sync::Arc;

use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::scenario::{PoseSpec, TwistSpec};

macro_rules! shared_name {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
        pub struct $name(pub Arc<str>);

        impl $name {
            /// The name as a string slice.
            pub fn as_str(&self) -> &str {
                &self.0
            }

            /// Makes this the same shared name as `other`, without touching the reference
            /// counts when it already is (the per-tick case).
            #[inline]
            pub fn assign(&mut self, other: &Self) {
                if !Arc::ptr_eq(&self.0, &other.0) {
                    self.0 = Arc::clone(&other.0);
                }
            }
        }

        impl From<&str> for $name {
            fn from(s: &str) -> Self {
                Self(Arc::from(s))
            }
        }

        impl fmt::Display for $name {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(&self.0)
            }
        }

        impl Serialize for $name {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str(&self.0)
            }
        }

        impl schemars::JsonSchema for $name {
            fn schema_name() -> std::borrow::Cow<'static, str> {
                std::borrow::Cow::Borrowed(stringify!($name))
            }
            fn json_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
                schemars::json_schema!({"type": "string"})
            }
        }

        impl<'de> Deserialize<'de> for $name {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = String::deserialize(d)?;
                Ok(Self(Arc::from(s)))
            }
        }
    };
}

shared_name!(
    /// An obstacle's id (unique in a simulation; `[A-Za-z0-9_.-]{1,64}`).
    ObstacleId
);
shared_name!(
    /// The name of a key point (`W`, `M1`, `S-E1@0.250`) or of a link segment (`S-E1`).
    Label
);

/// A map from obstacle id to a value, in scenario order; a JSON object on the wire.
#[derive(Debug, Clone, PartialEq)]
pub struct IdMap<T>(pub Vec<(ObstacleId, T)>);

impl<T> Default for IdMap<T> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<T> IdMap<T> {
    /// The value of `id`, if present.
    pub fn get(&self, id: &str) -> Option<&T> {
        self.0
            .iter()
            .find(|(k, _)| k.as_str() == id)
            .map(|(_, v)| v)
    }

    /// Entries in order.
    pub fn iter(&self) -> impl Iterator<Item = (&ObstacleId, &T)> {
        self.0.iter().map(|(k, v)| (k, v))
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether it has no entries.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Refills the map in place from `(id, value)` entries: ids are shared names, so an
    /// unchanged id costs nothing (clearing and pushing would clone and drop every one of them
    /// on every tick). `assign` writes a value into an existing slot.
    pub fn refill<'a, V>(
        &mut self,
        entries: impl IntoIterator<Item = (&'a ObstacleId, V)>,
        mut assign: impl FnMut(&mut T, V),
        new: impl Fn(V) -> T,
    ) {
        let mut n = 0;
        for (id, value) in entries {
            match self.0.get_mut(n) {
                Some((k, v)) => {
                    k.assign(id);
                    assign(v, value);
                }
                None => self.0.push((id.clone(), new(value))),
            }
            n += 1;
        }
        self.0.truncate(n);
    }
}

impl<T: Serialize> Serialize for IdMap<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_map(self.0.iter().map(|(k, v)| (k.as_str(), v)))
    }
}

impl<T: schemars::JsonSchema> schemars::JsonSchema for IdMap<T> {
    fn schema_name() -> std::borrow::Cow<'static, str> {
        format!("IdMap_{}", T::schema_name()).into()
    }
    fn inline_schema() -> bool {
        true
    }
    fn json_schema(generator: &mut schemars::SchemaGenerator) -> schemars::Schema {
        let value = generator.subschema_for::<T>();
        schemars::json_schema!({
            "type": "object",
            "description": "Keyed by obstacle id, in scenario order.",
            "additionalProperties": value
        })
    }
}

impl<'de, T: Deserialize<'de>> Deserialize<'de> for IdMap<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V<T>(std::marker::PhantomData<T>);
        impl<'de, T: Deserialize<'de>> Visitor<'de> for V<T> {
            type Value = IdMap<T>;
            fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str("an object keyed by obstacle id")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Self::Value, A::Error> {
                let mut out = Vec::new();
                while let Some((k, v)) = map.next_entry::<String, T>()? {
                    out.push((ObstacleId(Arc::from(k)), v));
                }
                Ok(IdMap(out))
            }
        }
        d.deserialize_map(V(std::marker::PhantomData))
    }
}

/// The active pair of the objective: the obstacle with the least d̂ and its closest key point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct ActivePoint {
    /// Obstacle id.
    pub obstacle: ObstacleId,
    /// Key point name.
    pub key_point: Label,
}

/// Norms of the tracking error.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct EeError {
    /// |p_target − p_ee|, m.
    pub position: f64,
    /// |log(R_target·R_eeᵀ)|, rad.
    pub rotation: f64,
}

/// One control period. `q`, `ee`, `obstacles` and `clearance` are the state at time `t`; `qdot`,
/// `d_hat`, `d_min`, `active` and `k` are the planner's decision at `t`, taken against the
/// obstacles predicted to `t + Δt` (DESIGN §2, paper 26–29). No field is ever NaN.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
pub struct Frame {
    /// Time, s.
    pub t: f64,
    /// Index of the control period (t = step·Δt).
    pub step: u64,
    /// Θ, rad.
    pub q: [f64; 7],
    /// Θ̇, rad/s.
    pub qdot: [f64; 7],
    /// d̂ per obstacle (against the predicted poses).
    pub d_hat: IdMap<f64>,
    /// d̂_min; null without obstacles.
    pub d_min: Option<f64>,
    /// Active obstacle and key point; null without obstacles.
    pub active: Option<ActivePoint>,
    /// The adaptive gain k [36].
    pub k: f64,
    /// Exact clearance per obstacle between the link capsules and the true solids, m (values at or
    /// above `planner.clearance_range` are broad-phase lower bounds).
    pub clearance: IdMap<f64>,
    /// Per obstacle: the key point closest in the pseudo-distance sense.
    pub d_hat_point: IdMap<Label>,
    /// Per obstacle: the link segment of the least clearance.
    pub clearance_link: IdMap<Label>,
    /// End-effector pose.
    pub ee: PoseSpec,
    /// Target pose.
    pub target: PoseSpec,
    /// Tracking error norms.
    pub ee_error: EeError,
    /// Obstacle poses at t.
    pub obstacles: IdMap<PoseSpec>,
    /// Clearance ≤ 0 or d̂_min ≤ 0.
    pub alarm: bool,
    /// σ_min of the tool Jacobian.
    pub sigma_min: f64,
    /// Damping μ of the pseudo-inverse (0 = exact).
    pub damping: f64,
    /// Factor (≤ 1) applied to Θ̇ for the joint-rate limits.
    pub rate_scale: f64,
    /// Key points at Θ (base frame, m), in the order of [`Simulation::key_point_names`](super::Simulation::key_point_names).
    #[serde(default)]
    pub key_points: Vec<[f64; 3]>,
    /// The anchors O S E1 E2 W T at Θ (base frame, m): link segments are consecutive pairs.
    #[serde(default)]
    pub link_points: Vec<[f64; 3]>,
    /// What the safety supervisor decided this tick.
    pub safety: SafetyFrame,
    /// The free-floating base at t (inertial frame); null for a fixed base.
    #[serde(default)]
    pub base: Option<BaseFrame>,
}

/// A free-floating base in a Frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BaseFrame {
    /// Pose of the base centre-of-mass frame in the inertial frame at t.
    pub pose: PoseSpec,
    /// Its twist over [t, t + Δt] (t₀ = base_map·Θ̇): `linear` the velocity of the base CoM, m/s,
    /// `angular` its angular velocity, rad/s, both in inertial axes.
    pub twist: TwistSpec,
}

/// The supervisor's state in a Frame: `ok`, `avoiding`, `decelerating`, `halted` or `collision`,
/// the task scale α, and the threat that set it.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct SafetyFrame {
    /// `ok` | `avoiding` | `decelerating` | `halted` | `collision`.
    pub state: SafetyStateName,
    /// α applied to the primary task (1 = full).
    pub task_scale: f64,
    /// The limiting threat's obstacle; null when nothing is near.
    pub obstacle: Option<ObstacleId>,
    /// The link segment it is closest to.
    pub link: Option<Label>,
    /// Its clearance, m.
    pub clearance: Option<f64>,
    /// How fast it closes in, m/s (> 0 approaching).
    pub closing_speed: Option<f64>,
    /// A sentence for operators (null when `ok`).
    pub reason: Option<String>,
}

/// [`crate::planner::safety::SafetyState`] as it reads in JSON.
#[derive(
    Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize, schemars::JsonSchema,
)]
#[serde(rename_all = "snake_case")]
pub enum SafetyStateName {
    /// Nothing inside the band.
    #[default]
    Ok,
    /// Avoidance active, the task at full speed.
    Avoiding,
    /// The task is scaled down.
    Decelerating,
    /// The task is suspended; the arm only evades.
    Halted,
    /// Some clearance is ≤ 0.
    Collision,
}

impl SafetyFrame {
    /// The frame entry for a state, α and the limiting threat (obstacle, link, clearance, closing speed).
    pub fn new(
        state: crate::planner::safety::SafetyState,
        task_scale: f64,
        limiting: Option<(ObstacleId, Label, f64, f64)>,
    ) -> Self {
        use crate::planner::safety::SafetyState as S;
        let state = match state {
            S::Ok => SafetyStateName::Ok,
            S::Avoiding => SafetyStateName::Avoiding,
            S::Decelerating => SafetyStateName::Decelerating,
            S::Halted => SafetyStateName::Halted,
            S::Collision => SafetyStateName::Collision,
        };
        let reason = limiting.as_ref().and_then(|(id, link, d, c)| {
            let closing = if *c > 0.0 {
                format!("closing at {:.3} m/s", c)
            } else {
                "not closing".to_string()
            };
            match state {
                SafetyStateName::Ok => None,
                SafetyStateName::Avoiding => {
                    Some(format!("avoiding {id}: {d:.3} m from {link}, {closing}"))
                }
                SafetyStateName::Decelerating => Some(format!(
                    "task slowed to {:.0}%: {id} is {d:.3} m from {link}, {closing}",
                    task_scale * 100.0
                )),
                SafetyStateName::Halted => Some(format!(
                    "task halted, evading: {id} is {d:.3} m from {link}, {closing}"
                )),
                SafetyStateName::Collision => {
                    Some(format!("contact: {id} touches {link} ({d:.3} m)"))
                }
            }
        });
        Self {
            state,
            task_scale,
            obstacle: limiting.as_ref().map(|l| l.0.clone()),
            link: limiting.as_ref().map(|l| l.1.clone()),
            clearance: limiting.as_ref().map(|l| l.2),
            closing_speed: limiting.as_ref().map(|l| l.3),
            reason,
        }
    }
}

impl Default for Frame {
    fn default() -> Self {
        Self {
            t: 0.0,
            step: 0,
            q: [0.0; 7],
            qdot: [0.0; 7],
            d_hat: IdMap::default(),
            d_min: None,
            active: None,
            k: 0.0,
            clearance: IdMap::default(),
            d_hat_point: IdMap::default(),
            clearance_link: IdMap::default(),
            ee: PoseSpec::default(),
            target: PoseSpec::default(),
            ee_error: EeError::default(),
            obstacles: IdMap::default(),
            alarm: false,
            sigma_min: 0.0,
            damping: 0.0,
            rate_scale: 1.0,
            key_points: Vec::new(),
            link_points: Vec::new(),
            safety: SafetyFrame::default(),
            base: None,
        }
    }
}
