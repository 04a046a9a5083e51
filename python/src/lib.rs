//! `swarmfind._swarmfind`: the Python extension module over the swarmfind library.
//!
//! The pure-Python package `swarmfind` (python/swarmfind/) wraps this module; its
//! names (`load`, `run`, `Simulation`, `DangHorn`, `env.parallel_env`) are the
//! public API. Everything here works on the library's own types: a run is a
//! `swarmfind::sim::Run`, a step-wise simulation a `swarmfind::sim::Simulation`,
//! so the numbers are the CLI's.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use nalgebra::Vector2;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1, PyArray2, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::create_exception;
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict};

use swarmfind::Error;
use swarmfind::backend::Contact;
use swarmfind::backend::{self, BackendKind};
use swarmfind::control::membership::MembershipRule;
use swarmfind::control::olfati_saber::OlfatiSaber;
use swarmfind::control::{Controller, Sensing, SensingRanges, Snapshot, TargetState, dang_horn};
use swarmfind::model::Params;
use swarmfind::record::Metrics;
use swarmfind::record::{End, Observer, View};
use swarmfind::scenario::RecordFormat;
use swarmfind::scenario::Scenario;
use swarmfind::sim::{Checkpoint, Run};

mod learn;

create_exception!(
    _swarmfind,
    ScenarioError,
    PyValueError,
    "A scenario that cannot be read or is invalid; the message is the CLI's file:line:column: field `...`: ... lines."
);
create_exception!(
    _swarmfind,
    SimulationError,
    PyRuntimeError,
    "The simulation failed: a non-finite value, a value about to overflow, or a forbidden contact."
);

/// The library's error as a Python exception: bad input is a `ScenarioError`, a
/// failed simulation a `SimulationError`, an output that cannot be written an
/// `OSError`, a checkpoint refused (truncated, corrupted, foreign, of another
/// scenario) a `ValueError` naming it.
fn to_py(e: Error) -> PyErr {
    match &e {
        Error::Input(_) | Error::Read { .. } => ScenarioError::new_err(e.to_string()),
        Error::Simulation { .. } => SimulationError::new_err(e.to_string()),
        Error::Write { .. } | Error::Csv { .. } => PyOSError::new_err(e.to_string()),
        Error::Checkpoint { .. } | Error::ScenarioRecord { .. } => PyValueError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Lets a value that holds no Python object cross `Python::detach`. The closure
/// runs at once on this same thread; the values are only type-erased (boxed
/// observers) so the compiler cannot see they are `Send`.
struct AssertSend<T>(T);
// SAFETY: used only for closures run synchronously by `Python::detach` on the
// calling thread, over values that hold no Python object (no Python controller).
unsafe impl<T> Send for AssertSend<T> {}
impl<T> AssertSend<T> {
    fn into_inner(self) -> T {
        self.0
    }
}

// ---------------------------------------------------------------- scenario

/// A validated scenario (`swarmfind.load` makes one).
#[pyclass(name = "Scenario", module = "swarmfind._swarmfind", frozen)]
#[derive(Clone)]
struct PyScenario {
    inner: Arc<Scenario>,
}

#[pymethods]
impl PyScenario {
    /// Reads and validates a scenario file.
    #[staticmethod]
    fn from_file(path: PathBuf) -> PyResult<Self> {
        let s = Scenario::from_file(&path).map_err(to_py)?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// Parses and validates scenario text; `file` names it in error messages.
    #[staticmethod]
    #[pyo3(signature = (text, file = "<string>"))]
    fn from_toml(text: &str, file: &str) -> PyResult<Self> {
        let s = Scenario::from_toml(text, file).map_err(to_py)?;
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> String {
        self.inner.name.clone()
    }

    /// The file it came from, if any.
    #[getter]
    fn source(&self) -> Option<String> {
        self.inner.source.as_ref().map(|p| p.display().to_string())
    }

    /// Simulated time, s.
    #[getter]
    fn duration(&self) -> f64 {
        self.inner.duration
    }

    /// Control and physics step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.inner.dt
    }

    /// Steps of the whole run.
    #[getter]
    fn steps(&self) -> u64 {
        self.inner.steps()
    }

    /// Integration substeps per step.
    #[getter]
    fn substeps(&self) -> u32 {
        self.inner.substeps
    }

    /// Trajectory sampling interval, s.
    #[getter]
    fn record_every(&self) -> f64 {
        self.inner.record_every
    }

    /// The scenario's seed.
    #[getter]
    fn seed(&self) -> u64 {
        self.inner.seed
    }

    /// Number of robots.
    #[getter]
    fn n_robots(&self) -> usize {
        self.inner.robots.len()
    }

    /// Number of obstacles.
    #[getter]
    fn n_obstacles(&self) -> usize {
        self.inner.obstacles.len()
    }

    /// The desired inter-robot distance r0 (`params.link.desired_distance`), m.
    #[getter]
    fn desired_distance(&self) -> f64 {
        self.inner.params.link.desired_distance
    }

    /// The sensing ranges of the scenario's controller, (robots, obstacles), m.
    #[getter]
    fn sensing_ranges(&self) -> (f64, f64) {
        let r = self.inner.sensing_ranges();
        (r.robots, r.obstacles)
    }

    /// Initial robot centres, an (N, 2) array, m.
    #[getter]
    fn initial_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let p: Vec<Vector2<f64>> = self.inner.robots.iter().map(|r| r.position).collect();
        vec2_array(py, &p)
    }

    /// Initial robot velocities, an (N, 2) array, m/s.
    #[getter]
    fn initial_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<Vector2<f64>> = self.inner.robots.iter().map(|r| r.velocity).collect();
        vec2_array(py, &v)
    }

    /// Robot masses, kg.
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.robots.iter().map(|r| r.mass).collect())
    }

    /// Warnings of the scenario (zero gains, a step above the stability bound, ...).
    #[getter]
    fn warnings(&self) -> Vec<String> {
        self.inner.warnings.clone()
    }

    /// The format of a run's recording in an output directory: "csv" or "parquet"
    /// (trajectory and metrics), or "mcap" (run.mcap).
    #[getter]
    fn record_format(&self) -> String {
        self.inner.record_format.name().to_string()
    }

    /// The same scenario recording its runs as `format` ("csv", "parquet" or "mcap").
    fn with_record_format(&self, format: &str) -> PyResult<Self> {
        let f: RecordFormat = format.parse().map_err(PyValueError::new_err)?;
        Ok(PyScenario {
            inner: Arc::new((*self.inner).clone().with_record_format(f)),
        })
    }

    /// The same scenario cut (or stretched) to `duration` s, rounded to whole steps.
    fn with_duration(&self, duration: f64) -> PyResult<Self> {
        if !(duration.is_finite() && duration > 0.0) {
            return Err(PyValueError::new_err(format!(
                "duration must be a positive number of seconds, got {duration}"
            )));
        }
        Ok(PyScenario {
            inner: Arc::new((*self.inner).clone().with_duration(duration)),
        })
    }

    /// The same scenario with another seed: its `[sensing]` noise and loss
    /// streams (the robots it generated at load stay where they are).
    fn with_seed(&self, seed: u64) -> Self {
        let mut s = (*self.inner).clone();
        s.seed = seed;
        PyScenario { inner: Arc::new(s) }
    }

    /// The same scenario starting from other initial positions (and velocities),
    /// (N, 2) arrays. Overlaps are not checked: the physics resolves them.
    #[pyo3(signature = (positions, velocities = None))]
    fn with_initial_state(&self, positions: Bound<'_, PyAny>, velocities: Option<Bound<'_, PyAny>>) -> PyResult<Self> {
        let n = self.inner.robots.len();
        let pos = read_vec2(&positions, n, "positions")?;
        let vel = velocities.map(|v| read_vec2(&v, n, "velocities")).transpose()?;
        let mut s = (*self.inner).clone();
        for (i, r) in s.robots.iter_mut().enumerate() {
            r.position = pos[i];
            if let Some(v) = &vel {
                r.velocity = v[i];
            }
        }
        Ok(PyScenario { inner: Arc::new(s) })
    }

    /// The resolved scenario as JSON: the text of `scenario.json`.
    fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.inner.record()).expect("a scenario always serializes")
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, {} robots, {} obstacles, {} s, dt {} s)",
            self.inner.name,
            self.inner.robots.len(),
            self.inner.obstacles.len(),
            self.inner.duration,
            self.inner.dt
        )
    }
}

