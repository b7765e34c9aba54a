//! Numbers and names as trace text — the one place that decides how they read in `trace.csv`,
//! `trace.jsonl` and the WebSocket Frames.
//!
//! Numbers are written in their shortest round-trip form by `zmij`, the formatter serde_json
//! uses, so every byte equals what `serde_json` would write; non-finite numbers read `null` as
//! there. A row repeats many of its numbers (the link points are key points, the end-effector
//! position is the last anchor, constant key points recur every tick), so [`Digits`]
//! remembers the text of the numbers it wrote last and copies it when one comes again: a lookup
//! costs a few nanoseconds, a formatting about fifteen.

/// Slots of the memory: a power of two comfortably above the ~150 numbers of a Frame.
const SLOTS: usize = 512;

/// The longest shortest round-trip text of an f64 (`-2.2250738585072014e-308`).
const MAX_LEN: usize = 24;

#[derive(Clone, Copy)]
struct Slot {
    /// The number's bits; a NaN pattern (never stored) marks an empty slot.
    bits: u64,
    len: u8,
    text: [u8; MAX_LEN],
}

const EMPTY: Slot = Slot {
    bits: u64::MAX,
    len: 0,
    text: [0; MAX_LEN],
};

/// A growing line of text that copies short pieces inline: a Frame is ~300 pieces of 1–24
/// bytes, and `Vec::extend_from_slice` pays a `memcpy` call for each (measured: 40 % of the
/// writing). The bytes past [`len`](Self::len) are zeros kept as room, so every copy is a
/// fixed-size, bounds-checked slice copy.
#[derive(Debug, Clone, Default)]
pub struct Text {
    bytes: Vec<u8>,
    len: usize,
}

impl Text {
    /// Empties the line (keeping its room).
    #[inline]
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// The text so far.
    #[inline]
    pub fn as_bytes(&self) -> &[u8] {
        &self.bytes[..self.len]
    }

    #[inline]
    fn room(&mut self, n: usize) {
        if self.len + n > self.bytes.len() {
            self.grow(n);
        }
    }

    #[cold]
    fn grow(&mut self, n: usize) {
        let want = (self.len + n).max(2 * self.bytes.len()).max(4096);
        self.bytes.resize(want, 0);
    }

    /// Appends bytes (a constant piece compiles to inline moves).
    #[inline(always)]
    pub fn raw(&mut self, piece: &[u8]) {
        self.room(piece.len());
        self.bytes[self.len..self.len + piece.len()].copy_from_slice(piece);
        self.len += piece.len();
    }

    /// Appends one byte.
    #[inline(always)]
    pub fn byte(&mut self, b: u8) {
        self.room(1);
        self.bytes[self.len] = b;
        self.len += 1;
    }

    /// Appends up to [`MAX_LEN`] bytes by [`copy_short`].
    #[inline(always)]
    fn short(&mut self, piece: &[u8]) {
        self.room(MAX_LEN);
        let room: &mut [u8; MAX_LEN] = (&mut self.bytes[self.len..self.len + MAX_LEN])
            .try_into()
            .expect("room was made");
        self.len += copy_short(room, piece);
    }

    /// Appends the first `len` bytes of `text`, copying all of it (one fixed-size move).
    #[inline(always)]
    fn fixed(&mut self, text: &[u8; MAX_LEN], len: usize) {
        self.room(MAX_LEN);
        self.bytes[self.len..self.len + MAX_LEN].copy_from_slice(text);
        self.len += len;
    }
}

/// Writes f64s as shortest round-trip text, remembering recent ones (direct-mapped by their bits).
pub struct Digits {
    zmij: zmij::Buffer,
    slots: Box<[Slot; SLOTS]>,
}

impl Default for Digits {
    fn default() -> Self {
        Self {
            zmij: zmij::Buffer::new(),
            slots: Box::new([EMPTY; SLOTS]),
        }
    }
}

impl std::fmt::Debug for Digits {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Digits").finish_non_exhaustive()
    }
}

