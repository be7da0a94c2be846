//! The rule-based defence, in the manner of GRF's built-in AI (`reference/pitch-irl.md` §5,
//! `reference/pitch-calibration.md` §4–§5, §7). Deterministic: no randomness, ties broken
//! by defender index.
//!
//! Each step every defender gets a target point and a speed, in this order of priority:
//!
//! | role | who | target | speed |
//! |---|---|---|---|
//! | first presser (GRF's "designated possession player") | the outfield defender nearest the carrier | [`FIRST_PRESS_GAP`] (2 m) from the carrier's position 0.3 s ahead, on the presser's side: he closes in and jockeys, the tackle hazard does the rest | sprint |
//! | second presser | the next nearest, when the carrier is within the press radius of him | `GetDefendPosition`: the point of the carrier → goal line equidistant from carrier and defender ([`SECOND_PRESS_GAP`] to 15 m from the carrier) | sprint |
//! | ball chaser (free ball) | the outfield defender nearest the ball's position 0.4 s ahead | that point | sprint |
//! | man-marker | for each other attacker within 30 m of goal, nearest to goal first: the nearest free outfield defender within 20 m | 10 % of the way from the attacker to the goal centre | by distance |
//! | formation slot | everyone else | line − depth, slot y + 0.4 · focal y | by distance |
//! | keeper | the goalkeeper (index 7) | §4: on the line (0.44–0.88 m out, 0.3–3.1 m towards the ball's side by the ball's angle) with the ball within 45 m, 9.4 m out at y = 0 beyond 58 m, blended between; 30 % of the way out to the carrier inside 12 m; claims a free ball in the box he is nearest to | by distance; sprint when claiming |
//!
//! - The **focal point** is the ball smoothed by an exponential average (weight
//!   [`FOCAL_ALPHA`] per step, a mean lag of about 1 s; GRF averages the ball over 2–4 s).
//! - The **line** is `max(0.585 · focal_x + 14.74 m, focal_x + 0.5 m)`, at most 52.5 m: the
//!   calibration fit `line_x = 0.585·ball_x + 0.271` u (§5), level with the ball once the
//!   ball is past x = 0.5 u.
//! - The **shape** (each outfield defender's depth in front of the line and lateral slot)
//!   is taken from the start positions: depth = deepest start x − own start x (0..30 m),
//!   slot y = start y − 0.4 · start ball y. So a demonstration frame keeps its defensive
//!   shape, translated with the ball.
//! - **Speeds** by distance to the target: > 10 m sprint (8 m/s), > 3 m run (5), > 0.5 m
//!   jog (3.5), else stand; never more than 2.5 · distance per second (arrival).
//! - The **press radius** is `15 · (0.3 + 0.7 · difficulty)` m (GRF: `10 + 10·(1 − mindset)`
//!   with mindset 0.5, scaled by `0.3 + 0.7·difficulty`).

use super::physics::{
    Ball, Body, GOAL_LINE_X as GOAL_LINE, V2, ZERO, add, clamp_abs, dist2, div, len, len2, recip,
    scale, sub, unit,
};
use super::{ATTACKERS, DEFENDERS, KEEPER, Owner};
use crate::math::Fx;

/// The defenders' own goal centre, metres.
pub const OWN_GOAL: V2 = [GOAL_LINE, Fx::ZERO];
/// Smoothing weight of the focal point per step.
pub const FOCAL_ALPHA: Fx = Fx::lit("0.1");
/// Sprint speed, m/s.
pub const SPRINT: Fx = Fx::const_from_int(8);
/// Run speed, m/s.
pub const RUN: Fx = Fx::const_from_int(5);
/// Jog speed, m/s.
pub const JOG: Fx = Fx::lit("3.5");

const OUTFIELD: usize = DEFENDERS - 1;

