//! The Pen Football environment behind the shared [`crate::Env`] trait: two-player,
//! versus a built-in bot, drills and the curriculum mix (`reference/pen-football.md` §7–§12;
//! original `main/multiagent.py` @0eb3e2ec, `FootballMultiAgentEnv`).
//!
//! # Agents, actions, observations
//!
//! - [`Mode::TwoPlayer`]: agents 0 (red) and 1 (blue); to play against a bot or a frozen
//!   policy, wrap it in [`crate::policy::Versus`] with [`crate::policy::pen::Bot`].
//!   [`Mode::Drill`] and [`Mode::Curriculum`]: agent 0 (red) only; blue is the no-op
//!   `DummyPolicy` fixed at (230, −150), inside the environment.
//! - Action: one `u32` in `0..8` per agent, three independent bits in the agent's **own**
//!   frame: bit 0 (1) left, bit 1 (2) right, bit 2 (4) jump. Blue's left/right are mirrored
//!   into game keys (§9): blue's own-frame "right" presses the game's left key, toward the
//!   goal blue attacks (game −x).
//! - Observation: the 12-dim vector of §8; blue's is mirrored (`[blue, red, ball]`, x and vx
//!   negated), so both agents see themselves first, attacking toward +x.
//!
//! # Episodes
//!
//! | setting | reward | terminated | truncated |
//! |---|---|---|---|
//! | two-player | [`Reward`] per side | first goal when `end_on_goal` (default, §7), else 10 goals | `t >= max_ticks` (default 1800) or `t >= match_cap` |
//! | drill, curriculum | the drill's (§11, [`super::drill`]) | per drill | per drill, and `max_ticks` / `match_cap` |
//!
//! Drill start states draw velocities from normal distributions (§11), so the first ticks
//! of a drill can lie outside [`Rules::obs_bound`] (by design of the original); states
//! reached by play from the kickoff stay inside it.
//!
//! `t` is the game's `time_steps` after the tick (reset by `reset`; drills start at 0 via
//! [`Game::preset`]). Terminated and truncated are computed independently, as in the
//! original (a goal on the last tick reports both). The result ([`Env::result`]) when the
//! episode ends is the side that scored on the last tick, else the side ahead on goals,
//! else a draw (with `end_on_goal` this is the original's `info["result"]`). `match_cap`
//! is the rating-game cap (500 steps in the original's Elo scripts; unfinished = draw).
//!
//! # Digest and render
//!
//! The digest is FNV-1a over little-endian bytes, in this order: the fixed-point bit patterns
//! (`to_bits()`, i64) of red, blue and ball (`x, y, vx, vy`), the players' jump flags,
//! scores, `time_steps`, the over flag and the result, the active drill (index, `par` bits),
//! the drill history (kicked flag, minimum-distance bits), the episode seed, and the state
//! of the RNG stream.
//!
//! The render is a 48 × 16 character side view, 10 units per column and 20 per row (x from
//! −240 to 240, y from 160 at the top down to −160), under a header line
//! (`t`, score, setting):
//!
//! | glyph | meaning |
//! |---|---|
//! | `R` / `B` | red / blue player centre |
//! | `o` | ball centre |
//! | `*` | two or more of them in one cell |
//! | `[` / `]` | left / right goal mouth (x beyond ±210, below the crossbar) |
//! | `=` | crossbar (y = −40, beyond ±205) |
//! | `_` | ground row (the lowest row, y < −140) where nothing else is drawn |
//! | `+` | the drill's target marker, when it has one |

use super::drill::{self, Drill, DrillError, History};
use super::reward::{Reward, RewardError};
use super::{Game, Keys, Preset, Rules, Side, TickEvents};
use crate::env::{self, Bounds, ObserveError, Status, StepError};
use crate::rng::{Purpose, Rng};
use crate::trace::Fnv64;

