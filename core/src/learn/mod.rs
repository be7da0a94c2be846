//! Learning rules.
//!
//! | module | rule | source |
//! |---|---|---|
//! | [`q`] | one-step tabular Q-learning | Watkins (1989); Sutton and Barto (2018) eq. 6.8 |
//! | [`schedule`] | Desai's (2015) epsilon schedule | Desai (2015), section 4 |
//! | [`policy_iteration`] | policy iteration on a sparse model | Howard (1960); Sutton and Barto ch. 4.3 |
//! | [`adam`] | Adam as `torch.optim.Adam`, gradient-norm clipping | Kingma and Ba (2015); PyTorch documentation |
//! | [`gae`] | generalised advantage estimation, truncation bootstrapped or cut | Schulman et al. (2016) |
//! | [`ppo`] | PPO-clip over an MLP with factored heads and a value output | Schulman et al. (2017) |
//! | [`feudal`] | PPO for the feudal network: worker and manager in one loss | Schulman et al. (2017); Vezhnevets et al. (2017) |
//! | [`reinforce`] | REINFORCE as Pen Football's reference ran it (no baseline) | Williams (1992) |
//! | [`par`] | data-parallel chunk jobs behind a runner the host implements (no threads in the core) | — |
//!
//! Every rule is plain `f32` arithmetic in a fixed order over caller storage.

pub mod adam;
pub mod feudal;
pub mod gae;
pub mod par;
pub mod policy_iteration;
pub mod ppo;
pub mod q;
pub mod reinforce;
pub mod schedule;
