//! Farkas's landmarks located on the default face and the scans of `../shared/assets`
//! (skipped with a message where absent), and their files.

use std::sync::Arc;

use glam::Vec3;
use visage_core::anthropometry::{
    AnthroLandmarks, LandmarkFormat, LandmarkId, Point, Side, Status, locate, read_landmarks,
    write_landmarks,
};
use visage_core::mesh::Mesh;
use visage_core::regions::{MeshContext, SymmetryPlane, segment};

struct Located {
    name: String,
    context: Arc<MeshContext>,
    plane: SymmetryPlane,
    landmarks: AnthroLandmarks,
}

fn located(name: &str, mesh: Mesh) -> Located {
    let context = MeshContext::new(Arc::new(mesh));
    let seg = segment(&context, None).expect("a face");
    let landmarks = locate(&context, &seg.labels, &seg.landmarks, seg.plane).expect("landmarks");
    eprintln!("{name}:");
    for (id, l) in &landmarks.points {
        let p = l.position * landmarks.unit_mm;
        eprintln!(
            "  {:6} {:?} at ({:.1}, {:.1}, {:.1}) mm, {:.1} mm off the plane",
            id.label(),
            l.status,
            p.x,
            p.y,
            p.z,
            seg.plane.distance(p)
        );
    }
    Located {
        name: name.to_string(),
        context,
        plane: seg.plane,
        landmarks,
    }
}

/// The default face and whichever scans `../shared/assets/scans` has.
fn faces() -> Vec<Located> {
    let mut out = vec![located(
        "default face",
        visage_core::mesh::default_face::default_face(),
    )];
    let scans =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets/scans");
    for (name, file) in [
        ("Lee Perry-Smith", "leeperrysmith/LeePerrySmith.obj"),
        ("ICT FaceKit", "ict/ict_face_head_skin.obj"),
    ] {
        let path = scans.join(file);
        match Mesh::load(&path) {
            Ok(mesh) => out.push(located(name, mesh)),
            Err(e) => eprintln!(
                "{} is absent ({e}): its landmarks are not checked",
                path.display()
            ),
        }
    }
    out
}

const MIDLINE: [Point; 12] = [
    Point::Glabella,
    Point::Nasion,
    Point::Pronasale,
    Point::Columella,
    Point::Subnasale,
    Point::LabialeSuperius,
    Point::Stomion,
    Point::LabialeInferius,
    Point::Sublabiale,
    Point::Pogonion,
    Point::Gnathion,
    Point::Menton,
];

#[test]
fn midline_landmarks_lie_on_the_surface_on_the_midline_in_order() {
    for face in faces() {
        let index = face.context.index();
        let mut above: Option<(Point, f32)> = None;
        for point in MIDLINE {
            let p = face
                .landmarks
                .midline_mm(point)
                .unwrap_or_else(|| panic!("{}: no {}", face.name, point.name()));
            let (_, to_surface) = index.nearest(p).expect("a vertex");
            assert!(
                to_surface <= 3.0,
                "{}: {} is {to_surface} mm off the surface",
                face.name,
                point.name()
            );
            let off_plane = face.plane.distance(p).abs();
            assert!(
                off_plane <= 3.0,
                "{}: {} is {off_plane} mm off the midline",
                face.name,
                point.name()
            );
            // Top to bottom along the face's up axis (nasion and glabella, the columella
            // and the tip may share a height within a millimetre or two).
            let up = face.plane_up(p);
            if let Some((previous, height)) = above {
                assert!(
                    up <= height + 2.0,
                    "{}: {} ({up:.1}) is above {} ({height:.1})",
                    face.name,
                    point.name(),
                    previous.name()
                );
            }
            above = Some((point, up));
        }
        let found = face
            .landmarks
            .points
            .values()
            .filter(|l| l.status == Status::Found)
            .count();
        assert!(found >= 12, "{}: only {found} landmarks found", face.name);
    }
}

impl Located {
    /// Height along the face's up axis (the frame's, approximately world up).
    fn plane_up(&self, p: Vec3) -> f32 {
        let n = self.plane.normal;
        (Vec3::Y - n * n.dot(Vec3::Y)).normalize_or(Vec3::Y).dot(p)
    }
}

