//! The 4-attackers-vs-8-defenders scenario of the seed paper (`reference/pitch-irl.md` §3,
//! §4, §7) behind the shared [`crate::Env`] trait, on the physics of [`super::physics`]
//! calibrated against GRF's engine (`reference/pitch-calibration.md`).
//!
//! # Agents, actions, observation
//!
//! - Agents 0..4 are the attackers; each picks one of the 12 actions of [`Action`] per step.
//!   The defenders (7 outfield players and the keeper, index 7) are the rule-based defence
//!   of [`super::defence`].
//! - Direction actions are sticky (as in GRF): the attacker keeps running that way until
//!   `Idle` (stop) or another direction. Pass and shot actions keep the sticky direction;
//!   they act only for the ball carrier (a no-op for the others). Attackers run at
//!   [`Config::attacker_speed`] (default 5.0 m/s, GRF's run speed without the sprint action,
//!   which the 12-action set lacks).
//! - The observation (61 floats, [`OBS_LEN`]): 0–21 the attacking team's (x, y) × 11 with the
//!   four attackers in slots 0..4 and −1 in the absent slots (`simple115_v2`); 22–43 the
//!   defending team's (x, y) × 11, the eight defenders in index order (keeper in slot 7) and
//!   −1 after; 44–46 the ball (x, y in GRF units, z in metres as in GRF); 47–49 the holder
//!   one-hot (attackers, defenders, nobody); 50–60 the controlled-player one-hot (the agent's
//!   index). All in the attackers' frame (they attack +x); no mirroring.
//!
//! # Kicks (the carrier's pass and shot actions)
//!
//! | action | receiver / target | release |
//! |---|---|---|
//! | short pass | the teammate best aligned with the movement direction (sticky direction, else facing): maximum cos(angle) − 0.01 · distance in m (GRF: receiver chosen from the direction); aimed at his position led by his velocity over d / (0.7 v₀) s (at most 2 s) | ground: v₀ = 7.5 + 0.68 · d m/s (§2.1 fit), launch vz 2.0 m/s (the hop, apex 0.31 m) |
//! | high pass | as the short pass | v₀,h = 8.2 + 0.42 · d m/s at 23° elevation (§2.1–2.2) |
//! | shot | the attacked goal line 2.5 m off the centre towards the sticky direction's vertical component (up / down), else towards the near post (the centre when the shooter is within 1 m of the centre line), plus a uniform aim error of ±4.5 m at the line whatever the distance (GRF's shots from the demonstrations' shot frames cross the line nearly uniformly over 9 m around the near post, 61 % inside the posts) | 34.7 m/s horizontal launch (33 m/s over the first step after drag, §2.3), vz = 1.5 + 6u² m/s, u uniform in [0, 1) (p50 3.0, p90 6.4; GRF 2.9 / 6.5) |
//!
//! Offside (when [`Config::offside`]): when a pass is played, teammates of the passer in the
//! opponent half beyond max(second-last defender incl. the keeper, ball) are flagged; if a
//! flagged attacker is the next to control the ball, the episode ends in offside (GRF's rule,
//! calibration §6). Flags clear at the next control.
//!
//! # Possession (calibration §3)
//!
//! - **Control radius** 1.0 m for everyone, tested against the ball's path during the step
//!   (closest approach, earliest along the path first, then distance, then index): a player
//!   controls a loose ball with its centre at most 1.5 m high (the keeper 2.5 m) moving at
//!   most 16 m/s (the reception p99). A faster ball passes attackers by; an outfield
//!   defender whose body (0.5 m) is on its path **deflects** it (speed × 0.3, reversed:
//!   GRF scales deflections by 0.7 of a collision, here most of the energy is absorbed)
//!   and a shot so deflected is a block; the keeper collects a slow ball within 1.0 m, and
//!   stops a shot or fast ball with probability 0.6 when it passes within 1.0 m of him and
//!   0.35 within 2.2 m (a dive), once per kick: beaten once, he is beaten for the rest of
//!   that flight. These three numbers were fitted so that the demonstrations' own shots,
//!   replayed in the environment (`soccerlab pitch rollout --start shot`), end like GRF's:
//!   goal / saved / off target / blocked 35.8 / 27.2 / 34.7 / 2.3 % against GRF's
//!   32.6 / 24.4 / 40.4 / 2.6 % (1,192 sequences of `grf-builtin`).
//! - The kicker cannot control his own kick for 3 steps.
//! - **Tackles**: each step the defender nearest the carrier wins the ball with the
//!   calibrated per-step hazard: 4.4 % (< 0.75 m), 3.3 % (0.75–1), 2.3 % (1–1.5),
//!   0.94 % (1.5–2), 0.11 % (2–3), 0 beyond (§3 "loss hazard"), times
//!   [`Config::tackle_scale`].
//! - The carrier's ball sits 0.37 m + 0.07 s × speed ahead along his facing (§2.8: 0.37 m
//!   standing, 0.56 / 0.70 / 0.92 m at 3 / 5 / 7.5 m/s).
//!
//! # Episode end
//!
//! | outcome | terminated / truncated |
//! |---|---|
//! | goal (ball centre past x = 55.17 m = 1.014 u, \|y\| ≤ 3.7 m = 0.044 u, z ≤ 2.5 m) | terminated |
//! | conceded (the same at the attackers' own goal: an own goal; the defence has no counter-attack) | terminated |
//! | possession lost (a defender controls the ball: tackle, interception, save) | terminated |
//! | offside | terminated |
//! | ball out of play (\|x\| > 55.17 m or \|y\| > 36.17 m = 0.4327 u) | terminated |
//! | [`Config::max_steps`] steps (default 100) | truncated |
//!
//! [`Env::outcome`] is the row; [`Env::end`] adds, for a lost ball, how the defence won it
//! ([`End`], [`Loss`]: a save, a block, a tackle, an interception of a pass or of a shot),
//! classified from the last step's events and the episode's last kick.
//!
//! # Scenarios
//!
//! [`crate::Env::reset`] starts from [`Config::start`]; [`Env::reset_to`] from any
//! [`Positions`] (a demonstration frame) with a given holder or the attacker nearest the
//! ball. All players start at rest; the ball starts at the holder's feet. The default
//! ([`DEFAULT_START`]) is a cut-back situation on the right: the carrier (agent 0) at
//! (0.74, 0.22) near the byline, two strikers at the penalty spot and near post, a fourth
//! attacker at the edge of the box; a back four at x ≈ 0.80–0.83, three midfielders
//! screening at x ≈ 0.70, the keeper on his line.
//!
//! # Digest and render
//!
//! The digest is FNV-1a over little-endian bytes, in this order: steps, the over flag, the
//! outcome code, every attacker's and defender's position and velocity bits (i64, x then
//! y), the ball's position and velocity bits (x, y, z), the owner code, the sticky
//! directions, the attackers' facing bits, kicker, kick age, the shot-live, pass-live and
//! keeper-beaten flags, the offside flags, the last toucher code, the focal point, the shape (depths,
//! slots), the events bits of the last step, the episode seed and the RNG state.
//!
//! The render is a 63 × 21 top view of the whole pitch (1/30 u per column, 0.04 u per row)
//! under a header line (`t`, owner, outcome):
//!
//! | glyph | meaning |
//! |---|---|
//! | `0`–`3` | attackers |
//! | `a`–`g` | outfield defenders 0–6 |
//! | `K` | keeper |
//! | `o` | ball (drawn on top) |
//! | `[` / `]` | goal mouths at x = −1 / +1 |
//! | `:` | halfway line |
//!
//! # GRF measured vs this engine
//!
//! Checked by `pitch::tests::calibration_*` (tolerances in the tests; GRF numbers from
//! `reference/pitch-calibration.md`).
//!
//! | quantity | GRF measured | this engine |
//! |---|---|---|
//! | sprint cap (defenders) | 8.00 m/s (p99.99) | 8.0 m/s |
//! | run plateau (attackers, no sprint action) | 5.0 m/s peak | 5.0 m/s |
//! | jog plateau | 3.5 m/s peak | 3.5 m/s (defenders near their target) |
//! | run-up from rest to 8 m/s, speed after 1 / 2 / 3 / 5 / 10 / 20 steps | p99 2.05 / 2.95 / 3.63 / 4.95 / 6.70 / 7.67 | 1.36 / 2.49 / 3.43 / 4.85 / 6.76 / 7.81 |
//! | stop from a sprint, after 1 / 2 / 3 / 4 / 5 steps | p1–p10: 5.95–7.33 / 3.79–6.03 / 1.69–4.92 / 0.84–3.64 / 0.23–3.27 | 6.0 / 4.5 / 3.38 / 2.53 / 1.90 |
//! | turn per step at 7.5–8 m/s | p99 12.2°, max 23° | ≤ 11.6° |
//! | rolling Δv per step at 3 / 5 / 7 / 9 / 11.5 / 14.5 / 18 m/s | −0.21 / −0.29 / −0.39 / −0.55 / −0.83 / −1.15 / −1.75 | −0.19 / −0.27 / −0.40 / −0.57 / −0.84 / −1.25 / −1.85 |
//! | rolling stop distance from 5 / 10 / 20 m/s | 5.6 / 13.5 / 24.2 m (engine model) | 6.0 / 14.0 / 24.1 m |
//! | in-air horizontal ratio per step, 10–20 m/s | 0.977 | 0.9775 at 15 m/s |
//! | bounce | vz × 0.62 − 0.06, horizontal × 0.79 | the same, × 0.8 |
//! | ground pass release | 7.5 + 0.68 · d m/s (median 13.8) | the same |
//! | high pass | 23° elevation, v₀,h = 8.2 + 0.42 · d, apex median 1.73 m | the same (apex 2.1 m at 15 m) |
//! | shot release (horizontal speed over the first steps) | 33.0 m/s median (p10 23.1, p90 36.6), vz ≈ 3 m/s | 32.9 m/s (launch 34.7), vz 3.0 ± 1.5 |
//! | control radius | 1.0 m (reception p99 1.17 m), ball ≤ 16 m/s | 1.0 m, ≤ 16 m/s |
//! | tackle hazard by nearest defender distance | 4.4 / 3.3 / 2.3 / 0.94 / 0.11 % | the same |
//! | keeper, ball within 45 m / beyond 58 m | on the line (0.4–1 m out), \|y\| 0.3–3.1 m by angle / 9.4 m out | the same table, linear blend |
//! | defensive line | 0.585 · ball_x + 0.271 u, level with the ball past 0.5 | the same (on the smoothed ball) |
//! | dribble distance standing / 5 m/s / 7.5 m/s | 0.37 / 0.70 / 0.92 m | 0.37 / 0.72 / 0.895 m |
//! | player separation | ≥ 0.66 m | not modelled |
//! | the demonstrations' shots, replayed (`pitch rollout --start shot`): goal / saved / off target | 32.6 / 24.4 / 40.4 % | 36.3 / 27.1 / 34.6 % (host test `pitch_calibration`) |
//! | carrier's nearest defender in replays, p10 / p50 / p90 | 1.36 / 3.12 / 5.59 m | 1.53 / 2.34 / 3.96 m (same test) |
//! | steps per second | ≈ 183–543 (`reference/pitch-irl.md` §14, Python loop) | 1.07–1.36 M steps/s on one core of a quiet 2.1 GHz Xeon VM (default start, random actions, resets included; `soccerlab bench --only pitch`) |
//!
//! # Code layout
//!
//! | file | what it holds |
//! |---|---|
//! | `env/mod.rs` | the state ([`Env`]), reset, the step's order (decisions, defence, movement, ball, time, rewards), the digest and the [`crate::Env`] implementation |
//! | `env/config.rs` | [`Config`], [`DEFAULT_START`], [`ConfigError`], [`ResetError`] |
//! | `env/kicks.rs` | the pass receiver, passes and shots, offside flags |
//! | `env/possession.rs` | control along the ball's path, deflections, the keeper, tackles ([`tackle_hazard`]), receptions, goal and out tests |
//! | `env/observation.rs` | the 61-float observation, [`observation_bounds`], the text render |
//! | `env/outcome.rs` | [`Outcome`], [`End`], [`Loss`], [`Kick`] |

