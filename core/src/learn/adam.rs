//! Adam (Kingma and Ba, "Adam: A Method for Stochastic Optimization", 2015) as PyTorch's
//! `torch.optim.Adam` computes it (PyTorch documentation, `torch.optim.Adam`, the
//! single-tensor path, no weight decay, no amsgrad, not maximising), over caller slices.
//!
//! With step `t` (from 1), gradient `g`, and the moments `m`, `v` starting at 0:
//!
//! ```text
//! m ← m + (1 − β₁)(g − m)                  m.lerp_(g, 1 − β₁)
//! v ← v·β₂ + ((1 − β₂)·g)·g                v.mul_(β₂).addcmul_(g, g, value = 1 − β₂)
//! step = lr / (1 − β₁ᵗ)                    Python floats (f64), then rounded to f32
//! bc2 = √(1 − β₂ᵗ)
//! p ← p + (−step · m) / (√v / bc2 + ε)     p.addcdiv_(m, √v / bc2 + ε, value = −step)
//! ```
//!
//! which is `p −= lr · m̂ / (√v̂ + ε)` with the bias-corrected `m̂ = m / (1 − β₁ᵗ)` and
//! `v̂ = v / (1 − β₂ᵗ)`. The per-element operations are `f32` in exactly that order, one
//! rounding each and never fused (PyTorch's vectorised CPU kernels fuse `lerp`, so their
//! last bits can differ). The scalars are `f64` as PyTorch's are Python floats, but `β₁ᵗ`
//! and `β₂ᵗ` are running products kept in [`State`] instead of `powf` (they differ from
//! `pow` by a few `f64` ulps after thousands of steps). PyTorch's defaults: β = (0.9,
//! 0.999), ε = 1e-8.
//!
//! [`clip_grad_norm`] is `torch.nn.utils.clip_grad_norm_` over one flat gradient.

use crate::math;
use core::fmt;

/// Why a step was refused (nothing was written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error {
    /// The parameters, gradients and moments do not have one length.
    Length {
        /// Length of the moments.
        moments: u64,
        /// Length of the parameters.
        params: u64,
        /// Length of the gradients.
        grads: u64,
    },
    /// `m` and `v` have different lengths.
    Moments {
        /// Length of `m`.
        m: u64,
        /// Length of `v`.
        v: u64,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Length {
                moments,
                params,
                grads,
            } => write!(
                f,
                "Adam moments hold {moments} values, parameters {params}, gradients {grads}"
            ),
            Error::Moments { m, v } => {
                write!(f, "Adam moments differ in length: m {m}, v {v}")
            }
        }
    }
}

/// The hyperparameters other than the learning rate (which each step takes, so that a
/// schedule can change it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// β₁, the decay of the first moment.
    pub beta1: f64,
    /// β₂, the decay of the second moment.
    pub beta2: f64,
    /// ε, added to the denominator.
    pub eps: f64,
}

impl Config {
    /// PyTorch's defaults: β = (0.9, 0.999), ε = 1e-8.
    pub const TORCH: Config = Config {
        beta1: 0.9,
        beta2: 0.999,
        eps: 1e-8,
    };
}

impl Default for Config {
    fn default() -> Self {
        Config::TORCH
    }
}

/// The scalar state besides the moments: what a checkpoint saves with `m` and `v`.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct State {
    /// Steps taken.
    pub step: u64,
    /// β₁ᵗ, the product of `step` factors β₁.
    pub beta1_t: f64,
    /// β₂ᵗ.
    pub beta2_t: f64,
}

impl State {
    /// Before the first step.
    pub const START: State = State {
        step: 0,
        beta1_t: 1.0,
        beta2_t: 1.0,
    };
}

/// Adam over the caller's moment slices.
///
/// ```
/// use soccerlab_core::learn::adam::{Adam, Config};
/// let (mut m, mut v) = ([0.0f32; 2], [0.0f32; 2]);
/// let mut opt = Adam::new(Config::TORCH, &mut m, &mut v).unwrap();
/// let mut p = [1.0f32, -1.0];
/// opt.step(0.1, &mut p, &[0.5, -2.0]).unwrap();
/// // The first step moves every parameter by about lr against its gradient's sign.
/// assert!((p[0] - 0.9).abs() < 1e-6 && (p[1] + 0.9).abs() < 1e-6);
/// assert_eq!(opt.state().step, 1);
/// ```
#[derive(Debug)]
pub struct Adam<'a> {
    config: Config,
    state: State,
    m: &'a mut [f32],
    v: &'a mut [f32],
}

impl<'a> Adam<'a> {
    /// A fresh optimiser: zeroes `m` and `v`.
    pub fn new(config: Config, m: &'a mut [f32], v: &'a mut [f32]) -> Result<Self, Error> {
        m.fill(0.0);
        v.fill(0.0);
        Adam::resume(config, State::START, m, v)
    }

    /// An optimiser continuing from a saved `state` with the saved moments in `m`, `v`.
    pub fn resume(
        config: Config,
        state: State,
        m: &'a mut [f32],
        v: &'a mut [f32],
    ) -> Result<Self, Error> {
        if m.len() != v.len() {
            return Err(Error::Moments {
                m: m.len() as u64,
                v: v.len() as u64,
            });
        }
        Ok(Adam {
            config,
            state,
            m,
            v,
        })
    }