#[test]
fn paired_landmarks_mirror_each_other() {
    for face in faces() {
        let mut pairs = 0;
        for point in Point::ALL.into_iter().filter(|p| p.is_paired()) {
            let id = |side| LandmarkId {
                point,
                side: Some(side),
            };
            match (
                face.landmarks.mm(id(Side::Left)),
                face.landmarks.mm(id(Side::Right)),
            ) {
                (Some(l), Some(r)) => {
                    let mirrored = l - 2.0 * face.plane.distance(l) * face.plane.normal;
                    let apart = (mirrored - r).length();
                    assert!(
                        apart <= 4.0,
                        "{}: {} left and right are {apart} mm from mirror images",
                        face.name,
                        point.name()
                    );
                    // The left one on the left.
                    assert!(
                        face.plane.distance(l) * face.plane.distance(r) < 0.0,
                        "{}: {}",
                        face.name,
                        point.name()
                    );
                    pairs += 1;
                }
                (None, None) => eprintln!("{}: {} not found", face.name, point.name()),
                (l, r) => panic!(
                    "{}: {} found on one side only ({l:?}, {r:?})",
                    face.name,
                    point.name()
                ),
            }
        }
        assert!(pairs >= 5, "{}: only {pairs} pairs", face.name);
    }
}

#[test]
fn a_landmark_moved_by_hand_round_trips_through_every_file_format() {
    let face = located(
        "default face",
        visage_core::mesh::default_face::default_face(),
    );
    let mut landmarks = face.landmarks.clone();
    let tip = LandmarkId {
        point: Point::Pronasale,
        side: None,
    };
    let moved = landmarks.mm(tip).expect("a tip") + Vec3::new(1.234_5, -0.5, 2.0);
    landmarks.place_mm(tip, moved);
    assert_eq!(landmarks.points[&tip].status, Status::Placed);
    for format in [
        LandmarkFormat::Csv,
        LandmarkFormat::Fcsv,
        LandmarkFormat::Pp,
    ] {
        let text = write_landmarks(&landmarks, format, "default face");
        let back = read_landmarks(&text, format, landmarks.unit_mm).expect("reads back");
        assert_eq!(back.points.len(), landmarks.points.len(), "{format:?}");
        for (id, l) in &landmarks.points {
            let (a, b) = (
                l.position * landmarks.unit_mm,
                back.mm(*id).expect("the same landmark"),
            );
            assert!(
                (a - b).length() <= 1e-4,
                "{format:?}: {} moved {} mm",
                id.label(),
                (a - b).length()
            );
        }
        assert!((back.mm(tip).expect("tip") - moved).length() <= 1e-4);
    }
}

#[test]
fn bad_landmark_files_say_what_is_wrong_and_where() {
    let read = |text: &str, format| {
        read_landmarks(text, format, 1.0)
            .map(|_| ())
            .map_err(|e| e.to_string())
    };
    let csv = LandmarkFormat::Csv;
    assert!(
        read("name,x,y,z\nprn,1,2,3\nnose,1,2,3\n", csv)
            .is_err_and(|e| e.contains("line 3") && e.contains("nose"))
    );
    assert!(read("prn,1,2,zz\n", csv).is_err_and(|e| e.contains("line 1") && e.contains("zz")));
    assert!(read("prn,1,2,inf\n", csv).is_err_and(|e| e.contains("finite")));
    assert!(read("prn,1,2\n", csv).is_err_and(|e| e.contains("fields")));
    assert!(read("prn,1,2,3\nPRN,1,2,3\n", csv).is_err_and(|e| e.contains("twice")));
    assert!(read("name,x,y,z\n", csv).is_err_and(|e| e.contains("no landmarks")));
    assert!(
        read("# CoordinateSystem = RAS\nid,1,2,3\n", LandmarkFormat::Fcsv)
            .is_err_and(|e| e.contains("fields"))
    );
    assert!(
        read(
            "<PickedPoints>\n<point x=\"1\" y=\"a\" z=\"3\" name=\"prn\"/>\n",
            LandmarkFormat::Pp
        )
        .is_err_and(|e| e.contains("line 2"))
    );
    // Slicer's LPS: x and y flip into the RAS written.
    let lps = "# CoordinateSystem = LPS\nvtkMRMLMarkupsFiducialNode_0,1,2,3,0,0,0,1,1,1,0,prn,,\n";
    let l = read_landmarks(lps, LandmarkFormat::Fcsv, 1.0).expect("reads");
    assert_eq!(
        l.midline_mm(Point::Pronasale),
        Some(Vec3::new(-1.0, -2.0, 3.0))
    );
    // MeshLab's unticked points are skipped; its coordinates are mesh units.
    let pp = "<point x=\"1\" y=\"2\" z=\"3\" active=\"1\" name=\"sn\"/>\n<point x=\"1\" y=\"2\" z=\"3\" active=\"0\" name=\"prn\"/>\n";
    let l = read_landmarks(pp, LandmarkFormat::Pp, 10.0).expect("reads");
    assert_eq!(l.points.len(), 1);
    assert_eq!(
        l.midline_mm(Point::Subnasale),
        Some(Vec3::new(10.0, 20.0, 30.0))
    );
}
