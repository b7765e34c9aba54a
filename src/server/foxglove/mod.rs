//! The Foxglove bridge (`serve --foxglove ADDR`, docs/foxglove.md): the Foxglove WebSocket
//! protocol, served by the official SDK (`foxglove` crate) on a port of its own, with one channel
//! set per session ([`channels`]) and client publishing of obstacle poses ([`publish`]).
//!
//! ```text
//! Registry ──every 250 ms: list()──▶ reconcile ──new──▶ SessionChannels::new + forward task
//!                                               └─gone─▶ close (clients get unadvertise)
//! SessionHandle::frames() (watch, newest) ──▶ forward task ──Frame──▶ SessionChannels::log
//! Foxglove client ──subscribe──▶ Listener: the session's first subscription takes a
//!                                SubscriberGuard (the session publishes only while it has one),
//!                                the last unsubscribe drops it
//! Foxglove client ──publish /sessions/{id}/obstacles/{oid}/pose──▶ parse ──▶ queue (64)
//!                  ──▶ one task, in order: Update::ObstaclePatch, as PATCH …/obstacles/{oid}
//!                  ◀── status message on any refusal
//! ```
//!
//! The registry announces no creations, so the bridge follows it by polling ([`RECONCILE_EVERY`]):
//! a session's channels appear, and go, within that time of its creation or deletion.
//! The listener's callbacks run on the SDK's connection tasks and must not block: they take the
//! bridge's `std::sync::Mutex` for a few map operations and never across an `.await` (nor while
//! closing channels, which calls back into the listener).

pub mod channels;
pub mod publish;

use std::collections::HashMap;
use std::net::{IpAddr, SocketAddr};
use std::sync::{Arc, Mutex};
use std::time::Duration;

use foxglove::websocket::{Capability, ChannelView, Client, ClientChannel, ServerListener, Status};
use foxglove::{Context, WebSocketServer};
use tokio::sync::{Notify, mpsc, oneshot};
use uuid::Uuid;

use super::AppState;
use super::command::Update;
use super::sessions::{SessionHandle, SubscriberGuard};
use super::types::ObstaclePatch;
use crate::sim::Frame;
use channels::SessionChannels;

/// How often the bridge compares its channel sets with the registry's sessions.
pub const RECONCILE_EVERY: Duration = Duration::from_millis(250);
/// Published poses queued before further ones are refused (with a status message).
const PUBLISH_QUEUE: usize = 64;

/// Why the bridge could not start.
#[derive(Debug, thiserror::Error)]
pub enum BridgeError {
    /// The SDK's server could not bind or start.
    #[error("cannot serve Foxglove on {addr}: {source}")]
    Start {
        /// The address asked for.
        addr: SocketAddr,
        /// What the SDK said.
        #[source]
        source: foxglove::FoxgloveError,
    },
}

/// One session as the bridge follows it.
struct Live {
    channels: Arc<SessionChannels>,
    /// Subscriptions of all clients to this session's channels.
    subscriptions: u32,
    /// Held while `subscriptions > 0`, so that the session publishes its frames.
    guard: Option<SubscriberGuard>,
    /// Asks the forward task to send the current frame (on the first subscription).
    kick: Arc<Notify>,
    /// Dropping it ends the forward task.
    _stop: oneshot::Sender<()>,
}

/// A published pose, parsed, on its way to the session.
struct Published {
    client: Client,
    topic: String,
    session: Uuid,
    obstacle: String,
    patch: ObstaclePatch,
}

struct Bridge {
    state: AppState,
    sessions: Mutex<HashMap<Uuid, Live>>,
    inputs: mpsc::Sender<Published>,
}

impl Bridge {
    fn sessions(&self) -> std::sync::MutexGuard<'_, HashMap<Uuid, Live>> {
        self.sessions.lock().unwrap_or_else(|e| e.into_inner())
    }
}

/// The session a server channel's topic belongs to (`/sessions/{id}/…`).
fn session_of(topic: &str) -> Option<Uuid> {
    let rest = topic.strip_prefix("/sessions/")?;
    Uuid::parse_str(rest.split('/').next()?).ok()
}

fn refuse(client: &Client, topic: &str, message: String) {
    tracing::info!(target: "nullspace::server::foxglove", topic, "refused: {message}");
    client.send_status(Status::error(message).with_id(format!("publish {topic}")));
}

/// The SDK's callbacks.
struct Listener(Arc<Bridge>);

