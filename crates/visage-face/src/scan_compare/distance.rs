//! The signed distance from a reference face to a registered scan, along the
//! reference's normals, and its summary per region.

use std::fmt::Write as _;

use glam::Vec3;
use rayon::prelude::*;

use super::Face;
use crate::regions::{Labels, Region};
use crate::registration::Surface;
use visage_mesh::prism_volume_mm3;

/// How far the scan may lie from a reference vertex and still be its counterpart, mm.
const REACH_MM: f32 = 25.0;

/// One region's distance to the scan.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct RegionDistance {
    /// The region.
    #[serde(skip)]
    pub region: Region,
    /// Its vertices the scan covers.
    pub vertices: usize,
    /// Mean signed distance, mm (+: the scan stands out of the reference).
    pub mean_mm: f32,
    /// RMS distance, mm.
    pub rms_mm: f32,
    /// The peak: the signed distance of largest magnitude after a Gaussian filter of
    /// 0.5 mm (so scanner noise at a single vertex does not set it), mm.
    pub peak_mm: f32,
    /// The share of its vertices within 1 mm.
    pub within_1mm: f32,
    /// The share within 2 mm.
    pub within_2mm: f32,
    /// The volume between the surfaces over the region, ml (+: the scan has more): the
    /// prisms between each reference triangle and its corners moved along their
    /// normals onto the scan, so open scans work.
    pub volume_ml: f64,
    /// The area measured, mm².
    pub area_mm2: f64,
}

/// A reference face compared with a registered scan.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanComparison {
    /// Per reference vertex, the signed distance to the scan along the vertex's
    /// normal, mm; NaN where the scan does not cover it.
    pub signed_mm: Vec<f32>,
    /// Per face region the scan covers (not outside).
    pub regions: Vec<RegionDistance>,
    /// The whole face (every region but outside).
    pub face: RegionDistance,
    /// The share of the face's vertices the scan covers.
    pub coverage: f32,
}

/// The signed distance from each vertex of `reference` along its normal to `scan`'s
/// surface moved by `reference_from_scan` (a registration's, or the identity for two
/// faces in one frame, such as a face and its edit): where the normal's line crosses
/// the scan's triangles nearest the vertex. Summed up per region of `labels`.
pub fn compare_surfaces(
    reference: &Face,
    labels: &Labels,
    scan: &Face,
    reference_from_scan: glam::Mat4,
) -> ScanComparison {
    let moved: Vec<Vec3> = scan
        .positions_mm
        .par_iter()
        .map(|p| reference_from_scan.transform_point3(*p))
        .collect();
    let surface = Surface::moved(scan.context, moved);
    let signed_mm: Vec<f32> = (0..reference.positions_mm.len())
        .into_par_iter()
        .map(|v| {
            along_normal(&surface, reference.positions_mm[v], reference.normals[v])
                .unwrap_or(f32::NAN)
        })
        .collect();
    let triangles = &reference.context.mesh().triangles;
    let regions: Vec<RegionDistance> = Region::ALL
        .into_iter()
        .filter(|r| *r != Region::Outside)
        .filter_map(|r| {
            let s = summary(reference, triangles, labels, &signed_mm, |x| x == r);
            (s.vertices > 0).then_some(s).map(|mut s| {
                s.region = r;
                s
            })
        })
        .collect();
    let face = summary(reference, triangles, labels, &signed_mm, |r| {
        r != Region::Outside
    });
    let in_face = (0..labels.len())
        .filter(|&v| labels.get(v) != Region::Outside)
        .count();
    ScanComparison {
        coverage: face.vertices as f32 / in_face.max(1) as f32,
        signed_mm,
        regions,
        face,
    }
}

/// The spread of the filter the peak is read through, mm: about a scanner's noise
/// scale, so a single noisy vertex does not set the peak, and in millimetres rather
/// than rings so the filter is the same on a coarse mesh and a dense scan.
const PEAK_FILTER_MM: f32 = 0.5;

/// Where the line through `p` along `normal` crosses `surface`, as the signed
/// distance from `p` along the unit normal, mm: from the closest surface point, the
/// line meets that triangle's plane, and from there again (Newton's iteration on the
/// surface's distance along the line); then the crossing of the triangles within two
/// rings of the estimate, exact. `None` where the line misses the surface there (past
/// an open scan's edge).
fn along_normal(surface: &Surface, p: Vec3, normal: Vec3) -> Option<f32> {
    let n = normal.normalize_or_zero();
    if n == Vec3::ZERO {
        return None;
    }
    // Newton's estimate, then the crossing itself among the triangles around it (a
    // noisy scan's triangles tilt every way, and Newton alone may bounce between them).
    let mut d = 0.0f32;
    // The first closest point is looked up; the next ones, a short step away, walked to.
    let (mut q, mut t) = surface.closest(p)?;
    for step in 0..3 {
        let h = p + n * d;
        if step > 0 {
            (q, t) = surface.closest_near(h, t);
        }
        let gap = q - h;
        if gap.length() < 1e-4 {
            break;
        }
        let plane = surface.normal(t);
        let cos = n.dot(plane);
        // A steep triangle (a noisy scan has them) gives no step: search from here.
        if cos.abs() < 0.3 {
            break;
        }
        d += gap.dot(plane) / cos;
        if d.abs() > REACH_MM {
            return None;
        }
    }
    let d = surface.cross_line_near(p, n, p + n * d, t)?;
    (d.abs() <= REACH_MM).then_some(d)
}