use super::defence::{self, Shape, View};
use super::physics::{self, Ball, Body, V2, ZERO, add, dist2, len2, scale, sub, to_f32, unit};
use super::reward::{self, Events};
use super::{
    ATTACKERS, Action, DEFENDERS, KEEPER, Owner, Positions, X_SCALE, X_SCALE_FX, Y_SCALE,
    Y_SCALE_FX,
};
use crate::env::{self, Bounds, ObserveError, Status, StepError};
use crate::math::Fx;
use crate::rng::{Purpose, Rng};
use crate::trace::Fnv64;

mod config;
mod kicks;
mod observation;
mod outcome;
mod possession;

pub use config::{Config, ConfigError, DEFAULT_START, ResetError, START_MAX};
pub use observation::{OBS_LEN, observation_bounds};
pub use outcome::{End, Kick, Loss, Outcome};
pub use possession::tackle_hazard;

use config::{Params, check_positions};

/// Actions per agent.
pub const ACTIONS: u32 = 12;
/// Players on the pitch.
pub const PLAYERS: usize = ATTACKERS + DEFENDERS;

/// Unit vectors of the eight direction actions (index 1..9), fixed point.
const fn dir_table() -> [V2; 9] {
    let d = fx!("0.70710678118654752");
    let n = fx!("-0.70710678118654752");
    let o = Fx::ONE;
    let m = Fx::NEG_ONE;
    let z = Fx::ZERO;
    [
        [z, z],
        [m, z],
        [n, n],
        [z, m],
        [d, n],
        [o, z],
        [d, d],
        [z, o],
        [n, d],
    ]
}
const DIRS: [V2; 9] = dir_table();

