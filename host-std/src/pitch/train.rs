//! Pitch training runs on the host (`reference/pitch-irl.md` §9–10): DDQN, DDQN_IRL (DDQN
//! on `R_basic + w*·φ`) and DQAAS, over the core's [`soccerlab_core::train::pitch`]
//! trainer, in run folders that resume bit for bit.
//!
//! This module owns the memory ([`RunState`]: the networks, Adam's moments, the replay rows
//! and priorities, the counters and streams, the metrics) and runs the core's episodes in
//! order; the core does the arithmetic. A run stops only **between episodes** (the core's
//! resume rule), so a checkpoint is taken at the first episode end at or after every
//! `checkpoint_every` steps, and a run of `steps` steps ends at the first episode end at
//! or after `steps` (at most one episode, ≤ 100 steps, more).
//!
//! Episode starts: episode `e` starts from the reception frame of a training-split
//! demonstration chosen by `Rng::stream(episode_seed(e), 0, SCRIPT).below(n)`, the shooter
//! (attacker 1) holding the ball (as `pitch rollout` does); without demonstrations, from the
//! environment's default start.
//!
//! DQAAS: the training split's demonstrations are stored first in the replay's kept rows
//! (never overwritten; DQfD's layout) as n-step transitions with their expert actions:
//! observation of demonstration step `t` = the environment reset to that frame (holder: the
//! attacker nearest the ball) observed per attacker; reward 0 except at the shot, which
//! pays `shot` (× the grid cell) and `goal` if it scored, to all four (team credit);
//! the shot step terminates. The supervised cross-entropy (λ₁ = 0.04) applies to those
//! rows; the L2 term (λ₂ = 1.00, sum over every weight and bias) to the whole network.
//! The agent's own transitions are supervised too (Fujii et al.'s adaptive supervision):
//! after each episode, each attacker's positions before each step are aligned by DTW
//! (Euclidean, GRF units) with the same attacker's positions in the demonstration the
//! episode started from, and each transition gets the demonstrated action of its
//! DTW-nearest demonstration step ([`dqaas::aligned_actions`]) as its expert action.

use super::demos::DemoSet;
use crate::checkpoint;
use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::Env as _;
use soccerlab_core::learn::dqaas;
use soccerlab_core::learn::dqn::{self, Linear, Store};
use soccerlab_core::learn::nstep::{self, End, NStep};
use soccerlab_core::learn::replay;
use soccerlab_core::pitch::env::{self, Outcome};
use soccerlab_core::pitch::features::FEATURES;
use soccerlab_core::pitch::{ATTACKERS, Positions};
use soccerlab_core::policy::mlp::Shape;
use soccerlab_core::rng::{Purpose, Rng};
use soccerlab_core::train::pitch::{
    self as tp, Memory, NO_WEIGHTS, OBS, Progress, Settings, Start, Trainer, Weights,
};

/// Checkpoint kind of a pitch training run's state.
pub const KIND: [u8; 4] = *b"PQRN";

/// The learning method.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Algo {
    /// Double DQN on the basic reward.
    Ddqn,
    /// Double DQN on the basic reward plus `w*·φ` (weights from `pitch irl`).
    DdqnIrl,
    /// Double DQN with DQAAS's supervision and regulariser, demonstrations in the replay.
    Dqaas,
}

impl Algo {
    /// `ddqn`, `ddqn-irl`, `dqaas`.
    pub fn name(self) -> &'static str {
        match self {
            Algo::Ddqn => "ddqn",
            Algo::DdqnIrl => "ddqn-irl",
            Algo::Dqaas => "dqaas",
        }
    }
}

/// A run's configuration (`config.json`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// The method.
    pub algo: Algo,
    /// Environment steps to train (the run ends at the first episode end from then on).
    pub steps: u64,
    /// Seed.
    pub seed: u64,
    /// Hidden widths of the Q-network (§9: 256, 256).
    pub hidden: Vec<u16>,
    /// Batch (§9: 500).
    pub batch: u32,
    /// Adam learning rate (§9: 2.5e-4).
    pub lr: f32,
    /// Discount (§9: 0.99).
    pub gamma: f32,
    /// n of the n-step returns (§9: 16).
    pub n_step: u32,
    /// Steps before learning (§9: 2,000).
    pub warmup: u64,
    /// ε at step 0 (§9: 1.0).
    pub epsilon_start: f32,
    /// ε from `epsilon_steps` on (§9: 0.02).
    pub epsilon_end: f32,
    /// Steps of the ε ramp (§9: 10,000).
    pub epsilon_steps: u64,
    /// Steps between target syncs (§9: 10,000).
    pub target_every: u64,
    /// Steps between updates (not in the paper: 4).
    pub update_every: u64,
    /// Replay rows for the agent's transitions (not in the paper: 100,000).
    pub capacity: u32,
    /// Priority exponent α (Schaul et al.: 0.6).
    pub alpha: f32,
    /// β at step 0, annealed to 1 over the run (Schaul et al.: 0.4).
    pub beta0: f32,
    /// DQAAS λ₁ (0.04).
    pub lambda1: f32,
    /// DQAAS λ₂ (1.00).
    pub lambda2: f32,
    /// DQAAS: the L2 term as the mean square over the parameters instead of the sum (the
    /// paper's λ₂ = 1 on the sum crushes a 61-256-256-12 network; off by default).
    #[serde(default)]
    pub l2_mean: bool,
    /// Steps between checkpoints.
    pub checkpoint_every: u64,
    /// Reward weights per attacker (`ddqn-irl`; 4 × 26).
    pub weights: Option<Vec<Vec<f32>>>,
    /// The L2 norm the learned reward weights are scaled to before training (each
    /// attacker's row of `weights`, unit norm from `pitch irl`, times this). §8 only bounds
    /// ‖w‖₂ ≤ 1; at norm 1 the learned term `w·φ` (φ ∈ [0, 1]²⁶) averages about +3 per
    /// step and outweighs the basic reward (goal +10 per episode), so the default is
    /// [`PAPER_WEIGHT_NORM`], the norm of the weights the paper prints. A configuration
    /// without the field (run folders before it) keeps 1.
    #[serde(default = "unit_norm")]
    pub weight_norm: f32,
}

