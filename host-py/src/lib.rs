//! `soccerlab._core`: the pyo3 module under the `soccerlab` Python package (DESIGN.md,
//! "Hosts"). Thin: it builds environments of the core ([`soccerlab_core::systems::AnyEnv`])
//! from names and a few keyword arguments, steps them, and copies rewards and observations
//! into NumPy arrays. The Gymnasium and PettingZoo classes are Python (`python/soccerlab/`).
//!
//! - [`PyEnv`] (`Env` in Python): one environment, any system, every agent's action per step.
//! - [`PyVecEnv`] (`VecEnv`): `n` copies stepped inside Rust, with automatic resets, filling
//!   `(n, agents, observation_len)` observations in one call.
//!
//! Errors of the core (an action out of range, a wrong number of actions, a bad
//! configuration) become `ValueError` with the core's message; nothing panics on user input.

#![forbid(unsafe_code)]

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use soccerlab_core::env::Env as _;
use soccerlab_core::rng::Rng;
use soccerlab_core::systems::AnyEnv;
use soccerlab_core::{fixture, grid, pen, pitch};

fn value_error(e: impl core::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Every agent's observation of `env` into `out`, one row of `observation_len` per agent.
fn observe_rows(env: &AnyEnv, out: &mut [f32]) -> Result<(), String> {
    let len = env.observation_len().max(1);
    for (i, row) in out.chunks_mut(len).enumerate().take(env.agents()) {
        env.observe(i, row).map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// One environment of any system (Python: `soccerlab._core.Env`).
#[pyclass(name = "Env", module = "soccerlab._core")]
#[derive(Clone)]
pub struct PyEnv {
    env: AnyEnv,
    rewards: Vec<f32>,
}

impl PyEnv {
    fn new(env: AnyEnv) -> PyEnv {
        let agents = env.agents();
        PyEnv {
            env,
            rewards: vec![0.0; agents],
        }
    }

    fn actions_u32(&self, actions: &[i64]) -> PyResult<Vec<u32>> {
        actions
            .iter()
            .enumerate()
            .map(|(i, &a)| {
                u32::try_from(a).map_err(|_| {
                    value_error(format!("action {a} of agent {i} is negative or too large"))
                })
            })
            .collect()
    }
}

#[pymethods]
impl PyEnv {
    /// Grid Soccer: `preset` "paper" (Desai 2015) or "gss" (Grid Soccer Simulator);
    /// `team_size` players a side (1-11); optional field size. With `opponent` ("random" or
    /// "hc", GSS's hand-coded agent) the right team is played by it and only the left
    /// team's players are agents.
    #[staticmethod]
    #[pyo3(signature = (preset = "paper", team_size = 1, rows = None, cols = None, opponent = None))]
    fn grid(
        preset: &str,
        team_size: u8,
        rows: Option<u8>,
        cols: Option<u8>,
        opponent: Option<&str>,
    ) -> PyResult<PyEnv> {
        let mut cfg = grid::Config::preset(grid::Preset::from_name(preset).map_err(value_error)?);
        cfg.team_size = team_size;
        cfg.rows = rows.unwrap_or(cfg.rows);
        cfg.cols = cols.unwrap_or(cfg.cols);
        let game = grid::Game::new(cfg).map_err(value_error)?;
        Ok(PyEnv::new(match opponent {
            None => game.into(),
            Some(name) => {
                let o = grid::versus::Opponent::from_name(name).ok_or_else(|| {
                    value_error(format!(
                        "unknown grid opponent {name:?} (known: random, hc)"
                    ))
                })?;
                grid::versus::Versus::new(game, o).into()
            }
        }))
    }

    /// Pen Football: `mode` "two_player" (red and blue both agents), "versus" (red against
    /// the `opponent` bot: dummy, random, atul), "drill" (`drill` by name, `par` its
    /// parameter, default the middle of its range) or "curriculum"; `preset` "default" or
    /// "classic".
    #[staticmethod]
    #[pyo3(signature = (mode = "two_player", preset = "default", opponent = "atul", drill = "shoot_left", par = None))]
    fn pen(
        mode: &str,
        preset: &str,
        opponent: &str,
        drill: &str,
        par: Option<f32>,
    ) -> PyResult<PyEnv> {
        let preset = match preset {
            "default" => pen::Preset::Default,
            "classic" => pen::Preset::Classic,
            p => {
                return Err(value_error(format!(
                    "unknown pen preset {p:?} (known: default, classic)"
                )));
            }
        };
        let cfg = match mode {
            "two_player" => pen::env::Config::two_player(preset),
            "versus" => {
                let bot = pen::env::Bot::from_name(opponent).ok_or_else(|| {
                    value_error(format!(
                        "unknown pen opponent {opponent:?} (known: dummy, random, atul)"
                    ))
                })?;
                pen::env::Config::versus(preset, bot)
            }
            "drill" => {
                let d = pen::drill::Drill::from_name(drill).map_err(value_error)?;
                let (lo, hi) = d.par_range();
                pen::env::Config::drill_named(preset, drill, par.unwrap_or(0.5 * (lo + hi)))
                    .map_err(value_error)?
            }
            "curriculum" => pen::env::Config::curriculum(preset),
            m => {
                return Err(value_error(format!(
                    "unknown pen mode {m:?} (known: two_player, versus, drill, curriculum)"
                )));
            }
        };
        Ok(PyEnv::new(
            pen::env::Env::new(cfg).map_err(value_error)?.into(),
        ))
    }

    /// The pitch: the 4-vs-8 attack of the seed paper from its default start, with the
    /// environment knobs most often changed.
    #[staticmethod]
    #[pyo3(signature = (attacker_speed = 5.0, difficulty = 0.6, offside = true, max_steps = 100, tackle_scale = 1.0))]
    fn pitch(
        attacker_speed: f32,
        difficulty: f32,
        offside: bool,
        max_steps: u32,
        tackle_scale: f32,
    ) -> PyResult<PyEnv> {
        let cfg = pitch::env::Config {
            attacker_speed,
            difficulty,
            offside,
            max_steps,
            tackle_scale,
            ..Default::default()
        };
        Ok(PyEnv::new(
            pitch::env::Env::new(cfg).map_err(value_error)?.into(),
        ))
    }

    /// The environment of a golden fixture scenario (`soccerlab._core.fixtures()`), not yet
    /// reset: replaying the fixture's actions must reproduce its digests.
    #[staticmethod]
    fn fixture(name: &str) -> PyResult<PyEnv> {
        let s = fixture::find(name)
            .ok_or_else(|| value_error(format!("no fixture scenario named {name:?}")))?;
        let env = s.env().ok_or_else(|| {
            value_error(format!(
                "fixture {name:?} is a training scenario, not an environment"
            ))
        })?;
        Ok(PyEnv::new(env))
    }

    /// `grid`, `pen` or `pitch`.
    #[getter]
    fn system(&self) -> &'static str {
        self.env.system()
    }

    /// The built-in grid team the agents play against (`random`, `hc`), if any.
    #[getter]
    fn opponent(&self) -> Option<&'static str> {
        match &self.env {
            AnyEnv::GridVersus(v) => Some(v.opponent().name()),
            _ => None,
        }
    }

    /// Agents acting each step.
    #[getter]
    fn agents(&self) -> usize {
        self.env.agents()
    }

    /// Observation length per agent.
    #[getter]
    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    /// `(low, high)` per observation component, holding in every reachable state, where the
    /// core proves them: Pen Football `±pen::DEFAULT_OBS_BOUND` (derived from the physics,
    /// for both presets; the classic preset's declared `Box(-1.5, 1.5)` is the original's and
    /// is exceeded by the ball's vx, quirk 9); Grid Soccer `[0, 1]` (positions scaled to the
    /// field, then flags); `None` for the pitch.
    #[getter]
    fn observation_bounds(&self) -> Option<(Vec<f32>, Vec<f32>)> {
        match &self.env {
            AnyEnv::Pen(_) => {
                let high = pen::DEFAULT_OBS_BOUND.to_vec();
                Some((high.iter().map(|b| -b).collect(), high))
            }
            AnyEnv::Grid(_) | AnyEnv::GridVersus(_) => {
                let n = self.env.observation_len();
                Some((vec![0.0; n], vec![1.0; n]))
            }
            AnyEnv::Pitch(_) => None,
        }
    }

    /// Number of actions of each agent.
    #[getter]
    fn action_counts(&self) -> Vec<u32> {
        (0..self.env.agents())
            .map(|i| self.env.action_count(i))
            .collect()
    }

    /// Starts an episode from `seed` (same seed, same episode, on every platform).
    fn reset(&mut self, seed: u64) {
        self.env.reset(seed);
    }

    /// One step with every agent's action: `(rewards, terminated, truncated)`.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: Vec<i64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, bool, bool)> {
        let a = self.actions_u32(&actions)?;
        let s = self.env.step(&a, &mut self.rewards).map_err(value_error)?;
        Ok((
            PyArray1::from_slice(py, &self.rewards),
            s.terminated,
            s.truncated,
        ))
    }

    /// Agent `agent`'s observation.
    fn observe<'py>(&self, py: Python<'py>, agent: usize) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let mut out = vec![0.0f32; self.env.observation_len()];
        self.env.observe(agent, &mut out).map_err(value_error)?;
        Ok(PyArray1::from_vec(py, out))
    }

    /// Every agent's observation, `(agents, observation_len)`.
    fn observe_all<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let (n, len) = (self.env.agents(), self.env.observation_len());
        let out = PyArray2::<f32>::zeros(py, [n, len], false);
        {
            let mut w = out.readwrite();
            observe_rows(&self.env, w.as_slice_mut().map_err(value_error)?).map_err(value_error)?;
        }
        Ok(out)
    }

    /// The state digest (FNV-1a over the state's bytes, as in the fixtures).
    fn digest(&self) -> u64 {
        self.env.digest()
    }

    /// A text picture of the state.
    fn render(&self) -> PyResult<String> {
        let mut s = String::new();
        self.env.render(&mut s).map_err(value_error)?;
        Ok(s)
    }

    /// An independent copy (same state, same RNG).
    fn copy(&self) -> PyEnv {
        self.clone()
    }

    fn __repr__(&self) -> String {
        format!(
            "Env(system={:?}, agents={}, observation_len={})",
            self.env.system(),
            self.env.agents(),
            self.env.observation_len()
        )
    }
}

