//! Factored categorical action distributions: a few independent categorical heads read from
//! consecutive groups of a network's outputs (as `torch.distributions.Categorical(logits=…)`
//! per head, with the joint log-probability and entropy summed over heads).
//!
//! Pen Football's policy is three 2-way heads, left, right and jump
//! (reference/pen-football.md §9, §13), with the value output after them: [`Heads::PEN`].
//! A joint action is a mixed-radix number with head 0 least significant ([`Heads::pack`]),
//! so Pen's action `left | right << 1 | jump << 2` (1 = pressed) is the packed index of its
//! three head values.
//!
//! Log-probabilities are a stable log-softmax per head: `log p_j = (x_j − m) − ln Σ_k
//! exp(x_k − m)` with `m` the head's largest logit, sums in index order, `exp` and `ln`
//! through [`crate::math`] (libm). For finite logits every log-probability is finite, so
//! `p · log p` never meets `0 · ∞`.

use crate::math;
use crate::rng::Rng;
use core::fmt;

/// Most heads a [`Heads`] can have.
pub const MAX_HEADS: usize = 8;

/// One action per head; entries past [`Heads::count`] are 0.
pub type Actions = [u32; MAX_HEADS];

/// Why a call was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// No heads, or more than [`MAX_HEADS`].
    HeadCount {
        /// Heads asked for.
        count: u32,
    },
    /// A head with no choices.
    EmptyHead {
        /// Index of the head.
        head: u8,
    },
    /// The joint action space does not fit a `u32`.
    TooManyJoint,
    /// A slice has the wrong length.
    Length {
        /// Values needed.
        needed: u32,
        /// Values given.
        got: u32,
    },
    /// An action outside its head.
    BadAction {
        /// Index of the head.
        head: u8,
        /// The action.
        action: u32,
    },
    /// A joint index at or past [`Heads::joint`].
    BadIndex {
        /// The index.
        index: u32,
    },
    /// A logit is NaN or infinite.
    NonFinite,
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::HeadCount { count } => {
                write!(f, "{count} heads; a distribution has 1..={MAX_HEADS}")
            }
            Error::EmptyHead { head } => write!(f, "head {head} has no choices"),
            Error::TooManyJoint => write!(f, "the joint action count does not fit in 32 bits"),
            Error::Length { needed, got } => {
                write!(f, "slice holds {got} values, {needed} needed")
            }
            Error::BadAction { head, action } => {
                write!(f, "action {action} is outside head {head}")
            }
            Error::BadIndex { index } => write!(f, "joint action {index} is out of range"),
            Error::NonFinite => write!(f, "a logit is NaN or infinite"),
        }
    }
}

/// The head sizes, and whether one value output follows the logits.
///
/// ```
/// use soccerlab_core::policy::dist::Heads;
/// let h = Heads::PEN;
/// assert_eq!((h.count(), h.logits(), h.outputs(), h.joint()), (3, 6, 7, 8));
/// // left = 1, right = 0, jump = 1 is Pen's action 1 | 0 << 1 | 1 << 2.
/// assert_eq!(h.pack(&[1, 0, 1]), Ok(5));
/// assert_eq!(&h.unpack(5).unwrap()[..3], &[1, 0, 1]);
/// ```
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Heads {
    sizes: [u16; MAX_HEADS],
    count: u8,
    value: bool,
}

impl Heads {
    /// Pen Football: left, right, jump (2 ways each), then the value.
    pub const PEN: Heads = Heads {
        sizes: [2, 2, 2, 0, 0, 0, 0, 0],
        count: 3,
        value: true,
    };

