//! What the learning environments read off a simulation, and a batch of
//! simulations stepped together.
//!
//! [`observe`] and [`reward`] are the one definition of an agent's observation
//! and reward: `Simulation.observations` / `Simulation.rewards` (the PettingZoo
//! env's) and [`EnvBatch`] (the `VecEnv`'s) both call them, so the two envs see
//! the same numbers to the bit. `python/swarmfind/env.py` documents them.

use std::sync::Arc;

use nalgebra::Vector2;
use numpy::{PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyString;
use rayon::prelude::*;

use swarmfind::backend::{BackendKind, Body};
use swarmfind::control::Sensing;
use swarmfind::record::Metrics;
use swarmfind::scenario::Scenario;
use swarmfind::sim::{Checkpoint, Simulation};

use crate::{PyScenario, Shared, SimulationError, backend_kind, build_simulation, sense_and_check, to_py};

/// Entries of a robot's own part of its observation: `(x - x_t, y - y_t, vx - vx_t,
/// vy - vy_t, member)`.
pub(crate) const OBS_OWN: usize = 5;
/// Entries per neighbour row: `(dx, dy, dvx, dvy, 1)`.
pub(crate) const OBS_PER_NEIGHBOUR: usize = 5;

/// The most neighbour rows an observation may have.
pub(crate) const MAX_K: usize = 1 << 20;

/// The length of one agent's observation with `k` neighbour rows.
pub(crate) fn observation_width(k: usize) -> usize {
    OBS_OWN + OBS_PER_NEIGHBOUR * k
}

/// [`observation_width`] of a `k` from Python, at most [`MAX_K`].
pub(crate) fn checked_width(k: usize) -> PyResult<usize> {
    if k > MAX_K {
        return Err(PyValueError::new_err(format!(
            "k_neighbours must be at most {MAX_K}, got {k}"
        )));
    }
    Ok(observation_width(k))
}

/// What robot `i` sensed of its neighbour entry `e` (position, velocity): the
/// observation under imperfect sensing, else the neighbour's true state.
pub(crate) fn sensed(
    s: &Sensing,
    pos: &[Vector2<f64>],
    vel: &[Vector2<f64>],
    e: usize,
) -> (Vector2<f64>, Vector2<f64>) {
    match s.observed.get(e) {
        Some(o) => (o.position, o.velocity),
        None => {
            let j = s.neighbours.indices[e] as usize;
            (pos[j], vel[j])
        }
    }
}

/// Writes the observation of each of the first `out.len() / width` robots into
/// its row of `out`: its own state relative to the target's and its membership,
/// then its `k` nearest sensed neighbours (nearest first, ties in index order)
/// relative to it, zero rows where it has fewer. `order` is scratch memory.
pub(crate) fn observe(sim: &Simulation, k: usize, out: &mut [f32], order: &mut Vec<(f64, u32)>) {
    let b = sim.backend();
    let (pos, vel) = (b.positions(), b.velocities());
    let target = sim.target();
    let members = sim.members();
    let sensing = sim.perceived();
    let offsets = &sensing.neighbours.offsets;
    for (i, o) in out.chunks_exact_mut(observation_width(k)).enumerate() {
        o.fill(0.0);
        let (p, v) = (pos[i], vel[i]);
        o[0] = (p.x - target.position.x) as f32;
        o[1] = (p.y - target.position.y) as f32;
        o[2] = (v.x - target.velocity.x) as f32;
        o[3] = (v.y - target.velocity.y) as f32;
        o[4] = if members[i] { 1.0 } else { 0.0 };
        if k == 0 {
            continue;
        }
        order.clear();
        for e in offsets[i] as usize..offsets[i + 1] as usize {
            let d = sensed(sensing, pos, vel, e).0 - p;
            order.push(((d.x * d.x + d.y * d.y).sqrt(), e as u32));
        }
        // A stable sort: equal distances keep the sets' ascending index order.
        order.sort_by(|a, b| a.0.total_cmp(&b.0));
        for (row, &(_, e)) in o[OBS_OWN..].chunks_exact_mut(OBS_PER_NEIGHBOUR).zip(order.iter()) {
            let (q, u) = sensed(sensing, pos, vel, e as usize);
            row[0] = (q.x - p.x) as f32;
            row[1] = (q.y - p.y) as f32;
            row[2] = (u.x - v.x) as f32;
            row[3] = (u.y - v.y) as f32;
            row[4] = 1.0;
        }
    }
}

/// The weights of the reward (see `python/swarmfind/env.py`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct RewardWeights {
    /// The desired distance r0 of the spacing error, m.
    pub r0: f64,
    pub spacing: f64,
    pub tracking: f64,
    pub contact: f64,
}

