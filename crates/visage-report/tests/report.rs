//! The PDF report of the default face with a 4 mm chin projection: its contents, its
//! pages, and (where poppler-utils is installed) its pages rendered and its text.

use std::path::Path;
use std::process::Command;
use std::sync::{Arc, OnceLock};

use image::RgbImage;
use visage_face::anthropometry::{Measure, locate, paired_differences};
use visage_face::regions::{MeshContext, Region, default_face_regions, symmetry_plane};
use visage_face::sculpt::{Procedure, ProcedureKind, Sculpt};
use visage_mesh::default_face::default_face;
use visage_render::Scene;
use visage_report::{
    PAGE_COUNT, ReportData, ReportSource, SIMULATION_NOTE, civil_from_days, gather, layout,
};

/// Small pictures keep the test quick; the layout does not depend on their size.
const PICTURE_PX: u32 = 120;

fn chin_source() -> ReportSource {
    let context = MeshContext::new(Arc::new(default_face()));
    let (labels, landmarks) = default_face_regions(context.mesh()).expect("committed labels");
    let plane = symmetry_plane(&context, &labels);
    let scene = Scene::new(Arc::clone(context.mesh()));
    let mut sculpt = Sculpt::new(context, labels, landmarks, plane);
    let mut chin = Procedure::new(ProcedureKind::Chin);
    chin.set("projection", 4.0).expect("in range");
    sculpt.set_procedures(vec![chin]);
    ReportSource {
        scene,
        sculpt,
        landmarks: None,
        mesh_name: "embedded default face".into(),
        date: "2026-01-02".into(),
    }
}

/// The chin report's contents and PDF, made once for every test here.
fn report() -> &'static (ReportData, Vec<u8>) {
    static REPORT: OnceLock<(ReportData, Vec<u8>)> = OnceLock::new();
    REPORT.get_or_init(|| {
        let start = std::time::Instant::now();
        let data = gather(&chin_source(), PICTURE_PX).expect("a report");
        let pdf = layout(&data).expect("a PDF");
        eprintln!(
            "report at {PICTURE_PX} px: {} bytes in {:.1} s",
            pdf.len(),
            start.elapsed().as_secs_f64()
        );
        (data, pdf)
    })
}

#[test]
fn the_chin_report_measures_the_edit() {
    let (data, _) = report();
    assert_eq!(data.procedures, ["chin: projection +4.0 mm"]);
    assert_eq!(data.views.len(), 3);
    let profile = &data.views[1];
    assert_eq!(profile.name, "left profile");
    assert_ne!(profile.before, profile.after, "the chin moved in profile");
    let chin = data
        .volumes
        .iter()
        .find(|r| r.id == Region::Chin.id())
        .expect("a chin row");
    assert!(chin.volume_change_ml > 0.5, "{chin:?}");
    assert!((3.0..=5.0).contains(&chin.max_displacement_mm), "{chin:?}");
    assert!(data.volumes.iter().all(|r| r.id != Region::Outside.id()));
    let measures: Vec<Measure> = data.measurements.iter().map(|c| c.measure).collect();
    assert_eq!(measures, Measure::ALL);
    // The chin's projection changes the profile angles through the pogonion.
    let nasomental = data
        .measurements
        .iter()
        .find(|c| c.measure == Measure::Nasomental)
        .and_then(|c| c.delta())
        .expect("a nasomental angle before and after");
    assert!(nasomental.abs() > 0.5, "{nasomental}");
    assert_eq!(data.fingerprint.len(), 64);
    assert!(data.asymmetry_after.rms_mm.is_finite());
}

/// How many times `key` is followed by the name `value` in `pdf` (any whitespace
/// between, the name ending there: `/Page` is not `/Pages`).
fn count_names(pdf: &[u8], key: &[u8], value: &[u8]) -> usize {
    (0..pdf.len())
        .filter(|&i| pdf[i..].starts_with(key))
        .filter(|&i| {
            let rest = &pdf[i + key.len()..];
            let skip = rest.iter().take_while(|b| b.is_ascii_whitespace()).count();
            let rest = &rest[skip..];
            rest.starts_with(value)
                && rest
                    .get(value.len())
                    .is_none_or(|b| !b.is_ascii_alphanumeric())
        })
        .count()
}

#[test]
fn the_chin_report_is_a_pdf_of_three_pages() {
    let (_, pdf) = report();
    assert!(pdf.starts_with(b"%PDF-"), "a PDF header");
    let tail = String::from_utf8_lossy(&pdf[pdf.len().saturating_sub(64)..]).into_owned();
    assert!(tail.trim_end().ends_with("%%EOF"), "{tail}");
    let pages = count_names(pdf, b"/Type", b"/Page");
    assert_eq!(pages, PAGE_COUNT);
    assert_eq!(PAGE_COUNT, 3);
    // Three before/after pairs, two displacement maps and the asymmetry map.
    let images = count_names(pdf, b"/Subtype", b"/Image");
    assert_eq!(images, 9);
}

#[test]
fn dates_count_from_1970() {
    assert_eq!(civil_from_days(0), (1970, 1, 1));
    assert_eq!(civil_from_days(59), (1970, 3, 1));
    assert_eq!(civil_from_days(11_016), (2000, 2, 29));
    assert_eq!(civil_from_days(20_454), (2026, 1, 1));
    assert_eq!(civil_from_days(-1), (1969, 12, 31));
}

