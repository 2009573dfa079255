//! The central viewport: the core's frame as a texture, re-rendered when anything
//! changes, with orbit and zoom, the view kinds and the timing overlay.

use eframe::egui;
use image::RgbImage;
use serde::{Deserialize, Serialize};
use visage_core::heatmap::{HeatmapScale, heatmap};
use visage_core::metrics::{compare, compare_regions};
use visage_core::regions::Region;
use visage_core::{Renderer, Shading, ShadingMode};

use super::{Document, Settings};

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

/// Rendering state of the viewport.
#[derive(Default)]
pub struct Viewport {
    dirty: bool,
    size: [u32; 2],
    shown: Option<(ViewKind, f32)>,
    texture: Option<egui::TextureHandle>,
    mode: Renderer,
    /// The mode is exact Phong: `phong` serves as both.
    mode_is_phong: bool,
    phong: Renderer,
    original: Renderer,
    metrics: Option<Metrics>,
}

impl Viewport {
    /// Re-render at the next frame.
    pub fn invalidate(&mut self) {
        self.dirty = true;
    }

    /// The latest metrics.
    pub fn metrics(&self) -> Option<&Metrics> {
        self.metrics.as_ref()
    }

    /// The renderer of the selected mode (exact Phong's own when that is the mode).
    fn mode_renderer(&self) -> &Renderer {
        if self.mode_is_phong {
            &self.phong
        } else {
            &self.mode
        }
    }

    fn render(&mut self, doc: &Document, shading: &Shading, w: u32, h: u32) {
        self.phong
            .render(&doc.scene, w, h, &Shading::new(ShadingMode::Phong));
        // Exact Phong is shown as it is: no second render of the same frame.
        self.mode_is_phong = shading.mode == ShadingMode::Phong;
        if !self.mode_is_phong {
            self.mode.render(&doc.scene, w, h, shading);
        }
        let mode = self.mode_renderer();
        let stats = compare(&mode.frame, &self.phong.frame);
        let regions = compare_regions(
            &mode.frame,
            &self.phong.frame,
            &self.phong.raster.gbuffer.region,
        )
        .into_iter()
        .filter_map(|(id, s)| Region::from_id(id).map(|r| (r, s.nmse)))
        .collect();
        let covered = mode.covered_px.max(1) as f64;
        let histogram_max_lsb = stats.max_err_lsb.ceil().max(1.0);
        let histogram = visage_core::metrics::error_histogram(
            &mode.frame,
            &self.phong.frame,
            32,
            histogram_max_lsb,
        );
        let edit = (!doc.sculpt.procedures.is_empty() || doc.history.undo_len() > 0).then(|| {
            let m = visage_core::sculpt::measure(&doc.sculpt);
            (m.volume_change_ml, m.max_displacement_mm)
        });
        let metrics = Metrics {
            nmse: stats.nmse,
            psnr_db: stats.psnr_db,
            max_err_lsb: stats.max_err_lsb,
            over_1lsb_frac: stats.over_1lsb_frac,
            regions,
            frame_ms: mode.frame_ms,
            shade_ms: mode.shade_cpu_ms,
            phong_shade_ms: self.phong.shade_cpu_ms,
            shade_ns_per_px: mode.shade_ns_per_px(),
            exact_per_px: mode.counts.exact_evals as f64 / covered,
            cycles_per_px: (shading.mode == ShadingMode::Datapath)
                .then(|| mode.counts.datapath_cycles as f64 / covered),
            edit,
            histogram,
            histogram_max_lsb,
        };
        self.metrics = Some(metrics);
    }

