//! Arms of any joint count from 6 to 12: the planning core is generic over the count N (a const
//! parameter: fixed-size matrices, no allocation in a tick); a scenario gives it at run time.
//! [`with_joints!`] is the one place that turns the run-time count into the compile-time one.

use super::scenario::{MAX_JOINTS, MIN_JOINTS, ValidationError};

/// `with_joints!(n, N => body)`: `body` with the const `N` = `n`, for n in 6..=12; an error
/// naming `dh` for any other n (validation has refused it before).
macro_rules! with_joints {
    ($n:expr, $N:ident => $body:expr) => {
        match $n {
            6 => {
                const $N: usize = 6;
                $body
            }
            7 => {
                const $N: usize = 7;
                $body
            }
            8 => {
                const $N: usize = 8;
                $body
            }
            9 => {
                const $N: usize = 9;
                $body
            }
            10 => {
                const $N: usize = 10;
                $body
            }
            11 => {
                const $N: usize = 11;
                $body
            }
            12 => {
                const $N: usize = 12;
                $body
            }
            n => Err($crate::sim::joints::unsupported(n).into()),
        }
    };
}
pub(crate) use with_joints;

/// The error for a joint count outside 6..=12.
pub fn unsupported(n: usize) -> ValidationError {
    ValidationError::new(
        "arm.dh",
        format!("needs {MIN_JOINTS} to {MAX_JOINTS} rows (one per joint), got {n}"),
    )
}

/// The joints' names in traces and ROS messages: `q1`…`qn`.
pub fn joint_names(n: usize) -> Vec<String> {
    (1..=n).map(|i| format!("q{i}")).collect()
}

/// The names `{prefix}1`…`{prefix}n`, serialised as a JSON array without building the strings.
#[derive(Debug, Clone, Copy)]
pub struct JointNames<'a> {
    /// `q` (traces, ROS) or `joint` (the Foxglove bridge).
    pub prefix: &'a str,
    /// The number of joints.
    pub count: usize,
}

impl serde::Serialize for JointNames<'_> {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeSeq;
        struct Name<'a>(&'a str, usize);
        impl serde::Serialize for Name<'_> {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.collect_str(&format_args!("{}{}", self.0, self.1))
            }
        }
        let mut seq = serializer.serialize_seq(Some(self.count))?;
        for i in 1..=self.count {
            seq.serialize_element(&Name(self.prefix, i))?;
        }
        seq.end()
    }
}
