//! The planner: turns one G-buffer row into a [`RowPlan`]. It finds the row's runs
//! (triangle spans, or surface runs that cross triangle edges and stop at folds;
//! `crate::raster::row_runs`),
//! decides which are too short for nodes, and cuts the others into intervals: at the
//! mode's fixed length and degree (the paper's modes and the datapath's powers of
//! two), or error-bounded by `adaptive-auto` (`super::auto`). The shader and
//! `crate::shading::inspect` both plan rows here, so the inspector shows the shaded plan.

use super::auto;
use super::plan::{RowPlan, RowPlanKind};
use super::{Degree, Family, FixedDegree, ShadeContext, Shading, ShadingMode};
use crate::interval::NodeSet;
use crate::raster::{BandDone, RowIds, row_runs};

/// Plans band-relative row `row` of `done` into `plan`.
pub(crate) fn plan_row(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    row: u32,
    plan: &mut RowPlan,
) -> RowPlanKind {
    plan.clear();
    let g = &done.rows;
    let range = g.covered_range(row);
    if range.is_empty() {
        return RowPlanKind::Empty;
    }
    let base = range.start;
    let row_start = row as usize * g.width as usize;
    row_runs(
        ctx.poly.runs,
        g.row_ids(range.clone()),
        &ctx.scene.mesh.triangles,
        &mut plan.runs,
    );
    let costs = auto::PlanCosts::of(ctx.auto.cost, ctx.surface.lights.len(), ctx.poly.eval);
    if ctx.mode == ShadingMode::AdaptiveAuto {
        let covered = plan.runs.iter().map(|r| r.len).sum();
        if !costs.row_pays(plan.runs.len() as u32, covered, ctx.auto.max_interval) {
            // Even the best case of nodes costs more here: shade the row exactly.
            plan.run_direct.resize(plan.runs.len(), true);
            return RowPlanKind::Exact;
        }
    }
    let runs = std::mem::take(&mut plan.runs);
    for run in &runs {
        // Too short for nodes to pay: shaded exactly, straight to the output.
        let direct = match ctx.mode {
            ShadingMode::AdaptiveAuto => !costs.run_pays(run.len, ctx.auto.max_interval),
            _ => run.len < 2,
        };
        plan.run_direct.push(direct);
        if !direct {
            let a = (base - row_start) as u32 + run.start;
            plan_run(ctx, done, row, a, run.len, plan);
        }
    }
    plan.runs = runs;
    RowPlanKind::Planned
}

/// Cuts one run (pixels `a .. a + len` of the row) into intervals, appending nodes.
fn plan_run(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    row: u32,
    a: u32,
    len: u32,
    plan: &mut RowPlan,
) {
    let row_start = row as usize * done.rows.width as usize;
    let last = a + len - 1;
    plan.start_run(a);
    if len <= 1 {
        plan.push_exact(a, a, true);
        return;
    }
    let set = match ctx.mode {
        ShadingMode::AdaptiveAuto => None,
        _ => fixed_set(&ctx.settings, done.rows.region[row_start + a as usize]),
    };
    let Some(set) = set else {
        auto::plan_run(ctx, done, row, a, last, plan);
        return;
    };
    cut_fixed(&ctx.settings, a, last, set, plan);
}

/// Plans one row of a fixed-degree mode from its ids alone (`row` spans the whole
/// image row, `regions` holds each pixel's region label): the runs, direct runs and
/// intervals [`plan_row`] gives the same pixels. `None` for `adaptive-auto` and where a
/// run's region has the degree "auto", whose plans depend on the shading too.
pub(crate) fn plan_fixed_ids(
    shading: &Shading,
    row: RowIds<'_>,
    regions: &[u8],
    mesh_triangles: &[[u32; 3]],
    plan: &mut RowPlan,
) -> Option<RowPlanKind> {
    plan.clear();
    if matches!(shading.family, Family::AdaptiveAuto(..) | Family::Exact(..)) {
        return None;
    }
    row_runs(shading.runs(), row, mesh_triangles, &mut plan.runs);
    if plan.runs.is_empty() {
        return Some(RowPlanKind::Empty);
    }
    let runs = std::mem::take(&mut plan.runs);
    for run in &runs {
        let direct = run.len < 2;
        plan.run_direct.push(direct);
        if !direct {
            let region = regions.get(run.start as usize).copied().unwrap_or(0);
            let set = fixed_set(shading, region)?;
            plan.start_run(run.start);
            cut_fixed(shading, run.start, run.start + run.len - 1, set, plan);
        }
    }
    plan.runs = runs;
    Some(RowPlanKind::Planned)
}

/// Cuts the run `a ..= last` (at least two pixels, its first node pushed) into the
/// fixed-degree intervals of `shading`.
fn cut_fixed(shading: &Shading, a: u32, last: u32, set: NodeSet, plan: &mut RowPlan) {
    // Only the fixed-degree families reach here; a planned one has no length of its own.
    let w = shading.interval().unwrap_or(last - a);
    let hardware = shading.hardware().is_some();
    let mut start = a;
    while start < last {
        let mut end = (start + w).min(last);
        if hardware {
            // The hardware's t = j·2^−k needs power-of-two intervals: the rest of a run
            // is cut into shorter powers of two, single pixels shaded exactly.
            let len = (end - start).next_power_of_two();
            let len = if len > end - start { len / 2 } else { len };
            end = start + len;
            if len == 1 {
                plan.push_exact(start, end, end == last);
                start = end;
                continue;
            }
        }
        plan.push_poly(start, end, set, end == last);
        start = end;
    }
}

/// The node set of a fixed-degree mode in `region`, or `None` where the policy says
/// "auto" or the mode plans every interval (shared with the GPU renderer, which lays
/// its intervals out the same way).
pub fn fixed_set(shading: &Shading, region: u8) -> Option<NodeSet> {
    let (degree, poly) = match &shading.family {
        Family::Fixed(FixedDegree::Linear, _, poly) => (Degree::One, poly),
        Family::Fixed(FixedDegree::Quadratic, _, poly) => (Degree::Two, poly),
        Family::Fixed(FixedDegree::Cubic, _, poly) => (Degree::Three, poly),
        // The hardware has no per-interval planner: "auto" regions are cubic there.
        Family::Datapath { policy, poly, .. } => match policy.degree(region) {
            Degree::Auto => (Degree::Three, poly),
            d => (d, poly),
        },
        Family::Adaptive { policy, poly, .. } => (policy.degree(region), poly),
        Family::AdaptiveAuto(..) | Family::Exact(..) => return None,
    };
    match degree {
        Degree::One => Some(NodeSet::Linear),
        Degree::Two => Some(NodeSet::Quadratic),
        Degree::Three => Some(poly.nodes),
        Degree::Auto => None,
    }
}
