//! The command line of `soccerlab`: the top-level [`Cli`], one module per system, and the two
//! rules every command follows (exit status, echoed user strings).
//!
//! | command | module |
//! |---|---|
//! | `soccerlab demo` | [`demo`] |
//! | `soccerlab grid …` | [`grid`] |
//! | `soccerlab pen …` | [`pen`] (`pen web`: [`web`]) |
//! | `soccerlab pitch …` | [`pitch`] |
//! | `soccerlab fixtures …` | [`fixtures`] |
//! | `soccerlab bench` | [`bench`](mod@bench) |
//!
//! Each module holds its clap types (a `Subcommand` enum, or an `Args` struct for a
//! single command) and its handler, `run`. A new subcommand of a system touches only that
//! system's module (and the library code it calls); a new system adds a module and one
//! [`Command`] variant here. Arguments shared between systems are groups here ([`Jobs`]).
//!
//! # Exit status
//!
//! One rule, the common Unix convention (and clap's own):
//!
//! - **0**: success, and `--help` / `--version`.
//! - **2**: usage error — the command line was refused by the parser before any work began:
//!   an unknown subcommand or flag, a missing value or required flag, conflicting flags, or a
//!   value the flag's parser rejects (a number that is not one, an unknown agent or opponent
//!   name, a value outside a flag's list). The message is clap's.
//! - **1**: the work failed — everything after the command line parsed: an input file that is
//!   missing or damaged, an output the command refuses to overwrite, a check the command makes
//!   on its settings (an unknown grid preset, `--games 0`, `--every 0`, a configuration file's
//!   fields), or a runtime error. The message starts `error: ` and names the problem.
//!
//! A closed standard output (`| head`) ends the command quietly with 1; a panic (status
//! 101) is a bug.
//!
//! `soccerlab --help` ends with the rule ([`AFTER_HELP`]).
//!
//! # Echoed user strings
//!
//! An error that repeats a string the user typed (a preset, agent, drill or mapping name, an
//! unknown flag or value) shows at most 64 characters of it and its length in bytes
//! (`soccerlab_std::clip`): a 50 MB name gives a short message. [`clip_echoes`]
//! applies the rule to a message built elsewhere, [`clipping`] to a clap value parser, and
//! [`main`] to clap's own errors.

pub mod bench;
pub mod demo;
pub mod fixtures;
pub mod grid;
pub mod pen;
pub mod pitch;
pub mod web;

use clap::error::{ContextKind, ContextValue};
use clap::{Args, Parser, Subcommand};
use soccerlab_std::clip;
use std::fmt::Display;
use std::process::ExitCode;

/// Exit status of a failed command (the work itself failed).
pub const FAILURE: u8 = 1;

/// Exit status of a usage error (clap's, for a refused command line).
pub const USAGE: u8 = 2;

/// The exit-status rule, at the end of `soccerlab --help`.
pub const AFTER_HELP: &str = "\
Exit status:
  0  success (and --help, --version)
  1  the work failed: a missing or damaged input file, an output it refuses to overwrite, a
     setting it rejects (an unknown grid preset, --games 0), a runtime error
  2  usage error: the command line was refused before any work began (an unknown subcommand
     or flag, a missing or unparsable value, conflicting flags)
A closed standard output (| head) stops the command quietly with 1.";

/// The `soccerlab` command line.
#[derive(Parser)]
#[command(
    name = "soccerlab",
    version,
    about = "Train soccer-playing agents on deterministic engines",
    long_about = None,
    after_help = AFTER_HELP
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
    /// The number of threads: `--jobs`, else the machine's available parallelism; more than
    /// [`MAX_THREADS`](soccerlab_std::limits::MAX_THREADS) is refused.
    pub fn get(self) -> anyhow::Result<usize> {
        match self.jobs {
            Some(n) => threads("--jobs", n),
            None => threads("--jobs", 0),
        }
    }
}

/// A `--threads` / `--jobs` value: 0 means one per core; above
/// [`MAX_THREADS`](soccerlab_std::limits::MAX_THREADS) is refused.
pub fn threads(flag: &str, n: usize) -> anyhow::Result<usize> {
    use soccerlab_std::limits::MAX_THREADS;
    if n as u64 > MAX_THREADS {
        anyhow::bail!("{flag} {n} is above the limit of {MAX_THREADS} threads (MAX_THREADS)");
    }
    Ok(if n == 0 {
        std::thread::available_parallelism().map_or(1, |n| n.get())
    } else {
        n
    })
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

/// The whole program: parses the command line (a refusal prints clap's message and exits
/// [`USAGE`]; `--help` and `--version` print and exit 0), runs it, and on failure prints
/// `error: …` with its causes and exits [`FAILURE`].
pub fn main() -> ExitCode {
    exit_quietly_on_a_closed_pipe();
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(mut e) => {
            clip_clap_error(&mut e);
            e.exit()
        }
    };
    match run(cli, Ui::detect()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(FAILURE)
        }
    }
}

