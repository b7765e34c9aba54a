//! `POST /implicits`: a scenario's obstacles as the planner would evaluate them (each primitive's
//! implicit surface under the envelope in force), without a session — for a viewer replaying a
//! trace file beside its scenario, which has the shapes but not the envelope's numbers.

use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::server::AppState;
use crate::server::error::{ApiError, ErrorBody, Json};
use crate::server::types::ImplicitsResponse;
use crate::sim::implicit::implicits;
use crate::sim::{Scenario, Simulation};

/// The routes of this module.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(scenario_implicits))
}

/// The implicit surfaces of a scenario's obstacles at t = 0 (as `Session.implicits`).
#[utoipa::path(
    post, path = "/implicits", operation_id = "scenario_implicits", tag = "simulate",
    request_body(content = Scenario, description = "A scenario, as `nullspace simulate` reads it"),
    responses(
        (status = 200, description = "Per obstacle, the implicit surface of every primitive", body = ImplicitsResponse),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 413, description = "Body over 4 MiB", body = ErrorBody),
        (status = 422, description = "Invalid scenario (field = JSON path)", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn scenario_implicits(
    Json(scenario): Json<Scenario>,
) -> Result<Json<ImplicitsResponse>, ApiError> {
    // The same shapes a session of this scenario starts with (Simulation validates it).
    let sim = Simulation::new(&scenario).map_err(|e| ApiError::from_validation(e, ""))?;
    Ok(Json(ImplicitsResponse {
        implicits: implicits(&sim),
    }))
}
