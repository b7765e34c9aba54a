//! The Frame: what one control period reports (DESIGN §3), a WebSocket message and a JSON Lines row.
//!
//! Maps keyed by obstacle id are ordered Vecs serialised as JSON objects in scenario order
//! ([`IdMap`]); names are shared `Arc<str>`, so filling a Frame allocates nothing once warmed up.

use std::fmt;
use std::sync::Arc;

use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::scenario::{Orientation, PoseSpec, QuaternionSpec, TwistSpec};
use super::text::{Digits, Text, push_json_str};

macro_rules! shared_name {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Debug, Clone, Eq, PartialOrd, Ord)]
        pub struct $name(pub Arc<str>);

        /// The text's hash (as equality is the text's).
        impl std::hash::Hash for $name {
            fn hash<H: std::hash::Hasher>(&self, state: &mut H) {
                self.0.hash(state);
            }
        }

        /// Equal text; the same shared name (the per-tick case) is equal without comparing it.
        impl PartialEq for $name {
            #[inline]
            fn eq(&self, other: &Self) -> bool {
                Arc::ptr_eq(&self.0, &other.0) || self.0 == other.0
            }
        }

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

/// A pose as a Frame reports it: a position and a unit quaternion, without the bounds a scenario's
/// inputs must keep (a body moving on its twist may leave that region). Schema only.
#[derive(schemars::JsonSchema)]
#[allow(dead_code)]
struct PoseOut {
    /// Position, m.
    position: [f64; 3],
    /// Orientation, always as a unit quaternion.
    orientation: QuaternionOut,
}

/// `{"quaternion": {w, x, y, z}}`: a unit quaternion. Schema only.
#[derive(schemars::JsonSchema)]
#[allow(dead_code)]
struct QuaternionOut {
    /// The unit quaternion.
    quaternion: QuaternionSpec,
}

/// A twist as a Frame reports it, unbounded. Schema only.
#[derive(schemars::JsonSchema)]
#[allow(dead_code)]
struct TwistOut {
    /// Velocity, m/s.
    linear: [f64; 3],
    /// Angular velocity, rad/s.
    angular: [f64; 3],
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
    #[schemars(with = "PoseOut")]
    pub ee: PoseSpec,
    /// Target pose.
    #[schemars(with = "PoseOut")]
    pub target: PoseSpec,
    /// Tracking error norms.
    pub ee_error: EeError,
    /// Obstacle poses at t.
    #[schemars(with = "IdMap<PoseOut>")]
    pub obstacles: IdMap<PoseSpec>,
    /// A contact, or one that no motion within the arm's limits can avoid any more (the predictive
    /// guard); with the supervisor, also d̂_min ≤ 0 or a halt.
    pub alarm: bool,
    /// Why the alarm is raised, for operators; null without an alarm.
    #[serde(default)]
    pub alarm_reason: Option<String>,
    /// How well the task has been kept so far.
    #[serde(default)]
    pub tracking: TrackingRecord,
    /// σ_min of the tool Jacobian.
    pub sigma_min: f64,
    /// Damping μ of the pseudo-inverse (0 = exact).
    pub damping: f64,
    /// Factor (≤ 1) applied to Θ̇ for the joint-rate limits.
    pub rate_scale: f64,
    /// Key points at Θ (base frame, m), in the order of the names in `Session.key_points`.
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

/// The tracking record of a run so far: how far and how long the end-effector was off its target.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct TrackingRecord {
    /// The largest position error so far, m.
    pub max_error: f64,
    /// Time with the position error above 1 cm so far, s.
    pub time_off_task: f64,
    /// The longest completed excursion: from the error passing 1 cm to its return to within
    /// 1 mm, s; null while none has completed.
    pub time_to_recover: Option<f64>,
    /// When the excursion under way began (the error passed 1 cm and has not yet come back to
    /// 1 mm), s; null when on task.
    pub off_task_since: Option<f64>,
}

/// A position error above this is off task, m.
pub const OFF_TASK: f64 = 0.01;
/// An excursion ends when the position error is back within this, m.
pub const ON_TASK: f64 = 0.001;

impl TrackingRecord {
    /// Takes the position error of the tick at `t` (of length `dt`) into account.
    pub fn observe(&mut self, t: f64, dt: f64, error: f64) {
        self.max_error = self.max_error.max(error);
        if error > OFF_TASK {
            self.time_off_task += dt;
            self.off_task_since.get_or_insert(t);
        } else if error <= ON_TASK
            && let Some(since) = self.off_task_since.take()
        {
            let took = t - since;
            self.time_to_recover = Some(self.time_to_recover.map_or(took, |m| m.max(took)));
        }
    }
}

