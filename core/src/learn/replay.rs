//! Prioritized experience replay, proportional variant (Schaul, Quan, Antonoglou and
//! Silver, "Prioritized Experience Replay", ICLR 2016, §3.3 and Algorithm 1), and uniform
//! replay as its baseline, over caller storage. The seed paper trains its DDQN with it
//! (`reference/pitch-irl.md` §9).
//!
//! The replay handles **slots and priorities only**: the transitions themselves (obs,
//! action, reward, next obs, done, n-step discount, …) live in the caller's
//! struct-of-slices (e.g. [`crate::learn::dqn::Store`]), indexed by the slot numbers that
//! [`Ring::push`] hands out.
//!
//! # Priorities and sampling
//!
//! - Slot `i`'s priority is `p_i = (|δ_i| + ε)^α` ([`Config::priority`]; `ε_demo` is added
//!   for the kept slots, DQfD's demonstration bonus), `libm::pow` in `f64`. A new
//!   transition gets the largest priority seen so far (initially 1), so it is replayed at
//!   least once soon (Algorithm 1, line 6).
//! - `P(i) = p_i / Σ_k p_k`. A batch of `k` is drawn **stratified**: the range
//!   `[0, Σ p)` is cut into `k` equal segments and segment `j` gets one uniform draw
//!   `x = seg·j + seg·u`, `seg = Σp / k`, `u ∈ [0, 1)` with 53 random bits
//!   ([`unit_f64`]), one draw per segment in segment order; `x` is located in the sum
//!   tree by descending from the root (left when `x < left sum`, else right with
//!   `x − left sum`; never into an empty subtree, so rounding cannot pick an empty slot).
//! - Importance-sampling weights `w_i = (N·P(i))^(−β) / max_j w_j` with `N` the number of
//!   stored transitions and the maximum over the whole buffer. It is computed as the
//!   identical quantity `(p_min / p_i)^β` (`N` and `Σp` cancel), which is exactly 1 when
//!   all priorities are equal and never rounds above 1. β is the caller's, annealed
//!   towards 1 (Schaul et al.: β₀ = 0.4 → 1 over training; e.g. with
//!   [`crate::learn::dqn::Linear`]).
//! - With α = 0 every priority is 1: stratified uniform sampling and weights 1, the
//!   uniform baseline. [`Uniform`] is the plain uniform replay (independent draws with
//!   replacement, as Stable-Baselines3 and Dopamine sample), with no tree at all.
//!
//! # Tree layout (`f64`)
//!
//! With `P = capacity.next_power_of_two()` leaves, a sum tree and a min tree of
//! [`tree_len`]`(capacity) = 2·P` values each, in heap order: node 1 is the root, node `k`
//! has children `2k` and `2k + 1`, slot `i`'s leaf is node `P + i`, node 0 is unused (kept
//! at 0 in the sum tree, +∞ in the min tree). Leaves of empty slots and of the padding
//! `capacity..P` hold 0 (sum) and +∞ (min). Any capacity `1..=`[`MAX_CAPACITY`] works.
//!
//! **Why `f64`.** Sampling resolves `x` against prefix sums, so a leaf whose priority is
//! below an ulp of the total would be sampled with the wrong frequency (in `f32`, the ulp
//! of the total is `2⁻²³·Σp`: with 100,000 slots the average leaf is only ~80 ulps wide,
//! and low-priority leaves are a few). In `f64` a leaf needs to be `2⁻⁵²·Σp` wide. The
//! memory is 2 × 16 bytes per slot (≈ 4 MiB for 100,000 slots). `f64` addition is IEEE on
//! every target (soft-float on thumbv7em, correctly rounded too), so it stays bit-exact.
//!
//! **No accumulated rounding.** Updating a leaf recomputes each ancestor from its two
//! children (`sum[k] = sum[2k] + sum[2k+1]`, `min[k] = min(min[2k], min[2k+1])`), never
//! by adding a delta. Every node is therefore a fixed function of the current leaves (the
//! sum of its subtree in tree order), whatever the history of updates: the same leaves
//! give the same tree bits ([`Prioritized::rebuild`] computes it from scratch, and a
//! checkpoint needs only the leaves and [`State`]).
//!
//! # Slots
//!
//! [`Ring`] hands out slots: `0, 1, …, capacity − 1` while filling, then it overwrites the
//! oldest, cycling over `keep..capacity`: the first `keep` slots are **never overwritten**,
//! which is how DQfD (Hester et al. 2018) keeps its demonstrations in the buffer (push the
//! demonstrations first; mark them in the caller's storage, e.g. by an expert action).

use crate::rng::Rng;
use core::fmt;

/// Largest capacity (2³⁰ slots: the trees' length fits a 32-bit `usize`).
pub const MAX_CAPACITY: usize = 1 << 30;

