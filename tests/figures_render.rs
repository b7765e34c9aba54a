//! Every figure of a `simulate --compare` run as librsvg draws it (`rsvg-convert`, Debian's
//! `librsvg2-bin`): it renders without error, and nothing is drawn outside the 800 × 450 image —
//! text that a viewer would cut at the edge, as the legend "sphere, no avoidance" was.
//!
//! How "nothing outside" is checked without decoding PNGs: each strip beyond an edge (right,
//! left, above, below) is rendered on its own, by moving the viewBox there, and must give the
//! same bytes as an empty SVG of the strip's size — a fully transparent image — because the
//! figure's white background covers only the image itself. And inside: in the decoded PNG of
//! each chart, the 4 px along the right edge, where the legend ends, are white.
//!
//! `states.svg` (the arm and the obstacles at chosen moments) is checked in its rendered pixels too:
//! every view of every panel has the arm's dark strokes and each obstacle's outline colour inside
//! its box (the PNG is decoded here: zlib via flate2, the five PNG row filters by hand).
//!
//! Without rsvg-convert the tests are skipped, unless `NULLSPACE_REQUIRE_RSVG` is set (CI sets it).

use std::path::{Path, PathBuf};
use std::process::Command;

fn temp(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("nullspace-render-{}-{name}", std::process::id()))
}

/// Whether rsvg-convert runs (a skip is reported; a required one missing fails).
fn have_rsvg() -> bool {
    let ok = Command::new("rsvg-convert")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !ok {
        assert!(
            std::env::var_os("NULLSPACE_REQUIRE_RSVG").is_none(),
            "rsvg-convert is required (apt-get install librsvg2-bin)"
        );
        eprintln!("skipped: no rsvg-convert (apt-get install librsvg2-bin)");
    }
    ok
}

/// The PNG that rsvg-convert makes of `svg`; panics with its stderr if it fails or complains.
fn render(svg: &str, png: &Path, what: &str) -> Vec<u8> {
    let src = png.with_extension("svg");
    std::fs::write(&src, svg).unwrap();
    let o = Command::new("rsvg-convert")
        .arg(&src)
        .arg("-o")
        .arg(png)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && stderr.trim().is_empty(),
        "{what}: {stderr}"
    );
    std::fs::read(png).unwrap()
}

