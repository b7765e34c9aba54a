//! `states.svg`: typical states of a run, as the paper's Figs. 11 and 14 draw them — the arm (link
//! capsules, joints, end-effector and target frames) and every obstacle's true solid at chosen
//! moments, seen from two fixed viewpoints, all panels at one scale so that motion reads.
//!
//! # Which moments
//! - `--states t1,t2,…` ([`StateTimes::At`]): seconds in [0, duration], each drawn at the nearest
//!   recorded tick (ticks are at k·Δt, k < ⌈duration/Δt⌉, so `duration` itself is the last tick);
//!   times outside the run are refused, as are more than [`MAX_STATES`]; times that land on the
//!   same tick are drawn once.
//! - by default ([`StateTimes::Typical`]): the first tick, the tick of each obstacle's least
//!   exact clearance (its closest approach; the earliest on ties), and the last tick. With more
//!   obstacles than fit, the closest approaches with the least clearances are kept.
//! - with `--compare`, the run without avoidance is drawn (grey, dashed) in the same panels, at
//!   the same ticks (the obstacles and the target move the same in both runs).
//!
//! Drawing ([`StatesFigure`], `states/draw.rs`): orthographic views, obstacles as the outlines of
//! their true solids, all panels at one scale; see that module.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

use super::frame::{Frame, IdMap, Label, ObstacleId};
use super::scenario::Scenario;
use crate::frames::Pose;
use crate::geometry::Solid;

/// At most this many panels.
pub const MAX_STATES: usize = 12;

/// `--states` that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StateTimesError {
    /// Nothing between the commas.
    #[error("no time given (expected seconds separated by commas, e.g. 0,120,320)")]
    Empty,
    /// A piece that is not a finite number.
    #[error("`{text}` is not a number of seconds (expected e.g. 0,120,320)")]
    NotANumber {
        /// The piece.
        text: String,
    },
    /// A time before the start.
    #[error("{t} s is before the start of the run (0 s)")]
    BeforeStart {
        /// The time, s.
        t: f64,
    },
    /// A time after the end.
    #[error("{t} s is after the end of the run ({duration} s)")]
    AfterEnd {
        /// The time, s.
        t: f64,
        /// The scenario's duration, s.
        duration: f64,
    },
    /// Too many panels.
    #[error("{n} times given; at most {MAX_STATES} states are drawn")]
    TooMany {
        /// How many were given.
        n: usize,
    },
}

/// Which moments `states.svg` shows.
#[derive(Debug, Clone, PartialEq, Default)]
pub enum StateTimes {
    /// The start, each obstacle's closest approach, the end.
    #[default]
    Typical,
    /// These times, s (each at its nearest tick).
    At(Vec<f64>),
}

impl std::str::FromStr for StateTimes {
    type Err = StateTimesError;

    /// `t1,t2,…` in seconds (spaces allowed); every piece a finite number ≥ 0.
    fn from_str(text: &str) -> Result<Self, StateTimesError> {
        let mut times = Vec::new();
        for piece in text.split(',').map(str::trim) {
            if piece.is_empty() {
                return Err(StateTimesError::Empty);
            }
            let t: f64 = piece
                .parse()
                .ok()
                .filter(|t: &f64| t.is_finite())
                .ok_or_else(|| StateTimesError::NotANumber { text: piece.into() })?;
            if t < 0.0 {
                return Err(StateTimesError::BeforeStart { t });
            }
            times.push(t);
        }
        if times.len() > MAX_STATES {
            return Err(StateTimesError::TooMany { n: times.len() });
        }
        Ok(StateTimes::At(times))
    }
}

impl StateTimes {
    /// Refuses times after `duration` (s), and what parsing refuses (for values built in code).
    pub fn check(&self, duration: f64) -> Result<(), StateTimesError> {
        let StateTimes::At(times) = self else {
            return Ok(());
        };
        if times.is_empty() {
            return Err(StateTimesError::Empty);
        }
        if times.len() > MAX_STATES {
            return Err(StateTimesError::TooMany { n: times.len() });
        }
        for &t in times {
            if !t.is_finite() {
                return Err(StateTimesError::NotANumber {
                    text: t.to_string(),
                });
            }
            if t < 0.0 {
                return Err(StateTimesError::BeforeStart { t });
            }
            if t > duration {
                return Err(StateTimesError::AfterEnd { t, duration });
            }
        }
        Ok(())
    }
}

