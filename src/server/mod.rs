//! The planning server (`nullspace serve`): REST under `/api/v1`, a WebSocket stream per
//! session, OpenAPI at `/api/v1/openapi.json` with Swagger UI at `/docs`, the viewer at `/`,
//! `/healthz` and `/metrics`. The contract is docs/api.md.
//!
//! - [`error`]: the one [`ApiError`](error::ApiError) and the JSON extractor naming fields.
//! - [`types`]: request and response bodies; [`messages`]: the WebSocket's own messages;
//!   [`events`]: the typed events of the stream and their JSON Schemas (api/asyncapi.yaml).
//! - [`command`]: the one vocabulary of what a client asks of a session ([`command::Update`]
//!   for REST, WebSocket, the bridges and the store's input log alike).
//! - [`replay`]: a session's replayable core (updates resolved and applied; snapshots);
//!   [`twist`]: the twist estimated from two poses.
//! - [`sessions`]: the registry (with the atomic session limit), one task per session owning
//!   its `Simulation`, its handle, the realtime clock.
//! - [`budget`]: the memory estimate of a session and the budget every create reserves under.
//! - [`routes`]: one module per resource, each with its `router()`.
//! - [`ws`]: the stream (send task + receive task); [`in_flight`]: what a subscriber has not
//!   yet taken (a ping after each frame), so that what it gets is fresh.
//! - [`chunked`]: a response body written by blocking code in bounded chunks (`/simulate`).
//! - [`openapi`]: the OpenAPI 3.1 document.
//! - [`store`]: SQLite persistence (creation request + input log per session).
//! - [`metrics`]: Prometheus exposition. [`auth`]: the bearer token.
//! - [`guard`]: the Host and Origin checks (DNS rebinding, cross-site requests);
//!   [`request_log`]: the request log without the token (docs/security.md).
//! - [`static_files`]: `web/`, built into the binary.
//! - [`foxglove`] (feature `foxglove`): the Foxglove WebSocket bridge on a port of its own
//!   (docs/foxglove.md).
//!
//! [`app`] builds the whole router for the address it is served on (tests drive it on
//! `127.0.0.1:0`); [`run`] serves it until the shutdown future resolves, then closes the streams
//! and records every session's progress.

pub mod auth;
pub mod budget;
pub mod chunked;
pub mod command;
pub mod error;
pub mod events;
#[cfg(feature = "foxglove")]
pub mod foxglove;
pub mod guard;
pub mod history;
pub mod in_flight;
pub mod listen;
pub mod messages;
pub mod metrics;
pub mod openapi;
pub mod replay;
pub mod request_log;
pub mod rosbridge;
pub mod routes;
pub mod sessions;
pub mod static_files;
pub mod store;
pub mod twist;
pub mod types;
pub mod ws;

use std::future::Future;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::time::Duration;

use axum::Router;
use axum::extract::DefaultBodyLimit;
use axum::routing::get;
use tokio::net::TcpListener;
use tokio::sync::watch;
use tower_http::sensitive_headers::SetSensitiveRequestHeadersLayer;
use tower_http::trace::TraceLayer;
use utoipa_swagger_ui::SwaggerUi;

use error::ApiError;
use guard::{AllowedHost, AllowedOrigin, Guard};
use sessions::{Limits, Registry};
use store::{Store, StoreError};
use types::{CreateSession, Mode, RunState, Session};

/// Largest request body, bytes (4 MiB).
pub const MAX_BODY_BYTES: usize = 4 << 20;
/// Longest a plain HTTP request may take until its response starts (a streamed `/simulate`
/// answer starts at once; its stream is bounded by its tick limit and `chunked`'s stall
/// timeout).
pub const REQUEST_TIMEOUT: Duration = Duration::from_secs(120);
/// A request still unanswered after [`REQUEST_TIMEOUT`] is answered 503 with a JSON body saying
/// so (a step request's ticks still complete in its session; WebSocket upgrades answer at once).
async fn deadline(
    req: axum::extract::Request,
    next: axum::middleware::Next,
) -> axum::response::Response {
    use axum::response::IntoResponse;
    match tokio::time::timeout(REQUEST_TIMEOUT, next.run(req)).await {
        Ok(response) => response,
        Err(_) => error::ApiError::Unavailable(format!(
            "no answer within {} s; a step request's ticks still complete in its session",
            REQUEST_TIMEOUT.as_secs()
        ))
        .into_response(),
    }
}

