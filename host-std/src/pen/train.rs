//! Pen Football training runs on the host (`reference/pen-football.md` §13–§15): PPO with
//! a shared MLP and value head, against a built-in bot or a league of the learner's own
//! snapshots, the learner on both sides, evaluated against the baseline bot from varied
//! starts, checkpointed so that a killed run resumes bit for bit.
//!
//! The core does the work ([`soccerlab_core::train::pen`] collects rollouts,
//! [`soccerlab_core::learn::ppo`] updates, [`soccerlab_core::rating::league`] draws
//! opponents); this module owns the memory, runs the **logical workers** on threads and
//! keeps the run's state in one [`RunState`]. The number of threads never changes a bit of
//! the result: each logical worker writes only its own part of the rollout, workers are
//! merged in worker order, and every random draw comes from a stream named by (seed,
//! worker/copy/seat, purpose) — never from a thread.
//!
//! One update: draw each worker's opponent (league) → every worker collects `horizon` steps
//! of each of its `copies` copies and computes GAE → one PPO update over the merged
//! `workers × copies × horizon` samples → a metrics row → every `snapshot_every` steps a
//! snapshot joins the pool → every `eval_every` updates an evaluation → every
//! `checkpoint_every` updates the caller is handed the state to save.

use super::league::{self, LeagueMut};
use crate::clip;
use crate::exec::Threads;
use anyhow::{Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::learn::adam::{self, Adam};
use soccerlab_core::learn::feudal as lf;
use soccerlab_core::learn::gae::{self, Truncation};
use soccerlab_core::learn::ppo;
use soccerlab_core::pen::{self, env::MatchResult, reward::Reward};
use soccerlab_core::play;
use soccerlab_core::policy::dist::Heads;
use soccerlab_core::policy::feudal;
use soccerlab_core::policy::mlp::{self, Shape};
use soccerlab_core::policy::net::{Mode, Net};
use soccerlab_core::policy::pen::Bot;
use soccerlab_core::rating::league::{Choice, Entry, Sampling};
use soccerlab_core::rng::{Purpose, Rng};
use soccerlab_core::train::pen::feudal as tpf;
use soccerlab_core::train::pen::{self as tp, Arena, Opponent, Sides, Tally};
use std::time::Instant;

/// Kind tag of Pen Football run checkpoints (`PENR` before `drills` joined the
/// configuration, `PNR2` before `policy` and `feudal` did: both refused by name, see
/// [`crate::checkpoint::RETIRED`]).
pub const KIND: [u8; 4] = *b"PNR3";

/// The most logical workers, copies per worker, steps per rollout, network width.
pub const MAX_WORKERS: u32 = 256;
/// See [`MAX_WORKERS`].
pub const MAX_COPIES: u32 = 1024;
/// The most samples in one update (workers × copies × horizon).
pub const MAX_SAMPLES: u64 = 1 << 20;
/// The most snapshots in a league pool.
pub const MAX_POOL: u32 = 1000;

/// The learning algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Algo {
    /// PPO-clip with GAE (the reference's later runs).
    Ppo,
    /// REINFORCE as the reference first ran it: one update per game, no baseline (Adam lr
    /// 1e-4 by default); the run's environment copies play one game each in turn.
    Reinforce,
}

/// The learner's network.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PolicyKind {
    /// The shared-trunk MLP with three 2-way heads and a value head (`hidden`).
    Mlp,
    /// The feudal manager/worker network of §13 (`feudal`), trained by PPO on both levels.
    Feudal,
}

/// The feudal network and its manager's loss weights (used with `policy: feudal`). The
/// defaults are the reference's `FeudalMarkovPolicy()` (§13).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeudalConfig {
    /// Hidden width of every sub-network (the reference: 128).
    pub hidden: u16,
    /// Goal dimension (the reference: 16).
    pub goal: u16,
    /// Goal window in ticks (the reference: 10).
    pub horizon: u16,
    /// Average the window as the reference implementation does (zero-filled, always
    /// divided by the window length) instead of over the slices held.
    pub window_mean: bool,
    /// Weight of the manager's value loss (the reference: 0.5).
    pub manager_vf_coef: f32,
    /// Weight of the manager's entropy bonus (the reference: 0.01).
    pub manager_ent_coef: f32,
}

impl Default for FeudalConfig {
    fn default() -> Self {
        FeudalConfig {
            hidden: 128,
            goal: 16,
            horizon: 10,
            window_mean: false,
            manager_vf_coef: 0.5,
            manager_ent_coef: 0.01,
        }
    }
}

