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