impl ServerListener for Listener {
    fn on_subscribe(&self, client: Client, channel: ChannelView) {
        let Some(id) = session_of(channel.topic()) else {
            return;
        };
        let max = self.0.state.registry().limits().max_subscribers;
        let handle = self.0.state.registry().get(id);
        let mut sessions = self.0.sessions();
        let Some(live) = sessions.get_mut(&id) else {
            return;
        };
        live.subscriptions += 1;
        if live.guard.is_none() {
            live.guard = handle.and_then(|h| h.add_subscriber(max));
            match live.guard {
                Some(_) => live.kick.notify_one(),
                None => client.send_status(Status::warning(format!(
                    "session {id} has {max} subscribers already: no frames until one leaves"
                ))),
            }
        }
    }

    fn on_unsubscribe(&self, _client: Client, channel: ChannelView) {
        let Some(id) = session_of(channel.topic()) else {
            return;
        };
        let mut sessions = self.0.sessions();
        if let Some(live) = sessions.get_mut(&id) {
            live.subscriptions = live.subscriptions.saturating_sub(1);
            if live.subscriptions == 0 {
                live.guard = None;
            }
        }
    }

    fn on_client_advertise(&self, client: Client, channel: &ClientChannel) {
        if publish::parse_topic(&channel.topic).is_none() {
            refuse(
                &client,
                &channel.topic,
                format!(
                    "{:?}: only /sessions/{{id}}/obstacles/{{oid}}/pose can be published",
                    channel.topic
                ),
            );
        } else if channel.encoding != "json" {
            refuse(
                &client,
                &channel.topic,
                format!(
                    "{:?}: encoding {:?}; poses are published as json",
                    channel.topic, channel.encoding
                ),
            );
        }
    }

    fn on_message_data(&self, client: Client, channel: &ClientChannel, payload: &[u8]) {
        let topic = &channel.topic;
        let Some(target) = publish::parse_topic(topic) else {
            return refuse(
                &client,
                topic,
                format!("{topic:?}: only /sessions/{{id}}/obstacles/{{oid}}/pose can be published"),
            );
        };
        if channel.encoding != "json" {
            return refuse(&client, topic, format!("{topic:?}: not json"));
        }
        let patch = match publish::parse_pose_message(target.session, payload) {
            Ok(p) => p,
            Err(e) => {
                let body = e.body().error;
                let field = body.field.map(|f| format!(" at {f}")).unwrap_or_default();
                return refuse(&client, topic, format!("{topic}: {}{field}", body.message));
            }
        };
        let input = Published {
            client: client.clone(),
            topic: topic.clone(),
            session: target.session,
            obstacle: target.obstacle,
            patch,
        };
        if self.0.inputs.try_send(input).is_err() {
            refuse(
                &client,
                topic,
                format!("{topic}: too many poses queued; this one was dropped"),
            );
        }
    }
}

/// Applies published poses one at a time, in the order they came, as REST's PATCH does.
async fn apply_inputs(state: AppState, mut inputs: mpsc::Receiver<Published>) {
    while let Some(p) = inputs.recv().await {
        let Some(handle) = state.registry().get(p.session) else {
            refuse(
                &p.client,
                &p.topic,
                format!("no session with id {}", p.session),
            );
            continue;
        };
        match handle
            .call(Update::patch(p.obstacle.clone(), p.patch))
            .await
        {
            Ok(_) => {
                tracing::debug!(session = %p.session, obstacle = %p.obstacle, "foxglove: obstacle pose applied")
            }
            Err(e) => {
                let body = e.body().error;
                let field = body
                    .field
                    .filter(|f| !f.is_empty())
                    .map(|f| format!(" at {f}"))
                    .unwrap_or_default();
                refuse(
                    &p.client,
                    &p.topic,
                    format!("{}: {}{field}", p.topic, body.message),
                );
            }
        }
    }
}

/// Sends a session's frames to its channels while anyone subscribes, until `stop` or the
/// session ends.
async fn forward(
    handle: Arc<SessionHandle>,
    channels: Arc<SessionChannels>,
    kick: Arc<Notify>,
    mut stop: oneshot::Receiver<()>,
) {
    let mut frames = handle.frames();
    loop {
        tokio::select! {
            _ = &mut stop => return,
            _ = kick.notified() => {
                // A paused or lockstep session publishes nothing until it ticks: show where it is.
                if let Ok(s) = handle.session().await
                    && let Some(frame) = s.frame
                {
                    channels.log(&frame);
                }
            }
            changed = frames.changed() => {
                if changed.is_err() {
                    return;
                }
                if !channels.has_sinks() {
                    continue;
                }
                let json = frames.borrow_and_update().as_ref().and_then(|p| p.json().cloned());
                let Some(json) = json else { continue };
                match serde_json::from_str::<Frame>(&json) {
                    Ok(frame) => channels.log(&frame),
                    Err(e) => tracing::warn!(session = %handle.id, error = %e, "foxglove: unreadable frame"),
                }
            }
        }
    }
}

