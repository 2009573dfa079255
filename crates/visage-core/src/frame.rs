//! The shaded image: linear RGB planes plus depth and triangle ids, and its PNG output.

use std::path::Path;

use glam::Vec3;

use crate::color::linear_to_srgb;
use crate::raster::{GRows, NO_TRIANGLE};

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
    /// Diffuse intensity `Id` (all lights, mean of the channels), before albedo; empty
    /// unless the shading recorded intensities (they cost memory bandwidth).
    pub diffuse: Vec<f32>,
    /// Specular intensity `Is` (all lights, mean of the channels), before the map;
    /// empty unless recorded.
    pub specular: Vec<f32>,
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
            diffuse: vec![0.0; n],
            specular: vec![0.0; n],
        }
    }

    /// Resizes to `width × height`, keeping the allocation, with or without the
    /// intensity planes; every band's [`FrameBand::prepare`] then sets its pixels.
    pub fn resize(&mut self, width: u32, height: u32, record_intensities: bool) {
        let n = width as usize * height as usize;
        self.width = width;
        self.height = height;
        for plane in [&mut self.r, &mut self.g, &mut self.b, &mut self.depth] {
            plane.resize(n, 0.0);
        }
        let intensities = if record_intensities { n } else { 0 };
        self.diffuse.resize(intensities, 0.0);
        self.specular.resize(intensities, 0.0);
        self.triangle.resize(n, NO_TRIANGLE);
    }

    /// Splits the frame into bands of `rows` rows, top first, for parallel writing.
    pub fn bands_mut(&mut self, rows: u32) -> Vec<FrameBand<'_>> {
        let chunk = ((self.width * rows.max(1)) as usize).max(1);
        let width = self.width;
        let bands = self.r.len().div_ceil(chunk);
        // Without recorded intensities every band gets empty intensity slices.
        let intensity_chunk = if self.diffuse.is_empty() {
            usize::MAX
        } else {
            chunk
        };
        let mut diffuse = self.diffuse.chunks_mut(intensity_chunk);
        let mut specular = self.specular.chunks_mut(intensity_chunk);
        self.r
            .chunks_mut(chunk)
            .zip(self.g.chunks_mut(chunk))
            .zip(self.b.chunks_mut(chunk))
            .zip(self.depth.chunks_mut(chunk))
            .zip(self.triangle.chunks_mut(chunk))
            .take(bands)
            .enumerate()
            .map(|(i, ((((r, g), b), depth), triangle))| FrameBand {
                y0: i as u32 * rows,
                width,
                r,
                g,
                b,
                depth,
                triangle,
                diffuse: diffuse.next().unwrap_or_default(),
                specular: specular.next().unwrap_or_default(),
            })
            .collect()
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

/// Rows of a [`Frame`] that one task writes.
pub struct FrameBand<'a> {
    /// First image row of the band.
    pub y0: u32,
    /// Row length in pixels.
    pub width: u32,
    /// Linear red.
    pub r: &'a mut [f32],
    /// Linear green.
    pub g: &'a mut [f32],
    /// Linear blue.
    pub b: &'a mut [f32],
    /// Depth.
    pub depth: &'a mut [f32],
    /// Visible triangle.
    pub triangle: &'a mut [u32],
    /// Diffuse intensity (empty unless recorded).
    pub diffuse: &'a mut [f32],
    /// Specular intensity (empty unless recorded).
    pub specular: &'a mut [f32],
}

impl FrameBand<'_> {
    /// Takes depth and triangle ids from the band's G-buffer rows and fills the band
    /// with the background (and zero intensities); shading then overwrites every
    /// covered pixel. Filling whole rows is cheaper than finding the gaps between
    /// triangles pixel by pixel.
    pub fn prepare(&mut self, rows: &GRows<'_>, background: Vec3) {
        self.depth.copy_from_slice(rows.depth);
        self.triangle.copy_from_slice(rows.triangle);
        self.r.fill(background.x);
        self.g.fill(background.y);
        self.b.fill(background.z);
        self.diffuse.fill(0.0);
        self.specular.fill(0.0);
    }
}
