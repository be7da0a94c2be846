//! Relative positional features of the seed paper: D. Wakabayashi, T. Yamazaki, K. Ohara,
//! *Construction of Football Agents by Inverse Reinforcement Learning Using Relative Positional
//! Information Among Players*, ICAART 2025, **Table 1** (as transcribed in
//! `reference/pitch-irl.md` §6).
//!
//! [`extract`] computes the 26-vector φ(s) of one attacker (the *agent*) from a [`Positions`]
//! (attacking team's frame: the attacked goal is at x = +1, its centre at (1, 0), posts at
//! (1, ±[`GOAL_HALF_WIDTH`])). Every entry is in [0, 1], as the projection method of
//! Abbeel & Ng needs. Distances are Euclidean in pitch units.
//!
//! # Layout
//!
//! Distance features pass through the Gaussian transform of §6, exactly as printed there:
//!
//! ```text
//! g(x; d) = exp(-(3x - d)^2)                     (see [`gaussian`])
//! ```
//!
//! | index | name | feature | formula / parameter |
//! |---|---|---|---|
//! | 0..3 | `d_off1`..`d_off3` | distance to the n-th closest *other* attacker, n = 1..3 | g(x; d), d = 0.16, 0.25, 0.36 |
//! | 3..11 | `d_def1`..`d_def8` | distance to the n-th closest defender (keeper included), n = 1..8 | g(x; d), d = 0.08, 0.13, 0.16, 0.21, 0.24, 0.28, 0.33, 0.44 |
//! | 11 | `d_keeper` | distance to the goalkeeper (defender 7) | g(x; 0.35) |
//! | 12 | `d_ball` | distance to the ball | g(x; 0) (choice, see below) |
//! | 13 | `d_goal` | distance to the goal centre (1, 0) | g(x; 0) (choice, see below) |
//! | 14..18 | `p_off_r0.1`..`p_off_r0.4` | share of the 3 other attackers within r of the agent | count(‖o − a‖² ≤ r²) / 3, r = 0.1, 0.2, 0.3, 0.4 |
//! | 18..22 | `p_def_r0.1`..`p_def_r0.4` | share of the 8 defenders within r of the agent | count(‖q − a‖² ≤ r²) / 8, same r |
//! | 22 | `p_def_goal_line` | share of the 8 defenders between the agent and the goal line | count(q.x > a.x) / 8 |
//! | 23 | `p_def_goal` | share of the 8 defenders between the agent and the goal | count(q in triangle agent–post–post, edges included) / 8 |
//! | 24 | `p_def_ball` | share of the 8 defenders on the direct line from the agent to the ball | count(dist(q, segment agent–ball) ≤ 0.02) / 8 |
//! | 25 | `angle_goal` | angle to the goal | \|atan2(0 − a.y, 1 − a.x)\| / π |
//!
//! One d per distance: §6 lists one d for each n (the n-th closest attacker gets the n-th d),
//! so each distance yields exactly one feature.
//!
//! # Choices where §6 is open
//!
//! - **Bracket of the transform**: as printed, `exp(-(3x - d)^2)`, *not* `exp(-(3(x - d))^2)`
//!   (§6 flags the doubt; the one place to change it is [`gaussian`]).
//! - **Ball and goal distances** have no d in §6 ("—"); they get d = 0, i.e. `exp(-9x^2)`:
//!   1 on the ball / at the goal centre, falling off with distance, in [0, 1] like the rest.
//! - **"The goal"** is its centre (1, 0) for the goal distance and the angle.
//! - **Density population**: attackers and defenders separately (the paper's Table 6 names
//!   `P_r^def`); attackers out of the 3 others (the agent excluded), defenders out of all 8
//!   (keeper included). "Within r" is inclusive, tested as `d² ≤ r²` in f32.
//! - **Screening and passing lane count defenders only** (Table 6/7 name `P_goal_line^def`,
//!   `P_goal^def`, `P_ball^def`), out of 8 with the keeper.
//! - **Between the agent and the goal line**: strictly nearer the goal line in x, `q.x > a.x`
//!   (no upper bound at x = 1: nobody stands behind the goal line in the environment).
//! - **Between the agent and the goal**: inside the triangle agent–(1, −0.044)–(1, +0.044),
//!   boundary included (edge-function signs, either orientation). When the triangle is
//!   degenerate (the agent on the goal line, x = 1) the feature is 0.
//! - **On the direct line to the ball**: within [`LANE_TOLERANCE`] = 0.02 pitch units (≈ 1 m on
//!   a 105 m pitch, about a player's reach) of the *segment* agent→ball, i.e. inside a
//!   capsule; computed without division (perpendicular test `cross² ≤ tol²·len²` inside the
//!   segment's span, endpoint distances outside it). With the agent on the ball the capsule
//!   is a disc of radius 0.02 around the ball.
//! - **Angle to the goal**: the bearing of the goal centre measured from the goal's normal
//!   (the +x axis), sign dropped, divided by π: 0 straight in front, 0.5 level with the goal
//!   line, 1 directly behind it. (Not the angle the goal mouth subtends.)
//!
//! # Determinism and cost
//!
//! Only `+ − × ÷`, comparisons and [`crate::math`] (libm by name, and the branch-free
//! [`exp_neg`]); sums in index order; no `mul_add`, so the vector is bit-identical on every
//! target (the golden-vector test pins it). Densities compare squared distances with r².
//! Each distance gets exactly one `sqrt` (13 per agent: 3 attackers, 8 defenders — the
//! keeper's is reused —, ball, goal); the distances are then sorted by fixed sorting
//! networks (no data-dependent branches; sqrt is monotone, so the order is that of the
//! squares). Only sorted *values* come out, so ties need no rule (the result equals a stable
//! sort with ties by index) and the output does not depend on the order of the other
//! players at all. Per agent: 14 Gaussians, 13 `sqrt`, one `atan2`, no allocation.
//!
//! [`extract`] is the one-agent code, written to be read; [`extract_all`] computes the same
//! bits for the four attackers at once, one per lane of 4-wide vectors, and is what the
//! environment and the hosts call. Measured with `soccerlab bench` (2-core Xeon VM, x86_64,
//! random scenes, all 4 attackers per call): libm `expf` and four one-agent calls
//! 1.13 µs; with [`exp_neg`] 1.05 µs; four lanes 0.64–0.87 µs.
//!
//! # Feature expectations
//!
//! [`Discounted`] (one trajectory's `Σ_t γ^t φ(s_t)` per attacker), [`Expectations`] (their
//! mean over m trajectories) and [`expectations`] (both over caller slices) are the one
//! summation of the projection method's feature expectations (`reference/pitch-irl.md` §8):
//! the host's μ_E of the demonstrations and the IRL loop's μ(π) of roll-outs both go through
//! them, in f32 and in a fixed order, with [`GAMMA`] = 0.99 by default; [`Discounted`] says
//! which states a trajectory holds, so that both have the same horizon.