#[test]
fn every_figure_of_a_compared_run_renders_within_its_image() {
    if !have_rsvg() {
        return;
    }
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/api/examples/stress-crossing.json"
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example).unwrap()).unwrap();
    v["duration"] = 2.0.into();
    // A long id as well: its legend entries ("…, no avoidance") must wrap, not run off.
    v["obstacles"][1]["id"] = "hybrid_obstacle_with_a_rather_long_identifier".into();
    let file = temp("scenario.json");
    std::fs::write(&file, v.to_string()).unwrap();
    let out = temp("out");
    let status = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["simulate", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--compare", "--quiet"])
        .status()
        .unwrap();
    assert!(status.success());

    let mut figures: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "svg"))
        .collect();
    figures.sort();
    let names: Vec<String> = figures
        .iter()
        .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "clearance.svg",
            "d_hat_hybrid_obstacle_with_a_rather_long_identifier.svg",
            "d_hat_sphere.svg",
            "joint_rates.svg",
            "joint_rates_no_avoidance.svg",
            "states.svg",
        ]
    );
    let work = temp("png");
    std::fs::create_dir_all(&work).unwrap();
    for (path, name) in figures.iter().zip(&names) {
        let svg = std::fs::read_to_string(path).unwrap();
        let (w, h) = svg_size(&svg);
        let root = format!(r#"width="{w}" height="{h}" viewBox="0 0 {w} {h}""#);
        if name != "states.svg" {
            assert_eq!((w, h), (800, 450), "{name}: not an 800 × 450 figure");
        }
        // Strips beyond each edge: (name, viewBox x, y, width, height).
        let strips = [
            ("right", w, 0, 600, h),
            ("left", -600, 0, 600, h),
            ("above", 0, -300, w, 300),
            ("below", 0, h, w, 300),
        ];
        let whole = decode_png(&render(&svg, &work.join("whole.png"), name));
        if name != "states.svg" {
            // The legend's ink (and every other's) ends short of the right edge: the 4 px
            // strip along it is background. (Before, "sphere, no avoidanc…" ran into it.)
            let strip = (w as f64 - 4.0, 0.0, 4.0, h as f64);
            let inked = whole.count(strip, |p| p != [255, 255, 255]);
            assert_eq!(
                inked, 0,
                "{name}: {inked} pixels inked along the right edge"
            );
        }
        // Both figures that report clearances say to which capsules (the example's radius 0).
        if name == "clearance.svg" || name == "states.svg" {
            assert!(
                svg.contains("clearance to the link capsules of radius 0 m"),
                "{name}: no capsule radius"
            );
        }
        for (edge, x, y, w, h) in strips {
            let moved = svg.replacen(
                &root,
                &format!(r#"width="{w}" height="{h}" viewBox="{x} {y} {w} {h}""#),
                1,
            );
            let beyond = render(&moved, &work.join("beyond.png"), name);
            let empty = render(
                &format!(r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}"/>"#),
                &work.join("empty.png"),
                "an empty image",
            );
            assert!(
                beyond == empty,
                "{name}: something is drawn {edge} of the image (text cut at its edge?)"
            );
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&work);
    let _ = std::fs::remove_file(&file);
}

/// The image's size from the root element's `width` and `height`, px.
fn svg_size(svg: &str) -> (i64, i64) {
    (
        attr(svg, "width").parse().unwrap(),
        attr(svg, "height").parse().unwrap(),
    )
}

/// The value of the first `name="…"` in `s`.
fn attr<'a>(s: &'a str, name: &str) -> &'a str {
    let key = format!(r#" {name}=""#);
    let start = s.find(&key).unwrap_or_else(|| panic!("no {name} in {s}")) + key.len();
    &s[start..start + s[start..].find('"').unwrap()]
}

/// A decoded 8-bit RGB or RGBA PNG (what rsvg-convert writes): width, height, RGB per pixel.
struct Image {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
}

/// Decodes a non-interlaced 8-bit RGB/RGBA PNG.
fn decode_png(bytes: &[u8]) -> Image {
    use std::io::Read;
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "not a PNG");
    let (mut width, mut height, mut channels) = (0, 0, 0);
    let mut idat = Vec::new();
    let mut at = 8;
    while at + 8 <= bytes.len() {
        let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
        let kind = &bytes[at + 4..at + 8];
        let data = &bytes[at + 8..at + 8 + len];
        match kind {
            b"IHDR" => {
                width = u32::from_be_bytes(data[0..4].try_into().unwrap()) as usize;
                height = u32::from_be_bytes(data[4..8].try_into().unwrap()) as usize;
                assert_eq!(data[8], 8, "bit depth");
                channels = match data[9] {
                    2 => 3,
                    6 => 4,
                    t => panic!("PNG colour type {t}"),
                };
                assert_eq!(data[12], 0, "interlaced PNG");
            }
            b"IDAT" => idat.extend_from_slice(data),
            _ => {}
        }
        at += 12 + len;
    }
    let mut raw = Vec::new();
    flate2::read::ZlibDecoder::new(&idat[..])
        .read_to_end(&mut raw)
        .unwrap();
    let stride = width * channels;
    assert_eq!(raw.len(), height * (stride + 1), "PNG data size");
    let mut px = vec![0u8; height * stride];
    for y in 0..height {
        let filter = raw[y * (stride + 1)];
        let line = &raw[y * (stride + 1) + 1..(y + 1) * (stride + 1)];
        for x in 0..stride {
            let a = if x >= channels {
                px[y * stride + x - channels]
            } else {
                0
            };
            let b = if y > 0 { px[(y - 1) * stride + x] } else { 0 };
            let c = if x >= channels && y > 0 {
                px[(y - 1) * stride + x - channels]
            } else {
                0
            };
            let predicted = match filter {
                0 => 0,
                1 => a,
                2 => b,
                3 => ((a as u16 + b as u16) / 2) as u8,
                4 => {
                    let p = a as i16 + b as i16 - c as i16;
                    let (pa, pb, pc) = (
                        (p - a as i16).abs(),
                        (p - b as i16).abs(),
                        (p - c as i16).abs(),
                    );
                    if pa <= pb && pa <= pc {
                        a
                    } else if pb <= pc {
                        b
                    } else {
                        c
                    }
                }
                f => panic!("PNG filter {f}"),
            };
            px[y * stride + x] = line[x].wrapping_add(predicted);
        }
    }
    // Transparent pixels read as the white they would be shown on.
    let rgb = px
        .chunks(channels)
        .map(|p| {
            let alpha = if channels == 4 { p[3] as u32 } else { 255 };
            let over_white = |v: u8| ((v as u32 * alpha + 255 * (255 - alpha)) / 255) as u8;
            [over_white(p[0]), over_white(p[1]), over_white(p[2])]
        })
        .collect();
    Image { width, height, rgb }
}

