//! Pitch Q-network files (`.slq`, checkpoint kind `PQNT`): a trained DDQN / DDQN_IRL /
//! DQAAS network alone, what evaluation and Python load as a policy (`qnet:FILE`).
//!
//! The payload names its layout (observation length, actions, hidden widths) and the
//! environment's observation version; [`QNetFile::load`] refuses another layout, a
//! parameter vector that does not fit the shape and non-finite parameters, each with a
//! message naming the file.

use crate::checkpoint;
use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::pitch::env::{ACTIONS, OBS_LEN};
use soccerlab_core::policy::mlp::Shape;
use soccerlab_core::policy::pitch::QNet;
use std::path::Path;

/// Checkpoint kind of a pitch Q-network.
pub const KIND: [u8; 4] = *b"PQNT";

/// The observation layout the networks are trained on (61 values, `pitch::env` docs);
/// bumped if the observation changes.
pub const OBS_VERSION: u32 = 1;

/// A Q-network and where it came from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QNetFile {
    /// `ddqn`, `ddqn-irl` or `dqaas`.
    pub algo: String,
    /// Environment steps trained.
    pub steps: u64,
    /// The run seed.
    pub seed: u64,
    /// [`OBS_VERSION`] of the observation.
    pub obs_version: u32,
    /// Inputs (61).
    pub inputs: u16,
    /// Hidden widths.
    pub hidden: Vec<u16>,
    /// Outputs (12).
    pub outputs: u16,
    /// The parameters in `mlp` order.
    pub params: Vec<f32>,
    /// The reward weights trained with, per attacker (all zero for DDQN and DQAAS).
    pub weights: Vec<Vec<f32>>,
}

impl QNetFile {
    /// The network's shape (checked).
    pub fn shape(&self) -> Result<Shape> {
        let s = Shape::new(self.inputs, &self.hidden, self.outputs)
            .map_err(|e| anyhow::anyhow!("bad network shape: {e}"))?;
        Ok(s)
    }

    /// Checks the layout against this build's environment and the parameters against the
    /// shape.
    pub fn validate(&self) -> Result<QNet<Vec<f32>>> {
        if self.obs_version != OBS_VERSION {
            bail!(
                "observation version {} (this build reads {OBS_VERSION})",
                self.obs_version
            );
        }
        if self.inputs as usize != OBS_LEN || self.outputs as u32 != ACTIONS {
            bail!(
                "a {} -> {} network; the pitch needs {OBS_LEN} inputs and {ACTIONS} outputs",
                self.inputs,
                self.outputs
            );
        }
        let shape = self.shape()?;
        QNet::new(shape, self.params.clone()).map_err(|e| anyhow::anyhow!("{e}"))
    }

    /// Writes the file atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        checkpoint::save(path, KIND, self)
    }

    /// Reads and validates a file.
    pub fn load(path: &Path) -> Result<QNetFile> {
        let f: QNetFile = checkpoint::load(path, KIND)?;
        f.validate()
            .with_context(|| format!("{} is not a usable pitch Q-network", path.display()))?;
        Ok(f)
    }
}

/// The greedy policy of `qnet:FILE` (or a bare `FILE`).
pub fn load_policy(spec: &str) -> Result<QNet<Vec<f32>>> {
    let path = spec.strip_prefix("qnet:").unwrap_or(spec);
    let f = QNetFile::load(Path::new(path))?;
    f.validate()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(hidden: Vec<u16>) -> QNetFile {
        let shape = Shape::new(61, &hidden, 12).unwrap();
        QNetFile {
            algo: "ddqn".into(),
            steps: 0,
            seed: 1,
            obs_version: OBS_VERSION,
            inputs: 61,
            hidden,
            outputs: 12,
            params: vec![0.01; shape.param_count()],
            weights: vec![vec![0.0; 26]; 4],
        }
    }

    #[test]
    fn round_trip_and_refusals() {
        let dir = std::env::temp_dir().join(format!("soccerlab-qnet-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.slq");
        let f = file(vec![8]);
        f.save(&p).unwrap();
        assert_eq!(QNetFile::load(&p).unwrap(), f);
        let pol = load_policy(&format!("qnet:{}", p.display())).unwrap();
        assert_eq!(pol.shape().param_count(), f.params.len());
        // A parameter vector of another shape.
        let mut bad = file(vec![8]);
        bad.hidden = vec![9];
        bad.save(&p).unwrap();
        let e = format!("{:#}", QNetFile::load(&p).unwrap_err());
        assert!(e.contains("parameters"), "{e}");
        // Another observation layout.
        let mut bad = file(vec![8]);
        bad.inputs = 60;
        bad.save(&p).unwrap();
        let e = format!("{:#}", QNetFile::load(&p).unwrap_err());
        assert!(e.contains("61 inputs"), "{e}");
        // NaN.
        let mut bad = file(vec![8]);
        bad.params[3] = f32::NAN;
        bad.save(&p).unwrap();
        assert!(QNetFile::load(&p).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
