//! DDQN on the 4-vs-8 pitch (`reference/pitch-irl.md` §9–10): ε-greedy acting, n-step
//! transitions into prioritized replay, Double DQN updates, the reward `R_basic + w_k · φ_k`
//! per attacker (plain DDQN: `w = 0`; DDQN_IRL: the projection method's `w*`), and DQAAS's
//! supervision (demonstrations kept in the replay with their expert actions, the
//! cross-entropy term and the L2 regulariser of [`crate::learn::dqaas`]). Everything runs
//! over caller storage ([`Memory`], sized by [`Settings::sizes`]); nothing allocates.
//!
//! # One network for the four attackers
//!
//! One Q-network `61 → 256 → 256 → 12` acts for all four attackers; the observation already
//! carries the controlled player's one-hot (values 50–60, [`crate::pitch::env`]), so the
//! network can tell the assister, the shooter and the two others apart. Why one and not
//! four: every environment step gives four transitions to one learner instead of one to
//! each of four, so at the same step budget each update's batch is drawn from four times
//! the data, and the cost per environment step is one update instead of four (an update at
//! batch 500 costs far more than a step of the environment). The four attackers play
//! together against a common defence, and the paper's per-attacker numbers (the reward
//! weights of Tables 6–7, the KL divergences) do not need separate networks: the reward
//! stays per attacker, `r_k = R_basic,k + w_k · φ_k(s_t)`, each attacker's transitions
//! carry its own reward (n-step stream `k`), and the IRL loop keeps one projection and one
//! `w_k` per attacker.
//!
//! # One environment step
//!
//! ```text
//! ε = epsilon.at(steps)
//! for k in 0..4:  q_k = Q(obs_k) (mlp::forward_one);  a_k = epsilon_greedy(q_k, ε, explore)
//! φ = features::extract_all(positions(s_t))
//! env.step(a) → R_basic (4 rewards), status
//! for k in 0..4:  r_k = R_basic,k + irl::reward(w_k, φ_k)       (the state the action is taken in)
//!                 n-step push on stream k (terminated / truncated / running)
//!                 every completed transition → replay.push() slot, expert = NO_EXPERT
//! steps += 1
//! if steps ≥ warmup and steps % update_every == 0 and the replay holds ≥ batch:
//!     β = beta.at(steps); sample(batch, β, sample); gather; DDQN update (+ supervision); priorities
//! if steps % target_every == 0: target ← online
//! ```
//!
//! Counting: a *step* is one environment step (four attackers' transitions); warm-up,
//! ε, β, the target period and the update period are in steps, as §9's "2,000 steps" and
//! "10,000 steps" are read here. The paper does not give the update frequency; the
//! default is one update every 4 steps (Stable-Baselines3's and Dopamine's DQN default).
//!
//! # Determinism and resume
//!
//! Every random draw comes from two streams of the run seed: `explore`
//! (`Purpose::EXPLORE`, ε-greedy) and `sample` (stream 1, `Purpose::EXPLORE`, replay
//! sampling); episode `e` is seeded `Rng::derive_seed(seed, e)` and starts from the
//! caller's frame. There are no threads in here; the arithmetic is the learner's (fixed
//! order). A run stops and resumes **between episodes**: the n-step rings are then empty
//! and the environment is reset from the next episode's seed, so a [`Progress`] and the
//! [`Memory`] contents (networks, moments, replay rows and priority leaves) are the whole
//! state, and a resumed run is bit for bit the uninterrupted one.

use crate::env::{Env as _, StepError};
use crate::learn::adam::{self, Adam};
use crate::learn::dqaas::Supervision;
use crate::learn::dqn::{self, Learner, Linear, NO_EXPERT, NoExtra, Store};
use crate::learn::irl;
use crate::learn::nstep::{self, End, NStep};
use crate::learn::replay::{self, Prioritized};
use crate::pitch::env::{OBS_LEN, Outcome, ResetError};
use crate::pitch::features::{self, Discounted, Expectations, FEATURES};
use crate::pitch::{self, ATTACKERS, Positions};
use crate::policy::mlp::{self, Shape};
use crate::rng::{Purpose, Rng};
use core::fmt;

/// Observation values per attacker.
pub const OBS: usize = OBS_LEN;
/// Actions per attacker.
pub const ACTIONS: usize = 12;

/// Reward weights per attacker (`w_k`, one per Table 1 feature).
pub type Weights = [[f32; FEATURES]; ATTACKERS];

/// No learned reward: plain DDQN.
pub const NO_WEIGHTS: Weights = [[0.0; FEATURES]; ATTACKERS];

