//! Shading modes: fill a [`Frame`] from a rasterised G-buffer.
//!
//! Every mode produces per-pixel diffuse and specular intensities (all lights summed);
//! one combine step then applies albedo and the specular map, so maps are sampled per
//! pixel in every mode and only the intensities are approximated.

mod counters;
mod exact;
pub mod fastmath;
mod gouraud;

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use counters::OpCounts;
pub use exact::Lobe;

use crate::frame::Frame;
use crate::raster::{BAND_ROWS, NO_TRIANGLE, Raster};
use crate::scene::Scene;

/// The shading modes of `design.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingMode {
    /// Exact per-pixel Blinn-Phong, normal renormalised per pixel: the reference.
    Phong,
    /// Exact per-pixel with the reflection vector, `(R·V)^n`.
    PhongReflect,
    /// Lighting at the vertices, interpolated across triangles: the cost floor.
    Gouraud,
}

impl ShadingMode {
    /// Every mode, in documentation order.
    pub const ALL: [ShadingMode; 3] = [
        ShadingMode::Phong,
        ShadingMode::PhongReflect,
        ShadingMode::Gouraud,
    ];

    /// The mode's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ShadingMode::Phong => "phong",
            ShadingMode::PhongReflect => "phong-reflect",
            ShadingMode::Gouraud => "gouraud",
        }
    }
}

impl fmt::Display for ShadingMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ShadingMode {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        ShadingMode::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| {
                let names: Vec<_> = ShadingMode::ALL.iter().map(|m| m.name()).collect();
                format!(
                    "unknown shading mode '{s}' (expected one of: {})",
                    names.join(", ")
                )
            })
    }
}

/// One light as the shading loops need it: constant over the frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTerm {
    /// Unit vector toward the light.
    pub dir: Vec3,
    /// Blinn half vector `normalize(L + V)`.
    pub half: Vec3,
    /// Unit vector toward the viewer.
    pub view: Vec3,
    /// `L·V`, for the reflection form.
    pub l_dot_v: f32,
    /// Linear RGB intensity.
    pub color: Vec3,
}

/// The frame-constant inputs of shading.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceTerms {
    /// The lights.
    pub lights: Vec<LightTerm>,
    /// Ambient coefficient.
    pub ka: f32,
    /// Diffuse coefficient.
    pub kd: f32,
    /// Specular coefficient.
    pub ks: f32,
    /// Shininess exponent.
    pub shininess: f32,
    /// Every light is grey (r = g = b), so one intensity plane serves all channels.
    pub grey: bool,
}

impl SurfaceTerms {
    /// The shading constants of a scene.
    pub fn of(scene: &Scene) -> SurfaceTerms {
        let view = scene.view_dir();
        SurfaceTerms {
            lights: scene
                .lights
                .iter()
                .map(|l| LightTerm {
                    dir: l.dir,
                    half: (l.dir + view).normalize_or(view),
                    view,
                    l_dot_v: l.dir.dot(view),
                    color: l.color,
                })
                .collect(),
            ka: scene.material.ka,
            kd: scene.material.kd,
            ks: scene.material.ks,
            shininess: scene.material.n,
            grey: scene
                .lights
                .iter()
                .all(|l| l.color.x == l.color.y && l.color.y == l.color.z),
        }
    }
}

/// Per-band working planes, one row long.
pub(crate) struct RowScratch {
    pub ux: Vec<f32>,
    pub uy: Vec<f32>,
    pub uz: Vec<f32>,
    pub id_r: Vec<f32>,
    pub id_g: Vec<f32>,
    pub id_b: Vec<f32>,
    pub is_r: Vec<f32>,
    pub is_g: Vec<f32>,
    pub is_b: Vec<f32>,
}

impl RowScratch {
    fn new(width: usize) -> RowScratch {
        let plane = || vec![0.0; width];
        RowScratch {
            ux: plane(),
            uy: plane(),
            uz: plane(),
            id_r: plane(),
            id_g: plane(),
            id_b: plane(),
            is_r: plane(),
            is_g: plane(),
            is_b: plane(),
        }
    }

    pub(crate) fn clear_intensities(&mut self, len: usize) {
        for p in [
            &mut self.id_r,
            &mut self.id_g,
            &mut self.id_b,
            &mut self.is_r,
            &mut self.is_g,
            &mut self.is_b,
        ] {
            p[..len].fill(0.0);
        }
    }
}

