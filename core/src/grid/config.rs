//! Grid Soccer configuration: field, teams, actions, ownership rules, rewards, presets.

use super::rules::Cell;
use core::fmt;

/// Largest field side, in cells.
pub const MAX_SIDE: u8 = 100;
/// Most players per team (GSS `MaxPlayers`).
pub const MAX_TEAM: u8 = 11;

/// Which moves exist besides Hold.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MoveSet {
    /// Hold, E, S, W, N: what every shipped GSS agent plays (`MoveKings = false`).
    Compass,
    /// Hold and all eight king moves (GSS's full set).
    Kings,
}

impl MoveSet {
    /// Number of move actions including Hold (5 or 9).
    pub const fn count(self) -> u32 {
        match self {
            MoveSet::Compass => 5,
            MoveSet::Kings => 9,
        }
    }
}

/// How ball ownership changes hands in a contest.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Ownership {
    /// The simulator's lottery (`SoccerSimulator.cs`): the owner weighs `owner_weight`, each
    /// challenger `challenger_weight`; a mover bumping into a staying player hands it the ball.
    Lottery {
        /// GSS: 4.
        owner_weight: u8,
        /// GSS: 1.
        challenger_weight: u8,
        /// GSS: false. When true, an owner whose move is clamped to its own cell by the
        /// touch-line counts as holding, so it can be tackled; in GSS it cannot (a quirk).
        wall_push_is_hold: bool,
    },
    /// Desai (2015): every contest for the ball (a challenger into a holding owner, a bump,
    /// both stepping into one cell) changes possession with probability `p_steal`. The
    /// touch-line push counts as holding (the learner has no Hold action, so otherwise it
    /// could never be tackled against a wall).
    Tackle {
        /// 0.5 in the paper's main runs, 0.8 in its second experiment.
        p_steal: f32,
    },
}

/// Per-event rewards, one value per term of the paper's Table 1 (Desai 2015).
///
/// Terms apply to each agent separately. "While owning" terms use ownership at the start of
/// the step; the chase terms apply while an opponent owns the ball.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rewards {
    /// The agent's team scored.
    pub goal: f32,
    /// The other team scored (not in the paper's table; 0 in its strategies).
    pub concede: f32,
    /// While owning: the move tried to leave the field (clamped by the touch-line).
    pub out_of_field: f32,
    /// While owning: any other action.
    pub inside_field: f32,
    /// Every step the agent did not own the ball at the start.
    pub not_owning: f32,
    /// While an opponent owns: the Manhattan distance to it shrank.
    pub closer: f32,
    /// While an opponent owns: the distance did not shrink.
    pub away: f32,
    /// Won the ball from an opponent coming from its front, top or bottom.
    pub tackle_front: f32,
    /// Won the ball from an opponent coming from behind it.
    pub tackle_behind: f32,
    /// Won the ball from an opponent (any direction).
    pub steal: f32,
    /// Lost the ball to an opponent.
    pub lose: f32,
}

impl Rewards {
    /// All terms zero.
    pub const ZERO: Rewards = Rewards {
        goal: 0.0,
        concede: 0.0,
        out_of_field: 0.0,
        inside_field: 0.0,
        not_owning: 0.0,
        closer: 0.0,
        away: 0.0,
        tackle_front: 0.0,
        tackle_behind: 0.0,
        steal: 0.0,
        lose: 0.0,
    };
    /// +1 for a goal, -1 for conceding: the plain zero-sum game.
    pub const SPARSE: Rewards = Rewards {
        goal: 1.0,
        concede: -1.0,
        ..Rewards::ZERO
    };
    /// Reward strategy 1 of the paper.
    pub const STRATEGY_1: Rewards = Rewards {
        goal: 100.0,
        out_of_field: -1.0,
        not_owning: -1.0,
        closer: 0.1,
        tackle_front: 0.2,
        tackle_behind: -1.0,
        steal: 0.2,
        lose: -2.0,
        ..Rewards::ZERO
    };
    /// Reward strategy 2 of the paper.
    pub const STRATEGY_2: Rewards = Rewards {
        goal: 5.0,
        out_of_field: -0.01,
        inside_field: -0.01,
        closer: 0.005,
        away: -0.01,
        lose: -0.02,
        ..Rewards::ZERO
    };
    /// Reward strategy 3 of the paper, its final choice.
    pub const STRATEGY_3: Rewards = Rewards {
        goal: 100.0,
        out_of_field: -1.0,
        closer: 0.1,
        away: -1.0,
        lose: -1.0,
        ..Rewards::ZERO
    };

