//! The central viewport: the core's frame as a texture, rendered on the render thread
//! whenever anything changes, with orbit, pan and zoom, the view kinds, the tools on the
//! surface and the timing overlay.

use eframe::egui;
use image::RgbImage;
use serde::{Deserialize, Serialize};
use visage_core::regions::Region;
use visage_core::sculpt::{Command, EditSnapshot, Tool};
use visage_core::{Renderer, Scene};

use super::render_worker::{
    Export, ExportKind, RenderRequest, RenderSet, RenderWorker, Reply, SIMULATION_LABEL, compose,
    export, overlay_lines, render_set,
};
use super::tools::{Measurement, SurfacePoint, project};
use super::{Document, Settings, ToolKind};

/// What the viewport shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ViewKind {
    /// The selected mode's image.
    Image,
    /// Its error against exact Phong, with a legend.
    Heatmap,
    /// Phong on the left, the mode on the right, with a draggable divider.
    Split,
    /// Tinted by region.
    Regions,
    /// Original on the left, edited on the right.
    BeforeAfter,
    /// Signed displacement of the edit, mm.
    Displacement,
}

impl ViewKind {
    /// Every view, in menu order.
    pub const ALL: [ViewKind; 6] = [
        ViewKind::Image,
        ViewKind::Heatmap,
        ViewKind::Split,
        ViewKind::Regions,
        ViewKind::BeforeAfter,
        ViewKind::Displacement,
    ];

    /// Its label.
    pub fn label(self) -> &'static str {
        match self {
            ViewKind::Image => "Image",
            ViewKind::Heatmap => "Error heatmap",
            ViewKind::Split => "Split: Phong | mode",
            ViewKind::Regions => "Regions",
            ViewKind::BeforeAfter => "Before | after",
            ViewKind::Displacement => "Displacement (mm)",
        }
    }

    /// Whether it needs the edit's before/after data.
    fn needs_edit(self) -> bool {
        matches!(self, ViewKind::BeforeAfter | ViewKind::Displacement)
    }

    /// Whether it has a split divider with these settings.
    fn is_split(self, settings: &Settings) -> bool {
        self == ViewKind::Split
            || (self == ViewKind::BeforeAfter && settings.compare == super::Compare::Split)
    }
}

/// The selected mode against exact Phong on the current frame.
#[derive(Clone, Debug, Default)]
pub struct Metrics {
    /// NMSE on linear RGB.
    pub nmse: f64,
    /// PSNR, dB.
    pub psnr_db: f64,
    /// Largest error, 8-bit LSB.
    pub max_err_lsb: f64,
    /// Share of pixels over one LSB.
    pub over_1lsb_frac: f64,
    /// NMSE per region present: (region, NMSE).
    pub regions: Vec<(Region, f64)>,
    /// Frame time of the mode, ms.
    pub frame_ms: f64,
    /// Shading time of the mode, ms (CPU, all threads).
    pub shade_ms: f64,
    /// Shading time of Phong on the same frame, ms.
    pub phong_shade_ms: f64,
    /// Shading ns per covered pixel.
    pub shade_ns_per_px: f64,
    /// Exact evaluations per covered pixel.
    pub exact_per_px: f64,
    /// Datapath cycles per covered pixel (datapath mode).
    pub cycles_per_px: Option<f64>,
    /// Volume change of the edit, ml, and its largest displacement, mm.
    pub edit: Option<(f64, f32)>,
    /// Covered pixels per bin of the largest channel error, 0 to `histogram_max_lsb`.
    pub histogram: Vec<u64>,
    /// Top of the histogram's range, LSB.
    pub histogram_max_lsb: f64,
}

