//! Pen Football: two circles and a ball on a side-view pitch, tick for tick.
//!
//! Source: cheukhei-chu/pen-football-rl, `main/pen_football.py` (commit `f5c68ae5`, "a direct
//! and faithful translation of the Scratch football game"), with the wall-hit flags and the
//! recorded red position of cheukhei-chu/pen-football-rl-pro `main/pen_football.py`
//! (`64d9fe16`), as specified in `reference/pen-football.md` §1–§8 and §18. Physics state is
//! fixed point ([`Fx`], I32F32); observations are converted to `f32` at the end.
//!
//! Scratch stage coordinates: origin at the centre, y up, no dt (velocities are per tick).
//!
//! # Constants
//!
//! | name | value | meaning |
//! |---|---|---|
//! | [`GROUND_Y`] | −151 | lowest centre y of players and ball |
//! | [`CEILING_Y`] | 150 | highest centre y |
//! | [`WALL_X`] | 230 | centre-x clamp, both sides |
//! | kick distance | centre distance < 20 | tested as `dx² + dy² < 400` |
//! | jump / air jump | `vy = 12` | air jump only while `vy < 5`, once per airtime |
//! | gravity | 1 per tick | players and ball |
//! | player damping | `vx *= 0.9` after integration | top speed 9 stored, 10 per tick moved |
//! | ball drag | `vx *= 0.97` before integration | no vertical drag |
//! | bounce | `v *= −0.7` | walls, ground, ceiling |
//! | crossbar | `|x| > 205`, y = −40, from above | ball gets `vy = 5`, `vx = −5 sign(x)` |
//! | goal | `y < −40` and `|x| > 210` | x > 210: red scores; x < −210: blue scores |
//! | spawn | red (−200, −130), blue (200, −130), ball (0, 0) | all at rest, jump flags clear |
//! | round cap | [`MAX_TIME_STEPS`] = 1,800 | `truncated = time_steps >= 1800` |
//! | game end | [`WIN_SCORE`] = 10 goals | `terminated` |
//!
//! # Per-tick update order ([`Game::step`])
//!
//! 1. Player update, red then blue: `on_ground = y <= −151` (before motion); release the latch
//!    (jump not held → `can_double_jump = true`); jump (ground: `vy = 12`, set latch; air:
//!    `can_double_jump && vy < 5` → `vy = 12`, clear it; else `jump_failed`); right `vx += 1`,
//!    left `vx −= 1`; `vy −= 1`; `x += vx`; `y += vy`; `vx *= 0.9`; clamps (walls: `vx = 0`;
//!    ceiling: `vy = 0`; ground: `vy = 0` and both jump flags cleared); `move_towards_ball`
//!    (exactly one of left/right held, pointing at the ball's x of the previous tick).
//! 2. Ball update: kick test with the players' new state and the ball's previous position,
//!    red then blue (a kick **sets** `vx = (pvx·|dx|)/5 + dx/5`, `vy = pvy + 10`); `vy −= 1`;
//!    `vx *= 0.97`; `x += vx`; `y += vy`; walls; ground, ceiling; crossbar.
//! 3. Record the normalised ball position and red's normalised position (before any reset).
//! 4. Goal test, then round reset on a goal.
//! 5. `terminated` (a side has 10 goals); `time_steps += 1`; `truncated`.
//!
//! # Quirks (§18) and the presets
//!
//! [`Preset::Classic`] keeps every quirk (bit-for-bit the original up to fixed-point
//! rounding). [`Preset::Default`] changes only quirks 1 and 9.
//!
//! | # | quirk | `Classic` | `Default` |
//! |---|---|---|---|
//! | 1 | blue wins simultaneous touches (red's kick overwritten) | keep | the player whose centre is nearer the ball (squared distance, exact in fixed point) kicks; an exact tie applies the average of the two kicks — symmetric under mirroring |
//! | 2 | no player–player collision | keep | keep |
//! | 3 | kicks set the velocity and repeat every overlapping tick | keep | keep |
//! | 4 | player drag after integration (top speed 9, moves 10) | keep | keep |
//! | 5 | resting ball reports vy ≈ +0.41 | keep | keep |
//! | 6 | crossbar 205 ≠ goal 210 ≠ drawing; bar only from above | keep | keep |
//! | 7 | `jump_failed` on every airborne tick the key is held | keep | keep |
//! | 8 | `time_steps` not reset on round reset | keep | keep |
//! | 9 | observations unclipped; declared bound ±1.5 is wrong | declared ±1.5 ([`CLASSIC_OBS_BOUND`]) | correct per-component bounds ([`DEFAULT_OBS_BOUND`]); values never clipped |
//!
//! Quirks 10–17 concern drills, training, Elo and rendering, not this module's physics.
//!
//! # Submodules
//!
//! | module | what it holds |
//! |---|---|
//! | [`env`](mod@env) | the environment behind [`crate::Env`]: two-player, versus a bot, drills, curriculum; actions, observations, digest, render |
//! | [`drill`] | the eight drills of §11: start states (generated blocking shots), rewards, terminations |
//! | [`reward`] | the reward rules of §10 (`V1`, `Misc`, `Score`, shaped) |
//! | [`batch`] | batched stepping over caller slices with automatic resets |
//!
//! Fixed-point products and quotients (private helpers `scale`, `div_int`) are rounded on
//! the magnitude, so the physics is exactly mirror-symmetric (x → −x) in both presets; only
//! the classic tie rule breaks that symmetry. Errors against the float original are of the
//! order of 2⁻³² per operation (I32F32), far below the reference's 1e-4 tolerances.