/// How close to the carrier the first presser's target comes, m, on the presser's side of
/// the carrier (he closes in from where he is, not goal-side).
///
/// Fitted with [`SECOND_PRESS_GAP`] to GRF on the demonstrations (`soccerlab pitch rollout`,
/// grf-builtin, whole-sequence replays; carrier's nearest defender p10 / p50 / p90, share of
/// replays lost to tackles, goals):
///
/// | pressers' targets | nearest defender, m | tackles | goals |
/// |---|---|---|---|
/// | GRF, the same steps | 1.36 / 3.12 / 5.6 | (6.0 % predicted by the hazard on the demonstrations' paths) | 32.6 % |
/// | first version: 1 m goal-side, second ≥ 1 m | 0.40 / 1.21 / 4.20 | 27.3 % | 21.8 % |
/// | 4 m goal-side, second ≥ 4 m | 1.13 / 2.61 / 4.26 | 9.8 % | 26.1 % |
/// | **2 m on his side, second ≥ 4 m (these values)** | 1.53 / 2.34 / 3.96 | 6.6 % | 34.6 % |
/// | 2.5 m on his side | 1.83 / 2.59 / 4.06 | 3.0 % | 38.3 % |
/// | 3 m on his side | 2.11 / 2.90 / 4.28 | 2.0 % | 37.2 % |
///
/// Two goal-side pressers stacked on the shot line blocked and collected 18 % of the shots;
/// GRF's distribution is wider than any fixed gap gives (its pressers engage and hold off).
pub const FIRST_PRESS_GAP: Fx = Fx::lit("2.0");

/// How close to the carrier the second presser's target comes, m (goal-side, on the
/// carrier → goal line).
pub const SECOND_PRESS_GAP: Fx = Fx::lit("4.0");

/// The defending shape, fixed at reset (module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Shape {
    /// Depth of each outfield defender in front of the line, metres.
    pub depth: [Fx; OUTFIELD],
    /// Lateral slot of each outfield defender, metres.
    pub slot_y: [Fx; OUTFIELD],
}

impl Shape {
    /// The shape of a start frame.
    pub fn from_start(def: &[Body; DEFENDERS], ball: V2) -> Shape {
        let mut deepest = def[0].pos[0];
        for d in &def[1..OUTFIELD] {
            if d.pos[0] > deepest {
                deepest = d.pos[0];
            }
        }
        let mut s = Shape::default();
        let k = fx!("0.4");
        for (i, d) in def[..OUTFIELD].iter().enumerate() {
            let depth = deepest - d.pos[0];
            s.depth[i] = depth.clamp(ZERO, Fx::const_from_int(30));
            s.slot_y[i] = clamp_abs(d.pos[1] - ball[1] * k, Fx::const_from_int(34));
        }
        s
    }
}

/// The line (x of the deepest outfield defender's target) for a focal x, metres.
pub fn line_x(focal_x: Fx) -> Fx {
    let fit = fx!("0.585") * focal_x + fx!("14.74");
    let level = focal_x + fx!("0.5");
    let l = if level > fit { level } else { fit };
    if l > fx!("52.5") { fx!("52.5") } else { l }
}

/// Piecewise-linear interpolation in a table of (x, y, slope to the next point) with
/// increasing x, clamped at both ends (the slopes are precomputed: no division).
fn interp(table: &[(Fx, Fx, Fx)], x: Fx) -> Fx {
    if x <= table[0].0 {
        return table[0].1;
    }
    let mut k = 0;
    while k + 1 < table.len() && x > table[k + 1].0 {
        k += 1;
    }
    let (x0, y0, slope) = table[k];
    if k + 1 == table.len() {
        return y0;
    }
    y0 + (x - x0) * slope
}

/// Keeper lateral offset (m) by sin(ball angle from the goal centre), calibration §4:
/// (sin, |y|, slope).
const KEEPER_LATERAL: [(Fx, Fx, Fx); 6] = [
    (Fx::ZERO, Fx::ZERO, Fx::lit("2.307692")),
    (Fx::lit("0.13"), Fx::lit("0.30"), Fx::lit("2.2")),
    (Fx::lit("0.38"), Fx::lit("0.85"), Fx::lit("2.478261")),
    (Fx::lit("0.61"), Fx::lit("1.42"), Fx::lit("3.611111")),
    (Fx::lit("0.79"), Fx::lit("2.07"), Fx::lit("5.5")),
    (Fx::lit("0.97"), Fx::lit("3.06"), Fx::ZERO),
];
/// Keeper depth off the line (m) by sin(ball angle), calibration §4: (sin, depth, slope).
const KEEPER_DEPTH: [(Fx, Fx, Fx); 6] = [
    (Fx::ZERO, Fx::lit("0.90"), Fx::lit("-0.153846")),
    (Fx::lit("0.13"), Fx::lit("0.88"), Fx::lit("-0.16")),
    (Fx::lit("0.38"), Fx::lit("0.84"), Fx::lit("-0.521739")),
    (Fx::lit("0.61"), Fx::lit("0.72"), Fx::lit("-0.722222")),
    (Fx::lit("0.79"), Fx::lit("0.59"), Fx::lit("-0.833333")),
    (Fx::lit("0.97"), Fx::lit("0.44"), Fx::ZERO),
];
/// The sweeper position: 9.4 m off the line.
const SWEEPER_X: Fx = Fx::lit("45.6");

