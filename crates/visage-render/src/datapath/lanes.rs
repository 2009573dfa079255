//! The fixed-point arithmetic of [`super::fixed`] in a chosen integer lane, for the
//! datapath mode's per-pixel paths: `i64` where a configuration's words and every
//! intermediate they form fit it (native arithmetic, no 128-bit compares), `i128`
//! otherwise. Each word's limits, scales and shifts are computed once; results,
//! overflow policy and counts are [`Word`]'s and [`Alu`](super::fixed::Alu)'s, bit for
//! bit.

use std::fmt::Debug;
use std::marker::PhantomData;
use std::ops::{Add, BitAnd, Mul, Neg, Shl, Shr, Sub};

use super::fixed::{Overflow, ShiftAdd, Tally, Word};

/// The integer a per-pixel path computes in.
pub(super) trait Lane:
    Copy
    + Debug
    + Default
    + Ord
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Neg<Output = Self>
    + BitAnd<Output = Self>
    + Shl<u32, Output = Self>
    + Shr<u32, Output = Self>
{
    /// Width in bits.
    const BITS: u32;
    /// `raw` in this type (the caller has checked that it fits).
    fn of(raw: i128) -> Self;
    /// The value as `i128`.
    fn raw(self) -> i128;
    /// Leading zero bits.
    fn leading_zeros(self) -> u32;
    /// The value as a table index (negative values give indices past any table, as
    /// `i128 as usize` does).
    fn index(self) -> usize;
    /// The value as `f64` (round to nearest, as `as` converts).
    fn to_f64(self) -> f64;
    /// Euclidean division.
    fn div_euclid(self, d: Self) -> Self;
    /// The value as a shift amount (the caller has clamped it to the lane's width).
    fn shift_amount(self) -> u32;
}

impl Lane for i64 {
    const BITS: u32 = 64;
    #[inline(always)]
    fn of(raw: i128) -> i64 {
        raw as i64
    }
    #[inline(always)]
    fn raw(self) -> i128 {
        i128::from(self)
    }
    #[inline(always)]
    fn leading_zeros(self) -> u32 {
        i64::leading_zeros(self)
    }
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn div_euclid(self, d: i64) -> i64 {
        i64::div_euclid(self, d)
    }
    #[inline(always)]
    fn shift_amount(self) -> u32 {
        self as u32
    }
}

impl Lane for i128 {
    const BITS: u32 = 128;
    #[inline(always)]
    fn of(raw: i128) -> i128 {
        raw
    }
    #[inline(always)]
    fn raw(self) -> i128 {
        self
    }
    #[inline(always)]
    fn leading_zeros(self) -> u32 {
        i128::leading_zeros(self)
    }
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn div_euclid(self, d: i128) -> i128 {
        i128::div_euclid(self, d)
    }
    #[inline(always)]
    fn shift_amount(self) -> u32 {
        self as u32
    }
}

/// A word's limits and overflow policy: [`Word::fit`] without recomputing the limits
/// per result.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Fit<T> {
    /// The smallest raw value.
    pub(super) min: T,
    /// The largest raw value.
    pub(super) max: T,
    wrap: bool,
    /// `2^bits − 1`: the bits a wrapped value keeps.
    mask: T,
    /// `2^bits`.
    modulus: T,
}

impl<T: Lane> Fit<T> {
    /// The limits of `word`.
    pub(super) fn of(word: Word) -> Fit<T> {
        let max = word.max_raw();
        Fit {
            min: T::of(-max - 1),
            max: T::of(max),
            wrap: word.overflow == Overflow::Wrap,
            mask: T::of((1i128 << word.bits()) - 1),
            modulus: T::of(1i128 << word.bits()),
        }
    }

    /// `v` brought into the word, `overflows` counting it if it did not fit.
    #[inline(always)]
    pub(super) fn fit(&self, v: T, overflows: &mut u64) -> T {
        if v >= self.min && v <= self.max {
            return v;
        }
        *overflows += 1;
        if self.wrap {
            self.wrapped(v)
        } else {
            self.saturated(v)
        }
    }

