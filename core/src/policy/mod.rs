//! Policies over caller-owned storage.
//!
//! [`tabular::QTable`] is a state-action value table on a borrowed `&mut [f32]`, with greedy
//! and epsilon-greedy action selection. Ties are broken uniformly at random from an explicit
//! RNG, never by iteration accidents, so selection is reproducible.

pub mod tabular;

pub use tabular::{QTable, TableError};
