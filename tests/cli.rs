//! The `simulate` and `schema` subcommands as a user runs them.

mod common;

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_nullspace"))
}

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nullspace-cli-{}-{name}", std::process::id()))
}

#[test]
fn simulate_writes_its_outputs_and_reports_an_invalid_file_by_path() {
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/api/examples/stress-crossing.json"
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example).unwrap()).unwrap();
    v["duration"] = 1.0.into();
    let file = temp("short.json");
    std::fs::write(&file, v.to_string()).unwrap();
    let out = temp("out");
    common::simulate(&file, &out);
    for f in [
        "trace.csv",
        "trace.jsonl",
        "summary.json",
        "joint_rates.svg",
        "clearance.svg",
        "d_hat_sphere.svg",
        "states.svg",
    ] {
        assert!(out.join(f).exists(), "{f} missing");
    }

    v["obstacles"][0]["primitives"][0]["shape"]["radius"] = 0.0.into();
    std::fs::write(&file, v.to_string()).unwrap();
    let o = bin()
        .args([
            "simulate",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("obstacles[0].primitives[0].shape.radius: must be > 0"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(&file);
}

/// A full disk under the JSON Lines trace (a link to /dev/full): exit 1, and the message names
/// the directory and the trace; the run does not hang on its writer thread.
#[cfg(target_os = "linux")]
#[test]
fn simulate_reports_a_full_disk_under_a_trace() {
    let out = temp("full");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).unwrap();
    std::os::unix::fs::symlink("/dev/full", out.join("trace.jsonl")).unwrap();
    let example = concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples/paper-5-2.json");
    let o = bin()
        .args([
            "simulate",
            example,
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains(out.to_str().unwrap()) && stderr.contains("JSON Lines trace: "),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn schema_prints_the_committed_schema() {
    let o = bin().arg("schema").output().unwrap();
    assert!(o.status.success());
    let committed = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/api/scenario.schema.json"
    ))
    .unwrap();
    assert_eq!(String::from_utf8_lossy(&o.stdout), committed);
}

#[test]
fn arm_points_in_the_json_lines_only_when_asked() {
    let example = concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples/paper-5-2.json");
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example).unwrap()).unwrap();
    v["duration"] = 0.5.into();
    let file = temp("points.json");
    std::fs::write(&file, v.to_string()).unwrap();
    let lines = |extra: &[&str]| -> Vec<serde_json::Value> {
        let out = temp(&format!("points-out{}", extra.len()));
        let mut args = vec![
            "simulate",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ];
        args.extend_from_slice(extra);
        assert!(bin().args(&args).status().unwrap().success());
        let text = std::fs::read_to_string(out.join("trace.jsonl")).unwrap();
        let _ = std::fs::remove_dir_all(&out);
        text.lines()
            .map(|l| serde_json::from_str(l).unwrap())
            .collect()
    };
    let lean = lines(&[]);
    let full = lines(&["--arm-points"]);
    assert_eq!((lean.len(), full.len()), (50, 50));
    for (l, f) in lean.iter().zip(&full) {
        assert!(l.get("key_points").is_none() && l.get("link_points").is_none());
        // The default sampling: the six anchors and three points inside each of the five segments.
        assert_eq!(f["key_points"].as_array().unwrap().len(), 21);
        assert_eq!(f["link_points"].as_array().unwrap().len(), 6);
        let mut f = f.clone();
        let members = f.as_object_mut().unwrap();
        members.remove("key_points");
        members.remove("link_points");
        assert_eq!(*l, f);
    }
    let _ = std::fs::remove_file(&file);
}

/// `--states`: a bad list is a usage error naming the piece, a time after the run's end is
/// refused before anything runs (exit 2, nothing written), and good times draw one panel each.
#[test]
fn simulate_states_refuses_bad_times_with_a_message() {
    let example = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/api/examples/stress-crossing.json"
    );
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(example).unwrap()).unwrap();
    v["duration"] = 1.0.into();
    let file = temp("states.json");
    std::fs::write(&file, v.to_string()).unwrap();
    let out = temp("states-out");
    let run = |states: &str| {
        bin()
            .args(["simulate", file.to_str().unwrap(), "--out"])
            .arg(&out)
            .args(["--quiet", "--states", states])
            .output()
            .unwrap()
    };
    for (states, message) in [
        ("0,abc", "`abc` is not a number of seconds"),
        ("0,,1", "no time given"),
        ("-1", "-1 s is before the start of the run"),
        ("NaN", "`NaN` is not a number of seconds"),
        ("0,1.5", "1.5 s is after the end of the run (1 s)"),
    ] {
        let o = run(states);
        let stderr = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "--states {states}: {stderr}");
        assert!(stderr.contains(message), "--states {states}: {stderr}");
        assert!(!stderr.contains("panicked"), "{stderr}");
        assert!(!out.exists(), "--states {states}: wrote {}", out.display());
    }
    let o = run("0, 0.5,1");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let svg = std::fs::read_to_string(out.join("states.svg")).unwrap();
    assert_eq!(svg.matches(r#"class="state""#).count(), 3);
    assert!(svg.contains(r#"data-t="0.5""#), "the tick at 0.5 s");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(&file);
}
