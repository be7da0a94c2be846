//! Apprenticeship learning by the projection method (Abbeel and Ng, "Apprenticeship
//! learning via inverse reinforcement learning", ICML 2004, §3.1), exactly as
//! `reference/pitch-irl.md` §8 writes it, over caller slices of length `k` (the number of
//! features; [`crate::pitch::features`] gives φ and the feature expectations μ, e.g.
//! `Expectations::mean()` flattened with `as_flattened()` for the four attackers, or one
//! [`Projection`] per attacker).
//!
//! ```text
//! μ̄(0) = μ(0);  w(1) = μ_E − μ̄(0);  t(1) = ‖w(1)‖₂;  i = 1          start
//! loop:
//!     if t(i) ≤ ε: stop                                               Converged
//!     π(i) = optimal policy for R = w(i)ᵀφ;  μ(i) = μ(π(i))            the caller's RL
//!     i = i + 1                                                        step(μ(i − 1))
//!     u = μ(i−1) − μ̄(i−2)
//!     μ̄(i−1) = μ̄(i−2) + [uᵀ(μ_E − μ̄(i−2)) / uᵀu] · u
//!     w(i) = μ_E − μ̄(i−1);  t(i) = ‖w(i)‖₂
//! ```
//!
//! [`Projection::start`] does the first line; each [`Projection::step`] takes the caller's
//! `μ(i)` of the policy trained on the current `w(i)` and computes `w(i+1)`, `t(i+1)`.
//! When `uᵀu = 0` (the new policy's μ equals μ̄: nothing to project on) the step divides
//! by nothing and reports [`Status::Stalled`] with the state unchanged. The iteration stops
//! at `t ≤ ε` (ε = 0.1 in the seed paper) or after `max_iters` values of `w` (the cap),
//! whichever comes first; the projection is onto the line, unclamped, as written (the QP
//! mixture over the policies is not part of this module).
//!
//! # Storage
//!
//! [`History`] keeps every iteration, `max_iters` slots of `k` values (slot `j` at `j·k`):
//! slot `j` holds `μ(j)`, `μ̄(j)`, `w(j+1)` and `t(j+1)`. After iteration `i` (that is,
//! once `w(i)` is known) slots `0..i` are filled.
//!
//! # Arithmetic
//!
//! Vectors are stored in `f32`; the dot products `uᵀu`, `uᵀ(μ_E − μ̄)` and `‖w‖²` are summed
//! in `f64` in index order (each product of two `f32` differences), and
//! `μ̄_new[j] = (μ̄[j] + λ·u[j])` is computed in `f64` and rounded once; `w = μ_E − μ̄` in
//! `f32`; `t = √‖w‖²` rounded to `f32`. The same on every target.

use crate::math;
use core::fmt;

/// The stopping rule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Stop when `t ≤ epsilon`.
    pub epsilon: f32,
    /// Most values of `w` (iterations), at least 1.
    pub max_iters: u32,
}

impl Config {
    /// The seed paper's ε = 0.1, with a cap of 30 iterations (the paper gives none).
    pub const PAPER: Config = Config {
        epsilon: 0.1,
        max_iters: 30,
    };
}

/// Where the iteration is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    /// `t > ε` and room for more: train a policy on `w`, then [`Projection::step`].
    Running,
    /// `t ≤ ε`: done.
    Converged,
    /// `uᵀu = 0`: the new μ equals μ̄; nothing was changed, done.
    Stalled,
    /// `max_iters` values of `w` and still `t > ε`: done.
    Cap,
}

impl Status {
    /// Whether the iteration is over.
    pub fn is_done(self) -> bool {
        self != Status::Running
    }
}

/// Which slice was wrong.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Buffer {
    /// μ_E.
    Expert,
    /// A policy's μ.
    Mu,
    /// The history of μ.
    HistoryMu,
    /// The history of μ̄.
    HistoryMuBar,
    /// The history of w.
    HistoryW,
    /// The history of t.
    HistoryT,
}

