//! A subset of the rosbridge v2 protocol at `GET /api/v1/rosbridge` (docs/rosbridge.md), so that
//! ROS tools (`roslibpy`, `roslibjs`) read sessions as ROS 2 topics and move obstacles by
//! publishing poses.
//!
//! ```text
//! client → server   advertise · unadvertise · publish · subscribe · unsubscribe · call_service
//!                   (/rosapi/topics, /rosapi/topic_type)
//! server → client   publish · service_response · status (level "error", for what was refused)
//! ```
//!
//! Topics, for session S (its UUID) and obstacle O:
//!
//! ```text
//! /nullspace/S/joint_states         sensor_msgs/msg/JointState   q1…qn: Θ, Θ̇
//! /nullspace/S/ee_pose              geometry_msgs/msg/PoseStamped
//! /nullspace/S/target_pose          geometry_msgs/msg/PoseStamped
//! /nullspace/S/d_min                std_msgs/msg/Float64         (none without obstacles)
//! /nullspace/S/safety               std_msgs/msg/String          ok · avoiding · decelerating · halted · collision
//! /nullspace/S/obstacles/O/pose     geometry_msgs/msg/PoseStamped  out, and in: a publish moves O
//! /nullspace/S/obstacles/O/d_hat    std_msgs/msg/Float64
//! /nullspace/S/obstacles/O/clearance std_msgs/msg/Float64        m, to the link capsules
//! ```
//!
//! A subscription follows its session's newest Frame (one per tick, at most one per
//! `throttle_rate` ms): a slow client gets the newest, never a queue. A published pose goes the
//! way of `PATCH /sessions/{S}/obstacles/{O}` (validated, logged, applied; the twist estimated
//! from the previous pose). The route sits behind the same Host, Origin and token checks as the
//! rest of `/api` (a token also as `?token=`, as on the stream).

use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::extract::State;
use axum::extract::ws::{Message, WebSocket, WebSocketUpgrade};
use axum::response::Response;
use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio::sync::mpsc;
use tokio::time::Instant;
use uuid::Uuid;

use super::AppState;
use super::command::Update;
use super::error::{ApiError, parse_json};
use super::metrics::METRICS;
use super::sessions::{SessionHandle, SubscriberGuard};
use super::types::ObstaclePatch;
use super::ws::{close_message, configured};
use crate::sim::Frame;
use crate::sim::joints::JointNames;
use crate::sim::scenario::{Orientation, PoseSpec};

/// Most subscriptions one connection holds.
const MAX_SUBSCRIPTIONS: usize = 4096;
/// Frames queued from the sessions to one connection (a full queue drops the newer frame of
/// that session: the next one replaces it).
const FRAME_QUEUE: usize = 64;

/// Upgrades to the rosbridge v2 protocol.
#[utoipa::path(
    get,
    path = "/rosbridge",
    operation_id = "rosbridge",
    tag = "stream",
    params(("token" = Option<String>, Query, description = "Bearer token, percent-encoded, for browsers (accepted on WebSocket upgrades only)")),
    responses(
        (status = 101, description = "Switching to the rosbridge v2 protocol (docs/rosbridge.md)"),
        (status = 400, description = "Not a WebSocket upgrade", body = super::error::ErrorBody),
        (status = 401, description = "Token missing or wrong", body = super::error::ErrorBody),
        (status = 403, description = "Origin not the server's own nor allow-listed (docs/security.md)", body = super::error::ErrorBody),
        (status = 421, description = "Host not a name this server answers to (docs/security.md)", body = super::error::ErrorBody),
    ),
    security((), ("bearer" = []))
)]
pub async fn rosbridge(
    State(state): State<AppState>,
    upgrade: Result<WebSocketUpgrade, axum::extract::ws::rejection::WebSocketUpgradeRejection>,
) -> Result<Response, ApiError> {
    let upgrade = upgrade.map_err(|e| ApiError::BadRequest(e.body_text()))?;
    Ok(configured(upgrade).on_upgrade(move |socket| async move {
        METRICS.ws_clients.fetch_add(1, Ordering::Relaxed);
        Connection::new(state).run(socket).await;
        METRICS.ws_clients.fetch_sub(1, Ordering::Relaxed);
    }))
}

