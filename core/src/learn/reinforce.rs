//! REINFORCE (Williams, "Simple Statistical Gradient-Following Algorithms for Connectionist
//! Reinforcement Learning", 1992) as Pen Football's reference ran it
//! (reference/pen-football.md §14): one update per episode, no baseline, no
//! normalisation, the loss
//!
//! ```text
//! L = −(1/T) Σ_t G_t · Σ_heads log π(a_t,h | s_t),    G_t = r_t + γ G_{t+1},  G_T = 0
//! ```
//!
//! (`−(Σ_heads log p · G_t).mean()`), γ 0.99 and Adam with lr 1e-4, for an [`mlp`] read by
//! factored categorical [`Heads`] (a value output, if the heads declare one, is ignored and
//! gets no gradient).
//!
//! The episode's steps are cut into `chunks` contiguous logical chunks by
//! [`par::chunk`] (the first `T mod chunks` one step longer; empty ones when `T < chunks`),
//! each one job for a [`Runner`]: it runs its steps through the network in batches of
//! `chunk` steps in time order, the backward pass adding rows in order into the chunk's
//! own zeroed gradient (so the bits do not depend on `chunk`, tested), and sums its steps'
//! `log π · G` in time order. Then, in chunk order, the sums are added and the gradients
//! added elementwise into chunk 0's (`g₀ + g₁ + …`), as in [`crate::learn::ppo`]: the bits
//! depend on `chunks`, a configuration value, and never on the runner or its threads;
//! `chunks = 1` is the plain whole-episode gradient. Returns are computed backwards in
//! `f32` (`g = r + γ·g`) before the jobs. As in [`crate::learn::ppo`], the inputs are
//! checked for finiteness before anything moves, and a non-finite loss or gradient
//! returns [`Error::NonFinite`] before the step.

use crate::learn::adam::{self, Adam};
use crate::learn::par::{self, Runner};
use crate::policy::dist::{self, Heads};
use crate::policy::mlp::{self, Shape};
use core::fmt;
use core::ops::Range;

/// The hyperparameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Discount γ.
    pub gamma: f32,
    /// Adam learning rate.
    pub lr: f32,
    /// Steps per forward/backward batch within a chunk (the workspace's batch size; not a
    /// hyperparameter of the algorithm: it changes no bits).
    pub chunk: u32,
    /// Clip the global gradient norm to this (not in the reference).
    pub max_grad_norm: Option<f32>,
    /// Logical chunks the episode is cut into, each with its own gradient, summed in chunk
    /// order (module docs): `1..=64`. It changes the bits (the sums run in another order);
    /// the threads that run the chunks never do.
    pub chunks: u32,
}

impl Config {
    /// The reference: γ 0.99, lr 1e-4, no clipping; batches of 256 steps, one chunk.
    pub const PEN: Config = Config {
        gamma: 0.99,
        lr: 1e-4,
        chunk: 256,
        max_grad_norm: None,
        chunks: 1,
    };
}

/// One episode of `T` steps (`T` = `rewards.len()`).
#[derive(Clone, Copy, Debug)]
pub struct Episode<'a> {
    /// Observations, `T × inputs`.
    pub obs: &'a [f32],
    /// Actions, `T × heads`.
    pub actions: &'a [u32],
    /// Rewards.
    pub rewards: &'a [f32],
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The parameters (or the optimiser's moments).
    Params,
    /// The observations.
    Obs,
    /// The actions.
    Actions,
    /// The rewards.
    Rewards,
    /// The workspace.
    Work,
}