/// Why a call was refused (nothing was changed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// `k = 0`, `max_iters = 0` or ε negative or not finite.
    Config,
    /// A slice has the wrong length.
    Length {
        /// The slice.
        buffer: Buffer,
        /// Values needed.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// A μ value is NaN or infinite.
    NonFinite {
        /// The slice.
        buffer: Buffer,
        /// The first bad position.
        index: u64,
    },
    /// A step after the iteration ended.
    Finished(Status),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Config => write!(
                f,
                "projection IRL needs k >= 1 features, max_iters >= 1 and a finite epsilon >= 0"
            ),
            Error::Length {
                buffer,
                needed,
                got,
            } => write!(f, "{buffer:?} slice holds {got} values, {needed} needed"),
            Error::NonFinite { buffer, index } => {
                write!(f, "{buffer:?}[{index}] is NaN or infinite")
            }
            Error::Finished(s) => write!(f, "the projection iteration is over ({s:?})"),
        }
    }
}

/// Every iteration's vectors (module docs, "Storage").
#[derive(Debug)]
pub struct History<'a> {
    /// `μ(j)`, `max_iters × k`.
    pub mu: &'a mut [f32],
    /// `μ̄(j)`, `max_iters × k`.
    pub mu_bar: &'a mut [f32],
    /// `w(j + 1)`, `max_iters × k`.
    pub w: &'a mut [f32],
    /// `t(j + 1)`, `max_iters`.
    pub t: &'a mut [f32],
}

/// `wᵀφ(s)`, the learned reward of a state: products summed in index order in `f32`.
pub fn reward(w: &[f32], phi: &[f32]) -> f32 {
    let mut r = 0.0f32;
    for (&a, &b) in w.iter().zip(phi) {
        r += a * b;
    }
    r
}

fn norm(x: &[f32]) -> f32 {
    let mut s = 0.0f64;
    for &v in x {
        s += v as f64 * v as f64;
    }
    math::sqrt_f64(s) as f32
}

fn finite(buffer: Buffer, x: &[f32]) -> Result<(), Error> {
    match x.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(Error::NonFinite {
            buffer,
            index: i as u64,
        }),
        None => Ok(()),
    }
}

/// The projection method's state (module docs).
///
/// ```
/// use soccerlab_core::learn::irl::{Config, History, Projection, Status};
/// let cfg = Config { epsilon: 0.1, max_iters: 4 };
/// let (mut mu, mut bar, mut w, mut t) = ([0.0; 8], [0.0; 8], [0.0; 8], [0.0; 4]);
/// let h = History { mu: &mut mu, mu_bar: &mut bar, w: &mut w, t: &mut t };
/// let mu_e = [1.0, 1.0];
/// let mut p = Projection::start(cfg, &mu_e, &[0.0, 0.0], h).unwrap();
/// assert_eq!((p.w(), p.status()), (&[1.0, 1.0][..], Status::Running));
/// p.step(&[2.0, 0.0]).unwrap(); // λ = 2/4: μ̄ = (1, 0), w = (0, 1)
/// assert_eq!((p.w(), p.t()), (&[0.0, 1.0][..], 1.0));
/// ```
#[derive(Debug)]
pub struct Projection<'a> {
    config: Config,
    mu_e: &'a [f32],
    h: History<'a>,
    k: usize,
    /// Values of `w` computed (`i`).
    i: u32,
    status: Status,
}

