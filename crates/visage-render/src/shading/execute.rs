//! The executors: shading a band of rows, a stored raster, or a frame with its
//! intervals reported to a sink, by runs of covered pixels.

use glam::Vec3;
use rayon::prelude::*;

use crate::frame::{Frame, FrameBand};
use crate::raster::{BandDone, GRows, NO_TRIANGLE, Raster, band_rows};
use crate::scene::Scene;

use super::{
    AutoParams, Family, LightTerm, Lobe, NodeSet, OpCounts, Polynomial, Shading, ShadingMode,
    SurfaceTerms, auto, exact, fastmath, gouraud, interp, phong_unit,
};

/// Everything shading needs that is constant over a frame.
pub struct ShadeContext<'a> {
    /// The active mode.
    pub mode: ShadingMode,
    /// Its parameters.
    pub settings: Shading,
    /// Lights and material constants.
    pub surface: SurfaceTerms,
    /// The scene being shaded.
    pub scene: &'a Scene,
    /// Sum over lights of the brightest channel (scales error estimates).
    pub light_sum: f32,
    /// Gouraud's intensities per triangle: diffuse and specular at corner 0 and their
    /// changes towards corners 1 and 2 (`I = I0 + b1·ΔI1 + b2·ΔI2`).
    triangle_light: Vec<[Vec3; 6]>,
    /// `adaptive-auto` whose cost model says nodes cannot pay on any run, however
    /// long: the frame is shaded as `phong`, without planning a row.
    exact_frame: bool,
    /// `datapath`: cycles of the Phong unit per node (from its schedule, computed once
    /// per frame); 0 in the other modes.
    pub(crate) phong_cycles: u64,
    /// `datapath` (not `datapath_float`): the bit-accurate Phong unit that shades the
    /// nodes and the exactly shaded pixels, per light group (all lights, or one each
    /// with `per_light`) and colour channel (one where the lights are grey).
    pub(crate) phong_units: Vec<Vec<crate::datapath::PhongDatapath>>,
    /// `datapath`: the coefficient and evaluation units its polynomial intervals go
    /// through, set up once for the frame.
    pub(crate) interval_datapath: Option<crate::datapath::IntervalDatapath>,
    /// `datapath`: where every interval through the simulated hardware is logged
    /// (node intensities and width), for the RTL's vectors.
    pub(crate) interval_sink: Option<&'a dyn IntervalSink>,
    /// The mode's node placement and evaluation (the defaults for an exact mode, which
    /// reads none of it), resolved once for the per-row loops.
    pub(crate) poly: Polynomial,
    /// The interval planner's parameters (the defaults where the mode plans nothing).
    pub(crate) auto: AutoParams,
}