use crate::math::Fx;

pub mod drill;
pub mod env;
pub mod reward;

pub use env::Env;

#[cfg(test)]
mod env_tests;
#[cfg(test)]
mod tests;

/// Lowest centre y of players and ball.
pub const GROUND_Y: Fx = Fx::const_from_int(-151);
/// Highest centre y.
pub const CEILING_Y: Fx = Fx::const_from_int(150);
/// Centre-x clamp, both sides.
pub const WALL_X: Fx = Fx::const_from_int(230);
/// `truncated` once `time_steps` reaches this.
pub const MAX_TIME_STEPS: u32 = 1800;
/// `terminated` once a side has this many goals.
pub const WIN_SCORE: u32 = 10;

const JUMP_VY: Fx = Fx::const_from_int(12);
const AIR_JUMP_MAX_VY: Fx = Fx::const_from_int(5);
const ONE: Fx = Fx::const_from_int(1);
const PLAYER_DAMPING: Fx = Fx::lit("0.9");
const BALL_DRAG: Fx = Fx::lit("0.97");
const BOUNCE: Fx = Fx::lit("0.7");
const KICK_DIST_SQ: Fx = Fx::const_from_int(400);
const KICK_VY: Fx = Fx::const_from_int(10);
const CROSSBAR_X: Fx = Fx::const_from_int(205);
const CROSSBAR_Y: Fx = Fx::const_from_int(-40);
const CROSSBAR_VY: Fx = Fx::const_from_int(5);
const CROSSBAR_VX: Fx = Fx::const_from_int(5);
const GOAL_X: Fx = Fx::const_from_int(210);
const GOAL_Y: Fx = Fx::const_from_int(-40);
const VEL_NORM: Fx = Fx::const_from_int(20);

/// The declared observation bound of the original (`Box(−1.5, 1.5)`), which ball vx/20
/// exceeds (quirk 9). Used by [`Preset::Classic`].
pub const CLASSIC_OBS_BOUND: [f32; 12] = [1.5; 12];

/// Per-component bounds that hold for every reachable state ([`Preset::Default`]):
/// |x|/230 ≤ 1; |y|/150 ≤ 151/150; player |vx| < 9 (+ rounding) → 0.46; player vy in
/// [−24, 11] (the longest fall is from the ceiling) → 1.25; ball |vx| < 0.97 · 40
/// (a kick gives |vx| < 9·20/5 + 20/5) → 1.94; ball vy in [−29, 21] → 1.5.
pub const DEFAULT_OBS_BOUND: [f32; 12] = [
    1.0, 1.007, 0.46, 1.25, 1.0, 1.007, 0.46, 1.25, 1.0, 1.007, 1.95, 1.5,
];

