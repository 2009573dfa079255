//! The surgical mock-up: brushes, presets, measurements, history and sessions.

use std::sync::Arc;
use std::time::{Duration, Instant};

use glam::Vec3;
use proptest::prelude::*;
use visage_face::regions::{
    LabelEdit, Labels, Landmark, Landmarks, MeshContext, PaintDistance, Region, SymmetryPlane,
    default_face_regions, segment,
};
use visage_face::sculpt::{
    Brush, Command, FacePoint, History, Procedure, ProcedureKind, RegionMask, Sculpt, Tool, measure,
};
use visage_face::session::{Autosave, Session, save_atomically};
use visage_mesh::Mesh;
use visage_mesh::angle_weighted_normals;
use visage_mesh::default_face::default_face;
use visage_render::{Camera, ShadingMode};

fn face() -> Sculpt {
    let context = MeshContext::new(Arc::new(default_face()));
    let (labels, landmarks) = default_face_regions(context.mesh()).expect("committed labels");
    let plane = visage_face::regions::symmetry_plane(&context, &labels);
    Sculpt::new(context, labels, landmarks, plane)
}

fn landmark_vertex(s: &Sculpt, landmark: Landmark) -> usize {
    let p = s.landmarks().get(landmark).expect("landmark") * s.original().unit_mm;
    (0..s.vertex_count())
        .min_by(|&a, &b| {
            s.original_mm()[a]
                .distance(p)
                .total_cmp(&s.original_mm()[b].distance(p))
        })
        .expect("vertex")
}

fn with(kind: ProcedureKind, key: &str, value: f32) -> Sculpt {
    let mut s = face();
    let mut p = Procedure::new(kind);
    p.set(key, value).expect("in range");
    s.set_procedures(vec![p]);
    s
}

fn shift(s: &Sculpt, v: usize) -> Vec3 {
    s.current_mm()[v] - s.original_mm()[v]
}

#[test]
fn every_preset_stays_in_its_region_and_margin_is_symmetric_and_reaches_its_size() {
    for kind in ProcedureKind::ALL {
        for spec in kind.params() {
            let value = if spec.unit == "mm" {
                spec.max.min(4.0)
            } else {
                10.0
            };
            let s = with(kind, spec.key, value);
            let region = kind.region();
            let inside: Vec<Vec3> = (0..s.vertex_count())
                .filter(|&v| s.region(v) == region)
                .map(|v| s.original_mm()[v])
                .collect();
            let mut max = 0.0f32;
            for v in 0..s.vertex_count() {
                let d = shift(&s, v);
                max = max.max(d.length());
                if d.length() > 1e-6 && s.region(v) != region {
                    let near = inside
                        .iter()
                        .map(|p| p.distance(s.original_mm()[v]))
                        .fold(f32::INFINITY, f32::min);
                    assert!(
                        near <= kind.feather_mm() + 1e-3,
                        "{kind}.{}: vertex {v} moved {near:.1} mm outside",
                        spec.key
                    );
                }
                // Mirror partners move as mirror images.
                let m = s.mirror_partner(v);
                if s.mirror_partner(m) == v {
                    let image =
                        s.plane.mirror(s.original_mm()[v] + d) - s.plane.mirror(s.original_mm()[v]);
                    assert!(
                        (shift(&s, m) - image).length() < 1e-4,
                        "{kind}.{}: vertex {v} and its mirror {m}: {} {} vs {} {}; {:?} {:?} plane {:?}",
                        spec.key,
                        d,
                        s.region(v).name(),
                        shift(&s, m),
                        s.region(m).name(),
                        s.original_mm()[v],
                        s.original_mm()[m],
                        s.plane
                    );
                }
            }
            assert!(max > 0.0, "{kind}.{} moves nothing", spec.key);
            if spec.unit == "mm" {
                assert!(
                    (max - value).abs() <= 0.1 * value,
                    "{kind}.{}={value} mm: max displacement {max:.2} mm",
                    spec.key
                );
            }
        }
    }
}

