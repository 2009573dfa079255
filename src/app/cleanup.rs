//! File → Clean up mesh…: a raw scan's islands dropped, the bust cropped to the face and
//! neck, small holes filled or the mesh simplified, one step a click, off the UI
//! thread; each step is undoable (the face before it is kept whole).

use std::sync::Arc;

use eframe::egui;
use visage_face::cleanup::{CleanOptions, clean};
use visage_mesh::Mesh;
use visage_mesh::clean::StepReport;

use super::VisageApp;
use super::document::Document;
use super::worker::{Job, JobToken, Steps, Stopped, Worker};

/// One clean-up step of the window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Step {
    /// Drop loose islands.
    Islands,
    /// Crop to the face and neck.
    Crop,
    /// Fill small holes.
    Holes,
    /// Simplify to a triangle count.
    Simplify,
}

impl Step {
    fn label(self) -> &'static str {
        match self {
            Step::Islands => "Drop islands",
            Step::Crop => "Crop to face and neck",
            Step::Holes => "Fill holes",
            Step::Simplify => "Simplify",
        }
    }
}

/// The window's settings.
#[derive(Clone, Copy, Debug)]
pub struct CleanupSettings {
    /// Islands below this percentage of the largest component's triangles go.
    pub islands_percent: f32,
    /// Holes with rims up to this long are filled, mm.
    pub holes_mm: f32,
    /// The simplification's target.
    pub target_triangles: usize,
}

impl Default for CleanupSettings {
    fn default() -> Self {
        CleanupSettings {
            islands_percent: 5.0,
            holes_mm: 40.0,
            target_triangles: 200_000,
        }
    }
}

impl CleanupSettings {
    fn options(&self, step: Step) -> CleanOptions {
        CleanOptions {
            min_island_share: (step == Step::Islands).then_some(self.islands_percent / 100.0),
            crop_to_face: step == Step::Crop,
            max_hole_mm: (step == Step::Holes).then_some(self.holes_mm),
            target_triangles: (step == Step::Simplify).then_some(self.target_triangles),
        }
    }
}

/// What a finished step gives: the new document and what the step did.
pub type Cleaned = anyhow::Result<(Document, Vec<StepReport>)>;

/// One step for the worker: the mesh, the options, and the file the mesh came from.
struct CleanJob {
    mesh: Arc<Mesh>,
    options: CleanOptions,
    source: Option<std::path::PathBuf>,
}

impl Job for CleanJob {
    const THREAD: &'static str = "visage-clean";
    type Tag = ();
    type Output = Cleaned;

    fn tag(&self) {}

    fn run(self, token: &JobToken) -> Cleaned {
        let steps = Steps::of(token);
        steps.stage(0.05, "cleaning the mesh")?;
        let (mut mesh, reports) = clean(&self.mesh, &self.options, |_| {})?;
        if let Some(source) = &self.source
            && !mesh.source.ends_with("(cleaned)")
        {
            mesh.source = format!("{} (cleaned)", source.display());
        }
        // The regions and landmarks are found again on the new surface.
        let doc = Document::cleaned(mesh, &steps)?;
        Ok((doc, reports))
    }
}

/// The window's state: its settings, the step running and the last step's report.
#[derive(Default)]
pub struct Cleanup {
    /// Whether the window is shown.
    pub open: bool,
    settings: CleanupSettings,
    running: Option<(Step, Worker<CleanJob>, JobToken)>,
    reports: Vec<StepReport>,
    /// The faces before each applied step, newest last: what undo restores.
    pub before: Vec<Document>,
}

impl Cleanup {
    /// Whether a step is running.
    pub fn is_busy(&self) -> bool {
        self.running.is_some()
    }

    fn start(&mut self, step: Step, doc: &Document) {
        let mut worker = Worker::default();
        let token = worker.submit(CleanJob {
            mesh: Arc::clone(doc.sculpt().original()),
            options: self.settings.options(step),
            source: doc.path.clone(),
        });
        self.running = Some((step, worker, token));
    }
}

