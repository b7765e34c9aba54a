//! `nullspace probe FILE`: evaluate the planning core on the probe cases of
//! `../shared/vectors/README.md` and print every intermediate as JSON.
//!
//! The probe follows the vectors' conventions exactly: the paper's arm from `meta.dh`, the paper's
//! envelopes (exponents as given), the paper's X-Y-Z Euler prediction of obstacle poses, and the
//! exact pseudo-inverse (no damping). A file with `"meta"` describing the free-floating robot is
//! told apart by its content (see [`crate::kinematics`] for the fixed-base quantities used here).

use nalgebra::{Isometry3, SVector, Vector3, Vector6};
use serde_json::{Value, json};

use crate::frames::{self, Pose, Twist};
use crate::geometry::{Envelope, ObstacleShape, Primitive, prefix_field};
use crate::kinematics::{Arm, DhRow, KeyPointSampling, paper_anchors};
use crate::planner::{Planner, PlannerSettings, StepInput};

pub mod free_floating;
mod read;

pub use read::ProbeError;
use read::{each_case, field_err, fixed, get, num_at};

/// A primitive from the vectors' shape object (`type` and its parameters).
fn shape(v: &Value, path: &str) -> Result<Primitive, ProbeError> {
    let kind = get(v, "type", path)?
        .as_str()
        .ok_or_else(|| field_err(&format!("{path}.type"), "must be a string"))?;
    let n = |key: &str| num_at(v, key, path);
    let p = match kind {
        "sphere" => Primitive::Sphere { radius: n("R")? },
        "ellipsoid" => Primitive::Ellipsoid {
            semi_axes: [n("a")?, n("b")?, n("c")?],
        },
        "cylinder" => Primitive::Cylinder {
            radius: n("R")?,
            half_height: n("H")?,
        },
        "cuboid" => Primitive::Cuboid {
            half_extents: [n("a")?, n("b")?, n("c")?],
        },
        "superquadric" => Primitive::Superquadric {
            semi_axes: [n("h1")?, n("h2")?, n("h3")?],
            half_exponents: [n("m")?, n("n")?, n("p")?],
        },
        "cone_paper" => Primitive::ConePaper {
            d: n("d")?,
            c: n("c")?,
        },
        "truncated_cone" => Primitive::TruncatedCone {
            r_mid: n("rm")?,
            slope: n("s")?,
            half_height: n("c")?,
        },
        other => {
            return Err(field_err(
                &format!("{path}.type"),
                &format!("unknown shape {other:?}"),
            ));
        }
    };
    p.validate()
        .map_err(|e| prefix_field(e, &format!("{path}.")))?;
    Ok(p)
}

struct ProbeObstacle {
    shape: ObstacleShape,
    position: Vector3<f64>,
    psi_xyz: Vector3<f64>,
    twist: Twist,
}

fn obstacle(v: &Value, path: &str) -> Result<ProbeObstacle, ProbeError> {
    let prims = get(v, "primitives", path)?
        .as_array()
        .ok_or_else(|| field_err(&format!("{path}.primitives"), "must be an array"))?;
    let mut placed = Vec::with_capacity(prims.len());
    for (j, prim) in prims.iter().enumerate() {
        let pp = format!("{path}.primitives[{j}]");
        let s = shape(get(prim, "shape", &pp)?, &format!("{pp}.shape"))?;
        let offset_p = Vector3::from(fixed::<3>(
            get(prim, "offset_p", &pp)?,
            &format!("{pp}.offset_p"),
        )?);
        let offset_psi = Vector3::from(fixed::<3>(
            get(prim, "offset_psi_xyz", &pp)?,
            &format!("{pp}.offset_psi_xyz"),
        )?);
        let pose =
            frames::pose_from_parts(&offset_p, &frames::rotation_from_euler_xyz(&offset_psi));
        // An exact identity stays exact (the fast path skips the transform).
        let pose = if offset_p == Vector3::zeros() && offset_psi == Vector3::zeros() {
            Isometry3::identity()
        } else {
            pose
        };
        placed.push((s, pose));
    }
    let margin = num_at(v, "margin", path)?;
    let weight = num_at(v, "weight", path)?;
    let shape = ObstacleShape::new(&placed, margin, weight, Envelope::Paper)
        .map_err(|e| prefix_field(e, &format!("{path}.")))?;
    Ok(ProbeObstacle {
        shape,
        position: Vector3::from(fixed::<3>(get(v, "p", path)?, &format!("{path}.p"))?),
        psi_xyz: Vector3::from(fixed::<3>(
            get(v, "psi_xyz", path)?,
            &format!("{path}.psi_xyz"),
        )?),
        twist: Twist::new(
            Vector3::from(fixed::<3>(get(v, "v", path)?, &format!("{path}.v"))?),
            Vector3::from(fixed::<3>(
                get(v, "omega", path)?,
                &format!("{path}.omega"),
            )?),
        ),
    })
}

fn arm_from_meta(meta: &Value, sampling: KeyPointSampling) -> Result<Arm<7>, ProbeError> {
    let dh = get(meta, "dh", "meta")?;
    let alpha = fixed::<7>(get(dh, "alpha_rad", "meta.dh")?, "meta.dh.alpha_rad")?;
    let a = fixed::<7>(get(dh, "a", "meta.dh")?, "meta.dh.a")?;
    let d = fixed::<7>(get(dh, "d", "meta.dh")?, "meta.dh.d")?;
    let offset = match dh.get("theta_offset") {
        Some(v) => fixed::<7>(v, "meta.dh.theta_offset")?,
        None => [0.0; 7],
    };
    let rows: [DhRow; 7] = std::array::from_fn(|i| DhRow {
        a: a[i],
        alpha: alpha[i],
        d: d[i],
        offset: offset[i],
    });
    Ok(Arm::new(rows, paper_anchors(d[3]), sampling)?)
}

