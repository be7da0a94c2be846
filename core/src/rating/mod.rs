//! Ratings and leagues: Elo (with a pinned baseline) and opponent sampling for league
//! self-play (recent-C uniform, prioritized fictitious self-play), over caller storage.
//!
//! | module | what it holds | source |
//! |---|---|---|
//! | [`elo`] | expected score, the per-game update, a pinned player | Elo (1978); `reference/pen-football.md` §15 |
//! | [`league`] | a FIFO pool of snapshots, results per opponent, self-play share, uniform and PFSP draws | `reference/pen-football.md` §14; Vinyals et al. (2019), AlphaStar |

pub mod elo;
pub mod league;

pub use elo::{Elo, Score};
pub use league::{Choice, League, Sampling};
