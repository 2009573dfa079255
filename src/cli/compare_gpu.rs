//! `visage compare --gpu`: each mode drawn and measured on the GPU against the GPU's
//! own exact Phong, beside the CPU's figures for the same mode.

use std::fmt::Write as _;

use anyhow::Context;
use serde::Serialize;
use visage_gpu::GpuRenderer;
use visage_render::frame_metrics::{error_stats, error_stats_by_region};
use visage_render::heatmap::HeatmapScale;
use visage_render::{Renderer, Scene, Shading, ShadingMode};

use super::compare::RegionRow;
use super::render::median;
use super::shading_args::ShadingArgs;

/// One mode's figures.
#[derive(Debug, Serialize)]
pub struct GpuModeRow {
    mode: ShadingMode,
    /// `gpu`, or `cpu` where the GPU does not draw the mode.
    renderer: &'static str,
    interval: u32,
    nmse: f64,
    nmse_diffuse: f64,
    nmse_specular: f64,
    psnr_db: f64,
    max_err_lsb: f64,
    over_1lsb_frac: f64,
    regions: Vec<RegionRow>,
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
pub struct GpuReport {
    mesh: String,
    adapter: String,
    size: [u32; 2],
    covered_px: usize,
    repeat: u32,
    modes: Vec<GpuModeRow>,
}

/// Measures every mode on the GPU, and on the CPU for its columns.
pub fn measure(
    gpu: &mut GpuRenderer,
    scene: &Scene,
    (w, h): (u32, u32),
    args: &ShadingArgs,
    modes: &[ShadingMode],
    repeat: u32,
    heatmaps: Option<(&std::path::Path, HeatmapScale)>,
) -> anyhow::Result<GpuReport> {
    let recording = |mode| {
        args.shading(mode).map(|s| Shading {
            record_intensities: true,
            ..s
        })
    };
    let phong = recording(ShadingMode::Phong)?;
    let mut cpu_reference = Renderer::default();
    cpu_reference.render(scene, w, h, &phong);
    let mut rows = Vec::new();
    for &mode in modes {
        let shading = recording(mode)?;
        let mut cpu = Renderer::default();
        cpu.render(scene, w, h, &shading);
        let cpu_stats = error_stats(&cpu.frame, &cpu_reference.frame);
        let interval = if mode == ShadingMode::AdaptiveAuto {
            shading.max_interval
        } else {
            shading.interval
        };
        if !GpuRenderer::draws(&shading) {
            eprintln!("note: the GPU renderer does not draw {mode}; its row is the CPU's");
            if let Some((dir, scale)) = heatmaps {
                let path = dir.join(format!("{mode}.png"));
                visage_render::heatmap::heatmap(&cpu.frame, &cpu_reference.frame, scale)
                    .save_with_format(&path, image::ImageFormat::Png)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
            rows.push(GpuModeRow {
                mode,
                renderer: "cpu",
                interval,
                nmse: cpu_stats.nmse,
                nmse_diffuse: cpu_stats.nmse_diffuse,
                nmse_specular: cpu_stats.nmse_specular,
                psnr_db: cpu_stats.psnr_db,
                max_err_lsb: cpu_stats.max_err_lsb,
                over_1lsb_frac: cpu_stats.over_1lsb_frac,
                regions: RegionRow::all(error_stats_by_region(
                    &cpu.frame,
                    &cpu_reference.frame,
                    &cpu_reference.raster.gbuffer.region,
                )),
                cpu_nmse: cpu_stats.nmse,
                nmse_vs_cpu: f64::NAN,
                shade_ms: f64::NAN,
                metrics_ms: f64::NAN,
                frame_ms: f64::NAN,
            });
            continue;
        }
        let (mut shade_ms, mut metrics_ms, mut frame_ms) = (Vec::new(), Vec::new(), Vec::new());
        let mut last = None;
        for k in 0..repeat {
            // The heatmap and frame only on the last repeat: the others time the
            // figures alone.
            let final_run = k + 1 == repeat;
            let scale = heatmaps.filter(|_| final_run).map(|(_, s)| s);
            let compared = gpu.compare(scene, w, h, &shading, scale, final_run)?;
            shade_ms.push(compared.measured.shade_ms.unwrap_or(f64::NAN));
            metrics_ms.push(compared.measured.metrics_ms.unwrap_or(f64::NAN));
            frame_ms.push(compared.measured.frame_ms);
            last = Some(compared);
        }
        let Some(compared) = last else {
            continue;
        };
        if let (Some((dir, _)), Some(img)) = (heatmaps, &compared.heatmap) {
            let path = dir.join(format!("{mode}.png"));
            img.save_with_format(&path, image::ImageFormat::Png)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        let nmse_vs_cpu = compared
            .frame
            .as_ref()
            .map_or(f64::NAN, |f| error_stats(f, &cpu.frame).nmse);
        let s = compared.measured.metrics.overall;
        rows.push(GpuModeRow {
            mode,
            renderer: "gpu",
            interval,
            nmse: s.nmse,
            nmse_diffuse: s.nmse_diffuse,
            nmse_specular: s.nmse_specular,
            psnr_db: s.psnr_db,
            max_err_lsb: s.max_err_lsb,
            over_1lsb_frac: s.over_1lsb_frac,
            regions: RegionRow::all(compared.measured.metrics.regions),
            cpu_nmse: cpu_stats.nmse,
            nmse_vs_cpu,
            shade_ms: median(shade_ms),
            metrics_ms: median(metrics_ms),
            frame_ms: median(frame_ms),
        });
    }
    Ok(GpuReport {
        mesh: scene.mesh.source.clone(),
        adapter: gpu.gpu().describe(),
        size: [w, h],
        covered_px: cpu_reference.covered_px,
        repeat,
        modes: rows,
    })
}

impl GpuModeRow {
    /// The numeric columns: CSV name, table header, value, decimals (`None`: e-notation).
    fn columns(&self) -> [(&'static str, &'static str, f64, Option<usize>); 13] {
        [
            ("nmse", "NMSE", self.nmse, None),
            ("nmse_diffuse", "NMSE diff", self.nmse_diffuse, None),
            ("nmse_specular", "NMSE spec", self.nmse_specular, None),
            ("psnr_db", "PSNR dB", self.psnr_db, Some(1)),
            ("max_err_lsb", "max LSB", self.max_err_lsb, Some(2)),
            (
                "over_1lsb_pct",
                ">1 LSB %",
                100.0 * self.over_1lsb_frac,
                Some(4),
            ),
            ("cpu_nmse", "CPU NMSE", self.cpu_nmse, None),
            ("nmse_vs_cpu", "GPU vs CPU", self.nmse_vs_cpu, None),
            ("shade_ms", "shade ms", self.shade_ms, Some(2)),
            ("metrics_ms", "metrics ms", self.metrics_ms, Some(2)),
            ("frame_ms", "frame ms", self.frame_ms, Some(1)),
            ("interval", "w", f64::from(self.interval), Some(0)),
            ("regions", "regions", self.regions.len() as f64, Some(0)),
        ]
    }
}

/// The report as a Markdown table.
pub fn table(report: &GpuReport) -> String {
    let mut s = format!(
        "{} at {}x{} ({} px covered) on {}, median of {} repeats\n\n",
        report.mesh,
        report.size[0],
        report.size[1],
        report.covered_px,
        report.adapter,
        report.repeat
    );
    let Some(first) = report.modes.first() else {
        return s;
    };
    let headers: Vec<&str> = first.columns().iter().map(|c| c.1).collect();
    let _ = writeln!(s, "| mode | renderer | {} |", headers.join(" | "));
    let _ = writeln!(s, "|---|---|{}", "---|".repeat(headers.len()));
    for m in &report.modes {
        let cells: Vec<String> = m
            .columns()
            .iter()
            .map(|&(_, _, v, decimals)| match decimals {
                None => format!("{v:.2e}"),
                Some(d) => format!("{v:.d$}"),
            })
            .collect();
        let _ = writeln!(s, "| {} | {} | {} |", m.mode, m.renderer, cells.join(" | "));
    }
    s
}

/// The report as CSV, full precision.
pub fn csv(report: &GpuReport) -> String {
    let mut s = String::new();
    let Some(first) = report.modes.first() else {
        return s;
    };
    let names: Vec<&str> = first.columns().iter().map(|c| c.0).collect();
    let _ = writeln!(s, "mode,renderer,{}", names.join(","));
    for m in &report.modes {
        let values: Vec<String> = m.columns().iter().map(|c| c.2.to_string()).collect();
        let _ = writeln!(s, "{},{},{}", m.mode, m.renderer, values.join(","));
    }
    s
}
