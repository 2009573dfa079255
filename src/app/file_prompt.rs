//! File actions through a small path window with a Browse… button for the native
//! dialog: the native dialog needs an XDG desktop portal or zenity on Linux, and when
//! neither is there it returns nothing, so a typed path always works.

use std::path::{Path, PathBuf};

use eframe::egui;

use super::VisageApp;

/// What a chosen path is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FileAction {
    /// Open a mesh or a session.
    Open,
    /// Save the session to a new file.
    SaveSessionAs,
    /// Export the view as PNG.
    Screenshot,
    /// Export original, edited and displacement side by side.
    BeforeAfter,
    /// Export the metrics and measurements (JSON, or CSV by extension).
    Report,
    /// Export the clinical report as PDF.
    PdfReport,
    /// Export the edited mesh (OBJ, glTF, GLB, PLY or STL by extension).
    Mesh,
    /// Compare the face with a second scan.
    CompareScan,
}

impl FileAction {
    /// The window's title and its button.
    fn title_and_verb(self) -> (&'static str, &'static str) {
        match self {
            FileAction::Open => ("Open mesh or session", "Open"),
            FileAction::SaveSessionAs => ("Save session as", "Save"),
            FileAction::Screenshot => ("Export screenshot", "Export"),
            FileAction::BeforeAfter => ("Export before/after", "Export"),
            FileAction::Report => ("Export report", "Export"),
            FileAction::PdfReport => ("Export report (PDF)", "Export"),
            FileAction::Mesh => ("Export edited mesh", "Export"),
            FileAction::CompareScan => ("Compare with scan", "Compare"),
        }
    }

    /// Whether it reads a file (a dialog to pick one) rather than writes one.
    fn reads(self) -> bool {
        matches!(self, FileAction::Open | FileAction::CompareScan)
    }

    /// The suggested file name of a save.
    fn default_name(self) -> &'static str {
        match self {
            FileAction::Open | FileAction::CompareScan => "",
            FileAction::SaveSessionAs => "face.visage.json",
            FileAction::Screenshot => "visage.png",
            FileAction::BeforeAfter => "before-after.png",
            FileAction::Report => "visage-report.json",
            FileAction::PdfReport => "visage-report.pdf",
            FileAction::Mesh => "edited.obj",
        }
    }

    /// The native dialog's filter.
    fn filter(self) -> (&'static str, &'static [&'static str]) {
        match self {
            FileAction::Open => (
                "meshes and sessions",
                &["obj", "gltf", "glb", "ply", "stl", "json"],
            ),
            FileAction::SaveSessionAs => ("Visage session", &["json"]),
            FileAction::Screenshot | FileAction::BeforeAfter => ("PNG", &["png"]),
            FileAction::Report => ("report", &["json", "csv"]),
            FileAction::PdfReport => ("PDF", &["pdf"]),
            FileAction::Mesh | FileAction::CompareScan => {
                ("meshes", &["obj", "gltf", "glb", "ply", "stl"])
            }
        }
    }
}

/// The open path window.
#[derive(Clone, Debug)]
pub struct FilePrompt {
    /// What the path is for.
    pub action: FileAction,
    /// The path as typed.
    pub text: String,
    /// Why the last attempt was refused.
    pub problem: Option<String>,
}

impl FilePrompt {
    /// A prompt for `action`, prefilled: the folder of the last file opened (or the
    /// working directory), with the suggested name for saves.
    pub fn new(action: FileAction, recent: Option<&Path>) -> FilePrompt {
        let folder = recent
            .and_then(Path::parent)
            .map(Path::to_path_buf)
            .or_else(|| std::env::current_dir().ok())
            .unwrap_or_default();
        let text = match action {
            FileAction::Open | FileAction::CompareScan => match recent {
                Some(p) => p.display().to_string(),
                None => format!("{}/", folder.display()),
            },
            _ => folder.join(action.default_name()).display().to_string(),
        };
        FilePrompt {
            action,
            text,
            problem: None,
        }
    }
}

