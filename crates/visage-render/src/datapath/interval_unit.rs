//! The `datapath` mode's polynomial intervals through the coefficient and evaluation
//! units, set up once per configuration: the words' limits, scales and shifts
//! computed once, the arithmetic in `i64` where the configuration's words and the
//! interval's guard bits fit it (`i128` otherwise), the operation counts (which depend
//! on the wiring alone) taken once from the reference units, and the coefficient unit
//! and the forward differences run without fits where a range analysis shows none of
//! them can act (for the coefficient unit, once per configuration; for the
//! differences, per interval from its coefficients). The same results, overflows and
//! counts as [`super::simulate_interval`] (its [`Alu`](super::Alu),
//! [`ForwardDifferences`](super::ForwardDifferences) and
//! [`horner_pixel`](super::horner_pixel) stay the reference, and the tests hold the
//! two together).

use std::marker::PhantomData;

use super::coefficients::{Coefficients, coefficient_unit, coefficients_of};
use super::evaluate::{FD_CYCLES_PER_PX, ForwardDifferences, HORNER_STEPS_PER_PX, horner_pixel};
use super::fixed::{Alu, ShiftAdd, Tally, Word};
use super::lanes::{Align, Fit, Lane, LaneAlu, PlainAlu, Quantiser};
use super::{Config, Eval, NodeSet};

/// Every node set, in the order of [`set_slot`].
const NODE_SETS: [NodeSet; 5] = [
    NodeSet::Linear,
    NodeSet::Quadratic,
    NodeSet::Set1,
    NodeSet::Set2,
    NodeSet::Equispaced,
];

/// `set`'s position in [`NODE_SETS`].
fn set_slot(set: NodeSet) -> usize {
    match set {
        NodeSet::Linear => 0,
        NodeSet::Quadratic => 1,
        NodeSet::Set1 => 2,
        NodeSet::Set2 => 3,
        NodeSet::Equispaced => 4,
    }
}

/// The coefficient unit's wiring on value ranges `[lo, hi]`: whether any result it
/// fits can leave the word `[min, max]`. Every operation is monotone in each operand,
/// so the ranges hold whatever the inputs within theirs.
struct RangeAlu {
    min: i128,
    max: i128,
    stays: bool,
}

impl RangeAlu {
    /// `r`, noting whether it stays in the word.
    fn fitted(&mut self, r: (i128, i128)) -> (i128, i128) {
        self.stays &= self.min <= r.0 && r.1 <= self.max;
        r
    }
}

impl ShiftAdd for RangeAlu {
    type V = (i128, i128);
    fn zero(&mut self) -> (i128, i128) {
        (0, 0)
    }
    fn add(&mut self, a: (i128, i128), b: (i128, i128)) -> (i128, i128) {
        self.fitted((a.0 + b.0, a.1 + b.1))
    }
    fn sub(&mut self, a: (i128, i128), b: (i128, i128)) -> (i128, i128) {
        self.fitted((a.0 - b.1, a.1 - b.0))
    }
    fn neg(&mut self, a: (i128, i128)) -> (i128, i128) {
        self.fitted((-a.1, -a.0))
    }
    fn shl(&mut self, a: (i128, i128), k: u32) -> (i128, i128) {
        self.fitted((a.0 << k, a.1 << k))
    }
    fn shr(&mut self, a: (i128, i128), k: u32) -> (i128, i128) {
        (a.0 >> k, a.1 >> k)
    }
    fn div3(&mut self, x: (i128, i128)) -> (i128, i128) {
        let third = |v: i128| (2 * v + 3).div_euclid(6);
        self.fitted((third(x.0), third(x.1)))
    }
}

/// What the reference units do the same for every interval: their operation counts,
/// which depend on the wiring alone (no operation is data dependent; overflows are
/// counted as they happen), taken once from a run of each; and, per node set, whether
/// the coefficient unit's fits can act at all for nodes in the input word.
#[derive(Clone, Debug, PartialEq)]
struct Wiring {
    /// The coefficient unit of each node set ([`set_slot`]).
    coefficients: [Tally; 5],
    /// No result of that coefficient unit can leave the internal word.
    coefficients_stay: [bool; 5],
    /// The forward differences' set-up.
    fd_setup: Tally,
    /// One forward-difference step.
    fd_pixel: Tally,
    /// One Horner pixel.
    horner_pixel: Tally,
}

