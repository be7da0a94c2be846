//! The Q-learning experiment of Desai (2015): a tabular Q-learner (the left player) plays
//! game after game against an opponent and learns after every step.
//!
//! One [`Trainer`] owns the game, borrows the Q-table and holds every random stream
//! (exploration, and the opponent's own stream) derived from one seed, so a run is
//! reproducible bit for bit, and it can be stopped between games and resumed from a
//! [`Snapshot`]. The games of a run form one match: the conceding side kicks off the next
//! game and the environment's random stream runs on across games, as in GSS.

use crate::env::Env as _;
use crate::grid::{self, Config, ConfigError, Encoding, Side};
use crate::learn::q;
use crate::learn::schedule::{Epsilon, Tracker};
use crate::policy::{self, Policy, QTable, TableError};
use crate::rng::{Purpose, Rng};

/// The widest window of the relative encoding (its table grows with the square of it).
pub const MAX_WINDOW: u8 = 20;

/// Who the learner plays.
#[derive(Clone, Debug)]
pub enum Opponent<P> {
    /// Itself: both players act from and update the same table.
    SelfPlay,
    /// A fixed policy (the right player, seat 1), on its own stream.
    Fixed(P),
}

/// The learner's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Learner {
    /// State encoding.
    pub encoding: Encoding,
    /// alpha and gamma.
    pub params: q::Params,
    /// Exploration schedule.
    pub epsilon: Epsilon,
    /// Env action index of each table column (the paper: E, S, W, N).
    pub actions: [u32; 9],
    /// How many of `actions` are used.
    pub action_count: u8,
}

impl Learner {
    /// The paper's learner: relative states, alpha 0.05, gamma 0.3, its epsilon schedule,
    /// actions E, S, W, N.
    pub const PAPER: Learner = Learner {
        encoding: Encoding::RELATIVE,
        params: q::Params::PAPER,
        epsilon: Epsilon::PAPER,
        actions: [1, 2, 3, 4, 0, 0, 0, 0, 0],
        action_count: 4,
    };

    /// The table's actions.
    pub fn actions(&self) -> &[u32] {
        &self.actions[..self.action_count as usize]
    }

    /// Q-table size for a field: (states, actions).
    pub fn table_shape(&self, cfg: &Config) -> (u32, u32) {
        (
            self.encoding.states(cfg.rows, cfg.cols),
            self.action_count as u32,
        )
    }

    /// Checks the learner against the rules it will play: a 1-v-1 game, at least one and at
    /// most nine table columns, each an action of the rules, the Q-learning parameters and
    /// the exploration schedule valid (the checks every host runs before a run starts).
    pub fn validate(&self, cfg: &Config) -> Result<(), TrainerError> {
        cfg.validate().map_err(TrainerError::Config)?;
        if cfg.team_size != 1 {
            return Err(TrainerError::NotOneVersusOne);
        }
        if self.action_count == 0 || self.action_count as usize > self.actions.len() {
            return Err(TrainerError::NoActions);
        }
        if let Some(&a) = self.actions().iter().find(|&&a| a >= cfg.action_count()) {
            return Err(TrainerError::Action(a));
        }
        if let Some(k) =
            (1..self.actions().len()).find(|&i| self.actions()[..i].contains(&self.actions()[i]))
        {
            return Err(TrainerError::DuplicateAction(self.actions()[k]));
        }
        self.params.validate().map_err(TrainerError::Params)?;
        self.epsilon.validate().map_err(TrainerError::Schedule)?;
        if let Encoding::Relative { window } = self.encoding
            && !(1..=MAX_WINDOW).contains(&window)
        {
            return Err(TrainerError::Window);
        }
        Ok(())
    }
}

/// How a game ended for the learner.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GameResult {
    /// The learner scored.
    Win,
    /// The opponent scored.
    Loss,
    /// The step cap was reached.
    Draw,
}

/// One finished game.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GameRecord {
    /// How it ended.
    pub result: GameResult,
    /// Steps played.
    pub steps: u32,
    /// Epsilon at the end of the game.
    pub epsilon: f32,
    /// Sum of the learner's rewards.
    pub reward: f32,
    /// The learner's team kicked off this game.
    pub kicked_off: bool,
}