/// Opens the path window for `action`.
pub fn ask(app: &mut VisageApp, action: FileAction) {
    app.file_prompt = Some(FilePrompt::new(
        action,
        app.settings.recent.first().map(PathBuf::as_path),
    ));
}

/// The path window, if one is open.
pub fn file_prompt_ui(app: &mut VisageApp, ctx: &egui::Context) {
    let Some(prompt) = &mut app.file_prompt else {
        return;
    };
    let (title, verb) = prompt.action.title_and_verb();
    let (mut go, mut cancel) = (false, false);
    egui::Window::new(title)
        .collapsible(false)
        .resizable(false)
        .anchor(egui::Align2::CENTER_TOP, egui::vec2(0.0, 80.0))
        .show(ctx, |ui| {
            ui.horizontal(|ui| {
                let label = ui.label("path");
                let field = ui
                    .add(egui::TextEdit::singleline(&mut prompt.text).desired_width(420.0))
                    .labelled_by(label.id);
                if !field.has_focus() && !field.lost_focus() && prompt.problem.is_none() {
                    field.request_focus();
                }
                go |= field.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
                if ui.button("Browse…").clicked()
                    && let Some(path) = browse(prompt.action, &prompt.text)
                {
                    prompt.text = path.display().to_string();
                }
            });
            if let Some(problem) = &prompt.problem {
                ui.colored_label(egui::Color32::from_rgb(255, 140, 120), problem);
            }
            ui.horizontal(|ui| {
                go |= ui.button(verb).clicked();
                cancel = ui.button("Cancel").clicked();
            });
        });
    if cancel || ctx.input(|i| i.key_pressed(egui::Key::Escape)) {
        app.file_prompt = None;
        return;
    }
    if go {
        let text = prompt.text.trim().to_string();
        let action = prompt.action;
        match check(action, &text) {
            Ok(path) => {
                app.file_prompt = None;
                run(app, action, &path);
            }
            Err(problem) => prompt.problem = Some(problem),
        }
    }
}

/// The native dialog, starting where the typed path points.
fn browse(action: FileAction, typed: &str) -> Option<PathBuf> {
    let (name, extensions) = action.filter();
    let typed = Path::new(typed);
    let mut dialog = rfd::FileDialog::new().add_filter(name, extensions);
    let folder = if typed.is_dir() {
        Some(typed)
    } else {
        typed.parent()
    };
    if let Some(folder) = folder.filter(|f| f.is_dir()) {
        dialog = dialog.set_directory(folder);
    }
    if action.reads() {
        dialog.pick_file()
    } else {
        if let Some(name) = typed.file_name() {
            dialog = dialog.set_file_name(name.to_string_lossy());
        }
        dialog.save_file()
    }
}

/// The path, or why it cannot be used.
fn check(action: FileAction, text: &str) -> Result<PathBuf, String> {
    if text.is_empty() {
        return Err("type a path or browse for one".into());
    }
    let path = PathBuf::from(text);
    if action.reads() {
        if !path.is_file() {
            return Err(format!("{}: no such file", path.display()));
        }
    } else if path.is_dir() || text.ends_with('/') {
        return Err(format!("{}: a folder; add a file name", path.display()));
    } else if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty())
        && !parent.is_dir()
    {
        return Err(format!("{}: no such folder", parent.display()));
    }
    Ok(path)
}

fn run(app: &mut VisageApp, action: FileAction, path: &Path) {
    match action {
        FileAction::Open => app.open(path.to_path_buf()),
        FileAction::SaveSessionAs => app.save_session(path),
        FileAction::Screenshot => {
            let [w, h] = app.export_size();
            app.export_screenshot(path, w, h);
        }
        FileAction::BeforeAfter => app.export_before_after(path, 768),
        FileAction::Report => app.export_report(path),
        FileAction::PdfReport => app.export_pdf(path),
        FileAction::Mesh => app.export_mesh(path),
        FileAction::CompareScan => app.compare_with_scan(path.to_path_buf()),
    }
}
