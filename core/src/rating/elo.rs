//! Elo ratings (Elo 1978), as the original Pen Football's tournaments computed them
//! (`reference/pen-football.md` §15): expected score `E_a = 1 / (1 + 10^((R_b − R_a)/400))`,
//! update `R' = R + K (S − E)` after **every** game (S = 1 win, ½ draw, 0 loss), and, in the
//! baseline tournaments, every rating shifted after each update so that one pinned player
//! (the `atul` bot) stays at 1,500.
//!
//! Ratings live in caller storage (one `f32` per player); the arithmetic is plain `f32` in a
//! fixed order with `10^x` through libm (`math::pow`), so a tournament replays bit for bit.

use crate::math;

/// The start rating and the pinned player's rating.
pub const BASE: f32 = 1500.0;

/// The expected score of a player rated `ra` against one rated `rb`.
///
/// ```
/// use soccerlab_core::rating::elo::expected;
/// assert_eq!(expected(1500.0, 1500.0), 0.5);
/// assert!((expected(1900.0, 1500.0) - 10.0 / 11.0).abs() < 1e-6);
/// ```
pub fn expected(ra: f32, rb: f32) -> f32 {
    1.0 / (1.0 + math::pow(10.0, (rb - ra) / 400.0))
}

/// A game's score for the first player.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Score {
    /// The first player won.
    Win,
    /// Nobody won (a draw, or a game cut at the rating cap).
    Draw,
    /// The first player lost.
    Loss,
}

impl Score {
    /// S: 1, ½ or 0.
    pub const fn value(self) -> f32 {
        match self {
            Score::Win => 1.0,
            Score::Draw => 0.5,
            Score::Loss => 0.0,
        }
    }

    /// The same game seen by the other player.
    pub const fn flipped(self) -> Score {
        match self {
            Score::Win => Score::Loss,
            Score::Draw => Score::Draw,
            Score::Loss => Score::Win,
        }
    }
}

/// Why a rating update was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EloError {
    /// A player index outside the table.
    NoSuchPlayer {
        /// The index given.
        player: u32,
        /// Players in the table.
        players: u32,
    },
    /// A player against himself.
    SamePlayer,
}

impl core::fmt::Display for EloError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            EloError::NoSuchPlayer { player, players } => {
                write!(f, "no player {player}: the table has {players}")
            }
            EloError::SamePlayer => f.write_str("a player cannot be rated against himself"),
        }
    }
}

/// A rating table over caller storage.
///
/// ```
/// use soccerlab_core::rating::elo::{Elo, Score};
/// let mut r = [1500.0f32; 3];
/// let mut elo = Elo::new(&mut r, 16.0, Some(0)); // player 0 (the bot) pinned at 1,500
/// elo.game(1, 0, Score::Win).unwrap();
/// assert_eq!(elo.ratings()[0], 1500.0);
/// assert!(elo.ratings()[1] > 1500.0);
/// ```
#[derive(Debug)]
pub struct Elo<'a> {
    ratings: &'a mut [f32],
    k: f32,
    pinned: Option<usize>,
}

impl<'a> Elo<'a> {
    /// A table over `ratings` (their current values are the start) with update factor `k`
    /// (the original: 32 in its first round-robin, 16 in the baseline tournaments) and an
    /// optional pinned player kept at [`BASE`].
    pub fn new(ratings: &'a mut [f32], k: f32, pinned: Option<usize>) -> Elo<'a> {
        Elo { ratings, k, pinned }
    }

    /// The ratings.
    pub fn ratings(&self) -> &[f32] {
        self.ratings
    }

    fn check(&self, p: usize) -> Result<(), EloError> {
        if p < self.ratings.len() {
            Ok(())
        } else {
            Err(EloError::NoSuchPlayer {
                player: p as u32,
                players: self.ratings.len() as u32,
            })
        }
    }

    /// Rates one game of `a` against `b` with `a`'s score, then re-pins (module docs).
    pub fn game(&mut self, a: usize, b: usize, score: Score) -> Result<(), EloError> {
        self.check(a)?;
        self.check(b)?;
        if a == b {
            return Err(EloError::SamePlayer);
        }
        let e = expected(self.ratings[a], self.ratings[b]);
        let delta = self.k * (score.value() - e);
        self.ratings[a] += delta;
        self.ratings[b] -= delta;
        if let Some(p) = self.pinned
            && p < self.ratings.len()
        {
            let shift = BASE - self.ratings[p];
            for r in self.ratings.iter_mut() {
                *r += shift;
            }
            // Exactly BASE, whatever the rounding of the shifts.
            self.ratings[p] = BASE;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_win_moves_k_times_the_surprise_and_the_sum_is_kept() {
        let mut r = [1500.0f32, 1500.0];
        let mut elo = Elo::new(&mut r, 32.0, None);
        elo.game(0, 1, Score::Win).unwrap();
        assert_eq!(elo.ratings(), &[1516.0, 1484.0]);
        elo.game(1, 0, Score::Draw).unwrap();
        let e = expected(1484.0, 1516.0);
        assert!((elo.ratings()[1] - (1484.0 + 32.0 * (0.5 - e))).abs() < 1e-3);
        assert!((elo.ratings()[0] + elo.ratings()[1] - 3000.0).abs() < 1e-3);
    }

    #[test]
    fn the_pinned_player_stays_at_1500_and_differences_are_kept() {
        let mut r = [1500.0f32, 1600.0, 1400.0];
        let mut elo = Elo::new(&mut r, 16.0, Some(0));
        for _ in 0..50 {
            elo.game(1, 2, Score::Win).unwrap();
            elo.game(0, 1, Score::Loss).unwrap();
            assert_eq!(elo.ratings()[0], 1500.0);
        }
        assert!(elo.ratings()[1] > elo.ratings()[2] + 200.0);
        assert!(elo.game(0, 3, Score::Win).is_err());
        assert_eq!(elo.game(1, 1, Score::Win), Err(EloError::SamePlayer));
    }
}