use super::{ATTACKERS, DEFENDERS, GOAL_HALF_WIDTH, Positions, Vec2};
use crate::math::{abs, atan2, exp_neg, exp_neg4, sqrt};

/// Length of the feature vector.
pub const FEATURES: usize = 26;

/// Index of the goalkeeper among the defenders.
pub const KEEPER: usize = DEFENDERS - 1;
/// Other attackers of an agent.
const OTHERS: usize = ATTACKERS - 1;

/// First index of the n-th-closest-other-attacker distances (3 entries).
pub const OFFENCE: usize = 0;
/// First index of the n-th-closest-defender distances (8 entries).
pub const DEFENCE: usize = OFFENCE + OTHERS;
/// Index of the goalkeeper distance.
pub const KEEPER_DIST: usize = DEFENCE + DEFENDERS;
/// Index of the ball distance.
pub const BALL_DIST: usize = KEEPER_DIST + 1;
/// Index of the goal distance.
pub const GOAL_DIST: usize = BALL_DIST + 1;
/// First index of the attacker densities (one per radius).
pub const DENSITY_OFF: usize = GOAL_DIST + 1;
/// First index of the defender densities (one per radius).
pub const DENSITY_DEF: usize = DENSITY_OFF + RADII.len();
/// Index of the share of defenders between the agent and the goal line.
pub const GOAL_LINE: usize = DENSITY_DEF + RADII.len();
/// Index of the share of defenders between the agent and the goal (triangle).
pub const GOAL_TRIANGLE: usize = GOAL_LINE + 1;
/// Index of the share of defenders on the line from the agent to the ball.
pub const BALL_LANE: usize = GOAL_TRIANGLE + 1;
/// Index of the normalised angle to the goal.
pub const ANGLE: usize = BALL_LANE + 1;

const _: () = assert!(ANGLE + 1 == FEATURES);

/// d of the n-th closest other attacker (Table 1).
pub const OFFENCE_D: [f32; OTHERS] = [0.16, 0.25, 0.36];
/// d of the n-th closest defender (Table 1).
pub const DEFENCE_D: [f32; DEFENDERS] = [0.08, 0.13, 0.16, 0.21, 0.24, 0.28, 0.33, 0.44];
/// d of the goalkeeper distance (Table 1).
pub const KEEPER_D: f32 = 0.35;
/// d of the ball distance (none in Table 1; our choice).
pub const BALL_D: f32 = 0.0;
/// d of the goal distance (none in Table 1; our choice).
pub const GOAL_D: f32 = 0.0;
/// Density radii (Table 1).
pub const RADII: [f32; 4] = [0.1, 0.2, 0.3, 0.4];
/// Half width of the passing lane: how far from the agent→ball segment a defender counts as
/// on it (our choice).
pub const LANE_TOLERANCE: f32 = 0.02;
/// The goal centre.
pub const GOAL_CENTRE: Vec2 = [1.0, 0.0];

