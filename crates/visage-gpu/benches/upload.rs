//! What an edit costs the GPU renderer: a brush dab's vertices written to the GPU
//! (`GpuRenderer::upload`, waiting until the GPU has them), and the whole edit (dab,
//! edited mesh, upload), on the 164k-vertex sphere and the Lee Perry-Smith scan when
//! `../shared/assets` has it; beside them the whole mesh uploaded anew.

use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use visage_face::regions::{Labels, Landmarks, MeshContext, SymmetryPlane};
use visage_face::sculpt::{Brush, Sculpt, Tool};
use visage_gpu::GpuRenderer;
use visage_mesh::Mesh;
use visage_mesh::shapes::icosphere;
use visage_render::Scene;

/// A sculpt of `mesh` with every vertex in one region, and the point a dab hits.
fn sculpt_of(mesh: Mesh) -> (Sculpt, Vec3) {
    let mesh = Arc::new(mesh);
    let n = mesh.vertex_count();
    let labels = Labels::new(vec![4; n], n).expect("labels");
    let plane = SymmetryPlane {
        normal: Vec3::X,
        offset: 0.0,
    };
    let sculpt = Sculpt::new(MeshContext::new(mesh), labels, Landmarks::default(), plane);
    // The vertex furthest along +z: the nose of a face, the pole of the sphere.
    let top = sculpt
        .current_mm()
        .iter()
        .copied()
        .fold(Vec3::splat(f32::MIN), |a, p| if p.z > a.z { p } else { a });
    (sculpt, top)
}

fn bench_mesh(c: &mut Criterion, gpu: &mut GpuRenderer, name: &str, mesh: Mesh) {
    let (mut sculpt, top) = sculpt_of(mesh);
    let brush = Brush {
        radius_mm: 10.0,
        strength: 0.01,
        ..Brush::new(Tool::Inflate)
    };
    let mut scene = Scene::new(Arc::new(sculpt.edited_mesh()));
    scene.labels = Arc::new(vec![4; scene.mesh.vertex_count()]);
    // Two edits a dab apart, uploaded in turn: the upload of one dab's changes.
    let first = Arc::clone(&scene.mesh);
    sculpt.dab(&brush, top, Vec3::ZERO);
    let second = Arc::new(sculpt.edited_mesh());
    let mut group = c.benchmark_group(format!("edit-upload/{name}"));
    group.measurement_time(Duration::from_secs(4));
    let mut flip = false;
    group.bench_function("dab-upload", |b| {
        b.iter(|| {
            flip = !flip;
            scene.mesh = Arc::clone(if flip { &second } else { &first });
            gpu.upload(&scene).expect("upload")
        })
    });
    group.bench_function("dab-edit-and-upload", |b| {
        b.iter(|| {
            sculpt.dab(&brush, top, Vec3::ZERO);
            scene.mesh = Arc::new(sculpt.edited_mesh());
            gpu.upload(&scene).expect("upload")
        })
    });
    group.sample_size(10);
    group.bench_function("whole-mesh-upload", |b| {
        b.iter(|| {
            // A copy is another surface: uploaded whole.
            let mut copy = (*scene.mesh).clone();
            copy.triangles = copy.triangles.iter().copied().collect();
            scene.mesh = Arc::new(copy);
            gpu.upload(&scene).expect("upload")
        })
    });
    group.finish();
}

fn uploads(c: &mut Criterion) {
    let mut gpu = match GpuRenderer::headless() {
        Ok(renderer) => renderer,
        Err(e) => {
            eprintln!("{e}: no GPU upload benchmarks");
            return;
        }
    };
    eprintln!("adapter: {}", gpu.gpu().describe());
    let mut sphere = icosphere(1.0, 7);
    sphere.unit_mm = 100.0;
    bench_mesh(c, &mut gpu, "sphere-164k", sphere);
    let scan = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/scans/leeperrysmith/LeePerrySmith.obj");
    match Mesh::load(&scan) {
        Ok(mesh) => bench_mesh(c, &mut gpu, "lee-perry-smith", mesh),
        Err(e) => eprintln!("{e}: the scan's upload is not measured"),
    }
}

criterion_group!(benches, uploads);
criterion_main!(benches);
