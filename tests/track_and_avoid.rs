//! Issue "Track and avoid", items 5 and 7: the adversarial scenarios (api/examples/adversarial/*.json)
//! held to what a predictive avoidance must do, and the joint rates held to be smooth.
//!
//! Every scenario has link radii 0.1 m, joint-rate limits 0.1 rad/s, Δt = 0.01 s and the default
//! `planner.safety.max_joint_acceleration` (0.5 rad/s²). [`EXPECTATIONS`] names what each must show
//! with the defaults:
//!
//! - `Avoidable { null_space_suffices }`: the least exact clearance over the run > 0 and the
//!   end-effector back on the target at the end (`ee_error.position` of the last frame ≤ 1 mm).
//!   Where `null_space_suffices`, the offline search of `common/null_space_search.rs` must first
//!   find a σ profile of pure null-space motion that keeps the clearance > 0 (the claim is shown,
//!   not assumed), and then the planner must not leave the target by more than 5 cm at any time.
//!   Where it is `false`, the search is run for the record and must not succeed (else the table is
//!   wrong): the task has to give way.
//! - `Unavoidable { from_t }`: contact is certain from `from_t` on (each scenario's description
//!   gives the bound), so the first alarm must come in `[from_t, from_t + Δt]` (within one tick; an
//!   alarm before `from_t` is a false one: the obstacle is still and outside λ until then), and
//!   before the first frame with clearance ≤ 0.
//!
//! The paper's method is run beside each for the record. Smoothness (item 5): see
//! [`reversals`]. `cargo test --test track_and_avoid -- --nocapture` prints every figure.

#[path = "common/null_space_search.rs"]
mod null_space_search;

use std::fmt::Write as _;

use nullspace::sim::frame::SafetyStateName;
use nullspace::sim::scenario::{Coverage, Envelope, Objective, SamplingSpec};
use nullspace::sim::{Scenario, Simulation, parse_scenario};

use null_space_search::{SearchSettings, search};

/// What a scenario must show (module doc).
#[derive(Debug, Clone, Copy)]
enum Expect {
    Avoidable { null_space_suffices: bool },
    Unavoidable { from_t: f64 },
}
use Expect::{Avoidable, Unavoidable};

