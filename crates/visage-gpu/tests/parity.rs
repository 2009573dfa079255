//! The GPU renderer against the CPU reference, on Mesa's Vulkan driver in CI (lavapipe)
//! or whatever adapter the machine has: coverage, colour NMSE on the pixels both cover,
//! and frames that repeat exactly.

use std::sync::Arc;

use visage_gpu::GpuRenderer;
use visage_mesh::Mesh;
use visage_render::frame_metrics::{error_stats, error_stats_by_region};
use visage_render::heatmap::{HeatmapScale, heatmap};
use visage_render::picture::Picture;
use visage_render::raster::{NO_TRIANGLE, RowIds, RunKind};
use visage_render::shading::ShadingParams;
use visage_render::shading::inspect::{self, PlannedFill, plan_ids_row};
use visage_render::shading::{AutoCost, DegreePolicy, Eval, NodeSet};
use visage_render::{Frame, Light, Renderer, Scene, Shading, ShadingMode, View, render};

mod common;
use common::{default_face_scene, renderer};

/// The Lee Perry-Smith scan from `../shared/assets`, where it is.
fn lee_perry_smith_scene(view: View) -> Option<Scene> {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/scans/leeperrysmith/LeePerrySmith.obj");
    let Ok(mesh) = Mesh::load(&path) else {
        eprintln!(
            "{} is absent: the scan's parity is not checked",
            path.display()
        );
        return None;
    };
    let mut scene = Scene::new(Arc::new(mesh));
    scene.camera.set_view(view);
    Some(scene)
}

/// Share of the pixels either frame covers that both cover with the same triangle, and
/// the colour NMSE of `gpu` against `cpu` on the pixels both cover.
fn agreement(gpu: &Frame, cpu: &Frame) -> (f64, f64, f64) {
    let (mut either, mut both, mut same) = (0u64, 0u64, 0u64);
    let (mut err, mut energy) = (0.0f64, 0.0f64);
    for i in 0..cpu.triangle.len() {
        let (g, c) = (gpu.triangle[i], cpu.triangle[i]);
        if g == NO_TRIANGLE && c == NO_TRIANGLE {
            continue;
        }
        either += 1;
        if g == NO_TRIANGLE || c == NO_TRIANGLE {
            continue;
        }
        both += 1;
        same += u64::from(g == c);
        for (a, b) in [
            (gpu.r[i], cpu.r[i]),
            (gpu.g[i], cpu.g[i]),
            (gpu.b[i], cpu.b[i]),
        ] {
            err += f64::from(a - b).powi(2);
            energy += f64::from(b).powi(2);
        }
    }
    (
        both as f64 / either.max(1) as f64,
        same as f64 / both.max(1) as f64,
        err / energy.max(f64::MIN_POSITIVE),
    )
}

/// NMSE of the plane `test` against `reference` where both frames cover a pixel.
fn plane_nmse(test: &[f32], reference: &[f32], gpu: &Frame, cpu: &Frame) -> f64 {
    let (mut err, mut energy) = (0.0f64, 0.0f64);
    for i in 0..reference.len() {
        if gpu.triangle[i] != NO_TRIANGLE && cpu.triangle[i] != NO_TRIANGLE {
            err += f64::from(test[i] - reference[i]).powi(2);
            energy += f64::from(reference[i]).powi(2);
        }
    }
    err / energy.max(f64::MIN_POSITIVE)
}

fn check_parity(gpu: &mut GpuRenderer, name: &str, scene: &Scene, mode: ShadingMode) {
    check_shading(gpu, name, scene, &Shading::new(mode));
}

