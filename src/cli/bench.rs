//! `visage bench`: the paper's table (mode × size × ns/px × speedup × NMSE), the
//! crossover study of the polynomial method against span length and light count, with
//! both baselines (vectorised and scalar exact Phong), and the study against mesh
//! density (the mesh Loop-subdivided, as dense as a clinical scan).

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use glam::Vec3;
use image::{Rgb, RgbImage};
use serde::Serialize;
use visage_mesh::subdivide::{loop_subdivide, subdivide_vertex_data};
use visage_render::backend::{CompareRequest, FrameRenderer, FrameSync};
use visage_render::bitmap_font::draw_text;
use visage_render::frame_metrics::error_stats;
use visage_render::raster::RunKind;
use visage_render::shading::AutoCost;
use visage_render::{Light, Lighting, Scene, ShadingMode};

use super::compare::{ModeRow, measure};
use super::renderers::{Renderers, median};
use super::scene_args::{SceneArgs, parse_size};
use super::shading_args::ShadingArgs;

/// Options of `visage bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    #[command(flatten)]
    pub shading: ShadingArgs,
    /// Square image sizes of the main table, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "256,512,1024,2048")]
    pub sizes: Vec<u32>,
    /// Modes of the main table.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "phong,phong-scalar,linear,quadratic,cubic,adaptive,adaptive-auto"
    )]
    pub modes: Vec<ShadingMode>,
    /// Paired repeats per measurement.
    #[arg(long, default_value_t = 3, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub repeat: u32,
    /// Skip the crossover study (span length and light count).
    #[arg(long)]
    pub no_crossover: bool,
    /// The density study: the mesh and its Loop subdivisions up to this many steps
    /// (×4 triangles each, 0–4), at 1024², `adaptive-auto --auto-cost ops` over
    /// surface runs against the paper's triangle spans.
    #[arg(long, value_parser = clap::value_parser!(u32).range(0..=4))]
    pub density: Option<u32>,
    /// Write all results as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw speedup against mean span length into this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also time the GPU renderer (`visage-gpu`) at --gpu-sizes: every pass and the
    /// whole frame, beside the CPU core's frame in the same run.
    #[arg(long)]
    pub gpu: bool,
    /// Square sizes of the GPU table.
    #[arg(long, value_delimiter = ',', default_value = "512,1024,2048,4096")]
    pub gpu_sizes: Vec<u32>,
    /// Also time the app's viewport frame at this pixel size (e.g. 1920x1080): the GPU
    /// renderer's picture at the full size beside the CPU core's reference set at the
    /// viewport's 1024 cap, for --app-modes.
    #[arg(long, value_parser = parse_size)]
    pub app: Option<(u32, u32)>,
    /// Modes of the app's viewport table.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "phong,cubic,adaptive-auto"
    )]
    pub app_modes: Vec<ShadingMode>,
    /// Only the tables asked for by --gpu, --app, --landmarks and --registration: skip
    /// the main table and the crossover study.
    #[arg(long)]
    pub only: bool,
    /// Also the landmark table: every benchmark face's landmarks against its truth
    /// (MediaPipe's canonical face from --assets, the synthetic faces, --truth's).
    #[arg(long)]
    pub landmarks: bool,
    /// A face with known landmarks for the landmark table, MESH=LANDMARKS (a CSV,
    /// .fcsv or .pp file); may be given again. Without --landmarks, the table has
    /// only these faces.
    #[arg(long, value_parser = super::bench_face::parse_truth)]
    pub truth: Vec<(PathBuf, PathBuf)>,
    /// Also the registration table: the motions of edited faces recovered.
    #[arg(long)]
    pub registration: bool,
    /// The shared assets (MediaPipe's face, the scans).
    #[arg(long, default_value = "../shared/assets")]
    pub assets: PathBuf,
}

