//! Triangle setup: clipping in homogeneous space, snapping to a fixed-point grid,
//! edge functions with the top-left fill rule, and attribute planes.

use glam::{Mat4, Vec3, Vec4};

/// Sub-pixel precision of snapped vertex positions, in bits.
pub const SUBPIXEL_BITS: u32 = 8;
const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
const HALF_PIXEL: i64 = SUBPIXEL / 2;
/// Guard band in multiples of the clip-space w: triangles reaching further are clipped,
/// which keeps snapped coordinates small enough for exact 64-bit edge functions.
const GUARD_BAND: f32 = 32.0;

/// An affine function of the pixel position, `value = origin_value + dx·(x − ox) + dy·(y − oy)`,
/// evaluated at pixel centres.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Plane {
    /// Value at the origin.
    pub origin_value: f32,
    /// Change per pixel to the right.
    pub dx: f32,
    /// Change per pixel down.
    pub dy: f32,
    /// Origin x, pixels.
    pub ox: f32,
    /// Origin y, pixels.
    pub oy: f32,
}

impl Plane {
    fn through(p: [(f64, f64); 3], v: [f64; 3]) -> Plane {
        let (x0, y0) = p[0];
        let (x1, y1) = (p[1].0 - x0, p[1].1 - y0);
        let (x2, y2) = (p[2].0 - x0, p[2].1 - y0);
        let det = x1 * y2 - x2 * y1;
        let (f1, f2) = (v[1] - v[0], v[2] - v[0]);
        let dx = (f1 * y2 - f2 * y1) / det;
        let dy = (f2 * x1 - f1 * x2) / det;
        Plane {
            origin_value: v[0] as f32,
            dx: dx as f32,
            dy: dy as f32,
            ox: x0 as f32,
            oy: y0 as f32,
        }
    }

    /// The value at a point given in pixels (pixel centres are at +0.5).
    #[inline]
    pub fn at(&self, x: f32, y: f32) -> f32 {
        self.origin_value + self.dx * (x - self.ox) + self.dy * (y - self.oy)
    }
}

/// One edge function `E = a·X + b·Y + c` in sub-pixel units, positive inside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Edge {
    a: i64,
    b: i64,
    c: i64,
    /// 0 where a pixel centre exactly on the edge belongs to this triangle (top or left
    /// edge), 1 where it belongs to the neighbour.
    bias: i64,
    /// Row step of the column bound, `⌊b·S / |a·S|⌋`, and its remainder (for
    /// [`SpanWalker`]); zero for horizontal edges.
    step_q: i64,
    step_r: i64,
}

impl Edge {
    fn new(from: (i64, i64), to: (i64, i64)) -> Edge {
        let a = from.1 - to.1;
        let b = to.0 - from.0;
        let c = -(a * from.0 + b * from.1);
        let top_left = a > 0 || (a == 0 && b > 0);
        let m = (a * SUBPIXEL).abs();
        let (step_q, step_r) = if m == 0 {
            (0, 0)
        } else {
            let q = div_floor(b * SUBPIXEL, m);
            (q, b * SUBPIXEL - q * m)
        };
        Edge {
            a,
            b,
            c,
            bias: i64::from(!top_left),
            step_q,
            step_r,
        }
    }

    /// The inside test at pixel row `y` as `s·x + k ≥ 0` over pixel columns `x`.
    #[inline]
    fn row_form(&self, y: i64) -> (i64, i64) {
        let py = y * SUBPIXEL + HALF_PIXEL;
        (
            self.a * SUBPIXEL,
            self.a * HALF_PIXEL + self.b * py + self.c - self.bias,
        )
    }
}

/// A triangle ready to rasterise: its pixel rows, exact edges and attribute planes.
#[derive(Clone, Debug, PartialEq)]
pub struct TriangleSetup {
    /// Index of the mesh triangle this came from (clipping may split one into several).
    pub triangle: u32,
    /// First pixel row whose centre may be covered.
    pub y_first: i32,
    /// Last pixel row whose centre may be covered.
    pub y_last: i32,
    edges: [Edge; 3],
    /// 1/w, for perspective-correct interpolation.
    pub inv_w: Plane,
    /// Barycentric weight of the triangle's corner 1, divided by w.
    pub b1_over_w: Plane,
    /// Barycentric weight of corner 2, divided by w.
    pub b2_over_w: Plane,
    /// Depth, clip z / w in [0, 1].
    pub depth: Plane,
    /// True when the triangle faces the camera (counter-clockwise in NDC).
    pub front_facing: bool,
}

