//! What the shader did on one scanline or at one pixel, for a GUI's profile plot and
//! datapath inspector.
//!
//! * [`plan_row`]: the intervals a shading mode cuts a G-buffer row into, with their
//!   node positions. It runs the shader's own planner (`shading::planner`, where the
//!   runs, `adaptive-auto`'s error-bounded choice, the datapath's power-of-two cutting
//!   and the region degree policy live) and reads its plan, so the plan is the one the
//!   frame was shaded with.
//! * [`inspect_pixel`]: one pixel's interval, the exact intensities at its nodes (the
//!   shader's own node normals and exact kernel), the float polynomial through them
//!   and, for power-of-two widths, the bit-accurate run of the simulated datapath
//!   ([`crate::datapath::simulate_interval`]) with its coefficients and micro-steps.
//! * [`row_profile`]: exact against approximated intensity along a row of two frames.
//!
//! Everything here is deterministic and cheap enough to call on every click: one row
//! is planned, one interval's nodes are shaded.

use serde::Serialize;

use super::interp;
use super::plan::{RowPlan as ShaderPlan, RowPlanKind};
use super::planner;
use super::{Eval, ExactMode, Family, ShadeContext, Shading};
use crate::datapath::{IntervalRun, simulate_interval};
use crate::frame::Frame;
use crate::interval::horner;
use crate::raster::{BandDone, GRows, NO_TRIANGLE, Raster, RowIds, RunKind, row_runs};
use crate::scene::Scene;

/// How the pixels of a planned row are produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum RowShading {
    /// No pixel of the row is covered (or the row lies outside the raster, or the
    /// raster does not belong to the scene): no intervals.
    Empty,
    /// The shading parameters are invalid ([`Shading::validate`] fails): no intervals,
    /// as the shader would not run with them either.
    Invalid,
    /// A mode without polynomials (`phong`, `gouraud`, …): every run of
    /// [`Shading::runs`] is listed as one [`PlannedFill::Exact`] interval with every
    /// pixel a node. (For `gouraud` the "exact" pixels are the reference's; the mode
    /// itself interpolates vertex lighting.)
    ExactMode,
    /// `adaptive-auto` found that nodes cannot pay on this row and shaded every pixel
    /// exactly: each of its runs is one [`PlannedFill::Exact`] interval.
    ExactRow,
    /// The polynomial shader planned the row: runs too short for nodes are single
    /// exact intervals, the others are cut as the mode says.
    Planned,
}

/// How one planned interval's pixels are produced: the shader's own [`Fill`].
pub use super::Fill as PlannedFill;

/// One interval of a row: pixels `start ..= end` (t = 0 at `start`, t = 1 at `end`).
///
/// Neighbouring intervals of one run share their boundary node: the previous
/// interval's `end` is the next one's `start`, and that pixel is produced by the next
/// interval (see [`RowPlan::interval_at`]); a run's last interval also produces its
/// `end` pixel.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PlannedInterval {
    /// Pixel column of t = 0.
    pub start: u32,
    /// Pixel column of t = 1.
    pub end: u32,
    /// Polynomial (with its node set) or exact.
    pub fill: PlannedFill,
    /// Node positions in pixel-index space (pixel centres at whole numbers), t
    /// ascending, the first `start` and the last `end`: the node set's nodes for a
    /// polynomial, every pixel `start ..= end` for an exact interval.
    pub node_x: Vec<f32>,
    /// Region label of the run's first pixel, the one whose degree policy chose the
    /// node set (`adaptive`, `datapath`).
    pub region: u8,
}

impl PlannedInterval {
    /// Width in pixels from t = 0 to t = 1 (`end − start`; 0 for a one-pixel run).
    pub fn width(&self) -> u32 {
        self.end - self.start
    }
}

/// The intervals the shader uses on one row, left to right.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct RowPlan {
    /// Image row.
    pub y: u32,
    /// How the row is shaded, and so what `intervals` lists.
    pub shading: RowShading,
    /// The intervals in row order; together they tile every covered run of the row.
    pub intervals: Vec<PlannedInterval>,
}

