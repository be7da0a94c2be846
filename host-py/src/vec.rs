//! `soccerlab._core.VecEnv`: `n` copies of one environment stepped inside Rust.
//!
//! The copies are a `Vec` of one concrete core type ([`soccerlab_core::batch::Slot`] of a
//! `grid::Env`, a `pen::Env`, a versus wrapper, ...), chosen once when the `VecEnv` is made:
//! no dispatch per copy, and each copy is only as large as its own system. Stepping goes
//! through [`soccerlab_core::batch::step`]: every action is checked before any copy moves,
//! Gymnasium's same-step autoreset, the seed rule of `soccerlab_core::rng` (copy `c` of a
//! reset with seed `s` is rooted at `s + c`; its `k`-th episode is seeded
//! `episode_seed(root, k)`).
//!
//! All buffers (actions, rewards, flags, observations, final observations) are allocated
//! once; a step allocates nothing in Rust. With `threads` > 1 (0: one per core) each worker
//! thread owns a contiguous block of the copies and its own buffers for the `VecEnv`'s
//! lifetime, and steps it with the GIL released; results are gathered in block order. The
//! copies never interact, so every result is the same, bit for bit, whatever the number of
//! threads (tested).

use crate::envs::Envs;
use crate::{PyEnv, value_error};
use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray2, PyUntypedArrayMethods,
};
use pyo3::exceptions::PyMemoryError;
use pyo3::prelude::*;
use soccerlab_core::batch::{self, Buffers, Slot};
use soccerlab_core::env::Env;
use std::sync::{Arc, Mutex, mpsc};

/// The most copies a `VecEnv` holds.
pub const MAX_COPIES: usize = 1 << 20;
/// The most observation values (copies × agents × length) a `VecEnv` holds: 256 MiB of
/// f32 per buffer (it keeps four: its blocks' and its own, observations and final ones).
pub const MAX_VALUES: usize = 1 << 26;
/// The most bytes the copies themselves may take.
pub const MAX_ENV_BYTES: usize = 1 << 31;
/// The most worker threads.
pub const MAX_THREADS: usize = 256;

/// The buffers of one block of copies.
#[derive(Default)]
struct Io {
    actions: Vec<u32>,
    rewards: Vec<f32>,
    terminated: Vec<u8>,
    truncated: Vec<u8>,
    obs: Vec<f32>,
    final_obs: Vec<f32>,
    error: Option<String>,
}

impl Io {
    fn new(copies: usize, agents: usize, obs_len: usize) -> Io {
        Io {
            actions: vec![0; copies * agents],
            rewards: vec![0.0; copies * agents],
            terminated: vec![0; copies],
            truncated: vec![0; copies],
            obs: vec![0.0; copies * agents * obs_len],
            final_obs: vec![0.0; copies * agents * obs_len],
            error: None,
        }
    }
}

/// What a block can be asked to do.
trait Block: Send + Sync {
    fn reset(&mut self, seed: u64, io: &mut Io);
    fn step(&mut self, io: &mut Io);
    fn digests(&self, out: &mut Vec<u64>);
}

/// A contiguous block of copies; `first` is the global index of `slots[0]`.
struct Copies<E> {
    first: u64,
    slots: Vec<Slot<E>>,
}

impl<E: Env + Send + Sync> Block for Copies<E> {
    fn reset(&mut self, seed: u64, io: &mut Io) {
        // Copy `first + k` of the whole batch is rooted at `seed + first + k`.
        let seed = seed.wrapping_add(self.first);
        io.error = batch::reset(&mut self.slots, seed, &mut io.obs)
            .err()
            .map(|e| e.to_string());
    }

    fn step(&mut self, io: &mut Io) {
        let r = batch::step(
            &mut self.slots,
            Buffers {
                actions: &io.actions,
                rewards: &mut io.rewards,
                terminated: &mut io.terminated,
                truncated: &mut io.truncated,
                obs: &mut io.obs,
                final_obs: Some(&mut io.final_obs),
            },
        );
        io.error = r.err().map(|e| e.to_string());
    }

    fn digests(&self, out: &mut Vec<u64>) {
        out.extend(self.slots.iter().map(|s| s.env.digest()));
    }
}