impl<'a> Projection<'a> {
    /// `μ̄(0) = μ(0) = mu_0`, `w(1) = μ_E − μ̄(0)`, `t(1) = ‖w(1)‖`, over `history` (sized
    /// for `config.max_iters` slots of `k = mu_e.len()`).
    pub fn start(
        config: Config,
        mu_e: &'a [f32],
        mu_0: &[f32],
        history: History<'a>,
    ) -> Result<Self, Error> {
        let k = mu_e.len();
        if k == 0 || config.max_iters == 0 || !(config.epsilon.is_finite() && config.epsilon >= 0.0)
        {
            return Err(Error::Config);
        }
        let n = config.max_iters as usize;
        for (buffer, needed, got) in [
            (Buffer::Mu, k, mu_0.len()),
            (Buffer::HistoryMu, n * k, history.mu.len()),
            (Buffer::HistoryMuBar, n * k, history.mu_bar.len()),
            (Buffer::HistoryW, n * k, history.w.len()),
            (Buffer::HistoryT, n, history.t.len()),
        ] {
            if needed != got {
                return Err(Error::Length {
                    buffer,
                    needed: needed as u64,
                    got: got as u64,
                });
            }
        }
        finite(Buffer::Expert, mu_e)?;
        finite(Buffer::Mu, mu_0)?;
        let mut p = Projection {
            config,
            mu_e,
            h: history,
            k,
            i: 0,
            status: Status::Running,
        };
        p.h.mu[..k].copy_from_slice(mu_0);
        p.h.mu_bar[..k].copy_from_slice(mu_0);
        p.finish_iteration(0);
        Ok(p)
    }

    /// With `μ̄(j)` in slot `j`: `w(j+1)`, `t(j+1)`, `i = j + 1`, the status.
    fn finish_iteration(&mut self, j: usize) {
        let k = self.k;
        let at = j * k;
        for ((w, &e), &b) in self.h.w[at..at + k]
            .iter_mut()
            .zip(self.mu_e)
            .zip(&self.h.mu_bar[at..at + k])
        {
            *w = e - b;
        }
        let t = norm(&self.h.w[at..at + k]);
        self.h.t[j] = t;
        self.i = j as u32 + 1;
        self.status = if t <= self.config.epsilon {
            Status::Converged
        } else if self.i >= self.config.max_iters {
            Status::Cap
        } else {
            Status::Running
        };
    }

    /// One iteration with `μ(i)` of the policy trained on the current `w(i)` (module
    /// docs). Returns the new status; [`Projection::w`] and [`Projection::t`] are then
    /// `w(i+1)` and `t(i+1)`, unless it is [`Status::Stalled`] (nothing changed).
    pub fn step(&mut self, mu: &[f32]) -> Result<Status, Error> {
        if self.status.is_done() {
            return Err(Error::Finished(self.status));
        }
        let k = self.k;
        if mu.len() != k {
            return Err(Error::Length {
                buffer: Buffer::Mu,
                needed: k as u64,
                got: mu.len() as u64,
            });
        }
        finite(Buffer::Mu, mu)?;
        let prev = (self.i as usize - 1) * k; // slot i − 1 holds μ̄(i − 1)
        let bar = &self.h.mu_bar[prev..prev + k];
        let (mut uu, mut ud) = (0.0f64, 0.0f64);
        for ((&m, &b), &e) in mu.iter().zip(bar).zip(self.mu_e) {
            let u = m as f64 - b as f64;
            uu += u * u;
            ud += u * (e as f64 - b as f64);
        }
        if uu == 0.0 {
            self.status = Status::Stalled;
            return Ok(self.status);
        }
        let lambda = ud / uu;
        let j = self.i as usize; // the new slot
        let at = j * k;
        let (done, rest) = self.h.mu_bar.split_at_mut(at);
        let bar = &done[prev..prev + k];
        for ((nb, &b), &m) in rest[..k].iter_mut().zip(bar).zip(mu) {
            let u = m as f64 - b as f64;
            *nb = (b as f64 + lambda * u) as f32;
        }
        self.h.mu[at..at + k].copy_from_slice(mu);
        self.finish_iteration(j);
        Ok(self.status)
    }

    /// The status.
    pub fn status(&self) -> Status {
        self.status
    }

