//! Asymmetry against the registered mirror: nothing on a mirror-symmetric head, the
//! augmentation's height on a one-sided cheek augmentation.

use std::sync::Arc;

use glam::Vec3;
use visage_face::anthropometry::asymmetry;
use visage_face::regions::{Labels, MeshContext, Region, SymmetryPlane};
use visage_mesh::Mesh;
use visage_mesh::shapes::icosphere;

/// An ellipsoidal head 140 × 200 × 180 mm, mirror-symmetric across x = 0 (the
/// icosphere's vertices are), with the front labelled cheeks to the sides and nose in
/// the middle.
fn head() -> (Mesh, Labels) {
    let mut mesh = icosphere(1.0, 5);
    let radii = Vec3::new(70.0, 100.0, 90.0);
    for (p, n) in mesh.positions.iter_mut().zip(mesh.normals.iter_mut()) {
        *p *= radii;
        *n = (*n / radii).normalize();
    }
    let ids = mesh
        .positions
        .iter()
        .map(|p| match (p.z > 0.0, p.x.abs() > 25.0) {
            (false, _) => Region::Outside.id(),
            (true, true) => Region::Cheeks.id(),
            (true, false) => Region::Nose.id(),
        })
        .collect();
    let n = mesh.positions.len();
    (mesh, Labels::new(ids, n).expect("labels"))
}

const PLANE: SymmetryPlane = SymmetryPlane {
    normal: Vec3::X,
    offset: 0.0,
};

#[test]
fn a_mirror_symmetric_head_has_no_asymmetry() {
    let (mesh, labels) = head();
    let context = MeshContext::new(Arc::new(mesh));
    let a = asymmetry(&context, &labels, PLANE);
    eprintln!(
        "symmetric: RMS {:.4} mm, p95 {:.4} mm, {:?}",
        a.rms_mm, a.p95_mm, a.registration
    );
    assert!(a.rms_mm < 0.05, "RMS {} mm", a.rms_mm);
    assert!(
        a.signed_mm.iter().any(|d| d.is_nan()),
        "the back is not measured"
    );
}

#[test]
fn a_one_sided_cheek_augmentation_reads_its_height() {
    let (mut mesh, labels) = head();
    // 3 mm out along the normals, a Gaussian of 15 mm around a point of the left cheek.
    let centre = Vec3::new(45.0, 0.0, 90.0 * (1.0f32 - (45.0f32 / 70.0).powi(2)).sqrt());
    let mut top = (0usize, 0.0f32);
    for v in 0..mesh.positions.len() {
        let p = mesh.positions[v];
        if p.x <= 0.0 {
            continue;
        }
        let bump = 3.0 * (-(p - centre).length_squared() / (2.0 * 15.0 * 15.0)).exp();
        mesh.positions[v] += mesh.normals[v] * bump;
        if bump > top.1 {
            top = (v, bump);
        }
    }
    let context = MeshContext::new(Arc::new(mesh));
    let a = asymmetry(&context, &labels, PLANE);
    let cheeks = a
        .regions
        .iter()
        .find(|(r, _)| *r == Region::Cheeks)
        .map(|(_, s)| *s)
        .expect("cheeks");
    eprintln!(
        "cheek augmentation: cheeks {cheeks:?}, at the bump's top {:.3} mm (bump {:.3}), {:?}",
        a.signed_mm[top.0], top.1, a.registration
    );
    assert!(
        (cheeks.peak_mm.abs() - 3.0).abs() <= 0.3,
        "the cheeks' peak reads {}",
        cheeks.peak_mm
    );
    assert!(
        (a.signed_mm[top.0] - 3.0).abs() <= 0.3,
        "the augmented side stands out {}",
        a.signed_mm[top.0]
    );
    let nose = a
        .regions
        .iter()
        .find(|(r, _)| *r == Region::Nose)
        .map(|(_, s)| *s)
        .expect("nose");
    assert!(nose.rms_mm < 0.2, "the untouched middle reads {nose:?}");
}