/// Each attacker's weights scaled to unit L2 norm (a zero row stays zero): the reward
/// `w·φ` of the projection method's setting `‖w‖₂ ≤ 1` (`reference/pitch-irl.md` §8). The raw
/// `w = μ_E − μ̄` has the scale of the discounted feature sums (tens), which would swamp the
/// basic reward; the direction, which is all the projection fixes, is kept. The norm is
/// summed in `f64` in index order, each weight divided by it in `f64` and rounded once.
pub fn unit_weights(w: &Weights) -> Weights {
    let mut out = NO_WEIGHTS;
    for (o, row) in out.iter_mut().zip(w) {
        let mut sq = 0.0f64;
        for &v in row {
            sq += v as f64 * v as f64;
        }
        let n = crate::math::sqrt_f64(sq);
        if n > 0.0 {
            for (x, &v) in o.iter_mut().zip(row) {
                *x = (v as f64 / n) as f32;
            }
        }
    }
    out
}

/// The run's hyperparameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    /// The Q-network (61 inputs, 12 outputs).
    pub shape: Shape,
    /// The learner (Double DQN, Huber, lr, batch, L2).
    pub dqn: dqn::Config,
    /// Discount of the n-step returns.
    pub gamma: f32,
    /// n of the n-step returns.
    pub n_step: u32,
    /// Steps before the first update.
    pub warmup: u64,
    /// ε-greedy schedule over steps.
    pub epsilon: Linear,
    /// Steps between target syncs.
    pub target_every: u64,
    /// Steps between updates.
    pub update_every: u64,
    /// Priority exponent and offsets.
    pub replay: replay::Config,
    /// Importance-sampling exponent β over steps.
    pub beta: Linear,
    /// Replay rows.
    pub capacity: u32,
    /// Rows kept for demonstrations (never overwritten; 0 for none).
    pub keep: u32,
    /// λ₁ of DQAAS's supervised term (0: off).
    pub supervision: f32,
}

impl Settings {
    /// §9's DDQN for a run of `steps` steps: 61 → 256 → 256 → 12, batch 500, γ 0.99, lr
    /// 2.5e-4, n = 16, warm-up 2,000, ε 1 → 0.02 over 10,000, target every 10,000; update
    /// every 4 steps, Schaul's α = 0.6 with β 0.4 → 1 over the run, 100,000 replay rows.
    pub fn paper(steps: u64) -> Settings {
        let d = dqn::PAPER;
        Settings {
            shape: match Shape::new(OBS as u16, &[d.hidden, d.hidden], ACTIONS as u16) {
                Ok(s) => s,
                Err(_) => unreachable!(),
            },
            dqn: dqn::Config::PAPER,
            gamma: d.gamma,
            n_step: d.n_step,
            warmup: d.warmup,
            epsilon: d.epsilon,
            target_every: d.target_every,
            update_every: 4,
            replay: replay::Config::SCHAUL,
            beta: Linear {
                start: 0.4,
                end: 1.0,
                steps,
            },
            capacity: 100_000,
            keep: 0,
            supervision: 0.0,
        }
    }

    /// The lengths of every slice of [`Memory`].
    pub fn sizes(&self) -> Sizes {
        let cap = self.capacity as usize;
        let b = self.dqn.batch as usize;
        let ring = nstep::Config {
            n: self.n_step,
            gamma: self.gamma,
            obs_dim: OBS as u32,
            streams: ATTACKERS as u32,
        };
        Sizes {
            params: self.shape.param_count(),
            work: dqn::workspace_len(&self.shape, b),
            replay_rows: cap,
            tree: replay::tree_len(cap),
            ring_obs: ring.obs_len(),
            ring_steps: ring.steps_len(),
            ring_cursors: ring.cursors_len(),
            batch_rows: b,
        }
    }

    fn nstep(&self) -> nstep::Config {
        nstep::Config {
            n: self.n_step,
            gamma: self.gamma,
            obs_dim: OBS as u32,
            streams: ATTACKERS as u32,
        }
    }

    /// Checks what the parts do not check themselves.
    pub fn validate(&self) -> Result<(), Error> {
        self.shape.validate().map_err(Error::Shape)?;
        let ok = self.shape.inputs as usize == OBS
            && self.shape.outputs as usize == ACTIONS
            && self.update_every >= 1
            && self.target_every >= 1
            && self.dqn.batch >= 1
            && self.capacity >= self.dqn.batch
            && self.keep < self.capacity
            && self.supervision.is_finite()
            && self.supervision >= 0.0
            && self.gamma.is_finite();
        if !ok {
            return Err(Error::Settings);
        }
        self.replay.validate().map_err(Error::Replay)?;
        self.nstep().validate().map_err(Error::NStep)
    }
}

