//! `visage compare-scans`: a second scan of the face registered to the first (on the
//! landmarks both have, then by ICP on a stable mask), the signed distance per vertex
//! and per region, the volume between them; with a session, the simulated face
//! against the real outcome: where, and by how much, the simulation missed.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;

use anyhow::{Context, bail};
use clap::Args;
use serde::Serialize;
use visage_face::anthropometry::{AnthroLandmarks, locate};
use visage_face::regions::{MeshContext, Segmentation, segment};
use visage_face::scan_compare::{
    Face, MaskPart, RegionDistance, RegisterOptions, ScanComparison, ScanRegistration, Start,
    compare_surfaces, distance_picture, distance_scale_mm, mask_vertices, per_vertex_csv,
    register_scan, signed_text,
};
use visage_face::session::Session;
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;
use visage_render::{Scene, View};

/// Arguments of `visage compare-scans`.
#[derive(Debug, Args)]
pub struct CompareScansArgs {
    /// `[A] B`: the reference scan A (OBJ, glTF, GLB, PLY, STL; with --session, the session's
    /// mesh when left out; else the embedded default face) and the scan B registered
    /// to it.
    #[arg(num_args = 1..=2, required = true, value_name = "MESH")]
    pub meshes: Vec<PathBuf>,
    /// A session editing A: compare the simulated face with B (the real outcome), and
    /// A before the edit with B.
    #[arg(long)]
    pub session: Option<PathBuf>,
    /// The parts of A the registration rests on, comma-separated: region keys
    /// (forehead, nose, eyes, cheeks, lips, chin, jaw), nose-bridge, temples.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "forehead,nose-bridge,temples"
    )]
    pub mask: Vec<String>,
    /// Let the landmark fit scale B uniformly (reported).
    #[arg(long)]
    pub scale: bool,
    /// Start ICP from the meshes as they lie (scans already in one frame), not from
    /// the template's correspondences or the landmarks.
    #[arg(long)]
    pub as_they_lie: bool,
    /// Do not start from, or check against, the landmarks.
    #[arg(long)]
    pub no_landmarks: bool,
    /// A's landmarks from a file (CSV, .fcsv, .pp) instead of locating them.
    #[arg(long)]
    pub landmarks_a: Option<PathBuf>,
    /// B's landmarks from a file (CSV, .fcsv, .pp) instead of locating them.
    #[arg(long)]
    pub landmarks_b: Option<PathBuf>,
    /// ICP's iteration limit.
    #[arg(long, default_value_t = 100)]
    pub max_iterations: u32,
    /// The distance map's range, ± mm (default: the face's filtered peak distance,
    /// rounded up to 0.5 mm).
    #[arg(long)]
    pub range_mm: Option<f32>,
    /// Write the registration and the per-region table as JSON here.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the per-vertex distances as CSV here (id, x, y, z, distance, region).
    #[arg(long)]
    pub csv: Option<PathBuf>,
    /// Draw the distance map (front and profile, with its legend) into this PNG.
    #[arg(long)]
    pub png: Option<PathBuf>,
}

/// A face with its regions and anthropometric landmarks.
struct Scan {
    context: Arc<MeshContext>,
    seg: Segmentation,
    landmarks: AnthroLandmarks,
}

fn open(mesh: Mesh, landmarks_file: Option<&Path>) -> anyhow::Result<Scan> {
    let source = mesh.source.clone();
    let context = MeshContext::new(Arc::new(mesh));
    let seg = segment(&context, None).with_context(|| source.clone())?;
    let mut landmarks = locate(&context).with_context(|| source.clone())?;
    if let Some(path) = landmarks_file {
        let given = super::analyze::read_landmark_file(path, context.mesh().unit_mm)?;
        landmarks.points.extend(given.points);
    }
    Ok(Scan {
        context,
        seg,
        landmarks,
    })
}

/// The registration as JSON.
#[derive(Serialize)]
struct RegistrationRow {
    start: &'static str,
    correspondences: usize,
    reliable: bool,
    notes: Vec<String>,
    starts: usize,
    starts_converged: usize,
    spread_mm: f32,
    landmarks: Option<Vec<String>>,
    landmark_rms_mm: Option<f32>,
    scale: f32,
    mask: Vec<&'static str>,
    mask_vertices: usize,
    iterations: u32,
    rms_mm: f32,
    converged: bool,
    overlap: f32,
    rotation_deg: f32,
    translation_mm: [f32; 3],
    reference_from_scan: [f32; 16],
}

