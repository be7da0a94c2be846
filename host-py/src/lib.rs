//! `soccerlab._core`: the pyo3 module under the `soccerlab` Python package (DESIGN.md,
//! "Hosts"). Thin: it builds environments of the core ([`soccerlab_core::systems::AnyEnv`])
//! from names and a few keyword arguments, steps them, and copies rewards and observations
//! into NumPy arrays. The Gymnasium and PettingZoo classes are Python (`python/soccerlab/`),
//! and build their spaces and agent names from the core's environment spec.
//!
//! - [`PyEnv`] (`Env` in Python): one environment, any system, every agent's action per step.
//! - [`PyVecEnv`] (`VecEnv`): `n` copies of one concrete environment type stepped inside
//!   Rust ([`soccerlab_core::batch`]), with Gymnasium's same-step autoreset, filling
//!   `(n, agents, observation_len)` observations in one call and allocating nothing per step.
//!
//! - [`pyrun::PyPenRun`] and [`pyrun::PyPenWorker`] (`PenRun`, `PenWorker`): a Pen Football
//!   PPO run's learner and its logical workers apart, for distributed drivers
//!   (`soccerlab.ray`), with `soccerlab pen train`'s bits.
//! - [`pyleague::PyPenLeague`] and [`pyleague::PyPenEloIncremental`] (`PenLeague`,
//!   `PenEloIncremental`): a run's league and the incremental Elo rating held apart from
//!   the learner (a distributed driver's league actor).
//!
//! Errors of the core (an action out of range, a wrong number of actions, a bad
//! configuration) become `ValueError` with the core's message; sizes past the stated limits
//! are refused before anything is allocated; nothing panics on user input.

#![forbid(unsafe_code)]

mod envs;
mod pyleague;
mod pypolicy;
mod pyqnet;
mod pyrun;
mod vec;

use envs::Envs;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use soccerlab_core::env::Env as _;
use soccerlab_core::policy::{Seats, Versus};
use soccerlab_core::rng::{self, Rng};
use soccerlab_core::systems::AnyEnv;
use soccerlab_core::{batch, fixture, grid, pen, pitch, policy};
use soccerlab_std::clip;