/// Standard output or error closed by its reader (`soccerlab grid play | head`): `print!`
/// panics there, which would end the command with a panic's status 101 and a backtrace.
/// Instead the command stops quietly with [`FAILURE`] (its output was not all delivered;
/// there is no one left to tell). Any other panic keeps the default report.
fn exit_quietly_on_a_closed_pipe() {
    let report = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        let closed = info
            .payload_as_str()
            .is_some_and(|m| m.starts_with("failed printing to std") && m.contains("Broken pipe"));
        if closed {
            std::process::exit(i32::from(FAILURE));
        }
        report(info)
    }));
}

/// `message` with every echo of the user's string `input` (quoted as `{:?}` prints it, or
/// bare) clipped to 64 characters and its byte count; unchanged when `input` is short.
pub fn clip_echoes(message: impl Display, input: &str) -> String {
    let message = message.to_string();
    let short = clip(input);
    if short == input {
        return message;
    }
    message
        .replace(&format!("{input:?}"), &format!("{short:?}"))
        .replace(input, &short)
}

/// The clap value parser `parse` with its error messages under the echo rule
/// ([`clip_echoes`]).
pub fn clipping<T: 'static, E: Display + 'static>(
    parse: fn(&str) -> Result<T, E>,
) -> impl Fn(&str) -> Result<T, String> + Clone + Send + Sync + 'static {
    move |s| parse(s).map_err(|e| clip_echoes(e, s))
}

/// Clips the user's strings clap repeats in a refusal (the bad value, the unknown flag or
/// subcommand, and the tip quoting it); a value parser's own message is clipped by the
/// parser ([`clipping`]).
fn clip_clap_error(e: &mut clap::Error) {
    let mut long = Vec::new();
    for kind in [
        ContextKind::InvalidValue,
        ContextKind::InvalidArg,
        ContextKind::InvalidSubcommand,
    ] {
        if let Some(ContextValue::String(s)) = e.get(kind) {
            let short = clip(s);
            if short != *s {
                long.push(s.clone());
                e.insert(kind, ContextValue::String(short));
            }
        }
    }
    if long.is_empty() {
        return;
    }
    if let Some(ContextValue::StyledStrs(tips)) = e.get(ContextKind::Suggested) {
        let tips = tips
            .iter()
            .map(|t| {
                let text = long.iter().fold(t.ansi().to_string(), |text, s| {
                    text.replace(s.as_str(), &clip(s))
                });
                clap::builder::StyledStr::from(text)
            })
            .collect();
        e.insert(ContextKind::Suggested, ContextValue::StyledStrs(tips));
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

    #[test]
    fn long_echoes_are_clipped_and_short_ones_kept() {
        let long = "p".repeat(100_000);
        let m = clip_echoes(format!("preset {long:?}: unknown"), &long);
        assert!(m.len() < 120 && m.contains("100000 bytes"), "{m}");
        assert!(
            m.starts_with("preset \"ppp") && m.ends_with("\": unknown"),
            "{m}"
        );
        assert_eq!(
            clip_echoes("preset \"littman\": unknown", "littman"),
            "preset \"littman\": unknown"
        );
        let e = clipping(|s: &str| s.parse::<u8>().map_err(|_| format!("not a byte: {s}")))(&long)
            .unwrap_err();
        assert!(e.len() < 120 && e.contains("100000 bytes"), "{e}");
    }

    #[test]
    fn clap_refusals_clip_the_value_and_the_flag() {
        let long = "z".repeat(10_000);
        for args in [
            vec!["soccerlab", "bench", "--only", long.as_str()],
            vec!["soccerlab", "grid", "play", "--left", long.as_str()],
        ] {
            let mut e = Cli::try_parse_from(&args).err().unwrap();
            clip_clap_error(&mut e);
            let text = e.render().to_string();
            assert!(text.len() < 1_000 && text.contains("10000 bytes"), "{text}");
        }
        let flag = format!("--{long}");
        let mut e = Cli::try_parse_from(["soccerlab", "pen", "replay", "a.slpt", flag.as_str()])
            .err()
            .unwrap();
        clip_clap_error(&mut e);
        let text = e.render().to_string();
        assert!(text.len() < 1_000 && text.contains("10002 bytes"), "{text}");
    }
}
