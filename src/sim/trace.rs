//! Traces of a run: `trace.csv` (one column per scalar), `trace.jsonl` (one Frame per line) and
//! the `summary.json` accumulated from the Frames.
//!
//! CSV columns: `t, q1…qn, qd1…qdn, d_hat_<id>…, d_min, k, clearance_<id>…, ee_err_pos, ee_err_rot,
//! alarm`, then [`CSV_TAIL`]: `safety_state` (its name), `task_scale`, `sigma_min`, `damping`,
//! `rate_scale`, the end-effector pose `ee_x, ee_y, ee_z` (m, base frame) and
//! `ee_qw, ee_qx, ee_qy, ee_qz` (unit quaternion, sign chosen so that `ee_qw ≥ 0`), and the tracking
//! record `tracking_max_error, tracking_time_off_task, tracking_time_to_recover,
//! tracking_off_task_since`; with an arm with position limits (its first Frame has `joint_limit`),
//! then [`CSV_LIMITS`]. The obstacle columns are those of the first Frame, in scenario order
//! (an obstacle absent from a later Frame leaves its cells empty). An empty cell also stands for
//! a null (d_min, the tracking record's times).
//!
//! The quaternion is the JSON's `ee.orientation.quaternion`, negated when its w is negative:
//! q and −q are the same rotation, and a fixed sign keeps the columns continuous for plotting.

use std::fmt;
use std::io::{self, Write};
use std::sync::{Arc, mpsc};
use std::thread::JoinHandle;

use serde::Serialize;

use super::frame::{EeError, Frame, IdMap, JsonFields, Label, ObstacleId, Refill, TrackingRecord};
use super::scenario::{Orientation, QuaternionSpec};
use super::text::{Digits, Text};

/// The CSV header line for an arm of `joints` joints and these obstacle columns.
fn csv_header(joints: usize, ids: &[ObstacleId], limits: bool) -> String {
    let mut h = String::from("t");
    for i in 1..=joints {
        h += &format!(",q{i}");
    }
    for i in 1..=joints {
        h += &format!(",qd{i}");
    }
    for id in ids {
        h += &format!(",d_hat_{id}");
    }
    h += ",d_min,k";
    for id in ids {
        h += &format!(",clearance_{id}");
    }
    h += ",ee_err_pos,ee_err_rot,alarm";
    for c in CSV_TAIL {
        h.push(',');
        h += c;
    }
    if limits {
        for c in CSV_LIMITS {
            h.push(',');
            h += c;
        }
    }
    h.push('\n');
    h
}

/// The columns after `alarm`, in order.
pub const CSV_TAIL: [&str; 16] = [
    "safety_state",
    "task_scale",
    "sigma_min",
    "damping",
    "rate_scale",
    "ee_x",
    "ee_y",
    "ee_z",
    "ee_qw",
    "ee_qx",
    "ee_qy",
    "ee_qz",
    "tracking_max_error",
    "tracking_time_off_task",
    "tracking_time_to_recover",
    "tracking_off_task_since",
];

/// The columns after [`CSV_TAIL`] of a trace whose first Frame has `joint_limit` (an arm with
/// position limits): its joint (0-based), margin (rad) and held joint (empty: none).
pub const CSV_LIMITS: [&str; 3] = [
    "joint_limit_joint",
    "joint_limit_margin",
    "joint_limit_held",
];

