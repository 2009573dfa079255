//! The bit-accurate exact Phong unit: the fixed-point datapath that shades one pixel
//! (or one interval node) from its unnormalised interpolated normal, as the project's
//! exact Blinn-Phong does (`shading::exact`): `Id = Σ c·max(0, N̂·L)`,
//! `Is = Σ c·max(0, N̂·H)^n` where `N̂·L > 0`, one intensity channel (grey lights; a
//! coloured light needs one unit per channel), `ka`, `kd`, `ks` and the albedo applied
//! afterwards per pixel as in every mode.
//!
//! The unit is one program of SSA operations ([`Op`]) over a register file, run by two
//! schedules with the same arithmetic and so bit-identical results: a sequential one
//! (one multiplier, one adder and one of each small block, an operation per block per
//! cycle, [`PhongDatapath::sequential_schedule`]) and a pipelined one (an operation's
//! stage is one past its operands', one pixel per cycle,
//! [`PhongDatapath::pipeline_stages`]).
//!
//! [`PhongDatapath::shade`] (what the `datapath` mode runs) takes the same program
//! compiled once at [`PhongDatapath::new`] into straight-line instructions over batches
//! of pixels, with the same results and counts ([`PhongDatapath::shade_compiled`] on
//! raw normals); the two schedules above interpret the program, as the RTL's vectors
//! and traces need.
//!
//! Words: the normal's components come in a word of one sign, one integer and
//! `frac_bits` fraction bits (`[-2, 2)`: interpolated unit normals are shorter than 1);
//! every internal value is in [`Config::internal_word`]; the two intensities leave in
//! [`Config::output_word`], rounded to nearest.
//!
//! `1/|N|` is an inverse square root by a seed ROM and Newton–Raphson,
//! `y ← y·(3 − m·y²)/2`: only multiplies and adds, so it runs on the unit's one
//! multiplier and adder, where a square root and a divide would each need their own
//! iterative block (or many cycles of a digit-recurrence loop) and a rounding each.
//! `N·N = m·4^e` is first normalised by an even shift (`m` in `[1/4, 1)`), so the ROM
//! is indexed by `m`'s leading bits and the exponent `e` only shifts the products.

use super::compiled::CompiledPhong;
use super::fixed::{Tally, Word};
use super::{Config, PowerUnit};

/// Bits of `m` that index the seed ROM (`2^SEED_INDEX_BITS` entries, the lowest quarter
/// unused as `m ≥ 1/4`); fewer when the internal word has fewer fraction bits.
pub const SEED_INDEX_BITS: u32 = 6;

/// Bits of the base that index the power table (`2^POWER_INDEX_BITS + 1` entries and
/// as many slopes), fewer when the internal word has fewer fraction bits.
pub const POWER_INDEX_BITS: u32 = 10;

/// Most Newton–Raphson iterations the unit runs.
const MAX_ITERATIONS: u32 = 5;

/// Where an operand comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Operand {
    /// A register of the file.
    Reg(usize),
    /// A constant (raw, internal word).
    Const(i128),
}

/// One operation of the unit's program: the block that performs it and its registers.
/// Every register is written by exactly one operation (static single assignment).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Op {
    /// Multiplier: `d = fit(⌊a·b · 2^−shift⌋)`.
    Mul {
        /// Destination.
        d: usize,
        /// First factor.
        a: Operand,
        /// Second factor.
        b: Operand,
        /// Right shift of the product.
        shift: u32,
    },
    /// Multiplier and the barrel shifter of the normaliser:
    /// `d = fit(⌊a·b · 2^−(frac + e)⌋)`, `e` from [`Op::Normalise`].
    MulScaled {
        /// Destination.
        d: usize,
        /// First factor.
        a: Operand,
        /// Second factor.
        b: Operand,
        /// The register holding `e`.
        e: usize,
    },
    /// Adder with a gate on its second operand: `d = fit(a ± (g > 0 ? b : 0))`.
    Add {
        /// Destination.
        d: usize,
        /// First operand.
        a: Operand,
        /// Second operand.
        b: Operand,
        /// Subtract `b` instead.
        sub: bool,
        /// The register whose sign gates `b` (none: always passes).
        gate: Option<usize>,
    },
    /// Normaliser of `s = N·N ≥ 0`: `s = m·4^e` with `m` in `[1/4, 1)`; `z = 1` when
    /// `s = 0` (no direction: both intensities 0).
    Normalise {
        /// `s`.
        s: usize,
        /// Destination of `e`.
        e: usize,
        /// Destination of `m`.
        m: usize,
        /// Destination of `z`.
        z: usize,
    },
    /// Seed ROM: `d ≈ 1/√m` from `m`'s leading bits.
    Seed {
        /// Destination.
        d: usize,
        /// `m`.
        m: usize,
    },
    /// Clamp to `[0, 1]`.
    Clamp {
        /// Destination.
        d: usize,
        /// Source.
        a: usize,
    },
    /// Power table: `t = T[i]`, `s = T[i+1] − T[i]` and `f` the bits below the index
    /// of the base `x` in `[0, 1]`; then `x^n ≈ t + s·f` (a multiply and an add).
    PowerTable {
        /// The base.
        x: usize,
        /// Destination of the table value.
        t: usize,
        /// Destination of the slope.
        s: usize,
        /// Destination of the fraction.
        f: usize,
    },
    /// Output rounder: `d = z ? 0 : a` rounded to the output word and saturated.
    Output {
        /// Destination (output word, raw).
        d: usize,
        /// Source.
        a: usize,
        /// The zero flag.
        z: usize,
    },
}

