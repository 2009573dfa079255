//! Automatic segmentation on the default face and both scans, label files, editing.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use visage_face::regions::{
    LabelEdit, LabelFile, LabelHistory, Landmark, MeshContext, PaintDistance, Region, Segmentation,
    segment,
};
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;

fn shared_scan(relative: &str) -> Option<Mesh> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/scans")
        .join(relative);
    if !path.exists() {
        eprintln!(
            "SKIPPED: {} is absent; that scan was not segmented",
            path.display()
        );
        return None;
    }
    Some(Mesh::load(&path).expect("the shared scan loads"))
}

/// Every mesh of the checks: the default face and the two scans (when present).
fn meshes() -> Vec<Mesh> {
    let mut all = vec![default_face()];
    all.extend(shared_scan("leeperrysmith/LeePerrySmith.obj"));
    all.extend(shared_scan("ict/ict_face_head_skin.obj"));
    all
}

struct Checked {
    context: Arc<MeshContext>,
    seg: Segmentation,
}

impl Checked {
    fn new(mesh: Mesh) -> Checked {
        let context = MeshContext::new(Arc::new(mesh));
        let seg =
            segment(&context, None).unwrap_or_else(|e| panic!("{}: {e}", context.mesh().source));
        Checked { context, seg }
    }

    fn mesh(&self) -> &Mesh {
        self.context.mesh()
    }

    fn positions_mm(&self) -> &[Vec3] {
        &self.context.topology().positions_mm
    }

    /// The region of the vertex nearest to a point in millimetres.
    fn region_at_mm(&self, p: Vec3) -> Region {
        let (v, _) = self.context.index().nearest(p).expect("a vertex");
        self.seg.labels.get(v)
    }

    /// The face region most of the vertices within `radius_mm` of a point are in, or
    /// `Outside` where none is: a mouth's corner is where the lip slit ends, and the
    /// vertices nearest it may be the slit's inner surface, which is no region's skin.
    fn face_region_around_mm(&self, p: Vec3, radius_mm: f32) -> Region {
        let mut votes: std::collections::BTreeMap<u8, (usize, Region)> = Default::default();
        for v in self.context.index().within(p, radius_mm) {
            let region = self.seg.labels.get(v);
            if region != Region::Outside {
                votes.entry(region as u8).or_insert((0, region)).0 += 1;
            }
        }
        votes
            .into_values()
            .max_by_key(|(n, _)| *n)
            .map_or(Region::Outside, |(_, r)| r)
    }

    fn landmark_mm(&self, landmark: Landmark) -> Vec3 {
        self.seg
            .landmarks
            .get(landmark)
            .unwrap_or_else(|| panic!("{landmark}"))
            * self.mesh().unit_mm
    }
}

#[test]
fn landmarks_fall_in_their_regions_on_every_face() {
    for mesh in meshes() {
        let c = Checked::new(mesh);
        let name = c.mesh().source.clone();
        assert_eq!(
            c.region_at_mm(c.landmark_mm(Landmark::NoseTip)),
            Region::Nose,
            "{name}: nose tip"
        );
        for corner in [Landmark::LeftMouthCorner, Landmark::RightMouthCorner] {
            assert_eq!(
                c.face_region_around_mm(c.landmark_mm(corner), 3.0),
                Region::Lips,
                "{name}: {corner}"
            );
        }
        assert_eq!(
            c.region_at_mm(c.landmark_mm(Landmark::Chin)),
            Region::Chin,
            "{name}: lowest midline point"
        );
        // 2 cm above the brow line, on the surface.
        let up = (Vec3::Y - c.seg.plane.normal * c.seg.plane.normal.dot(Vec3::Y)).normalize();
        let above = c.landmark_mm(Landmark::Brow) + up * 20.0;
        assert_eq!(
            c.region_at_mm(above),
            Region::Forehead,
            "{name}: 2 cm above the brow"
        );
    }
}

