//! The one error type of the server and the JSON extractor that produces it.
//!
//! Every error answers `{"error": {"code", "message", "field"}}` with the status of its variant
//! (docs/api.md "Errors"). Bad input is never a 5xx: serde rejections become 400 (not JSON) or
//! 422 (JSON of the wrong shape, naming the field through `serde_path_to_error`); sim
//! validation errors become 422 with their JSON path. Internal details go to the log only.

use axum::body::Bytes;
use axum::extract::rejection::BytesRejection;
use axum::extract::{FromRequest, Request};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use serde::de::DeserializeOwned;
use utoipa::ToSchema;

use crate::sim::strict::Strict;
use crate::sim::{SimError, ValidationError};

/// The challenge of every 401 (RFC 6750 §3).
pub const WWW_AUTHENTICATE: &str = "Bearer realm=\"nullspace\"";

/// An API error: the status follows from the variant.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ApiError {
    /// 400 `malformed_json`: the body is not JSON, or not sent as JSON.
    #[error("{message}")]
    Malformed {
        /// What is wrong.
        message: String,
        /// Where the parser stopped, if known.
        field: Option<String>,
    },
    /// 400 `bad_request`: a request that is not of the kind the route takes (e.g. a plain GET on
    /// the WebSocket route).
    #[error("{0}")]
    BadRequest(String),
    /// 401 `unauthorized`: the token is missing, wrong, or sent where it is not accepted.
    /// Answered with `WWW-Authenticate: Bearer realm="nullspace"`.
    #[error("{message}")]
    Unauthorized {
        /// What is wrong.
        message: String,
        /// Where the token was looked for (`Authorization` or `token`), if one was sent.
        field: Option<String>,
    },
    /// 403 `forbidden`: a header names a party not allowed to drive the server (`Origin`).
    #[error("{message}")]
    Forbidden {
        /// What is wrong.
        message: String,
        /// The header.
        field: String,
    },
    /// 404 `not_found`.
    #[error("{0}")]
    NotFound(String),
    /// 405 `method_not_allowed`.
    #[error("method not allowed on this route")]
    MethodNotAllowed,
    /// 421 `misdirected_request`: the `Host` is not a name this server answers to (DNS
    /// rebinding, or a name missing from `--allow-host`).
    #[error("{message}")]
    Misdirected {
        /// What is wrong.
        message: String,
        /// The header.
        field: String,
    },
    /// 409 `conflict`: the request does not fit the session's state.
    #[error("{0}")]
    Conflict(String),
    /// 413 `payload_too_large`.
    #[error("the body exceeds {limit} bytes")]
    PayloadTooLarge {
        /// The limit, bytes.
        limit: usize,
    },
    /// 422 `invalid`: validation failed at `field`.
    #[error("{message}")]
    Invalid {
        /// What is wrong.
        message: String,
        /// JSON path of the offending value (empty for the document).
        field: String,
    },
    /// 429 `too_many`: a limit was reached.
    #[error("{0}")]
    TooMany(String),
    /// 507 `insufficient_storage`: the memory budget cannot take what the request would add
    /// (`server::budget`); `error.memory` has the figures.
    #[error("{message}")]
    InsufficientStorage {
        /// What is wrong.
        message: String,
        /// The part of the request whose size counts (`scenario` for a create), if any.
        field: Option<String>,
        /// Requested, reserved and budget, bytes.
        figures: MemoryFigures,
    },
    /// 500 `internal`: a server fault (details in the log).
    #[error("internal error")]
    Internal,
    /// 503 `unavailable`: the server is shutting down, or the session stopped.
    #[error("{0}")]
    Unavailable(String),
}

/// The body of every error response.
#[derive(Debug, Clone, Serialize, serde::Deserialize, ToSchema)]
#[schema(example = json!({"error": {"code": "invalid", "message": "must be > 0 and <= 10000 m, got -1", "field": "scenario.obstacles[0].primitives[0].shape.radius"}}))]
pub struct ErrorBody {
    /// The error.
    pub error: ErrorDetail,
}

/// The figures of a refusal by the memory budget (`server::budget`): the 507 body's
/// `error.memory`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize, ToSchema)]
pub struct MemoryFigures {
    /// What the refused request would have added, bytes (a create: the session's estimate).
    pub requested_bytes: u64,
    /// Reserved by the live sessions now, bytes.
    pub reserved_bytes: u64,
    /// The budget, bytes (`serve --memory-budget`).
    pub budget_bytes: u64,
}

