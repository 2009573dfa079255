//! The software rasteriser: triangle setup, exact scanline spans, depth, and a
//! G-buffer of the visible surface, filled in parallel over bands of rows.
//!
//! Every band runs the same sequence of triangles over its own rows, so the result is
//! bitwise identical for any number of threads.

mod gbuffer;
mod runs;
mod setup;

use glam::{Mat3, Vec2, Vec3};
use rayon::prelude::*;

pub use gbuffer::{GBuffer, GRows, NO_TRIANGLE};
pub use runs::{Run, RunKind, mean_run_px, row_runs};
pub use setup::{Plane, SUBPIXEL_BITS, SpanWalker, TriangleSetup};

use crate::mesh::Mesh;
use crate::scene::Scene;

/// Rows per parallel band for an image `width` pixels wide: about 8k pixels, so a
/// band's G-buffer and frame rows stay in a core's L2 cache until it is shaded. Depends
/// only on the width, so the output is the same for any number of threads.
pub fn band_rows(width: u32) -> u32 {
    (8192 / width.max(1)).clamp(1, 16)
}

/// The rasterised frame: the G-buffer and the triangle setups its pixels refer to.
#[derive(Clone, Debug, Default)]
pub struct Raster {
    /// Visible-surface attributes per pixel.
    pub gbuffer: GBuffer,
    /// Triangle setups, indexed by `gbuffer.setup`.
    pub setups: Vec<TriangleSetup>,
    /// World-space unit vertex normals used for the frame.
    pub world_normals: Vec<Vec3>,
}

/// Sets up every triangle of the scene's mesh for an image of `width × height`, in
/// triangle order.
pub fn setup_triangles(scene: &Scene, width: u32, height: u32) -> Vec<TriangleSetup> {
    let clip = setup::to_clip(scene.clip_from_model(width, height), &scene.mesh.positions);
    const CHUNK: usize = 4096;
    let per_chunk: Vec<Vec<TriangleSetup>> = scene
        .mesh
        .triangles
        .par_chunks(CHUNK)
        .enumerate()
        .map(|(c, tris)| {
            let mut out = Vec::with_capacity(tris.len());
            for (i, t) in tris.iter().enumerate() {
                let corners = t.map(|v| clip[v as usize]);
                setup::setup_triangle(
                    (c * CHUNK + i) as u32,
                    corners,
                    width,
                    height,
                    scene.cull_backfaces,
                    &mut out,
                );
            }
            out
        })
        .collect();
    per_chunk.concat()
}

/// Rasterises the scene into a G-buffer of `width × height` pixels.
pub fn rasterize(scene: &Scene, width: u32, height: u32) -> Raster {
    let mut raster = Raster::default();
    raster.rasterize(scene, width, height);
    raster
}

/// A band of rows just rasterised, handed to the work that follows (shading) while
/// its G-buffer rows are still in cache.
pub struct BandDone<'a> {
    /// The band's G-buffer rows.
    pub rows: GRows<'a>,
    /// All triangle setups of the frame (`rows.setup` indexes them).
    pub setups: &'a [TriangleSetup],
    /// World-space unit vertex normals.
    pub world_normals: &'a [Vec3],
}

impl Raster {
    /// Rasterises the scene into this raster's buffers, reusing their memory.
    pub fn rasterize(&mut self, scene: &Scene, width: u32, height: u32) {
        let bands = height.div_ceil(band_rows(width)) as usize;
        self.rasterize_with(scene, width, height, vec![(); bands], |_| (), |_, _, ()| ());
    }

