//! The executor of the polynomial modes: a row's plan (`super::planner`) is filled on
//! a band of G-buffer rows: each interval's nodes are shaded exactly (all nodes of a
//! row in one vectorised pass), and the pixels between come from the interval
//! polynomials of `poly`.
//!
//! Diffuse and specular are fitted separately, per colour channel where the lights are
//! coloured, with the node intensities of all lights summed first (a polynomial through
//! summed nodes is the sum of the per-light polynomials), or per light with
//! `per_light`.

use super::ShadeContext;
use super::counters::OpCounts;
use super::exact::{IntensitySink, Lobe, exact_into, exact_ops};
use super::fastmath::Power;
use super::plan::{Fill, RowPlan, RowPlanKind};
use super::planner::plan_row;
use crate::frame::FrameBand;
use crate::interval::{Eval, LANES, evaluate_pair};
use crate::raster::{BandDone, GRows};

/// Working memory of one band, reused row after row.
pub(crate) struct PolyScratch {
    /// The row's plan.
    pub(crate) plan: RowPlan,
    node_n: [Vec<f32>; 3],
    node_d: [Vec<f32>; 3],
    node_s: [Vec<f32>; 3],
    pix_d: [Vec<f32>; 3],
    pix_s: [Vec<f32>; 3],
    tmp: Vec<f32>,
    /// The row's stretches (row positions) and whether each is shaded directly.
    stretches: Vec<(std::ops::Range<usize>, bool)>,
}

impl PolyScratch {
    /// Makes the pixel planes at least one row of `width` long, plus the lanes an
    /// interval's last step may write past its end.
    pub(crate) fn fit(&mut self, width: usize) {
        let len = plane_len(width);
        for plane in self.pix_d.iter_mut().chain(self.pix_s.iter_mut()) {
            if plane.len() < len {
                plane.resize(len, 0.0);
            }
        }
        // Room for two intervals' worth of values (diffuse and specular).
        if self.tmp.len() < 2 * len {
            self.tmp.resize(2 * len, 0.0);
        }
    }

    pub(crate) fn new(width: usize) -> PolyScratch {
        let plane = || vec![0.0; plane_len(width)];
        PolyScratch {
            plan: RowPlan::default(),
            node_n: [Vec::new(), Vec::new(), Vec::new()],
            node_d: [Vec::new(), Vec::new(), Vec::new()],
            node_s: [Vec::new(), Vec::new(), Vec::new()],
            pix_d: [plane(), plane(), plane()],
            pix_s: [plane(), plane(), plane()],
            tmp: plane(),
            stretches: Vec::new(),
        }
    }
}

/// Length of a pixel plane for rows of `width`: the row, its end node and one step of
/// lanes.
fn plane_len(width: usize) -> usize {
    width + 1 + LANES
}

