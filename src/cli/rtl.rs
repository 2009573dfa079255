//! `visage rtl`: the datapath's Verilog (the polynomial units, the top and the Phong
//! unit in both forms) and its vectors from the model; optionally co-simulated on
//! Icarus and Verilator, or synthesized and compared per pixel (`rtl_synth`).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context;
use clap::Args;
use std::sync::Arc;

use visage_mesh::default_face::default_face;
use visage_render::datapath::Config;
use visage_render::datapath::PhongDatapath;
use visage_render::shading::{Eval, NodeSet};
use visage_render::{Lighting, Scene};
use visage_rtl::silicon::WorkloadKind;
use visage_rtl::{
    Outcome, PhongForm, Simulator, Vectors, VerilogModule, coefficient_logic, coefficient_unit,
    coefficient_vectors, face_intervals, fd_unit, fd_vectors, horner_unit, horner_vectors,
    phong_vectors, phong_verilog, run_cosim, testbench, top_face_vectors, top_vectors, units,
    write_rtl,
};

use super::datapath::parse_nodes;
use super::datapath_args::DatapathArgs;
use super::scene_args::parse_lighting;

/// Arguments of `visage rtl`.
#[derive(Debug, Args)]
pub struct RtlArgs {
    /// Directory for the Verilog, the vectors and the testbenches (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// Node set of the coefficient unit and the top: 1, 2 or quadratic.
    #[arg(long, default_value = "1", value_parser = parse_nodes)]
    pub nodes: NodeSet,
    /// Evaluation unit of the top: horner or fd.
    #[arg(long, default_value = "horner")]
    pub eval: Eval,
    /// Word widths and units.
    #[command(flatten)]
    pub datapath: DatapathArgs,
    /// Lights whose constants the Phong unit holds (the default face's rig): two-point
    /// or three-point.
    #[arg(long, default_value = "two-point", value_parser = parse_lighting)]
    pub lighting: Lighting,
    /// Shininess exponent of the Phong unit's power (the default material's if absent).
    #[arg(long)]
    pub shininess: Option<f32>,
    /// Co-simulate every unit against the model on Icarus and Verilator.
    #[arg(long, conflicts_with = "synth")]
    pub cosim: bool,
    /// Synthesize every unit onto the OSU 0.18 µm cells (both ABC scripts) and compare
    /// the designs per pixel on the three workloads (minutes per unit; results are
    /// kept in DIR/synth and reused while a unit's Verilog is unchanged).
    #[arg(long)]
    pub synth: bool,
    /// With --cosim: random transactions per unit on Verilator (Icarus, four-state and
    /// slower, runs a twentieth of them, at least 2000).
    #[arg(long, default_value_t = 1_000_000, requires = "cosim")]
    pub vectors: usize,
}

/// Seed of the random vectors (fixed: the same command writes the same files).
const SEED: u64 = 0x5eed_2026;
/// Random transactions per unit written without --cosim.
const WRITTEN_VECTORS: usize = 1000;
/// Picture size of the default face whose intervals join the top's vectors.
const FACE_PX: u32 = 512;

/// The Phong unit of the default face's scene with `args`' lights and shininess.
fn phong_unit(args: &RtlArgs, config: &Config) -> anyhow::Result<PhongDatapath> {
    let mut scene = Scene::new(Arc::new(default_face()));
    scene.lights = args.lighting.lights(None);
    if let Some(n) = args.shininess {
        if !(n.is_finite() && n >= 0.0) {
            anyhow::bail!("--shininess must be a non-negative number, got {n}");
        }
        scene.material.n = n;
    }
    Ok(WorkloadKind::phong_unit(&scene, config))
}

