//! The bit-accurate Phong unit's program compiled once per configuration: the SSA
//! operations of [`PhongDatapath`] become a flat list of instructions with their
//! operands resolved (registers renumbered so each instruction's sources lie below its
//! destination, constants in a table spread across the batch once), the dot products
//! and the multiply-accumulates fused into one instruction each, and the words' limits
//! precomputed. The program runs over a batch of [`LANES`] pixels side by side: each
//! instruction is one loop over the batch (vector instructions where the machine has
//! them), so the pixels' dependency chains overlap and the dispatch is paid once per
//! batch rather than per pixel. Where a range analysis of the program shows every
//! product, sum and shift of the configuration fits 64 bits, it computes in `i64`;
//! otherwise in `i128`, as the interpreter does. Results, overflows and operation
//! counts are the interpreter's, bit for bit (the interpreter stays: the schedules,
//! traces and the RTL's vectors run it, and the tests hold the two together).

use std::cell::Cell;
use std::thread::LocalKey;

use super::fixed::{Tally, Word};
use super::lanes::{Align, Fit, Lane, Quantiser};
use super::phong_datapath::{Op, Operand, PhongDatapath};

/// Pixels a batch runs side by side.
const LANES: usize = 32;

/// One register across the batch.
type Chunk<T> = [T; LANES];

/// Where an instruction's operand comes from.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Src {
    /// A register (below the instruction's destination).
    Reg(u32),
    /// A constant of the program's table, spread across the batch once.
    Const(u32),
}

/// One instruction: an [`Op`] with its operands resolved. A multi-output operation
/// writes consecutive registers from `d`.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Instr {
    /// `d = fit((a·b) >> shift)`.
    Mul { d: u32, a: Src, b: Src, shift: u32 },
    /// `d = fit((a·b) >> max(0, frac + e))`.
    MulScaled { d: u32, a: Src, b: Src, e: u32 },
    /// A multiply and the add that takes its product as its (gated) second operand,
    /// fused (the product read nowhere else): `p = fit((a·b) >> shift)`,
    /// `d = fit(acc ± (g > 0 ? p : 0))`, both fits counted.
    MulAdd {
        d: u32,
        a: Src,
        b: Src,
        shift: u32,
        acc: Src,
        sub: bool,
        gate: Option<u32>,
    },
    /// Three multiplies and the two adds that sum them, fused (their intermediate
    /// registers read nowhere else): `p_k = fit((a_k·b_k) >> shift)`,
    /// `d = fit(fit(p_0 + p_1) + p_2)`, each fit counted.
    Dot3 {
        d: u32,
        a: [Src; 3],
        b: [Src; 3],
        shift: u32,
    },
    /// `d = fit(a ± (g > 0 ? b : 0))`, ungated without `g`.
    Add {
        d: u32,
        a: Src,
        b: Src,
        sub: bool,
        gate: Option<u32>,
    },
    /// `s = m·4^e`: `e`, `m` and `z = (s ≤ 0)` into `d`, `d + 1`, `d + 2`.
    Normalise { d: u32, s: u32 },
    /// `d = seed_rom[m >> seed_shift]`.
    Seed { d: u32, m: u32 },
    /// `d = clamp(a, 0, 1)`.
    Clamp { d: u32, a: u32 },
    /// The table value, slope and fraction of `x` into `d`, `d + 1`, `d + 2`.
    PowerTable { d: u32, x: u32 },
    /// `d = z ? 0 : fit_out(align(a))`.
    Output { d: u32, a: u32, z: u32 },
}