/// Writes the reward of each of the first `out.len()` robots:
/// `-(spacing * e_i + tracking * |centroid - target| + contact * c_i)`, with `e_i`
/// the mean of `| |p_j - p_i| - r0 |` over i's sensed neighbours (r0 without
/// any), the centroid that of every robot, and `c_i` the contacts of robot i
/// that began since the first `*contacts_seen`; then marks them all seen.
pub(crate) fn reward(sim: &Simulation, w: RewardWeights, contacts_seen: &mut usize, out: &mut [f64]) {
    let pos = sim.backend().positions();
    let mut sum = Vector2::zeros();
    for p in pos {
        sum += p;
    }
    let tracking = (sum / pos.len() as f64 - sim.target().position).norm();
    let mut hits = vec![0u32; out.len()];
    let contacts = sim.backend().contacts();
    for c in &contacts[(*contacts_seen).min(contacts.len())..] {
        for body in [c.a, c.b] {
            if let Body::Robot(r) = body
                && let Some(h) = hits.get_mut(r as usize)
            {
                *h += 1;
            }
        }
    }
    *contacts_seen = contacts.len();
    let nb = &sim.perceived().neighbours;
    for (i, r) in out.iter_mut().enumerate() {
        let row = &nb.indices[nb.offsets[i] as usize..nb.offsets[i + 1] as usize];
        let spacing = if row.is_empty() {
            w.r0
        } else {
            let total: f64 = row
                .iter()
                .map(|&j| ((pos[j as usize] - pos[i]).norm() - w.r0).abs())
                .sum();
            total / row.len() as f64
        };
        *r = -(w.spacing * spacing + w.tracking * tracking + w.contact * f64::from(hits[i]));
    }
}

// ---------------------------------------------------------------- batch

/// One environment of a batch: a simulation and what its episode has seen.
struct Env {
    // Declared before `scenario`, so dropped first: it borrows the scenario.
    sim: Simulation<'static>,
    extra: Shared<Vec<Vector2<f64>>>,
    require_no_contact: bool,
    contacts_seen: usize,
    /// The episode ended in a failure: the environment steps no more.
    failed: bool,
    scenario: Arc<Scenario>,
}

impl Env {
    /// `steps` steps under the extra force `action` (N x 2 values), then the
    /// observations and rewards of the new state. A failure ends the episode:
    /// its message is returned, the state is the one it failed in.
    fn step(
        &mut self,
        steps: u64,
        action: &[f64],
        k: usize,
        w: RewardWeights,
        obs: &mut [f32],
        rew: &mut [f64],
    ) -> Option<String> {
        let force = action.chunks_exact(2).map(|f| Vector2::new(f[0], f[1])).collect();
        *self.extra.lock().expect("not poisoned") = Some(force);
        let mut failure = None;
        for _ in 0..steps {
            let r = self
                .sim
                .advance()
                .and_then(|()| sense_and_check(&mut self.sim, self.require_no_contact));
            if let Err(e) = r {
                self.failed = true;
                failure = Some(e.to_string());
                break;
            }
        }
        observe(&self.sim, k, obs, &mut Vec::new());
        reward(&self.sim, w, &mut self.contacts_seen, rew);
        failure
    }
}

