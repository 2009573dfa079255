//! The software rasteriser: triangle setup, exact scanline spans, depth, and a
//! G-buffer of the visible surface, filled in parallel over bands of rows.
//!
//! Every band runs the same sequence of triangles over its own rows, so the result is
//! bitwise identical for any number of threads.

mod gbuffer;
mod runs;
mod setup;

use std::sync::{Arc, Weak};

use glam::{Mat4, Vec2, Vec3};
use rayon::prelude::*;

pub use gbuffer::{GBuffer, GRows, NO_TRIANGLE};
pub use runs::{RowIds, Run, RunKind, mean_run_px, row_runs};
pub use setup::{SUBPIXEL_BITS, TriangleSetup};

use crate::scene::{Material, Scene};
use setup::{ScreenVertices, SetupInputs, SpanWalker};
use visage_mesh::Mesh;

/// Rows per parallel band for an image `width` pixels wide: about 8k pixels, so a
/// band's G-buffer and frame rows stay in a core's L2 cache until it is shaded. Depends
/// only on the width, so the output is the same for any number of threads.
pub fn band_rows(width: u32) -> u32 {
    (8192 / width.max(1)).clamp(1, 16)
}

/// Mesh triangles per setup chunk: chunks are set up and binned in parallel and never
/// concatenated; a setup's id is its chunk and its place in it (see [`Setups`]).
const CHUNK_TRIANGLES: usize = 4096;
/// Bits of a setup id that index within its chunk (a chunk's 4096 triangles clip into
/// at most 6 setups each, fewer than 2¹⁶).
const CHUNK_BITS: u32 = 16;

/// The rasterised frame: the G-buffer and the triangle setups its pixels refer to.
#[derive(Clone, Debug, Default)]
pub struct Raster {
    /// Visible-surface attributes per pixel.
    pub gbuffer: GBuffer,
    /// Triangle setups, by the ids in `gbuffer.setup`.
    pub setups: Setups,
    /// World-space unit vertex normals used for the frame.
    pub world_normals: Vec<Vec3>,
    /// The mesh's vertices transformed for the frame (kept for their memory).
    vertices: ScreenVertices,
    /// The mesh and transform `world_normals` were computed for: while both are the
    /// same the normals are reused (a live `Weak` keeps the mesh's address from being
    /// reused, and a mesh cannot change in place while it is held).
    normals_of: (Weak<Mesh>, Mat4),
}

/// The triangle setups of a frame, in chunks of [`CHUNK_TRIANGLES`] mesh triangles,
/// each with its setups binned by band of rows.
#[derive(Clone, Debug, Default)]
pub struct Setups {
    chunks: Vec<SetupChunk>,
}

#[derive(Clone, Debug, Default)]
struct SetupChunk {
    /// Setups of the chunk's triangles, in triangle order.
    setups: Vec<TriangleSetup>,
    /// Band `b`'s setups are `entries[band_start[b] .. band_start[b + 1]]`.
    band_start: Vec<u32>,
    /// Indices into `setups`, grouped by band, in triangle order within a band.
    entries: Vec<u16>,
}

impl Setups {
    /// The setup with id `id` (a value of [`GBuffer::setup`]), if there is one.
    pub fn get(&self, id: u32) -> Option<&TriangleSetup> {
        self.chunks
            .get((id >> CHUNK_BITS) as usize)?
            .setups
            .get((id & ((1 << CHUNK_BITS) - 1)) as usize)
    }

    /// Number of setups.
    pub fn len(&self) -> usize {
        self.chunks.iter().map(|c| c.setups.len()).sum()
    }

    /// True when no triangle was set up.
    pub fn is_empty(&self) -> bool {
        self.chunks.iter().all(|c| c.setups.is_empty())
    }

    /// Every setup in triangle order.
    pub fn iter(&self) -> impl Iterator<Item = &TriangleSetup> {
        self.chunks.iter().flat_map(|c| &c.setups)
    }

