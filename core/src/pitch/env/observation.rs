//! What the environment shows: the 61-float observation of the seed paper (layout in the
//! [parent module's docs](super), "Agents, actions, observation"), its proven bounds and the
//! text render.

use super::{Env, to_u};
use crate::env::{self, Bounds};
use crate::pitch::physics::{V2, to_f32};
use crate::pitch::{GOAL_HALF_WIDTH, HALF_WIDTH, KEEPER, Owner, Vec2};

/// Observation length.
pub const OBS_LEN: usize = 61;

/// Proven bounds of the observation (GRF units; the ball's z in metres), what
/// [`crate::Env::observation_bounds`] reports:
///
/// - players (0–43): clamped to |x| ≤ 58 m, |y| ≤ 37.37 m ([`physics::PLAYER_MAX`](crate::pitch::physics::PLAYER_MAX)),
///   which [`Env::reset_to`] also enforces on start frames: |x| ≤ 1.067, |y| ≤ 0.448; the
///   absent slots hold −1 (x and y), so y's range is [−1, 0.448];
/// - the ball (44–45): before a step it is in play (|x| ≤ 55.17 m, |y| ≤ 36.17 m) or at the
///   feet of a start frame's holder (≤ 58.93 m, 38.3 m), and a step moves it at most a tenth
///   of the fastest kick, a ground pass between the farthest attackers
///   (7.5 + 0.68 · 138 m = 101.3 m/s): |x| ≤ (58.93 + 10.13) / 54.4 ≤ 1.28,
///   |y| ≤ (38.3 + 10.13) / 83.6 ≤ 0.58;
/// - the ball's height (46): at most the apex of the fastest high pass
///   (vz = 0.424 · (8.2 + 0.42 · 138) m/s = 28.1 m/s: 40.3 m): [0, 41];
/// - the one-hots (47–60): [0, 1].
pub fn observation_bounds(index: usize) -> Bounds {
    match index {
        0..=43 if index.is_multiple_of(2) => Bounds::symmetric(1.067),
        0..=43 => Bounds::new(-1.0, 0.448),
        44 => Bounds::symmetric(1.28),
        45 => Bounds::symmetric(0.58),
        46 => Bounds::new(0.0, 41.0),
        47..OBS_LEN => Bounds::new(0.0, 1.0),
        _ => Bounds::new(f32::NEG_INFINITY, f32::INFINITY),
    }
}

/// Columns of the text render (the whole length and a margin beyond each goal line).
const RENDER_COLS: usize = 63;
/// Rows of the text render (the whole width).
const RENDER_ROWS: usize = 21;
/// Render columns per GRF unit along x (1/30 u per column).
const COLS_PER_UNIT: f32 = 30.0;
/// Render rows per GRF unit along y (0.04 u per row: the 21 rows cover the width,
/// 2 · [`HALF_WIDTH`] = 0.84 u).
const ROWS_PER_UNIT: f32 = 25.0;
/// The render's left edge, GRF units: column 0 starts at x = −LEFT_EDGE, and the 63 columns
/// are centred on the halfway line, so LEFT_EDGE = 63 / (2 · 30) = 1.05 (the goal mouth
/// glyphs sit just beyond the goal lines).
const LEFT_EDGE: f32 = RENDER_COLS as f32 / (2.0 * COLS_PER_UNIT);

/// The (row, column) of the render in which a point (GRF units) is drawn: cells are
/// half-open on their low side (truncation), points off the picture go to its edge.
fn render_cell(u: Vec2) -> (usize, usize) {
    let c = ((u[0] + LEFT_EDGE) * COLS_PER_UNIT) as i32;
    let r = ((u[1] + HALF_WIDTH) * ROWS_PER_UNIT) as i32;
    (
        r.clamp(0, RENDER_ROWS as i32 - 1) as usize,
        c.clamp(0, RENDER_COLS as i32 - 1) as usize,
    )
}

