//! The desktop app: an eframe/egui front end over `visage-render` and `visage-face`. Every picture and
//! number comes from the core; these modules only lay it out and route input.

mod asymmetry_worker;
mod cleanup;
mod document;
mod edit_worker;
mod file_prompt;
mod gpu_view;
mod inspector;
mod loading;
mod measurements;
mod menu;
mod panels;
mod render_worker;
mod report;
mod scan_window;
mod scan_worker;
mod settings;
mod tools;
mod view;
mod viewport;
mod worker;

use std::path::PathBuf;
use std::sync::Arc;

use eframe::egui;
use visage_render::ShadingMode;

pub use document::{Document, Edit, Edited};
pub use gpu_view::wgpu_setup;
pub use loading::Loading;
pub use settings::{Compare, LandmarkSet, RendererChoice, Settings, ToolKind};
pub use tools::AnthroDot;
use tools::ToolState;
pub use view::{Metrics, ViewKind};
use viewport::Viewport;
pub use worker::Steps;

/// The app's state.
pub struct VisageApp {
    /// The open face and its edits.
    pub doc: Document,
    /// The document revision last saved (or opened).
    saved_revision: u64,
    /// Persisted settings.
    pub settings: Settings,
    viewport: Viewport,
    /// An error for the user, shown until dismissed.
    pub error: Option<String>,
    /// A passing note in the status bar.
    pub status: String,
    show_shortcuts: bool,
    show_about: bool,
    autosave: visage_face::session::Autosave,
    /// A file being opened in the background.
    pub loading: Option<Loading>,
    /// A recovery file left by a run that did not exit cleanly, offered at start-up.
    pub recovery_offer: Option<PathBuf>,
    /// The tools' state (measurement points, strokes, the inspected pixel).
    pub tools: ToolState,
    /// The path window of a file action, when one is open.
    pub file_prompt: Option<file_prompt::FilePrompt>,
    /// Edits waiting for, or at, the edit worker.
    edits: edit_worker::EditQueue,
    /// File → Clean up mesh…: its window, the step running and the faces before each step.
    cleanup: cleanup::Cleanup,
    /// The face's asymmetry before and after the edit, measured off the UI thread.
    asymmetries: asymmetry_worker::Asymmetries,
    /// A comparison with a scan running (File → Compare with scan…).
    scan_compare: scan_worker::ScanCompare,
    /// The last comparison with a scan, for its view and window.
    pub scan: Option<Arc<scan_worker::ScanResult>>,
}

impl VisageApp {
    /// The app on the default face (or `file`), with persisted settings when eframe has
    /// storage; a recovery file left behind is offered.
    pub fn new(cc: &eframe::CreationContext<'_>, file: Option<PathBuf>) -> VisageApp {
        let settings = cc
            .storage
            .and_then(|s| eframe::get_value::<Settings>(s, eframe::APP_KEY))
            .unwrap_or_default();
        let recovery = eframe::storage_dir("Visage")
            .unwrap_or_else(std::env::temp_dir)
            .join("recovery.visage.json");
        let mut app = VisageApp::with_settings(settings).with_recovery_file(recovery);
        app.attach_gpu(cc.wgpu_render_state.clone());
        if let Some(path) = file {
            app.open(path);
        }
        app
    }

    /// The app on the default face with `settings` (no eframe needed: tests use it),
    /// autosaving to a recovery file in the temp directory.
    pub fn with_settings(mut settings: Settings) -> VisageApp {
        // Settings from an older or hand-edited file may not be usable: say so and start
        // from the default shading rather than render with them.
        let mut status = "ready · Help > Shortcuts lists the keys".to_string();
        if let Err(why) = settings.shading.validate() {
            status = format!("the saved shading settings were reset: {why}");
            settings.shading = Settings::default().shading;
        }
        VisageApp {
            doc: Document::default_face(),
            settings,
            viewport: Viewport::default(),
            error: None,
            status,
            show_shortcuts: false,
            show_about: false,
            autosave: visage_face::session::Autosave::new(
                std::env::temp_dir().join(format!("visage-{}.recovery.json", std::process::id())),
                visage_face::session::Autosave::DEFAULT_INTERVAL,
                std::time::Instant::now(),
            ),
            loading: None,
            recovery_offer: None,
            tools: ToolState::default(),
            file_prompt: None,
            saved_revision: 0,
            edits: edit_worker::EditQueue::default(),
            cleanup: cleanup::Cleanup::default(),
            asymmetries: asymmetry_worker::Asymmetries::default(),
            scan_compare: scan_worker::ScanCompare::default(),
            scan: None,
        }
    }