/// The compiled program in lane `T`.
#[derive(Clone, Debug, Default, PartialEq)]
pub(super) struct Program<T> {
    instrs: Vec<Instr>,
    /// The constants the instructions read, each spread across a batch.
    constants: Vec<Chunk<T>>,
    /// Registers of the renumbered file: the three inputs first, then every
    /// destination in program order.
    registers: usize,
    outputs: [u32; 2],
    internal: Fit<T>,
    normal: Quantiser<T>,
    /// The output rounder, from the internal word's fraction bits.
    output: Align<T>,
    /// The output word's decoding.
    output_word: Quantiser<T>,
    /// Fraction bits of the internal word.
    frac: u32,
    /// `2^frac` (the clamp's upper end).
    one: T,
    seed_rom: Vec<T>,
    seed_shift: u32,
    power_rom: Vec<(T, T)>,
    power_low: u32,
    /// `2^power_low − 1`: the fraction bits below the power table's index.
    power_fraction: T,
    /// Operations per pixel: the interpreter counts them one by one, the same every
    /// pixel.
    muls: u64,
    adds: u64,
    shifts: u64,
}

/// The compiled form of a [`PhongDatapath`]'s program.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum CompiledPhong {
    /// Every intermediate fits `i64`.
    Narrow(Program<i64>),
    /// Wide words: `i128`, as the interpreter.
    Wide(Program<i128>),
}

/// An empty program: what [`PhongDatapath::new`] holds until it has compiled its own.
impl Default for CompiledPhong {
    fn default() -> CompiledPhong {
        CompiledPhong::Wide(Program::default())
    }
}

impl CompiledPhong {
    /// Compiles `unit`'s operations (program order: SSA, so any order that respects
    /// the dependencies gives the same results).
    pub(super) fn new(unit: &PhongDatapath) -> CompiledPhong {
        if fits_i64(unit) {
            CompiledPhong::Narrow(Program::new(unit))
        } else {
            CompiledPhong::Wide(Program::new(unit))
        }
    }

    /// Runs the program on a raw normal in the normal word: [`PhongDatapath::shade_sequential`]'s
    /// outputs and counts. A component outside the normal word goes to the interpreter.
    pub(super) fn shade_raw(
        &self,
        unit: &PhongDatapath,
        n: [i128; 3],
        tally: &mut Tally,
    ) -> [i128; 2] {
        match self {
            CompiledPhong::Narrow(p) => p.shade_raw(unit, n, tally),
            CompiledPhong::Wide(p) => p.shade_raw(unit, n, tally),
        }
    }

    /// Shades each of `normals` (f64, quantised first) as [`PhongDatapath::shade`] does,
    /// handing `each` its index and the diffuse and specular intensities.
    pub(super) fn shade_each(
        &self,
        normals: impl IntoIterator<Item = [f64; 3]>,
        tally: &mut Tally,
        each: impl FnMut(usize, [f64; 2]),
    ) {
        match self {
            CompiledPhong::Narrow(p) => p.shade_each(normals, tally, each),
            CompiledPhong::Wide(p) => p.shade_each(normals, tally, each),
        }
    }
}

/// Whether every value the program forms fits `i64`: a range analysis over the
/// operations, each register bounded by its word (or its table's or constant's
/// largest magnitude), each product, sum and rounding shift checked against `2^62`.
fn fits_i64(unit: &PhongDatapath) -> bool {
    let limit = 1u128 << 62;
    let magnitude = |w: Word| 1u128 << (w.int + w.frac);
    let internal = unit.config.internal_word();
    let frac = internal.frac;
    let out = unit.config.output_word();
    let mut bound = vec![0u128; unit.registers];
    for &r in &unit.inputs {
        bound[r] = magnitude(unit.normal_word());
    }
    let mut fits = magnitude(internal) < limit;
    for op in &unit.ops {
        let val = |o: Operand, bound: &[u128]| match o {
            Operand::Reg(r) => bound[r],
            Operand::Const(c) => c.unsigned_abs(),
        };
        match *op {
            Op::Mul { d, a, b, .. } | Op::MulScaled { d, a, b, .. } => {
                fits &= val(a, &bound).saturating_mul(val(b, &bound)) < limit;
                bound[d] = magnitude(internal);
            }
            Op::Add { d, a, b, .. } => {
                fits &= val(a, &bound).saturating_add(val(b, &bound)) < limit;
                bound[d] = magnitude(internal);
            }
            Op::Normalise { s, e, m, z } => {
                // `e` is half a shift of at most 127 bits; `m` is `s` shifted right, or
                // below `2^frac` when shifted left.
                bound[e] = 64;
                bound[m] = bound[s].max(1 << frac);
                bound[z] = 1;
            }
            Op::Seed { d, .. } => bound[d] = largest(unit.seed_rom.iter().copied()),
            Op::Clamp { d, .. } => bound[d] = 1 << frac,
            Op::PowerTable { t, s, f, .. } => {
                bound[t] = largest(unit.power_rom.iter().map(|p| p.0));
                bound[s] = largest(unit.power_rom.iter().map(|p| p.1));
                bound[f] = 1 << (frac - unit.power_bits);
            }
            Op::Output { d, a, .. } => {
                fits &= if out.frac >= frac {
                    bound[a].checked_shl(out.frac - frac).unwrap_or(u128::MAX) < limit
                } else {
                    bound[a].saturating_add(1 << (frac - out.frac - 1)) < limit
                };
                bound[d] = magnitude(out);
            }
        }
    }
    fits
}

