//! `POST /simulate`: a scenario run to its end, answered as it runs — summary + frames (JSON),
//! JSON Lines with `Accept: application/x-ndjson`, or the trace CSV with `Accept: text/csv`.
//!
//! The run is CPU work on the blocking pool, and its answer is streamed ([`chunked`]): a run of
//! 100000 ticks answers ~300 MB of JSON while the server holds a few chunks of it. So the
//! default body's members come frames first, summary last (`{"frames": [...], "summary": {...}}`,
//! the same object as before); a JSON Lines body is one `{"header": …}` line, one Frame a line,
//! then one `{"summary": …}` line. Every check comes before the first byte (4xx with a JSON
//! body); a failure after it ends the body early (see [`chunked`]).

use std::io::Write;

use axum::http::{HeaderMap, header};
use axum::response::{IntoResponse, Response};
use serde::Serialize;
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::server::AppState;
use crate::server::chunked;
use crate::server::error::{ApiError, ErrorBody, Json};
use crate::server::types::{SimulateHeader, SimulateResponse};
use crate::sim::output::run_to_end;
use crate::sim::text::{Digits, Text};
use crate::sim::trace::{CsvTrace, JsonlTrace};
use crate::sim::{JsonFields, Scenario, Simulation};

/// Most ticks of one `/simulate` run.
pub const MAX_SIMULATE_STEPS: u64 = 100_000;

/// The last line of a JSON Lines answer whose run failed after its first byte.
const NDJSON_ERROR: &[u8] =
    b"\n{\"error\":{\"code\":\"internal\",\"message\":\"the run failed mid-stream\",\"field\":null}}\n";

/// The routes of this module.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(simulate))
}

/// What the answer is written as.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Json,
    JsonLines,
    Csv,
}

fn format(headers: &HeaderMap) -> Format {
    let accept = headers
        .get(header::ACCEPT)
        .and_then(|v| v.to_str().ok())
        .unwrap_or("");
    if accept.contains("text/csv") {
        Format::Csv
    } else if accept.contains("application/x-ndjson") || accept.contains("application/jsonl") {
        Format::JsonLines
    } else {
        Format::Json
    }
}

/// Runs a scenario to its end (at most 100000 ticks), streaming the answer.
#[utoipa::path(
    post, path = "/simulate", tag = "simulate",
    request_body(content = Scenario, description = "A scenario, as `nullspace simulate` reads it"),
    responses(
        (status = 200, description = "Streamed as the run goes (chunked). Summary and every frame \
            (JSON; the frames come first); with Accept: application/x-ndjson, JSON Lines: a \
            `{\"header\": SimulateHeader}` line, one Frame a line, a `{\"summary\": Summary}` line; \
            with Accept: text/csv, the trace CSV. A failure after the first byte ends the body \
            early (incomplete chunked body; JSON Lines end with an `{\"error\": …}` line).",
         content(
            (SimulateResponse = "application/json"),
            (String = "application/x-ndjson"),
            (String = "text/csv"),
         )),
        (status = 400, description = "Not JSON", body = ErrorBody),
        (status = 401, description = "Token missing or wrong", body = ErrorBody),
        (status = 413, description = "Body over 4 MiB", body = ErrorBody),
        (status = 422, description = "Invalid scenario, or more than 100000 ticks", body = ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn simulate(
    headers: HeaderMap,
    Json(scenario): Json<Scenario>,
) -> Result<Response, ApiError> {
    let sim = Simulation::new(&scenario).map_err(|e| ApiError::from_validation(e, ""))?;
    if sim.total_steps() > MAX_SIMULATE_STEPS {
        return Err(ApiError::invalid(
            "duration",
            format!(
                "duration / planner.dt = {} ticks; /simulate runs at most {MAX_SIMULATE_STEPS} (use a session)",
                sim.total_steps()
            ),
        ));
    }
    let avoidance = scenario.planner.avoidance;
    let format = format(&headers);
    let (content_type, trailer) = match format {
        Format::Json => ("application/json", None),
        Format::JsonLines => ("application/x-ndjson", Some(NDJSON_ERROR)),
        Format::Csv => ("text/csv; charset=utf-8", None),
    };
    let body = chunked::body("simulate", trailer, move |out| match format {
        Format::Json => write_json(sim, avoidance, out),
        Format::JsonLines => write_json_lines(sim, avoidance, out),
        Format::Csv => write_csv(sim, avoidance, out),
    });
    Ok(([(header::CONTENT_TYPE, content_type)], body).into_response())
}

/// `{"frames":[…],"summary":{…}}`, each Frame written as the stream writes it (the bytes of
/// `serde_json`).
fn write_json(mut sim: Simulation, avoidance: bool, out: &mut impl Write) -> std::io::Result<()> {
    let mut text = Text::default();
    let mut digits = Digits::default();
    let mut first = true;
    out.write_all(b"{\"frames\":[")?;
    let (summary, _) = run_to_end(
        &mut sim,
        avoidance,
        |f| {
            text.clear();
            if !std::mem::take(&mut first) {
                text.byte(b',');
            }
            f.write_json(&mut text, &mut digits, JsonFields::All);
            out.write_all(text.as_bytes())
        },
        |_, _| {},
    )?;
    out.write_all(b"],\"summary\":")?;
    serde_json::to_writer(&mut *out, &summary)?;
    out.write_all(b"}")
}

/// One member object a line.
#[derive(Serialize)]
#[serde(rename_all = "snake_case")]
enum Line<'a> {
    Header(&'a SimulateHeader),
    Summary(&'a crate::sim::trace::Summary),
}

fn write_line(out: &mut impl Write, line: &Line<'_>) -> std::io::Result<()> {
    serde_json::to_writer(&mut *out, line)?;
    out.write_all(b"\n")
}

/// A header line, a Frame a line, a summary line.
fn write_json_lines(
    mut sim: Simulation,
    avoidance: bool,
    out: &mut impl Write,
) -> std::io::Result<()> {
    let header = SimulateHeader {
        name: sim.name().to_string(),
        steps: sim.total_steps(),
        dt: sim.dt(),
        key_points: sim
            .key_point_names()
            .iter()
            .map(|l| l.to_string())
            .collect(),
        links: sim.link_names().iter().map(|l| l.to_string()).collect(),
    };
    write_line(out, &Line::Header(&header))?;
    let mut trace = JsonlTrace::new(&mut *out, JsonFields::All);
    let (summary, _) = run_to_end(&mut sim, avoidance, |f| trace.write(f), |_, _| {})?;
    trace.finish()?;
    write_line(out, &Line::Summary(&summary))
}

fn write_csv(mut sim: Simulation, avoidance: bool, out: &mut impl Write) -> std::io::Result<()> {
    let mut trace = CsvTrace::new(&mut *out);
    run_to_end(&mut sim, avoidance, |f| trace.write(f), |_, _| {})?;
    trace.finish().map(|_| ())
}