impl RowPlan {
    /// The interval that produces pixel column `x`: `start ≤ x < end`, or `x == end`
    /// for a run's last interval. `None` where no interval covers `x` (uncovered
    /// pixel, or a row without intervals).
    pub fn interval_at(&self, x: u32) -> Option<&PlannedInterval> {
        // The last interval starting at or before x: at a shared boundary node that is
        // the later interval, which produces the pixel.
        let i = self.intervals.partition_point(|iv| iv.start <= x);
        let iv = self.intervals.get(i.checked_sub(1)?)?;
        (x <= iv.end).then_some(iv)
    }

    fn empty(y: u32, shading: RowShading) -> RowPlan {
        RowPlan {
            y,
            shading,
            intervals: Vec::new(),
        }
    }
}

/// Row `y` of `raster` as a one-row band, if it exists and its triangle ids and
/// setups fit `scene` (a raster of another mesh would index out of bounds).
fn row_view<'a>(scene: &'a Scene, raster: &'a Raster, y: u32) -> Option<BandDone<'a>> {
    let g = &raster.gbuffer;
    if y >= g.height || raster.world_normals.len() != scene.mesh.vertex_count() {
        return None;
    }
    let rows = g.rows(y, 1);
    let triangles = scene.mesh.triangles.len();
    let fits = rows.covered_range(0).all(|i| {
        let t = rows.triangle[i];
        t == NO_TRIANGLE
            || (t < triangles as u32
                && raster
                    .setups
                    .get(rows.setup[i])
                    .is_some_and(|s| (s.triangle as usize) < triangles))
    });
    fits.then(|| raster.band(&scene.mesh, y, 1))
}

/// One exact interval per run of `kind` of row 0 of `rows`.
fn exact_runs(kind: RunKind, scene: &Scene, rows: &GRows<'_>) -> Vec<PlannedInterval> {
    let range = rows.covered_range(0);
    let lo = range.start as u32;
    let mut runs = Vec::new();
    row_runs(kind, rows.row_ids(range), &scene.mesh.triangles, &mut runs);
    runs.iter()
        .map(|run| {
            let a = lo + run.start;
            exact_interval(a, a + run.len - 1, rows.region[a as usize])
        })
        .collect()
}

fn exact_interval(start: u32, end: u32, region: u8) -> PlannedInterval {
    PlannedInterval {
        start,
        end,
        fill: PlannedFill::Exact,
        node_x: (start..=end).map(|x| x as f32).collect(),
        region,
    }
}

/// The intervals that shading `scene` with `shading` uses on row `y` of a frame
/// rasterised as `raster` (e.g. `renderer.raster` after `renderer.render(scene, …,
/// shading)`).
///
/// Polynomial modes run the shader's own planner on the row, including
/// `adaptive-auto`'s decision to shade a whole row exactly ([`RowShading::ExactRow`]),
/// the power-of-two intervals of `datapath` and the per-region degree policy. Other
/// modes list every run as one exact interval ([`RowShading::ExactMode`]). A row
/// outside the raster, a raster that does not fit the scene's mesh, or invalid
/// parameters give no intervals.
pub fn plan_row(scene: &Scene, raster: &Raster, shading: &Shading, y: u32) -> RowPlan {
    if shading.validate().is_err() {
        return RowPlan::empty(y, RowShading::Invalid);
    }
    let Some(done) = row_view(scene, raster, y) else {
        return RowPlan::empty(y, RowShading::Empty);
    };
    let rows = done.rows;
    let range = rows.covered_range(0);
    if range.is_empty() {
        return RowPlan::empty(y, RowShading::Empty);
    }
    if !shading.mode().is_polynomial() {
        return RowPlan {
            y,
            shading: RowShading::ExactMode,
            intervals: exact_runs(shading.runs(), scene, &rows),
        };
    }
    let ctx = ShadeContext::new(scene, shading, &raster.world_normals);
    let mut plan = ShaderPlan::default();
    let shading = match planner::plan_row(&ctx, &done, 0, &mut plan) {
        RowPlanKind::Empty => return RowPlan::empty(y, RowShading::Empty),
        RowPlanKind::Exact => RowShading::ExactRow,
        RowPlanKind::Planned => RowShading::Planned,
    };
    RowPlan {
        y,
        shading,
        intervals: planned_intervals(rows.region, range.start as u32, &plan),
    }
}