#[test]
fn a_two_millimetre_hump_reduction_removes_two_millimetres_from_the_nose() {
    let s = with(ProcedureKind::Rhinoplasty, "hump", 2.0);
    let m = measure(&s);
    assert!(
        (m.max_displacement_mm - 2.0).abs() <= 0.2,
        "{}",
        m.max_displacement_mm
    );
    let nose = &m.regions[Region::Nose.id() as usize];
    assert!(
        nose.volume_change_ml < 0.0,
        "a reduction removes volume: {}",
        nose.volume_change_ml
    );
    for r in &m.regions {
        if r.id != Region::Nose.id() {
            assert!(
                r.volume_change_ml.abs() < 0.2 * nose.volume_change_ml.abs(),
                "{}: {}",
                r.name,
                r.volume_change_ml
            );
        }
    }
    // The dorsum moved back, along −forward.
    let tip = landmark_vertex(&s, Landmark::Nasion);
    assert!(shift(&s, tip).length() < 2.0);
}

/// A smooth radial bump on a sphere cap: its volume against the exact integral
/// `(2π/3) ∫ ((R + d(θ))³ − R³) sin θ dθ`.
#[test]
fn the_volume_of_a_known_bump_on_a_sphere_matches_the_integral() {
    let mut mesh = visage_mesh::shapes::icosphere(1.0, 5);
    mesh.unit_mm = 50.0;
    let (r, h, alpha) = (50.0f64, 3.0f64, 0.6f64);
    let bump = |theta: f64| {
        if theta < alpha {
            h * (1.0 - (theta / alpha).powi(2)).powi(2)
        } else {
            0.0
        }
    };
    let n = mesh.positions.len();
    let labels = Labels::new(vec![Region::Cheeks.id(); n], n).expect("labels");
    let plane = SymmetryPlane {
        normal: Vec3::X,
        offset: 0.0,
    };
    let mut s = Sculpt::new(
        MeshContext::new(Arc::new(mesh)),
        labels,
        Landmarks::default(),
        plane,
    );
    let displacement: Vec<Vec3> = s
        .original_mm()
        .iter()
        .map(|p| {
            let u = p.normalize();
            let theta = f64::from(u.z.clamp(-1.0, 1.0)).acos();
            u * bump(theta) as f32
        })
        .collect();
    s.set_displacement(displacement);
    let m = measure(&s);
    let steps = 200_000;
    let exact: f64 = (0..steps)
        .map(|i| {
            let theta = (i as f64 + 0.5) / steps as f64 * alpha;
            ((r + bump(theta)).powi(3) - r.powi(3)) * theta.sin() * (alpha / steps as f64)
        })
        .sum::<f64>()
        * 2.0
        * std::f64::consts::PI
        / 3.0
        / 1000.0;
    assert!(
        (m.volume_change_ml - exact).abs() <= 0.02 * exact,
        "{} ml vs {exact} ml",
        m.volume_change_ml
    );
}