/// Who controls what.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Mode {
    /// Red and blue are both agents (0 and 1). To play one of them with a policy (a bot,
    /// a frozen checkpoint), wrap the environment in [`crate::policy::Versus`].
    TwoPlayer,
    /// One drill with a fixed parameter; red is the agent.
    Drill {
        /// The drill.
        drill: Drill,
        /// Its parameter (a target height, or x for `prepare`; ignored by the block drills).
        par: f32,
    },
    /// The curriculum mix of §11: drill and `par` drawn per episode.
    Curriculum,
}

/// The environment's configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Config {
    /// Physics preset.
    pub preset: Preset,
    /// Setting.
    pub mode: Mode,
    /// Reward of the two-player and versus settings (drills have their own).
    pub reward: Reward,
    /// Truncation: the episode is cut once `time_steps >= max_ticks` (default 1800).
    pub max_ticks: u32,
    /// The first goal terminates the episode (default, §7); otherwise 10 goals do. Drills
    /// ignore it (they end per drill).
    pub end_on_goal: bool,
    /// Rating-game cap (the original's Elo scripts: 500); unfinished = draw.
    pub match_cap: Option<u32>,
    /// Kick-off jitter in [0, 1] (two-player mode; default 0, the original's fixed
    /// kick-off): at every reset the ball's x moves by up to ±60·j units and it gets a
    /// velocity of up to ±4·j units/tick each way, and each player's x moves by up to
    /// ±30·j, all uniform from the episode's stream. Against a deterministic bot the game
    /// is otherwise one game repeated; evaluations use this to play from varied starts.
    pub start_jitter: f32,
}

/// Why a configuration was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ConfigError {
    /// A drill name or parameter.
    Drill(DrillError),
    /// A reward weight.
    Reward(RewardError),
    /// `max_ticks` is 0.
    ZeroMaxTicks,
    /// `match_cap` is `Some(0)`.
    ZeroMatchCap,
    /// `start_jitter` outside [0, 1].
    Jitter,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            ConfigError::Drill(e) => e.fmt(f),
            ConfigError::Reward(e) => e.fmt(f),
            ConfigError::ZeroMaxTicks => f.write_str("max_ticks must be at least 1"),
            ConfigError::ZeroMatchCap => f.write_str("match_cap must be at least 1"),
            ConfigError::Jitter => f.write_str("start_jitter must lie in [0, 1]"),
        }
    }
}

impl From<DrillError> for ConfigError {
    fn from(e: DrillError) -> Self {
        ConfigError::Drill(e)
    }
}

impl From<RewardError> for ConfigError {
    fn from(e: RewardError) -> Self {
        ConfigError::Reward(e)
    }
}

impl Config {
    /// Two players, score reward, 1800 ticks, first goal ends.
    pub const fn two_player(preset: Preset) -> Config {
        Config {
            preset,
            mode: Mode::TwoPlayer,
            reward: Reward::Score,
            max_ticks: super::MAX_TIME_STEPS,
            end_on_goal: true,
            match_cap: None,
            start_jitter: 0.0,
        }
    }

    /// One drill.
    pub const fn drill(preset: Preset, drill: Drill, par: f32) -> Config {
        let mut c = Config::two_player(preset);
        c.mode = Mode::Drill { drill, par };
        c
    }

    /// The curriculum mix.
    pub const fn curriculum(preset: Preset) -> Config {
        let mut c = Config::two_player(preset);
        c.mode = Mode::Curriculum;
        c
    }

    /// A drill by name (`shoot_left`, ...), checked.
    pub fn drill_named(preset: Preset, name: &str, par: f32) -> Result<Config, ConfigError> {
        let c = Config::drill(preset, Drill::from_name(name)?, par);
        c.validate()?;
        Ok(c)
    }

    /// Checks the configuration.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if self.max_ticks == 0 {
            return Err(ConfigError::ZeroMaxTicks);
        }
        if self.match_cap == Some(0) {
            return Err(ConfigError::ZeroMatchCap);
        }
        if !(0.0..=1.0).contains(&self.start_jitter) {
            return Err(ConfigError::Jitter);
        }
        self.reward.validate()?;
        if let Mode::Drill { drill, par } = self.mode {
            drill.check_par(par)?;
        }
        Ok(())
    }

    /// Number of controlled agents.
    pub const fn agents(&self) -> usize {
        match self.mode {
            Mode::TwoPlayer => 2,
            _ => 1,
        }
    }
}

