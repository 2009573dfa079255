//! Hand-placed anthropometric landmarks: one placement is one undo step, a session keeps
//! them (label, mm, status) and gives them back over the located ones, and a session
//! written before they existed still opens.

use std::path::Path;
use std::sync::Arc;

use visage_face::anthropometry::{LandmarkId, Placements, Status, locate};
use visage_face::regions::{MeshContext, default_face_regions, symmetry_plane};
use visage_face::sculpt::{History, Sculpt};
use visage_face::session::Session;
use visage_render::shading::ShadingParams;
use visage_render::{Camera, ShadingMode};

fn sculpt() -> Sculpt {
    let mesh = Arc::new(visage_mesh::default_face::default_face());
    let context = MeshContext::new(Arc::clone(&mesh));
    let (labels, landmarks) = default_face_regions(&mesh).expect("committed labels");
    let plane = symmetry_plane(&context, &labels);
    Sculpt::new(context, labels, landmarks, plane)
}

fn session_of(sculpt: &Sculpt) -> Session {
    Session::capture(
        sculpt,
        None,
        Camera::framing(glam::Vec3::ZERO, 150.0),
        &ShadingParams::new(ShadingMode::Phong),
    )
}

fn id(label: &str) -> LandmarkId {
    LandmarkId::from_label(label).expect("a Farkas label")
}

#[test]
fn a_placed_landmark_is_one_undo_step_and_overrides_the_located_one() {
    let mut s = sculpt();
    let located = locate(s.context()).expect("located");
    let prn = located.points[&id("prn")];
    let vertex = prn.vertex.expect("on a vertex") as usize + 7;
    let mut history = History::default();
    let command = s
        .place_landmark(id("prn"), vertex)
        .expect("a vertex of the face");
    history.apply(&mut s, command);
    let shown = s.placements().over(&located);
    let placed = shown.points[&id("prn")];
    assert_eq!(placed.status, Status::Placed);
    assert_eq!(placed.vertex, Some(vertex as u32));
    assert_ne!(placed.position, prn.position);
    // The others are the located ones.
    assert_eq!(shown.points[&id("n")], located.points[&id("n")]);
    assert!(
        s.place_landmark(id("n"), usize::MAX).is_none(),
        "no such vertex"
    );
    history.undo(&mut s);
    assert_eq!(s.placements(), &Placements::default());
    assert_eq!(s.placements().over(&located), located);
    history.redo(&mut s);
    assert_eq!(s.placements().over(&located).points[&id("prn")], placed);
}

#[test]
fn a_session_with_placed_landmarks_round_trips_and_an_older_one_opens_without_them() {
    let mut s = sculpt();
    let mut history = History::default();
    for (label, vertex) in [("prn", 100), ("en_l", 2000)] {
        let command = s.place_landmark(id(label), vertex).expect("a vertex");
        history.apply(&mut s, command);
    }
    let session = session_of(&s);
    assert_eq!(session.anthro_landmarks.len(), 2);
    let saved = session
        .anthro_landmarks
        .iter()
        .find(|p| p.label == "en_l")
        .expect("en_l saved");
    assert_eq!(saved.status, Status::Placed);
    let unit = s.original().unit_mm;
    assert_eq!(saved.mm, (s.original().positions[2000] * unit).to_array());
    let text = session.to_json();
    assert!(text.contains("\"status\": \"placed\""), "{text}");

    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("placed.visage.json");
    session.save(&path).expect("saved");
    let back = Session::load(&path).expect("loads");
    assert_eq!(back, session);
    let restored = back
        .restore(&path, Arc::clone(s.original()))
        .expect("restores");
    assert_eq!(restored.placements(), s.placements());

    // A session written before the field existed.
    let mut old: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    old.as_object_mut()
        .expect("an object")
        .remove("anthro_landmarks");
    let old = Session::parse(Path::new("old.visage.json"), &old.to_string()).expect("parses");
    assert!(old.anthro_landmarks.is_empty());
    let restored = old
        .restore(Path::new("old.visage.json"), Arc::clone(s.original()))
        .expect("restores");
    assert_eq!(restored.placements(), &Placements::default());
}

#[test]
fn a_session_naming_an_unknown_landmark_is_refused_with_its_label() {
    let mut s = sculpt();
    let command = s.place_landmark(id("sn"), 50).expect("a vertex");
    History::default().apply(&mut s, command);
    let mut session = session_of(&s);
    session.anthro_landmarks[0].label = "nose_bridge".into();
    let path = Path::new("bad.visage.json");
    let Err(error) = session.restore(path, Arc::clone(s.original())) else {
        panic!("a session naming an unknown landmark must be refused");
    };
    let error = error.to_string();
    assert!(error.contains("nose_bridge"), "{error}");
}
