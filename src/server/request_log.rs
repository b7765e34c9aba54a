//! What the request log (tower-http's `TraceLayer`) may show: never the token.
//!
//! - The `Authorization`, `Proxy-Authorization` and `Cookie` headers are marked sensitive
//!   ([`SENSITIVE_HEADERS`], by `SetSensitiveRequestHeadersLayer` outside the trace layer), so
//!   their `Debug` form is `Sensitive`.
//! - The span's URI is [`redacted_uri`]: every `token` parameter's value becomes `[redacted]`.
//! - Headers are in the span only at TRACE (target `tower_http::trace`), and then sensitive ones
//!   show as `Sensitive`.

use std::borrow::Cow;

use axum::http::{HeaderName, Request, Uri, header};
use tower_http::trace::MakeSpan;
use tracing::{Level, Span};

use super::auth::is_token_param;

/// Request headers whose values never reach the log.
pub const SENSITIVE_HEADERS: [HeaderName; 3] = [
    header::AUTHORIZATION,
    header::PROXY_AUTHORIZATION,
    header::COOKIE,
];

/// The path and query of `uri`, each `token` parameter's value replaced by `[redacted]`.
pub fn redacted_uri(uri: &Uri) -> Cow<'_, str> {
    let Some(query) = uri.query() else {
        return Cow::Borrowed(uri.path());
    };
    if !query.split('&').any(is_token_param) {
        return Cow::Borrowed(uri.path_and_query().map_or(uri.path(), |pq| pq.as_str()));
    }
    let query: Vec<Cow<'_, str>> = query
        .split('&')
        .map(|pair| {
            if is_token_param(pair) {
                let name = pair.split_once('=').map_or(pair, |(n, _)| n);
                Cow::Owned(format!("{name}=[redacted]"))
            } else {
                Cow::Borrowed(pair)
            }
        })
        .collect();
    Cow::Owned(format!("{}?{}", uri.path(), query.join("&")))
}

/// The span of one request: method, redacted URI, version (and headers at TRACE).
#[derive(Debug, Clone, Copy, Default)]
pub struct RequestSpan;

impl<B> MakeSpan<B> for RequestSpan {
    fn make_span(&mut self, request: &Request<B>) -> Span {
        let uri = redacted_uri(request.uri());
        if tracing::enabled!(target: "tower_http::trace", Level::TRACE) {
            tracing::debug_span!(
                target: "tower_http::trace",
                "request",
                method = %request.method(),
                uri = %uri,
                version = ?request.version(),
                headers = ?request.headers(),
            )
        } else {
            tracing::debug_span!(
                target: "tower_http::trace",
                "request",
                method = %request.method(),
                uri = %uri,
                version = ?request.version(),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn token_values_are_redacted_and_the_rest_kept() {
        let r = |s: &str| redacted_uri(&s.parse::<Uri>().unwrap()).into_owned();
        assert_eq!(r("/a?token=s3cret"), "/a?token=[redacted]");
        assert_eq!(
            r("/a?x=1&token=a%2Fb&Token=c&%74oken=d&y=2"),
            "/a?x=1&token=[redacted]&Token=[redacted]&%74oken=[redacted]&y=2"
        );
        assert_eq!(r("/a?tokens=1"), "/a?tokens=1");
        assert_eq!(r("/a"), "/a");
        assert_eq!(r("http://h:1/a?token=t"), "/a?token=[redacted]");
    }
}
