//! The WebSocket protocol of `GET /api/v1/sessions/{id}/stream` (api/asyncapi.yaml).
//!
//! One connection = a send task and a receive task joined with `select!`: when either ends, the
//! other is aborted. The send task waits on the session's frame `watch` (newest frame only), its
//! event `broadcast` (bounded; a lagging subscriber skips old events), the replies of the
//! receive task (bounded mpsc) and the server's shutdown signal. `missed` counts the frames of
//! this subscriber's rate (every k-th) that a newer frame replaced before it could be sent.

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, Ordering};

use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use tokio::sync::{broadcast, mpsc};

use super::AppState;
use super::error::{ApiError, parse_json};
use super::metrics::METRICS;
use super::routes::{obstacle_from_value, session_op};
use super::sessions::{Op, SessionHandle};
use super::types::{ClientMessage, ErrorMessage, HelloMessage, ObstaclePatch, check_steps};

/// Most replies queued for one connection.
const REPLY_QUEUE: usize = 16;
/// Largest client message, bytes.
pub const MAX_MESSAGE_BYTES: usize = 1 << 20;

/// Upgrades to the session's stream.
#[utoipa::path(
    get,
    path = "/sessions/{id}/stream",
    operation_id = "stream_session",
    tag = "stream",
    params(("id" = String, Path, description = "Session id"),
           ("token" = Option<String>, Query, description = "Bearer token, percent-encoded, for browsers (accepted on this route only)")),
    responses(
        (status = 101, description = "Switching to the WebSocket protocol of api/asyncapi.yaml"),
        (status = 400, description = "Not a WebSocket upgrade", body = super::error::ErrorBody),
        (status = 401, description = "Token missing or wrong", body = super::error::ErrorBody),
        (status = 403, description = "Origin not the server's own nor allow-listed (docs/security.md)", body = super::error::ErrorBody),
        (status = 404, description = "Unknown session", body = super::error::ErrorBody),
        (status = 421, description = "Host not a name this server answers to (docs/security.md)", body = super::error::ErrorBody),
        (status = 429, description = "Too many subscribers", body = super::error::ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn stream(
    State(state): State<AppState>,
    Path(id): Path<String>,
    upgrade: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let handle = state.registry().find(&id)?;
    let upgrade = upgrade.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    let max = state.registry().limits().max_subscribers;
    let guard = handle
        .add_subscriber(max)
        .ok_or_else(|| ApiError::TooMany(format!("at most {max} subscribers per session")))?;
    Ok(upgrade
        .max_message_size(MAX_MESSAGE_BYTES)
        .on_upgrade(move |socket| async move {
            METRICS.ws_clients.fetch_add(1, Ordering::Relaxed);
            connection(socket, state, handle).await;
            METRICS.ws_clients.fetch_sub(1, Ordering::Relaxed);
            drop(guard);
        }))
}

fn error_text(e: &ApiError) -> String {
    let body = e.body();
    serde_json::to_string(&ErrorMessage {
        kind: "error",
        error: &body.error,
    })
    .unwrap_or_default()
}

async fn connection(socket: WebSocket, state: AppState, handle: Arc<SessionHandle>) {
    let (mut sink, mut stream) = socket.split();
    // Subscribe before the hello, so nothing after it is lost.
    let mut frames = handle.frames();
    frames.mark_unchanged();
    let mut events = handle.events();
    let mut shutdown = state.shutdown_signal();
    let hello = match handle.session().await {
        Ok(s) => serde_json::to_string(&HelloMessage {
            kind: "hello",
            session: &s,
        })
        .unwrap_or_default(),
        Err(e) => error_text(&e),
    };
    if sink.send(Message::Text(hello.into())).await.is_err() {
        return;
    }
    let every = Arc::new(AtomicU32::new(1));
    let (reply_tx, mut reply_rx) = mpsc::channel::<String>(REPLY_QUEUE);

    let every_send = every.clone();
    let mut send_task = tokio::spawn(async move {
        let mut last_sent: Option<u64> = None;
        loop {
            tokio::select! {
                biased;
                _ = shutdown.changed() => {
                    let _ = sink.send(Message::Close(Some(CloseFrame {
                        code: 1001,
                        reason: Utf8Bytes::from_static("server shutting down"),
                    }))).await;
                    break;
                }
                reply = reply_rx.recv() => {
                    let Some(text) = reply else { break };
                    if sink.send(Message::Text(text.into())).await.is_err() { break; }
                }
                event = events.recv() => match event {
                    Ok(text) => {
                        let deleted = text.contains("\"event\":\"session_deleted\"");
                        if sink.send(Message::Text(text.as_ref().into())).await.is_err() { break; }
                        if deleted {
                            let _ = sink.send(Message::Close(Some(CloseFrame {
                                code: 1000,
                                reason: Utf8Bytes::from_static("session deleted"),
                            }))).await;
                            break;
                        }
                    }
                    Err(broadcast::error::RecvError::Lagged(_)) => continue,
                    Err(broadcast::error::RecvError::Closed) => break,
                },
                changed = frames.changed() => {
                    if changed.is_err() {
                        // The session stopped: deliver a pending session_deleted, then close.
                        while let Ok(text) = events.try_recv() {
                            let _ = sink.send(Message::Text(text.as_ref().into())).await;
                        }
                        let _ = sink.send(Message::Close(None)).await;
                        break;
                    }
                    let Some(p) = frames.borrow_and_update().clone() else { continue };
                    let k = u64::from(every_send.load(Ordering::Relaxed).max(1));
                    let missed = match last_sent {
                        Some(last) if p.step > last => {
                            let due = (p.step - last) / k;
                            if due == 0 { continue; }
                            due - 1
                        }
                        _ => 0,
                    };
                    last_sent = Some(p.step);
                    let text = format!(
                        "{{\"type\":\"frame\",\"missed\":{missed},\"frame\":{}}}",
                        p.json
                    );
                    if sink.send(Message::Text(text.into())).await.is_err() { break; }
                    METRICS.frames_sent.fetch_add(1, Ordering::Relaxed);
                    METRICS.frames_dropped.fetch_add(missed, Ordering::Relaxed);
                }
            }
        }
    });

    let mut recv_task = tokio::spawn(async move {
        while let Some(Ok(msg)) = stream.next().await {
            let text = match msg {
                Message::Text(t) => t,
                Message::Binary(_) => {
                    let e = ApiError::Malformed {
                        message: "messages are JSON text".into(),
                        field: None,
                    };
                    if reply_tx.send(error_text(&e)).await.is_err() {
                        break;
                    }
                    continue;
                }
                Message::Close(_) => break,
                _ => continue,
            };
            if let Err(e) = client_message(&handle, &every, text.as_bytes()).await
                && reply_tx.send(error_text(&e)).await.is_err()
            {
                break;
            }
        }
    });

    tokio::select! {
        _ = &mut send_task => recv_task.abort(),
        _ = &mut recv_task => send_task.abort(),
    }
}

/// Handles one client message: the same operations as REST.
async fn client_message(
    handle: &SessionHandle,
    every: &AtomicU32,
    text: &[u8],
) -> Result<(), ApiError> {
    let msg: ClientMessage = parse_json(text)?;
    let op = match msg {
        ClientMessage::Subscribe { every: k } => {
            if k == 0 || k > 1_000_000 {
                return Err(ApiError::invalid("every", "must be in 1..=1000000"));
            }
            every.store(k, Ordering::Relaxed);
            return Ok(());
        }
        ClientMessage::Play => Op::Control {
            action: super::types::Action::Play,
            speed: None,
        },
        ClientMessage::Pause => Op::Control {
            action: super::types::Action::Pause,
            speed: None,
        },
        ClientMessage::Reset => Op::Control {
            action: super::types::Action::Reset,
            speed: None,
        },
        ClientMessage::Speed { speed } => Op::Speed(speed),
        ClientMessage::Step { steps } => {
            check_steps(steps, "steps")?;
            Op::Step(steps)
        }
        ClientMessage::ObstaclePut { id, obstacle } => {
            Op::PutObstacle(obstacle_from_value(&id, obstacle).map_err(|e| prefix(e, "obstacle"))?)
        }
        ClientMessage::ObstaclePatch { id, pose, twist, t } => {
            Op::PatchObstacle(id, ObstaclePatch { pose, twist, t })
        }
        ClientMessage::ObstacleDelete { id } => Op::DeleteObstacle(id),
        ClientMessage::Target { target } => Op::Target(target),
        ClientMessage::Planner { planner } => Op::Planner(planner),
        ClientMessage::Joints { q } => Op::Joints(q),
    };
    let field = match &op {
        Op::PutObstacle(_) => "obstacle",
        Op::Target(_) => "target",
        Op::Planner(_) => "planner",
        _ => "",
    };
    session_op(handle, op)
        .await
        .map(|_| ())
        .map_err(|e| prefix(e, field))
}

fn prefix(e: ApiError, prefix: &str) -> ApiError {
    match e {
        ApiError::Invalid { message, field } if !prefix.is_empty() => {
            let v = crate::sim::ValidationError::new(field, message).under(prefix);
            ApiError::Invalid {
                message: v.message,
                field: v.path,
            }
        }
        other => other,
    }
}
