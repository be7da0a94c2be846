//! Pitch commands: demonstrations from tracking and event data (`pitch demos`: the set,
//! its summary, the shot grid, figures), the shot-rate grid of event files, feature
//! expectations, and rollouts of the environment from demonstration starts. Loaders,
//! extraction and formats are `soccerlab_std::pitch`.
//!
//! | command | what | module |
//! |---|---|---|
//! | `soccerlab pitch demos` | Metrica-layout tracking + events → demonstration set (`DEMO` checkpoint), summary, shot grid, figures | `soccerlab_std::pitch`, [`figures`] |
//! | `soccerlab pitch shot-grid` | the 5 × 8 shot-rate grid of event files | `soccerlab_std::pitch::shotgrid` |
//! | `soccerlab pitch features` | the demonstrations' discounted feature expectations μ_E per attacker | `soccerlab_std::pitch::features` |
//! | `soccerlab pitch rollout` | the environment from demonstration starts, against GRF's outcomes | [`rollout`] |
//! | `soccerlab pitch train` | DDQN / DDQN_IRL / DQAAS run folders that resume bit for bit | [`train`], `soccerlab_std::pitch::train` |
//! | `soccerlab pitch demo` | the whole pipeline (demonstrations, IRL, the three methods, the evaluation) on the embedded defaults | [`demo`] |
//! | `soccerlab pitch eval` | trained agents from the test starts against the demonstrations: the paper's Tables 3–7, Figures 2–3 | [`eval`], `soccerlab_std::pitch::eval` |
//! | `soccerlab pitch irl` | the projection-method IRL loop per attacker | [`train`], `soccerlab_std::pitch::irl` |

pub mod demo;
pub mod eval;
pub mod figures;
pub mod rollout;
pub mod train;

pub use soccerlab_std::pitch::{
    Input, MappingChoice, default_data_dir, demos, features, mapping_arg, metrica, prep,
    resolve_mapping, shot_grid_of_files, shotgrid,
};

use anyhow::Result;
use prep::{Mapping, Prep};
use serde::Serialize;
use soccerlab_std::{checkpoint, fsutil};
use std::path::PathBuf;

/// Settings of `pitch demos`.
#[derive(Clone, Debug)]
pub struct DemosArgs {
    /// The input.
    pub input: Input,
    /// Output folder.
    pub out: PathBuf,
    /// Coordinate mapping.
    pub mapping: Mapping,
    /// Idle-speed threshold, m/s.
    pub idle_speed_mps: f32,
    /// Relaxed sequence rule.
    pub relaxed: bool,
    /// Ignore `sequences.csv` even when present.
    pub no_index: bool,
    /// Trajectory figures to draw.
    pub trajectories: usize,
    /// Shot-grid prior strength.
    pub prior: f64,
    /// Worker threads.
    pub jobs: usize,
    /// Replace an existing output.
    pub force: bool,
}

#[derive(Serialize)]
struct ConfigJson<'a> {
    command: &'static str,
    source: String,
    mapping: String,
    idle_speed_mps: f32,
    relaxed: bool,
    sequence_index: Option<String>,
    split_rule: &'a str,
    shot_grid_prior_shots: f64,
}

/// Runs `pitch demos`; returns the text report.
pub fn run_demos(a: &DemosArgs) -> Result<String> {
    let (games, index_path, source) = match &a.input {
        Input::Folder(d) => {
            let games = demos::find_games(d)?;
            let ix = d.join("sequences.csv");
            let ix = (!a.no_index && ix.is_file()).then_some(ix);
            (games, ix, d.display().to_string())
        }
        Input::Files { home, away, events } => {
            let name = events
                .file_name()
                .and_then(|n| n.to_str())
                .map(|n| {
                    n.split("_RawEventsData")
                        .next()
                        .unwrap_or(n)
                        .trim_end_matches(".csv.gz")
                        .trim_end_matches(".csv")
                })
                .unwrap_or("game")
                .to_string();
            let g = demos::GameFiles {
                name,
                home: home.clone(),
                away: away.clone(),
                events: events.clone(),
            };
            let src = format!(
                "{}, {}, {}",
                home.display(),
                away.display(),
                events.display()
            );
            (vec![g], None, src)
        }
    };
    let index = match &index_path {
        Some(p) => Some(prep::read_sequence_index(p)?),
        None => None,
    };
    let mut outputs = fsutil::Outputs::new(a.force);
    match &a.input {
        Input::Folder(d) => {
            outputs.input(d);
        }
        Input::Files { home, away, events } => {
            outputs.input(home).input(away).input(events);
        }
    }
    // Written beside --out and renamed into place when complete (the set cannot resume).
    let staged = outputs.staged_dir("--out", &a.out)?;
    let opts = demos::Options {
        prep: Prep {
            mapping: a.mapping,
            idle_speed_mps: a.idle_speed_mps,
        },
        relaxed: a.relaxed,
        jobs: a.jobs,
    };
    let built = demos::build(&games, index.as_deref(), &source, &opts)?;
    let out = staged.path();
    let cfg = ConfigJson {
        command: "pitch demos",
        source: source.clone(),
        mapping: a.mapping.describe(),
        idle_speed_mps: a.idle_speed_mps,
        relaxed: a.relaxed,
        sequence_index: index_path.as_ref().map(|p| p.display().to_string()),
        split_rule: demos::SPLIT_RULE,
        shot_grid_prior_shots: a.prior,
    };
    fsutil::write_text(
        &out.join("config.json"),
        &serde_json::to_string_pretty(&cfg)?,
    )?;
    checkpoint::save(&out.join("demos.sldm"), demos::KIND, &built.set)?;
    fsutil::write_text(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&built.summary)?,
    )?;
    let report = demos::report(&built.summary, &built.grid, a.prior);
    fsutil::write_text(&out.join("summary.txt"), &report)?;
    fsutil::write_text(
        &out.join("sequences.csv"),
        &demos::sequences_csv(&built.set),
    )?;
    fsutil::write_text(&out.join("shot_grid.csv"), &built.grid.to_csv(a.prior))?;
    figures::write_all(&built.set, out, a.trajectories)?;
    staged.commit()?;
    Ok(report)
}
