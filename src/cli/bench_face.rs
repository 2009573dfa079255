//! `visage bench --landmarks` and `--registration`: face understanding measured on faces
//! with known truth. The landmark table gives each benchmark face's error per landmark
//! (MediaPipe's canonical face from `../shared`, the synthetic faces of
//! `visage_face::correspondence::synthetic`, and any face given with its landmark file); the
//! registration table recovers known motions of edited faces.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use serde::Serialize;
use visage_face::correspondence::synthetic::{
    CLOSE, LandmarkErrors, MEDIUM, RECIPES, TrueFace, benchmark_faces, landmark_errors,
    mediapipe_face,
};
use visage_face::regions::MeshContext;
use visage_face::scan_compare::{PoseCase, recover_pose};
use visage_mesh::Mesh;

use super::analyze::read_landmark_file;

/// A face and its landmark file, from `--truth MESH=LANDMARKS`.
pub fn parse_truth(s: &str) -> Result<(PathBuf, PathBuf), String> {
    let (mesh, landmarks) = s
        .split_once('=')
        .ok_or_else(|| format!("'{s}': give MESH=LANDMARKS (a mesh and its landmark file)"))?;
    Ok((PathBuf::from(mesh), PathBuf::from(landmarks)))
}

/// The landmark table's results.
#[derive(Debug, Serialize)]
pub struct LandmarkBench {
    faces: Vec<LandmarkErrors>,
    /// Faces that could not be measured, and why.
    skipped: Vec<String>,
}

/// The benchmark faces (with `builtin`: MediaPipe's where `assets` has it, and the
/// synthetic ones) and `extra`'s, each understood afresh and measured against its truth.
pub fn landmark_bench(
    assets: &Path,
    extra: &[(PathBuf, PathBuf)],
    builtin: bool,
) -> anyhow::Result<LandmarkBench> {
    let mut faces: Vec<TrueFace> = Vec::new();
    let mut skipped = Vec::new();
    if builtin {
        let mediapipe = assets.join("mediapipe/canonical_face_model.obj");
        match mediapipe_face(&mediapipe) {
            Ok(face) => faces.push(face),
            Err(e) => skipped.push(format!("MediaPipe's canonical face is absent ({e})")),
        }
        faces.extend(benchmark_faces());
    }
    for (mesh_path, landmark_path) in extra {
        let mesh = Mesh::load(mesh_path)?;
        let truth = read_landmark_file(landmark_path, mesh.unit_mm)?;
        let truth = truth
            .points
            .keys()
            .filter_map(|id| Some((*id, truth.mm(*id)?)))
            .collect();
        faces.push(TrueFace {
            name: mesh_path.display().to_string(),
            true_unit_mm: mesh.unit_mm,
            mesh,
            truth,
        });
    }
    let mut results = Vec::new();
    for face in &faces {
        eprintln!("bench: landmarks on {} …", face.name);
        match landmark_errors(face) {
            Ok(r) => results.push(r),
            Err(e) => skipped.push(e),
        }
    }
    Ok(LandmarkBench {
        faces: results,
        skipped,
    })
}

/// The landmark table in Markdown: a row per face, a column per landmark, and the
/// close and medium tiers' mean and worst.
pub fn landmark_table(b: &LandmarkBench) -> String {
    let columns: Vec<&str> = CLOSE
        .iter()
        .chain(MEDIUM.iter())
        .copied()
        .chain(["g", "pg", "gn", "me"])
        .collect();
    let mut s = String::from(
        "\nLandmark error against the truth, mm (close: prn, en, ex, ch; medium: n, sn, ls, li, sto)\n\n| face | ",
    );
    for c in &columns {
        let _ = write!(s, "{c} | ");
    }
    s.push_str("close mean | close max | medium mean | fit ms | reliable |\n|---|");
    for _ in 0..columns.len() + 5 {
        s.push_str("---|");
    }
    s.push('\n');
    let mut all_close = Vec::new();
    let mut all_medium = Vec::new();
    for f in &b.faces {
        let _ = write!(s, "| {} | ", f.name);
        for c in &columns {
            match f.errors_mm.get(*c) {
                Some(e) => {
                    let _ = write!(s, "{e:.1} | ");
                }
                None => s.push_str("– | "),
            }
        }
        let tier = |labels: &[&str]| {
            f.summary(labels)
                .map_or(("–".to_string(), "–".to_string()), |(m, x)| {
                    (format!("{m:.2}"), format!("{x:.2}"))
                })
        };
        let (cm, cx) = tier(&CLOSE);
        let (mm, _) = tier(&MEDIUM);
        let _ = writeln!(
            s,
            "{cm} | {cx} | {mm} | {:.0} | {} |",
            f.fit_ms,
            if f.reliable { "yes" } else { "no" }
        );
        all_close.extend(CLOSE.iter().filter_map(|l| f.errors_mm.get(*l).copied()));
        all_medium.extend(MEDIUM.iter().filter_map(|l| f.errors_mm.get(*l).copied()));
    }
    let stats = |v: &mut Vec<f32>| {
        if v.is_empty() {
            return "–".to_string();
        }
        v.sort_by(f32::total_cmp);
        format!(
            "mean {:.2}, median {:.2}, 90th percentile {:.2}, worst {:.2} mm over {}",
            v.iter().sum::<f32>() / v.len() as f32,
            v[v.len() / 2],
            v[v.len() * 9 / 10],
            v[v.len() - 1],
            v.len()
        )
    };
    let _ = writeln!(
        s,
        "\nAll faces: close {}; medium {}.",
        stats(&mut all_close),
        stats(&mut all_medium)
    );
    for skip in &b.skipped {
        let _ = writeln!(s, "\nNot measured: {skip}");
    }
    s
}