/// Shades every covered pixel of `raster` with `mode` into `frame`, which
/// [`Frame::prepare`] has sized and filled with the background. Returns the operations
/// it took.
pub fn shade(raster: &Raster, scene: &Scene, mode: ShadingMode, frame: &mut Frame) -> OpCounts {
    let g = &raster.gbuffer;
    let surface = SurfaceTerms::of(scene);
    debug_assert_eq!((frame.width, frame.height), (g.width, g.height));
    let vertex_light = (mode == ShadingMode::Gouraud)
        .then(|| gouraud::vertex_intensities(&raster.world_normals, &surface));
    let w = g.width as usize;
    let chunk = w * BAND_ROWS as usize;
    let counts: Vec<OpCounts> = frame
        .r
        .par_chunks_mut(chunk)
        .zip(frame.g.par_chunks_mut(chunk))
        .zip(frame.b.par_chunks_mut(chunk))
        .enumerate()
        .map(|(band, ((out_r, out_g), out_b))| {
            let first = band * chunk;
            let mut scratch = RowScratch::new(w);
            let mut counts = OpCounts::default();
            let rows = out_r.len() / w.max(1);
            for row in 0..rows {
                let base = first + row * w;
                let tris = &g.triangle[base..base + w];
                let mut x = 0;
                while x < w {
                    if tris[x] == NO_TRIANGLE {
                        x += 1;
                        continue;
                    }
                    let start = x;
                    while x < w && tris[x] != NO_TRIANGLE {
                        x += 1;
                    }
                    let (a, b) = (base + start, base + x);
                    match mode {
                        ShadingMode::Phong | ShadingMode::PhongReflect => {
                            let lobe = if mode == ShadingMode::Phong {
                                Lobe::Blinn
                            } else {
                                Lobe::Reflect
                            };
                            exact::exact_run(
                                lobe,
                                &surface,
                                [&g.nx[a..b], &g.ny[a..b], &g.nz[a..b]],
                                &mut scratch,
                                &mut counts,
                            );
                        }
                        ShadingMode::Gouraud => {
                            let vertex_light = vertex_light.as_deref().unwrap_or_default();
                            interpolate_vertex_light(
                                raster,
                                scene,
                                vertex_light,
                                a,
                                b,
                                &mut scratch,
                                &mut counts,
                            );
                        }
                    }
                    let o = row * w + start;
                    let n = b - a;
                    combine(
                        &surface,
                        [&g.albedo_r[a..b], &g.albedo_g[a..b], &g.albedo_b[a..b]],
                        &g.spec[a..b],
                        &scratch,
                        [
                            &mut out_r[o..o + n],
                            &mut out_g[o..o + n],
                            &mut out_b[o..o + n],
                        ],
                    );
                }
            }
            counts
        })
        .collect();
    let mut total = OpCounts::default();
    for c in &counts {
        total.accumulate(c);
    }
    total
}

/// Gouraud: barycentric blend of the vertex intensities.
fn interpolate_vertex_light(
    raster: &Raster,
    scene: &Scene,
    vertex_light: &[(Vec3, Vec3)],
    a: usize,
    b: usize,
    s: &mut RowScratch,
    counts: &mut OpCounts,
) {
    let g = &raster.gbuffer;
    for (k, i) in (a..b).enumerate() {
        let tri = scene.mesh.triangles[g.triangle[i] as usize];
        let (b1, b2) = (g.b1[i], g.b2[i]);
        let b0 = 1.0 - b1 - b2;
        let [l0, l1, l2] = tri.map(|v| vertex_light.get(v as usize).copied().unwrap_or_default());
        let d = l0.0 * b0 + l1.0 * b1 + l2.0 * b2;
        let sp = l0.1 * b0 + l1.1 * b1 + l2.1 * b2;
        s.id_r[k] = d.x;
        s.id_g[k] = d.y;
        s.id_b[k] = d.z;
        s.is_r[k] = sp.x;
        s.is_g[k] = sp.y;
        s.is_b[k] = sp.z;
    }
    let px = (b - a) as u64;
    counts.add += px * 13;
    counts.mul += px * 18;
}

/// Colour from intensities: `albedo·(ka + kd·Id) + ks·spec·Is`, clamped to [0, 1].
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn combine(
    surface: &SurfaceTerms,
    albedo: [&[f32]; 3],
    spec: &[f32],
    s: &RowScratch,
    out: [&mut [f32]; 3],
) {
    let [out_r, out_g, out_b] = out;
    let len = out_r.len();
    let (ka, kd, ks) = (surface.ka, surface.kd, surface.ks);
    let (id_g, id_b, is_g, is_b) = if surface.grey {
        (&s.id_r, &s.id_r, &s.is_r, &s.is_r)
    } else {
        (&s.id_g, &s.id_b, &s.is_g, &s.is_b)
    };
    let planes = [
        (albedo[0], &s.id_r[..len], &s.is_r[..len], out_r),
        (albedo[1], &id_g[..len], &is_g[..len], out_g),
        (albedo[2], &id_b[..len], &is_b[..len], out_b),
    ];
    for (alb, id, is, out) in planes {
        let (alb, spec) = (&alb[..len], &spec[..len]);
        for i in 0..len {
            let c = alb[i] * (ka + kd * id[i]) + ks * spec[i] * is[i];
            out[i] = c.clamp(0.0, 1.0);
        }
    }
}
