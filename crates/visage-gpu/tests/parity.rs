//! The GPU renderer against the CPU reference, on Mesa's Vulkan driver in CI (lavapipe)
//! or whatever adapter the machine has: coverage, colour NMSE on the pixels both cover,
//! and frames that repeat exactly.

use std::sync::Arc;

use visage_core::inspect::{PlannedFill, plan_ids_row};
use visage_core::metrics::compare;
use visage_core::raster::{NO_TRIANGLE, RowIds, RunKind};
use visage_core::regions::default_face_regions;
use visage_core::shading::{DegreePolicy, Eval, NodeSet};
use visage_core::{Frame, Light, Mesh, Scene, Shading, ShadingMode, View, render};
use visage_gpu::{Gpu, GpuRenderer};

/// The GPU renderer; the tests need an adapter (CI installs lavapipe).
fn renderer() -> GpuRenderer {
    match Gpu::headless() {
        Ok(gpu) => {
            eprintln!("adapter: {}", gpu.describe());
            GpuRenderer::new(gpu)
        }
        Err(e) => panic!(
            "{e}: the GPU tests need an adapter (apt-get install mesa-vulkan-drivers libvulkan1)"
        ),
    }
}

fn default_face_scene(view: View) -> Scene {
    let mesh = Arc::new(visage_core::mesh::default_face::default_face());
    let (labels, _) = default_face_regions(&mesh).expect("committed labels");
    let mut scene = Scene::new(mesh);
    scene.labels = Arc::new(labels.ids().to_vec());
    scene.camera.set_view(view);
    scene
}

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
    let mode = shading.mode;
    let what = format!(
        "{name} {mode} (w {}, nodes {}, {:?}, {:?} runs{})",
        shading.interval,
        shading.nodes,
        shading.eval,
        shading.runs,
        if shading.per_light { ", per light" } else { "" }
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
    assert!(coverage >= 0.995, "{what}: coverage {coverage}");
    assert!(nmse <= 1e-6, "{what}: NMSE {nmse:e}");
    assert!(
        diffuse <= 1e-6 && specular <= 1e-6,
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
        let on_cpu = compare(&cpu, &cpu_phong);
        let on_gpu = compare(&frame, &gpu_phong);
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
            shading.mode,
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
                shading.mode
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
        Shading {
            nodes: NodeSet::Set2,
            eval: Eval::Horner,
            ..Shading::new(ShadingMode::Cubic)
        },
        Shading {
            nodes: NodeSet::Equispaced,
            interval: 32,
            runs: RunKind::Surface,
            ..Shading::new(ShadingMode::Cubic)
        },
        Shading {
            interval: 8,
            runs: RunKind::Surface,
            per_light: true,
            ..Shading::new(ShadingMode::Adaptive)
        },
    ];
    if let Ok(policy) = DegreePolicy::PAPER.with_overrides("nose=1,cheeks=3,outside=2") {
        out.push(Shading {
            policy,
            ..Shading::new(ShadingMode::Adaptive)
        });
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
        Shading {
            per_light: true,
            eval: Eval::Horner,
            ..Shading::new(ShadingMode::Cubic)
        },
    ] {
        check_shading(&mut gpu, "default face, three lights", &lit, &shading);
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
            Shading {
                runs: RunKind::Surface,
                ..Shading::new(ShadingMode::Cubic)
            },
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
            let surface = Shading {
                runs: RunKind::Surface,
                ..Shading::new(ShadingMode::Cubic)
            };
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
    let err = gpu
        .render(&scene, 64, 64, &Shading::new(ShadingMode::AdaptiveAuto))
        .expect_err("adaptive-auto is not laid out on the GPU yet");
    assert!(err.to_string().contains("adaptive-auto"), "{err}");
}