/// Shades one row (band-relative `row`) with a polynomial mode.
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
pub(crate) fn poly_row<'c, 'd, 'o>(
    ctx: &ShadeContext<'c>,
    done: &BandDone<'d>,
    row: u32,
    out: &mut FrameBand<'o>,
    s: &mut PolyScratch,
    counts: &mut OpCounts,
) {
    let g = &done.rows;
    let range = g.covered_range(row);
    match plan_row(ctx, done, row, &mut s.plan) {
        RowPlanKind::Empty => return,
        RowPlanKind::Exact => {
            exact_row(ctx, done, row, range, out, s, counts);
            return;
        }
        RowPlanKind::Planned => {}
    }
    let row_start = row as usize * g.width as usize;
    let yc = (g.y0 + row) as f32 + 0.5;
    node_normals(done, row_start, yc, s);
    let channels = if ctx.surface.grey { 1 } else { 3 };
    let groups: Vec<&[super::LightTerm]> = if ctx.poly.per_light {
        ctx.surface.lights.chunks(1).collect()
    } else {
        vec![&ctx.surface.lights[..]]
    };
    let datapath = ctx
        .settings
        .hardware()
        .zip(ctx.interval_datapath.as_ref())
        .map(|((_, float), units)| Hardware {
            units,
            float,
            phong_cycles: ctx.phong_cycles,
            sink: ctx.interval_sink,
        });
    if let Some(hw) = datapath.as_ref().filter(|hw| !hw.float) {
        // Each planned run's first node.
        let planned = s.plan.run_direct.iter().filter(|d| !**d).count() as u64;
        counts.datapath_cycles += hw.phong_cycles * planned;
    }
    for (k, lights) in groups.iter().enumerate() {
        match ctx.phong_units.get(k) {
            Some(units) => hardware_nodes(units, s),
            None => node_intensities(ctx, lights, s),
        }
        fill_pixels(ctx.poly.eval, channels, k > 0, datapath.as_ref(), s, counts);
    }
    let lights = ctx.surface.lights.len();
    let power = Power::of(ctx.surface.shininess);
    let per_node = exact_ops(Lobe::Blinn, power, lights, false);
    counts.accumulate(&per_node.times(s.plan.node_x.len() as u64));

    // Direct runs next to each other are shaded in one exact pass; the others combine
    // their intensities with albedo and specular map, one pass over each stretch.
    let lo = range.start - row_start;
    let mut stretches = std::mem::take(&mut s.stretches);
    stretches.clear();
    let mut k = 0;
    while k < s.plan.runs.len() {
        let (first, direct) = (s.plan.runs[k], s.plan.run_direct[k]);
        let x0 = lo + first.start as usize;
        let mut end = x0 + first.len as usize;
        k += 1;
        while k < s.plan.runs.len()
            && s.plan.run_direct[k] == direct
            && lo + s.plan.runs[k].start as usize == end
        {
            end += s.plan.runs[k].len as usize;
            k += 1;
        }
        stretches.push((x0..end, direct));
    }
    if !ctx.phong_units.is_empty() {
        let direct = stretches.iter().filter(|(_, direct)| *direct);
        hardware_pixels(ctx, done, row_start, direct.map(|(xs, _)| xs.clone()), s);
    }
    let direct_ops = exact_ops(Lobe::Blinn, power, lights, true);
    for (xs, direct) in &stretches {
        if *direct {
            exact_stretch(
                ctx,
                done,
                row_start,
                xs.clone(),
                &direct_ops,
                s,
                out,
                counts,
            );
        } else {
            combine_run(
                ctx,
                g,
                row_start + xs.start,
                xs.start,
                xs.len(),
                channels,
                s,
                out,
            );
        }
    }
    s.stretches = stretches;
}

/// The bit-accurate Phong unit's diffuse and specular intensities of every node, per
/// channel of one light group (channel 0 alone where the lights are grey).
fn hardware_nodes(units: &[crate::datapath::PhongDatapath], s: &mut PolyScratch) {
    let n = s.plan.node_x.len();
    for plane in s.node_d[..units.len()]
        .iter_mut()
        .chain(s.node_s[..units.len()].iter_mut())
    {
        plane.resize(n.max(plane.len()), 0.0);
    }
    let mut tally = crate::datapath::Tally::default();
    let [nx, ny, nz] = &s.node_n;
    for (c, unit) in units.iter().enumerate() {
        let normals = (0..n).map(|i| [nx[i], ny[i], nz[i]].map(f64::from));
        let (node_d, node_s) = (&mut s.node_d[c], &mut s.node_s[c]);
        unit.shade_each(normals, &mut tally, |i, [d, sp]| {
            node_d[i] = d as f32;
            node_s[i] = sp as f32;
        });
    }
}

/// The bit-accurate Phong unit's intensities (all lights, per channel of the units) of the
/// covered pixels of the stretches `xs` of one row (row positions; the row starts at
/// G-buffer index `row_start`), into the pixel planes: the row's stretches in one
/// batch, as they are mostly a few pixels each.
fn hardware_pixels(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    row_start: usize,
    xs: impl Iterator<Item = std::ops::Range<usize>> + Clone,
    s: &mut PolyScratch,
) {
    let len = xs.clone().map(|x| x.len()).sum();
    let mut normal = [vec![0.0f32; len], vec![0.0f32; len], vec![0.0f32; len]];
    let mut at = 0;
    for x in xs.clone() {
        let [nx, ny, nz] = &mut normal;
        let end = at + x.len();
        let planes = [&mut nx[at..end], &mut ny[at..end], &mut nz[at..end]];
        done.normals_into(row_start + x.start..row_start + x.end, planes);
        at = end;
    }
    let mut tally = crate::datapath::Tally::default();
    let channels = ctx.phong_units.first().map_or(0, Vec::len);
    // Each pixel's intensities summed over the light groups, in group order.
    let (mut sum_d, mut sum_s) = (vec![0.0f64; len], vec![0.0f64; len]);
    for c in 0..channels {
        sum_d.fill(0.0);
        sum_s.fill(0.0);
        for units in &ctx.phong_units {
            let normals = (0..len).map(|j| [0, 1, 2].map(|a| f64::from(normal[a][j])));
            units[c].shade_each(normals, &mut tally, |j, [d, sp]| {
                sum_d[j] += d;
                sum_s[j] += sp;
            });
        }
        for (j, x) in xs.clone().flatten().enumerate() {
            s.pix_d[c][x] = sum_d[j] as f32;
            s.pix_s[c][x] = sum_s[j] as f32;
        }
    }
}