/// Why an update was refused (nothing moved).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The network shape is invalid.
    Shape(mlp::Error),
    /// `shape.outputs` differs from `heads.outputs()`.
    Heads {
        /// Outputs the heads read.
        heads: u32,
        /// Outputs of the network.
        outputs: u32,
    },
    /// `chunk` is 0, `chunks` is outside `1..=64` or a coefficient is not finite.
    Config,
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed (at least this many for the workspace).
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// An action outside its head.
    BadAction {
        /// The step.
        step: u32,
        /// The head.
        head: u8,
        /// The action.
        action: u32,
    },
    /// An observation or reward is NaN or infinite.
    NonFiniteInput {
        /// The slice.
        buffer: Buffer,
        /// The first bad position.
        index: u64,
    },
    /// The loss or the gradient is not finite (a squared norm above `f32::MAX` counts): no
    /// step was taken.
    NonFinite,
    /// A distribution function refused (cannot happen after the episode's checks).
    Dist(dist::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Shape(e) => write!(f, "network: {e}"),
            Error::Heads { heads, outputs } => write!(
                f,
                "the heads read {heads} outputs, the network has {outputs}"
            ),
            Error::Config => write!(
                f,
                "REINFORCE needs chunk >= 1, chunks in 1..=64 and finite coefficients"
            ),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::BadAction { step, head, action } => {
                write!(f, "step {step}: action {action} is outside head {head}")
            }
            Error::NonFiniteInput { buffer, index } => {
                write!(f, "{buffer:?}[{index}] is NaN or infinite")
            }
            Error::NonFinite => write!(f, "loss or gradient is not finite (no step taken)"),
            Error::Dist(e) => write!(f, "distribution: {e}"),
        }
    }
}

/// What an update did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// The loss `L`.
    pub loss: f32,
    /// `G_0`, the discounted return of the whole episode.
    pub first_return: f32,
    /// Steps in the episode.
    pub steps: u32,
    /// Gradient norm before clipping.
    pub grad_norm: f32,
}

/// Values of the workspace for batches of `chunk` steps, episodes of up to `max_steps`
/// and `chunks` chunks (0 counts as 1): per chunk, a batch's forward workspace, outputs and
/// their gradient, the backward scratch and one gradient of every parameter; then the
/// returns. (The observations are read in place: a batch is consecutive rows of the
/// episode.)
pub fn workspace_len(shape: &Shape, chunk: usize, max_steps: usize, chunks: usize) -> usize {
    chunks
        .max(1)
        .saturating_mul(chunk_len(shape, chunk))
        .saturating_add(max_steps)
}

/// Values of one chunk's part of the workspace, for batches of `chunk` steps.
fn chunk_len(shape: &Shape, chunk: usize) -> usize {
    let n_out = shape.outputs as usize;
    shape
        .workspace_len(chunk)
        .saturating_add(chunk.saturating_mul(2 * n_out))
        .saturating_add(shape.scratch_len(chunk))
        .saturating_add(shape.param_count())
}

/// `out[t] = G_t = rewards[t] + γ · G_{t+1}`, from the last step back (`G_T = 0`).
///
/// ```
/// use soccerlab_core::learn::reinforce::discounted_returns;
/// let mut g = [0.0; 3];
/// discounted_returns(&[1.0, 0.0, 2.0], 0.5, &mut g);
/// assert_eq!(g, [1.5, 1.0, 2.0]);
/// ```
pub fn discounted_returns(rewards: &[f32], gamma: f32, out: &mut [f32]) {
    let mut g = 0.0f32;
    for (o, &r) in out.iter_mut().zip(rewards).rev() {
        g = r + gamma * g;
        *o = g;
    }
}

/// A REINFORCE learner: configuration, network shape and heads, optimiser, workspace.
#[derive(Debug)]
pub struct Learner<'a> {
    /// The hyperparameters (the workspace must fit `chunk` and the episode).
    pub config: Config,
    shape: Shape,
    heads: Heads,
    adam: Adam<'a>,
    work: &'a mut [f32],
}

impl<'a> Learner<'a> {
    /// Checks that the heads read the network's outputs, that the optimiser covers every
    /// parameter and that `work` holds at least [`workspace_len`]`(shape, chunk, 0, chunks)`.
    pub fn new(
        config: Config,
        shape: Shape,
        heads: Heads,
        adam: Adam<'a>,
        work: &'a mut [f32],
    ) -> Result<Self, Error> {
        shape.validate().map_err(Error::Shape)?;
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
        learner.check(0)?;
        Ok(learner)
    }