/// The L2 norm of the weights printed in the paper's Tables 6–7 (the 13 features they
/// give, agent 1: 0.136; the other 13 are not published, so the whole vector is at least
/// this long), rounded: the default scale of the learned reward.
pub const PAPER_WEIGHT_NORM: f32 = 0.14;

fn unit_norm() -> f32 {
    1.0
}

impl RunConfig {
    /// §9's settings for `algo`, `steps` steps.
    pub fn paper(algo: Algo, steps: u64, seed: u64) -> RunConfig {
        let d = dqn::PAPER;
        RunConfig {
            algo,
            steps,
            seed,
            hidden: vec![d.hidden, d.hidden],
            batch: d.batch,
            lr: d.lr,
            gamma: d.gamma,
            n_step: d.n_step,
            warmup: d.warmup,
            epsilon_start: d.epsilon.start,
            epsilon_end: d.epsilon.end,
            epsilon_steps: d.epsilon.steps,
            target_every: d.target_every,
            update_every: 4,
            capacity: 100_000,
            alpha: replay::Config::SCHAUL.alpha,
            beta0: 0.4,
            lambda1: dqaas::Config::PAPER.lambda1,
            lambda2: dqaas::Config::PAPER.lambda2,
            l2_mean: false,
            checkpoint_every: 5_000,
            weights: None,
            weight_norm: PAPER_WEIGHT_NORM,
        }
    }

    /// The reward weights (zero unless `ddqn-irl`), checked.
    pub fn reward_weights(&self) -> Result<Weights> {
        match (&self.weights, self.algo) {
            (None, Algo::DdqnIrl) => {
                bail!("ddqn-irl needs the reward weights of a `pitch irl` run (--weights)")
            }
            (None, _) => Ok(NO_WEIGHTS),
            (Some(w), _) => {
                if w.len() != ATTACKERS || w.iter().any(|r| r.len() != FEATURES) {
                    bail!(
                        "reward weights must be {ATTACKERS} rows of {FEATURES} (one per attacker and feature)"
                    );
                }
                if !(self.weight_norm.is_finite() && self.weight_norm > 0.0) {
                    bail!(
                        "weight_norm must be a positive number, got {}",
                        self.weight_norm
                    );
                }
                let mut out = NO_WEIGHTS;
                for (o, r) in out.iter_mut().zip(w) {
                    for (o, v) in o.iter_mut().zip(r) {
                        *o = v * self.weight_norm;
                    }
                }
                if out.iter().flatten().any(|v| !v.is_finite()) {
                    bail!("a reward weight is NaN or infinite");
                }
                Ok(out)
            }
        }
    }

    /// The core settings, with `keep` demonstration rows.
    pub fn settings(&self, keep: u32) -> Result<Settings> {
        let shape = Shape::new(OBS as u16, &self.hidden, tp::ACTIONS as u16)
            .map_err(|e| anyhow!("network: {e}"))?;
        let supervised = self.algo == Algo::Dqaas;
        let base = dqn::Config {
            lr: self.lr,
            batch: self.batch,
            ..dqn::Config::PAPER
        };
        let cfg = if supervised {
            let mut c = dqaas::Config {
                lambda1: self.lambda1,
                lambda2: self.lambda2,
            }
            .learner(base);
            if self.l2_mean {
                c.l2.scale = dqn::L2Scale::Mean;
            }
            c
        } else {
            base
        };
        if !(self.gamma > 0.0 && self.gamma <= 1.0) {
            bail!("gamma must be in (0, 1]");
        }
        if !(0.0..=1.0).contains(&self.beta0) {
            bail!("beta0 must be in [0, 1]");
        }
        let capacity = self
            .capacity
            .checked_add(keep)
            .ok_or_else(|| anyhow!("replay too large"))?;
        let s = Settings {
            shape,
            dqn: cfg,
            gamma: self.gamma,
            n_step: self.n_step,
            warmup: self.warmup,
            epsilon: Linear {
                start: self.epsilon_start,
                end: self.epsilon_end,
                steps: self.epsilon_steps,
            },
            target_every: self.target_every,
            update_every: self.update_every,
            replay: replay::Config {
                alpha: self.alpha,
                ..replay::Config::SCHAUL
            },
            beta: Linear {
                start: self.beta0,
                end: 1.0,
                steps: self.steps,
            },
            capacity,
            keep,
            supervision: if supervised { self.lambda1 } else { 0.0 },
        };
        s.validate().map_err(|e| anyhow!("{e}"))?;
        if self.checkpoint_every == 0 {
            bail!("checkpoint_every must be at least 1");
        }
        Ok(s)
    }
}