    /// The hyperparameters.
    pub fn config(&self) -> Config {
        self.config
    }

    /// The scalar state, for a checkpoint.
    pub fn state(&self) -> State {
        self.state
    }

    /// The first moments.
    pub fn m(&self) -> &[f32] {
        self.m
    }

    /// The second moments.
    pub fn v(&self) -> &[f32] {
        self.v
    }

    /// Number of parameters.
    pub fn len(&self) -> usize {
        self.m.len()
    }

    /// Whether there are no parameters.
    pub fn is_empty(&self) -> bool {
        self.m.is_empty()
    }

    /// One step with learning rate `lr` (module docs).
    pub fn step(&mut self, lr: f32, params: &mut [f32], grads: &[f32]) -> Result<(), Error> {
        let n = self.m.len();
        if params.len() != n || grads.len() != n {
            return Err(Error::Length {
                moments: n as u64,
                params: params.len() as u64,
                grads: grads.len() as u64,
            });
        }
        let c = self.config;
        let s = &mut self.state;
        s.step += 1;
        s.beta1_t *= c.beta1;
        s.beta2_t *= c.beta2;
        // PyTorch's Python-float scalars, rounded to f32 where the tensor ops take them.
        let step_size = (lr as f64 / (1.0 - s.beta1_t)) as f32;
        let bc2_sqrt = math::sqrt_f64(1.0 - s.beta2_t) as f32;
        let w1 = (1.0 - c.beta1) as f32;
        let b2 = c.beta2 as f32;
        let c2 = (1.0 - c.beta2) as f32;
        let eps = c.eps as f32;
        let neg_step = -step_size;
        let small = math::abs(w1) < 0.5;
        let one_minus_w1 = 1.0 - w1;
        for (((p, &g), m), v) in params
            .iter_mut()
            .zip(grads)
            .zip(self.m.iter_mut())
            .zip(self.v.iter_mut())
        {
            // torch.lerp: the two forms it picks between by the weight's size.
            *m = if small {
                *m + w1 * (g - *m)
            } else {
                g - (g - *m) * one_minus_w1
            };
            *v = *v * b2 + c2 * g * g;
            let denom = math::sqrt(*v) / bc2_sqrt + eps;
            *p += neg_step * *m / denom;
        }
        Ok(())
    }
}

/// Scales `grads` so that their Euclidean norm is at most `max_norm`, as
/// `torch.nn.utils.clip_grad_norm_` does over one flat gradient, and returns the norm before
/// clipping: `norm = √(Σ g²)` (squares summed in index order), and when
/// `c = max_norm / (norm + 1e-6)` is below 1, every gradient is multiplied by `c`
/// (PyTorch multiplies by `min(c, 1)` always; by 1 it changes nothing). A non-finite
/// norm is returned as it is, and the gradients are then scaled by NaN or 0 as PyTorch
/// would: check the norm.
///
/// ```
/// use soccerlab_core::learn::adam::clip_grad_norm;
/// let mut g = [3.0f32, 4.0];
/// assert_eq!(clip_grad_norm(&mut g, 1.0), 5.0);
/// assert!((g[0] - 0.6).abs() < 1e-6 && (g[1] - 0.8).abs() < 1e-6);
/// ```
pub fn clip_grad_norm(grads: &mut [f32], max_norm: f32) -> f32 {
    let norm = grad_norm(grads);
    let coef = max_norm / (norm + 1e-6);
    // `coef < 1.0` is false for NaN: then clamp(NaN, max = 1) is NaN in PyTorch too.
    if coef < 1.0 || coef.is_nan() {
        for g in grads.iter_mut() {
            *g *= coef;
        }
    }
    norm
}

/// `√(Σ g²)`, squares summed in index order in `f32`.
pub fn grad_norm(grads: &[f32]) -> f32 {
    let mut sq = 0.0f32;
    for &g in grads {
        sq += g * g;
    }
    math::sqrt(sq)
}

#[cfg(test)]
mod tests {
    // The references here are f64 computed with std's methods: an independent check of the
    // f32 code within stated tolerances, never part of a result, so platform differences
    // in them do not matter (the determinism contract concerns the code under test).
    #![allow(clippy::disallowed_methods)]

    use super::*;
    extern crate std;
    use std::vec::Vec;

    /// PyTorch's formulas in f64 with `powf`, element by element.
    fn reference(steps: &[Vec<f32>], lr: f64, p0: &[f32]) -> Vec<f64> {
        let (b1, b2, eps) = (0.9f64, 0.999f64, 1e-8f64);
        let mut p: Vec<f64> = p0.iter().map(|&x| x as f64).collect();
        let mut m = std::vec![0.0f64; p.len()];
        let mut v = std::vec![0.0f64; p.len()];
        for (t, g) in steps.iter().enumerate() {
            let t = (t + 1) as i32;
            for i in 0..p.len() {
                let g = g[i] as f64;
                m[i] = b1 * m[i] + (1.0 - b1) * g;
                v[i] = b2 * v[i] + (1.0 - b2) * g * g;
                let mh = m[i] / (1.0 - libm::pow(b1, t as f64));
                let vh = v[i] / (1.0 - libm::pow(b2, t as f64));
                p[i] -= lr * mh / (libm::sqrt(vh) + eps);
            }
        }
        p
    }

