//! The `swarmfind` command line, as a library: [`main_with`] runs it with a
//! registry of the caller's, so that a crate of the user's gets a `swarmfind`
//! binary of its own whose commands take its controllers and metrics by name
//! (`examples/my-swarmfind`; docs/EXTENDING.md).
#![warn(missing_docs)]

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use swarmfind::backend::BackendKind;
use swarmfind::registry::Registry;
use swarmfind::scenario::Scenario;
use swarmfind::sim::Progress;
use swarmfind::sim::Run;
use swarmfind::{Error, StopReason};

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

/// What `run` and `compare` share.
#[derive(Args)]
struct SimArgs {
    /// The scenario file (TOML).
    scenario: PathBuf,
    /// Output directory [default: out/<scenario file stem>-<backend or "compare">].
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
    /// Threads within the run (sensing, controller, ideal integrator; rapier's own
    /// step stays on one): outputs are the same to the byte for any number.
    #[arg(long, default_value_t = std::num::NonZeroUsize::MIN)]
    threads: std::num::NonZeroUsize,
    /// Record the run as `csv` or `parquet` (trajectory and metrics), `mcap` (one
    /// run.mcap for Foxglove in their place) or a registered sink, overriding
    /// the scenario's `record_format` [default: the scenario's, else csv].
    #[arg(long, value_name = "csv|parquet|mcap", value_parser = record_format)]
    record_format: Option<swarmfind::scenario::RecordFormat>,
}

