//! Scan-to-scan registration recovers a known truth: a face moved by a known rigid
//! transform, edited by a procedure of known displacement and roughened by scanner
//! noise is registered back on the stable mask, and the distance map reads the
//! procedure. Bad input gives errors, not maps.

#[path = "support/recovery.rs"]
mod recovery;

use std::sync::Arc;

use glam::Vec3;
use recovery::{Scan, recover, second_scan};
use visage_face::regions::{Labels, MeshContext, Region};
use visage_face::scan_compare::{
    CompareError, Face, MaskPart, RegisterOptions, mask_vertices, per_vertex_csv, register_scan,
};
use visage_mesh::default_face::default_face;
use visage_mesh::shapes::dense_face;

#[test]
fn registration_on_the_stable_mask_recovers_a_known_transform_and_the_procedure() {
    // The default face subdivided twice: 68k vertices, as dense as a scan (at 17k the
    // noise's own mean over the chin's 471 vertices is 3 % of its volume).
    let a = Scan::of(dense_face(2));
    let (mesh, truth) = second_scan(&a, 0.2);
    let b = Scan::of(mesh);
    let r = recover(&a, &b, &truth);
    eprintln!(
        "{} vertices, mask {}: {} ICP iterations, RMS {:.3} mm, {:?}; register {:.2} s, compare {:.2} s",
        a.context.topology().len(),
        r.registration.mask_vertices,
        r.registration.icp.iterations,
        r.registration.icp.rms_mm,
        r.registration.landmarks,
        r.register_s,
        r.compare_s
    );
    eprintln!(
        "recovered to {:.4}° and {:.4} mm; chin RMS against the truth {:.3} mm, {:?}; forehead {:?}; procedure's chin volume {:.3} ml",
        r.angle_deg, r.shift_mm, r.chin_rms_mm, r.chin, r.forehead, truth.chin_volume_ml
    );
    assert!(r.angle_deg < 0.2, "rotation off by {}°", r.angle_deg);
    assert!(r.shift_mm < 0.3, "translation off by {} mm", r.shift_mm);
    assert!(
        r.chin_rms_mm < 0.3,
        "chin off the truth by {} mm RMS",
        r.chin_rms_mm
    );
    assert!(
        (r.chin.peak_mm - 4.0).abs() <= 0.3,
        "the chin's peak reads {}",
        r.chin.peak_mm
    );
    assert!(
        r.forehead.mean_mm.abs() <= 0.2,
        "the forehead reads {}",
        r.forehead.mean_mm
    );
    // The noise's own mean over the chin's 60 cm² is a few hundredths of a millimetre:
    // about 0.1 ml, a tenth of the procedure's volume there.
    assert!(
        (r.chin.volume_ml - truth.chin_volume_ml).abs() <= 0.12
            && ((r.chin.volume_ml - truth.chin_volume_ml) / truth.chin_volume_ml).abs() <= 0.1,
        "volume {} ml against {} ml",
        r.chin.volume_ml,
        truth.chin_volume_ml
    );
    let csv = per_vertex_csv(&a.face(), &a.seg.labels, &r.comparison);
    assert_eq!(csv.lines().count(), a.context.topology().len() + 1);
    assert!(
        csv.lines()
            .any(|l| l.ends_with(",chin") && !l.contains(",,"))
    );
}

#[test]
fn bad_input_gives_errors_not_maps() {
    let a = Scan::of(default_face());
    let (mesh, _) = second_scan(&a, 0.0);
    let b = Scan::of(mesh);
    let reference = Face::of(&a.context, &a.landmarks);
    let scan = Face::of(&b.context, &b.landmarks);
    // An empty mask.
    let none = Labels::outside(a.seg.labels.len());
    let mask = mask_vertices(
        reference.positions_mm,
        &none,
        &a.landmarks,
        a.seg.plane,
        &MaskPart::DEFAULT,
    );
    let err = register_scan(
        &reference,
        &scan,
        &mask,
        "forehead",
        &RegisterOptions::default(),
    )
    .expect_err("empty mask");
    assert!(matches!(err, CompareError::EmptyMask { .. }), "{err}");
    let mask = mask_vertices(
        reference.positions_mm,
        &a.seg.labels,
        &a.landmarks,
        a.seg.plane,
        &MaskPart::DEFAULT,
    );
    // A scan that is no face: no fit, no landmarks to start from.
    let sphere = MeshContext::new(Arc::new(visage_mesh::shapes::icosphere(90.0, 3)));
    let no_landmarks = visage_face::anthropometry::AnthroLandmarks::default();
    let ball = Face::of(&sphere, &no_landmarks);
    let err = register_scan(
        &reference,
        &ball,
        &mask,
        "default",
        &RegisterOptions::default(),
    )
    .expect_err("too few landmarks");
    assert!(
        matches!(err, CompareError::TooFewLandmarks { found: 0, .. }),
        "{err}"
    );
    // Out of iterations: said, with the residual.
    let short = RegisterOptions {
        max_iterations: 1,
        ..RegisterOptions::default()
    };
    let err = register_scan(&reference, &scan, &mask, "default", &short).expect_err("1 iteration");
    assert!(
        matches!(err, CompareError::NotConverged { iterations: 1, .. }),
        "{err}"
    );
    assert!(err.to_string().contains("RMS residual"), "{err}");
    // A scan that does not overlap, and nothing to bring it over: no fit, and no
    // landmarks asked for.
    let blind = RegisterOptions {
        use_landmarks: false,
        ..RegisterOptions::default()
    };
    let err = register_scan(&reference, &ball, &mask, "default", &blind).expect_err("apart");
    assert!(matches!(err, CompareError::NoOverlap { .. }), "{err}");
}

