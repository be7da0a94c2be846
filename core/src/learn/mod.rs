//! Learning rules.
//!
//! | module | rule | source |
//! |---|---|---|
//! | [`q`] | one-step tabular Q-learning | Watkins (1989); Sutton and Barto (2018) eq. 6.8 |
//! | [`schedule`] | Desai's (2015) epsilon schedule | Desai (2015), section 4 |
//! | [`policy_iteration`] | policy iteration on a sparse model | Howard (1960); Sutton and Barto ch. 4.3 |
//! | [`adam`] | Adam as `torch.optim.Adam`, gradient-norm clipping | Kingma and Ba (2015); PyTorch documentation |
//! | [`gae`] | generalised advantage estimation, truncation bootstrapped or cut | Schulman et al. (2016) |
//!
//! Every rule is plain `f32` arithmetic in a fixed order over caller storage.

pub mod adam;
pub mod gae;
pub mod policy_iteration;
pub mod q;
pub mod schedule;
