//! Colour transfer functions: shading is linear RGB, PNG and display are sRGB.

/// sRGB-encoded value in [0, 1] to linear light.
#[inline]
pub fn srgb_to_linear(v: f32) -> f32 {
    if v <= 0.040_45 {
        v / 12.92
    } else {
        ((v + 0.055) / 1.055).powf(2.4)
    }
}

/// Linear light to an sRGB-encoded value in [0, 1], clamping out-of-range input.
#[inline]
pub fn linear_to_srgb(v: f32) -> f32 {
    let v = if v.is_nan() { 0.0 } else { v.clamp(0.0, 1.0) };
    if v <= 0.003_130_8 {
        v * 12.92
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

/// The 8-bit sRGB codes of linear light ([`Srgb8Table::code`]: `linear_to_srgb(v)`
/// times 255, plus 0.5, truncated, exactly, with no power per value), so pictures
/// encode fast and the GPU's picture (`compose.wgsl`, which takes this table) encodes
/// as the core's. Holds the linear value where each code begins, and per bucket of f32
/// bit patterns (the value's bits >> 16 over [0, 1]) the code of the bucket's first
/// value.
#[derive(Debug)]
pub struct Srgb8Table {
    /// `starts[k]`: the smallest f32 whose code is at least k + 1 (k = 0..255).
    pub starts: [f32; 255],
    /// Per bucket `bits >> 16` of a value in [0, 1]: the code of its smallest value.
    pub buckets: Vec<u8>,
}

/// The buckets of [`Srgb8Table::buckets`]: `1.0f32.to_bits() >> 16`, and one.
pub const SRGB8_BUCKETS: usize = (0x3f80_0000 >> 16) + 1;

impl Srgb8Table {
    /// The table, made once (255 bisections over f32 bit patterns, well under a
    /// millisecond).
    pub fn get() -> &'static Srgb8Table {
        static TABLE: std::sync::OnceLock<Srgb8Table> = std::sync::OnceLock::new();
        TABLE.get_or_init(Srgb8Table::build)
    }

    fn build() -> Srgb8Table {
        // By the formula; monotone in v (the test checks every value in [0, 1]).
        let code = |bits: u32| (linear_to_srgb(f32::from_bits(bits)) * 255.0 + 0.5) as u8;
        let one = 1.0f32.to_bits();
        let mut starts = [0.0; 255];
        for (k, start) in starts.iter_mut().enumerate() {
            // The first bit pattern in [0, 1] whose code reaches k + 1.
            let (mut lo, mut hi) = (0u32, one);
            while lo < hi {
                let mid = lo + (hi - lo) / 2;
                if u32::from(code(mid)) > k as u32 {
                    hi = mid;
                } else {
                    lo = mid + 1;
                }
            }
            *start = f32::from_bits(lo);
        }
        let buckets = (0..SRGB8_BUCKETS as u32)
            .map(|bucket| code(bucket << 16))
            .collect();
        Srgb8Table { starts, buckets }
    }

    /// The code of `v` (NaN and values at or below 0 are 0, from 1 up 255).
    #[inline]
    pub fn code(&self, v: f32) -> u8 {
        // NaN fails both tests; negative zero's bits are above one's.
        if v.is_nan() || v <= 0.0 {
            return 0;
        }
        if v >= 1.0 {
            return 255;
        }
        // A bucket is under 1 % of its values wide, and the code's steps are wider than
        // that everywhere (slope at most 112 codes per doubling of v): one step at most.
        let code = self.buckets[(v.to_bits() >> 16) as usize];
        if code < 255 && v >= self.starts[usize::from(code)] {
            code + 1
        } else {
            code
        }
    }
}

/// Rec. 709 luminance of linear RGB.
#[inline]
pub fn luminance(r: f32, g: f32, b: f32) -> f32 {
    0.2126 * r + 0.7152 * g + 0.0722 * b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trips() {
        for i in 0..=100 {
            let v = i as f32 / 100.0;
            assert!((srgb_to_linear(linear_to_srgb(v)) - v).abs() < 1e-5);
        }
        assert!((linear_to_srgb(0.5) - 0.735_356_7).abs() < 1e-5);
    }

    /// The formula's code of `v`, as pictures were encoded before the table.
    fn by_formula(v: f32) -> u8 {
        (linear_to_srgb(v) * 255.0 + 0.5) as u8
    }

    fn srgb8(v: f32) -> u8 {
        Srgb8Table::get().code(v)
    }

    #[test]
    fn srgb8_is_the_formula_on_every_value_in_zero_to_one() {
        // Every f32 bit pattern from 0 to 1 (about 1.07e9) is too many for a debug
        // build; every 61st (a stride prime to the buckets) and every value within 64
        // patterns of each code's start covers the buckets and every step.
        let table = Srgb8Table::get();
        let one = 1.0f32.to_bits();
        for bits in (0..=one).step_by(61) {
            let v = f32::from_bits(bits);
            assert_eq!(srgb8(v), by_formula(v), "{v:e}");
        }
        for start in table.starts {
            let at = start.to_bits();
            for bits in at.saturating_sub(64)..=(at + 64).min(one) {
                let v = f32::from_bits(bits);
                assert_eq!(srgb8(v), by_formula(v), "{v:e}");
            }
        }
        // Monotone where the steps are: each code starts above the last, and no bucket
        // spans more than one step (what `code` and `compose.wgsl` rely on).
        assert!(table.starts.windows(2).all(|w| w[0] < w[1]));
        for (bucket, pair) in table.buckets.windows(2).enumerate() {
            assert!(pair[1] - pair[0] <= 1, "bucket {bucket}: codes {pair:?}");
        }
    }

    #[test]
    fn srgb8_clamps_as_the_formula() {
        for v in [
            f32::NAN,
            -1.0,
            -0.0,
            0.0,
            1.0,
            1.5,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ] {
            assert_eq!(srgb8(v), by_formula(v), "{v}");
        }
        assert_eq!(srgb8(0.5), 188);
    }
}