/// The hardware block an operation occupies for a cycle: the sequential schedule
/// issues at most one operation per block per cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Block {
    /// The multiplier (with its shifters).
    Multiplier,
    /// The adder.
    Adder,
    /// The normaliser (leading-one detector and shifter).
    Normaliser,
    /// The seed ROM.
    SeedRom,
    /// The clamp.
    Clamp,
    /// The power table.
    PowerRom,
    /// The output rounder.
    Rounder,
}

impl Op {
    /// The block that performs it.
    pub fn block(&self) -> Block {
        match self {
            Op::Mul { .. } | Op::MulScaled { .. } => Block::Multiplier,
            Op::Add { .. } => Block::Adder,
            Op::Normalise { .. } => Block::Normaliser,
            Op::Seed { .. } => Block::SeedRom,
            Op::Clamp { .. } => Block::Clamp,
            Op::PowerTable { .. } => Block::PowerRom,
            Op::Output { .. } => Block::Rounder,
        }
    }

    /// The registers it reads.
    pub fn sources(&self) -> Vec<usize> {
        let reg = |o: &Operand| match o {
            Operand::Reg(r) => Some(*r),
            Operand::Const(_) => None,
        };
        match self {
            Op::Mul { a, b, .. } => [reg(a), reg(b)].into_iter().flatten().collect(),
            Op::MulScaled { a, b, e, .. } => {
                [reg(a), reg(b), Some(*e)].into_iter().flatten().collect()
            }
            Op::Add { a, b, gate, .. } => [reg(a), reg(b), *gate].into_iter().flatten().collect(),
            Op::Normalise { s, .. } => vec![*s],
            Op::Seed { m, .. } => vec![*m],
            Op::Clamp { a, .. } => vec![*a],
            Op::PowerTable { x, .. } => vec![*x],
            Op::Output { a, z, .. } => vec![*a, *z],
        }
    }

    /// The registers it writes.
    pub fn destinations(&self) -> Vec<usize> {
        match *self {
            Op::Mul { d, .. }
            | Op::MulScaled { d, .. }
            | Op::Add { d, .. }
            | Op::Seed { d, .. }
            | Op::Clamp { d, .. }
            | Op::Output { d, .. } => vec![d],
            Op::Normalise { e, m, z, .. } => vec![e, m, z],
            Op::PowerTable { t, s, f, .. } => vec![t, s, f],
        }
    }
}

/// One light as the unit holds it: unit vectors toward the light and the Blinn half
/// vector, and the light's intensity (one channel).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PhongLight {
    /// Unit vector toward the light.
    pub dir: [f64; 3],
    /// `normalize(L + V)`.
    pub half: [f64; 3],
    /// Intensity.
    pub intensity: f64,
}