/// What a run needs from a demonstration set.
#[derive(Clone, Debug, Default)]
pub struct Prepared {
    /// Reception frames of the training split (episode starts).
    pub starts: Vec<Positions>,
    /// DQAAS: each start's demonstration, per attacker (empty otherwise).
    pub tracks: Vec<Track>,
    /// DQAAS's demonstration transitions, in order (empty unless prepared for DQAAS).
    pub demo: Vec<DemoRow>,
}

/// One demonstration's attackers, for the DTW supervision.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Track {
    /// Per attacker, the positions of every step (`T′ × 2`, GRF units).
    pub positions: [Vec<f32>; ATTACKERS],
    /// Per attacker, the demonstrated action of every step.
    pub actions: [Vec<u32>; ATTACKERS],
}

/// The training split's demonstrations as DTW tracks (the order of [`train_starts`]).
pub fn train_tracks(set: &DemoSet) -> Vec<Track> {
    set.sequences
        .iter()
        .filter(|d| !d.test)
        .map(|d| {
            let mut t = Track::default();
            for k in 0..ATTACKERS {
                t.positions[k] = d.steps.iter().flat_map(|s| s.pos.attackers[k]).collect();
                t.actions[k] = d.steps.iter().map(|s| s.actions[k] as u32).collect();
            }
            t
        })
        .collect()
}

/// One demonstration transition (an n-step transition with its expert action).
#[derive(Clone, Debug, PartialEq)]
pub struct DemoRow {
    /// `s`.
    pub obs: Vec<f32>,
    /// The expert action (and `a`).
    pub action: u32,
    /// The n-step return.
    pub reward: f32,
    /// `s′`.
    pub next_obs: Vec<f32>,
    /// Terminated.
    pub done: bool,
    /// `γᵐ`.
    pub discount: f32,
}

/// The training split's reception frames.
pub fn train_starts(set: &DemoSet) -> Vec<Positions> {
    set.sequences
        .iter()
        .filter(|d| !d.test)
        .map(|d| d.start)
        .collect()
}

/// Checks that a demonstration set fits this environment (10 Hz, positions in range).
pub fn check_demos(set: &DemoSet) -> Result<()> {
    if set.rate_hz != soccerlab_core::pitch::STEPS_PER_SECOND {
        bail!(
            "the demonstrations are at {} Hz; the environment steps at {} Hz",
            set.rate_hz,
            soccerlab_core::pitch::STEPS_PER_SECOND
        );
    }
    let mut e = env::Env::new(env::Config::DEFAULT).map_err(|e| anyhow!("{e}"))?;
    for (i, d) in set.sequences.iter().enumerate() {
        e.reset_to(0, &d.start, Some(1))
            .map_err(|err| anyhow!("demonstration {i} ({}): {err}", d.game))?;
        if d.steps
            .iter()
            .any(|s| s.actions.iter().any(|&a| a as u32 >= env::ACTIONS))
        {
            bail!(
                "demonstration {i} ({}): an action past the 12 of the environment",
                d.game
            );
        }
    }
    Ok(())
}

/// DQAAS's demonstration transitions of the training split (module docs), n-step with
/// `gamma`, `n`.
pub fn demo_rows(set: &DemoSet, gamma: f32, n: u32) -> Result<Vec<DemoRow>> {
    let cfg = nstep::Config {
        n,
        gamma,
        obs_dim: OBS as u32,
        streams: ATTACKERS as u32,
    };
    let (mut o, mut a, mut r, mut c) = (
        vec![0.0; cfg.obs_len()],
        vec![0; cfg.steps_len()],
        vec![0.0; cfg.steps_len()],
        vec![0; cfg.cursors_len()],
    );
    let mut ns = NStep::new(
        cfg,
        nstep::Storage {
            obs: &mut o,
            actions: &mut a,
            rewards: &mut r,
            cursors: &mut c,
        },
    )
    .map_err(|e| anyhow!("{e}"))?;
    let rw = env::Config::DEFAULT.reward;
    let mut e = env::Env::new(env::Config::DEFAULT).map_err(|e| anyhow!("{e}"))?;
    let mut rows = Vec::new();
    let observe_at = |e: &mut env::Env, p: &Positions| -> Result<Vec<[f32; OBS]>> {
        e.reset_to(0, p, None).map_err(|err| anyhow!("{err}"))?;
        let mut out = vec![[0.0; OBS]; ATTACKERS];
        for (k, o) in out.iter_mut().enumerate() {
            e.observe(k, o).map_err(|err| anyhow!("{err}"))?;
        }
        Ok(out)
    };
    for d in set.sequences.iter().filter(|d| !d.test) {
        let n_steps = d.steps.len();
        let mut cur = observe_at(&mut e, &d.steps[0].pos)?;
        for t in 0..n_steps {
            let last = t + 1 == n_steps;
            let next = if last {
                cur.clone()
            } else {
                observe_at(&mut e, &d.steps[t + 1].pos)?
            };
            let reward = if last {
                let shot = rw.weights.shot * rw.shot_weight(d.steps[t].pos.attackers[1]);
                shot + if d.goal { rw.weights.goal } else { 0.0 }
            } else {
                0.0
            };
            let end = if last { End::Terminated } else { End::Running };
            for k in 0..ATTACKERS {
                let action = d.steps[t].actions[k] as u32;
                ns.push(k as u32, &cur[k], action, reward, &next[k], end, |tr| {
                    rows.push(DemoRow {
                        obs: tr.obs.to_vec(),
                        action: tr.action,
                        reward: tr.reward,
                        next_obs: tr.next_obs.to_vec(),
                        done: tr.done,
                        discount: tr.discount,
                    })
                })
                .map_err(|e| anyhow!("{e}"))?;
            }
            cur = next;
        }
    }
    Ok(rows)
}

