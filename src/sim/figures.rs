//! Figures as hand-written SVG (no fonts to embed, nothing to rasterise): a line chart with axes,
//! "nice" ticks, a legend and optional horizontal reference lines (λ, 0). The figures of a run,
//! in the manner of the paper's Figs. 9–10 and 12–13, are drawn from a [`Recorder`].
//!
//! A chart may clip its y-range ([`Chart::y_clip`]): the d̂ plots keep to
//! [−D_HAT_CLIP·λ, D_HAT_CLIP·λ] (d̂ of a far obstacle reaches 10⁶ and more, which would squeeze λ
//! and 0 into one pixel), values beyond are drawn at the edge, and the plot says so. Reference
//! labels closer than a line's height are moved apart.

use std::fmt::Write as _;

use super::frame::Frame;
use super::svg_text::{text_width_px, truncate_to, wrap_to};

/// One polyline.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend text.
    pub name: String,
    /// (x, y) points.
    pub points: Vec<(f64, f64)>,
    /// Dashed (used for the run without avoidance).
    pub dashed: bool,
    /// Colour index into the palette (0–9).
    pub color: usize,
}

/// A horizontal reference line.
#[derive(Debug, Clone, PartialEq)]
pub struct Reference {
    /// y value.
    pub y: f64,
    /// Label drawn at its right end.
    pub label: String,
}

/// A line chart.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Chart {
    /// Title.
    pub title: String,
    /// x-axis label.
    pub x_label: String,
    /// y-axis label.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Reference lines.
    pub references: Vec<Reference>,
    /// Bounds of the y-range (lo, hi): the range fits the data and the references within them,
    /// values beyond are drawn at the edge and a note under the title says so. `None`: the data's.
    pub y_clip: Option<(f64, f64)>,
    /// Lines under the title (what the plot shows, in a sentence).
    pub notes: Vec<String>,
}

/// The d̂ plots' y-range: ± this many λ at most.
pub const D_HAT_CLIP: f64 = 4.0;

const PALETTE: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];
const W: f64 = 800.0;
const H: f64 = 450.0;
const LEFT: f64 = 75.0;
/// The right margin (legend and reference labels) at least, px …
const RIGHT: f64 = 160.0;
/// … and at most, px: longer legend entries wrap.
const MAX_RIGHT: f64 = 300.0;
/// The plot's top with at most one note under the title, px.
const TOP: f64 = 40.0;
const BOTTOM: f64 = 55.0;
/// The font size of the figures' text, px.
const FONT: f64 = 12.0;
/// Text keeps this far from the image's edges, px.
const MARGIN: f64 = 8.0;
/// Baseline to baseline of notes under the title, px.
const NOTE_SPACING: f64 = 13.0;
/// From the plot's right edge to a legend swatch, px.
const LEGEND_GAP: f64 = 12.0;
/// A legend swatch's length, px.
const LEGEND_SWATCH: f64 = 24.0;
/// Baseline to baseline within a wrapped legend entry, px.
const LEGEND_LINE: f64 = 14.0;
/// From one legend entry to the next (one line each), px.
const LEGEND_ENTRY: f64 = 18.0;
/// A legend entry wraps onto at most this many lines (then it is truncated).
const LEGEND_MAX_LINES: usize = 4;
/// Least distance between two reference labels' baselines, px (a 12 px font's line).
const LABEL_SPACING: f64 = 13.0;

/// Ticks at 1, 2 or 5 × 10ⁿ covering [lo, hi], about `n` of them.
pub fn nice_ticks(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / n.max(1) as f64;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    (first..=last).map(|i| i as f64 * step).collect()
}

/// `s` with `&`, `<` and `>` escaped for SVG text and attributes.
pub(crate) fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

fn fmt_tick(v: f64) -> String {
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        format!("{}", (v * 1e6).round() / 1e6)
    }
}

/// The box a piece of text covers, px: from `x0` to `x1` and from `y0` (top) to `y1`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TextBox {
    /// Left edge.
    pub x0: f64,
    /// Right edge.
    pub x1: f64,
    /// Top edge.
    pub y0: f64,
    /// Bottom edge.
    pub y1: f64,
}