/// Per-component bounds that hold in the drills and the curriculum too. A drill's start
/// draws red's velocities from normal distributions (Box–Muller on 24-bit uniforms, so
/// |z| ≤ √(48 ln 2) = 5.77 standard deviations): red's |vx/20| ≤ 5.77 · 3/20 = 0.866 at the
/// start (play never raises it: damping takes it down towards 9/20), and a kick from such a
/// red gives the ball |vx| < 0.97 · (16.5 · 20/5 + 20/5) = 68 units, 3.4 normalised. The
/// ball's start vy (σ 5/20, at most 1.44) stays inside play's 1.5. Everything else as
/// [`DEFAULT_OBS_BOUND`].
pub const DRILL_OBS_BOUND: [f32; 12] = [
    1.0, 1.007, 0.87, 1.25, 1.0, 1.007, 0.46, 1.25, 1.0, 1.007, 3.5, 1.5,
];

/// `a · k` for `k >= 0`, rounded on the magnitude (mirror-symmetric in `a`).
#[inline]
fn scale(a: Fx, k: Fx) -> Fx {
    if a < Fx::ZERO { -((-a) * k) } else { a * k }
}

/// `a / n` for a positive integer `n`, rounded on the magnitude (mirror-symmetric).
///
/// Integer division of the raw bits truncates toward zero, which is exactly
/// `-((-a) / n)` for negative `a` and `a / n` otherwise in `fixed`'s own division, without its
/// 128-bit divide (the hot path of every kick and every observation).
#[inline]
fn div_int(a: Fx, n: i32) -> Fx {
    Fx::from_bits(a.to_bits() / n as i64)
}

/// A fixed-point value as the nearest `f32` (ties to even), like `to_num::<f32>()`: the cast
/// of the raw bits rounds correctly (Rust's integer-to-float rule) and the power-of-two scale
/// is exact, so both give the same bits; the cast is one instruction instead of a software
/// conversion.
#[inline]
fn to_f32(a: Fx) -> f32 {
    a.to_bits() as f32 * (1.0 / 4_294_967_296.0)
}

/// Fixed-point value to `f32` after dividing by `n` (an integer-valued constant).
#[inline]
fn norm(a: Fx, n: Fx) -> f32 {
    debug_assert!(n.frac() == Fx::ZERO && n > Fx::ZERO);
    to_f32(div_int(a, n.to_bits().wrapping_shr(32) as i32))
}

/// The keys one player holds during a tick, in the game's key space (no mirroring).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Keys {
    /// Move left (−x).
    pub left: bool,
    /// Move right (+x).
    pub right: bool,
    /// Jump.
    pub jump: bool,
}

impl Keys {
    /// No key held.
    pub const NONE: Keys = Keys {
        left: false,
        right: false,
        jump: false,
    };

    /// From the golden-value encoding: bit 1 = left, 2 = right, 4 = jump (other bits ignored).
    pub const fn from_bits(bits: u8) -> Keys {
        Keys {
            left: bits & 1 != 0,
            right: bits & 2 != 0,
            jump: bits & 4 != 0,
        }
    }

    /// The golden-value encoding: bit 1 = left, 2 = right, 4 = jump.
    pub const fn bits(self) -> u8 {
        (self.left as u8) | ((self.right as u8) << 1) | ((self.jump as u8) << 2)
    }

    /// Left and right swapped: an agent's own-frame keys as the game's keys for blue (§9).
    pub const fn mirrored(self) -> Keys {
        Keys {
            left: self.right,
            right: self.left,
            jump: self.jump,
        }
    }
}

/// One of the two players.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Side {
    /// Starts left, attacks the right goal.
    Red,
    /// Starts right, attacks the left goal.
    Blue,
}

/// A player circle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Player {
    /// Centre x.
    pub x: Fx,
    /// Centre y (up).
    pub y: Fx,
    /// Horizontal velocity, units per tick (stored after damping).
    pub vx: Fx,
    /// Vertical velocity, units per tick.
    pub vy: Fx,
    /// An air jump is available.
    pub can_double_jump: bool,
    /// Waiting for the jump key to be released after a ground jump.
    pub latch: bool,
}

