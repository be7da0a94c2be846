//! A Q-learning run of Desai (2015) on the host: its checkpoint format (`qtable.slq`, kind
//! `QTAB`), the metrics it keeps per 100 games, and the driver that plays it game after game
//! on [`soccerlab_core::train::grid_q::Trainer`], handing checkpoints to an [`Observer`]
//! (the CLI writes them to a run folder; the paper's set and benchmarks keep them in
//! memory). Resuming from a checkpoint gives bit-for-bit the same result as an
//! uninterrupted run.

use super::config::{OpponentKind, RunConfig};
use anyhow::{Result, anyhow};
use serde::{Deserialize, Serialize};
use soccerlab_core::policy::grid::{Bot, Dp};
use soccerlab_core::trace;
use soccerlab_core::train::grid_q::{GameResult, Opponent, Snapshot, Trainer};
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
    /// Counts one game.
    pub fn add(&mut self, result: GameResult, steps: u32, kicked_off: bool) {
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
    pub snapshot: Snapshot,
    /// Completed metric blocks.
    pub blocks: Vec<Block>,
    /// The block in progress.
    pub partial: Block,
}

impl QRun {
    /// Reads a run checkpoint and checks it ([`QRun::validate`]).
    pub fn load(path: &std::path::Path) -> Result<QRun> {
        let run: QRun = crate::checkpoint::load(path, KIND)?;
        run.validate()
            .map_err(|e| anyhow!("{} is corrupt: {e:#}", path.display()))?;
        Ok(run)
    }

    /// Checks what the checksum cannot: the configuration is valid, the table's columns are
    /// its learner's actions and its shape the encoding's states x actions, every value is
    /// finite, and the trainer state and the metric blocks agree with each other (games,
    /// steps within the step cap, results adding up, kick-off side 0 or 1).
    pub fn validate(&self) -> Result<()> {
        use anyhow::{Context, bail};
        let (rules, learner) = self
            .config
            .validate()
            .context("its configuration is not valid")?;
        if self.actions.is_empty() {
            bail!("its table has no actions");
        }
        if self.actions != learner.actions() {
            bail!(
                "its table's actions {:?} are not its configuration's {:?}",
                self.actions,
                learner.actions()
            );
        }
        let (states, actions) = learner.table_shape(&rules);
        let want = states as u64 * actions as u64;
        if self.values.len() as u64 != want {
            bail!(
                "its table has {} values, its encoding needs {states} states x {actions} actions = {want}",
                self.values.len()
            );
        }
        if let Some(i) = self.values.iter().position(|v| !v.is_finite()) {
            bail!("Q-value {i} is not finite ({})", self.values[i]);
        }
        let s = &self.snapshot;
        if s.kickoff > 1 {
            bail!("the side to kick off is {} (0 left or 1 right)", s.kickoff);
        }
        if s.games > self.config.games {
            bail!(
                "it has played {} games of a run of {}",
                s.games,
                self.config.games
            );
        }
        let cap = rules.step_cap as u64;
        if s.steps < s.games || s.steps > s.games.saturating_mul(cap) {
            bail!(
                "{} steps in {} games (each game lasts 1 to {cap} steps)",
                s.steps,
                s.games
            );
        }
        let mut games = 0u64;
        for b in self.blocks.iter().chain(std::iter::once(&self.partial)) {
            let results = b.wins as u64 + b.losses as u64 + b.draws as u64;
            if results != b.games as u64 || b.kickoff_wins > b.kickoffs || b.kickoffs > b.games {
                bail!("a metrics block's counts do not add up ({b:?})");
            }
            games += b.games as u64;
        }
        if games != s.games {
            bail!(
                "its metric blocks count {games} games, its trainer {}",
                s.games
            );
        }
        Ok(())
    }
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
    let snapshot: Snapshot = run.snapshot;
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
                snapshot: trainer.snapshot(),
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
        snapshot: snap,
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
        snapshot: Snapshot {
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
    train_in_memory_with_table(config, obs).map(|(s, _)| s)
}

/// [`train_in_memory`], also returning the finished run (its table and trainer state: what
/// `qtable.slq` holds).
pub fn train_in_memory_with_table(
    config: &RunConfig,
    obs: &mut dyn Observer,
) -> Result<(Summary, QRun)> {
    let (run, wall, games_here, steps_here) = drive(fresh(config)?, obs)?;
    let summary = Summary {
        table_digest: trace::digest_f32s(&run.values),
        config: run.config.clone(),
        blocks: run.blocks.clone(),
        wall,
        games_here,
        steps_here,
    };
    Ok((summary, run))
}
