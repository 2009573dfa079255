//! Error heatmaps: per-pixel error against a reference in 8-bit LSB, through a
//! perceptual colour map (`colorous`' inferno), with a legend strip; and the diverging
//! map a surface displacement is drawn with.

use image::{Rgb, RgbImage};

use glam::Vec3;

use crate::bitmap_font::draw_text;
use crate::frame::Frame;
use crate::scene::Scene;

/// How error values map to colours.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct HeatmapScale {
    /// The error shown at the top of the scale, LSB; `None` uses the frame's maximum.
    pub max_lsb: Option<f32>,
    /// Logarithmic scale (`log(1 + e)`), which shows small errors next to large ones.
    pub log: bool,
}

impl HeatmapScale {
    /// The app's heatmap view: a log scale up to the frame's largest error, so the few
    /// large errors and the many small ones both show.
    pub const VIEWPORT: HeatmapScale = HeatmapScale {
        max_lsb: None,
        log: true,
    };
}

/// Height of the legend strip below the image, pixels.
pub const LEGEND_PX: u32 = 28;

/// The per-pixel error of `test` against `reference`: the largest channel difference in
/// 8-bit LSB of linear intensity; `None` where the reference shows background.
pub fn error_lsb(test: &Frame, reference: &Frame) -> Vec<Option<f32>> {
    (0..reference.r.len())
        .map(|i| {
            reference.covered(i).then(|| {
                let d = (test.r[i] - reference.r[i])
                    .abs()
                    .max((test.g[i] - reference.g[i]).abs())
                    .max((test.b[i] - reference.b[i]).abs());
                d * 255.0
            })
        })
        .collect()
}

/// The background of a heatmap: where the reference shows no surface, and the legend.
pub const BACKGROUND: Rgb<u8> = Rgb([24, 26, 30]);

/// The colour of position `t` in [0, 1] of the scale (inferno).
pub fn colour_at(t: f64) -> Rgb<u8> {
    let c = colorous::INFERNO.eval_continuous(t.clamp(0.0, 1.0));
    Rgb([c.r, c.g, c.b])
}

/// The top of the scale: the scale's own, else the largest error (at least 0.001).
pub fn scale_max(scale: HeatmapScale, largest_lsb: f32) -> f32 {
    scale.max_lsb.unwrap_or(largest_lsb).max(1e-3)
}

/// Where an error of `e` LSB sits on a scale topped at `max`, from 0 to 1.
pub fn position(e: f32, max: f32, log: bool) -> f64 {
    let e = e.clamp(0.0, max);
    f64::from(if log {
        (1.0 + e).ln() / (1.0 + max).ln()
    } else {
        e / max
    })
}

/// The heatmap image of `test` against `reference`, with a legend strip (colour bar,
/// 0 and the top value in LSB) below it.
pub fn heatmap(test: &Frame, reference: &Frame, scale: HeatmapScale) -> RgbImage {
    let (picture, max) = heatmap_picture(test, reference, scale);
    let (w, h) = picture.dimensions();
    let mut img = RgbImage::from_pixel(w, h + LEGEND_PX, BACKGROUND);
    image::imageops::overlay(&mut img, &picture, 0, 0);
    draw_legend(&mut img, h, max, scale.log);
    img
}

/// The heatmap of [`heatmap`] at the frame's own size, without its legend (a viewport
/// draws the legend itself), and the top of its scale, LSB.
pub fn heatmap_picture(test: &Frame, reference: &Frame, scale: HeatmapScale) -> (RgbImage, f32) {
    let errors = error_lsb(test, reference);
    let max = scale_max(
        scale,
        errors.iter().flatten().fold(0.0f32, |m, e| m.max(*e)),
    );
    let (w, h) = (reference.width, reference.height);
    let mut img = RgbImage::from_pixel(w, h, BACKGROUND);
    for (i, e) in errors.iter().enumerate() {
        if let Some(e) = e {
            img.put_pixel(
                i as u32 % w,
                i as u32 / w,
                colour_at(position(*e, max, scale.log)),
            );
        }
    }
    (img, max)
}

/// Draws the legend into the strip below row `h` of `img` (at least [`LEGEND_PX`] rows
/// taller than `h`): a colour bar with the scale's ends written beside it.
pub fn draw_legend(img: &mut RgbImage, h: u32, max: f32, log: bool) {
    let w = img.width();
    if img.height() < h + LEGEND_PX || w < 8 {
        return;
    }
    let (bar_x0, bar_x1) = (w / 8, w - w / 8);
    for x in bar_x0..bar_x1 {
        let t = f64::from(x - bar_x0) / f64::from((bar_x1 - bar_x0).max(2) - 1);
        for y in h + 6..h + 16 {
            img.put_pixel(x, y, colour_at(t));
        }
    }
    let label = format!("{max:.2} LSB{}", if log { " LOG" } else { "" });
    let ink = Rgb([230, 230, 230]);
    draw_text(img, "0", 2, h + 8, ink);
    let label_x = bar_x1 + 3;
    draw_text(
        img,
        &label,
        label_x.min(w.saturating_sub(6 * label.len() as u32)),
        h + 18,
        ink,
    );
}