impl Player {
    /// At rest at `(x, −130)` with both jump flags clear.
    pub const fn spawn(x: i32) -> Player {
        Player {
            x: Fx::const_from_int(x as i64),
            y: Fx::const_from_int(-130),
            vx: Fx::ZERO,
            vy: Fx::ZERO,
            can_double_jump: false,
            latch: false,
        }
    }
}

/// The ball.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ball {
    /// Centre x.
    pub x: Fx,
    /// Centre y (up).
    pub y: Fx,
    /// Horizontal velocity.
    pub vx: Fx,
    /// Vertical velocity.
    pub vy: Fx,
}

impl Ball {
    /// At rest at the centre (0, 0).
    pub const KICKOFF: Ball = Ball {
        x: Fx::ZERO,
        y: Fx::ZERO,
        vx: Fx::ZERO,
        vy: Fx::ZERO,
    };
}

/// Named rule sets.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Preset {
    /// The original, every quirk kept.
    Classic,
    /// The original with quirks 1 (tie rule) and 9 (observation bounds) changed.
    Default,
}

impl Preset {
    /// Every preset's name, for help texts and errors.
    pub const NAMES: [&'static str; 2] = ["classic", "default"];

    /// `classic` or `default`.
    pub const fn name(self) -> &'static str {
        match self {
            Preset::Classic => "classic",
            Preset::Default => "default",
        }
    }

    /// The preset of a name ([`Preset::name`]).
    pub fn from_name(name: &str) -> Option<Preset> {
        match name {
            "classic" => Some(Preset::Classic),
            "default" => Some(Preset::Default),
            _ => None,
        }
    }
}

/// How simultaneous touches are resolved (quirk 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum TouchTies {
    /// Red's kick, then blue's overwrites it.
    BlueWins,
    /// The nearer centre kicks; equal squared distances average the two kicks.
    Nearer,
}

/// The switchable rules.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rules {
    /// The preset these rules came from.
    pub preset: Preset,
    /// Quirk 1.
    pub touch_ties: TouchTies,
    /// Quirk 9: which observation bounds are declared (never enforced).
    pub obs_bounds: ObsBounds,
}

/// The declared observation bounds (quirk 9). Values are never clipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum ObsBounds {
    /// The original's `Box(−1.5, 1.5)` ([`CLASSIC_OBS_BOUND`]), exceeded by ball vx/20.
    Declared,
    /// Bounds every reachable state respects ([`DEFAULT_OBS_BOUND`]).
    Exact,
}

impl Rules {
    /// The declared bound of each observation component: `|obs[i]| <= bound[i]`.
    pub const fn obs_bound(&self) -> [f32; 12] {
        match self.obs_bounds {
            ObsBounds::Declared => CLASSIC_OBS_BOUND,
            ObsBounds::Exact => DEFAULT_OBS_BOUND,
        }
    }
}

impl Rules {
    /// The rules of a preset.
    pub const fn of(preset: Preset) -> Rules {
        match preset {
            Preset::Classic => Rules {
                preset,
                touch_ties: TouchTies::BlueWins,
                obs_bounds: ObsBounds::Declared,
            },
            Preset::Default => Rules {
                preset,
                touch_ties: TouchTies::Nearer,
                obs_bounds: ObsBounds::Exact,
            },
        }
    }
}

/// Per-player flags of one tick.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct PlayerEvents {
    /// The player's kick was applied to the ball (classic: whenever it touched).
    pub kicked: bool,
    /// Jump held but no jump possible.
    pub jump_failed: bool,
    /// Exactly one of left/right held, pointing toward the ball's x.
    pub move_towards_ball: bool,
}

