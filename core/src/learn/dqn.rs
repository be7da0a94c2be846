//! DQN (Mnih et al., "Human-level control through deep reinforcement learning", Nature
//! 2015) and Double DQN (van Hasselt, Guez and Silver, "Deep Reinforcement Learning with
//! Double Q-learning", AAAI 2016) for an [`mlp`] whose outputs are the action values, over
//! caller storage: the seed paper's learner (`reference/pitch-irl.md` §9, [`PAPER`]).
//!
//! One [`Learner::update`] takes a batch of `b` transitions (`s, a, R, s′, done, γᵏ`, as
//! [`crate::learn::nstep`] makes them; gathered from the caller's replay storage, e.g. a
//! [`Store`]) with importance weights `w` (from [`crate::learn::replay`]; 1 for uniform
//! replay), and:
//!
//! ```text
//! a*  = argmax_a Q_online(s′, a)                 Double DQN (first index on ties)
//! y   = R + γᵏ · Q_target(s′, a*)                 (DQN: R + γᵏ · max_a Q_target(s′, a))
//! y   = R                                         when done (terminated)
//! δ   = Q_online(s, a) − y                        y is a constant (no gradient)
//! L   = (1/b) Σ_i w_i · ℓ(δ_i)                    TD loss
//!     + extra terms (an [`Extra`] hook: their gradient w.r.t. the Q outputs of s)
//!     + λ · c · Σ_{θ ∈ S} θ²                      optional [`L2`] regulariser
//! ```
//!
//! with `ℓ` the Huber loss with threshold 1 (`torch.nn.functional.smooth_l1_loss`, as
//! Stable-Baselines3 and Dopamine use: `½δ²` for `|δ| < 1`, `|δ| − ½` otherwise) or the
//! squared error `δ²` (`mse_loss`). Then one batched backward of `∂L/∂Q(s)`, optional
//! gradient-norm clipping ([`adam::clip_grad_norm`]), one [`Adam`] step, and the new
//! priorities `|δ_i|` for the replay. The target network is a second parameter vector the
//! caller keeps ([`sync_target`] copies the online parameters into it; [`polyak`] is the
//! soft variant).
//!
//! # Arithmetic and order
//!
//! `f32` throughout, sums in batch order, the network arithmetic is [`mlp`]'s. The forward
//! passes run on `s′` first (online for the argmax, then target) and on `s` last, so that
//! the activations of `s` are those the backward reads. `∂L/∂Q(s_i, a_i) = (w_i · ℓ′(δ_i)) /
//! b`, other outputs 0, then the extra terms add theirs. The L2 gradient `2λc·θ` is added
//! to the back-propagated gradient before clipping, as `loss.backward()` would.
//!
//! # Errors before any step
//!
//! The batch is checked for lengths, actions and finiteness (and non-negative weights)
//! before anything runs; the Q values of both networks, the loss and the gradient norm are
//! checked before the step. On any error the parameters and the optimiser are unchanged.

use crate::learn::adam::{self, Adam};
use crate::learn::nstep;
use crate::math;
use crate::policy::mlp::{self, Shape};
use crate::rng::Rng;
use core::fmt;

/// The expert action of a transition that has none ([`Store::expert`]).
pub const NO_EXPERT: u32 = u32::MAX;

/// A linear schedule `start → end` over `steps` steps, then `end` (the ε-greedy schedule of
/// §9, and β of prioritized replay): at step `t < steps`, `start + (end − start) · t/steps`
/// computed in `f64` and rounded to `f32` once; `end` exactly from `steps` on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Linear {
    /// The value at step 0.
    pub start: f32,
    /// The value from `steps` on.
    pub end: f32,
    /// Steps of the ramp (0: always `end`).
    pub steps: u64,
}

impl Linear {
    /// §9's exploration: ε from 1.0 to 0.02 over 10,000 steps.
    pub const PAPER_EPSILON: Linear = Linear {
        start: 1.0,
        end: 0.02,
        steps: 10_000,
    };

