//! The `swarmfind` command line.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use swarmfind::sim::Progress;
use swarmfind::{BackendKind, Error, RunOptions, Scenario};

#[derive(Parser)]
#[command(
    name = "swarmfind",
    version,
    about = "Swarm-finding formation control (Dang & Horn 2014) on rapier2d physics or an idealised integrator"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write trajectory.csv, metrics.csv, contacts.csv and summary.json.
    Run {
        /// The scenario file (TOML).
        scenario: PathBuf,
        /// `rapier` (rigid bodies, real collisions) or `ideal` (the paper's point masses).
        #[arg(long, default_value = "rapier")]
        backend: BackendKind,
        /// Output directory [default: out/<scenario file stem>-<backend>].
        #[arg(long)]
        out: Option<PathBuf>,
        /// Simulate this many seconds instead of the scenario's duration.
        #[arg(long)]
        duration: Option<f64>,
        /// End the run with exit code 1 at the first contact.
        #[arg(long)]
        require_no_contact: bool,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
        /// Then draw the figures into OUT/figures/ (as `swarmfind plot`).
        #[arg(long)]
        plot: bool,
        /// Then write OUT/replay.html (as `swarmfind replay`).
        #[arg(long)]
        replay: bool,
    },
    /// Draw the figures of a run (or `compare`) output directory into DIR/figures/ (SVG and PNG).
    Plot {
        /// The output directory of `swarmfind run` or `swarmfind compare`.
        dir: PathBuf,
    },
    /// Write DIR/replay.html: one self-contained page that animates the run.
    Replay {
        /// The output directory of `swarmfind run`.
        dir: PathBuf,
    },
    /// Validate a scenario without running it.
    Check {
        /// The scenario file (TOML).
        scenario: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            let code = e.downcast_ref::<Error>().map(Error::exit_code).unwrap_or(2);
            ExitCode::from(code as u8)
        }
    }
}

fn dispatch(command: Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Run {
            scenario,
            backend,
            out,
            duration,
            require_no_contact,
            quiet,
            plot,
            replay,
        } => {
            let s = load(&scenario, duration)?;
            let out = out.unwrap_or_else(|| default_out(&scenario, backend.name()));
            let code = run_one(&s, backend, &out, require_no_contact, quiet)?;
            if plot {
                report(swarmfind::plot::plot_dir(&out)?);
            }
            if replay {
                report(vec![swarmfind::replay::write_replay(&out)?]);
            }
            Ok(code)
        }
        Command::Plot { dir } => {
            report(swarmfind::plot::plot_dir(&dir)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay { dir } => {
            report(vec![swarmfind::replay::write_replay(&dir)?]);
            Ok(ExitCode::SUCCESS)
        }
        Command::Check { scenario } => {
            let s = load(&scenario, None)?;
            println!(
                "{}: ok: \"{}\", {} robots, {} obstacles, {} steps of {} s ({} substeps), records every {} s",
                scenario.display(),
                s.name,
                s.robots.len(),
                s.obstacles.len(),
                s.steps(),
                s.dt,
                s.substeps,
                s.record_every
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

/// Prints the files written, one a line.
fn report(files: Vec<PathBuf>) {
    for f in files {
        println!("wrote {}", f.display());
    }
}

fn load(path: &Path, duration: Option<f64>) -> anyhow::Result<Scenario> {
    let mut s = Scenario::from_file(path)?;
    for w in &s.warnings {
        eprintln!("warning: {}: {w}", path.display());
    }
    if let Some(d) = duration {
        if !(d.is_finite() && d > 0.0) {
            return Err(Error::Backend {
                backend: "cli".into(),
                message: format!("--duration must be a positive number of seconds, got {d}"),
            }
            .into());
        }
        s = s.with_duration(d);
    }
    Ok(s)
}

fn default_out(scenario: &Path, backend: &str) -> PathBuf {
    let stem = scenario
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "run".into());
    PathBuf::from("out").join(format!("{stem}-{backend}"))
}

/// A progress bar on a terminal, nothing elsewhere.
fn progress_bar(steps: u64, quiet: bool, label: &str) -> Option<ProgressBar> {
    if quiet || !std::io::stderr().is_terminal() {
        return None;
    }
    let bar = ProgressBar::new(steps);
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {msg} {per_sec} ETA {eta}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    bar.set_prefix(label.to_string());
    Some(bar)
}

fn run_one(
    s: &Scenario,
    backend: BackendKind,
    out: &Path,
    require_no_contact: bool,
    quiet: bool,
) -> anyhow::Result<ExitCode> {
    let bar = progress_bar(s.steps(), quiet, backend.name());
    let mut tick = |p: Progress| {
        if let Some(b) = &bar {
            b.set_position(p.step);
            b.set_message(format!("t = {:.0}/{:.0} s", p.t, s.duration));
        }
    };
    let outcome = swarmfind::run(
        s,
        backend,
        RunOptions {
            out_dir: Some(out),
            require_no_contact,
            progress: Some(&mut tick),
        },
    )?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let m = &outcome.summary;
    println!(
        "{}: {} on {}: {} steps in {:.2} s wall; all members at {}; min robot distance {}; contacts {}; status {}",
        out.display(),
        s.name,
        backend,
        m.steps,
        m.wall_seconds,
        m.all_members_time
            .map(|t| format!("{t} s"))
            .unwrap_or_else(|| "never".into()),
        m.min_robot_distance
            .map(|d| format!("{d:.3} m"))
            .unwrap_or_else(|| "-".into()),
        m.contacts,
        m.status
    );
    match outcome.failure {
        Some(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(e.exit_code() as u8))
        }
        None => Ok(ExitCode::SUCCESS),
    }
}
