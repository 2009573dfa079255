//! `visage error_stats`: the reference (exact Phong) and each mode on the same scene, with
//! error metrics, operation counts and paired timings.

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_face::regions::Region;
use visage_render::datapath::FrameReport;
use visage_render::frame_metrics::{ErrorStats, error_stats, error_stats_by_region};
use visage_render::raster::mean_run_px;
use visage_render::{Renderer, Scene, Shading, ShadingMode};

use super::render::median;
use super::scene_args::SceneArgs;
use super::shading_args::{HeatmapArgs, ShadingArgs};

/// Options of `visage error_stats`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub shading: ShadingArgs,
    /// Modes to compare with exact Phong, comma-separated.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "phong,linear,quadratic,cubic,adaptive,adaptive-auto"
    )]
    pub modes: Vec<ShadingMode>,
    /// Write the results as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the results as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Write each mode's error heatmap (MODE.png) into this folder.
    #[arg(long)]
    pub heatmap_dir: Option<PathBuf>,
    #[command(flatten)]
    pub heatmap_scale: HeatmapArgs,
    /// datapath: one row per /3 variant and input width 8, 12 and 16 (internal words
    /// four bits wider, outputs as wide as the inputs) instead of the --div3/--bits
    /// given.
    #[arg(long)]
    pub sweep: bool,
    /// Paired repeats for the timings (the median ratio is reported).
    #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
    /// Draw and measure each mode on the GPU (`visage-gpu`), with the CPU's NMSE and
    /// the GPU frame's NMSE against the CPU's beside it; modes the GPU does not draw,
    /// or no adapter, fall back to the CPU with a note.
    #[arg(long)]
    pub gpu: bool,
}

/// One region's errors.
#[derive(Debug, Serialize)]
pub struct RegionRow {
    pub(crate) id: u8,
    pub(crate) name: &'static str,
    pub(crate) nmse: f64,
    pub(crate) max_err_lsb: f64,
}

impl RegionRow {
    /// The rows of `error_stats_by_region`' figures, named.
    pub(crate) fn all(regions: Vec<(u8, ErrorStats)>) -> Vec<RegionRow> {
        regions
            .into_iter()
            .map(|(id, s)| RegionRow {
                id,
                name: Region::from_id(id).map_or("unknown", Region::name),
                nmse: s.nmse,
                max_err_lsb: s.max_err_lsb,
            })
            .collect()
    }
}

/// Operations per covered pixel.
#[derive(Debug, Serialize)]
pub struct OpsPerPx {
    add: f64,
    mul: f64,
    div: f64,
    sqrt: f64,
    pow: f64,
}

/// The simulated hardware's figures of a `datapath` row.
#[derive(Debug, Serialize)]
pub struct DatapathRow {
    div3: String,
    in_bits: u32,
    frac_bits: u32,
    out_bits: u32,
    /// Cycles, resources and the modelled speedup over the Phong datapath.
    report: FrameReport,
    /// NMSE of the hardware's image against the float polynomial on the same intervals.
    nmse_vs_float: f64,
    /// Max error against the float polynomial, 8-bit LSB.
    max_err_lsb_vs_float: f64,
}

/// One mode's results.
#[derive(Debug, Serialize)]
pub struct ModeRow {
    pub(crate) mode: ShadingMode,
    /// The row's name in the table (the mode, plus the datapath variant).
    pub(crate) label: String,
    pub(crate) interval: u32,
    pub(crate) nmse: f64,
    pub(crate) nmse_diffuse: f64,
    pub(crate) nmse_specular: f64,
    pub(crate) psnr_db: f64,
    pub(crate) max_err_lsb: f64,
    pub(crate) over_1lsb_frac: f64,
    pub(crate) regions: Vec<RegionRow>,
    pub(crate) exact_evals_per_px: f64,
    pub(crate) ops_per_px: OpsPerPx,
    pub(crate) mean_run_px: f64,
    pub(crate) shade_ns_per_px: f64,
    pub(crate) speedup_vs_phong: f64,
    pub(crate) modelled_speedup: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) datapath: Option<DatapathRow>,
}

