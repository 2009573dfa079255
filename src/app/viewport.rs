//! The central viewport: the core's frame as a texture, rendered on the render thread
//! whenever anything changes, with orbit, pan, zoom and the split divider, the view
//! kinds and the timing overlay; clicks and drags go to the active tool (`tools`).

use std::sync::Arc;

use eframe::egui;
use image::RgbImage;
use visage_face::anthropometry::{AnthroLandmarks, Asymmetry};
use visage_face::regions::Landmark;
use visage_face::sculpt::EditSnapshot;
use visage_render::Scene;
use visage_render::backend::CpuRenderer;
use visage_render::picture::EditInputs;

use super::gpu_view::{Drawn, GpuExport, GpuViewport};
use super::render_worker::{
    Export, ExportKind, RenderRequest, RenderSet, Reply, SIMULATION_LABEL, SignedField, SignedMap,
    compose, overlay_lines, picture_of, reply, view_picture,
};
use super::scan_worker::ScanResult;
use super::tools::{AnthroDot, ToolState, ViewGeometry, tool_overlay_ui};
use super::view::{Metrics, ViewKind, legend_ui, plated_text};
use super::worker::Worker;
use super::{Document, Settings, ToolKind};

/// Rendering state of the viewport.
#[derive(Default)]
pub struct Viewport {
    /// The render thread.
    worker: Worker<RenderRequest>,
    dirty: bool,
    /// The last request numbered.
    seq: u64,
    /// The last request for the viewport itself (not an export).
    wanted: u64,
    /// The newest viewport request answered (rendered or failed).
    answered: u64,
    /// Its pixel size, and the view it was rendered for.
    sent: Option<([u32; 2], ViewKind)>,
    /// The newest rendered set.
    set: Option<RenderSet>,
    /// What the texture shows: (set, view, split, hidden regions).
    shown: Option<(u64, ViewKind, f32, [bool; 8])>,
    texture: Option<egui::TextureHandle>,
    /// The renderers of the set before, to reuse their buffers.
    spare: CpuRenderer,
    /// Export requests not answered yet.
    exports_pending: std::collections::BTreeSet<u64>,
    /// Where the viewport was drawn last.
    rect: Option<egui::Rect>,
    /// The edit snapshot and the document revision it was taken at.
    edit: Option<(u64, EditSnapshot)>,
    /// The GPU renderer on the window's device, when the window has one.
    gpu: Option<GpuViewport>,
    /// The GPU drew the last picture shown.
    gpu_shown: bool,
    /// Screenshots the GPU renderer draws off the UI thread.
    gpu_exports: Worker<GpuExport>,
    /// The edited face's asymmetry, for the asymmetry view.
    asymmetry: Option<Arc<Asymmetry>>,
    /// The face's distance to a scan, for the distance-to-scan view.
    scan: Option<Arc<ScanResult>>,
}

/// Puts `new` in `slot`; whether it is another value than the one there (by pointer).
fn replace_shared<T>(slot: &mut Option<Arc<T>>, new: Option<Arc<T>>) -> bool {
    let same = match (&*slot, &new) {
        (Some(a), Some(b)) => Arc::ptr_eq(a, b),
        (None, None) => true,
        _ => false,
    };
    *slot = new;
    !same
}

impl Viewport {
    /// Draws with the GPU renderer on the window's device (`render_state`, eframe's
    /// own) where the settings choose it.
    pub fn attach_gpu(&mut self, render_state: Option<eframe::egui_wgpu::RenderState>) {
        self.gpu = render_state.map(GpuViewport::new);
    }

    /// Who draws the viewport with `settings`, and why.
    pub fn drawn(&self, settings: &Settings) -> Drawn {
        // The GPU renderer has no asymmetry or distance map (its displacement pass
        // colours the edit's own field and leaves no vertex unmeasured): the core draws
        // them, legend included.
        if settings.view.is_signed_map() {
            return Drawn::Cpu(format!(
                "the {} map is the CPU core's",
                settings.view.label()
            ));
        }
        match &self.gpu {
            Some(gpu) => gpu.who_draws(settings.renderer, settings.shading.mode),
            None => Drawn::Cpu("the window has no wgpu device".into()),
        }
    }

    /// Whether the GPU drew the picture shown last.
    pub fn gpu_shown(&self) -> bool {
        self.gpu_shown
    }

