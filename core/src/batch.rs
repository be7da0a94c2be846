//! Batched stepping of any [`Env`] over caller slices, with automatic resets: what the
//! Pen Football batch ([`crate::pen::batch`]) and the Python host's `VecEnv` share.
//!
//! [`step_batch`] steps `envs.len()` environments with one flat action slice and fills flat
//! reward, flag and observation slices, in environment order then agent order (each
//! agent's observation is `observation_len()` values). An environment whose episode ended
//! is reset at once with the seed `next_seed(i, &env)` gives, and `obs` then holds the
//! **first observation of the new episode**; the flags say the old one ended. `final_obs`,
//! when given, gets every observation **before** any reset (needed to bootstrap values on
//! truncation).
//!
//! Every length and every action is checked before any environment moves: on error no
//! state changes.

use crate::env::{Env, StepError};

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

/// Steps every environment once, resetting those whose episode ends (module docs).
#[allow(clippy::too_many_arguments)]
pub fn step_batch<E: Env>(
    envs: &mut [E],
    actions: &[u32],
    rewards: &mut [f32],
    terminated: &mut [u8],
    truncated: &mut [u8],
    obs: &mut [f32],
    mut final_obs: Option<&mut [f32]>,
    mut next_seed: impl FnMut(usize, &E) -> u64,
) -> Result<(), BatchError> {
    let agents: usize = envs.iter().map(|e| e.agents()).sum();
    let values: usize = envs.iter().map(|e| e.agents() * e.observation_len()).sum();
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
    check(Buffer::Observations, values, obs.len())?;
    if let Some(f) = final_obs.as_deref() {
        check(Buffer::FinalObservations, values, f.len())?;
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
    let (mut a, mut o) = (0usize, 0usize);
    for (i, e) in envs.iter_mut().enumerate() {
        let (n, len) = (e.agents(), e.observation_len());
        let status = e
            .step(&actions[a..a + n], &mut rewards[a..a + n])
            .map_err(|error| BatchError::Step {
                env: i as u32,
                error,
            })?;
        terminated[i] = status.terminated as u8;
        truncated[i] = status.truncated as u8;
        if let Some(f) = final_obs.as_deref_mut() {
            observe_rows(e, &mut f[o..o + n * len]);
        }
        if status.done() {
            let s = next_seed(i, e);
            e.reset(s);
        }
        observe_rows(e, &mut obs[o..o + n * len]);
        a += n;
        o += n * len;
    }
    Ok(())
}

/// Every agent's observation of `e` into `out` (lengths checked by the caller).
fn observe_rows<E: Env>(e: &E, out: &mut [f32]) {
    let len = e.observation_len().max(1);
    for (k, row) in out.chunks_mut(len).enumerate() {
        let _ = e.observe(k, row);
    }
}
