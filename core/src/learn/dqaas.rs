//! DQAAS, deep Q-learning with adaptive action supervision (Fujii, Tsutsui, Scott,
//! Nakahara, Takeishi and Kawahara, "Adaptive action supervision in reinforcement learning
//! from real-world multi-agent demonstrations", arXiv 2305.13030 v4, ICAART 2024;
//! `reference/pitch-irl.md` §10): the seed paper's baseline.
//!
//! The loss is `J(Q) = J_DQ(Q) + λ₁ · J_AS+DA(Q) + λ₂ · J_L2(Q)`:
//!
//! - `J_DQ` is the TD loss of [`crate::learn::dqn`];
//! - `J_AS+DA` is the **supervised term** [`Supervision`]: for each transition of the batch
//!   that carries an expert action `a^E` (demonstrations live in the replay buffer and are
//!   marked by their expert action; an agent transition supervised by DTW carries the
//!   action of its DTW-nearest demonstration step `t′ = argmin_j W_{t,j}`,
//!   [`crate::learn::dtw::align`]), the cross-entropy `CE(softmax(Q(s)), a^E) =
//!   −log softmax(Q(s))[a^E]`; transitions with [`NO_EXPERT`] contribute nothing. The term
//!   is `λ₁ · (1/b) Σ_{i: a^E_i ≠ NO_EXPERT} CE_i` with `b` the whole batch (a masked mean,
//!   as DQfD's implementations average `is_demo · J_E` over the batch), and it is **not**
//!   weighted by the importance weights (those correct the TD term's sampling);
//! - `J_L2` is [`crate::learn::dqn::L2`] with [`L2Scale::Sum`]: `‖θ‖² = Σ θ²` over **every
//!   weight and every bias** of the Q-network (DQfD's "weights and biases"), unscaled, so
//!   its gradient is `2λ₂θ`. Fujii et al. give no λ; the seed paper runs DQAAS with
//!   **λ₁ = 0.04, λ₂ = 1.00** ([`Config::PAPER`]). Note that with λ₂ = 1 and the sum, the
//!   regulariser dominates a 61 → 256 → 256 → 12 network's TD gradient; Fujii's public
//!   code (animarl) implements its "L2" as the *mean absolute* parameter value, and
//!   [`L2Scale::Mean`] (the mean square) is offered for a normalised variant.
//!
//! Arithmetic (`f32`, rows in batch order): per supervised row, `m = max_j q_j`, `e_j =
//! exp(q_j − m)` (libm), `s = Σ_j e_j` in index order, `CE = ln s − (q_a − m)`, and
//! `∂/∂q_j += (λ₁/b) · (e_j / s − [j = a])`.

use crate::learn::dqn::{Config as DqnConfig, Extra, L2, L2Scale, NO_EXPERT};
use crate::learn::dtw::{self, Cost};
use crate::math;
use crate::policy::mlp::MAX_WIDTH;
use core::fmt;

/// The DQAAS weights.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// λ₁, the weight of the supervised cross-entropy.
    pub lambda1: f32,
    /// λ₂, the weight of the L2 regulariser.
    pub lambda2: f32,
}

impl Config {
    /// The seed paper's baseline: λ₁ = 0.04, λ₂ = 1.00.
    pub const PAPER: Config = Config {
        lambda1: 0.04,
        lambda2: 1.0,
    };

    /// The regulariser `λ₂ · ‖θ‖²` over every weight and bias (module docs).
    pub fn l2(&self) -> L2 {
        L2 {
            lambda: self.lambda2,
            scale: L2Scale::Sum,
            biases: true,
        }
    }

    /// `base` with this regulariser.
    pub fn learner(&self, base: DqnConfig) -> DqnConfig {
        DqnConfig {
            l2: self.l2(),
            ..base
        }
    }
}

/// Why a supervision was refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// λ is negative or not finite, or there are no actions or more than
    /// [`MAX_WIDTH`].
    Config,
    /// An expert action at or past the number of actions (and not [`NO_EXPERT`]).
    BadAction {
        /// The batch row.
        row: u32,
        /// The action.
        action: u32,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Config => write!(
                f,
                "supervision needs a finite lambda >= 0 and 1..={MAX_WIDTH} actions"
            ),
            Error::BadAction { row, action } => {
                write!(f, "row {row}: expert action {action} is not an action")
            }
        }
    }
}

/// Why an alignment was refused (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum AlignError {
    /// The DTW alignment refused the sequences or the scratch.
    Dtw(dtw::Error),
    /// `demo_actions` does not hold one action per demonstration state, or `out` one per
    /// agent state.
    Length,
}

impl fmt::Display for AlignError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            AlignError::Dtw(e) => write!(f, "DTW: {e}"),
            AlignError::Length => write!(
                f,
                "one demonstration action per demonstration state and one output per agent state needed"
            ),
        }
    }
}