/// A free-floating base in a Frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct BaseFrame {
    /// Pose of the base centre-of-mass frame in the inertial frame at t.
    #[schemars(with = "PoseOut")]
    pub pose: PoseSpec,
    /// Its twist over [t, t + Δt] (t₀ = base_map·Θ̇): `linear` the velocity of the base CoM, m/s,
    /// `angular` its angular velocity, rad/s, both in inertial axes.
    #[schemars(with = "TwistOut")]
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

/// The safety supervisor's state, as it reads in JSON.
// The planner's own type is `crate::planner::safety::SafetyState`.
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

impl SafetyStateName {
    /// The name as it reads in JSON and in `trace.csv` (`ok`, `avoiding`, …).
    pub fn as_str(self) -> &'static str {
        match self {
            SafetyStateName::Ok => "ok",
            SafetyStateName::Avoiding => "avoiding",
            SafetyStateName::Decelerating => "decelerating",
            SafetyStateName::Halted => "halted",
            SafetyStateName::Collision => "collision",
        }
    }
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
            alarm_reason: None,
            tracking: TrackingRecord::default(),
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

/// Which fields a Frame's JSON carries.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum JsonFields {
    /// Every field: WebSocket messages, `POST /simulate`, `simulate --arm-points`.
    #[default]
    All,
    /// Without `key_points` and `link_points`, which are the arm's FK at `q` (the viewer draws
    /// them; a trace can recompute them) and more than half of a Frame's numbers: `trace.jsonl`.
    /// Such a line reads back as a Frame with both lists empty.
    WithoutArmPoints,
}