/// A region's row as JSON.
#[derive(Serialize)]
struct RegionRow {
    region: &'static str,
    #[serde(flatten)]
    distance: RegionDistance,
}

/// One comparison as JSON.
#[derive(Serialize)]
struct ComparisonRow {
    coverage: f32,
    face: RegionDistance,
    regions: Vec<RegionRow>,
}

impl ComparisonRow {
    fn of(c: &ScanComparison) -> ComparisonRow {
        ComparisonRow {
            coverage: c.coverage,
            face: c.face,
            regions: c
                .regions
                .iter()
                .map(|r| RegionRow {
                    region: r.region.key(),
                    distance: *r,
                })
                .collect(),
        }
    }
}

/// Everything `compare-scans --json` writes.
#[derive(Serialize)]
struct Report {
    reference: String,
    scan: String,
    session: Option<String>,
    registration: RegistrationRow,
    /// A (edited by the session, if any) against B.
    comparison: ComparisonRow,
    /// With a session: A before the edit against B, the real change.
    outcome: Option<ComparisonRow>,
    /// With a session: A before the edit against the simulated face, the simulated
    /// change.
    simulated: Option<ComparisonRow>,
    /// Wall time of each stage, seconds.
    timing: Timing,
}

/// Wall time of each stage of a comparison, seconds.
#[derive(Clone, Copy, Debug, Default, Serialize)]
struct Timing {
    /// Reading both meshes (side by side).
    load_s: f64,
    /// Both faces' regions, landmarks and template fits.
    faces_s: f64,
    /// Registration: the start, ICP and the checks from other starts.
    register_s: f64,
    /// The distances and their per-region summaries (all comparisons asked for).
    compare_s: f64,
}

impl Timing {
    fn line(&self) -> String {
        let total = self.load_s + self.faces_s + self.register_s + self.compare_s;
        format!(
            "\nTime: load {:.2} s, faces (regions, landmarks, template fit) {:.2} s, register {:.2} s, compare {:.2} s; {total:.2} s in all\n",
            self.load_s, self.faces_s, self.register_s, self.compare_s
        )
    }
}

