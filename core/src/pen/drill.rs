//! Pen Football drills: start-state distributions, per-tick rewards, terminations and
//! truncations (`reference/pen-football.md` §11; original `main/multiagent.py` @0eb3e2ec,
//! `reset` and `comp_rewards` / `comp_terminateds` / `comp_truncateds`).
//!
//! In a drill red is the learner; blue is the `DummyPolicy` (no keys), placed at normalised
//! (1, −1) = (230, −150) at rest. The state is set from normalised values with
//! [`Game::preset`] (x·230, y·150, velocities ·20; `time_steps` = 0; jump flags clear).
//! `U(a, b)` is uniform ([`uniform`]), `N(0, s)` normal ([`normal`], Box–Muller through libm),
//! both in normalised units and drawn from the environment's RNG in the order listed below.
//!
//! # Start states
//!
//! | object | component | distribution |
//! |---|---|---|
//! | ball (non-block drills) | x, y, vx, vy | U(−0.9, 0.9); clip(U(−1.1, 1), −1, 1); N(0, 3/20); N(0, 5/20) |
//! | ball (block drills) | all | a generated shot, see below |
//! | red | x | per drill (table) |
//! | | y | U(−1, U(−1, ball_y)) |
//! | | vx, vy | N(0, 3/20) each |
//! | blue | all | (1, −1, 0, 0) |
//!
//! | drill | red x | reward to red per tick | terminated | truncated (`t >=`) |
//! |---|---|---|---|---|
//! | `block`, `block_nobounce` | U(−1, U(−1, ball_x)) | `−10·[blue scored] + 10·[t == 90]` | any goal | 90 |
//! | `shoot_left` | U(−1, ball_x) | see below | any goal | 120 |
//! | `shoot_right` | U(ball_x, 1) | `[red scored]·40·(2 − |ball_y − par|)` | any goal | 120 |
//! | `hit_left_wall` | U(−1, 1) | `[left-wall hit]·40·(2 − |ball_y − par|)` | left-wall hit | 120 |
//! | `hit_right_wall` | U(−1, 1) | `[right-wall hit]·40·(2 − |ball_y − par|)` | right-wall hit | 120 |
//! | `volley` | U(−1, 1) | `[red kicked]·5·(10 − 10·|ball_y − par|)` | never | 90 |
//! | `prepare` | U(−1, 1) | `−|red_x − par| − |red_y − 1| + 0.01` | never | 60 |
//!
//! `shoot_left`: `r = [scored]·40·(2 − |ball_y − par|) + 10·[kicked]·[no earlier kick]
//! − 0.1·[no earlier kick]·(min_dist − 20)/400 − 0.1·[not scored] − 10·[t == 180]`, where
//! `min_dist` is the minimum red–ball centre distance of the episode **including this tick**
//! and "earlier" means before this tick. The last term can never fire (truncation at 120,
//! quirk 10): [`Preset::Classic`] keeps it (it adds `−10·0`), [`Preset::Default`] drops it.
//!
//! `ball_y`, `red_x`, `red_y` are the normalised values recorded before any goal reset
//! ([`TickEvents::ball_pos`], [`TickEvents::red_pos`]); `t` is `time_steps` after the tick.
//! The red–ball distance of a tick is the one the kick test uses: red's new centre against
//! the ball's centre before the ball moves (so `kicked` implies a distance < 20); it is
//! computed as `sqrt(dx² + dy²)` with the squares summed in fixed point and the root in `f32`
//! (libm).
//!
//! # Blocking starts (generated)
//!
//! The original sampled one of 1,000 stored shots (`samples/block*.npy`, not specified).
//! Here a blocking start is generated at reset by rejection sampling with the environment's
//! RNG, at most [`BLOCK_ATTEMPTS`] candidates, each drawn as:
//!
//! - ball: x U(−0.5, 0.9), y U(−1, 1), vx U(−1.8, −0.2) (−36…−4 units/tick, toward red's
//!   goal), vy U(−0.75, 0.75) (−15…15 units/tick);
//! - red as in the table above (x = U(−1, U(−1, ball_x)), nested y, normal velocities),
//!   blue at (1, −1) at rest.
//!
//! The candidate is simulated with the env's physics for up to 90 ticks with **both players
//! idle**; it is kept when all of these hold:
//!
//! 1. **It scores**: blue scores (the ball enters red's goal, `x < −210`, `y < −40`) at a
//!    tick `g ≤ 90`;
//! 2. **untouched**: neither idle player touches the ball in ticks 1…g (so an idle red
//!    always concedes: the drill cannot be solved by doing nothing);
//! 3. (`block_nobounce` only) **no bounce**: the ball never lies on the ground
//!    (`y = −151`, the ground clamp) in ticks 1…g;
//! 4. **reachable**: at some tick `k ≤ g` the ball's position at the kick test (its position
//!    after tick k−1) is closer than the kick distance 20 to red's *reach box* of tick k.
//!    The reach box is the rectangle spanned by four trajectories of red simulated with the
//!    real player physics from its start state: holding left and holding right give the
//!    x extent; no keys and the greedy jump (jump whenever a ground or air jump is possible,
//!    release otherwise, so the air jump comes as early as the rules allow) give the y
//!    extent. Horizontal and vertical control are independent in the physics, so every
//!    point of the box is (approximately) reachable at tick k: top speed 10 per tick, single
//!    jump apex +66, double jump +132.
//!
//! When no candidate passes (never observed: about 30 % of candidates pass for `block`, 7 %
//! for `block_nobounce`), the fixed [`BLOCK_FALLBACK`] / [`BLOCK_NOBOUNCE_FALLBACK`] start
//! is used, which passes all four rules (tested).