/// The arm and the obstacles at one tick (base frame of the scenario, m).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// Time, s.
    pub t: f64,
    /// Tick.
    pub step: u64,
    /// The anchors O S E1 E2 W T (link segments are consecutive pairs).
    pub link_points: Vec<Point3<f64>>,
    /// End-effector pose.
    pub pose_ee: Pose,
    /// Target pose.
    pub pose_target: Pose,
    /// Obstacle poses, in the order of [`StateRecorder::ids`] (`None`: absent at this tick).
    pub pose_obstacles: Vec<Option<Pose>>,
    /// The least clearance: obstacle index, clearance (m), link segment.
    pub least: Option<(usize, f64, Label)>,
}

/// The value of obstacle `i` (`id`) in a Frame's map: at its place when the order is the ids'
/// (always, in a run without mutations; O(1)), else looked up.
fn entry<'a, T>(map: &'a IdMap<T>, i: usize, id: &ObstacleId) -> Option<&'a T> {
    match map.0.get(i) {
        Some((k, v)) if k == id => Some(v),
        _ => map.get(id.as_str()),
    }
}

impl Snapshot {
    /// Overwrites this snapshot with `f` (reusing its buffers).
    fn fill(&mut self, f: &Frame, ids: &[ObstacleId]) {
        self.t = f.t;
        self.step = f.step;
        self.link_points.clear();
        self.link_points
            .extend(f.link_points.iter().map(|p| Point3::from(*p)));
        self.pose_ee = f.ee.to_pose();
        self.pose_target = f.target.to_pose();
        self.pose_obstacles.clear();
        self.pose_obstacles.extend(
            (ids.iter().enumerate()).map(|(i, id)| entry(&f.obstacles, i, id).map(|p| p.to_pose())),
        );
        self.least = None;
        for (i, id) in ids.iter().enumerate() {
            if let Some(&d) = entry(&f.clearance, i, id)
                && self.least.as_ref().is_none_or(|l| d < l.1)
            {
                let link = entry(&f.clearance_link, i, id)
                    .cloned()
                    .unwrap_or_else(|| Label::from("?"));
                self.least = Some((i, d, link));
            }
        }
    }
}

/// Why a panel is shown.
#[derive(Debug, Clone, PartialEq)]
pub enum Reason {
    /// Asked for with `--states`, at this time (s).
    Requested(f64),
    /// The first tick.
    Start,
    /// The last tick.
    End,
    /// The closest approach of these obstacles (indices into the ids).
    Closest(Vec<usize>),
}

/// One panel: the run's state at a tick, and why it is shown.
#[derive(Debug, Clone, PartialEq)]
pub struct State {
    /// The run's state.
    pub snapshot: Snapshot,
    /// Why (several reasons when they fall on one tick).
    pub reasons: Vec<Reason>,
}

/// Keeps the Frames `states.svg` needs while a run goes: the ticks asked for, or the start, the
/// end and each obstacle's closest approach. No allocation per tick once its buffers have grown.
#[derive(Debug, Clone, Default)]
pub struct StateRecorder {
    /// Obstacle ids (from the first Frame).
    pub ids: Vec<ObstacleId>,
    /// Ticks to keep, ascending, each with the times that asked for it.
    wanted: Vec<(u64, Vec<Reason>)>,
    kept: Vec<Snapshot>,
    /// Keep each obstacle's closest approach.
    typical: bool,
    /// A Frame has been seen (the ids are known).
    started: bool,
    /// Closest approaches: per obstacle (least clearance, slot); slots shared by the obstacles
    /// whose minimum fell on the same tick, `refs` counting them.
    closest: Vec<Option<(f64, usize)>>,
    slots: Vec<Snapshot>,
    refs: Vec<usize>,
}

impl StateRecorder {
    /// A recorder for a run of `total_steps` ticks of `dt` s.
    pub fn new(times: &StateTimes, dt: f64, total_steps: u64) -> Self {
        let last = total_steps.saturating_sub(1);
        let mut wanted: Vec<(u64, Vec<Reason>)> = Vec::new();
        let mut want = |step: u64, why: Reason| match wanted.iter_mut().find(|w| w.0 == step) {
            Some(w) => w.1.push(why),
            None => wanted.push((step, vec![why])),
        };
        match times {
            StateTimes::Typical => {
                want(0, Reason::Start);
                want(last, Reason::End);
            }
            StateTimes::At(ts) => {
                for &t in ts {
                    let step = (t / dt).round().clamp(0.0, last as f64) as u64;
                    want(step, Reason::Requested(t));
                }
            }
        }
        wanted.sort_by_key(|w| w.0);
        Self {
            wanted,
            typical: matches!(times, StateTimes::Typical),
            ..Self::default()
        }
    }

