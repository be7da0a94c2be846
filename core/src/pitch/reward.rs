//! The basic (task) reward of the seed paper (`reference/pitch-irl.md` §7): shot (weighted by
//! a 5 × 8 half-court shot-rate grid), goal, conceded, gain, lost, receive, block, offside,
//! plus an optional out-of-play term.
//!
//! The paper's magnitudes are not published; the default weights follow Fujii et al.'s
//! scale (goal +10, concede −10, gain +1, lost −1, shot +1) and set the rest:
//!
//! | term | event | default |
//! |---|---|---|
//! | `shot` | the carrier shoots; × `grid[row][col]` of the shooter's cell (0 from the own half) | 1 |
//! | `goal` | the ball crosses the attacked goal line between the posts, under the bar | 10 |
//! | `conceded` | the ball crosses the attackers' own goal line between the posts (an own goal: the defence never attacks) | −10 |
//! | `gain` | an attacker controls a loose ball last touched by a defender | 1 |
//! | `lost` | a defender takes the ball (tackle, interception, keeper save) | −1 |
//! | `receive` | an attacker controls a teammate's pass | 0.1 |
//! | `block` | a shot is stopped by a defender (deflection or keeper save) | −0.5 |
//! | `offside` | a pass is controlled by an attacker flagged offside when it was played | −1 |
//! | `out` | the ball leaves the pitch (not a goal) | −1 |
//!
//! **Grid**: the half-court grid of [`super::grid`] (row `i` covers GRF x ∈ [0.2·i, 0.2·(i+1)),
//! column `j` covers y ∈ [−0.42 + 0.105·j, −0.42 + 0.105·(j+1)); a shot exactly on a line
//! counts in the cell above it, shots beyond the goal line or the touchlines in the edge
//! cells, shots from the own half weigh 0: [`super::grid::cell`]). The default is uniform 1.0
//! (the shot term is then its weight); a grid of real shot shares comes from data.
//!
//! **Credit**: [`Credit::Team`] (default) pays every term to all four attackers;
//! [`Credit::Actor`] pays `shot`, `receive`, `gain`, `offside` and `lost` to the attacker
//! responsible (the shooter, the receiver, the player who lost or last played the ball) and
//! the rest to the whole team.

use crate::pitch::grid;
use crate::pitch::{ATTACKERS, Vec2};

/// The weight of each term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Weights {
    /// Shot (times the grid cell).
    pub shot: f32,
    /// Goal scored.
    pub goal: f32,
    /// Goal conceded.
    pub conceded: f32,
    /// Ball gained.
    pub gain: f32,
    /// Ball lost.
    pub lost: f32,
    /// Pass received.
    pub receive: f32,
    /// Shot blocked.
    pub block: f32,
    /// Offside.
    pub offside: f32,
    /// Ball out of play.
    pub out: f32,
}

impl Weights {
    /// The defaults of the module table.
    pub const DEFAULT: Weights = Weights {
        shot: 1.0,
        goal: 10.0,
        conceded: -10.0,
        gain: 1.0,
        lost: -1.0,
        receive: 0.1,
        block: -0.5,
        offside: -1.0,
        out: -1.0,
    };

    fn all(&self) -> [f32; 9] {
        [
            self.shot,
            self.goal,
            self.conceded,
            self.gain,
            self.lost,
            self.receive,
            self.block,
            self.offside,
            self.out,
        ]
    }
}

/// Who is paid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Credit {
    /// Every attacker gets every term.
    Team,
    /// Individual terms go to the responsible attacker (module docs).
    Actor,
}

/// Rows of the shot-rate grid (along x): [`grid::ROWS`].
pub const GRID_ROWS: usize = grid::ROWS;
/// Columns of the shot-rate grid (along y): [`grid::COLS`].
pub const GRID_COLS: usize = grid::COLS;

/// The reward configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RewardConfig {
    /// Term weights.
    pub weights: Weights,
    /// Shot-rate grid, `[row along x][column along y]`.
    pub grid: [[f32; GRID_COLS]; GRID_ROWS],
    /// Credit assignment.
    pub credit: Credit,
}

impl RewardConfig {
    /// Default weights, uniform grid, team credit.
    pub const DEFAULT: RewardConfig = RewardConfig {
        weights: Weights::DEFAULT,
        grid: [[1.0; GRID_COLS]; GRID_ROWS],
        credit: Credit::Team,
    };

    /// Every weight and grid value must be finite.
    pub fn is_finite(&self) -> bool {
        self.weights.all().iter().all(|w| w.is_finite())
            && self.grid.iter().flatten().all(|g| g.is_finite())
    }

