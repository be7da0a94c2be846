//! `soccerlab pitch …`: demonstrations, the shot-rate grid, feature expectations, rollouts
//! (library: [`crate::pitch`]).

use super::{Jobs, Ui, clipping};
use crate::fsutil;
use crate::pitch::{self, Input, MappingChoice};
use anyhow::{Context, Result, bail};
use clap::Subcommand;
use std::path::PathBuf;

/// The `pitch` subcommands.
#[derive(Subcommand)]
pub enum PitchCommand {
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
        #[arg(long, default_value = "auto", value_parser = clipping(pitch::mapping_arg))]
        mapping: MappingChoice,
        /// Pitch length in metres (linear mapping; speeds and headings).
        #[arg(long, default_value_t = 105.0)]
        pitch_length: f32,
        /// Pitch width in metres (linear mapping).
        #[arg(long, default_value_t = 68.0)]
        pitch_width: f32,
        /// Below this speed (m/s) a step is idle.
        #[arg(long, default_value_t = pitch::prep::IDLE_SPEED_MPS)]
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
        #[arg(long, default_value_t = pitch::shotgrid::PRIOR_SHOTS)]
        prior: f64,
        #[command(flatten)]
        jobs: Jobs,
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
        #[arg(long, default_value = "linear", value_parser = clipping(pitch::mapping_arg))]
        mapping: MappingChoice,
        /// Pseudo-shots at the pooled success rate.
        #[arg(long, default_value_t = pitch::shotgrid::PRIOR_SHOTS)]
        prior: f64,
        /// Replace an existing --out file.
        #[arg(long)]
        force: bool,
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
        #[arg(long, default_value_t = pitch::features::GAMMA)]
        gamma: f32,
        /// Replace the contents of an --out folder that already holds files.
        #[arg(long)]
        force: bool,
    },
    /// Episodes of the 4-vs-8 environment started from the demonstrations' reception frames,
    /// played by `replay` (the demonstrated actions), `random` or `heuristic`, with the outcomes tallied.
    Rollout {
        /// A demonstration set (demos.sldm from `pitch demos`).
        #[arg(long)]
        demos: PathBuf,
        /// Which sequences: train, test or all.
        #[arg(long, value_enum, default_value = "all")]
        split: pitch::rollout::Split,
        /// Where episodes start: `reception` (of the assist pass, the paper's initial
        /// state) or `shot` (one step before the shot: the shot, keeper and blocks alone).
        #[arg(long, value_enum, default_value = "reception")]
        start: pitch::rollout::Start,
        /// The policy: replay (the demonstrated actions), random, or heuristic (a scripted
        /// attack: shoot when central and within 20 m, cut inside, pass when pressed).
        #[arg(long, value_enum, default_value = "replay")]
        policy: pitch::rollout::Policy,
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
    /// Train attackers with DDQN (prioritized replay, 16-step returns, the paper's section 9
    /// settings), DDQN_IRL (DDQN on R_basic + w*.phi, weights from `pitch irl`) or DQAAS
    /// (DDQN with the demonstrations' action supervision). Episodes start from the training
    /// split's reception frames. Writes a run folder (config.json, state.slrun, qnet.slq,
    /// metrics.csv, progress.json, training.png) that `--resume` continues bit for bit.
    Train {
        /// The method: ddqn, ddqn-irl or dqaas.
        #[arg(long, value_enum)]
        algo: TrainAlgo,
        /// A demonstration set (demos.sldm from `pitch demos`): episodes start from its
        /// training split's reception frames. Without it (ddqn, ddqn-irl), from the
        /// environment's default start.
        #[arg(long)]
        demos: Option<PathBuf>,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Environment steps (the run ends at the first episode end from then on) [default:
        /// 20000].
        #[arg(long)]
        steps: Option<u64>,
        /// Seed [default: 1].
        #[arg(long)]
        seed: Option<u64>,
        /// ddqn-irl: the learned weights (weights.json of a `pitch irl` run).
        #[arg(long)]
        weights: Option<PathBuf>,
        /// ddqn-irl: the L2 norm each attacker's unit weights are scaled to [default: 0.14,
        /// the norm of the weights the paper prints].
        #[arg(long)]
        weight_norm: Option<f32>,
        /// dqaas: the L2 regulariser as the mean square of the parameters instead of the
        /// paper's sum (lambda2 = 1 on the sum flattens a 61-256-256-12 network).
        #[arg(long)]
        l2_mean: bool,
        /// A run configuration (JSON, every field of config.json) instead of the defaults;
        /// --algo, --steps and --seed still apply.
        #[arg(long)]
        config: Option<PathBuf>,
        /// Continue the run in --out from its last checkpoint.
        #[arg(long, conflicts_with_all = ["force", "config", "weights", "weight_norm", "l2_mean"])]
        resume: bool,
        /// Replace an existing run in --out.
        #[arg(long)]
        force: bool,
    },
    /// The seed paper's whole pipeline on the embedded defaults (a few minutes): the
    /// demonstrations of ../shared/data/grf-builtin, the projection-method IRL, DDQN,
    /// DDQN_IRL and DQAAS at the same step budget, then `pitch eval`'s tables (OUT/report.md).
    Demo {
        /// Output folder.
        #[arg(long, default_value = "runs/pitch-demo")]
        out: PathBuf,
        /// Environment steps of each method's run.
        #[arg(long, default_value_t = pitch::demo::Budget::DEFAULT.steps)]
        steps: u64,
        /// DDQN steps of each IRL iteration.
        #[arg(long, default_value_t = pitch::demo::Budget::DEFAULT.irl_steps)]
        irl_steps: u64,
        /// Values of w per attacker (the IRL's cap).
        #[arg(long, default_value_t = pitch::demo::Budget::DEFAULT.irl_iterations)]
        irl_iterations: u32,
        /// Seed of every run.
        #[arg(long, default_value_t = pitch::demo::Budget::DEFAULT.seed)]
        seed: u64,
        /// Replace an existing output folder.
        #[arg(long)]
        force: bool,
    },
    /// Evaluate agents as the seed paper does: episodes from the demonstrations' test starts,
    /// KL divergence of the position (5 x 8 half-court grid) and action distributions from
    /// the demonstrations' (all, on-ball, off-ball; Tables 3-4), the shooting distance
    /// (Table 5), goals per episode, the IRL weights (Tables 6-7), trajectories (Figure 2)
    /// and off-ball to on-ball distances (Figure 3). Writes report.md, eval.json,
    /// distributions.csv and figures; the heuristic, random and replay baselines are
    /// played beside the agents.
    Eval {
        /// A demonstration set (demos.sldm from `pitch demos`); its test split is used.
        #[arg(long)]
        demos: PathBuf,
        /// An agent as NAME=SPEC (SPEC: a `pitch train` run folder, qnet:FILE, heuristic,
        /// random or replay); repeat a NAME for several seeds of one method (mean +- s.d.).
        /// Names DDQN, DDQN_IRL and DQAAS get the paper's numbers beside them.
        #[arg(long = "agent", value_name = "NAME=SPEC")]
        agents: Vec<String>,
        /// The weights.json of a `pitch irl` run (or its folder) for Tables 6-7; repeatable.
        #[arg(long)]
        irl: Vec<PathBuf>,
        /// Output folder.
        #[arg(long, default_value = "runs/pitch-eval")]
        out: PathBuf,
        /// Episodes per test start and agent.
        #[arg(long, default_value_t = 4)]
        repeats: u32,
        /// Seed of the episodes (every agent plays the same ones).
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Pseudo-counts added to every cell of both distributions before the KL.
        #[arg(long, default_value_t = 0.5)]
        smoothing: f64,
        /// Test starts drawn per method (Figure 2).
        #[arg(long, default_value_t = 3)]
        trajectories: usize,
        /// Leave out the heuristic, random and replay baselines.
        #[arg(long)]
        no_baselines: bool,
        #[command(flatten)]
        jobs: Jobs,
        /// Replace an existing output folder.
        #[arg(long)]
        force: bool,
    },
    /// Inverse RL by the projection method (Abbeel and Ng) per attacker: DDQN on
    /// R_basic + w.phi, mu(pi) from greedy roll-outs from the demonstrations' training-split
    /// goal starts (same gamma and horizon as mu_E), project, update w; stop at t <= 0.1 or
    /// the cap. Writes iterations.csv (every iteration's w, t, mu), weights.json (w* for
    /// `pitch train --algo ddqn-irl`) and a resumable state.
    Irl {
        /// A demonstration set (demos.sldm from `pitch demos`).
        #[arg(long)]
        demos: PathBuf,
        /// Output folder.
        #[arg(long)]
        out: PathBuf,
        /// Iteration cap (values of w per attacker).
        #[arg(long, default_value_t = 30)]
        iterations: u32,
        /// Stop when t <= epsilon.
        #[arg(long, default_value_t = 0.1)]
        epsilon: f32,
        /// DDQN steps per iteration.
        #[arg(long, default_value_t = 20_000)]
        steps: u64,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Demonstrations of mu_E and of the roll-out starts: train_goal or train.
        #[arg(long, default_value = "train_goal")]
        subset: String,
        /// A run configuration (JSON) for each iteration's DDQN instead of the defaults.
        #[arg(long)]
        config: Option<PathBuf>,
        /// The L2 norm each attacker's unit weights are scaled to in the iterations' DDQN
        /// [default: 0.14, the norm of the weights the paper prints].
        #[arg(long)]
        weight_norm: Option<f32>,
        /// Continue the loop in --out.
        #[arg(long, conflicts_with_all = ["force", "config", "weight_norm"])]
        resume: bool,
        /// Replace an existing run in --out.
        #[arg(long)]
        force: bool,
    },
}

/// `--algo` of `pitch train`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum TrainAlgo {
    /// Double DQN on the basic reward.
    Ddqn,
    /// Double DQN on the basic reward plus the learned w*.phi.
    DdqnIrl,
    /// DDQN with DQAAS's supervision (lambda1 0.04) and L2 (lambda2 1.00).
    Dqaas,
}