/// `len` copies of `env` as a block of its concrete type, starting at copy `first`.
fn block_of(env: &Envs, first: usize, len: usize) -> Box<dyn Block> {
    fn copies<E: Env + Clone + Send + Sync + 'static>(
        e: &E,
        first: usize,
        len: usize,
    ) -> Box<dyn Block> {
        Box::new(Copies {
            first: first as u64,
            slots: (0..len).map(|_| Slot::new(e.clone())).collect(),
        })
    }
    crate::envs::each!(env, e => copies(e, first, len))
}

enum Job {
    Reset(u64),
    Step,
    Digests,
}

/// A thread that owns one block and its buffers.
struct Worker {
    /// `None` once shut down.
    jobs: Option<mpsc::Sender<Job>>,
    done: Mutex<mpsc::Receiver<Vec<u64>>>,
    io: Arc<Mutex<Io>>,
    handle: Option<std::thread::JoinHandle<()>>,
    len: usize,
}

impl Worker {
    fn spawn(mut block: Box<dyn Block>, io: Io, len: usize) -> PyResult<Worker> {
        let (jtx, jrx) = mpsc::channel::<Job>();
        let (dtx, drx) = mpsc::channel::<Vec<u64>>();
        let io = Arc::new(Mutex::new(io));
        let shared = Arc::clone(&io);
        let handle = std::thread::Builder::new()
            .name("soccerlab-vecenv".into())
            .spawn(move || {
                // Ends when the VecEnv drops its sender.
                while let Ok(job) = jrx.recv() {
                    let mut digests = Vec::new();
                    match shared.lock() {
                        Ok(mut io) => match job {
                            Job::Reset(seed) => block.reset(seed, &mut io),
                            Job::Step => block.step(&mut io),
                            Job::Digests => block.digests(&mut digests),
                        },
                        Err(_) => break,
                    }
                    if dtx.send(digests).is_err() {
                        break;
                    }
                }
            })
            .map_err(|e| {
                PyMemoryError::new_err(format!("cannot start a VecEnv worker thread: {e}"))
            })?;
        Ok(Worker {
            jobs: Some(jtx),
            done: Mutex::new(drx),
            io,
            handle: Some(handle),
            len,
        })
    }

    fn send(&self, job: Job) -> Result<(), String> {
        self.jobs
            .as_ref()
            .and_then(|j| j.send(job).ok())
            .ok_or_else(|| "a VecEnv worker thread has stopped".to_string())
    }

    fn wait(&self) -> Result<Vec<u64>, String> {
        self.done
            .lock()
            .map_err(|_| "a VecEnv worker thread panicked".to_string())?
            .recv()
            .map_err(|_| "a VecEnv worker thread has stopped".to_string())
    }
}

/// The copies: on the calling thread, or split over worker threads.
enum Backend {
    Local(Box<dyn Block>, Io),
    Threads(Vec<Worker>),
}

/// `n` copies of an environment stepped inside Rust (Python: `soccerlab._core.VecEnv`).
///
/// `reset(seed)` roots copy `i` at `seed + i` (Gymnasium's vector rule; copy 0 plays what
/// `Env.reset(seed)` plays); when an episode of a copy ends it is reset at once with the
/// next seed of its sequence, and the returned observation is the new episode's first
/// (Gymnasium's `AutoresetMode.SAME_STEP`); `terminated` / `truncated` report the episode
/// that ended and `final_observations()` holds the last observation of every copy before
/// any reset.
#[pyclass(name = "VecEnv", module = "soccerlab._core")]
pub struct PyVecEnv {
    backend: Backend,
    n: usize,
    agents: usize,
    obs_len: usize,
    /// Each agent's action count (to check actions before any copy steps).
    counts: Vec<u32>,
    /// The whole batch's outputs, gathered from the blocks in block order.
    out: Io,
}

impl Drop for PyVecEnv {
    fn drop(&mut self) {
        if let Backend::Threads(workers) = &mut self.backend {
            for w in workers.iter_mut() {
                w.jobs = None; // the worker's recv fails: it returns
            }
            for w in workers.iter_mut() {
                if let Some(h) = w.handle.take() {
                    let _ = h.join();
                }
            }
        }
    }
}

