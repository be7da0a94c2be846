//! Fixed-point top-down physics of the pitch: players and ball in engine metres, one call per
//! 0.1 s environment step, calibrated on GRF's engine (`reference/pitch-calibration.md` §1,
//! §2, §7).
//!
//! The state is in metres on GRF's 110 × 72 m pitch with GRF's axis orientation (x towards
//! the attacked goal, y growing downwards); GRF units are x / 54.4 and y / 83.6
//! ([`super::X_SCALE`], [`super::Y_SCALE`]). Velocities are in m/s. Everything is
//! [`Fx`] (I32F32) arithmetic: squares and products of fixed-point numbers, an exact integer
//! square root ([`sqrt`]) and 64-bit integer quotients ([`div`]), so every step is
//! bit-identical on every target.
//!
//! # Player model (per step)
//!
//! 1. Target velocity `vt` (direction × target speed, or zero).
//! 2. First-order lag `v ← v + k·(vt − v)`, `k = 0.17` when `|vt| ≥ |v|` (calibration §1.4:
//!    the lag matches the p99 run-up from rest) and `k = 0.25` when slowing down (a sprint
//!    stops in about 5 steps, inside the p1–p10 band of §1.4).
//! 3. Speed gain capped by the current speed ([`GAIN_CAP`], §7), speed loss capped at
//!    3 m/s per step (30 m/s², §1.4).
//! 4. Integrate `x ← x + v'·0.1` (the per-step displacement *is* the new speed, as the
//!    calibration measures it), clamp to the players' bounds (§6).
//!
//! The turn-rate caps of §7 (12° per step at ≥ 7.5 m/s, 20° at 6–7.5, 33° at 4–6) are not a
//! separate rule: the lag cannot turn a moving player faster than that (a 90° change of
//! direction at equal speeds turns 11.6° in the first step), as the calibration test checks.
//!
//! # Ball model (per step)
//!
//! - On the grass (centre below 0.135 m, not rising): `v₁ = v₀ − (0.00528·v₀² + 0.138)` m/s
//!   (the measured fit of §2.4), never below zero.
//! - In the air: quadratic drag `v ← v·(1 − 0.0015·|v|)` (0.015 /m per second, §2.6),
//!   gravity 9.81 m/s² (exact parabola within the step), bounce at the radius 0.11 m with
//!   `vz ← 0.62·|vz| − 0.06` and the horizontal speed × 0.8 (§2.7); a bounce below
//!   0.3 m/s ends the hops (the ball rolls).

use crate::math::Fx;

/// A vector on the pitch plane, metres or m/s.
pub type V2 = [Fx; 2];

/// Zero.
pub const ZERO: Fx = Fx::ZERO;
const ONE: Fx = Fx::ONE;

/// Lag gain of the velocity when speeding up or holding speed (calibration §1.4).
pub const ACCEL_LAG: Fx = Fx::lit("0.17");
/// Lag gain when the target speed is below the current speed.
pub const BRAKE_LAG: Fx = Fx::lit("0.25");
/// Largest speed loss per step, m/s (30 m/s²).
pub const LOSS_CAP: Fx = Fx::const_from_int(3);
/// Largest speed gain per step, m/s, by the current speed in whole m/s (0–1, 1–2, ..., ≥ 7):
/// the speed-binned gain p99 of §1.4 (18.6, 20.8, 11.4, 8.8, 7.8, 6.5, 5.8, 2.4 m/s²),
/// rounded as §7 recommends.
pub const GAIN_CAP: [Fx; 8] = [
    fx!("2.0"),
    fx!("2.0"),
    fx!("1.14"),
    fx!("0.9"),
    fx!("0.78"),
    fx!("0.65"),
    fx!("0.6"),
    fx!("0.25"),
];
/// x of the goal lines, metres: GRF's engine pitch is 110 m long (the lines at ±55 m, i.e.
/// ±55 / [`super::X_SCALE`] = ±1.011 GRF units).
pub const GOAL_LINE_X: Fx = Fx::const_from_int(55);
/// Players' centre bounds, metres (calibration §6: |x| ≤ 1.066 u, |y| ≤ 0.447 u).
pub const PLAYER_MAX: V2 = [fx!("58.0"), fx!("37.37")];

