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

pub use gbuffer::{GBuffer, NO_TRIANGLE};
pub use runs::{Run, RunKind, row_runs};
pub use setup::{Plane, SUBPIXEL_BITS, TriangleSetup};

use crate::mesh::Mesh;
use crate::scene::Scene;

/// Rows per parallel band.
pub const BAND_ROWS: u32 = 8;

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

impl Raster {
    /// Rasterises the scene into this raster's buffers, reusing their memory.
    pub fn rasterize(&mut self, scene: &Scene, width: u32, height: u32) {
        self.setups = setup_triangles(scene, width, height);
        self.fill(scene, width, height);
    }

    fn fill(&mut self, scene: &Scene, width: u32, height: u32) {
        let setups = &self.setups;
        let band_count = height.div_ceil(BAND_ROWS) as usize;
        let mut bins: Vec<Vec<u32>> = vec![Vec::new(); band_count];
        for (i, s) in setups.iter().enumerate() {
            for band in (s.y_first as u32 / BAND_ROWS)..=(s.y_last as u32 / BAND_ROWS) {
                bins[band as usize].push(i as u32);
            }
        }
        let normal_from_model = Mat3::from_mat4(scene.world_from_model)
            .inverse()
            .transpose();
        let world_normals: Vec<Vec3> = scene
            .mesh
            .normals
            .par_iter()
            .map(|n| (normal_from_model * *n).normalize_or_zero())
            .collect();
        let triangle_region = triangle_regions(&scene.mesh, &scene.labels);
        let surface = SurfaceInputs {
            mesh: &scene.mesh,
            normals: &world_normals,
            regions: &triangle_region,
            albedo: scene.material.albedo,
            use_maps: scene.material.use_maps,
        };

        self.gbuffer.reset(width, height);
        self.gbuffer
            .bands_mut(BAND_ROWS)
            .into_par_iter()
            .zip(bins.par_iter())
            .for_each(|(mut band, bin)| {
                depth_pass(&mut band, bin, setups);
                resolve_pass(&mut band, setups, &surface);
            });
        self.world_normals = world_normals;
    }
}

/// Visibility: nearest triangle per pixel (first in triangle order on ties).
fn depth_pass(band: &mut gbuffer::GBand<'_>, bin: &[u32], setups: &[TriangleSetup]) {
    let w = band.width as usize;
    let y_end = band.y0 + band.rows;
    for &si in bin {
        let s = &setups[si as usize];
        let y_from = (s.y_first as u32).max(band.y0);
        let y_to = (s.y_last as u32 + 1).min(y_end);
        for y in y_from..y_to {
            let Some((x0, x1)) = s.span(y as i32, band.width) else {
                continue;
            };
            let row = (y - band.y0) as usize * w;
            let yc = y as f32 + 0.5;
            let row_depth = s.depth.origin_value + s.depth.dy * (yc - s.depth.oy);
            let depth = &mut band.depth[row + x0 as usize..=row + x1 as usize];
            let ids = &mut band.setup[row + x0 as usize..=row + x1 as usize];
            for (k, (d, id)) in depth.iter_mut().zip(ids.iter_mut()).enumerate() {
                let xc = (x0 as usize + k) as f32 + 0.5;
                let z = row_depth + s.depth.dx * (xc - s.depth.ox);
                if z < *d {
                    *d = z;
                    *id = si;
                }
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
    band: &mut gbuffer::GBand<'_>,
    setups: &[TriangleSetup],
    surface: &SurfaceInputs<'_>,
) {
    let w = band.width as usize;
    let mesh = surface.mesh;
    for i in 0..band.setup.len() {
        let si = band.setup[i];
        if si == NO_TRIANGLE {
            continue;
        }
        let s = &setups[si as usize];
        let t = s.triangle as usize;
        let xc = (i % w) as f32 + 0.5;
        let yc = (band.y0 as usize + i / w) as f32 + 0.5;
        let b = s.barycentrics(xc, yc);
        let [i0, i1, i2] = mesh.triangles[t].map(|v| v as usize);
        let n = surface.normals[i0] * b.x + surface.normals[i1] * b.y + surface.normals[i2] * b.z;
        band.nx[i] = n.x;
        band.ny[i] = n.y;
        band.nz[i] = n.z;
        band.b1[i] = b.y;
        band.b2[i] = b.z;
        band.triangle[i] = s.triangle;
        band.region[i] = surface.regions[t];
        let uv = mesh.corner_uvs.as_ref().map_or(Vec2::ZERO, |uvs| {
            let c = uvs[t];
            c[0] * b.x + c[1] * b.y + c[2] * b.z
        });
        band.u[i] = uv.x;
        band.v[i] = uv.y;
        let maps = &mesh.materials[mesh.triangle_material[t] as usize];
        let (albedo, spec) = if surface.use_maps {
            let albedo = maps
                .albedo
                .as_ref()
                .map_or(surface.albedo, |m| m.sample(uv))
                * maps.albedo_factor;
            (
                albedo,
                maps.specular.as_ref().map_or(1.0, |m| m.sample(uv).x),
            )
        } else {
            (surface.albedo, 1.0)
        };
        band.albedo_r[i] = albedo.x;
        band.albedo_g[i] = albedo.y;
        band.albedo_b[i] = albedo.z;
        band.spec[i] = spec;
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
