//! The GPU renderer against the CPU reference, on Mesa's Vulkan driver in CI (lavapipe)
//! or whatever adapter the machine has: coverage, colour NMSE on the pixels both cover,
//! and frames that repeat exactly.

use std::sync::Arc;

use visage_core::raster::NO_TRIANGLE;
use visage_core::regions::default_face_regions;
use visage_core::{Frame, Mesh, Scene, Shading, ShadingMode, View, render};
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
    let shading = Shading {
        record_intensities: true,
        ..Shading::new(mode)
    };
    let cpu = render(scene, 512, 512, shading.clone()).frame;
    let frame = gpu
        .render(scene, 512, 512, &shading)
        .expect("GPU frame")
        .frame;
    let (coverage, same_triangle, nmse) = agreement(&frame, &cpu);
    let diffuse = plane_nmse(&frame.diffuse, &cpu.diffuse, &frame, &cpu);
    let specular = plane_nmse(&frame.specular, &cpu.specular, &frame, &cpu);
    eprintln!(
        "{name} {mode}: coverage agrees on {:.4} %, same triangle on {:.4} %, NMSE {nmse:.3e} (diffuse {diffuse:.3e}, specular {specular:.3e})",
        100.0 * coverage,
        100.0 * same_triangle
    );
    assert!(coverage >= 0.995, "{name} {mode}: coverage {coverage}");
    assert!(nmse <= 1e-6, "{name} {mode}: NMSE {nmse:e}");
    assert!(
        diffuse <= 1e-6 && specular <= 1e-6,
        "{name} {mode}: intensity NMSE {diffuse:e}, {specular:e}"
    );
    let again = gpu
        .render(scene, 512, 512, &shading)
        .expect("GPU frame")
        .frame;
    assert!(
        again == frame,
        "{name} {mode}: a repeated GPU frame differs"
    );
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