/// Ball radius (the resting centre height), metres.
pub const BALL_RADIUS: Fx = Fx::lit("0.11");
/// Below this centre height the ball feels grass friction, metres.
pub const GRASS_Z: Fx = Fx::lit("0.135");
/// Rolling friction, quadratic part per step (per metre).
pub const ROLL_A: Fx = Fx::lit("0.00528");
/// Rolling friction, constant part per step (m/s).
pub const ROLL_B: Fx = Fx::lit("0.138");
/// Air drag per step and per m/s of speed (0.015 /m × 0.1 s).
pub const DRAG_STEP: Fx = Fx::lit("0.0015");
/// Gravity times one step, m/s.
pub const G_STEP: Fx = Fx::lit("0.981");
/// Vertical restitution.
pub const BOUNCE: Fx = Fx::lit("0.62");
/// Subtracted from the rebound speed, m/s.
pub const LINEAR_BOUNCE: Fx = Fx::lit("0.06");
/// Horizontal speed kept at a bounce.
pub const BOUNCE_H: Fx = Fx::lit("0.8");
/// A rebound slower than this ends the hops, m/s.
pub const MIN_HOP: Fx = Fx::lit("0.3");

/// `a · b`.
#[inline]
pub fn dot(a: V2, b: V2) -> Fx {
    a[0] * b[0] + a[1] * b[1]
}

/// `a − b`.
#[inline]
pub fn sub(a: V2, b: V2) -> V2 {
    [a[0] - b[0], a[1] - b[1]]
}

/// `a + b`.
#[inline]
pub fn add(a: V2, b: V2) -> V2 {
    [a[0] + b[0], a[1] + b[1]]
}

/// `a · k`.
#[inline]
pub fn scale(a: V2, k: Fx) -> V2 {
    [a[0] * k, a[1] * k]
}

/// Squared length.
#[inline]
pub fn len2(a: V2) -> Fx {
    dot(a, a)
}

/// Squared distance.
#[inline]
pub fn dist2(a: V2, b: V2) -> Fx {
    len2(sub(a, b))
}

/// Square root, exact to 2⁻¹⁶ (floor): the integer square root of the raw bits, shifted.
/// Zero for `a <= 0`.
#[inline]
pub fn sqrt(a: Fx) -> Fx {
    if a <= ZERO {
        return ZERO;
    }
    Fx::from_bits((crate::math::isqrt(a.to_bits() as u64) << 16) as i64)
}

/// Length of a vector.
#[inline]
pub fn len(a: V2) -> Fx {
    sqrt(len2(a))
}

/// `a / b` in 64-bit integer arithmetic: exact to about 2⁻¹⁶·|a/b|/|b| (b ≥ 2⁻¹⁵ and
/// |a| < 32,768 are required; zero when `b` is that small). Used with `b` a distance or a
/// speed above 0.1, where the relative error is below 2·10⁻⁴.
#[inline]
pub fn div(a: Fx, b: Fx) -> Fx {
    let d = b.to_bits() >> 16;
    if d == 0 {
        return ZERO;
    }
    Fx::from_bits((a.to_bits() << 16) / d)
}

/// `a / n` for a positive integer `n`, truncated toward zero (mirror-symmetric).
#[inline]
pub fn div_int(a: Fx, n: i32) -> Fx {
    Fx::from_bits(a.to_bits() / n as i64)
}

/// The nearest `f32` of a fixed-point value (see `pen::to_f32`: the same bits as
/// `to_num::<f32>()`, in one instruction).
#[inline]
pub fn to_f32(a: Fx) -> f32 {
    a.to_bits() as f32 * (1.0 / 4_294_967_296.0)
}

/// `1 / a` for `a > 0`, to within 2 ulp: one unsigned 64-bit quotient of 2⁶³ by the raw
/// bits (exact for any positive `a`, unlike [`div`]). Zero for `a <= 0`.
#[inline]
pub fn recip(a: Fx) -> Fx {
    let b = a.to_bits();
    if b <= 0 {
        return ZERO;
    }
    let q = (1u64 << 63) / b as u64;
    // 2⁶³ / (a·2³²) = 2³¹ / a; the I32F32 bits of 1 / a are 2³² / a.
    Fx::from_bits((q.min(i64::MAX as u64 >> 1) << 1) as i64)
}

