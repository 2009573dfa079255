//! Triangle setup: vertices transformed and snapped once per frame, clipping in
//! homogeneous space where a triangle leaves the guard band, edge functions with the
//! top-left fill rule, and attribute planes.
//!
//! Most triangles of a dense mesh cover no pixel centre at all; they are rejected from
//! their snapped corners (area, facing, pixel-centre bounds, and for tiny triangles the
//! centres themselves) before any plane is computed.

use glam::{Mat4, Vec3, Vec4};
use rayon::prelude::*;

use super::LANES;

/// Sub-pixel precision of snapped vertex positions, in bits.
pub const SUBPIXEL_BITS: u32 = 8;
const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
const HALF_PIXEL: i64 = SUBPIXEL / 2;
/// Guard band in multiples of the clip-space w: triangles reaching further are clipped,
/// which keeps snapped coordinates small enough for exact 64-bit edge functions.
const GUARD_BAND: f32 = 32.0;
/// Triangles whose pixel-centre bounds hold at most this many centres are tested
/// centre by centre at setup, so the many that cover none cost no planes.
const TINY_CENTRES: i64 = 4;

/// An affine function of the pixel position, `value + dx·(x − ox) + dy·(y − oy)`, where
/// `(ox, oy)` is the triangle's first corner (shared by all its planes).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Plane {
    value: f32,
    dx: f32,
    dy: f32,
}

/// The slopes of planes over a triangle's three snapped corners, all sharing corner 0
/// as their origin.
struct PlaneBasis {
    x1: f64,
    y1: f64,
    x2: f64,
    y2: f64,
    det: f64,
}

impl PlaneBasis {
    fn new(p: [(f64, f64); 3]) -> PlaneBasis {
        let (x0, y0) = p[0];
        let (x1, y1) = (p[1].0 - x0, p[1].1 - y0);
        let (x2, y2) = (p[2].0 - x0, p[2].1 - y0);
        PlaneBasis {
            x1,
            y1,
            x2,
            y2,
            det: x1 * y2 - x2 * y1,
        }
    }

    /// The plane through the corner values `v`.
    #[inline]
    fn plane(&self, v: [f64; 3]) -> Plane {
        let (f1, f2) = (v[1] - v[0], v[2] - v[0]);
        Plane {
            value: v[0] as f32,
            dx: ((f1 * self.y2 - f2 * self.y1) / self.det) as f32,
            dy: ((f2 * self.x1 - f1 * self.x2) / self.det) as f32,
        }
    }
}

/// One edge function `E = a·X + b·Y + c` in sub-pixel units, positive inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Edge {
    a: i64,
    b: i64,
    /// `c` less the fill-rule bias: 0 where a pixel centre exactly on the edge belongs
    /// to this triangle (top or left edge), 1 where it belongs to the neighbour.
    c: i64,
}

impl Edge {
    #[inline]
    fn new(from: [i64; 2], to: [i64; 2]) -> Edge {
        let a = from[1] - to[1];
        let b = to[0] - from[0];
        let top_left = a > 0 || (a == 0 && b > 0);
        Edge {
            a,
            b,
            c: -(a * from[0] + b * from[1]) - i64::from(!top_left),
        }
    }

    /// The inside test at pixel row `y` as `s·x + k ≥ 0` over pixel columns `x`.
    #[inline]
    fn row_form(&self, y: i64) -> (i64, i64) {
        let py = y * SUBPIXEL + HALF_PIXEL;
        (
            self.a * SUBPIXEL,
            self.a * HALF_PIXEL + self.b * py + self.c,
        )
    }
}

/// A triangle ready to rasterise: its pixel bounds, exact edges and attribute planes.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleSetup {
    /// Index of the mesh triangle this came from (clipping may split one into several).
    pub triangle: u32,
    /// First pixel row whose centre may be covered.
    pub y_first: i32,
    /// Last pixel row whose centre may be covered.
    pub y_last: i32,
    /// First pixel column whose centre may be covered.
    pub x_first: i32,
    /// Last pixel column whose centre may be covered.
    pub x_last: i32,
    /// Snapped corners in sub-pixel units, ordered so the area is positive (y down).
    corners: [[i64; 2]; 3],
    /// Corner 0 in pixels: the origin of every plane.
    origin: [f32; 2],
    inv_w: Plane,
    b1_over_w: Plane,
    b2_over_w: Plane,
    depth: Plane,
    /// True when the triangle faces the camera (counter-clockwise in NDC).
    pub front_facing: bool,
    /// Few enough columns and a small enough extent for [`SmallCoverage`].
    small: bool,
}