    /// The paper's strategy `n` (1, 2 or 3).
    pub const fn strategy(n: u8) -> Option<Rewards> {
        match n {
            1 => Some(Rewards::STRATEGY_1),
            2 => Some(Rewards::STRATEGY_2),
            3 => Some(Rewards::STRATEGY_3),
            _ => None,
        }
    }
}

/// The home cells of a team: where its players stand at every kick-off, in the team's own
/// frame (the right team's are rotated), by uniform number (`reference/grid-soccer.md` §1).
///
/// GSS starts every player on a default cell and lets each client send `(home r c)` before
/// kick-off: a home off the field, or already taken by a player who sent one, is refused
/// (`could-not-set-home`: the player keeps his cell); a home held by a player who sent none
/// makes the two swap. [`Homes::resolve`] applies exactly that, in uniform-number order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Homes {
    /// GSS's defaults, with no `home` command: uniform number `u` on column
    /// `(u − 1) / rows + 1`, row `u mod rows` — except that GSS puts `u = rows` on row 0, off
    /// the field, where here it stands on row `rows` (the row-0 fix).
    Gss,
    /// The hand-coded client's homes: (2, 2), (rows − 1, 2), (rows / 2 + 1, 4) for uniform
    /// numbers 1–3 (`HandCodedClient.cs`); the rest keep GSS's defaults.
    HandCoded,
    /// GSS's random client's homes: (2, 2), (4, 2), (3, 3) for uniform numbers 1–3.
    RandomClient,
    /// Explicit homes by uniform number (`cells[u − 1]`, own frame; the first `team_size`
    /// are used), each sent as a `home` command.
    Cells([Cell; MAX_TEAM as usize]),
}

impl Homes {
    /// The named home sets (every variant but [`Homes::Cells`]), for help texts.
    pub const NAMES: [&'static str; 3] = ["gss", "hc", "random"];

    /// `gss`, `hc` (the hand-coded client's), `random` (the random client's), or `cells`.
    pub const fn name(&self) -> &'static str {
        match self {
            Homes::Gss => "gss",
            Homes::HandCoded => "hc",
            Homes::RandomClient => "random",
            Homes::Cells(_) => "cells",
        }
    }

    /// The named home set of a name in [`Homes::NAMES`].
    pub fn from_name(name: &str) -> Option<Homes> {
        [Homes::Gss, Homes::HandCoded, Homes::RandomClient]
            .into_iter()
            .find(|h| h.name() == name)
    }

    /// The home a team's player `unum` (1-based) asks for, if any.
    const fn requested(&self, unum: usize, rows: i8) -> Option<Cell> {
        match self {
            Homes::Gss => None,
            Homes::HandCoded => match unum {
                1 => Some(Cell::new(2, 2)),
                2 => Some(Cell::new(rows - 1, 2)),
                3 => Some(Cell::new(rows / 2 + 1, 4)),
                _ => None,
            },
            Homes::RandomClient => match unum {
                1 => Some(Cell::new(2, 2)),
                2 => Some(Cell::new(4, 2)),
                3 => Some(Cell::new(3, 3)),
                _ => None,
            },
            Homes::Cells(c) => Some(c[unum - 1]),
        }
    }