impl Env {
    /// Writes agent `agent`'s observation ([`pitch::env`](super) docs, "Agents, actions, observation") into
    /// `out`, [`OBS_LEN`] floats (the caller has checked the slot).
    pub(super) fn write_observation(&self, agent: usize, out: &mut [f32]) {
        out.fill(-1.0);
        for (i, b) in self.att.iter().enumerate() {
            let u = to_u(b.pos);
            out[2 * i] = u[0];
            out[2 * i + 1] = u[1];
        }
        for (i, b) in self.def.iter().enumerate() {
            let u = to_u(b.pos);
            out[22 + 2 * i] = u[0];
            out[22 + 2 * i + 1] = u[1];
        }
        let u = to_u(self.ball.xy());
        out[44] = u[0];
        out[45] = u[1];
        out[46] = to_f32(self.ball.pos[2]);
        out[47..61].fill(0.0);
        let h = match self.owner {
            Owner::Attacker(_) => 47,
            Owner::Defender(_) => 48,
            Owner::Free => 49,
        };
        out[h] = 1.0;
        out[50 + agent] = 1.0;
    }

    /// Writes the text picture ([`pitch::env`](super) docs, "Digest and render").
    pub fn render_text(&self, w: &mut dyn core::fmt::Write) -> core::fmt::Result {
        const COLS: usize = RENDER_COLS;
        const ROWS: usize = RENDER_ROWS;
        write!(w, "t {} owner ", self.steps)?;
        match self.owner {
            Owner::Free => w.write_str("none")?,
            Owner::Attacker(i) => write!(w, "attacker {i}")?,
            Owner::Defender(i) => write!(w, "defender {i}")?,
        }
        write!(
            w,
            " ball ({:.3}, {:.3}, {:.2})",
            to_u(self.ball.xy())[0],
            to_u(self.ball.xy())[1],
            to_f32(self.ball.pos[2])
        )?;
        if let Some(o) = self.outcome() {
            write!(w, " outcome {}", o.name())?;
        }
        w.write_char('\n')?;
        let mut grid = [[b' '; COLS]; ROWS];
        let cell = |p: V2| render_cell(to_u(p));
        for row in grid.iter_mut() {
            row[COLS / 2] = b':';
        }
        // The goal mouths: the rows of its posts.
        let (top, _) = render_cell([0.0, -GOAL_HALF_WIDTH]);
        let (bottom, _) = render_cell([0.0, GOAL_HALF_WIDTH]);
        for row in grid[top..=bottom].iter_mut() {
            row[0] = b'[';
            row[COLS - 1] = b']';
        }
        for (i, d) in self.def.iter().enumerate() {
            let (r, c) = cell(d.pos);
            grid[r][c] = if i == KEEPER { b'K' } else { b'a' + i as u8 };
        }
        for (i, a) in self.att.iter().enumerate() {
            let (r, c) = cell(a.pos);
            grid[r][c] = b'0' + i as u8;
        }
        let (r, c) = cell(self.ball.xy());
        grid[r][c] = b'o';
        env::write_rows(w, &grid)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_render_grid_spans_the_pitch() {
        assert_eq!(LEFT_EDGE, 1.05);
        // 21 rows of 0.04 u over the width, 63 columns of 1/30 u over 2.1 u.
        assert!((RENDER_ROWS as f32 / ROWS_PER_UNIT - 2.0 * HALF_WIDTH).abs() < 1e-6);
        assert!((RENDER_COLS as f32 / COLS_PER_UNIT - 2.0 * LEFT_EDGE).abs() < 1e-6);
        assert_eq!(render_cell([0.0, 0.0]), (10, 31));
        assert_eq!(render_cell([-1.05, -HALF_WIDTH]), (0, 0));
        assert_eq!(render_cell([2.0, 1.0]), (RENDER_ROWS - 1, RENDER_COLS - 1));
        assert_eq!(render_cell([0.0, -GOAL_HALF_WIDTH]).0, 9);
        assert_eq!(render_cell([0.0, GOAL_HALF_WIDTH]).0, 11);
    }
}