/// E environments of one scenario, stepped together over a thread pool with
/// the GIL released; observations and rewards written in place into the
/// caller's arrays. The engine of `swarmfind.VecEnv` (python/swarmfind/vector.py),
/// which owns the episodes, seeds and resets.
#[pyclass(name = "EnvBatch", module = "swarmfind._swarmfind", unsendable)]
pub(crate) struct EnvBatch {
    envs: Vec<Option<Env>>,
    agents: usize,
    kind: BackendKind,
    /// No built-in controller: the action is the whole force.
    force_mode: bool,
    k: usize,
    steps_per_action: u64,
    weights: RewardWeights,
    require_no_contact: bool,
    pool: rayon::ThreadPool,
}

#[pymethods]
impl EnvBatch {
    /// `num_envs` environments of `agents` robots each, all empty until
    /// `reset_env`; `threads` workers (at least 1).
    #[new]
    #[allow(clippy::too_many_arguments)]
    #[pyo3(signature = (num_envs, agents, backend, force_mode, k, steps_per_action, r0, spacing_weight, tracking_weight, contact_penalty, require_no_contact, threads))]
    fn new(
        num_envs: usize,
        agents: usize,
        backend: &str,
        force_mode: bool,
        k: usize,
        steps_per_action: u64,
        r0: f64,
        spacing_weight: f64,
        tracking_weight: f64,
        contact_penalty: f64,
        require_no_contact: bool,
        threads: usize,
    ) -> PyResult<Self> {
        if num_envs == 0 || threads == 0 || steps_per_action == 0 {
            return Err(PyValueError::new_err(
                "num_envs, threads and steps_per_action must be 1 or more",
            ));
        }
        checked_width(k)?;
        let pool = swarmfind::threads::pool(threads).map_err(to_py)?;
        Ok(EnvBatch {
            envs: (0..num_envs).map(|_| None).collect(),
            agents,
            kind: backend_kind(backend)?,
            force_mode,
            k,
            steps_per_action,
            weights: RewardWeights {
                r0,
                spacing: spacing_weight,
                tracking: tracking_weight,
                contact: contact_penalty,
            },
            require_no_contact,
            pool,
        })
    }

    /// Starts environment `i` afresh on `scenario` (its episode's start and
    /// seed) and writes its observations into `obs[i]`.
    fn reset_env(
        &mut self,
        py: Python<'_>,
        i: usize,
        scenario: &PyScenario,
        obs: &Bound<'_, PyArray3<f32>>,
    ) -> PyResult<()> {
        self.index(i)?;
        if scenario.inner.robots.len() != self.agents {
            return Err(PyValueError::new_err(format!(
                "the scenario has {} robots, the batch {}",
                scenario.inner.robots.len(),
                self.agents
            )));
        }
        let controller = self.force_mode.then(|| PyString::new(py, "none").into_any());
        let built = build_simulation(&scenario.inner, self.kind, controller.as_ref(), None, 1)?;
        let mut env = Env {
            sim: built.sim,
            extra: built.extra,
            require_no_contact: self.require_no_contact || scenario.inner.require_no_contact,
            contacts_seen: 0,
            failed: false,
            scenario: scenario.inner.clone(),
        };
        sense_and_check(&mut env.sim, env.require_no_contact).map_err(to_py)?;
        self.place(i, env, obs)
    }

