//! The shaded image: linear RGB planes plus depth and triangle ids, and its PNG output.

use std::path::Path;

use glam::Vec3;

use crate::color::linear_to_srgb;
use crate::raster::{GBuffer, NO_TRIANGLE};

/// A rendered frame. Row 0 is the top; pixel centres are at +0.5.
#[derive(Clone, Debug, PartialEq)]
pub struct Frame {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Linear red, row-major.
    pub r: Vec<f32>,
    /// Linear green.
    pub g: Vec<f32>,
    /// Linear blue.
    pub b: Vec<f32>,
    /// Depth (clip z / w), infinity where uncovered.
    pub depth: Vec<f32>,
    /// Visible mesh triangle, or `NO_TRIANGLE`.
    pub triangle: Vec<u32>,
}

impl Frame {
    /// A frame filled with the background colour.
    pub fn new(width: u32, height: u32, background: Vec3) -> Frame {
        let n = width as usize * height as usize;
        Frame {
            width,
            height,
            r: vec![background.x; n],
            g: vec![background.y; n],
            b: vec![background.z; n],
            depth: vec![f32::INFINITY; n],
            triangle: vec![NO_TRIANGLE; n],
        }
    }

    /// Makes this frame match a raster, reusing its memory: size, depth and triangle
    /// ids from the G-buffer, every pixel the background until shading covers it.
    pub fn prepare(&mut self, gbuffer: &GBuffer, background: Vec3) {
        self.width = gbuffer.width;
        self.height = gbuffer.height;
        for (plane, value) in [
            (&mut self.r, background.x),
            (&mut self.g, background.y),
            (&mut self.b, background.z),
        ] {
            plane.clear();
            plane.resize(gbuffer.depth.len(), value);
        }
        self.depth.clone_from(&gbuffer.depth);
        self.triangle.clone_from(&gbuffer.triangle);
    }

    /// True where a triangle covers pixel `i`.
    pub fn covered(&self, i: usize) -> bool {
        self.triangle[i] != NO_TRIANGLE
    }

    /// Number of covered pixels.
    pub fn covered_px(&self) -> usize {
        self.triangle.iter().filter(|&&t| t != NO_TRIANGLE).count()
    }

    /// Linear RGB of pixel `(x, y)`.
    pub fn rgb(&self, x: u32, y: u32) -> Vec3 {
        let i = (y * self.width + x) as usize;
        Vec3::new(self.r[i], self.g[i], self.b[i])
    }

    /// The frame as 8-bit sRGB.
    pub fn to_srgb8(&self) -> image::RgbImage {
        let mut img = image::RgbImage::new(self.width, self.height);
        for (i, p) in img.pixels_mut().enumerate() {
            let q = |v: f32| (linear_to_srgb(v) * 255.0 + 0.5) as u8;
            p.0 = [q(self.r[i]), q(self.g[i]), q(self.b[i])];
        }
        img
    }

    /// The frame as 16-bit sRGB.
    pub fn to_srgb16(&self) -> image::ImageBuffer<image::Rgb<u16>, Vec<u16>> {
        let mut img = image::ImageBuffer::new(self.width, self.height);
        for (i, p) in img.pixels_mut().enumerate() {
            let q = |v: f32| (linear_to_srgb(v) * 65535.0 + 0.5) as u16;
            *p = image::Rgb([q(self.r[i]), q(self.g[i]), q(self.b[i])]);
        }
        img
    }

    /// Writes an sRGB PNG, 8-bit or (with `depth16`) 16-bit per channel.
    pub fn save_png(&self, path: &Path, depth16: bool) -> Result<(), image::ImageError> {
        if depth16 {
            self.to_srgb16()
                .save_with_format(path, image::ImageFormat::Png)
        } else {
            self.to_srgb8()
                .save_with_format(path, image::ImageFormat::Png)
        }
    }
}
