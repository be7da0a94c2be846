//! Pen Football PPO runs driven from Python, one logical worker at a time: what a
//! distributed driver (`soccerlab.ray`) needs, with the same bits as `soccerlab pen train`.
//!
//! - [`PyPenRun`] (`soccerlab.PenRun`): the learner's side, a whole run state (the CLI's
//!   `state.slrun`). `begin_update()` draws the workers' opponents and hands out the frozen
//!   weights (or, with the league taken out, `take_league()`, takes the `PenLeague`'s
//!   choices); `finish_update(rollouts)` merges the workers' rollouts in worker order and runs
//!   the PPO update (the MLP's, or the feudal policy's over both levels); `train()` runs the
//!   CLI's single-process driver in place, the reference a distributed run is compared with.
//! - [`PyPenWorker`] (`soccerlab.PenWorker`): one logical worker, its environment copies
//!   and their random streams rooted exactly as `pen train` roots them, stepping in Rust
//!   (the GIL released) and returning its trajectory buffers as NumPy arrays (a feudal run's
//!   goals, slices and manager buffers too), with its copies' state as bytes (their goal
//!   windows too; the learner keeps them, so a lost worker is rebuilt from them).
//!
//! Both policies are split, the MLP and the feudal network; REINFORCE is not (each of its
//! games needs the previous update's weights, so there are no parallel rollouts to hand out).
//!
//! The work is [`soccerlab_std::pen::remote`]; this module converts and checks arguments.
//! Bad input (a malformed configuration, a rollout of the wrong worker, update or size) is a
//! `ValueError` naming what is wrong, and changes nothing.

use crate::value_error;
use numpy::{PyArray1, PyArrayDyn, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyDictMethods, PyList};
use soccerlab_core::train::pen as tp;
use soccerlab_std::checkpoint;
use soccerlab_std::pen::league::LeagueState;
use soccerlab_std::pen::policy::{self as pol, PolicyFile};
use soccerlab_std::pen::remote::{self, Extra, Plan, Rollout, Worker, WorkerState};
use soccerlab_std::pen::train::{self, RunConfig, RunState, Silent};

pub(crate) fn anyhow_error(e: anyhow::Error) -> PyErr {
    value_error(format!("{e:#}"))
}

pub(crate) fn parse_config(config: &str) -> PyResult<RunConfig> {
    let c: RunConfig = soccerlab_std::limits::json_object_text(
        config,
        "the configuration",
        "pen run configuration",
    )
    .map_err(anyhow_error)?;
    c.resolve().map_err(anyhow_error)?;
    Ok(c)
}

/// A Pen Football training run's learner (Python: `soccerlab.PenRun`).
#[pyclass(name = "PenRun", module = "soccerlab._core")]
pub struct PyPenRun {
    state: RunState,
    /// The update begun and not finished yet.
    plan: Option<Plan>,
    /// Whether the league was taken out (`take_league`) and not put back yet.
    league_away: bool,
}

#[pymethods]
impl PyPenRun {
    /// A fresh run of `config`, a JSON object with `pen train`'s configuration keys
    /// (`config.json` of a run folder; every key optional).
    #[new]
    fn new(config: &str) -> PyResult<PyPenRun> {
        let c = parse_config(config)?;
        Ok(PyPenRun {
            state: RunState::new(&c).map_err(anyhow_error)?,
            plan: None,
            league_away: false,
        })
    }