const R2: [f32; 4] = [
    RADII[0] * RADII[0],
    RADII[1] * RADII[1],
    RADII[2] * RADII[2],
    RADII[3] * RADII[3],
];
const LANE_TOL2: f32 = LANE_TOLERANCE * LANE_TOLERANCE;

const NAMES: [&str; FEATURES] = [
    "d_off1",
    "d_off2",
    "d_off3",
    "d_def1",
    "d_def2",
    "d_def3",
    "d_def4",
    "d_def5",
    "d_def6",
    "d_def7",
    "d_def8",
    "d_keeper",
    "d_ball",
    "d_goal",
    "p_off_r0.1",
    "p_off_r0.2",
    "p_off_r0.3",
    "p_off_r0.4",
    "p_def_r0.1",
    "p_def_r0.2",
    "p_def_r0.3",
    "p_def_r0.4",
    "p_def_goal_line",
    "p_def_goal",
    "p_def_ball",
    "angle_goal",
];

/// A short name per feature, in layout order (CSV headers, plots).
pub fn names() -> [&'static str; FEATURES] {
    NAMES
}

/// The Gaussian transform of §6: `exp(-(3x - d)^2)`, through [`exp_neg`] (within 2 ulp of
/// libm's `expf`, 0 once the square passes 87, i.e. |3x − d| > 9.3: never on the pitch).
#[inline(always)]
pub fn gaussian(x: f32, d: f32) -> f32 {
    let t = 3.0 * x - d;
    exp_neg(t * t)
}

/// [`gaussian`] of four (x, d) pairs, the same bits, as 4-wide vector code.
#[inline(always)]
fn gaussian4(x: [f32; 4], d: [f32; 4]) -> [f32; 4] {
    let t = [
        3.0 * x[0] - d[0],
        3.0 * x[1] - d[1],
        3.0 * x[2] - d[2],
        3.0 * x[3] - d[3],
    ];
    exp_neg4([t[0] * t[0], t[1] * t[1], t[2] * t[2], t[3] * t[3]])
}

/// The distance features come first in the layout: indices `0..GAUSSIANS`.
const GAUSSIANS: usize = GOAL_DIST + 1;

/// [`GAUSSIANS`] rounded up to whole 4-wide vectors.
const PADDED: usize = GAUSSIANS.div_ceil(4) * 4;

/// d of every distance feature, in layout order (0 in the padding).
const GAUSSIAN_D: [f32; PADDED] = {
    let mut d = [0.0; PADDED];
    let mut n = 0;
    while n < OTHERS {
        d[OFFENCE + n] = OFFENCE_D[n];
        n += 1;
    }
    let mut n = 0;
    while n < DEFENDERS {
        d[DEFENCE + n] = DEFENCE_D[n];
        n += 1;
    }
    d[KEEPER_DIST] = KEEPER_D;
    d[BALL_DIST] = BALL_D;
    d[GOAL_DIST] = GOAL_D;
    d
};

#[inline]
fn dist2(a: Vec2, b: Vec2) -> f32 {
    let dx = b[0] - a[0];
    let dy = b[1] - a[1];
    dx * dx + dy * dy
}

/// `(b - a) × (q - a)`.
#[inline]
fn cross(a: Vec2, b: Vec2, q: Vec2) -> f32 {
    (b[0] - a[0]) * (q[1] - a[1]) - (b[1] - a[1]) * (q[0] - a[0])
}

/// Compare-exchange: afterwards `v[i] <= v[j]` (branch-free: min/max by comparison).
#[inline(always)]
fn cswap<const N: usize>(v: &mut [f32; N], i: usize, j: usize) {
    let (x, y) = (v[i], v[j]);
    let swap = y < x;
    v[i] = if swap { y } else { x };
    v[j] = if swap { x } else { y };
}

/// The comparators of the sorting network for 3 values.
const NET3: [(usize, usize); 3] = [(1, 2), (0, 2), (0, 1)];
/// An optimal sorting network for 8 values (19 comparators, depth 6; Knuth, TAOCP 5.3.4).
const NET8: [(usize, usize); 19] = [
    (0, 2),
    (1, 3),
    (4, 6),
    (5, 7),
    (0, 4),
    (1, 5),
    (2, 6),
    (3, 7),
    (0, 1),
    (2, 3),
    (4, 5),
    (6, 7),
    (2, 4),
    (3, 5),
    (1, 4),
    (3, 6),
    (1, 2),
    (3, 4),
    (5, 6),
];

