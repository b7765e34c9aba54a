//! The 40 shared reference vectors, checked through the probe (the same path as `nullspace probe`),
//! with the tolerances of ../shared/vectors/README.md. The file is the repository's copy
//! (tests/data/vectors/); `.ci/run` checks it is byte for byte the shared one when that exists.

use serde_json::Value;

const VECTORS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/data/vectors/vectors_shared.json"
);

fn flat(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(items) => items.iter().for_each(|x| flat(x, out)),
        Value::Number(n) => out.push(n.as_f64().unwrap_or(f64::NAN)),
        other => panic!("not a number: {other}"),
    }
}

/// max |a − b| / max(|b|, floor) over matching leaves.
fn rel_err(got: &Value, expected: &Value, floor: f64) -> f64 {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    flat(got, &mut a);
    flat(expected, &mut b);
    assert_eq!(a.len(), b.len(), "shape differs: {got} vs {expected}");
    a.iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs() / y.abs().max(floor))
        .fold(0.0, f64::max)
}

#[test]
fn all_shared_vectors_match() {
    let Ok(text) = std::fs::read_to_string(VECTORS) else {
        panic!("{VECTORS} is missing");
    };
    let vectors: Value = serde_json::from_str(&text).unwrap();
    let probe = nullspace::probe::probe(&text).expect("probe runs");
    let cases = vectors["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 40);
    let mut failures = Vec::new();
    for (case, got) in cases.iter().zip(probe["cases"].as_array().unwrap()) {
        let (id, exp, out) = (&case["id"], &case["expected"], &got["outputs"]);
        assert_eq!(id, &got["id"]);
        let tol = if case["near_singular"].as_bool() == Some(true) {
            1e-6
        } else {
            1e-9
        };
        let mut check = |name: &str, err: f64, tol: f64| {
            if err.is_nan() || err > tol {
                failures.push(format!("case {id}: {name} error {err:.3e} > {tol:e}"));
            }
        };
        for key in ["T0i", "key_points", "J"] {
            check(key, rel_err(&out[key], &exp[key], 1.0), 1e-11);
        }
        check(
            "key_point_jacobians",
            rel_err(
                &out["key_point_jacobians"],
                &exp["key_point_jacobians"],
                1.0,
            ),
            1e-11,
        );
        for key in ["d_tilde", "d_hat", "d_hat_min", "k"] {
            check(key, rel_err(&out[key], &exp[key], 1.0), 1e-9);
        }
        for key in ["gradH", "theta_dot"] {
            check(key, rel_err(&out[key], &exp[key], 1.0), tol);
        }
        // S except where the cone sentinel won the minimum.
        let mask = exp["S_is_sentinel"].as_array().unwrap();
        for (i, row) in exp["S"].as_array().unwrap().iter().enumerate() {
            for (k, s) in row.as_array().unwrap().iter().enumerate() {
                if mask[i][k].as_bool() != Some(true) {
                    check("S", rel_err(&out["S"][i][k], s, 1.0), 1e-9);
                }
            }
        }
        check(
            "predicted_poses",
            rel_err(
                &Value::Array(
                    out["predicted_poses"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|p| Value::Array(vec![p["p"].clone(), p["R"].clone()]))
                        .collect(),
                ),
                &Value::Array(
                    exp["predicted_poses"]
                        .as_array()
                        .unwrap()
                        .iter()
                        .map(|p| Value::Array(vec![p["p"].clone(), p["R"].clone()]))
                        .collect(),
                ),
                1.0,
            ),
            1e-12,
        );
        let active_ok = out["active"]["obstacle"] == exp["active"]["obstacle"]
            && out["active"]["point"] == exp["active"]["point"];
        check(
            "active pair (0 = same)",
            if active_ok { 0.0 } else { 1.0 },
            0.0,
        );
        let (sn, se) = (&out["sampled_n2"], &exp["sampled_n2"]);
        check(
            "sampled_n2.d_hat_min",
            rel_err(&sn["d_hat_min"], &se["d_hat_min"], 1.0),
            1e-9,
        );
        check(
            "sampled_n2.gradH",
            rel_err(&sn["gradH"], &se["gradH"], 1.0),
            tol,
        );
        check(
            "sampled_n2.points",
            rel_err(&sn["points"], &se["points"], 1.0),
            1e-11,
        );
        check(
            "sigma_min",
            rel_err(&out["sigma_min"], &exp["sigma_J"][5], 1.0),
            1e-9,
        );
    }
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn probe_errors_name_the_field() {
    let text = std::fs::read_to_string(VECTORS).unwrap();
    let mut root: Value = serde_json::from_str(&text).unwrap();
    root["cases"][3]["inputs"]["obstacles"][0]["primitives"][0]["shape"]["R"] = Value::from(-1.0);
    root["cases"][3]["inputs"]["obstacles"][0]["primitives"][0]["shape"]["type"] =
        Value::from("sphere");
    let err = nullspace::probe::probe(&root.to_string())
        .unwrap_err()
        .to_string();
    assert!(
        err.starts_with("cases[3].inputs.obstacles[0].primitives[0].shape.radius:"),
        "{err}"
    );
    let mut root: Value = serde_json::from_str(&text).unwrap();
    root["cases"][0]["inputs"]["theta"] = Value::from(vec![0.0; 6]);
    let err = nullspace::probe::probe(&root.to_string())
        .unwrap_err()
        .to_string();
    assert!(err.starts_with("cases[0].inputs.theta:"), "{err}");
    assert!(nullspace::probe::probe("{not json").is_err());
}