/// Why a trainer could not be made.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TrainerError {
    /// The rules are invalid.
    Config(ConfigError),
    /// The tabular experiment is 1 v 1.
    NotOneVersusOne,
    /// The table storage has the wrong size.
    Table(TableError),
    /// A learner action is not an action of the rules.
    Action(u32),
    /// A learner action appears twice among the table's columns.
    DuplicateAction(u32),
    /// The learner has no actions (or more columns than it can hold).
    NoActions,
    /// Alpha or gamma out of range.
    Params(q::ParamsError),
    /// A bad exploration schedule.
    Schedule(crate::learn::schedule::ScheduleError),
    /// A relative encoding's window outside `1..=MAX_WINDOW`.
    Window,
    /// A snapshot that cannot belong to this run (an all-zero RNG state, a kick-off side
    /// other than 0 or 1).
    Snapshot,
}

impl core::fmt::Display for TrainerError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            TrainerError::Config(e) => e.fmt(f),
            TrainerError::NotOneVersusOne => {
                f.write_str("the tabular Q-learning experiment is 1 v 1 (team size 1)")
            }
            TrainerError::Table(e) => e.fmt(f),
            TrainerError::Action(a) => {
                write!(f, "learner action {a} is not an action of the rules")
            }
            TrainerError::DuplicateAction(a) => {
                write!(f, "learner action {a} is listed twice")
            }
            TrainerError::NoActions => f.write_str("the learner needs 1 to 9 actions"),
            TrainerError::Params(e) => e.fmt(f),
            TrainerError::Schedule(e) => e.fmt(f),
            TrainerError::Window => write!(
                f,
                "the relative encoding's window must be in 1..={MAX_WINDOW}"
            ),
            TrainerError::Snapshot => f.write_str(
                "the snapshot cannot belong to this run (an all-zero RNG state or a kick-off side other than 0 or 1)",
            ),
        }
    }
}

/// Everything besides the Q-table needed to resume a run between games.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Snapshot {
    /// Games played.
    pub games: u64,
    /// Steps played (drives the epsilon schedule).
    pub steps: u64,
    /// Exploration RNG state.
    pub explore: [u64; 4],
    /// The opponent policy's RNG state (its stream's state when it draws nothing).
    pub opponent: [u64; 4],
    /// Environment RNG state.
    pub env: [u64; 4],
    /// Match score, left and right.
    pub score: [u16; 2],
    /// Side to kick off next (0 left, 1 right).
    pub kickoff: u8,
}

/// A running experiment.
#[derive(Debug)]
pub struct Trainer<'t, P> {
    game: grid::Env,
    table: QTable<'t>,
    opponent: Opponent<P>,
    learner: Learner,
    eps: Tracker,
    explore: Rng,
    /// The opponent's stream as handed to it (policies that draw nothing keep no stream, so
    /// the snapshot stores this one for them).
    opp_stream: Rng,
    games: u64,
}

impl<'t, P: Policy<grid::Env>> Trainer<'t, P> {
    /// A fresh run: `values` must hold `learner.table_shape(cfg)` values (their content is
    /// the starting table, usually zeros). The opponent plays seat 1 on the stream
    /// `policy::stream(seed, 0)`.
    pub fn new(
        cfg: Config,
        learner: Learner,
        mut opponent: Opponent<P>,
        values: &'t mut [f32],
        seed: u64,
    ) -> Result<Self, TrainerError> {
        learner.validate(&cfg)?;
        let (states, actions) = learner.table_shape(&cfg);
        let table = QTable::new(values, states, actions).map_err(TrainerError::Table)?;
        let mut game = grid::Env::new(cfg).map_err(TrainerError::Config)?;
        game.reset(seed);
        // Worker 0 of the run's seed: the stream the opponent has drawn from since the
        // first version of this trainer (the fixtures pin it).
        let opp_stream = policy::stream(seed, 0);
        if let Opponent::Fixed(p) = &mut opponent {
            p.reset(opp_stream.clone());
        }
        Ok(Trainer {
            game,
            table,
            opponent,
            learner,
            eps: Tracker::new(learner.epsilon),
            explore: Rng::stream(seed, 0, Purpose::EXPLORE),
            opp_stream,
            games: 0,
        })
    }

