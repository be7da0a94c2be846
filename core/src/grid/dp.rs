//! The dynamic-programming agent: policy iteration over the 1-v-1 state space against a
//! modelled opponent (GSS `DPClient.cs`).
//!
//! Unlike the shipped DP client, whose transition model is written by hand (and differs from
//! the simulator: it models 0.4 / 0.4 / 0.1 / 0.1 where the simulator plays 0.5 / 0.4 / 0.1,
//! and its no-conflict branch sets `OppRow = newMyRow`, a typo; `reference/grid-soccer.md`
//! §10), the model here is derived from the environment's own rules: every state, every
//! pair of actions and every branch of chance is played through [`Rules::resolve`] with an
//! enumerating [`Chance`] that walks all coin and lottery outcomes with their exact
//! probabilities. Whatever the rule set (`gss`, `paper` with any tackle probability), the
//! DP agent plans against the game it actually plays.
//!
//! | parameter | value | source |
//! |---|---|---|
//! | state | (my cell, opponent's cell, I own the ball), own frame | `State.cs` |
//! | actions | Hold, E, S, W, N | `DPClient.cs` |
//! | opponent model | uniformly random over its 5 actions | `DPClient.cs` |
//! | rewards | goal +1, concede -1, gain ball +0.01, lose ball -0.01, every move -0.01 (a wall move too) | `Rewards.cs` |
//! | gamma, theta | 0.9, 1e-4 | `DPClient.cs` |
//!
//! A goal ends the game, so goal transitions are terminal (value 0 after their reward).
//!
//! This module builds the model into caller storage in the layout of
//! [`crate::learn::policy_iteration::Model`]; [`crate::train::grid_dp`] solves it.

use super::config::{Config, MoveSet};
use super::env::{Env, Events};
use super::rules::{Action, Board, Cell, Chance, MAX_PLAYERS, Rules};

/// Actions of the DP agent and of its modelled opponent: Hold, E, S, W, N.
pub const ACTIONS: u32 = 5;

/// Number of states on a field: `(rows cols)^2 x 2`.
pub const fn states(cfg: &Config) -> u32 {
    let cells = cfg.rows as u32 * cfg.cols as u32;
    cells * cells * 2
}

/// Upper bound on the stored transitions of a field's model.
pub const fn max_transitions(cfg: &Config) -> usize {
    // Per (state, action): 5 opponent actions, each with at most 4 chance branches (a coin,
    // then a lottery or a tackle), before merging equal next states.
    states(cfg) as usize * ACTIONS as usize * 20
}

/// The state index of player `agent` (own frame): `((me * cells + them) * 2 + own)`.
pub fn state_index(game: &Env, agent: usize) -> u32 {
    let cols = game.config().cols as u32;
    let cells = game.config().rows as u32 * cols;
    let cell = |c: Cell| (c.row as u32 - 1) * cols + c.col as u32 - 1;
    let me = cell(game.cell_seen_by(agent, agent));
    let them = cell(game.cell_seen_by(agent, 1 - (agent & 1)));
    let own = (game.board().owner as usize == agent) as u32;
    (me * cells + them) * 2 + own
}

/// Walks every branch of chance of one cycle, depth first, recording each branch's
/// probability. Run the cycle, read [`Enumerator::probability`], then [`Enumerator::advance`]
/// until it returns false.
#[derive(Debug)]
pub struct Enumerator {
    choices: [u8; 32],
    arity: [u8; 32],
    len: usize,
    cursor: usize,
    prob: f32,
    overflow: bool,
}

impl Default for Enumerator {
    fn default() -> Self {
        Self::new()
    }
}

impl Enumerator {
    /// At the first branch.
    pub const fn new() -> Self {
        Enumerator {
            choices: [0; 32],
            arity: [0; 32],
            len: 0,
            cursor: 0,
            prob: 1.0,
            overflow: false,
        }
    }

    /// Prepares the next run of the same cycle (call before every run).
    pub fn rewind(&mut self) {
        self.cursor = 0;
        self.prob = 1.0;
    }

    /// The probability of the branch just run.
    pub fn probability(&self) -> f32 {
        self.prob
    }

    /// Whether a cycle made more decisions than the enumerator holds (never on 1 v 1).
    pub fn overflowed(&self) -> bool {
        self.overflow
    }

    /// Moves to the next branch; false when all were visited.
    pub fn advance(&mut self) -> bool {
        self.len = self.cursor;
        while self.len > 0 {
            let i = self.len - 1;
            if self.choices[i] + 1 < self.arity[i] {
                self.choices[i] += 1;
                return true;
            }
            self.len -= 1;
        }
        false
    }

    fn choose(&mut self, arity: usize) -> usize {
        if self.cursor >= self.choices.len() {
            self.overflow = true;
            return 0;
        }
        if self.cursor == self.len {
            self.choices[self.len] = 0;
            self.arity[self.len] = arity as u8;
            self.len += 1;
        }
        let c = self.choices[self.cursor] as usize;
        self.cursor += 1;
        c
    }
}

impl Chance for Enumerator {
    fn coin(&mut self) -> bool {
        let c = self.choose(2);
        self.prob *= 0.5;
        c == 0
    }

