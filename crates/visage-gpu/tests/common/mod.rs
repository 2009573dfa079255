//! What the GPU tests share: the renderer on the machine's adapter and the default face.

use std::sync::Arc;

use visage_face::regions::default_face_regions;
use visage_gpu::GpuRenderer;
use visage_render::{Scene, View};

/// The GPU renderer; the tests need an adapter (CI installs lavapipe).
pub fn renderer() -> GpuRenderer {
    match GpuRenderer::headless() {
        Ok(renderer) => {
            eprintln!("adapter: {}", renderer.gpu().describe());
            renderer
        }
        Err(e) => panic!(
            "{e}: the GPU tests need an adapter (apt-get install mesa-vulkan-drivers libvulkan1)"
        ),
    }
}

/// The embedded default face with its committed regions, seen from `view`.
pub fn default_face_scene(view: View) -> Scene {
    let mesh = Arc::new(visage_mesh::default_face::default_face());
    let (labels, _) = default_face_regions(&mesh).expect("committed labels");
    let mut scene = Scene::new(mesh);
    scene.labels = Arc::new(labels.ids().to_vec());
    scene.camera.set_view(view);
    scene
}