/// Whether poppler-utils can be run here; says why not if not.
fn poppler() -> bool {
    let ok = Command::new("pdftoppm").arg("-v").output().is_ok()
        && Command::new("pdftotext").arg("-v").output().is_ok();
    if !ok {
        eprintln!(
            "skipped: pdftoppm / pdftotext (poppler-utils) not installed; `apt-get install poppler-utils` to check the rendered pages"
        );
    }
    ok
}

fn pdf_file(dir: &Path) -> std::path::PathBuf {
    let path = dir.join("report.pdf");
    std::fs::write(&path, &report().1).expect("write the PDF");
    path
}

/// The text of the PDF at `path`, as pdftotext lays it out.
fn pdf_text(path: &Path) -> String {
    let out = Command::new("pdftotext")
        .args(["-layout", "-enc", "UTF-8"])
        .arg(path)
        .arg("-")
        .output()
        .expect("pdftotext runs");
    assert!(out.status.success());
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The share of pixels that are not near white, and of those with colour.
fn ink_and_colour(img: &RgbImage) -> (f64, f64) {
    let n = f64::from(img.width() * img.height()).max(1.0);
    let inked = img
        .pixels()
        .filter(|p| p.0.iter().any(|&c| c < 235))
        .count();
    let coloured = img
        .pixels()
        .filter(|p| {
            let (lo, hi) = (p.0.iter().min(), p.0.iter().max());
            matches!((lo, hi), (Some(lo), Some(hi)) if hi - lo > 60)
        })
        .count();
    (inked as f64 / n, coloured as f64 / n)
}

#[test]
fn poppler_renders_every_page_with_ink_and_the_maps_in_colour() {
    if !poppler() {
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary folder");
    let pdf = pdf_file(dir.path());
    let prefix = dir.path().join("page");
    let out = Command::new("pdftoppm")
        .args(["-r", "40", "-png"])
        .arg(&pdf)
        .arg(&prefix)
        .output()
        .expect("pdftoppm runs");
    assert!(
        out.status.success(),
        "pdftoppm: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let mut pages: Vec<_> = std::fs::read_dir(dir.path())
        .expect("the folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "png"))
        .collect();
    pages.sort();
    assert_eq!(pages.len(), PAGE_COUNT, "{pages:?}");
    let shares: Vec<(f64, f64)> = pages
        .iter()
        .map(|p| ink_and_colour(&image::open(p).expect("a PNG").to_rgb8()))
        .collect();
    eprintln!("ink and colour per page: {shares:?}");
    for (k, (ink, _)) in shares.iter().enumerate() {
        assert!(*ink > 0.03, "page {} is nearly blank: {ink:.3}", k + 1);
    }
    // The pictures fill much of page 1; the maps of page 2 are red and blue.
    assert!(shares[0].0 > 0.25, "{shares:?}");
    assert!(
        shares[1].1 > 0.01,
        "the maps page has no colour: {shares:?}"
    );
}

#[test]
fn poppler_reads_the_measure_names_the_note_and_the_fingerprint() {
    if !poppler() {
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary folder");
    let text = pdf_text(&pdf_file(dir.path()));
    for m in Measure::ALL {
        assert!(text.contains(m.name()), "no '{}' in\n{text}", m.name());
    }
    assert_eq!(text.matches(SIMULATION_NOTE).count(), PAGE_COUNT + 1);
    assert!(text.contains(&report().0.fingerprint));
    assert!(text.contains("2026-01-02"));
    assert!(text.contains("chin: projection +4.0 mm"));
    // The asymmetry page gives every paired landmark, as the CLI and the app do.
    let data = &report().0;
    assert!(text.contains("Paired landmarks"), "{text}");
    assert!(!data.paired_before.is_empty());
    for d in &data.paired_before {
        let name = format!("{} ({})", d.point.name(), d.point.abbreviation());
        assert!(text.contains(&name), "no '{name}' in\n{text}");
    }
}

#[test]
fn the_paired_landmarks_are_the_faces_before_and_after() {
    let (data, _) = report();
    let source = chin_source();
    let landmarks = locate(source.sculpt.context()).expect("the default face's landmarks");
    let before = paired_differences(&landmarks, source.sculpt.plane);
    assert_eq!(data.paired_before, before);
    assert_eq!(data.paired_after.len(), before.len());
    // The default face is its own mirror image and a chin projection moves no pair.
    for d in data.paired_before.iter().chain(&data.paired_after) {
        assert!(d.distance_mm < 0.05, "{d:?}");
    }
}

#[test]
fn a_doubtful_fit_is_said_on_the_measurement_page() {
    let (data, _) = report();
    assert!(data.fit_doubts.is_empty(), "{:?}", data.fit_doubts);
    let mut doubtful = data.clone();
    doubtful.fit_doubts = vec!["the fit's residual is 2.50 mm RMS".into()];
    let pdf = layout(&doubtful).expect("a PDF");
    if !poppler() {
        return;
    }
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("doubtful.pdf");
    std::fs::write(&path, &pdf).expect("write the PDF");
    let text = pdf_text(&path);
    assert!(text.contains("The landmarks may be wrong"), "{text}");
    assert!(text.contains("the fit's residual is 2.50 mm RMS"), "{text}");
}