// ---------------------------------------------------------------- arrays

fn vec2_array<'py>(py: Python<'py>, v: &[Vector2<f64>]) -> Bound<'py, PyArray2<f64>> {
    let flat: Vec<f64> = v.iter().flat_map(|p| [p.x, p.y]).collect();
    Array2::from_shape_vec((v.len(), 2), flat)
        .expect("n x 2 values")
        .into_pyarray(py)
}

/// An (n, 2) array of floats from any array-like of numbers (any float or int
/// dtype, a list of pairs, ...), converted by `numpy.asarray(..., float64)`.
fn read_vec2(a: &Bound<'_, PyAny>, n: usize, what: &str) -> PyResult<Vec<Vector2<f64>>> {
    let expected = || format!("{what}: expected an array of shape ({n}, 2) of numbers");
    let converted;
    let a = match a.cast::<PyArray2<f64>>() {
        Ok(a) => a.readonly(),
        Err(_) => {
            let py = a.py();
            let kwargs = PyDict::new(py);
            kwargs.set_item("dtype", "float64")?;
            converted = py
                .import("numpy")?
                .getattr("asarray")?
                .call((a,), Some(&kwargs))
                .map_err(|e| PyValueError::new_err(format!("{}: {e}", expected())))?;
            match converted.cast::<PyArray2<f64>>() {
                Ok(a) => a.readonly(),
                Err(_) => {
                    let shape = converted.getattr("shape")?;
                    return Err(PyValueError::new_err(format!("{}, got shape {shape}", expected())));
                }
            }
        }
    };
    let shape = a.shape();
    if shape != [n, 2] {
        let (rows, cols) = (shape[0], shape[1]);
        return Err(PyValueError::new_err(format!(
            "{}, got shape ({rows}, {cols})",
            expected()
        )));
    }
    let v = a.as_array();
    Ok((0..n).map(|i| Vector2::new(v[[i, 0]], v[[i, 1]])).collect())
}

fn index_array<'py>(py: Python<'py>, v: &[u32]) -> Bound<'py, PyArray1<i64>> {
    PyArray1::from_vec(py, v.iter().map(|&x| x as i64).collect())
}

// ---------------------------------------------------------------- state

/// What a controller sees at one instant: a copy of the library's `Snapshot`.
///
/// Neighbour sets are compressed rows: robot i's neighbours are
/// `neighbour_indices[neighbour_offsets[i]:neighbour_offsets[i + 1]]`, ascending.
/// `neighbour_positions` and `neighbour_velocities` ((E, 2)) are what robot i
/// senses of each of those neighbours, row for row. Obstacle hits likewise:
/// `obstacle_offsets` rows over `obstacle_index`, `obstacle_distance` (centre to
/// surface, m) and `obstacle_normal` ((H, 2), unit, from the surface towards the
/// robot). Under imperfect sensing (a `[sensing]` table; `sensed` is True) all of
/// these are the sensed sets and observations (noise, delay, loss) that the
/// built-in controllers see; otherwise the true ones. `positions` and
/// `velocities` are the robots' own true states (a robot knows its own state).
/// Each attribute access returns a new numpy array (a copy): read it once per step.
#[pyclass(name = "State", module = "swarmfind._swarmfind", frozen)]
struct PyState {
    t: f64,
    positions: Vec<Vector2<f64>>,
    velocities: Vec<Vector2<f64>>,
    members: Vec<bool>,
    target: TargetState,
    sensing: Sensing,
    /// The scenario has imperfect sensing (the sensed sets may hold no neighbour at all).
    imperfect: bool,
}

impl PyState {
    fn from_snapshot(s: &Snapshot, imperfect: bool) -> Self {
        PyState {
            t: s.t,
            positions: s.positions.to_vec(),
            velocities: s.velocities.to_vec(),
            members: s.members.to_vec(),
            target: s.target,
            sensing: s.sensing.clone(),
            imperfect,
        }
    }

    /// What was sensed of neighbour entry `k` (position, velocity): the observation
    /// under imperfect sensing, else the neighbour's true state (as the built-in
    /// controllers read it).
    fn observed(&self, k: usize) -> (Vector2<f64>, Vector2<f64>) {
        learn::sensed(&self.sensing, &self.positions, &self.velocities, k)
    }

    fn snapshot(&self) -> Snapshot<'_> {
        Snapshot {
            t: self.t,
            positions: &self.positions,
            velocities: &self.velocities,
            target: self.target,
            sensing: &self.sensing,
            members: &self.members,
        }
    }
}

