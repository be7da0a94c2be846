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
//! gives bit-for-bit the same result as an uninterrupted run.

use super::config::{OpponentKind, RunConfig};
use crate::plot::{Chart, Series};
use anyhow::{Context, Result, anyhow, bail};
use serde::{Deserialize, Serialize};
use soccerlab_core::policy::grid::{Bot, Dp};
use soccerlab_core::trace;
use soccerlab_core::train::grid_q::{GameResult, Opponent, Snapshot, Trainer};
use std::fmt::Write as _;
use std::path::Path;
use std::time::{Duration, Instant};

/// Kind tag of Q-learning run checkpoints.
pub const KIND: [u8; 4] = *b"QTAB";
/// Games per metrics row.
pub const BLOCK: u64 = 100;
/// The paper's Table 2 checkpoints (cumulative games).
pub const TABLE2_AT: [u64; 7] = [1_000, 2_500, 5_000, 10_000, 25_000, 50_000, 100_000];

/// Table 2 of Desai (2015): cumulative games won at [`TABLE2_AT`].
pub fn paper_table2(op: OpponentKind) -> Option<[u64; 7]> {
    match op {
        OpponentKind::SelfPlay => Some([453, 1_196, 2_448, 4_949, 12_450, 24_950, 49_950]),
        OpponentKind::Hc => Some([334, 1_002, 2_205, 4_682, 12_200, 24_730, 49_770]),
        OpponentKind::Dp => Some([209, 762, 1_879, 4_307, 11_790, 24_290, 49_290]),
        OpponentKind::Random => None,
    }
}

/// Results of one block of games.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Block {
    /// Games played when the block closed.
    pub games_end: u64,
    /// Games in the block.
    pub games: u32,
    /// Wins.
    pub wins: u32,
    /// Losses.
    pub losses: u32,
    /// Draws.
    pub draws: u32,
    /// Steps summed over the block's games.
    pub steps: u64,
    /// Epsilon when the block closed.
    pub epsilon: f32,
    /// Games the learner kicked off.
    pub kickoffs: u32,
    /// ... and won.
    pub kickoff_wins: u32,
}

impl Block {
    fn add(&mut self, result: GameResult, steps: u32, kicked_off: bool) {
        self.games += 1;
        if kicked_off {
            self.kickoffs += 1;
            self.kickoff_wins += (result == GameResult::Win) as u32;
        }
        self.steps += steps as u64;
        match result {
            GameResult::Win => self.wins += 1,
            GameResult::Loss => self.losses += 1,
            GameResult::Draw => self.draws += 1,
        }
    }

    /// Mean steps per game.
    pub fn mean_steps(&self) -> f64 {
        if self.games == 0 {
            0.0
        } else {
            self.steps as f64 / self.games as f64
        }
    }

    /// Wins / games.
    pub fn win_prob(&self) -> f64 {
        if self.games == 0 {
            0.0
        } else {
            self.wins as f64 / self.games as f64
        }
    }
}

/// The trainer's snapshot in serialisable form.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SnapshotFile {
    games: u64,
    steps: u64,
    explore: [u64; 4],
    opponent: [u64; 4],
    env: [u64; 4],
    score: [u16; 2],
    kickoff: u8,
}

impl From<Snapshot> for SnapshotFile {
    fn from(s: Snapshot) -> Self {
        SnapshotFile {
            games: s.games,
            steps: s.steps,
            explore: s.explore,
            opponent: s.opponent,
            env: s.env,
            score: s.score,
            kickoff: s.kickoff,
        }
    }
}

impl From<SnapshotFile> for Snapshot {
    fn from(s: SnapshotFile) -> Self {
        Snapshot {
            games: s.games,
            steps: s.steps,
            explore: s.explore,
            opponent: s.opponent,
            env: s.env,
            score: s.score,
            kickoff: s.kickoff,
        }
    }
}

