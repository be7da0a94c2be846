//! Trained pitch Q-networks from Python (`soccerlab.QNet`): a `qnet.slq` file (or a
//! `pitch train` run folder) read with the CLI's code (`soccerlab_std::pitch::qnet`),
//! acting greedily on pitch observations (61 values, one attacker each). The forward pass
//! is the core's `forward_one`, the same bits as the CLI and the training loop's acting.

use crate::value_error;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2, PyUntypedArrayMethods};
use pyo3::prelude::*;
use soccerlab_core::policy::pitch::QNet;
use soccerlab_std::pitch::qnet::QNetFile;

/// A trained pitch Q-network (Python: `soccerlab.QNet`).
#[pyclass(name = "QNet", module = "soccerlab._core")]
pub struct PyQNet {
    file: QNetFile,
    net: QNet<Vec<f32>>,
}

fn row(net: &QNet<Vec<f32>>, obs: &[f32]) -> PyResult<[f32; 12]> {
    let mut q = [0.0f32; 12];
    net.q_values(obs, &mut q).ok_or_else(|| {
        value_error(format!(
            "an observation must hold {} finite values (got {})",
            net.shape().inputs,
            obs.len()
        ))
    })?;
    Ok(q)
}

#[pymethods]
impl PyQNet {
    /// Reads `qnet.slq` (kind PQNT), or a run folder's `qnet.slq`; refuses another
    /// network shape or observation layout with a message.
    #[staticmethod]
    fn load(path: std::path::PathBuf) -> PyResult<PyQNet> {
        let p = if path.is_dir() {
            path.join("qnet.slq")
        } else {
            path
        };
        let file = QNetFile::load(&p).map_err(|e| value_error(format!("{e:#}")))?;
        let net = file.validate().map_err(|e| value_error(format!("{e:#}")))?;
        Ok(PyQNet { file, net })
    }

    /// `ddqn`, `ddqn-irl` or `dqaas`.
    #[getter]
    fn algo(&self) -> String {
        self.file.algo.clone()
    }

    /// Environment steps trained.
    #[getter]
    fn steps(&self) -> u64 {
        self.file.steps
    }

    /// Hidden widths.
    #[getter]
    fn hidden(&self) -> Vec<u16> {
        self.file.hidden.clone()
    }

    /// The reward weights trained with, per attacker (4 lists of 26).
    #[getter]
    fn weights(&self) -> Vec<Vec<f32>> {
        self.file.weights.clone()
    }

    /// The 12 action values of one observation.
    fn q_values<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray1<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<f32>>> {
        let q = row(&self.net, obs.as_slice().map_err(value_error)?)?;
        Ok(PyArray1::from_slice(py, &q))
    }

    /// The greedy action (0..12, first on ties) of one observation.
    fn act(&self, obs: PyReadonlyArray1<'_, f32>) -> PyResult<u32> {
        let q = row(&self.net, obs.as_slice().map_err(value_error)?)?;
        Ok(soccerlab_core::learn::dqn::greedy(&q))
    }

    /// Greedy actions of a batch `(n, 61)` (e.g. the four attackers' observations).
    fn act_batch<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray2<'py, f32>,
    ) -> PyResult<Bound<'py, PyArray1<u32>>> {
        let [n, k] = obs.shape() else {
            return Err(value_error("observations must be a 2-d array"));
        };
        let (n, k) = (*n, *k);
        let flat: Vec<f32> = obs.as_array().iter().copied().collect();
        let mut acts = Vec::with_capacity(n);
        for r in 0..n {
            let q = row(&self.net, &flat[r * k..(r + 1) * k])
                .map_err(|e| value_error(format!("row {r}: {e}")))?;
            acts.push(soccerlab_core::learn::dqn::greedy(&q));
        }
        Ok(PyArray1::from_vec(py, acts))
    }

    fn __repr__(&self) -> String {
        format!(
            "QNet({}, 61-{:?}-12, {} steps)",
            self.file.algo, self.file.hidden, self.file.steps
        )
    }
}

/// The seed paper's evaluation of one agent (`soccerlab pitch eval`'s numbers, Python:
/// `soccerlab.pitch_eval`): the agent (`heuristic`, `random`, `replay`, `qnet:FILE` or a
/// run folder) played `repeats` times from every test start of the demonstration set
/// `demos`, against the demonstrations' test split. Returns plain data: the KL divergences
/// (lists `[all, on-ball, off-ball]`), goals per episode, the shooting distance, and the
/// demonstrations' own values; the counting rules are `soccerlab_std::pitch::eval`'s.
#[pyfunction]
#[pyo3(signature = (demos, agent, repeats = 4, seed = 1, smoothing = 0.5))]
pub fn pitch_eval<'py>(
    py: Python<'py>,
    demos: std::path::PathBuf,
    agent: &str,
    repeats: u32,
    seed: u64,
    smoothing: f64,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    use pyo3::types::PyDict;
    use soccerlab_std::pitch::eval;
    if !(smoothing.is_finite() && smoothing > 0.0) {
        return Err(value_error(format!(
            "smoothing must be a positive number of pseudo-counts, got {smoothing}"
        )));
    }
    fn err(e: impl std::fmt::Display) -> PyErr {
        value_error(format!("{e:#}"))
    }
    let set = soccerlab_std::pitch::demos::load(&demos).map_err(err)?;
    let a = eval::Agent::parse(agent).map_err(err)?;
    let real = eval::demo_counts(&set).map_err(err)?;
    let (c, _) = py
        .detach(|| eval::play(&a, &set, repeats, seed, 0))
        .map_err(err)?;
    let d = eval::divergences(&real, &c, smoothing);
    let out = PyDict::new(py);
    out.set_item("position_kl", d.positions.to_vec())?;
    out.set_item("action_kl", d.actions.to_vec())?;
    out.set_item("relative_distance_kl", d.relative)?;
    out.set_item("goals_per_episode", c.goal_rate())?;
    out.set_item("shot_share", c.shots as f64 / c.episodes.max(1) as f64)?;
    out.set_item("shooting_distance", c.shot_distance())?;
    out.set_item("episodes", c.episodes)?;
    out.set_item("demos_goals_per_episode", real.goal_rate())?;
    out.set_item("demos_shooting_distance", real.shot_distance())?;
    out.set_item("groups", eval::GROUPS.to_vec())?;
    Ok(out)
}