pub(crate) fn value_error(e: impl core::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// A Pen Football reward given from Python: a name or the four weights.
#[derive(FromPyObject)]
enum RewardArg {
    /// `score`, `misc`, `v1`, `paper`.
    Name(String),
    /// `(w_s, w_k, w_m, w_j)`.
    Weights((f32, f32, f32, f32)),
}

/// One environment of any system (Python: `soccerlab._core.Env`).
#[pyclass(name = "Env", module = "soccerlab._core")]
#[derive(Clone)]
pub struct PyEnv {
    pub(crate) env: Envs,
    rewards: Vec<f32>,
    actions: Vec<u32>,
}

impl PyEnv {
    fn new(env: impl Into<Envs>) -> PyEnv {
        let env = env.into();
        let agents = env.agents();
        PyEnv {
            env,
            rewards: vec![0.0; agents],
            actions: vec![0; agents],
        }
    }
}

/// Checks Python action values (any integers) against an environment's action counts
/// and writes them into `out`: negative, too large or non-integral values are refused.
fn check_actions(env: &Envs, actions: &[i64], out: &mut [u32]) -> PyResult<()> {
    if actions.len() != env.agents() {
        return Err(value_error(format!(
            "expected {} actions (one per agent), got {}",
            env.agents(),
            actions.len()
        )));
    }
    for (i, (&a, o)) in actions.iter().zip(out.iter_mut()).enumerate() {
        let count = env.action_count(i);
        if a < 0 || a >= count as i64 {
            return Err(value_error(format!(
                "action {a} of agent {i} is out of range (the agent has {count} actions: 0..{count})"
            )));
        }
        *o = a as u32;
    }
    Ok(())
}

fn grid_homes(name: &str) -> PyResult<grid::Homes> {
    grid::Homes::from_name(name).ok_or_else(|| {
        value_error(format!(
            "unknown home set {:?} (known: {})",
            clip(name),
            grid::Homes::NAMES.join(", ")
        ))
    })
}

pub(crate) fn pen_preset(name: &str) -> PyResult<pen::Preset> {
    pen::Preset::from_name(name).ok_or_else(|| {
        value_error(format!(
            "unknown pen preset {:?} (known: {})",
            clip(name),
            pen::Preset::NAMES.join(", ")
        ))
    })
}

#[pymethods]
impl PyEnv {
    /// Grid Soccer: `preset` "paper" (Desai 2015) or "gss" (Grid Soccer Simulator);
    /// `team_size` players a side (1-11); optional field size; `kickoff` "left" (default),
    /// "conceding" (the paper's: the team that conceded kicks off the next episode) or
    /// "random"; `homes` the home cells of (left, right): "gss" (GSS's defaults), "hc" (the
    /// hand-coded client's) or "random" (the random client's), the preset's when omitted.
    /// With `opponent` ("random" or "hc", GSS's hand-coded agent) the right team is played
    /// by it, with its client's homes unless `homes` says otherwise, and only the left
    /// team's players are agents.
    #[staticmethod]
    #[pyo3(signature = (preset = "paper", team_size = 1, rows = None, cols = None, opponent = None, kickoff = None, homes = None))]
    fn grid(
        preset: &str,
        team_size: u8,
        rows: Option<u8>,
        cols: Option<u8>,
        opponent: Option<&str>,
        kickoff: Option<&str>,
        homes: Option<(String, String)>,
    ) -> PyResult<PyEnv> {
        let mut cfg = grid::Config::preset(grid::Preset::from_name(preset).map_err(value_error)?);
        cfg.team_size = team_size;
        cfg.rows = rows.unwrap_or(cfg.rows);
        cfg.cols = cols.unwrap_or(cfg.cols);
        if let Some(k) = kickoff {
            cfg.kickoff = grid::Kickoff::from_name(k).ok_or_else(|| {
                value_error(format!(
                    "unknown kickoff rule {:?} (known: {})",
                    clip(k),
                    grid::Kickoff::NAMES.join(", ")
                ))
            })?;
        }
        let bot = match opponent {
            None => None,
            Some("random") => Some(policy::grid::Bot::random()),
            Some("hc") => Some(policy::grid::Bot::HandCoded),
            Some(name) => {
                return Err(value_error(format!(
                    "unknown grid opponent {:?} (known: random, hc)",
                    clip(name)
                )));
            }
        };
        if let Some(h) = bot.as_ref().and_then(|b| b.homes()) {
            cfg.homes[1] = h;
        }
        if let Some((left, right)) = homes {
            cfg.homes = [grid_homes(&left)?, grid_homes(&right)?];
        }
        let game = grid::Env::new(cfg).map_err(value_error)?;
        let any: AnyEnv = match bot {
            None => game.into(),
            Some(b) => {
                let n = team_size as usize;
                Versus::new(game, b, Seats::range(n, 2 * n))
                    .map_err(value_error)?
                    .into()
            }
        };
        Ok(PyEnv::new(any))
    }

    /// Pen Football: `mode` "two_player" (red and blue both agents), "versus" (one side,
    /// `side` "red" or "blue", against `opponent`: the bots dummy, random, atul, or a trained
    /// policy `net:FILE` (greedy) / `sample:FILE` (sampling), FILE a .slpol or a
    /// `pen train` run folder), "drill" (`drill` by name, `par` its parameter, default the
    /// middle of its range) or "curriculum"; `preset` "default" or "classic"; `reward` of the
    /// two-player and versus modes: "score" (default), "misc", "v1", "paper" (100·S + 10·K +
    /// 0.1·M − 1·J) or the four weights (w_s, w_k, w_m, w_j) of that shape (drills have
    /// their own rewards); `max_ticks` the truncation (default 1800); `start_jitter` in
    /// [0, 1] randomises each kick-off (default 0).
    #[staticmethod]
    #[pyo3(signature = (mode = "two_player", preset = "default", opponent = None, side = "red", drill = None, par = None, reward = None, max_ticks = None, start_jitter = None))]
    #[allow(clippy::too_many_arguments)]
    fn pen(
        mode: &str,
        preset: &str,
        opponent: Option<&str>,
        side: &str,
        drill: Option<&str>,
        par: Option<f32>,
        reward: Option<RewardArg>,
        max_ticks: Option<u32>,
        start_jitter: Option<f32>,
    ) -> PyResult<PyEnv> {
        let preset = pen_preset(preset)?;
        let unused = |what: &str| {
            Err(value_error(format!(
                "{what} does not apply to pen mode {mode:?}"
            )))
        };
        if mode != "versus" && opponent.is_some() {
            return unused("opponent");
        }
        if mode != "versus" && side != "red" {
            return unused("side");
        }
        if mode != "drill" && (drill.is_some() || par.is_some()) {
            return unused("drill and par");
        }
        let two = matches!(mode, "two_player" | "versus");
        if !two && (reward.is_some() || start_jitter.is_some()) {
            return unused("reward and start_jitter (drills have their own)");
        }
        let env = match mode {
            "two_player" | "versus" => {
                let mut cfg = pen::env::Config::two_player(preset);
                cfg.reward = match reward {
                    None => pen::reward::Reward::Score,
                    Some(RewardArg::Name(n)) => {
                        pen::reward::Reward::from_name(&n).ok_or_else(|| {
                            value_error(format!(
                                "unknown pen reward {:?} (known: {}, or (w_s, w_k, w_m, w_j))",
                                clip(&n),
                                pen::reward::Reward::NAMES.join(", ")
                            ))
                        })?
                    }
                    Some(RewardArg::Weights((w_s, w_k, w_m, w_j))) => {
                        pen::reward::Reward::Shaped { w_s, w_k, w_m, w_j }
                    }
                };
                if let Some(t) = max_ticks {
                    cfg.max_ticks = t;
                }
                cfg.start_jitter = start_jitter.unwrap_or(0.0);
                pen::Env::new(cfg).map_err(value_error)?
            }
            "drill" => {
                let name = drill.unwrap_or("shoot_left");
                let d = pen::drill::Drill::from_name(name)
                    .map_err(|e| value_error(format!("drill {:?}: {e}", clip(name))))?;
                let (lo, hi) = d.par_range();
                let cfg =
                    pen::env::Config::drill_named(preset, name, par.unwrap_or(0.5 * (lo + hi)))
                        .map_err(value_error)?;
                pen::Env::new(cfg).map_err(value_error)?
            }
            "curriculum" => {
                pen::Env::new(pen::env::Config::curriculum(preset)).map_err(value_error)?
            }
            m => {
                return Err(value_error(format!(
                    "unknown pen mode {:?} (known: two_player, versus, drill, curriculum)",
                    clip(m)
                )));
            }
        };
        if mode != "versus" {
            return Ok(PyEnv::new(AnyEnv::from(env)));
        }
        let name = opponent.unwrap_or("atul");
        let spec: soccerlab_std::pen::agents::Spec = name.parse().map_err(|e: String| {
            value_error(e.replace("unknown pen agent", "unknown pen opponent"))
        })?;
        let seats = match side {
            "red" => Seats::one(1),
            "blue" => Seats::one(0),
            s => {
                return Err(value_error(format!(
                    "unknown side {:?} (known: red, blue)",
                    clip(s)
                )));
            }
        };
        let agent = spec.load().map_err(|e| value_error(format!("{e:#}")))?;
        Ok(match agent {
            soccerlab_std::pen::agents::Agent::Bot(bot) => PyEnv::new(AnyEnv::from(
                Versus::new(env, bot, seats).map_err(value_error)?,
            )),
            net => PyEnv::new(Envs::PenNet(
                Versus::new(env, net, seats).map_err(value_error)?,
            )),
        })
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
        Ok(PyEnv::new(AnyEnv::from(
            pitch::Env::new(cfg).map_err(value_error)?,
        )))
    }

    /// The environment of a golden fixture scenario (`soccerlab._core.fixtures()`), not yet
    /// reset: replaying the fixture's actions must reproduce its digests.
    #[staticmethod]
    fn fixture(name: &str) -> PyResult<PyEnv> {
        let s = fixture::find(name)
            .ok_or_else(|| value_error(format!("no fixture scenario named {:?}", clip(name))))?;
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

    /// The built-in player of the other seats (`random`, `hc`, `atul`, ...), if any.
    #[getter]
    fn opponent(&self) -> Option<&'static str> {
        match &self.env {
            Envs::Any(AnyEnv::GridVersus(v)) => Some(match v.policy() {
                policy::grid::Bot::Random(_) => "random",
                policy::grid::Bot::HandCoded => "hc",
                policy::grid::Bot::Dp(_) => "dp",
                policy::grid::Bot::Greedy(_) => "q",
            }),
            Envs::Any(AnyEnv::PenVersus(v)) => Some(v.policy().name()),
            Envs::PenNet(_) => Some("net"),
            _ => None,
        }
    }

    /// Agents acting each step.
    #[getter]
    fn agents(&self) -> usize {
        self.env.agents()
    }

    /// The agents' names (`left_0`, `red`, `attacker_2`, ...), from the core's spec.
    #[getter]
    fn agent_names(&self) -> Vec<&'static str> {
        (0..self.env.agents())
            .map(|i| self.env.agent_name(i))
            .collect()
    }

    /// Observation length per agent.
    #[getter]
    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    /// `(low, high)` per observation component: the bounds the core proves for every
    /// reachable state (each environment's docs give the derivation; the conformance tests
    /// check them over random play).
    #[getter]
    fn observation_bounds(&self) -> (Vec<f32>, Vec<f32>) {
        (0..self.env.observation_len())
            .map(|i| {
                let b = self.env.observation_bounds(i);
                (b.low, b.high)
            })
            .unzip()
    }

    /// Number of actions of each agent.
    #[getter]
    fn action_counts(&self) -> Vec<u32> {
        (0..self.env.agents())
            .map(|i| self.env.action_count(i))
            .collect()
    }

    /// The action names of agent `agent` (`hold`, `E`, `pass_1`, `right+jump`, `shot`, ...).
    fn action_names(&self, agent: usize) -> PyResult<Vec<&'static str>> {
        if agent >= self.env.agents() {
            return Err(value_error(format!(
                "no agent {agent}: the environment has {}",
                self.env.agents()
            )));
        }
        Ok((0..self.env.action_count(agent))
            .map(|a| self.env.action_name(agent, a))
            .collect())
    }

    /// The most steps an episode lasts.
    #[getter]
    fn max_episode_steps(&self) -> u32 {
        self.env.max_episode_steps()
    }

    /// Whether the episode has ended (steps are refused until `reset`).
    #[getter]
    fn is_over(&self) -> bool {
        self.env.is_over()
    }

    /// Starts an episode from `seed` (same seed, same episode, on every platform).
    fn reset(&mut self, seed: u64) {
        self.env.reset(seed);
    }

    /// One step with every agent's action: `(rewards, terminated, truncated)`. Actions
    /// must be integers in range; a refused step changes nothing.
    fn step<'py>(
        &mut self,
        py: Python<'py>,
        actions: Vec<i64>,
    ) -> PyResult<(Bound<'py, PyArray1<f32>>, bool, bool)> {
        check_actions(&self.env, &actions, &mut self.actions)?;
        let s = self
            .env
            .step(&self.actions, &mut self.rewards)
            .map_err(value_error)?;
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
            batch::observe_rows(&self.env, w.as_slice_mut().map_err(value_error)?);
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

/// The names of the fixture scenarios whose environments [`PyEnv::fixture`] builds.
#[pyfunction]
fn fixtures() -> Vec<&'static str> {
    fixture::SCENARIOS
        .iter()
        .filter(|s| s.env().is_some())
        .map(|s| s.name)
        .collect()
}

