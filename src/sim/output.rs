//! `nullspace simulate FILE --out DIR`: run a scenario to its end, writing `trace.csv`,
//! `trace.jsonl`, `summary.json` and the SVG figures into a directory. With `compare`, the same
//! scenario is also run without avoidance (the paper's "traditional" planning): its traces are
//! `trace_no_avoidance.csv` and `trace_no_avoidance.jsonl`, its summary is nested in
//! `summary.json` as `no_avoidance`, and the figures draw it dashed. Each summary names its
//! traces (`traces`, file names in DIR). `states.svg` draws the arm and the obstacles at typical
//! moments ([`super::states`]); the run without avoidance is drawn at the same ticks. With an
//! MCAP path ([`simulate_to_dir_with`]) the run (not the one without avoidance) is also recorded
//! there as it goes ([`super::recording`]).

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::Serialize;

use super::figures::{Recorder, run_figures};
use super::frame::{JsonFields, Label};
use super::recording::{McapRecorder, RecordingError, SceneDescription};
use super::run::Simulation;
use super::scenario::{Scenario, ValidationError};
use super::states::{StateRecorder, StateTimes, StateTimesError, StatesFigure, scenario_solids};
use super::trace::{Summary, SummaryBuilder, TraceWriter};

/// Errors of [`simulate_to_dir`].
#[derive(Debug, thiserror::Error)]
pub enum SimulateError {
    /// The scenario is invalid.
    #[error("{0}")]
    Invalid(#[from] ValidationError),
    /// The moments asked for `states.svg` are not in the run.
    #[error("--states: {0}")]
    States(StateTimesError),
    /// The MCAP recording could not be written.
    #[error("{path}: {source}")]
    Recording {
        /// The recording's file.
        path: PathBuf,
        /// The cause.
        source: RecordingError,
    },
    /// A file could not be written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: io::Error,
    },
}

/// Options of a run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RunOptions {
    /// Also run without avoidance and draw both.
    pub compare: bool,
    /// Draw a progress bar on stderr.
    pub progress: bool,
    /// Also write each Frame's `key_points` and `link_points` (the arm's FK at `q`) into
    /// `trace.jsonl` ([`JsonFields::All`]): twice the numbers to format.
    pub arm_points: bool,
}

/// Where a run's traces are: file names in the output directory.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct TraceFiles {
    /// The CSV trace (`trace.csv`, `trace_no_avoidance.csv`).
    pub csv: String,
    /// The JSON Lines trace (`trace.jsonl`, `trace_no_avoidance.jsonl`).
    pub jsonl: String,
}

impl TraceFiles {
    /// `trace{suffix}.csv` and `trace{suffix}.jsonl`.
    fn named(suffix: &str) -> Self {
        Self {
            csv: format!("trace{suffix}.csv"),
            jsonl: format!("trace{suffix}.jsonl"),
        }
    }
}

/// The run without avoidance in `summary.json`: its summary and its traces.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineRun {
    /// Its summary.
    #[serde(flatten)]
    pub summary: Summary,
    /// Its traces.
    pub traces: TraceFiles,
}

/// `summary.json`: the run's summary, and the run without avoidance when compared.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SummaryFile {
    /// The run as specified.
    #[serde(flatten)]
    pub run: Summary,
    /// Its traces.
    pub traces: TraceFiles,
    /// The same scenario without avoidance (with `--compare`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_avoidance: Option<BaselineRun>,
}

fn io_err(path: &Path) -> impl FnOnce(io::Error) -> SimulateError + '_ {
    move |source| SimulateError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn recording_err(path: &Path) -> impl FnOnce(RecordingError) -> SimulateError + '_ {
    move |source| SimulateError::Recording {
        path: path.to_path_buf(),
        source,
    }
}

struct Progress {
    enabled: bool,
    last: u64,
}