/// One metrics row (every `log_every` steps, at an episode end).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Row {
    /// Steps so far.
    pub steps: u64,
    /// Episodes so far.
    pub episodes: u64,
    /// Updates so far.
    pub updates: u64,
    /// ε now.
    pub epsilon: f32,
    /// Episodes in this row.
    pub window: u32,
    /// Goals among them.
    pub goals: u32,
    /// Shots among them.
    pub shots: u32,
    /// Episodes ended by each outcome (goal, conceded, lost, offside, out, truncated).
    pub outcomes: [u32; 6],
    /// Mean basic return per episode (averaged over attackers).
    pub basic_return: f32,
    /// Mean learned-reward return per episode.
    pub irl_return: f32,
    /// Mean steps per episode.
    pub length: f32,
    /// Mean loss of the updates.
    pub loss: f32,
    /// Mean Q(s, a) of the updates.
    pub mean_q: f32,
    /// Mean supervised term of the updates.
    pub extra: f32,
}

/// Steps per metrics row.
pub const LOG_EVERY: u64 = 1_000;

/// The whole run: configuration, counters, streams, memory, metrics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// The configuration.
    pub config: RunConfig,
    /// Demonstration rows in the replay (DQAAS).
    pub keep: u32,
    /// Episode start frames the run draws from (0: the default start); a resume must be
    /// given the same demonstrations.
    pub starts: u32,
    /// The core's counters and streams.
    pub progress: Progress,
    /// Online parameters.
    pub params: Vec<f32>,
    /// Target parameters.
    pub target: Vec<f32>,
    /// Adam m.
    pub adam_m: Vec<f32>,
    /// Adam v.
    pub adam_v: Vec<f32>,
    /// Replay rows `0..len` (the rest is zero and not saved).
    pub replay: Rows,
    /// The priority of each stored row (the sum tree's leaves).
    pub priorities: Vec<f64>,
    /// Metrics.
    pub rows: Vec<Row>,
    /// The row being accumulated.
    pub pending: Row,
}

/// Replay rows, struct of vectors.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Rows {
    /// `len × 61`.
    pub obs: Vec<f32>,
    /// `len × 61`.
    pub next_obs: Vec<f32>,
    /// `len`.
    pub actions: Vec<u32>,
    /// `len`.
    pub rewards: Vec<f32>,
    /// `len`.
    pub done: Vec<u8>,
    /// `len`.
    pub discounts: Vec<f32>,
    /// `len`.
    pub expert: Vec<u32>,
}

impl Rows {
    fn zeroed(rows: usize) -> Rows {
        Rows {
            obs: vec![0.0; rows * OBS],
            next_obs: vec![0.0; rows * OBS],
            actions: vec![0; rows],
            rewards: vec![0.0; rows],
            done: vec![0; rows],
            discounts: vec![0.0; rows],
            expert: vec![dqn::NO_EXPERT; rows],
        }
    }

    fn len(&self) -> usize {
        self.actions.len()
    }

    fn resize(&mut self, rows: usize) {
        self.obs.resize(rows * OBS, 0.0);
        self.next_obs.resize(rows * OBS, 0.0);
        self.actions.resize(rows, 0);
        self.rewards.resize(rows, 0.0);
        self.done.resize(rows, 0);
        self.discounts.resize(rows, 0.0);
        self.expert.resize(rows, dqn::NO_EXPERT);
    }

    fn store(&mut self) -> Store<'_> {
        Store {
            obs_dim: OBS,
            obs: &mut self.obs,
            actions: &mut self.actions,
            rewards: &mut self.rewards,
            next_obs: &mut self.next_obs,
            done: &mut self.done,
            discounts: &mut self.discounts,
            expert: &mut self.expert,
        }
    }
}

impl RunState {
    /// A fresh run: networks initialised, and for DQAAS the demonstration rows stored.
    pub fn new(config: &RunConfig, prepared: &Prepared) -> Result<RunState> {
        let keep = if config.algo == Algo::Dqaas {
            if prepared.demo.is_empty() {
                bail!("dqaas needs demonstrations (none in the training split)");
            }
            u32::try_from(prepared.demo.len())
                .map_err(|_| anyhow!("too many demonstration rows"))?
        } else {
            0
        };
        let settings = config.settings(keep)?;
        config.reward_weights()?;
        let z = settings.sizes();
        let mut params = vec![0.0; z.params];
        let mut target = vec![0.0; z.params];
        tp::init(&settings.shape, config.seed, &mut params, &mut target)
            .map_err(|e| anyhow!("{e}"))?;
        let mut state = RunState {
            config: config.clone(),
            keep,
            starts: prepared.starts.len() as u32,
            progress: Progress::start(config.seed, &settings),
            params,
            target,
            adam_m: vec![0.0; z.params],
            adam_v: vec![0.0; z.params],
            replay: Rows::default(),
            priorities: Vec::new(),
            rows: Vec::new(),
            pending: Row::default(),
        };
        if keep > 0 {
            let mut live = Live::new(&state, &settings);
            {
                let mut t = live.trainer(&settings, state.progress.clone())?;
                for r in &prepared.demo {
                    let tr = nstep::Transition {
                        stream: 0,
                        obs: &r.obs,
                        action: r.action,
                        reward: r.reward,
                        next_obs: &r.next_obs,
                        done: r.done,
                        discount: r.discount,
                        steps: 1,
                    };
                    t.push_demo(&tr, r.action).map_err(|e| anyhow!("{e}"))?;
                }
                state.progress = t.progress();
            }
            live.save_into(&mut state);
        }
        Ok(state)
    }

