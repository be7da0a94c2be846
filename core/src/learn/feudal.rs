//! PPO for the feudal manager/worker network ([`crate::policy::feudal`];
//! reference/pen-football.md §13: "both by PPO in the same minibatch"), with the clipped
//! surrogate of Schulman et al. (2017) for both levels. FeUdal Networks (Vezhnevets et al.,
//! 2017) train their manager by a transition policy gradient instead; here, as in the
//! reference, the manager is a Gaussian policy whose action is the goal slice `z`.
//!
//! Everything [`crate::learn::ppo`] does, over a [`Rollout`] that holds both levels' samples
//! and with the same options ([`ppo::Config`]): `epochs` passes, each a Fisher–Yates shuffle
//! of the sample indices (continuing from the previous epoch's order; `0..n` at every
//! update) cut into minibatches of `minibatch` samples with the last one kept when partial;
//! per minibatch one forward, one backward through the whole network (worker MLP; manager
//! MLP, then tanh and LayerNorm into the perception MLP) into one gradient in the
//! parameter layout, optional gradient-norm clipping over all of it, one [`Adam`] step over
//! all parameters. The loss of a minibatch is the sum of two PPO losses:
//!
//! ```text
//! worker   mean(max(−A·r, −A·clip(r, 1 ± ε))) + vf_coef · mean((V_W − R)²) − ent_coef · mean(Σ_heads H)
//! manager  mean(max(−A_M·r_M, −A_M·clip(r_M, 1 ± ε)))
//!            + manager_vf_coef · mean((V_M − R_M)²) − manager_ent_coef · Σ_d H(N(mu_d, σ_d))
//! ```
//!
//! with the worker's ratio `r` of its actions given the stored goal `g` (an input: the
//! worker's loss does not reach the manager), and the manager's ratio `r_M` of its stored
//! slice under `N(mu, exp(log_std))`, log-densities summed over the `G` dimensions. The
//! manager's coefficients are the reference's 0.5 and 0.01 ([`Config::PEN`]); the value
//! losses are plain MSE as in [`crate::learn::ppo`] (the reference trainer takes half the
//! MSE, and clips the value: set `clip_value` for that, it applies to both values). With
//! advantage normalisation on, the worker's and the manager's advantages are normalised
//! separately, per minibatch. The KL target (when set) is checked before a minibatch's step
//! against the sum of the two parts' `approx_kl` (the joint policy over `(z, a)`; the
//! reference trainer checks the worker's alone, after its step). The gradient of a `max`
//! tie is split, `clip` passes its bounds, as in [`crate::learn::ppo`].
//!
//! # Wiring a rollout
//!
//! Per copy of the environment, a [`Goals`](crate::policy::feudal::Goals) reset at every
//! episode start; per step `t`, after one [`feudal::forward`] of the observations:
//!
//! 1. unless the episode just started, the previous step's intrinsic reward is
//!    `goals.intrinsic(s_t)` (before the push);
//! 2. [`feudal::act`] samples `z_t`, pushes it with `s_t`, and acts on the new goal `g_t`;
//! 3. store `obs_t`, the actions, `logp_t`, `V_W(t)`, `g_t`, `z_t`, `slice_logp_t`,
//!    `V_M(t)`, and after the environment step the extrinsic reward `r_t` and the flags;
//! 4. when the step ends the episode, one [`feudal::forward_one`] of the final observation
//!    gives `s_{t+1}` (its intrinsic reward, before the reset) and both values of the
//!    final observation (bootstrapping a truncation); after the last step of the rollout,
//!    the next observation's forward gives the last step's intrinsic reward and both last
//!    values.
//!
//! Then two GAE passes ([`crate::learn::gae`]) with the same flags: the worker's on `r_t +
//! r_I(t)` with `V_W`, the manager's on `r_t` alone with `V_M`.

use crate::learn::adam::{self, Adam};
use crate::learn::ppo::{self, Losses};
use crate::math;
use crate::policy::dist::{self, Heads};
use crate::policy::feudal::{self, HEADS, LOGITS, MAX_GOAL, Outputs, Shape};
use crate::rng::Rng;
use core::fmt;

/// The hyperparameters: PPO's, shared by both levels, and the manager's own coefficients.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Clip range, the worker's coefficients, epochs, minibatch, learning rate and options
    /// (module docs).
    pub ppo: ppo::Config,
    /// Weight of the manager's value loss.
    pub manager_vf_coef: f32,
    /// Weight of the manager's entropy bonus.
    pub manager_ent_coef: f32,
}

impl Config {
    /// The reference (pen-football.md §13, §14): [`ppo::Config::PEN`], manager value weight
    /// 0.5 and entropy weight 0.01.
    pub const PEN: Config = Config {
        ppo: ppo::Config::PEN,
        manager_vf_coef: 0.5,
        manager_ent_coef: 0.01,
    };
}

/// One rollout of `n` samples in caller slices (`n` = `logp.len()`; `G` the goal
/// dimension). The worker's part is [`ppo::Rollout`]'s; the goals and the manager's part
/// are per sample too.
#[derive(Clone, Copy, Debug)]
pub struct Rollout<'a> {
    /// Observations, `n × O`.
    pub obs: &'a [f32],
    /// Worker actions, `n × 3` (left, right, jump).
    pub actions: &'a [u32],
    /// The worker's log-probability of its actions when taken.
    pub logp: &'a [f32],
    /// The worker's value when taken.
    pub values: &'a [f32],
    /// The worker's advantages (extrinsic plus intrinsic reward).
    pub advantages: &'a [f32],
    /// The worker's return targets.
    pub returns: &'a [f32],
    /// The goal `g` the worker acted on, `n × G`.
    pub goals: &'a [f32],
    /// The manager's raw slices `z` (before normalisation), `n × G`.
    pub slices: &'a [f32],
    /// The manager's log-probability of its slice when drawn.
    pub slice_logp: &'a [f32],
    /// The manager's value when drawn.
    pub manager_values: &'a [f32],
    /// The manager's advantages (extrinsic reward only).
    pub manager_advantages: &'a [f32],
    /// The manager's return targets.
    pub manager_returns: &'a [f32],
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The parameters.
    Params,
    /// The observations.
    Obs,
    /// The worker's actions.
    Actions,
    /// The worker's old log-probabilities.
    Logp,
    /// The worker's old values.
    Values,
    /// The worker's advantages.
    Advantages,
    /// The worker's returns.
    Returns,
    /// The goals.
    Goals,
    /// The manager's slices.
    Slices,
    /// The manager's old log-probabilities.
    SliceLogp,
    /// The manager's old values.
    ManagerValues,
    /// The manager's advantages.
    ManagerAdvantages,
    /// The manager's returns.
    ManagerReturns,
    /// The shuffled indices.
    Indices,
    /// The workspace.
    Work,
    /// A minibatch's sample list.
    Samples,
}