    /// The value at step `t`.
    ///
    /// ```
    /// use soccerlab_core::learn::dqn::Linear;
    /// let e = Linear::PAPER_EPSILON;
    /// assert_eq!((e.at(0), e.at(5_000), e.at(10_000), e.at(1 << 40)), (1.0, 0.51, 0.02, 0.02));
    /// ```
    pub fn at(&self, t: u64) -> f32 {
        if t >= self.steps {
            return self.end;
        }
        let f = t as f64 / self.steps as f64;
        (self.start as f64 + (self.end as f64 - self.start as f64) * f) as f32
    }
}

/// The seed paper's DQN/DDQN settings (`reference/pitch-irl.md` §9).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Defaults {
    /// Transitions per update (500).
    pub batch: u32,
    /// Hidden units per layer (256; the pitch Q-net is 61 → 256 → 256 → 12).
    pub hidden: u16,
    /// Discount γ (0.99).
    pub gamma: f32,
    /// Adam learning rate (0.00025).
    pub lr: f32,
    /// n of the n-step returns (16).
    pub n_step: u32,
    /// Environment steps before learning starts (2,000).
    pub warmup: u64,
    /// ε-greedy exploration (1.0 → 0.02 over 10,000 steps).
    pub epsilon: Linear,
    /// Environment steps between target-network syncs (10,000).
    pub target_every: u64,
}

/// §9's values. The paper does not say how often it updates between environment steps,
/// which replay α and β it uses ([`crate::learn::replay::Config::SCHAUL`] is Schaul et
/// al.'s), nor whether it clips gradients.
pub const PAPER: Defaults = Defaults {
    batch: 500,
    hidden: 256,
    gamma: 0.99,
    lr: 2.5e-4,
    n_step: 16,
    warmup: 2_000,
    epsilon: Linear::PAPER_EPSILON,
    target_every: 10_000,
};

/// The per-sample TD loss `ℓ`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Loss {
    /// Huber with threshold 1: `½δ²` for `|δ| < 1`, else `|δ| − ½` (`smooth_l1_loss`).
    Huber,
    /// `δ²` (`mse_loss`, no ½).
    Mse,
}

/// How the L2 sum is scaled.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum L2Scale {
    /// `‖θ‖²`, the sum of squares (c = 1).
    Sum,
    /// The mean square, `‖θ‖² / |S|` (c = 1/|S|).
    Mean,
}

/// The L2 regulariser `λ · c · Σ_{θ ∈ S} θ²`: `S` is every weight of every layer, plus
/// every bias when `biases` (DQfD, Hester et al. 2018: "applied to the weights and biases
/// of the network"), and `c` the [`L2Scale`]. `λ = 0` is off.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct L2 {
    /// λ.
    pub lambda: f32,
    /// Sum or mean.
    pub scale: L2Scale,
    /// Whether the biases are in `S`.
    pub biases: bool,
}

impl L2 {
    /// No regulariser.
    pub const OFF: L2 = L2 {
        lambda: 0.0,
        scale: L2Scale::Sum,
        biases: true,
    };
}

/// The learner's hyperparameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Double DQN's target (else DQN's).
    pub double: bool,
    /// The TD loss.
    pub loss: Loss,
    /// Adam learning rate.
    pub lr: f32,
    /// Largest batch (the workspace is sized for it).
    pub batch: u32,
    /// Clip the global gradient norm to this.
    pub max_grad_norm: Option<f32>,
    /// The L2 regulariser.
    pub l2: L2,
}

impl Config {
    /// The seed paper's DDQN (§9): Double DQN, Huber, lr 2.5e-4, batch 500, no clipping,
    /// no regulariser.
    pub const PAPER: Config = Config {
        double: true,
        loss: Loss::Huber,
        lr: 2.5e-4,
        batch: 500,
        max_grad_norm: None,
        l2: L2::OFF,
    };
}