/// The whole comparison.
#[derive(Debug, Serialize)]
pub struct Report {
    pub(crate) mesh: String,
    pub(crate) size: [u32; 2],
    pub(crate) covered_px: usize,
    pub(crate) repeat: u32,
    pub(crate) modes: Vec<ModeRow>,
}

/// Renders and measures every mode against exact Phong.
pub fn measure(
    scene: &Scene,
    size: (u32, u32),
    args: &ShadingArgs,
    modes: &[ShadingMode],
    repeat: u32,
    heatmaps: Option<(&std::path::Path, visage_render::heatmap::HeatmapScale)>,
    sweep: bool,
) -> anyhow::Result<Report> {
    let (w, h) = size;
    // Intensities are recorded for their own error metrics.
    let recording = |mode| {
        args.shading(mode).map(|s| Shading {
            record_intensities: true,
            ..s
        })
    };
    let phong = recording(ShadingMode::Phong)?;
    let mut reference = Renderer::default();
    reference.render(scene, w, h, &phong);
    let covered = reference.covered_px.max(1) as f64;
    let cost = args.latencies;
    let phong_cost = cost.cost(&reference.counts);
    let mut jobs = Vec::new();
    for &mode in modes {
        let shading = recording(mode)?;
        if mode == ShadingMode::Datapath && sweep {
            for div3 in visage_render::datapath::Div3::ALL {
                for in_bits in [8, 12, 16] {
                    let datapath = visage_render::datapath::Config {
                        div3,
                        in_bits,
                        frac_bits: in_bits + 4,
                        out_bits: in_bits,
                        ..shading.datapath
                    };
                    jobs.push(Shading {
                        datapath,
                        ..shading.clone()
                    });
                }
            }
        } else {
            jobs.push(shading);
        }
    }
    let mut rows = Vec::new();
    for shading in jobs {
        let mode = shading.mode;
        let label = if mode == ShadingMode::Datapath {
            let d = &shading.datapath;
            format!(
                "datapath {} in={} frac={} out={}",
                d.div3, d.in_bits, d.frac_bits, d.out_bits
            )
        } else {
            mode.to_string()
        };
        let mut renderer = Renderer::default();
        let mut ratios = Vec::new();
        let mut ns = Vec::new();
        for _ in 0..repeat {
            reference.render(scene, w, h, &phong);
            renderer.render(scene, w, h, &shading);
            ratios.push(reference.shade_cpu_ms / renderer.shade_cpu_ms.max(1e-9));
            ns.push(renderer.shade_ns_per_px());
        }
        let stats: ErrorStats = error_stats(&renderer.frame, &reference.frame);
        let datapath = if mode == ShadingMode::Datapath {
            let float = Shading {
                datapath_float: true,
                ..shading.clone()
            };
            let reference_float = visage_render::render(scene, w, h, float);
            let vs_float = error_stats(&renderer.frame, &reference_float.frame);
            let d = &shading.datapath;
            Some(DatapathRow {
                div3: d.div3.to_string(),
                in_bits: d.in_bits,
                frac_bits: d.frac_bits,
                out_bits: d.out_bits,
                report: FrameReport::new(
                    d,
                    shading.nodes,
                    shading.eval,
                    (scene.lights.len(), scene.material.n),
                    renderer.covered_px as u64,
                    renderer.counts.datapath_cycles,
                    renderer.counts.datapath_overflows,
                ),
                nmse_vs_float: vs_float.nmse,
                max_err_lsb_vs_float: vs_float.max_err_lsb,
            })
        } else {
            None
        };
        if let Some((dir, scale)) = heatmaps {
            let path = dir.join(format!("{}.png", label.replace([' ', '='], "-")));
            visage_render::heatmap::heatmap(&renderer.frame, &reference.frame, scale)
                .save_with_format(&path, image::ImageFormat::Png)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        let regions = RegionRow::all(error_stats_by_region(
            &renderer.frame,
            &reference.frame,
            &reference.raster.gbuffer.region,
        ));
        let c = &renderer.counts;
        let run_kind = shading.runs;
        rows.push(ModeRow {
            mode,
            label,
            datapath,
            interval: if mode == ShadingMode::AdaptiveAuto {
                shading.max_interval
            } else {
                shading.interval
            },
            nmse: stats.nmse,
            nmse_diffuse: stats.nmse_diffuse,
            nmse_specular: stats.nmse_specular,
            psnr_db: stats.psnr_db,
            max_err_lsb: stats.max_err_lsb,
            over_1lsb_frac: stats.over_1lsb_frac,
            regions,
            exact_evals_per_px: c.exact_evals as f64 / covered,
            ops_per_px: OpsPerPx {
                add: c.add as f64 / covered,
                mul: c.mul as f64 / covered,
                div: c.div as f64 / covered,
                sqrt: c.sqrt as f64 / covered,
                pow: c.pow as f64 / covered,
            },
            mean_run_px: mean_run_px(&renderer.raster.gbuffer, &scene.mesh.triangles, run_kind),
            shade_ns_per_px: median(ns),
            speedup_vs_phong: median(ratios),
            modelled_speedup: phong_cost / cost.cost(c).max(1e-9),
        });
    }
    Ok(Report {
        mesh: scene.mesh.source.clone(),
        size: [w, h],
        covered_px: reference.covered_px,
        repeat,
        modes: rows,
    })
}

/// Runs `visage error_stats`.
pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let scene = args.scene.scene()?;
    let pool = args.scene.thread_pool()?;
    let scale = args.heatmap_scale.scale()?;
    if let Some(dir) = &args.heatmap_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let heatmaps = args.heatmap_dir.as_deref().map(|d| (d, scale));
    if args.gpu
        && let Some(mut gpu) = super::render::gpu_renderer()
    {
        let report = pool.install(|| {
            super::compare_gpu::measure(
                &mut gpu,
                &scene,
                args.scene.size,
                &args.shading,
                &args.modes,
                args.repeat,
                heatmaps,
            )
        })?;
        print!("{}", super::compare_gpu::table(&report));
        if let Some(path) = &args.json {
            std::fs::write(path, serde_json::to_string_pretty(&report)?)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        if let Some(path) = &args.csv {
            std::fs::write(path, super::compare_gpu::csv(&report))
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        return Ok(());
    }
    let report = pool.install(|| {
        measure(
            &scene,
            args.scene.size,
            &args.shading,
            &args.modes,
            args.repeat,
            heatmaps,
            args.sweep,
        )
    })?;
    print!("{}", table(&report));
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        std::fs::write(path, csv(&report))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// How a numeric column of the report reads in the Markdown table.
#[derive(Clone, Copy)]
enum Shown {
    Sci,
    Fixed(usize),
    Percent,
    Times,
}

impl ModeRow {
    /// The numeric columns: CSV name, table header, value and table format.
    fn columns(&self) -> [(&'static str, &'static str, f64, Shown); 12] {
        use Shown::*;
        [
            ("nmse", "NMSE", self.nmse, Sci),
            ("nmse_diffuse", "NMSE diff", self.nmse_diffuse, Sci),
            ("nmse_specular", "NMSE spec", self.nmse_specular, Sci),
            ("psnr_db", "PSNR dB", self.psnr_db, Fixed(1)),
            ("max_err_lsb", "max LSB", self.max_err_lsb, Fixed(2)),
            ("over_1lsb_frac", ">1 LSB", self.over_1lsb_frac, Percent),
            (
                "exact_evals_per_px",
                "exact/px",
                self.exact_evals_per_px,
                Fixed(3),
            ),
            ("mean_run_px", "run px", self.mean_run_px, Fixed(1)),
            ("shade_ns_per_px", "ns/px", self.shade_ns_per_px, Fixed(2)),
            ("speedup_vs_phong", "speedup", self.speedup_vs_phong, Times),
            ("modelled_speedup", "modelled", self.modelled_speedup, Times),
            ("interval", "w", f64::from(self.interval), Fixed(0)),
        ]
    }
}

/// The report as a Markdown table.
pub fn table(report: &Report) -> String {
    let mut s = format!(
        "{} at {}x{} ({} px covered), median of {} paired repeats\n\n",
        report.mesh, report.size[0], report.size[1], report.covered_px, report.repeat
    );
    let Some(first) = report.modes.first() else {
        return s;
    };
    let headers: Vec<&str> = first.columns().iter().map(|c| c.1).collect();
    let _ = writeln!(s, "| mode | {} |", headers.join(" | "));
    let _ = writeln!(s, "|---|{}", "---|".repeat(headers.len()));
    for m in &report.modes {
        let cells: Vec<String> = m
            .columns()
            .iter()
            .map(|&(_, _, v, shown)| match shown {
                Shown::Sci => format!("{v:.2e}"),
                Shown::Fixed(d) => format!("{v:.d$}"),
                Shown::Percent => format!("{:.4}%", v * 100.0),
                Shown::Times => format!("{v:.2}×"),
            })
            .collect();
        let _ = writeln!(s, "| {} | {} |", m.label, cells.join(" | "));
    }
    // NMSE per region, for the regions the image shows.
    if let Some(first) = report.modes.first().filter(|m| m.regions.len() > 1) {
        let names: Vec<&str> = first.regions.iter().map(|r| r.name).collect();
        let _ = write!(
            s,
            "\nNMSE per region\n\n| mode | {} |\n|---|{}\n",
            names.join(" | "),
            "---|".repeat(names.len())
        );
        for m in &report.modes {
            let cells: Vec<String> = m
                .regions
                .iter()
                .map(|r| format!("{:.2e}", r.nmse))
                .collect();
            let _ = writeln!(s, "| {} | {} |", m.label, cells.join(" | "));
        }
    }
    let hardware: Vec<_> = report
        .modes
        .iter()
        .filter_map(|m| m.datapath.as_ref().map(|d| (m, d)))
        .collect();
    if !hardware.is_empty() {
        s.push_str(
            "\nsimulated hardware\n\n| datapath | NMSE vs phong | NMSE vs float | max LSB vs float | cycles/px | phong cycles/px | px/cycle | modelled speedup | multipliers | adders | registers | overflows |\n|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        );
        for (m, d) in hardware {
            let r = &d.report;
            let _ = writeln!(
                s,
                "| {} | {:.2e} | {:.2e} | {:.2} | {:.2} | {:.0} | {:.3} | {:.2}× | {} | {} | {} | {} |",
                m.label,
                m.nmse,
                d.nmse_vs_float,
                d.max_err_lsb_vs_float,
                r.cycles_per_px,
                r.phong_cycles_per_px,
                r.pixels_per_cycle,
                r.modelled_speedup,
                r.multipliers,
                r.adders,
                r.registers,
                r.overflows
            );
        }
    }
    s
}

/// The report as CSV, full precision.
fn csv(report: &Report) -> String {
    let mut s = String::new();
    let Some(first) = report.modes.first() else {
        return s;
    };
    let names: Vec<&str> = first.columns().iter().map(|c| c.0).collect();
    let _ = writeln!(s, "mode,{}", names.join(","));
    for m in &report.modes {
        let values: Vec<String> = m
            .columns()
            .iter()
            .map(|&(_, _, v, shown)| {
                if matches!(shown, Shown::Sci) {
                    format!("{v:e}")
                } else {
                    v.to_string()
                }
            })
            .collect();
        let _ = writeln!(s, "{},{}", m.label, values.join(","));
    }
    s
}
