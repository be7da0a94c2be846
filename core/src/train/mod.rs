//! Training drivers: each composes an environment, a policy and a learning rule into a run
//! that is reproducible bit for bit from its seed and can stop and resume.
//!
//! | module | run | source |
//! |---|---|---|
//! | [`grid_q`] | tabular Q-learning on Grid Soccer, game after game against an opponent | Desai (2015) |
//! | [`grid_dp`] | the DP agent: exact model, then policy iteration | GSS `DPClient.cs` |

pub mod grid_dp;
pub mod grid_q;