    /// The optimiser.
    pub fn adam(&self) -> &Adam<'a> {
        &self.adam
    }

    fn check(&self, steps: usize) -> Result<(), Error> {
        let c = &self.config;
        let finite = [c.gamma, c.lr]
            .iter()
            .chain(c.max_grad_norm.iter())
            .all(|v| v.is_finite());
        if c.chunk == 0 || c.chunks == 0 || c.chunks as usize > par::MAX_CHUNKS || !finite {
            return Err(Error::Config);
        }
        let needed = workspace_len(&self.shape, c.chunk as usize, steps, c.chunks as usize);
        if self.work.len() < needed {
            return Err(Error::Length {
                buffer: Buffer::Work,
                needed: needed as u64,
                got: self.work.len() as u64,
            });
        }
        Ok(())
    }

    /// One update from one episode (module docs), the chunks run in order on this thread:
    /// [`Learner::update_with`] and [`par::Sequential`].
    pub fn update(&mut self, params: &mut [f32], episode: &Episode<'_>) -> Result<Stats, Error> {
        self.update_with(params, episode, &mut par::Sequential)
    }

    /// [`Learner::update`] with the chunks handed to `runner`: the same bits whatever the
    /// runner and however many threads it uses.
    pub fn update_with<R: Runner>(
        &mut self,
        params: &mut [f32],
        episode: &Episode<'_>,
        runner: &mut R,
    ) -> Result<Stats, Error> {
        let stats = self.gradient(params, episode, runner)?;
        let grads = split(self.work, &self.shape, self.config.chunk as usize).grads;
        self.adam
            .step(self.config.lr, params, grads)
            .map_err(|_| Error::Length {
                buffer: Buffer::Params,
                needed: self.shape.param_count() as u64,
                got: params.len() as u64,
            })?;
        Ok(stats)
    }

    /// The loss and its gradient (left in chunk 0's part of the workspace, clipped when
    /// configured) without the step: everything [`Learner::update`] does before it.
    fn gradient<R: Runner>(
        &mut self,
        params: &[f32],
        ep: &Episode<'_>,
        runner: &mut R,
    ) -> Result<Stats, Error> {
        let (shape, heads, cfg) = (self.shape, self.heads, self.config);
        let t_len = ep.rewards.len();
        self.check(t_len)?;
        let n_in = shape.inputs as usize;
        let n_heads = heads.count();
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
        length(Buffer::Params, shape.param_count(), params.len())?;
        length(Buffer::Obs, t_len * n_in, ep.obs.len())?;
        length(Buffer::Actions, t_len * n_heads, ep.actions.len())?;
        for (buffer, values) in [(Buffer::Obs, ep.obs), (Buffer::Rewards, ep.rewards)] {
            if let Some(index) = values.iter().position(|v| !v.is_finite()) {
                return Err(Error::NonFiniteInput {
                    buffer,
                    index: index as u64,
                });
            }
        }
        for (t, acts) in ep.actions.chunks_exact(n_heads).enumerate() {
            for (h, (&a, &size)) in acts.iter().zip(heads.sizes()).enumerate() {
                if a >= size as u32 {
                    return Err(Error::BadAction {
                        step: t as u32,
                        head: h as u8,
                        action: a,
                    });
                }
            }
        }

        let (chunk, chunks) = (cfg.chunk as usize, cfg.chunks as usize);
        let len = chunk_len(&shape, chunk);
        let (mut parts, rest) = self.work.split_at_mut(chunks * len);
        let returns = &mut rest[..t_len];
        discounted_returns(ep.rewards, cfg.gamma, returns);
        let mut jobs = heapless::Vec::<Job<'_>, { par::MAX_CHUNKS }>::new();
        for c in 0..chunks {
            let (work, tail) = core::mem::take(&mut parts).split_at_mut(len);
            parts = tail;
            let job = Job {
                rows: par::chunk(t_len, chunks, c),
                work,
                out: Ok(0.0),
            };
            if jobs.push(job).is_err() {
                return Err(Error::Config);
            }
        }
        let ctx = Chunks {
            shape,
            heads,
            chunk,
            params,
            episode: ep,
            returns,
        };
        runner.run(&mut jobs, |job: &mut Job<'_>| {
            job.out = ctx.chunk(job.rows.clone(), job.work);
        });
        let Some((first, others)) = jobs.split_first_mut() else {
            return Err(Error::Config);
        };
        let mut sum = first.out?;
        let grads = split(first.work, &shape, chunk).grads;
        for job in others.iter_mut().filter(|j| !j.rows.is_empty()) {
            sum += job.out?;
            par::add_into(grads, split(job.work, &shape, chunk).grads);
        }
        let loss = -(sum / t_len as f32);
        let grad_norm = match cfg.max_grad_norm {
            Some(m) => adam::clip_grad_norm(grads, m),
            None => adam::grad_norm(grads),
        };
        if !loss.is_finite() || !grad_norm.is_finite() {
            return Err(Error::NonFinite);
        }
        Ok(Stats {
            loss,
            first_return: returns.first().copied().unwrap_or(0.0),
            steps: t_len as u32,
            grad_norm,
        })
    }
}

