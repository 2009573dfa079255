//! Face understanding by dense correspondence: the template fitted to faces it has not
//! seen (MakeHuman's morphs, posed, rescaled, noisy, holed, cropped, range-scanned;
//! MediaPipe's canonical face) finds their landmarks, regions and procedures.

use std::sync::Arc;

use glam::Vec3;
use visage_face::anthropometry::LandmarkId;
use visage_face::correspondence::synthetic::{
    CLOSE, MEDIUM, RECIPES, Recipe, TrueFace, benchmark_faces, landmark_errors, mediapipe_face,
};
use visage_face::correspondence::{FitOptions, Template, understand};
use visage_face::regions::{MeshContext, Region, segment};
use visage_face::sculpt::{Procedure, ProcedureKind, Sculpt};

/// The template itself, with eyeballs in its sockets.
const ITSELF: Recipe = Recipe {
    name: "the template",
    targets: &[],
};

#[test]
fn the_template_posed_and_in_centimetres_finds_its_own_landmarks_and_regions() {
    let face = TrueFace::morphed(&ITSELF)
        .posed(20.0, -8.0, 4.0, Vec3::new(15.0, -10.0, 30.0))
        .in_unit(10.0);
    let errors = landmark_errors(&face).expect("fits");
    eprintln!("{:?}", errors.errors_mm);
    assert!(errors.reliable, "{:?}", errors.notes);
    // What the fit carries over, it carries exactly: the canthi, the mouth's corners and
    // every point of the surface the profile does not refine.
    for label in [
        "en_l", "en_r", "ex_l", "ex_r", "n", "sn", "sto", "c'", "sm", "zy_l", "go_r", "t_l",
    ] {
        let e = errors.errors_mm[label];
        assert!(e < 0.1, "{label}: {e:.3} mm");
    }
    // The mouth's corners are found where the lip slit, seen from the front, ends: within
    // a cell and the half millimetre beyond it of the template's.
    for label in ["ch_l", "ch_r"] {
        let e = errors.errors_mm[label];
        assert!(e < 0.8, "{label}: {e:.3} mm");
    }
    // The profile's extremes (the middle of the run within 0.2 mm of the extreme, in
    // 0.5 mm bins) lie up to 3.3 mm from the template's (the vertex of a parabola through
    // the section's three nearest points): a difference of definition on flat features,
    // the lower lip's bulge and the chin.
    for label in ["prn", "g", "ls", "li", "pg", "gn", "me", "al_l"] {
        let e = errors.errors_mm[label];
        assert!(e < 3.5, "{label}: {e:.2} mm");
    }
    // Its regions are the template's, vertex for vertex (the morph keeps the order).
    let context = MeshContext::new(Arc::new(face.mesh.clone()));
    let model = understand(&context, &FitOptions::default()).expect("fits");
    let template = Template::get();
    let face_vertices = template.face_vertices();
    let agree = face_vertices
        .iter()
        .filter(|&&v| model.labels.get(v as usize) == template.labels().get(v as usize))
        .count();
    let share = agree as f32 / face_vertices.len() as f32;
    assert!(share > 0.95, "{share:.3} of the face's vertices agree");
    assert!((model.fit.quality.scale - 1.0).abs() < 0.02);
}