    /// GSS's default cell of uniform number `unum` (1-based), with the row-0 fix.
    pub const fn default_cell(unum: usize, rows: u8) -> Cell {
        let k = unum as i32 - 1;
        let rows = rows as i32;
        Cell::new((k % rows) as i8 + 1, (k / rows) as i8 + 1)
    }

    /// The cells of a team of `team_size` on a `rows x cols` field (own frame), GSS's
    /// `home` protocol applied in uniform-number order (type docs). Returns the number of
    /// requests refused.
    pub fn resolve(&self, team_size: u8, rows: u8, cols: u8, out: &mut [Cell]) -> u8 {
        let n = (team_size as usize).min(out.len());
        for (i, c) in out[..n].iter_mut().enumerate() {
            *c = Homes::default_cell(i + 1, rows);
        }
        let mut explicit = [false; MAX_TEAM as usize];
        let mut refused = 0u8;
        for u in 1..=n {
            let Some(h) = self.requested(u, rows as i8) else {
                continue;
            };
            let on_field = h.row >= 1 && h.row <= rows as i8 && h.col >= 1 && h.col <= cols as i8;
            let holder = out[..n].iter().position(|&c| c == h);
            match holder {
                _ if !on_field => refused += 1,
                Some(v) if v + 1 == u => explicit[u - 1] = true,
                Some(v) if explicit[v] => refused += 1,
                Some(v) => {
                    out[v] = out[u - 1];
                    out[u - 1] = h;
                    explicit[u - 1] = true;
                }
                None => {
                    out[u - 1] = h;
                    explicit[u - 1] = true;
                }
            }
        }
        refused
    }
}

/// Who kicks off each episode ([`crate::Env::reset`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kickoff {
    /// The left team kicks off every episode.
    Left,
    /// The team that conceded the last goal kicks off the next episode, across resets, as
    /// in GSS and Desai (2015)'s runs (a draw keeps the same kicker; the first episode, the
    /// left team). An episode's start then depends on the previous episode too.
    Conceding,
    /// A fair coin, drawn from the episode's seed.
    Random,
}

impl Kickoff {
    /// Every rule's name, for help texts.
    pub const NAMES: [&'static str; 3] = ["left", "conceding", "random"];

    /// `left`, `conceding`, `random`.
    pub const fn name(self) -> &'static str {
        match self {
            Kickoff::Left => "left",
            Kickoff::Conceding => "conceding",
            Kickoff::Random => "random",
        }
    }

    /// The rule of a name ([`Kickoff::name`]).
    pub fn from_name(name: &str) -> Option<Kickoff> {
        [Kickoff::Left, Kickoff::Conceding, Kickoff::Random]
            .into_iter()
            .find(|k| k.name() == name)
    }
}

/// A complete Grid Soccer rule set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Config {
    /// Field rows (GSS `NumRows`, default 6).
    pub rows: u8,
    /// Field columns (GSS `NumCols`, default 8).
    pub cols: u8,
    /// Goal width in rows (GSS `GoalWidth`, default 2).
    pub goal_width: u8,
    /// Players per team.
    pub team_size: u8,
    /// Available moves.
    pub moves: MoveSet,
    /// Whether passes exist (only meaningful with two or more players per team).
    pub passes: bool,
    /// Chebyshev pass distance (GSS `PassableDistance`, default 5; 0 = unlimited).
    pub pass_distance: u8,
    /// Ownership rule.
    pub ownership: Ownership,
    /// Steps after which a game is cut as a draw (truncation).
    pub step_cap: u32,
    /// Reward terms.
    pub rewards: Rewards,
    /// Home cells of the left and the right team (each in its own frame).
    pub homes: [Homes; 2],
    /// Who kicks off each episode.
    pub kickoff: Kickoff,
}

/// The named presets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Preset {
    /// The Grid Soccer Simulator's exact rules.
    Gss,
    /// Desai (2015), 1 v 1, tackle probability 0.5.
    Paper,
}