impl Algo {
    /// Every algorithm with the name the command line and config files use.
    pub const ALL: [(Algo, &'static str); 2] = [(Algo::Ppo, "ppo"), (Algo::Reinforce, "reinforce")];

    /// Its name.
    pub fn name(self) -> &'static str {
        named(&Self::ALL, self)
    }

    /// The algorithm called `name`, or an error listing the known ones.
    pub fn from_name(name: &str) -> Result<Algo> {
        by_name(&Self::ALL, name, "algorithm")
    }
}

fn named<T: PartialEq + Copy>(all: &[(T, &'static str)], v: T) -> &'static str {
    all.iter().find(|(x, _)| *x == v).map_or("?", |(_, n)| n)
}

fn by_name<T: Copy>(all: &[(T, &'static str)], name: &str, what: &str) -> Result<T> {
    all.iter()
        .find(|(_, n)| *n == name)
        .map(|(v, _)| *v)
        .ok_or_else(|| {
            let known: Vec<&str> = all.iter().map(|(_, n)| *n).collect();
            anyhow!(
                "unknown {what} {:?} (known: {})",
                clip(name),
                known.join(", ")
            )
        })
}

impl FeudalConfig {
    /// The network's shape.
    pub fn shape(&self) -> Result<feudal::Shape> {
        let mut s = feudal::Shape::new(tp::OBS as u16, self.goal, self.hidden, self.horizon)
            .map_err(|e| {
                anyhow!(
                    "feudal network (hidden {}, goal {}, horizon {}): {e}",
                    self.hidden,
                    self.goal,
                    self.horizon
                )
            })?;
        if self.window_mean {
            s.average = feudal::GoalMean::Window;
        }
        Ok(s)
    }
}

/// How opponents are chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LeagueKind {
    /// Always the baseline bot (`opponent`).
    None,
    /// Recent-C uniform: the last `pool` snapshots, self-play 1/(pool + 1).
    Recent,
    /// Prioritized fictitious self-play over the pool, weight max(1e-3, (1 − x)^p).
    Pfsp,
}

impl LeagueKind {
    /// Every league kind with the name the command line and config files use.
    pub const ALL: [(LeagueKind, &'static str); 3] = [
        (LeagueKind::None, "none"),
        (LeagueKind::Recent, "recent"),
        (LeagueKind::Pfsp, "pfsp"),
    ];

    /// Its name.
    pub fn name(self) -> &'static str {
        named(&Self::ALL, self)
    }

    /// The league kind called `name`, or an error listing the known ones.
    pub fn from_name(name: &str) -> Result<LeagueKind> {
        by_name(&Self::ALL, name, "league")
    }
}

/// Everything that defines a training run. Every field has a default; a JSON file or flags
/// override some. The defaults are the reference's PPO (§14) on the score reward, except
/// for what makes it fair or faster, each said at the field.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RunConfig {
    /// The algorithm.
    pub algo: Algo,
    /// The learner's network: `mlp` (default) or `feudal` (PPO only).
    pub policy: PolicyKind,
    /// The feudal network's settings (with `policy: feudal` only).
    pub feudal: FeudalConfig,
    /// Physics preset: `default` (fair ties) or `classic`.
    pub preset: String,
    /// Reward: `score`, `misc`, `v1` or `paper` (100·S + 10·K + 0.1·M − 1·J).
    pub reward: String,
    /// Hidden layer widths (the reference: 128, 128).
    pub hidden: Vec<u16>,
    /// League: `none`, `recent` or `pfsp`.
    pub league: LeagueKind,
    /// League pool capacity C.
    pub pool: u32,
    /// PFSP exponent p (the original: 2).
    pub pfsp_p: f32,
    /// Results kept per opponent (the original: 20).
    pub window: u8,
    /// Environment steps between league snapshots.
    pub snapshot_every: u64,
    /// The baseline bot: the opponent without a league, the fallback with an empty pool,
    /// and the evaluation opponent (`atul`, `random`, `dummy`).
    pub opponent: String,
    /// Which side the learner plays: `both` (default: half the copies each), `red` (the
    /// original) or `blue`.
    pub sides: String,
    /// Environment steps of the learner to train for.
    pub steps: u64,
    /// Logical workers (the result depends on them, never on threads).
    pub workers: u32,
    /// Environment copies per worker.
    pub copies: u32,
    /// Steps per copy per rollout (workers × copies × horizon samples per update; the
    /// reference's rollout is 2,048).
    pub horizon: u32,
    /// PPO epochs per update.
    pub epochs: u32,
    /// PPO minibatch size.
    pub minibatch: u32,
    /// Logical chunks each minibatch's gradient is cut into (computed in parallel, summed
    /// in chunk order: the result depends on this number, never on the threads; 1 is the
    /// reference's arithmetic). The MLP's only: the feudal learner computes a minibatch's
    /// gradient in one piece.
    pub chunks: u32,
    /// Adam learning rate (default: the algorithm's reference, 3e-4 for PPO, 1e-4 for
    /// REINFORCE).
    pub lr: Option<f32>,
    /// Learning rate at the end of the run for a linear schedule (none: constant).
    pub lr_end: Option<f32>,
    /// Clip range ε.
    pub clip: f32,
    /// Value loss weight.
    pub vf_coef: f32,
    /// Entropy bonus weight (summed over heads).
    pub ent_coef: f32,
    /// Normalise advantages per minibatch.
    pub normalize_advantages: bool,
    /// Value clipping range.
    pub clip_value: Option<f32>,
    /// Global gradient-norm clip.
    pub max_grad_norm: Option<f32>,
    /// Target KL for early stopping of an update.
    pub target_kl: Option<f32>,
    /// Rewards are multiplied by this before the advantages and value targets are computed
    /// (1: the reference; the score reward's ±100 makes the value loss dwarf the policy's).
    /// A feudal worker's intrinsic reward is scaled with it (the reference's ratio of the two
    /// stands).
    pub reward_scale: f32,
    /// Discount γ.
    pub gamma: f32,
    /// GAE λ.
    pub lambda: f32,
    /// Truncated games: `bootstrap` (default, correct) or `cut` (the reference).
    pub truncation: String,
    /// Training games are cut at this tick (the original: 1,800).
    pub max_ticks: u32,
    /// Train on drills instead of matches: `none` (matches against the opponent), `curriculum`
    /// (the §11 mix: each episode's drill and parameter drawn), or one drill's name (block,
    /// block_nobounce, shoot_left, shoot_right, hit_left_wall, hit_right_wall, volley,
    /// prepare; at the middle of its parameter range). A drill has one agent, red: the
    /// learner plays red, there is no opponent and no league; evaluations are still matches
    /// against the baseline bot on both sides (does what the drills teach carry over?).
    pub drills: String,
    /// Kick-off jitter of training games in [0, 1] (0: the original's fixed kick-off; the
    /// evaluations' varied starts are learned from when it matches `eval_jitter`).
    pub train_jitter: f32,
    /// Seed of every random stream of the run.
    pub seed: u64,
    /// Updates between checkpoints.
    pub checkpoint_every: u64,
    /// Updates between evaluations against the baseline bot (0: only at the end).
    pub eval_every: u64,
    /// Evaluation games per mode (greedy and sampling), half on each side.
    pub eval_games: u32,
    /// Kick-off jitter of evaluation games (varied starts; 0: the fixed kick-off).
    pub eval_jitter: f32,
    /// Evaluation games are cut here (the original's rating games: 500 ticks).
    pub eval_cap: u32,
}

impl Default for RunConfig {
    fn default() -> Self {
        RunConfig {
            algo: Algo::Ppo,
            policy: PolicyKind::Mlp,
            feudal: FeudalConfig::default(),
            preset: "default".into(),
            reward: "score".into(),
            hidden: vec![128, 128],
            league: LeagueKind::None,
            pool: 20,
            pfsp_p: 2.0,
            window: 20,
            snapshot_every: 100_000,
            opponent: "atul".into(),
            sides: "both".into(),
            steps: 2_000_000,
            workers: 8,
            copies: 16,
            horizon: 16,
            epochs: 10,
            minibatch: 256,
            chunks: 2,
            lr: None,
            lr_end: None,
            clip: 0.2,
            vf_coef: 0.5,
            ent_coef: 0.01,
            normalize_advantages: false,
            clip_value: None,
            max_grad_norm: None,
            target_kl: None,
            reward_scale: 1.0,
            gamma: 0.99,
            lambda: 0.95,
            truncation: "bootstrap".into(),
            max_ticks: 1800,
            drills: "none".into(),
            train_jitter: 0.0,
            seed: 1,
            checkpoint_every: 50,
            eval_every: 25,
            eval_games: 32,
            eval_jitter: 1.0,
            eval_cap: 500,
        }
    }
}

impl RunConfig {
    /// The tuned recipe: the reference's PPO with the options that make it learn steadily
    /// here — per-minibatch advantage normalisation, gradient-norm clipping at 0.5, a
    /// learning rate decaying linearly to 0, rewards scaled by 0.01 (the score reward's ±100
    /// otherwise makes the value loss dwarf the policy's), and training from jittered
    /// kick-offs (so the varied starts of the evaluations are learned from), on the paper's
    /// shaped reward (100·S + 10·K + 0.1·M − 1·J): with the sparse score reward 2 of 5 seeds
    /// never learned to score within 1.2 M steps, with the shaped one all 5 passed 90 % on
    /// both sides (README, "Pen Football learning", `experiments/pen/run.sh tuned reward`).
    pub fn tuned() -> RunConfig {
        RunConfig {
            reward: "paper".into(),
            normalize_advantages: true,
            max_grad_norm: Some(0.5),
            lr_end: Some(0.0),
            reward_scale: 0.01,
            train_jitter: 1.0,
            ..RunConfig::default()
        }
    }
}

/// A run configuration resolved against the core: everything checked.
#[derive(Clone, Debug)]
pub struct Resolved {
    /// The training environment: two-player, or a drill or the curriculum.
    pub env: pen::env::Config,
    /// The two-player environment of the evaluations (the training one without drills).
    pub matches: pen::env::Config,
    /// The MLP (with `policy: mlp`; unused otherwise).
    pub shape: Shape,
    /// The feudal network and its learner's settings (with `policy: feudal`).
    pub feudal: Option<(feudal::Shape, lf::Config)>,
    /// PPO's settings.
    pub ppo: ppo::Config,
    /// GAE's settings.
    pub gae: gae::Config,
    /// The learner's sides.
    pub sides: Sides,
    /// The baseline bot.
    pub bot: Bot,
    /// League sampling, when there is a league.
    pub sampling: Option<Sampling>,
}

impl RunConfig {
    /// Reads a JSON file; unknown keys and wrong types are errors naming the file.
    pub fn from_file(path: &std::path::Path) -> Result<RunConfig> {
        crate::limits::json_object(path, "pen run configuration")
    }

    /// The learning rate: the configured one, else the algorithm's reference.
    pub fn lr(&self) -> f32 {
        self.lr.unwrap_or(match self.algo {
            Algo::Ppo => 3e-4,
            Algo::Reinforce => 1e-4,
        })
    }

    /// Samples per update.
    pub fn samples(&self) -> u64 {
        self.workers as u64 * self.copies as u64 * self.horizon as u64
    }

    /// Checks everything, before any file is touched or memory allocated.
    pub fn resolve(&self) -> Result<Resolved> {
        let preset = super::parse_preset(&self.preset)?;
        let reward = Reward::from_name(&self.reward).ok_or_else(|| {
            anyhow!(
                "unknown reward {:?} (known: {})",
                clip(&self.reward),
                Reward::NAMES.join(", ")
            )
        })?;
        let mut matches = pen::env::Config::two_player(preset);
        matches.reward = reward;
        matches.max_ticks = self.max_ticks;
        matches.start_jitter = self.train_jitter;
        matches.validate().map_err(|e| anyhow!("{e}"))?;
        let env = match self.drills.as_str() {
            "none" => matches,
            name => {
                if self.league != LeagueKind::None {
                    bail!("drills have no opponent: a league does not apply (league \"none\")");
                }
                if self.sides == "blue" {
                    bail!("drills are played by red: sides \"blue\" does not apply");
                }
                super::drills::config(preset, name, None)
                    .map_err(|e| anyhow!("drills: {e:#} (or none, curriculum)"))?
            }
        };
        let shape = Shape::new(tp::OBS as u16, &self.hidden, tp::OUTPUTS as u16)
            .map_err(|e| anyhow!("hidden layers {:?}: {e}", self.hidden))?;
        let feudal_shape = match self.policy {
            PolicyKind::Mlp => {
                if self.feudal != FeudalConfig::default() {
                    bail!(
                        "feudal settings are given for an mlp policy; set policy to feudal or drop them"
                    );
                }
                None
            }
            PolicyKind::Feudal => {
                if self.algo != Algo::Ppo {
                    bail!(
                        "the feudal policy trains by PPO only (as the reference does); drop --algo reinforce"
                    );
                }
                if !(self.feudal.manager_vf_coef.is_finite()
                    && self.feudal.manager_ent_coef.is_finite())
                {
                    bail!("the manager's loss weights must be finite numbers");
                }
                Some(self.feudal.shape()?)
            }
        };
        let sides = match self.sides.as_str() {
            "both" => Sides::Both,
            "red" => Sides::Red,
            "blue" => Sides::Blue,
            s => bail!("unknown sides {:?} (known: both, red, blue)", clip(s)),
        };
        let bot = Bot::from_name(&self.opponent).ok_or_else(|| {
            anyhow!(
                "unknown baseline bot {:?} (known: {})",
                clip(&self.opponent),
                Bot::NAMES.join(", ")
            )
        })?;
        let truncation = match self.truncation.as_str() {
            "bootstrap" => Truncation::Bootstrap,
            "cut" => Truncation::Cut,
            t => bail!("unknown truncation {:?} (known: bootstrap, cut)", clip(t)),
        };
        if self.workers == 0 || self.workers > MAX_WORKERS {
            bail!("workers must be in 1..={MAX_WORKERS}, got {}", self.workers);
        }
        if self.copies == 0 || self.copies > MAX_COPIES {
            bail!("copies must be in 1..={MAX_COPIES}, got {}", self.copies);
        }
        if self.horizon == 0 {
            bail!("horizon must be at least 1");
        }
        if self.samples() > MAX_SAMPLES {
            bail!(
                "workers x copies x horizon = {} samples per update, above the limit of {MAX_SAMPLES}",
                self.samples()
            );
        }
        if self.steps == 0 {
            bail!("steps must be at least 1");
        }
        if self.minibatch == 0 || self.minibatch as u64 > self.samples() {
            bail!(
                "minibatch must be in 1..={} (the samples per update), got {}",
                self.samples(),
                self.minibatch
            );
        }
        if self.checkpoint_every == 0 {
            bail!("checkpoint_every must be at least 1 update");
        }
        if !(self.gamma > 0.0 && self.gamma <= 1.0 && (0.0..=1.0).contains(&self.lambda)) {
            bail!("gamma must be in (0, 1] and lambda in [0, 1]");
        }
        if !(self.reward_scale.is_finite() && self.reward_scale > 0.0) {
            bail!("reward_scale must be a positive number");
        }
        if !(0.0..=1.0).contains(&self.eval_jitter) {
            bail!("eval_jitter must be in [0, 1]");
        }
        if self.eval_cap == 0 {
            bail!("eval_cap must be at least 1 tick");
        }
        let sampling = match self.league {
            LeagueKind::None => None,
            LeagueKind::Recent => Some(Sampling::Recent),
            LeagueKind::Pfsp => {
                if !(self.pfsp_p.is_finite() && self.pfsp_p >= 0.0) {
                    bail!("pfsp_p must be a finite number >= 0");
                }
                Some(Sampling::Prioritized { p: self.pfsp_p })
            }
        };
        if sampling.is_some() && (self.pool == 0 || self.pool > MAX_POOL) {
            bail!(
                "pool must be in 1..={MAX_POOL} with a league, got {}",
                self.pool
            );
        }
        if sampling.is_some() && self.snapshot_every == 0 {
            bail!("snapshot_every must be at least 1 step with a league");
        }
        let ppo = ppo::Config {
            clip: self.clip,
            vf_coef: self.vf_coef,
            ent_coef: self.ent_coef,
            epochs: self.epochs,
            minibatch: self.minibatch,
            lr: self.lr(),
            lr_end: self.lr_end,
            normalize_advantages: self.normalize_advantages,
            clip_value: self.clip_value,
            max_grad_norm: self.max_grad_norm,
            target_kl: self.target_kl,
            chunks: self.chunks,
        };
        Ok(Resolved {
            env,
            matches,
            shape,
            feudal: feudal_shape.map(|s| {
                (
                    s,
                    lf::Config {
                        ppo,
                        manager_vf_coef: self.feudal.manager_vf_coef,
                        manager_ent_coef: self.feudal.manager_ent_coef,
                    },
                )
            }),
            ppo,
            gae: gae::Config {
                gamma: self.gamma,
                lambda: self.lambda,
                truncation,
            },
            sides,
            bot,
            sampling,
        })
    }
}

impl Resolved {
    /// The learner's parameter count.
    pub fn param_count(&self) -> usize {
        match &self.feudal {
            Some((fs, _)) => fs.param_count(),
            None => self.shape.param_count(),
        }
    }

    /// The learner's network, for messages: `12-128-128-7` or `feudal 12/16/128/10`.
    pub fn network_name(&self) -> String {
        match &self.feudal {
            Some((fs, _)) => format!(
                "feudal (obs {}, goal {}, hidden {}, horizon {})",
                fs.obs, fs.goal, fs.hidden, fs.horizon
            ),
            None => {
                let w: Vec<String> = (0..=self.shape.layers())
                    .map(|k| self.shape.width(k).to_string())
                    .collect();
                w.join("-")
            }
        }
    }

    /// The learner as a policy acting with `mode` over `params` (checked against its
    /// network).
    pub fn agent(&self, params: &[f32], mode: Mode) -> Result<super::agents::Agent> {
        use super::agents::Agent;
        Ok(match &self.feudal {
            Some((fs, _)) => Agent::Feudal(Box::new(
                feudal::Feudal::new(*fs, params.to_vec(), mode).map_err(|e| anyhow!("{e}"))?,
            )),
            None => Agent::Net(Box::new(
                Net::new(self.shape, Heads::PEN, params.to_vec(), mode)
                    .map_err(|e| anyhow!("{e}"))?,
            )),
        })
    }
}

/// One update's metrics (deterministic: no wall-clock figure).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Updates done.
    pub update: u64,
    /// Environment steps of the learner so far.
    pub steps: u64,
    /// Samples this update learned from.
    pub samples: u64,
    /// Games finished in this update's rollout.
    pub games: u32,
    /// Won as red and as blue.
    pub wins: [u32; 2],
    /// Drawn as red and as blue.
    pub draws: [u32; 2],
    /// Lost as red and as blue.
    pub losses: [u32; 2],
    /// Mean length of the finished games, ticks.
    pub mean_ticks: f32,
    /// Mean return of the finished games.
    pub mean_return: f32,
    /// Workers that played a league snapshot / themselves / the bot.
    pub opponents: [u32; 3],
    /// PPO's statistics.
    pub policy_loss: f32,
    /// See [`Row::policy_loss`].
    pub value_loss: f32,
    /// Entropy summed over heads.
    pub entropy: f32,
    /// Approximate KL.
    pub approx_kl: f32,
    /// Clip fraction.
    pub clip_fraction: f32,
    /// Gradient norm.
    pub grad_norm: f32,
    /// Learning rate.
    pub lr: f32,
    /// The feudal manager's policy loss (0 for an MLP; the fields above are then the
    /// worker's, `approx_kl` the sum of both levels').
    pub manager_policy_loss: f32,
    /// The feudal manager's value loss.
    pub manager_value_loss: f32,
    /// The feudal manager's entropy (summed over the goal dimensions).
    pub manager_entropy: f32,
    /// The feudal worker's mean intrinsic reward (unscaled).
    pub intrinsic: f32,
}

impl Row {
    /// The learner's columns of a PPO update's row (the rest is the update's, filled by
    /// [`finish_update`]).
    pub(crate) fn of_ppo(s: &ppo::Stats) -> Row {
        Row {
            policy_loss: s.policy_loss,
            value_loss: s.value_loss,
            entropy: s.entropy,
            approx_kl: s.approx_kl,
            clip_fraction: s.clip_fraction,
            grad_norm: s.grad_norm,
            lr: s.lr,
            ..Row::default()
        }
    }

    /// The learner's columns of a feudal update's row: the worker level's losses, both
    /// levels' KL summed, the manager's losses and the mean intrinsic reward.
    pub(crate) fn of_feudal(s: &tpf::Stats) -> Row {
        let l = &s.learner;
        Row {
            policy_loss: l.worker.policy,
            value_loss: l.worker.value,
            entropy: l.worker.entropy,
            approx_kl: l.worker.approx_kl + l.manager.approx_kl,
            clip_fraction: l.worker.clip_fraction,
            grad_norm: l.grad_norm,
            lr: l.lr,
            manager_policy_loss: l.manager.policy,
            manager_value_loss: l.manager.value,
            manager_entropy: l.manager.entropy,
            intrinsic: s.intrinsic,
            ..Row::default()
        }
    }
}

/// The PPO learner's workspace of a run: the MLP's or the feudal network's.
pub(crate) fn learner_workspace(cfg: &RunConfig, r: &Resolved) -> Vec<f32> {
    match &r.feudal {
        None => vec![
            0.0f32;
            ppo::workspace_len(&r.shape, cfg.minibatch as usize, r.ppo.chunks as usize)
        ],
        Some((fs, _)) => vec![0.0f32; lf::workspace_len(fs, cfg.minibatch as usize)],
    }
}

/// An evaluation against the baseline bot.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Eval {
    /// Updates done when it ran.
    pub update: u64,
    /// Steps done.
    pub steps: u64,
    /// Greedy: games won as red, as blue; games per side.
    pub greedy: [u32; 2],
    /// Sampling: won as red, as blue.
    pub sampled: [u32; 2],
    /// Games per side and mode.
    pub per_side: u32,
}

impl Eval {
    /// Greedy win rate on each side.
    pub fn greedy_rate(&self) -> [f32; 2] {
        let n = self.per_side.max(1) as f32;
        [self.greedy[0] as f32 / n, self.greedy[1] as f32 / n]
    }

    /// Sampling win rate on each side.
    pub fn sampled_rate(&self) -> [f32; 2] {
        let n = self.per_side.max(1) as f32;
        [self.sampled[0] as f32 / n, self.sampled[1] as f32 / n]
    }
}

/// The league's pool: the core's entries and the snapshots' parameters by slot.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Pool {
    /// The entries (capacity many).
    pub entries: Vec<Entry>,
    /// Entries held.
    pub len: usize,
    /// The next slot.
    pub head: usize,
    /// The parameters of each held slot.
    pub snapshots: Vec<Vec<f32>>,
}

/// A run's whole state between updates: what a checkpoint holds.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RunState {
    /// The configuration.
    pub config: RunConfig,
    /// The learner's parameters.
    pub params: Vec<f32>,
    /// Adam's first moments.
    pub adam_m: Vec<f32>,
    /// Adam's second moments.
    pub adam_v: Vec<f32>,
    /// Adam's step count and bias corrections.
    pub adam: adam::State,
    /// PPO's shuffle stream.
    pub shuffle: Rng,
    /// The league's stream.
    pub league_rng: Rng,
    /// Every worker's copies, worker after worker.
    pub copies: Vec<Arena>,
    /// The league pool.
    pub pool: Pool,
    /// Updates done.
    pub updates: u64,
    /// Environment steps of the learner done.
    pub steps: u64,
    /// Metrics, one row per update.
    pub rows: Vec<Row>,
    /// Evaluations.
    pub evals: Vec<Eval>,
    /// A feudal learner's goal windows, one per copy in copy order (empty for an MLP).
    pub memory: Vec<tpf::Memory>,
}

