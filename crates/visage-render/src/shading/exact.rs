//! Exact per-pixel shading: Blinn-Phong (the reference) and the `(R·V)^n` form.
//!
//! One fused loop per run does normalisation, every light and the output, with no
//! intermediate plane. The light count, the lobe, the power's form and FMA are
//! compile-time parameters: each combination is its own loop, which the compiler
//! vectorises; `multiversion` picks AVX-512, AVX2+FMA or SSE4.1 at run time. The same
//! loop writes either final colours (the exact modes) or intensities (the nodes of the
//! polynomial modes).

use glam::Vec3;
use multiversion::multiversion;
use multiversion::target::target_cfg_f;

use super::counters::OpCounts;
use super::fastmath::{Power, madd};
use super::{LightTerm, MAX_LIGHTS, SurfaceTerms};
use crate::raster::BandDone;

/// Which specular lobe the exact shader evaluates.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Lobe {
    /// Blinn: `(N̂·H)^n`.
    Blinn,
    /// Phong: `(R·V)^n`, `R = 2(N̂·L)N̂ − L`.
    Reflect,
}

/// Where the exact loop's per-pixel result goes.
pub(crate) trait Sink {
    /// Receives element `i`'s summed diffuse and specular intensities (RGB).
    fn put<const FMA: bool>(&mut self, i: usize, diffuse: Vec3, specular: Vec3);
}