    /// Steps every environment `steps_per_action` steps under `actions`
    /// ((E, N, 2) float64, the extra or whole force), then writes the new
    /// observations into `obs` ((E, N, W) float32) and the rewards into `rewards`
    /// ((E, N) float64). An environment whose episode failed before is not
    /// stepped (its rows stay). Returns the environments that failed in this
    /// step, as `(index, message)`.
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray3<'_, f64>,
        obs: &Bound<'_, PyArray3<f32>>,
        rewards: &Bound<'_, PyArray2<f64>>,
    ) -> PyResult<Vec<(usize, String)>> {
        let (e, n, width) = (self.envs.len(), self.agents, observation_width(self.k));
        if actions.shape() != [e, n, 2] {
            return Err(PyValueError::new_err(format!(
                "actions: expected shape ({e}, {n}, 2), got {:?}",
                actions.shape()
            )));
        }
        if let Some(i) = self.envs.iter().position(|x| x.is_none()) {
            return Err(PyValueError::new_err(format!("environment {i} was never reset")));
        }
        let actions = actions
            .as_slice()
            .map_err(|_| PyValueError::new_err("actions must be C-contiguous"))?;
        let mut obs = self.writable(obs, "obs")?;
        if rewards.shape() != [e, n] {
            return Err(PyValueError::new_err(format!(
                "rewards: expected shape ({e}, {n}), got {:?}",
                rewards.shape()
            )));
        }
        let mut rewards = rewards
            .try_readwrite()
            .map_err(|e| PyValueError::new_err(format!("rewards: not writable: {e}")))?;
        let obs = obs
            .as_slice_mut()
            .map_err(|_| PyValueError::new_err("obs must be C-contiguous"))?;
        let rewards = rewards
            .as_slice_mut()
            .map_err(|_| PyValueError::new_err("rewards must be C-contiguous"))?;
        let (steps, k, w) = (self.steps_per_action, self.k, self.weights);
        let (envs, pool) = (&mut self.envs, &self.pool);
        let failures: Vec<Option<String>> = py.detach(move || {
            pool.install(|| {
                envs.par_iter_mut()
                    .zip(actions.par_chunks_exact(n * 2))
                    .zip(obs.par_chunks_exact_mut(n * width))
                    .zip(rewards.par_chunks_exact_mut(n))
                    .map(|(((env, a), o), r)| {
                        let env = env.as_mut().expect("every env was reset");
                        if env.failed {
                            None
                        } else {
                            env.step(steps, a, k, w, o, r)
                        }
                    })
                    .collect()
            })
        });
        Ok(failures
            .into_iter()
            .enumerate()
            .filter_map(|(i, f)| f.map(|m| (i, m)))
            .collect())
    }

    /// Environment `i`'s state now, as the bytes of a checkpoint (as
    /// `Simulation.to_bytes`, with fresh metrics: the batch keeps none), and
    /// how many of its contacts its rewards have counted. `SimulationError` for
    /// an environment whose episode failed.
    fn save_env<'py>(&self, py: Python<'py>, i: usize) -> PyResult<(Bound<'py, pyo3::types::PyBytes>, usize)> {
        let env = self.env(i)?;
        if env.failed {
            return Err(SimulationError::new_err(format!(
                "environment {i} failed, and there is no state to save"
            )));
        }
        let sim = &env.sim;
        let metrics = Metrics::new(sim.scenario().total_robots(), sim.controller().desired_distance());
        let c = Checkpoint::of_simulation(sim, &metrics, env.require_no_contact).map_err(to_py)?;
        let bytes = c.to_bytes().map_err(to_py)?;
        Ok((pyo3::types::PyBytes::new(py, &bytes), env.contacts_seen))
    }

    /// Puts environment `i` in the state saved in `bytes` (of `save_env`, or
    /// `Simulation.to_bytes` of a simulation of this batch's kind: backend and
    /// action mode), its rewards having counted `contacts_seen` contacts, and
    /// writes its observations into `obs[i]`.
    fn restore_env(
        &mut self,
        py: Python<'_>,
        i: usize,
        bytes: &[u8],
        contacts_seen: usize,
        obs: &Bound<'_, PyArray3<f32>>,
    ) -> PyResult<()> {
        self.index(i)?;
        let c = Checkpoint::from_bytes(bytes, std::path::Path::new("(state)")).map_err(to_py)?;
        let scenario = match c.scenario().map_err(to_py)? {
            Some(s) => Arc::new(s),
            None => {
                return Err(PyValueError::new_err(
                    "(state): checkpoint: a run's checkpoint, not an environment's",
                ));
            }
        };
        if scenario.robots.len() != self.agents {
            return Err(PyValueError::new_err(format!(
                "(state): the saved scenario has {} robots, the batch {}",
                scenario.robots.len(),
                self.agents
            )));
        }
        let require_no_contact = c.info.require_no_contact;
        let controller = self.force_mode.then(|| PyString::new(py, "none").into_any());
        let built = build_simulation(&scenario, self.kind, controller.as_ref(), None, 1)?;
        let mut sim = built.sim;
        c.restore_simulation(&mut sim).map_err(to_py)?;
        let env = Env {
            sim,
            extra: built.extra,
            require_no_contact,
            contacts_seen,
            failed: false,
            scenario,
        };
        self.place(i, env, obs)
    }

    /// Environment `i`'s robot centres, (N, 2), m.
    fn positions<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(crate::vec2_array(py, self.env(i)?.sim.backend().positions()))
    }

    /// Environment `i`'s robot velocities, (N, 2), m/s.
    fn velocities<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray2<f64>>> {
        Ok(crate::vec2_array(py, self.env(i)?.sim.backend().velocities()))
    }

    /// Environment `i`'s membership flags.
    fn members<'py>(&self, py: Python<'py>, i: usize) -> PyResult<Bound<'py, PyArray1<bool>>> {
        Ok(PyArray1::from_slice(py, self.env(i)?.sim.members()))
    }

    /// Environment `i`'s simulated time, s.
    fn time(&self, i: usize) -> PyResult<f64> {
        Ok(self.env(i)?.sim.time())
    }

    /// Environment `i` drawn as an (height, width, 3) uint8 frame, as `Simulation.render`.
    #[pyo3(signature = (i, width = 640, height = 480, view = None))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        i: usize,
        width: u32,
        height: u32,
        view: Option<(f64, f64, f64, f64)>,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        let env = self.env(i)?;
        crate::render(py, &env.sim, &env.scenario, width, height, view)
    }
}