/// Exact shading of every covered pixel of G-buffer range `range` (band-relative row
/// `row`), as the exact mode.
fn exact_row(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    row: u32,
    range: std::ops::Range<usize>,
    out: &mut FrameBand<'_>,
    s: &mut PolyScratch,
    counts: &mut OpCounts,
) {
    let ops = exact_ops(
        Lobe::Blinn,
        Power::of(ctx.surface.shininess),
        ctx.surface.lights.len(),
        true,
    );
    let g = &done.rows;
    let row_start = row as usize * g.width as usize;
    let mut stretches = std::mem::take(&mut s.stretches);
    stretches.clear();
    let mut x = range.start;
    while x < range.end {
        if g.triangle[x] == crate::raster::NO_TRIANGLE {
            x += 1;
            continue;
        }
        let start = x;
        while x < range.end && g.triangle[x] != crate::raster::NO_TRIANGLE {
            x += 1;
        }
        stretches.push((start - row_start..x - row_start, true));
    }
    if !ctx.phong_units.is_empty() {
        let xs = stretches.iter().map(|(xs, _)| xs.clone());
        hardware_pixels(ctx, done, row_start, xs, s);
    }
    for (xs, _) in &stretches {
        exact_stretch(ctx, done, row_start, xs.clone(), &ops, s, out, counts);
    }
    s.stretches = stretches;
}

/// Exact shading of the covered row positions `xs` (the row starts at G-buffer index
/// `row_start`), each costing `ops`: in the `datapath` mode from its bit-accurate Phong
/// unit's intensities, already in the pixel planes ([`hardware_pixels`]), and its
/// cycles; else in float straight to the output.
#[allow(clippy::too_many_arguments)]
fn exact_stretch(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    row_start: usize,
    xs: std::ops::Range<usize>,
    ops: &OpCounts,
    s: &mut PolyScratch,
    out: &mut FrameBand<'_>,
    counts: &mut OpCounts,
) {
    let n = xs.len();
    if ctx.phong_units.is_empty() {
        exact_segment(ctx, done, row_start + xs.start..row_start + xs.end, out);
    } else {
        let channels = if ctx.surface.grey { 1 } else { 3 };
        combine_run(
            ctx,
            &done.rows,
            row_start + xs.start,
            xs.start,
            n,
            channels,
            s,
            out,
        );
        counts.datapath_cycles += ctx.phong_cycles * n as u64;
    }
    counts.accumulate(&ops.times(n as u64));
}

/// Exact shading of G-buffer pixels `r` (all covered) straight to the output.
fn exact_segment(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    r: std::ops::Range<usize>,
    out: &mut FrameBand<'_>,
) {
    super::exact::exact_colours(Lobe::Blinn, &ctx.surface, done, r, out, false);
}

/// The interpolated normal at every node ([`super::nodes::node_normal`]).
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn node_normals<'d>(done: &BandDone<'d>, row_start: usize, yc: f32, s: &mut PolyScratch) {
    let n = s.plan.node_x.len();
    for plane in &mut s.node_n {
        plane.clear();
        plane.reserve(n.next_multiple_of(16));
    }
    for &x in &s.plan.node_x {
        let normal = super::nodes::node_normal(done, row_start, yc, x);
        s.node_n[0].push(normal.x);
        s.node_n[1].push(normal.y);
        s.node_n[2].push(normal.z);
    }
}

/// Exact diffuse and specular intensities at every node, for the given lights.
fn node_intensities(ctx: &ShadeContext<'_>, lights: &[super::LightTerm], s: &mut PolyScratch) {
    // Pad the batch to whole vectors (16 lanes covers AVX-512), so no node falls into
    // the loop's scalar remainder; the padding repeats the last normal.
    let n = s.plan.node_x.len().next_multiple_of(16);
    for plane in &mut s.node_n {
        let last = plane.last().copied().unwrap_or(1.0);
        plane.resize(n, last);
    }
    for plane in s.node_d.iter_mut().chain(s.node_s.iter_mut()) {
        plane.resize(n, 0.0);
    }
    let [d0, d1, d2] = &mut s.node_d;
    let [s0, s1, s2] = &mut s.node_s;
    let mut sink = IntensitySink {
        diffuse: [&mut d0[..], &mut d1[..], &mut d2[..]],
        specular: [&mut s0[..], &mut s1[..], &mut s2[..]],
    };
    exact_into(
        Lobe::Blinn,
        &ctx.surface,
        lights,
        [&s.node_n[0], &s.node_n[1], &s.node_n[2]],
        &mut sink,
    );
}

