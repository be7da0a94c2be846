//! Batched stepping over caller slices, with automatic resets.
//!
//! [`step_batch`] steps `envs.len()` environments with one flat action slice and fills flat
//! reward, flag and observation slices, in environment order then agent order:
//!
//! | slice | length | layout |
//! |---|---|---|
//! | `actions` | Σ agents | env 0's agents, then env 1's, ... |
//! | `rewards` | Σ agents | same |
//! | `terminated`, `truncated` | `envs.len()` | 0 or 1 per env |
//! | `obs` | Σ agents × 12 | each agent's observation (its own frame) |
//!
//! An environment whose episode ended is reset at once with
//! `Rng::derive_seed(episode seed, 1)` (so a run is a pure function of the first seeds),
//! and `obs` then holds the **first observation of the new episode**; the flags say the old
//! one ended. Use [`step_batch_final`] to get the last observation of the ended episode too
//! (needed to bootstrap values on truncation).
//!
//! Every length and every action is checked before any environment moves: on error no state
//! changes.

use super::env::{Env, OBS_LEN};
use crate::env::{Env as _, StepError};
use crate::rng::Rng;

/// Which slice of a batch call was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The actions.
    Actions,
    /// The rewards.
    Rewards,
    /// The terminated flags.
    Terminated,
    /// The truncated flags.
    Truncated,
    /// The observations.
    Observations,
    /// The final observations.
    FinalObservations,
}

/// Why a batch step was refused (nothing moved).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BatchError {
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Length needed.
        expected: u32,
        /// Length given.
        got: u32,
    },
    /// An environment refused its actions.
    Step {
        /// Index of the environment.
        env: u32,
        /// Its error.
        error: StepError,
    },
}

impl core::fmt::Display for BatchError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            BatchError::Length {
                buffer,
                expected,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {expected} needed"),
            BatchError::Step { env, error } => write!(f, "environment {env}: {error}"),
        }
    }
}

/// The seed of the episode after one that started from `seed`.
pub const fn next_seed(seed: u64) -> u64 {
    Rng::derive_seed(seed, 1)
}

/// Steps every environment once, resetting those whose episode ends (module docs).
pub fn step_batch(
    envs: &mut [Env],
    actions: &[u32],
    rewards: &mut [f32],
    terminated: &mut [u8],
    truncated: &mut [u8],
    obs: &mut [f32],
) -> Result<(), BatchError> {
    step_batch_final(envs, actions, rewards, terminated, truncated, obs, None)
}

/// [`step_batch`], also writing every agent's observation **before** any reset into
/// `final_obs` (same layout as `obs`; equal to `obs` for environments that did not end).
pub fn step_batch_final(
    envs: &mut [Env],
    actions: &[u32],
    rewards: &mut [f32],
    terminated: &mut [u8],
    truncated: &mut [u8],
    obs: &mut [f32],
    mut final_obs: Option<&mut [f32]>,
) -> Result<(), BatchError> {
    let agents: usize = envs.iter().map(|e| e.agents()).sum();
    let check = |buffer, expected: usize, got: usize| {
        if expected == got {
            Ok(())
        } else {
            Err(BatchError::Length {
                buffer,
                expected: expected as u32,
                got: got as u32,
            })
        }
    };
    check(Buffer::Actions, agents, actions.len())?;
    check(Buffer::Rewards, agents, rewards.len())?;
    check(Buffer::Terminated, envs.len(), terminated.len())?;
    check(Buffer::Truncated, envs.len(), truncated.len())?;
    check(Buffer::Observations, agents * OBS_LEN, obs.len())?;
    if let Some(f) = final_obs.as_deref() {
        check(Buffer::FinalObservations, agents * OBS_LEN, f.len())?;
    }
    let mut a = 0usize;
    for (i, e) in envs.iter().enumerate() {
        let n = e.agents();
        let step_err = |error| BatchError::Step {
            env: i as u32,
            error,
        };
        if e.is_over() {
            return Err(step_err(StepError::EpisodeOver));
        }
        crate::env::check_actions(e, &actions[a..a + n]).map_err(step_err)?;
        a += n;
    }
    let mut a = 0usize;
    for (i, e) in envs.iter_mut().enumerate() {
        let n = e.agents();
        let status = e
            .step(&actions[a..a + n], &mut rewards[a..a + n])
            .map_err(|error| BatchError::Step {
                env: i as u32,
                error,
            })?;
        terminated[i] = status.terminated as u8;
        truncated[i] = status.truncated as u8;
        if let Some(f) = final_obs.as_deref_mut() {
            for k in 0..n {
                let at = (a + k) * OBS_LEN;
                let _ = e.observe(k, &mut f[at..at + OBS_LEN]);
            }
        }
        if status.done() {
            let s = next_seed(e.seed());
            e.reset(s);
        }
        for k in 0..n {
            let at = (a + k) * OBS_LEN;
            let _ = e.observe(k, &mut obs[at..at + OBS_LEN]);
        }
        a += n;
    }
    Ok(())
}
