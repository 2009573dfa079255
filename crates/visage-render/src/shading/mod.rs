//! Shading modes: fill a [`Frame`] from a rasterised G-buffer.
//!
//! Every mode produces per-pixel diffuse and specular intensities (all lights summed),
//! combined with the albedo and specular map sampled per pixel, so only the
//! intensities are approximated. The exact modes fuse both steps in one loop; the
//! polynomial modes (`interp`) shade interval nodes exactly and fill the pixels between.

mod auto;
mod counters;
mod exact;
pub mod fastmath;
mod gouraud;
pub mod inspect;
mod interp;
mod nodes;
mod plan;
mod planner;

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

pub use crate::interval::{Eval, NodeSet};
pub use auto::{AutoCost, EXACT_RUN_PX, PlanCosts, interval_error};
pub use counters::{CostModel, OpCounts};
pub use exact::Lobe;
pub use plan::Fill;
pub use planner::fixed_set;

use crate::frame::{Frame, FrameBand};
use crate::raster::{BandDone, GRows, NO_TRIANGLE, Raster, RunKind, band_rows};
use crate::scene::Scene;

/// The shading modes of `design.md`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum ShadingMode {
    /// Exact per-pixel Blinn-Phong, normal renormalised per pixel: the reference.
    Phong,
    /// The same exact shading one pixel at a time, not vectorised: the paper's
    /// baseline, with the arithmetic and power method of `phong` (so the same image).
    PhongScalar,
    /// Exact per-pixel with the reflection vector, `(R·V)^n`.
    PhongReflect,
    /// Lighting at the vertices, interpolated across triangles: the cost floor.
    Gouraud,
    /// Exact at interval ends, linear between.
    Linear,
    /// Exact at t = 0, 1/2, 1.
    Quadratic,
    /// Exact at four nodes (set 1 by default).
    Cubic,
    /// The paper: degree by region (2 in regions 2, 4, 7, 3 elsewhere).
    Adaptive,
    /// Degree and interval length per interval, to meet an error tolerance.
    AdaptiveAuto,
    /// `adaptive` through the bit-accurate simulation of the paper's hardware
    /// (`crate::datapath`): fixed-point node intensities, shift-and-add coefficients,
    /// Horner or forward-difference units; power-of-two intervals.
    Datapath,
}

impl ShadingMode {
    /// Every mode, in documentation order.
    pub const ALL: [ShadingMode; 10] = [
        ShadingMode::Phong,
        ShadingMode::PhongScalar,
        ShadingMode::PhongReflect,
        ShadingMode::Gouraud,
        ShadingMode::Linear,
        ShadingMode::Quadratic,
        ShadingMode::Cubic,
        ShadingMode::Adaptive,
        ShadingMode::AdaptiveAuto,
        ShadingMode::Datapath,
    ];

    /// The mode's command-line name.
    pub fn name(self) -> &'static str {
        match self {
            ShadingMode::Phong => "phong",
            ShadingMode::PhongScalar => "phong-scalar",
            ShadingMode::PhongReflect => "phong-reflect",
            ShadingMode::Gouraud => "gouraud",
            ShadingMode::Linear => "linear",
            ShadingMode::Quadratic => "quadratic",
            ShadingMode::Cubic => "cubic",
            ShadingMode::Adaptive => "adaptive",
            ShadingMode::AdaptiveAuto => "adaptive-auto",
            ShadingMode::Datapath => "datapath",
        }
    }

    /// The runs the mode's intervals live in unless told otherwise: surface runs for
    /// `adaptive-auto`, whose error bound sees the triangle edges they cross; the
    /// paper's triangle spans for the others.
    pub fn default_runs(self) -> RunKind {
        match self {
            ShadingMode::AdaptiveAuto => RunKind::Surface,
            _ => RunKind::Triangle,
        }
    }

    /// True for the modes that fit interval polynomials.
    pub fn is_polynomial(self) -> bool {
        matches!(
            self,
            ShadingMode::Linear
                | ShadingMode::Quadratic
                | ShadingMode::Cubic
                | ShadingMode::Adaptive
                | ShadingMode::AdaptiveAuto
                | ShadingMode::Datapath
        )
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

impl LightTerm {
    /// Channel `channel` (0 red, 1 green, 2 blue) of the light as the bit-accurate
    /// Phong unit holds it.
    pub fn phong_light(&self, channel: usize) -> crate::datapath::PhongLight {
        let v = |v: Vec3| v.to_array().map(f64::from);
        crate::datapath::PhongLight {
            dir: v(self.dir),
            half: v(self.half),
            intensity: f64::from(self.color[channel.min(2)]),
        }
    }
}

/// The bit-accurate Phong unit that shades channel `channel` of `lights` (a frame's,
/// or some of them) with shininess `shininess`.
pub fn phong_unit(
    config: &crate::datapath::Config,
    lights: &[LightTerm],
    shininess: f32,
    channel: usize,
) -> crate::datapath::PhongDatapath {
    let lights: Vec<_> = lights.iter().map(|l| l.phong_light(channel)).collect();
    crate::datapath::PhongDatapath::new(config, &lights, f64::from(shininess))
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
    /// Every light is grey (r = g = b): one intensity channel serves all three.
    pub grey: bool,
}

impl SurfaceTerms {
    /// Sum over lights of the brightest channel: what error estimates in LSB scale by.
    pub fn light_sum(&self) -> f32 {
        self.lights.iter().map(|l| l.color.max_element()).sum()
    }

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
            grey: scene
                .lights
                .iter()
                .all(|l| l.color.x == l.color.y && l.color.y == l.color.z),
        }
    }
}