/// One point of the crossover study: `adaptive-auto` against both baselines.
#[derive(Debug, Serialize)]
pub struct CrossoverPoint {
    size: u32,
    zoom: f32,
    lights: usize,
    mean_run_px: f64,
    speedup_vs_phong: f64,
    speedup_vs_scalar: f64,
    max_err_lsb: f64,
    exact_evals_per_px: f64,
    modelled_speedup: f64,
}

/// One mesh density: `adaptive-auto --auto-cost ops` over surface runs (the default)
/// and over the paper's triangle spans.
#[derive(Debug, Serialize)]
pub struct DensityPoint {
    triangles: usize,
    surface: ModeRow,
    triangle: ModeRow,
}

/// Everything `visage bench` measured.
#[derive(Debug, Serialize)]
pub struct BenchReport {
    mesh: String,
    table: Vec<(u32, Vec<ModeRow>)>,
    crossover_span: Vec<CrossoverPoint>,
    crossover_lights: Vec<CrossoverPoint>,
    density: Vec<DensityPoint>,
    #[serde(skip_serializing_if = "Option::is_none")]
    gpu: Option<RendererBench>,
    #[serde(skip_serializing_if = "Option::is_none")]
    app: Option<super::bench_app::AppBench>,
    #[serde(skip_serializing_if = "Option::is_none")]
    landmarks: Option<super::bench_face::LandmarkBench>,
    #[serde(skip_serializing_if = "Option::is_none")]
    registration: Option<Vec<super::bench_face::RegistrationCase>>,
}

/// The density study on `scene`'s mesh subdivided `0 ..= steps` times (labels carried
/// over to the new vertices).
fn density(scene: &Scene, args: &BenchArgs, steps: u32) -> anyhow::Result<Vec<DensityPoint>> {
    let mut points = Vec::new();
    let mut scene = scene.clone();
    for step in 0..=steps {
        if step > 0 {
            let labels = subdivide_vertex_data(&scene.mesh, &scene.labels);
            let mesh = loop_subdivide(&scene.mesh);
            scene = Scene {
                mesh: Arc::new(mesh),
                labels: Arc::new(labels),
                ..scene
            };
        }
        let triangles = scene.mesh.triangle_count();
        eprintln!("bench: density {triangles} triangles …");
        let mut rows = Vec::new();
        for runs in [RunKind::Surface, RunKind::Triangle] {
            let shading = ShadingArgs {
                auto_cost: AutoCost::Ops,
                runs: Some(runs),
                ..args.shading.clone()
            };
            let report = measure(
                &mut Renderers::new(false),
                &scene,
                (1024, 1024),
                &shading,
                &[ShadingMode::AdaptiveAuto],
                args.repeat,
                None,
                false,
            )?;
            rows.extend(
                report
                    .modes
                    .into_iter()
                    .find(|m| m.mode == ShadingMode::AdaptiveAuto),
            );
        }
        let (Some(triangle), Some(surface)) = (rows.pop(), rows.pop()) else {
            anyhow::bail!("the density measurement returned no rows");
        };
        points.push(DensityPoint {
            triangles,
            surface,
            triangle,
        });
    }
    Ok(points)
}

/// The lights of an `n`-light rig (1–4): key, fill, rim, and a weak bounce from below.
fn rig(n: usize, key: Option<Vec3>) -> Vec<Light> {
    let mut lights = Lighting::ThreePoint.lights(key);
    lights.push(Light::new(Vec3::new(-0.2, -0.8, 0.6), 0.25));
    lights.truncate(n.clamp(1, 4));
    lights
}

