//! What a fit carries over to the scan: each scan vertex's region (the template's
//! labels where the fitted template lies nearest, voted by barycentric weight and
//! smoothed over the scan's rings so borders follow the scan, not the template's
//! triangles), the symmetry plane (fitted to the mirrored correspondences: each
//! template vertex and its mirror partner as they lie on the scan), the face's axes,
//! and the template's landmarks where they lie on the scan.

use std::collections::BTreeSet;

use glam::Vec3;
use rayon::prelude::*;

use super::fit::FaceFit;
use super::template::Template;
use crate::anthropometry::LandmarkId;
use crate::regions::{Labels, MeshContext, Region, SymmetryPlane, Topology, VertexIndex};
use crate::registration::{Surface, barycentric, closest_on_triangle};
use visage_mesh::Mesh;

/// The face's axes on the scan (unit vectors, the scan's axes): the symmetry plane's
/// normal to the face's left, up and forward.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceAxes {
    /// To the face's left (the plane's normal).
    pub lateral: Vec3,
    /// Up.
    pub up: Vec3,
    /// Forward, toward the viewer.
    pub forward: Vec3,
}

/// The symmetry plane of the fitted face (mm): through the midpoints of each template
/// vertex and its mirror partner as they lie on the scan, its normal along their
/// differences; pairs that disagree with the first fit (over 3 robust deviations) are
/// dropped and it is fitted again.
pub fn fitted_plane(fit: &FaceFit) -> SymmetryPlane {
    let template = Template::get();
    let t = template.positions_mm();
    let mut pairs: Vec<(Vec3, Vec3)> = template
        .face_vertices()
        .iter()
        .map(|&v| v as usize)
        .filter(|&v| t[v].x > 2.0 && fit.on_scan[v].is_some())
        .filter_map(|v| {
            let m = template.mirror(v);
            fit.on_scan[m]
                .is_some()
                .then(|| (fit.fitted_mm[v], fit.fitted_mm[m]))
        })
        .collect();
    let mut plane = plane_of(&pairs).unwrap_or_else(|| {
        // No pairs on the scan: the rigid start's plane.
        let normal = fit.start.turn(Vec3::X);
        SymmetryPlane {
            normal,
            offset: normal.dot(fit.start.translation),
        }
    });
    for _ in 0..2 {
        let residual = |(a, b): &(Vec3, Vec3)| plane.distance((*a + *b) * 0.5).abs();
        let mut r: Vec<f32> = pairs.iter().map(residual).collect();
        if r.len() < 8 {
            break;
        }
        let mid = r.len() / 2;
        let median = *r.select_nth_unstable_by(mid, f32::total_cmp).1;
        let limit = 3.0 * 1.4826 * median + 0.5;
        pairs.retain(|pair| residual(pair) <= limit);
        if let Some(p) = plane_of(&pairs) {
            plane = p;
        }
    }
    plane
}

fn plane_of(pairs: &[(Vec3, Vec3)]) -> Option<SymmetryPlane> {
    if pairs.len() < 8 {
        return None;
    }
    let normal = pairs
        .iter()
        .fold(Vec3::ZERO, |s, (a, b)| s + (*a - *b))
        .try_normalize()?;
    let offset = pairs
        .iter()
        .map(|(a, b)| normal.dot((*a + *b) * 0.5))
        .sum::<f32>()
        / pairs.len() as f32;
    Some(SymmetryPlane { normal, offset })
}

/// The face's axes: lateral from `plane`, up as the fitted template's face turned the
/// template's (the rotation that best maps its face vertices onto where the fit put
/// them; the rigid start's where too few lie on the scan), made square to it.
pub fn face_axes(fit: &FaceFit, plane: &SymmetryPlane) -> FaceAxes {
    let lateral = plane.normal;
    let template = Template::get();
    let t = template.positions_mm();
    let (from, to): (Vec<Vec3>, Vec<Vec3>) = template
        .face_vertices()
        .iter()
        .map(|&v| v as usize)
        .filter(|&v| fit.on_scan[v].is_some())
        .map(|v| (t[v], fit.fitted_mm[v]))
        .unzip();
    let turned_up = if from.len() >= 12 {
        crate::registration::rigid_fit(&from, &to).transform_vector3(Vec3::Y)
    } else {
        fit.start.turn(Vec3::Y)
    };
    let up = turned_up.reject_from(lateral).normalize_or(Vec3::Y);
    FaceAxes {
        lateral,
        up,
        forward: lateral.cross(up),
    }
}

