//! `soccerlab fixtures …`: golden trajectories, regenerated on purpose or compared (library:
//! [`crate::fixtures`]).

use super::Ui;
use crate::fixtures;
use anyhow::Result;
use clap::Subcommand;
use std::path::PathBuf;

/// The `fixtures` subcommands.
#[derive(Subcommand)]
pub enum FixtureCommand {
    /// Regenerate every fixture file (on purpose: commit them with the reason).
    Bless {
        /// Fixture folder.
        #[arg(long)]
        dir: Option<PathBuf>,
    },
    /// Compare every fixture with a fresh replay.
    Check {
        /// Fixture folder.
        #[arg(long)]
        dir: Option<PathBuf>,
    },
}

/// Runs a `fixtures` subcommand.
pub fn run(cmd: FixtureCommand, _ui: Ui) -> Result<()> {
    match cmd {
        FixtureCommand::Bless { dir } => {
            let dir = dir.unwrap_or_else(fixtures::default_dir);
            for w in fixtures::bless(&dir)? {
                println!("blessed {w}");
            }
            Ok(())
        }
        FixtureCommand::Check { dir } => {
            let dir = dir.unwrap_or_else(fixtures::default_dir);
            let n = fixtures::check(&dir)?;
            println!("{n} fixtures match");
            Ok(())
        }
    }
}
