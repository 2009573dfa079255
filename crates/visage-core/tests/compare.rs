//! Scan-to-scan registration recovers a known truth: a face moved by a known rigid
//! transform, edited by a procedure of known displacement and roughened by scanner
//! noise is registered back on the stable mask, and the distance map reads the
//! procedure. Bad input gives errors, not maps.

use std::sync::Arc;

use glam::{Mat4, Vec3};
use visage_core::anthropometry::{AnthroLandmarks, locate};
use visage_core::compare::{
    CompareError, Face, MaskPart, RegisterOptions, ScanComparison, ScanRegistration,
    compare_surfaces, mask_vertices, per_vertex_csv, register_scan,
};
use visage_core::mesh::Mesh;
use visage_core::mesh::angle_weighted_normals;
use visage_core::mesh::default_face::default_face;
use visage_core::mesh::subdivide::loop_subdivide;
use visage_core::regions::{Labels, MeshContext, Region, Segmentation, segment};
use visage_core::sculpt::{Procedure, ProcedureKind, Sculpt, measure};

/// A face with its regions and anthropometric landmarks.
struct Scan {
    context: Arc<MeshContext>,
    seg: Segmentation,
    landmarks: AnthroLandmarks,
}

fn scan_of(mesh: Mesh) -> Scan {
    let context = MeshContext::new(Arc::new(mesh));
    let seg = segment(&context, None).expect("segments");
    let landmarks = locate(&context, &seg.labels, &seg.landmarks, seg.plane).expect("landmarks");
    Scan {
        context,
        seg,
        landmarks,
    }
}

/// Gaussian samples from a fixed seed (xorshift and Box–Muller: a test needs no RNG
/// crate).
struct Noise(u64);

impl Noise {
    fn uniform(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) as f32
    }

    fn gaussian(&mut self) -> f32 {
        let (u, v) = (self.uniform().max(1e-9), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f32::consts::TAU * v).cos()
    }
}

/// The truth the recovery test hides in the second scan.
struct Truth {
    /// Maps the edited reference (mm) onto the second scan (mm).
    scan_from_reference: Mat4,
    /// The procedure's displacement along the reference's normals, per vertex, mm.
    signed_mm: Vec<f32>,
    /// The procedure's own volume change over the chin region, ml.
    chin_volume_ml: f64,
}

/// `face` edited by `chin.projection = 4 mm`, moved 15° and 20 mm, with Gaussian noise
/// of σ `noise_mm` on each coordinate.
fn second_scan(face: &Scan, noise_mm: f32) -> (Mesh, Truth) {
    let mut sculpt = Sculpt::new(
        Arc::clone(&face.context),
        face.seg.labels.clone(),
        face.seg.landmarks.clone(),
        face.seg.plane,
    );
    let mut chin = Procedure::new(ProcedureKind::Chin);
    chin.set("projection", 4.0).expect("in range");
    sculpt.procedures = vec![chin];
    sculpt.update_procedures();
    let m = measure(&sculpt);
    let scan_from_reference = Mat4::from_translation(Vec3::new(12.0, -10.0, 12.5))
        * Mat4::from_axis_angle(Vec3::new(0.3, 1.0, 0.2).normalize(), 15f32.to_radians());
    let mut noise = Noise(0x9e37_79b9_7f4a_7c15);
    let mesh = face.context.mesh();
    let positions: Vec<Vec3> = sculpt
        .current_mm()
        .iter()
        .map(|p| {
            let jitter = Vec3::new(noise.gaussian(), noise.gaussian(), noise.gaussian());
            (scan_from_reference.transform_point3(*p) + jitter * noise_mm) / mesh.unit_mm
        })
        .collect();
    let mut scan = (**mesh).clone();
    scan.normals = angle_weighted_normals(&positions, &scan.triangles);
    scan.positions = positions;
    scan.source = "second scan".into();
    (
        scan,
        Truth {
            scan_from_reference,
            signed_mm: m.signed_mm,
            chin_volume_ml: m
                .regions
                .iter()
                .find(|r| r.id == Region::Chin.id())
                .map_or(0.0, |r| r.volume_change_ml),
        },
    )
}

fn region(c: &ScanComparison, r: Region) -> visage_core::compare::RegionDistance {
    *c.regions
        .iter()
        .find(|d| d.region == r)
        .unwrap_or_else(|| panic!("{r:?} measured"))
}

fn register(a: &Scan, b: &Scan, parts: &[MaskPart]) -> Result<ScanRegistration, CompareError> {
    let reference = Face::of(&a.context, &a.landmarks);
    let scan = Face::of(&b.context, &b.landmarks);
    let mask = mask_vertices(
        reference.positions_mm,
        &a.seg.labels,
        &a.landmarks,
        a.seg.plane,
        parts,
    );
    register_scan(
        &reference,
        &scan,
        &mask,
        "test mask",
        &RegisterOptions::default(),
    )
}