/// How long shutdown waits for open connections.
pub const SHUTDOWN_GRACE: Duration = Duration::from_secs(10);

/// Server settings.
#[derive(Debug, Clone, Default)]
pub struct Config {
    /// Bearer token of `/api`; `None` = no authentication.
    pub token: Option<String>,
    /// Directory of the SQLite store; `None` = in memory only.
    pub data_dir: Option<PathBuf>,
    /// Registry limits.
    pub limits: Limits,
    /// The memory budget of the sessions, bytes (`--memory-budget`); `None`:
    /// [`budget::default_budget`], half the machine's memory.
    pub memory_budget: Option<u64>,
    /// Host names accepted besides the bound address's (`--allow-host`); default none.
    pub allow_hosts: Vec<AllowedHost>,
    /// Web origins accepted besides the server's own (`--allow-origin`); default none.
    pub allow_origins: Vec<AllowedOrigin>,
    /// The runtime the sessions plan on; `None`: the server's own (tests). `serve` gives them
    /// one of their own so that planning never delays an HTTP or WebSocket answer.
    pub planning: Option<tokio::runtime::Handle>,
    /// Connections one client address may hold open at once (`--max-connections-per-client`);
    /// `None`: [`MAX_CONNECTIONS_PER_CLIENT`].
    pub max_connections_per_client: Option<usize>,
    /// The oldest a frame may be when a subscriber that keeps pace takes it
    /// (`--max-frame-age`); it sets how many frames may be in flight to one
    /// ([`in_flight::budget`]). `None`: two periods of the session (one frame in flight).
    pub max_frame_age: Option<Duration>,
}

/// The default of [`Config::max_connections_per_client`]: a ground station's sessions and
/// streams fit many times over; a client opening connections without end does not.
pub const MAX_CONNECTIONS_PER_CLIENT: usize = 1024;

struct Inner {
    registry: Registry,
    max_connections_per_client: usize,
    max_frame_age: Option<Duration>,
    token: Option<String>,
    allow_hosts: Vec<AllowedHost>,
    allow_origins: Vec<AllowedOrigin>,
    shutdown: watch::Sender<bool>,
}

/// What every handler shares: the registry, the token, the shutdown signal.
#[derive(Clone)]
pub struct AppState(Arc<Inner>);

impl AppState {
    /// Opens the store (if any) and rebuilds its sessions.
    pub fn new(config: Config) -> Result<Self, StoreError> {
        let store = match &config.data_dir {
            Some(dir) => Some(Arc::new(Store::open(dir)?)),
            None => None,
        };
        let mut registry = Registry::new(store, config.limits)
            .with_memory_budget(config.memory_budget.unwrap_or_else(budget::default_budget));
        if let Some(planning) = config.planning {
            registry = registry.with_planning(planning);
        }
        tracing::info!(
            budget_mib = registry.budget().limit() >> 20,
            "memory budget of the sessions"
        );
        let (shutdown, _) = watch::channel(false);
        let state = Self(Arc::new(Inner {
            registry,
            max_connections_per_client: config
                .max_connections_per_client
                .unwrap_or(MAX_CONNECTIONS_PER_CLIENT),
            max_frame_age: config.max_frame_age,
            token: config.token,
            allow_hosts: config.allow_hosts,
            allow_origins: config.allow_origins,
            shutdown,
        }));
        let restored = state.registry().restore()?;
        if restored.sessions > 0 {
            tracing::info!(
                sessions = restored.sessions,
                "sessions rebuilt from the store"
            );
        }
        if restored.quarantined > 0 {
            tracing::warn!(
                sessions = restored.quarantined,
                "stored sessions quarantined: left in the store unread (see the warnings above)"
            );
        }
        Ok(state)
    }

    /// Stored sessions left unread at start (quarantined; see [`store`]).
    pub fn quarantined(&self) -> i64 {
        metrics::METRICS
            .store_quarantined
            .load(std::sync::atomic::Ordering::Relaxed)
    }