/// What happened during one tick.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TickEvents {
    /// Red's flags.
    pub red: PlayerEvents,
    /// Blue's flags.
    pub blue: PlayerEvents,
    /// The side that scored this tick (the round was reset).
    pub scored: Option<Side>,
    /// The ball hit the left wall this tick.
    pub ball_hit_left_wall: bool,
    /// The ball hit the right wall this tick.
    pub ball_hit_right_wall: bool,
    /// Normalised ball (x/230, y/150) after the ball update, before any reset.
    pub ball_pos: [f32; 2],
    /// Normalised red (x/230, y/150) after the update, before any reset.
    pub red_pos: [f32; 2],
    /// A side has [`WIN_SCORE`] goals.
    pub terminated: bool,
    /// `time_steps >= MAX_TIME_STEPS` (after this tick's increment).
    pub truncated: bool,
    /// The tick counter after this tick.
    pub time_steps: u32,
}

/// The whole game state.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Game {
    /// The rules in force.
    pub rules: Rules,
    /// Red player.
    pub red: Player,
    /// Blue player.
    pub blue: Player,
    /// The ball.
    pub ball: Ball,
    /// Red's goals.
    pub score_red: u32,
    /// Blue's goals.
    pub score_blue: u32,
    /// Ticks since [`Game::new`] / [`Game::reset`]; not reset by a round reset (quirk 8).
    pub time_steps: u32,
}

/// The kick a player would give: `(vx, vy)`.
fn kick(player: &Player, ball: &Ball) -> (Fx, Fx) {
    let dx = ball.x - player.x;
    let vx = div_int(scale(player.vx, dx.abs()), 5) + div_int(dx, 5);
    (vx, player.vy + KICK_VY)
}

fn touches(player: &Player, ball: &Ball) -> Option<Fx> {
    let dx = ball.x - player.x;
    let dy = ball.y - player.y;
    let d2 = dx * dx + dy * dy;
    if d2 < KICK_DIST_SQ { Some(d2) } else { None }
}

fn update_player(p: &mut Player, keys: Keys, ball_x: Fx) -> PlayerEvents {
    // Written without branches on the keys: agents press keys at random, and mispredicted
    // branches cost three times the arithmetic (measured: 12 M ticks/s with random keys
    // against 35 M with constant keys). `&` and `|` on `bool` do not short-circuit, and the
    // selects compile to conditional moves. The order of the rules is §3's, unchanged.
    let on_ground = p.y <= GROUND_Y;
    // Release latch.
    let release = p.latch & !keys.jump;
    p.can_double_jump |= release;
    p.latch &= !release;
    // Jump.
    let ground_jump = keys.jump & on_ground;
    let air_jump = keys.jump & !on_ground & p.can_double_jump & (p.vy < AIR_JUMP_MAX_VY);
    let jumped = ground_jump | air_jump;
    p.vy = if jumped { JUMP_VY } else { p.vy };
    p.latch |= ground_jump;
    p.can_double_jump &= !air_jump;
    let jump_failed = keys.jump & !jumped;
    // Horizontal input: right +1, left -1, both cancel.
    p.vx += Fx::from_bits((keys.right as i64 - keys.left as i64) << 32);
    // Gravity, integration, damping after integration.
    p.vy -= ONE;
    p.x += p.vx;
    p.y += p.vy;
    p.vx = scale(p.vx, PLAYER_DAMPING);
    // Clamps.
    let right_wall = p.x > WALL_X;
    let left_wall = p.x < -WALL_X;
    p.x = if right_wall {
        WALL_X
    } else if left_wall {
        -WALL_X
    } else {
        p.x
    };
    p.vx = if right_wall | left_wall {
        Fx::ZERO
    } else {
        p.vx
    };
    let ceiling = p.y > CEILING_Y;
    p.y = if ceiling { CEILING_Y } else { p.y };
    p.vy = if ceiling { Fx::ZERO } else { p.vy };
    let ground = p.y < GROUND_Y;
    p.y = if ground { GROUND_Y } else { p.y };
    p.vy = if ground { Fx::ZERO } else { p.vy };
    p.can_double_jump &= !ground;
    p.latch &= !ground;
    let move_towards_ball =
        (keys.right & !keys.left & (ball_x > p.x)) | (keys.left & !keys.right & (ball_x < p.x));
    PlayerEvents {
        kicked: false,
        jump_failed,
        move_towards_ball,
    }
}