/// Why an update was refused or stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The network shape is invalid, or the network refused a call.
    Shape(feudal::Error),
    /// A distribution function refused (cannot happen after the rollout's checks).
    Dist(dist::Error),
    /// `minibatch` or `epochs` is 0, or a coefficient is not finite.
    Config,
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed (at least this many for the indices and the workspace).
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// A worker action outside its head.
    BadAction {
        /// The sample.
        sample: u32,
        /// The head.
        head: u8,
        /// The action.
        action: u32,
    },
    /// A sample index at or past the rollout's length.
    BadSample {
        /// The index.
        sample: u32,
    },
    /// An input is NaN or infinite (checked before anything moves).
    NonFiniteInput {
        /// The slice.
        buffer: Buffer,
        /// The first bad position.
        index: u64,
    },
    /// A minibatch's loss or gradient is NaN or infinite; its step was not taken and the
    /// parameters are those after the previous minibatch.
    NonFinite {
        /// Epoch (from 0).
        epoch: u32,
        /// Minibatch within the epoch (from 0).
        minibatch: u32,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Shape(e) => write!(f, "feudal network: {e}"),
            Error::Dist(e) => write!(f, "distribution: {e}"),
            Error::Config => write!(
                f,
                "feudal PPO needs epochs >= 1, minibatch >= 1 and finite coefficients"
            ),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::BadAction {
                sample,
                head,
                action,
            } => write!(f, "sample {sample}: action {action} is outside head {head}"),
            Error::BadSample { sample } => write!(f, "sample {sample} is not in the rollout"),
            Error::NonFiniteInput { buffer, index } => {
                write!(f, "{buffer:?}[{index}] is NaN or infinite")
            }
            Error::NonFinite { epoch, minibatch } => write!(
                f,
                "epoch {epoch}, minibatch {minibatch}: loss or gradient is not finite (no step taken)"
            ),
        }
    }
}

/// The loss of one minibatch: the sum, and each level's terms ([`ppo::Losses`], each a
/// mean over the samples; `loss` there is that level's loss).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FeudalLosses {
    /// `worker.loss + manager.loss`.
    pub loss: f32,
    /// The worker's terms.
    pub worker: Losses,
    /// The manager's terms (entropy summed over the goal dimensions).
    pub manager: Losses,
}

/// What an update did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// The worker's terms, means over the minibatches evaluated (including one that stopped
    /// the update on the KL target).
    pub worker: Losses,
    /// The manager's terms, same means.
    pub manager: Losses,
    /// Gradient norm before clipping, mean over the steps taken.
    pub grad_norm: f32,
    /// Epochs started.
    pub epochs: u32,
    /// Minibatches whose step was taken.
    pub minibatches: u32,
    /// Whether the KL target stopped the update.
    pub early_stop: bool,
    /// The learning rate used.
    pub lr: f32,
}

/// Values of the workspace a [`Learner`] needs for minibatches of up to `minibatch`
/// samples: the gathered observations and goals, the network's workspace, outputs and
/// their gradient, both levels' advantages, the backward scratch and one gradient of every
/// parameter.
pub fn workspace_len(shape: &Shape, minibatch: usize) -> usize {
    let b = minibatch;
    b * shape.obs as usize
        + b * shape.goal as usize
        + shape.workspace_len(b)
        + 2 * shape.outputs_len(b)
        + 2 * b
        + shape.scratch_len(b)
        + shape.param_count()
}

/// The workspace cut into its parts.
struct Parts<'w> {
    obs: &'w mut [f32],
    goals: &'w mut [f32],
    net: &'w mut [f32],
    out: &'w mut [f32],
    d_out: &'w mut [f32],
    adv: &'w mut [f32],
    m_adv: &'w mut [f32],
    scratch: &'w mut [f32],
    grads: &'w mut [f32],
}

fn split<'w>(work: &'w mut [f32], shape: &Shape, b: usize) -> Parts<'w> {
    let (obs, rest) = work.split_at_mut(b * shape.obs as usize);
    let (goals, rest) = rest.split_at_mut(b * shape.goal as usize);
    let (net, rest) = rest.split_at_mut(shape.workspace_len(b));
    let (out, rest) = rest.split_at_mut(shape.outputs_len(b));
    let (d_out, rest) = rest.split_at_mut(shape.outputs_len(b));
    let (adv, rest) = rest.split_at_mut(b);
    let (m_adv, rest) = rest.split_at_mut(b);
    let (scratch, rest) = rest.split_at_mut(shape.scratch_len(b));
    let grads = &mut rest[..shape.param_count()];
    Parts {
        obs,
        goals,
        net,
        out,
        d_out,
        adv,
        m_adv,
        scratch,
        grads,
    }
}

/// A feudal PPO learner: the configuration, the network's shape, the optimiser (over every
/// parameter) and the workspace. The parameters stay with the caller.
///
/// ```
/// use soccerlab_core::learn::{adam::{self, Adam}, feudal};
/// use soccerlab_core::policy::feudal::Shape;
/// let shape = Shape::PEN;
/// let cfg = feudal::Config::PEN;
/// let n = shape.param_count();
/// let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
/// let mut work = vec![0.0; feudal::workspace_len(&shape, cfg.ppo.minibatch as usize)];
/// let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
/// let learner = feudal::Learner::new(cfg, shape, adam, &mut work).unwrap();
/// # let _ = learner;
/// ```
#[derive(Debug)]
pub struct Learner<'a> {
    /// The hyperparameters (may change between updates; the workspace must fit
    /// `ppo.minibatch`).
    pub config: Config,
    shape: Shape,
    adam: Adam<'a>,
    work: &'a mut [f32],
    d_log_std: [f32; MAX_GOAL],
}

impl<'a> Learner<'a> {
    /// Checks the shape, that the optimiser covers every parameter and that `work` holds
    /// [`workspace_len`] values.
    pub fn new(
        config: Config,
        shape: Shape,
        adam: Adam<'a>,
        work: &'a mut [f32],
    ) -> Result<Self, Error> {
        shape.validate().map_err(Error::Shape)?;
        let count = shape.param_count();
        if adam.len() != count {
            return Err(Error::Length {
                buffer: Buffer::Params,
                needed: count as u64,
                got: adam.len() as u64,
            });
        }
        let learner = Learner {
            config,
            shape,
            adam,
            work,
            d_log_std: [0.0; MAX_GOAL],
        };
        learner.check_config()?;
        Ok(learner)
    }

