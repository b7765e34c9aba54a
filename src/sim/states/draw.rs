//! `states.svg` drawn: the panels of [`super::State`]s in a grid under a title and a legend.
//!
//! # Projection (orthographic)
//! A view looks from azimuth a and elevation e (base frame, z up):
//!
//! ```text
//! v  = ( cos e cos a,  cos e sin a,  sin e)   toward the viewer (depth = p · v)
//! eₓ = (−sin a,        cos a,        0    )   screen right
//! e_y = (−sin e cos a, −sin e sin a,  cos e)   screen up;  eₓ × e_y = v
//! (x, y)_screen = s · (p · eₓ, p · e_y) + offset,  s px/m the same in every panel and view
//! ```
//!
//! # Obstacles: outlines of their true solids
//! Every solid here is convex (cuboid, cylinder, frustum, ellipsoid, superquadric with exponents
//! ≥ 2), so the outline of its projection is traced by support points:
//! `outline = { s_S(Rᵀ (cos φ eₓ + sin φ e_y)) : φ = 2πk/N }` (`geometry::Solid::support_point`,
//! R the solid's orientation). The drawn polygon is inscribed in the true outline with N =
//! [`OUTLINE_POINTS`]: exact at the vertices, inside it by at most r·(1 − cos(π/N)) ≈ 0.2 % of the
//! radius on round parts. Items are drawn far to near by the depth of their centres (painter's
//! order; obstacles are translucent, so an arm behind one still shows).
//!
//! # Scale and cropping
//! Each view's extent is the union over all panels of the arms (with their capsule radii), the
//! frames and the obstacles — the obstacles only within [`CROP_FACTOR`] × the arm's extent (its
//! largest side in any view; at least [`CROP_MIN_M`]) around the arm, so a far obstacle does not shrink the arm to a dot; what
//! lies beyond is cut at the view's edge, and a note says so. The layout (panel grid, legend rows)
//! is computed from conservative text widths (`sim::svg_text`): no text leaves the image.

use std::fmt::Write as _;

use nalgebra::{Point3, Vector3};

use super::{ObstacleSolids, Reason, Snapshot, State};
use crate::frames::Pose;
use crate::geometry::Solid;
use crate::sim::figures::{TextBox, capsule_note, escape};
use crate::sim::frame::ObstacleId;
use crate::sim::svg_text::{text_width_px, truncate_to, wrap_to};

/// Points on an obstacle primitive's outline.
pub const OUTLINE_POINTS: usize = 48;
/// Obstacles are drawn within this many times the arm's extent around it …
pub const CROP_FACTOR: f64 = 0.6;
/// … and at least this far, m.
pub const CROP_MIN_M: f64 = 0.5;

/// A fixed viewpoint.
#[derive(Debug, Clone, Copy)]
struct View {
    /// Its name in the SVG (`data-view`) and its label.
    key: &'static str,
    label: &'static str,
    ex: Vector3<f64>,
    ey: Vector3<f64>,
    v: Vector3<f64>,
}

impl View {
    /// The view from azimuth `a` and elevation `e` (degrees), see the module doc.
    fn new(key: &'static str, label: &'static str, a_deg: f64, e_deg: f64) -> Self {
        let (a, e) = (a_deg.to_radians(), e_deg.to_radians());
        // Exact at e = 90° (the top view): cos e would be 6e-17.
        let (se, ce) = if e_deg == 90.0 {
            (1.0, 0.0)
        } else {
            e.sin_cos()
        };
        let (sa, ca) = if a_deg == -90.0 {
            (-1.0, 0.0)
        } else {
            a.sin_cos()
        };
        Self {
            key,
            label,
            ex: Vector3::new(-sa, ca, 0.0),
            ey: Vector3::new(-se * ca, -se * sa, ce),
            v: Vector3::new(ce * ca, ce * sa, se),
        }
    }

    fn project(&self, p: &Point3<f64>) -> (f64, f64) {
        (p.coords.dot(&self.ex), p.coords.dot(&self.ey))
    }

    fn project_vector(&self, d: &Vector3<f64>) -> (f64, f64) {
        (d.dot(&self.ex), d.dot(&self.ey))
    }

    /// The outline of a convex solid at `pose_world_solid`, projected (m).
    fn outline(&self, solid: &Solid, pose_world_solid: &Pose) -> Vec<(f64, f64)> {
        (0..OUTLINE_POINTS)
            .map(|k| {
                let phi = std::f64::consts::TAU * k as f64 / OUTLINE_POINTS as f64;
                let d_world = self.ex * phi.cos() + self.ey * phi.sin();
                let d_solid = pose_world_solid.rotation.inverse_transform_vector(&d_world);
                let x_solid = solid.support_point(&d_solid);
                self.project(&(pose_world_solid * Point3::from(x_solid)))
            })
            .collect()
    }
}

