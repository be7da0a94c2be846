//! A Pen Football run's training league and the incremental Elo rating, held apart from
//! the learner: what a league actor of a distributed driver (`soccerlab.ray`) needs.
//!
//! - [`PyPenLeague`] (`soccerlab.PenLeague`): the opponent pool and its stream
//!   ([`soccerlab_std::pen::league`]), taken out of a run with `PenRun.take_league()` and put
//!   back with `PenRun.put_league(...)`; it draws every worker's opponent, records the games
//!   played against snapshots and takes the snapshots, with the single-process run's bits.
//! - [`PyPenEloIncremental`] (`soccerlab.PenEloIncremental`): `soccerlab pen elo`'s
//!   incremental rating one policy at a time ([`soccerlab_std::pen::elo::Incremental`]):
//!   a policy's games are drawn before it is rated, played anywhere (`pen_elo_play`), and
//!   applied in order.
//!
//! An opponent is named in Python as `None` (the baseline bot), `"self"` (self-play) or a
//! slot number (a snapshot).

use crate::pyrun::{anyhow_error, parse_config};
use crate::value_error;
use numpy::{PyArray1, PyReadonlyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBytes, PyDict, PyDictMethods, PyList};
use soccerlab_core::rating::Score;
use soccerlab_core::rating::league::Choice;
use soccerlab_core::train::pen::Tally;
use soccerlab_std::checkpoint;
use soccerlab_std::pen::elo;
use soccerlab_std::pen::league::LeagueState;
use soccerlab_std::pen::policy::{self as pol, PolicyFile};
use soccerlab_std::pen::train::{Resolved, RunConfig};

/// A choice as Python sees it.
pub(crate) fn choice_to_py(py: Python<'_>, c: Choice) -> PyResult<Bound<'_, PyAny>> {
    Ok(match c {
        Choice::Empty => py.None().into_bound(py),
        Choice::SelfPlay => "self".into_pyobject(py)?.into_any(),
        Choice::Slot(k) => k.into_pyobject(py)?.into_any(),
    })
}

/// A choice from Python (`None`, `"self"` or a slot).
pub(crate) fn choice_from_py(i: usize, v: &Bound<'_, PyAny>) -> PyResult<Choice> {
    if v.is_none() {
        return Ok(Choice::Empty);
    }
    if let Ok(s) = v.extract::<String>() {
        if s == "self" {
            return Ok(Choice::SelfPlay);
        }
        return Err(value_error(format!(
            "opponent {i} is {s:?}: an opponent is None (the bot), \"self\" or a slot number"
        )));
    }
    v.extract::<usize>().map(Choice::Slot).map_err(|_| {
        value_error(format!(
            "opponent {i}: an opponent is None (the bot), \"self\" or a slot number"
        ))
    })
}

/// A rollout's tally dict (`PenWorker.collect(...)["tally"]`).
pub(crate) fn tally_from_py(i: usize, tally: &Bound<'_, PyDict>) -> PyResult<Tally> {
    let get = |key: &str| -> PyResult<Bound<'_, PyAny>> {
        tally
            .get_item(key)?
            .ok_or_else(|| value_error(format!("tally {i} has no {key:?}")))
    };
    let pair = |key: &str| -> PyResult<[u32; 2]> {
        let v: Vec<u32> = get(key)?.extract()?;
        v.try_into()
            .map_err(|_| value_error(format!("tally {i}'s {key:?} must hold 2 counts")))
    };
    Ok(Tally {
        wins: pair("wins")?,
        draws: pair("draws")?,
        losses: pair("losses")?,
        ticks: get("ticks")?.extract()?,
        returns: get("returns")?.extract()?,
    })
}

/// A Pen Football run's league apart from its run (Python: `soccerlab.PenLeague`).
#[pyclass(name = "PenLeague", module = "soccerlab._core")]
pub struct PyPenLeague {
    config: RunConfig,
    resolved: Resolved,
    league: LeagueState,
}