    #[test]
    fn follows_the_pytorch_formula() {
        let mut r = crate::rng::Rng::from_seed(4);
        let n = 16;
        let p0: Vec<f32> = (0..n).map(|_| r.unit_f32() - 0.5).collect();
        let steps: Vec<Vec<f32>> = (0..50)
            .map(|_| (0..n).map(|_| (r.unit_f32() - 0.4) * 3.0).collect())
            .collect();
        let (mut m, mut v) = (std::vec![0.0; n], std::vec![0.0; n]);
        let mut opt = Adam::new(Config::TORCH, &mut m, &mut v).unwrap();
        let mut p = p0.clone();
        for g in &steps {
            opt.step(1e-2, &mut p, g).unwrap();
        }
        let want = reference(&steps, 1e-2f32 as f64, &p0);
        for (a, b) in p.iter().zip(&want) {
            assert!((*a as f64 - b).abs() < 1e-5, "{a} vs {b}");
        }
        assert_eq!(opt.state().step, 50);
        assert!((opt.state().beta2_t - libm::pow(0.999, 50.0)).abs() < 1e-15);
    }

    #[test]
    fn known_first_steps() {
        // Step 1: m = 0.1 g, v = 0.001 g², m̂ = g, v̂ = g², p −= lr · g / (|g| + ε).
        let (mut m, mut v) = ([0.0f32; 1], [0.0f32; 1]);
        let mut opt = Adam::new(Config::TORCH, &mut m, &mut v).unwrap();
        let mut p = [0.0f32];
        opt.step(1e-3, &mut p, &[2.0]).unwrap();
        assert!((p[0] + 1e-3).abs() < 1e-9);
        assert_eq!(opt.m()[0], 0.2);
        // A zero gradient from a zero state moves nothing.
        let (mut m, mut v) = ([0.0f32; 1], [0.0f32; 1]);
        let mut opt = Adam::new(Config::TORCH, &mut m, &mut v).unwrap();
        let mut p = [0.25f32];
        opt.step(1e-3, &mut p, &[0.0]).unwrap();
        assert_eq!(p[0], 0.25);
    }

    #[test]
    fn saved_state_resumes_bit_for_bit() {
        let g = [[0.5f32, -1.0, 0.25], [0.1, 0.2, -0.3], [1.0, -1.0, 0.5]];
        let (mut m, mut v) = ([0.0f32; 3], [0.0f32; 3]);
        let mut straight = [1.0f32, 2.0, 3.0];
        {
            let mut opt = Adam::new(Config::TORCH, &mut m, &mut v).unwrap();
            for gi in &g {
                opt.step(0.01, &mut straight, gi).unwrap();
            }
        }
        let (mut m2, mut v2) = ([0.0f32; 3], [0.0f32; 3]);
        let mut resumed = [1.0f32, 2.0, 3.0];
        let state = {
            let mut opt = Adam::new(Config::TORCH, &mut m2, &mut v2).unwrap();
            opt.step(0.01, &mut resumed, &g[0]).unwrap();
            opt.state()
        };
        let mut opt = Adam::resume(Config::TORCH, state, &mut m2, &mut v2).unwrap();
        for gi in &g[1..] {
            opt.step(0.01, &mut resumed, gi).unwrap();
        }
        assert_eq!(straight.map(f32::to_bits), resumed.map(f32::to_bits));
    }

    #[test]
    fn lengths_are_checked() {
        let (mut m, mut v) = ([0.0f32; 2], [0.0f32; 3]);
        assert_eq!(
            Adam::new(Config::TORCH, &mut m, &mut v).err(),
            Some(Error::Moments { m: 2, v: 3 })
        );
        let (mut m, mut v) = ([0.0f32; 2], [0.0f32; 2]);
        let mut opt = Adam::new(Config::TORCH, &mut m, &mut v).unwrap();
        let mut p = [0.0f32; 2];
        assert!(matches!(
            opt.step(0.1, &mut p, &[0.0]),
            Err(Error::Length { grads: 1, .. })
        ));
        assert_eq!(opt.state(), State::START);
    }

    #[test]
    fn clipping_follows_pytorch() {
        let mut g = [0.3f32, 0.4];
        assert_eq!(clip_grad_norm(&mut g, 1.0), 0.5);
        assert_eq!(g, [0.3, 0.4]); // under the limit: unchanged
        let mut g = [f32::NAN, 1.0];
        assert!(clip_grad_norm(&mut g, 1.0).is_nan());
        let mut g = [30.0f32, 40.0];
        let n = clip_grad_norm(&mut g, 5.0);
        assert_eq!(n, 50.0);
        let c = 5.0f32 / (50.0 + 1e-6);
        assert_eq!(g, [30.0 * c, 40.0 * c]);
    }
}
