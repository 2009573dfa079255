//! Exact per-pixel shading: Blinn-Phong (the reference) and the `(R·V)^n` form.
//!
//! One fused loop per run does normalisation, every light and the final colour, so no
//! intermediate plane is written. The light count, the lobe, the power's form and FMA
//! are compile-time parameters: each combination is its own loop, which the compiler
//! vectorises; `multiversion` picks AVX2+FMA at run time where present.

use glam::Vec3;
use multiversion::multiversion;
use multiversion::target::target_cfg_f;

use super::counters::OpCounts;
use super::fastmath::{Power, madd};
use super::{LightTerm, MAX_LIGHTS, SurfaceTerms};

/// Which specular lobe the exact shader evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    /// Blinn: `(N̂·H)^n`.
    Blinn,
    /// Phong: `(R·V)^n`, `R = 2(N̂·L)N̂ − L`.
    Reflect,
}

/// The inputs and outputs of one run of pixels.
pub(crate) struct RunPlanes<'a> {
    /// Unnormalised normals.
    pub normal: [&'a [f32]; 3],
    /// Albedo, linear RGB.
    pub albedo: [&'a [f32]; 3],
    /// Specular-map scale.
    pub spec: &'a [f32],
    /// Output colour, linear RGB.
    pub out: [&'a mut [f32]; 3],
}

/// Exact shading of one run, written straight to the output colour.
pub(crate) fn exact_run(
    lobe: Lobe,
    surface: &SurfaceTerms,
    run: RunPlanes<'_>,
    counts: &mut OpCounts,
) {
    let len = run.spec.len();
    let power = Power::of(surface.shininess);
    dispatch(lobe, power, surface, run);
    let px = len as u64;
    let lights = surface.lights.len() as u64;
    let per_light_mul = match lobe {
        Lobe::Blinn => 6,
        Lobe::Reflect => 8,
    } + match power {
        Power::Int(n) => u64::from(n.count_ones() + 31 - n.leading_zeros().min(31)),
        Power::Real(_) => 16,
    };
    counts.accumulate(&OpCounts {
        exact_evals: px,
        poly_evals: 0,
        add: px * (2 + 9 + lights * 10),
        mul: px * (6 + 9 + lights * per_light_mul),
        div: px,
        sqrt: px,
        pow: px * lights,
    });
}

#[multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512dq+avx512bw+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn dispatch<'a>(lobe: Lobe, power: Power, surface: &SurfaceTerms, run: RunPlanes<'a>) {
    macro_rules! by_lights {
        ($fma:literal, $int:literal, $reflect:literal) => {
            match surface.lights.len() {
                0 => kernel::<$fma, $int, $reflect, 0>(power, surface, run),
                1 => kernel::<$fma, $int, $reflect, 1>(power, surface, run),
                2 => kernel::<$fma, $int, $reflect, 2>(power, surface, run),
                3 => kernel::<$fma, $int, $reflect, 3>(power, surface, run),
                _ => kernel::<$fma, $int, $reflect, MAX_LIGHTS>(power, surface, run),
            }
        };
    }
    let fma = target_cfg_f!(target_feature = "fma");
    match (fma, matches!(power, Power::Int(_)), lobe == Lobe::Reflect) {
        (true, true, false) => by_lights!(true, true, false),
        (true, true, true) => by_lights!(true, true, true),
        (true, false, false) => by_lights!(true, false, false),
        (true, false, true) => by_lights!(true, false, true),
        (false, true, false) => by_lights!(false, true, false),
        (false, true, true) => by_lights!(false, true, true),
        (false, false, false) => by_lights!(false, false, false),
        (false, false, true) => by_lights!(false, false, true),
    }
}

#[inline(always)]
fn kernel<const FMA: bool, const INT: bool, const REFLECT: bool, const N: usize>(
    power: Power,
    surface: &SurfaceTerms,
    run: RunPlanes<'_>,
) {
    let lights: [LightTerm; N] = std::array::from_fn(|i| surface.lights[i]);
    let (int_n, real_n) = match power {
        Power::Int(n) => (n, n as f32),
        Power::Real(n) => (0, n),
    };
    let (ka, kd, ks) = (surface.ka, surface.kd, surface.ks);
    let view = lights.first().map_or(Vec3::Z, |l| l.view);
    let RunPlanes {
        normal: [nx, ny, nz],
        albedo: [ar, ag, ab],
        spec,
        out: [or, og, ob],
    } = run;
    let len = spec.len();
    let (nx, ny, nz, ar, ag, ab) = (
        &nx[..len],
        &ny[..len],
        &nz[..len],
        &ar[..len],
        &ag[..len],
        &ab[..len],
    );
    let (or, og, ob) = (&mut or[..len], &mut og[..len], &mut ob[..len]);
    for i in 0..len {
        let inv = 1.0 / madd::<FMA>(nx[i], nx[i], madd::<FMA>(ny[i], ny[i], nz[i] * nz[i])).sqrt();
        let (ux, uy, uz) = (nx[i] * inv, ny[i] * inv, nz[i] * inv);
        let dot = |a: Vec3| madd::<FMA>(ux, a.x, madd::<FMA>(uy, a.y, uz * a.z));
        let ndv = if REFLECT { dot(view) } else { 0.0 };
        let (mut d, mut s) = (Vec3::ZERO, Vec3::ZERO);
        for light in &lights {
            let ndl = dot(light.dir);
            let lobe_cos = if REFLECT {
                madd::<FMA>(2.0 * ndl, ndv, -light.l_dot_v)
            } else {
                dot(light.half)
            };
            let spec_i = if INT {
                Power::Int(int_n).apply::<FMA>(lobe_cos)
            } else {
                Power::Real(real_n).apply::<FMA>(lobe_cos)
            };
            let spec_i = if ndl > 0.0 { spec_i } else { 0.0 };
            let diff_i = ndl.max(0.0);
            d.x = madd::<FMA>(diff_i, light.color.x, d.x);
            d.y = madd::<FMA>(diff_i, light.color.y, d.y);
            d.z = madd::<FMA>(diff_i, light.color.z, d.z);
            s.x = madd::<FMA>(spec_i, light.color.x, s.x);
            s.y = madd::<FMA>(spec_i, light.color.y, s.y);
            s.z = madd::<FMA>(spec_i, light.color.z, s.z);
        }
        let ks_i = ks * spec[i];
        or[i] = madd::<FMA>(ar[i], madd::<FMA>(kd, d.x, ka), ks_i * s.x).clamp(0.0, 1.0);
        og[i] = madd::<FMA>(ag[i], madd::<FMA>(kd, d.y, ka), ks_i * s.y).clamp(0.0, 1.0);
        ob[i] = madd::<FMA>(ab[i], madd::<FMA>(kd, d.z, ka), ks_i * s.z).clamp(0.0, 1.0);
    }
}
