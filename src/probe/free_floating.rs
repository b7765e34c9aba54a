//! `nullspace probe FILE` for free-floating files (`../shared/vectors/ff_vectors_shared.json`):
//! mass properties, base pose and joint state in; H_b, H_bm, J_b, J_m, J_g and the twists out.
//!
//! A file is a free-floating one when its cases' `inputs` carry `mass` (or its `meta.conventions`
//! describe `T_b_mount`); [`crate::probe::probe`] dispatches here. Conventions are the file's `meta`
//! (see [`crate::kinematics::free_floating`]): world-frame twists [v; ω]; `inputs.base_pose.q` a
//! scalar-first unit quaternion {w, x, y, z} of the base CoM frame and `r0` its world position;
//! `inputs.T_b_mount.T` (authoritative; else `q` + `p`) the pose of DH frame 0 in the base CoM frame;
//! `inputs.mass.base` {m, I} and `inputs.mass.links[i]` {m, c, I} with c and I in DH frame i+1.
//! The DH table comes from `meta.dh` (`alpha_deg` or `alpha_rad`, `a_m` or `a`, `d_m` or `d`,
//! optional `theta_offset`, radians).
//!
//! Output per case (matrices row-major, lists of rows): `H_b`, `H_bm`, `J_b`, `J_m`, `J_g`,
//! `base_map`, `base_twist`, `ee_twist`, and `p_e`, `R_e`, `r_g`, `M_total`, `link_com_world`
//! (base CoM then links 1..7).

use nalgebra::{Matrix3, Quaternion, SMatrix, SVector, Translation3, UnitQuaternion, Vector3};
use serde_json::{Value, json};

use super::read::{ProbeError, each_case, field_err, fixed, get, number};
use crate::frames::{self, Pose};
use crate::kinematics::free_floating::{FreeFloatingError, FreeFloatingModel, RigidBodyInertia};
use crate::kinematics::{Arm, DhRow, KeyPointSampling, frame_origin_anchors};

/// Joints of the probe's arm (the vectors' DH table has 7 rows).
const N: usize = 7;

/// Whether `root` is a free-floating probe file (its cases carry mass properties).
pub fn is_free_floating(root: &Value) -> bool {
    let first_inputs_have_mass = root
        .get("cases")
        .and_then(Value::as_array)
        .and_then(|c| c.first())
        .and_then(|c| c.get("inputs"))
        .is_some_and(|i| i.get("mass").is_some());
    let meta_has_mount = root.pointer("/meta/conventions/T_b_mount").is_some();
    first_inputs_have_mass || meta_has_mount
}

fn first_of<'a>(
    v: &'a Value,
    keys: &[&str],
    path: &str,
) -> Result<(&'a Value, String), ProbeError> {
    keys.iter()
        .find_map(|k| v.get(*k).map(|x| (x, format!("{path}.{k}"))))
        .ok_or_else(|| field_err(&format!("{path}.{}", keys[0]), "missing"))
}

fn arm_from_meta(meta: &Value) -> Result<Arm<N>, ProbeError> {
    let dh = get(meta, "dh", "meta")?;
    let alpha = match dh.get("alpha_deg") {
        Some(v) => fixed::<N>(v, "meta.dh.alpha_deg")?.map(f64::to_radians),
        None => fixed::<N>(get(dh, "alpha_rad", "meta.dh")?, "meta.dh.alpha_rad")?,
    };
    let (a, a_path) = first_of(dh, &["a_m", "a"], "meta.dh")?;
    let a = fixed::<N>(a, &a_path)?;
    let (d, d_path) = first_of(dh, &["d_m", "d"], "meta.dh")?;
    let d = fixed::<N>(d, &d_path)?;
    let offset = match dh.get("theta_offset") {
        Some(v) => fixed::<N>(v, "meta.dh.theta_offset")?,
        None => [0.0; N],
    };
    let rows: [DhRow; N] = std::array::from_fn(|i| DhRow {
        a: a[i],
        alpha: alpha[i],
        d: d[i],
        offset: offset[i],
    });
    Ok(Arm::new(
        rows,
        frame_origin_anchors(N),
        KeyPointSampling::Paper,
    )?)
}

fn matrix3(v: &Value, path: &str) -> Result<Matrix3<f64>, ProbeError> {
    let rows = v
        .as_array()
        .filter(|r| r.len() == 3)
        .ok_or_else(|| field_err(path, "must be a 3x3 matrix (3 rows)"))?;
    let mut m = Matrix3::zeros();
    for (r, row) in rows.iter().enumerate() {
        let xs = fixed::<3>(row, &format!("{path}[{r}]"))?;
        for (c, x) in xs.into_iter().enumerate() {
            m[(r, c)] = x;
        }
    }
    Ok(m)
}

/// A scalar-first unit quaternion {w, x, y, z}; within 1e-6 of unit norm, then normalised.
fn quaternion(v: &Value, path: &str) -> Result<UnitQuaternion<f64>, ProbeError> {
    let c = |k: &str| number(get(v, k, path)?, &format!("{path}.{k}"));
    let q = Quaternion::new(c("w")?, c("x")?, c("y")?, c("z")?);
    if (q.norm() - 1.0).abs() > 1e-6 {
        return Err(field_err(
            path,
            &format!("must be a unit quaternion (norm {})", q.norm()),
        ));
    }
    Ok(UnitQuaternion::from_quaternion(q))
}