    /// The network shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The optimiser (its state and moments are what a checkpoint saves).
    pub fn adam(&self) -> &Adam<'a> {
        &self.adam
    }

    fn check_config(&self) -> Result<(), Error> {
        let c = &self.config.ppo;
        let finite = [
            c.clip,
            c.vf_coef,
            c.ent_coef,
            c.lr,
            self.config.manager_vf_coef,
            self.config.manager_ent_coef,
        ]
        .iter()
        .chain(c.lr_end.iter())
        .chain(c.clip_value.iter())
        .chain(c.max_grad_norm.iter())
        .all(|v| v.is_finite());
        if c.epochs == 0 || c.minibatch == 0 || !finite {
            return Err(Error::Config);
        }
        let needed = workspace_len(&self.shape, c.minibatch as usize);
        if self.work.len() < needed {
            return Err(Error::Length {
                buffer: Buffer::Work,
                needed: needed as u64,
                got: self.work.len() as u64,
            });
        }
        Ok(())
    }

    /// Checks a rollout's lengths, actions and finiteness; returns its length.
    fn check_rollout(&self, params: &[f32], r: &Rollout<'_>) -> Result<usize, Error> {
        let n = r.logp.len();
        let (o, g) = (self.shape.obs as usize, self.shape.goal as usize);
        let length = |buffer, needed: usize, got: usize| {
            if needed == got {
                Ok(())
            } else {
                Err(Error::Length {
                    buffer,
                    needed: needed as u64,
                    got: got as u64,
                })
            }
        };
        length(Buffer::Params, self.shape.param_count(), params.len())?;
        length(Buffer::Obs, n * o, r.obs.len())?;
        length(Buffer::Actions, n * HEADS, r.actions.len())?;
        length(Buffer::Values, n, r.values.len())?;
        length(Buffer::Advantages, n, r.advantages.len())?;
        length(Buffer::Returns, n, r.returns.len())?;
        length(Buffer::Goals, n * g, r.goals.len())?;
        length(Buffer::Slices, n * g, r.slices.len())?;
        length(Buffer::SliceLogp, n, r.slice_logp.len())?;
        length(Buffer::ManagerValues, n, r.manager_values.len())?;
        length(Buffer::ManagerAdvantages, n, r.manager_advantages.len())?;
        length(Buffer::ManagerReturns, n, r.manager_returns.len())?;
        if n > u32::MAX as usize {
            return Err(Error::Length {
                buffer: Buffer::Logp,
                needed: u32::MAX as u64,
                got: n as u64,
            });
        }
        for (buffer, values) in [
            (Buffer::Obs, r.obs),
            (Buffer::Logp, r.logp),
            (Buffer::Values, r.values),
            (Buffer::Advantages, r.advantages),
            (Buffer::Returns, r.returns),
            (Buffer::Goals, r.goals),
            (Buffer::Slices, r.slices),
            (Buffer::SliceLogp, r.slice_logp),
            (Buffer::ManagerValues, r.manager_values),
            (Buffer::ManagerAdvantages, r.manager_advantages),
            (Buffer::ManagerReturns, r.manager_returns),
        ] {
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFiniteInput {
                    buffer,
                    index: index as u64,
                });
            }
        }
        for (s, acts) in r.actions.chunks_exact(HEADS).enumerate() {
            for (h, &a) in acts.iter().enumerate() {
                if a >= 2 {
                    return Err(Error::BadAction {
                        sample: s as u32,
                        head: h as u8,
                        action: a,
                    });
                }
            }
        }
        Ok(n)
    }

    /// One PPO update of both levels over `rollout` (module docs). `indices` holds at
    /// least `n` values (the shuffled order; its first `n` are overwritten), `rng` drives
    /// the shuffles and `progress ∈ [0, 1]` the learning-rate schedule.
    ///
    /// On error nothing moved, except after [`Error::NonFinite`]: the minibatches before
    /// the bad one took their steps, the bad one none.
    pub fn update(
        &mut self,
        params: &mut [f32],
        rollout: &Rollout<'_>,
        indices: &mut [u32],
        rng: &mut Rng,
        progress: f32,
    ) -> Result<Stats, Error> {
        self.check_config()?;
        let n = self.check_rollout(params, rollout)?;
        if indices.len() < n {
            return Err(Error::Length {
                buffer: Buffer::Indices,
                needed: n as u64,
                got: indices.len() as u64,
            });
        }
        let indices = &mut indices[..n];
        for (i, x) in indices.iter_mut().enumerate() {
            *x = i as u32;
        }
        let cfg = self.config.ppo;
        let lr = cfg.lr_at(progress);
        let mut stats = Stats {
            lr,
            ..Stats::default()
        };
        let (mut worker, mut manager) = (Losses::default(), Losses::default());
        let mut evaluated = 0u32;
        let mut norm_sum = 0.0f32;
        'epochs: for epoch in 0..cfg.epochs {
            stats.epochs += 1;
            shuffle(indices, rng);
            for (mb, samples) in indices.chunks(cfg.minibatch as usize).enumerate() {
                let bad = Error::NonFinite {
                    epoch,
                    minibatch: mb as u32,
                };
                let l = self.forward_loss(params, rollout, samples)?;
                if !l.loss.is_finite() {
                    return Err(bad);
                }
                evaluated += 1;
                add(&mut worker, &l.worker);
                add(&mut manager, &l.manager);
                if cfg
                    .target_kl
                    .is_some_and(|t| l.worker.approx_kl + l.manager.approx_kl > t)
                {
                    stats.early_stop = true;
                    break 'epochs;
                }
                let norm = self.backward(params, samples.len(), cfg.max_grad_norm)?;
                if !norm.is_finite() {
                    return Err(bad);
                }
                let p = split(self.work, &self.shape, cfg.minibatch as usize);
                self.adam
                    .step(lr, params, p.grads)
                    .map_err(|_| Error::Length {
                        buffer: Buffer::Params,
                        needed: self.adam.len() as u64,
                        got: params.len() as u64,
                    })?;
                norm_sum += norm;
                stats.minibatches += 1;
            }
        }
        let e = evaluated.max(1) as f32;
        stats.worker = mean(&worker, e);
        stats.manager = mean(&manager, e);
        stats.grad_norm = norm_sum / stats.minibatches.max(1) as f32;
        Ok(stats)
    }

    /// The loss of the minibatch `samples` (indices into `rollout`, at most `minibatch` of
    /// them) and its gradient with respect to the parameters, without a step: what
    /// [`Learner::update`] computes per minibatch, for tests and diagnostics.
    pub fn gradient(
        &mut self,
        params: &[f32],
        rollout: &Rollout<'_>,
        samples: &[u32],
    ) -> Result<(FeudalLosses, &[f32]), Error> {
        self.check_config()?;
        let n = self.check_rollout(params, rollout)?;
        if samples.is_empty() || samples.len() > self.config.ppo.minibatch as usize {
            return Err(Error::Length {
                buffer: Buffer::Samples,
                needed: self.config.ppo.minibatch as u64,
                got: samples.len() as u64,
            });
        }
        if let Some(&s) = samples.iter().find(|&&s| s as usize >= n) {
            return Err(Error::BadSample { sample: s });
        }
        let l = self.forward_loss(params, rollout, samples)?;
        self.backward(params, samples.len(), None)?;
        let p = split(self.work, &self.shape, self.config.ppo.minibatch as usize);
        Ok((l, p.grads))
    }

    /// Forward pass and loss of one minibatch; leaves ∂L/∂outputs in the workspace and
    /// ∂L/∂log_std in the learner.
    fn forward_loss(
        &mut self,
        params: &[f32],
        r: &Rollout<'_>,
        samples: &[u32],
    ) -> Result<FeudalLosses, Error> {
        let cfg = self.config.ppo;
        let shape = self.shape;
        let (o, g) = (shape.obs as usize, shape.goal as usize);
        let b = samples.len();
        let p = split(self.work, &shape, cfg.minibatch as usize);
        for ((row, goal), &s) in p
            .obs
            .chunks_exact_mut(o)
            .zip(p.goals.chunks_exact_mut(g))
            .zip(samples)
        {
            let s = s as usize;
            row.copy_from_slice(&r.obs[s * o..(s + 1) * o]);
            goal.copy_from_slice(&r.goals[s * g..(s + 1) * g]);
        }
        let out = &mut p.out[..shape.outputs_len(b)];
        feudal::forward(&shape, params, &p.obs[..b * o], b, p.net, out).map_err(Error::Shape)?;
        let log_std = feudal::log_std(&shape, params).map_err(Error::Shape)?;
        let mut sigma = [0.0f32; MAX_GOAL];
        feudal::sigmas(log_std, &mut sigma[..g]);
        let sigma = &sigma[..g];

        let (adv, m_adv) = (&mut p.adv[..b], &mut p.m_adv[..b]);
        for ((a, m), &s) in adv.iter_mut().zip(m_adv.iter_mut()).zip(samples) {
            *a = r.advantages[s as usize];
            *m = r.manager_advantages[s as usize];
        }
        if cfg.normalize_advantages && b > 1 {
            normalize(adv);
            normalize(m_adv);
        }

        let view = Outputs::new(&shape, b, out).map_err(Error::Shape)?;
        let d_out = &mut p.d_out[..shape.outputs_len(b)];
        d_out.fill(0.0);
        // d_out blocks: s (b × G, stays 0), manager (b × (G + 1)), worker (b × (6G + 7)).
        let (_, d_rest) = d_out.split_at_mut(b * g);
        let (d_manager, d_worker) = d_rest.split_at_mut(b * (g + 1));
        let n_worker = shape.worker_outputs();
        let d_ls = &mut self.d_log_std[..g];
        d_ls.fill(0.0);

        let nf = b as f32;
        let (lo, hi) = (1.0 - cfg.clip, 1.0 + cfg.clip);
        let heads = Heads::PEN;
        let (mut w, mut m) = (Losses::default(), Losses::default());
        let (mut w_clipped, mut m_clipped) = (0u32, 0u32);
        for (i, &s) in samples.iter().enumerate() {
            let s = s as usize;
            let row = view.row(i);
            let goal = &p.goals[i * g..(i + 1) * g];

            // Worker: PPO on the factored heads given the stored goal.
            let mut logits = [0.0f32; LOGITS];
            row.logits(goal, &mut logits).map_err(Error::Shape)?;
            let mut d_logits = [0.0f32; LOGITS];
            let actions = &r.actions[s * HEADS..(s + 1) * HEADS];
            let (old, a) = (r.logp[s], adv[i]);
            let mut policy = (0.0f32, 0.0f32, 0.0f32); // (loss, ratio, log ratio)
            let ent_coef = -cfg.ent_coef / nf;
            let (_, ent) = heads
                .grad_with(&logits, actions, &mut d_logits, |logp, _| {
                    let log_ratio = logp - old;
                    let ratio = math::exp(log_ratio);
                    let (pg, d_logp) = surrogate(a, ratio, lo, hi);
                    policy = (pg, ratio, log_ratio);
                    (d_logp / nf, ent_coef)
                })
                .map_err(Error::Dist)?;
            let (pg, ratio, log_ratio) = policy;
            let (vl, d_v) = value_loss(
                &cfg,
                row.worker_value(),
                r.values[s],
                r.returns[s],
                cfg.vf_coef,
                nf,
            );
            let d_row = &mut d_worker[i * n_worker..(i + 1) * n_worker];
            let (d_u, d_rest) = d_row.split_at_mut(2 * HEADS * g);
            // logits_k[a] = Σ_j U_k[a][j] g_j + b_k[a]: ∂U_k[a][j] = ∂logit · g_j.
            for (d_u_row, &dl) in d_u.chunks_exact_mut(g).zip(&d_logits) {
                for (du, &x) in d_u_row.iter_mut().zip(goal) {
                    *du = dl * x;
                }
            }
            d_rest[..LOGITS].copy_from_slice(&d_logits);
            d_rest[LOGITS] = d_v;
            w.policy += pg;
            w.value += vl;
            w.entropy += ent;
            w.approx_kl += (ratio - 1.0) - log_ratio;
            if math::abs(ratio - 1.0) > cfg.clip {
                w_clipped += 1;
            }

            // Manager: PPO on the Gaussian slice.
            let mu = row.mu();
            let z = &r.slices[s * g..(s + 1) * g];
            let logp = feudal::log_prob_with(mu, log_std, sigma, z);
            let log_ratio = logp - r.slice_logp[s];
            let ratio = math::exp(log_ratio);
            let (pg, d_logp) = surrogate(m_adv[i], ratio, lo, hi);
            let c = d_logp / nf;
            let d_m_row = &mut d_manager[i * (g + 1)..(i + 1) * (g + 1)];
            // ∂ log N / ∂mu = (z − mu) / σ², ∂ log N / ∂log_std = (z − mu)² / σ² − 1.
            for (((dm, dl), (&x, &mean)), &sd) in d_m_row
                .iter_mut()
                .zip(d_ls.iter_mut())
                .zip(z.iter().zip(mu))
                .zip(sigma)
            {
                let var = sd * sd;
                let d = x - mean;
                *dm = c * (d / var);
                *dl += c * ((d * d) / var - 1.0);
            }
            let (vl, d_v) = value_loss(
                &cfg,
                row.manager_value(),
                r.manager_values[s],
                r.manager_returns[s],
                self.config.manager_vf_coef,
                nf,
            );
            d_m_row[g] = d_v;
            m.policy += pg;
            m.value += vl;
            m.approx_kl += (ratio - 1.0) - log_ratio;
            if math::abs(ratio - 1.0) > cfg.clip {
                m_clipped += 1;
            }
        }
        // The Gaussian's entropy Σ_d (½ + ln √(2π) + log_std_d) is the same for every
        // sample: its mean is itself, and ∂/∂log_std_d of −coef · H is −coef.
        let m_entropy = feudal::slice_entropy(log_std);
        for dl in d_ls.iter_mut() {
            *dl += -self.config.manager_ent_coef;
        }
        let worker = Losses {
            loss: 0.0,
            policy: w.policy / nf,
            value: w.value / nf,
            entropy: w.entropy / nf,
            approx_kl: w.approx_kl / nf,
            clip_fraction: w_clipped as f32 / nf,
        };
        let worker = Losses {
            loss: worker.policy + cfg.vf_coef * worker.value - cfg.ent_coef * worker.entropy,
            ..worker
        };
        let manager = Losses {
            loss: 0.0,
            policy: m.policy / nf,
            value: m.value / nf,
            entropy: m_entropy,
            approx_kl: m.approx_kl / nf,
            clip_fraction: m_clipped as f32 / nf,
        };
        let manager = Losses {
            loss: manager.policy + self.config.manager_vf_coef * manager.value
                - self.config.manager_ent_coef * manager.entropy,
            ..manager
        };
        Ok(FeudalLosses {
            loss: worker.loss + manager.loss,
            worker,
            manager,
        })
    }

    /// Backward pass of the last [`Learner::forward_loss`] of `b` samples into the
    /// workspace gradient; clips it when asked; returns the norm before clipping.
    fn backward(&mut self, params: &[f32], b: usize, max_norm: Option<f32>) -> Result<f32, Error> {
        let shape = self.shape;
        let (o, g) = (shape.obs as usize, shape.goal as usize);
        let p = split(self.work, &shape, self.config.ppo.minibatch as usize);
        p.grads.fill(0.0);
        feudal::backward(
            &shape,
            params,
            &p.obs[..b * o],
            b,
            p.net,
            &p.out[..shape.outputs_len(b)],
            &p.d_out[..shape.outputs_len(b)],
            p.grads,
            p.scratch,
        )
        .map_err(Error::Shape)?;
        let at = shape.layout().log_std;
        for (gr, &d) in p.grads[at..at + g].iter_mut().zip(&self.d_log_std[..g]) {
            *gr += d;
        }
        Ok(match max_norm {
            Some(m) => adam::clip_grad_norm(p.grads, m),
            None => adam::grad_norm(p.grads),
        })
    }
}

