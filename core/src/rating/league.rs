//! Opponent sampling for league self-play (`reference/pen-football.md` §14): a pool of
//! frozen snapshots of the learner, and two ways to pick the opponent of a rollout.
//!
//! - **Recent-C uniform** (`train_league_ppo`): the pool holds the last `C` snapshots (FIFO);
//!   with probability 1/(C + 1) the learner plays itself, else a uniformly drawn snapshot.
//! - **Prioritized fictitious self-play** (AlphaStar's PFSP, the original's
//!   `train_league_ppo_real`): the same self-play share, else a snapshot drawn with weight
//!   `max(1e-3, (1 − x)^p)`, `x` the learner's win rate against it over its last results
//!   (no results yet: x = ½), so the snapshots the learner cannot beat are played most.
//!
//! Unlike the original — which counted a rollout as a win when its mean reward was positive
//! (quirk 14: with the score reward most rollouts score 0) and whose default pool of 10,000
//! made self-play all but never happen — results here are match results (a goal, or the
//! winner when a game is cut, draws counting ½) and the pool's capacity is the caller's.
//! The original's variants are reproducible by passing its numbers.
//!
//! The pool lives in caller storage (`&mut [Entry]`, its length the capacity); slots are
//! reused in FIFO order, and a slot index is what the caller keeps its snapshot's
//! parameters under. Draws come from the caller's [`Rng`]; weights are summed in slot order,
//! so a league replays bit for bit.

use crate::math;
use crate::rating::elo::Score;
use crate::rng::Rng;

/// The longest window of results kept per opponent.
pub const MAX_WINDOW: u8 = 64;

/// The last results of the learner against one opponent (a ring of at most
/// [`MAX_WINDOW`] scores, as bit masks).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct History {
    wins: u64,
    draws: u64,
    len: u8,
    next: u8,
}

impl History {
    /// Records one result, forgetting the oldest beyond `window` (1..=64).
    pub fn push(&mut self, score: Score, window: u8) {
        let w = window.clamp(1, MAX_WINDOW);
        let bit = 1u64 << (self.next % w);
        self.wins &= !bit;
        self.draws &= !bit;
        match score {
            Score::Win => self.wins |= bit,
            Score::Draw => self.draws |= bit,
            Score::Loss => {}
        }
        self.next = (self.next + 1) % w;
        self.len = (self.len + 1).min(w);
    }

    /// Results kept.
    pub const fn len(&self) -> u8 {
        self.len
    }

    /// Whether nothing was recorded yet.
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The mean score (wins 1, draws ½) over the kept results; ½ with none.
    pub fn win_rate(&self) -> f32 {
        if self.len == 0 {
            return 0.5;
        }
        let points = 2 * self.wins.count_ones() + self.draws.count_ones();
        points as f32 / (2 * self.len as u32) as f32
    }
}

/// One snapshot in the pool.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Entry {
    /// The caller's name for the snapshot (the training step it was taken at).
    pub id: u64,
    /// The learner's recent results against it.
    pub history: History,
}

/// How the opponent of a rollout is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Sampling {
    /// Uniform over the pool.
    Recent,
    /// Prioritized by `max(1e-3, (1 − win rate)^p)` (the original: p = 2).
    Prioritized {
        /// The exponent `p`.
        p: f32,
    },
}

/// The opponent drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choice {
    /// The learner against its current self.
    SelfPlay,
    /// The snapshot in this slot.
    Slot(usize),
    /// The pool is empty: the caller's fallback (the original played its `DummyPolicy`).
    Empty,
}

/// A pool of snapshots over caller storage (module docs).
#[derive(Debug)]
pub struct League<'a> {
    slots: &'a mut [Entry],
    len: usize,
    /// The slot the next snapshot goes to (the oldest once full).
    head: usize,
    window: u8,
    sampling: Sampling,
}

impl<'a> League<'a> {
    /// An empty pool whose capacity is `slots.len()`, keeping `window` results per
    /// opponent (the original: 20).
    pub fn new(slots: &'a mut [Entry], window: u8, sampling: Sampling) -> League<'a> {
        League {
            slots,
            len: 0,
            head: 0,
            window: window.clamp(1, MAX_WINDOW),
            sampling,
        }
    }

    /// A pool restored from a checkpoint: `len` entries held, the next to be replaced at
    /// `head`. `None` when the numbers cannot belong to a pool of this capacity.
    pub fn restore(
        slots: &'a mut [Entry],
        len: usize,
        head: usize,
        window: u8,
        sampling: Sampling,
    ) -> Option<League<'a>> {
        let cap = slots.len();
        let ok = len <= cap && (head < cap || cap == 0) && (len == cap || head == len);
        ok.then_some(League {
            slots,
            len,
            head,
            window: window.clamp(1, MAX_WINDOW),
            sampling,
        })
    }

    /// Snapshots held.
    pub const fn len(&self) -> usize {
        self.len
    }

    /// Whether the pool is empty.
    pub const fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The capacity `C`.
    pub fn capacity(&self) -> usize {
        self.slots.len()
    }

    /// The slot the next snapshot will take.
    pub const fn head(&self) -> usize {
        self.head
    }

    /// The held entries, by slot (slots `0..len`; once full, every slot).
    pub fn entries(&self) -> &[Entry] {
        &self.slots[..self.len]
    }