/// The views of every panel: a three-quarter view and the view from above.
fn views() -> [View; 2] {
    [
        View::new("oblique", "azimuth −55°, elevation 25°", -55.0, 25.0),
        View::new("top", "from above (x right, y up)", -90.0, 90.0),
    ]
}

/// What `states.svg` draws.
#[derive(Debug, Clone)]
pub struct StatesFigure<'a> {
    /// The scenario's name.
    pub title: &'a str,
    /// Obstacle ids (the order of the snapshots' poses).
    pub ids: &'a [ObstacleId],
    /// The obstacles' solids.
    pub solids: &'a [ObstacleSolids],
    /// Capsule radius of each link segment, m.
    pub link_radii: Vec<f64>,
    /// The panels.
    pub states: &'a [State],
    /// The run without avoidance at the same ticks (with `--compare`).
    pub baseline: Option<&'a [Snapshot]>,
    /// Whether the run avoids (the legend says "with avoidance" or not).
    pub avoidance: bool,
    /// `planner.clearance_range`, m: clearances at or above it are broad-phase lower bounds
    /// (written "≥").
    pub clearance_range: f64,
}

const FONT: f64 = 12.0;
const MARGIN: f64 = 10.0;
/// A view's content fits this box at the common scale, px.
const VIEW_MAX: f64 = 250.0;
/// Room around a view's content (triads, strokes), px.
const VIEW_PAD: f64 = TRIAD_PX + 4.0;
const VIEW_GAP: f64 = 10.0;
const PANEL_GAP: f64 = 18.0;
const LINE: f64 = 14.0;
/// The image is at most this wide (panels wrap into rows), px.
const MAX_WIDTH: f64 = 1400.0;
const MIN_WIDTH: f64 = 640.0;
/// Axis triads, px.
const TRIAD_PX: f64 = 18.0;
/// Least drawn link width, px (capsules of radius 0 are segments).
const MIN_LINK_PX: f64 = 3.0;
/// Obstacle legend entries at most; then "+ n more".
const MAX_OBSTACLE_ENTRIES: usize = 10;

/// Obstacle colours (none close to the arm's grey or the axes' red, green and blue).
const OBSTACLE_COLORS: [&str; 7] = [
    "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#bcbd22", "#17becf", "#c49c94",
];
const AXIS_COLORS: [&str; 3] = ["#e41a1c", "#4daf4a", "#377eb8"];
const ARM_COLOR: &str = "#222222";
const BASELINE_COLOR: &str = "#9a9a9a";

/// A text writer that records each text's box.
struct Doc {
    o: String,
    boxes: Vec<TextBox>,
}

impl Doc {
    fn text(&mut self, x: f64, y: f64, anchor: &str, size: f64, class: &str, s: &str) {
        self.boxes.push(TextBox::of(x, y, anchor, size, s));
        let _ = writeln!(
            self.o,
            r#"<text class="{class}" x="{x:.1}" y="{y:.1}" text-anchor="{anchor}" font-size="{size}">{}</text>"#,
            escape(s)
        );
    }
}

/// A 2-D box, m or px.
#[derive(Debug, Clone, Copy)]
struct Bounds {
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Bounds {
    const EMPTY: Bounds = Bounds {
        x0: f64::INFINITY,
        x1: f64::NEG_INFINITY,
        y0: f64::INFINITY,
        y1: f64::NEG_INFINITY,
    };
    fn add(&mut self, (x, y): (f64, f64), r: f64) {
        if x.is_finite() && y.is_finite() {
            self.x0 = self.x0.min(x - r);
            self.x1 = self.x1.max(x + r);
            self.y0 = self.y0.min(y - r);
            self.y1 = self.y1.max(y + r);
        }
    }
    fn is_empty(&self) -> bool {
        !(self.x0 <= self.x1 && self.y0 <= self.y1)
    }
    fn union(&self, o: &Bounds) -> Bounds {
        Bounds {
            x0: self.x0.min(o.x0),
            x1: self.x1.max(o.x1),
            y0: self.y0.min(o.y0),
            y1: self.y1.max(o.y1),
        }
    }
    fn intersect(&self, o: &Bounds) -> Bounds {
        Bounds {
            x0: self.x0.max(o.x0),
            x1: self.x1.min(o.x1),
            y0: self.y0.max(o.y0),
            y1: self.y1.min(o.y1),
        }
    }
    fn contains(&self, o: &Bounds) -> bool {
        o.is_empty()
            || (self.x0 <= o.x0 + 1e-9
                && o.x1 <= self.x1 + 1e-9
                && self.y0 <= o.y0 + 1e-9
                && o.y1 <= self.y1 + 1e-9)
    }
    fn grown(&self, m: f64) -> Bounds {
        Bounds {
            x0: self.x0 - m,
            x1: self.x1 + m,
            y0: self.y0 - m,
            y1: self.y1 + m,
        }
    }
}

/// One thing drawn in a view, in painter's order by `depth`.
struct Item {
    depth: f64,
    svg: String,
}

fn fmt_m(d: f64) -> String {
    // "-0.000" reads as a contact that is not one.
    let s = format!("{d:.3}");
    if s == "-0.000" { "0.000".into() } else { s }
}

impl StatesFigure<'_> {
    /// The capsule radius of link segment `j`; for a link point past the last segment (the
    /// tool), the last segment's.
    fn link_radius(&self, j: usize) -> f64 {
        let last = self.link_radii.len().saturating_sub(1);
        self.link_radii.get(j.min(last)).copied().unwrap_or(0.0)
    }

