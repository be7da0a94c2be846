//! Learning rules.
//!
//! | module | rule | source |
//! |---|---|---|
//! | [`q`] | one-step tabular Q-learning | Watkins (1989); Sutton and Barto (2018) eq. 6.8 |
//! | [`schedule`] | Desai's (2015) epsilon schedule | Desai (2015), section 4 |
//! | [`policy_iteration`] | policy iteration on a sparse model | Howard (1960); Sutton and Barto ch. 4.3 |
//!
//! Every rule is plain `f32` arithmetic in a fixed order over caller storage.

pub mod policy_iteration;
pub mod q;
pub mod schedule;