/// The unit vector of `a` and its length; `None` when shorter than 1 mm.
#[inline]
pub fn unit(a: V2) -> Option<(V2, Fx)> {
    let l = len(a);
    if l < fx!("0.001") {
        return None;
    }
    let inv = recip(l);
    Some(([a[0] * inv, a[1] * inv], l))
}

/// `v` rescaled to length `l` (zero when `v` is shorter than 1 mm).
#[inline]
pub fn with_len(v: V2, l: Fx) -> V2 {
    match unit(v) {
        Some((u, _)) => scale(u, l),
        None => [ZERO; 2],
    }
}

/// Clamps `x` to `[-m, m]`.
#[inline]
pub fn clamp_abs(x: Fx, m: Fx) -> Fx {
    if x > m {
        m
    } else if x < -m {
        -m
    } else {
        x
    }
}

/// A player's body: centre (m) and velocity (m/s).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Body {
    /// Centre, metres.
    pub pos: V2,
    /// Velocity, m/s.
    pub vel: V2,
}

/// The speed gain cap at speed `s` ([`GAIN_CAP`]).
#[inline]
fn gain_cap(s: Fx) -> Fx {
    let i = (s.to_bits() >> 32).clamp(0, 7) as usize;
    GAIN_CAP[i]
}

/// One step of a player towards the target velocity `vt` (module docs, player model).
pub fn move_body(b: &mut Body, vt: V2) {
    let v = b.vel;
    if v == vt {
        // Holding the target velocity: the lag changes nothing (the common case).
        b.pos[0] = clamp_abs(b.pos[0] + div_int(v[0], 10), PLAYER_MAX[0]);
        b.pos[1] = clamp_abs(b.pos[1] + div_int(v[1], 10), PLAYER_MAX[1]);
        return;
    }
    let s2 = len2(v);
    let t2 = len2(vt);
    let k = if t2 >= s2 { ACCEL_LAG } else { BRAKE_LAG };
    let mut nv = add(v, scale(sub(vt, v), k));
    let n2 = len2(nv);
    let s = sqrt(s2);
    if n2 > s2 {
        let lim = s + gain_cap(s);
        if n2 > lim * lim {
            nv = with_len(nv, lim);
        }
    } else {
        let lim = s - LOSS_CAP;
        if lim > ZERO && n2 < lim * lim {
            nv = with_len(nv, lim);
        }
    }
    // Settle on the target within 1 cm/s (the lag alone would take hundreds of steps to
    // reach it in fixed point; settled players then take the fast path above), and come to
    // rest instead of creeping (below 5 cm/s with no target).
    if len2(sub(vt, nv)) < fx!("0.0001") || (t2 == ZERO && len2(nv) < fx!("0.0025")) {
        nv = vt;
    }
    b.vel = nv;
    b.pos[0] = clamp_abs(b.pos[0] + div_int(nv[0], 10), PLAYER_MAX[0]);
    b.pos[1] = clamp_abs(b.pos[1] + div_int(nv[1], 10), PLAYER_MAX[1]);
}

/// The ball: centre (x, y, z in metres, z = 0.11 at rest on the grass), velocity (m/s).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Ball {
    /// Centre, metres.
    pub pos: [Fx; 3],
    /// Velocity, m/s.
    pub vel: [Fx; 3],
}

impl Ball {
    /// A ball resting at `(x, y)`.
    pub const fn at_rest(p: V2) -> Ball {
        Ball {
            pos: [p[0], p[1], BALL_RADIUS],
            vel: [ZERO; 3],
        }
    }

    /// Whether the ball rolls (on the grass and not rising).
    #[inline]
    pub fn rolling(&self) -> bool {
        self.pos[2] <= GRASS_Z && self.vel[2] <= ZERO
    }

    /// Horizontal position.
    #[inline]
    pub fn xy(&self) -> V2 {
        [self.pos[0], self.pos[1]]
    }

    /// Horizontal velocity.
    #[inline]
    pub fn vxy(&self) -> V2 {
        [self.vel[0], self.vel[1]]
    }
}