/// Every stream unit: its modules and vectors of `count` random transactions (the
/// top's with the default face's intervals too).
fn unit_vectors(
    config: &Config,
    set: NodeSet,
    eval: Eval,
    phong: &PhongDatapath,
    count: usize,
) -> Vec<(Vec<VerilogModule>, Vectors)> {
    let mut top = top_vectors(config, set, eval, count, SEED);
    top.append(top_face_vectors(
        config,
        set,
        eval,
        &face_intervals(config, set, eval, FACE_PX),
    ));
    vec![
        (
            vec![
                coefficient_logic(config, set),
                coefficient_unit(config, set),
            ],
            coefficient_vectors(config, set, count, SEED),
        ),
        (
            vec![horner_unit(config)],
            horner_vectors(config, count, SEED),
        ),
        (vec![fd_unit(config)], fd_vectors(config, count, SEED)),
        (units(config, set, eval), top),
    ]
    .into_iter()
    .chain(PhongForm::ALL.map(|form| {
        (
            vec![phong_verilog(phong, form)],
            phong_vectors(phong, form, count, SEED),
        )
    }))
    .collect()
}

/// Writes `vectors` and their testbench `tb_<unit>.v` into `dir`.
fn write_vectors(vectors: &Vectors, dir: &Path) -> anyhow::Result<()> {
    vectors
        .write(dir)
        .with_context(|| format!("cannot write {}", dir.display()))?;
    let tb = dir.join(format!("tb_{}.v", vectors.unit));
    std::fs::write(&tb, testbench(vectors, vectors.timeout_cycles()))
        .with_context(|| format!("cannot write {}", tb.display()))
}

/// Runs `visage rtl`.
pub fn run(args: &RtlArgs) -> anyhow::Result<()> {
    let config = args.datapath.config()?;
    let out = &args.out;
    std::fs::create_dir_all(out).with_context(|| format!("cannot write {}", out.display()))?;
    let phong = phong_unit(args, &config)?;
    let files = write_rtl(&config, args.nodes, args.eval, &phong, out)
        .with_context(|| format!("cannot write {}", out.display()))?;
    if args.synth {
        return super::rtl_synth::run(&config, args.nodes, out);
    }
    if !args.cosim {
        let units = unit_vectors(&config, args.nodes, args.eval, &phong, WRITTEN_VECTORS);
        for (_, vectors) in &units {
            write_vectors(vectors, out)?;
        }
        println!(
            "wrote {} Verilog modules and the vectors and testbenches of {} units to {}",
            files.len(),
            units.len(),
            out.display()
        );
        return Ok(());
    }
    let mut table = String::from(
        "| unit | simulator | vectors | outputs | mismatches | wall s |\n|---|---|---|---|---|---|\n",
    );
    for (simulator, count) in [
        (Simulator::Verilator, args.vectors),
        (
            Simulator::Icarus,
            (args.vectors / 20).max(2000).min(args.vectors),
        ),
    ] {
        let dir = out.join("cosim").join(simulator.to_string());
        std::fs::create_dir_all(&dir).with_context(|| format!("cannot write {}", dir.display()))?;
        for (modules, vectors) in unit_vectors(&config, args.nodes, args.eval, &phong, count) {
            eprint!(
                "co-simulating {} on {simulator} ({} transactions, {} outputs)… ",
                vectors.unit,
                vectors.transactions.len(),
                vectors.expected.len()
            );
            let outcome = run_cosim(simulator, &modules, &vectors, &dir);
            eprintln!(
                "{}",
                match &outcome {
                    Ok(Outcome::Passed(c)) => format!("passed, {:.1} s", c.wall_s),
                    Ok(skipped) => skipped.to_string(),
                    Err(_) => "failed".into(),
                }
            );
            match outcome {
                Ok(Outcome::Passed(c)) => {
                    let _ = writeln!(
                        table,
                        "| {} | {} | {} | {} | {} | {:.1} |",
                        c.unit, c.simulator, c.vectors, c.outputs, c.mismatches, c.wall_s
                    );
                }
                Ok(skipped @ Outcome::Skipped { .. }) => {
                    let _ = writeln!(
                        table,
                        "| {} | {simulator} | {skipped} | | | |",
                        vectors.unit
                    );
                }
                Err(e) => {
                    print!("{table}");
                    return Err(e.into());
                }
            }
        }
    }
    print!("{table}");
    Ok(())
}