impl Game {
    /// A fresh game (scores and `time_steps` zero, kickoff positions).
    pub const fn new(preset: Preset) -> Game {
        Game {
            rules: Rules::of(preset),
            red: Player::spawn(-200),
            blue: Player::spawn(200),
            ball: Ball::KICKOFF,
            score_red: 0,
            score_blue: 0,
            time_steps: 0,
        }
    }

    /// The whole game back to its start (scores and `time_steps` too), rules kept.
    pub fn reset(&mut self) {
        *self = Game::new(self.rules.preset).with_rules(self.rules);
    }

    /// Same state, other rules.
    pub const fn with_rules(mut self, rules: Rules) -> Game {
        self.rules = rules;
        self
    }

    /// Kickoff positions, all at rest, jump flags clear; scores and `time_steps` kept.
    pub fn reset_round(&mut self) {
        self.red = Player::spawn(-200);
        self.blue = Player::spawn(200);
        self.ball = Ball::KICKOFF;
    }

    /// One tick with the keys each player holds (game key space: no mirroring).
    pub fn step(&mut self, red: Keys, blue: Keys) -> TickEvents {
        let ball_x = self.ball.x;
        let mut red_ev = update_player(&mut self.red, red, ball_x);
        let mut blue_ev = update_player(&mut self.blue, blue, ball_x);

        // Kicks: players' new state, ball's previous position.
        let red_touch = touches(&self.red, &self.ball);
        let blue_touch = touches(&self.blue, &self.ball);
        match self.rules.touch_ties {
            TouchTies::BlueWins => {
                if red_touch.is_some() {
                    (self.ball.vx, self.ball.vy) = kick(&self.red, &self.ball);
                    red_ev.kicked = true;
                }
                if blue_touch.is_some() {
                    (self.ball.vx, self.ball.vy) = kick(&self.blue, &self.ball);
                    blue_ev.kicked = true;
                }
            }
            TouchTies::Nearer => match (red_touch, blue_touch) {
                (Some(dr), Some(db)) if dr == db => {
                    let (rx, ry) = kick(&self.red, &self.ball);
                    let (bx, by) = kick(&self.blue, &self.ball);
                    self.ball.vx = div_int(rx + bx, 2);
                    self.ball.vy = div_int(ry + by, 2);
                    red_ev.kicked = true;
                    blue_ev.kicked = true;
                }
                (Some(dr), Some(db)) => {
                    if dr < db {
                        (self.ball.vx, self.ball.vy) = kick(&self.red, &self.ball);
                        red_ev.kicked = true;
                    } else {
                        (self.ball.vx, self.ball.vy) = kick(&self.blue, &self.ball);
                        blue_ev.kicked = true;
                    }
                }
                (Some(_), None) => {
                    (self.ball.vx, self.ball.vy) = kick(&self.red, &self.ball);
                    red_ev.kicked = true;
                }
                (None, Some(_)) => {
                    (self.ball.vx, self.ball.vy) = kick(&self.blue, &self.ball);
                    blue_ev.kicked = true;
                }
                (None, None) => {}
            },
        }

        let b = &mut self.ball;
        b.vy -= ONE;
        b.vx = scale(b.vx, BALL_DRAG);
        b.x += b.vx;
        b.y += b.vy;
        let mut hit_left = false;
        let mut hit_right = false;
        if b.x > WALL_X {
            b.x = WALL_X;
            b.vx = -scale(b.vx, BOUNCE);
            hit_right = true;
        } else if b.x < -WALL_X {
            b.x = -WALL_X;
            b.vx = -scale(b.vx, BOUNCE);
            hit_left = true;
        }
        if b.y < GROUND_Y {
            b.y = GROUND_Y;
            b.vy = -scale(b.vy, BOUNCE);
        }
        if b.y > CEILING_Y {
            b.y = CEILING_Y;
            b.vy = -scale(b.vy, BOUNCE);
        }
        if b.x.abs() > CROSSBAR_X && b.y > CROSSBAR_Y && b.y + b.vy <= CROSSBAR_Y {
            b.y = CROSSBAR_Y;
            b.vy = CROSSBAR_VY;
            b.vx = -(CROSSBAR_VX * b.x.signum());
        }

        let ball_pos = [norm(self.ball.x, WALL_X), norm(self.ball.y, CEILING_Y)];
        let red_pos = [norm(self.red.x, WALL_X), norm(self.red.y, CEILING_Y)];

        let mut scored = None;
        if self.ball.y < GOAL_Y {
            if self.ball.x > GOAL_X {
                self.score_red += 1;
                scored = Some(Side::Red);
            } else if self.ball.x < -GOAL_X {
                self.score_blue += 1;
                scored = Some(Side::Blue);
            }
        }
        if scored.is_some() {
            self.reset_round();
        }
        let terminated = self.score_red >= WIN_SCORE || self.score_blue >= WIN_SCORE;
        self.time_steps += 1;
        TickEvents {
            red: red_ev,
            blue: blue_ev,
            scored,
            ball_hit_left_wall: hit_left,
            ball_hit_right_wall: hit_right,
            ball_pos,
            red_pos,
            terminated,
            truncated: self.time_steps >= MAX_TIME_STEPS,
            time_steps: self.time_steps,
        }
    }