/// Sorts `v` ascending with a fixed sorting network (no data-dependent branches, the same
/// comparisons in the same order on every call). Only values come out, so equal values need
/// no tie rule: the result equals the stable sort of `v` (ties in index order).
#[inline(always)]
fn sort<const N: usize>(v: &mut [f32; N], net: &[(usize, usize)]) {
    let mut k = 0;
    while k < net.len() {
        cswap(v, net[k].0, net[k].1);
        k += 1;
    }
}

/// Adds 1 to `count[k]` for every radius k with `d2 <= r_k^2`.
#[inline]
fn count_within(d2: f32, count: &mut [u32; 4]) {
    let mut k = 0;
    while k < R2.len() {
        count[k] += (d2 <= R2[k]) as u32;
        k += 1;
    }
}

/// Whether `q` lies within [`LANE_TOLERANCE`] of the segment `a`–`b` (branch-free):
/// before the segment's span, the distance to `a`; beyond it, the distance to `b`; inside
/// it, the perpendicular distance, tested as `cross² ≤ tol²·len²` (no division).
#[inline(always)]
fn on_lane(a: Vec2, b: Vec2, q: Vec2) -> bool {
    let ux = b[0] - a[0];
    let uy = b[1] - a[1];
    let len2 = ux * ux + uy * uy;
    let dot = (q[0] - a[0]) * ux + (q[1] - a[1]) * uy;
    let before = dot <= 0.0;
    let beyond = dot >= len2;
    let c = cross(a, b, q);
    let near_a = dist2(a, q) <= LANE_TOL2;
    let near_b = dist2(b, q) <= LANE_TOL2;
    let near_line = c * c <= LANE_TOL2 * len2;
    (before & near_a) | (!before & beyond & near_b) | (!before & !beyond & near_line)
}

/// There is no attacker of that index (the scenario has [`ATTACKERS`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NoSuchAttacker {
    /// The index asked for.
    pub agent: u32,
}

impl core::fmt::Display for NoSuchAttacker {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(
            f,
            "no attacker {}: the scenario has {ATTACKERS} (0..{ATTACKERS})",
            self.agent
        )
    }
}

/// The feature vector of attacker `agent` (0..4) in `p`, layout in the module doc; `out` is
/// untouched when there is no such attacker.
pub fn extract(
    p: &Positions,
    agent: usize,
    out: &mut [f32; FEATURES],
) -> Result<(), NoSuchAttacker> {
    if agent >= ATTACKERS {
        return Err(NoSuchAttacker {
            agent: agent as u32,
        });
    }
    extract_for(p, agent, out);
    Ok(())
}

