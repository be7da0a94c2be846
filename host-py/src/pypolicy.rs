//! Trained policies and ratings from Python.
//!
//! - [`PyPolicy`] (`soccerlab.Policy`): a `.slpol` file (or a run folder's latest policy)
//!   read with the same code as the CLI (`soccerlab_std::pen::policy`), acting on one
//!   observation or a batch (NumPy): greedy, or sampling from a seeded stream. A batch goes
//!   through the core's batched forward pass, whose rows have the same bits as one
//!   observation at a time, so `act_batch` and `act` agree, and both agree with the CLI.
//!   A feudal policy (`kind == "feudal"`) keeps its goal window between calls: `act` steps
//!   one window, `act_batch` one window per row (fresh ones when the batch size changes);
//!   `reset()` empties them at an episode start, as the CLI's agent does every game.
//! - [`PyElo`] (`soccerlab.Elo`) and [`elo_expected`]: the core's Elo table.

use crate::value_error;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use soccerlab_core::policy::dist::Heads;
use soccerlab_core::policy::feudal::{self, Goals, Outputs};
use soccerlab_core::policy::mlp;
use soccerlab_core::policy::net::Mode;
use soccerlab_core::rating::{Elo, Score};
use soccerlab_core::rng::Rng;
use soccerlab_std::pen::agents::policy_path;
use soccerlab_std::pen::policy::{Kind, PolicyFile};

/// A trained Pen Football policy (Python: `soccerlab.Policy`).
#[pyclass(name = "Policy", module = "soccerlab._core")]
pub struct PyPolicy {
    file: PolicyFile,
    net: Net,
    mode: Mode,
    rng: Rng,
}

/// The network of a policy file.
enum Net {
    Mlp(mlp::Shape),
    Feudal {
        shape: feudal::Shape,
        /// `act`'s window.
        one: Box<Goals>,
        /// `act_batch`'s windows, one per row.
        rows: Vec<Goals>,
    },
}

impl Net {
    fn inputs(&self) -> usize {
        match self {
            Net::Mlp(s) => s.inputs as usize,
            Net::Feudal { shape, .. } => shape.obs as usize,
        }
    }
}

fn obs_row(obs: &[f32], inputs: usize) -> PyResult<()> {
    if obs.len() != inputs {
        return Err(value_error(format!(
            "an observation holds {} values, the policy reads {inputs}",
            obs.len()
        )));
    }
    if let Some(i) = obs.iter().position(|v| !v.is_finite()) {
        return Err(value_error(format!(
            "observation value {i} is NaN or infinite"
        )));
    }
    Ok(())
}

impl PyPolicy {
    fn choose(&mut self, row: &[f32]) -> PyResult<u32> {
        let logits = &row[..Heads::PEN.logits()];
        let a = match self.mode {
            Mode::Greedy => Heads::PEN.greedy(logits),
            Mode::Sample => Heads::PEN.sample(logits, &mut self.rng).map(|(a, _)| a),
        }
        .map_err(value_error)?;
        Heads::PEN
            .pack(&a[..Heads::PEN.count()])
            .map_err(value_error)
    }
}

#[pymethods]
impl PyPolicy {
    /// Reads a policy file (`.slpol`) or a `pen train` run folder's `policy.slpol`;
    /// `mode` "greedy" (the most likely action of every head) or "sample"; `seed` the
    /// sampling stream's.
    #[staticmethod]
    #[pyo3(signature = (path, mode = "greedy", seed = 0))]
    fn load(path: std::path::PathBuf, mode: &str, seed: u64) -> PyResult<PyPolicy> {
        let mode = match mode {
            "greedy" => Mode::Greedy,
            "sample" => Mode::Sample,
            m => {
                return Err(value_error(format!(
                    "unknown mode {:?} (known: greedy, sample)",
                    soccerlab_std::clip(m)
                )));
            }
        };
        let p = policy_path(&path);
        let file = PolicyFile::load(&p).map_err(|e| value_error(format!("{e:#}")))?;
        let net = match file.validate(&p.display().to_string()) {
            Ok(Kind::Mlp(s)) => Net::Mlp(s),
            Ok(Kind::Feudal(shape)) => Net::Feudal {
                shape,
                one: Box::new(Goals::new(&shape)),
                rows: Vec::new(),
            },
            Err(e) => return Err(value_error(format!("{e:#}"))),
        };
        Ok(PyPolicy {
            file,
            net,
            mode,
            rng: Rng::from_seed(seed),
        })
    }