/// Values of each tree (sum and min) for `capacity` slots: `2 · capacity.next_power_of_two()`
/// (`usize::MAX` above [`MAX_CAPACITY`], which nothing can hold).
pub const fn tree_len(capacity: usize) -> usize {
    if capacity > MAX_CAPACITY {
        usize::MAX
    } else {
        2 * capacity.next_power_of_two()
    }
}

/// A uniform `f64` in `[0, 1)` with 53 random bits (exact, platform independent): the top
/// 53 bits of [`Rng::next_u64`] times 2⁻⁵³.
#[inline]
pub fn unit_f64(rng: &mut Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / 9_007_199_254_740_992.0)
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// The sum tree.
    Sum,
    /// The min tree.
    Min,
    /// The sampled indices.
    Indices,
    /// The importance weights.
    Weights,
    /// The TD errors of an update.
    TdErrors,
}

/// Why a replay call was refused (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Error {
    /// Capacity 0 or above [`MAX_CAPACITY`].
    Capacity {
        /// The capacity asked for.
        capacity: u64,
    },
    /// `keep` is not below the capacity (at least one slot must cycle).
    Keep {
        /// Slots kept.
        keep: u64,
        /// The capacity.
        capacity: u64,
    },
    /// α is not in `[0, 1]`, or ε or ε_demo is negative or not finite.
    Config,
    /// β is not in `[0, 1]`.
    Beta(f32),
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// Sampling from an empty replay.
    Empty,
    /// A slot that holds no transition.
    BadIndex {
        /// The slot.
        index: u32,
    },
    /// A TD error (or a raw priority) is NaN or infinite, or a priority is not positive.
    BadPriority {
        /// Its position in the call's slice.
        at: u32,
    },
    /// A resumed state does not fit the capacity.
    State,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Capacity { capacity } => write!(
                f,
                "replay capacity {capacity}; 1..={MAX_CAPACITY} supported"
            ),
            Error::Keep { keep, capacity } => write!(
                f,
                "{keep} kept slots leave none to cycle in a replay of {capacity}"
            ),
            Error::Config => write!(
                f,
                "replay needs alpha in [0, 1] and finite eps, eps_demo >= 0"
            ),
            Error::Beta(b) => write!(f, "importance exponent beta {b} is not in [0, 1]"),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::Empty => write!(f, "cannot sample from an empty replay"),
            Error::BadIndex { index } => write!(f, "replay slot {index} holds no transition"),
            Error::BadPriority { at } => write!(
                f,
                "entry {at}: TD error not finite or priority not finite and positive"
            ),
            Error::State => write!(f, "replay state does not fit its capacity"),
        }
    }
}

/// The priority exponent and offsets.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// α ∈ [0, 1]: 0 is uniform, 1 fully proportional.
    pub alpha: f32,
    /// ε added to `|δ|`, so that no transition gets priority 0 (with ε = 0 and α > 0 an
    /// update with `δ = 0` is refused, [`Error::BadPriority`]).
    pub eps: f32,
    /// Added to `|δ| + ε` for the kept slots `0..keep` (DQfD's ε_d; 0 for none).
    pub eps_demo: f32,
}

impl Config {
    /// Schaul et al.'s proportional variant (Table 3, Atari): α = 0.6 (with β₀ = 0.4
    /// annealed to 1 by the caller), ε = 1e-6 (OpenAI Baselines' `prioritized_replay_eps`),
    /// no demonstration bonus. The seed paper gives no α or β.
    pub const SCHAUL: Config = Config {
        alpha: 0.6,
        eps: 1e-6,
        eps_demo: 0.0,
    };

    /// α = 0: every priority 1, uniform sampling, importance weights 1.
    pub const UNIFORM: Config = Config {
        alpha: 0.0,
        eps: 1e-6,
        eps_demo: 0.0,
    };

    /// Checks the values (see [`Error::Config`]).
    pub fn validate(&self) -> Result<(), Error> {
        let ok = |v: f32| v.is_finite() && v >= 0.0;
        if !(ok(self.alpha) && self.alpha <= 1.0 && ok(self.eps) && ok(self.eps_demo)) {
            return Err(Error::Config);
        }
        Ok(())
    }

    /// `|δ| + ε (+ ε_demo if demo)` in `f64`, each addition rounded once.
    fn base(&self, td_abs: f32, demo: bool) -> f64 {
        let mut x = td_abs as f64 + self.eps as f64;
        if demo {
            x += self.eps_demo as f64;
        }
        x
    }

    /// `(|δ| + ε (+ ε_demo if demo))^α` in `f64` (`libm::pow`; the sums rounded once each
    /// in `f64`). `pow(x, 0) = 1` for every `x`. For a finite `|δ|` and α ∈ [0, 1] the
    /// result is finite, and positive unless the base is 0 with α > 0.
    pub fn priority(&self, td_abs: f32, demo: bool) -> f64 {
        libm::pow(self.base(td_abs, demo), self.alpha as f64)
    }
}