use super::{Ball, CEILING_Y, Game, Keys, Player, Preset, Rules, Side, TickEvents, WALL_X};
use crate::math::{self, Fx};
use crate::rng::Rng;

/// A drill (§11).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Drill {
    /// Keep a generated shot out of red's (left) goal for 90 ticks.
    Block,
    /// [`Drill::Block`] with shots that do not bounce before the goal line.
    BlockNoBounce,
    /// Score in the right goal at height `par`, starting left of the ball.
    ShootLeft,
    /// Score in the right goal at height `par`, starting right of the ball.
    ShootRight,
    /// Hit the left wall at height `par`.
    HitLeftWall,
    /// Hit the right wall at height `par`.
    HitRightWall,
    /// Kick the ball while it is at height `par`.
    Volley,
    /// Go to x = `par` and (as written, quirk 12) toward y = +1.
    Prepare,
}

/// Why a drill name or parameter was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DrillError {
    /// No drill has this name.
    UnknownName,
    /// `par` is outside the drill's range ([`Drill::par_range`]) or not finite.
    ParOutOfRange {
        /// The drill.
        drill: Drill,
    },
}

impl core::fmt::Display for DrillError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            DrillError::UnknownName => f.write_str(
                "unknown drill (block, block_nobounce, shoot_left, shoot_right, hit_left_wall, hit_right_wall, volley, prepare)",
            ),
            DrillError::ParOutOfRange { drill } => {
                let (lo, hi) = drill.par_range();
                write!(f, "par of drill {} must be finite and in [{lo}, {hi}]", drill.name())
            }
        }
    }
}

/// Candidates tried per blocking start before [`BLOCK_FALLBACK`] is used.
pub const BLOCK_ATTEMPTS: u32 = 1000;

/// The blocking start used when rejection sampling fails (normalised red, blue, ball).
pub const BLOCK_FALLBACK: [f32; 12] = [
    -0.35476017,
    -0.99519014,
    0.0,
    0.0,
    1.0,
    -1.0,
    0.0,
    0.0,
    0.67382526,
    -0.3003242,
    -0.81182367,
    0.58675504,
];