/// One free-ball step (module docs, ball model). Returns whether the ball bounced.
pub fn step_ball(b: &mut Ball) -> bool {
    if b.rolling() {
        b.pos[2] = BALL_RADIUS;
        b.vel[2] = ZERO;
        let v = b.vxy();
        let s2 = len2(v);
        if s2 == ZERO {
            return false;
        }
        let s = sqrt(s2);
        let loss = ROLL_A * s2 + ROLL_B;
        if loss >= s {
            b.vel[0] = ZERO;
            b.vel[1] = ZERO;
        } else {
            let k = ONE - div(loss, s);
            b.vel[0] *= k;
            b.vel[1] *= k;
        }
        b.pos[0] += div_int(b.vel[0], 10);
        b.pos[1] += div_int(b.vel[1], 10);
        return false;
    }
    // Air: drag on the 3-D velocity, then gravity within the step.
    let sp = sqrt(b.vel[0] * b.vel[0] + b.vel[1] * b.vel[1] + b.vel[2] * b.vel[2]);
    let f = ONE - DRAG_STEP * sp;
    let f = if f < fx!("0.5") { fx!("0.5") } else { f };
    b.vel[0] *= f;
    b.vel[1] *= f;
    b.vel[2] *= f;
    let vz0 = b.vel[2];
    let vz1 = vz0 - G_STEP;
    b.pos[0] += div_int(b.vel[0], 10);
    b.pos[1] += div_int(b.vel[1], 10);
    b.pos[2] += div_int(vz0 + vz1, 20);
    b.vel[2] = vz1;
    if b.pos[2] < BALL_RADIUS {
        b.pos[2] = BALL_RADIUS;
        let up = BOUNCE * (-vz1) - LINEAR_BOUNCE;
        b.vel[0] *= BOUNCE_H;
        b.vel[1] *= BOUNCE_H;
        b.vel[2] = if up < MIN_HOP { ZERO } else { up };
        return true;
    }
    false
}

/// Squared horizontal distance from `p` to the segment `a → b`, and the segment parameter
/// `t ∈ [0, 1]` of the closest point (as a fraction with 32 bits).
pub fn segment_dist2(p: V2, a: V2, b: V2) -> (Fx, Fx) {
    let s = sub(b, a);
    let l2 = len2(s);
    let ap = sub(p, a);
    if l2 < fx!("0.0001") {
        return (len2(ap), ZERO);
    }
    let num = dot(ap, s);
    let t = if num <= ZERO {
        ZERO
    } else if num >= l2 {
        ONE
    } else {
        Fx::from_bits(((num.to_bits() as i128) << 32).wrapping_div(l2.to_bits() as i128) as i64)
    };
    let c = add(a, scale(s, t));
    (dist2(p, c), t)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fabs(x: f64) -> f64 {
        if x < 0.0 { -x } else { x }
    }

    #[test]
    fn integer_square_root_is_exact_to_its_resolution() {
        for v in [0.0001f64, 0.25, 2.0, 64.0, 16_900.0] {
            let r = sqrt(Fx::from_num(v)).to_num::<f64>();
            assert!(fabs(r - libm::sqrt(v)) < 2e-5, "{v}: {r}");
        }
        assert_eq!(sqrt(Fx::from_num(-1)), ZERO);
    }

    #[test]
    fn quotient_is_accurate_for_distances() {
        let q = div(Fx::from_num(7.5), Fx::from_num(0.3)).to_num::<f64>();
        assert!(fabs(q - 25.0) < 0.01, "{q}");
        let q = div(Fx::from_num(-50), Fx::from_num(12.5)).to_num::<f64>();
        assert!(fabs(q + 4.0) < 1e-4, "{q}");
    }

    #[test]
    fn reciprocal_is_accurate_over_the_range() {
        for v in [0.001f64, 0.37, 1.0, 3.0, 55.0, 130.0] {
            let r = recip(Fx::from_num(v)).to_num::<f64>();
            assert!(fabs(r * v - 1.0) < 2e-7, "{v}: {r}");
        }
        assert_eq!(recip(ZERO), ZERO);
    }

    #[test]
    fn segment_distance_finds_the_closest_point() {
        let f = Fx::from_num;
        let (d2, t) = segment_dist2([f(1), f(1)], [f(0), f(0)], [f(2), f(0)]);
        assert_eq!(d2, f(1));
        assert_eq!(t, fx!("0.5"));
    }
}