/// Exact diffuse and specular intensities per channel (all lights summed) at the
/// nodes `node_x` of band-relative row `row`: the same node normals and exact kernel
/// that shade the polynomial modes' nodes, for `crate::shading::inspect`.
pub(crate) fn exact_nodes(
    ctx: &ShadeContext<'_>,
    done: &BandDone<'_>,
    row: u32,
    node_x: &[f32],
) -> ([Vec<f32>; 3], [Vec<f32>; 3]) {
    let mut s = PolyScratch::new(0);
    s.plan.node_x.extend_from_slice(node_x);
    let row_start = row as usize * done.rows.width as usize;
    let yc = (done.rows.y0 + row) as f32 + 0.5;
    node_normals(done, row_start, yc, &mut s);
    let n = node_x.len();
    if ctx.phong_units.is_empty() {
        node_intensities(ctx, &ctx.surface.lights, &mut s);
    } else {
        // The hardware's nodes: the Phong unit's, summed over the light groups.
        let mut sum = [
            [vec![0.0f32; n], vec![0.0; n], vec![0.0; n]],
            [vec![0.0f32; n], vec![0.0; n], vec![0.0; n]],
        ];
        for units in &ctx.phong_units {
            hardware_nodes(units, &mut s);
            for c in 0..units.len() {
                for i in 0..n {
                    sum[0][c][i] += s.node_d[c][i];
                    sum[1][c][i] += s.node_s[c][i];
                }
            }
        }
        let [d, sp] = sum;
        return (d, sp);
    }
    let cut = |mut v: Vec<f32>| {
        v.truncate(n);
        v
    };
    (s.node_d.map(cut), s.node_s.map(cut))
}

/// The `datapath` mode's simulated hardware, for [`fill_pixels`].
struct Hardware<'a> {
    /// The coefficient and evaluation units.
    units: &'a crate::datapath::IntervalDatapath,
    /// Same intervals, float arithmetic (the reference).
    float: bool,
    /// Cycles of the Phong unit per node or exactly shaded pixel.
    phong_cycles: u64,
    /// Where each interval is reported, if anywhere.
    sink: Option<&'a dyn super::IntervalSink>,
}