    /// The session registry.
    pub fn registry(&self) -> &Registry {
        &self.0.registry
    }

    /// The bound of a frame's age ([`Config::max_frame_age`]).
    pub fn max_frame_age(&self) -> Option<Duration> {
        self.0.max_frame_age
    }

    /// The token, when authentication is on.
    pub fn token(&self) -> Option<&str> {
        self.0.token.as_deref()
    }

    /// A receiver that changes when shutdown begins.
    pub fn shutdown_signal(&self) -> watch::Receiver<bool> {
        self.0.shutdown.subscribe()
    }

    /// Starts the demo and keeps it live: the realtime session named "demo" if one exists (a
    /// stored one comes back paused), else a new one of the example `demo.example`. It is played
    /// at `demo.speed`; whenever it finishes it shows its end for [`DEMO_HOLD`], then starts again
    /// from t = 0 (reset, play), until it is deleted, paused by hand, or the server shuts down.
    pub async fn start_demo(&self, demo: &Demo) -> Result<Session, ApiError> {
        let existing = self
            .registry()
            .list()
            .into_iter()
            .find(|h| h.name == "demo" && h.mode == Mode::Realtime);
        let handle = match existing {
            Some(h) => h,
            None => {
                let text = routes::examples::example_text(&demo.example).ok_or_else(|| {
                    ApiError::NotFound(format!("no example named {:?}", demo.example))
                })?;
                let mut scenario: crate::sim::Scenario = error::parse_json(text.as_bytes())?;
                scenario.name = "demo".into();
                let s = self
                    .registry()
                    .create(CreateSession {
                        scenario,
                        mode: Mode::Realtime,
                        speed: demo.speed,
                        paused: true,
                    })
                    .await?;
                self.registry().get(s.id).ok_or(ApiError::Internal)?
            }
        };
        play_from_anywhere(&handle, demo.speed).await?;
        self.keep_demo_live(handle.id, demo.speed);
        handle.session().await
    }

    /// The task that restarts the demo each time it finishes (see [`AppState::start_demo`]).
    fn keep_demo_live(&self, id: uuid::Uuid, speed: f64) {
        let state = self.clone();
        let mut shutdown = self.shutdown_signal();
        tokio::spawn(async move {
            let mut poll = tokio::time::interval(Duration::from_millis(250));
            loop {
                tokio::select! {
                    _ = poll.tick() => {}
                    _ = shutdown.changed() => return,
                }
                let Some(h) = state.registry().get(id) else {
                    return;
                };
                if h.summary().state != RunState::Finished {
                    continue;
                }
                tokio::select! {
                    _ = tokio::time::sleep(DEMO_HOLD) => {}
                    _ = shutdown.changed() => return,
                }
                // Still finished after the hold (nobody reset or deleted it meanwhile)?
                if h.summary().state != RunState::Finished {
                    continue;
                }
                match play_from_anywhere(&h, speed).await {
                    Ok(()) => tracing::info!(session = %id, "demo session restarted"),
                    Err(e) => {
                        tracing::warn!(session = %id, error = %e, "demo session: cannot restart");
                        return;
                    }
                }
            }
        });
    }
}

/// The demo session's settings (`serve --demo`, `--demo-speed`).
#[derive(Debug, Clone, PartialEq)]
pub struct Demo {
    /// The built-in example a new demo session is made of (`GET /api/v1/examples`).
    pub example: String,
    /// Its realtime speed, (0, 100].
    pub speed: f64,
}

impl Default for Demo {
    fn default() -> Self {
        Self {
            example: "stress-crossing".into(),
            speed: 1.0,
        }
    }
}

/// How long a finished demo shows its last frame before it starts again.
pub const DEMO_HOLD: Duration = Duration::from_secs(5);

/// Plays a realtime session at `speed`, resetting it first if it has finished (asked of its
/// task, so a session still replaying from the store answers once it is rebuilt).
async fn play_from_anywhere(h: &sessions::SessionHandle, speed: f64) -> Result<(), ApiError> {
    if h.session().await?.state == RunState::Finished {
        h.call(command::Op::Control {
            action: types::Action::Reset,
            speed: None,
        })
        .await?;
    }
    h.call(command::Op::Control {
        action: types::Action::Play,
        speed: Some(speed),
    })
    .await?;
    Ok(())
}