impl RunState {
    /// A fresh run: parameters initialised from the run's seed (PyTorch's default scheme on
    /// the stream `(seed, 0, INIT)`), every copy rooted by the seed rule.
    pub fn new(config: &RunConfig) -> Result<RunState> {
        let r = config.resolve()?;
        let n = r.param_count();
        let mut params = vec![0.0f32; n];
        let mut init_rng = Rng::stream(config.seed, 0, Purpose::INIT);
        match &r.feudal {
            None => mlp::init(&r.shape, &mut params, &mut init_rng).map_err(|e| anyhow!("{e}"))?,
            Some((fs, _)) => {
                feudal::init(fs, &mut params, &mut init_rng).map_err(|e| anyhow!("{e}"))?
            }
        }
        let per = config.copies as usize;
        let mut copies = Vec::with_capacity(config.workers as usize * per);
        for w in 0..config.workers {
            copies.extend(worker_arenas(config, &r, w)?);
        }
        Ok(RunState {
            config: config.clone(),
            params,
            adam_m: vec![0.0; n],
            adam_v: vec![0.0; n],
            adam: adam::State::START,
            shuffle: Rng::stream(config.seed, 0, Purpose::EXPLORE),
            league_rng: Rng::stream(config.seed, 1, Purpose::EXPLORE),
            copies,
            pool: league::empty_pool(config, &r),
            updates: 0,
            steps: 0,
            rows: Vec::new(),
            evals: Vec::new(),
            memory: match &r.feudal {
                Some((fs, _)) => vec![tpf::Memory::new(fs); config.workers as usize * per],
                None => Vec::new(),
            },
        })
    }

