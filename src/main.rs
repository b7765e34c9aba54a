//! The `nullspace` command line: parse, set up, call into the library.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Duration;

use clap::{Parser, Subcommand};
use nullspace::server;

#[derive(Parser)]
#[command(
    name = "nullspace",
    version,
    about = "Redundant-arm planning around moving obstacles"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate the planning core on probe cases (../shared/vectors schema); JSON on stdout.
    Probe {
        /// The probe file.
        file: PathBuf,
    },
    /// Run a scenario; write trace.csv, trace.jsonl, summary.json and SVG figures (states.svg:
    /// the arm and the obstacles at typical moments) into DIR.
    Simulate {
        /// The scenario file (JSON, see api/scenario.schema.json).
        file: PathBuf,
        /// Output directory (created if missing).
        #[arg(long)]
        out: PathBuf,
        /// Also run without avoidance (the paper's "traditional" planning) and draw both.
        #[arg(long)]
        compare: bool,
        /// No progress bar, no summary on stdout.
        #[arg(long)]
        quiet: bool,
        /// Also write each Frame's key_points and link_points (the arm's FK at q, more than half
        /// of a Frame's numbers) into trace.jsonl.
        #[arg(long)]
        arm_points: bool,
        /// Moments drawn in states.svg, seconds in [0, duration] (each at its nearest tick; at
        /// most 12). Default: the start, each obstacle's closest approach, the end.
        #[arg(long, value_name = "T1,T2,…", allow_negative_numbers = true)]
        states: Option<nullspace::sim::states::StateTimes>,
        /// Also record the run as MCAP into FILE: joint states (ROS 2 CDR), transforms and a 3-D
        /// scene (Foxglove), d̂, clearance, gain and safety (JSON); see docs/recordings.md.
        #[arg(long, value_name = "FILE")]
        mcap: Option<PathBuf>,
    },
    /// Print the JSON Schema of scenarios (what api/scenario.schema.json holds).
    Schema,
    /// Print the OpenAPI 3.1 document of the server (what api/openapi.json holds).
    Openapi,
    /// Run the planning server (REST + WebSocket + viewer); see docs/server.md.
    Serve(ServeArgs),
}

#[derive(clap::Args)]
struct ServeArgs {
    /// Address to listen on.
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: std::net::SocketAddr,
    /// Bearer token for /api (required when the address is not loopback).
    #[arg(long, env = "NULLSPACE_TOKEN", hide_env_values = true)]
    token: Option<String>,
    /// Directory of the session store.
    #[arg(long, default_value = "./data")]
    data: PathBuf,
    /// Keep sessions in memory only (no store).
    #[arg(long)]
    no_persist: bool,
    /// Do not start the demo session.
    #[arg(long)]
    no_demo: bool,
    /// The example a new demo session is made of (a name from `GET /api/v1/examples`). The demo
    /// restarts whenever it finishes; an existing session named "demo" is reused.
    #[arg(long, value_name = "EXAMPLE", default_value = "stress-crossing")]
    demo: String,
    /// The demo's realtime speed, (0, 100].
    #[arg(long, value_name = "X", default_value_t = 1.0, value_parser = parse_speed)]
    demo_speed: f64,
    /// Try to open the viewer in a browser (xdg-open; best effort).
    #[arg(long)]
    open: bool,
    /// Also answer to this Host name (NAME: any port; NAME:PORT: that port); repeatable. On a
    /// wildcard address (0.0.0.0, [::]) any Host is accepted until one is given. See docs/security.md.
    #[arg(long = "allow-host", value_name = "NAME[:PORT]")]
    allow_host: Vec<server::guard::AllowedHost>,
    /// Also accept WebSocket upgrades and state-changing requests from pages of this origin
    /// (scheme://host[:port]); repeatable. The server's own origin is always accepted.
    #[arg(long = "allow-origin", value_name = "URL")]
    allow_origin: Vec<server::guard::AllowedOrigin>,
    /// Connections one client address may hold open at once; the next is closed at accept.
    #[arg(long, value_name = "N", default_value_t = server::MAX_CONNECTIONS_PER_CLIENT,
          value_parser = clap::value_parser!(usize))]
    max_connections_per_client: usize,
    /// The memory the sessions may reserve, MiB: each reserves its estimate (from its
    /// scenario, its history counted full); a create beyond the budget is refused with 507.
    /// Default: half the machine's memory (MemTotal, or the cgroup's limit if lower). See
    /// docs/server.md "Memory budget".
    #[arg(long, value_name = "MIB", value_parser = clap::value_parser!(u64).range(1..=1 << 40))]
    memory_budget: Option<u64>,
    /// The oldest a frame may be, ms, when a WebSocket subscriber that keeps pace takes it; it
    /// sets how many frames may be on their way to one (more: more frames a second over a long
    /// round trip). Default: two periods of the session (one frame on its way). See
    /// docs/server.md.
    #[arg(long, value_name = "MS", value_parser = clap::value_parser!(u32).range(1..=60_000))]
    max_frame_age: Option<u32>,
    /// Also speak the Foxglove WebSocket protocol on this address (loopback only; e.g.
    /// 127.0.0.1:8765): one channel set per session, obstacle poses published back. Off by
    /// default. It checks no Host, Origin or token: see docs/foxglove.md.
    #[arg(long, value_name = "ADDR")]
    foxglove: Option<std::net::SocketAddr>,
}

