//! The `soccerlab` command.

use anyhow::{Context, Result, bail};
use clap::{Args, Parser, Subcommand};
use soccerlab_cli::grid::agents::Spec;
use soccerlab_cli::grid::config::{EncodingKind, OpponentKind, Overrides, RunConfig};
use soccerlab_cli::pen::agents::Spec as PenSpec;
use soccerlab_cli::{bench, fixtures, grid, pen};
use soccerlab_core::grid::{Config, Ownership, dp};
use soccerlab_core::pen::Preset as PenPreset;
use std::path::PathBuf;
use std::time::Duration;

#[derive(Parser)]
#[command(name = "soccerlab", version, about = "Train soccer-playing agents on deterministic engines", long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The main job on its embedded defaults: Desai (2015)'s Grid Soccer experiments
    /// (8 Q-learning runs of 100,000 games), figures and report in runs/demo.
    Demo {
        /// Output folder (overwritten).
        #[arg(long, default_value = "runs/demo")]
        out: PathBuf,
        /// Games per run.
        #[arg(long, default_value_t = 100_000)]
        games: u64,
        /// Worker threads (results do not depend on it).
        #[arg(long)]
        jobs: Option<usize>,
    },
    /// Grid Soccer: train, reproduce the paper, solve, play.
    #[command(subcommand)]
    Grid(GridCommand),
    /// Pen Football: matches between agents, watching a game as a GIF, replaying a recording.
    #[command(subcommand)]
    Pen(PenCommand),
    /// Pitch: demonstrations from Metrica-layout tracking and events, the shot-rate grid,
    /// feature expectations.
    #[command(subcommand)]
    Pitch(PitchCommand),
    /// Golden trajectories: regenerate on purpose or compare.
    #[command(subcommand)]
    Fixtures(FixtureCommand),
    /// Measure throughput (steps/s, games/s).
    Bench {
        /// Minimum seconds per environment measurement.
        #[arg(long, default_value_t = 1.0)]
        seconds: f64,
        /// Games per Q-learning run measured.
        #[arg(long, default_value_t = 100_000)]
        games: u64,
        /// Also write the figures as JSON.
        #[arg(long)]
        json: Option<PathBuf>,
        /// Measure only one system's figures.
        #[arg(long, value_enum, default_value = "all")]
        only: bench::Systems,
    },
}

#[derive(Subcommand)]
enum GridCommand {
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
        /// Worker threads (results do not depend on it).
        #[arg(long)]
        jobs: Option<usize>,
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
        /// Games to evaluate the policy against random and hand-coded opponents.
        #[arg(long, default_value_t = 1_000)]
        eval_games: u32,
    },
    /// Watch two agents play in the terminal, or tally a match with --quiet.
    Play {
        #[command(flatten)]
        rules: RulesArgs,
        /// Left agent: random, hc, dp, dp:FILE, q:FILE.
        #[arg(long, default_value = "hc")]
        left: Spec,
        /// Right agent.
        #[arg(long, default_value = "random")]
        right: Spec,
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

#[derive(Args, Clone)]
struct RulesArgs {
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
    }
}

#[derive(Args)]
struct TrainArgs {
    /// JSON run configuration; flags override its fields.
    #[arg(long)]
    config: Option<PathBuf>,
    /// Run folder.
    #[arg(long)]
    out: PathBuf,
    /// Continue the run in --out from its last checkpoint.
    #[arg(long)]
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
            "unknown opponent {s:?} (known: self, hc, dp, random)"
        )),
    }
}