    /// The picture of the current view at `w × h`, composed from the last renders.
    fn compose(&mut self, doc: &Document, settings: &Settings, w: u32, h: u32) -> RgbImage {
        // Field by field, so `self.original` can render below.
        let mode = if self.mode_is_phong {
            &self.phong
        } else {
            &self.mode
        };
        match settings.view {
            ViewKind::Image => mode.frame.to_srgb8(),
            ViewKind::Heatmap => {
                // Log scale: the few large errors and the many small ones both show.
                let scale = HeatmapScale {
                    max_lsb: None,
                    log: true,
                };
                let map = heatmap(&mode.frame, &self.phong.frame, scale);
                image::imageops::resize(&map, w, h, image::imageops::FilterType::Triangle)
            }
            ViewKind::Split => {
                let (left, right) = (self.phong.frame.to_srgb8(), mode.frame.to_srgb8());
                split(&left, &right, settings.split)
            }
            ViewKind::Regions => {
                let mut img = mode.frame.to_srgb8();
                let g = &mode.raster.gbuffer;
                for (i, px) in img.pixels_mut().enumerate() {
                    if mode.frame.triangle[i] != visage_core::raster::NO_TRIANGLE {
                        let c = Region::from_id(g.region[i])
                            .unwrap_or(Region::Outside)
                            .colour();
                        for k in 0..3 {
                            px.0[k] = ((u32::from(px.0[k]) * (60 + u32::from(c[k]))) / 255).min(255)
                                as u8;
                        }
                    }
                }
                img
            }
            ViewKind::BeforeAfter => {
                let mut original = doc.scene.clone();
                original.mesh = std::sync::Arc::clone(&doc.sculpt.original);
                self.original.render(&original, w, h, &settings.shading);
                split(
                    &self.original.frame.to_srgb8(),
                    &mode.frame.to_srgb8(),
                    settings.split,
                )
            }
            ViewKind::Displacement => {
                let m = visage_core::sculpt::measure(&doc.sculpt);
                let side = w.min(h).max(16);
                let mut original = doc.scene.clone();
                original.mesh = std::sync::Arc::clone(&doc.sculpt.original);
                let map =
                    visage_core::sculpt::displacement_heatmap(&original, &doc.sculpt, &m, side);
                image::imageops::resize(&map, w, h, image::imageops::FilterType::Triangle)
            }
        }
    }

    /// Renders the current view offscreen at `w × h` (screenshots).
    pub fn offscreen(&mut self, doc: &Document, settings: &Settings, w: u32, h: u32) -> RgbImage {
        self.render(doc, &settings.shading, w, h);
        let img = self.compose(doc, settings, w, h);
        // The on-screen view must render again at its own size.
        self.dirty = true;
        img
    }

