//! The trace writers through their public interface: the Frame's JSON is serde_json's to the
//! byte, the JSON Lines worker writes exactly what a single thread writes, and I/O errors come back
//! naming the trace instead of hanging or vanishing.

use std::io::{self, Write};
use std::sync::Arc;

use serde_json::Value;

use nullspace::sim::frame::{ActivePoint, BaseFrame, IdMap, Refill, SafetyFrame, SafetyStateName};
use nullspace::sim::scenario::{Orientation, PoseSpec, QuaternionSpec, TwistSpec};
use nullspace::sim::text::{Digits, Text};
use nullspace::sim::trace::{CsvTrace, JsonlTrace, TraceWriter};
use nullspace::sim::{
    Frame, FrameMembers, JsonFields, Label, ObstacleId, Scenario, Simulation, parse_scenario,
};

fn example(name: &str, duration: f64) -> Scenario {
    let path = format!("{}/api/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let mut s = parse_scenario(&std::fs::read_to_string(&path).unwrap()).unwrap();
    s.duration = duration;
    s
}

fn frames(s: &Scenario) -> Vec<Frame> {
    let mut sim = Simulation::new(s).unwrap();
    let mut out = Vec::new();
    while !sim.done() {
        out.push(sim.step().clone());
    }
    out
}

/// Frames of every kind the loop makes: two obstacles, a free-floating base, none at all, and
/// the supervisor busy (the stress run near its crossing, with reasons and limiting threats).
fn assorted_frames() -> Vec<Frame> {
    let mut all = frames(&example("paper-5-2", 0.5));
    all.extend(frames(&example("free-floating-5-2", 0.5)));
    let mut empty = example("paper-5-2", 0.2);
    empty.obstacles.clear();
    all.extend(frames(&empty));
    let mut stress = example("stress-crossing", 120.0);
    stress.planner.dt = 0.1;
    all.extend(frames(&stress));
    all
}

/// A Frame built by hand to reach what the loop does not write: names that need escaping,
/// Euler orientations, numbers that are not finite (serde_json writes them as null).
fn odd_frame() -> Frame {
    let id = |s: &str| ObstacleId(Arc::from(s));
    let pose = |orientation| PoseSpec {
        position: [1.5, -0.0, 1e-300],
        orientation,
    };
    Frame {
        t: 1e21,
        step: u64::MAX,
        q: vec![0.1, -2.5e-7, f64::NAN, 3.0, f64::INFINITY, -1.0, 0.0],
        d_hat: IdMap(vec![
            (id("a\"b"), 1.0),
            (id("tab\there"), f64::NEG_INFINITY),
        ]),
        d_min: Some(-0.25),
        active: Some(ActivePoint {
            obstacle: id("a\"b"),
            key_point: Label::from("S-E1@0.250"),
        }),
        clearance: IdMap(vec![(id("é✓\\"), 5e-324)]),
        d_hat_point: IdMap(vec![(id("x"), Label::from("\u{1}"))]),
        ee: pose(Orientation::EulerXyz([0.1, 0.2, 0.3])),
        target: pose(Orientation::EulerZyx([f64::MAX, f64::MIN_POSITIVE, -0.5])),
        obstacles: IdMap(vec![(
            id("q"),
            pose(Orientation::Quaternion(QuaternionSpec {
                w: 1.0,
                x: 0.0,
                y: 0.0,
                z: 0.0,
            })),
        )]),
        alarm: true,
        key_points: vec![[0.0, 1.0, 2.0]],
        safety: SafetyFrame {
            state: SafetyStateName::Decelerating,
            task_scale: 0.5,
            obstacle: Some(id("a\"b")),
            link: Some(Label::from("W-T")),
            clearance: Some(0.01),
            closing_speed: None,
            reason: Some("a \"quoted\"\nreason".into()),
        },
        base: Some(BaseFrame {
            pose: pose(Orientation::default()),
            twist: TwistSpec {
                linear: [1.0, 2.0, 3.0],
                angular: [-1.0, -2.0, -3.0],
            },
        }),
        ..Frame::default()
    }
}

#[test]
fn frame_json_is_serde_jsons_to_the_byte() {
    let mut all = assorted_frames();
    all.push(odd_frame());
    all.push(Frame::default());
    assert!(all.iter().any(|f| f.base.is_some()));
    assert!(all.iter().any(|f| f.d_min.is_none()));
    assert!(all.iter().any(|f| f.safety.reason.is_some()));
    // One Digits across all Frames, as a trace uses it: remembered numbers read the same.
    let mut digits = Digits::default();
    let mut line = Text::default();
    for f in &all {
        let serde = serde_json::to_string(f).unwrap();
        line.clear();
        f.write_json(&mut line, &mut digits, JsonFields::All);
        assert_eq!(
            std::str::from_utf8(line.as_bytes()).unwrap(),
            serde,
            "t = {}",
            f.t
        );
        assert_eq!(f.to_json(), serde);
    }
}

#[test]
fn refill_makes_an_equal_frame_whatever_it_held() {
    let mut all = assorted_frames();
    all.push(odd_frame());
    // Forwards and backwards: maps grow and shrink, optional parts appear and vanish.
    let mut copy = Frame::default();
    for f in all.iter().chain(all.iter().rev()) {
        copy.refill(f);
        assert_eq!(copy.to_json(), f.to_json());
        assert!(copy == *f || f.q.iter().any(|x| x.is_nan()));
    }
}

#[test]
fn a_line_without_arm_points_is_the_full_line_less_those_members_and_reads_back() {
    let mut all = assorted_frames();
    all.push(odd_frame());
    let mut digits = Digits::default();
    let mut line = Text::default();
    assert!(all.iter().all(|f| !f.key_points.is_empty()));
    assert!(all.iter().any(|f| !f.link_points.is_empty()));
    for f in &all {
        let mut lean = f.clone();
        lean.key_points.clear();
        lean.link_points.clear();
        let expected = serde_json::to_string(&lean)
            .unwrap()
            .replace(",\"key_points\":[],\"link_points\":[]", "");
        line.clear();
        f.write_json(&mut line, &mut digits, JsonFields::WithoutArmPoints);
        let text = std::str::from_utf8(line.as_bytes()).unwrap();
        assert_eq!(text, expected, "t = {}", f.t);
        assert!(!text.contains("key_points") && !text.contains("link_points"));
        if f.q.iter().all(|x| x.is_finite()) {
            let back: Frame = serde_json::from_str(text).unwrap();
            assert_eq!(back, lean);
        }
    }
}

#[test]
fn a_selection_is_the_full_line_with_those_members_only() {
    let mut all = assorted_frames();
    all.push(odd_frame());
    let mut digits = Digits::default();
    let mut line = Text::default();
    let selections: [&[&str]; 4] = [
        &[],
        &["q", "qdot", "d_min", "late"],
        &["safety", "ee_error", "obstacles", "joint_limit", "base"],
        Frame::MEMBERS,
    ];
    for names in selections {
        let members = FrameMembers::from_names(names).unwrap();
        for f in &all {
            // serde's line with the members not chosen removed, order kept; `t` always there.
            let full: serde_json::Map<String, Value> =
                serde_json::from_str(&serde_json::to_string(f).unwrap()).unwrap();
            let expected: serde_json::Map<String, Value> = full
                .into_iter()
                .filter(|(k, _)| k == "t" || names.contains(&k.as_str()))
                .collect();
            line.clear();
            f.write_json(&mut line, &mut digits, JsonFields::Selected(members));
            let text = std::str::from_utf8(line.as_bytes()).unwrap();
            let got: serde_json::Map<String, Value> = serde_json::from_str(text).unwrap();
            assert_eq!(got, expected, "{names:?}, t = {}", f.t);
            // In the Frame's order, `t` first.
            assert!(text.starts_with("{\"t\":"));
            let at: Vec<usize> = Frame::MEMBERS
                .iter()
                .filter(|m| **m != "t" && got.contains_key(**m))
                .map(|m| text.find(&format!(",\"{m}\":")).unwrap())
                .collect();
            assert!(at.is_sorted(), "{text}");
        }
    }
    assert_eq!(
        FrameMembers::from_names(Frame::MEMBERS),
        Ok(FrameMembers::ALL)
    );
    assert_eq!(FrameMembers::from_names(&["q", "nope", "x"]), Err(1));
}

/// The traces of `frames` written on the caller's thread.
fn one_thread(frames: &[Frame]) -> (Vec<u8>, Vec<u8>) {
    let mut csv = CsvTrace::new(Vec::new());
    let mut jsonl = JsonlTrace::new(Vec::new(), JsonFields::WithoutArmPoints);
    for f in frames {
        csv.write(f).unwrap();
        jsonl.write(f).unwrap();
    }
    (csv.finish().unwrap(), jsonl.finish().unwrap())
}

#[test]
fn the_worker_thread_writes_what_one_thread_writes() {
    // Several batches and a partial last one.
    let mut s = example("stress-crossing", 12.34);
    s.planner.dt = 0.01;
    let all = frames(&s);
    assert!(all.len() > 1000);
    let (csv, jsonl) = one_thread(&all);
    let mut traces = TraceWriter::new(Vec::new(), Vec::new(), JsonFields::WithoutArmPoints);
    for f in &all {
        traces.push(f).unwrap();
    }
    let (csv_threads, jsonl_threads) = traces.finish().unwrap();
    assert!(csv_threads == csv, "the CSV traces differ");
    assert!(jsonl_threads == jsonl, "the JSON Lines differ");
    // A worker that falls behind (a slow disk): the loop takes over lines, in order.
    let mut traces = TraceWriter::new(Vec::new(), Slow(Vec::new()), JsonFields::WithoutArmPoints);
    let mut most = 0;
    for f in &all {
        traces.push(f).unwrap();
        most = most.max(traces.loop_share());
    }
    assert!(most > 0, "the loop never took a share");
    let (csv_threads, Slow(jsonl_threads)) = traces.finish().unwrap();
    assert!(
        csv_threads == csv,
        "the CSV traces differ when the loop shares"
    );
    assert!(
        jsonl_threads == jsonl,
        "the JSON Lines differ when the loop shares them"
    );
    // No Frames at all: empty traces, no header (as the single-threaded writers).
    let (csv, jsonl) = TraceWriter::new(Vec::new(), Vec::new(), JsonFields::WithoutArmPoints)
        .finish()
        .unwrap();
    assert!(csv.is_empty() && jsonl.is_empty());
}

/// A sink that takes its time (50 µs a write).
struct Slow(Vec<u8>);

impl Write for Slow {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        std::thread::sleep(std::time::Duration::from_micros(50));
        self.0.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

/// A writer that accepts `left` bytes, then fails.
struct Full {
    left: usize,
}

impl Write for Full {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.left == 0 {
            return Err(io::Error::new(io::ErrorKind::StorageFull, "disk full"));
        }
        let n = buf.len().min(self.left);
        self.left -= n;
        Ok(n)
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn an_io_error_stops_the_run_and_names_the_trace() {
    let mut s = example("paper-5-2", 30.0);
    s.planner.dt = 0.01;
    let all = frames(&s);
    for (csv_left, jsonl_left, trace) in [
        (usize::MAX, 100_000, "JSON Lines trace"),
        (50_000, usize::MAX, "CSV trace"),
        (10, usize::MAX, "CSV trace"),
    ] {
        let mut traces = TraceWriter::new(
            Full { left: csv_left },
            Full { left: jsonl_left },
            JsonFields::All,
        );
        let pushed = all.iter().try_for_each(|f| traces.push(f));
        let e = match pushed {
            Err(e) => e,
            Ok(()) => traces.finish().err().expect("the writer is full"),
        };
        assert_eq!(e.kind(), io::ErrorKind::StorageFull);
        assert!(e.to_string().starts_with(trace), "{e}");
    }
    // Dropped without finishing (an early return elsewhere): the workers stop, nothing hangs.
    let mut traces = TraceWriter::new(Vec::new(), Full { left: 0 }, JsonFields::All);
    for f in &all[..600] {
        if traces.push(f).is_err() {
            break;
        }
    }
    drop(traces);
}
