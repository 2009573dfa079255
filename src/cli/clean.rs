//! `visage clean`: a raw scan made ready for analysis (islands dropped, cropped to the
//! face and neck, small holes filled, simplified), each step reported.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use visage_face::cleanup::{CleanOptions, clean};
use visage_mesh::{Mesh, export};

/// Arguments of `visage clean`.
#[derive(Debug, Args)]
pub struct CleanArgs {
    /// The scan to clean (OBJ, glTF, GLB, PLY, STL).
    pub mesh: PathBuf,
    /// Where to write the cleaned mesh (.obj, .gltf, .glb, .ply or .stl).
    #[arg(long)]
    pub out: PathBuf,
    /// Drop components with fewer triangles than this percentage of the largest's.
    #[arg(long, default_value_t = 5.0)]
    pub islands_percent: f32,
    /// Keep every component.
    #[arg(long)]
    pub keep_islands: bool,
    /// Do not crop to the face and neck.
    #[arg(long)]
    pub no_crop: bool,
    /// Fill holes whose rim is at most this long, mm (0: fill none).
    #[arg(long, default_value_t = 40.0)]
    pub holes_mm: f32,
    /// Simplify to about this many triangles (meshoptimizer).
    #[arg(long)]
    pub triangles: Option<usize>,
}

/// Runs `visage clean`.
pub fn run(args: &CleanArgs) -> anyhow::Result<()> {
    if !(args.islands_percent.is_finite() && (0.0..=100.0).contains(&args.islands_percent)) {
        bail!(
            "--islands-percent must be between 0 and 100, got {}",
            args.islands_percent
        );
    }
    if !(args.holes_mm.is_finite() && args.holes_mm >= 0.0) {
        bail!(
            "--holes-mm must be a length of 0 mm or more, got {}",
            args.holes_mm
        );
    }
    if args.triangles == Some(0) {
        bail!("--triangles must be at least 1");
    }
    let ext = args
        .out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if !["obj", "gltf", "glb", "ply", "stl"].contains(&ext.as_str()) {
        bail!(
            "{}: meshes are exported as .obj, .gltf, .glb, .ply or .stl",
            args.out.display()
        );
    }
    let mesh = Mesh::load(&args.mesh)?;
    let options = CleanOptions {
        min_island_share: (!args.keep_islands).then_some(args.islands_percent / 100.0),
        crop_to_face: !args.no_crop,
        max_hole_mm: (args.holes_mm > 0.0).then_some(args.holes_mm),
        target_triangles: args.triangles,
    };
    let started = Instant::now();
    let (cleaned, reports) = clean(&mesh, &options, |_| {})
        .with_context(|| format!("cleaning {}", args.mesh.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    export::save(&cleaned, &args.out)
        .with_context(|| format!("cannot write {}", args.out.display()))?;
    println!(
        "{}: {} vertices, {} triangles\n",
        args.mesh.display(),
        mesh.vertex_count(),
        mesh.triangle_count()
    );
    println!("| step | vertices | triangles | what it did |\n|---|---|---|---|");
    for r in &reports {
        println!(
            "| {} | {} → {} | {} → {} | {} |",
            r.step, r.before.0, r.after.0, r.before.1, r.after.1, r.summary
        );
    }
    println!(
        "\n{}: {} vertices, {} triangles ({seconds:.2} s)",
        args.out.display(),
        cleaned.vertex_count(),
        cleaned.triangle_count()
    );
    Ok(())
}