/// A plane of a setup evaluated along one pixel row: `row + dx·(x + 0.5)`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct RowPlane {
    pub row: f32,
    pub dx: f32,
}

impl TriangleSetup {
    #[inline]
    pub(crate) fn edges(&self) -> [Edge; 3] {
        let [p0, p1, p2] = self.corners;
        [Edge::new(p0, p1), Edge::new(p1, p2), Edge::new(p2, p0)]
    }

    /// The inclusive pixel columns of row `y` whose centres are inside, clamped to
    /// `[0, width)`; `None` when the row misses the triangle.
    #[inline]
    pub fn span(&self, y: i32, width: u32) -> Option<(u32, u32)> {
        let mut lo: i64 = 0;
        let mut hi: i64 = i64::from(width) - 1;
        for e in &self.edges() {
            // Inside when a·(x·S + S/2) + b·Y + c ≥ 0, i.e. s·x + k ≥ 0.
            let (s, k) = e.row_form(i64::from(y));
            match s.signum() {
                1 => lo = lo.max(div_ceil(-k, s)),
                -1 => hi = hi.min(div_floor(k, -s)),
                _ if k < 0 => return None,
                _ => {}
            }
        }
        (lo <= hi).then_some((lo as u32, hi as u32))
    }

    /// The covered columns of row `y` found by testing each pixel centre of the
    /// triangle's column bounds: cheaper than [`span`](Self::span)'s divisions for
    /// triangles a few pixels wide, and the same columns.
    #[inline]
    pub(crate) fn span_by_centres(&self, edges: &[Edge; 3], y: i32) -> Option<(u32, u32)> {
        let forms = [0, 1, 2].map(|e| edges[e].row_form(i64::from(y)));
        let (mut x0, mut x1) = (i64::MAX, i64::MIN);
        for x in i64::from(self.x_first)..=i64::from(self.x_last) {
            let inside = (forms[0].0 * x + forms[0].1 >= 0)
                & (forms[1].0 * x + forms[1].1 >= 0)
                & (forms[2].0 * x + forms[2].1 >= 0);
            if inside {
                x0 = x0.min(x);
                x1 = x;
            }
        }
        (x0 <= x1).then_some((x0 as u32, x1 as u32))
    }

    /// Perspective-correct barycentric weights `(b0, b1, b2)` at a pixel position.
    #[inline]
    pub fn barycentrics(&self, x: f32, y: f32) -> Vec3 {
        let at = |p: &Plane| p.value + p.dx * (x - self.origin[0]) + p.dy * (y - self.origin[1]);
        let w = 1.0 / at(&self.inv_w);
        let b1 = at(&self.b1_over_w) * w;
        let b2 = at(&self.b2_over_w) * w;
        Vec3::new(1.0 - b1 - b2, b1, b2)
    }

    /// Depth along row `y` (pixel centre `yc`): `row + dx·(xc − ox)` per pixel.
    #[inline]
    pub(crate) fn depth_row(&self, yc: f32) -> (f32, f32, f32) {
        let p = &self.depth;
        (p.value + p.dy * (yc - self.origin[1]), p.dx, self.origin[0])
    }

    /// 1/w, b1/w and b2/w along the row whose centre is `yc`.
    #[inline]
    pub(crate) fn attribute_rows(&self, yc: f32) -> [RowPlane; 3] {
        let [ox, oy] = self.origin;
        [&self.inv_w, &self.b1_over_w, &self.b2_over_w].map(|p| RowPlane {
            row: p.value + p.dy * (yc - oy) - p.dx * ox,
            dx: p.dx,
        })
    }

    /// True when the setup's columns are few enough for [`span_by_centres`](Self::span_by_centres).
    #[inline]
    pub(crate) fn is_narrow(&self) -> bool {
        self.x_last - self.x_first < 8
    }

