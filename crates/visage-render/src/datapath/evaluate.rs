//! The evaluation units: Horner's rule through one multiplier and one adder
//! (`paper.md` §4, Fig. 4), and forward differences through three adders.

use serde::Serialize;

use super::coefficients::Coefficients;
use super::fixed::{Alu, Tally, Word};

/// What the multiplier's operand multiplexer MX1 selects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Mx1 {
    /// Not used this step.
    Idle,
    /// Coefficient `A`.
    A,
    /// The register `RG`.
    Rg,
}

/// What the adder's operand multiplexer MX2 selects.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Mx2 {
    /// The register is loaded with `B` directly (step 1).
    LoadB,
    /// The multiplier's output.
    Mul,
    /// Coefficient `C`.
    C,
    /// Coefficient `D`.
    D,
}

/// The gate block BK on the adder's register operand.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Bk {
    /// Passes `RG`.
    Pass,
    /// Zeroes it.
    Zero,
}

/// One register transfer of the Horner unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub struct MicroStep {
    /// Pixel index in the interval (`t = pixel / w`).
    pub pixel: u32,
    /// Step 1–6 of the pixel.
    pub step: u8,
    /// MX1's selection.
    pub mx1: Mx1,
    /// MX2's selection.
    pub mx2: Mx2,
    /// BK's state.
    pub bk: Bk,
    /// The multiplier's output this step (0 when idle).
    pub mul: i128,
    /// The adder's output `Sm = BK(RG) + MX2`.
    pub sm: i128,
    /// The register after the step.
    pub rg: i128,
}

/// Register transfers (cycles) per pixel of the Horner unit.
pub const HORNER_STEPS_PER_PX: u64 = 6;

/// The Horner unit as a block: coefficient registers in, `RG` out, one multiplier
/// and one adder, [`HORNER_STEPS_PER_PX`] cycles a pixel.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct HornerUnit {
    /// The coefficient registers.
    pub coefficients: Coefficients,
    /// `t = j·2^−k`: the interval is `2^k` pixels.
    pub k: u32,
    /// The register: the last pixel's value.
    pub rg: i128,
}

impl HornerUnit {
    /// Multipliers in the unit.
    pub const MULTIPLIERS: u32 = 1;
    /// Adders in the unit.
    pub const ADDERS: u32 = 1;
    /// Registers: RG and the four coefficients.
    pub const REGISTERS: u32 = 5;

    /// Pixel `j`'s value, through the six register transfers.
    pub fn pixel(&mut self, alu: &mut Alu<'_>, j: u32, trace: Option<&mut Vec<MicroStep>>) -> i128 {
        self.rg = horner_pixel(alu, &self.coefficients, j, self.k, trace);
        self.rg
    }
}

/// `p(t)` at `t = j·2^−k` through the six register transfers of Fig. 4:
/// (1) RG ← B; (2) RG ← A·t + B; (3) RG ← RG·t; (4) RG ← RG + C; (5) RG ← RG·t;
/// (6) RG ← RG + D. Products are truncated to the word; `trace` receives each step.
pub fn horner_pixel(
    alu: &mut Alu<'_>,
    c: &Coefficients,
    j: u32,
    k: u32,
    mut trace: Option<&mut Vec<MicroStep>>,
) -> i128 {
    let jt = i128::from(j);
    let mut record = |step: u8, mx1: Mx1, mx2: Mx2, bk: Bk, mul: i128, sm: i128| {
        if let Some(t) = trace.as_deref_mut() {
            t.push(MicroStep {
                pixel: j,
                step,
                mx1,
                mx2,
                bk,
                mul,
                sm,
                rg: sm,
            });
        }
    };
    let rg = c.b;
    record(1, Mx1::Idle, Mx2::LoadB, Bk::Zero, 0, rg);
    let mul = alu.mul_t(c.a, jt, k);
    let rg = alu.add(rg, mul);
    record(2, Mx1::A, Mx2::Mul, Bk::Pass, mul, rg);
    let mul = alu.mul_t(rg, jt, k);
    let rg = alu.add(0, mul);
    record(3, Mx1::Rg, Mx2::Mul, Bk::Zero, mul, rg);
    let rg = alu.add(rg, c.c);
    record(4, Mx1::Idle, Mx2::C, Bk::Pass, 0, rg);
    let mul = alu.mul_t(rg, jt, k);
    let rg = alu.add(0, mul);
    record(5, Mx1::Rg, Mx2::Mul, Bk::Zero, mul, rg);
    let rg = alu.add(rg, c.d);
    record(6, Mx1::Idle, Mx2::D, Bk::Pass, 0, rg);
    rg
}

/// The forward-difference unit: `v += d1; d1 += d2; d2 += d3`, one pixel per step.
/// With `t = j·2^−k` every product by the step `h = 2^−k` is a shift, so the
/// accumulators carry `3k` guard bits and hold `p(j·h)` exactly; no multiplier.
#[derive(Clone, Copy, Debug, Serialize)]
pub struct ForwardDifferences {
    /// `p` at the current pixel, with `3k` guard bits.
    pub v: i128,
    /// First difference.
    pub d1: i128,
    /// Second difference.
    pub d2: i128,
    /// Third difference (constant).
    pub d3: i128,
    /// Guard bits: `3k`.
    pub guard: u32,
    /// The accumulators' word (the internal word plus the guard bits).
    pub word: Word,
}

/// Cycles the forward-difference unit spends per pixel.
pub const FD_CYCLES_PER_PX: u64 = 1;

impl ForwardDifferences {
    /// Adders in the unit (no multiplier).
    pub const ADDERS: u32 = 3;
    /// Registers: `v`, `d1`, `d2`, `d3`.
    pub const REGISTERS: u32 = 4;

    /// Set-up from the coefficients for the step `h = 2^−k` (shifts and adds only):
    /// `d1 = A h³ + B h² + C h`, `d2 = 6A h³ + 2B h²`, `d3 = 6A h³`, `v = D`.
    pub fn new(c: &Coefficients, k: u32, internal: Word, tally: &mut Tally) -> ForwardDifferences {
        let guard = 3 * k;
        let word = Word {
            frac: internal.frac + guard,
            ..internal
        };
        let mut alu = Alu { word, tally };
        let b_h2 = alu.shl(c.b, k);
        let c_h1 = alu.shl(c.c, 2 * k);
        let s = alu.add(c.a, b_h2);
        let d1 = alu.add(s, c_h1);
        let a2 = alu.shl(c.a, 1);
        let a4 = alu.shl(c.a, 2);
        let d3 = alu.add(a4, a2);
        let b2_h2 = alu.shl(c.b, k + 1);
        let d2 = alu.add(d3, b2_h2);
        let v = alu.shl(c.d, guard);
        ForwardDifferences {
            v,
            d1,
            d2,
            d3,
            guard,
            word,
        }
    }

    /// The current pixel's value in the internal word (guard bits truncated), then
    /// one step on to the next pixel.
    pub fn step(&mut self, tally: &mut Tally) -> i128 {
        let out = self.v >> self.guard;
        let mut alu = Alu {
            word: self.word,
            tally,
        };
        self.v = alu.add(self.v, self.d1);
        self.d1 = alu.add(self.d1, self.d2);
        self.d2 = alu.add(self.d2, self.d3);
        out
    }
}
