//! `soccerlab grid train`: one Q-learning run, written to a run folder.
//!
//! ```text
//! RUN/config.json     the resolved configuration
//! RUN/metrics.csv     one row per 100 games
//! RUN/table2.csv      cumulative wins at the paper's Table 2 checkpoints
//! RUN/qtable.slq      Q-table and trainer state (checkpoint kind QTAB), written atomically
//! RUN/*.png           cumulative wins/losses, steps per game, win probability
//! RUN/report.md       a short report
//! ```
//!
//! A checkpoint is written every `checkpoint_every` games; `--resume` continues from it and
//! gives bit-for-bit the same result as an uninterrupted run. The run itself (format and
//! driver) is [`soccerlab_std::grid::run`].

use crate::plot::{Chart, Series};
use anyhow::{Context, Result, bail};
use soccerlab_std::grid::config::RunConfig;
use soccerlab_std::grid::run::{self, Block, KIND, Observer, QRun, Summary};
use soccerlab_std::{checkpoint, fsutil};
use std::fmt::Write as _;
use std::path::Path;

struct FolderObserver<'p> {
    dir: &'p Path,
    bar: Option<indicatif::ProgressBar>,
}

impl Observer for FolderObserver<'_> {
    fn game(&mut self, games: u64) {
        if let Some(b) = &self.bar
            && games.is_multiple_of(500)
        {
            b.set_position(games);
        }
    }
    fn checkpoint(&mut self, run: &QRun) -> Result<()> {
        checkpoint::save(&self.dir.join("qtable.slq"), KIND, run)?;
        write_metrics(self.dir, &run.blocks)
    }
}

/// Trains into a run folder. Validates everything before touching a file.
pub fn train_to_folder(
    config: &RunConfig,
    dir: &Path,
    resume: bool,
    outputs: &mut fsutil::Outputs,
    progress: bool,
) -> Result<Summary> {
    fsutil::refuse_resume_with_force(resume, outputs.force())?;
    config.validate()?;
    let ckpt = dir.join("qtable.slq");
    let start = if resume {
        if !ckpt.exists() {
            bail!("cannot resume: {} has no checkpoint", dir.display());
        }
        let run = QRun::load(&ckpt)?;
        let mut stored = run.config.clone();
        stored.games = config.games;
        stored.checkpoint_every = config.checkpoint_every;
        if &stored != config {
            bail!(
                "cannot resume {}: its configuration differs from this one (only games and checkpoint_every may change); see {}",
                dir.display(),
                dir.join("config.json").display()
            );
        }
        if run.snapshot.games >= config.games {
            bail!(
                "{} already played {} games; ask for more with --games",
                dir.display(),
                run.snapshot.games
            );
        }
        QRun {
            config: config.clone(),
            ..run
        }
    } else {
        run::fresh(config)?
    };
    let mut folder = outputs.run_dir("--out", dir, Some(resume))?;
    if !resume {
        // A checkpoint at game 0 before anything else, so that a run killed before its first
        // checkpoint is resumable rather than a folder that refuses both a rerun and --resume.
        checkpoint::save(&ckpt, KIND, &start)?;
    }
    let json = serde_json::to_string_pretty(config).context("encoding the configuration")?;
    fsutil::write_text(&dir.join("config.json"), &(json + "\n"))?;
    folder.keep();
    let bar = progress.then(|| {
        let b = crate::progress::bar(
            config.games,
            &format!("vs {}", config.opponent.name()),
            "games",
        );
        b.set_position(start.snapshot.games);
        b
    });
    let mut obs = FolderObserver { dir, bar };
    let (run, wall, games_here, steps_here) = run::drive(start, &mut obs)?;
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    checkpoint::save(&ckpt, KIND, &run)?;
    let summary = Summary {
        table_digest: soccerlab_core::trace::digest_f32s(&run.values),
        config: run.config.clone(),
        blocks: run.blocks.clone(),
        wall,
        games_here,
        steps_here,
    };
    write_outputs(dir, &summary)?;
    Ok(summary)
}

/// metrics.csv.
pub fn write_metrics(dir: &Path, blocks: &[Block]) -> Result<()> {
    let mut s = String::from(
        "games,wins,losses,draws,mean_steps,win_prob,cum_wins,cum_losses,cum_draws,epsilon,kickoffs,kickoff_wins\n",
    );
    let (mut w, mut l, mut d) = (0u64, 0u64, 0u64);
    for b in blocks {
        w += b.wins as u64;
        l += b.losses as u64;
        d += b.draws as u64;
        writeln!(
            s,
            "{},{},{},{},{:.3},{:.3},{},{},{},{:.6},{},{}",
            b.games_end,
            b.wins,
            b.losses,
            b.draws,
            b.mean_steps(),
            b.win_prob(),
            w,
            l,
            d,
            b.epsilon,
            b.kickoffs,
            b.kickoff_wins
        )
        .unwrap();
    }
    fsutil::write_text(&dir.join("metrics.csv"), &s)
}