    /// Row-by-row coverage of the [`LANES`] columns from `x_first`, starting at row `y`,
    /// for a triangle small enough that its edge functions fit 32-bit integers there
    /// exactly (`small`), when those columns lie inside a row `width` pixels wide.
    #[inline]
    pub(crate) fn small_coverage(&self, y: i32, width: u32) -> Option<SmallCoverage> {
        if !self.small || self.x_first as usize + LANES > width as usize {
            return None;
        }
        let x = i64::from(self.x_first);
        let edges = self.edges();
        let mut cov = SmallCoverage {
            ramp: [[0; LANES]; 3],
            row: [0; 3],
            step: [0; 3],
        };
        for (e, edge) in edges.iter().enumerate() {
            let (s, k) = edge.row_form(i64::from(y));
            // Exact: see `SMALL_EXTENT` for the bound on every value.
            cov.row[e] = (s * x + k) as i32;
            cov.step[e] = (edge.b * SUBPIXEL) as i32;
            for (l, r) in cov.ramp[e].iter_mut().enumerate() {
                *r = (s * l as i64) as i32;
            }
        }
        Some(cov)
    }
}

/// Largest vertex extent, in sub-pixels, of a triangle whose edge functions over a
/// block of [`LANES`] columns fit 32 bits: every value there is at most
/// `2·e² + 8·S·e + 1 < 2³¹` for extent `e` (edge coefficients are at most `e`, and the
/// block reaches at most `8·S` past the extent).
const SMALL_EXTENT: i64 = 30_000;

/// The three edge functions of a small triangle over a block of [`LANES`] columns, one
/// row at a time, in exact 32-bit integers: a row's coverage is one vector compare.
pub(crate) struct SmallCoverage {
    /// Per edge, lane `l` of the current row has the value `row + ramp[l]`.
    ramp: [[i32; LANES]; 3],
    row: [i32; 3],
    step: [i32; 3],
}

impl SmallCoverage {
    /// The covered lanes of the current row (all ones where covered), then moves down a
    /// row.
    #[inline(always)]
    pub(crate) fn next_row(&mut self) -> [u32; LANES] {
        let mut mask = [0u32; LANES];
        for l in 0..LANES {
            // All three edges non-negative: the sign bit of their OR is clear.
            let any_negative = (self.row[0] + self.ramp[0][l])
                | (self.row[1] + self.ramp[1][l])
                | (self.row[2] + self.ramp[2][l]);
            mask[l] = !((any_negative >> 31) as u32);
        }
        for e in 0..3 {
            self.row[e] += self.step[e];
        }
        mask
    }
}

/// The spans of a triangle over consecutive rows, stepped exactly in integers: one
/// division per edge to start, none per row. Gives the same spans as
/// [`TriangleSetup::span`].
pub(crate) struct SpanWalker {
    edges: [EdgeWalk; 3],
    width: i64,
}

/// One edge's column bound: `f = ⌊k / m⌋` with remainder `rem`, for `s = ±m`.
#[derive(Clone, Copy)]
struct EdgeWalk {
    sign: i64,
    m: i64,
    f: i64,
    rem: i64,
    k: i64,
    dk: i64,
    step_q: i64,
    step_r: i64,
}

impl SpanWalker {
    /// A walker positioned at row `y`.
    pub(crate) fn new(edges: &[Edge; 3], y: i32, width: u32) -> SpanWalker {
        let edges = edges.map(|e| {
            let (s, k) = e.row_form(i64::from(y));
            let m = s.abs();
            let (f, step_q) = if m == 0 {
                (0, 0)
            } else {
                (div_floor(k, m), div_floor(e.b * SUBPIXEL, m))
            };
            EdgeWalk {
                sign: s.signum(),
                m,
                f,
                rem: k - f * m,
                k,
                dk: e.b * SUBPIXEL,
                step_q,
                step_r: e.b * SUBPIXEL - step_q * m,
            }
        });
        SpanWalker {
            edges,
            width: i64::from(width),
        }
    }

