//! Scan clean-up on meshes of known shape: islands, holes, simplification.

use glam::Vec3;
use visage_mesh::Mesh;
use visage_mesh::clean::{
    boundary_loops, components, drop_islands, fill_holes, keep_triangles, simplify,
};
use visage_mesh::shapes::icosphere;

/// Two meshes as one (the second's vertices after the first's).
fn merged(a: &Mesh, b: &Mesh) -> Mesh {
    let offset = a.vertex_count() as u32;
    let mut positions = a.positions.clone();
    positions.extend(&b.positions);
    let mut triangles = a.triangles.to_vec();
    triangles.extend(b.triangles.iter().map(|t| t.map(|v| v + offset)));
    Mesh::from_triangles("merged", positions, triangles, 1.0)
}

/// A sphere of radius 50 mm with a cap around +z cut off: one hole, rim about
/// 2π·50·sin(angle).
fn open_sphere(cap_cos: f32) -> Mesh {
    let sphere = icosphere(50.0, 4);
    let keep: Vec<bool> = sphere
        .triangles
        .iter()
        .map(|t| {
            t.iter()
                .all(|&v| sphere.positions[v as usize].normalize().z < cap_cos)
        })
        .collect();
    keep_triangles(&sphere, &keep).expect("most of the sphere")
}

#[test]
fn islands_smaller_than_the_share_go_and_the_largest_stays() {
    let head = icosphere(50.0, 4);
    let mut speck = icosphere(1.0, 1);
    for p in &mut speck.positions {
        *p += Vec3::new(80.0, 0.0, 0.0);
    }
    let mut blob = icosphere(20.0, 3);
    for p in &mut blob.positions {
        *p += Vec3::new(-120.0, 0.0, 0.0);
    }
    let mesh = merged(&merged(&head, &speck), &blob);
    let (component, sizes) = components(&mesh);
    assert_eq!(sizes, [5120, 1280, 80]);
    assert_eq!(
        component[0], 0,
        "the first triangle is the head's, the largest"
    );
    // 80 triangles are 1.6 % of the head's, 1280 are 25 %.
    let (cleaned, report) = drop_islands(&mesh, 0.05);
    assert_eq!(cleaned.triangle_count(), 5120 + 1280);
    assert_eq!(
        cleaned.vertex_count(),
        head.vertex_count() + blob.vertex_count()
    );
    assert!(
        report.summary.contains("3 components"),
        "{}",
        report.summary
    );
    assert!(report.summary.contains("dropped 1"), "{}", report.summary);
    let (all, _) = drop_islands(&mesh, 0.0);
    assert_eq!(all.triangle_count(), mesh.triangle_count());
    let (only_head, _) = drop_islands(&mesh, 0.5);
    assert_eq!(only_head.triangle_count(), 5120);
}

#[test]
fn a_small_hole_is_closed_and_a_large_one_is_left() {
    let mesh = open_sphere(0.95);
    let loops = boundary_loops(&mesh);
    assert_eq!(loops.len(), 1, "one cap cut off");
    // The rim lies at sin(acos(0.95)) · 50 mm ≈ 15.6 mm from the axis: ≈ 98 mm long.
    let (left, report) = fill_holes(&mesh, 60.0);
    assert_eq!(
        left.triangle_count(),
        mesh.triangle_count(),
        "{}",
        report.summary
    );
    let (filled, report) = fill_holes(&mesh, 150.0);
    assert!(boundary_loops(&filled).is_empty(), "{}", report.summary);
    assert_eq!(filled.vertex_count(), mesh.vertex_count() + 1);
    assert_eq!(
        filled.triangle_count(),
        mesh.triangle_count() + loops[0].len()
    );
    // The fan faces outward like the sphere: its triangles' normals point up.
    let centre = filled.positions[mesh.vertex_count()];
    assert!(centre.z > 45.0 && centre.x.abs() < 1.0 && centre.y.abs() < 1.0);
    for t in &filled.triangles[mesh.triangle_count()..] {
        let [a, b, c] = t.map(|v| filled.positions[v as usize]);
        assert!((b - a).cross(c - a).z > 0.0, "a fan triangle faces inward");
    }
}

#[test]
fn simplification_reaches_its_target_and_stays_on_the_surface() {
    let sphere = icosphere(50.0, 5);
    let mut coloured = sphere.clone();
    coloured.vertex_colours = Some(
        sphere
            .positions
            .iter()
            .map(|p| (*p / 100.0 + 0.5).clamp(Vec3::ZERO, Vec3::ONE))
            .collect(),
    );
    let (simple, report) = simplify(&coloured, 2000);
    let n = simple.triangle_count();
    assert!(
        (1800..=2000).contains(&n),
        "{n} triangles: {}",
        report.summary
    );
    assert!(
        boundary_loops(&simple).is_empty(),
        "the sphere stays closed"
    );
    // Vertices are the sphere's own; the triangles' centres lie just inside it.
    for t in simple.triangles.iter() {
        let [a, b, c] = t.map(|v| simple.positions[v as usize]);
        let r = ((a + b + c) / 3.0).length();
        assert!((48.0..=50.01).contains(&r), "a centre at {r} mm");
    }
    // Colours follow their vertices.
    let colours = simple.vertex_colours.as_deref().expect("colours kept");
    for (p, c) in simple.positions.iter().zip(colours) {
        assert!((*c - (*p / 100.0 + 0.5)).length() < 1e-6);
    }
    let (same, _) = simplify(&coloured, 1_000_000);
    assert_eq!(same.triangle_count(), coloured.triangle_count());
}

#[test]
fn simplification_keeps_an_open_edge_where_it_is() {
    let mesh = open_sphere(0.7);
    let rim: Vec<Vec3> = boundary_loops(&mesh)[0]
        .iter()
        .map(|&v| mesh.positions[v as usize])
        .collect();
    let (simple, _) = simplify(&mesh, mesh.triangle_count() / 4);
    let loops = boundary_loops(&simple);
    assert_eq!(loops.len(), 1);
    let kept: Vec<Vec3> = loops[0]
        .iter()
        .map(|&v| simple.positions[v as usize])
        .collect();
    assert_eq!(kept.len(), rim.len(), "the border is locked");
}
