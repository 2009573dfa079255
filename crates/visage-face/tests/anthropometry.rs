//! Farkas's landmarks located on the default face and the scans of `../shared/assets`
//! (skipped with a message where absent), and their files.

use std::sync::Arc;

use glam::Vec3;
use visage_face::anthropometry::{
    AnthroLandmarks, LandmarkFormat, LandmarkId, Point, Side, Status, compare_measurements, locate,
    measurements, read_landmarks, write_landmarks,
};
use visage_face::regions::{MeshContext, SymmetryPlane, segment};
use visage_face::registration::Surface;
use visage_mesh::Mesh;

struct Located {
    name: String,
    context: Arc<MeshContext>,
    plane: SymmetryPlane,
    landmarks: AnthroLandmarks,
}

fn located(name: &str, mesh: Mesh) -> Located {
    let context = MeshContext::new(Arc::new(mesh));
    let seg = segment(&context, None).expect("a face");
    let landmarks = locate(&context).expect("landmarks");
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
        visage_mesh::default_face::default_face(),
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

#[test]
fn midline_landmarks_lie_on_the_surface_on_the_midline_in_order() {
    for face in faces() {
        let surface = Surface::of(&face.context);
        let mut above: Option<(Point, f32)> = None;
        for point in Point::ALL.into_iter().filter(|p| !p.is_paired()) {
            let p = face
                .landmarks
                .midline_mm(point)
                .unwrap_or_else(|| panic!("{}: no {}", face.name, point.name()));
            let to_surface = surface.closest(p).expect("a surface").0.distance(p);
            assert!(
                to_surface <= 0.2,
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
    let face = located("default face", visage_mesh::default_face::default_face());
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

/// A synthetic profile with angles chosen by hand (mm, x = 0 the midline).
fn synthetic() -> AnthroLandmarks {
    let mut l = AnthroLandmarks {
        unit_mm: 1.0,
        ..Default::default()
    };
    let deg = |d: f32| d.to_radians();
    let sn = Vec3::new(0.0, -35.0, 20.0);
    let mid = [
        (Point::Glabella, Vec3::new(0.0, 20.0, 0.0)),
        (Point::Nasion, Vec3::ZERO),
        // 120° from the glabella's direction (straight up) at the nasion.
        (
            Point::Pronasale,
            40.0 * Vec3::new(0.0, deg(120.0).cos(), deg(120.0).sin()),
        ),
        // The columella 30° above forward, the upper lip 15° forward of down: 105°.
        (
            Point::Columella,
            sn + 8.0 * Vec3::new(0.0, deg(30.0).sin(), deg(30.0).cos()),
        ),
        (Point::Subnasale, sn),
        (
            Point::LabialeSuperius,
            sn + 10.0 * Vec3::new(0.0, -deg(75.0).sin(), deg(75.0).cos()),
        ),
        (Point::Stomion, Vec3::new(0.0, -50.0, 18.0)),
        (Point::LabialeInferius, Vec3::new(0.0, -55.0, 21.0)),
        (Point::Pogonion, Vec3::new(0.0, -80.0, 20.0)),
        (Point::Menton, Vec3::new(0.0, -100.0, 10.0)),
    ];
    for (point, p) in mid {
        l.place_mm(LandmarkId { point, side: None }, p);
    }
    for (point, x, y, z) in [
        (Point::Endocanthion, 16.0, 0.0, -5.0),
        (Point::Alare, 17.0, -33.0, 12.0),
        (Point::AlarCrease, 15.0, -33.0, 10.0),
        (Point::Cheilion, 25.0, -50.0, 10.0),
    ] {
        for (side, sign) in [(Side::Left, 1.0), (Side::Right, -1.0)] {
            l.place_mm(
                LandmarkId {
                    point,
                    side: Some(side),
                },
                Vec3::new(sign * x, y, z),
            );
        }
    }
    l
}

/// The angle at `b` between `a` and `c` in the sagittal (y, z) plane, by atan2.
fn profile_angle(a: Vec3, b: Vec3, c: Vec3) -> f64 {
    let (u, v) = ((a.y - b.y, a.z - b.z), (c.y - b.y, c.z - b.z));
    let cross = u.0 * v.1 - u.1 * v.0;
    let dot = u.0 * v.0 + u.1 * v.1;
    f64::from(cross.atan2(dot).abs().to_degrees())
}

#[test]
fn measurements_equal_hand_computed_values_on_a_synthetic_face() {
    let l = synthetic();
    let plane = SymmetryPlane {
        normal: Vec3::X,
        offset: 0.0,
    };
    let got: std::collections::BTreeMap<&str, Option<f64>> = measurements(&l, plane)
        .into_iter()
        .map(|v| (v.measure.key(), v.value))
        .collect();
    let at = |p: Point| l.midline_mm(p).expect("placed");
    let (g, n, prn, cp, sn, ls, sto, li, pg, me) = (
        at(Point::Glabella),
        at(Point::Nasion),
        at(Point::Pronasale),
        at(Point::Columella),
        at(Point::Subnasale),
        at(Point::LabialeSuperius),
        at(Point::Stomion),
        at(Point::LabialeInferius),
        at(Point::Pogonion),
        at(Point::Menton),
    );
    // Signed distance to the E-line prn–pg, negative on the subnasale's side.
    let e_line = |p: Vec3| {
        let (dy, dz) = (pg.y - prn.y, pg.z - prn.z);
        let side = |q: Vec3| (dy * (q.z - prn.z) - dz * (q.y - prn.y)) / (dy * dy + dz * dz).sqrt();
        f64::from(side(p) * -side(sn).signum())
    };
    let crease = Vec3::new(0.0, -33.0, 10.0);
    let expected = [
        ("nasofrontal_angle", 120.0),
        ("nasolabial_angle", 105.0),
        ("nasomental_angle", profile_angle(n, prn, pg)),
        ("facial_convexity", 180.0 - profile_angle(g, sn, pg)),
        (
            "nasofacial_angle",
            profile_angle(g - pg + n, n, prn).min(180.0 - profile_angle(g - pg + n, n, prn)),
        ),
        (
            "goode_ratio",
            f64::from((prn - crease).length() / (prn - n).length()),
        ),
        (
            "middle_to_lower_third",
            f64::from((g - sn).length() / (sn - me).length()),
        ),
        (
            "sn_sto_to_sto_me",
            f64::from((sn - sto).length() / (sto - me).length()),
        ),
        ("upper_lip_to_e_line", e_line(ls)),
        ("lower_lip_to_e_line", e_line(li)),
        ("intercanthal_width", 32.0),
        ("alar_width", 34.0),
        ("mouth_width", 50.0),
    ];
    assert_eq!(profile_angle(cp, sn, ls).round(), 105.0);
    for (key, want) in expected {
        let value = got[key].unwrap_or_else(|| panic!("{key}: no value"));
        assert!(
            (value - want).abs() < 1e-3,
            "{key}: {value} against {want} by hand"
        );
    }
    assert!(
        got["upper_lip_to_e_line"].is_some_and(|d| d < 0.0),
        "the lip is behind the line"
    );
    // A missing landmark leaves its measurements empty, the others stand.
    let mut without = l.clone();
    without.points.remove(&LandmarkId {
        point: Point::Columella,
        side: None,
    });
    let values = measurements(&without, plane);
    let nasolabial = values
        .iter()
        .find(|v| v.measure.key() == "nasolabial_angle")
        .expect("listed");
    assert_eq!(nasolabial.value, None);
    assert_eq!(nasolabial.in_band(), None);
    let frontal = values
        .iter()
        .find(|v| v.measure.key() == "nasofrontal_angle")
        .expect("listed");
    assert_eq!(frontal.in_band(), Some(true), "120° is in 115–130°");
}

#[test]
fn an_edit_moves_the_landmarks_on_its_vertices_and_changes_the_measurements() {
    let face = located("default face", visage_mesh::default_face::default_face());
    let tip = LandmarkId {
        point: Point::Pronasale,
        side: None,
    };
    let vertex = face.landmarks.points[&tip].vertex.expect("on a vertex") as usize;
    let mut edited = (**face.context.mesh()).clone();
    // The tip 3 mm forward along the face's forward axis.
    let forward = face.plane.normal.cross(Vec3::Y).normalize() * -1.0;
    let forward = if forward.dot(Vec3::Z) < 0.0 {
        -forward
    } else {
        forward
    };
    edited.positions[vertex] += forward * (3.0 / edited.unit_mm);
    let after = face.landmarks.on_mesh(face.context.mesh(), &edited);
    let moved = after.mm(tip).expect("tip") - face.landmarks.mm(tip).expect("tip");
    assert!((moved.length() - 3.0).abs() < 1e-3, "the tip moved {moved}");
    let changes = compare_measurements(&face.landmarks, &after, face.plane);
    let change = |key: &str| {
        changes
            .iter()
            .find(|c| c.measure.key() == key)
            .and_then(|c| c.delta())
            .unwrap_or_else(|| panic!("{key}"))
    };
    assert!(
        change("nasofrontal_angle") < -1.0,
        "a more projected tip closes g–n–prn"
    );
    assert!(change("goode_ratio") > 0.0, "and projects more");
    assert_eq!(change("mouth_width"), 0.0);
    assert_eq!(change("intercanthal_width"), 0.0);
}