/// The checkpoint of a run (`qtable.slq`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct QRun {
    /// The run's configuration.
    pub config: RunConfig,
    /// Env action index per table column.
    pub actions: Vec<u32>,
    /// Q-values, states x actions.
    pub values: Vec<f32>,
    /// Trainer state between games.
    pub snapshot: SnapshotFile,
    /// Completed metric blocks.
    pub blocks: Vec<Block>,
    /// The block in progress.
    pub partial: Block,
}

/// What a finished run reports.
#[derive(Clone, Debug)]
pub struct Summary {
    /// The configuration.
    pub config: RunConfig,
    /// Metric blocks.
    pub blocks: Vec<Block>,
    /// FNV-1a digest of the final Q-table.
    pub table_digest: u64,
    /// Wall time of the games played in this process.
    pub wall: Duration,
    /// Games played in this process.
    pub games_here: u64,
    /// Environment steps played in this process.
    pub steps_here: u64,
}

impl Summary {
    /// Cumulative wins at each Table 2 checkpoint reached.
    pub fn table2(&self) -> Vec<(u64, u64)> {
        TABLE2_AT
            .iter()
            .filter_map(|&at| {
                let (mut wins, mut games) = (0u64, 0u64);
                for b in &self.blocks {
                    if games >= at {
                        break;
                    }
                    wins += b.wins as u64;
                    games = b.games_end;
                }
                (games == at).then_some((at, wins))
            })
            .collect()
    }
}

/// Storage an opponent borrows.
pub struct OpponentStore {
    kind: OpponentKind,
    dp_policy: Vec<u8>,
}

impl OpponentStore {
    /// Prepares the opponent (solves the DP agent for these rules when needed).
    pub fn new(kind: OpponentKind, rules: &soccerlab_core::grid::Config) -> Result<Self> {
        let dp_policy = if kind == OpponentKind::Dp {
            super::solve::solve(rules)?.policy
        } else {
            vec![]
        };
        Ok(OpponentStore { kind, dp_policy })
    }

    /// The core opponent.
    pub fn opponent(&self) -> Opponent<Bot<'_>> {
        match self.kind {
            OpponentKind::SelfPlay => Opponent::SelfPlay,
            OpponentKind::Hc => Opponent::Fixed(Bot::HandCoded),
            OpponentKind::Random => Opponent::Fixed(Bot::random()),
            OpponentKind::Dp => Opponent::Fixed(Bot::Dp(Dp(&self.dp_policy))),
        }
    }
}

/// Hooks a driver calls while it trains.
pub trait Observer {
    /// Called after every game with the total games played.
    fn game(&mut self, _games: u64) {}
    /// Called when a checkpoint is due; return an error to stop.
    fn checkpoint(&mut self, _run: &QRun) -> Result<()> {
        Ok(())
    }
}

/// Ignores everything.
pub struct Silent;
impl Observer for Silent {}

/// Plays a run from `start` (a fresh or resumed checkpoint) until `config.games` games.
pub fn drive(mut run: QRun, obs: &mut dyn Observer) -> Result<(QRun, Duration, u64, u64)> {
    let (rules, learner) = run.config.validate()?;
    let opp = OpponentStore::new(run.config.opponent, &rules)?;
    let target = run.config.games;
    let every = run.config.checkpoint_every;
    let snapshot: Snapshot = run.snapshot.into();
    let mut values = std::mem::take(&mut run.values);
    let resumed = snapshot.games > 0;
    let mut trainer = Trainer::new(rules, learner, opp.opponent(), &mut values, run.config.seed)
        .map_err(|e| anyhow!("{e}"))?;
    if resumed {
        trainer.resume(&snapshot).map_err(|e| anyhow!("{e}"))?;
    }
    let start_games = trainer.games();
    let start_steps = snapshot.steps;
    let t0 = Instant::now();
    let mut blocks = std::mem::take(&mut run.blocks);
    let mut partial = run.partial;
    while trainer.games() < target {
        let g = trainer.play_game();
        partial.add(g.result, g.steps, g.kicked_off);
        let games = trainer.games();
        if games % BLOCK == 0 || games == target {
            partial.games_end = games;
            partial.epsilon = trainer.epsilon();
            blocks.push(partial);
            partial = Block::default();
        }
        obs.game(games);
        if games % every == 0 && games < target {
            let cp = QRun {
                config: run.config.clone(),
                actions: learner.actions().to_vec(),
                values: trainer.table().values().to_vec(),
                snapshot: trainer.snapshot().into(),
                blocks: blocks.clone(),
                partial,
            };
            obs.checkpoint(&cp)?;
        }
    }
    let wall = t0.elapsed();
    let games_here = trainer.games() - start_games;
    let steps_here = trainer.snapshot().steps - start_steps;
    let snap = trainer.snapshot();
    let done = QRun {
        config: run.config,
        actions: learner.actions().to_vec(),
        values,
        snapshot: snap.into(),
        blocks,
        partial,
    };
    Ok((done, wall, games_here, steps_here))
}

