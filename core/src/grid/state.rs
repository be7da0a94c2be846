//! Tabular state encodings of a 1-v-1 game, from one player's point of view (own frame).
//!
//! Desai (2015) learns on "relative positions with respect to the agent plus ball
//! ownership" and compares against absolute positions, without giving the exact encoding.
//! The encodings here:
//!
//! - [`Encoding::Absolute`]: my cell, the opponent's cell, whether I own the ball:
//!   `(rows cols)^2 x 2` states (4,608 on 6 x 8).
//! - [`Encoding::Relative`]: the opponent's offset from me, each coordinate clipped to
//!   `+-window`; where the goal mouth is from me (above, level, below); my distance in
//!   columns to the goal line I attack; whether I own the ball:
//!   `(2w+1)^2 x 3 x cols x 2` states (1,200 on 6 x 8 with the default window 2).
//!   Far-away opponents share states, and so do all rows on one side of the goal mouth:
//!   experience in one place transfers to every place with the same local picture.
//!
//! The column distance is kept exact on purpose: clipped to the window (450 states) the
//! learner cannot tell its own goal line from mid-field, and with strategy 3 (no penalty
//! for conceding, -1 per step of a lost chase) it learns to end games by own goals.

use super::env::Env;
use super::rules::Side;

/// A state encoding.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Encoding {
    /// Exact positions.
    Absolute,
    /// Positions relative to the agent, clipped to a window.
    Relative {
        /// Clip radius in cells (default 2).
        window: u8,
    },
}

impl Encoding {
    /// The relative encoding with its default window.
    pub const RELATIVE: Encoding = Encoding::Relative { window: 2 };

    /// Number of states on a field.
    pub const fn states(self, rows: u8, cols: u8) -> u32 {
        match self {
            Encoding::Absolute => {
                let cells = rows as u32 * cols as u32;
                cells * cells * 2
            }
            Encoding::Relative { window } => {
                let w = 2 * window as u32 + 1;
                w * w * 3 * cols as u32 * 2
            }
        }
    }

    /// The state of player `agent` (1-v-1 games only: the opponent is the other player).
    #[inline]
    pub fn encode(self, game: &Env, agent: usize) -> u32 {
        let cfg = game.config();
        let (rows, cols) = (cfg.rows as i32, cfg.cols as i32);
        let other = 1 - (agent & 1);
        let me = game.cell_seen_by(agent, agent);
        let them = game.cell_seen_by(agent, other);
        let own = (game.board().owner as usize == agent) as u32;
        match self {
            Encoding::Absolute => {
                let cells = (rows * cols) as u32;
                let m = ((me.row as i32 - 1) * cols + me.col as i32 - 1) as u32;
                let o = ((them.row as i32 - 1) * cols + them.col as i32 - 1) as u32;
                (m * cells + o) * 2 + own
            }
            Encoding::Relative { window } => {
                let w = window as i32;
                let span = (2 * w + 1) as u32;
                let dr = ((them.row - me.row) as i32).clamp(-w, w) + w;
                let dc = ((them.col - me.col) as i32).clamp(-w, w) + w;
                let rules = game.rules();
                let (lo, hi) = match game.board().side(agent) {
                    Side::Left => (rules.goal_lo as i32, rules.goal_hi as i32),
                    Side::Right => (
                        rows - rules.goal_hi as i32 + 1,
                        rows - rules.goal_lo as i32 + 1,
                    ),
                };
                let r = me.row as i32;
                // 0: the mouth is above me, 1: I am level with it, 2: it is below me.
                let g = if r < lo {
                    2
                } else if r > hi {
                    0
                } else {
                    1
                };
                let to_line = (cols - me.col as i32) as u32;
                (((dr as u32 * span + dc as u32) * 3 + g) * cols as u32 + to_line) * 2 + own
            }
        }
    }
}
