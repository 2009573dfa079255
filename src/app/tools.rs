//! The tools on the surface: what a click or drag does with the active tool and what
//! they draw over the viewport, with the points of the face they act on picked through
//! the last render's G-buffer.

use eframe::egui;
use glam::Vec3;
use visage_face::anthropometry::{AnthroLandmarks, LandmarkId, Status};
use visage_face::regions::Landmark;
use visage_face::sculpt::{FacePoint, Tool};
use visage_render::Scene;

use super::render_worker::RenderSet;
use super::settings::LandmarkSet;
use super::view::plated_text;
use super::{Document, Edit, Settings, ToolKind};

/// What the tools keep between frames, and what they tell the app.
#[derive(Default)]
pub struct ToolState {
    /// Where the stroke being drawn had its last dab (screen).
    stroke: Option<egui::Pos2>,
    /// The anthropometric landmark being dragged (its label).
    dragging: Option<String>,
    /// The segmentation landmark being dragged.
    dragging_landmark: Option<Landmark>,
    /// The vertex the paint drag in progress painted last.
    painted: Option<usize>,
    /// The edits asked for this frame, for the app to queue in order.
    pub edits: Vec<Edit>,
    /// An error for the app to show.
    pub error: Option<String>,
    /// A passing note for the status bar.
    pub status: Option<String>,
    /// The pixel (of the shown frame) the cursor is over.
    pub hover_px: Option<[u32; 2]>,
    /// The pixel the inspector looks at (clicked with the inspect tool).
    pub inspected_px: Option<[u32; 2]>,
}

/// An anthropometric landmark as the viewport shows it.
#[derive(Clone, Debug)]
pub struct AnthroDot {
    /// Its label (`prn`, `en_l`).
    pub label: String,
    /// How it was had.
    pub status: Status,
    /// Where it shows on screen.
    pub at: egui::Pos2,
    /// Whether the face shows it there (not hidden behind another part of it).
    pub visible: bool,
}

/// How far (mm) the surface shown at a landmark's pixel may lie from it for the landmark
/// to count as seen: farther, another part of the face is in front of it.
const HIDDEN_MM: f32 = 5.0;

/// The last rendered frame as the viewport shows it: screen points to frame pixels and
/// surface points, and back.
pub struct ViewGeometry<'a> {
    /// Where the viewport is on screen.
    pub rect: egui::Rect,
    /// The frames and G-buffers shown.
    pub set: &'a RenderSet,
}

impl ViewGeometry<'_> {
    /// The frame's pixel size.
    pub fn size(&self) -> [u32; 2] {
        self.set.size()
    }

    /// The frame pixel under screen point `p`.
    pub fn pixel(&self, p: egui::Pos2) -> Option<[u32; 2]> {
        let [w, h] = self.size();
        let x = (p.x - self.rect.left()) / self.rect.width() * w as f32;
        let y = (p.y - self.rect.top()) / self.rect.height() * h as f32;
        (x >= 0.0 && y >= 0.0 && (x as u32) < w && (y as u32) < h).then_some([x as u32, y as u32])
    }

    /// The face under screen point `p`.
    pub fn pick(&self, p: egui::Pos2) -> Option<FacePoint> {
        let [x, y] = self.pixel(p)?;
        FacePoint::at_pixel(self.set.raster(), x, y)
    }

    /// The surface point under `p` (mm, on the edited face) and its interpolated normal.
    pub fn pick_surface(&self, doc: &Document, p: egui::Pos2) -> Option<(Vec3, Vec3)> {
        let s = self.pick(p)?;
        let t = doc.sculpt().original().triangles.get(s.triangle as usize)?;
        let n = doc.sculpt().normals();
        let [a, b, c] = [
            n.get(t[0] as usize)?,
            n.get(t[1] as usize)?,
            n.get(t[2] as usize)?,
        ];
        let normal = (*a * s.weights.x + *b * s.weights.y + *c * s.weights.z).normalize_or_zero();
        Some((s.position_mm(doc.sculpt())?, normal))
    }

    /// A point of the frame (pixels) on screen.
    pub fn screen(&self, q: [f32; 2]) -> egui::Pos2 {
        let [w, h] = self.size();
        egui::pos2(
            self.rect.left() + q[0] / w.max(1) as f32 * self.rect.width(),
            self.rect.top() + q[1] / h.max(1) as f32 * self.rect.height(),
        )
    }

    /// Where a point of the face (mm) shows on screen, if it is in front of the camera.
    pub fn screen_of_mm(&self, doc: &Document, mm: Vec3) -> Option<egui::Pos2> {
        let [w, h] = self.size();
        let unit = doc.sculpt().original().unit_mm.max(f32::MIN_POSITIVE);
        doc.scene.pixel_of(mm / unit, w, h).map(|q| self.screen(q))
    }

    /// Every anthropometric landmark of `anthro` (on the face as shown, model units):
    /// its label, status, where it shows on screen and whether it is seen there.
    pub fn anthro_dots(&self, doc: &Document, anthro: &AnthroLandmarks) -> Vec<AnthroDot> {
        let [w, h] = self.size();
        anthro
            .points
            .iter()
            .filter_map(|(id, l)| {
                let at = self.screen(doc.scene.pixel_of(l.position, w, h)?);
                // Off the face (on its outline) counts as seen.
                let visible = self
                    .pick(at)
                    .and_then(|s| s.position_mm(doc.sculpt()))
                    .is_none_or(|shown| shown.distance(l.position * anthro.unit_mm) < HIDDEN_MM);
                Some(AnthroDot {
                    label: id.label(),
                    status: l.status,
                    at,
                    visible,
                })
            })
            .collect()
    }

    /// Every landmark and where it shows on screen (landmarks are kept on the original
    /// face, in model units).
    pub fn landmark_dots(&self, doc: &Document) -> Vec<(Landmark, egui::Pos2)> {
        let [w, h] = self.size();
        doc.sculpt()
            .landmarks()
            .iter()
            .filter_map(|(landmark, p)| {
                let q = doc.scene.pixel_of(p, w, h)?;
                Some((landmark, self.screen(q)))
            })
            .collect()
    }
}

