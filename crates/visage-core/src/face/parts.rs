//! The fit's second start: the template's parts (each eye, the nose, the upper lip, the
//! lower lip with the chin, the forehead, each cheek, each side of the jaw) aligned to
//! the scan one by one, each by its own similarity from the whole face's, then blended
//! into one smooth deformation. A face whose proportions differ from the template's
//! (eyes higher over the nose, a dropped jaw, a longer chin) is fitted by parts before
//! the non-rigid step, which only follows closest points and would slide instead.

use glam::Vec3;
use rayon::prelude::*;

use super::deform::{DeformError, Deformer};
use super::rigid::{ScanCloud, Similarity, icp};
use super::template::Template;
use crate::anthropometry::LandmarkId;
use crate::regions::Region;

/// A part of the template: its outer vertices, and the part it is a detail of (aligned
/// from that part's placement, after it).
struct Part {
    vertices: Vec<u32>,
    parent: Option<usize>,
}

/// The template's parts, from its regions split at the midline and the stomion, and
/// their details: each palpebral fissure and each mouth corner with what lies within
/// 9 mm (the features a closest-point fit slides past).
fn parts(template: &Template) -> Vec<Part> {
    let p = template.positions_mm();
    let landmark = |label: &str| {
        LandmarkId::from_label(label)
            .and_then(|id| template.landmark(id))
            .map(|l| l.on(p, template.triangles()))
    };
    let stomion_y = landmark("sto").map_or(0.0, |q| q.y);
    let side = |v: usize| p[v].x >= 0.0;
    let mut groups: Vec<Vec<u32>> = vec![Vec::new(); 10];
    for v in 0..template.len() {
        if template.is_inner(v) {
            continue;
        }
        let group = match template.labels().get(v) {
            Region::Eyes => usize::from(side(v)),
            Region::Nose => 2,
            Region::Lips if p[v].y > stomion_y => 3,
            Region::Lips | Region::Chin => 4,
            Region::Forehead => 5,
            Region::Cheeks => 6 + usize::from(side(v)),
            Region::JawTemples => 8 + usize::from(side(v)),
            Region::Outside => continue,
        };
        groups[group].push(v as u32);
    }
    let mut parts: Vec<Part> = groups
        .into_iter()
        .map(|vertices| Part {
            vertices,
            parent: None,
        })
        .collect();
    // Details: near a segment (a fissure from en to ex) or a point (a mouth corner).
    let near = |a: Vec3, b: Vec3, radius: f32| -> Vec<u32> {
        (0..template.len())
            .filter(|&v| !template.is_inner(v))
            .filter(|&v| {
                let ab = b - a;
                let t = ((p[v] - a).dot(ab) / ab.length_squared().max(1e-6)).clamp(0.0, 1.0);
                p[v].distance(a + ab * t) < radius
            })
            .map(|v| v as u32)
            .collect()
    };
    for (s, eye_part, mouth_part) in [("l", 1, 3), ("r", 0, 3)] {
        if let (Some(en), Some(ex)) = (landmark(&format!("en_{s}")), landmark(&format!("ex_{s}"))) {
            parts.push(Part {
                vertices: near(en, ex, 9.0),
                parent: Some(eye_part),
            });
        }
        if let Some(ch) = landmark(&format!("ch_{s}")) {
            parts.push(Part {
                vertices: near(ch, ch, 9.0),
                parent: Some(mouth_part),
            });
        }
    }
    parts.retain(|part| part.vertices.len() >= 12);
    parts
}

/// The mean of each point's squared distance to the scan (to the nearest scan point's
/// tangent plane, where its normal agrees within 60°), at most 4 mm: lower is better,
/// and a point over a hole costs the same wherever the part lies.
fn truncated_cost(points: &[Vec3], normals: &[Vec3], cloud: &ScanCloud, s: Similarity) -> f32 {
    const CAP_MM: f32 = 4.0;
    let sum: f32 = points
        .iter()
        .zip(normals)
        .map(|(p, n)| {
            let p = s.apply(*p);
            let Some((q, d)) = cloud.nearest(p) else {
                return CAP_MM * CAP_MM;
            };
            let nq = cloud.normals[q];
            if d > CAP_MM * 2.0 || s.turn(*n).dot(nq).abs() < 0.5 {
                return CAP_MM * CAP_MM;
            }
            (p - cloud.points[q]).dot(nq).powi(2).min(CAP_MM * CAP_MM)
        })
        .sum();
    sum / points.len().max(1) as f32
}

