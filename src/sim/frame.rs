//! The Frame: what one control period reports (DESIGN §3), a WebSocket message and a JSON Lines row.
//!
//! Maps keyed by obstacle id are ordered Vecs serialised as JSON objects in scenario order
//! ([`IdMap`]); names are shared `Arc<str>`, so filling a Frame allocates nothing once warmed up.

use std::fmt;
use std::sync::Arc;

use serde::de::{MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::scenario::{MAX_JOINTS, MIN_JOINTS, Orientation, PoseSpec, QuaternionSpec, TwistSpec};
use super::text::{Digits, Text, push_json_str};

macro_rules! shared_name {
    ($(#[$m:meta])* $name:ident) => {
        $(#[$m])*
        #[derive(Debug, Clone, Default, Eq, PartialOrd, Ord)]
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

/// Copying a value into one of its kind, keeping the allocations and shared names of the
/// destination (what `clone_from` would do if derived field by field): a warmed-up copy of a
/// Frame allocates nothing and touches no reference count, so Frames can be handed to another
/// thread cheaply.
pub trait Refill {
    /// Makes `self` equal to `src`.
    fn refill(&mut self, src: &Self);
}

macro_rules! refill_by_copy {
    ($($t:ty),* $(,)?) => {
        $(impl Refill for $t {
            #[inline]
            fn refill(&mut self, src: &Self) {
                *self = *src;
            }
        })*
    };
}

refill_by_copy!(
    f64,
    u64,
    usize,
    bool,
    PoseSpec,
    TwistSpec,
    SafetyStateName,
    JointLimitFrame
);

impl Refill for ObstacleId {
    fn refill(&mut self, src: &Self) {
        self.assign(src);
    }
}

impl Refill for Label {
    fn refill(&mut self, src: &Self) {
        self.assign(src);
    }
}

impl Refill for String {
    fn refill(&mut self, src: &Self) {
        self.clone_from(src);
    }
}

impl<T: Clone> Refill for Vec<T> {
    fn refill(&mut self, src: &Self) {
        self.clone_from(src);
    }
}

impl<T: Refill + Clone> Refill for Option<T> {
    fn refill(&mut self, src: &Self) {
        match (self.as_mut(), src) {
            (Some(to), Some(from)) => to.refill(from),
            _ => self.clone_from(src),
        }
    }
}

impl<T: Refill + Clone> Refill for IdMap<T> {
    fn refill(&mut self, src: &Self) {
        IdMap::refill(self, src.iter(), |to, from| to.refill(from), Clone::clone);
    }
}

/// A struct of the Frame, written once: the definition, and from the same field list its
/// [`Refill`], its `Default` (a field's `= value`, else the type's default) and its JSON writer
/// ([`WriteJson`]: every key a constant piece, in field order, as serde's derive writes them —
/// a test compares the bytes; no field of these structs is renamed for serde).
macro_rules! frame_struct {
    ($(#[$sm:meta])* pub struct $name:ident {
        $(#[$m0:meta])* pub $f0:ident: $t0:ty $(= $d0:expr)?,
        $($(#[$m:meta])* pub $f:ident: $t:ty $(= $d:expr)?,)*
    }) => {
        $(#[$sm])*
        pub struct $name {
            $(#[$m0])* pub $f0: $t0,
            $($(#[$m])* pub $f: $t,)*
        }

        impl Refill for $name {
            fn refill(&mut self, src: &Self) {
                Refill::refill(&mut self.$f0, &src.$f0);
                $(Refill::refill(&mut self.$f, &src.$f);)*
            }
        }

        impl Default for $name {
            fn default() -> Self {
                Self {
                    $f0: frame_struct!(@default $($d0)?),
                    $($f: frame_struct!(@default $($d)?),)*
                }
            }
        }

        impl $name {
            /// The JSON members, in the order written.
            pub const MEMBERS: &'static [&'static str] = &[stringify!($f0), $(stringify!($f)),*];
        }

        impl WriteJson for $name {
            #[inline]
            fn write_json(&self, j: &mut Json<'_>) {
                j.depth += 1;
                j.raw(concat!("{\"", stringify!($f0), "\":").as_bytes());
                self.$f0.write_json(j);
                $(if j.keeps(const { member_index(Self::MEMBERS, stringify!($f)) }, stringify!($f))
                    && !self.$f.omitted()
                {
                    j.raw(concat!(",\"", stringify!($f), "\":").as_bytes());
                    self.$f.write_json(j);
                })*
                j.raw(b"}");
                j.depth -= 1;
            }
        }
    };
    (@default) => { Default::default() };
    (@default $d:expr) => { $d };
}

frame_struct! {
    /// The active pair of the objective: the obstacle with the least d̂ and its closest key point.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
    pub struct ActivePoint {
        /// Obstacle id.
        pub obstacle: ObstacleId,
        /// Key point name.
        pub key_point: Label,
    }
}

frame_struct! {
    /// Norms of the tracking error.
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
    pub struct EeError {
        /// |p_target − p_ee|, m.
        pub position: f64,
        /// |log(R_target·R_eeᵀ)|, rad.
        pub rotation: f64,
    }
}

frame_struct! {
    /// One control period. `q`, `ee`, `obstacles` and `clearance` are the state at time `t`; `qdot`,
    /// `d_hat`, `d_min`, `active` and `k` are the planner's decision at `t`, taken against the
    /// obstacles predicted to `t + Δt` (DESIGN §2, paper 26–29). No field is ever NaN.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
    pub struct Frame {
        /// Time, s.
        pub t: f64,
        /// Index of the control period (t = step·Δt).
        pub step: u64,
        /// Θ, rad, one per joint.
        #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
        pub q: Vec<f64>,
        /// Θ̇, rad/s, one per joint.
        #[schemars(length(min = MIN_JOINTS, max = MAX_JOINTS))]
        pub qdot: Vec<f64>,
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
        pub rate_scale: f64 = 1.0,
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
        /// How long after its due time this tick started, s: set by the server for a realtime
        /// session's ticks (more than the session's period is an overrun, docs/server.md); 0 for
        /// lockstep ticks, step requests and every run outside the server (`simulate`).
        #[serde(default)]
        pub late: f64,
        /// The joint closest to its position limit at Θ; absent when the arm has no limits.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        pub joint_limit: Option<JointLimitFrame>,
    }
}

/// The joint closest to its position limit (`arm.joint_limits`), in a Frame.
// Written by hand, not with `frame_struct!`: its writer also says that the Frame leaves the
// field out when it is `None`.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize, schemars::JsonSchema)]
pub struct JointLimitFrame {
    /// Its index in `q` (0-based).
    pub joint: usize,
    /// min(q − lower, upper − q) of that joint at Θ, rad (≥ 0: the stops hold).
    pub margin: f64,
    /// The joint whose stop cut the planned rate this tick (the first; 0-based); null when no
    /// stop acted.
    pub held: Option<usize>,
}

/// `Frame.joint_limit` is left out when `None` (the golden traces of arms without limits).
impl WriteJson for JointLimitFrame {
    fn write_json(&self, j: &mut Json<'_>) {
        j.raw(b"{\"joint\":");
        self.joint.write_json(j);
        j.raw(b",\"margin\":");
        self.margin.write_json(j);
        j.raw(b",\"held\":");
        self.held.write_json(j);
        j.raw(b"}");
    }
    const OMIT_NONE: bool = true;
}

frame_struct! {
    /// The tracking record of a run so far: how far and how long the end-effector was off its target.
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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

frame_struct! {
    /// A free-floating base in a Frame.
    #[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
    pub struct BaseFrame {
        /// Pose of the base centre-of-mass frame in the inertial frame at t.
        #[schemars(with = "PoseOut")]
        pub pose: PoseSpec,
        /// Its twist over [t, t + Δt] (t₀ = base_map·Θ̇): `linear` the velocity of the base CoM, m/s,
        /// `angular` its angular velocity, rad/s, both in inertial axes.
        #[schemars(with = "TwistOut")]
        pub twist: TwistSpec,
    }
}

frame_struct! {
    /// The supervisor's state in a Frame: `ok`, `avoiding`, `decelerating`, `halted` or `collision`,
    /// the task scale α, and the threat that set it.
    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize, schemars::JsonSchema)]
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
    /// The Frame's members of the selection only (each whole): a WebSocket subscription's
    /// `fields`.
    Selected(FrameMembers),
}

/// A selection of the Frame's top-level members ([`Frame::MEMBERS`]); `t` is always in it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct FrameMembers(u64);

impl FrameMembers {
    /// Every member.
    pub const ALL: Self = Self(u64::MAX >> (64 - Frame::MEMBERS.len()));

    /// The members of these names (and `t`); the index of the first unknown name otherwise.
    pub fn from_names<S: AsRef<str>>(names: &[S]) -> Result<Self, usize> {
        names
            .iter()
            .enumerate()
            .try_fold(Self(1), |set, (i, name)| {
                let index = Frame::MEMBERS
                    .iter()
                    .position(|m| *m == name.as_ref())
                    .ok_or(i)?;
                Ok(Self(set.0 | 1 << index))
            })
    }

    /// What the JSON writer is told: [`JsonFields::All`] for every member.
    pub fn fields(self) -> JsonFields {
        if self == Self::ALL {
            JsonFields::All
        } else {
            JsonFields::Selected(self)
        }
    }

    /// The selection as bits (bit i: `Frame::MEMBERS[i]`), for an atomic.
    pub fn bits(self) -> u64 {
        self.0
    }

    /// The selection of these bits (those beyond the members ignored, `t` added).
    pub fn from_bits(bits: u64) -> Self {
        Self(bits & Self::ALL.0 | 1)
    }

    /// Whether the member at this index of [`Frame::MEMBERS`] is selected.
    fn has(self, index: usize) -> bool {
        self.0 & (1 << index) != 0
    }
}

/// The index of `name` in `members` (at compile time: the JSON writer's member selection).
const fn member_index(members: &[&str], name: &str) -> usize {
    let mut i = 0;
    while i < members.len() {
        let (a, b) = (members[i].as_bytes(), name.as_bytes());
        if a.len() == b.len() {
            let mut k = 0;
            while k < a.len() && a[k] == b[k] {
                k += 1;
            }
            if k == a.len() {
                return i;
            }
        }
        i += 1;
    }
    panic!("not a member")
}

impl Frame {
    /// Appends the Frame as one line of JSON (no newline): with [`JsonFields::All`] the same
    /// bytes as `serde_json::to_writer(out, self)`, written directly from the field list (a
    /// Frame carries ~140 numbers and this is the trace's and the WebSocket's hot path); without
    /// the arm points the same bytes less those two members. `digits` remembers the numbers
    /// written (keep one per trace: numbers repeated within and across ticks are then copied).
    pub fn write_json(&self, out: &mut Text, digits: &mut Digits, fields: JsonFields) {
        WriteJson::write_json(
            self,
            &mut Json {
                out,
                digits,
                fields,
                depth: 0,
            },
        );
    }

    /// The Frame as JSON text (see [`Frame::write_json`]).
    pub fn to_json(&self) -> String {
        self.to_json_of(FrameMembers::ALL)
    }

    /// These members of the Frame as JSON text (see [`JsonFields::Selected`]).
    pub fn to_json_of(&self, members: FrameMembers) -> String {
        let json = &mut (Text::default(), Digits::default());
        self.json_in(members, json).into_owned()
    }

    /// [`to_json_of`](Self::to_json_of) written in buffers the caller keeps from frame to frame
    /// (`json` is cleared first).
    pub fn json_in<'a>(
        &self,
        members: FrameMembers,
        (out, digits): &'a mut (Text, Digits),
    ) -> std::borrow::Cow<'a, str> {
        out.clear();
        self.write_json(out, digits, members.fields());
        // The writer emits only ASCII punctuation, number text and whole `&str`s.
        String::from_utf8_lossy(out.as_bytes())
    }
}

/// The JSON text of a Frame's parts, written by [`Frame::write_json`].
pub(crate) trait WriteJson {
    /// Appends the value's JSON.
    fn write_json(&self, j: &mut Json<'_>);

    /// An `Option` of this type is left out of its struct when `None` (serde's
    /// `skip_serializing_if = "Option::is_none"` on every field of the type).
    const OMIT_NONE: bool = false;

    /// Whether the field holding this value is left out.
    #[inline(always)]
    fn omitted(&self) -> bool {
        false
    }
}

/// Where [`WriteJson`] writes: the line, the numbers' memory, and which fields a Frame keeps.
pub(crate) struct Json<'a> {
    out: &'a mut Text,
    digits: &'a mut Digits,
    fields: JsonFields,
    /// How deep in the structs of `frame_struct!` the writer is (1: the Frame's own members).
    depth: u32,
}

impl Json<'_> {
    #[inline(always)]
    fn raw(&mut self, bytes: &[u8]) {
        self.out.raw(bytes);
    }

    /// Whether the member at `index` of its struct, named `field`, is written (the name's test
    /// is constant-folded).
    #[inline(always)]
    fn keeps(&self, index: usize, field: &str) -> bool {
        match self.fields {
            JsonFields::All => true,
            JsonFields::WithoutArmPoints => !matches!(field, "key_points" | "link_points"),
            JsonFields::Selected(members) => self.depth != 1 || members.has(index),
        }
    }
}

impl WriteJson for f64 {
    #[inline]
    fn write_json(&self, j: &mut Json<'_>) {
        j.digits.push(j.out, *self);
    }
}

impl WriteJson for u64 {
    fn write_json(&self, j: &mut Json<'_>) {
        j.raw(itoa::Buffer::new().format(*self).as_bytes());
    }
}

impl WriteJson for bool {
    fn write_json(&self, j: &mut Json<'_>) {
        j.raw(if *self { b"true" } else { b"false" });
    }
}

impl WriteJson for str {
    fn write_json(&self, j: &mut Json<'_>) {
        push_json_str(j.out, self);
    }
}

impl WriteJson for String {
    fn write_json(&self, j: &mut Json<'_>) {
        self.as_str().write_json(j);
    }
}

impl WriteJson for ObstacleId {
    fn write_json(&self, j: &mut Json<'_>) {
        self.as_str().write_json(j);
    }
}

impl WriteJson for Label {
    fn write_json(&self, j: &mut Json<'_>) {
        self.as_str().write_json(j);
    }
}

impl<T: WriteJson> WriteJson for Option<T> {
    #[inline]
    fn write_json(&self, j: &mut Json<'_>) {
        match self {
            Some(v) => v.write_json(j),
            None => j.raw(b"null"),
        }
    }

    #[inline(always)]
    fn omitted(&self) -> bool {
        T::OMIT_NONE && self.is_none()
    }
}

impl WriteJson for usize {
    fn write_json(&self, j: &mut Json<'_>) {
        j.raw(itoa::Buffer::new().format(*self).as_bytes());
    }
}

impl<T: WriteJson, const K: usize> WriteJson for [T; K] {
    #[inline]
    fn write_json(&self, j: &mut Json<'_>) {
        self.as_slice().write_json(j);
    }
}

impl<T: WriteJson> WriteJson for [T] {
    #[inline]
    fn write_json(&self, j: &mut Json<'_>) {
        j.out.byte(b'[');
        for (i, x) in self.iter().enumerate() {
            if i > 0 {
                j.out.byte(b',');
            }
            x.write_json(j);
        }
        j.out.byte(b']');
    }
}

impl<T: WriteJson> WriteJson for Vec<T> {
    #[inline]
    fn write_json(&self, j: &mut Json<'_>) {
        self.as_slice().write_json(j);
    }
}

impl<T: WriteJson> WriteJson for IdMap<T> {
    fn write_json(&self, j: &mut Json<'_>) {
        j.out.byte(b'{');
        for (i, (id, v)) in self.0.iter().enumerate() {
            if i > 0 {
                j.out.byte(b',');
            }
            id.write_json(j);
            j.out.byte(b':');
            v.write_json(j);
        }
        j.out.byte(b'}');
    }
}

impl WriteJson for SafetyStateName {
    fn write_json(&self, j: &mut Json<'_>) {
        // The names need no escaping.
        j.out.byte(b'"');
        j.raw(self.as_str().as_bytes());
        j.out.byte(b'"');
    }
}

/// A scenario's pose type as serde writes it (its orientation externally tagged).
impl WriteJson for PoseSpec {
    fn write_json(&self, j: &mut Json<'_>) {
        let PoseSpec {
            position,
            orientation,
        } = self;
        j.raw(b"{\"position\":");
        position.write_json(j);
        match orientation {
            Orientation::Quaternion(QuaternionSpec { w, x, y, z }) => {
                j.raw(b",\"orientation\":{\"quaternion\":{\"w\":");
                w.write_json(j);
                j.raw(b",\"x\":");
                x.write_json(j);
                j.raw(b",\"y\":");
                y.write_json(j);
                j.raw(b",\"z\":");
                z.write_json(j);
                j.raw(b"}}}");
            }
            Orientation::EulerXyz(a) => {
                j.raw(b",\"orientation\":{\"euler_xyz\":");
                a.write_json(j);
                j.raw(b"}}");
            }
            Orientation::EulerZyx(a) => {
                j.raw(b",\"orientation\":{\"euler_zyx\":");
                a.write_json(j);
                j.raw(b"}}");
            }
        }
    }
}

/// A scenario's twist type as serde writes it.
impl WriteJson for TwistSpec {
    fn write_json(&self, j: &mut Json<'_>) {
        let TwistSpec { linear, angular } = self;
        j.raw(b"{\"linear\":");
        linear.write_json(j);
        j.raw(b",\"angular\":");
        angular.write_json(j);
        j.raw(b"}");
    }
}
