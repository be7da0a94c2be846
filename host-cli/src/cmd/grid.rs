//! `soccerlab grid …`: train, reproduce the paper, solve, play (library: [`crate::grid`]).

use super::{Jobs, Ui, clip_echoes, clipping};
use crate::grid::agents::Spec;
use crate::grid::config::{EncodingKind, OpponentKind, Overrides, RunConfig};
use crate::{checkpoint, grid};
use anyhow::{Context, Result, anyhow};
use clap::{Args, Subcommand};
use soccerlab_core::grid::{Config, Homes, Ownership, dp};
use soccerlab_std::clip;
use std::path::{Path, PathBuf};
use std::str::FromStr;

/// The `grid` subcommands.
#[derive(Subcommand)]
pub enum GridCommand {
    /// Train a tabular Q-learner (1 v 1) into a run folder.
    Train(TrainArgs),
    /// The paper's whole experiment set (3 opponents, relative vs absolute, tackle 0.5 vs 0.8).
    Paper {
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Games per run.
        #[arg(long, default_value_t = 100_000)]
        games: u64,
        /// Base seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        #[command(flatten)]
        jobs: Jobs,
        /// Replace an existing set in --out.
        #[arg(long)]
        force: bool,
    },
    /// Solve the DP agent (policy iteration against a random opponent) and evaluate it.
    Solve {
        #[command(flatten)]
        rules: RulesArgs,
        /// Write the policy here (checkpoint kind DPPO).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing --out file.
        #[arg(long)]
        force: bool,
        /// Games to evaluate the policy against random and hand-coded opponents.
        #[arg(long, default_value_t = 1_000)]
        eval_games: u32,
    },
    /// Watch two agents play in the terminal, or tally a match with --quiet.
    Play {
        #[command(flatten)]
        rules: RulesArgs,
        /// Left agent: random, hc, dp, dp:FILE, q:FILE.
        #[arg(long, default_value = "hc", value_parser = clipping(Spec::from_str))]
        left: Spec,
        /// Right agent.
        #[arg(long, default_value = "random", value_parser = clipping(Spec::from_str))]
        right: Spec,
        /// Home cells of the left and the right team, `LEFT,RIGHT` or one for both: gss
        /// (GSS's defaults), hc (the hand-coded client's), random (the random client's), or
        /// agent (the homes each agent's GSS client sends; a learned policy keeps the
        /// rules' homes).
        #[arg(long, default_value = "agent", value_parser = clipping(parse_homes))]
        homes: TeamHomes,
        /// Games.
        #[arg(long, default_value_t = 1)]
        games: u32,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Milliseconds between frames.
        #[arg(long, default_value_t = 150)]
        delay_ms: u64,
        /// No rendering: only the tally.
        #[arg(long)]
        quiet: bool,
    },
}

/// `--homes` of `grid play`: each team's home set, `None` for the one its agent brings.
type TeamHomes = [Option<Homes>; 2];

/// `LEFT,RIGHT` or one name for both (`--homes` help).
fn parse_homes(s: &str) -> Result<TeamHomes, String> {
    let one = |name: &str| -> Result<Option<Homes>, String> {
        if name == "agent" {
            return Ok(None);
        }
        Homes::from_name(name).map(Some).ok_or_else(|| {
            format!(
                "unknown home set {name:?} (known: agent, {})",
                Homes::NAMES.join(", ")
            )
        })
    };
    match s.split_once(',') {
        Some((l, r)) => Ok([one(l)?, one(r)?]),
        None => {
            let h = one(s)?;
            Ok([h, h])
        }
    }
}