/// Each template vertex's position after its part's own alignment from `start`,
/// blended smoothly (the whole face's placement where a part did not improve).
pub(crate) fn align_parts(
    template: &Template,
    deformer: &Deformer,
    cloud: &ScanCloud,
    start: Similarity,
) -> Result<Vec<Vec3>, DeformError> {
    let p = template.positions_mm();
    let normals = &template.context().mesh().normals;
    let parts = parts(template);
    let align = |part: &Part, from: Similarity| {
        let points: Vec<Vec3> = part.vertices.iter().map(|&v| p[v as usize]).collect();
        let ns: Vec<Vec3> = part.vertices.iter().map(|&v| normals[v as usize]).collect();
        let scales = (from.scale * 0.8, from.scale * 1.25);
        // From where the part is and from 6 mm to each side of it in the face's plane
        // (the template's x and y, turned as the part lies): a feature that a
        // closest-point fit would slide past is found from one of them.
        let step = 6.0 * from.scale;
        let offsets = [
            Vec3::ZERO,
            Vec3::X * step,
            -Vec3::X * step,
            Vec3::Y * step,
            -Vec3::Y * step,
        ];
        let before = truncated_cost(&points, &ns, cloud, from);
        let best = offsets
            .iter()
            .map(|o| {
                let start = Similarity {
                    translation: from.translation + from.turn(*o),
                    ..from
                };
                let local = icp(&points, &ns, cloud, start, 20, (10.0, 3.0), scales);
                (truncated_cost(&points, &ns, cloud, local), local)
            })
            .min_by(|a, b| a.0.total_cmp(&b.0));
        if let (Some(truth), Some((after, local))) = (super::fit::DEBUG_TRUTH.get(), best) {
            let err = |s: Similarity| part.vertices.iter().map(|&v| s.apply(p[v as usize]).distance(truth[v as usize])).sum::<f32>() / part.vertices.len() as f32;
            let c = points.iter().fold(Vec3::ZERO, |a, q| a + *q) / points.len() as f32;
            eprintln!("part {:?} n {} parent {:?}: cost {before:.2} -> {after:.2}, true err {:.2} -> {:.2}", c.round(), points.len(), part.parent, err(from), err(local));
        }
        // A part that slid away from where it started or fits no better stays there.
        match best {
            Some((after, local)) if after < before => {
                let moved = points
                    .iter()
                    .map(|q| local.apply(*q).distance(from.apply(*q)))
                    .fold(0.0f32, f32::max);
                if moved < 30.0 * from.scale { local } else { from }
            }
            _ => from,
        }
    };
    // The parts first, then their details from where their parts ended.
    let mut aligned: Vec<Similarity> = parts
        .par_iter()
        .map(|part| match part.parent {
            None => align(part, start),
            Some(_) => start,
        })
        .collect();
    let details: Vec<Similarity> = parts
        .par_iter()
        .map(|part| match part.parent {
            Some(parent) => align(part, aligned[parent]),
            None => start,
        })
        .collect();
    for (k, part) in parts.iter().enumerate() {
        if part.parent.is_some() {
            aligned[k] = details[k];
        }
    }
    let mut part_of: Vec<Option<usize>> = vec![None; template.len()];
    for (k, part) in parts.iter().enumerate() {
        for &v in &part.vertices {
            part_of[v as usize] = Some(k);
        }
    }
    let rest: Vec<Vec3> = p.iter().map(|q| start.apply(*q)).collect();
    let targets: Vec<Option<(Vec3, f32)>> = (0..template.len())
        .map(|v| {
            if template.is_inner(v) {
                return None;
            }
            let s = part_of[v].map_or(start, |k| aligned[k]);
            Some((s.apply(p[v]), 1.0))
        })
        .collect();
    // Stiff enough to smooth the parts' seams, supple enough to keep each part's place.
    deformer.solve(30.0, &rest, &targets, &[])
}
