//! The desktop app driven through egui_kittest: the real `VisageApp` in a harness.

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use visage::app::{Settings, VisageApp};
use visage_face::regions::Landmark;
use visage_face::sculpt::ProcedureKind;
use visage_render::ShadingMode;

mod common;
use common::settle;

fn harness() -> Harness<'static, VisageApp> {
    Harness::builder()
        .with_size(egui::vec2(1280.0, 820.0))
        .build_eframe(|_cc| VisageApp::with_settings(Settings::default()))
}

fn nmse_text(h: &Harness<'_, VisageApp>) -> String {
    let m = h.state().metrics().expect("metrics after a frame");
    format!("{:.3e}", m.nmse)
}

#[test]
fn switching_modes_changes_the_nmse_read_out() {
    let mut h = harness();
    settle(&mut h);
    let cubic = nmse_text(&h);
    assert!(h.state().metrics().expect("metrics").nmse > 0.0);
    h.get_by_label(&cubic);
    h.state_mut().set_mode(ShadingMode::Phong);
    settle(&mut h);
    let phong = nmse_text(&h);
    assert_eq!(h.state().metrics().expect("metrics").nmse, 0.0);
    assert_ne!(cubic, phong);
    // The histogram counts every covered pixel; exact Phong has them all in bin 0.
    let m = h.state().metrics().expect("metrics");
    assert_eq!(m.histogram.iter().skip(1).sum::<u64>(), 0);
    assert!(m.histogram[0] > 1000);
    h.get_by_label(&phong);
    // The M key toggles back to cubic, the last other mode; after choosing quadratic,
    // M toggles between it and Phong.
    h.key_press(egui::Key::M);
    settle(&mut h);
    assert_eq!(h.state().settings.shading.mode, ShadingMode::Cubic);
    h.state_mut().set_mode(ShadingMode::Quadratic);
    settle(&mut h);
    h.key_press(egui::Key::M);
    settle(&mut h);
    assert_eq!(h.state().settings.shading.mode, ShadingMode::Phong);
    h.key_press(egui::Key::M);
    settle(&mut h);
    assert_eq!(h.state().settings.shading.mode, ShadingMode::Quadratic);
}

#[test]
fn a_procedure_slider_value_shows_its_volume_and_undoes() {
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .set_procedure(ProcedureKind::Chin, "projection", 4.0);
    settle(&mut h);
    let edit = h.state().metrics().and_then(|m| m.edit).expect("an edit");
    assert!(edit.0 > 0.5 && (edit.1 - 4.0).abs() < 0.4, "{edit:?}");
    h.get_by_label_contains("volume change +");
    h.state_mut().undo();
    settle(&mut h);
    assert!(h.state().doc.sculpt().procedures().is_empty());
}

#[test]
fn a_screenshot_is_written_and_decodes() {
    let mut h = harness();
    settle(&mut h);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("shot.png");
    h.state_mut().export_screenshot(&path, 320, 240);
    settle(&mut h);
    let img = image::open(&path).expect("a PNG").to_rgb8();
    assert_eq!(img.dimensions(), (320, 240));
    assert!(
        img.pixels().any(|p| p.0[0] > 100),
        "the face is in the picture"
    );
    assert!(h.state().error.is_none());
}

#[test]
fn a_bad_file_shows_an_error_and_the_app_keeps_running() {
    let mut h = harness();
    settle(&mut h);
    let dir = tempfile::tempdir().expect("temp dir");
    let bad = dir.path().join("broken.obj");
    std::fs::write(&bad, "v 0 0 0\nv 1 nan 0\nv 0 1 0\nf 1 2 3\n").expect("write");
    h.state_mut().open(bad);
    settle(&mut h);
    let message = h.state().error.clone().expect("an error");
    assert!(message.contains("broken.obj"), "{message}");
    h.get_by_label("Dismiss").click();
    settle(&mut h);
    assert!(h.state().error.is_none());
    // Still the default face, still rendering.
    assert!(h.state().doc.scene.mesh.source.contains("default face"));
    h.state_mut().set_mode(ShadingMode::Linear);
    settle(&mut h);
    assert!(h.state().metrics().expect("metrics").nmse > 0.0);
}

