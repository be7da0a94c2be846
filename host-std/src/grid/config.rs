//! The JSON run configuration of `soccerlab grid train`, resolved against the core's presets.

use anyhow::{Context, Result, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::grid::{Config, Encoding, MoveSet, Ownership, Preset, Rewards};
use soccerlab_core::learn::q;
use soccerlab_core::learn::schedule::Epsilon;
use soccerlab_core::train::grid_q::Learner;

/// Who the learner trains against.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum OpponentKind {
    /// Itself (one shared table).
    #[serde(rename = "self")]
    SelfPlay,
    /// The hand-coded agent.
    Hc,
    /// The DP agent, solved for these rules at the start of the run.
    Dp,
    /// Uniformly random.
    Random,
}

impl OpponentKind {
    /// The name used on the command line and in files.
    pub fn name(self) -> &'static str {
        match self {
            OpponentKind::SelfPlay => "self",
            OpponentKind::Hc => "hc",
            OpponentKind::Dp => "dp",
            OpponentKind::Random => "random",
        }
    }
}

/// State encoding names.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EncodingKind {
    /// Relative to the agent (the paper's choice).
    Relative,
    /// Absolute cells.
    Absolute,
}

/// Changes to a preset's rules, shared by run configurations and the command line.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Overrides {
    /// Field rows.
    pub rows: Option<u8>,
    /// Field columns.
    pub cols: Option<u8>,
    /// Goal width.
    pub goal_width: Option<u8>,
    /// Step cap.
    pub step_cap: Option<u32>,
    /// Tackle probability (paper preset only).
    pub tackle_p: Option<f32>,
    /// Players per team.
    pub team_size: Option<u8>,
    /// Allow diagonal moves.
    pub kings: bool,
}

impl Overrides {
    /// The preset's rules with these changes, validated.
    pub fn apply(&self, preset: &str) -> Result<Config> {
        let p = Preset::from_name(preset)
            .map_err(|e| anyhow::anyhow!("preset {:?}: {e}", crate::clip(preset)))?;
        let mut cfg = Config::preset(p);
        cfg.rows = self.rows.unwrap_or(cfg.rows);
        cfg.cols = self.cols.unwrap_or(cfg.cols);
        cfg.goal_width = self.goal_width.unwrap_or(cfg.goal_width);
        cfg.step_cap = self.step_cap.unwrap_or(cfg.step_cap);
        cfg.team_size = self.team_size.unwrap_or(cfg.team_size);
        if self.kings {
            cfg.moves = MoveSet::Kings;
        }
        if let Some(p) = self.tackle_p {
            match cfg.ownership {
                Ownership::Tackle { .. } => cfg.ownership = Ownership::Tackle { p_steal: p },
                Ownership::Lottery { .. } => bail!(
                    "tackle_p applies to the paper preset; the gss preset uses the simulator's 4 : 1 lottery"
                ),
            }
        }
        cfg.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(cfg)
    }
}

/// Everything that defines a training run. Every field has a default (the paper's run
/// against the hand-coded agent); a JSON file or flags override some.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// Rule preset: `paper` or `gss`.
    pub preset: String,
    /// Field rows (preset default when absent).
    pub rows: Option<u8>,
    /// Field columns.
    pub cols: Option<u8>,
    /// Goal width.
    pub goal_width: Option<u8>,
    /// Steps after which a game is a draw.
    pub step_cap: Option<u32>,
    /// Tackle probability (paper preset only).
    pub tackle_p: Option<f32>,
    /// Reward strategy of the paper's Table 1: 1, 2 or 3.
    pub reward_strategy: u8,
    /// Opponent.
    pub opponent: OpponentKind,
    /// State encoding.
    pub encoding: EncodingKind,
    /// Clip window of the relative encoding.
    pub window: u8,
    /// Q-learning step size.
    pub alpha: f32,
    /// Discount.
    pub gamma: f32,
    /// Steps between linear epsilon decrements (the paper's N1).
    pub eps_linear_every: u32,
    /// Steps between multiplicative decays (N2).
    pub eps_decay_every: u32,
    /// Games to play.
    pub games: u64,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// Games between checkpoints.
    pub checkpoint_every: u64,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            preset: "paper".into(),
            rows: None,
            cols: None,
            goal_width: None,
            step_cap: None,
            tackle_p: None,
            reward_strategy: 3,
            opponent: OpponentKind::Hc,
            encoding: EncodingKind::Relative,
            window: 2,
            alpha: q::Params::PAPER.alpha,
            gamma: q::Params::PAPER.gamma,
            eps_linear_every: Epsilon::PAPER.linear_every,
            eps_decay_every: Epsilon::PAPER.decay_every,
            games: 100_000,
            seed: 1,
            checkpoint_every: 10_000,
        }
    }
}

