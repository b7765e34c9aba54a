//! REST routes under `/api/v1`, one module per resource, each exporting its `router()`; merged
//! in [`api_router`].

pub mod examples;
pub mod obstacles;
pub mod sessions;
pub mod simulate;

use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;
use super::error::{ApiError, parse_json};
use super::sessions::{Op, Reply, SessionHandle};
use crate::sim::scenario::ObstacleSpec;

/// Every `/api/v1` route with its OpenAPI description (paths relative to `/api/v1`).
pub fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .merge(sessions::router())
        .merge(obstacles::router())
        .merge(simulate::router())
        .merge(examples::router())
        .routes(routes!(super::ws::stream))
        .routes(routes!(super::rosbridge::rosbridge))
}

/// Runs an operation on a session (the one path for REST and WebSocket).
pub async fn session_op(handle: &SessionHandle, op: Op) -> Result<Reply, ApiError> {
    handle.call(op).await
}

/// An ObstacleSpec from a JSON value whose `id` may be omitted (if present it must equal `id`).
pub fn obstacle_from_value(
    id: &str,
    mut value: serde_json::Value,
) -> Result<ObstacleSpec, ApiError> {
    let Some(obj) = value.as_object_mut() else {
        return Err(ApiError::invalid("", "an obstacle must be a JSON object"));
    };
    match obj.get("id") {
        None => {
            obj.insert("id".into(), serde_json::Value::String(id.to_string()));
        }
        Some(serde_json::Value::String(s)) if s == id => {}
        Some(_) => {
            return Err(ApiError::invalid(
                "id",
                format!("must equal the id of the path ({id:?}) or be omitted"),
            ));
        }
    }
    let text = serde_json::to_vec(&value).map_err(|_| ApiError::Internal)?;
    parse_json(&text)
}
