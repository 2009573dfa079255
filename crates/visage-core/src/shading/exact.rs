//! Exact per-pixel shading: Blinn-Phong (the reference) and the `(R·V)^n` form.
//!
//! Loops run over the structure-of-arrays G-buffer row, one light at a time, so the
//! compiler vectorises them; `multiversion` picks AVX2+FMA at run time where present.

use multiversion::multiversion;
use multiversion::target::target_cfg_f;

use super::counters::OpCounts;
use super::fastmath::{madd, pow01};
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
fn add_light(lobe: Lobe, grey: bool, light: &LightTerm, shininess: f32, s: &mut RowScratch, len: usize) {
    if target_cfg_f!(target_feature = "fma") {
        add_light_kernel::<true>(lobe, grey, light, shininess, s, len);
    } else {
        add_light_kernel::<false>(lobe, grey, light, shininess, s, len);
    }
}

#[inline(always)]
fn add_light_kernel<const FMA: bool>(lobe: Lobe, grey: bool, light: &LightTerm, shininess: f32, s: &mut RowScratch, len: usize) {
    let (ux, uy, uz) = (&s.ux[..len], &s.uy[..len], &s.uz[..len]);
    let (dr, dg, db) = (&mut s.id_r[..len], &mut s.id_g[..len], &mut s.id_b[..len]);
    let (sr, sg, sb) = (&mut s.is_r[..len], &mut s.is_g[..len], &mut s.is_b[..len]);
    let dot = |a: glam::Vec3, i: usize| madd::<FMA>(ux[i], a.x, madd::<FMA>(uy[i], a.y, uz[i] * a.z));
    let (h, v, c) = (light.half, light.view, light.color);
    for i in 0..len {
        let ndl = dot(light.dir, i);
        let lobe_cos = match lobe {
            Lobe::Blinn => dot(h, i),
            Lobe::Reflect => madd::<FMA>(2.0 * ndl, dot(v, i), -light.l_dot_v),
        };
        let spec = pow01::<FMA>(lobe_cos, shininess);
        let spec = if ndl > 0.0 { spec } else { 0.0 };
        let diff = ndl.max(0.0);
        dr[i] = madd::<FMA>(diff, c.x, dr[i]);
        sr[i] = madd::<FMA>(spec, c.x, sr[i]);
        if !grey {
            dg[i] = madd::<FMA>(diff, c.y, dg[i]);
            db[i] = madd::<FMA>(diff, c.z, db[i]);
            sg[i] = madd::<FMA>(spec, c.y, sg[i]);
            sb[i] = madd::<FMA>(spec, c.z, sb[i]);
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