/// Values of each slice of [`Memory`] ([`Settings::sizes`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sizes {
    /// `params`, `target`, `adam_m`, `adam_v`.
    pub params: usize,
    /// `work`.
    pub work: usize,
    /// Replay rows (each `OBS` values of `obs` and of `next_obs`, one of the rest).
    pub replay_rows: usize,
    /// `sum` and `min`.
    pub tree: usize,
    /// The n-step ring's observations.
    pub ring_obs: usize,
    /// The n-step ring's actions and rewards.
    pub ring_steps: usize,
    /// The n-step ring's cursors.
    pub ring_cursors: usize,
    /// Batch rows (the gathered batch, indices, weights, TD errors).
    pub batch_rows: usize,
}

/// The caller's storage.
#[derive(Debug)]
pub struct Memory<'a> {
    /// Online parameters.
    pub params: &'a mut [f32],
    /// Target parameters.
    pub target: &'a mut [f32],
    /// Adam's first moments.
    pub adam_m: &'a mut [f32],
    /// Adam's second moments.
    pub adam_v: &'a mut [f32],
    /// The learner's workspace.
    pub work: &'a mut [f32],
    /// The replay rows.
    pub replay: Store<'a>,
    /// The sum tree (its leaves are the priorities a checkpoint saves).
    pub sum: &'a mut [f64],
    /// The min tree.
    pub min: &'a mut [f64],
    /// The n-step rings (empty between episodes).
    pub ring: nstep::Storage<'a>,
    /// The gathered batch.
    pub batch: Store<'a>,
    /// Sampled slots.
    pub indices: &'a mut [u32],
    /// Importance weights.
    pub weights: &'a mut [f32],
    /// New TD errors.
    pub td: &'a mut [f32],
    /// Where the last episode's transitions went, for DQAAS's DTW supervision (`None`:
    /// not recorded).
    pub trace: Option<Trace<'a>>,
}

/// The last episode's record (each slice sized for episodes of up to `max_steps` steps).
#[derive(Debug)]
pub struct Trace<'a> {
    /// `ATTACKERS × max_steps`: the replay row of attacker `k`'s step `t` at
    /// `k·max_steps + t`.
    pub slots: &'a mut [u32],
    /// `max_steps × ATTACKERS × 2`: attacker `k`'s position (GRF units) before step `t` at
    /// `(t·ATTACKERS + k)·2`.
    pub positions: &'a mut [f32],
    /// The longest episode recorded.
    pub max_steps: usize,
}

/// The scalar state of a run between episodes (with the [`Memory`] contents, the whole of
/// it).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Progress {
    /// The run seed.
    pub seed: u64,
    /// Environment steps.
    pub steps: u64,
    /// Episodes finished.
    pub episodes: u64,
    /// Learner updates.
    pub updates: u64,
    /// ε-greedy stream.
    pub explore: Rng,
    /// Replay sampling stream.
    pub sample: Rng,
    /// Replay rows stored.
    pub replay_len: u32,
    /// The replay's next overwritten row.
    pub replay_next: u32,
    /// The replay's largest priority.
    pub max_priority: f64,
    /// Adam's step count and bias corrections.
    pub adam_step: u64,
    /// β₁ᵗ.
    pub adam_beta1_t: f64,
    /// β₂ᵗ.
    pub adam_beta2_t: f64,
}

impl Progress {
    /// A fresh run seeded `seed` for `settings` (the replay's next row is `keep`).
    pub fn start(seed: u64, settings: &Settings) -> Progress {
        Progress {
            seed,
            steps: 0,
            episodes: 0,
            updates: 0,
            explore: Rng::stream(seed, 0, Purpose::EXPLORE),
            sample: Rng::stream(seed, 1, Purpose::EXPLORE),
            replay_len: 0,
            replay_next: settings.keep,
            max_priority: 1.0,
            adam_step: 0,
            adam_beta1_t: 1.0,
            adam_beta2_t: 1.0,
        }
    }

    /// The seed of episode `e`.
    pub fn episode_seed(&self, e: u64) -> u64 {
        Rng::derive_seed(self.seed, e)
    }
}

/// The initial networks of a run seeded `seed`: PyTorch's default initialisation from
/// stream `(seed, 0, INIT)`, the target a copy.
pub fn init(shape: &Shape, seed: u64, params: &mut [f32], target: &mut [f32]) -> Result<(), Error> {
    mlp::init(shape, params, &mut Rng::stream(seed, 0, Purpose::INIT)).map_err(Error::Shape)?;
    dqn::sync_target(params, target).map_err(Error::Dqn)
}