    /// Checks a loaded state against its configuration (shapes, counts, streams): a
    /// checkpoint that decodes but cannot belong to its run is refused with the reason.
    pub fn validate(&self) -> Result<Resolved> {
        let r = self.config.resolve()?;
        let n = r.param_count();
        if self.params.len() != n || self.adam_m.len() != n || self.adam_v.len() != n {
            bail!(
                "the checkpoint's parameters do not fit its network ({} needs {n} values)",
                r.network_name()
            );
        }
        if self.params.iter().any(|v| !v.is_finite()) {
            bail!("the checkpoint's parameters hold NaN or infinite values");
        }
        let want = self.config.workers as usize * self.config.copies as usize;
        if self.copies.len() != want {
            bail!(
                "the checkpoint holds {} environment copies, its configuration {want}",
                self.copies.len()
            );
        }
        let memory_ok = match &r.feudal {
            None => self.memory.is_empty(),
            Some((fs, _)) => self.memory.len() == want && self.memory.iter().all(|m| m.fits(fs)),
        };
        if !memory_ok {
            bail!("the checkpoint's goal windows do not fit its feudal network and copies");
        }
        if !self.shuffle.is_valid()
            || !self.league_rng.is_valid()
            || self.copies.iter().any(|c| !c.is_valid())
        {
            bail!("the checkpoint holds an impossible (all-zero) random stream");
        }
        let held_ok = league::pool_fits(&self.pool, &self.config, &r, n);
        if !held_ok {
            bail!("the checkpoint's league pool does not fit its configuration");
        }
        if self.steps != self.updates * self.config.samples()
            || self.rows.len() as u64 != self.updates
        {
            bail!("the checkpoint's counters disagree (steps, updates, metrics rows)");
        }
        Ok(r)
    }