/// The slot sequence of a replay of fixed capacity (module docs, "Slots").
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Ring {
    capacity: u32,
    keep: u32,
    len: u32,
    next: u32,
}

impl Ring {
    /// An empty ring of `capacity` slots whose first `keep` are never overwritten.
    pub fn new(capacity: usize, keep: usize) -> Result<Ring, Error> {
        if capacity == 0 || capacity > MAX_CAPACITY {
            return Err(Error::Capacity {
                capacity: capacity as u64,
            });
        }
        if keep >= capacity {
            return Err(Error::Keep {
                keep: keep as u64,
                capacity: capacity as u64,
            });
        }
        Ok(Ring {
            capacity: capacity as u32,
            keep: keep as u32,
            len: 0,
            next: keep as u32,
        })
    }

    /// A ring in a saved state: `len` slots filled, `next` the slot the next push
    /// overwrites once full.
    pub fn resume(capacity: usize, keep: usize, len: u32, next: u32) -> Result<Ring, Error> {
        let mut r = Ring::new(capacity, keep)?;
        if len > r.capacity || next < r.keep || next >= r.capacity {
            return Err(Error::State);
        }
        r.len = len;
        r.next = next;
        Ok(r)
    }

    /// The slot of the next transition: the next empty one while filling, then the oldest
    /// of `keep..capacity`.
    pub fn push(&mut self) -> u32 {
        if self.len < self.capacity {
            self.len += 1;
            return self.len - 1;
        }
        let slot = self.next;
        self.next = if slot + 1 == self.capacity {
            self.keep
        } else {
            slot + 1
        };
        slot
    }

    /// Slots.
    pub fn capacity(&self) -> usize {
        self.capacity as usize
    }

    /// Slots never overwritten.
    pub fn keep(&self) -> usize {
        self.keep as usize
    }

    /// Transitions stored (`0..len` are filled).
    pub fn len(&self) -> usize {
        self.len as usize
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The slot the next push overwrites once the ring is full.
    pub fn next(&self) -> u32 {
        self.next
    }
}

/// Uniform replay: independent uniform draws with replacement over the stored slots.
///
/// ```
/// use soccerlab_core::learn::replay::Uniform;
/// use soccerlab_core::rng::Rng;
/// let mut r = Uniform::new(3, 0).unwrap();
/// for _ in 0..5 { r.push(); } // slots 0, 1, 2, then 0, 1 again
/// let (mut idx, mut w) = ([0u32; 4], [0.0f32; 4]);
/// r.sample(&mut Rng::from_seed(1), &mut idx, &mut w).unwrap();
/// assert!(idx.iter().all(|&i| i < 3) && w == [1.0; 4]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Uniform {
    /// The slots.
    pub ring: Ring,
}

impl Uniform {
    /// An empty replay (see [`Ring::new`]).
    pub fn new(capacity: usize, keep: usize) -> Result<Uniform, Error> {
        Ok(Uniform {
            ring: Ring::new(capacity, keep)?,
        })
    }

    /// The slot for a new transition.
    pub fn push(&mut self) -> u32 {
        self.ring.push()
    }

    /// Transitions stored.
    pub fn len(&self) -> usize {
        self.ring.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.ring.is_empty()
    }

    /// Fills `indices` with [`Rng::below`]`(len)` draws in order and `weights` (same
    /// length) with 1.
    pub fn sample(
        &self,
        rng: &mut Rng,
        indices: &mut [u32],
        weights: &mut [f32],
    ) -> Result<(), Error> {
        if weights.len() != indices.len() {
            return Err(Error::Length {
                buffer: Buffer::Weights,
                needed: indices.len() as u64,
                got: weights.len() as u64,
            });
        }
        if self.ring.is_empty() {
            return Err(Error::Empty);
        }
        let n = self.ring.len;
        for (i, w) in indices.iter_mut().zip(weights.iter_mut()) {
            *i = rng.below(n);
            *w = 1.0;
        }
        Ok(())
    }
}

/// What a checkpoint saves besides the sum tree's leaves (`sum[P..P + capacity]`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct State {
    /// Transitions stored.
    pub len: u32,
    /// The slot the next push overwrites once full.
    pub next: u32,
    /// The largest priority seen (what new transitions get).
    pub max_priority: f64,
}

