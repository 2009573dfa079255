//! VCD traces of one simulated interval, for GTKWave or Surfer.

use std::io::Write;

use vcd::{IdCode, TimescaleUnit, Value};

use super::evaluate::{Bk, Mx1, Mx2};
use super::{Config, IntervalRun};
use crate::interval::Eval;

/// Time units per clock cycle (the clock is high for the first half).
const CYCLE: u64 = 10;

fn bits(width: u32, raw: i128) -> impl Iterator<Item = Value> {
    super::fixed::twos_complement_bits(width, raw).map(|b| if b { Value::V1 } else { Value::V0 })
}

/// Writes `run` as a VCD waveform: the clock, the pixel counter and, for Horner, the
/// step, the multiplexer and gate selections, MUL, Sm and RG; for forward
/// differences the four accumulators. Values are two's-complement bit vectors of
/// their word widths.
pub fn write_vcd(out: impl Write, config: &Config, run: &IntervalRun) -> std::io::Result<()> {
    let mut w = vcd::Writer::new(out);
    w.timescale(1, TimescaleUnit::NS)?;
    w.add_module("datapath")?;
    let clk = w.add_wire(1, "clk")?;
    let pixel = w.add_wire(16, "pixel")?;
    let internal = config.internal_word().bits();
    match run.eval {
        Eval::Horner => {
            let step = w.add_wire(3, "step")?;
            let mx1 = w.add_wire(2, "MX1")?;
            let mx2 = w.add_wire(2, "MX2")?;
            let bk = w.add_wire(1, "BK")?;
            let mul = w.add_wire(internal, "MUL")?;
            let sm = w.add_wire(internal, "Sm")?;
            let rg = w.add_wire(internal, "RG")?;
            w.upscope()?;
            w.enddefinitions()?;
            for (i, s) in run.steps.iter().enumerate() {
                let t = i as u64 * CYCLE;
                w.timestamp(t)?;
                w.change_scalar(clk, Value::V1)?;
                w.change_vector(pixel, bits(16, i128::from(s.pixel)))?;
                w.change_vector(step, bits(3, i128::from(s.step)))?;
                let m1 = match s.mx1 {
                    Mx1::Idle => 0,
                    Mx1::A => 1,
                    Mx1::Rg => 2,
                };
                let m2 = match s.mx2 {
                    Mx2::LoadB => 0,
                    Mx2::Mul => 1,
                    Mx2::C => 2,
                    Mx2::D => 3,
                };
                w.change_vector(mx1, bits(2, m1))?;
                w.change_vector(mx2, bits(2, m2))?;
                w.change_scalar(
                    bk,
                    if s.bk == Bk::Pass {
                        Value::V1
                    } else {
                        Value::V0
                    },
                )?;
                w.change_vector(mul, bits(internal, s.mul))?;
                w.change_vector(sm, bits(internal, s.sm))?;
                w.change_vector(rg, bits(internal, s.rg))?;
                w.timestamp(t + CYCLE / 2)?;
                w.change_scalar(clk, Value::V0)?;
            }
            w.timestamp(run.steps.len() as u64 * CYCLE)?;
        }
        Eval::Fd => {
            let acc = run.fd_states.first().map_or(internal, |s| s.word.bits());
            let ids: Vec<IdCode> = ["v", "d1", "d2", "d3"]
                .iter()
                .map(|name| w.add_wire(acc, name))
                .collect::<Result<_, _>>()?;
            w.upscope()?;
            w.enddefinitions()?;
            for (i, s) in run.fd_states.iter().enumerate() {
                let t = i as u64 * CYCLE;
                w.timestamp(t)?;
                w.change_scalar(clk, Value::V1)?;
                w.change_vector(pixel, bits(16, i as i128))?;
                for (id, v) in ids.iter().zip([s.v, s.d1, s.d2, s.d3]) {
                    w.change_vector(*id, bits(acc, v))?;
                }
                w.timestamp(t + CYCLE / 2)?;
                w.change_scalar(clk, Value::V0)?;
            }
            w.timestamp(run.fd_states.len() as u64 * CYCLE)?;
        }
    }
    w.flush()
}
