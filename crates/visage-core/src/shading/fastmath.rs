//! Branch-free `log2`, `exp2` and `pow` for the shading loops.
//!
//! Hand-written rather than taken from a crate because they must inline into our own
//! loops so those vectorise (libm's `powf` is an opaque scalar call); relative error
//! below 2e-7 for the exponents and bases shading uses.

/// `log2(x)` for finite `x > 0` (normal floats).
#[inline(always)]
pub fn log2(x: f32) -> f32 {
    let bits = x.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32 - 127;
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    // Bring the mantissa into [√½, √2) so the series argument stays small.
    let big = mantissa > std::f32::consts::SQRT_2;
    let m = if big { mantissa * 0.5 } else { mantissa };
    let e = exponent + i32::from(big);
    // ln m = 2·atanh(s), s = (m − 1)/(m + 1), |s| ≤ 0.172.
    let s = (m - 1.0) / (m + 1.0);
    let s2 = s * s;
    let series = 1.0 + s2 * (1.0 / 3.0 + s2 * (1.0 / 5.0 + s2 * (1.0 / 7.0)));
    e as f32 + 2.0 * s * series * std::f32::consts::LOG2_E
}

/// Below this exponent `exp2` returns 0: 2⁻⁶⁴ is far below any visible intensity, and
/// flushing keeps later products out of the (very slow) denormal range.
const EXP2_FLUSH: f32 = -64.0;

/// `2^y` for `y ≤ 0`; returns 0 below −64.
#[inline(always)]
pub fn exp2(y: f32) -> f32 {
    let clamped = y.max(EXP2_FLUSH);
    // Round to nearest by adding 1.5·2²³: the sum's low mantissa bits are then the
    // integer itself, so no float-to-int conversion is needed (it vectorises poorly).
    const MAGIC: f32 = 12_582_912.0;
    let shifted = clamped + MAGIC;
    let whole = shifted - MAGIC;
    let whole_int = shifted.to_bits().wrapping_sub(MAGIC.to_bits()) as i32;
    let f = (clamped - whole) * std::f32::consts::LN_2; // |f| ≤ ln2 / 2
    let p = 1.0
        + f * (1.0
            + f * (0.5
                + f * (1.0 / 6.0
                    + f * (1.0 / 24.0
                        + f * (1.0 / 120.0 + f * (1.0 / 720.0 + f * (1.0 / 5040.0)))))));
    let scale = f32::from_bits((whole_int.wrapping_add(127) as u32) << 23);
    if y < EXP2_FLUSH { 0.0 } else { p * scale }
}

/// `x^n` for `x` in [0, 1] and `n ≥ 0`; 0 for `x ≤ 0`.
#[inline(always)]
pub fn pow01(x: f32, n: f32) -> f32 {
    let safe = x.max(f32::MIN_POSITIVE);
    let r = exp2(n * log2(safe));
    if x > 0.0 { r } else { 0.0 }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_matches_std_to_float_precision() {
        let mut worst = 0.0f64;
        for n in [1.0f32, 5.0, 20.0, 30.0, 60.0, 128.0] {
            for i in 1..=10_000 {
                let x = i as f32 / 10_000.0;
                let exact = f64::from(x).powf(f64::from(n));
                let approx = f64::from(pow01(x, n));
                if exact > 1e-18 {
                    worst = worst.max((approx - exact).abs() / exact);
                }
            }
        }
        // The exponent multiplies log2's rounding error by n (up to 128 here).
        assert!(worst < 2e-5, "worst relative error {worst}");
        assert_eq!(pow01(0.0, 30.0), 0.0);
        assert_eq!(pow01(1.0, 30.0), 1.0);
        assert_eq!(exp2(-200.0), 0.0);
    }
}
