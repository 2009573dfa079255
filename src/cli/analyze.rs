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
use visage_face::anthropometry::{
    AnthroLandmarks, Asymmetry, Change, LandmarkFormat, LandmarkId, PairedDifference, asymmetry,
    compare_measurements, landmark_picture, locate, paired_differences, profile_measures_picture,
    read_landmarks, write_landmarks,
};
use visage_face::regions::{MeshContext, segment};
use visage_face::sculpt::Sculpt;
use visage_face::session::Session;
use visage_mesh::Mesh;
use visage_report::{REPORT_PICTURE_PX, ReportSource, report_pdf, today_utc};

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
    /// Draw the profile measurements' construction on the face's left profile into this
    /// PNG (a panel per angle, green in band, red out), the face as edited with a
    /// session.
    #[arg(long)]
    pub profile_png: Option<PathBuf>,
    /// Write the clinical report here as PDF: the face before and after (front,
    /// profile, three-quarter), the displacement and asymmetry maps, the measurements
    /// against their bands and the volume change per region.
    #[arg(long)]
    pub pdf: Option<PathBuf>,
}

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
    /// With `--asymmetry`.
    #[serde(skip_serializing_if = "Option::is_none")]
    asymmetry: Option<AsymmetryJson>,
}

/// The asymmetry before and after an edit, and the paired landmarks' differences.
struct AsymmetryReport {
    before: Asymmetry,
    after: Option<Asymmetry>,
    paired_before: Vec<PairedDifference>,
    paired_after: Option<Vec<PairedDifference>>,
}

/// [`AsymmetryReport`] as JSON.
#[derive(Serialize)]
struct AsymmetryJson {
    before: AsymmetryRow,
    after: Option<AsymmetryRow>,
    paired_before: Vec<PairedRow>,
    paired_after: Option<Vec<PairedRow>>,
}

impl AsymmetryJson {
    fn of(a: &AsymmetryReport) -> AsymmetryJson {
        let pairs = |p: &[PairedDifference]| p.iter().map(PairedRow::of).collect();
        AsymmetryJson {
            before: AsymmetryRow::of(&a.before),
            after: a.after.as_ref().map(AsymmetryRow::of),
            paired_before: pairs(&a.paired_before),
            paired_after: a.paired_after.as_deref().map(pairs),
        }
    }
}

/// One face's asymmetry as JSON.
#[derive(Serialize)]
struct AsymmetryRow {
    rms_mm: f32,
    p95_mm: f32,
    icp_iterations: u32,
    icp_rms_mm: f32,
    icp_converged: bool,
    regions: Vec<RegionAsymmetryRow>,
}

impl AsymmetryRow {
    fn of(a: &Asymmetry) -> AsymmetryRow {
        AsymmetryRow {
            rms_mm: a.rms_mm,
            p95_mm: a.p95_mm,
            icp_iterations: a.registration.iterations,
            icp_rms_mm: a.registration.rms_mm,
            icp_converged: a.registration.converged,
            regions: a
                .regions
                .iter()
                .map(|(r, v)| RegionAsymmetryRow {
                    region: r.key(),
                    rms_mm: v.rms_mm,
                    p95_mm: v.p95_mm,
                    peak_mm: v.peak_mm,
                })
                .collect(),
        }
    }
}

/// One region's asymmetry as JSON.
#[derive(Serialize)]
struct RegionAsymmetryRow {
    region: &'static str,
    rms_mm: f32,
    p95_mm: f32,
    peak_mm: f32,
}

/// One pair's differences as JSON (left minus mirrored right, face frame).
#[derive(Serialize)]
struct PairedRow {
    pair: &'static str,
    name: &'static str,
    lateral_mm: f32,
    vertical_mm: f32,
    forward_mm: f32,
    distance_mm: f32,
    estimated: bool,
}

