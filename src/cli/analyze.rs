//! `visage analyze`: the face's anthropometric landmarks (Farkas), located on the mesh
//! or read from a file, and the standard measurements against their normal bands;
//! before and after the edits of a session. Tables, landmark files (CSV, 3D Slicer
//! `.fcsv`, MeshLab `.pp`), JSON, CSV, a picture of where each landmark lies, and the
//! clinical PDF report.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::Context;
use clap::Args;
use serde::Serialize;
use visage_core::anthropometry::{
    AnthroLandmarks, Change, LandmarkFormat, LandmarkId, compare_measurements, landmark_picture,
    locate, read_landmarks, write_landmarks,
};
use visage_core::mesh::Mesh;
use visage_core::regions::segment;
use visage_core::report::{ReportSource, report_pdf, today_utc};
use visage_core::sculpt::Sculpt;
use visage_core::session::Session;

use super::scene_args::SceneArgs;

/// Arguments of `visage analyze`.
#[derive(Debug, Args)]
pub struct AnalyzeArgs {
    #[command(flatten)]
    pub scene: SceneArgs,
    /// A session (`*.visage.json`): measure its mesh before and after its edits.
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// Landmarks to use instead of locating them (CSV, .fcsv or .pp by the extension);
    /// those the file lacks are located.
    #[arg(long)]
    pub landmarks: Option<PathBuf>,
    /// Write the landmarks here: CSV (mm), .fcsv (3D Slicer, mm) or .pp (MeshLab, mesh
    /// units) by the extension; may be given more than once.
    #[arg(long = "landmarks-out")]
    pub landmarks_out: Vec<PathBuf>,
    /// Write the landmarks and measurements as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the measurements as CSV here.
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Also measure the face's asymmetry against its mirror image registered by ICP:
    /// RMS, 95th percentile and peak, overall and per region.
    #[arg(long)]
    pub asymmetry: bool,
    /// Draw the landmarks on the face (front, profile, three-quarter) into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Write the clinical report here as PDF: the face before and after (front,
    /// profile, three-quarter), the displacement and asymmetry maps, the measurements
    /// against their bands and the volume change per region.
    #[arg(long)]
    pub pdf: Option<PathBuf>,
}

/// The report's pictures, pixels square: sharp at the printed size (about 190 dpi),
/// and a report in a few seconds.
const REPORT_PICTURE_PX: u32 = 480;

/// A measurement as JSON and CSV.
#[derive(Serialize)]
struct MeasurementRow {
    key: &'static str,
    name: &'static str,
    unit: &'static str,
    before: Option<f64>,
    after: Option<f64>,
    change: Option<f64>,
    band_low: f64,
    band_high: f64,
    before_in_band: Option<bool>,
    after_in_band: Option<bool>,
    source: &'static str,
}

impl MeasurementRow {
    fn of(c: &Change) -> MeasurementRow {
        let (lo, hi, source) = c.measure.band();
        let inside = |v: Option<f64>| v.map(|v| (lo..=hi).contains(&v));
        MeasurementRow {
            key: c.measure.key(),
            name: c.measure.name(),
            unit: c.measure.quantity().unit(),
            before: c.before,
            after: c.after,
            change: c.delta(),
            band_low: lo,
            band_high: hi,
            before_in_band: inside(c.before),
            after_in_band: inside(c.after),
            source,
        }
    }
}