#[test]
fn ears_and_scalp_are_outside() {
    for mesh in meshes() {
        let c = Checked::new(mesh);
        let name = c.mesh().source.clone();
        let eye_y =
            0.5 * (c.landmark_mm(Landmark::LeftEye).y + c.landmark_mm(Landmark::RightEye).y);
        let top = c
            .positions_mm()
            .iter()
            .map(|p| p.y)
            .fold(f32::NEG_INFINITY, f32::max);
        let mut ears = 0;
        for side in [1.0f32, -1.0] {
            // The ear: the most lateral point between 4 cm below and 1 cm above the eyes.
            let ear = c
                .positions_mm()
                .iter()
                .enumerate()
                .filter(|(_, p)| p.y > eye_y - 40.0 && p.y < eye_y + 10.0)
                .max_by(|a, b| {
                    (side * c.seg.plane.distance(*a.1))
                        .total_cmp(&(side * c.seg.plane.distance(*b.1)))
                })
                .map(|(v, _)| v)
                .expect("an ear");
            assert_eq!(
                c.seg.labels.get(ear),
                Region::Outside,
                "{name}: ear on side {side}"
            );
            ears += 1;
        }
        assert_eq!(ears, 2);
        for (v, p) in c.positions_mm().iter().enumerate() {
            if p.y > top - 20.0 {
                assert_eq!(
                    c.seg.labels.get(v),
                    Region::Outside,
                    "{name}: scalp vertex {v}"
                );
            }
        }
    }
}

#[test]
fn left_and_right_halves_of_each_region_match_within_five_percent() {
    for mesh in meshes() {
        let c = Checked::new(mesh);
        let mut halves = [[0.0f64; 2]; 8];
        for t in c.mesh().triangles.iter() {
            let [a, b, d] = t.map(|v| c.positions_mm()[v as usize]);
            let area = f64::from(0.5 * (b - a).cross(d - a).length());
            let side = usize::from(c.seg.plane.distance((a + b + d) / 3.0) < 0.0);
            halves[c.seg.labels.triangle(*t).id() as usize][side] += area;
        }
        for region in Region::ALL.into_iter().skip(1) {
            let [l, r] = halves[region.id() as usize];
            assert!(
                l + r > 0.0,
                "{}: {} is empty",
                c.mesh().source,
                region.name()
            );
            let diff = (l - r).abs() / (0.5 * (l + r));
            eprintln!(
                "{}: {} {:.1} %",
                c.mesh().source,
                region.name(),
                diff * 100.0
            );
            assert!(
                diff <= 0.05,
                "{}: {} halves {l:.0} / {r:.0} mm² differ by {:.1} %",
                c.mesh().source,
                region.name(),
                diff * 100.0
            );
        }
    }
}

#[test]
fn adjusted_landmarks_resegment_and_bad_ones_are_refused() {
    let context = MeshContext::new(Arc::new(default_face()));
    let mesh = context.mesh();
    let first = segment(&context, None).expect("segments");
    // The same landmarks give the same labels.
    let again = segment(&context, Some(&first.landmarks)).expect("segments");
    assert_eq!(again.labels, first.labels);
    // Moving the mouth corners outward 8 mm widens the lips.
    let mut moved = first.landmarks.clone();
    for (landmark, dx) in [
        (Landmark::LeftMouthCorner, 8.0),
        (Landmark::RightMouthCorner, -8.0),
    ] {
        let mut p = moved.get(landmark).expect("corner");
        p.x += dx / mesh.unit_mm;
        moved.insert(landmark, p);
    }
    let wider = segment(&context, Some(&moved)).expect("segments");
    assert!(
        wider.labels.counts()[Region::Lips.id() as usize]
            > first.labels.counts()[Region::Lips.id() as usize]
    );
    // A landmark far off the surface.
    let mut off = first.landmarks.clone();
    off.insert(Landmark::NoseTip, Vec3::new(0.0, 0.0, 10.0));
    let e = segment(&context, Some(&off)).expect_err("off the surface");
    assert!(
        e.to_string().contains("nose_tip") && e.to_string().contains("off the surface"),
        "{e}"
    );
    let mut missing = first.landmarks.clone();
    missing.remove(Landmark::Chin);
    assert!(
        segment(&context, Some(&missing))
            .expect_err("missing")
            .to_string()
            .contains("chin")
    );
}

fn temp_file(dir: &tempfile::TempDir, name: &str, text: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, text).expect("write");
    path
}