#[pymethods]
impl PyPenLeague {
    /// The league of a run of `config` (its JSON configuration): `state` the bytes
    /// `PenRun.take_league()` returned, or none for a fresh run's empty league.
    #[new]
    #[pyo3(signature = (config, state = None))]
    fn new(config: &str, state: Option<&[u8]>) -> PyResult<PyPenLeague> {
        let config = parse_config(config)?;
        let league = match state {
            Some(b) => LeagueState::decode(b).map_err(anyhow_error)?,
            None => LeagueState::fresh(&config).map_err(anyhow_error)?,
        };
        let resolved = league.check(&config).map_err(anyhow_error)?;
        Ok(PyPenLeague {
            config,
            resolved,
            league,
        })
    }

    /// Snapshots held.
    #[getter]
    fn len(&self) -> usize {
        self.league.pool.len
    }

    /// The pool's capacity (0 without a league).
    #[getter]
    fn capacity(&self) -> usize {
        self.league.pool.entries.len()
    }

    /// Every worker's opponent of the next update, drawn in worker order from the league's
    /// stream: `None` (the baseline bot), `"self"` or a snapshot's slot.
    fn plan<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let choices = self.league.as_mut().plan(&self.config, &self.resolved);
        let list = PyList::empty(py);
        for c in choices {
            list.append(choice_to_py(py, c)?)?;
        }
        Ok(list)
    }

    /// The parameters of the snapshot in `slot`.
    fn snapshot<'py>(&self, py: Python<'py>, slot: usize) -> PyResult<Bound<'py, PyArray1<f32>>> {
        self.league
            .pool
            .snapshots
            .get(slot)
            .map(|p| PyArray1::from_slice(py, p))
            .ok_or_else(|| self.no_slot(slot))
    }

    /// The training steps at which the snapshot in `slot` was taken.
    fn snapshot_steps(&self, slot: usize) -> PyResult<u64> {
        if slot >= self.league.pool.len {
            return Err(self.no_slot(slot));
        }
        Ok(self.league.pool.entries[slot].id)
    }

    /// The snapshot in `slot` as `.slpol` bytes (what `pen train` saves in `policies/` at
    /// the same steps), for rating games.
    fn policy_bytes<'py>(&self, py: Python<'py>, slot: usize) -> PyResult<Bound<'py, PyBytes>> {
        let params = self
            .league
            .pool
            .snapshots
            .get(slot)
            .ok_or_else(|| self.no_slot(slot))?;
        let file = PolicyFile::of_params(
            &self.config,
            params.clone(),
            self.league.pool.entries[slot].id,
        );
        let b = checkpoint::encode(pol::KIND, &file).map_err(anyhow_error)?;
        Ok(PyBytes::new(py, &b))
    }

    /// `params` (a network of this run's) as `.slpol` bytes of a policy trained `steps`
    /// steps: what `policy_bytes` gives for a snapshot, for a network held elsewhere.
    fn policy_file<'py>(
        &self,
        py: Python<'py>,
        params: PyReadonlyArray1<'_, f32>,
        steps: u64,
    ) -> PyResult<Bound<'py, PyBytes>> {
        let params = params.as_slice().map_err(value_error)?;
        if params.len() != self.resolved.param_count() {
            return Err(value_error(format!(
                "the parameters hold {} values, the run's network {}",
                params.len(),
                self.resolved.param_count()
            )));
        }
        let file = PolicyFile::of_params(&self.config, params.to_vec(), steps);
        let b = checkpoint::encode(pol::KIND, &file).map_err(anyhow_error)?;
        Ok(PyBytes::new(py, &b))
    }

    /// The league's part of the end of an update: the games of every worker against its
    /// snapshot recorded in worker order (`choices` from `plan()`, `tallies` the rollouts'
    /// `"tally"` dicts, one per worker), then the snapshot of `params` (the learner after
    /// the update, at `steps`) when one is due. Returns the snapshot's slot, or `None`.
    /// Checked before anything changes.
    fn finish_update(
        &mut self,
        choices: Vec<Bound<'_, PyAny>>,
        tallies: Vec<Bound<'_, PyDict>>,
        steps: u64,
        params: PyReadonlyArray1<'_, f32>,
    ) -> PyResult<Option<usize>> {
        let choices = choices
            .iter()
            .enumerate()
            .map(|(i, c)| choice_from_py(i, c))
            .collect::<PyResult<Vec<_>>>()?;
        let tallies = tallies
            .iter()
            .enumerate()
            .map(|(i, t)| tally_from_py(i, t))
            .collect::<PyResult<Vec<_>>>()?;
        let params = params.as_slice().map_err(value_error)?;
        self.league
            .as_mut()
            .finish_update(
                &self.config,
                &self.resolved,
                &choices,
                &tallies,
                steps,
                params,
            )
            .map_err(anyhow_error)
    }

    /// The league as bytes, for `PenRun.put_league(...)` or `PenLeague(config, state=...)`.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyBytes>> {
        Ok(PyBytes::new(
            py,
            &self.league.encode().map_err(anyhow_error)?,
        ))
    }

    fn __repr__(&self) -> String {
        format!(
            "PenLeague(snapshots={}, capacity={})",
            self.league.pool.len,
            self.league.pool.entries.len()
        )
    }
}

