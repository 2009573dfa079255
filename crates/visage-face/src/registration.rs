//! Surface registration: the closest point on a mesh's triangles, the rigid (or
//! similarity) transform that best maps one point set onto another, and robust
//! point-to-plane iterative closest points (ICP) of points onto a surface. Asymmetry and scan-to-scan comparison build on it.

use std::borrow::Cow;

use glam::{Mat3, Mat4, Quat, Vec3};
use rayon::prelude::*;

use crate::regions::{MeshContext, Topology, VertexIndex};

/// A triangle surface in millimetres, for closest-point queries: positions and their
/// nearest-vertex index over a mesh's triangles and vertex rings (`topology`, the same
/// vertices). A mesh's own surface borrows what its [`MeshContext`] already built.
pub struct Surface<'a> {
    positions_mm: Cow<'a, [Vec3]>,
    triangles: &'a [[u32; 3]],
    topology: &'a Topology,
    index: Index<'a>,
    /// Unit vertex normals, when the surface has them: smoother planes than its
    /// triangles' on a noisy scan.
    normals: Option<Cow<'a, [Vec3]>>,
}

/// A surface's nearest-vertex index: its mesh context's, or one of its own.
enum Index<'a> {
    Shared(&'a VertexIndex),
    Own(VertexIndex),
}