/// What a topic carries.
#[derive(Debug, Clone, PartialEq, Eq)]
enum Kind {
    JointStates,
    EePose,
    TargetPose,
    DMin,
    Safety,
    ObstaclePose(String),
    ObstacleDHat(String),
    ObstacleClearance(String),
}

const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
const FLOAT64: &str = "std_msgs/msg/Float64";
const STRING: &str = "std_msgs/msg/String";

impl Kind {
    fn ros_type(&self) -> &'static str {
        match self {
            Kind::JointStates => JOINT_STATE,
            Kind::EePose | Kind::TargetPose | Kind::ObstaclePose(_) => POSE_STAMPED,
            Kind::DMin | Kind::ObstacleDHat(_) | Kind::ObstacleClearance(_) => FLOAT64,
            Kind::Safety => STRING,
        }
    }

    /// Every topic of a session with these obstacles, with its type.
    fn topics(session: Uuid, obstacles: &[String]) -> Vec<(String, &'static str)> {
        let mut kinds = vec![
            Kind::JointStates,
            Kind::EePose,
            Kind::TargetPose,
            Kind::DMin,
            Kind::Safety,
        ];
        for o in obstacles {
            kinds.push(Kind::ObstaclePose(o.clone()));
            kinds.push(Kind::ObstacleDHat(o.clone()));
            kinds.push(Kind::ObstacleClearance(o.clone()));
        }
        kinds
            .into_iter()
            .map(|k| (k.topic(session), k.ros_type()))
            .collect()
    }

    fn topic(&self, session: Uuid) -> String {
        let tail = match self {
            Kind::JointStates => "joint_states".to_string(),
            Kind::EePose => "ee_pose".to_string(),
            Kind::TargetPose => "target_pose".to_string(),
            Kind::DMin => "d_min".to_string(),
            Kind::Safety => "safety".to_string(),
            Kind::ObstaclePose(o) => format!("obstacles/{o}/pose"),
            Kind::ObstacleDHat(o) => format!("obstacles/{o}/d_hat"),
            Kind::ObstacleClearance(o) => format!("obstacles/{o}/clearance"),
        };
        format!("/nullspace/{session}/{tail}")
    }

    /// The session and kind of a topic name, or why it names none.
    fn parse(topic: &str) -> Result<(Uuid, Kind), String> {
        let unknown = || {
            format!("no topic {topic:?}: topics are /nullspace/<session id>/… (docs/rosbridge.md)")
        };
        let rest = topic.strip_prefix("/nullspace/").ok_or_else(unknown)?;
        let (session, tail) = rest.split_once('/').ok_or_else(unknown)?;
        let session = Uuid::parse_str(session).map_err(|_| unknown())?;
        let kind = match tail.split('/').collect::<Vec<_>>().as_slice() {
            ["joint_states"] => Kind::JointStates,
            ["ee_pose"] => Kind::EePose,
            ["target_pose"] => Kind::TargetPose,
            ["d_min"] => Kind::DMin,
            ["safety"] => Kind::Safety,
            ["obstacles", o, "pose"] => Kind::ObstaclePose(o.to_string()),
            ["obstacles", o, "d_hat"] => Kind::ObstacleDHat(o.to_string()),
            ["obstacles", o, "clearance"] => Kind::ObstacleClearance(o.to_string()),
            _ => return Err(unknown()),
        };
        Ok((session, kind))
    }

    /// The message of this topic in `frame`, if the frame has one (an obstacle it lists, a d̂_min).
    fn message(&self, frame: &Frame) -> Option<Value> {
        let header = |frame_id: &str| {
            let sec = frame.t.floor();
            let nanosec = ((frame.t - sec) * 1e9).round().min(999_999_999.0);
            json!({"stamp": {"sec": sec as i64, "nanosec": nanosec as u32}, "frame_id": frame_id})
        };
        let pose = |p: &PoseSpec| {
            let [x, y, z] = p.position;
            // A Frame's poses are quaternions already; anything else is turned into one.
            let q = match p.orientation {
                Orientation::Quaternion(q) => [q.x, q.y, q.z, q.w],
                o => o.to_quaternion().coords.into(),
            };
            json!({"header": header("world"), "pose": {
                "position": {"x": x, "y": y, "z": z},
                "orientation": {"x": q[0], "y": q[1], "z": q[2], "w": q[3]}}})
        };
        Some(match self {
            Kind::JointStates => json!({
                "header": header("base"),
                "name": JointNames { prefix: "q", count: frame.q.len() },
                "position": frame.q,
                "velocity": frame.qdot,
                "effort": [],
            }),
            Kind::EePose => pose(&frame.ee),
            Kind::TargetPose => pose(&frame.target),
            Kind::DMin => json!({"data": frame.d_min?}),
            Kind::Safety => json!({"data": frame.safety.state}),
            Kind::ObstaclePose(o) => pose(frame.obstacles.get(o)?),
            Kind::ObstacleDHat(o) => json!({"data": frame.d_hat.get(o)?}),
            Kind::ObstacleClearance(o) => json!({"data": frame.clearance.get(o)?}),
        })
    }
}