    /// Heads of the given sizes (each ≥ 1), with a value output after the logits when
    /// `value`.
    pub fn new(sizes: &[u16], value: bool) -> Result<Heads, Error> {
        if sizes.is_empty() || sizes.len() > MAX_HEADS {
            return Err(Error::HeadCount {
                count: sizes.len().min(u32::MAX as usize) as u32,
            });
        }
        let mut joint = 1u64;
        for (h, &s) in sizes.iter().enumerate() {
            if s == 0 {
                return Err(Error::EmptyHead { head: h as u8 });
            }
            joint *= s as u64;
            if joint > u32::MAX as u64 {
                return Err(Error::TooManyJoint);
            }
        }
        let mut h = Heads {
            sizes: [0; MAX_HEADS],
            count: sizes.len() as u8,
            value,
        };
        h.sizes[..sizes.len()].copy_from_slice(sizes);
        Ok(h)
    }

    /// Number of heads.
    pub fn count(&self) -> usize {
        self.count as usize
    }

    /// The head sizes.
    pub fn sizes(&self) -> &[u16] {
        &self.sizes[..self.count as usize]
    }

    /// Whether a value output follows the logits.
    pub fn has_value(&self) -> bool {
        self.value
    }

    /// Number of logits (the sum of the head sizes).
    pub fn logits(&self) -> usize {
        self.sizes().iter().map(|&s| s as usize).sum()
    }

    /// Number of network outputs: the logits, then the value if any.
    pub fn outputs(&self) -> usize {
        self.logits() + self.value as usize
    }

    /// Index of the value output, if any.
    pub fn value_index(&self) -> Option<usize> {
        self.value.then(|| self.logits())
    }

    /// Number of joint actions (the product of the head sizes).
    pub fn joint(&self) -> u32 {
        self.sizes().iter().map(|&s| s as u32).product()
    }

    /// The joint index of one action per head: mixed radix, head 0 least significant.
    pub fn pack(&self, actions: &[u32]) -> Result<u32, Error> {
        self.check_actions(actions)?;
        let mut index = 0u32;
        for (&a, &s) in actions.iter().zip(self.sizes()).rev() {
            index = index * s as u32 + a;
        }
        Ok(index)
    }

    /// The action per head of a joint index.
    pub fn unpack(&self, index: u32) -> Result<Actions, Error> {
        if index >= self.joint() {
            return Err(Error::BadIndex { index });
        }
        let mut out = [0u32; MAX_HEADS];
        let mut rest = index;
        for (o, &s) in out.iter_mut().zip(self.sizes()) {
            *o = rest % s as u32;
            rest /= s as u32;
        }
        Ok(out)
    }

    fn check_logits(&self, logits: &[f32]) -> Result<(), Error> {
        let needed = self.logits();
        if logits.len() != needed {
            return Err(Error::Length {
                needed: needed as u32,
                got: logits.len().min(u32::MAX as usize) as u32,
            });
        }
        Ok(())
    }

    fn check_actions(&self, actions: &[u32]) -> Result<(), Error> {
        if actions.len() != self.count() {
            return Err(Error::Length {
                needed: self.count as u32,
                got: actions.len().min(u32::MAX as usize) as u32,
            });
        }
        for (h, (&a, &s)) in actions.iter().zip(self.sizes()).enumerate() {
            if a >= s as u32 {
                return Err(Error::BadAction {
                    head: h as u8,
                    action: a,
                });
            }
        }
        Ok(())
    }