    /// Autosaves to `path`; if a previous run left that file behind, offers to recover it.
    pub fn with_recovery_file(mut self, path: PathBuf) -> VisageApp {
        if path.is_file() {
            self.recovery_offer = Some(path.clone());
        }
        self.autosave.path = path;
        self
    }

    /// Saves the session to `path` (atomically); the outcome goes to the status bar or
    /// the error message.
    pub fn save_session(&mut self, path: &std::path::Path) {
        // What is saved includes every edit made so far.
        self.finish_edits();
        match self.doc.save_session(path, &self.settings.shading) {
            Ok(()) => {
                self.status = format!("saved {}", path.display());
                self.saved_revision = self.doc.revision;
                // Saved: nothing left to recover.
                let _ = std::fs::remove_file(&self.autosave.path);
            }
            Err(e) => self.error = Some(format!("{e:#}")),
        }
    }

    /// Whether the face has edits that are not saved in a session (edits still queued
    /// count).
    pub fn has_unsaved_edits(&self) -> bool {
        self.edits.is_busy() || (self.doc.revision != self.saved_revision && self.doc.is_edited())
    }

    /// Writes the recovery file when the autosave interval has passed and there are
    /// unsaved edits.
    fn autosave_tick(&mut self) {
        let now = std::time::Instant::now();
        // Runs every frame: the session (a hash of the whole mesh) is built only when due,
        // and not while edits are applied (the next tick saves them).
        if !self.autosave.due(now) || self.edits.is_busy() || !self.has_unsaved_edits() {
            return;
        }
        let session = self.doc.session(&self.settings.shading);
        if let Err(e) = self.autosave.tick(now, &session) {
            self.status = format!("autosave failed: {e}");
        }
    }

    /// Starts opening a mesh or session file in the background; the current face stays
    /// until it has loaded (a failure is shown and changes nothing).
    pub fn open(&mut self, path: PathBuf) {
        if let Some(old) = self.loading.take() {
            old.cancel();
        }
        self.status = format!("opening {}", path.display());
        self.loading = Some(Loading::start(path));
    }

    /// Cancels the load in progress.
    pub fn cancel_loading(&mut self) {
        if let Some(l) = self.loading.take() {
            l.cancel();
            self.status = format!("cancelled opening {}", l.path.display());
        }
    }

    /// Takes in a finished load.
    fn poll_loading(&mut self, ctx: &egui::Context) {
        let Some(result) = self.loading.as_mut().and_then(|l| l.poll(ctx)) else {
            if self.loading.is_some() {
                ctx.request_repaint_after(std::time::Duration::from_millis(30));
            }
            return;
        };
        let Some(loading) = self.loading.take() else {
            return;
        };
        let path = loading.path;
        match result {
            Ok((doc, shading)) => {
                if let Some(shading) = shading {
                    self.settings.shading = shading;
                }
                let doubts = doc.fit_doubts();
                self.status = if doubts.is_empty() {
                    format!("opened {}", path.display())
                } else {
                    format!(
                        "opened {}: its landmarks and regions may be wrong ({}); see Measurements",
                        path.display(),
                        doubts.join("; ")
                    )
                };
                self.settings.recent.retain(|p| p != &path);
                self.settings.recent.insert(0, path);
                self.settings.recent.truncate(8);
                // Edits of the old face are dropped with it.
                self.edits.clear();
                self.doc = doc;
                self.saved_revision = self.doc.revision;
                self.tools = ToolState::default();
                self.viewport.invalidate();
            }
            Err(e) => {
                self.status = format!("could not open {}", path.display());
                // The core's errors name the file already.
                self.error = Some(format!("{e:#}"));
            }
        }
    }