#[test]
fn brushes_do_what_they_say() {
    let mut s = face();
    let centre_v = landmark_vertex(&s, Landmark::LeftEye);
    let cheek = s.original_mm()[centre_v] - Vec3::new(0.0, 25.0, 0.0);
    let cv = (0..s.vertex_count())
        .min_by(|&a, &b| {
            s.original_mm()[a]
                .distance(cheek)
                .total_cmp(&s.original_mm()[b].distance(cheek))
        })
        .expect("vertex");
    let at = s.current_mm()[cv];
    let n = s.normals()[cv];
    let mut inflate = Brush::new(Tool::Inflate);
    inflate.strength = 1.0;
    s.dab(&inflate, at, Vec3::ZERO);
    assert!(
        (shift(&s, cv).dot(n) - 1.0).abs() < 0.05,
        "inflate moves the centre 1 mm out"
    );
    s.dab(&Brush::new(Tool::Deflate), s.current_mm()[cv], Vec3::ZERO);
    assert!(shift(&s, cv).dot(n) < 0.9);
    let before = shift(&s, cv);
    let grab = Brush {
        strength: 1.0,
        ..Brush::new(Tool::Grab)
    };
    s.dab(&grab, s.current_mm()[cv], Vec3::new(0.0, 2.0, 0.0));
    assert!((shift(&s, cv) - before - Vec3::new(0.0, 2.0, 0.0)).length() < 0.1);
    // Smooth and flatten lower the roughness under the brush; pinch draws inward.
    let rough = |s: &Sculpt| {
        let nb = s.topology().neighbours(cv);
        let mean = nb
            .iter()
            .fold(Vec3::ZERO, |a, &m| a + s.current_mm()[m as usize])
            / nb.len() as f32;
        (s.current_mm()[cv] - mean).length()
    };
    let r0 = rough(&s);
    let smooth = Brush {
        strength: 1.0,
        ..Brush::new(Tool::Smooth {
            preserve_volume: false,
        })
    };
    s.dab(&smooth, s.current_mm()[cv], Vec3::ZERO);
    assert!(rough(&s) < r0);
    // The nearest neighbour, well inside the brush.
    let neighbour = s
        .topology()
        .neighbours(cv)
        .iter()
        .map(|&m| m as usize)
        .min_by(|&a, &b| {
            let d = |m: usize| s.current_mm()[m].distance(s.current_mm()[cv]);
            d(a).total_cmp(&d(b))
        })
        .expect("a neighbour");
    let d0 = s.current_mm()[neighbour].distance(s.current_mm()[cv]);
    s.dab(
        &Brush {
            strength: 1.0,
            ..Brush::new(Tool::Pinch)
        },
        s.current_mm()[cv],
        Vec3::ZERO,
    );
    assert!(s.current_mm()[neighbour].distance(s.current_mm()[cv]) < d0);
    let flat = Brush {
        strength: 1.0,
        ..Brush::new(Tool::Flatten)
    };
    // Height of the centre over the brush's weighted mean plane, before and after.
    let height = |s: &Sculpt| {
        let c = s.current_mm()[cv];
        let (mut sw, mut mean, mut normal) = (0.0f32, Vec3::ZERO, Vec3::ZERO);
        for v in 0..s.vertex_count() {
            let w = flat
                .falloff
                .weight(s.current_mm()[v].distance(c) / flat.radius_mm);
            sw += w;
            mean += s.current_mm()[v] * w;
            normal += s.normals()[v] * w;
        }
        ((c - mean / sw).dot(normal.normalize())).abs()
    };
    let h0 = height(&s);
    s.dab(&flat, s.current_mm()[cv], Vec3::ZERO);
    assert!(
        height(&s) < 0.5 * h0,
        "flatten: {} → {} mm over the mean plane",
        h0,
        height(&s)
    );
    // Mirror symmetry and region masks.
    let mut t = face();
    let mirrored = Brush {
        mirror: true,
        strength: 1.0,
        ..Brush::new(Tool::Inflate)
    };
    t.dab(&mirrored, t.current_mm()[cv], Vec3::ZERO);
    let m = t.mirror_partner(cv);
    assert!((shift(&t, m).length() - shift(&t, cv).length()).abs() < 0.05);
    let mut u = face();
    let masked = Brush {
        strength: 1.0,
        radius_mm: 40.0,
        mask: Some(RegionMask::only(&[Region::Nose], 3.0)),
        ..Brush::new(Tool::Inflate)
    };
    let tip = landmark_vertex(&u, Landmark::NoseTip);
    u.dab(&masked, u.current_mm()[tip], Vec3::ZERO);
    for v in 0..u.vertex_count() {
        if shift(&u, v).length() > 1e-6 && u.region(v) != Region::Nose {
            let near = (0..u.vertex_count())
                .filter(|&w| u.region(w) == Region::Nose)
                .map(|w| u.original_mm()[w].distance(u.original_mm()[v]))
                .fold(f32::INFINITY, f32::min);
            assert!(
                near <= 3.0 + 1e-3,
                "vertex {v} {near} mm outside the nose moved"
            );
        }
    }
}

#[derive(Clone, Debug)]
enum Op {
    Dab(u8, usize, f32, f32),
    Paint(usize, u8),
    Procedure(u8, f32),
    Undo,
}

