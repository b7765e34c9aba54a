//! "Only the operator drives the arm" through the real interface (docs/security.md): the Host
//! rule (421), the Origin rule on upgrades and state-changing requests (403), the token's forms
//! and the 401's challenge, and — against the real binary at RUST_LOG=trace — a log without the
//! token.

mod common;

use std::io::{BufRead, BufReader, Read};
use std::net::SocketAddr;
use std::process::{Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use common::{TestServer, percent_encode, scenario};
use futures_util::StreamExt;
use nullspace::server::Config;
use serde_json::{Value, json};
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tokio_tungstenite::tungstenite::{self, Message, client::IntoClientRequest};

/// A token with every kind of character a query mangles.
const TOKEN: &str = "n0t/s0+s3cr3t&x=y?#%41;:@ ,!";
const Q: [f64; 7] = [0.0, 1.15, 0.0, -1.47, 0.0, -0.87, 1.57];

/// One HTTP/1.1 request written by hand (so Host is exactly what we say); answers status,
/// the header block (lower case) and the body as JSON (or a string).
async fn raw(
    addr: SocketAddr,
    method: &str,
    path: &str,
    headers: &[(&str, &str)],
) -> (u16, String, Value) {
    let mut s = tokio::net::TcpStream::connect(addr).await.expect("connect");
    let mut text = format!("{method} {path} HTTP/1.1\r\nConnection: close\r\n");
    for (k, v) in headers {
        text.push_str(&format!("{k}: {v}\r\n"));
    }
    text.push_str("\r\n");
    s.write_all(text.as_bytes()).await.expect("write");
    let mut out = Vec::new();
    let _ = tokio::time::timeout(Duration::from_secs(20), s.read_to_end(&mut out)).await;
    let out = String::from_utf8_lossy(&out).into_owned();
    let (head, body) = out.split_once("\r\n\r\n").unwrap_or((&out, ""));
    let status = head
        .split(' ')
        .nth(1)
        .and_then(|c| c.parse().ok())
        .unwrap_or(0);
    let body = serde_json::from_str(body).unwrap_or(Value::String(body.to_string()));
    (status, head.to_ascii_lowercase(), body)
}

fn assert_refused(status: u16, body: &Value, want: u16, code: &str, field: &str) {
    assert_eq!(status, want, "{body}");
    assert_eq!(body["error"]["code"], code, "{body}");
    assert_eq!(body["error"]["field"], field, "{body}");
    assert!(
        body["error"]["message"]
            .as_str()
            .is_some_and(|m| !m.is_empty())
    );
}

/// The WebSocket stream of `id` with `Origin: origin` (if any): Ok(first message) or the status.
async fn ws_with_origin(srv: &TestServer, id: &str, origin: Option<&str>) -> Result<Value, u16> {
    let mut req = srv.ws_url(id).into_client_request().expect("request");
    if let Some(o) = origin {
        req.headers_mut()
            .insert("origin", o.parse().expect("header"));
    }
    match tokio_tungstenite::connect_async(req).await {
        Ok((mut ws, _)) => {
            let msg = tokio::time::timeout(Duration::from_secs(20), ws.next())
                .await
                .expect("a message in time")
                .expect("open")
                .expect("message");
            match msg {
                Message::Text(t) => Ok(serde_json::from_str(&t).expect("json")),
                other => panic!("unexpected {other:?}"),
            }
        }
        Err(tungstenite::Error::Http(r)) => Err(r.status().as_u16()),
        Err(e) => panic!("connect: {e}"),
    }
}

#[tokio::test]
async fn a_foreign_host_is_refused_and_the_served_names_pass() {
    let srv = TestServer::start(Config {
        allow_hosts: vec!["arm.example".parse().unwrap()],
        ..Config::default()
    })
    .await;
    let port = srv.addr.port();
    let own = format!("127.0.0.1:{port}");
    for host in [
        own.clone(),
        format!("localhost:{port}"),
        "arm.example".into(),
        format!("arm.example:{port}"),
    ] {
        let (st, _, b) = raw(srv.addr, "GET", "/healthz", &[("Host", &host)]).await;
        assert_eq!(st, 200, "{host}: {b}");
    }
    // DNS rebinding: the page's name, our address.
    for (method, path) in [
        ("GET", "/healthz"),
        ("GET", "/api/v1/sessions"),
        ("GET", "/"),
        ("DELETE", "/api/v1/sessions/x"),
    ] {
        let (st, _, b) = raw(
            srv.addr,
            method,
            path,
            &[("Host", &format!("evil.example:{port}"))],
        )
        .await;
        assert_refused(st, &b, 421, "misdirected_request", "Host");
    }
    let (st, _, b) = raw(
        srv.addr,
        "GET",
        "/healthz",
        &[("Host", &format!("localhost:{}", port.wrapping_add(1)))],
    )
    .await;
    assert_refused(st, &b, 421, "misdirected_request", "Host");
    // Nonsense is a clear 421, never a panic.
    for host in ["", "[::1", "a:b:c", "h\u{7f}"] {
        let (st, _, b) = raw(srv.addr, "GET", "/healthz", &[("Host", host)]).await;
        assert!(st == 421 || st == 400, "{host:?}: {st} {b}");
    }
    // The WebSocket upgrade is checked the same way.
    let id = srv.create(scenario(), "lockstep").await;
    let path = format!("/api/v1/sessions/{id}/stream");
    let upgrade = [
        ("Host", "evil.example"),
        ("Upgrade", "websocket"),
        ("Connection", "Upgrade"),
        ("Sec-WebSocket-Version", "13"),
        ("Sec-WebSocket-Key", "dGhlIHNhbXBsZSBub25jZQ=="),
    ];
    let (st, _, b) = raw(srv.addr, "GET", &path, &upgrade).await;
    assert_refused(st, &b, 421, "misdirected_request", "Host");
    srv.stop().await;
}

/// `PUT …/joints` (a state change: measured joint angles) with `Origin: origin` (if any).
fn put_joints(srv: &TestServer, id: &str, origin: Option<&str>) -> reqwest::RequestBuilder {
    let rb = srv
        .client
        .put(srv.url(&format!("/api/v1/sessions/{id}/joints")))
        .json(&json!({"q": Q}));
    match origin {
        Some(o) => rb.header("origin", o),
        None => rb,
    }
}

#[tokio::test]
async fn a_foreign_origin_is_refused_on_upgrades_and_writes() {
    let srv = TestServer::start(Config {
        allow_origins: vec!["https://console.example".parse().unwrap()],
        ..Config::default()
    })
    .await;
    let id = srv.create(scenario(), "lockstep").await;
    let own = format!("http://{}", srv.addr);

    // A page on another site: refused on the socket and on a PUT.
    assert_eq!(
        ws_with_origin(&srv, &id, Some("http://evil.example")).await,
        Err(403)
    );
    let r = put_joints(&srv, &id, Some("http://evil.example"))
        .send()
        .await
        .unwrap();
    let st = r.status().as_u16();
    let b: Value = r.json().await.unwrap();
    assert_refused(st, &b, 403, "forbidden", "Origin");
    for (method, path) in [
        ("POST", "/api/v1/sessions"),
        ("DELETE", &*format!("/api/v1/sessions/{id}")),
        ("PATCH", &*format!("/api/v1/sessions/{id}/planner")),
    ] {
        let (st, _, b) = raw(
            srv.addr,
            method,
            path,
            &[
                ("Host", &srv.addr.to_string()),
                ("Origin", "http://evil.example"),
            ],
        )
        .await;
        assert_refused(st, &b, 403, "forbidden", "Origin");
    }
    // Same name, another port: another origin.
    let other_port = format!("http://127.0.0.1:{}", srv.addr.port().wrapping_add(1));
    let (st, _, b) = raw(
        srv.addr,
        "DELETE",
        &format!("/api/v1/sessions/{id}"),
        &[("Host", &srv.addr.to_string()), ("Origin", &other_port)],
    )
    .await;
    assert_refused(st, &b, 403, "forbidden", "Origin");
    let (st, _, b) = raw(
        srv.addr,
        "DELETE",
        &format!("/api/v1/sessions/{id}"),
        &[("Host", &srv.addr.to_string()), ("Origin", "null")],
    )
    .await;
    assert_refused(st, &b, 403, "forbidden", "Origin");

    // The server's own origin (the viewer), an allow-listed one, and none (curl, scripts).
    for origin in [Some(own.as_str()), Some("https://console.example"), None] {
        let hello = ws_with_origin(&srv, &id, origin)
            .await
            .expect("upgrade allowed");
        assert_eq!(hello["type"], "hello", "{origin:?}");
        let r = put_joints(&srv, &id, origin).send().await.unwrap();
        assert!(r.status().is_success(), "{origin:?}: {}", r.status());
    }
    // A cross-site GET is not checked (it changes nothing and the page cannot read it).
    let r = srv
        .client
        .get(srv.url("/api/v1/sessions"))
        .header("origin", "http://evil.example")
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    srv.stop().await;
}

/// What is sent, the Authorization header's bytes (if any), the field the 401 must name.
type Case = (&'static str, Option<Vec<u8>>, Option<&'static str>);

#[tokio::test]
async fn token_forms_and_the_401_challenge() {
    let srv = TestServer::start(Config {
        token: Some(TOKEN.into()),
        ..Config::default()
    })
    .await;
    let url = srv.url("/api/v1/sessions");
    // Every 401 names its scheme.
    let cases: [Case; 5] = [
        ("no token", None, None),
        (
            "wrong token",
            Some(b"Bearer nope".to_vec()),
            Some("Authorization"),
        ),
        (
            "wrong scheme",
            Some(format!("Basic {TOKEN}").into_bytes()),
            Some("Authorization"),
        ),
        ("empty", Some(b"Bearer".to_vec()), Some("Authorization")),
        (
            "not ASCII",
            Some(b"Bearer \xe9".to_vec()),
            Some("Authorization"),
        ),
    ];
    for (what, header, field) in cases {
        let mut rb = srv.client.get(&url);
        if let Some(h) = header {
            let value = reqwest::header::HeaderValue::from_bytes(&h).expect("header");
            rb = rb.header("authorization", value);
        }
        let r = rb.send().await.unwrap();
        assert_eq!(r.status(), 401, "{what}");
        let challenge = r
            .headers()
            .get("www-authenticate")
            .map(|v| v.to_str().unwrap().to_string());
        assert_eq!(
            challenge.as_deref(),
            Some("Bearer realm=\"nullspace\""),
            "{what}"
        );
        let b: Value = r.json().await.unwrap();
        assert_eq!(b["error"]["code"], "unauthorized", "{what}");
        assert_eq!(b["error"]["field"].as_str(), field, "{what}");
    }
    // The scheme in any case.
    for scheme in ["bearer", "BEARER", "Bearer", "bEaReR"] {
        let r = srv
            .client
            .get(&url)
            .header("authorization", format!("{scheme} {TOKEN}"))
            .send()
            .await
            .unwrap();
        assert_eq!(r.status(), 200, "{scheme}");
    }
    // A query token on a REST route is refused, even the right one, even with the header.
    let q = format!("{url}?token={}", percent_encode(TOKEN));
    for with_header in [false, true] {
        let mut rb = srv.client.get(&q);
        if with_header {
            rb = rb.bearer_auth(TOKEN);
        }
        let r = rb.send().await.unwrap();
        assert_eq!(r.status(), 401);
        assert!(r.headers().contains_key("www-authenticate"));
        let b: Value = r.json().await.unwrap();
        assert_eq!(b["error"]["field"], "token", "{b}");
    }
    // On the WebSocket, percent-encoded with reserved characters, it opens the stream.
    let id = srv.create(scenario(), "lockstep").await;
    let hello = ws_with_origin(&srv, &id, None)
        .await
        .expect("the socket opens");
    assert_eq!(hello["type"], "hello");
    // A wrong, a raw (unencoded, so cut at '&' and '#') and a missing token: 401.
    let base = format!("ws://{}/api/v1/sessions/{id}/stream", srv.addr);
    for url in [
        format!("{base}?token=nope"),
        format!("{base}?token={TOKEN}"),
        base.clone(),
    ] {
        match tokio_tungstenite::connect_async(url.as_str()).await {
            Err(tungstenite::Error::Http(r)) => {
                assert_eq!(r.status(), 401, "{url}");
                assert!(r.headers().contains_key("www-authenticate"), "{url}");
            }
            Err(e) => panic!("{url}: {e}"),
            Ok(_) => panic!("{url}: opened"),
        }
    }
    srv.stop().await;
}

/// Lines of a child's output, collected by a thread.
fn collect(r: impl Read + Send + 'static, into: Arc<Mutex<String>>) -> std::thread::JoinHandle<()> {
    std::thread::spawn(move || {
        for line in BufReader::new(r).lines().map_while(Result::ok) {
            if let Ok(mut s) = into.lock() {
                s.push_str(&line);
                s.push('\n');
            }
        }
    })
}

#[tokio::test]
async fn the_token_never_reaches_the_trace_log() {
    let mut child = Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args([
            "serve",
            "--addr",
            "127.0.0.1:0",
            "--no-demo",
            "--no-persist",
            "--token",
            TOKEN,
        ])
        .env_remove("NULLSPACE_TOKEN")
        .env("RUST_LOG", "trace")
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let log = Arc::new(Mutex::new(String::new()));
    let err = collect(child.stderr.take().expect("stderr"), log.clone());
    let out = collect(child.stdout.take().expect("stdout"), log.clone());
    let deadline = Instant::now() + Duration::from_secs(60);
    let addr: SocketAddr = loop {
        let found = log.lock().unwrap().lines().find_map(|l| {
            l.strip_prefix("nullspace listening on ")
                .and_then(|r| r.split(';').next())
                .and_then(|a| a.parse().ok())
        });
        if let Some(a) = found {
            break a;
        }
        assert!(
            Instant::now() < deadline,
            "no listening line: {}",
            log.lock().unwrap()
        );
        assert!(
            child.try_wait().expect("wait").is_none(),
            "exited: {}",
            log.lock().unwrap()
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    };
    let srv = TestServer::attach(addr, Some(TOKEN.into()));

    // The token in a header (both spellings of the scheme), in a refused REST query, and in the
    // WebSocket query that opens the stream.
    let (st, _) = srv.get("/api/v1/sessions").await;
    assert_eq!(st, 200);
    let r = srv
        .client
        .post(srv.url("/api/v1/sessions"))
        .header("authorization", format!("bearer {TOKEN}"))
        .json(&json!({"scenario": scenario(), "mode": "lockstep"}))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 201);
    let id = r.json::<Value>().await.unwrap()["id"]
        .as_str()
        .unwrap()
        .to_string();
    let r = srv
        .client
        .get(srv.url(&format!("/api/v1/sessions?token={}", percent_encode(TOKEN))))
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 401);
    let hello = ws_with_origin(&srv, &id, None)
        .await
        .expect("the socket opens");
    assert_eq!(hello["type"], "hello");

    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let deadline = Instant::now() + Duration::from_secs(30);
    while child.try_wait().expect("wait").is_none() {
        assert!(Instant::now() < deadline, "no shutdown within 30 s");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    let _ = (err.join(), out.join());
    let log = log.lock().unwrap().clone();
    // The test means something only if the log shows requests, their URIs and their headers.
    assert!(
        log.contains("/stream?token=[redacted]"),
        "the WebSocket URI is logged, redacted:\n{log}"
    );
    assert!(
        log.contains("/api/v1/sessions?token=[redacted]"),
        "the REST URI is logged, redacted"
    );
    assert!(log.contains("authorization"), "headers are logged at trace");
    assert!(
        log.contains("Sensitive"),
        "Authorization shows as Sensitive"
    );
    for form in [TOKEN.to_string(), percent_encode(TOKEN), "s3cr3t".into()] {
        assert!(!log.contains(&form), "{form:?} in the log:\n{log}");
    }
}

/// Reads until the server closes the connection (or `limit` passes); whether it closed.
async fn closed_within(stream: &mut tokio::net::TcpStream, limit: Duration) -> bool {
    let mut buf = [0u8; 1024];
    let deadline = tokio::time::Instant::now() + limit;
    loop {
        match tokio::time::timeout_at(deadline, stream.read(&mut buf)).await {
            Err(_) => return false,
            Ok(Ok(0)) | Ok(Err(_)) => return true,
            Ok(Ok(_)) => {}
        }
    }
}

#[tokio::test]
async fn a_client_that_never_finishes_its_headers_is_closed() {
    let srv = TestServer::start(Config::default()).await;
    let mut slow = tokio::net::TcpStream::connect(srv.addr).await.unwrap();
    slow.write_all(format!("GET /healthz HTTP/1.1\r\nHost: {}\r\n", srv.addr).as_bytes())
        .await
        .unwrap();
    let started = std::time::Instant::now();
    let limit = nullspace::server::listen::HEADER_READ_TIMEOUT + Duration::from_secs(5);
    assert!(
        closed_within(&mut slow, limit).await,
        "still open after {limit:?}"
    );
    assert!(started.elapsed() >= nullspace::server::listen::HEADER_READ_TIMEOUT / 2);
    // Meanwhile and after, others are answered.
    let ok = srv.client.get(srv.url("/healthz")).send().await.unwrap();
    assert_eq!(ok.status(), 200);
    srv.stop().await;
}

#[tokio::test]
async fn one_address_holds_at_most_its_connections() {
    let srv = TestServer::start(Config {
        max_connections_per_client: Some(3),
        ..Config::default()
    })
    .await;
    let mut held = Vec::new();
    for _ in 0..3 {
        held.push(tokio::net::TcpStream::connect(srv.addr).await.unwrap());
    }
    // The fourth is accepted by the kernel and closed by the server at once.
    let mut fourth = tokio::net::TcpStream::connect(srv.addr).await.unwrap();
    assert!(closed_within(&mut fourth, Duration::from_secs(5)).await);
    let metrics = metrics_over(&mut held[0], srv.addr).await;
    assert!(
        metrics.contains("nullspace_connections_refused_total"),
        "{metrics}"
    );
    // A place given back is taken again.
    drop(held.pop());
    tokio::time::sleep(Duration::from_millis(200)).await;
    let mut again = tokio::net::TcpStream::connect(srv.addr).await.unwrap();
    assert!(!closed_within(&mut again, Duration::from_millis(500)).await);
    drop((held, again));
    srv.stop().await;
}

/// `GET /metrics` over an open connection (the client's pool would open another).
async fn metrics_over(stream: &mut tokio::net::TcpStream, addr: SocketAddr) -> String {
    let request = format!("GET /metrics HTTP/1.1\r\nHost: {addr}\r\nConnection: close\r\n\r\n");
    stream.write_all(request.as_bytes()).await.unwrap();
    let mut text = String::new();
    stream.read_to_string(&mut text).await.unwrap();
    text
}

#[tokio::test]
async fn an_idle_keep_alive_connection_is_closed() {
    // The header-read timeout also runs while a kept-alive connection waits for its next
    // request: an idle connection is closed after it.
    let srv = TestServer::start(Config::default()).await;
    let mut idle = tokio::net::TcpStream::connect(srv.addr).await.unwrap();
    let request = format!("GET /healthz HTTP/1.1\r\nHost: {}\r\n\r\n", srv.addr);
    idle.write_all(request.as_bytes()).await.unwrap();
    let mut buf = [0u8; 1024];
    let n = idle.read(&mut buf).await.unwrap();
    assert!(buf[..n].starts_with(b"HTTP/1.1 200"));
    let started = std::time::Instant::now();
    let limit = nullspace::server::listen::HEADER_READ_TIMEOUT + Duration::from_secs(5);
    assert!(
        closed_within(&mut idle, limit).await,
        "still open after {limit:?}"
    );
    assert!(started.elapsed() >= nullspace::server::listen::HEADER_READ_TIMEOUT / 2);
    srv.stop().await;
}

/// The peak resident set of process `pid` so far (VmHWM), bytes.
#[cfg(target_os = "linux")]
fn peak_rss(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap();
    let line = status.lines().find(|l| l.starts_with("VmHWM:")).unwrap();
    let kib: u64 = line
        .split_whitespace()
        .nth(1)
        .and_then(|n| n.parse().ok())
        .unwrap();
    kib * 1024
}

#[cfg(target_os = "linux")]
#[tokio::test]
async fn a_simulate_of_100000_ticks_streams_in_flat_memory() {
    // The answer (~300 MB of JSON) is streamed in chunks with backpressure: the server's peak
    // resident set grows by a small part of it (it grew by more than the answer when the
    // answer was built in memory).
    let server = common::Binary::serve(&["--no-demo", "--no-persist"]);
    let pid = server.child.id();
    let srv = TestServer::attach(server.addr, None);
    let mut sc = scenario();
    sc["duration"] = json!(1.0);
    assert_eq!(srv.post("/api/v1/simulate", &sc).await.0, 200);
    let before = peak_rss(pid);
    sc["duration"] = json!(1000.0);
    let started = Instant::now();
    let mut r = srv
        .client
        .post(srv.url("/api/v1/simulate"))
        .json(&sc)
        .send()
        .await
        .unwrap();
    assert_eq!(r.status(), 200);
    let (mut bytes, mut tail) = (0usize, Vec::new());
    while let Some(chunk) = r.chunk().await.unwrap() {
        bytes += chunk.len();
        tail.extend_from_slice(&chunk);
        tail.drain(..tail.len().saturating_sub(4096));
    }
    let growth = peak_rss(pid).saturating_sub(before);
    eprintln!(
        "100000 ticks: {bytes} B answered in {:.1} s; peak RSS grew by {growth} B",
        started.elapsed().as_secs_f64()
    );
    assert!(bytes > 200 << 20, "{bytes} B");
    assert!(
        growth < (bytes / 20) as u64,
        "grew by {growth} B for {bytes} B"
    );
    let tail = String::from_utf8_lossy(&tail);
    assert!(
        tail.contains("],\"summary\":{") && tail.ends_with('}'),
        "{tail}"
    );
    assert!(tail.contains("\"steps\":100000"), "{tail}");
}

#[tokio::test]
async fn memory_budget_flag_sets_the_budget() {
    let server = common::Binary::serve(&["--no-demo", "--no-persist", "--memory-budget", "1"]);
    let srv = TestServer::attach(server.addr, None);
    let body = json!({"scenario": scenario(), "mode": "lockstep"});
    let (st, b) = srv.post("/api/v1/sessions", &body).await;
    assert_eq!(st, 507, "{b}");
    assert_eq!(b["error"]["memory"]["budget_bytes"], 1 << 20, "{b}");
    let metrics = srv
        .client
        .get(srv.url("/metrics"))
        .send()
        .await
        .unwrap()
        .text()
        .await
        .unwrap();
    assert!(
        metrics.contains("\nnullspace_memory_budget_bytes 1048576\n"),
        "{metrics}"
    );
    assert!(metrics.contains("\nnullspace_memory_refused_total 1\n"));
    assert!(metrics.contains("\nnullspace_memory_reserved_bytes 0\n"));
    for bad in ["0", "-1", "lots"] {
        let out = Command::new(env!("CARGO_BIN_EXE_nullspace"))
            .args(["serve", "--no-demo", "--no-persist", "--memory-budget", bad])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2), "{bad}: {out:?}");
    }
}