/// Where a displacement of `d` mm sits on the displacement map's scale of ± `scale_mm`:
/// 0 at +scale (outward, red) to 1 at −scale (inward, blue).
pub fn displacement_position(d: f32, scale_mm: f32) -> f64 {
    f64::from((0.5 - 0.5 * d / scale_mm).clamp(0.0, 1.0))
}

/// The displacement map's colour at position `t` (0–1) of its scale: the diverging
/// red–blue map, so outward and inward edits read apart.
pub fn displacement_colour(t: f64) -> [u8; 3] {
    let c = colorous::RED_BLUE.eval_continuous(t.clamp(0.0, 1.0));
    [c.r, c.g, c.b]
}

/// `scene` as the displacement map shades it: untextured light grey, so the colour
/// reads as displacement alone.
pub fn displacement_base(scene: &Scene) -> Scene {
    let mut base = scene.clone();
    base.material.use_maps = false;
    base.material.albedo = Vec3::splat(0.85);
    base
}

/// Rows the displacement legend takes below the picture.
pub const DISPLACEMENT_LEGEND_PX: u32 = 30;

/// Draws the displacement legend (−scale … 0 … +scale mm) into the
/// [`DISPLACEMENT_LEGEND_PX`] rows of `img` from row `top`.
pub fn draw_displacement_legend(img: &mut RgbImage, top: u32, scale_mm: f32) {
    let w = img.width();
    if img.height() < top + DISPLACEMENT_LEGEND_PX || w < 8 {
        return;
    }
    for y in top..top + DISPLACEMENT_LEGEND_PX {
        for x in 0..w {
            img.put_pixel(x, y, Rgb([24, 26, 30]));
        }
    }
    let (x0, x1) = (w / 8, w - w / 8);
    for x in x0..x1 {
        let d = scale_mm * (2.0 * (x - x0) as f32 / (x1 - x0) as f32 - 1.0);
        let c = displacement_colour(displacement_position(d, scale_mm));
        for y in top + 4..top + 14 {
            img.put_pixel(x, y, Rgb(c));
        }
    }
    let ink = Rgb([230, 230, 230]);
    crate::bitmap_font::draw_text(img, &format!("-{scale_mm:.1} MM"), x0, top + 18, ink);
    crate::bitmap_font::draw_text(img, "0", (x0 + x1) / 2 - 2, top + 18, ink);
    crate::bitmap_font::draw_text(
        img,
        &format!("+{scale_mm:.1} MM"),
        x1.saturating_sub(60),
        top + 18,
        ink,
    );
}

/// The scale the displacement map is drawn on: ± the edit's largest displacement, mm
/// (at least 0.1).
pub fn displacement_scale_mm(signed_mm: &[f32]) -> f32 {
    signed_mm.iter().fold(0.1f32, |a, d| a.max(d.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn heatmap_shows_errors_and_a_legend() {
        let mut reference = Frame::new(64, 32, Vec3::ZERO);
        for i in 0..reference.r.len() / 2 {
            reference.triangle[i] = 0;
            reference.r[i] = 0.5;
        }
        let mut test = reference.clone();
        test.r[10] = 0.5 + 4.0 / 255.0;
        let img = heatmap(&test, &reference, HeatmapScale::default());
        assert_eq!(img.dimensions(), (64, 32 + LEGEND_PX));
        // The worst pixel is at the top of the inferno map (bright yellow), error-free
        // pixels at its bottom (black), the background stays grey.
        let worst = img.get_pixel(10, 0);
        let clean = img.get_pixel(11, 0);
        assert!(worst[0] > 200 && worst[1] > 200, "{worst:?}");
        assert!(clean[0] < 20 && clean[1] < 20, "{clean:?}");
        assert_eq!(*img.get_pixel(5, 30), Rgb([24, 26, 30]));
        let errors = error_lsb(&test, &reference);
        assert!((errors[10].unwrap_or(0.0) - 4.0).abs() < 1e-3);
        assert_eq!(errors[40 * 32 / 2 + 1000], None);
        // A fixed log scale keeps small errors visible.
        let log = heatmap(
            &test,
            &reference,
            HeatmapScale {
                max_lsb: Some(16.0),
                log: true,
            },
        );
        let p = log.get_pixel(10, 0);
        assert!(p[0] > 100, "{p:?}");
    }
}