    /// Sets up every triangle of `scene`, chunk by chunk in parallel, and bins each
    /// chunk's setups into bands of `rows_per_band` rows.
    fn build(
        &mut self,
        input: &SetupInputs<'_>,
        triangles: &[[u32; 3]],
        rows_per_band: u32,
        bands: usize,
    ) {
        // The band of each row, looked up rather than divided twice per setup.
        let band_of_row: Vec<u32> = (0..input.height).map(|y| y / rows_per_band).collect();
        self.chunks
            .resize_with(triangles.len().div_ceil(CHUNK_TRIANGLES), Default::default);
        self.chunks
            .par_iter_mut()
            .zip(triangles.par_chunks(CHUNK_TRIANGLES))
            .enumerate()
            .for_each(|(c, (chunk, tris))| {
                chunk.setups.clear();
                let first = (c * CHUNK_TRIANGLES) as u32;
                setup::setup_triangles_into(input, first, tris, &mut chunk.setups);
                chunk.bin(&band_of_row, bands);
            });
    }
}

impl SetupChunk {
    /// Groups the setups by band (a setup appears in every band its rows touch),
    /// keeping triangle order within each band: a counting sort.
    fn bin(&mut self, band_of_row: &[u32], bands: usize) {
        let band_of = |y: i32| band_of_row[y as usize] as usize;
        self.band_start.clear();
        self.band_start.resize(bands + 1, 0);
        for s in &self.setups {
            for b in band_of(s.y_first)..=band_of(s.y_last) {
                self.band_start[b + 1] += 1;
            }
        }
        for b in 0..bands {
            self.band_start[b + 1] += self.band_start[b];
        }
        self.entries.resize(self.band_start[bands] as usize, 0);
        // Fill each band from its start, moving the starts up; then shift them back.
        for (i, s) in self.setups.iter().enumerate() {
            for b in band_of(s.y_first)..=band_of(s.y_last) {
                self.entries[self.band_start[b] as usize] = i as u16;
                self.band_start[b] += 1;
            }
        }
        self.band_start.copy_within(0..bands, 1);
        self.band_start[0] = 0;
    }
}

/// Sets up every triangle of the scene's mesh for an image of `width × height`, in
/// triangle order.
pub fn setup_triangles(scene: &Scene, width: u32, height: u32) -> Vec<TriangleSetup> {
    let mut raster = Raster::default();
    let input = raster.setup_inputs(scene, width, height);
    let mut setups = Setups::default();
    setups.build(&input, &scene.mesh.triangles, height.max(1), 1);
    setups.iter().cloned().collect()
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
    /// All triangle setups of the frame (`rows.setup` holds their ids).
    pub setups: &'a Setups,
    /// World-space unit vertex normals.
    pub world_normals: &'a [Vec3],
    /// The mesh's triangles (vertex indices), which the setups' triangle ids index.
    pub triangles: &'a [[u32; 3]],
}