/// `T_b_mount`: its 4×4 `T` (authoritative) or else `q` + `p`.
fn mount_pose(v: &Value, path: &str) -> Result<Pose, ProbeError> {
    let Some(t) = v.get("T") else {
        let q = quaternion(get(v, "q", path)?, &format!("{path}.q"))?;
        let p = Vector3::from(fixed::<3>(get(v, "p", path)?, &format!("{path}.p"))?);
        return Ok(Pose::from_parts(Translation3::from(p), q));
    };
    let tp = format!("{path}.T");
    let rows = t
        .as_array()
        .filter(|r| r.len() == 4)
        .ok_or_else(|| field_err(&tp, "must be a 4x4 matrix (4 rows)"))?;
    let rows: Vec<[f64; 4]> = rows
        .iter()
        .enumerate()
        .map(|(r, row)| fixed::<4>(row, &format!("{tp}[{r}]")))
        .collect::<Result<_, _>>()?;
    if rows[3] != [0.0, 0.0, 0.0, 1.0] {
        return Err(field_err(&format!("{tp}[3]"), "must be [0, 0, 0, 1]"));
    }
    let r = Matrix3::from_fn(|i, j| rows[i][j]);
    if (r.transpose() * r - Matrix3::identity()).amax() > 1e-9 || r.determinant() <= 0.0 {
        return Err(field_err(&tp, "its upper-left 3x3 must be a rotation"));
    }
    let p = Vector3::new(rows[0][3], rows[1][3], rows[2][3]);
    Ok(frames::pose_from_parts(&p, &r))
}

fn body(v: &Value, path: &str, with_com: bool) -> Result<RigidBodyInertia, ProbeError> {
    let mass = number(get(v, "m", path)?, &format!("{path}.m"))?;
    let com = if with_com {
        Vector3::from(fixed::<3>(get(v, "c", path)?, &format!("{path}.c"))?)
    } else {
        Vector3::zeros()
    };
    let inertia = matrix3(get(v, "I", path)?, &format!("{path}.I"))?;
    Ok(RigidBodyInertia::new(mass, com, inertia))
}

fn model_error(e: FreeFloatingError, path: &str) -> ProbeError {
    match e {
        FreeFloatingError::Invalid { field, reason } => ProbeError::Field {
            field: format!("{path}.{field}"),
            reason,
        },
        other => ProbeError::Field {
            field: path.to_string(),
            reason: other.to_string(),
        },
    }
}

fn rows<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>) -> Vec<Vec<f64>> {
    (0..R)
        .map(|r| (0..C).map(|c| m[(r, c)]).collect())
        .collect()
}

fn vec3(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

/// Evaluate one free-floating case (its `inputs`) and return the `outputs` object.
pub fn probe_free_floating_case(
    arm: &Arm<N>,
    inputs: &Value,
    path: &str,
) -> Result<Value, ProbeError> {
    let bp = format!("{path}.base_pose");
    let base_pose = get(inputs, "base_pose", path)?;
    let rotation = quaternion(get(base_pose, "q", &bp)?, &format!("{bp}.q"))?;
    let r0 = Vector3::from(fixed::<3>(get(base_pose, "r0", &bp)?, &format!("{bp}.r0"))?);
    let pose_world_base = Pose::from_parts(Translation3::from(r0), rotation);
    let pose_base_mount = mount_pose(
        get(inputs, "T_b_mount", path)?,
        &format!("{path}.T_b_mount"),
    )?;

    let mp = format!("{path}.mass");
    let mass = get(inputs, "mass", path)?;
    let base = body(get(mass, "base", &mp)?, &format!("{mp}.base"), false)?;
    let links_json = get(mass, "links", &mp)?
        .as_array()
        .filter(|l| l.len() == N)
        .ok_or_else(|| {
            field_err(
                &format!("{mp}.links"),
                &format!("must be an array of {N} links"),
            )
        })?;
    let mut links = [base; N];
    for (i, (slot, l)) in links.iter_mut().zip(links_json).enumerate() {
        *slot = body(l, &format!("{mp}.links[{i}]"), true)?;
    }
    let model =
        FreeFloatingModel::new(base, pose_base_mount, links).map_err(|e| model_error(e, &mp))?;

    let q = SVector::<f64, N>::from(fixed::<N>(
        get(inputs, "theta", path)?,
        &format!("{path}.theta"),
    )?);
    let qdot = SVector::<f64, N>::from(fixed::<N>(
        get(inputs, "theta_dot", path)?,
        &format!("{path}.theta_dot"),
    )?);
    let ff = model
        .jacobians(arm, &pose_world_base, &q)
        .map_err(|e| model_error(e, &mp))?;
    let cfg = model.configuration(arm, &pose_world_base, &q);
    let mut coms = vec![vec3(&r0)];
    coms.extend(cfg.positions_world_link_com.iter().map(vec3));
    Ok(json!({
        "H_b": rows(&ff.h_b),
        "H_bm": rows(&ff.h_bm),
        "J_b": rows(&ff.j_b),
        "J_m": rows(&ff.j_m),
        "J_g": rows(&ff.j_g),
        "base_map": rows(&ff.base_map),
        "base_twist": ff.base_twist(&qdot).as_slice(),
        "ee_twist": ff.ee_twist(&qdot).as_slice(),
        "p_e": vec3(&ff.position_world_ee),
        "R_e": rows(&ff.rotation_world_ee),
        "r_g": vec3(&ff.position_world_system_com),
        "M_total": ff.total_mass,
        "link_com_world": coms,
    }))
}

/// Evaluate every case of a free-floating probe file: `{"cases": [{"id", "outputs"}]}`.
pub fn probe_free_floating(root: &Value) -> Result<Value, ProbeError> {
    let arm = arm_from_meta(get(root, "meta", "")?)?;
    each_case(root, |inputs, path| {
        probe_free_floating_case(&arm, inputs, path)
    })
}
