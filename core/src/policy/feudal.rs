//! The feudal manager/worker network of Pen Football (`FeudalMarkovPolicy(obs_dim = 12,
//! goal_dim = 16, hidden_dim = 128, horizon = 10)`, reference/pen-football.md §13), a
//! Markov variant of FeUdal Networks (Vezhnevets, Osindero, Schaul, Heess, Jaderberg,
//! Silver and Kavukcuoglu, "FeUdal Networks for Hierarchical Reinforcement Learning",
//! ICML 2017), over caller storage.
//!
//! ```text
//! perception  s  = tanh(LayerNorm(Linear(H → G)(ReLU(Linear(O → H)(obs)))))
//! manager     h  = ReLU(Linear(G → H)(s));  mu = Linear(H → G)(h);  V_M = Linear(H → 1)(h)
//!             z ~ N(mu, exp(log_std))  (log_std: G learned values)
//!             ẑ = z / max(‖z‖, 1e-12);  g = mean of the last ≤ horizon slices ẑ  ([`Goals`])
//! worker      x  = ReLU(Linear(H → H)(ReLU(Linear(O → H)(obs))))
//!             per head k: U_k = Linear(H → 2·G)(x) as 2 × G,  b_k = Linear(H → 2)(x)
//!             logits_k = U_k · g + b_k;  V_W = Linear(H → 1)(x)
//! intrinsic   r_I(t) = 0.1 · mean_i cos(s_{t+1} − s_{t−i}, g_{t−i})  over the ≤ horizon
//!             (s, g) pairs of the episode held in [`Goals`]
//! ```
//!
//! with `O` observations, `G` goal dimensions, `H` hidden units ([`Shape`]), three 2-way
//! heads (left, right, jump: [`Heads::PEN`]). The goal reaches the worker as an input: no
//! gradient flows from the worker to the manager (the reference detaches it). The
//! perception is trained only through the manager (its mean and value); the worker reads the
//! raw observation. [`crate::learn::feudal`] trains all of it by PPO in one loss.
//!
//! # What differs from FeUdal Networks
//!
//! - **Markov**: no recurrent cores. FuN's manager is a dilated LSTM and its worker an
//!   LSTM; here both are MLPs of the current observation, and the only memory is the goal
//!   pooling window ([`Goals`]), reset at every episode start.
//! - The manager is a stochastic policy over goal slices: `z ~ N(mu, exp(log_std))` with a
//!   state-independent `log_std`, trained by PPO on the extrinsic reward (the slice is its
//!   action), not by FuN's transition policy gradient. FuN's goal is the manager's
//!   deterministic, normalised output.
//! - FuN pools the last `c` goals and projects them with a learned bias-free `φ` to the
//!   worker's embedding size; here the pooled goal `g` (a mean, not a sum) multiplies `U_k`
//!   directly (the embedding size is `G`).
//! - The intrinsic reward compares `s_{t+1} − s_{t−i}` for `i = 0 … n − 1` (the current step
//!   included) with the *pooled* goal `g_{t−i}` in use at that step, as the reference
//!   implementation stores `(s_t, g_t)` pairs; FuN uses `s_t − s_{t−i}`, `i = 1 … c`, with
//!   the manager's raw goals. A pair whose state change or goal has norm ≤ 1e-6 adds 0 (and
//!   still counts in the mean), as the reference does; an empty history gives 0.
//! - The slice is normalised as `torch.nn.functional.normalize` does: `z / max(‖z‖, 1e-12)`
//!   (a zero slice stays zero).
//! - The pooled goal is the mean of the slices **held** (fewer than `horizon` at the start
//!   of an episode; [`GoalMean::Held`], the default). The reference implementation keeps a
//!   zero-filled window of `horizon` slices and always divides by `horizon`, so its goal
//!   grows from `ẑ/horizon` over the first steps: [`GoalMean::Window`] reproduces that.
//! - Gaussian draws are Box–Muller pairs over [`Rng::unit_f32`] (24-bit uniforms):
//!   `r = √(−2 ln(1 − u₁))`, `θ = 2π u₂`, `ε = (r cos θ, r sin θ)` for dimensions `2k` and
//!   `2k + 1` (an odd last dimension uses `r cos θ` and drops the sine), libm's `logf`,
//!   `sqrtf`, `cosf`, `sinf`; then `z = mu + exp(log_std) · ε`. PyTorch draws differently,
//!   so sampled games are not PyTorch's, but every draw is bit-identical on every target.
//!
//! # Parameter layout
//!
//! One flat `&[f32]` (the checkpoint content), in this order ([`Shape::layout`] gives the
//! offsets, [`Shape::param_count`] the total; every sub-network is an [`mlp`] in its own
//! input-major layout):
//!
//! | part | [`Layout`] field | values | PyTorch module of the reference |
//! |---|---|---|---|
//! | perception MLP `O → H → G` | `perception` | `(O + 1)H + (H + 1)G` | `percept_net.0`, `percept_net.2` |
//! | LayerNorm gain | `ln_gain` | `G` | `percept_net.3.weight` |
//! | LayerNorm bias | `ln_bias` | `G` | `percept_net.3.bias` |
//! | manager MLP `G → H → G + 1` | `manager` | `(G + 1)H + (H + 1)(G + 1)` | `manager_net.0`; output `o < G` is `manager_mu` row `o`, output `G` is `manager_value_head` |
//! | `log_std` | `log_std` | `G` | `manager_log_std` |
//! | worker MLP `O → H → H → 6G + 7` | `worker` | `(O + 1)H + (H + 1)H + (H + 1)(6G + 7)` | `worker_net.0`, `worker_net.2`; outputs below |
//!
//! The worker's outputs (and so the columns of its last layer): `U_left`, `U_right`,
//! `U_jump` (`2G` each; `U_k[a][j]` at `2G·k + G·a + j`, the row-major `view(2, G)` of the
//! reference's `worker_head_*_U`), then the six biases `b_left[0], b_left[1], b_right[0],
//! …, b_jump[1]` (`worker_head_*_b`: [`Heads::PEN`]'s logit order), then the value
//! (`worker_value_head`). Pen Football's shape ([`Shape::PEN`]) has 39,608 parameters.
//!
//! # Arithmetic
//!
//! The MLPs are [`mlp`]'s (a row's bits do not depend on the batch or the target). Per row,
//! LayerNorm (PyTorch semantics: biased variance, ε = 1e-5) is `mean = Σ y / G`, `var =
//! Σ (y − mean)² / G` (sums in index order), `x̂ = (y − mean) · (1 / √(var + ε))`, then
//! `s = tanh(x̂ · gain + bias)` through libm. A logit is `(Σ_j U[a][j] · g[j]) + b[a]`, the
//! sum from 0 in `j` order. The batched [`forward`] and the batch-1 [`forward_one`] give
//! the same bits.

use super::dist::{self, Heads};
use super::mlp;
use super::net::Mode;
use super::{Policy, observation};
use crate::env::{Env, MAX_OBSERVATION};
use crate::math;
use crate::rng::Rng;
use core::fmt;

/// Largest goal dimension `G` (the fixed arrays of [`Goals`] and [`One`]).
pub const MAX_GOAL: usize = 32;
/// Longest goal window (`horizon`).
pub const MAX_HORIZON: usize = 16;
/// Worker heads (left, right, jump), 2 actions each.
pub const HEADS: usize = 3;
/// Worker logits (2 per head).
pub const LOGITS: usize = 6;
/// Most worker outputs (`6 · MAX_GOAL + 7`).
pub const MAX_WORKER_OUTPUTS: usize = 6 * MAX_GOAL + 7;
/// LayerNorm's ε (PyTorch's default).
pub const LN_EPS: f32 = 1e-5;
/// Initial `log_std` of the manager's Gaussian (the reference's `zeros(1, G) − 0.5`).
pub const LOG_STD_INIT: f32 = -0.5;
/// The factor of the intrinsic reward.
pub const INTRINSIC_SCALE: f32 = 0.1;
/// Norms at or below this make a pair of the intrinsic reward count 0 (the reference's).
pub const COS_EPS: f32 = 1e-6;
/// The floor of the norm a slice is divided by (`torch.nn.functional.normalize`'s ε).
pub const NORMALIZE_EPS: f32 = 1e-12;
/// `ln √(2π)`, of the Gaussian's log-density and entropy.
pub const LN_SQRT_2PI: f32 = 0.918_938_5;

/// How the pooled goal averages its window (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum GoalMean {
    /// The mean of the slices held: `Σ ẑ / n`, `n ≤ horizon` (the default).
    Held,
    /// The reference implementation's zero-filled window: `Σ ẑ / horizon` always.
    Window,
}

/// Which slice of a call was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The parameters.
    Params,
    /// The observations.
    Obs,
    /// The outputs.
    Outputs,
    /// The forward workspace.
    Workspace,
    /// The gradients with respect to the outputs.
    DOutputs,
    /// The parameter gradients.
    Grads,
    /// The backward scratch.
    Scratch,
    /// A goal (`G` values).
    Goal,
    /// A goal slice (`G` values).
    Slice,
    /// A perception state `s` (`G` values).
    State,
    /// `log_std` (`G` values).
    LogStd,
    /// A row of worker outputs.
    Worker,
    /// Logits.
    Logits,
}

/// Why a shape or a call was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// A goal dimension of 0 or above [`MAX_GOAL`].
    Goal {
        /// The dimension asked for.
        goal: u16,
    },
    /// A horizon of 0 or above [`MAX_HORIZON`].
    Horizon {
        /// The horizon asked for.
        horizon: u16,
    },
    /// A sub-network's shape is invalid (no observations, a hidden width of 0 or above
    /// [`mlp::MAX_WIDTH`]).
    Net(mlp::Error),
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed (at least this many for the workspace and the scratch).
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// A parameter, an output or an observation is NaN or infinite.
    NonFinite,
    /// The worker's heads refused (non-finite logits).
    Dist(dist::Error),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Goal { goal } => {
                write!(
                    f,
                    "goal dimension {goal}; the feudal network takes 1..={MAX_GOAL}"
                )
            }
            Error::Horizon { horizon } => {
                write!(
                    f,
                    "goal horizon {horizon}; the feudal network takes 1..={MAX_HORIZON}"
                )
            }
            Error::Net(e) => write!(f, "feudal sub-network: {e}"),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::NonFinite => f.write_str("a feudal parameter, input or output is not finite"),
            Error::Dist(e) => write!(f, "worker heads: {e}"),
        }
    }
}