    /// `i`: how many values of `w` have been computed.
    pub fn iteration(&self) -> u32 {
        self.i
    }

    /// The current reward weights `w(i)` (train the next policy on these).
    pub fn w(&self) -> &[f32] {
        let at = (self.i as usize - 1) * self.k;
        &self.h.w[at..at + self.k]
    }

    /// The current margin `t(i) = ‖w(i)‖`.
    pub fn t(&self) -> f32 {
        self.h.t[self.i as usize - 1]
    }

    /// The current `μ̄(i − 1)`.
    pub fn mu_bar(&self) -> &[f32] {
        let at = (self.i as usize - 1) * self.k;
        &self.h.mu_bar[at..at + self.k]
    }

    /// μ_E.
    pub fn mu_e(&self) -> &[f32] {
        self.mu_e
    }

    /// The history (slots `0..iteration()` are filled).
    pub fn history(&self) -> &History<'a> {
        &self.h
    }

    /// The policy `j < iteration()` whose μ is closest to μ_E, and that distance
    /// (`‖μ_E − μ(j)‖`, first `j` on ties): the one to pick when no mixture is wanted.
    pub fn closest(&self) -> (u32, f32) {
        let k = self.k;
        let mut best = (0u32, f32::INFINITY);
        for j in 0..self.i as usize {
            let mut s = 0.0f64;
            for (&m, &e) in self.h.mu[j * k..(j + 1) * k].iter().zip(self.mu_e) {
                let d = e as f64 - m as f64;
                s += d * d;
            }
            let d = math::sqrt_f64(s) as f32;
            if d < best.1 {
                best = (j as u32, d);
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::disallowed_methods)]

    use super::*;
    extern crate std;
    use std::vec;
    use std::vec::Vec;

    struct Owned {
        mu: Vec<f32>,
        bar: Vec<f32>,
        w: Vec<f32>,
        t: Vec<f32>,
    }

    impl Owned {
        fn new(k: usize, n: usize) -> Owned {
            Owned {
                mu: vec![0.0; n * k],
                bar: vec![0.0; n * k],
                w: vec![0.0; n * k],
                t: vec![0.0; n],
            }
        }
        fn history(&mut self) -> History<'_> {
            History {
                mu: &mut self.mu,
                mu_bar: &mut self.bar,
                w: &mut self.w,
                t: &mut self.t,
            }
        }
    }

    #[test]
    fn hand_computed_iterations() {
        let cfg = Config {
            epsilon: 0.1,
            max_iters: 5,
        };
        let mut o = Owned::new(2, 5);
        let mu_e = [1.0f32, 1.0];
        let mut p = Projection::start(cfg, &mu_e, &[0.0, 0.0], o.history()).unwrap();
        assert_eq!(p.t(), core::f32::consts::SQRT_2);
        // μ(1) = (2, 0): u = (2, 0), λ = 2/4, μ̄(1) = (1, 0), w(2) = (0, 1), t = 1.
        assert_eq!(p.step(&[2.0, 0.0]).unwrap(), Status::Running);
        assert_eq!(
            (p.mu_bar(), p.w(), p.t()),
            (&[1.0, 0.0][..], &[0.0, 1.0][..], 1.0)
        );
        // μ(2) = (0, 2): u = (−1, 2), uᵀ(μ_E − μ̄) = 2, uᵀu = 5, λ = 0.4,
        // μ̄(2) = (0.6, 0.8), w(3) = (0.4, 0.2), t = √0.2.
        assert_eq!(p.step(&[0.0, 2.0]).unwrap(), Status::Running);
        assert_eq!(p.mu_bar(), &[0.6, 0.8]);
        assert!((p.w()[0] - 0.4).abs() < 1e-7 && (p.w()[1] - 0.2).abs() < 1e-7);
        assert!((p.t() - libm::sqrtf(0.2)).abs() < 1e-7);
        assert_eq!(p.iteration(), 3);
        // The history: slot j holds μ(j), μ̄(j), w(j+1), t(j+1).
        let h = p.history();
        assert_eq!(&h.mu[..6], &[0.0, 0.0, 2.0, 0.0, 0.0, 2.0]);
        assert_eq!(&h.w[..4], &[1.0, 1.0, 0.0, 1.0]);
        assert_eq!(h.t[1], 1.0);
        // ‖μ_E − μ(j)‖ = √2 for all three: the first wins the tie.
        assert_eq!(p.closest(), (0, core::f32::consts::SQRT_2));
    }

    #[test]
    fn converges_when_the_expert_is_a_mixture_of_reachable_policies() {
        // Four "deterministic policies" with known feature expectations in [0, 3]^4; the
        // RL step returns the best of them for w (what an exact RL solver does when these
        // are the reachable deterministic policies). μ_E is a convex combination.
        let policies: [[f32; 4]; 4] = [
            [3.0, 0.5, 0.2, 1.0],
            [0.4, 2.8, 0.6, 0.1],
            [0.3, 0.2, 2.5, 0.4],
            [1.0, 1.0, 1.0, 2.9],
        ];
        let coef = [0.35f32, 0.25, 0.3, 0.1];
        let mut mu_e = [0.0f32; 4];
        for (p, c) in policies.iter().zip(coef) {
            for (e, v) in mu_e.iter_mut().zip(p) {
                *e += c * v;
            }
        }
        let best = |w: &[f32]| -> [f32; 4] {
            let mut b = policies[0];
            for p in &policies[1..] {
                if reward(w, p) > reward(w, &b) {
                    b = *p;
                }
            }
            b
        };
        // The projection method zigzags towards an interior μ_E, t falling roughly as
        // 1/√i (here about 100 iterations to ε = 0.1; checked against a float reference):
        // a cap of 200.
        let cfg = Config {
            epsilon: 0.1,
            max_iters: 200,
        };
        let n = cfg.max_iters as usize;
        let mut o = Owned::new(4, n);
        // μ(0): a "random policy" away from μ_E.
        let mut p = Projection::start(cfg, &mu_e, &[0.1, 0.1, 0.1, 0.1], o.history()).unwrap();
        let mut last = p.t();
        while p.status() == Status::Running {
            let mu = best(p.w());
            let s = p.step(&mu).unwrap();
            if s == Status::Stalled {
                break;
            }
            // ‖μ_E − μ̄‖ never grows: μ̄(i) is the projection onto a line through μ̄(i−1).
            assert!(p.t() <= last * (1.0 + 1e-6), "{} after {last}", p.t());
            last = p.t();
        }
        assert_eq!(p.status(), Status::Converged, "t = {}", p.t());
        assert!(p.t() <= 0.1);
        assert!(
            p.iteration() > 50 && p.iteration() < 150,
            "{}",
            p.iteration()
        );
        // The w history is what t measured.
        let i = p.iteration() as usize;
        for j in 0..i {
            let w = &p.history().w[j * 4..(j + 1) * 4];
            let t = libm::sqrt(w.iter().map(|&v| v as f64 * v as f64).sum::<f64>());
            assert!((p.history().t[j] as f64 - t).abs() < 1e-6);
        }
        assert_eq!(p.step(&[0.0; 4]), Err(Error::Finished(Status::Converged)));
    }

    #[test]
    fn an_unreachable_expert_hits_the_cap_and_a_repeated_policy_stalls() {
        // μ_E outside the hull of the two policies: t stays at the distance to the hull.
        let cfg = Config {
            epsilon: 0.1,
            max_iters: 3,
        };
        let mut o = Owned::new(2, 3);
        let mu_e = [1.0, 1.0];
        let mut p = Projection::start(cfg, &mu_e, &[0.0, 0.0], o.history()).unwrap();
        assert_eq!(p.step(&[1.0, 0.0]).unwrap(), Status::Running);
        assert_eq!(p.step(&[0.0, 0.0]).unwrap(), Status::Cap);
        assert!(p.t() > 0.9);
        // The stall guard: the new μ equals μ̄, uᵀu = 0, nothing divides, nothing moves.
        let mut o = Owned::new(2, 3);
        let mut p = Projection::start(cfg, &mu_e, &[0.5, 0.25], o.history()).unwrap();
        let (w, t) = (p.w().to_vec(), p.t());
        assert_eq!(p.step(&[0.5, 0.25]).unwrap(), Status::Stalled);
        assert_eq!((p.w(), p.t(), p.iteration()), (&w[..], t, 1));
        assert_eq!(p.step(&[0.0, 0.0]), Err(Error::Finished(Status::Stalled)));
        // Converged at the start: μ(0) is already within ε.
        let mut o = Owned::new(2, 3);
        let p = Projection::start(cfg, &mu_e, &[0.95, 1.0], o.history()).unwrap();
        assert_eq!(p.status(), Status::Converged);
    }

    #[test]
    fn feature_expectations_of_the_pitch_feed_the_iteration() {
        // μ_E and μ(0) as pitch::features computes them (4 attackers × 26 features,
        // flattened): k = 104.
        use crate::pitch::ATTACKERS;
        use crate::pitch::features::{self, Discounted, Expectations, FEATURES};
        let mut rng = crate::rng::Rng::from_seed(6);
        let mut mean = |bias: f32| {
            let mut e = Expectations::new();
            for _ in 0..3 {
                let mut d = Discounted::new(features::GAMMA);
                for _ in 0..10 {
                    let phi: [[f32; FEATURES]; ATTACKERS] =
                        core::array::from_fn(|_| core::array::from_fn(|_| bias * rng.unit_f32()));
                    d.push_features(&phi);
                }
                e.add(&d);
            }
            e.mean()
        };
        let (expert, random) = (mean(1.0), mean(0.5));
        let k = ATTACKERS * FEATURES;
        let mut o = Owned::new(k, 4);
        let p = Projection::start(
            Config {
                epsilon: 0.1,
                max_iters: 4,
            },
            expert.as_flattened(),
            random.as_flattened(),
            o.history(),
        )
        .unwrap();
        assert_eq!(p.w().len(), 104);
        assert!(p.t() > 0.1);
        // wᵀφ of a state's features is its learned reward.
        let phi = [0.5f32; 104];
        let r = reward(p.w(), &phi);
        let direct: f32 = p.w().iter().map(|w| w * 0.5).sum();
        assert!((r - direct).abs() < 1e-4);
    }

    #[test]
    fn bad_inputs_are_refused() {
        let mut o = Owned::new(2, 3);
        let cfg = Config {
            epsilon: 0.1,
            max_iters: 3,
        };
        assert_eq!(
            Projection::start(cfg, &[f32::NAN, 0.0], &[0.0, 0.0], o.history()).err(),
            Some(Error::NonFinite {
                buffer: Buffer::Expert,
                index: 0
            })
        );
        assert!(matches!(
            Projection::start(cfg, &[0.0; 3], &[0.0; 3], o.history()),
            Err(Error::Length {
                buffer: Buffer::HistoryMu,
                ..
            })
        ));
        let bad = Config {
            max_iters: 0,
            ..cfg
        };
        assert_eq!(
            Projection::start(bad, &[0.0; 2], &[0.0; 2], o.history()).err(),
            Some(Error::Config)
        );
        let mu_e = [1.0, 1.0];
        let mut p = Projection::start(cfg, &mu_e, &[0.0; 2], o.history()).unwrap();
        assert_eq!(
            p.step(&[0.0, f32::INFINITY]),
            Err(Error::NonFinite {
                buffer: Buffer::Mu,
                index: 1
            })
        );
        assert_eq!(p.iteration(), 1);
    }
}
