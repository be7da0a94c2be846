//! `soccerlab pen …`: matches, watching a game, replaying a recording, drills (library:
//! [`crate::pen`]).

use super::{Ui, clip_echoes, clipping};
use crate::pen;
use crate::pen::agents::Spec;
use anyhow::{Result, anyhow, bail};
use clap::Subcommand;
use soccerlab_core::pen::Preset;
use std::path::PathBuf;
use std::str::FromStr;

/// The `pen` subcommands.
#[derive(Subcommand)]
pub enum PenCommand {
    /// Train an agent with PPO (an MLP, or --policy feudal) into a run folder (progress bar
    /// with steps/s and the win rate against the baseline bot; --resume continues a killed
    /// run bit for bit).
    Train(Box<TrainArgs>),
    /// Train an agent from scratch on the embedded defaults (a few minutes), then show it
    /// against the baseline bot: match tallies on both sides and a GIF of a game on each.
    Demo {
        /// Output folder.
        #[arg(long, default_value = "runs/pen-demo")]
        out: PathBuf,
        /// Environment steps to train for.
        #[arg(long, default_value_t = 1_228_800)]
        steps: u64,
        /// Worker threads (0: one per core; results do not depend on it).
        #[arg(long, default_value_t = 0)]
        threads: usize,
        /// Replace an existing output.
        #[arg(long)]
        force: bool,
    },
    /// Elo ratings, the original's procedure: a round robin of a stable pool (the baseline
    /// bot pinned at 1,500), then each run's saved policies rated incrementally against it
    /// (sides alternated, games cut at --cap ticks); a ratings table and Elo-versus-steps plot.
    Elo {
        /// Run folders of `pen train` (their policies/step-N.slpol are rated in order).
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// Output folder (pool.csv, ratings.csv, elo.png, report.md).
        #[arg(long, default_value = "runs/elo")]
        out: PathBuf,
        /// Extra pool players besides atul (pinned), random and dummy: net:FILE or sample:FILE.
        #[arg(long, value_parser = clipping(Spec::from_str))]
        pool: Vec<Spec>,
        /// Games per rated policy.
        #[arg(long, default_value_t = 100)]
        games: u32,
        /// Games per pair of pool players.
        #[arg(long, default_value_t = 100)]
        pool_games: u32,
        /// Games are cut here (the original: 500 ticks); unfinished games are draws.
        #[arg(long, default_value_t = 500)]
        cap: u32,
        /// Physics preset.
        #[arg(long, default_value = "default", value_parser = clipping(pen::preset_arg))]
        preset: Preset,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Replace an existing output.
        #[arg(long)]
        force: bool,
        /// Threads (results do not depend on it; 0: one per core).
        #[arg(long, default_value_t = 0)]
        threads: usize,
    },
    /// Play episodes (the first goal ends one) and tally red wins, blue wins and draws.
    Match {
        /// Red's agent (starts left, attacks right): dummy, random, atul, net:FILE (a trained
        /// policy, greedy), sample:FILE (sampling); FILE a .slpol or a run folder.
        #[arg(long, default_value = "atul", value_parser = clipping(Spec::from_str))]
        red: Spec,
        /// Blue's agent: dummy, random, atul, net:FILE, sample:FILE.
        #[arg(long, default_value = "random", value_parser = clipping(Spec::from_str))]
        blue: Spec,
        /// Episodes.
        #[arg(long, default_value_t = 100)]
        games: u64,
        /// Physics preset: classic (the original, every quirk) or default (symmetric kick ties).
        #[arg(long, default_value = "classic", value_parser = clipping(pen::preset_arg))]
        preset: Preset,
        /// Base seed (episode g uses a seed derived from it and g).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Truncation: an episode is a draw once it reaches this many ticks (the original's 1800).
        #[arg(long, default_value_t = 1800)]
        max_ticks: u32,
        /// Rating-game cap (the original's Elo scripts use 500); unfinished = draw.
        #[arg(long)]
        cap: Option<u32>,
        /// Kick-off jitter in [0, 1]: varied starts (0, the default: the original's fixed
        /// kick-off, where a greedy agent against atul plays one game over and over).
        #[arg(long, default_value_t = 0.0)]
        jitter: f32,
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
        #[arg(long, default_value = "atul", value_parser = clipping(Spec::from_str))]
        red: Spec,
        /// Blue's agent: dummy, random, atul.
        #[arg(long, default_value = "random", value_parser = clipping(Spec::from_str))]
        blue: Spec,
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
        #[arg(long, default_value = "classic", value_parser = clipping(pen::preset_arg))]
        preset: Preset,
        /// Most ticks to play (30 ticks per second).
        #[arg(long, default_value_t = 1800)]
        ticks: u32,
        /// Stop at the first goal (the training episode).
        #[arg(long)]
        first_goal: bool,
        /// One frame every K ticks (the delays keep real time).
        #[arg(long, default_value_t = 1)]
        every: u32,
        /// Replace existing --out, --svg and --trajectory files.
        #[arg(long)]
        force: bool,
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
        /// Replace existing --out and --svg files (never the recording itself).
        #[arg(long)]
        force: bool,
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
        #[arg(long, default_value = "atul", value_parser = clipping(Spec::from_str))]
        agent: Spec,
        /// Episodes.
        #[arg(long, default_value_t = 100)]
        episodes: u32,
        /// Physics preset.
        #[arg(long, default_value = "default", value_parser = clipping(pen::preset_arg))]
        preset: Preset,
        /// Base seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Play in the browser against a trained agent, on the same core: write the page
    /// (--out DIR) and/or serve it on localhost (--serve). Arrow keys for one player, A/D/W
    /// for a second; human against agent, two humans, or agent against agent.
    Web(super::web::WebArgs),
}

/// `pen train`'s arguments: a JSON configuration (`--config`) and flags over it.
#[derive(clap::Args, PartialEq)]
pub struct TrainArgs {
    /// Run folder.
    #[arg(long, default_value = "runs/pen")]
    out: PathBuf,
    /// JSON run configuration (every key optional; flags override it).
    #[arg(long)]
    config: Option<PathBuf>,
    /// The defaults under --config and the flags: reference (the original's PPO) or tuned
    /// (the paper's shaped reward, advantage normalisation, gradient clipping, a decaying
    /// learning rate, rewards x 0.01, jittered kick-offs).
    #[arg(long, default_value = "reference")]
    recipe: String,
    /// Continue the run in --out from its last checkpoint.
    #[arg(long, conflicts_with = "force")]
    resume: bool,
    /// Replace an existing run in --out.
    #[arg(long)]
    force: bool,
    /// Algorithm: ppo or reinforce.
    #[arg(long)]
    algo: Option<String>,
    /// The learner's network: mlp (--hidden) or feudal (the manager/worker network of the
    /// reference's §13, trained by PPO on both levels: --hidden takes its one width,
    /// default 128; --goal-dim 16; --goal-horizon 10).
    #[arg(long)]
    policy: Option<String>,
    /// Feudal: the goal dimension (1..=32).
    #[arg(long)]
    goal_dim: Option<u16>,
    /// Feudal: the goal window in ticks (1..=16).
    #[arg(long)]
    goal_horizon: Option<u16>,
    /// League: none (the baseline bot), recent (last-C uniform), pfsp (prioritized).
    #[arg(long)]
    league: Option<String>,
    /// The baseline bot: atul, random, dummy.
    #[arg(long)]
    opponent: Option<String>,
    /// Reward: score, misc, v1, paper.
    #[arg(long)]
    reward: Option<String>,
    /// Train on drills instead of matches: none, curriculum (the mix of §11), or one drill
    /// (block, block_nobounce, shoot_left, shoot_right, hit_left_wall, hit_right_wall,
    /// volley, prepare). The learner plays red, with no opponent and no league; evaluations
    /// stay matches against the baseline bot.
    #[arg(long)]
    drills: Option<String>,
    /// Physics preset: default or classic.
    #[arg(long)]
    preset: Option<String>,
    /// Environment steps to train for.
    #[arg(long)]
    steps: Option<u64>,
    /// Logical workers (the result depends on them, not on threads).
    #[arg(long)]
    workers: Option<u32>,
    /// Environment copies per worker.
    #[arg(long)]
    copies: Option<u32>,
    /// Steps per copy per rollout.
    #[arg(long)]
    horizon: Option<u32>,
    /// Hidden layer widths, comma-separated (e.g. 128,128); feudal: one width, every
    /// sub-network's.
    #[arg(long, value_delimiter = ',')]
    hidden: Option<Vec<u16>>,
    /// PPO epochs per update.
    #[arg(long)]
    epochs: Option<u32>,
    /// PPO minibatch size.
    #[arg(long)]
    minibatch: Option<u32>,
    /// Adam learning rate.
    #[arg(long)]
    lr: Option<f32>,
    /// Entropy bonus weight.
    #[arg(long)]
    ent_coef: Option<f32>,
    /// Seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Updates between evaluations against the baseline bot.
    #[arg(long)]
    eval_every: Option<u64>,
    /// Evaluation games per mode (greedy, sampling), half on each side.
    #[arg(long)]
    eval_games: Option<u32>,
    /// Steps between saved policies in RUN/policies (0: none).
    #[arg(long, default_value_t = 204_800)]
    save_every: u64,
    /// Worker threads (0: one per core; results do not depend on it).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

impl TrainArgs {
    /// Every run flag unset (to compare against: `--resume` takes none of them).
    fn unset() -> TrainArgs {
        TrainArgs {
            out: PathBuf::new(),
            config: None,
            recipe: "reference".into(),
            resume: false,
            force: false,
            algo: None,
            policy: None,
            goal_dim: None,
            goal_horizon: None,
            league: None,
            opponent: None,
            reward: None,
            drills: None,
            preset: None,
            steps: None,
            workers: None,
            copies: None,
            horizon: None,
            hidden: None,
            epochs: None,
            minibatch: None,
            lr: None,
            ent_coef: None,
            seed: None,
            eval_every: None,
            eval_games: None,
            save_every: 0,
            threads: 0,
            quiet: false,
        }
    }

