//! The pitch pipeline on the host: demonstrations from tracking and event data for the
//! inverse RL of Wakabayashi, Yamazaki and Ohara (ICAART 2025; `reference/pitch-irl.md` §4,
//! §7, §15).
//!
//! | module | what it holds |
//! |---|---|
//! | [`metrica`] | the Metrica Sports sample-data CSV layout (tracking and events, plain or gzip) |
//! | [`prep`] | assist-reception → shot sequences, coordinate mappings, inferred actions |
//! | [`demos`] | demonstration sets (`.sldm`, checkpoint kind `DEMO`), their summary and split |
//! | [`shotgrid`] | the 5 × 8 shot-rate grid of event files |
//! | [`features`] | the demonstrations' discounted feature expectations μ_E per attacker |
//! | [`train`] | DDQN / DDQN_IRL / DQAAS training runs (state, driver, metrics) that resume bit for bit |
//! | [`irl`] | the projection-method IRL loop per attacker over DDQN runs |
//! | [`eval`] | the seed paper's evaluation: agents from the test starts against the demonstrations (KL tables, shooting distance, goals) |
//! | [`qnet`] | Q-network files (`PQNT`) and their loader as a pitch policy (`qnet:FILE`) |
//!
//! The data: `../shared/data/grf-builtin` (260 GRF built-in-AI games in the Metrica layout,
//! 10 Hz) is the default; a user's own Metrica game is given as three files.

pub mod demos;
pub mod eval;
pub mod features;
pub mod irl;
pub mod metrica;
pub mod prep;
pub mod qnet;
pub mod shotgrid;
pub mod train;

use anyhow::{Context, Result, bail};
use prep::Mapping;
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
        _ => Err(format!(
            "unknown mapping {:?} (known: auto, grf, linear)",
            crate::clip(s)
        )),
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
