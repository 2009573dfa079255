//! `visage compare`: the reference (exact Phong) and each mode on the same scene, with
//! error metrics, operation counts and paired timings, on whichever renderer draws: the
//! CPU core, or with `--gpu` the GPU renderer (its own figures beside the CPU's).

use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_face::regions::Region;
use visage_render::backend::{CompareRequest, FrameRenderer, ModeComparison, reference_shading};
use visage_render::datapath::FrameReport;
use visage_render::frame_metrics::{ErrorStats, error_stats};
use visage_render::heatmap::HeatmapScale;
use visage_render::raster::mean_run_px;
use visage_render::shading::ShadingParams;
use visage_render::{Scene, Shading, ShadingMode};

use super::renderers::{Renderers, median};
use super::scene_args::SceneArgs;
use super::shading_args::{HeatmapArgs, ShadingArgs};

/// Options of `visage compare`.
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
    /// Beside the GPU (`--gpu`) only: who drew the row, and the GPU's own figures.
    #[serde(flatten, skip_serializing_if = "Option::is_none")]
    pub(crate) gpu: Option<GpuColumns>,
}

/// A row's figures of a `--gpu` comparison: who drew it, the CPU's NMSE of the same
/// mode, the two frames against each other, and the GPU's pass times.
#[derive(Debug, Serialize)]
pub struct GpuColumns {
    /// `gpu`, or `cpu` where the GPU does not draw the mode.
    renderer: &'static str,
    /// The CPU's NMSE of the same mode against its own Phong.
    cpu_nmse: f64,
    /// The GPU's frame against the CPU's frame of the same mode (NaN for a CPU row).
    nmse_vs_cpu: f64,
    /// Median GPU time of the mode's shading (timestamp queries), ms; NaN untimed.
    shade_ms: f64,
    /// Median GPU time of the reductions and heatmap, ms.
    metrics_ms: f64,
    /// Median wall time from recording to the figures read back, ms (both frames).
    frame_ms: f64,
}

/// The whole comparison.
#[derive(Debug, Serialize)]
pub struct Report {
    pub(crate) mesh: String,
    /// The GPU's adapter, for a `--gpu` comparison.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub(crate) adapter: Option<String>,
    pub(crate) size: [u32; 2],
    pub(crate) covered_px: usize,
    pub(crate) repeat: u32,
    pub(crate) modes: Vec<ModeRow>,
}

/// The jobs of `modes`: one shading each, or for `datapath` with `sweep` one per /3
/// variant and input width.
fn jobs(args: &ShadingArgs, modes: &[ShadingMode], sweep: bool) -> anyhow::Result<Vec<Shading>> {
    let mut jobs = Vec::new();
    for &mode in modes {
        // Intensities are recorded for their own error metrics.
        let params = ShadingParams {
            record_intensities: true,
            ..args.params(mode)?
        };
        if mode == ShadingMode::Datapath && sweep {
            for div3 in visage_render::datapath::Div3::ALL {
                for in_bits in [8, 12, 16] {
                    let datapath = visage_render::datapath::Config {
                        div3,
                        in_bits,
                        frac_bits: in_bits + 4,
                        out_bits: in_bits,
                        ..params.datapath
                    };
                    jobs.push(
                        ShadingParams {
                            datapath,
                            ..params.clone()
                        }
                        .shading(),
                    );
                }
            }
        } else {
            jobs.push(params.shading());
        }
    }
    Ok(jobs)
}

/// The row's name: the mode, plus the datapath variant.
fn label(shading: &Shading) -> String {
    match shading.hardware() {
        Some((d, _)) => format!(
            "datapath {} in={} frac={} out={}",
            d.div3, d.in_bits, d.frac_bits, d.out_bits
        ),
        None => shading.mode().to_string(),
    }
}

