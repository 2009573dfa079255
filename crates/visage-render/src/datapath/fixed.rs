//! Fixed-point words with widths chosen at run time.
//!
//! Hand-written rather than the `fixed` crate: that crate fixes widths and fraction
//! bits at compile time, and the datapath's word widths are run-time parameters. Raw
//! values are `i128`, wide enough for every word the model allows (at most 40
//! fraction bits plus 3·log2(1024) guard bits of the forward-difference accumulators).

use serde::{Deserialize, Serialize};

/// What a word does with a result that does not fit.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Overflow {
    /// Clamp to the largest or smallest value (the default).
    #[default]
    Saturate,
    /// Keep the low bits (two's-complement wrap-around).
    Wrap,
}

impl std::str::FromStr for Overflow {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "saturate" => Ok(Overflow::Saturate),
            "wrap" => Ok(Overflow::Wrap),
            other => Err(format!(
                "unknown overflow policy '{other}' (expected saturate or wrap)"
            )),
        }
    }
}

/// A signed two's-complement word: sign, `int` integer bits, `frac` fraction bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Word {
    /// Integer bits (without the sign).
    pub int: u32,
    /// Fraction bits.
    pub frac: u32,
    /// Overflow policy.
    pub overflow: Overflow,
}

impl Word {
    /// Total width in bits, sign included.
    pub fn bits(&self) -> u32 {
        1 + self.int + self.frac
    }

    /// The largest raw value.
    pub fn max_raw(&self) -> i128 {
        (1i128 << (self.int + self.frac)) - 1
    }

    /// `raw` brought into the word by its overflow policy; counts overflows.
    pub fn fit(&self, raw: i128, tally: &mut Tally) -> i128 {
        let (max, min) = (self.max_raw(), -self.max_raw() - 1);
        if (min..=max).contains(&raw) {
            return raw;
        }
        tally.overflows += 1;
        match self.overflow {
            Overflow::Saturate => raw.clamp(min, max),
            Overflow::Wrap => {
                let bits = self.bits();
                let m = raw & ((1i128 << bits) - 1);
                if m > max { m - (1i128 << bits) } else { m }
            }
        }
    }

    /// The nearest raw value of `v` (halves away from zero), fitted.
    pub fn quantise(&self, v: f64, tally: &mut Tally) -> i128 {
        self.quantise_scaled(v * (self.frac as f64).exp2(), tally)
    }

    /// [`Word::quantise`] of a value already multiplied by `2^frac`.
    pub(super) fn quantise_scaled(&self, scaled: f64, tally: &mut Tally) -> i128 {
        let scaled = scaled.round();
        let raw = if scaled.is_finite() {
            scaled.clamp(-1e36, 1e36) as i128
        } else {
            0
        };
        self.fit(raw, tally)
    }

    /// The value of `raw`.
    pub fn decode(&self, raw: i128) -> f64 {
        raw as f64 / (self.frac as f64).exp2()
    }

    /// `raw` in this word's fraction bits brought to `frac` fraction bits: a wiring
    /// shift to the left, or to the right with rounding (half up), then fitted.
    pub fn align(&self, raw: i128, from_frac: u32, tally: &mut Tally) -> i128 {
        let v = if self.frac >= from_frac {
            raw << (self.frac - from_frac)
        } else {
            let s = from_frac - self.frac;
            (raw + (1i128 << (s - 1))) >> s
        };
        self.fit(v, tally)
    }

    /// The two's-complement bits of `raw` in this word, most significant first.
    pub fn bit_string(&self, raw: i128) -> impl Iterator<Item = bool> + use<> {
        twos_complement_bits(self.bits(), raw)
    }
}

/// The low `width` two's-complement bits of `raw`, most significant first (for
/// traces of words and of plain counters).
pub(crate) fn twos_complement_bits(width: u32, raw: i128) -> impl Iterator<Item = bool> {
    (0..width).rev().map(move |b| (raw >> b) & 1 == 1)
}

/// Operations a unit performed, counted as they happen.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Tally {
    /// Additions and subtractions (negations too: an inverter and a carry-in).
    pub adds: u64,
    /// Shifts (wiring in hardware, free; counted to show where they are).
    pub shifts: u64,
    /// Multiplications.
    pub muls: u64,
    /// Divisions by a real divider (the `exact` /3 only).
    pub divs: u64,
    /// Results that did not fit their word.
    pub overflows: u64,
}

impl Tally {
    /// Adds `other`'s counts to these.
    pub fn accumulate(&mut self, other: &Tally) {
        self.adds += other.adds;
        self.shifts += other.shifts;
        self.muls += other.muls;
        self.divs += other.divs;
        self.overflows += other.overflows;
    }
}