    /// Whether the word wraps (else it saturates).
    pub(super) fn wraps(&self) -> bool {
        self.wrap
    }

    /// 1 if `v` does not fit, else 0 (no branch, for loops over lanes).
    #[inline(always)]
    pub(super) fn outside(&self, v: T) -> u64 {
        u64::from((v < self.min) | (v > self.max))
    }

    /// `v` saturated: the fit of a saturating word (`v` itself when it fits).
    #[inline(always)]
    pub(super) fn saturated(&self, v: T) -> T {
        v.clamp(self.min, self.max)
    }

    /// `v`'s low bits as a two's-complement value: the fit of a wrapping word (`v`
    /// itself when it fits).
    #[inline(always)]
    pub(super) fn wrapped(&self, v: T) -> T {
        let m = v & self.mask;
        if m > self.max { m - self.modulus } else { m }
    }
}

/// [`Word::align`] into one word from a fixed number of fraction bits: a left shift,
/// or a right shift with its rounding half, then the fit.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Align<T> {
    left: u32,
    right: u32,
    half: T,
    /// The word aligned to.
    pub(super) fit: Fit<T>,
}

impl<T: Lane> Align<T> {
    /// Alignment into `word` from `from_frac` fraction bits.
    pub(super) fn new(word: Word, from_frac: u32) -> Align<T> {
        let (left, right) = if word.frac >= from_frac {
            (word.frac - from_frac, 0)
        } else {
            (0, from_frac - word.frac)
        };
        Align {
            left,
            right,
            half: if right > 0 {
                T::of(1 << (right - 1))
            } else {
                T::default()
            },
            fit: Fit::of(word),
        }
    }

    /// `raw` aligned and fitted.
    #[inline(always)]
    pub(super) fn apply(&self, raw: T, overflows: &mut u64) -> T {
        self.fit.fit(self.shifted(raw), overflows)
    }

    /// `raw` aligned, not yet fitted.
    #[inline(always)]
    pub(super) fn shifted(&self, raw: T) -> T {
        if self.right > 0 {
            (raw + self.half) >> self.right
        } else {
            raw << self.left
        }
    }
}

/// [`Word::quantise`] and [`Word::decode`] with the word's scale computed once, the
/// rounding (half away from zero) done without a call to `round` where the scaled value
/// is below `2^51` (larger and non-finite values take the word's own code), and the
/// division by the scale a multiplication by its exact inverse.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct Quantiser<T> {
    int: u32,
    frac: u32,
    overflow: Overflow,
    /// `2^frac`, as the word scales by it.
    scale: f64,
    /// `2^−frac` (exact, so multiplying by it is dividing by the scale).
    inverse: f64,
    /// The word's limits.
    pub(super) fit: Fit<T>,
}

impl<T: Lane> Quantiser<T> {
    /// The quantiser of `word`.
    pub(super) fn new(word: Word) -> Quantiser<T> {
        let scale = (word.frac as f64).exp2();
        Quantiser {
            int: word.int,
            frac: word.frac,
            overflow: word.overflow,
            scale,
            inverse: 1.0 / scale,
            fit: Fit::of(word),
        }
    }

