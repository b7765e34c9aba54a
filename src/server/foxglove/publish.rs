//! What a Foxglove client may publish: an obstacle's pose, turned into the same
//! `PATCH /sessions/{id}/obstacles/{oid}` body REST takes ([`ObstaclePatch`], pose only, so the
//! twist is estimated from the previous pose update as REST does).
//!
//! ```text
//! topic    /sessions/{id}/obstacles/{oid}/pose          encoding json
//! payload  {"position": [x, y, z], "orientation": {"x", "y", "z", "w"}}          (ours)
//!        | {"position": {"x", "y", "z"}, "orientation": {"x", "y", "z", "w"}}   (foxglove.Pose)
//!        | {"timestamp"?, "frame_id"?, "pose": <foxglove.Pose>}                 (foxglove.PoseInFrame)
//! ```
//!
//! `orientation` may be left out (identity). Positions are metres in the arm's base frame: a
//! `frame_id` other than "", "base" or `{id}/base` is refused. The pose is then checked as every
//! PoseSpec is (finite, within 10 km, a unit quaternion within tolerance) by the session.

use serde::Deserialize;
use serde_json::{Map, Value};
use uuid::Uuid;

use crate::server::error::{ApiError, parse_json};
use crate::server::types::ObstaclePatch;
use crate::sim::scenario::PoseSpec;

/// A client channel's target: the session and the obstacle whose pose it publishes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct PoseTopic {
    /// The session.
    pub session: Uuid,
    /// The obstacle id.
    pub obstacle: String,
}