/// One face's row of the registration table.
#[derive(Debug, Serialize)]
pub struct RegistrationCase {
    face: String,
    yaw_deg: f32,
    pitch_deg: f32,
    shift_mm: [f32; 3],
    /// The rotation left, degrees, and the worst face vertex, mm; or why none.
    result: Result<(f32, f32), String>,
    reliable: bool,
    notes: Vec<String>,
}

/// The pose cases on the default face (and a denser copy), the scans of
/// `assets` where present and three synthetic faces.
pub fn registration_bench(assets: &Path) -> anyhow::Result<Vec<RegistrationCase>> {
    let mut faces: Vec<(String, Mesh)> = vec![
        (
            "default face".into(),
            visage_mesh::default_face::default_face(),
        ),
        (
            "default face, subdivided".into(),
            visage_mesh::shapes::dense_face(1),
        ),
    ];
    for (name, file) in [
        ("Lee Perry-Smith", "scans/leeperrysmith/LeePerrySmith.obj"),
        ("ICT FaceKit", "scans/ict/ict_face_head_skin.obj"),
    ] {
        let path = assets.join(file);
        match Mesh::load(&path) {
            Ok(mesh) => faces.push((name.into(), mesh)),
            Err(e) => eprintln!("bench: {name} is absent ({e}): not registered"),
        }
    }
    for recipe in RECIPES.iter().take(3) {
        faces.push((recipe.name.into(), TrueFace::morphed(recipe).mesh));
    }
    let mut out = Vec::new();
    for (name, mesh) in faces {
        let context = MeshContext::new(Arc::new(mesh));
        for (k, case) in PoseCase::STANDARD.iter().enumerate() {
            eprintln!(
                "bench: registration of {name} turned {}°/{}° …",
                case.yaw_deg, case.pitch_deg
            );
            let r = recover_pose(&context, *case, k as u64 + 1);
            let (reliable, notes) = r
                .as_ref()
                .map_or((false, Vec::new()), |r| (r.reliable, r.notes.clone()));
            out.push(RegistrationCase {
                face: name.clone(),
                yaw_deg: case.yaw_deg,
                pitch_deg: case.pitch_deg,
                shift_mm: case.shift_mm.to_array(),
                result: r
                    .map(|r| (r.angle_deg, r.worst_mm))
                    .map_err(|e| e.to_string()),
                reliable,
                notes,
            });
        }
    }
    Ok(out)
}

/// The registration table in Markdown.
pub fn registration_table(cases: &[RegistrationCase]) -> String {
    let mut s = String::from(
        "\nRegistration of a face edited by chin.projection=4mm, moved and roughened by 0.2 mm of noise\n\n| face | yaw ° | pitch ° | shift mm | rotation left ° | worst vertex mm | reliable |\n|---|---|---|---|---|---|---|\n",
    );
    for c in cases {
        let (angle, worst) = match &c.result {
            Ok((a, w)) => (format!("{a:.3}"), format!("{w:.3}")),
            Err(e) => (format!("error: {e}"), "–".to_string()),
        };
        let _ = writeln!(
            s,
            "| {} | {} | {} | ({}, {}, {}) | {angle} | {worst} | {} |",
            c.face,
            c.yaw_deg,
            c.pitch_deg,
            c.shift_mm[0],
            c.shift_mm[1],
            c.shift_mm[2],
            if c.reliable {
                "yes".to_string()
            } else {
                format!("no: {}", c.notes.join("; "))
            }
        );
    }
    s
}