impl PyVecEnv {
    /// Runs `job` on every worker with the GIL released, in block order; `before` and
    /// `after` see each worker's buffers and its first copy.
    fn round(
        &mut self,
        py: Python<'_>,
        job: impl Fn() -> Job,
        mut before: impl FnMut(&mut Io, usize),
        mut after: impl FnMut(&Io, usize, &mut Io),
    ) -> Result<Vec<u64>, String> {
        let Backend::Threads(workers) = &self.backend else {
            return Err("internal: no worker threads".into());
        };
        let mut first = 0;
        for w in workers {
            let mut io = w.io.lock().map_err(|_| "a VecEnv worker thread panicked")?;
            before(&mut io, first);
            drop(io);
            w.send(job())?;
            first += w.len;
        }
        let digests: Result<Vec<Vec<u64>>, String> =
            py.detach(|| workers.iter().map(Worker::wait).collect());
        let mut all = Vec::new();
        let mut first = 0;
        for (w, d) in workers.iter().zip(digests?) {
            let io = w.io.lock().map_err(|_| "a VecEnv worker thread panicked")?;
            if let Some(e) = &io.error {
                return Err(e.clone());
            }
            after(&io, first, &mut self.out);
            all.extend(d);
            first += w.len;
        }
        Ok(all)
    }

    fn gather(block: &Io, first: usize, out: &mut Io, agents: usize, obs_len: usize) {
        let (a, o) = (first * agents, first * agents * obs_len);
        let n = block.terminated.len();
        out.rewards[a..a + n * agents].copy_from_slice(&block.rewards);
        out.terminated[first..first + n].copy_from_slice(&block.terminated);
        out.truncated[first..first + n].copy_from_slice(&block.truncated);
        out.obs[o..o + block.obs.len()].copy_from_slice(&block.obs);
        out.final_obs[o..o + block.final_obs.len()].copy_from_slice(&block.final_obs);
    }

    fn obs_array<'py>(&self, py: Python<'py>, v: &[f32]) -> PyResult<Bound<'py, PyArray3<f32>>> {
        PyArray1::from_slice(py, v)
            .reshape([self.n, self.agents, self.obs_len])
            .map_err(value_error)
    }
}

#[pymethods]
impl PyVecEnv {
    /// `n` copies of `env` (1 ..= 2^20, at most 2^26 observation values and 2 GiB of
    /// environments in all), stepped
    /// by `threads` worker threads (1: the calling thread; 0: one per core; at most 256).
    #[new]
    #[pyo3(signature = (env, n, threads = 1))]
    fn new(env: &PyEnv, n: usize, threads: usize) -> PyResult<PyVecEnv> {
        let (agents, obs_len) = (env.env.agents(), env.env.observation_len());
        if n == 0 || n > MAX_COPIES {
            return Err(value_error(format!(
                "a VecEnv holds 1 to {MAX_COPIES} copies, not {n}"
            )));
        }
        if n.saturating_mul(agents).saturating_mul(obs_len.max(1)) > MAX_VALUES {
            return Err(PyMemoryError::new_err(format!(
                "{n} copies of {agents} agents x {obs_len} observation values exceed the limit of {MAX_VALUES} values"
            )));
        }
        let env_bytes = crate::envs::each!(&env.env, e => std::mem::size_of_val(e));
        if n.saturating_mul(env_bytes) > MAX_ENV_BYTES {
            return Err(PyMemoryError::new_err(format!(
                "{n} copies of {env_bytes} bytes exceed the limit of {MAX_ENV_BYTES} bytes"
            )));
        }
        if threads > MAX_THREADS {
            return Err(value_error(format!(
                "at most {MAX_THREADS} worker threads, not {threads}"
            )));
        }
        let threads = if threads == 0 {
            std::thread::available_parallelism().map_or(1, |t| t.get())
        } else {
            threads
        }
        .min(n);
        let counts = (0..agents).map(|i| env.env.action_count(i)).collect();
        let backend = if threads <= 1 {
            Backend::Local(block_of(&env.env, 0, n), Io::new(n, agents, obs_len))
        } else {
            let per = n.div_ceil(threads);
            let mut workers = Vec::new();
            let mut first = 0;
            while first < n {
                let len = per.min(n - first);
                workers.push(Worker::spawn(
                    block_of(&env.env, first, len),
                    Io::new(len, agents, obs_len),
                    len,
                )?);
                first += len;
            }
            Backend::Threads(workers)
        };
        Ok(PyVecEnv {
            backend,
            n,
            agents,
            obs_len,
            counts,
            out: Io::new(n, agents, obs_len),
        })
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
        match &self.backend {
            Backend::Local(..) => 1,
            Backend::Threads(w) => w.len(),
        }
    }