/// The `block_nobounce` start used when rejection sampling fails.
pub const BLOCK_NOBOUNCE_FALLBACK: [f32; 12] = [
    -0.9362329, -0.907508, 0.0, 0.0, 1.0, -1.0, 0.0, 0.0, 0.3653853, 0.58496153, -1.016699,
    0.7365948,
];

/// Blue's fixed drill state (normalised): at (230, −150), at rest.
pub const BLUE_START: [f32; 4] = [1.0, -1.0, 0.0, 0.0];

impl Drill {
    /// Every drill, in the original's `drill_to_index` order (1…8).
    pub const ALL: [Drill; 8] = [
        Drill::Block,
        Drill::BlockNoBounce,
        Drill::ShootLeft,
        Drill::ShootRight,
        Drill::HitLeftWall,
        Drill::HitRightWall,
        Drill::Volley,
        Drill::Prepare,
    ];

    /// The original's name (`block_nobounce`, `shoot_left`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            Drill::Block => "block",
            Drill::BlockNoBounce => "block_nobounce",
            Drill::ShootLeft => "shoot_left",
            Drill::ShootRight => "shoot_right",
            Drill::HitLeftWall => "hit_left_wall",
            Drill::HitRightWall => "hit_right_wall",
            Drill::Volley => "volley",
            Drill::Prepare => "prepare",
        }
    }

    /// The drill of a name ([`Drill::name`]).
    pub fn from_name(name: &str) -> Result<Drill, DrillError> {
        Drill::ALL
            .iter()
            .copied()
            .find(|d| d.name() == name)
            .ok_or(DrillError::UnknownName)
    }

    /// The drill's index in the original's `drill_to_index` (1…8).
    pub const fn index(self) -> u32 {
        match self {
            Drill::Block => 1,
            Drill::BlockNoBounce => 2,
            Drill::ShootLeft => 3,
            Drill::ShootRight => 4,
            Drill::HitLeftWall => 5,
            Drill::HitRightWall => 6,
            Drill::Volley => 7,
            Drill::Prepare => 8,
        }
    }

    /// Truncation: the episode is cut once `time_steps >=` this.
    pub const fn limit(self) -> u32 {
        match self {
            Drill::Block | Drill::BlockNoBounce | Drill::Volley => 90,
            Drill::ShootLeft | Drill::ShootRight | Drill::HitLeftWall | Drill::HitRightWall => 120,
            Drill::Prepare => 60,
        }
    }

    /// Whether the drill reads `par` (the block drills ignore it).
    pub const fn uses_par(self) -> bool {
        !matches!(self, Drill::Block | Drill::BlockNoBounce)
    }

    /// The accepted `par` values, inclusive: a normalised height (x for `prepare`) in
    /// [−1, 1]; the block drills accept only 0.
    pub const fn par_range(self) -> (f32, f32) {
        if self.uses_par() {
            (-1.0, 1.0)
        } else {
            (0.0, 0.0)
        }
    }

    /// The `par` distribution of the curriculum mix (§11): `U(lo, hi)`.
    pub const fn curriculum_par(self) -> (f32, f32) {
        match self {
            Drill::Block | Drill::BlockNoBounce => (0.0, 0.0),
            Drill::ShootLeft | Drill::ShootRight => (-1.0, -40.0 / 150.0),
            Drill::HitLeftWall | Drill::HitRightWall => (-40.0 / 150.0, 1.0),
            Drill::Volley => (-0.9, 0.3),
            Drill::Prepare => (-1.0, 1.0),
        }
    }

    /// The curriculum probability in per cent (§11; sums to 100).
    pub const fn curriculum_weight(self) -> u32 {
        match self {
            Drill::BlockNoBounce => 20,
            Drill::ShootLeft | Drill::ShootRight => 15,
            _ => 10,
        }
    }

    /// Checks `par` against [`Drill::par_range`].
    pub fn check_par(self, par: f32) -> Result<(), DrillError> {
        let (lo, hi) = self.par_range();
        if par.is_finite() && par >= lo && par <= hi {
            Ok(())
        } else {
            Err(DrillError::ParOutOfRange { drill: self })
        }
    }

    /// Terminated after a tick.
    pub fn terminated(self, ev: &TickEvents) -> bool {
        match self {
            Drill::Block | Drill::BlockNoBounce | Drill::ShootLeft | Drill::ShootRight => {
                ev.scored.is_some()
            }
            Drill::HitLeftWall => ev.ball_hit_left_wall,
            Drill::HitRightWall => ev.ball_hit_right_wall,
            Drill::Volley | Drill::Prepare => false,
        }
    }

    /// Truncated after a tick (`t` = `time_steps` after it).
    pub const fn truncated(self, t: u32) -> bool {
        t >= self.limit()
    }

    /// Red's reward for one tick. `hist` is the history **before** this tick; `dist` the
    /// red–ball distance of this tick; `t` the tick counter after it.
    pub fn reward(
        self,
        preset: Preset,
        par: f32,
        ev: &TickEvents,
        t: u32,
        hist: &History,
        dist: f32,
    ) -> f32 {
        let by = ev.ball_pos[1];
        let red_scored = (ev.scored == Some(Side::Red)) as u8 as f32;
        let blue_scored = (ev.scored == Some(Side::Blue)) as u8 as f32;
        let kicked = ev.red.kicked as u8 as f32;
        let target = |hit: f32| hit * 40.0 * (2.0 - math::abs(by - par));
        match self {
            Drill::Block | Drill::BlockNoBounce => {
                blue_scored * -10.0 + (t == 90) as u8 as f32 * 10.0
            }
            Drill::ShootLeft => {
                let fresh = 1.0 - hist.red_kicked as u8 as f32;
                let min_dist = if dist < hist.min_red_ball_dist {
                    dist
                } else {
                    hist.min_red_ball_dist
                };
                let mut r = target(red_scored)
                    + kicked * fresh * 10.0
                    + fresh * (min_dist - 20.0) / 400.0 * -0.1
                    + (1.0 - red_scored) * -0.1;
                if preset == Preset::Classic {
                    r += (t == 180) as u8 as f32 * -10.0;
                }
                r
            }
            Drill::ShootRight => target(red_scored),
            Drill::HitLeftWall => target(ev.ball_hit_left_wall as u8 as f32),
            Drill::HitRightWall => target(ev.ball_hit_right_wall as u8 as f32),
            Drill::Volley => kicked * 5.0 * (10.0 - 10.0 * math::abs(by - par)),
            Drill::Prepare => {
                -math::abs(ev.red_pos[0] - par) - math::abs(ev.red_pos[1] - 1.0) + 0.01
            }
        }
    }

    /// Draws a start state (normalised red, blue, ball) for this drill with the physics of
    /// `rules` (used to generate blocking starts).
    pub fn sample_start(self, rules: Rules, rng: &mut Rng) -> [f32; 12] {
        match self {
            Drill::Block | Drill::BlockNoBounce => {
                let no_bounce = self == Drill::BlockNoBounce;
                for _ in 0..BLOCK_ATTEMPTS {
                    let s = block_candidate(rng);
                    if check_block_start(rules, &s, no_bounce).is_ok() {
                        return s;
                    }
                }
                if no_bounce {
                    BLOCK_NOBOUNCE_FALLBACK
                } else {
                    BLOCK_FALLBACK
                }
            }
            _ => {
                let bx = uniform(rng, -0.9, 0.9);
                let by = clip(uniform(rng, -1.1, 1.0), -1.0, 1.0);
                let bvx = normal(rng, 3.0 / 20.0);
                let bvy = normal(rng, 5.0 / 20.0);
                let rx = match self {
                    Drill::ShootLeft => uniform(rng, -1.0, bx),
                    Drill::ShootRight => uniform(rng, bx, 1.0),
                    _ => uniform(rng, -1.0, 1.0),
                };
                let (ry, rvx, rvy) = red_rest(rng, by);
                let [b0, b1, b2, b3] = BLUE_START;
                [rx, ry, rvx, rvy, b0, b1, b2, b3, bx, by, bvx, bvy]
            }
        }
    }
}