impl PyPenLeague {
    fn no_slot(&self, slot: usize) -> PyErr {
        value_error(format!(
            "no snapshot in slot {slot}: the pool holds {}",
            self.league.pool.len
        ))
    }
}

/// `soccerlab pen elo`'s incremental rating, one policy at a time (Python:
/// `soccerlab.PenEloIncremental`).
#[pyclass(name = "PenEloIncremental", module = "soccerlab._core")]
pub struct PyPenEloIncremental {
    rating: elo::Incremental,
}

#[pymethods]
impl PyPenEloIncremental {
    /// Rates a run's policies against a pool whose ratings are `pool` (its first player
    /// pinned at 1,500, as `pen_elo_apply` returns them), `games` games per policy, seeded
    /// by `seed` and the run's `tag` (`pen elo` rates its k-th run with tag 0xE10 + k).
    #[new]
    #[pyo3(signature = (pool, games = 100, seed = 1, tag = 0xE10))]
    fn new(pool: Vec<f32>, games: u32, seed: u64, tag: u64) -> PyResult<PyPenEloIncremental> {
        if games == 0 {
            return Err(value_error("games must be at least 1"));
        }
        if pool.iter().any(|r| !r.is_finite()) {
            return Err(value_error("the pool's ratings must be finite numbers"));
        }
        let s = elo::Settings {
            preset: soccerlab_core::pen::Preset::Default,
            pool_games: 0,
            games,
            cap: 500,
            seed,
            threads: 1,
        };
        Ok(PyPenEloIncremental {
            rating: elo::Incremental::new(pool, &s, tag).map_err(anyhow_error)?,
        })
    }

    /// The next policy's games, `(a, b, a_on_red, seed)` with `a` the policy (player
    /// `len(pool)`, after the pool's players): play them with `pen_elo_play(pool_specs +
    /// [policy], jobs)`.
    fn jobs(&mut self) -> Vec<elo::Job> {
        self.rating.jobs()
    }

    /// Rates the next policy in order (trained for `steps`) from the scores (1, 0.5, 0) of
    /// the jobs `jobs()` gave it; returns `(rating, score)` and moves the pool's ratings.
    fn apply(&mut self, steps: u64, jobs: Vec<elo::Job>, scores: Vec<f32>) -> PyResult<(f32, f32)> {
        let scores = scores_from_py(&scores)?;
        let r = self
            .rating
            .apply(steps, &jobs, &scores)
            .map_err(anyhow_error)?;
        Ok((r.rating, r.score))
    }

    /// The pool's ratings as they stand.
    #[getter]
    fn pool(&self) -> Vec<f32> {
        self.rating.pool.clone()
    }
}

/// Scores 1, 0.5, 0 as the core's.
pub(crate) fn scores_from_py(scores: &[f32]) -> PyResult<Vec<Score>> {
    scores
        .iter()
        .map(|&v| {
            [Score::Win, Score::Draw, Score::Loss]
                .into_iter()
                .find(|s| s.value() == v)
                .ok_or_else(|| value_error(format!("a score is 1, 0.5 or 0, got {v}")))
        })
        .collect()
}