    /// Restores the offered recovery file as an unsaved face.
    pub fn recover(&mut self) {
        if let Some(path) = self.recovery_offer.take() {
            match Document::open_session(&path, &Steps::unobserved()) {
                Ok((mut doc, shading)) => {
                    // Recovered work is not saved anywhere yet.
                    doc.session_path = None;
                    self.edits.clear();
                    self.doc = doc;
                    self.settings.shading = shading;
                    self.saved_revision = u64::MAX;
                    self.status = "recovered the unsaved work of the last run".into();
                    self.viewport.invalidate();
                }
                Err(e) => self.error = Some(format!("cannot recover: {e:#}")),
            }
        }
    }

    /// Discards the offered recovery file.
    pub fn discard_recovery(&mut self) {
        if let Some(path) = self.recovery_offer.take() {
            let _ = std::fs::remove_file(path);
        }
    }

    /// Whether a load, an edit, a render or an export is still running.
    pub fn is_busy(&self) -> bool {
        self.loading.is_some()
            || self.edits.is_busy()
            || self.viewport.is_busy()
            || self.asymmetries.is_busy()
            || self.scan_compare.running().is_some()
            || self.cleanup.is_busy()
    }

    /// Compares the face as it is now (the simulation, when edited) with the scan at
    /// `path`, off the UI thread; the distance view and window show the outcome.
    pub fn compare_with_scan(&mut self, path: PathBuf) {
        self.finish_edits();
        match self.scan_compare.start(&self.doc, path.clone()) {
            Ok(()) => self.status = format!("comparing with {}…", path.display()),
            Err(e) => self.error = Some(format!("cannot compare with {}: {e:#}", path.display())),
        }
    }

    /// Takes in a finished comparison with a scan.
    fn scan_tick(&mut self, ctx: &egui::Context) {
        if self.scan_compare.running().is_some() {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
        }
        match self.scan_compare.poll(ctx) {
            None => {}
            Some(Ok(result)) => {
                let c = &result.comparison;
                self.status = format!(
                    "{}: registered (RMS {:.2} mm{}); distance over the face RMS {:.2} mm, peak {:+.2} mm",
                    result.path.display(),
                    result.registration.icp.rms_mm,
                    if result.registration.reliability.reliable {
                        ""
                    } else {
                        ", UNRELIABLE: see the window"
                    },
                    c.face.rms_mm,
                    c.face.peak_mm
                );
                self.settings.scan_range_mm = visage_face::scan_compare::distance_scale_mm(c);
                let result = Arc::new(result);
                self.viewport.set_scan(Some(Arc::clone(&result)));
                self.scan = Some(result);
                self.settings.show_scan = true;
                self.settings.view = ViewKind::DistanceToScan;
            }
            Some(Err(e)) => self.error = Some(format!("{e:#}")),
        }
    }

    /// Takes in measured asymmetries and, while the measurement window or the asymmetry
    /// view wants it, asks for the face's and hands the edited face's to the viewport.
    fn asymmetry_tick(&mut self, ctx: &egui::Context) {
        let arrived = self.asymmetries.poll(ctx);
        let wanted = self.settings.show_measurements || self.settings.view == ViewKind::Asymmetry;
        if !wanted {
            return;
        }
        let measured = self.asymmetries.of(&self.doc);
        if arrived && let Some(Err(why)) = &measured.after {
            self.error = Some(format!("cannot measure the asymmetry: {why}"));
        }
        self.viewport
            .set_asymmetry(measured.after.and_then(Result::ok));
        if self.asymmetries.is_busy() {
            ctx.request_repaint_after(std::time::Duration::from_millis(30));
        }
    }

