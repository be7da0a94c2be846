//! Grid Soccer policies: GSS's hand-coded agent, a dynamic-programming policy and the greedy
//! policy of a learned Q-table, each acting for any player of a [`grid::Env`] in that
//! player's own frame from the full board (GSS's default `VisibleRadius` 0 shows
//! everything). Random play is [`super::Uniform`].
//!
//! Each agent also brings the home cells its GSS client sends before kick-off
//! ([`Bot::homes`]; `reference/grid-soccer.md` §1, §9): the hand-coded client its own three,
//! the random client (2, 2), (4, 2), (3, 3); agents that send none keep GSS's defaults.

use super::{Policy, Uniform};
use crate::grid::{self, Homes, dp, state::Encoding};
use crate::rng::Rng;

/// GSS's hand-coded agent (`HandCodedClient.cs`, aggressive mode; [`grid::agents::hand_coded`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HandCoded;

impl Policy<grid::Env> for HandCoded {
    #[inline]
    fn act(&mut self, env: &grid::Env, agent: usize) -> u32 {
        grid::agents::hand_coded(env, agent).index(env.config())
    }
}

/// A deterministic policy over the 1-v-1 states of [`grid::dp`]: one action index per
/// state, as [`crate::train::grid_dp::solve`] produces. A state past the table's end holds
/// (action 0).
#[derive(Clone, Copy, Debug)]
pub struct Dp<'a>(pub &'a [u8]);

impl Policy<grid::Env> for Dp<'_> {
    #[inline]
    fn act(&mut self, env: &grid::Env, agent: usize) -> u32 {
        let s = dp::state_index(env, agent);
        self.0.get(s as usize).copied().unwrap_or(0) as u32
    }
}

/// The greedy policy of a Q-table learned under an encoding: the first column of highest
/// value, played as the environment action the column stands for.
#[derive(Clone, Copy, Debug)]
pub struct GreedyQ<'a> {
    /// Q-values, `states x actions.len()`, row-major.
    pub values: &'a [f32],
    /// The state encoding the table was learned with.
    pub encoding: Encoding,
    /// The environment action index of each column.
    pub actions: &'a [u32],
}

impl Policy<grid::Env> for GreedyQ<'_> {
    fn act(&mut self, env: &grid::Env, agent: usize) -> u32 {
        let s = self.encoding.encode(env, agent) as usize;
        let a = self.actions.len();
        let Some(row) = self.values.get(s * a..(s + 1) * a) else {
            return 0;
        };
        let mut best = 0;
        for (i, &v) in row.iter().enumerate() {
            if v > row[best] {
                best = i;
            }
        }
        self.actions.get(best).copied().unwrap_or(0)
    }
}

/// Any of Grid Soccer's agents, chosen at run time (a host's `--left hc`, a fixture's actor).
#[derive(Clone, Debug)]
pub enum Bot<'a> {
    /// Uniformly random actions (GSS `RandomClient`, `-rnd`).
    Random(Uniform),
    /// GSS's hand-coded agent.
    HandCoded,
    /// A DP policy.
    Dp(Dp<'a>),
    /// A greedy Q-table.
    Greedy(GreedyQ<'a>),
}

impl Bot<'_> {
    /// The random agent.
    pub const fn random() -> Bot<'static> {
        Bot::Random(Uniform::new())
    }

    /// The home cells this agent's GSS client sends (module docs); `None` for agents that
    /// send none and keep the rules' homes (a DP or Q-table policy was learned on them).
    pub const fn homes(&self) -> Option<Homes> {
        match self {
            Bot::Random(_) => Some(Homes::RandomClient),
            Bot::HandCoded => Some(Homes::HandCoded),
            Bot::Dp(_) | Bot::Greedy(_) => None,
        }
    }
}

impl Policy<grid::Env> for Bot<'_> {
    #[inline]
    fn act(&mut self, env: &grid::Env, agent: usize) -> u32 {
        match self {
            Bot::Random(p) => p.act(env, agent),
            Bot::HandCoded => HandCoded.act(env, agent),
            Bot::Dp(p) => p.act(env, agent),
            Bot::Greedy(p) => p.act(env, agent),
        }
    }

    fn reset(&mut self, rng: Rng) {
        if let Bot::Random(p) = self {
            Policy::<grid::Env>::reset(p, rng);
        }
    }

    fn rng(&self) -> Option<&Rng> {
        match self {
            Bot::Random(p) => Policy::<grid::Env>::rng(p),
            _ => None,
        }
    }
}
