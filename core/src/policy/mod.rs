//! Policies over caller-owned storage.
//!
//! [`tabular::QTable`] is a state-action value table on a borrowed `&mut [f32]`, with greedy
//! and epsilon-greedy action selection. Ties are broken uniformly at random from an explicit
//! RNG, never by iteration accidents, so selection is reproducible.
//!
//! | module | what it holds |
//! |---|---|
//! | [`tabular`] | a Q-table on caller storage |
//! | [`mlp`] | a ReLU MLP over caller parameters: PyTorch's default init, batched and batch-1 forward, backward |
//! | [`dist`] | factored categorical heads over MLP outputs: sampling, greedy, log-probabilities, entropy and their gradient |

pub mod dist;
pub mod mlp;
pub mod tabular;

pub use tabular::{QTable, TableError};