#[test]
fn painting_a_region_with_a_click_and_undoing_it_with_ctrl_z() {
    use visage::app::ToolKind;
    use visage_face::regions::Region;
    let mut h = harness();
    settle(&mut h);
    let before = h.state().doc.sculpt().labels().clone();
    // Key 4 selects cheeks and the paint tool.
    h.key_press(egui::Key::Num4);
    settle(&mut h);
    assert_eq!(h.state().settings.tool, ToolKind::PaintRegion);
    assert_eq!(h.state().settings.paint_region, Region::Cheeks);
    // Click the middle of the viewport (the face, about the nose).
    let centre = egui::pos2(640.0, 430.0);
    for pressed in [true, false] {
        h.input_mut().events.push(egui::Event::PointerMoved(centre));
        h.input_mut().events.push(egui::Event::PointerButton {
            pos: centre,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
    settle(&mut h);
    let after = h.state().doc.sculpt().labels().clone();
    let cheeks = Region::Cheeks.id() as usize;
    assert!(
        after.counts()[cheeks] > before.counts()[cheeks],
        "the click painted cheeks"
    );
    assert_eq!(
        h.state().doc.scene.labels.as_slice(),
        after.ids(),
        "the rendered labels follow"
    );
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert_eq!(
        h.state().doc.sculpt().labels(),
        &before,
        "Ctrl+Z undid the paint"
    );
}

#[test]
fn clicking_the_light_sphere_moves_the_key_light() {
    let mut h = harness();
    settle(&mut h);
    let before = h.state().doc.scene.lights[0].dir;
    h.get_by_label("key light direction").click();
    settle(&mut h);
    let after = h.state().doc.scene.lights[0].dir;
    assert!(
        (after - glam::Vec3::Z).length() < 0.1,
        "a click at the centre points the light at the face: {after}"
    );
    assert!((after - before).length() > 0.1);
}

#[test]
fn a_saved_session_reopens_with_its_procedures_camera_and_shading() {
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .set_procedure(ProcedureKind::Rhinoplasty, "hump", 2.0);
    h.state_mut().set_mode(ShadingMode::Quadratic);
    h.state_mut().doc.scene.camera.yaw_deg = 30.0;
    for triangle in [100, 4000] {
        h.state_mut()
            .doc
            .measurement
            .add(visage_face::sculpt::FacePoint {
                triangle,
                weights: glam::Vec3::splat(1.0 / 3.0),
            });
    }
    let measurement = h.state().doc.measurement.clone();
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("face.visage.json");
    h.state_mut().save_session(&path);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let edited: Vec<glam::Vec3> = h.state().doc.sculpt().current_mm().to_vec();
    let mut other = harness();
    settle(&mut other);
    other.state_mut().open(path);
    settle(&mut other);
    let s = other.state();
    assert!(s.error.is_none(), "{:?}", s.error);
    assert_eq!(s.doc.sculpt().procedures().len(), 1);
    assert_eq!(s.settings.shading.mode, ShadingMode::Quadratic);
    assert_eq!(s.doc.scene.camera.yaw_deg, 30.0);
    assert!(
        s.doc.sculpt().current_mm() == &edited[..],
        "the edit comes back bit for bit"
    );
    assert_eq!(s.doc.measurement, measurement, "the measuring points too");
}

#[test]
fn every_view_renders_its_own_picture() {
    use visage::app::ViewKind;
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .set_procedure(ProcedureKind::Chin, "projection", 4.0);
    let mut pictures = Vec::new();
    // The distance to a scan needs a scan: `compare_with_scan_maps_the_distance_…`.
    for view in ViewKind::ALL
        .into_iter()
        .filter(|v| *v != ViewKind::DistanceToScan)
    {
        h.state_mut().settings.view = view;
        settle(&mut h);
        let img = h.state_mut().screenshot(200, 160).expect("the picture");
        assert_eq!(img.dimensions(), (200, 160), "{view:?}");
        pictures.push((view, img));
    }
    let image = &pictures[0].1;
    for (view, img) in &pictures[1..] {
        assert!(
            img.as_raw() != image.as_raw(),
            "{view:?} looks like the plain image"
        );
    }
}

/// A left-button drag from `from` to `to` in `steps` moves, a frame each.
fn drag(h: &mut Harness<'_, VisageApp>, from: egui::Pos2, to: egui::Pos2, steps: usize) {
    let button = |pos, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Primary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    h.input_mut().events.push(egui::Event::PointerMoved(from));
    h.step();
    h.input_mut().events.push(button(from, true));
    h.step();
    for i in 1..=steps {
        let p = from.lerp(to, i as f32 / steps as f32);
        h.input_mut().events.push(egui::Event::PointerMoved(p));
        h.step();
    }
    h.input_mut().events.push(button(to, false));
    h.step();
}

fn click(h: &mut Harness<'_, VisageApp>, at: egui::Pos2) {
    h.input_mut().events.push(egui::Event::PointerMoved(at));
    h.step();
    for pressed in [true, false] {
        h.input_mut().events.push(egui::Event::PointerButton {
            pos: at,
            button: egui::PointerButton::Primary,
            pressed,
            modifiers: egui::Modifiers::NONE,
        });
        h.step();
    }
}

fn viewport_centre(h: &Harness<'_, VisageApp>) -> egui::Pos2 {
    h.state().viewport_rect().expect("drawn").center()
}

#[test]
fn a_sculpt_drag_moves_the_surface_as_one_undo_step() {
    use visage::app::ToolKind;
    let mut h = harness();
    settle(&mut h);
    h.get_by_label("Sculpt").click();
    settle(&mut h);
    assert_eq!(h.state().settings.tool, ToolKind::Sculpt);
    let before = h.state().doc.sculpt().current_mm().to_vec();
    let c = viewport_centre(&h);
    drag(&mut h, c, c + egui::vec2(0.0, 60.0), 12);
    settle(&mut h);
    let s = h.state();
    let moved = s
        .doc
        .sculpt()
        .current_mm()
        .iter()
        .zip(&before)
        .filter(|(a, b)| a.distance(**b) > 1e-4)
        .count();
    assert!(moved > 50, "the drag moved {moved} vertices");
    assert_eq!(s.doc.history().undo_len(), 1, "one stroke, one undo step");
    let edit = s.metrics().and_then(|m| m.edit).expect("edit metrics");
    assert!(edit.0 > 0.0, "inflating adds volume: {edit:?}");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert!(
        h.state().doc.sculpt().current_mm() == &before[..],
        "undone exactly"
    );
}

#[test]
fn measuring_two_points_gives_a_distance_and_three_an_angle() {
    let mut h = harness();
    settle(&mut h);
    h.get_by_label("Measure").click();
    settle(&mut h);
    let c = viewport_centre(&h);
    click(&mut h, c + egui::vec2(-60.0, -40.0));
    click(&mut h, c + egui::vec2(60.0, -40.0));
    settle(&mut h);
    let (d, a) = h.state().doc.measurement.read_out(h.state().doc.sculpt());
    assert_eq!(d.len(), 1);
    // 120 px across the face at the default framing is a few centimetres.
    assert!(d[0] > 20.0 && d[0] < 120.0, "{d:?}");
    assert!(a.is_none());
    h.get_by_label_contains("distance 1–2:");
    click(&mut h, c + egui::vec2(0.0, 60.0));
    settle(&mut h);
    let (d, a) = h.state().doc.measurement.read_out(h.state().doc.sculpt());
    assert_eq!(d.len(), 2);
    let a = a.expect("an angle");
    assert!(a > 10.0 && a < 170.0, "{a}");
    h.get_by_label_contains("angle at point 2:");
}

#[test]
fn dragging_a_mouth_corner_outward_widens_the_lips_and_undoes() {
    use visage_face::regions::Region;
    let mut h = harness();
    settle(&mut h);
    h.get_by_label("Landmarks").click();
    settle(&mut h);
    let dots = h.state().landmarks_on_screen();
    assert!(dots.len() >= 7, "{dots:?}");
    let (_, left) = dots
        .iter()
        .find(|(n, _)| *n == Landmark::LeftMouthCorner)
        .copied()
        .expect("a left mouth corner");
    let (_, right) = dots
        .iter()
        .find(|(n, _)| *n == Landmark::RightMouthCorner)
        .copied()
        .expect("a right mouth corner");
    let lips = Region::Lips.id() as usize;
    let before = h.state().doc.sculpt().labels().counts()[lips];
    // Outward: away from the other corner, by a quarter of the mouth's width.
    let out = (left - right) * 0.25;
    drag(&mut h, left, left + out, 8);
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let after = h.state().doc.sculpt().labels().counts()[lips];
    assert!(after > before, "lips {before} → {after}");
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert_eq!(h.state().doc.sculpt().labels().counts()[lips], before);
}

#[test]
fn inspecting_a_pixel_in_datapath_mode_shows_its_coefficients_and_micro_steps() {
    let mut h = harness();
    settle(&mut h);
    h.state_mut().settings.shading.eval = visage_render::shading::Eval::Horner;
    h.state_mut().set_mode(ShadingMode::Datapath);
    h.get_by_label("Inspect pixel").click();
    settle(&mut h);
    // The profile follows the row under the cursor.
    h.get_by_label_contains("scanline profile, row");
    let c = viewport_centre(&h);
    // A pixel of a polynomial interval: most are, the few single-pixel rests of the
    // power-of-two cutting are exact.
    let mut found = false;
    for dx in 0..12 {
        click(&mut h, c + egui::vec2(30.0 + 3.0 * dx as f32, 10.0));
        settle(&mut h);
        assert!(h.state().tools.inspected_px.is_some());
        h.get_by_label_contains("interval x");
        if h.query_by_label_contains("A B C D raw:").is_some() {
            found = true;
            break;
        }
    }
    assert!(found, "no polynomial interval in 12 clicks");
    // The specular channel's run: other inputs than the diffuse one's.
    let diffuse = h
        .get_by_label_contains("inputs (raw):")
        .value()
        .unwrap_or_default();
    h.get_by_label("specular Is").click_accesskit();
    settle(&mut h);
    let specular = h
        .get_by_label_contains("inputs (raw):")
        .value()
        .unwrap_or_default();
    assert_ne!(diffuse, specular);
    h.get_by_label_contains("Horner micro-steps of pixel");
}

#[test]
fn opening_runs_in_the_background_and_can_be_cancelled() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("face.obj");
    // The default face, written out: a real mesh to open.
    visage_mesh::export::save(&visage_mesh::default_face::default_face(), &path).expect("export");
    // A big sphere (164k vertices) takes long enough to load to press Cancel.
    let big = dir.path().join("big.obj");
    visage_mesh::export::save(&visage_mesh::shapes::icosphere(100.0, 7), &big).expect("export");
    let mut h = harness();
    settle(&mut h);
    // Cancelled: the face stays, no error.
    h.state_mut().open(big);
    assert!(h.state().loading.is_some());
    // A window's first frame only measures it.
    h.step();
    h.step();
    h.get_by_label_contains("big.obj:");
    h.get_by_label("Cancel").click();
    settle(&mut h);
    assert!(h.state().loading.is_none());
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    assert!(h.state().doc.path.is_none(), "still the embedded face");
    assert!(
        h.state().status.contains("cancelled"),
        "{}",
        h.state().status
    );
    // Not cancelled: it loads, is segmented and renders.
    h.state_mut().open(path.clone());
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    assert_eq!(h.state().doc.path.as_deref(), Some(path.as_path()));
    assert!(
        h.state().doc.sculpt().labels().counts()[1..]
            .iter()
            .all(|&c| c > 0)
    );
    assert_eq!(h.state().settings.recent.first(), Some(&path));
    assert!(h.state().metrics().expect("metrics").nmse > 0.0);
}

#[test]
fn a_recovery_file_is_offered_at_start_up_and_restores_the_edits() {
    let dir = tempfile::tempdir().expect("temp dir");
    let recovery = dir.path().join("recovery.visage.json");
    {
        let mut doc = visage::app::Document::default_face();
        doc.apply(&visage::app::Edit::Procedure {
            kind: ProcedureKind::Lips,
            key: "upper".into(),
            value: 1.5,
        })
        .expect("in range");
        doc.session(&visage_render::shading::ShadingParams::new(
            ShadingMode::Quadratic,
        ))
        .save(&recovery)
        .expect("saved");
    }
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 820.0))
        .build_eframe(|_cc| {
            VisageApp::with_settings(Settings::default()).with_recovery_file(recovery.clone())
        });
    settle(&mut h);
    h.get_by_label_contains("unsaved edits");
    h.get_by_label("Recover").click();
    settle(&mut h);
    let s = h.state();
    assert!(s.recovery_offer.is_none());
    assert_eq!(s.doc.sculpt().procedures().len(), 1);
    assert_eq!(s.settings.shading.mode, ShadingMode::Quadratic);
    assert!(s.has_unsaved_edits(), "recovered work is not saved yet");
    // Discarding removes the file.
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 820.0))
        .build_eframe(|_cc| {
            VisageApp::with_settings(Settings::default()).with_recovery_file(recovery.clone())
        });
    settle(&mut h);
    h.get_by_label("Discard").click();
    settle(&mut h);
    assert!(!recovery.exists());
    assert!(h.state().doc.sculpt().procedures().is_empty());
}