    /// A recorder of exactly these ticks (the run without avoidance, at the other run's ticks).
    pub fn at_steps(steps: impl IntoIterator<Item = u64>) -> Self {
        let mut wanted: Vec<(u64, Vec<Reason>)> = steps.into_iter().map(|s| (s, vec![])).collect();
        wanted.sort_by_key(|w| w.0);
        wanted.dedup_by_key(|w| w.0);
        Self {
            wanted,
            ..Self::default()
        }
    }

    /// Takes one Frame into account.
    pub fn observe(&mut self, f: &Frame) {
        if !self.started {
            self.started = true;
            self.ids = f.clearance.iter().map(|(k, _)| k.clone()).collect();
            self.closest = vec![None; self.ids.len()];
        }
        if self.wanted.iter().any(|w| w.0 == f.step) && self.kept.iter().all(|k| k.step != f.step) {
            let mut s = Snapshot::default();
            s.fill(f, &self.ids);
            self.kept.push(s);
        }
        if !self.typical {
            return;
        }
        let improved = |i: usize, id: &ObstacleId, closest: &[Option<(f64, usize)>]| {
            entry(&f.clearance, i, id).is_some_and(|d| closest[i].is_none_or(|(best, _)| *d < best))
        };
        if !(self.ids.iter().enumerate()).any(|(i, id)| improved(i, id, &self.closest)) {
            return;
        }
        // One snapshot of this tick, shared by every obstacle whose minimum it is.
        let slot = match self.refs.iter().position(|r| *r == 0) {
            Some(s) => s,
            None => {
                self.slots.push(Snapshot::default());
                self.refs.push(0);
                self.slots.len() - 1
            }
        };
        self.slots[slot].fill(f, &self.ids);
        for i in 0..self.ids.len() {
            if improved(i, &self.ids[i], &self.closest) {
                if let Some((_, old)) = self.closest[i] {
                    self.refs[old] -= 1;
                }
                let d = entry(&f.clearance, i, &self.ids[i])
                    .copied()
                    .unwrap_or(f64::INFINITY);
                self.closest[i] = Some((d, slot));
                self.refs[slot] += 1;
            }
        }
    }

    /// The panels in time order (at most [`MAX_STATES`]).
    pub fn finish(self) -> Vec<State> {
        let mut states: Vec<State> = self
            .kept
            .into_iter()
            .map(|snapshot| {
                let reasons = self
                    .wanted
                    .iter()
                    .find(|w| w.0 == snapshot.step)
                    .map(|w| w.1.clone())
                    .unwrap_or_default();
                State { snapshot, reasons }
            })
            .collect();
        // Closest approaches, least clearance first, as many as fit beside the start and end.
        let mut approaches: Vec<(f64, usize, usize)> = self
            .closest
            .iter()
            .enumerate()
            .filter_map(|(i, c)| c.map(|(d, slot)| (d, i, slot)))
            .collect();
        approaches.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        for (_, i, slot) in approaches {
            let snapshot = &self.slots[slot];
            let same = states.iter().position(|s| s.snapshot.step == snapshot.step);
            match same {
                Some(j) => match states[j]
                    .reasons
                    .iter_mut()
                    .find(|r| matches!(r, Reason::Closest(_)))
                {
                    Some(Reason::Closest(v)) => v.push(i),
                    _ => states[j].reasons.push(Reason::Closest(vec![i])),
                },
                None if states.len() < MAX_STATES => states.push(State {
                    snapshot: snapshot.clone(),
                    reasons: vec![Reason::Closest(vec![i])],
                }),
                None => {}
            }
        }
        states.sort_by_key(|s| s.snapshot.step);
        states
    }

    /// The snapshots kept at the wanted ticks (for [`StateRecorder::at_steps`]), in time order.
    pub fn into_snapshots(mut self) -> Vec<Snapshot> {
        self.kept.sort_by_key(|s| s.step);
        self.kept
    }
}

/// An obstacle's true solids placed in its body frame.
#[derive(Debug, Clone)]
pub struct ObstacleSolids {
    /// The obstacle's id.
    pub id: ObstacleId,
    /// Each solid and its pose in the body frame.
    pub solids: Vec<(Solid, Pose)>,
}

