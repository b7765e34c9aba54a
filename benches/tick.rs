//! One simulation tick with N = 2, 10 and 100 obstacles, the defaults beside the paper's method:
//! `api/examples/paper-5-2.json` (its two obstacles), and for N > 2 copies of them spread over the
//! workspace, each with its own twist. A tick is everything `nullspace simulate` does per Δt but
//! the writing: exact clearance, the planning step, the predictive guard (defaults), the Frame.

#[allow(dead_code)] // the shared fixtures: this bench takes only their Lcg
mod fixtures;

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use fixtures::Lcg;
use nullspace::sim::{Scenario, Simulation, parse_scenario};
use serde_json::{Value, json};
use std::hint::black_box;

fn example() -> Value {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples/paper-5-2.json");
    serde_json::from_str(&std::fs::read_to_string(path).expect("the example ships")).expect("JSON")
}

/// The example with `n` obstacles: its own two, then shifted copies with random twists.
fn with_obstacles(n: usize, planner: &Value) -> Scenario {
    let mut v = example();
    let originals = v["obstacles"].as_array().expect("obstacles").clone();
    let mut rng = Lcg(5);
    let obstacles: Vec<Value> = (0..n)
        .map(|i| {
            let mut o = originals[i % originals.len()].clone();
            if i >= originals.len() {
                o["id"] = json!(format!("copy-{i}"));
                let p = &mut o["pose"]["position"];
                for axis in 0..3 {
                    let shifted = p[axis].as_f64().expect("number") + rng.range(-3.0, 3.0);
                    p[axis] = json!(shifted);
                }
                let twist = |rng: &mut Lcg, s: f64| json!([rng.range(-s, s), rng.range(-s, s), rng.range(-s, s)]);
                o["motion"] = json!({"type": "twist", "linear": twist(&mut rng, 0.03), "angular": twist(&mut rng, 0.01)});
            }
            o
        })
        .collect();
    v["obstacles"] = Value::Array(obstacles);
    let dt = v["planner"]["dt"].clone();
    v["planner"] = planner.clone();
    v["planner"]["dt"] = dt;
    parse_scenario(&v.to_string()).expect("valid")
}

fn bench_tick(c: &mut Criterion) {
    let paper = json!({
        "objective": "paper", "coverage": "samples", "envelope": "paper",
        "prediction": "paper", "safety": {"enabled": false}
    });
    let mut group = c.benchmark_group("tick");
    for n in [2usize, 10, 100] {
        for (label, planner) in [
            ("defaults", json!({})),
            ("no_lookahead", json!({"safety": {"lookahead": 0}})),
            ("supervisor", json!({"safety": {"mode": "supervisor"}})),
            ("paper", paper.clone()),
        ] {
            let s = with_obstacles(n, &planner);
            let mut sim = Simulation::new(&s).expect("valid");
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| {
                b.iter(|| {
                    if sim.done() {
                        sim = Simulation::new(&s).expect("valid");
                    }
                    black_box(sim.step().qdot[0]);
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_tick);
criterion_main!(benches);