/// A batch of `b` transitions in caller slices (`b = actions.len()`).
#[derive(Clone, Copy, Debug)]
pub struct Batch<'a> {
    /// `s`, `b × inputs`.
    pub obs: &'a [f32],
    /// `a`, `b`.
    pub actions: &'a [u32],
    /// The n-step returns `R`, `b`.
    pub rewards: &'a [f32],
    /// `s′`, `b × inputs`.
    pub next_obs: &'a [f32],
    /// Non-zero: terminated, no bootstrap; `b`.
    pub done: &'a [u8],
    /// `γᵏ` of the bootstrap, `b`.
    pub discounts: &'a [f32],
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The online parameters.
    Params,
    /// The target parameters.
    Target,
    /// The observations.
    Obs,
    /// The actions.
    Actions,
    /// The rewards.
    Rewards,
    /// The next observations.
    NextObs,
    /// The done flags.
    Done,
    /// The discounts.
    Discounts,
    /// The importance weights.
    Weights,
    /// The TD errors written back.
    TdErrors,
    /// The targets written by [`Learner::targets`].
    Targets,
    /// The expert actions.
    Expert,
    /// The workspace.
    Work,
    /// A gather's indices.
    Indices,
}

/// Why a call was refused or an update stopped (nothing moved).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The network shape is invalid.
    Shape(mlp::Error),
    /// A batch of 0, a coefficient not finite, a negative λ or learning rate, or a
    /// clipping norm that is not positive.
    Config,
    /// A slice has the wrong length (a batch of 0 or above `batch` counts, on `Actions`).
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// An action at or past the network's outputs.
    BadAction {
        /// The sample.
        sample: u32,
        /// The action.
        action: u32,
    },
    /// An input is NaN or infinite, or a weight is negative.
    NonFiniteInput {
        /// The slice.
        buffer: Buffer,
        /// The first bad position.
        index: u64,
    },
    /// A Q value of either network, the loss or the gradient norm is not finite: no step.
    NonFinite,
    /// The [`Extra`] term refused the batch: no step.
    Extra,
    /// A slot past the storage's capacity.
    BadSlot {
        /// The slot.
        slot: u32,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Shape(e) => write!(f, "network: {e}"),
            Error::Config => write!(
                f,
                "DQN needs batch >= 1, finite lr and lambda >= 0, and a positive clipping norm"
            ),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::BadAction { sample, action } => {
                write!(f, "sample {sample}: action {action} is not an output")
            }
            Error::NonFiniteInput { buffer, index } => {
                write!(f, "{buffer:?}[{index}] is NaN, infinite or negative")
            }
            Error::NonFinite => write!(
                f,
                "a Q value, the loss or the gradient is not finite (no step taken)"
            ),
            Error::Extra => write!(f, "the extra loss term refused the batch (no step taken)"),
            Error::BadSlot { slot } => write!(f, "slot {slot} is past the storage"),
        }
    }
}

/// An additive loss term on the Q outputs of the batch's observations (e.g. DQAAS's
/// supervised term, [`crate::learn::dqaas::Supervision`]).
pub trait Extra {
    /// `q` holds the online network's outputs on `s` (`b × actions`, row-major); add
    /// `∂term/∂q` to `d_q` (same layout, holding the TD gradient) and return the term's
    /// value. `None` refuses the batch (e.g. a size it does not know): the update stops
    /// with [`Error::Extra`] before any step.
    fn add(&mut self, q: &[f32], actions: usize, d_q: &mut [f32]) -> Option<f32>;
}

/// No extra term.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct NoExtra;

impl Extra for NoExtra {
    fn add(&mut self, _: &[f32], _: usize, _: &mut [f32]) -> Option<f32> {
        Some(0.0)
    }
}

/// Two terms, `A` first: the sum of their values (`None` if either refuses).
impl<A: Extra, B: Extra> Extra for (A, B) {
    fn add(&mut self, q: &[f32], actions: usize, d_q: &mut [f32]) -> Option<f32> {
        let a = self.0.add(q, actions, d_q)?;
        let b = self.1.add(q, actions, d_q)?;
        Some(a + b)
    }
}

impl<F: FnMut(&[f32], usize, &mut [f32]) -> Option<f32>> Extra for F {
    fn add(&mut self, q: &[f32], actions: usize, d_q: &mut [f32]) -> Option<f32> {
        self(q, actions, d_q)
    }
}

/// What an update computed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    /// The whole loss `td + extra + l2`.
    pub loss: f32,
    /// The weighted TD loss.
    pub td_loss: f32,
    /// The extra terms.
    pub extra_loss: f32,
    /// The L2 term.
    pub l2_loss: f32,
    /// Gradient norm before clipping.
    pub grad_norm: f32,
    /// Mean of `Q(s, a)` over the batch.
    pub mean_q: f32,
    /// Mean of the targets `y`.
    pub mean_target: f32,
    /// Mean of `|δ|`.
    pub mean_abs_td: f32,
}