#[test]
fn a_registration_that_may_be_wrong_says_so() {
    let a = Scan::of(default_face());
    let (mesh, truth) = second_scan(&a, 0.0);
    let b = Scan::of(mesh);
    let (reference, scan) = (a.face(), b.face());
    // On the stable mask from the correspondences: recovered, and reliable.
    let mask = recovery::default_mask(&a);
    let r = register_scan(
        &reference,
        &scan,
        &mask,
        "default",
        &RegisterOptions::default(),
    )
    .expect("registers");
    assert!(r.reliability.reliable, "{:?}", r.reliability);
    assert_eq!(
        r.reliability.start,
        visage_face::scan_compare::Start::Correspondence
    );
    assert!(r.reliability.spread_mm < 0.5);
    let error = r.reference_from_scan * truth.scan_from_reference;
    assert!(error.transform_point3(Vec3::ZERO).length() < 0.5);
    // Another person's face (the template morphed by MakeHuman's targets): the mask
    // does not lie on it, and the result says so.
    let other = visage_face::correspondence::synthetic::TrueFace::morphed(
        &visage_face::correspondence::synthetic::RECIPES[0],
    );
    let c = Scan::of(other.mesh);
    let r = register_scan(
        &reference,
        &c.face(),
        &mask,
        "default",
        &RegisterOptions::default(),
    )
    .expect("registers");
    assert!(!r.reliability.reliable, "{:?}", r.reliability);
    assert!(
        r.reliability
            .notes
            .iter()
            .any(|n| n.contains("residual") || n.contains("mask lies")),
        "{:?}",
        r.reliability.notes
    );
    // A sphere against itself: no face to fit, no landmarks, started as it lies; the
    // result says all of that.
    let sphere = MeshContext::new(Arc::new(visage_mesh::shapes::icosphere(90.0, 4)));
    let none = visage_face::anthropometry::AnthroLandmarks::default();
    let ball = Face::of(&sphere, &none);
    let all: Vec<u32> = (0..sphere.topology().len() as u32)
        .filter(|&v| sphere.topology().positions_mm[v as usize].z > 30.0)
        .collect();
    let blind = RegisterOptions {
        use_landmarks: false,
        ..RegisterOptions::default()
    };
    let r = register_scan(&ball, &ball, &all, "cap", &blind).expect("registers");
    assert!(!r.reliability.reliable);
    assert_eq!(
        r.reliability.start,
        visage_face::scan_compare::Start::AsTheyLie
    );
    assert!(
        r.reliability
            .notes
            .iter()
            .any(|n| n.contains("no template fit"))
    );
}

#[test]
fn the_stable_mask_is_the_forehead_the_nose_bridge_and_the_temples() {
    let a = Scan::of(default_face());
    let p = &a.context.topology().positions_mm;
    let count = |parts: &[MaskPart]| {
        mask_vertices(p, &a.seg.labels, &a.landmarks, a.seg.plane, parts).len()
    };
    let forehead = count(&[MaskPart::Region(Region::Forehead)]);
    let nose = count(&[MaskPart::Region(Region::Nose)]);
    let bridge = count(&[MaskPart::NoseBridge]);
    let jaw = count(&[MaskPart::Region(Region::JawTemples)]);
    let temples = count(&[MaskPart::Temples]);
    eprintln!("forehead {forehead}, nose {nose} (bridge {bridge}), jaw {jaw} (temples {temples})");
    assert!(bridge > 0 && bridge < nose / 2, "bridge {bridge} of {nose}");
    assert!(temples > 0 && temples < jaw, "temples {temples} of {jaw}");
    assert_eq!(count(&MaskPart::DEFAULT), forehead + bridge + temples);
    assert_eq!(MaskPart::parse("nose-bridge"), Some(MaskPart::NoseBridge));
    assert_eq!(
        MaskPart::parse("forehead"),
        Some(MaskPart::Region(Region::Forehead))
    );
    assert_eq!(MaskPart::parse("scalp"), None);
}

#[test]
fn signed_values_that_round_to_zero_read_plus_zero() {
    use visage_face::scan_compare::signed_text;
    assert_eq!(signed_text(-0.001), "+0.00");
    assert_eq!(signed_text(-0.0), "+0.00");
    assert_eq!(signed_text(-0.5), "-0.50");
    assert_eq!(signed_text(1.234), "+1.23");
}