impl Digits {
    /// Appends `x` (`null` when it is not finite).
    #[inline]
    pub fn push(&mut self, out: &mut Text, x: f64) {
        if !x.is_finite() {
            out.raw(b"null");
            return;
        }
        let bits = x.to_bits();
        let slot = &mut self.slots[(bits.wrapping_mul(0x9E37_79B9_7F4A_7C15) >> 55) as usize];
        if slot.bits == bits {
            out.fixed(&slot.text, slot.len as usize);
        } else {
            // Copy from zmij's text to both places: reading the slot just written would stall
            // on store forwarding.
            let text = self.zmij.format_finite(x).as_bytes();
            slot.bits = bits;
            slot.len = copy_short(&mut slot.text, text) as u8;
            out.short(text);
        }
    }
}

/// Copies up to [`MAX_LEN`] bytes with two overlapping fixed-size moves (a variable-length
/// `copy_from_slice` is a `memcpy` call); returns the length copied.
#[inline(always)]
fn copy_short(dst: &mut [u8; MAX_LEN], src: &[u8]) -> usize {
    let src = &src[..src.len().min(MAX_LEN)];
    let n = src.len();
    if n >= 16 {
        dst[..16].copy_from_slice(&src[..16]);
        dst[n - 16..n].copy_from_slice(&src[n - 16..]);
    } else if n >= 8 {
        dst[..8].copy_from_slice(&src[..8]);
        dst[n - 8..n].copy_from_slice(&src[n - 8..]);
    } else if n >= 4 {
        dst[..4].copy_from_slice(&src[..4]);
        dst[n - 4..n].copy_from_slice(&src[n - 4..]);
    } else {
        for (d, s) in dst.iter_mut().zip(src) {
            *d = *s;
        }
    }
    n
}

/// Appends `s` as a JSON string, escaped exactly as serde_json escapes it.
pub fn push_json_str(out: &mut Text, s: &str) {
    if s.bytes().all(|b| b >= 0x20 && b != b'"' && b != b'\\') {
        out.byte(b'"');
        if s.len() <= MAX_LEN {
            // Ids and labels are short: copied inline (`raw` of a variable length is a `memcpy`).
            out.short(s.as_bytes());
        } else {
            out.raw(s.as_bytes());
        }
        out.byte(b'"');
    } else {
        // Rare (ids are `[A-Za-z0-9_.-]`): serde_json's own escaping; writing to a Vec cannot fail.
        let mut escaped = Vec::new();
        let _ = serde_json::to_writer(&mut escaped, s);
        out.raw(&escaped);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn text(d: &mut Digits, x: f64) -> String {
        let mut out = Text::default();
        d.push(&mut out, x);
        String::from_utf8(out.as_bytes().to_vec()).unwrap()
    }

    #[test]
    fn numbers_read_as_serde_json_writes_them_remembered_or_not() {
        let mut d = Digits::default();
        let xs = [
            0.0,
            -0.0,
            1.0,
            0.1,
            -2.2250738585072014e-308,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            1.151917306316258,
            8.726646257865521e-6,
            1e16,
            123456789012345680.0,
        ];
        for _ in 0..2 {
            for &x in &xs {
                assert_eq!(text(&mut d, x), serde_json::to_string(&x).unwrap(), "{x:e}");
            }
        }
        // Many numbers through few slots: evictions never return stale text.
        for i in 0..5000 {
            let x = (i as f64 * 0.37).sin() * 10f64.powi(i % 40 - 20);
            assert_eq!(text(&mut d, x), serde_json::to_string(&x).unwrap());
        }
        for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(text(&mut d, x), "null");
        }
    }

    #[test]
    fn strings_are_escaped_as_serde_json_escapes_them() {
        for s in [
            "hybrid",
            "S-E1@0.250",
            "a\"b",
            "back\\slash",
            "tab\there",
            "\u{1}",
            "é✓",
            "",
        ] {
            let mut out = Text::default();
            push_json_str(&mut out, s);
            let json = String::from_utf8(out.as_bytes().to_vec()).unwrap();
            assert_eq!(json, serde_json::to_string(s).unwrap());
        }
    }
}