/// `Rng::derive_seed`: a child seed of `seed`.
#[pyfunction]
fn derive_seed(seed: u64, index: u64) -> u64 {
    Rng::derive_seed(seed, index)
}

/// The seed rule: the seed of episode `episode` of a sequence rooted at `root` (`root`
/// itself for episode 0).
#[pyfunction]
fn episode_seed(root: u64, episode: u64) -> u64 {
    rng::episode_seed(root, episode)
}

/// The seed rule: the root seed of copy `copy` of a batch reset with `seed` (`seed + copy`).
#[pyfunction]
fn copy_root(seed: u64, copy: u64) -> u64 {
    rng::copy_root(seed, copy)
}

/// A recorded Pen Football game (`.slpt`, from `soccerlab pen watch --trajectory`), read
/// with the CLI's own code: `{"preset", "seed", "mode", "red", "blue", "keys", "digest"}`,
/// `keys` a `(ticks, 2)` array of the game keys red and blue held (blue's not mirrored).
#[pyfunction]
fn load_trajectory<'py>(
    py: Python<'py>,
    path: std::path::PathBuf,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    use pyo3::types::PyDictMethods;
    let t =
        soccerlab_std::pen::trajectory::load(&path).map_err(|e| value_error(format!("{e:#}")))?;
    t.validate(&path.display().to_string())
        .map_err(|e| value_error(format!("{e:#}")))?;
    let d = pyo3::types::PyDict::new(py);
    d.set_item("preset", &t.preset)?;
    d.set_item("seed", t.seed)?;
    d.set_item("mode", t.mode.name())?;
    d.set_item("red", &t.red)?;
    d.set_item("blue", &t.blue)?;
    let flat: Vec<u8> = t.keys.iter().flatten().copied().collect();
    let keys = PyArray1::from_vec(py, flat)
        .reshape([t.keys.len(), 2])
        .map_err(value_error)?;
    d.set_item("keys", keys)?;
    d.set_item("digest", t.digest)?;
    Ok(d)
}