fn op() -> impl Strategy<Value = Op> {
    prop_oneof![
        (0u8..6, 0usize..4248, 2.0f32..15.0, -1.0f32..1.0)
            .prop_map(|(t, v, r, s)| Op::Dab(t, v, r, s)),
        (0usize..4248, 0u8..8).prop_map(|(v, r)| Op::Paint(v, r)),
        (0u8..3, 0.5f32..3.0).prop_map(|(k, x)| Op::Procedure(k, x)),
        Just(Op::Undo),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(12))]
    #[test]
    fn undoing_everything_restores_the_original_bit_for_bit_and_redo_replays(ops in prop::collection::vec(op(), 1..12)) {
        let mut s = face();
        let mut history = History::default();
        let original: Vec<Vec3> = s.current_mm().to_vec();
        let labels = s.labels().clone();
        for o in ops {
            match o {
                Op::Dab(tool, v, radius, strength) => {
                    let tool = [Tool::Grab, Tool::Inflate, Tool::Deflate, Tool::Smooth { preserve_volume: true }, Tool::Flatten, Tool::Pinch][tool as usize];
                    let brush = Brush { radius_mm: radius, strength: strength.abs(), mirror: v % 2 == 0, ..Brush::new(tool) };
                    let at = s.current_mm()[v];
                    // A stroke of three dabs is one command.
                    let mut stroke = s.dab(&brush, at, Vec3::new(strength, 0.0, 0.0));
                    for _ in 0..2 {
                        let next = s.dab(&brush, at, Vec3::new(strength, 0.0, 0.0));
                        stroke = stroke.merge(next);
                    }
                    history.record(stroke);
                }
                Op::Paint(v, region) => {
                    let edit = LabelEdit::paint(s.topology(), s.labels(), v, 8.0, PaintDistance::Geodesic, Region::from_id(region).unwrap_or(Region::Outside));
                    history.apply(&mut s, Command::Labels { name: "paint".into(), edit });
                }
                Op::Procedure(kind, x) => {
                    let (kind, key) = [(ProcedureKind::Rhinoplasty, "hump"), (ProcedureKind::Chin, "projection"), (ProcedureKind::Lips, "upper")][kind as usize];
                    let mut p = Procedure::new(kind);
                    p.set(key, x).expect("in range");
                    history.set_procedures(&mut s, "procedure", vec![p]);
                }
                Op::Undo => {
                    history.undo(&mut s);
                }
            }
        }
        let edited: Vec<Vec3> = s.current_mm().to_vec();
        let edited_labels = s.labels().clone();
        let mut undone = 0;
        while history.undo(&mut s).is_some() {
            undone += 1;
        }
        prop_assert!(s.current_mm() == &original[..], "undo restores every position bit for bit");
        prop_assert_eq!(s.labels(), &labels);
        for _ in 0..undone {
            history.redo(&mut s);
        }
        prop_assert!(s.current_mm() == &edited[..], "redo replays bit for bit");
        prop_assert_eq!(s.labels(), &edited_labels);
    }
}

#[test]
fn history_memory_is_bounded() {
    let mut s = face();
    let mut history = History::default();
    history.limit_bytes = 64 << 10;
    let brush = Brush {
        radius_mm: 30.0,
        ..Brush::new(Tool::Inflate)
    };
    let tip = landmark_vertex(&s, Landmark::NoseTip);
    for _ in 0..50 {
        let c = s.dab(&brush, s.current_mm()[tip], Vec3::ZERO);
        history.record(c);
    }
    assert!(
        history.bytes() <= 64 << 10 || history.undo_len() == 1,
        "{} bytes",
        history.bytes()
    );
    assert!(history.undo_len() < 50);
}

fn edited_session() -> (Sculpt, Session) {
    let mut s = face();
    let mut p = Procedure::new(ProcedureKind::Rhinoplasty);
    p.set("hump", 1.5).expect("in range");
    p.set("tip_rotation", 4.0).expect("in range");
    s.set_procedures(vec![p]);
    let tip = landmark_vertex(&s, Landmark::Chin);
    s.dab(&Brush::new(Tool::Inflate), s.current_mm()[tip], Vec3::ZERO);
    let mut session = Session::capture(
        &s,
        None,
        Camera::framing(Vec3::ZERO, 150.0),
        &visage_render::shading::ShadingParams::new(ShadingMode::Adaptive),
    );
    // Two measuring points: on triangles 10 and 2000.
    for (triangle, weights) in [
        (10, Vec3::new(0.2, 0.3, 0.5)),
        (2000, Vec3::splat(1.0 / 3.0)),
    ] {
        session.measurement.add(FacePoint { triangle, weights });
    }
    (s, session)
}