#[test]
fn registration_on_the_stable_mask_recovers_a_known_transform_and_the_procedure() {
    // The default face subdivided twice: 68k vertices, as dense as a scan (at 17k
    // the noise's own mean over the chin's 471 vertices is 3 % of its volume).
    let a = scan_of(loop_subdivide(&loop_subdivide(&default_face())));
    let (mesh, truth) = second_scan(&a, 0.2);
    let b = scan_of(mesh);
    let started = std::time::Instant::now();
    let registration = register(&a, &b, &MaskPart::DEFAULT).expect("registers");
    let reference = Face::of(&a.context, &a.landmarks);
    let scan = Face::of(&b.context, &b.landmarks);
    let c = compare_surfaces(
        &reference,
        &a.seg.labels,
        &scan,
        registration.reference_from_scan,
    );
    eprintln!(
        "{} vertices, mask {}: {} ICP iterations, RMS {:.3} mm, landmark fit {:?}; {:.2} s",
        a.context.topology().len(),
        registration.mask_vertices,
        registration.icp.iterations,
        registration.icp.rms_mm,
        registration.landmarks,
        started.elapsed().as_secs_f32()
    );
    // The registration undoes the truth: E = reference_from_scan · scan_from_reference
    // is the identity, to 0.2° and 0.3 mm at the face.
    let error = registration.reference_from_scan * truth.scan_from_reference;
    let (_, rotation, _) = error.to_scale_rotation_translation();
    let angle_deg = rotation.to_axis_angle().1.to_degrees();
    // The translation is read at the face's centre (its regions' centroid).
    let face: Vec<Vec3> = (0..a.seg.labels.len())
        .filter(|&v| a.seg.labels.get(v) != Region::Outside)
        .map(|v| reference.positions_mm[v])
        .collect();
    let centre = face.iter().fold(Vec3::ZERO, |s, p| s + *p) / face.len() as f32;
    let shift_mm = error.transform_point3(centre).distance(centre);
    eprintln!("recovered to {angle_deg:.4}° and {shift_mm:.4} mm");
    assert!(angle_deg.abs() < 0.2, "rotation off by {angle_deg}°");
    assert!(shift_mm < 0.3, "translation off by {shift_mm} mm");
    // The distance map reads the procedure.
    let chin: Vec<usize> = (0..a.seg.labels.len())
        .filter(|&v| a.seg.labels.get(v) == Region::Chin && !c.signed_mm[v].is_nan())
        .collect();
    let rms = (chin
        .iter()
        .map(|&v| (c.signed_mm[v] - truth.signed_mm[v]).powi(2))
        .sum::<f32>()
        / chin.len() as f32)
        .sqrt();
    let (chin_d, forehead) = (region(&c, Region::Chin), region(&c, Region::Forehead));
    let volume_ml = chin_d.volume_ml;
    eprintln!(
        "chin: RMS against the truth {rms:.3} mm, {chin_d:?}; forehead {forehead:?}; volume {volume_ml:.3} ml against the procedure's {:.3} ml; coverage {:.3}",
        truth.chin_volume_ml, c.coverage
    );
    let truth_peak = chin
        .iter()
        .map(|&v| truth.signed_mm[v])
        .fold(0.0f32, |m, d| if d.abs() > m.abs() { d } else { m });
    eprintln!(
        "truth: chin peak {truth_peak:.3} mm, volume {:.3} ml",
        truth.chin_volume_ml
    );
    assert!(rms < 0.3, "chin distance off the truth by {rms} mm RMS");
    assert!(
        (chin_d.peak_mm - 4.0).abs() <= 0.3,
        "the chin's peak reads {}",
        chin_d.peak_mm
    );
    assert!(
        forehead.mean_mm.abs() <= 0.2,
        "the forehead reads {}",
        forehead.mean_mm
    );
    assert!(
        ((volume_ml - truth.chin_volume_ml) / truth.chin_volume_ml).abs() <= 0.05,
        "volume {volume_ml} ml against {} ml",
        truth.chin_volume_ml
    );
    let csv = per_vertex_csv(&reference, &a.seg.labels, &c);
    assert_eq!(csv.lines().count(), reference.positions_mm.len() + 1);
    assert!(
        csv.lines()
            .any(|l| l.ends_with(",chin") && !l.contains(",,"))
    );
}

#[test]
fn bad_input_gives_errors_not_maps() {
    let a = scan_of(default_face());
    let (mesh, _) = second_scan(&a, 0.0);
    let b = scan_of(mesh);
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
    // Too few landmarks.
    let mut two = b.landmarks.clone();
    let keep: Vec<_> = two.points.keys().take(2).copied().collect();
    two.points.retain(|id, _| keep.contains(id));
    let mask = mask_vertices(
        reference.positions_mm,
        &a.seg.labels,
        &a.landmarks,
        a.seg.plane,
        &MaskPart::DEFAULT,
    );
    let few = Face::of(&b.context, &two);
    let err = register_scan(
        &reference,
        &few,
        &mask,
        "default",
        &RegisterOptions::default(),
    )
    .expect_err("too few landmarks");
    assert!(
        matches!(err, CompareError::TooFewLandmarks { found: 2, .. }),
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
    // A scan that does not overlap: far away, and no landmarks to bring it back.
    let mut far = (**b.context.mesh()).clone();
    for p in &mut far.positions {
        *p += Vec3::new(0.0, 0.0, 400.0 / far.unit_mm);
    }
    let far = MeshContext::new(Arc::new(far));
    let apart = Face::of(&far, &b.landmarks);
    let blind = RegisterOptions {
        use_landmarks: false,
        ..RegisterOptions::default()
    };
    let err = register_scan(&reference, &apart, &mask, "default", &blind).expect_err("apart");
    assert!(matches!(err, CompareError::NoOverlap { .. }), "{err}");
}

#[test]
fn the_stable_mask_is_the_forehead_the_nose_bridge_and_the_temples() {
    let a = scan_of(default_face());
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