    /// A run's state from a `state.slrun` file or a run folder holding one.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<PyPenRun> {
        let p = if path.is_dir() {
            path.join("state.slrun")
        } else {
            path
        };
        let state: RunState = checkpoint::load(&p, train::KIND).map_err(anyhow_error)?;
        state.validate().map_err(anyhow_error)?;
        Ok(PyPenRun {
            state,
            plan: None,
            league_away: false,
        })
    }

    /// The configuration as JSON.
    #[getter]
    fn config(&self) -> PyResult<String> {
        serde_json::to_string(&self.state.config).map_err(value_error)
    }

    /// Logical workers.
    #[getter]
    fn workers(&self) -> u32 {
        self.state.config.workers
    }

    /// Samples per update (workers × copies × horizon).
    #[getter]
    fn samples_per_update(&self) -> u64 {
        self.state.config.samples()
    }

    /// Updates done.
    #[getter]
    fn updates(&self) -> u64 {
        self.state.updates
    }

    /// Environment steps done.
    #[getter]
    fn steps(&self) -> u64 {
        self.state.steps
    }

    /// Whether every step of the run is done.
    #[getter]
    fn done(&self) -> bool {
        self.state.done()
    }

    /// The learner's parameters (a copy).
    fn params<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        PyArray1::from_vec(py, self.state.params.clone())
    }

    /// Starts the next update: every worker's opponent, in worker order — `None` for the
    /// baseline bot, else the opponent network's parameters (a league snapshot, or the
    /// learner's own for self-play). Asked again before `finish_update`, it returns the same
    /// opponents (nothing is drawn twice), so a driver may redo a lost worker's rollout.
    ///
    /// With the league taken out (`take_league`), the opponents are drawn by the
    /// `PenLeague` and given here as `choices` (`PenLeague.plan()`: `None`, `"self"` or a
    /// slot, one per worker); the call then returns nothing, and the driver hands the
    /// workers the league's snapshots.
    #[pyo3(signature = (choices = None))]
    fn begin_update<'py>(
        &mut self,
        py: Python<'py>,
        choices: Option<Vec<Bound<'py, PyAny>>>,
    ) -> PyResult<Option<Bound<'py, PyList>>> {
        match (self.league_away, choices) {
            (true, None) => {
                return Err(value_error(
                    "the league is taken out of the run: pass the league's choices (PenLeague.plan())",
                ));
            }
            (false, Some(_)) => {
                return Err(value_error(
                    "the run draws its own opponents: choices apply only after take_league()",
                ));
            }
            (true, Some(choices)) => {
                let choices = choices
                    .iter()
                    .enumerate()
                    .map(|(i, c)| crate::pyleague::choice_from_py(i, c))
                    .collect::<PyResult<Vec<_>>>()?;
                let plan = remote::begin_update_with(&self.state, choices).map_err(anyhow_error)?;
                if let Some(p) = &self.plan
                    && p != &plan
                {
                    return Err(value_error(
                        "an update is begun with other opponents: finish it first",
                    ));
                }
                self.plan = Some(plan);
                return Ok(None);
            }
            (false, None) => {}
        }
        if self.plan.is_none() {
            self.plan = Some(remote::begin_update(&mut self.state).map_err(anyhow_error)?);
        }
        let Some(plan) = &self.plan else {
            return Err(value_error("no update begun (a bug)"));
        };
        let list = PyList::empty(py);
        for w in 0..self.state.config.workers {
            match plan.opponent(&self.state, w) {
                None => list.append(py.None())?,
                Some(p) => list.append(PyArray1::from_slice(py, p))?,
            }
        }
        Ok(Some(list))
    }

    /// Moves the league (the opponent pool and its stream) out of the run, as bytes for
    /// `PenLeague(config, state=...)`: a league actor then draws the opponents
    /// (`begin_update(choices)`), records the games and takes the snapshots
    /// (`PenLeague.finish_update`). `put_league` brings it back; `save` and `train` need
    /// it back.
    fn take_league<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        if self.league_away {
            return Err(value_error("the league is already taken out of the run"));
        }
        if self.plan.is_some() {
            return Err(value_error("an update is begun: finish it first"));
        }
        let league = LeagueState::take(&mut self.state).map_err(anyhow_error)?;
        let b = league.encode().map_err(anyhow_error)?;
        self.league_away = true;
        Ok(PyBytes::new(py, &b))
    }

    /// Puts a league back into the run (`PenLeague.state()`, checked against the run's
    /// configuration).
    fn put_league(&mut self, state: &[u8]) -> PyResult<()> {
        if !self.league_away {
            return Err(value_error(
                "the run holds its league: put_league applies after take_league()",
            ));
        }
        if self.plan.is_some() {
            return Err(value_error("an update is begun: finish it first"));
        }
        let league = LeagueState::decode(state).map_err(anyhow_error)?;
        league.put(&mut self.state).map_err(anyhow_error)?;
        self.league_away = false;
        Ok(())
    }

    /// Whether the league is taken out of the run.
    #[getter]
    fn league_away(&self) -> bool {
        self.league_away
    }

    /// Ends the update `begin_update` started, from every worker's rollout (the dicts
    /// `PenWorker.collect` returns), one per worker in worker order; the PPO update runs on
    /// `threads` threads (the result does not depend on them).
    #[pyo3(signature = (rollouts, threads = 1))]
    fn finish_update(
        &mut self,
        py: Python<'_>,
        rollouts: Vec<Bound<'_, PyDict>>,
        threads: usize,
    ) -> PyResult<()> {
        let Some(plan) = self.plan.clone() else {
            return Err(value_error(
                "no update begun: call begin_update() before finish_update()",
            ));
        };
        let rs = rollouts
            .iter()
            .enumerate()
            .map(|(i, d)| rollout_from_dict(i, d))
            .collect::<PyResult<Vec<Rollout>>>()?;
        let state = &mut self.state;
        py.detach(|| remote::finish_update(state, &plan, &rs, threads.max(1), &mut Silent))
            .map_err(anyhow_error)?;
        self.plan = None;
        Ok(())
    }

    /// Worker `worker`'s environment copies as they stand, as bytes for `PenWorker(...,
    /// state=...)`: how a lost worker is rebuilt.
    fn worker_state<'py>(&self, py: Python<'py>, worker: u32) -> PyResult<Bound<'py, PyBytes>> {
        let s = WorkerState::of_run(&self.state, worker).map_err(anyhow_error)?;
        Ok(PyBytes::new(py, &s.encode().map_err(anyhow_error)?))
    }

    /// Trains on in this process with `soccerlab pen train`'s own driver, on `threads`
    /// threads, until the run is done (or `max_updates` more updates).
    #[pyo3(signature = (threads = 1, max_updates = None))]
    fn train(&mut self, py: Python<'_>, threads: usize, max_updates: Option<u64>) -> PyResult<()> {
        if self.plan.is_some() {
            return Err(value_error(
                "an update is begun: finish it before training on",
            ));
        }
        self.league_home()?;
        let state = &mut self.state;
        py.detach(|| train::drive(state, threads.max(1), max_updates, &mut Silent))
            .map_err(anyhow_error)?;
        Ok(())
    }

    /// The latest policy as `policy.slpol` bytes (what `pen train` writes).
    fn policy_bytes<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        let b = checkpoint::encode(pol::KIND, &PolicyFile::of_run(&self.state))
            .map_err(anyhow_error)?;
        Ok(PyBytes::new(py, &b))
    }

    /// The metrics, one JSON object per update (the rows of `metrics.csv`), as a JSON array.
    fn metrics_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.state.rows).map_err(value_error)
    }

    /// The evaluations against the baseline bot (`evals.csv`), as a JSON array.
    fn evals_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.state.evals).map_err(value_error)
    }

    /// Writes a run folder into `dir` (made if missing): `config.json`, `state.slrun`,
    /// `policy.slpol`, `metrics.csv` and `evals.csv`, as `soccerlab pen train` writes them
    /// (its plots and report are the CLI's); `soccerlab pen train --resume` continues it.
    fn save(&self, dir: std::path::PathBuf) -> PyResult<()> {
        self.league_home()?;
        let s = &self.state;
        std::fs::create_dir_all(&dir)
            .map_err(|e| value_error(format!("creating {}: {e}", dir.display())))?;
        let json = serde_json::to_string_pretty(&s.config).map_err(value_error)?;
        soccerlab_std::fsutil::write_text(&dir.join("config.json"), &(json + "\n"))
            .map_err(anyhow_error)?;
        checkpoint::save(&dir.join("state.slrun"), train::KIND, s).map_err(anyhow_error)?;
        PolicyFile::of_run(s)
            .save(&dir.join("policy.slpol"))
            .map_err(anyhow_error)?;
        train::write_tables(&dir, s).map_err(anyhow_error)
    }

    fn __repr__(&self) -> String {
        format!(
            "PenRun(workers={}, updates={}, steps={} of {})",
            self.state.config.workers,
            self.state.updates,
            self.state.steps,
            self.state.config.steps
        )
    }
}