#[test]
fn before_after_and_report_exports_are_written() {
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .set_procedure(ProcedureKind::Rhinoplasty, "hump", 2.0);
    settle(&mut h);
    let dir = tempfile::tempdir().expect("temp dir");
    let pair = dir.path().join("before-after.png");
    h.state_mut().export_before_after(&pair, 200);
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let img = image::open(&pair).expect("a PNG").to_rgb8();
    assert_eq!(img.width(), 600, "original | edited | displacement");
    // The burnt-in overlay and label change the screenshot.
    let (plain, marked) = (dir.path().join("plain.png"), dir.path().join("marked.png"));
    h.state_mut().settings.export_overlays = false;
    h.state_mut().export_screenshot(&plain, 400, 300);
    h.state_mut().settings.export_overlays = true;
    h.state_mut().export_screenshot(&marked, 400, 300);
    settle(&mut h);
    let (plain, marked) = (
        image::open(&plain).expect("png").to_rgb8(),
        image::open(&marked).expect("png").to_rgb8(),
    );
    assert_ne!(plain.as_raw(), marked.as_raw());
    let json = dir.path().join("report.json");
    h.state_mut().export_report(&json);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("written")).expect("JSON");
    assert!(report["metrics"]["nmse"].as_f64().expect("nmse") > 0.0);
    assert!(report["edit"]["volume_change_ml"].as_f64().expect("volume") < 0.0);
    // The anthropometric measurements before and after, with their bands.
    let anthro = report["anthropometry"].as_array().expect("anthropometry");
    assert_eq!(anthro.len(), visage_face::anthropometry::Measure::ALL.len());
    let convexity = anthro
        .iter()
        .find(|m| m["key"] == "facial_convexity")
        .expect("facial convexity");
    assert!(convexity["after"].as_f64().is_some() && convexity["band"][1].as_f64().is_some());
    let csv = dir.path().join("report.csv");
    h.state_mut().export_report(&csv);
    let text = std::fs::read_to_string(&csv).expect("written");
    assert!(
        text.starts_with("kind,name,value,unit\n") && text.contains("nmse,cubic,"),
        "{text}"
    );
    assert!(
        text.contains("anthropometry_after,nasolabial_angle,") && text.contains(",deg\n"),
        "{text}"
    );
}

#[test]
fn b_toggles_the_before_after_view_between_the_two_faces() {
    use visage::app::{Compare, ViewKind};
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .set_procedure(ProcedureKind::Chin, "projection", 6.0);
    h.state_mut()
        .doc
        .scene
        .camera
        .set_view(visage_render::View::Left);
    h.state_mut().invalidate();
    h.key_press(egui::Key::B);
    settle(&mut h);
    assert_eq!(h.state().settings.view, ViewKind::BeforeAfter);
    assert_eq!(h.state().settings.compare, Compare::Before);
    let before = h.state_mut().screenshot(240, 240).expect("the picture");
    h.key_press(egui::Key::B);
    settle(&mut h);
    assert_eq!(h.state().settings.compare, Compare::After);
    let after = h.state_mut().screenshot(240, 240).expect("the picture");
    let differing = |a: &image::RgbImage, b: &image::RgbImage| {
        a.pixels()
            .zip(b.pixels())
            .filter(|(p, q)| p.0.iter().zip(q.0).any(|(x, y)| x.abs_diff(y) > 2))
            .count()
    };
    let moved = differing(&before, &after);
    assert!(moved > 100, "the chin moved: {moved} pixels differ");
    // "before" is the original face: as the face looks with the procedure undone
    // (up to the rounding of recomputed normals).
    h.state_mut().undo();
    settle(&mut h);
    let original = h.state_mut().screenshot(240, 240).expect("the picture");
    let off = differing(&original, &before);
    assert!(off < 60, "{off} pixels differ from the original");
}

