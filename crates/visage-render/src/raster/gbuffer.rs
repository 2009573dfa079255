//! The G-buffer: per pixel what is visible there, so each pixel is shaded once.
//!
//! One plane per attribute (structure of arrays, so shading loops over rows
//! vectorise). Row 0 is the top of the image. The planes are declared once, below;
//! the macro derives the buffer, its mutable bands and its read-only row views.

/// Marks a pixel that no triangle covers.
pub const NO_TRIANGLE: u32 = u32::MAX;

macro_rules! gbuffer_planes {
    ($( $(#[$doc:meta])* $name:ident: $ty:ty = $init:expr ),* $(,)?) => {
        /// Per-pixel visible-surface data of a frame.
        #[derive(Clone, Debug, Default, PartialEq)]
        pub struct GBuffer {
            /// Width in pixels.
            pub width: u32,
            /// Height in pixels.
            pub height: u32,
            /// Depth, clip z / w in [0, 1]; infinity where uncovered.
            pub depth: Vec<f32>,
            $( $(#[$doc])* pub $name: Vec<$ty>, )*
            /// Per row, the covered columns lie in `[first, end)` (empty when first ≥ end).
            pub row_covered: Vec<[u32; 2]>,
            /// Per row, the number of triangle spans and of covered pixels.
            pub row_spans: Vec<[u32; 2]>,
            /// The albedo and specular scale (as bits) that fill those planes at every
            /// pixel, when the last frames' surface was uniform: they are not rewritten.
            uniform_surface: Option<[u32; 4]>,
        }

        /// A read-only band of rows of a [`GBuffer`]: what shading reads.
        #[derive(Clone, Copy, Debug)]
        pub struct GRows<'a> {
            /// First image row of the band.
            pub y0: u32,
            /// Number of rows.
            pub rows: u32,
            /// Row length in pixels.
            pub width: u32,
            /// Depth, clip z / w in [0, 1]; infinity where uncovered.
            pub depth: &'a [f32],
            $( $(#[$doc])* pub $name: &'a [$ty], )*
            /// Per row of the band, the covered columns lie in `[first, end)`.
            pub row_covered: &'a [[u32; 2]],
            /// Per row of the band, the number of triangle spans and of covered pixels.
            pub row_spans: &'a [[u32; 2]],
        }

        /// A mutable band of rows of a [`GBuffer`], filled by one rasteriser task.
        pub(crate) struct GBandMut<'a> {
            pub y0: u32,
            pub rows: u32,
            pub width: u32,
            pub depth: &'a mut [f32],
            $( pub $name: &'a mut [$ty], )*
            pub row_covered: &'a mut [[u32; 2]],
            pub row_spans: &'a mut [[u32; 2]],
        }

        /// One row of a [`GBandMut`] as the resolve pass fills it: every plane but depth.
        pub(crate) struct GRowMut<'a> {
            $( pub $name: &'a mut [$ty], )*
        }

        impl GBuffer {
            /// Resizes every plane to `width × height` pixels, keeping the allocation;
            /// contents are reset per band by [`GBandMut::clear`].
            pub(crate) fn resize(&mut self, width: u32, height: u32) {
                let n = width as usize * height as usize;
                if (width, height) != (self.width, self.height) {
                    // Old contents in a new shape: the next clear resets every column.
                    self.row_covered.clear();
                    self.row_covered.resize(height as usize, [0, width]);
                    self.uniform_surface = None;
                }
                self.width = width;
                self.height = height;
                self.depth.resize(n, f32::INFINITY);
                $( self.$name.resize(n, $init); )*
                self.row_covered.resize(height as usize, [0, 0]);
                self.row_spans.resize(height as usize, [0, 0]);
            }

            /// Splits the buffer into bands of `rows` rows that can be filled in parallel.
            pub(crate) fn bands_mut(&mut self, rows: u32) -> Vec<GBandMut<'_>> {
                let w = self.width as usize;
                let chunk = (w * rows as usize).max(1);
                let count = self.height.div_ceil(rows.max(1)) as usize;
                let mut depth = self.depth.chunks_mut(chunk);
                $( let mut $name = self.$name.chunks_mut(chunk); )*
                let mut row_covered = self.row_covered.chunks_mut(rows.max(1) as usize);
                let mut row_spans = self.row_spans.chunks_mut(rows.max(1) as usize);
                let mut bands = Vec::with_capacity(count);
                for band in 0..count {
                    let (
                        Some(depth),
                        $(Some($name),)*
                        Some(row_covered),
                        Some(row_spans),
                    ) = (
                        depth.next(),
                        $($name.next(),)*
                        row_covered.next(),
                        row_spans.next(),
                    ) else {
                        break;
                    };
                    let first = band as u32 * rows;
                    bands.push(GBandMut {
                        y0: first,
                        rows: rows.min(self.height - first),
                        width: self.width,
                        depth,
                        $( $name, )*
                        row_covered,
                        row_spans,
                    });
                }
                bands
            }

            /// Rows `y0 .. y0 + rows` (clamped to the image) as a read-only band.
            pub fn rows(&self, y0: u32, rows: u32) -> GRows<'_> {
                let y0 = y0.min(self.height);
                let rows = rows.min(self.height - y0);
                let w = self.width as usize;
                let range = y0 as usize * w..(y0 + rows) as usize * w;
                GRows {
                    y0,
                    rows,
                    width: self.width,
                    depth: &self.depth[range.clone()],
                    $( $name: &self.$name[range.clone()], )*
                    row_covered: &self.row_covered[y0 as usize..(y0 + rows) as usize],
                    row_spans: &self.row_spans[y0 as usize..(y0 + rows) as usize],
                }
            }
        }

        impl GBandMut<'_> {
            /// Row `row` of the band (relative to its first row), every plane but depth.
            #[inline]
            pub(crate) fn row_mut(&mut self, row: usize) -> GRowMut<'_> {
                let w = self.width as usize;
                GRowMut {
                    $( $name: &mut self.$name[row * w..(row + 1) * w], )*
                }
            }

            /// The band as a read-only view.
            pub(crate) fn rows(&self) -> GRows<'_> {
                GRows {
                    y0: self.y0,
                    rows: self.rows,
                    width: self.width,
                    depth: &self.depth[..],
                    $( $name: &self.$name[..], )*
                    row_covered: &self.row_covered[..],
                    row_spans: &self.row_spans[..],
                }
            }
        }
    };
}