/// Values of the workspace a [`Learner`] needs for batches of up to `batch`: the forward
/// workspace, four `batch × outputs` blocks (Q of `s`, its gradient, online and target Q of
/// `s′`), the targets and `|δ|`, the backward scratch and one gradient of every parameter.
pub fn workspace_len(shape: &Shape, batch: usize) -> usize {
    let a = shape.outputs as usize;
    shape.workspace_len(batch)
        + 4 * batch * a
        + 2 * batch
        + shape.scratch_len(batch)
        + shape.param_count()
}

struct Parts<'w> {
    acts: &'w mut [f32],
    q: &'w mut [f32],
    d_q: &'w mut [f32],
    q_next: &'w mut [f32],
    q_next_t: &'w mut [f32],
    y: &'w mut [f32],
    td: &'w mut [f32],
    scratch: &'w mut [f32],
    grads: &'w mut [f32],
}

fn split<'w>(work: &'w mut [f32], shape: &Shape, batch: usize, b: usize) -> Parts<'w> {
    let a = shape.outputs as usize;
    let (acts, rest) = work.split_at_mut(shape.workspace_len(batch));
    let (q, rest) = rest.split_at_mut(batch * a);
    let (d_q, rest) = rest.split_at_mut(batch * a);
    let (q_next, rest) = rest.split_at_mut(batch * a);
    let (q_next_t, rest) = rest.split_at_mut(batch * a);
    let (y, rest) = rest.split_at_mut(batch);
    let (td, rest) = rest.split_at_mut(batch);
    let (scratch, rest) = rest.split_at_mut(shape.scratch_len(batch));
    let grads = &mut rest[..shape.param_count()];
    Parts {
        acts,
        q: &mut q[..b * a],
        d_q: &mut d_q[..b * a],
        q_next: &mut q_next[..b * a],
        q_next_t: &mut q_next_t[..b * a],
        y: &mut y[..b],
        td: &mut td[..b],
        scratch,
        grads,
    }
}

/// The greedy action of a row of action values ([`crate::policy::greedy`]: the first on
/// ties, NaN never wins); here for the learners, whose targets take it.
pub use crate::policy::greedy;

/// ε-greedy: one [`Rng::unit_f32`] draw; below `epsilon`, one [`Rng::below`]`(q.len())`
/// draw for a uniform action, else [`greedy`].
pub fn epsilon_greedy(q: &[f32], epsilon: f32, rng: &mut Rng) -> u32 {
    if rng.unit_f32() < epsilon {
        rng.below(q.len() as u32)
    } else {
        greedy(q)
    }
}

/// Copies the online parameters into the target network (the hard update of DQN).
pub fn sync_target(params: &[f32], target: &mut [f32]) -> Result<(), Error> {
    if params.len() != target.len() {
        return Err(Error::Length {
            buffer: Buffer::Target,
            needed: params.len() as u64,
            got: target.len() as u64,
        });
    }
    target.copy_from_slice(params);
    Ok(())
}

/// The soft update `θ′ ← θ′·(1 − τ) + τ·θ` (Stable-Baselines3's `polyak_update` order).
pub fn polyak(params: &[f32], target: &mut [f32], tau: f32) -> Result<(), Error> {
    if params.len() != target.len() {
        return Err(Error::Length {
            buffer: Buffer::Target,
            needed: params.len() as u64,
            got: target.len() as u64,
        });
    }
    if !(0.0..=1.0).contains(&tau) {
        return Err(Error::Config);
    }
    let keep = 1.0 - tau;
    for (t, &p) in target.iter_mut().zip(params) {
        *t = *t * keep + tau * p;
    }
    Ok(())
}