fn exact(buffer: Buffer, needed: usize, got: usize) -> Result<(), Error> {
    if needed == got {
        Ok(())
    } else {
        Err(Error::Length {
            buffer,
            needed: needed as u64,
            got: got as u64,
        })
    }
}

fn at_least(buffer: Buffer, needed: usize, got: usize) -> Result<(), Error> {
    if got >= needed {
        Ok(())
    } else {
        Err(Error::Length {
            buffer,
            needed: needed as u64,
            got: got as u64,
        })
    }
}

/// Where each part of the parameters starts (module docs, "Parameter layout").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The perception MLP.
    pub perception: usize,
    /// LayerNorm's gain (`G` values).
    pub ln_gain: usize,
    /// LayerNorm's bias (`G` values).
    pub ln_bias: usize,
    /// The manager MLP (outputs: `mu`, then the manager value).
    pub manager: usize,
    /// The manager's `log_std` (`G` values).
    pub log_std: usize,
    /// The worker MLP (outputs: `U`, the biases, the worker value).
    pub worker: usize,
    /// The total ([`Shape::param_count`]).
    pub len: usize,
}

/// The sizes of a feudal network and its goal window.
///
/// ```
/// use soccerlab_core::policy::feudal::Shape;
/// let s = Shape::PEN;
/// assert_eq!((s.obs, s.goal, s.hidden, s.horizon), (12, 16, 128, 10));
/// assert_eq!(s.param_count(), 39_608);
/// assert_eq!(s.worker().outputs, 3 * 2 * 16 + 6 + 1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Shape {
    /// Observation width `O`.
    pub obs: u16,
    /// Goal dimension `G` (1..=[`MAX_GOAL`]).
    pub goal: u16,
    /// Hidden width `H` of every sub-network (1..=[`mlp::MAX_WIDTH`]).
    pub hidden: u16,
    /// Goal window (1..=[`MAX_HORIZON`]).
    pub horizon: u16,
    /// How the window is averaged.
    pub average: GoalMean,
}

impl Shape {
    /// Pen Football's `FeudalMarkovPolicy()`: 12 observations, goals of 16, 128 hidden
    /// units, a window of 10, the mean of the slices held.
    pub const PEN: Shape = Shape {
        obs: 12,
        goal: 16,
        hidden: 128,
        horizon: 10,
        average: GoalMean::Held,
    };

    /// A validated shape ([`GoalMean::Held`]).
    pub fn new(obs: u16, goal: u16, hidden: u16, horizon: u16) -> Result<Shape, Error> {
        let s = Shape {
            obs,
            goal,
            hidden,
            horizon,
            average: GoalMean::Held,
        };
        s.validate()?;
        Ok(s)
    }

    /// Checks every size.
    pub fn validate(&self) -> Result<(), Error> {
        if self.goal == 0 || self.goal as usize > MAX_GOAL {
            return Err(Error::Goal { goal: self.goal });
        }
        if self.horizon == 0 || self.horizon as usize > MAX_HORIZON {
            return Err(Error::Horizon {
                horizon: self.horizon,
            });
        }
        self.perception().validate().map_err(Error::Net)?;
        self.manager().validate().map_err(Error::Net)?;
        self.worker().validate().map_err(Error::Net)
    }

    fn g(&self) -> usize {
        self.goal as usize
    }

    /// The perception MLP `O → H → G` (before LayerNorm).
    pub fn perception(&self) -> mlp::Shape {
        mlp::Shape {
            inputs: self.obs,
            hidden: [self.hidden, 0, 0, 0],
            depth: 1,
            outputs: self.goal,
        }
    }

    /// The manager MLP `G → H → G + 1` (`mu`, then the value).
    pub fn manager(&self) -> mlp::Shape {
        mlp::Shape {
            inputs: self.goal,
            hidden: [self.hidden, 0, 0, 0],
            depth: 1,
            outputs: self.goal.saturating_add(1),
        }
    }

    /// The worker MLP `O → H → H → 6G + 7` (`U`, the biases, the value).
    pub fn worker(&self) -> mlp::Shape {
        mlp::Shape {
            inputs: self.obs,
            hidden: [self.hidden, self.hidden, 0, 0],
            depth: 2,
            outputs: self.worker_outputs().min(u16::MAX as usize) as u16,
        }
    }

    /// Outputs of the worker MLP: `6G + 7`.
    pub fn worker_outputs(&self) -> usize {
        2 * HEADS * self.g() + LOGITS + 1
    }

    /// Where each part of the parameters starts.
    pub fn layout(&self) -> Layout {
        let g = self.g();
        let perception = 0;
        let ln_gain = perception + self.perception().param_count();
        let ln_bias = ln_gain + g;
        let manager = ln_bias + g;
        let log_std = manager + self.manager().param_count();
        let worker = log_std + g;
        let len = worker + self.worker().param_count();
        Layout {
            perception,
            ln_gain,
            ln_bias,
            manager,
            log_std,
            worker,
            len,
        }
    }

    /// Total number of parameters.
    pub fn param_count(&self) -> usize {
        self.layout().len
    }

    /// Multiply-adds per row of [`forward`] and the logits (LayerNorm and tanh not counted).
    pub fn macs(&self) -> u64 {
        self.perception().macs()
            + self.manager().macs()
            + self.worker().macs()
            + (LOGITS * self.g()) as u64
    }

    /// Values of a batch's outputs: per row `G + (G + 1) + (6G + 7)`, stored block by
    /// block ([`Outputs`]).
    pub fn outputs_len(&self, batch: usize) -> usize {
        batch.saturating_mul(self.g() + self.g() + 1 + self.worker_outputs())
    }

    /// Values of [`forward`]'s workspace, kept for [`backward`]: the perception's hidden
    /// layer (`batch × H`), its output before LayerNorm, the normalised `x̂` (`batch × G`
    /// each), the reciprocal standard deviations (`batch`), the manager's hidden layer
    /// (`batch × H`) and the worker's two (`batch × 2H`), in that order.
    pub fn workspace_len(&self, batch: usize) -> usize {
        let h = self.hidden as usize;
        batch.saturating_mul(4 * h + 2 * self.g() + 1)
    }

    /// Values of [`backward`]'s scratch: the largest sub-network scratch and two `batch × G`
    /// gradients (of `s` and of the LayerNorm input).
    pub fn scratch_len(&self, batch: usize) -> usize {
        let nets = self
            .perception()
            .scratch_len(batch)
            .max(self.manager().scratch_len(batch))
            .max(self.worker().scratch_len(batch));
        nets.saturating_add(batch.saturating_mul(2 * self.g()))
    }
}

/// Fills `params` (of [`Shape::param_count`] values): PyTorch's default `nn.Linear`
/// initialisation of every layer through [`mlp::init`], drawn from `rng` in layout order —
/// the perception MLP, then the manager MLP, then the worker MLP — with LayerNorm's gain 1
/// and bias 0 and `log_std` [`LOG_STD_INIT`] (no draws). Merging `manager_mu` and
/// `manager_value_head` into one output layer keeps PyTorch's bound (both have fan-in `H`).
///
/// ```
/// use soccerlab_core::{policy::feudal::{self, Shape}, rng::{Purpose, Rng}};
/// let s = Shape::PEN;
/// let mut p = vec![0.0f32; s.param_count()];
/// feudal::init(&s, &mut p, &mut Rng::stream(1, 0, Purpose::INIT)).unwrap();
/// let l = s.layout();
/// assert!(p[l.ln_gain..l.ln_bias].iter().all(|&v| v == 1.0));
/// assert!(p[l.log_std..l.worker].iter().all(|&v| v == -0.5));
/// ```
pub fn init(shape: &Shape, params: &mut [f32], rng: &mut Rng) -> Result<(), Error> {
    shape.validate()?;
    let l = shape.layout();
    exact(Buffer::Params, l.len, params.len())?;
    mlp::init(
        &shape.perception(),
        &mut params[l.perception..l.ln_gain],
        rng,
    )
    .map_err(Error::Net)?;
    params[l.ln_gain..l.ln_bias].fill(1.0);
    params[l.ln_bias..l.manager].fill(0.0);
    mlp::init(&shape.manager(), &mut params[l.manager..l.log_std], rng).map_err(Error::Net)?;
    params[l.log_std..l.worker].fill(LOG_STD_INIT);
    mlp::init(&shape.worker(), &mut params[l.worker..l.len], rng).map_err(Error::Net)
}

/// The parameters cut into their parts.
struct Parts<'p> {
    perception: &'p [f32],
    gain: &'p [f32],
    bias: &'p [f32],
    manager: &'p [f32],
    log_std: &'p [f32],
    worker: &'p [f32],
}

fn parts<'p>(shape: &Shape, params: &'p [f32]) -> Result<Parts<'p>, Error> {
    let l = shape.layout();
    exact(Buffer::Params, l.len, params.len())?;
    Ok(Parts {
        perception: &params[l.perception..l.ln_gain],
        gain: &params[l.ln_gain..l.ln_bias],
        bias: &params[l.ln_bias..l.manager],
        manager: &params[l.manager..l.log_std],
        log_std: &params[l.log_std..l.worker],
        worker: &params[l.worker..l.len],
    })
}

/// The manager's `log_std` (`G` values) in `params`.
pub fn log_std<'p>(shape: &Shape, params: &'p [f32]) -> Result<&'p [f32], Error> {
    shape.validate()?;
    Ok(parts(shape, params)?.log_std)
}

/// LayerNorm and tanh of one row (module docs, "Arithmetic"): writes `x̂` and `s`, returns
/// `1 / √(var + ε)`.
fn layer_norm_tanh(y: &[f32], gain: &[f32], bias: &[f32], xhat: &mut [f32], s: &mut [f32]) -> f32 {
    let n = y.len() as f32;
    let mut sum = 0.0f32;
    for &v in y {
        sum += v;
    }
    let mean = sum / n;
    let mut sq = 0.0f32;
    for &v in y {
        let d = v - mean;
        sq += d * d;
    }
    let rstd = 1.0 / math::sqrt(sq / n + LN_EPS);
    for ((((xh, s), &v), &a), &b) in xhat.iter_mut().zip(s.iter_mut()).zip(y).zip(gain).zip(bias) {
        *xh = (v - mean) * rstd;
        *s = math::tanh(*xh * a + b);
    }
    rstd
}