/// What the tools keep between frames, and what they tell the app.
#[derive(Default)]
pub struct ToolState {
    /// The measuring tool's points.
    pub measurement: Measurement,
    /// The stroke being drawn: its merged dabs, and the last surface point.
    stroke: Option<(Command, egui::Pos2)>,
    /// The landmark being dragged.
    dragging: Option<String>,
    /// Region dabs painted by the drag in progress.
    paint_dabs: usize,
    /// An error for the app to show.
    pub error: Option<String>,
    /// A passing note for the status bar.
    pub status: Option<String>,
    /// The pixel (of the shown frame) the cursor is over.
    pub hover_px: Option<[u32; 2]>,
    /// The pixel the inspector looks at (clicked with the inspect tool).
    pub inspected_px: Option<[u32; 2]>,
}

/// Rendering state of the viewport.
#[derive(Default)]
pub struct Viewport {
    worker: Option<RenderWorker>,
    dirty: bool,
    /// The last request numbered.
    seq: u64,
    /// The last request for the viewport itself (not an export).
    wanted: u64,
    /// Its pixel size, and the view it was rendered for.
    sent: Option<([u32; 2], ViewKind)>,
    /// The newest rendered set.
    set: Option<RenderSet>,
    /// What the texture shows: (set, view, split, hidden regions).
    shown: Option<(u64, ViewKind, f32, [bool; 8])>,
    texture: Option<egui::TextureHandle>,
    spare: Vec<Renderer>,
    exports_pending: usize,
    /// Replies rendered on the UI thread (no render thread), taken in by `poll`.
    inline: Vec<Reply>,
    /// Where the viewport was drawn last.
    rect: Option<egui::Rect>,
    /// The edit snapshot and the document revision it was taken at.
    edit: Option<(u64, EditSnapshot)>,
}