#[test]
fn a_paint_drag_is_one_undo_step() {
    use visage_face::regions::Region;
    let mut h = harness();
    settle(&mut h);
    let before = h.state().doc.sculpt().labels().clone();
    h.key_press(egui::Key::Num4);
    settle(&mut h);
    let c = viewport_centre(&h);
    drag(
        &mut h,
        c + egui::vec2(-20.0, 40.0),
        c + egui::vec2(30.0, 40.0),
        10,
    );
    settle(&mut h);
    let s = h.state();
    let cheeks = Region::Cheeks.id() as usize;
    assert!(s.doc.sculpt().labels().counts()[cheeks] > before.counts()[cheeks]);
    assert_eq!(
        s.doc.history().undo_len(),
        1,
        "the drag's dabs are one step"
    );
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert_eq!(
        h.state().doc.sculpt().labels(),
        &before,
        "one Ctrl+Z undoes the drag"
    );
}

/// A file dropped on the window, as the windowing integration hands it over.
#[derive(Debug)]
struct TestFile(std::path::PathBuf);

impl egui::DroppedFile for TestFile {
    fn path(&self) -> &std::path::Path {
        &self.0
    }
    fn bytes(&self) -> Result<Vec<u8>, String> {
        std::fs::read(&self.0).map_err(|e| e.to_string())
    }
}

#[test]
fn a_dropped_file_opens_in_the_background() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("dropped.obj");
    visage_mesh::export::save(&visage_mesh::default_face::default_face(), &path).expect("export");
    let mut h = harness();
    settle(&mut h);
    h.input_mut()
        .dropped_files
        .push(std::sync::Arc::new(TestFile(path.clone())));
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    assert_eq!(h.state().doc.path.as_deref(), Some(path.as_path()));
}

#[test]
fn fill_relabels_the_clicked_patch_and_hidden_regions_lose_their_tint() {
    use visage::app::ViewKind;
    use visage_face::regions::Region;
    let mut h = harness();
    h.state_mut().settings.view = ViewKind::Regions;
    settle(&mut h);
    let tinted = h.state_mut().screenshot(200, 200).expect("the picture");
    // Hiding the nose in the region view changes the picture, not the labels.
    h.state_mut().settings.hidden_regions[Region::Nose.id() as usize] = true;
    let untinted = h.state_mut().screenshot(200, 200).expect("the picture");
    assert!(
        tinted.as_raw() != untinted.as_raw(),
        "the nose lost its tint"
    );
    h.state_mut().settings.hidden_regions = [false; 8];
    // Fill: the clicked patch (the nose, in the middle of the face) becomes chin.
    h.key_press(egui::Key::Num6);
    settle(&mut h);
    h.get_by_label("fill").click();
    settle(&mut h);
    assert!(h.state().settings.paint_fill);
    let nose_before = h.state().doc.sculpt().labels().counts()[Region::Nose.id() as usize];
    assert!(nose_before > 0);
    let c = viewport_centre(&h);
    click(&mut h, c + egui::vec2(0.0, 30.0));
    settle(&mut h);
    let counts = h.state().doc.sculpt().labels().counts();
    assert!(
        counts[Region::Nose.id() as usize] == 0,
        "the connected nose patch was filled: {counts:?}"
    );
    assert_eq!(h.state().doc.history().undo_len(), 1);
}

#[test]
fn unsaved_edits_are_kept_at_exit_for_the_next_start() {
    use eframe::App as _;
    let dir = tempfile::tempdir().expect("temp dir");
    let recovery = dir.path().join("recovery.visage.json");
    let mut app =
        VisageApp::with_settings(Settings::default()).with_recovery_file(recovery.clone());
    app.on_exit();
    assert!(!recovery.exists(), "nothing to keep without edits");
    app.set_procedure(ProcedureKind::Chin, "projection", 3.0);
    assert!(app.has_unsaved_edits());
    app.on_exit();
    assert!(recovery.exists(), "the edits are kept");
    let next = VisageApp::with_settings(Settings::default()).with_recovery_file(recovery.clone());
    assert_eq!(next.recovery_offer.as_deref(), Some(recovery.as_path()));
    // Saved: the recovery file goes, and exiting keeps nothing.
    app.save_session(&dir.path().join("face.visage.json"));
    assert!(app.error.is_none(), "{:?}", app.error);
    assert!(!app.has_unsaved_edits());
    assert!(!recovery.exists());
    app.on_exit();
    assert!(!recovery.exists());
}

#[test]
fn ctrl_o_asks_for_a_path_and_opens_it_and_exports_go_through_the_same_window() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mesh = dir.path().join("typed.obj");
    visage_mesh::export::save(&visage_mesh::default_face::default_face(), &mesh).expect("export");
    let mut h = harness();
    settle(&mut h);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::O);
    settle(&mut h);
    assert!(h.state().file_prompt.is_some());
    // A path that is not there is refused in the window.
    h.state_mut().file_prompt.as_mut().expect("prompt").text = "/no/such/face.obj".into();
    h.get_by_label("Open").click();
    settle(&mut h);
    h.get_by_label_contains("no such file");
    h.state_mut().file_prompt.as_mut().expect("prompt").text = mesh.display().to_string();
    h.get_by_label("Open").click();
    settle(&mut h);
    assert!(h.state().file_prompt.is_none());
    assert_eq!(h.state().doc.path.as_deref(), Some(mesh.as_path()));
    // F12: the screenshot to a typed path, prefilled next to the last file opened.
    h.key_press(egui::Key::F12);
    settle(&mut h);
    let prefilled = h.state().file_prompt.as_ref().expect("prompt").text.clone();
    assert_eq!(
        prefilled,
        dir.path().join("visage.png").display().to_string()
    );
    h.get_by_label("Export").click();
    settle(&mut h);
    let img = image::open(dir.path().join("visage.png")).expect("a PNG");
    assert!(img.width() > 100);
    // Escape closes the window without doing anything.
    h.key_press(egui::Key::F12);
    settle(&mut h);
    h.key_press(egui::Key::Escape);
    settle(&mut h);
    assert!(h.state().file_prompt.is_none());
}

#[test]
fn unusable_saved_shading_is_reset_and_said() {
    let mut settings = Settings::default();
    settings.shading.interval = 0;
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 820.0))
        .build_eframe(move |_cc| VisageApp::with_settings(settings));
    settle(&mut h);
    assert!(h.state().settings.shading.validate().is_ok());
    assert!(h.state().status.contains("reset"), "{}", h.state().status);
    assert!(h.state().metrics().is_some(), "it renders");
}