/// Proportional prioritized replay over the caller's two trees (module docs).
///
/// ```
/// use soccerlab_core::learn::replay::{self, Config, Prioritized};
/// use soccerlab_core::rng::Rng;
/// let cap = 5;
/// let (mut sum, mut min) = (vec![0.0; replay::tree_len(cap)], vec![0.0; replay::tree_len(cap)]);
/// let mut per = Prioritized::new(Config { alpha: 1.0, eps: 0.0, eps_demo: 0.0 }, cap, 0, &mut sum, &mut min).unwrap();
/// let a = per.push();
/// let b = per.push();
/// per.update(&[a, b], &[1.0, 3.0]).unwrap(); // priorities 1 and 3
/// assert_eq!(per.total(), 4.0);
/// let (mut idx, mut w) = ([0u32; 2], [0.0f32; 2]);
/// per.sample(&mut Rng::from_seed(3), 1.0, &mut idx, &mut w).unwrap();
/// // Segment [0, 2) lies in slot a's [0, 1) or slot b's [1, 4); segment [2, 4) in b's.
/// assert_eq!(idx[1], b);
/// assert!((w[1] - 1.0 / 3.0).abs() < 1e-7); // (p_min / p_b)^β = (1/3)^1
/// ```
#[derive(Debug)]
pub struct Prioritized<'a> {
    config: Config,
    ring: Ring,
    leaves: usize,
    sum: &'a mut [f64],
    min: &'a mut [f64],
    max_priority: f64,
}

impl<'a> Prioritized<'a> {
    /// An empty replay of `capacity` slots (the first `keep` never overwritten) over `sum`
    /// and `min`, each [`tree_len`]`(capacity)` values (overwritten).
    pub fn new(
        config: Config,
        capacity: usize,
        keep: usize,
        sum: &'a mut [f64],
        min: &'a mut [f64],
    ) -> Result<Self, Error> {
        config.validate()?;
        let ring = Ring::new(capacity, keep)?;
        Self::check_trees(capacity, sum, min)?;
        sum.fill(0.0);
        min.fill(f64::INFINITY);
        Ok(Prioritized {
            config,
            ring,
            leaves: capacity.next_power_of_two(),
            sum,
            min,
            max_priority: 1.0,
        })
    }

    /// A replay continuing from `state` whose priorities are the leaves already in
    /// `sum[P..P + capacity]` (`P = capacity.next_power_of_two()`); everything else of
    /// both trees is recomputed from them. Refused when a stored slot's leaf is not finite
    /// and positive, or an empty slot's is not 0.
    pub fn resume(
        config: Config,
        capacity: usize,
        keep: usize,
        state: State,
        sum: &'a mut [f64],
        min: &'a mut [f64],
    ) -> Result<Self, Error> {
        config.validate()?;
        let ring = Ring::resume(capacity, keep, state.len, state.next)?;
        Self::check_trees(capacity, sum, min)?;
        let leaves = capacity.next_power_of_two();
        let mp = state.max_priority;
        if !(mp.is_finite() && mp > 0.0) {
            return Err(Error::State);
        }
        for (i, &p) in sum[leaves..].iter().enumerate() {
            let stored = i < ring.len();
            if (stored && !(p.is_finite() && p > 0.0)) || (!stored && p != 0.0) {
                return Err(Error::State);
            }
        }
        let mut r = Prioritized {
            config,
            ring,
            leaves,
            sum,
            min,
            max_priority: mp,
        };
        r.rebuild();
        Ok(r)
    }

    fn check_trees(capacity: usize, sum: &[f64], min: &[f64]) -> Result<(), Error> {
        let needed = tree_len(capacity);
        for (buffer, len) in [(Buffer::Sum, sum.len()), (Buffer::Min, min.len())] {
            if len != needed {
                return Err(Error::Length {
                    buffer,
                    needed: needed as u64,
                    got: len as u64,
                });
            }
        }
        Ok(())
    }

    /// The configuration.
    pub fn config(&self) -> Config {
        self.config
    }

    /// The slots.
    pub fn ring(&self) -> Ring {
        self.ring
    }

    /// Transitions stored.
    pub fn len(&self) -> usize {
        self.ring.len()
    }

    /// Whether nothing is stored.
    pub fn is_empty(&self) -> bool {
        self.ring.is_empty()
    }

    /// Slots.
    pub fn capacity(&self) -> usize {
        self.ring.capacity()
    }

    /// What a checkpoint saves with [`Prioritized::leaves`].
    pub fn state(&self) -> State {
        State {
            len: self.ring.len,
            next: self.ring.next,
            max_priority: self.max_priority,
        }
    }

    /// `Σ p` over the stored slots (the root of the sum tree).
    pub fn total(&self) -> f64 {
        self.sum[1]
    }

    /// The smallest stored priority (+∞ when empty).
    pub fn min_priority(&self) -> f64 {
        self.min[1]
    }

    /// The largest priority seen so far (1 before any update above it).
    pub fn max_priority(&self) -> f64 {
        self.max_priority
    }

    /// The priorities of all slots (0 for empty ones), slot order.
    pub fn leaves(&self) -> &[f64] {
        &self.sum[self.leaves..self.leaves + self.ring.capacity()]
    }

    /// The sum tree (layout in the module docs).
    pub fn sum_tree(&self) -> &[f64] {
        self.sum
    }

    /// The min tree.
    pub fn min_tree(&self) -> &[f64] {
        self.min
    }