/// The keeper's positional target for a ball at `ball` (no claiming), calibration §4.
pub fn keeper_spot(ball: V2) -> V2 {
    let rel = sub(ball, OWN_GOAL);
    let d = len(rel);
    if d < fx!("0.001") {
        return [GOAL_LINE - fx!("0.9"), ZERO];
    }
    let ay = if rel[1] < ZERO { -rel[1] } else { rel[1] };
    let sin = ay * recip(d);
    let lat = interp(&KEEPER_LATERAL, sin);
    let depth = interp(&KEEPER_DEPTH, sin);
    let near = [GOAL_LINE - depth, if rel[1] < ZERO { -lat } else { lat }];
    let far = [SWEEPER_X, ZERO];
    let (lo, hi) = (Fx::const_from_int(45), Fx::const_from_int(58));
    if d <= lo {
        near
    } else if d >= hi {
        far
    } else {
        // (d − 45) / 13.
        let w = (d - lo) * fx!("0.0769230769");
        add(near, scale(sub(far, near), w))
    }
}

/// Speed towards a target at distance `d` (module docs).
#[inline]
fn speed_for(d: Fx) -> Fx {
    let s = if d > Fx::const_from_int(10) {
        SPRINT
    } else if d > Fx::const_from_int(3) {
        RUN
    } else if d > fx!("0.5") {
        JOG
    } else {
        ZERO
    };
    s.min(d * fx!("2.5"))
}

/// Target velocity towards `target` at `speed` (capped by the arrival rule).
#[inline]
fn towards(from: V2, target: V2, speed: Option<Fx>) -> V2 {
    let rel = sub(target, from);
    // Within 0.5 m a positional target means standing (no square root needed).
    if speed.is_none() && len2(rel) <= fx!("0.25") {
        return [ZERO; 2];
    }
    match unit(rel) {
        None => [ZERO; 2],
        Some((u, d)) => {
            let s = match speed {
                Some(s) => s.min(d * fx!("2.5")),
                None => speed_for(d),
            };
            scale(u, s)
        }
    }
}

/// Everything the defence looks at.
#[derive(Clone, Copy, Debug)]
pub struct View<'a> {
    /// Attackers.
    pub att: &'a [Body; ATTACKERS],
    /// Defenders (index 7 the keeper).
    pub def: &'a [Body; DEFENDERS],
    /// The ball.
    pub ball: &'a Ball,
    /// Who has it.
    pub owner: Owner,
    /// The smoothed ball.
    pub focal: V2,
    /// The shape.
    pub shape: &'a Shape,
    /// Squared press radius, m².
    pub press_radius2: Fx,
    /// Sprint speed of the defenders, m/s.
    pub sprint: Fx,
}

/// The outfield defender nearest `p` among those not yet assigned.
fn nearest_free(
    def: &[Body; DEFENDERS],
    assigned: &[bool; OUTFIELD],
    p: V2,
) -> Option<(usize, Fx)> {
    let mut best: Option<(usize, Fx)> = None;
    for i in 0..OUTFIELD {
        if assigned[i] {
            continue;
        }
        let d2 = dist2(def[i].pos, p);
        if best.is_none_or(|(_, b)| d2 < b) {
            best = Some((i, d2));
        }
    }
    best
}

