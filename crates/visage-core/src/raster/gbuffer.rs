//! The G-buffer: per pixel what is visible there, so each pixel is shaded once.

/// Marks a pixel that no triangle covers.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// Per-pixel visible-surface data, one plane per attribute (structure of arrays, so
/// shading loops over rows vectorise). Row 0 is the top of the image.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct GBuffer {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Interpolated, unnormalised world-space normal.
    pub nx: Vec<f32>,
    /// See `nx`.
    pub ny: Vec<f32>,
    /// See `nx`.
    pub nz: Vec<f32>,
    /// Texture coordinate u.
    pub u: Vec<f32>,
    /// Texture coordinate v.
    pub v: Vec<f32>,
    /// Depth, clip z / w in [0, 1]; infinity where uncovered.
    pub depth: Vec<f32>,
    /// Perspective-correct barycentric weight of corner 1.
    pub b1: Vec<f32>,
    /// Perspective-correct barycentric weight of corner 2.
    pub b2: Vec<f32>,
    /// Surface albedo (map × factor, or the material's), linear RGB.
    pub albedo_r: Vec<f32>,
    /// See `albedo_r`.
    pub albedo_g: Vec<f32>,
    /// See `albedo_r`.
    pub albedo_b: Vec<f32>,
    /// Specular-map scale of ks (1 without a map).
    pub spec: Vec<f32>,
    /// Mesh triangle, or [`NO_TRIANGLE`].
    pub triangle: Vec<u32>,
    /// Index into the frame's triangle setups (for evaluating attributes between pixels).
    pub setup: Vec<u32>,
    /// Region label of the triangle.
    pub region: Vec<u8>,
}

impl GBuffer {
    /// An empty buffer of the given size.
    pub fn new(width: u32, height: u32) -> GBuffer {
        let mut g = GBuffer::default();
        g.reset(width, height);
        g
    }

    /// Resizes to `width × height` and marks every pixel uncovered, reusing the
    /// allocation (fresh pages cost more than the rasterisation itself).
    pub fn reset(&mut self, width: u32, height: u32) {
        let n = width as usize * height as usize;
        self.width = width;
        self.height = height;
        for plane in [
            &mut self.nx,
            &mut self.ny,
            &mut self.nz,
            &mut self.u,
            &mut self.v,
            &mut self.b1,
            &mut self.b2,
            &mut self.albedo_r,
            &mut self.albedo_g,
            &mut self.albedo_b,
            &mut self.spec,
        ] {
            plane.resize(n, 0.0);
        }
        self.depth.clear();
        self.depth.resize(n, f32::INFINITY);
        self.triangle.clear();
        self.triangle.resize(n, NO_TRIANGLE);
        self.setup.clear();
        self.setup.resize(n, NO_TRIANGLE);
        self.region.resize(n, 0);
    }

    /// Number of pixels a triangle covers.
    pub fn covered_px(&self) -> usize {
        self.triangle.iter().filter(|&&t| t != NO_TRIANGLE).count()
    }

    /// Splits the buffer into bands of `rows` rows that can be filled in parallel.
    pub(crate) fn bands_mut(&mut self, rows: u32) -> Vec<GBand<'_>> {
        let w = self.width as usize;
        let chunk = w * rows as usize;
        let mut bands = Vec::new();
        let mut nx = self.nx.chunks_mut(chunk);
        let mut ny = self.ny.chunks_mut(chunk);
        let mut nz = self.nz.chunks_mut(chunk);
        let mut u = self.u.chunks_mut(chunk);
        let mut v = self.v.chunks_mut(chunk);
        let mut depth = self.depth.chunks_mut(chunk);
        let mut b1 = self.b1.chunks_mut(chunk);
        let mut b2 = self.b2.chunks_mut(chunk);
        let mut ar = self.albedo_r.chunks_mut(chunk);
        let mut ag = self.albedo_g.chunks_mut(chunk);
        let mut ab = self.albedo_b.chunks_mut(chunk);
        let mut spec = self.spec.chunks_mut(chunk);
        let mut triangle = self.triangle.chunks_mut(chunk);
        let mut setup = self.setup.chunks_mut(chunk);
        let mut region = self.region.chunks_mut(chunk);
        let mut y0 = 0;
        while let (Some(nx), Some(depth)) = (nx.next(), depth.next()) {
            let (Some(ny), Some(nz), Some(u), Some(v), Some(b1), Some(b2)) = (
                ny.next(),
                nz.next(),
                u.next(),
                v.next(),
                b1.next(),
                b2.next(),
            ) else {
                break;
            };
            let (
                Some(ar),
                Some(ag),
                Some(ab),
                Some(spec),
                Some(triangle),
                Some(setup),
                Some(region),
            ) = (
                ar.next(),
                ag.next(),
                ab.next(),
                spec.next(),
                triangle.next(),
                setup.next(),
                region.next(),
            )
            else {
                break;
            };
            let band_rows = (nx.len() / w.max(1)) as u32;
            bands.push(GBand {
                y0,
                rows: band_rows,
                width: self.width,
                nx,
                ny,
                nz,
                u,
                v,
                depth,
                b1,
                b2,
                albedo_r: ar,
                albedo_g: ag,
                albedo_b: ab,
                spec,
                triangle,
                setup,
                region,
            });
            y0 += band_rows;
        }
        bands
    }
}

/// A mutable band of rows of a [`GBuffer`].
pub(crate) struct GBand<'a> {
    pub y0: u32,
    pub rows: u32,
    pub width: u32,
    pub nx: &'a mut [f32],
    pub ny: &'a mut [f32],
    pub nz: &'a mut [f32],
    pub u: &'a mut [f32],
    pub v: &'a mut [f32],
    pub depth: &'a mut [f32],
    pub b1: &'a mut [f32],
    pub b2: &'a mut [f32],
    pub albedo_r: &'a mut [f32],
    pub albedo_g: &'a mut [f32],
    pub albedo_b: &'a mut [f32],
    pub spec: &'a mut [f32],
    pub triangle: &'a mut [u32],
    pub setup: &'a mut [u32],
    pub region: &'a mut [u8],
}
