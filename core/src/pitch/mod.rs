//! Top-down football on the Google Research Football geometry: the 4-vs-8 attacking scenario
//! of Wakabayashi, Yamazaki and Ohara (ICAART 2025) and its relative positional features
//! (`reference/pitch-irl.md`, `reference/pitch-calibration.md`).
//!
//! This module holds the shared vocabulary (geometry, the 12 actions, player positions),
//! the relative positional features ([`features`]) and the environment: fixed-point physics
//! calibrated on GRF's engine ([`physics`]), the rule-based defence ([`defence`]), the basic
//! reward ([`reward`]) and the 4-vs-8 scenario behind [`crate::Env`] ([`env`](mod@env)).
//!
//! Coordinates are GRF's: x in [-1, 1] (the attacked goal at x = +1), y in [-0.42, 0.42]
//! growing downwards, the goal mouth |y| <= 0.044; 10 environment steps per second. The
//! physics works in engine metres (x · 54.4, y · 83.6: GRF's frame is not isotropic,
//! `reference/pitch-calibration.md` §0).
//!
//! | module | what it holds |
//! |---|---|
//! | [`features`] | relative positional features (Table 1 of the seed paper) |
//! | [`physics`] | players and ball in fixed point, one call per 0.1 s step |
//! | [`defence`] | GRF-like built-in defence: formation, pressing, marking, keeper |
//! | [`grid`] | the 5 × 8 half-court grid (rows along x, columns along y) and its one cell function |
//! | [`reward`] | the basic reward terms and the shot-rate weights on that grid |
//! | [`env`](mod@env) | the scenario: reset (default or a demonstration frame), step, 61-dim observation, digest, render; the table "GRF measured vs this engine" |

/// A fixed-point literal, evaluated at compile time (`Fx::lit` outside a const context
/// parses its string at run time).
macro_rules! fx {
    ($s:literal) => {
        const { $crate::math::Fx::lit($s) }
    };
}

use crate::math::Fx;

pub mod defence;
pub mod env;
pub mod features;
pub mod grid;
pub mod heuristic;
pub mod physics;
pub mod reward;

pub use env::Env;

#[cfg(test)]
mod tests;

/// Metres per GRF unit along x: GRF's `X_FIELD_SCALE`, **54.4 m** (the engine's x in metres is
/// x · 54.4). This is the definition; [`X_SCALE`] and [`X_SCALE_FX`] are the same value in
/// f32 and in fixed point (a test checks that they agree). In f64 for the hosts, which map
/// data in f64 (`soccerlab_std::pitch::prep::Mapping::Grf`).
pub const X_SCALE_F64: f64 = 54.4;
/// Metres per GRF unit along y: GRF's `|Y_FIELD_SCALE|`, **83.6 m** (y keeps GRF's downward
/// orientation). The definition, as [`X_SCALE_F64`] is for x.
pub const Y_SCALE_F64: f64 = 83.6;
/// [`X_SCALE_F64`] in f32: metres per GRF unit along x (observations, features, statistics).
pub const X_SCALE: f32 = X_SCALE_F64 as f32;
/// [`Y_SCALE_F64`] in f32: metres per GRF unit along y.
pub const Y_SCALE: f32 = Y_SCALE_F64 as f32;
/// [`X_SCALE_F64`] in fixed point: metres per GRF unit along x (the physics' conversions).
pub const X_SCALE_FX: Fx = Fx::lit("54.4");
/// [`Y_SCALE_F64`] in fixed point: metres per GRF unit along y.
pub const Y_SCALE_FX: Fx = Fx::lit("83.6");
/// Index of the goalkeeper among the defenders.
pub const KEEPER: usize = 7;

/// Who has the ball.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum Owner {
    /// Nobody (a pass, a shot or a loose ball).
    #[default]
    Free,
    /// An attacker (0..4).
    Attacker(u8),
    /// A defender (0..8, 7 the keeper).
    Defender(u8),
}

