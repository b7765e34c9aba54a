//! `/sessions`: create, list, get, delete, control, step, target, planner, joints, history,
//! recording.

use axum::extract::{Path, State};
use axum::http::{StatusCode, header};
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::server::AppState;
use crate::server::command::{Op, Reply, Update};
use crate::server::error::{ApiError, ErrorBody, Json};
use crate::server::history::{HISTORY_CAPACITY, SessionHistory};
use crate::server::types::{
    ControlRequest, CreateSession, Empty, JointsRequest, Session, SessionList, StepCancelResponse,
    StepRequest, StepResponse, check_steps,
};
use crate::sim::PlannerPatch;
use crate::sim::recording::{SceneDescription, recording_bytes};
use crate::sim::scenario::TargetSpec;

/// The routes of this module.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(create, list))
        .routes(routes!(get, delete))
        .routes(routes!(control))
        .routes(routes!(step))
        .routes(routes!(cancel_step))
        .routes(routes!(put_target))
        .routes(routes!(patch_planner))
        .routes(routes!(put_joints))
        .routes(routes!(history))
        .routes(routes!(recording))
}

fn session_reply(r: Reply) -> Result<Json<Session>, ApiError> {
    match r {
        Reply::Session(s) => Ok(Json(*s)),
        _ => Err(ApiError::Internal),
    }
}

