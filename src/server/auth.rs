//! Bearer-token authentication of `/api`: `Authorization: Bearer <token>`, or `?token=` on the
//! WebSocket route (browsers cannot set headers there). Tokens are compared in constant time.
//! The OpenAPI document is not behind the token (the Swagger UI at `/docs` loads it).

use axum::extract::{Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::AppState;
use super::error::ApiError;

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn query_token(query: &str) -> Option<&str> {
    query.split('&').find_map(|kv| kv.strip_prefix("token="))
}

/// Whether a request carries the token.
pub fn authorized(req: &Request, token: &str) -> bool {
    let header_ok = req
        .headers()
        .get(header::AUTHORIZATION)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.strip_prefix("Bearer "))
        .is_some_and(|t| constant_time_eq(t.trim().as_bytes(), token.as_bytes()));
    let query_ok = req
        .uri()
        .query()
        .and_then(query_token)
        .is_some_and(|t| constant_time_eq(t.as_bytes(), token.as_bytes()));
    header_ok || query_ok
}

/// Middleware: 401 unless the token matches (when one is configured).
pub async fn require_token(State(state): State<AppState>, req: Request, next: Next) -> Response {
    if let Some(token) = state.token()
        && !authorized(&req, token)
    {
        return ApiError::Unauthorized.into_response();
    }
    next.run(req).await
}