/// Goal line crossing (ball centre), metres.
const OUT_X: Fx = Fx::lit("55.17");
/// Touchline crossing (ball centre), metres.
const OUT_Y: Fx = Fx::lit("36.17");

/// No player (the kicker, the last toucher, the owner code of a free ball).
const NONE: u8 = 255;

/// The pitch environment (see the [module docs](self)).
///
/// ```
/// use soccerlab_core::pitch::env::{Config, Env};
/// use soccerlab_core::Env as _;
/// let mut env = Env::new(Config::DEFAULT).unwrap();
/// env.reset(1);
/// let mut r = [0.0; 4];
/// let status = env.step(&[5, 5, 5, 5], &mut r).unwrap(); // everyone runs towards goal
/// assert!(!status.done());
/// ```
#[derive(Clone, Debug)]
pub struct Env {
    cfg: Config,
    p: Params,
    att: [Body; ATTACKERS],
    def: [Body; DEFENDERS],
    ball: Ball,
    owner: Owner,
    sticky: [u8; ATTACKERS],
    facing: [V2; ATTACKERS],
    kicker: u8,
    kick_age: u8,
    shot_live: bool,
    pass_live: bool,
    /// The keeper has tried for the ball in flight and missed: one attempt per kick.
    keeper_beaten: bool,
    offside_flags: u8,
    /// Last toucher: 0..4 attackers, 4..12 defenders, 255 nobody.
    last_touch: u8,
    focal: V2,
    shape: Shape,
    steps: u32,
    over: bool,
    /// How the episode ended, once it has.
    end: Option<End>,
    /// The episode's last kick (for [`Loss::classify`]).
    last_kick: Option<Kick>,
    events: Events,
    seed: u64,
    rng: Rng,
    /// The configured start after conversion (what `reset` restores).
    initial: Start,
}

