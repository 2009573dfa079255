//! The shaded image: linear RGB planes plus triangle ids, and its PNG output.

use std::path::Path;

use glam::Vec3;

use crate::raster::{GRows, NO_TRIANGLE};
use visage_mesh::color::{Srgb8Table, linear_to_srgb};

/// A rendered frame. Row 0 is the top; pixel centres are at +0.5.
///
/// Rendering into a frame again rewrites only the pixels that its last render covered
/// and those the new one covers (the rest still hold the background); planes changed
/// by hand outside those are not restored.
#[derive(Clone, Debug)]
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
    /// Visible mesh triangle, or `NO_TRIANGLE`.
    pub triangle: Vec<u32>,
    /// Diffuse intensity `Id` (all lights, mean of the channels), before albedo; empty
    /// unless the shading recorded intensities (they cost memory bandwidth).
    pub diffuse: Vec<f32>,
    /// Specular intensity `Is` (all lights, mean of the channels), before the map;
    /// empty unless recorded.
    pub specular: Vec<f32>,
    /// Per row, the columns `[first, end)` outside which the frame holds the background
    /// (no triangle, zero intensities): what the next prepare resets.
    row_dirty: Vec<[u32; 2]>,
    /// The background (as bits) that the frame's uncovered pixels hold.
    background: [u32; 3],
}

impl PartialEq for Frame {
    /// Frames are equal when their pictures and planes are (whatever they last covered).
    fn eq(&self, other: &Frame) -> bool {
        (self.width, self.height) == (other.width, other.height)
            && self.r == other.r
            && self.g == other.g
            && self.b == other.b
            && self.triangle == other.triangle
            && self.diffuse == other.diffuse
            && self.specular == other.specular
    }
}

/// A colour as bits, to tell exactly whether a frame holds it.
fn colour_bits(c: Vec3) -> [u32; 3] {
    [c.x, c.y, c.z].map(f32::to_bits)
}

/// A frame's planes, filled in row order elsewhere (a GPU renderer's read-back, strip
/// by strip): [`Frame::from_planes`] makes the frame without first filling it with the
/// background, which costs a 1024² frame 3–10 ms of page faults.
#[derive(Clone, Debug, Default)]
pub struct FramePlanes {
    /// Linear red, row-major.
    pub r: Vec<f32>,
    /// Linear green.
    pub g: Vec<f32>,
    /// Linear blue.
    pub b: Vec<f32>,
    /// Visible mesh triangle, or `NO_TRIANGLE`.
    pub triangle: Vec<u32>,
    /// Mean diffuse intensity, or empty.
    pub diffuse: Vec<f32>,
    /// Mean specular intensity, or empty.
    pub specular: Vec<f32>,
}

impl FramePlanes {
    /// Empty planes with room for `pixels`, the intensities' too with `intensities`.
    pub fn with_capacity(pixels: usize, intensities: bool) -> FramePlanes {
        let room = if intensities { pixels } else { 0 };
        FramePlanes {
            r: Vec::with_capacity(pixels),
            g: Vec::with_capacity(pixels),
            b: Vec::with_capacity(pixels),
            triangle: Vec::with_capacity(pixels),
            diffuse: Vec::with_capacity(room),
            specular: Vec::with_capacity(room),
        }
    }
}

impl Frame {
    /// The `width × height` frame of `planes`, whose uncovered pixels hold
    /// `background`. Every row counts as covered for the next render into it.
    ///
    /// # Panics
    /// Where a colour or triangle plane is not `width × height` long, or an intensity
    /// plane is neither that nor empty (planes the caller filled wrongly).
    pub fn from_planes(width: u32, height: u32, background: Vec3, planes: FramePlanes) -> Frame {
        let n = width as usize * height as usize;
        let FramePlanes {
            r,
            g,
            b,
            triangle,
            diffuse,
            specular,
        } = planes;
        assert!(
            [r.len(), g.len(), b.len(), triangle.len()] == [n; 4],
            "a frame's colour and triangle planes are {width} × {height} long"
        );
        assert!(
            [diffuse.len(), specular.len()] == [n; 2] || diffuse.is_empty() && specular.is_empty(),
            "a frame's intensity planes are {width} × {height} long or empty"
        );
        Frame {
            width,
            height,
            r,
            g,
            b,
            triangle,
            diffuse,
            specular,
            row_dirty: vec![[0, width]; height as usize],
            background: colour_bits(background),
        }
    }

    /// A frame filled with the background colour.
    pub fn new(width: u32, height: u32, background: Vec3) -> Frame {
        let n = width as usize * height as usize;
        Frame {
            width,
            height,
            r: vec![background.x; n],
            g: vec![background.y; n],
            b: vec![background.z; n],
            triangle: vec![NO_TRIANGLE; n],
            diffuse: vec![0.0; n],
            specular: vec![0.0; n],
            row_dirty: vec![[width, 0]; height as usize],
            background: colour_bits(background),
        }
    }

