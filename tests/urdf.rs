//! Arms given as URDF, end to end: the paper's arm as URDF against its DH table (kinematics to
//! 1e-12, a whole run), the example arms of `api/examples/arms/` through `simulate` and the server,
//! and URDF errors answered with the element named.

mod common;

use common::{TestServer, simulate};
use nalgebra::SVector;
use nullspace::sim::scenario::{ArmSpec, SamplingSpec, UrdfSpec};
use serde_json::{Value, json};

fn arms_dir() -> String {
    format!("{}/api/examples/arms", env!("CARGO_MANIFEST_DIR"))
}

fn urdf(name: &str) -> String {
    std::fs::read_to_string(format!("{}/{name}.urdf", arms_dir())).unwrap()
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nullspace-urdf-{}-{name}", std::process::id()))
}

/// The Panda-like arm's chain, base to flange, of this URDF text.
fn panda(inline: String, mesh_dir: Option<std::path::PathBuf>) -> UrdfSpec {
    UrdfSpec {
        inline: Some(inline),
        file: None,
        base_link: "panda_link0".into(),
        tip_link: "panda_link8".into(),
        mesh_dir,
    }
}

fn paper_urdf() -> ArmSpec {
    ArmSpec::from_urdf(UrdfSpec {
        inline: Some(urdf("paper")),
        file: None,
        base_link: "base".into(),
        tip_link: "tool".into(),
        mesh_dir: None,
    })
}

/// The paper's arm as URDF (api/examples/arms/paper.urdf) is its DH table: frames, tool
/// Jacobian, key points and their Jacobians agree to 1e-12 at many configurations; the capsules
/// give the paper's five segments O-S, S-E1, E1-E2, E2-W, W-T.
#[test]
fn the_paper_arm_as_urdf_is_its_dh_table() {
    let from_urdf = paper_urdf();
    let from_dh: ArmSpec =
        serde_json::from_value(json!({"link_radii": [0.2, 0.2, 0.2, 0.2, 0.2]})).unwrap();
    assert_eq!(from_urdf.joint_count(), 7);
    assert_eq!(from_urdf.link_radii(), from_dh.link_radii());
    let sampling = SamplingSpec::PerSegment(3);
    let (a, b) = (
        from_urdf.build::<7>(sampling).unwrap(),
        from_dh.build::<7>(sampling).unwrap(),
    );
    assert_eq!(a.key_points().len(), b.key_points().len());
    let close = |x: f64, y: f64, what: &str| assert!((x - y).abs() <= 1e-12, "{what}: {x} vs {y}");
    let mut seed = 7u64;
    let mut next = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 6.2
    };
    for _ in 0..200 {
        let q = SVector::<f64, 7>::from_fn(|_, _| next());
        let (fa, fb) = (a.frames(&q), b.frames(&q));
        for i in 1..=7 {
            for (x, y) in fa.rotation(i).iter().zip(fb.rotation(i).iter()) {
                close(*x, *y, &format!("R{i}"));
            }
            for (x, y) in fa.origin(i).iter().zip(fb.origin(i).iter()) {
                close(*x, *y, &format!("o{i}"));
            }
        }
        for (x, y) in a.jacobian(&fa).iter().zip(b.jacobian(&fb).iter()) {
            close(*x, *y, "J");
        }
        for k in 0..a.key_points().len() {
            let (pa, pb) = (a.key_point_position(&fa, k), b.key_point_position(&fb, k));
            for (x, y) in pa.iter().zip(pb.iter()) {
                close(*x, *y, &format!("key point {k}"));
            }
            let (ja, jb) = (a.key_point_jacobian(&fa, k), b.key_point_jacobian(&fb, k));
            for (x, y) in ja.iter().zip(jb.iter()) {
                close(*x, *y, &format!("J of key point {k}"));
            }
        }
    }
}