/// A polynomial degree chosen for a region.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Degree {
    /// Linear.
    One,
    /// Quadratic.
    Two,
    /// Cubic (the configured node set).
    Three,
    /// Chosen per interval as in `adaptive-auto`.
    Auto,
}

impl Degree {
    /// Every degree, in menu order.
    pub const ALL: [Degree; 4] = [Degree::One, Degree::Two, Degree::Three, Degree::Auto];

    /// Its name in overrides, tables and menus: `1`, `2`, `3` or `auto`.
    pub fn key(self) -> &'static str {
        match self {
            Degree::One => "1",
            Degree::Two => "2",
            Degree::Three => "3",
            Degree::Auto => "auto",
        }
    }

    /// The degree named `key` (see [`Degree::key`]).
    pub fn parse(key: &str) -> Option<Degree> {
        Degree::ALL.into_iter().find(|d| d.key() == key.trim())
    }
}

/// The degree `adaptive` uses in each region (index = region id, 0 = outside).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct DegreePolicy(pub [Degree; 8]);

impl DegreePolicy {
    /// The paper's rule: degree 2 in regions 2, 4 and 7 (the flattest), 3 elsewhere.
    pub const PAPER: DegreePolicy = DegreePolicy([
        Degree::Three,
        Degree::Three,
        Degree::Two,
        Degree::Three,
        Degree::Two,
        Degree::Three,
        Degree::Three,
        Degree::Two,
    ]);

    /// The degree for a region id (unknown ids count as outside).
    pub fn degree(&self, region: u8) -> Degree {
        self.0.get(region as usize).copied().unwrap_or(self.0[0])
    }

    /// This policy with overrides such as `nose=2,cheeks=auto,7=3` (regions by key,
    /// name or id; degrees 1, 2, 3 or auto).
    pub fn with_overrides(mut self, spec: &str) -> Result<DegreePolicy, String> {
        for part in spec.split(',').filter(|p| !p.trim().is_empty()) {
            let (region, degree) = part.split_once('=').ok_or_else(|| {
                format!("degree override '{part}' must be REGION=DEGREE, e.g. nose=2")
            })?;
            let region = crate::region::Region::parse(region).ok_or_else(|| {
                format!(
                    "unknown region '{}' (expected outside, nose, forehead, eyes, cheeks, lips, chin, jaw or 0–7)",
                    region.trim()
                )
            })?;
            let degree = Degree::parse(degree).ok_or_else(|| {
                format!(
                    "unknown degree '{}' (expected 1, 2, 3 or auto)",
                    degree.trim()
                )
            })?;
            self.0[region.id() as usize] = degree;
        }
        Ok(self)
    }
}

impl Default for DegreePolicy {
    fn default() -> Self {
        DegreePolicy::PAPER
    }
}

/// A shading mode with its parameters.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Shading {
    /// The mode.
    pub mode: ShadingMode,
    /// Interval length in pixels (a power of two) for the fixed-degree modes.
    pub interval: u32,
    /// Node set of degree 3.
    pub nodes: NodeSet,
    /// Polynomial evaluation.
    pub eval: Eval,
    /// What intervals live in ([`ShadingMode::default_runs`] unless chosen; files
    /// from before the choice was saved read as triangle runs, as they were shaded).
    #[serde(default)]
    pub runs: RunKind,
    /// One polynomial per light instead of one through the summed nodes.
    pub per_light: bool,
    /// `adaptive-auto`: the longest interval tried.
    pub max_interval: u32,
    /// `adaptive-auto`: the error bound, in 8-bit LSB of linear intensity.
    pub tolerance_lsb: f32,
    /// `adaptive-auto`: what its choice between nodes and exact shading minimises.
    pub auto_cost: AutoCost,
    /// `adaptive` and `datapath`: degree per region.
    pub policy: DegreePolicy,
    /// `datapath`: word widths and units of the simulated hardware.
    pub datapath: crate::datapath::Config,
    /// `datapath`: evaluate the same intervals in float instead (the reference the
    /// hardware's rounding is measured against).
    pub datapath_float: bool,
    /// Also write the diffuse and specular intensity planes of the frame (for their
    /// error metrics); off by default, as they cost memory bandwidth.
    pub record_intensities: bool,
}