    /// Whether the run has done all its steps.
    pub fn done(&self) -> bool {
        self.steps >= self.config.steps
    }
}

/// The copies of logical worker `worker` at the start of a run: copy `c` is copy
/// `worker * copies + c` of the run's batch, rooted by the seed rule
/// ([`soccerlab_core::train::pen`]'s module docs). [`RunState::new`] builds every worker's
/// copies with it, and [`super::remote::Worker::new`] one worker's.
pub fn worker_arenas(config: &RunConfig, r: &Resolved, worker: u32) -> Result<Vec<Arena>> {
    let env = pen::Env::new(r.env).map_err(|e| anyhow!("{e}"))?;
    let per = config.copies as usize;
    Ok((0..per)
        .map(|c| {
            let k = worker as u64 * per as u64 + c as u64;
            Arena::new(
                env.clone(),
                soccerlab_core::rng::copy_root(config.seed, k),
                r.sides.learner(c),
                r.bot.clone(),
            )
        })
        .collect())
}

/// Hooks the driver calls while it trains.
pub trait Observer {
    /// After every update, with its row and the latest evaluation.
    fn update(&mut self, _state: &RunState) {}
    /// When a checkpoint is due; an error stops the run.
    fn checkpoint(&mut self, _state: &RunState) -> Result<()> {
        Ok(())
    }
}

/// Ignores everything.
pub struct Silent;
impl Observer for Silent {}

/// The buffers of one update, allocated once.
struct Buffers {
    obs: Vec<f32>,
    actions: Vec<u32>,
    logp: Vec<f32>,
    values: Vec<f32>,
    rewards: Vec<f32>,
    terminated: Vec<u8>,
    truncated: Vec<u8>,
    final_values: Vec<f32>,
    last_values: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
    scratch: Vec<f32>,
    indices: Vec<u32>,
    /// A feudal learner's: goals, slices (`n × G` each), then slice log-densities, manager
    /// values, manager final values, intrinsic rewards, manager advantages and returns (`n`
    /// each), then manager last values (one per copy).
    feudal: Option<[Vec<f32>; 9]>,
}

impl Buffers {
    fn new(cfg: &RunConfig, r: &Resolved) -> Buffers {
        let n = cfg.samples() as usize;
        let copies = cfg.copies as usize;
        let w = cfg.workers as usize;
        let scratch = match &r.feudal {
            None => tp::scratch_len(&r.shape, copies),
            Some((fs, _)) => tpf::scratch_len(fs, copies),
        };
        Buffers {
            obs: vec![0.0; n * tp::OBS],
            actions: vec![0; n * tp::HEADS],
            logp: vec![0.0; n],
            values: vec![0.0; n],
            rewards: vec![0.0; n],
            terminated: vec![0; n],
            truncated: vec![0; n],
            final_values: vec![0.0; n],
            last_values: vec![0.0; w * copies],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
            scratch: vec![0.0; w * scratch],
            indices: vec![0; n],
            feudal: r.feudal.as_ref().map(|(fs, _)| {
                let g = fs.goal as usize;
                let mut b: [Vec<f32>; 9] = std::array::from_fn(|_| vec![0.0; n]);
                b[0] = vec![0.0; n * g];
                b[1] = vec![0.0; n * g];
                b[8] = vec![0.0; w * copies];
                b
            }),
        }
    }

    fn storage(&mut self) -> (tp::Storage<'_>, Option<tpf::ExtraStorage<'_>>) {
        let extra = self.feudal.as_mut().map(|b| {
            let [goals, slices, sl, mv, mf, ir, ma, mr, ml] = b;
            tpf::ExtraStorage {
                goals,
                slices,
                slice_logp: sl,
                manager_values: mv,
                manager_final_values: mf,
                manager_last_values: ml,
                intrinsic: ir,
                manager_advantages: ma,
                manager_returns: mr,
            }
        });
        let storage = tp::Storage {
            obs: &mut self.obs,
            actions: &mut self.actions,
            logp: &mut self.logp,
            values: &mut self.values,
            rewards: &mut self.rewards,
            terminated: &mut self.terminated,
            truncated: &mut self.truncated,
            final_values: &mut self.final_values,
            last_values: &mut self.last_values,
            advantages: &mut self.advantages,
            returns: &mut self.returns,
            scratch: &mut self.scratch,
            indices: &mut self.indices,
        };
        (storage, extra)
    }
}

/// What stopped a run early.
#[derive(Debug)]
pub struct Diverged {
    /// The update that failed.
    pub update: u64,
    /// Why.
    pub reason: String,
}

impl std::fmt::Display for Diverged {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "training diverged at update {}: {}; the last checkpoint was kept",
            self.update, self.reason
        )
    }
}

impl std::error::Error for Diverged {}