    /// Adds a snapshot; returns its slot, and the entry it replaced when the pool was full
    /// (the oldest). `None` for a pool of capacity 0.
    pub fn push(&mut self, id: u64) -> Option<(usize, Option<Entry>)> {
        let cap = self.slots.len();
        if cap == 0 {
            return None;
        }
        let slot = self.head;
        let old = (self.len == cap).then_some(self.slots[slot]);
        self.slots[slot] = Entry {
            id,
            history: History::default(),
        };
        self.len = (self.len + 1).min(cap);
        self.head = (self.head + 1) % cap;
        Some((slot, old))
    }

    /// Records the learner's result against the snapshot in `slot`.
    pub fn record(&mut self, slot: usize, score: Score) {
        if slot < self.len {
            self.slots[slot].history.push(score, self.window);
        }
    }

    /// The weight of the snapshot in `slot` under the sampling rule.
    pub fn weight(&self, slot: usize) -> f32 {
        match self.sampling {
            Sampling::Recent => 1.0,
            Sampling::Prioritized { p } => {
                let x = self.slots[slot].history.win_rate();
                math::max(1e-3, math::pow(1.0 - x, p))
            }
        }
    }

    /// Draws the opponent of a rollout: self-play with probability 1/(C + 1), else a
    /// snapshot by the sampling rule (module docs).
    pub fn sample(&self, rng: &mut Rng) -> Choice {
        let cap = self.slots.len() as u32;
        if rng.below(cap + 1) == 0 {
            return Choice::SelfPlay;
        }
        if self.len == 0 {
            return Choice::Empty;
        }
        match self.sampling {
            Sampling::Recent => Choice::Slot(rng.below(self.len as u32) as usize),
            Sampling::Prioritized { .. } => {
                let mut total = 0.0f32;
                for s in 0..self.len {
                    total += self.weight(s);
                }
                let mut u = rng.unit_f32() * total;
                for s in 0..self.len {
                    let w = self.weight(s);
                    if u < w {
                        return Choice::Slot(s);
                    }
                    u -= w;
                }
                // Rounding can leave u a hair above the last weight: the last slot.
                Choice::Slot(self.len - 1)
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::Purpose;

    #[test]
    fn history_keeps_a_window_and_scores_draws_as_half() {
        let mut h = History::default();
        assert_eq!(h.win_rate(), 0.5);
        for _ in 0..3 {
            h.push(Score::Win, 4);
        }
        h.push(Score::Draw, 4);
        assert_eq!((h.len(), h.win_rate()), (4, 0.875));
        for _ in 0..4 {
            h.push(Score::Loss, 4);
        }
        assert_eq!((h.len(), h.win_rate()), (4, 0.0));
    }

    #[test]
    fn the_pool_is_fifo_and_returns_what_it_drops() {
        let mut s = [Entry::default(); 3];
        let mut l = League::new(&mut s, 20, Sampling::Recent);
        assert_eq!(l.push(10), Some((0, None)));
        l.push(20);
        l.push(30);
        let (slot, old) = l.push(40).unwrap();
        assert_eq!((slot, old.map(|e| e.id)), (0, Some(10)));
        assert_eq!(
            l.entries()
                .iter()
                .map(|e| e.id)
                .collect::<heapless::Vec<u64, 3>>(),
            [40, 20, 30]
        );
        assert_eq!(l.len(), 3);
        let (len, head) = (l.len(), l.head());
        assert!(
            League::restore(&mut [Entry::default(); 3], len, head, 20, Sampling::Recent).is_some()
        );
        assert!(League::restore(&mut [Entry::default(); 3], 2, 0, 20, Sampling::Recent).is_none());
    }

    #[test]
    fn self_play_takes_one_in_c_plus_one_and_recent_is_uniform() {
        let mut s = [Entry::default(); 4];
        let mut l = League::new(&mut s, 20, Sampling::Recent);
        let mut rng = Rng::stream(1, 0, Purpose::EXPLORE);
        assert!(matches!(
            l.sample(&mut rng),
            Choice::SelfPlay | Choice::Empty
        ));
        for id in 0..4 {
            l.push(id);
        }
        let mut counts = [0u32; 5];
        for _ in 0..50_000 {
            match l.sample(&mut rng) {
                Choice::SelfPlay => counts[4] += 1,
                Choice::Slot(k) => counts[k] += 1,
                Choice::Empty => unreachable!(),
            }
        }
        for c in counts {
            assert!((9_400..10_600).contains(&c), "{counts:?}");
        }
    }

    #[test]
    fn prioritized_sampling_prefers_the_opponents_the_learner_loses_to() {
        let mut s = [Entry::default(); 3];
        let mut l = League::new(&mut s, 20, Sampling::Prioritized { p: 2.0 });
        for id in 0..3 {
            l.push(id);
        }
        for _ in 0..20 {
            l.record(0, Score::Win); // weight max(1e-3, 0) = 1e-3
            l.record(1, Score::Loss); // weight 1
            l.record(2, Score::Draw); // weight 0.25
        }
        assert_eq!(l.weight(0), 1e-3);
        assert_eq!(l.weight(2), 0.25);
        let mut rng = Rng::stream(2, 0, Purpose::EXPLORE);
        let mut counts = [0u32; 3];
        for _ in 0..40_000 {
            if let Choice::Slot(k) = l.sample(&mut rng) {
                counts[k] += 1;
            }
        }
        // Of the 3/4 of draws that go to the pool: 1 : 0.25 : 0.001.
        let pool = (counts[0] + counts[1] + counts[2]) as f32;
        assert!(
            (counts[1] as f32 / pool - 1.0 / 1.251).abs() < 0.01,
            "{counts:?}"
        );
        assert!(
            (counts[2] as f32 / pool - 0.25 / 1.251).abs() < 0.01,
            "{counts:?}"
        );
        assert!(counts[0] < 100, "{counts:?}");
    }
}
