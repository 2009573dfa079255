//! Cropping a scan to the face and neck by the face's own frame: the shoulders go, the
//! face stays, in any unit.

use std::path::Path;

use visage_face::cleanup::{CleanOptions, clean, face_box};
use visage_mesh::Mesh;

fn lee_perry_smith() -> Option<Mesh> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/scans/leeperrysmith/LeePerrySmith.obj");
    match Mesh::load(&path) {
        Ok(mesh) => Some(mesh),
        Err(e) => {
            eprintln!("{e}: the scan's crop is not checked");
            None
        }
    }
}

#[test]
fn the_crop_drops_the_shoulders_keeps_the_face_and_ignores_the_unit() {
    let Some(scan) = lee_perry_smith() else {
        return;
    };
    let (inside, note) = face_box(&scan).expect("the scan's face");
    assert!(note.is_none(), "{note:?}");
    let (lo, hi) = scan.bounds();
    // The bust's lowest tenth is shoulders and chest; the top of the head stays.
    let low = lo.y + 0.1 * (hi.y - lo.y);
    let shoulders = scan.positions.iter().filter(|p| p.y < low).count();
    assert!(shoulders > 100);
    assert!(
        scan.positions
            .iter()
            .filter(|p| p.y < low)
            .all(|p| !inside(*p))
    );
    let top = scan
        .positions
        .iter()
        .copied()
        .max_by(|a, b| a.y.total_cmp(&b.y))
        .expect("vertices");
    assert!(inside(top), "the crown is cut");
    let options = CleanOptions {
        min_island_share: None,
        crop_to_face: true,
        max_hole_mm: None,
        target_triangles: None,
    };
    let (cropped, reports) = clean(&scan, &options, |_| {}).expect("cropped");
    assert_eq!(reports.len(), 1);
    let kept = cropped.triangle_count();
    assert!(kept < scan.triangle_count() && kept > scan.triangle_count() / 3);
    // The same head in other units crops alike.
    let mut scaled = scan.clone();
    for p in &mut scaled.positions {
        *p *= 25.0;
    }
    scaled.unit_mm = scan.unit_mm / 25.0;
    let (cropped_scaled, _) = clean(&scaled, &options, |_| {}).expect("cropped");
    let share = cropped_scaled.triangle_count() as f64 / kept as f64;
    assert!((0.99..=1.01).contains(&share), "{share}");
}