/// How an episode ended (`info["result"]`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum MatchResult {
    /// Red won.
    Red,
    /// Blue won.
    Blue,
    /// Nobody won.
    Draw,
}

impl MatchResult {
    /// `red`, `blue`, `draw`.
    pub const fn name(self) -> &'static str {
        match self {
            MatchResult::Red => "red",
            MatchResult::Blue => "blue",
            MatchResult::Draw => "draw",
        }
    }

    const fn code(self) -> u8 {
        match self {
            MatchResult::Red => 1,
            MatchResult::Blue => 2,
            MatchResult::Draw => 3,
        }
    }
}

/// Observation length.
pub const OBS_LEN: usize = 12;
/// Actions per agent (three bits).
pub const ACTIONS: u32 = 8;

const NO_EVENTS: TickEvents = TickEvents {
    red: super::PlayerEvents {
        kicked: false,
        jump_failed: false,
        move_towards_ball: false,
    },
    blue: super::PlayerEvents {
        kicked: false,
        jump_failed: false,
        move_towards_ball: false,
    },
    scored: None,
    ball_hit_left_wall: false,
    ball_hit_right_wall: false,
    ball_pos: [0.0; 2],
    red_pos: [0.0; 2],
    terminated: false,
    truncated: false,
    time_steps: 0,
};

/// The Pen Football environment (see the [module docs](self)).
///
/// ```
/// use soccerlab_core::pen::{self, Preset, env::Config};
/// use soccerlab_core::Env as _;
/// let mut env = pen::Env::new(Config::two_player(Preset::Default)).unwrap();
/// env.reset(1);
/// let mut r = [0.0; 2];
/// let status = env.step(&[2, 0], &mut r).unwrap(); // red holds right, blue nothing
/// assert!(!status.done());
/// assert_eq!(r, [0.0, 0.0]);
/// ```
#[derive(Clone, Debug)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Env {
    cfg: Config,
    game: Game,
    rng: Rng,
    seed: u64,
    /// The active drill and its `par` (drill and curriculum modes).
    drill: Option<(Drill, f32)>,
    history: History,
    last: TickEvents,
    last_rewards: [f32; 2],
    over: bool,
    result: Option<MatchResult>,
}

impl Env {
    /// A checked environment, reset with seed 0.
    pub fn new(cfg: Config) -> Result<Env, ConfigError> {
        cfg.validate()?;
        let mut e = Env {
            cfg,
            game: Game::new(cfg.preset),
            rng: Rng::from_seed(0),
            seed: 0,
            drill: None,
            history: History::START,
            last: NO_EVENTS,
            last_rewards: [0.0; 2],
            over: false,
            result: None,
        };
        env::Env::reset(&mut e, 0);
        Ok(e)
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.cfg
    }

    /// The game state.
    pub fn game(&self) -> &Game {
        &self.game
    }

    /// The physics rules.
    pub fn rules(&self) -> &Rules {
        &self.game.rules
    }

    /// The flags of the last tick (all clear after a reset).
    pub fn last_tick(&self) -> &TickEvents {
        &self.last
    }

    /// The rewards of the last step (`[red, blue]`; blue's is 0 outside two-player).
    pub fn last_rewards(&self) -> [f32; 2] {
        self.last_rewards
    }

    /// How the episode ended, once it has.
    pub fn result(&self) -> Option<MatchResult> {
        self.result
    }

    /// Whether the episode is over (reset before stepping again).
    pub fn is_over(&self) -> bool {
        self.over
    }

    /// The active drill and `par` (drill and curriculum modes).
    pub fn drill(&self) -> Option<(Drill, f32)> {
        self.drill
    }