/// Measures every mode against exact Phong on the renderer asked for (the CPU core, or
/// the GPU with the CPU's figures beside it; modes the GPU does not draw are the CPU's
/// rows, after a note).
#[allow(clippy::too_many_arguments)] // the subcommand's options, as `bench` reuses them
pub fn measure(
    renderers: &mut Renderers,
    scene: &Scene,
    size: (u32, u32),
    args: &ShadingArgs,
    modes: &[ShadingMode],
    repeat: u32,
    heatmaps: Option<(&std::path::Path, HeatmapScale)>,
    sweep: bool,
) -> anyhow::Result<Report> {
    let (w, h) = size;
    let beside_gpu = renderers.has_gpu();
    let cost = args.latencies;
    // Phong's operation counts, for the modelled speedup, and the covered pixels.
    let cpu = renderers.cpu();
    let phong = reference_shading(&args.shading(ShadingMode::Phong)?);
    let reference = cpu.draw(scene, w, h, &phong)?;
    let phong_cost = cost.cost(&cpu.mode.counts);
    let covered = reference.covered_px.max(1) as f64;
    let adapter = renderers.gpu_description();
    let mut rows = Vec::new();
    for shading in jobs(args, modes, sweep)? {
        let mode = shading.mode();
        let label = label(&shading);
        let renderer = match renderers.drawing(&shading) {
            Some(r) => r,
            None => {
                eprintln!("note: the GPU renderer does not draw {mode}; its row is the CPU's");
                renderers.cpu()
            }
        };
        let (mut ratios, mut ns) = (Vec::new(), Vec::new());
        let (mut shade_ms, mut metrics_ms, mut frame_ms) = (Vec::new(), Vec::new(), Vec::new());
        let mut last = None;
        for k in 0..repeat {
            // The heatmap and a GPU's frame only on the last repeat: the others time
            // the figures alone.
            let final_run = k + 1 == repeat;
            let request = CompareRequest {
                heatmap: heatmaps.filter(|_| final_run).map(|(_, s)| s),
                frame: final_run && !renderer.is_cpu(),
            };
            let compared = renderer.compare(scene, w, h, &shading, request)?;
            let t = compared.timings;
            if let (Some(mode_cpu), Some(reference)) = (
                t.shade_cpu_ms,
                compared.reference_timings.and_then(|r| r.shade_cpu_ms),
            ) {
                ratios.push(reference / mode_cpu.max(1e-9));
            }
            ns.push(t.shade_ns_per_px().unwrap_or(f64::NAN));
            shade_ms.push(t.shade_ms.unwrap_or(f64::NAN));
            metrics_ms.push(t.metrics_ms.unwrap_or(f64::NAN));
            frame_ms.push(t.frame_ms);
            last = Some(compared);
        }
        let Some(compared) = last else {
            continue;
        };
        if let (Some((dir, _)), Some(img)) = (heatmaps, &compared.errors.heatmap) {
            // MODE.png; a swept datapath's rows by their variant.
            let stem = if sweep && mode == ShadingMode::Datapath {
                label.replace([' ', '='], "-")
            } else {
                mode.to_string()
            };
            let path = dir.join(format!("{stem}.png"));
            img.save_with_format(&path, image::ImageFormat::Png)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        let cpu_figures = cpu_figures(renderer, scene, &shading, cost, phong_cost, covered);
        let drawn_on_cpu = renderer.is_cpu();
        let datapath = if mode == ShadingMode::Datapath && drawn_on_cpu {
            Some(datapath_row(renderers.cpu(), scene, &shading)?)
        } else {
            None
        };
        let gpu = if beside_gpu {
            Some(gpu_columns(
                renderers.cpu(),
                scene,
                (&shading, size),
                &compared,
                drawn_on_cpu,
                [shade_ms, metrics_ms, frame_ms],
            )?)
        } else {
            None
        };
        let stats = compared.errors.overall;
        rows.push(ModeRow {
            mode,
            label,
            datapath,
            interval: shading.reported_interval(),
            nmse: stats.nmse,
            nmse_diffuse: stats.nmse_diffuse,
            nmse_specular: stats.nmse_specular,
            psnr_db: stats.psnr_db,
            max_err_lsb: stats.max_err_lsb,
            over_1lsb_frac: stats.over_1lsb_frac,
            regions: RegionRow::all(compared.errors.regions),
            exact_evals_per_px: cpu_figures.exact_evals_per_px,
            ops_per_px: cpu_figures.ops_per_px,
            mean_run_px: cpu_figures.mean_run_px,
            shade_ns_per_px: median(ns),
            speedup_vs_phong: median(ratios),
            modelled_speedup: cpu_figures.modelled_speedup,
            gpu,
        });
    }
    Ok(Report {
        mesh: scene.mesh.source.clone(),
        adapter,
        size: [w, h],
        covered_px: reference.covered_px,
        repeat,
        modes: rows,
    })
}

/// What only the CPU core counts, per covered pixel (NaN for a GPU's row).
struct CpuFigures {
    exact_evals_per_px: f64,
    ops_per_px: OpsPerPx,
    mean_run_px: f64,
    modelled_speedup: f64,
}

fn cpu_figures(
    renderer: &dyn FrameRenderer,
    scene: &Scene,
    shading: &Shading,
    cost: visage_render::shading::CostModel,
    phong_cost: f64,
    covered: f64,
) -> CpuFigures {
    let per_px = |n: u64| n as f64 / covered;
    match (renderer.counts(), renderer.raster()) {
        (Some(c), Some(raster)) => CpuFigures {
            exact_evals_per_px: per_px(c.exact_evals),
            ops_per_px: OpsPerPx {
                add: per_px(c.add),
                mul: per_px(c.mul),
                div: per_px(c.div),
                sqrt: per_px(c.sqrt),
                pow: per_px(c.pow),
            },
            mean_run_px: mean_run_px(&raster.gbuffer, &scene.mesh.triangles, shading.runs()),
            modelled_speedup: phong_cost / cost.cost(c).max(1e-9),
        },
        _ => CpuFigures {
            exact_evals_per_px: f64::NAN,
            ops_per_px: OpsPerPx {
                add: f64::NAN,
                mul: f64::NAN,
                div: f64::NAN,
                sqrt: f64::NAN,
                pow: f64::NAN,
            },
            mean_run_px: f64::NAN,
            modelled_speedup: f64::NAN,
        },
    }
}

/// The simulated hardware's figures of the CPU's last `datapath` frame, with its
/// image against the same intervals evaluated in float.
fn datapath_row(
    cpu: &mut visage_render::backend::CpuRenderer,
    scene: &Scene,
    shading: &Shading,
) -> anyhow::Result<DatapathRow> {
    let (w, h) = (cpu.mode.frame.width, cpu.mode.frame.height);
    let reference_float = visage_render::render(scene, w, h, shading.in_float());
    let vs_float = error_stats(&cpu.mode.frame, &reference_float.frame);
    let (Some((d, _)), Some(poly)) = (shading.hardware(), shading.polynomial()) else {
        anyhow::bail!("a datapath row of another mode ({})", shading.mode());
    };
    Ok(DatapathRow {
        div3: d.div3.to_string(),
        in_bits: d.in_bits,
        frac_bits: d.frac_bits,
        out_bits: d.out_bits,
        report: FrameReport::new(
            d,
            poly.nodes,
            poly.eval,
            (scene.lights.len(), scene.material.n),
            cpu.mode.covered_px as u64,
            cpu.mode.counts.datapath_cycles,
            cpu.mode.counts.datapath_overflows,
        ),
        nmse_vs_float: vs_float.nmse,
        max_err_lsb_vs_float: vs_float.max_err_lsb,
    })
}

/// A `--gpu` row's columns: for a GPU row the CPU's figures of the same mode and the
/// two frames against each other, with the GPU's median pass times.
fn gpu_columns(
    cpu: &mut visage_render::backend::CpuRenderer,
    scene: &Scene,
    (shading, (w, h)): (&Shading, (u32, u32)),
    compared: &ModeComparison,
    drawn_on_cpu: bool,
    [shade_ms, metrics_ms, frame_ms]: [Vec<f64>; 3],
) -> anyhow::Result<GpuColumns> {
    if drawn_on_cpu {
        return Ok(GpuColumns {
            renderer: "cpu",
            cpu_nmse: compared.errors.overall.nmse,
            nmse_vs_cpu: f64::NAN,
            shade_ms: f64::NAN,
            metrics_ms: f64::NAN,
            frame_ms: f64::NAN,
        });
    }
    let on_cpu = cpu.compare(scene, w, h, shading, CompareRequest::default())?;
    Ok(GpuColumns {
        renderer: "gpu",
        cpu_nmse: on_cpu.errors.overall.nmse,
        nmse_vs_cpu: compared
            .frame
            .as_ref()
            .map_or(f64::NAN, |f| error_stats(f, cpu.frame()).nmse),
        shade_ms: median(shade_ms),
        metrics_ms: median(metrics_ms),
        frame_ms: median(frame_ms),
    })
}

/// Runs `visage compare`.
pub fn run(args: &CompareArgs) -> anyhow::Result<()> {
    let scene = args.scene.scene()?;
    let pool = args.scene.thread_pool()?;
    let scale = args.heatmap_scale.scale()?;
    if let Some(dir) = &args.heatmap_dir {
        std::fs::create_dir_all(dir).with_context(|| format!("cannot create {}", dir.display()))?;
    }
    let heatmaps = args.heatmap_dir.as_deref().map(|d| (d, scale));
    let mut renderers = Renderers::new(args.gpu);
    let report = pool.install(|| {
        measure(
            &mut renderers,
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

impl GpuColumns {
    /// A `--gpu` row's numeric columns: CSV name, table header, value, decimals
    /// (`None`: e-notation).
    fn columns(
        row: &ModeRow,
        gpu: &GpuColumns,
    ) -> [(&'static str, &'static str, f64, Option<usize>); 13] {
        [
            ("nmse", "NMSE", row.nmse, None),
            ("nmse_diffuse", "NMSE diff", row.nmse_diffuse, None),
            ("nmse_specular", "NMSE spec", row.nmse_specular, None),
            ("psnr_db", "PSNR dB", row.psnr_db, Some(1)),
            ("max_err_lsb", "max LSB", row.max_err_lsb, Some(2)),
            (
                "over_1lsb_pct",
                ">1 LSB %",
                100.0 * row.over_1lsb_frac,
                Some(4),
            ),
            ("cpu_nmse", "CPU NMSE", gpu.cpu_nmse, None),
            ("nmse_vs_cpu", "GPU vs CPU", gpu.nmse_vs_cpu, None),
            ("shade_ms", "shade ms", gpu.shade_ms, Some(2)),
            ("metrics_ms", "metrics ms", gpu.metrics_ms, Some(2)),
            ("frame_ms", "frame ms", gpu.frame_ms, Some(1)),
            ("interval", "w", f64::from(row.interval), Some(0)),
            ("regions", "regions", row.regions.len() as f64, Some(0)),
        ]
    }
}

/// The rows of a `--gpu` report with their GPU columns.
fn gpu_rows(report: &Report) -> Vec<(&ModeRow, &GpuColumns)> {
    report
        .modes
        .iter()
        .filter_map(|m| m.gpu.as_ref().map(|g| (m, g)))
        .collect()
}

/// A `--gpu` report as a Markdown table.
fn gpu_table(report: &Report, adapter: &str) -> String {
    let mut s = format!(
        "{} at {}x{} ({} px covered) on {}, median of {} repeats\n\n",
        report.mesh, report.size[0], report.size[1], report.covered_px, adapter, report.repeat
    );
    let rows = gpu_rows(report);
    let Some((m, g)) = rows.first() else {
        return s;
    };
    let headers: Vec<&str> = GpuColumns::columns(m, g).iter().map(|c| c.1).collect();
    let _ = writeln!(s, "| mode | renderer | {} |", headers.join(" | "));
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(headers.len()));
    for (m, g) in rows {
        let cells: Vec<String> = GpuColumns::columns(m, g)
            .iter()
            .map(|&(_, _, v, decimals)| match decimals {
                None => format!("{v:.2e}"),
                Some(d) => format!("{v:.d$}"),
            })
            .collect();
        let _ = writeln!(
            s,
            "| {} | {} | {} |",
            m.label,
            g.renderer,
            cells.join(" | ")
        );
    }
    s
}

/// A `--gpu` report as CSV, full precision.
fn gpu_csv(report: &Report) -> String {
    let mut s = String::new();
    let rows = gpu_rows(report);
    let Some((m, g)) = rows.first() else {
        return s;
    };
    let names: Vec<&str> = GpuColumns::columns(m, g).iter().map(|c| c.0).collect();
    let _ = writeln!(s, "mode,renderer,{}", names.join(","));
    for (m, g) in rows {
        let values: Vec<String> = GpuColumns::columns(m, g)
            .iter()
            .map(|c| c.2.to_string())
            .collect();
        let _ = writeln!(s, "{},{},{}", m.label, g.renderer, values.join(","));
    }
    s
}

/// The report as a Markdown table.
pub fn table(report: &Report) -> String {
    if let Some(adapter) = &report.adapter {
        return gpu_table(report, adapter);
    }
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
    if report.adapter.is_some() {
        return gpu_csv(report);
    }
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