    /// The network kind: "mlp" or "feudal".
    #[getter]
    fn kind(&self) -> String {
        self.file.kind.clone()
    }

    /// Empties a feudal policy's goal windows (an episode start); nothing for an MLP.
    fn reset(&mut self) {
        if let Net::Feudal { one, rows, .. } = &mut self.net {
            one.reset();
            rows.iter_mut().for_each(Goals::reset);
        }
    }

    /// Hidden layer widths (a feudal policy: `[hidden, goal, horizon, mean]`).
    #[getter]
    fn hidden(&self) -> Vec<u16> {
        self.file.hidden.clone()
    }

    /// Training steps when the policy was saved.
    #[getter]
    fn steps(&self) -> u64 {
        self.file.steps
    }

    /// The parameters (the core's layout: per layer input-major weights, then biases).
    fn params<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.file.params)
    }

    /// The network's outputs for one observation (12 values): 6 logits (left, right, jump;
    /// two each), then the value. A feudal policy: the perception state `s` (G), the
    /// manager's mean and value (G + 1), the worker's `U`, biases and value (6G + 7); its
    /// logits also need the goal.
    fn outputs<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let o = obs.as_slice().map_err(value_error)?;
        obs_row(o, self.net.inputs())?;
        match &self.net {
            Net::Mlp(shape) => {
                let mut out = vec![0.0f32; shape.outputs as usize];
                mlp::forward_one(shape, &self.file.params, o, &mut out).map_err(value_error)?;
                Ok(PyArray1::from_vec(py, out))
            }
            Net::Feudal { shape, .. } => {
                let mut out = vec![0.0f32; shape.outputs_len(1)];
                let mut work = vec![0.0f32; shape.workspace_len(1)];
                feudal::forward(shape, &self.file.params, o, 1, &mut work, &mut out)
                    .map_err(value_error)?;
                Ok(PyArray1::from_vec(py, out))
            }
        }
    }

    /// The action (0..8: left | right << 1 | jump << 2, in the agent's own frame) for one
    /// observation.
    fn act(&mut self, obs: PyReadonlyArray1<'_, f32>) -> PyResult<u32> {
        let o = obs.as_slice().map_err(value_error)?;
        obs_row(o, self.net.inputs())?;
        match &mut self.net {
            Net::Mlp(shape) => {
                let mut out = [0.0f32; mlp::MAX_WIDTH];
                let out = &mut out[..shape.outputs as usize];
                mlp::forward_one(shape, &self.file.params, o, out).map_err(value_error)?;
                self.choose(out)
            }
            Net::Feudal { shape, one, .. } => {
                let mut out = feudal::One::new(shape);
                feudal::forward_one(shape, &self.file.params, o, &mut out).map_err(value_error)?;
                let ls = feudal::log_std(shape, &self.file.params).map_err(value_error)?;
                let c = feudal::act(ls, out.row(), one, self.mode, &mut self.rng)
                    .map_err(value_error)?;
                Ok(c.action())
            }
        }
    }

    /// Actions for a batch of observations `(n, 12)`: one batched forward pass.
    fn act_batch<'py>(
        &mut self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let [n, k] = obs.shape() else {
            return Err(value_error("observations must be a 2-d array"));
        };
        let (n, k) = (*n, *k);
        if k != self.net.inputs() {
            return Err(value_error(format!(
                "observations hold {k} values each, the policy reads {}",
                self.net.inputs()
            )));
        }
        let flat: Vec<f32> = obs.as_array().iter().copied().collect();
        for r in 0..n {
            obs_row(&flat[r * k..(r + 1) * k], k)
                .map_err(|e| value_error(format!("row {r}: {e}")))?;
        }
        let shape = match &mut self.net {
            Net::Mlp(s) => *s,
            Net::Feudal { shape, rows, .. } => {
                let mut out = vec![0.0f32; shape.outputs_len(n)];
                let mut work = vec![0.0f32; shape.workspace_len(n)];
                feudal::forward(shape, &self.file.params, &flat, n, &mut work, &mut out)
                    .map_err(value_error)?;
                let view = Outputs::new(shape, n, &out).map_err(value_error)?;
                let ls = feudal::log_std(shape, &self.file.params).map_err(value_error)?;
                if rows.len() != n {
                    *rows = vec![Goals::new(shape); n];
                }
                let mut acts = Vec::with_capacity(n);
                for (r, g) in rows.iter_mut().enumerate() {
                    let c = feudal::act(ls, view.row(r), g, self.mode, &mut self.rng)
                        .map_err(value_error)?;
                    acts.push(c.action());
                }
                return Ok(PyArray1::from_vec(py, acts));
            }
        };
        let outs = shape.outputs as usize;
        let mut out = vec![0.0f32; n * outs];
        let mut work = vec![0.0f32; shape.workspace_len(n)];
        mlp::forward(&shape, &self.file.params, &flat, n, &mut work, &mut out)
            .map_err(value_error)?;
        let mut acts = Vec::with_capacity(n);
        for r in 0..n {
            acts.push(self.choose(&out[r * outs..(r + 1) * outs])?);
        }
        Ok(PyArray1::from_vec(py, acts))
    }

    fn __repr__(&self) -> String {
        match &self.net {
            Net::Mlp(_) => format!(
                "Policy(mlp 12-{:?}-7, {} steps, {:?})",
                self.file.hidden, self.file.steps, self.mode
            ),
            Net::Feudal { shape, .. } => format!(
                "Policy(feudal goal {} hidden {} window {}, {} steps, {:?})",
                shape.goal, shape.hidden, shape.horizon, self.file.steps, self.mode
            ),
        }
    }
}

