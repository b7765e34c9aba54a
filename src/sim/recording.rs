//! MCAP recordings of a run: Frames (plus the scenario's arm and obstacles, for the scene) in,
//! MCAP bytes out — what `nullspace simulate --mcap FILE` writes and
//! `GET /sessions/{id}/recording.mcap` answers. docs/recordings.md is the user's page.
//!
//! ```text
//! topic          schema (encoding)                            message encoding
//! /joint_states  sensor_msgs/msg/JointState (ros2msg)         cdr    names q1…qn, Θ, Θ̇, no effort
//! /tf            foxglove.FrameTransforms (jsonschema)        json   world → base, link/*, ee, target, obstacle/*
//! /scene         foxglove.SceneUpdate (jsonschema)            json   arm capsules, key points by d̂, obstacles
//! /d_hat         nullspace.DHat (jsonschema)                  json
//! /clearance     nullspace.Clearance (jsonschema)             json
//! /gain          nullspace.Gain (jsonschema)                  json
//! /safety        nullspace.Safety (jsonschema)                json
//! ```
//!
//! One message per Frame on every channel, log and publish time = the Frame's t (ns from the
//! run's start; the same stamp inside each message). The file is chunked (1 MiB) and indexed
//! (summary, statistics), chunks LZ4-compressed: the JSON shrinks ~7× (zstd would give ~11×, but
//! its C library takes minutes to build here, lz4's seconds). The profile is empty, since the
//! JSON channels are not ROS 2's. The writer knows the Frame and the
//! scenario types only; the planning core knows nothing of it.
//!
//! - [`cdr`]: the JointState's CDR bytes and its `ros2msg` definition.
//! - [`foxglove`]: the Foxglove message types (a subset of the published schemas).
//! - [`scene`]: transforms and scene of one Frame.
//! - [`channels`]: the JSON channels of d̂, clearance, gain and safety.

pub mod cdr;
pub mod channels;
pub mod foxglove;
pub mod scene;

use std::collections::BTreeMap;
use std::io::{Cursor, Seek, Write};

use schemars::JsonSchema;
use serde::Serialize;

use super::frame::Frame;
use super::joints::joint_names;
pub use scene::SceneDescription;

/// Errors of a recording.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    /// The output could not be written (the MCAP writer's I/O error, unwrapped so that its
    /// cause — a full disk, a closed pipe — reaches the user).
    #[error("{0}")]
    Io(std::io::Error),
    /// The MCAP writer refused something.
    #[error("mcap: {0}")]
    Mcap(mcap::McapError),
    /// A message could not be serialised.
    #[error("json: {0}")]
    Json(#[from] serde_json::Error),
}

impl From<mcap::McapError> for RecordingError {
    fn from(e: mcap::McapError) -> Self {
        match e {
            mcap::McapError::Io(e) => RecordingError::Io(e),
            e => RecordingError::Mcap(e),
        }
    }
}

/// The recording's topics, in the order their channels are added.
pub const TOPICS: [&str; 7] = [
    "/joint_states",
    "/tf",
    "/scene",
    "/d_hat",
    "/clearance",
    "/gain",
    "/safety",
];

/// The `frame_id` of `/joint_states` headers.
pub const JOINT_STATE_FRAME: &str = "base";

/// Channel ids of the seven topics.
#[derive(Debug, Clone, Copy)]
struct Channels {
    joint_states: u16,
    tf: u16,
    scene: u16,
    d_hat: u16,
    clearance: u16,
    gain: u16,
    safety: u16,
}

/// Writes Frames into an MCAP stream as they come (a 32,000-tick run never sits in memory).
pub struct McapRecorder<W: Write + Seek> {
    writer: mcap::Writer<W>,
    channels: Channels,
    scene: SceneDescription,
    sequence: u32,
    /// Obstacle ids of the last scene (to delete those that go).
    obstacles: Vec<String>,
    /// `q1`…`qn`, for the arm of the Frames written.
    joint_names: Vec<String>,
    json: Vec<u8>,
}

impl<W: Write + Seek> std::fmt::Debug for McapRecorder<W> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("McapRecorder")
            .field("sequence", &self.sequence)
            .finish_non_exhaustive()
    }
}

/// The JSON Schema of a channel's message type (draft 2020-12), as bytes.
fn schema_of<T: JsonSchema>() -> Result<Vec<u8>, serde_json::Error> {
    serde_json::to_vec(&schemars::schema_for!(T))
}

/// A JSON channel: its topic, its schema's name and the schema (JSON Schema text).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct JsonChannel {
    /// The topic.
    pub topic: &'static str,
    /// The schema's name.
    pub schema_name: &'static str,
    /// The JSON Schema (draft 2020-12), serialised.
    pub schema: Vec<u8>,
}

