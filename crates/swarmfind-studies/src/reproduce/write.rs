//! Running the report's simulations and writing the report and its figures.

use std::path::{Component, Path, PathBuf};

use super::markdown::render;
use super::runs::{BACKENDS, run_all, run_dir};
use super::timeaxis;
use swarmfind::backend::BackendKind;
use swarmfind::record::atomic;
use swarmfind::{Error, Result};

/// Where `swarmfind reproduce` reads and writes.
pub struct Options<'a> {
    /// The directory holding the paper's scenario files (`scenarios/`).
    pub scenarios: &'a Path,
    /// The report (`docs/reports/REPRODUCTION.md`).
    pub report: &'a Path,
    /// The report's figures (`docs/reports/reproduction/`).
    pub figures: &'a Path,
    /// The base runs' output files, plotted for the figures (`out/reproduce/`).
    pub runs: &'a Path,
    /// Hears of every run done, with its wall time.
    pub progress: Option<&'a (dyn Fn(&str) + Sync)>,
}

/// What [`write()`] wrote.
#[derive(Debug, Clone)]
pub struct Written {
    /// The report.
    pub report: PathBuf,
    /// The figures copied next to it.
    pub figures: Vec<PathBuf>,
    /// The directories of the base runs' outputs.
    pub runs: Vec<PathBuf>,
}

/// The report's markdown, from fresh runs of the scenarios in `scenarios`; figures are
/// linked as `figures_link/<name>.png` (relative to the report), but not drawn.
pub fn report(scenarios: &Path, figures_link: &str) -> Result<String> {
    let (papers, axis) = rayon::join(|| run_all(scenarios, None, None), || timeaxis::run(scenarios, None));
    let (papers, axis) = (papers?, axis?);
    Ok(render(&papers, figures_link) + &timeaxis::render(&papers, &axis))
}

/// Runs everything (the time-axis hypotheses beside the paper runs), draws the figures of the base rapier runs, copies the ones the
/// report shows into `options.figures` and writes the report (all files atomically).
pub fn write(options: &Options) -> Result<Written> {
    let report_dir = match options.report.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    // Runs first: a bad scenario file stops everything before a directory is made.
    let (papers, axis) = rayon::join(
        || run_all(options.scenarios, Some(options.runs), options.progress),
        || timeaxis::run(options.scenarios, options.progress),
    );
    let (papers, axis) = (papers?, axis?);
    atomic::prepare_dir(&report_dir)?;
    atomic::prepare_dir(options.figures)?;
    let link = relative_link(&report_dir, options.figures)?;
    let mut written = Written {
        report: options.report.to_path_buf(),
        figures: Vec::new(),
        runs: Vec::new(),
    };
    for p in &papers {
        for kind in BACKENDS {
            written.runs.push(run_dir(options.runs, p.paper.stem(), kind));
        }
        let dir = run_dir(options.runs, p.paper.stem(), BackendKind::Rapier);
        swarmfind::plot::plot_dir(&dir)?;
        for (name, _) in p.paper.plots() {
            let from = dir.join("figures").join(format!("{name}.png"));
            let bytes = std::fs::read(&from).map_err(|source| Error::read(&from, source))?;
            let to = options.figures.join(p.paper.figure_file(name));
            atomic::write(&to, &bytes)?;
            written.figures.push(to);
        }
    }
    let text = render(&papers, &link) + &timeaxis::render(&papers, &axis);
    atomic::write(options.report, text.as_bytes())?;
    Ok(written)
}

/// The path of directory `to` as seen from directory `from`, with `/` separators
/// (both must exist).
fn relative_link(from: &Path, to: &Path) -> Result<String> {
    let canon = |p: &Path| p.canonicalize().map_err(|source| Error::read(p, source));
    let (from, to) = (canon(from)?, canon(to)?);
    let (a, b): (Vec<Component>, Vec<Component>) = (from.components().collect(), to.components().collect());
    let common = a.iter().zip(&b).take_while(|(x, y)| x == y).count();
    let mut parts: Vec<String> = vec!["..".to_string(); a.len() - common];
    parts.extend(b[common..].iter().map(|c| c.as_os_str().to_string_lossy().into_owned()));
    Ok(if parts.is_empty() { ".".into() } else { parts.join("/") })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn links_are_relative_to_the_report() {
        let root = std::env::temp_dir().join(format!("swarmfind-link-{}", std::process::id()));
        let (docs, figs, other) = (root.join("docs"), root.join("docs/reproduction"), root.join("out/x"));
        for d in [&docs, &figs, &other] {
            std::fs::create_dir_all(d).unwrap();
        }
        assert_eq!(relative_link(&docs, &figs).unwrap(), "reproduction");
        assert_eq!(relative_link(&docs, &docs).unwrap(), ".");
        assert_eq!(relative_link(&figs, &other).unwrap(), "../../out/x");
        assert!(relative_link(&docs, &root.join("missing")).is_err());
        std::fs::remove_dir_all(&root).unwrap();
    }
}