/// The expected score of a player rated `ra` against one rated `rb`.
#[pyfunction]
pub fn elo_expected(ra: f32, rb: f32) -> f32 {
    soccerlab_core::rating::elo::expected(ra, rb)
}

/// An Elo table (Python: `soccerlab.Elo`): `players` ratings starting at 1,500, update
/// factor `k`, an optional pinned player kept at 1,500 after every game.
#[pyclass(name = "Elo", module = "soccerlab._core")]
pub struct PyElo {
    ratings: Vec<f32>,
    k: f32,
    pinned: Option<usize>,
}

#[pymethods]
impl PyElo {
    #[new]
    #[pyo3(signature = (players, k = 16.0, pinned = None))]
    fn new(players: usize, k: f32, pinned: Option<usize>) -> PyResult<PyElo> {
        if players == 0 || players > 1_000_000 {
            return Err(value_error("an Elo table holds 1 to 1,000,000 players"));
        }
        if !(k.is_finite() && k > 0.0) {
            return Err(value_error("k must be a positive number"));
        }
        if pinned.is_some_and(|p| p >= players) {
            return Err(value_error("the pinned player must be one of the players"));
        }
        Ok(PyElo {
            ratings: vec![soccerlab_core::rating::elo::BASE; players],
            k,
            pinned,
        })
    }

    /// Rates one game of `a` against `b`: `score` 1 (a won), 0.5 (draw) or 0 (a lost).
    fn game(&mut self, a: usize, b: usize, score: f32) -> PyResult<()> {
        let s = if score == 1.0 {
            Score::Win
        } else if score == 0.5 {
            Score::Draw
        } else if score == 0.0 {
            Score::Loss
        } else {
            return Err(value_error("score must be 1, 0.5 or 0"));
        };
        Elo::new(&mut self.ratings, self.k, self.pinned)
            .game(a, b, s)
            .map_err(value_error)
    }

    /// The ratings.
    #[getter]
    fn ratings<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_slice(py, &self.ratings)
    }
}