/// Reads `/sessions/{id}/obstacles/{oid}/pose`; `None` for any other topic.
pub fn parse_topic(topic: &str) -> Option<PoseTopic> {
    let rest = topic.strip_prefix("/sessions/")?;
    let (session, rest) = rest.split_once('/')?;
    let obstacle = rest.strip_prefix("obstacles/")?.strip_suffix("/pose")?;
    if obstacle.is_empty() || obstacle.contains('/') {
        return None;
    }
    Some(PoseTopic {
        session: Uuid::parse_str(session).ok()?,
        obstacle: obstacle.to_string(),
    })
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Xyz {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Xyzw {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

/// The obstacle patch a published message asks for. Errors name the field in the message.
pub fn parse_pose_message(session: Uuid, payload: &[u8]) -> Result<ObstaclePatch, ApiError> {
    let value: Value = parse_json(payload)?;
    let Value::Object(mut msg) = value else {
        return Err(ApiError::invalid("", "a pose message is a JSON object"));
    };
    let mut prefix = "";
    if msg.contains_key("pose") {
        // foxglove.PoseInFrame: the timestamp is the client's clock, not session time; unused.
        if let Some(frame) = msg.get("frame_id") {
            let ok = frame
                .as_str()
                .is_some_and(|f| f.is_empty() || f == "base" || f == format!("{session}/base"));
            if !ok {
                return Err(ApiError::invalid(
                    "frame_id",
                    format!(
                        "poses are in the arm's base frame: \"{session}/base\", \"base\" or \"\", got {frame}"
                    ),
                ));
            }
        }
        if let Some(key) = msg
            .keys()
            .find(|k| !["pose", "frame_id", "timestamp"].contains(&k.as_str()))
        {
            return Err(ApiError::invalid(
                key.clone(),
                "unknown field; a PoseInFrame has timestamp, frame_id, pose",
            ));
        }
        match msg.remove("pose") {
            Some(Value::Object(pose)) => msg = pose,
            _ => return Err(ApiError::invalid("pose", "must be an object")),
        }
        prefix = "pose.";
    }
    let spec = pose_spec(msg).map_err(|e| under(e, prefix))?;
    Ok(ObstaclePatch {
        pose: Some(spec),
        twist: None,
        t: None,
    })
}

/// `{position, orientation}` in either form, as the PoseSpec REST takes.
fn pose_spec(mut msg: Map<String, Value>) -> Result<PoseSpec, ApiError> {
    if let Some(key) = msg
        .keys()
        .find(|k| !["position", "orientation"].contains(&k.as_str()))
    {
        return Err(ApiError::invalid(
            key.clone(),
            "unknown field; a pose has position and orientation",
        ));
    }
    let position = match msg.remove("position") {
        None => return Err(ApiError::invalid("position", "missing")),
        Some(Value::Array(a)) => Value::Array(a),
        Some(v @ Value::Object(_)) => {
            let p: Xyz = parse_json(v.to_string().as_bytes()).map_err(|e| under(e, "position."))?;
            serde_json::json!([p.x, p.y, p.z])
        }
        Some(_) => {
            return Err(ApiError::invalid(
                "position",
                "must be [x, y, z] or {\"x\", \"y\", \"z\"}",
            ));
        }
    };
    let mut spec = serde_json::json!({ "position": position });
    match msg.remove("orientation") {
        None => {}
        Some(v @ Value::Object(_)) => {
            let q: Xyzw =
                parse_json(v.to_string().as_bytes()).map_err(|e| under(e, "orientation."))?;
            spec["orientation"] =
                serde_json::json!({"quaternion": {"w": q.w, "x": q.x, "y": q.y, "z": q.z}});
        }
        Some(_) => {
            return Err(ApiError::invalid(
                "orientation",
                "must be {\"x\", \"y\", \"z\", \"w\"}",
            ));
        }
    }
    parse_json(spec.to_string().as_bytes())
}

/// `e` with its field under `prefix` (`"pose."` + `position[0]`).
fn under(e: ApiError, prefix: &str) -> ApiError {
    match e {
        ApiError::Invalid { message, field } if !prefix.is_empty() => ApiError::Invalid {
            message,
            field: format!("{prefix}{field}").trim_end_matches('.').to_string(),
        },
        ApiError::Malformed {
            message,
            field: Some(field),
        } if !prefix.is_empty() => ApiError::Malformed {
            message,
            field: Some(format!("{prefix}{field}")),
        },
        other => other,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn id() -> Uuid {
        Uuid::parse_str("6f1c0a56-8f55-4a43-9f47-6f4bd4a3c3e1").expect("uuid")
    }

    fn field(e: ApiError) -> String {
        e.body().error.field.unwrap_or_default()
    }

    #[test]
    fn topics_name_a_session_and_an_obstacle() {
        let t = parse_topic(&format!("/sessions/{}/obstacles/ball/pose", id())).expect("topic");
        assert_eq!(t.session, id());
        assert_eq!(t.obstacle, "ball");
        for bad in [
            format!("/sessions/{}/obstacles//pose", id()),
            format!("/sessions/{}/obstacles/a/b/pose", id()),
            format!("/sessions/{}/joint_states", id()),
            "/sessions/not-a-uuid/obstacles/ball/pose".to_string(),
            "/obstacles/ball/pose".to_string(),
        ] {
            assert_eq!(parse_topic(&bad), None, "{bad}");
        }
    }

    #[test]
    fn the_three_forms_give_the_same_pose() {
        let ours = br#"{"position": [1, 2, 3], "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}"#;
        let pose = br#"{"position": {"x": 1, "y": 2, "z": 3}, "orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}"#;
        let in_frame = format!(
            r#"{{"timestamp": {{"sec": 1, "nsec": 0}}, "frame_id": "{}/base", "pose": {{"position": {{"x": 1, "y": 2, "z": 3}}}}}}"#,
            id()
        );
        let a = parse_pose_message(id(), ours).expect("ours");
        let b = parse_pose_message(id(), pose).expect("foxglove.Pose");
        let c = parse_pose_message(id(), in_frame.as_bytes()).expect("foxglove.PoseInFrame");
        assert_eq!(a, b);
        assert_eq!(a, c);
        let p = a.pose.expect("pose");
        assert_eq!(p.position, [1.0, 2.0, 3.0]);
        assert!(a.twist.is_none() && a.t.is_none());
    }

    #[test]
    fn bad_messages_name_their_field() {
        let cases: [(&[u8], &str); 7] = [
            (br#"{"position": [1, 2]}"#, "position"),
            (br#"{"position": {"x": 1, "y": 2}}"#, "position"),
            (br#"{"position": [1, 2, 3], "speed": 1}"#, "speed"),
            (
                br#"{"orientation": {"x": 0, "y": 0, "z": 0, "w": 1}}"#,
                "position",
            ),
            (
                br#"{"position": [1, 2, 3], "orientation": [0, 0, 0, 1]}"#,
                "orientation",
            ),
            (
                br#"{"pose": {"position": [1, 2, 3]}, "frame_id": "world"}"#,
                "frame_id",
            ),
            (
                br#"{"pose": {"position": {"x": "a", "y": 2, "z": 3}}}"#,
                "pose.position.x",
            ),
        ];
        for (text, want) in cases {
            let e =
                parse_pose_message(id(), text).expect_err(std::str::from_utf8(text).unwrap_or(""));
            assert!(
                field(e.clone()).starts_with(want),
                "{}: {:?}",
                String::from_utf8_lossy(text),
                e.body()
            );
        }
        assert!(parse_pose_message(id(), b"[1, 2, 3]").is_err());
        assert!(parse_pose_message(id(), b"not json").is_err());
    }
}