/// Appends the CSV row of a Frame (with the [`CSV_LIMITS`] columns if `limits`).
fn push_csv_row(row: &mut Text, f: &Frame, ids: &[ObstacleId], limits: bool, digits: &mut Digits) {
    let mut row = Row { text: row, digits };
    row.digits.push(row.text, f.t);
    for x in f.q.iter().chain(&f.qdot) {
        row.cell(Some(*x));
    }
    row.cells(ids, &f.d_hat);
    row.cell(f.d_min);
    row.cell(Some(f.k));
    row.cells(ids, &f.clearance);
    row.cell(Some(f.ee_error.position));
    row.cell(Some(f.ee_error.rotation));
    row.text.raw(if f.alarm { b",1," } else { b",0," });
    row.text.raw(f.safety.state.as_str().as_bytes());
    row.cell(Some(f.safety.task_scale));
    row.cell(Some(f.sigma_min));
    row.cell(Some(f.damping));
    row.cell(Some(f.rate_scale));
    for x in f.ee.position {
        row.cell(Some(x));
    }
    // The Frame's quaternion (its digits are the JSON line's); converted only if a pose ever
    // carried Euler angles, which Frames do not.
    let (w, x, y, z) = match f.ee.orientation {
        Orientation::Quaternion(QuaternionSpec { w, x, y, z }) => (w, x, y, z),
        ref other => {
            let q = other.to_quaternion().coords;
            (q.w, q.x, q.y, q.z)
        }
    };
    for c in [w, x, y, z] {
        // `0 − c`, not `−c`: a zero component stays `0`, never `-0.0`.
        row.cell(Some(if w < 0.0 { 0.0 - c } else { c }));
    }
    let t = &f.tracking;
    row.cell(Some(t.max_error));
    row.cell(Some(t.time_off_task));
    row.cell(t.time_to_recover);
    row.cell(t.off_task_since);
    if limits {
        let l = f.joint_limit.as_ref();
        row.index(l.map(|l| l.joint));
        row.cell(l.map(|l| l.margin));
        row.index(l.and_then(|l| l.held));
    }
    row.text.byte(b'\n');
}

/// The obstacle columns of a trace: those of its first Frame.
fn columns(f: &Frame) -> Vec<ObstacleId> {
    f.d_hat.iter().map(|(k, _)| k.clone()).collect()
}

/// Writes Frames as CSV rows ([`push_csv_row`]), each assembled in a reused buffer and written
/// at once.
pub struct CsvTrace<W: Write> {
    out: W,
    /// The obstacle columns, and whether the limit columns are written (from the first Frame).
    columns: Option<(Vec<ObstacleId>, bool)>,
    row: Text,
    digits: Digits,
}

impl<W: Write + fmt::Debug> fmt::Debug for CsvTrace<W> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CsvTrace")
            .field("out", &self.out)
            .field("columns", &self.columns)
            .finish_non_exhaustive()
    }
}

impl<W: Write> CsvTrace<W> {
    /// A CSV trace into `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self {
            out,
            columns: None,
            row: Text::default(),
            digits: Digits::default(),
        }
    }

    /// Writes one Frame (and the header before the first).
    pub fn write(&mut self, f: &Frame) -> io::Result<()> {
        let (ids, limits) = match &self.columns {
            Some(c) => c,
            None => {
                let (ids, limits) = (columns(f), f.joint_limit.is_some());
                self.out
                    .write_all(csv_header(f.q.len(), &ids, limits).as_bytes())?;
                self.columns.insert((ids, limits))
            }
        };
        self.row.clear();
        push_csv_row(&mut self.row, f, ids, *limits, &mut self.digits);
        self.out.write_all(self.row.as_bytes())
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// One CSV row being assembled.
struct Row<'a> {
    text: &'a mut Text,
    digits: &'a mut Digits,
}

impl Row<'_> {
    /// `,i` (`,` alone for `None`).
    fn index(&mut self, i: Option<usize>) {
        self.text.byte(b',');
        if let Some(i) = i {
            self.text.raw(itoa::Buffer::new().format(i).as_bytes());
        }
    }

    /// `,x` (`,` alone for `None`: an empty cell).
    fn cell(&mut self, x: Option<f64>) {
        self.text.byte(b',');
        if let Some(x) = x {
            self.digits.push(self.text, x);
        }
    }

    /// The cells of an obstacle map in the header's order.
    fn cells(&mut self, ids: &[ObstacleId], map: &IdMap<f64>) {
        for (i, id) in ids.iter().enumerate() {
            // Fast path: the same order as the header.
            let v = match map.0.get(i) {
                Some((k, v)) if k == id => Some(*v),
                _ => map.get(id.as_str()).copied(),
            };
            self.cell(v);
        }
    }
}

/// Writes Frames as JSON Lines ([`Frame::write_json`]), each line assembled in a reused buffer
/// and written at once.
#[derive(Debug)]
pub struct JsonlTrace<W: Write> {
    out: W,
    fields: JsonFields,
    line: Text,
    digits: Digits,
}