#[test]
fn a_session_round_trips_exactly_and_refuses_newer_or_foreign_files() {
    let (s, session) = edited_session();
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("face.visage.json");
    session.save(&path).expect("saved");
    let back = Session::load(&path).expect("loads");
    assert_eq!(back, session);
    let restored = back
        .restore(&path, Arc::new(default_face()))
        .expect("restores");
    assert!(
        restored.current_mm() == s.current_mm(),
        "positions bit for bit"
    );
    assert_eq!(restored.procedures(), s.procedures());
    assert_eq!(restored.labels(), s.labels());
    let json = session.to_json();
    for key in [
        "version",
        "mesh_path",
        "mesh_fingerprint",
        "unit_mm",
        "labels_rle",
        "landmarks",
        "procedures",
        "displacement",
        "camera",
        "shading",
        "measurement",
    ] {
        assert!(json.contains(&format!("\"{key}\"")), "{key}");
    }
    let newer = json.replacen("\"version\": 1", "\"version\": 99", 1);
    let e = Session::parse(&path, &newer).expect_err("newer");
    assert!(e.to_string().contains("newer"), "{e}");
    let other: Mesh = visage_mesh::shapes::icosphere(1.0, 2);
    let e = back
        .restore(&path, Arc::new(other))
        .expect_err("other mesh");
    assert!(e.to_string().contains("different mesh"), "{e}");
    assert!(
        Session::parse(&path, "{\"version\": 1,")
            .expect_err("corrupt")
            .to_string()
            .contains("not a Visage session")
    );
    // The measuring points come back and read the same distance on the restored face.
    let (d, _) = back.measurement.read_out(&restored);
    assert_eq!(d, session.measurement.read_out(&s).0);
    assert!(d[0] > 0.0);
    // A point on a triangle the mesh does not have is refused.
    let mut off = back.clone();
    off.measurement.points[1].triangle = 1 << 30;
    let e = off
        .restore(&path, Arc::new(default_face()))
        .expect_err("point off the mesh");
    assert!(e.to_string().contains("measuring point 2"), "{e}");
    // Older sessions without points still read.
    let old = json.replace("\"measurement\"", "\"unknown_field\"");
    assert!(
        Session::parse(&path, &old)
            .expect("reads")
            .measurement
            .points
            .is_empty()
    );
    // Shading that the renderer cannot run (an interval that is not a power of two) is
    // refused on reading, naming the file and the value.
    let mut bad = back.clone();
    bad.shading.interval = 12;
    let e = Session::parse(&path, &bad.to_json()).expect_err("bad interval");
    let text = e.to_string();
    assert!(
        text.contains(&path.display().to_string())
            && text.contains("interval")
            && text.contains("12"),
        "{text}"
    );
}

#[test]
fn an_interrupted_save_leaves_the_previous_session_intact() {
    let (_, session) = edited_session();
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("face.visage.json");
    session.save(&path).expect("saved");
    let before = std::fs::read(&path).expect("read");
    let e = save_atomically(&path, |w| {
        w.write_all(b"{\"version\": 1, \"half")?;
        Err(std::io::Error::other("power cut"))
    })
    .expect_err("interrupted");
    assert!(e.to_string().contains("power cut"));
    assert_eq!(std::fs::read(&path).expect("read"), before);
    let leftovers: Vec<_> = std::fs::read_dir(dir.path()).expect("dir").collect();
    assert_eq!(leftovers.len(), 1, "no temporary file left behind");
}

#[test]
fn the_autosave_file_restores_the_edits() {
    let (s, session) = edited_session();
    let dir = tempfile::tempdir().expect("temp dir");
    let recovery = Autosave::recovery_path(&dir.path().join("face.visage.json"));
    let t0 = Instant::now();
    let mut autosave = Autosave::new(recovery.clone(), Autosave::DEFAULT_INTERVAL, t0);
    assert!(!autosave.due(t0 + Duration::from_secs(30)));
    assert!(autosave.due(t0 + Duration::from_secs(61)));
    assert!(
        !autosave
            .tick(t0 + Duration::from_secs(30), &session)
            .expect("tick")
    );
    assert!(Autosave::recover(&recovery).expect("none yet").is_none());
    assert!(
        autosave
            .tick(t0 + Duration::from_secs(61), &session)
            .expect("tick")
    );
    let found = Autosave::recover(&recovery)
        .expect("reads")
        .expect("a recovery file");
    let restored = found
        .restore(&recovery, Arc::new(default_face()))
        .expect("restores");
    assert!(restored.current_mm() == s.current_mm());
}