/// Red's y, vx, vy: `U(−1, U(−1, ball_y))`, `N(0, 3/20)`, `N(0, 3/20)`.
fn red_rest(rng: &mut Rng, ball_y: f32) -> (f32, f32, f32) {
    let inner = uniform(rng, -1.0, ball_y);
    let ry = uniform(rng, -1.0, inner);
    let rvx = normal(rng, 3.0 / 20.0);
    let rvy = normal(rng, 3.0 / 20.0);
    (ry, rvx, rvy)
}

fn block_candidate(rng: &mut Rng) -> [f32; 12] {
    let bx = uniform(rng, -0.5, 0.9);
    let by = uniform(rng, -1.0, 1.0);
    let bvx = uniform(rng, -1.8, -0.2);
    let bvy = uniform(rng, -0.75, 0.75);
    let inner = uniform(rng, -1.0, bx);
    let rx = uniform(rng, -1.0, inner);
    let (ry, rvx, rvy) = red_rest(rng, by);
    let [b0, b1, b2, b3] = BLUE_START;
    [rx, ry, rvx, rvy, b0, b1, b2, b3, bx, by, bvx, bvy]
}

/// Why a blocking start fails the generation rules (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BlockReject {
    /// No goal for blue within 90 ticks.
    NoGoal,
    /// A player touches the ball before the goal.
    Touched,
    /// The ball lies on the ground before the goal (`block_nobounce`).
    Bounced,
    /// The ball never comes within kick distance of red's reach box.
    Unreachable,
}