impl Wiring {
    fn of(config: &Config) -> Wiring {
        let (input, word) = (config.input_word(), config.internal_word());
        let zero = Coefficients::default();
        let coefficients = NODE_SETS.map(|set| {
            let mut tally = Tally::default();
            let mut alu = Alu {
                word,
                tally: &mut tally,
            };
            coefficient_unit(set, config.div3, &mut alu, &vec![0; set.nodes().len()]);
            tally
        });
        // The aligned nodes' range: the input word's, brought to the internal word.
        let mut scratch = Tally::default();
        let node = (
            word.align(-input.max_raw() - 1, input.frac, &mut scratch),
            word.align(input.max_raw(), input.frac, &mut scratch),
        );
        let coefficients_stay = NODE_SETS.map(|set| {
            let mut alu = RangeAlu {
                min: -word.max_raw() - 1,
                max: word.max_raw(),
                stays: scratch.overflows == 0,
            };
            coefficients_of(set, config.div3, &mut alu, &vec![node; set.nodes().len()]);
            alu.stays
        });
        let mut fd_setup = Tally::default();
        let mut fd = ForwardDifferences::new(&zero, 1, word, &mut fd_setup);
        let mut fd_pixel = Tally::default();
        fd.step(&mut fd_pixel);
        let mut horner = Tally::default();
        let mut alu = Alu {
            word,
            tally: &mut horner,
        };
        horner_pixel(&mut alu, &zero, 1, 1, None);
        Wiring {
            coefficients,
            coefficients_stay,
            fd_setup,
            fd_pixel,
            horner_pixel: horner,
        }
    }
}

/// `counts` added to `tally` `times` times.
fn add_times(tally: &mut Tally, counts: &Tally, times: u64) {
    tally.adds += counts.adds * times;
    tally.shifts += counts.shifts * times;
    tally.muls += counts.muls * times;
    tally.divs += counts.divs * times;
    tally.overflows += counts.overflows * times;
}

/// The forward differences' set-up from the coefficients `[a, b, c, d]` for the step
/// `h = 2^−k` ([`ForwardDifferences::new`]'s operations): `[v, d1, d2, d3]`.
#[inline(always)]
fn fd_setup<T: Copy, O: ShiftAdd<V = T>>(alu: &mut O, [a, b, c, d]: [T; 4], k: u32) -> [T; 4] {
    let b_h2 = alu.shl(b, k);
    let c_h1 = alu.shl(c, 2 * k);
    let s = alu.add(a, b_h2);
    let d1 = alu.add(s, c_h1);
    let a2 = alu.shl(a, 1);
    let a4 = alu.shl(a, 2);
    let d3 = alu.add(a4, a2);
    let b2_h2 = alu.shl(b, k + 1);
    let d2 = alu.add(d3, b2_h2);
    [alu.shl(d, 3 * k), d1, d2, d3]
}

/// The words of one configuration in one lane.
#[derive(Clone, Debug, PartialEq)]
struct Words<T> {
    /// The node intensities' word.
    input: Quantiser<T>,
    /// From the input word into the internal one.
    to_internal: Align<T>,
    /// The internal word.
    internal: Fit<T>,
    /// From the internal word into the output one.
    to_output: Align<T>,
    /// The output word's decoding.
    output: Quantiser<T>,
    /// The internal word, for the accumulators' words (its fraction bits plus the
    /// interval's guard bits).
    internal_word: Word,
}

/// The coefficient and evaluation units of one datapath configuration, ready to shade
/// interval after interval (`datapath` mode).
#[derive(Clone, Debug, PartialEq)]
pub struct IntervalDatapath {
    config: Config,
    narrow: Words<i64>,
    wide: Words<i128>,
    wiring: Wiring,
}

impl IntervalDatapath {
    /// The units of `config`.
    pub fn new(config: &Config) -> IntervalDatapath {
        IntervalDatapath {
            config: *config,
            narrow: Words::new(config),
            wide: Words::new(config),
            wiring: Wiring::of(config),
        }
    }

    /// Whether every value an interval of `2^k` pixels forms fits `i64`: the
    /// coefficient unit's shifts (up to 2^5 of an internal word) and sums, the
    /// accumulators' `3k` guard bits and their sums, Horner's products by `j ≤ 2^k`,
    /// and the output rounder's left shift.
    fn fits_i64(&self, k: u32) -> bool {
        let c = &self.config;
        let word = c.internal_word().bits();
        let widest = [6, 3 * k + 1, k + 1, c.out_bits.saturating_sub(c.frac_bits)]
            .into_iter()
            .max()
            .unwrap_or(0);
        word + widest <= 62
    }