/// The colour of an anthropometric landmark's dot by how it was had.
pub fn status_colour(status: Status) -> egui::Color32 {
    match status {
        Status::Found => egui::Color32::from_rgb(90, 220, 120),
        Status::Estimated => egui::Color32::from_rgb(255, 180, 60),
        Status::Placed => egui::Color32::from_rgb(80, 190, 255),
    }
}

/// What a left click or drag in the viewport does with the active tool (orbiting and
/// the split divider are the viewport's). Edits of the face go to `tools.edits`, to be
/// applied off the UI thread (the picture changes when they are done).
pub fn tool_input(
    response: &egui::Response,
    view: &ViewGeometry<'_>,
    doc: &mut Document,
    settings: &Settings,
    tools: &mut ToolState,
    anthro: Option<&AnthroLandmarks>,
) {
    match settings.tool {
        ToolKind::Orbit => {}
        ToolKind::PaintRegion => {
            let target = response.interact_pointer_pos().and_then(|p| view.pick(p));
            if (response.clicked() || response.dragged_by(egui::PointerButton::Primary))
                && let Some(v) = target.and_then(|s| s.nearest_vertex(doc.sculpt()))
            {
                if settings.paint_fill {
                    if response.clicked() {
                        tools.edits.push(Edit::Fill {
                            vertex: v,
                            region: settings.paint_region,
                        });
                    }
                } else if tools.painted != Some(v) {
                    // Painting the same spot again changes nothing.
                    tools.painted = Some(v);
                    tools.edits.push(Edit::Paint {
                        vertex: v,
                        region: settings.paint_region,
                        radius_mm: settings.brush_radius_mm,
                        mirror: settings.mirror,
                    });
                }
            }
            // One drag, one undo step.
            if response.drag_stopped() || response.clicked() {
                tools.painted = None;
                tools.edits.push(Edit::EndPaint {
                    name: format!("paint {}", settings.paint_region.name()),
                });
            }
        }
        ToolKind::Sculpt => sculpt_input(response, view, doc, settings, tools),
        ToolKind::Measure => {
            if response.clicked()
                && let Some(p) = response.interact_pointer_pos().and_then(|p| view.pick(p))
            {
                doc.measurement.add(p);
            }
        }
        ToolKind::Landmarks => match (settings.landmark_set, anthro) {
            (LandmarkSet::Regions, _) => landmarks_input(response, view, doc, tools),
            (LandmarkSet::Farkas, Some(anthro)) => anthro_input(response, view, doc, anthro, tools),
            (LandmarkSet::Farkas, None) => {}
        },
        ToolKind::Inspect => {
            if response.clicked()
                && let Some(px) = response.interact_pointer_pos().and_then(|p| view.pixel(p))
            {
                tools.inspected_px = Some(px);
            }
        }
    }
}

