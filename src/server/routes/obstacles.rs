//! `/sessions/{id}/obstacles/{oid}`: PUT adds or replaces, PATCH changes pose/twist, DELETE removes.

use axum::extract::{Path, State};
use axum::http::StatusCode;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::server::AppState;
use crate::server::command::{Reply, Update, obstacle_from_value};
use crate::server::error::{ApiError, ErrorBody, Json};
use crate::server::types::{ObstaclePatch, ObstacleResponse};
use crate::sim::scenario::ObstacleSpec;

/// The routes of this module.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(put, patch, delete))
}

fn obstacle_reply(r: Reply) -> Result<(bool, Json<ObstacleResponse>), ApiError> {
    match r {
        Reply::Obstacle { created, spec } => {
            Ok((created, Json(ObstacleResponse { obstacle: *spec })))
        }
        _ => Err(ApiError::Internal),
    }
}

/// Adds or replaces an obstacle (its `id` may be omitted; if present it must equal `oid`).
#[utoipa::path(
    put, path = "/sessions/{id}/obstacles/{oid}", operation_id = "put_obstacle", tag = "obstacles",
    params(("id" = String, Path, description = "Session id"), ("oid" = String, Path, description = "Obstacle id, `[A-Za-z0-9_.-]{1,64}`", pattern = r"^[A-Za-z0-9_.-]{1,64}$")),
    request_body(content = ObstacleSpec, example = json!({
        "primitives": [{"shape": {"type": "sphere", "radius": 0.4}}],
        "pose": {"position": [1.0, 2.0, 3.0]},
        "motion": {"type": "twist", "linear": [0, -0.05, 0]}})),
    responses(
        (status = 201, description = "Added", body = ObstacleResponse),
        (status = 200, description = "Replaced", body = ObstacleResponse),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session", body = ErrorBody),
        (status = 422, description = "Invalid obstacle", body = ErrorBody),
        (status = 429, description = "1000 obstacles already", body = ErrorBody),
        (status = 507, description = "An added or grown obstacle does not fit the memory budget; `error.memory` has the figures", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn put(
    State(state): State<AppState>,
    Path((id, oid)): Path<(String, String)>,
    Json(body): Json<serde_json::Value>,
) -> Result<(StatusCode, Json<ObstacleResponse>), ApiError> {
    let h = state.registry().find(&id)?;
    let spec = obstacle_from_value(&oid, body)?;
    let (created, body) = obstacle_reply(h.call(Update::ObstaclePut { obstacle: spec }).await?)?;
    Ok((
        if created {
            StatusCode::CREATED
        } else {
            StatusCode::OK
        },
        body,
    ))
}

/// Changes an obstacle's pose and/or twist at session time `t`. A pose without a twist
/// estimates the twist from the previous pose update: v = Δp/Δt, ω = log(R_new·R_oldᵀ)/Δt
/// (a pose stops a waypoint motion); a twist without a pose sets a waypoint obstacle off from
/// where its waypoints have brought it, which becomes its spec's `pose`.
#[utoipa::path(
    patch, path = "/sessions/{id}/obstacles/{oid}", operation_id = "patch_obstacle", tag = "obstacles",
    params(("id" = String, Path, description = "Session id"), ("oid" = String, Path, description = "Obstacle id, `[A-Za-z0-9_.-]{1,64}`", pattern = r"^[A-Za-z0-9_.-]{1,64}$")),
    request_body(content = ObstaclePatch, example = json!({"pose": {"position": [0.5, 3.9, 2.7]}, "t": 12.5})),
    responses(
        (status = 200, description = "Patched", body = ObstacleResponse),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session or obstacle", body = ErrorBody),
        (status = 422, description = "Invalid pose, twist or t", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn patch(
    State(state): State<AppState>,
    Path((id, oid)): Path<(String, String)>,
    Json(patch): Json<ObstaclePatch>,
) -> Result<Json<ObstacleResponse>, ApiError> {
    let h = state.registry().find(&id)?;
    obstacle_reply(h.call(Update::patch(oid, patch)).await?).map(|r| r.1)
}

/// Removes an obstacle.
#[utoipa::path(
    delete, path = "/sessions/{id}/obstacles/{oid}", operation_id = "delete_obstacle", tag = "obstacles",
    params(("id" = String, Path, description = "Session id"), ("oid" = String, Path, description = "Obstacle id, `[A-Za-z0-9_.-]{1,64}`", pattern = r"^[A-Za-z0-9_.-]{1,64}$")),
    responses(
        (status = 204, description = "Removed"),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "Unknown session or obstacle", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn delete(
    State(state): State<AppState>,
    Path((id, oid)): Path<(String, String)>,
) -> Result<StatusCode, ApiError> {
    let h = state.registry().find(&id)?;
    h.call(Update::ObstacleDelete { id: oid }).await?;
    Ok(StatusCode::NO_CONTENT)
}