impl TextBox {
    /// The box of `content` at (x, y) with this anchor (`start`, `middle`, `end`) and font size
    /// ([`svg_text::text_width_px`] estimates the width): an em above the baseline, a quarter below.
    pub fn of(x: f64, y: f64, anchor: &str, size: f64, content: &str) -> Self {
        let w = text_width_px(content, size);
        let x0 = match anchor {
            "middle" => x - w / 2.0,
            "end" => x - w,
            _ => x,
        };
        Self {
            x0,
            x1: x0 + w,
            y0: y - size,
            y1: y + 0.25 * size,
        }
    }
}

/// The SVG being written and the boxes of its text ([`svg_text::text_width_px`] estimates).
struct Svg {
    o: String,
    boxes: Vec<TextBox>,
}

impl Svg {
    /// `<text>` at (x, y) with this anchor (`start`, `middle`, `end`) and font size; `extra` are
    /// further attributes. The box spans an em above the baseline and a quarter below.
    fn text(&mut self, x: f64, y: f64, anchor: &str, size: f64, extra: &str, content: &str) {
        self.boxes.push(TextBox::of(x, y, anchor, size, content));
        let anchor = if anchor == "start" {
            String::new()
        } else {
            format!(r#" text-anchor="{anchor}""#)
        };
        let size_attr = if size == FONT {
            String::new()
        } else {
            format!(r#" font-size="{size}""#)
        };
        let _ = writeln!(
            self.o,
            r#"<text x="{x:.1}" y="{y:.1}"{anchor}{size_attr}{extra}>{}</text>"#,
            escape(content)
        );
    }

    /// A line centred on `x` within the image (moved inward, shrunk to at most `min_size` and
    /// then truncated if it is too wide).
    fn centred_line(&mut self, x: f64, y: f64, size: f64, min_size: f64, extra: &str, s: &str) {
        let room = W - 2.0 * MARGIN;
        let w = text_width_px(s, size);
        let size = if w > room {
            (size * room / w).max(min_size)
        } else {
            size
        };
        let s = truncate_to(s, size, room);
        let half = text_width_px(&s, size) / 2.0;
        let x = x.clamp(MARGIN + half, W - MARGIN - half);
        self.text(x, y, "middle", size, extra, &s);
    }
}

impl Chart {
    /// The SVG document.
    pub fn to_svg(&self) -> String {
        self.render().0
    }

    /// The SVG document and the boxes of its text, all within the image (the legend wraps,
    /// long text is shrunk or truncated).
    pub fn render(&self) -> (String, Vec<TextBox>) {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for s in &self.series {
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    x0 = x0.min(x);
                    x1 = x1.max(x);
                    y0 = y0.min(y);
                    y1 = y1.max(y);
                }
            }
        }
        for r in self.references.iter().filter(|r| r.y.is_finite()) {
            y0 = y0.min(r.y);
            y1 = y1.max(r.y);
        }
        if !(x0.is_finite() && y0.is_finite()) {
            (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
        }
        // Whether a point was clipped below / above (the note names the bounds crossed).
        let mut clipped = (false, false);
        // (An empty or NaN range clips nothing.)
        let clip = self.y_clip.filter(|&(lo, hi)| lo <= hi);
        if let Some((lo, hi)) = clip {
            clipped = (y0 < lo, y1 > hi);
            (y0, y1) = (y0.clamp(lo, hi), y1.clamp(lo, hi));
        }
        if x1 <= x0 {
            x1 = x0 + 1.0;
        }
        if y1 <= y0 {
            y0 -= 0.5;
            y1 += 0.5;
        }
        let pad = 0.05 * (y1 - y0);
        y0 -= pad;
        y1 += pad;
        let (clip_lo, clip_hi) = clip.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        let mut notes = self.notes.clone();
        if clipped.0 || clipped.1 {
            let bound = |y: f64| fmt_tick(y);
            let what = match clipped {
                (true, true) => format!("below {} and above {}", bound(clip_lo), bound(clip_hi)),
                (true, false) => format!("below {}", bound(clip_lo)),
                _ => format!("above {}", bound(clip_hi)),
            };
            notes.push(format!("y-range clipped: values {what} drawn at the edge"));
        }
        // Notes stack under the title; the plot starts below the last.
        let top = TOP + NOTE_SPACING * notes.len().saturating_sub(1) as f64;
        let legend = Legend::new(&self.series, &self.references);
        let (pw, ph) = (W - LEFT - legend.right, H - top - BOTTOM);
        let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
        // Clipped values at the edge of the clip range (inside the padding).
        let sy = |y: f64| top + (y1 - y.clamp(clip_lo, clip_hi)) / (y1 - y0) * ph;
        let mut svg = Svg {
            o: String::new(),
            boxes: Vec::new(),
        };
        let _ = writeln!(
            svg.o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="{FONT}">"#
        );
        let _ = writeln!(svg.o, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
        svg.centred_line(LEFT + pw / 2.0, 22.0, 15.0, 9.0, "", &self.title);
        for (i, note) in notes.iter().enumerate() {
            let class = if note.starts_with("y-range clipped") {
                r##" class="clipped" fill="#555""##
            } else {
                r##" class="note" fill="#555""##
            };
            let y = TOP - 6.0 + NOTE_SPACING * i as f64;
            svg.centred_line(LEFT + pw / 2.0, y, 11.0, 8.0, class, note);
        }
        for t in nice_ticks(x0, x1, 8) {
            let x = sx(t);
            let _ = writeln!(
                svg.o,
                r##"<line x1="{x:.1}" y1="{top}" x2="{x:.1}" y2="{:.1}" stroke="#e5e5e5"/>"##,
                top + ph
            );
            svg.text(x, top + ph + 16.0, "middle", FONT, "", &fmt_tick(t));
        }
        for t in nice_ticks(y0, y1, 6) {
            let y = sy(t);
            let _ = writeln!(
                svg.o,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e5e5e5"/>"##,
                LEFT + pw
            );
            svg.text(LEFT - 6.0, y + 4.0, "end", FONT, "", &fmt_tick(t));
        }
        let _ = writeln!(
            svg.o,
            r#"<rect x="{LEFT}" y="{top}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        svg.centred_line(LEFT + pw / 2.0, H - 12.0, FONT, 8.0, "", &self.x_label);
        // The y label, rotated: its width runs along the plot's height.
        let y_label = truncate_to(&self.y_label, FONT, ph);
        let half = text_width_px(&y_label, FONT) / 2.0;
        svg.boxes.push(TextBox {
            x0: 18.0 - FONT,
            x1: 18.0 + 0.25 * FONT,
            y0: top + ph / 2.0 - half,
            y1: top + ph / 2.0 + half,
        });
        let _ = writeln!(
            svg.o,
            r#"<text transform="translate(18 {:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
            top + ph / 2.0,
            escape(&y_label)
        );
        // Labels top to bottom, each at least a line below the one above.
        let mut labels: Vec<(f64, &str)> = self
            .references
            .iter()
            .zip(&legend.reference_labels)
            .map(|(r, label)| (sy(r.y), label.as_str()))
            .collect();
        labels.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut below = f64::NEG_INFINITY;
        for (y, label) in labels {
            let _ = writeln!(
                svg.o,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#444" stroke-dasharray="2 3"/>"##,
                LEFT + pw
            );
            let at = (y + 4.0).max(below + LABEL_SPACING);
            below = at;
            svg.text(LEFT + pw + 4.0, at, "start", FONT, "", label);
        }
        let _ = writeln!(
            svg.o,
            r#"<clipPath id="plot"><rect x="{LEFT}" y="{top}" width="{pw}" height="{ph}"/></clipPath>"#
        );
        let lx = LEFT + pw + LEGEND_GAP;
        let mut ly = top + 10.0;
        for (i, s) in self.series.iter().enumerate() {
            let color = PALETTE[s.color % PALETTE.len()];
            let dash = if s.dashed {
                r#" stroke-dasharray="6 4""#
            } else {
                ""
            };
            let mut pts = String::with_capacity(s.points.len() * 16);
            for &(x, y) in &s.points {
                if x.is_finite() && y.is_finite() {
                    let _ = write!(pts, "{:.1},{:.1} ", sx(x), sy(y));
                }
            }
            let _ = writeln!(
                svg.o,
                r#"<polyline clip-path="url(#plot)" fill="none" stroke="{color}" stroke-width="1.5"{dash} points="{}"/>"#,
                pts.trim_end()
            );
            let Some(lines) = legend.entries.get(i).filter(|_| ly.is_finite()) else {
                continue;
            };
            // The last entry that fits leaves a line for "+ n more" below it.
            let more = self.series.len() - i - 1;
            let bottom = ly + 4.0 + LEGEND_LINE * (lines.len() - 1) as f64;
            let reserve = if more > 0 { LEGEND_ENTRY } else { 0.0 };
            if bottom + reserve > H - MARGIN - 0.25 * FONT {
                let n = self.series.len() - i;
                svg.text(lx, ly + 4.0, "start", FONT, "", &format!("+ {n} more"));
                ly = f64::INFINITY;
                continue;
            }
            let _ = writeln!(
                svg.o,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="2"{dash}/>"#,
                lx + LEGEND_SWATCH
            );
            for (k, line) in lines.iter().enumerate() {
                let y = ly + 4.0 + LEGEND_LINE * k as f64;
                svg.text(lx + LEGEND_SWATCH + 6.0, y, "start", FONT, "", line);
            }
            ly = bottom - 4.0 + LEGEND_ENTRY;
        }
        svg.o.push_str("</svg>\n");
        (svg.o, svg.boxes)
    }
}

/// The right margin's text: legend entries wrapped to fit it, reference labels truncated to it.
struct Legend {
    /// The right margin, px.
    right: f64,
    /// Each series' legend lines.
    entries: Vec<Vec<String>>,
    /// Each reference's label.
    reference_labels: Vec<String>,
}

impl Legend {
    /// The margin fits the widest entry and label between [`RIGHT`] and [`MAX_RIGHT`]; what is
    /// wider still is wrapped (entries, up to [`LEGEND_MAX_LINES`]) or truncated (labels).
    fn new(series: &[Series], references: &[Reference]) -> Self {
        // Legend text starts after the gap, the swatch and 6 px; labels 4 px after the plot.
        let entry_inset = LEGEND_GAP + LEGEND_SWATCH + 6.0;
        let widest_entry = series
            .iter()
            .map(|s| entry_inset + text_width_px(&s.name, FONT))
            .fold(0.0, f64::max);
        let widest_label = references
            .iter()
            .map(|r| 4.0 + text_width_px(&r.label, FONT))
            .fold(0.0, f64::max);
        let right = (widest_entry.max(widest_label) + MARGIN).clamp(RIGHT, MAX_RIGHT);
        Self {
            right,
            entries: series
                .iter()
                .map(|s| {
                    let room = right - entry_inset - MARGIN;
                    wrap_to(&s.name, FONT, room, LEGEND_MAX_LINES)
                })
                .collect(),
            reference_labels: references
                .iter()
                .map(|r| truncate_to(&r.label, FONT, right - 4.0 - MARGIN))
                .collect(),
        }
    }
}

/// Time series of a run for the figures, kept every `stride`-th tick (and always the last).
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    stride: u64,
    /// Time, s.
    pub t: Vec<f64>,
    /// Θ̇ per tick, rad/s.
    pub qdot: Vec<Vec<f64>>,
    /// Obstacle ids (from the first Frame).
    pub ids: Vec<String>,
    /// d̂ per obstacle per kept tick.
    pub d_hat: Vec<Vec<f64>>,
    /// Clearance per obstacle per kept tick, m.
    pub clearance: Vec<Vec<f64>>,
    /// Free-floating base only: its attitude drift per kept tick, the rotation vector
    /// log(R₀(t)·R₀(0)ᵀ) in inertial axes, rad (empty for a fixed base).
    pub base_attitude: Vec<[f64; 3]>,
    /// R₀(0), the base attitude of the first Frame.
    base_initial: Option<nalgebra::UnitQuaternion<f64>>,
}

/// |log(R₀(t)·R₀(0)ᵀ)| of each kept tick, rad.
pub fn attitude_drift_angles(r: &Recorder) -> Vec<f64> {
    r.base_attitude
        .iter()
        .map(|v| nalgebra::Vector3::from(*v).norm())
        .collect()
}

impl Recorder {
    /// A recorder keeping about `max_points` points of a run of `total_steps` ticks.
    pub fn new(total_steps: u64, max_points: u64) -> Self {
        Self {
            stride: total_steps.div_ceil(max_points.max(1)).max(1),
            ..Self::default()
        }
    }

    /// Keeps this Frame if it falls on the stride (or `force`).
    pub fn observe(&mut self, f: &Frame, force: bool) {
        if !(force || f.step.is_multiple_of(self.stride)) {
            return;
        }
        if self.t.is_empty() {
            self.ids = f.d_hat.iter().map(|(k, _)| k.to_string()).collect();
            self.d_hat = vec![Vec::new(); self.ids.len()];
            self.clearance = vec![Vec::new(); self.ids.len()];
        }
        self.t.push(f.t);
        self.qdot.push(f.qdot.clone());
        for (i, id) in self.ids.iter().enumerate() {
            self.d_hat[i].push(f.d_hat.get(id).copied().unwrap_or(f64::NAN));
            self.clearance[i].push(f.clearance.get(id).copied().unwrap_or(f64::NAN));
        }
        if let Some(b) = &f.base {
            let now = b.pose.orientation.to_quaternion();
            let start = *self.base_initial.get_or_insert(now);
            self.base_attitude
                .push((now * start.inverse()).scaled_axis().into());
        }
    }
}

fn series(
    name: String,
    t: &[f64],
    y: impl Iterator<Item = f64>,
    dashed: bool,
    color: usize,
) -> Series {
    Series {
        name,
        points: t.iter().copied().zip(y).collect(),
        dashed,
        color,
    }
}

/// What the clearance figure measures: the distance to the link capsules of these radii (m, the
/// segments O-S … W-T).
pub fn capsule_note(link_radii: &[f64]) -> String {
    let r = link_radii[0];
    if link_radii.iter().all(|x| *x == r) {
        let what = if r == 0.0 {
            " (the link segments themselves)"
        } else {
            ""
        };
        format!("clearance to the link capsules of radius {r} m{what}")
    } else {
        let radii: Vec<String> = link_radii.iter().map(f64::to_string).collect();
        format!(
            "clearance to the link capsules of radii {} m (O-S, S-E1, E1-E2, E2-W, W-T)",
            radii.join(", ")
        )
    }
}

/// The figures of a run (file name, SVG): joint rates, d̂ per obstacle with λ, clearance (to
/// the link capsules of `link_radii`, as its note says); with `baseline` (the same run without
/// avoidance) drawn dashed beside it.
pub fn run_figures(
    run: &Recorder,
    baseline: Option<&Recorder>,
    lambda: f64,
    title: &str,
    link_radii: &[f64],
) -> Vec<(String, String)> {
    run_charts(run, baseline, lambda, title, link_radii)
        .into_iter()
        .map(|(name, chart)| (name, chart.to_svg()))
        .collect()
}

/// The charts of [`run_figures`], with their file names.
pub fn run_charts(
    run: &Recorder,
    baseline: Option<&Recorder>,
    lambda: f64,
    title: &str,
    link_radii: &[f64],
) -> Vec<(String, Chart)> {
    let mut out = Vec::new();
    let joint_chart = |r: &Recorder, what: &str| Chart {
        title: format!("{title}: joint rates ({what})"),
        x_label: "t (s)".into(),
        y_label: "joint rate (deg/s)".into(),
        series: (0..r.qdot.first().map_or(0, Vec::len))
            .map(|j| {
                series(
                    format!("θ̇{}", j + 1),
                    &r.t,
                    r.qdot.iter().map(|q| q[j].to_degrees()),
                    false,
                    j,
                )
            })
            .collect(),
        references: vec![],
        y_clip: None,
        notes: vec![],
    };
    out.push(("joint_rates.svg".into(), joint_chart(run, "collision-free")));
    if let Some(b) = baseline {
        out.push((
            "joint_rates_no_avoidance.svg".into(),
            joint_chart(b, "no avoidance"),
        ));
    }
    for (i, id) in run.ids.iter().enumerate() {
        let mut s = vec![series(
            "with avoidance".into(),
            &run.t,
            run.d_hat[i].iter().copied(),
            false,
            0,
        )];
        if let Some(b) = baseline
            && let Some(j) = b.ids.iter().position(|x| x == id)
        {
            s.push(series(
                "no avoidance".into(),
                &b.t,
                b.d_hat[j].iter().copied(),
                true,
                1,
            ));
        }
        let chart = Chart {
            title: format!("{title}: pseudo-distance to {id}"),
            x_label: "t (s)".into(),
            y_label: "d̂ (normalised pseudo-distance)".into(),
            series: s,
            references: vec![
                Reference {
                    y: lambda,
                    label: format!("λ = {lambda}"),
                },
                Reference {
                    y: 0.0,
                    label: "0".into(),
                },
            ],
            y_clip: Some((-D_HAT_CLIP * lambda, D_HAT_CLIP * lambda)),
            notes: vec![],
        };
        out.push((format!("d_hat_{id}.svg"), chart));
    }
    let mut s = Vec::new();
    for (i, id) in run.ids.iter().enumerate() {
        s.push(series(
            id.to_string(),
            &run.t,
            run.clearance[i].iter().copied(),
            false,
            i,
        ));
        if let Some(b) = baseline
            && let Some(j) = b.ids.iter().position(|x| x == id)
        {
            s.push(series(
                format!("{id}, no avoidance"),
                &b.t,
                b.clearance[j].iter().copied(),
                true,
                i,
            ));
        }
    }
    let chart = Chart {
        title: format!("{title}: exact clearance"),
        x_label: "t (s)".into(),
        y_label: "clearance (m)".into(),
        series: s,
        references: vec![Reference {
            y: 0.0,
            label: "contact".into(),
        }],
        y_clip: None,
        notes: vec![capsule_note(link_radii)],
    };
    out.push(("clearance.svg".into(), chart));
    if !run.base_attitude.is_empty() {
        out.push((
            "base_attitude.svg".into(),
            base_attitude_chart(run, baseline, title),
        ));
    }
    out
}

/// The free-floating base's attitude drift |log(R₀(t)·R₀(0)ᵀ)| (deg) and its components in
/// inertial axes; with `baseline` (no avoidance) its drift dashed.
fn base_attitude_chart(run: &Recorder, baseline: Option<&Recorder>, title: &str) -> Chart {
    let deg = |r: &Recorder| -> Vec<f64> {
        attitude_drift_angles(r)
            .into_iter()
            .map(f64::to_degrees)
            .collect()
    };
    let mut s = vec![series(
        "|drift|, with avoidance".into(),
        &run.t,
        deg(run).into_iter(),
        false,
        0,
    )];
    if let Some(b) = baseline
        && !b.base_attitude.is_empty()
    {
        s.push(series(
            "|drift|, no avoidance".into(),
            &b.t,
            deg(b).into_iter(),
            true,
            1,
        ));
    }
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        s.push(series(
            format!("{axis} component"),
            &run.t,
            run.base_attitude.iter().map(|v| v[k].to_degrees()),
            false,
            k + 2,
        ));
    }
    Chart {
        title: format!("{title}: base attitude drift"),
        x_label: "t (s)".into(),
        y_label: "rotation from R₀(0) (deg, inertial axes)".into(),
        series: s,
        references: vec![Reference {
            y: 0.0,
            label: "0".into(),
        }],
        y_clip: None,
        notes: vec![],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_nice_and_inside() {
        assert_eq!(
            nice_ticks(0.0, 320.0, 8),
            vec![0.0, 50.0, 100.0, 150.0, 200.0, 250.0, 300.0]
        );
        let t = nice_ticks(-0.013, 0.021, 6);
        assert!(t.iter().all(|x| (-0.013..=0.021).contains(x)) && t.len() >= 3);
    }

    #[test]
    fn svg_has_one_polyline_per_series_and_escapes_text() {
        let chart = Chart {
            title: "a < b".into(),
            series: vec![
                Series {
                    name: "s1".into(),
                    points: vec![(0.0, 1.0), (1.0, 2.0)],
                    dashed: false,
                    color: 0,
                },
                Series {
                    name: "s2".into(),
                    points: vec![(0.0, f64::NAN), (1.0, 0.0)],
                    dashed: true,
                    color: 1,
                },
            ],
            references: vec![Reference {
                y: 5.0,
                label: "λ".into(),
            }],
            ..Chart::default()
        };
        let svg = chart.to_svg();
        assert_eq!(svg.matches("<polyline").count(), 2);
        assert!(svg.contains("a &lt; b") && !svg.contains("NaN"));
        assert!(!svg.contains("clipped"), "no clip asked for");
    }

    /// The y values of a polyline's points, px.
    fn polyline_ys(svg: &str) -> Vec<f64> {
        let start = svg.find("points=\"").expect("a polyline") + 8;
        let end = start + svg[start..].find('"').unwrap();
        svg[start..end]
            .split_whitespace()
            .map(|xy| xy.split(',').nth(1).unwrap().parse().unwrap())
            .collect()
    }

    /// A label's baseline, px (its last occurrence: reference labels follow the ticks).
    fn label_y(svg: &str, label: &str) -> f64 {
        let end = svg.rfind(&format!(">{label}</text>")).expect("the label");
        let start = svg[..end].rfind("y=\"").unwrap() + 3;
        svg[start..start + svg[start..].find('"').unwrap()]
            .parse()
            .unwrap()
    }

    #[test]
    fn d_hat_plots_clip_a_far_obstacle_and_keep_lambda_and_zero_apart() {
        // d̂ of an obstacle far away (10⁶, as past a paper cone's apex) beside one near λ.
        let mut run = Recorder::new(4, 100);
        run.t = vec![0.0, 1.0, 2.0, 3.0];
        run.qdot = vec![vec![0.0; 7]; 4];
        run.ids = vec!["far".into()];
        run.d_hat = vec![vec![3.0, 1e6, 2.0e6, 0.5]];
        run.clearance = vec![vec![1.0; 4]];
        let figures = run_figures(&run, None, 5.0, "test", &[0.0; 5]);
        let (_, svg) = figures
            .iter()
            .find(|(name, _)| name == "d_hat_far.svg")
            .unwrap();
        assert!(
            svg.contains("y-range clipped: values above 20 drawn at the edge"),
            "{svg}"
        );
        assert!(!svg.contains("e6"), "no tick at 10⁶: {svg}");
        // Every point inside the frame, the clipped ones on its top edge's line (20 = 4λ).
        let ys = polyline_ys(svg);
        assert!(ys.iter().all(|y| (TOP..=H - BOTTOM).contains(y)), "{ys:?}");
        assert_eq!(ys[1], ys[2]);
        assert!(ys[1] < ys[0] && ys[0] < ys[3]);
        // λ = 5 and 0 at least a line apart (they were one pixel apart).
        let (lambda, zero) = (label_y(svg, "λ = 5"), label_y(svg, "0"));
        assert!(zero - lambda >= LABEL_SPACING, "λ at {lambda}, 0 at {zero}");
    }

    /// A run of `ids` (and its baseline) over four ticks.
    fn recorder(ids: &[String]) -> Recorder {
        let mut r = Recorder::new(4, 100);
        r.t = vec![0.0, 1.0, 2.0, 3.0];
        r.qdot = vec![vec![0.01; 7]; 4];
        r.ids = ids.to_vec();
        r.d_hat = vec![vec![3.0, 1e6, 2.0, -0.5]; ids.len()];
        r.clearance = vec![vec![1.0, 0.5, -0.01, 0.2]; ids.len()];
        r
    }

    /// Every piece of text of every figure lies within the image, whatever the ids' lengths and
    /// numbers. (The old layout drew "sphere, no avoidance" from x = 682 px: to ~825 px.)
    #[test]
    fn no_text_extends_beyond_the_image() {
        let long = "a_rather_long_obstacle_identifier_of_sixty_four_characters_ab_xyz";
        for ids in [
            vec!["sphere".to_string(), "hybrid".to_string()],
            vec![long.to_string(), "W".repeat(64)],
            (0..40).map(|i| format!("obstacle_{i}")).collect(),
        ] {
            let run = recorder(&ids);
            let title = "a scenario whose name is far longer than the title line has room for, \
                         with more words still";
            for (name, chart) in
                run_charts(&run, Some(&run), 5.0, title, &[0.1, 0.1, 0.05, 0.05, 0.0])
            {
                let (svg, boxes) = chart.render();
                assert_eq!(svg.matches("<text").count(), boxes.len(), "{name}");
                for b in &boxes {
                    assert!(
                        b.x0 >= 0.0 && b.x1 <= W && b.y0 >= 0.0 && b.y1 <= H,
                        "{name}: {b:?} leaves the {W}×{H} image"
                    );
                }
            }
        }
    }

    #[test]
    fn the_clearance_figure_names_the_capsule_radii_and_legends_wrap() {
        let run = recorder(&["sphere".into(), "hybrid".into()]);
        let charts = run_charts(&run, Some(&run), 5.0, "t", &[0.1; 5]);
        let (_, clearance) = charts.iter().find(|(n, _)| n == "clearance.svg").unwrap();
        let svg = clearance.to_svg();
        assert!(
            svg.contains("clearance to the link capsules of radius 0.1 m"),
            "{svg}"
        );
        // The entry is whole on one line, its right edge inside the image.
        let (_, boxes) = clearance.render();
        assert!(svg.contains(">sphere, no avoidance</text>"));
        assert!(boxes.iter().all(|b| b.x1 <= W - MARGIN));
        assert_eq!(
            capsule_note(&[0.0; 5]),
            "clearance to the link capsules of radius 0 m (the link segments themselves)"
        );
        assert!(
            capsule_note(&[0.1, 0.1, 0.05, 0.05, 0.0]).contains("radii 0.1, 0.1, 0.05, 0.05, 0 m")
        );
        // A 64-character id wraps onto several lines of the legend.
        let long = "x".repeat(64);
        let run = recorder(std::slice::from_ref(&long));
        let charts = run_charts(&run, Some(&run), 5.0, "t", &[0.0; 5]);
        let (_, clearance) = charts.iter().find(|(n, _)| n == "clearance.svg").unwrap();
        let (svg, _) = clearance.render();
        assert!(!svg.contains(&long) && svg.contains(&long[..20]), "{svg}");
    }

    #[test]
    fn reference_labels_never_overlap() {
        let chart = Chart {
            series: vec![Series {
                name: "s".into(),
                points: vec![(0.0, 0.0), (1.0, 1000.0)],
                dashed: false,
                color: 0,
            }],
            references: vec![
                Reference {
                    y: 1.0,
                    label: "one".into(),
                },
                Reference {
                    y: 0.0,
                    label: "zero".into(),
                },
            ],
            ..Chart::default()
        };
        let svg = chart.to_svg();
        assert!(label_y(&svg, "zero") - label_y(&svg, "one") >= LABEL_SPACING);
    }
}
