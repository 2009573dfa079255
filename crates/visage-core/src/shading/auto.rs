//! `adaptive-auto`: per interval, the degree and length that meet an error tolerance
//! (in 8-bit LSB of linear intensity) with the fewest exact evaluations.
//!
//! The bound of an interval has two parts. The normal's turn across it bounds the
//! error of a polynomial through the intensities of a smoothly turning normal
//! (`paper.md` §5). Then the G-buffer's normals at every pixel are compared with the
//! same polynomial through the node normals: where the normal field kinks at triangle
//! edges (surface runs cross them) or bends more than a polynomial can follow, that
//! residual times the intensity's slope with respect to the normal is added. An
//! interval is also never laid across the terminator of any light.

use std::fmt;
use std::str::FromStr;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::ShadeContext;
use super::plan::RowPlan;
use super::poly::{Eval, NodeSet, horner};
use crate::raster::BandDone;

/// Runs shorter than this are shaded exactly, in one pass with their neighbours: the
/// bookkeeping of nodes and intervals would cost more than it saves.
pub(crate) const DIRECT_RUN_PX: u32 = 12;
/// Within a planned run, stretches this short are shaded exactly.
const EXACT_RUN_PX: u32 = 3;

/// What `adaptive-auto` minimises when it chooses between exact shading and nodes.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum AutoCost {
    /// Time as measured on this implementation (the default): polynomials are used
    /// only where they are faster than the vectorised exact shader, so the mode is
    /// never slower than `phong`.
    #[default]
    Measured,
    /// The operation counts of a scalar shader (the paper's setting, and the
    /// hardware's): nodes pay from a few pixels on.
    Ops,
}

impl fmt::Display for AutoCost {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            AutoCost::Measured => "measured",
            AutoCost::Ops => "ops",
        })
    }
}

impl FromStr for AutoCost {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "measured" => Ok(AutoCost::Measured),
            "ops" => Ok(AutoCost::Ops),
            other => Err(format!(
                "unknown cost model '{other}' (expected measured or ops)"
            )),
        }
    }
}

/// Costs the planner weighs, in one unit (ns for `measured`, exact evaluations for
/// `ops`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct PlanCosts {
    /// One pixel shaded exactly, all lights, colour written.
    exact_px: f32,
    /// One pixel from polynomials, colour written.
    poly_px: f32,
    /// One node: its normal, its exact intensities.
    node: f32,
    /// Coefficients and set-up of one interval.
    interval: f32,
    /// Planning, per pixel of a planned row.
    plan_px: f32,
}

impl PlanCosts {
    /// The costs of `model` for `lights` lights and evaluation `eval`.
    ///
    /// `measured`: single-thread profiles of a 2048² close-up of the default face
    /// (AVX-512, three lights; `perf` and per-phase timers): the colour pass that
    /// every mode shares costs about 2.6 ns/px (loads of albedo and specular map, the
    /// frame's stores to memory), the Blinn-Phong arithmetic 0.45 ns/px per light;
    /// a node about 8 ns plus 1.1 ns per light, an interval's coefficients 13 ns,
    /// Horner 0.5 ns/px and the eight-lane forward differences 1.4 ns/px.
    pub(crate) fn of(model: AutoCost, lights: usize, eval: Eval) -> PlanCosts {
        let lights = lights as f32;
        match model {
            AutoCost::Measured => PlanCosts {
                exact_px: 2.6 + 0.45 * lights,
                poly_px: 2.6
                    + match eval {
                        Eval::Horner => 0.5,
                        Eval::Fd => 1.4,
                    },
                node: 8.0 + 1.1 * lights,
                interval: 13.0,
                plan_px: 3.0,
            },
            AutoCost::Ops => PlanCosts {
                exact_px: 1.0,
                poly_px: 0.04,
                node: 1.0,
                interval: 0.3,
                plan_px: 0.0,
            },
        }
    }

    /// Whether planning a row of `covered` pixels in `spans` spans can beat shading
    /// it exactly: the best case, every run cut into cubic intervals of the longest
    /// length, planned for nothing extra.
    pub(crate) fn row_pays(&self, spans: u32, covered: u32, max_interval: u32) -> bool {
        if spans == 0 {
            return false;
        }
        let mean_run = covered as f32 / spans as f32;
        let len = mean_run.min(max_interval as f32).max(1.0);
        let best = self.poly_px
            + self.plan_px
            + (3.0 * self.node + self.interval) / len
            + self.node / mean_run;
        best < self.exact_px
    }

    /// Cost per pixel of an interval of `len` pixels with `degree + 1` nodes (one
    /// shared with the previous interval), relative to shading it exactly.
    fn interval_px(&self, degree: f32, len: f32) -> f32 {
        ((degree * self.node + self.interval) / len + self.poly_px) / self.exact_px
    }
}

