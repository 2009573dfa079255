//! Pieces of Verilog text shared by the generators: the fitting function that gives a
//! wide result a word's overflow policy, and a netlist that records a shift-and-add
//! unit as wires while [`ShiftAdd`] describes it.
//!
//! Written by hand: there is no maintained crate that writes Verilog-2005, and the
//! units are a few dozen lines of assignments each.

use std::fmt::Write as _;

use visage_render::datapath::{Overflow, ShiftAdd};

/// Extra bits of the intermediate results of the shift-and-add units: a shift by at
/// most 15 bits or one carry before the result is fitted to its word.
pub const HEADROOM_BITS: u32 = 16;

/// A Verilog function `name` that brings a signed `wide`-bit value into a signed
/// `narrow`-bit word as `Word::fit` does: clamp to the largest or smallest value
/// (saturate), or keep the low bits (wrap).
pub fn fit_function(name: &str, wide: u32, narrow: u32, overflow: Overflow) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "  function signed [{}:0] {name};", narrow - 1);
    let _ = writeln!(s, "    input signed [{}:0] v;", wide - 1);
    match overflow {
        Overflow::Wrap => {
            let _ = writeln!(s, "    {name} = v[{}:0];", narrow - 1);
        }
        Overflow::Saturate => {
            // In range when the bits from the word's sign up are all equal.
            let _ = writeln!(s, "    begin");
            let _ = writeln!(
                s,
                "      if (&v[{w}:{n}] || ~|v[{w}:{n}]) {name} = v[{m}:0];",
                w = wide - 1,
                n = narrow - 1,
                m = narrow - 1
            );
            let _ = writeln!(
                s,
                "      else if (v[{}]) {name} = {{1'b1, {{{}{{1'b0}}}}}};",
                wide - 1,
                narrow - 1
            );
            let _ = writeln!(
                s,
                "      else {name} = {{1'b0, {{{}{{1'b1}}}}}};",
                narrow - 1
            );
            let _ = writeln!(s, "    end");
        }
    }
    let _ = writeln!(s, "  endfunction");
    s
}

/// A combinational netlist in one word of `bits` bits: every [`ShiftAdd`] operation
/// becomes a wire, so running the model's description of a unit on it writes the
/// unit's Verilog.
pub struct Netlist {
    /// Width of the word, sign included.
    pub bits: u32,
    /// The wires' declarations and assignments.
    pub body: String,
    /// Wire names by index (the values of [`ShiftAdd::V`]).
    names: Vec<String>,
}

impl Netlist {
    /// An empty netlist in a word of `bits` bits; its intermediate results are
    /// [`HEADROOM_BITS`] wider and fitted by the module's function `fit`.
    pub fn new(bits: u32) -> Netlist {
        Netlist {
            bits,
            body: String::new(),
            names: Vec::new(),
        }
    }

    /// A wire that is already declared (a port), as a value.
    pub fn input(&mut self, name: &str) -> usize {
        self.names.push(name.to_string());
        self.names.len() - 1
    }

    /// The name of value `v`.
    pub fn name(&self, v: usize) -> &str {
        &self.names[v]
    }

    fn wide(&self) -> u32 {
        self.bits + HEADROOM_BITS
    }

    /// A new word-wide wire `expr` (not fitted).
    fn plain(&mut self, expr: String) -> usize {
        let n = self.names.len();
        let _ = writeln!(
            self.body,
            "  wire signed [{}:0] t{n} = {expr};",
            self.bits - 1
        );
        self.names.push(format!("t{n}"));
        n
    }

    /// A new wire: `expr` computed wide, then fitted to the word.
    fn fitted(&mut self, expr: String) -> usize {
        let n = self.names.len();
        let _ = writeln!(
            self.body,
            "  wire signed [{}:0] t{n}_w = {expr};\n  wire signed [{}:0] t{n} = fit(t{n}_w);",
            self.wide() - 1,
            self.bits - 1
        );
        self.names.push(format!("t{n}"));
        n
    }
}

impl ShiftAdd for Netlist {
    type V = usize;
    fn zero(&mut self) -> usize {
        self.plain(format!("{}'sd0", self.bits))
    }
    fn add(&mut self, a: usize, b: usize) -> usize {
        self.fitted(format!("{} + {}", self.names[a], self.names[b]))
    }
    fn sub(&mut self, a: usize, b: usize) -> usize {
        self.fitted(format!("{} - {}", self.names[a], self.names[b]))
    }
    fn neg(&mut self, a: usize) -> usize {
        self.fitted(format!("-{}", self.names[a]))
    }
    fn shl(&mut self, a: usize, k: u32) -> usize {
        assert!(k < HEADROOM_BITS, "shift of {k} bits beyond the headroom");
        self.fitted(format!("{} <<< {k}", self.names[a]))
    }
    fn shr(&mut self, a: usize, k: u32) -> usize {
        self.plain(format!("{} >>> {k}", self.names[a]))
    }
    fn div3(&mut self, x: usize) -> usize {
        // ⌊(2x + 3)/6⌋: Verilog's signed division truncates, so step down where a
        // negative numerator leaves a remainder.
        let n = self.names.len();
        let w = self.wide() - 1;
        let _ = writeln!(
            self.body,
            "  wire signed [{w}:0] t{n}_n = ({x} <<< 1) + {w1}'sd3;\n  \
             wire signed [{w}:0] t{n}_q = t{n}_n / {w1}'sd6;\n  \
             wire signed [{w}:0] t{n}_r = t{n}_n % {w1}'sd6;\n  \
             wire signed [{w}:0] t{n}_w = (t{n}_n < 0 && t{n}_r != 0) ? t{n}_q - {w1}'sd1 : t{n}_q;\n  \
             wire signed [{}:0] t{n} = fit(t{n}_w);",
            self.bits - 1,
            x = self.names[x],
            w1 = w + 1,
        );
        self.names.push(format!("t{n}"));
        n
    }
}