impl Progress {
    fn update(&mut self, label: &str, done: u64, total: u64) {
        if !self.enabled || total == 0 {
            return;
        }
        let pct = done * 100 / total;
        if pct != self.last || done == total {
            self.last = pct;
            let filled = (pct / 2) as usize;
            eprint!(
                "\r{label} [{}{}] {pct:3}%",
                "#".repeat(filled),
                " ".repeat(50 - filled)
            );
            if done == total {
                eprintln!();
            }
            let _ = io::stderr().flush();
        }
    }
}

/// Runs `sim` to its end, feeding every Frame to `each`; returns the summary builder's result
/// and the recorded series.
pub fn run_to_end(
    sim: &mut Simulation,
    avoidance: bool,
    mut each: impl FnMut(&super::Frame) -> io::Result<()>,
    mut progress: impl FnMut(u64, u64),
) -> io::Result<(Summary, Recorder)> {
    let total = sim.total_steps();
    let mut summary = SummaryBuilder::new(sim.name(), avoidance, sim.dt());
    let mut recorder = Recorder::new(total, 2000);
    let start = Instant::now();
    while !sim.done() {
        let last = sim.steps_taken() + 1 == total;
        let f = sim.step();
        each(f)?;
        summary.observe(f);
        recorder.observe(f, last);
        progress(sim.steps_taken(), total);
    }
    Ok((
        summary.finish(start.elapsed().as_secs_f64(), sim.prediction_fallbacks()),
        recorder,
    ))
}

/// What watches a run's Frames besides its traces.
struct Taps<'a> {
    /// The moments drawn in `states.svg`.
    states: &'a mut StateRecorder,
    /// The MCAP recording and its file, when asked for.
    mcap: Option<(&'a Path, &'a mut McapRecorder<BufWriter<File>>)>,
}

/// Runs `sim` to its end, writing its traces into `dir` as `files` say and feeding every Frame
/// to `taps`.
fn run_with_traces(
    sim: &mut Simulation,
    avoidance: bool,
    dir: &Path,
    files: &TraceFiles,
    options: RunOptions,
    label: &str,
    taps: Taps<'_>,
) -> Result<(Summary, Recorder), SimulateError> {
    let Taps { states, mut mcap } = taps;
    let csv_path = dir.join(&files.csv);
    let jsonl_path = dir.join(&files.jsonl);
    let csv = BufWriter::new(File::create(&csv_path).map_err(io_err(&csv_path))?);
    let jsonl = BufWriter::new(File::create(&jsonl_path).map_err(io_err(&jsonl_path))?);
    let fields = if options.arm_points {
        JsonFields::All
    } else {
        JsonFields::WithoutArmPoints
    };
    let mut traces = TraceWriter::new(csv, jsonl, fields);
    let mut bar = Progress {
        enabled: options.progress,
        last: u64::MAX,
    };
    // The recorder's error, kept whole (run_to_end's callback speaks io::Error).
    let mut recording_error = None;
    let result = run_to_end(
        sim,
        avoidance,
        |f| {
            states.observe(f);
            if let Some((path, rec)) = mcap.as_mut()
                && let Err(source) = rec.write(f)
            {
                let message = source.to_string();
                recording_error = Some(SimulateError::Recording {
                    path: path.to_path_buf(),
                    source,
                });
                return Err(io::Error::other(message));
            }
            traces.push(f)
        },
        |done, total| bar.update(label, done, total),
    );
    if let Some(e) = recording_error {
        return Err(e);
    }
    let result = result.map_err(io_err(dir))?;
    traces.finish().map_err(io_err(dir))?;
    Ok(result)
}

/// Runs `scenario` and writes its traces, summary and figures into `dir` (created if missing),
/// `states.svg` at the typical moments.
pub fn simulate_to_dir(
    scenario: &Scenario,
    dir: &Path,
    options: RunOptions,
) -> Result<SummaryFile, SimulateError> {
    simulate_to_dir_with_states(scenario, dir, options, &StateTimes::Typical)
}