/// Cumulative (games, wins, losses) per block.
pub fn cumulative(blocks: &[Block]) -> Vec<(f64, f64, f64)> {
    let (mut w, mut l) = (0f64, 0f64);
    blocks
        .iter()
        .map(|b| {
            w += b.wins as f64;
            l += b.losses as f64;
            (b.games_end as f64, w, l)
        })
        .collect()
}

/// Win probability per block, as chart points.
pub fn win_points(blocks: &[Block]) -> Vec<(f64, f64)> {
    blocks
        .iter()
        .map(|b| (b.games_end as f64, b.win_prob()))
        .collect()
}

/// Mean steps per game per block, as chart points.
pub fn steps_points(blocks: &[Block]) -> Vec<(f64, f64)> {
    blocks
        .iter()
        .map(|b| (b.games_end as f64, b.mean_steps()))
        .collect()
}

/// Plots, table2.csv, metrics.csv and report.md of a finished run.
pub fn write_outputs(dir: &Path, s: &Summary) -> Result<()> {
    write_metrics(dir, &s.blocks)?;
    let c = s.config.opponent;
    let cum = cumulative(&s.blocks);
    let who = format!("Q-learner vs {}", c.name());
    crate::plot::write_png(
        &Chart {
            title: format!("{who}: cumulative games"),
            x_label: "games".into(),
            y_label: "games (cumulative)".into(),
            series: vec![
                Series {
                    label: "won".into(),
                    points: cum.iter().map(|p| (p.0, p.1)).collect(),
                },
                Series {
                    label: "lost".into(),
                    points: cum.iter().map(|p| (p.0, p.2)).collect(),
                },
            ],
            y_range: None,
        },
        &dir.join("cumulative.png"),
    )?;
    crate::plot::write_png(
        &Chart {
            title: format!("{who}: steps per game (mean of 100)"),
            x_label: "games".into(),
            y_label: "steps per game".into(),
            series: vec![Series {
                label: "steps".into(),
                points: steps_points(&s.blocks),
            }],
            y_range: None,
        },
        &dir.join("steps.png"),
    )?;
    crate::plot::write_png(
        &Chart {
            title: format!("{who}: win probability per 100 games"),
            x_label: "games".into(),
            y_label: "win probability".into(),
            series: vec![Series {
                label: "P(win)".into(),
                points: win_points(&s.blocks),
            }],
            y_range: Some((0.0, 1.0)),
        },
        &dir.join("win_prob.png"),
    )?;
    let t2 = s.table2();
    let paper = run::paper_table2(c);
    let mut csv = String::from("games,wins,paper_wins\n");
    for (i, (at, w)) in t2.iter().enumerate() {
        let p = paper.map(|p| p[i].to_string()).unwrap_or_default();
        writeln!(csv, "{at},{w},{p}").unwrap();
    }
    fsutil::write_text(&dir.join("table2.csv"), &csv)?;
    fsutil::write_text(&dir.join("report.md"), &report(s))?;
    Ok(())
}

/// The run's short report in Markdown.
pub fn report(s: &Summary) -> String {
    let c = &s.config;
    let total: u64 = s.blocks.iter().map(|b| b.games as u64).sum();
    let (w, l, d) = s.blocks.iter().fold((0u64, 0u64, 0u64), |a, b| {
        (
            a.0 + b.wins as u64,
            a.1 + b.losses as u64,
            a.2 + b.draws as u64,
        )
    });
    let last: Vec<&Block> = s.blocks.iter().rev().take(10).collect();
    let last_games: u64 = last.iter().map(|b| b.games as u64).sum();
    let last_wins: u64 = last.iter().map(|b| b.wins as u64).sum();
    let mut r = String::new();
    writeln!(
        r,
        "# Q-learning run: vs {} ({} preset)\n",
        c.opponent.name(),
        c.preset
    )
    .unwrap();
    writeln!(
        r,
        "- games {total}: won {w}, lost {l}, drawn {d}; win probability over the last {last_games} games {:.3}",
        if last_games > 0 { last_wins as f64 / last_games as f64 } else { 0.0 }
    )
    .unwrap();
    writeln!(
        r,
        "- encoding {:?}, reward strategy {}, alpha {}, gamma {}, tackle_p {:?}, seed {}",
        c.encoding, c.reward_strategy, c.alpha, c.gamma, c.tackle_p, c.seed
    )
    .unwrap();
    if s.games_here > 0 {
        writeln!(
            r,
            "- this process: {} games, {} steps in {:.3} s ({:.0} games/s)",
            s.games_here,
            s.steps_here,
            s.wall.as_secs_f64(),
            s.games_here as f64 / s.wall.as_secs_f64().max(1e-9)
        )
        .unwrap();
    }
    writeln!(r, "- Q-table digest {:#018x}\n", s.table_digest).unwrap();
    let paper = run::paper_table2(c.opponent);
    writeln!(
        r,
        "| games | wins (this run) | wins (Desai 2015, Table 2) |\n|---|---|---|"
    )
    .unwrap();
    for (i, (at, wins)) in s.table2().iter().enumerate() {
        let p = paper
            .map(|p| p[i].to_string())
            .unwrap_or_else(|| "-".into());
        writeln!(r, "| {at} | {wins} | {p} |").unwrap();
    }
    r
}