impl RunConfig {
    /// Reads a JSON file; unknown keys and wrong types are errors naming the file.
    pub fn from_file(path: &std::path::Path) -> Result<RunConfig> {
        crate::limits::json_object(path, "grid run configuration")
    }

    /// The core rules this configuration means.
    pub fn rules(&self) -> Result<Config> {
        let overrides = Overrides {
            rows: self.rows,
            cols: self.cols,
            goal_width: self.goal_width,
            step_cap: self.step_cap,
            tackle_p: self.tackle_p,
            ..Overrides::default()
        };
        let mut cfg = overrides.apply(&self.preset)?;
        cfg.rewards = Rewards::strategy(self.reward_strategy).with_context(|| {
            format!(
                "reward strategy {} does not exist (the paper has 1, 2 and 3)",
                self.reward_strategy
            )
        })?;
        cfg.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(cfg)
    }

    /// The learner this configuration means (checked against the rules by
    /// [`RunConfig::validate`], with the core's [`Learner::validate`]).
    pub fn learner(&self) -> Learner {
        let mut l = Learner::PAPER;
        l.encoding = match self.encoding {
            EncodingKind::Relative => Encoding::Relative {
                window: self.window,
            },
            EncodingKind::Absolute => Encoding::Absolute,
        };
        l.params = q::Params {
            alpha: self.alpha,
            gamma: self.gamma,
        };
        l.epsilon = Epsilon {
            linear_every: self.eps_linear_every,
            decay_every: self.eps_decay_every,
            ..Epsilon::PAPER
        };
        l
    }

    /// Checks everything, before any file is touched: the rules, the learner against them
    /// (the core's checks, the same the trainer makes), the run's length.
    pub fn validate(&self) -> Result<(Config, Learner)> {
        let cfg = self.rules()?;
        let learner = self.learner();
        learner.validate(&cfg).map_err(|e| anyhow::anyhow!("{e}"))?;
        let (states, actions) = learner.table_shape(&cfg);
        crate::limits::q_values(states as u64, actions as u64)?;
        if self.opponent == OpponentKind::Dp {
            crate::limits::dp_states(
                soccerlab_core::grid::dp::states(&cfg) as u64,
                cfg.rows,
                cfg.cols,
            )?;
        }
        if self.games == 0 {
            bail!("--games must be at least 1");
        }
        if self.checkpoint_every == 0 {
            bail!("checkpoint_every must be at least 1 game");
        }
        Ok((cfg, learner))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_run_against_the_hand_coded_agent() {
        let c = RunConfig::default();
        let (cfg, l) = c.validate().unwrap();
        assert_eq!((cfg.rows, cfg.cols), (6, 8));
        assert_eq!(
            l.params,
            q::Params {
                alpha: 0.05,
                gamma: 0.3
            }
        );
        assert_eq!(c.opponent, OpponentKind::Hc);
    }

    #[test]
    fn unknown_keys_and_bad_values_are_named() {
        let e = serde_json::from_str::<RunConfig>(r#"{"gamm": 0.3}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("gamm"), "{e}");
        let e = serde_json::from_str::<RunConfig>(r#"{"opponent": "alien"}"#)
            .unwrap_err()
            .to_string();
        assert!(e.contains("alien"), "{e}");
        let c = RunConfig {
            preset: "littman".into(),
            ..RunConfig::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("unknown grid preset")
        );
        let c = RunConfig {
            goal_width: Some(9),
            ..RunConfig::default()
        };
        assert!(
            c.validate()
                .unwrap_err()
                .to_string()
                .contains("impossible goal")
        );
        let c = RunConfig {
            reward_strategy: 4,
            ..RunConfig::default()
        };
        assert!(c.validate().unwrap_err().to_string().contains("strategy 4"));
    }
}
