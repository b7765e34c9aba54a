//! The simulation loop on `api/examples/paper-5-2.json` at Δt = 10 ms (32,000 ticks): planning
//! alone, and planning while writing the CSV and JSON Lines traces (to memory, so the disk is not
//! what is measured) — on the writer thread of `nullspace simulate` (with and without the arm
//! points in the JSON lines), and on the loop's own thread.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nullspace::sim::trace::{CsvTrace, JsonlTrace, TraceWriter};
use nullspace::sim::{JsonFields, Scenario, Simulation, parse_scenario};

fn scenario() -> Scenario {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples/paper-5-2.json");
    let text = std::fs::read_to_string(path).expect("the example ships with the crate");
    let s = parse_scenario(&text).expect("the example is valid");
    assert_eq!((s.duration / s.planner.dt).round() as u64, 32_000);
    s
}

fn loop_bench(c: &mut Criterion) {
    let s = scenario();
    let mut group = c.benchmark_group("sim_paper_5_2");
    group.sample_size(10);
    group.throughput(Throughput::Elements(32_000));
    group.bench_function("loop_no_output", |b| {
        b.iter(|| {
            let mut sim = Simulation::new(&s).expect("valid");
            while !sim.done() {
                black_box(sim.step());
            }
        })
    });
    let mut csv_buf = Some(Vec::with_capacity(16 << 20));
    let mut jsonl_buf = Some(Vec::with_capacity(64 << 20));
    // What `nullspace simulate` writes (the JSON lines without the arm points), then with them
    // (`--arm-points`).
    for (name, fields) in [
        ("loop_with_csv_and_jsonl", JsonFields::WithoutArmPoints),
        ("loop_with_csv_and_jsonl_arm_points", JsonFields::All),
    ] {
        group.bench_function(name, |b| {
            b.iter(|| {
                let mut csv = csv_buf.take().expect("returned by the last iteration");
                let mut jsonl = jsonl_buf.take().expect("returned by the last iteration");
                csv.clear();
                jsonl.clear();
                let mut traces = TraceWriter::new(csv, jsonl, fields);
                let mut sim = Simulation::new(&s).expect("valid");
                while !sim.done() {
                    traces.push(sim.step()).expect("memory");
                }
                let (csv, jsonl) = traces.finish().expect("memory");
                csv_buf = Some(csv);
                jsonl_buf = Some(jsonl);
            })
        });
    }
    // The same writing on the loop's own thread: what the formatting costs.
    let mut csv_buf = Vec::with_capacity(16 << 20);
    let mut jsonl_buf = Vec::with_capacity(64 << 20);
    group.bench_function("loop_with_csv_and_jsonl_one_thread", |b| {
        b.iter(|| {
            csv_buf.clear();
            jsonl_buf.clear();
            let mut csv = CsvTrace::new(&mut csv_buf);
            let mut jsonl = JsonlTrace::new(&mut jsonl_buf, JsonFields::WithoutArmPoints);
            let mut sim = Simulation::new(&s).expect("valid");
            while !sim.done() {
                let f = sim.step();
                jsonl.write(f).expect("memory");
                csv.write(f).expect("memory");
            }
        })
    });
    group.finish();

    // The writing alone: 2,000 Frames of the run formatted on one thread (what a tick's lines
    // cost, without the planning).
    let mut sim = Simulation::new(&s).expect("valid");
    let frames: Vec<_> = (0..2000).map(|_| sim.step().clone()).collect();
    let mut group = c.benchmark_group("trace_writing");
    group.throughput(Throughput::Elements(frames.len() as u64));
    for (name, fields) in [
        ("csv_and_jsonl", JsonFields::WithoutArmPoints),
        ("csv_and_jsonl_arm_points", JsonFields::All),
    ] {
        let mut csv_buf = Vec::with_capacity(4 << 20);
        let mut jsonl_buf = Vec::with_capacity(16 << 20);
        group.bench_function(name, |b| {
            b.iter(|| {
                csv_buf.clear();
                jsonl_buf.clear();
                let mut csv = CsvTrace::new(&mut csv_buf);
                let mut jsonl = JsonlTrace::new(&mut jsonl_buf, fields);
                for f in &frames {
                    jsonl.write(f).expect("memory");
                    csv.write(f).expect("memory");
                }
            })
        });
    }
    group.finish();
}

criterion_group!(benches, loop_bench);
criterion_main!(benches);