fn serve(args: ServeArgs) -> ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info,tower_http=warn")),
        )
        .init();
    let token = args.token.filter(|t| !t.is_empty());
    if !args.addr.ip().is_loopback() && token.is_none() {
        eprintln!(
            "error: --addr {} is not loopback: a token is required (--token or NULLSPACE_TOKEN)",
            args.addr
        );
        return ExitCode::from(2);
    }
    if let Some(addr) = args.foxglove {
        if !cfg!(feature = "foxglove") {
            eprintln!(
                "error: --foxglove: this build has no Foxglove bridge (cargo feature `foxglove`)"
            );
            return ExitCode::from(2);
        }
        // The SDK's server checks no token, Host or Origin: keep it off the network.
        if !addr.ip().is_loopback() {
            eprintln!(
                "error: --foxglove {addr} is not loopback: the Foxglove port has no token; \
                 tunnel it (ssh -L) instead, see docs/foxglove.md"
            );
            return ExitCode::from(2);
        }
    }
    if !args.no_demo && server::routes::examples::example_text(&args.demo).is_none() {
        let names: Vec<String> = server::routes::examples::example_list()
            .into_iter()
            .map(|e| e.name)
            .collect();
        eprintln!(
            "error: --demo {:?}: no such example; one of: {}",
            args.demo,
            names.join(", ")
        );
        return ExitCode::from(2);
    }
    // The sessions' planning runs on a runtime of its own, one worker per core: the HTTP and
    // WebSocket side keeps its workers whatever the sessions compute.
    let runtimes = ["nullspace-io", "nullspace-plan"].map(|name| {
        tokio::runtime::Builder::new_multi_thread()
            .thread_name(name)
            .enable_all()
            .build()
    });
    let [runtime, planning] = match runtimes {
        [Ok(io), Ok(planning)] => [io, planning],
        [Err(e), _] | [_, Err(e)] => {
            eprintln!("error: tokio runtime: {e}");
            return ExitCode::from(1);
        }
    };
    let planning_handle = planning.handle().clone();
    let code = runtime.block_on(async move {
        let config = server::Config {
            planning: Some(planning_handle),
            token,
            data_dir: (!args.no_persist).then_some(args.data.clone()),
            limits: Default::default(),
            memory_budget: args.memory_budget.map(|mib| mib << 20),
            allow_hosts: args.allow_host,
            allow_origins: args.allow_origin,
            max_connections_per_client: Some(args.max_connections_per_client),
            max_frame_age: args.max_frame_age.map(|ms| Duration::from_millis(ms.into())),
        };
        let state = match server::AppState::new(config) {
            Ok(s) => s,
            Err(e) => {
                eprintln!("error: {}: {e}", args.data.display());
                return ExitCode::from(1);
            }
        };
        let listener = match tokio::net::TcpListener::bind(args.addr).await {
            Ok(l) => l,
            Err(e) => {
                eprintln!("error: cannot listen on {}: {e}", args.addr);
                return ExitCode::from(1);
            }
        };
        if state.quarantined() > 0 {
            println!(
                "warning: {} stored session(s) could not be read and were left in {} unread (see the log)",
                state.quarantined(),
                args.data.display()
            );
        }
        let local = listener.local_addr().unwrap_or(args.addr);
        let url = format!("http://{local}/");
        if !args.no_demo {
            let demo = server::Demo {
                example: args.demo.clone(),
                speed: args.demo_speed,
            };
            match state.start_demo(&demo).await {
                Ok(s) => {
                    tracing::info!(session = %s.id, example = %demo.example, "demo session");
                    println!(
                        "demo session {} ({}, realtime, restarts when it ends)",
                        s.id, demo.example
                    );
                }
                Err(e) => tracing::error!(error = %e, example = %demo.example, "demo session"),
            }
        }
        #[cfg(feature = "foxglove")]
        if let Some(addr) = args.foxglove {
            match server::foxglove::start(state.clone(), addr).await {
                Ok(local) => {
                    tracing::info!(addr = %local, "foxglove bridge listening");
                    println!("foxglove bridge on ws://{local} (Foxglove: Open connection → Foxglove WebSocket)");
                }
                Err(e) => {
                    eprintln!("error: {e}");
                    return ExitCode::from(1);
                }
            }
        }
        // Handlers first, then the announcement (a signal right after it must not be lost).
        let shutdown = server::shutdown_signal();
        println!("nullspace listening on {local}; viewer {url}  API docs {url}docs");
        tracing::info!(addr = %local, "listening");
        if args.open {
            open_in_browser(&url);
        }
        match server::run(listener, state, shutdown).await {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("error: {e}");
                ExitCode::from(1)
            }
        }
    });
    // The sessions stored their progress during the shutdown; what is left is idle.
    planning.shutdown_timeout(std::time::Duration::from_secs(5));
    code
}

