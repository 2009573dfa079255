//! `visage rtl --synth`: every unit synthesized onto the OSU 0.18 µm cells with both
//! ABC scripts, and the designs compared per pixel on the three workloads
//! (`visage_rtl::silicon`).

use std::fmt::Write as _;
use std::path::Path;
use std::time::Instant;

use anyhow::Context;
use serde::Serialize;
use visage_render::datapath::Config;
use visage_render::shading::{Eval, NodeSet};
use visage_rtl::silicon::{
    Design, DesignUnits, UnitFigures, Workload, WorkloadKind, designs, measure_workload,
};
use visage_rtl::synth::{AbcScript, Liberty, SynthReport, synthesize_cached, tool_versions};
use visage_rtl::{
    PhongForm, VerilogModule, coefficient_logic, coefficient_unit, fd_unit, horner_unit,
    phong_verilog, units,
};

/// One synthesized unit: its label in tables and its report per script.
#[derive(Debug, Serialize)]
struct UnitRow {
    label: String,
    reports: Vec<SynthReport>,
}

/// One workload's measurements and its designs per script.
#[derive(Debug, Serialize)]
struct WorkloadRow {
    workload: Workload,
    designs: Vec<(AbcScript, Vec<Design>)>,
}

/// Everything `--synth` found, as `silicon.json`.
#[derive(Debug, Serialize)]
struct Silicon {
    tools: Vec<(String, String)>,
    liberty: String,
    nand2_um2: f64,
    config: Config,
    nodes: String,
    units: Vec<UnitRow>,
    workloads: Vec<WorkloadRow>,
}

/// A unit to synthesize: label, modules, top.
struct Job {
    label: String,
    modules: Vec<VerilogModule>,
    top: String,
}

/// The units: the polynomial ones from `config` and `set`, and each workload's Phong
/// unit in both forms.
fn jobs(config: &Config, set: NodeSet) -> Vec<Job> {
    let job = |label: &str, modules: Vec<VerilogModule>, top: &str| Job {
        label: label.to_string(),
        modules,
        top: top.to_string(),
    };
    let mut jobs = vec![
        job(
            "coef_unit",
            vec![
                coefficient_logic(config, set),
                coefficient_unit(config, set),
            ],
            "coef_unit",
        ),
        job("horner_unit", vec![horner_unit(config)], "horner_unit"),
        job("fd_unit", vec![fd_unit(config)], "fd_unit"),
        job("poly_top fd", units(config, set, Eval::Fd), "poly_top"),
        job(
            "poly_top horner",
            units(config, set, Eval::Horner),
            "poly_top",
        ),
    ];
    for kind in WorkloadKind::ALL {
        let unit = WorkloadKind::phong_unit(&kind.scene(), config);
        for form in PhongForm::ALL {
            jobs.push(job(
                &format!("{} {}", form.module_name(), kind.key()),
                vec![phong_verilog(&unit, form)],
                form.module_name(),
            ));
        }
    }
    jobs
}

/// The period a report gives: OpenSTA's, else ABC's delay.
fn period_ns(r: &SynthReport) -> f64 {
    r.period_ns.unwrap_or(r.abc_delay_ns)
}

