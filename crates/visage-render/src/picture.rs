//! The pictures of a view that every renderer draws (the app's viewport, screenshots):
//! the mode's frame, its error heatmap, Phong | mode, the regions tinted, before | after
//! an edit and the edit's displacement; and the CPU core's own drawing of the tints and
//! the signed per-vertex maps, which the GPU's compose pass reproduces.

use image::{Rgb, RgbImage};

use crate::heatmap::{displacement_base, displacement_colour, displacement_position};
use crate::raster::{NO_TRIANGLE, Raster};
use crate::region::Region;
use crate::scene::Scene;
use crate::shading::ShadingMode;

/// What a view's picture shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Picture {
    /// The mode's frame.
    Image,
    /// Its error against exact Phong of the same view, on a log scale to the frame's
    /// largest error, without a legend (callers draw it).
    Heatmap,
    /// Phong left of `at` (0–1 of the width), the mode right of it.
    Split {
        /// Where the divider is, 0–1 of the width.
        at: f32,
    },
    /// The frame tinted by region; `hidden` regions (by id) stay untinted.
    Regions {
        /// Regions left untinted, by id.
        hidden: [bool; 8],
    },
    /// The face before the edit left of `at`, after it right of it, both in the mode
    /// (the scene before is [`EditInputs::before`]; without it, the mode's frame).
    BeforeAfter {
        /// Where the divider is, 0–1 of the width.
        at: f32,
    },
    /// The edited face in grey exact Phong, tinted by each pixel's signed displacement
    /// ([`EditInputs::signed_mm`]) on a red–blue scale of ± `scale_mm`, without a
    /// legend (callers draw it).
    Displacement {
        /// The scale's ends, mm.
        scale_mm: f32,
    },
}

impl Picture {
    /// Whether the picture needs the edit's inputs.
    pub fn needs_edit(self) -> bool {
        matches!(
            self,
            Picture::BeforeAfter { .. } | Picture::Displacement { .. }
        )
    }
}

/// What the before | after and displacement pictures need beside the edited scene.
#[derive(Clone, Copy, Debug)]
pub struct EditInputs<'a> {
    /// The face before the edit, seen as the edited one is.
    pub before: &'a Scene,
    /// Each vertex's signed displacement from before to after, mm (outward positive),
    /// indexed as the edited mesh's vertices.
    pub signed_mm: &'a [f32],
}

/// `left` up to `at` (0–1 of the width), `right` beyond.
pub fn split(left: &RgbImage, right: &RgbImage, at: f32) -> RgbImage {
    let mut out = right.clone();
    let cut = (at.clamp(0.0, 1.0) * left.width() as f32) as u32;
    for y in 0..left.height().min(out.height()) {
        for x in 0..cut.min(out.width()) {
            out.put_pixel(x, y, *left.get_pixel(x, y));
        }
    }
    out
}

/// Tints the covered pixels of an sRGB image by the region each shows (`triangle` and
/// `region` per pixel, as a frame and its G-buffer hold them); `hidden` regions, by id,
/// stay untinted.
pub fn tint_regions(img: &mut RgbImage, triangle: &[u32], region: &[u8], hidden: [bool; 8]) {
    for (i, px) in img.pixels_mut().enumerate() {
        let (Some(&t), Some(&id)) = (triangle.get(i), region.get(i)) else {
            break;
        };
        if t == NO_TRIANGLE || hidden.get(usize::from(id)).copied().unwrap_or(false) {
            continue;
        }
        let c = Region::from_id(id).unwrap_or(Region::Outside).colour();
        for k in 0..3 {
            px.0[k] = ((u32::from(px.0[k]) * (60 + u32::from(c[k]))) / 255).min(255) as u8;
        }
    }
}

/// The triangle under pixel `(x, y)` of a raster and the pixel centre's barycentric
/// weights in it, if the surface covers the pixel.
fn surface_at(raster: &Raster, x: u32, y: u32) -> Option<(u32, glam::Vec3)> {
    let g = &raster.gbuffer;
    if x >= g.width || y >= g.height {
        return None;
    }
    let setup = raster
        .setups
        .get(*g.setup.get((y * g.width + x) as usize)?)?;
    Some((
        setup.triangle,
        setup.barycentrics(x as f32 + 0.5, y as f32 + 0.5),
    ))
}

/// `scene`'s mesh shaded untextured grey and tinted by a signed per-vertex value in mm
/// (red +, blue −, white 0, on the displacement map's scale of ± `scale_mm`), at
/// `width × height` without a legend. Vertices whose value is NaN (not measured) stay
/// grey. The displacement, asymmetry and distance-to-scan maps all draw with it.
pub fn signed_map_picture(
    scene: &Scene,
    signed_mm: &[f32],
    scale_mm: f32,
    width: u32,
    height: u32,
) -> RgbImage {
    let scene = displacement_base(scene);
    let r = crate::render(&scene, width, height, ShadingMode::Phong);
    let mut img = r.frame.to_srgb8();
    let scale = scale_mm.max(1e-3);
    let triangles = &scene.mesh.triangles;
    let signed = |v: u32| signed_mm.get(v as usize).copied().unwrap_or(f32::NAN);
    for y in 0..height {
        for x in 0..width {
            let Some((b, t)) = surface_at(&r.raster, x, y)
                .and_then(|(triangle, b)| Some((b, triangles.get(triangle as usize)?)))
            else {
                continue;
            };
            let d = b.x * signed(t[0]) + b.y * signed(t[1]) + b.z * signed(t[2]);
            if d.is_nan() {
                continue;
            }
            let c = displacement_colour(displacement_position(d, scale));
            let base = img.get_pixel(x, y).0;
            let mix = |s: u8, c: u8| ((u32::from(s) * (40 + u32::from(c))) / 295).min(255) as u8;
            img.put_pixel(
                x,
                y,
                Rgb([mix(base[0], c[0]), mix(base[1], c[1]), mix(base[2], c[2])]),
            );
        }
    }
    img
}
