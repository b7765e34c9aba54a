//! `GET /examples[/{name}]`: the scenarios of `api/examples/`, built into the binary.

use axum::extract::Path;
use axum::http::header;
use axum::response::{IntoResponse, Response};
use include_dir::{Dir, include_dir};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::server::AppState;
use crate::server::error::{ApiError, ErrorBody, Json};
use crate::server::types::{ExampleInfo, ExampleList};
use crate::sim::Scenario;

static EXAMPLES: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/api/examples");

/// The text of a built-in example by name (file name without `.json`).
pub fn example_text(name: &str) -> Option<&'static str> {
    EXAMPLES
        .get_file(format!("{name}.json"))
        .filter(|_| !name.contains('/'))
        .and_then(|f| f.contents_utf8())
}

/// Every built-in example, sorted by name.
pub fn example_list() -> Vec<ExampleInfo> {
    let mut out: Vec<ExampleInfo> = EXAMPLES
        .files()
        .filter_map(|f| {
            let name = f.path().file_name()?.to_str()?.strip_suffix(".json")?;
            let title = serde_json::from_str::<serde_json::Value>(f.contents_utf8()?)
                .ok()?
                .get("name")?
                .as_str()?
                .to_string();
            Some(ExampleInfo {
                name: name.to_string(),
                title,
            })
        })
        .collect();
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

/// The routes of this module.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new()
        .routes(routes!(list))
        .routes(routes!(get))
}

/// Lists the built-in example scenarios.
#[utoipa::path(
    get, path = "/examples", operation_id = "list_examples", tag = "examples",
    responses(
        (status = 200, description = "The examples", body = ExampleList),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn list() -> Json<ExampleList> {
    Json(ExampleList {
        examples: example_list(),
    })
}

/// One built-in example scenario.
#[utoipa::path(
    get, path = "/examples/{name}", operation_id = "get_example", tag = "examples",
    params(("name" = String, Path, description = "e.g. paper-5-2")),
    responses(
        (status = 200, description = "The scenario", body = Scenario),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 404, description = "No such example", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn get(Path(name): Path<String>) -> Result<Response, ApiError> {
    let text = example_text(&name)
        .ok_or_else(|| ApiError::NotFound(format!("no example named {name:?}")))?;
    Ok(([(header::CONTENT_TYPE, "application/json")], text).into_response())
}