    /// Every anthropometric landmark's label, status and where it shows on screen.
    pub fn anthro_on_screen(&self) -> Vec<AnthroDot> {
        self.doc
            .anthro_after()
            .map(|a| self.viewport.anthro_on_screen(&self.doc, &a))
            .unwrap_or_default()
    }

    /// Queues `edit`: it is applied off the UI thread, after the edits queued before it;
    /// the face on screen changes when it is done.
    pub fn queue(&mut self, edit: Edit) {
        self.edits.push(edit);
    }

    /// Takes in the edit worker's answer, if it is there.
    fn poll_edits(&mut self, ctx: &egui::Context) {
        if let Some(done) = self.edits.poll(ctx) {
            self.take_edits(done);
        }
    }

    /// Waits until every queued edit is applied and taken in (before saving).
    pub fn finish_edits(&mut self) {
        loop {
            if let Some(done) = self.edits.wait() {
                self.take_edits(done);
            } else if self.edits.has_queued() {
                self.edits.dispatch(&self.doc);
            } else {
                return;
            }
        }
    }

    fn take_edits(&mut self, done: edit_worker::Done) {
        match done {
            edit_worker::Done::Applied { edited, notes } => {
                if let Some(snapshot) = self.doc.take(*edited) {
                    self.viewport.set_edit_snapshot(self.doc.revision, snapshot);
                }
                self.viewport.invalidate();
                for note in notes {
                    match note {
                        Ok(Some(s)) => self.status = s,
                        Ok(None) => {}
                        Err(e) => self.error = Some(e),
                    }
                }
            }
            edit_worker::Done::Failed(message) => {
                self.error = Some(format!(
                    "the edit failed (the face is as it was): {message}"
                ));
            }
        }
    }

    /// A procedure parameter as the slider shows it: the value the queued edits set, or
    /// the face's.
    pub fn procedure_value(&self, kind: visage_face::sculpt::ProcedureKind, key: &str) -> f32 {
        self.edits
            .pending_value(kind, key)
            .unwrap_or_else(|| self.doc.procedure_value(kind, key))
    }

    /// Every landmark and where it shows on screen (the landmark tool's dots).
    pub fn landmarks_on_screen(&self) -> Vec<(visage_face::regions::Landmark, egui::Pos2)> {
        self.viewport.landmarks_on_screen(&self.doc)
    }

    /// Where the viewport was drawn last.
    pub fn viewport_rect(&self) -> Option<egui::Rect> {
        self.viewport.rect()
    }

    /// The newest rendered set.
    fn rendered(&self) -> Option<&render_worker::RenderSet> {
        self.viewport.rendered()
    }

    /// Sets a procedure parameter as one undoable step (queued; the face re-renders when
    /// it is applied); a value out of range is shown as an error.
    pub fn set_procedure(
        &mut self,
        kind: visage_face::sculpt::ProcedureKind,
        key: &str,
        value: f32,
    ) {
        match visage_face::sculpt::Procedure::new(kind).set(key, value) {
            Ok(()) => self.queue(Edit::Procedure {
                kind,
                key: key.to_string(),
                value,
            }),
            Err(e) => self.error = Some(e.to_string()),
        }
    }

    /// Sets the shading mode (and re-renders).
    pub fn set_mode(&mut self, mode: ShadingMode) {
        self.settings.shading.mode = mode;
        self.settings.shading.runs = mode.default_runs();
        self.viewport.invalidate();
    }

    /// The latest metrics of the selected mode against exact Phong.
    pub fn metrics(&self) -> Option<&view::Metrics> {
        self.viewport.metrics()
    }

