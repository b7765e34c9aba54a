//! The OpenAPI 3.1 document: paths, parameters, responses and the server's own bodies come from
//! utoipa (`#[utoipa::path]` on every handler, collected by `utoipa-axum`'s router, so a route
//! cannot be served without being documented); the schemas of sim's types (Scenario, Frame, …)
//! come from the schemars derives they already carry for `api/scenario.schema.json` — one
//! definition per type. They are spliced into `components.schemas`, and utoipa refers to them by
//! name through the small [`ToSchema`] impls below. [`crate::sim::schema`] then shapes the whole
//! document for client generators (string enums as `enum`, titled `oneOf` branches, descriptions
//! without references into the Rust source), and every operation has its own `operation_id`.
//!
//! `api/openapi.json` is the committed copy; `tests/server_openapi.rs` fails when it drifts
//! (`cargo run -q -- openapi > api/openapi.json` updates it).

use std::borrow::Cow;

use utoipa::openapi::security::{HttpAuthScheme, HttpBuilder, SecurityScheme};
use utoipa::openapi::{RefOr, schema::Schema};
use utoipa::{Modify, OpenApi, PartialSchema, ToSchema};

use super::error::ErrorBody;
use super::types::{Health, SimulateHeader};

macro_rules! schema_by_ref {
    ($($ty:path => $name:literal),* $(,)?) => {
        $(
            impl PartialSchema for $ty {
                fn schema() -> RefOr<Schema> {
                    RefOr::Ref(utoipa::openapi::Ref::from_schema_name($name))
                }
            }
            impl ToSchema for $ty {
                fn name() -> Cow<'static, str> {
                    Cow::Borrowed($name)
                }
            }
        )*

        /// Adds the schemars schemas of sim's types (and what they use) to `schemas`.
        fn sim_schemas() -> serde_json::Map<String, serde_json::Value> {
            let mut settings = schemars::generate::SchemaSettings::draft2020_12();
            settings.definitions_path = "/components/schemas".into();
            let mut generator = settings.into_generator();
            $(
                let root = generator.subschema_for::<$ty>();
                debug_assert!(root.get("$ref").is_some(), "{} must be a named schema", $name);
            )*
            generator.take_definitions(true)
        }
    };
}

schema_by_ref!(
    crate::sim::Scenario => "Scenario",
    crate::sim::Frame => "Frame",
    crate::sim::scenario::ObstacleSpec => "ObstacleSpec",
    crate::sim::scenario::TargetSpec => "TargetSpec",
    crate::sim::scenario::PoseSpec => "PoseSpec",
    crate::sim::scenario::TwistSpec => "TwistSpec",
    crate::sim::PlannerPatch => "PlannerPatch",
    crate::sim::trace::Summary => "Summary",
    crate::sim::implicit::ObstacleImplicit => "ObstacleImplicit",
);

struct Security;

impl Modify for Security {
    fn modify(&self, openapi: &mut utoipa::openapi::OpenApi) {
        let components = openapi.components.get_or_insert_with(Default::default);
        components.add_security_scheme(
            "bearer",
            SecurityScheme::Http(
                HttpBuilder::new()
                    .scheme(HttpAuthScheme::Bearer)
                    .description(Some(
                        "`--token` / NULLSPACE_TOKEN; required when the server listens beyond loopback. The scheme is matched in any case; a query token is accepted on the WebSocket route only",
                    ))
                    .build(),
            ),
        );
    }
}

/// Health check.
#[utoipa::path(
    get, path = "/healthz", tag = "operations",
    responses((status = 200, description = "Alive", body = Health, example = json!({"status": "ok"})))
)]
pub async fn healthz() -> super::error::Json<Health> {
    super::error::Json(Health {
        status: "ok".into(),
    })
}

/// Prometheus metrics (text exposition format).
#[utoipa::path(
    get, path = "/metrics", tag = "operations",
    responses((status = 200, description = "Prometheus text", body = String, content_type = "text/plain; version=0.0.4"))
)]
pub async fn metrics() -> impl axum::response::IntoResponse {
    (
        [(
            axum::http::header::CONTENT_TYPE,
            "text/plain; version=0.0.4",
        )],
        super::metrics::render(),
    )
}

/// This document.
#[utoipa::path(
    get, path = "/api/v1/openapi.json", tag = "operations",
    responses((status = 200, description = "The OpenAPI 3.1 document", body = Object))
)]
pub async fn openapi_json() -> impl axum::response::IntoResponse {
    static SPEC: std::sync::OnceLock<String> = std::sync::OnceLock::new();
    (
        [(axum::http::header::CONTENT_TYPE, "application/json")],
        SPEC.get_or_init(spec_json).clone(),
    )
}