/// [`extract`] for an index known to be in range.
fn extract_for(p: &Positions, agent: usize, out: &mut [f32; FEATURES]) {
    let a = p.attackers[agent];

    // Other attackers, in index order: distances and densities.
    let mut off = [0.0f32; OTHERS];
    let mut n_off = [0u32; 4];
    let mut k = 0;
    let mut j = 0;
    while j < ATTACKERS {
        if j != agent {
            let d2 = dist2(a, p.attackers[j]);
            count_within(d2, &mut n_off);
            off[k] = sqrt(d2);
            k += 1;
        }
        j += 1;
    }

    // Defenders: distances, densities, goal line, goal triangle, passing lane.
    let post_top: Vec2 = [GOAL_CENTRE[0], -GOAL_HALF_WIDTH];
    let post_bottom: Vec2 = [GOAL_CENTRE[0], GOAL_HALF_WIDTH];
    let area = cross(a, post_top, post_bottom);
    let mut def = [0.0f32; DEFENDERS];
    let mut n_def = [0u32; 4];
    let mut n_line = 0u32;
    let mut n_goal = 0u32;
    let mut n_lane = 0u32;
    let mut i = 0;
    while i < DEFENDERS {
        let q = p.defenders[i];
        let d2 = dist2(a, q);
        def[i] = sqrt(d2);
        count_within(d2, &mut n_def);
        n_line += (q[0] > a[0]) as u32;
        let e1 = cross(a, post_top, q);
        let e2 = cross(post_top, post_bottom, q);
        let e3 = cross(post_bottom, a, q);
        let inside =
            ((e1 >= 0.0) & (e2 >= 0.0) & (e3 >= 0.0)) | ((e1 <= 0.0) & (e2 <= 0.0) & (e3 <= 0.0));
        n_goal += ((area != 0.0) & inside) as u32;
        n_lane += on_lane(a, p.ball, q) as u32;
        i += 1;
    }
    let keeper = def[KEEPER];

    // sqrt is monotone, so sorting the distances orders them as their squares would.
    sort(&mut off, &NET3);
    sort(&mut def, &NET8);
    // The 14 distances in layout order (padded to 16), then their Gaussians in one
    // straight loop, which the compiler turns into 4-wide vector code (`exp_neg` has no
    // branches); the padding lanes are computed and dropped.
    let mut x = [0.0f32; PADDED];
    x[OFFENCE..OFFENCE + OTHERS].copy_from_slice(&off);
    x[DEFENCE..DEFENCE + DEFENDERS].copy_from_slice(&def);
    x[KEEPER_DIST] = keeper;
    x[BALL_DIST] = sqrt(dist2(a, p.ball));
    x[GOAL_DIST] = sqrt(dist2(a, GOAL_CENTRE));
    let mut g = [0.0f32; PADDED];
    for c in 0..PADDED / 4 {
        let xs = [x[4 * c], x[4 * c + 1], x[4 * c + 2], x[4 * c + 3]];
        let ds = [
            GAUSSIAN_D[4 * c],
            GAUSSIAN_D[4 * c + 1],
            GAUSSIAN_D[4 * c + 2],
            GAUSSIAN_D[4 * c + 3],
        ];
        g[4 * c..4 * c + 4].copy_from_slice(&gaussian4(xs, ds));
    }
    out[..GAUSSIANS].copy_from_slice(&g[..GAUSSIANS]);

    let mut r = 0;
    while r < RADII.len() {
        out[DENSITY_OFF + r] = n_off[r] as f32 / OTHERS as f32;
        out[DENSITY_DEF + r] = n_def[r] as f32 / DEFENDERS as f32;
        r += 1;
    }
    out[GOAL_LINE] = n_line as f32 / DEFENDERS as f32;
    out[GOAL_TRIANGLE] = n_goal as f32 / DEFENDERS as f32;
    out[BALL_LANE] = n_lane as f32 / DEFENDERS as f32;
    out[ANGLE] = abs(atan2(GOAL_CENTRE[1] - a[1], GOAL_CENTRE[0] - a[0])) / core::f32::consts::PI;
}

/// Four lanes, one per attacker, and the element-wise operations the compiler turns into
/// single 4-wide vector instructions (written out per lane: that is what its
/// straight-line vectoriser matches). IEEE `+ − × √` and comparisons per lane, exactly the
/// scalar operations, so results are those of the one-agent code bit for bit.
mod lanes {
    pub type F4 = [f32; 4];
    pub type U4 = [u32; 4];

    #[inline(always)]
    pub fn splat(x: f32) -> F4 {
        [x, x, x, x]
    }
    #[inline(always)]
    pub fn sub(a: F4, b: F4) -> F4 {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2], a[3] - b[3]]
    }
    #[inline(always)]
    pub fn mul(a: F4, b: F4) -> F4 {
        [a[0] * b[0], a[1] * b[1], a[2] * b[2], a[3] * b[3]]
    }
    #[inline(always)]
    pub fn add(a: F4, b: F4) -> F4 {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
    }
    #[inline(always)]
    pub fn sqrt(a: F4) -> F4 {
        use crate::math::sqrt;
        [sqrt(a[0]), sqrt(a[1]), sqrt(a[2]), sqrt(a[3])]
    }
    /// Per lane: `(a, b)` → `(min, max)` with the scalar `cswap`'s rule (`b < a` swaps).
    #[inline(always)]
    pub fn order(a: F4, b: F4) -> (F4, F4) {
        let lo = [
            if b[0] < a[0] { b[0] } else { a[0] },
            if b[1] < a[1] { b[1] } else { a[1] },
            if b[2] < a[2] { b[2] } else { a[2] },
            if b[3] < a[3] { b[3] } else { a[3] },
        ];
        let hi = [
            if b[0] < a[0] { a[0] } else { b[0] },
            if b[1] < a[1] { a[1] } else { b[1] },
            if b[2] < a[2] { a[2] } else { b[2] },
            if b[3] < a[3] { a[3] } else { b[3] },
        ];
        (lo, hi)
    }
    /// 1 where `a <= b`, else 0.
    #[inline(always)]
    pub fn le(a: F4, b: F4) -> U4 {
        [
            (a[0] <= b[0]) as u32,
            (a[1] <= b[1]) as u32,
            (a[2] <= b[2]) as u32,
            (a[3] <= b[3]) as u32,
        ]
    }
    /// 1 where `a < b`, else 0.
    #[inline(always)]
    pub fn lt(a: F4, b: F4) -> U4 {
        [
            (a[0] < b[0]) as u32,
            (a[1] < b[1]) as u32,
            (a[2] < b[2]) as u32,
            (a[3] < b[3]) as u32,
        ]
    }
    #[inline(always)]
    pub fn and(a: U4, b: U4) -> U4 {
        [a[0] & b[0], a[1] & b[1], a[2] & b[2], a[3] & b[3]]
    }
    #[inline(always)]
    pub fn or(a: U4, b: U4) -> U4 {
        [a[0] | b[0], a[1] | b[1], a[2] | b[2], a[3] | b[3]]
    }
    #[inline(always)]
    pub fn not(a: U4) -> U4 {
        [a[0] ^ 1, a[1] ^ 1, a[2] ^ 1, a[3] ^ 1]
    }
    #[inline(always)]
    pub fn add_u(a: U4, b: U4) -> U4 {
        [a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3]]
    }
}