    fn shortcuts(&mut self, ctx: &egui::Context) {
        use egui::{Key, KeyboardShortcut, Modifiers};
        let pressed = |k: KeyboardShortcut| ctx.input_mut(|i| i.consume_shortcut(&k));
        // A text field keeps its own undo; a button that has the focus from its click
        // does not stop the app's.
        let typing = ctx
            .memory(|m| m.focused())
            .is_some_and(|id| egui::TextEdit::load_state(ctx, id).is_some());
        let redo = KeyboardShortcut::new(Modifiers::COMMAND | Modifiers::SHIFT, Key::Z);
        let undo = KeyboardShortcut::new(Modifiers::COMMAND, Key::Z);
        if !typing && pressed(redo) {
            self.redo();
        } else if !typing && pressed(undo) {
            self.undo();
        }
        if pressed(KeyboardShortcut::new(Modifiers::COMMAND, Key::O)) {
            file_prompt::ask(self, file_prompt::FileAction::Open);
        }
        if pressed(KeyboardShortcut::new(Modifiers::COMMAND, Key::S)) {
            menu::save(self);
        }
        if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::F12)) {
            file_prompt::ask(self, file_prompt::FileAction::Screenshot);
        }
        if ctx.memory(|m| m.focused().is_none()) {
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::M)) {
                let next = if self.settings.shading.mode == ShadingMode::Phong {
                    self.settings.toggle_mode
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
                    && let Some(region) = visage_face::regions::Region::from_id(id)
                {
                    self.settings.paint_region = region;
                    // Sculpting keeps its tool: the key picks the region its mask keeps.
                    if self.settings.tool != ToolKind::Sculpt {
                        self.settings.tool = ToolKind::PaintRegion;
                    }
                }
            }
            let radius = if self.settings.tool == ToolKind::Sculpt {
                &mut self.settings.brush.radius_mm
            } else {
                &mut self.settings.brush_radius_mm
            };
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::OpenBracket)) {
                *radius = (*radius / 1.25).max(1.0);
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::CloseBracket)) {
                *radius = (*radius * 1.25).min(60.0);
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::B)) {
                // Before/after as a toggle: B flips between the two faces.
                self.settings.view = ViewKind::BeforeAfter;
                self.settings.compare = match self.settings.compare {
                    Compare::Before => Compare::After,
                    Compare::Split | Compare::After => Compare::Before,
                };
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::L)) {
                self.settings.show_anthro = !self.settings.show_anthro;
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::N)) {
                self.settings.show_measurements = !self.settings.show_measurements;
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::A)) {
                self.settings.view = if self.settings.view == ViewKind::Asymmetry {
                    ViewKind::Image
                } else {
                    ViewKind::Asymmetry
                };
            }
            if pressed(KeyboardShortcut::new(Modifiers::NONE, Key::T)) {
                self.settings.show_timing = !self.settings.show_timing;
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

    /// Undoes the last edit (queued behind the edits before it).
    pub fn undo(&mut self) {
        // Past the first edit, undo goes back through the clean-up steps.
        if self.doc.history().undo_len() == 0
            && self.edits.note().is_none()
            && !self.cleanup.is_busy()
            && cleanup::undo_cleanup(self)
        {
            return;
        }
        self.queue(Edit::Undo);
    }

    /// Redoes the last undone edit (queued behind the edits before it).
    pub fn redo(&mut self) {
        self.queue(Edit::Redo);
    }

    fn error_ui(&mut self, ctx: &egui::Context) {
        let mut open = self.error.is_some();
        if let Some(message) = self.error.clone() {
            egui::Window::new("Error")
                .collapsible(false)
                .resizable(false)
                .anchor(egui::Align2::CENTER_TOP, egui::vec2(0.0, 60.0))
                .max_width(520.0)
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
        if self.settings.shading.mode != ShadingMode::Phong {
            self.settings.toggle_mode = self.settings.shading.mode;
        }
        self.poll_loading(&ctx);
        self.poll_edits(&ctx);
        self.shortcuts(&ctx);
        self.dropped_files(&ctx);
        self.asymmetry_tick(&ctx);
        self.scan_tick(&ctx);
        egui::Panel::top("menu").show(ui, |ui| menu::menu_bar_ui(self, ui));
        egui::Panel::bottom("status").show(ui, |ui| self.status_bar_ui(ui));
        egui::Panel::left("tools")
            .resizable(true)
            .default_size(250.0)
            .size_range(220.0..=420.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| panels::left_panel_ui(self, ui));
            });
        egui::Panel::right("inspector")
            .resizable(true)
            .default_size(290.0)
            .size_range(240.0..=480.0)
            .show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| panels::right_panel_ui(self, ui));
            });
        let note = self.edits.note();
        egui::CentralPanel::default().show(ui, |ui| {
            let VisageApp {
                doc,
                settings,
                viewport,
                tools,
                ..
            } = self;
            viewport.viewport_ui(ui, doc, settings, tools, note.as_deref());
        });
        for edit in self.tools.edits.drain(..) {
            self.edits.push(edit);
        }
        if let Some(e) = self.tools.error.take() {
            self.error = Some(e);
        }
        if let Some(s) = self.tools.status.take() {
            self.status = s;
        }
        self.loading_ui(&ctx);
        file_prompt::file_prompt_ui(self, &ctx);
        self.recovery_ui(&ctx);
        self.error_ui(&ctx);
        menu::windows_ui(self, &ctx);
        measurements::measurements_window_ui(self, &ctx);
        scan_window::scan_window_ui(self, &ctx);
        cleanup::poll_cleanup(self, &ctx);
        cleanup::cleanup_ui(self, &ctx);
        self.autosave_tick();
        // Everything queued this frame goes to the edit worker now.
        self.edits.dispatch(&self.doc);
        if self.edits.is_busy() {
            ctx.request_repaint_after(std::time::Duration::from_millis(15));
        }
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, eframe::APP_KEY, &self.settings);
    }

    fn on_exit(&mut self) {
        // Unsaved edits stay in the recovery file for the next start; otherwise there
        // is nothing to recover.
        self.finish_edits();
        if self.has_unsaved_edits() {
            if let Err(e) = self
                .doc
                .session(&self.settings.shading)
                .save(&self.autosave.path)
            {
                eprintln!("visage: cannot keep the unsaved edits: {e}");
            }
        } else {
            let _ = std::fs::remove_file(&self.autosave.path);
        }
    }
}

