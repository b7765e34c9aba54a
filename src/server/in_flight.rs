//! What a subscriber has not yet taken: the frames sent to it whose ping has not come back.
//!
//! A WebSocket write completes once the kernel holds the bytes, so a server that writes each
//! frame as it comes fills the socket buffers of a slow reader (hundreds of frames, megabytes)
//! and the reader takes the past for the present. Instead every frame is followed by a ping
//! whose payload is the frame's sequence number (8 bytes, big-endian); a client's WebSocket
//! library answers a ping when it reads it (RFC 6455 §5.5.2), i.e. after it has read the frame
//! before it. So a pong for `seq` says: every frame up to `seq` is taken. The send task sends
//! the next frame — the newest, counting the skipped ones in `missed` — only while fewer than
//! [`budget`] frames are in flight:
//!
//! ```text
//! budget = 1                               by default (the bound: two periods)
//!        = max(1, ⌊max_age / period⌋ − 1)  with a bound max_age (`--max-frame-age`)
//! ```
//!
//! A frame waits behind at most `budget` others, so a client that takes a frame each period
//! takes each within `(budget + 1)·period ≤ max_age` of its tick (plus the network's delay); a
//! slower one gets frames aged by its own pace, never by a backlog; a stalled one, reading
//! again, finds at most `budget − 1` old frames and then the newest. What "taken" costs: one
//! round trip per frame in flight, so over a link of round trip r at most `budget / r` frames a
//! second reach the client (one per 0.1 ms on loopback).
//!
//! A client may answer ahead (a pong with a number it has not read, `u64::MAX` for all): the
//! frames up to it count as taken unread, and it has opted out of the gate — its backlog is its
//! own, bounded by the socket buffers as before. A pong of another length is not ours (RFC 6455
//! lets a client send them unasked) and takes nothing.
//!
//! A frame is taken when its pong comes; the time from its publication to then (an upper bound
//! of its age when the client took it) goes into `nullspace_frame_take_seconds`.

use std::collections::VecDeque;
use std::time::Duration;

use axum::body::Bytes;
use axum::extract::ws::Message;
use tokio::time::Instant;

use super::metrics::METRICS;

/// The frames in flight to one subscriber.
#[derive(Debug, Default)]
pub struct InFlight {
    /// Sequence number and publication instant of each frame sent and not yet taken, oldest
    /// first.
    sent: VecDeque<(u64, Instant)>,
    /// The sequence number of the next frame.
    next: u64,
    /// The highest sequence number a pong has answered.
    answered: Option<u64>,
}

impl InFlight {
    /// Frames sent and not yet taken.
    pub fn len(&self) -> usize {
        self.sent.len()
    }

    /// Whether none is in flight.
    pub fn is_empty(&self) -> bool {
        self.sent.is_empty()
    }

    /// Whether another frame may be sent: fewer than `budget` (at least one) in flight.
    pub fn has_room(&self, budget: usize) -> bool {
        self.sent.len() < budget.max(1)
    }

    /// Counts a frame, published at `at`, as sent; answers the ping to send right after it.
    pub fn sent(&mut self, at: Instant) -> Message {
        let seq = self.next;
        self.next += 1;
        // A client may answer ahead (a pong of a frame it has not read): its own choice.
        if self.answered.is_none_or(|a| seq > a) {
            self.sent.push_back((seq, at));
        }
        Message::Ping(Bytes::copy_from_slice(&seq.to_be_bytes()))
    }

    /// The pong of `seq` came back: the frames up to it are taken (and those up to it sent
    /// later: a client answering ahead takes them unread); answers how many were in flight.
    pub fn taken(&mut self, seq: u64) -> usize {
        self.answered = self.answered.max(Some(seq));
        let now = Instant::now();
        let mut n = 0;
        while let Some(&(s, at)) = self.sent.front()
            && s <= seq
        {
            self.sent.pop_front();
            METRICS
                .frame_take_seconds
                .observe(now.saturating_duration_since(at).as_secs_f64());
            n += 1;
        }
        n
    }
}

/// The sequence number a pong answers; `None` for a pong of no ping of ours (a client may send
/// them unasked, RFC 6455 §5.5.3).
pub fn pong_seq(payload: &[u8]) -> Option<u64> {
    <[u8; 8]>::try_from(payload).ok().map(u64::from_be_bytes)
}

/// How many frames may be in flight to a subscriber: 1 without a bound (the default bound, two
/// periods, leaves room for the one being taken only) or for frames of no period (step
/// requests); else `max(1, ⌊max_age / period⌋ − 1)` (see the module).
pub fn budget(max_age: Option<Duration>, period: Option<Duration>) -> usize {
    match (max_age, period) {
        (Some(max_age), Some(period)) if !period.is_zero() => {
            let fit = max_age.as_nanos() / period.as_nanos();
            usize::try_from(fit.saturating_sub(1))
                .unwrap_or(usize::MAX)
                .max(1)
        }
        _ => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ping_seq(m: Message) -> u64 {
        match m {
            Message::Ping(p) => pong_seq(&p).expect("8 bytes"),
            other => panic!("not a ping: {other:?}"),
        }
    }

    #[test]
    fn a_pong_takes_every_frame_up_to_its_ping() {
        let mut f = InFlight::default();
        let now = Instant::now();
        let first = ping_seq(f.sent(now));
        let _second = ping_seq(f.sent(now));
        let third = ping_seq(f.sent(now));
        assert_eq!(f.len(), 3);
        assert!(!f.has_room(3) && f.has_room(4));
        assert_eq!(f.taken(first), 1);
        assert_eq!(f.taken(first), 0, "a repeated pong takes nothing more");
        assert_eq!(f.taken(third), 2);
        assert!(f.is_empty() && f.has_room(1));
    }

    #[test]
    fn a_client_answering_ahead_takes_frames_unread() {
        let mut f = InFlight::default();
        f.sent(Instant::now());
        assert_eq!(f.taken(u64::MAX), 1);
        f.sent(Instant::now());
        assert!(f.is_empty());
    }

    #[test]
    fn pongs_of_no_ping_of_ours_answer_nothing() {
        assert_eq!(pong_seq(b""), None);
        assert_eq!(pong_seq(b"keepalive"), None);
        assert_eq!(pong_seq(&[0; 7]), None);
        assert_eq!(pong_seq(&[0, 0, 0, 0, 0, 0, 1, 2]), Some(258));
        let mut f = InFlight::default();
        f.sent(Instant::now());
        assert!(!f.has_room(0), "a budget is at least one frame");
    }

    #[test]
    fn the_budget_leaves_room_for_the_frame_being_taken() {
        let ms = Duration::from_millis;
        assert_eq!(budget(None, Some(ms(10))), 1);
        assert_eq!(budget(Some(ms(200)), None), 1);
        assert_eq!(budget(Some(ms(20)), Some(ms(10))), 1);
        assert_eq!(budget(Some(ms(29)), Some(ms(10))), 1);
        assert_eq!(budget(Some(ms(50)), Some(ms(10))), 4);
        assert_eq!(budget(Some(ms(5)), Some(ms(10))), 1);
        assert_eq!(budget(Some(ms(5)), Some(Duration::ZERO)), 1);
    }
}