use lanes::F4;

/// [`cross`] with the agent `a` in lanes: `(b - a) × (q - a)`.
#[inline(always)]
fn cross_from(ax: F4, ay: F4, b: Vec2, q: Vec2) -> F4 {
    use lanes::{mul, splat, sub};
    let bx = sub(splat(b[0]), ax);
    let by = sub(splat(b[1]), ay);
    let qx = sub(splat(q[0]), ax);
    let qy = sub(splat(q[1]), ay);
    sub(mul(bx, qy), mul(by, qx))
}

/// [`cross`] with the agent `a` as the second point: `(a - b) × (q - b)`.
#[inline(always)]
fn cross_to(b: Vec2, ax: F4, ay: F4, q: Vec2) -> F4 {
    use lanes::{mul, splat, sub};
    let ux = sub(ax, splat(b[0]));
    let uy = sub(ay, splat(b[1]));
    let qx = splat(q[0] - b[0]);
    let qy = splat(q[1] - b[1]);
    sub(mul(ux, qy), mul(uy, qx))
}

/// [`dist2`] from the agents in lanes to `b`.
#[inline(always)]
fn dist2_from(ax: F4, ay: F4, b: Vec2) -> F4 {
    use lanes::{add, mul, splat, sub};
    let dx = sub(splat(b[0]), ax);
    let dy = sub(splat(b[1]), ay);
    add(mul(dx, dx), mul(dy, dy))
}

/// [`sort`] on lanes: every lane sorted by the same network.
#[inline(always)]
fn sort_lanes<const N: usize>(v: &mut [F4; N], net: &[(usize, usize)]) {
    for &(i, j) in net {
        let (lo, hi) = lanes::order(v[i], v[j]);
        v[i] = lo;
        v[j] = hi;
    }
}

/// The sorting network for 4 values (5 comparators).
const NET4: [(usize, usize); 5] = [(0, 1), (2, 3), (0, 2), (1, 3), (1, 2)];

