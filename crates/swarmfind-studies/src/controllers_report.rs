//! `swarmfind controllers`: the paper's three runs and the flocking scenario,
//! each under both built-in controllers side by side, written as
//! `docs/CONTROLLERS.md`.
//!
//! Each scenario runs under the paper's controller (`dang_horn`), under
//! Olfati-Saber's Algorithm 3 at its own default scale (`d` = 7 m) and under
//! Olfati-Saber scaled to the paper's desired distance (`d` = r0 = 20 m: every
//! distance of `[params.olfati_saber]` times 20/7, gains unchanged), on both
//! backends. Like `docs/REPRODUCTION.md`, the report is a deterministic
//! function of the simulations (no wall times or paths; fixed precision), so a
//! test checks that the committed file is what the command writes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use swarmfind::Result;
use swarmfind::StopReason;
use swarmfind::backend::BackendKind;
use swarmfind::control::{ControllerKind, Neighbours};
use swarmfind::model::OlfatiSaberParams;
use swarmfind::record::Summary;
use swarmfind::record::{Observer, View};
use swarmfind::scenario::Scenario;
use swarmfind::sim::Run;

/// The scenarios of the report, by file stem.
pub const SCENARIOS: [&str; 4] = ["paper_fig6_7", "paper_fig8_9", "paper_fig10", "olfati_saber_flock"];

/// The paper's desired distance r0, m, to which the third setting scales Olfati-Saber's `d`.
pub const PAPER_SCALE: f64 = 20.0;

/// A controller and its parameters, as the report runs it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Setting {
    /// The paper's controller with the scenario's Table I parameters.
    DangHorn,
    /// Olfati-Saber's Algorithm 3 with DESIGN.md section 7's defaults (d = 7 m).
    OlfatiSaber,
    /// Olfati-Saber with every distance scaled to d = 20 m (r = 24 m, d' = 12 m, r' = 14.4 m).
    OlfatiSaberPaperScale,
}

/// The settings, in the report's order.
pub const SETTINGS: [Setting; 3] = [Setting::DangHorn, Setting::OlfatiSaber, Setting::OlfatiSaberPaperScale];

impl Setting {
    /// The report's name for it.
    pub fn label(self) -> &'static str {
        match self {
            Setting::DangHorn => "dang_horn",
            Setting::OlfatiSaber => "olfati_saber, d = 7 m",
            Setting::OlfatiSaberPaperScale => "olfati_saber, d = 20 m",
        }
    }

    /// `scenario` under this controller (contacts counted, never fatal).
    pub fn apply(self, mut scenario: Scenario) -> Scenario {
        scenario.require_no_contact = false;
        match self {
            Setting::DangHorn => scenario.controller = ControllerKind::DangHorn,
            Setting::OlfatiSaber => {
                scenario.controller = ControllerKind::OlfatiSaber;
                scenario.olfati_saber = OlfatiSaberParams::default();
            }
            Setting::OlfatiSaberPaperScale => {
                scenario.controller = ControllerKind::OlfatiSaber;
                scenario.olfati_saber = OlfatiSaberParams::default().scaled(PAPER_SCALE / 7.0);
            }
        }
        scenario
    }
}

/// An observer: the first time the neighbour graph (as sensed, with the
/// controller's robot range) is connected, i.e. one component holds every robot,
/// and whether it is connected at the last state.
#[derive(Debug, Clone, Default)]
pub struct Connectivity {
    /// First time the graph is connected, s.
    pub first: Option<f64>,
    /// Whether the graph is connected at the last state seen.
    pub at_end: bool,
    seen: Vec<bool>,
    stack: Vec<u32>,
}

impl Connectivity {
    /// Is the graph of these neighbour sets connected (one component holds all robots)?
    pub fn connected(&mut self, neighbours: &Neighbours) -> bool {
        let n = neighbours.len();
        if n == 0 {
            return true;
        }
        self.seen.clear();
        self.seen.resize(n, false);
        self.stack.clear();
        self.stack.push(0);
        self.seen[0] = true;
        let mut reached = 1;
        while let Some(i) = self.stack.pop() {
            for &j in neighbours.of(i as usize) {
                if !self.seen[j as usize] {
                    self.seen[j as usize] = true;
                    reached += 1;
                    self.stack.push(j);
                }
            }
        }
        reached == n
    }
}