fn parse_encoding(s: &str) -> Result<EncodingKind, String> {
    match s {
        "relative" => Ok(EncodingKind::Relative),
        "absolute" => Ok(EncodingKind::Absolute),
        _ => Err(format!(
            "unknown encoding {s:?} (known: relative, absolute)"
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
        c.validate()?;
        Ok(c)
    }
}

#[derive(Subcommand)]
enum PenCommand {
    /// Play episodes (the first goal ends one) and tally red wins, blue wins and draws.
    Match {
        /// Red's agent (starts left, attacks right): dummy, random, atul.
        #[arg(long, default_value = "atul")]
        red: PenSpec,
        /// Blue's agent: dummy, random, atul.
        #[arg(long, default_value = "random")]
        blue: PenSpec,
        /// Episodes.
        #[arg(long, default_value_t = 100)]
        games: u64,
        /// Physics preset: classic (the original, every quirk) or default (symmetric kick ties).
        #[arg(long, default_value = "classic", value_parser = pen::preset_arg)]
        preset: PenPreset,
        /// Base seed (episode g uses a seed derived from it and g).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Truncation: an episode is a draw once it reaches this many ticks (the original's 1800).
        #[arg(long, default_value_t = 1800)]
        max_ticks: u32,
        /// Rating-game cap (the original's Elo scripts use 500); unfinished = draw.
        #[arg(long)]
        cap: Option<u32>,
        /// No progress bar.
        #[arg(long)]
        quiet: bool,
    },
    /// Play one game and write it as an animated GIF (and optionally SVG and a trajectory).
    ///
    /// The game is the human two-player one: rounds restart after each goal, it stops when a
    /// side has 10 goals or after --ticks ticks (or at the first goal with --first-goal,
    /// which is then exactly episode 0 of `pen match` with the same seed).
    Watch {
        /// Red's agent: dummy, random, atul.
        #[arg(long, default_value = "atul")]
        red: PenSpec,
        /// Blue's agent: dummy, random, atul.
        #[arg(long, default_value = "random")]
        blue: PenSpec,
        /// The GIF to write.
        #[arg(long, default_value = "match.gif")]
        out: PathBuf,
        /// Also write an SVG animation here.
        #[arg(long)]
        svg: Option<PathBuf>,
        /// Also record the game here (a .slpt trajectory for `pen replay`).
        #[arg(long)]
        trajectory: Option<PathBuf>,
        /// Seed of the agents' random streams.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Physics preset: classic or default.
        #[arg(long, default_value = "classic", value_parser = pen::preset_arg)]
        preset: PenPreset,
        /// Most ticks to play (30 ticks per second).
        #[arg(long, default_value_t = 1800)]
        ticks: u32,
        /// Stop at the first goal (the training episode).
        #[arg(long)]
        first_goal: bool,
        /// One frame every K ticks (the delays keep real time).
        #[arg(long, default_value_t = 1)]
        every: u32,
    },
    /// Re-simulate a recorded game, verify its digest and write it as a GIF.
    Replay {
        /// A .slpt trajectory (from `pen watch --trajectory`).
        file: PathBuf,
        /// The GIF to write.
        #[arg(long, default_value = "replay.gif")]
        out: PathBuf,
        /// Also write an SVG animation here.
        #[arg(long)]
        svg: Option<PathBuf>,
        /// One frame every K ticks.
        #[arg(long, default_value_t = 1)]
        every: u32,
    },
    /// Run an agent (as red) on a drill: block, block_nobounce, shoot_left, shoot_right,
    /// hit_left_wall, hit_right_wall, volley, prepare, or the curriculum mix.
    Drill {
        /// The drill, or `curriculum`.
        #[arg(long)]
        drill: String,
        /// The drill's target parameter (shoot and wall drills: target height in [-1, 1];
        /// volley: ball height; prepare: x; default 0); block drills take none (0), the
        /// curriculum draws its own.
        #[arg(long, allow_negative_numbers = true)]
        par: Option<f32>,
        /// The agent: dummy, random, atul.
        #[arg(long, default_value = "atul")]
        agent: pen::agents::Spec,
        /// Episodes.
        #[arg(long, default_value_t = 100)]
        episodes: u32,
        /// Physics preset.
        #[arg(long, default_value = "default", value_parser = pen::preset_arg)]
        preset: soccerlab_core::pen::Preset,
        /// Base seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
}

#[derive(Subcommand)]
enum PitchCommand {
    /// Build the demonstration set (assist-pass reception -> shot, 4 attackers v 8 defenders,
    /// 10 Hz, inferred actions) with its summary, shot grid and figures.
    Demos {
        /// Data folder: games in the Metrica layout (default: ../shared/data/grf-builtin).
        #[arg(long, conflicts_with_all = ["tracking_home", "tracking_away", "events"])]
        data: Option<PathBuf>,
        /// One game of your own: the Home tracking file (.csv or .csv.gz).
        #[arg(long, requires_all = ["tracking_away", "events"])]
        tracking_home: Option<PathBuf>,
        /// The Away tracking file.
        #[arg(long, requires_all = ["tracking_home", "events"])]
        tracking_away: Option<PathBuf>,
        /// The events file.
        #[arg(long, requires_all = ["tracking_home", "tracking_away"])]
        events: Option<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "runs/pitch-demos")]
        out: PathBuf,
        /// Coordinate mapping: auto (grf for the GRF built-in data, else linear), grf, linear.
        #[arg(long, default_value = "auto", value_parser = soccerlab_cli::pitch::mapping_arg)]
        mapping: soccerlab_cli::pitch::MappingChoice,
        /// Pitch length in metres (linear mapping; speeds and headings).
        #[arg(long, default_value_t = 105.0)]
        pitch_length: f32,
        /// Pitch width in metres (linear mapping).
        #[arg(long, default_value_t = 68.0)]
        pitch_width: f32,
        /// Below this speed (m/s) a step is idle.
        #[arg(long, default_value_t = soccerlab_cli::pitch::prep::IDLE_SPEED_MPS)]
        idle_speed: f32,
        /// Relaxed sequence rule: skip CHALLENGE and CARRY rows between the pass and the shot.
        #[arg(long)]
        relaxed: bool,
        /// Locate sequences with the events rule even when the folder has a sequences.csv.
        #[arg(long)]
        no_index: bool,
        /// Trajectory figures to draw (goals first).
        #[arg(long, default_value_t = 8)]
        trajectories: usize,
        /// Shot-grid smoothing: pseudo-shots at the pooled success rate.
        #[arg(long, default_value_t = soccerlab_cli::pitch::shotgrid::PRIOR_SHOTS)]
        prior: f64,
        /// Worker threads (results do not depend on it).
        #[arg(long)]
        jobs: Option<usize>,
        /// Replace an existing output folder.
        #[arg(long)]
        force: bool,
    },
    /// The 5 x 8 shot-rate grid of events files (Metrica layout).
    ShotGrid {
        /// Events files.
        #[arg(long, num_args = 1.., required = true)]
        events: Vec<PathBuf>,
        /// Write the grid as CSV here (else print it).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Coordinate mapping: grf or linear (auto means linear here).
        #[arg(long, default_value = "linear", value_parser = soccerlab_cli::pitch::mapping_arg)]
        mapping: soccerlab_cli::pitch::MappingChoice,
        /// Pseudo-shots at the pooled success rate.
        #[arg(long, default_value_t = soccerlab_cli::pitch::shotgrid::PRIOR_SHOTS)]
        prior: f64,
    },
    /// Discounted feature expectations (mu_E) of a demonstration set per attacker slot.
    Features {
        /// A demonstration set (demos.sldm from `pitch demos`).
        #[arg(long)]
        demos: PathBuf,
        /// Output folder (features.csv, features.json).
        #[arg(long)]
        out: PathBuf,
        /// Discount (the seed paper's DDQN: 0.99).
        #[arg(long, default_value_t = soccerlab_cli::pitch::features::GAMMA)]
        gamma: f32,
    },
    /// Episodes of the 4-vs-8 environment started from the demonstrations' reception frames,
    /// played by `replay` (the demonstrated actions), `random` or `heuristic`, with the outcomes tallied.
    Rollout {
        /// A demonstration set (demos.sldm from `pitch demos`).
        #[arg(long)]
        demos: PathBuf,
        /// Which sequences: train, test or all.
        #[arg(long, value_enum, default_value = "all")]
        split: soccerlab_cli::pitch::rollout::Split,
        /// Where episodes start: `reception` (of the assist pass, the paper's initial
        /// state) or `shot` (one step before the shot: the shot, keeper and blocks alone).
        #[arg(long, value_enum, default_value = "reception")]
        start: soccerlab_cli::pitch::rollout::Start,
        /// The policy: replay (the demonstrated actions), random, or heuristic (a scripted
        /// attack: shoot when central and within 20 m, cut inside, pass when pressed).
        #[arg(long, value_enum, default_value = "replay")]
        policy: soccerlab_cli::pitch::rollout::Policy,
        /// Base seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Attackers' running speed, m/s (environment default 5; GRF's sprint is 8).
        #[arg(long)]
        attacker_speed: Option<f32>,
        /// Factor on the defenders' tackle hazard (environment default 1).
        #[arg(long)]
        tackle_scale: Option<f32>,
        /// GRF opponent difficulty in [0, 1] (environment default 0.6).
        #[arg(long)]
        difficulty: Option<f32>,
    },
}

fn run_pitch(cmd: PitchCommand) -> Result<()> {
    use soccerlab_cli::pitch::{self, Input, MappingChoice};
    match cmd {
        PitchCommand::Demos {
            data,
            tracking_home,
            tracking_away,
            events,
            out,
            mapping,
            pitch_length,
            pitch_width,
            idle_speed,
            relaxed,
            no_index,
            trajectories,
            prior,
            jobs: j,
            force,
        } => {
            let input = match (tracking_home, tracking_away, events) {
                (Some(home), Some(away), Some(events)) => Input::Files { home, away, events },
                _ => Input::Folder(data.unwrap_or_else(pitch::default_data_dir)),
            };
            if !(idle_speed >= 0.0 && idle_speed.is_finite()) {
                bail!("--idle-speed must be a non-negative number");
            }
            if !(pitch_length > 0.0
                && pitch_width > 0.0
                && pitch_length.is_finite()
                && pitch_width.is_finite())
            {
                bail!("--pitch-length and --pitch-width must be positive");
            }
            if !(prior >= 0.0 && prior.is_finite()) {
                bail!("--prior must be a non-negative number");
            }
            let mapping = pitch::resolve_mapping(mapping, &input, pitch_length, pitch_width);
            let args = pitch::DemosArgs {
                input,
                out: out.clone(),
                mapping,
                idle_speed_mps: idle_speed,
                relaxed,
                no_index,
                trajectories,
                prior,
                jobs: jobs(j),
                force,
            };
            print!("{}", pitch::run_demos(&args)?);
            println!("wrote {}", out.display());
            Ok(())
        }
        PitchCommand::ShotGrid {
            events,
            out,
            mapping,
            prior,
        } => {
            if !(prior >= 0.0 && prior.is_finite()) {
                bail!("--prior must be a non-negative number");
            }
            let m = match mapping {
                MappingChoice::Grf => pitch::prep::Mapping::Grf,
                _ => pitch::prep::Mapping::METRICA,
            };
            let g = pitch::shot_grid_of_files(&events, &m)?;
            print!("{}", g.table(prior));
            if let Some(p) = out {
                soccerlab_cli::fsutil::write_text(&p, &g.to_csv(prior))?;
                println!("wrote {}", p.display());
            }
            Ok(())
        }
        PitchCommand::Rollout {
            demos,
            split,
            start,
            policy,
            seed,
            attacker_speed,
            tackle_scale,
            difficulty,
        } => {
            let mut cfg = soccerlab_core::pitch::env::Config::default();
            cfg.attacker_speed = attacker_speed.unwrap_or(cfg.attacker_speed);
            cfg.tackle_scale = tackle_scale.unwrap_or(cfg.tackle_scale);
            cfg.difficulty = difficulty.unwrap_or(cfg.difficulty);
            let set = pitch::demos::load(&demos)?;
            let t = pitch::rollout::run(&set, split, start, policy, seed, cfg)?;
            print!("{}", pitch::rollout::report(&t, policy));
            Ok(())
        }
        PitchCommand::Features { demos, out, gamma } => {
            if !(gamma > 0.0 && gamma <= 1.0) {
                bail!("--gamma must be in (0, 1]");
            }
            let set = pitch::demos::load(&demos)?;
            let es = pitch::features::all_subsets(&set, gamma);
            std::fs::create_dir_all(&out).with_context(|| format!("creating {}", out.display()))?;
            soccerlab_cli::fsutil::write_text(
                &out.join("features.csv"),
                &pitch::features::to_csv(&es),
            )?;
            soccerlab_cli::fsutil::write_text(
                &out.join("features.json"),
                &serde_json::to_string_pretty(&es)?,
            )?;
            for e in &es {
                println!("{}: {} sequences", e.subset, e.sequences);
            }
            println!("wrote {}", out.display());
            Ok(())
        }
    }
}

#[derive(Subcommand)]
enum FixtureCommand {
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

fn jobs(j: Option<usize>) -> usize {
    j.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    })
}