/// The operations the shift-and-add units are wired from, so one description of a
/// unit both computes it ([`Alu`], raw values) and writes its Verilog
/// (the `visage-rtl` crate, wire names).
pub trait ShiftAdd {
    /// A value: a raw number, or the wire that carries it.
    type V: Copy;
    /// The constant zero.
    fn zero(&mut self) -> Self::V;
    /// `a + b`, fitted.
    fn add(&mut self, a: Self::V, b: Self::V) -> Self::V;
    /// `a − b`, fitted.
    fn sub(&mut self, a: Self::V, b: Self::V) -> Self::V;
    /// `−a`, fitted.
    fn neg(&mut self, a: Self::V) -> Self::V;
    /// `a · 2^k`, fitted.
    fn shl(&mut self, a: Self::V, k: u32) -> Self::V;
    /// `⌊a · 2^−k⌋`, not fitted (it cannot overflow).
    fn shr(&mut self, a: Self::V, k: u32) -> Self::V;
    /// `x/3` by a real divider, rounded to nearest (halves up), fitted.
    fn div3(&mut self, x: Self::V) -> Self::V;
}

impl ShiftAdd for Alu<'_> {
    type V = i128;
    fn zero(&mut self) -> i128 {
        0
    }
    fn add(&mut self, a: i128, b: i128) -> i128 {
        Alu::add(self, a, b)
    }
    fn sub(&mut self, a: i128, b: i128) -> i128 {
        Alu::sub(self, a, b)
    }
    fn neg(&mut self, a: i128) -> i128 {
        Alu::neg(self, a)
    }
    fn shl(&mut self, a: i128, k: u32) -> i128 {
        Alu::shl(self, a, k)
    }
    fn shr(&mut self, a: i128, k: u32) -> i128 {
        Alu::shr(self, a, k)
    }
    fn div3(&mut self, x: i128) -> i128 {
        self.tally.divs += 1;
        let q = (2 * x + 3).div_euclid(6);
        self.word.fit(q, self.tally)
    }
}

/// Arithmetic in one word, counting every operation into a tally.
pub struct Alu<'t> {
    /// The word results are fitted to.
    pub word: Word,
    /// Where operations are counted.
    pub tally: &'t mut Tally,
}

impl Alu<'_> {
    /// `a + b`.
    pub fn add(&mut self, a: i128, b: i128) -> i128 {
        self.tally.adds += 1;
        self.word.fit(a + b, self.tally)
    }

    /// `a − b`.
    pub fn sub(&mut self, a: i128, b: i128) -> i128 {
        self.tally.adds += 1;
        self.word.fit(a - b, self.tally)
    }

    /// `−a`.
    pub fn neg(&mut self, a: i128) -> i128 {
        self.tally.adds += 1;
        self.word.fit(-a, self.tally)
    }

    /// `a · 2^k` (wiring).
    pub fn shl(&mut self, a: i128, k: u32) -> i128 {
        self.tally.shifts += 1;
        self.word.fit(a << k, self.tally)
    }

    /// `⌊a · 2^−k⌋` (wiring; the dropped bits are truncated, as an arithmetic shift).
    pub fn shr(&mut self, a: i128, k: u32) -> i128 {
        self.tally.shifts += 1;
        a >> k
    }

    /// `⌊a · j · 2^−k⌋`: the multiplier with an operand `t = j·2^−k`, truncated.
    pub fn mul_t(&mut self, a: i128, j: i128, k: u32) -> i128 {
        self.tally.muls += 1;
        self.word.fit((a * j) >> k, self.tally)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_saturate_or_wrap_and_count_overflows() {
        let mut tally = Tally::default();
        let sat = Word {
            int: 1,
            frac: 2,
            overflow: Overflow::Saturate,
        };
        assert_eq!(sat.bits(), 4);
        assert_eq!(sat.fit(9, &mut tally), 7);
        assert_eq!(sat.fit(-9, &mut tally), -8);
        let wrap = Word {
            overflow: Overflow::Wrap,
            ..sat
        };
        assert_eq!(wrap.fit(9, &mut tally), -7);
        assert_eq!(wrap.fit(-9, &mut tally), 7);
        assert_eq!(tally.overflows, 4);
        assert_eq!(sat.fit(5, &mut tally), 5);
        assert_eq!(tally.overflows, 4);
    }

    #[test]
    fn quantise_decode_and_align_round_trip() {
        let mut tally = Tally::default();
        let w = Word {
            int: 3,
            frac: 8,
            overflow: Overflow::Saturate,
        };
        assert_eq!(w.quantise(0.5, &mut tally), 128);
        assert_eq!(w.decode(w.quantise(-1.25, &mut tally)), -1.25);
        let wide = Word { frac: 12, ..w };
        assert_eq!(wide.align(128, 8, &mut tally), 2048);
        assert_eq!(w.align(2048 + 8, 12, &mut tally), 129);
        assert_eq!(w.bit_string(-1).filter(|b| *b).count(), 12);
    }
}