/// The intervals of a fixed-degree polynomial mode on row `y` of any renderer's ids
/// (`row` spans the whole image row, `regions` its pixels' region labels), cut by the
/// shader's own planner: what a GPU's interval layout is checked against. `None` for
/// `adaptive-auto`, invalid parameters, and where a run's region has the degree
/// "auto", whose plans depend on the shading as well as the ids.
pub fn plan_ids_row(
    scene: &Scene,
    shading: &Shading,
    y: u32,
    row: RowIds<'_>,
    regions: &[u8],
) -> Option<RowPlan> {
    shading.validate().ok()?;
    let fits = row.triangle.len() == regions.len()
        && row.front.len() == regions.len()
        && row.depth.len() == regions.len()
        && row
            .triangle
            .iter()
            .all(|&t| t == NO_TRIANGLE || (t as usize) < scene.mesh.triangles.len());
    if !fits {
        return None;
    }
    let mut plan = ShaderPlan::default();
    let kind = planner::plan_fixed_ids(shading, row, regions, &scene.mesh.triangles, &mut plan)?;
    Some(match kind {
        RowPlanKind::Planned => RowPlan {
            y,
            shading: RowShading::Planned,
            intervals: planned_intervals(regions, 0, &plan),
        },
        _ => RowPlan::empty(y, RowShading::Empty),
    })
}

/// The shader's plan as public intervals; `lo` is the column the runs' starts are
/// relative to, `regions` the row's region labels.
fn planned_intervals(regions: &[u8], lo: u32, plan: &ShaderPlan) -> Vec<PlannedInterval> {
    let mut out = Vec::with_capacity(plan.intervals.len() + plan.runs.len());
    let mut intervals = plan.intervals.iter();
    for (run, &direct) in plan.runs.iter().zip(&plan.run_direct) {
        let a = lo + run.start;
        let region = regions.get(a as usize).copied().unwrap_or(0);
        if direct {
            out.push(exact_interval(a, a + run.len - 1, region));
            continue;
        }
        // A planned run's intervals are consecutive, the last one closing the run.
        for iv in intervals.by_ref() {
            out.push(PlannedInterval {
                start: iv.start,
                end: iv.end,
                fill: iv.fill,
                node_x: plan.nodes_of(iv).to_vec(),
                region,
            });
            if iv.closes_run {
                break;
            }
        }
    }
    out
}

/// The float polynomials through an interval's node intensities.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct PolyFit {
    /// Diffuse coefficients `[A, B, C, D]` of `p(t) = A t³ + B t² + C t + D`.
    pub diffuse: [f32; 4],
    /// Specular coefficients.
    pub specular: [f32; 4],
    /// Both polynomials at the pixel's `t`, `[diffuse, specular]`, by Horner's rule in
    /// f32 (the shader's forward differences may differ in the last bits).
    pub at_pixel: [f32; 2],
}

/// The simulated datapath on one interval: one run each for the diffuse and the
/// specular polynomial (two evaluation units in the hardware).
#[derive(Clone, Debug, Serialize)]
pub struct DatapathRuns {
    /// The diffuse intensity's run.
    pub diffuse: IntervalRun,
    /// The specular intensity's run.
    pub specular: IntervalRun,
}

impl DatapathRuns {
    /// The output values `[diffuse, specular]` of pixel `index` of the interval
    /// (`0 ..= width`, i.e. `t = index / width`).
    pub fn value_at(&self, index: u32) -> Option<[f64; 2]> {
        let d = self.diffuse.pixels.get(index as usize)?;
        let s = self.specular.pixels.get(index as usize)?;
        Some([d.value, s.value])
    }
}