/// The unit's program and ROMs for one configuration, lights and shininess.
#[derive(Clone, Debug, PartialEq)]
pub struct PhongDatapath {
    /// The word widths.
    pub config: Config,
    /// The lights whose constants the program holds.
    pub lights: Vec<PhongLight>,
    /// The operations, in an order that respects their dependencies.
    pub ops: Vec<Op>,
    /// Registers of the file.
    pub registers: usize,
    /// The registers loaded with the normal's components.
    pub inputs: [usize; 3],
    /// The registers holding the diffuse and specular outputs.
    pub outputs: [usize; 2],
    /// Newton–Raphson iterations.
    pub iterations: u32,
    /// Seed ROM: `1/√m` at the centre of each bucket of `m`, indexed by `m`'s leading
    /// bits (raw, internal word; 0 below `m = 1/4`).
    pub seed_rom: Vec<i128>,
    /// Index bits of the seed ROM.
    pub seed_bits: u32,
    /// Power table `(i·2^−p)^n` and its slopes, `2^p + 1` entries each (empty when the
    /// power is taken by squaring).
    pub power_rom: Vec<(i128, i128)>,
    /// Index bits `p` of the power table.
    pub power_bits: u32,
    /// The exponent used by squaring (the shininess rounded, 1–255).
    pub exponent: u32,
    /// The sequential form's issue order (its schedule flattened), computed once.
    sequential_order: Vec<usize>,
    /// The pipelined form's evaluation order (stage after stage), computed once.
    pipelined_order: Vec<usize>,
    /// The operations compiled to straight-line instructions, what [`PhongDatapath::shade`]
    /// runs.
    compiled: CompiledPhong,
}

/// Allocates registers and appends operations.
struct Builder {
    ops: Vec<Op>,
    registers: usize,
}

impl Builder {
    fn reg(&mut self) -> usize {
        self.registers += 1;
        self.registers - 1
    }

    fn mul(&mut self, a: Operand, b: Operand, shift: u32) -> usize {
        let d = self.reg();
        self.ops.push(Op::Mul { d, a, b, shift });
        d
    }

    fn add(&mut self, a: Operand, b: Operand, sub: bool, gate: Option<usize>) -> usize {
        let d = self.reg();
        self.ops.push(Op::Add { d, a, b, sub, gate });
        d
    }

    /// `u·v` for a constant vector `v`: three multiplies and two adds.
    fn dot(&mut self, u: [usize; 3], v: [i128; 3], frac: u32) -> usize {
        let p: [usize; 3] =
            std::array::from_fn(|k| self.mul(Operand::Reg(u[k]), Operand::Const(v[k]), frac));
        let s = self.add(Operand::Reg(p[0]), Operand::Reg(p[1]), false, None);
        self.add(Operand::Reg(s), Operand::Reg(p[2]), false, None)
    }
}

/// The shininess rounded to the exponent of repeated squaring (1–255).
pub fn integer_exponent(n: f64) -> u32 {
    if n.is_finite() {
        n.round().clamp(1.0, 255.0) as u32
    } else {
        1
    }
}