impl<'a> Surface<'a> {
    /// The surface of `context`'s mesh, on the context's positions and index.
    pub fn of(context: &'a MeshContext) -> Surface<'a> {
        Surface {
            positions_mm: Cow::Borrowed(&context.topology().positions_mm),
            triangles: &context.mesh().triangles,
            topology: context.topology(),
            index: Index::Shared(context.index()),
            normals: vertex_normals(context, &context.mesh().normals).map(Cow::Borrowed),
        }
    }

    /// `context`'s mesh triangles over other positions (moved or mirrored vertices),
    /// indexed anew.
    pub fn moved(context: &'a MeshContext, positions_mm: Vec<Vec3>) -> Surface<'a> {
        Surface {
            index: Index::Own(VertexIndex::new(&positions_mm)),
            positions_mm: Cow::Owned(positions_mm),
            triangles: &context.mesh().triangles,
            topology: context.topology(),
            normals: None,
        }
    }

    /// `context`'s mesh triangles over `positions_mm` (an edit's) with its unit vertex
    /// `normals`, indexed anew unless the positions are the context's own.
    pub fn of_positions(
        context: &'a MeshContext,
        positions_mm: &'a [Vec3],
        normals: &'a [Vec3],
    ) -> Surface<'a> {
        let index = if std::ptr::eq(positions_mm, context.topology().positions_mm.as_slice()) {
            Index::Shared(context.index())
        } else {
            Index::Own(VertexIndex::new(positions_mm))
        };
        Surface {
            index,
            positions_mm: Cow::Borrowed(positions_mm),
            triangles: &context.mesh().triangles,
            topology: context.topology(),
            normals: vertex_normals(context, normals).map(Cow::Borrowed),
        }
    }

    fn index(&self) -> &VertexIndex {
        match &self.index {
            Index::Shared(index) => index,
            Index::Own(index) => index,
        }
    }

    /// The point of the surface closest to `p`, searched on the triangles around the
    /// nearest vertex and around its ring's vertices, with the triangle it lies on.
    pub fn closest(&self, p: Vec3) -> Option<(Vec3, u32)> {
        let (v, _) = self.index().nearest(p)?;
        Some(self.closest_around(p, v))
    }

    /// [`closest`](Self::closest) for a point `p` near the surface point on triangle
    /// `hint` (a step of an iteration): the nearest vertex is walked to from that
    /// triangle's corners over the mesh's edges instead of looked up in the index.
    pub fn closest_near(&self, p: Vec3, hint: u32) -> (Vec3, u32) {
        self.closest_around(p, self.walk_to_nearest(p, hint))
    }

    /// The vertex nearest `p` reached by walking from triangle `hint`'s nearest corner
    /// to ever nearer neighbours: on a surface and a short way from `hint`, the vertex
    /// the index would give, at a few distance tests instead of a tree search.
    fn walk_to_nearest(&self, p: Vec3, hint: u32) -> usize {
        let distance = |v: u32| self.positions_mm[v as usize].distance_squared(p);
        let corners = self.triangles[hint as usize];
        let mut v = corners[0];
        for &c in &corners[1..] {
            if distance(c) < distance(v) {
                v = c;
            }
        }
        let mut d = distance(v);
        // Bounded: a walk far across the surface means the hint was not near after all.
        for _ in 0..64 {
            let Some((u, du)) = self
                .topology
                .neighbours(v as usize)
                .iter()
                .map(|&u| (u, distance(u)))
                .min_by(|a, b| a.1.total_cmp(&b.1))
            else {
                break;
            };
            if du >= d {
                break;
            }
            (v, d) = (u, du);
        }
        v as usize
    }

    /// The point closest to `p` on the triangles around vertex `v` and its ring.
    fn closest_around(&self, p: Vec3, v: usize) -> (Vec3, u32) {
        let mut best: Option<(Vec3, u32, f32)> = None;
        let ring = std::iter::once(v as u32).chain(self.topology.neighbours(v).iter().copied());
        for (k, u) in ring.enumerate() {
            for &t in self.topology.triangles_around(u as usize) {
                let corners = self.triangles[t as usize];
                // A neighbour's triangles that hold `v` were tested in `v`'s fan.
                if k > 0 && corners.contains(&(v as u32)) {
                    continue;
                }
                let [a, b, c] = corners.map(|k| self.positions_mm[k as usize]);
                // The distance to the triangle's plane bounds the distance to it from
                // below: a triangle whose plane is farther than the best is skipped.
                if let Some((_, _, bd)) = best {
                    let n = (b - a).cross(c - a);
                    let h = (p - a).dot(n);
                    if h * h >= bd * n.length_squared() {
                        continue;
                    }
                }
                let q = closest_on_triangle(p, a, b, c);
                let d = (q - p).length_squared();
                if best.is_none_or(|(_, _, bd)| d < bd) {
                    best = Some((q, t, d));
                }
            }
        }
        // Every vertex of a mesh's topology lies on a triangle.
        best.map_or((self.positions_mm[v], 0), |(q, t, _)| (q, t))
    }

    /// Where the line `origin + t · direction` crosses the surface near `near`: the
    /// crossing closest to `near` among the triangles within two rings of the vertex
    /// nearest it, as `t`; `None` when the line crosses none of them.
    pub fn cross_line(&self, origin: Vec3, direction: Vec3, near: Vec3) -> Option<f32> {
        let (v, _) = self.index().nearest(near)?;
        self.cross_line_around(origin, direction, near, v)
    }

    /// [`cross_line`](Self::cross_line) near a point close to triangle `hint`'s, its
    /// nearest vertex walked to as [`closest_near`](Self::closest_near) does.
    pub fn cross_line_near(
        &self,
        origin: Vec3,
        direction: Vec3,
        near: Vec3,
        hint: u32,
    ) -> Option<f32> {
        let v = self.walk_to_nearest(near, hint);
        self.cross_line_around(origin, direction, near, v)
    }

    /// The crossing of the line nearest `near` among the triangles within two rings of
    /// vertex `v`.
    fn cross_line_around(
        &self,
        origin: Vec3,
        direction: Vec3,
        near: Vec3,
        v: usize,
    ) -> Option<f32> {
        // The vertices within two rings of `v` (on the stack for the usual valences);
        // each triangle around them is tested once, at its lowest corner among them.
        let mut ring: smallvec::SmallVec<[u32; 64]> = smallvec::SmallVec::new();
        ring.push(v as u32);
        for &u in self.topology.neighbours(v) {
            ring.push(u);
            ring.extend_from_slice(self.topology.neighbours(u as usize));
        }
        ring.sort_unstable();
        ring.dedup();
        let in_ring = |c: u32| ring.binary_search(&c).is_ok();
        let triangles = ring.iter().flat_map(|&u| {
            self.topology
                .triangles_around(u as usize)
                .iter()
                .copied()
                .filter(move |&t| {
                    self.triangles[t as usize]
                        .iter()
                        .all(|&c| c >= u || !in_ring(c))
                })
        });
        let mut best: Option<(f32, f32)> = None;
        for t in triangles {
            let [a, b, c] = self.triangles[t as usize].map(|k| self.positions_mm[k as usize]);
            let Some(s) = line_crosses_triangle(origin, direction, a, b, c) else {
                continue;
            };
            let off = (origin + direction * s).distance_squared(near);
            if best.is_none_or(|(_, o)| off < o) {
                best = Some((s, off));
            }
        }
        best.map(|(s, _)| s)
    }

    /// The unit normal of triangle `t`.
    pub fn normal(&self, t: u32) -> Vec3 {
        let [a, b, c] = self.triangles[t as usize].map(|k| self.positions_mm[k as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    }

    /// The surface's unit normal at `q`, a point of triangle `t`: its vertex normals
    /// interpolated where it has them (on the triangle's side), else the triangle's.
    pub fn normal_at(&self, q: Vec3, t: u32) -> Vec3 {
        let face = self.normal(t);
        let Some(normals) = &self.normals else {
            return face;
        };
        let corners = self.triangles[t as usize];
        let [a, b, c] = corners.map(|k| self.positions_mm[k as usize]);
        let w = barycentric(q, a, b, c);
        let n = corners
            .iter()
            .zip([w.x, w.y, w.z])
            .fold(Vec3::ZERO, |s, (&k, w)| s + normals[k as usize] * w)
            .normalize_or_zero();
        if n.dot(face) > 0.0 { n } else { face }
    }
}

/// Where the line `origin + t · direction` crosses triangle `abc` (edges included), as
/// `t` of either sign (Möller and Trumbore, *J. Graphics Tools* 2 (1997) 21–28).
fn line_crosses_triangle(origin: Vec3, direction: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Option<f32> {
    let (e1, e2) = (b - a, c - a);
    let p = direction.cross(e2);
    let det = e1.dot(p);
    if det.abs() < 1e-12 {
        return None;
    }
    let inv = 1.0 / det;
    let s = origin - a;
    let u = s.dot(p) * inv;
    let q = s.cross(e1);
    let v = direction.dot(q) * inv;
    const EDGE: f32 = 1e-5;
    if u < -EDGE || v < -EDGE || u + v > 1.0 + EDGE {
        return None;
    }
    Some(e2.dot(q) * inv)
}

/// `normals` if there is one per vertex of `context`'s mesh.
fn vertex_normals<'a>(context: &MeshContext, normals: &'a [Vec3]) -> Option<&'a [Vec3]> {
    (normals.len() == context.topology().len()).then_some(normals)
}

/// The barycentric weights of `q` in triangle `abc` (q on its plane).
pub(crate) fn barycentric(q: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (v0, v1, v2) = (b - a, c - a, q - a);
    let (d00, d01, d11) = (v0.dot(v0), v0.dot(v1), v1.dot(v1));
    let (d20, d21) = (v2.dot(v0), v2.dot(v1));
    let denom = d00 * d11 - d01 * d01;
    if denom.abs() < f32::MIN_POSITIVE {
        return Vec3::new(1.0, 0.0, 0.0);
    }
    let v = (d11 * d20 - d01 * d21) / denom;
    let w = (d00 * d21 - d01 * d20) / denom;
    Vec3::new(1.0 - v - w, v, w)
}

/// The point of triangle `abc` closest to `p` (C. Ericson, *Real-Time Collision
/// Detection*, 2005, §5.1.5).
pub fn closest_on_triangle(p: Vec3, a: Vec3, b: Vec3, c: Vec3) -> Vec3 {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// The rigid transform (rotation and translation) that maps `from` onto `to` with the
/// least squared error: Horn's closed form, the rotation the unit quaternion of the
/// largest eigenvalue of a symmetric 4×4 matrix (B. K. P. Horn, *J. Opt. Soc. Am. A* 4
/// (1987) 629–642). Hand-written: one 4×4 symmetric eigenproblem (Jacobi sweeps) does
/// not warrant a linear-algebra crate in the core.
pub fn rigid_fit(from: &[Vec3], to: &[Vec3]) -> Mat4 {
    let n = from.len().min(to.len());
    if n == 0 {
        return Mat4::IDENTITY;
    }
    let mean = |s: &[Vec3]| s[..n].iter().fold(Vec3::ZERO, |a, p| a + *p) / n as f32;
    let (cf, ct) = (mean(from), mean(to));
    // The cross-covariance, in f64 for large clouds.
    let mut m = [[0.0f64; 3]; 3];
    for (p, q) in from[..n].iter().zip(&to[..n]) {
        let (a, b) = (*p - cf, *q - ct);
        for (i, ai) in [a.x, a.y, a.z].into_iter().enumerate() {
            for (j, bj) in [b.x, b.y, b.z].into_iter().enumerate() {
                m[i][j] += f64::from(ai) * f64::from(bj);
            }
        }
    }
    let [[sxx, sxy, sxz], [syx, syy, syz], [szx, szy, szz]] = m;
    let k = [
        [sxx + syy + szz, syz - szy, szx - sxz, sxy - syx],
        [syz - szy, sxx - syy - szz, sxy + syx, szx + sxz],
        [szx - sxz, sxy + syx, -sxx + syy - szz, syz + szy],
        [sxy - syx, szx + sxz, syz + szy, -sxx - syy + szz],
    ];
    let q = largest_eigenvector(k);
    let rotation = Quat::from_xyzw(q[1] as f32, q[2] as f32, q[3] as f32, q[0] as f32).normalize();
    let r = Mat3::from_quat(rotation);
    Mat4::from_translation(ct - r * cf) * Mat4::from_mat3(r)
}

/// The eigenvector of the largest eigenvalue of a symmetric 4×4 matrix, by cyclic
/// Jacobi rotations.
fn largest_eigenvector(mut a: [[f64; 4]; 4]) -> [f64; 4] {
    let mut v = [[0.0f64; 4]; 4];
    for (i, row) in v.iter_mut().enumerate() {
        row[i] = 1.0;
    }
    for _ in 0..50 {
        let off: f64 = (0..4)
            .flat_map(|i| (0..4).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i][j] * a[i][j])
            .sum();
        if off < 1e-22 {
            break;
        }
        for p in 0..4 {
            for q in p + 1..4 {
                if a[p][q].abs() < 1e-30 {
                    continue;
                }
                let theta = (a[q][q] - a[p][p]) / (2.0 * a[p][q]);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let (c, s) = (1.0 / (t * t + 1.0).sqrt(), t / (t * t + 1.0).sqrt());
                for k in 0..4 {
                    let (akp, akq) = (a[k][p], a[k][q]);
                    a[k][p] = c * akp - s * akq;
                    a[k][q] = s * akp + c * akq;
                }
                for k in 0..4 {
                    let (apk, aqk) = (a[p][k], a[q][k]);
                    a[p][k] = c * apk - s * aqk;
                    a[q][k] = s * apk + c * aqk;
                }
                for row in v.iter_mut() {
                    let (vkp, vkq) = (row[p], row[q]);
                    row[p] = c * vkp - s * vkq;
                    row[q] = s * vkp + c * vkq;
                }
            }
        }
    }
    let best = (0..4)
        .max_by(|&i, &j| a[i][i].total_cmp(&a[j][j]))
        .unwrap_or(0);
    [v[0][best], v[1][best], v[2][best], v[3][best]]
}

/// How an ICP run ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IcpResult {
    /// The transform found, applied to the moving points.
    pub transform: Mat4,
    /// RMS distance of the kept pairs at the end, mm.
    pub rms_mm: f32,
    /// Iterations run.
    pub iterations: u32,
    /// The last step moved the points by less than the tolerance.
    pub converged: bool,
}

/// The similarity transform (rotation, translation and, with `with_scale`, one uniform
/// scale) that maps `from` onto `to` with the least squared error, and its scale:
/// Horn's rotation, the scale of Umeyama (*IEEE PAMI* 13 (1991) 376–380).
pub fn similarity_fit(from: &[Vec3], to: &[Vec3], with_scale: bool) -> (Mat4, f32) {
    let n = from.len().min(to.len());
    let rigid = rigid_fit(from, to);
    if !with_scale || n == 0 {
        return (rigid, 1.0);
    }
    let mean = |s: &[Vec3]| s[..n].iter().fold(Vec3::ZERO, |a, p| a + *p) / n as f32;
    let (cf, ct) = (mean(from), mean(to));
    let r = Mat3::from_mat4(rigid);
    let (mut num, mut den) = (0.0f64, 0.0f64);
    for (p, q) in from[..n].iter().zip(&to[..n]) {
        let a = *p - cf;
        num += f64::from((*q - ct).dot(r * a));
        den += f64::from(a.length_squared());
    }
    let scale = if den > 0.0 { (num / den) as f32 } else { 1.0 };
    if !(scale.is_finite() && scale > 0.0) {
        return (rigid, 1.0);
    }
    let transform =
        Mat4::from_translation(ct) * Mat4::from_mat3(r * scale) * Mat4::from_translation(-cf);
    (transform, scale)
}

/// Trimmed point-to-plane ICP (Chen and Medioni, *Image Vis. Comput.* 10 (1992)
/// 145–155): moves `points`, starting from `initial`, onto `target`, each iteration
/// pairing every point with its closest surface point and the surface's tangent plane
/// there, dropping pairs whose closest point lies over 1 mm from the plane's foot (off
/// an open scan's edge) and outliers beyond three robust standard deviations, and
/// solving the linearised 6×6 least squares for a small rotation and a translation.
/// It converges in far fewer iterations than point-to-point on smooth surfaces, since
/// points may slide along the surface. Converged when a step moves no point by more
/// than 1 µm, or when steps of under 50 µm stop shrinking (not below 0.8 of the step
/// two before): the limit cycle of points switching between neighbouring triangles'
/// planes, far below a scan's noise; a slide along a weakly held direction still
/// shrinks and runs on. Stops there or after `max_iterations`.
pub fn icp_point_to_plane(
    points: &[Vec3],
    target: &Surface,
    initial: Mat4,
    max_iterations: u32,
) -> IcpResult {
    let mut transform = initial;
    let mut result = IcpResult {
        transform,
        rms_mm: f32::INFINITY,
        iterations: 0,
        converged: false,
    };
    // The largest moves of the last two steps, to tell a limit cycle from a slide.
    let mut moves = [f32::INFINITY; 2];
    for iteration in 1..=max_iterations {
        let mut pairs: Vec<(Vec3, Vec3, Vec3, f32)> = points
            .par_iter()
            .filter_map(|p| {
                let p = transform.transform_point3(*p);
                let (q, t) = target.closest(p)?;
                let n = target.normal_at(q, t);
                let along = (p - q).dot(n);
                // The closest point off the plane's foot: p is beyond the surface's edge.
                let off = ((p - q) - n * along).length();
                (off < 1.0 && n != Vec3::ZERO).then_some((p, q, n, along * along))
            })
            .collect();
        if pairs.len() < 6 {
            break;
        }
        // Outliers (surface that changed, or has no counterpart) beyond three robust
        // standard deviations (1.4826 × the median absolute residual) are dropped: a
        // fixed share would also trim the tails of plain noise, and bias the fit.
        let mut squared: Vec<f32> = pairs.iter().map(|(.., d)| *d).collect();
        let middle = squared.len() / 2;
        let median = *squared.select_nth_unstable_by(middle, f32::total_cmp).1;
        let limit = 9.0 * 1.4826f32.powi(2) * median;
        pairs.retain(|(.., d)| *d <= limit.max(1e-12));
        if pairs.len() < 6 {
            break;
        }
        let rms = (pairs.iter().map(|(.., d)| f64::from(*d)).sum::<f64>() / pairs.len() as f64)
            .sqrt() as f32;
        let Some(step) = point_to_plane_step(&pairs) else {
            break;
        };
        transform = step * transform;
        let largest_move = pairs
            .iter()
            .map(|(p, ..)| (step.transform_point3(*p) - *p).length())
            .fold(0.0f32, f32::max);
        result = IcpResult {
            transform,
            rms_mm: rms,
            iterations: iteration,
            converged: largest_move < 1e-3
                || (largest_move < 0.05 && largest_move > 0.8 * moves[0]),
        };
        if result.converged {
            break;
        }
        moves = [moves[1], largest_move];
    }
    result
}

/// One point-to-plane step: the rotation `ω` (about the pairs' centroid) and the
/// translation `t` that minimise Σ ((p + ω × p + t − q) · n)², by the normal equations
/// in f64; `None` when they are singular (the pairs do not pin the transform down).
fn point_to_plane_step(pairs: &[(Vec3, Vec3, Vec3, f32)]) -> Option<Mat4> {
    let centre = pairs.iter().fold(Vec3::ZERO, |a, (p, ..)| a + *p) / pairs.len() as f32;
    let mut ata = [[0.0f64; 6]; 6];
    let mut atb = [0.0f64; 6];
    for (p, q, n, _) in pairs {
        let c = (*p - centre).cross(*n);
        let row = [c.x, c.y, c.z, n.x, n.y, n.z].map(f64::from);
        let r = f64::from((*p - *q).dot(*n));
        for i in 0..6 {
            for j in 0..6 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] -= row[i] * r;
        }
    }
    let x = solve6(ata, atb)?;
    let omega = Vec3::new(x[0] as f32, x[1] as f32, x[2] as f32);
    let t = Vec3::new(x[3] as f32, x[4] as f32, x[5] as f32);
    let angle = omega.length();
    let rotation = if angle > 0.0 {
        Mat4::from_axis_angle(omega / angle, angle)
    } else {
        Mat4::IDENTITY
    };
    Some(Mat4::from_translation(centre + t) * rotation * Mat4::from_translation(-centre))
}

/// Solves the 6×6 system `a x = b` by Gaussian elimination with partial pivoting;
/// `None` when `a` is (near) singular. Hand-written: one small dense solve does not
/// warrant a linear-algebra crate in the core.
fn solve6(mut a: [[f64; 6]; 6], mut b: [f64; 6]) -> Option<[f64; 6]> {
    let scale = (0..6).map(|i| a[i][i].abs()).fold(0.0f64, f64::max);
    if scale <= 0.0 {
        return None;
    }
    for col in 0..6 {
        let pivot = (col..6).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs()))?;
        if a[pivot][col].abs() < scale * 1e-12 {
            return None;
        }
        a.swap(col, pivot);
        b.swap(col, pivot);
        for row in col + 1..6 {
            let f = a[row][col] / a[col][col];
            for k in col..6 {
                a[row][k] -= f * a[col][k];
            }
            b[row] -= f * b[col];
        }
    }
    let mut x = [0.0f64; 6];
    for row in (0..6).rev() {
        let s: f64 = (row + 1..6).map(|k| a[row][k] * x[k]).sum();
        x[row] = (b[row] - s) / a[row][row];
    }
    Some(x)
}
