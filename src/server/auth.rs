//! Bearer-token authentication of `/api` (docs/security.md):
//!
//! ```text
//! Authorization: <scheme> <token>    scheme "Bearer" in any case (RFC 9110 §11.1)
//! ?token=<percent-encoded token>     only on the WebSocket upgrade (browsers cannot set headers
//!                                    there); on any other route a 401 naming "token"
//! ```
//!
//! The query value is percent-decoded (RFC 3986: `%XX` → byte; `+` stays `+`, as
//! `encodeURIComponent` writes it); a malformed escape is kept as written, so it can only fail to
//! match. Tokens are compared in constant time. Every 401 carries `WWW-Authenticate: Bearer`
//! (added by [`ApiError`]'s response). The OpenAPI document is not behind the token (the Swagger
//! UI at `/docs` loads it).

use axum::extract::{MatchedPath, Request, State};
use axum::http::header;
use axum::middleware::Next;
use axum::response::{IntoResponse, Response};

use super::AppState;
use super::error::ApiError;
use super::guard::is_websocket_upgrade;

fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

fn hex_value(b: u8) -> Option<u8> {
    match b {
        b'0'..=b'9' => Some(b - b'0'),
        b'a'..=b'f' => Some(b - b'a' + 10),
        b'A'..=b'F' => Some(b - b'A' + 10),
        _ => None,
    }
}

/// RFC 3986 percent-decoding to bytes; an escape that is not `%` + two hex digits is kept as is.
pub fn percent_decode(s: &str) -> Vec<u8> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let escaped = match bytes.get(i..i + 3) {
            Some([b'%', hi, lo]) => hex_value(*hi).zip(hex_value(*lo)),
            _ => None,
        };
        match escaped {
            Some((hi, lo)) => {
                out.push(hi << 4 | lo);
                i += 3;
            }
            None => {
                out.push(bytes[i]);
                i += 1;
            }
        }
    }
    out
}

/// Whether a query parameter's name (before `=`) is `token`, in any case or escaping (so that
/// logs redact what a confused client sent, too).
pub fn is_token_param(pair: &str) -> bool {
    let name = pair.split_once('=').map_or(pair, |(n, _)| n);
    percent_decode(name).eq_ignore_ascii_case(b"token")
}

/// The raw (still percent-encoded) value of the first `token` parameter of a query.
fn query_token(query: &str) -> Option<&str> {
    query.split('&').find_map(|kv| {
        kv.split_once('=')
            .filter(|(n, _)| *n == "token")
            .map(|(_, v)| v)
    })
}

fn unauthorized(message: &str, field: Option<&str>) -> ApiError {
    ApiError::Unauthorized {
        message: message.to_string(),
        field: field.map(String::from),
    }
}

/// Whether the request is a WebSocket upgrade (the stream's, rosbridge's): the one place
/// `?token=` is accepted.
fn is_stream_upgrade(req: &Request) -> bool {
    let stream_route = req.extensions().get::<MatchedPath>().is_some_and(|p| {
        let p = p.as_str();
        p.ends_with("/sessions/{id}/stream") || p.ends_with("/rosbridge")
    });
    stream_route && is_websocket_upgrade(req.headers())
}

/// `Ok` when the request carries `token`, else the 401 saying what is wrong.
pub fn check(req: &Request, token: &str) -> Result<(), ApiError> {
    let query = req.uri().query().and_then(query_token);
    if query.is_some() && !is_stream_upgrade(req) {
        return Err(unauthorized(
            "?token= is accepted only on the WebSocket upgrade; send Authorization: Bearer <token>",
            Some("token"),
        ));
    }
    if let Some(value) = req.headers().get(header::AUTHORIZATION) {
        let text = value.to_str().unwrap_or("").trim();
        let (scheme, credentials) = text.split_once(' ').unwrap_or((text, ""));
        if !scheme.eq_ignore_ascii_case("bearer") {
            return Err(unauthorized(
                "the Authorization scheme must be Bearer",
                Some("Authorization"),
            ));
        }
        return if constant_time_eq(credentials.trim().as_bytes(), token.as_bytes()) {
            Ok(())
        } else {
            Err(unauthorized(
                "the bearer token is wrong",
                Some("Authorization"),
            ))
        };
    }
    match query {
        Some(raw) if constant_time_eq(&percent_decode(raw), token.as_bytes()) => Ok(()),
        Some(_) => Err(unauthorized("the token is wrong", Some("token"))),
        None => Err(unauthorized(
            "a bearer token is required (Authorization: Bearer <token>)",
            None,
        )),
    }
}

/// Middleware: 401 unless the token matches (when one is configured).
pub async fn require_token(State(state): State<AppState>, req: Request, next: Next) -> Response {
    if let Some(token) = state.token()
        && let Err(e) = check(&req, token)
    {
        return e.into_response();
    }
    next.run(req).await
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percent_decoding_keeps_what_is_not_an_escape() {
        assert_eq!(percent_decode("a%2Fb%2bc+d"), b"a/b+c+d");
        assert_eq!(percent_decode("%"), b"%");
        assert_eq!(percent_decode("%4"), b"%4");
        assert_eq!(percent_decode("%zz%41"), b"%zzA");
        assert_eq!(percent_decode("%C3%A9"), "é".as_bytes());
        assert_eq!(percent_decode("é%"), "é%".as_bytes());
    }

    #[test]
    fn token_parameters_are_found_in_any_spelling() {
        assert!(is_token_param("token=x"));
        assert!(is_token_param("TOKEN=x"));
        assert!(is_token_param("%74oken=x"));
        assert!(is_token_param("token"));
        assert!(!is_token_param("tokens=x"));
        assert_eq!(query_token("a=1&token=x%20y&token=z"), Some("x%20y"));
        assert_eq!(query_token("tokenx=1"), None);
    }
}