/// Everything about one covered pixel's interval.
///
/// Intensities are the diffuse and specular sums over all lights before albedo and
/// specular map, as the polynomials fit them: with grey lights (every channel equal)
/// the one channel the shader fits and the `datapath` mode feeds its units; with
/// coloured lights the mean of the three channels (the shader fits each channel, so
/// the runs here are then the hardware on the mean, not bit-for-bit the frame's).
/// With `per_light` the shader fits each light on its own; the values here are for
/// all lights summed.
#[derive(Clone, Debug, Serialize)]
pub struct PixelInspection {
    /// Pixel column.
    pub x: u32,
    /// Pixel row.
    pub y: u32,
    /// How the row is shaded.
    pub row_shading: RowShading,
    /// The interval that produces the pixel ([`RowPlan::interval_at`]).
    pub interval: PlannedInterval,
    /// The pixel's index in the interval, `x − start`.
    pub index: u32,
    /// Its parameter `t = index / width` (0 for a one-pixel interval).
    pub t: f32,
    /// Exact diffuse intensity at each node of `interval.node_x`.
    pub node_diffuse: Vec<f32>,
    /// Exact specular intensity at each node.
    pub node_specular: Vec<f32>,
    /// Exact `[diffuse, specular]` at the pixel itself.
    pub exact: [f32; 2],
    /// Polynomial intervals: the float polynomials through the nodes (what the
    /// float modes evaluate). `None` for exact intervals.
    pub poly: Option<PolyFit>,
    /// Polynomial intervals of a power-of-two width from 2 to 1024: the bit-accurate
    /// datapath on the node intensities, with the mode's hardware and evaluation. In
    /// `datapath` mode (not evaluated in float) it is what the frame was shaded with;
    /// in the other modes it shows what the default hardware would make of the same
    /// interval. `None` for exact intervals and other widths (the float modes cut
    /// runs into arbitrary lengths).
    pub datapath: Option<DatapathRuns>,
}