impl PhongDatapath {
    /// The unit for `config`, `lights` and shininess `n` (ROMs computed here).
    pub fn new(config: &Config, lights: &[PhongLight], n: f64) -> PhongDatapath {
        let internal = config.internal_word();
        let frac = internal.frac;
        let mut tally = Tally::default();
        let q = |v: f64, tally: &mut Tally| internal.quantise(v, tally);
        let seed_bits = SEED_INDEX_BITS.min(frac);
        let seed_rom: Vec<i128> = (0..1i128 << seed_bits)
            .map(|j| {
                if j < 1 << (seed_bits - 2) {
                    0
                } else {
                    let mid = (j as f64 + 0.5) / (seed_bits as f64).exp2();
                    q(1.0 / mid.sqrt(), &mut tally)
                }
            })
            .collect();
        let iterations = newton_iterations(&seed_rom, seed_bits, frac);
        let power_bits = POWER_INDEX_BITS.min(frac);
        let exponent = integer_exponent(n);
        let power_rom = match config.phong.power {
            PowerUnit::Squaring => Vec::new(),
            PowerUnit::Table => {
                let t: Vec<i128> = (0..=1i128 << power_bits)
                    .map(|i| {
                        let x = i as f64 / (power_bits as f64).exp2();
                        q(if n > 0.0 { x.powf(n) } else { 1.0 }, &mut tally)
                    })
                    .collect();
                (0..t.len())
                    .map(|i| (t[i], t.get(i + 1).map_or(0, |next| next - t[i])))
                    .collect()
            }
        };
        let mut b = Builder {
            ops: Vec::new(),
            registers: 0,
        };
        let inputs = [b.reg(), b.reg(), b.reg()];
        let r = Operand::Reg;
        // N·N.
        let sq = inputs.map(|c| b.mul(r(c), r(c), frac));
        let s1 = b.add(r(sq[0]), r(sq[1]), false, None);
        let s = b.add(r(s1), r(sq[2]), false, None);
        let (e, m, z) = (b.reg(), b.reg(), b.reg());
        b.ops.push(Op::Normalise { s, e, m, z });
        let mut y = b.reg();
        b.ops.push(Op::Seed { d: y, m });
        let three = Operand::Const(3 << frac);
        for _ in 0..iterations {
            let y2 = b.mul(r(y), r(y), frac);
            let my2 = b.mul(r(m), r(y2), frac);
            let t = b.add(three, r(my2), true, None);
            y = b.mul(r(y), r(t), frac + 1);
        }
        // N̂ = N · y · 2^−e.
        let u = inputs.map(|c| {
            let d = b.reg();
            b.ops.push(Op::MulScaled {
                d,
                a: r(c),
                b: r(y),
                e,
            });
            d
        });
        let (mut diffuse, mut specular) = (None, None);
        for light in lights {
            let dir = light.dir.map(|v| q(v, &mut tally));
            let half = light.half.map(|v| q(v, &mut tally));
            let c = Operand::Const(q(light.intensity, &mut tally));
            let dl = b.dot(u, dir, frac);
            let hl = b.dot(u, half, frac);
            let dc = b.mul(r(dl), c, frac);
            let acc = diffuse.map_or(Operand::Const(0), r);
            diffuse = Some(b.add(acc, r(dc), false, Some(dl)));
            let x = b.reg();
            b.ops.push(Op::Clamp { d: x, a: hl });
            let p = match config.phong.power {
                PowerUnit::Squaring => {
                    let mut p = x;
                    for bit in (0..31 - exponent.leading_zeros()).rev() {
                        p = b.mul(r(p), r(p), frac);
                        if exponent >> bit & 1 == 1 {
                            p = b.mul(r(p), r(x), frac);
                        }
                    }
                    p
                }
                PowerUnit::Table => {
                    let (t, sl, f) = (b.reg(), b.reg(), b.reg());
                    b.ops.push(Op::PowerTable { x, t, s: sl, f });
                    let sf = b.mul(r(sl), r(f), frac - power_bits);
                    b.add(r(t), r(sf), false, None)
                }
            };
            let pc = b.mul(r(p), c, frac);
            let acc = specular.map_or(Operand::Const(0), r);
            specular = Some(b.add(acc, r(pc), false, Some(dl)));
        }
        let out = |a: Option<usize>, b: &mut Builder| {
            let a = a.unwrap_or_else(|| {
                // No light: both sums are the constant 0.
                b.add(Operand::Const(0), Operand::Const(0), false, None)
            });
            let d = b.reg();
            b.ops.push(Op::Output { d, a, z });
            d
        };
        let outputs = [out(diffuse, &mut b), out(specular, &mut b)];
        let mut unit = PhongDatapath {
            config: *config,
            lights: lights.to_vec(),
            ops: b.ops,
            registers: b.registers,
            inputs,
            outputs,
            iterations,
            seed_rom,
            seed_bits,
            power_rom,
            power_bits,
            exponent,
            sequential_order: Vec::new(),
            pipelined_order: Vec::new(),
            compiled: CompiledPhong::default(),
        };
        unit.sequential_order = unit.sequential_schedule().concat();
        unit.pipelined_order = unit.pipeline_stages().concat();
        unit.compiled = CompiledPhong::new(&unit);
        unit
    }

    /// The word of the normal's components: sign, one integer bit, `frac_bits`.
    pub fn normal_word(&self) -> Word {
        Word {
            int: 1,
            ..self.config.internal_word()
        }
    }

    /// The normal's components quantised to [`PhongDatapath::normal_word`] (raw).
    pub fn quantise_normal(&self, n: [f64; 3], tally: &mut Tally) -> [i128; 3] {
        let w = self.normal_word();
        n.map(|v| w.quantise(v, tally))
    }