fn add(sum: &mut Losses, l: &Losses) {
    sum.loss += l.loss;
    sum.policy += l.policy;
    sum.value += l.value;
    sum.entropy += l.entropy;
    sum.approx_kl += l.approx_kl;
    sum.clip_fraction += l.clip_fraction;
}

fn mean(sum: &Losses, n: f32) -> Losses {
    Losses {
        loss: sum.loss / n,
        policy: sum.policy / n,
        value: sum.value / n,
        entropy: sum.entropy / n,
        approx_kl: sum.approx_kl / n,
        clip_fraction: sum.clip_fraction / n,
    }
}

/// One sample's value loss `(V − R)²` (or the clipped variant, around the old value
/// `old`) and the gradient of `coef · loss / nf` with respect to `V`, as
/// [`crate::learn::ppo`] computes them.
fn value_loss(cfg: &ppo::Config, value: f32, old: f32, ret: f32, coef: f32, nf: f32) -> (f32, f32) {
    let diff = value - ret;
    let (vl, d_value) = match cfg.clip_value {
        None => (diff * diff, 2.0 * diff),
        Some(c) => {
            let dv = value - old;
            let (dv_c, passes) = if dv < -c {
                (-c, false)
            } else if dv > c {
                (c, false)
            } else {
                (dv, true)
            };
            let diff_c = (old + dv_c) - ret;
            let g_c = if passes { 2.0 * diff_c } else { 0.0 };
            max_with_grad(diff * diff, 2.0 * diff, diff_c * diff_c, g_c)
        }
    };
    (vl, coef * d_value / nf)
}

