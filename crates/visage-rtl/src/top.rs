//! The polynomial datapath's top: input alignment, the coefficient unit (registered
//! once), the evaluator `--eval` names and the output alignment, scheduled as
//! [`IntervalDatapath::shade`](visage_render::datapath::IntervalDatapath::shade) runs
//! an interval.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::coefficients::{coefficient_logic, coefficient_unit, sample};
use super::face::FaceInterval;
use super::fd::{MAX_K, fd_unit};
use super::horner::{K_BITS, horner_unit, pixel_count};
use super::phong::{PhongForm, phong_verilog};
use super::verilog::fit_function;
use super::{Port, Vectors, VerilogModule};
use visage_render::datapath::SplitMix;
use visage_render::datapath::{
    Alu, Config, ForwardDifferences, PhongDatapath, Tally, Word, coefficients_of, horner_pixel,
};
use visage_render::interval::{Eval, NodeSet};

/// Verilog of `x = dst.align(src, from_frac)`: a wiring shift left, or a right shift
/// rounding half up; fitted by `fit_name` (a function from `wide` bits).
fn align_text(
    out: &mut String,
    (dst, dst_name): (&Word, &str),
    (src, from_frac): (&str, u32),
    (fit_name, wide): (&str, u32),
) {
    let x1 = wide - 1;
    if dst.frac >= from_frac {
        let _ = writeln!(
            out,
            "  wire signed [{x1}:0] {dst_name}_w = {src} <<< {};",
            dst.frac - from_frac
        );
    } else {
        let s = from_frac - dst.frac;
        let _ = writeln!(
            out,
            "  wire signed [{x1}:0] {dst_name}_r = {src} + {wide}'sd{};\n  \
             wire signed [{x1}:0] {dst_name}_w = {dst_name}_r >>> {s};",
            1u64 << (s - 1)
        );
    }
    let _ = writeln!(
        out,
        "  wire signed [{}:0] {dst_name} = {fit_name}({dst_name}_w);",
        dst.bits() - 1
    );
}

/// The top `poly_top`: node intensities `n0…` (input word, node order), `k` and
/// `closes` in; `2^k + closes` pixels `pixel` (output word) out, one per evaluator
/// pixel; the coefficients of the next interval are computed while this one is
/// evaluated.
pub fn top_unit(config: &Config, set: NodeSet, eval: Eval) -> VerilogModule {
    let (input, internal, output) = (
        config.input_word(),
        config.internal_word(),
        config.output_word(),
    );
    let (ib, w, ob) = (input.bits(), internal.bits(), output.bits());
    let m = set.nodes().len();
    let (in_wide, out_wide) = (w + ib + 2, w + ob + 2 + config.out_bits);
    let mut s = format!(
        "// Polynomial datapath, node set {set}, {} evaluation: {ib}-bit node intensities\n\
         // aligned to the {w}-bit internal word, coefficients registered once, pixels\n\
         // rounded (half up) and saturated to the {ob}-bit output word.\n\
         module poly_top (\n  input clk,\n  input rst,\n  input in_valid,\n  output in_ready,\n",
        eval_name(eval)
    );
    for i in 0..m {
        let _ = writeln!(s, "  input signed [{}:0] n{i},", ib - 1);
    }
    let _ = writeln!(
        s,
        "  input [{}:0] k,\n  input closes,\n  output out_valid,\n  output signed [{}:0] pixel\n);",
        K_BITS - 1,
        ob - 1
    );
    s.push_str(&fit_function("fit_in", in_wide, w, internal.overflow));
    s.push_str(&fit_function("fit_out", out_wide, ob, output.overflow));
    for i in 0..m {
        align_text(
            &mut s,
            (&internal, &format!("x{i}")),
            (&format!("n{i}"), input.frac),
            ("fit_in", in_wide),
        );
    }
    let w1 = w - 1;
    let _ = writeln!(s, "  wire signed [{w1}:0] a_c, b_c, c_c, d_c;");
    let ports: Vec<String> = (0..m).map(|i| format!(".n{i}(x{i})")).collect();
    let _ = writeln!(
        s,
        "  coef_logic coef_ ({}, .a(a_c), .b(b_c), .c(c_c), .d(d_c));",
        ports.join(", ")
    );
    let _ = write!(
        s,
        "  // The coefficient register: full until the evaluator takes it.\n  \
         reg signed [{w1}:0] ca, cb, cc, cd;\n  reg [{k1}:0] ck;\n  reg cclose, cvalid;\n  \
         wire e_ready, e_valid;\n  wire signed [{w1}:0] e_out;\n  \
         assign in_ready = !cvalid || e_ready;\n  \
         always @(posedge clk) begin\n    if (rst) cvalid <= 1'b0;\n    \
         else if (in_valid && in_ready) begin\n      \
         ca <= a_c; cb <= b_c; cc <= c_c; cd <= d_c; ck <= k; cclose <= closes; cvalid <= 1'b1;\n    \
         end else if (e_ready) cvalid <= 1'b0;\n  end\n  \
         {} eval_ (.clk(clk), .rst(rst), .in_valid(cvalid), .in_ready(e_ready),\n    \
         .a(ca), .b(cb), .c(cc), .d(cd), .k(ck), .closes(cclose), .out_valid(e_valid), .{}(e_out));\n  \
         assign out_valid = e_valid;\n",
        match eval {
            Eval::Horner => "horner_unit",
            Eval::Fd => "fd_unit",
        },
        match eval {
            Eval::Horner => "rg",
            Eval::Fd => "p",
        },
        k1 = K_BITS - 1,
    );
    align_text(
        &mut s,
        (&output, "pixel_c"),
        ("e_out", internal.frac),
        ("fit_out", out_wide),
    );
    s.push_str("  assign pixel = pixel_c;\nendmodule\n");
    VerilogModule {
        name: "poly_top".into(),
        text: s,
    }
}

