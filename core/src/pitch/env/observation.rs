//! What the environment shows: the 61-float observation of the seed paper (layout in the
//! [parent module's docs](super), "Agents, actions, observation"), its proven bounds and the
//! text render.

use super::{Env, to_u};
use crate::env::{self, Bounds};
use crate::pitch::physics::{V2, to_f32};
use crate::pitch::{KEEPER, Owner};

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
        const COLS: usize = 63;
        const ROWS: usize = 21;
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
        if let Some(o) = self.outcome {
            write!(w, " outcome {}", o.name())?;
        }
        w.write_char('\n')?;
        let mut grid = [[b' '; COLS]; ROWS];
        let cell = |p: V2| -> (usize, usize) {
            let u = to_u(p);
            let c = ((u[0] + 1.05) * 30.0) as i32;
            let r = ((u[1] + 0.42) * 25.0) as i32;
            (
                r.clamp(0, ROWS as i32 - 1) as usize,
                c.clamp(0, COLS as i32 - 1) as usize,
            )
        };
        for row in grid.iter_mut() {
            row[COLS / 2] = b':';
        }
        for row in grid[9..=11].iter_mut() {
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