    /// Shows `asymmetry` (the edited face's) in the asymmetry view; a new one renders
    /// again.
    pub fn set_asymmetry(&mut self, asymmetry: Option<Arc<Asymmetry>>) {
        self.dirty |= replace_shared(&mut self.asymmetry, asymmetry);
    }

    /// Shows `scan` (a comparison with a scan) in the distance-to-scan view; a new one
    /// renders again.
    pub fn set_scan(&mut self, scan: Option<Arc<ScanResult>>) {
        self.dirty |= replace_shared(&mut self.scan, scan);
    }

    /// Re-render at the next frame.
    pub fn invalidate(&mut self) {
        self.dirty = true;
    }

    /// The latest metrics.
    pub fn metrics(&self) -> Option<&Metrics> {
        self.set.as_ref().map(|s| &s.metrics)
    }

    /// The newest rendered set (frames, G-buffers, metrics).
    pub fn rendered(&self) -> Option<&RenderSet> {
        self.set.as_ref()
    }

    /// The pixel size the viewport renders at.
    pub fn size(&self) -> Option<[u32; 2]> {
        self.sent.map(|(s, _)| s)
    }

    /// Whether a render or an export is still running.
    pub fn is_busy(&self) -> bool {
        !self.exports_pending.is_empty() || self.dirty || self.answered < self.wanted
    }

    /// The edit as the scene shows it now, when the face is edited, the view needs it
    /// or it is `wanted`.
    fn edit_snapshot(
        &mut self,
        doc: &Document,
        view: ViewKind,
        wanted: bool,
    ) -> Option<EditSnapshot> {
        if !doc.is_edited() && !view.needs_edit() && !wanted {
            return None;
        }
        self.refresh_edit(doc);
        self.edit.as_ref().map(|(_, e)| {
            let mut e = e.clone();
            // The snapshot's scene is the one of its revision: the face before the edit
            // is seen with the camera, lights and labels of now.
            e.original = before_scene(&doc.scene, &e);
            e
        })
    }

    /// Takes a new edit snapshot when the document changed since the last one.
    fn refresh_edit(&mut self, doc: &Document) {
        if self
            .edit
            .as_ref()
            .is_none_or(|(rev, _)| *rev != doc.revision)
        {
            // The scene's mesh is the edited one (`Document::sync`).
            let edited = std::sync::Arc::clone(&doc.scene.mesh);
            self.edit = Some((
                doc.revision,
                EditSnapshot::with_edited(&doc.scene, edited, doc.sculpt()),
            ));
        }
    }

    fn request(
        &mut self,
        doc: &Document,
        settings: &Settings,
        size: [u32; 2],
        export: Option<Export>,
    ) -> RenderRequest {
        self.seq += 1;
        let wants_edit = export
            .as_ref()
            .is_some_and(|e| matches!(e.kind, ExportKind::BeforeAfter(_)));
        RenderRequest {
            seq: self.seq,
            scene: doc.scene.clone(),
            edit: self.edit_snapshot(doc, settings.view, wants_edit),
            edited: doc.is_edited(),
            shading: settings.shading.shading(),
            width: size[0],
            height: size[1],
            view: settings.view,
            split: settings.effective_split(),
            hidden: settings.hidden_regions,
            export,
            recycled: std::mem::take(&mut self.spare),
            preview: false,
            signed_map: match settings.view {
                ViewKind::Asymmetry => self.asymmetry.clone().map(|a| SignedMap {
                    field: SignedField::Asymmetry(a),
                    range_mm: settings.asymmetry_range_mm,
                }),
                ViewKind::DistanceToScan => self.scan.clone().map(|s| SignedMap {
                    field: SignedField::Scan(s),
                    range_mm: settings.scan_range_mm,
                }),
                _ => None,
            },
        }
    }

    fn receive(&mut self, reply: Reply, tools: &mut ToolState) {
        match reply {
            Reply::Rendered(set) => {
                self.answered = self.answered.max(set.seq);
                if let Some(old) = self.set.replace(*set) {
                    self.spare = old.frames;
                }
                self.shown = None;
            }
            Reply::Failed { seq, message } => {
                if self.exports_pending.remove(&seq) {
                    tools.error = Some(format!("the export failed: {message}"));
                } else {
                    self.answered = self.answered.max(seq);
                    tools.error = Some(format!(
                        "rendering failed (the last picture stays): {message}"
                    ));
                }
            }
            Reply::Exported { seq, result } => {
                self.exports_pending.remove(&seq);
                match result {
                    Ok(path) => tools.status = Some(format!("saved {}", path.display())),
                    Err(e) => tools.error = Some(e),
                }
            }
        }
    }

