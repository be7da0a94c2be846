//! Grid Soccer on the host: run configurations, agents named on the command line (or in
//! Python), the Q-learning run (checkpoint format and driver) and the DP agent's solve.

pub mod agents;
pub mod config;
pub mod run;
pub mod solve;
