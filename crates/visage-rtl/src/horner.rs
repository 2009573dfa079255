//! The Horner unit (Fig. 4) in Verilog: one multiplier `MUL = MX1 · t`, one adder
//! `Sm = BK(RG) + MX2`, the register `RG`, six register transfers a pixel as
//! [`horner_pixel`] does them.

use super::coefficients::{COEFFICIENTS, sample};
use super::fd::MAX_K;
use super::verilog::{HEADROOM_BITS, fit_function};
use super::{Port, Vectors, VerilogModule};
use visage_render::datapath::SplitMix;
use visage_render::datapath::{
    Alu, Coefficients, Config, HORNER_STEPS_PER_PX, Tally, coefficients_of, horner_pixel,
};
use visage_render::interval::NodeSet;

/// Bits of the `k` port (`t = j·2^−k`, `k ≤ MAX_K`).
pub(crate) const K_BITS: u32 = 4;
/// Bits of the pixel counter `j` (`0 ..= 2^MAX_K`).
pub(crate) const J_BITS: u32 = MAX_K + 1;

/// The evaluator's input ports: the coefficients (internal word), `k` and `closes`
/// (1: the interval's `t = 1` pixel too, `2^k + 1` pixels; 0: `2^k`).
pub(crate) fn evaluator_inputs(config: &Config) -> Vec<Port> {
    let w = config.internal_word().bits();
    let mut ports: Vec<Port> = COEFFICIENTS.iter().map(|n| Port::new(*n, w)).collect();
    ports.push(Port::new("k", K_BITS));
    ports.push(Port::new("closes", 1));
    ports
}

/// The Verilog port list of the evaluators (after `clk, rst, in_valid, in_ready`).
pub(crate) fn evaluator_port_text(w: u32) -> String {
    format!(
        "  input signed [{}:0] a, b, c, d,\n  input [{}:0] k,\n  input closes,\n",
        w - 1,
        K_BITS - 1
    )
}

/// The module `horner_unit`: a transaction (`a, b, c, d, k, closes`) gives `2^k +
/// closes` pixels `rg` (internal word), [`HORNER_STEPS_PER_PX`] cycles each; the
/// next transaction is taken on the last pixel's last step, so transactions follow
/// back to back.
pub fn horner_unit(config: &Config) -> VerilogModule {
    let word = config.internal_word();
    let w = word.bits();
    let wide = w + HEADROOM_BITS;
    let p = w + J_BITS + 1;
    let mut s = format!(
        "// Horner unit: RG <- B; RG <- A*t + B; RG <- RG*t; RG <- RG + C; RG <- RG*t;\n\
         // RG <- RG + D, one multiplier and one adder, {HORNER_STEPS_PER_PX} cycles a pixel, t = j/2^k.\n\
         // Every product and sum is fitted to the {w}-bit internal word ({}).\n\
         module horner_unit (\n  input clk,\n  input rst,\n  input in_valid,\n  output in_ready,\n{}  \
         output reg out_valid,\n  output signed [{}:0] rg\n);\n",
        super::coefficients::overflow_name(&word),
        evaluator_port_text(w),
        w - 1
    );
    s.push_str(&fit_function("fit", wide, w, word.overflow));
    s.push_str(&format!(
        "  reg signed [{w1}:0] ra, rb, rc, rd, rgr;\n  reg [{k1}:0] rk;\n  \
         reg [{j1}:0] j, last;\n  reg [2:0] step;\n  reg busy;\n  \
         wire final_step = busy && step == 3'd5 && j == last;\n  \
         assign in_ready = !busy || final_step;\n  assign rg = rgr;\n  \
         // MX1: A at step 2, RG at steps 3 and 5; MUL = (MX1 * j) >>> k, fitted.\n  \
         wire signed [{w1}:0] mx1 = (step == 3'd1) ? ra : rgr;\n  \
         wire signed [{p1}:0] prod = mx1 * $signed({{1'b0, j}});\n  \
         wire signed [{p1}:0] prod_t = prod >>> rk;\n  \
         wire signed [{x1}:0] prod_w = prod_t;\n  \
         wire signed [{w1}:0] mul = fit(prod_w);\n  \
         // MX2: B at step 1, C at step 4, D at step 6, MUL otherwise; BK passes RG at 2, 4, 6.\n  \
         wire signed [{w1}:0] mx2 = (step == 3'd0) ? rb : (step == 3'd3) ? rc : (step == 3'd5) ? rd : mul;\n  \
         wire signed [{w1}:0] bk = (step == 3'd1 || step == 3'd3 || step == 3'd5) ? rgr : {w}'sd0;\n  \
         wire signed [{x1}:0] sm_w = bk + mx2;\n  \
         wire signed [{w1}:0] sm = fit(sm_w);\n  \
         always @(posedge clk) begin\n    \
         if (rst) begin\n      busy <= 1'b0; out_valid <= 1'b0; step <= 3'd0; j <= {jb}'d0;\n    \
         end else begin\n      out_valid <= busy && step == 3'd5;\n      \
         if (busy) begin\n        rgr <= sm;\n        \
         if (step == 3'd5) begin\n          step <= 3'd0; j <= j + {jb}'d1;\n          \
         if (j == last) busy <= 1'b0;\n        end else step <= step + 3'd1;\n      end\n      \
         if (in_valid && in_ready) begin\n        \
         ra <= a; rb <= b; rc <= c; rd <= d; rk <= k;\n        \
         last <= ({jb}'d1 << k) + {{{jp}'d0, closes}} - {jb}'d1;\n        \
         j <= {jb}'d0; step <= 3'd0; busy <= 1'b1;\n      end\n    end\n  end\nendmodule\n",
        w1 = w - 1,
        k1 = K_BITS - 1,
        j1 = J_BITS - 1,
        jb = J_BITS,
        jp = J_BITS - 1,
        p1 = p - 1,
        x1 = wide - 1,
    ));
    VerilogModule {
        name: "horner_unit".into(),
        text: s,
    }
}

