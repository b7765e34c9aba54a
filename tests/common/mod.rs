//! A server on 127.0.0.1:0 in this process, and small client helpers.
#![allow(dead_code)]

use std::net::SocketAddr;

use nullspace::server::{self, AppState, Config};
use serde_json::{Value, json};
use tokio::sync::oneshot;

pub struct TestServer {
    pub addr: SocketAddr,
    pub client: reqwest::Client,
    pub token: Option<String>,
    stop: Option<oneshot::Sender<()>>,
    pub task: Option<tokio::task::JoinHandle<std::io::Result<()>>>,
}

impl TestServer {
    pub async fn start(config: Config) -> Self {
        let token = config.token.clone();
        let state = AppState::new(config).expect("state");
        let listener = tokio::net::TcpListener::bind("127.0.0.1:0")
            .await
            .expect("bind");
        let addr = listener.local_addr().expect("addr");
        let (tx, rx) = oneshot::channel();
        let task = tokio::spawn(server::run(listener, state, async move {
            let _ = rx.await;
        }));
        Self {
            addr,
            client: reqwest::Client::new(),
            token,
            stop: Some(tx),
            task: Some(task),
        }
    }

    /// A client of a server already listening on `addr` (e.g. the real binary).
    pub fn attach(addr: SocketAddr, token: Option<String>) -> Self {
        Self {
            addr,
            client: reqwest::Client::new(),
            token,
            stop: None,
            task: None,
        }
    }

    pub async fn plain() -> Self {
        Self::start(Config::default()).await
    }

    pub fn url(&self, path: &str) -> String {
        format!("http://{}{}", self.addr, path)
    }

    pub fn ws_url(&self, id: &str) -> String {
        match &self.token {
            Some(t) => format!(
                "ws://{}/api/v1/sessions/{id}/stream?token={}",
                self.addr,
                percent_encode(t)
            ),
            None => format!("ws://{}/api/v1/sessions/{id}/stream", self.addr),
        }
    }

    fn auth(&self, rb: reqwest::RequestBuilder) -> reqwest::RequestBuilder {
        match &self.token {
            Some(t) => rb.bearer_auth(t),
            None => rb,
        }
    }

    pub async fn send(
        &self,
        method: reqwest::Method,
        path: &str,
        body: Option<&Value>,
    ) -> (u16, Value) {
        let mut rb = self.auth(self.client.request(method, self.url(path)));
        if let Some(b) = body {
            rb = rb.json(b);
        }
        let r = rb.send().await.expect("request");
        let status = r.status().as_u16();
        let text = r.text().await.expect("body");
        let v = if text.is_empty() {
            Value::Null
        } else {
            serde_json::from_str(&text).unwrap_or(Value::String(text))
        };
        (status, v)
    }

    pub async fn get(&self, path: &str) -> (u16, Value) {
        self.send(reqwest::Method::GET, path, None).await
    }
    pub async fn post(&self, path: &str, body: &Value) -> (u16, Value) {
        self.send(reqwest::Method::POST, path, Some(body)).await
    }
    pub async fn put(&self, path: &str, body: &Value) -> (u16, Value) {
        self.send(reqwest::Method::PUT, path, Some(body)).await
    }
    pub async fn patch(&self, path: &str, body: &Value) -> (u16, Value) {
        self.send(reqwest::Method::PATCH, path, Some(body)).await
    }
    pub async fn delete(&self, path: &str) -> (u16, Value) {
        self.send(reqwest::Method::DELETE, path, None).await
    }

    /// Creates a session; answers its id.
    pub async fn create(&self, scenario: Value, mode: &str) -> String {
        let (s, v) = self
            .post(
                "/api/v1/sessions",
                &json!({"scenario": scenario, "mode": mode}),
            )
            .await;
        assert_eq!(s, 201, "{v}");
        v["id"].as_str().expect("id").to_string()
    }

    pub async fn stop(mut self) {
        if let Some(tx) = self.stop.take() {
            let _ = tx.send(());
        }
        if let Some(t) = self.task.take() {
            let _ = t.await;
        }
    }
}

/// `s` with every byte but RFC 3986's unreserved ones as `%XX` (what `encodeURIComponent` does,
/// and more).
pub fn percent_encode(s: &str) -> String {
    s.bytes()
        .map(|b| {
            if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
                (b as char).to_string()
            } else {
                format!("%{b:02X}")
            }
        })
        .collect()
}