    /// Continues a run from a snapshot (taken from a trainer with the same settings), in
    /// time independent of the run's length.
    pub fn resume(&mut self, snap: &Snapshot) -> Result<(), TrainerError> {
        let bad = TrainerError::Snapshot;
        let kickoff = match snap.kickoff {
            0 => Side::Left,
            1 => Side::Right,
            _ => return Err(bad),
        };
        let explore = Rng::from_state(snap.explore).ok_or(bad)?;
        let opponent = Rng::from_state(snap.opponent).ok_or(bad)?;
        let env_rng = Rng::from_state(snap.env).ok_or(bad)?;
        self.games = snap.games;
        self.eps = Tracker::at_step(self.learner.epsilon, snap.steps);
        self.explore = explore;
        self.opp_stream = opponent.clone();
        if let Opponent::Fixed(p) = &mut self.opponent {
            p.reset(opponent);
        }
        self.game.restore_match(env_rng, snap.score, kickoff);
        Ok(())
    }

    /// The state to save between games.
    pub fn snapshot(&self) -> Snapshot {
        let opponent = match &self.opponent {
            Opponent::Fixed(p) => p.rng().unwrap_or(&self.opp_stream).state(),
            Opponent::SelfPlay => self.opp_stream.state(),
        };
        Snapshot {
            games: self.games,
            steps: self.eps.steps(),
            explore: self.explore.state(),
            opponent,
            env: self.game.rng_state(),
            score: self.game.score(),
            kickoff: self.game.kickoff().index() as u8,
        }
    }

    /// The Q-table.
    pub fn table(&self) -> &QTable<'t> {
        &self.table
    }

    /// Games played so far.
    pub fn games(&self) -> u64 {
        self.games
    }

    /// Current epsilon.
    pub fn epsilon(&self) -> f32 {
        self.eps.epsilon()
    }

    /// The game (for rendering).
    pub fn game(&self) -> &grid::Env {
        &self.game
    }

    /// Plays and learns from one game.
    pub fn play_game(&mut self) -> GameRecord {
        self.game.next_game();
        let kicked_off = self.game.kickoff() == Side::Left;
        let enc = self.learner.encoding;
        let p = self.learner.params;
        let mut rewards = [0.0f32; 2];
        let mut total = 0.0f32;
        let mut s_left = enc.encode(&self.game, 0);
        let mut s_right = enc.encode(&self.game, 1);
        let self_play = matches!(self.opponent, Opponent::SelfPlay);
        loop {
            let eps = self.eps.epsilon();
            let a_left = self.table.epsilon_greedy(s_left, eps, &mut self.explore);
            let (a_right, right_action) = match &mut self.opponent {
                Opponent::SelfPlay => {
                    let a = self.table.epsilon_greedy(s_right, eps, &mut self.explore);
                    (a, self.learner.actions[a as usize])
                }
                Opponent::Fixed(agent) => (0, agent.act(&self.game, 1)),
            };
            let actions = [self.learner.actions[a_left as usize], right_action];
            // Actions were validated against the rules in `new`, and the game is not over.
            let status = match self.game.step(&actions, &mut rewards) {
                Ok(s) => s,
                Err(_) => {
                    break GameRecord {
                        result: GameResult::Draw,
                        steps: self.game.steps(),
                        epsilon: eps,
                        reward: total,
                        kicked_off,
                    };
                }
            };
            total += rewards[0];
            let (next_left, next_right) = if status.terminated {
                (None, None)
            } else {
                (
                    Some(enc.encode(&self.game, 0)),
                    Some(enc.encode(&self.game, 1)),
                )
            };
            q::update(&mut self.table, p, s_left, a_left, rewards[0], next_left);
            if self_play {
                q::update(&mut self.table, p, s_right, a_right, rewards[1], next_right);
            }
            self.eps.tick();
            if status.done() {
                self.games += 1;
                let result = if status.truncated {
                    GameResult::Draw
                } else if self.game.kickoff() == Side::Right {
                    // The side that conceded kicks off the next game.
                    GameResult::Win
                } else {
                    GameResult::Loss
                };
                break GameRecord {
                    result,
                    steps: self.game.steps(),
                    epsilon: self.eps.epsilon(),
                    reward: total,
                    kicked_off,
                };
            }
            s_left = next_left.unwrap_or(0);
            s_right = next_right.unwrap_or(0);
        }
    }
}