/// The part of the state a start frame fixes (cached for [`crate::Env::reset`]).
#[derive(Clone, Copy, Debug, Default)]
struct Start {
    att: [Body; ATTACKERS],
    def: [Body; DEFENDERS],
    ball: Ball,
    owner: Owner,
    facing: [V2; ATTACKERS],
    last_touch: u8,
    focal: V2,
    shape: Shape,
}

/// GRF units to metres.
fn to_m(p: [f32; 2]) -> V2 {
    [
        Fx::from_num(p[0]) * X_SCALE_FX,
        Fx::from_num(p[1]) * Y_SCALE_FX,
    ]
}

const INV_X: f32 = 1.0 / X_SCALE;
const INV_Y: f32 = 1.0 / Y_SCALE;

/// Metres to GRF units.
#[inline]
fn to_u(p: V2) -> [f32; 2] {
    [to_f32(p[0]) * INV_X, to_f32(p[1]) * INV_Y]
}

impl Env {
    /// A checked environment, reset with seed 0.
    pub fn new(cfg: Config) -> Result<Env, ConfigError> {
        cfg.validate()?;
        let mut e = Env {
            cfg,
            p: Params::of(&cfg),
            att: [Body::default(); ATTACKERS],
            def: [Body::default(); DEFENDERS],
            ball: Ball::default(),
            owner: Owner::Free,
            sticky: [0; ATTACKERS],
            facing: [[Fx::ONE, ZERO]; ATTACKERS],
            kicker: NONE,
            kick_age: 0,
            shot_live: false,
            pass_live: false,
            keeper_beaten: false,
            offside_flags: 0,
            last_touch: NONE,
            focal: [ZERO; 2],
            shape: Shape::default(),
            steps: 0,
            over: false,
            end: None,
            last_kick: None,
            events: Events::default(),
            seed: 0,
            rng: Rng::from_seed(0),
            initial: Start::default(),
        };
        let start = cfg.start;
        let holder = cfg.start_holder.map(|h| h as usize);
        // Validated above.
        let _ = e.reset_to(0, &start, holder);
        e.initial = Start {
            att: e.att,
            def: e.def,
            ball: e.ball,
            owner: e.owner,
            facing: e.facing,
            last_touch: e.last_touch,
            focal: e.focal,
            shape: e.shape,
        };
        Ok(e)
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// Starts an episode from a frame (GRF units, attackers attacking +x) with `holder`
    /// (an attacker index) or, for `None`, the attacker nearest the ball. All players start
    /// at rest, the ball at the holder's feet. The state is unchanged on error.
    pub fn reset_to(
        &mut self,
        seed: u64,
        start: &Positions,
        holder: Option<usize>,
    ) -> Result<(), ResetError> {
        check_positions(start, holder)?;
        for (b, p) in self.att.iter_mut().zip(start.attackers.iter()) {
            *b = Body {
                pos: to_m(*p),
                vel: [ZERO; 2],
            };
        }
        for (b, p) in self.def.iter_mut().zip(start.defenders.iter()) {
            *b = Body {
                pos: to_m(*p),
                vel: [ZERO; 2],
            };
        }
        let ball = to_m(start.ball);
        let h = match holder {
            Some(h) => h,
            None => {
                let mut best = 0;
                for i in 1..ATTACKERS {
                    if dist2(self.att[i].pos, ball) < dist2(self.att[best].pos, ball) {
                        best = i;
                    }
                }
                best
            }
        };
        self.sticky = [0; ATTACKERS];
        self.facing = [[Fx::ONE, ZERO]; ATTACKERS];
        self.owner = Owner::Attacker(h as u8);
        self.ball = Ball::at_rest(ball);
        self.place_ball_at_feet(h);
        self.last_touch = h as u8;
        self.focal = self.ball.xy();
        self.shape = Shape::from_start(&self.def, self.ball.xy());
        self.begin(seed);
        Ok(())
    }

    /// Clears the episode counters and seeds the RNG (the end of every reset).
    fn begin(&mut self, seed: u64) {
        self.seed = seed;
        self.rng = Rng::stream(seed, 0, Purpose::ENV);
        self.sticky = [0; ATTACKERS];
        self.kicker = NONE;
        self.kick_age = 0;
        self.shot_live = false;
        self.pass_live = false;
        self.keeper_beaten = false;
        self.offside_flags = 0;
        self.steps = 0;
        self.over = false;
        self.end = None;
        self.last_kick = None;
        self.events = Events::default();
    }

    /// Everyone's position in GRF units (the ball on the ground plane).
    pub fn positions(&self) -> Positions {
        let mut p = Positions::default();
        for (o, b) in p.attackers.iter_mut().zip(self.att.iter()) {
            *o = to_u(b.pos);
        }
        for (o, b) in p.defenders.iter_mut().zip(self.def.iter()) {
            *o = to_u(b.pos);
        }
        p.ball = to_u(self.ball.xy());
        p
    }

    /// The attackers' bodies (metres, m/s).
    pub fn attackers(&self) -> &[Body; ATTACKERS] {
        &self.att
    }

    /// The defenders' bodies (metres, m/s; index 7 the keeper).
    pub fn defenders(&self) -> &[Body; DEFENDERS] {
        &self.def
    }

    /// The ball (metres, m/s).
    pub fn ball(&self) -> &Ball {
        &self.ball
    }

    /// Who has the ball.
    pub fn owner(&self) -> Owner {
        self.owner
    }

    /// Steps played in the episode.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// How the episode ended, once it has.
    pub fn outcome(&self) -> Option<Outcome> {
        self.end.map(End::outcome)
    }

    /// How the episode ended, with the way the ball was lost ([`End`]), once it has.
    pub fn end(&self) -> Option<End> {
        self.end
    }

    /// The episode's last kick by a carrier, if any.
    pub fn last_kick(&self) -> Option<Kick> {
        self.last_kick
    }

    /// Whether the episode is over (reset before stepping again).
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// The events of the last step.
    pub fn events(&self) -> &Events {
        &self.events
    }

    /// The offside flags set by the last pass (bit i: attacker i).
    pub fn offside_flags(&self) -> u8 {
        self.offside_flags
    }

    /// Test and calibration hook: replaces the ball (and frees it).
    #[cfg(test)]
    pub(crate) fn set_free_ball(&mut self, b: Ball) {
        self.ball = b;
        self.owner = Owner::Free;
        self.kicker = NONE;
    }

    /// One step with typed actions (checked by the caller).
    fn advance(&mut self, actions: &[Action; ATTACKERS], rewards: &mut [f32]) -> Status {
        let mut ev = Events::default();
        // 1. Decisions: sticky directions, the carrier's kick.
        for (i, &a) in actions.iter().enumerate() {
            match a {
                Action::Idle => self.sticky[i] = 0,
                Action::HighPass | Action::ShortPass | Action::Shot => {
                    if self.owner == Owner::Attacker(i as u8) {
                        self.kick(i, a, &mut ev);
                    }
                }
                d => self.sticky[i] = d.index() as u8,
            }
        }
        // 2. The defence plans on the state after the kick.
        let plan = defence::plan(&View {
            att: &self.att,
            def: &self.def,
            ball: &self.ball,
            owner: self.owner,
            focal: self.focal,
            shape: &self.shape,
            press_radius2: self.p.press_radius2,
            sprint: self.p.sprint,
        });
        // 3. Movement.
        for i in 0..ATTACKERS {
            let speed = if self.owner == Owner::Attacker(i as u8) {
                self.p.carrier_run
            } else {
                self.p.run
            };
            let vt = scale(DIRS[self.sticky[i] as usize], speed);
            physics::move_body(&mut self.att[i], vt);
        }
        for (b, vt) in self.def.iter_mut().zip(plan) {
            physics::move_body(b, vt);
        }
        // 4. The ball.
        let mut outcome = None;
        let mut tackled = false;
        match self.owner {
            Owner::Attacker(c) => {
                let c = c as usize;
                let v = self.att[c].vel;
                if len2(v) > fx!("0.25")
                    && let Some((u, _)) = unit(v)
                {
                    self.facing[c] = u;
                }
                self.place_ball_at_feet(c);
                if let Some(d) = self.tackle(c) {
                    self.owner = Owner::Defender(d as u8);
                    self.last_touch = (ATTACKERS + d) as u8;
                    ev.lost = Some(c as u8);
                    tackled = true;
                    outcome = Some(Outcome::Lost);
                } else if self.ball.pos[0] > OUT_X
                    || self.ball.pos[0] < -OUT_X
                    || self.ball.pos[1] > OUT_Y
                    || self.ball.pos[1] < -OUT_Y
                {
                    ev.out = true;
                    outcome = Some(Outcome::Out);
                }
            }
            Owner::Free => outcome = self.free_ball(&mut ev),
            Owner::Defender(_) => outcome = Some(Outcome::Lost),
        }
        self.kick_age = self.kick_age.saturating_add(1);
        // 5. The focal point follows the ball.
        let b = self.ball.xy();
        self.focal = add(self.focal, scale(sub(b, self.focal), defence::FOCAL_ALPHA));
        // 6. Time.
        self.steps += 1;
        let mut status = Status {
            terminated: outcome.is_some(),
            truncated: false,
        };
        if outcome.is_none() && self.steps >= self.cfg.max_steps {
            status.truncated = true;
            outcome = Some(Outcome::Truncated);
        }
        if status.done() {
            self.over = true;
            let by_keeper = self.owner == Owner::Defender(KEEPER as u8);
            let last_kick = self.last_kick;
            self.end =
                outcome.map(|o| End::of(o, || Loss::classify(tackled, &ev, by_keeper, last_kick)));
        }
        // 7. Rewards.
        let mut r = [0.0f32; ATTACKERS];
        reward::rewards(&self.cfg.reward, &ev, &mut r);
        rewards[..ATTACKERS].copy_from_slice(&r);
        self.events = ev;
        status
    }

    /// One step with typed actions. The state is unchanged on error.
    pub fn step_typed(
        &mut self,
        actions: &[Action; ATTACKERS],
        rewards: &mut [f32],
    ) -> Result<Status, StepError> {
        env::check_step(self.over, ATTACKERS, rewards)?;
        Ok(self.advance(actions, rewards))
    }

    fn owner_code(&self) -> u8 {
        match self.owner {
            Owner::Free => NONE,
            Owner::Attacker(i) => i,
            Owner::Defender(i) => ATTACKERS as u8 + i,
        }
    }
}

/// The agents' names: `attacker_0` … `attacker_3`.
const AGENT_NAMES: [&str; ATTACKERS] = ["attacker_0", "attacker_1", "attacker_2", "attacker_3"];

impl env::Env for Env {
    fn agents(&self) -> usize {
        ATTACKERS
    }