    /// The configuration: the JSON file's (or the defaults), then the flags.
    fn config(&self) -> Result<soccerlab_std::pen::train::RunConfig> {
        use soccerlab_std::pen::train::{LeagueKind, PolicyKind, RunConfig};
        let mut c = match (&self.config, self.recipe.as_str()) {
            (Some(p), "reference") => RunConfig::from_file(p)?,
            (Some(_), _) => {
                bail!("--recipe applies without --config (a JSON file sets its own values)")
            }
            (None, "reference") => RunConfig::default(),
            (None, "tuned") => RunConfig::tuned(),
            (None, r) => bail!(
                "unknown recipe {:?} (known: reference, tuned)",
                soccerlab_std::clip(r)
            ),
        };
        if let Some(a) = &self.algo {
            c.algo = soccerlab_std::pen::train::Algo::from_name(a)?;
        }
        if self.lr.is_some() {
            c.lr = self.lr;
        }
        if let Some(l) = &self.league {
            c.league = LeagueKind::from_name(l)?;
        }
        macro_rules! set {
            ($($f:ident),*) => {$(if let Some(v) = &self.$f { c.$f = v.clone(); })*};
        }
        if let Some(p) = &self.policy {
            c.policy = match p.as_str() {
                "mlp" => PolicyKind::Mlp,
                "feudal" => PolicyKind::Feudal,
                _ => bail!(
                    "unknown policy {:?} (known: mlp, feudal)",
                    soccerlab_std::clip(p)
                ),
            };
        }
        let feudal = c.policy == PolicyKind::Feudal;
        if !feudal && (self.goal_dim.is_some() || self.goal_horizon.is_some()) {
            bail!("--goal-dim and --goal-horizon set the feudal network; add --policy feudal");
        }
        if let Some(g) = self.goal_dim {
            c.feudal.goal = g;
        }
        if let Some(h) = self.goal_horizon {
            c.feudal.horizon = h;
        }
        if feudal && let Some(h) = &self.hidden {
            match h[..] {
                [w] => c.feudal.hidden = w,
                _ => bail!(
                    "the feudal network has one hidden width (every sub-network's), --hidden gave {}",
                    h.len()
                ),
            }
        }
        let hidden = if feudal { &None } else { &self.hidden };
        if let Some(h) = hidden {
            c.hidden = h.clone();
        }
        set!(
            opponent, reward, drills, preset, steps, workers, copies, horizon, epochs, minibatch,
            ent_coef, seed, eval_every, eval_games
        );
        c.resolve()?;
        Ok(c)
    }
}

/// Runs a `pen` subcommand.
pub fn run(cmd: PenCommand, ui: Ui) -> Result<()> {
    match cmd {
        PenCommand::Web(a) => super::web::run(a),
        PenCommand::Elo {
            runs,
            out,
            pool,
            games,
            pool_games,
            cap,
            preset,
            seed,
            force,
            threads,
        } => {
            let threads = super::threads("--threads", threads)?;
            let r = pen::elo_cmd::run(&pen::elo_cmd::Args {
                runs,
                out: out.clone(),
                pool,
                settings: soccerlab_std::pen::elo::Settings {
                    preset,
                    pool_games,
                    games,
                    cap,
                    seed,
                    threads,
                },
                force,
            })?;
            print!("{r}");
            println!("wrote {}", out.display());
            Ok(())
        }
        PenCommand::Demo {
            out,
            steps,
            threads,
            force,
        } => {
            let threads = super::threads("--threads", threads)?;
            let r = pen::demo::run(&out, steps, threads, force, ui.progress)?;
            print!("{r}");
            println!("wrote {}", out.display());
            Ok(())
        }
        PenCommand::Train(a) => {
            let threads = super::threads("--threads", a.threads)?;
            let cfg = if a.resume {
                // The run's configuration is its checkpoint's: a flag that would change it is
                // refused rather than silently ignored.
                let a2 = TrainArgs {
                    out: a.out.clone(),
                    resume: true,
                    force: a.force,
                    save_every: a.save_every,
                    threads: a.threads,
                    quiet: a.quiet,
                    recipe: "reference".into(),
                    ..TrainArgs::unset()
                };
                if a2 != *a.as_ref() {
                    bail!(
                        "--resume continues the run with its own configuration; drop the other run flags"
                    );
                }
                soccerlab_std::pen::train::RunConfig::default()
            } else {
                a.config()?
            };
            let folder = pen::train::Folder::new(&a.out, a.save_every);
            let mut outputs = soccerlab_std::fsutil::Outputs::new(a.force);
            if let Some(c) = &a.config {
                outputs.input(c);
            }
            let s = pen::train::train_to_folder(
                &cfg,
                &folder,
                a.resume,
                &mut outputs,
                threads,
                ui.progress && !a.quiet,
            )?;
            print!(
                "{}",
                std::fs::read_to_string(a.out.join("report.md")).unwrap_or_default()
            );
            println!(
                "wrote {} ({} updates, {} steps)",
                a.out.display(),
                s.updates,
                s.steps
            );
            Ok(())
        }
        PenCommand::Match {
            red,
            blue,
            games,
            preset,
            seed,
            max_ticks,
            cap,
            jitter,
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
                jitter,
            };
            let bar = (ui.progress && !quiet && games > 1)
                .then(|| crate::progress::bar(games, &format!("{} v {}", m.red, m.blue), "games"));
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
            force,
        } => {
            if every == 0 {
                bail!("--every must be at least 1");
            }
            let mut outputs = soccerlab_std::fsutil::Outputs::new(force);
            outputs.file("--out", &out)?;
            if let Some(p) = &svg {
                outputs.file("--svg", p)?;
            }
            if let Some(p) = &trajectory {
                outputs.file("--trajectory", p)?;
            }
            let mode = if first_goal {
                pen::trajectory::Mode::FirstGoal
            } else {
                pen::trajectory::Mode::Rounds
            };
            let t = pen::play::record(preset, seed, &red, &blue, mode, ticks)?;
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
            force,
        } => {
            if every == 0 {
                bail!("--every must be at least 1");
            }
            let mut outputs = soccerlab_std::fsutil::Outputs::new(force);
            outputs.input(&file);
            outputs.file("--out", &out)?;
            if let Some(p) = &svg {
                outputs.file("--svg", p)?;
            }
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
            let cfg = pen::drills::config(preset, &drill, par)
                .map_err(|e| anyhow!(clip_echoes(format!("{e:#}"), &drill)))?;
            let t = pen::drills::run(cfg, &agent, episodes, seed)?;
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