impl PyPenRun {
    /// Refuses what needs the run's league while it is taken out.
    fn league_home(&self) -> PyResult<()> {
        if self.league_away {
            return Err(value_error(
                "the league is taken out of the run: put it back first (put_league(league.state()))",
            ));
        }
        Ok(())
    }
}

/// One logical worker of a Pen Football run (Python: `soccerlab.PenWorker`).
#[pyclass(name = "PenWorker", module = "soccerlab._core")]
pub struct PyPenWorker {
    worker: Worker,
}

#[pymethods]
impl PyPenWorker {
    /// Worker `worker` of the run `config` (JSON, as for `PenRun`): fresh copies rooted as
    /// `pen train` roots them, or the copies in `state` (bytes from `PenRun.worker_state`
    /// or the last rollout's `"state"`).
    #[new]
    #[pyo3(signature = (config, worker, state = None))]
    fn new(config: &str, worker: u32, state: Option<&[u8]>) -> PyResult<PyPenWorker> {
        let c = parse_config(config)?;
        let worker = match state {
            None => Worker::new(&c, worker),
            Some(b) => {
                let s = WorkerState::decode(b).map_err(anyhow_error)?;
                if s.worker != worker {
                    return Err(value_error(format!(
                        "the state is worker {}'s, not worker {worker}'s",
                        s.worker
                    )));
                }
                Worker::resume(&c, s)
            }
        }
        .map_err(anyhow_error)?;
        Ok(PyPenWorker { worker })
    }