    fn pick(&mut self, weights: &[u32]) -> usize {
        let total: u32 = weights.iter().sum();
        let c = self.choose(weights.len());
        self.prob *= weights[c] as f32 / total as f32;
        c
    }

    fn bernoulli(&mut self, p: f32) -> bool {
        let c = self.choose(2);
        self.prob *= if c == 0 { p } else { 1.0 - p };
        c == 0
    }
}

/// Caller storage for a model (sizes from [`states`] and [`max_transitions`]).
#[derive(Debug)]
pub struct ModelStorage<'a> {
    /// `states * ACTIONS + 1` offsets.
    pub offsets: &'a mut [u32],
    /// Up to `max_transitions` next states.
    pub next: &'a mut [u32],
    /// Their probabilities.
    pub prob: &'a mut [f32],
    /// `states * ACTIONS` expected rewards.
    pub reward: &'a mut [f32],
}

/// Why a model could not be built.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DpError {
    /// The DP agent plays 1 v 1 only.
    NotOneVersusOne,
    /// The DP agent needs the Hold + compass action set.
    MoveSet,
    /// A storage slice is too short.
    Storage,
}

impl core::fmt::Display for DpError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            DpError::NotOneVersusOne => "the dynamic-programming agent plays 1 v 1 only",
            DpError::MoveSet => {
                "the dynamic-programming agent needs the compass move set (hold, E, S, W, N)"
            }
            DpError::Storage => "model storage too small",
        })
    }
}

/// The DP client's reward for player 0 from one resolved cycle.
fn reward(board: &Board, res: &super::rules::Resolution, my_action: Action) -> f32 {
    let e = Events::of(board, res, 0);
    if e.scored {
        return 1.0;
    }
    if e.conceded {
        return -1.0;
    }
    let mut r = 0.0f32;
    if matches!(my_action, Action::Move(_)) {
        r -= 0.01;
    }
    if e.gained {
        r += 0.01;
    }
    if e.lost {
        r -= 0.01;
    }
    r
}

/// Builds the transition model of the DP agent (player 0, left) against a uniformly random
/// opponent, under the rules of `cfg`. Returns the number of stored transitions.
pub fn build_model(cfg: &Config, storage: &mut ModelStorage<'_>) -> Result<usize, DpError> {
    if cfg.team_size != 1 {
        return Err(DpError::NotOneVersusOne);
    }
    if cfg.moves != MoveSet::Compass {
        return Err(DpError::MoveSet);
    }
    let rules = Rules::new(*cfg);
    let n_states = states(cfg);
    let sa = (n_states * ACTIONS) as usize;
    if storage.offsets.len() < sa + 1 || storage.reward.len() < sa {
        return Err(DpError::Storage);
    }
    let cols = cfg.cols as i8;
    let cells = cfg.rows as u32 * cfg.cols as u32;
    let cell_of = |k: u32| Cell::new((k / cols as u32) as i8 + 1, (k % cols as u32) as i8 + 1);
    let index_of = |c: Cell| (c.row as u32 - 1) * cols as u32 + c.col as u32 - 1;
    let mut used = 0usize;
    for s in 0..n_states {
        let own = s % 2;
        let them = (s / 2) % cells;
        let me = s / 2 / cells;
        for a in 0..ACTIONS {
            let sa_index = (s * ACTIONS + a) as usize;
            storage.offsets[sa_index] = used as u32;
            storage.reward[sa_index] = 0.0;
            if me == them {
                // Two players never share a cell: unreachable, left empty.
                continue;
            }
            let mut pos = [Cell::default(); MAX_PLAYERS];
            pos[0] = cell_of(me);
            pos[1] = cell_of(them);
            let board = Board {
                pos,
                owner: if own == 1 { 0 } else { 1 },
                team_size: 1,
            };
            let my_action = Action::from_index(a, cfg).unwrap_or(Action::Hold);
            let start = used;
            let mut expected = 0.0f32;
            for b in 0..ACTIONS {
                // The opponent's action is in its own (rotated) frame.
                let their_action = Action::from_index(b, cfg)
                    .unwrap_or(Action::Hold)
                    .mirrored();
                let actions = [my_action, their_action];
                let mut e = Enumerator::new();
                loop {
                    e.rewind();
                    let res = rules.resolve(&board, &actions, &mut e);
                    let p = e.probability() / ACTIONS as f32;
                    if p > 0.0 {
                        expected += p * reward(&board, &res, my_action);
                        if res.goal_against.is_none() {
                            let nb = res.board;
                            let next = (index_of(nb.pos[0]) * cells + index_of(nb.pos[1])) * 2
                                + (nb.owner == 0) as u32;
                            match (start..used).find(|&k| storage.next[k] == next) {
                                Some(k) => storage.prob[k] += p,
                                None => {
                                    if used >= storage.next.len() || used >= storage.prob.len() {
                                        return Err(DpError::Storage);
                                    }
                                    storage.next[used] = next;
                                    storage.prob[used] = p;
                                    used += 1;
                                }
                            }
                        }
                    }
                    if !e.advance() {
                        break;
                    }
                }
            }
            storage.reward[sa_index] = expected;
        }
    }
    storage.offsets[sa] = used as u32;
    Ok(used)
}