impl<W: Write> JsonlTrace<W> {
    /// A JSON Lines trace of these fields into `out` (wrap files in a `BufWriter`).
    pub fn new(out: W, fields: JsonFields) -> Self {
        Self {
            out,
            fields,
            line: Text::default(),
            digits: Digits::default(),
        }
    }

    /// Writes one Frame as one line.
    pub fn write(&mut self, f: &Frame) -> io::Result<()> {
        self.line.clear();
        f.write_json(&mut self.line, &mut self.digits, self.fields);
        self.line.byte(b'\n');
        self.out.write_all(self.line.as_bytes())
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

/// Frames per hand-over to the JSON Lines worker. Waking a thread costs tens of microseconds in
/// a VM, so a batch carries ~0.5 ms of planning; its ~800 kB stay in L2.
const BATCH: usize = 256;

/// Batches in circulation: one filling, one being written, one queued.
const BATCHES: usize = 3;

/// How far the loop's share of the JSON lines moves per batch (Frames of [`BATCH`]).
const SHARE_STEP: usize = 8;

/// A batch on its way to the worker: the JSON lines and CSV rows of its first `head_len` Frames,
/// written by the loop's thread, then the Frames `head_len..len` for the worker to write.
struct Work {
    head_jsonl: Text,
    head_csv: Text,
    head_len: usize,
    frames: Vec<Frame>,
    len: usize,
}

impl Work {
    fn empty() -> Self {
        Self {
            head_jsonl: Text::default(),
            head_csv: Text::default(),
            head_len: 0,
            frames: Vec::with_capacity(BATCH),
            len: 0,
        }
    }
}

/// One thread's writing: a Frame's JSON line, then its CSV row with the same [`Digits`] (the
/// row's numbers are the line's, so they are copied, not formatted again).
struct Formatter {
    digits: Digits,
    columns: Arc<[ObstacleId]>,
    /// The [`CSV_LIMITS`] columns are written.
    limits: bool,
    fields: JsonFields,
}

impl Formatter {
    fn new(columns: Arc<[ObstacleId]>, limits: bool, fields: JsonFields) -> Self {
        Self {
            digits: Digits::default(),
            columns,
            limits,
            fields,
        }
    }

    fn write(&mut self, f: &Frame, jsonl: &mut Text, csv: &mut Text) {
        f.write_json(jsonl, &mut self.digits, self.fields);
        jsonl.byte(b'\n');
        push_csv_row(csv, f, &self.columns, self.limits, &mut self.digits);
    }
}

/// Both traces, written by a worker thread and — for a share of each batch — by the loop's
/// thread. Formatting a Frame's numbers (~60 in the default JSON line, ~140 with the arm
/// points) costs more than planning it, so two cores share the work: the loop writes the JSON
/// lines and CSV rows of the first Frames of each batch of [`BATCH`] and hands copies of the
/// others (refilled in place, [`Refill`]: no allocation once warmed up) to the worker, which
/// writes theirs, then the batch to the files, and sends it back for reuse. The loop's share adapts:
/// it grows while the loop finds no batch given back (it would wait for the worker) and shrinks
/// while it does, so neither core idles whatever the machine.
/// The first I/O error is returned by the next [`push`](Self::push) or by
/// [`finish`](Self::finish). Dropped without `finish` (an early return), the worker writes what
/// it was given and stops.
pub struct TraceWriter<C: Write + Send + 'static, J: Write + Send + 'static> {
    /// The batch being filled.
    work: Work,
    /// Frames whose lines the loop writes itself, per batch.
    share: usize,
    /// The loop's formatter, made at the first Frame (the CSV columns are its obstacles).
    formatter: Option<Formatter>,
    /// Until the first Frame: the sinks, and the worker's end of the queues.
    pending: Option<Pending<C, J>>,
    unborn: usize,
    to_worker: Option<mpsc::SyncSender<Work>>,
    recycled: mpsc::Receiver<Work>,
    worker: Option<JoinHandle<io::Result<(C, J)>>>,
}

/// What the worker starts with, kept until the first Frame tells the CSV columns.
struct Pending<C, J> {
    csv: C,
    jsonl: J,
    /// What the JSON lines carry.
    fields: JsonFields,
    batches: mpsc::Receiver<Work>,
    give_back: mpsc::Sender<Work>,
}

impl<C: Write + Send + 'static, J: Write + Send + 'static> fmt::Debug for TraceWriter<C, J> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TraceWriter")
            .field("filled", &self.work.len)
            .field("share", &self.share)
            .finish_non_exhaustive()
    }
}

