//! Policy files (`.slpol`, checkpoint kind `PENP`): one Pen Football network alone, what a
//! training run saves for matches, ratings, the browser page and Python.
//!
//! The payload: the network kind (`mlp`), its hidden widths (inputs 12, outputs 7: three
//! 2-way heads and the value), the parameters in the layout of
//! [`soccerlab_core::policy::mlp`], and where it came from (steps, run seed, preset,
//! reward). A file is checked after its framing: a known kind, widths the core accepts,
//! exactly the parameters the shape needs, every one finite.

use super::train::RunState;
use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::policy::dist::Heads;
use soccerlab_core::policy::mlp::Shape;
use soccerlab_core::policy::net::{Mode, Net};
use soccerlab_core::train::pen as tp;
use std::path::Path;

/// Kind tag of policy files.
pub const KIND: [u8; 4] = *b"PENP";

/// A saved policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// The network kind: `mlp`.
    pub kind: String,
    /// Hidden layer widths.
    pub hidden: Vec<u16>,
    /// The parameters.
    pub params: Vec<f32>,
    /// Training steps when it was saved.
    pub steps: u64,
    /// The run's seed.
    pub seed: u64,
    /// The run's preset.
    pub preset: String,
    /// The run's reward.
    pub reward: String,
}

impl PolicyFile {
    /// The learner of a run as it stands.
    pub fn of_run(s: &RunState) -> PolicyFile {
        PolicyFile {
            kind: "mlp".into(),
            hidden: s.config.hidden.clone(),
            params: s.params.clone(),
            steps: s.steps,
            seed: s.config.seed,
            preset: s.config.preset.clone(),
            reward: s.config.reward.clone(),
        }
    }

    /// The network's shape.
    pub fn shape(&self) -> Result<Shape> {
        Shape::new(tp::OBS as u16, &self.hidden, tp::OUTPUTS as u16)
            .map_err(|e| anyhow!("hidden layers {:?}: {e}", self.hidden))
    }

    /// Checks everything a policy needs (module docs); `name` is used in errors.
    pub fn validate(&self, name: &str) -> Result<Shape> {
        if self.kind != "mlp" {
            bail!(
                "{name} holds a {:?} network; this build plays mlp policies",
                crate::clip(&self.kind)
            );
        }
        let shape = self.shape().with_context(|| format!("{name} is corrupt"))?;
        if self.params.len() != shape.param_count() {
            bail!(
                "{name} is corrupt: {} parameters, its network 12-{:?}-7 needs {}",
                self.params.len(),
                self.hidden,
                shape.param_count()
            );
        }
        if self.params.iter().any(|v| !v.is_finite()) {
            bail!("{name} is corrupt: a parameter is NaN or infinite");
        }
        Ok(shape)
    }

    /// The policy as a core [`Net`] acting with `mode`.
    pub fn net(&self, name: &str, mode: Mode) -> Result<Net<Vec<f32>>> {
        let shape = self.validate(name)?;
        Net::new(shape, Heads::PEN, self.params.clone(), mode).map_err(|e| anyhow!("{name}: {e}"))
    }

    /// Writes the file atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::checkpoint::save(path, KIND, self)
    }

    /// Reads and checks a policy file.
    pub fn load(path: &Path) -> Result<PolicyFile> {
        let p: PolicyFile = crate::checkpoint::load(path, KIND)?;
        p.validate(&path.display().to_string())?;
        Ok(p)
    }
}