gbuffer_planes! {
    /// Perspective-correct barycentric weight of corner 1.
    b1: f32 = 0.0,
    /// Perspective-correct barycentric weight of corner 2.
    b2: f32 = 0.0,
    /// Surface albedo (map × factor, or the material's), linear red.
    albedo_r: f32 = 0.0,
    /// Albedo, green.
    albedo_g: f32 = 0.0,
    /// Albedo, blue.
    albedo_b: f32 = 0.0,
    /// Specular-map scale of ks (1 without a map).
    spec: f32 = 0.0,
    /// Mesh triangle, or [`NO_TRIANGLE`].
    triangle: u32 = NO_TRIANGLE,
    /// Index into the frame's triangle setups (for evaluating attributes between pixels).
    setup: u32 = NO_TRIANGLE,
    /// Region label of the triangle.
    region: u8 = 0,
    /// True where the visible triangle faces the camera (where runs of a connected
    /// surface must stop at a fold; see [`super::RunKind::Surface`]).
    front: bool = false,
}

impl GBuffer {
    /// Makes the albedo and specular planes hold `surface` (albedo, specular scale) at
    /// every pixel, or marks them as written per pixel (`None`). A uniform surface is
    /// filled once and then left alone frame after frame: a quarter of what the resolve
    /// pass would write per pixel.
    pub(crate) fn set_uniform_surface(&mut self, surface: Option<(glam::Vec3, f32)>) {
        use rayon::prelude::*;
        let bits = surface.map(|(a, s)| [a.x, a.y, a.z, s].map(f32::to_bits));
        if bits == self.uniform_surface {
            return;
        }
        if let Some((albedo, spec)) = surface {
            const CHUNK: usize = 1 << 16;
            for (plane, value) in [
                (&mut self.albedo_r, albedo.x),
                (&mut self.albedo_g, albedo.y),
                (&mut self.albedo_b, albedo.z),
                (&mut self.spec, spec),
            ] {
                plane.par_chunks_mut(CHUNK).for_each(|c| c.fill(value));
            }
        }
        self.uniform_surface = bits;
    }

    /// The planes of row `y` that runs follow.
    pub fn row_ids(&self, y: u32) -> super::RowIds<'_> {
        let w = self.width as usize;
        let row = y as usize * w..(y as usize + 1) * w;
        super::RowIds {
            triangle: &self.triangle[row.clone()],
            front: &self.front[row.clone()],
            depth: &self.depth[row],
        }
    }

    /// Number of pixels a triangle covers (from the per-row counts of the resolve
    /// pass, so no scan of the image).
    pub fn covered_px(&self) -> usize {
        self.row_spans.iter().map(|r| r[1] as usize).sum()
    }
}

impl GBandMut<'_> {
    /// Marks every pixel of the band uncovered. Only the columns that the last frame
    /// covered (its `row_covered`, or every column after a resize) are reset: the depth
    /// and resolve passes write no others, so the rest still holds its uncovered values.
    pub(crate) fn clear(&mut self) {
        let w = self.width as usize;
        for (r, &[first, end]) in self.row_covered.iter().enumerate() {
            if first < end {
                let cols = r * w + first as usize..r * w + end as usize;
                self.depth[cols.clone()].fill(f32::INFINITY);
                self.triangle[cols.clone()].fill(NO_TRIANGLE);
                self.setup[cols].fill(NO_TRIANGLE);
            }
        }
        self.row_covered.fill([self.width, 0]);
        self.row_spans.fill([0, 0]);
    }
}

impl<'a> GRows<'a> {
    /// The planes that runs follow over G-buffer index range `range`.
    pub fn row_ids(&self, range: std::ops::Range<usize>) -> super::RowIds<'a> {
        super::RowIds {
            triangle: &self.triangle[range.clone()],
            front: &self.front[range.clone()],
            depth: &self.depth[range],
        }
    }

    /// Index range of the covered extent of row `row` (relative to the band) in the
    /// band's planes: every covered pixel of the row lies inside it.
    pub fn covered_range(&self, row: u32) -> std::ops::Range<usize> {
        let base = row as usize * self.width as usize;
        let [first, end] = self.row_covered[row as usize];
        base + first as usize..base + end.max(first) as usize
    }
}