/// Trains `state` until its steps are done (or `max_updates` more updates), on `threads`
/// threads; returns the wall time spent. The result is the same for any `threads`.
pub fn drive(
    state: &mut RunState,
    threads: usize,
    max_updates: Option<u64>,
    obs: &mut dyn Observer,
) -> Result<std::time::Duration> {
    let r = state.validate()?;
    if state.config.algo == Algo::Reinforce {
        return drive_reinforce(state, &r, threads, max_updates, obs);
    }
    let cfg = state.config.clone();
    let shape = r.shape;
    let mut buf = Buffers::new(&cfg, &r);
    let mut work = learner_workspace(&cfg, &r);
    let t0 = Instant::now();
    let settings = tp::Settings {
        shape,
        ppo: r.ppo,
        gae: r.gae,
        reward_scale: cfg.reward_scale,
        copies: cfg.copies as usize,
    };
    let mut runner = Threads::new(threads);
    let mut done_here = 0u64;
    while !state.done() && max_updates.is_none_or(|m| done_here < m) {
        // 1. Opponents, drawn in worker order from the league's stream.
        let choices = plan_opponents(state, &r);
        // 2. Rollouts and the update, in the core. The update works on copies of the
        // parameters, moments and shuffle stream, so that a diverged update leaves the state
        // as it was (the last checkpoint stays the run's last good point).
        let progress = (state.steps as f64 / cfg.steps as f64) as f32;
        let mut tallies = vec![Tally::default(); cfg.workers as usize];
        let mut params = state.params.clone();
        let mut shuffle = state.shuffle.clone();
        let (mut m, mut v) = (state.adam_m.clone(), state.adam_v.clone());
        let diverged = |e: tp::UpdateError| Diverged {
            update: state.updates + 1,
            reason: e.to_string(),
        };
        let (stats, adam_state) = {
            // A network opponent is of the learner's kind (league snapshots, self-play).
            let feudal_learner = r.feudal.is_some();
            fn net(p: &[f32], feudal: bool) -> Opponent<'_> {
                if feudal {
                    Opponent::Feudal(p)
                } else {
                    Opponent::Net(p)
                }
            }
            let opponents: Vec<Opponent<'_>> = choices
                .iter()
                .map(|c| match *c {
                    Choice::SelfPlay => net(&state.params, feudal_learner),
                    Choice::Slot(k) => net(&state.pool.snapshots[k], feudal_learner),
                    Choice::Empty => Opponent::Bot,
                })
                .collect();
            let adam = Adam::resume(adam::Config::TORCH, state.adam, &mut m, &mut v)
                .map_err(|e| anyhow!("{e}"))?;
            let (mut storage, mut extra) = buf.storage();
            match &r.feudal {
                None => {
                    let mut learner = ppo::Learner::new(r.ppo, shape, Heads::PEN, adam, &mut work)
                        .map_err(|e| anyhow!("{e}"))?;
                    let s = tp::update(
                        &settings,
                        &mut learner,
                        &mut params,
                        &mut shuffle,
                        &mut state.copies,
                        &opponents,
                        &mut storage,
                        &mut tallies,
                        progress,
                        &mut runner,
                    )
                    .map_err(diverged)?;
                    let row = Row::of_ppo(&s);
                    (row, learner.adam().state())
                }
                Some((fs, fcfg)) => {
                    let mut learner = lf::Learner::new(*fcfg, *fs, adam, &mut work)
                        .map_err(|e| anyhow!("{e}"))?;
                    let fsettings = tpf::Settings {
                        shape: *fs,
                        ppo: *fcfg,
                        gae: r.gae,
                        reward_scale: cfg.reward_scale,
                        copies: cfg.copies as usize,
                    };
                    let Some(extra) = extra.as_mut() else {
                        bail!("feudal buffers missing (a bug)");
                    };
                    let s = tpf::update(
                        &fsettings,
                        &mut learner,
                        &mut params,
                        &mut shuffle,
                        &mut state.copies,
                        &mut state.memory,
                        &opponents,
                        &mut storage,
                        extra,
                        &mut tallies,
                        progress,
                        &mut runner,
                    )
                    .map_err(diverged)?;
                    let row = Row::of_feudal(&s);
                    (row, learner.adam().state())
                }
            }
        };
        let learned = Learned {
            params,
            shuffle,
            adam_m: m,
            adam_v: v,
            adam: adam_state,
            row: stats,
        };
        finish_update(state, &r, &choices, learned, &tallies, threads, true, obs)?;
        done_here += 1;
    }
    Ok(t0.elapsed())
}

/// What an update's learner produced, before [`finish_update`] makes it the run's state.
pub(crate) struct Learned {
    pub(crate) params: Vec<f32>,
    pub(crate) shuffle: Rng,
    pub(crate) adam_m: Vec<f32>,
    pub(crate) adam_v: Vec<f32>,
    pub(crate) adam: adam::State,
    /// The learner's statistics (the rest of the row is filled here).
    pub(crate) row: Row,
}

/// Every worker's opponent of the next update, drawn in worker order from the league's
/// stream (the baseline bot without a league).
pub(crate) fn plan_opponents(state: &mut RunState, r: &Resolved) -> Vec<Choice> {
    let cfg = state.config.clone();
    LeagueMut::of_run(state).plan(&cfg, r)
}

/// The rest of an update after the learner: the new parameters (refused when not
/// finite), the metrics row from the workers' tallies, league results and snapshots (when
/// `league_here`: the run holds its league, [`super::league`]), the evaluation when due and
/// the observer's hooks. The single-process driver ([`drive`]) and the distributed one
/// ([`super::remote`]) both end every update here.
#[allow(clippy::too_many_arguments)]
pub(crate) fn finish_update(
    state: &mut RunState,
    r: &Resolved,
    choices: &[Choice],
    learned: Learned,
    tallies: &[Tally],
    threads: usize,
    league_here: bool,
    obs: &mut dyn Observer,
) -> Result<()> {
    let cfg = state.config.clone();
    let Learned {
        params,
        shuffle,
        adam_m,
        adam_v,
        adam,
        row: stats,
    } = learned;
    let mut counts = [0u32; 3];
    for c in choices {
        counts[match c {
            Choice::Slot(_) => 0,
            Choice::SelfPlay => 1,
            Choice::Empty => 2,
        }] += 1;
    }
    {
        if params.iter().any(|x| !x.is_finite()) {
            return Err(Diverged {
                update: state.updates + 1,
                reason: "the parameters became NaN or infinite".into(),
            }
            .into());
        }
        state.params = params;
        state.shuffle = shuffle;
        state.adam_m = adam_m;
        state.adam_v = adam_v;
        state.adam = adam;
        let mut tally = Tally::default();
        for t in tallies {
            tally.add(t);
        }
        state.updates += 1;
        state.steps += cfg.samples();
        let games = tally.games();
        state.rows.push(Row {
            update: state.updates,
            steps: state.steps,
            samples: cfg.samples(),
            games,
            wins: tally.wins,
            draws: tally.draws,
            losses: tally.losses,
            mean_ticks: if games > 0 {
                (tally.ticks as f64 / games as f64) as f32
            } else {
                0.0
            },
            mean_return: if games > 0 {
                (tally.returns / games as f64) as f32
            } else {
                0.0
            },
            opponents: counts,
            ..stats
        });
        // 4. The league: every finished game against a snapshot, then the snapshot when one
        // is due (unless the league is held elsewhere, which does the same there).
        if league_here {
            let mut league = LeagueMut {
                pool: &mut state.pool,
                rng: &mut state.league_rng,
            };
            league.finish_update(&cfg, r, choices, tallies, state.steps, &state.params)?;
        }
        // 5. Evaluation.
        let eval_due =
            (cfg.eval_every > 0 && state.updates.is_multiple_of(cfg.eval_every)) || state.done();
        if eval_due && cfg.eval_games > 0 {
            let e = evaluate(&cfg, r, &state.params, state.updates, state.steps, threads)?;
            state.evals.push(e);
        }
        obs.update(state);
        if state.updates.is_multiple_of(cfg.checkpoint_every) || state.done() {
            obs.checkpoint(state)?;
        }
    }
    Ok(())
}

/// `metrics.csv` and `evals.csv` of a run folder from the state (the CLI's `pen train` and
/// the Python host's `PenRun.save` write them alike).
pub fn write_tables(dir: &std::path::Path, s: &RunState) -> Result<()> {
    use std::fmt::Write as _;
    let mut m = String::from(
        "update,steps,games,wins_red,wins_blue,draws_red,draws_blue,losses_red,losses_blue,mean_ticks,mean_return,vs_snapshot,vs_self,vs_bot,policy_loss,value_loss,entropy,approx_kl,clip_fraction,grad_norm,lr,manager_policy_loss,manager_value_loss,manager_entropy,intrinsic\n",
    );
    for r in &s.rows {
        let _ = writeln!(
            m,
            "{},{},{},{},{},{},{},{},{},{:.2},{:.4},{},{},{},{:.6},{:.6},{:.6},{:.6},{:.4},{:.6},{:.3e},{:.6},{:.6},{:.6},{:.6}",
            r.update,
            r.steps,
            r.games,
            r.wins[0],
            r.wins[1],
            r.draws[0],
            r.draws[1],
            r.losses[0],
            r.losses[1],
            r.mean_ticks,
            r.mean_return,
            r.opponents[0],
            r.opponents[1],
            r.opponents[2],
            r.policy_loss,
            r.value_loss,
            r.entropy,
            r.approx_kl,
            r.clip_fraction,
            r.grad_norm,
            r.lr,
            r.manager_policy_loss,
            r.manager_value_loss,
            r.manager_entropy,
            r.intrinsic
        );
    }
    crate::fsutil::write_text(&dir.join("metrics.csv"), &m)?;
    let mut e = String::from(
        "update,steps,games_per_side,greedy_wins_red,greedy_wins_blue,sampled_wins_red,sampled_wins_blue\n",
    );
    for v in &s.evals {
        let _ = writeln!(
            e,
            "{},{},{},{},{},{},{}",
            v.update, v.steps, v.per_side, v.greedy[0], v.greedy[1], v.sampled[0], v.sampled[1]
        );
    }
    crate::fsutil::write_text(&dir.join("evals.csv"), &e)
}