/// Runs `visage rtl --synth` into `out`.
pub fn run(config: &Config, set: NodeSet, out: &Path) -> anyhow::Result<()> {
    let path = Liberty::find()
        .context("the OSU 0.18 µm cell library is not installed: scripts/osu018.sh fetches it")?;
    let liberty = Liberty::read(&path)?;
    let mut text = String::new();
    let _ = writeln!(
        text,
        "Synthesis onto {} (NAND2X1 {} µm²); flip-flops mapped by dfflibmap; period by OpenSTA register to register\n",
        path.display(),
        liberty.nand2_area_um2
    );
    text.push_str(
        "| unit | ABC script | cells | area µm² | NAND2 eq | flip-flops | depth (cells) | ABC delay ns | period ns |\n|---|---|---|---|---|---|---|---|---|\n",
    );
    let mut rows = Vec::new();
    for job in jobs(config, set) {
        let work = out.join("synth").join(job.label.replace(' ', "-"));
        let mut reports = Vec::new();
        for script in AbcScript::ALL {
            let t0 = Instant::now();
            eprint!("synthesizing {} ({})… ", job.label, script.word());
            let r = synthesize_cached(&job.modules, &job.top, &liberty, script, &work)?;
            eprintln!("{:.0} s", t0.elapsed().as_secs_f64());
            let _ = writeln!(
                text,
                "| {} | {} | {} | {:.0} | {:.0} | {} | {} | {:.2} | {} |",
                job.label,
                script.word(),
                r.cells,
                r.area_um2,
                r.nand2_eq,
                r.flip_flops,
                r.depth_cells,
                r.abc_delay_ns,
                r.period_ns.map_or("-".into(), |p| format!("{p:.2}")),
            );
            reports.push(r);
        }
        rows.push(UnitRow {
            label: job.label,
            reports,
        });
    }
    let figures = |label: &str, script: AbcScript| -> anyhow::Result<UnitFigures> {
        let r = rows
            .iter()
            .find(|u| u.label == label)
            .and_then(|u| u.reports.iter().find(|r| r.script == script))
            .with_context(|| format!("no synthesis of {label}"))?;
        Ok(UnitFigures {
            area_um2: r.area_um2,
            period_ns: period_ns(r),
        })
    };
    let mut workloads = Vec::new();
    for kind in WorkloadKind::ALL {
        let t0 = Instant::now();
        eprint!("measuring {}… ", kind.name());
        let w = measure_workload(kind, config, set);
        eprintln!("{:.0} s", t0.elapsed().as_secs_f64());
        let _ = writeln!(
            text,
            "\n{}: {} px covered; Phong-unit pixels (nodes and exact) {:.3} a pixel; {:.1} px an interval; sequential Phong {} cycles/px, sequential polynomial {:.2} cycles/px\n\
             Phong unit on this workload's normals vs f64: NMSE diffuse {:.2e}, specular {:.2e}; max {:.3} / {:.3} LSB (8-bit)\n",
            w.name,
            w.covered_px,
            w.phong_per_px,
            w.mean_interval_px,
            w.phong_seq_cycles,
            w.horner_cycles_per_px,
            w.phong_vs_f64.nmse_diffuse,
            w.phong_vs_f64.nmse_specular,
            w.phong_vs_f64.max_lsb_diffuse,
            w.phong_vs_f64.max_lsb_specular,
        );
        text.push_str(
            "| design | ABC script | Phong units | area µm² | NAND2 eq | period ns | cycles/px | ns/px | area×time µm²·ns/px | per pipelined-Phong area | NMSE | NMSE diff | NMSE spec | max LSB |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        let mut by_script = Vec::new();
        for script in AbcScript::ALL {
            let k = kind.key();
            let u = DesignUnits {
                top_fd: figures("poly_top fd", script)?,
                top_horner: figures("poly_top horner", script)?,
                phong_seq: figures(&format!("phong_seq {k}"), script)?,
                phong_pipe: figures(&format!("phong_pipe {k}"), script)?,
                nand2_um2: liberty.nand2_area_um2,
            };
            let ds = designs(&w, &u);
            for d in &ds {
                let _ = writeln!(
                    text,
                    "| {} | {} | {} | {:.0} | {:.0} | {:.2} | {:.2} | {:.2} | {:.3e} | {:.2} | {:.2e} | {:.2e} | {:.2e} | {:.2} |",
                    d.name,
                    script.word(),
                    d.phong_units,
                    d.area_um2,
                    d.nand2_eq,
                    d.period_ns,
                    d.cycles_per_px,
                    d.ns_per_px,
                    d.area_ns_per_px,
                    d.per_phong_area,
                    d.accuracy.nmse,
                    d.accuracy.nmse_diffuse,
                    d.accuracy.nmse_specular,
                    d.accuracy.max_lsb,
                );
            }
            by_script.push((script, ds));
        }
        workloads.push(WorkloadRow {
            workload: w,
            designs: by_script,
        });
    }
    let tools = tool_versions();
    text.push_str("\nTools:");
    for (tool, version) in &tools {
        let _ = write!(text, " {tool}: {version};");
    }
    text.push('\n');
    print!("{text}");
    let silicon = Silicon {
        tools,
        liberty: path.display().to_string(),
        nand2_um2: liberty.nand2_area_um2,
        config: *config,
        nodes: set.to_string(),
        units: rows,
        workloads,
    };
    let md = out.join("silicon.md");
    std::fs::write(&md, &text).with_context(|| format!("cannot write {}", md.display()))?;
    let json = out.join("silicon.json");
    std::fs::write(&json, serde_json::to_string_pretty(&silicon)?)
        .with_context(|| format!("cannot write {}", json.display()))?;
    eprintln!("wrote {} and {}", md.display(), json.display());
    Ok(())
}