/// Runs `visage compare-scans`.
pub fn run(args: &CompareScansArgs) -> anyhow::Result<()> {
    let parts = args
        .mask
        .iter()
        .map(|k| {
            MaskPart::parse(k).with_context(|| {
                format!("--mask: unknown part '{k}' (expected {})", MaskPart::keys())
            })
        })
        .collect::<anyhow::Result<Vec<_>>>()?;
    if let Some(r) = args.range_mm
        && !(r.is_finite() && r > 0.0)
    {
        bail!("--range-mm must be a positive number of millimetres, got {r}");
    }
    let (a_path, b_path) = match args.meshes.as_slice() {
        [b] => (None, b),
        [a, b] => (Some(a), b),
        _ => bail!("give one or two meshes: [A] B"),
    };
    let session = args
        .session
        .as_ref()
        .map(|p| Session::load(p))
        .transpose()?;
    let mut timing = Timing::default();
    let started = Instant::now();
    let load_a = || -> anyhow::Result<Mesh> {
        Ok(match (a_path, &session) {
            (Some(path), _) => Mesh::load(path)?,
            (None, Some(s)) => match &s.mesh_path {
                Some(path) => Mesh::load(Path::new(path))?,
                None => default_face(),
            },
            (None, None) => default_face(),
        })
    };
    // The two files are read side by side (each reader is mostly one thread's).
    let (a_mesh, b_mesh) = rayon::join(load_a, || Mesh::load(b_path));
    let (a_mesh, b_mesh) = (a_mesh?, b_mesh?);
    timing.load_s = started.elapsed().as_secs_f64();
    // Each face's analysis has serial stretches (the template's solves): side by side
    // the other's work fills them.
    let (a, b) = rayon::join(
        || open(a_mesh, args.landmarks_a.as_deref()),
        || open(b_mesh, args.landmarks_b.as_deref()),
    );
    let (a, b) = (a?, b?);
    timing.faces_s = started.elapsed().as_secs_f64() - timing.load_s;
    let sculpt = match (&session, &args.session) {
        (Some(s), Some(path)) => Some(s.restore(path, Arc::clone(a.context.mesh()))?),
        _ => None,
    };
    let reference = Face::of(&a.context, &a.landmarks);
    let scan = Face::of(&b.context, &b.landmarks);
    let mask = mask_vertices(
        reference.positions_mm,
        &a.seg.labels,
        &a.landmarks,
        a.seg.plane,
        &parts,
    );
    let mask_name = parts.iter().map(|p| p.key()).collect::<Vec<_>>().join(", ");
    let options = RegisterOptions {
        as_they_lie: args.as_they_lie,
        use_landmarks: !args.no_landmarks,
        with_scale: args.scale,
        max_iterations: args.max_iterations,
    };
    let registering = Instant::now();
    let registration =
        register_scan(&reference, &scan, &mask, &mask_name, &options).with_context(|| {
            format!(
                "registering {} to {}",
                b.context.mesh().source,
                a.context.mesh().source
            )
        })?;
    timing.register_s = registering.elapsed().as_secs_f64();
    let comparing = Instant::now();
    // With a session, the simulated face is the reference of the main comparison.
    let edited = sculpt.as_ref().map(|s| (s.edited_mesh(), s));
    let edited_landmarks = edited
        .as_ref()
        .map(|(m, _)| a.landmarks.on_mesh(a.context.mesh(), m));
    let simulated = match (&sculpt, &edited_landmarks) {
        (Some(s), Some(l)) => Some(Face {
            context: &a.context,
            positions_mm: s.current_mm(),
            normals: s.normals(),
            landmarks: l,
        }),
        _ => None,
    };
    let main_face = simulated.unwrap_or(reference);
    let comparison = compare_surfaces(
        &main_face,
        &a.seg.labels,
        &scan,
        registration.reference_from_scan,
    );
    let outcome = simulated.is_some().then(|| {
        compare_surfaces(
            &reference,
            &a.seg.labels,
            &scan,
            registration.reference_from_scan,
        )
    });
    // The simulated change measured as the real one is: A to the simulated face.
    let simulated_change = simulated
        .as_ref()
        .map(|s| compare_surfaces(&reference, &a.seg.labels, s, glam::Mat4::IDENTITY));
    timing.compare_s = comparing.elapsed().as_secs_f64();
    print!("{}", registration_text(&a, &b, &registration, &mask_name));
    if !registration.reliability.reliable {
        eprintln!(
            "warning: the registration may be wrong: {}",
            registration.reliability.notes.join("; ")
        );
    }
    match &outcome {
        None => print!(
            "{}",
            region_table("Distance from A to B along A's normals", &comparison)
        ),
        Some(actual) => {
            print!(
                "{}",
                region_table("The real change: A before the edit to B", actual)
            );
            print!(
                "{}",
                region_table(
                    "Where the simulation missed: the simulated face to B (+: the outcome stands out of the simulation)",
                    &comparison
                )
            );
            if let Some(simulated) = &simulated_change {
                print!("{}", volume_table(simulated, actual, &comparison));
            }
        }
    }
    print!("{}", timing.line());
    if let Some(path) = &args.csv {
        std::fs::write(path, per_vertex_csv(&main_face, &a.seg.labels, &comparison))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.json {
        let report = Report {
            reference: a.context.mesh().source.clone(),
            scan: b.context.mesh().source.clone(),
            session: args.session.as_ref().map(|p| p.display().to_string()),
            registration: registration_row(&registration, &parts),
            comparison: ComparisonRow::of(&comparison),
            outcome: outcome.as_ref().map(ComparisonRow::of),
            simulated: simulated_change.as_ref().map(ComparisonRow::of),
            timing,
        };
        std::fs::write(path, serde_json::to_string_pretty(&report)?)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.png {
        let mesh = match &edited {
            Some((m, _)) => Arc::new(m.clone()),
            None => Arc::clone(a.context.mesh()),
        };
        let mut scene = Scene::new(mesh);
        scene.labels = Arc::new(a.seg.labels.ids().to_vec());
        scene.camera.set_view(View::Front);
        let range = args
            .range_mm
            .unwrap_or_else(|| distance_scale_mm(&comparison));
        let landmarks = edited_landmarks.as_ref().unwrap_or(&a.landmarks);
        distance_picture(&scene, landmarks, &comparison, range, 512)
            .save_with_format(path, image::ImageFormat::Png)
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

fn registration_row(r: &ScanRegistration, parts: &[MaskPart]) -> RegistrationRow {
    let rel = &r.reliability;
    RegistrationRow {
        start: start_word(rel.start),
        correspondences: rel.correspondences,
        reliable: rel.reliable,
        notes: rel.notes.clone(),
        starts: rel.starts,
        starts_converged: rel.converged,
        spread_mm: rel.spread_mm,
        landmarks: r.landmarks.as_ref().map(|l| l.labels.clone()),
        landmark_rms_mm: r.landmarks.as_ref().map(|l| l.rms_mm),
        scale: r.scale,
        mask: parts.iter().map(|p| p.key()).collect(),
        mask_vertices: r.mask_vertices,
        iterations: r.icp.iterations,
        rms_mm: r.icp.rms_mm,
        converged: r.icp.converged,
        overlap: r.overlap,
        rotation_deg: r.rotation_deg(),
        translation_mm: r.translation_mm().to_array(),
        reference_from_scan: r.reference_from_scan.to_cols_array(),
    }
}

/// How the scans were registered, in words.
fn registration_text(a: &Scan, b: &Scan, r: &ScanRegistration, mask: &str) -> String {
    let mut s = format!(
        "{} registered to {}\n\n",
        b.context.mesh().source,
        a.context.mesh().source
    );
    let rel = &r.reliability;
    match rel.start {
        Start::Correspondence => {
            let _ = writeln!(
                s,
                "- start: both faces' correspondences with the template, {} points of the mask{}",
                rel.correspondences,
                if r.scale == 1.0 {
                    String::new()
                } else {
                    format!(", scale {:.4}", r.scale)
                }
            );
        }
        Start::Landmarks => {
            if let Some(l) = &r.landmarks {
                let _ = writeln!(
                    s,
                    "- start: {} landmarks both faces have, RMS {:.2} mm{}",
                    l.labels.len(),
                    l.rms_mm,
                    if l.scale == 1.0 {
                        String::new()
                    } else {
                        format!(", scale {:.4}", l.scale)
                    }
                );
            }
        }
        Start::AsTheyLie => s.push_str(
            "- start: the meshes as they lie
",
        ),
    }
    let t = r.translation_mm();
    let _ = writeln!(
        s,
        "- ICP, point-to-plane, on {mask} ({} vertices): {} iterations, RMS {:.3} mm, {:.1} % of the mask within 2 mm\n- B moved by {:.2}° and ({:.1}, {:.1}, {:.1}) mm",
        r.mask_vertices,
        r.icp.iterations,
        r.icp.rms_mm,
        r.overlap * 100.0,
        r.rotation_deg(),
        t.x,
        t.y,
        t.z
    );
    let _ = writeln!(
        s,
        "- checked from {} other starts ({} converged, ending within {:.2} mm of this one)",
        rel.starts - 1,
        rel.converged - 1,
        rel.spread_mm
    );
    if rel.reliable {
        s.push_str(
            "- reliable
",
        );
    } else {
        let _ = writeln!(s, "- UNRELIABLE: {}", rel.notes.join("; "));
    }
    s
}

/// A registration start as JSON names it.
fn start_word(start: Start) -> &'static str {
    match start {
        Start::Correspondence => "correspondence",
        Start::Landmarks => "landmarks",
        Start::AsTheyLie => "as-they-lie",
    }
}

/// The per-region table in Markdown.
fn region_table(title: &str, c: &ScanComparison) -> String {
    let mut s = format!(
        "\n{title} ({:.1} % of the face covered)\n\n| region | vertices | mean mm | RMS mm | peak mm | within 1 mm | within 2 mm | volume ml |\n|---|---|---|---|---|---|---|---|\n",
        c.coverage * 100.0
    );
    let row = |s: &mut String, name: &str, r: &RegionDistance| {
        let _ = writeln!(
            s,
            "| {name} | {} | {} | {:.2} | {} | {:.0} % | {:.0} % | {} |",
            r.vertices,
            signed_text(f64::from(r.mean_mm)),
            r.rms_mm,
            signed_text(f64::from(r.peak_mm)),
            r.within_1mm * 100.0,
            r.within_2mm * 100.0,
            signed_text(r.volume_ml)
        );
    };
    for r in &c.regions {
        row(&mut s, r.region.name(), r);
    }
    row(&mut s, "whole face", &c.face);
    s
}

/// Simulated against real volume change per region.
fn volume_table(
    simulated: &ScanComparison,
    actual: &ScanComparison,
    missed: &ScanComparison,
) -> String {
    let mut s = String::from(
        "\nVolume change per region, ml\n\n| region | simulated | real | missed |\n|---|---|---|---|\n",
    );
    for r in &actual.regions {
        let sim = simulated
            .regions
            .iter()
            .find(|m| m.region == r.region)
            .map_or(0.0, |m| m.volume_ml);
        let miss = missed
            .regions
            .iter()
            .find(|m| m.region == r.region)
            .map_or(0.0, |m| m.volume_ml);
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} |",
            r.region.name(),
            signed_text(sim),
            signed_text(r.volume_ml),
            signed_text(miss)
        );
    }
    s
}