/// One chunk of an episode: its steps, its part of the workspace, and its `Σ log π · G`.
struct Job<'w> {
    rows: Range<usize>,
    work: &'w mut [f32],
    out: Result<f32, Error>,
}

/// What every chunk of one episode reads.
struct Chunks<'c> {
    shape: Shape,
    heads: Heads,
    /// Steps per forward/backward batch.
    chunk: usize,
    params: &'c [f32],
    episode: &'c Episode<'c>,
    returns: &'c [f32],
}

impl Chunks<'_> {
    /// One chunk: its steps through the network in batches of `chunk`, in time order, the
    /// backward passes adding into the chunk's own zeroed gradient; returns the chunk's
    /// `Σ_t log π(a_t | s_t) · G_t` in time order.
    fn chunk(&self, rows: Range<usize>, work: &mut [f32]) -> Result<f32, Error> {
        let (shape, heads, ep) = (self.shape, self.heads, self.episode);
        let (n_in, n_out) = (shape.inputs as usize, shape.outputs as usize);
        let (n_heads, n_logits) = (heads.count(), heads.logits());
        let tf = self.returns.len() as f32;
        let p = split(work, &shape, self.chunk);
        p.grads.fill(0.0);
        let mut sum = 0.0f32;
        let mut start = rows.start;
        while start < rows.end {
            let b = self.chunk.min(rows.end - start);
            let obs = &ep.obs[start * n_in..(start + b) * n_in];
            let out = &mut p.out[..b * n_out];
            mlp::forward(&shape, self.params, obs, b, p.acts, out).map_err(Error::Shape)?;
            let d_out = &mut p.d_out[..b * n_out];
            for i in 0..b {
                let t = start + i;
                let logits = &out[i * n_out..i * n_out + n_logits];
                let d_row = &mut d_out[i * n_out..(i + 1) * n_out];
                let actions = &ep.actions[t * n_heads..(t + 1) * n_heads];
                let g = self.returns[t];
                let (logp, _) = heads
                    .grad(logits, actions, -g / tf, 0.0, &mut d_row[..n_logits])
                    .map_err(Error::Dist)?;
                d_row[n_logits..].fill(0.0);
                sum += logp * g;
            }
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
            start += b;
        }
        Ok(sum)
    }
}

/// Cuts one chunk's part of the workspace (at least [`chunk_len`] values, checked by the
/// caller) for batches of `chunk` steps.
fn split<'w>(work: &'w mut [f32], shape: &Shape, chunk: usize) -> Parts<'w> {
    let n_out = shape.outputs as usize;
    let (acts, rest) = work.split_at_mut(shape.workspace_len(chunk));
    let (out, rest) = rest.split_at_mut(chunk * n_out);
    let (d_out, rest) = rest.split_at_mut(chunk * n_out);
    let (scratch, rest) = rest.split_at_mut(shape.scratch_len(chunk));
    Parts {
        acts,
        out,
        d_out,
        scratch,
        grads: &mut rest[..shape.param_count()],
    }
}