#[derive(Subcommand)]
enum Command {
    /// Run a scenario and write trajectory.csv, metrics.csv (or .parquet, or run.mcap), contacts.csv and summary.json.
    Run {
        #[command(flatten)]
        sim: SimArgs,
        /// `rapier` (rigid bodies, real collisions) or `ideal` (the paper's point masses).
        #[arg(long, default_value = "rapier")]
        backend: BackendKind,
        /// Then draw the figures into OUT/figures/ (as `swarmfind plot`).
        #[arg(long)]
        plot: bool,
        /// Then write OUT/replay.html (as `swarmfind replay`).
        #[arg(long)]
        replay: bool,
        /// Write OUT/checkpoint (atomically) every S simulated seconds, from which
        /// `swarmfind resume OUT` continues the run (CSV and Parquet records). A run
        /// stopped by SIGTERM or SIGINT writes one anyway, and exits with code 75.
        #[arg(long, value_name = "S")]
        checkpoint_every: Option<f64>,
    },
    /// Continue a run from its checkpoint (DIR/checkpoint, from `run --checkpoint-every`):
    /// its output files end up byte for byte as those of the run that was never stopped.
    Resume {
        /// The output directory of the run.
        dir: PathBuf,
        /// Run until this simulated time [default: the duration of the run that wrote
        /// the checkpoint, or the scenario file's if that run had reached it].
        #[arg(long, value_name = "S")]
        duration: Option<f64>,
        /// The scenario file, if not where the checkpoint says it was (it must be
        /// the scenario the run was started from).
        #[arg(long, value_name = "FILE")]
        scenario: Option<PathBuf>,
        /// Write DIR/checkpoint every S simulated seconds [default: as the run that wrote it].
        #[arg(long, value_name = "S")]
        checkpoint_every: Option<f64>,
        /// Threads within the run: outputs are the same to the byte for any number.
        #[arg(long, default_value_t = std::num::NonZeroUsize::MIN)]
        threads: std::num::NonZeroUsize,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Draw the figures of a run, `compare` or sweep output directory into DIR/figures/ (SVG and PNG).
    ///
    /// For a whole sweep (from `swarmfind sweep` unsharded, or `swarmfind merge`): one figure
    /// per grid key, each metric against the key's values (mean and min to max over the runs).
    Plot {
        /// The output directory of `swarmfind run`, `compare`, `sweep` or `merge` (a lone shard is refused: merge first).
        dir: PathBuf,
    },
    /// Write DIR/replay.html: one self-contained page that animates the run.
    Replay {
        /// The output directory of `swarmfind run`.
        dir: PathBuf,
    },
    /// Write a run as an animation: an animated GIF, or an MP4 through ffmpeg
    /// (which must be installed), its recorded frames in one fixed view.
    Video {
        /// The output directory of `swarmfind run`.
        dir: PathBuf,
        /// The file to write: NAME.gif or NAME.mp4.
        #[arg(long)]
        out: PathBuf,
        /// Frames per second.
        #[arg(long, default_value_t = 20, value_parser = clap::value_parser!(u32).range(1..=100))]
        fps: u32,
        /// Width in pixels.
        #[arg(long, default_value_t = 640, value_parser = clap::value_parser!(u32).range(16..=4096))]
        width: u32,
        /// Height in pixels.
        #[arg(long, default_value_t = 480, value_parser = clap::value_parser!(u32).range(16..=4096))]
        height: u32,
        /// The most frames drawn: the recorded instants are thinned evenly to at most this many.
        #[arg(long, default_value_t = 600, value_parser = clap::value_parser!(u64).range(1..=100_000))]
        max_frames: u64,
    },
    /// Run a scenario on both backends side by side and report how far they diverge
    /// (OUT holds rapier/, ideal/ and compare.json; default out/<scenario file stem>-compare).
    Compare {
        #[command(flatten)]
        sim: SimArgs,
    },
    /// Validate a scenario without running it.
    Check {
        /// The scenario file (TOML).
        scenario: PathBuf,
    },
    /// Run a sweep (grid x seeds) and write DIR/sweep.csv; resumes an interrupted sweep in DIR.
    Sweep {
        /// The sweep file (TOML; see docs/SWEEPS.md).
        sweep: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Run only shard K of N: the run ids with id % N == K - 1.
        #[arg(long, value_name = "K/N")]
        shard: Option<swarmfind::sweep::Shard>,
        /// Runs at once [default: the number of cores].
        #[arg(long, value_name = "J")]
        jobs: Option<std::num::NonZeroUsize>,
        /// Keep every run's full outputs (trajectory.csv, ...) in DIR/runs/<id>/, not only summary.json.
        #[arg(long)]
        keep_runs: bool,
        /// Backend for every run, overriding the sweep file's `backend` [default: rapier].
        #[arg(long)]
        backend: Option<BackendKind>,
        /// Take on more than 100000 runs in this call (without it such a sweep is refused at once).
        #[arg(long)]
        allow_large: bool,
        /// Every run writes DIR/runs/<id>/checkpoint every S simulated seconds, so that
        /// a sweep killed outright resumes its runs in flight (on SIGTERM or SIGINT they
        /// write one anyway, and the sweep exits with code 75).
        #[arg(long, value_name = "S")]
        checkpoint_every: Option<f64>,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Search a box of scenario values with an optimiser (CMA-ES with restarts) for the run
    /// with the smallest gap between two bodies; write DIR/worst.toml, falsify.json,
    /// history.csv and DIR/figures/. Exit code 1 when a contact was found, 0 when none.
    Falsify {
        /// The falsification file (TOML; see docs/FALSIFY.md).
        file: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// Runs at once [default: the number of cores]; the result is the same for any number.
        #[arg(long, value_name = "J")]
        jobs: Option<std::num::NonZeroUsize>,
        /// Backend for every run, overriding the file's `backend` [default: rapier].
        #[arg(long)]
        backend: Option<BackendKind>,
        /// Spend the whole budget even after a contact (without it a contact ends the search).
        #[arg(long)]
        full: bool,
        /// Also draw the same budget uniformly at random, for the convergence figure.
        #[arg(long)]
        compare_random: bool,
        /// Leave a found contact as found (without it, it is shrunk toward the base values).
        #[arg(long)]
        no_shrink: bool,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Run the paper's three scenarios on both backends (and variants) and write the
    /// reproduction report (docs/reports/REPRODUCTION.md) with its figures.
    #[cfg(feature = "studies")]
    Reproduce {
        /// Directory for the report's figures.
        #[arg(long, value_name = "DIR", default_value = "docs/reports/reproduction")]
        out: PathBuf,
        /// The report [default: REPRODUCTION.md beside DIR].
        #[arg(long, value_name = "FILE")]
        report: Option<PathBuf>,
        /// Where the paper's scenario files are.
        #[arg(long, value_name = "DIR", default_value = "scenarios")]
        scenarios: PathBuf,
        /// Where the base runs write their output files (plotted for the figures).
        #[arg(long, value_name = "DIR", default_value = "out/reproduce")]
        runs: PathBuf,
        /// Do not list the runs on stderr as they finish.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Run the paper's three scenarios and the flocking scenario under both built-in
    /// controllers (and Olfati-Saber at the paper's scale) on both backends, and write
    /// the side-by-side report (docs/reports/CONTROLLERS.md).
    #[cfg(feature = "studies")]
    Controllers {
        /// The report.
        #[arg(long, value_name = "FILE", default_value = "docs/reports/CONTROLLERS.md")]
        out: PathBuf,
        /// Where the scenario files are.
        #[arg(long, value_name = "DIR", default_value = "scenarios")]
        scenarios: PathBuf,
        /// Runs at once [default: the number of cores].
        #[arg(long, value_name = "J")]
        jobs: Option<std::num::NonZeroUsize>,
        /// Do not list the runs on stderr as they finish.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Run the paper's three scenarios on unicycle robots (both controllers, hand
    /// distances 0.5, 1 and 2 m) beside point masses, on the ideal backend, and
    /// rewrite the generated section of docs/reports/WHEELED.md.
    #[cfg(feature = "studies")]
    Wheeled {
        /// The document.
        #[arg(long, value_name = "FILE", default_value = "docs/reports/WHEELED.md")]
        doc: PathBuf,
        /// Where the scenario files are.
        #[arg(long, value_name = "DIR", default_value = "scenarios")]
        scenarios: PathBuf,
        /// Runs at once [default: the number of cores].
        #[arg(long, value_name = "J")]
        jobs: Option<std::num::NonZeroUsize>,
        /// Do not list the runs on stderr as they finish.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Run the paper's three scenarios and the no-contact test's random scenarios
    /// under each imperfection (docs/MODEL.md, "Imperfect robots"), under the paper's
    /// controller and Olfati-Saber's, and write the robustness report
    /// (docs/reports/ROBUSTNESS.md) and its figures (docs/reports/robustness/).
    #[cfg(feature = "studies")]
    Robustness {
        /// The report; the figures go to `robustness/` beside it.
        #[arg(long, value_name = "FILE", default_value = "docs/reports/ROBUSTNESS.md")]
        report: PathBuf,
        /// Where the paper's scenario files are.
        #[arg(long, value_name = "DIR", default_value = "scenarios")]
        scenarios: PathBuf,
        /// Random scenarios per setting (the committed report's number by default).
        #[arg(long, value_name = "N", default_value_t = swarmfind_studies::robustness::REGIME_SEEDS,
              value_parser = clap::value_parser!(u64).range(1..))]
        seeds: u64,
        /// Recompute only the rows of one scan (the studies' golden test compares them with
        /// the committed report); no figures.
        #[arg(long)]
        subset: bool,
        /// Do not list the runs on stderr as they finish.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Search the paper's three scenarios and a scenario of the no-contact test's regime
    /// under each imperfection, the time step and the initial jitter with the optimiser
    /// of `falsify` and with random sampling at the same budget, and write the report
    /// (docs/reports/FALSIFICATION.md) and its counterexamples (docs/reports/falsification/).
    #[cfg(feature = "studies")]
    Falsification {
        /// The report; the counterexamples go to `falsification/` beside it.
        #[arg(long, value_name = "FILE", default_value = "docs/reports/FALSIFICATION.md")]
        report: PathBuf,
        /// Where the paper's scenario files are.
        #[arg(long, value_name = "DIR", default_value = "scenarios")]
        scenarios: PathBuf,
        /// Only the regime scenario's rows (the studies' golden test compares them with the
        /// committed report); no counterexample files.
        #[arg(long)]
        subset: bool,
        /// Runs at once [default: the number of cores].
        #[arg(long, value_name = "J")]
        jobs: Option<std::num::NonZeroUsize>,
        /// Do not list the searches on stderr as they finish.
        #[arg(long, short)]
        quiet: bool,
    },
    /// Join the shard directories of one sweep into OUT/sweep.csv, as an unsharded sweep writes it.
    Merge {
        /// Output directory.
        out: PathBuf,
        /// The shard directories (each from `swarmfind sweep --shard K/N`).
        #[arg(required = true, value_name = "DIR")]
        dirs: Vec<PathBuf>,
    },
}

/// Installs `registry` ([`Registry::install`]), then runs the command line on
/// the process's arguments and returns its exit code: what the `swarmfind`
/// binary's `main` does with [`Registry::new`], the built-ins alone.
pub fn main_with(registry: Registry) -> ExitCode {
    // Before the arguments are parsed: `--record-format` takes the registered sinks.
    if let Err(e) = registry.install() {
        eprintln!("error: {e}");
        return ExitCode::from(e.exit_code() as u8);
    }
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {}", causes(&e));
            let code = e.downcast_ref::<Error>().map(Error::exit_code).unwrap_or(2);
            ExitCode::from(code as u8)
        }
    }
}

/// The error and its causes, as `{:#}` gives them, but each once: the
/// library's errors name their cause in their own message (`x.toml: cannot
/// read: <why>`) and hold it as their source too.
fn causes(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let cause = cause.to_string();
        if text.contains(&cause) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&cause);
    }
    text
}

fn dispatch(command: Command) -> anyhow::Result<ExitCode> {
    match command {
        Command::Run {
            sim,
            backend,
            plot,
            replay,
            checkpoint_every,
        } => {
            let s = load_sim(&sim)?;
            let out = sim
                .out
                .clone()
                .unwrap_or_else(|| default_out(&sim.scenario, backend.name()));
            let opts = RunOptions {
                quiet: sim.quiet,
                require_no_contact: sim.require_no_contact,
                threads: sim.threads.get(),
                checkpoint_every,
            };
            let code = run_one(&s, backend, &out, &opts, None)?;
            if plot {
                report(swarmfind::plot::plot_dir(&out)?);
            }
            if replay {
                report(vec![swarmfind::replay::write_replay(&out)?]);
            }
            Ok(code)
        }
        Command::Resume {
            dir,
            duration,
            scenario,
            checkpoint_every,
            threads,
            quiet,
        } => resume(
            &dir,
            duration,
            scenario.as_deref(),
            checkpoint_every,
            threads.get(),
            quiet,
        ),
        Command::Plot { dir } => {
            report(swarmfind::plot::plot_dir(&dir)?);
            Ok(ExitCode::SUCCESS)
        }
        Command::Replay { dir } => {
            report(vec![swarmfind::replay::write_replay(&dir)?]);
            Ok(ExitCode::SUCCESS)
        }
        Command::Video {
            dir,
            out,
            fps,
            width,
            height,
            max_frames,
        } => {
            let opts = swarmfind::plot::video::VideoOptions {
                size: (width, height),
                fps,
                max_frames: max_frames as usize,
            };
            video(&dir, &out, opts)
        }
        Command::Compare { sim } => {
            let s = load_sim(&sim)?;
            let out = sim.out.clone().unwrap_or_else(|| default_out(&sim.scenario, "compare"));
            compare(&s, &out, &sim)
        }
        Command::Check { scenario } => {
            let s = load(&scenario, None)?;
            let controller = s.controller();
            let ranges = controller.ranges();
            println!(
                "{}: ok: \"{}\", {} robots, {} obstacles, {} steps of {} s ({} substeps), records every {} s; \
                 controller {} (desired distance {} m, senses robots within {} m and obstacles within {} m)",
                scenario.display(),
                s.name,
                s.robots.len(),
                s.obstacles.len(),
                s.steps(),
                s.dt,
                s.substeps,
                s.record_every,
                controller.name(),
                controller.desired_distance().map_or("-".to_string(), |d| d.to_string()),
                ranges.robots,
                ranges.obstacles
            );
            Ok(ExitCode::SUCCESS)
        }
        Command::Sweep {
            sweep,
            out,
            shard,
            jobs,
            keep_runs,
            backend,
            allow_large,
            checkpoint_every,
            quiet,
        } => run_sweep(
            &sweep,
            &out,
            shard,
            jobs.map(|j| j.get()),
            keep_runs,
            backend,
            allow_large,
            checkpoint_every,
            quiet,
        ),
        Command::Falsify {
            file,
            out,
            jobs,
            backend,
            full,
            compare_random,
            no_shrink,
            quiet,
        } => falsify(
            &file,
            &out,
            &swarmfind::falsify::SearchOptions {
                backend,
                jobs: jobs.map(|j| j.get()),
                full,
                compare_random,
                no_shrink,
                progress: None,
            },
            quiet,
        ),
        #[cfg(feature = "studies")]
        Command::Reproduce {
            out,
            report: file,
            scenarios,
            runs,
            quiet,
        } => {
            let file = file.unwrap_or_else(|| {
                out.parent()
                    .map(|p| p.join("REPRODUCTION.md"))
                    .unwrap_or_else(|| PathBuf::from("REPRODUCTION.md"))
            });
            let tell = |line: &str| eprintln!("ran {line}");
            let written = swarmfind_studies::reproduce::write(&swarmfind_studies::reproduce::Options {
                scenarios: &scenarios,
                report: &file,
                figures: &out,
                runs: &runs,
                progress: if quiet { None } else { Some(&tell) },
            })?;
            report(written.figures);
            report(vec![written.report]);
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "studies")]
        Command::Controllers {
            out,
            scenarios,
            jobs,
            quiet,
        } => {
            let jobs = jobs
                .map(|j| j.get())
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let tell = |line: &str| eprintln!("ran {line}");
            let written =
                swarmfind_studies::controllers_report::write(&swarmfind_studies::controllers_report::Options {
                    scenarios: &scenarios,
                    report: &out,
                    jobs,
                    progress: if quiet { None } else { Some(&tell) },
                })?;
            report(vec![written]);
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "studies")]
        Command::Wheeled {
            doc,
            scenarios,
            jobs,
            quiet,
        } => {
            let jobs = jobs
                .map(|j| j.get())
                .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            let tell = |line: &str| eprintln!("ran {line}");
            swarmfind_studies::wheeled_report::write(&swarmfind_studies::wheeled_report::Options {
                scenarios: &scenarios,
                doc: &doc,
                jobs,
                progress: if quiet { None } else { Some(&tell) },
            })?;
            report(vec![doc]);
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "studies")]
        Command::Robustness {
            report: file,
            scenarios,
            seeds,
            subset,
            quiet,
        } => {
            let tell = |line: &str| eprintln!("ran {line}");
            swarmfind_studies::robustness::write(&swarmfind_studies::robustness::Options {
                scenarios: &scenarios,
                report: &file,
                regime_seeds: seeds,
                subset,
                progress: if quiet { None } else { Some(&tell) },
            })?;
            report(vec![file]);
            Ok(ExitCode::SUCCESS)
        }
        #[cfg(feature = "studies")]
        Command::Falsification {
            report: file,
            scenarios,
            subset,
            jobs,
            quiet,
        } => {
            let tell = |line: &str| eprintln!("searched {line}");
            swarmfind_studies::falsification_report::write(&swarmfind_studies::falsification_report::Options {
                scenarios: &scenarios,
                report: &file,
                subset,
                jobs: jobs.map(|j| j.get()),
                progress: if quiet { None } else { Some(&tell) },
            })?;
            report(vec![file]);
            Ok(ExitCode::SUCCESS)
        }
        Command::Merge { out, dirs } => {
            let r = swarmfind::sweep::merge(&out, &dirs)?;
            let failed = r.table.rows.iter().filter(|row| !row.is_ok()).count();
            println!(
                "{}: merged {} shards of sweep {}: {} runs ({failed} not ok) in {}",
                out.display(),
                r.shards,
                r.fingerprint,
                r.table.rows.len(),
                out.join("sweep.csv").display()
            );
            Ok(ExitCode::SUCCESS)
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn run_sweep(
    file: &Path,
    out: &Path,
    shard: Option<swarmfind::sweep::Shard>,
    jobs: Option<usize>,
    keep_runs: bool,
    backend: Option<BackendKind>,
    allow_large: bool,
    checkpoint_every: Option<f64>,
    quiet: bool,
) -> anyhow::Result<ExitCode> {
    use swarmfind::sweep::{SweepOptions, SweepProgress, limits};
    if let Some(s) = checkpoint_every
        && !(s.is_finite() && s > 0.0)
    {
        anyhow::bail!(Error::checkpoint(
            out.join("runs"),
            format!("--checkpoint-every must be a positive number of seconds, got {s}")
        ));
    }
    let signals = Signals::catch()?;
    let sweep = swarmfind::sweep::Sweep::from_file(file)?;
    limits::check_size(&sweep, shard, allow_large)?;
    let total = limits::shard_len(sweep.len(), shard);
    let label = match shard {
        Some(s) => format!("sweep {s}"),
        None => "sweep".to_string(),
    };
    let bar = progress_bar(total as u64, quiet, &label);
    let tick = |p: SweepProgress| {
        if let Some(b) = &bar {
            b.set_position(p.done as u64);
            b.set_message(format!(
                "{}/{} runs (ran {}, done before {}, not ok {})",
                p.done, p.total, p.executed, p.skipped, p.failed
            ));
        }
    };
    let report = swarmfind::sweep::run(
        &sweep,
        SweepOptions {
            out_dir: out,
            shard,
            jobs,
            keep_runs,
            backend,
            allow_large,
            progress: Some(&tick),
            checkpoint_every,
            interrupt: Some(&signals.raised),
        },
    );
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let report = report?;
    println!(
        "{}: {} of sweep {} on {}: {} runs: ran {} (resumed {}), done before {}, not ok {}; table {}",
        out.display(),
        report
            .shard
            .map(|s| format!("shard {s}"))
            .unwrap_or_else(|| "all".into()),
        report.fingerprint,
        report.backend,
        report.table.rows.len(),
        report.executed,
        report.resumed,
        report.skipped,
        report.failed,
        out.join("sweep.csv").display()
    );
    Ok(ExitCode::SUCCESS)
}

fn falsify(file: &Path, out: &Path, opts: &swarmfind::falsify::SearchOptions, quiet: bool) -> anyhow::Result<ExitCode> {
    use swarmfind::falsify::{FalsifyProgress, Phase};
    let f = swarmfind::falsify::Falsification::from_file(file)?;
    let bar = progress_bar(f.budget as u64, quiet, "falsify");
    let tick = |p: FalsifyProgress| {
        if let Some(b) = &bar {
            b.set_length(p.total as u64);
            b.set_position(p.done as u64);
            b.set_prefix(p.phase.name());
            b.set_message(format!(
                "{}/{} runs, smallest {} {:.3} m",
                p.done, p.total, f.objective, p.best
            ));
        }
    };
    let found = swarmfind::falsify::search(
        &f,
        &swarmfind::falsify::SearchOptions {
            progress: Some(&tick),
            ..*opts
        },
    )?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut files = swarmfind::falsify::write(&f, &found, out)?;
    files.extend(swarmfind::plot::plot_falsify(out)?);
    report(files);
    let e = found.counterexample();
    let random = found
        .random_worst
        .as_ref()
        .map(|r| {
            format!(
                "; random sampling's smallest {:.6} m in {} runs",
                r.objective,
                found.runs(Phase::Random)
            )
        })
        .unwrap_or_default();
    println!(
        "{}: {} on {}: smallest {} {:.6} m in {} runs of the optimiser{random}; {}",
        out.display(),
        file.display(),
        found.backend,
        f.objective,
        found.worst.objective,
        found.runs(Phase::Optimiser),
        if found.contact() {
            format!(
                "a contact: {} ({} = {:.6} m after {} shrink runs)",
                out.join(if found.shrunk.is_some() {
                    "shrunk.toml"
                } else {
                    "worst.toml"
                })
                .display(),
                f.objective,
                e.objective,
                found.runs(Phase::Shrink)
            )
        } else {
            "no contact within the budget".to_string()
        }
    );
    Ok(if found.contact() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// Prints the files written, one a line.
/// `swarmfind video`: a GIF by the library, an MP4 by piping raw frames to ffmpeg.
fn video(dir: &Path, out: &Path, opts: swarmfind::plot::video::VideoOptions) -> anyhow::Result<ExitCode> {
    use swarmfind::plot::video;
    let ext = out.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase);
    if !matches!(ext.as_deref(), Some("gif" | "mp4")) {
        anyhow::bail!("--out {}: the file must end in .gif or .mp4", out.display());
    }
    let run = swarmfind::record::RunOutput::read(dir)?;
    let frames = if ext.as_deref() == Some("gif") {
        video::write_gif(&run, out, opts)?
    } else {
        mp4(&run, out, opts)?
    };
    println!("wrote {} ({frames} frames at {} fps)", out.display(), opts.fps);
    Ok(ExitCode::SUCCESS)
}

/// Pipes the frames to `ffmpeg`, which writes a temporary file beside `out`;
/// that is renamed onto `out` only once ffmpeg has succeeded.
fn mp4(
    run: &swarmfind::record::RunOutput,
    out: &Path,
    opts: swarmfind::plot::video::VideoOptions,
) -> anyhow::Result<usize> {
    use std::io::Write;
    use std::process::{Command, Stdio};
    let name = out
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let tmp = out.with_file_name(format!(".{name}.tmp.{}.mp4", std::process::id()));
    let (w, h) = opts.size;
    let mut child = match Command::new("ffmpeg")
        .args(["-loglevel", "error", "-y", "-f", "rawvideo", "-pix_fmt", "rgb24"])
        .args(["-s", &format!("{w}x{h}"), "-r", &opts.fps.to_string(), "-i", "-"])
        .args(["-pix_fmt", "yuv420p", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"])
        .arg(&tmp)
        .stdin(Stdio::piped())
        .spawn()
    {
        Ok(c) => c,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            anyhow::bail!(
                "--out {}: an MP4 needs ffmpeg, which is not installed (apt-get install ffmpeg); write a .gif instead",
                out.display()
            );
        }
        Err(e) => return Err(anyhow::anyhow!("cannot start ffmpeg: {e}")),
    };
    let mut stdin = child.stdin.take().expect("stdin was piped");
    let drawn = swarmfind::plot::video::draw_frames(run, opts, |rgb| {
        stdin.write_all(rgb).map_err(|e| swarmfind::Error::write(&tmp, e))
    });
    drop(stdin);
    let status = child.wait()?;
    match (drawn, status.success()) {
        (Ok(frames), true) => {
            std::fs::rename(&tmp, out).map_err(|e| swarmfind::Error::write(out, e))?;
            Ok(frames)
        }
        (drawn, _) => {
            let _ = std::fs::remove_file(&tmp);
            drawn?;
            Err(anyhow::anyhow!("ffmpeg failed ({status}) writing {}", out.display()))
        }
    }
}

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
            anyhow::bail!("--duration must be a positive number of seconds, got {d}");
        }
        s = s.with_duration(d);
    }
    Ok(s)
}

