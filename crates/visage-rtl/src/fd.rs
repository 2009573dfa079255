//! The forward-difference unit in Verilog: the set-up of [`ForwardDifferences::new`]
//! (shifts and adds) as the transaction is taken, then one pixel a cycle as
//! [`ForwardDifferences::step`].
//!
//! The model's accumulators have `frac + 3k` fraction bits, so their word depends on
//! `k`. The hardware keeps them left-justified in one word of `frac + 3·MAX_K`
//! fraction bits (each value times `2^(3(MAX_K − k))`): the same sums, the same
//! overflow test, and a fixed shift to the output; only the saturation value's low
//! bits depend on `k`.

use super::horner::{evaluator_port_text, evaluator_vectors, pixel_count};
use super::{Vectors, VerilogModule};
use visage_render::datapath::{Config, FD_CYCLES_PER_PX, ForwardDifferences, Overflow};

/// The largest `k` the evaluators support: intervals up to `2^10 = 1024` pixels, as
/// the model allows.
pub const MAX_K: u32 = 10;

/// The module `fd_unit`: a transaction (`a, b, c, d, k, closes`) gives `2^k + closes`
/// pixels `p` (internal word), [`FD_CYCLES_PER_PX`] cycle each, the first on the cycle
/// after the transaction is taken; the next is taken with the last pixel.
pub fn fd_unit(config: &Config) -> VerilogModule {
    let word = config.internal_word();
    let w = word.bits();
    let guard = 3 * MAX_K;
    let fw = w + guard;
    let ew = fw + 4;
    let fit = match word.overflow {
        Overflow::Wrap => format!(
            "  function signed [{f1}:0] fitk;\n    input signed [{e1}:0] v;\n    \
             input signed [{f1}:0] mx;\n    fitk = v[{f1}:0];\n  endfunction\n",
            f1 = fw - 1,
            e1 = ew - 1
        ),
        Overflow::Saturate => format!(
            "  // The accumulators' word for this k, left-justified: `mx` is its largest value.\n  \
             function signed [{f1}:0] fitk;\n    input signed [{e1}:0] v;\n    \
             input signed [{f1}:0] mx;\n    begin\n      \
             if (&v[{e1}:{f1}] || ~|v[{e1}:{f1}]) fitk = v[{f1}:0];\n      \
             else if (v[{e1}]) fitk = {{1'b1, {{{f2}{{1'b0}}}}}};\n      \
             else fitk = mx;\n    end\n  endfunction\n",
            f1 = fw - 1,
            e1 = ew - 1,
            f2 = fw - 1
        ),
    };
    let text = format!(
        "// Forward differences: v += d1; d1 += d2; d2 += d3, {FD_CYCLES_PER_PX} pixel a cycle, t = j/2^k,\n\
         // k <= {MAX_K}. Accumulators of {fw} bits: the {w}-bit internal word with {guard} guard bits,\n\
         // holding the model's frac + 3k bits left-justified ({}).\n\
         module fd_unit (\n  input clk,\n  input rst,\n  input in_valid,\n  output in_ready,\n{ports}  \
         output out_valid,\n  output signed [{w1}:0] p\n);\n{fit}  \
         reg signed [{f1}:0] v, d1, d2, d3, rmx;\n  reg [{j1}:0] j, last;\n  reg busy;\n  \
         assign out_valid = busy;\n  assign in_ready = !busy || j == last;\n  \
         wire signed [{f1}:0] v_out = v >>> {guard};\n  assign p = v_out[{w1}:0];\n  \
         // Set-up: s = 3(MAX_K - k) justifies the model's words to this one.\n  \
         wire [5:0] k3 = {{2'b0, k, 1'b0}} + {{2'b0, k}};\n  \
         wire [5:0] s = 6'd{guard} - k3;\n  \
         wire signed [{f1}:0] mx = ({{1'b0, {{{f2}{{1'b1}}}}}} >> s) << s;\n  \
         wire signed [{e1}:0] ax = a, bx = b, cx = c, dx = d;\n  \
         wire signed [{e1}:0] a_j = ax <<< s;\n  \
         wire signed [{f1}:0] b_h2 = fitk(bx <<< ({{2'b0, k}} + s), mx);\n  \
         wire signed [{f1}:0] c_h1 = fitk(cx <<< ({{1'b0, k, 1'b0}} + s), mx);\n  \
         wire signed [{e1}:0] s0_w = a_j + b_h2;\n  \
         wire signed [{f1}:0] s0 = fitk(s0_w, mx);\n  \
         wire signed [{e1}:0] d1_w = s0 + c_h1;\n  \
         wire signed [{f1}:0] d1_0 = fitk(d1_w, mx);\n  \
         wire signed [{f1}:0] a2 = fitk(ax <<< (s + 6'd1), mx);\n  \
         wire signed [{f1}:0] a4 = fitk(ax <<< (s + 6'd2), mx);\n  \
         wire signed [{e1}:0] d3_w = a4 + a2;\n  \
         wire signed [{f1}:0] d3_0 = fitk(d3_w, mx);\n  \
         wire signed [{f1}:0] b2_h2 = fitk(bx <<< ({{2'b0, k}} + s + 6'd1), mx);\n  \
         wire signed [{e1}:0] d2_w = d3_0 + b2_h2;\n  \
         wire signed [{f1}:0] d2_0 = fitk(d2_w, mx);\n  \
         wire signed [{f1}:0] v_0 = fitk(dx <<< {guard}, mx);\n  \
         // One step.\n  \
         wire signed [{e1}:0] v_w = v + d1, d1_w2 = d1 + d2, d2_w2 = d2 + d3;\n  \
         always @(posedge clk) begin\n    \
         if (rst) begin\n      busy <= 1'b0; j <= {jb}'d0;\n    end else begin\n      \
         if (busy) begin\n        v <= fitk(v_w, rmx); d1 <= fitk(d1_w2, rmx); d2 <= fitk(d2_w2, rmx);\n        \
         j <= j + {jb}'d1;\n        if (j == last) busy <= 1'b0;\n      end\n      \
         if (in_valid && in_ready) begin\n        \
         v <= v_0; d1 <= d1_0; d2 <= d2_0; d3 <= d3_0; rmx <= mx;\n        \
         last <= ({jb}'d1 << k) + {{{jp}'d0, closes}} - {jb}'d1;\n        \
         j <= {jb}'d0; busy <= 1'b1;\n      end\n    end\n  end\nendmodule\n",
        super::coefficients::overflow_name(&word),
        ports = evaluator_port_text(w),
        w1 = w - 1,
        f1 = fw - 1,
        f2 = fw - 1,
        e1 = ew - 1,
        j1 = super::horner::J_BITS - 1,
        jb = super::horner::J_BITS,
        jp = super::horner::J_BITS - 1,
    );
    VerilogModule {
        name: "fd_unit".into(),
        text,
    }
}

/// The corner transactions and `count` random ones (seeded) of the
/// forward-difference unit, and the pixels the model computes of each.
pub fn fd_vectors(config: &Config, count: usize, seed: u64) -> Vectors {
    let word = config.internal_word();
    evaluator_vectors(
        config,
        ("fd_unit", "p"),
        count,
        seed,
        |c, k, closes, tally| {
            let mut fd = ForwardDifferences::new(c, k, word, tally);
            (0..pixel_count(k, closes))
                .map(|_| fd.step(tally))
                .collect()
        },
    )
}
