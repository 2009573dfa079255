//! `visage datapath`: one interval through the simulated hardware, every register
//! transfer printed, optionally traced as VCD.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_render::datapath::{Bk, IntervalRun, Mx1, Mx2, simulate_interval, write_vcd};
use visage_render::shading::{Eval, NodeSet};

use super::datapath_args::DatapathArgs;

/// Arguments of `visage datapath`.
#[derive(Debug, Args)]
pub struct DatapathCmdArgs {
    /// Node intensities in the paper's naming: I1 = I(0), I2 = I(1), I3 = I(1/2), and
    /// I4 = I(1/4) (set 1) or I(3/4) (set 2); three values for the quadratic.
    #[arg(
        long,
        value_delimiter = ',',
        allow_negative_numbers = true,
        required = true
    )]
    pub samples: Vec<f64>,
    /// Node set: 1, 2 or quadratic.
    #[arg(long, default_value = "1", value_parser = parse_nodes)]
    pub nodes: NodeSet,
    /// Interval width in pixels (a power of two).
    #[arg(long, default_value_t = 16)]
    pub width: u32,
    /// Evaluation unit: horner (the micro-step table) or fd (forward differences).
    #[arg(long, default_value = "horner")]
    pub eval: Eval,
    /// Word widths and units.
    #[command(flatten)]
    pub datapath: DatapathArgs,
    /// Write the results as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write a VCD trace of every register transfer here (GTKWave, Surfer).
    #[arg(long)]
    pub vcd: Option<PathBuf>,
}

pub(super) fn parse_nodes(s: &str) -> Result<NodeSet, String> {
    match s {
        "1" => Ok(NodeSet::Set1),
        "2" => Ok(NodeSet::Set2),
        "quadratic" | "q" => Ok(NodeSet::Quadratic),
        other => Err(format!(
            "unknown node set '{other}' (expected 1, 2 or quadratic)"
        )),
    }
}

/// Samples in the paper's naming to node order (t ascending).
fn node_order(set: NodeSet, paper: &[f64]) -> Vec<f64> {
    match (set, paper) {
        (NodeSet::Set1, [i1, i2, i3, i4]) => vec![*i1, *i4, *i3, *i2],
        (NodeSet::Set2, [i1, i2, i3, i4]) => vec![*i1, *i3, *i4, *i2],
        (NodeSet::Quadratic, [i1, i2, i3]) => vec![*i1, *i3, *i2],
        _ => paper.to_vec(),
    }
}

#[derive(Serialize)]
struct Report<'a> {
    nodes: String,
    width: u32,
    eval: String,
    bits: serde_json::Value,
    coefficients: serde_json::Value,
    coefficients_raw: serde_json::Value,
    pixels: Vec<serde_json::Value>,
    cycles: u64,
    div3: serde_json::Value,
    steps: &'a [visage_render::datapath::MicroStep],
    operations: serde_json::Value,
}