impl BandDone<'_> {
    /// The interpolated, unnormalised world-space normal at band index `i`: the
    /// visible triangle's vertex normals blended by the pixel's perspective-correct
    /// barycentrics; zero where nothing is covered. Evaluated where shading needs it
    /// rather than stored per pixel (three planes fewer to write and read back).
    #[inline]
    pub fn normal(&self, i: usize) -> Vec3 {
        let corners = self.triangle_normals(self.rows.triangle[i]);
        blend_normals(corners, self.rows.b1[i], self.rows.b2[i])
    }

    /// [`normal`](Self::normal) at band indices `i` and `i + 1`, which show the same
    /// triangle: its vertex normals looked up once.
    #[inline]
    pub(crate) fn normal_pair(&self, i: usize) -> (Vec3, Vec3) {
        let corners = self.triangle_normals(self.rows.triangle[i]);
        let (b1, b2) = (self.rows.b1, self.rows.b2);
        (
            blend_normals(corners, b1[i], b2[i]),
            blend_normals(corners, b1[i + 1], b2[i + 1]),
        )
    }

    /// [`normal`](Self::normal) of every band index in `range`, into the x, y and z
    /// slices (each at least `range.len()` long), a block of [`LANES`] pixels at a
    /// time: one lookup of the vertex normals for a block of one triangle, else one
    /// per pixel (no search for run ends, whose lengths no branch predicts).
    #[inline(always)]
    pub(crate) fn normals_into(&self, range: std::ops::Range<usize>, out: [&mut [f32]; 3]) {
        let [nx, ny, nz] = out;
        let len = range.len();
        // The barycentrics of every setup clipped from a triangle are relative to its
        // corners, so the triangle ids say which normals to blend.
        let (ids, b1, b2) = (
            &self.rows.triangle[range.clone()],
            &self.rows.b1[range.clone()],
            &self.rows.b2[range],
        );
        let (nx, ny, nz) = (&mut nx[..len], &mut ny[..len], &mut nz[..len]);
        let mut i = 0;
        while let (Some(t), Some(w1), Some(w2), Some(ox), Some(oy), Some(oz)) = (
            ids[i..].first_chunk::<LANES>(),
            b1[i..].first_chunk::<LANES>(),
            b2[i..].first_chunk::<LANES>(),
            nx[i..].first_chunk_mut::<LANES>(),
            ny[i..].first_chunk_mut::<LANES>(),
            nz[i..].first_chunk_mut::<LANES>(),
        ) {
            let n: [Vec3; LANES] = if *t == [t[0]; LANES] {
                let corners = self.triangle_normals(t[0]);
                std::array::from_fn(|l| blend_normals(corners, w1[l], w2[l]))
            } else {
                std::array::from_fn(|l| blend_normals(self.triangle_normals(t[l]), w1[l], w2[l]))
            };
            for l in 0..LANES {
                (ox[l], oy[l], oz[l]) = (n[l].x, n[l].y, n[l].z);
            }
            i += LANES;
        }
        for i in i..len {
            let n = blend_normals(self.triangle_normals(ids[i]), b1[i], b2[i]);
            (nx[i], ny[i], nz[i]) = (n.x, n.y, n.z);
        }
    }

    /// The vertex normals of mesh triangle `t` (zero for [`NO_TRIANGLE`]).
    #[inline(always)]
    fn triangle_normals(&self, t: u32) -> [Vec3; 3] {
        match self.triangles.get(t as usize) {
            Some(c) => c.map(|v| {
                self.world_normals
                    .get(v as usize)
                    .copied()
                    .unwrap_or(Vec3::ZERO)
            }),
            None => [Vec3::ZERO; 3],
        }
    }
}

impl Raster {
    /// Rows `y0 .. y0 + rows` of the stored frame (clamped to the image) with what
    /// shading reads alongside them; `mesh` is the mesh the frame was rasterised from.
    pub fn band<'a>(&'a self, mesh: &'a Mesh, y0: u32, rows: u32) -> BandDone<'a> {
        BandDone {
            rows: self.gbuffer.rows(y0, rows),
            setups: &self.setups,
            world_normals: &self.world_normals,
            triangles: &mesh.triangles,
        }
    }

    /// Rasterises the scene into this raster's buffers, reusing their memory.
    pub fn rasterize(&mut self, scene: &Scene, width: u32, height: u32) {
        let bands = height.div_ceil(band_rows(width)) as usize;
        self.rasterize_with(scene, width, height, vec![(); bands], |_| (), |_, _, ()| ());
    }

