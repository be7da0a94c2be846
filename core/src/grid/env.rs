//! The Grid Soccer environment: a [`Rules`] set, the board, the score and the RNG.

use super::config::{Config, ConfigError, Kickoff, MAX_TEAM, Rewards};
use super::rules::{Action, Board, Cell, Chance, MAX_PLAYERS, Resolution, Rules, Side};
use crate::env::{self, Bounds, ObserveError, Status, StepError};
use crate::rng::{Purpose, Rng};
use crate::trace::Fnv64;

/// What happened to one agent in one step; rewards are computed from it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Events {
    /// The agent's team scored.
    pub scored: bool,
    /// The other team scored.
    pub conceded: bool,
    /// The agent owned the ball at the start of the step.
    pub had_ball: bool,
    /// An opponent owned the ball at the start of the step.
    pub opponent_had_ball: bool,
    /// The agent's move was clamped by the touch-line.
    pub clamped: bool,
    /// An opponent owned the ball and the Manhattan distance to it shrank.
    pub closer: bool,
    /// The agent won the ball from an opponent.
    pub gained: bool,
    /// ... coming from behind the opponent (relative to the opponent's attacking direction).
    pub from_behind: bool,
    /// The agent lost the ball to an opponent.
    pub lost: bool,
}

impl Events {
    /// The per-agent events of one resolved cycle.
    #[inline]
    pub fn of(board: &Board, res: &Resolution, agent: usize) -> Events {
        let side = board.side(agent);
        let owner = board.owner as usize;
        let owner_side = board.side(owner);
        let mut e = Events {
            had_ball: owner == agent,
            opponent_had_ball: owner_side != side,
            clamped: res.clamped & (1 << agent) != 0,
            ..Events::default()
        };
        if let Some(against) = res.goal_against {
            e.scored = against != side;
            e.conceded = against == side;
            return e;
        }
        let new_owner = res.board.owner as usize;
        let new_side = res.board.side(new_owner);
        if e.opponent_had_ball {
            let before = board.pos[agent].manhattan(board.pos[owner]);
            let after = res.board.pos[agent].manhattan(res.board.pos[owner]);
            e.closer = after < before;
            if new_owner == agent {
                e.gained = true;
                let (me, them) = (board.pos[agent].col, board.pos[owner].col);
                // The opponent attacks east when it is on the left team: behind it is west.
                e.from_behind = match owner_side {
                    Side::Left => me < them,
                    Side::Right => me > them,
                };
            }
        }
        e.lost = e.had_ball && new_side != side;
        e
    }

    /// The reward these events earn under a reward table.
    #[inline]
    pub fn reward(&self, r: &Rewards) -> f32 {
        let mut total = 0.0f32;
        if self.scored {
            total += r.goal;
        }
        if self.conceded {
            total += r.concede;
        }
        if self.scored || self.conceded {
            return total;
        }
        if self.had_ball {
            total += if self.clamped {
                r.out_of_field
            } else {
                r.inside_field
            };
        } else {
            total += r.not_owning;
        }
        if self.opponent_had_ball {
            total += if self.closer { r.closer } else { r.away };
        }
        if self.gained {
            total += r.steal;
            total += if self.from_behind {
                r.tackle_behind
            } else {
                r.tackle_front
            };
        }
        if self.lost {
            total += r.lose;
        }
        total
    }
}

/// Grid Soccer (Iravanian and Araghi's Grid Soccer Simulator; Desai 2015), one game per
/// episode. See the [module docs](super) for the rules, parameters and render legend.
///
/// ```
/// use soccerlab_core::grid::{self, Config, Preset};
/// use soccerlab_core::Env as _;
/// let mut g = grid::Env::new(Config::preset(Preset::Paper)).unwrap();
/// g.reset(1);
/// let mut rewards = [0.0; 2];
/// let status = g.step(&[1, 0], &mut rewards).unwrap(); // left moves east, right holds
/// assert!(!status.done());
/// assert_eq!(g.board().pos[0].col, 3); // from its home (2, 2)
/// ```
#[derive(Clone, Debug)]
pub struct Env {
    rules: Rules,
    /// Action index -> absolute-frame action, for the left and the right team (mirrored).
    decode: [[Action; MAX_ACTIONS]; 2],
    /// Actions per player (`Config::action_count`, cached for the hot path).
    action_count: u32,
    homes: [Cell; MAX_PLAYERS],
    default_player: [u8; 2],
    board: Board,
    score: [u16; 2],
    steps: u32,
    kickoff: Side,
    over: bool,
    rng: Rng,
}

