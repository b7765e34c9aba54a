//! Soak test for `nullspace serve`: a steady mix for a while, then the verdict — no error, memory
//! flat, nothing left behind (docs/server.md "Soak"). Exit status 1 on any failure.
//!
//! The mix: `--sessions` realtime sessions of stress-crossing at 100 Hz with a subscriber taking
//! every frame (each reset every 60 s so that it never reaches its duration), a slow reader
//! (20 messages/s) on one of them, a heavy session (a hundred more obstacles of four spheres each
//! round the arm); and, in turn as fast as they are answered: creates and deletes of lockstep and
//! realtime sessions, steps, obstacle and target updates over REST and over the WebSocket (the
//! next frame must show them), streamed `POST /simulate`, reconnects, `/healthz` and the session
//! list. Every frame is read: a non-number in `q`, `qdot` or `t`, an error message, an
//! unexpected close or status is an error. Memory: the server's RSS each second; after the
//! warm-up (a quarter of the run, half of a run under two minutes, at least 20 s: a session's history fills in its first 1024 ticks, the allocator settles), its least-squares growth over the rest must stay
//! under 8 MiB or 10 % of its mean. At the end every session is deleted and the server must
//! count none, and no WebSocket client.
//!
//! ```text
//! cargo build --release --examples && cargo build --release
//! target/release/examples/soak --server target/release/nullspace --seconds 600
//! target/release/examples/soak --addr 127.0.0.1:8080 --pid PID --seconds 600   # a server already running
//! ```

use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

mod support;
use support::{metric, metrics, pct, proc_stats};

struct Args {
    server: Option<String>,
    addr: String,
    pid: Option<u32>,
    seconds: f64,
    sessions: usize,
}

fn args() -> Args {
    let mut a = Args {
        server: None,
        addr: "127.0.0.1:8080".into(),
        pid: None,
        seconds: 600.0,
        sessions: 20,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    for pair in v.chunks(2) {
        let (flag, value) = (&pair[0], pair.get(1).cloned().unwrap_or_default());
        match flag.as_str() {
            "--server" => a.server = Some(value),
            "--addr" => a.addr = value,
            "--pid" => a.pid = value.parse().ok(),
            "--seconds" => a.seconds = value.parse().unwrap_or(a.seconds),
            "--sessions" => a.sessions = value.parse().unwrap_or(a.sessions),
            other => {
                eprintln!("soak: unknown option {other}");
                std::process::exit(2);
            }
        }
    }
    a
}

/// `BIN serve` on a free port, without the demo or the store; its address from its first line.
fn spawn_server(bin: &str) -> (Child, String) {
    use std::io::{BufRead, BufReader};
    let mut child = Command::new(bin)
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--no-demo",
            "--no-persist",
        ])
        .env_remove("NULLSPACE_TOKEN")
        .env("RUST_LOG", "warn")
        .stdout(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("soak: cannot start {bin}: {e}"));
    let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
    for line in lines.by_ref() {
        let line = line.expect("server stdout");
        if let Some(rest) = line.strip_prefix("nullspace listening on ") {
            let addr = rest.split(';').next().expect("address").to_string();
            std::thread::spawn(move || for _ in lines {});
            return (child, addr);
        }
    }
    let status = child.wait();
    panic!("soak: {bin} exited before listening ({status:?})");
}

/// What went wrong, counted by kind; the first few are printed as they happen.
#[derive(Default)]
struct Errors {
    count: AtomicU64,
    kinds: Mutex<Vec<(String, u64)>>,
}

impl Errors {
    fn add(&self, kind: &str, detail: impl std::fmt::Display) {
        if self.count.fetch_add(1, Ordering::Relaxed) < 20 {
            eprintln!("soak error: {kind}: {detail}");
        }
        let mut kinds = self.kinds.lock().unwrap();
        match kinds.iter_mut().find(|(k, _)| k == kind) {
            Some(entry) => entry.1 += 1,
            None => kinds.push((kind.to_string(), 1)),
        }
    }
}