/// The module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyEnv>()?;
    m.add_class::<vec::PyVecEnv>()?;
    m.add_class::<pypolicy::PyPolicy>()?;
    m.add_class::<pypolicy::PyElo>()?;
    m.add_class::<pyqnet::PyQNet>()?;
    m.add_class::<pyrun::PyPenRun>()?;
    m.add_class::<pyrun::PyPenWorker>()?;
    m.add_class::<pyleague::PyPenLeague>()?;
    m.add_class::<pyleague::PyPenEloIncremental>()?;
    m.add_function(wrap_pyfunction!(pypolicy::elo_expected, m)?)?;
    m.add_function(wrap_pyfunction!(pypolicy::pen_elo_jobs, m)?)?;
    m.add_function(wrap_pyfunction!(pypolicy::pen_elo_play, m)?)?;
    m.add_function(wrap_pyfunction!(pypolicy::pen_elo_apply, m)?)?;
    m.add_function(wrap_pyfunction!(pyqnet::pitch_eval, m)?)?;
    m.add_function(wrap_pyfunction!(fixtures, m)?)?;
    m.add_function(wrap_pyfunction!(derive_seed, m)?)?;
    m.add_function(wrap_pyfunction!(episode_seed, m)?)?;
    m.add_function(wrap_pyfunction!(copy_root, m)?)?;
    m.add_function(wrap_pyfunction!(load_trajectory, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