/// How far from the fitted template a scan vertex may be and still take its region,
/// mm (beyond: shoulders, hair, what the template does not cover).
const LABEL_REACH_MM: f32 = 12.0;

/// The region of every vertex of `context`'s mesh from `fit`, symmetric about `plane`:
/// each vertex's votes are averaged with its mirror partner's (the vertex nearest its
/// image, within 3 mm), as the regions are clinical zones defined alike on both sides;
/// then the left and right areas of each region are evened out where the scan itself
/// is not quite symmetric, and the forehead ends at the hairline.
pub fn scan_labels(fit: &FaceFit, context: &MeshContext, plane: &SymmetryPlane) -> Labels {
    let template = Template::get();
    let (tp, tt) = (&fit.fitted_mm, template.triangles());
    let index = VertexIndex::new(tp);
    let topology = template.context().topology();
    let labels = template.labels();
    let scan = &context.topology().positions_mm;
    // Votes per region at a point: the barycentric weights of the nearest fitted
    // triangle among the nearest template vertex's, and whether the point is within the
    // reach (beyond it, all for Outside).
    let vote_at = |p: Vec3| -> Option<([f32; 8], bool)> {
        let mut vote = [0.0f32; 8];
        let (v, d) = index.nearest(p)?;
        if d > LABEL_REACH_MM * fit.start.scale + 8.0 {
            vote[0] = 1.0;
            return Some((vote, false));
        }
        let (d2, t, q) = topology
            .triangles_around(v)
            .iter()
            .map(|&t| {
                let [a, b, c] = tt[t as usize].map(|k| tp[k as usize]);
                let q = closest_on_triangle(p, a, b, c);
                (q.distance_squared(p), t, q)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))?;
        if d2.sqrt() > LABEL_REACH_MM * fit.start.scale {
            vote[0] = 1.0;
            return Some((vote, false));
        }
        let corners = tt[t as usize];
        let [a, b, c] = corners.map(|k| tp[k as usize]);
        let w = barycentric(q, a, b, c);
        for (k, weight) in corners.iter().zip([w.x, w.y, w.z]) {
            vote[labels.get(*k as usize).id() as usize] += weight.max(0.0);
        }
        Some((vote, true))
    };
    // Each vertex's votes and its mirror image's, where the image is within the fitted
    // template's reach too. The image is voted on the fitted template, not at the scan
    // vertex nearest it: that needs no nearest-vertex search of a dense scan per vertex,
    // and where the scan lacks the other side (a one-sided scan, a hole) the template's
    // vote there still keeps the regions symmetric.
    let mut votes: Vec<[f32; 8]> = scan
        .par_iter()
        .map(|&p| {
            let mut vote = vote_at(p).map_or([0.0; 8], |(vote, _)| vote);
            if let Some((image, true)) = vote_at(plane.mirror(p)) {
                for (s, x) in vote.iter_mut().zip(image) {
                    *s += x;
                }
            }
            vote
        })
        .collect();
    // Two passes of ring averaging: the borders follow the scan's own surface.
    let rings = context.topology();
    for _ in 0..2 {
        votes = (0..votes.len())
            .into_par_iter()
            .map(|v| {
                let mut sum = votes[v];
                for &u in rings.neighbours(v) {
                    for (s, x) in sum.iter_mut().zip(votes[u as usize]) {
                        *s += x;
                    }
                }
                sum
            })
            .collect();
    }
    // The forehead ends at the hairline, at most 62 mm above the glabella (a bald
    // head's scalp is not forehead however far the template's forehead stretched).
    let axes = face_axes(fit, plane);
    let glabella = LandmarkId::from_label("g")
        .and_then(|id| template.landmark(id))
        .map(|l| axes.up.dot(l.on(tp, tt)));
    let hairline = glabella.map_or(f32::INFINITY, |g| g + 62.0 * fit.start.scale);
    let ids = votes
        .iter()
        .zip(scan)
        .map(|(vote, p)| {
            let id = (0..8u8)
                .max_by(|&a, &b| {
                    vote[a as usize]
                        .total_cmp(&vote[b as usize])
                        .then(b.cmp(&a))
                })
                .unwrap_or(0);
            if id == Region::Forehead.id() && axes.up.dot(*p) > hairline {
                Region::Outside.id()
            } else {
                id
            }
        })
        .collect();
    let mut labels = Labels::new(ids, scan.len()).unwrap_or_else(|_| Labels::outside(scan.len()));
    balance(context.mesh(), context.topology(), plane, &mut labels);
    labels
}

