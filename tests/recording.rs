//! MCAP recordings through the real interfaces: `nullspace simulate --mcap FILE` (the binary) and
//! `GET /api/v1/sessions/{id}/recording.mcap` (a server on 127.0.0.1:0), read back with the
//! `mcap` crate's reader and a CDR reader of this file's own.

mod common;

use std::collections::BTreeMap;
use std::process::Command;

use common::{TestServer, scenario};
use serde_json::{Value, json};

const TOPICS: [&str; 7] = [
    "/joint_states",
    "/tf",
    "/scene",
    "/d_hat",
    "/clearance",
    "/gain",
    "/safety",
];

fn temp(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("nullspace-recording-{}-{name}", std::process::id()))
}

/// A JointState decoded by hand from its CDR bytes: (sec, nanosec, frame_id, names, position,
/// velocity, effort). Independent of the writer: offsets after the 4-byte header, each value
/// aligned to its size.
type JointState = (i32, u32, String, Vec<String>, Vec<f64>, Vec<f64>, Vec<f64>);

fn decode_joint_state(b: &[u8]) -> JointState {
    assert_eq!(&b[..4], &[0, 1, 0, 0], "CDR little-endian encapsulation");
    let body = &b[4..];
    let mut at = 0usize;
    let align = |at: &mut usize, n: usize| *at = at.div_ceil(n) * n;
    let u32_ = |at: &mut usize| {
        align(at, 4);
        let x = u32::from_le_bytes(body[*at..*at + 4].try_into().unwrap());
        *at += 4;
        x
    };
    let sec = u32_(&mut at) as i32;
    let nsec = u32_(&mut at);
    let string = |at: &mut usize| {
        let n = u32_(at) as usize;
        let s = std::str::from_utf8(&body[*at..*at + n - 1])
            .unwrap()
            .to_string();
        assert_eq!(body[*at + n - 1], 0, "NUL-terminated");
        *at += n;
        s
    };
    let frame_id = string(&mut at);
    let count = u32_(&mut at) as usize;
    let names = (0..count).map(|_| string(&mut at)).collect();
    let doubles = |at: &mut usize| {
        let n = u32_(at) as usize;
        (0..n)
            .map(|_| {
                *at = at.div_ceil(8) * 8;
                let x = f64::from_le_bytes(body[*at..*at + 8].try_into().unwrap());
                *at += 8;
                x
            })
            .collect::<Vec<f64>>()
    };
    let position = doubles(&mut at);
    let velocity = doubles(&mut at);
    let effort = doubles(&mut at);
    assert_eq!(at, body.len(), "no trailing bytes");
    (sec, nsec, frame_id, names, position, velocity, effort)
}

/// Messages per topic: (log time, data); and each topic's schema name and encodings.
struct Read {
    messages: BTreeMap<String, Vec<(u64, Vec<u8>)>>,
    schemas: BTreeMap<String, (String, String, String)>,
}

fn read(bytes: &[u8]) -> Read {
    let mut messages: BTreeMap<String, Vec<(u64, Vec<u8>)>> = BTreeMap::new();
    let mut schemas = BTreeMap::new();
    let summary = mcap::Summary::read(bytes).unwrap().expect("a summary");
    for ch in summary.channels.values() {
        let s = ch.schema.as_ref().expect("every channel has a schema");
        schemas.insert(
            ch.topic.clone(),
            (
                s.name.clone(),
                s.encoding.clone(),
                ch.message_encoding.clone(),
            ),
        );
        messages.entry(ch.topic.clone()).or_default();
    }
    for m in mcap::MessageStream::new(bytes).unwrap() {
        let m = m.unwrap();
        messages
            .entry(m.channel.topic.clone())
            .or_default()
            .push((m.log_time, m.data.into_owned()));
    }
    Read { messages, schemas }
}

fn ns(t: f64) -> u64 {
    (t * 1e9).round() as u64
}

/// Every channel has one message per frame, at the frame's time; the joint states are the
/// frames' q and q̇ to the bit; the JSON channels carry the frames' values.
fn check_against_frames(r: &Read, frames: &[Value]) {
    assert_eq!(r.messages.keys().collect::<Vec<_>>().len(), TOPICS.len());
    for t in TOPICS {
        let times: Vec<u64> = r.messages[t].iter().map(|m| m.0).collect();
        let want: Vec<u64> = frames
            .iter()
            .map(|f| ns(f["t"].as_f64().unwrap()))
            .collect();
        assert_eq!(times, want, "{t}");
    }
    assert_eq!(
        r.schemas["/joint_states"],
        (
            "sensor_msgs/msg/JointState".into(),
            "ros2msg".into(),
            "cdr".into()
        )
    );
    assert_eq!(r.schemas["/scene"].0, "foxglove.SceneUpdate");
    assert_eq!(r.schemas["/tf"].0, "foxglove.FrameTransforms");
    for (f, (time, data)) in frames.iter().zip(&r.messages["/joint_states"]) {
        let (sec, nsec, frame_id, names, q, qdot, effort) = decode_joint_state(data);
        assert_eq!(sec as u64 * 1_000_000_000 + nsec as u64, *time);
        assert_eq!(frame_id, "base");
        assert_eq!(names, ["q1", "q2", "q3", "q4", "q5", "q6", "q7"]);
        let want = |k: &str| -> Vec<f64> {
            f[k].as_array()
                .unwrap()
                .iter()
                .map(|x| x.as_f64().unwrap())
                .collect()
        };
        assert_eq!(q, want("q"), "t = {}", f["t"]);
        assert_eq!(qdot, want("qdot"));
        assert!(effort.is_empty());
    }
    for (f, (_, data)) in frames.iter().zip(&r.messages["/d_hat"]) {
        let m: Value = serde_json::from_slice(data).unwrap();
        assert_eq!(m["d_hat"], f["d_hat"]);
        assert_eq!(m["step"], f["step"]);
    }
    for (f, (_, data)) in frames.iter().zip(&r.messages["/safety"]) {
        let m: Value = serde_json::from_slice(data).unwrap();
        assert_eq!(m["state"], f["safety"]["state"]);
    }
}

