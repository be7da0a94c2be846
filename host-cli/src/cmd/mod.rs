//! The command line of `soccerlab`: the top-level [`Cli`] and one module per system.
//!
//! | command | module |
//! |---|---|
//! | `soccerlab demo` | [`demo`] |
//! | `soccerlab grid …` | [`grid`] |
//! | `soccerlab pen …` | [`pen`] |
//! | `soccerlab pitch …` | [`pitch`] |
//! | `soccerlab fixtures …` | [`fixtures`] |
//! | `soccerlab bench` | [`bench`](mod@bench) |
//!
//! Each module holds its clap types (a `Subcommand` enum, or an `Args` struct for a
//! single command) and its handler, `run`. A new subcommand of a system touches only that
//! system's module (and the library code it calls); a new system adds a module and one
//! [`Command`] variant here. Arguments shared between systems are groups here ([`Jobs`]).

pub mod bench;
pub mod demo;
pub mod fixtures;
pub mod grid;
pub mod pen;
pub mod pitch;

use clap::{Args, Parser, Subcommand};
use std::process::ExitCode;

/// The `soccerlab` command line.
#[derive(Parser)]
#[command(
    name = "soccerlab",
    version,
    about = "Train soccer-playing agents on deterministic engines",
    long_about = None
)]
pub struct Cli {
    /// The command.
    #[command(subcommand)]
    pub command: Command,
}

/// The top-level commands: one per system (and the demo).
#[derive(Subcommand)]
pub enum Command {
    /// The main job on its embedded defaults: Desai (2015)'s Grid Soccer experiments
    /// (8 Q-learning runs of 100,000 games), figures and report in runs/demo.
    Demo(demo::DemoArgs),
    /// Grid Soccer: train, reproduce the paper, solve, play.
    #[command(subcommand)]
    Grid(grid::GridCommand),
    /// Pen Football: matches between agents, watching a game as a GIF, replaying a recording.
    #[command(subcommand)]
    Pen(pen::PenCommand),
    /// Pitch: demonstrations from Metrica-layout tracking and events, the shot-rate grid,
    /// feature expectations.
    #[command(subcommand)]
    Pitch(pitch::PitchCommand),
    /// Golden trajectories: regenerate on purpose or compare.
    #[command(subcommand)]
    Fixtures(fixtures::FixtureCommand),
    /// Measure throughput (steps/s, games/s).
    Bench(bench::BenchArgs),
}

/// What a handler may ask of the process it runs in.
#[derive(Clone, Copy, Debug)]
pub struct Ui {
    /// Draw progress bars (standard error is a terminal).
    pub progress: bool,
}

impl Ui {
    /// The process's: progress bars when standard error is a terminal.
    pub fn detect() -> Ui {
        Ui {
            progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
        }
    }
}

/// `--jobs`, for commands that spread independent work over threads.
#[derive(Args, Clone, Copy, Debug)]
pub struct Jobs {
    /// Worker threads (results do not depend on it).
    #[arg(long)]
    jobs: Option<usize>,
}

impl Jobs {
    /// The number of threads: `--jobs`, else the machine's available parallelism.
    pub fn get(self) -> usize {
        self.jobs.unwrap_or_else(|| {
            std::thread::available_parallelism()
                .map(|n| n.get())
                .unwrap_or(1)
        })
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli, ui: Ui) -> anyhow::Result<()> {
    match cli.command {
        Command::Demo(args) => demo::run(args, ui),
        Command::Grid(cmd) => grid::run(cmd, ui),
        Command::Pen(cmd) => pen::run(cmd, ui),
        Command::Pitch(cmd) => pitch::run(cmd, ui),
        Command::Fixtures(cmd) => fixtures::run(cmd, ui),
        Command::Bench(args) => bench::run(args, ui),
    }
}

/// The whole program: parses the command line (clap prints its refusals and exits 2, or 0 for
/// `--help` and `--version`), runs it, and on failure prints `error: …` with its causes and
/// exits 1.
pub fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    match run(cli, Ui::detect()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_tree_is_consistent() {
        Cli::command().debug_assert();
    }
}
