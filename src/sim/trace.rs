//! Traces of a run: `trace.csv` (one column per scalar), `trace.jsonl` (one Frame per line) and
//! the `summary.json` accumulated from the Frames.
//!
//! CSV columns: `t, q1…q7, qd1…qd7, d_hat_<id>…, d_min, k, clearance_<id>…, ee_err_pos, ee_err_rot,
//! alarm` — the obstacle columns are those of the first Frame, in scenario order (an obstacle
//! absent from a later Frame leaves its cells empty). An empty cell also stands for a null d_min.

use std::fmt;
use std::io::{self, Write};
use std::sync::{Arc, Condvar, Mutex, MutexGuard, mpsc};
use std::thread::JoinHandle;

use serde::Serialize;

use super::frame::{EeError, Frame, IdMap, Label, ObstacleId};
use super::text::{Digits, Text};

/// The CSV header line for these obstacle columns.
pub fn csv_header(ids: &[ObstacleId]) -> String {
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

/// Appends the CSV row of a Frame (numbers by `digits`: after the Frame's JSON line they are
/// copied, not formatted again).
pub fn push_csv_row(row: &mut Text, f: &Frame, ids: &[ObstacleId], digits: &mut Digits) {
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

/// Frames per hand-over to a trace worker. Waking a thread costs tens of microseconds in a VM,
/// so a batch carries ~0.5 ms of planning; its ~800 kB stay in L2. Measured on the 32,000-tick
/// bench: 32 Frames 162 ms, 256 129 ms, 2048 122 ms (and 4× the memory).
const BATCH: usize = 256;

/// Trace workers: formatting a Frame costs more than planning it (~150 shortest round-trip
/// numbers), so two threads format alternate batches while the loop plans.
const WORKERS: usize = 2;

/// Batches in circulation: one filling, one per worker, one queued.
const BATCHES: usize = WORKERS + 2;

/// A batch of Frames on its way to a worker: its place in the trace, the Frames (the first
/// `len` are filled) and the CSV columns.
struct Batch {
    index: u64,
    frames: Vec<Frame>,
    len: usize,
    columns: Arc<[ObstacleId]>,
}

/// The two trace files, written batch after batch in order.
struct Sinks<C, J> {
    csv: C,
    jsonl: J,
    /// The batch whose turn it is.
    next: u64,
    /// The first error; every worker stops on it.
    failed: Option<io::Error>,
}

/// The sinks (taken out by `finish`) and the turn the workers wait on.
type Shared<C, J> = (Mutex<Option<Sinks<C, J>>>, Condvar);

/// Both traces written by worker threads. The loop hands over copies of its Frames
/// ([`Frame::copy_from`]: no allocation once warmed up) in batches; a worker formats a
/// batch's JSON lines and CSV rows into its own buffers (the rows copy the numbers of the
/// lines, [`Digits`]), sends the Frames back for reuse, waits for the batch's turn and writes
/// both buffers. On two cores the loop goes on planning while earlier ticks are formatted. The
/// first I/O error is returned by the next [`push`](Self::push) or by [`finish`](Self::finish).
pub struct TraceWriter<C: Write + Send + 'static, J: Write + Send + 'static> {
    frames: Vec<Frame>,
    filled: usize,
    index: u64,
    unborn: usize,
    columns: Option<Arc<[ObstacleId]>>,
    to_workers: Option<mpsc::SyncSender<Batch>>,
    recycled: mpsc::Receiver<Vec<Frame>>,
    sinks: Arc<Shared<C, J>>,
    workers: Vec<JoinHandle<()>>,
}

impl<C: Write + Send + 'static, J: Write + Send + 'static> fmt::Debug for TraceWriter<C, J> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("TraceWriter")
            .field("filled", &self.filled)
            .field("index", &self.index)
            .finish_non_exhaustive()
    }
}

impl<C: Write + Send + 'static, J: Write + Send + 'static> TraceWriter<C, J> {
    /// Starts the workers for a CSV trace into `csv` and a JSON Lines trace into `jsonl` (wrap
    /// files in `BufWriter`s).
    pub fn spawn(csv: C, jsonl: J) -> io::Result<Self> {
        let (to_workers, batches) = mpsc::sync_channel::<Batch>(1);
        let batches = Arc::new(Mutex::new(batches));
        let (give_back, recycled) = mpsc::channel();
        let sinks = Arc::new((
            Mutex::new(Some(Sinks {
                csv,
                jsonl,
                next: 0,
                failed: None,
            })),
            Condvar::new(),
        ));
        let mut workers = Vec::with_capacity(WORKERS);
        for i in 0..WORKERS {
            let (batches, give_back, sinks) = (batches.clone(), give_back.clone(), sinks.clone());
            workers.push(
                std::thread::Builder::new()
                    .name(format!("trace writer {i}"))
                    .spawn(move || work(&batches, &give_back, &sinks))?,
            );
        }
        Ok(Self {
            frames: Vec::with_capacity(BATCH),
            filled: 0,
            index: 0,
            unborn: BATCHES - 1,
            columns: None,
            to_workers: Some(to_workers),
            recycled,
            sinks,
            workers,
        })
    }