/// The largest magnitude among `values` (0 for none).
fn largest(values: impl Iterator<Item = i128>) -> u128 {
    values.map(i128::unsigned_abs).max().unwrap_or(0)
}

/// Register index as the instructions hold it (a file of `2^32` registers could not be
/// allocated, so every index fits).
fn reg(r: usize) -> u32 {
    r as u32
}

/// The index of `c` in `constants`, appended if it is not there yet.
fn intern(constants: &mut Vec<i128>, c: i128) -> u32 {
    let k = constants.iter().position(|&k| k == c).unwrap_or_else(|| {
        constants.push(c);
        constants.len() - 1
    });
    reg(k)
}

/// Operand `s` across the batch: its register's lanes, or its constant's.
#[inline(always)]
fn source<'a, T: Lane>(head: &'a [Chunk<T>], constants: &'a [Chunk<T>], s: Src) -> &'a Chunk<T> {
    match s {
        Src::Reg(r) => &head[r as usize],
        Src::Const(k) => &constants[k as usize],
    }
}

/// `v` fitted (wrapped with `WRAP`, else saturated); its overflow, where `counted`,
/// added to `overflows` with `EXACT`, else or-ed into it (a cheaper reduction:
/// overflows are rare, and a batch that has one is run again to count them).
#[inline(always)]
fn fitted<T: Lane, const EXACT: bool, const WRAP: bool>(
    fit: &Fit<T>,
    v: T,
    counted: bool,
    overflows: &mut u64,
) -> T {
    let outside = fit.outside(v) & u64::from(counted);
    if EXACT {
        *overflows += outside;
    } else {
        *overflows |= outside;
    }
    if WRAP {
        fit.wrapped(v)
    } else {
        fit.saturated(v)
    }
}

/// `d[i] = fit(value(i))` across the batch; returns the first `live` lanes' overflows
/// ([`fitted`]).
#[inline(always)]
fn fit_lanes<T: Lane, const EXACT: bool>(
    fit: &Fit<T>,
    live: usize,
    d: &mut Chunk<T>,
    value: impl Fn(usize) -> T,
) -> u64 {
    let mut overflows = 0;
    if fit.wraps() {
        for (i, d) in d.iter_mut().enumerate() {
            *d = fitted::<T, EXACT, true>(fit, value(i), i < live, &mut overflows);
        }
    } else {
        for (i, d) in d.iter_mut().enumerate() {
            *d = fitted::<T, EXACT, false>(fit, value(i), i < live, &mut overflows);
        }
    }
    overflows
}

