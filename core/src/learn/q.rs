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
