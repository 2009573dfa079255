//! Registration: closest points on triangles, the rigid fit, and ICP recovering a known
//! rigid transform of the default face.

use std::sync::Arc;

use glam::{Mat4, Quat, Vec3};
use visage_face::regions::MeshContext;
use visage_face::registration::{
    Surface, closest_on_triangle, icp_point_to_plane, rigid_fit, similarity_fit,
};

#[test]
fn the_closest_point_on_a_triangle_is_in_its_face_on_an_edge_or_at_a_corner() {
    let (a, b, c) = (Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 2.0);
    // Above the face: straight down.
    assert_eq!(
        closest_on_triangle(Vec3::new(0.5, 0.5, 3.0), a, b, c),
        Vec3::new(0.5, 0.5, 0.0)
    );
    // Beyond a corner.
    assert_eq!(closest_on_triangle(Vec3::new(-1.0, -1.0, 1.0), a, b, c), a);
    assert_eq!(closest_on_triangle(Vec3::new(5.0, -1.0, 0.0), a, b, c), b);
    // Beyond the long edge: its midpoint.
    let q = closest_on_triangle(Vec3::new(2.0, 2.0, 0.0), a, b, c);
    assert!((q - Vec3::new(1.0, 1.0, 0.0)).length() < 1e-6, "{q}");
    // Beyond the edge on the x axis.
    assert_eq!(
        closest_on_triangle(Vec3::new(1.0, -3.0, 0.0), a, b, c),
        Vec3::new(1.0, 0.0, 0.0)
    );
}

/// A rotation of `deg` about a tilted axis and a translation, as a transform.
fn known(deg: f32, shift_mm: Vec3) -> Mat4 {
    let axis = Vec3::new(0.3, 1.0, 0.2).normalize();
    Mat4::from_translation(shift_mm)
        * Mat4::from_quat(Quat::from_axis_angle(axis, deg.to_radians()))
}

/// The rotation angle (degrees) and translation (mm) between two rigid transforms.
fn apart(a: Mat4, b: Mat4) -> (f32, f32) {
    let d = a * b.inverse();
    let (_, r, t) = d.to_scale_rotation_translation();
    (r.angle_between(Quat::IDENTITY).to_degrees(), t.length())
}

#[test]
fn the_rigid_fit_recovers_a_known_transform_exactly() {
    let points: Vec<Vec3> = (0..200)
        .map(|i| {
            let t = i as f32;
            Vec3::new(
                (t * 0.37).sin() * 50.0,
                (t * 0.11).cos() * 80.0,
                (t * 0.53).sin() * 30.0,
            )
        })
        .collect();
    let truth = known(15.0, Vec3::new(12.0, -8.0, 14.0));
    let moved: Vec<Vec3> = points.iter().map(|p| truth.transform_point3(*p)).collect();
    let fit = rigid_fit(&points, &moved);
    let (deg, mm) = apart(fit, truth);
    assert!(deg < 1e-3 && mm < 1e-3, "{deg}° {mm} mm off");
}

#[test]
fn icp_recovers_a_known_rigid_transform_of_the_default_face() {
    let mesh = Arc::new(visage_mesh::default_face::default_face());
    let context = MeshContext::new(Arc::clone(&mesh));
    let topology = context.topology();
    let target = Surface::of(&context);
    // The face moved by 8° and 10 mm: ICP must bring it back.
    let truth = known(8.0, Vec3::new(6.0, -5.0, 6.0));
    let moved: Vec<Vec3> = topology
        .positions_mm
        .iter()
        .step_by(3)
        .map(|p| truth.transform_point3(*p))
        .collect();
    let started = std::time::Instant::now();
    let result = icp_point_to_plane(&moved, &target, Mat4::IDENTITY, 100);
    let (deg, mm) = apart(result.transform, truth.inverse());
    eprintln!(
        "ICP: {} iterations, RMS {:.4} mm, {deg:.4}° and {mm:.4} mm from the truth, {:.0} ms",
        result.iterations,
        result.rms_mm,
        started.elapsed().as_secs_f64() * 1e3
    );
    assert!(result.converged, "{result:?}");
    assert!(deg < 0.2 && mm < 0.3, "{deg}° {mm} mm from the truth");
    assert!(result.rms_mm < 0.1, "RMS {}", result.rms_mm);
}

#[test]
fn a_similarity_fit_recovers_a_known_scale() {
    let from: Vec<Vec3> = (0..12)
        .map(|i| {
            let t = i as f32;
            Vec3::new(t.sin() * 40.0, t.cos() * 30.0 + t, (t * 0.7).sin() * 20.0)
        })
        .collect();
    let truth = known(12.0, Vec3::new(3.0, 4.0, -5.0)) * Mat4::from_scale(Vec3::splat(1.25));
    let to: Vec<Vec3> = from.iter().map(|p| truth.transform_point3(*p)).collect();
    let (fit, scale) = similarity_fit(&from, &to, true);
    assert!((scale - 1.25).abs() < 1e-4, "scale {scale}");
    for (p, q) in from.iter().zip(&to) {
        assert!(fit.transform_point3(*p).distance(*q) < 1e-3);
    }
    let (_, rigid_scale) = similarity_fit(&from, &to, false);
    assert_eq!(rigid_scale, 1.0);
}
