//! The distance-to-scan map: the reference face tinted by its signed distance to the
//! registered scan, front and profile, with its legend.

use image::{Rgb, RgbImage};

use super::ScanComparison;
use crate::anthropometry::AnthroLandmarks;
use visage_render::heatmap::{DISPLACEMENT_LEGEND_PX, draw_displacement_legend};
use visage_render::picture::signed_map_picture;
use visage_render::scene::{Scene, View};

/// The scale a distance map is drawn on when none is asked for: the face's filtered
/// peak distance (so one stray vertex does not set it), rounded up to a half
/// millimetre, at least 1 mm.
pub fn distance_scale_mm(comparison: &ScanComparison) -> f32 {
    let peak = comparison.face.peak_mm.abs();
    if peak.is_finite() {
        ((peak * 2.0).ceil() / 2.0).max(1.0)
    } else {
        1.0
    }
}

/// `scene`'s face (the reference) tinted by `comparison`'s distances on ± `scale_mm`
/// (red: the scan stands out; blue: it lies inside; grey: not covered), front and left
/// profile side by side, each `size` pixels square and framed on `landmarks`, with the
/// legend below.
pub fn distance_picture(
    scene: &Scene,
    landmarks: &AnthroLandmarks,
    comparison: &ScanComparison,
    scale_mm: f32,
    size: u32,
) -> RgbImage {
    let views = [View::Front, View::Left];
    let mut out = RgbImage::from_pixel(
        size * views.len() as u32,
        size + DISPLACEMENT_LEGEND_PX,
        Rgb([24, 26, 30]),
    );
    for (i, view) in views.into_iter().enumerate() {
        let mut s = scene.clone();
        s.camera.set_view(view);
        crate::anthropometry::frame_face(&mut s, landmarks);
        let img = signed_map_picture(&s, &comparison.signed_mm, scale_mm, size, size);
        image::imageops::overlay(&mut out, &img, i64::from(i as u32 * size), 0);
    }
    draw_displacement_legend(&mut out, size, scale_mm);
    out
}