/// How many of a region's largest distances its peak is looked for among.
const PEAK_CANDIDATES: usize = 4096;

/// Vertex `v`'s distance averaged with the measured vertices within
/// 3 × [`PEAK_FILTER_MM`] (reached over the mesh's edges), Gaussian-weighted by
/// distance.
fn filtered_at(face: &Face, signed_mm: &[f32], v: usize) -> f32 {
    let topology = face.context.topology();
    let p = face.positions_mm;
    let reach = 3.0 * PEAK_FILTER_MM;
    let k = -0.5 / (PEAK_FILTER_MM * PEAK_FILTER_MM);
    let (mut sum, mut weight) = (signed_mm[v], 1.0f32);
    // On a dense scan the disc holds hundreds of vertices: a set, not a list's search.
    let mut seen = std::collections::HashSet::from([v as u32]);
    let mut frontier = vec![v as u32];
    while let Some(u) = frontier.pop() {
        for &w in topology.neighbours(u as usize) {
            let r2 = p[w as usize].distance_squared(p[v]);
            if r2 > reach * reach || !seen.insert(w) {
                continue;
            }
            frontier.push(w);
            let d = signed_mm[w as usize];
            if !d.is_nan() {
                let g = (k * r2).exp();
                sum += g * d;
                weight += g;
            }
        }
    }
    sum / weight
}

/// The filtered distance of largest magnitude among `vertices`, looked for among the
/// [`PEAK_CANDIDATES`] largest raw distances: the filter lowers a peak, and the
/// filtered peak lies where the raw distances are largest.
fn filtered_peak(face: &Face, signed_mm: &[f32], mut vertices: Vec<usize>) -> f32 {
    vertices.sort_unstable_by(|&a, &b| signed_mm[b].abs().total_cmp(&signed_mm[a].abs()));
    vertices.truncate(PEAK_CANDIDATES);
    vertices
        .par_iter()
        .map(|&v| filtered_at(face, signed_mm, v))
        .reduce(|| 0.0, |a, b| if b.abs() > a.abs() { b } else { a })
}

/// The summary of the vertices and triangles whose region `keep` takes.
fn summary(
    face: &Face,
    triangles: &[[u32; 3]],
    labels: &Labels,
    signed_mm: &[f32],
    keep: impl Fn(Region) -> bool + Sync,
) -> RegionDistance {
    let measured: Vec<usize> = (0..signed_mm.len())
        .filter(|&v| keep(labels.get(v)) && !signed_mm[v].is_nan())
        .collect();
    let values: Vec<f32> = measured.iter().map(|&v| signed_mm[v]).collect();
    let n = values.len().max(1) as f64;
    let mean = values.iter().map(|d| f64::from(*d)).sum::<f64>() / n;
    let rms = (values.iter().map(|d| f64::from(d * d)).sum::<f64>() / n).sqrt();
    let within = |mm: f32| values.iter().filter(|d| d.abs() <= mm).count() as f32 / n as f32;
    let peak = filtered_peak(face, signed_mm, measured);
    let (volume, area) = triangles
        .par_iter()
        .filter(|t| keep(labels.triangle(**t)))
        .filter_map(|t| {
            let d = t.map(|v| signed_mm[v as usize]);
            if d.iter().any(|d| d.is_nan()) {
                return None;
            }
            let [a, b, c] = t.map(|v| face.positions_mm[v as usize]);
            let area = 0.5 * f64::from((b - a).cross(c - a).length());
            let hit = |k: usize| {
                let v = t[k] as usize;
                face.positions_mm[v] + face.normals[v].normalize_or_zero() * d[k]
            };
            Some((prism_volume_mm3([a, b, c], [hit(0), hit(1), hit(2)]), area))
        })
        .reduce(|| (0.0, 0.0), |x, y| (x.0 + y.0, x.1 + y.1));
    RegionDistance {
        region: Region::Outside,
        vertices: values.len(),
        mean_mm: mean as f32,
        rms_mm: rms as f32,
        peak_mm: peak,
        within_1mm: within(1.0),
        within_2mm: within(2.0),
        volume_ml: volume / 1000.0,
        area_mm2: area,
    }
}

/// The per-vertex CSV: `id,x,y,z,distance_mm,region`, positions in mm, the distance
/// empty where the scan does not cover the vertex.
pub fn per_vertex_csv(reference: &Face, labels: &Labels, comparison: &ScanComparison) -> String {
    let mut s = String::from("id,x_mm,y_mm,z_mm,distance_mm,region\n");
    for (v, (p, d)) in reference
        .positions_mm
        .iter()
        .zip(&comparison.signed_mm)
        .enumerate()
    {
        let d = if d.is_nan() {
            String::new()
        } else {
            format!("{d:.4}")
        };
        let _ = writeln!(
            s,
            "{v},{:.4},{:.4},{:.4},{d},{}",
            p.x,
            p.y,
            p.z,
            labels.get(v).key()
        );
    }
    s
}