#[pymethods]
impl PyState {
    /// Simulated time, s.
    #[getter]
    fn t(&self) -> f64 {
        self.t
    }
    /// Number of robots.
    #[getter]
    fn n_robots(&self) -> usize {
        self.positions.len()
    }
    /// Robot centres, (N, 2), m.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vec2_array(py, &self.positions)
    }
    /// Robot velocities, (N, 2), m/s.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vec2_array(py, &self.velocities)
    }
    /// Membership flags (True: member), as the scenario's rule classified them.
    #[getter]
    fn members<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, &self.members)
    }
    /// The target's position, (2,), m.
    #[getter]
    fn target_position<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &[self.target.position.x, self.target.position.y])
    }
    /// The target's velocity, (2,), m/s.
    #[getter]
    fn target_velocity<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &[self.target.velocity.x, self.target.velocity.y])
    }
    /// Row starts of the neighbour sets, (N + 1,).
    #[getter]
    fn neighbour_offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        index_array(py, &self.sensing.neighbours.offsets)
    }
    /// Neighbour indices, row by row.
    #[getter]
    fn neighbour_indices<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        index_array(py, &self.sensing.neighbours.indices)
    }
    /// What each robot senses of each of its neighbours' centres, (E, 2), m,
    /// parallel to `neighbour_indices`: noisy and delayed under imperfect sensing,
    /// the true centres otherwise.
    #[getter]
    fn neighbour_positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<Vector2<f64>> = (0..self.sensing.neighbours.indices.len())
            .map(|k| self.observed(k).0)
            .collect();
        vec2_array(py, &v)
    }
    /// What each robot senses of each of its neighbours' velocities, (E, 2), m/s,
    /// parallel to `neighbour_indices` (see `neighbour_positions`).
    #[getter]
    fn neighbour_velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let v: Vec<Vector2<f64>> = (0..self.sensing.neighbours.indices.len())
            .map(|k| self.observed(k).1)
            .collect();
        vec2_array(py, &v)
    }
    /// True under imperfect sensing: the sets and `neighbour_positions` /
    /// `neighbour_velocities` are the sensed observations, not the truth.
    #[getter]
    fn sensed(&self) -> bool {
        self.imperfect
    }
    /// Row starts of the obstacle sets, (N + 1,).
    #[getter]
    fn obstacle_offsets<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        index_array(py, &self.sensing.obstacles.offsets)
    }
    /// Obstacle index of each hit.
    #[getter]
    fn obstacle_index<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<i64>> {
        let v: Vec<i64> = self.sensing.obstacles.hits.iter().map(|h| h.obstacle as i64).collect();
        PyArray1::from_vec(py, v)
    }
    /// Centre-to-surface distance of each hit, m (negative inside).
    #[getter]
    fn obstacle_distance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.sensing.obstacles.hits.iter().map(|h| h.distance).collect())
    }
    /// Unit normal of each hit, from the surface towards the robot, (H, 2).
    #[getter]
    fn obstacle_normal<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        let n: Vec<Vector2<f64>> = self.sensing.obstacles.hits.iter().map(|h| h.normal).collect();
        vec2_array(py, &n)
    }

    fn __repr__(&self) -> String {
        format!(
            "State(t={}, {} robots, {} neighbour entries, {} obstacle hits)",
            self.t,
            self.positions.len(),
            self.sensing.neighbours.indices.len(),
            self.sensing.obstacles.hits.len()
        )
    }
}

// ---------------------------------------------------------------- controllers

/// The paper's controller (eq. 8) with a scenario's parameters.
#[pyclass(name = "DangHorn", module = "swarmfind._swarmfind", frozen)]
struct PyDangHorn {
    params: Params,
}

#[pymethods]
impl PyDangHorn {
    #[new]
    fn new(scenario: &PyScenario) -> Self {
        PyDangHorn {
            params: scenario.inner.params.clone(),
        }
    }

    /// The force on every robot, (N, 2), N.
    fn forces<'py>(&self, py: Python<'py>, state: &PyState) -> Bound<'py, PyArray2<f64>> {
        let mut out = vec![Vector2::zeros(); state.positions.len()];
        dang_horn::forces(&self.params, &state.snapshot(), &mut out);
        vec2_array(py, &out)
    }

    /// The sensing ranges it needs, (r_alpha, r_beta), m.
    #[getter]
    fn ranges(&self) -> (f64, f64) {
        let r = dang_horn::ranges(&self.params);
        (r.robots, r.obstacles)
    }

    /// Its parameters, as the JSON of `params` in `scenario.json`.
    fn params_json(&self) -> String {
        serde_json::to_string(&self.params).expect("parameters always serialize")
    }
}

/// Olfati-Saber's (2006) flocking Algorithm 3 with a scenario's obstacle shapes
/// and, when it runs `olfati_saber`, its `[params.olfati_saber]` (the defaults
/// when it runs another controller, which leaves that table unread).
#[pyclass(name = "OlfatiSaber", module = "swarmfind._swarmfind", frozen)]
struct PyOlfatiSaber {
    inner: OlfatiSaber,
}

#[pymethods]
impl PyOlfatiSaber {
    #[new]
    fn new(scenario: &PyScenario) -> Self {
        PyOlfatiSaber {
            inner: scenario
                .inner
                .olfati_saber_with(scenario.inner.olfati_saber_params().copied().unwrap_or_default()),
        }
    }

    /// The force on every robot, (N, 2), N.
    fn forces<'py>(&self, py: Python<'py>, state: &PyState) -> Bound<'py, PyArray2<f64>> {
        let snap = state.snapshot();
        let out: Vec<Vector2<f64>> = (0..state.positions.len()).map(|i| self.inner.force(&snap, i)).collect();
        vec2_array(py, &out)
    }

    /// The sensing ranges it needs, (r, r_obstacle), m.
    #[getter]
    fn ranges(&self) -> (f64, f64) {
        let r = self.inner.ranges();
        (r.robots, r.obstacles)
    }

    /// The desired distance d, m.
    #[getter]
    fn desired_distance(&self) -> f64 {
        self.inner.params().d
    }

    /// Its parameters, as the JSON of `olfati_saber` in `scenario.json`.
    fn params_json(&self) -> String {
        serde_json::to_string(self.inner.params()).expect("parameters always serialize")
    }
}

/// Where a composite controller's base force comes from.
enum Base {
    /// A built-in controller (the scenario's).
    Builtin(Box<dyn Controller>),
    /// A Python callable `f(state) -> (N, 2) float64 array`.
    Python(Py<PyAny>),
    /// No base force (only the extra force).
    Zero,
}

/// The controller the bindings run: a base force, plus an extra force set from
/// Python (the PettingZoo env's actions), held until changed.
struct Composite {
    base: Base,
    /// The scenario has imperfect sensing (`State.sensed`).
    imperfect: bool,
    ranges: SensingRanges,
    r0: Option<f64>,
    extra: Arc<Mutex<Option<Vec<Vector2<f64>>>>>,
    error: Arc<Mutex<Option<PyErr>>>,
}

impl Composite {
    fn python_forces(f: &Py<PyAny>, snap: &Snapshot, imperfect: bool, out: &mut [Vector2<f64>]) -> PyResult<()> {
        Python::attach(|py| {
            let state = Py::new(py, PyState::from_snapshot(snap, imperfect))?;
            let r = f.bind(py).call1((state,))?;
            let v = read_vec2(&r, out.len(), "the controller's forces")?;
            out.copy_from_slice(&v);
            Ok(())
        })
    }
}

impl Controller for Composite {
    fn name(&self) -> &str {
        match &self.base {
            Base::Builtin(c) => c.name(),
            Base::Python(_) => "python",
            Base::Zero => "none",
        }
    }

    fn has_paper_stability_bound(&self) -> bool {
        matches!(&self.base, Base::Builtin(c) if c.has_paper_stability_bound())
    }