    /// Queues one Frame.
    pub fn push(&mut self, f: &Frame) -> io::Result<()> {
        if self.columns.is_none() {
            let ids = columns(f);
            let header = match self.lock().as_mut() {
                Some(s) => s.csv.write_all(csv_header(&ids).as_bytes()),
                None => Err(io::Error::other("the trace writer has stopped")),
            };
            header.map_err(|e| which("CSV", e))?;
            self.columns = Some(ids.into());
        }
        match self.frames.get_mut(self.filled) {
            Some(slot) => slot.copy_from(f),
            None => self.frames.push(f.clone()),
        }
        self.filled += 1;
        if self.filled == BATCH {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Writes what is queued, stops the workers and returns the flushed writers.
    pub fn finish(mut self) -> io::Result<(C, J)> {
        if self.filled > 0 {
            self.hand_over()?;
        }
        self.stop();
        let sinks = std::mem::replace(
            &mut self.sinks,
            Arc::new((Mutex::new(None), Condvar::new())),
        );
        let sinks = match Arc::try_unwrap(sinks) {
            Ok((lock, _)) => lock.into_inner().unwrap_or_else(|p| p.into_inner()),
            Err(_) => return Err(io::Error::other("a trace worker is still running")),
        };
        let Some(mut sinks) = sinks else {
            return Err(io::Error::other("the trace writer has already stopped"));
        };
        if let Some(e) = sinks.failed.take() {
            return Err(e);
        }
        sinks.csv.flush().map_err(|e| which("CSV", e))?;
        sinks.jsonl.flush().map_err(|e| which("JSON Lines", e))?;
        Ok((sinks.csv, sinks.jsonl))
    }

    /// Sends the filled batch to the workers and takes an empty one (waiting for a worker to
    /// give one back when all are in use).
    fn hand_over(&mut self) -> io::Result<()> {
        let next = match self.recycled.try_recv() {
            Ok(frames) => frames,
            Err(_) if self.unborn > 0 => {
                self.unborn -= 1;
                Vec::with_capacity(BATCH)
            }
            Err(_) => match self.recycled.recv() {
                Ok(frames) => frames,
                Err(_) => return Err(self.failure()),
            },
        };
        let batch = Batch {
            index: self.index,
            frames: std::mem::replace(&mut self.frames, next),
            len: std::mem::take(&mut self.filled),
            columns: self.columns.clone().unwrap_or_else(|| Arc::from([])),
        };
        self.index += 1;
        let sent = self
            .to_workers
            .as_ref()
            .is_some_and(|tx| tx.send(batch).is_ok());
        if sent { Ok(()) } else { Err(self.failure()) }
    }

    /// The workers stopped early: stop them all and return the error that stopped them.
    fn failure(&mut self) -> io::Error {
        self.stop();
        self.lock()
            .as_mut()
            .and_then(|s| s.failed.take())
            .unwrap_or_else(|| io::Error::other("the trace writer has stopped"))
    }

    /// Closes the queue and waits for the workers.
    fn stop(&mut self) {
        self.to_workers = None;
        for w in self.workers.drain(..) {
            // A worker that panicked has marked the sinks failed (see `Abort`).
            let _ = w.join();
        }
    }

    fn lock(&self) -> MutexGuard<'_, Option<Sinks<C, J>>> {
        self.sinks.0.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl<C: Write + Send + 'static, J: Write + Send + 'static> Drop for TraceWriter<C, J> {
    /// Dropped without [`finish`](TraceWriter::finish) (an early return): the workers write
    /// what they hold and stop.
    fn drop(&mut self) {
        self.stop();
    }
}

/// Marks the sinks failed when a worker unwinds, so that no other worker waits for its turn.
struct Abort<'a, C, J>(&'a Shared<C, J>);

impl<C, J> Drop for Abort<'_, C, J> {
    fn drop(&mut self) {
        if std::thread::panicking() {
            let (lock, turn) = self.0;
            if let Some(s) = lock.lock().unwrap_or_else(|p| p.into_inner()).as_mut() {
                s.failed = Some(io::Error::other("a trace worker panicked"));
            }
            turn.notify_all();
        }
    }
}

/// A worker: takes batches, formats them, writes them in their turn.
fn work<C: Write, J: Write>(
    batches: &Mutex<mpsc::Receiver<Batch>>,
    give_back: &mpsc::Sender<Vec<Frame>>,
    sinks: &Shared<C, J>,
) {
    let (lock, turn) = sinks;
    let _abort = Abort(sinks);
    let mut digits = Digits::default();
    let (mut csv, mut jsonl) = (Text::default(), Text::default());
    loop {
        let next = batches.lock().map(|rx| rx.recv());
        let Ok(Ok(batch)) = next else { return };
        csv.clear();
        jsonl.clear();
        for f in &batch.frames[..batch.len] {
            f.write_json(&mut jsonl, &mut digits);
            jsonl.byte(b'\n');
            push_csv_row(&mut csv, f, &batch.columns, &mut digits);
        }
        // The loop may have stopped waiting for Frames: nothing to do then.
        let _ = give_back.send(batch.frames);
        let mut guard = lock.lock().unwrap_or_else(|p| p.into_inner());
        loop {
            match guard.as_mut() {
                Some(s) if s.failed.is_some() => return,
                Some(s) if s.next == batch.index => break,
                Some(_) => guard = turn.wait(guard).unwrap_or_else(|p| p.into_inner()),
                None => return,
            }
        }
        let Some(s) = guard.as_mut() else { return };
        let written = s
            .jsonl
            .write_all(jsonl.as_bytes())
            .map_err(|e| which("JSON Lines", e))
            .and_then(|()| s.csv.write_all(csv.as_bytes()).map_err(|e| which("CSV", e)));
        match written {
            Ok(()) => s.next += 1,
            Err(e) => s.failed = Some(e),
        }
        turn.notify_all();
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