/// Code, message and field of an error.
#[derive(Debug, Clone, Serialize, serde::Deserialize, ToSchema)]
pub struct ErrorDetail {
    /// `malformed_json` | `bad_request` | `unauthorized` | `forbidden` | `not_found` |
    /// `method_not_allowed` | `conflict` | `misdirected_request` | `payload_too_large` | `invalid` |
    /// `too_many` | `insufficient_storage` | `internal` | `unavailable`.
    pub code: String,
    /// Human-readable text.
    pub message: String,
    /// JSON path of the offending value, the header or query parameter at fault, or null.
    pub field: Option<String>,
    /// With `insufficient_storage` only: the figures of the memory budget.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub memory: Option<MemoryFigures>,
}

impl ApiError {
    /// The HTTP status.
    pub fn status(&self) -> StatusCode {
        match self {
            ApiError::Malformed { .. } | ApiError::BadRequest(_) => StatusCode::BAD_REQUEST,
            ApiError::Unauthorized { .. } => StatusCode::UNAUTHORIZED,
            ApiError::Forbidden { .. } => StatusCode::FORBIDDEN,
            ApiError::NotFound(_) => StatusCode::NOT_FOUND,
            ApiError::MethodNotAllowed => StatusCode::METHOD_NOT_ALLOWED,
            ApiError::Conflict(_) => StatusCode::CONFLICT,
            ApiError::Misdirected { .. } => StatusCode::MISDIRECTED_REQUEST,
            ApiError::PayloadTooLarge { .. } => StatusCode::PAYLOAD_TOO_LARGE,
            ApiError::Invalid { .. } => StatusCode::UNPROCESSABLE_ENTITY,
            ApiError::TooMany(_) => StatusCode::TOO_MANY_REQUESTS,
            ApiError::InsufficientStorage { .. } => StatusCode::INSUFFICIENT_STORAGE,
            ApiError::Internal => StatusCode::INTERNAL_SERVER_ERROR,
            ApiError::Unavailable(_) => StatusCode::SERVICE_UNAVAILABLE,
        }
    }

    /// The snake_case code of the body.
    pub fn code(&self) -> &'static str {
        match self {
            ApiError::Malformed { .. } => "malformed_json",
            ApiError::BadRequest(_) => "bad_request",
            ApiError::Unauthorized { .. } => "unauthorized",
            ApiError::Forbidden { .. } => "forbidden",
            ApiError::NotFound(_) => "not_found",
            ApiError::MethodNotAllowed => "method_not_allowed",
            ApiError::Conflict(_) => "conflict",
            ApiError::Misdirected { .. } => "misdirected_request",
            ApiError::PayloadTooLarge { .. } => "payload_too_large",
            ApiError::Invalid { .. } => "invalid",
            ApiError::TooMany(_) => "too_many",
            ApiError::InsufficientStorage { .. } => "insufficient_storage",
            ApiError::Internal => "internal",
            ApiError::Unavailable(_) => "unavailable",
        }
    }

    /// The JSON body.
    pub fn body(&self) -> ErrorBody {
        let field = match self {
            ApiError::Malformed { field, .. }
            | ApiError::Unauthorized { field, .. }
            | ApiError::InsufficientStorage { field, .. } => field.clone(),
            ApiError::Invalid { field, .. }
            | ApiError::Forbidden { field, .. }
            | ApiError::Misdirected { field, .. } => Some(field.clone()),
            _ => None,
        };
        ErrorBody {
            error: ErrorDetail {
                code: self.code().to_string(),
                message: self.to_string(),
                field,
                memory: match self {
                    ApiError::InsufficientStorage { figures, .. } => Some(*figures),
                    _ => None,
                },
            },
        }
    }

    /// A 422 at `field`.
    pub fn invalid(field: impl Into<String>, message: impl Into<String>) -> Self {
        ApiError::Invalid {
            message: message.into(),
            field: field.into(),
        }
    }

    /// A validation error of a value found at `prefix` in the request.
    pub fn from_validation(e: ValidationError, prefix: &str) -> Self {
        let e = e.under(prefix);
        ApiError::Invalid {
            message: e.message,
            field: e.path,
        }
    }

    /// A sim mutation error of a value found at `prefix` in the request.
    pub fn from_sim(e: SimError, prefix: &str) -> Self {
        match e {
            SimError::Invalid(v) => Self::from_validation(v, prefix),
            SimError::UnknownObstacle { id } => {
                ApiError::NotFound(format!("no obstacle with id {id:?}"))
            }
        }
    }

    /// The error of a JSON document that failed to deserialise: 400 for syntax, 422 for shape.
    /// A number out of f64 range (`1e999`) is a 422 naming the field, not a syntax error.
    pub fn from_serde(e: serde_path_to_error::Error<serde_json::Error>) -> Self {
        let path = e.path().to_string();
        let path = if path == "." { String::new() } else { path };
        let inner = e.into_inner();
        let text = inner.to_string();
        // serde_json appends " at line L column C"; the field path says more to a client.
        let message = match text.rfind(" at line ") {
            Some(i) => text[..i].to_string(),
            None => text.clone(),
        };
        match inner.classify() {
            serde_json::error::Category::Data => ApiError::Invalid {
                message,
                field: path,
            },
            _ if message.contains("number out of range") => ApiError::Invalid {
                message: "must be a finite number (got a number out of f64 range)".into(),
                field: path,
            },
            _ => ApiError::Malformed {
                message: text,
                field: if path.is_empty() { None } else { Some(path) },
            },
        }
    }
}