/// Worst-case error of an interval polynomial in intensity units, for a normal turn of
/// `theta` radians across the interval and shininess `n` (`paper.md` §5): diffuse and
/// specular parts.
pub fn interval_error(set: NodeSet, theta: f32, n: f32) -> (f32, f32) {
    let t2 = theta * theta;
    match set {
        NodeSet::Linear => (t2 / 8.0, n * t2 / 8.0),
        NodeSet::Quadratic => (0.008 * t2 * theta, 0.011 * n * n.sqrt() * t2 * theta),
        NodeSet::Set1 | NodeSet::Set2 => (0.0011 * t2 * t2, 0.0037 * n * n * t2 * t2),
        NodeSet::Equispaced => (0.0005 * t2 * t2, 0.0017 * n * n * t2 * t2),
    }
}

/// The estimated error in 8-bit LSB of the final (linear) colour.
fn error_lsb(ctx: &ShadeContext<'_>, set: NodeSet, theta: f32) -> f32 {
    let (d, s) = interval_error(set, theta, ctx.surface.shininess);
    255.0 * ctx.light_sum * (ctx.surface.kd * d + ctx.surface.ks * s)
}

/// The angle between two unit vectors from their chord `c = |a − b|`:
/// `θ = 2·asin(c/2) ≈ c·(1 + c²/24)`, within 0.1 % up to a radian (no `acos` call).
fn turn_angle(a: Vec3, b: Vec3) -> f32 {
    let c = (a - b).length();
    c * (1.0 + c * c / 24.0)
}

/// What the bound reads of one run: unit normals and lit-light bits per pixel.
struct RunNormals<'b, 'd> {
    done: &'b BandDone<'d>,
    /// G-buffer index of the row's first pixel, and its pixel-centre row.
    row_start: usize,
    yc: f32,
    /// First pixel column of the run.
    a: u32,
    /// Unit normal per pixel.
    unit: Vec<Vec3>,
    /// Per pixel, the number of changes of the lit-light bits from the run's start:
    /// an interval crosses no terminator when it is the same at both ends.
    terminators: Vec<u32>,
    /// Per pixel, the largest `N̂·H` over the lights.
    max_half: Vec<f32>,
}

impl<'b, 'd> RunNormals<'b, 'd> {
    fn of(ctx: &ShadeContext<'_>, done: &'b BandDone<'d>, row: u32, a: u32, last: u32) -> Self {
        let g = &done.rows;
        let row_start = row as usize * g.width as usize;
        let n = (last - a + 1) as usize;
        let (mut unit, mut terminators, mut max_half) = (
            Vec::with_capacity(n),
            Vec::with_capacity(n),
            Vec::with_capacity(n),
        );
        let mut previous = None;
        let mut changes = 0;
        for x in a..=last {
            let i = row_start + x as usize;
            let u = Vec3::new(g.nx[i], g.ny[i], g.nz[i]).normalize_or_zero();
            let lit = ctx
                .surface
                .lights
                .iter()
                .fold(0u32, |bits, l| (bits << 1) | u32::from(u.dot(l.dir) > 0.0));
            changes += u32::from(previous.is_some_and(|p| p != lit));
            previous = Some(lit);
            unit.push(u);
            terminators.push(changes);
            max_half.push(
                ctx.surface
                    .lights
                    .iter()
                    .map(|l| u.dot(l.half))
                    .fold(0.0, f32::max),
            );
        }
        RunNormals {
            done,
            row_start,
            yc: (g.y0 + row) as f32 + 0.5,
            a,
            unit,
            terminators,
            max_half,
        }
    }

    fn at(&self, x: u32) -> Vec3 {
        self.unit[(x - self.a) as usize]
    }

    /// The unit normal at a node, as the shader evaluates it.
    fn at_node(&self, mesh: &crate::mesh::Mesh, x: f32) -> Vec3 {
        if x.fract() == 0.0 {
            return self.at(x as u32);
        }
        super::nodes::node_normal(mesh, self.done, self.row_start, self.yc, x).normalize_or_zero()
    }

    fn crosses_terminator(&self, start: u32, end: u32) -> bool {
        let k = |x: u32| self.terminators[(x - self.a) as usize];
        k(start) != k(end)
    }
}