    /// Takes in whatever the render thread and the GPU's screenshots have finished;
    /// their next answers wake `ctx`.
    pub fn poll(&mut self, ctx: &egui::Context, tools: &mut ToolState) {
        self.gpu_exports.repaint_on_answer(ctx);
        self.worker.repaint_on_answer(ctx);
        while let Ok(Some(answer)) = self.gpu_exports.try_recv() {
            let reply = reply(answer);
            let saved = matches!(reply, Reply::Exported { result: Ok(_), .. });
            self.receive(reply, tools);
            if let Some(status) = tools.status.as_mut().filter(|_| saved) {
                status.push_str(" (drawn by the GPU renderer)");
            }
        }
        while let Ok(Some(answer)) = self.worker.try_recv() {
            self.receive(reply(answer), tools);
        }
    }

    /// Renders `what` (the current view at `w × h`, or before/after) on the render
    /// thread and saves it as PNG; the outcome arrives through [`Viewport::poll`].
    /// A view the GPU draws on screen is saved from the GPU too, by a renderer of its
    /// own on the window's device off the UI thread, in strips up to 8192².
    pub fn export(&mut self, doc: &Document, settings: &Settings, what: Export, [w, h]: [u32; 2]) {
        let request = self.request(doc, settings, [w, h], Some(what.clone()));
        self.exports_pending.insert(request.seq);
        let device = match self.drawn(settings) {
            Drawn::Gpu(_) if matches!(what.kind, ExportKind::View) => {
                self.gpu.as_ref().and_then(GpuViewport::device)
            }
            _ => None,
        };
        match device {
            Some(gpu) => {
                self.gpu_exports.submit(GpuExport {
                    gpu,
                    request,
                    path: what.path,
                    overlays: what.overlays,
                });
            }
            None => {
                self.worker.submit(request);
            }
        }
    }

    /// Renders the current view at `w × h` here and now with the CPU core, as a
    /// screenshot saves it without its overlay (headless screenshots).
    pub fn offscreen(
        &mut self,
        doc: &Document,
        settings: &Settings,
        w: u32,
        h: u32,
    ) -> Result<RgbImage, String> {
        let mut request = self.request(doc, settings, [w, h], None);
        let mut frames = std::mem::take(&mut request.recycled);
        let img = view_picture(&mut frames, &request, false);
        self.spare = frames;
        // The on-screen view renders again at its own size.
        self.dirty = true;
        img
    }

    /// Takes the edit snapshot the edit worker built for document revision `revision`.
    pub fn set_edit_snapshot(&mut self, revision: u64, snapshot: EditSnapshot) {
        self.edit = Some((revision, snapshot));
    }

