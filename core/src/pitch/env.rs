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

use super::defence::{self, Shape, View};
use super::physics::{
    self, Ball, Body, V2, ZERO, add, dist2, div, len2, scale, segment_dist2, sub, to_f32, unit,
};
use super::reward::{self, Events, RewardConfig};
use super::{ATTACKERS, Action, DEFENDERS, KEEPER, Owner, Positions, X_SCALE, Y_SCALE};
use crate::env::{self, Bounds, ObserveError, Status, StepError};
use crate::math::Fx;
use crate::rng::{Purpose, Rng};
use crate::trace::Fnv64;

/// Observation length.
pub const OBS_LEN: usize = 61;
/// Actions per agent.
pub const ACTIONS: u32 = 12;
/// Players on the pitch.
pub const PLAYERS: usize = ATTACKERS + DEFENDERS;

/// The default scenario (module docs, "Scenarios"), GRF units.
pub const DEFAULT_START: Positions = Positions {
    attackers: [[0.74, 0.22], [0.82, 0.01], [0.80, -0.08], [0.64, 0.04]],
    defenders: [
        [0.83, 0.16],
        [0.84, 0.05],
        [0.84, -0.05],
        [0.82, -0.15],
        [0.71, 0.14],
        [0.70, 0.01],
        [0.71, -0.11],
        [0.99, 0.01],
    ],
    ball: [0.745, 0.22],
};

/// The environment's configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// The start of [`crate::Env::reset`].
    pub start: Positions,
    /// The holder at the start (`None`: the attacker nearest the ball).
    pub start_holder: Option<u8>,
    /// Truncation length in steps (default 100).
    pub max_steps: u32,
    /// Attackers' running speed, m/s (default 5.0; GRF's sprint is 8.0).
    pub attacker_speed: f32,
    /// The carrier's top speed, m/s (default 7.6, the carriers' sprint plateau).
    pub carrier_speed_cap: f32,
    /// Defenders' sprint speed, m/s (default 8.0).
    pub defender_sprint: f32,
    /// GRF's opponent difficulty θ in [0, 1], scaling the press radius (default 0.6).
    pub difficulty: f32,
    /// Factor on the tackle hazard (default 1).
    pub tackle_scale: f32,
    /// Shot launch speed (horizontal), m/s (default 34.7: after one step of air drag the
    /// ball covers 32.9 m/s, GRF's measured release of 33.0 m/s, which is measured over
    /// the steps after the kick).
    pub shot_speed: f32,
    /// Offside rule (default on).
    pub offside: bool,
    /// The reward.
    pub reward: RewardConfig,
}

impl Config {
    /// The defaults of the module docs.
    pub const DEFAULT: Config = Config {
        start: DEFAULT_START,
        start_holder: None,
        max_steps: 100,
        attacker_speed: 5.0,
        carrier_speed_cap: 7.6,
        defender_sprint: 8.0,
        difficulty: 0.6,
        tackle_scale: 1.0,
        shot_speed: 34.7,
        offside: true,
        reward: RewardConfig::DEFAULT,
    };

    /// Checks the configuration.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.max_steps == 0 {
            return Err(ConfigError::ZeroMaxSteps);
        }
        let speeds = [
            self.attacker_speed,
            self.carrier_speed_cap,
            self.defender_sprint,
            self.shot_speed,
        ];
        if speeds
            .iter()
            .any(|s| !(s.is_finite() && *s >= 0.0 && *s <= 60.0))
        {
            return Err(ConfigError::Speed);
        }
        if !(self.difficulty >= 0.0 && self.difficulty <= 1.0) {
            return Err(ConfigError::Difficulty);
        }
        if !(self.tackle_scale >= 0.0 && self.tackle_scale <= 20.0) {
            return Err(ConfigError::TackleScale);
        }
        if !self.reward.is_finite() {
            return Err(ConfigError::Reward);
        }
        check_positions(&self.start, self.start_holder.map(|h| h as usize))
            .map_err(ConfigError::Start)?;
        Ok(())
    }
}

impl Default for Config {
    fn default() -> Self {
        Config::DEFAULT
    }
}