#[test]
fn label_files_round_trip_and_bad_ones_give_clear_errors() {
    let context = MeshContext::new(Arc::new(default_face()));
    let mesh = context.mesh();
    let seg = segment(&context, None).expect("segments");
    let file = LabelFile::new(mesh, &seg.labels, &seg.landmarks);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("face.regions.json");
    file.save(&path).expect("saved");
    let (labels, landmarks) = LabelFile::load(&path, mesh).expect("loads");
    assert_eq!(labels, seg.labels);
    assert_eq!(landmarks, seg.landmarks);
    let json: serde_json::Value = serde_json::from_str(&file.to_json()).expect("json");
    for key in ["version", "mesh_fingerprint", "labels_rle", "landmarks"] {
        assert!(json.get(key).is_some(), "{key}");
    }
    // Another mesh.
    let other = visage_mesh::shapes::icosphere(1.0, 2);
    let e = LabelFile::load(&path, &other).expect_err("other mesh");
    assert!(e.to_string().contains("different mesh"), "{e}");
    // Corrupt JSON, wrong length, unknown id, missing landmark.
    let bad = |name: &str, text: String| {
        let p = temp_file(&dir, name, &text);
        LabelFile::load(&p, mesh).expect_err("refused").to_string()
    };
    assert!(bad("corrupt.json", "{\"version\": 1, ".into()).contains("not a label file"));
    let mut short = file.clone();
    short.labels_rle.pop();
    assert!(bad("short.json", short.to_json()).contains("the runs cover"));
    let mut unknown = file.clone();
    unknown.labels_rle[0][0] = 9;
    assert!(bad("unknown.json", unknown.to_json()).contains("unknown region id 9"));
    let mut no_chin = file.clone();
    no_chin.landmarks.remove(Landmark::Chin);
    assert!(bad("nochin.json", no_chin.to_json()).contains("chin"));
    let e = LabelFile::load(&dir.path().join("absent.json"), mesh).expect_err("absent");
    assert!(e.to_string().contains("absent.json"));
}

#[test]
fn the_committed_default_face_labels_match_the_segmentation() {
    let context = MeshContext::new(Arc::new(default_face()));
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../assets/default_face.regions.json");
    let (labels, landmarks) =
        LabelFile::load(&path, context.mesh()).expect("the committed label file loads");
    let seg = segment(&context, Some(&landmarks)).expect("segments");
    assert_eq!(
        labels, seg.labels,
        "re-run `visage regions --out assets/default_face.regions.json`"
    );
}

#[test]
fn painting_filling_mirroring_growing_and_shrinking_are_undoable() {
    let context = MeshContext::new(Arc::new(default_face()));
    let mesh = context.mesh();
    let seg = segment(&context, None).expect("segments");
    let (topology, index) = (context.topology(), context.index());
    let mut labels = seg.labels.clone();
    let mut history = LabelHistory::default();
    let tip = index
        .nearest(seg.landmarks.get(Landmark::NoseTip).expect("tip") * mesh.unit_mm)
        .expect("vertex")
        .0;
    // Geodesic and Euclidean paint: every painted vertex within the radius.
    for distance in [PaintDistance::Geodesic, PaintDistance::Euclidean] {
        let edit = LabelEdit::paint(topology, &labels, tip, 10.0, distance, Region::Cheeks);
        assert!(!edit.is_empty());
        for v in edit.vertices() {
            assert!(topology.positions_mm[v].distance(topology.positions_mm[tip]) <= 10.0 + 1e-3);
        }
    }
    let geodesic = LabelEdit::paint(
        topology,
        &labels,
        tip,
        10.0,
        PaintDistance::Geodesic,
        Region::Cheeks,
    );
    let euclid = LabelEdit::paint(
        topology,
        &labels,
        tip,
        10.0,
        PaintDistance::Euclidean,
        Region::Cheeks,
    );
    assert!(geodesic.len() <= euclid.len());
    history.apply(&mut labels, geodesic);
    assert_eq!(labels.get(tip), Region::Cheeks);
    // Mirror a one-sided dab on the left cheek to the right.
    let cheek = index
        .nearest(
            seg.landmarks.get(Landmark::LeftEye).expect("eye") * mesh.unit_mm
                - Vec3::new(0.0, 25.0, 0.0),
        )
        .expect("vertex")
        .0;
    let dab = LabelEdit::paint(
        topology,
        &labels,
        cheek,
        6.0,
        PaintDistance::Geodesic,
        Region::Chin,
    );
    let mirrored = dab.mirrored(topology, index, &seg.plane, &labels);
    assert!(mirrored.len() > dab.len());
    let right = mirrored
        .vertices()
        .filter(|&v| seg.plane.distance(topology.positions_mm[v]) < 0.0)
        .count();
    assert!(right > 0, "the mirror image lands on the other side");
    history.apply(&mut labels, mirrored);
    // Flood fill the forehead into jaw colour, then grow and shrink the nose.
    let forehead = (0..labels.len())
        .find(|&v| labels.get(v) == Region::Forehead)
        .expect("forehead");
    let fill = LabelEdit::flood_fill(topology, &labels, forehead, Region::JawTemples);
    assert!(fill.len() >= 50);
    history.apply(&mut labels, fill);
    assert_eq!(labels.counts()[Region::Forehead.id() as usize], 0);
    let before_grow = labels.counts()[Region::Nose.id() as usize];
    let grow = LabelEdit::grow(topology, &labels, Region::Nose);
    history.apply(&mut labels, grow);
    let grown = labels.counts()[Region::Nose.id() as usize];
    assert!(grown > before_grow);
    let shrink = LabelEdit::shrink(topology, &labels, Region::Nose);
    history.apply(&mut labels, shrink);
    assert!(labels.counts()[Region::Nose.id() as usize] < grown);
    // Undo everything: back to the segmentation; redo re-applies.
    let mut undone = 0;
    while history.undo(&mut labels).is_some() {
        undone += 1;
    }
    assert_eq!(undone, 5);
    assert_eq!(labels, seg.labels);
    assert_eq!(history.redo(&mut labels).as_deref(), Some("paint cheeks"));
    assert_eq!(labels.get(tip), Region::Cheeks);
}

