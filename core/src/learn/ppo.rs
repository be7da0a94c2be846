//! Proximal policy optimisation with the clipped surrogate (Schulman, Wolski, Dhariwal,
//! Radford and Klimov, "Proximal Policy Optimization Algorithms", 2017, eq. 7 and 9) for an
//! [`mlp`] whose outputs are the logits of factored categorical [`Heads`] followed by one
//! value (a shared trunk, as Pen Football's `ActorCriticMLPPolicy`).
//!
//! One [`Learner::update`] runs `epochs` passes over a rollout held in caller slices. Each
//! epoch shuffles the sample indices (Fisher–Yates with the caller's [`Rng`], continuing
//! from the previous epoch's order; the indices start as `0..n` at every update) and cuts
//! them into minibatches of `minibatch` samples, the last one partial when `n` is not a
//! multiple (kept, as Stable-Baselines3 does). Per minibatch, with `r = exp(log π(a|s) −
//! log π_old(a|s))`, `A` the advantage, `R` the return and `V` the value output:
//!
//! ```text
//! L = mean(max(−A·r, −A·clip(r, 1 − ε, 1 + ε)))     policy
//!   + vf_coef · mean((V − R)²)                       value (no ½, as the reference)
//!   − ent_coef · mean(Σ_heads H)                      entropy
//! ```
//!
//! then one batched forward, the gradient of `L` with respect to the outputs (each sample's
//! term divided by the minibatch size, as `mean` does), one batched backward, optional
//! gradient-norm clipping and one [`Adam`] step. Where two branches of a `max` are equal
//! the gradient is split between them, as PyTorch's `torch.max(a, b)` does; `clip` passes
//! the gradient inside `[1 − ε, 1 + ε]`, bounds included.
//!
//! Options (all off in [`Config::PEN`], the reference of pen-football.md §14):
//! - **advantage normalisation**: per minibatch, `(A − mean) / (std + 1e-8)` with the
//!   unbiased standard deviation (`torch.std`), skipped for a minibatch of one sample —
//!   what Stable-Baselines3 and CleanRL do;
//! - **value clipping** (`clip_value = Some(c)`): `max((V − R)², (V_old + clip(V − V_old,
//!   −c, c) − R)²)` in place of `(V − R)²`;
//! - **gradient-norm clipping** ([`adam::clip_grad_norm`], PyTorch semantics);
//! - **linear learning-rate schedule**: `lr · (1 − progress) + lr_end · progress` (exact at
//!   both ends), `progress ∈ [0, 1]` given by the caller per update;
//! - **target-KL early stop**: each minibatch's `approx_kl = mean((r − 1) − log r)` is
//!   computed in its forward pass, before its step; when it exceeds `target_kl`, that
//!   minibatch takes no step and the update ends (no further minibatches or epochs), as
//!   Stable-Baselines3 does (which compares against `1.5 · target_kl`: pass that if you
//!   want its behaviour).
//!
//! # Chunks (data-parallel, deterministic)
//!
//! With `chunks = K`, each minibatch of `b` samples (in its shuffled order) is cut into `K`
//! contiguous chunks by [`par::chunk`] (the first `b mod K` chunks one sample longer; when
//! `b < K` the last ones are empty and contribute nothing). First, on the calling thread,
//! the minibatch's advantages are gathered and, when asked, normalised with the whole
//! minibatch's mean and standard deviation (sums in index order). Then every chunk is one
//! job for a [`Runner`]: it gathers its observations, runs its own forward pass, computes
//! each of its samples' loss terms and output gradients (divided by `b`, the whole
//! minibatch's size) with per-chunk sums of the loss terms in sample order, and runs its
//! own backward into its own zeroed gradient. Then, in chunk order, the chunks' sums are
//! added (chunk 0's, plus chunk 1's, …; the clip count is an integer) and divided by `b`,
//! and their gradients are added elementwise into chunk 0's (`g₀ + g₁ + …`, one rounding
//! per addition, left to right); clipping and the Adam step follow as above. The loss is
//! the same function of the parameters for every `K` (the rows' sums are merely
//! associated differently), so the bits depend on `K` — a configuration value — and never
//! on the runner: [`Learner::update`] runs the chunks in order on the calling thread,
//! [`Learner::update_with`] hands them to any runner (soccerlab-std's `exec::Threads`),
//! and both give the same bits. `K = 1` is the plain computation above, with the same bits
//! as before chunks existed (a forward row does not depend on its batch, and the backward
//! adds rows in order into a zeroed gradient).
//!
//! Everything is deterministic: the shuffle is the only randomness, sums run in index order
//! (within a chunk, then over the chunks in chunk order), and the network arithmetic is
//! [`mlp`]'s. A minibatch whose loss or gradient is not finite stops the update with
//! [`Error::NonFinite`] **before** its step; the inputs are checked for finiteness before
//! anything moves. (Each chunk job runs its backward right after its forward, so a
//! minibatch that the loss check or the KL target stops has computed a gradient that is
//! then dropped: time, not bits.)

use crate::learn::adam::{self, Adam};
use crate::learn::par::{self, Runner};
use crate::math;
use crate::policy::dist::{self, Heads};
use crate::policy::mlp::{self, Shape};
use crate::rng::Rng;
use core::fmt;
use core::ops::Range;

/// The hyperparameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Clip range ε of the probability ratio.
    pub clip: f32,
    /// Weight of the value loss.
    pub vf_coef: f32,
    /// Weight of the entropy bonus (entropy summed over heads).
    pub ent_coef: f32,
    /// Passes over the rollout.
    pub epochs: u32,
    /// Samples per minibatch (the last one of an epoch may hold fewer).
    pub minibatch: u32,
    /// Adam learning rate (at progress 0).
    pub lr: f32,
    /// Learning rate at progress 1 for a linear schedule; `None` keeps `lr`.
    pub lr_end: Option<f32>,
    /// Normalise advantages per minibatch.
    pub normalize_advantages: bool,
    /// Clip the value around the rollout's value by this much.
    pub clip_value: Option<f32>,
    /// Clip the global gradient norm to this.
    pub max_grad_norm: Option<f32>,
    /// Stop the update when a minibatch's approximate KL divergence exceeds this.
    pub target_kl: Option<f32>,
    /// Chunks each minibatch's rows are cut into, each with its own forward, backward and
    /// gradient, the gradients summed in chunk order (module docs, "Chunks"):
    /// `1..=min(minibatch, 64)`. 1 is the plain minibatch gradient. Part of the
    /// configuration because it changes the bits (the sum runs in another order), not the
    /// threads: they never change a bit.
    pub chunks: u32,
}