/// Most actions of a rule set: 9 moves and 10 passes.
const MAX_ACTIONS: usize = 19;

/// The result of one step of the typed API.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Outcome {
    /// Terminated (a goal) or truncated (the step cap).
    pub status: Status,
    /// The side that scored, if any.
    pub scorer: Option<Side>,
}

impl Env {
    /// A game with the given rules, reset with seed 0.
    pub fn new(cfg: Config) -> Result<Env, ConfigError> {
        cfg.validate()?;
        let rules = Rules::new(cfg);
        let n = cfg.team_size as usize;
        let mut homes = [Cell::default(); MAX_PLAYERS];
        cfg.homes[0].resolve(cfg.team_size, cfg.rows, cfg.cols, &mut homes[..n]);
        cfg.homes[1].resolve(cfg.team_size, cfg.rows, cfg.cols, &mut homes[n..2 * n]);
        for h in &mut homes[n..2 * n] {
            *h = rules.rotate(*h);
        }
        // GSS `ChooseDefaultPlayers`: the home nearest the centre (rows / 2, cols / 2),
        // lowest index on ties, kicks off for its team.
        let centre = Cell::new((cfg.rows / 2) as i8, (cfg.cols / 2) as i8);
        let mut default_player = [0u8; 2];
        for (t, d) in default_player.iter_mut().enumerate() {
            let range = t * n..(t + 1) * n;
            let mut best = range.start;
            for i in range {
                if homes[i].dist2(centre) < homes[best].dist2(centre) {
                    best = i;
                }
            }
            *d = best as u8;
        }
        let board = Board {
            pos: homes,
            owner: default_player[0],
            team_size: cfg.team_size,
        };
        let mut decode = [[Action::Hold; MAX_ACTIONS]; 2];
        for index in 0..cfg.action_count() {
            let a = Action::from_index(index, &cfg).unwrap_or(Action::Hold);
            decode[0][index as usize] = a;
            decode[1][index as usize] = a.mirrored();
        }
        let mut g = Env {
            rules,
            decode,
            action_count: cfg.action_count(),
            homes,
            default_player,
            board,
            score: [0; 2],
            steps: 0,
            kickoff: Side::Left,
            over: false,
            rng: Rng::from_seed(0),
        };
        env::Env::reset(&mut g, 0);
        Ok(g)
    }

    /// The rules.
    pub fn rules(&self) -> &Rules {
        &self.rules
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.rules.cfg
    }

    /// The board (absolute frame).
    pub fn board(&self) -> &Board {
        &self.board
    }

    /// Goals of the left and right team.
    pub fn score(&self) -> [u16; 2] {
        self.score
    }

    /// Steps played in the current game.
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Whether the current game is over.
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// The side that kicks off the next game.
    pub fn kickoff(&self) -> Side {
        self.kickoff
    }

    /// Home cells of every player (absolute frame).
    pub fn homes(&self) -> &[Cell] {
        &self.homes[..self.board.players()]
    }

    /// Sets up the kick-off of the next game of the same match: everyone home, the ball with
    /// the default player of the team that conceded the last goal (GSS), score and RNG kept.
    /// After a draw the same team kicks off again.
    pub fn next_game(&mut self) {
        self.board.pos = self.homes;
        self.board.owner = self.default_player[self.kickoff.index()];
        self.steps = 0;
        self.over = false;
    }