/// Adds channels for new sessions and closes those of deleted ones.
fn reconcile(bridge: &Bridge, ctx: &Arc<Context>) {
    let live: Vec<Arc<SessionHandle>> = bridge.state.registry().list();
    let mut gone = Vec::new();
    {
        let mut sessions = bridge.sessions();
        sessions.retain(|id, l| {
            let keep = live.iter().any(|h| h.id == *id);
            if !keep {
                gone.push(l.channels.clone());
            }
            keep
        });
        for h in live {
            if sessions.contains_key(&h.id) {
                continue;
            }
            let channels = match SessionChannels::new(ctx, h.id) {
                Ok(c) => Arc::new(c),
                Err(e) => {
                    tracing::warn!(session = %h.id, error = %e, "foxglove: cannot advertise the session");
                    continue;
                }
            };
            let (stop_tx, stop_rx) = oneshot::channel();
            let kick = Arc::new(Notify::new());
            tokio::spawn(forward(h.clone(), channels.clone(), kick.clone(), stop_rx));
            tracing::debug!(session = %h.id, "foxglove: channels advertised");
            sessions.insert(
                h.id,
                Live {
                    channels,
                    subscriptions: 0,
                    guard: None,
                    kick,
                    _stop: stop_tx,
                },
            );
        }
    }
    // Outside the lock: closing calls back into the listener (on_unsubscribe).
    for c in gone {
        c.close();
    }
}

/// `ip` as the SDK's bind takes it (`host:port` text: an IPv6 address in brackets).
fn host_text(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => format!("[{v6}]"),
    }
}

/// Starts the bridge on `addr` (port 0: any free one) and answers the address it listens on.
/// It follows `state`'s registry until the server's shutdown begins, then stops.
pub async fn start(state: AppState, addr: SocketAddr) -> Result<SocketAddr, BridgeError> {
    let ctx = Context::new();
    let (inputs_tx, inputs_rx) = mpsc::channel(PUBLISH_QUEUE);
    let bridge = Arc::new(Bridge {
        state: state.clone(),
        sessions: Mutex::new(HashMap::new()),
        inputs: inputs_tx,
    });
    reconcile(&bridge, &ctx);
    let server = WebSocketServer::new()
        .name(format!("nullspace {}", env!("CARGO_PKG_VERSION")))
        .bind(host_text(addr.ip()), addr.port())
        .context(&ctx)
        .capabilities([Capability::ClientPublish])
        .supported_encodings(["json"])
        .listener(Arc::new(Listener(bridge.clone())))
        .start()
        .await
        .map_err(|source| BridgeError::Start { addr, source })?;
    let local = SocketAddr::new(addr.ip(), server.port());
    tokio::spawn(apply_inputs(state.clone(), inputs_rx));
    let mut shutdown = state.shutdown_signal();
    tokio::spawn(async move {
        let mut poll = tokio::time::interval(RECONCILE_EVERY);
        poll.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            tokio::select! {
                _ = poll.tick() => reconcile(&bridge, &ctx),
                _ = shutdown.changed() => break,
            }
        }
        tracing::info!("foxglove: stopping");
        let closing: Vec<_> = bridge
            .sessions()
            .drain()
            .map(|(_, l)| l.channels.clone())
            .collect();
        for c in closing {
            c.close();
        }
        server.stop().wait().await;
    });
    Ok(local)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_name_their_session() {
        let id = Uuid::new_v4();
        assert_eq!(
            session_of(&format!("/sessions/{id}/joint_states")),
            Some(id)
        );
        assert_eq!(session_of(&format!("/sessions/{id}")), Some(id));
        assert_eq!(session_of("/sessions/demo/tf"), None);
        assert_eq!(session_of("/tf"), None);
    }

    #[test]
    fn ipv6_hosts_are_bracketed() {
        assert_eq!(host_text("127.0.0.1".parse().expect("ip")), "127.0.0.1");
        assert_eq!(host_text("::1".parse().expect("ip")), "[::1]");
    }
}
