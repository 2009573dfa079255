//! The fit's second start: the template's parts (the eyes, the nose, the upper lip, the
//! lower lip with the chin, the forehead, the cheeks, the jaw and temples, and each
//! mouth corner) aligned to the scan one by one, each by its own similarity from the
//! whole face's, then blended into one smooth deformation. A face whose proportions
//! differ from the template's (eyes higher over the nose, a dropped jaw, a longer chin)
//! is fitted by parts before the non-rigid step, which only follows closest points and
//! would slide instead.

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
    /// The lower face, which the jaw moves.
    jaw: bool,
    /// A detail's partner on the other side.
    mirror: Option<usize>,
}

/// The template's parts, from its regions split at the midline and the stomion, and
/// their details: each mouth corner with what lies within 9 mm (a feature a
/// closest-point fit slides past).
fn parts(template: &Template) -> Vec<Part> {
    let p = template.positions_mm();
    let landmark = |label: &str| {
        LandmarkId::from_label(label)
            .and_then(|id| template.landmark(id))
            .map(|l| l.on(p, template.triangles()))
    };
    let stomion_y = landmark("sto").map_or(0.0, |q| q.y);
    let mut groups: Vec<Vec<u32>> = vec![Vec::new(); 7];
    for v in 0..template.len() {
        if template.is_inner(v) {
            continue;
        }
        // Paired regions move as one: a face is nearly symmetric, and a part aligned on
        // one side alone may slide where the other does not.
        let group = match template.labels().get(v) {
            Region::Eyes => 0,
            Region::Nose => 1,
            Region::Lips if p[v].y > stomion_y => 2,
            Region::Lips | Region::Chin => 3,
            Region::Forehead => 4,
            Region::Cheeks => 5,
            Region::JawTemples => 6,
            Region::Outside => continue,
        };
        groups[group].push(v as u32);
    }
    let mut parts: Vec<Part> = groups
        .into_iter()
        .enumerate()
        .map(|(k, vertices)| Part {
            vertices,
            parent: None,
            jaw: k == 3,
            mirror: None,
        })
        .collect();
    // Details: each mouth corner with what lies within 9 mm, aligned from the upper
    // lip's placement, left then right, marked as mirrors. (The palpebral fissures are
    // not details: aligned on their own, the lids slid onto the eyeball a scan shows
    // where the template has its socket, leaving the canthi 1–2 mm farther off than
    // the eyes' part did.)
    let near = |a: Vec3, radius: f32| -> Vec<u32> {
        (0..template.len())
            .filter(|&v| !template.is_inner(v) && p[v].distance(a) < radius)
            .map(|v| v as u32)
            .collect()
    };
    let upper_lip = 2;
    if let (Some(left), Some(right)) = (landmark("ch_l"), landmark("ch_r")) {
        let k = parts.len();
        for (corner, mirror) in [(left, k + 1), (right, k)] {
            parts.push(Part {
                vertices: near(corner, 9.0),
                parent: Some(upper_lip),
                jaw: false,
                mirror: Some(mirror),
            });
        }
    }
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
    let scales = (start.scale * 0.8, start.scale * 1.25);
    let points_of = |part: &Part| -> (Vec<Vec3>, Vec<Vec3>) {
        part.vertices
            .iter()
            .map(|&v| (p[v as usize], normals[v as usize]))
            .unzip()
    };
    // The part's ICP from `from` and its truncated cost.
    let run = |points: &[Vec3], ns: &[Vec3], from: Similarity| {
        let local = icp(points, ns, cloud, from, 20, (10.0, 3.0), scales);
        (truncated_cost(points, ns, cloud, local), local)
    };
    // A candidate start shifted by `offset` (template axes, mm) from `from`.
    let shifted = |from: Similarity, offset: Vec3| Similarity {
        translation: from.translation + from.turn(offset) * from.scale,
        ..from
    };
    // Keeps `local` unless it fits no better than `from` or slid far from it.
    let accept = |points: &[Vec3], ns: &[Vec3], from: Similarity, best: (f32, Similarity)| {
        let (after, local) = best;
        let moved = points
            .iter()
            .map(|q| local.apply(*q).distance(from.apply(*q)))
            .fold(0.0f32, f32::max);
        if after < truncated_cost(points, ns, cloud, from) && moved < 30.0 * from.scale {
            local
        } else {
            from
        }
    };
    // The jaw opens about the temporomandibular joints, about 10 mm in front of the
    // tragia: the lower face's part also starts turned 8, 16 and 24° about them.
    let joint = ["t_l", "t_r"]
        .iter()
        .filter_map(|l| LandmarkId::from_label(l).and_then(|id| template.landmark(id)))
        .map(|l| l.on(p, template.triangles()))
        .fold(Vec3::ZERO, |s, q| s + q * 0.5)
        + Vec3::Z * 10.0;
    let opened = |from: Similarity, deg: f32| {
        let r = glam::Quat::from_rotation_x(deg.to_radians());
        Similarity {
            rotation: (from.rotation * r).normalize(),
            translation: from.translation + from.rotation * (joint - r * joint) * from.scale,
            ..from
        }
    };
    // Whole parts from where the face lies, 6 mm to each side of it in the face's plane
    // (a feature a closest-point fit would slide past is found from one of them) and,
    // for the lower face, with the jaw opened.
    let step = 6.0;
    let mut aligned: Vec<Similarity> = parts
        .par_iter()
        .map(|part| {
            if part.parent.is_some() {
                return start;
            }
            let (points, ns) = points_of(part);
            let mut starts: Vec<Similarity> = [
                Vec3::ZERO,
                Vec3::X * step,
                -Vec3::X * step,
                Vec3::Y * step,
                -Vec3::Y * step,
            ]
            .iter()
            .map(|o| shifted(start, *o))
            .collect();
            if part.jaw {
                starts.extend([8.0, 16.0, 24.0].map(|deg| opened(start, deg)));
            }
            let best = starts
                .iter()
                .map(|s| run(&points, &ns, *s))
                .min_by(|a, b| a.0.total_cmp(&b.0));
            best.map_or(start, |b| accept(&points, &ns, start, b))
        })
        .collect();
    // Then the details from where their parts ended, a left and a right one together:
    // both from mirrored shifts of 4 mm, keeping the pair of ends that fits best, so the
    // two sides do not slide apart.
    let pairs: Vec<(usize, usize)> = (0..parts.len())
        .filter_map(|k| parts[k].mirror.filter(|&m| k < m).map(|m| (k, m)))
        .collect();
    let details: Vec<[(usize, Similarity); 2]> = pairs
        .par_iter()
        .map(|&(a, b)| {
            let (pa, na) = points_of(&parts[a]);
            let (pb, nb) = points_of(&parts[b]);
            let from = |k: usize| parts[k].parent.map_or(start, |q| aligned[q]);
            let (fa, fb) = (from(a), from(b));
            let shifts = [
                Vec3::ZERO,
                Vec3::X * 4.0,
                -Vec3::X * 4.0,
                Vec3::Y * 4.0,
                -Vec3::Y * 4.0,
            ];
            let best = shifts
                .iter()
                .map(|o| {
                    let mirrored = Vec3::new(-o.x, o.y, o.z);
                    let ra = run(&pa, &na, shifted(fa, *o));
                    let rb = run(&pb, &nb, shifted(fb, mirrored));
                    (ra.0 + rb.0, ra, rb)
                })
                .min_by(|x, y| x.0.total_cmp(&y.0));
            match best {
                Some((_, ra, rb)) => [(a, accept(&pa, &na, fa, ra)), (b, accept(&pb, &nb, fb, rb))],
                None => [(a, fa), (b, fb)],
            }
        })
        .collect();
    for [(a, sa), (b, sb)] in details {
        aligned[a] = sa;
        aligned[b] = sb;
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