impl<C: Write + Send + 'static, J: Write + Send + 'static> TraceWriter<C, J> {
    /// A CSV trace into `csv` and a JSON Lines trace of these fields into `jsonl` (wrap files
    /// in `BufWriter`s); the worker starts with the first Frame.
    pub fn new(csv: C, jsonl: J, fields: JsonFields) -> Self {
        let (to_worker, batches) = mpsc::sync_channel::<Work>(BATCHES - 2);
        let (give_back, recycled) = mpsc::channel();
        Self {
            work: Work::empty(),
            share: 0,
            formatter: None,
            pending: Some(Pending {
                csv,
                jsonl,
                fields,
                batches,
                give_back,
            }),
            unborn: BATCHES - 1,
            to_worker: Some(to_worker),
            recycled,
            worker: None,
        }
    }

    /// Starts the worker for these CSV columns; the header goes first.
    fn start(&mut self, joints: usize, columns: Arc<[ObstacleId]>, limits: bool) -> io::Result<()> {
        let Some(Pending {
            mut csv,
            mut jsonl,
            fields,
            batches,
            give_back,
        }) = self.pending.take()
        else {
            return Ok(());
        };
        self.work
            .head_csv
            .raw(csv_header(joints, &columns, limits).as_bytes());
        let mut formatter = Formatter::new(columns.clone(), limits, fields);
        self.formatter = Some(Formatter::new(columns, limits, fields));
        let worker = std::thread::Builder::new()
            .name("trace writer".into())
            .spawn(move || {
                let (mut lines, mut rows) = (Text::default(), Text::default());
                for work in batches {
                    lines.clear();
                    rows.clear();
                    for f in &work.frames[work.head_len..work.len] {
                        formatter.write(f, &mut lines, &mut rows);
                    }
                    let jsonl_written = jsonl
                        .write_all(work.head_jsonl.as_bytes())
                        .and_then(|()| jsonl.write_all(lines.as_bytes()));
                    jsonl_written.map_err(|e| which("JSON Lines", e))?;
                    let csv_written = csv
                        .write_all(work.head_csv.as_bytes())
                        .and_then(|()| csv.write_all(rows.as_bytes()));
                    csv_written.map_err(|e| which("CSV", e))?;
                    // The loop may have stopped waiting for batches: nothing to do then.
                    let _ = give_back.send(work);
                }
                csv.flush().map_err(|e| which("CSV", e))?;
                jsonl.flush().map_err(|e| which("JSON Lines", e))?;
                Ok((csv, jsonl))
            })?;
        self.worker = Some(worker);
        Ok(())
    }

    /// Frames per batch whose lines the loop's thread writes itself, as adapted so far.
    pub fn loop_share(&self) -> usize {
        self.share
    }