/// Counts of what the mix did.
#[derive(Default)]
struct Done {
    frames: AtomicU64,
    slow_frames: AtomicU64,
    creates: AtomicU64,
    deletes: AtomicU64,
    updates: AtomicU64,
    steps: AtomicU64,
    simulates: AtomicU64,
    reconnects: AtomicU64,
    resets: AtomicU64,
}

struct Soak {
    http: reqwest::Client,
    base: String,
    addr: String,
    stop: AtomicBool,
    errors: Errors,
    done: Done,
    stress: Value,
    paper: Value,
    health: Mutex<Vec<f64>>,
}

type Ws =
    tokio_tungstenite::WebSocketStream<tokio_tungstenite::MaybeTlsStream<tokio::net::TcpStream>>;

impl Soak {
    fn running(&self) -> bool {
        !self.stop.load(Ordering::Relaxed)
    }

    /// A request whose status must be a success; its body as JSON (Null when empty).
    async fn call(&self, what: &str, req: reqwest::RequestBuilder) -> Option<Value> {
        match req.send().await {
            Ok(r) if r.status().is_success() => {
                let text = r.text().await.unwrap_or_default();
                Some(serde_json::from_str(&text).unwrap_or(Value::Null))
            }
            Ok(r) => {
                let status = r.status();
                let body = r.text().await.unwrap_or_default();
                self.errors.add(what, format!("{status} {body}"));
                None
            }
            Err(e) => {
                self.errors.add(what, e);
                None
            }
        }
    }

    async fn create(&self, scenario: &Value, mode: &str, paused: bool) -> Option<String> {
        let body = json!({"scenario": scenario, "mode": mode, "paused": paused});
        let url = format!("{}/api/v1/sessions", self.base);
        let v = self.call("create", self.http.post(url).json(&body)).await?;
        self.done.creates.fetch_add(1, Ordering::Relaxed);
        v["id"].as_str().map(str::to_string)
    }

    async fn delete(&self, id: &str) {
        let url = format!("{}/api/v1/sessions/{id}", self.base);
        if self.call("delete", self.http.delete(url)).await.is_some() {
            self.done.deletes.fetch_add(1, Ordering::Relaxed);
        }
    }

    /// The stream of a session, its hello read.
    async fn subscribe(&self, id: &str) -> Option<Ws> {
        let url = format!("ws://{}/api/v1/sessions/{id}/stream", self.addr);
        let (mut ws, _) = match tokio_tungstenite::connect_async(url).await {
            Ok(c) => c,
            Err(e) => {
                self.errors.add("connect", e);
                return None;
            }
        };
        match ws.next().await {
            Some(Ok(Message::Text(t))) if t.starts_with("{\"type\":\"hello\"") => Some(ws),
            other => {
                self.errors.add("hello", format!("{other:?}"));
                None
            }
        }
    }

    async fn send(&self, ws: &mut Ws, msg: Value) {
        if let Err(e) = ws.send(Message::Text(msg.to_string().into())).await {
            self.errors.add("ws send", e);
        }
    }

