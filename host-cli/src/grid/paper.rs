//! `soccerlab grid paper`: the experiment set of Desai (2015) in one command.
//!
//! Eight 1-v-1 Q-learning runs on the `paper` rules (reward strategy 3, alpha 0.05,
//! gamma 0.3): against itself, the hand-coded agent and the DP agent; relative against
//! absolute states; tackle probability 0.5 against 0.8. Runs are independent and seeded, so
//! the results do not depend on how many run at once (`--jobs`). Each run gets its own
//! folder; the comparison figures and `report.md` go to the top folder.

use super::config::{EncodingKind, OpponentKind, RunConfig};
use super::run::{self, Block, Observer, Summary, TABLE2_AT};
use super::train;
use crate::plot::{Chart, Series};
use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Mutex;

/// One run of the set.
#[derive(Clone, Debug)]
pub struct Variant {
    /// Folder name.
    pub name: &'static str,
    /// Its configuration.
    pub config: RunConfig,
}

/// The experiment set for `games` games per run and a base seed.
pub fn variants(games: u64, seed: u64) -> Vec<Variant> {
    let base = RunConfig {
        games,
        seed,
        ..RunConfig::default()
    };
    let mk = |name, opponent, encoding, tackle_p: f32, k: u64| Variant {
        name,
        config: RunConfig {
            opponent,
            encoding,
            tackle_p: Some(tackle_p),
            seed: seed.wrapping_add(k),
            ..base.clone()
        },
    };
    use EncodingKind::{Absolute, Relative};
    use OpponentKind::{Dp, Hc, SelfPlay};
    vec![
        mk("vs-self", SelfPlay, Relative, 0.5, 0),
        mk("vs-hc", Hc, Relative, 0.5, 1),
        mk("vs-dp", Dp, Relative, 0.5, 2),
        mk("vs-hc-absolute", Hc, Absolute, 0.5, 3),
        mk("vs-dp-absolute", Dp, Absolute, 0.5, 4),
        mk("vs-self-tackle08", SelfPlay, Relative, 0.8, 5),
        mk("vs-hc-tackle08", Hc, Relative, 0.8, 6),
        mk("vs-dp-tackle08", Dp, Relative, 0.8, 7),
    ]
}

struct Shared<'b>(&'b indicatif::ProgressBar);
impl Observer for Shared<'_> {
    fn game(&mut self, games: u64) {
        if games.is_multiple_of(1_000) {
            self.0.inc(1_000);
        }
    }
}

/// Runs every variant (with `jobs` worker threads) and writes the set to `out`.
pub fn run(
    out: &Path,
    games: u64,
    seed: u64,
    jobs: usize,
    force: bool,
    progress: bool,
) -> Result<Vec<(Variant, Summary)>> {
    let vars = variants(games, seed);
    for v in &vars {
        v.config
            .validate()
            .with_context(|| format!("run {}", v.name))?;
    }
    // Written beside `out` and renamed into place when complete (the set cannot resume).
    let staged = crate::fsutil::Outputs::new(force).staged_dir("--out", out)?;
    let out = staged.path();
    let bar = crate::progress::bar(games * vars.len() as u64, "paper set", "games");
    if !progress {
        bar.set_draw_target(indicatif::ProgressDrawTarget::hidden());
    }
    // Work is handed out in a fixed order and results are stored by index, so the output
    // is the same whatever the number of threads.
    let next = Mutex::new(0usize);
    let results: Mutex<Vec<Option<Result<Summary>>>> =
        Mutex::new((0..vars.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        // More threads than runs would only wait.
        for _ in 0..jobs.clamp(1, vars.len()) {
            scope.spawn(|| {
                loop {
                    let i = {
                        let mut n = next.lock().unwrap();
                        let i = *n;
                        *n += 1;
                        i
                    };
                    let Some(v) = vars.get(i) else { break };
                    let mut obs = Shared(&bar);
                    let r =
                        run::train_in_memory_with_table(&v.config, &mut obs).and_then(|(s, q)| {
                            let dir = out.join(v.name);
                            std::fs::create_dir_all(&dir)
                                .with_context(|| format!("creating {}", dir.display()))?;
                            let json = serde_json::to_string_pretty(&v.config)?;
                            crate::fsutil::write_text(&dir.join("config.json"), &(json + "\n"))?;
                            crate::checkpoint::save(&dir.join("qtable.slq"), run::KIND, &q)?;
                            train::write_outputs(&dir, &s)?;
                            Ok(s)
                        });
                    results.lock().unwrap()[i] = Some(r);
                }
            });
        }
    });
    bar.finish_and_clear();
    let mut done = Vec::new();
    for (v, r) in vars.into_iter().zip(results.into_inner().unwrap()) {
        let s = r
            .expect("every variant ran")
            .with_context(|| format!("run {}", v.name))?;
        done.push((v, s));
    }
    write_comparisons(out, &done)?;
    staged.commit()?;
    Ok(done)
}

