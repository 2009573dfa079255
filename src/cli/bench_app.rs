//! `visage bench --app WxH`: what one viewport frame costs the app at a window's pixel
//! size, per mode: the GPU renderer's picture at the full size (what the viewport
//! draws on a GPU) beside the CPU core's reference set at the viewport's capped size
//! (what it draws otherwise), alternated in one run.

use std::fmt::Write as _;

use serde::Serialize;
use visage_gpu::GpuRenderer;
use visage_render::backend::FrameSync;
use visage_render::picture::Picture;
use visage_render::{Scene, ShadingMode};

use super::renderers::median;
use super::shading_args::ShadingArgs;

/// One mode's viewport frame.
#[derive(Debug, Serialize)]
pub struct AppFrameRow {
    mode: ShadingMode,
    /// The viewport's pixel size.
    viewport: [u32; 2],
    /// Median wall time of the GPU renderer's picture at the full size, ms (`None`
    /// without an adapter or for a mode the GPU does not draw).
    gpu_frame_ms: Option<f64>,
    /// The size the CPU core draws at (the viewport's, capped at 1024).
    cpu_size: [u32; 2],
    /// Median wall time of the CPU core's viewport frame, ms.
    cpu_frame_ms: f64,
    /// Median GPU times of the frame's passes, ms (timestamp queries; `None` untimed).
    gpu_passes: Option<AppPasses>,
    /// How the last GPU frame synchronised with the device.
    gpu_sync: Option<FrameSync>,
}

/// The GPU frame's passes, median ms each (NaN where the mode has no such pass).
#[derive(Debug, Serialize)]
pub struct AppPasses {
    raster_ms: f64,
    plan_ms: f64,
    shade_ms: f64,
    reference_ms: f64,
    metrics_ms: f64,
    compose_ms: f64,
    /// First pass's begin to the last's end.
    span_ms: f64,
}

/// The viewport's frame per mode.
#[derive(Debug, Serialize)]
pub struct AppBench {
    adapter: Option<String>,
    mesh: String,
    triangles: usize,
    rows: Vec<AppFrameRow>,
}

/// Times a viewport frame of `scene` at `viewport` in each mode, GPU and CPU alternated.
pub fn measure(
    mut gpu: Option<&mut GpuRenderer>,
    scene: &Scene,
    args: &ShadingArgs,
    modes: &[ShadingMode],
    viewport: [u32; 2],
    repeat: u32,
) -> anyhow::Result<AppBench> {
    let mut rows = Vec::new();
    for &mode in modes {
        let shading = args.shading(mode)?;
        eprintln!(
            "bench: app viewport {mode} {}x{} …",
            viewport[0], viewport[1]
        );
        let (mut gpu_ms, mut cpu_ms) = (Vec::new(), Vec::new());
        let mut passes: [Vec<f64>; 7] = Default::default();
        let mut gpu_sync = None;
        let mut cpu_size = viewport;
        let mut spare = visage_render::backend::CpuRenderer::default();
        // One frame first: pipelines, buffers and caches warm.
        for k in 0..=repeat {
            if let Some(gpu) = gpu.as_deref_mut().filter(|_| GpuRenderer::draws(&shading)) {
                let started = std::time::Instant::now();
                let drawn = gpu.render_view(
                    scene,
                    viewport[0],
                    viewport[1],
                    &shading,
                    Picture::Image,
                    None,
                )?;
                if k > 0 {
                    gpu_ms.push(started.elapsed().as_secs_f64() * 1e3);
                    let times = [
                        drawn.raster_ms,
                        drawn.plan_ms,
                        drawn.shade_ms,
                        drawn.reference_ms,
                        drawn.metrics_ms,
                        drawn.compose_ms,
                        drawn.span_ms,
                    ];
                    for (all, ms) in passes.iter_mut().zip(times) {
                        all.push(ms.unwrap_or(f64::NAN));
                    }
                    gpu_sync = Some(drawn.sync);
                }
            }
        }
        // The CPU frames after the GPU's, so a software adapter's threads (lavapipe's)
        // do not share the cores with them.
        for k in 0..=repeat {
            let (ms, size) = visage::app::cpu_viewport_frame(scene, &shading, viewport, &mut spare)
                .map_err(anyhow::Error::msg)?;
            cpu_size = size;
            if k > 0 {
                cpu_ms.push(ms);
            }
        }
        rows.push(AppFrameRow {
            mode,
            viewport,
            gpu_frame_ms: (!gpu_ms.is_empty()).then(|| median(gpu_ms)),
            cpu_size,
            cpu_frame_ms: median(cpu_ms),
            gpu_passes: (!passes[0].is_empty()).then(|| {
                let [raster, plan, shade, reference, metrics, compose, span] = passes.map(median);
                AppPasses {
                    raster_ms: raster,
                    plan_ms: plan,
                    shade_ms: shade,
                    reference_ms: reference,
                    metrics_ms: metrics,
                    compose_ms: compose,
                    span_ms: span,
                }
            }),
            gpu_sync,
        });
    }
    Ok(AppBench {
        adapter: gpu.map(|g| g.gpu().describe()),
        mesh: scene.mesh.source.clone(),
        triangles: scene.mesh.triangle_count(),
        rows,
    })
}

/// The viewport table in Markdown.
pub fn table(bench: &AppBench) -> String {
    let adapter = bench.adapter.as_deref().unwrap_or("no GPU adapter");
    let mut s = format!(
        "\nApp viewport frame, {} ({} triangles); GPU: {adapter} (medians, ms)\n\n| mode | viewport | GPU frame ms (full size) | GPU raster / plan / shade / reference / metrics / compose ms | GPU span ms | submits / waits | CPU size | CPU frame ms | GPU / CPU |\n|---|---|---|---|---|---|---|---|---|\n",
        bench.mesh, bench.triangles
    );
    for r in &bench.rows {
        let gpu = r
            .gpu_frame_ms
            .map_or_else(|| "–".to_string(), |ms| format!("{ms:.1}"));
        let ratio = r.gpu_frame_ms.map_or_else(
            || "–".to_string(),
            |ms| format!("{:.2}×", ms / r.cpu_frame_ms.max(1e-9)),
        );
        let passes = r.gpu_passes.as_ref().map_or_else(
            || "–".to_string(),
            |p| {
                [
                    p.raster_ms,
                    p.plan_ms,
                    p.shade_ms,
                    p.reference_ms,
                    p.metrics_ms,
                    p.compose_ms,
                ]
                .map(ms_cell)
                .join(" / ")
            },
        );
        let span = r
            .gpu_passes
            .as_ref()
            .map_or_else(|| "–".to_string(), |p| ms_cell(p.span_ms));
        let sync = r.gpu_sync.map_or_else(
            || "–".to_string(),
            |s| format!("{} / {}", s.submits, s.waits),
        );
        let _ = writeln!(
            s,
            "| {} | {}×{} | {gpu} | {passes} | {span} | {sync} | {}×{} | {:.1} | {ratio} |",
            r.mode, r.viewport[0], r.viewport[1], r.cpu_size[0], r.cpu_size[1], r.cpu_frame_ms
        );
    }
    s
}

/// A median in ms for the table, `–` where the pass did not run.
fn ms_cell(ms: f64) -> String {
    if ms.is_nan() {
        "–".to_string()
    } else {
        format!("{ms:.1}")
    }
}