    /// Performs `op` on the register file (`None`: not yet written).
    fn execute(&self, op: &Op, regs: &mut [Option<i128>], tally: &mut Tally) {
        let internal = self.config.internal_word();
        let frac = internal.frac;
        let get = |regs: &[Option<i128>], r: usize| {
            regs[r].expect("the schedule reads a register before it is written")
        };
        let val = |regs: &[Option<i128>], o: Operand| match o {
            Operand::Reg(r) => get(regs, r),
            Operand::Const(c) => c,
        };
        match *op {
            Op::Mul { d, a, b, shift } => {
                tally.muls += 1;
                let p = (val(regs, a) * val(regs, b)) >> shift;
                regs[d] = Some(internal.fit(p, tally));
            }
            Op::MulScaled { d, a, b, e } => {
                tally.muls += 1;
                tally.shifts += 1;
                let shift = i128::from(frac) + get(regs, e);
                let p = (val(regs, a) * val(regs, b)) >> shift.max(0);
                regs[d] = Some(internal.fit(p, tally));
            }
            Op::Add { d, a, b, sub, gate } => {
                tally.adds += 1;
                let open = gate.is_none_or(|g| get(regs, g) > 0);
                let b = if open { val(regs, b) } else { 0 };
                let sum = if sub {
                    val(regs, a) - b
                } else {
                    val(regs, a) + b
                };
                regs[d] = Some(internal.fit(sum, tally));
            }
            Op::Normalise { s, e, m, z } => {
                let (ev, mv, zv) = normalise(get(regs, s), frac);
                (regs[e], regs[m], regs[z]) = (Some(ev), Some(mv), Some(zv));
            }
            Op::Seed { d, m } => {
                let index = (get(regs, m) >> (frac - self.seed_bits)) as usize;
                regs[d] = Some(self.seed_rom.get(index).copied().unwrap_or(0));
            }
            Op::Clamp { d, a } => regs[d] = Some(get(regs, a).clamp(0, 1 << frac)),
            Op::PowerTable { x, t, s, f } => {
                let xv = get(regs, x);
                let low = frac - self.power_bits;
                let (tv, sv) = self
                    .power_rom
                    .get((xv >> low) as usize)
                    .copied()
                    .unwrap_or((0, 0));
                (regs[t], regs[s], regs[f]) = (Some(tv), Some(sv), Some(xv & ((1i128 << low) - 1)));
            }
            Op::Output { d, a, z } => {
                let v = if get(regs, z) != 0 {
                    0
                } else {
                    self.config.output_word().align(get(regs, a), frac, tally)
                };
                regs[d] = Some(v);
            }
        }
    }

    /// Runs the operations in `order` on the raw normal `n`: the raw diffuse and
    /// specular outputs.
    fn run(
        &self,
        order: impl Iterator<Item = usize>,
        n: [i128; 3],
        tally: &mut Tally,
    ) -> [i128; 2] {
        let mut regs = vec![None; self.registers];
        for (r, v) in self.inputs.iter().zip(n) {
            regs[*r] = Some(v);
        }
        for i in order {
            self.execute(&self.ops[i], &mut regs, tally);
        }
        self.outputs.map(|r| regs[r].unwrap_or(0))
    }

    /// The sequential form: one raw normal through the operations step by step as
    /// [`PhongDatapath::sequential_schedule`] issues them.
    pub fn shade_sequential(&self, n: [i128; 3], tally: &mut Tally) -> [i128; 2] {
        self.run(self.sequential_order.iter().copied(), n, tally)
    }

    /// The pipelined form: one raw normal through the stages of
    /// [`PhongDatapath::pipeline_stages`], stage after stage.
    pub fn shade_pipelined(&self, n: [i128; 3], tally: &mut Tally) -> [i128; 2] {
        self.run(self.pipelined_order.iter().copied(), n, tally)
    }

    /// The operations (indices into `ops`) each cycle of the sequential form issues:
    /// every cycle, per block, the first operation in program order whose operands
    /// were written in an earlier cycle.
    pub fn sequential_schedule(&self) -> Vec<Vec<usize>> {
        let mut ready_at = vec![0usize; self.registers];
        let mut done = vec![false; self.ops.len()];
        let mut steps = Vec::new();
        let mut left = self.ops.len();
        while left > 0 {
            let cycle = steps.len();
            let mut issued: Vec<usize> = Vec::new();
            let mut busy: Vec<Block> = Vec::new();
            for (i, op) in self.ops.iter().enumerate() {
                if done[i] || busy.contains(&op.block()) {
                    continue;
                }
                let sources_written = op.sources().iter().all(|&r| {
                    self.inputs.contains(&r) || (ready_at[r] > 0 && ready_at[r] <= cycle)
                });
                if sources_written {
                    busy.push(op.block());
                    issued.push(i);
                }
            }
            for &i in &issued {
                done[i] = true;
                for d in self.ops[i].destinations() {
                    ready_at[d] = cycle + 1;
                }
            }
            left -= issued.len();
            steps.push(issued);
        }
        steps
    }