    /// The slot for a new transition, given the largest priority seen so far.
    pub fn push(&mut self) -> u32 {
        let slot = self.ring.push();
        self.set_leaf(slot as usize, self.max_priority);
        slot
    }

    /// Sets the priorities of `indices` from their new TD errors `|δ|` (`td_abs`, same
    /// length; the sign is ignored), in order (a slot given twice keeps the last).
    /// Everything is checked before anything is written.
    pub fn update(&mut self, indices: &[u32], td_abs: &[f32]) -> Result<(), Error> {
        if td_abs.len() != indices.len() {
            return Err(Error::Length {
                buffer: Buffer::TdErrors,
                needed: indices.len() as u64,
                got: td_abs.len() as u64,
            });
        }
        let keep = self.ring.keep;
        for (at, (&i, &d)) in indices.iter().zip(td_abs).enumerate() {
            if i as usize >= self.ring.len() {
                return Err(Error::BadIndex { index: i });
            }
            // The priority is then finite and positive (see `Config::priority`): no
            // `pow` in the check.
            let x = self.config.base(math_abs(d), i < keep);
            if !(d.is_finite() && (x > 0.0 || self.config.alpha == 0.0)) {
                return Err(Error::BadPriority { at: at as u32 });
            }
        }
        for (&i, &d) in indices.iter().zip(td_abs) {
            let p = self.config.priority(math_abs(d), i < keep);
            self.set_stored(i as usize, p);
        }
        Ok(())
    }

    /// Sets raw priorities `p` (finite, positive) of stored slots, checked first.
    pub fn set_priorities(&mut self, indices: &[u32], priorities: &[f64]) -> Result<(), Error> {
        if priorities.len() != indices.len() {
            return Err(Error::Length {
                buffer: Buffer::TdErrors,
                needed: indices.len() as u64,
                got: priorities.len() as u64,
            });
        }
        for (at, (&i, &p)) in indices.iter().zip(priorities).enumerate() {
            if i as usize >= self.ring.len() {
                return Err(Error::BadIndex { index: i });
            }
            if !(p.is_finite() && p > 0.0) {
                return Err(Error::BadPriority { at: at as u32 });
            }
        }
        for (&i, &p) in indices.iter().zip(priorities) {
            self.set_stored(i as usize, p);
        }
        Ok(())
    }

    fn set_stored(&mut self, slot: usize, p: f64) {
        if p > self.max_priority {
            self.max_priority = p;
        }
        self.set_leaf(slot, p);
    }

    /// Writes a leaf and recomputes its ancestors from their children.
    fn set_leaf(&mut self, slot: usize, p: f64) {
        let mut k = self.leaves + slot;
        self.sum[k] = p;
        self.min[k] = p;
        while k > 1 {
            k /= 2;
            self.recompute(k);
        }
    }

    #[inline]
    fn recompute(&mut self, k: usize) {
        let (l, r) = (2 * k, 2 * k + 1);
        self.sum[k] = self.sum[l] + self.sum[r];
        let (a, b) = (self.min[l], self.min[r]);
        self.min[k] = if a <= b { a } else { b };
    }

    /// Recomputes every inner node of both trees from the leaves (the min tree's leaves
    /// from the sum tree's: the stored slots' priorities, +∞ elsewhere). The result is the
    /// tree that any sequence of updates ending at these leaves gives, bit for bit.
    pub fn rebuild(&mut self) {
        let len = self.ring.len();
        self.sum[0] = 0.0;
        self.min[0] = f64::INFINITY;
        for i in 0..self.leaves {
            let k = self.leaves + i;
            if i < len {
                self.min[k] = self.sum[k];
            } else {
                self.sum[k] = 0.0;
                self.min[k] = f64::INFINITY;
            }
        }
        for k in (1..self.leaves).rev() {
            self.recompute(k);
        }
    }

    /// The slot at prefix sum `x` (module docs): never an empty slot while the replay
    /// holds a transition.
    #[inline]
    fn find(&self, mut x: f64) -> u32 {
        let mut k = 1;
        while k < self.leaves {
            let l = 2 * k;
            let left = self.sum[l];
            if x < left || self.sum[l + 1] <= 0.0 {
                k = l;
            } else {
                x -= left;
                k = l + 1;
            }
        }
        (k - self.leaves) as u32
    }

