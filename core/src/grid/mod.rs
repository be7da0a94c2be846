//! Grid Soccer: players on a small grid, ball ownership, tackles and passes.
//!
//! Sources: the Grid Soccer Simulator of Iravanian and Araghi (sinairv/GridSoccerSimulator,
//! MIT; manual "Grid Soccer Simulator 1.0: User's Manual", 2011), whose code is the
//! reference where it disagrees with its manual; and Desai (2015), a 1-v-1 tabular
//! Q-learning study on it. Exact rules and numbers: `reference/grid-soccer.md`.
//!
//! # Parameters
//!
//! | name | `gss` | `paper` | meaning |
//! |---|---|---|---|
//! | `rows` x `cols` | 6 x 8 | 6 x 8 | field in cells, 1-based, row 1 north |
//! | `goal_width` | 2 | 2 | goal rows `(rows - w) / 2 + 1 ..`: rows 3-4 |
//! | `team_size` | 1 (1..=11) | 1 | players per team |
//! | `moves` | Hold + E S W N | Hold + E S W N | `Kings` adds the diagonals |
//! | `passes` | yes (teams) | no | one pass action per teammate, instantaneous |
//! | `pass_distance` | 5 | - | Chebyshev; 0 = whole field |
//! | `ownership` | lottery 4 : 1, coin 0.5 | tackle `p_steal` 0.5 (0.8) | see below |
//! | `step_cap` | 1,000 | 1,000 | a game that reaches it is a draw (truncated) |
//! | `rewards` | +1 / -1 | strategy 3 | per-event reward terms ([`Rewards`]) |
//!
//! # Rules of a cycle ([`rules`])
//!
//! All players act at once. An owner stepping across the goal line inside the goal rows
//! scores immediately (own goals count). Off-field moves are clamped per coordinate.
//! Same-cell conflicts are resolved in index order (two movers: a fair coin; a mover and a
//! stayer: the mover goes back); players may swap cells. Then ownership:
//!
//! | case | `gss` | `paper` |
//! |---|---|---|
//! | owner holds, k challengers step at it | owner keeps 4/(4+k), each challenger 1/(4+k) | a challenger wins with `p_steal` |
//! | owner bumps into a player who stayed | that player gets the ball | it gets the ball with `p_steal` |
//! | owner loses the coin for an empty cell | 4 : 1 lottery with the other claimants | a claimant wins with `p_steal` |
//! | owner pushes against the touch-line | cannot be tackled (quirk kept) | counts as holding |
//! | pass | on a main direction: the nearest player on the segment takes it; otherwise 4 : 1 lottery with players within 1.5 cells of the line | - |
//!
//! After a goal everyone returns home and the conceding team's player nearest the centre
//! has the ball. A game (episode) ends at the first goal (terminated) or at the step cap
//! (truncated, a draw). Who kicks off an episode is the option `kickoff` ([`Kickoff`]):
//! the left team (default), the team that conceded the last goal (GSS and Desai 2015's
//! runs, across resets), or a fair coin.
//!
//! # Home cells
//!
//! Each team's homes are the option `homes` ([`Homes`], per team and per player): GSS's
//! defaults (no `home` command: (1, 1), (2, 1), (3, 1), … column by column), the hand-coded
//! client's (2, 2), (rows − 1, 2), (rows / 2 + 1, 4), the random client's (2, 2), (4, 2),
//! (3, 3), or explicit cells, resolved with GSS's `home` protocol (a refused request keeps
//! the default, a request for a default cell swaps). Each agent of
//! [`crate::policy::grid::Bot`] brings the homes its GSS client sends. The `gss` preset
//! uses GSS's defaults, the `paper` preset the hand-coded set-up (Desai's runs used GSS's
//! clients).
//!
//! Differences from GSS, all deliberate: GSS's default home formula puts uniform number
//! `rows` on row 0, off the field; here it stands on row `rows` ([`Env::homes`]). GSS seeds
//! from the clock; here every run is seeded.
//!
//! # Frames and actions
//!
//! The right team sees the field rotated by 180 degrees, so every player attacks east in
//! its own frame; actions and observations are in the player's own frame. Action indices:
//! 0 Hold, 1 E, 2 S, 3 W, 4 N, (5 NE, 6 SE, 7 SW, 8 NW with `Kings`), then one pass per
//! teammate in uniform-number order.
//!
//! # Text render
//!
//! ```text
//! score 0-0  step 3  ball: L1
//! : . . . . . . . . :
//! : .*1 . . . . . . :      `1`-`9`: left players by uniform number
//! | . . . . . . . . |      `a`-`k`: right players
//! | . . . . . . . . |      `*` before the ball owner
//! : . . . . . . a . :      `|` goal rows, `:` the rest of the goal line
//! : . . . . . . . . :
//! ```

pub mod agents;
pub mod config;
pub mod dp;
pub mod env;
pub mod rules;
pub mod state;
#[cfg(test)]
mod tests;

pub use config::{Config, ConfigError, Homes, Kickoff, MoveSet, Ownership, Preset, Rewards};
pub use env::{Env, Events, Outcome};
pub use rules::{Action, Board, Cell, Dir, Rules, Side};
pub use state::Encoding;