    /// Shades one interval of `N` polynomials (the diffuse and specular ones, say,
    /// on their evaluation units side by side): each one's node intensities `nodes[p]`
    /// (node order) quantised to the input word, through the coefficient unit, then
    /// `2^k` pixels from `t = 0` (one more, `t = 1`, if its `out[p]` is that long; all
    /// equally long) through the evaluation unit, rounded to the output word into
    /// `out[p]`. Returns the evaluation cycles (of one unit); `tally` counts as
    /// [`super::simulate_interval`]'s two tallies together, summed over the
    /// polynomials.
    pub fn shade<const N: usize>(
        &self,
        set: NodeSet,
        eval: Eval,
        nodes: [&[f32]; N],
        k: u32,
        out: [&mut [f32]; N],
        tally: &mut Tally,
    ) -> u64 {
        let slot = set_slot(set);
        let plain = self.wiring.coefficients_stay[slot];
        let len = out.first().map_or(0, |o| o.len());
        tally.overflows += if self.fits_i64(k) {
            self.narrow
                .shade(&self.config, set, plain, eval, nodes, k, out, tally)
        } else {
            self.wide
                .shade(&self.config, set, plain, eval, nodes, k, out, tally)
        };
        let wiring = &self.wiring;
        add_times(tally, &wiring.coefficients[slot], N as u64);
        add_times(tally, &wiring.fd_setup, N as u64);
        let (pixel, cycles) = match eval {
            Eval::Fd => (&wiring.fd_pixel, FD_CYCLES_PER_PX),
            Eval::Horner => (&wiring.horner_pixel, HORNER_STEPS_PER_PX),
        };
        add_times(tally, pixel, (N * len) as u64);
        len as u64 * cycles
    }
}

impl<T: Lane> Words<T> {
    fn new(config: &Config) -> Words<T> {
        let (input, internal, output) = (
            config.input_word(),
            config.internal_word(),
            config.output_word(),
        );
        Words {
            input: Quantiser::new(input),
            to_internal: Align::new(internal, input.frac),
            internal: Fit::of(internal),
            to_output: Align::new(output, internal.frac),
            output: Quantiser::new(output),
            internal_word: internal,
        }
    }

    /// Whether no value the forward differences of `[a, b, c, d]` take over `len`
    /// pixels of `2^k` can leave their word, so that they run without fits. They hold
    /// the polynomial's values and its first three differences exactly, at points up to
    /// `t_max = (len + 2)·2^−k` (the last steps run ahead of the last pixel): so
    /// `|p| ≤ |A|·t³ + |B|·t² + |C|·t + |D|` with `t = ⌈t_max⌉`, and the differences are
    /// at most 8 times that.
    fn differences_stay(&self, [a, b, c, d]: &[T; 4], k: u32, len: usize) -> bool {
        let t = i128::try_from((len + 2).div_ceil(1 << k)).unwrap_or(i128::MAX);
        let bound = [a, b, c, d].iter().fold(0i128, |sum, v| {
            sum.saturating_mul(t).saturating_add(v.raw().abs())
        });
        bound.saturating_mul(8) <= self.internal.max.raw()
    }

    /// The forward-difference steps of every polynomial over `out`'s pixels, by `alu`
    /// (fitted, or plain where [`Words::differences_stay`]); the output rounder's
    /// overflows into `rounding`.
    fn differences<const N: usize, O: ShiftAdd<V = T>>(
        &self,
        alu: &mut O,
        state: &mut [[T; 4]; N],
        guard: u32,
        out: [&mut [f32]; N],
        rounding: &mut u64,
    ) {
        let len = out.first().map_or(0, |o| o.len());
        for j in 0..len {
            for (p, [v, d1, d2, d3]) in state.iter_mut().enumerate() {
                let raw = *v >> guard;
                *v = alu.add(*v, *d1);
                *d1 = alu.add(*d1, *d2);
                *d2 = alu.add(*d2, *d3);
                let rounded = self.to_output.apply(raw, rounding);
                out[p][j] = self.output.decode(rounded) as f32;
            }
        }
    }

