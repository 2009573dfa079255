//! Surface registration: the closest point on a mesh's triangles, the rigid transform
//! that best maps one point set onto another, and trimmed iterative closest points
//! (ICP) of points onto a surface. Asymmetry and scan-to-scan comparison build on it.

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
        let mut best: Option<(Vec3, u32, f32)> = None;
        let ring = std::iter::once(v as u32).chain(self.topology.neighbours(v).iter().copied());
        for u in ring {
            for &t in self.topology.triangles_around(u as usize) {
                let [a, b, c] = self.triangles[t as usize].map(|k| self.positions_mm[k as usize]);
                let q = closest_on_triangle(p, a, b, c);
                let d = (q - p).length_squared();
                if best.is_none_or(|(_, _, bd)| d < bd) {
                    best = Some((q, t, d));
                }
            }
        }
        best.map(|(q, t, _)| (q, t))
    }

    /// The unit normal of triangle `t`.
    pub fn normal(&self, t: u32) -> Vec3 {
        let [a, b, c] = self.triangles[t as usize].map(|k| self.positions_mm[k as usize]);
        (b - a).cross(c - a).normalize_or_zero()
    }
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

/// Trimmed ICP: moves `points` onto `target`, each iteration pairing every point with
/// its closest surface point, keeping the closest `keep` share of pairs, and taking the
/// best rigid transform of the kept pairs; stops when a step moves no point by more
/// than 1 µm, or after `max_iterations`.
pub fn icp(points: &[Vec3], target: &Surface, keep: f32, max_iterations: u32) -> IcpResult {
    let mut transform = Mat4::IDENTITY;
    let mut result = IcpResult {
        transform,
        rms_mm: f32::INFINITY,
        iterations: 0,
        converged: false,
    };
    for iteration in 1..=max_iterations {
        let moved: Vec<Vec3> = points
            .par_iter()
            .map(|p| transform.transform_point3(*p))
            .collect();
        let mut pairs: Vec<(Vec3, Vec3, f32)> = moved
            .par_iter()
            .filter_map(|p| {
                let (q, _) = target.closest(*p)?;
                Some((*p, q, (q - *p).length_squared()))
            })
            .collect();
        if pairs.len() < 3 {
            break;
        }
        pairs.sort_by(|a, b| a.2.total_cmp(&b.2));
        pairs.truncate(((pairs.len() as f32 * keep.clamp(0.05, 1.0)) as usize).max(3));
        let (from, to): (Vec<Vec3>, Vec<Vec3>) = pairs.iter().map(|(p, q, _)| (*p, *q)).unzip();
        let step = rigid_fit(&from, &to);
        let rms = (pairs.iter().map(|(_, _, d)| f64::from(*d)).sum::<f64>() / pairs.len() as f64)
            .sqrt() as f32;
        transform = step * transform;
        let largest_move = from
            .iter()
            .map(|p| (step.transform_point3(*p) - *p).length())
            .fold(0.0f32, f32::max);
        result = IcpResult {
            transform,
            rms_mm: rms,
            iterations: iteration,
            converged: largest_move < 1e-3,
        };
        if result.converged {
            break;
        }
    }
    result
}