/// Checks a blocking start against the generation rules; `Ok(g)` gives the goal tick.
pub fn check_block_start(
    rules: Rules,
    start: &[f32; 12],
    no_bounce: bool,
) -> Result<u32, BlockReject> {
    let mut g = Game::new(rules.preset).with_rules(rules);
    g.preset(start);
    let red0 = g.red;
    // Red's four reach trajectories.
    let mut left = red0;
    let mut right = red0;
    let mut still = red0;
    let mut jumper = red0;
    let mut reachable = false;
    let ground_norm = super::norm(super::GROUND_Y, CEILING_Y);
    for k in 1..=90u32 {
        let ball_before = g.ball;
        super::update_player(
            &mut left,
            Keys {
                left: true,
                right: false,
                jump: false,
            },
            Fx::ZERO,
        );
        super::update_player(
            &mut right,
            Keys {
                left: false,
                right: true,
                jump: false,
            },
            Fx::ZERO,
        );
        super::update_player(&mut still, Keys::NONE, Fx::ZERO);
        let can_jump = jumper.y <= super::GROUND_Y
            || (jumper.can_double_jump && jumper.vy < Fx::const_from_int(5));
        super::update_player(
            &mut jumper,
            Keys {
                left: false,
                right: false,
                jump: can_jump,
            },
            Fx::ZERO,
        );
        if !reachable {
            reachable = box_near(&ball_before, [left.x, right.x], [still.y, jumper.y]);
        }
        let ev = g.step(Keys::NONE, Keys::NONE);
        if ev.red.kicked || ev.blue.kicked {
            return Err(BlockReject::Touched);
        }
        if no_bounce && ev.ball_pos[1] <= ground_norm {
            return Err(BlockReject::Bounced);
        }
        match ev.scored {
            Some(Side::Blue) => {
                return if reachable {
                    Ok(k)
                } else {
                    Err(BlockReject::Unreachable)
                };
            }
            Some(Side::Red) => return Err(BlockReject::NoGoal),
            None => {}
        }
    }
    Err(BlockReject::NoGoal)
}

/// Whether the ball's centre is closer than the kick distance to the box `xs × ys`.
fn box_near(ball: &Ball, xs: [Fx; 2], ys: [Fx; 2]) -> bool {
    let gap = |v: Fx, a: Fx, b: Fx| {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        if v < lo {
            lo - v
        } else if v > hi {
            v - hi
        } else {
            Fx::ZERO
        }
    };
    let dx = gap(ball.x, xs[0], xs[1]);
    let dy = gap(ball.y, ys[0], ys[1]);
    dx * dx + dy * dy < super::KICK_DIST_SQ
}

