//! `sensor_msgs/msg/JointState` in ROS 2's CDR (OMG XCDR1, little-endian), written by hand.
//!
//! ```text
//! bytes 0..4   encapsulation header 00 01 00 00   (CDR_LE, options 0)
//! body         every primitive aligned to its size (4 or 8), offsets counted from the
//!              first body byte, i.e. from byte 4 of the message
//!   header.stamp.sec        int32
//!   header.stamp.nanosec    uint32
//!   header.frame_id         string   = uint32 length incl. NUL, bytes, NUL
//!   name                    string[] = uint32 count, then each string (aligned to 4)
//!   position, velocity,     float64[] = uint32 count, then (if count > 0) pad to 8, doubles
//!   effort
//! ```
//!
//! An empty float64 sequence has no padding after its count: Fast-CDR (what ROS 2's rmw uses)
//! aligns only when it writes an element.

/// The message definition as the MCAP `ros2msg` schema encoding wants it: the type's fields,
/// then each dependency after a line of 80 `=` and `MSG: package/Type`.
pub const JOINT_STATE_SCHEMA: &str = "\
std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
================================================================================
MSG: std_msgs/Header
builtin_interfaces/Time stamp
string frame_id
================================================================================
MSG: builtin_interfaces/Time
int32 sec
uint32 nanosec
";

/// The schema's name.
pub const JOINT_STATE_NAME: &str = "sensor_msgs/msg/JointState";

/// A CDR little-endian message being written (the encapsulation header first).
#[derive(Debug, Clone)]
pub struct CdrWriter {
    buf: Vec<u8>,
}

/// Bytes of the encapsulation header; alignment counts from its end.
const HEADER: usize = 4;

impl Default for CdrWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl CdrWriter {
    /// An empty message: only the CDR_LE encapsulation header.
    pub fn new() -> Self {
        Self {
            buf: vec![0x00, 0x01, 0x00, 0x00],
        }
    }

    /// Pads with zeros to a multiple of `n` bytes from the start of the body.
    fn align(&mut self, n: usize) {
        let off = self.buf.len() - HEADER;
        let pad = (n - off % n) % n;
        self.buf.resize(self.buf.len() + pad, 0);
    }

    /// An `int32`.
    pub fn i32(&mut self, x: i32) {
        self.align(4);
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A `uint32`.
    pub fn u32(&mut self, x: u32) {
        self.align(4);
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A `float64`.
    pub fn f64(&mut self, x: f64) {
        self.align(8);
        self.buf.extend_from_slice(&x.to_le_bytes());
    }

    /// A `string`: its length with the terminating NUL, the bytes, the NUL.
    pub fn string(&mut self, s: &str) {
        self.u32(len32(s.len() + 1));
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }

    /// A `string[]`.
    pub fn strings<S: AsRef<str>>(&mut self, items: &[S]) {
        self.u32(len32(items.len()));
        for s in items {
            self.string(s.as_ref());
        }
    }

    /// A `float64[]` (no padding after the count when it is empty).
    pub fn f64s(&mut self, xs: &[f64]) {
        self.u32(len32(xs.len()));
        for x in xs {
            self.f64(*x);
        }
    }

    /// The message bytes.
    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }
}

/// A length as CDR's uint32 (names and joint lists are short; saturates rather than wraps).
fn len32(n: usize) -> u32 {
    u32::try_from(n).unwrap_or(u32::MAX)
}

/// A `builtin_interfaces/Time` from nanoseconds (sec saturates at `i32::MAX`, year 2038 of the
/// ROS epoch; session times are far below).
pub fn ros_time(ns: u64) -> (i32, u32) {
    let sec = i32::try_from(ns / 1_000_000_000).unwrap_or(i32::MAX);
    (sec, (ns % 1_000_000_000) as u32)
}

/// One JointState: the stamp, `frame_id`, joint names and positions, velocities, efforts.
pub fn joint_state(
    stamp_ns: u64,
    frame_id: &str,
    names: &[impl AsRef<str>],
    position: &[f64],
    velocity: &[f64],
    effort: &[f64],
) -> Vec<u8> {
    let mut w = CdrWriter::new();
    let (sec, nanosec) = ros_time(stamp_ns);
    w.i32(sec);
    w.u32(nanosec);
    w.string(frame_id);
    w.strings(names);
    w.f64s(position);
    w.f64s(velocity);
    w.f64s(effort);
    w.into_bytes()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The bytes worked out by hand from the layout in the module docs.
    #[test]
    fn joint_state_bytes_are_the_cdr_layout() {
        let b = joint_state(1_500_000_000, "ab", &["q1", "q22"], &[1.0], &[-2.0], &[]);
        let mut want: Vec<u8> = vec![0, 1, 0, 0];
        want.extend(1i32.to_le_bytes()); // body 0: sec
        want.extend(500_000_000u32.to_le_bytes()); // 4: nanosec
        want.extend(3u32.to_le_bytes()); // 8: frame_id length incl. NUL
        want.extend(b"ab\0"); // 12..15
        want.push(0); // 15: pad to 16
        want.extend(2u32.to_le_bytes()); // 16: name count
        want.extend(3u32.to_le_bytes()); // 20
        want.extend(b"q1\0"); // 24..27
        want.push(0); // 27: pad to 28
        want.extend(4u32.to_le_bytes()); // 28
        want.extend(b"q22\0"); // 32..36
        want.extend(1u32.to_le_bytes()); // 36: position count
        want.extend(1.0f64.to_le_bytes()); // 40..48: already on 8, no padding
        want.extend(1u32.to_le_bytes()); // 48: velocity count
        want.extend([0; 4]); // 52..56: pad to 8
        want.extend((-2.0f64).to_le_bytes()); // 56..64
        want.extend(0u32.to_le_bytes()); // 64: effort count, no padding after it
        assert_eq!(b, want);
    }

    #[test]
    fn alignment_counts_from_the_end_of_the_encapsulation_header() {
        let mut w = CdrWriter::new();
        w.u32(7);
        w.f64(1.0);
        let b = w.into_bytes();
        // 4 header + 4 u32 + 4 pad + 8: the double sits at body offset 8, not file offset 8.
        assert_eq!(b.len(), 20);
        assert_eq!(&b[12..20], &1.0f64.to_le_bytes());
    }

    #[test]
    fn time_splits_seconds_and_nanoseconds() {
        assert_eq!(ros_time(0), (0, 0));
        assert_eq!(ros_time(3_000_000_001), (3, 1));
        assert_eq!(ros_time(u64::MAX), (i32::MAX, 709_551_615));
    }
}