    /// Transforms the scene's vertices into `self.vertices` and returns what triangle
    /// setup reads.
    fn setup_inputs<'a>(
        &'a mut self,
        scene: &'a Scene,
        width: u32,
        height: u32,
    ) -> SetupInputs<'a> {
        let clip_from_model = scene.clip_from_model(width, height);
        self.vertices
            .transform(clip_from_model, &scene.mesh.positions, width, height);
        SetupInputs {
            vertices: &self.vertices,
            positions: &scene.mesh.positions,
            clip_from_model,
            width,
            height,
            cull_backfaces: scene.cull_backfaces,
        }
    }

    /// World-space unit vertex normals of the scene's mesh, unless they are already
    /// those of the same mesh and transform.
    fn update_world_normals(&mut self, scene: &Scene) {
        let (mesh, transform) = &self.normals_of;
        let same = mesh.upgrade().is_some_and(|m| Arc::ptr_eq(&m, &scene.mesh))
            && *transform == scene.world_from_model
            && self.world_normals.len() == scene.mesh.normals.len();
        if same {
            return;
        }
        let normal_from_model = scene.normal_from_model();
        self.world_normals.clear();
        self.world_normals.par_extend(
            scene
                .mesh
                .normals
                .par_iter()
                .map(|n| (normal_from_model * *n).normalize_or_zero()),
        );
        self.normals_of = (Arc::downgrade(&scene.mesh), scene.world_from_model);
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
        let rows_per_band = band_rows(width);
        let band_count = height.div_ceil(rows_per_band) as usize;
        let mut setups = std::mem::take(&mut self.setups);
        {
            let input = self.setup_inputs(scene, width, height);
            setups.build(&input, &scene.mesh.triangles, rows_per_band, band_count);
        }
        self.setups = setups;
        self.update_world_normals(scene);
        let ctx = context(&self.world_normals);
        let uniform = uniform_surface(&scene.mesh, &scene.material);
        let surface = SurfaceInputs {
            mesh: &scene.mesh,
            labels: &scene.labels,
            albedo: scene.material.albedo,
            use_maps: scene.material.use_maps,
            uniform: uniform.is_some(),
        };
        let (setups, world_normals) = (&self.setups, &self.world_normals);
        self.gbuffer.resize(width, height);
        self.gbuffer.set_uniform_surface(uniform);
        self.gbuffer
            .bands_mut(rows_per_band)
            .into_par_iter()
            .enumerate()
            .zip(per_band)
            .map(|((b, mut band), item)| {
                band.clear();
                depth_pass(&mut band, b, setups);
                resolve_pass(&mut band, setups, &surface);
                let done = BandDone {
                    rows: band.rows(),
                    setups,
                    world_normals,
                    triangles: &scene.mesh.triangles,
                };
                after(&ctx, &done, item)
            })
            .collect()
    }
}

/// Visibility: nearest triangle per pixel (first in triangle order on ties), over the
/// setups binned into band `b`.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512dq+avx512bw+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn depth_pass<'a, 'b>(band: &mut gbuffer::GBandMut<'a>, b: usize, setups: &'b Setups) {
    let (y0, y_end) = (band.y0 as i32, (band.y0 + band.rows) as i32);
    for (c, chunk) in setups.chunks.iter().enumerate() {
        let entries =
            &chunk.entries[chunk.band_start[b] as usize..chunk.band_start[b + 1] as usize];
        for &local in entries {
            let s = &chunk.setups[local as usize];
            let id = ((c as u32) << CHUNK_BITS) | u32::from(local);
            let rows = s.y_first.max(y0)..(s.y_last + 1).min(y_end);
            if let Some(mut coverage) = s.small_coverage(rows.start, band.width) {
                // A small triangle: each row's coverage and depth test is one block.
                let x = s.x_first as usize;
                for y in rows {
                    let covered = coverage.next_row();
                    let mut bits = 0u32;
                    for (l, m) in covered.iter().enumerate() {
                        bits |= (m & 1) << l;
                    }
                    if bits == 0 {
                        continue;
                    }
                    let r = (y - y0) as usize;
                    let (x0, x1) = (
                        x as u32 + bits.trailing_zeros(),
                        x as u32 + 31 - bits.leading_zeros(),
                    );
                    let extent = &mut band.row_covered[r];
                    *extent = [extent[0].min(x0), extent[1].max(x1 + 1)];
                    let at = r * band.width as usize + x;
                    if let (Some(d), Some(ids)) = (
                        band.depth[at..].first_chunk_mut::<LANES>(),
                        band.setup[at..].first_chunk_mut::<LANES>(),
                    ) {
                        depth_block(d, ids, &covered, x, s.depth_row(y as f32 + 0.5), id);
                    }
                }
                continue;
            }
            let edges = s.edges();
            if s.is_narrow() {
                for y in rows {
                    if let Some(span) = s.span_by_centres(&edges, y) {
                        cover_span(band, s, id, y, span);
                    }
                }
            } else {
                let mut walker = SpanWalker::new(&edges, rows.start, band.width);
                for y in rows {
                    if let Some(span) = walker.next_span() {
                        cover_span(band, s, id, y, span);
                    }
                }
            }
        }
    }
}

