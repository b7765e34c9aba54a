//! An offline search, for tests, of whether pure null-space motion keeps a scenario clear.
//!
//! The arm is driven by hand, not by the planner:
//!
//! ```text
//! Θ̇ = s·(Θ̇_task + σ(t)·n̂(Θ)),   s = min(1, ω_max / max|·|ᵢ)        (uniform rate scaling)
//! Θ̇ then bounded to |Θ̈ᵢ| ≤ a_max (the planner's uniform rule)
//! Θ_{k+1} = Θ_k + Θ̇·Δt
//! ```
//!
//! with Θ̇_task = J⁺ẋₑ (the task alone, as a simulation without avoidance and without the
//! supervisor computes it), n̂ the unit vector spanning the 1-D null space of the 6×7 tool
//! Jacobian (found as (I − J⁺J)·n̂_prev, so its sign stays continuous), and σ(t) piecewise
//! constant over segments. A beam search over a few σ per segment (cloning the whole state)
//! looks for a profile with the least exact clearance > 0 over the run.
//!
//! Mechanics, public API only: a [`Simulation`] of the scenario with `planner.avoidance = false`,
//! `planner.safety.enabled = false`, no acceleration bound and no joint-rate limits of its own, so
//! that a Frame's `qdot` is the unscaled J⁺ẋₑ at the Frame's `q`; each tick the next Θ is fed
//! back with [`Simulation::set_measured_joints`], and the Frame's `clearance` (exact, link capsules
//! against true solids) and `ee_error` are read.
//!
//! The search runs at a coarser Δt (0.05 s by default: the scenarios' obstacles move ≤ 3 cm/s
//! while they threaten, so between two search ticks the clearance changes by ≲ 2.5 cm, and the
//! beam keeps a margin); the profile it returns is then replayed at the scenario's own Δt and that
//! replay's figures are the ones reported and asserted.

#![allow(dead_code)]

use nalgebra::SVector;
use nullspace::planner::null_space_projection;
use nullspace::planner::safety::limit_acceleration;
use nullspace::sim::{Scenario, Simulation};

type Joints = SVector<f64, 7>;

/// How the search explores.
#[derive(Debug, Clone)]
pub struct SearchSettings {
    /// Δt of the search's copy, s.
    pub dt: f64,
    /// Length of a segment of constant σ, s.
    pub segment_s: f64,
    /// The σ values tried per segment, rad/s (|n̂| = 1, so |σ| ≤ ω_max keeps every joint within it).
    pub sigmas: Vec<f64>,
    /// States kept per segment.
    pub beam: usize,
    /// Least-clearance level above which candidates count as equally safe, m; among them the
    /// one farther from the obstacles now is preferred, up to [`Self::far`].
    pub safe_level: f64,
    /// Clearance beyond which a state counts as far from everything, m; among such states the
    /// smaller |σ| is preferred (no motion without a reason).
    pub far: f64,
    /// Lookahead, s: each candidate is also rolled out this long with its σ held, and the least
    /// clearance of the rollout counts as if it had happened (so that a swing started early, while
    /// nothing is near yet, is told from waiting).
    pub lookahead_s: f64,
}

impl Default for SearchSettings {
    fn default() -> Self {
        Self {
            dt: 0.05,
            segment_s: 2.0,
            sigmas: vec![-0.1, -0.05, 0.0, 0.05, 0.1],
            beam: 4,
            safe_level: 0.15,
            far: 1.0,
            lookahead_s: 30.0,
        }
    }
}

/// What a run of a σ profile gave.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// (start time s, σ rad/s) of each segment, merged where σ repeats.
    pub profile: Vec<(f64, f64)>,
    /// Least exact clearance over the run and every obstacle, m, and when.
    pub least_clearance: f64,
    /// Time of `least_clearance`, s.
    pub least_clearance_t: f64,
    /// Largest end-effector position error over the run, m.
    pub max_tracking_error: f64,
    /// Position error of the last frame, m.
    pub final_tracking_error: f64,
}