/// The subscriptions to one topic (rosbridge keys them by id; one message per frame serves
/// them all, at the least of their `throttle_rate`s).
struct Subscription {
    session: Uuid,
    kind: Kind,
    /// Each subscription's least time between two messages, by its id ("" without one).
    throttles: HashMap<String, Duration>,
    last: Option<Instant>,
}

impl Subscription {
    fn throttle(&self) -> Duration {
        self.throttles.values().min().copied().unwrap_or_default()
    }
}

/// A session this connection follows: its frames come through a task of its own.
struct Follow {
    task: tokio::task::JoinHandle<()>,
}

impl Drop for Follow {
    fn drop(&mut self) {
        self.task.abort();
    }
}

struct Connection {
    state: AppState,
    subscriptions: HashMap<String, Subscription>,
    /// Topics this client advertised, with their type.
    advertised: HashMap<String, String>,
    follows: HashMap<Uuid, Follow>,
    frames_tx: mpsc::Sender<(Uuid, Arc<Frame>)>,
    frames_rx: mpsc::Receiver<(Uuid, Arc<Frame>)>,
}

/// A rosbridge `status` message (what was refused, and why).
fn status(id: Option<&str>, msg: &str) -> Value {
    let mut v = json!({"op": "status", "level": "error", "msg": msg});
    if let Some(id) = id {
        v["id"] = id.into();
    }
    v
}

impl Connection {
    fn new(state: AppState) -> Self {
        let (frames_tx, frames_rx) = mpsc::channel(FRAME_QUEUE);
        Self {
            state,
            subscriptions: HashMap::new(),
            advertised: HashMap::new(),
            follows: HashMap::new(),
            frames_tx,
            frames_rx,
        }
    }

    async fn run(mut self, socket: WebSocket) {
        let (mut sink, mut stream) = socket.split();
        let mut shutdown = self.state.shutdown_signal();
        loop {
            let out: Vec<Value> = tokio::select! {
                biased;
                _ = shutdown.changed() => {
                    let _ = sink.send(close_message(1001, "server shutting down")).await;
                    break;
                }
                incoming = stream.next() => match incoming {
                    None | Some(Err(_)) => break,
                    Some(Ok(Message::Text(text))) => self.handle(text.as_str()).await,
                    Some(Ok(Message::Binary(_))) => vec![status(None, "messages are JSON text (rosbridge v2)")],
                    Some(Ok(Message::Close(_))) => break,
                    Some(Ok(_)) => continue,
                },
                Some((session, frame)) = self.frames_rx.recv() => self.publish(session, &frame),
            };
            for v in out {
                if sink
                    .send(Message::Text(v.to_string().into()))
                    .await
                    .is_err()
                {
                    return;
                }
            }
        }
    }

