//! # soccerlab-std
//!
//! The std layer under both hosts (the `soccerlab` command and the Python package): every
//! file format and every std driver is written once here, so Python reads what the CLI
//! wrote with the same code. The rules and the learning live in `soccerlab-core`; this
//! crate moves data in and out and runs the core's drivers with std's allocator, files and
//! threads. No command-line parsing, progress bars or plots (those are the CLI's).
//!
//! | module | what it holds |
//! |---|---|
//! | [`checkpoint`] | versioned, checksummed checkpoint files (magic, kind, version, FNV-1a), written atomically |
//! | [`exec`] | a thread runner for the core's data-parallel learner chunks (same bits for any number of threads) |
//! | [`fsutil`] | atomic writes, run folders that refuse to overwrite |
//! | [`limits`] | the limits on every size that drives memory or time, named constants checked before allocation |
//! | [`fuzzing`] | the bodies of the fuzz targets in `fuzz/` and the stable replay of their kept corpus |
//! | [`grid`] | Grid Soccer: run configurations (JSON), agents by name, the Q-learning run format and driver, the DP solve |
//! | [`pen`] | Pen Football: agents by name, matches and recorded games, `.slpt` trajectories, drill runs |
//! | [`pitch`] | the pitch: Metrica loaders, demonstration extraction, demonstration sets (`.sldm`), the shot-rate grid, feature expectations |

pub mod checkpoint;
pub mod exec;
pub mod fsutil;
pub mod fuzzing;
pub mod grid;
pub mod limits;
pub mod pen;
pub mod pitch;

/// At most 64 characters of a user's string, with its length in bytes when cut: what every
/// error message that echoes user input shows (a 50 MB name gives a short message).
///
/// ```
/// assert_eq!(soccerlab_std::clip("atul"), "atul");
/// let long = "x".repeat(100);
/// assert_eq!(soccerlab_std::clip(&long), format!("{}... (100 bytes)", "x".repeat(64)));
/// ```
pub fn clip(s: &str) -> String {
    const MAX: usize = 64;
    match s.char_indices().nth(MAX) {
        Some((i, _)) => format!("{}... ({} bytes)", &s[..i], s.len()),
        None => s.to_string(),
    }
}