/// Runs `visage datapath`.
pub fn run(args: &DatapathCmdArgs) -> anyhow::Result<()> {
    let config = args.datapath.config()?;
    let samples = node_order(args.nodes, &args.samples);
    let run = simulate_interval(&config, args.nodes, args.eval, &samples, args.width)?;
    print!("{}", text(&config, &run));
    if let Some(path) = &args.json {
        let [a, b, c, d] = run.decoded;
        let report = Report {
            nodes: run.set.to_string(),
            width: run.width,
            eval: format!("{:?}", run.eval).to_lowercase(),
            bits: serde_json::json!({
                "in": config.in_bits, "frac": config.frac_bits, "out": config.out_bits,
                "internal_word_bits": config.internal_word().bits(),
                "overflow": config.overflow,
            }),
            coefficients: serde_json::json!({"A": a, "B": b, "C": c, "D": d}),
            coefficients_raw: serde_json::json!({
                "A": run.coefficients.a.to_string(), "B": run.coefficients.b.to_string(),
                "C": run.coefficients.c.to_string(), "D": run.coefficients.d.to_string(),
            }),
            pixels: run
                .pixels
                .iter()
                .map(|p| serde_json::json!({"x": p.x, "t": p.t, "value": p.value}))
                .collect(),
            cycles: run.cycles,
            div3: serde_json::json!({
                "variant": config.div3.to_string(),
                "relative_error": config.div3.relative_error(),
            }),
            steps: &run.steps,
            operations: serde_json::json!({
                "coefficient_unit": run.coefficient_tally,
                "evaluation": run.eval_tally,
            }),
        };
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.vcd {
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        write_vcd(std::io::BufWriter::new(file), &config, &run)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn text(config: &visage_render::datapath::Config, run: &IntervalRun) -> String {
    let internal = config.internal_word();
    let hex_digits = internal.bits().div_ceil(4) as usize;
    let hex = |raw: i128| {
        let mask = (1i128 << internal.bits()) - 1;
        format!("{:0w$x}", raw & mask, w = hex_digits)
    };
    let (num, den) = config.div3.relative_error_fraction();
    let mut s = format!(
        "node set {}, w = {}, {} evaluation; /3 {} (relative error {num:+}/{den} = {:+.5} %)\n\
         words: in {} + 1 integer bit, internal {} bits ({} fraction, {}), out {} fraction bits\n\n\
         coefficients\n| | raw (hex) | value |\n|---|---|---|\n",
        run.set,
        run.width,
        format!("{:?}", run.eval).to_lowercase(),
        config.div3,
        100.0 * config.div3.relative_error(),
        config.in_bits,
        internal.bits(),
        config.frac_bits,
        match config.overflow {
            visage_render::datapath::Overflow::Saturate => "saturating",
            visage_render::datapath::Overflow::Wrap => "wrapping",
        },
        config.out_bits,
    );
    let c = run.coefficients;
    for (name, raw, value) in [
        ("A", c.a, run.decoded[0]),
        ("B", c.b, run.decoded[1]),
        ("C", c.c, run.decoded[2]),
        ("D", c.d, run.decoded[3]),
    ] {
        let _ = writeln!(s, "| {name} | {} | {value:.6} |", hex(raw));
    }
    s.push_str("\npixels\n| x | t | value |\n|---|---|---|\n");
    for p in &run.pixels {
        let _ = writeln!(s, "| {} | {:.4} | {:.6} |", p.x, p.t, p.value);
    }
    match run.eval {
        Eval::Horner => {
            s.push_str("\nmicro-steps\n| pixel | step | MX1 | MX2 | BK | MUL | Sm | RG |\n|---|---|---|---|---|---|---|---|\n");
            for m in &run.steps {
                let mx1 = match m.mx1 {
                    Mx1::Idle => "-",
                    Mx1::A => "A",
                    Mx1::Rg => "RG",
                };
                let mx2 = match m.mx2 {
                    Mx2::LoadB => "B (load)",
                    Mx2::Mul => "MUL",
                    Mx2::C => "C",
                    Mx2::D => "D",
                };
                let bk = if m.bk == Bk::Pass { "pass" } else { "zero" };
                let _ = writeln!(
                    s,
                    "| {} | {} | {mx1} | {mx2} | {bk} | {:.6} | {:.6} | {:.6} |",
                    m.pixel,
                    m.step,
                    internal.decode(m.mul),
                    internal.decode(m.sm),
                    internal.decode(m.rg)
                );
            }
        }
        Eval::Fd => {
            s.push_str("\nforward differences (before each pixel)\n| pixel | v | d1 | d2 | d3 |\n|---|---|---|---|---|\n");
            for (i, f) in run.fd_states.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "| {i} | {:.6} | {:.3e} | {:.3e} | {:.3e} |",
                    f.word.decode(f.v),
                    f.word.decode(f.d1),
                    f.word.decode(f.d2),
                    f.word.decode(f.d3)
                );
            }
        }
    }
    let _ = writeln!(
        s,
        "\ncycles: {} (coefficient unit 1, then {} per pixel × {} pixels)",
        run.cycles,
        (run.cycles - 1) / (u64::from(run.width) + 1),
        run.width + 1
    );
    s
}
