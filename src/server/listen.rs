//! The accept loop: HTTP/1 (with upgrades, for the WebSockets) on each accepted connection, with the limits a server on a network needs and `axum::serve` does not set:
//! a connection must send its request headers within [`HEADER_READ_TIMEOUT`] (a slow-loris
//! client that never finishes them is closed; the same timer runs while a kept-alive
//! connection waits for its next request, so an idle connection is closed after it too:
//! hyper starts it as soon as a response is done), and one client address holds at most
//! `max_per_client` connections at once (the next is closed at accept, and counted in
//! `nullspace_connections_refused_total`).
//!
//! Shutdown: once `shutdown` resolves no connection is accepted, each open one is asked to
//! finish (HTTP/1 after its response, WebSockets by their own close frames), and the loop
//! returns when all have closed.

use std::collections::HashMap;
use std::future::Future;
use std::net::{IpAddr, SocketAddr};
use std::pin::pin;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use axum::Router;
use hyper::server::conn::http1;
use hyper_util::rt::{TokioIo, TokioTimer};
use hyper_util::service::TowerToHyperService;
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::watch;

use super::metrics::METRICS;

/// The longest a connection may take to send a request's headers.
pub const HEADER_READ_TIMEOUT: Duration = Duration::from_secs(10);

/// Open connections per client address.
#[derive(Debug, Default)]
struct PerClient(Mutex<HashMap<IpAddr, usize>>);

/// One open connection of a client; gives its place back when dropped.
struct Place {
    clients: Arc<PerClient>,
    ip: IpAddr,
}

impl PerClient {
    fn take(self: &Arc<Self>, ip: IpAddr, max: usize) -> Option<Place> {
        let mut open = self.0.lock().unwrap_or_else(|e| e.into_inner());
        let n = open.entry(ip).or_default();
        if *n >= max {
            return None;
        }
        *n += 1;
        Some(Place {
            clients: self.clone(),
            ip,
        })
    }
}

impl Drop for Place {
    fn drop(&mut self) {
        let mut open = self.clients.0.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(n) = open.get_mut(&self.ip) {
            *n -= 1;
            if *n == 0 {
                open.remove(&self.ip);
            }
        }
    }
}

/// Serves `app` on `listener` until `shutdown` resolves and the open connections have closed.
pub async fn serve(
    listener: TcpListener,
    app: Router,
    max_per_client: usize,
    shutdown: impl Future<Output = ()>,
) {
    let clients = Arc::new(PerClient::default());
    // Sent once at shutdown; every connection task holds a receiver.
    let (stop_tx, stop_rx) = watch::channel(());
    let mut shutdown = pin!(shutdown);
    loop {
        let (tcp, peer) = tokio::select! {
            accepted = listener.accept() => match accepted {
                Ok(a) => a,
                Err(e) => {
                    // Out of descriptors or a connection reset before accept: wait, go on.
                    tracing::debug!(error = %e, "accept");
                    tokio::time::sleep(Duration::from_millis(50)).await;
                    continue;
                }
            },
            () = &mut shutdown => break,
        };
        let Some(place) = clients.take(peer.ip(), max_per_client) else {
            METRICS.connections_refused.fetch_add(1, Ordering::Relaxed);
            tracing::debug!(client = %peer, "connection refused: too many from this address");
            continue;
        };
        tokio::spawn(connection(tcp, peer, app.clone(), place, stop_rx.clone()));
    }
    drop(stop_rx);
    stop_tx.send_replace(());
    // `closed` resolves when the last connection task has ended.
    stop_tx.closed().await;
}

async fn connection(
    tcp: TcpStream,
    peer: SocketAddr,
    app: Router,
    _place: Place,
    mut stop: watch::Receiver<()>,
) {
    // TCP_NODELAY: a frame or a small update must not wait ~40 ms for Nagle + delayed ACK.
    if let Err(e) = tcp.set_nodelay(true) {
        tracing::debug!(error = %e, "set_nodelay");
    }
    let service = TowerToHyperService::new(app);
    let mut conn = pin!(
        http1::Builder::new()
            .timer(TokioTimer::new())
            .header_read_timeout(HEADER_READ_TIMEOUT)
            .serve_connection(TokioIo::new(tcp), service)
            .with_upgrades()
    );
    let mut asked_to_stop = false;
    loop {
        tokio::select! {
            result = conn.as_mut() => {
                if let Err(e) = result {
                    tracing::debug!(client = %peer, error = %e, "connection ended");
                }
                break;
            }
            _ = stop.changed(), if !asked_to_stop => {
                // Shutdown: finish what is under way, then close.
                asked_to_stop = true;
                conn.as_mut().graceful_shutdown();
            }
        }
    }
}