    /// Cycles the sequential form takes per pixel: one to load the normal, then one
    /// per step of its schedule.
    pub fn sequential_cycles_per_pixel(&self) -> u64 {
        1 + self.sequential_schedule().len() as u64
    }

    /// The stage of every operation in the pipelined form (1-based: one past the
    /// latest stage of its operands, the inputs at stage 0).
    pub fn op_stages(&self) -> Vec<usize> {
        let mut stage_of = vec![0usize; self.registers];
        let mut stages = Vec::with_capacity(self.ops.len());
        for op in &self.ops {
            let s = 1 + op.sources().iter().map(|&r| stage_of[r]).max().unwrap_or(0);
            for d in op.destinations() {
                stage_of[d] = s;
            }
            stages.push(s);
        }
        stages
    }

    /// The operations of each stage of the pipelined form, first stage first.
    pub fn pipeline_stages(&self) -> Vec<Vec<usize>> {
        let stages = self.op_stages();
        let count = stages.iter().copied().max().unwrap_or(0);
        let mut by_stage = vec![Vec::new(); count];
        for (i, s) in stages.into_iter().enumerate() {
            by_stage[s - 1].push(i);
        }
        by_stage
    }

    /// Latency of the pipelined form in cycles: its stage count (a pixel a cycle).
    pub fn pipeline_latency(&self) -> u64 {
        self.pipeline_stages().len() as u64
    }

    /// The compiled form: one raw normal through the program compiled at
    /// [`PhongDatapath::new`], the same outputs and counts as
    /// [`PhongDatapath::shade_sequential`] (a component outside
    /// [`PhongDatapath::normal_word`] is run by that interpreter instead).
    pub fn shade_compiled(&self, n: [i128; 3], tally: &mut Tally) -> [i128; 2] {
        self.compiled.shade_raw(self, n, tally)
    }

    /// Shades the f64 normal `n` (quantised first): the diffuse and specular
    /// intensities, by the compiled program.
    pub fn shade(&self, n: [f64; 3], tally: &mut Tally) -> [f64; 2] {
        let mut out = [0.0; 2];
        self.shade_each([n], tally, |_, v| out = v);
        out
    }

    /// [`PhongDatapath::shade`] of every normal of `normals`, handing `each` the
    /// normal's position and its intensities: one register file for the lot, so the
    /// per-pixel callers pay no set-up per pixel.
    pub fn shade_each(
        &self,
        normals: impl IntoIterator<Item = [f64; 3]>,
        tally: &mut Tally,
        each: impl FnMut(usize, [f64; 2]),
    ) {
        self.compiled.shade_each(normals, tally, each);
    }
}

/// `s = m·4^e` for `s ≥ 0` (raw, `frac` fraction bits): `(e, m, z)` with `m` in
/// `[1/4, 1)` (raw) and `z = 1` for `s = 0` (then `e = m = 0`).
fn normalise(s: i128, frac: u32) -> (i128, i128, i128) {
    if s <= 0 {
        return (0, 0, 1);
    }
    let lead = 127 - i128::from(s.leading_zeros());
    let shift = (lead - i128::from(frac) + 2) & !1;
    let m = if shift >= 0 { s >> shift } else { s << -shift };
    (shift / 2, m, 0)
}

/// Iterations for the seed ROM's worst relative error to fall below half an LSB of
/// `frac` fraction bits (the error squares and is halved ×3 each time), at least one.
fn newton_iterations(seed_rom: &[i128], bits: u32, frac: u32) -> u32 {
    let scale = (frac as f64).exp2();
    let width = (-(bits as f64)).exp2();
    let mut worst = 0.0f64;
    for (j, &y) in seed_rom.iter().enumerate().skip(1 << (bits - 2)) {
        let lo = j as f64 * width;
        for m in [lo, lo + width] {
            worst = worst.max((y as f64 / scale * m.sqrt() - 1.0).abs());
        }
    }
    let target = 0.5 / scale;
    let mut iterations = 1;
    let mut err = 1.5 * worst * worst;
    while err > target && iterations < MAX_ITERATIONS {
        err = 1.5 * err * err;
        iterations += 1;
    }
    iterations
}

