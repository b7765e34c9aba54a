//! The WebSocket protocol of `GET /api/v1/sessions/{id}/stream` (api/asyncapi.yaml).
//!
//! One connection = a send task and a receive task joined with `select!`. The send task waits on
//! the session's frame `watch` (newest frame only), its event `broadcast` (bounded; a lagging
//! subscriber skips old events and gets `lagged` with their count), the replies of the receive
//! task (bounded mpsc), the pongs the receive task reads (a `watch` of the newest) and the
//! server's shutdown signal. A frame goes out only while the client has taken all but
//! [`in_flight::budget`] of those sent before (a ping follows each frame; its pong says it was
//! taken: [`InFlight`]), so no backlog builds in the socket buffers and what the client gets
//! is the newest frame when it asks for more. `missed` counts the frames of this subscriber's
//! rate (every k-th) that a newer frame replaced before it could be sent. A re-plan frame (the
//! session's answer to an update between two ticks, `"replan": true`) goes whatever the rate
//! and counts in no `missed`.
//!
//! Every close carries a code: 1000 session deleted or ended, 1001 shutdown, 1009 a message over
//! [`MAX_MESSAGE_BYTES`], 1007 / 1002 unreadable frames; when the client closes, tungstenite
//! answers its close frame as the receive task reads on, and the send task stops when the
//! receive task does (the reply channel closes). When the send task ends first, the receive task
//! is aborted; when the receive task ends first, the send task gets `CLOSE_GRACE` to finish.
//!
//! Client messages go through [`parse_client_message`]: `parse_json` (strict, field paths) as
//! REST bodies do, then the same checks.

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::time::Duration;

use axum::extract::ws::{CloseFrame, Message, Utf8Bytes, WebSocket, WebSocketUpgrade};
use axum::extract::{Path, State};
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use tokio::sync::{broadcast, mpsc, watch};

use super::AppState;
use super::command::{Op, Update, obstacle_from_value};
use super::error::{ApiError, parse_json};
use super::in_flight::{self, InFlight};
use super::messages::{ClientMessage, ErrorMessage, HelloMessage};
use super::metrics::METRICS;
use super::sessions::{SessionHandle, SubscriberGuard};
use super::types::{Action, check_steps};
use crate::sim::{Frame, FrameMembers};

/// Most replies queued for one connection.
const REPLY_QUEUE: usize = 16;
/// Largest client message, bytes.
pub const MAX_MESSAGE_BYTES: usize = 1 << 20;
/// What a connection reads from its socket at once, bytes. Tungstenite zero-fills this much of
/// its read buffer before every read, and a subscriber's task reads on every pong: its default
/// (128 KiB) cost more than the frame's write. A longer message still arrives whole (the
/// buffer grows to its length).
const READ_CHUNK_BYTES: usize = 4096;

