//! Policy files (`.slpol`, checkpoint kind `PENP`): one Pen Football network alone, what a
//! training run saves for matches, ratings, the browser page and Python.
//!
//! The payload: the network kind, its sizes, the parameters, and where it came from
//! (steps, run seed, preset, reward). Two kinds:
//!
//! - `mlp`: `hidden` holds the hidden widths (inputs 12, outputs 7: three 2-way heads and
//!   the value), the parameters in the layout of [`soccerlab_core::policy::mlp`];
//! - `feudal`: `hidden` holds `[H, G, horizon, mean]` — the hidden width of every
//!   sub-network, the goal dimension, the goal window and how it is averaged (0 over the
//!   slices held, 1 the reference implementation's zero-filled window) — the parameters
//!   in the layout of [`soccerlab_core::policy::feudal`] (12 observations).
//!
//! The payload's layout is the one MLP files have always had, so older files still load. A
//! file is checked after its framing: a known kind, sizes the core accepts, exactly the
//! parameters the shape needs, every one finite.

use super::agents::Agent;
use super::train::{RunConfig, RunState};
use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::policy::dist::Heads;
use soccerlab_core::policy::feudal::{self, Feudal, GoalMean};
use soccerlab_core::policy::mlp::Shape;
use soccerlab_core::policy::net::{Mode, Net};
use soccerlab_core::train::pen as tp;
use std::path::Path;

/// Kind tag of policy files.
pub const KIND: [u8; 4] = *b"PENP";

/// A checked policy file's network.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// An MLP of this shape.
    Mlp(Shape),
    /// A feudal network of this shape.
    Feudal(feudal::Shape),
}

/// A saved policy.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PolicyFile {
    /// The network kind: `mlp` or `feudal`.
    pub kind: String,
    /// Hidden layer widths (`mlp`), or `[H, G, horizon, mean]` (`feudal`; module docs).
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
        PolicyFile::of_params(&s.config, s.params.clone(), s.steps)
    }

    /// The policy file of a network of a run of `config` (the learner or a league
    /// snapshot) after `steps` training steps.
    pub fn of_params(config: &RunConfig, params: Vec<f32>, steps: u64) -> PolicyFile {
        let (kind, hidden) = match config.policy {
            super::train::PolicyKind::Mlp => ("mlp", config.hidden.clone()),
            super::train::PolicyKind::Feudal => {
                let f = &config.feudal;
                (
                    "feudal",
                    vec![f.hidden, f.goal, f.horizon, f.window_mean as u16],
                )
            }
        };
        PolicyFile {
            kind: kind.into(),
            hidden,
            params,
            steps,
            seed: config.seed,
            preset: config.preset.clone(),
            reward: config.reward.clone(),
        }
    }

    /// The network's shape (an `mlp` file's).
    pub fn shape(&self) -> Result<Shape> {
        Shape::new(tp::OBS as u16, &self.hidden, tp::OUTPUTS as u16)
            .map_err(|e| anyhow!("hidden layers {:?}: {e}", self.hidden))
    }

    /// A `feudal` file's shape.
    pub fn feudal_shape(&self) -> Result<feudal::Shape> {
        let &[h, g, horizon, mean] = &self.hidden[..] else {
            bail!(
                "a feudal network has 4 sizes [hidden, goal, horizon, mean], this one {:?}",
                self.hidden
            );
        };
        let mut s = feudal::Shape::new(tp::OBS as u16, g, h, horizon)
            .map_err(|e| anyhow!("feudal sizes {:?}: {e}", self.hidden))?;
        s.average = match mean {
            0 => GoalMean::Held,
            1 => GoalMean::Window,
            m => bail!("feudal goal mean {m} is neither 0 (held) nor 1 (window)"),
        };
        Ok(s)
    }

    /// Checks everything a policy needs (module docs); `name` is used in errors.
    pub fn validate(&self, name: &str) -> Result<Kind> {
        let (kind, count, net) = match self.kind.as_str() {
            "mlp" => {
                let s = self.shape().with_context(|| format!("{name} is corrupt"))?;
                (
                    Kind::Mlp(s),
                    s.param_count(),
                    format!("12-{:?}-7", self.hidden),
                )
            }
            "feudal" => {
                let s = self
                    .feudal_shape()
                    .with_context(|| format!("{name} is corrupt"))?;
                (
                    Kind::Feudal(s),
                    s.param_count(),
                    format!("feudal {:?}", self.hidden),
                )
            }
            k => bail!(
                "{name} holds a {:?} network; this build plays mlp and feudal policies",
                crate::clip(k)
            ),
        };
        if self.params.len() != count {
            bail!(
                "{name} is corrupt: {} parameters, its network {net} needs {count}",
                self.params.len()
            );
        }
        if self.params.iter().any(|v| !v.is_finite()) {
            bail!("{name} is corrupt: a parameter is NaN or infinite");
        }
        Ok(kind)
    }

    /// Checks an `mlp` file (module docs); `name` is used in errors.
    pub fn validate_mlp(&self, name: &str) -> Result<Shape> {
        if self.kind != "mlp" {
            bail!(
                "{name} holds a {:?} network; an mlp policy is needed here",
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

    /// The policy as an [`Agent`] acting with `mode` (either kind).
    pub fn agent(&self, name: &str, mode: Mode) -> Result<Agent> {
        Ok(match self.validate(name)? {
            Kind::Mlp(shape) => Agent::Net(Box::new(
                Net::new(shape, Heads::PEN, self.params.clone(), mode)
                    .map_err(|e| anyhow!("{name}: {e}"))?,
            )),
            Kind::Feudal(shape) => Agent::Feudal(Box::new(
                Feudal::new(shape, self.params.clone(), mode)
                    .map_err(|e| anyhow!("{name}: {e}"))?,
            )),
        })
    }

    /// An `mlp` policy as a core [`Net`] acting with `mode`.
    pub fn net(&self, name: &str, mode: Mode) -> Result<Net<Vec<f32>>> {
        let shape = self.validate_mlp(name)?;
        Net::new(shape, Heads::PEN, self.params.clone(), mode).map_err(|e| anyhow!("{name}: {e}"))
    }

    /// Writes the file atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        crate::checkpoint::save(path, KIND, self)
    }

    /// Reads and checks a policy file's bytes (`name` names them in errors).
    pub fn decode(bytes: &[u8], name: &str) -> Result<PolicyFile> {
        let p: PolicyFile = crate::checkpoint::decode(bytes, KIND, name)?;
        p.validate(name)?;
        Ok(p)
    }

    /// Reads and checks a policy file.
    pub fn load(path: &Path) -> Result<PolicyFile> {
        let p: PolicyFile = crate::checkpoint::load(path, KIND)?;
        p.validate(&path.display().to_string())?;
        Ok(p)
    }
}