/// Writes (or with `accumulate` adds) every interval's pixel intensities; with
/// `hardware`, polynomial intervals go through the simulated datapath.
#[multiversion::multiversion(targets("x86_64+avx2+fma", "x86_64+sse4.1"))]
fn fill_pixels<'h>(
    eval: Eval,
    channels: usize,
    accumulate: bool,
    hardware: Option<&Hardware<'h>>,
    s: &mut PolyScratch,
    counts: &mut OpCounts,
) {
    let PolyScratch {
        plan,
        node_d,
        node_s,
        pix_d,
        pix_s,
        tmp,
        ..
    } = s;
    for iv in plan.intervals.iter() {
        let (a, b) = (
            iv.start as usize,
            iv.end as usize + usize::from(iv.closes_run),
        );
        let count = b - a;
        let k = iv.first_node as usize;
        for c in 0..channels {
            match iv.fill {
                Fill::Exact => {
                    if let (Some(hw), 0, false) = (hardware, c, hardware.is_some_and(|h| h.float)) {
                        // Its new nodes: the one at `start` is the run's first or the
                        // previous interval's last, already counted.
                        counts.datapath_cycles += hw.phong_cycles * (iv.end - iv.start) as u64;
                    }
                    let (out_d, out_s) = (&mut pix_d[c][a..b], &mut pix_s[c][a..b]);
                    let (vd, vs) = (&node_d[c][k..k + count], &node_s[c][k..k + count]);
                    if accumulate {
                        out_d.iter_mut().zip(vd).for_each(|(o, v)| *o += v);
                        out_s.iter_mut().zip(vs).for_each(|(o, v)| *o += v);
                    } else {
                        out_d.copy_from_slice(vd);
                        out_s.copy_from_slice(vs);
                    }
                }
                Fill::Poly(set) if hardware.is_some_and(|hw| !hw.float) => {
                    let Some(hw) = hardware else { continue };
                    let m = set.nodes().len();
                    let k2 = iv.len as u32;
                    let k2 = k2.trailing_zeros();
                    let mut tally = crate::datapath::Tally::default();
                    let (td, ts) = tmp.split_at_mut(count);
                    let ts = &mut ts[..count];
                    let (nd, ns) = (&node_d[c][k..k + m], &node_s[c][k..k + m]);
                    if let Some(sink) = hw.sink {
                        sink.interval(set, [nd, ns], k2, count);
                    }
                    // The diffuse and specular polynomials run on two evaluation units.
                    let cycles = hw
                        .units
                        .shade(set, eval, [nd, ns], k2, [td, ts], &mut tally);
                    // Pipelined: the next interval's nodes are shaded on the Phong unit
                    // while this one is evaluated.
                    let node_cycles = (m as u64 - 1) * hw.phong_cycles;
                    counts.datapath_cycles += cycles.max(node_cycles) + 1;
                    counts.datapath_overflows += tally.overflows;
                    let (out_d, out_s) = (&mut pix_d[c][a..b], &mut pix_s[c][a..b]);
                    if accumulate {
                        out_d.iter_mut().zip(td.iter()).for_each(|(o, v)| *o += v);
                        out_s.iter_mut().zip(ts.iter()).for_each(|(o, v)| *o += v);
                    } else {
                        out_d.copy_from_slice(td);
                        out_s.copy_from_slice(ts);
                    }
                }
                Fill::Poly(set) => {
                    let m = set.nodes().len();
                    let cd = set.coefficients(&node_d[c][k..k + m]);
                    let cs = set.coefficients(&node_s[c][k..k + m]);
                    // Whole steps of lanes: the values past `b` are overwritten by the
                    // next interval (intervals come in row order) or never read.
                    let padded = count.next_multiple_of(LANES);
                    if accumulate {
                        let (td, ts) = tmp.split_at_mut(padded);
                        evaluate_pair(eval, cd, cs, iv.len, td, &mut ts[..padded]);
                        let (out_d, out_s) = (&mut pix_d[c][a..b], &mut pix_s[c][a..b]);
                        out_d.iter_mut().zip(td.iter()).for_each(|(o, v)| *o += v);
                        out_s.iter_mut().zip(ts.iter()).for_each(|(o, v)| *o += v);
                    } else {
                        evaluate_pair(
                            eval,
                            cd,
                            cs,
                            iv.len,
                            &mut pix_d[c][a..a + padded],
                            &mut pix_s[c][a..a + padded],
                        );
                    }
                }
            }
        }
        if let Fill::Poly(set) = iv.fill {
            let px = count as u64;
            let ch = 2 * channels as u64;
            counts.poly_evals += px;
            let (add, mul) = match eval {
                Eval::Horner => (3, 3),
                Eval::Fd => (3, 0),
            };
            counts.add += ch * (px * add + 4 * set.nodes().len() as u64 + 4);
            counts.mul += ch * (px * mul + 4 * set.nodes().len() as u64 + 6);
        }
    }
}

/// Colours of `n` covered pixels from G-buffer index `gi` (row position `x0`) from the
/// pixel intensity planes.
#[allow(clippy::too_many_arguments)]
fn combine_run(
    ctx: &ShadeContext<'_>,
    g: &GRows<'_>,
    gi: usize,
    x0: usize,
    n: usize,
    channels: usize,
    s: &PolyScratch,
    out: &mut FrameBand<'_>,
) {
    let r = gi..gi + n;
    let k = [ctx.surface.ka, ctx.surface.kd, ctx.surface.ks];
    let albedo = [
        &g.albedo_r[r.clone()],
        &g.albedo_g[r.clone()],
        &g.albedo_b[r.clone()],
    ];
    let colour = [
        &mut out.r[r.clone()],
        &mut out.g[r.clone()],
        &mut out.b[r.clone()],
    ];
    let intensity = if out.diffuse.is_empty() {
        [&mut [][..], &mut [][..]]
    } else {
        [&mut out.diffuse[r.clone()], &mut out.specular[r.clone()]]
    };
    if channels == 1 {
        let (d, sp) = (&s.pix_d[0][x0..x0 + n], &s.pix_s[0][x0..x0 + n]);
        super::execute::combine_grey(k, albedo, &g.spec[r], d, sp, colour, intensity);
    } else {
        let d = [0, 1, 2].map(|c| &s.pix_d[c][x0..x0 + n]);
        let sp = [0, 1, 2].map(|c| &s.pix_s[c][x0..x0 + n]);
        super::execute::combine(k, albedo, &g.spec[r], d, sp, colour, intensity);
    }
}