/// Everything `visage analyze --json` writes.
#[derive(Serialize)]
struct Report {
    mesh: String,
    landmarks: Vec<LandmarkRow>,
    measurements: Vec<MeasurementRow>,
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

/// The face to analyse: the original face and its edit (none without a session), and
/// whether a session edits it.
fn face(args: &AnalyzeArgs) -> anyhow::Result<(Sculpt, bool)> {
    let Some(path) = &args.session else {
        let context = args.scene.context()?;
        let seg = segment(&context, None).with_context(|| context.mesh().source.clone())?;
        return Ok((
            Sculpt::new(context, seg.labels, seg.landmarks, seg.plane),
            false,
        ));
    };
    let session = Session::load(path)?;
    let mesh = match &session.mesh_path {
        Some(mesh) => Mesh::load(Path::new(mesh))?,
        None => visage_core::mesh::default_face::default_face(),
    };
    Ok((session.restore(path, Arc::new(mesh))?, true))
}

/// Runs `visage analyze`.
pub fn run(args: &AnalyzeArgs) -> anyhow::Result<()> {
    for path in &args.landmarks_out {
        format_of(path)?;
    }
    let (sculpt, from_session) = face(args)?;
    let context = Arc::clone(sculpt.context());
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
    let edited = from_session.then(|| sculpt.edited_mesh());
    let after = edited.as_ref().map(|m| landmarks.on_mesh(m));
    let changes = compare_measurements(&landmarks, after.as_ref().unwrap_or(&landmarks), seg.plane);
    print!("{}", table(&mesh.source, &landmarks));
    print!("{}", measurement_table(&changes, after.is_some()));
    if args.asymmetry {
        let a = visage_core::anthropometry::asymmetry(&context, &seg.labels, seg.plane);
        print!("{}", asymmetry_table(&a));
    }
    for path in &args.landmarks_out {
        let text = write_landmarks(&landmarks, format_of(path)?, &mesh.source);
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
    }
    let rows: Vec<MeasurementRow> = changes.iter().map(MeasurementRow::of).collect();
    if let Some(path) = &args.csv {
        write_csv(path, &rows)?;
    }
    if let Some(path) = &args.json {
        let landmark_rows = landmarks
            .points
            .iter()
            .map(|(id, l)| LandmarkRow {
                label: id.label(),
                name: id.point.name(),
                side: id.side.map(|s| s.word()),
                status: l.status.word(),
                mm: (l.position * landmarks.unit_mm).to_array(),
            })
            .collect();
        let report = Report {
            mesh: mesh.source.clone(),
            landmarks: landmark_rows,
            measurements: rows,
        };
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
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
    if let Some(path) = &args.pdf {
        let source = ReportSource {
            scene: args.scene.scene_of(Arc::clone(mesh), None)?,
            sculpt,
            landmarks: Some(landmarks),
            mesh_name: mesh.source.clone(),
            date: today_utc(),
        };
        let pdf = report_pdf(&source, REPORT_PICTURE_PX)?;
        std::fs::write(path, pdf).with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn write_csv(path: &Path, rows: &[MeasurementRow]) -> anyhow::Result<()> {
    let cell = |v: Option<f64>| v.map_or(String::new(), |v| format!("{v}"));
    let flag = |v: Option<bool>| v.map_or(String::new(), |v| v.to_string());
    let mut s = String::from(
        "key,name,unit,before,after,change,band_low,band_high,before_in_band,after_in_band,source\n",
    );
    for r in rows {
        let _ = writeln!(
            s,
            "{},\"{}\",{},{},{},{},{},{},{},{},\"{}\"",
            r.key,
            r.name,
            r.unit,
            cell(r.before),
            cell(r.after),
            cell(r.change),
            r.band_low,
            r.band_high,
            flag(r.before_in_band),
            flag(r.after_in_band),
            r.source
        );
    }
    std::fs::write(path, s).with_context(|| format!("cannot write {}", path.display()))
}

/// The asymmetry table in Markdown.
fn asymmetry_table(a: &visage_core::anthropometry::Asymmetry) -> String {
    let r = &a.registration;
    let mut s = format!(
        "\nAsymmetry against the mirror image (ICP: {} iterations, RMS {:.3} mm{})\n\nOverall: RMS {:.2} mm, 95th percentile {:.2} mm\n\n| region | RMS mm | p95 mm | peak mm |\n|---|---|---|---|\n",
        r.iterations,
        r.rms_mm,
        if r.converged {
            ""
        } else {
            ", not converged: read with care"
        },
        a.rms_mm,
        a.p95_mm
    );
    for (region, v) in &a.regions {
        let _ = writeln!(
            s,
            "| {} | {:.2} | {:.2} | {:+.2} |",
            region.name(),
            v.rms_mm,
            v.p95_mm,
            v.peak_mm
        );
    }
    s
}

/// The measurement table in Markdown: before and after an edit, or the face alone.
fn measurement_table(changes: &[Change], edited: bool) -> String {
    let value = |v: Option<f64>, unit: &str| {
        let digits = if unit.is_empty() { 3 } else { 1 };
        v.map_or("–".to_string(), |v| format!("{v:.digits$}{unit}"))
    };
    let mark = |inside: Option<bool>| match inside {
        Some(true) => "in band",
        Some(false) => "OUT",
        None => "–",
    };
    let mut s = String::from("\nMeasurements (profile ones in the mid-sagittal plane)\n\n");
    if edited {
        s.push_str("| measurement | before | after | change | normal band | before | after | source |\n|---|---|---|---|---|---|---|---|\n");
    } else {
        s.push_str("| measurement | value | normal band | | source |\n|---|---|---|---|---|\n");
    }
    for c in changes {
        let (lo, hi, source) = c.measure.band();
        let unit = c.measure.quantity().unit();
        let inside = |v: Option<f64>| v.map(|v| (lo..=hi).contains(&v));
        let band = format!("{lo} to {hi}{unit}");
        if edited {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {band} | {} | {} | {source} |",
                c.measure.name(),
                value(c.before, unit),
                value(c.after, unit),
                value(c.delta(), unit),
                mark(inside(c.before)),
                mark(inside(c.after)),
            );
        } else {
            let _ = writeln!(
                s,
                "| {} | {} | {band} | {} | {source} |",
                c.measure.name(),
                value(c.before, unit),
                mark(inside(c.before)),
            );
        }
    }
    s
}

/// The landmark table in Markdown: every Farkas landmark, located or not.
fn table(source: &str, landmarks: &AnthroLandmarks) -> String {
    let mut s = format!(
        "{source}: anthropometric landmarks (mm, the mesh's axes)\n\n| landmark | name | status | x | y | z |\n|---|---|---|---|---|---|\n"
    );
    for id in LandmarkId::all() {
        let name = match id.side {
            None => id.point.name().to_string(),
            Some(side) => format!("{} ({})", id.point.name(), side.word()),
        };
        match (landmarks.points.get(&id), landmarks.mm(id)) {
            (Some(l), Some(p)) => {
                let _ = writeln!(
                    s,
                    "| {} | {name} | {} | {:.1} | {:.1} | {:.1} |",
                    id.label(),
                    l.status.word(),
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
