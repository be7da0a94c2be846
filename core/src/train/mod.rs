//! Training drivers: each composes an environment, a policy and a learning rule into a run
//! that is reproducible bit for bit from its seed and can stop and resume.
//!
//! | module | run | source |
//! |---|---|---|
//! | [`grid_q`] | tabular Q-learning on Grid Soccer, game after game against an opponent | Desai (2015) |
//! | [`grid_dp`] | the DP agent: exact model, then policy iteration | GSS `DPClient.cs` |
//! | [`pen`] | Pen Football rollouts over logical workers (learner on both sides, bots or league snapshots as opponents), GAE | `reference/pen-football.md` §14 |
//! | [`pitch`] | DDQN on the 4-vs-8 pitch: ε-greedy, n-step into prioritized replay, `R_basic + w·φ` per attacker, DQAAS supervision; μ(π) roll-outs for the IRL loop | `reference/pitch-irl.md` §8–10 |

pub mod grid_dp;
pub mod grid_q;
pub mod pen;
pub mod pitch;