    /// The span of the current row (as [`TriangleSetup::span`]), then moves down a row.
    #[inline]
    pub(crate) fn next_span(&mut self) -> Option<(u32, u32)> {
        let mut lo: i64 = 0;
        let mut hi: i64 = self.width - 1;
        let mut empty = false;
        for e in &mut self.edges {
            match e.sign {
                1 => lo = lo.max(-e.f),
                -1 => hi = hi.min(e.f),
                _ => empty |= e.k < 0,
            }
            e.k += e.dk;
            e.f += e.step_q;
            e.rem += e.step_r;
            if e.rem >= e.m && e.m != 0 {
                e.rem -= e.m;
                e.f += 1;
            }
        }
        (!empty && lo <= hi).then_some((lo as u32, hi as u32))
    }
}

/// ⌊a / b⌋ for b > 0, exactly. A 64-bit integer division costs tens of cycles per row
/// edge; a truncated float quotient (no `floor`, which is a library call on baseline
/// x86-64) corrected by exact integer checks is several times cheaper.
#[inline]
fn div_floor(a: i64, b: i64) -> i64 {
    let mut q = (a as f64 / b as f64) as i64;
    while q * b > a {
        q -= 1;
    }
    while (q + 1) * b <= a {
        q += 1;
    }
    q
}

/// ⌈a / b⌉ for b > 0, exactly.
#[inline]
fn div_ceil(a: i64, b: i64) -> i64 {
    -div_floor(-a, b)
}

/// The mesh's vertices transformed for this frame, as two planes: where a vertex lies
/// inside the guard band its snapped position, which every triangle's rejection test
/// reads (eight bytes a vertex, so many fit in cache), and its clip-space z and w,
/// read only for triangles that survive it.
#[derive(Clone, Debug, Default)]
pub(crate) struct ScreenVertices {
    /// Snapped position in sub-pixel units; [`OUTSIDE`] when the vertex is outside the
    /// near plane or the guard band (or its position does not fit), so its triangles
    /// are clipped.
    snapped: Vec<[i32; 2]>,
    /// Clip-space z and w.
    zw: Vec<[f32; 2]>,
}

/// The snapped position of a vertex that needs clipping.
const OUTSIDE: [i32; 2] = [i32::MIN, i32::MIN];

impl ScreenVertices {
    /// Transforms and snaps every mesh vertex for an image of `width × height`.
    pub(crate) fn transform(
        &mut self,
        clip_from_model: Mat4,
        positions: &[Vec3],
        width: u32,
        height: u32,
    ) {
        self.snapped.resize(positions.len(), OUTSIDE);
        self.zw.resize(positions.len(), [0.0; 2]);
        self.snapped
            .par_iter_mut()
            .zip(self.zw.par_iter_mut())
            .zip(positions.par_iter())
            .for_each(|((snapped, zw), p)| {
                let c = clip_from_model * p.extend(1.0);
                let inside = clip_distances(c).iter().all(|&d| d >= 0.0);
                let s = snap(c, width, height);
                let fits = |v: i64| i32::try_from(v).is_ok_and(|v| v != i32::MIN);
                *snapped = if inside && fits(s[0]) && fits(s[1]) {
                    [s[0] as i32, s[1] as i32]
                } else {
                    OUTSIDE
                };
                *zw = [c.z, c.w];
            });
    }
}

/// A clip-space position's snapped pixel position, sub-pixel units, y down.
#[inline]
fn snap(c: Vec4, width: u32, height: u32) -> [i64; 2] {
    let inv_w = 1.0 / f64::from(c.w);
    let sx = (f64::from(c.x) * inv_w * 0.5 + 0.5) * f64::from(width);
    let sy = (0.5 - f64::from(c.y) * inv_w * 0.5) * f64::from(height);
    [
        round_to_i64(sx * SUBPIXEL as f64),
        round_to_i64(sy * SUBPIXEL as f64),
    ]
}