impl Observer for Connectivity {
    fn step(&mut self, view: &View) -> Result<()> {
        self.at_end = self.connected(&view.sensing.neighbours);
        if self.at_end && self.first.is_none() {
            self.first = Some(view.t);
        }
        Ok(())
    }
}

/// One run of the report.
#[derive(Debug, Clone)]
pub struct Measured {
    /// The scenario's file stem.
    pub stem: &'static str,
    /// The controller.
    pub setting: Setting,
    /// The backend.
    pub backend: BackendKind,
    /// The controller's desired distance, m.
    pub desired_distance: Option<f64>,
    /// The run's summary.
    pub summary: Summary,
    /// Why it stopped.
    pub stop: StopReason,
    /// When the neighbour graph was first connected, s.
    pub first_connected: Option<f64>,
    /// Whether it is connected at the end.
    pub connected_at_end: bool,
}

/// Runs `stem` under `setting` on `backend`.
pub fn measure(scenario: &Scenario, stem: &'static str, setting: Setting, backend: BackendKind) -> Result<Measured> {
    let s = setting.apply(scenario.clone());
    let mut connectivity = Connectivity::default();
    let controller = s.controller();
    let desired_distance = controller.desired_distance();
    let outcome = Run::builder(&s)
        .backend_kind(backend)
        .controller(controller)
        .observer(Box::new(&mut connectivity))
        .start()?
        .run_to_end()?;
    Ok(Measured {
        stem,
        setting,
        backend,
        desired_distance,
        summary: outcome.summary,
        stop: outcome.stop,
        first_connected: connectivity.first,
        connected_at_end: connectivity.at_end,
    })
}