/// [`Instr::MulAdd`] across the batch (`[a, b, acc]` its operands); returns the first
/// `live` lanes' overflows.
#[inline(always)]
fn mul_add_lanes<T: Lane, const EXACT: bool, const WRAP: bool>(
    fit: &Fit<T>,
    live: usize,
    d: &mut Chunk<T>,
    [a, b, acc]: [&Chunk<T>; 3],
    shift: u32,
    sub: bool,
    gate: Option<&Chunk<T>>,
) -> u64 {
    let zero = T::default();
    let mut overflows = 0;
    for (i, d) in d.iter_mut().enumerate() {
        let counted = i < live;
        let p = fitted::<T, EXACT, WRAP>(fit, (a[i] * b[i]) >> shift, counted, &mut overflows);
        let p = match gate {
            Some(g) if g[i] <= zero => zero,
            _ => p,
        };
        let sum = if sub { acc[i] - p } else { acc[i] + p };
        *d = fitted::<T, EXACT, WRAP>(fit, sum, counted, &mut overflows);
    }
    overflows
}

/// [`Instr::Dot3`] across the batch; returns the first `live` lanes' overflows.
#[inline(always)]
fn dot3_lanes<T: Lane, const EXACT: bool, const WRAP: bool>(
    fit: &Fit<T>,
    live: usize,
    d: &mut Chunk<T>,
    a: [&Chunk<T>; 3],
    b: [&Chunk<T>; 3],
    shift: u32,
) -> u64 {
    let mut overflows = 0;
    for (i, d) in d.iter_mut().enumerate() {
        let counted = i < live;
        let mut fit = |v: T| fitted::<T, EXACT, WRAP>(fit, v, counted, &mut overflows);
        let p0 = fit((a[0][i] * b[0][i]) >> shift);
        let p1 = fit((a[1][i] * b[1][i]) >> shift);
        let p2 = fit((a[2][i] * b[2][i]) >> shift);
        let s = fit(p0 + p1);
        *d = fit(s + p2);
    }
    overflows
}

/// A multiply at `ops[i]` whose product only the add at `ops[i + 1]` reads, as its
/// second operand (`reads` counts each register's readers): the add, with the
/// multiply's operands and shift.
fn mul_add_at(ops: &[Op], i: usize, reads: &[usize]) -> Option<(Op, Operand, Operand, u32)> {
    match *ops.get(i..i + 2)? {
        [
            Op::Mul { d: p, a, b, shift },
            add @ Op::Add {
                b: Operand::Reg(q), ..
            },
        ] if q == p && reads[p] == 1 => Some((add, a, b, shift)),
        _ => None,
    }
}

/// The operands and shift of a dot product at `ops[i..i + 5]`: three multiplies by the
/// same shift, the first two products summed, then the third, the products and their
/// partial sum read by nothing else (`reads` counts each register's readers).
fn dot3_at(
    ops: &[Op],
    i: usize,
    reads: &[usize],
) -> Option<(usize, [Operand; 3], [Operand; 3], u32)> {
    let Some(
        &[
            Op::Mul {
                d: p0,
                a: a0,
                b: b0,
                shift,
            },
            Op::Mul {
                d: p1,
                a: a1,
                b: b1,
                shift: shift1,
            },
            Op::Mul {
                d: p2,
                a: a2,
                b: b2,
                shift: shift2,
            },
            Op::Add {
                d: s,
                a: Operand::Reg(s0),
                b: Operand::Reg(s1),
                sub: false,
                gate: None,
            },
            Op::Add {
                d,
                a: Operand::Reg(t0),
                b: Operand::Reg(t1),
                sub: false,
                gate: None,
            },
        ],
    ) = ops.get(i..i + 5)
    else {
        return None;
    };
    let single = [p0, p1, p2, s].iter().all(|&r| reads[r] == 1);
    let wired = (s0, s1, t0, t1) == (p0, p1, s, p2);
    (single && wired && shift1 == shift && shift2 == shift).then_some((
        d,
        [a0, a1, a2],
        [b0, b1, b2],
        shift,
    ))
}

/// A lane whose register files are kept per thread, so a batch allocates nothing.
pub(super) trait FileLane: Lane {
    /// Runs `f` on this thread's file of at least `registers` registers.
    fn with_file<R>(registers: usize, f: impl FnOnce(&mut [Chunk<Self>]) -> R) -> R;
}