    /// Roots copy `i` at `seed + i` and resets it; returns the observations
    /// `(num_envs, agents, observation_len)`.
    fn reset<'py>(&mut self, py: Python<'py>, seed: u64) -> PyResult<Bound<'py, PyArray3<f32>>> {
        let (agents, obs_len) = (self.agents, self.obs_len);
        match &mut self.backend {
            Backend::Local(b, io) => {
                b.reset(seed, io);
                if let Some(e) = io.error.take() {
                    return Err(value_error(e));
                }
                self.out.obs.copy_from_slice(&io.obs);
            }
            Backend::Threads(_) => {
                self.round(
                    py,
                    || Job::Reset(seed),
                    |_, _| {},
                    |io, first, out| {
                        let o = first * agents * obs_len;
                        out.obs[o..o + io.obs.len()].copy_from_slice(&io.obs);
                    },
                )
                .map_err(value_error)?;
            }
        }
        self.obs_array(py, &self.out.obs)
    }

    /// One step of every copy with `actions` of shape `(num_envs, agents)` (integers):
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
        let (n, agents, obs_len) = (self.n, self.agents, self.obs_len);
        let shape = actions.shape();
        if shape != [n, agents] {
            return Err(value_error(format!(
                "actions have shape {shape:?}, expected ({n}, {agents})"
            )));
        }
        for (k, (&x, slot)) in actions
            .as_array()
            .iter()
            .zip(self.out.actions.iter_mut())
            .enumerate()
        {
            let (e, i) = (k / agents, k % agents);
            let count = self.counts[i];
            if x < 0 || x >= count as i64 {
                return Err(value_error(format!(
                    "action {x} of agent {i} in environment {e} is out of range (0..{count})"
                )));
            }
            *slot = x as u32;
        }
        match &mut self.backend {
            Backend::Local(b, io) => {
                io.actions.copy_from_slice(&self.out.actions);
                b.step(io);
                if let Some(e) = io.error.take() {
                    return Err(value_error(e));
                }
                Self::gather(io, 0, &mut self.out, agents, obs_len);
            }
            Backend::Threads(_) => {
                let actions = std::mem::take(&mut self.out.actions);
                let r = self.round(
                    py,
                    || Job::Step,
                    |io, first| {
                        let len = io.actions.len();
                        io.actions
                            .copy_from_slice(&actions[first * agents..first * agents + len]);
                    },
                    |io, first, out| Self::gather(io, first, out, agents, obs_len),
                );
                self.out.actions = actions;
                r.map_err(value_error)?;
            }
        }
        let rewards = PyArray1::from_slice(py, &self.out.rewards)
            .reshape([n, agents])
            .map_err(value_error)?;
        let flags = |v: &[u8]| PyArray1::from_iter(py, v.iter().map(|&f| f != 0));
        Ok((
            self.obs_array(py, &self.out.obs)?,
            rewards,
            flags(&self.out.terminated),
            flags(&self.out.truncated),
        ))
    }

    /// Every copy's observations after the last step, before any reset: the final
    /// observations of the episodes that ended (Gymnasium's `infos["final_obs"]`); for the
    /// other copies equal to the step's observations.
    fn final_observations<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f32>>> {
        self.obs_array(py, &self.out.final_obs)
    }

    /// The state digest of every copy.
    fn digests(&mut self, py: Python<'_>) -> PyResult<Vec<u64>> {
        match &self.backend {
            Backend::Local(b, _) => {
                let mut out = Vec::with_capacity(self.n);
                b.digests(&mut out);
                Ok(out)
            }
            Backend::Threads(_) => self
                .round(py, || Job::Digests, |_, _| {}, |_, _, _| {})
                .map_err(value_error),
        }
    }
}
