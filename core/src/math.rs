//! Numbers that are the same on every platform.
//!
//! Physics state is fixed-point ([`Fx`], from the `fixed` crate): its arithmetic is integer
//! arithmetic, so it is bit-identical everywhere. Policy and learning arithmetic is `f32` in a
//! fixed operation order, and every transcendental function goes through the wrappers here,
//! which call `libm` by name. The inherent `f32` methods (`x.exp()`, `x.sqrt()`,
//! `x.mul_add()`) are banned in this crate (`clippy.toml`): in unit tests they resolve to std,
//! elsewhere to other code, and `mul_add` is fused only in some builds
//! (`reference/toolchain.md`, pitfalls 1 and 2).

/// The fixed-point scalar of physics state: 32 integer bits, 32 fraction bits.
pub type Fx = fixed::types::I32F32;

/// e^x through libm.
#[inline]
pub fn exp(x: f32) -> f32 {
    libm::expf(x)
}

/// e^(−y) for `y ≥ 0`, branch-free, within 2 ulp of the correctly rounded value
/// (tested against libm over the whole range), and exactly 0 for `y ≥ 87` (where e^(−y)
/// is below 2⁻¹²⁵ and about to go subnormal); `exp_neg(0) == 1` exactly. Lane 0 of
/// [`exp_neg4`], which holds the one implementation.
///
/// Why not [`exp`]: the relative positional features need 56 Gaussians per step, and libm's
/// `expf` (special cases, branches, a scaling call) was 60 % of their cost.
#[inline(always)]
pub fn exp_neg(y: f32) -> f32 {
    exp_neg4([y, 0.0, 0.0, 0.0])[0]
}

/// [`exp_neg`] of four values at once, written as whole-array steps so that the compiler
/// emits 4-wide vector instructions for it (it does not find them in four inlined scalar
/// calls).
///
/// Cody–Waite reduction y = n·ln 2 + r with |r| ≤ ln 2 / 2, a degree-7 Taylor polynomial for
/// e^(−r) (truncation error below 6·10⁻⁹), and 2⁻ⁿ built from its exponent bits. Only
/// `+ − ×`, comparisons and bit operations, with no fused operations, so the result is
/// bit-identical on every target like everything else here. NaN or negative inputs are
/// outside its contract.
#[inline(always)]
pub fn exp_neg4(y: [f32; 4]) -> [f32; 4] {
    const LOG2E: f32 = core::f32::consts::LOG2_E;
    // ln 2 split so that n·LN2_HI is exact for n < 2⁸ (LN2_HI has 16 significant bits).
    const LN2_HI: f32 = f32::from_bits(0x3f31_7200); // 0.693145751953125
    const LN2_LO: f32 = f32::from_bits(0x35bf_be8e); // 1.4286068e-6
    const CUTOFF: f32 = 87.0;
    // Adding 1.5·2²³ rounds to an integer (to nearest, ties to even) in the low mantissa
    // bits: n = round(y·log₂e) ∈ 0..=126 without a float-to-int conversion (Rust's is
    // saturating, which keeps the code from vectorising).
    const ROUND: f32 = 12_582_912.0;
    macro_rules! lanes {
        (|$l:ident| $e:expr) => {{
            let f = |$l: usize| $e;
            [f(0), f(1), f(2), f(3)]
        }};
    }
    let live: [u32; 4] = lanes!(|l| ((y[l] < CUTOFF) as u32).wrapping_neg());
    let y: [f32; 4] = lanes!(|l| if y[l] < CUTOFF { y[l] } else { CUTOFF });
    let z: [f32; 4] = lanes!(|l| y[l] * LOG2E + ROUND);
    let n: [u32; 4] = lanes!(|l| z[l].to_bits().wrapping_sub(ROUND.to_bits()));
    let nf: [f32; 4] = lanes!(|l| z[l] - ROUND);
    // s = −r, |s| ≤ ln2/2 (+ rounding).
    let s: [f32; 4] = lanes!(|l| (nf[l] * LN2_HI - y[l]) + nf[l] * LN2_LO);
    // Horner, innermost first: 1/7! .. 1.
    let mut p = [1.0 / 5040.0f32; 4];
    for c in [
        1.0 / 720.0,
        1.0 / 120.0,
        1.0 / 24.0,
        1.0 / 6.0,
        0.5,
        1.0,
        1.0,
    ] {
        p = lanes!(|l| c + s[l] * p[l]);
    }
    lanes!(|l| {
        let scale = f32::from_bits((127u32.wrapping_sub(n[l])) << 23);
        f32::from_bits((p[l] * scale).to_bits() & live[l])
    })
}

/// Natural logarithm through libm.
#[inline]
pub fn ln(x: f32) -> f32 {
    libm::logf(x)
}

/// Square root through libm (correctly rounded, as IEEE 754 requires).
#[inline]
pub fn sqrt(x: f32) -> f32 {
    libm::sqrtf(x)
}

/// x^y through libm.
#[inline]
pub fn pow(x: f32, y: f32) -> f32 {
    libm::powf(x, y)
}

/// Cosine through libm (radians).
#[inline]
pub fn cos(x: f32) -> f32 {
    libm::cosf(x)
}

/// Hyperbolic tangent through libm.
#[inline]
pub fn tanh(x: f32) -> f32 {
    libm::tanhf(x)
}

/// Four-quadrant arctangent of `y / x` through libm (radians, in [-pi, pi]).
#[inline]
pub fn atan2(y: f32, x: f32) -> f32 {
    libm::atan2f(y, x)
}