    /// Draws the viewport and handles orbit, zoom and the split divider.
    pub fn viewport_ui(&mut self, ui: &mut egui::Ui, doc: &mut Document, settings: &mut Settings) {
        let rect = ui.available_rect_before_wrap();
        let ppp = ui.ctx().pixels_per_point();
        // Follow the viewport's pixel size, capped for interactive speed.
        let scale = (1024.0 / (rect.width().max(rect.height()) * ppp)).min(1.0);
        let w = ((rect.width() * ppp * scale) as u32).max(16);
        let h = ((rect.height() * ppp * scale) as u32).max(16);
        let response = ui.allocate_rect(rect, egui::Sense::click_and_drag());
        let painting = settings.tool == super::ToolKind::PaintRegion;
        if painting && (response.clicked() || response.dragged_by(egui::PointerButton::Primary)) {
            if let Some(v) = response
                .interact_pointer_pos()
                .and_then(|p| self.vertex_at(doc, rect, p))
            {
                doc.paint(
                    v,
                    settings.paint_region,
                    settings.brush_radius_mm,
                    settings.mirror,
                );
                self.dirty = true;
            }
        } else if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            if matches!(settings.view, ViewKind::Split | ViewKind::BeforeAfter)
                && response.hover_pos().is_some_and(|p| {
                    (p.x - (rect.left() + settings.split * rect.width())).abs() < 12.0
                })
            {
                settings.split = (settings.split + d.x / rect.width()).clamp(0.0, 1.0);
                self.shown = None;
            } else {
                doc.scene.camera.yaw_deg -= d.x * 0.4;
                doc.scene.camera.pitch_deg =
                    (doc.scene.camera.pitch_deg + d.y * 0.4).clamp(-89.0, 89.0);
                self.dirty = true;
            }
        }
        if response.dragged_by(egui::PointerButton::Secondary) {
            let d = response.drag_delta();
            let cam = &mut doc.scene.camera;
            let k = cam.distance_mm / rect.height().max(1.0);
            let yaw = cam.yaw_deg.to_radians();
            cam.target += glam::Vec3::new(-d.x * k * yaw.cos(), d.y * k, d.x * k * yaw.sin());
            self.dirty = true;
        }
        if response.hovered() {
            let scroll = ui.input(|i| i.smooth_scroll_delta.y);
            if scroll != 0.0 {
                doc.scene.camera.distance_mm =
                    (doc.scene.camera.distance_mm * (1.0 - scroll * 0.002)).clamp(20.0, 5000.0);
                self.dirty = true;
            }
        }
        if self.dirty || self.size != [w, h] || self.metrics.is_none() {
            self.render(doc, &settings.shading, w, h);
            self.size = [w, h];
            self.dirty = false;
            self.shown = None;
            // The panels drawn before the viewport show the new metrics next frame.
            ui.ctx().request_repaint();
        }
        if self.shown != Some((settings.view, settings.split)) || self.texture.is_none() {
            let img = self.compose(doc, settings, w, h);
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
                    ))
                }
            }
            self.shown = Some((settings.view, settings.split));
        }
        let painter = ui.painter_at(rect);
        if let Some(t) = &self.texture {
            painter.image(
                t.id(),
                rect,
                egui::Rect::from_min_max(egui::pos2(0.0, 0.0), egui::pos2(1.0, 1.0)),
                egui::Color32::WHITE,
            );
        }
        if matches!(settings.view, ViewKind::Split | ViewKind::BeforeAfter) {
            let x = rect.left() + settings.split * rect.width();
            painter.line_segment(
                [egui::pos2(x, rect.top()), egui::pos2(x, rect.bottom())],
                egui::Stroke::new(2.0, egui::Color32::WHITE),
            );
        }
        if painting && let Some(p) = response.hover_pos() {
            // The brush circle: the radius in pixels at the camera's distance.
            let cam = &doc.scene.camera;
            let px_per_mm =
                rect.height() / (2.0 * cam.distance_mm * (cam.fov_y_deg.to_radians() * 0.5).tan());
            let [r, g, b] = settings.paint_region.colour();
            painter.circle_stroke(
                p,
                settings.brush_radius_mm * px_per_mm,
                egui::Stroke::new(1.5, egui::Color32::from_rgb(r, g, b)),
            );
        }
        self.overlay_ui(&painter, rect, settings);
    }

    /// The mesh vertex under screen point `p` of the viewport `rect`: the covered pixel's
    /// triangle, its corner with the largest barycentric weight.
    fn vertex_at(&self, doc: &Document, rect: egui::Rect, p: egui::Pos2) -> Option<usize> {
        let [w, h] = self.size;
        let x = ((p.x - rect.left()) / rect.width() * w as f32) as u32;
        let y = ((p.y - rect.top()) / rect.height() * h as f32) as u32;
        if x >= w || y >= h {
            return None;
        }
        let i = (y * w + x) as usize;
        let raster = &self.mode_renderer().raster;
        let setup = raster.setups.get(*raster.gbuffer.setup.get(i)? as usize)?;
        let b = setup.barycentrics(x as f32 + 0.5, y as f32 + 0.5);
        let t = doc.sculpt.original.triangles.get(setup.triangle as usize)?;
        let k = if b.x >= b.y && b.x >= b.z {
            0
        } else if b.y >= b.z {
            1
        } else {
            2
        };
        Some(t[k] as usize)
    }

    fn overlay_ui(&self, painter: &egui::Painter, rect: egui::Rect, settings: &Settings) {
        let font = egui::FontId::monospace(12.0);
        if let Some(m) = &self.metrics {
            let mut lines = vec![
                format!("{} · frame {:.1} ms", settings.shading.mode, m.frame_ms),
                format!(
                    "shade {:.1} ms · phong {:.1} ms · {:.2} ns/px",
                    m.shade_ms, m.phong_shade_ms, m.shade_ns_per_px
                ),
                format!(
                    "speedup {:.2}× · exact evals {:.3}/px",
                    m.phong_shade_ms / m.shade_ms.max(1e-9),
                    m.exact_per_px
                ),
            ];
            if let Some(c) = m.cycles_per_px {
                lines.push(format!("datapath {c:.1} cycles/px"));
            }
            let text = lines.join("\n");
            painter.text(
                rect.left_top() + egui::vec2(8.0, 8.0),
                egui::Align2::LEFT_TOP,
                text,
                font.clone(),
                egui::Color32::from_gray(230),
            );
        }
        // At the top: the bottom holds the heatmap legends.
        painter.text(
            rect.right_top() + egui::vec2(-8.0, 8.0),
            egui::Align2::RIGHT_TOP,
            "Simulation — not a prediction of the surgical result",
            font,
            egui::Color32::from_rgb(255, 210, 120),
        );
    }
}

/// `left` up to `at` (0–1 of the width), `right` beyond.
fn split(left: &RgbImage, right: &RgbImage, at: f32) -> RgbImage {
    let mut out = right.clone();
    let cut = (at.clamp(0.0, 1.0) * left.width() as f32) as u32;
    for y in 0..left.height().min(out.height()) {
        for x in 0..cut.min(out.width()) {
            out.put_pixel(x, y, *left.get_pixel(x, y));
        }
    }
    out
}
