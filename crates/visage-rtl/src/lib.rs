//! Synthesizable Verilog of the datapath's units, written from the same
//! [`visage_render::datapath::Config`] as the bit-accurate model, and the vectors that
//! co-simulate each unit against that model bit for bit.
//!
//! Every unit follows one stream protocol, so one testbench drives them all:
//! - `clk`; `rst`, synchronous and active high, clears every control register;
//! - in: `in_valid` and the input ports; out: `in_ready`, `out_valid` and the output
//!   ports;
//! - a transaction is taken on a rising edge with `in_valid && in_ready`; an output is
//!   taken on every rising edge with `out_valid` (no back-pressure on outputs). A unit
//!   may give several outputs per transaction (an interval gives a pixel per output).

mod coefficients;
mod cosim;
mod face;
mod fd;
mod horner;
mod phong;
pub mod silicon;
pub mod synth;
mod testbench;
mod top;
mod verilog;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

pub use coefficients::{coefficient_logic, coefficient_unit, coefficient_vectors};
pub use cosim::{Cosim, CosimError, Outcome, Simulator, run_cosim};
pub use face::{FaceInterval, IntervalLog, face_intervals, scene_intervals};
pub use fd::{MAX_K, fd_unit, fd_vectors};
pub use horner::{horner_unit, horner_vectors};
pub use phong::{PhongForm, phong_vectors, phong_verilog};
pub use testbench::testbench;
pub use top::{design, top_face_vectors, top_unit, top_vectors, units, write_rtl};

/// One Verilog module, written to the file `name.v`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct VerilogModule {
    /// The module's name (and its file's stem).
    pub name: String,
    /// Its Verilog-2005 text.
    pub text: String,
}

/// A data port of a unit under co-simulation: a two's-complement or unsigned bus.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Port {
    /// Its name in the module.
    pub name: String,
    /// Its width in bits (1–128).
    pub bits: u32,
}

impl Port {
    /// A port `name` of `bits` bits.
    pub fn new(name: impl Into<String>, bits: u32) -> Port {
        Port {
            name: name.into(),
            bits,
        }
    }

    /// Hex digits of one value.
    pub fn digits(&self) -> usize {
        self.bits.div_ceil(4) as usize
    }

    /// `raw`'s low `bits` bits in hex, zero-padded to [`Port::digits`].
    pub fn hex(&self, raw: i128) -> String {
        let mask = if self.bits >= 128 {
            u128::MAX
        } else {
            (1u128 << self.bits) - 1
        };
        format!("{:0width$x}", (raw as u128) & mask, width = self.digits())
    }
}

/// The vectors of one unit: its ports, the transactions fed in and the outputs the
/// model expects, in order.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Vectors {
    /// The module under test.
    pub unit: String,
    /// Input data ports, in the order of each transaction's values.
    pub inputs: Vec<Port>,
    /// Output data ports, in the order of each expected output's values.
    pub outputs: Vec<Port>,
    /// Per transaction, one raw value per input port.
    pub transactions: Vec<Vec<i128>>,
    /// Per output, one raw value per output port.
    pub expected: Vec<Vec<i128>>,
    /// Per output, the index of the transaction it belongs to (to name a mismatch).
    pub owners: Vec<usize>,
}

impl Vectors {
    /// The lines of a vector file: per row, each port's value in hex, one space apart.
    fn lines(ports: &[Port], rows: &[Vec<i128>]) -> String {
        let mut s = String::new();
        for row in rows {
            let cells: Vec<String> = ports.iter().zip(row).map(|(p, v)| p.hex(*v)).collect();
            let _ = writeln!(s, "{}", cells.join(" "));
        }
        s
    }

    /// The input file's text (`<unit>.in.hex`).
    pub fn input_text(&self) -> String {
        Self::lines(&self.inputs, &self.transactions)
    }

    /// The expected-output file's text (`<unit>.out.hex`).
    pub fn expected_text(&self) -> String {
        Self::lines(&self.outputs, &self.expected)
    }

    /// Writes `<unit>.in.hex` and `<unit>.out.hex` into `dir`; returns their paths.
    pub fn write(&self, dir: &Path) -> std::io::Result<(PathBuf, PathBuf)> {
        let input = dir.join(format!("{}.in.hex", self.unit));
        let output = dir.join(format!("{}.out.hex", self.unit));
        std::fs::write(&input, self.input_text())?;
        std::fs::write(&output, self.expected_text())?;
        Ok((input, output))
    }
}

impl Vectors {
    /// Empty vectors of `unit` with these ports.
    pub fn new(unit: &str, inputs: Vec<Port>, outputs: Vec<Port>) -> Vectors {
        Vectors {
            unit: unit.to_string(),
            inputs,
            outputs,
            ..Vectors::default()
        }
    }

    /// Adds one transaction and the outputs the model expects of it.
    pub fn push(&mut self, transaction: Vec<i128>, outputs: impl IntoIterator<Item = Vec<i128>>) {
        let index = self.transactions.len();
        self.transactions.push(transaction);
        for o in outputs {
            self.expected.push(o);
            self.owners.push(index);
        }
    }
}

impl Vectors {
    /// Cycles a testbench waits before it gives up: eight per output and 64 per
    /// transaction (the sequential Phong unit takes up to 51 cycles a pixel), plus the
    /// reset.
    pub fn timeout_cycles(&self) -> u64 {
        8 * self.expected.len() as u64 + 64 * self.transactions.len() as u64 + 100
    }

    /// Appends `other`'s transactions and outputs (the same unit's).
    pub fn append(&mut self, other: Vectors) {
        let base = self.transactions.len();
        self.transactions.extend(other.transactions);
        self.expected.extend(other.expected);
        self.owners
            .extend(other.owners.into_iter().map(|o| o + base));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vector_files_carry_twos_complement_hex_of_each_ports_width() {
        let v = Vectors {
            unit: "u".into(),
            inputs: vec![Port::new("a", 6), Port::new("b", 9)],
            outputs: vec![Port::new("y", 4)],
            transactions: vec![vec![-1, 5], vec![3, -256]],
            expected: vec![vec![-8], vec![7]],
            owners: vec![0, 1],
        };
        assert_eq!(v.input_text(), "3f 005\n03 100\n");
        assert_eq!(v.expected_text(), "8\n7\n");
        assert_eq!(Port::new("w", 128).hex(-1).len(), 32);
    }
}