/// The project's exact Blinn-Phong in f64: `(Σ c·max(0, N̂·L), Σ c·max(0, N̂·H)^n
/// where N̂·L > 0)`, zero for a zero normal.
pub fn reference_phong(n: [f64; 3], lights: &[PhongLight], shininess: f64) -> [f64; 2] {
    let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
    if len == 0.0 {
        return [0.0, 0.0];
    }
    let u = n.map(|v| v / len);
    let dot = |a: [f64; 3]| u[0] * a[0] + u[1] * a[1] + u[2] * a[2];
    let (mut d, mut s) = (0.0, 0.0);
    for l in lights {
        let ndl = dot(l.dir);
        if ndl > 0.0 {
            d += l.intensity * ndl;
            s += l.intensity * dot(l.half).max(0.0).powf(shininess);
        }
    }
    [d, s]
}

/// The unit's error against [`reference_phong`] over a set of normals, measured as the
/// polynomial units' (`frame_metrics`): NMSE `Σ(x − r)²/Σr²` and the largest error in 8-bit
/// LSB (`255·|x − r|`), diffuse and specular apart.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize)]
pub struct PhongError {
    /// Normals measured.
    pub normals: usize,
    /// NMSE of the diffuse intensity.
    pub nmse_diffuse: f64,
    /// NMSE of the specular intensity.
    pub nmse_specular: f64,
    /// Largest diffuse error, 8-bit LSB.
    pub max_lsb_diffuse: f64,
    /// Largest specular error, 8-bit LSB.
    pub max_lsb_specular: f64,
}

/// Measures `unit` on `normals` against the f64 reference with the same lights and
/// shininess.
pub fn phong_error(
    unit: &PhongDatapath,
    lights: &[PhongLight],
    shininess: f64,
    normals: &[[f64; 3]],
) -> PhongError {
    let mut tally = Tally::default();
    let (mut err, mut energy, mut worst) = ([0.0f64; 2], [0.0f64; 2], [0.0f64; 2]);
    for &n in normals {
        let got = unit.shade(n, &mut tally);
        let want = reference_phong(n, lights, shininess);
        for k in 0..2 {
            let e = got[k] - want[k];
            err[k] += e * e;
            energy[k] += want[k] * want[k];
            worst[k] = worst[k].max(e.abs());
        }
    }
    let ratio = |e: f64, r: f64| if r > 0.0 { e / r } else { 0.0 };
    PhongError {
        normals: normals.len(),
        nmse_diffuse: ratio(err[0], energy[0]),
        nmse_specular: ratio(err[1], energy[1]),
        max_lsb_diffuse: worst[0] * 255.0,
        max_lsb_specular: worst[1] * 255.0,
    }
}

/// A small seeded generator (SplitMix64) for test normals and co-simulation vectors:
/// deterministic across platforms and releases, which a vector file must be;
/// hand-written because the workspace has no `rand` and nothing more is needed.
#[derive(Clone, Debug)]
pub struct SplitMix(pub u64);

impl SplitMix {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (`n ≥ 1`).
    pub fn below(&mut self, n: u64) -> u64 {
        self.next_u64() % n
    }

