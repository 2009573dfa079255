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
use super::fastmath::Power;
use super::plan::RowPlan;
use crate::interval::{Eval, NodeSet, horner};
use crate::raster::BandDone;

/// Within a planned run, stretches this short are shaded exactly.
pub const EXACT_RUN_PX: u32 = 3;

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
/// `ops`); public so another renderer (the GPU's) plans with the same numbers.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlanCosts {
    /// One pixel shaded exactly, all lights, colour written.
    pub exact_px: f32,
    /// One pixel from polynomials, colour written.
    pub poly_px: f32,
    /// One node: its normal, its exact intensities.
    pub node: f32,
    /// Coefficients and set-up of one interval.
    pub interval: f32,
    /// Planning, per pixel of a planned row.
    pub plan_px: f32,
}

impl PlanCosts {
    /// The costs of `model` for `lights` lights and evaluation `eval`.
    ///
    /// `measured`: single-thread profiles of a 2048² close-up of the default face
    /// (AVX-512, three lights; `perf` and per-phase timers): the colour pass that
    /// every mode shares costs about 2.6 ns/px (loads of albedo and specular map, the
    /// frame's stores to memory), an exact pixel's normal interpolation 1.8 ns/px and
    /// its Blinn-Phong arithmetic 0.45 ns/px per light; a node about 8 ns plus 1.1 ns
    /// per light, an interval's coefficients 13 ns, Horner 0.5 ns/px and the
    /// eight-lane forward differences 1.4 ns/px.
    pub fn of(model: AutoCost, lights: usize, eval: Eval) -> PlanCosts {
        let lights = lights as f32;
        match model {
            AutoCost::Measured => PlanCosts {
                exact_px: 2.6 + 1.8 + 0.45 * lights,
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
    pub fn row_pays(&self, spans: u32, covered: u32, max_interval: u32) -> bool {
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

    /// Whether nodes can pay anywhere: on an endless run a pixel costs its polynomial
    /// and planning alone, which must beat shading it exactly.
    pub fn can_pay(&self) -> bool {
        self.poly_px + self.plan_px < self.exact_px
    }

    /// Whether nodes can pay on a run of `len` pixels at best (cubic intervals of the
    /// longest length, the run's first node shared by nobody): shorter runs are
    /// shaded exactly, in one pass with their neighbours.
    pub fn run_pays(&self, len: u32, max_interval: u32) -> bool {
        self.row_pays(1, len, max_interval)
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
#[derive(Default)]
struct RunNormals {
    /// First pixel column of the run.
    a: u32,
    /// G-buffer index of the row's first pixel, and its pixel-centre row.
    row_start: usize,
    yc: f32,
    /// Unit normal per pixel.
    unit: Vec<Vec3>,
    /// Per pixel, the number of changes of the lit-light bits from the run's start:
    /// an interval crosses no terminator when it is the same at both ends.
    terminators: Vec<u32>,
    /// Per pixel, the largest `N̂·H` over the lights.
    max_half: Vec<f32>,
}

impl RunNormals {
    /// Fills the buffers for pixels `a ..= last` of band row `row`.
    fn fill(&mut self, ctx: &ShadeContext<'_>, done: &BandDone<'_>, row: u32, a: u32, last: u32) {
        let g = &done.rows;
        self.a = a;
        self.row_start = row as usize * g.width as usize;
        self.yc = (g.y0 + row) as f32 + 0.5;
        self.unit.clear();
        self.terminators.clear();
        self.max_half.clear();
        let mut previous = None;
        let mut changes = 0;
        for x in a..=last {
            let i = self.row_start + x as usize;
            let u = done.normal(i).normalize_or_zero();
            let (mut lit, mut half) = (0u32, 0.0f32);
            for l in &ctx.surface.lights {
                lit = (lit << 1) | u32::from(u.dot(l.dir) > 0.0);
                half = half.max(u.dot(l.half));
            }
            changes += u32::from(previous.is_some_and(|p| p != lit));
            previous = Some(lit);
            self.unit.push(u);
            self.terminators.push(changes);
            self.max_half.push(half);
        }
    }

    fn at(&self, x: u32) -> Vec3 {
        self.unit[(x - self.a) as usize]
    }

    /// The unit normal at a node, as the shader evaluates it.
    fn at_node(&self, done: &BandDone<'_>, x: f32) -> Vec3 {
        if x.fract() == 0.0 {
            return self.at(x as u32);
        }
        super::nodes::node_normal(done, self.row_start, self.yc, x).normalize_or_zero()
    }

    fn crosses_terminator(&self, start: u32, end: u32) -> bool {
        let k = |x: u32| self.terminators[(x - self.a) as usize];
        k(start) != k(end)
    }
}

/// Whether interval `start ..= start + len` with node set `set` stays within the
/// tolerance: the smooth part of the bound from the node normals' turn, plus, at every
/// pixel, its normal's residual against the polynomial through the node normals times
/// the intensity's slope there (stopping at the first pixel that breaks the bound).
fn within_bound(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    normals: &RunNormals,
    set: NodeSet,
    start: u32,
    len: u32,
) -> bool {
    let tolerance = ctx.auto.tolerance_lsb;
    let nodes = set.nodes();
    let mut at_node = [Vec3::ZERO; 4];
    for (n, t) in at_node.iter_mut().zip(nodes) {
        *n = normals.at_node(done, start as f32 + t * len as f32);
    }
    let at_node = &at_node[..nodes.len()];
    // The turn across the interval at the fastest rate the node normals turn between
    // neighbouring nodes: the smooth part assumes a steadily turning normal, and a
    // normal that turns fast over part of the interval bends the intensity as much as
    // a steady turn at that rate would.
    let turn = at_node
        .windows(2)
        .zip(nodes.windows(2))
        .map(|(n, t)| turn_angle(n[0], n[1]) / (t[1] - t[0]))
        .fold(0.0, f32::max);
    let smooth = error_lsb(ctx, set, turn);
    if smooth > tolerance {
        return false;
    }
    let mut values = [0.0f32; 4];
    let mut component = |f: fn(Vec3) -> f32| {
        for (v, &n) in values.iter_mut().zip(at_node) {
            *v = f(n);
        }
        set.coefficients(&values[..nodes.len()])
    };
    let (cx, cy, cz) = (component(|n| n.x), component(|n| n.y), component(|n| n.z));
    // The intensity's slope with respect to the normal: 1 for the diffuse term,
    // n·(N̂·H)^(n−1) for the specular one, with N̂·H bounded along the segment from
    // the pixel's normal to the polynomial's.
    let (kd, ks, n) = (ctx.surface.kd, ctx.surface.ks, ctx.surface.shininess);
    let power = Power::of((n - 1.0).max(0.0));
    let budget = (tolerance - smooth) / (255.0 * ctx.light_sum);
    let inv_len = 1.0 / len as f32;
    for k in 1..len {
        let x = start + k;
        let t = k as f32 * inv_len;
        let q = Vec3::new(horner(cx, t), horner(cy, t), horner(cz, t)).normalize_or_zero();
        let residual = (normals.at(x) - q).length();
        let c = (normals.max_half[(x - normals.a) as usize] + residual).clamp(0.0, 1.0);
        let slope = kd + ks * n * power.apply::<false>(c);
        if slope * residual > budget {
            return false;
        }
    }
    true
}

/// Plans pixels `a ..= last` of a run of band row `row` whose first node (at `a`) is
/// already pushed.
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
    thread_local! {
        static NORMALS: std::cell::RefCell<RunNormals> = std::cell::RefCell::default();
    }
    NORMALS.with_borrow_mut(|normals| {
        normals.fill(ctx, done, row, a, last);
        cut_run(ctx, done, normals, a, last, plan);
    });
}

fn cut_run(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    normals: &RunNormals,
    a: u32,
    last: u32,
    plan: &mut RowPlan,
) {
    let costs = PlanCosts::of(ctx.auto.cost, ctx.surface.lights.len(), ctx.poly.eval);
    let cubic = ctx.poly.nodes;
    let mut start = a;
    // Neighbouring intervals want similar lengths: start the search at twice the last.
    let mut previous = ctx.auto.max_interval;
    while start < last {
        let remaining = last - start;
        let mut best: Option<(f32, u32, NodeSet)> = None;
        let mut len = (2 * previous).min(ctx.auto.max_interval).min(remaining);
        while len >= 2 {
            // No interval at half this length can beat what was found: stop.
            if best.is_some_and(|(c, _, _)| c <= costs.interval_px(1.0, len as f32)) {
                break;
            }
            if !normals.crosses_terminator(start, start + len) {
                for set in [NodeSet::Linear, NodeSet::Quadratic, cubic] {
                    if within_bound(ctx, done, normals, set, start, len) {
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