/// Why training stopped (the state of the failed episode is not a resumable one: resume
/// from the last saved [`Progress`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// The settings do not fit together (shape 61 → … → 12, capacity ≥ batch > 0, keep <
    /// capacity, update and target periods ≥ 1, λ₁ ≥ 0).
    Settings,
    /// The network shape.
    Shape(mlp::Error),
    /// A slice of [`Memory`] has the wrong length.
    Memory(&'static str),
    /// The learner refused a batch or diverged (e.g. a NaN loss: [`dqn::Error::NonFinite`]).
    Dqn(dqn::Error),
    /// The replay.
    Replay(replay::Error),
    /// The n-step rings.
    NStep(nstep::Error),
    /// The supervision.
    Supervision,
    /// The environment refused a step.
    Step(StepError),
    /// The environment refused a start frame.
    Reset(ResetError),
    /// A demonstration row was pushed after the kept rows are full, or after training began.
    Demo,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Settings => f.write_str(
                "pitch DDQN settings: the network must be 61 -> ... -> 12, capacity >= batch >= 1, keep < capacity, periods >= 1, lambda1 >= 0",
            ),
            Error::Shape(e) => write!(f, "network: {e}"),
            Error::Memory(what) => write!(f, "storage {what} has the wrong length"),
            Error::Dqn(e) => write!(f, "DDQN update: {e}"),
            Error::Replay(e) => write!(f, "replay: {e}"),
            Error::NStep(e) => write!(f, "n-step: {e}"),
            Error::Supervision => f.write_str("DQAAS supervision refused the batch"),
            Error::Step(e) => write!(f, "environment: {e}"),
            Error::Reset(e) => write!(f, "start frame: {e}"),
            Error::Demo => f.write_str("demonstration rows go first, within the kept rows"),
        }
    }
}

/// Where an episode starts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start<'p> {
    /// The environment's configured start ([`crate::Env::reset`]).
    Default,
    /// A frame (a demonstration's reception) and its holder (`None`: nearest the ball).
    Frame(&'p Positions, Option<usize>),
}

/// Resets `env` for an episode seeded `seed` from `start`.
pub fn reset(env: &mut pitch::Env, seed: u64, start: Start<'_>) -> Result<(), Error> {
    match start {
        Start::Default => {
            env.reset(seed);
            Ok(())
        }
        Start::Frame(p, holder) => env.reset_to(seed, p, holder).map_err(Error::Reset),
    }
}

/// What one training episode did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Episode {
    /// Its steps.
    pub steps: u32,
    /// How it ended.
    pub outcome: Option<Outcome>,
    /// Σ over steps of the basic reward, averaged over the four attackers.
    pub basic_return: f32,
    /// Σ over steps of the learned term `w_k · φ_k`, averaged over the attackers.
    pub irl_return: f32,
    /// Updates taken during it.
    pub updates: u32,
    /// Sum of the updates' losses.
    pub loss_sum: f32,
    /// Sum of the updates' mean `Q(s, a)`.
    pub q_sum: f32,
    /// Sum of the updates' supervised terms.
    pub extra_sum: f32,
    /// ε at its last step.
    pub epsilon: f32,
    /// Shots taken.
    pub shots: u32,
}

/// A training run over caller storage (module docs).
#[derive(Debug)]
pub struct Trainer<'a> {
    settings: Settings,
    progress: Progress,
    learner: Learner<'a>,
    params: &'a mut [f32],
    target: &'a mut [f32],
    per: Prioritized<'a>,
    nstep: NStep<'a>,
    replay: Store<'a>,
    batch: Store<'a>,
    indices: &'a mut [u32],
    weights: &'a mut [f32],
    td: &'a mut [f32],
    trace: Option<Trace<'a>>,
}

fn check(what: &'static str, needed: usize, got: usize) -> Result<(), Error> {
    if needed == got {
        Ok(())
    } else {
        Err(Error::Memory(what))
    }
}