/// `n` copies of an environment stepped inside Rust (Python: `soccerlab._core.VecEnv`).
///
/// Copy `i` is reset with `derive_seed(seed, i)`; when an episode of copy `i` ends, it is
/// reset at once with `derive_seed(seed_i, episode)` and the returned observation is the new
/// episode's first (Gymnasium's "same-step" autoreset); `terminated` / `truncated` report the
/// episode that ended.
///
/// With `threads` > 1 (0: one per core) each worker thread owns a contiguous block of the
/// copies for the VecEnv's lifetime and steps it with the GIL released; replies are gathered
/// in block order. The copies never interact, so every result is the same, bit for bit,
/// whatever the number of threads (tested).
#[pyclass(name = "VecEnv", module = "soccerlab._core")]
pub struct PyVecEnv {
    /// The copies, when stepped on the calling thread.
    local: Option<Block>,
    /// The worker threads, in block order, when there are several.
    workers: Vec<Worker>,
    n: usize,
    agents: usize,
    obs_len: usize,
    /// Each copy's action counts, per agent (to check actions before any copy steps).
    counts: Vec<u32>,
}

/// A contiguous block of copies: `first` is the global index of `envs[0]`.
struct Block {
    first: usize,
    envs: Vec<AnyEnv>,
    seeds: Vec<u64>,
    episodes: Vec<u64>,
    agents: usize,
    obs_len: usize,
}