/// The feature vectors of all four attackers, `out[i]` for attacker `i`: the numbers of
/// [`extract`] for each, bit for bit (tested on random scenes), computed for the four at
/// once with attacker `l` in lane `l` of 4-wide vectors (about 3x faster than four calls).
///
/// Layout differences only: an agent's squared distance to itself is +∞, so it sorts last
/// and lies inside no radius, and its 3 team-mates are the first 3 of the 4 sorted
/// distances; every value goes through the operations of the one-agent code in its order.
pub fn extract_all(p: &Positions, out: &mut [[f32; FEATURES]; ATTACKERS]) {
    use lanes::{add_u, and, le, lt, mul, not, or, splat, sqrt, sub};
    let ax: F4 = core::array::from_fn(|l| p.attackers[l][0]);
    let ay: F4 = core::array::from_fn(|l| p.attackers[l][1]);
    let r2: [F4; 4] = R2.map(splat);

    // Team-mates.
    let mut off = [[0.0f32; 4]; ATTACKERS];
    let mut n_off = [[0u32; 4]; 4];
    for (j, row) in off.iter_mut().enumerate() {
        let mut d2 = dist2_from(ax, ay, p.attackers[j]);
        d2[j] = f32::INFINITY;
        for (n, r) in n_off.iter_mut().zip(&r2) {
            *n = add_u(*n, le(d2, *r));
        }
        *row = sqrt(d2);
    }

    // Defenders.
    let post_top: Vec2 = [GOAL_CENTRE[0], -GOAL_HALF_WIDTH];
    let post_bottom: Vec2 = [GOAL_CENTRE[0], GOAL_HALF_WIDTH];
    let area = cross_from(ax, ay, post_top, post_bottom);
    let degenerate = area.map(|v| (v == 0.0) as u32);
    // The lane to the ball: (ball - a), its squared length.
    let ux = sub(splat(p.ball[0]), ax);
    let uy = sub(splat(p.ball[1]), ay);
    let len2 = lanes::add(mul(ux, ux), mul(uy, uy));
    let tol2 = splat(LANE_TOL2);
    let zero = splat(0.0);
    let mut def = [[0.0f32; 4]; DEFENDERS];
    let mut n_def = [[0u32; 4]; 4];
    let mut n_line = [0u32; 4];
    let mut n_goal = [0u32; 4];
    let mut n_lane = [0u32; 4];
    for (i, row) in def.iter_mut().enumerate() {
        let q = p.defenders[i];
        let d2 = dist2_from(ax, ay, q);
        *row = sqrt(d2);
        for (n, r) in n_def.iter_mut().zip(&r2) {
            *n = add_u(*n, le(d2, *r));
        }
        n_line = add_u(n_line, lt(ax, splat(q[0])));
        // Goal triangle, edge functions as in the one-agent code.
        let e1 = cross_from(ax, ay, post_top, q);
        let e2 = splat(cross(post_top, post_bottom, q));
        let e3 = cross_to(post_bottom, ax, ay, q);
        let all_pos = and(and(le(zero, e1), le(zero, e2)), le(zero, e3));
        let all_neg = and(and(le(e1, zero), le(e2, zero)), le(e3, zero));
        n_goal = add_u(n_goal, and(not(degenerate), or(all_pos, all_neg)));
        // Passing lane ([`on_lane`]).
        let qx = sub(splat(q[0]), ax);
        let qy = sub(splat(q[1]), ay);
        let dot = lanes::add(mul(qx, ux), mul(qy, uy));
        let before = le(dot, zero);
        let beyond = le(len2, dot);
        let c = sub(mul(ux, qy), mul(uy, qx));
        let near_a = le(lanes::add(mul(qx, qx), mul(qy, qy)), tol2);
        let bq: Vec2 = [q[0] - p.ball[0], q[1] - p.ball[1]];
        let near_b = (bq[0] * bq[0] + bq[1] * bq[1] <= LANE_TOL2) as u32;
        let near_b = [near_b; 4];
        let near_line = le(mul(c, c), mul(tol2, len2));
        let inside_span = and(not(before), not(beyond));
        let on = or(
            or(and(before, near_a), and(and(not(before), beyond), near_b)),
            and(inside_span, near_line),
        );
        n_lane = add_u(n_lane, on);
    }
    let keeper = def[KEEPER];

    sort_lanes(&mut off, &NET4);
    sort_lanes(&mut def, &NET8);
    let mut x = [[0.0f32; 4]; PADDED];
    x[OFFENCE..OFFENCE + OTHERS].copy_from_slice(&off[..OTHERS]);
    x[DEFENCE..DEFENCE + DEFENDERS].copy_from_slice(&def);
    x[KEEPER_DIST] = keeper;
    x[BALL_DIST] = sqrt(len2);
    x[GOAL_DIST] = sqrt(dist2_from(ax, ay, GOAL_CENTRE));
    for (n, xn) in x.iter().enumerate().take(GAUSSIANS) {
        let g = gaussian4(*xn, [GAUSSIAN_D[n]; 4]);
        for l in 0..ATTACKERS {
            out[l][n] = g[l];
        }
    }

    for l in 0..ATTACKERS {
        let f = &mut out[l];
        for r in 0..RADII.len() {
            f[DENSITY_OFF + r] = n_off[r][l] as f32 / OTHERS as f32;
            f[DENSITY_DEF + r] = n_def[r][l] as f32 / DEFENDERS as f32;
        }
        f[GOAL_LINE] = n_line[l] as f32 / DEFENDERS as f32;
        f[GOAL_TRIANGLE] = n_goal[l] as f32 / DEFENDERS as f32;
        f[BALL_LANE] = n_lane[l] as f32 / DEFENDERS as f32;
        f[ANGLE] =
            abs(atan2(GOAL_CENTRE[1] - ay[l], GOAL_CENTRE[0] - ax[l])) / core::f32::consts::PI;
    }
}

/// The discount of the feature expectations: the seed paper's DDQN discount, **γ = 0.99**
/// (`reference/pitch-irl.md` §9; §8 leaves γ to the RL settings and requires the same γ for
/// μ_E and μ(π)).
pub const GAMMA: f32 = 0.99;