/// The clipped surrogate `max(−A·r, −A·clip(r, lo, hi))` of one sample and its derivative
/// with respect to `log π` (as [`crate::learn::ppo`]'s, private there).
fn surrogate(a: f32, ratio: f32, lo: f32, hi: f32) -> (f32, f32) {
    let inside = ratio >= lo && ratio <= hi;
    let clamped = if ratio < lo {
        lo
    } else if ratio > hi {
        hi
    } else {
        ratio
    };
    let g1 = -a * ratio;
    let g2 = if inside { -a * ratio } else { 0.0 };
    max_with_grad(-a * ratio, g1, -a * clamped, g2)
}

/// `max(a, b)` and its gradient as PyTorch's `torch.max(a, b)`: half of each on a tie.
fn max_with_grad(a: f32, ga: f32, b: f32, gb: f32) -> (f32, f32) {
    if a > b {
        (a, ga)
    } else if b > a {
        (b, gb)
    } else {
        (a, 0.5 * ga + 0.5 * gb)
    }
}

/// `(x − mean) / (std + 1e-8)` with the unbiased standard deviation; sums in index order.
fn normalize(x: &mut [f32]) {
    let n = x.len() as f32;
    let mut sum = 0.0f32;
    for &v in x.iter() {
        sum += v;
    }
    let mean = sum / n;
    let mut sq = 0.0f32;
    for &v in x.iter() {
        let d = v - mean;
        sq += d * d;
    }
    let std = math::sqrt(sq / (n - 1.0));
    let denom = std + 1e-8;
    for v in x.iter_mut() {
        *v = (*v - mean) / denom;
    }
}

/// Fisher–Yates (Durstenfeld): for `i` from `n − 1` down to 1, swap `i` with
/// `rng.below(i + 1)` (the shuffle of [`crate::learn::ppo`]).
fn shuffle(x: &mut [u32], rng: &mut Rng) {
    for i in (1..x.len()).rev() {
        let j = rng.below(i as u32 + 1) as usize;
        x.swap(i, j);
    }
}

#[cfg(test)]
mod tests {
    // The references here are f64 computed with std's methods: an independent check of the
    // f32 code within stated tolerances, never part of a result, so platform differences
    // in them do not matter (the determinism contract concerns the code under test).
    #![allow(clippy::disallowed_methods)]

    use super::*;
    use crate::learn::gae;
    use crate::policy::feudal::tests::{forward_f64, logits_f64, params, small};
    use crate::policy::feudal::{Goals, One};
    use crate::policy::net::Mode;
    use crate::rng::Purpose;
    use crate::trace::Fnv64;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    /// Caller storage for a learner.
    struct Store {
        params: Vec<f32>,
        m: Vec<f32>,
        v: Vec<f32>,
        work: Vec<f32>,
    }

    impl Store {
        fn new(shape: &Shape, cfg: &Config, seed: u64) -> Store {
            let n = shape.param_count();
            Store {
                params: params(shape, seed),
                m: vec![0.0; n],
                v: vec![0.0; n],
                work: vec![0.0; workspace_len(shape, cfg.ppo.minibatch as usize)],
            }
        }
    }

    /// Owned rollout data.
    #[derive(Clone)]
    struct Data {
        obs: Vec<f32>,
        actions: Vec<u32>,
        logp: Vec<f32>,
        values: Vec<f32>,
        advantages: Vec<f32>,
        returns: Vec<f32>,
        goals: Vec<f32>,
        slices: Vec<f32>,
        slice_logp: Vec<f32>,
        manager_values: Vec<f32>,
        manager_advantages: Vec<f32>,
        manager_returns: Vec<f32>,
        /// The intrinsic reward of each step (0 at an episode's last step: no next state).
        intrinsic: Vec<f32>,
    }