impl Preset {
    /// Every preset's name, for help texts and errors.
    pub const NAMES: [&'static str; 2] = ["gss", "paper"];

    /// Looks a preset up by name.
    pub fn from_name(name: &str) -> Result<Preset, ConfigError> {
        match name {
            "gss" => Ok(Preset::Gss),
            "paper" => Ok(Preset::Paper),
            _ => Err(ConfigError::UnknownPreset),
        }
    }

    /// The preset's name.
    pub const fn name(self) -> &'static str {
        match self {
            Preset::Gss => "gss",
            Preset::Paper => "paper",
        }
    }
}

/// The default step cap: 1,000 steps. GSS has no per-game limit (its trainer's patience is
/// 70 cycles); the paper names none. 1,000 is far above any game a competent agent plays on
/// 6 x 8 (tens of steps) and bounds the games of two passive players.
pub const DEFAULT_STEP_CAP: u32 = 1_000;

impl Config {
    /// The configuration of a preset.
    ///
    /// ```
    /// use soccerlab_core::grid::{Config, Preset};
    /// let c = Config::preset(Preset::Paper);
    /// assert_eq!((c.rows, c.cols, c.goal_width, c.team_size), (6, 8, 2, 1));
    /// assert!(c.validate().is_ok());
    /// ```
    pub const fn preset(p: Preset) -> Config {
        match p {
            Preset::Gss => Config {
                rows: 6,
                cols: 8,
                goal_width: 2,
                team_size: 1,
                moves: MoveSet::Compass,
                passes: true,
                pass_distance: 5,
                ownership: Ownership::Lottery {
                    owner_weight: 4,
                    challenger_weight: 1,
                    wall_push_is_hold: false,
                },
                step_cap: DEFAULT_STEP_CAP,
                rewards: Rewards::SPARSE,
                homes: [Homes::Gss; 2],
                kickoff: Kickoff::Left,
            },
            Preset::Paper => Config {
                rows: 6,
                cols: 8,
                goal_width: 2,
                team_size: 1,
                moves: MoveSet::Compass,
                passes: false,
                pass_distance: 0,
                ownership: Ownership::Tackle { p_steal: 0.5 },
                step_cap: DEFAULT_STEP_CAP,
                rewards: Rewards::STRATEGY_3,
                // Desai (2015) ran GSS's clients, which send the hand-coded set-up.
                homes: [Homes::HandCoded; 2],
                kickoff: Kickoff::Left,
            },
        }
    }

    /// Looks a preset up by name.
    pub fn from_preset_name(name: &str) -> Result<Config, ConfigError> {
        Preset::from_name(name).map(Config::preset)
    }