    /// The drill history of the episode.
    pub fn history(&self) -> &History {
        &self.history
    }

    /// The seed of the current episode.
    pub fn seed(&self) -> u64 {
        self.seed
    }

    /// Ticks played in the episode (`time_steps`).
    pub fn ticks(&self) -> u32 {
        self.game.time_steps
    }

    /// Turns an agent's own-frame action into game keys.
    #[inline]
    fn keys_of(side: Side, action: u32) -> Keys {
        let k = Keys::from_bits(action as u8);
        match side {
            Side::Red => k,
            Side::Blue => k.mirrored(),
        }
    }

    /// One step with typed own-frame keys (`blue` is used only in two-player mode). The
    /// state is unchanged on error.
    pub fn step_keys(
        &mut self,
        red: Keys,
        blue: Keys,
        rewards: &mut [f32],
    ) -> Result<Status, StepError> {
        let n = self.cfg.agents();
        env::check_step(self.over, n, rewards)?;
        let red_keys = red;
        // In drills blue is the no-op `DummyPolicy`.
        let blue_keys = match self.cfg.mode {
            Mode::TwoPlayer => blue.mirrored(),
            Mode::Drill { .. } | Mode::Curriculum => Keys::NONE,
        };
        let ball_before = self.game.ball;
        let red_before = self.game.red;
        let ev = self.game.step(red_keys, blue_keys);
        let t = self.game.time_steps;
        let mut status = Status::default();
        let mut r = [0.0f32; 2];
        match self.drill {
            Some((d, par)) => {
                // The red–ball distance of the kick test: red's new centre (replayed on a
                // copy, since a goal resets the round) against the ball before it moved.
                let mut red_after = red_before;
                super::update_player(&mut red_after, red_keys, ball_before.x);
                let dist = drill::kick_test_distance(&red_after, &ball_before);
                r[0] = d.reward(self.cfg.preset, par, &ev, t, &self.history, dist);
                self.history.record(&ev, dist);
                status.terminated = d.terminated(&ev);
                status.truncated = d.truncated(t);
            }
            None => {
                r[0] = self.cfg.reward.of(&ev, Side::Red);
                r[1] = self.cfg.reward.of(&ev, Side::Blue);
                status.terminated = if self.cfg.end_on_goal {
                    ev.scored.is_some()
                } else {
                    ev.terminated
                };
            }
        }
        if t >= self.cfg.max_ticks || self.cfg.match_cap.is_some_and(|c| t >= c) {
            status.truncated = true;
        }
        rewards[..n].copy_from_slice(&r[..n]);
        self.last = ev;
        self.last_rewards = r;
        if status.done() {
            self.over = true;
            self.result = Some(match ev.scored {
                Some(Side::Red) => MatchResult::Red,
                Some(Side::Blue) => MatchResult::Blue,
                None if self.drill.is_none() && self.game.score_red > self.game.score_blue => {
                    MatchResult::Red
                }
                None if self.drill.is_none() && self.game.score_blue > self.game.score_red => {
                    MatchResult::Blue
                }
                None => MatchResult::Draw,
            });
        }
        Ok(status)
    }