impl Frame {
    /// Appends the Frame as one line of JSON (no newline): with [`JsonFields::All`] the same
    /// bytes as `serde_json::to_writer(out, self)`, written directly — a Frame carries ~140
    /// numbers and this is the trace's and the WebSocket's hot path; without the arm points the
    /// same bytes less those two members. `digits` remembers the numbers written (keep one per
    /// trace: numbers repeated within and across ticks are then copied).
    ///
    /// Every struct is destructured in full: a field added to a Frame does not compile until it
    /// is written here (and a test compares the bytes with serde_json's).
    pub fn write_json(&self, out: &mut Text, digits: &mut Digits, fields: JsonFields) {
        let Frame {
            t,
            step,
            q,
            qdot,
            d_hat,
            d_min,
            active,
            k,
            clearance,
            d_hat_point,
            clearance_link,
            ee,
            target,
            ee_error,
            obstacles,
            alarm,
            alarm_reason,
            tracking,
            sigma_min,
            damping,
            rate_scale,
            key_points,
            link_points,
            safety,
            base,
        } = self;
        let mut j = Json { out, digits };
        j.raw(b"{\"t\":");
        j.num(*t);
        j.raw(b",\"step\":");
        j.raw(itoa::Buffer::new().format(*step).as_bytes());
        j.raw(b",\"q\":");
        j.nums(q);
        j.raw(b",\"qdot\":");
        j.nums(qdot);
        j.raw(b",\"d_hat\":");
        j.map(d_hat, |j, v| j.num(*v));
        j.raw(b",\"d_min\":");
        j.opt_num(*d_min);
        j.raw(b",\"active\":");
        match active {
            Some(ActivePoint {
                obstacle,
                key_point,
            }) => {
                j.raw(b"{\"obstacle\":");
                j.str(obstacle.as_str());
                j.raw(b",\"key_point\":");
                j.str(key_point.as_str());
                j.raw(b"}");
            }
            None => j.raw(b"null"),
        }
        j.raw(b",\"k\":");
        j.num(*k);
        j.raw(b",\"clearance\":");
        j.map(clearance, |j, v| j.num(*v));
        j.raw(b",\"d_hat_point\":");
        j.map(d_hat_point, |j, v| j.str(v.as_str()));
        j.raw(b",\"clearance_link\":");
        j.map(clearance_link, |j, v| j.str(v.as_str()));
        j.raw(b",\"ee\":");
        j.pose(ee);
        j.raw(b",\"target\":");
        j.pose(target);
        let EeError { position, rotation } = ee_error;
        j.raw(b",\"ee_error\":{\"position\":");
        j.num(*position);
        j.raw(b",\"rotation\":");
        j.num(*rotation);
        j.raw(b"},\"obstacles\":");
        j.map(obstacles, |j, p| j.pose(p));
        j.raw(if *alarm {
            b",\"alarm\":true,\"alarm_reason\":"
        } else {
            b",\"alarm\":false,\"alarm_reason\":"
        });
        j.opt_str(alarm_reason.as_deref());
        let TrackingRecord {
            max_error,
            time_off_task,
            time_to_recover,
            off_task_since,
        } = tracking;
        j.raw(b",\"tracking\":{\"max_error\":");
        j.num(*max_error);
        j.raw(b",\"time_off_task\":");
        j.num(*time_off_task);
        j.raw(b",\"time_to_recover\":");
        j.opt_num(*time_to_recover);
        j.raw(b",\"off_task_since\":");
        j.opt_num(*off_task_since);
        j.raw(b"},\"sigma_min\":");
        j.num(*sigma_min);
        j.raw(b",\"damping\":");
        j.num(*damping);
        j.raw(b",\"rate_scale\":");
        j.num(*rate_scale);
        if fields == JsonFields::All {
            j.raw(b",\"key_points\":");
            j.points(key_points);
            j.raw(b",\"link_points\":");
            j.points(link_points);
        }
        let SafetyFrame {
            state,
            task_scale,
            obstacle,
            link,
            clearance,
            closing_speed,
            reason,
        } = safety;
        j.raw(b",\"safety\":{\"state\":");
        j.raw(match state {
            SafetyStateName::Ok => b"\"ok\"",
            SafetyStateName::Avoiding => b"\"avoiding\"",
            SafetyStateName::Decelerating => b"\"decelerating\"",
            SafetyStateName::Halted => b"\"halted\"",
            SafetyStateName::Collision => b"\"collision\"",
        });
        j.raw(b",\"task_scale\":");
        j.num(*task_scale);
        j.raw(b",\"obstacle\":");
        j.opt_str(obstacle.as_ref().map(ObstacleId::as_str));
        j.raw(b",\"link\":");
        j.opt_str(link.as_ref().map(Label::as_str));
        j.raw(b",\"clearance\":");
        j.opt_num(*clearance);
        j.raw(b",\"closing_speed\":");
        j.opt_num(*closing_speed);
        j.raw(b",\"reason\":");
        j.opt_str(reason.as_deref());
        j.raw(b"},\"base\":");
        match base {
            Some(BaseFrame {
                pose,
                twist: TwistSpec { linear, angular },
            }) => {
                j.raw(b"{\"pose\":");
                j.pose(pose);
                j.raw(b",\"twist\":{\"linear\":");
                j.nums(linear);
                j.raw(b",\"angular\":");
                j.nums(angular);
                j.raw(b"}}");
            }
            None => j.raw(b"null"),
        }
        j.raw(b"}");
    }

    /// Makes this a copy of `src`, keeping its allocations and shared names (what `clone_from`
    /// would do if derived field by field): a warmed-up copy allocates nothing and touches no
    /// reference count, so Frames can be handed to another thread cheaply.
    pub fn copy_from(&mut self, src: &Frame) {
        let Frame {
            t,
            step,
            q,
            qdot,
            d_hat,
            d_min,
            active,
            k,
            clearance,
            d_hat_point,
            clearance_link,
            ee,
            target,
            ee_error,
            obstacles,
            alarm,
            alarm_reason,
            tracking,
            sigma_min,
            damping,
            rate_scale,
            key_points,
            link_points,
            safety,
            base,
        } = self;
        fn copy_values<T: Copy>(to: &mut IdMap<T>, from: &IdMap<T>) {
            to.refill(from.iter().map(|(id, v)| (id, *v)), |t, v| *t = v, |v| v);
        }
        fn copy_labels(to: &mut IdMap<Label>, from: &IdMap<Label>) {
            to.refill(from.iter(), |t, v| t.assign(v), Clone::clone);
        }
        fn copy_name<N: Clone>(to: &mut Option<N>, from: &Option<N>, assign: fn(&mut N, &N)) {
            match (to.as_mut(), from) {
                (Some(t), Some(f)) => assign(t, f),
                _ => to.clone_from(from),
            }
        }
        *t = src.t;
        *step = src.step;
        *q = src.q;
        *qdot = src.qdot;
        copy_values(d_hat, &src.d_hat);
        *d_min = src.d_min;
        match (active.as_mut(), &src.active) {
            (Some(a), Some(b)) => {
                a.obstacle.assign(&b.obstacle);
                a.key_point.assign(&b.key_point);
            }
            _ => active.clone_from(&src.active),
        }
        *k = src.k;
        copy_values(clearance, &src.clearance);
        copy_labels(d_hat_point, &src.d_hat_point);
        copy_labels(clearance_link, &src.clearance_link);
        *ee = src.ee;
        *target = src.target;
        *ee_error = src.ee_error;
        copy_values(obstacles, &src.obstacles);
        *alarm = src.alarm;
        alarm_reason.clone_from(&src.alarm_reason);
        *tracking = src.tracking;
        *sigma_min = src.sigma_min;
        *damping = src.damping;
        *rate_scale = src.rate_scale;
        key_points.clone_from(&src.key_points);
        link_points.clone_from(&src.link_points);
        let SafetyFrame {
            state,
            task_scale,
            obstacle,
            link,
            clearance,
            closing_speed,
            reason,
        } = safety;
        let from = &src.safety;
        *state = from.state;
        *task_scale = from.task_scale;
        copy_name(obstacle, &from.obstacle, ObstacleId::assign);
        copy_name(link, &from.link, Label::assign);
        *clearance = from.clearance;
        *closing_speed = from.closing_speed;
        reason.clone_from(&from.reason);
        *base = src.base;
    }