impl PairedRow {
    fn of(d: &PairedDifference) -> PairedRow {
        PairedRow {
            pair: d.point.abbreviation(),
            name: d.point.name(),
            lateral_mm: d.lateral_mm,
            vertical_mm: d.vertical_mm,
            forward_mm: d.forward_mm,
            distance_mm: d.distance_mm,
            estimated: d.estimated,
        }
    }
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

/// The landmarks of a landmark file (CSV, .fcsv or .pp by its extension) on a mesh of
/// `unit_mm` millimetres per unit, marked placed; errors name the file.
pub(super) fn read_landmark_file(path: &Path, unit_mm: f32) -> anyhow::Result<AnthroLandmarks> {
    let format = format_of(path)?;
    let text =
        std::fs::read_to_string(path).with_context(|| format!("cannot read {}", path.display()))?;
    read_landmarks(&text, format, unit_mm).with_context(|| path.display().to_string())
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
        None => visage_mesh::default_face::default_face(),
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
    let (labels, plane) = (sculpt.labels().clone(), sculpt.plane);
    let located = locate(&context).with_context(|| mesh.source.clone())?;
    super::warn_of_fit_doubts(&context);
    // A session's hand-placed landmarks over the located ones, then a file's over both.
    let mut landmarks = sculpt.placements().over(&located);
    if let Some(path) = &args.landmarks {
        landmarks
            .points
            .extend(read_landmark_file(path, mesh.unit_mm)?.points);
    }
    let edited = from_session.then(|| sculpt.edited_mesh());
    let after = edited.as_ref().map(|m| landmarks.on_mesh(mesh, m));
    let changes = compare_measurements(&landmarks, after.as_ref().unwrap_or(&landmarks), plane);
    print!("{}", table(&mesh.source, &landmarks));
    print!("{}", measurement_table(&changes, after.is_some()));
    let asymmetry = args.asymmetry.then(|| AsymmetryReport {
        before: asymmetry(&context, &labels, plane),
        after: edited
            .as_ref()
            .map(|m| asymmetry(&MeshContext::new(Arc::new(m.clone())), &labels, plane)),
        paired_before: paired_differences(&landmarks, plane),
        paired_after: after.as_ref().map(|l| paired_differences(l, plane)),
    });
    if let Some(a) = &asymmetry {
        print!("{}", asymmetry_table(&a.before, a.after.as_ref()));
        print!(
            "{}",
            paired_table(&a.paired_before, a.paired_after.as_deref())
        );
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
            asymmetry: asymmetry.as_ref().map(AsymmetryJson::of),
        };
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.png {
        let scene = args
            .scene
            .scene_of(Arc::clone(mesh), Some(labels.clone()))?;
        landmark_picture(&scene, &landmarks, 640)
            .save_with_format(path, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.profile_png {
        let (face, shown) = match (&edited, &after) {
            (Some(m), Some(l)) => (Arc::new(m.clone()), l),
            _ => (Arc::clone(mesh), &landmarks),
        };
        let scene = args.scene.scene_of(face, Some(labels.clone()))?;
        profile_measures_picture(&scene, shown, plane, 480)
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
fn asymmetry_table(before: &Asymmetry, after: Option<&Asymmetry>) -> String {
    let icp = |a: &Asymmetry| {
        let r = &a.registration;
        format!(
            "ICP: {} iterations, RMS {:.3} mm{}",
            r.iterations,
            r.rms_mm,
            if r.converged {
                ""
            } else {
                ", not converged: read with care"
            }
        )
    };
    let mut s = String::from("\nAsymmetry against the mirror image\n\n");
    let _ = writeln!(
        s,
        "Before: RMS {:.2} mm, 95th percentile {:.2} mm ({})",
        before.rms_mm,
        before.p95_mm,
        icp(before)
    );
    if let Some(after) = after {
        let _ = writeln!(
            s,
            "After:  RMS {:.2} mm, 95th percentile {:.2} mm ({})",
            after.rms_mm,
            after.p95_mm,
            icp(after)
        );
        s.push_str("\n| region | RMS mm before | after | p95 mm before | after | peak mm before | after |\n|---|---|---|---|---|---|---|\n");
    } else {
        s.push_str("\n| region | RMS mm | p95 mm | peak mm |\n|---|---|---|---|\n");
    }
    for (region, v) in &before.regions {
        let edited = after.and_then(|a| a.regions.iter().find(|(r, _)| r == region));
        let _ = match edited {
            Some((_, w)) => writeln!(
                s,
                "| {} | {:.2} | {:.2} | {:.2} | {:.2} | {:+.2} | {:+.2} |",
                region.name(),
                v.rms_mm,
                w.rms_mm,
                v.p95_mm,
                w.p95_mm,
                v.peak_mm,
                w.peak_mm
            ),
            None => writeln!(
                s,
                "| {} | {:.2} | {:.2} | {:+.2} |",
                region.name(),
                v.rms_mm,
                v.p95_mm,
                v.peak_mm
            ),
        };
    }
    s
}

/// The paired landmarks' differences per axis (left minus mirrored right), before and
/// after an edit.
fn paired_table(before: &[PairedDifference], after: Option<&[PairedDifference]>) -> String {
    let mut s = String::from(
        "\nPaired landmarks, left minus right mirrored (mm; lateral: farther from the midline, vertical: higher, forward: more forward)\n\n",
    );
    let cells = |d: &PairedDifference| {
        format!(
            "{:+.2} | {:+.2} | {:+.2} | {:.2}",
            d.lateral_mm, d.vertical_mm, d.forward_mm, d.distance_mm
        )
    };
    if after.is_some() {
        s.push_str("| pair | lateral | vertical | forward | distance | after: lateral | vertical | forward | distance |\n|---|---|---|---|---|---|---|---|---|\n");
    } else {
        s.push_str("| pair | lateral | vertical | forward | distance |\n|---|---|---|---|---|\n");
    }
    for d in before {
        let name = format!(
            "{} ({}){}",
            d.point.name(),
            d.point.abbreviation(),
            if d.estimated { ", estimated" } else { "" }
        );
        let edited = after.and_then(|a| a.iter().find(|e| e.point == d.point));
        let _ = match (after, edited) {
            (Some(_), Some(e)) => writeln!(s, "| {name} | {} | {} |", cells(d), cells(e)),
            (Some(_), None) => writeln!(s, "| {name} | {} | – | – | – | – |", cells(d)),
            (None, _) => writeln!(s, "| {name} | {} |", cells(d)),
        };
    }
    if before.is_empty() {
        s.push_str("| (no pair has both sides on this mesh) | | | | |\n");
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
