use glam::{Vec2, Vec3};

use crate::color::srgb_to_linear;

/// An RGB texture in linear light, sampled bilinearly with wrap-around.
#[derive(Clone, Debug, PartialEq)]
pub struct Texture {
    /// Width in texels.
    pub width: u32,
    /// Height in texels.
    pub height: u32,
    /// Row-major texels, row 0 at v = 0.
    pub texels: Vec<Vec3>,
}

impl Texture {
    /// Decodes a PNG or JPEG whose values are sRGB-encoded.
    pub fn decode_srgb(bytes: &[u8]) -> Result<Texture, image::ImageError> {
        let img = image::load_from_memory(bytes)?.into_rgb8();
        let (width, height) = img.dimensions();
        let lut: Vec<f32> = (0..=255u8)
            .map(|v| srgb_to_linear(f32::from(v) / 255.0))
            .collect();
        let texels = img
            .pixels()
            .map(|p| Vec3::new(lut[p[0] as usize], lut[p[1] as usize], lut[p[2] as usize]))
            .collect();
        Ok(Texture {
            width,
            height,
            texels,
        })
    }

    /// Bilinear sample at `uv` (wrapping), texel centres at +0.5.
    pub fn sample(&self, uv: Vec2) -> Vec3 {
        let w = self.width as i64;
        let h = self.height as i64;
        if w == 0 || h == 0 || !uv.is_finite() {
            return Vec3::ONE;
        }
        let x = uv.x * self.width as f32 - 0.5;
        let y = uv.y * self.height as f32 - 0.5;
        let (fx, fy) = (x.floor(), y.floor());
        let (tx, ty) = (x - fx, y - fy);
        let x0 = (fx as i64).rem_euclid(w);
        let y0 = (fy as i64).rem_euclid(h);
        let x1 = (x0 + 1) % w;
        let y1 = (y0 + 1) % h;
        let at = |x: i64, y: i64| self.texels[(y * w + x) as usize];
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
        let t = Texture {
            width: 2,
            height: 1,
            texels: vec![Vec3::ZERO, Vec3::ONE],
        };
        assert_eq!(t.sample(Vec2::new(0.25, 0.5)), Vec3::ZERO);
        assert_eq!(t.sample(Vec2::new(0.5, 0.5)), Vec3::splat(0.5));
        // Between the last texel and the first one, through the wrap.
        assert_eq!(t.sample(Vec2::new(1.0, 0.5)), Vec3::splat(0.5));
    }
}