    /// The worker's index.
    #[getter]
    fn worker(&self) -> u32 {
        self.worker.state().worker
    }

    /// The update the worker is ready to collect (updates it has collected so far, from
    /// the run's start).
    #[getter]
    fn update(&self) -> u64 {
        self.worker.state().update
    }

    /// Its copies as bytes (see `PenRun.worker_state`).
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(
            py,
            &self.worker.state().encode().map_err(anyhow_error)?,
        ))
    }

    /// Collects update `update`'s rollout with the learner's frozen `params` (float32)
    /// against `opponent` (`None`: the baseline bot; else float32 parameters, as
    /// `PenRun.begin_update` gives them). Returns a dict of NumPy arrays (`obs` (n, 12),
    /// `actions` (n, 3) uint32, `logp`, `values`, `rewards`, `terminated`, `truncated`
    /// (uint8), `final_values`, `advantages`, `returns` (n,), `last_values` (copies,)),
    /// with `worker`, `update`, `tally` (the finished games) and `state` (the copies after
    /// it, bytes). A feudal run's rollout also holds `goals` and `slices` (n, G),
    /// `slice_logp`, `manager_values`, `manager_final_values`, `intrinsic`,
    /// `manager_advantages`, `manager_returns` (n,) and `manager_last_values` (copies,).
    #[pyo3(signature = (update, params, opponent = None))]
    fn collect<'py>(
        &mut self,
        py: Python<'py>,
        update: u64,
        params: PyReadonlyArray1<'py, f32>,
        opponent: Option<PyReadonlyArray1<'py, f32>>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let p: Vec<f32> = params.as_array().iter().copied().collect();
        let o: Option<Vec<f32>> = opponent.map(|a| a.as_array().iter().copied().collect());
        let worker = &mut self.worker;
        let ro = py
            .detach(|| worker.collect(update, &p, o.as_deref()))
            .map_err(anyhow_error)?;
        rollout_to_dict(py, ro)
    }

    fn __repr__(&self) -> String {
        format!(
            "PenWorker(worker={}, update={})",
            self.worker.state().worker,
            self.worker.state().update
        )
    }
}

fn rows<'py, T: numpy::Element>(
    py: Python<'py>,
    v: Vec<T>,
    width: usize,
) -> PyResult<Bound<'py, PyArrayDyn<T>>> {
    let n = v.len() / width;
    let shape: Vec<usize> = if width == 1 { vec![n] } else { vec![n, width] };
    PyArray1::from_vec(py, v).reshape(shape)
}