/// Why a configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// `max_steps` is 0.
    ZeroMaxSteps,
    /// A speed is not in [0, 60] m/s.
    Speed,
    /// The difficulty is not in [0, 1].
    Difficulty,
    /// The tackle scale is not in [0, 20].
    TackleScale,
    /// A reward weight or grid value is not finite.
    Reward,
    /// The start positions.
    Start(ResetError),
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::ZeroMaxSteps => f.write_str("max_steps must be at least 1"),
            ConfigError::Speed => f.write_str("speeds must be finite, in [0, 60] m/s"),
            ConfigError::Difficulty => f.write_str("difficulty must be in [0, 1]"),
            ConfigError::TackleScale => f.write_str("tackle_scale must be in [0, 20]"),
            ConfigError::Reward => f.write_str("reward weights and grid must be finite"),
            ConfigError::Start(e) => write!(f, "start positions: {e}"),
        }
    }
}

/// Why a start frame was refused (the state is unchanged).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResetError {
    /// A coordinate is NaN or infinite.
    NonFinite,
    /// A coordinate is outside |x| ≤ 1.066, |y| ≤ 0.447 (the players' reach in GRF).
    OutOfBounds,
    /// The holder is not an attacker index (0..4).
    NoSuchHolder(u8),
}

impl core::fmt::Display for ResetError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ResetError::NonFinite => f.write_str("a coordinate is not finite"),
            ResetError::OutOfBounds => {
                f.write_str("a coordinate is outside |x| <= 1.066, |y| <= 0.447")
            }
            ResetError::NoSuchHolder(h) => write!(f, "holder {h} is not an attacker (0..4)"),
        }
    }
}

fn check_positions(p: &Positions, holder: Option<usize>) -> Result<(), ResetError> {
    let pts = p
        .attackers
        .iter()
        .chain(p.defenders.iter())
        .chain(core::iter::once(&p.ball));
    for q in pts {
        if !(q[0].is_finite() && q[1].is_finite()) {
            return Err(ResetError::NonFinite);
        }
        if !(q[0] >= -1.066 && q[0] <= 1.066 && q[1] >= -0.447 && q[1] <= 0.447) {
            return Err(ResetError::OutOfBounds);
        }
    }
    if let Some(h) = holder
        && h >= ATTACKERS
    {
        return Err(ResetError::NoSuchHolder(h.min(255) as u8));
    }
    Ok(())
}

/// How an episode ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// Goal scored.
    Goal,
    /// Own goal.
    Conceded,
    /// A defender has the ball.
    Lost,
    /// A pass reached an offside attacker.
    Offside,
    /// The ball left the pitch.
    Out,
    /// The step limit.
    Truncated,
}

impl Outcome {
    /// `goal`, `conceded`, `lost`, `offside`, `out`, `truncated`.
    pub const fn name(self) -> &'static str {
        match self {
            Outcome::Goal => "goal",
            Outcome::Conceded => "conceded",
            Outcome::Lost => "lost",
            Outcome::Offside => "offside",
            Outcome::Out => "out",
            Outcome::Truncated => "truncated",
        }
    }

    const fn code(self) -> u8 {
        match self {
            Outcome::Goal => 1,
            Outcome::Conceded => 2,
            Outcome::Lost => 3,
            Outcome::Offside => 4,
            Outcome::Out => 5,
            Outcome::Truncated => 6,
        }
    }
}

/// Configuration values in fixed point (derived once).
#[derive(Clone, Copy, Debug)]
struct Params {
    run: Fx,
    carrier_run: Fx,
    sprint: Fx,
    press_radius2: Fx,
    shot_speed: Fx,
}

impl Params {
    fn of(c: &Config) -> Params {
        let f = |x: f32| Fx::from_num(x);
        let run = f(c.attacker_speed);
        let cap = f(c.carrier_speed_cap);
        let press = f(15.0 * (0.3 + 0.7 * c.difficulty));
        Params {
            run,
            carrier_run: run.min(cap),
            sprint: f(c.defender_sprint),
            press_radius2: press * press,
            shot_speed: f(c.shot_speed),
        }
    }
}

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
/// Probability that the keeper holds a shot (or any fast ball) passing within 1 m of him.
const KEEPER_SAVE_NEAR: f32 = 0.6;
/// The same for one passing 1–2.2 m from him (a dive).
const KEEPER_SAVE_DIVE: f32 = 0.35;
const NONE: u8 = 255;