/// `--record-format`: a format that a sink of this process has (clap would
/// otherwise take any name, through `From<String>`).
fn record_format(name: &str) -> Result<swarmfind::scenario::RecordFormat, String> {
    name.parse()
}

/// The scenario of `run` and `compare`, with `--duration` and `--record-format` applied.
fn load_sim(sim: &SimArgs) -> anyhow::Result<Scenario> {
    let s = load(&sim.scenario, sim.duration)?;
    Ok(match &sim.record_format {
        Some(f) => s.with_record_format(f.clone()),
        None => s,
    })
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

/// The stability monitor's warning, on stderr.
fn warn_unstable(backend: BackendKind, departure: Option<&swarmfind::sim::stability_monitor::Departure>) {
    if let Some(d) = departure {
        eprintln!("warning: {backend}: {d}");
    }
}

/// SIGTERM and SIGINT, caught for a run or a sweep: the first raises the flag
/// that they poll between steps ([`swarmfind::sim::RunBuilder::interrupt`]); a
/// second ends the process at once, with exit code 128 + the signal, as if
/// uncaught. Only the commands that poll the flag catch them.
struct Signals {
    raised: Arc<AtomicBool>,
    /// The signal that raised it.
    which: Arc<AtomicUsize>,
}

impl Signals {
    fn catch() -> anyhow::Result<Signals> {
        use signal_hook::consts::{SIGINT, SIGTERM};
        let raised = Arc::new(AtomicBool::new(false));
        let which = Arc::new(AtomicUsize::new(0));
        for sig in [SIGTERM, SIGINT] {
            // In this order: a signal that finds the flag raised ends the process.
            signal_hook::flag::register_conditional_shutdown(sig, 128 + sig, Arc::clone(&raised))?;
            signal_hook::flag::register_usize(sig, Arc::clone(&which), sig as usize)?;
            signal_hook::flag::register(sig, Arc::clone(&raised))?;
        }
        Ok(Signals { raised, which })
    }

    /// 128 + the signal that raised the flag, the exit code of an interrupted
    /// run that cannot be resumed.
    fn exit_code(&self) -> u8 {
        (128 + self.which.load(Ordering::Relaxed)).min(255) as u8
    }
}

/// How `run` and `resume` run one scenario.
struct RunOptions {
    quiet: bool,
    require_no_contact: bool,
    threads: usize,
    checkpoint_every: Option<f64>,
}

/// `swarmfind resume DIR`: the scenario the checkpoint names (or `--scenario`),
/// on the backend it names, continued into DIR.
fn resume(
    dir: &Path,
    duration: Option<f64>,
    scenario: Option<&Path>,
    checkpoint_every: Option<f64>,
    threads: usize,
    quiet: bool,
) -> anyhow::Result<ExitCode> {
    let checkpoint = swarmfind::sim::Checkpoint::read(&dir.join("checkpoint"))?;
    let info = checkpoint.info.clone();
    let file = match (scenario, &info.scenario_file) {
        (Some(f), _) => f.to_path_buf(),
        (None, Some(f)) => f.clone(),
        (None, None) => {
            return Err(Error::checkpoint(
                dir.join("checkpoint"),
                "saved from a scenario that was not read from a file: name it with --scenario FILE",
            )
            .into());
        }
    };
    let loaded = match (scenario, load(&file, duration)) {
        (None, Err(e)) => {
            return Err(e.context(format!(
                "the scenario file that {} names (as the run named it); name it with --scenario FILE",
                dir.join("checkpoint").display()
            )));
        }
        (_, loaded) => loaded?,
    };
    let mut s = loaded.with_record_format(info.record_format);
    // A run that did not reach its own duration (interrupted, killed) goes on
    // to it; one stopped there by --duration, to the scenario file's.
    if duration.is_none() {
        let own = s.clone().with_duration(info.duration);
        if own.steps() > info.step {
            s = own;
        }
    }
    // The run's records name the file as the run that wrote the checkpoint named it.
    s.source = info.scenario_file.clone().or(s.source);
    let backend: BackendKind = info
        .backend
        .parse()
        .map_err(|e: String| Error::checkpoint(dir.join("checkpoint"), e))?;
    let opts = RunOptions {
        quiet,
        require_no_contact: info.require_no_contact,
        threads,
        checkpoint_every: checkpoint_every.or(info.checkpoint_every),
    };
    run_one(&s, backend, dir, &opts, Some(checkpoint))
}

fn run_one(
    s: &Scenario,
    backend: BackendKind,
    out: &Path,
    opts: &RunOptions,
    resume: Option<swarmfind::sim::Checkpoint>,
) -> anyhow::Result<ExitCode> {
    let bar = progress_bar(s.steps(), opts.quiet, backend.name());
    let mut tick = |p: Progress| {
        if let Some(b) = &bar {
            b.set_position(p.step);
            b.set_message(format!("t = {:.0}/{:.0} s", p.t, s.duration));
        }
    };
    let signals = Signals::catch()?;
    let mut builder = Run::builder(s)
        .backend_kind(backend)
        .out_dir(out)
        .require_no_contact(opts.require_no_contact)
        .threads(opts.threads)
        .interrupt(&signals.raised)
        .progress(&mut tick);
    if let Some(every) = opts.checkpoint_every {
        builder = builder.checkpoint_every(every);
    }
    if let Some(c) = resume {
        builder = builder.resume_from(c);
    }
    let outcome = builder.run()?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    warn_unstable(backend, outcome.unstable.as_ref());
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
    match (outcome.failure, outcome.stop, outcome.checkpoint) {
        (Some(e), _, _) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(e.exit_code() as u8))
        }
        (None, StopReason::Interrupted, Some(checkpoint)) => {
            eprintln!(
                "interrupted at t = {} s; its checkpoint is {}: `swarmfind resume {}` goes on",
                outcome.summary.simulated_seconds,
                checkpoint.display(),
                out.display()
            );
            Ok(ExitCode::from(swarmfind::EXIT_INTERRUPTED as u8))
        }
        (None, StopReason::Interrupted, None) => {
            eprintln!(
                "interrupted at t = {} s; the outputs so far are in {}, and this run cannot be resumed \
                 (see docs/CHECKPOINTS.md)",
                outcome.summary.simulated_seconds,
                out.display()
            );
            Ok(ExitCode::from(signals.exit_code()))
        }
        (None, _, _) => Ok(ExitCode::SUCCESS),
    }
}