/// Takes in a finished step: the face before it is kept for undo.
pub fn poll_cleanup(app: &mut VisageApp, ctx: &egui::Context) {
    let Some((step, worker, _)) = app.cleanup.running.as_mut() else {
        return;
    };
    let step = *step;
    worker.repaint_on_answer(ctx);
    let outcome = match worker.try_recv() {
        Ok(None) => {
            ctx.request_repaint_after(std::time::Duration::from_millis(50));
            return;
        }
        Ok(Some(answer)) => answer
            .outcome
            .unwrap_or_else(|panic| Err(anyhow::anyhow!("the clean-up failed: {panic}"))),
        Err(Stopped) => Err(anyhow::anyhow!("the clean-up stopped unexpectedly")),
    };
    app.cleanup.running = None;
    match outcome {
        Ok((doc, reports)) => {
            let summary = reports
                .iter()
                .map(|r| r.summary.clone())
                .collect::<Vec<_>>()
                .join("; ");
            app.status = format!("{}: {summary} (Ctrl+Z undoes it)", step.label());
            app.cleanup.reports = reports;
            let before = std::mem::replace(&mut app.doc, doc);
            app.cleanup.before.push(before);
            app.edits.clear();
            app.tools = Default::default();
            app.viewport.invalidate();
        }
        Err(e) => {
            app.status = format!("{} failed", step.label());
            app.error = Some(format!("{e:#}"));
        }
    }
}

/// Restores the face before the last clean-up step; false when there is none.
pub fn undo_cleanup(app: &mut VisageApp) -> bool {
    let Some(before) = app.cleanup.before.pop() else {
        return false;
    };
    app.doc = before;
    app.edits.clear();
    app.viewport.invalidate();
    app.status = "undid the clean-up step".into();
    true
}

/// The Clean up window.
pub fn cleanup_ui(app: &mut VisageApp, ctx: &egui::Context) {
    let mut open = app.cleanup.open;
    egui::Window::new("Clean up")
        .open(&mut open)
        .resizable(false)
        .default_width(360.0)
        .show(ctx, |ui| {
            let mesh = app.doc.sculpt().original();
            ui.label(format!(
                "{} vertices, {} triangles",
                mesh.vertex_count(),
                mesh.triangle_count()
            ));
            let edited = app.doc.is_edited();
            if edited {
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    "Clean up the scan before editing it: undo the edits to clean it.",
                );
            }
            let busy = app.cleanup.is_busy() || app.loading.is_some() || app.edits.is_busy();
            let s = &mut app.cleanup.settings;
            let mut clicked = None;
            egui::Grid::new("cleanup steps")
                .num_columns(2)
                .show(ui, |ui| {
                    ui.add(
                        egui::Slider::new(&mut s.islands_percent, 0.0..=50.0)
                            .suffix(" % of the largest")
                            .text("islands below"),
                    );
                    if ui
                        .add_enabled(!busy && !edited, egui::Button::new(Step::Islands.label()))
                        .clicked()
                    {
                        clicked = Some(Step::Islands);
                    }
                    ui.end_row();
                    ui.label("below the chin by half the face, behind the ears by 0.3 of it");
                    if ui
                        .add_enabled(!busy && !edited, egui::Button::new(Step::Crop.label()))
                        .clicked()
                    {
                        clicked = Some(Step::Crop);
                    }
                    ui.end_row();
                    ui.add(
                        egui::Slider::new(&mut s.holes_mm, 1.0..=200.0)
                            .suffix(" mm rim")
                            .text("holes up to"),
                    );
                    if ui
                        .add_enabled(!busy && !edited, egui::Button::new(Step::Holes.label()))
                        .clicked()
                    {
                        clicked = Some(Step::Holes);
                    }
                    ui.end_row();
                    ui.add(
                        egui::DragValue::new(&mut s.target_triangles)
                            .range(1000..=10_000_000)
                            .speed(1000.0)
                            .suffix(" triangles"),
                    );
                    if ui
                        .add_enabled(!busy && !edited, egui::Button::new(Step::Simplify.label()))
                        .clicked()
                    {
                        clicked = Some(Step::Simplify);
                    }
                    ui.end_row();
                });
            if let Some((step, _, token)) = &app.cleanup.running {
                let (fraction, stage) = token.progress();
                ui.horizontal(|ui| {
                    ui.spinner();
                    ui.label(format!("{}: {stage}", step.label()));
                });
                ui.add(egui::ProgressBar::new(fraction));
            }
            if let Some(step) = clicked {
                app.cleanup.start(step, &app.doc);
            }
            if !app.cleanup.reports.is_empty() {
                ui.separator();
                for r in &app.cleanup.reports {
                    ui.label(format!(
                        "{}: {} to {} vertices, {} to {} triangles. {}",
                        r.step, r.before.0, r.after.0, r.before.1, r.after.1, r.summary
                    ));
                }
            }
            ui.separator();
            ui.horizontal(|ui| {
                if ui
                    .add_enabled(
                        !app.cleanup.before.is_empty() && !busy,
                        egui::Button::new("Undo last step"),
                    )
                    .clicked()
                {
                    undo_cleanup(app);
                }
                ui.label(format!("{} step(s) to undo", app.cleanup.before.len()));
            });
        });
    app.cleanup.open = open;
}
