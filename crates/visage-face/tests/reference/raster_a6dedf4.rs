//! The rasteriser as it was at commit a6dedf4, before the dense-mesh rewrite, frozen as
//! the reference the new one must match bit for bit: clipping, 8-bit snapping, the
//! top-left rule, depth, triangle ids and every attribute of the G-buffer. It runs as
//! one band over the whole image (its output never depended on the banding).

use glam::{Mat3, Vec2, Vec3, Vec4};
use visage_render::Scene;
use visage_render::raster::NO_TRIANGLE;

const SUBPIXEL_BITS: u32 = 8;
const SUBPIXEL: i64 = 1 << SUBPIXEL_BITS;
const HALF_PIXEL: i64 = SUBPIXEL / 2;
const GUARD_BAND: f32 = 32.0;

#[derive(Clone, Copy, Debug, Default)]
pub struct Plane {
    origin_value: f32,
    dx: f32,
    dy: f32,
    ox: f32,
    oy: f32,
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
}

#[derive(Clone, Copy, Debug)]
struct Edge {
    a: i64,
    b: i64,
    c: i64,
    bias: i64,
}

impl Edge {
    fn new(from: (i64, i64), to: (i64, i64)) -> Edge {
        let a = from.1 - to.1;
        let b = to.0 - from.0;
        let c = -(a * from.0 + b * from.1);
        let top_left = a > 0 || (a == 0 && b > 0);
        Edge {
            a,
            b,
            c,
            bias: i64::from(!top_left),
        }
    }
}

#[derive(Clone, Debug)]
pub struct Setup {
    pub triangle: u32,
    y_first: i32,
    y_last: i32,
    edges: [Edge; 3],
    inv_w: Plane,
    b1_over_w: Plane,
    b2_over_w: Plane,
    depth: Plane,
}

impl Setup {
    fn span(&self, y: i32, width: u32) -> Option<(u32, u32)> {
        let mut lo: i64 = 0;
        let mut hi: i64 = i64::from(width) - 1;
        for e in &self.edges {
            let py = i64::from(y) * SUBPIXEL + HALF_PIXEL;
            let (s, k) = (e.a * SUBPIXEL, e.a * HALF_PIXEL + e.b * py + e.c - e.bias);
            match s.signum() {
                1 => lo = lo.max((-k).div_euclid(s) + i64::from((-k).rem_euclid(s) != 0)),
                -1 => hi = hi.min(k.div_euclid(-s)),
                _ if k < 0 => return None,
                _ => {}
            }
        }
        (lo <= hi).then_some((lo as u32, hi as u32))
    }
}

#[derive(Clone, Copy)]
struct ClipVertex {
    clip: Vec4,
    bary: Vec3,
}

fn clip_distances(v: Vec4) -> [f32; 5] {
    [
        v.z,
        GUARD_BAND * v.w - v.x,
        GUARD_BAND * v.w + v.x,
        GUARD_BAND * v.w - v.y,
        GUARD_BAND * v.w + v.y,
    ]
}

fn setup_triangle(
    triangle: u32,
    clip: [Vec4; 3],
    width: u32,
    height: u32,
    cull: bool,
    out: &mut Vec<Setup>,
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
        emit(triangle, corners, width, height, cull, out);
        return;
    }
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
            cull,
            out,
        );
    }
}