thread_local! {
    static NARROW_FILE: Cell<Vec<Chunk<i64>>> = const { Cell::new(Vec::new()) };
    static WIDE_FILE: Cell<Vec<Chunk<i128>>> = const { Cell::new(Vec::new()) };
}

/// Runs `f` on the file `key` holds, grown to `registers` (taken out for the call, so
/// a nested call gets a file of its own).
fn with_file<T: Lane, R>(
    key: &'static LocalKey<Cell<Vec<Chunk<T>>>>,
    registers: usize,
    f: impl FnOnce(&mut [Chunk<T>]) -> R,
) -> R {
    let mut file = key.take();
    if file.len() < registers {
        file.resize(registers, [T::default(); LANES]);
    }
    let result = f(&mut file[..registers]);
    key.set(file);
    result
}

impl FileLane for i64 {
    fn with_file<R>(registers: usize, f: impl FnOnce(&mut [Chunk<i64>]) -> R) -> R {
        with_file(&NARROW_FILE, registers, f)
    }
}

impl FileLane for i128 {
    fn with_file<R>(registers: usize, f: impl FnOnce(&mut [Chunk<i128>]) -> R) -> R {
        with_file(&WIDE_FILE, registers, f)
    }
}

/// One batch of `program` on `live` pixels ([`run`]): the overflows, counted by a
/// second run where the first saw any.
fn run_batch<T: Lane>(program: &Program<T>, file: &mut [Chunk<T>], live: usize) -> u64 {
    match run::<T, false>(program, file, live) {
        0 => 0,
        _ => run::<T, true>(program, file, live),
    }
}