#[test]
fn faces_never_seen_find_their_landmarks() {
    let mut close = Vec::new();
    let mut medium = Vec::new();
    for face in benchmark_faces() {
        let errors = landmark_errors(&face).expect("fits");
        // A fit that calls itself unreliable says why, where a user sees it.
        if !errors.reliable {
            let context = MeshContext::new(Arc::new(face.mesh.clone()));
            let doubts = visage_face::correspondence::fit_doubts(&context);
            assert!(
                !doubts.is_empty(),
                "{}: unreliable, no doubt said",
                face.name
            );
            assert_eq!(doubts, errors.notes, "{}", face.name);
        }
        let (mean, worst) = errors.summary(&CLOSE).expect("measured");
        eprintln!(
            "{}: close mean {mean:.2} mm, worst {worst:.2} mm",
            face.name
        );
        // Each face: its close landmarks on average within 3 mm, and each within 5 mm
        // (heavy or closed lids' canthi are the worst, 2.5–4.5 mm; with the fissures
        // aligned as parts of their own the heavy man's outer canthi were 5.3 mm off).
        assert!(mean < 3.0, "{}: close mean {mean:.2} mm", face.name);
        assert!(
            worst < 5.0,
            "{}: a close landmark {worst:.2} mm off",
            face.name
        );
        // The mouth's corners are found where the lip slit ends, however a smile raised
        // them or an open jaw lowered them (the fit alone missed them by 8–14 mm).
        for corner in ["ch_l", "ch_r"] {
            let e = errors.errors_mm[corner];
            assert!(e < 3.0, "{}: {corner} {e:.2} mm", face.name);
        }
        // Below parted lips, the lower lip and the chin are looked for as far down as the
        // jaw dropped (the fit alone left them 18–24 mm high).
        // (The chin's most prominent point on a strong chin lies 8.5 mm from the
        // template's, a flat chin's prominence being ill-defined.)
        for (point, within_mm) in [("li", 5.0), ("pg", 9.0)] {
            let e = errors.errors_mm[point];
            assert!(e < within_mm, "{}: {point} {e:.2} mm", face.name);
        }
        // The tip of the nose is found on every face (within 3.5 mm: on the template
        // itself the profile's most forward point lies 1.3 mm from the template's).
        assert!(
            errors.errors_mm["prn"] < 3.5,
            "{}: prn {:.2} mm",
            face.name,
            errors.errors_mm["prn"]
        );
        close.extend(CLOSE.iter().filter_map(|l| errors.errors_mm.get(*l)));
        medium.extend(MEDIUM.iter().filter_map(|l| errors.errors_mm.get(*l)));
    }
    let median = |v: &mut Vec<f32>| {
        v.sort_by(f32::total_cmp);
        v[v.len() / 2]
    };
    let mean = |v: &[f32]| v.iter().sum::<f32>() / v.len() as f32;
    assert!(mean(&close) < 2.0, "close mean {:.2} mm", mean(&close));
    let close_median = median(&mut close);
    assert!(close_median < 2.5, "close median {close_median:.2} mm");
    assert!(mean(&medium) < 3.0, "medium mean {:.2} mm", mean(&medium));
    let medium_median = median(&mut medium);
    eprintln!(
        "close mean {:.2}, median {close_median:.2}; medium mean {:.2}, median {medium_median:.2} mm",
        mean(&close),
        mean(&medium)
    );
    assert!(medium_median < 2.0, "medium median {medium_median:.2} mm");
}

#[test]
fn mediapipes_canonical_face_finds_its_landmarks() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/mediapipe/canonical_face_model.obj");
    if !path.exists() {
        eprintln!(
            "SKIPPED: {} is absent (../shared beside the clone holds it)",
            path.display()
        );
        return;
    }
    let face = mediapipe_face(&path).expect("reads");
    let errors = landmark_errors(&face).expect("fits");
    let (mean, worst) = errors.summary(&CLOSE).expect("measured");
    assert!(mean < 3.0, "close mean {mean:.2} mm");
    assert!(worst < 5.0, "close worst {worst:.2} mm");
    assert!(errors.errors_mm["prn"] < 1.0);
    let (mean, _) = errors.summary(&MEDIUM[1..]).expect("measured");
    assert!(mean < 1.0, "sn, ls, li, sto: mean {mean:.2} mm");
}

/// A sculpt on `face` from its own segmentation, with one procedure set.
fn sculpted(face: &TrueFace, kind: ProcedureKind, key: &str, value: f32) -> Sculpt {
    let context = MeshContext::new(Arc::new(face.mesh.clone()));
    let seg = segment(&context, None).expect("segments");
    let mut s = Sculpt::new(context, seg.labels, seg.landmarks, seg.plane);
    let mut p = Procedure::new(kind);
    p.set(key, value).expect("in range");
    s.set_procedures(vec![p]);
    s
}