    /// The Frame as JSON text (see [`Frame::write_json`]).
    pub fn to_json(&self) -> String {
        let mut out = Text::default();
        self.write_json(&mut out, &mut Digits::default(), JsonFields::All);
        // The writer emits only ASCII punctuation, number text and whole `&str`s.
        String::from_utf8_lossy(out.as_bytes()).into_owned()
    }
}

/// The JSON emitter of [`Frame::write_json`].
struct Json<'a> {
    out: &'a mut Text,
    digits: &'a mut Digits,
}

impl Json<'_> {
    #[inline(always)]
    fn raw(&mut self, bytes: &[u8]) {
        self.out.raw(bytes);
    }

    #[inline]
    fn num(&mut self, x: f64) {
        self.digits.push(self.out, x);
    }

    fn opt_num(&mut self, x: Option<f64>) {
        match x {
            Some(x) => self.num(x),
            None => self.raw(b"null"),
        }
    }

    fn str(&mut self, s: &str) {
        push_json_str(self.out, s);
    }

    fn opt_str(&mut self, s: Option<&str>) {
        match s {
            Some(s) => self.str(s),
            None => self.raw(b"null"),
        }
    }

    fn nums(&mut self, xs: &[f64]) {
        self.out.byte(b'[');
        for (i, x) in xs.iter().enumerate() {
            if i > 0 {
                self.out.byte(b',');
            }
            self.num(*x);
        }
        self.out.byte(b']');
    }

    fn points(&mut self, ps: &[[f64; 3]]) {
        self.out.byte(b'[');
        for (i, p) in ps.iter().enumerate() {
            if i > 0 {
                self.out.byte(b',');
            }
            self.nums(p);
        }
        self.out.byte(b']');
    }

    fn map<T>(&mut self, m: &IdMap<T>, mut value: impl FnMut(&mut Self, &T)) {
        self.out.byte(b'{');
        for (i, (id, v)) in m.0.iter().enumerate() {
            if i > 0 {
                self.out.byte(b',');
            }
            self.str(id.as_str());
            self.out.byte(b':');
            value(self, v);
        }
        self.out.byte(b'}');
    }

    fn pose(&mut self, p: &PoseSpec) {
        let PoseSpec {
            position,
            orientation,
        } = p;
        self.raw(b"{\"position\":");
        self.nums(position);
        match orientation {
            Orientation::Quaternion(QuaternionSpec { w, x, y, z }) => {
                self.raw(b",\"orientation\":{\"quaternion\":{\"w\":");
                self.num(*w);
                self.raw(b",\"x\":");
                self.num(*x);
                self.raw(b",\"y\":");
                self.num(*y);
                self.raw(b",\"z\":");
                self.num(*z);
                self.raw(b"}}}");
            }
            Orientation::EulerXyz(a) => {
                self.raw(b",\"orientation\":{\"euler_xyz\":");
                self.nums(a);
                self.raw(b"}}");
            }
            Orientation::EulerZyx(a) => {
                self.raw(b",\"orientation\":{\"euler_zyx\":");
                self.nums(a);
                self.raw(b"}}");
            }
        }
    }
}