fn print_paper(out: &std::path::Path) -> Result<()> {
    let report = std::fs::read_to_string(out.join("report.md")).context("reading the report")?;
    println!("{report}");
    println!("wrote {}", out.display());
    Ok(())
}

fn run_pen(cmd: PenCommand, progress: bool) -> Result<()> {
    match cmd {
        PenCommand::Match {
            red,
            blue,
            games,
            preset,
            seed,
            max_ticks,
            cap,
            quiet,
        } => {
            let m = pen::play::MatchSpec {
                preset,
                red,
                blue,
                games,
                seed,
                max_ticks,
                cap,
            };
            let bar = (progress && !quiet && games > 1)
                .then(|| soccerlab_cli::progress::bar(games, &format!("{red} v {blue}"), "games"));
            let t = pen::play::play_match(&m, |g| {
                if let Some(b) = &bar {
                    b.set_position(g);
                }
            })?;
            if let Some(b) = &bar {
                b.finish_and_clear();
            }
            print!("{}", pen::play::report(&m, &t));
            Ok(())
        }
        PenCommand::Watch {
            red,
            blue,
            out,
            svg,
            trajectory,
            seed,
            preset,
            ticks,
            first_goal,
            every,
        } => {
            if every == 0 {
                bail!("--every must be at least 1");
            }
            let mode = if first_goal {
                pen::trajectory::Mode::FirstGoal
            } else {
                pen::trajectory::Mode::Rounds
            };
            let t = pen::play::record(preset, seed, red, blue, mode, ticks)?;
            if let Some(p) = &trajectory {
                pen::trajectory::save(p, &t)?;
            }
            let (r, frames) =
                pen::render_trajectory(&t, "the recorded game", every, Some(&out), svg.as_deref())?;
            println!("{}", pen::summary(&t, &r));
            println!("wrote {} ({frames} frames)", out.display());
            for p in svg.iter().chain(trajectory.iter()) {
                println!("wrote {}", p.display());
            }
            Ok(())
        }
        PenCommand::Replay {
            file,
            out,
            svg,
            every,
        } => {
            let t = pen::trajectory::load(&file)?;
            let name = file.display().to_string();
            let (r, frames) = pen::render_trajectory(&t, &name, every, Some(&out), svg.as_deref())?;
            println!("{}", pen::summary(&t, &r));
            println!("replays bit for bit: digest {:016x}", t.digest);
            println!("wrote {} ({frames} frames)", out.display());
            if let Some(p) = &svg {
                println!("wrote {}", p.display());
            }
            Ok(())
        }
        PenCommand::Drill {
            drill,
            par,
            agent,
            episodes,
            preset,
            seed,
        } => {
            let cfg = pen::drills::config(preset, &drill, par)?;
            let t = pen::drills::run(cfg, agent, episodes, seed)?;
            let par = match cfg.mode {
                soccerlab_core::pen::env::Mode::Drill { par, .. } => format!("par {par}"),
                _ => "par drawn per episode".into(),
            };
            println!(
                "drill {drill} ({par}): {} episodes, mean return {:.3}, ended by the drill's rule {} times, mean length {:.1} steps",
                t.episodes,
                t.total_return / t.episodes as f64,
                t.terminated,
                t.steps as f64 / t.episodes as f64
            );
            Ok(())
        }
    }
}

