//! Who has the ball: control of a loose ball along its path, deflections, the keeper's
//! saves, tackles, receptions, the ball at the carrier's feet and the free ball's goal and
//! out tests (the parent module's docs, "Possession" and "Episode end").

use super::{Env, NONE, OUT_X, OUT_Y, Outcome, PLAYERS};
use crate::math::Fx;
use crate::pitch::physics::{self, Ball, ZERO, add, dist2, div, len2, scale, segment_dist2, unit};
use crate::pitch::reward::Events;
use crate::pitch::{ATTACKERS, KEEPER, Owner};

/// Goal mouth half width, metres.
const GOAL_HALF: Fx = Fx::lit("3.7");
/// Crossbar height (ball centre), metres.
const BAR: Fx = Fx::lit("2.5");
/// Control radius, squared (1.0 m).
const CONTROL2: Fx = Fx::ONE;
/// Keeper dive reach, squared (2.2 m).
const DIVE2: Fx = Fx::lit("4.84");
/// Highest ball centre an outfield player controls, metres.
const CONTROL_Z: Fx = Fx::lit("1.5");
/// Highest ball centre the keeper catches, metres.
const KEEPER_Z: Fx = Fx::lit("2.5");
/// Fastest ball a player controls, squared (16 m/s).
const CONTROL_SPEED2: Fx = Fx::const_from_int(256);
/// Steps during which the kicker cannot control his own kick.
const KICK_COOLDOWN: u8 = 3;
/// Squared radius (m²) within which an outfield defender's body deflects a ball too fast
/// to control: 0.5 m, about a body's half width plus the ball's radius.
const BODY2: Fx = Fx::lit("0.25");
/// Probability that the keeper holds a shot (or any fast ball) passing within 1 m of him.
const KEEPER_SAVE_NEAR: f32 = 0.6;
/// The same for one passing 1–2.2 m from him (a dive).
const KEEPER_SAVE_DIVE: f32 = 0.35;

/// Tackle hazard by nearest-defender distance: (squared upper bound in m², probability).
const TACKLE: [(Fx, f32); 5] = [
    (fx!("0.5625"), 0.044),
    (Fx::ONE, 0.033),
    (fx!("2.25"), 0.023),
    (Fx::const_from_int(4), 0.0094),
    (Fx::const_from_int(9), 0.0011),
];

/// The per-step probability that a defender at squared distance `d2` (m²) from the carrier
/// (the nearest defender) wins the ball, before [`Config::tackle_scale`](super::Config::tackle_scale): the calibrated
/// hazard table ([`pitch::env`](super) docs, "Possession").
pub fn tackle_hazard(d2: Fx) -> f32 {
    TACKLE
        .iter()
        .find(|(r2, _)| d2 < *r2)
        .map_or(0.0, |(_, q)| *q)
}

impl Env {
    pub(super) fn place_ball_at_feet(&mut self, i: usize) {
        let b = self.att[i];
        let off = add(
            scale(self.facing[i], fx!("0.37")),
            scale(b.vel, fx!("0.07")),
        );
        let p = add(b.pos, off);
        self.ball = Ball {
            pos: [p[0], p[1], physics::BALL_RADIUS],
            vel: [b.vel[0], b.vel[1], ZERO],
        };
    }

    /// The tackle draw against carrier `c`: the winning defender.
    pub(super) fn tackle(&mut self, c: usize) -> Option<usize> {
        let p = self.att[c].pos;
        let mut best = (0usize, Fx::MAX);
        for (i, d) in self.def.iter().enumerate() {
            let d2 = dist2(d.pos, p);
            if d2 < best.1 {
                best = (i, d2);
            }
        }
        let prob = tackle_hazard(best.1);
        if prob == 0.0 {
            return None;
        }
        if self.rng.chance(prob * self.cfg.tackle_scale) {
            Some(best.0)
        } else {
            None
        }
    }

    /// The free ball's step: flight, goal and out tests, control.
    pub(super) fn free_ball(&mut self, ev: &mut Events) -> Option<Outcome> {
        let a = self.ball.pos;
        physics::step_ball(&mut self.ball);
        let b = self.ball.pos;
        // Goal lines.
        let cross = if b[0] > OUT_X && a[0] <= OUT_X {
            Some(OUT_X)
        } else if b[0] < -OUT_X && a[0] >= -OUT_X {
            Some(-OUT_X)
        } else {
            None
        };
        if let Some(x) = cross {
            let t = div(x - a[0], b[0] - a[0]);
            let y = a[1] + (b[1] - a[1]) * t;
            let z = a[2] + (b[2] - a[2]) * t;
            let inside = y <= GOAL_HALF && y >= -GOAL_HALF && z <= BAR;
            // A save or block on the way comes first.
            if let Some(o) = self.control(a, b, ev) {
                return Some(o);
            }
            if self.owner != Owner::Free {
                return None;
            }
            if inside && x > ZERO {
                ev.goal = true;
                return Some(Outcome::Goal);
            }
            if inside {
                ev.conceded = true;
                return Some(Outcome::Conceded);
            }
            ev.out = true;
            return Some(Outcome::Out);
        }
        if let Some(o) = self.control(a, b, ev) {
            return Some(o);
        }
        if self.owner == Owner::Free
            && (b[1] > OUT_Y || b[1] < -OUT_Y || b[0] > OUT_X || b[0] < -OUT_X)
        {
            ev.out = true;
            return Some(Outcome::Out);
        }
        None
    }