fn emit(
    triangle: u32,
    mut v: [ClipVertex; 3],
    width: u32,
    height: u32,
    cull: bool,
    out: &mut Vec<Setup>,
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
    let front_facing = area2 < 0;
    if cull && !front_facing {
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
    let y_first = -(-(y_min - HALF_PIXEL)).div_euclid(SUBPIXEL);
    let y_first = y_first.max(0);
    let y_last = (y_max - HALF_PIXEL)
        .div_euclid(SUBPIXEL)
        .min(i64::from(height) - 1);
    if y_first > y_last {
        return;
    }
    let px = s.map(|p| (p.0 as f64 / SUBPIXEL as f64, p.1 as f64 / SUBPIXEL as f64));
    let inv_w = v.map(|c| 1.0 / f64::from(c.clip.w));
    out.push(Setup {
        triangle,
        y_first: y_first as i32,
        y_last: y_last as i32,
        edges,
        inv_w: Plane::through(px, inv_w),
        b1_over_w: Plane::through(px, [0, 1, 2].map(|i| f64::from(v[i].bary.y) * inv_w[i])),
        b2_over_w: Plane::through(px, [0, 1, 2].map(|i| f64::from(v[i].bary.z) * inv_w[i])),
        depth: Plane::through(px, [0, 1, 2].map(|i| f64::from(v[i].clip.z) * inv_w[i])),
    });
}

/// The G-buffer planes the reference fills.
pub struct Reference {
    pub setups: Vec<Setup>,
    pub depth: Vec<f32>,
    pub setup: Vec<u32>,
    pub triangle: Vec<u32>,
    pub nx: Vec<f32>,
    pub ny: Vec<f32>,
    pub nz: Vec<f32>,
    pub b1: Vec<f32>,
    pub b2: Vec<f32>,
    pub albedo: [Vec<f32>; 3],
    pub spec: Vec<f32>,
    pub region: Vec<u8>,
    pub row_covered: Vec<[u32; 2]>,
    pub row_spans: Vec<[u32; 2]>,
}

/// Rasterises `scene` as commit a6dedf4 did.
pub fn rasterize(scene: &Scene, width: u32, height: u32) -> Reference {
    let mesh = &scene.mesh;
    let clip_from_model = scene.clip_from_model(width, height);
    let clip: Vec<Vec4> = mesh
        .positions
        .iter()
        .map(|p| clip_from_model * p.extend(1.0))
        .collect();
    let mut setups = Vec::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let corners = tri.map(|v| clip[v as usize]);
        setup_triangle(
            t as u32,
            corners,
            width,
            height,
            scene.cull_backfaces,
            &mut setups,
        );
    }
    let n = (width * height) as usize;
    let w = width as usize;
    let mut r = Reference {
        setups: Vec::new(),
        depth: vec![f32::INFINITY; n],
        setup: vec![NO_TRIANGLE; n],
        triangle: vec![NO_TRIANGLE; n],
        nx: vec![0.0; n],
        ny: vec![0.0; n],
        nz: vec![0.0; n],
        b1: vec![0.0; n],
        b2: vec![0.0; n],
        albedo: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        spec: vec![0.0; n],
        region: vec![0; n],
        row_covered: vec![[width, 0]; height as usize],
        row_spans: vec![[0, 0]; height as usize],
    };
    // Depth pass.
    for (si, s) in setups.iter().enumerate() {
        for y in s.y_first..=s.y_last {
            let Some((x0, x1)) = s.span(y, width) else {
                continue;
            };
            let extent = &mut r.row_covered[y as usize];
            *extent = [extent[0].min(x0), extent[1].max(x1 + 1)];
            let yc = y as f32 + 0.5;
            let row_depth = s.depth.origin_value + s.depth.dy * (yc - s.depth.oy);
            for x in x0..=x1 {
                let i = y as usize * w + x as usize;
                let xc = x as f32 + 0.5;
                let z = row_depth + s.depth.dx * (xc - s.depth.ox);
                if z < r.depth[i] {
                    r.depth[i] = z;
                    r.setup[i] = si as u32;
                }
            }
        }
    }
    // Resolve pass.
    let normal_from_model = Mat3::from_mat4(scene.world_from_model)
        .inverse()
        .transpose();
    let normals: Vec<Vec3> = mesh
        .normals
        .iter()
        .map(|n| (normal_from_model * *n).normalize_or_zero())
        .collect();
    let label = |v: u32| scene.labels.get(v as usize).copied().unwrap_or(0);
    for y in 0..height as usize {
        let yc = y as f32 + 0.5;
        let [first, end] = r.row_covered[y];
        for x in first as usize..(end as usize).min(w) {
            let i = y * w + x;
            let si = r.setup[i];
            if si == NO_TRIANGLE {
                continue;
            }
            let s = &setups[si as usize];
            let t = s.triangle as usize;
            let [n0, n1, n2] = mesh.triangles[t].map(|v| normals[v as usize]);
            let [uv0, uv1, uv2] = mesh.corner_uvs.as_ref().map_or([Vec2::ZERO; 3], |u| u[t]);
            let row_value = |p: &Plane| p.origin_value + p.dy * (yc - p.oy) - p.dx * p.ox;
            let xc = x as f32 + 0.5;
            let wv = 1.0 / (row_value(&s.inv_w) + s.inv_w.dx * xc);
            let b1 = (row_value(&s.b1_over_w) + s.b1_over_w.dx * xc) * wv;
            let b2 = (row_value(&s.b2_over_w) + s.b2_over_w.dx * xc) * wv;
            let b0 = 1.0 - b1 - b2;
            r.nx[i] = n0.x * b0 + n1.x * b1 + n2.x * b2;
            r.ny[i] = n0.y * b0 + n1.y * b1 + n2.y * b2;
            r.nz[i] = n0.z * b0 + n1.z * b1 + n2.z * b2;
            r.b1[i] = b1;
            r.b2[i] = b2;
            let uv = Vec2::new(
                uv0.x * b0 + uv1.x * b1 + uv2.x * b2,
                uv0.y * b0 + uv1.y * b1 + uv2.y * b2,
            );
            r.triangle[i] = s.triangle;
            let [a, b, c] = mesh.triangles[t].map(label);
            r.region[i] = if b == c { b } else { a };
            let maps = &mesh.materials[mesh.triangle_material[t] as usize];
            let use_maps = scene.material.use_maps;
            let albedo = match (&maps.albedo, use_maps) {
                (Some(map), true) => map.sample(uv) * maps.albedo_factor,
                (None, true) => scene.material.albedo * maps.albedo_factor,
                _ => scene.material.albedo,
            };
            (r.albedo[0][i], r.albedo[1][i], r.albedo[2][i]) = (albedo.x, albedo.y, albedo.z);
            r.spec[i] = match (&maps.specular, use_maps) {
                (Some(map), true) => map.sample(uv).x,
                _ => 1.0,
            };
            let spans = &mut r.row_spans[y];
            let run_start = x == first as usize || r.setup[i - 1] != si;
            *spans = [spans[0] + u32::from(run_start), spans[1] + 1];
        }
    }
    r.setups = setups;
    r
}