    /// Writes the text render (legend in the module docs).
    pub fn render_text(&self, w: &mut dyn core::fmt::Write) -> core::fmt::Result {
        const COLS: usize = 48;
        const ROWS: usize = 16;
        let g = &self.game;
        write!(
            w,
            "t {} score {}-{}",
            g.time_steps, g.score_red, g.score_blue
        )?;
        match self.cfg.mode {
            Mode::TwoPlayer => w.write_str(" two-player")?,
            Mode::Drill { .. } | Mode::Curriculum => {}
        }
        if let Some((d, par)) = self.drill {
            write!(w, " drill {}", d.name())?;
            if d.uses_par() {
                write!(w, " par {par:.3}")?;
            }
        }
        if let Some(res) = self.result {
            write!(w, " result {}", res.name())?;
        }
        w.write_char('\n')?;
        let mut grid = [[b' '; COLS]; ROWS];
        // Column c covers x in [−240 + 10c, −230 + 10c); row r covers y in (140 − 20r, 160 − 20r].
        let col = |x: f32| -> usize {
            let c = ((x + 240.0) / 10.0) as i32;
            c.clamp(0, COLS as i32 - 1) as usize
        };
        let row = |y: f32| -> usize {
            let r = ((160.0 - y) / 20.0) as i32;
            r.clamp(0, ROWS as i32 - 1) as usize
        };
        grid[ROWS - 1] = [b'_'; COLS];
        // Goal mouths: x beyond ±210 (columns 45..48 and 0..3), y in [−151, −40) (rows 10..16).
        let bar_row = row(-40.0);
        for line in grid[bar_row + 1..].iter_mut() {
            line[0] = b'[';
            line[COLS - 1] = b']';
        }
        for c in [0usize, 1, 2, COLS - 3, COLS - 2, COLS - 1] {
            grid[bar_row][c] = b'=';
        }
        if let Some((d, par)) = self.drill {
            let marker = match d {
                Drill::ShootLeft | Drill::ShootRight | Drill::HitRightWall => {
                    Some((229.0, par * 150.0))
                }
                Drill::HitLeftWall => Some((-229.0, par * 150.0)),
                Drill::Prepare => Some((par * 230.0, -150.0)),
                _ => None,
            };
            if let Some((x, y)) = marker {
                grid[row(y)][col(x)] = b'+';
            }
        }
        let mut put = |x: f32, y: f32, glyph: u8| {
            let (r, c) = (row(y), col(x));
            let cell = &mut grid[r][c];
            *cell = if matches!(*cell, b'R' | b'B' | b'o' | b'*') {
                b'*'
            } else {
                glyph
            };
        };
        let f = |v: super::Fx| v.to_num::<f32>();
        put(f(g.red.x), f(g.red.y), b'R');
        put(f(g.blue.x), f(g.blue.y), b'B');
        put(f(g.ball.x), f(g.ball.y), b'o');
        env::write_rows(w, &grid)
    }
}

/// The agents' names: `red`, `blue`.
const AGENT_NAMES: [&str; 2] = ["red", "blue"];

/// The names of the 8 own-frame actions (bit 0 left, bit 1 right, bit 2 jump).
pub const ACTION_NAMES: [&str; ACTIONS as usize] = [
    "none",
    "left",
    "right",
    "left+right",
    "jump",
    "left+jump",
    "right+jump",
    "left+right+jump",
];

impl env::Env for Env {
    fn agents(&self) -> usize {
        self.cfg.agents()
    }