impl<'a> Trainer<'a> {
    /// A run continuing from `progress` over `memory` (a fresh run: [`Progress::start`], the
    /// networks from [`init`], everything else zero).
    pub fn new(
        settings: Settings,
        progress: Progress,
        memory: Memory<'a>,
    ) -> Result<Trainer<'a>, Error> {
        settings.validate()?;
        let z = settings.sizes();
        let Memory {
            params,
            target,
            adam_m,
            adam_v,
            work,
            replay,
            sum,
            min,
            ring,
            batch,
            indices,
            weights,
            td,
            trace,
        } = memory;
        if let Some(t) = &trace {
            check("trace slots", ATTACKERS * t.max_steps, t.slots.len())?;
            check(
                "trace positions",
                ATTACKERS * 2 * t.max_steps,
                t.positions.len(),
            )?;
        }
        check("params", z.params, params.len())?;
        check("target", z.params, target.len())?;
        check("adam_m", z.params, adam_m.len())?;
        check("adam_v", z.params, adam_v.len())?;
        check("replay", z.replay_rows, replay.capacity())?;
        check("batch", z.batch_rows, batch.capacity())?;
        check("indices", z.batch_rows, indices.len())?;
        check("weights", z.batch_rows, weights.len())?;
        check("td", z.batch_rows, td.len())?;
        for (what, s) in [("replay", &replay), ("batch", &batch)] {
            s.validate().map_err(|_| Error::Memory(what))?;
            check(what, OBS, s.obs_dim)?;
        }
        let adam = Adam::resume(
            adam::Config::TORCH,
            adam::State {
                step: progress.adam_step,
                beta1_t: progress.adam_beta1_t,
                beta2_t: progress.adam_beta2_t,
            },
            adam_m,
            adam_v,
        )
        .map_err(|_| Error::Memory("adam moments"))?;
        let learner = Learner::new(settings.dqn, settings.shape, adam, work).map_err(Error::Dqn)?;
        let per = Prioritized::resume(
            settings.replay,
            z.replay_rows,
            settings.keep as usize,
            replay::State {
                len: progress.replay_len,
                next: progress.replay_next,
                max_priority: progress.max_priority,
            },
            sum,
            min,
        )
        .map_err(Error::Replay)?;
        // Between episodes the rings are empty.
        let nstep = NStep::new(settings.nstep(), ring).map_err(Error::NStep)?;
        Ok(Trainer {
            settings,
            progress,
            learner,
            params,
            target,
            per,
            nstep,
            replay,
            batch,
            indices,
            weights,
            td,
            trace,
        })
    }

    /// The settings.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// The state to save with the memory (valid between episodes, which is whenever a
    /// method has returned).
    pub fn progress(&self) -> Progress {
        let r = self.per.state();
        let a = self.learner.adam().state();
        Progress {
            replay_len: r.len,
            replay_next: r.next,
            max_priority: r.max_priority,
            adam_step: a.step,
            adam_beta1_t: a.beta1_t,
            adam_beta2_t: a.beta2_t,
            ..self.progress.clone()
        }
    }

    /// The online parameters.
    pub fn params(&self) -> &[f32] {
        self.params
    }

    /// Replay rows stored.
    pub fn replay_len(&self) -> usize {
        self.per.len()
    }

    /// Stores one demonstration transition with its expert action (DQAAS: the kept rows,
    /// filled before any training step).
    pub fn push_demo(&mut self, t: &nstep::Transition<'_>, expert: u32) -> Result<(), Error> {
        if self.per.len() >= self.settings.keep as usize || self.progress.steps > 0 {
            return Err(Error::Demo);
        }
        let slot = self.per.push();
        self.replay.write(slot, t, expert).map_err(Error::Dqn)
    }

    /// The last episode's trace (if recorded): the attackers' positions before each step,
    /// `steps × ATTACKERS × 2` values (the [`Trace`] layout).
    pub fn trace_positions(&self, steps: usize) -> Option<&[f32]> {
        let t = self.trace.as_ref()?;
        t.positions.get(..steps * ATTACKERS * 2)
    }

    /// DQAAS's adaptive supervision of the last episode: `expert[t]` becomes the expert
    /// action of attacker `k`'s transition of step `t` (`expert.len()` = the episode's
    /// steps; e.g. [`crate::learn::dqaas::aligned_actions`] against a demonstration).
    pub fn supervise(&mut self, k: usize, expert: &[u32]) -> Result<(), Error> {
        let Some(t) = &self.trace else {
            return Err(Error::Memory("trace (not recorded)"));
        };
        if k >= ATTACKERS || expert.len() > t.max_steps {
            return Err(Error::Memory("supervision"));
        }
        if expert.iter().any(|&a| a as usize >= ACTIONS) {
            return Err(Error::Supervision);
        }
        for (i, &a) in expert.iter().enumerate() {
            let slot = t.slots[k * t.max_steps + i] as usize;
            if slot >= self.replay.capacity() {
                return Err(Error::Memory("trace slots"));
            }
            self.replay.expert[slot] = a;
        }
        Ok(())
    }

    /// Plays one episode from `start` with reward weights `w`, learning as it goes (module
    /// docs). On error the run must resume from its last saved progress.
    pub fn episode(
        &mut self,
        env: &mut pitch::Env,
        start: Start<'_>,
        w: &Weights,
    ) -> Result<Episode, Error> {
        let seed = self.progress.episode_seed(self.progress.episodes);
        if let Some(t) = &self.trace
            && t.max_steps < env.config().max_steps as usize
        {
            return Err(Error::Memory("trace (shorter than the episodes)"));
        }
        reset(env, seed, start)?;
        let s = self.settings;
        let mut emitted = [0usize; ATTACKERS];
        let mut ep = Episode::default();
        let mut obs = [[0.0f32; OBS]; ATTACKERS];
        let mut next = [[0.0f32; OBS]; ATTACKERS];
        for (k, o) in obs.iter_mut().enumerate() {
            env.observe(k, o)
                .map_err(|_| Error::Memory("observation"))?;
        }
        let mut q = [0.0f32; ACTIONS];
        let mut r = [0.0f32; ATTACKERS];
        let mut phi = [[0.0f32; FEATURES]; ATTACKERS];
        loop {
            let eps = s.epsilon.at(self.progress.steps);
            ep.epsilon = eps;
            let mut actions = [0u32; ATTACKERS];
            for (a, o) in actions.iter_mut().zip(&obs) {
                mlp::forward_one(&s.shape, self.params, o, &mut q).map_err(Error::Shape)?;
                *a = dqn::epsilon_greedy(&q, eps, &mut self.progress.explore);
            }
            let pos = env.positions();
            features::extract_all(&pos, &mut phi);
            if let Some(tr) = self.trace.as_mut() {
                let at = ep.steps as usize * ATTACKERS * 2;
                for (k, a) in pos.attackers.iter().enumerate() {
                    tr.positions[at + 2 * k..at + 2 * k + 2].copy_from_slice(a);
                }
            }
            let status = env.step(&actions, &mut r).map_err(Error::Step)?;
            if env.events().shot.is_some() {
                ep.shots += 1;
            }
            let end = if status.terminated {
                End::Terminated
            } else if status.truncated {
                End::Truncated
            } else {
                End::Running
            };
            let (mut basic, mut learned) = (0.0f32, 0.0f32);
            for k in 0..ATTACKERS {
                env.observe(k, &mut next[k])
                    .map_err(|_| Error::Memory("observation"))?;
                let extra = irl::reward(&w[k], &phi[k]);
                basic += r[k];
                learned += extra;
                let (per, replay) = (&mut self.per, &mut self.replay);
                let mut trace = self.trace.as_mut();
                let count = &mut emitted[k];
                let mut failed = None;
                self.nstep
                    .push(
                        k as u32,
                        &obs[k],
                        actions[k],
                        r[k] + extra,
                        &next[k],
                        end,
                        |t| {
                            let slot = per.push();
                            if let Err(e) = replay.write(slot, &t, NO_EXPERT) {
                                failed = Some(e);
                            }
                            if let Some(tr) = trace.as_mut() {
                                tr.slots[k * tr.max_steps + *count] = slot;
                            }
                            *count += 1;
                        },
                    )
                    .map_err(Error::NStep)?;
                if let Some(e) = failed {
                    return Err(Error::Dqn(e));
                }
            }
            ep.basic_return += basic / ATTACKERS as f32;
            ep.irl_return += learned / ATTACKERS as f32;
            ep.steps += 1;
            self.progress.steps += 1;
            let t = self.progress.steps;
            if t >= s.warmup
                && t.is_multiple_of(s.update_every)
                && self.per.len() >= s.dqn.batch as usize
            {
                let st = self.update()?;
                ep.updates += 1;
                ep.loss_sum += st.loss;
                ep.q_sum += st.mean_q;
                ep.extra_sum += st.extra_loss;
            }
            if t.is_multiple_of(s.target_every) {
                dqn::sync_target(self.params, self.target).map_err(Error::Dqn)?;
            }
            if status.done() {
                ep.outcome = env.outcome();
                break;
            }
            obs = next;
        }
        self.progress.episodes += 1;
        Ok(ep)
    }

    /// One update from a prioritized batch.
    fn update(&mut self) -> Result<dqn::Stats, Error> {
        let s = self.settings;
        let b = s.dqn.batch as usize;
        let beta = s.beta.at(self.progress.steps);
        let (idx, wts, td) = (
            &mut self.indices[..b],
            &mut self.weights[..b],
            &mut self.td[..b],
        );
        self.per
            .sample(&mut self.progress.sample, beta, idx, wts)
            .map_err(Error::Replay)?;
        self.replay
            .gather(idx, &mut self.batch)
            .map_err(Error::Dqn)?;
        let view = self.batch.batch(b);
        let stats = if s.supervision > 0.0 {
            let mut sup = Supervision::new(s.supervision, ACTIONS, &self.batch.expert[..b])
                .map_err(|_| Error::Supervision)?;
            self.learner
                .update(self.params, self.target, &view, wts, td, &mut sup)
        } else {
            self.learner
                .update(self.params, self.target, &view, wts, td, &mut NoExtra)
        }
        .map_err(Error::Dqn)?;
        self.per.update(idx, td).map_err(Error::Replay)?;
        self.progress.updates += 1;
        Ok(stats)
    }
}