impl Outcome {
    /// The profile as text: `0–12 s +0.10, 12–30 s +0.00, …` (the first 16 segments).
    pub fn profile_text(&self, end: f64) -> String {
        const SHOWN: usize = 16;
        let mut parts = Vec::new();
        for (i, (start, sigma)) in self.profile.iter().enumerate().take(SHOWN) {
            let stop = self.profile.get(i + 1).map_or(end, |p| p.0);
            parts.push(format!("{start:.0}–{stop:.0} s {sigma:+.2}"));
        }
        if self.profile.len() > SHOWN {
            parts.push(format!("… ({} segments)", self.profile.len()));
        }
        parts.join(", ")
    }
}

/// The search's copy of a scenario: the planner reduced to J⁺ẋₑ (see the module doc).
fn task_only(scenario: &Scenario, dt: f64) -> Scenario {
    let mut s = scenario.clone();
    s.planner.avoidance = false;
    s.planner.safety.enabled = false;
    s.planner.safety.max_joint_acceleration = None;
    s.arm.joint_rate_limits = None;
    s.planner.dt = dt;
    s
}

/// The arm driven by hand, one tick at a time.
#[derive(Clone)]
struct Driver {
    sim: Simulation,
    n_hat: Option<Joints>,
    qdot_prev: Joints,
    /// Θ fed back for the next tick.
    q_next: Joints,
    rate_limit: f64,
    a_max: f64,
    profile: Vec<(f64, f64)>,
    least_clearance: f64,
    least_clearance_t: f64,
    clearance_now: f64,
    /// Least clearance of the last rollout (≤ `least_clearance`).
    rollout_least: f64,
    max_tracking_error: f64,
    final_tracking_error: f64,
}

impl Driver {
    fn new(scenario: &Scenario, dt: f64) -> Self {
        let rate_limit = scenario
            .arm
            .joint_rate_limits
            .as_ref()
            .map_or(f64::INFINITY, |l| {
                l.iter().copied().fold(f64::INFINITY, f64::min)
            });
        Self {
            sim: Simulation::new(&task_only(scenario, dt)).expect("a valid scenario"),
            n_hat: None,
            qdot_prev: Joints::zeros(),
            q_next: Joints::from_column_slice(&scenario.initial_joints),
            rate_limit,
            a_max: scenario
                .planner
                .safety
                .max_joint_acceleration
                .unwrap_or(0.5),
            profile: Vec::new(),
            least_clearance: f64::INFINITY,
            least_clearance_t: 0.0,
            clearance_now: f64::INFINITY,
            rollout_least: f64::INFINITY,
            max_tracking_error: 0.0,
            final_tracking_error: 0.0,
        }
    }

    /// The unit null-space direction at `q`, continuous in sign with the last one.
    fn null_direction(&mut self, q: &Joints) -> Joints {
        let arm = self.sim.arm::<7>().expect("a 7-joint arm");
        let jacobian = arm.jacobian(&arm.frames(q));
        let projected = self
            .n_hat
            .map(|n| null_space_projection(&jacobian, &n))
            .filter(|n| n.norm() > 0.5);
        let n = projected.unwrap_or_else(|| {
            // First tick (or a jump): the largest projection of a coordinate axis.
            (0..7)
                .map(|i| null_space_projection(&jacobian, &Joints::ith(i, 1.0)))
                .max_by(|a, b| a.norm().total_cmp(&b.norm()))
                .unwrap_or_else(Joints::zeros)
        });
        let n = n / n.norm().max(1e-300);
        self.n_hat = Some(n);
        n
    }

