//! REST routes under `/api/v1`, one module per resource, each exporting its `router()`; merged
//! in [`api_router`].

pub mod examples;
pub mod implicits;
pub mod obstacles;
pub mod sessions;
pub mod simulate;

use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use super::AppState;

/// Every `/api/v1` route with its OpenAPI description (paths relative to `/api/v1`).
pub fn api_router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .merge(sessions::router())
        .merge(obstacles::router())
        .merge(simulate::router())
        .merge(implicits::router())
        .merge(examples::router())
        .routes(routes!(super::ws::stream))
        .routes(routes!(super::rosbridge::rosbridge))
}