    /// The SVG document.
    pub fn to_svg(&self) -> String {
        self.render().0
    }

    /// The arms of panel `k`: the run without avoidance first (drawn under the run's where they
    /// coincide), then the run's; `true` marks the former.
    fn arms(&self, k: usize) -> impl Iterator<Item = (&Snapshot, bool)> {
        let base = self
            .baseline
            .and_then(|b| b.iter().find(|s| s.step == self.states[k].snapshot.step));
        base.map(|b| (b, true))
            .into_iter()
            .chain(std::iter::once((&self.states[k].snapshot, false)))
    }

    /// The world poses of every solid of every obstacle at a snapshot: (obstacle, solid, pose).
    fn placed<'s>(&'s self, s: &'s Snapshot) -> impl Iterator<Item = (usize, &'s Solid, Pose)> {
        s.pose_obstacles
            .iter()
            .enumerate()
            .filter_map(move |(i, pose)| {
                let pose = (*pose)?;
                let id = self.ids.get(i)?;
                let solids = self.solids.iter().find(|o| &o.id == id)?;
                Some(
                    solids
                        .solids
                        .iter()
                        .map(move |(solid, p)| (i, solid, pose * p)),
                )
            })
            .flatten()
    }

    /// The SVG document and the boxes of its text.
    pub fn render(&self) -> (String, Vec<TextBox>) {
        let views = views();
        // Extents per view (m): the arms and frames, and the obstacles near them.
        let mut arm_b = [Bounds::EMPTY; 2];
        let mut obstacle_b = [Bounds::EMPTY; 2];
        for k in 0..self.states.len() {
            for (s, _) in self.arms(k) {
                for (vi, view) in views.iter().enumerate() {
                    for (j, p) in s.link_points.iter().enumerate() {
                        let r = self.link_radius(j);
                        arm_b[vi].add(view.project(p), r);
                    }
                    arm_b[vi].add(view.project(&s.pose_ee.translation.vector.into()), 0.0);
                    arm_b[vi].add(view.project(&s.pose_target.translation.vector.into()), 0.0);
                }
            }
            for (_, solid, pose) in self.placed(&self.states[k].snapshot) {
                for (vi, view) in views.iter().enumerate() {
                    for p in view.outline(solid, &pose) {
                        obstacle_b[vi].add(p, 0.0);
                    }
                }
            }
        }
        let mut extent = [Bounds::EMPTY; 2];
        let mut cropped = false;
        // The arm's extent: its largest side in any view (a vertical arm is small from above).
        let size = arm_b
            .iter()
            .filter(|b| !b.is_empty())
            .map(|b| (b.x1 - b.x0).max(b.y1 - b.y0))
            .fold(0.0, f64::max);
        for vi in 0..2 {
            let arm = if arm_b[vi].is_empty() {
                Bounds {
                    x0: -0.5,
                    x1: 0.5,
                    y0: -0.5,
                    y1: 0.5,
                }
            } else {
                arm_b[vi]
            };
            let crop = arm.grown((CROP_FACTOR * size).max(CROP_MIN_M));
            let near = obstacle_b[vi].intersect(&crop);
            cropped |= !crop.contains(&obstacle_b[vi]);
            extent[vi] = if near.is_empty() {
                arm
            } else {
                arm.union(&near)
            };
        }
        let scale = extent
            .iter()
            .map(|b| {
                let (w, h) = ((b.x1 - b.x0).max(1e-6), (b.y1 - b.y0).max(1e-6));
                (VIEW_MAX / w).min(VIEW_MAX / h)
            })
            .fold(f64::INFINITY, f64::min);
        let view_size: Vec<(f64, f64)> = extent
            .iter()
            .map(|b| {
                (
                    (b.x1 - b.x0) * scale + 2.0 * VIEW_PAD,
                    (b.y1 - b.y0) * scale + 2.0 * VIEW_PAD,
                )
            })
            .collect();
        let title_lines = if self.baseline.is_some() { 3 } else { 2 };
        let panel_w = view_size[0].0 + VIEW_GAP + view_size[1].0;
        let panel_h = LINE * title_lines as f64 + 4.0 + LINE + view_size[0].1.max(view_size[1].1);
        let n = self.states.len().max(1);
        let cols = (((MAX_WIDTH - 2.0 * MARGIN + PANEL_GAP) / (panel_w + PANEL_GAP)).floor()
            as usize)
            .clamp(1, n);
        let rows = n.div_ceil(cols);
        let width = (cols as f64 * (panel_w + PANEL_GAP) - PANEL_GAP + 2.0 * MARGIN)
            .max(MIN_WIDTH)
            .ceil();
        let room = width - 2.0 * MARGIN;

        // Header: title, notes, legend (rows of entries that wrap at the image's width).
        let mut doc = Doc {
            o: String::new(),
            boxes: Vec::new(),
        };
        let mut header = String::new();
        let title = truncate_to(&format!("{}: typical states", self.title), 15.0, room);
        let mut y = MARGIN + 15.0;
        let mut head = Doc {
            o: String::new(),
            boxes: Vec::new(),
        };
        head.text(width / 2.0, y, "middle", 15.0, "title", &title);
        let mut notes = vec![
            "orthographic views at one scale; links drawn as their capsules (at least 3 px \
             wide), obstacles as the outlines of their true solids"
                .to_string(),
            // The clearances in the panel titles are to these capsules, as in clearance.svg.
            capsule_note(&self.link_radii),
        ];
        if cropped {
            notes.push(format!(
                "obstacles farther than {CROP_FACTOR} × the arm's extent from it are cut at the view's edge"
            ));
        }
        for line in notes.iter().flat_map(|n| wrap_to(n, 11.0, room, 3)) {
            y += LINE;
            head.text(width / 2.0, y, "middle", 11.0, "note", &line);
        }
        y += 8.0;
        let mut entries: Vec<(String, String)> = Vec::new();
        let arm_name = if self.avoidance {
            "arm, with avoidance"
        } else {
            "arm"
        };
        entries.push((
            format!(
                r#"<line x1="0" y1="0" x2="22" y2="0" stroke="{ARM_COLOR}" stroke-width="4" stroke-linecap="round"/>"#
            ),
            arm_name.into(),
        ));
        if self.baseline.is_some() {
            entries.push((
                format!(
                    r#"<line x1="0" y1="0" x2="22" y2="0" stroke="{BASELINE_COLOR}" stroke-width="4" stroke-dasharray="5 4"/>"#
                ),
                "arm, no avoidance".into(),
            ));
        }
        entries.push((
            format!(
                r#"<circle cx="11" cy="0" r="3.5" fill="white" stroke="{ARM_COLOR}" stroke-width="1.5"/>"#
            ),
            "joints (O S E1 E2 W T)".into(),
        ));
        entries.push((triad_swatch(false), "end-effector frame (x y z)".into()));
        entries.push((triad_swatch(true), "target frame".into()));
        for (i, id) in self.ids.iter().enumerate().take(MAX_OBSTACLE_ENTRIES) {
            let c = OBSTACLE_COLORS[i % OBSTACLE_COLORS.len()];
            entries.push((
                format!(
                    r#"<rect x="3" y="-6" width="16" height="12" fill="{c}" fill-opacity="0.35" stroke="{c}"/>"#
                ),
                id.to_string(),
            ));
        }
        if self.ids.len() > MAX_OBSTACLE_ENTRIES {
            entries.push((
                String::new(),
                format!("+ {} more obstacles", self.ids.len() - MAX_OBSTACLE_ENTRIES),
            ));
        }
        let mut x = MARGIN;
        y += LINE;
        for (swatch, name) in &entries {
            let name = truncate_to(name, FONT, room - 28.0);
            let w = 28.0 + text_width_px(&name, FONT);
            if x > MARGIN && x + w > width - MARGIN {
                x = MARGIN;
                y += LINE + 4.0;
            }
            let _ = writeln!(
                header,
                r#"<g class="legend-swatch" transform="translate({x:.1} {:.1})">{swatch}</g>"#,
                y - 4.0
            );
            head.text(x + 28.0, y, "start", FONT, "legend", &name);
            x += w + 18.0;
        }
        let top = y + 12.0;
        let height = (top + rows as f64 * (panel_h + PANEL_GAP) - PANEL_GAP + MARGIN).ceil();

        let _ = writeln!(
            doc.o,
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" font-family="sans-serif" font-size="{FONT}">"#
        );
        let _ = writeln!(
            doc.o,
            r#"<rect width="{width}" height="{height}" fill="white"/>"#
        );
        doc.o.push_str(&head.o);
        doc.o.push_str(&header);
        doc.boxes.extend(head.boxes);

        for (k, state) in self.states.iter().enumerate() {
            let (col, row) = (k % cols, k / cols);
            let px = MARGIN + col as f64 * (panel_w + PANEL_GAP);
            let py = top + row as f64 * (panel_h + PANEL_GAP);
            self.panel(
                &mut doc,
                k,
                state,
                px,
                py,
                panel_w,
                title_lines,
                &views,
                &extent,
                &view_size,
                scale,
            );
        }
        doc.o.push_str("</svg>\n");
        (doc.o, doc.boxes)
    }

    /// Panel `k` with its top-left corner at (px, py).
    #[allow(clippy::too_many_arguments)]
    fn panel(
        &self,
        doc: &mut Doc,
        k: usize,
        state: &State,
        px: f64,
        py: f64,
        panel_w: f64,
        title_lines: usize,
        views: &[View; 2],
        extent: &[Bounds; 2],
        view_size: &[(f64, f64)],
        scale: f64,
    ) {
        let s = &state.snapshot;
        let _ = writeln!(
            doc.o,
            r#"<g id="state-{k}" class="state" data-t="{}" data-step="{}" data-x="{px:.1}" data-y="{py:.1}" data-w="{panel_w:.1}">"#,
            s.t, s.step
        );
        let why: Vec<String> = state
            .reasons
            .iter()
            .map(|r| match r {
                Reason::Requested(t) => format!("asked for {t} s"),
                Reason::Start => "start".into(),
                Reason::End => "end".into(),
                Reason::Closest(v) => {
                    let names: Vec<&str> = v
                        .iter()
                        .filter_map(|i| self.ids.get(*i).map(|id| id.as_str()))
                        .collect();
                    format!("closest approach of {}", names.join(", "))
                }
            })
            .collect();
        let mut lines = vec![format!("t = {:.2} s — {}", s.t, why.join("; "))];
        let least = |s: &Snapshot, what: &str| match &s.least {
            Some((i, d, link)) => format!(
                "{what}least clearance {}{} m ({}, {link})",
                if *d >= self.clearance_range {
                    "≥ "
                } else {
                    ""
                },
                fmt_m(*d),
                self.ids.get(*i).map_or("?", |id| id.as_str())
            ),
            None => format!("{what}no obstacles"),
        };
        lines.push(least(s, ""));
        if title_lines == 3 {
            let base = self
                .baseline
                .and_then(|b| b.iter().find(|b| b.step == s.step));
            lines.push(match base {
                Some(b) => least(b, "no avoidance: "),
                None => "no avoidance: not recorded".into(),
            });
        }
        for (i, line) in lines.iter().enumerate() {
            let size = if i == 0 { FONT } else { 11.0 };
            let line = truncate_to(line, size, panel_w);
            let class = if i == 0 { "state-title" } else { "state-note" };
            doc.text(
                px,
                py + LINE * (i + 1) as f64 - 2.0,
                "start",
                size,
                class,
                &line,
            );
        }
        let vy = py + LINE * title_lines as f64 + 4.0 + LINE;
        let mut vx = px;
        for (vi, view) in views.iter().enumerate() {
            let (w, h) = view_size[vi];
            let label = truncate_to(view.label, 10.0, w);
            doc.text(vx, vy - 4.0, "start", 10.0, "view-label", &label);
            let b = &extent[vi];
            // Screen: x = vx + pad + (u − x0)·s, y = vy + pad + (y1 − v)·s.
            let sx = |u: f64| vx + VIEW_PAD + (u - b.x0) * scale;
            let sy = |v: f64| vy + VIEW_PAD + (b.y1 - v) * scale;
            let clip = format!("clip-{k}-{}", view.key);
            let _ = writeln!(
                doc.o,
                r##"<g class="view" data-view="{}" data-x="{vx:.1}" data-y="{vy:.1}" data-w="{w:.1}" data-h="{h:.1}"><clipPath id="{clip}"><rect x="{vx:.1}" y="{vy:.1}" width="{w:.1}" height="{h:.1}"/></clipPath><rect x="{vx:.1}" y="{vy:.1}" width="{w:.1}" height="{h:.1}" fill="#fafafa" stroke="#cccccc"/>"##,
                view.key
            );
            let _ = writeln!(doc.o, r#"<g clip-path="url(#{clip})">"#);
            let mut items: Vec<Item> = Vec::new();
            for (i, solid, pose) in self.placed(s) {
                let c = OBSTACLE_COLORS[i % OBSTACLE_COLORS.len()];
                let outline = view.outline(solid, &pose);
                let mut box_m = Bounds::EMPTY;
                for p in &outline {
                    box_m.add(*p, 0.0);
                }
                // Wholly beyond the view (cropped): nothing to draw, no bytes to write.
                let pad = VIEW_PAD / scale;
                if box_m.intersect(&b.grown(pad)).is_empty() {
                    continue;
                }
                let mut pts = String::new();
                let mut last = String::new();
                for (u, v) in outline {
                    let p = format!("{:.1},{:.1}", sx(u), sy(v));
                    if p != last {
                        pts.push_str(&p);
                        pts.push(' ');
                        last = p;
                    }
                }
                let id = self.ids.get(i).map_or("", |id| id.as_str());
                items.push(Item {
                    depth: pose.translation.vector.dot(&view.v),
                    svg: format!(
                        r#"<polygon class="obstacle" data-obstacle="{}" points="{}" fill="{c}" fill-opacity="0.35" stroke="{c}" stroke-width="1.5" stroke-linejoin="round"/>"#,
                        escape(id),
                        pts.trim_end()
                    ),
                });
            }
            for (arm, baseline) in self.arms(k) {
                let (color, class, dash, joint_fill) = if baseline {
                    (
                        BASELINE_COLOR,
                        "link no-avoidance",
                        r#" stroke-dasharray="6 5""#,
                        "#eeeeee",
                    )
                } else {
                    (ARM_COLOR, "link", "", "white")
                };
                let joint_class = if baseline {
                    "joint no-avoidance"
                } else {
                    "joint"
                };
                for (j, pair) in arm.link_points.windows(2).enumerate() {
                    let (a, b2) = (view.project(&pair[0]), view.project(&pair[1]));
                    let width = (2.0 * self.link_radius(j) * scale).max(MIN_LINK_PX);
                    let mut svg = format!(
                        r#"<line class="{class}" data-link="{j}" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="{color}" stroke-width="{width:.1}" stroke-linecap="round"{dash}/>"#,
                        sx(a.0),
                        sy(a.1),
                        sx(b2.0),
                        sy(b2.1)
                    );
                    let ends = if j + 2 == arm.link_points.len() {
                        vec![a, b2]
                    } else {
                        vec![a]
                    };
                    for (u, v) in ends {
                        let _ = write!(
                            svg,
                            r#"<circle class="{joint_class}" cx="{:.1}" cy="{:.1}" r="3.5" fill="{joint_fill}" stroke="{color}" stroke-width="1.5"/>"#,
                            sx(u),
                            sy(v)
                        );
                    }
                    let mid = nalgebra::center(&pair[0], &pair[1]);
                    items.push(Item {
                        depth: mid.coords.dot(&view.v),
                        svg,
                    });
                }
            }
            // Far to near; ties in the order made (deterministic).
            items.sort_by(|a, b| a.depth.total_cmp(&b.depth));
            for item in &items {
                doc.o.push_str(&item.svg);
                doc.o.push('\n');
            }
            // Frames on top: the target's thin and dashed, the end-effector's (each run's) bold.
            let triad = |pose: &Pose, class: &str, target: bool, grey: bool| {
                let o = view.project(&pose.translation.vector.into());
                let (ox, oy) = (sx(o.0), sy(o.1));
                let mut g = format!(r#"<g class="{class}">"#);
                for (axis, c) in AXIS_COLORS.iter().enumerate() {
                    let d = pose.rotation * Vector3::ith(axis, 1.0);
                    let (u, v) = view.project_vector(&d);
                    let c = if grey { BASELINE_COLOR } else { c };
                    let (w, dash) = if target {
                        (1.2, r#" stroke-dasharray="3 2""#)
                    } else {
                        (2.2, "")
                    };
                    let _ = write!(
                        g,
                        r#"<line x1="{ox:.1}" y1="{oy:.1}" x2="{:.1}" y2="{:.1}" stroke="{c}" stroke-width="{w}"{dash}/>"#,
                        ox + TRIAD_PX * u,
                        oy - TRIAD_PX * v
                    );
                }
                if target {
                    let _ = write!(
                        g,
                        r##"<circle cx="{ox:.1}" cy="{oy:.1}" r="3" fill="none" stroke="#777777"/>"##
                    );
                }
                g.push_str("</g>");
                g
            };
            doc.o
                .push_str(&triad(&s.pose_target, "target-frame", true, false));
            doc.o.push('\n');
            for (arm, baseline) in self.arms(k) {
                let class = if baseline {
                    "ee-frame no-avoidance"
                } else {
                    "ee-frame"
                };
                doc.o.push_str(&triad(&arm.pose_ee, class, false, baseline));
                doc.o.push('\n');
            }
            doc.o.push_str("</g></g>\n");
            vx += w + VIEW_GAP;
        }
        doc.o.push_str("</g>\n");
    }
}

/// A legend swatch of an axis triad (the target's thin and dashed).
fn triad_swatch(target: bool) -> String {
    let (w, dash) = if target {
        (1.2, r#" stroke-dasharray="3 2""#)
    } else {
        (2.2, "")
    };
    let ends = [(12.0, 0.0), (-5.0, 5.0), (0.0, -8.0)];
    let mut s = String::new();
    for ((dx, dy), c) in ends.iter().zip(AXIS_COLORS) {
        let _ = write!(
            s,
            r#"<line x1="8" y1="2" x2="{}" y2="{}" stroke="{c}" stroke-width="{w}"{dash}/>"#,
            8.0 + dx,
            2.0 + dy
        );
    }
    s
}

#[cfg(test)]
mod tests {
    use nalgebra::Isometry3;

    use super::*;
    use crate::sim::frame::Label;

    #[test]
    fn views_are_right_handed_and_the_top_view_looks_down() {
        for v in views() {
            assert!((v.ex.cross(&v.ey) - v.v).norm() < 1e-12, "{}", v.key);
            assert!((v.ex.norm() - 1.0).abs() < 1e-12 && v.ex.dot(&v.ey).abs() < 1e-12);
        }
        let top = views()[1];
        assert_eq!(
            (top.ex, top.ey, top.v),
            (Vector3::x(), Vector3::y(), Vector3::z())
        );
    }

    #[test]
    fn outlines_touch_the_solids_extent() {
        // A unit ball seen from anywhere: every outline point at distance 1 from the centre's image.
        let top = views()[1];
        let pose = Isometry3::translation(1.0, 2.0, 3.0);
        let ball = Solid::Ball { radius: 1.0 };
        for (x, y) in top.outline(&ball, &pose) {
            assert!(((x - 1.0).hypot(y - 2.0) - 1.0).abs() < 1e-12);
        }
        // A cuboid from above: its outline's extremes are its half extents.
        let cuboid = Solid::Cuboid {
            half_extents: Vector3::new(0.5, 0.25, 2.0),
        };
        let pts = top.outline(&cuboid, &Isometry3::identity());
        let max_x = pts.iter().map(|p| p.0).fold(f64::MIN, f64::max);
        let max_y = pts.iter().map(|p| p.1).fold(f64::MIN, f64::max);
        assert!((max_x - 0.5).abs() < 1e-12 && (max_y - 0.25).abs() < 1e-12);
    }

    fn snapshot(step: u64, shift: f64) -> Snapshot {
        Snapshot {
            t: step as f64 * 0.1,
            step,
            link_points: (0..6)
                .map(|i| Point3::new(shift, 0.2 * i as f64, 0.8 * i as f64))
                .collect(),
            pose_ee: Isometry3::translation(shift, 1.0, 4.0),
            pose_target: Isometry3::translation(shift + 0.1, 1.0, 4.0),
            pose_obstacles: vec![Some(Isometry3::translation(1.5, 1.0, 2.0 + shift))],
            least: Some((0, 0.25 - shift, Label::from("S-E1"))),
        }
    }

    fn figure_svg(
        ids: &[ObstacleId],
        states: &[State],
        baseline: Option<&[Snapshot]>,
    ) -> (String, Vec<TextBox>) {
        let solids: Vec<ObstacleSolids> = ids
            .iter()
            .map(|id| ObstacleSolids {
                id: id.clone(),
                solids: vec![(Solid::Ball { radius: 0.4 }, Isometry3::identity())],
            })
            .collect();
        StatesFigure {
            title: "test",
            ids,
            solids: &solids,
            link_radii: vec![0.1; 5],
            states,
            baseline,
            avoidance: true,
            clearance_range: 2.0,
        }
        .render()
    }

    #[test]
    fn every_panel_has_its_arm_and_obstacles_and_text_stays_inside() {
        let long =
            "an_obstacle_with_a_very_long_identifier_that_goes_on_and_on_0123456".to_string();
        for ids in [
            vec![ObstacleId::from("sphere")],
            vec![ObstacleId::from(long.as_str()); 14],
        ] {
            let states: Vec<State> = (0..5)
                .map(|k| State {
                    snapshot: {
                        let mut s = snapshot(k * 10, 0.1 * k as f64);
                        s.pose_obstacles = vec![s.pose_obstacles[0]; ids.len()];
                        s
                    },
                    reasons: vec![Reason::Closest((0..ids.len()).collect())],
                })
                .collect();
            let baseline: Vec<Snapshot> = states
                .iter()
                .map(|s| snapshot(s.snapshot.step, 0.3))
                .collect();
            let (svg, boxes) = figure_svg(&ids, &states, Some(&baseline));
            let (w, h) = size(&svg);
            for b in &boxes {
                assert!(
                    b.x0 >= 0.0 && b.x1 <= w && b.y0 >= 0.0 && b.y1 <= h,
                    "{b:?} beyond {w}×{h}"
                );
            }
            assert_eq!(svg.matches("<text").count(), boxes.len());
            for k in 0..states.len() {
                let panel = panel_text(&svg, k);
                // Two views, each with 5 links, 6 joints of each arm, every obstacle, both frames.
                assert_eq!(panel.matches(r#"class="link""#).count(), 10);
                assert_eq!(panel.matches(r#"class="link no-avoidance""#).count(), 10);
                assert_eq!(panel.matches(r#"class="joint""#).count(), 12);
                assert_eq!(panel.matches(r#"class="obstacle""#).count(), 2 * ids.len());
                assert_eq!(panel.matches(r#"class="ee-frame""#).count(), 2);
                assert_eq!(panel.matches(r#"class="target-frame""#).count(), 2);
            }
            // The panel titles' clearances are to the capsules, and the header says of which radius.
            assert!(svg.contains("clearance to the link capsules of radius 0.1 m"));
            // Deterministic.
            assert_eq!(svg, figure_svg(&ids, &states, Some(&baseline)).0);
            assert!(!svg.contains("NaN") && !svg.contains("inf"));
        }
    }

    fn size(svg: &str) -> (f64, f64) {
        let attr = |name: &str| -> f64 {
            let start = svg.find(&format!(r#"{name}=""#)).unwrap() + name.len() + 2;
            svg[start..start + svg[start..].find('"').unwrap()]
                .parse()
                .unwrap()
        };
        (attr("width"), attr("height"))
    }

    fn panel_text(svg: &str, k: usize) -> &str {
        let start = svg.find(&format!(r#"<g id="state-{k}""#)).unwrap();
        let end = svg[start + 1..]
            .find(r#"<g id="state-"#)
            .map_or(svg.len(), |e| start + 1 + e);
        &svg[start..end]
    }

    #[test]
    fn a_far_obstacle_is_cut_and_said_so_and_no_obstacles_is_fine() {
        let ids = [ObstacleId::from("near"), ObstacleId::from("far")];
        let mut state = State {
            snapshot: snapshot(0, 0.0),
            reasons: vec![Reason::Start, Reason::End],
        };
        state.snapshot.pose_obstacles = vec![
            Some(Isometry3::translation(1.5, 1.0, 2.0)),
            Some(Isometry3::translation(500.0, 0.0, 0.0)),
        ];
        let (svg, _) = figure_svg(&ids, std::slice::from_ref(&state), None);
        assert!(
            svg.contains("are cut at the view&#39;s edge")
                || svg.contains("cut at the view's edge")
        );
        assert_eq!(svg.matches(r#"data-obstacle="near""#).count(), 2);
        assert_eq!(
            svg.matches(r#"data-obstacle="far""#).count(),
            0,
            "wholly beyond the view"
        );
        assert!(svg.contains("t = 0.00 s — start; end"), "{svg}");
        // The arm's scale is the arm's, not 500 m's: the links are long on screen.
        let (w, _) = size(&svg);
        assert!(w < 1400.0);
        // No obstacles at all.
        state.snapshot.pose_obstacles.clear();
        state.snapshot.least = None;
        let (svg, _) = figure_svg(&[], std::slice::from_ref(&state), None);
        assert!(
            svg.contains("no obstacles") && !svg.contains("cut at"),
            "{svg}"
        );
        assert_eq!(svg.matches(r#"class="link""#).count(), 10);
    }
}