    fn ranges(&self) -> SensingRanges {
        self.ranges
    }

    fn desired_distance(&self) -> Option<f64> {
        self.r0
    }

    fn forces(&mut self, snap: &Snapshot, out: &mut [Vector2<f64>]) {
        match &mut self.base {
            Base::Builtin(c) => c.forces(snap, out),
            Base::Zero => out.fill(Vector2::zeros()),
            Base::Python(f) => {
                if let Err(e) = Self::python_forces(f, snap, self.imperfect, out) {
                    // A non-finite force stops the run at the guard; the caller
                    // then raises this error instead of the guard's.
                    out.fill(Vector2::new(f64::NAN, f64::NAN));
                    *self.error.lock().expect("not poisoned") = Some(e);
                }
            }
        }
        if let Some(extra) = self.extra.lock().expect("not poisoned").as_ref() {
            for (u, e) in out.iter_mut().zip(extra) {
                *u += e;
            }
        }
    }
}

type Shared<T> = Arc<Mutex<Option<T>>>;

/// Builds the composite controller from a Python `controller` argument: None (the
/// scenario's built-in), the string "none" (no base force) or a callable.
fn composite(
    scenario: &Scenario,
    controller: Option<&Bound<'_, PyAny>>,
    ranges: Option<(f64, f64)>,
) -> PyResult<(Composite, bool)> {
    let (base, python) = match controller {
        None => (Base::Builtin(scenario.controller()), false),
        Some(c) if c.extract::<String>().is_ok_and(|s| s == "none") => (Base::Zero, false),
        Some(c) if c.is_callable() => (Base::Python(c.clone().unbind()), true),
        Some(_) => {
            return Err(PyValueError::new_err(
                "controller must be None (the scenario's), \"none\" or a callable f(state) -> (N, 2) forces",
            ));
        }
    };
    let ranges = match ranges {
        None => scenario.sensing_ranges(),
        Some((robots, obstacles)) => {
            if !(robots.is_finite() && robots > 0.0 && obstacles.is_finite() && obstacles > 0.0) {
                return Err(PyValueError::new_err(format!(
                    "sensing_ranges must be two positive ranges, got ({robots}, {obstacles})"
                )));
            }
            SensingRanges { robots, obstacles }
        }
    };
    let r0 = match &base {
        Base::Builtin(c) => c.desired_distance(),
        // The spacing error of the scenario's own controller (d for olfati_saber, r0 for dang_horn).
        _ => scenario.controller().desired_distance(),
    };
    let c = Composite {
        base,
        imperfect: !scenario.imperfect.sensing.is_perfect(),
        ranges,
        r0,
        extra: Arc::new(Mutex::new(None)),
        error: Arc::new(Mutex::new(None)),
    };
    Ok((c, python))
}

/// A simulation of a scenario under the bindings' controller, and its handles.
struct Built {
    /// Borrows the scenario given to [`build_simulation`]: its owner keeps that
    /// `Arc` alive, never mutated, and drops this first.
    sim: swarmfind::sim::Simulation<'static>,
    extra: Shared<Vec<Vector2<f64>>>,
    error: Shared<PyErr>,
    /// The controller calls Python.
    python: bool,
    /// The desired distance of the spacing error.
    r0: Option<f64>,
}

/// The simulation of `scenario` on `kind` under the composite controller of
/// `controller` and `ranges` (as [`composite`]), on `threads` threads (1 or
/// more; 1 with a Python controller), handed to the backend and the simulation
/// as `swarmfind run --threads` does.
fn build_simulation(
    scenario: &Arc<Scenario>,
    kind: BackendKind,
    controller: Option<&Bound<'_, PyAny>>,
    ranges: Option<(f64, f64)>,
    threads: usize,
) -> PyResult<Built> {
    // SAFETY: the scenario lives in the `Arc`'s allocation, which the caller
    // keeps alive with the simulation and never mutates; the simulation, the
    // only borrower, is dropped first (the callers' field order) and never
    // handed out with the 'static lifetime.
    let s: &'static Scenario = unsafe { &*Arc::as_ptr(scenario) };
    let (ctrl, python) = composite(s, controller, ranges)?;
    if threads == 0 || (threads > 1 && python) {
        return Err(PyValueError::new_err(format!(
            "threads must be 1 or more, and 1 with a Python controller; got {threads}"
        )));
    }
    let pool = swarmfind::threads::run_pool(threads).map_err(to_py)?;
    let (extra, error, r0) = (ctrl.extra.clone(), ctrl.error.clone(), ctrl.r0);
    let b = backend::create_with_pool(kind, s, ctrl.ranges, pool.clone()).map_err(to_py)?;
    let rule: Box<dyn MembershipRule> = s.membership_rule();
    let mut sim = swarmfind::sim::Simulation::with_parts(s, b, Box::new(ctrl), rule);
    sim.set_threads(pool);
    Ok(Built {
        sim,
        extra,
        error,
        python,
        r0,
    })
}

/// Senses and classifies the state `sim` is in, then checks it (finite, and no
/// contact if that is required): what every simulation the bindings step does
/// after each step and once at the start.
fn sense_and_check(sim: &mut swarmfind::sim::Simulation, require_no_contact: bool) -> swarmfind::Result<()> {
    sim.observe();
    sim.check(require_no_contact)
}

/// Steps run between two looks at Python's signals (Ctrl-C): about a million
/// robot-steps, some milliseconds.
/// The most steps a simulation takes: its time is the step count times `dt`, and
/// counts beyond 2^53 are not whole in an f64.
const MAX_STEPS: u64 = 1 << 53;

/// `n` of `Simulation.step(n)`: a whole number, 0 or more, that keeps the step
/// count within [`MAX_STEPS`].
fn step_count(n: &Bound<'_, PyAny>, done: u64) -> PyResult<u64> {
    let bad = |why: &str| {
        PyValueError::new_err(format!(
            "step(n): n must be {why}, got {}",
            n.repr().map_or_else(|_| "?".to_string(), |r| r.to_string())
        ))
    };
    if n.is_instance_of::<pyo3::types::PyBool>() || !n.hasattr("__index__")? {
        return Err(bad("a whole number of steps (an int)"));
    }
    let k: i128 = n
        .call_method0("__index__")?
        .extract()
        .map_err(|_| bad("a whole number of steps that fits in 64 bits"))?;
    if k < 0 {
        return Err(bad("0 or more"));
    }
    if k > i128::from(MAX_STEPS - done.min(MAX_STEPS)) {
        return Err(bad(&format!(
            "at most {} more steps (2^53 in all)",
            MAX_STEPS - done.min(MAX_STEPS)
        )));
    }
    Ok(k as u64)
}

fn chunk_steps(robots: usize) -> u64 {
    (1_000_000 / robots.max(1) as u64).clamp(1, 10_000)
}