/// One evaluator transaction: coefficients (from the coefficient unit on random
/// nodes, or anywhere in the word), `k` (mostly short intervals, now and then up to
/// [`MAX_K`]) and `closes`.
pub(crate) fn evaluator_transaction(
    config: &Config,
    rng: &mut SplitMix,
) -> (Coefficients, u32, bool) {
    let word = config.internal_word();
    let c = if rng.below(2) == 0 {
        let set = [NodeSet::Set1, NodeSet::Set2, NodeSet::Quadratic][rng.below(3) as usize];
        let nodes: Vec<i128> = (0..set.nodes().len())
            .map(|_| sample(rng, &word, config.in_bits))
            .collect();
        let mut tally = Tally::default();
        let mut alu = Alu {
            word,
            tally: &mut tally,
        };
        let [a, b, c, d] = coefficients_of(set, config.div3, &mut alu, &nodes);
        Coefficients { a, b, c, d }
    } else {
        let mut f = || sample(rng, &word, config.in_bits);
        Coefficients {
            a: f(),
            b: f(),
            c: f(),
            d: f(),
        }
    };
    let k = if rng.below(100) == 0 {
        rng.below(u64::from(MAX_K) + 1) as u32
    } else {
        rng.below(5) as u32
    };
    (c, k, rng.below(2) == 1)
}

/// The evaluators' corner transactions: every coefficient at the word's largest,
/// smallest or zero value on the shortest intervals (`k` 0 and 1, both `closes`), and
/// the longest interval (`k = MAX_K`) with all coefficients at either extreme.
pub(crate) fn evaluator_corners(config: &Config) -> Vec<(Coefficients, u32, bool)> {
    let max = config.internal_word().max_raw();
    let values = [max, -max - 1, 0];
    let mut out = Vec::new();
    for i in 0..81usize {
        let pick = |digit: u32| values[i / 3usize.pow(digit) % 3];
        let c = Coefficients {
            a: pick(0),
            b: pick(1),
            c: pick(2),
            d: pick(3),
        };
        for (k, closes) in [(0, false), (0, true), (1, true)] {
            out.push((c, k, closes));
        }
    }
    for v in [max, -max - 1] {
        let c = Coefficients {
            a: v,
            b: v,
            c: v,
            d: v,
        };
        out.push((c, MAX_K, true));
    }
    out
}

/// The pixels an evaluator gives of a transaction.
pub(crate) fn pixel_count(k: u32, closes: bool) -> u32 {
    (1 << k) + u32::from(closes)
}

/// The vectors of evaluator `unit` (output port `port`): the corner transactions and
/// `count` random ones (seeded), each with the pixels `pixels` computes of it.
pub(crate) fn evaluator_vectors(
    config: &Config,
    (unit, port): (&str, &str),
    count: usize,
    seed: u64,
    mut pixels: impl FnMut(&Coefficients, u32, bool, &mut Tally) -> Vec<i128>,
) -> Vectors {
    let mut v = Vectors::new(
        unit,
        evaluator_inputs(config),
        vec![Port::new(port, config.internal_word().bits())],
    );
    let mut rng = SplitMix(seed);
    let mut tally = Tally::default();
    let random: Vec<_> = (0..count)
        .map(|_| evaluator_transaction(config, &mut rng))
        .collect();
    for (c, k, closes) in evaluator_corners(config).into_iter().chain(random) {
        let out = pixels(&c, k, closes, &mut tally);
        v.push(
            vec![c.a, c.b, c.c, c.d, i128::from(k), i128::from(closes)],
            out.into_iter().map(|p| vec![p]),
        );
    }
    v
}

/// The corner transactions and `count` random ones (seeded) of the Horner unit, and
/// the pixels the model computes of each.
pub fn horner_vectors(config: &Config, count: usize, seed: u64) -> Vectors {
    let word = config.internal_word();
    evaluator_vectors(
        config,
        ("horner_unit", "rg"),
        count,
        seed,
        |c, k, closes, tally| {
            let mut alu = Alu { word, tally };
            (0..pixel_count(k, closes))
                .map(|j| horner_pixel(&mut alu, c, j, k, None))
                .collect()
        },
    )
}
