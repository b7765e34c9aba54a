//! The free-floating reference vectors (`../shared/vectors/ff_vectors_shared.json`, read from the
//! repository's copy in tests/data/vectors/, which `.ci/run` checks against it): every output of
//! `nullspace probe` within 1e-10 relative (floor 1, as `check_probe.py`), and the shipped default
//! mass properties equal to the file's `meta.suggested_defaults`.

use nalgebra::{Matrix3, Vector3};
use nullspace::kinematics::free_floating::FreeFloatingModel;
use serde_json::Value;

const VECTORS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/vectors/ff_vectors_shared.json"
);
const TOLERANCE: f64 = 1e-10;

fn load() -> Value {
    let text =
        std::fs::read_to_string(VECTORS).unwrap_or_else(|e| panic!("cannot read {VECTORS}: {e}"));
    serde_json::from_str(&text).expect("the vectors are JSON")
}

fn flat(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(xs) => xs.iter().for_each(|x| flat(x, out)),
        other => out.push(other.as_f64().unwrap_or(f64::NAN)),
    }
}

/// max |got − expected| / max(|expected|, 1); infinite on a shape mismatch or NaN.
fn rel_err(got: &Value, expected: &Value) -> f64 {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    flat(got, &mut a);
    flat(expected, &mut b);
    if a.len() != b.len() {
        return f64::INFINITY;
    }
    a.iter()
        .zip(&b)
        .map(|(x, y)| {
            if x.is_nan() {
                f64::INFINITY
            } else {
                (x - y).abs() / y.abs().max(1.0)
            }
        })
        .fold(0.0, f64::max)
}

#[test]
fn probe_reproduces_every_free_floating_vector() {
    let root = load();
    let text = serde_json::to_string(&root).unwrap();
    let out = nullspace::probe::probe(&text).expect("the probe reads the free-floating file");
    let cases = root["cases"].as_array().expect("cases");
    let got = out["cases"].as_array().expect("probe cases");
    assert_eq!(got.len(), cases.len());
    let keys = [
        "H_b",
        "H_bm",
        "J_b",
        "J_m",
        "J_g",
        "base_twist",
        "ee_twist",
        "base_map",
        "p_e",
        "R_e",
        "r_g",
        "M_total",
        "link_com_world",
    ];
    let mut worst = vec![0.0f64; keys.len()];
    let mut failures = Vec::new();
    for (case, out) in cases.iter().zip(got) {
        assert_eq!(case["id"], out["id"]);
        for (k, key) in keys.iter().enumerate() {
            let err = rel_err(&out["outputs"][key], &case["expected"][key]);
            worst[k] = worst[k].max(err);
            if err.is_nan() || err > TOLERANCE {
                failures.push(format!("case {}: {key} error {err:e}", case["id"]));
            }
        }
    }
    for (key, w) in keys.iter().zip(&worst) {
        eprintln!("{key:16} worst error {w:.3e}");
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn default_mass_properties_are_the_suggested_defaults() {
    let root = load();
    let s = &root["meta"]["suggested_defaults"];
    let model = FreeFloatingModel::paper_default();
    let mat = |v: &Value| Matrix3::from_fn(|r, c| v[r][c].as_f64().expect("number"));
    let vec = |v: &Value| Vector3::from_fn(|r, _| v[r].as_f64().expect("number"));
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1.0);
    assert!(close(
        model.base.mass,
        s["mass"]["base"]["m"].as_f64().unwrap()
    ));
    assert!((model.base.inertia - mat(&s["mass"]["base"]["I"])).amax() <= 1e-9);
    for (i, link) in model.links.iter().enumerate() {
        let e = &s["mass"]["links"][i];
        assert!(
            close(link.mass, e["m"].as_f64().unwrap()),
            "links[{i}].mass {}",
            link.mass
        );
        assert!(
            (link.com - vec(&e["c"])).amax() <= 1e-12,
            "links[{i}].com {}",
            link.com
        );
        assert!(
            (link.inertia - mat(&e["I"])).amax() <= 1e-10,
            "links[{i}].inertia {}",
            link.inertia
        );
    }
    let t = mat(&s["T_b_mount"]); // upper-left 3×3
    assert!(
        (model
            .pose_base_mount
            .rotation
            .to_rotation_matrix()
            .into_inner()
            - t)
            .amax()
            <= 1e-15
    );
    let p = Vector3::from_fn(|r, _| s["T_b_mount"][r][3].as_f64().unwrap());
    assert_eq!(model.pose_base_mount.translation.vector, p);
    assert!(close(
        model.links.iter().map(|l| l.mass).sum(),
        s["arm_mass_kg"].as_f64().unwrap()
    ));
}

#[test]
fn a_bad_mass_property_is_reported_by_field() {
    let mut root = load();
    root["cases"][1]["inputs"]["mass"]["links"][3]["m"] = Value::from(-2.0);
    let err = nullspace::probe::probe(&root.to_string()).expect_err("negative mass");
    assert_eq!(
        err.to_string().split(':').next(),
        Some("cases[1].inputs.mass.links[3].mass"),
        "{err}"
    );
}