fn compare(s: &Scenario, out: &Path, sim: &SimArgs) -> anyhow::Result<ExitCode> {
    let bar = progress_bar(s.steps(), sim.quiet, "compare");
    let mut tick = |p: Progress| {
        if let Some(b) = &bar {
            b.set_position(p.step);
            b.set_message(format!("t = {:.0}/{:.0} s", p.t, s.duration));
        }
    };
    let (r, rapier, ideal) =
        swarmfind::compare::compare_threaded(s, out, sim.require_no_contact, Some(&mut tick), sim.threads.get())?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    warn_unstable(BackendKind::Rapier, rapier.unstable.as_ref());
    warn_unstable(BackendKind::Ideal, ideal.unstable.as_ref());
    let opt = |t: Option<f64>| t.map(|t| format!("{t} s")).unwrap_or_else(|| "never".into());
    println!(
        "{}: {} over {} s ({} steps)",
        out.display(),
        r.scenario,
        r.seconds_compared,
        r.steps_compared
    );
    println!("{:>6} {:>14} {:>14}", "robot", "max dev (m)", "rms dev (m)");
    for d in &r.robots {
        println!("{:>6} {:>14.3e} {:>14.3e}", format!("R{}", d.robot + 1), d.max, d.rms);
    }
    println!(
        "max deviation {:.3e} m; first > 1 cm: {}; first > 1 m: {}",
        r.max_deviation,
        opt(r.first_exceeds_1cm),
        opt(r.first_exceeds_1m)
    );
    for side in [&r.rapier, &r.ideal] {
        println!(
            "{:>7}: {} contacts, {:.2} s wall, status {}",
            side.backend, side.contacts, side.wall_seconds, side.status
        );
    }
    match rapier.failure.or(ideal.failure) {
        Some(e) => {
            eprintln!("error: {e}");
            Ok(ExitCode::from(e.exit_code() as u8))
        }
        None => Ok(ExitCode::SUCCESS),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_cause_is_told_once() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "gone");
        let e = anyhow::Error::from(Error::read("a.toml", io)).context("sweep s.toml");
        assert_eq!(format!("{e:#}"), "sweep s.toml: a.toml: cannot read: gone: gone");
        assert_eq!(causes(&e), "sweep s.toml: a.toml: cannot read: gone");
        // A cause that the message above it does not hold is told.
        let e = anyhow::anyhow!("inner").context("outer");
        assert_eq!(causes(&e), "outer: inner");
    }
}
