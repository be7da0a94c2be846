//! # soccerlab-cli
//!
//! The `soccerlab` command: training runs into run folders, the papers' experiment sets,
//! plots and match renders, fixtures in their readable form, benchmarks. File formats, data
//! loaders and drivers are `soccerlab-std` (shared with the Python host); the rules and the
//! learning are `soccerlab-core`.

pub mod bench;
pub mod cmd;
pub mod fixtures;
pub mod grid;
pub mod pen;
pub mod pitch;
pub mod plot;
pub mod progress;

pub use soccerlab_std::{checkpoint, fsutil};