/// eframe's storage, in memory.
#[derive(Default)]
struct MemoryStorage(std::collections::HashMap<String, String>);

impl eframe::Storage for MemoryStorage {
    fn get_string(&self, key: &str) -> Option<String> {
        self.0.get(key).cloned()
    }
    fn set_string(&mut self, key: &str, value: String) {
        self.0.insert(key.to_string(), value);
    }
    fn remove_string(&mut self, key: &str) {
        self.0.remove(key);
    }
    fn flush(&mut self) {}
}

#[test]
fn settings_are_saved_for_the_next_run() {
    use eframe::App as _;
    use visage::app::{ToolKind, ViewKind};
    let mut app = VisageApp::with_settings(Settings::default());
    app.settings.tool = ToolKind::Measure;
    app.settings.view = ViewKind::Heatmap;
    app.settings.brush.radius_mm = 17.5;
    app.settings.shading.mode = ShadingMode::Datapath;
    app.settings.shading.datapath.frac_bits = 20;
    app.settings.recent = vec![std::path::PathBuf::from("/faces/a.obj")];
    let mut storage = MemoryStorage::default();
    app.save(&mut storage);
    let back: Settings =
        eframe::get_value(&storage, eframe::APP_KEY).expect("settings stored under the app key");
    assert_eq!(back.tool, ToolKind::Measure);
    assert_eq!(back.view, ViewKind::Heatmap);
    assert_eq!(back.brush.radius_mm, 17.5);
    assert_eq!(back.shading.mode, ShadingMode::Datapath);
    assert_eq!(back.shading.datapath.frac_bits, 20);
    assert_eq!(back.recent, app.settings.recent);
}

#[test]
fn the_frame_follows_the_viewport_size_and_pixels_per_point() {
    let size_at = |window: egui::Vec2, ppp: f32| {
        let mut h = Harness::builder()
            .with_size(window)
            .with_pixels_per_point(ppp)
            .build_eframe(|_cc| VisageApp::with_settings(Settings::default()));
        settle(&mut h);
        let rect = h.state().viewport_rect().expect("drawn");
        (h.state().viewport_size(), rect)
    };
    let (one, rect) = size_at(egui::vec2(1000.0, 700.0), 1.0);
    assert_eq!(one, [rect.width() as u32, rect.height() as u32]);
    // Twice the pixels per point: twice the pixels, up to the 1024-px cap.
    let (two, rect2) = size_at(egui::vec2(1000.0, 700.0), 2.0);
    assert!(
        (rect2.size() - rect.size()).length() < 1.5,
        "about the same layout in points"
    );
    let cap = (1024.0 / (rect2.width().max(rect2.height()) * 2.0)).min(1.0);
    let expected = |v: f32| (v * 2.0 * cap) as u32;
    assert_eq!(two, [expected(rect2.width()), expected(rect2.height())]);
    assert!(two[0] > one[0], "{two:?} vs {one:?}");
    // A wider window: a wider frame.
    let (wide, _) = size_at(egui::vec2(1200.0, 700.0), 1.0);
    assert!(wide[0] > one[0]);
}

#[test]
fn a_chosen_screenshot_size_is_the_exported_size() {
    let dir = tempfile::tempdir().expect("temp dir");
    let mut h = harness();
    settle(&mut h);
    // File → Screenshot size → custom 640 × 360.
    h.get_by_label("File").click();
    settle(&mut h);
    h.get_by_label("Screenshot size").hover();
    settle(&mut h);
    h.get_by_label("width").set_value_accesskit(640.0);
    settle(&mut h);
    h.get_by_label("height").set_value_accesskit(360.0);
    settle(&mut h);
    assert_eq!(h.state().settings.export_size, Some([640, 360]));
    h.key_press(egui::Key::Escape);
    settle(&mut h);
    let path = dir.path().join("chosen.png");
    h.key_press(egui::Key::F12);
    settle(&mut h);
    h.state_mut().file_prompt.as_mut().expect("prompt").text = path.display().to_string();
    h.get_by_label("Export").click();
    settle(&mut h);
    let img = image::open(&path).expect("a PNG");
    assert_eq!((img.width(), img.height()), (640, 360));
}

#[test]
fn measurements_compare_the_edited_face_with_the_original() {
    let mut h = harness();
    settle(&mut h);
    h.get_by_label("Measure").click();
    settle(&mut h);
    // Nose tip and chin: found on screen from the landmarks.
    let dots = h.state().landmarks_on_screen();
    let at = |landmark: Landmark| {
        dots.iter()
            .find(|(n, _)| *n == landmark)
            .map(|(_, p)| *p)
            .expect("landmark on screen")
    };
    let (tip, chin) = (at(Landmark::NoseTip), at(Landmark::Chin));
    click(&mut h, tip);
    // The chin landmark is on the lower contour: a little above it is surely face.
    click(&mut h, chin + egui::vec2(0.0, -8.0));
    settle(&mut h);
    let sculpt = |h: &Harness<'_, VisageApp>| {
        let s = h.state();
        (
            s.doc.measurement.read_out(s.doc.sculpt()).0,
            s.doc.measurement.read_out_original(s.doc.sculpt()).0,
        )
    };
    let (now, before) = sculpt(&h);
    assert_eq!(now.len(), 1);
    assert!(
        (now[0] - before[0]).abs() < 1e-3,
        "no edit yet: {now:?} {before:?}"
    );
    // Chin forward 6 mm: the edited distance changes, the original stays.
    h.state_mut()
        .set_procedure(ProcedureKind::Chin, "projection", 6.0);
    settle(&mut h);
    let (after, original) = sculpt(&h);
    assert!((original[0] - before[0]).abs() < 1e-3);
    assert!(
        (after[0] - before[0]).abs() > 0.5,
        "{after:?} vs {before:?}"
    );
    h.get_by_label_contains("(original");
    // The report carries both.
    let dir = tempfile::tempdir().expect("temp dir");
    let json = dir.path().join("report.json");
    h.state_mut().export_report(&json);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("written")).expect("JSON");
    let m = &report["measurement"];
    let (d, o) = (
        m["distances_mm"][0].as_f64().expect("distance"),
        m["original_distances_mm"][0].as_f64().expect("original"),
    );
    assert!(
        (d - o).abs() > 0.5 && (o - f64::from(before[0])).abs() < 1e-3,
        "{d} {o}"
    );
}