    /// Rasterises the scene, then runs `after` on each band as soon as it is done,
    /// in parallel, with the band's item of `per_band` (one per band of
    /// [`band_rows`] rows, top first) and a frame context that `context` makes from
    /// the world-space vertex normals. Returns `after`'s results in band order.
    pub fn rasterize_with<C: Sync, T: Send, R: Send>(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        per_band: Vec<T>,
        context: impl FnOnce(&[Vec3]) -> C,
        after: impl Fn(&C, &BandDone<'_>, T) -> R + Sync,
    ) -> Vec<R> {
        self.setups = setup_triangles(scene, width, height);
        let rows_per_band = band_rows(width);
        let band_count = height.div_ceil(rows_per_band) as usize;
        let mut bins: Vec<Vec<u32>> = vec![Vec::new(); band_count];
        for (i, s) in self.setups.iter().enumerate() {
            for band in (s.y_first as u32 / rows_per_band)..=(s.y_last as u32 / rows_per_band) {
                bins[band as usize].push(i as u32);
            }
        }
        let normal_from_model = Mat3::from_mat4(scene.world_from_model)
            .inverse()
            .transpose();
        self.world_normals.clear();
        self.world_normals.par_extend(
            scene
                .mesh
                .normals
                .par_iter()
                .map(|n| (normal_from_model * *n).normalize_or_zero()),
        );
        let ctx = context(&self.world_normals);
        let triangle_region = triangle_regions(&scene.mesh, &scene.labels);
        let surface = SurfaceInputs {
            mesh: &scene.mesh,
            normals: &self.world_normals,
            regions: &triangle_region,
            albedo: scene.material.albedo,
            use_maps: scene.material.use_maps,
        };
        let (setups, world_normals) = (&self.setups, &self.world_normals);
        self.gbuffer.resize(width, height);
        self.gbuffer
            .bands_mut(rows_per_band)
            .into_par_iter()
            .zip(bins.par_iter())
            .zip(per_band)
            .map(|((mut band, bin), item)| {
                band.clear();
                depth_pass(&mut band, bin, setups);
                resolve_pass(&mut band, setups, &surface);
                let done = BandDone {
                    rows: band.rows(),
                    setups,
                    world_normals,
                };
                after(&ctx, &done, item)
            })
            .collect()
    }
}

/// Visibility: nearest triangle per pixel (first in triangle order on ties).
fn depth_pass(band: &mut gbuffer::GBandMut<'_>, bin: &[u32], setups: &[TriangleSetup]) {
    let w = band.width as usize;
    let y_end = band.y0 + band.rows;
    for &si in bin {
        let s = &setups[si as usize];
        let y_from = (s.y_first as u32).max(band.y0);
        let y_to = (s.y_last as u32 + 1).min(y_end);
        let mut walker = SpanWalker::new(s, y_from as i32, band.width);
        for y in y_from..y_to {
            let Some((x0, x1)) = walker.next_span() else {
                continue;
            };
            let extent = &mut band.row_covered[(y - band.y0) as usize];
            *extent = [extent[0].min(x0), extent[1].max(x1 + 1)];
            let row = (y - band.y0) as usize * w;
            let yc = y as f32 + 0.5;
            let row_depth = s.depth.origin_value + s.depth.dy * (yc - s.depth.oy);
            let depth = &mut band.depth[row + x0 as usize..=row + x1 as usize];
            let ids = &mut band.setup[row + x0 as usize..=row + x1 as usize];
            let (dx, ox) = (s.depth.dx, s.depth.ox);
            // Branch-free, so the loop vectorises.
            for (k, (d, id)) in depth.iter_mut().zip(ids.iter_mut()).enumerate() {
                let xc = (x0 as usize + k) as f32 + 0.5;
                let z = row_depth + dx * (xc - ox);
                let closer = z < *d;
                *d = if closer { z } else { *d };
                *id = if closer { si } else { *id };
            }
        }
    }
}

struct SurfaceInputs<'a> {
    mesh: &'a Mesh,
    normals: &'a [Vec3],
    regions: &'a [u8],
    albedo: Vec3,
    use_maps: bool,
}

/// Attributes of the visible triangle at every covered pixel.
fn resolve_pass(
    band: &mut gbuffer::GBandMut<'_>,
    setups: &[TriangleSetup],
    surface: &SurfaceInputs<'_>,
) {
    let w = band.width as usize;
    let mesh = surface.mesh;
    for row in 0..band.rows as usize {
        let yc = (band.y0 as usize + row) as f32 + 0.5;
        let [first, end] = band.row_covered[row];
        let (mut x, end) = (first as usize, (end as usize).min(w));
        while x < end {
            let si = band.setup[row * w + x];
            if si == NO_TRIANGLE {
                x += 1;
                continue;
            }
            // A run of pixels from one setup: everything per triangle is hoisted.
            let start = x;
            while x < end && band.setup[row * w + x] == si {
                x += 1;
            }
            resolve_run(
                band,
                row * w,
                start..x,
                yc,
                &setups[si as usize],
                surface,
                mesh,
            );
            let spans = &mut band.row_spans[row];
            *spans = [spans[0] + 1, spans[1] + (x - start) as u32];
        }
    }
}