/// A fresh run's starting checkpoint (zero table).
pub fn fresh(config: &RunConfig) -> Result<QRun> {
    let (rules, learner) = config.validate()?;
    let (s, a) = learner.table_shape(&rules);
    Ok(QRun {
        config: config.clone(),
        actions: learner.actions().to_vec(),
        values: vec![0.0; s as usize * a as usize],
        snapshot: SnapshotFile {
            games: 0,
            steps: 0,
            explore: [0; 4],
            opponent: [0; 4],
            env: [0; 4],
            score: [0; 2],
            kickoff: 0,
        },
        blocks: vec![],
        partial: Block::default(),
    })
}

/// Trains in memory, without files (the paper's experiment set and benchmarks use it).
pub fn train_in_memory(config: &RunConfig, obs: &mut dyn Observer) -> Result<Summary> {
    let (run, wall, games_here, steps_here) = drive(fresh(config)?, obs)?;
    Ok(Summary {
        table_digest: trace::digest_f32s(&run.values),
        config: run.config,
        blocks: run.blocks,
        wall,
        games_here,
        steps_here,
    })
}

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
        crate::checkpoint::save(&self.dir.join("qtable.slq"), KIND, run)?;
        write_metrics(self.dir, &run.blocks)
    }
}

/// Trains into a run folder. Validates everything before touching a file.
pub fn train_to_folder(
    config: &RunConfig,
    dir: &Path,
    resume: bool,
    force: bool,
    progress: bool,
) -> Result<Summary> {
    config.validate()?;
    let ckpt = dir.join("qtable.slq");
    let start = if resume {
        if !ckpt.exists() {
            bail!("cannot resume: {} has no checkpoint", dir.display());
        }
        let run: QRun = crate::checkpoint::load(&ckpt, KIND)?;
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
        fresh(config)?
    };
    crate::fsutil::prepare_run_dir(dir, resume, force)?;
    let json = serde_json::to_string_pretty(config).context("encoding the configuration")?;
    crate::fsutil::write_text(&dir.join("config.json"), &(json + "\n"))?;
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
    let (run, wall, games_here, steps_here) = drive(start, &mut obs)?;
    if let Some(b) = &obs.bar {
        b.finish_and_clear();
    }
    crate::checkpoint::save(&ckpt, KIND, &run)?;
    let summary = Summary {
        table_digest: trace::digest_f32s(&run.values),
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
        "games,wins,losses,draws,mean_steps,win_prob,cum_wins,cum_losses,cum_draws,epsilon\n",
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
    crate::fsutil::write_text(&dir.join("metrics.csv"), &s)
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
    let paper = paper_table2(c);
    let mut csv = String::from("games,wins,paper_wins\n");
    for (i, (at, w)) in t2.iter().enumerate() {
        let p = paper.map(|p| p[i].to_string()).unwrap_or_default();
        writeln!(csv, "{at},{w},{p}").unwrap();
    }
    crate::fsutil::write_text(&dir.join("table2.csv"), &csv)?;
    crate::fsutil::write_text(&dir.join("report.md"), &report(s))?;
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
    let paper = paper_table2(c.opponent);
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