/// The per-episode drill history the rewards read (§11).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct History {
    /// Red kicked earlier in the episode.
    pub red_kicked: bool,
    /// Minimum red–ball centre distance so far (game units; `+inf` at the start).
    pub min_red_ball_dist: f32,
}

impl History {
    /// The history at the start of an episode.
    pub const START: History = History {
        red_kicked: false,
        min_red_ball_dist: f32::INFINITY,
    };

    /// Adds a tick.
    pub fn record(&mut self, ev: &TickEvents, dist: f32) {
        self.red_kicked |= ev.red.kicked;
        if dist < self.min_red_ball_dist {
            self.min_red_ball_dist = dist;
        }
    }
}

/// The red–ball distance of the kick test: red's new centre against the ball's centre
/// before it moves.
pub fn kick_test_distance(red_after: &Player, ball_before: &Ball) -> f32 {
    let dx = ball_before.x - red_after.x;
    let dy = ball_before.y - red_after.y;
    let d2 = dx * dx + dy * dy;
    math::sqrt(d2.to_num::<f32>())
}

/// Draws a drill and its `par` from the curriculum mix (§11).
pub fn sample_curriculum(rng: &mut Rng) -> (Drill, f32) {
    let weights = Drill::ALL.map(|d| d.curriculum_weight());
    let drill = Drill::ALL[rng.weighted(&weights)];
    let (lo, hi) = drill.curriculum_par();
    let par = if drill.uses_par() {
        uniform(rng, lo, hi)
    } else {
        0.0
    };
    (drill, par)
}

/// `U(a, b)`: `a + (b − a)·u` with `u` from [`Rng::unit_f32`] (24 bits).
#[inline]
pub fn uniform(rng: &mut Rng, a: f32, b: f32) -> f32 {
    a + (b - a) * rng.unit_f32()
}

/// `N(0, s)` by Box–Muller (one value per call): `s·sqrt(−2 ln(1 − u1))·cos(2π u2)`, libm.
#[inline]
pub fn normal(rng: &mut Rng, s: f32) -> f32 {
    let u1 = 1.0 - rng.unit_f32();
    let u2 = rng.unit_f32();
    s * (math::sqrt(-2.0 * math::ln(u1)) * math::cos(2.0 * core::f32::consts::PI * u2))
}

fn clip(v: f32, lo: f32, hi: f32) -> f32 {
    if v < lo {
        lo
    } else if v > hi {
        hi
    } else {
        v
    }
}

/// Normalised value to fixed point (`v · n`); non-finite or huge values become 0 / clamp.
fn denorm(v: f32, n: Fx) -> Fx {
    let v = clip(if v.is_finite() { v } else { 0.0 }, -1.0e6, 1.0e6);
    Fx::from_num(v) * n
}

impl Game {
    /// Sets the state from normalised values (`obs` as in [`Game::observation`]: red, blue,
    /// ball, each `x/230, y/150, vx/20, vy/20`), like the original's `preset(obs)`: jump
    /// flags clear, `time_steps` = 0, scores kept. Non-finite values are read as 0.
    pub fn preset(&mut self, obs: &[f32; 12]) {
        let vel = Fx::const_from_int(20);
        let body = |i: usize| {
            (
                denorm(obs[i], WALL_X),
                denorm(obs[i + 1], CEILING_Y),
                denorm(obs[i + 2], vel),
                denorm(obs[i + 3], vel),
            )
        };
        let player = |i: usize| {
            let (x, y, vx, vy) = body(i);
            Player {
                x,
                y,
                vx,
                vy,
                can_double_jump: false,
                latch: false,
            }
        };
        self.red = player(0);
        self.blue = player(4);
        let (x, y, vx, vy) = body(8);
        self.ball = Ball { x, y, vx, vy };
        self.time_steps = 0;
    }
}