    /// The nearest raw value of `v`, fitted; `tally` counts a value that did not fit.
    /// Below `2^51`, adding `1.5·2^52` rounds the scaled value to the nearest integer
    /// (ties to even) exactly and leaves it in the low bits of the sum, with no
    /// conversion instruction; a tie that went toward zero is then moved away from it,
    /// as `round` does.
    #[inline]
    pub(super) fn quantise(&self, v: f64, tally: &mut Tally) -> T {
        const LIMIT: f64 = 2_251_799_813_685_248.0;
        const MAGIC: f64 = 6_755_399_441_055_744.0;
        let scaled = v * self.scale;
        if scaled.abs() < LIMIT {
            let biased = scaled + MAGIC;
            let rest = scaled - (biased - MAGIC);
            let nearest = biased.to_bits() as i64 - MAGIC.to_bits() as i64;
            let away =
                i64::from(rest == 0.5 && scaled > 0.0) - i64::from(rest == -0.5 && scaled < 0.0);
            self.fit
                .fit(T::of(i128::from(nearest + away)), &mut tally.overflows)
        } else {
            let word = Word {
                int: self.int,
                frac: self.frac,
                overflow: self.overflow,
            };
            T::of(word.quantise_scaled(scaled, tally))
        }
    }

    /// The value of `raw`.
    #[inline(always)]
    pub(super) fn decode(&self, raw: T) -> f64 {
        raw.to_f64() * self.inverse
    }
}

/// [`Alu`](super::fixed::Alu) in lane `T`: the same operations and fits, counting only
/// the overflows (in the unit itself, a local the compiler keeps in a register). The
/// other counts do not depend on the data; the callers take them from a run of the
/// reference units.
pub(super) struct LaneAlu<T> {
    /// The word results are fitted to.
    pub(super) fit: Fit<T>,
    /// Results that did not fit.
    pub(super) overflows: u64,
}

impl<T: Lane> LaneAlu<T> {
    /// `⌊a · j · 2^−k⌋`, as [`Alu::mul_t`](super::fixed::Alu::mul_t).
    #[inline(always)]
    pub(super) fn mul_t(&mut self, a: T, j: T, k: u32) -> T {
        self.fit.fit((a * j) >> k, &mut self.overflows)
    }
}

impl<T: Lane> ShiftAdd for LaneAlu<T> {
    type V = T;
    #[inline(always)]
    fn zero(&mut self) -> T {
        T::default()
    }
    #[inline(always)]
    fn add(&mut self, a: T, b: T) -> T {
        self.fit.fit(a + b, &mut self.overflows)
    }
    #[inline(always)]
    fn sub(&mut self, a: T, b: T) -> T {
        self.fit.fit(a - b, &mut self.overflows)
    }
    #[inline(always)]
    fn neg(&mut self, a: T) -> T {
        self.fit.fit(-a, &mut self.overflows)
    }
    #[inline(always)]
    fn shl(&mut self, a: T, k: u32) -> T {
        self.fit.fit(a << k, &mut self.overflows)
    }
    #[inline(always)]
    fn shr(&mut self, a: T, k: u32) -> T {
        a >> k
    }
    #[inline(always)]
    fn div3(&mut self, x: T) -> T {
        let q = (T::of(2) * x + T::of(3)).div_euclid(T::of(6));
        self.fit.fit(q, &mut self.overflows)
    }
}

/// [`Alu`](super::fixed::Alu)'s operations in lane `T` without the fits: what the
/// coefficient unit computes where a range analysis shows no result of it can leave
/// its word (every fit the identity), so nothing is counted either.
pub(super) struct PlainAlu<T>(pub(super) PhantomData<T>);

impl<T: Lane> ShiftAdd for PlainAlu<T> {
    type V = T;
    #[inline(always)]
    fn zero(&mut self) -> T {
        T::default()
    }
    #[inline(always)]
    fn add(&mut self, a: T, b: T) -> T {
        a + b
    }
    #[inline(always)]
    fn sub(&mut self, a: T, b: T) -> T {
        a - b
    }
    #[inline(always)]
    fn neg(&mut self, a: T) -> T {
        -a
    }
    #[inline(always)]
    fn shl(&mut self, a: T, k: u32) -> T {
        a << k
    }
    #[inline(always)]
    fn shr(&mut self, a: T, k: u32) -> T {
        a >> k
    }
    #[inline(always)]
    fn div3(&mut self, x: T) -> T {
        (T::of(2) * x + T::of(3)).div_euclid(T::of(6))
    }
}