/// A small scenario: the paper's arm, one sphere moving past, 1000 ticks.
pub fn scenario() -> Value {
    json!({
        "name": "test",
        "initial_joints": [0.0, 1.151917306316258, 0.0, -1.466076571675237, 0.0, -0.872664625997165, std::f64::consts::FRAC_PI_2],
        "target": {"pose": {"position": [0.68, 0.55, 5.6]}, "motion": {"type": "twist", "linear": [-0.01, 0.0, 0.0]}},
        "obstacles": [{
            "id": "ball",
            "primitives": [{"shape": {"type": "sphere", "radius": 0.5}}],
            "pose": {"position": [0.0, 4.1, 2.6]},
            "motion": {"type": "twist", "linear": [0.0, -0.035, 0.0]}
        }],
        "duration": 10.0
    })
}

pub fn example(name: &str) -> Value {
    let text = std::fs::read_to_string(format!(
        "{}/api/examples/{name}.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .expect("example");
    serde_json::from_str(&text).expect("json")
}

/// Runs `nullspace simulate FILE --out OUT --quiet`, asserts it succeeded, and returns the
/// run's summary.json.
pub fn simulate(file: &std::path::Path, out: &std::path::Path) -> Value {
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_nullspace"))
        .args([
            "simulate",
            file.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--quiet",
        ])
        .status()
        .unwrap();
    assert!(status.success(), "{}", file.display());
    serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap()
}

/// The real binary serving on 127.0.0.1:0 with `args`, and what it printed before listening.
pub struct Binary {
    pub child: std::process::Child,
    pub addr: SocketAddr,
    /// Standard-output lines up to and including the "listening" one.
    pub printed: Vec<String>,
}

impl Binary {
    /// Starts `nullspace serve --addr 127.0.0.1:0 ARGS`; panics if it exits before listening.
    pub fn serve(args: &[&str]) -> Self {
        Self::try_serve(args).unwrap_or_else(|out| panic!("the server exited: {out}"))
    }

    /// As [`Binary::serve`]; a server that exits first answers its stdout and stderr.
    pub fn try_serve(args: &[&str]) -> Result<Self, String> {
        Self::try_serve_binary(env!("CARGO_BIN_EXE_nullspace").as_ref(), args)
    }

    /// As [`Binary::serve`], with another build of the binary.
    pub fn serve_binary(binary: &std::path::Path, args: &[&str]) -> Self {
        Self::try_serve_binary(binary, args)
            .unwrap_or_else(|out| panic!("the server exited: {out}"))
    }

    fn try_serve_binary(binary: &std::path::Path, args: &[&str]) -> Result<Self, String> {
        use std::io::{BufRead, BufReader, Read};
        use std::process::{Command, Stdio};
        let mut child = Command::new(binary)
            .arg("serve")
            .args(["--addr", "127.0.0.1:0"])
            .args(args)
            .env_remove("NULLSPACE_TOKEN")
            .env("RUST_LOG", "warn")
            .env("NO_COLOR", "1")
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        let mut lines = BufReader::new(child.stdout.take().expect("stdout")).lines();
        let mut printed = Vec::new();
        loop {
            let Some(Ok(line)) = lines.next() else {
                let _ = child.wait();
                let mut err = String::new();
                let _ = child
                    .stderr
                    .take()
                    .expect("stderr")
                    .read_to_string(&mut err);
                return Err(format!("stdout {printed:?}, stderr {err}"));
            };
            printed.push(line.clone());
            if let Some(rest) = line.strip_prefix("nullspace listening on ") {
                let addr = rest.split(';').next().expect("address");
                let addr = addr.parse().expect("socket address");
                std::thread::spawn(move || for _ in lines {});
                return Ok(Self {
                    child,
                    addr,
                    printed,
                });
            }
        }
    }

    /// Standard error so far is not kept: take it (for the log lines) once the server stopped.
    pub fn stop(mut self) -> String {
        use std::io::Read;
        let _ = std::process::Command::new("kill")
            .args(["-TERM", &self.child.id().to_string()])
            .status();
        let mut err = String::new();
        if let Some(mut stderr) = self.child.stderr.take() {
            let _ = stderr.read_to_string(&mut err);
        }
        let status = self.child.wait().expect("wait");
        assert!(status.success(), "{status:?}: {err}");
        err
    }

    /// Ends it with SIGKILL.
    pub fn kill(self) {}
}

/// A server never outlives its test, whatever the test does (SIGKILL).
impl Drop for Binary {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
