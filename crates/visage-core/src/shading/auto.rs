//! `adaptive-auto`: per interval, the degree and length that meet an error tolerance
//! (in 8-bit LSB of linear intensity) with the fewest exact evaluations, chosen from
//! the normal's turn across the interval and the terminator.

use glam::Vec3;

use super::ShadeContext;
use super::interp::{PolyScratch, push_exact, push_poly};
use super::poly::NodeSet;
use crate::raster::GRows;

/// Rows whose runs are shorter than this on average are shaded exactly as a whole.
pub(crate) const ROW_MEAN_RUN_PX: u32 = 32;
/// Runs shorter than this are shaded exactly, in one pass with their neighbours: the
/// bookkeeping of nodes and intervals would cost more than it saves.
pub(crate) const DIRECT_RUN_PX: u32 = 12;
/// Within a planned run, stretches this short are shaded exactly.
const EXACT_RUN_PX: u32 = 3;
/// Cost of producing one pixel from a polynomial, per degree, in exact evaluations
/// (a few multiply-adds per channel against a full lighting evaluation).
const POLY_PX_COST: f32 = 0.04;
/// Fixed cost of one interval (coefficients, set-up), in exact evaluations.
const INTERVAL_COST: f32 = 0.3;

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

/// Plans pixels `a ..= last` of a run whose first node (at `a`) is already pushed.
pub(crate) fn plan_auto(
    ctx: &ShadeContext<'_>,
    g: &GRows<'_>,
    row_start: usize,
    a: u32,
    last: u32,
    s: &mut PolyScratch,
) {
    if last - a < EXACT_RUN_PX {
        push_exact(a, last, true, s);
        return;
    }
    let raw = |x: u32| {
        let i = row_start + x as usize;
        Vec3::new(g.nx[i], g.ny[i], g.nz[i])
    };
    let unit = |x: u32| raw(x).normalize_or_zero();
    // The sign of N·L needs no normalised normal.
    let lit = |n: Vec3| {
        ctx.surface
            .lights
            .iter()
            .fold(0u32, |bits, l| (bits << 1) | u32::from(n.dot(l.dir) > 0.0))
    };
    let tolerance = ctx.settings.tolerance_lsb;
    let cubic = ctx.settings.nodes;
    let mut start = a;
    let mut n_start = unit(start);
    // Neighbouring intervals want similar lengths: start the search at twice the last.
    let mut previous = ctx.settings.max_interval;
    while start < last {
        let remaining = last - start;
        let lit_start = lit(n_start);
        let mut best: Option<(f32, u32, NodeSet)> = None;
        let mut len = (2 * previous).min(ctx.settings.max_interval).min(remaining);
        while len >= 2 {
            // No interval at half this length can beat what was found: stop.
            if best.is_some_and(|(c, _, _)| c <= (1.0 + INTERVAL_COST) / len as f32) {
                break;
            }
            let end = raw(start + len);
            if lit(end) == lit_start && lit(raw(start + len / 2)) == lit_start {
                let theta = turn_angle(n_start, end.normalize_or_zero());
                for set in [NodeSet::Linear, NodeSet::Quadratic, cubic] {
                    if error_lsb(ctx, set, theta) <= tolerance {
                        let degree = set.degree() as f32;
                        let cost = (degree + INTERVAL_COST) / len as f32 + POLY_PX_COST * degree;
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
                push_poly(start, start + len, set, start + len == last, s);
                start += len;
                previous = len;
            }
            _ => {
                // Nothing meets the tolerance cheaply here: shade a few pixels exactly.
                let end = (start + 2).min(last);
                push_exact(start, end, end == last, s);
                start = end;
            }
        }
        n_start = unit(start);
    }
}