/// Win probability averaged over windows of `k` blocks (k x 100 games), as chart points.
fn smoothed(blocks: &[Block], k: usize) -> Vec<(f64, f64)> {
    blocks
        .chunks(k)
        .map(|c| {
            let games: u32 = c.iter().map(|b| b.games).sum();
            let wins: u32 = c.iter().map(|b| b.wins).sum();
            (
                c.last().unwrap().games_end as f64,
                wins as f64 / games.max(1) as f64,
            )
        })
        .collect()
}

/// Games until the win probability over a 1,000-game window first reaches `level`.
pub fn games_to_reach(blocks: &[Block], level: f64) -> Option<u64> {
    smoothed(blocks, 10)
        .into_iter()
        .find(|p| p.1 >= level)
        .map(|p| p.0 as u64)
}

fn by<'a>(set: &'a [(Variant, Summary)], name: &str) -> &'a Summary {
    &set.iter().find(|(v, _)| v.name == name).expect("variant").1
}

fn write_comparisons(out: &Path, set: &[(Variant, Summary)]) -> Result<()> {
    let win = |names: &[(&str, &str)], title: &str, file: &str| -> Result<()> {
        Ok(crate::plot::write_png(
            &Chart {
                title: title.into(),
                x_label: "games".into(),
                y_label: "win probability (per 1,000 games)".into(),
                series: names
                    .iter()
                    .map(|(n, label)| Series {
                        label: (*label).into(),
                        points: smoothed(&by(set, n).blocks, 10),
                    })
                    .collect(),
                y_range: Some((0.0, 1.0)),
            },
            &out.join(file),
        )?)
    };
    win(
        &[
            ("vs-self", "vs itself"),
            ("vs-hc", "vs hand-coded"),
            ("vs-dp", "vs DP"),
        ],
        "Q-learner win probability by opponent (paper rules, tackle_p 0.5)",
        "win_prob_by_opponent.png",
    )?;
    win(
        &[
            ("vs-hc", "vs HC, relative"),
            ("vs-hc-absolute", "vs HC, absolute"),
            ("vs-dp", "vs DP, relative"),
            ("vs-dp-absolute", "vs DP, absolute"),
        ],
        "Relative vs absolute states",
        "relative_vs_absolute.png",
    )?;
    win(
        &[
            ("vs-hc", "vs HC, tackle_p 0.5"),
            ("vs-hc-tackle08", "vs HC, tackle_p 0.8"),
            ("vs-dp", "vs DP, tackle_p 0.5"),
            ("vs-dp-tackle08", "vs DP, tackle_p 0.8"),
        ],
        "Tackle probability 0.5 vs 0.8",
        "tackle_05_vs_08.png",
    )?;
    let cum = |n: &str| train::cumulative(&by(set, n).blocks);
    let mut series = Vec::new();
    for (n, label) in [("vs-self", "itself"), ("vs-hc", "HC"), ("vs-dp", "DP")] {
        let c = cum(n);
        series.push(Series {
            label: format!("won vs {label}"),
            points: c.iter().map(|p| (p.0, p.1)).collect(),
        });
        series.push(Series {
            label: format!("lost vs {label}"),
            points: c.iter().map(|p| (p.0, p.2)).collect(),
        });
    }
    crate::plot::write_png(
        &Chart {
            title: "Cumulative games won and lost".into(),
            x_label: "games".into(),
            y_label: "games (cumulative)".into(),
            series,
            y_range: None,
        },
        &out.join("cumulative_by_opponent.png"),
    )?;
    crate::plot::write_png(
        &Chart {
            title: "Steps per game (mean of 100 games)".into(),
            x_label: "games".into(),
            y_label: "steps".into(),
            series: [
                ("vs-self", "vs itself"),
                ("vs-hc", "vs HC"),
                ("vs-dp", "vs DP"),
            ]
            .iter()
            .map(|(n, l)| Series {
                label: (*l).into(),
                points: train::steps_points(&by(set, n).blocks),
            })
            .collect(),
            y_range: None,
        },
        &out.join("steps_by_opponent.png"),
    )?;
    crate::fsutil::write_text(&out.join("report.md"), &report(set))
}

