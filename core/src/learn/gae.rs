//! Generalised advantage estimation (Schulman, Moritz, Levine, Jordan and Abbeel,
//! "High-Dimensional Continuous Control Using Generalized Advantage Estimation", 2016,
//! eq. 16) over a time-major rollout of `T` steps of `n_envs` environments.
//!
//! Entry `t * n_envs + e` is step `t` of environment `e`. With `δ_t = r_t + γ V(s_{t+1})
//! − V(s_t)`, the advantage is `A_t = δ_t + γλ A_{t+1}` within an episode, computed
//! backwards from the last step, and the return target is `A_t + V(s_t)`.
//!
//! Episode ends, per step:
//! - **terminated**: `s_{t+1}` is terminal, worth 0: `δ_t = r_t − V(s_t)`, and nothing
//!   flows back from the next episode.
//! - **truncated** (a time limit), with [`Truncation::Bootstrap`]: the episode was cut, not
//!   finished, so `δ_t = r_t + γ V(final_t) − V(s_t)` with `V(final_t)` the value of the
//!   observation *before* the reset (Pardo et al., "Time Limits in Reinforcement
//!   Learning", 2018), and nothing flows back either. With [`Truncation::Cut`] a truncation
//!   is treated as a termination: what Pen Football's reference PPO did
//!   (reference/pen-football.md §14, "bootstrap cut on `done`").
//! - The last step of the rollout, when its episode goes on, bootstraps with `last_values`,
//!   the value of the observation after it.
//!
//! Arithmetic, in `f32`, in this order: `δ = (r + γ·V') − V` (or `r − V`), `A = δ + (γλ)·A'`
//! with `γλ` rounded once, `return = A + V`.

use core::fmt;

/// How a truncated step is treated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Truncation {
    /// Bootstrap with the value of the final observation (correct).
    Bootstrap,
    /// Treat truncation as termination (the Pen Football reference).
    Cut,
}

/// Discount, GAE λ and the truncation rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Discount γ.
    pub gamma: f32,
    /// λ.
    pub lambda: f32,
    /// What a truncated step bootstraps.
    pub truncation: Truncation,
}

impl Config {
    /// Pen Football's reference PPO: γ 0.99, λ 0.95, truncation cut.
    pub const PEN: Config = Config {
        gamma: 0.99,
        lambda: 0.95,
        truncation: Truncation::Cut,
    };
}

/// A rollout of `T × n_envs` steps, time-major (module docs).
#[derive(Clone, Copy, Debug)]
pub struct Rollout<'a> {
    /// Number of environments (the stride of a time step).
    pub n_envs: usize,
    /// Reward of each step.
    pub rewards: &'a [f32],
    /// V(s_t) of each step's observation.
    pub values: &'a [f32],
    /// Non-zero where the step ended its episode in a terminal state.
    pub terminated: &'a [u8],
    /// Non-zero where the step ended its episode by a time limit (ignored where
    /// `terminated` is set).
    pub truncated: &'a [u8],
    /// V of the final (pre-reset) observation of each step: read only at truncated steps
    /// under [`Truncation::Bootstrap`], and may be empty under [`Truncation::Cut`].
    pub final_values: &'a [f32],
    /// V of the observation after the last step, per environment (`n_envs` values).
    pub last_values: &'a [f32],
}

/// Which slice of a [`Rollout`] was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The rewards (must hold a whole number of time steps).
    Rewards,
    /// The values.
    Values,
    /// The terminated flags.
    Terminated,
    /// The truncated flags.
    Truncated,
    /// The final values.
    FinalValues,
    /// The last values.
    LastValues,
    /// The advantages.
    Advantages,
    /// The returns.
    Returns,
}

/// Why advantages could not be computed (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// Zero environments.
    NoEnvs,
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed.
        needed: u64,
        /// Values given.
        got: u64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::NoEnvs => write!(f, "a rollout needs at least one environment"),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
        }
    }
}

