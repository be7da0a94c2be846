//! The Grid Soccer dynamic-programming agent, end to end: the exact transition model of
//! [`grid::dp`] solved by [`policy_iteration`] (GSS `DPClient.cs`: policy iteration,
//! γ 0.9, θ 1e-4, against a uniformly random opponent).

use crate::grid::{self, Config, dp::ModelStorage};
use crate::learn::policy_iteration::{self, Model, Report, Settings};

/// Builds the model of `cfg` and solves it by policy iteration. `values` and `policy` hold
/// one entry per state ([`grid::dp::states`]); on return `policy` is the DP agent (play it
/// with [`crate::policy::grid::Dp`]).
pub fn solve(
    cfg: &Config,
    storage: &mut ModelStorage<'_>,
    settings: Settings,
    values: &mut [f32],
    policy: &mut [u8],
) -> Result<Report, grid::dp::DpError> {
    let used = grid::dp::build_model(cfg, storage)?;
    let n_states = grid::dp::states(cfg);
    let sa = (n_states * grid::dp::ACTIONS) as usize;
    if values.len() != n_states as usize || policy.len() != n_states as usize {
        return Err(grid::dp::DpError::Storage);
    }
    values.fill(0.0);
    policy.fill(0);
    let model = Model {
        states: n_states,
        actions: grid::dp::ACTIONS,
        offsets: &storage.offsets[..=sa],
        next: &storage.next[..used],
        prob: &storage.prob[..used],
        reward: &storage.reward[..sa],
    };
    policy_iteration::solve(&model, settings, values, policy)
        .map_err(|_| grid::dp::DpError::Storage)
}