    /// A stratified batch: `indices.len()` slots (one per segment, module docs) and their
    /// importance weights `(p_min / p_i)^β` (= `(N·P(i))^−β / max w`) in `weights` (same
    /// length). Draws exactly one [`unit_f64`] per sampled index.
    pub fn sample(
        &self,
        rng: &mut Rng,
        beta: f32,
        indices: &mut [u32],
        weights: &mut [f32],
    ) -> Result<(), Error> {
        if weights.len() != indices.len() {
            return Err(Error::Length {
                buffer: Buffer::Weights,
                needed: indices.len() as u64,
                got: weights.len() as u64,
            });
        }
        if !(0.0..=1.0).contains(&beta) {
            return Err(Error::Beta(beta));
        }
        if self.ring.is_empty() {
            return Err(Error::Empty);
        }
        let k = indices.len();
        let seg = self.total() / k as f64;
        let p_min = self.min_priority();
        let beta = beta as f64;
        for (j, (i, w)) in indices.iter_mut().zip(weights.iter_mut()).enumerate() {
            let u = unit_f64(rng);
            let x = seg * j as f64 + seg * u;
            let slot = self.find(x);
            *i = slot;
            let p = self.sum[self.leaves + slot as usize];
            *w = if beta == 0.0 {
                1.0
            } else {
                libm::pow(p_min / p, beta) as f32
            };
        }
        Ok(())
    }
}

#[inline]
fn math_abs(x: f32) -> f32 {
    crate::math::abs(x)
}

#[cfg(test)]
mod tests {
    // f64 references with std's methods are allowed in tests (see learn::ppo).
    #![allow(clippy::disallowed_methods)]

    use super::*;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    fn trees(cap: usize) -> (Vec<f64>, Vec<f64>) {
        (vec![0.0; tree_len(cap)], vec![0.0; tree_len(cap)])
    }

    const LINEAR: Config = Config {
        alpha: 1.0,
        eps: 0.0,
        eps_demo: 0.0,
    };

    /// Every inner node is the sum / min of its children, bit for bit, and the leaves of
    /// empty slots are 0 / +∞.
    fn check_invariants(per: &Prioritized<'_>) {
        let (s, m) = (per.sum_tree(), per.min_tree());
        let leaves = s.len() / 2;
        for k in 1..leaves {
            assert_eq!(
                s[k].to_bits(),
                (s[2 * k] + s[2 * k + 1]).to_bits(),
                "sum {k}"
            );
            assert_eq!(m[k], s_min(m[2 * k], m[2 * k + 1]), "min {k}");
        }
        for i in 0..leaves {
            if i >= per.len() {
                assert_eq!((s[leaves + i], m[leaves + i]), (0.0, f64::INFINITY));
            } else {
                assert_eq!(s[leaves + i], m[leaves + i]);
                assert!(s[leaves + i] > 0.0);
            }
        }
    }

    fn s_min(a: f64, b: f64) -> f64 {
        if a <= b { a } else { b }
    }

    #[test]
    fn tree_layout_for_any_capacity() {
        assert_eq!(tree_len(1), 2);
        assert_eq!(tree_len(5), 16);
        assert_eq!(tree_len(8), 16);
        assert_eq!(tree_len(100_000), 262_144);
        assert_eq!(tree_len(MAX_CAPACITY + 1), usize::MAX);
        for cap in [1usize, 2, 3, 5, 7, 8, 9, 33] {
            let (mut s, mut m) = trees(cap);
            let mut per = Prioritized::new(LINEAR, cap, 0, &mut s, &mut m).unwrap();
            let mut rng = Rng::from_seed(cap as u64);
            for _ in 0..cap {
                per.push();
            }
            let idx: Vec<u32> = (0..cap as u32).collect();
            let td: Vec<f32> = (0..cap).map(|_| rng.unit_f32() + 0.01).collect();
            per.update(&idx, &td).unwrap();
            check_invariants(&per);
            // Leaf i is node P + i.
            let p = cap.next_power_of_two();
            for (i, &d) in td.iter().enumerate() {
                assert_eq!(per.sum_tree()[p + i], d as f64);
            }
            // A capacity-1 replay always samples slot 0.
            let (mut ix, mut w) = (vec![0u32; 3], vec![0.0f32; 3]);
            per.sample(&mut rng, 0.5, &mut ix, &mut w).unwrap();
            assert!(ix.iter().all(|&i| (i as usize) < cap));
        }
    }