/// The backward pass of [`layer_norm_tanh`] for one row: `d_y` from `d_s`; adds to the
/// gain's and the bias's gradients.
///
/// With `d_ln = d_s (1 − s²)` and `d_x̂ = d_ln · gain`: `∂gain += d_ln · x̂`, `∂bias +=
/// d_ln`, `d_y = rstd · ((d_x̂ − mean(d_x̂)) − x̂ · mean(d_x̂ · x̂))` (means over the row, sums
/// in index order).
#[allow(clippy::too_many_arguments)]
fn layer_norm_tanh_backward(
    d_s: &[f32],
    s: &[f32],
    xhat: &[f32],
    rstd: f32,
    gain: &[f32],
    d_gain: &mut [f32],
    d_bias: &mut [f32],
    d_y: &mut [f32],
) {
    let n = d_s.len() as f32;
    let mut m1 = 0.0f32;
    let mut m2 = 0.0f32;
    for j in 0..d_s.len() {
        let d_ln = d_s[j] * (1.0 - s[j] * s[j]);
        d_gain[j] += d_ln * xhat[j];
        d_bias[j] += d_ln;
        let dx = d_ln * gain[j];
        d_y[j] = dx;
        m1 += dx;
        m2 += dx * xhat[j];
    }
    let m1 = m1 / n;
    let m2 = m2 / n;
    for (d, &xh) in d_y.iter_mut().zip(xhat) {
        *d = rstd * ((*d - m1) - xh * m2);
    }
}

/// The workspace cut into its parts.
struct Work<'w> {
    perception: &'w mut [f32],
    y: &'w mut [f32],
    xhat: &'w mut [f32],
    rstd: &'w mut [f32],
    manager: &'w mut [f32],
    worker: &'w mut [f32],
}

fn work<'w>(shape: &Shape, batch: usize, ws: &'w mut [f32]) -> Work<'w> {
    let (h, g) = (shape.hidden as usize, shape.g());
    let (perception, rest) = ws.split_at_mut(batch * h);
    let (y, rest) = rest.split_at_mut(batch * g);
    let (xhat, rest) = rest.split_at_mut(batch * g);
    let (rstd, rest) = rest.split_at_mut(batch);
    let (manager, rest) = rest.split_at_mut(batch * h);
    let worker = &mut rest[..batch * 2 * h];
    Work {
        perception,
        y,
        xhat,
        rstd,
        manager,
        worker,
    }
}

/// Splits a batch's outputs (or their gradients) into the `s`, manager and worker blocks.
fn blocks_mut<'o>(
    shape: &Shape,
    batch: usize,
    out: &'o mut [f32],
) -> (&'o mut [f32], &'o mut [f32], &'o mut [f32]) {
    let g = shape.g();
    let (s, rest) = out.split_at_mut(batch * g);
    let (m, rest) = rest.split_at_mut(batch * (g + 1));
    (s, m, &mut rest[..batch * shape.worker_outputs()])
}

fn blocks<'o>(shape: &Shape, batch: usize, out: &'o [f32]) -> (&'o [f32], &'o [f32], &'o [f32]) {
    let g = shape.g();
    let (s, rest) = out.split_at(batch * g);
    let (m, rest) = rest.split_at(batch * (g + 1));
    (s, m, &rest[..batch * shape.worker_outputs()])
}

/// Runs `batch` observations (`batch × O`, row-major) through the perception, the manager
/// and the worker's MLP. `outputs` ([`Shape::outputs_len`] values) gets three blocks, read
/// through [`Outputs`]: `s` (`batch × G`), the manager's `[mu | V_M]` (`batch × (G + 1)`)
/// and the worker's `[U | b | V_W]` (`batch × (6G + 7)`); the worker's logits need each
/// row's goal ([`Row::logits`]). `workspace` (at least [`Shape::workspace_len`]) keeps what
/// [`backward`] reads.
///
/// ```
/// use soccerlab_core::{policy::feudal::{self, Outputs, Shape}, rng::Rng};
/// let s = Shape::new(12, 16, 32, 10).unwrap();
/// let mut p = vec![0.0; s.param_count()];
/// feudal::init(&s, &mut p, &mut Rng::from_seed(1)).unwrap();
/// let batch = 4;
/// let obs = vec![0.25f32; batch * 12];
/// let mut ws = vec![0.0; s.workspace_len(batch)];
/// let mut out = vec![0.0; s.outputs_len(batch)];
/// feudal::forward(&s, &p, &obs, batch, &mut ws, &mut out).unwrap();
/// let view = Outputs::new(&s, batch, &out).unwrap();
/// assert!(view.row(3).s().iter().all(|v| v.abs() < 1.0)); // tanh
/// let mut logits = [0.0; 6];
/// view.row(3).logits(&[0.25; 16], &mut logits).unwrap();
/// ```
pub fn forward(
    shape: &Shape,
    params: &[f32],
    obs: &[f32],
    batch: usize,
    workspace: &mut [f32],
    outputs: &mut [f32],
) -> Result<(), Error> {
    shape.validate()?;
    let p = parts(shape, params)?;
    exact(
        Buffer::Obs,
        batch.saturating_mul(shape.obs as usize),
        obs.len(),
    )?;
    exact(Buffer::Outputs, shape.outputs_len(batch), outputs.len())?;
    at_least(
        Buffer::Workspace,
        shape.workspace_len(batch),
        workspace.len(),
    )?;
    let g = shape.g();
    let w = work(shape, batch, workspace);
    let (s, m, wo) = blocks_mut(shape, batch, outputs);
    mlp::forward(
        &shape.perception(),
        p.perception,
        obs,
        batch,
        w.perception,
        w.y,
    )
    .map_err(Error::Net)?;
    for (r, rstd) in w.rstd.iter_mut().enumerate() {
        let at = r * g..(r + 1) * g;
        *rstd = layer_norm_tanh(
            &w.y[at.clone()],
            p.gain,
            p.bias,
            &mut w.xhat[at.clone()],
            &mut s[at],
        );
    }
    mlp::forward(&shape.manager(), p.manager, s, batch, w.manager, m).map_err(Error::Net)?;
    mlp::forward(&shape.worker(), p.worker, obs, batch, w.worker, wo).map_err(Error::Net)
}

/// One row of outputs, owned (for [`forward_one`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct One {
    goal: u8,
    worker_len: u8,
    s: [f32; MAX_GOAL],
    manager: [f32; MAX_GOAL + 1],
    worker: [f32; MAX_WORKER_OUTPUTS],
}

impl One {
    /// Zeroed outputs for `shape` (valid: its goal dimension at most [`MAX_GOAL`]).
    pub fn new(shape: &Shape) -> One {
        let g = shape.g().min(MAX_GOAL);
        One {
            goal: g as u8,
            worker_len: (2 * HEADS * g + LOGITS + 1) as u8,
            s: [0.0; MAX_GOAL],
            manager: [0.0; MAX_GOAL + 1],
            worker: [0.0; MAX_WORKER_OUTPUTS],
        }
    }

    /// The row.
    pub fn row(&self) -> Row<'_> {
        let g = self.goal as usize;
        Row {
            s: &self.s[..g],
            manager: &self.manager[..g + 1],
            worker: &self.worker[..self.worker_len as usize],
        }
    }
}

/// [`forward`] of one observation with the activations on the stack (acting one
/// observation at a time): the same bits as a row of the batched [`forward`].
pub fn forward_one(shape: &Shape, params: &[f32], obs: &[f32], out: &mut One) -> Result<(), Error> {
    shape.validate()?;
    let p = parts(shape, params)?;
    exact(Buffer::Obs, shape.obs as usize, obs.len())?;
    let g = shape.g();
    if out.goal as usize != g {
        *out = One::new(shape);
    }
    let mut y = [0.0f32; MAX_GOAL];
    let mut xhat = [0.0f32; MAX_GOAL];
    mlp::forward_one(&shape.perception(), p.perception, obs, &mut y[..g]).map_err(Error::Net)?;
    layer_norm_tanh(&y[..g], p.gain, p.bias, &mut xhat[..g], &mut out.s[..g]);
    mlp::forward_one(
        &shape.manager(),
        p.manager,
        &out.s[..g],
        &mut out.manager[..g + 1],
    )
    .map_err(Error::Net)?;
    let n = shape.worker_outputs();
    mlp::forward_one(&shape.worker(), p.worker, obs, &mut out.worker[..n]).map_err(Error::Net)
}

/// A batch's outputs, read row by row.
#[derive(Clone, Copy, Debug)]
pub struct Outputs<'a> {
    goal: usize,
    worker_len: usize,
    s: &'a [f32],
    manager: &'a [f32],
    worker: &'a [f32],
    batch: usize,
}

impl<'a> Outputs<'a> {
    /// A view of the outputs [`forward`] wrote for `batch` rows.
    pub fn new(shape: &Shape, batch: usize, outputs: &'a [f32]) -> Result<Outputs<'a>, Error> {
        shape.validate()?;
        exact(Buffer::Outputs, shape.outputs_len(batch), outputs.len())?;
        let (s, manager, worker) = blocks(shape, batch, outputs);
        Ok(Outputs {
            goal: shape.g(),
            worker_len: shape.worker_outputs(),
            s,
            manager,
            worker,
            batch,
        })
    }

    /// Rows.
    pub fn batch(&self) -> usize {
        self.batch
    }

    /// Row `r` (`r < batch`; panics past the end, like slice indexing).
    pub fn row(&self, r: usize) -> Row<'a> {
        let (g, w) = (self.goal, self.worker_len);
        Row {
            s: &self.s[r * g..(r + 1) * g],
            manager: &self.manager[r * (g + 1)..(r + 1) * (g + 1)],
            worker: &self.worker[r * w..(r + 1) * w],
        }
    }
}

/// One row's outputs.
#[derive(Clone, Copy, Debug)]
pub struct Row<'a> {
    s: &'a [f32],
    manager: &'a [f32],
    worker: &'a [f32],
}

impl<'a> Row<'a> {
    /// The perception state `s` (`G` values).
    pub fn s(&self) -> &'a [f32] {
        self.s
    }

    /// The manager's mean `mu` (`G` values).
    pub fn mu(&self) -> &'a [f32] {
        &self.manager[..self.s.len()]
    }

    /// The manager's value `V_M`.
    pub fn manager_value(&self) -> f32 {
        self.manager[self.s.len()]
    }

    /// The worker's raw outputs `[U | b | V_W]` (`6G + 7` values).
    pub fn worker(&self) -> &'a [f32] {
        self.worker
    }

    /// The worker's value `V_W` (it does not depend on the goal).
    pub fn worker_value(&self) -> f32 {
        self.worker[self.worker.len() - 1]
    }

    /// The worker's 6 logits for goal `g` (module docs): `logits_k[a] = (Σ_j U_k[a][j] ·
    /// g[j]) + b_k[a]`.
    pub fn logits(&self, g: &[f32], logits: &mut [f32; LOGITS]) -> Result<(), Error> {
        worker_logits(self.worker, g, logits)
    }
}