/// The greedy actions of the four attackers under the Q-network `params` (first index on
/// ties), from their observations of `env`.
pub fn greedy_actions(
    shape: &Shape,
    params: &[f32],
    env: &pitch::Env,
) -> Result<[u32; ATTACKERS], Error> {
    let mut obs = [0.0f32; OBS];
    let mut q = [0.0f32; ACTIONS];
    let mut a = [0u32; ATTACKERS];
    for (k, a) in a.iter_mut().enumerate() {
        env.observe(k, &mut obs)
            .map_err(|_| Error::Memory("observation"))?;
        mlp::forward_one(shape, params, &obs, &mut q).map_err(Error::Shape)?;
        *a = dqn::greedy(&q);
    }
    Ok(a)
}

/// Plays one episode of `env` (already reset) with `act` choosing the four actions, and
/// returns its discounted feature sums (the states before each step, `features::Discounted`'s
/// horizon) and how it ended.
pub fn discounted_episode(
    env: &mut pitch::Env,
    gamma: f32,
    mut act: impl FnMut(&pitch::Env) -> Result<[u32; ATTACKERS], Error>,
) -> Result<(Discounted, Option<Outcome>), Error> {
    let mut d = Discounted::new(gamma);
    let mut r = [0.0f32; ATTACKERS];
    loop {
        d.push(&env.positions());
        let a = act(env)?;
        if env.step(&a, &mut r).map_err(Error::Step)?.done() {
            return Ok((d, env.outcome()));
        }
    }
}