/// Ticks `run` up to `k` times; `false` once it is over.
fn ticks(run: &mut Run<'_>, k: u64) -> swarmfind::Result<bool> {
    for _ in 0..k {
        if !run.tick()? {
            return Ok(false);
        }
    }
    Ok(true)
}

fn backend_kind(name: &str) -> PyResult<BackendKind> {
    name.parse::<BackendKind>().map_err(PyValueError::new_err)
}

// ---------------------------------------------------------------- sweep

/// The runs of a sweep file, for `swarmfind.sweep`: `(keys, metrics, runs)`, with
/// `keys` the grid keys (sweep.csv's value columns), `metrics` the names of the
/// metric columns (summary.json fields), and one `(run_id, seed, cells, scenario,
/// backend)` per run, `scenario` the validated Scenario or the error message of
/// one that is not. The sweep is the file at `path`, or the TOML `text` (a sweep
/// given as a dict, as JSON: `json`), whose `base` is looked for in `dir`.
#[pyfunction]
#[pyo3(signature = (path = None, json = None, dir = None))]
#[allow(clippy::type_complexity)]
fn sweep_runs(
    py: Python<'_>,
    path: Option<PathBuf>,
    json: Option<&str>,
    dir: Option<PathBuf>,
) -> PyResult<(
    Vec<String>,
    Vec<&'static str>,
    Option<&'static str>,
    Vec<(usize, u64, Vec<String>, Py<PyAny>)>,
)> {
    use swarmfind::sweep::Sweep;
    let sweep = match (path, json) {
        (Some(p), None) => Sweep::from_file(&p).map_err(to_py)?,
        (None, Some(j)) => {
            let table: toml::Table = serde_json::from_str(j)
                .map_err(|e| ScenarioError::new_err(format!("<dict>: not a sweep table: {e}")))?;
            let text = toml::to_string(&table).map_err(|e| ScenarioError::new_err(format!("<dict>: {e}")))?;
            Sweep::from_toml(&text, "<dict>", &dir.unwrap_or_default()).map_err(to_py)?
        }
        _ => return Err(PyValueError::new_err("give a sweep file's path or a dict")),
    };
    let runs = (0..sweep.len())
        .map(|id| {
            let point = sweep.point(id);
            let scenario = match sweep.scenario(&point) {
                Ok(s) => Py::new(py, PyScenario { inner: Arc::new(s) })?.into_any(),
                Err(e) => pyo3::types::PyString::new(py, &e.to_string()).into_any().unbind(),
            };
            Ok((id, point.seed, sweep.cells(&point), scenario))
        })
        .collect::<PyResult<_>>()?;
    let metrics = swarmfind::record::Metric::ALL.iter().map(|m| m.name()).collect();
    Ok((sweep.keys(), metrics, sweep.backend.map(|b| b.name()), runs))
}

// ---------------------------------------------------------------- falsify

/// Runs the falsification file `file` as `swarmfind falsify` does; returns the text
/// of its `falsify.json`. With `out`, writes the command's outputs there too
/// (worst.toml, shrunk.toml, history.csv, falsify.json, figures/).
#[pyfunction]
#[pyo3(signature = (file, out = None, jobs = None, backend = None, full = false, compare_random = false, shrink = true))]
#[allow(clippy::too_many_arguments)]
fn falsify(
    py: Python<'_>,
    file: PathBuf,
    out: Option<PathBuf>,
    jobs: Option<usize>,
    backend: Option<&str>,
    full: bool,
    compare_random: bool,
    shrink: bool,
) -> PyResult<String> {
    let backend = backend.map(backend_kind).transpose()?;
    if jobs == Some(0) {
        return Err(PyValueError::new_err("jobs must be at least 1"));
    }
    let f = swarmfind::falsify::Falsification::from_file(&file).map_err(to_py)?;
    py.detach(|| {
        let found = swarmfind::falsify::search(
            &f,
            &swarmfind::falsify::SearchOptions {
                backend,
                jobs,
                full,
                compare_random,
                no_shrink: !shrink,
                progress: None,
            },
        )?;
        if let Some(dir) = &out {
            swarmfind::falsify::write(&f, &found, dir)?;
            swarmfind::plot::plot_falsify(dir)?;
        }
        Ok(
            serde_json::to_string_pretty(&swarmfind::falsify::record(&f, &found))
                .expect("plain data always serializes"),
        )
    })
    .map_err(to_py)
}

// ---------------------------------------------------------------- run

/// Collects the trajectory and metrics rows of a run, as the CSV writers write them.
#[derive(Default)]
struct Collector {
    t: Vec<f64>,
    robot: Vec<i64>,
    x: Vec<f64>,
    y: Vec<f64>,
    vx: Vec<f64>,
    vy: Vec<f64>,
    member: Vec<bool>,
    m_t: Vec<f64>,
    m_members: Vec<i64>,
    m_spacing: Vec<f64>,
    m_tracking: Vec<f64>,
    m_min_robot: Vec<f64>,
    m_min_obstacle: Vec<f64>,
    contacts: Vec<Contact>,
}

/// metrics.csv leaves a cell empty where a value is not defined; here it is NaN.
fn cell(x: Option<f64>) -> f64 {
    x.filter(|v| v.is_finite()).unwrap_or(f64::NAN)
}

impl Observer for Collector {
    fn step(&mut self, v: &View) -> swarmfind::Result<()> {
        if let Some(m) = v.instant {
            for (i, (p, u)) in v.positions.iter().zip(v.velocities).enumerate() {
                self.t.push(v.t);
                self.robot.push(i as i64);
                self.x.push(p.x);
                self.y.push(p.y);
                self.vx.push(u.x);
                self.vy.push(u.y);
                self.member.push(v.members[i]);
            }
            self.m_t.push(m.t);
            self.m_members.push(m.members as i64);
            self.m_spacing.push(cell(m.spacing_error));
            self.m_tracking.push(m.tracking_error);
            self.m_min_robot.push(cell(Some(m.min_robot_distance)));
            self.m_min_obstacle.push(cell(Some(m.min_obstacle_distance)));
        }
        Ok(())
    }

    fn finish(&mut self, end: &End) -> swarmfind::Result<()> {
        self.contacts = end.contacts.to_vec();
        Ok(())
    }
}

fn contacts_dict<'py>(py: Python<'py>, contacts: &[Contact]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item(
        "t_start",
        PyArray1::from_vec(py, contacts.iter().map(|c| c.t_start).collect()),
    )?;
    d.set_item(
        "t_end",
        PyArray1::from_vec(py, contacts.iter().map(|c| c.t_end.unwrap_or(f64::NAN)).collect()),
    )?;
    d.set_item("a", contacts.iter().map(|c| c.a.to_string()).collect::<Vec<_>>())?;
    d.set_item("b", contacts.iter().map(|c| c.b.to_string()).collect::<Vec<_>>())?;
    d.set_item(
        "max_depth",
        PyArray1::from_vec(py, contacts.iter().map(|c| c.max_depth).collect()),
    )?;
    Ok(d)
}