/// Absolute value by clearing the sign bit (no std needed, exact).
#[inline]
pub fn abs(x: f32) -> f32 {
    f32::from_bits(x.to_bits() & 0x7fff_ffff)
}

/// The larger of two floats; `b` when `a` is NaN (as `f32::max`, spelled out for clarity).
#[inline]
pub fn max(a: f32, b: f32) -> f32 {
    if a >= b { a } else { b }
}

/// Square root of an `f64` through libm (correctly rounded).
#[inline]
pub fn sqrt_f64(x: f64) -> f64 {
    libm::sqrt(x)
}

/// Natural logarithm of an `f64` through libm (the same bits on every target, unlike the
/// platform's `f64::ln`).
#[inline]
pub fn ln_f64(x: f64) -> f64 {
    libm::log(x)
}

/// The integer square root ⌊√n⌋, exact: a floating-point estimate corrected in integer
/// arithmetic, so the result is the same on every target (whatever the estimate's rounding)
/// and several times faster than `u64::isqrt` where the hardware has a square root.
#[inline]
pub fn isqrt(n: u64) -> u64 {
    // √(2⁶⁴ − 1) < 2³², so r + 1 ≤ 2³² and (r + 1)² fits in u128 comfortably; in u64 the
    // products stay below 2⁶⁴ for r < 2³².
    // Below 2⁶³ the estimate goes through the signed conversions, one instruction each way
    // on x86_64 (the unsigned ones are branchy sequences); the corrections below make the
    // result exact whatever the estimate, so this changes speed only.
    let mut r = if n < 1 << 63 {
        sqrt_f64(n as i64 as f64) as i64 as u64
    } else {
        sqrt_f64(n as f64) as u64
    };
    r = r.min(0xFFFF_FFFF);
    while r * r > n {
        r -= 1;
    }
    while r < 0xFFFF_FFFF && (r + 1) * (r + 1) <= n {
        r += 1;
    }
    r
}

#[cfg(test)]
mod tests {
    use super::*;

    // Bit patterns from reference/toolchain.md §7, identical on every target.
    #[test]
    fn libm_wrappers_match_the_documented_bits() {
        assert_eq!(exp(1.0).to_bits(), 0x402d_f854);
        assert_eq!(tanh(0.5).to_bits(), 0x3eec_9a9e);
        assert_eq!(pow(2.5, 1.7).to_bits(), 0x4097_ee7b);
        assert_eq!(sqrt(4.0), 2.0);
        assert_eq!(abs(-3.5), 3.5);
    }

    #[test]
    fn exp_neg_is_within_two_ulp_of_libm() {
        fn ulps(a: f32, b: f32) -> u32 {
            (a.to_bits() as i64 - b.to_bits() as i64).unsigned_abs() as u32
        }
        assert_eq!(exp_neg(0.0), 1.0);
        assert_eq!(exp_neg(87.0), 0.0);
        assert_eq!(exp_neg(1.0e9), 0.0);
        assert_eq!(exp_neg(f32::INFINITY), 0.0);
        // Every 61st float of [0, 87) (about 17 M values, 1.1 M tested) plus the boundaries
        // of the reduction, where n changes; four different values per call, so that every
        // lane of exp_neg4 is checked against libm.
        let mut worst = 0;
        let mut check = |y: [f32; 4]| {
            let got = exp_neg4(y);
            for k in 0..4 {
                worst = worst.max(ulps(got[k], libm::expf(-y[k])));
            }
        };
        let end = 87.0f32.to_bits();
        let mut bits = 0u32;
        while bits < end {
            check([0u32, 61, 122, 183].map(|k| f32::from_bits((bits + k).min(end - 1))));
            bits += 61 * 4;
        }
        for n in 0..126 {
            let edge = (n as f32 + 0.5) * core::f32::consts::LN_2;
            for k in -4i32..=4 {
                let y = f32::from_bits((edge.to_bits() as i32 + k) as u32);
                check([y, edge, y * 0.5, 86.9]);
            }
        }
        assert!(worst <= 2, "worst error {worst} ulp");
    }

    #[test]
    fn exp_neg4_is_exp_neg_lane_for_lane() {
        let mut bits = 0u32;
        while bits < 90.0f32.to_bits() {
            let y = [0, 1, 2, 3].map(|k| f32::from_bits(bits + k * 7919));
            let got = exp_neg4(y);
            for k in 0..4 {
                assert_eq!(got[k].to_bits(), exp_neg(y[k]).to_bits(), "{}", y[k]);
            }
            bits += 40_009;
        }
    }

    #[test]
    fn integer_square_root_is_exact() {
        for n in [
            0u64,
            1,
            2,
            3,
            4,
            15,
            16,
            17,
            1 << 52,
            (1 << 53) + 1,
            u64::MAX,
            u64::MAX - 1,
        ] {
            assert_eq!(isqrt(n), n.isqrt(), "{n}");
        }
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..10_000 {
            x = x.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            let n = x >> (x % 40);
            assert_eq!(isqrt(n), n.isqrt(), "{n}");
            let k = isqrt(n);
            assert_eq!(isqrt(k * k), k);
            if k > 0 {
                assert_eq!(isqrt(k * k - 1), k - 1);
            }
        }
    }

    #[test]
    fn fixed_point_is_exact_integer_arithmetic() {
        let a = Fx::from_num(1) / Fx::from_num(3);
        assert_eq!((a * Fx::from_num(3)).to_bits(), 0xFFFF_FFFF);
    }
}