    /// Answers one client message.
    async fn handle(&mut self, text: &str) -> Vec<Value> {
        let msg: Value = match serde_json::from_str(text) {
            Ok(v @ Value::Object(_)) => v,
            _ => return vec![status(None, "a message is a JSON object with an \"op\"")],
        };
        let id = msg["id"].as_str().map(str::to_string);
        let id = id.as_deref();
        let Some(op) = msg["op"].as_str() else {
            return vec![status(id, "\"op\" is missing or not a string")];
        };
        let topic = msg["topic"].as_str();
        let result = match (op, topic) {
            ("subscribe", Some(t)) => self.subscribe(t, &msg).map(|()| vec![]),
            ("unsubscribe", Some(t)) => {
                // With an id, that subscription; without, every one of the topic.
                if let Some(sub) = self.subscriptions.get_mut(t) {
                    match id {
                        Some(id) => {
                            sub.throttles.remove(id);
                        }
                        None => sub.throttles.clear(),
                    }
                    if sub.throttles.is_empty() {
                        self.subscriptions.remove(t);
                    }
                }
                self.forget_unfollowed();
                Ok(vec![])
            }
            ("advertise", Some(t)) => self.advertise(t, &msg).map(|()| vec![]),
            ("unadvertise", Some(t)) => {
                self.advertised.remove(t);
                Ok(vec![])
            }
            ("publish", Some(t)) => self.client_publish(t, &msg).await.map(|()| vec![]),
            ("call_service", _) => Ok(vec![self.call_service(&msg).await]),
            ("subscribe" | "unsubscribe" | "advertise" | "unadvertise" | "publish", None) => {
                Err(format!("{op}: \"topic\" is missing or not a string"))
            }
            _ => Err(format!(
                "op {op:?} is not supported here: advertise, unadvertise, publish, subscribe, \
                 unsubscribe, call_service (docs/rosbridge.md)"
            )),
        };
        result.unwrap_or_else(|why| vec![status(id, &why)])
    }

    fn subscribe(&mut self, topic: &str, msg: &Value) -> Result<(), String> {
        let (session, kind) = Kind::parse(topic)?;
        check_type(msg, kind.ros_type(), topic)?;
        let throttle = match &msg["throttle_rate"] {
            Value::Null => 0,
            v => v
                .as_u64()
                .filter(|ms| *ms <= 3_600_000)
                .ok_or("throttle_rate: milliseconds, an integer in [0, 3600000]")?,
        };
        if !self.subscriptions.contains_key(topic) && self.subscriptions.len() >= MAX_SUBSCRIPTIONS
        {
            return Err(format!(
                "at most {MAX_SUBSCRIPTIONS} subscriptions per connection"
            ));
        }
        let handle = self
            .state
            .registry()
            .get(session)
            .ok_or_else(|| format!("no session {session}"))?;
        if !self.follows.contains_key(&session) {
            let max = self.state.registry().limits().max_subscribers;
            let guard = handle
                .add_subscriber(max)
                .ok_or_else(|| format!("at most {max} subscribers per session"))?;
            let task = tokio::spawn(follow(handle, guard, self.frames_tx.clone()));
            self.follows.insert(session, Follow { task });
        }
        let sub = self
            .subscriptions
            .entry(topic.to_string())
            .or_insert_with(|| Subscription {
                session,
                kind,
                throttles: HashMap::new(),
                last: None,
            });
        let id = msg["id"].as_str().unwrap_or_default().to_string();
        sub.throttles.insert(id, Duration::from_millis(throttle));
        Ok(())
    }

    /// Stops following the sessions no subscription needs any more.
    fn forget_unfollowed(&mut self) {
        let needed: Vec<Uuid> = self.subscriptions.values().map(|s| s.session).collect();
        self.follows.retain(|id, _| needed.contains(id));
    }

    fn advertise(&mut self, topic: &str, msg: &Value) -> Result<(), String> {
        let (_, kind) = Kind::parse(topic)?;
        if !matches!(kind, Kind::ObstaclePose(_)) {
            return Err(format!(
                "{topic} is published by the server; clients publish only obstacle poses \
                 (/nullspace/<session>/obstacles/<id>/pose)"
            ));
        }
        check_type(msg, POSE_STAMPED, topic)?;
        self.advertised
            .insert(topic.to_string(), POSE_STAMPED.into());
        Ok(())
    }