/// The sculpt brush: a dab per frame the pointer moves over the face while the
/// button is down; the dabs of one drag are one undoable stroke.
fn sculpt_input(
    response: &egui::Response,
    view: &ViewGeometry<'_>,
    doc: &Document,
    settings: &Settings,
    tools: &mut ToolState,
) {
    let brush = settings.brush;
    if let Some(pos) = response.interact_pointer_pos()
        && (response.dragged_by(egui::PointerButton::Primary) || response.clicked())
    {
        let last = tools.stroke.unwrap_or(pos);
        let moved = tools.stroke.is_none() || pos.distance(last) >= 2.0;
        let centre = if brush.tool == Tool::Grab { last } else { pos };
        if moved && let Some(at) = view.pick(centre) {
            let drag_mm = if brush.tool == Tool::Grab {
                screen_to_mm(&doc.scene, view.rect, pos - last)
            } else {
                glam::Vec3::ZERO
            };
            tools.edits.push(Edit::Dab { brush, at, drag_mm });
            tools.stroke = Some(pos);
        }
    }
    if (response.drag_stopped() || response.clicked()) && tools.stroke.take().is_some() {
        tools.edits.push(Edit::EndStroke {
            name: format!("{} stroke", brush.tool),
        });
    }
}

/// Landmark dragging: press on a landmark's dot, release over the face; the regions
/// are re-segmented from the moved landmarks.
fn landmarks_input(
    response: &egui::Response,
    view: &ViewGeometry<'_>,
    doc: &Document,
    tools: &mut ToolState,
) {
    if response.drag_started_by(egui::PointerButton::Primary)
        && let Some(p) = response.interact_pointer_pos()
    {
        tools.dragging_landmark = view
            .landmark_dots(doc)
            .into_iter()
            .filter(|(_, q)| q.distance(p) < 12.0)
            .min_by(|a, b| a.1.distance(p).total_cmp(&b.1.distance(p)))
            .map(|(landmark, _)| landmark);
    }
    if response.drag_stopped()
        && let Some(landmark) = tools.dragging_landmark.take()
    {
        match response.interact_pointer_pos().and_then(|p| view.pick(p)) {
            Some(to) => tools.edits.push(Edit::MoveLandmark { landmark, to }),
            None => {
                tools.status = Some(format!("{landmark} not moved: release it over the face"));
            }
        }
    }
}

/// Anthropometric landmark dragging: press on a landmark's dot, release over the face;
/// it is placed by hand on the vertex there (one undo step).
fn anthro_input(
    response: &egui::Response,
    view: &ViewGeometry<'_>,
    doc: &Document,
    anthro: &AnthroLandmarks,
    tools: &mut ToolState,
) {
    if response.drag_started_by(egui::PointerButton::Primary)
        && let Some(p) = response.interact_pointer_pos()
    {
        tools.dragging = view
            .anthro_dots(doc, anthro)
            .into_iter()
            .filter(|d| d.visible && d.at.distance(p) < 12.0)
            .min_by(|a, b| a.at.distance(p).total_cmp(&b.at.distance(p)))
            .map(|d| d.label);
    }
    if response.drag_stopped()
        && let Some(label) = tools.dragging.take()
        && let Some(id) = LandmarkId::from_label(&label)
    {
        match response.interact_pointer_pos().and_then(|p| view.pick(p)) {
            Some(to) => tools.edits.push(Edit::PlaceAnthro { id, to }),
            None => tools.status = Some(format!("{label} not placed: release it over the face")),
        }
    }
}

/// The anthropometric landmarks' dots, coloured by status, with their abbreviations
/// (those hidden behind the face faint, without); the one being dragged follows the
/// pointer.
fn anthro_overlay_ui(
    painter: &egui::Painter,
    response: &egui::Response,
    view: &ViewGeometry<'_>,
    doc: &Document,
    anthro: &AnthroLandmarks,
    dragging: Option<&str>,
) {
    for dot in view.anthro_dots(doc, anthro) {
        let dragged = dragging == Some(dot.label.as_str());
        let at = match (dragged, response.interact_pointer_pos()) {
            (true, Some(q)) => q,
            _ => dot.at,
        };
        let ink = if dragged {
            egui::Color32::from_rgb(255, 240, 120)
        } else {
            status_colour(dot.status)
        };
        if !dot.visible && !dragged {
            painter.circle_filled(at, 3.0, ink.gamma_multiply(0.35));
            continue;
        }
        painter.circle_filled(at, 4.0, ink);
        painter.circle_stroke(at, 4.0, egui::Stroke::new(1.0, egui::Color32::BLACK));
        plated_text(
            painter,
            at + egui::vec2(7.0, 0.0),
            egui::Align2::LEFT_CENTER,
            dot.label,
            egui::FontId::proportional(11.0),
            ink,
        );
    }
}

