//! The one pseudo-random generator of soccerlab.
//!
//! [`Rng`] is xoshiro256\*\* (Blackman and Vigna, "Scrambled linear pseudorandom number
//! generators", 2021), seeded through SplitMix64 so that any `u64` seed gives a well-mixed
//! state. It implements the `rand_core` 0.10 traits (`TryRng` with an infallible error, so
//! `rand_core::Rng` comes by blanket impl).
//!
//! Streams are never derived from time or thread identity: [`Rng::stream`] mixes
//! (seed, worker, purpose) into a new state, so a worker's draws are independent of how many
//! workers run and of the order in which threads are scheduled (DESIGN.md, contract 4).
//! All sampling helpers use integer arithmetic, so a draw is the same on every target.
//!
//! # The seed rule for sequences of episodes
//!
//! One rule, used by the CLI's matches and runs, [`crate::batch`], the fixtures, and the
//! Python `VecEnv` and Gymnasium faces:
//!
//! - episode `k` of a sequence rooted at seed `r` is seeded [`episode_seed`]`(r, k)`: `r`
//!   itself for the first episode (`k = 0`), [`Rng::derive_seed`]`(r, k)` after it — so
//!   `reset(seed=s)` plays the episode of seed `s`, as Gymnasium users expect;
//! - copy `c` of a batch of environments reset with seed `s` roots its sequence at
//!   [`copy_root`]`(s, c) = s + c` (wrapping), Gymnasium's vector rule, so copy 0 of a batch
//!   plays exactly what a single environment reset with `s` plays.

use core::convert::Infallible;

/// What a stream of random numbers is for; part of the stream's identity.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Purpose(pub u32);

impl Purpose {
    /// Chance events inside an environment (coins, lotteries).
    pub const ENV: Purpose = Purpose(1);
    /// Exploration of a learning agent (epsilon-greedy draws, tie breaks).
    pub const EXPLORE: Purpose = Purpose(2);
    /// A seated policy's own draws (a random bot, a sampling network): see
    /// [`crate::policy::Policy::reset`]; the stream of the policy in seat `k` of an episode
    /// seeded `s` is `Rng::stream(s, k, Purpose::POLICY)`.
    pub const POLICY: Purpose = Purpose(3);
    /// Parameter initialisation.
    pub const INIT: Purpose = Purpose(4);
    /// Scripted actions of fixture scenarios.
    pub const SCRIPT: Purpose = Purpose(5);
    /// Per-episode seeds of an experiment.
    pub const EPISODE: Purpose = Purpose(6);
}