/// The WebSocket settings of every route that upgrades (this stream and rosbridge).
pub(crate) fn configured(upgrade: WebSocketUpgrade) -> WebSocketUpgrade {
    upgrade
        .max_message_size(MAX_MESSAGE_BYTES)
        .read_buffer_size(READ_CHUNK_BYTES)
}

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
    Ok(configured(upgrade).on_upgrade(move |socket| async move {
        METRICS.ws_clients.fetch_add(1, Ordering::Relaxed);
        connection(socket, state, handle, guard).await;
        METRICS.ws_clients.fetch_sub(1, Ordering::Relaxed);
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

/// What the receive task asks the send task to send.
enum Outgoing {
    /// A reply (an `error` message).
    Text(String),
    /// A close frame: code and reason; the send task stops after it.
    Close(u16, &'static str),
}

/// How long the send task keeps the socket after a close frame it sent for a message it could
/// not read: unread bytes left in the socket would make the kernel answer the close with a
/// reset, and the client could lose the close frame with its code.
const CLOSE_LINGER: Duration = Duration::from_millis(500);
/// How long a connection whose receive side ended waits for its send side to finish.
const CLOSE_GRACE: Duration = Duration::from_secs(2);

/// The close frame for a message that could not be read (RFC 6455 §7.4.1). The error is
/// tungstenite's behind `axum::Error`, known here by its text: axum does not export the type.
fn close_for_read_error(e: &axum::Error) -> (u16, &'static str) {
    let text = e.to_string();
    if text.contains("Message too long") || text.contains("Space limit exceeded") {
        (1009, "message too big: at most 1048576 bytes")
    } else if text.contains("UTF-8") || text.contains("utf-8") {
        (1007, "text message is not UTF-8")
    } else {
        (1002, "WebSocket protocol error")
    }
}

pub(crate) fn close_message(code: u16, reason: &'static str) -> Message {
    Message::Close(Some(CloseFrame {
        code,
        reason: Utf8Bytes::from_static(reason),
    }))
}

/// What a connection's `subscribe` set: read by its send task.
#[derive(Debug)]
struct Subscription {
    /// Every k-th frame.
    every: AtomicU32,
    /// The Frame members sent ([`FrameMembers::bits`]).
    members: AtomicU64,
}

async fn connection(
    socket: WebSocket,
    state: AppState,
    handle: Arc<SessionHandle>,
    mut guard: SubscriberGuard,
) {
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
    let subscription = Arc::new(Subscription {
        every: AtomicU32::new(1),
        members: AtomicU64::new(FrameMembers::ALL.bits()),
    });
    let (reply_tx, mut reply_rx) = mpsc::channel::<Outgoing>(REPLY_QUEUE);
    // The highest frame sequence number a pong has answered: what the client has taken.
    let (pong_tx, mut pongs) = watch::channel(None::<u64>);
    let max_frame_age = state.max_frame_age();

    let sent = subscription.clone();
    let mut send_task = tokio::spawn(async move {
        let mut last_sent: Option<u64> = None;
        let mut in_flight = InFlight::default();
        let mut budget = 1;
        loop {
            tokio::select! {
                biased;
                _ = shutdown.changed() => {
                    let _ = sink.send(close_message(1001, "server shutting down")).await;
                    break;
                }
                reply = reply_rx.recv() => match reply {
                    // The receive side ended (the client closed; tungstenite answered it).
                    None => break,
                    Some(Outgoing::Text(text)) => {
                        if sink.send(Message::Text(text.into())).await.is_err() { break; }
                    }
                    Some(Outgoing::Close(code, reason)) => {
                        let _ = sink.send(close_message(code, reason)).await;
                        tokio::time::sleep(CLOSE_LINGER).await;
                        break;
                    }
                },
                event = events.recv() => match event {
                    Ok(event) => {
                        if sink.send(Message::Text(event.json.as_ref().into())).await.is_err() { break; }
                        if event.last {
                            let _ = sink.send(close_message(1000, "session deleted")).await;
                            break;
                        }
                    }
                    // The broadcast overwrote events this subscriber had not taken: say how many.
                    Err(broadcast::error::RecvError::Lagged(n)) => {
                        let text = format!("{{\"type\":\"lagged\",\"missed_events\":{n}}}");
                        if sink.send(Message::Text(text.into())).await.is_err() { break; }
                    }
                    Err(broadcast::error::RecvError::Closed) => {
                        let _ = sink.send(close_message(1000, "session ended")).await;
                        break;
                    }
                },
                pong = pongs.changed() => {
                    // The receive side ended: `reply_rx` says so too.
                    if pong.is_err() { break; }
                    if let Some(seq) = *pongs.borrow_and_update() {
                        in_flight.taken(seq);
                    }
                }
                // The client has not taken what it has: the watch keeps the newest meanwhile.
                changed = frames.changed(), if in_flight.has_room(budget) => {
                    if changed.is_err() {
                        // The session stopped: deliver a pending session_deleted, then close.
                        while let Ok(event) = events.try_recv() {
                            let _ = sink.send(Message::Text(event.json.as_ref().into())).await;
                        }
                        let _ = sink.send(close_message(1000, "session ended")).await;
                        break;
                    }
                    let Some(p) = frames.borrow_and_update().clone() else { continue };
                    let k = u64::from(sent.every.load(Ordering::Relaxed).max(1));
                    // A re-plan answers an update: it goes whatever the rate, and the ticks'
                    // count (`missed`, every k-th) goes on from the last tick sent.
                    let missed = match last_sent {
                        _ if p.replan => 0,
                        Some(last) if p.step > last => {
                            let due = (p.step - last) / k;
                            if due == 0 { continue; }
                            due - 1
                        }
                        _ => 0,
                    };
                    // The members subscribed; right after a new `subscribe`, a frame published
                    // before it may have only the whole Frame (or nothing, then the next).
                    let members = FrameMembers::from_bits(sent.members.load(Ordering::Relaxed));
                    let Some(json) = p.text(members).or_else(|| p.json()) else { continue };
                    let text = if p.replan {
                        format!(
                            "{{\"type\":\"frame\",\"missed\":0,\"replan\":true,\"frame\":{json}}}"
                        )
                    } else {
                        last_sent = Some(p.step);
                        format!("{{\"type\":\"frame\",\"missed\":{missed},\"frame\":{json}}}")
                    };
                    budget = in_flight::budget(max_frame_age, p.period);
                    let ping = in_flight.sent(p.at);
                    if sink.feed(Message::Text(text.into())).await.is_err() { break; }
                    if sink.send(ping).await.is_err() { break; }
                    METRICS.frames_sent.fetch_add(1, Ordering::Relaxed);
                    METRICS.frames_dropped.fetch_add(missed, Ordering::Relaxed);
                }
            }
        }
    });

    let mut recv_task = tokio::spawn(async move {
        while let Some(msg) = stream.next().await {
            let text = match msg {
                Ok(Message::Text(t)) => t,
                Ok(Message::Binary(_)) => {
                    let e = ApiError::Malformed {
                        message: "messages are JSON text".into(),
                        field: None,
                    };
                    if reply_tx.send(Outgoing::Text(error_text(&e))).await.is_err() {
                        break;
                    }
                    continue;
                }
                // tungstenite queues the answering close frame; reading on sends it, and then
                // the stream ends.
                Ok(Message::Close(_)) => continue,
                Ok(Message::Pong(payload)) => {
                    // Kept as the highest: an unasked pong after ours must not hide ours.
                    if let Some(seq) = in_flight::pong_seq(&payload) {
                        pong_tx.send_if_modified(|v| {
                            let higher = v.is_none_or(|v| seq > v);
                            if higher {
                                *v = Some(seq);
                            }
                            higher
                        });
                    }
                    continue;
                }
                Ok(_) => continue,
                Err(e) => {
                    let (code, reason) = close_for_read_error(&e);
                    tracing::debug!(error = %e, code, "closing a WebSocket after a read error");
                    let _ = reply_tx.send(Outgoing::Close(code, reason)).await;
                    break;
                }
            };
            let reply = match parse_client_message(text.as_bytes()) {
                Ok(request) => client_request(&handle, &subscription, &mut guard, request).await,
                Err(e) => Err(e),
            };
            if let Err(e) = reply
                && reply_tx.send(Outgoing::Text(error_text(&e))).await.is_err()
            {
                break;
            }
        }
    });

    tokio::select! {
        _ = &mut send_task => recv_task.abort(),
        _ = &mut recv_task => {
            // Let the send side deliver its close frame (it stops when the replies end).
            if tokio::time::timeout(CLOSE_GRACE, &mut send_task).await.is_err() {
                send_task.abort();
            }
        }
    }
}

/// A client message, parsed and checked as far as it can be without the session.
#[derive(Debug)]
pub enum ClientRequest {
    /// `subscribe`: every k-th frame, of these members.
    Subscribe {
        /// k.
        every: u32,
        /// The members.
        members: FrameMembers,
    },
    /// An operation on the session (the same as REST's).
    Op(Op),
}

/// Parses one client message: the entry point of the server (and of the fuzz target). Errors
/// name the field by its JSON path, as REST's do (`planner.k_max`, `obstacle.primitives[0]`).
pub fn parse_client_message(text: &[u8]) -> Result<ClientRequest, ApiError> {
    let msg: ClientMessage = parse_json(text)?;
    let op = match msg {
        ClientMessage::Subscribe { every, fields } => {
            if every == 0 || every > 1_000_000 {
                return Err(ApiError::invalid(
                    "every",
                    format!("must be in 1..=1000000, got {every}"),
                ));
            }
            let members = match fields {
                None => FrameMembers::ALL,
                Some(names) => FrameMembers::from_names(&names).map_err(|i| {
                    ApiError::invalid(
                        format!("fields[{i}]"),
                        format!(
                            "{:?} is not a Frame member; they are {}",
                            names[i],
                            Frame::MEMBERS.join(", ")
                        ),
                    )
                })?,
            };
            return Ok(ClientRequest::Subscribe { every, members });
        }
        ClientMessage::Play => control(Action::Play),
        ClientMessage::Pause => control(Action::Pause),
        ClientMessage::Reset => control(Action::Reset),
        ClientMessage::Speed { speed } => Op::Speed(speed),
        ClientMessage::Step { steps } => {
            check_steps(steps, "steps")?;
            Op::Step(steps)
        }
        ClientMessage::ObstaclePut { id, obstacle } => Op::Update(Update::ObstaclePut {
            obstacle: obstacle_from_value(&id, obstacle).map_err(|e| prefix(e, "obstacle"))?,
        }),
        ClientMessage::Update(update) => Op::Update(update),
    };
    Ok(ClientRequest::Op(op))
}

fn control(action: Action) -> Op {
    Op::Control {
        action,
        speed: None,
    }
}

/// Carries out one parsed client message.
async fn client_request(
    handle: &SessionHandle,
    subscription: &Subscription,
    guard: &mut SubscriberGuard,
    request: ClientRequest,
) -> Result<(), ApiError> {
    let op = match request {
        ClientRequest::Subscribe { every, members } => {
            // The session publishes the selection from its next frame on; then the send task
            // takes it.
            guard.select(members);
            subscription.every.store(every, Ordering::Relaxed);
            subscription
                .members
                .store(members.bits(), Ordering::Relaxed);
            return Ok(());
        }
        ClientRequest::Op(op) => op,
    };
    let field = match &op {
        Op::Update(update) => update.field(),
        _ => "",
    };
    handle
        .call(op)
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
