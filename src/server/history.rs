//! A session's kept frame history: bounded, thinned evenly, so a whole run can be replayed.
//!
//! ```text
//! keep frame n  ⇔  n.step ≡ 0 (mod stride)          stride = 1, 2, 4, …
//! when more than CAPACITY frames are kept: drop those with step ≢ 0 (mod 2·stride), stride ×= 2
//! ```
//!
//! So a run of S ticks is covered from step 0 to its end with spacing `stride` = the least power
//! of two with S / stride ≤ [`HISTORY_CAPACITY`]: between 512 and 1024 frames once it is long,
//! every frame while it is short. The newest frame is always the simulation's current one, which
//! [`History::frames_with`] appends when the thinning did not keep it, so a replay ends where the
//! run is. Dropped frames go to a spare pool and are refilled in place
//! ([`Refill`](crate::sim::frame::Refill)), so a warmed-up history allocates nothing per tick.
//!
//! Memory (measured, docs/server.md): ≈ 1.9 KiB per kept Frame with 2 obstacles and 21 key
//! points, ≈ 2 MiB for a full history (the spares refill what thinning freed, so kept + spare
//! stay ≤ 1025 while running, ≤ 513 spares after a reset). It is owned by
//! the session task; nothing else holds it, and a reset clears it.

use serde::{Deserialize, Serialize};
use utoipa::ToSchema;

use crate::sim::frame::Refill;
use crate::sim::text::{Digits, Text};
use crate::sim::{Frame, JsonFields};

/// Most frames kept per session before thinning.
pub const HISTORY_CAPACITY: usize = 1024;

/// The kept frames of one session (see the module docs).
#[derive(Debug, Clone)]
pub struct History {
    frames: Vec<Frame>,
    spare: Vec<Frame>,
    stride: u64,
    capacity: usize,
}

impl Default for History {
    fn default() -> Self {
        Self::with_capacity(HISTORY_CAPACITY)
    }
}

impl History {
    /// An empty history keeping at most `capacity` (≥ 2) frames.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            frames: Vec::new(),
            spare: Vec::new(),
            stride: 1,
            capacity: capacity.max(2),
        }
    }

    /// Takes a frame into account (kept if its step is on the stride).
    pub fn record(&mut self, frame: &Frame) {
        if !frame.step.is_multiple_of(self.stride) {
            return;
        }
        // A step at or before the last kept one (measured joints do not rewind time, but a
        // reset does; the caller clears then) would break the ordering: ignore it.
        if self.frames.last().is_some_and(|f| f.step >= frame.step) {
            return;
        }
        let kept = match self.spare.pop() {
            Some(mut f) => {
                f.refill(frame);
                f
            }
            None => frame.clone(),
        };
        self.frames.push(kept);
        if self.frames.len() > self.capacity {
            self.thin();
        }
    }

    /// Doubles the stride, keeping the frames on it.
    fn thin(&mut self) {
        let stride = self.stride * 2;
        let mut kept = Vec::with_capacity(self.capacity);
        for f in self.frames.drain(..) {
            if f.step.is_multiple_of(stride) {
                kept.push(f);
            } else {
                self.spare.push(f);
            }
        }
        self.frames = kept;
        self.stride = stride;
    }

    /// Forgets every frame (a reset); the stride starts over at 1.
    pub fn clear(&mut self) {
        self.spare.append(&mut self.frames);
        self.spare.truncate(self.capacity / 2 + 1);
        self.stride = 1;
    }

    /// The spacing of the kept frames, in steps.
    pub fn stride(&self) -> u64 {
        self.stride
    }

    /// The most frames kept.
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// The kept frames, in step order.
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }

    /// Copies of the kept frames, then `current` (the simulation's newest frame) if it is later
    /// than the last kept one.
    pub fn frames_with(&self, current: Option<&Frame>) -> Vec<Frame> {
        let mut out = Vec::with_capacity(self.frames.len() + 1);
        out.extend(self.frames.iter().cloned());
        if let Some(c) = current
            && self.frames.last().is_none_or(|f| f.step < c.step)
        {
            out.push(c.clone());
        }
        out
    }
}

/// The answer of `GET /sessions/{id}/history`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, ToSchema)]
pub struct SessionHistory {
    /// Spacing of the kept frames, in steps (a power of two; 1 until the history fills).
    pub stride: u64,
    /// Most frames kept before thinning.
    pub capacity: u32,
    /// Steps the session has taken (its current frame is step `steps − 1`).
    pub steps: u64,
    /// The kept frames in step order, each as the stream sends it, ending with the current
    /// frame; empty before the first tick (and after a reset).
    pub frames: Vec<Frame>,
}

impl SessionHistory {
    /// The answer as JSON text: the same bytes as `serde_json::to_string(self)`, with the frames
    /// written by [`Frame::write_json`] (a full history is ~1000 frames, ~4 MB).
    pub fn to_json(&self) -> String {
        let mut out = Text::default();
        let mut digits = Digits::default();
        out.raw(
            format!(
                "{{\"stride\":{},\"capacity\":{},\"steps\":{},\"frames\":[",
                self.stride, self.capacity, self.steps
            )
            .as_bytes(),
        );
        for (i, f) in self.frames.iter().enumerate() {
            if i > 0 {
                out.raw(b",");
            }
            f.write_json(&mut out, &mut digits, JsonFields::All);
        }
        out.raw(b"]}");
        // The writer emits only ASCII punctuation, number text and whole `&str`s.
        String::from_utf8_lossy(out.as_bytes()).into_owned()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn frame(step: u64) -> Frame {
        Frame {
            step,
            t: step as f64 * 0.01,
            ..Frame::default()
        }
    }

    #[test]
    fn keeps_every_frame_until_full() {
        let mut h = History::with_capacity(8);
        for s in 0..8 {
            h.record(&frame(s));
        }
        assert_eq!(h.stride(), 1);
        assert_eq!(h.frames().len(), 8);
    }

    #[test]
    fn thinning_keeps_even_spacing_over_the_whole_run() {
        let mut h = History::with_capacity(8);
        for s in 0..1000 {
            h.record(&frame(s));
            assert!(h.frames().len() <= 8);
        }
        let steps: Vec<u64> = h.frames().iter().map(|f| f.step).collect();
        // 1000 ticks in at most 8 frames: stride 128, from step 0 on.
        assert_eq!(h.stride(), 128);
        assert_eq!(steps, vec![0, 128, 256, 384, 512, 640, 768, 896]);
        // The current frame closes the replay.
        let all = h.frames_with(Some(&frame(999)));
        assert_eq!(all.last().map(|f| f.step), Some(999));
        let again = h.frames_with(Some(&frame(896)));
        assert_eq!(again.len(), 8, "the current frame is not repeated");
    }

    #[test]
    fn clear_starts_over() {
        let mut h = History::with_capacity(4);
        for s in 0..100 {
            h.record(&frame(s));
        }
        h.clear();
        assert!(h.frames().is_empty());
        assert_eq!(h.stride(), 1);
        h.record(&frame(0));
        assert_eq!(h.frames().len(), 1);
    }

    #[test]
    fn json_is_serde_json_s() {
        let h = SessionHistory {
            stride: 2,
            capacity: 8,
            steps: 5,
            frames: vec![frame(0), frame(2), frame(4)],
        };
        assert_eq!(h.to_json(), serde_json::to_string(&h).unwrap());
    }

    #[test]
    fn out_of_order_steps_are_ignored() {
        let mut h = History::with_capacity(4);
        h.record(&frame(3));
        h.record(&frame(2));
        h.record(&frame(3));
        assert_eq!(h.frames().len(), 1);
    }
}
