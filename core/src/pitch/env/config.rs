//! The environment's configuration: the default start, [`Config`] and its checks, the
//! errors of configuration and reset, and the fixed-point values derived from a
//! configuration once.

use crate::math::Fx;
use crate::pitch::reward::RewardConfig;
use crate::pitch::{ATTACKERS, Positions, Vec2};

/// The largest |x| and |y| of a start frame's points, GRF units: the players' reach in GRF
/// (calibration §6), inside the physics' clamp [`PLAYER_MAX`](crate::pitch::physics::PLAYER_MAX)
/// (58 m = 1.0662 u, 37.37 m = 0.44701 u) once converted to metres.
pub const START_MAX: Vec2 = [1.066, 0.447];

/// The default scenario ([`pitch::env`](super) docs, "Scenarios"), GRF units.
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
    /// The defaults of the [`pitch::env`](super) docs.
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
    /// A coordinate is outside |x| ≤ 1.066, |y| ≤ 0.447 ([`START_MAX`]).
    OutOfBounds,
    /// The holder is not an attacker index (0..4).
    NoSuchHolder(u8),
}

impl core::fmt::Display for ResetError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ResetError::NonFinite => f.write_str("a coordinate is not finite"),
            ResetError::OutOfBounds => write!(
                f,
                "a coordinate is outside |x| <= {}, |y| <= {}",
                START_MAX[0], START_MAX[1]
            ),
            ResetError::NoSuchHolder(h) => write!(f, "holder {h} is not an attacker (0..4)"),
        }
    }
}

pub(super) fn check_positions(p: &Positions, holder: Option<usize>) -> Result<(), ResetError> {
    let pts = p
        .attackers
        .iter()
        .chain(p.defenders.iter())
        .chain(core::iter::once(&p.ball));
    for q in pts {
        if !(q[0].is_finite() && q[1].is_finite()) {
            return Err(ResetError::NonFinite);
        }
        let [mx, my] = START_MAX;
        if !(q[0] >= -mx && q[0] <= mx && q[1] >= -my && q[1] <= my) {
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

/// Configuration values in fixed point (derived once).
#[derive(Clone, Copy, Debug)]
pub(super) struct Params {
    pub(super) run: Fx,
    pub(super) carrier_run: Fx,
    pub(super) sprint: Fx,
    pub(super) press_radius2: Fx,
    pub(super) shot_speed: Fx,
}

impl Params {
    pub(super) fn of(c: &Config) -> Params {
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