impl Config {
    /// Pen Football's reference PPO (pen-football.md §14): clip 0.2, vf_coef 0.5, ent_coef
    /// 0.01, 10 epochs, minibatch 256, Adam lr 3e-4, no options; one chunk.
    pub const PEN: Config = Config {
        clip: 0.2,
        vf_coef: 0.5,
        ent_coef: 0.01,
        epochs: 10,
        minibatch: 256,
        lr: 3e-4,
        lr_end: None,
        normalize_advantages: false,
        clip_value: None,
        max_grad_norm: None,
        target_kl: None,
        chunks: 1,
    };

    /// The learning rate at `progress` (clamped to `[0, 1]`; NaN counts as 0).
    ///
    /// ```
    /// use soccerlab_core::learn::ppo::Config;
    /// let c = Config { lr_end: Some(3e-5), ..Config::PEN };
    /// assert_eq!(c.lr_at(0.0), 3e-4);
    /// assert_eq!(c.lr_at(1.0), 3e-5);
    /// assert!((c.lr_at(0.5) - 1.65e-4).abs() < 1e-10);
    /// assert_eq!(Config::PEN.lr_at(0.5), 3e-4);
    /// ```
    pub fn lr_at(&self, progress: f32) -> f32 {
        let p = if progress > 1.0 {
            1.0
        } else if progress > 0.0 {
            progress
        } else {
            0.0
        };
        match self.lr_end {
            Some(end) => self.lr * (1.0 - p) + end * p,
            None => self.lr,
        }
    }
}

/// One rollout of `n` samples in caller slices (`n` = `logp.len()`).
#[derive(Clone, Copy, Debug)]
pub struct Rollout<'a> {
    /// Observations, `n × inputs`.
    pub obs: &'a [f32],
    /// Actions, `n × heads`, one per head.
    pub actions: &'a [u32],
    /// Log-probability of the actions when they were taken.
    pub logp: &'a [f32],
    /// Value output when they were taken (for value clipping).
    pub values: &'a [f32],
    /// Advantages (e.g. from [`crate::learn::gae`]).
    pub advantages: &'a [f32],
    /// Return targets of the value.
    pub returns: &'a [f32],
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The parameters.
    Params,
    /// The observations.
    Obs,
    /// The actions.
    Actions,
    /// The old log-probabilities.
    Logp,
    /// The old values.
    Values,
    /// The advantages.
    Advantages,
    /// The returns.
    Returns,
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
    /// The network shape is invalid.
    Shape(mlp::Error),
    /// The heads need a value output and `shape.outputs == heads.outputs()`.
    Heads {
        /// Outputs of the heads (logits + value).
        heads: u32,
        /// Outputs of the network.
        outputs: u32,
    },
    /// The heads declare no value output.
    NoValue,
    /// A distribution function refused (cannot happen after the rollout's checks).
    Dist(dist::Error),
    /// `minibatch` or `epochs` is 0, `chunks` is outside `1..=min(minibatch, 64)`, or a
    /// coefficient is not finite.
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
    /// An action outside its head.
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
    /// A minibatch's loss or gradient is NaN or infinite (a squared gradient norm above
    /// `f32::MAX` counts); its step was not taken and the parameters are those after the
    /// previous minibatch.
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
            Error::Shape(e) => write!(f, "network: {e}"),
            Error::Heads { heads, outputs } => write!(
                f,
                "the heads read {heads} outputs (logits and value), the network has {outputs}"
            ),
            Error::NoValue => write!(f, "PPO needs a value output after the logits"),
            Error::Dist(e) => write!(f, "distribution: {e}"),
            Error::Config => write!(
                f,
                "PPO needs epochs >= 1, minibatch >= 1, chunks in 1..=min(minibatch, 64) and finite coefficients"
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

/// The terms of one minibatch's loss, each a mean over its samples.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Losses {
    /// The whole loss `policy + vf_coef · value − ent_coef · entropy`.
    pub loss: f32,
    /// The clipped surrogate (negated: lower is better).
    pub policy: f32,
    /// The value loss (clipped when value clipping is on).
    pub value: f32,
    /// The entropy, summed over heads.
    pub entropy: f32,
    /// `mean((r − 1) − log r)`.
    pub approx_kl: f32,
    /// Share of samples with `|r − 1| > ε`.
    pub clip_fraction: f32,
}

/// What an update did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// Policy loss, mean over the minibatches evaluated (including one that stopped the
    /// update on the KL target, as Stable-Baselines3 logs).
    pub policy_loss: f32,
    /// Value loss, same mean.
    pub value_loss: f32,
    /// Entropy, same mean.
    pub entropy: f32,
    /// Approximate KL divergence, same mean.
    pub approx_kl: f32,
    /// Clip fraction, same mean.
    pub clip_fraction: f32,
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
/// samples cut into `chunks` chunks (module docs; 0 counts as 1): the minibatch's
/// advantages, then per chunk of up to `⌈minibatch / chunks⌉` rows the gathered
/// observations, the forward workspace, the outputs and their gradient, the backward
/// scratch and one gradient of every parameter.
///
/// ```
/// use soccerlab_core::{learn::ppo, policy::mlp::Shape};
/// let shape = Shape::new(12, &[128, 128], 7).unwrap();
/// // Two chunks of 128 rows need one more gradient (and weight scratch) than one of 256.
/// let (one, two) = (ppo::workspace_len(&shape, 256, 1), ppo::workspace_len(&shape, 256, 2));
/// assert!(two > one + shape.param_count());
/// ```
pub fn workspace_len(shape: &Shape, minibatch: usize, chunks: usize) -> usize {
    let chunks = chunks.max(1);
    let cap = par::capacity(minibatch, chunks);
    minibatch.saturating_add(chunks.saturating_mul(chunk_len(shape, cap)))
}

/// Values of one chunk's part of the workspace, for up to `cap` rows.
fn chunk_len(shape: &Shape, cap: usize) -> usize {
    let (n_in, n_out) = (shape.inputs as usize, shape.outputs as usize);
    cap.saturating_mul(n_in + 2 * n_out)
        .saturating_add(shape.workspace_len(cap))
        .saturating_add(shape.scratch_len(cap))
        .saturating_add(shape.param_count())
}

/// One chunk's part of the workspace cut into its parts.
struct Parts<'w> {
    obs: &'w mut [f32],
    acts: &'w mut [f32],
    out: &'w mut [f32],
    d_out: &'w mut [f32],
    scratch: &'w mut [f32],
    grads: &'w mut [f32],
}