/// The Panda-like URDF (skew origins, offsets, a base frame off the first joint): the tool
/// Jacobian and every key point's Jacobian are the central differences of the positions and
/// the rotation.
#[test]
fn a_urdf_arms_jacobians_are_its_derivatives() {
    let spec = ArmSpec::from_urdf(panda(urdf("panda"), None));
    let arm = spec.build::<7>(SamplingSpec::PerSegment(2)).unwrap();
    let h = 1e-6;
    for q in [
        [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.785],
        [1.1, 0.7, -2.1, -0.4, 2.5, 3.1, -1.9],
    ] {
        let q = SVector::<f64, 7>::from(q);
        let f = arm.frames(&q);
        let j = arm.jacobian(&f);
        for c in 0..7 {
            let (mut qp, mut qm) = (q, q);
            qp[c] += h;
            qm[c] -= h;
            let (fp, fm) = (arm.frames(&qp), arm.frames(&qm));
            let v = (fp.tool_position() - fm.tool_position()) / (2.0 * h);
            let dr = (fp.tool_rotation() - fm.tool_rotation()) / (2.0 * h)
                * f.tool_rotation().transpose();
            let w = [dr[(2, 1)], dr[(0, 2)], dr[(1, 0)]];
            for r in 0..3 {
                assert!((j[(r, c)] - v[r]).abs() < 1e-8, "v, joint {c}");
                assert!((j[(r + 3, c)] - w[r]).abs() < 1e-8, "ω, joint {c}");
            }
            for k in 0..arm.key_points().len() {
                let jp = arm.key_point_jacobian(&f, k);
                let d =
                    (arm.key_point_position(&fp, k) - arm.key_point_position(&fm, k)) / (2.0 * h);
                for r in 0..3 {
                    assert!((jp[(r, c)] - d[r]).abs() < 1e-8, "key point {k}, joint {c}");
                }
            }
        }
    }
}