fn crossover(
    scene: &Scene,
    args: &BenchArgs,
    size: u32,
    zoom: f32,
    lights: usize,
) -> anyhow::Result<CrossoverPoint> {
    let mut scene = scene.clone();
    scene.lights = rig(lights, args.scene.light);
    if zoom != 1.0 {
        scene.zoom_to_centre(zoom);
    }
    let modes = [
        ShadingMode::Phong,
        ShadingMode::PhongScalar,
        ShadingMode::AdaptiveAuto,
    ];
    // The method itself: nodes planned by operation count. (By measured cost this
    // CPU's vectorised exact shader wins everywhere, and the plan is plain Phong.)
    let shading = ShadingArgs {
        auto_cost: AutoCost::Ops,
        ..args.shading.clone()
    };
    let report = measure(
        &mut Renderers::new(false),
        &scene,
        (size, size),
        &shading,
        &modes,
        args.repeat,
        None,
        false,
    )?;
    let [_, scalar, auto] = &report.modes[..] else {
        anyhow::bail!("the crossover measurement returned no rows");
    };
    Ok(CrossoverPoint {
        size,
        zoom,
        lights,
        mean_run_px: auto.mean_run_px,
        speedup_vs_phong: auto.speedup_vs_phong,
        speedup_vs_scalar: scalar.shade_ns_per_px / auto.shade_ns_per_px.max(1e-9),
        max_err_lsb: auto.max_err_lsb,
        exact_evals_per_px: auto.exact_evals_per_px,
        modelled_speedup: auto.modelled_speedup,
    })
}

/// One mode at one size on the GPU renderer, beside the CPU core.
#[derive(Debug, Serialize)]
pub struct RendererBenchRow {
    mode: ShadingMode,
    size: u32,
    /// Median GPU time of the G-buffer pass, ms (timestamp queries; NaN untimed).
    raster_ms: f64,
    /// Median GPU time of a polynomial mode's planning, ms (NaN for the other modes).
    plan_ms: f64,
    /// Median GPU time of the shading (a polynomial mode's intervals), ms.
    shade_ms: f64,
    /// Median GPU time of the reference's exact Phong in a comparison, ms (NaN where
    /// the mode is exact Phong, shaded once).
    reference_ms: f64,
    /// Median GPU time of the metrics' reductions against the GPU's Phong, ms.
    metrics_ms: f64,
    /// Median GPU span of a drawn frame, first pass's begin to last pass's end, ms:
    /// beside the sum of its passes (raster, plan, shade).
    span_ms: f64,
    /// The drawn frame's median shading time per covered pixel, ns.
    shade_ns_per_px: f64,
    /// Share of the shading dispatch's pixel slots that had a covered pixel (`None`
    /// for the pass over the frame's intervals, whose lanes each take one).
    shade_lane_share: Option<f64>,
    /// Median wall time of a whole GPU frame, recording to read-back, ms.
    frame_ms: f64,
    /// Wall time of the CPU core's whole frame (raster and shading), ms, timed once after a
    /// warm frame.
    cpu_frame_ms: f64,
    /// NMSE against the GPU's own Phong, measured on the GPU.
    nmse: f64,
    /// The GPU's frame against the CPU's.
    nmse_vs_cpu: f64,
    /// How a drawn frame (read back whole) synchronised: submissions, waits, bytes.
    draw_sync: Option<FrameSync>,
    /// How a comparison (only its figures read back) synchronised.
    compare_sync: Option<FrameSync>,
}

/// The GPU table and the adapter it ran on.
#[derive(Debug, Serialize)]
pub struct RendererBench {
    adapter: String,
    /// Lanes of the row kernel's workgroups (the adapter's subgroup where known).
    row_lanes: Option<u32>,
    /// The most pixels one pass draws (larger frames go in strips).
    pass_pixels: Option<u64>,
    rows: Vec<RendererBenchRow>,
}

