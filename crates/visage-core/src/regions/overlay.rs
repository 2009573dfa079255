//! Pictures of the regions: the face tinted by region from the front and in profile,
//! with the landmarks marked.

use image::{Rgb, RgbImage};

use super::{Labels, Landmarks, Region};
use crate::scene::{Scene, View};
use crate::shading::ShadingMode;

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
        let r = crate::render(&scene, size, size, ShadingMode::Phong);
        let shaded = r.frame.to_srgb8();
        let covered = |p: usize| {
            r.frame
                .triangle
                .get(p)
                .is_some_and(|&t| t != crate::raster::NO_TRIANGLE)
        };
        for y in 0..size {
            for x in 0..size {
                let p = (y * size + x) as usize;
                let base = shaded.get_pixel(x, y).0;
                let px = if covered(p) {
                    let region =
                        Region::from_id(r.raster.gbuffer.region[p]).unwrap_or(Region::Outside);
                    let c = region.colour();
                    let mix =
                        |s: u8, c: u8| ((u32::from(s) * (60 + u32::from(c))) / 255).min(255) as u8;
                    [mix(base[0], c[0]), mix(base[1], c[1]), mix(base[2], c[2])]
                } else {
                    base
                };
                out.put_pixel(i as u32 * size + x, y, Rgb(px));
            }
        }
        let clip_from_model = scene.clip_from_model(size, size);
        for p in landmarks.0.values() {
            let c = clip_from_model * glam::Vec4::new(p[0], p[1], p[2], 1.0);
            if c.w <= 0.0 {
                continue;
            }
            let (sx, sy) = (
                (c.x / c.w * 0.5 + 0.5) * size as f32,
                (0.5 - c.y / c.w * 0.5) * size as f32,
            );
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