/// Creates a session from a scenario.
#[utoipa::path(
    post, path = "/sessions", operation_id = "create_session", tag = "sessions",
    request_body(content = CreateSession, example = json!({
        "scenario": {"name": "one-sphere", "initial_joints": [0, 1.1519, 0, -1.4661, 0, -0.8727, 1.57],
            "target": {"pose": {"position": [0.68, 0.55, 5.6]}},
            "obstacles": [{"id": "ball", "primitives": [{"shape": {"type": "sphere", "radius": 0.5}}],
                "pose": {"position": [0, 4.1, 2.6]}, "motion": {"type": "twist", "linear": [0, -0.03, 0]}}],
            "duration": 60},
        "mode": "lockstep"})),
    responses(
        (status = 201, description = "Created", body = Session,
         headers(("Location" = String, description = "/api/v1/sessions/{id}"))),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 413, description = "Body over 4 MiB", body = ErrorBody),
        (status = 422, description = "Invalid scenario (field = JSON path)", body = ErrorBody),
        (status = 429, description = "Too many sessions", body = ErrorBody),
        (status = 507, description = "The session's memory estimate does not fit the memory budget (`serve --memory-budget`); `error.memory` has the figures", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn create(
    State(state): State<AppState>,
    Json(req): Json<CreateSession>,
) -> Result<Response, ApiError> {
    let session = state.registry().create(req).await?;
    let location = format!("/api/v1/sessions/{}", session.id);
    Ok((
        StatusCode::CREATED,
        [(header::LOCATION, location)],
        Json(session),
    )
        .into_response())
}

/// Lists the sessions (without scenario and frame).
#[utoipa::path(
    get, path = "/sessions", operation_id = "list_sessions", tag = "sessions",
    responses(
        (status = 200, description = "Sessions in creation order", body = SessionList),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn list(State(state): State<AppState>) -> Json<SessionList> {
    Json(SessionList {
        sessions: state
            .registry()
            .list()
            .iter()
            .map(|h| h.summary())
            .collect(),
    })
}

/// One session: configuration, state, latest frame.
#[utoipa::path(
    get, path = "/sessions/{id}", operation_id = "get_session", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "The session", body = Session),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn get(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<Session>, ApiError> {
    Ok(Json(state.registry().find(&id)?.session().await?))
}

/// Deletes a session; subscribers get `session_deleted`, then their socket closes.
#[utoipa::path(
    delete, path = "/sessions/{id}", operation_id = "delete_session", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 204, description = "Deleted"),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn delete(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<StatusCode, ApiError> {
    state.registry().delete(&id).await?;
    Ok(StatusCode::NO_CONTENT)
}

/// Play, pause or reset (reset: t = 0 with the current configuration, paused).
#[utoipa::path(
    post, path = "/sessions/{id}/control", operation_id = "control_session", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    request_body(content = ControlRequest, example = json!({"action": "play", "speed": 2.0})),
    responses(
        (status = 200, description = "The session after the action", body = Session),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
        (status = 409, description = "Play on a lockstep or finished session", body = ErrorBody),
        (status = 422, description = "Invalid body", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn control(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Json(req): Json<ControlRequest>,
) -> Result<Json<Session>, ApiError> {
    let h = state.registry().find(&id)?;
    session_reply(
        h.call(Op::Control {
            action: req.action,
            speed: req.speed,
        })
        .await?,
    )
}

/// Takes ticks (lockstep sessions, or paused realtime ones); answers the last frame.
///
/// The ticks are taken a few milliseconds of computing at a time, the session answering other
/// requests in between (GET, updates, which apply from the next tick, pause, DELETE), so a long
/// request holds nothing up. `GET /sessions/{id}` shows it under way (`stepping`), and its
/// stream gets `step_progress` every 100 ms. A second request waits for the first. A cancel
/// (`POST /sessions/{id}/step/cancel`), pause, reset or DELETE stops it: it then answers 200
/// with the ticks it took and `stopped` naming why.
#[utoipa::path(
    post, path = "/sessions/{id}/step", operation_id = "step_session", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    request_body(content = StepRequest, example = json!({"steps": 10})),
    responses(
        (status = 200, description = "The last frame, the ticks taken, and why the request stopped early (null when it took them all)", body = StepResponse),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
        (status = 409, description = "A realtime session that is playing", body = ErrorBody),
        (status = 422, description = "steps outside 1..=100000", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn step(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Json(req): Json<StepRequest>,
) -> Result<Json<StepResponse>, ApiError> {
    let h = state.registry().find(&id)?;
    check_steps(req.steps, "steps")?;
    match h.call(Op::Step(req.steps)).await? {
        Reply::Step(r) => Ok(Json(*r)),
        _ => Err(ApiError::Internal),
    }
}

/// Stops the session's step requests (the one under way and those waiting); each answers the
/// ticks it took, with `stopped: "cancelled"`.
#[utoipa::path(
    post, path = "/sessions/{id}/step/cancel", operation_id = "cancel_step", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "How many step requests were stopped (0: none was under way) and the ticks they took", body = StepCancelResponse),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn cancel_step(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Json<StepCancelResponse>, ApiError> {
    let h = state.registry().find(&id)?;
    match h.call(Op::StepCancel).await? {
        Reply::StepCancelled(r) => Ok(Json(r)),
        _ => Err(ApiError::Internal),
    }
}

/// Replaces the target (pose + motion, or waypoints); applies at the next tick.
#[utoipa::path(
    put, path = "/sessions/{id}/target", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    request_body(content = TargetSpec, example = json!({
        "pose": {"position": [3.9, 1.6, 5.9], "orientation": {"euler_zyx": [-0.17, 0.03, -0.26]}},
        "motion": {"type": "twist", "linear": [-0.01, 0, 0]}})),
    responses(
        (status = 200, description = "The session", body = Session),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
        (status = 422, description = "Invalid target", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn put_target(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Json(target): Json<TargetSpec>,
) -> Result<Json<Session>, ApiError> {
    let h = state.registry().find(&id)?;
    session_reply(h.call(Update::Target { target }).await?)
}

/// Changes planner settings (k_max, lambda, sampling, envelope, avoidance).
#[utoipa::path(
    patch, path = "/sessions/{id}/planner", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    request_body(content = PlannerPatch, example = json!({"k_max": 0.2, "avoidance": true})),
    responses(
        (status = 200, description = "The session", body = Session),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
        (status = 422, description = "Invalid setting", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn patch_planner(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Json(patch): Json<PlannerPatch>,
) -> Result<Json<Session>, ApiError> {
    let h = state.registry().find(&id)?;
    session_reply(h.call(Update::Planner { planner: patch }).await?)
}

/// Measured joint angles, used instead of the integrated ones from the next tick.
#[utoipa::path(
    put, path = "/sessions/{id}/joints", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    request_body(content = JointsRequest, example = json!({"q": [0, 1.15, 0, -1.47, 0, -0.87, 1.57]})),
    responses(
        (status = 202, description = "Accepted", body = Empty),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
        (status = 422, description = "Invalid angles", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn put_joints(
    State(state): State<AppState>,
    Path(id): Path<String>,
    Json(req): Json<JointsRequest>,
) -> Result<(StatusCode, Json<Empty>), ApiError> {
    let h = state.registry().find(&id)?;
    h.call(Update::Joints { q: req.q }).await?;
    Ok((StatusCode::ACCEPTED, Json(Empty {})))
}

/// The session's kept frames, for replay: every frame while the run is short; once more than
/// the capacity (1024) were taken, evenly thinned (spacing `stride`, a power of two) from step 0,
/// always ending with the current frame.
#[utoipa::path(
    get, path = "/sessions/{id}/history", operation_id = "session_history", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "The kept frames in step order, ending with the current one", body = SessionHistory),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn history(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let h = state.registry().find(&id)?;
    let Reply::History(history) = h.call(Op::History).await? else {
        return Err(ApiError::Internal);
    };
    debug_assert!(history.frames.len() <= HISTORY_CAPACITY + 1);
    // Up to ~4 MB of JSON: written off the executor's threads.
    let body = tokio::task::spawn_blocking(move || history.to_json())
        .await
        .map_err(|_| ApiError::Internal)?;
    Ok(([(header::CONTENT_TYPE, "application/json")], body).into_response())
}

/// The session's kept frames as an MCAP recording.
///
/// What it holds is in docs/recordings.md: joint states in ROS 2's
/// `sensor_msgs/msg/JointState` (CDR), transforms and a 3-D scene as Foxglove `FrameTransforms`
/// and `SceneUpdate` (JSON), d̂, clearance, gain and safety as JSON channels with their JSON
/// Schemas; one message per kept frame on each. **Bounded**: it holds the frames the history
/// keeps (`GET /sessions/{id}/history`): every frame while the run is short; once more than
/// 1024 were taken, at most 1024 evenly thinned from step 0 (spacing `stride`, a power of two),
/// always ending with the current frame; none before the first tick (a valid recording with
/// channels and no messages). The scene draws the obstacles as the session describes them now.
#[utoipa::path(
    get, path = "/sessions/{id}/recording.mcap", operation_id = "session_recording", tag = "sessions",
    params(("id" = String, Path, description = "Session id")),
    responses(
        (status = 200, description = "An MCAP file (LZ4-compressed chunks, indexed) of the kept frames",
         content_type = "application/octet-stream", body = McapFile,
         headers(("Content-Disposition" = String, description = "attachment; filename=\"<name>-<id>.mcap\""))),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn recording(
    State(state): State<AppState>,
    Path(id): Path<String>,
) -> Result<Response, ApiError> {
    let h = state.registry().find(&id)?;
    let Reply::Session(session) = h.call(Op::Get).await? else {
        return Err(ApiError::Internal);
    };
    let Reply::History(history) = h.call(Op::History).await? else {
        return Err(ApiError::Internal);
    };
    debug_assert!(history.frames.len() <= HISTORY_CAPACITY + 1);
    let filename = format!("{}-{}.mcap", file_stem(&session.name), session.id);
    // ~1000 frames of scene and transforms: built off the executor's threads.
    let bytes = tokio::task::spawn_blocking(move || {
        let scene = SceneDescription::new(&session.scenario, session.key_points, session.links);
        recording_bytes(scene, &history.frames)
    })
    .await
    .map_err(|_| ApiError::Internal)?
    .map_err(|e| {
        tracing::error!(session = %id, error = %e, "recording");
        ApiError::Internal
    })?;
    Ok((
        [
            (header::CONTENT_TYPE, "application/octet-stream".to_string()),
            (
                header::CONTENT_DISPOSITION,
                format!("attachment; filename=\"{filename}\""),
            ),
        ],
        bytes,
    )
        .into_response())
}

/// The bytes of an MCAP file (the OpenAPI document's binary string).
#[derive(utoipa::ToSchema)]
#[schema(format = Binary)]
pub struct McapFile(pub String);

/// A session name as a file-name stem: `[A-Za-z0-9_.-]` kept, anything else `_`, at most 64.
fn file_stem(name: &str) -> String {
    let stem: String = name
        .chars()
        .take(64)
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    if stem.is_empty() {
        "session".into()
    } else {
        stem
    }
}