/// A landmark where the fit puts it on the scan: its position (mm), the scan vertex
/// nearest it, and whether the scan shows it (the fitted template lies on the scan
/// there).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transferred {
    /// Which.
    pub id: LandmarkId,
    /// Where, mm, on the scan's surface.
    pub position_mm: Vec3,
    /// The scan vertex nearest it.
    pub vertex: u32,
    /// Whether the scan's surface is there (not a hole, not beyond its edge).
    pub on_surface: bool,
}

/// The template's landmarks on the scan.
pub fn transferred_landmarks(fit: &FaceFit, context: &MeshContext) -> Vec<Transferred> {
    let template = Template::get();
    let scan = Surface::of(context);
    let triangles = &context.mesh().triangles;
    template
        .landmarks()
        .iter()
        .filter_map(|l| {
            let p = l.at.on(&fit.fitted_mm, template.triangles());
            let Some((q, t)) = scan.closest(p) else {
                // The nearest vertex has no triangle: the scan has loose points there.
                let (v, _) = context.index().nearest(p)?;
                return Some(Transferred {
                    id: l.id,
                    position_mm: p,
                    vertex: v as u32,
                    on_surface: false,
                });
            };
            let corners = triangles[t as usize];
            let vertex = corners
                .iter()
                .copied()
                .min_by(|a, b| {
                    let pa = context.topology().positions_mm[*a as usize];
                    let pb = context.topology().positions_mm[*b as usize];
                    pa.distance_squared(q).total_cmp(&pb.distance_squared(q))
                })
                .unwrap_or(corners[0]);
            // The fitted template lies on the scan there (not over a hole or beyond the
            // scan's edge).
            let on_surface = q.distance(p) < 2.0 * fit.start.scale;
            Some(Transferred {
                id: l.id,
                position_mm: q,
                vertex,
                on_surface,
            })
        })
        .collect()
}