/// Fills `advantages` and `returns` (both `T × n_envs`).
///
/// ```
/// use soccerlab_core::learn::gae::{self, Rollout, Truncation};
/// // One environment, two steps; the second terminates.
/// let r = Rollout {
///     n_envs: 1,
///     rewards: &[1.0, 2.0],
///     values: &[0.5, 1.0],
///     terminated: &[0, 1],
///     truncated: &[0, 0],
///     final_values: &[],
///     last_values: &[7.0], // not used: the episode ended
/// };
/// let cfg = gae::Config { gamma: 0.5, lambda: 0.5, truncation: Truncation::Cut };
/// let (mut adv, mut ret) = ([0.0; 2], [0.0; 2]);
/// gae::compute(&cfg, &r, &mut adv, &mut ret).unwrap();
/// // δ1 = 2 − 1 = 1; δ0 = 1 + 0.5·1 − 0.5 = 1; A0 = 1 + 0.25·1.
/// assert_eq!(adv, [1.25, 1.0]);
/// assert_eq!(ret, [1.75, 2.0]);
/// ```
pub fn compute(
    cfg: &Config,
    r: &Rollout<'_>,
    advantages: &mut [f32],
    returns: &mut [f32],
) -> Result<(), Error> {
    let n = r.n_envs;
    if n == 0 {
        return Err(Error::NoEnvs);
    }
    let len = r.rewards.len();
    let whole = len / n * n;
    let check = |buffer, needed: usize, got: usize| {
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
    check(Buffer::Rewards, whole, len)?;
    check(Buffer::Values, len, r.values.len())?;
    check(Buffer::Terminated, len, r.terminated.len())?;
    check(Buffer::Truncated, len, r.truncated.len())?;
    if cfg.truncation == Truncation::Bootstrap {
        check(Buffer::FinalValues, len, r.final_values.len())?;
    }
    check(Buffer::LastValues, n, r.last_values.len())?;
    check(Buffer::Advantages, len, advantages.len())?;
    check(Buffer::Returns, len, returns.len())?;

    let steps = len / n;
    let gl = cfg.gamma * cfg.lambda;
    for e in 0..n {
        let mut next_adv = 0.0f32;
        let mut next_value = r.last_values[e];
        for t in (0..steps).rev() {
            let i = t * n + e;
            let (reward, value) = (r.rewards[i], r.values[i]);
            let truncated = r.truncated[i] != 0;
            let adv = if r.terminated[i] != 0 || (truncated && cfg.truncation == Truncation::Cut) {
                reward - value
            } else if truncated {
                (reward + cfg.gamma * r.final_values[i]) - value
            } else {
                let delta = (reward + cfg.gamma * next_value) - value;
                delta + gl * next_adv
            };
            advantages[i] = adv;
            returns[i] = adv + value;
            next_adv = adv;
            next_value = value;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Rng;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    /// The definition: A_t = Σ_l (γλ)^l δ_{t+l} up to the end of the episode or of the
    /// rollout, in f64, O(T²).
    fn direct(cfg: &Config, r: &Rollout<'_>) -> Vec<f64> {
        let n = r.n_envs;
        let steps = r.rewards.len() / n;
        let (g, gl) = (cfg.gamma as f64, cfg.gamma as f64 * cfg.lambda as f64);
        let delta = |t: usize, e: usize| -> (f64, bool) {
            let i = t * n + e;
            let (rw, v) = (r.rewards[i] as f64, r.values[i] as f64);
            let trunc = r.truncated[i] != 0;
            if r.terminated[i] != 0 || (trunc && cfg.truncation == Truncation::Cut) {
                (rw - v, true)
            } else if trunc {
                (rw + g * r.final_values[i] as f64 - v, true)
            } else {
                let next = if t + 1 == steps {
                    r.last_values[e]
                } else {
                    r.values[i + n]
                } as f64;
                (rw + g * next - v, false)
            }
        };
        let mut out = vec![0.0; r.rewards.len()];
        for e in 0..n {
            for t in 0..steps {
                let mut a = 0.0;
                let mut w = 1.0;
                for u in t..steps {
                    let (d, end) = delta(u, e);
                    a += w * d;
                    w *= gl;
                    if end {
                        break;
                    }
                }
                out[t * n + e] = a;
            }
        }
        out
    }

    #[test]
    fn hand_computed_example_with_two_envs() {
        // γ = 0.5, λ = 1 (γλ = 0.5). Env 0: steps 0, 1, 2 with a truncation at step 1.
        // Env 1: no episode end; bootstraps with last value 4.
        let r = Rollout {
            n_envs: 2,
            rewards: &[1.0, 0.0, 1.0, 0.0, 2.0, 1.0],
            values: &[0.0, 1.0, 2.0, 1.0, 1.0, 2.0],
            terminated: &[0, 0, 0, 0, 0, 0],
            truncated: &[0, 0, 1, 0, 0, 0],
            final_values: &[9.0, 9.0, 6.0, 9.0, 9.0, 9.0],
            last_values: &[3.0, 4.0],
        };
        let mut cfg = Config {
            gamma: 0.5,
            lambda: 1.0,
            truncation: Truncation::Bootstrap,
        };
        let (mut adv, mut ret) = ([0.0; 6], [0.0; 6]);
        compute(&cfg, &r, &mut adv, &mut ret).unwrap();
        // Env 0: t2: δ = 2 + 0.5·3 − 1 = 2.5; t1 (truncated): δ = 1 + 0.5·6 − 2 = 2,
        //        A1 = 2; t0: δ = 1 + 0.5·2 − 0 = 2, A0 = 2 + 0.5·2 = 3.
        // Env 1: t2: δ = 1 + 0.5·4 − 2 = 1; t1: δ = 0 + 0.5·2 − 1 = 0, A = 0.5;
        //        t0: δ = 0 + 0.5·1 − 1 = −0.5, A = −0.5 + 0.25 = −0.25.
        assert_eq!(adv, [3.0, -0.25, 2.0, 0.5, 2.5, 1.0]);
        assert_eq!(ret, [3.0, 0.75, 4.0, 1.5, 3.5, 3.0]);
        // Cut: the truncated step is worth r − V = −1.
        cfg.truncation = Truncation::Cut;
        compute(&cfg, &r, &mut adv, &mut ret).unwrap();
        assert_eq!(adv[2], -1.0);
        assert_eq!(adv[0], 2.0 - 0.5);
    }

    #[test]
    fn matches_the_direct_definition() {
        let mut rng = Rng::from_seed(17);
        let (n, steps) = (3, 40);
        let len = n * steps;
        let f = |rng: &mut Rng| rng.unit_f32() * 2.0 - 1.0;
        let rewards: Vec<f32> = (0..len).map(|_| f(&mut rng)).collect();
        let values: Vec<f32> = (0..len).map(|_| f(&mut rng)).collect();
        let finals: Vec<f32> = (0..len).map(|_| f(&mut rng)).collect();
        let term: Vec<u8> = (0..len).map(|_| rng.chance(0.05) as u8).collect();
        let trunc: Vec<u8> = (0..len).map(|_| rng.chance(0.05) as u8).collect();
        let last = [0.3, -0.7, 1.1];
        for truncation in [Truncation::Bootstrap, Truncation::Cut] {
            let cfg = Config {
                gamma: 0.99,
                lambda: 0.95,
                truncation,
            };
            let r = Rollout {
                n_envs: n,
                rewards: &rewards,
                values: &values,
                terminated: &term,
                truncated: &trunc,
                final_values: &finals,
                last_values: &last,
            };
            let (mut adv, mut ret) = (vec![0.0; len], vec![0.0; len]);
            compute(&cfg, &r, &mut adv, &mut ret).unwrap();
            let want = direct(&cfg, &r);
            for i in 0..len {
                assert!(
                    (adv[i] as f64 - want[i]).abs() < 1e-4,
                    "{i}: {} vs {}",
                    adv[i],
                    want[i]
                );
                assert_eq!(ret[i], adv[i] + values[i]);
            }
        }
    }

    #[test]
    fn lengths_are_checked() {
        let r = Rollout {
            n_envs: 2,
            rewards: &[0.0; 3],
            values: &[0.0; 3],
            terminated: &[0; 3],
            truncated: &[0; 3],
            final_values: &[],
            last_values: &[0.0; 2],
        };
        let (mut adv, mut ret) = ([0.0; 3], [0.0; 3]);
        assert_eq!(
            compute(&Config::PEN, &r, &mut adv, &mut ret),
            Err(Error::Length {
                buffer: Buffer::Rewards,
                needed: 2,
                got: 3
            })
        );
        let r = Rollout {
            n_envs: 1,
            rewards: &[0.0; 3],
            values: &[0.0; 3],
            terminated: &[0; 3],
            truncated: &[0; 3],
            final_values: &[],
            last_values: &[0.0],
        };
        let cfg = Config {
            truncation: Truncation::Bootstrap,
            ..Config::PEN
        };
        assert!(matches!(
            compute(&cfg, &r, &mut adv, &mut ret),
            Err(Error::Length {
                buffer: Buffer::FinalValues,
                ..
            })
        ));
        assert!(compute(&Config::PEN, &r, &mut adv, &mut ret).is_ok());
    }
}