/// Replay storage as a struct of slices, `capacity = actions.len()` rows (the layout a
/// [`Batch`] reads): row `i`'s observation at `obs[i·obs_dim..]`, and so on. `expert`
/// holds a demonstration action per row ([`NO_EXPERT`] for none), for DQAAS.
#[derive(Debug)]
pub struct Store<'a> {
    /// Values per observation.
    pub obs_dim: usize,
    /// `capacity × obs_dim`.
    pub obs: &'a mut [f32],
    /// `capacity`.
    pub actions: &'a mut [u32],
    /// `capacity`.
    pub rewards: &'a mut [f32],
    /// `capacity × obs_dim`.
    pub next_obs: &'a mut [f32],
    /// `capacity`.
    pub done: &'a mut [u8],
    /// `capacity`.
    pub discounts: &'a mut [f32],
    /// `capacity`.
    pub expert: &'a mut [u32],
}

impl<'a> Store<'a> {
    /// Checks that every slice holds `capacity` rows.
    pub fn validate(&self) -> Result<(), Error> {
        let n = self.actions.len();
        let d = self.obs_dim;
        for (buffer, needed, got) in [
            (Buffer::Obs, n * d, self.obs.len()),
            (Buffer::Rewards, n, self.rewards.len()),
            (Buffer::NextObs, n * d, self.next_obs.len()),
            (Buffer::Done, n, self.done.len()),
            (Buffer::Discounts, n, self.discounts.len()),
            (Buffer::Expert, n, self.expert.len()),
        ] {
            if needed != got {
                return Err(Error::Length {
                    buffer,
                    needed: needed as u64,
                    got: got as u64,
                });
            }
        }
        Ok(())
    }

    /// Rows.
    pub fn capacity(&self) -> usize {
        self.actions.len()
    }

    /// Writes an n-step transition into row `slot` with its expert action.
    pub fn write(
        &mut self,
        slot: u32,
        t: &nstep::Transition<'_>,
        expert: u32,
    ) -> Result<(), Error> {
        self.validate()?;
        let (s, d) = (slot as usize, self.obs_dim);
        if s >= self.capacity() {
            return Err(Error::BadSlot { slot });
        }
        for (buffer, v) in [(Buffer::Obs, t.obs), (Buffer::NextObs, t.next_obs)] {
            if v.len() != d {
                return Err(Error::Length {
                    buffer,
                    needed: d as u64,
                    got: v.len() as u64,
                });
            }
        }
        self.obs[s * d..(s + 1) * d].copy_from_slice(t.obs);
        self.next_obs[s * d..(s + 1) * d].copy_from_slice(t.next_obs);
        self.actions[s] = t.action;
        self.rewards[s] = t.reward;
        self.done[s] = t.done as u8;
        self.discounts[s] = t.discount;
        self.expert[s] = expert;
        Ok(())
    }

    /// Copies rows `indices` (in order) into rows `0..indices.len()` of `out`.
    pub fn gather(&self, indices: &[u32], out: &mut Store<'_>) -> Result<(), Error> {
        self.validate()?;
        out.validate()?;
        let d = self.obs_dim;
        if out.obs_dim != d || out.capacity() < indices.len() {
            return Err(Error::Length {
                buffer: Buffer::Indices,
                needed: out.capacity() as u64,
                got: indices.len() as u64,
            });
        }
        if let Some(&slot) = indices.iter().find(|&&i| i as usize >= self.capacity()) {
            return Err(Error::BadSlot { slot });
        }
        for (r, &i) in indices.iter().enumerate() {
            let i = i as usize;
            out.obs[r * d..(r + 1) * d].copy_from_slice(&self.obs[i * d..(i + 1) * d]);
            out.next_obs[r * d..(r + 1) * d].copy_from_slice(&self.next_obs[i * d..(i + 1) * d]);
            out.actions[r] = self.actions[i];
            out.rewards[r] = self.rewards[i];
            out.done[r] = self.done[i];
            out.discounts[r] = self.discounts[i];
            out.expert[r] = self.expert[i];
        }
        Ok(())
    }

    /// Rows `0..rows` as a [`Batch`] (fewer if the storage holds fewer).
    pub fn batch(&self, rows: usize) -> Batch<'_> {
        let n = rows.min(self.capacity());
        let d = self.obs_dim;
        Batch {
            obs: &self.obs[..(n * d).min(self.obs.len())],
            actions: &self.actions[..n],
            rewards: &self.rewards[..n.min(self.rewards.len())],
            next_obs: &self.next_obs[..(n * d).min(self.next_obs.len())],
            done: &self.done[..n.min(self.done.len())],
            discounts: &self.discounts[..n.min(self.discounts.len())],
        }
    }
}