/// The Elo pool tournament of `soccerlab pen elo` in three pieces, so that a distributed
/// driver (`soccerlab.ray.elo_pool`) can play its games as tasks anywhere and apply the
/// results in one place: the games (`pen_elo_jobs`), any subset of them played
/// (`pen_elo_play`), and the ratings after all results in game order (`pen_elo_apply`).
/// The pieces are `soccerlab_std::pen::elo`'s, which `pen elo` runs in-process.
type EloJob = (usize, usize, bool, u64);

fn elo_settings(
    pool_games: u32,
    preset: &str,
    cap: u32,
    seed: u64,
) -> PyResult<soccerlab_std::pen::elo::Settings> {
    Ok(soccerlab_std::pen::elo::Settings {
        preset: crate::pen_preset(preset)?,
        pool_games,
        games: 0,
        cap,
        seed,
        threads: 1,
    })
}

/// The pool tournament's games for `players` players, `pool_games` per pair, as
/// `(a, b, a_on_red, seed)` in the order their results are applied (`pen elo --seed`).
#[pyfunction]
#[pyo3(signature = (players, pool_games, seed = 1))]
pub fn pen_elo_jobs(players: usize, pool_games: u32, seed: u64) -> PyResult<Vec<EloJob>> {
    if players < 2 {
        return Err(value_error("a pool needs at least two players"));
    }
    let s = elo_settings(pool_games, "default", 500, seed)?;
    Ok(soccerlab_std::pen::elo::baseline_jobs(players, &s))
}

/// Plays `jobs` between the agents of `specs` (index = player): names (`atul`, `random`,
/// `dummy`, `net:FILE`, `sample:FILE`) or the bytes of a `.slpol` file (a policy held in
/// memory, e.g. a league snapshot's `PenLeague.policy_bytes`, played sampling, as `pen elo`
/// plays a run's saved policies), under `preset`, cut at `cap` ticks; the score of each
/// job's first player (1, 0.5, 0) in job order.
#[pyfunction]
#[pyo3(signature = (specs, jobs, preset = "default", cap = 500))]
pub fn pen_elo_play(
    py: Python<'_>,
    specs: Vec<Bound<'_, PyAny>>,
    jobs: Vec<EloJob>,
    preset: &str,
    cap: u32,
) -> PyResult<Vec<f32>> {
    use pyo3::types::PyBytes;
    use soccerlab_std::pen::agents::{Agent, Spec};
    let agents: Vec<Agent> = specs
        .iter()
        .enumerate()
        .map(|(i, v)| {
            if let Ok(b) = v.cast::<PyBytes>() {
                let name = format!("player {i}'s policy bytes");
                let file = PolicyFile::decode(b.as_bytes(), &name)
                    .map_err(|e| value_error(format!("{e:#}")))?;
                return file
                    .agent(&name, Mode::Sample)
                    .map_err(|e| value_error(format!("{e:#}")));
            }
            let s: String = v.extract().map_err(|_| {
                value_error(format!(
                    "player {i} must be an agent name or a policy file's bytes"
                ))
            })?;
            let spec: Spec = s
                .parse()
                .map_err(|e| value_error(format!("agent {s:?}: {e:#}")))?;
            spec.load()
                .map_err(|e| value_error(format!("agent {s:?}: {e:#}")))
        })
        .collect::<PyResult<_>>()?;
    let s = elo_settings(0, preset, cap, 0)?;
    let scores = py
        .detach(|| soccerlab_std::pen::elo::play_agent_jobs(&agents, &jobs, &s))
        .map_err(|e| value_error(format!("{e:#}")))?;
    Ok(scores.iter().map(|s| s.value()).collect())
}

/// The ratings of `players` players (1,500 each, K 16, player 0 pinned at 1,500) after
/// `scores` (1, 0.5 or 0 for each job's first player) of `jobs`, in job order.
#[pyfunction]
pub fn pen_elo_apply(players: usize, jobs: Vec<EloJob>, scores: Vec<f32>) -> PyResult<Vec<f32>> {
    let scores = crate::pyleague::scores_from_py(&scores)?;
    soccerlab_std::pen::elo::apply(players, &jobs, &scores)
        .map_err(|e| value_error(format!("{e:#}")))
}
