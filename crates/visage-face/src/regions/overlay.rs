//! Pictures of the regions: the face tinted by region from the front and in profile,
//! with the landmarks marked.

use image::{Rgb, RgbImage};

use super::{Labels, Landmarks};
use visage_render::picture::tint_regions;
use visage_render::scene::{Scene, View};
use visage_render::shading::ShadingMode;

/// The face of `scene` tinted by `labels`, front and left profile side by side, each
/// `size` pixels square; landmarks are white dots.
pub fn overlay(scene: &Scene, labels: &Labels, landmarks: &Landmarks, size: u32) -> RgbImage {
    let mut out = RgbImage::new(2 * size, size);
    for (i, view) in [View::Front, View::Left].into_iter().enumerate() {
        let mut scene = scene.clone();
        scene.labels = std::sync::Arc::new(labels.ids().to_vec());
        scene.camera.set_view(view);
        scene.material.use_maps = false;
        scene.material.albedo = glam::Vec3::splat(0.8);
        let r = visage_render::render(&scene, size, size, ShadingMode::Phong);
        let mut tinted = r.frame.to_srgb8();
        tint_regions(
            &mut tinted,
            &r.frame.triangle,
            &r.raster.gbuffer.region,
            [false; 8],
        );
        image::imageops::overlay(&mut out, &tinted, i64::from(i as u32 * size), 0);
        for p in landmarks.named().into_values() {
            let Some([sx, sy]) = scene.pixel_of(p, size, size) else {
                continue;
            };
            for dy in -2i32..=2 {
                for dx in -2i32..=2 {
                    let (x, y) = (sx as i32 + dx, sy as i32 + dy);
                    if (0..size as i32).contains(&x) && (0..size as i32).contains(&y) {
                        let ink = if dx.abs() == 2 || dy.abs() == 2 {
                            [0, 0, 0]
                        } else {
                            [255, 255, 255]
                        };
                        out.put_pixel(i as u32 * size + x as u32, y as u32, Rgb(ink));
                    }
                }
            }
        }
    }
    out
}
