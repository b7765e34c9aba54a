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
const RIGHT: f64 = 160.0;
const TOP: f64 = 40.0;
const BOTTOM: f64 = 55.0;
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

fn escape(s: &str) -> String {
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

impl Chart {
    /// The SVG document.
    pub fn to_svg(&self) -> String {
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
        for r in &self.references {
            y0 = y0.min(r.y);
            y1 = y1.max(r.y);
        }
        if !x0.is_finite() {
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
        let (pw, ph) = (W - LEFT - RIGHT, H - TOP - BOTTOM);
        let sx = |x: f64| LEFT + (x - x0) / (x1 - x0) * pw;
        let (clip_lo, clip_hi) = clip.unwrap_or((f64::NEG_INFINITY, f64::INFINITY));
        // Clipped values at the edge of the clip range (inside the padding).
        let sy = |y: f64| TOP + (y1 - y.clamp(clip_lo, clip_hi)) / (y1 - y0) * ph;
        let mut o = String::new();
        let _ = writeln!(
            o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" viewBox="0 0 {W} {H}" font-family="sans-serif" font-size="12">"#
        );
        let _ = writeln!(o, r#"<rect width="{W}" height="{H}" fill="white"/>"#);
        let _ = writeln!(
            o,
            r#"<text x="{}" y="22" text-anchor="middle" font-size="15">{}</text>"#,
            LEFT + pw / 2.0,
            escape(&self.title)
        );
        if clipped.0 || clipped.1 {
            let bound = |y: f64| fmt_tick(y);
            let what = match clipped {
                (true, true) => format!("below {} and above {}", bound(clip_lo), bound(clip_hi)),
                (true, false) => format!("below {}", bound(clip_lo)),
                _ => format!("above {}", bound(clip_hi)),
            };
            let _ = writeln!(
                o,
                r##"<text class="clipped" x="{}" y="{}" text-anchor="middle" font-size="11" fill="#555">y-range clipped: values {} drawn at the edge</text>"##,
                LEFT + pw / 2.0,
                TOP - 6.0,
                escape(&what)
            );
        }
        for t in nice_ticks(x0, x1, 8) {
            let x = sx(t);
            let _ = writeln!(
                o,
                r##"<line x1="{x:.1}" y1="{TOP}" x2="{x:.1}" y2="{:.1}" stroke="#e5e5e5"/>"##,
                TOP + ph
            );
            let _ = writeln!(
                o,
                r#"<text x="{x:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
                TOP + ph + 16.0,
                fmt_tick(t)
            );
        }
        for t in nice_ticks(y0, y1, 6) {
            let y = sy(t);
            let _ = writeln!(
                o,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#e5e5e5"/>"##,
                LEFT + pw
            );
            let _ = writeln!(
                o,
                r#"<text x="{:.1}" y="{:.1}" text-anchor="end">{}</text>"#,
                LEFT - 6.0,
                y + 4.0,
                fmt_tick(t)
            );
        }
        let _ = writeln!(
            o,
            r#"<rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}" fill="none" stroke="black"/>"#
        );
        let _ = writeln!(
            o,
            r#"<text x="{:.1}" y="{:.1}" text-anchor="middle">{}</text>"#,
            LEFT + pw / 2.0,
            H - 12.0,
            escape(&self.x_label)
        );
        let _ = writeln!(
            o,
            r#"<text transform="translate(18 {:.1}) rotate(-90)" text-anchor="middle">{}</text>"#,
            TOP + ph / 2.0,
            escape(&self.y_label)
        );
        // Labels top to bottom, each at least a line below the one above.
        let mut labels: Vec<(f64, &str)> = self
            .references
            .iter()
            .map(|r| (sy(r.y), r.label.as_str()))
            .collect();
        labels.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut below = f64::NEG_INFINITY;
        for (y, label) in labels {
            let _ = writeln!(
                o,
                r##"<line x1="{LEFT}" y1="{y:.1}" x2="{:.1}" y2="{y:.1}" stroke="#444" stroke-dasharray="2 3"/>"##,
                LEFT + pw
            );
            let at = (y + 4.0).max(below + LABEL_SPACING);
            below = at;
            let _ = writeln!(
                o,
                r#"<text x="{:.1}" y="{:.1}">{}</text>"#,
                LEFT + pw + 4.0,
                at,
                escape(label)
            );
        }
        let _ = writeln!(
            o,
            r#"<clipPath id="plot"><rect x="{LEFT}" y="{TOP}" width="{pw}" height="{ph}"/></clipPath>"#
        );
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
                o,
                r#"<polyline clip-path="url(#plot)" fill="none" stroke="{color}" stroke-width="1.5"{dash} points="{}"/>"#,
                pts.trim_end()
            );
            let ly = TOP + 10.0 + 18.0 * i as f64;
            let lx = LEFT + pw + 12.0;
            let _ = writeln!(
                o,
                r#"<line x1="{lx}" y1="{ly}" x2="{}" y2="{ly}" stroke="{color}" stroke-width="2"{dash}/>"#,
                lx + 24.0
            );
            let _ = writeln!(
                o,
                r#"<text x="{}" y="{}">{}</text>"#,
                lx + 30.0,
                ly + 4.0,
                escape(&s.name)
            );
        }
        o.push_str("</svg>\n");
        o
    }
}

/// Time series of a run for the figures, kept every `stride`-th tick (and always the last).
#[derive(Debug, Clone, Default)]
pub struct Recorder {
    stride: u64,
    /// Time, s.
    pub t: Vec<f64>,
    /// Θ̇ per tick, rad/s.
    pub qdot: Vec<[f64; 7]>,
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
        self.qdot.push(f.qdot);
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

/// The figures of a run (file name, SVG): joint rates, d̂ per obstacle with λ, clearance; with
/// `baseline` (the same run without avoidance) drawn dashed beside it.
pub fn run_figures(
    run: &Recorder,
    baseline: Option<&Recorder>,
    lambda: f64,
    title: &str,
) -> Vec<(String, String)> {
    let mut out = Vec::new();
    let joint_chart = |r: &Recorder, what: &str| Chart {
        title: format!("{title}: joint rates ({what})"),
        x_label: "t (s)".into(),
        y_label: "joint rate (deg/s)".into(),
        series: (0..7)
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
    };
    out.push((
        "joint_rates.svg".into(),
        joint_chart(run, "collision-free").to_svg(),
    ));
    if let Some(b) = baseline {
        out.push((
            "joint_rates_no_avoidance.svg".into(),
            joint_chart(b, "no avoidance").to_svg(),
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
        };
        out.push((format!("d_hat_{id}.svg"), chart.to_svg()));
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
    };
    out.push(("clearance.svg".into(), chart.to_svg()));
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
fn base_attitude_chart(run: &Recorder, baseline: Option<&Recorder>, title: &str) -> String {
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
    }
    .to_svg()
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
        run.qdot = vec![[0.0; 7]; 4];
        run.ids = vec!["far".into()];
        run.d_hat = vec![vec![3.0, 1e6, 2.0e6, 0.5]];
        run.clearance = vec![vec![1.0; 4]];
        let figures = run_figures(&run, None, 5.0, "test");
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