    /// Checks a loaded state against its own configuration.
    pub fn validate(&self) -> Result<Settings> {
        let s = self.config.settings(self.keep)?;
        self.config.reward_weights()?;
        let z = s.sizes();
        let len = self.progress.replay_len as usize;
        let ok = self.params.len() == z.params
            && self.target.len() == z.params
            && self.adam_m.len() == z.params
            && self.adam_v.len() == z.params
            && self.replay.len() == len
            && self.replay.obs.len() == len * OBS
            && self.replay.next_obs.len() == len * OBS
            && [
                self.replay.rewards.len(),
                self.replay.done.len(),
                self.replay.discounts.len(),
                self.replay.expert.len(),
                self.priorities.len(),
            ]
            .iter()
            .all(|&n| n == len)
            && len <= z.replay_rows
            && self.progress.explore.is_valid()
            && self.progress.sample.is_valid();
        if !ok {
            bail!("the run state does not fit its configuration (truncated or edited?)");
        }
        Ok(s)
    }

    /// Whether the run has done its steps.
    pub fn done(&self) -> bool {
        self.progress.steps >= self.config.steps
    }

    /// The Q-network file of the current parameters.
    pub fn qnet(&self) -> super::qnet::QNetFile {
        super::qnet::QNetFile {
            algo: self.config.algo.name().to_string(),
            steps: self.progress.steps,
            seed: self.config.seed,
            obs_version: super::qnet::OBS_VERSION,
            inputs: OBS as u16,
            hidden: self.config.hidden.clone(),
            outputs: tp::ACTIONS as u16,
            params: self.params.clone(),
            weights: self
                .config
                .weights
                .clone()
                .unwrap_or_else(|| vec![vec![0.0; FEATURES]; ATTACKERS]),
        }
    }

    /// Saves the state (atomically).
    pub fn save(&self, path: &std::path::Path) -> Result<()> {
        checkpoint::save(path, KIND, self)
    }

    /// Loads and validates a state.
    pub fn load(path: &std::path::Path) -> Result<RunState> {
        let s: RunState = checkpoint::load(path, KIND)?;
        s.validate()
            .with_context(|| format!("{} is not a usable pitch run", path.display()))?;
        Ok(s)
    }
}

/// The live, full-capacity memory of a run.
struct Live {
    params: Vec<f32>,
    target: Vec<f32>,
    adam_m: Vec<f32>,
    adam_v: Vec<f32>,
    work: Vec<f32>,
    replay: Rows,
    sum: Vec<f64>,
    min: Vec<f64>,
    ring_obs: Vec<f32>,
    ring_actions: Vec<u32>,
    ring_rewards: Vec<f32>,
    ring_cursors: Vec<u32>,
    batch: Rows,
    indices: Vec<u32>,
    weights: Vec<f32>,
    td: Vec<f32>,
    trace_slots: Vec<u32>,
    trace_positions: Vec<f32>,
}

/// The longest episode of the environment (its `max_steps`).
fn max_steps() -> usize {
    env::Config::DEFAULT.max_steps as usize
}

impl Live {
    fn new(s: &RunState, settings: &Settings) -> Live {
        let z = settings.sizes();
        let mut replay = s.replay.clone();
        replay.resize(z.replay_rows);
        let mut sum = vec![0.0; z.tree];
        let leaves = z.replay_rows.next_power_of_two();
        sum[leaves..leaves + s.priorities.len()].copy_from_slice(&s.priorities);
        Live {
            params: s.params.clone(),
            target: s.target.clone(),
            adam_m: s.adam_m.clone(),
            adam_v: s.adam_v.clone(),
            work: vec![0.0; z.work],
            replay,
            sum,
            min: vec![0.0; z.tree],
            ring_obs: vec![0.0; z.ring_obs],
            ring_actions: vec![0; z.ring_steps],
            ring_rewards: vec![0.0; z.ring_steps],
            ring_cursors: vec![0; z.ring_cursors],
            batch: Rows::zeroed(z.batch_rows),
            indices: vec![0; z.batch_rows],
            weights: vec![0.0; z.batch_rows],
            td: vec![0.0; z.batch_rows],
            trace_slots: if s.config.algo == Algo::Dqaas {
                vec![0; ATTACKERS * max_steps()]
            } else {
                Vec::new()
            },
            trace_positions: if s.config.algo == Algo::Dqaas {
                vec![0.0; ATTACKERS * 2 * max_steps()]
            } else {
                Vec::new()
            },
        }
    }