/// Runs a scenario to its end, as `swarmfind run` does; returns a dict with
/// `trajectory`, `metrics`, `contacts` (dicts of arrays), `summary_json` (the text
/// of summary.json) and `failure` (the error message of a failed run, or None).
#[pyfunction]
#[pyo3(signature = (scenario, backend = "rapier", out = None, controller = None, require_no_contact = false, sensing_ranges = None))]
fn run<'py>(
    py: Python<'py>,
    scenario: &PyScenario,
    backend: &str,
    out: Option<PathBuf>,
    controller: Option<&Bound<'py, PyAny>>,
    require_no_contact: bool,
    sensing_ranges: Option<(f64, f64)>,
) -> PyResult<Bound<'py, PyDict>> {
    let kind = backend_kind(backend)?;
    let s = scenario.inner.clone();
    let mut col = Collector::default();
    let custom = controller.is_some() || sensing_ranges.is_some();
    let (ctrl, python) = composite(&s, controller, sensing_ranges)?;
    let error = ctrl.error.clone();
    let outcome = {
        let mut b = Run::builder(&s)
            .backend_kind(kind)
            .require_no_contact(require_no_contact)
            .observer(Box::new(&mut col));
        if let Some(dir) = &out {
            b = b.out_dir(dir);
        }
        if custom {
            b = b.controller(Box::new(ctrl));
        }
        let mut r = b.start().map_err(to_py)?;
        let chunk = chunk_steps(s.robots.len());
        loop {
            let more = if python {
                ticks(&mut r, chunk)
            } else {
                let me = AssertSend(&mut r);
                py.detach(move || ticks(me.into_inner(), chunk))
            };
            if let Some(e) = error.lock().expect("not poisoned").take() {
                return Err(e);
            }
            if !more.map_err(to_py)? {
                break;
            }
            // Ctrl-C (KeyboardInterrupt) between chunks; the unfinished output files are removed.
            py.check_signals()?;
        }
        r.finish().map_err(to_py)?
    };
    let d = PyDict::new(py);
    let traj = PyDict::new(py);
    traj.set_item("t", PyArray1::from_vec(py, col.t))?;
    traj.set_item("robot", PyArray1::from_vec(py, col.robot))?;
    traj.set_item("x", PyArray1::from_vec(py, col.x))?;
    traj.set_item("y", PyArray1::from_vec(py, col.y))?;
    traj.set_item("vx", PyArray1::from_vec(py, col.vx))?;
    traj.set_item("vy", PyArray1::from_vec(py, col.vy))?;
    traj.set_item("member", PyArray1::from_vec(py, col.member))?;
    let met = PyDict::new(py);
    met.set_item("t", PyArray1::from_vec(py, col.m_t))?;
    met.set_item("members", PyArray1::from_vec(py, col.m_members))?;
    met.set_item("spacing_error", PyArray1::from_vec(py, col.m_spacing))?;
    met.set_item("tracking_error", PyArray1::from_vec(py, col.m_tracking))?;
    met.set_item("min_robot_distance", PyArray1::from_vec(py, col.m_min_robot))?;
    met.set_item("min_obstacle_distance", PyArray1::from_vec(py, col.m_min_obstacle))?;
    d.set_item("trajectory", traj)?;
    d.set_item("metrics", met)?;
    d.set_item("contacts", contacts_dict(py, &col.contacts)?)?;
    let summary = serde_json::to_string_pretty(&outcome.summary).expect("a summary always serializes");
    d.set_item("summary_json", summary)?;
    d.set_item("failure", outcome.failure.map(|e| e.to_string()))?;
    Ok(d)
}

// ---------------------------------------------------------------- simulation

/// One scenario on one backend, stepped from Python.
///
/// After construction and after every `step`, the current state has been sensed
/// and classified, so `members` and `state()` describe the state of `positions`.
#[pyclass(name = "Simulation", module = "swarmfind._swarmfind", unsendable, subclass)]
struct PySimulation {
    // Declared before `scenario`, so dropped first: it borrows the scenario.
    sim: swarmfind::sim::Simulation<'static>,
    metrics: Metrics,
    scenario: Arc<Scenario>,
    python: bool,
    extra: Shared<Vec<Vector2<f64>>>,
    error: Shared<PyErr>,
    require_no_contact: bool,
    failed: Option<String>,
    threads: usize,
}

impl PySimulation {
    /// Senses, classifies and checks the current state; the metrics take it in.
    fn take_in(&mut self) -> swarmfind::Result<()> {
        sense_and_check(&mut self.sim, self.require_no_contact)?;
        let sim = &self.sim;
        let b = sim.backend();
        if let Some(present) = sim.present() {
            self.metrics.set_present(present);
        }
        self.metrics.observe(
            sim.time(),
            b.positions(),
            sim.sensing(),
            sim.members(),
            sim.target().position,
            &self.scenario.obstacles,
            false,
        );
        Ok(())
    }

    fn one_step(&mut self) -> swarmfind::Result<()> {
        self.sim.advance()?;
        self.take_in()
    }

    /// The library's checkpoint of the simulation now, between two steps.
    fn checkpoint(&self) -> PyResult<Checkpoint> {
        if let Some(f) = &self.failed {
            return Err(SimulationError::new_err(format!(
                "the simulation failed earlier, and there is no state to save: {f}"
            )));
        }
        Checkpoint::of_simulation(&self.sim, &self.metrics, self.require_no_contact).map_err(to_py)
    }

    /// The simulation saved in `bytes` (a checkpoint of `Simulation.to_bytes`,
    /// named `name` in errors), set up again: on its scenario (or `scenario`,
    /// which must be the same one, its duration aside), backend, controller
    /// and ranges, its state and metrics put back.
    fn restore(
        py: Python<'_>,
        bytes: &[u8],
        name: &str,
        scenario: Option<&PyScenario>,
        controller: Option<&Bound<'_, PyAny>>,
        threads: usize,
    ) -> PyResult<Self> {
        let c = Checkpoint::from_bytes(bytes, Path::new(name)).map_err(to_py)?;
        let Some((saved_under, ranges)) = c.controller().map(|(n, r)| (n.to_string(), r)) else {
            return Err(PyValueError::new_err(format!(
                "{name}: checkpoint: a run's checkpoint (swarmfind run --checkpoint-every), not a Simulation's: \
                 resume it with `swarmfind resume`"
            )));
        };
        let s = match scenario {
            Some(s) => s.inner.clone(),
            None => match c.scenario().map_err(to_py)? {
                Some(s) => Arc::new(s),
                None => {
                    return Err(PyValueError::new_err(format!(
                        "{name}: checkpoint: it carries no scenario"
                    )));
                }
            },
        };
        // The controller as it was: a Python one is code, which the checkpoint
        // cannot hold, so the caller gives it again (pickling takes it along).
        let none = pyo3::types::PyString::new(py, "none").into_any();
        let controller = match (saved_under.as_str(), controller) {
            ("python", Some(f)) => Some(f.clone()),
            ("python", None) => {
                return Err(PyTypeError::new_err(format!(
                    "{name}: saved under a Python controller, which a checkpoint cannot hold: \
                     give it again (Simulation.load(path, controller=f)), or pickle the Simulation, which takes it along"
                )));
            }
            (other, Some(_)) => {
                return Err(PyTypeError::new_err(format!(
                    "{name}: saved under the controller `{other}`, not a Python one: load it without `controller`"
                )));
            }
            ("none", None) => Some(none),
            (_, None) => None,
        };
        let kind = backend_kind(&c.info.backend)?;
        let require_no_contact = c.info.require_no_contact;
        let built = build_simulation(
            &s,
            kind,
            controller.as_ref(),
            Some((ranges.robots, ranges.obstacles)),
            threads,
        )?;
        let mut sim = built.sim;
        let metrics = c.restore_simulation(&mut sim).map_err(to_py)?;
        Ok(PySimulation {
            sim,
            metrics,
            scenario: s,
            python: built.python,
            extra: built.extra,
            error: built.error,
            require_no_contact,
            failed: None,
            threads,
        })
    }
}