/// REINFORCE (module docs of [`Algo::Reinforce`]): game after game on the run's arenas in
/// turn, one update after each.
fn drive_reinforce(
    state: &mut RunState,
    r: &Resolved,
    threads: usize,
    max_updates: Option<u64>,
    obs: &mut dyn Observer,
) -> Result<std::time::Duration> {
    use soccerlab_core::learn::reinforce;
    let cfg = state.config.clone();
    let shape = r.shape;
    let cap = cfg.max_ticks as usize;
    let (mut o, mut a, mut rw) = (
        vec![0.0f32; cap * tp::OBS],
        vec![0u32; cap * tp::HEADS],
        vec![0.0f32; cap],
    );
    let rcfg = reinforce::Config {
        gamma: cfg.gamma,
        lr: cfg.lr(),
        chunk: 256,
        max_grad_norm: cfg.max_grad_norm,
        chunks: cfg.chunks,
    };
    let mut work =
        vec![
            0.0f32;
            reinforce::workspace_len(&shape, rcfg.chunk as usize, cap, rcfg.chunks as usize)
        ];
    let t0 = Instant::now();
    let mut done_here = 0u64;
    while !state.done() && max_updates.is_none_or(|m| done_here < m) {
        let choice = LeagueMut::of_run(state).draw(&cfg, r);
        let k = (state.updates % state.copies.len() as u64) as usize;
        let mut tally = Tally::default();
        let n = {
            let opponent = match choice {
                Choice::SelfPlay => Opponent::Net(&state.params),
                Choice::Slot(s) => Opponent::Net(&state.pool.snapshots[s]),
                Choice::Empty => Opponent::Bot,
            };
            let params = state.params.clone();
            let buf = tp::EpisodeBuffers {
                obs: &mut o,
                actions: &mut a,
                rewards: &mut rw,
            };
            tp::play_episode(
                &shape,
                &params,
                opponent,
                &mut state.copies[k],
                buf,
                &mut tally,
            )
            .map_err(|e| Diverged {
                update: state.updates + 1,
                reason: e.to_string(),
            })?
        };
        if let Choice::Slot(s) = choice {
            LeagueMut::of_run(state).record(&cfg, r, s, &tally);
        }
        let stats = {
            let adam = Adam::resume(
                adam::Config::TORCH,
                state.adam,
                &mut state.adam_m,
                &mut state.adam_v,
            )
            .map_err(|e| anyhow!("{e}"))?;
            let mut learner = reinforce::Learner::new(rcfg, shape, Heads::PEN, adam, &mut work)
                .map_err(|e| anyhow!("{e}"))?;
            let mut params = state.params.clone();
            if cfg.reward_scale != 1.0 {
                for x in rw[..n].iter_mut() {
                    *x *= cfg.reward_scale;
                }
            }
            let ep = reinforce::Episode {
                obs: &o[..n * tp::OBS],
                actions: &a[..n * tp::HEADS],
                rewards: &rw[..n],
            };
            let s = learner
                .update_with(&mut params, &ep, &mut Threads::new(threads))
                .map_err(|e| Diverged {
                    update: state.updates + 1,
                    reason: e.to_string(),
                })?;
            state.adam = learner.adam().state();
            state.params = params;
            s
        };
        state.updates += 1;
        state.steps += n as u64;
        done_here += 1;
        let counts = match choice {
            Choice::Slot(_) => [1, 0, 0],
            Choice::SelfPlay => [0, 1, 0],
            Choice::Empty => [0, 0, 1],
        };
        state.rows.push(Row {
            update: state.updates,
            steps: state.steps,
            samples: n as u64,
            games: tally.games(),
            wins: tally.wins,
            draws: tally.draws,
            losses: tally.losses,
            mean_ticks: tally.ticks as f32,
            mean_return: tally.returns as f32,
            opponents: counts,
            policy_loss: stats.loss,
            grad_norm: stats.grad_norm,
            lr: rcfg.lr,
            ..Row::default()
        });
        let mut league = LeagueMut {
            pool: &mut state.pool,
            rng: &mut state.league_rng,
        };
        league.maybe_snapshot(&cfg, r, state.steps - n as u64, state.steps, &state.params);
        // Evaluations and checkpoints every `eval_every` / `checkpoint_every` games.
        let due =
            (cfg.eval_every > 0 && state.updates.is_multiple_of(cfg.eval_every)) || state.done();
        if due && cfg.eval_games > 0 {
            let e = evaluate(&cfg, r, &state.params, state.updates, state.steps, threads)?;
            state.evals.push(e);
        }
        obs.update(state);
        if state.updates.is_multiple_of(cfg.checkpoint_every) || state.done() {
            obs.checkpoint(state)?;
        }
    }
    Ok(t0.elapsed())
}