    /// The interval's values into `out`; returns the overflows of its words (the slow
    /// path of quantising a node counts into `tally`). `plain`: the coefficient unit
    /// cannot overflow, and runs without its fits.
    #[allow(clippy::too_many_arguments)]
    fn shade<const N: usize>(
        &self,
        config: &Config,
        set: NodeSet,
        plain: bool,
        eval: Eval,
        nodes: [&[f32]; N],
        k: u32,
        out: [&mut [f32]; N],
        tally: &mut Tally,
    ) -> u64 {
        let mut overflows = 0;
        let coefficients = nodes.map(|nodes| {
            let n = nodes.len().min(4);
            let mut aligned = [T::default(); 4];
            for (a, &v) in aligned.iter_mut().zip(&nodes[..n]) {
                let raw = self.input.quantise(f64::from(v), tally);
                *a = self.to_internal.apply(raw, &mut overflows);
            }
            if plain {
                coefficients_of(set, config.div3, &mut PlainAlu(PhantomData), &aligned[..n])
            } else {
                let mut alu = LaneAlu {
                    fit: self.internal,
                    overflows: 0,
                };
                let coefficients = coefficients_of(set, config.div3, &mut alu, &aligned[..n]);
                overflows += alu.overflows;
                coefficients
            }
        });
        // The forward differences are set up for either evaluation, as the reference
        // does (their overflows are the interval's).
        let guard = 3 * k;
        let mut fd = LaneAlu {
            fit: Fit::of(Word {
                frac: self.internal_word.frac + guard,
                ..self.internal_word
            }),
            overflows,
        };
        let len = out.first().map_or(0, |o| o.len());
        let plain_fd = coefficients
            .iter()
            .all(|c| self.differences_stay(c, k, len));
        // Each polynomial's accumulators `v, d1, d2, d3`.
        let mut state = if plain_fd {
            coefficients.map(|c| fd_setup(&mut PlainAlu(PhantomData), c, k))
        } else {
            coefficients.map(|c| fd_setup(&mut fd, c, k))
        };
        match eval {
            Eval::Fd if plain_fd => {
                // No step can overflow: only the output rounder counts.
                let mut overflows = fd.overflows;
                let plain = &mut PlainAlu(PhantomData);
                self.differences(plain, &mut state, guard, out, &mut overflows);
                overflows
            }
            Eval::Fd => {
                let mut rounding = 0;
                self.differences(&mut fd, &mut state, guard, out, &mut rounding);
                fd.overflows + rounding
            }
            Eval::Horner => {
                let mut alu = LaneAlu {
                    fit: self.internal,
                    overflows: fd.overflows,
                };
                for j in 0..len {
                    let t = T::of(j as i128);
                    for (p, &[a, b, c, d]) in coefficients.iter().enumerate() {
                        // Fig. 4's six register transfers.
                        let mul = alu.mul_t(a, t, k);
                        let rg = alu.add(b, mul);
                        let mul = alu.mul_t(rg, t, k);
                        let zero = alu.zero();
                        let rg = alu.add(zero, mul);
                        let rg = alu.add(rg, c);
                        let mul = alu.mul_t(rg, t, k);
                        let rg = alu.add(zero, mul);
                        let rg = alu.add(rg, d);
                        let rounded = self.to_output.apply(rg, &mut alu.overflows);
                        out[p][j] = self.output.decode(rounded) as f32;
                    }
                }
                alu.overflows
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::datapath::{Div3, Overflow, SplitMix};

    /// Nodes in the input word keep the coefficient unit in the internal word for every
    /// configuration `Config::validate` accepts: its fits never act, and the unit runs
    /// without them.
    #[test]
    fn no_valid_configuration_lets_the_coefficient_unit_overflow() {
        for in_bits in 2..=24 {
            for frac_bits in 4..=40 {
                for div3 in Div3::ALL {
                    let config = Config {
                        in_bits,
                        frac_bits,
                        div3,
                        ..Config::default()
                    };
                    assert!(config.validate().is_ok());
                    let stay = Wiring::of(&config).coefficients_stay;
                    assert_eq!(stay, [true; 5], "{config:?}");
                }
            }
        }
    }

    /// The unit with its fits and without them gives the same values and overflows
    /// (none in the coefficient unit) on nodes in and far outside the input word.
    #[test]
    fn the_coefficient_unit_without_fits_is_the_unit_with_them() {
        let mut rng = SplitMix(5);
        for overflow in [Overflow::Saturate, Overflow::Wrap] {
            let config = Config {
                in_bits: 6,
                frac_bits: 8,
                overflow,
                ..Config::default()
            };
            let words = Words::<i64>::new(&config);
            for set in NODE_SETS {
                for _ in 0..500 {
                    let nodes: Vec<f32> = (0..set.nodes().len())
                        .map(|_| rng.uniform(-3.0, 3.0) as f32)
                        .collect();
                    let run = |plain| {
                        let (mut out, mut tally) = (vec![0.0f32; 9], Tally::default());
                        let overflows = words.shade(
                            &config,
                            set,
                            plain,
                            Eval::Fd,
                            [&nodes],
                            3,
                            [&mut out],
                            &mut tally,
                        );
                        (out, overflows, tally)
                    };
                    assert_eq!(run(true), run(false), "{set} {nodes:?}");
                }
            }
        }
    }
}
