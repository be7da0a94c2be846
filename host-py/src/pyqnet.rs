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
