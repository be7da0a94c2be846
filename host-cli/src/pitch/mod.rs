//! The pitch pipeline on the host: demonstrations from tracking and event data for the
//! inverse RL of Wakabayashi, Yamazaki and Ohara (ICAART 2025; `reference/pitch-irl.md` §4,
//! §7, §15).
//!
//! | command | what | module |
//! |---|---|---|
//! | `soccerlab pitch demos` | Metrica-layout tracking + events → demonstration set (`DEMO` checkpoint), summary, shot grid, figures | [`metrica`], [`prep`], [`demos`], [`figures`] |
//! | `soccerlab pitch shot-grid` | the 5 × 8 shot-rate grid of event files | [`shotgrid`] |
//! | `soccerlab pitch features` | the demonstrations' discounted feature expectations μ_E per attacker | [`features`] |
//!
//! The data: `../shared/data/grf-builtin` (260 GRF built-in-AI games in the Metrica layout,
//! 10 Hz) is the default; a user's own Metrica game is given as three files.

pub mod demos;
pub mod features;
pub mod figures;
pub mod metrica;
pub mod prep;
pub mod rollout;
pub mod shotgrid;

use anyhow::{Context, Result, bail};
use prep::{Mapping, Prep};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// The shared data folder's GRF built-in set: `../shared/data/grf-builtin` beside the
/// workspace.
pub fn default_data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/grf-builtin")
}

/// Where the input comes from.
#[derive(Clone, Debug)]
pub enum Input {
    /// A folder of games (or one game's folder).
    Folder(PathBuf),
    /// One game's three files.
    Files {
        /// Home tracking.
        home: PathBuf,
        /// Away tracking.
        away: PathBuf,
        /// Events.
        events: PathBuf,
    },
}

/// Which coordinate mapping: `auto` picks `grf` for the GRF built-in data set (its
/// `games.csv` names GRF seeds) and `linear` otherwise.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MappingChoice {
    /// See the type.
    Auto,
    /// [`Mapping::Grf`].
    Grf,
    /// [`Mapping::Linear`].
    Linear,
}

/// Parses `auto`, `grf`, `linear`.
pub fn mapping_arg(s: &str) -> Result<MappingChoice, String> {
    match s {
        "auto" => Ok(MappingChoice::Auto),
        "grf" => Ok(MappingChoice::Grf),
        "linear" => Ok(MappingChoice::Linear),
        _ => Err(format!("unknown mapping {s:?} (known: auto, grf, linear)")),
    }
}

fn is_grf_builtin(dir: &Path) -> bool {
    std::fs::read_to_string(dir.join("games.csv"))
        .map(|t| {
            t.lines()
                .next()
                .unwrap_or("")
                .contains("game_engine_random_seed")
        })
        .unwrap_or(false)
}

/// Resolves the mapping.
pub fn resolve_mapping(
    choice: MappingChoice,
    input: &Input,
    length_m: f32,
    width_m: f32,
) -> Mapping {
    let linear = Mapping::Linear { length_m, width_m };
    match choice {
        MappingChoice::Grf => Mapping::Grf,
        MappingChoice::Linear => linear,
        MappingChoice::Auto => match input {
            Input::Folder(d) if is_grf_builtin(d) || d.parent().is_some_and(is_grf_builtin) => {
                Mapping::Grf
            }
            _ => linear,
        },
    }
}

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
    crate::fsutil::prepare_run_dir(&a.out, false, a.force)?;
    let opts = demos::Options {
        prep: Prep {
            mapping: a.mapping,
            idle_speed_mps: a.idle_speed_mps,
        },
        relaxed: a.relaxed,
        jobs: a.jobs,
    };
    let built = demos::build(&games, index.as_deref(), &source, &opts)?;
    let out = &a.out;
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
    crate::fsutil::write_text(
        &out.join("config.json"),
        &serde_json::to_string_pretty(&cfg)?,
    )?;
    crate::checkpoint::save(&out.join("demos.sldm"), demos::KIND, &built.set)?;
    crate::fsutil::write_text(
        &out.join("summary.json"),
        &serde_json::to_string_pretty(&built.summary)?,
    )?;
    let report = demos::report(&built.summary, &built.grid, a.prior);
    crate::fsutil::write_text(&out.join("summary.txt"), &report)?;
    crate::fsutil::write_text(
        &out.join("sequences.csv"),
        &demos::sequences_csv(&built.set),
    )?;
    crate::fsutil::write_text(&out.join("shot_grid.csv"), &built.grid.to_csv(a.prior))?;
    figures::write_all(&built.set, out, a.trajectories)?;
    Ok(report)
}

/// Runs `pitch shot-grid` over event files; returns the grid.
pub fn shot_grid_of_files(files: &[PathBuf], mapping: &Mapping) -> Result<shotgrid::ShotGrid> {
    if files.is_empty() {
        bail!("give at least one events file");
    }
    let mut g = shotgrid::ShotGrid::default();
    for f in files {
        let ev = metrica::read_events(f)?;
        let dirs = shotgrid::directions_from_shots(&ev);
        let one =
            shotgrid::grid_of_events(&ev, mapping, |t, p| dirs.get(&(t.to_string(), p)).copied())
                .with_context(|| format!("shot grid of {}", f.display()))?;
        g.merge(&one);
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_shot_grid_matches_the_grf_builtin_events() {
        let dir = default_data_dir();
        let mut files: Vec<PathBuf> = (1..=260)
            .map(|n| dir.join(format!("Game_{n}/Game_{n}_RawEventsData.csv.gz")))
            .collect();
        files.retain(|p| p.is_file());
        assert_eq!(
            files.len(),
            260,
            "the GRF built-in data set at {}",
            dir.display()
        );
        let g = shot_grid_of_files(&files, &Mapping::Grf).unwrap();
        assert_eq!(g.totals(), (1573, 526));
        let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/pitch/shot_grid.csv");
        let text = std::fs::read_to_string(&shipped).unwrap();
        assert_eq!(
            text,
            g.to_csv(shotgrid::PRIOR_SHOTS),
            "{} is out of date; regenerate it with the command in fixtures/pitch/shot_grid.md",
            shipped.display()
        );
    }
}