/// `horner` or `fd`.
pub(crate) fn eval_name(eval: Eval) -> &'static str {
    match eval {
        Eval::Horner => "horner",
        Eval::Fd => "fd",
    }
}

/// Every module of the datapath for `set` and `eval`, the top last (the coefficient
/// unit and both evaluators are stream units of their own too).
pub fn units(config: &Config, set: NodeSet, eval: Eval) -> Vec<VerilogModule> {
    vec![
        coefficient_logic(config, set),
        coefficient_unit(config, set),
        horner_unit(config),
        fd_unit(config),
        top_unit(config, set, eval),
    ]
}

/// Every module `visage rtl` writes: [`units`] and the Phong unit `phong` in both
/// forms.
pub fn design(
    config: &Config,
    set: NodeSet,
    eval: Eval,
    phong: &PhongDatapath,
) -> Vec<VerilogModule> {
    let mut modules = units(config, set, eval);
    modules.extend(PhongForm::ALL.map(|form| phong_verilog(phong, form)));
    modules
}

/// Writes every module of [`design`] as `<name>.v` into `dir`; returns the paths.
pub fn write_rtl(
    config: &Config,
    set: NodeSet,
    eval: Eval,
    phong: &PhongDatapath,
    dir: &Path,
) -> std::io::Result<Vec<PathBuf>> {
    design(config, set, eval, phong)
        .into_iter()
        .map(|m| {
            let path = dir.join(format!("{}.v", m.name));
            std::fs::write(&path, m.text)?;
            Ok(path)
        })
        .collect()
}

/// The top's vectors, empty.
fn top_vectors_empty(config: &Config, set: NodeSet) -> Vectors {
    let ib = config.input_word().bits();
    let mut inputs: Vec<Port> = (0..set.nodes().len())
        .map(|i| Port::new(format!("n{i}"), ib))
        .collect();
    inputs.push(Port::new("k", K_BITS));
    inputs.push(Port::new("closes", 1));
    Vectors::new(
        "poly_top",
        inputs,
        vec![Port::new("pixel", config.output_word().bits())],
    )
}