#[test]
fn landmark_files_read_as_a_map_or_from_a_label_file() {
    use visage_face::regions::{LandmarkFileError, Landmarks};
    let map = Landmarks::from_json(r#"{"nose_tip": [0, 1, 2]}"#).expect("a map");
    assert_eq!(map.get(Landmark::NoseTip), Some(Vec3::new(0.0, 1.0, 2.0)));
    let label_file = Landmarks::from_json(r#"{"version": 1, "landmarks": {"chin": [3, 4, 5]}}"#)
        .expect("a label file's landmarks");
    assert_eq!(
        label_file.get(Landmark::Chin),
        Some(Vec3::new(3.0, 4.0, 5.0))
    );
    assert!(matches!(
        Landmarks::from_json("{"),
        Err(LandmarkFileError::NotJson(_))
    ));
    assert_eq!(
        Landmarks::from_json(r#"{"chin": "here"}"#),
        Err(LandmarkFileError::Shape)
    );
}

#[test]
fn a_landmark_file_with_every_name_round_trips_and_unknown_names_are_kept() {
    use std::collections::BTreeMap;
    use visage_face::regions::Landmarks;
    // Every known name, and names no landmark has (a Farkas label among them): a file
    // written as a map keyed by the names, as every earlier build wrote them.
    let mut named: BTreeMap<String, [f32; 3]> = Landmark::ALL
        .iter()
        .enumerate()
        .map(|(i, l)| (l.name().to_string(), [i as f32, 0.5, -1.25]))
        .collect();
    named.insert("prn".into(), [1.0, 2.0, 3.0]);
    named.insert("aaa_first".into(), [-0.0, 1e-7, 7.0]);
    let text = serde_json::to_string_pretty(&named).expect("json");
    let landmarks = Landmarks::from_json(&text).expect("a landmark file");
    for (i, l) in Landmark::ALL.iter().enumerate() {
        assert_eq!(Landmark::from_name(l.name()), Some(*l));
        assert_eq!(
            landmarks.get(*l),
            Some(Vec3::new(i as f32, 0.5, -1.25)),
            "{l}"
        );
    }
    assert_eq!(landmarks.len(), Landmark::ALL.len() + 2);
    assert_eq!(landmarks.iter().count(), Landmark::ALL.len());
    assert_eq!(landmarks.named()["prn"], Vec3::new(1.0, 2.0, 3.0));
    // Written back byte for byte, in the names' order, the unknown names with the rest.
    assert_eq!(
        serde_json::to_string_pretty(&landmarks).expect("json"),
        text
    );
    // An unknown name is checked against the surface as before, named in the error.
    let context = MeshContext::new(Arc::new(default_face()));
    let first = segment(&context, None).expect("segments");
    let mut with_far = serde_json::to_value(&first.landmarks).expect("json");
    with_far["prn"] = serde_json::json!([0.0, 0.0, 1000.0]);
    let far = Landmarks::from_json(&with_far.to_string()).expect("a landmark file");
    let e = segment(&context, Some(&far)).expect_err("off the surface");
    assert!(e.to_string().contains("'prn'"), "{e}");
    // Near the surface, it is kept through the segmentation.
    let tip = first.landmarks.get(Landmark::NoseTip).expect("a nose tip");
    with_far["prn"] = serde_json::json!(tip.to_array());
    let near = Landmarks::from_json(&with_far.to_string()).expect("a landmark file");
    let kept = segment(&context, Some(&near)).expect("segments");
    assert_eq!(kept.landmarks.named().get("prn"), near.named().get("prn"));
    assert_eq!(kept.labels, first.labels);
}