/// Every scenario of api/examples/adversarial/ and what it must show (the intent is in each
/// file's `description`).
const EXPECTATIONS: &[(&str, Expect)] = &[
    (
        "back-and-forth",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    (
        "cone-apex",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    (
        "cuboid-corner",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    ("fast-elbow", Unavoidable { from_t: 5.0 }),
    ("fast-wrist", Unavoidable { from_t: 8.0 }),
    (
        "near-singular",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    (
        "parked-forearm",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    (
        "slip-between",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    (
        "sudden",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    (
        "three-closing",
        Avoidable {
            null_space_suffices: true,
        },
    ),
    (
        "tool-strike",
        Avoidable {
            null_space_suffices: false,
        },
    ),
    (
        "wrist-strike",
        Avoidable {
            null_space_suffices: false,
        },
    ),
];

const FINAL_TRACKING_M: f64 = 1e-3;
const MAX_TRACKING_M: f64 = 0.05;

/// Sawtooth budget: sign reversals of Δθ̇ per joint per avoidance episode (and outside them).
const MAX_REVERSALS_PER_EPISODE: usize = 6;
/// A change of Δθ̇ counts when it is at least this fraction of a_max·Δt.
const REVERSAL_FRACTION: f64 = 0.25;
/// Episodes separated by less than this much `ok` are one (a flickering state earns no budget), s.
const EPISODE_MERGE_S: f64 = 2.0;

fn examples_dir() -> &'static str {
    concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples")
}

fn load(path: &str) -> Scenario {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    parse_scenario(&text).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn adversarial(name: &str) -> Scenario {
    load(&format!("{}/adversarial/{name}.json", examples_dir()))
}

fn expectation(name: &str) -> Expect {
    EXPECTATIONS
        .iter()
        .find(|(n, _)| *n == name)
        .map(|(_, e)| *e)
        .unwrap_or_else(|| panic!("{name} is not in EXPECTATIONS"))
}

/// An avoidance episode: a maximal stretch of frames whose `safety.state` is not `ok`, merged
/// with the next when less than [`EPISODE_MERGE_S`] of `ok` lies between them.
#[derive(Debug, Clone)]
struct Episode {
    start: f64,
    end: f64,
    /// Reversals per joint inside it.
    reversals: [usize; 7],
}

/// Figures of one run.
#[derive(Debug, Clone)]
struct Run {
    least_clearance: f64,
    least_clearance_t: f64,
    first_contact: Option<f64>,
    first_alarm: Option<f64>,
    max_tracking: f64,
    max_tracking_t: f64,
    final_tracking: f64,
    episodes: Vec<Episode>,
    /// Reversals per joint outside every episode.
    reversals_outside: [usize; 7],
    /// Reversals of any size (both changes > 1e-12 rad/s), all joints, for the record.
    reversals_any_size: usize,
    /// Least σ_min of the tool Jacobian over the run.
    least_sigma_min: f64,
}

impl Run {
    fn worst_episode(&self) -> Option<(usize, &Episode)> {
        self.episodes
            .iter()
            .map(|e| (e.reversals.iter().copied().max().unwrap_or(0), e))
            .max_by_key(|(n, _)| *n)
    }

    fn total_reversals(&self) -> usize {
        self.episodes
            .iter()
            .flat_map(|e| e.reversals)
            .chain(self.reversals_outside)
            .sum()
    }
}

/// Runs a scenario to the end and counts, per joint, the sign reversals of Δθ̇ₖ = θ̇ₖ − θ̇ₖ₋₁
/// where both Δθ̇ₖ₋₁ and Δθ̇ₖ are ≥ [`REVERSAL_FRACTION`]·a_max·Δt in size (a sawtooth at the
/// acceleration limit, not rounding noise), each attributed to the episode holding frame k.
fn reversals(s: &Scenario) -> Run {
    let a_max = s.planner.safety.max_joint_acceleration.unwrap_or(0.5);
    let threshold = REVERSAL_FRACTION * a_max * s.planner.dt;
    let mut sim = Simulation::new(s).expect("a valid scenario");
    let mut run = Run {
        least_clearance: f64::INFINITY,
        least_clearance_t: 0.0,
        first_contact: None,
        first_alarm: None,
        max_tracking: 0.0,
        max_tracking_t: 0.0,
        final_tracking: 0.0,
        episodes: Vec::new(),
        reversals_outside: [0; 7],
        reversals_any_size: 0,
        least_sigma_min: f64::INFINITY,
    };
    let mut qdot_prev: Option<[f64; 7]> = None;
    let mut change_prev: Option<[f64; 7]> = None;
    let mut last_not_ok: Option<f64> = None;
    while !sim.done() {
        let f = sim.step();
        let t = f.t;
        let c = f
            .clearance
            .iter()
            .map(|(_, c)| *c)
            .fold(f64::INFINITY, f64::min);
        if c < run.least_clearance {
            run.least_clearance = c;
            run.least_clearance_t = t;
        }
        if c <= 0.0 && run.first_contact.is_none() {
            run.first_contact = Some(t);
        }
        if f.alarm && run.first_alarm.is_none() {
            run.first_alarm = Some(t);
        }
        if f.ee_error.position > run.max_tracking {
            run.max_tracking = f.ee_error.position;
            run.max_tracking_t = t;
        }
        run.final_tracking = f.ee_error.position;
        run.least_sigma_min = run.least_sigma_min.min(f.sigma_min);

        let in_episode = f.safety.state != SafetyStateName::Ok;
        if in_episode {
            let extends = last_not_ok.is_some_and(|l| t - l < EPISODE_MERGE_S);
            match run.episodes.last_mut() {
                Some(e) if extends => e.end = t,
                _ => run.episodes.push(Episode {
                    start: t,
                    end: t,
                    reversals: [0; 7],
                }),
            }
            last_not_ok = Some(t);
        }
        if let Some(p) = qdot_prev {
            let change: [f64; 7] = std::array::from_fn(|j| f.qdot[j] - p[j]);
            if let Some(cp) = change_prev {
                for j in 0..7 {
                    if change[j] * cp[j] < 0.0 && change[j].abs().min(cp[j].abs()) > 1e-12 {
                        run.reversals_any_size += 1;
                    }
                    let large = change[j].abs() >= threshold && cp[j].abs() >= threshold;
                    if large && change[j] * cp[j] < 0.0 {
                        match run.episodes.last_mut() {
                            Some(e) if in_episode => e.reversals[j] += 1,
                            _ => run.reversals_outside[j] += 1,
                        }
                    }
                }
            }
            change_prev = Some(change);
        }
        qdot_prev = Some(std::array::from_fn(|j| f.qdot[j]));
    }
    run
}

/// The paper's method (its key points, objective, envelope; no supervisor, no acceleration bound).
fn paper_method(s: &Scenario) -> Scenario {
    let mut p = s.clone();
    p.arm.key_points = SamplingSpec::Paper;
    p.planner.objective = Objective::Paper;
    p.planner.coverage = Coverage::Samples;
    p.planner.safety.enabled = false;
    p.planner.safety.max_joint_acceleration = None;
    p.planner.envelope = Envelope::Paper;
    p
}

fn fmt_t(t: Option<f64>) -> String {
    t.map_or_else(|| "none".into(), |t| format!("{t:.2} s"))
}

/// Runs one adversarial scenario against its expectation; prints its figures, panics with every
/// failed check.
fn check_scenario(name: &str) {
    let s = adversarial(name);
    let expect = expectation(name);
    let dt = s.planner.dt;
    let mut out = String::new();
    let mut failures = Vec::new();

    let started = std::time::Instant::now();
    let ours = reversals(&s);
    let paper = reversals(&paper_method(&s));
    let _ = writeln!(
        out,
        "{name} ({expect:?}):\n  defaults: least clearance {:.3} m at {:.1} s, first contact {}, first alarm {}, \
         tracking max {:.4} m at {:.1} s, final {:.2e} m, least σ_min {:.3}, reversals {} (worst episode {:?})\n  \
         paper's:  least clearance {:.3} m at {:.1} s, first contact {}",
        ours.least_clearance,
        ours.least_clearance_t,
        fmt_t(ours.first_contact),
        fmt_t(ours.first_alarm),
        ours.max_tracking,
        ours.max_tracking_t,
        ours.final_tracking,
        ours.least_sigma_min,
        ours.total_reversals(),
        ours.worst_episode().map(|(n, e)| (n, e.start, e.end)),
        paper.least_clearance,
        paper.least_clearance_t,
        fmt_t(paper.first_contact),
    );
    match expect {
        Avoidable {
            null_space_suffices,
        } => {
            let found = search(&s, &SearchSettings::default());
            let _ = writeln!(
                out,
                "  null-space search: least clearance {:.3} m at {:.1} s, tracking max {:.2e} m, final {:.2e} m; σ: {}",
                found.least_clearance,
                found.least_clearance_t,
                found.max_tracking_error,
                found.final_tracking_error,
                found.profile_text(s.duration)
            );
            if null_space_suffices && found.least_clearance <= 0.0 {
                failures.push(format!(
                    "the search found no null-space profile (best least clearance {:.3} m): \
                     the table's null_space_suffices is not shown",
                    found.least_clearance
                ));
            }
            if !null_space_suffices && found.least_clearance > 0.0 {
                failures.push(
                    "the search found a null-space profile: mark null_space_suffices true".into(),
                );
            }
            if ours.least_clearance <= 0.0 {
                failures.push(format!(
                    "contact: least clearance {:.3} m at {:.2} s (first at {})",
                    ours.least_clearance,
                    ours.least_clearance_t,
                    fmt_t(ours.first_contact)
                ));
            }
            if ours.final_tracking > FINAL_TRACKING_M {
                failures.push(format!(
                    "final tracking error {:.4} m > {FINAL_TRACKING_M} m",
                    ours.final_tracking
                ));
            }
            if null_space_suffices && ours.max_tracking > MAX_TRACKING_M {
                failures.push(format!(
                    "the null space suffices, yet the task gave way by {:.3} m (at {:.1} s) > {MAX_TRACKING_M} m",
                    ours.max_tracking, ours.max_tracking_t
                ));
            }
        }
        Unavoidable { from_t } => {
            match ours.first_contact {
                None => failures.push(format!(
                    "no contact at all: the scenario does not make contact certain from {from_t} s"
                )),
                Some(contact) if ours.first_alarm.is_none_or(|a| a >= contact) => {
                    failures.push(format!(
                        "the alarm ({}) did not come before the contact ({contact:.2} s)",
                        fmt_t(ours.first_alarm)
                    ))
                }
                _ => {}
            }
            match ours.first_alarm {
                Some(a) if a < from_t - 1e-9 => {
                    failures.push(format!("a false alarm at {a:.2} s, before {from_t} s"))
                }
                Some(a) if a > from_t + dt + 1e-9 => failures.push(format!(
                    "the alarm came at {a:.2} s, later than one tick after {from_t} s"
                )),
                None => failures.push("no alarm".into()),
                _ => {}
            }
        }
    }
    let _ = writeln!(out, "  ({:.1} s)", started.elapsed().as_secs_f64());
    print!("{out}");
    assert!(failures.is_empty(), "{name}: {}", failures.join("; "));
}

macro_rules! adversarial_tests {
    ($($test:ident => $name:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check_scenario($name);
            }
        )*
        /// The table and the directory name the same scenarios, and every one is built as the
        /// issue asks.
        #[test]
        fn every_adversarial_scenario_is_in_the_table_and_built_as_asked() {
            let tested = [$($name),*];
            let dir = format!("{}/adversarial", examples_dir());
            let mut files: Vec<String> = std::fs::read_dir(&dir)
                .expect("the adversarial scenarios ship with the crate")
                .filter_map(Result::ok)
                .map(|e| e.path())
                .filter(|p| p.extension().is_some_and(|x| x == "json"))
                .map(|p| p.file_stem().unwrap().to_string_lossy().into_owned())
                .collect();
            files.sort();
            let mut table: Vec<String> = EXPECTATIONS.iter().map(|(n, _)| n.to_string()).collect();
            table.sort();
            assert_eq!(files, table, "api/examples/adversarial/ against EXPECTATIONS");
            let mut with_tests: Vec<String> = tested.iter().map(|n| n.to_string()).collect();
            with_tests.sort();
            assert_eq!(with_tests, table, "a test per scenario");
            assert!(files.len() >= 12);
            for name in &files {
                let s = adversarial(name);
                assert_eq!(s.arm.link_radii(), [0.1; 5], "{name}: link radii");
                assert_eq!(s.arm.joint_rate_limits, Some(vec![0.1; 7]), "{name}: joint-rate limits");
                assert_eq!(s.planner.dt, 0.01, "{name}: dt");
                assert!(s.duration <= 150.0, "{name}: {} s", s.duration);
                assert!(
                    s.description.as_ref().is_some_and(|d| d.len() > 40),
                    "{name}: the intent belongs in the description"
                );
            }
        }
    };
}

adversarial_tests! {
    back_and_forth => "back-and-forth",
    cone_apex => "cone-apex",
    cuboid_corner => "cuboid-corner",
    fast_elbow => "fast-elbow",
    fast_wrist => "fast-wrist",
    near_singular => "near-singular",
    parked_forearm => "parked-forearm",
    slip_between => "slip-between",
    sudden => "sudden",
    three_closing => "three-closing",
    tool_strike => "tool-strike",
    wrist_strike => "wrist-strike",
}

/// Item 5: no sawtooth of the joint rates at the acceleration limit. With the defaults, each
/// joint reverses its Δθ̇ (both changes ≥ 25 % of a_max·Δt) at most
/// [`MAX_REVERSALS_PER_EPISODE`] times per avoidance episode, and as often outside them.
fn check_smooth(path: &str) {
    let s = load(path);
    let started = std::time::Instant::now();
    let run = reversals(&s);
    let name = std::path::Path::new(path)
        .strip_prefix(examples_dir())
        .map_or(path.into(), |p| p.display().to_string());
    let mut out = format!(
        "{name}: {} reversals ({} of any size), {} episodes, outside {:?} ({:.1} s)\n",
        run.total_reversals(),
        run.reversals_any_size,
        run.episodes.len(),
        run.reversals_outside,
        started.elapsed().as_secs_f64()
    );
    let mut failures = Vec::new();
    for e in &run.episodes {
        let worst = e.reversals.iter().copied().max().unwrap_or(0);
        if worst > 0 {
            let _ = writeln!(
                out,
                "  episode {:.2}–{:.2} s: {:?}",
                e.start, e.end, e.reversals
            );
        }
        if worst > MAX_REVERSALS_PER_EPISODE {
            failures.push(format!(
                "{worst} reversals of one joint in the episode {:.2}–{:.2} s ({:?})",
                e.start, e.end, e.reversals
            ));
        }
    }
    let outside = run.reversals_outside.iter().copied().max().unwrap_or(0);
    if outside > MAX_REVERSALS_PER_EPISODE {
        failures.push(format!(
            "{outside} reversals of one joint outside the episodes ({:?})",
            run.reversals_outside
        ));
    }
    print!("{out}");
    assert!(failures.is_empty(), "{name}: {}", failures.join("; "));
}

macro_rules! smoothness_tests {
    ($($test:ident => $path:literal),* $(,)?) => {
        $(
            #[test]
            fn $test() {
                check_smooth(&format!("{}/{}", examples_dir(), $path));
            }
        )*
        /// Every example file has its smoothness test.
        #[test]
        fn every_example_has_a_smoothness_test() {
            let mut tested: Vec<&str> = vec![$($path),*];
            tested.sort();
            let mut files = Vec::new();
            for sub in ["", "adversarial/"] {
                let dir = format!("{}/{sub}", examples_dir());
                for e in std::fs::read_dir(&dir).unwrap().filter_map(Result::ok) {
                    let p = e.path();
                    if p.extension().is_some_and(|x| x == "json") {
                        files.push(format!("{sub}{}", p.file_name().unwrap().to_string_lossy()));
                    }
                }
            }
            files.sort();
            assert_eq!(files, tested);
        }
    };
}

smoothness_tests! {
    smooth_free_floating_5_2 => "free-floating-5-2.json",
    smooth_paper_5_2 => "paper-5-2.json",
    smooth_paper_5_3_oscillating => "paper-5-3-oscillating.json",
    smooth_stress_crossing => "stress-crossing.json",
    smooth_back_and_forth => "adversarial/back-and-forth.json",
    smooth_cone_apex => "adversarial/cone-apex.json",
    smooth_cuboid_corner => "adversarial/cuboid-corner.json",
    smooth_fast_elbow => "adversarial/fast-elbow.json",
    smooth_fast_wrist => "adversarial/fast-wrist.json",
    smooth_near_singular => "adversarial/near-singular.json",
    smooth_parked_forearm => "adversarial/parked-forearm.json",
    smooth_slip_between => "adversarial/slip-between.json",
    smooth_sudden => "adversarial/sudden.json",
    smooth_three_closing => "adversarial/three-closing.json",
    smooth_tool_strike => "adversarial/tool-strike.json",
    smooth_wrist_strike => "adversarial/wrist-strike.json",
}