    /// The logits of each head, in order.
    fn groups<'a>(&'a self, logits: &'a [f32]) -> impl Iterator<Item = &'a [f32]> + 'a {
        let mut rest = logits;
        self.sizes().iter().map(move |&s| {
            let (head, tail) = rest.split_at(s as usize);
            rest = tail;
            head
        })
    }

    /// Log-softmax of every head into `out` (same layout as `logits`: [`Heads::logits`]
    /// values).
    pub fn log_softmax(&self, logits: &[f32], out: &mut [f32]) -> Result<(), Error> {
        self.check_logits(logits)?;
        self.check_logits(out)?;
        let mut at = 0;
        for g in self.groups(logits) {
            log_softmax(g, &mut out[at..at + g.len()])?;
            at += g.len();
        }
        Ok(())
    }

    /// Samples one action per head by inverse CDF, one [`Rng::unit_f32`] per head in head
    /// order, and returns them with their log-probability summed over heads.
    ///
    /// In a head with largest logit `m`, `w_j = exp(x_j − m)` and `s = Σ w_j`; with `u`
    /// the head's draw, the action is the first `j` with `u · s < w_0 + … + w_j` (sums in
    /// index order; `u · s < s` always holds, and the chosen `w_j` is never 0).
    ///
    /// ```
    /// use soccerlab_core::{policy::dist::Heads, rng::Rng};
    /// // Logits that make left and jump almost sure and right almost impossible.
    /// let logits = [-20.0, 20.0, 20.0, -20.0, -20.0, 20.0];
    /// let (a, logp) = Heads::PEN.sample(&logits, &mut Rng::from_seed(1)).unwrap();
    /// assert_eq!(&a[..3], &[1, 0, 1]);
    /// assert!(logp > -1e-5 && logp <= 0.0);
    /// ```
    pub fn sample(&self, logits: &[f32], rng: &mut Rng) -> Result<(Actions, f32), Error> {
        self.check_logits(logits)?;
        check_finite(logits)?;
        let mut actions = [0u32; MAX_HEADS];
        let mut logp = 0.0f32;
        for (a, g) in actions.iter_mut().zip(self.groups(logits)) {
            let m = head_max(g);
            let mut s = 0.0f32;
            for &x in g {
                s += math::exp(x - m);
            }
            let target = rng.unit_f32() * s;
            let mut cum = 0.0f32;
            let mut pick = g.len() - 1;
            for (j, &x) in g.iter().enumerate() {
                cum += math::exp(x - m);
                if target < cum {
                    pick = j;
                    break;
                }
            }
            *a = pick as u32;
            logp += (g[pick] - m) - math::ln(s);
        }
        Ok((actions, logp))
    }

    /// The most likely action of every head (the largest logit; ties to the lowest index).
    pub fn greedy(&self, logits: &[f32]) -> Result<Actions, Error> {
        self.check_logits(logits)?;
        check_finite(logits)?;
        let mut actions = [0u32; MAX_HEADS];
        for (a, g) in actions.iter_mut().zip(self.groups(logits)) {
            let mut best = 0;
            for (j, &x) in g.iter().enumerate() {
                if x > g[best] {
                    best = j;
                }
            }
            *a = best as u32;
        }
        Ok(actions)
    }

    /// `Σ_heads log p(a_h)`.
    pub fn log_prob(&self, logits: &[f32], actions: &[u32]) -> Result<f32, Error> {
        self.check_logits(logits)?;
        self.check_actions(actions)?;
        let mut logp = 0.0f32;
        for (&a, g) in actions.iter().zip(self.groups(logits)) {
            let (m, lse) = head_lse(g);
            logp += (g[a as usize] - m) - lse;
        }
        Ok(logp)
    }

    /// `Σ_heads H_h` with `H_h = −Σ_j p_j log p_j`.
    pub fn entropy(&self, logits: &[f32]) -> Result<f32, Error> {
        self.check_logits(logits)?;
        let mut total = 0.0f32;
        for g in self.groups(logits) {
            let (m, lse) = head_lse(g);
            let mut plogp = 0.0f32;
            for &x in g {
                let lp = (x - m) - lse;
                plogp += math::exp(lp) * lp;
            }
            total += -plogp;
        }
        Ok(total)
    }

    /// The gradient of `coef_logp · log p(a) + coef_ent · H` with respect to the logits,
    /// written to `d_logits` (overwritten, same layout as `logits`), for the backward pass
    /// of a policy-gradient loss. Returns `(log p(a), H)`, both summed over heads, with the
    /// same bits as [`Heads::log_prob`] and [`Heads::entropy`].
    ///
    /// Per head, with `p = softmax(x)` and `δ_j = 1` for the taken action:
    /// `∂ log p_a / ∂x_j = δ_j − p_j` and `∂H / ∂x_j = −p_j (log p_j + H_h)`.
    ///
    /// ```
    /// use soccerlab_core::policy::dist::Heads;
    /// let h = Heads::new(&[2], false).unwrap();
    /// let mut d = [0.0; 2];
    /// let (logp, ent) = h.grad(&[0.0, 0.0], &[1], 1.0, 0.0, &mut d).unwrap();
    /// assert_eq!(d, [-0.5, 0.5]);
    /// assert_eq!(logp, -core::f32::consts::LN_2);
    /// assert!((ent - core::f32::consts::LN_2).abs() < 1e-7);
    /// ```
    pub fn grad(
        &self,
        logits: &[f32],
        actions: &[u32],
        coef_logp: f32,
        coef_ent: f32,
        d_logits: &mut [f32],
    ) -> Result<(f32, f32), Error> {
        self.grad_with(logits, actions, d_logits, |_, _| (coef_logp, coef_ent))
    }

    /// [`Heads::grad`] with coefficients that depend on the log-probability and the
    /// entropy: `coefs(log p(a), H)` gives `(coef_logp, coef_ent)` once both are known, so
    /// a loss like PPO's (whose weight on `log p` depends on the probability ratio) needs
    /// one pass over the logits. The same bits as [`Heads::grad`] with those coefficients.
    pub fn grad_with(
        &self,
        logits: &[f32],
        actions: &[u32],
        d_logits: &mut [f32],
        coefs: impl FnOnce(f32, f32) -> (f32, f32),
    ) -> Result<(f32, f32), Error> {
        self.check_logits(logits)?;
        self.check_logits(d_logits)?;
        self.check_actions(actions)?;
        // First pass: log p into `d_logits`, each head's entropy, the sums.
        let mut logp = 0.0f32;
        let mut total = 0.0f32;
        let mut entropies = [0.0f32; MAX_HEADS];
        let mut at = 0;
        for ((&a, g), h) in actions
            .iter()
            .zip(self.groups(logits))
            .zip(entropies.iter_mut())
        {
            let d = &mut d_logits[at..at + g.len()];
            at += g.len();
            let (m, lse) = head_lse(g);
            let mut plogp = 0.0f32;
            for (dj, &x) in d.iter_mut().zip(g) {
                let lp = (x - m) - lse;
                *dj = lp;
                plogp += math::exp(lp) * lp;
            }
            *h = -plogp;
            logp += d[a as usize];
            total += *h;
        }
        let (coef_logp, coef_ent) = coefs(logp, total);
        // Second pass: the gradient, in place of the log-probabilities.
        let mut at = 0;
        for ((&a, &size), &h) in actions.iter().zip(self.sizes()).zip(&entropies) {
            let d = &mut d_logits[at..at + size as usize];
            at += size as usize;
            for (j, dj) in d.iter_mut().enumerate() {
                let lp = *dj;
                let p = math::exp(lp);
                let onehot = if j == a as usize { 1.0 } else { 0.0 };
                *dj = coef_logp * (onehot - p) + coef_ent * -(p * (lp + h));
            }
        }
        Ok((logp, total))
    }
}

