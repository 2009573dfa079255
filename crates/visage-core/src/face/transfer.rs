//! What a fit carries over to the scan: each scan vertex's region (the template's
//! labels where the fitted template lies nearest, voted by barycentric weight and
//! smoothed over the scan's rings so borders follow the scan, not the template's
//! triangles), the symmetry plane (fitted to the mirrored correspondences: each
//! template vertex and its mirror partner as they lie on the scan), the face's axes,
//! and the template's landmarks where they lie on the scan.

use glam::Vec3;
use rayon::prelude::*;

use super::fit::FaceFit;
use super::template::Template;
use crate::anthropometry::LandmarkId;
use crate::regions::{Labels, MeshContext, SymmetryPlane, VertexIndex};
use crate::registration::{Surface, barycentric, closest_on_triangle};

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
            fit.on_scan[m].is_some().then(|| (fit.fitted_mm[v], fit.fitted_mm[m]))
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

/// The face's axes: lateral from `plane`, up as the fit turned the template's, made
/// square to it.
pub fn face_axes(fit: &FaceFit, plane: &SymmetryPlane) -> FaceAxes {
    let lateral = plane.normal;
    let up = fit
        .start
        .turn(Vec3::Y)
        .reject_from(lateral)
        .normalize_or(Vec3::Y);
    FaceAxes {
        lateral,
        up,
        forward: lateral.cross(up),
    }
}

/// How far from the fitted template a scan vertex may be and still take its region,
/// mm (beyond: shoulders, hair, what the template does not cover).
const LABEL_REACH_MM: f32 = 12.0;

/// The region of every vertex of `context`'s mesh from `fit`.
pub fn scan_labels(fit: &FaceFit, context: &MeshContext) -> Labels {
    let template = Template::get();
    let (tp, tt) = (&fit.fitted_mm, template.triangles());
    let index = VertexIndex::new(tp);
    let topology = template.context().topology();
    let labels = template.labels();
    let scan = &context.topology().positions_mm;
    // Votes per region: the barycentric weights of the nearest fitted triangle among the
    // nearest template vertex's.
    let mut votes: Vec<[f32; 8]> = scan
        .par_iter()
        .map(|&p| {
            let mut vote = [0.0f32; 8];
            let Some((v, d)) = index.nearest(p) else {
                return vote;
            };
            if d > LABEL_REACH_MM * fit.start.scale + 8.0 {
                vote[0] = 1.0;
                return vote;
            }
            let best = topology
                .triangles_around(v)
                .iter()
                .map(|&t| {
                    let [a, b, c] = tt[t as usize].map(|k| tp[k as usize]);
                    let q = closest_on_triangle(p, a, b, c);
                    (q.distance_squared(p), t, q)
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let Some((d2, t, q)) = best else {
                return vote;
            };
            if d2.sqrt() > LABEL_REACH_MM * fit.start.scale {
                vote[0] = 1.0;
                return vote;
            }
            let corners = tt[t as usize];
            let [a, b, c] = corners.map(|k| tp[k as usize]);
            let w = barycentric(q, a, b, c);
            for (k, weight) in corners.iter().zip([w.x, w.y, w.z]) {
                vote[labels.get(*k as usize).id() as usize] += weight.max(0.0);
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
    let ids = votes
        .iter()
        .map(|vote| {
            (0..8u8)
                .max_by(|&a, &b| vote[a as usize].total_cmp(&vote[b as usize]).then(b.cmp(&a)))
                .unwrap_or(0)
        })
        .collect();
    Labels::new(ids, scan.len()).unwrap_or_else(|_| Labels::outside(scan.len()))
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
            let corners_fitted = template.triangles()[l.at.triangle as usize];
            let on_surface = corners_fitted
                .iter()
                .all(|&k| fit.residual_mm[k as usize] < 3.0 * fit.start.scale)
                && q.distance(p) < 3.0;
            Some(Transferred {
                id: l.id,
                position_mm: q,
                vertex,
                on_surface,
            })
        })
        .collect()
}