/// Cuts one chunk's part (at least [`chunk_len`]`(shape, cap)` values, checked by the
/// caller) for up to `cap` rows.
fn split<'w>(work: &'w mut [f32], shape: &Shape, cap: usize) -> Parts<'w> {
    let (n_in, n_out) = (shape.inputs as usize, shape.outputs as usize);
    let (obs, rest) = work.split_at_mut(cap * n_in);
    let (acts, rest) = rest.split_at_mut(shape.workspace_len(cap));
    let (out, rest) = rest.split_at_mut(cap * n_out);
    let (d_out, rest) = rest.split_at_mut(cap * n_out);
    let (scratch, rest) = rest.split_at_mut(shape.scratch_len(cap));
    let grads = &mut rest[..shape.param_count()];
    Parts {
        obs,
        acts,
        out,
        d_out,
        scratch,
        grads,
    }
}

/// Per-chunk sums of the loss terms (over the chunk's rows, in row order).
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    policy: f32,
    value: f32,
    entropy: f32,
    approx_kl: f32,
    clipped: u32,
}

/// One chunk of a minibatch: its rows (positions in the minibatch's sample list), its part
/// of the workspace, and what it computed.
struct Job<'w> {
    rows: Range<usize>,
    work: &'w mut [f32],
    out: Result<Sums, Error>,
}

/// What every chunk of one minibatch reads.
struct Minibatch<'c> {
    config: Config,
    shape: Shape,
    heads: Heads,
    /// Rows each chunk's part of the workspace is cut for.
    cap: usize,
    params: &'c [f32],
    rollout: &'c Rollout<'c>,
    samples: &'c [u32],
    /// The minibatch's advantages, normalised over the whole minibatch when asked.
    adv: &'c [f32],
}

impl Minibatch<'_> {
    /// One chunk: gather its observations, forward, the loss gradient of each row (each
    /// term divided by the whole minibatch's size), backward into its own zeroed gradient.
    fn chunk(&self, rows: Range<usize>, work: &mut [f32]) -> Result<Sums, Error> {
        let mut sums = Sums::default();
        let b = rows.len();
        if b == 0 {
            return Ok(sums);
        }
        let (cfg, shape, heads, r) = (self.config, self.shape, self.heads, self.rollout);
        let (n_in, n_out) = (shape.inputs as usize, shape.outputs as usize);
        let n_heads = heads.count();
        let n_logits = heads.logits();
        let samples = &self.samples[rows.clone()];
        let adv = &self.adv[rows];
        let p = split(work, &shape, self.cap);
        let obs = &mut p.obs[..b * n_in];
        for (row, &s) in obs.chunks_exact_mut(n_in).zip(samples) {
            let s = s as usize;
            row.copy_from_slice(&r.obs[s * n_in..(s + 1) * n_in]);
        }
        let obs = &*obs;
        let out = &mut p.out[..b * n_out];
        mlp::forward(&shape, self.params, obs, b, p.acts, out).map_err(Error::Shape)?;

        let nf = self.samples.len() as f32;
        let (lo, hi) = (1.0 - cfg.clip, 1.0 + cfg.clip);
        let d_out = &mut p.d_out[..b * n_out];
        for (i, &s) in samples.iter().enumerate() {
            let s = s as usize;
            let row = &out[i * n_out..(i + 1) * n_out];
            let d_row = &mut d_out[i * n_out..(i + 1) * n_out];
            let (logits, value) = (&row[..n_logits], row[n_logits]);
            let actions = &r.actions[s * n_heads..(s + 1) * n_heads];
            let (old_logp, a) = (r.logp[s], adv[i]);
            // Policy: max(−A·r, −A·clip(r)), its gradient with respect to log π (through
            // ∂r/∂ log π = r) known once log π is: one pass of `grad_with`.
            let mut policy = (0.0f32, 0.0f32, 0.0f32); // (loss, ratio, log ratio)
            let ent_coef = -cfg.ent_coef / nf;
            let (_, ent) = heads
                .grad_with(logits, actions, &mut d_row[..n_logits], |logp, _| {
                    let log_ratio = logp - old_logp;
                    let ratio = math::exp(log_ratio);
                    let (pg, d_logp) = surrogate(a, ratio, lo, hi);
                    policy = (pg, ratio, log_ratio);
                    (d_logp / nf, ent_coef)
                })
                .map_err(Error::Dist)?;
            let (pg, ratio, log_ratio) = policy;

            // Value: (V − R)², or the clipped variant.
            let ret = r.returns[s];
            let diff = value - ret;
            let (vl, d_value) = match cfg.clip_value {
                None => (diff * diff, 2.0 * diff),
                Some(c) => {
                    let dv = value - r.values[s];
                    let (dv_c, passes) = if dv < -c {
                        (-c, false)
                    } else if dv > c {
                        (c, false)
                    } else {
                        (dv, true)
                    };
                    let diff_c = (r.values[s] + dv_c) - ret;
                    let g_c = if passes { 2.0 * diff_c } else { 0.0 };
                    max_with_grad(diff * diff, 2.0 * diff, diff_c * diff_c, g_c)
                }
            };
            d_row[n_logits] = cfg.vf_coef * d_value / nf;

            sums.policy += pg;
            sums.value += vl;
            sums.entropy += ent;
            sums.approx_kl += (ratio - 1.0) - log_ratio;
            if math::abs(ratio - 1.0) > cfg.clip {
                sums.clipped += 1;
            }
        }
        p.grads.fill(0.0);
        mlp::backward(
            &shape,
            self.params,
            obs,
            b,
            p.acts,
            d_out,
            p.grads,
            p.scratch,
        )
        .map_err(Error::Shape)?;
        Ok(sums)
    }
}

/// A PPO learner: the configuration, the network's shape and heads, the optimiser and the
/// workspace. The parameters stay with the caller, who acts with them between updates.
///
/// ```
/// use soccerlab_core::learn::{adam::{self, Adam}, ppo};
/// use soccerlab_core::policy::{dist::Heads, mlp};
/// let shape = mlp::Shape::new(12, &[128, 128], 7).unwrap();
/// let cfg = ppo::Config::PEN;
/// let n = shape.param_count();
/// let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
/// let mut work = vec![0.0; ppo::workspace_len(&shape, cfg.minibatch as usize, 1)];
/// let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
/// let learner = ppo::Learner::new(cfg, shape, Heads::PEN, adam, &mut work).unwrap();
/// # let _ = learner;
/// ```
#[derive(Debug)]
pub struct Learner<'a> {
    /// The hyperparameters (may change between updates, e.g. an entropy schedule; the
    /// workspace must fit `minibatch` and `chunks`).
    pub config: Config,
    shape: Shape,
    heads: Heads,
    adam: Adam<'a>,
    work: &'a mut [f32],
}

