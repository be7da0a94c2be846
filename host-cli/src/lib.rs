//! # soccerlab-cli
//!
//! The `soccerlab` command and the std glue that both hosts share: run folders, atomic
//! files, versioned checkpoints, training drivers, fixtures, plots and benchmarks. The rules
//! and the learning live in `soccerlab-core`; this crate only moves data in and out.

pub mod bench;
pub mod checkpoint;
pub mod fixtures;
pub mod fsutil;
pub mod grid;
pub mod pen;
pub mod pitch;
pub mod plot;
pub mod progress;