/// A DQN / Double DQN learner: configuration, shape, optimiser and workspace. The online
/// and target parameters stay with the caller.
///
/// ```
/// use soccerlab_core::learn::{adam::{self, Adam}, dqn};
/// use soccerlab_core::policy::mlp;
/// let shape = mlp::Shape::new(61, &[256, 256], 12).unwrap(); // the pitch Q-net
/// let n = shape.param_count();
/// let (mut m, mut v) = (vec![0.0; n], vec![0.0; n]);
/// let mut work = vec![0.0; dqn::workspace_len(&shape, 500)];
/// let adam = Adam::new(adam::Config::TORCH, &mut m, &mut v).unwrap();
/// let learner = dqn::Learner::new(dqn::Config::PAPER, shape, adam, &mut work).unwrap();
/// # let _ = learner;
/// ```
#[derive(Debug)]
pub struct Learner<'a> {
    /// The hyperparameters (may change between updates; the workspace must fit `batch`).
    pub config: Config,
    shape: Shape,
    adam: Adam<'a>,
    work: &'a mut [f32],
    updates: u64,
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
        let l = Learner {
            config,
            shape,
            adam,
            work,
            updates: 0,
        };
        l.check_config()?;
        Ok(l)
    }

    /// The network shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The optimiser (its state and moments are what a checkpoint saves).
    pub fn adam(&self) -> &Adam<'a> {
        &self.adam
    }

    /// Updates taken by this learner.
    pub fn updates(&self) -> u64 {
        self.updates
    }

    fn check_config(&self) -> Result<(), Error> {
        let c = &self.config;
        let ok = c.batch >= 1
            && c.lr.is_finite()
            && c.lr >= 0.0
            && c.l2.lambda.is_finite()
            && c.l2.lambda >= 0.0
            && c.max_grad_norm.is_none_or(|m| m.is_finite() && m > 0.0);
        if !ok {
            return Err(Error::Config);
        }
        let needed = workspace_len(&self.shape, c.batch as usize);
        if self.work.len() < needed {
            return Err(Error::Length {
                buffer: Buffer::Work,
                needed: needed as u64,
                got: self.work.len() as u64,
            });
        }
        Ok(())
    }

    /// Checks the parameters' and the batch's lengths, the actions and the finiteness;
    /// returns `b`.
    fn check(&self, params: &[f32], target: &[f32], batch: &Batch<'_>) -> Result<usize, Error> {
        self.check_config()?;
        let b = batch.actions.len();
        let (n_in, n_out) = (self.shape.inputs as usize, self.shape.outputs as usize);
        let count = self.shape.param_count();
        if b == 0 || b > self.config.batch as usize {
            return Err(Error::Length {
                buffer: Buffer::Actions,
                needed: self.config.batch as u64,
                got: b as u64,
            });
        }
        for (buffer, needed, got) in [
            (Buffer::Params, count, params.len()),
            (Buffer::Target, count, target.len()),
            (Buffer::Obs, b * n_in, batch.obs.len()),
            (Buffer::Rewards, b, batch.rewards.len()),
            (Buffer::NextObs, b * n_in, batch.next_obs.len()),
            (Buffer::Done, b, batch.done.len()),
            (Buffer::Discounts, b, batch.discounts.len()),
        ] {
            if needed != got {
                return Err(Error::Length {
                    buffer,
                    needed: needed as u64,
                    got: got as u64,
                });
            }
        }
        if let Some((s, &a)) = batch
            .actions
            .iter()
            .enumerate()
            .find(|&(_, &a)| a as usize >= n_out)
        {
            return Err(Error::BadAction {
                sample: s as u32,
                action: a,
            });
        }
        for (buffer, values) in [
            (Buffer::Obs, batch.obs),
            (Buffer::Rewards, batch.rewards),
            (Buffer::NextObs, batch.next_obs),
            (Buffer::Discounts, batch.discounts),
        ] {
            finite(buffer, values)?;
        }
        Ok(b)
    }

    /// The TD targets `y` of `batch` (module docs) into `out` (`b` values), without a step.
    pub fn targets(
        &mut self,
        params: &[f32],
        target: &[f32],
        batch: &Batch<'_>,
        out: &mut [f32],
    ) -> Result<(), Error> {
        let b = self.check(params, target, batch)?;
        if out.len() != b {
            return Err(Error::Length {
                buffer: Buffer::Targets,
                needed: b as u64,
                got: out.len() as u64,
            });
        }
        let mut p = split(self.work, &self.shape, self.config.batch as usize, b);
        let _ = compute_targets(&self.shape, &self.config, params, target, batch, &mut p)?;
        out.copy_from_slice(p.y);
        Ok(())
    }

    /// The loss of `batch` with importance `weights` and the `extra` term, and its gradient
    /// with respect to the online parameters (L2 included, not clipped), without a step.
    pub fn gradient<E: Extra + ?Sized>(
        &mut self,
        params: &[f32],
        target: &[f32],
        batch: &Batch<'_>,
        weights: &[f32],
        extra: &mut E,
    ) -> Result<(Stats, &[f32]), Error> {
        let stats = self.compute(params, target, batch, weights, extra, None)?;
        let b = batch.actions.len();
        let p = split(self.work, &self.shape, self.config.batch as usize, b);
        Ok((stats, p.grads))
    }

    /// One update (module docs): writes `|δ_i|` into `td_abs` (`b` values; the new
    /// priorities for [`crate::learn::replay::Prioritized::update`]) and takes one Adam
    /// step on `params`. On error nothing moved (`td_abs` included).
    pub fn update<E: Extra + ?Sized>(
        &mut self,
        params: &mut [f32],
        target: &[f32],
        batch: &Batch<'_>,
        weights: &[f32],
        td_abs: &mut [f32],
        extra: &mut E,
    ) -> Result<Stats, Error> {
        let b = batch.actions.len();
        if td_abs.len() != b {
            return Err(Error::Length {
                buffer: Buffer::TdErrors,
                needed: b as u64,
                got: td_abs.len() as u64,
            });
        }
        let stats = self.compute(
            params,
            target,
            batch,
            weights,
            extra,
            self.config.max_grad_norm,
        )?;
        let p = split(self.work, &self.shape, self.config.batch as usize, b);
        self.adam
            .step(self.config.lr, params, p.grads)
            .map_err(|_| Error::Length {
                buffer: Buffer::Params,
                needed: self.adam.len() as u64,
                got: params.len() as u64,
            })?;
        td_abs.copy_from_slice(p.td);
        self.updates += 1;
        Ok(stats)
    }

    /// Forward passes, loss, gradient (clipped when `clip`); leaves the gradient and `|δ|`
    /// in the workspace. Errors before anything outside the workspace is touched.
    fn compute<E: Extra + ?Sized>(
        &mut self,
        params: &[f32],
        target: &[f32],
        batch: &Batch<'_>,
        weights: &[f32],
        extra: &mut E,
        clip: Option<f32>,
    ) -> Result<Stats, Error> {
        let b = self.check(params, target, batch)?;
        if weights.len() != b {
            return Err(Error::Length {
                buffer: Buffer::Weights,
                needed: b as u64,
                got: weights.len() as u64,
            });
        }
        if let Some(i) = weights.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(Error::NonFiniteInput {
                buffer: Buffer::Weights,
                index: i as u64,
            });
        }
        let (shape, cfg) = (self.shape, self.config);
        let a_n = shape.outputs as usize;
        let mut p = split(self.work, &shape, cfg.batch as usize, b);
        let mean_target = compute_targets(&shape, &cfg, params, target, batch, &mut p)?;
        mlp::forward(&shape, params, batch.obs, b, p.acts, p.q).map_err(Error::Shape)?;
        if p.q.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite);
        }
        p.d_q.fill(0.0);
        let nf = b as f32;
        let (mut sum, mut sum_q, mut sum_td) = (0.0f32, 0.0f32, 0.0f32);
        let rows = batch.actions.iter().zip(p.y.iter()).zip(weights);
        for (i, (((&action, &y), &wt), td)) in rows.zip(p.td.iter_mut()).enumerate() {
            let at = i * a_n + action as usize;
            let qa = p.q[at];
            let delta = qa - y;
            let ad = math::abs(delta);
            let (l, g) = match cfg.loss {
                Loss::Huber => {
                    if ad < 1.0 {
                        (0.5 * delta * delta, delta)
                    } else {
                        (ad - 0.5, if delta < 0.0 { -1.0 } else { 1.0 })
                    }
                }
                Loss::Mse => (delta * delta, 2.0 * delta),
            };
            sum += wt * l;
            p.d_q[at] = wt * g / nf;
            *td = ad;
            sum_q += qa;
            sum_td += ad;
        }
        let td_loss = sum / nf;
        let extra_loss = extra.add(p.q, a_n, p.d_q).ok_or(Error::Extra)?;
        p.grads.fill(0.0);
        mlp::backward(
            &shape, params, batch.obs, b, p.acts, p.d_q, p.grads, p.scratch,
        )
        .map_err(Error::Shape)?;
        let l2_loss = add_l2(&shape, &cfg.l2, params, p.grads);
        let loss = td_loss + extra_loss + l2_loss;
        let grad_norm = match clip {
            Some(m) => adam::clip_grad_norm(p.grads, m),
            None => adam::grad_norm(p.grads),
        };
        if !(loss.is_finite() && grad_norm.is_finite()) {
            return Err(Error::NonFinite);
        }
        Ok(Stats {
            loss,
            td_loss,
            extra_loss,
            l2_loss,
            grad_norm,
            mean_q: sum_q / nf,
            mean_target,
            mean_abs_td: sum_td / nf,
        })
    }
}

