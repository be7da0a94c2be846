//! `soccerlab pitch …`: demonstrations, the shot-rate grid, feature expectations, rollouts
//! (library: [`crate::pitch`]).

use super::{Jobs, Ui, clipping};
use crate::fsutil;
use crate::pitch::{self, Input, MappingChoice};
use anyhow::{Result, bail};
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
}

/// Runs a `pitch` subcommand.
pub fn run(cmd: PitchCommand, _ui: Ui) -> Result<()> {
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
            let mut folder = outputs.run_dir("--out", &out, None)?;
            fsutil::write_text(&out.join("features.csv"), &pitch::features::to_csv(&es))?;
            fsutil::write_text(
                &out.join("features.json"),
                &serde_json::to_string_pretty(&es)?,
            )?;
            folder.keep();
            for e in &es {
                println!("{}: {} sequences", e.subset, e.sequences);
            }
            println!("wrote {}", out.display());
            Ok(())
        }
    }
}