/// Final colours: `albedo·(ka + kd·Id) + ks·spec·Is`, clamped to [0, 1], and with
/// `RECORD` the mean intensities (for the diffuse and specular error metrics).
pub(crate) struct ColourSink<'a, const RECORD: bool> {
    pub albedo: [&'a [f32]; 3],
    pub spec: &'a [f32],
    pub out: [&'a mut [f32]; 3],
    pub intensity: [&'a mut [f32]; 2],
    pub k: [f32; 3],
}

impl<const RECORD: bool> Sink for ColourSink<'_, RECORD> {
    #[inline(always)]
    fn put<const FMA: bool>(&mut self, i: usize, d: Vec3, s: Vec3) {
        let [ka, kd, ks] = self.k;
        if RECORD {
            self.intensity[0][i] = (d.x + d.y + d.z) * (1.0 / 3.0);
            self.intensity[1][i] = (s.x + s.y + s.z) * (1.0 / 3.0);
        }
        let ks_i = ks * self.spec[i];
        for (c, (d, s)) in [(d.x, s.x), (d.y, s.y), (d.z, s.z)].into_iter().enumerate() {
            self.out[c][i] =
                madd::<FMA>(self.albedo[c][i], madd::<FMA>(kd, d, ka), ks_i * s).clamp(0.0, 1.0);
        }
    }
}

/// Intensities, per channel, e.g. at the nodes of an interval polynomial.
pub(crate) struct IntensitySink<'a> {
    pub diffuse: [&'a mut [f32]; 3],
    pub specular: [&'a mut [f32]; 3],
}

impl Sink for IntensitySink<'_> {
    #[inline(always)]
    fn put<const FMA: bool>(&mut self, i: usize, d: Vec3, s: Vec3) {
        (self.diffuse[0][i], self.diffuse[1][i], self.diffuse[2][i]) = (d.x, d.y, d.z);
        (
            self.specular[0][i],
            self.specular[1][i],
            self.specular[2][i],
        ) = (s.x, s.y, s.z);
    }
}

/// The exact operations of one evaluation (all lights) for the counters.
pub(crate) fn exact_ops(lobe: Lobe, power: Power, lights: usize, colour: bool) -> OpCounts {
    let lights = lights as u64;
    // The power itself is counted as one `pow` (however it is computed).
    let _ = power;
    let per_light_mul = match lobe {
        Lobe::Blinn => 6,
        Lobe::Reflect => 8,
    };
    let (combine_add, combine_mul) = if colour { (9, 9) } else { (0, 0) };
    OpCounts {
        exact_evals: 1,
        poly_evals: 0,
        add: 2 + combine_add + lights * 10,
        mul: 6 + combine_mul + lights * per_light_mul,
        div: 1,
        sqrt: 1,
        pow: lights,
        ..OpCounts::default()
    }
}

/// Exact shading of the normals `normal` (unnormalised, one per element) into `sink`.
pub(crate) fn exact_into<S: Sink>(
    lobe: Lobe,
    surface: &SurfaceTerms,
    lights: &[LightTerm],
    normal: [&[f32]; 3],
    sink: &mut S,
) {
    let power = Power::of(surface.shininess);
    dispatch(lobe, power, lights, normal, sink, false);
}

#[multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512dq+avx512bw+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn dispatch<'n, S: Sink>(
    lobe: Lobe,
    power: Power,
    lights: &[LightTerm],
    normal: [&'n [f32]; 3],
    sink: &mut S,
    scalar: bool,
) {
    macro_rules! by_lights {
        ($fma:literal, $int:literal, $reflect:literal) => {
            match (lights.len(), scalar) {
                (0, _) => kernel::<$fma, $int, $reflect, 0, false, S>(power, lights, normal, sink),
                (1, false) => {
                    kernel::<$fma, $int, $reflect, 1, false, S>(power, lights, normal, sink)
                }
                (2, false) => {
                    kernel::<$fma, $int, $reflect, 2, false, S>(power, lights, normal, sink)
                }
                (3, false) => {
                    kernel::<$fma, $int, $reflect, 3, false, S>(power, lights, normal, sink)
                }
                (_, false) => kernel::<$fma, $int, $reflect, MAX_LIGHTS, false, S>(
                    power, lights, normal, sink,
                ),
                (1, true) => {
                    kernel::<$fma, $int, $reflect, 1, true, S>(power, lights, normal, sink)
                }
                (2, true) => {
                    kernel::<$fma, $int, $reflect, 2, true, S>(power, lights, normal, sink)
                }
                (3, true) => {
                    kernel::<$fma, $int, $reflect, 3, true, S>(power, lights, normal, sink)
                }
                (_, true) => {
                    kernel::<$fma, $int, $reflect, MAX_LIGHTS, true, S>(power, lights, normal, sink)
                }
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

/// The exact kernel over a slice of normals; with `SCALAR` each pixel's index passes
/// through `black_box`, so the compiler cannot vectorise across pixels: the paper's
/// baseline, one pixel at a time with exactly the arithmetic of the vector kernel.
#[inline(always)]
fn kernel<
    const FMA: bool,
    const INT: bool,
    const REFLECT: bool,
    const N: usize,
    const SCALAR: bool,
    S: Sink,
>(
    power: Power,
    lights: &[LightTerm],
    normal: [&[f32]; 3],
    sink: &mut S,
) {
    let lights: [LightTerm; N] = std::array::from_fn(|i| lights[i]);
    let (int_n, real_n) = match power {
        Power::Int(n) => (n, n as f32),
        Power::Real(n) => (0, n),
    };
    let view = lights.first().map_or(Vec3::Z, |l| l.view);
    let [nx, ny, nz] = normal;
    let len = nx.len();
    let (nx, ny, nz) = (&nx[..len], &ny[..len], &nz[..len]);
    for i in 0..len {
        let i = if SCALAR { std::hint::black_box(i) } else { i };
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
        sink.put::<FMA>(i, d, s);
    }
}

/// Exact colours of G-buffer pixels `r` of a band into the frame band (intensities too
/// when the frame records them); `scalar` selects the paper's non-vectorised baseline.
/// The normals are interpolated a block of pixels at a time into a buffer that stays in
/// the L1 cache.
pub(crate) fn exact_colours(
    lobe: Lobe,
    surface: &SurfaceTerms,
    done: &BandDone<'_>,
    r: std::ops::Range<usize>,
    out: &mut crate::frame::FrameBand<'_>,
    scalar: bool,
) {
    const BLOCK: usize = 256;
    thread_local! {
        // Kept per thread, not zeroed on the stack at every call.
        static NORMALS: std::cell::RefCell<[[f32; BLOCK]; 3]> =
            const { std::cell::RefCell::new([[0.0; BLOCK]; 3]) };
    }
    let g = &done.rows;
    NORMALS.with_borrow_mut(|normal| {
        let mut start = r.start;
        while start < r.end {
            let r = start..(start + BLOCK).min(r.end);
            start = r.end;
            let n = r.len();
            interpolate_normals(done, r.clone(), normal);
            let [nx, ny, nz] = &*normal;
            let normal = [&nx[..n], &ny[..n], &nz[..n]];
            let albedo = [
                &g.albedo_r[r.clone()],
                &g.albedo_g[r.clone()],
                &g.albedo_b[r.clone()],
            ];
            let k = [surface.ka, surface.kd, surface.ks];
            let spec = &g.spec[r.clone()];
            let colour = [
                &mut out.r[r.clone()],
                &mut out.g[r.clone()],
                &mut out.b[r.clone()],
            ];
            if out.diffuse.is_empty() {
                let intensity = [&mut [][..], &mut [][..]];
                let mut sink = ColourSink::<false> {
                    albedo,
                    spec,
                    out: colour,
                    intensity,
                    k,
                };
                colours_into(lobe, surface, normal, &mut sink, scalar);
            } else {
                let intensity = [&mut out.diffuse[r.clone()], &mut out.specular[r]];
                let mut sink = ColourSink::<true> {
                    albedo,
                    spec,
                    out: colour,
                    intensity,
                    k,
                };
                colours_into(lobe, surface, normal, &mut sink, scalar);
            }
        }
    });
}

/// [`BandDone::normals_into`], compiled for the vector extensions at hand.
#[multiversion(targets(
    "x86_64+avx512f+avx512vl+avx512dq+avx512bw+avx2+fma",
    "x86_64+avx2+fma",
    "x86_64+sse4.1"
))]
fn interpolate_normals<'d, const N: usize>(
    done: &BandDone<'d>,
    r: std::ops::Range<usize>,
    out: &mut [[f32; N]; 3],
) {
    let [nx, ny, nz] = out;
    done.normals_into(r, [&mut nx[..], &mut ny[..], &mut nz[..]]);
}

fn colours_into<const RECORD: bool>(
    lobe: Lobe,
    surface: &SurfaceTerms,
    normal: [&[f32]; 3],
    sink: &mut ColourSink<'_, RECORD>,
    scalar: bool,
) {
    let power = Power::of(surface.shininess);
    dispatch(lobe, power, &surface.lights, normal, sink, scalar);
}