/// What one block returns from a step: observations, rewards, terminated, truncated.
type StepOut = (Vec<f32>, Vec<f32>, Vec<bool>, Vec<bool>);

impl Block {
    fn observe(&self) -> Result<Vec<f32>, String> {
        let per = self.agents * self.obs_len;
        let mut obs = vec![0.0f32; self.envs.len() * per];
        for (env, out) in self.envs.iter().zip(obs.chunks_mut(per.max(1))) {
            observe_rows(env, out)?;
        }
        Ok(obs)
    }

    fn reset(&mut self, seed: u64) -> Result<Vec<f32>, String> {
        for (k, env) in self.envs.iter_mut().enumerate() {
            self.seeds[k] = Rng::derive_seed(seed, (self.first + k) as u64);
            self.episodes[k] = 0;
            env.reset(self.seeds[k]);
        }
        self.observe()
    }

    /// Steps every copy (core [`soccerlab_core::batch`]: checks, then automatic resets with
    /// `derive_seed(seed_i, episode)`).
    fn step(&mut self, actions: &[u32]) -> Result<StepOut, String> {
        let n = self.envs.len();
        let mut rewards = vec![0.0f32; n * self.agents];
        let (mut term, mut trunc) = (vec![0u8; n], vec![0u8; n]);
        let mut obs = vec![0.0f32; n * self.agents * self.obs_len];
        let (seeds, episodes) = (&self.seeds, &mut self.episodes);
        soccerlab_core::batch::step_batch(
            &mut self.envs,
            actions,
            &mut rewards,
            &mut term,
            &mut trunc,
            &mut obs,
            None,
            |k, _| {
                episodes[k] += 1;
                Rng::derive_seed(seeds[k], episodes[k])
            },
        )
        .map_err(|e| e.to_string())?;
        let flags = |v: Vec<u8>| v.into_iter().map(|f| f != 0).collect();
        Ok((obs, rewards, flags(term), flags(trunc)))
    }