/// One chunk's part of the workspace cut into its parts.
struct Parts<'w> {
    acts: &'w mut [f32],
    out: &'w mut [f32],
    d_out: &'w mut [f32],
    scratch: &'w mut [f32],
    grads: &'w mut [f32],
}

#[cfg(test)]
mod tests {
    // The references here are f64 computed with std's methods: an independent check of the
    // f32 code within stated tolerances, never part of a result, so platform differences
    // in them do not matter (the determinism contract concerns the code under test).
    #![allow(clippy::disallowed_methods)]

    use super::*;
    use crate::math;
    use crate::rng::{Purpose, Rng};
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    fn setup(shape: &Shape, seed: u64) -> Vec<f32> {
        let mut p = vec![0.0; shape.param_count()];
        mlp::init(shape, &mut p, &mut Rng::stream(seed, 0, Purpose::INIT)).unwrap();
        p
    }

    #[test]
    fn a_bandit_learns_the_rewarded_action() {
        // One-step episodes on one observation; head 0 action 1 pays 1. No value head,
        // like the REINFORCE-era MLPPolicy.
        let shape = Shape::new(1, &[16], 2).unwrap();
        let heads = Heads::new(&[2], false).unwrap();
        let mut params = setup(&shape, 1);
        let n = params.len();
        let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
        let cfg = Config {
            lr: 1e-2,
            ..Config::PEN
        };
        let mut work = vec![0.0; workspace_len(&shape, 256, 1, 1)];
        let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut work).unwrap();
        let p1 = |params: &[f32]| {
            let mut out = [0.0; 2];
            mlp::forward_one(&shape, params, &[1.0], &mut out).unwrap();
            let mut lp = [0.0; 2];
            heads.log_softmax(&out, &mut lp).unwrap();
            math::exp(lp[1])
        };
        let before = p1(&params);
        let mut rng = Rng::stream(2, 0, Purpose::EXPLORE);
        for _ in 0..300 {
            let mut out = [0.0; 2];
            mlp::forward_one(&shape, &params, &[1.0], &mut out).unwrap();
            let (a, _) = heads.sample(&out, &mut rng).unwrap();
            let ep = Episode {
                obs: &[1.0],
                actions: &a[..1],
                rewards: &[a[0] as f32],
            };
            learner.update(&mut params, &ep).unwrap();
        }
        let after = p1(&params);
        assert!(after > 0.95 && after > before, "{before} -> {after}");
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