/// Every run of the report (each scenario, setting and backend), `jobs` at a time, in a fixed order.
pub fn measure_all(
    scenarios: &Path,
    jobs: usize,
    progress: Option<&(dyn Fn(&Measured) + Sync)>,
) -> Result<Vec<Measured>> {
    let loaded: Vec<(&'static str, Scenario)> = SCENARIOS
        .iter()
        .map(|stem| Ok((*stem, Scenario::from_file(&scenarios.join(format!("{stem}.toml")))?)))
        .collect::<Result<_>>()?;
    let mut work = Vec::new();
    for (stem, s) in &loaded {
        for setting in SETTINGS {
            for backend in [BackendKind::Rapier, BackendKind::Ideal] {
                work.push((*stem, s, setting, backend));
            }
        }
    }
    let pool = swarmfind::threads::pool(jobs.max(1))?;
    pool.install(|| {
        work.par_iter()
            .map(|&(stem, s, setting, backend)| {
                let m = measure(s, stem, setting, backend)?;
                if let Some(p) = progress {
                    p(&m);
                }
                Ok(m)
            })
            .collect()
    })
}

fn metres(x: Option<f64>) -> String {
    x.map_or("-".to_string(), |x| format!("{x:.2}"))
}

fn seconds(x: Option<f64>) -> String {
    x.map_or("never".to_string(), |x| format!("{x:.2} s"))
}

/// The report's metrics of a run, in the table's order.
fn cells(m: &Measured) -> [String; 8] {
    let s = &m.summary;
    [
        metres(m.desired_distance),
        metres(s.min_robot_distance),
        metres(s.min_obstacle_distance),
        s.contacts.to_string(),
        metres(s.spacing_error),
        metres(s.tracking_error),
        seconds(m.first_connected),
        if m.connected_at_end { "yes" } else { "no" }.to_string(),
    ]
}

const HEADERS: [&str; 8] = [
    "d (m)",
    "closest pair (m)",
    "closest obstacle (m)",
    "contacts",
    "final spacing error (m)",
    "final tracking error (m)",
    "graph first connected",
    "connected at the end",
];

/// The report, from [`measure_all`]'s runs and the scenarios they ran.
pub fn render(runs: &[Measured], scenarios: &[(&str, &Scenario)]) -> String {
    let mut md = String::new();
    let w = &mut md;
    let _ = writeln!(w, "# Controllers side by side\n");
    let _ = writeln!(
        w,
        "Written by `swarmfind controllers` (`cargo run --release -- controllers`); \
         `tests/controllers.rs` fails when this file is not what the command writes. \
         Do not edit it by hand.\n"
    );
    let _ = writeln!(
        w,
        "The paper's three runs and the flocking scenario `scenarios/olfati_saber_flock.toml`, \
         each under both built-in controllers (DESIGN.md section 7), on the rapier backend; \
         the ideal backend runs too, and its column says whether its numbers are the same.\n"
    );
    let _ = writeln!(
        w,
        "- **dang_horn**: the paper's controller with the scenario's Table I parameters (r0 = 20 m, r_alpha = r_beta = 30 m)."
    );
    let _ = writeln!(
        w,
        "- **olfati_saber, d = 7 m**: Olfati-Saber (2006), Algorithm 3, with DESIGN.md section 7's defaults \
         (d = 7 m, r = 8.4 m, d' = 4.2 m, r' = 5.04 m)."
    );
    let _ = writeln!(
        w,
        "- **olfati_saber, d = 20 m**: the same with every distance scaled by 20/7 to the paper's r0: \
         d = 20 m, r = 24 m, d' = 12 m, r' = 14.4 m (ε, a, b, the bumps and the gains unchanged). \
         Olfati-Saber's default scale is not the paper's, so both are shown.\n"
    );
    let _ = writeln!(w, "What the columns mean:\n");
    let _ = writeln!(
        w,
        "- *d*: the controller's own desired distance (r0 for dang_horn, d for olfati_saber)."
    );
    let _ = writeln!(
        w,
        "- *closest pair*: the smallest centre-to-centre distance over the run (robots have radius 1 m: below 2 m they touch)."
    );
    let _ = writeln!(
        w,
        "- *closest obstacle*: the smallest centre-to-surface distance over the run (below 1 m a robot touches)."
    );
    let _ = writeln!(
        w,
        "- *contacts*: contacts rapier recorded (robot-robot and robot-obstacle)."
    );
    let _ = writeln!(
        w,
        "- *final spacing error*: at the end, the mean |d_ij - d| over the pairs of neighbours, against \
         each controller's own d and within each controller's own robot range (30 m, 8.4 m or 24 m), \
         so the columns measure different pair sets."
    );
    let _ = writeln!(
        w,
        "- *final tracking error*: at the end, the distance from the robots' centroid to the target."
    );
    let _ = writeln!(
        w,
        "- *graph first connected*: the first time the neighbour graph, sensed with the controller's \
         robot range, has one component holding every robot; *connected at the end*: whether it \
         has at the last state."
    );
    let _ = writeln!(
        w,
        "- *ideal*: `same` when the ideal backend's numbers are those of rapier, else the ideal numbers that differ.\n"
    );
    for (stem, s) in scenarios {
        let _ = writeln!(w, "## {} (`scenarios/{stem}.toml`)\n", s.name);
        let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
        let _ = writeln!(
            w,
            "{}, {}, {} s of {} s steps.\n",
            plural(s.robots.len(), "robot"),
            plural(s.obstacles.len(), "obstacle"),
            s.duration,
            s.dt
        );
        let _ = writeln!(w, "| controller | {} | status | ideal |", HEADERS.join(" | "));
        let _ = writeln!(w, "|---|{}---|---|", "---|".repeat(HEADERS.len()));
        for setting in SETTINGS {
            let find = |b: BackendKind| {
                runs.iter()
                    .find(|m| m.stem == *stem && m.setting == setting && m.backend == b)
            };
            let (Some(r), Some(i)) = (find(BackendKind::Rapier), find(BackendKind::Ideal)) else {
                continue;
            };
            let (rc, ic) = (cells(r), cells(i));
            let differ: Vec<String> = HEADERS
                .iter()
                .zip(rc.iter().zip(&ic))
                .filter(|(_, (a, b))| a != b)
                .map(|(h, (_, b))| format!("{h}: {b}"))
                .collect();
            let ideal = if differ.is_empty() && r.stop == i.stop {
                "same".to_string()
            } else {
                differ.join("; ")
            };
            let status = match r.stop {
                StopReason::Completed => "ok".to_string(),
                other => format!("{other:?}"),
            };
            let _ = writeln!(w, "| {} | {} | {status} | {ideal} |", setting.label(), rc.join(" | "));
        }
        let _ = writeln!(w);
    }
    let contacts: usize = runs.iter().map(|m| m.summary.contacts).sum();
    let early = runs.iter().filter(|m| m.stop != StopReason::Completed).count();
    let same = runs
        .iter()
        .filter(|m| m.backend == BackendKind::Rapier)
        .filter(|r| {
            runs.iter().any(|i| {
                i.backend == BackendKind::Ideal
                    && i.stem == r.stem
                    && i.setting == r.setting
                    && cells(i) == cells(r)
                    && i.stop == r.stop
            })
        })
        .count();
    let _ = writeln!(
        w,
        "In all, {} runs: {contacts} contacts, {early} stopped before their end; \
         the ideal backend gives the same numbers as rapier in {same} of the {} pairs of runs.",
        runs.len(),
        runs.len() / 2
    );
    md
}

/// Options of [`write`].
pub struct Options<'a> {
    /// Where the scenario files are.
    pub scenarios: &'a Path,
    /// The report's path.
    pub report: &'a Path,
    /// Runs at once.
    pub jobs: usize,
    /// Called with each run as it finishes.
    pub progress: Option<&'a (dyn Fn(&Measured) + Sync)>,
}

