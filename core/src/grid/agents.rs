//! GSS's hand-coded agent (`HandCodedClient.cs`, default aggressive mode `-off`): its rules
//! as a function of the board, for one player in that player's own frame (attacking east),
//! from the full board (GSS's default `VisibleRadius` 0 shows everything). As a policy that
//! can sit in any seat: [`crate::policy::grid::HandCoded`].

use super::env::Env;
use super::rules::{Action, Cell, Dir, Side};

/// GSS `GetMovementDirection`: vertical when `|dr| >= |dc|`, else horizontal; Hold when there.
pub fn toward(from: Cell, to: Cell) -> Action {
    let dr = to.row - from.row;
    let dc = to.col - from.col;
    if dr == 0 && dc == 0 {
        Action::Hold
    } else if dr.abs() >= dc.abs() {
        Action::Move(if dr > 0 { Dir::S } else { Dir::N })
    } else {
        Action::Move(if dc > 0 { Dir::E } else { Dir::W })
    }
}

/// The hand-coded agent (GSS `HandCodedClient.cs`, aggressive mode):
///
/// 1. owning the ball: on the last column inside the goal rows, step east (score); else pass
///    to the teammate within pass distance nearest the goal centre if it is nearer than me;
///    else dribble toward the goal centre;
/// 2. a teammate owns it: move toward the opponent nearest the ball (screening);
/// 3. otherwise: if a teammate is nearer the ball, run toward the opponent goal centre; else
///    chase the ball (exactly one chaser per team).
pub fn hand_coded(game: &Env, agent: usize) -> Action {
    let rules = game.rules();
    let cfg = game.config();
    let board = game.board();
    let n = board.team_size as usize;
    let side = board.side(agent);
    let me = game.cell_seen_by(agent, agent);
    let (team, opponents) = if side == Side::Left {
        (0..n, n..2 * n)
    } else {
        (n..2 * n, 0..n)
    };
    // Goal rows in this player's frame (rotated for the right team).
    let (lo, hi) = match side {
        Side::Left => (rules.goal_lo, rules.goal_hi),
        Side::Right => (
            cfg.rows as i8 - rules.goal_hi + 1,
            cfg.rows as i8 - rules.goal_lo + 1,
        ),
    };
    let goal = Cell::new((lo + hi) / 2, cfg.cols as i8);
    let owner = board.owner as usize;
    let ball = game.cell_seen_by(agent, owner);

    if owner == agent {
        if me.col == cfg.cols as i8 && lo <= me.row && me.row <= hi {
            return Action::Move(Dir::E);
        }
        if cfg.pass_count() > 0 {
            let mut best: Option<(usize, i32)> = None;
            let mut k = 0u8;
            for t in team.clone() {
                if t == agent {
                    continue;
                }
                let c = game.cell_seen_by(agent, t);
                if c.chebyshev(me) <= rules.pass_distance {
                    let d = c.dist2(goal);
                    if best.is_none_or(|(_, bd)| d < bd) {
                        best = Some((k as usize, d));
                    }
                }
                k += 1;
            }
            if let Some((slot, d)) = best
                && d < me.dist2(goal)
            {
                return Action::Pass(slot as u8);
            }
        }
        return toward(me, goal);
    }
    if board.side(owner) == side {
        let mut target: Option<(Cell, i32)> = None;
        for o in opponents {
            let c = game.cell_seen_by(agent, o);
            let d = c.dist2(ball);
            if target.is_none_or(|(_, bd)| d < bd) {
                target = Some((c, d));
            }
        }
        return match target {
            Some((c, _)) => toward(me, c),
            None => Action::Hold,
        };
    }
    let my_d = me.dist2(ball);
    let teammate_nearer = team
        .filter(|&t| t != agent)
        .any(|t| game.cell_seen_by(agent, t).dist2(ball) < my_d);
    if teammate_nearer {
        toward(me, goal)
    } else {
        toward(me, ball)
    }
}