#[test]
fn a_right_drag_pans_so_the_surface_follows_the_cursor() {
    let mut h = harness();
    settle(&mut h);
    let rect = h.state().viewport_rect().expect("drawn");
    let cam0 = h.state().doc.scene.camera;
    let from = rect.center();
    let to = from + egui::vec2(100.0, 0.0);
    let button = |pos, pressed| egui::Event::PointerButton {
        pos,
        button: egui::PointerButton::Secondary,
        pressed,
        modifiers: egui::Modifiers::NONE,
    };
    h.input_mut().events.push(egui::Event::PointerMoved(from));
    h.step();
    h.input_mut().events.push(button(from, true));
    h.step();
    for i in 1..=10 {
        let p = from.lerp(to, i as f32 / 10.0);
        h.input_mut().events.push(egui::Event::PointerMoved(p));
        h.step();
    }
    h.input_mut().events.push(button(to, false));
    settle(&mut h);
    let cam = h.state().doc.scene.camera;
    // 100 px at the target's distance, against the drag (the scene moves right).
    let expected_mm = 100.0 * cam0.view_height_mm() / rect.height();
    let moved = cam.target - cam0.target;
    assert!(
        (moved.length() - expected_mm).abs() < 0.15 * expected_mm,
        "moved {moved:?}, expected {expected_mm} mm"
    );
    assert!(moved.x < 0.0, "the target moves left: {moved:?}");
    assert!(moved.y.abs() < 1e-3 && cam.distance_mm == cam0.distance_mm);
}

/// The app with a dense face open (the default face subdivided twice, 135k triangles),
/// and the file it came from.
fn dense_harness(dir: &tempfile::TempDir) -> (Harness<'static, VisageApp>, std::path::PathBuf) {
    let path = dir.path().join("dense.obj");
    visage_mesh::export::save(&visage_mesh::shapes::dense_face(2), &path).expect("export");
    let mut h = harness();
    settle(&mut h);
    h.state_mut().open(path.clone());
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    (h, path)
}

#[test]
fn edits_of_a_dense_face_run_off_the_ui_thread_in_order_and_equal_the_synchronous_ones() {
    use visage::app::{Document, Edit, Steps};
    use visage_face::sculpt::{Brush, FacePoint, Tool};
    let dir = tempfile::tempdir().expect("temp dir");
    let (mut h, path) = dense_harness(&dir);
    let (mut reference, _) = Document::open(&path, &Steps::unobserved()).expect("opens");
    let before = h.state().doc.sculpt().current_mm().to_vec();
    let landmark = |doc: &Document, landmark: Landmark| {
        let p = doc.sculpt().landmarks().get(landmark).expect("landmark")
            * doc.sculpt().original().unit_mm;
        let (v, _) = doc.sculpt().vertex_index().nearest(p).expect("a vertex");
        v
    };
    let tip = landmark(&reference, Landmark::NoseTip);
    let corner = landmark(&reference, Landmark::LeftMouthCorner);
    let dab = Edit::Dab {
        brush: Brush::new(Tool::Inflate),
        at: FacePoint::at_vertex(reference.sculpt(), tip).expect("a point"),
        drag_mm: glam::Vec3::ZERO,
    };
    let beside = reference.sculpt().topology().neighbours(corner)[0] as usize;
    let first = vec![
        Edit::Procedure {
            kind: ProcedureKind::Chin,
            key: "projection".into(),
            value: 3.0,
        },
        dab.clone(),
        dab,
        Edit::EndStroke {
            name: "inflate stroke".into(),
        },
        // A landmark that is not on the face: refused, and the edits after it still run.
        Edit::MoveLandmark {
            landmark: Landmark::Chin,
            to: FacePoint {
                triangle: u32::MAX,
                weights: glam::Vec3::splat(1.0 / 3.0),
            },
        },
        Edit::MoveLandmark {
            landmark: Landmark::LeftMouthCorner,
            to: FacePoint::at_vertex(reference.sculpt(), beside).expect("a point"),
        },
        Edit::Procedure {
            kind: ProcedureKind::Lips,
            key: "upper".into(),
            value: 2.0,
        },
        Edit::Undo,
    ];
    for edit in &first {
        h.state_mut().queue(edit.clone());
    }
    // One frame: the edits go to the worker; the face on screen is still the original,
    // with its last picture and a note of what is being applied.
    h.step();
    assert!(h.state().is_busy());
    assert!(h.state().doc.sculpt().current_mm() == &before[..]);
    assert!(h.state().metrics().is_some(), "the last frame stays");
    h.get_by_label_contains("applying chin.projection");
    // Edits made meanwhile queue behind and are applied after.
    let second = vec![
        Edit::Redo,
        Edit::Procedure {
            kind: ProcedureKind::Chin,
            key: "projection".into(),
            value: 5.0,
        },
    ];
    for edit in &second {
        h.state_mut().queue(edit.clone());
    }
    assert_eq!(
        h.state().procedure_value(ProcedureKind::Chin, "projection"),
        5.0,
        "the slider shows the queued value"
    );
    settle(&mut h);
    let error = h.state().error.clone().expect("the refused landmark");
    assert!(error.contains("cannot move chin"), "{error}");
    for edit in first.iter().chain(&second) {
        // The same edits, one by one on this thread.
        let _ = reference.apply(edit);
    }
    let s = &h.state().doc;
    assert_eq!(s.sculpt().procedures(), reference.sculpt().procedures());
    assert_eq!(s.sculpt().procedures().len(), 2, "chin and the redone lips");
    assert!(s.sculpt().current_mm() == reference.sculpt().current_mm());
    assert!(s.sculpt().normals() == reference.sculpt().normals());
    assert_eq!(s.sculpt().labels(), reference.sculpt().labels());
    assert_eq!(s.sculpt().landmarks(), reference.sculpt().landmarks());
    assert_eq!(s.history().undo_len(), reference.history().undo_len());
    assert_eq!(
        s.history().undo_len(),
        5,
        "chin, stroke, landmark, lips, chin"
    );
    assert_eq!(
        s.scene.mesh.positions, reference.scene.mesh.positions,
        "the rendered mesh is the edited one"
    );
    assert_eq!(s.scene.labels, reference.scene.labels);
}

/// The anthropometric landmark `label` as the app shows it on the original face.
fn anthro(h: &Harness<'_, VisageApp>, label: &str) -> visage_face::anthropometry::Located {
    let id = visage_face::anthropometry::LandmarkId::from_label(label).expect("a label");
    h.state()
        .doc
        .anthro_before()
        .expect("located")
        .points
        .get(&id)
        .copied()
        .expect("the landmark")
}

