//! `visage subdivide`: Loop-subdivide a mesh (the embedded default face without
//! --mesh) and export it, e.g. to make a face as dense as a clinical scan.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;
use visage_mesh::export;
use visage_mesh::subdivide::loop_subdivide;

/// Arguments of `visage subdivide`.
#[derive(Debug, Args)]
pub struct SubdivideArgs {
    /// Mesh to subdivide (OBJ, glTF, GLB, PLY, STL); the embedded default face without it.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Subdivision steps, each ×4 triangles (1–5).
    #[arg(long, default_value_t = 1)]
    pub steps: u32,
    /// Output mesh (.obj, .gltf, .glb, .ply or .stl).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `visage subdivide`.
pub fn run(args: &SubdivideArgs) -> anyhow::Result<()> {
    if !(1..=5).contains(&args.steps) {
        bail!("--steps must be between 1 and 5, got {}", args.steps);
    }
    let mut mesh = match &args.mesh {
        Some(path) => Mesh::load(path)?,
        None => default_face(),
    };
    let t0 = Instant::now();
    for _ in 0..args.steps {
        mesh = loop_subdivide(&mesh);
    }
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    export::save(&mesh, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!(
        "{}: {} vertices, {} triangles ({} steps, {ms:.0} ms)",
        args.out.display(),
        mesh.vertex_count(),
        mesh.triangle_count(),
        args.steps
    );
    Ok(())
}