/// Log-softmax of one head: `out_j = (x_j − m) − ln Σ_k exp(x_k − m)`, `m = max_k x_k`.
///
/// ```
/// use soccerlab_core::policy::dist::log_softmax;
/// let mut out = [0.0; 2];
/// log_softmax(&[3.0, 3.0], &mut out).unwrap();
/// assert_eq!(out, [-core::f32::consts::LN_2; 2]);
/// ```
pub fn log_softmax(logits: &[f32], out: &mut [f32]) -> Result<(), Error> {
    if logits.is_empty() || out.len() != logits.len() {
        return Err(Error::Length {
            needed: logits.len().max(1).min(u32::MAX as usize) as u32,
            got: out.len().min(u32::MAX as usize) as u32,
        });
    }
    let (m, lse) = head_lse(logits);
    for (o, &x) in out.iter_mut().zip(logits) {
        *o = (x - m) - lse;
    }
    Ok(())
}

fn check_finite(logits: &[f32]) -> Result<(), Error> {
    if logits.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(Error::NonFinite)
    }
}

/// The largest logit of a non-empty head (the first when NaNs make comparisons fail).
fn head_max(g: &[f32]) -> f32 {
    let mut m = g[0];
    for &x in &g[1..] {
        if x > m {
            m = x;
        }
    }
    m
}