/// The worker's logits from its raw outputs `worker` (`6G + 7` values, [`Row::worker`])
/// and a goal `g` (`G` values).
pub fn worker_logits(worker: &[f32], g: &[f32], logits: &mut [f32; LOGITS]) -> Result<(), Error> {
    let n = g.len();
    exact(Buffer::Worker, 2 * HEADS * n + LOGITS + 1, worker.len())?;
    let (u, rest) = worker.split_at(2 * HEADS * n);
    for (k, (out, &b)) in logits.iter_mut().zip(rest).enumerate() {
        let row = &u[k * n..(k + 1) * n];
        let mut acc = 0.0f32;
        for (&w, &x) in row.iter().zip(g) {
            acc += w * x;
        }
        *out = acc + b;
    }
    Ok(())
}

/// Back-propagates `d_outputs` (∂loss/∂outputs, laid out as [`forward`]'s outputs) through
/// the network of the last [`forward`] of `obs`, and **adds** ∂loss/∂params to `grads` (the
/// parameter layout; zero it first for a fresh gradient). `workspace` and `outputs` are
/// the ones [`forward`] filled; `scratch` holds at least [`Shape::scratch_len`] values.
///
/// The `s` block of `d_outputs` is a gradient reaching `s` from outside (usually 0), added
/// to the one from the manager; the gradient then goes through tanh and LayerNorm into the
/// perception MLP. The worker's block holds the gradient of `U`, `b` and `V_W` (the goal is
/// an input, so nothing reaches the manager from it). `log_std` is not an output: its
/// gradient is the caller's to add at [`Layout::log_std`].
#[allow(clippy::too_many_arguments)]
pub fn backward(
    shape: &Shape,
    params: &[f32],
    obs: &[f32],
    batch: usize,
    workspace: &[f32],
    outputs: &[f32],
    d_outputs: &[f32],
    grads: &mut [f32],
    scratch: &mut [f32],
) -> Result<(), Error> {
    shape.validate()?;
    let p = parts(shape, params)?;
    let l = shape.layout();
    exact(Buffer::Grads, l.len, grads.len())?;
    exact(
        Buffer::Obs,
        batch.saturating_mul(shape.obs as usize),
        obs.len(),
    )?;
    exact(Buffer::Outputs, shape.outputs_len(batch), outputs.len())?;
    exact(Buffer::DOutputs, shape.outputs_len(batch), d_outputs.len())?;
    at_least(
        Buffer::Workspace,
        shape.workspace_len(batch),
        workspace.len(),
    )?;
    at_least(Buffer::Scratch, shape.scratch_len(batch), scratch.len())?;
    let (g, h) = (shape.g(), shape.hidden as usize);
    // The workspace, read only (the same cuts as `work`).
    let (w_perception, rest) = workspace.split_at(batch * h);
    let (_y, rest) = rest.split_at(batch * g);
    let (xhat, rest) = rest.split_at(batch * g);
    let (rstd, rest) = rest.split_at(batch);
    let (w_manager, rest) = rest.split_at(batch * h);
    let w_worker = &rest[..batch * 2 * h];
    let (s, _, _) = blocks(shape, batch, outputs);
    let (d_s_out, d_m, d_w) = blocks(shape, batch, d_outputs);
    let (d_s, rest) = scratch.split_at_mut(batch * g);
    let (d_y, net_scratch) = rest.split_at_mut(batch * g);

    let (g_perception, rest) = grads.split_at_mut(l.ln_gain);
    let (g_gain, rest) = rest.split_at_mut(g);
    let (g_bias, rest) = rest.split_at_mut(g);
    let (g_manager, rest) = rest.split_at_mut(l.log_std - l.manager);
    let g_worker = &mut rest[g..];

    mlp::backward(
        &shape.worker(),
        p.worker,
        obs,
        batch,
        w_worker,
        d_w,
        g_worker,
        net_scratch,
    )
    .map_err(Error::Net)?;
    mlp::backward_with_inputs(
        &shape.manager(),
        p.manager,
        s,
        batch,
        w_manager,
        d_m,
        g_manager,
        net_scratch,
        d_s,
    )
    .map_err(Error::Net)?;
    for (d, &e) in d_s.iter_mut().zip(d_s_out) {
        *d += e;
    }
    for (r, &rs) in rstd.iter().enumerate() {
        let at = r * g..(r + 1) * g;
        layer_norm_tanh_backward(
            &d_s[at.clone()],
            &s[at.clone()],
            &xhat[at.clone()],
            rs,
            p.gain,
            g_gain,
            g_bias,
            &mut d_y[at],
        );
    }
    mlp::backward(
        &shape.perception(),
        p.perception,
        obs,
        batch,
        w_perception,
        d_y,
        g_perception,
        net_scratch,
    )
    .map_err(Error::Net)
}

/// Fills `out` with standard normal draws: Box–Muller pairs (module docs), two
/// [`Rng::unit_f32`] per pair of values (`2 ⌈n / 2⌉` draws for `n` values).
///
/// ```
/// use soccerlab_core::{policy::feudal::standard_normals, rng::Rng};
/// let mut e = [0.0f32; 3];
/// standard_normals(&mut Rng::from_seed(3), &mut e);
/// assert!(e.iter().all(|v| v.abs() < 6.0)); // √(−2 ln 2⁻²⁴) < 5.8
/// ```
pub fn standard_normals(rng: &mut Rng, out: &mut [f32]) {
    for pair in out.chunks_mut(2) {
        let u1 = 1.0 - rng.unit_f32();
        let u2 = rng.unit_f32();
        let r = math::sqrt(-2.0 * math::ln(u1));
        let theta = core::f32::consts::TAU * u2;
        pair[0] = r * math::cos(theta);
        if let Some(second) = pair.get_mut(1) {
            *second = r * libm::sinf(theta);
        }
    }
}

/// `log N(z; mu, exp(log_std))` summed over the dimensions (index order): per dimension
/// `−(z − mu)² / (2σ²) − log_std − ln √(2π)` with `σ = exp(log_std)`, `σ² = σ · σ`
/// (`torch.distributions.Normal.log_prob`, with `log σ` taken as `log_std` itself).
pub fn slice_log_prob(mu: &[f32], log_std: &[f32], z: &[f32]) -> f32 {
    let mut sigma = [0.0f32; MAX_GOAL];
    let n = log_std.len().min(MAX_GOAL);
    sigmas(&log_std[..n], &mut sigma[..n]);
    log_prob_with(mu, &log_std[..n], &sigma[..n], z)
}

/// `σ_d = exp(log_std_d)` into `out`.
pub(crate) fn sigmas(log_std: &[f32], out: &mut [f32]) {
    for (s, &ls) in out.iter_mut().zip(log_std) {
        *s = math::exp(ls);
    }
}

/// [`slice_log_prob`] with the `σ_d` already computed (by [`sigmas`]: the same bits).
pub(crate) fn log_prob_with(mu: &[f32], log_std: &[f32], sigma: &[f32], z: &[f32]) -> f32 {
    let mut total = 0.0f32;
    for (((&m, &ls), &s), &x) in mu.iter().zip(log_std).zip(sigma).zip(z) {
        let var = s * s;
        let d = x - m;
        total += (-(d * d) / (2.0 * var) - ls) - LN_SQRT_2PI;
    }
    total
}

/// The Gaussian's entropy summed over the dimensions: `Σ (0.5 + ln √(2π) + log_std)`.
pub fn slice_entropy(log_std: &[f32]) -> f32 {
    let mut total = 0.0f32;
    for &ls in log_std {
        total += (0.5 + LN_SQRT_2PI) + ls;
    }
    total
}

/// `z / max(‖z‖, 1e-12)` into `out` (`torch.nn.functional.normalize`; the squares summed in
/// index order).
pub fn normalize(z: &[f32], out: &mut [f32]) {
    let mut sq = 0.0f32;
    for &v in z {
        sq += v * v;
    }
    let norm = math::sqrt(sq);
    let denom = if norm > NORMALIZE_EPS {
        norm
    } else {
        NORMALIZE_EPS
    };
    for (o, &v) in out.iter_mut().zip(z) {
        *o = v / denom;
    }
}

fn norm(v: &[f32]) -> f32 {
    let mut sq = 0.0f32;
    for &x in v {
        sq += x * x;
    }
    math::sqrt(sq)
}

/// The goal state of one copy of the policy: the last ≤ `horizon` normalised slices, and
/// the `(s, g)` pairs of the same steps for the intrinsic reward (module docs). Fixed
/// arrays, so a checkpoint can store it ([`Goals::is_valid`] checks a loaded one).
///
/// At each step: [`Goals::intrinsic`] of the new `s` gives the previous step's intrinsic
/// reward (before the push), then [`Goals::push`] of the step's slice and `s` makes the
/// step's goal [`Goals::goal`]; [`Goals::reset`] at every episode start.
///
/// ```
/// use soccerlab_core::policy::feudal::{Goals, Shape};
/// let shape = Shape::new(12, 2, 8, 3).unwrap();
/// let mut goals = Goals::new(&shape);
/// goals.push(&[1.0, 0.0], &[0.0, 0.0]).unwrap();
/// goals.push(&[0.0, 1.0], &[0.0, 0.0]).unwrap();
/// assert_eq!(goals.goal(), &[0.5, 0.5]);
/// // s moved along (1, 1): cos 1 with the second goal, 1/√2 with the first.
/// let r = goals.intrinsic(&[1.0, 1.0]).unwrap();
/// assert!((r - 0.1 * (0.5 + 0.5 * core::f32::consts::FRAC_1_SQRT_2)).abs() < 1e-6);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Goals {
    goal: u8,
    horizon: u8,
    average: GoalMean,
    len: u8,
    next: u8,
    slices: [[f32; MAX_GOAL]; MAX_HORIZON],
    states: [[f32; MAX_GOAL]; MAX_HORIZON],
    goals: [[f32; MAX_GOAL]; MAX_HORIZON],
    current: [f32; MAX_GOAL],
}