#[test]
fn moving_landmarks_resegments_and_undoes_as_one_step() {
    let mut s = face();
    let mut history = History::default();
    let (labels0, landmarks0) = (s.labels().clone(), s.landmarks().clone());
    let lips0 = s.labels().counts()[Region::Lips.id() as usize];
    // Widen the mouth: both corners 8 mm out (model units = mm / unit).
    let mut moved = s.landmarks().clone();
    for (landmark, dx) in [
        (Landmark::LeftMouthCorner, 8.0),
        (Landmark::RightMouthCorner, -8.0),
    ] {
        let mut p = moved.get(landmark).expect("landmark");
        p.x += dx / s.original().unit_mm;
        moved.insert(landmark, p);
    }
    let command = s.move_landmarks("mouth corners", &moved).expect("segments");
    history.apply(&mut s, command);
    let lips1 = s.labels().counts()[Region::Lips.id() as usize];
    assert!(lips1 > lips0, "lips {lips0} → {lips1}");
    assert_ne!(s.landmarks(), &landmarks0);
    assert_eq!(history.undo(&mut s).as_deref(), Some("mouth corners"));
    assert_eq!(s.labels(), &labels0);
    assert_eq!(s.landmarks(), &landmarks0);
    history.redo(&mut s);
    assert_eq!(s.labels().counts()[Region::Lips.id() as usize], lips1);
    // A landmark far off the surface is refused and changes nothing.
    let mut far = s.landmarks().clone();
    let mut tip = far.get(Landmark::NoseTip).expect("landmark");
    tip.z += 500.0 / s.original().unit_mm;
    far.insert(Landmark::NoseTip, tip);
    assert!(s.move_landmarks("far", &far).is_err());
}

#[test]
fn the_dabs_of_one_drag_merge_into_one_undo_step() {
    let mut s = face();
    let mut history = History::default();
    let before = s.labels().clone();
    let nose = landmark_vertex(&s, Landmark::NoseTip);
    let chin = landmark_vertex(&s, Landmark::Chin);
    // Three dabs painting cheeks, the last one back over the first.
    for v in [nose, chin, nose] {
        let edit = LabelEdit::paint(
            s.topology(),
            s.labels(),
            v,
            6.0,
            PaintDistance::Geodesic,
            Region::Cheeks,
        );
        let name = edit.name.clone();
        history.apply(&mut s, Command::Labels { name, edit });
    }
    let painted = s.labels().clone();
    assert_ne!(painted, before);
    let steps = history.undo_len();
    history.merge_last(steps, "paint stroke");
    assert_eq!(history.undo_len(), 1);
    assert_eq!(s.labels(), &painted, "merging changes nothing now");
    assert_eq!(history.undo(&mut s).as_deref(), Some("paint stroke"));
    assert_eq!(s.labels(), &before, "one undo reverts the whole drag");
    history.redo(&mut s);
    assert_eq!(s.labels(), &painted);
    // A mixed tail (a procedure between the dabs) is left alone.
    history.set_procedures(&mut s, "chin", vec![Procedure::new(ProcedureKind::Chin)]);
    let edit = LabelEdit::paint(
        s.topology(),
        s.labels(),
        chin,
        6.0,
        PaintDistance::Geodesic,
        Region::Lips,
    );
    history.apply(
        &mut s,
        Command::Labels {
            name: "lips".into(),
            edit,
        },
    );
    history.merge_last(3, "mixed");
    assert_eq!(history.undo_len(), 3);
}

/// The sculpt's normals computed from scratch: each file normal turned by the change of
/// the angle-weighted normal (the file's own where that did not change).
fn normals_from_scratch(s: &Sculpt) -> Vec<Vec3> {
    let triangles = &s.original().triangles;
    let before = angle_weighted_normals(s.original_mm(), triangles);
    let now = angle_weighted_normals(s.current_mm(), triangles);
    (0..s.vertex_count())
        .map(|v| {
            let base = s.original().normals[v];
            if now[v] == before[v] {
                base
            } else {
                (base + (now[v] - before[v])).normalize_or(base)
            }
        })
        .collect()
}