    /// Draws the viewport and routes the pointer to the camera and the tools; `note`
    /// says what edit is being applied while the last frame stays on screen.
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        doc: &mut Document,
        settings: &mut Settings,
        tools: &mut ToolState,
        note: Option<&str>,
    ) {
        // The anthropometric landmarks on the face as shown.
        let anthro = doc.anthro_after();
        self.poll(ui.ctx(), tools);
        let rect = ui.available_rect_before_wrap();
        self.rect = Some(rect);
        let ppp = ui.ctx().pixels_per_point();
        // The GPU draws at the viewport's full pixel size.
        let full_size = [
            ((rect.width() * ppp) as u32).clamp(16, visage_gpu::MAX_SIDE),
            ((rect.height() * ppp) as u32).clamp(16, visage_gpu::MAX_SIDE),
        ];
        let size = cpu_frame_size([rect.width() * ppp, rect.height() * ppp]);
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "viewport"));
        tools.hover_px = response
            .hover_pos()
            .and_then(|p| self.geometry(rect)?.pixel(p));
        let orbit_drag = response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary)
                && (settings.tool == ToolKind::Orbit || ui.input(|i| i.modifiers.alt)));
        let (mut changed, mut camera_moved) = (false, false);
        let split_x = rect.left() + settings.split * rect.width();
        let on_divider = settings.has_divider()
            && response
                .interact_pointer_pos()
                .is_some_and(|p| (p.x - split_x).abs() < 12.0);
        if on_divider && response.dragged_by(egui::PointerButton::Primary) {
            settings.split =
                (settings.split + response.drag_delta().x / rect.width()).clamp(0.0, 1.0);
        } else if orbit_drag {
            let d = response.drag_delta();
            doc.scene.camera.yaw_deg -= d.x * 0.4;
            doc.scene.camera.pitch_deg =
                (doc.scene.camera.pitch_deg + d.y * 0.4).clamp(-89.0, 89.0);
            changed = true;
            camera_moved = true;
        } else {
            if let Some(view) = self.geometry(rect) {
                super::tools::tool_input(&response, &view, doc, settings, tools, anthro.as_ref());
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary) {
            // The surface under the cursor follows it.
            let moved_mm = super::tools::screen_to_mm(&doc.scene, rect, response.drag_delta());
            doc.scene.camera.target -= moved_mm;
            changed = true;
            camera_moved = true;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                // Zoom toward the surface under the cursor, so the camera closes in on
                // what is pointed at instead of flying into the head.
                let towards = response
                    .hover_pos()
                    .and_then(|p| self.geometry(rect)?.pick_surface(doc, p))
                    .map(|(mm, _)| {
                        let model = mm / doc.sculpt().original().unit_mm.max(f32::MIN_POSITIVE);
                        doc.scene.world_from_model.transform_point3(model)
                    });
                let cam = &mut doc.scene.camera;
                let factor = (1.0 - scroll * 0.002).clamp(0.5, 2.0);
                let distance = (cam.distance_mm * factor).clamp(20.0, 5000.0);
                if let Some(p) = towards.filter(|_| factor < 1.0) {
                    let moved = 1.0 - distance / cam.distance_mm;
                    cam.target += (p - cam.target) * moved;
                }
                cam.distance_mm = distance;
                changed = true;
                camera_moved = true;
            }
        }
        self.dirty |= changed;
        // What a full frame costs: a preview's time ×4 (a quarter of the pixels), so
        // the preview does not flip back to full frames while the camera still moves.
        let last_frame_ms = self.set.as_ref().map_or(0.0, |s| {
            let ms = s.render_ms;
            if s.preview { 4.0 * ms } else { ms }
        });
        let (size, preview) = preview_size(size, camera_moved, last_frame_ms);
        // A new size, or a view that needs renders the last request did not ask for.
        let stale = self
            .sent
            .is_none_or(|(s, v)| s != size || (v != settings.view && settings.view.renders_own()));
        let changed = self.dirty || stale;
        if changed {
            let mut request = self.request(doc, settings, size, None);
            request.preview = preview;
            self.wanted = request.seq;
            self.sent = Some((size, settings.view));
            self.dirty = false;
            self.worker.submit(request);
        }
        if self.is_busy() {
            // Look for the render thread's answer soon.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(15));
        }
        let drawn = self.drawn(settings);
        if matches!(drawn, Drawn::Gpu(_)) && settings.view.needs_edit() {
            self.refresh_edit(doc);
        }
        let edit = self
            .edit
            .as_ref()
            .map(|(_, e)| e)
            .filter(|_| settings.view.needs_edit());
        let gpu_texture = match (&mut self.gpu, drawn) {
            (Some(gpu), Drawn::Gpu(_)) => {
                let before = edit.map(|e| before_scene(&doc.scene, e));
                let inputs = edit.zip(before.as_ref()).map(|(e, before)| EditInputs {
                    before,
                    signed_mm: &e.measurements.signed_mm,
                });
                let split = settings.effective_split();
                let picture = picture_of(settings.view, split, settings.hidden_regions, edit);
                let shading = settings.shading.shading();
                let texture = gpu.draw(&doc.scene, &shading, changed, full_size, picture, inputs);
                if gpu.figures_pending() {
                    ui.ctx().request_repaint();
                }
                texture
            }
            _ => None,
        };
        self.gpu_shown = gpu_texture.is_some();
        match gpu_texture {
            Some(id) => {
                ui.painter_at(rect).image(
                    id,
                    rect,
                    egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                    egui::Color32::WHITE,
                );
            }
            None => self.show_ui(ui, rect, settings),
        }
        let painter = ui.painter_at(rect);
        if settings.view == ViewKind::BeforeAfter && settings.compare != super::Compare::Split {
            let label = if settings.compare == super::Compare::Before {
                "BEFORE (B: after)"
            } else {
                "AFTER (B: before)"
            };
            plated_text(
                &painter,
                rect.center_bottom() + egui::vec2(0.0, -16.0),
                egui::Align2::CENTER_BOTTOM,
                label.to_string(),
                egui::FontId::proportional(16.0),
                egui::Color32::WHITE,
            );
        }
        if settings.has_divider() {
            let x = rect.left() + settings.split * rect.width();
            painter.line_segment(
                [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                egui::Stroke::new(2.0, egui::Color32::WHITE),
            );
        }
        // The legend of the picture shown, whoever drew it.
        let max_err_lsb = match self.gpu.as_ref().filter(|_| self.gpu_shown) {
            Some(gpu) => gpu.last.as_ref().map(|d| d.errors.overall.max_err_lsb),
            None => self.set.as_ref().map(|s| s.metrics.max_err_lsb),
        };
        if let Some(max_err_lsb) = max_err_lsb {
            let signed_mm = self
                .edit
                .as_ref()
                .map(|(_, e)| e.measurements.signed_mm.as_slice());
            legend_ui(&painter, rect, settings.view, max_err_lsb, signed_mm);
        }
        if let Some(view) = self.geometry(rect) {
            tool_overlay_ui(
                &painter,
                &response,
                &view,
                doc,
                settings,
                tools,
                anthro.as_ref(),
            );
        }
        let unmapped = self.set.as_ref().is_some_and(|s| s.signed_map.is_none());
        let waiting = match settings.view {
            ViewKind::Asymmetry if unmapped => Some("measuring the asymmetry…"),
            ViewKind::DistanceToScan if self.scan.is_none() => {
                Some("no scan compared yet: File > Compare with scan…")
            }
            _ => None,
        };
        if let Some(waiting) = waiting {
            plated_text(
                &painter,
                rect.center_top() + egui::vec2(0.0, 40.0),
                egui::Align2::CENTER_TOP,
                waiting.to_string(),
                egui::FontId::proportional(14.0),
                egui::Color32::from_rgb(255, 220, 120),
            );
        }
        self.overlay_ui(&painter, rect, settings);
        if let Some(note) = note {
            plated_text(
                &painter,
                rect.left_bottom() + egui::vec2(12.0, -12.0),
                egui::Align2::LEFT_BOTTOM,
                note.to_string(),
                egui::FontId::proportional(14.0),
                egui::Color32::from_rgb(255, 220, 120),
            );
        }
    }

    /// Updates the texture when the set, the view or the split changed, and draws it.
    fn show_ui(&mut self, ui: &egui::Ui, rect: egui::Rect, settings: &Settings) {
        let Some(set) = &self.set else {
            ui.painter_at(rect).text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "rendering…",
                egui::FontId::proportional(16.0),
                egui::Color32::GRAY,
            );
            return;
        };
        let key = (
            set.seq,
            settings.view,
            settings.split,
            settings.hidden_regions,
        );
        if self.shown != Some(key) || self.texture.is_none() {
            let img = compose(set, settings.view, settings.split, settings.hidden_regions);
            let color = egui::ColorImage::from_rgb(
                [img.width() as usize, img.height() as usize],
                img.as_raw(),
            );
            match &mut self.texture {
                Some(t) => t.set(color, egui::TextureOptions::LINEAR),
                None => {
                    self.texture = Some(ui.ctx().load_texture(
                        "viewport",
                        color,
                        egui::TextureOptions::LINEAR,
                    ));
                }
            }
            self.shown = Some(key);
        }
        if let Some(t) = &self.texture {
            ui.painter_at(rect).image(
                t.id(),
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
    }

    /// The last rendered set as shown in `rect`.
    fn geometry(&self, rect: egui::Rect) -> Option<ViewGeometry<'_>> {
        self.set.as_ref().map(|set| ViewGeometry { rect, set })
    }

    /// Every anthropometric landmark of `anthro` and where it shows on screen.
    pub fn anthro_on_screen(&self, doc: &Document, anthro: &AnthroLandmarks) -> Vec<AnthroDot> {
        self.rect
            .and_then(|rect| self.geometry(rect))
            .map(|view| view.anthro_dots(doc, anthro))
            .unwrap_or_default()
    }

    /// Every landmark and where it shows on screen.
    pub fn landmarks_on_screen(&self, doc: &Document) -> Vec<(Landmark, egui::Pos2)> {
        self.rect
            .and_then(|rect| self.geometry(rect))
            .map(|view| view.landmark_dots(doc))
            .unwrap_or_default()
    }

    /// Where the viewport was drawn last.
    pub fn rect(&self) -> Option<egui::Rect> {
        self.rect
    }

    fn overlay_ui(&self, painter: &egui::Painter, rect: egui::Rect, settings: &Settings) {
        let show_timing = settings.show_timing;
        let font = egui::FontId::monospace(12.0);
        // At the top: the bottom holds the heatmap legends.
        let label_rect = plated_text(
            painter,
            rect.right_top() + egui::vec2(-10.0, 10.0),
            egui::Align2::RIGHT_TOP,
            SIMULATION_LABEL.to_string(),
            font.clone(),
            egui::Color32::from_rgb(255, 210, 120),
        );
        if let Some(set) = self.set.as_ref().filter(|_| show_timing) {
            let mut lines = Vec::new();
            if let Some(gpu) = self.gpu.as_ref().filter(|_| self.gpu_shown) {
                lines = gpu.overlay_lines(&settings.shading.shading());
                let [w, h] = set.size();
                lines.push(format!("CPU reference (tools, inspector) at {w}×{h}:"));
            } else if let (Some(_), Drawn::Cpu(why)) = (&self.gpu, self.drawn(settings)) {
                lines.push(format!("CPU core ({why})"));
            }
            lines.extend(overlay_lines(set));
            let text = lines.join("\n");
            let width = painter
                .layout_no_wrap(text.clone(), font.clone(), egui::Color32::WHITE)
                .size()
                .x;
            let mut at = rect.left_top() + egui::vec2(10.0, 10.0);
            // Below the label when the viewport is too narrow for both side by side.
            if at.x + width + 16.0 > label_rect.left() {
                at.y = label_rect.bottom() + 12.0;
            }
            plated_text(
                painter,
                at,
                egui::Align2::LEFT_TOP,
                text,
                font,
                egui::Color32::from_gray(230),
            );
        }
    }
}