/// The interval, node intensities, polynomials and (for power-of-two widths) the
/// simulated datapath runs behind covered pixel `(x, y)` of a frame rasterised as
/// `raster` and shaded from `scene` with `shading`. `None` for an uncovered pixel,
/// one outside the raster, or when [`plan_row`] has no interval for it.
pub fn inspect_pixel(
    scene: &Scene,
    raster: &Raster,
    shading: &Shading,
    x: u32,
    y: u32,
) -> Option<PixelInspection> {
    let done = row_view(scene, raster, y)?;
    let rows = done.rows;
    if x >= rows.width || rows.triangle[x as usize] == NO_TRIANGLE {
        return None;
    }
    let plan = plan_row(scene, raster, shading, y);
    let interval = plan.interval_at(x)?.clone();
    // Only the surface terms and the scene are used: no Gouraud set-up.
    let node_shading = if shading.mode().is_polynomial() {
        shading.clone()
    } else {
        Shading {
            family: Family::Exact(ExactMode::Phong, shading.runs()),
            ..shading.clone()
        }
    };
    let ctx = ShadeContext::new(scene, &node_shading, &raster.world_normals);
    // The nodes as the mode shades them (the `datapath` mode on its Phong unit), and
    // the pixel itself exactly, in float.
    let exact_ctx = ShadeContext::new(scene, &node_shading.in_float(), &raster.world_normals);
    let (d, s) = interp::exact_nodes(&ctx, &done, 0, &interval.node_x);
    let (pd, ps) = interp::exact_nodes(&exact_ctx, &done, 0, &[x as f32]);
    let fed = |p: &[Vec<f32>; 3], n: usize| -> Vec<f32> {
        if ctx.surface.grey {
            p[0].clone()
        } else {
            (0..n)
                .map(|i| (p[0][i] + p[1][i] + p[2][i]) * (1.0 / 3.0))
                .collect()
        }
    };
    let nodes = interval.node_x.len();
    let (node_diffuse, node_specular) = (fed(&d, nodes), fed(&s, nodes));
    let exact = [
        fed(&pd, 1).first().copied().unwrap_or_default(),
        fed(&ps, 1).first().copied().unwrap_or_default(),
    ];
    let index = x - interval.start;
    let width = interval.width();
    let t = if width == 0 {
        0.0
    } else {
        index as f32 / width as f32
    };
    let (poly, datapath) = match interval.fill {
        PlannedFill::Exact => (None, None),
        PlannedFill::Poly(set) => {
            let (cd, cs) = (
                set.coefficients(&node_diffuse),
                set.coefficients(&node_specular),
            );
            let fit = PolyFit {
                diffuse: cd,
                specular: cs,
                at_pixel: [horner(cd, t), horner(cs, t)],
            };
            // simulate_interval refuses widths the hardware cannot take (not a power of
            // two from 2 to 1024): those intervals have no run.
            let default_hardware = crate::datapath::Config::default();
            let hardware = shading.hardware().map_or(&default_hardware, |(h, _)| h);
            let eval = shading.polynomial().map_or(Eval::Fd, |p| p.eval);
            let run = |v: &[f32]| {
                let samples: Vec<f64> = v.iter().map(|&v| f64::from(v)).collect();
                simulate_interval(hardware, set, eval, &samples, width).ok()
            };
            let runs = run(&node_diffuse)
                .zip(run(&node_specular))
                .map(|(diffuse, specular)| DatapathRuns { diffuse, specular });
            (Some(fit), runs)
        }
    };
    Some(PixelInspection {
        x,
        y,
        row_shading: plan.shading,
        interval,
        index,
        t,
        node_diffuse,
        node_specular,
        exact,
        poly,
        datapath,
    })
}

/// One covered pixel of a scanline profile.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProfilePoint {
    /// Pixel column.
    pub x: u32,
    /// Luminance of the exact frame's linear RGB.
    pub exact: f32,
    /// Luminance of the approximated frame's linear RGB.
    pub approx: f32,
    /// The exact frame's `[diffuse, specular]` intensities, if it recorded them
    /// ([`Shading::record_intensities`]).
    pub exact_intensity: Option<[f32; 2]>,
    /// The approximated frame's intensities, if recorded.
    pub approx_intensity: Option<[f32; 2]>,
}

/// Exact against approximated intensity along row `y`: one point per pixel the exact
/// frame covers, left to right, with the [`visage_mesh::color::luminance`] of each frame's linear RGB
/// (and the recorded intensity planes where a frame has them). Empty when the frames'
/// sizes differ or `y` is outside them.
pub fn row_profile(exact: &Frame, approx: &Frame, y: u32) -> Vec<ProfilePoint> {
    if (exact.width, exact.height) != (approx.width, approx.height) || y >= exact.height {
        return Vec::new();
    }
    let n = exact.width as usize * exact.height as usize;
    let planes_ok =
        |f: &Frame| f.r.len() == n && f.g.len() == n && f.b.len() == n && f.triangle.len() == n;
    if !planes_ok(exact) || !planes_ok(approx) {
        return Vec::new();
    }
    let intensity = |f: &Frame, i: usize| {
        (f.diffuse.len() == n && f.specular.len() == n).then(|| [f.diffuse[i], f.specular[i]])
    };
    let row = y as usize * exact.width as usize;
    (0..exact.width)
        .filter_map(|x| {
            let i = row + x as usize;
            exact.covered(i).then(|| ProfilePoint {
                x,
                exact: visage_mesh::color::luminance(exact.r[i], exact.g[i], exact.b[i]),
                approx: visage_mesh::color::luminance(approx.r[i], approx.g[i], approx.b[i]),
                exact_intensity: intensity(exact, i),
                approx_intensity: intensity(approx, i),
            })
        })
        .collect()
}
