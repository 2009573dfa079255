//! Branch-free `log2`, `exp2` and `pow` for the shading loops.
//!
//! Hand-written rather than taken from a crate because they must inline into our own
//! loops so those vectorise (libm's `powf` is an opaque scalar call). The polynomials
//! are near-minimax fits at Chebyshev nodes; `FMA` selects fused multiply-adds for
//! the targets that have them (elsewhere `mul_add` would be a slow library call).

/// `a·b + c`, fused when `FMA` is set.
#[inline(always)]
pub fn madd<const FMA: bool>(a: f32, b: f32, c: f32) -> f32 {
    if FMA { a.mul_add(b, c) } else { a * b + c }
}

/// `log2(x)` for finite `x > 0` (normal floats); absolute error below 4e-7, and
/// exactly 0 at 1.
#[inline(always)]
pub fn log2<const FMA: bool>(x: f32) -> f32 {
    let bits = x.to_bits();
    let exponent = ((bits >> 23) & 0xff) as i32 - 127;
    let mantissa = f32::from_bits((bits & 0x007f_ffff) | 0x3f80_0000);
    // Bring the mantissa into [√½, √2) so the polynomial's argument stays small.
    let big = mantissa > std::f32::consts::SQRT_2;
    let m = if big { mantissa * 0.5 } else { mantissa };
    let e = exponent + i32::from(big);
    let t = m - 1.0;
    let mut p = 0.163_373_94_f32;
    p = madd::<FMA>(p, t, -0.270_253_17);
    p = madd::<FMA>(p, t, 0.298_494_2);
    p = madd::<FMA>(p, t, -0.359_271_5);
    p = madd::<FMA>(p, t, 0.480_392_92);
    p = madd::<FMA>(p, t, -0.721_368_13);
    p = madd::<FMA>(p, t, 1.442_701_1);
    madd::<FMA>(p, t, e as f32)
}

/// Below this exponent `exp2` returns 0: 2⁻⁶⁴ is far below any visible intensity, and
/// flushing keeps later products out of the (very slow) denormal range.
const EXP2_FLUSH: f32 = -64.0;

/// `2^y` for `y ≤ 0` (relative error below 2e-7); returns 0 below −64.
#[inline(always)]
pub fn exp2<const FMA: bool>(y: f32) -> f32 {
    let clamped = y.max(EXP2_FLUSH);
    // Round to nearest by adding 1.5·2²³: the sum's low mantissa bits are then the
    // integer itself, so no float-to-int conversion is needed (it vectorises poorly).
    const MAGIC: f32 = 12_582_912.0;
    let shifted = clamped + MAGIC;
    let whole = shifted - MAGIC;
    let whole_int = shifted.to_bits().wrapping_sub(MAGIC.to_bits()) as i32;
    let f = clamped - whole; // |f| ≤ 1/2
    let mut p = 0.001_339_086_3_f32;
    p = madd::<FMA>(p, f, 0.009_676_032);
    p = madd::<FMA>(p, f, 0.055_503_57);
    p = madd::<FMA>(p, f, 0.240_221_07);
    p = madd::<FMA>(p, f, std::f32::consts::LN_2);
    p = madd::<FMA>(p, f, 1.000_000_1);
    let scale = f32::from_bits((whole_int.wrapping_add(127) as u32) << 23);
    if y < EXP2_FLUSH { 0.0 } else { p * scale }
}

/// `x^n` for `x` in [0, 1] and `n ≥ 0`; 0 for `x ≤ 0`, 1 at `x = 1`.
#[inline(always)]
pub fn pow01<const FMA: bool>(x: f32, n: f32) -> f32 {
    let safe = x.max(f32::MIN_POSITIVE);
    let r = exp2::<FMA>(n * log2::<FMA>(safe));
    if x > 0.0 { r.min(1.0) } else { 0.0 }
}

/// Largest shininess raised by repeated squaring ([`pow_int01`]); 8 bits.
pub const MAX_INT_EXPONENT: u32 = 255;

/// `x^n` for an integer `n ≤ 255` by square-and-multiply over a fixed eight bits, so
/// the loop unrolls and vectorises; exact to float rounding and cheaper than
/// `exp2(n·log2 x)`. Negative `x` gives 0 (the lobe is clamped first).
#[inline(always)]
pub fn pow_int01(x: f32, n: u32) -> f32 {
    let mut base = x.max(0.0);
    let mut result = 1.0;
    for bit in 0..8 {
        if n & (1 << bit) != 0 {
            result *= base;
        }
        base *= base;
    }
    result
}

/// How the specular power is evaluated for a frame's shininess.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Power {
    /// Integer exponent: repeated squaring.
    Int(u32),
    /// Any other exponent: `exp2(n·log2 x)`.
    Real(f32),
}

impl Power {
    /// The cheapest exact evaluation for shininess `n`.
    pub fn of(n: f32) -> Power {
        if n.fract() == 0.0 && (0.0..=MAX_INT_EXPONENT as f32).contains(&n) {
            Power::Int(n as u32)
        } else {
            Power::Real(n)
        }
    }

    /// `x^n` for `x ≤ 1`, 0 for `x ≤ 0`.
    #[inline(always)]
    pub fn apply<const FMA: bool>(self, x: f32) -> f32 {
        match self {
            Power::Int(n) => pow_int01(x, n),
            Power::Real(n) => pow01::<FMA>(x, n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn worst_relative_error<const FMA: bool>() -> f64 {
        let mut worst = 0.0f64;
        for n in [1.0f32, 5.0, 20.0, 30.0, 60.0, 128.0] {
            for i in 1..=10_000 {
                let x = i as f32 / 10_000.0;
                let exact = f64::from(x).powf(f64::from(n));
                let approx = f64::from(pow01::<FMA>(x, n));
                if exact > 1e-18 {
                    worst = worst.max((approx - exact).abs() / exact);
                }
            }
        }
        worst
    }

    #[test]
    fn pow_matches_std_closely() {
        // log2's absolute error is multiplied by n (up to 128 here) in the exponent.
        for worst in [
            worst_relative_error::<false>(),
            worst_relative_error::<true>(),
        ] {
            assert!(worst < 1e-4, "worst relative error {worst}");
        }
        assert_eq!(pow01::<false>(0.0, 30.0), 0.0);
        assert_eq!(pow01::<false>(1.0, 30.0), 1.0);
        assert_eq!(exp2::<false>(-200.0), 0.0);
        assert_eq!(log2::<false>(1.0), 0.0);
        assert!((log2::<true>(8.0) - 3.0).abs() < 1e-6);
    }

    #[test]
    fn integer_powers_are_exact_to_rounding() {
        for n in [0u32, 1, 2, 5, 30, 60, 128, 255] {
            for i in 0..=1000 {
                let x = i as f32 / 1000.0;
                let exact = f64::from(x).powi(n as i32);
                let got = f64::from(pow_int01(x, n));
                let tolerance = f64::from(n + 4) * 1.2e-7;
                assert!(
                    (got - exact).abs() <= tolerance * exact.max(1e-30),
                    "{x}^{n}: {got} vs {exact}"
                );
            }
        }
        assert_eq!(pow_int01(-0.5, 3), 0.0);
        assert_eq!(Power::of(30.0), Power::Int(30));
        assert_eq!(Power::of(30.5), Power::Real(30.5));
        assert_eq!(Power::of(300.0), Power::Real(300.0));
    }
}