fn mat_rows<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|r| (0..C).map(|c| m[(r, c)]).collect())
        .collect()
}

fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Evaluate one case (its `inputs`) and return the `outputs` object.
pub fn probe_case(meta: &Value, inputs: &Value, path: &str) -> Result<Value, ProbeError> {
    let arm = arm_from_meta(meta, KeyPointSampling::Paper)?;
    let arm_n2 = arm_from_meta(meta, KeyPointSampling::PerSegment(2))?;
    let q = SVector::<f64, 7>::from(fixed::<7>(
        get(inputs, "theta", path)?,
        &format!("{path}.theta"),
    )?);
    let dt = num_at(inputs, "dt", path)?;
    let xdot = Vector6::from(fixed::<6>(
        get(inputs, "xdot_e", path)?,
        &format!("{path}.xdot_e"),
    )?);
    // The vectors' conventions are the paper's method exactly.
    let settings = PlannerSettings::<7> {
        k_max: num_at(inputs, "k_m", path)?,
        lambda: num_at(inputs, "lambda", path)?,
        ..PlannerSettings::paper()
    };
    let obstacles_json = get(inputs, "obstacles", path)?
        .as_array()
        .ok_or_else(|| field_err(&format!("{path}.obstacles"), "must be an array"))?;
    let mut shapes = Vec::new();
    let mut poses: Vec<Pose> = Vec::new();
    let mut predicted = Vec::new();
    for (i, o) in obstacles_json.iter().enumerate() {
        let op = format!("{path}.obstacles[{i}]");
        let ob = obstacle(o, &op)?;
        let psi_next = frames::predict_euler_xyz_paper(&ob.psi_xyz, &ob.twist.angular, dt)
            .map_err(|source| ProbeError::Frame {
                field: format!("{op}.psi_xyz"),
                source,
            })?;
        let p_next = ob.position + ob.twist.linear * dt;
        let r_next = frames::rotation_from_euler_xyz(&psi_next);
        predicted
            .push(json!({"p": vec3(&p_next), "psi_xyz": vec3(&psi_next), "R": mat_rows(&r_next)}));
        poses.push(frames::pose_from_parts(&p_next, &r_next));
        shapes.push(ob.shape);
    }

    let mut planner = Planner::<7>::new();
    let at = arm.posed(&q);
    planner.step(&at, &StepInput::new(&shapes, &poses, xdot), &settings);
    let sigma_min = planner.sigma_min();
    let report = planner.report().clone();
    let frames_ = at.frames();

    // Per obstacle × key point S (min over primitives) and its argmin, as the vectors lay them out.
    let mut s_table = Vec::new();
    let mut s_prim = Vec::new();
    for (shape, pose) in shapes.iter().zip(&poses) {
        let r = pose.rotation.to_rotation_matrix();
        let (row, prow): (Vec<f64>, Vec<usize>) = report
            .key_points
            .iter()
            .map(|p| shape.value(&r.matrix().tr_mul(&(p - pose.translation.vector))))
            .unzip();
        s_table.push(row);
        s_prim.push(prow);
    }
    let names: Vec<&str> = arm.key_points().iter().map(|k| k.name.as_str()).collect();
    let active = report.active.map(|a| {
        json!({"obstacle": a.obstacle, "point": a.point, "point_name": names[a.point], "primitive": a.primitive})
    });
    let kp_jac: Vec<_> = (0..arm.key_points().len())
        .map(|k| mat_rows(&arm.key_point_jacobian(frames_, k)))
        .collect();

    let mut planner_n2 = Planner::<7>::new();
    let r2 = planner_n2.step(
        &arm_n2.posed(&q),
        &StepInput::new(&shapes, &poses, xdot),
        &settings,
    );
    let sampled = json!({
        "point_names": arm_n2.key_points().iter().map(|k| k.name.clone()).collect::<Vec<_>>(),
        "points": r2.key_points.iter().map(vec3).collect::<Vec<_>>(),
        "d_hat": r2.d_hat,
        "d_hat_min": r2.d_hat_min,
        "active": r2.active.map(|a| json!({"obstacle": a.obstacle, "point": a.point, "point_name": arm_n2.key_points()[a.point].name, "primitive": a.primitive})),
        "gradH": r2.grad_h.as_slice(),
        "k": r2.k,
        "theta_dot": r2.qdot.as_slice(),
    });

    Ok(json!({
        "T0i": (1..=7).map(|i| frames_.homogeneous(i)).collect::<Vec<_>>(),
        "key_points": report.key_points.iter().map(vec3).collect::<Vec<_>>(),
        "key_point_jacobians": kp_jac,
        "J": mat_rows(&report.jacobian),
        "sigma_min": sigma_min,
        "damping": report.damping,
        "predicted_poses": predicted,
        "S": s_table,
        "S_primitive": s_prim,
        "d_tilde": report.d_tilde,
        "d_hat": report.d_hat,
        "d_hat_min": report.d_hat_min,
        "active": active,
        "gradH": report.grad_h.as_slice(),
        "k": report.k,
        "theta_dot": report.qdot.as_slice(),
        "sampled_n2": sampled,
    }))
}

/// Evaluate every case of a probe file: `{"cases": [{"id", "outputs"}]}`.
pub fn probe(text: &str) -> Result<Value, ProbeError> {
    let root: Value = serde_json::from_str(text)?;
    if free_floating::is_free_floating(&root) {
        return free_floating::probe_free_floating(&root);
    }
    let meta = get(&root, "meta", "")?;
    each_case(&root, |inputs, path| probe_case(meta, inputs, path))
}