    fn trainer<'a>(&'a mut self, settings: &Settings, progress: Progress) -> Result<Trainer<'a>> {
        let memory = Memory {
            params: &mut self.params,
            target: &mut self.target,
            adam_m: &mut self.adam_m,
            adam_v: &mut self.adam_v,
            work: &mut self.work,
            replay: self.replay.store(),
            sum: &mut self.sum,
            min: &mut self.min,
            ring: nstep::Storage {
                obs: &mut self.ring_obs,
                actions: &mut self.ring_actions,
                rewards: &mut self.ring_rewards,
                cursors: &mut self.ring_cursors,
            },
            batch: self.batch.store(),
            indices: &mut self.indices,
            weights: &mut self.weights,
            td: &mut self.td,
            trace: (!self.trace_slots.is_empty()).then(|| tp::Trace {
                slots: &mut self.trace_slots,
                positions: &mut self.trace_positions,
                max_steps: max_steps(),
            }),
        };
        Trainer::new(*settings, progress, memory).map_err(|e| anyhow!("{e}"))
    }

    /// Copies the memory back into `s` (rows `0..replay_len` of the replay).
    fn save_into(&self, s: &mut RunState) {
        let len = s.progress.replay_len as usize;
        s.params.clone_from(&self.params);
        s.target.clone_from(&self.target);
        s.adam_m.clone_from(&self.adam_m);
        s.adam_v.clone_from(&self.adam_v);
        let r = &self.replay;
        s.replay = Rows {
            obs: r.obs[..len * OBS].to_vec(),
            next_obs: r.next_obs[..len * OBS].to_vec(),
            actions: r.actions[..len].to_vec(),
            rewards: r.rewards[..len].to_vec(),
            done: r.done[..len].to_vec(),
            discounts: r.discounts[..len].to_vec(),
            expert: r.expert[..len].to_vec(),
        };
        let leaves = self.replay.len().next_power_of_two();
        s.priorities = self.sum[leaves..leaves + len].to_vec();
    }
}

/// Hooks the driver calls.
pub trait Observer {
    /// After every episode.
    fn episode(&mut self, _state: &RunState) {}
    /// When a checkpoint is due (the state is between episodes); an error stops the run.
    fn checkpoint(&mut self, _state: &RunState) -> Result<()> {
        Ok(())
    }
}

/// Ignores everything.
pub struct Silent;
impl Observer for Silent {}

fn outcome_index(o: Option<Outcome>) -> usize {
    match o {
        Some(Outcome::Goal) => 0,
        Some(Outcome::Conceded) => 1,
        Some(Outcome::Lost) => 2,
        Some(Outcome::Offside) => 3,
        Some(Outcome::Out) => 4,
        _ => 5,
    }
}

/// Trains `state` until its steps are done, or until `until` steps if given (at the first
/// episode end from then on), calling the observer after every episode and at every
/// checkpoint (and once at the end). On an error (a NaN loss, say) the state is left as
/// at the last checkpoint, and the error says so.
pub fn drive(
    state: &mut RunState,
    prepared: &Prepared,
    until: Option<u64>,
    obs: &mut dyn Observer,
) -> Result<()> {
    let settings = state.validate()?;
    let w = state.config.reward_weights()?;
    if prepared.starts.len() != state.starts as usize {
        bail!(
            "the run started from {} demonstration frames, these demonstrations give {}: resume with the same --demos",
            state.starts,
            prepared.starts.len()
        );
    }
    let stop = until.map_or(state.config.steps, |u| u.min(state.config.steps));
    let mut env = env::Env::new(env::Config::DEFAULT).map_err(|e| anyhow!("{e}"))?;
    let every = state.config.checkpoint_every;
    while state.progress.steps < stop {
        let next_ckpt = (state.progress.steps / every + 1) * every;
        let mut live = Live::new(state, &settings);
        let mut shadow = state.clone();
        {
            let mut t = live.trainer(&settings, state.progress.clone())?;
            while shadow.progress.steps < next_ckpt.min(stop) {
                let e = shadow.progress.episodes;
                let seed = shadow.progress.episode_seed(e);
                let (start, index) = if prepared.starts.is_empty() {
                    (Start::Default, None)
                } else {
                    let i = Rng::stream(seed, 0, Purpose::SCRIPT)
                        .below(prepared.starts.len() as u32) as usize;
                    (Start::Frame(&prepared.starts[i], Some(1)), Some(i))
                };
                let ep = t.episode(&mut env, start, &w).map_err(|err| {
                    anyhow!(
                        "training stopped at step {} (episode {e}): {err}; the last checkpoint (step {}) was kept",
                        t.progress().steps,
                        state.progress.steps
                    )
                })?;
                if let (Some(i), Some(track)) = (index, index.and_then(|i| prepared.tracks.get(i)))
                {
                    supervise(&mut t, ep.steps as usize, track)
                        .with_context(|| format!("DTW supervision of episode {e} (start {i})"))?;
                }
                shadow.progress = t.progress();
                let p = &mut shadow.pending;
                p.window += 1;
                p.goals += u32::from(ep.outcome == Some(Outcome::Goal));
                p.shots += ep.shots;
                p.outcomes[outcome_index(ep.outcome)] += 1;
                p.basic_return += ep.basic_return;
                p.irl_return += ep.irl_return;
                p.length += ep.steps as f32;
                p.loss += ep.loss_sum;
                p.mean_q += ep.q_sum;
                p.extra += ep.extra_sum;
                let row_updates =
                    shadow.progress.updates - shadow.rows.last().map_or(0, |r| r.updates);
                let done_row = shadow.progress.steps / LOG_EVERY
                    > shadow.rows.last().map_or(0, |r| r.steps / LOG_EVERY)
                    || shadow.progress.steps >= state.config.steps;
                if done_row {
                    let n = p.window.max(1) as f32;
                    let u = row_updates.max(1) as f32;
                    let row = Row {
                        steps: shadow.progress.steps,
                        episodes: shadow.progress.episodes,
                        updates: shadow.progress.updates,
                        epsilon: ep.epsilon,
                        basic_return: p.basic_return / n,
                        irl_return: p.irl_return / n,
                        length: p.length / n,
                        loss: p.loss / u,
                        mean_q: p.mean_q / u,
                        extra: p.extra / u,
                        ..p.clone()
                    };
                    shadow.rows.push(row);
                    shadow.pending = Row::default();
                }
                obs.episode(&shadow);
            }
        }
        live.save_into(&mut shadow);
        *state = shadow;
        obs.checkpoint(state)?;
    }
    Ok(())
}