/// μ(π) of the greedy Q-network `params` (or, with `params = None`, of uniformly random
/// play from stream `(seed, 0, POLICY)`) over one episode from each start (`starts[i]`
/// seeded `Rng::derive_seed(seed, i)`, holder `holder`), discounted by `gamma`: the IRL
/// loop's Monte-Carlo feature expectations, the same summation as the demonstrations' μ_E.
/// Returns the expectations and the goals scored.
pub fn feature_expectations(
    env: &mut pitch::Env,
    shape: &Shape,
    params: Option<&[f32]>,
    starts: &[Positions],
    holder: Option<usize>,
    seed: u64,
    gamma: f32,
) -> Result<(Expectations, u32), Error> {
    let mut e = Expectations::new();
    let mut goals = 0;
    let mut rng = Rng::stream(seed, 0, Purpose::POLICY);
    let mut one = |env: &mut pitch::Env, e: &mut Expectations| -> Result<(), Error> {
        let (d, outcome) = discounted_episode(env, gamma, |env| match params {
            Some(p) => greedy_actions(shape, p, env),
            None => Ok(core::array::from_fn(|_| rng.below(ACTIONS as u32))),
        })?;
        e.add(&d);
        goals += u32::from(outcome == Some(Outcome::Goal));
        Ok(())
    };
    if starts.is_empty() {
        reset(env, Rng::derive_seed(seed, 0), Start::Default)?;
        one(env, &mut e)?;
    }
    for (i, p) in starts.iter().enumerate() {
        reset(
            env,
            Rng::derive_seed(seed, i as u64),
            Start::Frame(p, holder),
        )?;
        one(env, &mut e)?;
    }
    Ok((e, goals))
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use std::vec;
    use std::vec::Vec;

    struct Owned {
        v: [Vec<f32>; 5],
        r: [Vec<f32>; 2],
        ra: Vec<u32>,
        rr: Vec<f32>,
        rd: Vec<u8>,
        rdi: Vec<f32>,
        re: Vec<u32>,
        tree: [Vec<f64>; 2],
        ring_o: Vec<f32>,
        ring_a: Vec<u32>,
        ring_r: Vec<f32>,
        ring_c: Vec<u32>,
        b: [Vec<f32>; 2],
        ba: Vec<u32>,
        br: Vec<f32>,
        bd: Vec<u8>,
        bdi: Vec<f32>,
        be: Vec<u32>,
        idx: Vec<u32>,
        w: Vec<f32>,
        td: Vec<f32>,
    }

    fn settings() -> Settings {
        Settings {
            shape: Shape::new(61, &[8], 12).unwrap(),
            dqn: dqn::Config {
                batch: 8,
                lr: 1e-3,
                ..dqn::Config::PAPER
            },
            warmup: 10,
            n_step: 4,
            update_every: 2,
            target_every: 20,
            capacity: 256,
            ..Settings::paper(200)
        }
    }

    fn owned(s: &Settings) -> Owned {
        let z = s.sizes();
        let rows = z.replay_rows;
        let b = z.batch_rows;
        Owned {
            v: [
                vec![0.0; z.params],
                vec![0.0; z.params],
                vec![0.0; z.params],
                vec![0.0; z.params],
                vec![0.0; z.work],
            ],
            r: [vec![0.0; rows * OBS], vec![0.0; rows * OBS]],
            ra: vec![0; rows],
            rr: vec![0.0; rows],
            rd: vec![0; rows],
            rdi: vec![0.0; rows],
            re: vec![0; rows],
            tree: [vec![0.0; z.tree], vec![0.0; z.tree]],
            ring_o: vec![0.0; z.ring_obs],
            ring_a: vec![0; z.ring_steps],
            ring_r: vec![0.0; z.ring_steps],
            ring_c: vec![0; z.ring_cursors],
            b: [vec![0.0; b * OBS], vec![0.0; b * OBS]],
            ba: vec![0; b],
            br: vec![0.0; b],
            bd: vec![0; b],
            bdi: vec![0.0; b],
            be: vec![0; b],
            idx: vec![0; b],
            w: vec![0.0; b],
            td: vec![0.0; b],
        }
    }

    fn memory(o: &mut Owned) -> Memory<'_> {
        let [p, t, m, v, work] = &mut o.v;
        let [ro, rn] = &mut o.r;
        let [sum, min] = &mut o.tree;
        let [bo, bn] = &mut o.b;
        Memory {
            params: p,
            target: t,
            adam_m: m,
            adam_v: v,
            work,
            replay: Store {
                obs_dim: OBS,
                obs: ro,
                actions: &mut o.ra,
                rewards: &mut o.rr,
                next_obs: rn,
                done: &mut o.rd,
                discounts: &mut o.rdi,
                expert: &mut o.re,
            },
            sum,
            min,
            ring: nstep::Storage {
                obs: &mut o.ring_o,
                actions: &mut o.ring_a,
                rewards: &mut o.ring_r,
                cursors: &mut o.ring_c,
            },
            batch: Store {
                obs_dim: OBS,
                obs: bo,
                actions: &mut o.ba,
                rewards: &mut o.br,
                next_obs: bn,
                done: &mut o.bd,
                discounts: &mut o.bdi,
                expert: &mut o.be,
            },
            indices: &mut o.idx,
            weights: &mut o.w,
            td: &mut o.td,
            trace: None,
        }
    }

    #[test]
    fn unit_weights_have_unit_norm_and_keep_zero_rows() {
        let mut w = NO_WEIGHTS;
        w[1][0] = 3.0;
        w[1][5] = -4.0;
        let u = unit_weights(&w);
        assert_eq!((u[1][0], u[1][5]), (0.6, -0.8));
        assert_eq!(u[0], [0.0; FEATURES]);
    }

    #[test]
    fn training_learns_and_two_runs_agree_bit_for_bit() {
        let s = settings();
        let run = || {
            let mut o = owned(&s);
            {
                let [p, t, ..] = &mut o.v;
                init(&s.shape, 9, p, t).unwrap();
            }
            let before = o.v[0].clone();
            let mut env = pitch::Env::new(pitch::env::Config::DEFAULT).unwrap();
            let (eps, prog) = {
                let mut t = Trainer::new(s, Progress::start(9, &s), memory(&mut o)).unwrap();
                let mut eps = Vec::new();
                for _ in 0..8 {
                    eps.push(t.episode(&mut env, Start::Default, &NO_WEIGHTS).unwrap());
                }
                (eps, t.progress())
            };
            assert_ne!(o.v[0], before);
            (eps, prog, o.v[0].clone())
        };
        let (a, pa, wa) = run();
        let (b, pb, wb) = run();
        assert_eq!((a, pa.clone(), wa), (b, pb, wb));
        assert!(pa.updates > 0 && pa.replay_len as u64 == 4 * pa.steps);
    }

    #[test]
    fn wrong_storage_and_a_nan_network_are_errors() {
        let s = settings();
        let mut o = owned(&s);
        o.td.pop();
        assert_eq!(
            Trainer::new(s, Progress::start(1, &s), memory(&mut o)).unwrap_err(),
            Error::Memory("td")
        );
        let mut o = owned(&s);
        o.v[0][0] = f32::NAN;
        let mut env = pitch::Env::new(pitch::env::Config::DEFAULT).unwrap();
        let mut t = Trainer::new(s, Progress::start(1, &s), memory(&mut o)).unwrap();
        let mut err = None;
        for _ in 0..20 {
            if let Err(e) = t.episode(&mut env, Start::Default, &NO_WEIGHTS) {
                err = Some(e);
                break;
            }
        }
        assert_eq!(err, Some(Error::Dqn(dqn::Error::NonFinite)));
        let bad = Settings {
            capacity: 4,
            ..settings()
        };
        assert_eq!(bad.validate(), Err(Error::Settings));
    }
}