/// The pixels (output word, raw) of one interval as the datapath computes them:
/// `nodes` raw in the input word.
fn top_pixels(
    config: &Config,
    set: NodeSet,
    eval: Eval,
    nodes: &[i128],
    k: u32,
    closes: bool,
) -> Vec<Vec<i128>> {
    let (input, internal, output) = (
        config.input_word(),
        config.internal_word(),
        config.output_word(),
    );
    let mut tally = Tally::default();
    let aligned: Vec<i128> = nodes
        .iter()
        .map(|&r| internal.align(r, input.frac, &mut tally))
        .collect();
    let mut alu = Alu {
        word: internal,
        tally: &mut tally,
    };
    let [a, b, c, d] = coefficients_of(set, config.div3, &mut alu, &aligned);
    let c = visage_render::datapath::Coefficients { a, b, c, d };
    let mut fd = ForwardDifferences::new(&c, k, internal, &mut tally);
    (0..pixel_count(k, closes))
        .map(|j| {
            let raw = match eval {
                Eval::Horner => {
                    let mut alu = Alu {
                        word: internal,
                        tally: &mut tally,
                    };
                    horner_pixel(&mut alu, &c, j, k, None)
                }
                Eval::Fd => fd.step(&mut tally),
            };
            vec![output.align(raw, internal.frac, &mut tally)]
        })
        .collect()
}

/// The corner intervals (every node at the input word's largest, smallest or zero
/// value; `k` 0 and 1) and `count` random ones through the top (seeded): node
/// intensities anywhere in the input word, mostly short intervals.
pub fn top_vectors(config: &Config, set: NodeSet, eval: Eval, count: usize, seed: u64) -> Vectors {
    let input = config.input_word();
    let mut v = top_vectors_empty(config, set);
    let m = set.nodes().len();
    let max = input.max_raw();
    let values = [max, -max - 1, 0];
    for i in 0..3usize.pow(m as u32) {
        let nodes: Vec<i128> = (0..m)
            .map(|d| values[i / 3usize.pow(d as u32) % 3])
            .collect();
        for (k, closes) in [(0, true), (1, false)] {
            let pixels = top_pixels(config, set, eval, &nodes, k, closes);
            let mut t = nodes.clone();
            t.extend([i128::from(k), i128::from(closes)]);
            v.push(t, pixels);
        }
    }
    let mut rng = SplitMix(seed);
    for _ in 0..count {
        let nodes: Vec<i128> = (0..set.nodes().len())
            .map(|_| sample(&mut rng, &input, config.in_bits))
            .collect();
        let k = if rng.below(100) == 0 {
            rng.below(u64::from(MAX_K) + 1) as u32
        } else {
            rng.below(5) as u32
        };
        let closes = rng.below(2) == 1;
        let pixels = top_pixels(config, set, eval, &nodes, k, closes);
        let mut t = nodes;
        t.extend([i128::from(k), i128::from(closes)]);
        v.push(t, pixels);
    }
    v
}

/// The top's vectors of `intervals` (those of node set `set`): the node intensities
/// quantised to the input word as
/// [`IntervalDatapath::shade`](visage_render::datapath::IntervalDatapath::shade) does.
pub fn top_face_vectors(
    config: &Config,
    set: NodeSet,
    eval: Eval,
    intervals: &[FaceInterval],
) -> Vectors {
    let input = config.input_word();
    let mut v = top_vectors_empty(config, set);
    let mut tally = Tally::default();
    for iv in intervals.iter().filter(|iv| iv.set == set) {
        let nodes: Vec<i128> = iv
            .nodes
            .iter()
            .map(|&x| input.quantise(f64::from(x), &mut tally))
            .collect();
        let pixels = top_pixels(config, set, eval, &nodes, iv.k, iv.closes);
        let mut t = nodes;
        t.extend([i128::from(iv.k), i128::from(iv.closes)]);
        v.push(t, pixels);
    }
    v
}
