//! `soccerlab bench`: throughput figures (library: [`crate::bench`]).

use super::Ui;
use crate::{bench, fsutil};
use anyhow::{Result, bail};
use clap::Args;
use std::path::PathBuf;
use std::time::Duration;

/// `bench`'s flags.
#[derive(Args)]
pub struct BenchArgs {
    /// Minimum seconds per environment measurement.
    #[arg(long, default_value_t = 1.0)]
    seconds: f64,
    /// Games per Q-learning run measured.
    #[arg(long, default_value_t = 100_000)]
    games: u64,
    /// Also write the figures as JSON.
    #[arg(long)]
    json: Option<PathBuf>,
    /// Replace an existing --json file.
    #[arg(long)]
    force: bool,
    /// Measure only one system's figures.
    #[arg(long, value_enum, default_value = "all")]
    only: bench::Systems,
}

/// Runs `bench`.
pub fn run(args: BenchArgs, _ui: Ui) -> Result<()> {
    let BenchArgs {
        seconds,
        games,
        json,
        only,
        force,
    } = args;
    use soccerlab_std::limits::MAX_BENCH_SECONDS;
    if !(seconds > 0.0 && seconds.is_finite()) {
        bail!("--seconds must be a positive number");
    }
    if seconds > MAX_BENCH_SECONDS {
        bail!(
            "--seconds {seconds:e} is above the limit of {MAX_BENCH_SECONDS} s per measurement (MAX_BENCH_SECONDS)"
        );
    }
    if let Some(p) = &json {
        fsutil::Outputs::new(force).file("--json", p)?;
    }
    let figures = bench::run(only, Duration::from_secs_f64(seconds), games)?;
    bench::print(&figures);
    if let Some(p) = json {
        fsutil::write_text(&p, &serde_json::to_string_pretty(&figures)?)?;
    }
    Ok(())
}
