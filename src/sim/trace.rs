//! Traces of a run: `trace.csv` (one column per scalar), `trace.jsonl` (one Frame per line) and
//! the `summary.json` accumulated from the Frames.
//!
//! CSV columns: `t, q1…q7, qd1…qd7, d_hat_<id>…, d_min, k, clearance_<id>…, ee_err_pos, ee_err_rot,
//! alarm` — the obstacle columns are those of the first Frame, in scenario order (an obstacle
//! absent from a later Frame leaves its cells empty). An empty cell also stands for a null d_min.

use std::fmt;
use std::io::{self, Write};
use std::sync::mpsc;
use std::thread::JoinHandle;

use serde::Serialize;

use super::frame::{EeError, Frame, IdMap, Label, ObstacleId};
use super::text::{Digits, Text};

/// The CSV header line for these obstacle columns.
fn csv_header(ids: &[ObstacleId]) -> String {
    let mut h = String::from("t");
    for i in 1..=7 {
        h += &format!(",q{i}");
    }
    for i in 1..=7 {
        h += &format!(",qd{i}");
    }
    for id in ids {
        h += &format!(",d_hat_{id}");
    }
    h += ",d_min,k";
    for id in ids {
        h += &format!(",clearance_{id}");
    }
    h += ",ee_err_pos,ee_err_rot,alarm\n";
    h
}

/// Appends the CSV row of a Frame.
fn push_csv_row(row: &mut Text, f: &Frame, ids: &[ObstacleId], digits: &mut Digits) {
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
    row.text.raw(if f.alarm { b",1\n" } else { b",0\n" });
}

/// The obstacle columns of a trace: those of its first Frame.
fn columns(f: &Frame) -> Vec<ObstacleId> {
    f.d_hat.iter().map(|(k, _)| k.clone()).collect()
}

/// Writes Frames as CSV rows ([`push_csv_row`]), each assembled in a reused buffer and written
/// at once.
pub struct CsvTrace<W: Write> {
    out: W,
    columns: Option<Vec<ObstacleId>>,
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
        let ids = match &self.columns {
            Some(ids) => ids,
            None => {
                let ids = columns(f);
                self.out.write_all(csv_header(&ids).as_bytes())?;
                self.columns.insert(ids)
            }
        };
        self.row.clear();
        push_csv_row(&mut self.row, f, ids, &mut self.digits);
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
    line: Text,
    digits: Digits,
}

impl<W: Write> JsonlTrace<W> {
    /// A JSON Lines trace into `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self {
            out,
            line: Text::default(),
            digits: Digits::default(),
        }
    }

    /// Writes one Frame as one line.
    pub fn write(&mut self, f: &Frame) -> io::Result<()> {
        self.line.clear();
        f.write_json(&mut self.line, &mut self.digits);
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

/// A batch on its way to the worker: the JSON lines of its first `head_len` Frames, formatted
/// by the loop's thread, then the Frames `head_len..len` for the worker to format.
struct Work {
    head: Text,
    head_len: usize,
    frames: Vec<Frame>,
    len: usize,
}

/// Both traces, the JSON Lines one mostly on a thread of its own. Formatting a Frame's ~150
/// numbers costs more than planning it, so the work is shared by two cores: the loop's thread
/// writes the CSV row (24 numbers) and the JSON lines of the first Frames of each batch, and
/// hands copies of the others ([`Frame::copy_from`]: no allocation once warmed up) to the
/// worker, which formats them, writes the batch and sends it back for reuse. The loop's share
/// adapts: it grows while the loop finds no batch given back (it would wait for the worker)
/// and shrinks while it does, so neither core idles whatever the machine. The worker's first
/// I/O error is returned by the next [`push`](Self::push) or by [`finish`](Self::finish).
/// Dropped without `finish` (an early return), the worker writes what it was given and stops.
pub struct TraceWriter<C: Write, J: Write + Send + 'static> {
    csv: CsvTrace<C>,
    /// The batch being filled.
    work: Work,
    /// Frames whose lines the loop formats itself, per batch.
    share: usize,
    digits: Digits,
    unborn: usize,
    to_worker: Option<mpsc::SyncSender<Work>>,
    recycled: mpsc::Receiver<Work>,
    worker: Option<JoinHandle<io::Result<J>>>,
}