impl TriangleSetup {
    /// The inclusive pixel columns of row `y` whose centres are inside, clamped to
    /// `[0, width)`; `None` when the row misses the triangle.
    #[inline]
    pub fn span(&self, y: i32, width: u32) -> Option<(u32, u32)> {
        let mut lo: i64 = 0;
        let mut hi: i64 = i64::from(width) - 1;
        for e in &self.edges {
            // Inside when a·(x·S + S/2) + b·Y + c − bias ≥ 0, i.e. s·x + k ≥ 0.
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

    /// Perspective-correct barycentric weights `(b0, b1, b2)` at a pixel position.
    #[inline]
    pub fn barycentrics(&self, x: f32, y: f32) -> Vec3 {
        let w = 1.0 / self.inv_w.at(x, y);
        let b1 = self.b1_over_w.at(x, y) * w;
        let b2 = self.b2_over_w.at(x, y) * w;
        Vec3::new(1.0 - b1 - b2, b1, b2)
    }
}

/// The spans of a triangle over consecutive rows, stepped exactly in integers: one
/// division per edge to start, none per row. Gives the same spans as
/// [`TriangleSetup::span`].
pub struct SpanWalker {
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
    pub fn new(setup: &TriangleSetup, y: i32, width: u32) -> SpanWalker {
        let edges = setup.edges.map(|e| {
            let (s, k) = e.row_form(i64::from(y));
            let m = s.abs();
            let f = if m == 0 { 0 } else { div_floor(k, m) };
            EdgeWalk {
                sign: s.signum(),
                m,
                f,
                rem: k - f * m,
                k,
                dk: e.b * SUBPIXEL,
                step_q: e.step_q,
                step_r: e.step_r,
            }
        });
        SpanWalker {
            edges,
            width: i64::from(width),
        }
    }

    /// The span of the current row (as [`TriangleSetup::span`]), then moves down a row.
    #[inline]
    pub fn next_span(&mut self) -> Option<(u32, u32)> {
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

/// Sets up one mesh triangle, appending zero or more setups (more than one when the
/// triangle is clipped).
pub(crate) fn setup_triangle(
    triangle: u32,
    clip: [Vec4; 3],
    width: u32,
    height: u32,
    cull_backfaces: bool,
    out: &mut Vec<TriangleSetup>,
) {
    let corners = [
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
    let inside = |v: &ClipVertex| clip_distances(v.clip).iter().all(|&d| d >= 0.0);
    if corners.iter().all(inside) {
        emit(triangle, corners, width, height, cull_backfaces, out);
        return;
    }
    // Sutherland–Hodgman against each plane in turn.
    let mut polygon: Vec<ClipVertex> = corners.to_vec();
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
        emit(
            triangle,
            [polygon[0], polygon[i], polygon[i + 1]],
            width,
            height,
            cull_backfaces,
            out,
        );
    }
}

fn emit(
    triangle: u32,
    mut v: [ClipVertex; 3],
    width: u32,
    height: u32,
    cull_backfaces: bool,
    out: &mut Vec<TriangleSetup>,
) {
    let (w, h) = (f64::from(width), f64::from(height));
    let snap = |c: Vec4| {
        let inv_w = 1.0 / f64::from(c.w);
        let sx = (f64::from(c.x) * inv_w * 0.5 + 0.5) * w;
        let sy = (0.5 - f64::from(c.y) * inv_w * 0.5) * h;
        (
            (sx * SUBPIXEL as f64).round() as i64,
            (sy * SUBPIXEL as f64).round() as i64,
        )
    };
    let mut s = v.map(|c| snap(c.clip));
    let area2 = (s[1].0 - s[0].0) * (s[2].1 - s[0].1) - (s[2].0 - s[0].0) * (s[1].1 - s[0].1);
    if area2 == 0 {
        return;
    }
    // With y pointing down, a triangle counter-clockwise in NDC has negative area.
    let front_facing = area2 < 0;
    if cull_backfaces && !front_facing {
        return;
    }
    if area2 < 0 {
        v.swap(1, 2);
        s.swap(1, 2);
    }
    let edges = [
        Edge::new(s[0], s[1]),
        Edge::new(s[1], s[2]),
        Edge::new(s[2], s[0]),
    ];
    let y_min = s.iter().map(|p| p.1).min().unwrap_or(0);
    let y_max = s.iter().map(|p| p.1).max().unwrap_or(0);
    let y_first = div_ceil(y_min - HALF_PIXEL, SUBPIXEL).max(0);
    let y_last = (y_max - HALF_PIXEL)
        .div_euclid(SUBPIXEL)
        .min(i64::from(height) - 1);
    if y_first > y_last {
        return;
    }
    let px = s.map(|p| (p.0 as f64 / SUBPIXEL as f64, p.1 as f64 / SUBPIXEL as f64));
    let inv_w = v.map(|c| 1.0 / f64::from(c.clip.w));
    out.push(TriangleSetup {
        triangle,
        y_first: y_first as i32,
        y_last: y_last as i32,
        edges,
        inv_w: Plane::through(px, inv_w),
        b1_over_w: Plane::through(px, [0, 1, 2].map(|i| f64::from(v[i].bary.y) * inv_w[i])),
        b2_over_w: Plane::through(px, [0, 1, 2].map(|i| f64::from(v[i].bary.z) * inv_w[i])),
        depth: Plane::through(px, [0, 1, 2].map(|i| f64::from(v[i].clip.z) * inv_w[i])),
        front_facing,
    });
}

/// Transforms model positions to clip space.
pub(crate) fn to_clip(clip_from_model: Mat4, positions: &[Vec3]) -> Vec<Vec4> {
    positions
        .iter()
        .map(|p| clip_from_model * p.extend(1.0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn setup(clip: [Vec4; 3]) -> Vec<TriangleSetup> {
        let mut out = Vec::new();
        setup_triangle(0, clip, 8, 8, false, &mut out);
        out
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
    fn span_walker_matches_span_on_every_row() {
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
            let mut out = Vec::new();
            setup_triangle(0, clip, 61, 47, false, &mut out);
            for s in &out {
                let mut walker = SpanWalker::new(s, s.y_first, 61);
                for y in s.y_first..=s.y_last {
                    assert_eq!(walker.next_span(), s.span(y, 61), "row {y}");
                    rows += 1;
                }
            }
        }
        assert!(rows > 10_000);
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
            assert!(t.depth.at(4.0, 5.0) >= -1e-6);
        }
    }
}