impl Goals {
    /// An empty goal state for `shape` (its sizes clamped to [`MAX_GOAL`] and
    /// [`MAX_HORIZON`]; a validated shape is within them).
    pub fn new(shape: &Shape) -> Goals {
        Goals {
            goal: shape.goal.clamp(1, MAX_GOAL as u16) as u8,
            horizon: shape.horizon.clamp(1, MAX_HORIZON as u16) as u8,
            average: shape.average,
            len: 0,
            next: 0,
            slices: [[0.0; MAX_GOAL]; MAX_HORIZON],
            states: [[0.0; MAX_GOAL]; MAX_HORIZON],
            goals: [[0.0; MAX_GOAL]; MAX_HORIZON],
            current: [0.0; MAX_GOAL],
        }
    }

    /// Forgets the episode: no slices, no pairs, goal 0 (every value zeroed, so equal
    /// states compare and serialise equal).
    pub fn reset(&mut self) {
        self.len = 0;
        self.next = 0;
        self.slices = [[0.0; MAX_GOAL]; MAX_HORIZON];
        self.states = [[0.0; MAX_GOAL]; MAX_HORIZON];
        self.goals = [[0.0; MAX_GOAL]; MAX_HORIZON];
        self.current = [0.0; MAX_GOAL];
    }

    /// Whether a loaded state is consistent (sizes in range, counters within the window,
    /// every value finite).
    pub fn is_valid(&self) -> bool {
        let (g, h) = (self.goal as usize, self.horizon as usize);
        (1..=MAX_GOAL).contains(&g)
            && (1..=MAX_HORIZON).contains(&h)
            && self.len as usize <= h
            && (self.next as usize) < h
            && self
                .slices
                .iter()
                .chain(&self.states)
                .chain(&self.goals)
                .chain(core::iter::once(&self.current))
                .all(|row| row.iter().all(|v| v.is_finite()))
    }

    /// Goal dimension.
    pub fn dim(&self) -> usize {
        // Clamped (and the window below) so that a malformed loaded state cannot index
        // out of bounds; a valid one ([`Goals::is_valid`]) is within the bounds anyway.
        (self.goal as usize).clamp(1, MAX_GOAL)
    }

    /// The window length.
    pub fn horizon(&self) -> usize {
        (self.horizon as usize).clamp(1, MAX_HORIZON)
    }

    /// Steps held (at most the horizon).
    pub fn len(&self) -> usize {
        (self.len as usize).min(self.horizon())
    }

    /// Nothing held (an episode start).
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The current goal `g` (`G` values; 0 before the first push).
    pub fn goal(&self) -> &[f32] {
        &self.current[..self.dim()]
    }

    /// Ring index of the `k`-th held step, oldest first.
    fn at(&self, k: usize) -> usize {
        let h = self.horizon();
        (self.next as usize % h + h - self.len() + k) % h
    }

    /// The `k`-th held step, oldest first: `(ẑ, s, g)`.
    pub fn step(&self, k: usize) -> Option<(&[f32], &[f32], &[f32])> {
        if k >= self.len() {
            return None;
        }
        let (i, g) = (self.at(k), self.dim());
        Some((
            &self.slices[i][..g],
            &self.states[i][..g],
            &self.goals[i][..g],
        ))
    }

    /// Adds a step: its normalised slice `ẑ` and its perception state `s` (`G` values
    /// each), dropping the oldest past the horizon. The new goal is the mean of the slices
    /// held ([`GoalMean`]): per dimension, the slices summed oldest first, divided by their
    /// count (or by the horizon). The pair `(s, g)` joins the intrinsic reward's history.
    pub fn push(&mut self, slice: &[f32], s: &[f32]) -> Result<(), Error> {
        let g = self.dim();
        exact(Buffer::Slice, g, slice.len())?;
        exact(Buffer::State, g, s.len())?;
        let h = self.horizon();
        let i = self.next as usize % h;
        self.slices[i][..g].copy_from_slice(slice);
        self.states[i][..g].copy_from_slice(s);
        self.next = ((i + 1) % h) as u8;
        self.len = (self.len() + 1).min(h) as u8;
        let mut sum = [0.0f32; MAX_GOAL];
        for k in 0..self.len() {
            let row = &self.slices[self.at(k)];
            for (acc, &v) in sum[..g].iter_mut().zip(row) {
                *acc += v;
            }
        }
        let n = match self.average {
            GoalMean::Held => self.len() as f32,
            GoalMean::Window => h as f32,
        };
        for (c, &v) in self.current[..g].iter_mut().zip(&sum) {
            *c = v / n;
        }
        self.goals[i] = self.current;
        Ok(())
    }

    /// The intrinsic reward of reaching `s_next` (`G` values) after the steps held:
    /// `0.1 · (Σ_i c_i) / n` over the `n` held pairs `(s_i, g_i)`, oldest first, with
    /// `c_i = (d · g_i) / (‖d‖ ‖g_i‖)` for `d = s_next − s_i`, or 0 when `‖d‖` or `‖g_i‖` is
    /// ≤ 1e-6; 0 with nothing held.
    pub fn intrinsic(&self, s_next: &[f32]) -> Result<f32, Error> {
        let g = self.dim();
        exact(Buffer::State, g, s_next.len())?;
        if self.is_empty() {
            return Ok(0.0);
        }
        let mut total = 0.0f32;
        for k in 0..self.len() {
            let i = self.at(k);
            let (s, goal) = (&self.states[i][..g], &self.goals[i][..g]);
            let mut d = [0.0f32; MAX_GOAL];
            for ((d, &a), &b) in d.iter_mut().zip(s_next).zip(s) {
                *d = a - b;
            }
            let d = &d[..g];
            let (nd, ng) = (norm(d), norm(goal));
            if nd > COS_EPS && ng > COS_EPS {
                let mut dot = 0.0f32;
                for (&a, &b) in d.iter().zip(goal) {
                    dot += a * b;
                }
                total += dot / (nd * ng);
            }
        }
        Ok(total / self.len() as f32 * INTRINSIC_SCALE)
    }
}

/// What [`act`] chose for one row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Choice {
    goal_dim: u8,
    slice: [f32; MAX_GOAL],
    goal: [f32; MAX_GOAL],
    /// The manager's log-probability of the slice (`Σ` over dimensions).
    pub slice_logp: f32,
    /// One action per worker head (left, right, jump; 1 = pressed).
    pub actions: [u32; HEADS],
    /// The worker's log-probability of the actions (summed over heads).
    pub logp: f32,
}

impl Choice {
    /// The manager's raw slice `z` (`G` values; before normalisation): the manager's
    /// "action" for the learner.
    pub fn slice(&self) -> &[f32] {
        &self.slice[..self.goal_dim as usize]
    }

    /// The goal `g` the worker acted on (`G` values; the learner's detached input).
    pub fn goal(&self) -> &[f32] {
        &self.goal[..self.goal_dim as usize]
    }

    /// Pen Football's joint action `left | right << 1 | jump << 2`.
    pub fn action(&self) -> u32 {
        self.actions[0] | self.actions[1] << 1 | self.actions[2] << 2
    }
}

/// One step of the policy on a row of outputs: the manager's slice, the goal, the worker's
/// actions. With [`Mode::Sample`], `z = mu + exp(log_std) · ε` with `ε` from
/// [`standard_normals`] (`2 ⌈G / 2⌉` draws from `rng`), then one draw per worker head
/// ([`Heads::sample`]); with [`Mode::Greedy`], `z = mu` and the largest logit of every head
/// (nothing drawn). The slice is normalised and pushed with `s` into `goals`, whose new goal
/// the worker's logits read. `slice_logp` is [`slice_log_prob`] of `z`, `logp` the
/// worker's log-probability of its actions: what the learner's ratios start from (the same
/// bits as its own evaluation at unchanged parameters).
///
/// Non-finite outputs or `log_std` are refused before `goals` changes; logits that
/// overflow after the push (finite outputs, huge values) are refused after it.
pub fn act(
    log_std: &[f32],
    row: Row<'_>,
    goals: &mut Goals,
    mode: Mode,
    rng: &mut Rng,
) -> Result<Choice, Error> {
    let g = goals.dim();
    exact(Buffer::LogStd, g, log_std.len())?;
    exact(Buffer::State, g, row.s().len())?;
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    if !(finite(log_std) && finite(row.s) && finite(row.manager) && finite(row.worker)) {
        return Err(Error::NonFinite);
    }
    let mu = row.mu();
    let mut choice = Choice {
        goal_dim: g as u8,
        slice: [0.0; MAX_GOAL],
        goal: [0.0; MAX_GOAL],
        slice_logp: 0.0,
        actions: [0; HEADS],
        logp: 0.0,
    };
    let mut sigma = [0.0f32; MAX_GOAL];
    sigmas(log_std, &mut sigma[..g]);
    let z = &mut choice.slice[..g];
    match mode {
        Mode::Greedy => z.copy_from_slice(mu),
        Mode::Sample => {
            let mut eps = [0.0f32; MAX_GOAL];
            standard_normals(rng, &mut eps[..g]);
            for (((z, &m), &s), &e) in z.iter_mut().zip(mu).zip(&sigma).zip(&eps) {
                *z = m + s * e;
            }
        }
    }
    if !finite(z) {
        return Err(Error::NonFinite);
    }
    choice.slice_logp = log_prob_with(mu, log_std, &sigma[..g], z);
    let mut unit = [0.0f32; MAX_GOAL];
    normalize(z, &mut unit[..g]);
    goals.push(&unit[..g], row.s())?;
    choice.goal[..g].copy_from_slice(goals.goal());
    let mut logits = [0.0f32; LOGITS];
    row.logits(goals.goal(), &mut logits)?;
    let heads = Heads::PEN;
    let (actions, logp) = match mode {
        Mode::Greedy => {
            let a = heads.greedy(&logits).map_err(Error::Dist)?;
            let lp = heads.log_prob(&logits, &a[..HEADS]).map_err(Error::Dist)?;
            (a, lp)
        }
        Mode::Sample => heads.sample(&logits, rng).map_err(Error::Dist)?,
    };
    choice.actions.copy_from_slice(&actions[..HEADS]);
    choice.logp = logp;
    Ok(choice)
}