/// The JSON channels in the order they are added, each with its schema.
pub fn json_channels() -> Result<Vec<JsonChannel>, serde_json::Error> {
    fn channel<T: JsonSchema>(
        topic: &'static str,
        schema_name: &'static str,
    ) -> Result<JsonChannel, serde_json::Error> {
        Ok(JsonChannel {
            topic,
            schema_name,
            schema: schema_of::<T>()?,
        })
    }
    Ok(vec![
        channel::<foxglove::FrameTransforms>("/tf", "foxglove.FrameTransforms")?,
        channel::<foxglove::SceneUpdate>("/scene", "foxglove.SceneUpdate")?,
        channel::<channels::DHat>("/d_hat", "nullspace.DHat")?,
        channel::<channels::Clearance>("/clearance", "nullspace.Clearance")?,
        channel::<channels::Gain>("/gain", "nullspace.Gain")?,
        channel::<channels::Safety>("/safety", "nullspace.Safety")?,
    ])
}

/// A Frame's time in nanoseconds (t < 0 or not finite reads as 0; t ≥ 0 in every Frame).
pub fn frame_ns(t: f64) -> u64 {
    if t.is_finite() && t > 0.0 {
        // Saturating float-to-int cast: t beyond 584 years is u64::MAX.
        (t * 1e9).round() as u64
    } else {
        0
    }
}

impl<W: Write + Seek> McapRecorder<W> {
    /// A recording into `out`, its schemas and channels written at once.
    pub fn new(out: W, scene: SceneDescription) -> Result<Self, RecordingError> {
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Lz4))
            .profile("")
            .library(concat!("nullspace ", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(out)?;
        let none = BTreeMap::new();
        let js = writer.add_schema(
            cdr::JOINT_STATE_NAME,
            "ros2msg",
            cdr::JOINT_STATE_SCHEMA.as_bytes(),
        )?;
        let joint_states = writer.add_channel(js, TOPICS[0], "cdr", &none)?;
        let mut json = Vec::new();
        for c in json_channels()? {
            let id = writer.add_schema(c.schema_name, "jsonschema", &c.schema)?;
            json.push(writer.add_channel(id, c.topic, "json", &none)?);
        }
        let channels = Channels {
            joint_states,
            tf: json[0],
            scene: json[1],
            d_hat: json[2],
            clearance: json[3],
            gain: json[4],
            safety: json[5],
        };
        Ok(Self {
            writer,
            channels,
            scene,
            sequence: 0,
            obstacles: Vec::new(),
            joint_names: Vec::new(),
            json: Vec::new(),
        })
    }

    fn put(&mut self, channel_id: u16, ns: u64, data: &[u8]) -> Result<(), RecordingError> {
        let header = mcap::records::MessageHeader {
            channel_id,
            sequence: self.sequence,
            log_time: ns,
            publish_time: ns,
        };
        self.writer.write_to_known_channel(&header, data)?;
        Ok(())
    }

    fn put_json<T: Serialize>(
        &mut self,
        channel_id: u16,
        ns: u64,
        message: &T,
    ) -> Result<(), RecordingError> {
        let mut buf = std::mem::take(&mut self.json);
        buf.clear();
        serde_json::to_writer(&mut buf, message)?;
        let result = self.put(channel_id, ns, &buf);
        self.json = buf;
        result
    }

    /// Writes one message of `f` on every channel.
    pub fn write(&mut self, f: &Frame) -> Result<(), RecordingError> {
        let ns = frame_ns(f.t);
        let ts = foxglove::Timestamp::from_ns(ns);
        let c = self.channels;
        if self.joint_names.len() != f.q.len() {
            self.joint_names = joint_names(f.q.len());
        }
        let names = &self.joint_names;
        let joints = cdr::joint_state(ns, JOINT_STATE_FRAME, names, &f.q, &f.qdot, &[]);
        self.put(c.joint_states, ns, &joints)?;
        let tf = self.scene.transforms(f, ts);
        self.put_json(c.tf, ns, &tf)?;
        let scene = self.scene.scene(f, ts, &self.obstacles);
        self.put_json(c.scene, ns, &scene)?;
        self.obstacles.clear();
        self.obstacles
            .extend(f.obstacles.iter().map(|(id, _)| id.as_str().to_string()));
        let lambda = self.scene.lambda();
        self.put_json(c.d_hat, ns, &channels::DHat::of(f, ts, lambda))?;
        self.put_json(c.clearance, ns, &channels::Clearance::of(f, ts))?;
        self.put_json(c.gain, ns, &channels::Gain::of(f, ts))?;
        self.put_json(c.safety, ns, &channels::Safety::of(f, ts))?;
        self.sequence = self.sequence.wrapping_add(1);
        Ok(())
    }

    /// Writes the summary and footer; answers the stream.
    pub fn finish(mut self) -> Result<W, RecordingError> {
        self.writer.finish()?;
        Ok(self.writer.into_inner())
    }
}

