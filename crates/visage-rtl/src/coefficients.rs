//! The coefficient unit (Fig. 3) in Verilog: the model's own description of the
//! unit ([`coefficients_of`]) run on a [`Netlist`], so every shift, add and fit of the
//! model is a wire, then registered once ([`CoefficientUnit::CYCLES`]).

use std::fmt::Write as _;

use super::verilog::{HEADROOM_BITS, Netlist, fit_function};
use super::{Port, Vectors, VerilogModule};
use visage_render::datapath::SplitMix;
use visage_render::datapath::{Alu, CoefficientUnit, Config, Tally, Word, coefficients_of};
use visage_render::interval::NodeSet;

/// Output ports of the coefficient unit, in order.
pub(crate) const COEFFICIENTS: [&str; 4] = ["a", "b", "c", "d"];

/// The combinational logic `coef_logic` with `config`'s /3 variant: aligned node intensities `n0…` (internal
/// word, node order) in, `a, b, c, d` out.
pub fn coefficient_logic(config: &Config, set: NodeSet) -> VerilogModule {
    let div3 = config.div3;
    let word = config.internal_word();
    let w = word.bits();
    let m = set.nodes().len();
    let mut net = Netlist::new(w);
    let nodes: Vec<usize> = (0..m).map(|i| net.input(&format!("n{i}"))).collect();
    let out = coefficients_of(set, div3, &mut net, &nodes);
    let mut s = format!(
        "// Coefficient unit of node set {set}, /3 {div3}: A, B, C, D by shifts and adds,\n\
         // every result fitted to the {w}-bit internal word ({}).\n\
         module coef_logic (\n",
        overflow_name(&word)
    );
    for i in 0..m {
        let _ = writeln!(s, "  input signed [{}:0] n{i},", w - 1);
    }
    let _ = writeln!(s, "  output signed [{}:0] a, b, c, d\n);", w - 1);
    s.push_str(&fit_function("fit", w + HEADROOM_BITS, w, word.overflow));
    s.push_str(&net.body);
    for (name, v) in COEFFICIENTS.iter().zip(out) {
        let _ = writeln!(s, "  assign {name} = {};", net.name(v));
    }
    s.push_str("endmodule\n");
    VerilogModule {
        name: "coef_logic".into(),
        text: s,
    }
}

/// `saturating` or `wrapping`, for comments.
pub(crate) fn overflow_name(word: &Word) -> &'static str {
    match word.overflow {
        visage_render::datapath::Overflow::Saturate => "saturating",
        visage_render::datapath::Overflow::Wrap => "wrapping",
    }
}

/// The unit `coef_unit`: [`coefficient_logic`] registered once. `in_ready` is always
/// high; a transaction's coefficients are out (`out_valid`) on the next cycle.
pub fn coefficient_unit(config: &Config, set: NodeSet) -> VerilogModule {
    let w = config.internal_word().bits();
    let m = set.nodes().len();
    let mut s = format!(
        "// The coefficient unit as a stream unit: one interval a cycle, latency {} cycle.\n\
         module coef_unit (\n  input clk,\n  input rst,\n  input in_valid,\n  output in_ready,\n",
        CoefficientUnit::CYCLES
    );
    for i in 0..m {
        let _ = writeln!(s, "  input signed [{}:0] n{i},", w - 1);
    }
    let _ = writeln!(
        s,
        "  output reg out_valid,\n  output reg signed [{}:0] a, b, c, d\n);",
        w - 1
    );
    let _ = writeln!(s, "  wire signed [{}:0] a_c, b_c, c_c, d_c;", w - 1);
    let ports: Vec<String> = (0..m).map(|i| format!(".n{i}(n{i})")).collect();
    let _ = writeln!(
        s,
        "  coef_logic logic_ ({}, .a(a_c), .b(b_c), .c(c_c), .d(d_c));",
        ports.join(", ")
    );
    s.push_str(
        "  assign in_ready = 1'b1;\n  always @(posedge clk) begin\n    \
         if (rst) out_valid <= 1'b0;\n    else out_valid <= in_valid;\n    \
         if (in_valid) begin\n      a <= a_c; b <= b_c; c <= c_c; d <= d_c;\n    end\n  \
         end\nendmodule\n",
    );
    VerilogModule {
        name: "coef_unit".into(),
        text: s,
    }
}

/// A raw value of `word` for the vectors: mostly intensities in `[0, 1]` or over the
/// input word's range `[-2, 2)` (`in_frac` fraction bits) aligned to `word`, the rest
/// anywhere in the word and its corners (saturation).
pub(crate) fn sample(rng: &mut SplitMix, word: &Word, in_frac: u32) -> i128 {
    let max = word.max_raw();
    let one = 1i128 << word.frac;
    match rng.below(10) {
        0..=3 => rng.range(0, one),
        4..=5 => {
            let raw = rng.range(-(2i128 << in_frac), (2i128 << in_frac) - 1);
            word.align(raw, in_frac, &mut Tally::default())
        }
        6..=8 => rng.range(-max - 1, max),
        _ => {
            let corners = [max, -max - 1, 0, 1, -1, max - 1, -max, one, -one];
            corners[rng.below(corners.len() as u64) as usize]
        }
    }
}

/// The corner transactions (every node at the word's largest, smallest or zero
/// value) and `count` random ones (seeded) of the coefficient unit, and the
/// coefficients the model computes of each.
pub fn coefficient_vectors(config: &Config, set: NodeSet, count: usize, seed: u64) -> Vectors {
    let div3 = config.div3;
    let word = config.internal_word();
    let m = set.nodes().len();
    let ports = |names: &[&str]| names.iter().map(|n| Port::new(*n, word.bits())).collect();
    let inputs: Vec<String> = (0..m).map(|i| format!("n{i}")).collect();
    let input_names: Vec<&str> = inputs.iter().map(String::as_str).collect();
    let mut v = Vectors::new("coef_unit", ports(&input_names), ports(&COEFFICIENTS));
    let mut rng = SplitMix(seed);
    let mut tally = Tally::default();
    let max = word.max_raw();
    let values = [max, -max - 1, 0];
    let corners = (0..3usize.pow(m as u32)).map(|i| {
        (0..m)
            .map(|d| values[i / 3usize.pow(d as u32) % 3])
            .collect()
    });
    let random: Vec<Vec<i128>> = (0..count)
        .map(|_| {
            (0..m)
                .map(|_| sample(&mut rng, &word, config.in_bits))
                .collect()
        })
        .collect();
    for nodes in corners.chain(random) {
        let mut alu = Alu {
            word,
            tally: &mut tally,
        };
        let c = coefficients_of(set, div3, &mut alu, &nodes);
        v.push(nodes, [c.to_vec()]);
    }
    v
}
