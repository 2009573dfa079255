//! `visage` with no subcommand: until the GUI lands, render a preview and show how to
//! use the command line.

use std::path::Path;
use std::sync::Arc;

use anyhow::Context;
use visage_core::mesh::default_face::default_face;
use visage_core::{Mesh, Scene, ShadingMode, render};

const PREVIEW: &str = "visage-preview.png";

/// Renders the given mesh (or the default face) to `visage-preview.png`.
pub fn run(file: Option<&Path>) -> anyhow::Result<()> {
    let mesh = match file {
        Some(path) => Mesh::load(path)?,
        None => default_face(),
    };
    let scene = Scene::new(Arc::new(mesh));
    let r = render(&scene, 1024, 1024, ShadingMode::Phong);
    r.frame
        .save_png(Path::new(PREVIEW), false)
        .with_context(|| format!("cannot write {PREVIEW}"))?;
    println!(
        "Visage rendered {} ({} vertices, {} triangles, {:.0} mm per unit) with exact Phong to {PREVIEW}\n\
         in {:.1} ms (raster {:.1} ms, shade {:.1} ms).\n\n\
         The desktop app is not built yet; the command line works:\n  \
         visage render [--mesh FILE] --mode phong|phong-reflect|gouraud --size 1024x1024 \\\n    \
         --view front|left|right|three-quarter-left|three-quarter-right|YAW,PITCH \\\n    \
         --light X,Y,Z --shininess N --out out.png [--depth16] [--json report.json] [--repeat N]\n  \
         visage --help",
        scene.mesh.source,
        scene.mesh.vertex_count(),
        scene.mesh.triangle_count(),
        scene.mesh.unit_mm,
        r.frame_ms,
        r.raster_ms(),
        r.shade_ms(),
    );
    Ok(())
}