/// The face before the edit as `scene` shows the edited one now: its camera, lights and
/// labels, the original mesh.
fn before_scene(scene: &Scene, edit: &EditSnapshot) -> Scene {
    let mut before = scene.clone();
    before.mesh = Arc::clone(&edit.original.mesh);
    before
}

/// The CPU core's frame size for a viewport of `pixels`: its own size, capped at 1024
/// on the longer side for interactive speed (the GPU renderer has no cap).
pub fn cpu_frame_size(pixels: [f32; 2]) -> [u32; 2] {
    let scale = (1024.0 / pixels[0].max(pixels[1])).min(1.0);
    pixels.map(|p| ((p * scale) as u32).max(16))
}

/// The frame size to render: while the camera moves and frames are slow (over 40 ms,
/// e.g. the datapath mode or a big scan) a half-resolution preview keeps the motion
/// fluid; the full frame follows when it stops. Returns the size and whether it is a
/// preview.
fn preview_size(size: [u32; 2], camera_moved: bool, last_frame_ms: f64) -> ([u32; 2], bool) {
    if camera_moved && last_frame_ms > 40.0 {
        ([(size[0] / 2).max(16), (size[1] / 2).max(16)], true)
    } else {
        (size, false)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn slow_frames_preview_at_half_resolution_only_while_the_camera_moves() {
        assert_eq!(preview_size([800, 600], true, 90.0), ([400, 300], true));
        assert_eq!(preview_size([800, 600], false, 90.0), ([800, 600], false));
        assert_eq!(preview_size([800, 600], true, 20.0), ([800, 600], false));
        assert_eq!(preview_size([20, 20], true, 90.0), ([16, 16], true));
    }

    #[test]
    fn a_failed_render_ends_the_wait_and_says_so_and_a_failed_export_too() {
        let mut v = Viewport {
            wanted: 3,
            ..Viewport::default()
        };
        v.exports_pending.insert(2);
        let mut tools = ToolState::default();
        assert!(v.is_busy());
        v.receive(
            Reply::Failed {
                seq: 3,
                message: "boom".into(),
            },
            &mut tools,
        );
        assert!(tools.error.take().is_some_and(|e| e.contains("boom")));
        assert!(v.is_busy(), "the export is still out");
        v.receive(
            Reply::Failed {
                seq: 2,
                message: "bang".into(),
            },
            &mut tools,
        );
        assert!(tools.error.is_some_and(|e| e.contains("export failed")));
        assert!(!v.is_busy());
    }
}
