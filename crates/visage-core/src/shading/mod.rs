//! Shading modes: fill a [`Frame`] from a rasterised G-buffer.
//!
//! Every mode produces per-pixel diffuse and specular intensities (all lights summed);
//! one combine step then applies albedo and the specular map, so maps are sampled per
//! pixel in every mode and only the intensities are approximated.

mod counters;
mod exact;
pub mod fastmath;
mod gouraud;
pub mod poly;

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use counters::OpCounts;
pub use exact::Lobe;

use crate::frame::{Frame, FrameBand};
use crate::raster::{BAND_ROWS, GRows, NO_TRIANGLE, Raster};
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

/// Most lights a scene may have: the shading loops are specialised per light count.
pub const MAX_LIGHTS: usize = 4;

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
}

impl SurfaceTerms {
    /// The shading constants of a scene.
    pub fn of(scene: &Scene) -> SurfaceTerms {
        let view = scene.view_dir();
        SurfaceTerms {
            lights: scene
                .lights
                .iter()
                .take(MAX_LIGHTS)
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
        }
    }
}

/// Everything shading needs that is constant over a frame.
pub struct ShadeContext<'a> {
    /// The active mode.
    pub mode: ShadingMode,
    /// Lights and material constants.
    pub surface: SurfaceTerms,
    /// The scene being shaded.
    pub scene: &'a Scene,
    /// Gouraud's per-vertex diffuse and specular intensities.
    vertex_light: Vec<(Vec3, Vec3)>,
}

impl<'a> ShadeContext<'a> {
    /// Prepares shading `scene` with `mode`; `world_normals` are the raster's.
    pub fn new(scene: &'a Scene, mode: ShadingMode, world_normals: &[Vec3]) -> ShadeContext<'a> {
        let surface = SurfaceTerms::of(scene);
        let vertex_light = if mode == ShadingMode::Gouraud {
            gouraud::vertex_intensities(world_normals, &surface)
        } else {
            Vec::new()
        };
        ShadeContext {
            mode,
            surface,
            scene,
            vertex_light,
        }
    }
}

/// Shades the covered pixels of one band of G-buffer rows into the matching frame
/// band (already [`prepared`](FrameBand::prepare)). Returns the operations it took.
pub fn shade_band(ctx: &ShadeContext<'_>, rows: &GRows<'_>, out: &mut FrameBand<'_>) -> OpCounts {
    let mut counts = OpCounts::default();
    for row in 0..rows.rows {
        let range = rows.covered_range(row);
        let base = range.start;
        let tris = &rows.triangle[range];
        let w = tris.len();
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
            match ctx.mode {
                ShadingMode::Phong | ShadingMode::PhongReflect => {
                    let lobe = if ctx.mode == ShadingMode::Phong {
                        Lobe::Blinn
                    } else {
                        Lobe::Reflect
                    };
                    let run = exact::RunPlanes {
                        normal: [&rows.nx[a..b], &rows.ny[a..b], &rows.nz[a..b]],
                        albedo: [
                            &rows.albedo_r[a..b],
                            &rows.albedo_g[a..b],
                            &rows.albedo_b[a..b],
                        ],
                        spec: &rows.spec[a..b],
                        out: [&mut out.r[a..b], &mut out.g[a..b], &mut out.b[a..b]],
                    };
                    exact::exact_run(lobe, &ctx.surface, run, &mut counts);
                }
                ShadingMode::Gouraud => gouraud_run(ctx, rows, a, b, out, &mut counts),
            }
        }
    }
    counts
}

/// Shades every covered pixel of a stored raster into `frame` (resized and prepared
/// here), band by band in parallel. Returns the operations it took.
pub fn shade(raster: &Raster, scene: &Scene, mode: ShadingMode, frame: &mut Frame) -> OpCounts {
    let g = &raster.gbuffer;
    let ctx = ShadeContext::new(scene, mode, &raster.world_normals);
    frame.resize(g.width, g.height);
    let counts: Vec<OpCounts> = frame
        .bands_mut(BAND_ROWS)
        .into_par_iter()
        .map(|mut band| {
            let rows = g.rows(band.y0, BAND_ROWS);
            band.prepare(&rows, scene.background);
            shade_band(&ctx, &rows, &mut band)
        })
        .collect();
    let mut total = OpCounts::default();
    for c in &counts {
        total.accumulate(c);
    }
    total
}

/// Gouraud: barycentric blend of the vertex intensities.
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn gouraud_run<'s, 'g, 'o>(
    ctx: &ShadeContext<'s>,
    g: &GRows<'g>,
    a: usize,
    b: usize,
    out: &mut FrameBand<'o>,
    counts: &mut OpCounts,
) {
    let vertex_light = &ctx.vertex_light;
    let (ka, kd, ks) = (ctx.surface.ka, ctx.surface.kd, ctx.surface.ks);
    let mut start = a;
    while start < b {
        // One triangle at a time: its vertex intensities are loaded once.
        let t = g.triangle[start];
        let mut end = start + 1;
        while end < b && g.triangle[end] == t {
            end += 1;
        }
        let tri = ctx.scene.mesh.triangles[t as usize];
        let [l0, l1, l2] = tri.map(|v| vertex_light.get(v as usize).copied().unwrap_or_default());
        let (d0, d1, d2) = (l0.0, l1.0 - l0.0, l2.0 - l0.0);
        let (s0, s1, s2) = (l0.1, l1.1 - l0.1, l2.1 - l0.1);
        let r = start..end;
        let n = end - start;
        let (b1s, b2s, spec) = (&g.b1[r.clone()], &g.b2[r.clone()], &g.spec[r.clone()]);
        let (ar, ag, ab) = (
            &g.albedo_r[r.clone()],
            &g.albedo_g[r.clone()],
            &g.albedo_b[r.clone()],
        );
        let (or, og, ob) = (&mut out.r[r.clone()], &mut out.g[r.clone()], &mut out.b[r]);
        let (b1s, b2s, spec, ar, ag, ab) = (
            &b1s[..n],
            &b2s[..n],
            &spec[..n],
            &ar[..n],
            &ag[..n],
            &ab[..n],
        );
        let (or, og, ob) = (&mut or[..n], &mut og[..n], &mut ob[..n]);
        for k in 0..n {
            let (b1, b2) = (b1s[k], b2s[k]);
            let diffuse = d0 + d1 * b1 + d2 * b2;
            let specular = (s0 + s1 * b1 + s2 * b2) * (ks * spec[k]);
            let lit = Vec3::splat(ka) + kd * diffuse;
            or[k] = (ar[k] * lit.x + specular.x).clamp(0.0, 1.0);
            og[k] = (ag[k] * lit.y + specular.y).clamp(0.0, 1.0);
            ob[k] = (ab[k] * lit.z + specular.z).clamp(0.0, 1.0);
        }
        start = end;
    }
    let px = (b - a) as u64;
    counts.add += px * 15;
    counts.mul += px * 21;
}