/// [`simulate_to_dir`], `states.svg` at the moments `states` names (refused if after the end).
pub fn simulate_to_dir_with_states(
    scenario: &Scenario,
    dir: &Path,
    options: RunOptions,
    states: &StateTimes,
) -> Result<SummaryFile, SimulateError> {
    simulate_to_dir_with(scenario, dir, options, states, None)
}

/// [`simulate_to_dir_with_states`], also recording the run as MCAP into the file `mcap` (a path
/// of its own, not in `dir`; its parent directory must exist).
pub fn simulate_to_dir_with(
    scenario: &Scenario,
    dir: &Path,
    options: RunOptions,
    states: &StateTimes,
    mcap: Option<&Path>,
) -> Result<SummaryFile, SimulateError> {
    let mut sim = Simulation::new(scenario)?;
    states
        .check(scenario.duration)
        .map_err(SimulateError::States)?;
    std::fs::create_dir_all(dir).map_err(io_err(dir))?;
    let traces = TraceFiles::named("");
    let avoidance = scenario.planner.avoidance;
    let mut kept = StateRecorder::new(states, sim.dt(), sim.total_steps());
    let mut recording = match mcap {
        Some(path) => {
            let file = BufWriter::new(File::create(path).map_err(io_err(path))?);
            let names = |labels: &[Label]| labels.iter().map(|l| l.as_str().to_string()).collect();
            let scene = SceneDescription::new(
                scenario,
                names(sim.key_point_names()),
                names(sim.link_names()),
            );
            let rec = McapRecorder::new(file, scene).map_err(recording_err(path))?;
            Some((path, rec))
        }
        None => None,
    };
    let taps = Taps {
        states: &mut kept,
        mcap: recording.as_mut().map(|(path, rec)| (*path, rec)),
    };
    let (run, recorder) =
        run_with_traces(&mut sim, avoidance, dir, &traces, options, "simulate", taps)?;
    if let Some((path, rec)) = recording {
        let mut file = rec.finish().map_err(recording_err(path))?;
        file.flush().map_err(io_err(path))?;
    }
    let ids = kept.ids.clone();
    let states = kept.finish();

    let mut baseline = None;
    let mut baseline_states = None;
    if options.compare {
        let mut plain = scenario.clone();
        plain.planner.avoidance = false;
        let mut sim = Simulation::new(&plain)?;
        let files = TraceFiles::named("_no_avoidance");
        // The same ticks as the run's panels (the obstacles move the same in both runs).
        let mut at = StateRecorder::at_steps(states.iter().map(|s| s.snapshot.step));
        let (s, r) = run_with_traces(
            &mut sim,
            false,
            dir,
            &files,
            options,
            "no avoidance",
            Taps {
                states: &mut at,
                mcap: None,
            },
        )?;
        baseline = Some((s, r, files));
        baseline_states = Some(at.into_snapshots());
    }

    let solids = scenario_solids(scenario);
    let figure = StatesFigure {
        title: &scenario.name,
        ids: &ids,
        solids: &solids,
        link_radii: scenario.arm.link_radii(),
        states: &states,
        baseline: baseline_states.as_deref(),
        avoidance,
        clearance_range: scenario.planner.clearance_range,
    };
    let path = dir.join("states.svg");
    std::fs::write(&path, figure.to_svg()).map_err(io_err(&path))?;

    for (name, svg) in run_figures(
        &recorder,
        baseline.as_ref().map(|b| &b.1),
        scenario.planner.lambda,
        &scenario.name,
        &scenario.arm.link_radii(),
    ) {
        let path = dir.join(name);
        std::fs::write(&path, svg).map_err(io_err(&path))?;
    }
    let file = SummaryFile {
        run,
        traces,
        no_avoidance: baseline.map(|(summary, _, traces)| BaselineRun { summary, traces }),
    };
    let path = dir.join("summary.json");
    let mut text = serde_json::to_string_pretty(&file).map_err(|e| SimulateError::Io {
        path: path.clone(),
        source: e.into(),
    })?;
    text.push('\n');
    std::fs::write(&path, text).map_err(io_err(&path))?;
    Ok(file)
}
