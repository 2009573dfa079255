//! The menu bar, file dialogs and the help windows.

use eframe::egui;

use super::VisageApp;
use super::file_prompt::{self, FileAction};
use super::view::ViewKind;
use visage_render::View;

/// File, Edit, View and Help.
pub fn menu_bar_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    egui::MenuBar::new().ui(ui, |ui| {
        ui.menu_button("File", |ui| {
            if ui.button("Open mesh or session…  (Ctrl+O)").clicked() {
                file_prompt::ask(app, FileAction::Open);
            }
            if ui.button("Save session  (Ctrl+S)").clicked() {
                save(app);
            }
            if ui.button("Save session as…").clicked() {
                file_prompt::ask(app, FileAction::SaveSessionAs);
            }
            ui.menu_button("Recent", |ui| {
                for path in app.settings.recent.clone() {
                    if ui.button(path.display().to_string()).clicked() {
                        app.open(path);
                    }
                }
            });
            if ui.button("Clean up mesh…").clicked() {
                app.cleanup.open = true;
            }
            if ui
                .add_enabled(
                    !app.cleanup.before.is_empty(),
                    egui::Button::new("Undo clean-up step"),
                )
                .clicked()
            {
                super::cleanup::undo_cleanup(app);
            }
            if ui.button("Compare with scan…").clicked() {
                file_prompt::ask(app, FileAction::CompareScan);
            }
            if ui.button("Export screenshot…  (F12)").clicked() {
                file_prompt::ask(app, FileAction::Screenshot);
            }
            ui.menu_button("Screenshot size", |ui| {
                let own = app.viewport_size();
                ui.radio_value(
                    &mut app.settings.export_size,
                    None,
                    format!("the viewport's ({}×{})", own[0], own[1]),
                );
                const PRESETS: [[u32; 2]; 4] =
                    [[1280, 960], [1920, 1080], [2048, 2048], [3840, 2160]];
                for size in PRESETS {
                    ui.radio_value(
                        &mut app.settings.export_size,
                        Some(size),
                        format!("{}×{}", size[0], size[1]),
                    );
                }
                // Any other size, typed or dragged.
                ui.horizontal(|ui| {
                    let mut size = app.settings.export_size.unwrap_or(own);
                    let custom = app
                        .settings
                        .export_size
                        .is_some_and(|s| !PRESETS.contains(&s));
                    if ui.radio(custom, "custom").clicked() {
                        app.settings.export_size = Some(size);
                    }
                    let width = ui.label("width");
                    let w = ui
                        .add(
                            egui::DragValue::new(&mut size[0])
                                .range(16..=8192)
                                .suffix(" px"),
                        )
                        .labelled_by(width.id);
                    let height = ui.label("height");
                    let h = ui
                        .add(
                            egui::DragValue::new(&mut size[1])
                                .range(16..=8192)
                                .suffix(" px"),
                        )
                        .labelled_by(height.id);
                    if w.changed() || h.changed() {
                        app.settings.export_size = Some(size);
                    }
                });
                ui.checkbox(
                    &mut app.settings.export_overlays,
                    "with the overlays burnt in",
                );
            });
            if ui.button("Export before/after…").clicked() {
                file_prompt::ask(app, FileAction::BeforeAfter);
            }
            if ui.button("Export report…").clicked() {
                file_prompt::ask(app, FileAction::Report);
            }
            if ui.button("Export report (PDF)…").clicked() {
                file_prompt::ask(app, FileAction::PdfReport);
            }
            if ui.button("Export mesh…").clicked() {
                file_prompt::ask(app, FileAction::Mesh);
            }
            if ui.button("Quit").clicked() {
                ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
            }
        });
        ui.menu_button("Edit", |ui| {
            if ui
                .add_enabled(
                    app.doc.history().undo_len() > 0,
                    egui::Button::new("Undo  (Ctrl+Z)"),
                )
                .clicked()
            {
                app.undo();
            }
            if ui
                .add_enabled(
                    app.doc.history().redo_len() > 0,
                    egui::Button::new("Redo  (Ctrl+Shift+Z)"),
                )
                .clicked()
            {
                app.redo();
            }
        });
        ui.menu_button("View", |ui| {
            for (label, view) in [
                ("Front", View::Front),
                ("Left profile", View::Left),
                ("Right profile", View::Right),
                ("Three-quarter left", View::ThreeQuarterLeft),
                ("Three-quarter right", View::ThreeQuarterRight),
            ] {
                if ui.button(label).clicked() {
                    app.doc.scene.camera.set_view(view);
                    app.invalidate();
                }
            }
            ui.separator();
            ui.checkbox(&mut app.settings.show_timing, "Timing overlay  (T)");
            ui.checkbox(
                &mut app.settings.show_anthro,
                "Anthropometric landmarks  (L)",
            );
            ui.checkbox(&mut app.settings.show_measurements, "Measurements  (N)");
            let mut asymmetry = app.settings.view == ViewKind::Asymmetry;
            if ui.checkbox(&mut asymmetry, "Asymmetry map  (A)").changed() {
                app.settings.view = if asymmetry {
                    ViewKind::Asymmetry
                } else {
                    ViewKind::Image
                };
            }
            if ui.button("Reset").clicked() {
                let mesh = std::sync::Arc::clone(&app.doc.scene.mesh);
                app.doc.scene.camera = visage_render::Scene::new(mesh).camera;
                app.settings.view = ViewKind::Image;
                app.invalidate();
            }
        });
        ui.menu_button("Help", |ui| {
            if ui.button("Shortcuts").clicked() {
                app.show_shortcuts = true;
            }
            if ui.button("About").clicked() {
                app.show_about = true;
            }
        });
    });
}