fn run(cli: Cli) -> Result<()> {
    let progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
    match cli.command {
        Command::Demo {
            out,
            games,
            jobs: j,
        } => {
            grid::paper::run(&out, games, 1, jobs(j), true, progress)?;
            print_paper(&out)
        }
        Command::Grid(GridCommand::Paper {
            out,
            games,
            seed,
            jobs: j,
            force,
        }) => {
            grid::paper::run(&out, games, seed, jobs(j), force, progress)?;
            print_paper(&out)
        }
        Command::Grid(GridCommand::Train(args)) => {
            let cfg = args.run_config()?;
            let s = grid::train::train_to_folder(
                &cfg,
                &args.out,
                args.resume,
                args.force,
                progress && !args.quiet,
            )?;
            print!("{}", grid::train::report(&s));
            println!("\nwrote {}", args.out.display());
            Ok(())
        }
        Command::Grid(GridCommand::Solve {
            rules,
            out,
            eval_games,
        }) => {
            let cfg = rules.config()?;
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
                soccerlab_cli::checkpoint::save(path, grid::solve::KIND, &file)?;
                println!("wrote {}", path.display());
            }
            if eval_games > 0 {
                for opp in [Spec::Random, Spec::HandCoded] {
                    let t = grid::play::play(cfg, &Spec::Dp, &opp, eval_games, 1, false, 0)?;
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
        Command::Grid(GridCommand::Play {
            rules,
            left,
            right,
            games,
            seed,
            delay_ms,
            quiet,
        }) => {
            let cfg = rules.config()?;
            let t = grid::play::play(cfg, &left, &right, games, seed, !quiet, delay_ms)?;
            println!(
                "left won {}, right won {}, drawn {} of {games} games; {:.1} steps per game",
                t.left,
                t.right,
                t.draws,
                t.steps as f64 / games.max(1) as f64
            );
            Ok(())
        }
        Command::Pen(cmd) => run_pen(cmd, progress),
        Command::Pitch(cmd) => run_pitch(cmd),
        Command::Fixtures(FixtureCommand::Bless { dir }) => {
            let dir = dir.unwrap_or_else(fixtures::default_dir);
            for w in fixtures::bless(&dir)? {
                println!("blessed {w}");
            }
            Ok(())
        }
        Command::Fixtures(FixtureCommand::Check { dir }) => {
            let dir = dir.unwrap_or_else(fixtures::default_dir);
            let n = fixtures::check(&dir)?;
            println!("{n} fixtures match");
            Ok(())
        }
        Command::Bench {
            seconds,
            games,
            json,
            only,
        } => {
            if !(seconds > 0.0 && seconds.is_finite()) {
                bail!("--seconds must be a positive number");
            }
            let figures = bench::run(only, Duration::from_secs_f64(seconds), games)?;
            bench::print(&figures);
            if let Some(p) = json {
                soccerlab_cli::fsutil::write_text(&p, &serde_json::to_string_pretty(&figures)?)?;
            }
            Ok(())
        }
    }
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}