    /// Places the players and the ball by hand (absolute frame), for tests, drills and the
    /// DP agent's model. Fails when two players share a cell or a cell is off the field.
    pub fn set_board(&mut self, pos: &[Cell], owner: usize) -> Result<(), SetBoardError> {
        let n = self.board.players();
        if pos.len() != n || owner >= n {
            return Err(SetBoardError::WrongPlayerCount);
        }
        let (rows, cols) = (self.rules.cfg.rows as i8, self.rules.cfg.cols as i8);
        for (i, c) in pos.iter().enumerate() {
            if c.row < 1 || c.row > rows || c.col < 1 || c.col > cols {
                return Err(SetBoardError::OffField);
            }
            if pos[..i].contains(c) {
                return Err(SetBoardError::SharedCell);
            }
        }
        self.board.pos[..n].copy_from_slice(pos);
        self.board.owner = owner as u8;
        self.over = false;
        Ok(())
    }

    /// An agent's action index in its own frame, decoded and turned to the absolute frame.
    #[inline]
    fn absolute_action(&self, agent: usize, index: u32) -> Result<Action, StepError> {
        let count = self.action_count;
        if index >= count {
            return Err(StepError::ActionOutOfRange {
                agent: agent as u32,
                action: index,
                count,
            });
        }
        Ok(self.decode[self.board.side(agent).index()][index as usize])
    }

    /// One step with typed actions in each agent's own frame; writes one reward per player.
    pub fn step_actions(
        &mut self,
        actions: &[Action],
        rewards: &mut [f32],
    ) -> Result<Outcome, StepError> {
        let cfg = self.rules.cfg;
        self.step_indices(
            actions.iter().map(|a| a.index(&cfg)),
            actions.len(),
            rewards,
        )
    }

    /// Checks and decodes own-frame action indices, then plays the step.
    #[inline]
    fn step_indices(
        &mut self,
        mut indices: impl Iterator<Item = u32>,
        count: usize,
        rewards: &mut [f32],
    ) -> Result<Outcome, StepError> {
        let n = self.board.players();
        if count != n {
            return Err(StepError::WrongActionCount {
                expected: n as u32,
                got: count as u32,
            });
        }
        if n == 2 {
            // The common 1-v-1 case without the 22-slot buffer.
            let a0 = self.absolute_action(0, indices.next().unwrap_or(u32::MAX))?;
            let a1 = self.absolute_action(1, indices.next().unwrap_or(u32::MAX))?;
            return self.step_absolute(&[a0, a1], rewards);
        }
        let mut abs = [Action::Hold; MAX_PLAYERS];
        for (i, index) in indices.enumerate() {
            abs[i] = self.absolute_action(i, index)?;
        }
        self.step_absolute(&abs[..n], rewards)
    }

    /// One step with actions already in the absolute frame (checked by the caller).
    fn step_absolute(&mut self, abs: &[Action], rewards: &mut [f32]) -> Result<Outcome, StepError> {
        let n = self.board.players();
        env::check_step(self.over, n, rewards)?;
        let res = self.rules.resolve(&self.board, abs, &mut self.rng);
        let table = self.rules.cfg.rewards;
        for (i, r) in rewards[..n].iter_mut().enumerate() {
            *r = Events::of(&self.board, &res, i).reward(&table);
        }
        let mut outcome = Outcome {
            status: Status::default(),
            scorer: None,
        };
        if let Some(against) = res.goal_against {
            let scorer = against.other();
            self.score[scorer.index()] = self.score[scorer.index()].saturating_add(1);
            self.kickoff = against;
            self.board.pos = self.homes;
            self.board.owner = self.default_player[against.index()];
            outcome.scorer = Some(scorer);
            outcome.status.terminated = true;
        } else {
            self.board = res.board;
        }
        self.steps += 1;
        if !outcome.status.terminated && self.steps >= self.rules.cfg.step_cap {
            outcome.status.truncated = true;
        }
        self.over = outcome.status.done();
        Ok(outcome)
    }

    /// Plays one cycle on a copy of the board with an arbitrary source of chance, without
    /// touching this game (for models and tests).
    pub fn preview<C: Chance>(&self, abs: &[Action], chance: &mut C) -> Resolution {
        self.rules.resolve(&self.board, abs, chance)
    }

