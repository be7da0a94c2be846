//! Batched stepping of Pen Football environments over caller slices, with automatic
//! resets: [`crate::batch`] with Pen's reset rule.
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

use super::env::Env;
pub use crate::batch::{BatchError, Buffer};
use crate::rng::Rng;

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
    final_obs: Option<&mut [f32]>,
) -> Result<(), BatchError> {
    crate::batch::step_batch(
        envs,
        actions,
        rewards,
        terminated,
        truncated,
        obs,
        final_obs,
        |_, e| next_seed(e.seed()),
    )
}
