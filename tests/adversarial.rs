//! Issue "Safety beyond the paper": adversarial scenarios (api/examples/adversarial/*.json) run with
//! the defaults. Contact is never silent: every frame with an exact clearance (link radius 0.1 m)
//! ≤ 0 carries the alarm (docs/guarantees.md, 1). Whether each scenario is
//! avoided, and how, is held in tests/track_and_avoid.rs. The paper's method is run beside them
//! for the record (`cargo test --test adversarial -- --nocapture` prints both).

use nullspace::sim::scenario::{Coverage, Objective, SamplingSpec};
use nullspace::sim::{Scenario, Simulation, parse_scenario};

struct Outcome {
    min_clearance: f64,
    min_clearance_t: f64,
    first_contact: Option<f64>,
    /// The first frame with clearance ≤ 0 and no alarm.
    silent_contact: Option<f64>,
    all_finite: bool,
}

fn scenarios() -> Vec<(String, Scenario)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples/adversarial");
    let mut out: Vec<(String, Scenario)> = std::fs::read_dir(dir)
        .expect("the adversarial scenarios ship with the crate")
        .filter_map(Result::ok)
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).unwrap();
            let name = p.file_stem().unwrap().to_string_lossy().into_owned();
            let s = parse_scenario(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, s)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    out
}

fn run(s: &Scenario) -> Outcome {
    let mut sim = Simulation::new(s).unwrap();
    let mut o = Outcome {
        min_clearance: f64::INFINITY,
        min_clearance_t: 0.0,
        first_contact: None,
        silent_contact: None,
        all_finite: true,
    };
    while !sim.done() {
        let f = sim.step();
        let json = serde_json::to_string(f).unwrap();
        o.all_finite &= !json.contains("null") || f.d_min.is_none() || !json.contains("NaN");
        o.all_finite &= f.qdot.iter().chain(&f.q).all(|x| x.is_finite());
        let c = f
            .clearance
            .iter()
            .map(|(_, c)| *c)
            .fold(f64::INFINITY, f64::min);
        if c < o.min_clearance {
            o.min_clearance = c;
            o.min_clearance_t = f.t;
        }
        if c <= 0.0 && o.first_contact.is_none() {
            o.first_contact = Some(f.t);
        }
        if c <= 0.0 && !f.alarm && o.silent_contact.is_none() {
            o.silent_contact = Some(f.t);
        }
    }
    o
}

fn paper_method(s: &mut Scenario) {
    s.arm.key_points = SamplingSpec::Paper;
    s.planner.objective = Objective::Paper;
    s.planner.coverage = Coverage::Samples;
    s.planner.safety.enabled = false;
    s.planner.safety.max_joint_acceleration = None;
    s.planner.envelope = nullspace::geometry::Envelope::Paper;
}

#[test]
fn no_silent_collision_on_any_adversarial_scenario() {
    let all = scenarios();
    assert!(all.len() >= 12, "the twelve scenarios of the issues");
    let mut failures = Vec::new();
    println!(
        "{:<16} {:>24} {:>30}",
        "scenario", "defaults: min clearance", "paper's method: min clearance"
    );
    for (name, s) in &all {
        let ours = run(s);
        let mut p = s.clone();
        paper_method(&mut p);
        let paper = run(&p);
        println!(
            "{name:<16} {:>12.3} m at {:>6.1} s {:>16.3} m at {:>6.1} s{}",
            ours.min_clearance,
            ours.min_clearance_t,
            paper.min_clearance,
            paper.min_clearance_t,
            paper
                .first_contact
                .map(|t| format!(" (contact at {t:.1} s)"))
                .unwrap_or_default()
        );
        assert!(ours.all_finite, "{name}: non-finite numbers in a frame");
        if let Some(t) = ours.silent_contact {
            failures.push(format!("{name}: silent contact at {t} s"));
        }
        if let Some(t) = ours.first_contact {
            println!("  {name}: contact at {t:.2} s, with the alarm raised");
        }
    }
    assert!(failures.is_empty(), "{failures:?}");
}

/// The largest change of any joint rate between consecutive ticks over a run, rad/s.
fn largest_rate_jump(s: &Scenario) -> (f64, f64) {
    let mut sim = Simulation::new(s).unwrap();
    let mut previous: Option<Vec<f64>> = None;
    let mut worst = (0.0, 0.0);
    while !sim.done() {
        let f = sim.step();
        if let Some(p) = previous {
            let jump = f
                .qdot
                .iter()
                .zip(&p)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            if jump > worst.0 {
                worst = (jump, f.t);
            }
        }
        previous = Some(f.qdot.clone());
    }
    worst
}

#[test]
fn joint_rates_never_jump_when_the_active_point_switches() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/api/examples/stress-crossing.json"
    );
    let s = parse_scenario(&std::fs::read_to_string(path).unwrap()).unwrap();
    let a_max = s.planner.safety.max_joint_acceleration.unwrap();
    let (ours, t) = largest_rate_jump(&s);
    assert!(
        ours <= a_max * s.planner.dt * (1.0 + 1e-9),
        "jump {ours} rad/s at {t} s"
    );
    // The paper's method jumps when the active point switches from S to M1 (near 108 s).
    let mut p = s.clone();
    paper_method(&mut p);
    let (paper, t_paper) = largest_rate_jump(&p);
    println!(
        "largest Θ̇ change per tick: ours {ours:.2e} rad/s, paper's {paper:.2e} rad/s at {t_paper:.2} s"
    );
    assert!(
        paper > 10.0 * ours,
        "the paper's method was expected to jump: {paper} vs {ours}"
    );
}