    #[test]
    fn invariants_hold_after_random_updates_and_the_tree_forgets_its_history() {
        let cap = 37;
        let (mut s, mut m) = trees(cap);
        let mut per = Prioritized::new(Config::SCHAUL, cap, 3, &mut s, &mut m).unwrap();
        let mut rng = Rng::from_seed(9);
        for round in 0..200 {
            per.push();
            let n = per.len() as u32;
            let k = 1 + rng.below(6) as usize;
            let idx: Vec<u32> = (0..k).map(|_| rng.below(n)).collect();
            let td: Vec<f32> = (0..k).map(|_| (rng.unit_f32() - 0.5) * 40.0).collect();
            per.update(&idx, &td).unwrap();
            if round % 17 == 0 {
                check_invariants(&per);
            }
        }
        check_invariants(&per);
        // The first 3 slots were never overwritten: with 200 pushes into 37 slots the ring
        // cycled over 3..37.
        assert_eq!(per.ring().keep(), 3);
        // Rebuild from the leaves alone: the same bits as after the long history.
        let before_sum = per.sum_tree().to_vec();
        let before_min = per.min_tree().to_vec();
        let state = per.state();
        let leaves = per.leaves().to_vec();
        let (mut s2, mut m2) = trees(cap);
        let p = cap.next_power_of_two();
        s2[p..p + cap].copy_from_slice(&leaves);
        let resumed = Prioritized::resume(Config::SCHAUL, cap, 3, state, &mut s2, &mut m2).unwrap();
        assert!(
            resumed
                .sum_tree()
                .iter()
                .zip(&before_sum)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(resumed.min_tree(), &before_min[..]);
        // A different history reaching the same leaves: set them in reverse order, each
        // after a detour through another value.
        let (mut s3, mut m3) = trees(cap);
        let mut other = Prioritized::new(Config::SCHAUL, cap, 3, &mut s3, &mut m3).unwrap();
        for _ in 0..cap {
            other.push();
        }
        for i in (0..cap as u32).rev() {
            other.set_priorities(&[i], &[123.456]).unwrap();
            other.set_priorities(&[i], &[leaves[i as usize]]).unwrap();
        }
        assert!(
            other
                .sum_tree()
                .iter()
                .zip(&before_sum)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
    }

    #[test]
    fn sampling_frequencies_are_proportional_to_priorities() {
        // 10 slots with priorities 1..=10 (α = 1, ε = 0), 20,000 batches of 8: 160,000
        // draws. Stratified sampling has at most the variance of independent draws, so
        // with n draws a slot's count has σ ≤ √(n·P(1 − P)) ≤ 200; the tolerance is 8σ of
        // that bound (a chance below 1e-14 per slot for a random seed; the seed is fixed,
        // so the run is the same on every target and cannot flake).
        let cap = 10;
        let (mut s, mut m) = trees(cap);
        let mut per = Prioritized::new(LINEAR, cap, 0, &mut s, &mut m).unwrap();
        let idx: Vec<u32> = (0..10).map(|_| per.push()).collect();
        let td: Vec<f32> = (1..=10).map(|v| v as f32).collect();
        per.update(&idx, &td).unwrap();
        let mut counts = [0u64; 10];
        let mut rng = Rng::from_seed(77);
        let (mut ix, mut w) = ([0u32; 8], [0.0f32; 8]);
        let batches = 20_000;
        for _ in 0..batches {
            per.sample(&mut rng, 0.4, &mut ix, &mut w).unwrap();
            for &i in &ix {
                counts[i as usize] += 1;
            }
        }
        let n = (batches * 8) as f64;
        for (i, &c) in counts.iter().enumerate() {
            let p = (i + 1) as f64 / 55.0;
            let sigma = libm::sqrt(n * p * (1.0 - p));
            assert!(
                (c as f64 - n * p).abs() < 8.0 * sigma,
                "slot {i}: {c} draws, {:.0} expected",
                n * p
            );
        }
    }

    #[test]
    fn stratified_draws_stay_in_their_segments() {
        // Equal priorities and a batch the size of the buffer: segment j is slot j's leaf.
        let cap = 12;
        let (mut s, mut m) = trees(cap);
        let mut per = Prioritized::new(Config::UNIFORM, cap, 0, &mut s, &mut m).unwrap();
        for _ in 0..cap {
            per.push();
        }
        let idx: Vec<u32> = (0..12).collect();
        per.update(&idx, &[0.7; 12]).unwrap();
        assert_eq!(per.total(), 12.0);
        let mut rng = Rng::from_seed(1);
        let (mut ix, mut w) = ([0u32; 12], [0.0f32; 12]);
        for _ in 0..50 {
            per.sample(&mut rng, 1.0, &mut ix, &mut w).unwrap();
            assert_eq!(&ix[..], &idx[..]);
            // α = 0: the uniform baseline, every weight exactly 1.
            assert!(w.iter().all(|&v| v == 1.0));
        }
        // One draw per index.
        let mut a = Rng::from_seed(5);
        let mut b = Rng::from_seed(5);
        per.sample(&mut a, 0.3, &mut ix, &mut w).unwrap();
        for _ in 0..12 {
            unit_f64(&mut b);
        }
        assert_eq!(a, b);
    }

    #[test]
    fn importance_weights_follow_the_formula() {
        let cap = 6;
        let (mut s, mut m) = trees(cap);
        let cfg = Config {
            alpha: 0.6,
            eps: 0.01,
            eps_demo: 0.0,
        };
        let mut per = Prioritized::new(cfg, cap, 0, &mut s, &mut m).unwrap();
        for _ in 0..5 {
            per.push();
        }
        let td = [0.5f32, -2.0, 0.05, 1.0, 7.0];
        per.update(&[0, 1, 2, 3, 4], &td).unwrap();
        // The literal formula in f64: P(i) = p_i / Σp, w = (N·P(i))^−β / max_j w_j.
        let p: Vec<f64> = td
            .iter()
            .map(|d| libm::pow(d.abs() as f64 + 0.01f32 as f64, 0.6f32 as f64))
            .collect();
        let total: f64 = p.iter().sum();
        let beta = 0.7f64;
        let w_of = |pi: f64| libm::pow(5.0 * pi / total, -beta);
        let max_w = p.iter().map(|&pi| w_of(pi)).fold(0.0, f64::max);
        let mut rng = Rng::from_seed(3);
        let (mut ix, mut w) = ([0u32; 64], [0.0f32; 64]);
        per.sample(&mut rng, beta as f32, &mut ix, &mut w).unwrap();
        for (&i, &wi) in ix.iter().zip(&w) {
            let expect = w_of(p[i as usize]) / max_w;
            assert!(
                (wi as f64 - expect).abs() < 1e-6 * expect,
                "{wi} vs {expect}"
            );
            assert!(wi <= 1.0);
        }
        // The smallest priority (slot 2) has weight exactly 1.
        assert!(ix.contains(&2));
        assert!(ix.iter().zip(&w).all(|(&i, &wi)| i != 2 || wi == 1.0));
        // New transitions get the largest priority seen (slot 4's).
        let slot = per.push();
        assert!((per.leaves()[slot as usize] - p[4]).abs() < 1e-12 * p[4]);
        assert_eq!(per.max_priority(), per.leaves()[slot as usize]);
        assert_eq!(per.leaves()[slot as usize], per.leaves()[4]);
    }

    #[test]
    fn kept_slots_survive_and_get_the_demo_bonus() {
        let cfg = Config {
            alpha: 1.0,
            eps: 0.5,
            eps_demo: 2.0,
        };
        let (mut s, mut m) = trees(4);
        let mut per = Prioritized::new(cfg, 4, 2, &mut s, &mut m).unwrap();
        let slots: Vec<u32> = (0..9).map(|_| per.push()).collect();
        assert_eq!(slots, [0, 1, 2, 3, 2, 3, 2, 3, 2]);
        per.update(&[0, 3], &[1.0, 1.0]).unwrap();
        assert_eq!(per.leaves()[0], 3.5);
        assert_eq!(per.leaves()[3], 1.5);
        let mut u = Uniform::new(3, 1).unwrap();
        let slots: Vec<u32> = (0..6).map(|_| u.push()).collect();
        assert_eq!(slots, [0, 1, 2, 1, 2, 1]);
    }

    #[test]
    fn bad_calls_are_refused_before_anything_moves() {
        assert!(matches!(
            Prioritized::new(LINEAR, 0, 0, &mut [], &mut []),
            Err(Error::Capacity { capacity: 0 })
        ));
        let (mut s, mut m) = trees(4);
        assert!(matches!(
            Prioritized::new(LINEAR, 4, 4, &mut s, &mut m),
            Err(Error::Keep { .. })
        ));
        assert!(matches!(
            Prioritized::new(LINEAR, 4, 0, &mut s[1..], &mut m),
            Err(Error::Length {
                buffer: Buffer::Sum,
                ..
            })
        ));
        let bad = Config {
            alpha: 0.5,
            eps: -1e-6,
            eps_demo: 0.0,
        };
        assert_eq!(
            Prioritized::new(bad, 4, 0, &mut s, &mut m).err(),
            Some(Error::Config)
        );
        let steep = Config {
            alpha: 1.5,
            ..Config::SCHAUL
        };
        assert_eq!(
            Prioritized::new(steep, 4, 0, &mut s, &mut m).err(),
            Some(Error::Config)
        );
        let mut per = Prioritized::new(Config::SCHAUL, 4, 0, &mut s, &mut m).unwrap();
        let (mut ix, mut w) = ([0u32; 2], [0.0f32; 2]);
        assert_eq!(
            per.sample(&mut Rng::from_seed(1), 0.5, &mut ix, &mut w),
            Err(Error::Empty)
        );
        per.push();
        per.push();
        assert_eq!(
            per.sample(&mut Rng::from_seed(1), 1.5, &mut ix, &mut w),
            Err(Error::Beta(1.5))
        );
        let before = per.sum_tree().to_vec();
        assert_eq!(
            per.update(&[0, 1], &[1.0, f32::NAN]),
            Err(Error::BadPriority { at: 1 })
        );
        assert_eq!(
            per.update(&[0, 2], &[1.0, 1.0]),
            Err(Error::BadIndex { index: 2 })
        );
        assert_eq!(per.sum_tree(), &before[..]);
        // ε = 0 and δ = 0 would be priority 0: refused.
        let (mut s0, mut m0) = trees(2);
        let mut zero = Prioritized::new(LINEAR, 2, 0, &mut s0, &mut m0).unwrap();
        zero.push();
        assert_eq!(zero.update(&[0], &[0.0]), Err(Error::BadPriority { at: 0 }));
        assert_eq!(
            std::format!("{}", Error::BadIndex { index: 2 }),
            "replay slot 2 holds no transition"
        );
    }
}