/// Runs everything and writes the report atomically; returns its path.
pub fn write(opts: &Options) -> Result<PathBuf> {
    let runs = measure_all(opts.scenarios, opts.jobs, opts.progress)?;
    let loaded: Vec<(&str, Scenario)> = SCENARIOS
        .iter()
        .map(|stem| {
            Ok((
                *stem,
                Scenario::from_file(&opts.scenarios.join(format!("{stem}.toml")))?,
            ))
        })
        .collect::<Result<_>>()?;
    let refs: Vec<(&str, &Scenario)> = loaded.iter().map(|(a, b)| (*a, b)).collect();
    let md = render(&runs, &refs);
    if let Some(dir) = opts.report.parent().filter(|d| !d.as_os_str().is_empty()) {
        swarmfind::record::atomic::prepare_dir(dir)?;
    }
    swarmfind::record::atomic::write(opts.report, md.as_bytes())?;
    Ok(opts.report.to_path_buf())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn connectivity_of_small_graphs() {
        let mut c = Connectivity::default();
        // 0-1-2 a path: connected; 0-1, 2-3: two components
        assert!(c.connected(&Neighbours::from_rows(&[vec![1], vec![0, 2], vec![1]])));
        assert!(!c.connected(&Neighbours::from_rows(&[vec![1], vec![0], vec![3], vec![2]])));
        // a lone robot is connected; two without links are not
        assert!(c.connected(&Neighbours::from_rows(&[vec![]])));
        assert!(!c.connected(&Neighbours::from_rows(&[vec![], vec![]])));
        // a star through the last robot
        assert!(c.connected(&Neighbours::from_rows(&[vec![3], vec![3], vec![3], vec![0, 1, 2]])));
    }

    #[test]
    fn settings_set_the_controller_and_its_scale() {
        let text = "duration = 1.0\nrequire_no_contact = true\n[[robots]]\nposition = [0.0, 0.0]\n[[robots]]\nposition = [5.0, 0.0]\n[target]\nkind = \"linear\"\np0 = [0.0, 50.0]\n";
        let s = Scenario::from_toml(text, "s.toml").unwrap();
        let a = Setting::OlfatiSaberPaperScale.apply(s.clone());
        assert_eq!(a.controller, ControllerKind::OlfatiSaber);
        assert!(!a.require_no_contact);
        // 7 * 20/7 = 20, 8.4 * 20/7 = 24, 4.2 * 20/7 = 12, 5.04 * 20/7 = 14.4
        let p = a.olfati_saber;
        assert!((p.d - 20.0).abs() < 1e-12 && (p.r - 24.0).abs() < 1e-12);
        assert!((p.d_obstacle - 12.0).abs() < 1e-12 && (p.r_obstacle - 14.4).abs() < 1e-12);
        assert_eq!(
            Setting::OlfatiSaber.apply(s.clone()).olfati_saber,
            OlfatiSaberParams::default()
        );
        assert_eq!(Setting::DangHorn.apply(a).controller, ControllerKind::DangHorn);
    }
}