    /// Queues one Frame.
    pub fn push(&mut self, f: &Frame) -> io::Result<()> {
        if self.pending.is_some() {
            self.start(f.q.len(), columns(f).into(), f.joint_limit.is_some())?;
        }
        let w = &mut self.work;
        match self.formatter.as_mut() {
            Some(formatter) if w.len < self.share => {
                // The loop's share: written now (its slot in `frames` stays unused).
                formatter.write(f, &mut w.head_jsonl, &mut w.head_csv);
                w.head_len += 1;
            }
            _ => match w.frames.get_mut(w.len) {
                Some(slot) => slot.refill(f),
                None => {
                    // Slots below `head_len` are placeholders until a later batch fills them.
                    while w.frames.len() < w.len {
                        w.frames.push(Frame::default());
                    }
                    w.frames.push(f.clone());
                }
            },
        }
        w.len += 1;
        if w.len == BATCH {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Writes what is queued, stops the worker and returns the flushed writers.
    pub fn finish(mut self) -> io::Result<(C, J)> {
        if let Some(mut p) = self.pending.take() {
            // No Frame at all: empty traces, no header.
            p.csv.flush().map_err(|e| which("CSV", e))?;
            p.jsonl.flush().map_err(|e| which("JSON Lines", e))?;
            return Ok((p.csv, p.jsonl));
        }
        if self.work.len > 0 {
            self.hand_over()?;
        }
        self.join()
    }

    /// Hands the filled batch to the worker and takes an empty one, adapting the loop's share:
    /// a batch already given back means the worker keeps up; none means the loop would wait.
    fn hand_over(&mut self) -> io::Result<()> {
        let next = match self.recycled.try_recv() {
            Ok(w) => {
                self.share = self.share.saturating_sub(SHARE_STEP);
                w
            }
            Err(_) if self.unborn > 0 => {
                self.unborn -= 1;
                Work::empty()
            }
            Err(_) => {
                self.share = (self.share + SHARE_STEP).min(BATCH);
                match self.recycled.recv() {
                    Ok(w) => w,
                    Err(_) => return self.join().map(drop),
                }
            }
        };
        let full = std::mem::replace(&mut self.work, next);
        self.work.head_jsonl.clear();
        self.work.head_csv.clear();
        self.work.head_len = 0;
        self.work.len = 0;
        let sent = self
            .to_worker
            .as_ref()
            .is_some_and(|tx| tx.send(full).is_ok());
        if sent { Ok(()) } else { self.join().map(drop) }
    }

    /// Closes the queue and returns the worker's result (its error when it stopped early).
    fn join(&mut self) -> io::Result<(C, J)> {
        self.to_worker = None;
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(io::Error::other("the trace writer thread panicked")),
            None => Err(io::Error::other("the trace writer has stopped")),
        }
    }
}

/// An I/O error that says which trace it hit.
fn which(trace: &str, e: io::Error) -> io::Error {
    io::Error::new(e.kind(), format!("{trace} trace: {e}"))
}

/// Extremes of one obstacle over a run.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct ObstacleSummary {
    /// Least d̂.
    pub min_d_hat: f64,
    /// When, s.
    pub min_d_hat_t: f64,
    /// The key point closest (in the pseudo-distance sense) then.
    pub min_d_hat_point: Label,
    /// Least clearance, m.
    pub min_clearance: f64,
    /// When, s.
    pub min_clearance_t: f64,
    /// The link segment of the least clearance.
    pub min_clearance_link: Label,
    /// The key point closest (pseudo-distance) at the time of the least clearance.
    pub min_clearance_point: Label,
}

/// The first tick with clearance ≤ 0.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Contact {
    /// Time, s.
    pub t: f64,
    /// Obstacle id.
    pub obstacle: ObstacleId,
    /// Link segment.
    pub link: Label,
    /// The clearance then, m (≤ 0: penetration depth bound).
    pub clearance: f64,
}

/// What `summary.json` holds.
#[derive(Debug, Clone, PartialEq, Serialize, schemars::JsonSchema)]
pub struct Summary {
    /// Scenario name.
    pub name: String,
    /// Whether the null-space avoidance was on.
    pub avoidance: bool,
    /// Ticks simulated.
    pub steps: u64,
    /// Δt, s.
    pub dt: f64,
    /// Simulated time, s.
    pub simulated_time: f64,
    /// Wall-clock time of the loop (and the writing), s.
    pub wall_time_s: f64,
    /// Ticks per wall-clock second.
    pub steps_per_s: f64,
    /// Per obstacle.
    pub obstacles: IdMap<ObstacleSummary>,
    /// Least d̂_min over the run (null without obstacles).
    pub min_d_min: Option<f64>,
    /// First tick with clearance ≤ 0, if any.
    pub first_contact: Option<Contact>,
    /// First time the alarm was raised, s.
    pub first_alarm_t: Option<f64>,
    /// Ticks with the alarm raised.
    pub alarm_steps: u64,
    /// Ticks with k > 0 (avoidance engaged).
    pub engaged_steps: u64,
    /// Tracking error of the last tick.
    pub final_ee_error: EeError,
    /// Largest position tracking error, m.
    pub max_ee_error_position: f64,
    /// The tracking record at the end: time off task (error > 1 cm), the longest time to recover
    /// (back within 1 mm), an excursion still under way.
    pub tracking: TrackingRecord,
    /// Why the alarm was first raised.
    pub first_alarm_reason: Option<String>,
    /// Ticks where the paper's Euler prediction fell back to the exact rule.
    pub prediction_fallbacks: u64,
}