impl Viewport {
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
        self.exports_pending > 0
            || self.dirty
            || self.set.as_ref().is_none_or(|s| s.seq < self.wanted)
    }

    fn edit_snapshot(
        &mut self,
        doc: &Document,
        view: ViewKind,
        wanted: bool,
    ) -> Option<EditSnapshot> {
        if !doc.is_edited() && !view.needs_edit() && !wanted {
            return None;
        }
        if self
            .edit
            .as_ref()
            .is_none_or(|(rev, _)| *rev != doc.revision)
        {
            self.edit = Some((doc.revision, EditSnapshot::of(&doc.scene, &doc.sculpt)));
        }
        self.edit.as_ref().map(|(_, e)| e.clone())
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
            shading: settings.shading.clone(),
            width: size[0],
            height: size[1],
            view: settings.view,
            split: settings.effective_split(),
            hidden: settings.hidden_regions,
            export,
            recycled: std::mem::take(&mut self.spare),
        }
    }

    /// Sends a request to the render thread (started on first use); renders here when
    /// no thread can be started.
    fn submit(&mut self, request: RenderRequest) {
        if self.worker.is_none() {
            self.worker = RenderWorker::spawn().ok();
        }
        let request = match &self.worker {
            Some(w) => match w.send(request) {
                Ok(()) => return,
                Err(back) => *back,
            },
            None => request,
        };
        self.worker = None;
        let reply = match request.export.clone() {
            Some(e) => Reply::Exported(export(request, e)),
            None => Reply::Rendered(Box::new(render_set(request))),
        };
        self.inline.push(reply);
    }

    fn receive(&mut self, reply: Reply, tools: &mut ToolState) {
        match reply {
            Reply::Rendered(set) => {
                if let Some(old) = self.set.replace(*set) {
                    self.spare = old.into_renderers();
                }
                self.shown = None;
            }
            Reply::Exported(result) => {
                self.exports_pending = self.exports_pending.saturating_sub(1);
                match result {
                    Ok(path) => tools.status = Some(format!("saved {}", path.display())),
                    Err(e) => tools.error = Some(e),
                }
            }
        }
    }

    /// Takes in whatever the render thread has finished.
    pub fn poll(&mut self, tools: &mut ToolState) {
        for reply in std::mem::take(&mut self.inline) {
            self.receive(reply, tools);
        }
        while let Some(reply) = self.worker.as_ref().and_then(RenderWorker::try_recv) {
            self.receive(reply, tools);
        }
    }

    /// Renders `what` (the current view at `w × h`, or before/after) on the render
    /// thread and saves it as PNG; the outcome arrives through [`Viewport::poll`].
    pub fn export(&mut self, doc: &Document, settings: &Settings, what: Export, [w, h]: [u32; 2]) {
        let request = self.request(doc, settings, [w, h], Some(what));
        self.exports_pending += 1;
        self.submit(request);
    }

    /// Renders the current view at `w × h` here and now (headless screenshots).
    pub fn offscreen(&mut self, doc: &Document, settings: &Settings, w: u32, h: u32) -> RgbImage {
        let request = self.request(doc, settings, [w, h], None);
        let set = render_set(request);
        let img = compose(
            &set,
            settings.view,
            settings.effective_split(),
            settings.hidden_regions,
        );
        // The on-screen view renders again at its own size.
        self.dirty = true;
        img
    }

    /// Draws the viewport and routes the pointer to the camera and the tools.
    pub fn viewport_ui(
        &mut self,
        ui: &mut egui::Ui,
        doc: &mut Document,
        settings: &mut Settings,
        tools: &mut ToolState,
    ) {
        self.poll(tools);
        let rect = ui.available_rect_before_wrap();
        self.rect = Some(rect);
        let ppp = ui.ctx().pixels_per_point();
        // Follow the viewport's pixel size, capped for interactive speed.
        let scale = (1024.0 / (rect.width().max(rect.height()) * ppp)).min(1.0);
        let size = [
            ((rect.width() * ppp * scale) as u32).max(16),
            ((rect.height() * ppp * scale) as u32).max(16),
        ];
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        response.widget_info(|| egui::WidgetInfo::labeled(egui::Role::Canvas, true, "viewport"));
        let frame_px = |p: egui::Pos2| -> Option<[u32; 2]> {
            let set = self.set.as_ref()?;
            let (w, h) = (set.phong.frame.width, set.phong.frame.height);
            let x = (p.x - rect.left()) / rect.width() * w as f32;
            let y = (p.y - rect.top()) / rect.height() * h as f32;
            (x >= 0.0 && y >= 0.0 && (x as u32) < w && (y as u32) < h)
                .then_some([x as u32, y as u32])
        };
        tools.hover_px = response.hover_pos().and_then(frame_px);
        let pick = |p: egui::Pos2| -> Option<SurfacePoint> {
            let [x, y] = frame_px(p)?;
            SurfacePoint::at_pixel(self.set.as_ref()?.mode(), x, y)
        };
        let orbit_drag = response.dragged_by(egui::PointerButton::Middle)
            || (response.dragged_by(egui::PointerButton::Primary)
                && (settings.tool == ToolKind::Orbit || ui.input(|i| i.modifiers.alt)));
        let primary =
            |r: &egui::Response| r.clicked() || r.dragged_by(egui::PointerButton::Primary);
        let mut changed = false;
        let split_x = rect.left() + settings.split * rect.width();
        let on_divider = settings.view.is_split(settings)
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
        } else {
            match settings.tool {
                ToolKind::Orbit => {}
                ToolKind::PaintRegion => {
                    let target = response.interact_pointer_pos().and_then(pick);
                    if primary(&response)
                        && let Some(v) = target.and_then(|s| s.nearest_vertex(&doc.sculpt))
                    {
                        if settings.paint_fill {
                            if response.clicked() {
                                doc.fill(v, settings.paint_region);
                            }
                        } else if doc.paint(
                            v,
                            settings.paint_region,
                            settings.brush_radius_mm,
                            settings.mirror,
                        ) {
                            tools.paint_dabs += 1;
                        }
                        changed = true;
                    }
                    // One drag, one undo step.
                    if response.drag_stopped() || response.clicked() {
                        let name = format!("paint {}", settings.paint_region.name());
                        doc.history.merge_last(tools.paint_dabs, &name);
                        tools.paint_dabs = 0;
                    }
                }
                ToolKind::Sculpt => {
                    changed |= self.sculpt_ui(&response, rect, doc, settings, tools, &pick);
                }
                ToolKind::Measure => {
                    if response.clicked()
                        && let Some(p) = response.interact_pointer_pos().and_then(pick)
                    {
                        tools.measurement.add(p);
                    }
                }
                ToolKind::Landmarks => {
                    changed |= self.landmarks_ui(&response, rect, doc, tools, &pick);
                }
                ToolKind::Inspect => {
                    if response.clicked()
                        && let Some(px) = response.interact_pointer_pos().and_then(frame_px)
                    {
                        tools.inspected_px = Some(px);
                    }
                }
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary) {
            let d = response.drag_delta();
            let cam = &mut doc.scene.camera;
            let k = cam.distance_mm / rect.height().max(1.0);
            let yaw = cam.yaw_deg.to_radians();
            cam.target += glam::Vec3::new(-d.x * k * yaw.cos(), d.y * k, d.x * k * yaw.sin());
            changed = true;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                // Zoom toward the surface under the cursor, so the camera closes in on
                // what is pointed at instead of flying into the head.
                let towards = response
                    .hover_pos()
                    .and_then(|p| self.pick_mm(doc, rect, p))
                    .map(|mm| {
                        let model = mm / doc.sculpt.original.unit_mm.max(f32::MIN_POSITIVE);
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
            }
        }
        self.dirty |= changed;
        // A new size, or a view that needs renders the last request did not ask for.
        let stale = self
            .sent
            .is_none_or(|(s, v)| s != size || (v != settings.view && settings.view.needs_edit()));
        if self.dirty || stale {
            let request = self.request(doc, settings, size, None);
            self.wanted = request.seq;
            self.sent = Some((size, settings.view));
            self.dirty = false;
            self.submit(request);
        }
        if self.is_busy() {
            // Look for the render thread's answer soon.
            ui.ctx()
                .request_repaint_after(std::time::Duration::from_millis(15));
        }
        self.show_ui(ui, rect, settings);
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
        if settings.view.is_split(settings) {
            let x = rect.left() + settings.split * rect.width();
            painter.line_segment(
                [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                egui::Stroke::new(2.0, egui::Color32::WHITE),
            );
        }
        self.tool_overlay_ui(&painter, &response, rect, doc, settings, tools);
        self.overlay_ui(&painter, rect, settings.show_timing);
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

    /// The sculpt brush: a dab per frame the pointer moves over the face while the
    /// button is down; the dabs of one drag are one undoable stroke.
    fn sculpt_ui(
        &self,
        response: &egui::Response,
        rect: egui::Rect,
        doc: &mut Document,
        settings: &Settings,
        tools: &mut ToolState,
        pick: &dyn Fn(egui::Pos2) -> Option<SurfacePoint>,
    ) -> bool {
        let brush = settings.brush;
        let mut changed = false;
        if let Some(pos) = response.interact_pointer_pos()
            && (response.dragged_by(egui::PointerButton::Primary) || response.clicked())
        {
            let last = tools.stroke.as_ref().map_or(pos, |(_, p)| *p);
            let moved = tools.stroke.is_none() || pos.distance(last) >= 2.0;
            let centre = if brush.tool == Tool::Grab { last } else { pos };
            if moved && let Some(centre_mm) = pick(centre).and_then(|s| s.position_mm(&doc.sculpt))
            {
                let drag_mm = if brush.tool == Tool::Grab {
                    screen_to_mm(&doc.scene, rect, pos - last)
                } else {
                    glam::Vec3::ZERO
                };
                let dab = doc.dab(&brush, centre_mm, drag_mm);
                tools.stroke = Some(match tools.stroke.take() {
                    Some((stroke, _)) => (stroke.merge(dab), pos),
                    None => (dab, pos),
                });
                changed = true;
            }
        }
        if (response.drag_stopped() || response.clicked())
            && let Some((stroke, _)) = tools.stroke.take()
        {
            let name = format!("{} stroke", brush.tool);
            let stroke = match stroke {
                Command::Stroke { changes, .. } => Command::stroke(name, changes),
                other => other,
            };
            doc.finish_stroke(stroke);
        }
        changed
    }

    /// Landmark dragging: press on a landmark's dot, release over the face; the regions
    /// are re-segmented from the moved landmarks.
    fn landmarks_ui(
        &self,
        response: &egui::Response,
        rect: egui::Rect,
        doc: &mut Document,
        tools: &mut ToolState,
        pick: &dyn Fn(egui::Pos2) -> Option<SurfacePoint>,
    ) -> bool {
        if response.drag_started_by(egui::PointerButton::Primary)
            && let Some(p) = response.interact_pointer_pos()
        {
            tools.dragging = self
                .landmark_dots(doc, rect)
                .into_iter()
                .filter(|(_, q)| q.distance(p) < 12.0)
                .min_by(|a, b| a.1.distance(p).total_cmp(&b.1.distance(p)))
                .map(|(name, _)| name);
        }
        if response.drag_stopped()
            && let Some(name) = tools.dragging.take()
        {
            let target = response
                .interact_pointer_pos()
                .and_then(pick)
                .and_then(|s| s.position_mm(&doc.sculpt));
            match target {
                Some(mm) => {
                    let model = mm / doc.sculpt.original.unit_mm.max(f32::MIN_POSITIVE);
                    match doc.move_landmark(&name, model) {
                        Ok(()) => {
                            tools.status = Some(format!("moved {name}; regions re-segmented"));
                            return true;
                        }
                        Err(e) => tools.error = Some(format!("cannot move {name}: {e:#}")),
                    }
                }
                None => tools.status = Some(format!("{name} not moved: release it over the face")),
            }
        }
        false
    }

    /// Every landmark's name and where it shows on screen.
    pub fn landmarks_on_screen(&self, doc: &Document) -> Vec<(String, egui::Pos2)> {
        self.rect
            .map(|rect| self.landmark_dots(doc, rect))
            .unwrap_or_default()
    }

    /// Where the viewport was drawn last.
    pub fn rect(&self) -> Option<egui::Rect> {
        self.rect
    }

    /// Every landmark's name and where it shows in the viewport.
    fn landmark_dots(&self, doc: &Document, rect: egui::Rect) -> Vec<(String, egui::Pos2)> {
        let Some(set) = &self.set else {
            return Vec::new();
        };
        let (w, h) = (set.phong.frame.width, set.phong.frame.height);
        // Landmarks are on the original face; show them where the edit moved it.
        doc.sculpt
            .landmarks
            .0
            .iter()
            .filter_map(|(name, p)| {
                let q = project(&doc.scene, w, h, glam::Vec3::from_array(*p))?;
                Some((name.clone(), to_screen(rect, [w, h], q)))
            })
            .collect()
    }

    /// Brush circle, measurement points and landmark dots.
    fn tool_overlay_ui(
        &self,
        painter: &egui::Painter,
        response: &egui::Response,
        rect: egui::Rect,
        doc: &Document,
        settings: &Settings,
        tools: &ToolState,
    ) {
        let Some(set) = &self.set else {
            return;
        };
        let size = [set.phong.frame.width, set.phong.frame.height];
        let unit = doc.sculpt.original.unit_mm.max(f32::MIN_POSITIVE);
        let screen_of_mm = |mm: glam::Vec3| {
            project(&doc.scene, size[0], size[1], mm / unit).map(|q| to_screen(rect, size, q))
        };
        let cam = &doc.scene.camera;
        let px_per_mm =
            rect.height() / (2.0 * cam.distance_mm * (cam.fov_y_deg.to_radians() * 0.5).tan());
        match settings.tool {
            ToolKind::PaintRegion | ToolKind::Sculpt => {
                if let Some(p) = response.hover_pos() {
                    let (radius_mm, [r, g, b]) = if settings.tool == ToolKind::Sculpt {
                        (settings.brush.radius_mm, [240, 240, 240])
                    } else {
                        (settings.brush_radius_mm, settings.paint_region.colour())
                    };
                    let stroke = egui::Stroke::new(1.5, egui::Color32::from_rgb(r, g, b));
                    let mirror = if settings.tool == ToolKind::Sculpt {
                        settings.brush.mirror
                    } else {
                        settings.mirror
                    };
                    match self.pick_surface(doc, rect, p) {
                        // The brush lies on the surface: a circle of its radius in the
                        // tangent plane, seen in perspective.
                        Some((mm, normal)) => {
                            let ring = |centre: glam::Vec3, n: glam::Vec3| -> Vec<egui::Pos2> {
                                let t1 = n.any_orthonormal_vector();
                                let t2 = n.cross(t1);
                                (0..=48)
                                    .filter_map(|k| {
                                        let a = k as f32 / 48.0 * std::f32::consts::TAU;
                                        screen_of_mm(
                                            centre + (t1 * a.cos() + t2 * a.sin()) * radius_mm,
                                        )
                                    })
                                    .collect()
                            };
                            painter.add(egui::Shape::line(ring(mm, normal), stroke));
                            // The mirror brush, across the symmetry plane.
                            if mirror {
                                let plane = &doc.sculpt.plane;
                                let n = plane.mirror(mm + normal) - plane.mirror(mm);
                                painter.add(egui::Shape::line(
                                    ring(plane.mirror(mm), n.normalize_or(normal)),
                                    egui::Stroke::new(1.0, stroke.color.gamma_multiply(0.5)),
                                ));
                            }
                        }
                        None => {
                            painter.circle_stroke(p, radius_mm * px_per_mm, stroke);
                        }
                    }
                }
            }
            ToolKind::Measure => {
                let points: Vec<egui::Pos2> = tools
                    .measurement
                    .points
                    .iter()
                    .filter_map(|s| s.position_mm(&doc.sculpt))
                    .filter_map(screen_of_mm)
                    .collect();
                let ink = egui::Color32::from_rgb(120, 230, 255);
                for w in points.windows(2) {
                    painter.line_segment([w[0], w[1]], egui::Stroke::new(2.0, ink));
                }
                for p in &points {
                    painter.circle_filled(*p, 4.0, ink);
                }
                let (distances, angle) = tools.measurement.read_out(&doc.sculpt);
                let font = egui::FontId::monospace(13.0);
                for (w, d) in points.windows(2).zip(&distances) {
                    plated_text(
                        painter,
                        w[0].lerp(w[1], 0.5) + egui::vec2(6.0, -6.0),
                        egui::Align2::LEFT_BOTTOM,
                        format!("{d:.1} mm"),
                        font.clone(),
                        ink,
                    );
                }
                if let (Some(a), Some(p)) = (angle, points.get(1)) {
                    plated_text(
                        painter,
                        *p + egui::vec2(8.0, 8.0),
                        egui::Align2::LEFT_TOP,
                        format!("{a:.1}°"),
                        font,
                        ink,
                    );
                }
            }
            ToolKind::Landmarks => {
                for (name, p) in self.landmark_dots(doc, rect) {
                    let dragged = tools.dragging.as_deref() == Some(name.as_str());
                    let at = match (dragged, response.interact_pointer_pos()) {
                        (true, Some(q)) => q,
                        _ => p,
                    };
                    let ink = if dragged {
                        egui::Color32::from_rgb(255, 220, 80)
                    } else {
                        egui::Color32::from_rgb(255, 120, 200)
                    };
                    painter.circle_filled(at, 5.0, ink);
                    plated_text(
                        painter,
                        at + egui::vec2(8.0, 0.0),
                        egui::Align2::LEFT_CENTER,
                        name.replace('_', " "),
                        egui::FontId::proportional(12.0),
                        ink,
                    );
                }
            }
            ToolKind::Inspect => {
                if let Some([x, y]) = tools.inspected_px {
                    let p = to_screen(rect, size, [x as f32 + 0.5, y as f32 + 0.5]);
                    let ink = egui::Color32::from_rgb(80, 255, 120);
                    painter.circle_stroke(p, 6.0, egui::Stroke::new(1.5, ink));
                    painter.line_segment(
                        [egui::pos2(rect.left(), p.y), egui::pos2(rect.right(), p.y)],
                        egui::Stroke::new(0.5, ink.gamma_multiply(0.5)),
                    );
                }
            }
            ToolKind::Orbit => {}
        }
    }

    fn pick_mm(&self, doc: &Document, rect: egui::Rect, p: egui::Pos2) -> Option<glam::Vec3> {
        self.pick_surface(doc, rect, p).map(|(mm, _)| mm)
    }

    /// The surface point under `p` (mm) and its interpolated normal.
    fn pick_surface(
        &self,
        doc: &Document,
        rect: egui::Rect,
        p: egui::Pos2,
    ) -> Option<(glam::Vec3, glam::Vec3)> {
        let set = self.set.as_ref()?;
        let (w, h) = (set.phong.frame.width, set.phong.frame.height);
        let x = (p.x - rect.left()) / rect.width() * w as f32;
        let y = (p.y - rect.top()) / rect.height() * h as f32;
        if x < 0.0 || y < 0.0 {
            return None;
        }
        let s = SurfacePoint::at_pixel(set.mode(), x as u32, y as u32)?;
        let t = doc.sculpt.original.triangles.get(s.triangle as usize)?;
        let n = doc.sculpt.normals();
        let [a, b, c] = [
            n.get(t[0] as usize)?,
            n.get(t[1] as usize)?,
            n.get(t[2] as usize)?,
        ];
        let normal = (*a * s.weights.x + *b * s.weights.y + *c * s.weights.z).normalize_or_zero();
        Some((s.position_mm(&doc.sculpt)?, normal))
    }

    fn overlay_ui(&self, painter: &egui::Painter, rect: egui::Rect, show_timing: bool) {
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
            let text = overlay_lines(set).join("\n");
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

/// `text` on a dark plate (the face behind it is light), anchored at `at`; returns the
/// plate.
fn plated_text(
    painter: &egui::Painter,
    at: egui::Pos2,
    anchor: egui::Align2,
    text: String,
    font: egui::FontId,
    ink: egui::Color32,
) -> egui::Rect {
    let galley = painter.layout_no_wrap(text, font, ink);
    let r = anchor.anchor_size(at, galley.size());
    painter.rect_filled(r.expand(4.0), 4.0, egui::Color32::from_black_alpha(160));
    painter.galley(r.min, galley, ink);
    r.expand(4.0)
}

/// A point of a `size` frame in the viewport `rect`.
fn to_screen(rect: egui::Rect, size: [u32; 2], q: [f32; 2]) -> egui::Pos2 {
    egui::pos2(
        rect.left() + q[0] / size[0].max(1) as f32 * rect.width(),
        rect.top() + q[1] / size[1].max(1) as f32 * rect.height(),
    )
}

/// A screen-space drag as millimetres in the view plane at the camera's target.
fn screen_to_mm(scene: &Scene, rect: egui::Rect, d: egui::Vec2) -> glam::Vec3 {
    let cam = &scene.camera;
    let mm_per_px =
        2.0 * cam.distance_mm * (cam.fov_y_deg.to_radians() * 0.5).tan() / rect.height().max(1.0);
    let forward = -cam.view_dir();
    let right = forward.cross(glam::Vec3::Y).normalize_or(glam::Vec3::X);
    let up = right.cross(forward);
    (right * d.x - up * d.y) * mm_per_px
}