    /// The grid weight of a shot from GRF position `p` ([`grid::cell`]; 0 from the own half).
    pub fn shot_weight(&self, p: Vec2) -> f32 {
        match grid::cell(p) {
            Some((r, c)) => self.grid[r][c],
            None => 0.0,
        }
    }
}

/// What happened in one step (who, for the individual terms).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Events {
    /// The shooter and the grid weight of its cell.
    pub shot: Option<(u8, f32)>,
    /// A goal.
    pub goal: bool,
    /// An own goal.
    pub conceded: bool,
    /// The attacker who gained a loose ball.
    pub gain: Option<u8>,
    /// The attacker who lost the ball (or last played it).
    pub lost: Option<u8>,
    /// The receiver of a pass.
    pub receive: Option<u8>,
    /// A shot was blocked or saved.
    pub block: bool,
    /// The offside receiver.
    pub offside: Option<u8>,
    /// The ball went out of play.
    pub out: bool,
}

impl Events {
    /// A bit mask of the events (digest, fixtures): shot 1, goal 2, conceded 4, gain 8,
    /// lost 16, receive 32, block 64, offside 128, out 256.
    pub fn bits(&self) -> u16 {
        (self.shot.is_some() as u16)
            | (self.goal as u16) << 1
            | (self.conceded as u16) << 2
            | (self.gain.is_some() as u16) << 3
            | (self.lost.is_some() as u16) << 4
            | (self.receive.is_some() as u16) << 5
            | (self.block as u16) << 6
            | (self.offside.is_some() as u16) << 7
            | (self.out as u16) << 8
    }
}

/// Writes each attacker's reward for the events of a step, terms summed in the module
/// table's order.
pub fn rewards(cfg: &RewardConfig, ev: &Events, out: &mut [f32; ATTACKERS]) {
    let w = &cfg.weights;
    let mut team = 0.0f32;
    let mut own = [0.0f32; ATTACKERS];
    let actor = cfg.credit == Credit::Actor;
    let mut pay = |who: Option<u8>, v: f32, team: &mut f32| match who {
        Some(i) if actor => own[i as usize % ATTACKERS] += v,
        Some(_) => *team += v,
        None => {}
    };
    if let Some((i, g)) = ev.shot {
        pay(Some(i), w.shot * g, &mut team);
    }
    if ev.goal {
        team += w.goal;
    }
    if ev.conceded {
        team += w.conceded;
    }
    pay(ev.gain, w.gain, &mut team);
    pay(ev.lost, w.lost, &mut team);
    pay(ev.receive, w.receive, &mut team);
    if ev.block {
        team += w.block;
    }
    pay(ev.offside, w.offside, &mut team);
    if ev.out {
        team += w.out;
    }
    for (o, x) in out.iter_mut().zip(own) {
        *o = team + x;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shot_weights_are_the_grid_cells_and_zero_from_the_own_half() {
        let mut cfg = RewardConfig::DEFAULT;
        for (r, row) in cfg.grid.iter_mut().enumerate() {
            for (c, g) in row.iter_mut().enumerate() {
                *g = (1 + 10 * r + c) as f32;
            }
        }
        assert_eq!(cfg.shot_weight([0.0, -0.42]), 1.0);
        assert_eq!(
            cfg.shot_weight([0.2, -0.315]),
            12.0,
            "on the lines: the cell above"
        );
        assert_eq!(cfg.shot_weight([0.99, 0.419]), 48.0);
        assert_eq!(cfg.shot_weight([1.01, 0.0]), 45.0);
        assert_eq!(cfg.shot_weight([0.5, 0.0]), 25.0);
        assert_eq!(cfg.shot_weight([-0.1, 0.0]), 0.0);
        assert_eq!(cfg.shot_weight([f32::NAN, 0.0]), 0.0);
    }

    #[test]
    fn actor_credit_pays_the_shooter_only() {
        let mut cfg = RewardConfig::DEFAULT;
        cfg.credit = Credit::Actor;
        let ev = Events {
            shot: Some((2, 0.5)),
            goal: true,
            ..Events::default()
        };
        let mut r = [0.0; 4];
        rewards(&cfg, &ev, &mut r);
        assert_eq!(r, [10.0, 10.0, 10.5, 10.0]);
        cfg.credit = Credit::Team;
        rewards(&cfg, &ev, &mut r);
        assert_eq!(r, [10.5; 4]);
    }
}