    /// Reads one server message: a checked frame comes back; events pass; anything else is an
    /// error (None then, as when the stream ends).
    async fn next_frame(&self, ws: &mut Ws, within: Duration) -> Option<Value> {
        loop {
            let msg = match tokio::time::timeout(within, ws.next()).await {
                Err(_) => {
                    self.errors
                        .add("frame timeout", format!("none within {within:?}"));
                    return None;
                }
                Ok(None) => {
                    self.errors.add("stream ended", "without a close from us");
                    return None;
                }
                Ok(Some(Err(e))) => {
                    self.errors.add("stream", e);
                    return None;
                }
                Ok(Some(Ok(m))) => m,
            };
            let Message::Text(t) = msg else {
                if let Message::Close(c) = msg {
                    self.errors.add("closed by the server", format!("{c:?}"));
                    return None;
                }
                continue;
            };
            let v: Value = match serde_json::from_str(&t) {
                Ok(v) => v,
                Err(e) => {
                    self.errors.add("unreadable message", e);
                    return None;
                }
            };
            match v["type"].as_str() {
                Some("frame") => {
                    let f = &v["frame"];
                    let numbers = |key: &str| {
                        f[key]
                            .as_array()
                            .is_some_and(|a| !a.is_empty() && a.iter().all(Value::is_f64))
                    };
                    if !(f["t"].is_number() && numbers("q") && numbers("qdot")) {
                        self.errors.add("frame", "t, q or qdot not all numbers");
                    }
                    return Some(v);
                }
                Some("event" | "lagged") => continue,
                _ => {
                    self.errors.add("server message", &*t);
                    return None;
                }
            }
        }
    }
}

/// What a long-lived subscriber does besides taking frames.
enum Role {
    /// Plays its session and resets it every 60 s, the first time after this.
    Steady { first_reset: Duration },
    /// Takes 20 messages a second.
    Slow,
}

/// A subscriber of a session until the end, every frame it takes counted.
async fn subscriber(soak: Arc<Soak>, id: String, role: Role) {
    let Some(mut ws) = soak.subscribe(&id).await else {
        return;
    };
    let mut reset_at = match role {
        Role::Steady { first_reset } => {
            soak.send(&mut ws, json!({"type": "play"})).await;
            Some(Instant::now() + first_reset)
        }
        Role::Slow => None,
    };
    while soak.running() {
        let frame = soak.next_frame(&mut ws, Duration::from_secs(5)).await;
        if frame.is_none() {
            return;
        }
        match &mut reset_at {
            Some(at) => {
                soak.done.frames.fetch_add(1, Ordering::Relaxed);
                if Instant::now() >= *at {
                    soak.send(&mut ws, json!({"type": "reset"})).await;
                    soak.send(&mut ws, json!({"type": "play"})).await;
                    soak.done.resets.fetch_add(1, Ordering::Relaxed);
                    *at += Duration::from_secs(60);
                }
            }
            None => {
                soak.done.slow_frames.fetch_add(1, Ordering::Relaxed);
                tokio::time::sleep(Duration::from_millis(50)).await;
            }
        }
    }
    let _ = ws.close(None).await;
}