    /// A pose a client publishes: the obstacle's pose patch (REST's path).
    async fn client_publish(&mut self, topic: &str, msg: &Value) -> Result<(), String> {
        let (session, kind) = Kind::parse(topic)?;
        let Kind::ObstaclePose(obstacle) = kind else {
            return Err(format!(
                "{topic} is published by the server, not by clients"
            ));
        };
        let handle = self
            .state
            .registry()
            .get(session)
            .ok_or_else(|| format!("no session {session}"))?;
        let pose = pose_of(&msg["msg"]).map_err(|why| format!("{topic}: {why}"))?;
        let patch = ObstaclePatch {
            pose: Some(pose),
            twist: None,
            t: None,
        };
        handle
            .call(Update::patch(obstacle, patch))
            .await
            .map(|_| ())
            .map_err(|e| {
                let body = e.body();
                match body.error.field.as_deref() {
                    Some(f) if !f.is_empty() => format!("{topic}: {f}: {}", body.error.message),
                    _ => format!("{topic}: {}", body.error.message),
                }
            })
    }

    async fn call_service(&self, msg: &Value) -> Value {
        let service = msg["service"].as_str().unwrap_or_default();
        let (values, ok) = match service {
            "/rosapi/topics" => {
                let (topics, types): (Vec<_>, Vec<_>) = self.all_topics().await.into_iter().unzip();
                (json!({"topics": topics, "types": types}), true)
            }
            "/rosapi/topic_type" => match msg["args"]["topic"].as_str().map(Kind::parse) {
                Some(Ok((_, kind))) => (json!({"type": kind.ros_type()}), true),
                _ => (json!({"type": ""}), true),
            },
            _ => (
                json!(format!(
                    "no service {service:?}: /rosapi/topics and /rosapi/topic_type are served"
                )),
                false,
            ),
        };
        let mut v =
            json!({"op": "service_response", "service": service, "values": values, "result": ok});
        if let Some(id) = msg.get("id") {
            v["id"] = id.clone();
        }
        v
    }

    /// Every topic of every session, with its type.
    async fn all_topics(&self) -> Vec<(String, &'static str)> {
        let mut out = Vec::new();
        for h in self.state.registry().list() {
            if let Ok(s) = h.session().await {
                let ids: Vec<String> = s.scenario.obstacles.iter().map(|o| o.id.clone()).collect();
                out.extend(Kind::topics(s.id, &ids));
            }
        }
        out
    }

    /// The messages a new frame of `session` brings to its subscriptions.
    fn publish(&mut self, session: Uuid, frame: &Frame) -> Vec<Value> {
        let now = Instant::now();
        let mut out = Vec::new();
        for (topic, sub) in &mut self.subscriptions {
            if sub.session != session || sub.last.is_some_and(|t| now - t < sub.throttle()) {
                continue;
            }
            if let Some(msg) = sub.kind.message(frame) {
                sub.last = Some(now);
                out.push(json!({"op": "publish", "topic": topic, "msg": msg}));
            }
        }
        out
    }
}

/// Follows a session's newest frame for one connection until the session ends.
async fn follow(
    handle: Arc<SessionHandle>,
    _guard: SubscriberGuard,
    tx: mpsc::Sender<(Uuid, Arc<Frame>)>,
) {
    let mut frames = handle.frames();
    frames.mark_unchanged();
    while frames.changed().await.is_ok() {
        let Some(p) = frames.borrow_and_update().clone() else {
            continue;
        };
        let Some(Ok(frame)) = p.json().map(|json| serde_json::from_str::<Frame>(json)) else {
            continue;
        };
        // A full queue: this client is behind; the next frame replaces this one.
        if let Err(mpsc::error::TrySendError::Closed(_)) = tx.try_send((handle.id, Arc::new(frame)))
        {
            break;
        }
    }
}

/// A `type` given with a message must be the topic's (the ROS 1 spelling `pkg/Type` too).
fn check_type(msg: &Value, expected: &str, topic: &str) -> Result<(), String> {
    match msg["type"].as_str() {
        None | Some("") => Ok(()),
        Some(t) if t == expected || t == expected.replace("/msg/", "/") => Ok(()),
        Some(t) => Err(format!("{topic} is of type {expected}, not {t}")),
    }
}

