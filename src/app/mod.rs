//! The desktop app: an eframe/egui front end over `visage-core`. Every picture and
//! number comes from the core; these modules only lay it out and route input.

mod document;
mod menu;
mod panels;
mod viewport;

use std::path::PathBuf;

use eframe::egui;
use serde::{Deserialize, Serialize};
use visage_core::{Shading, ShadingMode};

pub use document::Document;
use viewport::Viewport;
pub use viewport::{Metrics, ViewKind};

/// What a left drag in the viewport does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ToolKind {
    /// Orbit the camera.
    Orbit,
    /// Paint the selected region.
    PaintRegion,
}

/// Settings that persist between runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The shading mode and its parameters.
    pub shading: Shading,
    /// What the viewport shows.
    pub view: ViewKind,
    /// Split position, 0–1 from the left.
    pub split: f32,
    /// Recently opened files, newest first.
    pub recent: Vec<PathBuf>,
    /// The active tool.
    pub tool: ToolKind,
    /// The region the paint tool paints.
    pub paint_region: visage_core::regions::Region,
    /// Brush radius, mm.
    pub brush_radius_mm: f32,
    /// Paint the mirror image too.
    pub mirror: bool,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            shading: Shading::new(ShadingMode::Cubic),
            view: ViewKind::Image,
            split: 0.5,
            recent: Vec::new(),
            tool: ToolKind::Orbit,
            paint_region: visage_core::regions::Region::Nose,
            brush_radius_mm: 8.0,
            mirror: true,
        }
    }
}

/// The app's state.
pub struct VisageApp {
    /// The open face and its edits.
    pub doc: Document,
    /// Persisted settings.
    pub settings: Settings,
    viewport: Viewport,
    /// An error for the user, shown until dismissed.
    pub error: Option<String>,
    /// A passing note in the status bar.
    pub status: String,
    show_shortcuts: bool,
    show_about: bool,
    autosave: visage_core::session::Autosave,
}

impl VisageApp {
    /// The app on the default face (or `file`), with persisted settings when eframe has
    /// storage.
    pub fn new(cc: &eframe::CreationContext<'_>, file: Option<PathBuf>) -> VisageApp {
        let settings = cc
            .storage
            .and_then(|s| eframe::get_value::<Settings>(s, eframe::APP_KEY))
            .unwrap_or_default();
        let mut app = VisageApp::with_settings(settings);
        if let Some(path) = file {
            app.open(path);
        }
        app
    }

    /// The app on the default face with `settings` (no eframe needed: tests use it).
    pub fn with_settings(settings: Settings) -> VisageApp {
        VisageApp {
            doc: Document::default_face(),
            settings,
            viewport: Viewport::default(),
            error: None,
            status: "default face (MakeHuman, CC0)".into(),
            show_shortcuts: false,
            show_about: false,
            autosave: visage_core::session::Autosave::new(
                std::env::temp_dir().join("visage-autosave.visage.json"),
                visage_core::session::Autosave::DEFAULT_INTERVAL,
                std::time::Instant::now(),
            ),
        }
    }

    /// Saves the session to `path` (atomically); the outcome goes to the status bar or
    /// the error message.
    pub fn save_session(&mut self, path: &std::path::Path) {
        match self.doc.save_session(path, &self.settings.shading) {
            Ok(()) => {
                self.status = format!("saved {}", path.display());
                self.autosave.path = visage_core::session::Autosave::recovery_path(path);
            }
            Err(e) => self.error = Some(format!("{e:#}")),
        }
    }

    /// Writes the recovery file when the autosave interval has passed and there are
    /// edits.
    fn autosave_tick(&mut self) {
        if self.doc.history.undo_len() == 0 && self.doc.sculpt.procedures.is_empty() {
            return;
        }
        let session = self.doc.session(&self.settings.shading);
        if let Err(e) = self.autosave.tick(std::time::Instant::now(), &session) {
            self.status = format!("autosave failed: {e}");
        }
    }

    /// Opens a mesh file; on failure the message is shown and the current face stays.
    pub fn open(&mut self, path: PathBuf) {
        match Document::open(&path) {
            Ok((doc, shading)) => {
                if let Some(shading) = shading {
                    self.settings.shading = shading;
                }
                self.status = format!("opened {}", path.display());
                self.settings.recent.retain(|p| p != &path);
                self.settings.recent.insert(0, path);
                self.settings.recent.truncate(8);
                self.doc = doc;
                self.viewport.invalidate();
            }
            Err(e) => self.error = Some(format!("{e:#}")),
        }
    }

    /// Sets the shading mode (and re-renders).
    pub fn set_mode(&mut self, mode: ShadingMode) {
        self.settings.shading.mode = mode;
        self.viewport.invalidate();
    }

