//! Grid Soccer commands: a training run into a folder, the paper's experiment set, watching
//! games. Formats, agents, the run driver and the DP solve are `soccerlab_std::grid`.

pub mod paper;
pub mod play;
pub mod train;

pub use soccerlab_std::grid::{agents, config, run, solve};