impl IntoResponse for ApiError {
    fn into_response(self) -> Response {
        if matches!(self, ApiError::Internal) {
            tracing::error!("internal error answered with 500");
        }
        let status = self.status();
        let body = serde_json::to_vec(&self.body()).unwrap_or_default();
        let mut response = (
            status,
            [(header::CONTENT_TYPE, "application/json")],
            Bytes::from(body),
        )
            .into_response();
        if status == StatusCode::UNAUTHORIZED {
            // RFC 9110 §11.6.1: every 401 names the scheme it wants.
            response.headers_mut().insert(
                header::WWW_AUTHENTICATE,
                HeaderValue::from_static(WWW_AUTHENTICATE),
            );
        }
        response
    }
}

/// Parses a JSON document into `T`, every error an [`ApiError`] naming the field. Strict: a
/// struct is never taken from an array (`[0.3]` as a PlannerPatch), see [`Strict`].
pub fn parse_json<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, ApiError> {
    let mut de = serde_json::Deserializer::from_slice(bytes);
    let value = serde_path_to_error::deserialize(Strict(&mut de)).map_err(ApiError::from_serde)?;
    // Trailing characters after the document.
    de.end().map_err(|e| ApiError::Malformed {
        message: e.to_string(),
        field: None,
    })?;
    Ok(value)
}

/// A JSON body extractor whose rejections are [`ApiError`]s (400, 413 or 422 naming the field).
#[derive(Debug, Clone, Copy, Default)]
pub struct Json<T>(pub T);

fn is_json(headers: &HeaderMap) -> bool {
    headers
        .get(header::CONTENT_TYPE)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.split(';').next())
        .map(|mime| {
            let mime = mime.trim();
            mime.eq_ignore_ascii_case("application/json")
                || (mime.starts_with("application/") && mime.ends_with("+json"))
        })
        .unwrap_or(false)
}

impl<S, T> FromRequest<S> for Json<T>
where
    S: Send + Sync,
    T: DeserializeOwned,
{
    type Rejection = ApiError;

    async fn from_request(req: Request, state: &S) -> Result<Self, Self::Rejection> {
        if !is_json(req.headers()) {
            return Err(ApiError::Malformed {
                message: "expected a body with Content-Type: application/json".into(),
                field: None,
            });
        }
        let bytes = Bytes::from_request(req, state)
            .await
            .map_err(|e: BytesRejection| {
                if e.status() == StatusCode::PAYLOAD_TOO_LARGE {
                    ApiError::PayloadTooLarge {
                        limit: super::MAX_BODY_BYTES,
                    }
                } else {
                    ApiError::Malformed {
                        message: e.body_text(),
                        field: None,
                    }
                }
            })?;
        parse_json(&bytes).map(Json)
    }
}

impl<T: Serialize> IntoResponse for Json<T> {
    fn into_response(self) -> Response {
        match serde_json::to_vec(&self.0) {
            Ok(body) => (
                [(header::CONTENT_TYPE, "application/json")],
                Bytes::from(body),
            )
                .into_response(),
            Err(e) => {
                tracing::error!(error = %e, "response serialisation failed");
                ApiError::Internal.into_response()
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    #[allow(dead_code)]
    struct Body {
        a: Vec<f64>,
    }

    #[test]
    fn number_out_of_range_is_a_422_naming_the_field() {
        let e = parse_json::<Body>(br#"{"a": [1, 1e999]}"#).unwrap_err();
        assert_eq!(e.status(), StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.body().error.field.as_deref(), Some("a[1]"));
    }

    #[test]
    fn syntax_errors_are_400_and_shape_errors_422() {
        let e = parse_json::<Body>(b"{\"a\": [1,").unwrap_err();
        assert_eq!(e.status(), StatusCode::BAD_REQUEST);
        let e = parse_json::<Body>(br#"{"a": [1], "b": 2}"#).unwrap_err();
        assert_eq!(e.status(), StatusCode::UNPROCESSABLE_ENTITY);
        assert_eq!(e.body().error.field.as_deref(), Some("b"));
    }
}