/// DQAAS's adaptive supervision of the episode just played (module docs).
fn supervise(t: &mut Trainer<'_>, steps: usize, track: &Track) -> Result<()> {
    let all = t
        .trace_positions(steps)
        .ok_or_else(|| anyhow!("no trace recorded"))?
        .to_vec();
    let mut agent = vec![0.0f32; 2 * steps];
    let mut out = vec![0u32; steps];
    for k in 0..ATTACKERS {
        for s in 0..steps {
            let at = (s * ATTACKERS + k) * 2;
            agent[2 * s..2 * s + 2].copy_from_slice(&all[at..at + 2]);
        }
        let mut scratch = vec![0.0f32; 2 * track.actions[k].len()];
        dqaas::aligned_actions(
            &agent,
            &track.positions[k],
            &track.actions[k],
            2,
            soccerlab_core::learn::dtw::Cost::Euclidean,
            &mut scratch,
            &mut out,
        )
        .map_err(|e| anyhow!("{e}"))?;
        t.supervise(k, &out).map_err(|e| anyhow!("{e}"))?;
    }
    Ok(())
}

/// `metrics.csv`.
pub fn metrics_csv(rows: &[Row]) -> String {
    let mut s = String::from(
        "steps,episodes,updates,epsilon,episodes_in_row,goals,shots,goal,conceded,lost,offside,out,truncated,basic_return,irl_return,length,loss,mean_q,supervised\n",
    );
    for r in rows {
        let o = r.outcomes;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            r.steps,
            r.episodes,
            r.updates,
            r.epsilon,
            r.window,
            r.goals,
            r.shots,
            o[0],
            o[1],
            o[2],
            o[3],
            o[4],
            o[5],
            r.basic_return,
            r.irl_return,
            r.length,
            r.loss,
            r.mean_q,
            r.extra
        ));
    }
    s
}

/// Prepares what `config` needs from `set` (starts; DQAAS's rows).
pub fn prepare(set: &DemoSet, config: &RunConfig) -> Result<Prepared> {
    check_demos(set)?;
    let starts = train_starts(set);
    if starts.is_empty() {
        bail!("the demonstration set has no training-split sequences");
    }
    let (demo, tracks) = if config.algo == Algo::Dqaas {
        (
            demo_rows(set, config.gamma, config.n_step)?,
            train_tracks(set),
        )
    } else {
        (Vec::new(), Vec::new())
    };
    Ok(Prepared {
        starts,
        tracks,
        demo,
    })
}

#[cfg(test)]
pub(crate) mod tests_support {
    use super::*;