#[derive(OpenApi)]
#[openapi(
    info(
        title = "nullspace",
        description = "Planning server for a redundant 7-DOF arm avoiding moving obstacles. \
            REST under /api/v1 (bearer token when enabled), a WebSocket stream per session \
            (api/asyncapi.yaml), errors as {\"error\": {\"code\", \"message\", \"field\"}}. \
            Units SI, angles in radians.",
        license(name = "MIT OR Apache-2.0")
    ),
    paths(healthz, metrics, openapi_json),
    components(schemas(ErrorBody, SimulateHeader)),
    modifiers(&Security),
    tags(
        (name = "sessions", description = "Live sessions: create, control, step, update"),
        (name = "obstacles", description = "Obstacles of a session by id"),
        (name = "stream", description = "WebSocket stream of frames and events"),
        (name = "simulate", description = "Batch runs"),
        (name = "examples", description = "Built-in scenarios"),
        (name = "operations", description = "Health, metrics, this document"),
    )
)]
struct ApiDoc;

/// The whole document as JSON.
pub fn spec() -> serde_json::Value {
    let (_, api) =
        utoipa_axum::router::OpenApiRouter::<super::AppState>::with_openapi(ApiDoc::openapi())
            .nest("/api/v1", super::routes::api_router())
            .split_for_parts();
    let mut value = serde_json::to_value(&api).unwrap_or_default();
    if let Some(schemas) = value
        .pointer_mut("/components/schemas")
        .and_then(|s| s.as_object_mut())
    {
        for (name, schema) in sim_schemas() {
            schemas.insert(name, schema);
        }
        if let Some(body) = obstacle_body(schemas) {
            schemas.insert("ObstacleBody".into(), body);
        }
        schemas.sort_keys();
    }
    if let Some(schema) = value.pointer_mut(
        "/paths/~1api~1v1~1sessions~1{id}~1obstacles~1{oid}/put/requestBody/content/application~1json/schema",
    ) {
        *schema = serde_json::json!({"$ref": "#/components/schemas/ObstacleBody"});
    }
    // Any operation may answer 503: the store cannot be written, or no answer within the deadline.
    if let Some(paths) = value.pointer_mut("/paths").and_then(|p| p.as_object_mut()) {
        for (path, item) in paths.iter_mut() {
            if path.ends_with("/openapi.json") {
                continue;
            }
            for op in item
                .as_object_mut()
                .into_iter()
                .flat_map(|o| o.values_mut())
            {
                if let Some(responses) = op.get_mut("responses").and_then(|r| r.as_object_mut()) {
                    responses.entry("503").or_insert_with(|| {
                        serde_json::json!({
                            "description": "Unavailable: the session store cannot be written (nothing was changed), or no answer within 120 s (a step request's ticks still complete)",
                            "content": {"application/json": {"schema": {"$ref": "#/components/schemas/ErrorBody"}}}
                        })
                    });
                }
            }
        }
    }
    // Sim's schemas and utoipa's own parts (handler docs, server bodies) alike.
    crate::sim::schema::tidy(&mut value);
    value
}

/// The body of `PUT …/obstacles/{oid}`: an `ObstacleSpec` without its `id`, which is the
/// path's (the server also takes an `id` equal to it, but a schema cannot say "equal to the
/// path", and a generated client has no reason to send it twice).
fn obstacle_body(
    schemas: &serde_json::Map<String, serde_json::Value>,
) -> Option<serde_json::Value> {
    let mut body = schemas.get("ObstacleSpec")?.clone();
    body.get_mut("properties")?.as_object_mut()?.remove("id");
    if let Some(required) = body.get_mut("required").and_then(|r| r.as_array_mut()) {
        required.retain(|f| f != "id");
    }
    body["description"] = serde_json::Value::String(
        "An obstacle as `PUT /sessions/{id}/obstacles/{oid}` takes it: an ObstacleSpec whose id \
         is the path's `oid`."
            .into(),
    );
    body["title"] = serde_json::Value::String("ObstacleBody".into());
    Some(body)
}

/// The document, pretty-printed with a final newline (what `api/openapi.json` holds).
pub fn spec_json() -> String {
    let mut text = serde_json::to_string_pretty(&spec()).unwrap_or_default();
    text.push('\n');
    text
}

/// Every schema of a sim type is named (a ref), so utoipa's references resolve.
pub fn sim_schema_names() -> Vec<String> {
    sim_schemas().keys().cloned().collect()
}
