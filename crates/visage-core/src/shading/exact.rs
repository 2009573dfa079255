//! Exact per-pixel shading: Blinn-Phong (the reference) and the `(R·V)^n` form.
//!
//! Loops run over the structure-of-arrays G-buffer row, one light at a time, so the
//! compiler vectorises them; `multiversion` picks AVX2+FMA at run time where present.

use multiversion::multiversion;

use super::counters::OpCounts;
use super::fastmath::pow01;
use super::{LightTerm, RowScratch, SurfaceTerms};

/// Which specular lobe the exact shader evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    /// Blinn: `(N̂·H)^n`.
    Blinn,
    /// Phong: `(R·V)^n`, `R = 2(N̂·L)N̂ − L`.
    Reflect,
}

/// Unit normals of a run, written into the scratch planes.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(crate) fn normalize_run(
    nx: &[f32],
    ny: &[f32],
    nz: &[f32],
    ux: &mut [f32],
    uy: &mut [f32],
    uz: &mut [f32],
) {
    let n = nx
        .len()
        .min(ny.len())
        .min(nz.len())
        .min(ux.len())
        .min(uy.len())
        .min(uz.len());
    for i in 0..n {
        let inv = 1.0 / (nx[i] * nx[i] + ny[i] * ny[i] + nz[i] * nz[i]).sqrt();
        ux[i] = nx[i] * inv;
        uy[i] = ny[i] * inv;
        uz[i] = nz[i] * inv;
    }
}

/// Adds one light's exact diffuse and specular intensities for a run of unit normals;
/// with `grey` lights only the red planes are written and stand for all channels.
#[multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn add_light(
    lobe: Lobe,
    grey: bool,
    light: &LightTerm,
    shininess: f32,
    s: &mut RowScratch,
    len: usize,
) {
    let (ux, uy, uz) = (&s.ux[..len], &s.uy[..len], &s.uz[..len]);
    let (dr, dg, db) = (&mut s.id_r[..len], &mut s.id_g[..len], &mut s.id_b[..len]);
    let (sr, sg, sb) = (&mut s.is_r[..len], &mut s.is_g[..len], &mut s.is_b[..len]);
    let l = light.dir;
    let h = light.half;
    let v = light.view;
    let c = light.color;
    for i in 0..len {
        let ndl = ux[i] * l.x + uy[i] * l.y + uz[i] * l.z;
        let lobe_cos = match lobe {
            Lobe::Blinn => ux[i] * h.x + uy[i] * h.y + uz[i] * h.z,
            Lobe::Reflect => {
                let ndv = ux[i] * v.x + uy[i] * v.y + uz[i] * v.z;
                2.0 * ndl * ndv - light.l_dot_v
            }
        };
        let spec = pow01(lobe_cos, shininess);
        let spec = if ndl > 0.0 { spec } else { 0.0 };
        let diff = ndl.max(0.0);
        dr[i] += diff * c.x;
        sr[i] += spec * c.x;
        if !grey {
            dg[i] += diff * c.y;
            db[i] += diff * c.z;
            sg[i] += spec * c.y;
            sb[i] += spec * c.z;
        }
    }
}

/// Exact shading of one run: fills the scratch intensity planes `id_*` and `is_*`.
pub(crate) fn exact_run(
    lobe: Lobe,
    surface: &SurfaceTerms,
    normals: [&[f32]; 3],
    s: &mut RowScratch,
    counts: &mut OpCounts,
) {
    let len = normals[0].len();
    normalize_run(
        normals[0],
        normals[1],
        normals[2],
        &mut s.ux[..len],
        &mut s.uy[..len],
        &mut s.uz[..len],
    );
    s.clear_intensities(len);
    for light in &surface.lights {
        add_light(lobe, surface.grey, light, surface.shininess, s, len);
    }
    let px = len as u64;
    let lights = surface.lights.len() as u64;
    let per_light_mul = match lobe {
        Lobe::Blinn => 6 + 6,
        Lobe::Reflect => 6 + 2 + 6,
    };
    counts.accumulate(&OpCounts {
        exact_evals: px,
        poly_evals: 0,
        add: px * (2 + lights * 10),
        mul: px * (6 + lights * per_light_mul),
        div: px,
        sqrt: px,
        pow: px * lights,
    });
}
