//! A response body written by blocking code, chunk by chunk, so that an answer of any length
//! holds a few chunks in memory, not itself (`POST /simulate`).
//!
//! ```text
//! blocking task ──io::Write──▶ ChunkWriter (CHUNK_BYTES) ──mpsc (CHUNKS_QUEUED)──▶ Body ──▶ hyper
//! ```
//!
//! The channel is bounded: while the client reads slower than the run writes, the run waits
//! (backpressure), so the server holds at most `(CHUNKS_QUEUED + 2) · CHUNK_BYTES` of it. A
//! client that goes away ends the run at its next chunk (the send fails); one that takes
//! nothing for [`STALL_TIMEOUT`] too, so that no blocking thread waits for ever.
//!
//! After the first byte the status is sent and cannot change. A run that fails later (a panic,
//! or a write that fails) writes its `trailer` if it has one (JSON Lines: an `{"error": …}`
//! line), then ends the body with an error: hyper closes the connection without the final
//! chunk, and the client's HTTP library reports an incomplete body.

use std::io;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::time::Duration;

use axum::body::{Body, Bytes};
use tokio::sync::mpsc;

/// Bytes gathered before a chunk is handed over.
pub const CHUNK_BYTES: usize = 64 << 10;
/// Chunks handed over and not yet taken by the connection before the writer waits.
pub const CHUNKS_QUEUED: usize = 4;
/// The longest the writer waits for the client to take a chunk before it gives up.
pub const STALL_TIMEOUT: Duration = Duration::from_secs(30);

type Chunk = Result<Bytes, io::Error>;

/// The `io::Write` end of a streamed body (see the module docs).
#[derive(Debug)]
pub struct ChunkWriter {
    buf: Vec<u8>,
    tx: mpsc::Sender<Chunk>,
    runtime: tokio::runtime::Handle,
}

impl ChunkWriter {
    fn send(&mut self, chunk: Chunk) -> io::Result<()> {
        let sent = self
            .runtime
            .block_on(tokio::time::timeout(STALL_TIMEOUT, self.tx.send(chunk)));
        match sent {
            Ok(Ok(())) => Ok(()),
            Ok(Err(_)) => Err(io::Error::new(
                io::ErrorKind::BrokenPipe,
                "the client has gone",
            )),
            Err(_) => Err(io::Error::new(
                io::ErrorKind::TimedOut,
                format!("the client took nothing for {} s", STALL_TIMEOUT.as_secs()),
            )),
        }
    }

    fn hand_over(&mut self) -> io::Result<()> {
        if self.buf.is_empty() {
            return Ok(());
        }
        let chunk = std::mem::replace(&mut self.buf, Vec::with_capacity(CHUNK_BYTES));
        self.send(Ok(Bytes::from(chunk)))
    }
}

impl io::Write for ChunkWriter {
    fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
        self.buf.extend_from_slice(bytes);
        if self.buf.len() >= CHUNK_BYTES {
            self.hand_over()?;
        }
        Ok(bytes.len())
    }

    fn flush(&mut self) -> io::Result<()> {
        self.hand_over()
    }
}

/// A body that `produce` writes on the blocking pool; `trailer` is written when it fails after
/// the first byte (see the module docs). Call from within the runtime.
pub fn body(
    what: &'static str,
    trailer: Option<&'static [u8]>,
    produce: impl FnOnce(&mut ChunkWriter) -> io::Result<()> + Send + 'static,
) -> Body {
    let (tx, mut rx) = mpsc::channel::<Chunk>(CHUNKS_QUEUED);
    let runtime = tokio::runtime::Handle::current();
    tokio::task::spawn_blocking(move || {
        let mut w = ChunkWriter {
            buf: Vec::with_capacity(CHUNK_BYTES),
            tx,
            runtime,
        };
        let produced = catch_unwind(AssertUnwindSafe(|| {
            produce(&mut w).and_then(|()| io::Write::flush(&mut w))
        }));
        let error = match produced {
            Ok(Ok(())) => return,
            // Nobody is left to tell.
            Ok(Err(e)) if e.kind() == io::ErrorKind::BrokenPipe => {
                tracing::debug!(what, "streamed answer: the client has gone");
                return;
            }
            Ok(Err(e)) => {
                tracing::warn!(what, error = %e, "streamed answer ended early");
                e
            }
            Err(_) => {
                tracing::error!(what, "streamed answer: the producer panicked");
                io::Error::other("the run failed")
            }
        };
        // A trailer on what was written so far (the buffer may end mid-line), then the error.
        let mut tail = std::mem::take(&mut w.buf);
        if let Some(t) = trailer {
            tail.extend_from_slice(t);
        }
        if !tail.is_empty() && w.send(Ok(Bytes::from(tail))).is_err() {
            return;
        }
        let _ = w.send(Err(error));
    });
    Body::from_stream(futures_util::stream::poll_fn(move |cx| rx.poll_recv(cx)))
}

#[cfg(test)]
mod tests {
    use std::io::Write;

    use futures_util::StreamExt;

    use super::*;

    /// The bytes, and whether the body ended without an error.
    async fn collect(body: Body) -> (Vec<u8>, bool) {
        let mut out = Vec::new();
        let mut data = body.into_data_stream();
        while let Some(chunk) = data.next().await {
            match chunk {
                Ok(bytes) => out.extend_from_slice(&bytes),
                Err(_) => return (out, false),
            }
        }
        (out, true)
    }

    #[tokio::test]
    async fn a_long_answer_arrives_whole_in_chunks() {
        let body = body("test", None, |w| {
            for i in 0..100_000u32 {
                writeln!(w, "{i}")?;
            }
            Ok(())
        });
        let (bytes, complete) = collect(body).await;
        assert!(complete);
        let text = String::from_utf8(bytes).unwrap();
        assert_eq!(text.lines().count(), 100_000);
        assert_eq!(text.lines().last(), Some("99999"));
    }

    #[tokio::test]
    async fn a_failure_after_the_first_byte_ends_the_body_with_an_error_after_the_trailer() {
        let body = body("test", Some(b"\nfailed\n"), |w| {
            w.write_all(b"partial")?;
            panic!("mid-stream");
        });
        let (bytes, complete) = collect(body).await;
        assert!(!complete);
        assert_eq!(bytes, b"partial\nfailed\n");
    }
}