impl<C: Write, J: Write + Send + 'static> fmt::Debug for TraceWriter<C, J> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TraceWriter")
            .field("filled", &self.work.len)
            .field("share", &self.share)
            .finish_non_exhaustive()
    }
}

impl Work {
    fn empty() -> Self {
        Self {
            head: Text::default(),
            head_len: 0,
            frames: Vec::with_capacity(BATCH),
            len: 0,
        }
    }
}

impl<C: Write, J: Write + Send + 'static> TraceWriter<C, J> {
    /// A CSV trace into `csv` and a JSON Lines trace into `jsonl`, whose worker starts now
    /// (wrap files in `BufWriter`s).
    pub fn spawn(csv: C, jsonl: J) -> io::Result<Self> {
        let (to_worker, batches) = mpsc::sync_channel::<Work>(BATCHES - 2);
        let (give_back, recycled) = mpsc::channel();
        let worker = std::thread::Builder::new()
            .name("trace.jsonl".into())
            .spawn(move || {
                let mut jsonl = JsonlTrace::new(jsonl);
                for work in batches {
                    jsonl
                        .out
                        .write_all(work.head.as_bytes())
                        .and_then(|()| {
                            let tail = &work.frames[work.head_len..work.len];
                            tail.iter().try_for_each(|f| jsonl.write(f))
                        })
                        .map_err(|e| which("JSON Lines", e))?;
                    // The loop may have stopped waiting for batches: nothing to do then.
                    let _ = give_back.send(work);
                }
                jsonl.finish().map_err(|e| which("JSON Lines", e))
            })?;
        Ok(Self {
            csv: CsvTrace::new(csv),
            work: Work::empty(),
            share: 0,
            digits: Digits::default(),
            unborn: BATCHES - 1,
            to_worker: Some(to_worker),
            recycled,
            worker: Some(worker),
        })
    }

    /// Writes one Frame's CSV row and queues it for the JSON Lines trace.
    pub fn push(&mut self, f: &Frame) -> io::Result<()> {
        self.csv.write(f).map_err(|e| which("CSV", e))?;
        let w = &mut self.work;
        if w.len < self.share {
            // The loop's share: the line now (its slot in `frames` stays unused).
            f.write_json(&mut w.head, &mut self.digits);
            w.head.byte(b'\n');
            w.head_len += 1;
        } else {
            match w.frames.get_mut(w.len) {
                Some(slot) => slot.copy_from(f),
                None => {
                    // Slots below `head_len` are placeholders until a later batch fills them.
                    while w.frames.len() < w.len {
                        w.frames.push(Frame::default());
                    }
                    w.frames.push(f.clone());
                }
            }
        }
        w.len += 1;
        if w.len == BATCH {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Frames per batch whose JSON lines the loop's thread formats itself, as adapted so far.
    pub fn loop_share(&self) -> usize {
        self.share
    }

    /// Writes what is queued, stops the worker and returns the flushed writers.
    pub fn finish(mut self) -> io::Result<(C, J)> {
        if self.work.len > 0 {
            self.hand_over()?;
        }
        let jsonl = self.join()?;
        Ok((self.csv.finish().map_err(|e| which("CSV", e))?, jsonl))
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
        self.work.head.clear();
        self.work.head_len = 0;
        self.work.len = 0;
        let sent = self
            .to_worker
            .as_ref()
            .is_some_and(|tx| tx.send(full).is_ok());
        if sent { Ok(()) } else { self.join().map(drop) }
    }

    /// Closes the queue and returns the worker's result (its error when it stopped early).
    fn join(&mut self) -> io::Result<J> {
        self.to_worker = None;
        match self.worker.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(io::Error::other("the JSON Lines trace worker panicked")),
            None => Err(io::Error::other("the JSON Lines trace worker has stopped")),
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
            s.first_alarm_t.get_or_insert(f.t);
        }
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
