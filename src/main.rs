//! The `nullspace` command line: parse, set up, call into the library.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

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
    /// Run a scenario; write trace.csv, trace.jsonl, summary.json and SVG figures into DIR.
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
    },
    /// Print the JSON Schema of scenarios (what api/scenario.schema.json holds).
    Schema,
}

fn simulate(file: &std::path::Path, out: &std::path::Path, compare: bool, quiet: bool) -> ExitCode {
    use std::io::IsTerminal;
    let text = match std::fs::read_to_string(file) {
        Ok(t) => t,
        Err(e) => {
            eprintln!("error: cannot read {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let scenario = match nullspace::sim::parse_scenario(&text) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("error: {}: {e}", file.display());
            return ExitCode::from(2);
        }
    };
    let options = nullspace::sim::output::RunOptions {
        compare,
        progress: !quiet && std::io::stderr().is_terminal(),
    };
    match nullspace::sim::output::simulate_to_dir(&scenario, out, options) {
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
                    match &b.first_contact {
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
        } => simulate(&file, &out, compare, quiet),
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