/// SplitMix64 finaliser: a bijective mixer of 64-bit words.
#[inline]
pub const fn mix64(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of episode `episode` of a sequence rooted at `root` (module docs).
///
/// ```
/// use soccerlab_core::rng::{episode_seed, Rng};
/// assert_eq!(episode_seed(7, 0), 7);
/// assert_eq!(episode_seed(7, 3), Rng::derive_seed(7, 3));
/// ```
pub const fn episode_seed(root: u64, episode: u64) -> u64 {
    if episode == 0 {
        root
    } else {
        Rng::derive_seed(root, episode)
    }
}

/// The root seed of copy `copy` of a batch reset with `seed` (module docs).
pub const fn copy_root(seed: u64, copy: u64) -> u64 {
    seed.wrapping_add(copy)
}

/// xoshiro256\*\*, seeded with SplitMix64.
///
/// ```
/// use soccerlab_core::rng::{Rng, Purpose};
/// let mut a = Rng::stream(7, 0, Purpose::ENV);
/// let mut b = Rng::stream(7, 0, Purpose::ENV);
/// assert_eq!(a.next_u64(), b.next_u64());
/// assert_ne!(Rng::stream(7, 1, Purpose::ENV).next_u64(), Rng::stream(7, 0, Purpose::ENV).next_u64());
/// ```
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// A generator whose state is SplitMix64 applied to `seed` four times.
    pub const fn from_seed(seed: u64) -> Self {
        let mut x = seed;
        let mut s = [0u64; 4];
        let mut i = 0;
        while i < 4 {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            s[i] = mix64(x);
            i += 1;
        }
        // An all-zero state is the one fixed point of xoshiro; SplitMix64 of four
        // consecutive counters cannot produce it, but guard anyway.
        if s[0] | s[1] | s[2] | s[3] == 0 {
            s[0] = 1;
        }
        Rng { s }
    }

    /// The stream for (seed, worker, purpose).
    pub const fn stream(seed: u64, worker: u32, purpose: Purpose) -> Self {
        let tag = ((worker as u64) << 32) | purpose.0 as u64;
        Rng::from_seed(mix64(seed ^ mix64(tag ^ 0x5eed_50cc_e71a_b000)))
    }

    /// A child seed: deterministic, decorrelated from `seed` (used for per-episode seeds).
    pub const fn derive_seed(seed: u64, index: u64) -> u64 {
        mix64(seed ^ mix64(index.wrapping_add(0x2545_f491_4f6c_dd1d)))
    }

    /// The next 64 random bits.
    #[inline]
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// The next 32 random bits (the high half of [`Rng::next_u64`]).
    #[inline]
    pub fn next_u32(&mut self) -> u32 {
        (self.next_u64() >> 32) as u32
    }

    /// A uniform integer in `0..n` without bias (Lemire's multiply-and-reject).
    /// `n == 0` returns 0.
    #[inline]
    pub fn below(&mut self, n: u32) -> u32 {
        if n == 0 {
            return 0;
        }
        let mut m = (self.next_u32() as u64) * (n as u64);
        if (m as u32) < n {
            let threshold = n.wrapping_neg() % n;
            while (m as u32) < threshold {
                m = (self.next_u32() as u64) * (n as u64);
            }
        }
        (m >> 32) as u32
    }

    /// A fair coin.
    #[inline]
    pub fn coin(&mut self) -> bool {
        (self.next_u64() >> 63) == 1
    }

    /// A uniform `f32` in `[0, 1)` with 24 random bits (exact, platform independent).
    #[inline]
    pub fn unit_f32(&mut self) -> f32 {
        (self.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
    }

    /// True with probability `p` (`p <= 0` never, `p >= 1` always).
    #[inline]
    pub fn chance(&mut self, p: f32) -> bool {
        self.unit_f32() < p
    }

    /// An index drawn with probability proportional to the integer `weights`.
    /// Returns 0 when all weights are zero.
    pub fn weighted(&mut self, weights: &[u32]) -> usize {
        let total: u32 = weights.iter().sum();
        let mut r = self.below(total);
        for (i, &w) in weights.iter().enumerate() {
            if r < w {
                return i;
            }
            r -= w;
        }
        0
    }

    /// Whether the state can come from this generator (not all zero): what a loaded
    /// checkpoint's streams are checked for.
    pub const fn is_valid(&self) -> bool {
        self.s[0] | self.s[1] | self.s[2] | self.s[3] != 0
    }

    /// The state words, for digests and checkpoints.
    pub const fn state(&self) -> [u64; 4] {
        self.s
    }

    /// Restores a generator from [`Rng::state`]; `None` for the invalid all-zero state.
    pub const fn from_state(s: [u64; 4]) -> Option<Self> {
        if s[0] | s[1] | s[2] | s[3] == 0 {
            None
        } else {
            Some(Rng { s })
        }
    }
}

impl rand_core::TryRng for Rng {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok(self.next_u32())
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.next_u64())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let bytes = self.next_u64().to_le_bytes();
            chunk.copy_from_slice(&bytes[..chunk.len()]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let mut a = Rng::stream(1, 2, Purpose::EXPLORE);
        let mut b = Rng::stream(1, 2, Purpose::EXPLORE);
        let mut c = Rng::stream(1, 2, Purpose::ENV);
        for _ in 0..100 {
            let x = a.next_u64();
            assert_eq!(x, b.next_u64());
            assert_ne!(x, c.next_u64());
        }
    }

    // Published reference vectors: SplitMix64's first output for seed 0, and xoshiro256**'s
    // first outputs from the state [1, 2, 3, 4] (as in the authors' and rand_xoshiro's tests).
    // If either changes, every fixture changes.
    #[test]
    fn matches_the_published_reference_vectors() {
        assert_eq!(Rng::from_seed(0).state()[0], 0xe220_a839_7b1d_cdaf);
        let mut r = Rng::from_state([1, 2, 3, 4]).unwrap();
        assert_eq!(r.next_u64(), 11_520);
        assert_eq!(r.next_u64(), 0);
        assert_eq!(r.next_u64(), 1_509_978_240);
        assert_eq!(r.next_u64(), 1_215_971_899_390_074_240);
    }

    #[test]
    fn below_is_uniform_enough_and_in_range() {
        let mut r = Rng::from_seed(3);
        let mut counts = [0u32; 7];
        for _ in 0..70_000 {
            let x = r.below(7);
            assert!(x < 7);
            counts[x as usize] += 1;
        }
        for c in counts {
            assert!((9_500..10_500).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn weighted_follows_integer_weights() {
        let mut r = Rng::from_seed(9);
        let mut hits = [0u32; 2];
        for _ in 0..100_000 {
            hits[r.weighted(&[4, 1])] += 1;
        }
        // 4:1 lottery: 0.8 +- 0.005 (about 4 standard deviations).
        assert!((79_500..80_500).contains(&hits[0]), "{hits:?}");
    }

    #[test]
    fn unit_f32_is_in_the_half_open_interval() {
        let mut r = Rng::from_seed(11);
        for _ in 0..10_000 {
            let u = r.unit_f32();
            assert!((0.0..1.0).contains(&u));
        }
    }

    #[test]
    fn implements_rand_core() {
        use rand_core::Rng as _;
        let mut r = Rng::from_seed(5);
        let mut buf = [0u8; 11];
        r.fill_bytes(&mut buf);
        assert!(buf.iter().any(|&b| b != 0));
    }
}