/// Fills pixels `xs` of one row (starting at `row_base` in the band) that all show the
/// same triangle setup.
fn resolve_run(
    band: &mut gbuffer::GBandMut<'_>,
    row_base: usize,
    xs: std::ops::Range<usize>,
    yc: f32,
    s: &TriangleSetup,
    surface: &SurfaceInputs<'_>,
    mesh: &Mesh,
) {
    let t = s.triangle as usize;
    let [n0, n1, n2] = mesh.triangles[t].map(|v| surface.normals[v as usize]);
    let corner_uvs = mesh.corner_uvs.as_ref().map(|uvs| uvs[t]);
    let region = surface.regions[t];
    let maps = &mesh.materials[mesh.triangle_material[t] as usize];
    let (albedo_map, specular_map) = if surface.use_maps {
        (maps.albedo.as_deref(), maps.specular.as_deref())
    } else {
        (None, None)
    };
    let constant_albedo = if surface.use_maps {
        surface.albedo * maps.albedo_factor
    } else {
        surface.albedo
    };
    // Planes evaluated relative to their origins, one row at a time.
    let row_value = |p: &Plane| p.origin_value + p.dy * (yc - p.oy) - p.dx * p.ox;
    let (w_row, b1_row, b2_row) = (
        row_value(&s.inv_w),
        row_value(&s.b1_over_w),
        row_value(&s.b2_over_w),
    );
    let (w_dx, b1_dx, b2_dx) = (s.inv_w.dx, s.b1_over_w.dx, s.b2_over_w.dx);
    let range = row_base + xs.start..row_base + xs.end;
    let n = xs.len();
    let (nx, ny, nz) = (
        &mut band.nx[range.clone()],
        &mut band.ny[range.clone()],
        &mut band.nz[range.clone()],
    );
    let (b1s, b2s) = (&mut band.b1[range.clone()], &mut band.b2[range.clone()]);
    let (us, vs) = (&mut band.u[range.clone()], &mut band.v[range.clone()]);
    let (nx, ny, nz, b1s, b2s, us, vs) = (
        &mut nx[..n],
        &mut ny[..n],
        &mut nz[..n],
        &mut b1s[..n],
        &mut b2s[..n],
        &mut us[..n],
        &mut vs[..n],
    );
    let [uv0, uv1, uv2] = corner_uvs.unwrap_or([Vec2::ZERO; 3]);
    for k in 0..n {
        let xc = (xs.start + k) as f32 + 0.5;
        let w = 1.0 / (w_row + w_dx * xc);
        let b1 = (b1_row + b1_dx * xc) * w;
        let b2 = (b2_row + b2_dx * xc) * w;
        let b0 = 1.0 - b1 - b2;
        nx[k] = n0.x * b0 + n1.x * b1 + n2.x * b2;
        ny[k] = n0.y * b0 + n1.y * b1 + n2.y * b2;
        nz[k] = n0.z * b0 + n1.z * b1 + n2.z * b2;
        b1s[k] = b1;
        b2s[k] = b2;
        us[k] = uv0.x * b0 + uv1.x * b1 + uv2.x * b2;
        vs[k] = uv0.y * b0 + uv1.y * b1 + uv2.y * b2;
    }
    band.triangle[range.clone()].fill(s.triangle);
    band.region[range.clone()].fill(region);
    let (ar, ag, ab) = (
        &mut band.albedo_r[range.clone()],
        &mut band.albedo_g[range.clone()],
        &mut band.albedo_b[range.clone()],
    );
    match albedo_map {
        None => {
            ar.fill(constant_albedo.x);
            ag.fill(constant_albedo.y);
            ab.fill(constant_albedo.z);
        }
        Some(map) => {
            for k in 0..n {
                let albedo = map.sample(Vec2::new(us[k], vs[k])) * maps.albedo_factor;
                (ar[k], ag[k], ab[k]) = (albedo.x, albedo.y, albedo.z);
            }
        }
    }
    let spec = &mut band.spec[range];
    match specular_map {
        None => spec.fill(1.0),
        Some(map) => {
            for k in 0..n {
                spec[k] = map.sample(Vec2::new(us[k], vs[k])).x;
            }
        }
    }
}

/// The region of each triangle: the majority label of its vertices (the first vertex's
/// label when all three differ).
pub fn triangle_regions(mesh: &Mesh, labels: &[u8]) -> Vec<u8> {
    let label = |v: u32| labels.get(v as usize).copied().unwrap_or(0);
    mesh.triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(label);
            if b == c { b } else { a }
        })
        .collect()
}