#[pymethods]
impl PySimulation {
    /// `Simulation(scenario, backend, controller, require_no_contact,
    /// sensing_ranges, threads)`; with `checkpoint` (the bytes of `to_bytes`,
    /// named `checkpoint_name` in errors), the saved simulation set up again
    /// (`scenario` may then be None: the one it carries), on its backend,
    /// controller and ranges; `backend`, `require_no_contact` and
    /// `sensing_ranges` must then be left out.
    #[new]
    #[pyo3(signature = (scenario = None, backend = None, controller = None, require_no_contact = false, sensing_ranges = None, threads = 1, checkpoint = None, checkpoint_name = None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        scenario: Option<&PyScenario>,
        backend: Option<&str>,
        controller: Option<&Bound<'_, PyAny>>,
        require_no_contact: bool,
        sensing_ranges: Option<(f64, f64)>,
        threads: usize,
        checkpoint: Option<&[u8]>,
        checkpoint_name: Option<&str>,
    ) -> PyResult<Self> {
        if let Some(bytes) = checkpoint {
            if backend.is_some() || require_no_contact || sensing_ranges.is_some() {
                return Err(PyValueError::new_err(
                    "a Simulation from a checkpoint runs on the backend, require_no_contact and sensing_ranges it was saved with",
                ));
            }
            let name = checkpoint_name.unwrap_or("(checkpoint)");
            return Self::restore(py, bytes, name, scenario, controller, threads);
        }
        let Some(scenario) = scenario else {
            return Err(PyTypeError::new_err("Simulation: a scenario is needed"));
        };
        let kind = backend_kind(backend.unwrap_or("rapier"))?;
        let s = &scenario.inner;
        // Threads inside each step, as `swarmfind run --threads`: the same results.
        let built = build_simulation(s, kind, controller, sensing_ranges, threads)?;
        let mut me = PySimulation {
            sim: built.sim,
            metrics: Metrics::new(s.total_robots(), built.r0),
            scenario: s.clone(),
            python: built.python,
            extra: built.extra,
            error: built.error,
            require_no_contact: require_no_contact || s.require_no_contact,
            failed: None,
            threads,
        };
        me.take_in().map_err(to_py)?;
        Ok(me)
    }

    /// The simulation's whole state now, as the bytes of a checkpoint
    /// (docs/CHECKPOINTS.md: its header, format version, length and CRC-32,
    /// the swarmfind version and the scenario's hash), with its scenario's
    /// record, controller and ranges, and its metrics; `Simulation.from_bytes`
    /// sets it up again. Under a Python controller the bytes name it only
    /// ("python"): it is given again on loading. `SimulationError` for a
    /// simulation that failed (there is no state to go on from).
    fn to_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let bytes = self.checkpoint()?.to_bytes().map_err(to_py)?;
        Ok(PyBytes::new(py, &bytes))
    }

    /// Writes `to_bytes` to the file `path`, atomically (a hidden temporary
    /// file beside it, synced, then renamed): a crash leaves the previous file
    /// or the new one whole. `Simulation.load(path)` reads it.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        self.checkpoint()?.write(&path).map_err(to_py)
    }

    /// Threads each step runs on.
    #[getter]
    fn threads(&self) -> usize {
        self.threads
    }

    /// Advances `n` steps (the GIL is released unless a Python controller must be
    /// called); `n` (default 1) is a whole number, 0 or more (`ValueError` otherwise). With
    /// `extra_force` ((N, 2), N, any float dtype or array-like), that force is added to the
    /// controller's on every robot during these steps. Raises `SimulationError`
    /// (and every later call does) if the simulation fails.
    #[pyo3(signature = (n = None, extra_force = None))]
    fn step(
        &mut self,
        py: Python<'_>,
        n: Option<&Bound<'_, PyAny>>,
        extra_force: Option<Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        if let Some(f) = &self.failed {
            return Err(SimulationError::new_err(format!("the simulation failed earlier: {f}")));
        }
        let n = n.map_or(Ok(1), |n| step_count(n, self.sim.steps_done()))?;
        let extra = extra_force
            .map(|a| read_vec2(&a, self.scenario.robots.len(), "extra_force"))
            .transpose()?;
        *self.extra.lock().expect("not poisoned") = extra;
        let chunk = chunk_steps(self.scenario.robots.len());
        let mut left = n;
        let mut result = Ok(());
        while left > 0 && result.is_ok() {
            let k = left.min(chunk);
            left -= k;
            result = if self.python {
                (0..k).try_for_each(|_| self.one_step())
            } else {
                let me = AssertSend(&mut *self);
                py.detach(move || {
                    let me = me.into_inner();
                    (0..k).try_for_each(|_| me.one_step())
                })
            };
            if result.is_ok() && left > 0 {
                // Ctrl-C between chunks: the state stays that of a whole step.
                if let Err(e) = py.check_signals() {
                    *self.extra.lock().expect("not poisoned") = None;
                    return Err(e);
                }
            }
        }
        *self.extra.lock().expect("not poisoned") = None;
        if let Err(e) = result {
            self.failed = Some(e.to_string());
            if let Some(pe) = self.error.lock().expect("not poisoned").take() {
                return Err(pe);
            }
            return Err(to_py(e));
        }
        Ok(())
    }

    /// Simulated time now, s.
    #[getter]
    fn time(&self) -> f64 {
        self.sim.time()
    }

    /// Steps taken.
    #[getter]
    fn steps_done(&self) -> u64 {
        self.sim.steps_done()
    }

    /// The scenario.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// The backend's name.
    #[getter]
    fn backend(&self) -> String {
        self.sim.backend().name().to_string()
    }

    /// The controller's name (`dang_horn`, `python`, `none`).
    #[getter]
    fn controller(&self) -> String {
        self.sim.controller().name().to_string()
    }

    /// Robot centres now, (N, 2), m.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vec2_array(py, self.sim.backend().positions())
    }

    /// Robot velocities now, (N, 2), m/s.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vec2_array(py, self.sim.backend().velocities())
    }

    /// Membership flags of the current state.
    #[getter]
    fn members<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        PyArray1::from_slice(py, self.sim.members())
    }

    /// The forces of the last step, (N, 2), N (zeros before the first).
    #[getter]
    fn forces<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        vec2_array(py, self.sim.forces())
    }

    /// Every contact so far: a dict of t_start, t_end (NaN while touching), a, b, max_depth.
    #[getter]
    fn contacts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        contacts_dict(py, self.sim.backend().contacts())
    }

    /// Number of contacts so far.
    #[getter]
    fn n_contacts(&self) -> usize {
        self.sim.backend().contacts().len()
    }

    /// The current state drawn as an (height, width, 3) uint8 RGB image: robots
    /// at their size (members blue, free orange), links between sensed
    /// neighbours, obstacles, the target (a red ring). `view` is
    /// `(xmin, ymin, xmax, ymax)` in m; by default everything is in view.
    #[pyo3(signature = (width = 640, height = 480, view = None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
        view: Option<(f64, f64, f64, f64)>,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        render(py, &self.sim, &self.scenario, width, height, view)
    }

    /// The current sensed state, as a controller sees it: under imperfect sensing
    /// (`[sensing]`) the sensed sets and observations, as the built-in controller
    /// gets them (`state().sensed` is then True).
    fn state(&self) -> PyState {
        let sim = &self.sim;
        let b = sim.backend();
        PyState::from_snapshot(
            &Snapshot {
                t: sim.time(),
                positions: b.positions(),
                velocities: b.velocities(),
                target: sim.target(),
                sensing: sim.perceived(),
                members: sim.members(),
            },
            !self.scenario.imperfect.sensing.is_perfect(),
        )
    }

    /// Every robot's observation in the PettingZoo env and the VecEnv
    /// (`swarmfind.env`), (N, 5 + 5 k) float32: its position and velocity
    /// relative to the target's and its membership flag, then its `k` nearest
    /// sensed neighbours (nearest first) as `(dx, dy, dvx, dvy, 1)` relative to
    /// it, zero rows where it has fewer.
    #[pyo3(signature = (k_neighbours = 4))]
    fn observations<'py>(&self, py: Python<'py>, k_neighbours: usize) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let n = self.scenario.robots.len();
        let width = learn::checked_width(k_neighbours)?;
        let mut out = vec![0.0f32; n * width];
        learn::observe(&self.sim, k_neighbours, &mut out, &mut Vec::new());
        Ok(Array2::from_shape_vec((n, width), out)
            .expect("n x width values")
            .into_pyarray(py))
    }

    /// Every robot's reward in the PettingZoo env and the VecEnv, (N,) float64:
    /// `-(spacing_weight * e_i + tracking_weight * |centroid - target| +
    /// contact_penalty * c_i)`, `e_i` the mean of `| |p_j - p_i| - r0 |` over i's
    /// sensed neighbours (`r0` without any), `c_i` the contacts of robot i in
    /// `contacts` from entry `since` on.
    #[pyo3(signature = (r0, spacing_weight = 1.0, tracking_weight = 1.0, contact_penalty = 100.0, since = 0))]
    fn rewards<'py>(
        &self,
        py: Python<'py>,
        r0: f64,
        spacing_weight: f64,
        tracking_weight: f64,
        contact_penalty: f64,
        since: usize,
    ) -> Bound<'py, PyArray1<f64>> {
        let w = learn::RewardWeights {
            r0,
            spacing: spacing_weight,
            tracking: tracking_weight,
            contact: contact_penalty,
        };
        let mut out = vec![0.0; self.scenario.robots.len()];
        learn::reward(&self.sim, w, &mut { since }, &mut out);
        PyArray1::from_vec(py, out)
    }

    /// Separations over the run so far: (min centre-to-centre distance, min
    /// centre-to-surface distance), m, within the sensing ranges (inf if none).
    #[getter]
    fn min_distances(&self) -> (f64, f64) {
        (self.metrics.min_robot_distance, self.metrics.min_obstacle_distance)
    }

    /// First time each robot was a member, s (None where never).
    #[getter]
    fn first_member_time(&self) -> Vec<Option<f64>> {
        self.metrics.first_member_time.clone()
    }
}