    /// FNV-1a digest of the physics state: preset, then red, blue (x, y, vx, vy as the raw
    /// I32F32 bits, little-endian i64; the two jump flags as bytes), the ball (x, y, vx,
    /// vy), the scores and `time_steps` (u32). What recorded games (`.slpt`) store.
    pub fn digest(&self) -> u64 {
        let mut h = crate::trace::Fnv64::new();
        h.u8(match self.rules.preset {
            Preset::Classic => 0,
            Preset::Default => 1,
        });
        for p in [&self.red, &self.blue] {
            for v in [p.x, p.y, p.vx, p.vy] {
                h.u64(v.to_bits() as u64);
            }
            h.u8(p.can_double_jump as u8);
            h.u8(p.latch as u8);
        }
        for v in [self.ball.x, self.ball.y, self.ball.vx, self.ball.vy] {
            h.u64(v.to_bits() as u64);
        }
        h.u32(self.score_red);
        h.u32(self.score_blue);
        h.u32(self.time_steps);
        h.finish()
    }

    /// The internal 12-dim observation (§8): red, blue, ball, each
    /// `x/230, y/150, vx/20, vy/20`, divided in fixed point, then converted to `f32`.
    pub fn observation(&self, out: &mut [f32; 12]) {
        let objs = [
            (self.red.x, self.red.y, self.red.vx, self.red.vy),
            (self.blue.x, self.blue.y, self.blue.vx, self.blue.vy),
            (self.ball.x, self.ball.y, self.ball.vx, self.ball.vy),
        ];
        for (i, (x, y, vx, vy)) in objs.into_iter().enumerate() {
            out[4 * i] = norm(x, WALL_X);
            out[4 * i + 1] = norm(y, CEILING_Y);
            out[4 * i + 2] = norm(vx, VEL_NORM);
            out[4 * i + 3] = norm(vy, VEL_NORM);
        }
    }

    /// One side's observation: red gets the internal one; blue gets
    /// `[blue, red, ball]` with x and vx negated (§8), so both see themselves first,
    /// attacking toward +x.
    pub fn observation_for(&self, side: Side, out: &mut [f32; 12]) {
        let mut o = [0.0f32; 12];
        self.observation(&mut o);
        match side {
            Side::Red => *out = o,
            Side::Blue => {
                let order = [4usize, 0, 8];
                for (slot, &src) in order.iter().enumerate() {
                    out[4 * slot] = -o[src];
                    out[4 * slot + 1] = o[src + 1];
                    out[4 * slot + 2] = -o[src + 2];
                    out[4 * slot + 3] = o[src + 3];
                }
            }
        }
    }
}

/// The `atulPolicy` baseline (§12) on the agent's own observation: right when the ball's
/// |vy/20| < 0.2 and the ball is ahead (`obs[8] > obs[0]`), else nothing. The keys are in
/// the agent's own frame: for blue, pass them through [`Keys::mirrored`].
pub fn atul(obs: &[f32; 12]) -> Keys {
    if crate::math::abs(obs[11]) < 0.2 && obs[8] > obs[0] {
        Keys {
            left: false,
            right: true,
            jump: false,
        }
    } else {
        Keys::NONE
    }
}