impl Shading {
    /// `mode` with the default parameters (w = 16, node set 1, forward differences,
    /// the mode's runs, 64 px and 0.5 LSB for `adaptive-auto`, the paper's region rule).
    pub fn new(mode: ShadingMode) -> Shading {
        Shading {
            mode,
            interval: 16,
            nodes: NodeSet::Set1,
            eval: Eval::Fd,
            runs: mode.default_runs(),
            per_light: false,
            max_interval: 64,
            tolerance_lsb: 0.5,
            auto_cost: AutoCost::Measured,
            policy: DegreePolicy::PAPER,
            datapath: crate::datapath::Config::default(),
            datapath_float: false,
            record_intensities: false,
        }
    }

    /// Checks the parameters: interval lengths must be powers of two from 2 to 1024,
    /// the tolerance positive.
    pub fn validate(&self) -> Result<(), String> {
        for (name, w) in [
            ("interval", self.interval),
            ("max-interval", self.max_interval),
        ] {
            if !w.is_power_of_two() || !(2..=1024).contains(&w) {
                return Err(format!(
                    "--{name} must be a power of two from 2 to 1024, got {w}"
                ));
            }
        }
        self.datapath.validate().map_err(|e| e.to_string())?;
        if !(self.tolerance_lsb.is_finite() && self.tolerance_lsb > 0.0) {
            return Err(format!(
                "--tolerance must be a positive number of LSB, got {}",
                self.tolerance_lsb
            ));
        }
        Ok(())
    }
}

impl From<ShadingMode> for Shading {
    fn from(mode: ShadingMode) -> Shading {
        Shading::new(mode)
    }
}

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
    /// `datapath`: where every interval through the simulated hardware is logged
    /// (node intensities and width), for the RTL's vectors.
    pub(crate) interval_sink: Option<&'a dyn IntervalSink>,
}

impl<'a> ShadeContext<'a> {
    /// Prepares shading `scene` as `shading` says; `world_normals` are the raster's.
    pub fn new(scene: &'a Scene, shading: &Shading, world_normals: &[Vec3]) -> ShadeContext<'a> {
        let surface = SurfaceTerms::of(scene);
        let triangle_light = if shading.mode == ShadingMode::Gouraud {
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
        let exact_frame = shading.mode == ShadingMode::AdaptiveAuto
            && !auto::PlanCosts::of(shading.auto_cost, surface.lights.len(), shading.eval)
                .can_pay();
        let phong_cycles = if shading.mode == ShadingMode::Datapath {
            shading
                .datapath
                .phong_cycles_per_pixel(surface.lights.len(), surface.shininess)
        } else {
            0
        };
        let phong_units = if shading.mode == ShadingMode::Datapath && !shading.datapath_float {
            let channels = if surface.grey { 1 } else { 3 };
            let groups: Vec<&[LightTerm]> = if shading.per_light {
                surface.lights.chunks(1).collect()
            } else {
                vec![&surface.lights[..]]
            };
            groups
                .into_iter()
                .map(|lights| {
                    (0..channels)
                        .map(|c| phong_unit(&shading.datapath, lights, surface.shininess, c))
                        .collect()
                })
                .collect()
        } else {
            Vec::new()
        };
        ShadeContext {
            phong_cycles,
            phong_units,
            mode: shading.mode,
            settings: shading.clone(),
            surface,
            scene,
            light_sum,
            triangle_light,
            exact_frame,
            interval_sink: None,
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
/// to [`crate::datapath::shade_interval`]: the RTL flow takes a real frame's intervals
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
fn combine_grey<'a>(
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
fn combine<'a>(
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn degree_overrides_change_only_their_regions_and_bad_ones_are_named() {
        let p = DegreePolicy::PAPER
            .with_overrides("nose=2, cheeks=auto,7=1")
            .expect("valid");
        assert_eq!(p.degree(1), Degree::Two);
        assert_eq!(p.degree(4), Degree::Auto);
        assert_eq!(p.degree(7), Degree::One);
        assert_eq!(p.degree(2), Degree::Two);
        assert_eq!(p.degree(3), Degree::Three);
        assert_eq!(
            DegreePolicy::PAPER.with_overrides(""),
            Ok(DegreePolicy::PAPER)
        );
        assert!(DegreePolicy::PAPER.with_overrides("ears=2").is_err());
        assert!(DegreePolicy::PAPER.with_overrides("nose=5").is_err());
        assert!(DegreePolicy::PAPER.with_overrides("nose").is_err());
    }
}