/// `(m, ln Σ exp(x − m))` of a head.
fn head_lse(g: &[f32]) -> (f32, f32) {
    let m = head_max(g);
    let mut s = 0.0f32;
    for &x in g {
        s += math::exp(x - m);
    }
    (m, math::ln(s))
}

#[cfg(test)]
mod tests {
    // The references here are f64 computed with std's methods: an independent check of the
    // f32 code within stated tolerances, never part of a result, so platform differences
    // in them do not matter (the determinism contract concerns the code under test).
    #![allow(clippy::disallowed_methods)]

    use super::*;

    #[test]
    fn pen_actions_pack_as_left_right_jump_bits() {
        let h = Heads::PEN;
        for left in 0..2u32 {
            for right in 0..2u32 {
                for jump in 0..2u32 {
                    let a = left | right << 1 | jump << 2;
                    assert_eq!(h.pack(&[left, right, jump]), Ok(a));
                    assert_eq!(&h.unpack(a).unwrap()[..3], &[left, right, jump]);
                }
            }
        }
        assert_eq!(h.unpack(8), Err(Error::BadIndex { index: 8 }));
        assert_eq!(
            h.pack(&[0, 2, 0]),
            Err(Error::BadAction { head: 1, action: 2 })
        );
    }

    #[test]
    fn mixed_radix_round_trips() {
        let h = Heads::new(&[3, 1, 4, 2], true).unwrap();
        assert_eq!(h.joint(), 24);
        assert_eq!(h.outputs(), 11);
        assert_eq!(h.value_index(), Some(10));
        for i in 0..24 {
            let a = h.unpack(i).unwrap();
            assert_eq!(h.pack(&a[..4]), Ok(i));
        }
        // Sizes (3, 1, 4, 2): 2 + 3·(0 + 1·(1 + 4·1)) = 17.
        assert_eq!(h.pack(&[2, 0, 1, 1]), Ok(17));
    }

    #[test]
    fn heads_are_validated() {
        assert_eq!(Heads::new(&[], true), Err(Error::HeadCount { count: 0 }));
        assert_eq!(
            Heads::new(&[2; 9], true),
            Err(Error::HeadCount { count: 9 })
        );
        assert_eq!(Heads::new(&[2, 0], true), Err(Error::EmptyHead { head: 1 }));
        assert_eq!(
            Heads::new(&[65_535, 65_535, 2], true),
            Err(Error::TooManyJoint)
        );
    }

    #[test]
    fn log_softmax_is_stable_and_normalised() {
        let mut out = [0.0; 3];
        log_softmax(&[1000.0, 999.0, -1000.0], &mut out).unwrap();
        assert!(out.iter().all(|v| v.is_finite()));
        let total: f32 = out.iter().map(|&l| math::exp(l)).sum();
        assert!((total - 1.0).abs() < 1e-6);
        assert_eq!(out[2], -2000.0 - math::ln(1.0 + math::exp(-1.0)));
    }

    #[test]
    fn log_prob_and_entropy_match_f64() {
        let h = Heads::new(&[3, 2], false).unwrap();
        let x = [0.3f32, -1.2, 2.0, 0.7, 0.1];
        let lp = |g: &[f32], a: usize| -> f64 {
            let s: f64 = g.iter().map(|&v| libm::exp(v as f64)).sum();
            g[a] as f64 - libm::log(s)
        };
        let want = lp(&x[..3], 2) + lp(&x[3..], 0);
        let got = h.log_prob(&x, &[2, 0]).unwrap();
        assert!((got as f64 - want).abs() < 1e-6);
        let ent = |g: &[f32]| -> f64 {
            -(0..g.len())
                .map(|a| libm::exp(lp(g, a)) * lp(g, a))
                .sum::<f64>()
        };
        let want = ent(&x[..3]) + ent(&x[3..]);
        assert!((h.entropy(&x).unwrap() as f64 - want).abs() < 1e-6);
    }