/// `x.round() as i64` (half away from zero, saturating, NaN to 0) without the library
/// call `round` is on baseline x86-64: truncate, then correct by the exact remainder.
#[inline]
fn round_to_i64(x: f64) -> i64 {
    let t = x as i64;
    let rest = x - t as f64;
    if rest >= 0.5 {
        t.saturating_add(1)
    } else if rest <= -0.5 {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// A triangle's snapped corners that cover a pixel centre, ordered so the area is
/// positive, with its pixel-centre bounds: what survives the rejection tests.
struct Covering {
    corners: [[i64; 2]; 3],
    /// Corners 1 and 2 of the input were swapped to order them.
    swapped: bool,
    front_facing: bool,
    x: [i64; 2],
    y: [i64; 2],
    /// Largest extent of the corners, sub-pixels.
    extent: i64,
}

/// A clip-space vertex with its barycentric weights in the original triangle.
#[derive(Clone, Copy, Debug)]
struct ClipVertex {
    clip: Vec4,
    bary: Vec3,
}

/// The planes a triangle is clipped against: near (z ≥ 0) and the guard band.
fn clip_distances(v: Vec4) -> [f32; 5] {
    [
        v.z,
        GUARD_BAND * v.w - v.x,
        GUARD_BAND * v.w + v.x,
        GUARD_BAND * v.w - v.y,
        GUARD_BAND * v.w + v.y,
    ]
}

/// The scene data every triangle's setup reads.
pub(crate) struct SetupInputs<'a> {
    pub vertices: &'a ScreenVertices,
    /// For triangles that must be clipped: the model positions and their transform.
    pub positions: &'a [Vec3],
    pub clip_from_model: Mat4,
    pub width: u32,
    pub height: u32,
    pub cull_backfaces: bool,
}

/// Sets up triangles `first ..` (the slice `triangles`), appending zero or more setups
/// per triangle in triangle order (more than one when a triangle is clipped).
pub(crate) fn setup_triangles_into(
    input: &SetupInputs<'_>,
    first: u32,
    triangles: &[[u32; 3]],
    out: &mut Vec<TriangleSetup>,
) {
    const AXES: [Vec3; 3] = [Vec3::X, Vec3::Y, Vec3::Z];
    let vertices = input.vertices;
    for (i, tri) in triangles.iter().enumerate() {
        let triangle = first + i as u32;
        let snapped = tri.map(|k| vertices.snapped[k as usize]);
        if snapped.contains(&OUTSIDE) {
            let clip = tri.map(|k| input.clip_from_model * input.positions[k as usize].extend(1.0));
            setup_clipped(triangle, clip, input, out);
        } else if let Some(covering) = cover_test(snapped.map(|p| p.map(i64::from)), input) {
            let zw = tri.map(|k| vertices.zw[k as usize]);
            push_setup(triangle, &covering, zw, AXES, out);
        }
    }
}

/// Clips a triangle that leaves the guard band or crosses the near plane
/// (Sutherland–Hodgman against each plane in turn) and sets up the fan of what is left.
fn setup_clipped(
    triangle: u32,
    clip: [Vec4; 3],
    input: &SetupInputs<'_>,
    out: &mut Vec<TriangleSetup>,
) {
    let mut polygon: Vec<ClipVertex> = vec![
        ClipVertex {
            clip: clip[0],
            bary: Vec3::X,
        },
        ClipVertex {
            clip: clip[1],
            bary: Vec3::Y,
        },
        ClipVertex {
            clip: clip[2],
            bary: Vec3::Z,
        },
    ];
    for plane in 0..5 {
        let mut next = Vec::with_capacity(polygon.len() + 2);
        for i in 0..polygon.len() {
            let a = polygon[i];
            let b = polygon[(i + 1) % polygon.len()];
            let da = clip_distances(a.clip)[plane];
            let db = clip_distances(b.clip)[plane];
            if da >= 0.0 {
                next.push(a);
            }
            if (da >= 0.0) != (db >= 0.0) {
                let t = da / (da - db);
                next.push(ClipVertex {
                    clip: a.clip.lerp(b.clip, t),
                    bary: a.bary.lerp(b.bary, t),
                });
            }
        }
        polygon = next;
        if polygon.len() < 3 {
            return;
        }
    }
    for i in 1..polygon.len() - 1 {
        let fan = [&polygon[0], &polygon[i], &polygon[i + 1]];
        let snapped = fan.map(|v| snap(v.clip, input.width, input.height));
        if let Some(covering) = cover_test(snapped, input) {
            let zw = fan.map(|v| [v.clip.z, v.clip.w]);
            push_setup(triangle, &covering, zw, fan.map(|v| v.bary), out);
        }
    }
}

/// The rejection tests on a triangle's snapped corners: `None` when it covers no pixel
/// centre (zero area, culled, between pixel centres, or a tiny one whose centres all
/// miss), so no plane is computed for it.
#[inline]
fn cover_test(mut corners: [[i64; 2]; 3], input: &SetupInputs<'_>) -> Option<Covering> {
    let [p0, p1, p2] = corners;
    let area2 = (p1[0] - p0[0]) * (p2[1] - p0[1]) - (p2[0] - p0[0]) * (p1[1] - p0[1]);
    if area2 == 0 {
        return None;
    }
    // With y pointing down, a triangle counter-clockwise in NDC has negative area.
    let front_facing = area2 < 0;
    if input.cull_backfaces && !front_facing {
        return None;
    }
    if front_facing {
        corners.swap(1, 2);
    }
    let lo = |k: usize| corners[0][k].min(corners[1][k]).min(corners[2][k]);
    let hi = |k: usize| corners[0][k].max(corners[1][k]).max(corners[2][k]);
    // The first and last pixel centres (at +1/2) inside [lo, hi], clamped to the image.
    let first_centre = |lo: i64| -((HALF_PIXEL - lo) >> SUBPIXEL_BITS);
    let last_centre = |hi: i64| (hi - HALF_PIXEL) >> SUBPIXEL_BITS;
    let x = [
        first_centre(lo(0)).max(0),
        last_centre(hi(0)).min(i64::from(input.width) - 1),
    ];
    let y = [
        first_centre(lo(1)).max(0),
        last_centre(hi(1)).min(i64::from(input.height) - 1),
    ];
    if x[0] > x[1] || y[0] > y[1] {
        return None;
    }
    if (x[1] - x[0] + 1) * (y[1] - y[0] + 1) <= TINY_CENTRES {
        let edges = [
            Edge::new(corners[0], corners[1]),
            Edge::new(corners[1], corners[2]),
            Edge::new(corners[2], corners[0]),
        ];
        let covered = (y[0]..=y[1]).any(|y| {
            let forms = edges.map(|e| e.row_form(y));
            (x[0]..=x[1]).any(|x| forms.iter().all(|&(s, k)| s * x + k >= 0))
        });
        if !covered {
            return None;
        }
    }
    Some(Covering {
        corners,
        swapped: front_facing,
        front_facing,
        x,
        y,
        extent: (hi(0) - lo(0)).max(hi(1) - lo(1)),
    })
}

/// The setup of a covering triangle: its planes from the corners' clip-space z and w
/// and barycentric weights (in the input's corner order).
#[inline]
fn push_setup(
    triangle: u32,
    c: &Covering,
    mut zw: [[f32; 2]; 3],
    mut bary: [Vec3; 3],
    out: &mut Vec<TriangleSetup>,
) {
    if c.swapped {
        zw.swap(1, 2);
        bary.swap(1, 2);
    }
    let px = c
        .corners
        .map(|p| (p[0] as f64 / SUBPIXEL as f64, p[1] as f64 / SUBPIXEL as f64));
    let basis = PlaneBasis::new(px);
    let inv_w = zw.map(|[_, w]| 1.0 / f64::from(w));
    out.push(TriangleSetup {
        triangle,
        y_first: c.y[0] as i32,
        y_last: c.y[1] as i32,
        x_first: c.x[0] as i32,
        x_last: c.x[1] as i32,
        corners: c.corners,
        origin: [px[0].0 as f32, px[0].1 as f32],
        inv_w: basis.plane(inv_w),
        b1_over_w: basis.plane([0, 1, 2].map(|i| f64::from(bary[i].y) * inv_w[i])),
        b2_over_w: basis.plane([0, 1, 2].map(|i| f64::from(bary[i].z) * inv_w[i])),
        depth: basis.plane([0, 1, 2].map(|i| f64::from(zw[i][0]) * inv_w[i])),
        front_facing: c.front_facing,
        small: c.x[1] - c.x[0] < LANES as i64 && c.extent <= SMALL_EXTENT,
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Sets up one triangle given in clip space (w = 1) for a `width × height` image.
    fn setup_sized(clip: [Vec4; 3], width: u32, height: u32) -> Vec<TriangleSetup> {
        let positions = clip.map(|c| c.truncate() / c.w);
        let mut vertices = ScreenVertices::default();
        vertices.transform(Mat4::IDENTITY, &positions, width, height);
        let input = SetupInputs {
            vertices: &vertices,
            positions: &positions,
            clip_from_model: Mat4::IDENTITY,
            width,
            height,
            cull_backfaces: false,
        };
        let mut out = Vec::new();
        setup_triangles_into(&input, 0, &[[0, 1, 2]], &mut out);
        out
    }

    fn setup(clip: [Vec4; 3]) -> Vec<TriangleSetup> {
        setup_sized(clip, 8, 8)
    }

    #[test]
    fn two_triangles_sharing_a_diagonal_cover_each_pixel_once() {
        // The square split along its diagonal: every pixel centre on the diagonal lies
        // exactly on the shared edge, so the fill rule must give it to one side only.
        let (tl, bl, br, tr) = (
            Vec4::new(-1.0, 1.0, 0.5, 1.0),
            Vec4::new(-1.0, -1.0, 0.5, 1.0),
            Vec4::new(1.0, -1.0, 0.5, 1.0),
            Vec4::new(1.0, 1.0, 0.5, 1.0),
        );
        let mut count = [[0u8; 8]; 8];
        for tri in [[tl, bl, br], [tl, br, tr]] {
            for s in setup(tri) {
                for y in s.y_first..=s.y_last {
                    if let Some((x0, x1)) = s.span(y, 8) {
                        for x in x0..=x1 {
                            count[y as usize][x as usize] += 1;
                        }
                    }
                }
            }
        }
        assert_eq!(count, [[1u8; 8]; 8]);
    }

    #[test]
    fn span_walker_and_centre_tests_match_span_on_every_row() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32 * 2.6 - 1.3
        };
        let mut rows = 0;
        for _ in 0..3000 {
            let clip = [0, 1, 2].map(|_| Vec4::new(next(), next(), 0.5, 1.0));
            for s in &setup_sized(clip, 61, 47) {
                let edges = s.edges();
                let mut walker = SpanWalker::new(&edges, s.y_first, 61);
                for y in s.y_first..=s.y_last {
                    let span = s.span(y, 61);
                    assert_eq!(walker.next_span(), span, "row {y}");
                    assert_eq!(s.span_by_centres(&edges, y), span, "row {y}");
                    rows += 1;
                }
            }
        }
        assert!(rows > 10_000);
    }

    #[test]
    fn fast_rounding_is_round() {
        let mut state = 0x51_7cc1_b727_220au64;
        let mut cases = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            1.5,
            -2.5,
            0.49999999999999994,
            -0.49999999999999994,
            4503599627370495.5,
            4503599627370497.0,
            9.3e18,
            -9.3e18,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        for _ in 0..100_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            cases.push(f64::from_bits(state) % 1e7);
            cases.push((state >> 11) as f64 / 256.0 - 1e13);
        }
        for x in cases {
            assert_eq!(round_to_i64(x), x.round() as i64, "{x}");
        }
    }

    #[test]
    fn fast_division_is_exact() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        for _ in 0..200_000 {
            let a = (next() >> 12) as i64 - (1 << 51);
            let b = ((next() >> 30) as i64).max(1);
            assert_eq!(div_floor(a, b), a.div_euclid(b), "{a} / {b}");
            assert_eq!(div_ceil(a, b), -((-a).div_euclid(b)), "{a} / {b}");
        }
        for (a, b) in [
            (0, 1),
            (-1, 256),
            (255, 256),
            (256, 256),
            (-256, 256),
            (i64::from(i32::MAX), 3),
        ] {
            assert_eq!(div_floor(a, b), a.div_euclid(b));
        }
    }

    #[test]
    fn near_plane_clipping_splits_and_keeps_barycentrics() {
        // One vertex behind the camera (z < 0): the visible part becomes two triangles.
        let s = setup([
            Vec4::new(-0.5, -0.5, 0.5, 1.0),
            Vec4::new(0.5, -0.5, 0.5, 1.0),
            Vec4::new(0.0, 0.5, -1.0, 1.0),
        ]);
        assert_eq!(s.len(), 2);
        for t in &s {
            let b = t.barycentrics(4.0, 5.0);
            assert!((b.x + b.y + b.z - 1.0).abs() < 1e-5);
            let (row, dx, ox) = t.depth_row(5.0);
            assert!(row + dx * (4.0 - ox) >= -1e-6);
        }
    }
}