impl<'a> Learner<'a> {
    /// Checks that the heads read the network's outputs (logits, then one value), that the
    /// optimiser covers every parameter and that `work` holds [`workspace_len`] values.
    pub fn new(
        config: Config,
        shape: Shape,
        heads: Heads,
        adam: Adam<'a>,
        work: &'a mut [f32],
    ) -> Result<Self, Error> {
        shape.validate().map_err(Error::Shape)?;
        if !heads.has_value() {
            return Err(Error::NoValue);
        }
        if heads.outputs() != shape.outputs as usize {
            return Err(Error::Heads {
                heads: heads.outputs() as u32,
                outputs: shape.outputs as u32,
            });
        }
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
            heads,
            adam,
            work,
        };
        learner.check_config()?;
        Ok(learner)
    }

    /// The network shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The heads.
    pub fn heads(&self) -> Heads {
        self.heads
    }

    /// The optimiser (its state and moments are what a checkpoint saves).
    pub fn adam(&self) -> &Adam<'a> {
        &self.adam
    }

    fn check_config(&self) -> Result<(), Error> {
        let c = &self.config;
        let finite = [c.clip, c.vf_coef, c.ent_coef, c.lr]
            .iter()
            .chain(c.lr_end.iter())
            .chain(c.clip_value.iter())
            .chain(c.max_grad_norm.iter())
            .all(|v| v.is_finite());
        if c.epochs == 0
            || c.minibatch == 0
            || c.chunks == 0
            || c.chunks > c.minibatch
            || c.chunks as usize > par::MAX_CHUNKS
            || !finite
        {
            return Err(Error::Config);
        }
        let needed = workspace_len(&self.shape, c.minibatch as usize, c.chunks as usize);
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
        let heads = self.heads.count();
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
        length(Buffer::Obs, n * self.shape.inputs as usize, r.obs.len())?;
        length(Buffer::Actions, n * heads, r.actions.len())?;
        length(Buffer::Values, n, r.values.len())?;
        length(Buffer::Advantages, n, r.advantages.len())?;
        length(Buffer::Returns, n, r.returns.len())?;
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
        ] {
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFiniteInput {
                    buffer,
                    index: index as u64,
                });
            }
        }
        for (s, acts) in r.actions.chunks_exact(heads).enumerate() {
            for (h, (&a, &size)) in acts.iter().zip(self.heads.sizes()).enumerate() {
                if a >= size as u32 {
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

    /// One PPO update over `rollout` (module docs) with the chunks run in order on this
    /// thread: [`Learner::update_with`] and [`par::Sequential`]. `indices` holds at least
    /// `n` values (the shuffled order; its first `n` are overwritten), `rng` drives the
    /// shuffles and `progress ∈ [0, 1]` the learning-rate schedule.
    ///
    /// On error nothing moved, except after [`Error::NonFinite`]: the minibatches before
    /// the bad one took their steps (their parameters are finite), the bad one none.
    pub fn update(
        &mut self,
        params: &mut [f32],
        rollout: &Rollout<'_>,
        indices: &mut [u32],
        rng: &mut Rng,
        progress: f32,
    ) -> Result<Stats, Error> {
        self.update_with(
            params,
            rollout,
            indices,
            rng,
            progress,
            &mut par::Sequential,
        )
    }

    /// [`Learner::update`] with each minibatch's chunks handed to `runner` (module docs,
    /// "Chunks"): the same bits whatever the runner and however many threads it uses.
    pub fn update_with<R: Runner>(
        &mut self,
        params: &mut [f32],
        rollout: &Rollout<'_>,
        indices: &mut [u32],
        rng: &mut Rng,
        progress: f32,
        runner: &mut R,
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
        let cfg = self.config;
        let lr = cfg.lr_at(progress);
        let mut stats = Stats {
            lr,
            ..Stats::default()
        };
        let mut sums = Losses::default();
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
                let l = self.minibatch(params, rollout, samples, runner)?;
                if !l.loss.is_finite() {
                    return Err(bad);
                }
                evaluated += 1;
                sums.policy += l.policy;
                sums.value += l.value;
                sums.entropy += l.entropy;
                sums.approx_kl += l.approx_kl;
                sums.clip_fraction += l.clip_fraction;
                if cfg.target_kl.is_some_and(|t| l.approx_kl > t) {
                    stats.early_stop = true;
                    break 'epochs;
                }
                let (shape, minibatch, chunks) = (self.shape, self.minibatch_len(), self.chunks());
                let grads = grads_of(self.work, &shape, minibatch, chunks);
                let norm = match cfg.max_grad_norm {
                    Some(m) => adam::clip_grad_norm(grads, m),
                    None => adam::grad_norm(grads),
                };
                if !norm.is_finite() {
                    return Err(bad);
                }
                self.adam
                    .step(lr, params, grads)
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
        stats.policy_loss = sums.policy / e;
        stats.value_loss = sums.value / e;
        stats.entropy = sums.entropy / e;
        stats.approx_kl = sums.approx_kl / e;
        stats.clip_fraction = sums.clip_fraction / e;
        stats.grad_norm = norm_sum / stats.minibatches.max(1) as f32;
        Ok(stats)
    }

    /// The loss of the minibatch `samples` (indices into `rollout`, at most `minibatch` of
    /// them) and its gradient with respect to the parameters (unclipped), without a step:
    /// the computation [`Learner::update`] does per minibatch, chunks included, for tests
    /// and diagnostics.
    pub fn gradient(
        &mut self,
        params: &[f32],
        rollout: &Rollout<'_>,
        samples: &[u32],
    ) -> Result<(Losses, &[f32]), Error> {
        self.check_config()?;
        let n = self.check_rollout(params, rollout)?;
        if samples.is_empty() || samples.len() > self.config.minibatch as usize {
            return Err(Error::Length {
                buffer: Buffer::Samples,
                needed: self.config.minibatch as u64,
                got: samples.len() as u64,
            });
        }
        if let Some(&s) = samples.iter().find(|&&s| s as usize >= n) {
            return Err(Error::BadSample { sample: s });
        }
        let l = self.minibatch(params, rollout, samples, &mut par::Sequential)?;
        Ok((l, self.grads()))
    }

    fn minibatch_len(&self) -> usize {
        self.config.minibatch as usize
    }

    fn chunks(&self) -> usize {
        self.config.chunks as usize
    }

    /// The minibatch gradient: chunk 0's gradient, where the chunks are summed.
    fn grads(&mut self) -> &mut [f32] {
        let (shape, minibatch, chunks) = (self.shape, self.minibatch_len(), self.chunks());
        grads_of(self.work, &shape, minibatch, chunks)
    }

    /// One minibatch (at most `minibatch` samples, at least one, checked): the advantages
    /// gathered and normalised over the whole minibatch in index order, then one job per
    /// chunk (forward, loss gradient, backward into the chunk's own gradient) run by
    /// `runner`, then the chunks combined in chunk order: the loss sums added, each
    /// gradient added to chunk 0's, which holds the minibatch gradient afterwards. The
    /// first chunk (in chunk order) that failed gives the error.
    fn minibatch<R: Runner>(
        &mut self,
        params: &[f32],
        rollout: &Rollout<'_>,
        samples: &[u32],
        runner: &mut R,
    ) -> Result<Losses, Error> {
        let cfg = self.config;
        let (minibatch, chunks) = (self.minibatch_len(), self.chunks());
        let cap = par::capacity(minibatch, chunks);
        let b = samples.len();
        let (adv, mut rest) = self.work.split_at_mut(minibatch);
        let adv = &mut adv[..b];
        for (a, &s) in adv.iter_mut().zip(samples) {
            *a = rollout.advantages[s as usize];
        }
        if cfg.normalize_advantages && b > 1 {
            normalize(adv);
        }
        let mut jobs = heapless::Vec::<Job<'_>, { par::MAX_CHUNKS }>::new();
        let len = chunk_len(&self.shape, cap);
        for c in 0..chunks {
            let (work, tail) = core::mem::take(&mut rest).split_at_mut(len);
            rest = tail;
            let job = Job {
                rows: par::chunk(b, chunks, c),
                work,
                out: Ok(Sums::default()),
            };
            if jobs.push(job).is_err() {
                return Err(Error::Config);
            }
        }
        let ctx = Minibatch {
            config: cfg,
            shape: self.shape,
            heads: self.heads,
            cap,
            params,
            rollout,
            samples,
            adv,
        };
        runner.run(&mut jobs, |job: &mut Job<'_>| {
            job.out = ctx.chunk(job.rows.clone(), job.work);
        });
        let Some((first, others)) = jobs.split_first_mut() else {
            return Err(Error::Config);
        };
        let mut total = first.out?;
        let grads = split(first.work, &self.shape, cap).grads;
        for job in others.iter_mut().filter(|j| !j.rows.is_empty()) {
            let s = job.out?;
            total.policy += s.policy;
            total.value += s.value;
            total.entropy += s.entropy;
            total.approx_kl += s.approx_kl;
            total.clipped += s.clipped;
            par::add_into(grads, split(job.work, &self.shape, cap).grads);
        }
        let nf = b as f32;
        let policy = total.policy / nf;
        let value = total.value / nf;
        let entropy = total.entropy / nf;
        Ok(Losses {
            loss: policy + cfg.vf_coef * value - cfg.ent_coef * entropy,
            policy,
            value,
            entropy,
            approx_kl: total.approx_kl / nf,
            clip_fraction: total.clipped as f32 / nf,
        })
    }
}

/// Chunk 0's gradient in a workspace for `minibatch` and `chunks` (sizes checked).
fn grads_of<'w>(
    work: &'w mut [f32],
    shape: &Shape,
    minibatch: usize,
    chunks: usize,
) -> &'w mut [f32] {
    let cap = par::capacity(minibatch, chunks);
    split(&mut work[minibatch..], shape, cap).grads
}