/// Depth-tests the covered columns `x0 ..= x1` of row `y` against setup `s` (id `id`).
#[inline(always)]
fn cover_span(
    band: &mut gbuffer::GBandMut<'_>,
    s: &TriangleSetup,
    id: u32,
    y: i32,
    (x0, x1): (u32, u32),
) {
    let r = (y - band.y0 as i32) as usize;
    let extent = &mut band.row_covered[r];
    *extent = [extent[0].min(x0), extent[1].max(x1 + 1)];
    let row = r * band.width as usize..(r + 1) * band.width as usize;
    depth_span(
        &mut band.depth[row.clone()],
        &mut band.setup[row],
        x0 as usize..x1 as usize + 1,
        s.depth_row(y as f32 + 0.5),
        id,
    );
}

/// Vertex normals blended by barycentrics `(1 − b1 − b2, b1, b2)`, unnormalised: the
/// normal a pixel is shaded with.
#[inline(always)]
fn blend_normals([n0, n1, n2]: [Vec3; 3], b1: f32, b2: f32) -> Vec3 {
    let b0 = 1.0 - b1 - b2;
    Vec3::new(
        n0.x * b0 + n1.x * b1 + n2.x * b2,
        n0.y * b0 + n1.y * b1 + n2.y * b2,
        n0.z * b0 + n1.z * b1 + n2.z * b2,
    )
}

/// Pixels per block of the span loops: eight f32 lanes, a vector on AVX2. Spans on
/// dense meshes are a few pixels long, so they are done as whole blocks with the
/// pixels outside the span masked off rather than one by one.
const LANES: usize = 8;

/// Per lane of a block, all ones where the lane is to be written, else zero: integer
/// masks and bitwise selects, which the compiler turns into vector compares and blends.
type Mask = [u32; LANES];

/// The mask of the block at column `x` for the span ending before `end`.
#[inline(always)]
fn lanes_before(x: usize, end: usize) -> Mask {
    let valid = (end as i32).wrapping_sub(x as i32);
    let mut mask = [0; LANES];
    for l in 0..LANES {
        mask[l] = if (l as i32) < valid { u32::MAX } else { 0 };
    }
    mask
}

/// A value that a lane mask can select bitwise.
trait Lane: Copy {
    /// `a` where `mask` is all ones, `b` where it is zero.
    fn select(mask: u32, a: Self, b: Self) -> Self;
}

impl Lane for f32 {
    #[inline(always)]
    fn select(mask: u32, a: f32, b: f32) -> f32 {
        f32::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
    }
}

impl Lane for u32 {
    #[inline(always)]
    fn select(mask: u32, a: u32, b: u32) -> u32 {
        (a & mask) | (b & !mask)
    }
}

/// A pixel column's centre, from a 32-bit integer so loops over columns vectorise.
#[inline(always)]
fn centre(x: usize) -> f32 {
    (x as i32) as f32 + 0.5
}

/// The depth test of one span `xs` of a row's depth and setup-id planes, with the
/// triangle's depth `row + dx·(xc − ox)` at column centres `xc`.
#[inline(always)]
fn depth_span(
    depth: &mut [f32],
    ids: &mut [u32],
    xs: std::ops::Range<usize>,
    (row, dx, ox): (f32, f32, f32),
    id: u32,
) {
    let mut x = xs.start;
    while x < xs.end {
        let (Some(d), Some(slots)) = (
            depth[x..].first_chunk_mut::<LANES>(),
            ids[x..].first_chunk_mut::<LANES>(),
        ) else {
            // The last columns of the row: one by one.
            for x in x..xs.end {
                let z = row + dx * (centre(x) - ox);
                if z < depth[x] {
                    (depth[x], ids[x]) = (z, id);
                }
            }
            return;
        };
        depth_block(d, slots, &lanes_before(x, xs.end), x, (row, dx, ox), id);
        x += LANES;
    }
}

/// The depth test of the block of columns from `x` where `mask` is set.
#[inline(always)]
fn depth_block(
    d: &mut [f32; LANES],
    ids: &mut [u32; LANES],
    mask: &Mask,
    x: usize,
    (row, dx, ox): (f32, f32, f32),
    id: u32,
) {
    let (mut new_d, mut new_id) = (*d, *ids);
    let xi = x as i32;
    for l in 0..LANES {
        let z = row + dx * (((xi + l as i32) as f32 + 0.5) - ox);
        let closer = mask[l] & if z < new_d[l] { u32::MAX } else { 0 };
        new_d[l] = f32::select(closer, z, new_d[l]);
        new_id[l] = u32::select(closer, id, new_id[l]);
    }
    (*d, *ids) = (new_d, new_id);
}