/// Plays the evaluation games of the learner `params` against the run's baseline bot:
/// `eval_games` per mode (greedy and sampling), half as red and half as blue, each game `g`
/// seeded `episode_seed(Rng::derive_seed(seed, 0xE7A1), g)` from a kick-off jittered by
/// `eval_jitter` and cut at `eval_cap` ticks; games run on `threads` threads, results by
/// game index.
pub fn evaluate(
    cfg: &RunConfig,
    r: &Resolved,
    params: &[f32],
    update: u64,
    steps: u64,
    threads: usize,
) -> Result<Eval> {
    let per_side = cfg.eval_games.div_ceil(2);
    let root = Rng::derive_seed(cfg.seed, 0xE7A1);
    let mut env_cfg = r.matches;
    env_cfg.start_jitter = cfg.eval_jitter;
    env_cfg.match_cap = Some(cfg.eval_cap);
    // Game k of 4 * per_side: mode k / (2 per_side), side k % 2.
    let total = 4 * per_side as usize;
    let mut wins = vec![false; total];
    let play_one = |k: usize| -> Result<bool> {
        let mode = if k < 2 * per_side as usize {
            Mode::Greedy
        } else {
            Mode::Sample
        };
        let side = k % 2;
        let seed = soccerlab_core::rng::episode_seed(root, (k % (2 * per_side as usize)) as u64);
        let mut env = pen::Env::new(env_cfg).map_err(|e| anyhow!("{e}"))?;
        let mut net = r.agent(params, mode)?;
        let mut bot = r.bot.clone();
        let g = if side == 0 {
            play::pen_game(&mut env, &mut net, &mut bot, seed, |_, _| {})
        } else {
            play::pen_game(&mut env, &mut bot, &mut net, seed, |_, _| {})
        }
        .map_err(|e| anyhow!("{e}"))?;
        Ok(matches!(
            (side, g.result),
            (0, MatchResult::Red) | (1, MatchResult::Blue)
        ))
    };
    let threads = threads.clamp(1, total.max(1));
    let chunk = total.div_ceil(threads);
    let results: Vec<Result<()>> = std::thread::scope(|s| {
        let handles: Vec<_> = wins
            .chunks_mut(chunk)
            .enumerate()
            .map(|(t, part)| {
                let play_one = &play_one;
                s.spawn(move || -> Result<()> {
                    for (i, w) in part.iter_mut().enumerate() {
                        *w = play_one(t * chunk + i)?;
                    }
                    Ok(())
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join()
                    .unwrap_or_else(|_| Err(anyhow!("an evaluation thread panicked")))
            })
            .collect()
    });
    for res in results {
        res?;
    }
    let mut e = Eval {
        update,
        steps,
        per_side,
        ..Eval::default()
    };
    for (k, &w) in wins.iter().enumerate() {
        let side = k % 2;
        if w {
            if k < 2 * per_side as usize {
                e.greedy[side] += 1;
            } else {
                e.sampled[side] += 1;
            }
        }
    }
    Ok(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn small_feudal() -> RunConfig {
        RunConfig {
            policy: PolicyKind::Feudal,
            feudal: FeudalConfig {
                hidden: 16,
                goal: 4,
                horizon: 5,
                ..FeudalConfig::default()
            },
            workers: 3,
            copies: 2,
            horizon: 16,
            minibatch: 32,
            epochs: 2,
            steps: 96 * 4,
            max_ticks: 60,
            train_jitter: 1.0,
            eval_every: 2,
            eval_games: 4,
            checkpoint_every: 1,
            normalize_advantages: true,
            reward_scale: 0.01,
            ..RunConfig::default()
        }
    }

    fn bits(v: &[f32]) -> Vec<u32> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    #[test]
    fn a_feudal_run_is_the_same_on_one_and_two_threads_and_resumes_bit_for_bit() {
        let cfg = small_feudal();
        let mut one = RunState::new(&cfg).unwrap();
        drive(&mut one, 1, None, &mut Silent).unwrap();
        let mut two = RunState::new(&cfg).unwrap();
        drive(&mut two, 2, None, &mut Silent).unwrap();
        assert!(one.done() && one.updates == 4);
        assert_eq!(bits(&one.params), bits(&two.params));
        assert_eq!(one.rows, two.rows);
        assert_eq!(one.evals, two.evals);
        assert_eq!(one.memory, two.memory);
        assert!(one.rows.iter().all(|r| r.manager_entropy != 0.0));
        assert!(one.rows.iter().any(|r| r.intrinsic != 0.0));
        assert!(one.rows.iter().map(|r| r.games).sum::<u32>() > 0);
        // Stopped after 1 update, saved, loaded and continued: the same run.
        let mut part = RunState::new(&cfg).unwrap();
        drive(&mut part, 2, Some(1), &mut Silent).unwrap();
        assert_eq!(part.updates, 1);
        let bytes = crate::checkpoint::encode(KIND, &part).unwrap();
        let mut back: RunState = crate::checkpoint::decode(&bytes, KIND, "state").unwrap();
        back.validate().unwrap();
        drive(&mut back, 1, None, &mut Silent).unwrap();
        assert_eq!(bits(&back.params), bits(&one.params));
        assert_eq!(back.rows, one.rows);
        assert_eq!(back.memory, one.memory);
        // The goal windows are part of the state: a checkpoint without them is refused.
        let mut broken = part.clone();
        broken.memory.pop();
        let e = broken.validate().unwrap_err().to_string();
        assert!(e.contains("goal windows"), "{e}");
    }

    #[test]
    fn a_feudal_league_plays_its_own_snapshots() {
        let cfg = RunConfig {
            league: LeagueKind::Recent,
            pool: 2,
            snapshot_every: 96,
            eval_games: 0,
            ..small_feudal()
        };
        let mut s = RunState::new(&cfg).unwrap();
        drive(&mut s, 2, None, &mut Silent).unwrap();
        assert_eq!(s.pool.len, 2);
        let vs_league: u32 = s.rows.iter().map(|r| r.opponents[0] + r.opponents[1]).sum();
        assert!(vs_league > 0, "{:?}", s.rows);
    }

    #[test]
    fn a_feudal_learner_trains_on_drills_and_is_evaluated_in_matches() {
        let cfg = RunConfig {
            drills: "curriculum".into(),
            sides: "red".into(),
            steps: 96 * 2,
            ..small_feudal()
        };
        let mut s = RunState::new(&cfg).unwrap();
        drive(&mut s, 2, None, &mut Silent).unwrap();
        assert_eq!(s.updates, 2);
        assert!(
            s.rows
                .iter()
                .all(|r| r.manager_entropy != 0.0 && r.opponents == [0, 0, 3])
        );
        assert_eq!(s.evals.len(), 1);
        assert!(s.params.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn meaningless_feudal_combinations_are_refused() {
        let e = RunConfig {
            algo: Algo::Reinforce,
            ..small_feudal()
        }
        .resolve()
        .unwrap_err()
        .to_string();
        assert!(e.contains("PPO only"), "{e}");
        let e = RunConfig {
            feudal: FeudalConfig {
                goal: 4,
                ..FeudalConfig::default()
            },
            ..RunConfig::default()
        }
        .resolve()
        .unwrap_err()
        .to_string();
        assert!(e.contains("mlp policy"), "{e}");
        let e = RunConfig {
            feudal: FeudalConfig {
                goal: 100,
                ..FeudalConfig::default()
            },
            ..small_feudal()
        }
        .resolve()
        .unwrap_err()
        .to_string();
        assert!(e.contains("goal 100"), "{e}");
    }

    #[test]
    fn feudal_policy_files_round_trip_and_bad_ones_are_named() {
        use super::super::policy::{Kind, PolicyFile};
        let cfg = small_feudal();
        let s = RunState::new(&cfg).unwrap();
        let p = PolicyFile::of_run(&s);
        assert_eq!(p.kind, "feudal");
        assert_eq!(p.hidden, vec![16, 4, 5, 0]);
        let dir = std::env::temp_dir().join(format!("soccerlab-fint-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("f.slpol");
        p.save(&f).unwrap();
        let back = PolicyFile::load(&f).unwrap();
        assert_eq!(back, p);
        assert!(matches!(back.validate("f"), Ok(Kind::Feudal(sh)) if sh.goal == 4));
        // An agent that plays: the same actions as the learner's own policy.
        let mut a = back.agent("f", Mode::Greedy).unwrap();
        let r = cfg.resolve().unwrap();
        let mut b = r.agent(&s.params, Mode::Greedy).unwrap();
        let mut env = pen::Env::new(r.env).unwrap();
        use soccerlab_core::env::Env as _;
        use soccerlab_core::policy::Policy as _;
        env.reset(3);
        for _ in 0..50 {
            let x = a.act(&env, 0);
            assert_eq!(x, b.act(&env, 0));
            let mut rw = [0.0; 2];
            env.step(&[x, 0], &mut rw).unwrap();
        }
        // Wrong sizes, a NaN, an unknown kind: refused, naming the file and the problem.
        for (bad, want) in [
            (
                PolicyFile {
                    hidden: vec![16, 4, 5],
                    ..p.clone()
                },
                "4 sizes",
            ),
            (
                PolicyFile {
                    hidden: vec![16, 4, 5, 7],
                    ..p.clone()
                },
                "goal mean 7",
            ),
            (
                PolicyFile {
                    hidden: vec![16, 5, 5, 0],
                    ..p.clone()
                },
                "parameters",
            ),
            (
                PolicyFile {
                    params: {
                        let mut v = p.params.clone();
                        v[7] = f32::NAN;
                        v
                    },
                    ..p.clone()
                },
                "NaN",
            ),
            (
                PolicyFile {
                    kind: "lstm".into(),
                    ..p.clone()
                },
                "mlp and feudal",
            ),
        ] {
            bad.save(&f).unwrap();
            let e = format!("{:#}", PolicyFile::load(&f).unwrap_err());
            assert!(e.contains(want) && e.contains("f.slpol"), "{e}");
        }
        // An MLP file (the format MLP files always had) still loads, as an MLP.
        let m = PolicyFile::of_run(&RunState::new(&RunConfig::default()).unwrap());
        m.save(&f).unwrap();
        let back = PolicyFile::load(&f).unwrap();
        assert!(matches!(back.validate("m"), Ok(Kind::Mlp(_))));
        assert!(matches!(
            back.agent("m", Mode::Sample).unwrap(),
            super::super::agents::Agent::Net(_)
        ));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