/// A whole recording of `frames` in memory (a session's history: at most ~1,000 Frames).
pub fn recording_bytes(
    scene: SceneDescription,
    frames: &[Frame],
) -> Result<Vec<u8>, RecordingError> {
    let mut rec = McapRecorder::new(Cursor::new(Vec::new()), scene)?;
    for f in frames {
        rec.write(f)?;
    }
    Ok(rec.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{Simulation, parse_scenario};

    fn recorded(example: &str, duration: f64) -> (Vec<Frame>, Vec<u8>) {
        let path = format!("{}/api/examples/{example}.json", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(path).unwrap();
        let mut scenario = parse_scenario(&text).unwrap();
        scenario.duration = duration;
        let mut sim = Simulation::new(&scenario).unwrap();
        let names = |l: &[crate::sim::Label]| l.iter().map(|x| x.as_str().to_string()).collect();
        let scene = SceneDescription::new(
            &scenario,
            names(sim.key_point_names()),
            names(sim.link_names()),
        );
        let mut frames = Vec::new();
        while !sim.done() {
            frames.push(sim.step().clone());
        }
        let bytes = recording_bytes(scene, &frames).unwrap();
        (frames, bytes)
    }

    #[test]
    fn every_channel_has_one_message_per_frame_at_its_time() {
        let (frames, bytes) = recorded("paper-5-2", 0.2);
        assert_eq!(frames.len(), 20);
        let mut per_topic: BTreeMap<String, Vec<u64>> = BTreeMap::new();
        for m in mcap::MessageStream::new(&bytes).unwrap() {
            let m = m.unwrap();
            per_topic
                .entry(m.channel.topic.clone())
                .or_default()
                .push(m.log_time);
            let schema = m.channel.schema.as_ref().unwrap();
            if m.channel.message_encoding == "json" {
                assert_eq!(schema.encoding, "jsonschema");
                let _: serde_json::Value = serde_json::from_slice(&m.data).unwrap();
            } else {
                assert_eq!(m.channel.message_encoding, "cdr");
                assert_eq!(schema.name, "sensor_msgs/msg/JointState");
            }
        }
        let want: Vec<u64> = frames.iter().map(|f| frame_ns(f.t)).collect();
        assert_eq!(per_topic.len(), TOPICS.len());
        for topic in TOPICS {
            assert_eq!(per_topic[topic], want, "{topic}");
        }
    }

    /// The last message of `topic`, parsed.
    fn last_json(bytes: &[u8], topic: &str) -> serde_json::Value {
        let mut last = None;
        for m in mcap::MessageStream::new(bytes).unwrap() {
            let m = m.unwrap();
            if m.channel.topic == topic {
                last = Some(serde_json::from_slice(&m.data).unwrap());
            }
        }
        last.unwrap()
    }

    #[test]
    fn a_free_floating_base_is_the_base_transform() {
        let (frames, bytes) = recorded("free-floating-5-2", 0.05);
        let base = frames.last().unwrap().base.unwrap().pose;
        let tf = last_json(&bytes, "/tf");
        let t = &tf["transforms"][0];
        assert_eq!(t["child_frame_id"], "base");
        for (axis, want) in ["x", "y", "z"].iter().zip(base.position) {
            let got = t["translation"][axis].as_f64().unwrap();
            assert!((got - want).abs() <= 5e-7, "{axis}: {got} vs {want}");
        }
        // It has moved off the inertial origin (a fixed base's transform is the identity).
        assert!(base.position.iter().any(|x| x.abs() > 1e-3), "{base:?}");
    }

    #[test]
    fn the_scene_draws_both_obstacles_and_the_tf_tree_names_every_frame() {
        let (frames, bytes) = recorded("paper-5-2", 0.05);
        let last = frames.last().unwrap();
        let (scene, tf) = (last_json(&bytes, "/scene"), last_json(&bytes, "/tf"));
        let entities = scene["entities"].as_array().unwrap();
        let ids: Vec<&str> = entities.iter().map(|e| e["id"].as_str().unwrap()).collect();
        assert_eq!(
            ids,
            ["arm", "key_points", "obstacle/sphere", "obstacle/hybrid"]
        );
        // The hybrid: a cylinder and a truncated cone, narrowing toward +z.
        let hybrid = &entities[3]["cylinders"];
        assert_eq!(hybrid.as_array().unwrap().len(), 2);
        assert!(
            hybrid[1]["top_scale"].as_f64().unwrap() < hybrid[1]["bottom_scale"].as_f64().unwrap()
        );
        assert_eq!(
            entities[1]["spheres"].as_array().unwrap().len(),
            last.key_points.len()
        );
        assert_eq!(entities[0]["cylinders"].as_array().unwrap().len(), 5);
        let children: Vec<&str> = tf["transforms"]
            .as_array()
            .unwrap()
            .iter()
            .map(|t| t["child_frame_id"].as_str().unwrap())
            .collect();
        assert_eq!(
            children,
            [
                "base",
                "link/O-S",
                "link/S-E1",
                "link/E1-E2",
                "link/E2-W",
                "link/W-T",
                "ee",
                "target",
                "obstacle/sphere",
                "obstacle/hybrid"
            ]
        );
        let ee = &tf["transforms"][6]["translation"];
        assert!((ee["x"].as_f64().unwrap() - last.ee.position[0]).abs() < 1e-6);
    }
}