/// Accumulates a [`Summary`] from Frames.
#[derive(Debug, Clone)]
pub struct SummaryBuilder {
    summary: Summary,
}

impl SummaryBuilder {
    /// An empty summary of the named run.
    pub fn new(name: &str, avoidance: bool, dt: f64) -> Self {
        Self {
            summary: Summary {
                name: name.to_string(),
                avoidance,
                steps: 0,
                dt,
                simulated_time: 0.0,
                wall_time_s: 0.0,
                steps_per_s: 0.0,
                obstacles: IdMap::default(),
                min_d_min: None,
                first_contact: None,
                first_alarm_t: None,
                alarm_steps: 0,
                engaged_steps: 0,
                final_ee_error: EeError::default(),
                max_ee_error_position: 0.0,
                tracking: TrackingRecord::default(),
                first_alarm_reason: None,
                prediction_fallbacks: 0,
            },
        }
    }

    /// Takes one Frame into account.
    pub fn observe(&mut self, f: &Frame) {
        let s = &mut self.summary;
        s.steps += 1;
        s.simulated_time = f.t + s.dt;
        if let Some(d) = f.d_min {
            s.min_d_min = Some(s.min_d_min.map_or(d, |m| m.min(d)));
        }
        if f.alarm {
            s.alarm_steps += 1;
            if s.first_alarm_t.is_none() {
                s.first_alarm_t = Some(f.t);
                s.first_alarm_reason.clone_from(&f.alarm_reason);
            }
        }
        s.tracking = f.tracking;
        if f.k > 0.0 {
            s.engaged_steps += 1;
        }
        s.final_ee_error = f.ee_error;
        s.max_ee_error_position = s.max_ee_error_position.max(f.ee_error.position);
        for (i, (id, &d)) in f.d_hat.iter().enumerate() {
            let c = f.clearance.get(id.as_str()).copied().unwrap_or(f64::MAX);
            let point = f
                .d_hat_point
                .0
                .get(i)
                .map(|x| x.1.clone())
                .unwrap_or_else(|| Label::from("?"));
            let link = f
                .clearance_link
                .get(id.as_str())
                .cloned()
                .unwrap_or_else(|| Label::from("?"));
            if c <= 0.0 && s.first_contact.is_none() {
                s.first_contact = Some(Contact {
                    t: f.t,
                    obstacle: id.clone(),
                    link: link.clone(),
                    clearance: c,
                });
            }
            let entry = match s.obstacles.0.iter_mut().position(|(k, _)| k == id) {
                Some(j) => &mut s.obstacles.0[j].1,
                None => {
                    s.obstacles.0.push((
                        id.clone(),
                        ObstacleSummary {
                            min_d_hat: d,
                            min_d_hat_t: f.t,
                            min_d_hat_point: point.clone(),
                            min_clearance: c,
                            min_clearance_t: f.t,
                            min_clearance_link: link.clone(),
                            min_clearance_point: point.clone(),
                        },
                    ));
                    continue;
                }
            };
            if d < entry.min_d_hat {
                entry.min_d_hat = d;
                entry.min_d_hat_t = f.t;
                entry.min_d_hat_point = point.clone();
            }
            if c < entry.min_clearance {
                entry.min_clearance = c;
                entry.min_clearance_t = f.t;
                entry.min_clearance_link = link;
                entry.min_clearance_point = point;
            }
        }
    }

    /// The summary, with the wall time and the prediction fallbacks filled in.
    pub fn finish(mut self, wall_time_s: f64, prediction_fallbacks: u64) -> Summary {
        self.summary.wall_time_s = wall_time_s;
        self.summary.steps_per_s = if wall_time_s > 0.0 {
            self.summary.steps as f64 / wall_time_s
        } else {
            0.0
        };
        self.summary.prediction_fallbacks = prediction_fallbacks;
        self.summary
    }
}
