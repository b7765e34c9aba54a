//! Scenario format: the committed schema, the examples, and errors that name their JSON path.

use nullspace::sim::{Simulation, ValidationError, parse_scenario, scenario_schema_json};

const EXAMPLES: [&str; 4] = [
    "paper-5-2",
    "paper-5-3-oscillating",
    "stress-crossing",
    "free-floating-5-2",
];

fn example(name: &str) -> String {
    let path = format!("{}/api/examples/{name}.json", env!("CARGO_MANIFEST_DIR"));
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"))
}

fn err(text: &str) -> ValidationError {
    parse_scenario(text).expect_err("must be rejected")
}

/// The stress example with one edit applied to its JSON.
fn edited(edit: impl FnOnce(&mut serde_json::Value)) -> String {
    let mut v: serde_json::Value = serde_json::from_str(&example("stress-crossing")).unwrap();
    edit(&mut v);
    v.to_string()
}

#[test]
fn committed_schema_matches_the_types() {
    let path = format!("{}/api/scenario.schema.json", env!("CARGO_MANIFEST_DIR"));
    let generated = scenario_schema_json();
    if std::env::var_os("UPDATE_SCHEMA").is_some() {
        std::fs::write(&path, &generated).unwrap();
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated,
        "api/scenario.schema.json is out of date with the scenario types; regenerate it with\n  \
         cargo run -q -- schema > api/scenario.schema.json\nor\n  UPDATE_SCHEMA=1 cargo test --test scenario"
    );
}