/// The error bound in 8-bit LSB of the final colour of interval `start ..= start + len`
/// with node set `set`: the smooth part from the node normals' turn, plus the residual
/// of the pixels' normals against the polynomial through the node normals.
fn bound_lsb(
    ctx: &ShadeContext<'_>,
    normals: &RunNormals<'_, '_>,
    set: NodeSet,
    start: u32,
    len: u32,
) -> f32 {
    let nodes = set.nodes();
    let at_node: Vec<Vec3> = nodes
        .iter()
        .map(|t| normals.at_node(&ctx.scene.mesh, start as f32 + t * len as f32))
        .collect();
    // The turn along the node normals (not just end to end, so a wiggle counts).
    let turn: f32 = at_node.windows(2).map(|w| turn_angle(w[0], w[1])).sum();
    let smooth = error_lsb(ctx, set, turn);
    if smooth > ctx.settings.tolerance_lsb {
        return smooth;
    }
    let component = |f: fn(Vec3) -> f32| {
        let v: Vec<f32> = at_node.iter().map(|&n| f(n)).collect();
        set.coefficients(&v)
    };
    let (cx, cy, cz) = (component(|n| n.x), component(|n| n.y), component(|n| n.z));
    let mut residual = 0.0f32;
    let mut max_half = 0.0f32;
    for k in 1..len {
        let x = start + k;
        let t = k as f32 / len as f32;
        let q = Vec3::new(horner(cx, t), horner(cy, t), horner(cz, t)).normalize_or_zero();
        residual = residual.max((normals.at(x) - q).length());
        max_half = max_half.max(normals.max_half[(x - normals.a) as usize]);
    }
    // The intensity's slope with respect to the normal near these normals: 1 for the
    // diffuse term, n·(N̂·H)^(n−1) for the specular one.
    let n = ctx.surface.shininess;
    let c = (max_half + residual).min(1.0);
    let slope = ctx.surface.kd + ctx.surface.ks * n * c.powf((n - 1.0).max(0.0));
    smooth + 255.0 * ctx.light_sum * slope * residual
}

/// Plans pixels `a ..= last` of a run whose first node (at `a`) is already pushed.
pub(crate) fn plan_run(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    row: u32,
    a: u32,
    last: u32,
    plan: &mut RowPlan,
) {
    if last - a < EXACT_RUN_PX {
        plan.push_exact(a, last, true);
        return;
    }
    let normals = RunNormals::of(ctx, done, row, a, last);
    let costs = PlanCosts::of(
        ctx.settings.auto_cost,
        ctx.surface.lights.len(),
        ctx.settings.eval,
    );
    let tolerance = ctx.settings.tolerance_lsb;
    let cubic = ctx.settings.nodes;
    let mut start = a;
    // Neighbouring intervals want similar lengths: start the search at twice the last.
    let mut previous = ctx.settings.max_interval;
    while start < last {
        let remaining = last - start;
        let mut best: Option<(f32, u32, NodeSet)> = None;
        let mut len = (2 * previous).min(ctx.settings.max_interval).min(remaining);
        while len >= 2 {
            // No interval at half this length can beat what was found: stop.
            if best.is_some_and(|(c, _, _)| c <= costs.interval_px(1.0, len as f32)) {
                break;
            }
            if !normals.crosses_terminator(start, start + len) {
                for set in [NodeSet::Linear, NodeSet::Quadratic, cubic] {
                    if bound_lsb(ctx, &normals, set, start, len) <= tolerance {
                        let cost = costs.interval_px(set.degree() as f32, len as f32);
                        if best.is_none_or(|(c, _, _)| cost < c) {
                            best = Some((cost, len, set));
                        }
                        break;
                    }
                }
            }
            len /= 2;
        }
        match best {
            Some((cost, len, set)) if cost < 1.0 => {
                plan.push_poly(start, start + len, set, start + len == last);
                start += len;
                previous = len;
            }
            _ => {
                // Nothing meets the tolerance cheaply here: shade a few pixels exactly.
                let end = (start + 2).min(last);
                plan.push_exact(start, end, end == last);
                start = end;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nodes_pay_by_operations_on_runs_of_a_few_pixels_but_not_on_single_pixels() {
        let ops = PlanCosts::of(AutoCost::Ops, 2, Eval::Fd);
        assert!(ops.row_pays(10, 10 * 16, 64));
        assert!(!ops.row_pays(100, 100, 64));
        assert!(!ops.row_pays(0, 0, 64));
    }

    #[test]
    fn measured_costs_keep_short_runs_and_few_lights_exact() {
        // The shared colour pass plus evaluation already costs about as much as the
        // whole vectorised exact shader with a few lights (see `PlanCosts::of`).
        for lights in 1..=4 {
            let measured = PlanCosts::of(AutoCost::Measured, lights, Eval::Fd);
            assert!(!measured.row_pays(1, 1024, 64), "{lights} lights");
            assert!(!measured.row_pays(40, 40 * 6, 64), "{lights} lights");
        }
        // Cheaper evaluation never makes a row less worth planning.
        for (spans, covered) in [(1, 2048), (8, 512), (64, 256)] {
            let fd = PlanCosts::of(AutoCost::Measured, 16, Eval::Fd).row_pays(spans, covered, 1024);
            let horner =
                PlanCosts::of(AutoCost::Measured, 16, Eval::Horner).row_pays(spans, covered, 1024);
            assert!(horner || !fd);
        }
    }

    #[test]
    fn cost_models_parse_and_print() {
        for model in [AutoCost::Measured, AutoCost::Ops] {
            assert_eq!(model.to_string().parse::<AutoCost>(), Ok(model));
        }
        assert!("fast".parse::<AutoCost>().is_err());
    }
}
