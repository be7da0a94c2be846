//! `soccerlab demo`: the paper's Grid Soccer experiment set on its embedded defaults
//! (library: [`crate::grid::paper`]).

use super::{Jobs, Ui};
use crate::grid;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;

/// `demo`'s flags.
#[derive(Args)]
pub struct DemoArgs {
    /// Output folder.
    #[arg(long, default_value = "runs/demo")]
    out: PathBuf,
    /// Replace an existing set in --out.
    #[arg(long)]
    force: bool,
    /// Games per run.
    #[arg(long, default_value_t = 100_000)]
    games: u64,
    #[command(flatten)]
    jobs: Jobs,
}

/// Runs `demo`: seed 1; an existing set in `--out` is replaced only with `--force`.
pub fn run(args: DemoArgs, ui: Ui) -> Result<()> {
    grid::paper::run(
        &args.out,
        args.games,
        1,
        args.jobs.get()?,
        args.force,
        ui.progress,
    )?;
    super::grid::print_paper(&args.out)
}
