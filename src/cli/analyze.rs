//! `visage analyze`: the face's anthropometric landmarks (Farkas), located on the mesh
//! or read from a file: a table, landmark files (CSV, 3D Slicer `.fcsv`, MeshLab `.pp`),
//! JSON and a picture of where each lies.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_core::anthropometry::{
    AnthroLandmarks, LandmarkFormat, LandmarkId, Status, landmark_picture, locate, read_landmarks,
    write_landmarks,
};
use visage_core::regions::segment;

use super::scene_args::SceneArgs;

/// Arguments of `visage analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// Landmarks to use instead of locating them (CSV, .fcsv or .pp by the extension);
    /// those the file lacks are located.
    #[arg(long)]
    pub landmarks: Option<PathBuf>,
    /// Write the landmarks here: CSV (mm), .fcsv (3D Slicer, mm) or .pp (MeshLab, mesh
    /// units) by the extension; may be given more than once.
    #[arg(long = "landmarks-out")]
    pub landmarks_out: Vec<PathBuf>,
    /// Write the landmarks as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the landmarks on the face (front, profile, three-quarter) into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

/// A landmark as JSON.
#[derive(Serialize)]
struct LandmarkRow {
    label: String,
    name: &'static str,
    side: Option<&'static str>,
    status: &'static str,
    mm: [f32; 3],
}

fn format_of(path: &Path) -> anyhow::Result<LandmarkFormat> {
    LandmarkFormat::of_path(path).with_context(|| {
        format!(
            "{}: a landmark file ends in .csv, .fcsv or .pp",
            path.display()
        )
    })
}

/// Runs `visage analyze`.
pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    for path in &args.landmarks_out {
        format_of(path)?;
    }
    let context = args.scene.context()?;
    let mesh = context.mesh();
    let seg = segment(&context, None).with_context(|| mesh.source.clone())?;
    let mut landmarks = locate(&context, &seg.labels, &seg.landmarks, seg.plane)
        .with_context(|| mesh.source.clone())?;
    if let Some(path) = &args.landmarks {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read {}", path.display()))?;
        let given = read_landmarks(&text, format_of(path)?, mesh.unit_mm)
            .with_context(|| path.display().to_string())?;
        landmarks.points.extend(given.points);
    }
    print!("{}", table(&mesh.source, &landmarks));
    for path in &args.landmarks_out {
        let text = write_landmarks(&landmarks, format_of(path)?, &mesh.source);
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.json {
        let rows: Vec<LandmarkRow> = landmarks
            .points
            .iter()
            .map(|(id, l)| LandmarkRow {
                label: id.label(),
                name: id.point.name(),
                side: id.side.map(|s| match s {
                    visage_core::anthropometry::Side::Left => "left",
                    visage_core::anthropometry::Side::Right => "right",
                }),
                status: status_word(l.status),
                mm: (l.position * landmarks.unit_mm).to_array(),
            })
            .collect();
        std::fs::write(path, serde_json::to_string_pretty(&rows)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.png {
        let scene = args
            .scene
            .scene_of(Arc::clone(mesh), Some(seg.labels.clone()))?;
        landmark_picture(&scene, &landmarks, 640)
            .save_with_format(path, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn status_word(status: Status) -> &'static str {
    match status {
        Status::Found => "found",
        Status::Estimated => "estimated",
        Status::Placed => "placed",
    }
}

/// The landmark table in Markdown: every Farkas landmark, located or not.
fn table(source: &str, landmarks: &AnthroLandmarks) -> String {
    let mut s = format!(
        "{source}: anthropometric landmarks (mm, the mesh's axes)\n\n| landmark | name | status | x | y | z |\n|---|---|---|---|---|---|\n"
    );
    for id in LandmarkId::all() {
        let name = match id.side {
            None => id.point.name().to_string(),
            Some(visage_core::anthropometry::Side::Left) => format!("{} (left)", id.point.name()),
            Some(visage_core::anthropometry::Side::Right) => format!("{} (right)", id.point.name()),
        };
        match (landmarks.points.get(&id), landmarks.mm(id)) {
            (Some(l), Some(p)) => {
                let _ = writeln!(
                    s,
                    "| {} | {name} | {} | {:.1} | {:.1} | {:.1} |",
                    id.label(),
                    status_word(l.status),
                    p.x,
                    p.y,
                    p.z
                );
            }
            _ => {
                let _ = writeln!(s, "| {} | {name} | not found | – | – | – |", id.label());
            }
        }
    }
    s
}
