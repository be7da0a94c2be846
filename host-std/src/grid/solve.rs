//! `soccerlab grid solve`: the dynamic-programming agent for a rule set.

use anyhow::{Result, anyhow};
use serde::{Deserialize, Serialize};
use soccerlab_core::grid::{Config, dp};
use soccerlab_core::learn::policy_iteration::{Report, Settings};
use std::time::{Duration, Instant};

/// Kind tag of DP policy checkpoints.
pub const KIND: [u8; 4] = *b"DPPO";

/// A solved DP policy, as stored on disk.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DpFile {
    /// Rows, columns and goal width the policy was solved for.
    pub field: (u8, u8, u8),
    /// Rule preset name.
    pub preset: String,
    /// Tackle probability, when the preset has one.
    pub tackle_p: Option<f32>,
    /// One action (0 Hold, 1 E, 2 S, 3 W, 4 N) per state.
    pub policy: Vec<u8>,
    /// State values.
    pub values: Vec<f32>,
}

impl DpFile {
    /// Checks the file against the rules `cfg` it is about to play: solved for the same
    /// field and the same ownership rule (a policy solved at tackle_p 0.5 is refused at
    /// 0.8), one action below 5 and one finite value per state.
    pub fn check(&self, cfg: &Config) -> Result<()> {
        use anyhow::bail;
        use soccerlab_core::grid::Ownership;
        if self.field != (cfg.rows, cfg.cols, cfg.goal_width) {
            bail!(
                "solved for a {:?} field (rows, columns, goal width), these rules have {:?}",
                self.field,
                (cfg.rows, cfg.cols, cfg.goal_width)
            );
        }
        let rules_p = match cfg.ownership {
            Ownership::Tackle { p_steal } => Some(p_steal),
            Ownership::Lottery { .. } => None,
        };
        if self.tackle_p != rules_p {
            let show = |p: Option<f32>| {
                p.map_or("the gss lottery".to_string(), |p| format!("tackle_p {p}"))
            };
            bail!(
                "solved for {} ({} rules), these rules have {}; solve it again for them",
                show(self.tackle_p),
                crate::clip(&self.preset),
                show(rules_p)
            );
        }
        let states = dp::states(cfg) as usize;
        if self.policy.len() != states || self.values.len() != states {
            bail!(
                "is corrupt: {} actions and {} values for {states} states",
                self.policy.len(),
                self.values.len()
            );
        }
        if let Some(i) = self.policy.iter().position(|&a| a as u32 >= dp::ACTIONS) {
            bail!(
                "is corrupt: action {} in state {i} (at most 4)",
                self.policy[i]
            );
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            bail!(
                "is corrupt: value {} of state {i} is not finite",
                self.values[i]
            );
        }
        Ok(())
    }
}

/// A solved policy with timings.
pub struct Solved {
    /// Actions per state.
    pub policy: Vec<u8>,
    /// Values per state.
    pub values: Vec<f32>,
    /// Solver report.
    pub report: Report,
    /// Transitions stored.
    pub transitions: usize,
    /// Time to build the model.
    pub build_time: Duration,
    /// Time to solve it.
    pub solve_time: Duration,
}

/// Builds the model of `cfg` and solves it (GSS DP client settings: gamma 0.9, theta 1e-4).
pub fn solve(cfg: &Config) -> Result<Solved> {
    crate::limits::dp_states(dp::states(cfg) as u64, cfg.rows, cfg.cols)?;
    let states = dp::states(cfg) as usize;
    let sa = states * dp::ACTIONS as usize;
    let cap = dp::max_transitions(cfg);
    let mut offsets = vec![0u32; sa + 1];
    let mut next = vec![0u32; cap];
    let mut prob = vec![0f32; cap];
    let mut reward = vec![0f32; sa];
    let mut storage = dp::ModelStorage {
        offsets: &mut offsets,
        next: &mut next,
        prob: &mut prob,
        reward: &mut reward,
    };
    let t0 = Instant::now();
    let transitions = dp::build_model(cfg, &mut storage).map_err(|e| anyhow!("{e}"))?;
    let build_time = t0.elapsed();
    let mut values = vec![0f32; states];
    let mut policy = vec![0u8; states];
    let t1 = Instant::now();
    let report = soccerlab_core::train::grid_dp::solve(
        cfg,
        &mut storage,
        Settings::GSS,
        &mut values,
        &mut policy,
    )
    .map_err(|e| anyhow!("{e}"))?;
    // `grid_dp::solve` rebuilt the model; count the solve proper from the second clock.
    let solve_time = t1.elapsed().saturating_sub(build_time);
    Ok(Solved {
        policy,
        values,
        report,
        transitions,
        build_time,
        solve_time,
    })
}