    /// The latest metrics of the selected mode against exact Phong.
    pub fn metrics(&self) -> Option<&viewport::Metrics> {
        self.viewport.metrics()
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let pressed = |k: KeyboardShortcut| ctx.input_mut(|i| i.consume_shortcut(&k));
        if pressed(KeyboardShortcut::new(
            Modifiers::COMMAND | Modifiers::SHIFT,
            Key::Z,
        )) {
            self.redo();
        } else if pressed(KeyboardShortcut::new(Modifiers::COMMAND, Key::Z)) {
            self.undo();
        }
        if pressed(KeyboardShortcut::new(Modifiers::COMMAND, Key::O)) {
            menu::open_dialog(self);
        }
        if pressed(KeyboardShortcut::new(Modifiers::COMMAND, Key::S)) {
            menu::save_dialog(self, false);
        }
        if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::F12)) {
            menu::export_screenshot_dialog(self);
        }
        if ctx.memory(|m| m.focused().is_none()) {
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::M)) {
                let next = if self.settings.shading.mode == ShadingMode::Phong {
                    ShadingMode::Cubic
                } else {
                    ShadingMode::Phong
                };
                self.set_mode(next);
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::H)) {
                self.settings.view = if self.settings.view == ViewKind::Heatmap {
                    ViewKind::Image
                } else {
                    ViewKind::Heatmap
                };
            }
            for (key, id) in [
                (Key::Num1, 1),
                (Key::Num2, 2),
                (Key::Num3, 3),
                (Key::Num4, 4),
                (Key::Num5, 5),
                (Key::Num6, 6),
                (Key::Num7, 7),
            ] {
                if pressed(KeyboardShortcut::new(Modifiers::NONE, key))
                    && let Some(region) = visage_core::regions::Region::from_id(id)
                {
                    self.settings.paint_region = region;
                    self.settings.tool = ToolKind::PaintRegion;
                }
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::OpenBracket)) {
                self.settings.brush_radius_mm = (self.settings.brush_radius_mm / 1.25).max(1.0);
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::CloseBracket)) {
                self.settings.brush_radius_mm = (self.settings.brush_radius_mm * 1.25).min(60.0);
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::Space)) {
                self.settings.view = if self.settings.view == ViewKind::Split {
                    ViewKind::Image
                } else {
                    ViewKind::Split
                };
            }
        }
    }

    /// Undoes the last edit.
    pub fn undo(&mut self) {
        if let Some(name) = self.doc.undo() {
            self.status = format!("undid {name}");
            self.viewport.invalidate();
        }
    }

    /// Redoes the last undone edit.
    pub fn redo(&mut self) {
        if let Some(name) = self.doc.redo() {
            self.status = format!("redid {name}");
            self.viewport.invalidate();
        }
    }

    fn error_ui(&mut self, ctx: &egui::Context) {
        let mut open = self.error.is_some();
        if let Some(message) = self.error.clone() {
            egui::Window::new("Error")
                .collapsible(false)
                .resizable(false)
                .open(&mut open)
                .show(ctx, |ui| {
                    ui.label(message);
                    if ui.button("Dismiss").clicked() {
                        self.error = None;
                    }
                });
        }
        if !open {
            self.error = None;
        }
    }

    fn dropped_files(&mut self, ctx: &egui::Context) {
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        });
        if let Some(path) = dropped.into_iter().next() {
            self.open(path);
        }
    }
}

impl eframe::App for VisageApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let ctx = ui.ctx().clone();
        self.shortcuts(&ctx);
        self.dropped_files(&ctx);
        egui::Panel::top("menu").show(ui, |ui| menu::menu_bar_ui(self, ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar_ui(ui));
        egui::Panel::left("tools")
            .resizable(true)
            .default_size(250.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| panels::left_panel_ui(self, ui));
            });
        egui::Panel::right("inspector")
            .resizable(true)
            .default_size(270.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| panels::right_panel_ui(self, ui));
            });
        egui::CentralPanel::default().show(ui, |ui| {
            let VisageApp {
                doc,
                settings,
                viewport,
                ..
            } = self;
            viewport.viewport_ui(ui, doc, settings);
        });
        self.error_ui(&ctx);
        menu::windows_ui(self, &ctx);
        self.autosave_tick();
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.settings);
    }
}

impl VisageApp {
    fn status_bar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let mesh = &self.doc.scene.mesh;
            ui.label(format!(
                "{} · {} vertices · {} triangles · {:.1} mm per unit",
                mesh.source,
                mesh.vertex_count(),
                mesh.triangle_count(),
                mesh.unit_mm
            ));
            ui.separator();
            ui.label(&self.status);
        });
    }

    /// Marks the viewport for re-rendering.
    pub fn invalidate(&mut self) {
        self.viewport.invalidate();
    }

    /// Renders the current view offscreen at `width × height` and writes it as PNG; the
    /// outcome goes to the status bar or the error message.
    pub fn export_screenshot(&mut self, path: &std::path::Path, width: u32, height: u32) {
        menu::export_screenshot(self, path, width, height);
    }

    /// The viewport's image as it is shown (for screenshots).
    pub fn screenshot(&mut self, width: u32, height: u32) -> image::RgbImage {
        self.viewport
            .offscreen(&self.doc, &self.settings, width, height)
    }
}

/// Runs the desktop app (blocking until the window closes).
pub fn run(file: Option<PathBuf>) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 900.0])
            .with_title("Visage")
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        ..Default::default()
    };
    eframe::run_native(
        "Visage",
        options,
        Box::new(move |cc| Ok(Box::new(VisageApp::new(cc, file)))),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
