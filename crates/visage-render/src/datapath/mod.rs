//! Bit-accurate simulation of the paper's hardware datapath (`paper.md` §4): fixed-point
//! words of run-time width, the coefficient unit with its divide-by-3 variants, the
//! Horner and forward-difference evaluation units, and the bit-accurate exact Phong
//! unit that shades the nodes and is the speed baseline.
//!
//! The `datapath` shading mode renders spans through these units; `visage datapath`
//! runs one interval and prints (or traces, as VCD) every register transfer.

mod coefficients;
mod compiled;
mod div3;
mod evaluate;
mod fixed;
mod interval_unit;
mod lanes;
mod phong_datapath;
mod phong_unit;
mod trace;

use serde::{Deserialize, Serialize};

pub use coefficients::{CoefficientUnit, Coefficients, coefficient_unit, coefficients_of};
pub use div3::Div3;
pub use evaluate::{
    Bk, FD_CYCLES_PER_PX, ForwardDifferences, HORNER_STEPS_PER_PX, HornerUnit, MicroStep, Mx1, Mx2,
    horner_pixel,
};
pub use fixed::{Alu, Overflow, ShiftAdd, Tally, Word};
pub use interval_unit::IntervalDatapath;
pub use phong_datapath::{
    Block, Op, Operand, POWER_INDEX_BITS, PhongDatapath, PhongError, PhongLight, SEED_INDEX_BITS,
    SplitMix, integer_exponent, interpolated_normals, phong_error, reference_phong,
};
pub use phong_unit::{PhongUnit, PowerUnit, Resources};
pub use trace::write_vcd;

use crate::interval::{Eval, NodeSet};

/// Integer bits (besides the sign) of the internal words: the coefficients reach about
/// 72·I, and summed lights keep I below 2, so ±256 holds them.
pub const INTERNAL_INT_BITS: u32 = 9;

/// A bad datapath parameter, named as the command line names it.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DatapathError {
    /// A word width outside what the model supports.
    #[error("--bits {name}={value} is out of range ({min} to {max})")]
    Width {
        /// `in`, `frac` or `out`.
        name: &'static str,
        /// The value given.
        value: u32,
        /// Smallest allowed.
        min: u32,
        /// Largest allowed.
        max: u32,
    },
    /// The wrong number of node samples for the node set.
    #[error("node set {set} needs {expected} samples, got {got}")]
    SampleCount {
        /// The node set.
        set: NodeSet,
        /// Samples it needs.
        expected: usize,
        /// Samples given.
        got: usize,
    },
    /// A sample that is not a finite number.
    #[error("sample {index} is not a finite number")]
    Sample {
        /// 1-based position.
        index: usize,
    },
    /// An interval width that is not a power of two in range.
    #[error("--width must be a power of two from 2 to 1024, got {0}")]
    IntervalWidth(u32),
}

/// Word widths and unit choices of the datapath.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Config {
    /// Fraction bits of the node intensities fed in (one integer bit: `[0, 2)`).
    pub in_bits: u32,
    /// Fraction bits of the internal words (coefficients, register, products).
    pub frac_bits: u32,
    /// Fraction bits of the output intensities (rounded to nearest).
    pub out_bits: u32,
    /// What words do on overflow.
    pub overflow: Overflow,
    /// The divide-by-3 variant of the coefficient unit.
    pub div3: Div3,
    /// The Phong unit that shades the nodes and serves as the baseline.
    pub phong: PhongUnit,
}

impl Default for Config {
    fn default() -> Config {
        Config {
            in_bits: 12,
            frac_bits: 16,
            out_bits: 12,
            overflow: Overflow::Saturate,
            div3: Div3::PaperCombined,
            phong: PhongUnit::default(),
        }
    }
}

impl Config {
    /// Checks the widths: `in` 2–24, `frac` 4–40, `out` 1–24 bits.
    pub fn validate(&self) -> Result<(), DatapathError> {
        for (name, value, min, max) in [
            ("in", self.in_bits, 2, 24),
            ("frac", self.frac_bits, 4, 40),
            ("out", self.out_bits, 1, 24),
        ] {
            if !(min..=max).contains(&value) {
                return Err(DatapathError::Width {
                    name,
                    value,
                    min,
                    max,
                });
            }
        }
        Ok(())
    }

    /// The word of the node intensities.
    pub fn input_word(&self) -> Word {
        Word {
            int: 1,
            frac: self.in_bits,
            overflow: self.overflow,
        }
    }