/// The target velocity of every defender this step.
pub fn plan(v: &View<'_>) -> [V2; DEFENDERS] {
    let mut out = [[ZERO; 2]; DEFENDERS];
    let mut assigned = [false; OUTFIELD];
    let ball = v.ball.xy();
    let sprint = Some(v.sprint);
    let carrier = match v.owner {
        Owner::Attacker(i) => Some(i as usize),
        _ => None,
    };
    if let Some(c) = carrier {
        let cb = &v.att[c];
        let cpos = cb.pos;
        let to_goal = unit(sub(OWN_GOAL, cpos));
        // First presser: FIRST_PRESS_GAP from the carrier's position 0.3 s ahead, on his side.
        if let Some((i, _)) = nearest_free(v.def, &assigned, cpos) {
            assigned[i] = true;
            let ahead = add(cpos, scale(cb.vel, fx!("0.3")));
            let t = match unit(sub(v.def[i].pos, ahead)) {
                Some((u, _)) => add(ahead, scale(u, FIRST_PRESS_GAP)),
                None => ahead,
            };
            out[i] = towards(v.def[i].pos, t, sprint);
        }
        // Second presser: GetDefendPosition, within the press radius.
        if let Some((i, d2)) = nearest_free(v.def, &assigned, cpos)
            && d2 <= v.press_radius2
        {
            assigned[i] = true;
            let t = match to_goal {
                Some((u, goal_d)) => {
                    let rel = sub(v.def[i].pos, cpos);
                    let along = rel[0] * u[0] + rel[1] * u[1];
                    let near = SECOND_PRESS_GAP;
                    let cap = (goal_d * fx!("0.8")).min(Fx::const_from_int(15)).max(near);
                    let t = if along <= fx!("0.05") {
                        near
                    } else {
                        div(len2(rel), along + along).clamp(near, cap)
                    };
                    add(cpos, scale(u, t))
                }
                None => cpos,
            };
            out[i] = towards(v.def[i].pos, t, sprint);
        }
    } else if v.owner == Owner::Free {
        let p = add(ball, scale(v.ball.vxy(), fx!("0.4")));
        if let Some((i, _)) = nearest_free(v.def, &assigned, p) {
            assigned[i] = true;
            out[i] = towards(v.def[i].pos, p, sprint);
        }
    }
    // Man-marking of the other attackers within 30 m of goal, nearest to goal first.
    let mut order = [(Fx::MAX, 0usize); ATTACKERS];
    for (j, a) in v.att.iter().enumerate() {
        let d2 = dist2(a.pos, OWN_GOAL);
        order[j] = (if Some(j) == carrier { Fx::MAX } else { d2 }, j);
    }
    // Insertion sort (4 entries, stable: ties keep the attacker index order).
    for i in 1..ATTACKERS {
        let mut k = i;
        while k > 0 && order[k].0 < order[k - 1].0 {
            order.swap(k, k - 1);
            k -= 1;
        }
    }
    let r30 = Fx::const_from_int(900);
    let r20 = Fx::const_from_int(400);
    for &(d2, j) in &order {
        if d2 > r30 {
            break;
        }
        let a = v.att[j].pos;
        if let Some((i, m2)) = nearest_free(v.def, &assigned, a)
            && m2 <= r20
        {
            assigned[i] = true;
            let t = add(a, scale(sub(OWN_GOAL, a), fx!("0.1")));
            out[i] = towards(v.def[i].pos, t, None);
        }
    }
    // Formation slots.
    let line = line_x(v.focal[0]);
    let shift = v.focal[1] * fx!("0.4");
    for i in 0..OUTFIELD {
        if assigned[i] {
            continue;
        }
        let t = [
            line - v.shape.depth[i],
            clamp_abs(v.shape.slot_y[i] + shift, Fx::const_from_int(34)),
        ];
        out[i] = towards(v.def[i].pos, t, None);
    }
    // Keeper.
    let k = &v.def[KEEPER];
    let bd2 = dist2(ball, OWN_GOAL);
    let mut claim = false;
    if v.owner == Owner::Free
        && ball[0] > fx!("38.5")
        && clamp_abs(ball[1], fx!("20.16")) == ball[1]
    {
        let kd2 = dist2(k.pos, ball);
        claim = v.att.iter().all(|a| kd2 < dist2(a.pos, ball));
    }
    out[KEEPER] = if claim {
        towards(k.pos, ball, sprint)
    } else if carrier.is_some() && bd2 < Fx::const_from_int(144) {
        let t = add(OWN_GOAL, scale(sub(ball, OWN_GOAL), fx!("0.3")));
        towards(k.pos, t, sprint)
    } else {
        towards(k.pos, keeper_spot(ball), None)
    };
    out
}