/// The adaptive action supervision of an agent's episode: `out[t] =
/// demo_actions[argmin_j W_{t,j}]` for each of the `T` agent states, `W` the DTW
/// accumulated cost between `agent` (`T × dim`) and `demo` (`T′ × dim`) with `scratch` of
/// `2·T′` values ([`dtw::align`]); `out` doubles as the alignment's storage. Returns the DTW
/// distance. Store `out[t]` as the expert action of the agent's transition `t`.
///
/// ```
/// use soccerlab_core::learn::{dqaas::aligned_actions, dtw::Cost};
/// let (mut scratch, mut out) = ([0.0; 6], [0u32; 4]);
/// let agent = [0.0, 0.0, 1.0, 2.0];
/// let demo = [0.0, 1.0, 2.0];
/// aligned_actions(&agent, &demo, &[7, 8, 9], 1, Cost::Euclidean, &mut scratch, &mut out).unwrap();
/// assert_eq!(out, [7, 7, 8, 9]);
/// ```
pub fn aligned_actions(
    agent: &[f32],
    demo: &[f32],
    demo_actions: &[u32],
    dim: usize,
    cost: Cost,
    scratch: &mut [f32],
    out: &mut [u32],
) -> Result<f32, AlignError> {
    if dim == 0 || demo_actions.len() * dim != demo.len() || out.len() * dim != agent.len() {
        return Err(AlignError::Length);
    }
    let d = dtw::align(agent, demo, dim, cost, scratch, out).map_err(AlignError::Dtw)?;
    for o in out.iter_mut() {
        *o = demo_actions[*o as usize];
    }
    Ok(d)
}

/// `−log softmax(q)[action]` (module docs' arithmetic); `action < q.len()`.
pub fn cross_entropy(q: &[f32], action: usize) -> f32 {
    let m = q.iter().fold(f32::NEG_INFINITY, |m, &v| math::max(v, m));
    let mut s = 0.0f32;
    for &v in q {
        s += math::exp(v - m);
    }
    math::ln(s) - (q[action] - m)
}

/// The supervised term of one batch: `λ₁ · (1/b) Σ CE` over the rows with an expert action
/// (module docs), as a [`crate::learn::dqn::Extra`] hook.
///
/// ```
/// use soccerlab_core::learn::{dqaas::Supervision, dqn::{Extra, NO_EXPERT}};
/// let q = [0.0, 0.0, 1.0, 2.0]; // 2 rows × 2 actions
/// let mut s = Supervision::new(0.5, 2, &[1, NO_EXPERT]).unwrap();
/// let mut d = [0.0; 4];
/// let loss = s.add(&q, 2, &mut d).unwrap();
/// assert!((loss - 0.5 * core::f32::consts::LN_2 / 2.0).abs() < 1e-7);
/// assert_eq!(d, [0.125, -0.125, 0.0, 0.0]); // (λ/b)(softmax − one-hot) on row 0 only
/// ```
#[derive(Clone, Copy, Debug)]
pub struct Supervision<'e> {
    lambda: f32,
    expert: &'e [u32],
}

impl<'e> Supervision<'e> {
    /// λ₁ and the expert action of each batch row ([`NO_EXPERT`] for none), checked
    /// against `actions`.
    pub fn new(lambda: f32, actions: usize, expert: &'e [u32]) -> Result<Self, Error> {
        if !(lambda.is_finite() && lambda >= 0.0) || actions == 0 || actions > MAX_WIDTH {
            return Err(Error::Config);
        }
        if let Some((row, &action)) = expert
            .iter()
            .enumerate()
            .find(|&(_, &a)| a != NO_EXPERT && a as usize >= actions)
        {
            return Err(Error::BadAction {
                row: row as u32,
                action,
            });
        }
        Ok(Supervision { lambda, expert })
    }

    /// Rows with an expert action.
    pub fn supervised(&self) -> usize {
        self.expert.iter().filter(|&&a| a != NO_EXPERT).count()
    }
}

impl Extra for Supervision<'_> {
    /// Refuses (`None`) a batch whose rows are not the expert actions' rows, or whose
    /// action count differs from the one checked.
    fn add(&mut self, q: &[f32], actions: usize, d_q: &mut [f32]) -> Option<f32> {
        let b = self.expert.len();
        if actions == 0
            || actions > MAX_WIDTH
            || q.len() != b * actions
            || d_q.len() != q.len()
            || self
                .expert
                .iter()
                .any(|&a| a != NO_EXPERT && a as usize >= actions)
        {
            return None;
        }
        if self.lambda == 0.0 {
            return Some(0.0);
        }
        let coef = self.lambda / b as f32;
        let mut e = [0.0f32; MAX_WIDTH];
        let mut total = 0.0f32;
        for ((row, d_row), &a) in q
            .chunks_exact(actions)
            .zip(d_q.chunks_exact_mut(actions))
            .zip(self.expert)
        {
            if a == NO_EXPERT {
                continue;
            }
            let a = a as usize;
            let m = row.iter().fold(f32::NEG_INFINITY, |m, &v| math::max(v, m));
            let mut s = 0.0f32;
            for (ej, &v) in e.iter_mut().zip(row) {
                *ej = math::exp(v - m);
                s += *ej;
            }
            total += math::ln(s) - (row[a] - m);
            for (j, (d, &ej)) in d_row.iter_mut().zip(&e[..actions]).enumerate() {
                let target = if j == a { 1.0 } else { 0.0 };
                *d += coef * (ej / s - target);
            }
        }
        Some(coef * total)
    }
}