/// The rules of a game: a preset and changes to it.
#[derive(Args, Clone)]
pub struct RulesArgs {
    /// Rule preset: gss or paper.
    #[arg(long, default_value = "paper")]
    preset: String,
    /// Tackle probability (paper preset).
    #[arg(long)]
    tackle_p: Option<f32>,
    /// Players per team (gss preset; passes between teammates).
    #[arg(long)]
    team_size: Option<u8>,
    /// Field rows.
    #[arg(long)]
    rows: Option<u8>,
    /// Field columns.
    #[arg(long)]
    cols: Option<u8>,
    /// Goal width in rows.
    #[arg(long)]
    goal_width: Option<u8>,
    /// Allow diagonal moves.
    #[arg(long)]
    kings: bool,
    /// Steps after which a game is a draw.
    #[arg(long)]
    step_cap: Option<u32>,
}

impl RulesArgs {
    fn config(&self) -> Result<Config> {
        Overrides {
            rows: self.rows,
            cols: self.cols,
            goal_width: self.goal_width,
            step_cap: self.step_cap,
            tackle_p: self.tackle_p,
            team_size: self.team_size,
            kings: self.kings,
        }
        .apply(&self.preset)
        .map_err(|e| anyhow!(clip_echoes(format!("{e:#}"), &self.preset)))
    }
}

/// `grid train`: a run configuration (file and flags) and where the run goes.
#[derive(Args)]
pub struct TrainArgs {
    /// JSON run configuration; flags override its fields.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run folder.
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in --out from its last checkpoint.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Start over in an --out that already holds a run.
    #[arg(long)]
    force: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Opponent: self, hc, dp, random.
    #[arg(long, value_parser = parse_opponent)]
    opponent: Option<OpponentKind>,
    /// Games to play.
    #[arg(long)]
    games: Option<u64>,
    /// Rule preset: paper or gss.
    #[arg(long)]
    preset: Option<String>,
    /// Tackle probability (paper preset; the paper uses 0.5 and 0.8).
    #[arg(long)]
    tackle_p: Option<f32>,
    /// Reward strategy of the paper's Table 1: 1, 2 or 3.
    #[arg(long)]
    reward_strategy: Option<u8>,
    /// State encoding: relative or absolute.
    #[arg(long, value_parser = parse_encoding)]
    encoding: Option<EncodingKind>,
    /// Clip window of the relative encoding.
    #[arg(long)]
    window: Option<u8>,
    /// Step size.
    #[arg(long)]
    alpha: Option<f32>,
    /// Discount.
    #[arg(long)]
    gamma: Option<f32>,
    /// Steps between linear epsilon decrements (the paper's unnamed N1).
    #[arg(long)]
    eps_linear_every: Option<u32>,
    /// Steps between 10 % epsilon decays (N2).
    #[arg(long)]
    eps_decay_every: Option<u32>,
    /// Steps after which a game is a draw.
    #[arg(long)]
    step_cap: Option<u32>,
    /// Seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Games between checkpoints.
    #[arg(long)]
    checkpoint_every: Option<u64>,
}

fn parse_opponent(s: &str) -> Result<OpponentKind, String> {
    match s {
        "self" => Ok(OpponentKind::SelfPlay),
        "hc" => Ok(OpponentKind::Hc),
        "dp" => Ok(OpponentKind::Dp),
        "random" => Ok(OpponentKind::Random),
        _ => Err(format!(
            "unknown opponent {:?} (known: self, hc, dp, random)",
            clip(s)
        )),
    }
}

fn parse_encoding(s: &str) -> Result<EncodingKind, String> {
    match s {
        "relative" => Ok(EncodingKind::Relative),
        "absolute" => Ok(EncodingKind::Absolute),
        _ => Err(format!(
            "unknown encoding {:?} (known: relative, absolute)",
            clip(s)
        )),
    }
}

impl TrainArgs {
    fn run_config(&self) -> Result<RunConfig> {
        let mut c = match &self.config {
            Some(p) => RunConfig::from_file(p)?,
            None => RunConfig::default(),
        };
        macro_rules! set {
            ($($f:ident),*) => { $( if let Some(v) = self.$f.clone() { c.$f = v; } )* };
        }
        set!(
            opponent,
            games,
            preset,
            reward_strategy,
            encoding,
            window,
            alpha,
            gamma,
            eps_linear_every,
            eps_decay_every,
            seed,
            checkpoint_every
        );
        if self.tackle_p.is_some() {
            c.tackle_p = self.tackle_p;
        }
        if self.step_cap.is_some() {
            c.step_cap = self.step_cap;
        }
        c.validate()
            .map_err(|e| anyhow!(clip_echoes(format!("{e:#}"), &c.preset)))?;
        Ok(c)
    }
}