fn finite(buffer: Buffer, values: &[f32]) -> Result<(), Error> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::NonFiniteInput {
            buffer,
            index: i as u64,
        }),
        None => Ok(()),
    }
}

/// Fills `p.y` with the targets (online then target forward on `s′`); returns their mean.
fn compute_targets(
    shape: &Shape,
    cfg: &Config,
    params: &[f32],
    target: &[f32],
    batch: &Batch<'_>,
    p: &mut Parts<'_>,
) -> Result<f32, Error> {
    let b = batch.actions.len();
    let a_n = shape.outputs as usize;
    if cfg.double {
        mlp::forward(shape, params, batch.next_obs, b, p.acts, p.q_next).map_err(Error::Shape)?;
        if p.q_next.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite);
        }
    }
    mlp::forward(shape, target, batch.next_obs, b, p.acts, p.q_next_t).map_err(Error::Shape)?;
    if p.q_next_t.iter().any(|v| !v.is_finite()) {
        return Err(Error::NonFinite);
    }
    let mut sum = 0.0f32;
    for i in 0..b {
        let row_t = &p.q_next_t[i * a_n..(i + 1) * a_n];
        let y = if batch.done[i] != 0 {
            batch.rewards[i]
        } else {
            let boot = if cfg.double {
                row_t[greedy(&p.q_next[i * a_n..(i + 1) * a_n]) as usize]
            } else {
                row_t[greedy(row_t) as usize]
            };
            batch.rewards[i] + batch.discounts[i] * boot
        };
        p.y[i] = y;
        sum += y;
    }
    Ok(sum / b as f32)
}

/// Adds the L2 gradient `2λc·θ` to `grads` and returns `λc·Σθ²` (squares in parameter
/// order over `S`; see [`L2`]).
fn add_l2(shape: &Shape, l2: &L2, params: &[f32], grads: &mut [f32]) -> f32 {
    if l2.lambda == 0.0 {
        return 0.0;
    }
    let count = if l2.biases {
        shape.param_count()
    } else {
        shape.macs() as usize
    };
    let c = match l2.scale {
        L2Scale::Sum => l2.lambda,
        L2Scale::Mean => l2.lambda / count as f32,
    };
    let k = 2.0 * c;
    let mut sq = 0.0f32;
    for l in 0..shape.layers() {
        let Some(layer) = shape.layer(l) else { break };
        let end = if l2.biases {
            layer.bias + layer.outputs
        } else {
            layer.bias
        };
        for (g, &t) in grads[layer.weights..end]
            .iter_mut()
            .zip(&params[layer.weights..end])
        {
            sq += t * t;
            *g += k * t;
        }
    }
    c * sq
}

#[cfg(test)]
#[path = "dqn_tests.rs"]
mod tests;