    /// Checks that the rules describe a playable field.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.rows < 2 || self.rows > MAX_SIDE || self.cols < 2 || self.cols > MAX_SIDE {
            return Err(ConfigError::FieldSize {
                rows: self.rows,
                cols: self.cols,
            });
        }
        if self.goal_width == 0 || self.goal_width > self.rows {
            return Err(ConfigError::GoalWidth {
                goal_width: self.goal_width,
                rows: self.rows,
            });
        }
        if self.team_size == 0 || self.team_size > MAX_TEAM {
            return Err(ConfigError::TeamSize {
                team_size: self.team_size,
            });
        }
        // GSS's default homes fill the columns of each half from the goal line.
        let half = (self.cols as u32) / 2;
        if (self.team_size as u32) > half * self.rows as u32 {
            return Err(ConfigError::TooManyPlayers {
                team_size: self.team_size,
                rows: self.rows,
                cols: self.cols,
            });
        }
        if self.step_cap == 0 {
            return Err(ConfigError::StepCap);
        }
        for homes in &self.homes {
            if let Homes::Cells(cells) = homes {
                let n = self.team_size as usize;
                let off = |c: &Cell| {
                    c.row < 1 || c.row > self.rows as i8 || c.col < 1 || c.col > self.cols as i8
                };
                if cells[..n].iter().any(off) || (1..n).any(|i| cells[..i].contains(&cells[i])) {
                    return Err(ConfigError::Homes);
                }
            }
        }
        match self.ownership {
            Ownership::Tackle { p_steal } if !(0.0..=1.0).contains(&p_steal) => {
                return Err(ConfigError::Probability);
            }
            Ownership::Lottery {
                owner_weight: 0, ..
            } => return Err(ConfigError::Weights),
            _ => {}
        }
        let r = &self.rewards;
        let terms = [
            r.goal,
            r.concede,
            r.out_of_field,
            r.inside_field,
            r.not_owning,
            r.closer,
            r.away,
            r.tackle_front,
            r.tackle_behind,
            r.steal,
            r.lose,
        ];
        if terms.iter().any(|t| !t.is_finite()) {
            return Err(ConfigError::Reward);
        }
        Ok(())
    }

    /// First and last goal row (1-based), GSS formula: `(rows - width) / 2 + 1 ..`.
    pub const fn goal_rows(&self) -> (i8, i8) {
        let lo = ((self.rows - self.goal_width) / 2 + 1) as i8;
        (lo, lo + self.goal_width as i8 - 1)
    }

    /// Number of actions of every player: moves, then one pass per teammate.
    pub const fn action_count(&self) -> u32 {
        self.moves.count() + self.pass_count()
    }

    /// Number of pass actions (teammates) of every player.
    pub const fn pass_count(&self) -> u32 {
        if self.passes && self.team_size > 1 {
            self.team_size as u32 - 1
        } else {
            0
        }
    }
}

/// Why a configuration was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// No preset of that name.
    UnknownPreset,
    /// Rows or columns outside `2..=100`.
    FieldSize {
        /// Rows asked for.
        rows: u8,
        /// Columns asked for.
        cols: u8,
    },
    /// The goal is zero rows or wider than the field.
    GoalWidth {
        /// Width asked for.
        goal_width: u8,
        /// Field rows.
        rows: u8,
    },
    /// Zero players or more than eleven per team.
    TeamSize {
        /// Players asked for.
        team_size: u8,
    },
    /// The team does not fit in its half of the field.
    TooManyPlayers {
        /// Players asked for.
        team_size: u8,
        /// Field rows.
        rows: u8,
        /// Field columns.
        cols: u8,
    },
    /// A step cap of zero.
    StepCap,
    /// A probability outside `[0, 1]`.
    Probability,
    /// An owner weight of zero.
    Weights,
    /// A reward term that is not finite.
    Reward,
    /// Explicit home cells off the field or shared by two players.
    Homes,
}

impl fmt::Display for ConfigError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            ConfigError::UnknownPreset => f.write_str("unknown grid preset (known: gss, paper)"),
            ConfigError::FieldSize { rows, cols } => {
                write!(
                    f,
                    "impossible field {rows} x {cols}: rows and columns must be in 2..={MAX_SIDE}"
                )
            }
            ConfigError::GoalWidth { goal_width, rows } => {
                write!(
                    f,
                    "impossible goal: width {goal_width} on a field of {rows} rows (need 1..={rows})"
                )
            }
            ConfigError::TeamSize { team_size } => {
                write!(
                    f,
                    "impossible team of {team_size} players (need 1..={MAX_TEAM})"
                )
            }
            ConfigError::TooManyPlayers {
                team_size,
                rows,
                cols,
            } => write!(
                f,
                "{team_size} players do not fit in one half of a {rows} x {cols} field"
            ),
            ConfigError::StepCap => write!(f, "the step cap must be at least 1"),
            ConfigError::Probability => write!(f, "tackle probability must be within [0, 1]"),
            ConfigError::Weights => write!(f, "the owner's lottery weight must be at least 1"),
            ConfigError::Reward => write!(f, "reward terms must be finite numbers"),
            ConfigError::Homes => write!(
                f,
                "explicit home cells must lie on the field, one player per cell"
            ),
        }
    }
}