    /// Resizes to `width × height`, keeping the allocation, with or without the
    /// intensity planes; every band's [`FrameBand::prepare`] then sets its pixels.
    pub fn resize(&mut self, width: u32, height: u32, record_intensities: bool) {
        let n = width as usize * height as usize;
        if (width, height) != (self.width, self.height) {
            // Old pixels in a new shape: every column must be set.
            self.row_dirty.clear();
            self.row_dirty.resize(height as usize, [0, width]);
        }
        self.width = width;
        self.height = height;
        for plane in [&mut self.r, &mut self.g, &mut self.b] {
            plane.resize(n, 0.0);
        }
        let intensities = if record_intensities { n } else { 0 };
        self.diffuse.resize(intensities, 0.0);
        self.specular.resize(intensities, 0.0);
        self.triangle.resize(n, NO_TRIANGLE);
    }

    /// Splits the frame into bands of `rows` rows, top first, for parallel writing,
    /// each to be [prepared](FrameBand::prepare) with `background`.
    pub fn bands_mut(&mut self, rows: u32, background: Vec3) -> Vec<FrameBand<'_>> {
        let background = colour_bits(background);
        let whole_rows = background != self.background;
        self.background = background;
        let mut row_dirty = self.row_dirty.chunks_mut(rows.max(1) as usize);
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
            .zip(self.triangle.chunks_mut(chunk))
            .take(bands)
            .enumerate()
            .map(|(i, (((r, g), b), triangle))| FrameBand {
                y0: i as u32 * rows,
                width,
                r,
                g,
                b,
                triangle,
                diffuse: diffuse.next().unwrap_or_default(),
                specular: specular.next().unwrap_or_default(),
                row_dirty: row_dirty.next().unwrap_or_default(),
                whole_rows,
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
        use rayon::prelude::*;
        let mut img = image::RgbImage::new(self.width, self.height);
        let codes = Srgb8Table::get();
        let w = self.width as usize;
        // By rows in parallel: at 1024² the encoding was 6 ms of the app's frame.
        img.par_chunks_mut(3 * w.max(1))
            .enumerate()
            .for_each(|(y, row)| {
                // Runs of one colour (the background, most of a frame) are encoded
                // once: the last pixel's codes are kept with its bits.
                let mut last: Option<([u32; 3], [u8; 3])> = None;
                for (x, p) in row.chunks_exact_mut(3).enumerate() {
                    let i = y * w + x;
                    let bits = [self.r[i], self.g[i], self.b[i]].map(f32::to_bits);
                    let rgb = match last {
                        Some((b, rgb)) if b == bits => rgb,
                        _ => {
                            let rgb = [
                                codes.code(self.r[i]),
                                codes.code(self.g[i]),
                                codes.code(self.b[i]),
                            ];
                            last = Some((bits, rgb));
                            rgb
                        }
                    };
                    p.copy_from_slice(&rgb);
                }
            });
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

/// Pixels per block of [`FrameBand::prepare`]'s background fill.
const BACKGROUND_BLOCK: usize = 8;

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
    /// Visible triangle.
    pub triangle: &'a mut [u32],
    /// Diffuse intensity (empty unless recorded).
    pub diffuse: &'a mut [f32],
    /// Specular intensity (empty unless recorded).
    pub specular: &'a mut [f32],
    /// Per row, the columns outside which the band holds the background.
    row_dirty: &'a mut [[u32; 2]],
    /// The background changed: every column is set.
    whole_rows: bool,
}

impl FrameBand<'_> {
    /// Takes the triangle ids from the band's G-buffer rows and gives the band's
    /// uncovered pixels the background (and zero intensities); shading then writes
    /// every covered pixel. Per row only the columns that the last frame or this one
    /// covers are set, the colour in whole blocks of [`BACKGROUND_BLOCK`] pixels that
    /// hold an uncovered one (cheaper than finding the gaps pixel by pixel); the
    /// others already hold the background.
    pub fn prepare(&mut self, rows: &GRows<'_>, background: Vec3) {
        let w = self.width as usize;
        let recorded = !self.diffuse.is_empty();
        for (r, dirty) in self.row_dirty.iter_mut().enumerate() {
            let covered = rows.row_covered.get(r).copied().unwrap_or([self.width, 0]);
            let [first, end] = if self.whole_rows {
                [0, self.width]
            } else {
                // The hull of the two extents (an empty one is [width, 0]).
                [dirty[0].min(covered[0]), dirty[1].max(covered[1])]
            };
            *dirty = covered;
            if first >= end {
                continue;
            }
            let cols = r * w + first as usize..r * w + (end as usize).min(w);
            let triangle = &rows.triangle[cols.clone()];
            self.triangle[cols.clone()].copy_from_slice(triangle);
            // The colour only in blocks with an uncovered pixel: shading writes the rest.
            let (red, green, blue) = (
                &mut self.r[cols.clone()],
                &mut self.g[cols.clone()],
                &mut self.b[cols.clone()],
            );
            for (k, ids) in triangle.chunks(BACKGROUND_BLOCK).enumerate() {
                if ids.iter().fold(false, |any, &t| any | (t == NO_TRIANGLE)) {
                    let at = k * BACKGROUND_BLOCK..k * BACKGROUND_BLOCK + ids.len();
                    red[at.clone()].fill(background.x);
                    green[at.clone()].fill(background.y);
                    blue[at].fill(background.z);
                }
            }
            if recorded {
                self.diffuse[cols.clone()].fill(0.0);
                self.specular[cols].fill(0.0);
            }
        }
    }
}