    fn digests(&self) -> Vec<u64> {
        self.envs.iter().map(|e| e.digest()).collect()
    }
}

enum Job {
    Reset(u64),
    Step(Vec<u32>),
    Digests,
}

enum Reply {
    Obs(Result<Vec<f32>, String>),
    Step(Result<StepOut, String>),
    Digests(Vec<u64>),
}

/// A thread that owns one block.
struct Worker {
    /// `None` once shut down.
    jobs: Option<std::sync::mpsc::Sender<Job>>,
    replies: std::sync::Mutex<std::sync::mpsc::Receiver<Reply>>,
    handle: Option<std::thread::JoinHandle<()>>,
    len: usize,
}

impl Worker {
    fn spawn(mut block: Block) -> Worker {
        let (jtx, jrx) = std::sync::mpsc::channel::<Job>();
        let (rtx, rrx) = std::sync::mpsc::channel::<Reply>();
        let len = block.envs.len();
        let handle = std::thread::spawn(move || {
            // Ends when the VecEnv drops its sender.
            while let Ok(job) = jrx.recv() {
                let reply = match job {
                    Job::Reset(seed) => Reply::Obs(block.reset(seed)),
                    Job::Step(actions) => Reply::Step(block.step(&actions)),
                    Job::Digests => Reply::Digests(block.digests()),
                };
                if rtx.send(reply).is_err() {
                    break;
                }
            }
        });
        Worker {
            jobs: Some(jtx),
            replies: std::sync::Mutex::new(rrx),
            handle: Some(handle),
            len,
        }
    }

    fn send(&self, job: Job) -> Result<(), String> {
        self.jobs
            .as_ref()
            .and_then(|j| j.send(job).ok())
            .ok_or_else(|| "a VecEnv worker thread has stopped".to_string())
    }

    fn receive(&self) -> Result<Reply, String> {
        self.replies
            .lock()
            .map_err(|_| "a VecEnv worker thread panicked".to_string())?
            .recv()
            .map_err(|_| "a VecEnv worker thread has stopped".to_string())
    }
}

impl Drop for PyVecEnv {
    fn drop(&mut self) {
        for w in &mut self.workers {
            w.jobs = None; // the worker's recv fails: it returns
        }
        for w in &mut self.workers {
            if let Some(h) = w.handle.take() {
                let _ = h.join();
            }
        }
    }
}

impl PyVecEnv {
    /// Sends `job(block)` to every worker, then gathers the replies in block order with the
    /// GIL released.
    fn round(
        &self,
        py: Python<'_>,
        job: impl Fn(usize, usize) -> Job,
    ) -> Result<Vec<Reply>, String> {
        let mut start = 0;
        for w in &self.workers {
            w.send(job(start, w.len))?;
            start += w.len;
        }
        py.detach(|| self.workers.iter().map(Worker::receive).collect())
    }

    fn obs_array<'py>(
        &self,
        py: Python<'py>,
        obs: Vec<f32>,
    ) -> PyResult<Bound<'py, PyArray3<f32>>> {
        PyArray1::from_vec(py, obs)
            .reshape([self.n, self.agents, self.obs_len])
            .map_err(value_error)
    }
}