/// Subscribes to a session, takes a frame, leaves; again every 300 ms.
async fn reconnects(soak: Arc<Soak>, id: String) {
    while soak.running() {
        let Some(mut ws) = soak.subscribe(&id).await else {
            return;
        };
        if soak
            .next_frame(&mut ws, Duration::from_secs(5))
            .await
            .is_some()
        {
            soak.done.reconnects.fetch_add(1, Ordering::Relaxed);
        }
        let _ = ws.close(None).await;
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
}

/// `/healthz` every 100 ms (its latency kept), the session list every second.
async fn polls(soak: Arc<Soak>) {
    let mut k = 0u32;
    while soak.running() {
        let t0 = Instant::now();
        let url = format!("{}/healthz", soak.base);
        if soak.call("healthz", soak.http.get(url)).await.is_some() {
            soak.health.lock().unwrap().push(t0.elapsed().as_secs_f64());
        }
        k += 1;
        if k.is_multiple_of(10) {
            let url = format!("{}/api/v1/sessions", soak.base);
            soak.call("list", soak.http.get(url)).await;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}

/// One round of the churn: a lockstep session stepped and updated over REST, a realtime one
/// updated over the WebSocket (the next frames must show the patch), a streamed simulate.
async fn churn_round(soak: &Soak, round: u64) {
    let base = &soak.base;
    if let Some(id) = soak.create(&soak.stress, "lockstep", false).await {
        let url = format!("{base}/api/v1/sessions/{id}/step");
        if soak
            .call("step", soak.http.post(url).json(&json!({"steps": 50})))
            .await
            .is_some()
        {
            soak.done.steps.fetch_add(1, Ordering::Relaxed);
        }
        let x = 0.5 + (round % 50) as f64 * 0.01;
        let url = format!("{base}/api/v1/sessions/{id}/obstacles/sphere");
        let patch = json!({"pose": {"position": [x, 4.1, 2.6]}});
        if soak
            .call("obstacle patch", soak.http.patch(url).json(&patch))
            .await
            .is_some()
        {
            soak.done.updates.fetch_add(1, Ordering::Relaxed);
        }
        let url = format!("{base}/api/v1/sessions/{id}/target");
        let target = &soak.stress["target"];
        if soak
            .call("target", soak.http.put(url).json(target))
            .await
            .is_some()
        {
            soak.done.updates.fetch_add(1, Ordering::Relaxed);
        }
        soak.delete(&id).await;
    }
    if let Some(id) = soak.create(&soak.stress, "realtime", true).await {
        if let Some(mut ws) = soak.subscribe(&id).await {
            soak.send(&mut ws, json!({"type": "play"})).await;
            let x = 0.3 + (round % 50) as f64 * 0.01;
            let patch = json!({"type": "obstacle_patch", "id": "sphere", "pose": {"position": [x, 4.1, 2.6]}});
            soak.send(&mut ws, patch).await;
            let deadline = Instant::now() + Duration::from_secs(2);
            loop {
                let Some(v) = soak.next_frame(&mut ws, Duration::from_secs(2)).await else {
                    break;
                };
                let got = v["frame"]["obstacles"]["sphere"]["position"][0].as_f64();
                // The sphere moves on by v·Δt a tick after the patch: within 1 mm.
                if got.is_some_and(|g| (g - x).abs() < 1e-3) {
                    soak.done.updates.fetch_add(1, Ordering::Relaxed);
                    break;
                }
                if Instant::now() > deadline {
                    soak.errors
                        .add("update", "no frame showed the obstacle_patch within 2 s");
                    break;
                }
            }
            let _ = ws.close(None).await;
        }
        soak.delete(&id).await;
    }
    let mut short = soak.paper.clone();
    short["duration"] = json!(0.5);
    let url = format!("{base}/api/v1/simulate");
    let req = soak.http.post(url).header("accept", "application/x-ndjson");
    match req.json(&short).send().await {
        // JSON Lines: a header, the frames, and a summary last.
        Ok(r) if r.status().is_success() => match r.text().await {
            Ok(body)
                if body
                    .lines()
                    .last()
                    .is_some_and(|l| l.starts_with("{\"summary\"")) =>
            {
                soak.done.simulates.fetch_add(1, Ordering::Relaxed);
            }
            other => soak.errors.add("simulate body", format!("{other:?}")),
        },
        Ok(r) => soak.errors.add("simulate", r.status()),
        Err(e) => soak.errors.add("simulate", e),
    }
}

async fn churn(soak: Arc<Soak>) {
    let mut round = 0;
    while soak.running() {
        churn_round(&soak, round).await;
        round += 1;
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
}

/// stress-crossing with `n` more obstacles of four spheres each, round the arm, drifting.
fn heavy_scenario(stress: &Value, n: usize) -> Value {
    let mut s = stress.clone();
    let obstacles = s["obstacles"].as_array_mut().expect("obstacles");
    for i in 0..n {
        let a = i as f64 * 2.399_963; // the golden angle: spread round the arm
        let (r, z) = (1.5 + (i % 7) as f64 * 0.25, 1.0 + (i % 11) as f64 * 0.4);
        let primitives: Vec<Value> = (0..4)
            .map(|k| {
                json!({"shape": {"type": "sphere", "radius": 0.1},
                       "offset": {"position": [0.0, 0.0, k as f64 * 0.15]}})
            })
            .collect();
        obstacles.push(json!({
            "id": format!("heavy-{i}"),
            "primitives": primitives,
            "pose": {"position": [r * a.cos(), r * a.sin(), z]},
            "motion": {"type": "twist", "linear": [0.0, 0.0, 0.001], "angular": [0.0, 0.0, 0.0]},
        }));
    }
    s
}

/// Least-squares slope of (t, y) samples.
fn slope(samples: &[(f64, f64)]) -> f64 {
    let n = samples.len() as f64;
    let (mt, my) = samples
        .iter()
        .fold((0.0, 0.0), |(a, b), (t, y)| (a + t / n, b + y / n));
    let (num, den) = samples.iter().fold((0.0, 0.0), |(a, b), (t, y)| {
        (a + (t - mt) * (y - my), b + (t - mt) * (t - mt))
    });
    if den > 0.0 { num / den } else { 0.0 }
}

#[tokio::main]
async fn main() {
    let a = args();
    let (mut child, addr, pid) = match &a.server {
        Some(bin) => {
            let (child, addr) = spawn_server(bin);
            let pid = child.id();
            (Some(child), addr, Some(pid))
        }
        None => (None, a.addr.clone(), a.pid),
    };
    let base = format!("http://{addr}");
    let http = reqwest::Client::new();
    let example = |name: &'static str| {
        let (http, base) = (http.clone(), base.clone());
        async move {
            let url = format!("{base}/api/v1/examples/{name}");
            let r = http.get(url).send().await.expect("server reachable");
            r.json::<Value>().await.expect("example")
        }
    };
    let (stress, paper) = (example("stress-crossing").await, example("paper-5-2").await);
    let soak = Arc::new(Soak {
        http,
        base,
        addr,
        stop: AtomicBool::new(false),
        errors: Errors::default(),
        done: Done::default(),
        stress,
        paper,
        health: Mutex::new(Vec::new()),
    });

    let mut long_lived = Vec::new();
    let mut tasks = Vec::new();
    for i in 0..a.sessions.max(2) {
        let Some(id) = soak.create(&soak.stress, "realtime", true).await else {
            continue;
        };
        let first_reset = Duration::from_secs(60) * i as u32 / a.sessions.max(2) as u32;
        tasks.push(tokio::spawn(subscriber(
            soak.clone(),
            id.clone(),
            Role::Steady { first_reset },
        )));
        long_lived.push(id);
    }
    if let Some(id) = soak
        .create(&heavy_scenario(&soak.stress, 100), "realtime", true)
        .await
    {
        let first_reset = Duration::from_secs(60);
        let role = Role::Steady { first_reset };
        tasks.push(tokio::spawn(subscriber(soak.clone(), id.clone(), role)));
        long_lived.push(id);
    }
    if let [first, second, ..] = long_lived.as_slice() {
        tasks.push(tokio::spawn(subscriber(
            soak.clone(),
            first.clone(),
            Role::Slow,
        )));
        tasks.push(tokio::spawn(reconnects(soak.clone(), second.clone())));
    }
    tasks.push(tokio::spawn(polls(soak.clone())));
    tasks.push(tokio::spawn(churn(soak.clone())));

    let t0 = Instant::now();
    // A quarter of a long run; of a short one, half (at least 20 s).
    let warm_up = (a.seconds / 4.0).max((a.seconds / 2.0).min(60.0)).max(20.0);
    let mut rss = Vec::new(); // (s, MiB) after the warm-up
    let mut first_rss = None;
    while t0.elapsed().as_secs_f64() < a.seconds {
        tokio::time::sleep(Duration::from_secs(1)).await;
        if let Some(c) = child.as_mut()
            && let Ok(Some(status)) = c.try_wait()
        {
            soak.errors.add("server", format!("exited: {status}"));
            break;
        }
        let t = t0.elapsed().as_secs_f64();
        if let Some((_, kib)) = pid.and_then(proc_stats) {
            let mib = kib as f64 / 1024.0;
            first_rss.get_or_insert(mib);
            if t >= warm_up {
                rss.push((t, mib));
            }
        }
    }
    soak.stop.store(true, Ordering::Relaxed);
    for t in tasks {
        let _ = tokio::time::timeout(Duration::from_secs(10), t).await;
    }
    for id in &long_lived {
        soak.delete(id).await;
    }

    // Nothing left behind: no session, no WebSocket client (the closes may take a moment).
    let deadline = Instant::now() + Duration::from_secs(5);
    let (sessions, clients) = loop {
        let m = metrics(&soak.http, &soak.base).await;
        let counts = (
            metric(&m, "nullspace_sessions"),
            metric(&m, "nullspace_ws_clients"),
        );
        if counts == (Some(0.0), Some(0.0)) || Instant::now() > deadline {
            break counts;
        }
        tokio::time::sleep(Duration::from_millis(200)).await;
    };
    if (sessions, clients) != (Some(0.0), Some(0.0)) {
        soak.errors.add(
            "left behind",
            format!("sessions {sessions:?}, WebSocket clients {clients:?}"),
        );
    }

    let d = &soak.done;
    let n = |c: &AtomicU64| c.load(Ordering::Relaxed);
    let secs = t0.elapsed().as_secs_f64();
    println!(
        "soak {secs:.0} s: {} steady sessions at 100 Hz and a heavy one",
        a.sessions.max(2)
    );
    println!(
        "  frames {} ({:.0}/s), slow reader {}, reconnects {}, resets {}",
        n(&d.frames),
        n(&d.frames) as f64 / secs,
        n(&d.slow_frames),
        n(&d.reconnects),
        n(&d.resets)
    );
    println!(
        "  creates {}, deletes {}, updates {}, steps {}, simulates {}",
        n(&d.creates),
        n(&d.deletes),
        n(&d.updates),
        n(&d.steps),
        n(&d.simulates)
    );
    let mut health = soak.health.lock().unwrap().clone();
    println!(
        "  /healthz {} polls: p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        health.len(),
        pct(&mut health, 0.5) * 1e3,
        pct(&mut health, 0.99) * 1e3,
        pct(&mut health, 1.0) * 1e3
    );
    let mut flat = true;
    if rss.len() >= 2 {
        let mean = rss.iter().map(|x| x.1).sum::<f64>() / rss.len() as f64;
        let span = rss[rss.len() - 1].0 - rss[0].0;
        let growth = slope(&rss) * span;
        let (lo, hi) = rss.iter().fold((f64::INFINITY, 0.0f64), |(l, h), x| {
            (l.min(x.1), h.max(x.1))
        });
        let allowed = (0.1 * mean).max(8.0);
        flat = growth <= allowed;
        println!(
            "  server RSS: {:.1} MiB at 1 s, {:.1} → {:.1} MiB after the {warm_up:.0} s warm-up \
             (min {lo:.1}, max {hi:.1}); fitted growth {growth:+.2} MiB over {span:.0} s \
             (allowed {allowed:.1})",
            first_rss.unwrap_or(f64::NAN),
            rss[0].1,
            rss[rss.len() - 1].1,
        );
        let every_10s: Vec<String> = rss
            .iter()
            .step_by(10)
            .map(|x| format!("{:.1}", x.1))
            .collect();
        println!(
            "  RSS every 10 s after the warm-up, MiB: {}",
            every_10s.join(" ")
        );
    } else if pid.is_some() {
        println!("  server RSS: too few samples after the warm-up");
    }
    let errors = n(&soak.errors.count);
    println!("  errors {errors} {:?}", soak.errors.kinds.lock().unwrap());
    if let Some(mut c) = child {
        let _ = c.kill();
        let _ = c.wait();
    }
    if errors > 0 || !flat {
        println!(
            "soak: FAILED ({})",
            if flat { "errors" } else { "memory grew" }
        );
        std::process::exit(1);
    }
    println!("soak: passed");
}