    #[test]
    fn grad_matches_finite_differences_and_the_plain_functions() {
        let h = Heads::new(&[3, 2, 4], true).unwrap();
        let x = [0.3f32, -1.2, 2.0, 0.7, 0.1, -0.5, 0.25, 1.5, -2.0];
        let a = [1u32, 0, 3];
        let (cl, ce) = (0.7f32, -0.3f32);
        let mut d = [0.0; 9];
        let (logp, ent) = h.grad(&x, &a, cl, ce, &mut d).unwrap();
        assert_eq!(logp.to_bits(), h.log_prob(&x, &a).unwrap().to_bits());
        assert_eq!(ent.to_bits(), h.entropy(&x).unwrap().to_bits());
        // f64 objective, central differences.
        let objective = |x: &[f64]| -> f64 {
            let mut total = 0.0;
            let mut at = 0;
            for (hd, &s) in h.sizes().iter().enumerate() {
                let g = &x[at..at + s as usize];
                at += s as usize;
                let lse = libm::log(g.iter().map(|&v| libm::exp(v)).sum::<f64>());
                let ent: f64 = -g
                    .iter()
                    .map(|v| libm::exp(v - lse) * (v - lse))
                    .sum::<f64>();
                total += cl as f64 * (g[a[hd] as usize] - lse) + ce as f64 * ent;
            }
            total
        };
        let x64: std::vec::Vec<f64> = x.iter().map(|&v| v as f64).collect();
        for j in 0..9 {
            let (mut up, mut down) = (x64.clone(), x64.clone());
            up[j] += 1e-6;
            down[j] -= 1e-6;
            let fd = (objective(&up) - objective(&down)) / 2e-6;
            assert!((d[j] as f64 - fd).abs() < 1e-5, "{j}: {} vs {fd}", d[j]);
        }
    }

    extern crate std;

    #[test]
    fn sampling_follows_the_probabilities() {
        let h = Heads::new(&[3, 2], false).unwrap();
        let x = [0.0f32, 1.0, -1.0, 0.5, -0.5];
        let mut rng = Rng::from_seed(21);
        let mut counts = [[0u32; 3]; 2];
        let n = 200_000;
        for _ in 0..n {
            let (a, logp) = h.sample(&x, &mut rng).unwrap();
            assert_eq!(logp.to_bits(), h.log_prob(&x, &a[..2]).unwrap().to_bits());
            counts[0][a[0] as usize] += 1;
            counts[1][a[1] as usize] += 1;
        }
        let mut p = [0.0f32; 5];
        h.log_softmax(&x, &mut p).unwrap();
        for (j, c) in counts[0].iter().enumerate() {
            let f = *c as f32 / n as f32;
            assert!(
                (f - math::exp(p[j])).abs() < 0.005,
                "head 0 action {j}: {f}"
            );
        }
        let f = counts[1][0] as f32 / n as f32;
        assert!((f - math::exp(p[3])).abs() < 0.005);
        // One draw per head.
        let mut a = Rng::from_seed(3);
        let mut b = Rng::from_seed(3);
        h.sample(&x, &mut a).unwrap();
        b.unit_f32();
        b.unit_f32();
        assert_eq!(a, b);
    }

    #[test]
    fn greedy_breaks_ties_to_the_lowest_index() {
        let h = Heads::new(&[3, 2], true).unwrap();
        assert_eq!(&h.greedy(&[1.0, 2.0, 2.0, 5.0, 5.0]).unwrap()[..2], &[1, 0]);
        assert_eq!(
            h.greedy(&[1.0, f32::NAN, 2.0, 5.0, 5.0]),
            Err(Error::NonFinite)
        );
        assert_eq!(
            h.sample(&[1.0, 2.0, f32::INFINITY, 0.0, 0.0], &mut Rng::from_seed(1)),
            Err(Error::NonFinite)
        );
        assert_eq!(
            h.greedy(&[1.0; 6]),
            Err(Error::Length { needed: 5, got: 6 })
        );
    }
}
