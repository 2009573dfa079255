use glam::{Vec2, Vec3};

use crate::color::srgb_to_linear;

/// An RGB texture, kept as its 8-bit sRGB texels (a quarter of the memory of linear
/// floats, which matters for the cache as every pixel samples it) and sampled
/// bilinearly in linear light with wrap-around.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major sRGB texels, row 0 at v = 0.
    pub texels: Vec<[u8; 3]>,
    /// sRGB code to linear value.
    linear: Box<[f32; 256]>,
}

impl Texture {
    /// A texture from sRGB-encoded texels.
    pub fn from_srgb(width: u32, height: u32, texels: Vec<[u8; 3]>) -> Texture {
        let linear = Box::new(std::array::from_fn(|v| srgb_to_linear(v as f32 / 255.0)));
        Texture {
            width,
            height,
            texels,
            linear,
        }
    }

    /// Decodes a PNG or JPEG whose values are sRGB-encoded, at most
    /// [`super::MAX_TEXTURE_SIDE`] pixels on a side (the decoder refuses larger ones
    /// from their headers, before allocating).
    pub fn decode_srgb(bytes: &[u8]) -> Result<Texture, image::ImageError> {
        let mut limits = image::Limits::default();
        limits.max_image_width = Some(super::MAX_TEXTURE_SIDE);
        limits.max_image_height = Some(super::MAX_TEXTURE_SIDE);
        let mut reader = image::ImageReader::new(std::io::Cursor::new(bytes))
            .with_guessed_format()
            .map_err(image::ImageError::IoError)?;
        reader.limits(limits);
        let img = reader.decode()?.into_rgb8();
        let (width, height) = img.dimensions();
        Ok(Texture::from_srgb(
            width,
            height,
            img.pixels().map(|p| p.0).collect(),
        ))
    }

    /// Bilinear sample at `uv` (wrapping), texel centres at +0.5.
    #[inline]
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let (w, h) = (self.width as i64, self.height as i64);
        if w == 0 || h == 0 || !uv.is_finite() {
            return Vec3::ONE;
        }
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        // Floor without a library call (this is per pixel): truncate, then step down for
        // negative fractions.
        let floor = |v: f32| {
            let t = v as i64;
            t - i64::from((t as f32) > v)
        };
        let (fx, fy) = (floor(x), floor(y));
        let (tx, ty) = (x - fx as f32, y - fy as f32);
        // Wrap; coordinates are almost always within one period, so the division of
        // `rem_euclid` is only paid for tiling UVs.
        let wrap = |v: i64, n: i64| {
            if (0..n).contains(&v) {
                v
            } else if (-n..0).contains(&v) {
                v + n
            } else {
                v.rem_euclid(n)
            }
        };
        let (x0, y0) = (wrap(fx, w), wrap(fy, h));
        let x1 = if x0 + 1 == w { 0 } else { x0 + 1 };
        let y1 = if y0 + 1 == h { 0 } else { y0 + 1 };
        let at = |x: i64, y: i64| {
            let [r, g, b] = self
                .texels
                .get((y * w + x) as usize)
                .copied()
                .unwrap_or([255; 3]);
            Vec3::new(
                self.linear[r as usize],
                self.linear[g as usize],
                self.linear[b as usize],
            )
        };
        let top = at(x0, y0).lerp(at(x1, y0), tx);
        let bottom = at(x0, y1).lerp(at(x1, y1), tx);
        top.lerp(bottom, ty)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bilinear_sampling_interpolates_and_wraps() {
        let t = Texture::from_srgb(2, 1, vec![[0; 3], [255; 3]]);
        assert_eq!(t.sample(Vec2::new(0.25, 0.5)), Vec3::ZERO);
        assert_eq!(t.sample(Vec2::new(0.5, 0.5)), Vec3::splat(0.5));
        // Between the last texel and the first one, through the wrap.
        assert_eq!(t.sample(Vec2::new(1.0, 0.5)), Vec3::splat(0.5));
        // Far outside the unit square (tiling) and just below zero.
        assert_eq!(t.sample(Vec2::new(7.25, 0.5)), Vec3::ZERO);
        assert_eq!(t.sample(Vec2::new(-2.25, -3.5)), Vec3::splat(1.0));
        assert_eq!(t.sample(Vec2::new(0.0, 0.5)), Vec3::splat(0.5));
    }
}