async fn not_found() -> ApiError {
    ApiError::NotFound("no such route".into())
}

async fn method_not_allowed() -> ApiError {
    ApiError::MethodNotAllowed
}

/// The whole application, served on `local_addr` (the Host and Origin rules follow from it).
pub fn app(state: AppState, local_addr: SocketAddr) -> Router {
    let guard = Arc::new(Guard::new(
        local_addr,
        &state.0.allow_hosts,
        &state.0.allow_origins,
    ));
    let (api, _) = utoipa_axum::router::OpenApiRouter::<AppState>::new()
        .merge(routes::api_router())
        .split_for_parts();
    let api = api
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .route_layer(axum::middleware::from_fn_with_state(
            state.clone(),
            auth::require_token,
        ));
    Router::new()
        .route("/api/v1/openapi.json", get(openapi::openapi_json))
        .nest("/api/v1", api)
        .merge(
            SwaggerUi::new("/docs").config(utoipa_swagger_ui::Config::from("/api/v1/openapi.json")),
        )
        .route("/healthz", get(openapi::healthz))
        .route("/metrics", get(openapi::metrics))
        .route("/", get(static_files::index))
        .route("/{*path}", get(static_files::asset))
        .fallback(not_found)
        .method_not_allowed_fallback(method_not_allowed)
        .layer(DefaultBodyLimit::max(MAX_BODY_BYTES))
        .layer(axum::middleware::from_fn(deadline))
        // Outermost last: sensitive headers are marked before the trace layer sees them; the
        // guard runs inside it, so refused requests are logged too.
        .layer(axum::middleware::from_fn_with_state(guard, guard::check))
        .layer(TraceLayer::new_for_http().make_span_with(request_log::RequestSpan))
        .layer(SetSensitiveRequestHeadersLayer::new(
            request_log::SENSITIVE_HEADERS,
        ))
        .with_state(state)
}

/// Serves `app(state, its address)` on `listener` until `shutdown` resolves; then tells every
/// stream to close, waits up to [`SHUTDOWN_GRACE`] for connections, and records the sessions'
/// progress.
pub async fn run(
    listener: TcpListener,
    state: AppState,
    shutdown: impl Future<Output = ()> + Send + 'static,
) -> std::io::Result<()> {
    let signal = state.0.shutdown.clone();
    let local_addr = listener.local_addr()?;
    let (done_tx, done_rx) = tokio::sync::oneshot::channel::<()>();
    let max_per_client = state.0.max_connections_per_client;
    let server = listen::serve(
        listener,
        app(state.clone(), local_addr),
        max_per_client,
        async move {
            shutdown.await;
            tracing::info!("shutting down");
            let _ = signal.send(true);
            let _ = done_tx.send(());
        },
    );
    let server = tokio::spawn(server);
    // Bound the wait for open connections once shutdown has begun.
    let result = tokio::select! {
        r = server => r.map_err(std::io::Error::other),
        _ = async {
            let _ = done_rx.await;
            tokio::time::sleep(SHUTDOWN_GRACE).await;
        } => {
            tracing::warn!("connections still open after the grace period; closing");
            Ok(())
        }
    };
    state.registry().shutdown().await;
    result
}

/// A future that resolves on SIGINT (Ctrl-C) or SIGTERM. The handlers are installed when this is
/// called (not when the future is first polled), so call it before announcing that the server
/// listens: a signal sent right after the announcement is then never lost.
pub fn shutdown_signal() -> impl Future<Output = ()> + Send + 'static {
    #[cfg(unix)]
    {
        use tokio::signal::unix::{SignalKind, signal};
        let term = signal(SignalKind::terminate()).ok();
        let int = signal(SignalKind::interrupt()).ok();
        async move {
            let wait = |s: Option<tokio::signal::unix::Signal>| async move {
                match s {
                    Some(mut s) => {
                        s.recv().await;
                    }
                    None => std::future::pending::<()>().await,
                }
            };
            tokio::select! {
                _ = wait(term) => {},
                _ = wait(int) => {},
            }
        }
    }
    #[cfg(not(unix))]
    {
        async {
            let _ = tokio::signal::ctrl_c().await;
        }
    }
}