/// Half length of the pitch, GRF units (x in [-1, 1]; the goal lines at x = ±1).
pub const HALF_LENGTH: f32 = 1.0;
/// Half width of the pitch, GRF units (y in [-0.42, 0.42]; the touchlines at y = ±0.42).
pub const HALF_WIDTH: f32 = 0.42;
/// Half width of the goal mouth, GRF units (|y| <= 0.044).
pub const GOAL_HALF_WIDTH: f32 = 0.044;
/// Environment steps per second of engine time.
pub const STEPS_PER_SECOND: u32 = 10;
/// Attackers in the scenario (the learners).
pub const ATTACKERS: usize = 4;
/// Defenders in the scenario (7 outfield players and the goalkeeper, last).
pub const DEFENDERS: usize = 8;

/// A point or a vector on the pitch, `[x, y]`.
pub type Vec2 = [f32; 2];

/// The 12 actions of the seed paper and of Fujii et al.: GRF's indices
/// {0, 1, 2, 3, 4, 5, 6, 7, 8, 10, 11, 12} renumbered 0..12 in that order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Action {
    /// Stand (GRF 0).
    Idle = 0,
    /// Move towards -x (GRF 1).
    Left = 1,
    /// -x, -y (GRF 2).
    TopLeft = 2,
    /// -y (GRF 3).
    Top = 3,
    /// +x, -y (GRF 4).
    TopRight = 4,
    /// +x (GRF 5).
    Right = 5,
    /// +x, +y (GRF 6).
    BottomRight = 6,
    /// +y (GRF 7).
    Bottom = 7,
    /// -x, +y (GRF 8).
    BottomLeft = 8,
    /// High pass (GRF 10).
    HighPass = 9,
    /// Short (ground) pass (GRF 11).
    ShortPass = 10,
    /// Shot at the goal (GRF 12).
    Shot = 11,
}

impl Action {
    /// All actions in index order.
    pub const ALL: [Action; 12] = [
        Action::Idle,
        Action::Left,
        Action::TopLeft,
        Action::Top,
        Action::TopRight,
        Action::Right,
        Action::BottomRight,
        Action::Bottom,
        Action::BottomLeft,
        Action::HighPass,
        Action::ShortPass,
        Action::Shot,
    ];

    /// The action of an index, `None` when out of range.
    pub const fn from_index(i: u32) -> Option<Action> {
        if i < 12 {
            Some(Action::ALL[i as usize])
        } else {
            None
        }
    }

    /// The index (0..12).
    pub const fn index(self) -> u32 {
        self as u32
    }

    /// The action's name (`idle`, `top_right`, `short_pass`, `shot`, …).
    pub const fn name(self) -> &'static str {
        match self {
            Action::Idle => "idle",
            Action::Left => "left",
            Action::TopLeft => "top_left",
            Action::Top => "top",
            Action::TopRight => "top_right",
            Action::Right => "right",
            Action::BottomRight => "bottom_right",
            Action::Bottom => "bottom",
            Action::BottomLeft => "bottom_left",
            Action::HighPass => "high_pass",
            Action::ShortPass => "short_pass",
            Action::Shot => "shot",
        }
    }

    /// The GRF action index.
    pub const fn grf_index(self) -> u32 {
        match self {
            Action::HighPass => 10,
            Action::ShortPass => 11,
            Action::Shot => 12,
            a => a as u32,
        }
    }

    /// The unit direction of a move (`None` for idle, passes and the shot).
    pub fn direction(self) -> Option<Vec2> {
        const D: f32 = core::f32::consts::FRAC_1_SQRT_2;
        Some(match self {
            Action::Left => [-1.0, 0.0],
            Action::TopLeft => [-D, -D],
            Action::Top => [0.0, -1.0],
            Action::TopRight => [D, -D],
            Action::Right => [1.0, 0.0],
            Action::BottomRight => [D, D],
            Action::Bottom => [0.0, 1.0],
            Action::BottomLeft => [-D, D],
            _ => return None,
        })
    }
}

/// Where everyone is at one moment, in the attacking team's frame (it attacks +x).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Positions {
    /// The four attackers.
    pub attackers: [Vec2; ATTACKERS],
    /// The eight defenders; index 7 is the goalkeeper.
    pub defenders: [Vec2; DEFENDERS],
    /// The ball (on the ground plane).
    pub ball: Vec2,
}