#[test]
fn l_shows_the_anthropometric_landmarks_and_a_dragged_one_is_placed_as_one_undo_step() {
    use visage::app::{LandmarkSet, ToolKind};
    use visage_face::anthropometry::{Measure, Status};
    let mut h = harness();
    settle(&mut h);
    assert!(!h.state().settings.show_anthro);
    h.key_press(egui::Key::L);
    settle(&mut h);
    assert!(h.state().settings.show_anthro, "L shows them");
    let dots = h.state().anthro_on_screen();
    let prn = dots
        .iter()
        .find(|d| d.label == "prn")
        .expect("the nasal tip on screen")
        .clone();
    assert_eq!(prn.status, Status::Found);
    assert!(dots.len() >= 20, "{dots:?}");
    let seen = |dots: &[visage::app::AnthroDot], label: &str| {
        dots.iter()
            .find(|d| d.label == label)
            .is_some_and(|d| d.visible)
    };
    assert!(seen(&dots, "prn") && seen(&dots, "en_l") && seen(&dots, "en_r"));
    // In the left profile the right eye's inner corner is behind the nose.
    h.state_mut()
        .doc
        .scene
        .camera
        .set_view(visage_render::View::Left);
    h.state_mut().invalidate();
    settle(&mut h);
    let profile = h.state().anthro_on_screen();
    assert!(
        seen(&profile, "prn") && !seen(&profile, "en_r"),
        "{profile:?}"
    );
    h.state_mut()
        .doc
        .scene
        .camera
        .set_view(visage_render::View::Front);
    h.state_mut().invalidate();
    settle(&mut h);
    let located = anthro(&h, "prn");
    let nasomental = |h: &Harness<'_, VisageApp>| {
        let changes = h.state().doc.anthro_changes();
        let c = changes
            .iter()
            .find(|c| c.measure == Measure::Nasomental)
            .copied()
            .expect("measured");
        c.before.expect("a value")
    };
    let before = nasomental(&h);
    // The landmark tool drags the anthropometric landmarks in their mode.
    h.get_by_label("Landmarks").click();
    settle(&mut h);
    h.get_by_label("anthropometric").click();
    settle(&mut h);
    assert_eq!(h.state().settings.tool, ToolKind::Landmarks);
    assert_eq!(h.state().settings.landmark_set, LandmarkSet::Farkas);
    let undo = h.state().doc.history().undo_len();
    // Up the nasal dorsum.
    drag(&mut h, prn.at, prn.at + egui::vec2(0.0, -14.0), 6);
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let placed = anthro(&h, "prn");
    assert_eq!(placed.status, Status::Placed);
    assert_ne!(placed.vertex, located.vertex);
    assert_eq!(
        h.state().doc.history().undo_len(),
        undo + 1,
        "one undo step"
    );
    assert!(
        (nasomental(&h) - before).abs() > 0.1,
        "the measurements follow the placed landmark"
    );
    let moved = h
        .state()
        .anthro_on_screen()
        .into_iter()
        .find(|d| d.label == "prn")
        .expect("on screen");
    assert!(moved.at.y < prn.at.y - 5.0, "{:?} → {:?}", prn.at, moved.at);
    h.key_press_modifiers(egui::Modifiers::COMMAND, egui::Key::Z);
    settle(&mut h);
    assert_eq!(anthro(&h, "prn"), located);
    assert!((nasomental(&h) - before).abs() < 1e-9);
}

#[test]
fn the_measurement_window_lists_each_measure_before_and_after_an_edit() {
    use visage_face::anthropometry::Measure;
    let mut h = harness();
    settle(&mut h);
    h.key_press(egui::Key::N);
    settle(&mut h);
    assert!(h.state().settings.show_measurements);
    // egui's fonts have no prime: c′ shows as c'.
    for m in Measure::ALL {
        h.get_by_label(&m.name().replace('′', "'"));
    }
    // Each with its source's tag.
    h.get_by_label_contains("[FI]");
    h.get_by_label_contains("[LB]");
    // Chin forward: the nasomental angle (n–prn–pg) changes.
    h.state_mut()
        .set_procedure(ProcedureKind::Chin, "projection", 6.0);
    settle(&mut h);
    let changes = h.state().doc.anthro_changes();
    let c = changes
        .iter()
        .find(|c| c.measure == Measure::Nasomental)
        .expect("measured");
    let (before, after) = (c.before.expect("before"), c.after.expect("after"));
    assert!((after - before).abs() > 0.5, "{before} → {after}");
    h.get_by_label(&format!("{before:.1}°"));
    h.get_by_label(&format!("{after:.1}°"));
    h.get_by_label(&format!("{:+.2}", after - before));
    let (lo, hi, _) = Measure::Nasomental.band();
    h.get_by_label(&format!("{lo} to {hi}°"));
    // The asymmetry before and after, measured off the UI thread.
    let line = h
        .get_by_label_contains("asymmetry against the mirror image: RMS")
        .value()
        .unwrap_or_default();
    assert!(!line.contains('…'), "measured: {line}");
    // The paired landmarks, per axis, folded until asked for.
    assert!(h.query_by_label("endocanthion (en)").is_none());
    h.get_by_label("paired landmarks, left − right mirrored (mm)")
        .click();
    settle(&mut h);
    h.get_by_label("endocanthion (en)");
    h.get_by_label("cheilion (ch)");
    h.key_press(egui::Key::N);
    settle(&mut h);
    assert!(
        h.query_by_label(Measure::Nasomental.name()).is_none(),
        "N closes it"
    );
}

#[test]
fn the_asymmetry_view_maps_a_one_sided_edit_with_the_range_set_in_the_window() {
    use visage::app::{Edit, ViewKind};
    use visage_face::regions::Region;
    use visage_face::sculpt::{Brush, FacePoint, Tool};
    let mut h = harness();
    settle(&mut h);
    // Inflate the left cheek only.
    let at = {
        let s = h.state().doc.sculpt();
        let v = (0..s.vertex_count())
            .filter(|&v| s.region(v) == Region::Cheeks && s.original_mm()[v].x > 0.0)
            .max_by(|&a, &b| s.original_mm()[a].z.total_cmp(&s.original_mm()[b].z))
            .expect("a left cheek");
        FacePoint::at_vertex(s, v).expect("a point")
    };
    let brush = Brush {
        radius_mm: 15.0,
        strength: 1.0,
        mirror: false,
        ..Brush::new(Tool::Inflate)
    };
    for _ in 0..3 {
        h.state_mut().queue(Edit::Dab {
            brush,
            at,
            drag_mm: glam::Vec3::ZERO,
        });
    }
    h.state_mut().queue(Edit::EndStroke {
        name: "inflate".into(),
    });
    settle(&mut h);
    let image = h.state_mut().screenshot(240, 200).expect("the picture");
    h.key_press(egui::Key::A);
    settle(&mut h);
    assert_eq!(h.state().settings.view, ViewKind::Asymmetry);
    assert_eq!(
        h.state().settings.asymmetry_range_mm,
        5.0,
        "±5 mm by default"
    );
    let wide = h.state_mut().screenshot(240, 200).expect("the picture");
    assert!(wide.as_raw() != image.as_raw(), "the map is not the image");
    // The legend along the bottom: red at its right end, blue at its left.
    let legend_y = 200 - visage_render::heatmap::DISPLACEMENT_LEGEND_PX + 8;
    let [r, _, b] = wide.get_pixel(240 - 240 / 8 - 3, legend_y).0.map(i32::from);
    assert!(r > b + 60, "red end {r} {b}");
    let [r, _, b] = wide.get_pixel(240 / 8 + 3, legend_y).0.map(i32::from);
    assert!(b > r + 60, "blue end {r} {b}");
    // The window reads the asymmetry before and after, and sets the range.
    h.key_press(egui::Key::N);
    settle(&mut h);
    let line = h
        .get_by_label_contains("asymmetry against the mirror image: RMS")
        .value()
        .unwrap_or_default();
    let numbers: Vec<f32> = line
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .filter_map(|t| t.parse().ok())
        .collect();
    assert_eq!(numbers.len(), 4 + 1, "{line}"); // RMS ×2, p95 ×2 and the 95 of p95
    let (rms_before, rms_after) = (numbers[0], numbers[1]);
    assert!(rms_after > rms_before + 0.05, "{line}");
    h.get_by_label("asymmetry map range ±")
        .set_value_accesskit(1.0);
    settle(&mut h);
    assert_eq!(h.state().settings.asymmetry_range_mm, 1.0);
    let narrow = h.state_mut().screenshot(240, 200).expect("the picture");
    let redness = |img: &image::RgbImage| {
        img.pixels()
            .take((240 * 160) as usize)
            .filter(|p| i32::from(p.0[0]) > i32::from(p.0[2]) + 40)
            .count()
    };
    assert!(
        redness(&narrow) > redness(&wide),
        "a narrower range colours more of the cheek: {} vs {}",
        redness(&narrow),
        redness(&wide)
    );
}