struct SurfaceInputs<'a> {
    mesh: &'a Mesh,
    /// Per-vertex region labels (a triangle takes their majority).
    labels: &'a [u8],
    albedo: Vec3,
    use_maps: bool,
    /// The albedo and specular planes already hold every pixel's value (see
    /// [`uniform_surface`]): the resolve pass does not write them.
    uniform: bool,
}

/// The albedo and specular scale of every triangle when they are all the same (no
/// maps or vertex colours in use and one albedo factor): the resolve pass then leaves those planes.
fn uniform_surface(mesh: &Mesh, material: &Material) -> Option<(Vec3, f32)> {
    if !material.use_maps {
        return Some((material.albedo, 1.0));
    }
    if mesh.vertex_colours.is_some() {
        return None;
    }
    let factor = mesh
        .materials
        .first()
        .map_or(Vec3::ONE, |m| m.albedo_factor);
    mesh.materials
        .iter()
        .all(|m| m.albedo.is_none() && m.specular.is_none() && m.albedo_factor == factor)
        .then_some((material.albedo * factor, 1.0))
}

/// Attributes of the visible triangle at every covered pixel.
///
/// Runs are filled left to right in whole blocks of [`LANES`] pixels, so a run's last
/// block may spill past its end: the pixels there belong to a later run (which then
/// overwrites them), to a gap (whose triangle id is reset to [`NO_TRIANGLE`] when it is
/// reached) or lie past the covered extent (reset after the row). Attributes of
/// uncovered pixels are unspecified, as they always were.
#[multiversion::multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512dq+avx512bw+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn resolve_pass<'a, 'b, 'c>(
    band: &mut gbuffer::GBandMut<'a>,
    setups: &'b Setups,
    surface: &SurfaceInputs<'c>,
) {
    let w = band.width as usize;
    for row in 0..band.rows as usize {
        let yc = (band.y0 as usize + row) as f32 + 0.5;
        let [first, end] = band.row_covered[row];
        let mut spans = [0u32; 2];
        let planes = &mut band.row_mut(row);
        let (mut x, end) = (first as usize, (end as usize).min(w));
        while x < end {
            let si = planes.setup[x];
            if si == NO_TRIANGLE {
                planes.triangle[x] = NO_TRIANGLE;
                x += 1;
                continue;
            }
            // A run of pixels from one setup: everything per triangle is hoisted.
            let start = x;
            x = run_end(planes.setup, x, end, si);
            if let Some(s) = setups.get(si) {
                resolve_run(planes, start..x, yc, s, surface);
            }
            spans = [spans[0] + 1, spans[1] + (x - start) as u32];
        }
        if x < w {
            planes.triangle[x..(x + LANES).min(w)].fill(NO_TRIANGLE);
        }
        band.row_spans[row] = spans;
    }
}

/// The end of the run of `si` that starts at `x` (before `end`), eight ids at a time.
#[inline(always)]
fn run_end(ids: &[u32], mut x: usize, end: usize, si: u32) -> usize {
    while x + LANES <= end {
        let Some(block) = ids[x..].first_chunk::<LANES>() else {
            break;
        };
        // One vector compare per block; where the run ends, the last pixels one by one.
        if *block != [si; LANES] {
            break;
        }
        x += LANES;
    }
    while x < end && ids[x] == si {
        x += 1;
    }
    x
}

