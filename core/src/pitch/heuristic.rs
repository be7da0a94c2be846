//! A scripted attacking policy: the baseline between random actions and learned ones, for
//! rollouts and tests (not from the seed paper; a plain rule set, written to be read).
//!
//! - **The carrier** shoots from inside [`SHOOTING_RANGE`] of the goal centre and within
//!   [`SHOOTING_WIDTH`] of the centre line; while wider he cuts inside towards the penalty
//!   spot; under pressure (a defender within [`PRESSED`]) with a
//!   team-mate nearer the goal, he passes short (the environment picks the team-mate best
//!   aligned with his run, which points at the goal); otherwise he dribbles at the goal.
//! - **The nearest other attacker to a loose ball** runs to it.
//! - **Everyone else** runs to a support spot [`SUPPORT_AHEAD`] ahead of the ball in his
//!   own lane, no deeper than the penalty spot, and stands there.
//!
//! From the default start it scores 78 of 200 episodes where uniformly random actions score
//! 11 (the test below asserts at least twice random's, and at least 20).
//!
//! Directions are the nearest of the 8 (sectors of 45°). Deterministic: no randomness, only
//! comparisons of fixed-point values from the environment's state.

use super::env::Env;
use super::physics::{GOAL_LINE_X, V2, dist2, sub};
use super::{ATTACKERS, Action, Owner};
use crate::math::Fx;

/// The carrier shoots from within this distance of the goal centre, m.
pub const SHOOTING_RANGE: Fx = Fx::const_from_int(20);
/// ... and within this distance of the centre line, m.
pub const SHOOTING_WIDTH: Fx = Fx::const_from_int(10);
/// A defender this close to the carrier makes him look for a pass, m.
pub const PRESSED: Fx = Fx::lit("1.0");
/// Support runners aim this far ahead of the ball, m.
pub const SUPPORT_AHEAD: Fx = Fx::const_from_int(8);
/// ... but no deeper than the penalty spot, x in metres.
pub const SUPPORT_MAX_X: Fx = Fx::const_from_int(44);

const GOAL: V2 = [GOAL_LINE_X, Fx::ZERO];
const PENALTY_SPOT: V2 = [Fx::const_from_int(44), Fx::ZERO];

/// The nearest of the 8 directions to `d` (`Idle` for a zero vector). y grows downwards:
/// `Top` is −y.
pub fn direction(d: V2) -> Action {
    let (x, y) = (d[0], d[1]);
    let (ax, ay) = (x.abs(), y.abs());
    if ax == Fx::ZERO && ay == Fx::ZERO {
        return Action::Idle;
    }
    // tan 22.5° ≈ 0.4142: inside that cone of an axis, move along the axis.
    let t = Fx::lit("0.41421356");
    if ay <= ax * t {
        return if x > Fx::ZERO {
            Action::Right
        } else {
            Action::Left
        };
    }
    if ax <= ay * t {
        return if y > Fx::ZERO {
            Action::Bottom
        } else {
            Action::Top
        };
    }
    match (x > Fx::ZERO, y > Fx::ZERO) {
        (true, true) => Action::BottomRight,
        (true, false) => Action::TopRight,
        (false, true) => Action::BottomLeft,
        (false, false) => Action::TopLeft,
    }
}

/// The heuristic's action for attacker `agent` (0..4) in `env`'s current state.
pub fn act(env: &Env, agent: usize) -> Action {
    let att = env.attackers();
    let me = att[agent].pos;
    let ball = env.ball().xy();
    match env.owner() {
        Owner::Attacker(c) if c as usize == agent => {
            let g2 = dist2(me, GOAL);
            if g2 <= SHOOTING_RANGE * SHOOTING_RANGE && me[1].abs() <= SHOOTING_WIDTH {
                return Action::Shot;
            }
            let pressed = env
                .defenders()
                .iter()
                .any(|d| dist2(d.pos, me) <= PRESSED * PRESSED);
            let open_mate = (0..ATTACKERS).any(|j| j != agent && dist2(att[j].pos, GOAL) < g2);
            if pressed && open_mate {
                return Action::ShortPass;
            }
            // Cut inside: at the penalty spot while wide, at the goal once central.
            let aim = if me[1].abs() > SHOOTING_WIDTH {
                PENALTY_SPOT
            } else {
                GOAL
            };
            direction(sub(aim, me))
        }
        Owner::Free => {
            let nearest = (0..ATTACKERS)
                .min_by_key(|&j| dist2(att[j].pos, ball))
                .unwrap_or(agent);
            if nearest == agent {
                direction(sub(ball, me))
            } else {
                support(me, ball)
            }
        }
        _ => support(me, ball),
    }
}

/// Towards the support spot, standing within 1 m of it.
fn support(me: V2, ball: V2) -> Action {
    let x = (ball[0] + SUPPORT_AHEAD).min(SUPPORT_MAX_X);
    let spot = [x, me[1]];
    if dist2(spot, me) <= Fx::ONE {
        Action::Idle
    } else {
        direction(sub(spot, me))
    }
}

/// Every attacker's action ([`act`] for each), as action indices.
pub fn actions(env: &Env) -> [u32; ATTACKERS] {
    core::array::from_fn(|i| act(env, i).index())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::env::Env as _;
    use crate::pitch::env::{Config, Outcome};

    #[test]
    fn directions_are_the_nearest_of_eight() {
        let f = |x: f32, y: f32| direction([Fx::from_num(x), Fx::from_num(y)]);
        assert_eq!(f(1.0, 0.0), Action::Right);
        assert_eq!(f(-1.0, 0.1), Action::Left);
        assert_eq!(f(0.0, -1.0), Action::Top);
        assert_eq!(f(0.1, 1.0), Action::Bottom);
        assert_eq!(f(1.0, 1.0), Action::BottomRight);
        assert_eq!(f(1.0, -0.9), Action::TopRight);
        assert_eq!(f(-1.0, -1.0), Action::TopLeft);
        assert_eq!(f(-1.0, 0.8), Action::BottomLeft);
        assert_eq!(f(0.0, 0.0), Action::Idle);
    }

    #[test]
    fn the_heuristic_scores_far_more_than_random_play_from_the_default_start() {
        let mut env = Env::new(Config::default()).unwrap();
        let (mut heuristic, mut random) = (0, 0);
        let mut rng = crate::rng::Rng::stream(1, 0, crate::rng::Purpose::SCRIPT);
        let mut r = [0.0f32; ATTACKERS];
        for seed in 0..200 {
            env.reset(seed);
            while !env.step(&actions(&env), &mut r).unwrap().done() {}
            heuristic += (env.outcome() == Some(Outcome::Goal)) as u32;
            env.reset(seed);
            loop {
                let a: [u32; ATTACKERS] = core::array::from_fn(|_| rng.below(12));
                if env.step(&a, &mut r).unwrap().done() {
                    break;
                }
            }
            random += (env.outcome() == Some(Outcome::Goal)) as u32;
        }
        assert!(
            heuristic >= 2 * random.max(10),
            "heuristic {heuristic}, random {random} of 200"
        );
    }
}