impl Image {
    /// How many pixels in the box (x, y, w, h) satisfy `test`.
    fn count(&self, (x, y, w, h): (f64, f64, f64, f64), test: impl Fn([u8; 3]) -> bool) -> usize {
        let (x0, y0) = (x.ceil().max(0.0) as usize, y.ceil().max(0.0) as usize);
        let x1 = ((x + w).floor() as usize).min(self.width);
        let y1 = ((y + h).floor() as usize).min(self.height);
        (y0..y1)
            .flat_map(|py| (x0..x1).map(move |px| (px, py)))
            .filter(|&(px, py)| test(self.rgb[py * self.width + px]))
            .count()
    }
}

/// `#rrggbb` as RGB.
fn hex(c: &str) -> [u8; 3] {
    let v = |i: usize| u8::from_str_radix(&c[1 + 2 * i..3 + 2 * i], 16).unwrap();
    [v(0), v(1), v(2)]
}

/// Runs `simulate` on the shortened stress-crossing example with `args`; returns states.svg.
fn states_svg(name: &str, args: &[&str]) -> String {
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/api/examples/stress-crossing.json"
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example).unwrap()).unwrap();
    v["duration"] = 3.0.into();
    let file = temp(&format!("{name}.json"));
    std::fs::write(&file, v.to_string()).unwrap();
    let out = temp(name);
    let status = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["simulate", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .arg("--quiet")
        .args(args)
        .status()
        .unwrap();
    assert!(status.success());
    let svg = std::fs::read_to_string(out.join("states.svg")).unwrap();
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(&file);
    svg
}

/// The text of panel `k` (from its `<g id="state-k"` to the next panel).
fn panel(svg: &str, k: usize) -> Option<&str> {
    let start = svg.find(&format!(r#"<g id="state-{k}""#))?;
    let end = svg[start + 1..]
        .find(r#"<g id="state-"#)
        .map_or(svg.len(), |e| start + 1 + e);
    Some(&svg[start..end])
}

#[test]
fn every_states_panel_shows_its_arm_and_obstacles_when_rendered() {
    if !have_rsvg() {
        return;
    }
    let args = ["--compare", "--states", "0,1.5,3"];
    let svg = states_svg("states", &args);
    assert_eq!(svg, states_svg("states-again", &args), "not deterministic");
    let work = temp("states-png");
    std::fs::create_dir_all(&work).unwrap();
    let image = decode_png(&render(&svg, &work.join("states.png"), "states.svg"));
    assert_eq!(
        (image.width as i64, image.height as i64),
        svg_size(&svg),
        "rendered size"
    );
    let mut panels = 0;
    let mut times = Vec::new();
    while let Some(text) = panel(&svg, panels) {
        times.push(attr(text, "data-t").parse::<f64>().unwrap());
        let views: Vec<&str> = text.split(r#"<g class="view""#).skip(1).collect();
        assert_eq!(views.len(), 2, "panel {panels}: two views");
        for view in views {
            let what = format!("panel {panels}, view {}", attr(view, "data-view"));
            let num = |n: &str| attr(view, n).parse::<f64>().unwrap();
            // Inside the view's frame (its 1 px border left out).
            let frame = (
                num("data-x") + 2.0,
                num("data-y") + 2.0,
                num("data-w") - 4.0,
                num("data-h") - 4.0,
            );
            // Elements: the five links and six joints of each arm, both obstacles, both frames.
            assert_eq!(view.matches(r#"class="link""#).count(), 5, "{what}");
            assert_eq!(
                view.matches(r#"class="link no-avoidance""#).count(),
                5,
                "{what}"
            );
            assert_eq!(view.matches(r#"class="joint""#).count(), 6, "{what}");
            assert_eq!(view.matches(r#"class="ee-frame""#).count(), 1, "{what}");
            assert_eq!(view.matches(r#"class="target-frame""#).count(), 1, "{what}");
            // Pixels: the arm's dark strokes (nothing else in a view is that dark) …
            let dark = image.count(frame, |p| p.iter().all(|c| *c < 90));
            assert!(dark >= 100, "{what}: {dark} dark pixels, no arm drawn");
            // … and each obstacle's outline colour.
            for id in ["sphere", "hybrid"] {
                let key = format!(r#"data-obstacle="{id}""#);
                let at = view.find(&key).unwrap_or_else(|| panic!("{what}: no {id}"));
                let color = hex(attr(&view[at..], "stroke"));
                let near = |p: [u8; 3]| {
                    p.iter()
                        .zip(color)
                        .all(|(a, b)| (*a as i32 - b as i32).abs() <= 24)
                };
                let n = image.count(frame, near);
                assert!(n >= 20, "{what}: {n} pixels of {id}'s colour {color:?}");
            }
        }
        panels += 1;
    }
    assert_eq!(panels, 3, "one panel per time asked for");
    assert_eq!(
        times,
        [0.0, 1.5, 2.99],
        "the nearest ticks (the last is 2.99 s)"
    );
    let _ = std::fs::remove_dir_all(&work);
}