    fn agent_name(&self, agent: usize) -> &'static str {
        AGENT_NAMES.get(agent).copied().unwrap_or("")
    }

    fn action_count(&self, _agent: usize) -> u32 {
        ACTIONS
    }

    fn action_name(&self, agent: usize, action: u32) -> &'static str {
        match Action::from_index(action) {
            Some(a) if agent < ATTACKERS => a.name(),
            _ => "",
        }
    }

    fn observation_len(&self) -> usize {
        OBS_LEN
    }

    fn observation_bounds(&self, index: usize) -> Bounds {
        observation_bounds(index)
    }

    fn max_episode_steps(&self) -> u32 {
        self.cfg.max_steps
    }

    fn reset(&mut self, seed: u64) {
        // The same state as `reset_to(seed, &cfg.start, cfg.start_holder)`, from the cache.
        let s = self.initial;
        self.att = s.att;
        self.def = s.def;
        self.ball = s.ball;
        self.owner = s.owner;
        self.facing = s.facing;
        self.last_touch = s.last_touch;
        self.focal = s.focal;
        self.shape = s.shape;
        self.begin(seed);
    }

    fn step(&mut self, actions: &[u32], rewards: &mut [f32]) -> Result<Status, StepError> {
        env::check_actions(self, actions)?;
        let mut typed = [Action::Idle; ATTACKERS];
        for (t, &a) in typed.iter_mut().zip(actions) {
            *t = Action::from_index(a).unwrap_or(Action::Idle);
        }
        self.step_typed(&typed, rewards)
    }

    fn observe(&self, agent: usize, out: &mut [f32]) -> Result<(), ObserveError> {
        let out = env::observation_slot(out, agent, ATTACKERS, OBS_LEN)?;
        self.write_observation(agent, out);
        Ok(())
    }

    fn is_over(&self) -> bool {
        Env::is_over(self)
    }

    fn digest(&self) -> u64 {
        let mut h = Fnv64::new();
        h.u32(self.steps);
        h.u8(self.over as u8);
        h.u8(self.end.map_or(0, |e| e.outcome().code()));
        for b in self.att.iter().chain(self.def.iter()) {
            for v in [b.pos[0], b.pos[1], b.vel[0], b.vel[1]] {
                h.u64(v.to_bits() as u64);
            }
        }
        for v in self.ball.pos.iter().chain(self.ball.vel.iter()) {
            h.u64(v.to_bits() as u64);
        }
        h.u8(self.owner_code());
        for s in self.sticky {
            h.u8(s);
        }
        for f in self.facing {
            h.u64(f[0].to_bits() as u64);
            h.u64(f[1].to_bits() as u64);
        }
        h.u8(self.kicker);
        h.u8(self.kick_age);
        h.u8(self.shot_live as u8 | (self.pass_live as u8) << 1 | (self.keeper_beaten as u8) << 2);
        h.u8(self.offside_flags);
        h.u8(self.last_touch);
        h.u64(self.focal[0].to_bits() as u64);
        h.u64(self.focal[1].to_bits() as u64);
        for (d, y) in self.shape.depth.iter().zip(self.shape.slot_y.iter()) {
            h.u64(d.to_bits() as u64);
            h.u64(y.to_bits() as u64);
        }
        h.u16(self.events.bits());
        h.u64(self.seed);
        for w in self.rng.state() {
            h.u64(w);
        }
        h.finish()
    }

    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result {
        self.render_text(out)
    }
}