    /// The internal word.
    pub fn internal_word(&self) -> Word {
        Word {
            int: INTERNAL_INT_BITS,
            frac: self.frac_bits,
            overflow: self.overflow,
        }
    }

    /// Cycles the sequential Phong unit takes per pixel (or node) with `lights` lights
    /// and shininess `n`: the length of its schedule ([`PhongDatapath`]), which does
    /// not depend on the lights' directions.
    pub fn phong_cycles_per_pixel(&self, lights: usize, n: f32) -> u64 {
        let light = PhongLight {
            dir: [0.0, 0.0, 1.0],
            half: [0.0, 0.0, 1.0],
            intensity: 1.0,
        };
        PhongDatapath::new(self, &vec![light; lights], f64::from(n)).sequential_cycles_per_pixel()
    }

    /// The output word.
    pub fn output_word(&self) -> Word {
        Word {
            int: 1,
            frac: self.out_bits,
            overflow: Overflow::Saturate,
        }
    }
}

/// One pixel of a simulated interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PixelValue {
    /// Pixel index in the interval.
    pub x: u32,
    /// Its parameter `t = x / w`.
    pub t: f64,
    /// The output word's raw value.
    pub raw: i128,
    /// Its value.
    pub value: f64,
}

/// Everything one interval through the datapath produced.
#[derive(Clone, Debug, Serialize)]
pub struct IntervalRun {
    /// The node set.
    pub set: NodeSet,
    /// How pixels were evaluated.
    pub eval: Eval,
    /// Interval width in pixels.
    pub width: u32,
    /// The node intensities as fed in (input word, raw).
    pub inputs: Vec<i128>,
    /// The coefficients (internal word, raw).
    pub coefficients: Coefficients,
    /// The coefficients' values `[A, B, C, D]`.
    pub decoded: [f64; 4],
    /// Every pixel, `t = 0 ..= 1`.
    pub pixels: Vec<PixelValue>,
    /// Horner: the register transfers of every pixel.
    pub steps: Vec<MicroStep>,
    /// Forward differences: the accumulators before each pixel's step.
    pub fd_states: Vec<ForwardDifferences>,
    /// Cycles: one for the coefficient unit, then the evaluation.
    pub cycles: u64,
    /// Operations of the coefficient unit.
    pub coefficient_tally: Tally,
    /// Operations of the evaluation.
    pub eval_tally: Tally,
}

/// Runs one interval of `width` pixels (a power of two) with node intensities
/// `samples` (in node order, `t` ascending) through the coefficient unit and the
/// evaluation unit.
pub fn simulate_interval(
    config: &Config,
    set: NodeSet,
    eval: Eval,
    samples: &[f64],
    width: u32,
) -> Result<IntervalRun, DatapathError> {
    config.validate()?;
    let expected = set.nodes().len();
    if samples.len() != expected {
        return Err(DatapathError::SampleCount {
            set,
            expected,
            got: samples.len(),
        });
    }
    if let Some(i) = samples.iter().position(|v| !v.is_finite()) {
        return Err(DatapathError::Sample { index: i + 1 });
    }
    if !width.is_power_of_two() || !(2..=1024).contains(&width) {
        return Err(DatapathError::IntervalWidth(width));
    }
    let k = width.trailing_zeros();
    let (internal, output) = (config.internal_word(), config.output_word());
    let mut coefficient_tally = Tally::default();
    let (fed, c) = feed(config, set, samples, &mut coefficient_tally);
    let inputs = fed[..samples.len()].to_vec();
    let decoded = [c.a, c.b, c.c, c.d].map(|v| internal.decode(v));
    let mut eval_tally = Tally::default();
    let mut steps = Vec::new();
    let mut fd_states = Vec::new();
    let mut fd = ForwardDifferences::new(&c, k, internal, &mut eval_tally);
    let mut horner = HornerUnit {
        coefficients: c,
        k,
        rg: 0,
    };
    let mut pixels = Vec::with_capacity(width as usize + 1);
    for x in 0..=width {
        let raw_internal = match eval {
            Eval::Horner => {
                let mut alu = Alu {
                    word: internal,
                    tally: &mut eval_tally,
                };
                horner.pixel(&mut alu, x, Some(&mut steps))
            }
            Eval::Fd => {
                fd_states.push(fd);
                fd.step(&mut eval_tally)
            }
        };
        let raw = output.align(raw_internal, internal.frac, &mut eval_tally);
        pixels.push(PixelValue {
            x,
            t: f64::from(x) / f64::from(width),
            raw,
            value: output.decode(raw),
        });
    }
    let per_px = match eval {
        Eval::Horner => HORNER_STEPS_PER_PX,
        Eval::Fd => FD_CYCLES_PER_PX,
    };
    Ok(IntervalRun {
        set,
        eval,
        width,
        inputs,
        coefficients: c,
        decoded,
        pixels,
        steps,
        fd_states,
        cycles: CoefficientUnit::CYCLES + per_px * (u64::from(width) + 1),
        coefficient_tally,
        eval_tally,
    })
}