/// Tackle hazard by nearest-defender distance: (squared upper bound in m², probability).
const TACKLE: [(Fx, f32); 5] = [
    (fx!("0.5625"), 0.044),
    (Fx::ONE, 0.033),
    (fx!("2.25"), 0.023),
    (Fx::const_from_int(4), 0.0094),
    (Fx::const_from_int(9), 0.0011),
];

/// The per-step probability that a defender at squared distance `d2` (m²) from the carrier
/// (the nearest defender) wins the ball, before [`Config::tackle_scale`]: the calibrated
/// hazard table (module docs, "Possession").
pub fn tackle_hazard(d2: Fx) -> f32 {
    TACKLE
        .iter()
        .find(|(r2, _)| d2 < *r2)
        .map_or(0.0, |(_, q)| *q)
}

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
    outcome: Option<Outcome>,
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
        Fx::from_num(p[0]) * fx!("54.4"),
        Fx::from_num(p[1]) * fx!("83.6"),
    ]
}

const INV_X: f32 = 1.0 / X_SCALE;
const INV_Y: f32 = 1.0 / Y_SCALE;

/// Metres to GRF units.
#[inline]
fn to_u(p: V2) -> [f32; 2] {
    [to_f32(p[0]) * INV_X, to_f32(p[1]) * INV_Y]
}

/// A uniform value in [−1, 1), fixed point.
#[inline]
fn uniform_pm1(rng: &mut Rng) -> Fx {
    Fx::from_bits(((rng.next_u32() as i32) as i64) << 1)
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
            outcome: None,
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
        self.outcome = None;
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
        self.outcome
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

    fn place_ball_at_feet(&mut self, i: usize) {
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
    fn kick(&mut self, i: usize, a: Action, ev: &mut Events) {
        let from = self.ball.xy();
        self.owner = Owner::Free;
        self.kicker = i as u8;
        self.kick_age = 0;
        self.last_touch = i as u8;
        self.offside_flags = 0;
        self.keeper_beaten = false;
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
                    Fx::const_from_int(55),
                    aim_y + uniform_pm1(&mut self.rng) * SHOT_SPREAD,
                ];
                let u = (uniform_pm1(&mut self.rng) + Fx::ONE) / 2;
                let vz = SHOT_VZ_MIN + SHOT_VZ_RANGE * u * u;
                let v = physics::with_len(sub(target, from), self.p.shot_speed);
                self.ball.vel = [v[0], v[1], vz];
                self.shot_live = true;
                self.pass_live = false;
                let u = to_u(self.att[i].pos);
                ev.shot = Some((i as u8, self.cfg.reward.shot_weight(u[0], u[1])));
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
            self.outcome = outcome;
        }
        // 7. Rewards.
        let mut r = [0.0f32; ATTACKERS];
        reward::rewards(&self.cfg.reward, &ev, &mut r);
        rewards[..ATTACKERS].copy_from_slice(&r);
        self.events = ev;
        status
    }

    /// The tackle draw against carrier `c`: the winning defender.
    fn tackle(&mut self, c: usize) -> Option<usize> {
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
    fn free_ball(&mut self, ev: &mut Events) -> Option<Outcome> {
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

    /// Who touches the ball on its path `a → b` this step (module docs, "Possession").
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

    /// Writes the text picture (module docs).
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

/// Proven bounds of the observation (GRF units; the ball's z in metres), what
/// [`crate::Env::observation_bounds`] reports:
///
/// - players (0–43): clamped to |x| ≤ 58 m, |y| ≤ 37.37 m ([`physics::PLAYER_MAX`]),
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
        Ok(())
    }

    fn is_over(&self) -> bool {
        Env::is_over(self)
    }

    fn digest(&self) -> u64 {
        let mut h = Fnv64::new();
        h.u32(self.steps);
        h.u8(self.over as u8);
        h.u8(self.outcome.map_or(0, |o| o.code()));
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