/// How far the vertex nearest `face`'s true landmark `id` moved, mm.
fn moved_at(s: &Sculpt, face: &TrueFace, label: &str) -> f32 {
    let id = LandmarkId::from_label(label).expect("a landmark");
    let p = face.truth[&id];
    let v = (0..s.vertex_count())
        .min_by(|&a, &b| {
            s.original_mm()[a]
                .distance(p)
                .total_cmp(&s.original_mm()[b].distance(p))
        })
        .expect("vertex");
    (s.current_mm()[v] - s.original_mm()[v]).length()
}

#[test]
fn procedures_land_where_they_belong_on_a_full_lipped_face_and_a_hooked_nose() {
    // The full lips and strong chin on which the old heuristics put the chin on the
    // lower lip.
    let face = TrueFace::morphed(&RECIPES[3]);
    let s = sculpted(&face, ProcedureKind::Chin, "projection", 4.0);
    let peak = (0..s.vertex_count())
        .map(|v| (s.current_mm()[v] - s.original_mm()[v]).length())
        .fold(0.0f32, f32::max);
    assert!(peak > 3.0, "the chin moves: {peak:.2} mm");
    let at = |id| moved_at(&s, &face, id);
    let (pg, gn, li, ls) = (at("pg"), at("gn"), at("li"), at("ls"));
    eprintln!("chin 4 mm: peak {peak:.2}, pg {pg:.2}, gn {gn:.2}, li {li:.2}, ls {ls:.2} mm");
    assert!(pg > 0.6 * peak, "pogonion {pg:.2} of {peak:.2} mm");
    assert!(gn > li, "gnathion {gn:.2} mm, lower lip {li:.2} mm");
    assert!(li < 0.25 * peak, "lower lip {li:.2} of {peak:.2} mm");
    assert!(ls < 0.1 * peak, "upper lip {ls:.2} of {peak:.2} mm");
    // The hump on a hooked nose: the dorsum moves, the mouth and the eyes do not.
    let face = TrueFace::morphed(&RECIPES[5]);
    let s = sculpted(&face, ProcedureKind::Rhinoplasty, "hump", 2.0);
    let labels = s.labels().clone();
    let (mut nose_peak, mut peak_at, mut elsewhere) = (0.0f32, Vec3::ZERO, 0.0f32);
    for v in 0..s.vertex_count() {
        let d = (s.current_mm()[v] - s.original_mm()[v]).length();
        if labels.get(v) == Region::Nose {
            if d > nose_peak {
                (nose_peak, peak_at) = (d, s.original_mm()[v]);
            }
        } else {
            elsewhere = elsewhere.max(d);
        }
    }
    eprintln!("hump 2 mm: nose peak {nose_peak:.2} mm at {peak_at}, elsewhere {elsewhere:.2} mm");
    // On the dorsum: between the nasion and the tip in height (the morph stands upright).
    let height = |label: &str| face.truth[&LandmarkId::from_label(label).expect("a landmark")].y;
    assert!(
        peak_at.y < height("n") && peak_at.y > height("prn"),
        "the peak at {peak_at}, n at {}, prn at {}",
        height("n"),
        height("prn")
    );
    assert!(
        (nose_peak - 2.0).abs() < 0.3,
        "the dorsum: {nose_peak:.2} mm"
    );
    assert!(elsewhere < 1.0, "outside the nose: {elsewhere:.2} mm");
    for label in ["ch_l", "ch_r", "en_l", "ex_r", "sto"] {
        let d = moved_at(&s, &face, label);
        eprintln!("hump 2 mm: {label} moved {d:.3} mm");
        assert!(d < 0.2, "{label} moved {d:.2} mm");
    }
}
