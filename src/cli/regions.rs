//! `visage regions`: segment a face into the seven regions, write the label file and
//! an overlay picture, print each region's size and curvature.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use visage_face::regions::{
    LabelFile, Landmarks, Region, mean_curvature, overlay, region_stats, segment,
};
use visage_render::shading::DegreePolicy;

use super::scene_args::SceneArgs;

/// Arguments of `visage regions`.
#[derive(Debug, Args)]
pub struct RegionsArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Landmarks to segment from (JSON `{name: [x, y, z]}` in model coordinates, or a
    /// label file): adjusted landmarks re-segment the face.
    #[arg(long)]
    pub landmarks: Option<PathBuf>,
    /// Write the label file here (`*.regions.json`).
    #[arg(long)]
    pub out: PathBuf,
    /// Write the overlay picture (front and profile, tinted by region) here.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

fn read_landmarks(path: &std::path::Path) -> anyhow::Result<Landmarks> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    Landmarks::from_json(&text).with_context(|| path.display().to_string())
}

/// Runs `visage regions`.
pub fn run(args: &RegionsArgs) -> anyhow::Result<()> {
    // One topology and index for the segmentation and the statistics.
    let context = args.scene.context()?;
    let mesh = context.mesh();
    let given = args.landmarks.as_deref().map(read_landmarks).transpose()?;
    let seg = segment(&context, given.as_ref()).with_context(|| mesh.source.clone())?;
    super::warn_of_fit_doubts(&context);
    LabelFile::new(mesh, &seg.labels, &seg.landmarks).save(&args.out)?;
    let topology = context.topology();
    let curvature = mean_curvature(mesh, topology);
    let stats = region_stats(mesh, topology, &seg.labels, &curvature);
    print!("{}", stats_table(&mesh.source, &stats));
    if let Some(path) = &args.png {
        let scene = args
            .scene
            .scene_of(Arc::clone(mesh), Some(seg.labels.clone()))?;
        overlay(&scene, &seg.labels, &seg.landmarks, 512)
            .save_with_format(path, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// The per-region table, and whether the paper's degree-2 regions are the flattest.
pub fn stats_table(source: &str, stats: &[visage_face::regions::RegionStats]) -> String {
    let mut s = format!(
        "{source}\n\n| id | region | vertices | area cm² | mean H 1/m | p95 H 1/m | max H 1/m | paper's degree |\n|---|---|---|---|---|---|---|---|\n"
    );
    let policy = DegreePolicy::PAPER;
    for r in stats {
        let degree = policy.degree(r.region.id()).key();
        let _ = writeln!(
            s,
            "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {degree} |",
            r.region.id(),
            r.region.name(),
            r.vertices,
            r.area_cm2,
            r.mean_curvature_per_m,
            r.p95_curvature_per_m,
            r.max_curvature_per_m
        );
    }
    let face: Vec<_> = stats
        .iter()
        .filter(|r| r.region != Region::Outside && r.vertices > 0)
        .collect();
    let flat = |r: &visage_face::regions::RegionStats| {
        matches!(
            r.region,
            Region::Forehead | Region::Cheeks | Region::JawTemples
        )
    };
    let max_flat = face
        .iter()
        .filter(|r| flat(r))
        .map(|r| r.mean_curvature_per_m)
        .fold(0.0, f64::max);
    let min_curved = face
        .iter()
        .filter(|r| !flat(r))
        .map(|r| r.mean_curvature_per_m)
        .fold(f64::INFINITY, f64::min);
    let _ = writeln!(
        s,
        "\nthe paper's rule (degree 2 in regions 2, 4, 7) {} here: the flattest of the others has mean H {:.1} 1/m, the most curved of 2/4/7 {:.1} 1/m",
        if max_flat < min_curved {
            "matches the measured curvature"
        } else {
            "does not match the measured curvature"
        },
        min_curved,
        max_flat
    );
    s
}
