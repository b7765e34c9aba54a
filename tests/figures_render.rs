//! Every figure of a `simulate --compare` run as librsvg draws it (`rsvg-convert`, Debian's
//! `librsvg2-bin`): it renders without error, and nothing is drawn outside the 800 × 450 image —
//! text that a viewer would cut at the edge, as the legend "sphere, no avoidance" was.
//!
//! How "nothing outside" is checked without decoding PNGs: each strip beyond an edge (right,
//! left, above, below) is rendered on its own, by moving the viewBox there, and must give the
//! same bytes as an empty SVG of the strip's size — a fully transparent image — because the
//! figure's white background covers only the image itself.
//!
//! Without rsvg-convert the test is skipped, unless `NULLSPACE_REQUIRE_RSVG` is set (CI sets it).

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
        ]
    );
    let root = r#"width="800" height="450" viewBox="0 0 800 450""#;
    // Strips beyond each edge: (name, viewBox x, y, width, height).
    let strips = [
        ("right", 800, 0, 600, 450),
        ("left", -600, 0, 600, 450),
        ("above", 0, -300, 800, 300),
        ("below", 0, 450, 800, 300),
    ];
    let work = temp("png");
    std::fs::create_dir_all(&work).unwrap();
    for (path, name) in figures.iter().zip(&names) {
        let svg = std::fs::read_to_string(path).unwrap();
        assert!(svg.contains(root), "{name}: not an 800 × 450 figure");
        render(&svg, &work.join("whole.png"), name);
        for (edge, x, y, w, h) in strips {
            let moved = svg.replacen(
                root,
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