impl VisageApp {
    /// The load in progress: its stage, a progress bar and Cancel.
    fn loading_ui(&mut self, ctx: &egui::Context) {
        let Some(loading) = &self.loading else {
            return;
        };
        let (fraction, stage) = loading.progress();
        let name = loading.path.file_name().map_or_else(
            || loading.path.display().to_string(),
            |n| n.to_string_lossy().into_owned(),
        );
        let mut cancel = false;
        egui::Window::new("Opening")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
            .show(ctx, |ui| {
                ui.label(format!("{name}: {stage}"));
                ui.add(egui::ProgressBar::new(fraction).show_percentage());
                cancel = ui.button("Cancel").clicked();
            });
        if cancel || ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
            self.cancel_loading();
        }
    }

    /// The start-up offer to recover the last run's unsaved work.
    fn recovery_ui(&mut self, ctx: &egui::Context) {
        let Some(path) = &self.recovery_offer else {
            return;
        };
        let when = std::fs::metadata(path)
            .and_then(|m| m.modified())
            .ok()
            .and_then(|t| t.elapsed().ok())
            .map_or_else(String::new, |d| {
                format!(" from {} min ago", d.as_secs() / 60)
            });
        let (mut recover, mut discard) = (false, false);
        egui::Window::new("Recover unsaved work?")
            .collapsible(false)
            .resizable(false)
            .anchor(egui::Align2::CENTER_CENTER, egui::vec2(0.0, 0.0))
            .show(ctx, |ui| {
                ui.label(format!(
                    "The last run ended with unsaved edits{when}.\n{}",
                    path.display()
                ));
                ui.horizontal(|ui| {
                    recover = ui.button("Recover").clicked();
                    discard = ui.button("Discard").clicked();
                });
            });
        if recover {
            self.recover();
        } else if discard {
            self.discard_recovery();
        }
    }

    fn status_bar_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let mesh = &self.doc.scene.mesh;
            ui.label(format!(
                "{} · {} vertices{} · {} triangles · {:.1} mm per unit",
                mesh.source,
                mesh.vertex_count(),
                if mesh.vertex_colours.is_some() {
                    " (coloured)"
                } else {
                    ""
                },
                mesh.triangle_count(),
                mesh.unit_mm
            ));
            ui.separator();
            if let Some(loading) = &self.loading {
                let (fraction, stage) = loading.progress();
                ui.add(
                    egui::ProgressBar::new(fraction)
                        .desired_width(160.0)
                        .text(stage),
                );
            } else if let Some(note) = self.edits.note() {
                ui.spinner();
                ui.label(note);
            } else if self.viewport.is_busy() {
                ui.spinner();
                ui.label("rendering");
            }
            ui.label(&self.status);
        });
    }

    /// Marks the viewport for re-rendering.
    pub fn invalidate(&mut self) {
        self.viewport.invalidate();
    }

    /// Renders the current view offscreen at `width × height` on the render thread and
    /// writes it as PNG; the outcome goes to the status bar or the error message.
    pub fn export_screenshot(&mut self, path: &std::path::Path, width: u32, height: u32) {
        self.export(path, render_worker::ExportKind::View, [width, height]);
    }

    /// Writes original, edited and displacement heatmap side by side (`size` px each)
    /// as PNG, rendered on the render thread.
    pub fn export_before_after(&mut self, path: &std::path::Path, size: u32) {
        self.export(
            path,
            render_worker::ExportKind::BeforeAfter(size),
            [size, size],
        );
    }

    fn export(&mut self, path: &std::path::Path, kind: render_worker::ExportKind, size: [u32; 2]) {
        self.status = format!("exporting {}", path.display());
        let what = render_worker::Export {
            path: path.to_path_buf(),
            kind,
            overlays: self.settings.export_overlays,
        };
        self.viewport.export(&self.doc, &self.settings, what, size);
    }

    /// Writes the clinical PDF report of the face and every edit made so far, made on
    /// the render thread; the outcome goes to the status bar or the error message.
    pub fn export_pdf(&mut self, path: &std::path::Path) {
        self.finish_edits();
        self.status = format!("making the report {}", path.display());
        let what = render_worker::Export {
            path: path.to_path_buf(),
            kind: render_worker::ExportKind::Pdf(Box::new(visage_report::ReportSource {
                scene: self.doc.scene.clone(),
                sculpt: self.doc.sculpt().clone(),
                // The measurement window's landmarks: located, hand-placed over them.
                landmarks: self.doc.anthro_before(),
                mesh_name: self.doc.sculpt().original().source.clone(),
                date: visage_report::today_utc(),
            })),
            overlays: false,
        };
        self.viewport
            .export(&self.doc, &self.settings, what, [1, 1]);
    }

    /// Writes the edited mesh (OBJ, glTF, GLB, PLY or STL by the extension), with every edit made
    /// so far.
    pub fn export_mesh(&mut self, path: &std::path::Path) {
        self.finish_edits();
        match visage_mesh::export::save(&self.doc.sculpt().edited_mesh(), path) {
            Ok(()) => self.status = format!("saved {}", path.display()),
            Err(e) => self.error = Some(format!("cannot write {}: {e}", path.display())),
        }
    }

    /// The pixel size of the viewport's frame.
    pub fn viewport_size(&self) -> [u32; 2] {
        self.viewport.size().unwrap_or([1280, 960])
    }

    /// The screenshot size: the chosen one, or the viewport's own.
    pub fn export_size(&self) -> [u32; 2] {
        self.settings
            .export_size
            .unwrap_or_else(|| self.viewport_size())
    }

    /// Writes the metrics of the current frame, the edit's measurements and the
    /// measuring tool's read-out: JSON, or CSV when `path` ends in `.csv`.
    pub fn export_report(&mut self, path: &std::path::Path) {
        let text = report::report(self, path.extension().is_some_and(|e| e == "csv"));
        match text.and_then(|t| {
            std::fs::write(path, t).map_err(|e| format!("cannot write {}: {e}", path.display()))
        }) {
            Ok(()) => self.status = format!("saved {}", path.display()),
            Err(e) => self.error = Some(e),
        }
    }

    /// Lets the GPU renderer draw the viewport on the window's device (eframe's
    /// `wgpu_render_state`) where the settings choose it.
    pub fn attach_gpu(&mut self, render_state: Option<eframe::egui_wgpu::RenderState>) {
        self.viewport.attach_gpu(render_state);
    }

    /// Who draws the viewport now, and why: `Ok(adapter)` for the GPU renderer,
    /// `Err(reason)` for the CPU core.
    pub fn renderer_in_use(&self) -> Result<String, String> {
        match self.viewport.drawn(&self.settings) {
            gpu_view::Drawn::Gpu(adapter) => Ok(adapter),
            gpu_view::Drawn::Cpu(why) => Err(why),
        }
    }

    /// Whether the GPU drew the picture shown last.
    pub fn gpu_shown(&self) -> bool {
        self.viewport.gpu_shown()
    }

    /// The viewport's picture as a screenshot saves it (its legend, no overlay), drawn
    /// by the CPU core here and now.
    pub fn screenshot(&mut self, width: u32, height: u32) -> Result<image::RgbImage, String> {
        self.viewport
            .offscreen(&self.doc, &self.settings, width, height)
    }
}