/// A realtime speed for clap: a number the server's own check accepts.
fn parse_speed(text: &str) -> Result<f64, String> {
    let x: f64 = text.parse().map_err(|e| format!("{e}"))?;
    server::types::check_speed(x, "--demo-speed").map_err(|e| e.to_string())?;
    Ok(x)
}

/// Asks `xdg-open` to show `url`. Best effort: a failure (no browser, no desktop: xdg-open exits
/// 3) is one warning naming the URL, and a thread waits for the child, so it is reaped rather
/// than left a zombie for the server's lifetime.
fn open_in_browser(url: &str) {
    use std::process::{Command, Stdio};
    let warn = |why: String| tracing::warn!("could not open a browser ({why}); open {url}");
    let mut child = match Command::new("xdg-open")
        .arg(url)
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => return warn(format!("xdg-open: {e}")),
    };
    let url = url.to_string();
    let waiter = std::thread::Builder::new()
        .name("xdg-open".into())
        .spawn(move || match child.wait() {
            Ok(status) if status.success() => {}
            Ok(status) => {
                tracing::warn!("could not open a browser (xdg-open: {status}); open {url}")
            }
            Err(e) => tracing::warn!("could not open a browser (xdg-open: {e}); open {url}"),
        });
    if let Err(e) = waiter {
        warn(format!("cannot wait for xdg-open: {e}"));
    }
}

fn simulate(
    file: &std::path::Path,
    out: &std::path::Path,
    compare: bool,
    quiet: bool,
    arm_points: bool,
    states: Option<nullspace::sim::states::StateTimes>,
    mcap: Option<&std::path::Path>,
) -> ExitCode {
    use std::io::IsTerminal;
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let scenario = match nullspace::sim::parse_scenario_file(file, &text) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let states = states.unwrap_or_default();
    if let Err(e) = states.check(scenario.duration) {
        eprintln!("error: --states: {e}");
        return ExitCode::from(2);
    }
    let options = nullspace::sim::output::RunOptions {
        compare,
        progress: !quiet && std::io::stderr().is_terminal(),
        arm_points,
    };
    match nullspace::sim::output::simulate_to_dir_with(&scenario, out, options, &states, mcap) {
        Ok(summary) => {
            if !quiet {
                let s = &summary.run;
                println!(
                    "{}: {} steps in {:.2} s ({:.0} steps/s); wrote {}",
                    s.name,
                    s.steps,
                    s.wall_time_s,
                    s.steps_per_s,
                    out.display()
                );
                for (id, o) in s.obstacles.iter() {
                    println!(
                        "  {id}: min d_hat {:.3} at {:.2} s ({}), min clearance {:.4} m at {:.2} s ({})",
                        o.min_d_hat,
                        o.min_d_hat_t,
                        o.min_d_hat_point,
                        o.min_clearance,
                        o.min_clearance_t,
                        o.min_clearance_link
                    );
                }
                match &s.first_contact {
                    Some(c) => println!(
                        "  first contact at {:.2} s: {} / link {}",
                        c.t, c.obstacle, c.link
                    ),
                    None => println!("  no contact"),
                }
                if let Some(b) = &summary.no_avoidance {
                    match &b.summary.first_contact {
                        Some(c) => println!(
                            "  without avoidance: first contact at {:.2} s: {} / link {}",
                            c.t, c.obstacle, c.link
                        ),
                        None => println!("  without avoidance: no contact"),
                    }
                }
            }
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(1)
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match cli.command {
        Command::Simulate {
            file,
            out,
            compare,
            quiet,
            arm_points,
            states,
            mcap,
        } => simulate(
            &file,
            &out,
            compare,
            quiet,
            arm_points,
            states,
            mcap.as_deref(),
        ),
        Command::Openapi => {
            print!("{}", nullspace::server::openapi::spec_json());
            ExitCode::SUCCESS
        }
        Command::Serve(args) => serve(args),
        Command::Schema => {
            print!("{}", nullspace::sim::scenario_schema_json());
            ExitCode::SUCCESS
        }
        Command::Probe { file } => {
            let text = match std::fs::read_to_string(&file) {
                Ok(t) => t,
                Err(e) => {
                    eprintln!("error: cannot read {}: {e}", file.display());
                    return ExitCode::from(2);
                }
            };
            match nullspace::probe::probe(&text) {
                Ok(out) => {
                    println!("{out}");
                    ExitCode::SUCCESS
                }
                Err(e) => {
                    eprintln!("error: {}: {e}", file.display());
                    ExitCode::from(2)
                }
            }
        }
    }
}