    /// A tiny configuration that trains in well under a second.
    pub(crate) fn tiny(algo: Algo, steps: u64) -> RunConfig {
        RunConfig {
            hidden: vec![16],
            batch: 16,
            warmup: 64,
            epsilon_steps: 200,
            target_every: 100,
            update_every: 2,
            capacity: 2_000,
            n_step: 4,
            lr: 1e-3,
            checkpoint_every: 150,
            ..RunConfig::paper(algo, steps, 3)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::tests_support::*;
    use super::*;

    fn bytes(s: &RunState) -> Vec<u8> {
        checkpoint::encode(KIND, s).unwrap()
    }

    #[test]
    fn a_run_stopped_and_resumed_is_the_uninterrupted_run_bit_for_bit() {
        let cfg = tiny(Algo::Ddqn, 600);
        let prep = Prepared::default();
        let mut whole = RunState::new(&cfg, &prep).unwrap();
        drive(&mut whole, &prep, None, &mut Silent).unwrap();
        assert!(whole.progress.steps >= 600 && whole.progress.updates > 100);
        let mut part = RunState::new(&cfg, &prep).unwrap();
        drive(&mut part, &prep, Some(250), &mut Silent).unwrap();
        assert!(part.progress.steps >= 250 && part.progress.steps < 600);
        // Through the file format, as a killed run would.
        let b = bytes(&part);
        let mut resumed: RunState = checkpoint::decode(&b, KIND, "part").unwrap();
        drive(&mut resumed, &prep, None, &mut Silent).unwrap();
        assert_eq!(bytes(&resumed), bytes(&whole));
        // And the training did something: the parameters moved.
        let fresh = RunState::new(&cfg, &prep).unwrap();
        assert_ne!(fresh.params, whole.params);
    }

    #[test]
    fn checkpoints_come_at_episode_ends_past_each_period() {
        struct Count(Vec<u64>);
        impl Observer for Count {
            fn checkpoint(&mut self, s: &RunState) -> Result<()> {
                self.0.push(s.progress.steps);
                Ok(())
            }
        }
        let cfg = tiny(Algo::Ddqn, 400);
        let prep = Prepared::default();
        let mut s = RunState::new(&cfg, &prep).unwrap();
        let mut c = Count(vec![]);
        drive(&mut s, &prep, None, &mut c).unwrap();
        assert!(c.0.len() >= 3, "{:?}", c.0);
        for (i, &st) in c.0.iter().enumerate() {
            let due = ((i as u64 + 1) * 150).min(400);
            assert!(st >= due && st < due + 101, "{:?}", c.0);
        }
    }

    #[test]
    fn bad_configurations_are_refused_with_a_message() {
        let prep = Prepared::default();
        let e = RunState::new(&tiny(Algo::DdqnIrl, 10), &prep).unwrap_err();
        assert!(format!("{e}").contains("--weights"), "{e}");
        let mut c = tiny(Algo::DdqnIrl, 10);
        c.weights = Some(vec![vec![0.0; 26]; 3]);
        assert!(RunState::new(&c, &prep).is_err());
        let mut c = tiny(Algo::Ddqn, 10);
        c.batch = 5_000; // above the capacity
        assert!(RunState::new(&c, &prep).is_err());
        let e = RunState::new(&tiny(Algo::Dqaas, 10), &prep).unwrap_err();
        assert!(format!("{e}").contains("demonstrations"), "{e}");
    }

    #[test]
    fn a_truncated_state_is_refused() {
        let cfg = tiny(Algo::Ddqn, 200);
        let prep = Prepared::default();
        let mut s = RunState::new(&cfg, &prep).unwrap();
        drive(&mut s, &prep, None, &mut Silent).unwrap();
        s.priorities.pop();
        assert!(s.validate().is_err());
    }
}

#[cfg(test)]
mod dqaas_tests {
    use super::tests_support::*;
    use super::*;

    #[test]
    fn dqaas_keeps_the_demonstrations_and_supervises_them() {
        let set = crate::pitch::irl::tests_support::tiny_set();
        let cfg = tiny(Algo::Dqaas, 300);
        let prep = prepare(&set, &cfg).unwrap();
        // 5 training sequences x 5 steps x 4 attackers.
        assert_eq!(prep.demo.len(), 100);
        assert_eq!(prep.starts.len(), 5);
        let mut s = RunState::new(&cfg, &prep).unwrap();
        assert_eq!((s.keep, s.progress.replay_len), (100, 100));
        assert_eq!(s.replay.expert[..4], [5, 5, 5, 5]);
        drive(&mut s, &prep, None, &mut Silent).unwrap();
        // The demonstrations are still there, and the supervised term was paid.
        assert_eq!(
            s.replay.expert[..100],
            prep.demo.iter().map(|r| r.action).collect::<Vec<_>>()[..]
        );
        // Every agent transition got its DTW-aligned demonstration action.
        let len = s.progress.replay_len as usize;
        assert!(len > 100 && s.replay.expert[100..len].iter().all(|&e| e < 12));
        assert!(s.rows.iter().any(|r| r.extra > 0.0));
        // The shot step terminates with the shot and goal reward.
        // (one 1-step row per attacker and sequence: the shot step itself).
        let shots = prep
            .demo
            .iter()
            .filter(|r| r.done && r.reward == 11.0)
            .count();
        assert_eq!(shots, 4 * 5);
        // n = 4 over 5 steps: step 0 leaves with a bootstrap, steps 1..5 at the end.
        assert_eq!(prep.demo.iter().filter(|r| !r.done).count(), 4 * 5);
    }
}

#[cfg(test)]
mod dqaas_resume_tests {
    use super::tests_support::*;
    use super::*;

    #[test]
    fn a_dqaas_run_from_demonstrations_resumes_bit_for_bit() {
        let set = crate::pitch::irl::tests_support::tiny_set();
        let cfg = tiny(Algo::Dqaas, 400);
        let prep = prepare(&set, &cfg).unwrap();
        let mut whole = RunState::new(&cfg, &prep).unwrap();
        drive(&mut whole, &prep, None, &mut Silent).unwrap();
        let mut part = RunState::new(&cfg, &prep).unwrap();
        drive(&mut part, &prep, Some(160), &mut Silent).unwrap();
        assert!(part.progress.steps < 400);
        let b = checkpoint::encode(KIND, &part).unwrap();
        let mut resumed: RunState = checkpoint::decode(&b, KIND, "part").unwrap();
        // Resuming with other demonstrations is refused.
        assert!(
            drive(
                &mut resumed.clone(),
                &Prepared::default(),
                None,
                &mut Silent
            )
            .is_err()
        );
        drive(&mut resumed, &prep, None, &mut Silent).unwrap();
        assert_eq!(
            checkpoint::encode(KIND, &resumed).unwrap(),
            checkpoint::encode(KIND, &whole).unwrap()
        );
    }
}