#[pymethods]
impl PyVecEnv {
    #[new]
    #[pyo3(signature = (env, n, threads = 1))]
    fn new(env: &PyEnv, n: usize, threads: usize) -> PyResult<PyVecEnv> {
        if n == 0 {
            return Err(value_error("a VecEnv needs at least one environment"));
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |t| t.get())
        } else {
            threads
        }
        .min(n);
        let (agents, obs_len) = (env.env.agents(), env.env.observation_len());
        let block = |first: usize, len: usize| Block {
            first,
            envs: vec![env.env.clone(); len],
            seeds: vec![0; len],
            episodes: vec![0; len],
            agents,
            obs_len,
        };
        let counts = (0..agents).map(|i| env.env.action_count(i)).collect();
        let mut v = PyVecEnv {
            local: None,
            workers: Vec::new(),
            n,
            agents,
            obs_len,
            counts,
        };
        if threads <= 1 {
            v.local = Some(block(0, n));
        } else {
            let per = n.div_ceil(threads);
            let mut first = 0;
            while first < n {
                let len = per.min(n - first);
                v.workers.push(Worker::spawn(block(first, len)));
                first += len;
            }
        }
        Ok(v)
    }

    /// Number of copies.
    #[getter]
    fn num_envs(&self) -> usize {
        self.n
    }

    /// Agents per copy.
    #[getter]
    fn agents(&self) -> usize {
        self.agents
    }

    /// Observation length per agent.
    #[getter]
    fn observation_len(&self) -> usize {
        self.obs_len
    }

    /// Worker threads stepping the copies (1: the calling thread).
    #[getter]
    fn threads(&self) -> usize {
        self.workers.len().max(1)
    }

    /// Resets copy `i` with `derive_seed(seed, i)`; returns the observations.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let obs = match &mut self.local {
            Some(b) => b.reset(seed).map_err(value_error)?,
            None => {
                let mut obs = Vec::with_capacity(self.n * self.agents * self.obs_len);
                for r in self
                    .round(py, |_, _| Job::Reset(seed))
                    .map_err(value_error)?
                {
                    match r {
                        Reply::Obs(o) => obs.extend(o.map_err(value_error)?),
                        _ => return Err(value_error("a VecEnv worker replied out of turn")),
                    }
                }
                obs
            }
        };
        self.obs_array(py, obs)
    }

    /// One step of every copy with `actions` of shape `(num_envs, agents)` (int64):
    /// `(observations, rewards, terminated, truncated)`. Every action is checked before any
    /// copy steps, so a bad call changes nothing.
    #[allow(clippy::type_complexity)]
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: PyReadonlyArray2<'py, i64>,
    ) -> PyResult<(
        Bound<'py, PyArray3<f32>>,
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<bool>>,
        Bound<'py, PyArray1<bool>>,
    )> {
        let (n, agents) = (self.n, self.agents);
        let shape = actions.shape();
        if shape != [n, agents] {
            return Err(value_error(format!(
                "actions have shape {shape:?}, expected ({n}, {agents})"
            )));
        }
        let mut acts = Vec::with_capacity(n * agents);
        for (k, &x) in actions.as_array().iter().enumerate() {
            let (e, i) = (k / agents, k % agents);
            let count = self.counts[i];
            if x < 0 || x >= count as i64 {
                return Err(value_error(format!(
                    "action {x} of agent {i} in environment {e} is out of range (0..{count})"
                )));
            }
            acts.push(x as u32);
        }
        let (obs, rewards, term, trunc) = match &mut self.local {
            Some(b) => b.step(&acts).map_err(value_error)?,
            None => {
                let replies = self
                    .round(py, |first, len| {
                        Job::Step(acts[first * agents..(first + len) * agents].to_vec())
                    })
                    .map_err(value_error)?;
                let mut all: StepOut = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
                for r in replies {
                    match r {
                        Reply::Step(s) => {
                            let (o, rw, te, tr) = s.map_err(value_error)?;
                            all.0.extend(o);
                            all.1.extend(rw);
                            all.2.extend(te);
                            all.3.extend(tr);
                        }
                        _ => return Err(value_error("a VecEnv worker replied out of turn")),
                    }
                }
                all
            }
        };
        let rewards = PyArray1::from_vec(py, rewards)
            .reshape([n, agents])
            .map_err(value_error)?;
        Ok((
            self.obs_array(py, obs)?,
            rewards,
            PyArray1::from_vec(py, term),
            PyArray1::from_vec(py, trunc),
        ))
    }

    /// The state digest of every copy.
    fn digests(&self, py: Python<'_>) -> PyResult<Vec<u64>> {
        match &self.local {
            Some(b) => Ok(b.digests()),
            None => {
                let mut out = Vec::with_capacity(self.n);
                for r in self.round(py, |_, _| Job::Digests).map_err(value_error)? {
                    match r {
                        Reply::Digests(d) => out.extend(d),
                        _ => return Err(value_error("a VecEnv worker replied out of turn")),
                    }
                }
                Ok(out)
            }
        }
    }
}

/// The names of the fixture scenarios whose environments [`PyEnv::fixture`] builds.
#[pyfunction]
fn fixtures() -> Vec<&'static str> {
    fixture::SCENARIOS
        .iter()
        .filter(|s| s.env().is_some())
        .map(|s| s.name)
        .collect()
}

/// `Rng::derive_seed`: the seed of episode or worker `index` under `seed`.
#[pyfunction]
fn derive_seed(seed: u64, index: u64) -> u64 {
    Rng::derive_seed(seed, index)
}

/// The module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEnv>()?;
    m.add_class::<PyVecEnv>()?;
    m.add_function(wrap_pyfunction!(fixtures, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seed, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
