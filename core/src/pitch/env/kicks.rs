//! The carrier's kicks: the pass receiver, the pass and the shot, and the offside flags a
//! pass sets (the parent module's docs, "Kicks" and the offside paragraph).

use super::{DIRS, Env, Kick, to_u};
use crate::math::Fx;
use crate::pitch::physics::{self, V2, ZERO, add, div, scale, sub, unit};
use crate::pitch::reward::Events;
use crate::pitch::{ATTACKERS, Action, Owner};
use crate::rng::Rng;

/// Shots aim this far off the goal centre, m: towards the sticky direction's vertical
/// component, else towards the near post.
const SHOT_AIM_Y: Fx = Fx::lit("2.5");
/// Shooters more than this far off the centre line (m) with no vertical intent aim at the
/// near post; nearer, at the centre.
const SHOT_NEAR_POST_FROM: Fx = Fx::ONE;
/// Half width of the uniform aim error at the goal line, m, whatever the distance.
const SHOT_SPREAD: Fx = Fx::lit("4.5");
/// Launch vz of a shot: `SHOT_VZ_MIN + SHOT_VZ_RANGE · u²`, u uniform in [0, 1), m/s.
const SHOT_VZ_MIN: Fx = Fx::lit("1.5");
const SHOT_VZ_RANGE: Fx = Fx::lit("6");

/// A uniform value in [−1, 1), fixed point.
#[inline]
fn uniform_pm1(rng: &mut Rng) -> Fx {
    Fx::from_bits(((rng.next_u32() as i32) as i64) << 1)
}

impl Env {
    /// The movement direction of attacker `i` (sticky direction, else facing).
    fn direction_of(&self, i: usize) -> V2 {
        match self.sticky[i] {
            0 => self.facing[i],
            d => DIRS[d as usize],
        }
    }

    /// The teammate best aligned with attacker `i`'s direction, and his distance.
    fn pick_receiver(&self, i: usize) -> (usize, Fx) {
        let d = self.direction_of(i);
        let from = self.att[i].pos;
        let mut best = (usize::MAX, Fx::MIN, ZERO);
        for j in 0..ATTACKERS {
            if j == i {
                continue;
            }
            let r = sub(self.att[j].pos, from);
            let (score, dist) = match unit(r) {
                Some((u, l)) => (physics::dot(u, d) - l * fx!("0.01"), l),
                None => (Fx::ONE, ZERO),
            };
            if score > best.1 {
                best = (j, score, dist);
            }
        }
        (best.0, best.2)
    }

    /// The carrier `i` kicks (pass or shot).
    pub(super) fn kick(&mut self, i: usize, a: Action, ev: &mut Events) {
        let from = self.ball.xy();
        self.owner = Owner::Free;
        self.kicker = i as u8;
        self.kick_age = 0;
        self.last_touch = i as u8;
        self.offside_flags = 0;
        self.keeper_beaten = false;
        self.last_kick = Some(if a == Action::Shot {
            Kick::Shot
        } else {
            Kick::Pass
        });
        match a {
            Action::Shot => {
                let y = self.att[i].pos[1];
                let aim_y = match self.sticky[i] {
                    2..=4 => -SHOT_AIM_Y,
                    6..=8 => SHOT_AIM_Y,
                    // No vertical intent: the near post, as GRF's shooters mostly do.
                    _ if y < -SHOT_NEAR_POST_FROM => -SHOT_AIM_Y,
                    _ if y > SHOT_NEAR_POST_FROM => SHOT_AIM_Y,
                    _ => ZERO,
                };
                let target = [
                    physics::GOAL_LINE_X,
                    aim_y + uniform_pm1(&mut self.rng) * SHOT_SPREAD,
                ];
                let u = (uniform_pm1(&mut self.rng) + Fx::ONE) / 2;
                let vz = SHOT_VZ_MIN + SHOT_VZ_RANGE * u * u;
                let v = physics::with_len(sub(target, from), self.p.shot_speed);
                self.ball.vel = [v[0], v[1], vz];
                self.shot_live = true;
                self.pass_live = false;
                let u = to_u(self.att[i].pos);
                ev.shot = Some((i as u8, self.cfg.reward.shot_weight(u)));
            }
            _ => {
                let (j, _) = self.pick_receiver(i);
                let recv = self.att[j];
                let d = physics::len(sub(recv.pos, from));
                let high = a == Action::HighPass;
                let v0 = if high {
                    fx!("8.2") + fx!("0.42") * d
                } else {
                    fx!("7.5") + fx!("0.68") * d
                };
                let t = div(d, v0 * fx!("0.7")).min(Fx::const_from_int(2));
                let target = add(recv.pos, scale(recv.vel, t));
                let v = physics::with_len(sub(target, from), v0);
                let vz = if high {
                    v0 * fx!("0.42447")
                } else {
                    Fx::const_from_int(2)
                };
                self.ball.vel = [v[0], v[1], vz];
                self.shot_live = false;
                self.pass_live = true;
                if self.cfg.offside {
                    self.offside_flags = self.offside_set(i);
                }
            }
        }
    }

    /// Attackers other than `passer` beyond the offside line in the opponent half.
    fn offside_set(&self, passer: usize) -> u8 {
        let (mut first, mut second) = (Fx::MIN, Fx::MIN);
        for d in &self.def {
            let x = d.pos[0];
            if x > first {
                second = first;
                first = x;
            } else if x > second {
                second = x;
            }
        }
        let line = second.max(self.ball.pos[0]);
        let mut flags = 0u8;
        for (j, a) in self.att.iter().enumerate() {
            if j != passer && a.pos[0] > line && a.pos[0] > ZERO {
                flags |= 1 << j;
            }
        }
        flags
    }
}