    #[test]
    fn the_gradient_is_the_same_whatever_the_chunk_and_matches_f64() {
        let shape = Shape::new(3, &[7], 4).unwrap();
        let heads = Heads::new(&[2, 2], false).unwrap();
        let params = setup(&shape, 4);
        let mut rng = Rng::from_seed(5);
        let t = 11;
        let obs: Vec<f32> = (0..t * 3).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
        let actions: Vec<u32> = (0..t * 2).map(|_| rng.below(2)).collect();
        let rewards: Vec<f32> = (0..t).map(|_| rng.unit_f32() - 0.3).collect();
        let ep = Episode {
            obs: &obs,
            actions: &actions,
            rewards: &rewards,
        };
        let n = params.len();
        // Per number of chunks (11 steps in 3 chunks: 4, 4, 3; in 16: eleven of one and
        // five empty), the same bits whatever the batch size and the runner's order.
        let mut per_chunks: Vec<(u32, Vec<f32>)> = Vec::new();
        for chunks in [1u32, 3, 16] {
            let mut grads = Vec::new();
            for (chunk, reverse) in [(256u32, false), (4, false), (1, false), (4, true)] {
                let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
                let cfg = Config {
                    chunk,
                    chunks,
                    gamma: 0.9,
                    ..Config::PEN
                };
                let mut work = vec![0.0; workspace_len(&shape, chunk as usize, t, chunks as usize)];
                let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
                let mut learner = Learner::new(cfg, shape, heads, adam, &mut work).unwrap();
                let stats = if reverse {
                    learner.gradient(&params, &ep, &mut Reverse)
                } else {
                    learner.gradient(&params, &ep, &mut par::Sequential)
                }
                .unwrap();
                assert_eq!(stats.steps, 11);
                let g = split(learner.work, &shape, chunk as usize).grads.to_vec();
                grads.push((stats.loss.to_bits(), g));
            }
            for g in &grads[1..] {
                assert_eq!(g.0, grads[0].0);
                assert!(
                    g.1.iter()
                        .zip(&grads[0].1)
                        .all(|(a, b)| a.to_bits() == b.to_bits())
                );
            }
            per_chunks.push(grads.swap_remove(0));
        }
        // The same math summed in another order: equal within rounding.
        for (loss, g) in &per_chunks[1..] {
            let (l1, g1) = (f32::from_bits(per_chunks[0].0), &per_chunks[0].1);
            assert!((f32::from_bits(*loss) - l1).abs() <= 1e-6 * (1.0 + l1.abs()));
            assert!(
                g.iter()
                    .zip(g1)
                    .all(|(a, b)| (a - b).abs() <= 1e-6 * (1.0 + b.abs()))
            );
        }
        // f64 reference and central differences.
        let mut g64 = vec![0.0f64; t];
        let mut acc = 0.0;
        for k in (0..t).rev() {
            acc = rewards[k] as f64 + 0.9 * acc;
            g64[k] = acc;
        }
        let loss = |p: &[f64]| -> f64 {
            let mut sum = 0.0;
            for k in 0..t {
                let x: Vec<f64> = obs[k * 3..k * 3 + 3].iter().map(|&v| v as f64).collect();
                let acts = crate::policy::mlp::tests::forward_f64(&shape, p, &x);
                let out = acts.last().unwrap();
                for h in 0..2 {
                    let g = &out[h * 2..h * 2 + 2];
                    let lse = libm::log(g.iter().map(|&v| libm::exp(v)).sum::<f64>());
                    sum += (g[actions[k * 2 + h] as usize] - lse) * g64[k];
                }
            }
            -sum / t as f64
        };
        let p64: Vec<f64> = params.iter().map(|&v| v as f64).collect();
        for (l, g) in &per_chunks {
            assert!((loss(&p64) - f32::from_bits(*l) as f64).abs() < 1e-5);
            for k in 0..n {
                let (mut up, mut down) = (p64.clone(), p64.clone());
                up[k] += 1e-6;
                down[k] -= 1e-6;
                let fd = (loss(&up) - loss(&down)) / 2e-6;
                let got = g[k] as f64;
                assert!(
                    (got - fd).abs() < 1e-5 + 1e-3 * fd.abs(),
                    "{k}: {got} vs {fd}"
                );
            }
        }
    }

    #[test]
    fn non_finite_episodes_leave_the_parameters_alone() {
        // Two steps in one chunk, two chunks of one, or three chunks (one empty).
        for chunks in [1, 2, 3] {
            non_finite(chunks);
        }
    }

