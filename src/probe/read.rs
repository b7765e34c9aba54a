//! Reading a probe file's JSON: values by path, each error naming the field.

use serde_json::{Value, json};

use crate::geometry::GeometryError;

/// Errors reading a probe file; `field` is a JSON path.
#[derive(Debug, thiserror::Error)]
pub enum ProbeError {
    /// The file is not JSON.
    #[error("not JSON: {0}")]
    Json(#[from] serde_json::Error),
    /// A value is missing or of the wrong type.
    #[error("{field}: {reason}")]
    Field {
        /// JSON path.
        field: String,
        /// What is wrong.
        reason: String,
    },
    /// A shape is invalid.
    #[error("{0}")]
    Geometry(#[from] GeometryError),
    /// The arm is invalid.
    #[error("{0}")]
    Kinematics(#[from] crate::kinematics::KinematicsError),
    /// The prediction hit the X-Y-Z Euler singularity.
    #[error("{field}: {source}")]
    Frame {
        /// JSON path.
        field: String,
        /// The singularity.
        source: crate::frames::FrameError,
    },
}

pub(super) fn field_err(field: &str, reason: &str) -> ProbeError {
    ProbeError::Field {
        field: field.to_string(),
        reason: reason.to_string(),
    }
}

pub(super) fn get<'a>(v: &'a Value, key: &str, path: &str) -> Result<&'a Value, ProbeError> {
    v.get(key)
        .ok_or_else(|| field_err(&format!("{path}.{key}"), "missing"))
}

pub(super) fn number(v: &Value, path: &str) -> Result<f64, ProbeError> {
    let x = v
        .as_f64()
        .ok_or_else(|| field_err(path, "must be a number"))?;
    if !x.is_finite() {
        return Err(field_err(path, "must be finite"));
    }
    Ok(x)
}

pub(super) fn numbers(v: &Value, path: &str) -> Result<Vec<f64>, ProbeError> {
    let arr = v
        .as_array()
        .ok_or_else(|| field_err(path, "must be an array"))?;
    arr.iter()
        .enumerate()
        .map(|(i, x)| number(x, &format!("{path}[{i}]")))
        .collect()
}

pub(super) fn fixed<const K: usize>(v: &Value, path: &str) -> Result<[f64; K], ProbeError> {
    let xs = numbers(v, path)?;
    xs.try_into().map_err(|xs: Vec<f64>| {
        field_err(path, &format!("must have {K} numbers, got {}", xs.len()))
    })
}

pub(super) fn num_at(v: &Value, key: &str, path: &str) -> Result<f64, ProbeError> {
    number(get(v, key, path)?, &format!("{path}.{key}"))
}

/// `{"cases": [{"id", "outputs"}]}`: `case` evaluated on each case's `inputs` (given their path).
pub(super) fn each_case(
    root: &Value,
    mut case: impl FnMut(&Value, &str) -> Result<Value, ProbeError>,
) -> Result<Value, ProbeError> {
    let cases = get(root, "cases", "")?
        .as_array()
        .ok_or_else(|| field_err("cases", "must be an array"))?;
    let mut out = Vec::with_capacity(cases.len());
    for (i, c) in cases.iter().enumerate() {
        let path = format!("cases[{i}]");
        let id = get(c, "id", &path)?.clone();
        let outputs = case(get(c, "inputs", &path)?, &format!("{path}.inputs"))?;
        out.push(json!({"id": id, "outputs": outputs}));
    }
    Ok(json!({"cases": out}))
}