impl<T: Lane> Program<T> {
    fn new(unit: &PhongDatapath) -> Program<T> {
        let internal = unit.config.internal_word();
        let frac = internal.frac;
        let out = unit.config.output_word();
        // Renumbering: the inputs, then each operation's destinations in program
        // order, so every source lies below the destination that reads it.
        let mut renamed: Vec<Option<u32>> = vec![None; unit.registers];
        for (k, &r) in unit.inputs.iter().enumerate() {
            renamed[r] = Some(reg(k));
        }
        let mut registers = unit.inputs.len();
        let mut define = |old: &[usize], renamed: &mut Vec<Option<u32>>| {
            let first = reg(registers);
            for &r in old {
                renamed[r] = Some(reg(registers));
                registers += 1;
            }
            first
        };
        let name = |r: usize, renamed: &[Option<u32>]| {
            renamed[r].expect("the program reads a register before it is written")
        };
        let mut constants: Vec<i128> = Vec::new();
        let mut src = |o: Operand, renamed: &[Option<u32>]| match o {
            Operand::Reg(r) => Src::Reg(name(r, renamed)),
            Operand::Const(c) => Src::Const(intern(&mut constants, c)),
        };
        // Each register's readers (the outputs count as one each).
        let mut reads = vec![0usize; unit.registers];
        for r in unit.ops.iter().flat_map(Op::sources).chain(unit.outputs) {
            reads[r] += 1;
        }
        let (mut muls, mut adds, mut shifts) = (0, 0, 0);
        let mut instrs = Vec::with_capacity(unit.ops.len());
        let mut i = 0;
        while i < unit.ops.len() {
            let r = &mut renamed;
            if let Some((d, a, b, shift)) = dot3_at(&unit.ops, i, &reads) {
                muls += 3;
                adds += 2;
                let (a, b) = (a.map(|o| src(o, r)), b.map(|o| src(o, r)));
                instrs.push(Instr::Dot3 {
                    d: define(&[d], r),
                    a,
                    b,
                    shift,
                });
                i += 5;
                continue;
            }
            if let Some((
                Op::Add {
                    d,
                    a: acc,
                    sub,
                    gate,
                    ..
                },
                a,
                b,
                shift,
            )) = mul_add_at(&unit.ops, i, &reads)
            {
                muls += 1;
                adds += 1;
                let (a, b, acc) = (src(a, r), src(b, r), src(acc, r));
                let gate = gate.map(|g| name(g, r));
                instrs.push(Instr::MulAdd {
                    d: define(&[d], r),
                    a,
                    b,
                    shift,
                    acc,
                    sub,
                    gate,
                });
                i += 2;
                continue;
            }
            let op = &unit.ops[i];
            i += 1;
            instrs.push(match *op {
                Op::Mul { d, a, b, shift } => {
                    muls += 1;
                    let (a, b) = (src(a, r), src(b, r));
                    Instr::Mul {
                        d: define(&[d], r),
                        a,
                        b,
                        shift,
                    }
                }
                Op::MulScaled { d, a, b, e } => {
                    muls += 1;
                    shifts += 1;
                    let (a, b, e) = (src(a, r), src(b, r), name(e, r));
                    Instr::MulScaled {
                        d: define(&[d], r),
                        a,
                        b,
                        e,
                    }
                }
                Op::Add { d, a, b, sub, gate } => {
                    adds += 1;
                    let (a, b, gate) = (src(a, r), src(b, r), gate.map(|g| name(g, r)));
                    Instr::Add {
                        d: define(&[d], r),
                        a,
                        b,
                        sub,
                        gate,
                    }
                }
                Op::Normalise { s, e, m, z } => {
                    let s = name(s, r);
                    Instr::Normalise {
                        d: define(&[e, m, z], r),
                        s,
                    }
                }
                Op::Seed { d, m } => {
                    let m = name(m, r);
                    Instr::Seed {
                        d: define(&[d], r),
                        m,
                    }
                }
                Op::Clamp { d, a } => {
                    let a = name(a, r);
                    Instr::Clamp {
                        d: define(&[d], r),
                        a,
                    }
                }
                Op::PowerTable { x, t, s, f } => {
                    let x = name(x, r);
                    Instr::PowerTable {
                        d: define(&[t, s, f], r),
                        x,
                    }
                }
                Op::Output { d, a, z } => {
                    let (a, z) = (name(a, r), name(z, r));
                    Instr::Output {
                        d: define(&[d], r),
                        a,
                        z,
                    }
                }
            });
        }
        Program {
            instrs,
            constants: constants.iter().map(|&c| [T::of(c); LANES]).collect(),
            registers,
            outputs: unit.outputs.map(|r| name(r, &renamed)),
            internal: Fit::of(internal),
            normal: Quantiser::new(unit.normal_word()),
            output: Align::new(out, frac),
            output_word: Quantiser::new(out),
            frac,
            one: T::of(1 << frac),
            seed_rom: unit.seed_rom.iter().map(|&v| T::of(v)).collect(),
            seed_shift: frac - unit.seed_bits,
            power_rom: unit
                .power_rom
                .iter()
                .map(|&(t, s)| (T::of(t), T::of(s)))
                .collect(),
            power_low: frac - unit.power_bits,
            power_fraction: T::of((1 << (frac - unit.power_bits)) - 1),
            muls,
            adds,
            shifts,
        }
    }

    /// Adds the program's static counts for `pixels` pixels, and the overflows.
    fn count(&self, pixels: u64, overflows: u64, tally: &mut Tally) {
        tally.muls += pixels * self.muls;
        tally.adds += pixels * self.adds;
        tally.shifts += pixels * self.shifts;
        tally.overflows += overflows;
    }
}

impl<T: FileLane> Program<T> {
    fn shade_raw(&self, unit: &PhongDatapath, n: [i128; 3], tally: &mut Tally) -> [i128; 2] {
        let (min, max) = (self.normal.fit.min.raw(), self.normal.fit.max.raw());
        if n.iter().any(|v| !(min..=max).contains(v)) {
            return unit.shade_sequential(n, tally);
        }
        T::with_file(self.registers, |file| {
            for (c, v) in n.into_iter().enumerate() {
                file[c].fill(T::default());
                file[c][0] = T::of(v);
            }
            let overflows = run_batch(self, file, 1);
            self.count(1, overflows, tally);
            self.outputs.map(|r| file[r as usize][0].raw())
        })
    }

