//! The desktop app driven through egui_kittest: the real `VisageApp` in a harness.

use eframe::egui;
use egui_kittest::Harness;
use egui_kittest::kittest::Queryable;
use visage::app::{Settings, VisageApp};
use visage_core::ShadingMode;
use visage_core::sculpt::ProcedureKind;

fn harness() -> Harness<'static, VisageApp> {
    Harness::builder()
        .with_size(egui::vec2(1280.0, 820.0))
        .build_eframe(|_cc| VisageApp::with_settings(Settings::default()))
}

/// Steps the app until its background work (loading, rendering, exports) is done.
fn settle(h: &mut Harness<'_, VisageApp>) {
    let start = std::time::Instant::now();
    loop {
        // `step`, not `run`: the status bar's spinner repaints while work is running.
        h.step();
        if !h.state().is_busy() {
            // One more pass so the panels show what just arrived.
            h.run();
            return;
        }
        assert!(
            start.elapsed() < std::time::Duration::from_secs(120),
            "the app is still busy after 120 s"
        );
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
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
    // The M key toggles back to cubic.
    h.key_press(egui::Key::M);
    settle(&mut h);
    assert_eq!(h.state().settings.shading.mode, ShadingMode::Cubic);
}

#[test]
fn a_procedure_slider_value_shows_its_volume_and_undoes() {
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .doc
        .set_procedure_value(ProcedureKind::Chin, "projection", 4.0)
        .expect("in range");
    h.state_mut().invalidate();
    settle(&mut h);
    let edit = h.state().metrics().and_then(|m| m.edit).expect("an edit");
    assert!(edit.0 > 0.5 && (edit.1 - 4.0).abs() < 0.4, "{edit:?}");
    h.get_by_label_contains("volume change +");
    h.state_mut().undo();
    settle(&mut h);
    assert!(h.state().doc.sculpt.procedures.is_empty());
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
    use visage_core::regions::Region;
    let mut h = harness();
    settle(&mut h);
    let before = h.state().doc.sculpt.labels.clone();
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
    let after = h.state().doc.sculpt.labels.clone();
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
        h.state().doc.sculpt.labels,
        before,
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
        .doc
        .set_procedure_value(ProcedureKind::Rhinoplasty, "hump", 2.0)
        .expect("in range");
    h.state_mut().set_mode(ShadingMode::Quadratic);
    h.state_mut().doc.scene.camera.yaw_deg = 30.0;
    let dir = tempfile::tempdir().expect("temp dir");
    let path = dir.path().join("face.visage.json");
    h.state_mut().save_session(&path);
    assert!(h.state().error.is_none(), "{:?}", h.state().error);
    let edited: Vec<glam::Vec3> = h.state().doc.sculpt.current_mm().to_vec();
    let mut other = harness();
    settle(&mut other);
    other.state_mut().open(path);
    settle(&mut other);
    let s = other.state();
    assert!(s.error.is_none(), "{:?}", s.error);
    assert_eq!(s.doc.sculpt.procedures.len(), 1);
    assert_eq!(s.settings.shading.mode, ShadingMode::Quadratic);
    assert_eq!(s.doc.scene.camera.yaw_deg, 30.0);
    assert!(
        s.doc.sculpt.current_mm() == &edited[..],
        "the edit comes back bit for bit"
    );
}

#[test]
fn every_view_renders_its_own_picture() {
    use visage::app::ViewKind;
    let mut h = harness();
    settle(&mut h);
    h.state_mut()
        .doc
        .set_procedure_value(ProcedureKind::Chin, "projection", 4.0)
        .expect("in range");
    let mut pictures = Vec::new();
    for view in ViewKind::ALL {
        h.state_mut().settings.view = view;
        settle(&mut h);
        let img = h.state_mut().screenshot(200, 160);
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