fn set(kind: ProcedureKind, key: &str, value: f32) -> Procedure {
    let mut p = Procedure::new(kind);
    p.set(key, value).expect("in range");
    p
}

#[test]
fn a_slider_step_recomputes_only_its_region_and_margin_and_equals_a_fresh_computation() {
    let mut s = face();
    let nose = set(ProcedureKind::Rhinoplasty, "hump", 2.0);
    s.set_procedures(vec![
        nose.clone(),
        set(ProcedureKind::Chin, "projection", 3.0),
    ]);
    // A step of the chin's slider: only the chin's mask is recomputed.
    let recomputed = s.set_procedures(vec![
        nose.clone(),
        set(ProcedureKind::Chin, "projection", 4.0),
    ]);
    let chin = s
        .mask_weights(&ProcedureKind::Chin.mask())
        .iter()
        .filter(|w| **w > 0.0)
        .count();
    assert_eq!(recomputed, chin);
    assert!(recomputed < s.vertex_count() / 4, "{recomputed} vertices");
    assert_eq!(
        s.set_procedures(s.procedures().to_vec()),
        0,
        "nothing changed, nothing recomputed"
    );
    // The same surface, bit for bit, as computing both from scratch.
    let mut fresh = face();
    fresh.set_procedures(s.procedures().to_vec());
    assert!(fresh.current_mm() == s.current_mm());
    assert!(fresh.normals() == s.normals());
    assert!(s.normals() == &normals_from_scratch(&s)[..]);
    // Removing the nose recomputes the nose's vertices and leaves the chin's field.
    s.set_procedures(vec![set(ProcedureKind::Chin, "projection", 4.0)]);
    let mut chin_only = face();
    chin_only.set_procedures(s.procedures().to_vec());
    assert!(chin_only.current_mm() == s.current_mm());
}

#[test]
fn normals_follow_every_edit_as_computed_from_scratch_and_undo_restores_them() {
    let mut s = face();
    let original_normals = s.normals().to_vec();
    let mut history = History::default();
    history.set_procedures(&mut s, "lips", vec![set(ProcedureKind::Lips, "upper", 2.0)]);
    let cheek = landmark_vertex(&s, Landmark::LeftEye);
    let brush = Brush {
        strength: 1.0,
        radius_mm: 15.0,
        ..Brush::new(Tool::Inflate)
    };
    let stroke = s.dab(&brush, s.current_mm()[cheek], Vec3::ZERO);
    history.record(stroke);
    assert!(s.normals() != &original_normals[..]);
    assert!(s.normals() == &normals_from_scratch(&s)[..]);
    while history.undo(&mut s).is_some() {}
    assert!(
        s.normals() == &original_normals[..],
        "undo restores the normals bit for bit"
    );
}

#[test]
fn masks_are_computed_once_per_labelling_of_their_regions_and_brushes_share_them() {
    let mut s = face();
    let mut history = History::default();
    let chin_mask = ProcedureKind::Chin.mask();
    history.set_procedures(
        &mut s,
        "chin",
        vec![set(ProcedureKind::Chin, "projection", 2.0)],
    );
    let first = s.mask_weights(&chin_mask);
    // Slider steps and a brush with the same mask reuse it.
    for value in [3.0, 4.0] {
        history.set_procedures(
            &mut s,
            "chin",
            vec![set(ProcedureKind::Chin, "projection", value)],
        );
    }
    let brush = Brush {
        mask: Some(chin_mask),
        ..Brush::new(Tool::Inflate)
    };
    let chin = landmark_vertex(&s, Landmark::Chin);
    s.dab(&brush, s.current_mm()[chin], Vec3::ZERO);
    assert!(Arc::ptr_eq(&first, &s.mask_weights(&chin_mask)));
    // Relabelling the nose leaves the chin's mask; relabelling chin vertices does not.
    let paint = |s: &Sculpt, v: usize, region: Region| Command::Labels {
        name: "paint".into(),
        edit: LabelEdit::paint(
            s.topology(),
            s.labels(),
            v,
            4.0,
            PaintDistance::Geodesic,
            region,
        ),
    };
    let tip = landmark_vertex(&s, Landmark::NoseTip);
    let command = paint(&s, tip, Region::Eyes);
    history.apply(&mut s, command);
    assert!(Arc::ptr_eq(&first, &s.mask_weights(&chin_mask)));
    let command = paint(&s, chin, Region::Lips);
    history.apply(&mut s, command);
    assert!(!Arc::ptr_eq(&first, &s.mask_weights(&chin_mask)));
}

