//! `POST /simulate`: a scenario run to its end, answered as summary + frames (JSON), or as the
//! trace CSV with `Accept: text/csv`. The run is CPU work: it goes to the blocking pool.

use axum::http::{HeaderMap, header};
use axum::response::{IntoResponse, Response};
use utoipa_axum::router::OpenApiRouter;
use utoipa_axum::routes;

use crate::server::AppState;
use crate::server::error::{ApiError, ErrorBody, Json};
use crate::server::types::SimulateResponse;
use crate::sim::output::run_to_end;
use crate::sim::trace::CsvTrace;
use crate::sim::{Scenario, Simulation};

/// Most ticks of one `/simulate` run (the answer holds every frame).
pub const MAX_SIMULATE_STEPS: u64 = 100_000;

/// The routes of this module.
pub fn router() -> OpenApiRouter<AppState> {
    OpenApiRouter::new().routes(routes!(simulate))
}

fn wants_csv(headers: &HeaderMap) -> bool {
    headers
        .get(header::ACCEPT)
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| v.contains("text/csv"))
}

/// Runs a scenario to its end (at most 100000 ticks).
#[utoipa::path(
    post, path = "/simulate", tag = "simulate",
    request_body(content = Scenario, description = "A scenario, as `nullspace simulate` reads it"),
    responses(
        (status = 200, description = "Summary and every frame; the trace CSV with Accept: text/csv",
         content(
            (SimulateResponse = "application/json"),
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
    let mut sim = Simulation::new(&scenario).map_err(|e| ApiError::from_validation(e, ""))?;
    if sim.total_steps() > MAX_SIMULATE_STEPS {
        return Err(ApiError::invalid(
            "duration",
            format!(
                "duration / planner.dt = {} ticks; /simulate runs at most {MAX_SIMULATE_STEPS} (use a session)",
                sim.total_steps()
            ),
        ));
    }
    let csv = wants_csv(&headers);
    let avoidance = scenario.planner.avoidance;
    let result = tokio::task::spawn_blocking(move || -> Result<Response, std::io::Error> {
        if csv {
            let mut trace = CsvTrace::new(Vec::new());
            run_to_end(&mut sim, avoidance, |f| trace.write(f), |_, _| {})?;
            let bytes = trace.finish()?;
            Ok(([(header::CONTENT_TYPE, "text/csv; charset=utf-8")], bytes).into_response())
        } else {
            let mut frames = Vec::with_capacity(sim.total_steps() as usize);
            let (summary, _) = run_to_end(
                &mut sim,
                avoidance,
                |f| {
                    frames.push(f.clone());
                    Ok(())
                },
                |_, _| {},
            )?;
            Ok(Json(SimulateResponse { summary, frames }).into_response())
        }
    })
    .await;
    match result {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => {
            tracing::error!(error = %e, "simulate");
            Err(ApiError::Internal)
        }
        Err(e) => {
            tracing::error!(error = %e, "simulate task");
            Err(ApiError::Internal)
        }
    }
}