/// The pose of a `geometry_msgs/PoseStamped` message, validated as a REST pose is.
fn pose_of(msg: &Value) -> Result<PoseSpec, String> {
    let pose = &msg["pose"];
    let number = |v: &Value, path: &str| {
        v.as_f64()
            .ok_or_else(|| format!("msg.pose.{path} must be a number"))
    };
    let p = &pose["position"];
    let o = &pose["orientation"];
    let position = [
        number(&p["x"], "position.x")?,
        number(&p["y"], "position.y")?,
        number(&p["z"], "position.z")?,
    ];
    let quaternion = json!({
        "w": number(&o["w"], "orientation.w")?,
        "x": number(&o["x"], "orientation.x")?,
        "y": number(&o["y"], "orientation.y")?,
        "z": number(&o["z"], "orientation.z")?,
    });
    let spec = json!({"position": position, "orientation": {"quaternion": quaternion}});
    let text = spec.to_string();
    let pose: PoseSpec = parse_json(text.as_bytes()).map_err(|e| e.body().error.message)?;
    pose.validate()
        .map_err(|e| format!("msg.pose.{}: {}", e.path, e.message))?;
    Ok(pose)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn topics_name_their_session_and_kind_and_parse_back() {
        let s = Uuid::new_v4();
        let all = Kind::topics(s, &["sphere".into()]);
        assert_eq!(all.len(), 8);
        for (topic, ty) in &all {
            let (session, kind) = Kind::parse(topic).unwrap();
            assert_eq!(session, s);
            assert_eq!(kind.ros_type(), *ty);
            assert_eq!(&kind.topic(s), topic);
        }
        for bad in [
            "/joint_states",
            "/nullspace/not-a-uuid/joint_states",
            &format!("/nullspace/{s}/nope"),
            &format!("/nullspace/{s}/obstacles/a/b/pose"),
        ] {
            assert!(Kind::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn a_type_is_checked_in_either_spelling() {
        let t = "/nullspace/x/ee_pose";
        assert!(check_type(&json!({}), POSE_STAMPED, t).is_ok());
        assert!(
            check_type(
                &json!({"type": "geometry_msgs/PoseStamped"}),
                POSE_STAMPED,
                t
            )
            .is_ok()
        );
        assert!(check_type(&json!({"type": POSE_STAMPED}), POSE_STAMPED, t).is_ok());
        let e = check_type(&json!({"type": JOINT_STATE}), POSE_STAMPED, t).unwrap_err();
        assert!(e.contains("not sensor_msgs/msg/JointState"), "{e}");
    }

    #[test]
    fn a_published_pose_is_validated_as_rest_poses_are() {
        let ok = json!({"pose": {"position": {"x": 1.0, "y": 2.0, "z": 3.0},
                                 "orientation": {"x": 0.0, "y": 0.0, "z": 0.0, "w": 1.0}}});
        let p = pose_of(&ok).unwrap();
        assert_eq!(p.position, [1.0, 2.0, 3.0]);
        let mut far = ok.clone();
        far["pose"]["position"]["x"] = json!(1e9);
        assert!(pose_of(&far).unwrap_err().contains("position[0]"));
        let mut zero = ok.clone();
        zero["pose"]["orientation"]["w"] = json!(0.0);
        assert!(pose_of(&zero).unwrap_err().contains("quaternion"));
        let mut missing = ok;
        missing["pose"]["position"] = json!({"x": 1.0});
        assert!(pose_of(&missing).unwrap_err().contains("position.y"));
    }

    #[test]
    fn a_frame_becomes_ros_messages() {
        let mut scenario =
            crate::sim::parse_scenario(include_str!("../../api/examples/paper-5-2.json")).unwrap();
        scenario.obstacles.clear();
        let mut sim = crate::sim::Simulation::new(&scenario).unwrap();
        let frame = sim.step().clone();
        let js = Kind::JointStates.message(&frame).unwrap();
        assert_eq!(js["name"].as_array().unwrap().len(), 7);
        assert_eq!(js["position"][0].as_f64().unwrap(), frame.q[0]);
        assert_eq!(js["header"]["stamp"], json!({"sec": 0, "nanosec": 0}));
        let ee = Kind::EePose.message(&frame).unwrap();
        assert_eq!(
            ee["pose"]["position"]["x"].as_f64().unwrap(),
            frame.ee.position[0]
        );
        // No obstacles: no d̂_min, no obstacle messages.
        assert!(Kind::DMin.message(&frame).is_none());
        assert!(Kind::ObstacleDHat("x".into()).message(&frame).is_none());
        assert_eq!(Kind::Safety.message(&frame).unwrap()["data"], "ok");
    }
}