    /// One tick with null-space speed `sigma` (rad/s).
    fn tick(&mut self, sigma: f64) {
        let dt = self.sim.dt();
        let f = self.sim.step();
        let (t, q, qdot_task) = (
            f.t,
            Joints::from_column_slice(&f.q),
            Joints::from_column_slice(&f.qdot),
        );
        let c = f
            .clearance
            .iter()
            .map(|(_, c)| *c)
            .fold(f64::INFINITY, f64::min);
        let e = f.ee_error.position;
        self.clearance_now = c;
        if c < self.least_clearance {
            self.least_clearance = c;
            self.least_clearance_t = t;
        }
        self.max_tracking_error = self.max_tracking_error.max(e);
        self.final_tracking_error = e;
        let n = self.null_direction(&q);
        let mut qdot = qdot_task + n * sigma;
        let largest = qdot.amax();
        if largest > self.rate_limit {
            qdot *= self.rate_limit / largest;
        }
        let qdot = limit_acceleration(&qdot, &self.qdot_prev, Some(self.a_max), dt);
        self.qdot_prev = qdot;
        let next = q + qdot * dt;
        self.q_next = next;
        self.sim
            .set_measured_joints(next.as_slice())
            .expect("finite joints");
    }

    /// Runs σ until `until` s (or the end).
    fn run_segment(&mut self, sigma: f64, until: f64) {
        let t = self.sim.time();
        if self.profile.last().is_none_or(|p| p.1 != sigma) {
            self.profile.push((t, sigma));
        }
        while !self.sim.done() && self.sim.time() < until - 1e-9 {
            self.tick(sigma);
        }
    }

    fn outcome(&self) -> Outcome {
        Outcome {
            profile: self.profile.clone(),
            least_clearance: self.least_clearance,
            least_clearance_t: self.least_clearance_t,
            max_tracking_error: self.max_tracking_error,
            final_tracking_error: self.final_tracking_error,
        }
    }
}

/// Replays a σ profile on the scenario at its own Δt.
pub fn replay(scenario: &Scenario, profile: &[(f64, f64)]) -> Outcome {
    let mut d = Driver::new(scenario, scenario.planner.dt);
    for (i, (_, sigma)) in profile.iter().enumerate() {
        let until = profile.get(i + 1).map_or(f64::INFINITY, |p| p.0);
        d.run_segment(*sigma, until);
    }
    d.outcome()
}

/// Beam search over σ profiles; returns the best one found, replayed at the scenario's Δt.
/// "Best": the greatest least clearance of the coarse run.
pub fn search(scenario: &Scenario, settings: &SearchSettings) -> Outcome {
    let mut beam = vec![Driver::new(scenario, settings.dt)];
    let mut until = 0.0;
    while beam.iter().any(|d| !d.sim.done()) {
        until += settings.segment_s;
        let mut next: Vec<Driver> = Vec::with_capacity(beam.len() * settings.sigmas.len());
        for d in &beam {
            for &sigma in &settings.sigmas {
                let mut c = d.clone();
                c.run_segment(sigma, until);
                next.push(c);
            }
        }
        for c in &mut next {
            let mut ahead = c.clone();
            let sigma = ahead.profile.last().map_or(0.0, |p| p.1);
            ahead.run_segment(sigma, until + settings.lookahead_s);
            c.rollout_least = ahead.least_clearance;
        }
        let (level, far) = (settings.safe_level, settings.far);
        let key = |d: &Driver| {
            let sigma = d.profile.last().map_or(0.0, |p| p.1.abs());
            (d.rollout_least.min(level), d.clearance_now.min(far), -sigma)
        };
        next.sort_by(|a, b| {
            let (ka, kb) = (key(a), key(b));
            kb.0.total_cmp(&ka.0)
                .then(kb.1.total_cmp(&ka.1))
                .then(kb.2.total_cmp(&ka.2))
        });
        // Keep distinct states: candidates whose joints agree to 1 mrad are one.
        let mut kept: Vec<Driver> = Vec::with_capacity(settings.beam);
        for c in next {
            let same = kept.iter().any(|k| (k.q_next - c.q_next).amax() < 1e-3);
            if !same {
                kept.push(c);
            }
            if kept.len() == settings.beam {
                break;
            }
        }
        beam = kept;
    }
    let best = beam
        .iter()
        .max_by(|a, b| a.least_clearance.total_cmp(&b.least_clearance))
        .expect("a non-empty beam");
    replay(scenario, &best.profile)
}