#[test]
fn simulate_mcap_records_every_frame_of_the_trace() {
    let example = concat!(env!("CARGO_MANIFEST_DIR"), "/api/examples/paper-5-2.json");
    let mut v: Value = serde_json::from_str(&std::fs::read_to_string(example).unwrap()).unwrap();
    v["duration"] = 0.5.into();
    let file = temp("short.json");
    std::fs::write(&file, v.to_string()).unwrap();
    let out = temp("out");
    let mcap_path = temp("run.mcap");
    let status = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["simulate", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .arg("--mcap")
        .arg(&mcap_path)
        .arg("--quiet")
        .status()
        .unwrap();
    assert!(status.success());
    let frames: Vec<Value> = std::fs::read_to_string(out.join("trace.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(frames.len(), 50);
    let bytes = std::fs::read(&mcap_path).unwrap();
    check_against_frames(&read(&bytes), &frames);

    // A recording that cannot be created is an error naming it, before the run.
    let bad = temp("no-such-dir").join("run.mcap");
    let o = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["simulate", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .arg("--mcap")
        .arg(&bad)
        .arg("--quiet")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(stderr.contains("run.mcap"), "{stderr}");

    // A write that fails (a full disk) is an error with the file and the cause.
    let o = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args(["simulate", file.to_str().unwrap(), "--out"])
        .arg(&out)
        .args(["--mcap", "/dev/full", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(
        stderr.contains("/dev/full") && stderr.contains("No space left"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_file(&file);
    let _ = std::fs::remove_file(&mcap_path);
}

async fn download(srv: &TestServer, id: &str) -> (u16, String, Vec<u8>) {
    let r = srv
        .client
        .get(srv.url(&format!("/api/v1/sessions/{id}/recording.mcap")))
        .send()
        .await
        .unwrap();
    let status = r.status().as_u16();
    let ct = r
        .headers()
        .get("content-type")
        .map(|v| v.to_str().unwrap().to_string())
        .unwrap_or_default();
    (status, ct, r.bytes().await.unwrap().to_vec())
}

#[tokio::test]
async fn recording_mcap_holds_the_kept_frames_of_a_session() {
    let srv = TestServer::plain().await;
    let id = srv.create(scenario(), "lockstep").await;

    // Before the first tick: a valid recording, every channel, no message.
    let (st, ct, bytes) = download(&srv, &id).await;
    assert_eq!(st, 200);
    assert_eq!(ct, "application/octet-stream");
    let r = read(&bytes);
    assert_eq!(r.schemas.len(), TOPICS.len());
    assert!(r.messages.values().all(|m| m.is_empty()));

    // Short: every frame. Then past the capacity: the history's thinned frames, no more.
    for steps in [30, 2000] {
        let (st, _) = srv
            .post(
                &format!("/api/v1/sessions/{id}/step"),
                &json!({"steps": steps}),
            )
            .await;
        assert_eq!(st, 200);
        let (st, history) = srv.get(&format!("/api/v1/sessions/{id}/history")).await;
        assert_eq!(st, 200);
        let frames = history["frames"].as_array().unwrap().clone();
        let (st, _, bytes) = download(&srv, &id).await;
        assert_eq!(st, 200);
        let r = read(&bytes);
        check_against_frames(&r, &frames);
        if steps == 30 {
            assert_eq!(frames.len(), 30);
        } else {
            assert!(frames.len() <= 1025 && history["stride"].as_u64() > Some(1));
        }
        // The scene draws the session's obstacle.
        let (_, scene) = r.messages["/scene"].last().unwrap();
        let scene: Value = serde_json::from_slice(scene).unwrap();
        assert_eq!(scene["entities"][2]["id"], "obstacle/ball");
        assert_eq!(scene["entities"][2]["spheres"][0]["size"]["x"], 1.0);
    }

    // Unknown session: 404 with the JSON error body.
    let (st, body) = srv
        .get("/api/v1/sessions/00000000-0000-4000-8000-000000000000/recording.mcap")
        .await;
    assert_eq!(st, 404, "{body}");
    assert_eq!(body["error"]["code"], "not_found");
    srv.stop().await;
}
