//! Load generator for `nullspace serve`: S realtime sessions of stress-crossing at R Hz, one
//! WebSocket subscriber each; measures sustained frames/s, tick lateness p50/p99 (from the
//! server's /metrics histogram), update-to-frame latency (obstacle_patch → first frame showing
//! it, which a playing session answers with a re-plan frame: how many did is printed), and the
//! server's CPU and memory (/proc/PID of the server). `--probes N`: the first N sessions probe,
//! one `obstacle_patch` each every 250 ms (default 20). `--fields q,qdot,d_min,late`: subscribe to
//! those Frame members only (a probe adds `obstacles`).
//!
//! ```text
//! cargo build --release && target/release/nullspace serve --no-demo --no-persist &
//! cargo run --release --example loadgen -- --sessions 100 --rate 100 --seconds 20 --pid $!
//! cargo run --release --example loadgen -- --idle 1000 --pid $!      # memory per idle session
//! ```

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use futures_util::{SinkExt, StreamExt};
use serde_json::{Value, json};
use tokio_tungstenite::tungstenite::Message;

mod support;
use support::{buckets, metric, metrics, pct, proc_stats, quantile};

struct Args {
    addr: String,
    sessions: usize,
    rate: f64,
    seconds: f64,
    pid: Option<u32>,
    idle: usize,
    probes: usize,
    /// `--fields q,qdot,...`: the subscription's Frame members (whole frames when absent).
    fields: Option<Vec<String>>,
}

fn args() -> Args {
    let mut a = Args {
        addr: "127.0.0.1:8080".into(),
        sessions: 100,
        rate: 100.0,
        seconds: 20.0,
        pid: None,
        idle: 0,
        probes: 20,
        fields: None,
    };
    let v: Vec<String> = std::env::args().skip(1).collect();
    let mut i = 0;
    while i + 1 < v.len() {
        let x = &v[i + 1];
        match v[i].as_str() {
            "--addr" => a.addr = x.clone(),
            "--sessions" => a.sessions = x.parse().unwrap_or(a.sessions),
            "--rate" => a.rate = x.parse().unwrap_or(a.rate),
            "--seconds" => a.seconds = x.parse().unwrap_or(a.seconds),
            "--pid" => a.pid = x.parse().ok(),
            "--idle" => a.idle = x.parse().unwrap_or(0),
            "--probes" => a.probes = x.parse().unwrap_or(a.probes),
            "--fields" => a.fields = Some(x.split(',').map(str::to_string).collect()),
            other => eprintln!("unknown option {other}"),
        }
        i += 2;
    }
    a
}

