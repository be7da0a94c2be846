//! One-step Q-learning: Q(s,a) <- Q(s,a) + alpha (r + gamma max_a' Q(s',a') - Q(s,a)).
//!
//! Watkins (1989); Sutton and Barto, *Reinforcement Learning* (2018), eq. 6.8. A terminal
//! transition does not bootstrap; a truncated one does (the state after a time limit is not
//! terminal, Pardo et al. 2018).

use crate::policy::QTable;

/// Step size and discount.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Params {
    /// Step size alpha (Desai 2015: 0.05).
    pub alpha: f32,
    /// Discount gamma (Desai 2015: 0.3).
    pub gamma: f32,
}

impl Params {
    /// The paper's values: alpha 0.05, gamma 0.3.
    pub const PAPER: Params = Params {
        alpha: 0.05,
        gamma: 0.3,
    };

    /// Checks `alpha` in (0, 1] and `gamma` in [0, 1].
    pub fn validate(&self) -> Result<(), ParamsError> {
        if !(self.alpha > 0.0 && self.alpha <= 1.0) {
            return Err(ParamsError::Alpha(self.alpha));
        }
        if !(0.0..=1.0).contains(&self.gamma) {
            return Err(ParamsError::Gamma(self.gamma));
        }
        Ok(())
    }
}

/// Why Q-learning parameters were refused.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ParamsError {
    /// The step size is outside (0, 1].
    Alpha(f32),
    /// The discount is outside [0, 1].
    Gamma(f32),
}

impl core::fmt::Display for ParamsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            ParamsError::Alpha(a) => write!(f, "alpha must be in (0, 1], got {a}"),
            ParamsError::Gamma(g) => write!(f, "gamma must be in [0, 1], got {g}"),
        }
    }
}

/// Applies one update. `next` is `None` for a terminal transition.
///
/// ```
/// use soccerlab_core::{learn::q, policy::QTable};
/// let mut v = [0.0f32; 4];
/// let mut t = QTable::new(&mut v, 2, 2).unwrap();
/// q::update(&mut t, q::Params { alpha: 0.5, gamma: 0.9 }, 0, 1, 10.0, None);
/// assert_eq!(t.get(0, 1), 5.0);
/// ```
#[inline]
pub fn update(table: &mut QTable<'_>, p: Params, s: u32, a: u32, reward: f32, next: Option<u32>) {
    let target = match next {
        Some(s2) => reward + p.gamma * table.max(s2),
        None => reward,
    };
    let old = table.get(s, a);
    table.set(s, a, old + p.alpha * (target - old));
}
