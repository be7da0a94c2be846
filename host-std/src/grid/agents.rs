//! Agents named on the command line: `random`, `hc`, `dp`, `dp:FILE`, `q:FILE`.

use super::config::EncodingKind;
use super::run::QRun;
use anyhow::{Context, Result, bail};
use soccerlab_core::grid::{Config, Encoding};
use soccerlab_core::policy::grid::{Bot, Dp, GreedyQ};
use std::path::PathBuf;

/// An agent name, parsed.
#[derive(Clone, Debug, PartialEq)]
pub enum Spec {
    /// Uniformly random.
    Random,
    /// GSS's hand-coded agent.
    HandCoded,
    /// The DP agent, solved for the rules in use.
    Dp,
    /// A stored DP policy.
    DpFile(PathBuf),
    /// A trained Q-table (`qtable.slq` of a run folder), played greedily.
    Q(PathBuf),
}

/// Help text listing the agent names.
pub const NAMES: &str =
    "random, hc, dp, dp:FILE (from `grid solve`), q:FILE (a run's qtable.slq, played greedily)";

impl std::str::FromStr for Spec {
    type Err = String;
    fn from_str(s: &str) -> Result<Spec, String> {
        match s {
            "random" => Ok(Spec::Random),
            "hc" | "hand-coded" => Ok(Spec::HandCoded),
            "dp" => Ok(Spec::Dp),
            _ => {
                if let Some(p) = s.strip_prefix("dp:") {
                    Ok(Spec::DpFile(p.into()))
                } else if let Some(p) = s.strip_prefix("q:") {
                    Ok(Spec::Q(p.into()))
                } else {
                    Err(format!(
                        "unknown agent {:?}; known: {NAMES}",
                        crate::clip(s)
                    ))
                }
            }
        }
    }
}

/// An agent with the storage it borrows.
pub struct Loaded {
    spec: Spec,
    policy: Vec<u8>,
    values: Vec<f32>,
    actions: Vec<u32>,
    encoding: Encoding,
}

impl Loaded {
    /// Loads (or solves) the agent for the rules `cfg`.
    pub fn new(spec: &Spec, cfg: &Config) -> Result<Loaded> {
        let mut l = Loaded {
            spec: spec.clone(),
            policy: vec![],
            values: vec![],
            actions: vec![],
            encoding: Encoding::RELATIVE,
        };
        match spec {
            Spec::Random | Spec::HandCoded => {}
            Spec::Dp => l.policy = super::solve::solve(cfg)?.policy,
            Spec::DpFile(p) => {
                let f: super::solve::DpFile = crate::checkpoint::load(p, super::solve::KIND)?;
                f.check(cfg)
                    .map_err(|e| anyhow::anyhow!("{}: {e:#}", p.display()))?;
                l.policy = f.policy;
            }
            Spec::Q(p) => {
                let run = QRun::load(p)?;
                let rc = run
                    .config
                    .rules()
                    .with_context(|| format!("rules of {}", p.display()))?;
                if (rc.rows, rc.cols, rc.goal_width) != (cfg.rows, cfg.cols, cfg.goal_width) {
                    bail!("{} was trained on another field size", p.display());
                }
                l.encoding = match run.config.encoding {
                    EncodingKind::Relative => Encoding::Relative {
                        window: run.config.window,
                    },
                    EncodingKind::Absolute => Encoding::Absolute,
                };
                if run.values.len()
                    != l.encoding.states(cfg.rows, cfg.cols) as usize * run.actions.len()
                {
                    bail!(
                        "{} is corrupt: its table does not match its state encoding",
                        p.display()
                    );
                }
                l.values = run.values;
                l.actions = run.actions;
            }
        }
        if matches!(spec, Spec::Dp | Spec::DpFile(_) | Spec::Q(_)) && cfg.team_size != 1 {
            bail!("the {spec:?} agent plays 1 v 1 only");
        }
        Ok(l)
    }

    /// The core policy.
    pub fn agent(&self) -> Bot<'_> {
        match self.spec {
            Spec::Random => Bot::random(),
            Spec::HandCoded => Bot::HandCoded,
            Spec::Dp | Spec::DpFile(_) => Bot::Dp(Dp(&self.policy)),
            Spec::Q(_) => Bot::Greedy(GreedyQ {
                values: &self.values,
                encoding: self.encoding,
                actions: &self.actions,
            }),
        }
    }
}