#[test]
fn a_masked_mirrored_brush_moves_both_sides_alike_where_the_regions_are_lopsided() {
    let mut s = face();
    let mut history = History::default();
    // Make the nose lopsided: a patch of the left cheek becomes nose.
    let eye = landmark_vertex(&s, Landmark::LeftEye);
    let (cheek, _) = s
        .vertex_index()
        .nearest(s.original_mm()[eye] - Vec3::Y * 25.0)
        .expect("a vertex");
    assert_eq!(s.region(cheek), Region::Cheeks);
    let edit = LabelEdit::paint(
        s.topology(),
        s.labels(),
        cheek,
        5.0,
        PaintDistance::Geodesic,
        Region::Nose,
    );
    let patch: Vec<usize> = edit.vertices().collect();
    assert!(!patch.is_empty());
    history.apply(
        &mut s,
        Command::Labels {
            name: "lopsided".into(),
            edit,
        },
    );
    let brush = Brush {
        mirror: true,
        strength: 1.0,
        radius_mm: 15.0,
        mask: Some(RegionMask::only(&[Region::Nose], 2.0)),
        ..Brush::new(Tool::Inflate)
    };
    s.dab(&brush, s.current_mm()[cheek], Vec3::ZERO);
    let mut compared = 0;
    for &v in &patch {
        let m = s.mirror_partner(v);
        if s.mirror_partner(m) == v && shift(&s, v).length() > 0.05 {
            compared += 1;
            assert!(
                (shift(&s, v).length() - shift(&s, m).length()).abs() < 0.05,
                "vertex {v} moved {} mm, its mirror {m} {} mm",
                shift(&s, v).length(),
                shift(&s, m).length()
            );
        }
    }
    assert!(compared > 0);
}

#[test]
fn the_sculpt_shares_the_mesh_context_and_its_clones_share_their_arrays_until_written() {
    let context = MeshContext::new(Arc::new(default_face()));
    let (labels, landmarks) = default_face_regions(context.mesh()).expect("committed labels");
    let plane = visage_face::regions::symmetry_plane(&context, &labels);
    let mut s = Sculpt::new(Arc::clone(&context), labels, landmarks, plane);
    assert!(Arc::ptr_eq(s.context(), &context));
    let before = s.clone();
    let tip = landmark_vertex(&s, Landmark::NoseTip);
    s.dab(&Brush::new(Tool::Inflate), s.current_mm()[tip], Vec3::ZERO);
    assert!(
        before.current_mm() == s.original_mm(),
        "the clone is unchanged"
    );
    assert!(s.current_mm() != s.original_mm());
    assert!(Arc::ptr_eq(before.context(), s.context()));
}

#[test]
fn segmentation_and_edits_are_the_same_on_one_thread_and_on_four() {
    let run = || {
        let context = MeshContext::new(Arc::new(visage_mesh::shapes::dense_face(1)));
        let seg = segment(&context, None).expect("segments");
        let plane = visage_face::regions::symmetry_plane(&context, &seg.labels);
        let mut s = Sculpt::new(context, seg.labels, seg.landmarks, plane);
        s.set_procedures(vec![set(ProcedureKind::Chin, "projection", 3.0)]);
        let tip = landmark_vertex(&s, Landmark::NoseTip);
        let brush = Brush {
            mirror: true,
            mask: Some(RegionMask::only(&[Region::Nose], 3.0)),
            ..Brush::new(Tool::Inflate)
        };
        s.dab(&brush, s.current_mm()[tip], Vec3::ZERO);
        (
            s.labels().clone(),
            s.current_mm().to_vec(),
            s.normals().to_vec(),
            plane,
        )
    };
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .expect("a thread pool")
            .install(run)
    };
    let (one, four) = (on(1), on(4));
    assert_eq!(one.0, four.0, "labels");
    assert!(one.1 == four.1, "positions");
    assert!(one.2 == four.2, "normals");
    assert_eq!(one.3, four.3, "symmetry plane");
}