/// Evens out the left and right areas of each face region where the mesh itself is
/// not quite symmetric (a scan), by moving boundary vertices between neighbouring
/// regions, one at a time, while that lowers the sum of squared relative imbalances.
/// Only vertices on a region boundary can move, so only they are tried, in vertex order.
pub(crate) fn balance(
    mesh: &Mesh,
    topology: &Topology,
    plane: &SymmetryPlane,
    labels: &mut Labels,
) {
    let n = labels.len();
    let p = &topology.positions_mm;
    let tri_area: Vec<f64> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let [a, b, c] = t.map(|v| p[v as usize]);
            f64::from(0.5 * (b - a).cross(c - a).length())
        })
        .collect();
    let tri_side: Vec<usize> = mesh
        .triangles
        .par_iter()
        .map(|t| {
            let c = t.iter().fold(Vec3::ZERO, |s, &v| s + p[v as usize]) / 3.0;
            usize::from(plane.distance(c) < 0.0)
        })
        .collect();
    let mut areas = [[0.0f64; 2]; 8];
    for (ti, t) in mesh.triangles.iter().enumerate() {
        areas[labels.triangle(*t).id() as usize][tri_side[ti]] += tri_area[ti];
    }
    let cost_of = |a: &[[f64; 2]; 8], r: usize| {
        let [l, rt] = a[r];
        if r == 0 || l + rt <= 0.0 {
            0.0
        } else {
            ((l - rt) / (0.5 * (l + rt))).powi(2)
        }
    };
    let side_of = |v: usize| {
        let d = plane.distance(p[v]);
        (d.abs() > 1.0).then_some(usize::from(d < 0.0))
    };
    let on_boundary = |labels: &Labels, v: usize| {
        let own = labels.get(v);
        topology
            .neighbours(v)
            .iter()
            .any(|&m| labels.get(m as usize) != own)
    };
    let mut boundary: BTreeSet<usize> = (0..n)
        .into_par_iter()
        .filter(|&v| on_boundary(labels, v))
        .collect::<Vec<usize>>()
        .into_iter()
        .collect();
    for _ in 0..300 {
        let worst = (1..8usize)
            .max_by(|&a, &b| cost_of(&areas, a).total_cmp(&cost_of(&areas, b)))
            .unwrap_or(1);
        if cost_of(&areas, worst) <= 0.02f64.powi(2) {
            break;
        }
        let [l, r] = areas[worst];
        let big = usize::from(r > l);
        // Candidates: shrink `worst` on its larger side, or grow it on the smaller. Tried
        // in parallel; the cheapest wins, the first (by vertex, then target) of equals.
        let here: f64 = (1..8).map(|r| cost_of(&areas, r)).sum();
        let labels_now = &*labels;
        let best = boundary
            .par_iter()
            .filter_map(|&v| {
                let side = side_of(v)?;
                let own = labels_now.get(v);
                let targets: Vec<Region> = if own.id() as usize == worst && side == big {
                    topology
                        .neighbours(v)
                        .iter()
                        .map(|&m| labels_now.get(m as usize))
                        .filter(|&q| q != own && q != Region::Outside)
                        .collect()
                } else if own.id() as usize != worst && own != Region::Outside && side != big {
                    let grows = topology
                        .neighbours(v)
                        .iter()
                        .any(|&m| labels_now.get(m as usize).id() as usize == worst);
                    if grows {
                        Region::from_id(worst as u8).into_iter().collect()
                    } else {
                        Vec::new()
                    }
                } else {
                    Vec::new()
                };
                targets
                    .into_iter()
                    .enumerate()
                    .filter_map(|(k, to)| {
                        let mut trial = areas;
                        for &ti in topology.triangles_around(v) {
                            let t = mesh.triangles[ti as usize];
                            let old = labels_now.triangle(t).id() as usize;
                            let new = labels_now.triangle_with(t, v as u32, to).id() as usize;
                            trial[old][tri_side[ti as usize]] -= tri_area[ti as usize];
                            trial[new][tri_side[ti as usize]] += tri_area[ti as usize];
                        }
                        let cost: f64 = (1..8).map(|r| cost_of(&trial, r)).sum();
                        (cost < here).then_some((cost, v, k, to))
                    })
                    .min_by(|a, b| a.0.total_cmp(&b.0).then(a.2.cmp(&b.2)))
            })
            .min_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)))
            .map(|(cost, v, _, to)| (cost, v, to));
        let Some((_, v, to)) = best else { break };
        let around = topology.triangles_around(v);
        let olds: Vec<usize> = around
            .iter()
            .map(|&ti| labels.triangle(mesh.triangles[ti as usize]).id() as usize)
            .collect();
        labels.set(v, to);
        for (k, &ti) in around.iter().enumerate() {
            let new = labels.triangle(mesh.triangles[ti as usize]).id() as usize;
            areas[olds[k]][tri_side[ti as usize]] -= tri_area[ti as usize];
            areas[new][tri_side[ti as usize]] += tri_area[ti as usize];
        }
        // The move can put `v` and its neighbours on a boundary or take them off one.
        for u in std::iter::once(v).chain(topology.neighbours(v).iter().map(|&m| m as usize)) {
            if on_boundary(labels, u) {
                boundary.insert(u);
            } else {
                boundary.remove(&u);
            }
        }
    }
}
