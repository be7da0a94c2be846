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
//! | [`replay`] | prioritized experience replay (proportional; `f64` sum/min trees) and uniform replay | Schaul et al. (2016) |
//! | [`nstep`] | n-step returns per stream, termination vs truncation | Sutton and Barto (2018) §7.1 |
//! | [`dqn`] | DQN and Double DQN over an MLP Q-network, Huber/MSE, PER weights, extra-loss hook | Mnih et al. (2015); van Hasselt et al. (2016) |
//! | [`dqaas`] | DQAAS's supervised cross-entropy and L2 terms | Fujii et al. (2023/2024) |
//! | [`dtw`] | dynamic time warping and DQAAS's per-step alignment | Sakoe and Chiba (1978) |
//! | [`irl`] | projection-method apprenticeship learning | Abbeel and Ng (2004) |
//!
//! Every rule is plain `f32` arithmetic in a fixed order over caller storage.

pub mod adam;
pub mod dqaas;
pub mod dqn;
pub mod dtw;
pub mod feudal;
pub mod gae;
pub mod irl;
pub mod nstep;
pub mod par;
pub mod policy_iteration;
pub mod ppo;
pub mod q;
pub mod reinforce;
pub mod replay;
pub mod schedule;
