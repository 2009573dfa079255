//! `visage render`: one picture to PNG, with an optional JSON report.

use std::path::PathBuf;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_render::ShadingMode;
use visage_render::backend::{CompareRequest, FrameTimings};
use visage_render::scene::SceneDescription;

use super::renderers::{Renderers, median};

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

/// Runs `visage render`.
pub fn run(args: &RenderArgs) -> anyhow::Result<()> {
    let scene = args.scene.scene()?;
    let (w, h) = args.scene.size;
    let pool = args.scene.thread_pool()?;
    let shading = args.shading.shading(args.mode)?;
    let mut renderers = Renderers::new(args.gpu);
    let renderer = match renderers.drawing(&shading) {
        Some(r) => r,
        None => {
            eprintln!(
                "note: the GPU renderer does not draw the {} mode; the CPU renderer draws instead",
                shading.mode()
            );
            renderers.cpu()
        }
    };
    let mut timings = Vec::new();
    pool.install(|| -> anyhow::Result<()> {
        for _ in 0..args.repeat {
            timings.push(renderer.draw(&scene, w, h, &shading)?);
        }
        Ok(())
    })?;
    let median_of = |part: fn(&FrameTimings) -> Option<f64>| {
        median(
            timings
                .iter()
                .map(|t| part(t).unwrap_or(f64::NAN))
                .collect(),
        )
    };
    let frame_ms = median_of(|t| Some(t.frame_ms));
    let raster_ms = median_of(|t| t.raster_ms);
    let shade_ms = median_of(|t| t.shade_ms);
    let shade_ns_per_px = if renderer.is_cpu() {
        median_of(FrameTimings::shade_ns_per_px)
    } else {
        // A GPU's shading pass per pixel, as there is no CPU time to spread.
        median_of(|t| t.shade_ms.map(|ms| ms * 1e6 / t.covered_px.max(1) as f64))
    };
    let covered_px = timings.last().map_or(0, |t| t.covered_px);
    renderer
        .frame()
        .save_png(&args.out, args.depth16)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    let threads = if renderer.is_cpu() {
        pool.current_num_threads()
    } else {
        0
    };
    let datapath = renderer
        .counts()
        .zip(shading.hardware().zip(shading.polynomial()))
        .map(|(counts, ((hardware, _), poly))| {
            visage_render::datapath::FrameReport::new(
                hardware,
                poly.nodes,
                poly.eval,
                (scene.lights.len(), scene.material.n),
                covered_px as u64,
                counts.datapath_cycles,
                counts.datapath_overflows,
            )
        });
    if renderer.is_cpu() {
        println!(
            "{}: {} {}x{}, {} px covered, frame {:.2} ms on {} threads (raster {:.2} ms, shade {:.2} ms); shading {:.2} ns/px per core",
            args.out.display(),
            args.mode,
            w,
            h,
            covered_px,
            frame_ms,
            threads,
            raster_ms,
            shade_ms,
            shade_ns_per_px
        );
    } else {
        let timed = |ms: f64| {
            if ms.is_nan() {
                "untimed".to_string()
            } else {
                format!("{ms:.2} ms")
            }
        };
        println!(
            "{}: {} {}x{} on the GPU ({}), {} px covered, frame {:.2} ms from recording to read-back (GPU raster {}, shade {})",
            args.out.display(),
            args.mode,
            w,
            h,
            renderer.describe(),
            covered_px,
            frame_ms,
            timed(raster_ms),
            timed(shade_ms),
        );
    }
    if let Some(r) = &datapath {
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
        // Against the same renderer's exact Phong of the same view.
        let request = CompareRequest {
            heatmap: Some(args.heatmap_scale.scale()?),
            frame: false,
        };
        let compared = pool.install(|| renderer.compare(&scene, w, h, &shading, request))?;
        if let Some(img) = compared.errors.heatmap {
            img.save_with_format(path, image::ImageFormat::Png)
                .with_context(|| format!("cannot write {}", path.display()))?;
        }
    }
    if let Some(path) = &args.json {
        let report = RenderReport {
            renderer: if renderer.is_cpu() {
                "cpu".to_string()
            } else {
                format!("gpu: {}", renderer.describe())
            },
            mesh: MeshReport::of(&scene.mesh),
            size: [w, h],
            mode: args.mode,
            covered_px,
            threads,
            frame_ms,
            raster_ms,
            shade_ms,
            shade_ns_per_px,
            repeat: args.repeat,
            scene: scene.describe(w, h),
            datapath,
        };
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}