/// The help windows.
pub fn windows_ui(app: &mut VisageApp, ctx: &egui::Context) {
    egui::Window::new("Shortcuts")
        .open(&mut app.show_shortcuts)
        .show(ctx, |ui| {
            egui::Grid::new("keys").show(ui, |ui| {
                for (k, what) in [
                    ("Ctrl+O", "open"),
                    ("Ctrl+S", "save session"),
                    ("Ctrl+Z / Ctrl+Shift+Z", "undo / redo"),
                    ("F12", "screenshot"),
                    ("M", "Phong / the last other mode"),
                    ("H", "error heatmap"),
                    ("Space", "split view"),
                    ("T", "timing overlay"),
                    ("L", "anthropometric landmarks"),
                    ("N", "measurement window"),
                    ("A", "asymmetry map"),
                    ("B", "before / after toggle"),
                    ("1–7", "paint that region"),
                    ("[ and ]", "brush size"),
                    ("Alt+drag / middle-drag", "orbit with any tool"),
                    ("Esc", "cancel opening a file"),
                    ("drag / right-drag / wheel", "orbit / pan / zoom"),
                ] {
                    ui.monospace(k);
                    ui.label(what);
                    ui.end_row();
                }
            });
        });
    egui::Window::new("About Visage").open(&mut app.show_about).show(ctx, |ui| {
        ui.label("Visage: preview facial plastic surgery on a 3D face; a bench for adaptive polynomial shading.");
        ui.label("The default face is derived from the MakeHuman hm08 base mesh (CC0 1.0).");
        ui.label("Scans opened from ../shared/assets keep their own licenses (Lee Perry-Smith: CC BY 3.0, Infinite Realities; ICT FaceKit: MIT).");
        ui.label("Simulation — not a prediction of the surgical result.");
    });
}

/// File → Save session (Ctrl+S): to the session's own file, or where the path window
/// says when there is none yet.
pub fn save(app: &mut VisageApp) {
    match app.doc.session_path.clone() {
        Some(path) => app.save_session(&path),
        None => file_prompt::ask(app, FileAction::SaveSessionAs),
    }
}
