//! `visage render`: one picture to PNG, with an optional JSON report.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_render::scene::SceneDescription;
use visage_render::{Renderer, ShadingMode};

use super::scene_args::SceneArgs;
use super::shading_args::{HeatmapArgs, ShadingArgs};

/// Options of `visage render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Shading mode: phong, phong-scalar, phong-reflect, gouraud, linear, quadratic,
    /// cubic, adaptive or adaptive-auto.
    #[arg(long, default_value = "phong")]
    pub mode: ShadingMode,
    #[command(flatten)]
    pub shading: ShadingArgs,
    /// Output PNG.
    #[arg(long, default_value = "render.png")]
    pub out: PathBuf,
    /// Write 16 bits per channel instead of 8.
    #[arg(long)]
    pub depth16: bool,
    /// Write a JSON report of the frame and scene here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Also write the error heatmap against exact Phong here.
    #[arg(long)]
    pub heatmap: Option<PathBuf>,
    #[command(flatten)]
    pub heatmap_scale: HeatmapArgs,
    /// Draw with the GPU renderer (`visage-gpu`); where no adapter can be had, or the
    /// mode is the CPU's (`datapath`), a one-line note says so and the CPU draws.
    #[arg(long)]
    pub gpu: bool,
    /// Render this many times and report the median timings.
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=1000))]
    pub repeat: u32,
}

#[derive(Serialize)]
struct MeshReport {
    vertices: usize,
    triangles: usize,
    dropped: usize,
}

impl MeshReport {
    fn of(mesh: &visage_mesh::Mesh) -> MeshReport {
        MeshReport {
            vertices: mesh.vertex_count(),
            triangles: mesh.triangle_count(),
            dropped: mesh.stats.dropped_degenerate,
        }
    }
}

#[derive(Serialize)]
struct RenderReport {
    /// `cpu`, or `gpu: ADAPTER`.
    renderer: String,
    mesh: MeshReport,
    size: [u32; 2],
    mode: ShadingMode,
    covered_px: usize,
    threads: usize,
    frame_ms: f64,
    raster_ms: f64,
    shade_ms: f64,
    shade_ns_per_px: f64,
    repeat: u32,
    scene: SceneDescription,
    /// `datapath` only: the simulated hardware's cycles, resources and speedup.
    #[serde(skip_serializing_if = "Option::is_none")]
    datapath: Option<visage_render::datapath::FrameReport>,
}

/// The GPU renderer for `visage render --gpu`, `compare --gpu` and `bench --gpu`, or
/// `None` after a one-line note when there is no adapter.
pub fn gpu_renderer() -> Option<visage_gpu::GpuRenderer> {
    match visage_gpu::Gpu::headless() {
        Ok(gpu) => Some(visage_gpu::GpuRenderer::new(gpu)),
        Err(e) => {
            eprintln!("note: {e}; the CPU renderer draws instead");
            None
        }
    }
}

/// Median timings of `repeat` GPU frames and the last frame; `None` (after a note)
/// where the GPU cannot draw this.
fn render_on_gpu(
    gpu: &mut visage_gpu::GpuRenderer,
    scene: &visage_render::Scene,
    (w, h): (u32, u32),
    shading: &visage_render::Shading,
    repeat: u32,
) -> anyhow::Result<Option<(visage_render::Frame, [f64; 3])>> {
    if !visage_gpu::GpuRenderer::draws(shading) {
        eprintln!(
            "note: the GPU renderer does not draw the {} mode; the CPU renderer draws instead",
            shading.mode
        );
        return Ok(None);
    }
    let (mut frame_ms, mut raster_ms, mut shade_ms) = (Vec::new(), Vec::new(), Vec::new());
    let mut last = None;
    for _ in 0..repeat {
        let f = gpu.render(scene, w, h, shading)?;
        frame_ms.push(f.frame_ms);
        raster_ms.push(f.raster_ms.unwrap_or(f64::NAN));
        shade_ms.push(f.shade_ms.unwrap_or(f64::NAN));
        last = Some(f.frame);
    }
    Ok(last.map(|frame| {
        (
            frame,
            [median(frame_ms), median(raster_ms), median(shade_ms)],
        )
    }))
}