impl<'a> ShadeContext<'a> {
    /// Prepares shading `scene` as `shading` says; `world_normals` are the raster's.
    pub fn new(scene: &'a Scene, shading: &Shading, world_normals: &[Vec3]) -> ShadeContext<'a> {
        let surface = SurfaceTerms::of(scene);
        let mode = shading.mode();
        let triangle_light = if mode == ShadingMode::Gouraud {
            let vertex = gouraud::vertex_intensities(world_normals, &surface);
            let at = |v: u32| vertex.get(v as usize).copied().unwrap_or_default();
            scene
                .mesh
                .triangles
                .iter()
                .map(|t| {
                    let [l0, l1, l2] = t.map(at);
                    [
                        l0.0,
                        l1.0 - l0.0,
                        l2.0 - l0.0,
                        l0.1,
                        l1.1 - l0.1,
                        l2.1 - l0.1,
                    ]
                })
                .collect()
        } else {
            Vec::new()
        };
        let light_sum = surface.light_sum();
        let exact_frame = match &shading.family {
            Family::AdaptiveAuto(auto, poly) => {
                !auto::PlanCosts::of(auto.cost, surface.lights.len(), poly.eval).can_pay()
            }
            _ => false,
        };
        let phong_cycles = shading.hardware().map_or(0, |(hardware, _)| {
            hardware.phong_cycles_per_pixel(surface.lights.len(), surface.shininess)
        });
        let phong_units = if let Family::Datapath {
            hardware,
            float: false,
            poly,
            ..
        } = &shading.family
        {
            let channels = if surface.grey { 1 } else { 3 };
            let groups: Vec<&[LightTerm]> = if poly.per_light {
                surface.lights.chunks(1).collect()
            } else {
                vec![&surface.lights[..]]
            };
            groups
                .into_iter()
                .map(|lights| {
                    (0..channels)
                        .map(|c| phong_unit(hardware, lights, surface.shininess, c))
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        let interval_datapath = shading
            .hardware()
            .map(|(hardware, _)| crate::datapath::IntervalDatapath::new(hardware));
        ShadeContext {
            phong_cycles,
            phong_units,
            interval_datapath,
            mode,
            settings: shading.clone(),
            surface,
            scene,
            light_sum,
            triangle_light,
            exact_frame,
            interval_sink: None,
            poly: shading.polynomial_or_default(),
            auto: shading.auto_or_default(),
        }
    }
}

/// Shades the covered pixels of one band of G-buffer rows into the matching frame
/// band (already [`prepared`](FrameBand::prepare)). Returns the operations it took.
pub fn shade_band(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    out: &mut FrameBand<'_>,
) -> OpCounts {
    let rows = &done.rows;
    let mut counts = OpCounts::default();
    if ctx.mode.is_polynomial() && !ctx.exact_frame {
        thread_local! {
            static SCRATCH: std::cell::RefCell<Option<interp::PolyScratch>> = const { std::cell::RefCell::new(None) };
        }
        SCRATCH.with(|cell| {
            let mut slot = cell.borrow_mut();
            let scratch = slot.get_or_insert_with(|| interp::PolyScratch::new(rows.width as usize));
            scratch.fit(rows.width as usize);
            for row in 0..rows.rows {
                interp::poly_row(ctx, done, row, out, scratch, &mut counts);
            }
        });
        return counts;
    }
    let power = fastmath::Power::of(ctx.surface.shininess);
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
            let px = (b - a) as u64;
            let lights = ctx.surface.lights.len();
            match ctx.mode {
                ShadingMode::Phong | ShadingMode::PhongReflect | ShadingMode::AdaptiveAuto => {
                    let lobe = if ctx.mode != ShadingMode::PhongReflect {
                        Lobe::Blinn
                    } else {
                        Lobe::Reflect
                    };
                    exact::exact_colours(lobe, &ctx.surface, done, a..b, out, false);
                    counts.accumulate(&exact::exact_ops(lobe, power, lights, true).times(px));
                }
                ShadingMode::PhongScalar => {
                    exact::exact_colours(Lobe::Blinn, &ctx.surface, done, a..b, out, true);
                    counts
                        .accumulate(&exact::exact_ops(Lobe::Blinn, power, lights, true).times(px));
                }
                _ => gouraud_run(ctx, rows, a, b, out, &mut counts),
            }
        }
    }
    counts
}

/// Shades every covered pixel of a stored raster into `frame` (resized and prepared
/// here), band by band in parallel. Returns the operations it took and the CPU time of
/// the shading itself, summed over bands.
pub fn shade(
    raster: &Raster,
    scene: &Scene,
    shading: &Shading,
    frame: &mut Frame,
) -> (OpCounts, std::time::Duration) {
    shade_with_sink(raster, scene, shading, frame, None)
}

/// Receives every polynomial interval the `datapath` mode shades, as the mode hands it
/// to [`crate::datapath::IntervalDatapath::shade`]: the RTL flow takes a real frame's intervals
/// as co-simulation vectors through it. Called from the shading threads.
pub trait IntervalSink: Sync {
    /// One interval of node set `set`, its diffuse and specular node intensities, over
    /// `2^k` pixels of which `count` are written.
    fn interval(&self, set: NodeSet, nodes: [&[f32]; 2], k: u32, count: usize);
}

/// [`shade`], handing the `datapath` mode's intervals to `sink` when given.
pub fn shade_with_sink(
    raster: &Raster,
    scene: &Scene,
    shading: &Shading,
    frame: &mut Frame,
    sink: Option<&dyn IntervalSink>,
) -> (OpCounts, std::time::Duration) {
    let g = &raster.gbuffer;
    let mut ctx = ShadeContext::new(scene, shading, &raster.world_normals);
    ctx.interval_sink = sink;
    frame.resize(g.width, g.height, shading.record_intensities);
    let counts: Vec<(OpCounts, std::time::Duration)> = frame
        .bands_mut(band_rows(g.width), scene.background)
        .into_par_iter()
        .map(|mut band| {
            let done = raster.band(&scene.mesh, band.y0, band_rows(g.width));
            band.prepare(&done.rows, scene.background);
            let t = std::time::Instant::now();
            let c = shade_band(&ctx, &done, &mut band);
            (c, t.elapsed())
        })
        .collect();
    let mut total = OpCounts::default();
    let mut time = std::time::Duration::ZERO;
    for (c, d) in &counts {
        total.accumulate(c);
        time += *d;
    }
    (total, time)
}

/// [`combine`] for grey lights: one intensity plane each for diffuse and specular
/// serves all three channels, so the pixels are coloured in a single pass.
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(super) fn combine_grey<'a>(
    k: [f32; 3],
    albedo: [&'a [f32]; 3],
    spec: &'a [f32],
    d: &'a [f32],
    s: &'a [f32],
    out: [&'a mut [f32]; 3],
    intensity: [&'a mut [f32]; 2],
) {
    let [ka, kd, ks] = k;
    let n = spec.len();
    let [od, os] = intensity;
    if !od.is_empty() {
        od[..n].copy_from_slice(&d[..n]);
        os[..n].copy_from_slice(&s[..n]);
    }
    let [or, og, ob] = out;
    let (or, og, ob) = (&mut or[..n], &mut og[..n], &mut ob[..n]);
    let (ar, ag, ab, d, s) = (
        &albedo[0][..n],
        &albedo[1][..n],
        &albedo[2][..n],
        &d[..n],
        &s[..n],
    );
    for i in 0..n {
        let lit = ka + kd * d[i];
        let shine = ks * spec[i] * s[i];
        or[i] = (ar[i] * lit + shine).clamp(0.0, 1.0);
        og[i] = (ag[i] * lit + shine).clamp(0.0, 1.0);
        ob[i] = (ab[i] * lit + shine).clamp(0.0, 1.0);
    }
}

/// Colours from intensity planes: `albedo·(ka + kd·Id) + ks·spec·Is`, clamped, and the
/// mean intensities.
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(super) fn combine<'a>(
    k: [f32; 3],
    albedo: [&'a [f32]; 3],
    spec: &'a [f32],
    d: [&'a [f32]; 3],
    s: [&'a [f32]; 3],
    out: [&'a mut [f32]; 3],
    intensity: [&'a mut [f32]; 2],
) {
    let [ka, kd, ks] = k;
    let n = spec.len();
    let [mean_d, mean_s] = intensity;
    // Intensities only when the frame records them.
    if !mean_d.is_empty() {
        let (mean_d, mean_s) = (&mut mean_d[..n], &mut mean_s[..n]);
        let (d0, d1, d2, s0, s1, s2) = (
            &d[0][..n],
            &d[1][..n],
            &d[2][..n],
            &s[0][..n],
            &s[1][..n],
            &s[2][..n],
        );
        for i in 0..n {
            mean_d[i] = (d0[i] + d1[i] + d2[i]) * (1.0 / 3.0);
            mean_s[i] = (s0[i] + s1[i] + s2[i]) * (1.0 / 3.0);
        }
    }
    for (c, o) in out.into_iter().enumerate() {
        let (o, alb, d, s, spec) = (
            &mut o[..n],
            &albedo[c][..n],
            &d[c][..n],
            &s[c][..n],
            &spec[..n],
        );
        for i in 0..n {
            o[i] = (alb[i] * (ka + kd * d[i]) + ks * spec[i] * s[i]).clamp(0.0, 1.0);
        }
    }
}

#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn gouraud_run<'s, 'g, 'o>(
    ctx: &ShadeContext<'s>,
    g: &GRows<'g>,
    a: usize,
    b: usize,
    out: &mut FrameBand<'o>,
    counts: &mut OpCounts,
) {
    let (ka, kd, ks) = (ctx.surface.ka, ctx.surface.kd, ctx.surface.ks);
    let mut start = a;
    while start < b {
        // One triangle at a time: its vertex intensities are loaded once.
        let t = g.triangle[start];
        let mut end = start + 1;
        while end < b && g.triangle[end] == t {
            end += 1;
        }
        let [d0, d1, d2, s0, s1, s2] = ctx
            .triangle_light
            .get(t as usize)
            .copied()
            .unwrap_or_default();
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
        let colour = |k: usize| {
            let (b1, b2) = (b1s[k], b2s[k]);
            let diffuse = d0 + d1 * b1 + d2 * b2;
            let specular = s0 + s1 * b1 + s2 * b2;
            (diffuse, specular)
        };
        for k in 0..n {
            let (diffuse, specular) = colour(k);
            let specular = specular * (ks * spec[k]);
            let lit = Vec3::splat(ka) + kd * diffuse;
            or[k] = (ar[k] * lit.x + specular.x).clamp(0.0, 1.0);
            og[k] = (ag[k] * lit.y + specular.y).clamp(0.0, 1.0);
            ob[k] = (ab[k] * lit.z + specular.z).clamp(0.0, 1.0);
        }
        // Intensities, when recorded, in their own loop so the colour loop stays simple.
        if !out.diffuse.is_empty() {
            let (mean_d, mean_s) = (&mut out.diffuse[start..end], &mut out.specular[start..end]);
            for k in 0..n.min(mean_d.len()).min(mean_s.len()) {
                let (diffuse, specular) = colour(k);
                mean_d[k] = (diffuse.x + diffuse.y + diffuse.z) * (1.0 / 3.0);
                mean_s[k] = (specular.x + specular.y + specular.z) * (1.0 / 3.0);
            }
        }
        start = end;
    }
    let px = (b - a) as u64;
    counts.add += px * 15;
    counts.mul += px * 21;
}