    /// Who touches the ball on its path `a → b` this step ([`pitch::env`](super) docs, "Possession").
    fn control(&mut self, a: [Fx; 3], b: [Fx; 3], ev: &mut Events) -> Option<Outcome> {
        let fast = len2(self.ball.vxy()) > CONTROL_SPEED2;
        let (a2, b2) = ([a[0], a[1]], [b[0], b[1]]);
        let lo = [a[0].min(b[0]), a[1].min(b[1])];
        let hi = [a[0].max(b[0]), a[1].max(b[1])];
        let shot = self.shot_live;
        // Candidates: (t, d2, player index), up to 12.
        let mut cand = [(Fx::MAX, Fx::MAX, 0u8); PLAYERS];
        let mut n = 0;
        for j in 0..PLAYERS {
            let (body, keeper) = if j < ATTACKERS {
                if fast || (j as u8 == self.kicker && self.kick_age < KICK_COOLDOWN) {
                    continue;
                }
                (&self.att[j], false)
            } else {
                (&self.def[j - ATTACKERS], j - ATTACKERS == KEEPER)
            };
            let reach = if keeper { fx!("2.2") } else { Fx::ONE };
            let p = body.pos;
            if p[0] < lo[0] - reach
                || p[0] > hi[0] + reach
                || p[1] < lo[1] - reach
                || p[1] > hi[1] + reach
            {
                continue;
            }
            let (d2, t) = segment_dist2(p, a2, b2);
            let zc = a[2] + (b[2] - a[2]) * t;
            let ok = if keeper {
                zc <= KEEPER_Z && (d2 <= CONTROL2 || (d2 <= DIVE2 && (fast || shot)))
            } else if fast {
                zc <= CONTROL_Z && d2 <= BODY2 // a fast ball must hit the body
            } else {
                zc <= CONTROL_Z && d2 <= CONTROL2
            };
            if ok {
                cand[n] = (t, d2, j as u8);
                n += 1;
            }
        }
        let cand = &mut cand[..n];
        // Order: earliest, nearest, lowest index (insertion sort, ≤ 12 entries).
        for i in 1..cand.len() {
            let mut k = i;
            while k > 0 && cand[k] < cand[k - 1] {
                cand.swap(k, k - 1);
                k -= 1;
            }
        }
        for &(_, d2, j) in cand.iter() {
            let j = j as usize;
            if j < ATTACKERS {
                return self.receive(j, ev);
            }
            let d = j - ATTACKERS;
            if d == KEEPER {
                let p = if !(fast || shot) {
                    1.0 // a slow ball within reach: collected
                } else if d2 <= CONTROL2 {
                    KEEPER_SAVE_NEAR
                } else {
                    KEEPER_SAVE_DIVE
                };
                // Once beaten, beaten for the rest of the flight (no second draw).
                if p < 1.0 && (self.keeper_beaten || !self.rng.chance(p)) {
                    self.keeper_beaten = true;
                    continue;
                }
            } else if fast {
                // Deflection.
                ev.block |= shot;
                self.shot_live = false;
                self.pass_live = false;
                self.kicker = NONE;
                self.last_touch = j as u8;
                let k = fx!("-0.3");
                self.ball.vel = [self.ball.vel[0] * k, self.ball.vel[1] * k, ZERO];
                let p = self.def[d].pos;
                let z = self.ball.pos[2];
                self.ball.pos = [p[0], p[1], z];
                return None;
            }
            ev.block |= shot;
            ev.lost = self.last_attacker();
            self.owner = Owner::Defender(d as u8);
            self.last_touch = j as u8;
            let p = self.def[d].pos;
            self.ball = Ball::at_rest(p);
            return Some(Outcome::Lost);
        }
        None
    }

    fn last_attacker(&self) -> Option<u8> {
        if (self.last_touch as usize) < ATTACKERS {
            Some(self.last_touch)
        } else if (self.kicker as usize) < ATTACKERS {
            Some(self.kicker)
        } else {
            None
        }
    }

    /// Attacker `j` controls the loose ball.
    fn receive(&mut self, j: usize, ev: &mut Events) -> Option<Outcome> {
        if self.offside_flags & (1 << j) != 0 {
            ev.offside = Some(j as u8);
            self.owner = Owner::Attacker(j as u8);
            self.last_touch = j as u8;
            return Some(Outcome::Offside);
        }
        let lt = self.last_touch as usize;
        if lt >= ATTACKERS && lt != NONE as usize {
            ev.gain = Some(j as u8);
        } else if self.pass_live && lt < ATTACKERS && lt != j {
            ev.receive = Some(j as u8);
        }
        self.owner = Owner::Attacker(j as u8);
        self.last_touch = j as u8;
        self.offside_flags = 0;
        self.pass_live = false;
        self.shot_live = false;
        self.kicker = NONE;
        let v = self.att[j].vel;
        if len2(v) > fx!("0.25")
            && let Some((u, _)) = unit(v)
        {
            self.facing[j] = u;
        }
        self.place_ball_at_feet(j);
        None
    }
}