/// Times every mode the GPU draws at every size: the GPU's frames `repeat` times, the
/// CPU core's frame once per mode and size (after a warm frame), for its ratio.
fn renderer_bench(
    renderers: &mut Renderers,
    scene: &Scene,
    args: &ShadingArgs,
    modes: &[ShadingMode],
    sizes: &[u32],
    repeat: u32,
) -> anyhow::Result<RendererBench> {
    let adapter = renderers.gpu_description().unwrap_or_default();
    let mut rows = Vec::new();
    for &size in sizes {
        for &mode in modes {
            let shading = args.shading(mode)?;
            let Some((gpu, cpu)) = renderers.gpu_beside_cpu(&shading) else {
                eprintln!("note: the GPU renderer does not draw {mode}; not in the GPU table");
                continue;
            };
            eprintln!("bench: GPU {mode} {size}x{size} …");
            let (mut raster, mut plan, mut shade, mut reference, mut metrics, mut frame) = (
                Vec::new(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
                Vec::new(),
            );
            let (mut span, mut covered_px, mut slots) = (Vec::new(), 0, None);
            let mut nmse = f64::NAN;
            let (mut draw_sync, mut compare_sync) = (None, None);
            // A frame untimed first: the pipelines' first use compiles them.
            gpu.draw(scene, size, size, &shading)?;
            for _ in 0..repeat {
                let drawn = gpu.draw(scene, size, size, &shading)?;
                draw_sync = drawn.sync;
                span.push(drawn.gpu_span_ms.unwrap_or(f64::NAN));
                covered_px = drawn.covered_px;
                slots = drawn.shade_pixel_slots;
                frame.push(drawn.frame_ms);
                raster.push(drawn.raster_ms.unwrap_or(f64::NAN));
                plan.push(drawn.plan_ms.unwrap_or(f64::NAN));
                shade.push(drawn.shade_ms.unwrap_or(f64::NAN));
                // The comparison leaves the drawn frame in place (`frame()`).
                let compared =
                    gpu.compare(scene, size, size, &shading, CompareRequest::default())?;
                metrics.push(compared.timings.metrics_ms.unwrap_or(f64::NAN));
                reference.push(compared.timings.reference_ms.unwrap_or(f64::NAN));
                nmse = compared.errors.overall.nmse;
                compare_sync = compared.timings.sync;
            }
            if repeat == 0 {
                continue;
            }
            cpu.draw(scene, size, size, &shading)?;
            let cpu_frame_ms = cpu.draw(scene, size, size, &shading)?.frame_ms;
            let shade_ms = median(shade);
            rows.push(RendererBenchRow {
                mode,
                size,
                raster_ms: median(raster),
                plan_ms: median(plan),
                shade_ms,
                span_ms: median(span),
                shade_ns_per_px: shade_ms * 1e6 / covered_px.max(1) as f64,
                shade_lane_share: slots.map(|s| covered_px as f64 / s.max(1) as f64),
                reference_ms: median(reference),
                metrics_ms: median(metrics),
                frame_ms: median(frame),
                cpu_frame_ms,
                nmse,
                nmse_vs_cpu: error_stats(gpu.frame(), cpu.frame()).nmse,
                draw_sync,
                compare_sync,
            });
        }
    }
    let gpu = renderers.gpu_renderer_mut();
    Ok(RendererBench {
        adapter,
        row_lanes: gpu.as_ref().map(|g| g.row_lanes()),
        pass_pixels: gpu.map(|g| g.pass_pixels()),
        rows,
    })
}

/// A pass's median, or a dash for a pass the mode does not run.
fn ms_or_dash(ms: f64) -> String {
    if ms.is_nan() {
        "–".into()
    } else {
        format!("{ms:.2}")
    }
}

/// A frame's submissions, waits and megabytes read back, as the GPU table gives them.
fn sync_cell(sync: Option<FrameSync>) -> String {
    sync.map_or("–".into(), |s| {
        format!(
            "{} / {} / {:.1}",
            s.submits,
            s.waits,
            s.readback_bytes as f64 / 1e6
        )
    })
}

/// The GPU table in Markdown.
fn renderer_table(bench: &RendererBench) -> String {
    let mut s = format!(
        "\nGPU renderer on {} ({}medians; pass times from timestamp queries, frames from recording to read-back)\n\n| mode | size | GPU raster ms | GPU plan ms | GPU shade ms | GPU reference ms | GPU metrics ms | GPU span ms | shade ns/px | lanes busy | GPU frame ms | CPU frame ms | CPU / GPU | NMSE | GPU vs CPU | submits / waits / MB read (draw; compare) |\n|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n",
        bench.adapter,
        match (bench.row_lanes, bench.pass_pixels) {
            (Some(lanes), Some(px)) =>
                format!("row kernel of {lanes} lanes, passes up to {px} px; "),
            _ => String::new(),
        }
    );
    for r in &bench.rows {
        let _ = writeln!(
            s,
            "| {} | {}² | {:.2} | {} | {:.2} | {} | {:.2} | {} | {:.1} | {} | {:.1} | {:.1} | {:.2}× | {:.2e} | {:.1e} | {}; {} |",
            r.mode,
            r.size,
            r.raster_ms,
            ms_or_dash(r.plan_ms),
            r.shade_ms,
            ms_or_dash(r.reference_ms),
            r.metrics_ms,
            ms_or_dash(r.span_ms),
            r.shade_ns_per_px,
            r.shade_lane_share
                .map_or("–".into(), |s| format!("{:.0} %", 100.0 * s)),
            r.frame_ms,
            r.cpu_frame_ms,
            r.cpu_frame_ms / r.frame_ms.max(1e-9),
            r.nmse,
            r.nmse_vs_cpu,
            sync_cell(r.draw_sync),
            sync_cell(r.compare_sync),
        );
    }
    s
}

/// Runs `visage bench`.
pub fn run(args: &BenchArgs) -> anyhow::Result<()> {
    for &size in &args.sizes {
        parse_size(&format!("{size}x{size}")).map_err(anyhow::Error::msg)?;
    }
    let scene = args.scene.scene()?;
    let pool = args.scene.thread_pool()?;
    let mut report = BenchReport {
        mesh: scene.mesh.source.clone(),
        table: Vec::new(),
        crossover_span: Vec::new(),
        crossover_lights: Vec::new(),
        density: Vec::new(),
        gpu: None,
        app: None,
        landmarks: None,
        registration: None,
    };
    for &size in &args.gpu_sizes {
        parse_size(&format!("{size}x{size}")).map_err(anyhow::Error::msg)?;
    }
    pool.install(|| -> anyhow::Result<()> {
        for &size in args.sizes.iter().filter(|_| !args.only) {
            eprintln!("bench: {size}x{size} …");
            let r = measure(
                &mut Renderers::new(false),
                &scene,
                (size, size),
                &args.shading,
                &args.modes,
                args.repeat,
                None,
                false,
            )?;
            report.table.push((size, r.modes));
        }
        if !args.no_crossover && !args.only {
            for (size, zoom) in [
                (512, 1.0),
                (1024, 1.0),
                (2048, 1.0),
                (4096, 1.0),
                (1024, 2.0),
                (1024, 4.0),
                (1024, 8.0),
            ] {
                eprintln!("bench: crossover {size}x{size} zoom {zoom} …");
                report.crossover_span.push(crossover(
                    &scene,
                    args,
                    size,
                    zoom,
                    scene.lights.len(),
                )?);
            }
            for lights in 1..=4 {
                eprintln!("bench: crossover 2048x2048 zoom 4, {lights} lights …");
                report
                    .crossover_lights
                    .push(crossover(&scene, args, 2048, 4.0, lights)?);
            }
        }
        if let Some(steps) = args.density {
            report.density = density(&scene, args, steps)?;
        }
        let mut renderers = Renderers::new(args.gpu || args.app.is_some());
        if args.gpu && renderers.has_gpu() {
            report.gpu = Some(renderer_bench(
                &mut renderers,
                &scene,
                &args.shading,
                &args.modes,
                &args.gpu_sizes,
                args.repeat,
            )?);
        }
        if args.landmarks || !args.truth.is_empty() {
            report.landmarks = Some(super::bench_face::landmark_bench(
                &args.assets,
                &args.truth,
                args.landmarks,
            )?);
        }
        if args.registration {
            report.registration = Some(super::bench_face::registration_bench(&args.assets)?);
        }
        if let Some((w, h)) = args.app {
            report.app = Some(super::bench_app::measure(
                renderers.gpu_renderer_mut(),
                &scene,
                &args.shading,
                &args.app_modes,
                [w, h],
                args.repeat,
            )?);
        }
        Ok(())
    })?;
    if !args.only {
        print!("{}", tables(&report));
    }
    if let Some(gpu) = &report.gpu {
        print!("{}", renderer_table(gpu));
    }
    if let Some(app) = &report.app {
        print!("{}", super::bench_app::table(app));
    }
    if let Some(landmarks) = &report.landmarks {
        print!("{}", super::bench_face::landmark_table(landmarks));
    }
    if let Some(cases) = &report.registration {
        print!("{}", super::bench_face::registration_table(cases));
    }
    if let Some(path) = &args.json {
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.plot {
        plot(&report.crossover_span)
            .save_with_format(path, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn tables(report: &BenchReport) -> String {
    let mut s = format!(
        "{}\n\n| mode | size | ns/px | speedup vs phong | NMSE | max LSB | exact/px |\n|---|---|---|---|---|---|---|\n",
        report.mesh
    );
    for (size, rows) in &report.table {
        for m in rows {
            let _ = writeln!(
                s,
                "| {} | {size}² | {:.2} | {:.2}× | {:.2e} | {:.2} | {:.3} |",
                m.mode,
                m.shade_ns_per_px,
                m.speedup_vs_phong,
                m.nmse,
                m.max_err_lsb,
                m.exact_evals_per_px
            );
        }
    }
    for (title, points) in [
        ("span length", &report.crossover_span),
        ("light count (2048², zoom 4)", &report.crossover_lights),
    ] {
        if points.is_empty() {
            continue;
        }
        let _ = write!(
            s,
            "\nadaptive-auto (--auto-cost ops) crossover against {title}\n\n| size | zoom | lights | mean run px | speedup vs phong | vs phong-scalar | modelled | max LSB | exact/px |\n|---|---|---|---|---|---|---|---|---|\n"
        );
        for p in points {
            let _ = writeln!(
                s,
                "| {}² | {} | {} | {:.1} | {:.2}× | {:.2}× | {:.2}× | {:.2} | {:.3} |",
                p.size,
                p.zoom,
                p.lights,
                p.mean_run_px,
                p.speedup_vs_phong,
                p.speedup_vs_scalar,
                p.modelled_speedup,
                p.max_err_lsb,
                p.exact_evals_per_px
            );
        }
    }
    if !report.density.is_empty() {
        let _ = write!(
            s,
            "\nadaptive-auto (--auto-cost ops) against mesh density, 1024²: surface runs | triangle spans\n\n| triangles | run px | exact/px | max LSB | >1 LSB | modelled | run px | exact/px | max LSB | modelled |\n|---|---|---|---|---|---|---|---|---|---|\n"
        );
        for p in &report.density {
            let (a, b) = (&p.surface, &p.triangle);
            let _ = writeln!(
                s,
                "| {} | {:.1} | {:.3} | {:.2} | {:.4}% | {:.2}× | {:.1} | {:.3} | {:.2} | {:.2}× |",
                p.triangles,
                a.mean_run_px,
                a.exact_evals_per_px,
                a.max_err_lsb,
                100.0 * a.over_1lsb_frac,
                a.modelled_speedup,
                b.mean_run_px,
                b.exact_evals_per_px,
                b.max_err_lsb,
                b.modelled_speedup
            );
        }
    }
    s
}

/// Speedup (y, linear from 0) against mean span length (x, log2), both baselines.
fn plot(points: &[CrossoverPoint]) -> RgbImage {
    const W: u32 = 640;
    const H: u32 = 400;
    const MARGIN: u32 = 40;
    let mut img = RgbImage::from_pixel(W, H, Rgb([250, 250, 250]));
    let x_of = |run: f64| {
        let (lo, hi) = (1.0f64.log2(), 256.0f64.log2());
        MARGIN as f64 + (run.max(1.0).log2() - lo) / (hi - lo) * f64::from(W - 2 * MARGIN)
    };
    let y_max = points
        .iter()
        .map(|p| p.speedup_vs_scalar.max(p.speedup_vs_phong))
        .fold(2.0f64, f64::max)
        .ceil();
    let y_of = |v: f64| f64::from(H - MARGIN) - v / y_max * f64::from(H - 2 * MARGIN);
    let ink = Rgb([40, 40, 40]);
    for x in MARGIN..W - MARGIN {
        img.put_pixel(x, H - MARGIN, ink);
        // The break-even line, speedup 1.
        img.put_pixel(x, y_of(1.0) as u32, Rgb([170, 170, 170]));
    }
    for y in MARGIN..=H - MARGIN {
        img.put_pixel(MARGIN, y, ink);
    }
    for run in [1.0, 4.0, 16.0, 64.0, 256.0] {
        let x = x_of(run) as u32;
        draw_text(
            &mut img,
            &format!("{run}"),
            x.saturating_sub(3),
            H - MARGIN + 6,
            ink,
        );
    }
    draw_text(&mut img, "SPAN PX", W / 2 - 20, H - 14, ink);
    for v in 0..=y_max as u32 {
        draw_text(
            &mut img,
            &format!("{v}"),
            MARGIN - 12,
            y_of(f64::from(v)) as u32 - 3,
            ink,
        );
    }
    draw_text(&mut img, "SPEEDUP", 4, 8, ink);
    draw_text(&mut img, "VS PHONG", W - 150, 12, Rgb([200, 60, 40]));
    draw_text(&mut img, "VS PHONG SCALAR", W - 150, 24, Rgb([40, 90, 200]));
    for (series, colour) in [(0, Rgb([200, 60, 40])), (1, Rgb([40, 90, 200]))] {
        let mut sorted: Vec<(f64, f64)> = points
            .iter()
            .map(|p| {
                (
                    p.mean_run_px,
                    if series == 0 {
                        p.speedup_vs_phong
                    } else {
                        p.speedup_vs_scalar
                    },
                )
            })
            .collect();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        for pair in sorted.windows(2) {
            let (x0, y0, x1, y1) = (
                x_of(pair[0].0),
                y_of(pair[0].1),
                x_of(pair[1].0),
                y_of(pair[1].1),
            );
            let steps = ((x1 - x0).abs().max((y1 - y0).abs()) as usize).max(1);
            for k in 0..=steps {
                let t = k as f64 / steps as f64;
                let (x, y) = (x0 + t * (x1 - x0), y0 + t * (y1 - y0));
                if (0.0..f64::from(W)).contains(&x) && (0.0..f64::from(H)).contains(&y) {
                    img.put_pixel(x as u32, y as u32, colour);
                }
            }
        }
        for (run, v) in sorted {
            let (cx, cy) = (x_of(run) as i64, y_of(v) as i64);
            for dy in -3..=3i64 {
                for dx in -3..=3i64 {
                    let (x, y) = (cx + dx, cy + dy);
                    if dx * dx + dy * dy <= 9
                        && (0..i64::from(W)).contains(&x)
                        && (0..i64::from(H)).contains(&y)
                    {
                        img.put_pixel(x as u32, y as u32, colour);
                    }
                }
            }
        }
    }
    img
}