    /// A player's cell in `viewer`'s own frame.
    #[inline]
    pub fn cell_seen_by(&self, viewer: usize, player: usize) -> Cell {
        let c = self.board.pos[player];
        if self.board.side(viewer) == Side::Right {
            self.rules.rotate(c)
        } else {
            c
        }
    }

    /// Writes the text render: one line per row, `.` empty, `1`-`9`/`a`... left and right
    /// players by uniform number (`A`-`K` for right players 1-11 is avoided so digits and
    /// letters tell the teams apart), `*` after the ball owner, `|` goal mouth, `:` goal line.
    pub fn render(&self, w: &mut dyn core::fmt::Write) -> core::fmt::Result {
        let cfg = &self.rules.cfg;
        let n = cfg.team_size as usize;
        writeln!(
            w,
            "score {}-{}  step {}  ball: {}{}",
            self.score[0],
            self.score[1],
            self.steps,
            if (self.board.owner as usize) < n {
                "L"
            } else {
                "R"
            },
            self.board.owner as usize % n + 1
        )?;
        for r in 1..=cfg.rows as i8 {
            let edge = if self.rules.in_goal_rows(r) { '|' } else { ':' };
            w.write_char(edge)?;
            for c in 1..=cfg.cols as i8 {
                let here = (0..2 * n).find(|&i| self.board.pos[i] == Cell::new(r, c));
                match here {
                    None => w.write_str(" .")?,
                    Some(i) => {
                        let glyph = if i < n {
                            (b'1' + i as u8) as char
                        } else {
                            (b'a' + (i - n) as u8) as char
                        };
                        w.write_char(if i == self.board.owner as usize {
                            '*'
                        } else {
                            ' '
                        })?;
                        w.write_char(glyph)?;
                    }
                }
            }
            w.write_char(' ')?;
            w.write_char(edge)?;
            w.write_char('\n')?;
        }
        Ok(())
    }
}

/// Why [`Env::set_board`] refused a board.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetBoardError {
    /// Not one cell per player, or no such owner.
    WrongPlayerCount,
    /// A cell outside the field.
    OffField,
    /// Two players on one cell.
    SharedCell,
}

impl core::fmt::Display for SetBoardError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            SetBoardError::WrongPlayerCount => "need one cell per player and an existing owner",
            SetBoardError::OffField => "a cell lies outside the field",
            SetBoardError::SharedCell => "two players share a cell",
        })
    }
}

/// The players' names: the left team's `left_0` … `left_10`, then the right team's.
const AGENT_NAMES: [[&str; MAX_TEAM as usize]; 2] = [
    [
        "left_0", "left_1", "left_2", "left_3", "left_4", "left_5", "left_6", "left_7", "left_8",
        "left_9", "left_10",
    ],
    [
        "right_0", "right_1", "right_2", "right_3", "right_4", "right_5", "right_6", "right_7",
        "right_8", "right_9", "right_10",
    ],
];

/// The action names: the moves (Hold, then the compass and king directions), then one pass
/// per teammate, `pass_k` to the `k`-th teammate (teammates in team order, skipping oneself,
/// numbered from 1).
const MOVE_NAMES: [&str; 9] = ["hold", "E", "S", "W", "N", "NE", "SE", "SW", "NW"];
const PASS_NAMES: [&str; MAX_TEAM as usize - 1] = [
    "pass_1", "pass_2", "pass_3", "pass_4", "pass_5", "pass_6", "pass_7", "pass_8", "pass_9",
    "pass_10",
];

impl env::Env for Env {
    fn agents(&self) -> usize {
        self.board.players()
    }