/// Fills pixels `xs` of one G-buffer row that all show the same triangle setup, in
/// whole blocks of [`LANES`] pixels (see [`resolve_pass`] for the spill).
#[inline(always)]
fn resolve_run(
    p: &mut gbuffer::GRowMut<'_>,
    xs: std::ops::Range<usize>,
    yc: f32,
    s: &TriangleSetup,
    surface: &SurfaceInputs<'_>,
) {
    let mesh = surface.mesh;
    let t = s.triangle as usize;
    let region = triangle_region(surface.labels, mesh.triangles[t]);
    let maps = &mesh.materials[mesh.triangle_material[t] as usize];
    let (albedo_map, specular_map) = if surface.use_maps {
        (maps.albedo.as_deref(), maps.specular.as_deref())
    } else {
        (None, None)
    };
    let albedo = if surface.use_maps {
        surface.albedo * maps.albedo_factor
    } else {
        surface.albedo
    };
    // Planes evaluated one row at a time.
    let [inv_w, b1_w, b2_w] = s.attribute_rows(yc);
    let mut x = xs.start;
    while x < xs.end {
        macro_rules! blocks {
            ($($plane:ident),*) => { ($(p.$plane[x..].first_chunk_mut::<LANES>(),)*) };
        }
        let (Some(b1), Some(b2), Some(tri), Some(rg), Some(fr)) =
            blocks!(b1, b2, triangle, region, front)
        else {
            // The last columns of the row: one by one.
            for x in x..xs.end {
                let xc = centre(x);
                let w = 1.0 / (inv_w.row + inv_w.dx * xc);
                (p.b1[x], p.b2[x]) = ((b1_w.row + b1_w.dx * xc) * w, (b2_w.row + b2_w.dx * xc) * w);
                (p.triangle[x], p.region[x]) = (s.triangle, region);
                p.front[x] = s.front_facing;
                if !surface.uniform {
                    (p.albedo_r[x], p.albedo_g[x], p.albedo_b[x]) = (albedo.x, albedo.y, albedo.z);
                    p.spec[x] = 1.0;
                }
            }
            break;
        };
        // Computed into local blocks and stored whole, which the compiler vectorises.
        let xi = x as i32;
        let (mut v1, mut v2) = ([0.0; LANES], [0.0; LANES]);
        for l in 0..LANES {
            let xc = (xi + l as i32) as f32 + 0.5;
            let w = 1.0 / (inv_w.row + inv_w.dx * xc);
            (v1[l], v2[l]) = ((b1_w.row + b1_w.dx * xc) * w, (b2_w.row + b2_w.dx * xc) * w);
        }
        (*b1, *b2) = (v1, v2);
        *tri = [s.triangle; LANES];
        *rg = [region; LANES];
        *fr = [s.front_facing; LANES];
        if !surface.uniform
            && let (Some(ar), Some(ag), Some(ab), Some(sp)) =
                blocks!(albedo_r, albedo_g, albedo_b, spec)
        {
            (*ar, *ag, *ab) = ([albedo.x; LANES], [albedo.y; LANES], [albedo.z; LANES]);
            *sp = [1.0; LANES];
        }
        x += LANES;
    }
    let corner_colours = match (surface.use_maps, mesh.vertex_colours.as_deref()) {
        (true, Some(colours)) => Some(mesh.triangles[t].map(|v| colours[v as usize])),
        _ => None,
    };
    if albedo_map.is_none() && specular_map.is_none() && corner_colours.is_none() {
        return;
    }
    // Texture maps and vertex colours: sampled and blended at each pixel of the run.
    let [uv0, uv1, uv2] = mesh
        .corner_uvs
        .as_ref()
        .map_or([Vec2::ZERO; 3], |uvs| uvs[t]);
    for x in xs {
        let (b1, b2) = (p.b1[x], p.b2[x]);
        let b0 = 1.0 - b1 - b2;
        let uv = Vec2::new(
            uv0.x * b0 + uv1.x * b1 + uv2.x * b2,
            uv0.y * b0 + uv1.y * b1 + uv2.y * b2,
        );
        let mapped = albedo_map.map(|map| map.sample(uv) * maps.albedo_factor);
        let albedo = match corner_colours {
            Some([c0, c1, c2]) => {
                mapped.unwrap_or(maps.albedo_factor) * (c0 * b0 + c1 * b1 + c2 * b2)
            }
            None => mapped.unwrap_or(albedo),
        };
        (p.albedo_r[x], p.albedo_g[x], p.albedo_b[x]) = (albedo.x, albedo.y, albedo.z);
        if let Some(map) = specular_map {
            p.spec[x] = map.sample(uv).x;
        }
    }
}

/// The region of a triangle: the majority label of its vertices (the first vertex's
/// label when all three differ).
fn triangle_region(labels: &[u8], corners: [u32; 3]) -> u8 {
    let [a, b, c] = corners.map(|v| labels.get(v as usize).copied().unwrap_or(0));
    if b == c { b } else { a }
}
