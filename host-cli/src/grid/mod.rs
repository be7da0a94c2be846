//! Grid Soccer on the host: run configuration, training runs, the paper's experiment set,
//! the DP solver and watching games.

pub mod agents;
pub mod config;
pub mod paper;
pub mod play;
pub mod solve;
pub mod train;