impl EnvBatch {
    /// Puts `env` in slot `i` and writes its observations into `obs[i]`.
    fn place(&mut self, i: usize, env: Env, obs: &Bound<'_, PyArray3<f32>>) -> PyResult<()> {
        let mut o = self.writable(obs, "obs")?;
        let all = o
            .as_slice_mut()
            .map_err(|_| PyValueError::new_err("obs must be C-contiguous"))?;
        let width = self.agents * observation_width(self.k);
        observe(&env.sim, self.k, &mut all[i * width..(i + 1) * width], &mut Vec::new());
        self.envs[i] = Some(env);
        Ok(())
    }

    /// `obs` for writing: of shape (E, N, W), not borrowed elsewhere, writeable.
    fn writable<'py>(
        &self,
        obs: &Bound<'py, PyArray3<f32>>,
        what: &str,
    ) -> PyResult<numpy::PyReadwriteArray3<'py, f32>> {
        let want = [self.envs.len(), self.agents, observation_width(self.k)];
        if obs.shape() != want {
            return Err(PyValueError::new_err(format!(
                "{what}: expected shape {want:?}, got {:?}",
                obs.shape()
            )));
        }
        obs.try_readwrite()
            .map_err(|e| PyValueError::new_err(format!("{what}: not writable: {e}")))
    }

    fn index(&self, i: usize) -> PyResult<()> {
        if i < self.envs.len() {
            Ok(())
        } else {
            Err(PyIndexError::new_err(format!(
                "environment {i} of a batch of {}",
                self.envs.len()
            )))
        }
    }

    fn env(&self, i: usize) -> PyResult<&Env> {
        self.index(i)?;
        self.envs[i]
            .as_ref()
            .ok_or_else(|| SimulationError::new_err(format!("environment {i} was never reset")))
    }
}