/// What one viewport frame of `scene` costs the CPU core in the app: the reference set
/// (exact Phong and the mode from one raster, their metrics) at the viewport's capped
/// size and the picture composed, for a viewport of `pixels`, reusing the buffers of
/// `spare` as the viewport reuses the last set's. Returns the wall time in ms and the
/// size drawn (`visage bench --app`).
pub fn cpu_viewport_frame(
    scene: &visage_render::Scene,
    shading: &visage_render::Shading,
    pixels: [u32; 2],
    spare: &mut visage_render::backend::CpuRenderer,
) -> Result<(f64, [u32; 2]), String> {
    let [width, height] = viewport::cpu_frame_size(pixels.map(|p| p as f32));
    let started = std::time::Instant::now();
    let request = render_worker::RenderRequest {
        seq: 0,
        scene: scene.clone(),
        edit: None,
        edited: false,
        shading: shading.clone(),
        width,
        height,
        view: ViewKind::Image,
        split: 0.5,
        hidden: [false; 8],
        export: None,
        recycled: std::mem::take(spare),
        preview: false,
        signed_map: None,
    };
    let set = render_worker::render_set(request)?;
    let picture = render_worker::compose(&set, ViewKind::Image, 0.5, [false; 8]);
    // What the viewport hands egui's texture.
    let size = [picture.width() as usize, picture.height() as usize];
    std::hint::black_box(egui::ColorImage::from_rgb(size, picture.as_raw()));
    let ms = started.elapsed().as_secs_f64() * 1e3;
    *spare = set.frames;
    Ok((ms, [width, height]))
}

/// Runs the desktop app (blocking until the window closes).
pub fn run(file: Option<PathBuf>) -> anyhow::Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([1400.0, 900.0])
            .with_title("Visage")
            .with_drag_and_drop(true),
        renderer: eframe::Renderer::Wgpu,
        wgpu_options: eframe::egui_wgpu::WgpuConfiguration {
            wgpu_setup: gpu_view::wgpu_setup(),
            ..Default::default()
        },
        ..Default::default()
    };
    eframe::run_native(
        "Visage",
        options,
        Box::new(move |cc| Ok(Box::new(VisageApp::new(cc, file)))),
    )
    .map_err(|e| anyhow::anyhow!("cannot open the window: {e}"))
}
