//! `soccerlab pen elo`: the baseline pool's round robin, then every run's saved policies
//! rated incrementally against it ([`soccerlab_std::pen::elo`]); tables, a plot, a report.

use crate::plot::{Chart, Series};
use anyhow::{Result, bail};
use soccerlab_std::fsutil;
use soccerlab_std::pen::agents::Spec;
use soccerlab_std::pen::elo::{self, Player, Settings};
use std::fmt::Write as _;
use std::path::PathBuf;

/// What `pen elo` was asked.
pub struct Args {
    /// Run folders.
    pub runs: Vec<PathBuf>,
    /// Output folder.
    pub out: PathBuf,
    /// Extra pool players.
    pub pool: Vec<Spec>,
    /// The rating's settings.
    pub settings: Settings,
    /// Replace an existing output.
    pub force: bool,
}

/// Runs it; returns the report.
pub fn run(a: &Args) -> Result<String> {
    if a.settings.games == 0 || a.settings.pool_games == 0 || a.settings.cap == 0 {
        bail!("--games, --pool-games and --cap must be at least 1");
    }
    // Everything is loaded and checked before anything is written.
    let mut runs = Vec::new();
    for r in &a.runs {
        runs.push((r.clone(), elo::run_policies(r)?));
    }
    let mut players = vec![
        Player {
            name: "atul".into(),
            spec: Spec::Atul,
        },
        Player {
            name: "random".into(),
            spec: Spec::Random,
        },
        Player {
            name: "dummy".into(),
            spec: Spec::Dummy,
        },
    ];
    for s in &a.pool {
        s.load()?;
        players.push(Player {
            name: s.name(),
            spec: s.clone(),
        });
    }
    let mut outputs = fsutil::Outputs::new(a.force);
    for r in &a.runs {
        outputs.input(r);
    }
    for s in &a.pool {
        if let Spec::Net { path, .. } = s {
            outputs.input(path);
        }
    }
    // Written beside --out and renamed into place when complete (a rating cannot resume).
    let staged = outputs.staged_dir("--out", &a.out)?;
    let out = staged.path();
    let mut pool = elo::baseline(players, &a.settings)?;
    let mut pool_csv = String::from("player,rating\n");
    for (p, r) in pool.players.iter().zip(&pool.ratings) {
        let _ = writeln!(pool_csv, "{},{r:.1}", p.name);
    }
    fsutil::write_text(&out.join("pool.csv"), &pool_csv)?;
    let mut csv = String::from("run,steps,rating,score\n");
    let mut series = Vec::new();
    let mut report = format!(
        "# Elo ratings\n\nPool round robin: {} games per pair, K = {}, atul pinned at 1,500, sides alternated, games cut at {} ticks ({} preset).\n\n| pool player | rating |\n|---|---|\n",
        a.settings.pool_games,
        elo::K,
        a.settings.cap,
        a.settings.preset.name()
    );
    for (p, r) in pool.players.iter().zip(&pool.ratings) {
        let _ = writeln!(report, "| {} | {r:.1} |", p.name);
    }
    let _ = writeln!(
        report,
        "\nEach saved policy (sampling) plays {} games against pool players drawn uniformly.\n\n| run | policies | best rating (steps) | last rating (steps) |\n|---|---|---|---|",
        a.settings.games
    );
    for (k, (dir, policies)) in runs.iter().enumerate() {
        let rated = elo::incremental(&mut pool, policies, &a.settings, 0xE10 + k as u64)?;
        let name = dir.display().to_string();
        for r in &rated {
            let _ = writeln!(csv, "{name},{},{:.1},{:.3}", r.steps, r.rating, r.score);
        }
        let best = rated
            .iter()
            .max_by(|x, y| x.rating.total_cmp(&y.rating))
            .cloned();
        if let (Some(b), Some(l)) = (best, rated.last()) {
            let _ = writeln!(
                report,
                "| {name} | {} | {:.1} ({}) | {:.1} ({}) |",
                rated.len(),
                b.rating,
                b.steps,
                l.rating,
                l.steps
            );
        }
        series.push(Series {
            label: name,
            points: rated
                .iter()
                .map(|r| (r.steps as f64, r.rating as f64))
                .collect(),
        });
    }
    fsutil::write_text(&out.join("ratings.csv"), &csv)?;
    crate::plot::write_png(
        &Chart {
            title: "Elo against the baseline pool (atul = 1,500)".into(),
            x_label: "environment steps".into(),
            y_label: "Elo".into(),
            series,
            y_range: None,
        },
        &out.join("elo.png"),
    )?;
    fsutil::write_text(&out.join("report.md"), &report)?;
    staged.commit()?;
    Ok(report)
}
