//! `visage bench --gpu`: the GPU renderer's whole frame per mode and size, timed per
//! pass, beside the CPU core's frame of the same scene in the same run.

use std::fmt::Write as _;

use serde::Serialize;
use visage_gpu::GpuRenderer;
use visage_render::frame_metrics::error_stats;
use visage_render::{Renderer, Scene, ShadingMode};

use super::render::median;
use super::shading_args::ShadingArgs;

/// One mode at one size.
#[derive(Debug, Serialize)]
pub struct GpuBenchRow {
    mode: ShadingMode,
    size: u32,
    /// Median GPU time of the G-buffer pass, ms (timestamp queries; NaN untimed).
    raster_ms: f64,
    /// Median GPU time of the shading, ms.
    shade_ms: f64,
    /// Median GPU time of the metrics' reductions against the GPU's Phong, ms.
    metrics_ms: f64,
    /// Median wall time of a whole GPU frame, recording to read-back, ms.
    frame_ms: f64,
    /// Median wall time of the CPU core's whole frame (raster and shading), ms.
    cpu_frame_ms: f64,
    /// NMSE against the GPU's own Phong, measured on the GPU.
    nmse: f64,
    /// The GPU's frame against the CPU's.
    nmse_vs_cpu: f64,
}

/// The GPU table and the adapter it ran on.
#[derive(Debug, Serialize)]
pub struct GpuBench {
    adapter: String,
    rows: Vec<GpuBenchRow>,
}

/// Times every mode the GPU draws at every size, alternating GPU and CPU frames.
pub fn measure(
    gpu: &mut GpuRenderer,
    scene: &Scene,
    args: &ShadingArgs,
    modes: &[ShadingMode],
    sizes: &[u32],
    repeat: u32,
) -> anyhow::Result<GpuBench> {
    let mut rows = Vec::new();
    for &size in sizes {
        for &mode in modes {
            let shading = args.shading(mode)?;
            if !GpuRenderer::draws(&shading) {
                eprintln!("note: the GPU renderer does not draw {mode}; not in the GPU table");
                continue;
            }
            eprintln!("bench: GPU {mode} {size}x{size} …");
            let mut cpu = Renderer::default();
            let (mut raster, mut shade, mut metrics, mut frame, mut cpu_frame) =
                (Vec::new(), Vec::new(), Vec::new(), Vec::new(), Vec::new());
            let mut figures = None;
            // A frame untimed first: the pipelines' first use compiles them.
            gpu.render(scene, size, size, &shading)?;
            for _ in 0..repeat {
                let drawn = gpu.render(scene, size, size, &shading)?;
                frame.push(drawn.frame_ms);
                raster.push(drawn.raster_ms.unwrap_or(f64::NAN));
                shade.push(drawn.shade_ms.unwrap_or(f64::NAN));
                cpu.render(scene, size, size, &shading);
                cpu_frame.push(cpu.frame_ms);
                let compared = gpu.compare(scene, size, size, &shading, None, false)?;
                metrics.push(compared.measured.metrics_ms.unwrap_or(f64::NAN));
                figures = Some((compared.measured.metrics.overall.nmse, drawn.frame));
            }
            let Some((nmse, gpu_frame)) = figures else {
                continue;
            };
            rows.push(GpuBenchRow {
                mode,
                size,
                raster_ms: median(raster),
                shade_ms: median(shade),
                metrics_ms: median(metrics),
                frame_ms: median(frame),
                cpu_frame_ms: median(cpu_frame),
                nmse,
                nmse_vs_cpu: error_stats(&gpu_frame, &cpu.frame).nmse,
            });
        }
    }
    Ok(GpuBench {
        adapter: gpu.gpu().describe(),
        rows,
    })
}

/// The GPU table in Markdown.
pub fn table(bench: &GpuBench) -> String {
    let mut s = format!(
        "\nGPU renderer on {} (medians; pass times from timestamp queries, frames from recording to read-back)\n\n| mode | size | GPU raster ms | GPU shade ms | GPU metrics ms | GPU frame ms | CPU frame ms | CPU / GPU | NMSE | GPU vs CPU |\n|---|---|---|---|---|---|---|---|---|---|\n",
        bench.adapter
    );
    for r in &bench.rows {
        let _ = writeln!(
            s,
            "| {} | {}² | {:.2} | {:.2} | {:.2} | {:.1} | {:.1} | {:.2}× | {:.2e} | {:.1e} |",
            r.mode,
            r.size,
            r.raster_ms,
            r.shade_ms,
            r.metrics_ms,
            r.frame_ms,
            r.cpu_frame_ms,
            r.cpu_frame_ms / r.frame_ms.max(1e-9),
            r.nmse,
            r.nmse_vs_cpu
        );
    }
    s
}