    impl Data {
        fn rollout(&self) -> Rollout<'_> {
            Rollout {
                obs: &self.obs,
                actions: &self.actions,
                logp: &self.logp,
                values: &self.values,
                advantages: &self.advantages,
                returns: &self.returns,
                goals: &self.goals,
                slices: &self.slices,
                slice_logp: &self.slice_logp,
                manager_values: &self.manager_values,
                manager_advantages: &self.manager_advantages,
                manager_returns: &self.manager_returns,
            }
        }
    }

    /// Acts `n` steps on random observations (episodes of `episode` steps, the goal state
    /// reset at each start) with the current parameters, storing what a collector stores.
    fn act(shape: &Shape, p: &[f32], n: usize, episode: usize, rng: &mut Rng) -> Data {
        let (o, g) = (shape.obs as usize, shape.goal as usize);
        let obs: Vec<f32> = (0..n * o).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
        let mut d = Data {
            obs,
            actions: vec![],
            logp: vec![],
            values: vec![],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
            goals: vec![],
            slices: vec![],
            slice_logp: vec![],
            manager_values: vec![],
            manager_advantages: vec![0.0; n],
            manager_returns: vec![0.0; n],
            intrinsic: vec![0.0; n],
        };
        let ls = feudal::log_std(shape, p).unwrap();
        let mut goals = Goals::new(shape);
        let mut one = One::new(shape);
        for t in 0..n {
            feudal::forward_one(shape, p, &d.obs[t * o..(t + 1) * o], &mut one).unwrap();
            if t % episode == 0 {
                goals.reset();
            } else {
                d.intrinsic[t - 1] = goals.intrinsic(one.row().s()).unwrap();
            }
            let c = feudal::act(ls, one.row(), &mut goals, Mode::Sample, rng).unwrap();
            d.actions.extend_from_slice(&c.actions);
            d.logp.push(c.logp);
            d.values.push(one.row().worker_value());
            d.goals.extend_from_slice(c.goal());
            d.slices.extend_from_slice(c.slice());
            d.slice_logp.push(c.slice_logp);
            d.manager_values.push(one.row().manager_value());
        }
        assert_eq!(d.goals.len(), n * g);
        d
    }

    /// Advantage normalisation in f64 (unbiased standard deviation).
    fn normalized_f64(x: &[f32], on: bool) -> Vec<f64> {
        let mut v: Vec<f64> = x.iter().map(|&a| a as f64).collect();
        if on {
            let n = v.len() as f64;
            let mean = v.iter().sum::<f64>() / n;
            let std =
                libm::sqrt(v.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / (n - 1.0));
            for a in v.iter_mut() {
                *a = (*a - mean) / (std + 1e-8);
            }
        }
        v
    }

    /// The combined loss of the whole rollout as one minibatch, in f64, from the definition.
    fn loss_f64(cfg: &Config, shape: &Shape, p: &[f64], d: &Data) -> f64 {
        let c = &cfg.ppo;
        let n = d.logp.len();
        let g = shape.goal as usize;
        let x: Vec<f64> = d.obs.iter().map(|&v| v as f64).collect();
        let rows = forward_f64(shape, p, &x);
        let adv = normalized_f64(&d.advantages, c.normalize_advantages);
        let m_adv = normalized_f64(&d.manager_advantages, c.normalize_advantages);
        let eps = c.clip as f64;
        let l = shape.layout();
        let log_std = &p[l.log_std..l.worker];
        let surrogate =
            |a: f64, ratio: f64| (-a * ratio).max(-a * ratio.clamp(1.0 - eps, 1.0 + eps));
        let value = |v: f64, old: f64, ret: f64| match c.clip_value {
            None => (v - ret) * (v - ret),
            Some(cv) => {
                let vc = old + (v - old).clamp(-(cv as f64), cv as f64);
                ((v - ret) * (v - ret)).max((vc - ret) * (vc - ret))
            }
        };
        let (mut pi, mut vl, mut ent, mut m_pi, mut m_vl) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for (s, row) in rows.iter().enumerate() {
            let goal: Vec<f64> = d.goals[s * g..(s + 1) * g]
                .iter()
                .map(|&v| v as f64)
                .collect();
            let logits = logits_f64(&row.worker, &goal);
            let mut logp = 0.0;
            for h in 0..HEADS {
                let z = &logits[2 * h..2 * h + 2];
                let lse = libm::log(z.iter().map(|&v| libm::exp(v)).sum::<f64>());
                logp += z[d.actions[s * HEADS + h] as usize] - lse;
                ent -= z
                    .iter()
                    .map(|v| libm::exp(v - lse) * (v - lse))
                    .sum::<f64>();
            }
            pi += surrogate(adv[s], libm::exp(logp - d.logp[s] as f64));
            let v_w = row.worker[row.worker.len() - 1];
            vl += value(v_w, d.values[s] as f64, d.returns[s] as f64);
            let mut m_logp = 0.0;
            for (j, &ls) in log_std.iter().enumerate() {
                let sigma = libm::exp(ls);
                let dz = d.slices[s * g + j] as f64 - row.mu[j];
                m_logp += -dz * dz / (2.0 * sigma * sigma)
                    - ls
                    - 0.5 * libm::log(2.0 * core::f64::consts::PI);
            }
            m_pi += surrogate(m_adv[s], libm::exp(m_logp - d.slice_logp[s] as f64));
            m_vl += value(
                row.manager_value,
                d.manager_values[s] as f64,
                d.manager_returns[s] as f64,
            );
        }
        let m_ent: f64 = log_std
            .iter()
            .map(|l| 0.5 + 0.5 * libm::log(2.0 * core::f64::consts::PI) + l)
            .sum();
        let nf = n as f64;
        pi / nf + c.vf_coef as f64 * vl / nf - c.ent_coef as f64 * ent / nf
            + m_pi / nf
            + cfg.manager_vf_coef as f64 * m_vl / nf
            - cfg.manager_ent_coef as f64 * m_ent
    }

    #[test]
    fn the_combined_loss_gradient_matches_finite_differences() {
        let shape = small();
        for options in [false, true] {
            let cfg = Config {
                ppo: ppo::Config {
                    minibatch: 8,
                    normalize_advantages: options,
                    clip_value: options.then_some(0.2),
                    ent_coef: 0.05,
                    ..ppo::Config::PEN
                },
                manager_ent_coef: 0.03,
                ..Config::PEN
            };
            let mut st = Store::new(&shape, &cfg, 3);
            let l = shape.layout();
            // LayerNorm's gain and bias away from 1 and 0, log_std spread.
            for (k, v) in st.params[l.ln_gain..l.manager].iter_mut().enumerate() {
                *v += 0.1 * (k as f32 - 2.5);
            }
            for (k, v) in st.params[l.log_std..l.worker].iter_mut().enumerate() {
                *v += 0.2 * k as f32;
            }
            let mut d = act(&shape, &st.params, 8, 3, &mut Rng::from_seed(8));
            // Ratios e^δ inside and outside [0.8, 1.2], advantages of both signs, values
            // inside and outside the value clip, for both levels: every branch, none near a
            // kink.
            let deltas = [0.05f32, -0.1, 0.5, -0.6, 0.3, -0.02, 0.12, -0.4];
            let m_deltas = [-0.4f32, 0.3, 0.08, -0.02, -0.5, 0.6, 0.1, -0.15];
            let dvs = [0.05f32, -0.3, 0.1, 0.5, -0.02, 0.25, -0.6, 0.15];
            let advs = [1.0f32, -0.5, 0.8, -1.2, -0.7, 0.3, 2.0, 0.9];
            for s in 0..8 {
                d.logp[s] -= deltas[s];
                d.slice_logp[s] -= m_deltas[s];
                d.values[s] -= dvs[s];
                d.manager_values[s] += dvs[7 - s];
                d.advantages[s] = advs[s];
                d.manager_advantages[s] = -advs[(s + 3) % 8];
                d.returns[s] = (s as f32 - 3.5) * 0.3;
                d.manager_returns[s] = (3.5 - s as f32) * 0.2;
            }
            let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
            let mut learner = Learner::new(cfg, shape, adam, &mut st.work).unwrap();
            let all: Vec<u32> = (0..8).collect();
            let (losses, grads) = learner.gradient(&st.params, &d.rollout(), &all).unwrap();
            let grads = grads.to_vec();
            for part in [losses.worker, losses.manager] {
                assert!(
                    part.clip_fraction > 0.2 && part.clip_fraction < 0.8,
                    "{part:?}"
                );
            }
            let p64: Vec<f64> = st.params.iter().map(|&v| v as f64).collect();
            let l64 = loss_f64(&cfg, &shape, &p64, &d);
            assert!(
                (losses.loss as f64 - l64).abs() < 1e-5,
                "{} vs {l64}",
                losses.loss
            );
            let h = 1e-6;
            for k in 0..p64.len() {
                let (mut up, mut down) = (p64.clone(), p64.clone());
                up[k] += h;
                down[k] -= h;
                let fd = (loss_f64(&cfg, &shape, &up, &d) - loss_f64(&cfg, &shape, &down, &d))
                    / (2.0 * h);
                let err = (grads[k] as f64 - fd).abs();
                assert!(
                    err < 1e-5 + 1e-3 * fd.abs(),
                    "options {options} param {k}: {} vs {fd}",
                    grads[k]
                );
            }
            // Every part of the network gets a gradient (the perception through the
            // manager, LayerNorm included).
            let nonzero = |r: core::ops::Range<usize>| grads[r].iter().any(|&v| v != 0.0);
            assert!(nonzero(l.perception..l.ln_gain));
            assert!(nonzero(l.ln_gain..l.ln_bias) && nonzero(l.ln_bias..l.manager));
            assert!(nonzero(l.manager..l.log_std) && nonzero(l.log_std..l.worker));
            assert!(nonzero(l.worker..l.len));
        }
    }

    /// A one-step bandit: one constant observation, every step a new episode; pressing
    /// "left" (head 0) pays 1. Returns p(left) under the greedy goal before and after.
    fn bandit(cfg: Config, updates: usize) -> (f32, f32) {
        let shape = Shape::new(1, 4, 16, 10).unwrap();
        let mut st = Store::new(&shape, &cfg, 5);
        let p_left = |p: &[f32]| {
            let mut one = One::new(&shape);
            feudal::forward_one(&shape, p, &[1.0], &mut one).unwrap();
            let mut g = [0.0; 4];
            feudal::normalize(one.row().mu(), &mut g);
            let mut logits = [0.0; LOGITS];
            one.row().logits(&g, &mut logits).unwrap();
            let mut lp = [0.0; 2];
            dist::log_softmax(&logits[..2], &mut lp).unwrap();
            math::exp(lp[1])
        };
        let before = p_left(&st.params);
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut st.work).unwrap();
        let mut rng = Rng::stream(1, 0, Purpose::EXPLORE);
        let mut shuffles = Rng::stream(1, 0, Purpose(100));
        let mut indices = vec![0u32; 64];
        for _ in 0..updates {
            let mut d = act(&shape, &st.params, 64, 1, &mut rng);
            // act drew random observations: act again on the constant one.
            d.obs.fill(1.0);
            let mut one = One::new(&shape);
            feudal::forward_one(&shape, &st.params, &[1.0], &mut one).unwrap();
            let ls = feudal::log_std(&shape, &st.params).unwrap();
            let mut goals = Goals::new(&shape);
            for s in 0..64 {
                goals.reset();
                let c = feudal::act(ls, one.row(), &mut goals, Mode::Sample, &mut rng).unwrap();
                d.actions[s * 3..s * 3 + 3].copy_from_slice(&c.actions);
                d.logp[s] = c.logp;
                d.values[s] = one.row().worker_value();
                d.goals[s * 4..s * 4 + 4].copy_from_slice(c.goal());
                d.slices[s * 4..s * 4 + 4].copy_from_slice(c.slice());
                d.slice_logp[s] = c.slice_logp;
                d.manager_values[s] = one.row().manager_value();
                let reward = c.actions[0] as f32;
                d.returns[s] = reward;
                d.advantages[s] = reward - d.values[s];
                d.manager_returns[s] = reward;
                d.manager_advantages[s] = reward - d.manager_values[s];
            }
            learner
                .update(
                    &mut st.params,
                    &d.rollout(),
                    &mut indices,
                    &mut shuffles,
                    0.0,
                )
                .unwrap();
        }
        (before, p_left(&st.params))
    }

    #[test]
    fn a_bandit_learns_the_rewarded_worker_action() {
        let cfg = Config {
            ppo: ppo::Config {
                minibatch: 16,
                epochs: 4,
                lr: 3e-3,
                ..ppo::Config::PEN
            },
            ..Config::PEN
        };
        let (before, after) = bandit(cfg, 15);
        assert!(after > 0.95 && after > before, "{before} -> {after}");
        let cfg = Config {
            ppo: ppo::Config {
                normalize_advantages: true,
                clip_value: Some(0.2),
                max_grad_norm: Some(0.5),
                lr_end: Some(1e-3),
                target_kl: Some(0.1),
                ..cfg.ppo
            },
            ..cfg
        };
        let (before, after) = bandit(cfg, 15);
        assert!(after > 0.95 && after > before, "{before} -> {after}");
    }

    fn digest(values: &[f32]) -> u64 {
        let mut h = Fnv64::new();
        h.f32s(values);
        h.finish()
    }

    #[test]
    fn non_finite_inputs_and_losses_leave_the_parameters_alone() {
        let shape = small();
        let cfg = Config {
            ppo: ppo::Config {
                minibatch: 8,
                ..ppo::Config::PEN
            },
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 9);
        let d = act(&shape, &st.params, 20, 6, &mut Rng::from_seed(1));
        let before = digest(&st.params);
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut st.work).unwrap();
        let mut indices = vec![0u32; 20];
        let mut rng = Rng::from_seed(2);
        let mut bad = d.clone();
        bad.obs[5] = f32::NAN;
        assert_eq!(
            learner.update(&mut st.params, &bad.rollout(), &mut indices, &mut rng, 0.0),
            Err(Error::NonFiniteInput {
                buffer: Buffer::Obs,
                index: 5
            })
        );
        let mut bad = d.clone();
        bad.goals[7] = f32::INFINITY;
        assert_eq!(
            learner.update(&mut st.params, &bad.rollout(), &mut indices, &mut rng, 0.0),
            Err(Error::NonFiniteInput {
                buffer: Buffer::Goals,
                index: 7
            })
        );
        let mut bad = d.clone();
        bad.manager_advantages[19] = f32::NAN;
        assert_eq!(
            learner.update(&mut st.params, &bad.rollout(), &mut indices, &mut rng, 0.0),
            Err(Error::NonFiniteInput {
                buffer: Buffer::ManagerAdvantages,
                index: 19
            })
        );
        // Finite inputs whose loss overflows: (V_M − R_M)² = ∞ at the first minibatch.
        let mut huge = d.clone();
        huge.manager_returns[0] = 3e38;
        huge.manager_returns[19] = -3e38;
        assert_eq!(
            learner.update(&mut st.params, &huge.rollout(), &mut indices, &mut rng, 0.0),
            Err(Error::NonFinite {
                epoch: 0,
                minibatch: 0
            })
        );
        // Parameters that are already NaN (LayerNorm's gain): the loss is NaN, nothing steps.
        let mut nan_params = st.params.clone();
        nan_params[shape.layout().ln_gain] = f32::NAN;
        assert!(matches!(
            learner.update(&mut nan_params, &d.rollout(), &mut indices, &mut rng, 0.0),
            Err(Error::NonFinite { .. })
        ));
        assert_eq!(learner.adam().state(), adam::State::START);
        assert!(learner.adam().m().iter().all(|&m| m == 0.0));
        assert_eq!(digest(&st.params), before);
        // And a good rollout still trains.
        let stats = learner
            .update(&mut st.params, &d.rollout(), &mut indices, &mut rng, 0.0)
            .unwrap();
        assert_ne!(digest(&st.params), before);
        // 20 samples in minibatches of 8: 8, 8, 4 per epoch (the last one kept).
        assert_eq!((stats.epochs, stats.minibatches), (10, 30));
    }

    #[test]
    fn the_kl_target_stops_before_the_step() {
        let shape = small();
        let cfg = Config {
            ppo: ppo::Config {
                minibatch: 8,
                lr: 1e-2,
                target_kl: Some(1e-9),
                ..ppo::Config::PEN
            },
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 9);
        let mut d = act(&shape, &st.params, 24, 5, &mut Rng::from_seed(1));
        for (s, a) in d.advantages.iter_mut().enumerate() {
            *a = if s % 2 == 0 { 1.0 } else { -1.0 };
        }
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut st.work).unwrap();
        let mut indices = vec![0u32; 24];
        let stats = learner
            .update(
                &mut st.params,
                &d.rollout(),
                &mut indices,
                &mut Rng::from_seed(3),
                0.0,
            )
            .unwrap();
        // The first minibatch sees the old policy (both ratios 1: KL 0, the same bits as
        // acting) and steps; the second sees a moved policy and stops without stepping.
        assert!(stats.early_stop);
        assert_eq!((stats.epochs, stats.minibatches), (1, 1));
        assert_eq!(learner.adam().state().step, 1);
        assert!(stats.worker.approx_kl + stats.manager.approx_kl > 0.0);
    }

    #[test]
    fn the_first_minibatch_sees_ratios_of_exactly_one() {
        let shape = Shape::PEN;
        let cfg = Config::PEN;
        let mut st = Store::new(&shape, &cfg, 4);
        let d = act(&shape, &st.params, 40, 13, &mut Rng::from_seed(6));
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut st.work).unwrap();
        let all: Vec<u32> = (0..40).collect();
        let (l, _) = learner.gradient(&st.params, &d.rollout(), &all).unwrap();
        assert_eq!((l.worker.approx_kl, l.manager.approx_kl), (0.0, 0.0));
        assert_eq!(
            (l.worker.clip_fraction, l.manager.clip_fraction),
            (0.0, 0.0)
        );
    }

    #[test]
    fn bad_rollouts_are_refused() {
        let shape = small();
        let cfg = Config {
            ppo: ppo::Config {
                minibatch: 8,
                ..ppo::Config::PEN
            },
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 9);
        let d = act(&shape, &st.params, 10, 4, &mut Rng::from_seed(1));
        {
            let (mut m, mut v) = (vec![0.0; 3], vec![0.0; 3]);
            let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
            assert!(matches!(
                Learner::new(cfg, shape, adam, &mut st.work),
                Err(Error::Length {
                    buffer: Buffer::Params,
                    ..
                })
            ));
        }
        {
            let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
            let bad = Config {
                manager_vf_coef: f32::NAN,
                ..cfg
            };
            assert_eq!(
                Learner::new(bad, shape, adam, &mut st.work).err(),
                Some(Error::Config)
            );
        }
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut st.work).unwrap();
        let mut rng = Rng::from_seed(2);
        let mut wrong = d.clone();
        wrong.actions[7] = 2;
        assert_eq!(
            learner.update(
                &mut st.params,
                &wrong.rollout(),
                &mut [0; 10],
                &mut rng,
                0.0
            ),
            Err(Error::BadAction {
                sample: 2,
                head: 1,
                action: 2
            })
        );
        let mut short = d.clone();
        short.slices.pop();
        assert_eq!(
            learner.update(
                &mut st.params,
                &short.rollout(),
                &mut [0; 10],
                &mut rng,
                0.0
            ),
            Err(Error::Length {
                buffer: Buffer::Slices,
                needed: 30,
                got: 29
            })
        );
        assert!(matches!(
            learner.update(&mut st.params, &d.rollout(), &mut [0; 9], &mut rng, 0.0),
            Err(Error::Length {
                buffer: Buffer::Indices,
                ..
            })
        ));
        assert_eq!(
            learner.gradient(&st.params, &d.rollout(), &[3, 10]).err(),
            Some(Error::BadSample { sample: 10 })
        );
        learner.config.ppo.minibatch = 9; // the workspace was sized for 8
        assert!(matches!(
            learner.update(&mut st.params, &d.rollout(), &mut [0; 10], &mut rng, 0.0),
            Err(Error::Length {
                buffer: Buffer::Work,
                ..
            })
        ));
    }

    /// Every target must compute these same bits: a fixed-seed init of Pen Football's
    /// feudal network, rollouts acted with it (goal states, intrinsic rewards, two GAE
    /// passes) and three updates with every option on, digested (FNV-1a over little-endian
    /// bits) with the optimiser's moments and the statistics.
    #[test]
    fn pinned_digest_after_init_and_updates() {
        let shape = Shape::PEN;
        let cfg = Config {
            ppo: ppo::Config {
                minibatch: 64,
                epochs: 3,
                normalize_advantages: true,
                clip_value: Some(0.2),
                max_grad_norm: Some(0.5),
                lr_end: Some(3e-5),
                ..ppo::Config::PEN
            },
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 42);
        let mut h = Fnv64::new();
        h.f32s(&st.params);
        let init_digest = h.finish();
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, adam, &mut st.work).unwrap();
        let mut explore = Rng::stream(42, 0, Purpose::EXPLORE);
        let mut shuffles = Rng::stream(42, 0, Purpose(100));
        let n = 200usize;
        let mut indices = vec![0u32; n];
        for update in 0..3 {
            // One environment, episodes of 37 steps (the last one cut by the rollout).
            let mut d = act(&shape, &st.params, n, 37, &mut explore);
            // Synthetic extrinsic rewards: pressing "right" pays the first observation.
            let extrinsic: Vec<f32> = (0..n)
                .map(|s| d.actions[s * 3 + 1] as f32 * d.obs[s * 12])
                .collect();
            let worker_rewards: Vec<f32> = extrinsic
                .iter()
                .zip(&d.intrinsic)
                .map(|(r, i)| r + i)
                .collect();
            let terminated: Vec<u8> = (0..n).map(|s| (s % 37 == 36) as u8).collect();
            let none = vec![0u8; n];
            let g = gae::Config::PEN;
            let run = |rewards: &[f32], values: &[f32], last: f32| {
                let r = gae::Rollout {
                    n_envs: 1,
                    rewards,
                    values,
                    terminated: &terminated,
                    truncated: &none,
                    final_values: &[],
                    last_values: &[last],
                };
                let (mut adv, mut ret) = (vec![0.0; n], vec![0.0; n]);
                gae::compute(&g, &r, &mut adv, &mut ret).unwrap();
                (adv, ret)
            };
            (d.advantages, d.returns) = run(&worker_rewards, &d.values, 0.1);
            (d.manager_advantages, d.manager_returns) = run(&extrinsic, &d.manager_values, -0.1);
            let stats = learner
                .update(
                    &mut st.params,
                    &d.rollout(),
                    &mut indices,
                    &mut shuffles,
                    update as f32 / 3.0,
                )
                .unwrap();
            for part in [stats.worker, stats.manager] {
                for v in [
                    part.loss,
                    part.policy,
                    part.value,
                    part.entropy,
                    part.approx_kl,
                    part.clip_fraction,
                ] {
                    h.f32(v);
                }
            }
            h.f32(stats.grad_norm);
            h.f32(stats.lr);
            h.u32(stats.minibatches);
            h.f32s(&d.intrinsic);
        }
        h.f32s(&st.params);
        h.f32s(learner.adam().m());
        h.f32s(learner.adam().v());
        let got = h.finish();
        std::println!("feudal digest: init {init_digest:#018x}, after updates {got:#018x}");
        assert_eq!(init_digest, 0xb151_98cf_3cb1_0121);
        assert_eq!(got, 0x369f_2de1_2f2b_948c);
    }
}