    /// Uniform in `lo..=hi`.
    pub fn range(&mut self, lo: i128, hi: i128) -> i128 {
        let span = (hi - lo) as u128 + 1;
        let r = (u128::from(self.next_u64()) << 64) | u128::from(self.next_u64());
        lo + (r % span) as i128
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// A random direction scaled to a length uniform in `[lo, hi)`.
    pub fn normal(&mut self, lo: f64, hi: f64) -> [f64; 3] {
        loop {
            let v = [(); 3].map(|_| self.uniform(-1.0, 1.0));
            let len2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
            if len2 > 1e-6 && len2 <= 1.0 {
                let k = self.uniform(lo, hi) / len2.sqrt();
                return v.map(|c| c * k);
            }
        }
    }
}

/// `count` interpolated-looking normals: random directions of length 0.6–1 (what
/// interpolating unit vertex normals gives), for error figures.
pub fn interpolated_normals(count: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = SplitMix(seed);
    (0..count).map(|_| rng.normal(0.6, 1.0)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lights() -> Vec<PhongLight> {
        let scene = crate::scene::Lighting::ThreePoint.lights(None);
        let view = glam::Vec3::Z;
        scene
            .iter()
            .map(|l| PhongLight {
                dir: l.dir.to_array().map(f64::from),
                half: (l.dir + view).normalize().to_array().map(f64::from),
                intensity: f64::from(l.color.x),
            })
            .collect()
    }

    #[test]
    fn sequential_and_pipelined_forms_agree_bit_for_bit() {
        for power in [PowerUnit::Table, PowerUnit::Squaring] {
            let mut config = Config::default();
            config.phong.power = power;
            let unit = PhongDatapath::new(&config, &lights(), 30.0);
            let mut rng = SplitMix(7);
            let mut tally = Tally::default();
            for _ in 0..2000 {
                let n = unit.quantise_normal(rng.normal(0.0, 1.7), &mut tally);
                assert_eq!(
                    unit.shade_sequential(n, &mut tally),
                    unit.shade_pipelined(n, &mut tally)
                );
            }
        }
    }

    #[test]
    fn error_against_f64_phong_is_below_half_an_lsb_at_the_default_widths() {
        let lights = lights();
        let normals = interpolated_normals(20_000, 1);
        for power in [PowerUnit::Table, PowerUnit::Squaring] {
            let mut config = Config::default();
            config.phong.power = power;
            let unit = PhongDatapath::new(&config, &lights, 30.0);
            let e = phong_error(&unit, &lights, 30.0, &normals);
            assert!(e.nmse_diffuse < 1e-7, "{power}: {e:?}");
            assert!(e.nmse_specular < 1e-5, "{power}: {e:?}");
            assert!(e.max_lsb_diffuse < 0.1, "{power}: {e:?}");
            assert!(e.max_lsb_specular < 0.5, "{power}: {e:?}");
            println!("{power}: {e:?}");
        }
    }

    #[test]
    fn fewer_fraction_bits_cost_accuracy() {
        let lights = lights();
        let normals = interpolated_normals(5000, 2);
        let error = |frac: u32| {
            let config = Config {
                frac_bits: frac,
                in_bits: frac.min(12),
                out_bits: frac.min(12),
                ..Config::default()
            };
            phong_error(
                &PhongDatapath::new(&config, &lights, 30.0),
                &lights,
                30.0,
                &normals,
            )
        };
        for frac in [8, 12, 16, 20] {
            println!("frac={frac}: {:?}", error(frac));
        }
        let (coarse, fine) = (error(8), error(20));
        assert!(
            coarse.nmse_diffuse > 10.0 * fine.nmse_diffuse,
            "{coarse:?} {fine:?}"
        );
        assert!(coarse.max_lsb_diffuse > fine.max_lsb_diffuse);
    }

    #[test]
    fn zero_and_back_facing_normals_give_no_light() {
        let lights = lights();
        let unit = PhongDatapath::new(&Config::default(), &lights, 30.0);
        let mut tally = Tally::default();
        assert_eq!(unit.shade([0.0; 3], &mut tally), [0.0, 0.0]);
        let back = lights[0].dir.map(|v| -v);
        let [_, s] = unit.shade(back, &mut tally);
        assert_eq!(s, 0.0);
    }

    #[test]
    fn the_normaliser_puts_the_mantissa_in_a_quarter_to_one() {
        for s in [1i128, 3, 1 << 10, 65535, 65536, 3 << 16, 11 << 16] {
            let (e, m, z) = normalise(s, 16);
            assert_eq!(z, 0);
            assert!((1 << 14..1 << 16).contains(&m), "{s}: {m}");
            let back = if e >= 0 { m << (2 * e) } else { m >> (-2 * e) };
            assert!(back <= s && s - back < (1 << (2 * e.max(0))), "{s}");
        }
        assert_eq!(normalise(0, 16), (0, 0, 1));
    }

    #[test]
    fn cycles_follow_the_schedule_and_grow_with_lights() {
        let config = Config::default();
        let cycles = |n: usize| {
            PhongDatapath::new(&config, &lights()[..n], 30.0).sequential_cycles_per_pixel()
        };
        let (one, two, three) = (cycles(1), cycles(2), cycles(3));
        let latency =
            |n: usize| PhongDatapath::new(&config, &lights()[..n], 30.0).pipeline_latency();
        println!(
            "cycles per pixel {one} {two} {three}, latency {} {} {}",
            latency(1),
            latency(2),
            latency(3)
        );
        assert!(one < two && two < three, "{one} {two} {three}");
        let unit = PhongDatapath::new(&config, &lights()[..2], 30.0);
        let muls = unit
            .ops
            .iter()
            .filter(|op| op.block() == Block::Multiplier)
            .count() as u64;
        // One multiplier: at least one cycle per multiply, plus the load.
        assert!(unit.sequential_cycles_per_pixel() > muls);
        assert!(unit.pipeline_latency() < unit.sequential_cycles_per_pixel());
    }
}