fn rollout_to_dict(py: Python<'_>, ro: Rollout) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("worker", ro.worker)?;
    d.set_item("update", ro.update)?;
    d.set_item("obs", rows(py, ro.obs, tp::OBS)?)?;
    d.set_item("actions", rows(py, ro.actions, tp::HEADS)?)?;
    d.set_item("logp", rows(py, ro.logp, 1)?)?;
    d.set_item("values", rows(py, ro.values, 1)?)?;
    d.set_item("rewards", rows(py, ro.rewards, 1)?)?;
    d.set_item("terminated", rows(py, ro.terminated, 1)?)?;
    d.set_item("truncated", rows(py, ro.truncated, 1)?)?;
    d.set_item("final_values", rows(py, ro.final_values, 1)?)?;
    d.set_item("last_values", rows(py, ro.last_values, 1)?)?;
    d.set_item("advantages", rows(py, ro.advantages, 1)?)?;
    d.set_item("returns", rows(py, ro.returns, 1)?)?;
    // A feudal run's buffers (an MLP run's are empty and left out).
    let f = ro.feudal;
    if !f.slice_logp.is_empty() {
        let g = f.goals.len() / f.slice_logp.len();
        d.set_item("goals", rows(py, f.goals, g)?)?;
        d.set_item("slices", rows(py, f.slices, g)?)?;
        d.set_item("slice_logp", rows(py, f.slice_logp, 1)?)?;
        d.set_item("manager_values", rows(py, f.manager_values, 1)?)?;
        d.set_item("manager_final_values", rows(py, f.manager_final_values, 1)?)?;
        d.set_item("manager_last_values", rows(py, f.manager_last_values, 1)?)?;
        d.set_item("intrinsic", rows(py, f.intrinsic, 1)?)?;
        d.set_item("manager_advantages", rows(py, f.manager_advantages, 1)?)?;
        d.set_item("manager_returns", rows(py, f.manager_returns, 1)?)?;
    }
    let t = PyDict::new(py);
    t.set_item("wins", ro.tally.wins.to_vec())?;
    t.set_item("draws", ro.tally.draws.to_vec())?;
    t.set_item("losses", ro.tally.losses.to_vec())?;
    t.set_item("ticks", ro.tally.ticks)?;
    t.set_item("returns", ro.tally.returns)?;
    d.set_item("tally", t)?;
    d.set_item(
        "state",
        PyBytes::new(py, &ro.next.encode().map_err(anyhow_error)?),
    )?;
    Ok(d)
}

fn item<'py>(i: usize, d: &Bound<'py, PyDict>, key: &str) -> PyResult<Bound<'py, PyAny>> {
    d.get_item(key)?
        .ok_or_else(|| value_error(format!("rollout {i} has no {key:?}")))
}

/// A NumPy array of `T` (any shape and layout), flattened in C order.
fn array<T: numpy::Element + Copy>(i: usize, d: &Bound<'_, PyDict>, key: &str) -> PyResult<Vec<T>> {
    let a = item(i, d, key)?;
    let a = a.cast::<PyArrayDyn<T>>().map_err(|_| {
        value_error(format!(
            "rollout {i}'s {key:?} must be a NumPy array of {}",
            std::any::type_name::<T>()
        ))
    })?;
    let r = a.readonly();
    let _ = r.shape();
    Ok(r.as_array().iter().copied().collect())
}

/// [`array`], or empty when `key` is absent (a feudal buffer in an MLP run's rollout).
fn optional_array(i: usize, d: &Bound<'_, PyDict>, key: &str) -> PyResult<Vec<f32>> {
    if d.contains(key)? {
        array(i, d, key)
    } else {
        Ok(Vec::new())
    }
}

fn rollout_from_dict(i: usize, d: &Bound<'_, PyDict>) -> PyResult<Rollout> {
    let tally: Bound<'_, PyDict> = item(i, d, "tally")?
        .cast_into::<PyDict>()
        .map_err(|_| value_error(format!("rollout {i}'s \"tally\" must be a dict")))?;
    let t = crate::pyleague::tally_from_py(i, &tally)?;
    let state: Vec<u8> = item(i, d, "state")?
        .cast::<PyBytes>()
        .map_err(|_| value_error(format!("rollout {i}'s \"state\" must be bytes")))?
        .as_bytes()
        .to_vec();
    let next = WorkerState::decode(&state).map_err(anyhow_error)?;
    Ok(Rollout {
        worker: item(i, d, "worker")?.extract()?,
        update: item(i, d, "update")?.extract()?,
        obs: array(i, d, "obs")?,
        actions: array(i, d, "actions")?,
        logp: array(i, d, "logp")?,
        values: array(i, d, "values")?,
        rewards: array(i, d, "rewards")?,
        terminated: array(i, d, "terminated")?,
        truncated: array(i, d, "truncated")?,
        final_values: array(i, d, "final_values")?,
        last_values: array(i, d, "last_values")?,
        advantages: array(i, d, "advantages")?,
        returns: array(i, d, "returns")?,
        feudal: Extra {
            goals: optional_array(i, d, "goals")?,
            slices: optional_array(i, d, "slices")?,
            slice_logp: optional_array(i, d, "slice_logp")?,
            manager_values: optional_array(i, d, "manager_values")?,
            manager_final_values: optional_array(i, d, "manager_final_values")?,
            manager_last_values: optional_array(i, d, "manager_last_values")?,
            intrinsic: optional_array(i, d, "intrinsic")?,
            manager_advantages: optional_array(i, d, "manager_advantages")?,
            manager_returns: optional_array(i, d, "manager_returns")?,
        },
        tally: t,
        next,
    })
}