/// The GPU's frame of `shading` against the CPU's: coverage, colour and intensity
/// NMSE, repeatability, and for the approximating modes their error against each
/// renderer's own Phong (within 2× and +1 LSB of the CPU's).
fn check_shading(gpu: &mut GpuRenderer, name: &str, scene: &Scene, shading: &Shading) {
    let shading = Shading {
        record_intensities: true,
        ..shading.clone()
    };
    let mode = shading.mode();
    let poly = shading.polynomial_or_default();
    let what = format!(
        "{name} {mode} (w {}, nodes {}, {:?}, {:?} runs{})",
        shading.interval_or_default(),
        poly.nodes,
        poly.eval,
        poly.runs,
        if poly.per_light { ", per light" } else { "" }
    );
    let cpu = render(scene, 512, 512, shading.clone()).frame;
    let frame = gpu
        .render(scene, 512, 512, &shading)
        .expect("GPU frame")
        .frame;
    let (coverage, same_triangle, nmse) = agreement(&frame, &cpu);
    let diffuse = plane_nmse(&frame.diffuse, &cpu.diffuse, &frame, &cpu);
    let specular = plane_nmse(&frame.specular, &cpu.specular, &frame, &cpu);
    eprintln!(
        "{what}: coverage agrees on {:.4} %, same triangle on {:.4} %, NMSE {nmse:.3e} (diffuse {diffuse:.3e}, specular {specular:.3e})",
        100.0 * coverage,
        100.0 * same_triangle
    );
    // `adaptive-auto`'s choices hang on its error bound, which reads normals the two
    // renderers interpolate in their own ways: a borderline interval may be cut
    // differently.
    let auto = mode == ShadingMode::AdaptiveAuto
        || shading.policy().is_some_and(|policy| {
            (0..8).any(|r| policy.degree(r) == visage_render::shading::Degree::Auto)
        });
    let limit = if auto { 1e-5 } else { 1e-6 };
    assert!(coverage >= 0.995, "{what}: coverage {coverage}");
    assert!(nmse <= limit, "{what}: NMSE {nmse:e}");
    assert!(
        diffuse <= limit && specular <= limit,
        "{what}: intensity NMSE {diffuse:e}, {specular:e}"
    );
    let again = gpu
        .render(scene, 512, 512, &shading)
        .expect("GPU frame")
        .frame;
    assert!(again == frame, "{what}: a repeated GPU frame differs");
    if mode.is_polynomial() || mode == ShadingMode::Gouraud {
        let phong = Shading::new(ShadingMode::Phong);
        let cpu_phong = render(scene, 512, 512, phong.clone()).frame;
        let gpu_phong = gpu
            .render(scene, 512, 512, &phong)
            .expect("GPU frame")
            .frame;
        let on_cpu = error_stats(&cpu, &cpu_phong);
        let on_gpu = error_stats(&frame, &gpu_phong);
        eprintln!(
            "  against its own phong: CPU NMSE {:.3e}, max {:.2} LSB; GPU NMSE {:.3e}, max {:.2} LSB",
            on_cpu.nmse, on_cpu.max_err_lsb, on_gpu.nmse, on_gpu.max_err_lsb
        );
        assert!(
            on_gpu.nmse <= 2.0 * on_cpu.nmse + 1e-12,
            "{what}: NMSE against its Phong {:e} vs the CPU's {:e}",
            on_gpu.nmse,
            on_cpu.nmse
        );
        assert!(
            on_gpu.max_err_lsb <= on_cpu.max_err_lsb + 1.0,
            "{what}: max error {} LSB vs the CPU's {}",
            on_gpu.max_err_lsb,
            on_cpu.max_err_lsb
        );
    }
}

/// The GPU's interval layout equals the core planner's on the GPU's own ids.
fn check_layout(gpu: &mut GpuRenderer, name: &str, scene: &Scene, shading: &Shading) -> usize {
    gpu.render(scene, 512, 512, shading).expect("GPU frame");
    let plan = gpu.read_plan().expect("the plan of a polynomial frame");
    let w = plan.width as usize;
    let mut intervals = 0;
    for y in 0..plan.height as usize {
        let ids = &plan.ids[y * w..(y + 1) * w];
        let triangle: Vec<u32> = ids
            .iter()
            .map(|&id| {
                if id == NO_TRIANGLE {
                    NO_TRIANGLE
                } else {
                    id & 0x01ff_ffff
                }
            })
            .collect();
        let front: Vec<bool> = ids
            .iter()
            .map(|&id| id != NO_TRIANGLE && id & (1 << 28) != 0)
            .collect();
        let regions: Vec<u8> = ids
            .iter()
            .map(|&id| {
                if id == NO_TRIANGLE {
                    0
                } else {
                    ((id >> 25) & 7) as u8
                }
            })
            .collect();
        let row = RowIds {
            triangle: &triangle,
            front: &front,
            depth: &plan.depth[y * w..(y + 1) * w],
        };
        let cpu = plan_ids_row(scene, shading, y as u32, row, &regions)
            .expect("a fixed-degree mode plans from ids");
        let gpu_row = &plan.rows[y];
        assert_eq!(
            gpu_row.len(),
            cpu.intervals.len(),
            "{name} {}: row {y} has {} intervals on the GPU, {} in the core",
            shading.mode(),
            gpu_row.len(),
            cpu.intervals.len()
        );
        for (k, (g, c)) in gpu_row.iter().zip(&cpu.intervals).enumerate() {
            let fill = match g.set {
                Some(set) => PlannedFill::Poly(set),
                None => PlannedFill::Exact,
            };
            let closes = cpu
                .intervals
                .get(k + 1)
                .is_none_or(|next| next.start != c.end);
            assert_eq!(
                (g.start, g.end, fill, g.closes_run),
                (c.start, c.end, c.fill, closes),
                "{name} {}: row {y} interval {k}",
                shading.mode()
            );
            // The nodes the GPU shades: the node set's t over the interval.
            if let Some(set) = g.set {
                let len = (g.end - g.start) as f32;
                let nodes: Vec<f32> = set
                    .nodes()
                    .iter()
                    .enumerate()
                    .map(|(i, t)| {
                        if i == 0 {
                            g.start as f32
                        } else {
                            g.start as f32 + t * len
                        }
                    })
                    .collect();
                assert_eq!(nodes, c.node_x, "{name}: row {y} interval {k} nodes");
            }
        }
        intervals += gpu_row.len();
    }
    intervals
}