#[test]
fn every_example_parses_validates_and_builds() {
    for name in EXAMPLES {
        let s = parse_scenario(&example(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(s.name, name);
        assert_eq!(s.obstacles.len(), 2);
        let sim = Simulation::new(&s).unwrap();
        assert_eq!(sim.total_steps(), 32_000);
    }
}

#[test]
fn paper_theta0_gives_the_documented_initial_pose() {
    let mut sim = Simulation::new(&parse_scenario(&example("paper-5-2")).unwrap()).unwrap();
    let f = sim.step();
    let p = f.ee.position;
    for (a, b) in p.iter().zip([0.680, 0.550, 5.596]) {
        assert!((a - b).abs() < 1e-3, "ee at {p:?}");
    }
    assert_eq!(f.target.position, [3.94, 1.62, 5.96]);
}

#[test]
fn unknown_fields_are_rejected_with_their_path() {
    let e = err(&edited(|v| {
        v["obstacles"][1]["primitives"][0]["shape"]["colour"] = "red".into()
    }));
    assert_eq!(e.path, "obstacles[1].primitives[0].shape.colour");
    assert!(e.message.contains("colour"), "{e}");
    let e = err(&edited(|v| v["planner"]["kmax"] = 0.2.into()));
    assert_eq!(e.path, "planner.kmax");
    assert!(e.message.contains("unknown field"), "{e}");
}

#[test]
fn bad_sizes_name_the_json_path() {
    let e = err(&edited(|v| {
        v["obstacles"][1]["primitives"][0]["shape"]["radius"] = (-1.0).into()
    }));
    assert_eq!(e.path, "obstacles[1].primitives[0].shape.radius");
    assert!(
        e.to_string()
            .starts_with("obstacles[1].primitives[0].shape.radius: must be > 0"),
        "{e}"
    );
    let e = err(&edited(|v| {
        v["obstacles"][0]["primitives"][0]["shape"]["radius"] = 1e9.into()
    }));
    assert_eq!(e.path, "obstacles[0].primitives[0].shape.radius");
}

#[test]
fn wrong_types_and_non_finite_numbers_name_the_json_path() {
    let e = err(&edited(|v| {
        v["target"]["pose"]["position"][1] = "north".into()
    }));
    assert_eq!(e.path, "target.pose.position[1]");
    // 1e999 is not a finite f64: serde_json refuses it where it stands.
    let text =
        edited(|v| v["duration"] = 1.0.into()).replace("\"duration\":1.0", "\"duration\":1e999");
    let e = err(&text);
    assert!(e.path.is_empty() || e.path == "duration", "{e}");
}

#[test]
fn absurd_times_and_counts_are_refused() {
    let e = err(&edited(|v| v["planner"]["dt"] = 0.0.into()));
    assert_eq!(e.path, "planner.dt");
    let e = err(&edited(|v| v["duration"] = 1e5.into()));
    assert_eq!(e.path, "duration");
    assert!(e.message.contains("steps"), "{e}");
    let e = err(&edited(|v| {
        v["planner"]["tracking"] = serde_json::json!({"position_gain": 500.0})
    }));
    assert_eq!(e.path, "planner.tracking.position_gain");
    let e = err(&edited(|v| {
        let prim = v["obstacles"][0]["primitives"][0].clone();
        v["obstacles"][0]["primitives"] = serde_json::Value::Array(vec![prim; 65]);
    }));
    assert_eq!(e.path, "obstacles[0].primitives");
    let e = err(&edited(|v| {
        let o = v["obstacles"][0].clone();
        v["obstacles"] = serde_json::Value::Array(vec![o; 1001]);
    }));
    assert_eq!(e.path, "obstacles");
}

/// A name is at most 200 characters, counted as the schema's `maxLength` counts them (a
/// generated name of 200 characters but more bytes was refused once, against the schema).
#[test]
fn a_name_is_at_most_200_characters_of_any_width() {
    let name = "n\u{0301}é".repeat(66) + "ab"; // 200 characters, 332 bytes
    assert_eq!(name.chars().count(), 200);
    parse_scenario(&edited(|v| v["name"] = name.clone().into())).expect("200 characters");
    let e = err(&edited(|v| v["name"] = format!("{name}x").into()));
    assert_eq!(e.path, "name");
    assert!(e.message.contains("200 characters"), "{e}");
    let schema: serde_json::Value = serde_json::from_str(&scenario_schema_json()).unwrap();
    assert_eq!(schema["properties"]["name"]["maxLength"], 200);
}

#[test]
fn ids_must_be_unique_and_plain() {
    let e = err(&edited(|v| v["obstacles"][1]["id"] = "sphere".into()));
    assert_eq!(e.path, "obstacles[1].id");
    assert!(e.message.contains("duplicate"));
    let e = err(&edited(|v| v["obstacles"][0]["id"] = "a,b".into()));
    assert_eq!(e.path, "obstacles[0].id");
}

#[test]
fn chains_of_six_to_twelve_joints_are_simulated_and_every_list_must_fit() {
    let rows = |n: usize| vec![serde_json::json!({"d": 1.0, "alpha": 1.0}); n];
    for n in [5, 13] {
        let e = err(&edited(|v| {
            v["arm"] = serde_json::json!({"dh": rows(n)});
            v["initial_joints"] = serde_json::json!(vec![0.0; n]);
        }));
        assert_eq!(e.path, "arm.dh", "{n} rows");
        assert!(e.message.contains("6 to 12"), "{}", e.message);
    }
    // An 8-joint chain with the 7 angles of the paper's: the count is named.
    let e = err(&edited(|v| v["arm"] = serde_json::json!({"dh": rows(8)})));
    assert_eq!(e.path, "initial_joints");
    assert!(e.message.contains("(8), got 7"), "{}", e.message);
    let e = err(&edited(|v| {
        v["arm"] = serde_json::json!({"dh": rows(8), "joint_rate_limits": vec![1.0; 7]});
        v["initial_joints"] = serde_json::json!(vec![0.0; 8]);
    }));
    assert_eq!(e.path, "arm.joint_rate_limits");
    // Eight rows of d = 1: nine anchors (O, o1…o8), eight link segments.
    let e = err(&edited(|v| {
        v["arm"] = serde_json::json!({"dh": rows(8), "link_radii": vec![0.1; 5]});
        v["initial_joints"] = serde_json::json!(vec![0.0; 8]);
    }));
    assert_eq!(e.path, "arm.link_radii");
    assert!(e.message.contains("O-o1, o1-o2"), "{}", e.message);
    let e = err(&edited(|v| {
        v["arm"] = serde_json::json!({"link_radii": [0.1, 0.1]})
    }));
    assert_eq!(e.path, "arm.link_radii");
    let ok = edited(|v| {
        v["arm"] = serde_json::json!({"dh": rows(8), "link_radii": vec![0.1; 8]});
        v["initial_joints"] = serde_json::json!(vec![0.1; 8]);
    });
    let s = nullspace::sim::parse_scenario(&ok).expect("an 8-joint arm");
    s.validate().expect("valid");
}

#[test]
fn the_three_orientation_forms_agree() {
    use nalgebra::UnitQuaternion;
    use nullspace::sim::scenario::Orientation;
    let (z, y, x) = (0.3, -0.2, 0.1);
    let zyx = Orientation::EulerZyx([z, y, x]).to_quaternion();
    let q = UnitQuaternion::from_euler_angles(x, y, z); // nalgebra: roll, pitch, yaw = Rz·Ry·Rx
    assert!(zyx.angle_to(&q) < 1e-12);
    let json = serde_json::to_value(Orientation::from_quaternion(&q)).unwrap();
    let back: Orientation = serde_json::from_value(json).unwrap();
    assert!(back.to_quaternion().angle_to(&q) < 1e-12);
    let e =
        err(&edited(
            |v| {
                v["obstacles"][0]["pose"]["orientation"] =
                    serde_json::json!({"quaternion": {"w": 0, "x": 0, "y": 0, "z": 0}})
            },
        ));
    assert_eq!(e.path, "obstacles[0].pose.orientation.quaternion");
    let e = err(&edited(|v| {
        v["obstacles"][0]["pose"]["orientation"] = serde_json::json!({"euler_xzy": [0, 0, 0]})
    }));
    assert!(e.path.starts_with("obstacles[0].pose.orientation"), "{e}");
}

#[test]
fn waypoint_motion_needs_increasing_times_and_makes_pose_optional() {
    let ok = edited(|v| {
        v["obstacles"][0].as_object_mut().unwrap().remove("pose");
        v["obstacles"][0]["motion"] = serde_json::json!({"type": "waypoints", "waypoints": [
            {"t": 0.0, "pose": {"position": [0, 4, 3]}}, {"t": 10.0, "pose": {"position": [0, 3, 3]}}]});
    });
    parse_scenario(&ok).unwrap();
    let e = err(&edited(|v| {
        v["obstacles"][0]["motion"] = serde_json::json!({"type": "waypoints", "waypoints": [
            {"t": 5.0, "pose": {"position": [0, 4, 3]}}, {"t": 5.0, "pose": {"position": [0, 3, 3]}}]});
    }));
    assert_eq!(e.path, "obstacles[0].motion.waypoints[1].t");
    let e = err(&edited(|v| {
        v["obstacles"][0].as_object_mut().unwrap().remove("pose");
    }));
    assert_eq!(e.path, "obstacles[0].pose");
}

#[test]
fn the_complete_example_in_the_docs_is_valid() {
    let doc =
        std::fs::read_to_string(format!("{}/docs/sim.md", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let start = doc.find("```json\n").expect("a json block") + 8;
    let end = start + doc[start..].find("```").unwrap();
    let s = parse_scenario(&doc[start..end]).unwrap_or_else(|e| panic!("docs/sim.md example: {e}"));
    let mut sim = Simulation::new(&s).unwrap();
    for _ in 0..100 {
        sim.step();
    }
    assert_eq!(sim.frame().obstacles.len(), 2);
}

/// The stress example with the JSON text `replace` put in place of obstacle 0's motion (raw text,
/// so that the order of the keys is the test's).
fn with_motion(motion: &str) -> String {
    let v = edited(|v| v["obstacles"][0]["motion"] = "MOTION".into());
    v.replace("\"MOTION\"", motion)
}

#[test]
fn a_field_the_motion_type_does_not_take_is_refused_not_dropped() {
    // Regression (#18): a static motion with a velocity was accepted and the velocity dropped.
    let e = err(&with_motion(
        r#"{"type": "static", "linear": [0, 0, -0.1]}"#,
    ));
    assert_eq!(e.path, "obstacles[0].motion.linear");
    assert!(
        e.message.contains("`linear`") && e.message.contains("`static`"),
        "{e}"
    );
    // With the `type` after the field, the error is at the `type` and still names the field.
    let e = err(&with_motion(
        r#"{"linear": [0, 0, -0.1], "type": "static"}"#,
    ));
    assert_eq!(e.path, "obstacles[0].motion.type");
    assert!(e.message.contains("`linear`"), "{e}");
    let e = err(&with_motion(r#"{"type": "twist", "segments": []}"#));
    assert_eq!(e.path, "obstacles[0].motion.segments");
    let e = err(&with_motion(r#"{"type": "static", "extra": 1}"#));
    assert_eq!(e.path, "obstacles[0].motion.extra");
    let e = err(&with_motion(
        r#"{"type": "twist", "linear": [0, 0, 0], "linear": [1, 0, 0]}"#,
    ));
    assert!(e.message.contains("duplicate field `linear`"), "{e}");
    // What each type takes still parses, with the same defaults.
    for ok in [
        r#"{"type": "static"}"#,
        r#"{"type": "twist", "linear": [0, 0, -0.1]}"#,
        r#"{"angular": [0, 0, 0.1], "type": "twist"}"#,
    ] {
        parse_scenario(&with_motion(ok)).unwrap_or_else(|e| panic!("{ok}: {e}"));
    }
}

#[test]
fn errors_inside_a_motion_or_shape_keep_their_whole_path() {
    let e = err(&with_motion(r#"{"type": "twist", "linear": [0, "x", 0]}"#));
    assert_eq!(e.path, "obstacles[0].motion.linear[1]");
    let e = err(&with_motion(
        r#"{"type": "waypoints", "waypoints": [{"t": 0, "pose": {"position": [0, 0, 0], "colour": 1}}]}"#,
    ));
    assert_eq!(e.path, "obstacles[0].motion.waypoints[0].pose.colour");
    let e = err(&with_motion(r#"{"type": "piecewise"}"#));
    assert_eq!(e.path, "obstacles[0].motion");
    assert!(e.message.contains("missing field `segments`"), "{e}");
    let e = err(&edited(
        |v| {
            v["obstacles"][0]["primitives"][0]["shape"] =
                serde_json::json!({"type": "sphere", "radius": 1, "half_height": 1})
        },
    ));
    // (json! sorts the keys: `type` comes last, so the error is at it.)
    assert_eq!(e.path, "obstacles[0].primitives[0].shape.type");
    assert!(
        e.message.contains("`half_height`") && e.message.contains("`sphere`"),
        "{e}"
    );
}

#[test]
fn an_array_is_never_taken_for_an_object() {
    // Regression (#18): serde takes a struct from the sequence of its fields.
    for (edit, path) in [
        (serde_json::json!({"planner": [0.3]}), "planner"),
        (serde_json::json!({"arm": [null]}), "arm"),
        (serde_json::json!({"target": [null]}), "target"),
    ] {
        let text = edited(|v| {
            for (k, x) in edit.as_object().unwrap() {
                v[k] = x.clone();
            }
        });
        let e = err(&text);
        assert_eq!(e.path, path, "{e}");
        assert!(e.message.contains("expected a JSON object"), "{e}");
    }
    let e = err(&edited(|v| {
        v["obstacles"][0]["primitives"][0]["shape"] = serde_json::json!(["sphere", 1])
    }));
    assert_eq!(e.path, "obstacles[0].primitives[0].shape");
    let e = err(&with_motion(r#"["twist", [0, 0, 1]]"#));
    assert_eq!(e.path, "obstacles[0].motion");
    let e = err(&with_motion(
        r#"{"type": "waypoints", "waypoints": [[0, {}]]}"#,
    ));
    assert_eq!(e.path, "obstacles[0].motion.waypoints[0]");
    let e = err("[]");
    assert_eq!(e.path, "");
}

#[test]
fn every_example_round_trips_through_its_serialisation() {
    // The server stores scenarios as serialised and reads them back on restart: the strict
    // tagged kinds must take what they write.
    let dir = format!("{}/api/examples", env!("CARGO_MANIFEST_DIR"));
    let mut paths: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    paths.extend(
        std::fs::read_dir(format!("{dir}/adversarial"))
            .unwrap()
            .map(|e| e.unwrap().path()),
    );
    let mut kinds = std::collections::BTreeSet::new();
    for path in paths
        .iter()
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
    {
        let s = parse_scenario(&std::fs::read_to_string(path).unwrap())
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let text = serde_json::to_string(&s).unwrap();
        assert_eq!(parse_scenario(&text).unwrap(), s, "{}", path.display());
        for o in &s.obstacles {
            kinds.insert(serde_json::to_value(&o.motion).unwrap()["type"].to_string());
            for p in &o.primitives {
                kinds.insert(serde_json::to_value(p.shape).unwrap()["type"].to_string());
            }
        }
    }
    assert!(kinds.len() >= 5, "{kinds:?}");
}

/// A quaternion of any size a component up to 1e6 is normalised (a tiny one too, without its
/// squared norm underflowing); zero, or a component beyond 1e6, is refused naming the field.
#[test]
fn quaternions_of_any_size_normalise_and_beyond_1e6_is_refused() {
    for scale in [5e-324, 1e-300, 1e-3, 1.0, 1e6] {
        let text = edited(|v| {
            v["obstacles"][0]["pose"]["orientation"] =
                serde_json::json!({"quaternion": {"w": scale, "x": scale, "y": 0, "z": 0}})
        });
        let scenario = parse_scenario(&text).expect("valid");
        let pose = scenario.obstacles[0].pose.expect("pose");
        let c = pose.orientation.to_quaternion().coords;
        let half = std::f64::consts::FRAC_1_SQRT_2;
        assert!(
            (c.w - half).abs() < 1e-15 && (c.x - half).abs() < 1e-15,
            "{scale}: {c:?}"
        );
    }
    let e = err(&edited(
        |v| {
            v["obstacles"][0]["pose"]["orientation"] =
                serde_json::json!({"quaternion": {"w": 2e6, "x": 0, "y": 0, "z": 0}})
        },
    ));
    assert_eq!(e.path, "obstacles[0].pose.orientation.quaternion.w");
}

/// The scenario's planner defaults (an empty `planner`) are the core's own defaults, which are
/// written once: in `planner`, `planner::safety` and `planner::guard`.
#[test]
fn the_scenario_planner_defaults_are_the_cores() {
    use nullspace::planner::guard::GuardSettings;
    use nullspace::planner::safety::SafetySettings;
    use nullspace::planner::{DEFAULT_K_MAX, DEFAULT_LAMBDA, PlannerSettings, Singularity};
    use nullspace::sim::scenario::PlannerSpec;
    let spec: PlannerSpec = serde_json::from_str("{}").unwrap();
    assert_eq!(spec, PlannerSpec::default());
    let core = PlannerSettings::<7>::default();
    assert_eq!((spec.k_max, spec.lambda), (DEFAULT_K_MAX, DEFAULT_LAMBDA));
    assert_eq!((core.k_max, core.lambda), (DEFAULT_K_MAX, DEFAULT_LAMBDA));
    assert_eq!(spec.singularity, Singularity::DEFAULT);
    assert_eq!(core.singularity, Singularity::DEFAULT);
    assert_eq!(
        (spec.objective, spec.coverage),
        (core.objective, core.coverage)
    );
    assert_eq!(spec.safety.to_settings(), SafetySettings::DEFAULT);
    assert_eq!(spec.safety.guard(), Some(GuardSettings::DEFAULT));
}

/// The settings the core has a type for are read into that type, with its defaults for what a
/// scenario leaves out and the errors of any other setting.
#[test]
fn core_settings_types_are_read_as_they_are() {
    use nullspace::frames::Prediction;
    use nullspace::geometry::Envelope;
    use nullspace::planner::{Coverage, Objective, Singularity};
    use nullspace::sim::scenario::PlannerSpec;
    let spec: PlannerSpec = serde_json::from_str(
        r#"{"prediction": "paper", "envelope": "paper", "objective": "paper",
            "coverage": "samples", "singularity": {"sigma_threshold": 0.1}}"#,
    )
    .unwrap();
    assert_eq!(spec.prediction, Prediction::Paper);
    assert_eq!(spec.envelope, Envelope::Paper);
    assert_eq!(spec.objective, Objective::Paper);
    assert_eq!(spec.coverage, Coverage::Samples);
    let s = spec.singularity;
    assert_eq!(
        (s.sigma_threshold, s.max_damping),
        (0.1, Singularity::DEFAULT.max_damping)
    );
    // And written back under the same names.
    let back = serde_json::to_value(spec).unwrap();
    assert_eq!(back["coverage"], "samples");
    assert_eq!(back["singularity"]["max_damping"], 0.05);
    // What a scenario misspells is refused through the real parser, with the path named.
    let e = err(&edited(|v| {
        v["planner"]["singularity"] = serde_json::json!({"max_dampng": 0.1})
    }));
    assert!(e.path.starts_with("planner.singularity"), "{e:?}");
    let e = err(&edited(|v| {
        v["planner"]["singularity"] = serde_json::json!({"max_damping": 11.0})
    }));
    assert_eq!(e.path, "planner.singularity.max_damping");
    let e = err(&edited(|v| {
        v["planner"]["coverage"] = serde_json::json!("everywhere")
    }));
    assert!(e.path.starts_with("planner.coverage"), "{e:?}");
}