/// Runs `visage render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let scene = args.scene.scene()?;
    let (w, h) = args.scene.size;
    let pool = args.scene.thread_pool()?;
    let shading = args.shading.shading(args.mode)?;
    if args.gpu
        && let Some(mut gpu) = gpu_renderer()
        && let Some((frame, [frame_ms, raster_ms, shade_ms])) =
            render_on_gpu(&mut gpu, &scene, (w, h), &shading, args.repeat)?
    {
        frame
            .save_png(&args.out, args.depth16)
            .with_context(|| format!("cannot write {}", args.out.display()))?;
        let covered_px = frame
            .triangle
            .iter()
            .filter(|&&t| t != visage_render::raster::NO_TRIANGLE)
            .count();
        let adapter = gpu.gpu().describe();
        let timed = |ms: f64| {
            if ms.is_nan() {
                "untimed".to_string()
            } else {
                format!("{ms:.2} ms")
            }
        };
        println!(
            "{}: {} {}x{} on the GPU ({adapter}), {} px covered, frame {:.2} ms from recording to read-back (GPU raster {}, shade {})",
            args.out.display(),
            args.mode,
            w,
            h,
            covered_px,
            frame_ms,
            timed(raster_ms),
            timed(shade_ms),
        );
        if let Some(path) = &args.json {
            let report = RenderReport {
                renderer: format!("gpu: {adapter}"),
                mesh: MeshReport::of(&scene.mesh),
                size: [w, h],
                mode: args.mode,
                covered_px,
                threads: 0,
                frame_ms,
                raster_ms,
                shade_ms,
                shade_ns_per_px: shade_ms * 1e6 / covered_px.max(1) as f64,
                repeat: args.repeat,
                scene: scene.describe(w, h),
                datapath: None,
            };
            let text = serde_json::to_string_pretty(&report)?;
            std::fs::write(path, text)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
        if let Some(path) = &args.heatmap {
            // Against the GPU's own exact Phong, measured and painted on the GPU.
            let scale = args.heatmap_scale.scale()?;
            let measured = gpu.compare(&scene, w, h, &shading, Some(scale), false)?;
            if let Some(img) = measured.heatmap {
                img.save_with_format(path, image::ImageFormat::Png)
                    .with_context(|| format!("cannot write {}", path.display()))?;
            }
        }
        return Ok(());
    }
    let mut renderer = Renderer::default();
    let (mut frame_times, mut raster_times, mut shade_times, mut ns_per_px) =
        (Vec::new(), Vec::new(), Vec::new(), Vec::new());
    pool.install(|| {
        for _ in 0..args.repeat {
            renderer.render(&scene, w, h, &shading);
            frame_times.push(renderer.frame_ms);
            raster_times.push(renderer.raster_ms());
            shade_times.push(renderer.shade_ms());
            ns_per_px.push(renderer.shade_ns_per_px());
        }
    });
    let frame_ms = median(frame_times);
    let raster_ms = median(raster_times);
    let shade_ms = median(shade_times);
    let shade_ns_per_px = median(ns_per_px);
    renderer
        .frame
        .save_png(&args.out, args.depth16)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let covered_px = renderer.covered_px;
    let report = RenderReport {
        renderer: "cpu".to_string(),
        mesh: MeshReport::of(&scene.mesh),
        size: [w, h],
        mode: args.mode,
        covered_px,
        threads: renderer.threads,
        frame_ms,
        raster_ms,
        shade_ms,
        shade_ns_per_px,
        repeat: args.repeat,
        scene: scene.describe(w, h),
        datapath: (args.mode == ShadingMode::Datapath).then(|| {
            visage_render::datapath::FrameReport::new(
                &shading.datapath,
                shading.nodes,
                shading.eval,
                (scene.lights.len(), scene.material.n),
                covered_px as u64,
                renderer.counts.datapath_cycles,
                renderer.counts.datapath_overflows,
            )
        }),
    };
    println!(
        "{}: {} {}x{}, {} px covered, frame {:.2} ms on {} threads (raster {:.2} ms, shade {:.2} ms); shading {:.2} ns/px per core",
        args.out.display(),
        args.mode,
        w,
        h,
        covered_px,
        frame_ms,
        renderer.threads,
        raster_ms,
        shade_ms,
        shade_ns_per_px
    );
    if let Some(r) = &report.datapath {
        println!(
            "datapath: {:.2} cycles/px ({:.3} px/cycle) against {:.0} for the Phong datapath: modelled {:.2}× with {} multipliers, {} adders, {} registers; {} overflows",
            r.cycles_per_px,
            r.pixels_per_cycle,
            r.phong_cycles_per_px,
            r.modelled_speedup,
            r.multipliers,
            r.adders,
            r.registers,
            r.overflows
        );
    }
    if let Some(path) = &args.heatmap {
        let scale = args.heatmap_scale.scale()?;
        let mut reference = Renderer::default();
        pool.install(|| reference.render(&scene, w, h, &ShadingMode::Phong.into()));
        visage_render::heatmap::heatmap(&renderer.frame, &reference.frame, scale)
            .save_with_format(path, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// Median of a non-empty list (the mean of the middle two for even lengths).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len().is_multiple_of(2) {
        0.5 * (v[m - 1] + v[m])
    } else {
        v[m]
    }
}