/// A feudal network playing a seat: a frozen checkpoint as an opponent like any bot
/// (it can sit in [`super::Versus`]), with its goal state reset at every episode
/// ([`Policy::reset`]). [`Mode::Sample`] draws the slice and the actions from the policy's
/// own stream; [`Mode::Greedy`] takes the manager's mean and the worker's most likely
/// actions.
#[derive(Clone, Debug)]
pub struct Feudal<P> {
    shape: Shape,
    params: P,
    mode: Mode,
    rng: Rng,
    goals: Goals,
}

impl<P: AsRef<[f32]>> Feudal<P> {
    /// A policy over `params` (checked against `shape`, every value finite).
    pub fn new(shape: Shape, params: P, mode: Mode) -> Result<Feudal<P>, Error> {
        shape.validate()?;
        let p = params.as_ref();
        exact(Buffer::Params, shape.param_count(), p.len())?;
        if p.iter().any(|v| !v.is_finite()) {
            return Err(Error::NonFinite);
        }
        Ok(Feudal {
            shape,
            params,
            mode,
            rng: Rng::from_seed(0),
            goals: Goals::new(&shape),
        })
    }

    /// The network's shape.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The parameters.
    pub fn params(&self) -> &[f32] {
        self.params.as_ref()
    }

    /// How it acts.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Acts greedily or by sampling from now on.
    pub fn set_mode(&mut self, mode: Mode) {
        self.mode = mode;
    }

    /// The goal state (what a checkpoint saves with [`Policy::rng`]).
    pub fn goals(&self) -> &Goals {
        &self.goals
    }

    /// Restores a saved goal state; refused (`false`, nothing changed) if it is not valid
    /// or not of this network's sizes.
    pub fn set_goals(&mut self, goals: Goals) -> bool {
        let fits = goals.is_valid()
            && goals.dim() == self.shape.goal as usize
            && goals.horizon() == self.shape.horizon as usize
            && goals.average == self.shape.average;
        if fits {
            self.goals = goals;
        }
        fits
    }

    /// The joint action (`left | right << 1 | jump << 2`) for one observation, one step of
    /// the goal state; `None` (nothing changed) if the observation does not fit the
    /// network or holds a NaN.
    pub fn act_on(&mut self, obs: &[f32]) -> Option<u32> {
        if obs.len() != self.shape.obs as usize || obs.iter().any(|v| !v.is_finite()) {
            return None;
        }
        let mut out = One::new(&self.shape);
        let params = self.params.as_ref();
        forward_one(&self.shape, params, obs, &mut out).ok()?;
        let ls = log_std(&self.shape, params).ok()?;
        let c = act(ls, out.row(), &mut self.goals, self.mode, &mut self.rng).ok()?;
        Some(c.action())
    }
}

impl<P: AsRef<[f32]>, E: Env + ?Sized> Policy<E> for Feudal<P> {
    /// The action on `agent`'s observation; action 0 (do nothing) if the environment's
    /// observation does not fit the network or is not finite.
    fn act(&mut self, env: &E, agent: usize) -> u32 {
        let mut buf = [0.0f32; MAX_OBSERVATION];
        let obs = observation(env, agent, &mut buf);
        self.act_on(obs).unwrap_or(0)
    }

    /// A new episode: the goal state empties and `rng` becomes the policy's stream.
    fn reset(&mut self, rng: Rng) {
        self.rng = rng;
        self.goals.reset();
    }