/// The clipped surrogate `max(−A·r, −A·clip(r, lo, hi))` of one sample and its derivative
/// with respect to `log π` (`∂r/∂ log π = r`; `clip` passes the gradient inside
/// `[lo, hi]`, bounds included).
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

/// `max(a, b)` and its gradient as PyTorch's `torch.max(a, b)`: the gradient of the larger,
/// half of each on a tie.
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
/// `rng.below(i + 1)`.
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
            let mut params = vec![0.0; n];
            mlp::init(shape, &mut params, &mut Rng::stream(seed, 0, Purpose::INIT)).unwrap();
            Store {
                params,
                m: vec![0.0; n],
                v: vec![0.0; n],
                work: vec![0.0; workspace_len(shape, cfg.minibatch as usize, cfg.chunks as usize)],
            }
        }
    }

    /// Owned rollout data.
    struct Data {
        obs: Vec<f32>,
        actions: Vec<u32>,
        logp: Vec<f32>,
        values: Vec<f32>,
        advantages: Vec<f32>,
        returns: Vec<f32>,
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
            }
        }
    }

    /// Acts `n` times on random observations with the current parameters: actions,
    /// log-probabilities and values as a rollout collector would store them.
    fn act(shape: &Shape, heads: &Heads, params: &[f32], n: usize, rng: &mut Rng) -> Data {
        let n_in = shape.inputs as usize;
        let obs: Vec<f32> = (0..n * n_in).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
        let mut d = Data {
            obs,
            actions: vec![],
            logp: vec![],
            values: vec![],
            advantages: vec![0.0; n],
            returns: vec![0.0; n],
        };
        let mut out = vec![0.0; shape.outputs as usize];
        for s in 0..n {
            mlp::forward_one(shape, params, &d.obs[s * n_in..(s + 1) * n_in], &mut out).unwrap();
            let (a, logp) = heads.sample(&out[..heads.logits()], rng).unwrap();
            d.actions.extend_from_slice(&a[..heads.count()]);
            d.logp.push(logp);
            d.values.push(out[heads.logits()]);
        }
        d
    }

    /// The PPO loss of one minibatch in f64 (the whole rollout), from the definition.
    fn loss_f64(cfg: &Config, shape: &Shape, heads: &Heads, p: &[f64], d: &Data) -> f64 {
        let n = d.logp.len();
        let n_in = shape.inputs as usize;
        let mut adv: Vec<f64> = d.advantages.iter().map(|&a| a as f64).collect();
        if cfg.normalize_advantages {
            let mean = adv.iter().sum::<f64>() / n as f64;
            let var = adv.iter().map(|a| (a - mean) * (a - mean)).sum::<f64>() / (n - 1) as f64;
            let std = libm::sqrt(var);
            for a in adv.iter_mut() {
                *a = (*a - mean) / (std + 1e-8);
            }
        }
        let eps = cfg.clip as f64;
        let (mut pi, mut vl, mut ent) = (0.0, 0.0, 0.0);
        for s in 0..n {
            let obs: Vec<f64> = d.obs[s * n_in..(s + 1) * n_in]
                .iter()
                .map(|&v| v as f64)
                .collect();
            let acts = crate::policy::mlp::tests::forward_f64(shape, p, &obs);
            let x = acts.last().unwrap();
            let mut logp = 0.0;
            let mut at = 0;
            for (h, &size) in heads.sizes().iter().enumerate() {
                let g = &x[at..at + size as usize];
                at += size as usize;
                let lse = libm::log(g.iter().map(|&v| libm::exp(v)).sum::<f64>());
                logp += g[d.actions[s * heads.count() + h] as usize] - lse;
                ent -= g
                    .iter()
                    .map(|v| libm::exp(v - lse) * (v - lse))
                    .sum::<f64>();
            }
            let ratio = libm::exp(logp - d.logp[s] as f64);
            let a = adv[s];
            pi += (-a * ratio).max(-a * ratio.clamp(1.0 - eps, 1.0 + eps));
            let v = x[heads.logits()];
            let ret = d.returns[s] as f64;
            vl += match cfg.clip_value {
                None => (v - ret) * (v - ret),
                Some(c) => {
                    let old = d.values[s] as f64;
                    let vc = old + (v - old).clamp(-(c as f64), c as f64);
                    ((v - ret) * (v - ret)).max((vc - ret) * (vc - ret))
                }
            };
        }
        let nf = n as f64;
        pi / nf + cfg.vf_coef as f64 * vl / nf - cfg.ent_coef as f64 * ent / nf
    }

    #[test]
    fn the_loss_gradient_matches_finite_differences_whatever_the_chunks() {
        let shape = Shape::new(3, &[6], 5).unwrap();
        let heads = Heads::new(&[2, 2], true).unwrap();
        // The plain gradient per option, for the chunked ones to be compared with.
        let mut plain: Vec<(f32, Vec<f32>)> = Vec::new();
        // 8 samples in 3 chunks (3, 3, 2) and in 8 chunks of one.
        for (options, chunks) in [false, true]
            .into_iter()
            .flat_map(|o| [1u32, 3, 8].map(|c| (o, c)))
        {
            let cfg = Config {
                minibatch: 8,
                normalize_advantages: options,
                clip_value: options.then_some(0.2),
                ent_coef: 0.05,
                chunks,
                ..Config::PEN
            };
            let mut st = Store::new(&shape, &cfg, 3);
            let mut d = act(&shape, &heads, &st.params, 8, &mut Rng::from_seed(8));
            // Ratios e^δ inside and outside [0.8, 1.2], advantages of both signs, values
            // inside and outside the value clip: every branch, none near a kink.
            let deltas = [0.05f32, -0.1, 0.5, -0.6, 0.3, -0.02, 0.12, -0.4];
            let dvs = [0.05f32, -0.3, 0.1, 0.5, -0.02, 0.25, -0.6, 0.15];
            let advs = [1.0f32, -0.5, 0.8, -1.2, -0.7, 0.3, 2.0, 0.9];
            for s in 0..8 {
                d.logp[s] -= deltas[s];
                d.values[s] -= dvs[s];
                d.advantages[s] = advs[s];
                d.returns[s] = (s as f32 - 3.5) * 0.3;
            }
            let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
            let mut learner = Learner::new(cfg, shape, heads, adam, &mut st.work).unwrap();
            let all: Vec<u32> = (0..8).collect();
            let (losses, grads) = learner.gradient(&st.params, &d.rollout(), &all).unwrap();
            let grads = grads.to_vec();
            assert!(losses.clip_fraction > 0.3 && losses.clip_fraction < 0.7);
            if chunks == 1 {
                plain.push((losses.loss, grads.clone()));
            }
            // The same math summed in another order: equal within rounding.
            let (loss1, grads1) = plain.last().unwrap();
            assert!((losses.loss - loss1).abs() <= 1e-6 * (1.0 + loss1.abs()));
            for (a, b) in grads.iter().zip(grads1) {
                assert!(
                    (a - b).abs() <= 1e-6 * (1.0 + b.abs()),
                    "{chunks}: {a} vs {b}"
                );
            }
            let p64: Vec<f64> = st.params.iter().map(|&v| v as f64).collect();
            let l64 = loss_f64(&cfg, &shape, &heads, &p64, &d);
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
                let fd = (loss_f64(&cfg, &shape, &heads, &up, &d)
                    - loss_f64(&cfg, &shape, &heads, &down, &d))
                    / (2.0 * h);
                let err = (grads[k] as f64 - fd).abs();
                assert!(
                    err < 1e-5 + 1e-3 * fd.abs(),
                    "options {options} chunks {chunks} param {k}: {} vs {fd}",
                    grads[k]
                );
            }
        }
    }

    /// A one-step bandit: one constant observation, one 2-way head; action 1 pays 1.
    fn bandit(cfg: Config, updates: usize) -> (f32, f32) {
        let shape = Shape::new(1, &[16], 3).unwrap();
        let heads = Heads::new(&[2], true).unwrap();
        let mut st = Store::new(&shape, &cfg, 5);
        let p1 = |params: &[f32]| {
            let mut out = [0.0; 3];
            mlp::forward_one(&shape, params, &[1.0], &mut out).unwrap();
            let mut lp = [0.0; 2];
            heads.log_softmax(&out[..2], &mut lp).unwrap();
            math::exp(lp[1])
        };
        let before = p1(&st.params);
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut st.work).unwrap();
        let mut rng = Rng::stream(1, 0, Purpose::EXPLORE);
        let mut shuffle_rng = Rng::stream(1, 0, Purpose(100));
        let mut indices = vec![0u32; 64];
        for _ in 0..updates {
            let mut d = act(&shape, &heads, &st.params, 64, &mut rng);
            d.obs.fill(1.0);
            // Re-act on the constant observation (act drew random ones).
            let mut out = [0.0; 3];
            mlp::forward_one(&shape, &st.params, &[1.0], &mut out).unwrap();
            for s in 0..64 {
                let (a, logp) = heads.sample(&out[..2], &mut rng).unwrap();
                d.actions[s] = a[0];
                d.logp[s] = logp;
                d.values[s] = out[2];
                let reward = a[0] as f32;
                d.returns[s] = reward;
                d.advantages[s] = reward - out[2];
            }
            learner
                .update(
                    &mut st.params,
                    &d.rollout(),
                    &mut indices,
                    &mut shuffle_rng,
                    0.0,
                )
                .unwrap();
        }
        (before, p1(&st.params))
    }

    #[test]
    fn a_bandit_learns_the_rewarded_action() {
        let cfg = Config {
            minibatch: 16,
            epochs: 4,
            lr: 3e-3,
            ..Config::PEN
        };
        let (before, after) = bandit(cfg, 15);
        assert!(after > 0.95 && after > before, "{before} -> {after}");
        // With every option on and the minibatches in chunks, too.
        let cfg = Config {
            normalize_advantages: true,
            clip_value: Some(0.2),
            max_grad_norm: Some(0.5),
            lr_end: Some(1e-3),
            target_kl: Some(0.05),
            chunks: 4,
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
        // Chunked or not, run in order or not: the same errors before any step.
        for chunks in [1u32, 4] {
            non_finite(chunks, &mut par::Sequential);
            non_finite(chunks, &mut Reverse);
        }
    }

    fn non_finite(chunks: u32, runner: &mut impl Runner) {
        let shape = Shape::new(4, &[8], 5).unwrap();
        let heads = Heads::new(&[2, 2], true).unwrap();
        let cfg = Config {
            minibatch: 8,
            chunks,
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 9);
        let d = act(&shape, &heads, &st.params, 20, &mut Rng::from_seed(1));
        let before = digest(&st.params);
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut st.work).unwrap();
        let mut indices = vec![0u32; 20];
        let mut rng = Rng::from_seed(2);
        let mut update = |learner: &mut Learner<'_>, params: &mut [f32], d: &Data| {
            learner.update_with(params, &d.rollout(), &mut indices, &mut rng, 0.0, runner)
        };
        let mut bad = Data {
            obs: d.obs.clone(),
            ..d.clone_data()
        };
        bad.obs[5] = f32::NAN;
        assert_eq!(
            update(&mut learner, &mut st.params, &bad),
            Err(Error::NonFiniteInput {
                buffer: Buffer::Obs,
                index: 5
            })
        );
        // Finite inputs whose loss overflows: (V − R)² = ∞ at the first minibatch.
        let mut huge = d.clone_data();
        huge.returns[0] = 3e38;
        huge.returns[19] = -3e38;
        assert_eq!(
            update(&mut learner, &mut st.params, &huge),
            Err(Error::NonFinite {
                epoch: 0,
                minibatch: 0
            })
        );
        // Parameters that are already NaN: the loss is NaN, nothing steps.
        let mut nan_params = st.params.clone();
        nan_params[0] = f32::NAN;
        assert!(matches!(
            update(&mut learner, &mut nan_params, &d),
            Err(Error::NonFinite { .. })
        ));
        assert_eq!(learner.adam().state(), adam::State::START);
        assert!(learner.adam().m().iter().all(|&m| m == 0.0));
        assert_eq!(digest(&st.params), before);
        // And a good rollout still trains.
        let stats = update(&mut learner, &mut st.params, &d).unwrap();
        assert_ne!(digest(&st.params), before);
        // 20 samples in minibatches of 8: 8, 8, 4 per epoch (the last one kept).
        assert_eq!((stats.epochs, stats.minibatches), (10, 30));
    }

    impl Data {
        fn clone_data(&self) -> Data {
            Data {
                obs: self.obs.clone(),
                actions: self.actions.clone(),
                logp: self.logp.clone(),
                values: self.values.clone(),
                advantages: self.advantages.clone(),
                returns: self.returns.clone(),
            }
        }
    }

    #[test]
    fn the_kl_target_stops_before_the_step() {
        let shape = Shape::new(4, &[8], 5).unwrap();
        let heads = Heads::new(&[2, 2], true).unwrap();
        let cfg = Config {
            minibatch: 8,
            lr: 1e-2,
            target_kl: Some(1e-9),
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 9);
        let mut d = act(&shape, &heads, &st.params, 24, &mut Rng::from_seed(1));
        for (s, a) in d.advantages.iter_mut().enumerate() {
            *a = if s % 2 == 0 { 1.0 } else { -1.0 };
        }
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut st.work).unwrap();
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
        // The first minibatch sees the old policy (KL 0) and steps; the second sees a
        // moved policy and stops the update without stepping.
        assert!(stats.early_stop);
        assert_eq!((stats.epochs, stats.minibatches), (1, 1));
        assert_eq!(learner.adam().state().step, 1);
        assert!(stats.approx_kl > 0.0);
    }

    #[test]
    fn bad_rollouts_are_refused() {
        let shape = Shape::new(4, &[8], 5).unwrap();
        let heads = Heads::new(&[2, 2], true).unwrap();
        let cfg = Config {
            minibatch: 8,
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 9);
        let d = act(&shape, &heads, &st.params, 10, &mut Rng::from_seed(1));
        {
            let (mut m, mut v) = (vec![0.0; 3], vec![0.0; 3]);
            let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
            assert!(matches!(
                Learner::new(cfg, shape, heads, adam, &mut st.work),
                Err(Error::Length {
                    buffer: Buffer::Params,
                    ..
                })
            ));
        }
        {
            let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
            assert_eq!(
                Learner::new(cfg, shape, Heads::PEN, adam, &mut st.work).err(),
                Some(Error::Heads {
                    heads: 7,
                    outputs: 5
                })
            );
        }
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut st.work).unwrap();
        let mut rng = Rng::from_seed(2);
        let mut wrong = d.clone_data();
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
                sample: 3,
                head: 1,
                action: 2
            })
        );
        assert!(matches!(
            learner.update(&mut st.params, &d.rollout(), &mut [0; 9], &mut rng, 0.0),
            Err(Error::Length {
                buffer: Buffer::Indices,
                ..
            })
        ));
        learner.config.minibatch = 9; // the workspace was sized for 8
        assert!(matches!(
            learner.update(&mut st.params, &d.rollout(), &mut [0; 10], &mut rng, 0.0),
            Err(Error::Length {
                buffer: Buffer::Work,
                ..
            })
        ));
        learner.config.minibatch = 8;
        learner.config.chunks = 2; // the workspace was sized for one chunk
        let got = workspace_len(&shape, 8, 1) as u64;
        assert_eq!(
            learner.update(&mut st.params, &d.rollout(), &mut [0; 10], &mut rng, 0.0),
            Err(Error::Length {
                buffer: Buffer::Work,
                needed: workspace_len(&shape, 8, 2) as u64,
                got,
            })
        );
        for chunks in [0, 9] {
            learner.config.chunks = chunks; // none, or more than a minibatch's samples
            assert_eq!(
                learner.update(&mut st.params, &d.rollout(), &mut [0; 10], &mut rng, 0.0),
                Err(Error::Config)
            );
        }
        let cfg = Config {
            minibatch: 256,
            chunks: 65,
            ..Config::PEN
        };
        let mut work = vec![0.0; workspace_len(&shape, 256, 65)];
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        assert_eq!(
            Learner::new(cfg, shape, heads, adam, &mut work).err(),
            Some(Error::Config)
        );
    }

    /// A fixed-seed init, then three updates on GAE rollouts of `n_envs × steps` samples with
    /// every option on and `chunks` chunks run by `runner`; returns the digest of the
    /// initial parameters and the digest (FNV-1a over little-endian bits) of every update's
    /// statistics, then the parameters and the optimiser's moments.
    fn pinned_run(
        chunks: u32,
        runner: &mut impl Runner,
        n_envs: usize,
        steps: usize,
    ) -> (u64, u64) {
        let shape = Shape::new(8, &[32, 32], 7).unwrap();
        let heads = Heads::PEN;
        let cfg = Config {
            minibatch: 64,
            epochs: 3,
            normalize_advantages: true,
            clip_value: Some(0.2),
            max_grad_norm: Some(0.5),
            lr_end: Some(3e-5),
            chunks,
            ..Config::PEN
        };
        let mut st = Store::new(&shape, &cfg, 42);
        let mut h = Fnv64::new();
        h.f32s(&st.params);
        let init_digest = h.finish();
        let adam = Adam::new(adam::Config::TORCH, &mut st.m, &mut st.v).unwrap();
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut st.work).unwrap();
        let mut explore = Rng::stream(42, 0, Purpose::EXPLORE);
        let mut shuffles = Rng::stream(42, 0, Purpose(100));
        let n = n_envs * steps;
        let mut indices = vec![0u32; n];
        for update in 0..3 {
            let mut d = act(&shape, &heads, &st.params, n, &mut explore);
            // Synthetic rewards: pressing "right" (head 1) pays the first observation.
            let rewards: Vec<f32> = (0..n)
                .map(|s| d.actions[s * 3 + 1] as f32 * d.obs[s * 8])
                .collect();
            let terminated: Vec<u8> = (0..n).map(|s| (s % 37 == 36) as u8).collect();
            let truncated: Vec<u8> = (0..n).map(|s| (s % 53 == 52) as u8).collect();
            let finals: Vec<f32> = d.values.iter().map(|v| v * 0.5).collect();
            let r = gae::Rollout {
                n_envs,
                rewards: &rewards,
                values: &d.values,
                terminated: &terminated,
                truncated: &truncated,
                final_values: &finals,
                last_values: &[0.1, -0.1, 0.2, 0.0][..n_envs],
            };
            let g = gae::Config {
                truncation: gae::Truncation::Bootstrap,
                ..gae::Config::PEN
            };
            let (mut adv, mut ret) = (vec![0.0; n], vec![0.0; n]);
            gae::compute(&g, &r, &mut adv, &mut ret).unwrap();
            d.advantages = adv;
            d.returns = ret;
            let stats = learner
                .update_with(
                    &mut st.params,
                    &d.rollout(),
                    &mut indices,
                    &mut shuffles,
                    update as f32 / 3.0,
                    runner,
                )
                .unwrap();
            for v in [
                stats.policy_loss,
                stats.value_loss,
                stats.entropy,
                stats.approx_kl,
                stats.clip_fraction,
                stats.grad_norm,
                stats.lr,
            ] {
                h.f32(v);
            }
            h.u32(stats.minibatches);
        }
        h.f32s(&st.params);
        h.f32s(learner.adam().m());
        h.f32s(learner.adam().v());
        (init_digest, h.finish())
    }

    /// Every target must compute these same bits: [`pinned_run`] with one chunk, 300
    /// samples (minibatches of 64, 64, 64, 64 and 44). The digest predates chunks: one chunk
    /// is the plain minibatch gradient, bit for bit.
    #[test]
    fn pinned_digest_after_init_and_updates() {
        let (init_digest, got) = pinned_run(1, &mut par::Sequential, 4, 75);
        std::println!("ppo digest: init {init_digest:#018x}, after updates {got:#018x}");
        assert_eq!(init_digest, 0xab56_096c_598a_dcba);
        assert_eq!(got, 0xe942_3c31_6df3_f18c);
        // `update` is `update_with` the sequential runner.
        assert_eq!(pinned_run(1, &mut Reverse, 4, 75).1, got);
    }

    /// Every target must compute these same bits with two chunks (the minibatch of 44 cut
    /// 22 + 22), whatever the order the runner takes the chunks in.
    #[test]
    fn pinned_digest_with_two_chunks() {
        let (_, got) = pinned_run(2, &mut par::Sequential, 4, 75);
        std::println!("ppo digest, 2 chunks: {got:#018x}");
        assert_eq!(got, 0x43fa_532e_71b1_4765);
        assert_eq!(pinned_run(2, &mut Reverse, 4, 75).1, got);
    }

    /// Runs the jobs last to first.
    struct Reverse;

    impl Runner for Reverse {
        fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
            for job in jobs.iter_mut().rev() {
                f(job);
            }
        }
    }

    /// Runs the odd-numbered jobs, then the even-numbered ones, each set last to first.
    struct Interleaved;

    impl Runner for Interleaved {
        fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
            for parity in [1, 0] {
                for (_, job) in jobs
                    .iter_mut()
                    .enumerate()
                    .rev()
                    .filter(|(i, _)| i % 2 == parity)
                {
                    f(job);
                }
            }
        }
    }

    /// Counts the jobs it runs (in order).
    struct Counting(usize);

    impl Runner for Counting {
        fn run<J: Send, F: Fn(&mut J) + Sync>(&mut self, jobs: &mut [J], f: F) {
            self.0 += jobs.len();
            jobs.iter_mut().for_each(f);
        }
    }

    #[test]
    fn the_chunks_give_the_same_bits_in_any_order_and_a_tiny_minibatch_has_empty_chunks() {
        // 2 × 97 = 194 samples: minibatches of 64, 64, 64 and 2; in 4 chunks the last one
        // is cut 1, 1, 0, 0.
        let (_, one) = pinned_run(1, &mut par::Sequential, 2, 97);
        let (_, four) = pinned_run(4, &mut par::Sequential, 2, 97);
        assert_ne!(one, four, "another order of the sums, other bits");
        assert_eq!(pinned_run(4, &mut Reverse, 2, 97).1, four);
        assert_eq!(pinned_run(4, &mut Interleaved, 2, 97).1, four);
        let mut counting = Counting(0);
        assert_eq!(pinned_run(4, &mut counting, 2, 97).1, four);
        // 3 updates × 3 epochs × 4 minibatches × 4 chunks.
        assert_eq!(counting.0, 3 * 3 * 4 * 4);
    }
}