/// One trajectory's discounted feature sums per attacker, `Σ_t γ^t φ(s_t)`, accumulated one
/// state at a time: the one summation of the feature expectations (`reference/pitch-irl.md`
/// §8), for the demonstrations' μ_E and the policies' μ(π) alike.
///
/// Arithmetic (f32, the same on every target): the weight starts at 1 and is a running
/// product, `w ← w · γ` after each state (never `powf`); each state adds `w · φ_k[j]` to
/// `sum[k][j]`, a product then a sum (no fused multiply-add), states in trajectory order.
///
/// # Horizon
///
/// §8 asks for μ(π) with the **same γ and horizon** as μ_E. A trajectory is the states in
/// which the attackers act, s_0 … s_T: for a demonstration, its steps from the reception of
/// the assist pass (t = 0, the environment's initial state) to the shot (the state in which
/// the shooter shoots), at 10 Hz, so its horizon is its own length (1 to 101 states: the
/// shot comes at most 10 s after the pass); for an episode of the environment, the state
/// after each reset and before each step, up to the state before the step that ended it
/// (the state after the last step is not one in which anyone acts), at most
/// [`Config::max_steps`](crate::pitch::env::Config::max_steps) = 100 (§4). Each trajectory
/// is discounted from its own start, as §8's μ = E[Σ_t γ^t φ(s_t)] is.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Discounted {
    /// Per attacker, `Σ_t γ^t φ(s_t)` over the states pushed so far.
    pub sum: [[f32; FEATURES]; ATTACKERS],
    gamma: f32,
    /// γ^t of the next state.
    weight: f32,
    steps: u32,
}

impl Discounted {
    /// An empty trajectory discounted by `gamma`.
    pub const fn new(gamma: f32) -> Discounted {
        Discounted {
            sum: [[0.0; FEATURES]; ATTACKERS],
            gamma,
            weight: 1.0,
            steps: 0,
        }
    }

    /// Adds the next state's feature vectors (`phi[k]` of attacker k, as [`extract_all`]
    /// writes them) with weight γ^t.
    pub fn push_features(&mut self, phi: &[[f32; FEATURES]; ATTACKERS]) {
        let w = self.weight;
        for (row, f) in self.sum.iter_mut().zip(phi) {
            for (s, v) in row.iter_mut().zip(f) {
                *s += w * *v;
            }
        }
        self.weight = w * self.gamma;
        self.steps += 1;
    }

    /// Adds the next state (its features by [`extract_all`]).
    pub fn push(&mut self, p: &Positions) {
        let mut phi = [[0.0; FEATURES]; ATTACKERS];
        extract_all(p, &mut phi);
        self.push_features(&phi);
    }

    /// States pushed.
    pub fn steps(&self) -> u32 {
        self.steps
    }
}

/// The feature expectations of m trajectories, `μ = (1/m) Σ_i Σ_t γ^t φ(s_t^(i))` per
/// attacker (§8's μ_E for demonstrations, its Monte-Carlo μ(π) for roll-outs): each
/// trajectory's [`Discounted`] sum is added to the running total in trajectory order (f32),
/// and [`Expectations::mean`] divides the total by m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Expectations {
    sum: [[f32; FEATURES]; ATTACKERS],
    trajectories: u32,
}

impl Default for Expectations {
    fn default() -> Self {
        Expectations::new()
    }
}

impl Expectations {
    /// No trajectories yet.
    pub const fn new() -> Expectations {
        Expectations {
            sum: [[0.0; FEATURES]; ATTACKERS],
            trajectories: 0,
        }
    }

    /// Adds one trajectory's discounted sums.
    pub fn add(&mut self, d: &Discounted) {
        for (row, t) in self.sum.iter_mut().zip(&d.sum) {
            for (s, v) in row.iter_mut().zip(t) {
                *s += *v;
            }
        }
        self.trajectories += 1;
    }

    /// Trajectories added (m).
    pub fn trajectories(&self) -> u32 {
        self.trajectories
    }

    /// μ per attacker: the total divided by m (all zero when m = 0).
    pub fn mean(&self) -> [[f32; FEATURES]; ATTACKERS] {
        let mut mu = [[0.0; FEATURES]; ATTACKERS];
        if self.trajectories > 0 {
            let m = self.trajectories as f32;
            for (row, s) in mu.iter_mut().zip(&self.sum) {
                for (o, v) in row.iter_mut().zip(s) {
                    *o = *v / m;
                }
            }
        }
        mu
    }
}

/// μ of the trajectories in `trajectories` (each a slice of the states in which the
/// attackers act: [`Discounted`], "Horizon"), discounted by `gamma`: [`Discounted`] per
/// trajectory, [`Expectations`] over them. Returns μ per attacker and m.
pub fn expectations<'a>(
    trajectories: impl IntoIterator<Item = &'a [Positions]>,
    gamma: f32,
) -> ([[f32; FEATURES]; ATTACKERS], u32) {
    let mut e = Expectations::new();
    for t in trajectories {
        let mut d = Discounted::new(gamma);
        for p in t {
            d.push(p);
        }
        e.add(&d);
    }
    (e.mean(), e.trajectories())
}

#[cfg(test)]
#[path = "features_tests.rs"]
mod tests;