/// The polynomial settings the parity tests cover.
fn polynomial_shadings() -> Vec<Shading> {
    let mut out = vec![
        Shading::new(ShadingMode::Linear),
        Shading::new(ShadingMode::Quadratic),
        Shading::new(ShadingMode::Cubic),
        Shading::new(ShadingMode::Adaptive),
        ShadingParams {
            nodes: NodeSet::Set2,
            eval: Eval::Horner,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
        ShadingParams {
            nodes: NodeSet::Equispaced,
            interval: 32,
            runs: RunKind::Surface,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
        ShadingParams {
            interval: 8,
            runs: RunKind::Surface,
            per_light: true,
            ..ShadingParams::new(ShadingMode::Adaptive)
        }
        .shading(),
        // The shortest intervals, long ones (whose forward differences replay eight
        // steps), and longer ones than a row's chunk lays out, planned by a pass of
        // their own.
        ShadingParams {
            interval: 2,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
        ShadingParams {
            interval: 64,
            runs: RunKind::Surface,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
        ShadingParams {
            interval: 256,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
    ];
    if let Ok(policy) = DegreePolicy::PAPER.with_overrides("nose=1,cheeks=3,outside=2") {
        out.push(
            ShadingParams {
                policy,
                ..ShadingParams::new(ShadingMode::Adaptive)
            }
            .shading(),
        );
    }
    out
}

/// Two coloured lights and a third, grey one (the per-channel and multi-light paths).
fn three_lights(scene: &Scene) -> Scene {
    let mut scene = scene.clone();
    let first = scene.lights[0];
    scene.lights = vec![
        Light {
            color: glam::Vec3::new(0.9, 0.7, 0.5),
            ..first
        },
        Light {
            dir: glam::Vec3::new(-0.6, 0.3, 0.75).normalize(),
            color: glam::Vec3::new(0.2, 0.35, 0.6),
        },
        Light {
            dir: glam::Vec3::new(0.1, -0.5, 0.86).normalize(),
            color: glam::Vec3::splat(0.3),
        },
    ];
    scene
}

#[test]
fn polynomial_modes_match_the_cpu_on_the_default_face() {
    let mut gpu = renderer();
    for view in [View::Front, View::ThreeQuarterLeft] {
        let scene = default_face_scene(view);
        for shading in polynomial_shadings() {
            check_shading(
                &mut gpu,
                &format!("default face {view:?}"),
                &scene,
                &shading,
            );
        }
    }
    let lit = three_lights(&default_face_scene(View::ThreeQuarterLeft));
    for shading in [
        Shading::new(ShadingMode::Adaptive),
        ShadingParams {
            per_light: true,
            eval: Eval::Horner,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
    ] {
        check_shading(&mut gpu, "default face, three lights", &lit, &shading);
    }
}

#[test]
fn the_row_kernel_matches_the_cpu_with_and_without_subgroups() {
    // The row kernel takes its bit phases by subgroup ballots by default on a GPU and
    // by lanes' segments on a CPU adapter; here both ways where the device has subgroups
    // (lavapipe does), frame for frame alike.
    let mut gpu = renderer();
    eprintln!("row kernel subgroups: {}", gpu.row_subgroups());
    let scene = default_face_scene(View::ThreeQuarterLeft);
    for shading in polynomial_shadings() {
        gpu.use_subgroups(false);
        check_shading(&mut gpu, "default face, lanes by segment", &scene, &shading);
        let by_segment = gpu.render(&scene, 200, 160, &shading).expect("by segment");
        gpu.use_subgroups(true);
        let by_ballot = gpu.render(&scene, 200, 160, &shading).expect("by ballot");
        assert_eq!(
            by_segment.frame.r,
            by_ballot.frame.r,
            "{:?}",
            shading.mode()
        );
        assert_eq!(by_segment.frame.triangle, by_ballot.frame.triangle);
    }
}

#[test]
fn polynomial_modes_match_the_cpu_on_the_lee_perry_smith_scan() {
    let mut gpu = renderer();
    for view in [View::Front, View::ThreeQuarterLeft] {
        let Some(scene) = lee_perry_smith_scene(view) else {
            return;
        };
        for shading in [
            Shading::new(ShadingMode::Adaptive),
            ShadingParams {
                runs: RunKind::Surface,
                ..ShadingParams::new(ShadingMode::Cubic)
            }
            .shading(),
        ] {
            check_shading(
                &mut gpu,
                &format!("Lee Perry-Smith {view:?}"),
                &scene,
                &shading,
            );
        }
    }
}

#[test]
fn the_gpus_interval_layout_is_the_core_planners_on_the_gpus_own_ids() {
    let mut gpu = renderer();
    let scene = default_face_scene(View::Front);
    let cubic = Shading::new(ShadingMode::Cubic);
    gpu.render(&scene, 64, 64, &cubic).expect("a cubic frame");
    assert!(
        gpu.read_plan().is_err(),
        "a layout planned row by row is kept only when asked for"
    );
    gpu.keep_plans(true);
    let mut intervals = 0;
    for view in [View::Front, View::ThreeQuarterLeft] {
        let scene = default_face_scene(view);
        for shading in polynomial_shadings() {
            intervals += check_layout(
                &mut gpu,
                &format!("default face {view:?}"),
                &scene,
                &shading,
            );
        }
        if let Some(scan) = lee_perry_smith_scene(view) {
            let surface = ShadingParams {
                runs: RunKind::Surface,
                ..ShadingParams::new(ShadingMode::Cubic)
            }
            .shading();
            intervals += check_layout(
                &mut gpu,
                &format!("Lee Perry-Smith {view:?}"),
                &scan,
                &surface,
            );
        }
    }
    eprintln!("{intervals} intervals laid out alike");
    assert!(intervals > 50_000, "only {intervals} intervals compared");
}

#[test]
fn exact_modes_match_the_cpu_on_the_default_face() {
    let mut gpu = renderer();
    for view in [View::Front, View::ThreeQuarterLeft] {
        let scene = default_face_scene(view);
        for mode in [
            ShadingMode::Phong,
            ShadingMode::PhongReflect,
            ShadingMode::Gouraud,
        ] {
            check_parity(&mut gpu, &format!("default face {view:?}"), &scene, mode);
        }
    }
}

#[test]
fn exact_modes_match_the_cpu_on_the_lee_perry_smith_scan() {
    let mut gpu = renderer();
    for view in [View::Front, View::ThreeQuarterLeft] {
        let Some(scene) = lee_perry_smith_scene(view) else {
            return;
        };
        for mode in [ShadingMode::Phong, ShadingMode::Gouraud] {
            check_parity(&mut gpu, &format!("Lee Perry-Smith {view:?}"), &scene, mode);
        }
    }
}

#[test]
fn a_mode_the_gpu_does_not_draw_is_refused_with_its_name() {
    let mut gpu = renderer();
    let scene = default_face_scene(View::Front);
    let err = gpu
        .render(&scene, 64, 64, &Shading::new(ShadingMode::Datapath))
        .expect_err("datapath is the CPU's");
    assert!(err.to_string().contains("datapath"), "{err}");
}

/// `adaptive-auto` planning by operation counts (the paper's setting; the measured
/// default shades these frames exactly) at two tolerances, and the default.
fn auto_shadings() -> Vec<Shading> {
    vec![
        Shading::new(ShadingMode::AdaptiveAuto),
        ShadingParams {
            auto_cost: AutoCost::Ops,
            ..ShadingParams::new(ShadingMode::AdaptiveAuto)
        }
        .shading(),
        ShadingParams {
            auto_cost: AutoCost::Ops,
            tolerance_lsb: 2.0,
            eval: Eval::Horner,
            nodes: NodeSet::Equispaced,
            ..ShadingParams::new(ShadingMode::AdaptiveAuto)
        }
        .shading(),
        // `adaptive` with some regions planned as `adaptive-auto` plans them.
        ShadingParams {
            auto_cost: AutoCost::Ops,
            policy: DegreePolicy::PAPER
                .with_overrides("nose=auto,cheeks=auto,outside=auto")
                .expect("valid"),
            ..ShadingParams::new(ShadingMode::Adaptive)
        }
        .shading(),
    ]
}

#[test]
fn adaptive_auto_as_a_fresh_renderers_first_frame_matches_the_cpu() {
    // A renderer whose first frame is planned by `adaptive-auto`: with a row a lane,
    // such frames came out wrong on lavapipe (NMSE 7e-3 to 0.2) unless another mode
    // had drawn first.
    let scene = default_face_scene(View::ThreeQuarterLeft);
    for shading in auto_shadings().into_iter().skip(1) {
        let mut gpu = renderer();
        check_shading(&mut gpu, "default face, a first frame", &scene, &shading);
    }
}

#[test]
fn adaptive_auto_matches_the_cpu_and_cuts_the_same_intervals() {
    let mut gpu = renderer();
    gpu.keep_plans(true);
    let mut scenes = vec![
        (
            "default face Front".to_string(),
            default_face_scene(View::Front),
        ),
        (
            "default face ThreeQuarterLeft".to_string(),
            default_face_scene(View::ThreeQuarterLeft),
        ),
    ];
    if let Some(scan) = lee_perry_smith_scene(View::ThreeQuarterLeft) {
        scenes.push(("Lee Perry-Smith ThreeQuarterLeft".to_string(), scan));
    }
    for (name, scene) in &scenes {
        for shading in auto_shadings() {
            check_shading(&mut gpu, name, scene, &shading);
            if shading.auto().map(|a| a.cost) != Some(AutoCost::Ops) {
                continue;
            }
            // The plan: the GPU's intervals against the core's on the CPU's raster. The
            // error bound reads differences of nearly equal unit normals (a residual of
            // 1e-3 carries the renderers' 1e-5 normal differences as 1 %), so intervals
            // near the tolerance are cut differently, and a run's later intervals
            // follow; most pixels still come from the same interval. The GPU's
            // hardware-interpolated normals are the smoother, so near the tolerance it
            // accepts polynomials more often: on the default face 0.87–0.91 of the
            // core's exact evaluations at 0.5 LSB (90–92 % of pixels alike), 0.75 at
            // 0.05 LSB, 1.000 at 50 LSB (99.7 % alike); on the Lee Perry-Smith scan
            // 0.77 (76 % alike). The errors the plans give stay the core's (above).
            let mut cpu = Renderer::default();
            cpu.render(scene, 512, 512, &shading);
            gpu.render(scene, 512, 512, &shading).expect("GPU frame");
            let plan = gpu.read_plan().expect("a planned frame");
            let (mut same_px, mut covered, mut core_nodes, mut gpu_nodes) =
                (0u64, 0u64, 0u64, 0u64);
            let nodes = |set: Option<NodeSet>, start: u32, end: u32| {
                set.map_or(u64::from(end - start).max(1), |s| s.degree() as u64)
            };
            for y in 0..512 {
                let core = inspect::plan_row(scene, &cpu.raster, &shading, y);
                let ours = &plan.rows[y as usize];
                for c in &core.intervals {
                    let set = match c.fill {
                        PlannedFill::Poly(set) => Some(set),
                        PlannedFill::Exact => None,
                    };
                    core_nodes += nodes(set, c.start, c.end);
                }
                for g in ours {
                    gpu_nodes += nodes(g.set, g.start, g.end);
                }
                for x in 0..512u32 {
                    let Some(c) = core.interval_at(x) else {
                        continue;
                    };
                    covered += 1;
                    let theirs = (c.start, c.end, c.fill);
                    let mine = ours
                        .iter()
                        .rev()
                        .find(|g| g.start <= x)
                        .filter(|g| x <= g.end)
                        .map(|g| {
                            (
                                g.start,
                                g.end,
                                g.set.map_or(PlannedFill::Exact, PlannedFill::Poly),
                            )
                        });
                    same_px += u64::from(mine == Some(theirs));
                }
            }
            let share = same_px as f64 / covered.max(1) as f64;
            let node_ratio = gpu_nodes as f64 / core_nodes.max(1) as f64;
            eprintln!(
                "  plan: {:.2} % of {covered} covered pixels from the same interval; exact evaluations GPU / core {node_ratio:.4}",
                100.0 * share
            );
            assert!(
                share >= 0.7,
                "{name}: only {:.2} % of pixels alike",
                100.0 * share
            );
            assert!(
                (node_ratio - 1.0).abs() < 0.3,
                "{name}: node ratio {node_ratio}"
            );
        }
    }
}

#[test]
fn metrics_and_heatmap_on_the_gpu_equal_the_cores_on_the_gpus_frames() {
    let mut gpu = renderer();
    gpu.keep_plans(true);
    let scene = default_face_scene(View::ThreeQuarterLeft);
    let phong = Shading {
        record_intensities: true,
        ..Shading::new(ShadingMode::Phong)
    };
    let reference = gpu
        .render(&scene, 512, 512, &phong)
        .expect("GPU frame")
        .frame;
    let regions: Vec<u8> = {
        gpu.render(&scene, 512, 512, &Shading::new(ShadingMode::Cubic))
            .expect("GPU frame");
        let plan = gpu.read_plan().expect("a planned frame");
        plan.ids
            .iter()
            .map(|&id| {
                if id == NO_TRIANGLE {
                    0
                } else {
                    ((id >> 25) & 7) as u8
                }
            })
            .collect()
    };
    for (shading, scale) in [
        (Shading::new(ShadingMode::Adaptive), HeatmapScale::default()),
        (
            Shading::new(ShadingMode::Gouraud),
            HeatmapScale {
                max_lsb: Some(8.0),
                log: true,
            },
        ),
        (Shading::new(ShadingMode::Linear), HeatmapScale::default()),
    ] {
        let mode = shading.mode();
        let compared = gpu
            .compare(&scene, 512, 512, &shading, Some(scale), true)
            .expect("GPU metrics");
        let frame = compared.frame.as_ref().expect("the frame was asked for");
        let core = error_stats(frame, &reference);
        let ours = compared.measured.metrics.overall;
        eprintln!(
            "{mode}: GPU NMSE {:.6e} (core on the GPU's frames {:.6e}), diffuse {:.4e}/{:.4e}, specular {:.4e}/{:.4e}, PSNR {:.3}/{:.3} dB, max {:.4}/{:.4} LSB, over 1 LSB {:.5}/{:.5}; metrics {:?} ms",
            ours.nmse,
            core.nmse,
            ours.nmse_diffuse,
            core.nmse_diffuse,
            ours.nmse_specular,
            core.nmse_specular,
            ours.psnr_db,
            core.psnr_db,
            ours.max_err_lsb,
            core.max_err_lsb,
            ours.over_1lsb_frac,
            core.over_1lsb_frac,
            compared.measured.metrics_ms
        );
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-4 * b.abs() + 1e-15;
        assert_eq!(ours.pixels, core.pixels, "{mode}: pixels");
        assert!(
            close(ours.nmse, core.nmse),
            "{mode}: NMSE {} vs {}",
            ours.nmse,
            core.nmse
        );
        assert!(
            close(ours.nmse_diffuse, core.nmse_diffuse),
            "{mode}: diffuse NMSE"
        );
        assert!(
            close(ours.nmse_specular, core.nmse_specular),
            "{mode}: specular NMSE"
        );
        assert!((ours.psnr_db - core.psnr_db).abs() < 1e-3, "{mode}: PSNR");
        assert!(
            (ours.max_err_lsb - core.max_err_lsb).abs() < 1e-4,
            "{mode}: max LSB"
        );
        assert!(
            (ours.over_1lsb_frac - core.over_1lsb_frac).abs() * core.pixels as f64 <= 2.0,
            "{mode}: share over 1 LSB"
        );
        let core_regions = error_stats_by_region(frame, &reference, &regions);
        assert_eq!(
            compared
                .measured
                .metrics
                .regions
                .iter()
                .map(|r| r.0)
                .collect::<Vec<_>>(),
            core_regions.iter().map(|r| r.0).collect::<Vec<_>>(),
            "{mode}: regions"
        );
        assert!(
            core_regions.len() >= 5,
            "{mode}: only {} regions",
            core_regions.len()
        );
        for ((id, a), (_, b)) in compared.measured.metrics.regions.iter().zip(&core_regions) {
            assert_eq!(a.pixels, b.pixels, "{mode}: region {id} pixels");
            assert!(
                close(a.nmse, b.nmse),
                "{mode}: region {id} NMSE {} vs {}",
                a.nmse,
                b.nmse
            );
            assert!(
                (a.max_err_lsb - b.max_err_lsb).abs() < 1e-4,
                "{mode}: region {id} max"
            );
        }
        // The heatmap: the core's colour map, legend and background.
        let ours = compared.heatmap.expect("the heatmap was asked for");
        let theirs = heatmap(frame, &reference, scale);
        assert_eq!(ours.dimensions(), theirs.dimensions());
        let off = ours
            .pixels()
            .zip(theirs.pixels())
            .filter(|(a, b)| a.0.iter().zip(b.0).any(|(x, y)| x.abs_diff(y) > 2))
            .count();
        eprintln!(
            "  heatmap: {off} of {} pixels differ by more than 2 levels",
            theirs.len() / 3
        );
        assert!(off <= 50, "{mode}: {off} heatmap pixels differ");
        // Repeats exactly.
        let again = gpu
            .compare(&scene, 512, 512, &shading, None, false)
            .expect("GPU metrics");
        assert_eq!(
            again.measured.metrics, compared.measured.metrics,
            "{mode}: metrics repeat"
        );
        assert!(again.heatmap.is_none() && again.frame.is_none());
    }
}

#[test]
fn the_viewport_picture_is_the_apps_composition_of_the_gpus_frames() {
    let mut gpu = renderer();
    gpu.keep_plans(true);
    let scene = default_face_scene(View::ThreeQuarterLeft);
    let shading = Shading::new(ShadingMode::Adaptive);
    let (w, h) = (320, 240);
    let compared = gpu
        .compare(&scene, w, h, &shading, None, true)
        .expect("GPU metrics");
    let frame = compared.frame.expect("the frame");
    let phong = Shading {
        record_intensities: true,
        ..Shading::new(ShadingMode::Phong)
    };
    let reference = gpu.render(&scene, w, h, &phong).expect("GPU frame").frame;
    let regions: Vec<u8> = {
        gpu.render(&scene, w, h, &shading).expect("GPU frame");
        let plan = gpu.read_plan().expect("a planned frame");
        plan.ids
            .iter()
            .map(|&id| {
                if id == NO_TRIANGLE {
                    0
                } else {
                    ((id >> 25) & 7) as u8
                }
            })
            .collect()
    };
    let mut hidden = [false; 8];
    hidden[4] = true;
    let split = |left: &image::RgbImage, right: &image::RgbImage, at: f32| {
        let mut out = right.clone();
        let cut = (at * left.width() as f32) as u32;
        for y in 0..out.height() {
            for x in 0..cut {
                out.put_pixel(x, y, *left.get_pixel(x, y));
            }
        }
        out
    };
    let heat = heatmap(
        &frame,
        &reference,
        HeatmapScale {
            max_lsb: None,
            log: true,
        },
    );
    let heat = image::imageops::crop_imm(&heat, 0, 0, w, h).to_image();
    let mut tinted = frame.to_srgb8();
    visage_render::picture::tint_regions(&mut tinted, &frame.triangle, &regions, hidden);
    for (view, expected) in [
        (Picture::Image, frame.to_srgb8()),
        (Picture::Heatmap, heat),
        (
            Picture::Split { at: 0.4 },
            split(&reference.to_srgb8(), &frame.to_srgb8(), 0.4),
        ),
        (Picture::Regions { hidden }, tinted),
    ] {
        let drawn = gpu
            .render_view(&scene, w, h, &shading, view, None)
            .expect("a picture");
        assert_eq!(
            drawn.metrics, compared.measured.metrics,
            "{view:?}: the same figures"
        );
        assert!(gpu.picture().is_some());
        let picture = gpu.read_picture().expect("the picture");
        assert_eq!(picture.dimensions(), (w, h));
        let worst = picture
            .pixels()
            .zip(expected.pixels())
            .map(|(a, b)| {
                a.0.iter()
                    .zip(b.0)
                    .map(|(x, y)| x.abs_diff(y))
                    .max()
                    .unwrap_or(0)
            })
            .max()
            .unwrap_or(0);
        eprintln!(
            "{view:?}: worst difference {worst} levels, frame {:.1} ms",
            drawn.frame_ms
        );
        assert!(worst <= 2, "{view:?}: {worst} levels off the composition");
    }
}

#[test]
fn the_gpu_shades_the_cores_own_raster_as_the_core_does() {
    // The core's G-buffer uploaded as the visibility buffer: no rasteriser differences
    // (edge pixels, triangles that tie in depth), so the shading alone is compared.
    // Measured: NMSE 8e-9 to 2.8e-8, the worst pixel 1.1e-3 to 4.4e-3.
    let mut gpu = renderer();
    let (w, h) = (256, 224);
    for view in [View::Front, View::ThreeQuarterLeft] {
        let scene = default_face_scene(view);
        for mode in [
            ShadingMode::Phong,
            ShadingMode::PhongReflect,
            ShadingMode::Gouraud,
            ShadingMode::Linear,
            ShadingMode::Cubic,
            ShadingMode::Adaptive,
            ShadingMode::AdaptiveAuto,
        ] {
            let shading = Shading::new(mode);
            let cpu = render(&scene, w, h, shading.clone());
            let g = &cpu.raster.gbuffer;
            let visible: Vec<u32> = (0..(w * h) as usize)
                .flat_map(|i| {
                    let id = if g.triangle[i] == NO_TRIANGLE {
                        u32::MAX
                    } else {
                        g.triangle[i] | u32::from(g.region[i]) << 25 | u32::from(g.front[i]) << 28
                    };
                    [id, g.depth[i].to_bits()]
                })
                .collect();
            let frame = gpu
                .shade_visibility(&scene, (w, h), &shading, &visible)
                .expect("the GPU shades the core's raster");
            let stats = error_stats(&frame, &cpu.frame);
            let worst = (0..frame.r.len())
                .map(|i| {
                    (frame.r[i] - cpu.frame.r[i])
                        .abs()
                        .max((frame.g[i] - cpu.frame.g[i]).abs())
                        .max((frame.b[i] - cpu.frame.b[i]).abs())
                })
                .fold(0.0f32, f32::max);
            eprintln!(
                "{view:?} {mode}: NMSE {:.2e}, worst {worst:.2e}",
                stats.nmse
            );
            assert_eq!(stats.pixels, cpu.frame.covered_px(), "{view:?} {mode}");
            assert!(
                stats.nmse < 1e-7,
                "{view:?} {mode}: NMSE {:.3e}",
                stats.nmse
            );
            // Two 8-bit levels: the barycentrics of a triangle seen almost edge-on, solved
            // once by the core's planes and once by the GPU's homogeneous rows.
            assert!(
                worst < 2.0 / 255.0,
                "{view:?} {mode}: worst pixel off by {worst}"
            );
        }
    }
}

#[test]
fn culled_back_faces_are_the_cores() {
    // Culling is the G-buffer's second pipeline (no discard): where it hides back faces
    // the GPU shows what the core shows.
    let mut gpu = renderer();
    let mut scene = default_face_scene(View::ThreeQuarterLeft);
    // The face is closed: every seventh triangle wound the other way faces away.
    let mut mesh = (*scene.mesh).clone();
    let mut triangles = mesh.triangles.to_vec();
    for t in triangles.iter_mut().step_by(7) {
        t.swap(1, 2);
    }
    mesh.triangles = triangles.into();
    scene.mesh = Arc::new(mesh);
    let unculled = render(&scene, 512, 512, ShadingMode::Phong).frame;
    scene.cull_backfaces = true;
    let culled = render(&scene, 512, 512, ShadingMode::Phong).frame;
    let hidden = culled
        .triangle
        .iter()
        .zip(&unculled.triangle)
        .filter(|(a, b)| a != b)
        .count();
    eprintln!("culling changes {hidden} pixels of the core's frame");
    assert!(hidden > 0, "the view shows back faces to cull");
    let gpu_unculled = {
        let mut s = scene.clone();
        s.cull_backfaces = false;
        gpu.render(&s, 512, 512, &Shading::new(ShadingMode::Phong))
            .expect("GPU frame")
            .frame
    };
    let gpu_culled = gpu
        .render(&scene, 512, 512, &Shading::new(ShadingMode::Phong))
        .expect("GPU frame")
        .frame;
    assert_ne!(gpu_culled.triangle, gpu_unculled.triangle, "the GPU culls");
    check_parity(&mut gpu, "default face culled", &scene, ShadingMode::Phong);
}

/// The default face with a colour per vertex that changes across a few millimetres (a
/// scanner's PLY), so a renderer that blended them wrongly, or ignored them, shows it.
fn vertex_coloured_scene(view: View) -> Scene {
    let base = default_face_scene(view);
    let mut mesh = (*base.mesh).clone();
    let colours: Vec<glam::Vec3> = mesh
        .positions
        .iter()
        .map(|p| {
            let q = *p * (1.0 / mesh.unit_mm.max(1e-6)) * 0.3;
            glam::Vec3::new(
                0.55 + 0.4 * q.x.sin(),
                0.35 + 0.3 * (q.y * 1.3).cos(),
                0.3 + 0.25 * (q.z + q.x).sin(),
            )
        })
        .collect();
    mesh.vertex_colours = Some(colours.into());
    let mut scene = Scene::new(Arc::new(mesh));
    scene.labels = Arc::clone(&base.labels);
    scene.camera = base.camera;
    scene
}

#[test]
fn vertex_colours_are_the_albedo_on_the_gpu_as_on_the_cpu() {
    let mut gpu = renderer();
    for view in [View::Front, View::ThreeQuarterLeft] {
        let scene = vertex_coloured_scene(view);
        for mode in [
            ShadingMode::Phong,
            ShadingMode::Gouraud,
            ShadingMode::Cubic,
            ShadingMode::Adaptive,
        ] {
            check_parity(&mut gpu, &format!("coloured face {view:?}"), &scene, mode);
        }
        // The colours are what the pictures show: far from the plain material's.
        let plain = default_face_scene(view);
        let shading = Shading::new(ShadingMode::Phong);
        let coloured = gpu.render(&scene, 512, 512, &shading).expect("GPU frame");
        let uncoloured = gpu.render(&plain, 512, 512, &shading).expect("GPU frame");
        let (_, _, nmse) = agreement(&coloured.frame, &uncoloured.frame);
        assert!(
            nmse > 1e-2,
            "{view:?}: colours change the picture by NMSE {nmse}"
        );
    }
}