/// The true solids of every obstacle of `scenario` (as the simulation places them).
pub fn scenario_solids(scenario: &Scenario) -> Vec<ObstacleSolids> {
    scenario
        .obstacles
        .iter()
        .map(|o| ObstacleSolids {
            id: ObstacleId::from(o.id.as_str()),
            solids: o
                .primitives
                .iter()
                .map(|p| {
                    let (solid, z) = p.shape.to_primitive().true_solid();
                    let centre = Isometry3::from_parts(
                        Translation3::new(0.0, 0.0, z),
                        UnitQuaternion::identity(),
                    );
                    (solid, p.offset.to_pose() * centre)
                })
                .collect(),
        })
        .collect()
}

mod draw;
pub use draw::{CROP_FACTOR, CROP_MIN_M, OUTLINE_POINTS, StatesFigure};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_times_parse_and_refuse_bad_values() {
        assert_eq!(
            " 0, 1.5 ,320".parse::<StateTimes>(),
            Ok(StateTimes::At(vec![0.0, 1.5, 320.0]))
        );
        assert_eq!("".parse::<StateTimes>(), Err(StateTimesError::Empty));
        assert_eq!("1,,2".parse::<StateTimes>(), Err(StateTimesError::Empty));
        assert_eq!(
            "1,abc".parse::<StateTimes>(),
            Err(StateTimesError::NotANumber { text: "abc".into() })
        );
        assert!(matches!(
            "NaN".parse::<StateTimes>(),
            Err(StateTimesError::NotANumber { .. })
        ));
        assert!(matches!(
            "inf".parse::<StateTimes>(),
            Err(StateTimesError::NotANumber { .. })
        ));
        assert_eq!(
            "-1".parse::<StateTimes>(),
            Err(StateTimesError::BeforeStart { t: -1.0 })
        );
        let many = vec!["1"; MAX_STATES + 1].join(",");
        assert!(matches!(
            many.parse::<StateTimes>(),
            Err(StateTimesError::TooMany { .. })
        ));
        let at = StateTimes::At(vec![0.0, 10.0]);
        assert_eq!(at.check(10.0), Ok(()));
        assert_eq!(
            StateTimes::At(vec![]).check(1.0),
            Err(StateTimesError::Empty)
        );
        assert!(StateTimes::At(vec![f64::NAN]).check(1.0).is_err());
        assert!(StateTimes::At(vec![-0.5]).check(1.0).is_err());
        assert_eq!(StateTimes::Typical.check(0.0), Ok(()));
        assert_eq!(
            at.check(5.0),
            Err(StateTimesError::AfterEnd {
                t: 10.0,
                duration: 5.0
            })
        );
        assert!(
            StateTimesError::AfterEnd {
                t: 10.0,
                duration: 5.0
            }
            .to_string()
            .contains("after the end of the run (5 s)")
        );
    }

    #[test]
    fn the_recorder_keeps_start_end_and_each_closest_approach() {
        let mut f = Frame::default();
        let ids = [ObstacleId::from("a"), ObstacleId::from("b")];
        let mut rec = StateRecorder::new(&StateTimes::Typical, 0.1, 10);
        for step in 0..10u64 {
            f.step = step;
            f.t = step as f64 * 0.1;
            f.link_points = vec![[0.0; 3]; 6];
            // a is closest at tick 3, b at tick 7 (and again equally at 8: the earliest is kept).
            let da = (step as f64 - 3.0).abs();
            let db = if step >= 7 { 0.5 } else { 9.0 - step as f64 };
            f.clearance = super::super::IdMap(vec![(ids[0].clone(), da), (ids[1].clone(), db)]);
            rec.observe(&f);
        }
        let states = rec.finish();
        let steps: Vec<u64> = states.iter().map(|s| s.snapshot.step).collect();
        assert_eq!(steps, [0, 3, 7, 9]);
        assert_eq!(states[1].reasons, [Reason::Closest(vec![0])]);
        assert_eq!(states[2].reasons, [Reason::Closest(vec![1])]);
        assert_eq!(states[0].reasons, [Reason::Start]);
        assert_eq!(states[3].reasons, [Reason::End]);
        // Times asked for: nearest tick, clamped to the last; one panel per tick.
        let mut rec = StateRecorder::new(&StateTimes::At(vec![0.26, 5.0, 0.3]), 0.1, 10);
        for step in 0..10u64 {
            f.step = step;
            rec.observe(&f);
        }
        let steps: Vec<u64> = rec.finish().iter().map(|s| s.snapshot.step).collect();
        assert_eq!(steps, [3, 9]);
    }
}