/// Node intensities (node order, at most four) into the input word, then through the
/// coefficient unit: the inputs' raw values and the coefficients.
fn feed(
    config: &Config,
    set: NodeSet,
    samples: &[f64],
    tally: &mut Tally,
) -> ([i128; 4], Coefficients) {
    let (input, internal) = (config.input_word(), config.internal_word());
    let (mut raw, mut aligned) = ([0i128; 4], [0i128; 4]);
    let n = samples.len().min(4);
    for k in 0..n {
        raw[k] = input.quantise(samples[k], tally);
        aligned[k] = internal.align(raw[k], input.frac, tally);
    }
    let mut alu = Alu {
        word: internal,
        tally,
    };
    (
        raw,
        coefficient_unit(set, config.div3, &mut alu, &aligned[..n]),
    )
}

/// Hardware of the polynomial datapath: the coefficient unit's adders (counted from a
/// run), the divide-by-3 units, the evaluation unit and its registers, plus the Phong
/// unit that shades the nodes.
pub fn poly_resources(config: &Config, set: NodeSet, eval: Eval, lights: usize) -> Resources {
    let mut tally = Tally::default();
    let mut alu = Alu {
        word: config.internal_word(),
        tally: &mut tally,
    };
    let aligned = vec![1i128 << config.frac_bits; set.nodes().len()];
    let unit = CoefficientUnit::run(set, config.div3, &mut alu, &aligned);
    let evaluation = match eval {
        Eval::Horner => Resources {
            multipliers: HornerUnit::MULTIPLIERS,
            adders: HornerUnit::ADDERS,
            registers: HornerUnit::REGISTERS,
        },
        Eval::Fd => Resources {
            multipliers: 0,
            adders: ForwardDifferences::ADDERS,
            registers: ForwardDifferences::REGISTERS,
        },
    };
    Resources {
        multipliers: 0,
        adders: unit.adders as u32,
        // The node intensities.
        registers: set.nodes().len() as u32,
    }
    .plus(evaluation)
    .plus(Resources::phong_unit(lights))
}

/// The per-frame figures of the `datapath` mode.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FrameReport {
    /// Cycles of the polynomial datapath for the frame.
    pub cycles: u64,
    /// Cycles the Phong datapath would take for the same pixels.
    pub phong_cycles: u64,
    /// Polynomial datapath cycles per covered pixel.
    pub cycles_per_px: f64,
    /// Phong datapath cycles per covered pixel.
    pub phong_cycles_per_px: f64,
    /// Covered pixels per polynomial datapath cycle.
    pub pixels_per_cycle: f64,
    /// `phong_cycles / cycles`.
    pub modelled_speedup: f64,
    /// Multipliers of the polynomial datapath.
    pub multipliers: u32,
    /// Its adders.
    pub adders: u32,
    /// Its registers.
    pub registers: u32,
    /// Results that overflowed their word.
    pub overflows: u64,
}

impl FrameReport {
    /// The report of a frame of `covered_px` pixels that took `cycles` on the
    /// polynomial datapath, with `lights` lights and shininess `n`.
    pub fn new(
        config: &Config,
        set: NodeSet,
        eval: Eval,
        (lights, n): (usize, f32),
        covered_px: u64,
        cycles: u64,
        overflows: u64,
    ) -> FrameReport {
        let phong_per_px = config.phong_cycles_per_pixel(lights, n);
        let phong_cycles = covered_px * phong_per_px;
        let res = poly_resources(config, set, eval, lights);
        let px = covered_px.max(1) as f64;
        FrameReport {
            cycles,
            phong_cycles,
            cycles_per_px: cycles as f64 / px,
            phong_cycles_per_px: phong_per_px as f64,
            pixels_per_cycle: covered_px as f64 / cycles.max(1) as f64,
            modelled_speedup: phong_cycles as f64 / cycles.max(1) as f64,
            multipliers: res.multipliers,
            adders: res.adders,
            registers: res.registers,
            overflows,
        }
    }
}