#[test]
fn a_placed_anthropometric_landmark_is_saved_with_the_session_and_reopens() {
    use visage::app::Edit;
    use visage_face::anthropometry::{LandmarkId, Status};
    use visage_face::sculpt::FacePoint;
    let mut h = harness();
    settle(&mut h);
    let located = anthro(&h, "en_l");
    let v = located.vertex.expect("on a vertex") as usize;
    let beside = h.state().doc.sculpt().topology().neighbours(v)[0] as usize;
    let to = FacePoint::at_vertex(h.state().doc.sculpt(), beside).expect("a point");
    h.state_mut().queue(Edit::PlaceAnthro {
        id: LandmarkId::from_label("en_l").expect("en_l"),
        to,
    });
    settle(&mut h);
    let placed = anthro(&h, "en_l");
    assert_eq!(placed.status, Status::Placed);
    assert_eq!(placed.vertex, Some(beside as u32));
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("placed.visage.json");
    h.state_mut().save_session(&path);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let mut reopened = harness();
    settle(&mut reopened);
    assert_eq!(anthro(&reopened, "en_l"), located);
    reopened.state_mut().open(path);
    settle(&mut reopened);
    assert!(
        reopened.state().error.is_none(),
        "{:?}",
        reopened.state().error
    );
    assert_eq!(anthro(&reopened, "en_l"), placed);
    assert_eq!(anthro(&reopened, "prn").status, Status::Found);
}

#[test]
fn compare_with_scan_maps_the_distance_and_tables_it_per_region() {
    use visage::app::ViewKind;
    let mut h = harness();
    settle(&mut h);
    let dir = tempfile::tempdir().expect("temp dir");
    // The "outcome": this face with its chin brought forward 4 mm, exported; then the
    // edit undone, so the face compared is the one before surgery.
    h.state_mut()
        .set_procedure(ProcedureKind::Chin, "projection", 4.0);
    settle(&mut h);
    let scan = dir.path().join("outcome.obj");
    h.state_mut().export_mesh(&scan);
    h.state_mut().undo();
    settle(&mut h);
    let image = h.state_mut().screenshot(480, 400).expect("the picture");
    h.state_mut().compare_with_scan(scan.clone());
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let result = h.state().scan.clone().expect("a comparison");
    let chin = result
        .comparison
        .regions
        .iter()
        .find(|r| r.region == visage_face::regions::Region::Chin)
        .expect("the chin");
    assert!(
        (3.3..=4.3).contains(&chin.peak_mm),
        "chin peak {}",
        chin.peak_mm
    );
    assert!(!result.edited);
    assert_eq!(h.state().settings.view, ViewKind::DistanceToScan);
    // The window tables every region and the whole face.
    h.get_by_label("Distance to scan");
    h.get_by_label("whole face");
    // The chin's peak is the face's: both rows read it.
    let peak = format!("{:+.2}", chin.peak_mm);
    assert_eq!(h.query_all_by_label(&peak).count(), 2, "{peak}");
    let map = h.state_mut().screenshot(480, 400).expect("the picture");
    assert!(map.as_raw() != image.as_raw(), "the map is not the image");
    let redness = |img: &image::RgbImage| {
        img.pixels()
            .take((480 * 360) as usize)
            .filter(|p| i32::from(p.0[0]) > i32::from(p.0[2]) + 40)
            .count()
    };
    assert!(redness(&map) > 50, "the chin reads red: {}", redness(&map));
    // A file that is not a mesh: a message, and the app goes on.
    let bad = dir.path().join("not-a-mesh.obj");
    std::fs::write(&bad, "this is not an OBJ\n").expect("write");
    h.state_mut().compare_with_scan(bad);
    settle(&mut h);
    let error = h.state().error.clone().expect("an error");
    assert!(error.contains("not-a-mesh.obj"), "{error}");
}

#[test]
fn file_export_report_pdf_writes_the_clinical_report_and_says_so() {
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("chin report.pdf");
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .set_procedure(ProcedureKind::Chin, "projection", 4.0);
    settle(&mut h);
    // File → Export report (PDF)…: the path window, prefilled with the PDF's name.
    h.get_by_label("File").click();
    settle(&mut h);
    h.get_by_label("Export report (PDF)…").click();
    settle(&mut h);
    let prompt = h.state_mut().file_prompt.as_mut().expect("the path window");
    assert!(
        prompt.text.ends_with("visage-report.pdf"),
        "{}",
        prompt.text
    );
    prompt.text = path.display().to_string();
    h.get_by_label("Export").click();
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let pdf = std::fs::read(&path).expect("the PDF is written");
    assert!(
        pdf.starts_with(b"%PDF-") && pdf.len() > 20_000,
        "{} bytes",
        pdf.len()
    );
    assert_eq!(h.state().status, format!("saved {}", path.display()));
    h.get_by_label_contains(&format!("saved {}", path.display()));
}

#[test]
fn opening_a_mesh_the_template_does_not_fit_says_so_in_the_status_bar() {
    let dir = tempfile::tempdir().expect("temp dir");
    let ball = dir.path().join("ball.obj");
    visage_mesh::export::save(&visage_mesh::shapes::icosphere(90.0, 4), &ball).expect("export");
    let mut h = harness();
    settle(&mut h);
    assert!(h.state().doc.fit_doubts().is_empty(), "the default face");
    h.state_mut().open(ball.clone());
    settle(&mut h);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    assert_eq!(h.state().doc.path.as_deref(), Some(ball.as_path()));
    let doubts = h.state().doc.fit_doubts();
    assert!(
        doubts.iter().any(|d| d.contains("could not be fitted")),
        "{doubts:?}"
    );
    assert!(
        h.state().status.contains("may be wrong"),
        "{}",
        h.state().status
    );
}
