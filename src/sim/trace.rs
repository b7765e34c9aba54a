//! Traces of a run: `trace.csv` (one column per scalar), `trace.jsonl` (one Frame per line) and
//! the `summary.json` accumulated from the Frames.
//!
//! CSV columns: `t, q1…q7, qd1…qd7, d_hat_<id>…, d_min, k, clearance_<id>…, ee_err_pos, ee_err_rot,
//! alarm` — the obstacle columns are those of the first Frame, in scenario order (an obstacle
//! absent from a later Frame leaves its cells empty). An empty cell also stands for a null d_min.

use std::fmt;
use std::io::{self, Write};

use serde::Serialize;

use super::frame::{EeError, Frame, IdMap, Label, ObstacleId};

/// Writes Frames as CSV rows: numbers in their shortest round-trip form (`zmij`, the formatter
/// serde_json uses: about 4× faster than `Display`), each row assembled in a reused buffer and
/// written at once.
pub struct CsvTrace<W: Write> {
    out: W,
    columns: Option<Vec<ObstacleId>>,
    row: Row,
}

impl<W: Write + fmt::Debug> fmt::Debug for CsvTrace<W> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("CsvTrace")
            .field("out", &self.out)
            .field("columns", &self.columns)
            .finish_non_exhaustive()
    }
}

/// One CSV row being assembled.
#[derive(Default)]
struct Row {
    bytes: Vec<u8>,
    digits: zmij::Buffer,
}

impl Row {
    /// `,x` (`,` alone for `None`: an empty cell).
    fn cell(&mut self, x: Option<f64>) {
        self.bytes.push(b',');
        if let Some(x) = x {
            self.number(x);
        }
    }

    fn number(&mut self, x: f64) {
        self.bytes
            .extend_from_slice(self.digits.format(x).as_bytes());
    }
}

impl<W: Write> CsvTrace<W> {
    /// A CSV trace into `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self {
            out,
            columns: None,
            row: Row::default(),
        }
    }

    /// Writes one Frame (and the header before the first).
    pub fn write(&mut self, f: &Frame) -> io::Result<()> {
        let out = &mut self.out;
        if self.columns.is_none() {
            let ids: Vec<ObstacleId> = f.d_hat.iter().map(|(k, _)| k.clone()).collect();
            write!(out, "t")?;
            for i in 1..=7 {
                write!(out, ",q{i}")?;
            }
            for i in 1..=7 {
                write!(out, ",qd{i}")?;
            }
            for id in &ids {
                write!(out, ",d_hat_{id}")?;
            }
            write!(out, ",d_min,k")?;
            for id in &ids {
                write!(out, ",clearance_{id}")?;
            }
            writeln!(out, ",ee_err_pos,ee_err_rot,alarm")?;
            self.columns = Some(ids);
        }
        let ids = self.columns.as_deref().unwrap_or_default();
        let row = &mut self.row;
        row.bytes.clear();
        row.number(f.t);
        for x in f.q.iter().chain(&f.qdot) {
            row.cell(Some(*x));
        }
        write_cells(row, ids, &f.d_hat);
        row.cell(f.d_min);
        row.cell(Some(f.k));
        write_cells(row, ids, &f.clearance);
        row.cell(Some(f.ee_error.position));
        row.cell(Some(f.ee_error.rotation));
        row.bytes
            .extend_from_slice(if f.alarm { b",1\n" } else { b",0\n" });
        out.write_all(&row.bytes)
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

fn write_cells(row: &mut Row, ids: &[ObstacleId], map: &IdMap<f64>) {
    for (i, id) in ids.iter().enumerate() {
        // Fast path: the same order as the header.
        let v = match map.0.get(i) {
            Some((k, v)) if k == id => Some(*v),
            _ => map.get(id.as_str()).copied(),
        };
        row.cell(v);
    }
}

/// Writes Frames as JSON Lines, each line serialised into a reused buffer and written at once.
#[derive(Debug)]
pub struct JsonlTrace<W: Write> {
    out: W,
    line: Vec<u8>,
}

impl<W: Write> JsonlTrace<W> {
    /// A JSON Lines trace into `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self {
            out,
            line: Vec::new(),
        }
    }

    /// Writes one Frame as one line.
    pub fn write(&mut self, f: &Frame) -> io::Result<()> {
        self.line.clear();
        serde_json::to_writer(&mut self.line, f)?;
        self.line.push(b'\n');
        self.out.write_all(&self.line)
    }

    /// Flushes and returns the writer.
    pub fn finish(mut self) -> io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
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