/// A whole run of the paper's case 5.2 with the arm as URDF (read from a file relative to the
/// scenario) is the run with the DH table: the same joint trajectory.
#[test]
fn a_run_with_the_paper_urdf_is_the_dh_run() {
    let dir = temp("paper");
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(format!("{}/paper.urdf", arms_dir()), dir.join("arm.urdf")).unwrap();
    let mut case: Value = common::example("paper-5-2");
    case["duration"] = json!(40.0);
    let mut with_dh = case.clone();
    with_dh["arm"] = json!({"link_radii": [0.2, 0.2, 0.2, 0.2, 0.2]});
    let mut with_urdf = case;
    with_urdf["arm"] =
        json!({"urdf": {"file": "arm.urdf", "base_link": "base", "tip_link": "tool"}});
    let mut traces = Vec::new();
    for (name, doc) in [("dh", with_dh), ("urdf", with_urdf)] {
        let file = dir.join(format!("{name}.json"));
        std::fs::write(&file, doc.to_string()).unwrap();
        let out = dir.join(name);
        simulate(&file, &out);
        let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let rows: Vec<Vec<f64>> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').take(15).map(|v| v.parse().unwrap()).collect())
            .collect();
        traces.push(rows);
    }
    assert_eq!(traces[0].len(), 4000);
    for (a, b) in traces[0].iter().zip(&traces[1]) {
        for (x, y) in a.iter().zip(b) {
            assert!(
                (x - y).abs() <= 1e-9 * (1.0 + x.abs()),
                "t = {}: {x} vs {y}",
                a[0]
            );
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The two example arms run through `simulate`: every joint in the trace, clear of the ball,
/// on the target.
#[test]
fn the_urdf_examples_run_through_simulate() {
    for (name, n) in [("ur5e", 6), ("panda", 7)] {
        let out = temp(name);
        let summary = simulate(
            std::path::Path::new(&format!("{}/{name}.json", arms_dir())),
            &out,
        );
        let csv = std::fs::read_to_string(out.join("trace.csv")).unwrap();
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        assert_eq!(header[n], format!("q{n}"), "{name}");
        assert_eq!(header[n + 1], "qd1", "{name}");
        assert_eq!(summary["first_contact"], Value::Null, "{name}: {summary}");
        let clearance = summary["obstacles"]["ball"]["min_clearance"]
            .as_f64()
            .unwrap();
        assert!(clearance > 0.05, "{name}: {clearance}");
        let worst = summary["max_ee_error_position"].as_f64().unwrap();
        assert!(worst < 0.01, "{name}: {worst} m off the target");
        // The URDF's position limits hold: every frame names the closest joint, inside.
        let margin = header
            .iter()
            .position(|h| *h == "joint_limit_margin")
            .unwrap();
        for row in csv.lines().skip(1) {
            let m: f64 = row.split(',').nth(margin).unwrap().parse().unwrap();
            assert!(m >= 0.0, "{name}: a joint past its limit by {m} rad");
        }
        let _ = std::fs::remove_dir_all(&out);
    }
}

fn data_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/urdf")
}

/// The capsule of `link` among a URDF arm's anchors, at Θ = 0 in the base frame (end points,
/// radius): the segment that ends at `link.b` (from `link.a`, or from the anchor it shares).
fn capsule_of(arm: &ArmSpec, link: &str) -> ([nalgebra::Vector3<f64>; 2], f64) {
    let urdf = arm.urdf_arm().unwrap().unwrap();
    let mut zero = vec![urdf.base];
    for l in &urdf.links {
        zero.push(zero[zero.len() - 1].then(l));
    }
    let at_zero = |a: &nullspace::kinematics::Anchor| zero[a.frame].apply(&a.offset);
    let b = urdf
        .anchors
        .iter()
        .position(|a| a.name == format!("{link}.b"))
        .unwrap_or_else(|| panic!("no anchor {link}.b"));
    let (start, end) = (&urdf.anchors[b - 1], &urdf.anchors[b]);
    ([at_zero(start), at_zero(end)], urdf.radii[b - 1])
}

/// A URDF whose links give `<mesh>` files (tests/data/urdf/panda_meshes.urdf: the Panda example
/// with two of its cylinders as tessellated STL meshes, one binary in millimetres with
/// `scale="0.001 0.001 0.001"`, one ASCII) runs through `simulate`, which reads the meshes
/// beside the URDF; each mesh becomes the capsule of the cylinder it tessellates.
#[test]
fn mesh_collision_geometry_becomes_a_fitted_capsule_through_simulate() {
    let dir = temp("meshes");
    std::fs::create_dir_all(&dir).unwrap();
    let mut case: Value = serde_json::from_str(
        &std::fs::read_to_string(format!("{}/panda.json", arms_dir())).unwrap(),
    )
    .unwrap();
    case["arm"]["urdf"]["file"] = json!(data_dir().join("panda_meshes.urdf"));
    let file = dir.join("panda_meshes.json");
    std::fs::write(&file, case.to_string()).unwrap();

    // The library's reading of the same file: the fitted capsules are the cylinders' (to the
    // meshes' f32 rounding).
    let scenario =
        nullspace::sim::parse_scenario_file(&file, &std::fs::read_to_string(&file).unwrap())
            .unwrap();
    let primitive = ArmSpec::from_urdf(panda(urdf("panda"), None));
    for link in ["panda_link2", "panda_link4"] {
        let (ends, radius) = capsule_of(&scenario.arm, link);
        let (ends_p, radius_p) = capsule_of(&primitive, link);
        assert!(
            (radius - radius_p).abs() < 1e-6,
            "{link}: r {radius} vs {radius_p}"
        );
        // The fit's axis has either sign.
        let off = |x: usize, y: usize| (ends[x] - ends_p[y]).norm();
        let gap = (off(0, 0) + off(1, 1)).min(off(0, 1) + off(1, 0));
        assert!(gap < 1e-6, "{link}: {ends:?} vs {ends_p:?}");
    }

    let out = dir.join("out");
    let summary = simulate(&file, &out);
    assert_eq!(summary["first_contact"], Value::Null, "{summary}");
    let clearance = summary["obstacles"]["ball"]["min_clearance"]
        .as_f64()
        .unwrap();
    assert!(clearance > 0.05, "{clearance}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// A mesh the planner cannot read is refused with the link, the element and the file named:
/// a `package://` path, a missing file, a format other than STL.
#[test]
fn unreadable_meshes_are_refused_by_name() {
    let text = std::fs::read_to_string(data_dir().join("panda_meshes.urdf")).unwrap();
    let mesh = "<mesh filename=\"meshes/link4.stl\"/>";
    assert!(text.contains(mesh));
    for (filename, words) in [
        (
            "package://panda/meshes/link4.stl",
            "package:// paths are not resolved",
        ),
        ("meshes/missing.stl", "cannot read"),
        (
            "meshes/link4.dae",
            "only STL meshes (.stl) are read, not .dae",
        ),
    ] {
        let spec = panda(
            text.replace(mesh, &format!("<mesh filename=\"{filename}\"/>")),
            Some(data_dir()),
        );
        let e = spec.parse().unwrap_err();
        assert_eq!(e.path, "inline", "{e}");
        let prefix = format!("link \"panda_link4\" collision[0]: mesh \"{filename}\": ");
        assert!(e.message.starts_with(&prefix), "{e}");
        assert!(e.message.contains(words), "{words}: {e}");
    }
}

/// The server takes a URDF arm inline (the built-in example comes with it read in) and answers
/// a broken one with 422 naming the element.
#[tokio::test]
async fn the_server_takes_urdf_arms_and_names_what_is_wrong() {
    let srv = TestServer::plain().await;
    let (st, panda) = srv.get("/api/v1/examples/panda").await;
    assert_eq!(st, 200, "{panda}");
    let id = srv.create(panda.clone(), "lockstep").await;
    let p = format!("/api/v1/sessions/{id}");
    let (st, step) = srv.post(&format!("{p}/step"), &json!({"steps": 20})).await;
    assert_eq!(st, 200, "{step}");
    assert_eq!(step["frame"]["q"].as_array().unwrap().len(), 7);
    let (_, s) = srv.get(&p).await;
    let links = s["links"].as_array().unwrap();
    assert!(
        links
            .iter()
            .any(|l| l.as_str().unwrap().contains("panda_link4")),
        "{links:?}"
    );

    let text = panda["arm"]["urdf"]["inline"].as_str().unwrap().to_string();
    let broken = |urdf: Value| {
        let mut sc = panda.clone();
        sc["arm"]["urdf"] = urdf;
        json!({ "scenario": sc })
    };
    let base = |inline: String| json!({"inline": inline, "base_link": "panda_link0", "tip_link": "panda_link8"});
    let cases = [
        (
            base(text.replacen("type=\"revolute\"", "type=\"prismatic\"", 1)),
            "scenario.arm.urdf.inline",
            "\"panda_joint1\" is prismatic",
        ),
        (
            base(text.replace(
                "<cylinder radius=\"0.07\" length=\"0.316\"/>",
                "<mesh filename=\"link2.stl\"/>",
            )),
            "scenario.arm.urdf.inline",
            "link \"panda_link2\" collision[0]: mesh \"link2.stl\": meshes are read by \
             `nullspace simulate` from files beside the URDF file",
        ),
        (
            json!({"inline": text, "base_link": "panda_link0", "tip_link": "hand"}),
            "scenario.arm.urdf.tip_link",
            "no link named \"hand\"",
        ),
        (
            json!({"file": "panda.urdf", "base_link": "panda_link0", "tip_link": "panda_link8"}),
            "scenario.arm.urdf.file",
            "inline",
        ),
        (
            base("<robot name=\"x\"><link".into()),
            "scenario.arm.urdf.inline",
            "not a URDF",
        ),
        (
            json!({"inline": text, "base_link": "panda_link3", "tip_link": "panda_link8"}),
            "scenario.arm.urdf.inline",
            "has 4 moving joints",
        ),
    ];
    for (urdf, field, words) in cases {
        let (st, b) = srv.post("/api/v1/sessions", &broken(urdf)).await;
        assert_eq!(st, 422, "{b}");
        assert_eq!(b["error"]["field"], field, "{b}");
        assert!(
            b["error"]["message"].as_str().unwrap().contains(words),
            "{words}: {b}"
        );
    }
    srv.stop().await;
}