/// Brush circle, measurement points and landmark dots; the anthropometric landmarks
/// (`anthro`, on the face as shown) when they are shown or dragged.
pub fn tool_overlay_ui(
    painter: &egui::Painter,
    response: &egui::Response,
    view: &ViewGeometry<'_>,
    doc: &Document,
    settings: &Settings,
    tools: &ToolState,
    anthro: Option<&AnthroLandmarks>,
) {
    let farkas_tool =
        settings.tool == ToolKind::Landmarks && settings.landmark_set == LandmarkSet::Farkas;
    if let Some(anthro) = anthro.filter(|_| settings.show_anthro || farkas_tool) {
        let dragging = tools.dragging.as_deref().filter(|_| farkas_tool);
        anthro_overlay_ui(painter, response, view, doc, anthro, dragging);
    }
    let rect = view.rect;
    let screen_of_mm = |mm: Vec3| view.screen_of_mm(doc, mm);
    let cam = &doc.scene.camera;
    let px_per_mm = rect.height() / cam.view_height_mm();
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
                match view.pick_surface(doc, p) {
                    // The brush lies on the surface: a circle of its radius in the
                    // tangent plane, seen in perspective.
                    Some((mm, normal)) => {
                        let ring = |centre: Vec3, n: Vec3| -> Vec<egui::Pos2> {
                            let t1 = n.any_orthonormal_vector();
                            let t2 = n.cross(t1);
                            (0..=48)
                                .filter_map(|k| {
                                    let a = k as f32 / 48.0 * std::f32::consts::TAU;
                                    screen_of_mm(centre + (t1 * a.cos() + t2 * a.sin()) * radius_mm)
                                })
                                .collect()
                        };
                        painter.add(egui::Shape::line(ring(mm, normal), stroke));
                        // The mirror brush, across the symmetry plane.
                        if mirror {
                            let plane = &doc.sculpt().plane;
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
            let points: Vec<egui::Pos2> = doc
                .measurement
                .points
                .iter()
                .filter_map(|s| s.position_mm(doc.sculpt()))
                .filter_map(screen_of_mm)
                .collect();
            let ink = egui::Color32::from_rgb(120, 230, 255);
            for w in points.windows(2) {
                painter.line_segment([w[0], w[1]], egui::Stroke::new(2.0, ink));
            }
            for p in &points {
                painter.circle_filled(*p, 4.0, ink);
            }
            let (distances, angle) = doc.measurement.read_out(doc.sculpt());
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
        ToolKind::Landmarks if !farkas_tool => {
            for (landmark, p) in view.landmark_dots(doc) {
                let dragged = tools.dragging_landmark == Some(landmark);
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
                    landmark.name().replace('_', " "),
                    egui::FontId::proportional(12.0),
                    ink,
                );
            }
        }
        ToolKind::Inspect => {
            if let Some([x, y]) = tools.inspected_px {
                let p = view.screen([x as f32 + 0.5, y as f32 + 0.5]);
                let ink = egui::Color32::from_rgb(80, 255, 120);
                painter.circle_stroke(p, 6.0, egui::Stroke::new(1.5, ink));
                painter.line_segment(
                    [egui::pos2(rect.left(), p.y), egui::pos2(rect.right(), p.y)],
                    egui::Stroke::new(0.5, ink.gamma_multiply(0.5)),
                );
            }
        }
        ToolKind::Orbit | ToolKind::Landmarks => {}
    }
}

/// A screen-space drag as millimetres in the view plane at the camera's target.
pub(super) fn screen_to_mm(scene: &Scene, rect: egui::Rect, d: egui::Vec2) -> Vec3 {
    let cam = &scene.camera;
    let mm_per_px = cam.view_height_mm() / rect.height().max(1.0);
    let forward = -cam.view_dir();
    let right = forward.cross(Vec3::Y).normalize_or(Vec3::X);
    let up = right.cross(forward);
    (right * d.x - up * d.y) * mm_per_px
}