    fn rng(&self) -> Option<&Rng> {
        match self.mode {
            Mode::Sample => Some(&self.rng),
            Mode::Greedy => None,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    // The references here are f64 computed with std's methods: an independent check of the
    // f32 code within stated tolerances, never part of a result, so platform differences
    // in them do not matter (the determinism contract concerns the code under test).
    #![allow(clippy::disallowed_methods)]

    use super::*;
    use crate::policy::mlp::tests::forward_f64 as mlp_f64;
    use crate::rng::Purpose;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    pub(crate) fn random(n: usize, seed: u64) -> Vec<f32> {
        let mut r = Rng::from_seed(seed);
        (0..n).map(|_| r.unit_f32() * 2.0 - 1.0).collect()
    }

    pub(crate) fn params(shape: &Shape, seed: u64) -> Vec<f32> {
        let mut p = vec![0.0; shape.param_count()];
        init(shape, &mut p, &mut Rng::stream(seed, 0, Purpose::INIT)).unwrap();
        p
    }

    /// A small shape for the finite-difference checks.
    pub(crate) fn small() -> Shape {
        Shape::new(4, 3, 6, 3).unwrap()
    }

    /// One row of the f64 reference forward pass.
    pub(crate) struct Ref {
        pub s: Vec<f64>,
        pub mu: Vec<f64>,
        pub manager_value: f64,
        pub worker: Vec<f64>,
    }

    /// LayerNorm (biased variance) and tanh in f64.
    fn ln_tanh_f64(y: &[f64], gain: &[f64], bias: &[f64]) -> Vec<f64> {
        let n = y.len() as f64;
        let mean = y.iter().sum::<f64>() / n;
        let var = y.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / n;
        let rstd = 1.0 / libm::sqrt(var + LN_EPS as f64);
        (0..y.len())
            .map(|j| libm::tanh((y[j] - mean) * rstd * gain[j] + bias[j]))
            .collect()
    }

    /// The network of the module docs in f64, from the definition, one row per observation.
    pub(crate) fn forward_f64(shape: &Shape, p: &[f64], obs: &[f64]) -> Vec<Ref> {
        let l = shape.layout();
        let (o, g) = (shape.obs as usize, shape.goal as usize);
        obs.chunks_exact(o)
            .map(|x| {
                let y = mlp_f64(&shape.perception(), &p[l.perception..l.ln_gain], x);
                let s = ln_tanh_f64(
                    y.last().unwrap(),
                    &p[l.ln_gain..l.ln_bias],
                    &p[l.ln_bias..l.manager],
                );
                let m = mlp_f64(&shape.manager(), &p[l.manager..l.log_std], &s);
                let m = m.last().unwrap();
                let w = mlp_f64(&shape.worker(), &p[l.worker..l.len], x);
                Ref {
                    mu: m[..g].to_vec(),
                    manager_value: m[g],
                    s,
                    worker: w.last().unwrap().clone(),
                }
            })
            .collect()
    }

    /// The worker's logits in f64.
    pub(crate) fn logits_f64(worker: &[f64], g: &[f64]) -> Vec<f64> {
        let n = g.len();
        (0..LOGITS)
            .map(|k| {
                let u = &worker[k * n..(k + 1) * n];
                u.iter().zip(g).map(|(a, b)| a * b).sum::<f64>() + worker[2 * HEADS * n + k]
            })
            .collect()
    }

    fn same(a: &[f32], b: &[f32]) -> bool {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits())
    }

    #[test]
    fn shapes_are_validated_and_the_layout_follows_the_documented_order() {
        assert_eq!(Shape::new(12, 0, 8, 10), Err(Error::Goal { goal: 0 }));
        assert_eq!(Shape::new(12, 33, 8, 10), Err(Error::Goal { goal: 33 }));
        assert_eq!(Shape::new(12, 16, 8, 0), Err(Error::Horizon { horizon: 0 }));
        assert_eq!(
            Shape::new(12, 16, 8, 17),
            Err(Error::Horizon { horizon: 17 })
        );
        assert_eq!(
            Shape::new(0, 16, 8, 10),
            Err(Error::Net(mlp::Error::NoInputs))
        );
        assert!(matches!(
            Shape::new(12, 16, 513, 10),
            Err(Error::Net(mlp::Error::BadWidth { width: 513, .. }))
        ));
        assert!(Shape::new(12, 32, 512, 16).is_ok());
        assert!(Shape::PEN.validate().is_ok());
        // O = 4, G = 3, H = 6.
        let l = small().layout();
        assert_eq!(l.perception, 0);
        assert_eq!(l.ln_gain, (4 * 6 + 6) + (6 * 3 + 3));
        assert_eq!(l.ln_bias, l.ln_gain + 3);
        assert_eq!(l.manager, l.ln_bias + 3);
        assert_eq!(l.log_std, l.manager + (3 * 6 + 6) + (6 * 4 + 4));
        assert_eq!(l.worker, l.log_std + 3);
        assert_eq!(l.len, l.worker + (4 * 6 + 6) + (6 * 6 + 6) + (6 * 25 + 25));
        assert_eq!(small().param_count(), l.len);
        let pen = Shape::PEN.layout();
        assert_eq!(
            (pen.ln_gain, pen.manager, pen.log_std, pen.worker, pen.len),
            (3728, 3760, 8129, 8145, 39_608)
        );
        assert_eq!(Shape::PEN.macs(), 3584 + 4224 + 31_104 + 96);
    }

    #[test]
    fn init_draws_every_linear_layer_in_layout_order() {
        let shape = Shape::PEN;
        let mut rng = Rng::stream(7, 0, Purpose::INIT);
        let mut p = vec![f32::NAN; shape.param_count()];
        init(&shape, &mut p, &mut rng).unwrap();
        let l = shape.layout();
        let mut again = Rng::stream(7, 0, Purpose::INIT);
        let mut want = vec![0.0; shape.param_count()];
        mlp::init(&shape.perception(), &mut want[..l.ln_gain], &mut again).unwrap();
        mlp::init(
            &shape.manager(),
            &mut want[l.manager..l.log_std],
            &mut again,
        )
        .unwrap();
        mlp::init(&shape.worker(), &mut want[l.worker..], &mut again).unwrap();
        want[l.ln_gain..l.ln_bias].fill(1.0);
        want[l.log_std..l.worker].fill(-0.5);
        assert!(same(&p, &want));
        // Nothing else drawn.
        assert_eq!(rng, again);
        // PyTorch's bound on the manager's merged output layer: 1/√H for mu and value.
        let out = shape.manager().layer(1).unwrap();
        let bound = 1.0 / math::sqrt(128.0);
        let m = &p[l.manager..l.log_std];
        assert!(m[out.weights..].iter().all(|v| v.abs() <= bound));
        assert_eq!(
            init(&shape, &mut p[1..], &mut rng),
            Err(Error::Length {
                buffer: Buffer::Params,
                needed: 39_608,
                got: 39_607
            })
        );
    }

    #[test]
    fn batch_one_and_batched_rows_have_the_same_bits() {
        for shape in [Shape::PEN, small(), Shape::new(7, 5, 33, 4).unwrap()] {
            let p = params(&shape, 3);
            let o = shape.obs as usize;
            for batch in [1usize, 3, 4, 9] {
                let x = random(batch * o, 4);
                let mut ws = vec![0.0; shape.workspace_len(batch)];
                let mut out = vec![0.0; shape.outputs_len(batch)];
                forward(&shape, &p, &x, batch, &mut ws, &mut out).unwrap();
                let view = Outputs::new(&shape, batch, &out).unwrap();
                for r in 0..batch {
                    let mut one = One::new(&shape);
                    forward_one(&shape, &p, &x[r * o..(r + 1) * o], &mut one).unwrap();
                    let (a, b) = (view.row(r), one.row());
                    assert!(same(a.s(), b.s()), "{shape:?} batch {batch} row {r}");
                    assert!(same(a.mu(), b.mu()));
                    assert!(same(a.worker(), b.worker()));
                    assert_eq!(a.manager_value().to_bits(), b.manager_value().to_bits());
                }
            }
        }
    }

    #[test]
    fn forward_and_logits_match_an_f64_reference() {
        let shape = Shape::new(12, 16, 32, 10).unwrap();
        let mut p = params(&shape, 5);
        // Move LayerNorm's gain and bias off 1 and 0 so that they matter.
        let l = shape.layout();
        for (k, v) in p[l.ln_gain..l.manager].iter_mut().enumerate() {
            *v += 0.05 * (k as f32 - 16.0);
        }
        let batch = 5;
        let x = random(batch * 12, 6);
        let mut ws = vec![0.0; shape.workspace_len(batch)];
        let mut out = vec![0.0; shape.outputs_len(batch)];
        forward(&shape, &p, &x, batch, &mut ws, &mut out).unwrap();
        let view = Outputs::new(&shape, batch, &out).unwrap();
        let p64: Vec<f64> = p.iter().map(|&v| v as f64).collect();
        let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
        let want = forward_f64(&shape, &p64, &x64);
        let g = random(16, 7);
        let g64: Vec<f64> = g.iter().map(|&v| v as f64).collect();
        let close =
            |a: &[f32], b: &[f64]| a.iter().zip(b).all(|(x, y)| (*x as f64 - y).abs() < 1e-5);
        for (r, w) in want.iter().enumerate() {
            let row = view.row(r);
            assert!(close(row.s(), &w.s));
            assert!(close(row.mu(), &w.mu));
            assert!((row.manager_value() as f64 - w.manager_value).abs() < 1e-5);
            assert!(close(row.worker(), &w.worker));
            let mut logits = [0.0; LOGITS];
            row.logits(&g, &mut logits).unwrap();
            assert!(close(&logits, &logits_f64(&w.worker, &g64)));
        }
        assert!(matches!(
            view.row(0).logits(&g[1..], &mut [0.0; LOGITS]),
            Err(Error::Length {
                buffer: Buffer::Worker,
                ..
            })
        ));
    }

    #[test]
    fn layer_norm_and_tanh_backward_match_finite_differences() {
        let n = 7;
        let y = random(n, 31);
        let gain: Vec<f32> = random(n, 32).iter().map(|v| 1.0 + 0.5 * v).collect();
        let bias = random(n, 33);
        let c = random(n, 34);
        let (mut xhat, mut s) = (vec![0.0; n], vec![0.0; n]);
        let rstd = layer_norm_tanh(&y, &gain, &bias, &mut xhat, &mut s);
        let (mut dg, mut db, mut dy) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        layer_norm_tanh_backward(&c, &s, &xhat, rstd, &gain, &mut dg, &mut db, &mut dy);
        // loss = Σ c ⊙ tanh(LN(y)) over (y, gain, bias) stacked.
        let loss = |v: &[f64]| -> f64 {
            let out = ln_tanh_f64(&v[..n], &v[n..2 * n], &v[2 * n..]);
            out.iter().zip(&c).map(|(a, &b)| a * b as f64).sum()
        };
        let v: Vec<f64> = y
            .iter()
            .chain(&gain)
            .chain(&bias)
            .map(|&x| x as f64)
            .collect();
        let got: Vec<f32> = dy.iter().chain(&dg).chain(&db).copied().collect();
        for k in 0..3 * n {
            let (mut up, mut down) = (v.clone(), v.clone());
            up[k] += 1e-6;
            down[k] -= 1e-6;
            let fd = (loss(&up) - loss(&down)) / 2e-6;
            assert!((got[k] as f64 - fd).abs() < 1e-5, "{k}: {} vs {fd}", got[k]);
        }
    }

    #[test]
    fn backward_matches_finite_differences_through_layer_norm_and_tanh() {
        let shape = small();
        let mut p = params(&shape, 11);
        let l = shape.layout();
        for (k, v) in p[l.ln_gain..l.manager].iter_mut().enumerate() {
            *v += 0.1 * (k as f32 - 3.0);
        }
        let batch = 5;
        let x = random(batch * 4, 12);
        // loss = Σ c ⊙ outputs over every block (s, manager, worker).
        let c = random(shape.outputs_len(batch), 13);
        let mut ws = vec![0.0; shape.workspace_len(batch)];
        let mut out = vec![0.0; shape.outputs_len(batch)];
        forward(&shape, &p, &x, batch, &mut ws, &mut out).unwrap();
        let mut grads = vec![0.0; shape.param_count()];
        let mut scratch = vec![0.0; shape.scratch_len(batch)];
        backward(
            &shape,
            &p,
            &x,
            batch,
            &ws,
            &out,
            &c,
            &mut grads,
            &mut scratch,
        )
        .unwrap();
        let x64: Vec<f64> = x.iter().map(|&v| v as f64).collect();
        let g = 3;
        let loss = |p: &[f64]| -> f64 {
            let rows = forward_f64(&shape, p, &x64);
            let nw = shape.worker_outputs();
            let mut total = 0.0;
            for (r, row) in rows.iter().enumerate() {
                for j in 0..g {
                    total += row.s[j] * c[r * g + j] as f64;
                }
                let m = batch * g + r * (g + 1);
                for j in 0..g {
                    total += row.mu[j] * c[m + j] as f64;
                }
                total += row.manager_value * c[m + g] as f64;
                let w = batch * (2 * g + 1) + r * nw;
                for j in 0..nw {
                    total += row.worker[j] * c[w + j] as f64;
                }
            }
            total
        };
        let p64: Vec<f64> = p.iter().map(|&v| v as f64).collect();
        let mut worst = 0.0f64;
        for k in 0..p64.len() {
            let (mut up, mut down) = (p64.clone(), p64.clone());
            up[k] += 1e-6;
            down[k] -= 1e-6;
            let fd = (loss(&up) - loss(&down)) / 2e-6;
            worst = worst.max((grads[k] as f64 - fd).abs() / (1e-3 + fd.abs()));
        }
        assert!(worst < 1e-3, "worst relative error {worst}");
        // log_std is not an output: backward leaves it alone.
        assert!(grads[l.log_std..l.worker].iter().all(|&v| v == 0.0));
        // And it accumulates.
        let mut twice = grads.clone();
        backward(
            &shape,
            &p,
            &x,
            batch,
            &ws,
            &out,
            &c,
            &mut twice,
            &mut scratch,
        )
        .unwrap();
        for (a, b) in grads.iter().zip(&twice) {
            assert!((2.0 * a - b).abs() <= 1e-6 * (1.0 + a.abs()));
        }
    }

    #[test]
    fn the_goal_is_the_mean_of_the_last_horizon_slices_and_resets() {
        let shape = Shape::new(4, 2, 4, 3).unwrap();
        let mut goals = Goals::new(&shape);
        assert!(goals.is_empty() && goals.goal() == [0.0, 0.0]);
        let slices = [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [0.0, -1.0], [0.6, 0.8]];
        let want: [[f32; 2]; 5] = [
            [1.0, 0.0],
            [0.5, 0.5],
            [0.0, 1.0 / 3.0],
            [-1.0 / 3.0, 0.0],
            [(-1.0 + 0.6) / 3.0, (-1.0 + 0.8) / 3.0],
        ];
        for (t, (z, w)) in slices.iter().zip(&want).enumerate() {
            let s = [t as f32, 0.0];
            goals.push(z, &s).unwrap();
            assert_eq!(goals.len(), (t + 1).min(3));
            assert!(
                goals
                    .goal()
                    .iter()
                    .zip(w)
                    .all(|(a, b)| (a - b).abs() < 1e-7),
                "step {t}: {:?}",
                goals.goal()
            );
            // Oldest first: the held steps are the last ≤ 3 pushed, with their goals.
            let first = (t + 1).saturating_sub(3);
            for k in 0..goals.len() {
                let (zk, sk, gk) = goals.step(k).unwrap();
                assert_eq!(zk, &slices[first + k]);
                assert_eq!(sk, &[(first + k) as f32, 0.0]);
                let wk = &want[first + k];
                assert!(gk.iter().zip(wk).all(|(a, b)| (a - b).abs() < 1e-7));
            }
            assert!(goals.step(goals.len()).is_none());
        }
        assert!(goals.is_valid());
        goals.reset();
        assert_eq!(goals, Goals::new(&shape));
        assert_eq!(goals.intrinsic(&[1.0, 1.0]), Ok(0.0));
        // The reference's zero-filled window divides by the horizon from the first step.
        let window = Shape {
            average: GoalMean::Window,
            ..shape
        };
        let mut w = Goals::new(&window);
        w.push(&[1.0, 0.0], &[0.0, 0.0]).unwrap();
        assert_eq!(w.goal(), &[1.0 / 3.0, 0.0]);
        w.push(&[0.0, 1.0], &[0.0, 0.0]).unwrap();
        assert_eq!(w.goal(), &[1.0 / 3.0, 1.0 / 3.0]);
        assert_eq!(
            w.push(&[1.0], &[0.0, 0.0]),
            Err(Error::Length {
                buffer: Buffer::Slice,
                needed: 2,
                got: 1
            })
        );
        let mut broken = w;
        broken.len = 4;
        assert!(!broken.is_valid());
        // A malformed loaded state is refused by `is_valid`, and never indexes out of
        // bounds if used anyway.
        broken.goal = 200;
        broken.horizon = 0;
        broken.next = 77;
        assert!(!broken.is_valid());
        assert_eq!(broken.goal().len(), MAX_GOAL);
        assert!(broken.push(&[0.5; MAX_GOAL], &[0.0; MAX_GOAL]).is_ok());
        assert!(broken.intrinsic(&[1.0; MAX_GOAL]).is_ok());
        assert!(broken.step(0).is_some());
    }

    #[test]
    fn the_intrinsic_reward_on_a_hand_example() {
        let shape = Shape::new(4, 2, 4, 10).unwrap();
        let mut goals = Goals::new(&shape);
        // Step 0 at s = (0, 0) with goal (1, 0); step 1 at s = (1, 0), goal (½, ½); step 2 at
        // s = (2, 2), goal (⅓, ⅔)... then the next state (2, 2).
        goals.push(&[1.0, 0.0], &[0.0, 0.0]).unwrap();
        let r1 = goals.intrinsic(&[1.0, 0.0]).unwrap();
        assert!((r1 - 0.1).abs() < 1e-7); // (1, 0) · (1, 0)
        goals.push(&[0.0, 1.0], &[1.0, 0.0]).unwrap();
        goals.push(&[0.0, 1.0], &[2.0, 2.0]).unwrap();
        let r = goals.intrinsic(&[2.0, 2.0]).unwrap();
        // Pair 0: d = (2, 2), g = (1, 0): 1/√2. Pair 1: d = (1, 2), g = (½, ½): 3/√10.
        // Pair 2: d = 0: counts 0. Mean over 3, times 0.1.
        let want = 0.1 * (core::f64::consts::FRAC_1_SQRT_2 + 3.0 / libm::sqrt(10.0)) / 3.0;
        assert!((r as f64 - want).abs() < 1e-7, "{r} vs {want}");
        // A zero goal counts 0 too.
        let mut zero = Goals::new(&shape);
        zero.push(&[0.0, 0.0], &[0.0, 0.0]).unwrap();
        assert_eq!(zero.intrinsic(&[1.0, 1.0]), Ok(0.0));
        assert!(goals.intrinsic(&[1.0]).is_err());
    }

    #[test]
    fn normalisation_is_guarded_and_gaussian_terms_match_f64() {
        let mut out = [9.0f32; 3];
        normalize(&[0.0, 0.0, 0.0], &mut out);
        assert_eq!(out, [0.0; 3]);
        normalize(&[3.0, 0.0, -4.0], &mut out);
        assert_eq!(out, [0.6, 0.0, -0.8]);
        let mu = [0.3f32, -1.2, 0.05];
        let ls = [-0.5f32, 0.2, -1.0];
        let z = [0.1f32, -0.4, 0.5];
        let want: f64 = (0..3)
            .map(|j| {
                let s = libm::exp(ls[j] as f64);
                let d = z[j] as f64 - mu[j] as f64;
                -d * d / (2.0 * s * s)
                    - libm::log(s)
                    - libm::log(libm::sqrt(2.0 * core::f64::consts::PI))
            })
            .sum();
        assert!((slice_log_prob(&mu, &ls, &z) as f64 - want).abs() < 1e-6);
        let ent: f64 = ls
            .iter()
            .map(|&l| 0.5 + 0.5 * libm::log(2.0 * core::f64::consts::PI) + l as f64)
            .sum();
        assert!((slice_entropy(&ls) as f64 - ent).abs() < 1e-6);
        assert_eq!(
            LN_SQRT_2PI,
            (0.5 * libm::log(2.0 * core::f64::consts::PI)) as f32
        );
    }

    #[test]
    fn box_muller_draws_standard_normals_two_uniforms_a_pair() {
        let mut rng = Rng::from_seed(17);
        let n = 200_001;
        let mut e = vec![0.0f32; n];
        standard_normals(&mut rng, &mut e);
        let mean = e.iter().map(|&v| v as f64).sum::<f64>() / n as f64;
        let var = e
            .iter()
            .map(|&v| (v as f64 - mean) * (v as f64 - mean))
            .sum::<f64>()
            / n as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        // Even and odd dimensions are both N(0, 1) and uncorrelated.
        let cov = e
            .chunks_exact(2)
            .map(|p| p[0] as f64 * p[1] as f64)
            .sum::<f64>()
            / (n / 2) as f64;
        assert!(cov.abs() < 0.01);
        let tail = e.iter().filter(|v| v.abs() > 1.96).count() as f64 / n as f64;
        assert!((tail - 0.05).abs() < 0.003, "{tail}");
        // 3 values: 2 pairs, 4 draws.
        let (mut a, mut b) = (Rng::from_seed(2), Rng::from_seed(2));
        standard_normals(&mut a, &mut [0.0; 3]);
        for _ in 0..4 {
            b.unit_f32();
        }
        assert_eq!(a, b);
    }

    #[test]
    fn acting_samples_the_slice_pushes_it_and_acts_on_the_new_goal() {
        let shape = Shape::PEN;
        let p = params(&shape, 8);
        let ls = log_std(&shape, &p).unwrap();
        let x = random(12, 9);
        let mut one = One::new(&shape);
        forward_one(&shape, &p, &x, &mut one).unwrap();
        let row = one.row();
        let mut goals = Goals::new(&shape);
        let mut rng = Rng::from_seed(10);
        let c = act(ls, row, &mut goals, Mode::Sample, &mut rng).unwrap();
        // The draws: 16 normals (8 pairs, 16 uniforms), then 3 heads.
        let mut again = Rng::from_seed(10);
        let mut eps = [0.0f32; 16];
        standard_normals(&mut again, &mut eps);
        for j in 0..16 {
            let z = row.mu()[j] + math::exp(ls[j]) * eps[j];
            assert_eq!(c.slice()[j].to_bits(), z.to_bits());
        }
        let mut logits = [0.0; LOGITS];
        let mut unit = [0.0; 16];
        normalize(c.slice(), &mut unit);
        assert_eq!(goals.goal(), &unit); // the first slice: the mean of one
        assert_eq!(c.goal(), goals.goal());
        row.logits(&unit, &mut logits).unwrap();
        let (a, logp) = Heads::PEN.sample(&logits, &mut again).unwrap();
        assert_eq!(rng, again);
        assert_eq!(&c.actions[..], &a[..3]);
        assert_eq!(c.logp.to_bits(), logp.to_bits());
        assert_eq!(
            c.slice_logp.to_bits(),
            slice_log_prob(row.mu(), ls, c.slice()).to_bits()
        );
        assert_eq!(c.action(), a[0] | a[1] << 1 | a[2] << 2);
        // Greedy: the mean, the argmax, nothing drawn.
        let before = rng.clone();
        let g = act(ls, row, &mut goals, Mode::Greedy, &mut rng).unwrap();
        assert_eq!(rng, before);
        assert_eq!(g.slice(), row.mu());
        assert_eq!(goals.len(), 2);
        // Non-finite outputs are refused before the goals move.
        let mut bad = one;
        bad.manager[3] = f32::NAN;
        let held = goals;
        assert_eq!(
            act(ls, bad.row(), &mut goals, Mode::Sample, &mut rng),
            Err(Error::NonFinite)
        );
        assert_eq!(goals, held);
    }

    fn feudal(mode: Mode) -> Feudal<Vec<f32>> {
        let shape = Shape::new(12, 16, 16, 10).unwrap();
        Feudal::new(shape, params(&shape, 1), mode).unwrap()
    }

    #[test]
    fn a_frozen_feudal_policy_plays_a_seat_and_resets_its_goals() {
        use crate::pen::{self, Preset, env::Config};
        use crate::policy::{Seats, Versus};
        let mut env = pen::Env::new(Config::two_player(Preset::Default)).unwrap();
        env.reset(4);
        let mut g = feudal(Mode::Greedy);
        let mut o = [0.0f32; 12];
        env.observe(0, &mut o).unwrap();
        let a = Policy::<pen::Env>::act(&mut g, &env, 0);
        assert_eq!(g.goals().len(), 1);
        // By hand: the mean slice, normalised, is the goal; the worker's argmax.
        let mut one = One::new(&g.shape());
        forward_one(&g.shape(), g.params(), &o, &mut one).unwrap();
        let mut unit = [0.0; 16];
        normalize(one.row().mu(), &mut unit);
        let mut logits = [0.0; LOGITS];
        one.row().logits(&unit, &mut logits).unwrap();
        let bit = |k: usize| (logits[2 * k + 1] > logits[2 * k]) as u32;
        assert_eq!(a, bit(0) | bit(1) << 1 | bit(2) << 2);
        Policy::<pen::Env>::reset(&mut g, Rng::from_seed(1));
        assert!(g.goals().is_empty());
        assert!(Policy::<pen::Env>::rng(&g).is_none());

        // Two sampling copies on the same stream play the same game in a Versus seat.
        let play = || {
            let inner = pen::Env::new(Config::two_player(Preset::Default)).unwrap();
            let mut vs = Versus::new(inner, feudal(Mode::Sample), Seats::one(1)).unwrap();
            vs.reset(5);
            let mut digests = Vec::new();
            let mut rewards = [0.0f32; 1];
            for t in 0..300u32 {
                let status = vs.step(&[t % 8], &mut rewards).unwrap();
                digests.push(vs.digest());
                if status.done() {
                    break;
                }
            }
            (digests, vs.policy().goals().len())
        };
        let (d1, held) = play();
        assert_eq!((d1.clone(), held), play());
        assert!((1..=10).contains(&held));
        // The goal state round-trips; a foreign one is refused.
        let mut s = feudal(Mode::Sample);
        assert!(s.act_on(&o).is_some());
        let saved = *s.goals();
        let mut t = feudal(Mode::Sample);
        assert!(t.set_goals(saved));
        assert_eq!(t.goals(), s.goals());
        assert!(!t.set_goals(Goals::new(&Shape::new(12, 8, 16, 10).unwrap())));
    }

    #[test]
    fn mismatched_or_broken_feudal_networks_are_refused() {
        let shape = Shape::new(12, 16, 16, 10).unwrap();
        let mut p = params(&shape, 1);
        assert!(matches!(
            Feudal::new(shape, &p[1..], Mode::Greedy),
            Err(Error::Length {
                buffer: Buffer::Params,
                ..
            })
        ));
        p[5] = f32::INFINITY;
        assert_eq!(
            Feudal::new(shape, &p[..], Mode::Greedy).err(),
            Some(Error::NonFinite)
        );
        let mut ok = feudal(Mode::Sample);
        assert_eq!(ok.act_on(&[0.0; 11]), None);
        let mut bad = [0.0f32; 12];
        bad[0] = f32::NAN;
        assert_eq!(ok.act_on(&bad), None);
        assert!(ok.goals().is_empty());
        let e = Error::Goal { goal: 40 };
        assert_eq!(
            std::format!("{e}"),
            "goal dimension 40; the feudal network takes 1..=32"
        );
    }
}
