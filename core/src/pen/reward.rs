//! Per-tick rewards of the two-player and versus settings (`reference/pen-football.md` §10).
//!
//! Every reward is `r = w_S·S + w_K·K + w_M·M − w_J·J` for one side, where
//!
//! - `S` is the zero-sum goal term: +1 when the side scored this tick, −1 when the other side
//!   scored, 0 otherwise;
//! - `K` = 1 when the side's kick was applied this tick (kicks repeat while overlapping, §4);
//! - `M` = 1 when exactly one of left/right was held and it pointed at the ball (§3 step 7);
//! - `J` = 1 when jump was held but no jump was possible (§3 step 3, quirk 7).
//!
//! | variant | `w_S` | `w_K` | `w_M` | `w_J` | source |
//! |---|---|---|---|---|---|
//! | [`Reward::V1`] | 100 | 50 | 0 | 20 | `main/pen_football.py` @5488a250 |
//! | [`Reward::Misc`] | 100 | 10 | 0.1 | 1 | "misc rewards", `main/multiagent.py` @dda7e4d5 |
//! | [`Reward::Score`] | 100 | 0 | 0 | 0 | "score reward", the latest `main/multiagent.py` |
//! | [`Reward::Shaped`] | any | any | any | any | the paper's shaped reward; [`Reward::PAPER`] = (100, 10, 0.1, 1) |
//!
//! The sum is evaluated in `f32` in exactly that order (no fused multiply-add), so it is the
//! same on every target. Drills have their own rewards ([`super::drill`]).

use super::{Side, TickEvents};

/// A reward rule for the two-player and versus settings.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Reward {
    /// ±100 per goal, +50 per kick, −20 per failed jump.
    V1,
    /// ±100 per goal, +10 per kick, +0.1 per move toward the ball, −1 per failed jump.
    Misc,
    /// ±100 per goal only (the default: the latest original).
    #[default]
    Score,
    /// `w_s·S + w_k·K + w_m·M − w_j·J`.
    Shaped {
        /// Weight of the zero-sum goal term (±1).
        w_s: f32,
        /// Weight of the kick flag.
        w_k: f32,
        /// Weight of the move-toward-ball flag.
        w_m: f32,
        /// Weight of the failed-jump flag (subtracted).
        w_j: f32,
    },
}

/// Why a reward rule was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RewardError {
    /// A weight is NaN or infinite.
    NonFiniteWeight,
}

impl core::fmt::Display for RewardError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            RewardError::NonFiniteWeight => f.write_str("reward weights must be finite"),
        }
    }
}

impl Reward {
    /// The paper's shaped reward: `100·S + 10·K + 0.1·M − 1·J`.
    pub const PAPER: Reward = Reward::Shaped {
        w_s: 100.0,
        w_k: 10.0,
        w_m: 0.1,
        w_j: 1.0,
    };

    /// The named rules' names, for help texts.
    pub const NAMES: [&'static str; 4] = ["score", "misc", "v1", "paper"];

    /// The rule of a name: `score`, `misc`, `v1`, or `paper` ([`Reward::PAPER`]).
    pub fn from_name(name: &str) -> Option<Reward> {
        match name {
            "score" => Some(Reward::Score),
            "misc" => Some(Reward::Misc),
            "v1" => Some(Reward::V1),
            "paper" => Some(Reward::PAPER),
            _ => None,
        }
    }

    /// The rule's name (`shaped` for weights other than the paper's).
    pub fn name(&self) -> &'static str {
        match *self {
            Reward::V1 => "v1",
            Reward::Misc => "misc",
            Reward::Score => "score",
            r if r == Reward::PAPER => "paper",
            Reward::Shaped { .. } => "shaped",
        }
    }

    /// `[w_s, w_k, w_m, w_j]`.
    pub const fn weights(&self) -> [f32; 4] {
        match *self {
            Reward::V1 => [100.0, 50.0, 0.0, 20.0],
            Reward::Misc => [100.0, 10.0, 0.1, 1.0],
            Reward::Score => [100.0, 0.0, 0.0, 0.0],
            Reward::Shaped { w_s, w_k, w_m, w_j } => [w_s, w_k, w_m, w_j],
        }
    }

    /// Checks that every weight is finite.
    pub fn validate(&self) -> Result<(), RewardError> {
        if self.weights().iter().all(|w| w.is_finite()) {
            Ok(())
        } else {
            Err(RewardError::NonFiniteWeight)
        }
    }

    /// The reward of `side` for one tick.
    #[inline]
    pub fn of(&self, ev: &TickEvents, side: Side) -> f32 {
        let [w_s, w_k, w_m, w_j] = self.weights();
        let me = match side {
            Side::Red => &ev.red,
            Side::Blue => &ev.blue,
        };
        let s = match ev.scored {
            None => 0.0f32,
            Some(who) if who == side => 1.0,
            Some(_) => -1.0,
        };
        let k = me.kicked as u8 as f32;
        let m = me.move_towards_ball as u8 as f32;
        let j = me.jump_failed as u8 as f32;
        w_s * s + w_k * k + w_m * m - w_j * j
    }
}