    fn agent_name(&self, agent: usize) -> &'static str {
        if agent < self.cfg.agents() {
            AGENT_NAMES[agent]
        } else {
            ""
        }
    }

    fn action_count(&self, _agent: usize) -> u32 {
        ACTIONS
    }

    fn action_name(&self, agent: usize, action: u32) -> &'static str {
        match ACTION_NAMES.get(action as usize) {
            Some(n) if agent < self.cfg.agents() => n,
            _ => "",
        }
    }

    fn observation_len(&self) -> usize {
        OBS_LEN
    }

    /// [`super::DEFAULT_OBS_BOUND`] in two-player play (both presets: the physics is the
    /// same; the classic preset's declared ±1.5 is exceeded, quirk 9),
    /// [`super::DRILL_OBS_BOUND`] in the drills and the curriculum.
    fn observation_bounds(&self, index: usize) -> Bounds {
        let b = match self.cfg.mode {
            Mode::TwoPlayer => super::DEFAULT_OBS_BOUND,
            Mode::Drill { .. } | Mode::Curriculum => super::DRILL_OBS_BOUND,
        };
        match b.get(index) {
            Some(&v) => Bounds::symmetric(v),
            None => Bounds::new(f32::NEG_INFINITY, f32::INFINITY),
        }
    }

    fn max_episode_steps(&self) -> u32 {
        let mut cap = self.cfg.max_ticks;
        if let Some(c) = self.cfg.match_cap {
            cap = cap.min(c);
        }
        match self.cfg.mode {
            Mode::TwoPlayer => cap,
            Mode::Drill { drill, .. } => cap.min(drill.limit()),
            Mode::Curriculum => {
                let mut longest = 0;
                for d in Drill::ALL {
                    longest = longest.max(d.limit());
                }
                cap.min(longest)
            }
        }
    }

    fn reset(&mut self, seed: u64) {
        self.seed = seed;
        self.rng = Rng::stream(seed, 0, Purpose::ENV);
        self.game = Game::new(self.cfg.preset);
        self.history = History::START;
        self.last = NO_EVENTS;
        self.last_rewards = [0.0; 2];
        self.over = false;
        self.result = None;
        self.drill = match self.cfg.mode {
            Mode::Drill { drill, par } => Some((drill, par)),
            Mode::Curriculum => Some(drill::sample_curriculum(&mut self.rng)),
            _ => None,
        };
        if let Some((d, _)) = self.drill {
            let start = d.sample_start(self.game.rules, &mut self.rng);
            self.game.preset(&start);
        } else if self.cfg.start_jitter > 0.0 {
            let j = self.cfg.start_jitter;
            let mut u = |scale: f32| {
                let v = drill::uniform(&mut self.rng, -1.0, 1.0) * j * scale;
                super::Fx::from_num(v)
            };
            self.game.ball.x += u(60.0);
            self.game.ball.vx = u(4.0);
            self.game.ball.vy = u(4.0);
            self.game.red.x += u(30.0);
            self.game.blue.x += u(30.0);
        }
    }

    fn step(&mut self, actions: &[u32], rewards: &mut [f32]) -> Result<Status, StepError> {
        env::check_actions(self, actions)?;
        let red = Env::keys_of(Side::Red, actions[0]);
        // Own-frame bits; `step_keys` mirrors blue.
        let blue = match actions.get(1) {
            Some(&a) => Keys::from_bits(a as u8),
            None => Keys::NONE,
        };
        self.step_keys(red, blue, rewards)
    }

    fn observe(&self, agent: usize, out: &mut [f32]) -> Result<(), ObserveError> {
        let out = env::observation_slot(out, agent, self.cfg.agents(), OBS_LEN)?;
        let side = if agent == 0 { Side::Red } else { Side::Blue };
        let mut o = [0.0f32; OBS_LEN];
        self.game.observation_for(side, &mut o);
        out.copy_from_slice(&o);
        Ok(())
    }

    fn is_over(&self) -> bool {
        Env::is_over(self)
    }

    fn digest(&self) -> u64 {
        let mut h = Fnv64::new();
        let g = &self.game;
        for p in [&g.red, &g.blue] {
            for v in [p.x, p.y, p.vx, p.vy] {
                h.u64(v.to_bits() as u64);
            }
        }
        for v in [g.ball.x, g.ball.y, g.ball.vx, g.ball.vy] {
            h.u64(v.to_bits() as u64);
        }
        for p in [&g.red, &g.blue] {
            h.u8(p.can_double_jump as u8 | (p.latch as u8) << 1);
        }
        h.u32(g.score_red);
        h.u32(g.score_blue);
        h.u32(g.time_steps);
        h.u8(self.over as u8);
        h.u8(self.result.map_or(0, |r| r.code()));
        match self.drill {
            Some((d, par)) => {
                h.u8(d.index() as u8);
                h.f32(par);
            }
            None => {
                h.u8(0);
                h.f32(0.0);
            }
        }
        h.u8(self.history.red_kicked as u8);
        h.f32(self.history.min_red_ball_dist);
        h.u64(self.seed);
        for w in self.rng.state() {
            h.u64(w);
        }
        h.finish()
    }

    fn render(&self, out: &mut dyn core::fmt::Write) -> core::fmt::Result {
        self.render_text(out)
    }
}