fn read_run_config(path: &std::path::Path) -> Result<soccerlab_std::pitch::train::RunConfig> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    serde_json::from_str(&text)
        .with_context(|| format!("{} is not a pitch run configuration", path.display()))
}

/// Runs a `pitch` subcommand.
pub fn run(cmd: PitchCommand, ui: Ui) -> Result<()> {
    use soccerlab_std::pitch::train::{Algo, RunConfig};
    match cmd {
        PitchCommand::Train {
            algo,
            demos,
            out,
            steps,
            seed,
            weights,
            weight_norm,
            l2_mean,
            config,
            resume,
            force,
        } => {
            let algo = match algo {
                TrainAlgo::Ddqn => Algo::Ddqn,
                TrainAlgo::DdqnIrl => Algo::DdqnIrl,
                TrainAlgo::Dqaas => Algo::Dqaas,
            };
            if resume {
                // A resumed run keeps its own configuration; flags that disagree are refused.
                let st = soccerlab_std::pitch::train::RunState::load(&out.join("state.slrun"))
                    .with_context(|| format!("cannot resume {}", out.display()))?;
                let c = &st.config;
                if c.algo != algo
                    || steps.is_some_and(|x| x != c.steps)
                    || seed.is_some_and(|x| x != c.seed)
                {
                    bail!(
                        "{} holds a {} run of {} steps with seed {}; --resume continues it as it is (drop --steps/--seed or match them)",
                        out.display(),
                        c.algo.name(),
                        c.steps,
                        c.seed
                    );
                }
            }
            let (steps, seed) = (steps.unwrap_or(20_000), seed.unwrap_or(1));
            let mut cfg = match &config {
                Some(p) => read_run_config(p)?,
                None => RunConfig::paper(algo, steps, seed),
            };
            cfg.algo = algo;
            cfg.steps = steps;
            cfg.seed = seed;
            if let Some(w) = weight_norm {
                if algo != Algo::DdqnIrl {
                    bail!("--weight-norm is for --algo ddqn-irl");
                }
                cfg.weight_norm = w;
            }
            if l2_mean {
                if algo != Algo::Dqaas {
                    bail!("--l2-mean is for --algo dqaas");
                }
                cfg.l2_mean = true;
            }
            match (&weights, algo) {
                (Some(p), Algo::DdqnIrl) => {
                    let text = std::fs::read_to_string(p)
                        .with_context(|| format!("reading {}", p.display()))?;
                    let w: soccerlab_std::pitch::irl::WeightsFile = serde_json::from_str(&text)
                        .with_context(|| {
                            format!("{} is not a weights.json of `pitch irl`", p.display())
                        })?;
                    cfg.weights = Some(w.weights);
                }
                (Some(_), _) => bail!("--weights is for --algo ddqn-irl"),
                (None, Algo::DdqnIrl) if !resume && cfg.weights.is_none() => {
                    bail!("--algo ddqn-irl needs --weights (weights.json of a `pitch irl` run)")
                }
                _ => {}
            }
            let set = match &demos {
                Some(p) => Some(pitch::train::load_demos(p)?),
                None if algo == Algo::Dqaas => {
                    bail!("--algo dqaas needs --demos (the demonstrations go into the replay)")
                }
                None => None,
            };
            let mut outputs = fsutil::Outputs::new(force);
            for p in [demos.as_deref(), config.as_deref(), weights.as_deref()]
                .into_iter()
                .flatten()
            {
                outputs.input(p);
            }
            let (state, wall) = pitch::train::train_to_folder(
                &cfg,
                set.as_ref(),
                &out,
                resume,
                outputs,
                ui.progress,
            )?;
            let last = state.rows.last();
            println!(
                "{}: {} steps, {} episodes, {} updates in {:.1} s of this process; last 1,000 steps: {} goals in {} episodes",
                state.config.algo.name(),
                state.progress.steps,
                state.progress.episodes,
                state.progress.updates,
                wall,
                last.map_or(0, |r| r.goals),
                last.map_or(0, |r| r.window)
            );
            println!(
                "wrote {} (policy: qnet:{})",
                out.display(),
                out.join("qnet.slq").display()
            );
            Ok(())
        }
        PitchCommand::Demo {
            out,
            steps,
            irl_steps,
            irl_iterations,
            seed,
            force,
        } => {
            let budget = pitch::demo::Budget {
                steps,
                irl_steps,
                irl_iterations,
                seed,
            };
            print!("{}", pitch::demo::run(&out, budget, force)?);
            println!("wrote {}", out.display());
            Ok(())
        }
        PitchCommand::Eval {
            demos,
            agents,
            irl,
            out,
            repeats,
            seed,
            smoothing,
            trajectories,
            no_baselines,
            jobs,
            force,
        } => {
            let agents = agents
                .iter()
                .map(|a| match a.split_once('=') {
                    Some((n, s)) if !n.is_empty() && !s.is_empty() => {
                        Ok((n.to_string(), s.to_string()))
                    }
                    Some(_) => bail!("--agent {a:?}: give NAME=SPEC"),
                    None => Ok((a.clone(), a.clone())),
                })
                .collect::<Result<Vec<_>>>()?;
            let args = pitch::eval::EvalArgs {
                demos,
                agents,
                irl,
                out: out.clone(),
                repeats,
                seed,
                smoothing,
                trajectories,
                baselines: !no_baselines,
                jobs: jobs.get()?,
                force,
            };
            let report = pitch::eval::run(&args)?;
            print!("{report}");
            println!("wrote {}", out.display());
            Ok(())
        }
        PitchCommand::Irl {
            demos,
            out,
            iterations,
            epsilon,
            steps,
            seed,
            subset,
            config,
            weight_norm,
            resume,
            force,
        } => {
            if iterations == 0 {
                bail!("--iterations must be at least 1");
            }
            if !(epsilon.is_finite() && epsilon >= 0.0) {
                bail!("--epsilon must be a non-negative number");
            }
            let mut cfg = soccerlab_std::pitch::irl::IrlConfig::paper(steps, seed);
            if let Some(p) = &config {
                cfg.train = read_run_config(p)?;
            }
            if let Some(w) = weight_norm {
                cfg.train.weight_norm = w;
            }
            cfg.train.algo = Algo::DdqnIrl;
            cfg.train.steps = steps;
            cfg.train.seed = seed;
            cfg.iterations = iterations;
            cfg.epsilon = epsilon;
            cfg.subset = subset;
            let set = pitch::train::load_demos(&demos)?;
            let t0 = std::time::Instant::now();
            let mut outputs = fsutil::Outputs::new(force);
            outputs.input(&demos);
            if let Some(p) = &config {
                outputs.input(p);
            }
            let state =
                pitch::train::irl_to_folder(&cfg, &set, &out, resume, outputs, ui.progress)?;
            let cur = state.current()?;
            println!(
                "{} iterations in {:.1} s; per attacker (assister, shooter, 3rd, 4th): t = [{}], status [{}]",
                state.iterations.len(),
                t0.elapsed().as_secs_f64(),
                cur.t
                    .iter()
                    .map(|t| format!("{t:.4}"))
                    .collect::<Vec<_>>()
                    .join(", "),
                cur.status
                    .iter()
                    .map(|s| format!("{s:?}"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            if cur
                .status
                .contains(&soccerlab_core::learn::irl::Status::Cap)
            {
                println!(
                    "not converged within the cap of {iterations} iterations for some attackers: their last w is kept (every iteration is in iterations.csv)"
                );
            }
            println!(
                "wrote {} (weights: {})",
                out.display(),
                out.join("weights.json").display()
            );
            Ok(())
        }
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
            jobs,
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
                jobs: jobs.get()?,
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
            force,
        } => {
            if !(prior >= 0.0 && prior.is_finite()) {
                bail!("--prior must be a non-negative number");
            }
            if let Some(p) = &out {
                let mut outputs = fsutil::Outputs::new(force);
                for e in &events {
                    outputs.input(e);
                }
                outputs.file("--out", p)?;
            }
            let m = match mapping {
                MappingChoice::Grf => pitch::prep::Mapping::Grf,
                _ => pitch::prep::Mapping::METRICA,
            };
            let g = pitch::shot_grid_of_files(&events, &m)?;
            print!("{}", g.table(prior));
            if let Some(p) = out {
                fsutil::write_text(&p, &g.to_csv(prior))?;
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
        PitchCommand::Features {
            demos,
            out,
            gamma,
            force,
        } => {
            if !(gamma > 0.0 && gamma <= 1.0) {
                bail!("--gamma must be in (0, 1]");
            }
            let set = pitch::demos::load(&demos)?;
            let es = pitch::features::all_subsets(&set, gamma);
            let mut outputs = fsutil::Outputs::new(force);
            outputs.input(&demos);
            let staged = outputs.staged_dir("--out", &out)?;
            fsutil::write_text(
                &staged.path().join("features.csv"),
                &pitch::features::to_csv(&es),
            )?;
            fsutil::write_text(
                &staged.path().join("features.json"),
                &serde_json::to_string_pretty(&es)?,
            )?;
            staged.commit()?;
            for e in &es {
                println!("{}: {} sequences", e.subset, e.sequences);
            }
            println!("wrote {}", out.display());
            Ok(())
        }
    }
}