#[tokio::main]
async fn main() {
    let a = args();
    let http = reqwest::Client::new();
    let base = format!("http://{}", a.addr);
    let scenario: Value = http
        .get(format!("{base}/api/v1/examples/stress-crossing"))
        .send()
        .await
        .expect("server reachable")
        .json()
        .await
        .expect("example");
    let dt = scenario["planner"]["dt"].as_f64().unwrap_or(0.01);

    if a.idle > 0 {
        let before = a.pid.and_then(proc_stats);
        for _ in 0..a.idle {
            http.post(format!("{base}/api/v1/sessions"))
                .json(&json!({"scenario": scenario, "paused": true}))
                .send()
                .await
                .expect("create");
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
        let after = a.pid.and_then(proc_stats);
        if let (Some(b), Some(af)) = (before, after) {
            println!(
                "idle sessions: {}  RSS {} → {} KiB  = {:.1} KiB per idle session",
                a.idle,
                b.1,
                af.1,
                (af.1 as f64 - b.1 as f64) / a.idle as f64
            );
        }
        return;
    }

    let speed = a.rate * dt;
    let mut ids = Vec::with_capacity(a.sessions);
    for _ in 0..a.sessions {
        let r: Value = http
            .post(format!("{base}/api/v1/sessions"))
            .json(&json!({"scenario": scenario, "paused": true, "speed": speed}))
            .send()
            .await
            .expect("create")
            .json()
            .await
            .expect("session");
        ids.push(r["id"].as_str().expect("id").to_string());
    }
    let frames = Arc::new(AtomicU64::new(0));
    let missed = Arc::new(AtomicU64::new(0));
    // Probes answered by a re-plan frame (the rest by a tick's).
    let by_replan = Arc::new(AtomicU64::new(0));
    let latencies = Arc::new(std::sync::Mutex::new(Vec::<f64>::new()));
    let stop = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let mut tasks = Vec::new();
    for (i, id) in ids.iter().enumerate() {
        let (ws, _) = tokio_tungstenite::connect_async(format!(
            "ws://{}/api/v1/sessions/{id}/stream",
            a.addr
        ))
        .await
        .expect("ws");
        let (mut sink, mut stream) = ws.split();
        let frames = frames.clone();
        let missed = missed.clone();
        let latencies = latencies.clone();
        let by_replan = by_replan.clone();
        let stop = stop.clone();
        let probe = i < a.probes;
        let subscribe = a.fields.as_ref().map(|f| {
            // A probe reads the obstacle's pose.
            let mut f = f.clone();
            if probe && !f.iter().any(|x| x == "obstacles") {
                f.push("obstacles".into());
            }
            json!({"type": "subscribe", "fields": f})
        });
        tasks.push(tokio::spawn(async move {
            if let Some(s) = subscribe {
                let _ = sink.send(Message::Text(s.to_string().into())).await;
            }
            let _ = sink.send(Message::Text(json!({"type": "play"}).to_string().into())).await;
            let mut pending: Option<(f64, Instant)> = None;
            let mut next_probe = Instant::now() + Duration::from_secs(2);
            let mut k = 0u64;
            while let Some(Ok(msg)) = stream.next().await {
                if stop.load(Ordering::Relaxed) {
                    break;
                }
                let Message::Text(t) = msg else { continue };
                if !t.starts_with("{\"type\":\"frame\"") {
                    if probe && t.starts_with("{\"type\":\"error\"") {
                        eprintln!("probe error: {}", &*t);
                    }
                    continue;
                }
                frames.fetch_add(1, Ordering::Relaxed);
                if let Some(m) = t.get(25..40).and_then(|s| s.split(',').next()).and_then(|s| s.parse::<u64>().ok()) {
                    missed.fetch_add(m, Ordering::Relaxed);
                }
                if !probe {
                    continue;
                }
                if let Some((x, sent)) = pending {
                    let v: Value = serde_json::from_str(&t).unwrap_or_default();
                    if std::env::var_os("LOADGEN_DEBUG").is_some() {
                        eprintln!("want {x} got {}", v["frame"]["obstacles"]["sphere"]["position"][0]);
                    }
                    // The pose moves on by v·Δt per tick after the patch: accept it within 1 mm.
                    let got = v["frame"]["obstacles"]["sphere"]["position"][0].as_f64();
                    if got.is_some_and(|g| (g - x).abs() < 1e-3) {
                        latencies.lock().unwrap().push(sent.elapsed().as_secs_f64());
                        if v["replan"] == true {
                            by_replan.fetch_add(1, Ordering::Relaxed);
                        }
                        pending = None;
                    }
                } else if Instant::now() >= next_probe {
                    k += 1;
                    let x = 0.5 + (k % 50) as f64 * 0.01;
                    let msg = json!({"type": "obstacle_patch", "id": "sphere", "pose": {"position": [x, 4.1, 2.6]}});
                    let _ = sink.send(Message::Text(msg.to_string().into())).await;
                    pending = Some((x, Instant::now()));
                    next_probe = Instant::now() + Duration::from_millis(250);
                }
            }
        }));
    }
    // Warm up, then measure.
    tokio::time::sleep(Duration::from_secs(2)).await;
    let m0 = metrics(&http, &base).await;
    let p0 = a.pid.and_then(proc_stats);
    let f0 = frames.load(Ordering::Relaxed);
    let x0 = missed.load(Ordering::Relaxed);
    latencies.lock().unwrap().clear();
    let r0 = by_replan.load(Ordering::Relaxed);
    let t0 = Instant::now();
    tokio::time::sleep(Duration::from_secs_f64(a.seconds)).await;
    let secs = t0.elapsed().as_secs_f64();
    let f1 = frames.load(Ordering::Relaxed);
    let x1 = missed.load(Ordering::Relaxed);
    let p1 = a.pid.and_then(proc_stats);
    let m1 = metrics(&http, &base).await;
    stop.store(true, Ordering::Relaxed);

    let ticks = |m: &str| metric(m, "nullspace_ticks_total").unwrap_or(0.0);
    let lb0 = buckets(&m0, "nullspace_tick_lateness_seconds");
    let lb1 = buckets(&m1, "nullspace_tick_lateness_seconds");
    let sb0 = buckets(&m0, "nullspace_step_seconds");
    let sb1 = buckets(&m1, "nullspace_step_seconds");
    let mut lat = latencies.lock().unwrap().clone();
    println!(
        "sessions {}  rate {} Hz  ({} s measured)",
        a.sessions,
        a.rate,
        secs.round()
    );
    println!(
        "  frames received {:.0}/s (offered {:.0}/s); server ticks {:.0}/s; missed {:.0}/s",
        (f1 - f0) as f64 / secs,
        a.sessions as f64 * a.rate,
        (ticks(&m1) - ticks(&m0)) / secs,
        (x1 - x0) as f64 / secs
    );
    println!(
        "  tick lateness p50 ≤ {} s, p99 ≤ {} s (bucket upper bounds); step time p50 ≤ {} s, p99 ≤ {} s",
        quantile(&lb0, &lb1, 0.5),
        quantile(&lb0, &lb1, 0.99),
        quantile(&sb0, &sb1, 0.5),
        quantile(&sb0, &sb1, 0.99)
    );
    let n = lat.len();
    let replans = |m: &str| metric(m, "nullspace_replans_total").unwrap_or(0.0);
    let rb0 = buckets(&m0, "nullspace_replan_seconds");
    let rb1 = buckets(&m1, "nullspace_replan_seconds");
    println!(
        "  update-to-frame ({} probes, {} answered by a re-plan frame): p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms",
        n,
        by_replan.load(Ordering::Relaxed) - r0,
        pct(&mut lat, 0.5) * 1e3,
        pct(&mut lat, 0.99) * 1e3,
        pct(&mut lat, 1.0) * 1e3
    );
    println!(
        "  re-plans {:.0}/s; re-plan time p50 ≤ {} s, p99 ≤ {} s",
        (replans(&m1) - replans(&m0)) / secs,
        quantile(&rb0, &rb1, 0.5),
        quantile(&rb0, &rb1, 0.99)
    );
    if let (Some(b), Some(af)) = (p0, p1) {
        let hz = 100.0; // USER_HZ
        println!(
            "  server CPU {:.0}% (of one core), RSS {} MiB",
            (af.0 - b.0) as f64 / hz / secs * 100.0,
            af.1 / 1024
        );
    }
    for id in &ids {
        let _ = http
            .delete(format!("{base}/api/v1/sessions/{id}"))
            .send()
            .await;
    }
    for t in tasks {
        t.abort();
    }
}