/// `sim` drawn as an (height, width, 3) uint8 RGB image (`Simulation.render`).
fn render<'py>(
    py: Python<'py>,
    sim: &swarmfind::sim::Simulation,
    scenario: &Scenario,
    width: u32,
    height: u32,
    view: Option<(f64, f64, f64, f64)>,
) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
    use swarmfind::plot::frame::{self, Frame, View};
    let positions = sim.backend().positions();
    let neighbours = &sim.sensing().neighbours;
    let links: Vec<(u32, u32)> = (0..neighbours.len())
        .flat_map(|i| {
            neighbours
                .of(i)
                .iter()
                .filter(move |&&j| (i as u32) < j)
                .map(move |&j| (i as u32, j))
        })
        .collect();
    let default_radius = scenario.robots.first().map_or(1.0, |r| r.radius);
    let radii: Vec<f64> = (0..positions.len())
        .map(|i| scenario.robots.get(i).map_or(default_radius, |r| r.radius))
        .collect();
    let f = Frame {
        positions,
        radii: &radii,
        members: sim.members(),
        present: sim.present(),
        links: &links,
        target: sim.target().position,
        obstacles: &scenario.obstacles,
    };
    let view = match view {
        Some((x0, y0, x1, y1)) if x1 > x0 && y1 > y0 => View {
            min: Vector2::new(x0, y0),
            max: Vector2::new(x1, y1),
        },
        Some(v) => {
            return Err(PyValueError::new_err(format!(
                "view must be (xmin, ymin, xmax, ymax) with xmax > xmin and ymax > ymin, got {v:?}"
            )));
        }
        None => View::fit(&f),
    };
    let rgb = frame::draw(&f, view, width, height).map_err(|e| PyValueError::new_err(e.to_string()))?;
    let image = numpy::ndarray::Array3::from_shape_vec((height as usize, width as usize, 3), rgb)
        .expect("draw gives height x width x 3 bytes");
    Ok(image.into_pyarray(py))
}

/// The extension module.
#[pymodule]
fn _swarmfind(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ScenarioError", m.py().get_type::<ScenarioError>())?;
    m.add("SimulationError", m.py().get_type::<SimulationError>())?;
    m.add_class::<PyScenario>()?;
    m.add_class::<PyState>()?;
    m.add_class::<PyDangHorn>()?;
    m.add_class::<PyOlfatiSaber>()?;
    m.add_class::<PySimulation>()?;
    m.add_class::<learn::EnvBatch>()?;
    m.add_function(wrap_pyfunction!(run, m)?)?;
    m.add_function(wrap_pyfunction!(falsify, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_runs, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