    fn agent_name(&self, agent: usize) -> &'static str {
        let n = self.rules.cfg.team_size as usize;
        if agent >= 2 * n {
            return "";
        }
        AGENT_NAMES[agent / n][agent % n]
    }

    fn action_count(&self, _agent: usize) -> u32 {
        self.rules.cfg.action_count()
    }

    fn action_name(&self, agent: usize, action: u32) -> &'static str {
        let cfg = &self.rules.cfg;
        if agent >= self.board.players() {
            return "";
        }
        match Action::from_index(action, cfg) {
            Some(Action::Hold) => MOVE_NAMES[0],
            Some(Action::Move(_)) => MOVE_NAMES[action as usize],
            Some(Action::Pass(k)) => PASS_NAMES[k as usize],
            None => "",
        }
    }

    /// Every component lies in [0, 1]: cells scaled by the field, then flags.
    fn observation_bounds(&self, _index: usize) -> Bounds {
        Bounds::new(0.0, 1.0)
    }

    fn max_episode_steps(&self) -> u32 {
        self.rules.cfg.step_cap
    }

    /// For each player in the viewer's order (itself, teammates, opponents): row and column
    /// scaled to [0, 1] in the viewer's frame; then three flags: the viewer, a teammate or an
    /// opponent has the ball.
    fn observation_len(&self) -> usize {
        4 * self.rules.cfg.team_size as usize + 3
    }

    fn reset(&mut self, seed: u64) {
        self.rng = Rng::stream(seed, 0, Purpose::ENV);
        self.score = [0; 2];
        self.kickoff = match self.rules.cfg.kickoff {
            Kickoff::Left => Side::Left,
            // Set by the last goal (`step_absolute`); a draw keeps it.
            Kickoff::Conceding => self.kickoff,
            Kickoff::Random => {
                if self.rng.coin() {
                    Side::Right
                } else {
                    Side::Left
                }
            }
        };
        self.next_game();
    }

    fn step(&mut self, actions: &[u32], rewards: &mut [f32]) -> Result<Status, StepError> {
        self.step_indices(actions.iter().copied(), actions.len(), rewards)
            .map(|o| o.status)
    }

    fn observe(&self, agent: usize, out: &mut [f32]) -> Result<(), ObserveError> {
        let out = env::observation_slot(out, agent, self.board.players(), self.observation_len())?;
        let size = self.rules.cfg.team_size as usize;
        let (rows, cols) = (
            (self.rules.cfg.rows - 1) as f32,
            (self.rules.cfg.cols - 1) as f32,
        );
        let mine = if agent < size { 0 } else { size };
        let theirs = size - mine;
        let order = core::iter::once(agent)
            .chain((mine..mine + size).filter(|&i| i != agent))
            .chain(theirs..theirs + size);
        for (k, p) in order.enumerate() {
            let c = self.cell_seen_by(agent, p);
            out[2 * k] = (c.row - 1) as f32 / rows;
            out[2 * k + 1] = (c.col - 1) as f32 / cols;
        }
        let owner = self.board.owner as usize;
        let base = 4 * size;
        out[base] = (owner == agent) as u8 as f32;
        out[base + 1] =
            (owner != agent && self.board.side(owner) == self.board.side(agent)) as u8 as f32;
        out[base + 2] = (self.board.side(owner) != self.board.side(agent)) as u8 as f32;
        Ok(())
    }

    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result {
        Env::render(self, out)
    }

    fn is_over(&self) -> bool {
        Env::is_over(self)
    }

    fn digest(&self) -> u64 {
        let mut h = Fnv64::new();
        h.u32(self.steps);
        h.u16(self.score[0]);
        h.u16(self.score[1]);
        h.u8(self.kickoff.index() as u8);
        h.u8(self.over as u8);
        h.u8(self.board.owner);
        for c in &self.board.pos[..self.board.players()] {
            h.u8(c.row as u8);
            h.u8(c.col as u8);
        }
        for w in self.rng.state() {
            h.u64(w);
        }
        h.finish()
    }
}

impl Env {
    /// The environment RNG's state (for checkpoints).
    pub fn rng_state(&self) -> [u64; 4] {
        self.rng.state()
    }

    /// Restores the match-level state saved between games: RNG, score, next kick-off.
    pub fn restore_match(&mut self, rng: Rng, score: [u16; 2], kickoff: Side) {
        self.rng = rng;
        self.score = score;
        self.kickoff = kickoff;
        self.next_game();
    }
}
