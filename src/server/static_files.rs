//! The viewer: every file of `web/` built into the binary and served at `/` with its content
//! type. Until `web/index.html` exists, `/` answers a short placeholder page.

use axum::extract::Path;
use axum::http::{StatusCode, header};
use axum::response::{Html, IntoResponse, Response};
use include_dir::{Dir, include_dir};

use super::error::ApiError;

static WEB: Dir<'static> = include_dir!("$CARGO_MANIFEST_DIR/web");

const PLACEHOLDER: &str = "<!doctype html><html><head><meta charset=\"utf-8\"><title>nullspace</title></head>\
<body><h1>nullspace</h1><p>The viewer is not built into this binary. \
API: <a href=\"/docs\">/docs</a>, <a href=\"/api/v1/openapi.json\">/api/v1/openapi.json</a>, \
<a href=\"/api/v1/sessions\">/api/v1/sessions</a>.</p></body></html>";

/// The content type of a file name.
pub fn content_type(path: &str) -> &'static str {
    let ext = path.rsplit('.').next().unwrap_or("");
    match ext.to_ascii_lowercase().as_str() {
        "html" | "htm" => "text/html; charset=utf-8",
        "js" | "mjs" => "text/javascript; charset=utf-8",
        "css" => "text/css; charset=utf-8",
        "json" | "map" => "application/json",
        "svg" => "image/svg+xml",
        "png" => "image/png",
        "jpg" | "jpeg" => "image/jpeg",
        "ico" => "image/x-icon",
        "wasm" => "application/wasm",
        "txt" | "md" => "text/plain; charset=utf-8",
        "woff2" => "font/woff2",
        _ => "application/octet-stream",
    }
}

fn file(path: &str) -> Option<Response> {
    if path
        .split('/')
        .any(|seg| seg.starts_with('.') || seg.is_empty())
    {
        return None;
    }
    let f = WEB.get_file(path)?;
    Some(
        (
            [
                (header::CONTENT_TYPE, content_type(path)),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            f.contents(),
        )
            .into_response(),
    )
}

/// `GET /`.
pub async fn index() -> Response {
    file("index.html").unwrap_or_else(|| (StatusCode::OK, Html(PLACEHOLDER)).into_response())
}

/// `GET /{*path}`: a file of `web/`, or a JSON 404.
pub async fn asset(Path(path): Path<String>) -> Response {
    let path = path.trim_end_matches('/');
    let path = if path.is_empty() { "index.html" } else { path };
    match file(path) {
        Some(r) => r,
        None if path == "index.html" => index().await,
        None => ApiError::NotFound(format!("no route or file {path:?}")).into_response(),
    }
}