/// The set's report: Table 2 side by side with the paper, and the two comparisons.
pub fn report(set: &[(Variant, Summary)]) -> String {
    let mut r =
        String::from("# Desai (2015) reproduced: Q-learning on Grid Soccer (paper rules)\n\n");
    let games = set.first().map(|(v, _)| v.config.games).unwrap_or(0);
    writeln!(r, "{} games per run; reward strategy 3, alpha 0.05, gamma 0.3, relative states unless noted.\n", games).unwrap();
    writeln!(r, "## Table 2: games won (cumulative), this run / paper\n").unwrap();
    let mut head = String::from("| opponent |");
    let mut rule = String::from("|---|");
    for at in TABLE2_AT.iter().filter(|&&a| a <= games) {
        write!(head, " {at} |").unwrap();
        rule.push_str("---|");
    }
    writeln!(r, "{head}\n{rule}").unwrap();
    for (name, label, op) in [
        ("vs-self", "itself", OpponentKind::SelfPlay),
        ("vs-hc", "hand-coded", OpponentKind::Hc),
        ("vs-dp", "DP", OpponentKind::Dp),
    ] {
        let s = by(set, name);
        let paper = run::paper_table2(op).unwrap_or([0; 7]);
        let mut row = format!("| {label} |");
        for (i, (_, w)) in s.table2().iter().enumerate() {
            write!(row, " {w} / {} |", paper[i]).unwrap();
        }
        writeln!(r, "{row}").unwrap();
    }
    writeln!(
        r,
        "\n## The last 10,000 games of each run\n\nP(win) split by who kicked off (the team that concedes kicks off the next game); games until the win probability over 1,000 games first reaches 0.45.\n"
    )
    .unwrap();
    writeln!(
        r,
        "| run | P(win) | P(loss) | P(draw) | P(win), learner kicks off | P(win), opponent kicks off | steps/game | games to 0.45 | wall s |\n|---|---|---|---|---|---|---|---|---|"
    )
    .unwrap();
    for (v, s) in set {
        let tail: Vec<&Block> = s.blocks.iter().rev().take(100).collect();
        let sum = |f: fn(&Block) -> u64| tail.iter().map(|b| f(b)).sum::<u64>();
        let g = sum(|b| b.games as u64).max(1) as f64;
        let k = sum(|b| b.kickoffs as u64);
        let kw = sum(|b| b.kickoff_wins as u64);
        let w = sum(|b| b.wins as u64);
        let fmt = |x: Option<u64>| x.map(|g| g.to_string()).unwrap_or_else(|| "never".into());
        writeln!(
            r,
            "| {} | {:.3} | {:.3} | {:.3} | {:.3} | {:.3} | {:.1} | {} | {:.2} |",
            v.name,
            w as f64 / g,
            sum(|b| b.losses as u64) as f64 / g,
            sum(|b| b.draws as u64) as f64 / g,
            kw as f64 / k.max(1) as f64,
            (w - kw) as f64 / (g as u64 - k).max(1) as f64,
            sum(|b| b.steps) as f64 / g,
            fmt(games_to_reach(&s.blocks, 0.45)),
            s.wall.as_secs_f64()
        )
        .unwrap();
    }
    r.push_str("\nFigures: win_prob_by_opponent.png, cumulative_by_opponent.png, steps_by_opponent.png, relative_vs_absolute.png, tackle_05_vs_08.png; one folder per run.\n");
    r
}
