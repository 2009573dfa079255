//! What the app's modules say about the view: which view the viewport shows, the
//! figures of its frame against exact Phong, and how text is written over the picture.
//! Its own module so the viewport, the GPU view, the render worker and the tools share
//! them without using each other.

use eframe::egui;
use serde::{Deserialize, Serialize};
use visage_face::regions::Region;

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
    /// The edited face's asymmetry against its registered mirror, mm.
    Asymmetry,
    /// The face's distance to a registered scan (File → Compare with scan…), mm.
    DistanceToScan,
}

impl ViewKind {
    /// Every view, in menu order.
    pub const ALL: [ViewKind; 8] = [
        ViewKind::Image,
        ViewKind::Heatmap,
        ViewKind::Split,
        ViewKind::Regions,
        ViewKind::BeforeAfter,
        ViewKind::Displacement,
        ViewKind::Asymmetry,
        ViewKind::DistanceToScan,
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
            ViewKind::Asymmetry => "Asymmetry (mm)",
            ViewKind::DistanceToScan => "Distance to scan (mm)",
        }
    }

    /// Whether it needs the edit's before/after data.
    pub(super) fn needs_edit(self) -> bool {
        matches!(self, ViewKind::BeforeAfter | ViewKind::Displacement)
    }

    /// Whether it draws a picture of its own beyond the frames (switching to it renders
    /// again).
    pub(super) fn renders_own(self) -> bool {
        self.needs_edit() || self.is_signed_map()
    }

    /// Whether it maps a signed per-vertex field of its own (drawn by the core).
    pub fn is_signed_map(self) -> bool {
        matches!(self, ViewKind::Asymmetry | ViewKind::DistanceToScan)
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

/// `text` on a dark plate (the face behind it is light), anchored at `at`; returns the
/// plate.
pub(super) fn plated_text(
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

/// A colour map over its scale's positions 0–1.
type ColourMap = fn(f64) -> [u8; 3];

/// Draws the legend of the heatmap view (its log scale up to the frame's largest error,
/// `max_err_lsb`) or the displacement view (± the edit's largest displacement, from
/// `signed_mm`) along the bottom of `rect`, over whichever renderer's picture.
pub(super) fn legend_ui(
    painter: &egui::Painter,
    rect: egui::Rect,
    view: ViewKind,
    max_err_lsb: f64,
    signed_mm: Option<&[f32]>,
) {
    use visage_render::heatmap;
    let (colour, labels): (ColourMap, [String; 3]) = match (view, signed_mm) {
        (ViewKind::Heatmap, _) => {
            let max = heatmap::scale_max(heatmap::HeatmapScale::VIEWPORT, max_err_lsb as f32);
            let colour: ColourMap = |t| heatmap::colour_at(t).0;
            (
                colour,
                ["0".into(), "log scale".into(), format!("{max:.1} LSB")],
            )
        }
        (ViewKind::Displacement, Some(signed_mm)) => {
            let scale = heatmap::displacement_scale_mm(signed_mm);
            // Left to right from −scale (blue) to +scale (red).
            let colour: ColourMap = |t| heatmap::displacement_colour(1.0 - t);
            (
                colour,
                [
                    format!("−{scale:.1} mm"),
                    "0".into(),
                    format!("+{scale:.1} mm"),
                ],
            )
        }
        _ => return,
    };
    let bar = egui::Rect::from_min_size(
        egui::pos2(rect.left() + rect.width() / 8.0, rect.bottom() - 34.0),
        egui::vec2(rect.width() * 0.75, 10.0),
    );
    let steps = 64;
    for k in 0..steps {
        let [r, g, b] = colour((f64::from(k) + 0.5) / f64::from(steps));
        let x0 = bar.left() + bar.width() * k as f32 / steps as f32;
        let x1 = bar.left() + bar.width() * (k + 1) as f32 / steps as f32;
        painter.rect_filled(
            egui::Rect::from_x_y_ranges(x0..=x1, bar.y_range()),
            0.0,
            egui::Color32::from_rgb(r, g, b),
        );
    }
    let font = egui::FontId::monospace(11.0);
    let ink = egui::Color32::from_gray(230);
    for (label, at, anchor) in [
        (&labels[0], bar.left_bottom(), egui::Align2::LEFT_TOP),
        (&labels[1], bar.center_bottom(), egui::Align2::CENTER_TOP),
        (&labels[2], bar.right_bottom(), egui::Align2::RIGHT_TOP),
    ] {
        plated_text(
            painter,
            at + egui::vec2(0.0, 4.0),
            anchor,
            label.clone(),
            font.clone(),
            ink,
        );
    }
}
