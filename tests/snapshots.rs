//! Snapshots of the main window states, rendered by wgpu (llvmpipe headless): the
//! committed pictures in `tests/snapshots/` are the reference; `UPDATE_SNAPSHOTS=1`
//! rewrites them after an intended change of the UI.

use eframe::egui;
use egui_kittest::kittest::Queryable;
use egui_kittest::{Harness, SnapshotOptions};
use visage::app::{RendererChoice, Settings, ViewKind, VisageApp};
use visage_render::ShadingMode;

mod common;
use common::settle;

fn harness(settings: Settings) -> Harness<'static, VisageApp> {
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .wgpu()
        .build_eframe(move |_cc| VisageApp::with_settings(settings))
}

/// Settings whose pictures are deterministic: no timing overlay (its milliseconds
/// change from run to run).
fn settings() -> Settings {
    Settings {
        show_timing: false,
        ..Settings::default()
    }
}

/// Small differences of font anti-aliasing between Mesa builds pass; a changed panel or
/// picture does not.
fn options() -> SnapshotOptions {
    SnapshotOptions::new().threshold(1.5).max_failed_pixels(400)
}

#[test]
fn main_window_on_the_default_face() {
    let mut h = harness(settings());
    settle(&mut h);
    h.snapshot_options("main_window", &options());
}

#[test]
fn error_heatmap_of_the_linear_mode() {
    let mut h = harness(settings());
    settle(&mut h);
    h.state_mut().set_mode(ShadingMode::Linear);
    h.key_press(egui::Key::H);
    settle(&mut h);
    assert_eq!(h.state().settings.view, ViewKind::Heatmap);
    h.snapshot_options("heatmap_linear", &options());
}

#[test]
fn region_painting_with_the_region_view() {
    let mut h = harness(Settings {
        view: ViewKind::Regions,
        ..settings()
    });
    settle(&mut h);
    h.key_press(egui::Key::Num1);
    settle(&mut h);
    h.snapshot_options("regions_paint_tool", &options());
}

#[test]
fn datapath_mode_with_a_procedure_in_before_after() {
    let mut h = harness(Settings {
        view: ViewKind::BeforeAfter,
        ..settings()
    });
    settle(&mut h);
    h.state_mut()
        .set_procedure(visage_face::sculpt::ProcedureKind::Chin, "projection", 6.0);
    h.state_mut().set_mode(ShadingMode::Datapath);
    // Three-quarter: the chin and its projection both show.
    h.state_mut()
        .doc
        .scene
        .camera
        .set_view(visage_render::View::ThreeQuarterLeft);
    h.state_mut().invalidate();
    settle(&mut h);
    h.get_by_label_contains("volume change +");
    h.snapshot_options("datapath_before_after", &options());
}

/// The app on a window device made as the app makes its own, with `settings`.
fn gpu_harness(settings: Settings) -> Harness<'static, VisageApp> {
    Harness::builder()
        .with_size(egui::vec2(1280.0, 800.0))
        .wgpu_setup(visage::app::wgpu_setup())
        .build_eframe(move |cc| {
            let mut app = VisageApp::with_settings(settings);
            app.attach_gpu(cc.wgpu_render_state.clone());
            app
        })
}

/// Of the viewport's middle in two windows' pictures, the pixels more than 3 levels
/// apart, and the pixels compared.
fn viewport_pixels_off(a: &image::RgbaImage, b: &image::RgbaImage) -> (usize, usize) {
    let (mut off, mut compared) = (0, 0);
    for y in 100..700 {
        for x in 400..900 {
            let (p, q) = (a.get_pixel(x, y), b.get_pixel(x, y));
            compared += 1;
            off += usize::from(p.0.iter().zip(q.0).any(|(u, v)| u.abs_diff(v) > 3));
        }
    }
    (off, compared)
}

#[test]
fn the_gpu_renderer_draws_the_viewport_on_the_windows_device() {
    let mut h = gpu_harness(Settings {
        renderer: RendererChoice::Gpu,
        ..settings()
    });
    settle(&mut h);
    let adapter = h.state().renderer_in_use().expect("the GPU draws");
    assert!(!adapter.is_empty());
    assert!(
        h.state().gpu_shown(),
        "the viewport shows the GPU's picture"
    );
    h.snapshot_options("gpu_viewport", &options());
    // The face on screen is the CPU viewport's, colours and background included.
    let gpu_window = h.render().expect("the GPU window");
    let mut cpu = harness(settings());
    settle(&mut cpu);
    let cpu_window = cpu.render().expect("the CPU window");
    let (off, compared) = viewport_pixels_off(&gpu_window, &cpu_window);
    assert!(
        off * 100 < compared,
        "{off} of {compared} viewport pixels differ from the CPU's by more than 3 levels"
    );
    // The heatmap is the GPU's too, and so are the edit's views, with the CPU window's
    // pictures.
    h.key_press(egui::Key::H);
    settle(&mut h);
    assert!(h.state().gpu_shown(), "the heatmap is drawn on the GPU");
    for app in [h.state_mut(), cpu.state_mut()] {
        app.set_procedure(visage_face::sculpt::ProcedureKind::Chin, "projection", 6.0);
        app.doc
            .scene
            .camera
            .set_view(visage_render::View::ThreeQuarterLeft);
        app.invalidate();
    }
    for view in [ViewKind::BeforeAfter, ViewKind::Displacement] {
        h.state_mut().settings.view = view;
        cpu.state_mut().settings.view = view;
        settle(&mut h);
        settle(&mut cpu);
        assert!(h.state().gpu_shown(), "{view:?} is drawn on the GPU");
        let (gpu_window, cpu_window) = (h.render().expect("GPU"), cpu.render().expect("CPU"));
        let (off, compared) = viewport_pixels_off(&gpu_window, &cpu_window);
        eprintln!("{view:?}: {off} of {compared} pixels differ by more than 3 levels");
        assert!(
            off * 100 < compared,
            "{view:?}: {off} of {compared} viewport pixels differ from the CPU's"
        );
    }
    // A screenshot of a view the GPU draws comes from the GPU, at the size asked.
    let dir = tempfile::tempdir().expect("a temporary folder");
    let path = dir.path().join("gpu_shot.png");
    h.state_mut().export_screenshot(&path, 900, 700);
    settle(&mut h);
    let status = h.state().status.clone();
    assert!(status.contains("GPU renderer"), "{status}");
    let shot = image::open(&path).expect("the screenshot").to_rgb8();
    assert_eq!(shot.dimensions(), (900, 700));
    assert_ne!(
        shot.get_pixel(450, 350),
        shot.get_pixel(3, 3),
        "a face on the background"
    );
    // Auto keeps the CPU core on a CPU adapter such as lavapipe.
    h.state_mut().settings.view = ViewKind::Image;
    h.state_mut().settings.renderer = RendererChoice::Auto;
    settle(&mut h);
    match h.state().renderer_in_use() {
        Ok(adapter) => assert!(h.state().gpu_shown(), "{adapter}"),
        Err(why) => {
            assert!(why.contains("CPU"), "{why}");
            assert!(!h.state().gpu_shown());
        }
    }
    h.state_mut().settings.renderer = RendererChoice::Cpu;
    settle(&mut h);
    assert!(!h.state().gpu_shown());
}