    fn shade_each(
        &self,
        normals: impl IntoIterator<Item = [f64; 3]>,
        tally: &mut Tally,
        mut each: impl FnMut(usize, [f64; 2]),
    ) {
        let mut normals = normals.into_iter();
        T::with_file(self.registers, |file| {
            let mut overflows = 0;
            let mut done = 0;
            loop {
                let mut live = 0;
                for n in normals.by_ref().take(LANES) {
                    for (c, &v) in n.iter().enumerate() {
                        file[c][live] = self.normal.quantise(v, tally);
                    }
                    live += 1;
                }
                if live == 0 {
                    break;
                }
                // The lanes past the pixels get a zero normal (a valid word, so their
                // arithmetic stays in range); they are neither counted nor read.
                for input in &mut file[..3] {
                    input[live..].fill(T::default());
                }
                overflows += run_batch(self, file, live);
                let [d, s] = self.outputs.map(|r| &file[r as usize]);
                for i in 0..live {
                    each(done + i, [d[i], s[i]].map(|v| self.output_word.decode(v)));
                }
                done += live;
                if live < LANES {
                    break;
                }
            }
            self.count(done as u64, overflows, tally);
        });
    }
}

/// One batch of `program`: the inputs in registers 0–2 of `file` through the
/// instructions, `live` of the lanes pixels. Returns the live lanes' overflows with
/// `EXACT`, else whether there were any ([`fit_lanes`]). Compiled for the vector
/// extensions too, as the loops over the batch are what they speed up.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512dq+avx512vl+avx512bw+avx512cd",
    "x86_64+avx2+fma",
    "x86_64+sse4.2"
))]
fn run<T: Lane, const EXACT: bool>(
    program: &Program<T>,
    file: &mut [Chunk<T>],
    live: usize,
) -> u64 {
    let mut overflows = 0;
    let zero = T::default();
    let constants = &program.constants;
    let fit = &program.internal;
    for instr in &program.instrs {
        let (head, tail) = match instr {
            Instr::Mul { d, .. }
            | Instr::MulScaled { d, .. }
            | Instr::Dot3 { d, .. }
            | Instr::MulAdd { d, .. }
            | Instr::Add { d, .. }
            | Instr::Normalise { d, .. }
            | Instr::Seed { d, .. }
            | Instr::Clamp { d, .. }
            | Instr::PowerTable { d, .. }
            | Instr::Output { d, .. } => file.split_at_mut(*d as usize),
        };
        let at = |r: u32| &head[r as usize];
        match *instr {
            Instr::Mul { a, b, shift, .. } => {
                let (a, b) = (source(head, constants, a), source(head, constants, b));
                overflows +=
                    fit_lanes::<T, EXACT>(fit, live, &mut tail[0], |i| (a[i] * b[i]) >> shift);
            }
            Instr::MulAdd {
                a,
                b,
                shift,
                acc,
                sub,
                gate,
                ..
            } => {
                let (a, b, acc) = (
                    source(head, constants, a),
                    source(head, constants, b),
                    source(head, constants, acc),
                );
                let gate = gate.map(at);
                overflows += if fit.wraps() {
                    mul_add_lanes::<T, EXACT, true>(
                        fit,
                        live,
                        &mut tail[0],
                        [a, b, acc],
                        shift,
                        sub,
                        gate,
                    )
                } else {
                    mul_add_lanes::<T, EXACT, false>(
                        fit,
                        live,
                        &mut tail[0],
                        [a, b, acc],
                        shift,
                        sub,
                        gate,
                    )
                };
            }
            Instr::Dot3 { a, b, shift, .. } => {
                let a = [
                    source(head, constants, a[0]),
                    source(head, constants, a[1]),
                    source(head, constants, a[2]),
                ];
                let b = [
                    source(head, constants, b[0]),
                    source(head, constants, b[1]),
                    source(head, constants, b[2]),
                ];
                overflows += if fit.wraps() {
                    dot3_lanes::<T, EXACT, true>(fit, live, &mut tail[0], a, b, shift)
                } else {
                    dot3_lanes::<T, EXACT, false>(fit, live, &mut tail[0], a, b, shift)
                };
            }
            Instr::MulScaled { a, b, e, .. } => {
                let (a, b, e) = (
                    source(head, constants, a),
                    source(head, constants, b),
                    at(e),
                );
                let (frac, widest) = (
                    T::of(i128::from(program.frac)),
                    T::of(i128::from(T::BITS - 1)),
                );
                // A shift past the lane's width leaves the sign, as the
                // interpreter's wider shift of the same product does.
                overflows += fit_lanes::<T, EXACT>(fit, live, &mut tail[0], |i| {
                    (a[i] * b[i]) >> (frac + e[i]).clamp(zero, widest).shift_amount()
                });
            }
            Instr::Add {
                a, b, sub, gate, ..
            } => {
                let (a, b) = (source(head, constants, a), source(head, constants, b));
                let d = &mut tail[0];
                overflows += match (gate.map(at), sub) {
                    (None, false) => fit_lanes::<T, EXACT>(fit, live, d, |i| a[i] + b[i]),
                    (None, true) => fit_lanes::<T, EXACT>(fit, live, d, |i| a[i] - b[i]),
                    (Some(g), false) => fit_lanes::<T, EXACT>(fit, live, d, |i| {
                        a[i] + if g[i] > zero { b[i] } else { zero }
                    }),
                    (Some(g), true) => fit_lanes::<T, EXACT>(fit, live, d, |i| {
                        a[i] - if g[i] > zero { b[i] } else { zero }
                    }),
                };
            }
            Instr::Normalise { s, .. } => {
                let s = at(s);
                let [e, m, z, ..] = tail else {
                    unreachable!("a normaliser writes three registers")
                };
                for i in 0..LANES {
                    (e[i], m[i], z[i]) = normalise(s[i], program.frac);
                }
            }
            Instr::Seed { m, .. } => {
                for (d, &m) in tail[0].iter_mut().zip(at(m)) {
                    let index = (m >> program.seed_shift).index();
                    *d = program.seed_rom.get(index).copied().unwrap_or(zero);
                }
            }
            Instr::Clamp { a, .. } => {
                for (d, &a) in tail[0].iter_mut().zip(at(a)) {
                    *d = a.clamp(zero, program.one);
                }
            }
            Instr::PowerTable { x, .. } => {
                let x = at(x);
                let [t, s, f, ..] = tail else {
                    unreachable!("a power table writes three registers")
                };
                for i in 0..LANES {
                    (t[i], s[i]) = program
                        .power_rom
                        .get((x[i] >> program.power_low).index())
                        .copied()
                        .unwrap_or((zero, zero));
                    f[i] = x[i] & program.power_fraction;
                }
            }
            Instr::Output { a, z, .. } => {
                let (a, z, d) = (at(a), at(z), &mut tail[0]);
                let out = &program.output.fit;
                let mut rounding = 0;
                for i in 0..LANES {
                    let rounded = z[i] == zero;
                    let v = fitted::<T, EXACT, false>(
                        out,
                        program.output.shifted(a[i]),
                        i < live && rounded,
                        &mut rounding,
                    );
                    d[i] = if rounded { v } else { zero };
                }
                overflows += rounding;
            }
        }
    }
    overflows
}

/// [`super::phong_datapath`]'s normaliser in lane `T`: `(e, m, z)` of `s = m·4^e`.
#[inline(always)]
fn normalise<T: Lane>(s: T, frac: u32) -> (T, T, T) {
    let zero = T::default();
    if s <= zero {
        return (zero, zero, T::of(1));
    }
    let lead = i64::from(T::BITS - 1 - s.leading_zeros());
    let shift = (lead - i64::from(frac) + 2) & !1;
    let m = if shift >= 0 {
        s >> shift as u32
    } else {
        s << (-shift) as u32
    };
    (T::of(i128::from(shift / 2)), m, zero)
}
