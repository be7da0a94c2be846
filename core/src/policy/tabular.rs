//! A tabular state-action value function on caller storage (Watkins 1989; Sutton and Barto,
//! *Reinforcement Learning*, 2nd ed., ch. 6).

use crate::rng::Rng;
use core::fmt;

/// Why a table could not be made.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TableError {
    /// The storage does not hold `states * actions` values.
    WrongLength {
        /// Values needed.
        needed: u64,
        /// Values given.
        got: u64,
    },
    /// Zero actions.
    NoActions,
}

impl fmt::Display for TableError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            TableError::WrongLength { needed, got } => {
                write!(
                    f,
                    "Q-table storage holds {got} values, the state and action spaces need {needed}"
                )
            }
            TableError::NoActions => write!(f, "a Q-table needs at least one action"),
        }
    }
}

/// Q(s, a) for `states x actions`, row-major in state order.
///
/// ```
/// use soccerlab_core::policy::QTable;
/// let mut storage = [0.0f32; 6];
/// let mut q = QTable::new(&mut storage, 3, 2).unwrap();
/// q.set(1, 1, 2.5);
/// assert_eq!(q.greedy_first(1), 1);
/// ```
#[derive(Debug)]
pub struct QTable<'a> {
    values: &'a mut [f32],
    states: u32,
    actions: u32,
}

impl<'a> QTable<'a> {
    /// Wraps `values`, which must hold exactly `states * actions` values.
    pub fn new(values: &'a mut [f32], states: u32, actions: u32) -> Result<Self, TableError> {
        if actions == 0 {
            return Err(TableError::NoActions);
        }
        let needed = states as u64 * actions as u64;
        if values.len() as u64 != needed {
            return Err(TableError::WrongLength {
                needed,
                got: values.len() as u64,
            });
        }
        Ok(QTable {
            values,
            states,
            actions,
        })
    }

    /// Number of states.
    pub fn states(&self) -> u32 {
        self.states
    }

    /// Number of actions.
    pub fn actions(&self) -> u32 {
        self.actions
    }

    /// All values, row-major.
    pub fn values(&self) -> &[f32] {
        self.values
    }

    /// The action values of state `s`.
    #[inline]
    pub fn row(&self, s: u32) -> &[f32] {
        let a = self.actions as usize;
        &self.values[s as usize * a..(s as usize + 1) * a]
    }

    /// Q(s, a).
    #[inline]
    pub fn get(&self, s: u32, a: u32) -> f32 {
        self.values[(s * self.actions + a) as usize]
    }

    /// Sets Q(s, a).
    #[inline]
    pub fn set(&mut self, s: u32, a: u32, v: f32) {
        self.values[(s * self.actions + a) as usize] = v;
    }

    /// max_a Q(s, a).
    #[inline]
    pub fn max(&self, s: u32) -> f32 {
        let row = self.row(s);
        let mut best = row[0];
        for &v in &row[1..] {
            if v > best {
                best = v;
            }
        }
        best
    }

    /// The lowest-index greedy action (deterministic, for evaluation and rendering).
    pub fn greedy_first(&self, s: u32) -> u32 {
        let row = self.row(s);
        let mut best = 0;
        for (a, &v) in row.iter().enumerate() {
            if v > row[best] {
                best = a;
            }
        }
        best as u32
    }

    /// A greedy action, ties broken uniformly at random.
    #[inline]
    pub fn greedy(&self, s: u32, rng: &mut Rng) -> u32 {
        let row = self.row(s);
        let best = self.max(s);
        let ties = row.iter().filter(|&&v| v == best).count() as u32;
        if ties <= 1 {
            return row.iter().position(|&v| v == best).unwrap_or(0) as u32;
        }
        let mut k = rng.below(ties);
        for (a, &v) in row.iter().enumerate() {
            if v == best {
                if k == 0 {
                    return a as u32;
                }
                k -= 1;
            }
        }
        0
    }

    /// With probability `epsilon` a uniformly random action, otherwise [`QTable::greedy`].
    #[inline]
    pub fn epsilon_greedy(&self, s: u32, epsilon: f32, rng: &mut Rng) -> u32 {
        if rng.chance(epsilon) {
            rng.below(self.actions)
        } else {
            self.greedy(s, rng)
        }
    }
}
