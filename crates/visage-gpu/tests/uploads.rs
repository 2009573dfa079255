//! Edits reach the GPU incrementally: a brush dab on the default face rewrites only the
//! vertices it moved, and the frame drawn from those buffers is the frame drawn from a
//! fresh upload of the edited mesh.

use std::sync::Arc;

use glam::Vec3;
use visage_face::regions::{MeshContext, default_face_regions, symmetry_plane};
use visage_face::sculpt::{Brush, Sculpt, Tool};
use visage_gpu::GpuRenderer;
use visage_render::{Scene, Shading, ShadingMode};

fn renderer() -> GpuRenderer {
    match GpuRenderer::headless() {
        Ok(renderer) => renderer,
        Err(e) => panic!(
            "{e}: the GPU tests need an adapter (apt-get install mesa-vulkan-drivers libvulkan1)"
        ),
    }
}

#[test]
fn a_dab_uploads_only_the_vertices_it_moved_and_draws_what_a_fresh_upload_draws() {
    let mesh = Arc::new(visage_mesh::default_face::default_face());
    let (labels, landmarks) = default_face_regions(&mesh).expect("committed labels");
    let context = MeshContext::new(Arc::clone(&mesh));
    let plane = symmetry_plane(&context, &labels);
    let mut scene = Scene::new(Arc::clone(&mesh));
    scene.labels = Arc::new(labels.ids().to_vec());
    let mut sculpt = Sculpt::new(context, labels, landmarks, plane);
    let shading = Shading::new(ShadingMode::Adaptive);
    let mut gpu = renderer();
    gpu.render(&scene, 256, 256, &shading).expect("GPU frame");
    let first = gpu.last_upload().expect("the first mesh is uploaded");
    assert!(first.whole);
    assert_eq!(first.vertices, mesh.vertex_count());

    // A dab on the nose tip, the edited mesh as the app builds it.
    let nose = sculpt
        .current_mm()
        .iter()
        .copied()
        .fold(Vec3::splat(f32::MIN), |a, p| if p.z > a.z { p } else { a });
    let brush = Brush {
        radius_mm: 8.0,
        strength: 0.5,
        ..Brush::new(Tool::Inflate)
    };
    // The first edit also swaps the file's normals for the sculpt's recomputed ones
    // where they differ; the second is a dab alone.
    sculpt.dab(&brush, nose, Vec3::ZERO);
    scene.mesh = Arc::new(sculpt.edited_mesh());
    let first_edit = gpu.upload(&scene).expect("an upload");
    assert!(!first_edit.whole, "{first_edit:?}");
    let before = Arc::clone(&scene.mesh);
    sculpt.dab(&brush, nose + Vec3::new(3.0, 0.0, 0.0), Vec3::ZERO);
    let edited = Arc::new(sculpt.edited_mesh());
    let moved = (0..mesh.vertex_count())
        .filter(|&v| {
            edited.positions[v] != before.positions[v] || edited.normals[v] != before.normals[v]
        })
        .count();
    assert!(
        moved > 10 && moved < mesh.vertex_count() / 4,
        "{moved} vertices moved"
    );
    scene.mesh = Arc::clone(&edited);
    let upload = gpu.upload(&scene).expect("an upload");
    eprintln!("dab: {moved} vertices changed; upload {upload:?}");
    assert!(
        !upload.whole,
        "an edit of the same surface is not a new mesh"
    );
    assert!(upload.vertices >= moved, "{} < {moved}", upload.vertices);
    // Merged stretches take in a few unchanged neighbours, never the whole mesh.
    assert!(upload.vertices < mesh.vertex_count() / 2, "{upload:?}");
    assert!(
        upload.bytes < (mesh.vertex_count() * 28 / 2) as u64,
        "{upload:?}"
    );
    let incremental = gpu
        .render(&scene, 256, 256, &shading)
        .expect("GPU frame")
        .frame;
    let mut fresh = renderer();
    let from_scratch = fresh
        .render(&scene, 256, 256, &shading)
        .expect("GPU frame")
        .frame;
    assert!(
        incremental == from_scratch,
        "the edited buffers draw another frame"
    );
    // Nothing changed: nothing is written.
    let again = gpu.upload(&scene).expect("an upload");
    assert_eq!((again.vertices, again.writes, again.whole), (0, 0, false));
    // Repainted labels are written too; another mesh is uploaded whole.
    let mut repainted = scene.labels.to_vec();
    repainted[..100].iter_mut().for_each(|l| *l = (*l + 1) % 8);
    scene.labels = Arc::new(repainted);
    let labels_only = gpu.upload(&scene).expect("an upload");
    assert!(
        !labels_only.whole && labels_only.vertices >= 1,
        "{labels_only:?}"
    );
    scene.mesh = Arc::new(visage_mesh::shapes::icosphere(1.0, 3));
    scene.labels = Arc::new(vec![0; scene.mesh.vertex_count()]);
    assert!(gpu.upload(&scene).expect("an upload").whole);
}