    fn non_finite(chunks: u32) {
        let shape = Shape::new(2, &[4], 2).unwrap();
        let heads = Heads::new(&[2], false).unwrap();
        let mut params = setup(&shape, 6);
        let before = params.clone();
        let n = params.len();
        let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
        let mut work = vec![0.0; workspace_len(&shape, 256, 2, chunks as usize)];
        let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let cfg = Config {
            chunks,
            ..Config::PEN
        };
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut work).unwrap();
        let bad = Episode {
            obs: &[0.0, 1.0, f32::NAN, 0.0],
            actions: &[0, 1],
            rewards: &[1.0, 0.0],
        };
        assert_eq!(
            learner.update(&mut params, &bad),
            Err(Error::NonFiniteInput {
                buffer: Buffer::Obs,
                index: 2
            })
        );
        // Finite rewards whose return overflows.
        let huge = Episode {
            obs: &[0.0, 1.0, 1.0, 0.0],
            actions: &[0, 1],
            rewards: &[3e38, 3e38],
        };
        assert_eq!(learner.update(&mut params, &huge), Err(Error::NonFinite));
        let long = Episode {
            obs: &[0.0; 6],
            actions: &[0; 3],
            rewards: &[0.0; 3],
        };
        assert!(matches!(
            learner.update(&mut params, &long),
            Err(Error::Length {
                buffer: Buffer::Work,
                ..
            })
        ));
        assert_eq!(learner.adam().state().step, 0);
        assert_eq!(params, before);
        let good = Episode {
            obs: &[0.0, 1.0, 1.0, 0.0],
            actions: &[0, 1],
            rewards: &[1.0, 0.0],
        };
        let s = learner.update(&mut params, &good).unwrap();
        assert_eq!(s.first_return, 1.0);
        assert_ne!(params, before);
    }

    #[test]
    fn bad_configurations_are_refused() {
        let shape = Shape::new(2, &[4], 2).unwrap();
        let heads = Heads::new(&[2], false).unwrap();
        let n = shape.param_count();
        for chunks in [0, 65] {
            let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
            let mut work = vec![0.0; workspace_len(&shape, 256, 2, 65)];
            let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
            let cfg = Config {
                chunks,
                ..Config::PEN
            };
            assert_eq!(
                Learner::new(cfg, shape, heads, adam, &mut work).err(),
                Some(Error::Config)
            );
        }
        let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
        let mut work = vec![0.0; workspace_len(&shape, 256, 0, 1)];
        let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let cfg = Config {
            chunks: 2,
            ..Config::PEN
        };
        assert!(matches!(
            Learner::new(cfg, shape, heads, adam, &mut work).err(),
            Some(Error::Length {
                buffer: Buffer::Work,
                ..
            })
        ));
    }

    /// Three updates of a 12 → 32 → 6 network on 150-step episodes in `chunks` chunks
    /// (batches of 32), clipped, digested (FNV-1a over little-endian bits) with the
    /// statistics and the optimiser's moments.
    fn pinned_run(chunks: u32, runner: &mut impl Runner) -> u64 {
        let shape = Shape::new(12, &[32], 6).unwrap();
        let heads = Heads::new(&[2, 2, 2], false).unwrap();
        let mut params = setup(&shape, 7);
        let n = params.len();
        let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
        let t = 150;
        let mut work = vec![0.0; workspace_len(&shape, 32, t, chunks as usize)];
        let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
        let cfg = Config {
            chunk: 32,
            chunks,
            lr: 1e-3,
            max_grad_norm: Some(0.5),
            ..Config::PEN
        };
        let mut learner = Learner::new(cfg, shape, heads, adam, &mut work).unwrap();
        let mut rng = Rng::stream(7, 0, Purpose::EXPLORE);
        let mut h = crate::trace::Fnv64::new();
        for _ in 0..3 {
            let obs: Vec<f32> = (0..t * 12).map(|_| rng.unit_f32() * 2.0 - 1.0).collect();
            let actions: Vec<u32> = (0..t * 3).map(|_| rng.below(2)).collect();
            let rewards: Vec<f32> = (0..t).map(|_| rng.unit_f32() - 0.4).collect();
            let ep = Episode {
                obs: &obs,
                actions: &actions,
                rewards: &rewards,
            };
            let s = learner.update_with(&mut params, &ep, runner).unwrap();
            h.f32(s.loss);
            h.f32(s.grad_norm);
            h.f32(s.first_return);
        }
        h.f32s(&params);
        h.f32s(learner.adam().m());
        h.f32s(learner.adam().v());
        h.finish()
    }

    /// Every target must compute these same bits, whatever order the runner takes the
    /// chunks in. One chunk has the bits of the learner before chunks existed (the digest
    /// was computed with it).
    #[test]
    fn pinned_digests_with_one_and_two_chunks() {
        let one = pinned_run(1, &mut par::Sequential);
        let two = pinned_run(2, &mut par::Sequential);
        std::println!("reinforce digests: 1 chunk {one:#018x}, 2 chunks {two:#018x}");
        assert_eq!(one, 0x5fdc_885f_5403_e0d7);
        assert_eq!(two, 0xc065_0745_d045_d693);
        assert_eq!(pinned_run(2, &mut Reverse), two);
    }
}