/// Prints a finished experiment set's report (`demo`, `grid paper`).
pub(super) fn print_paper(out: &Path) -> Result<()> {
    let report = std::fs::read_to_string(out.join("report.md")).context("reading the report")?;
    println!("{report}");
    println!("wrote {}", out.display());
    Ok(())
}

/// Runs a `grid` subcommand.
pub fn run(cmd: GridCommand, ui: Ui) -> Result<()> {
    match cmd {
        GridCommand::Paper {
            out,
            games,
            seed,
            jobs,
            force,
        } => {
            grid::paper::run(&out, games, seed, jobs.get()?, force, ui.progress)?;
            print_paper(&out)
        }
        GridCommand::Train(args) => {
            let cfg = args.run_config()?;
            let mut outputs = soccerlab_std::fsutil::Outputs::new(args.force);
            if let Some(c) = &args.config {
                outputs.input(c);
            }
            let s = grid::train::train_to_folder(
                &cfg,
                &args.out,
                args.resume,
                &mut outputs,
                ui.progress && !args.quiet,
            )?;
            print!("{}", grid::train::report(&s));
            println!("\nwrote {}", args.out.display());
            Ok(())
        }
        GridCommand::Solve {
            rules,
            out,
            force,
            eval_games,
        } => {
            let cfg = rules.config()?;
            if let Some(p) = &out {
                soccerlab_std::fsutil::Outputs::new(force).file("--out", p)?;
            }
            let solved = grid::solve::solve(&cfg)?;
            println!(
                "DP agent for {} rules ({} x {}): {} states, {} transitions; model {:.3} s, policy iteration {:.3} s ({} rounds, {} sweeps, converged: {})",
                rules.preset,
                cfg.rows,
                cfg.cols,
                dp::states(&cfg),
                solved.transitions,
                solved.build_time.as_secs_f64(),
                solved.solve_time.as_secs_f64(),
                solved.report.rounds,
                solved.report.sweeps,
                solved.report.converged
            );
            if let Some(path) = &out {
                let tackle_p = match cfg.ownership {
                    Ownership::Tackle { p_steal } => Some(p_steal),
                    Ownership::Lottery { .. } => None,
                };
                let file = grid::solve::DpFile {
                    field: (cfg.rows, cfg.cols, cfg.goal_width),
                    preset: rules.preset.clone(),
                    tackle_p,
                    policy: solved.policy.clone(),
                    values: solved.values.clone(),
                };
                checkpoint::save(path, grid::solve::KIND, &file)?;
                println!("wrote {}", path.display());
            }
            if eval_games > 0 {
                for opp in [Spec::Random, Spec::HandCoded] {
                    let t =
                        grid::play::play(cfg, [None; 2], &Spec::Dp, &opp, eval_games, 1, false, 0)?;
                    println!(
                        "dp vs {:<6}: won {}, lost {}, drawn {} of {eval_games} ({:.1} steps/game)",
                        if opp == Spec::Random { "random" } else { "hc" },
                        t.left,
                        t.right,
                        t.draws,
                        t.steps as f64 / eval_games as f64
                    );
                }
            }
            Ok(())
        }
        GridCommand::Play {
            rules,
            left,
            right,
            homes,
            games,
            seed,
            delay_ms,
            quiet,
        } => {
            let cfg = rules.config()?;
            let t = grid::play::play(cfg, homes, &left, &right, games, seed, !quiet, delay_ms)?;
            println!(
                "left won {}, right won {}, drawn {} of {games} games; {:.1} steps per game",
                t.left,
                t.right,
                t.draws,
                t.steps as f64 / games.max(1) as f64
            );
            Ok(())
        }
    }
}
