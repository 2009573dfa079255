//! The dense registration of the template to a scan, after MeshMonk (White et al.,
//! *Sci. Rep.* 9 (2019) 6085): a similarity start found without landmarks, then a
//! non-rigid fit from stiff to supple with symmetric correspondences (each template
//! vertex to its closest scan point, and scan points to their closest template point),
//! rejected at the scan's borders and holes, where normals disagree, on the template's
//! inner surfaces and beyond a reach that shrinks as the fit settles. The result is
//! each template vertex's point on the scan (triangle and barycentric weights), its
//! residual, and a quality figure that says when not to trust it.

use std::sync::OnceLock;

use glam::Vec3;
use rayon::prelude::*;

use super::deform::{DeformError, Deformer, Pull};
use super::parts::align_parts;
use super::rigid::{RigidError, RigidReport, ScanCloud, Similarity, rigid_start};
use super::template::{SurfacePoint, Template};
use crate::regions::MeshContext;
use crate::registration::{Surface, barycentric};
use visage_mesh::angle_weighted_normals;

/// A point the fit must pass through: a point of the template and where it lies on the
/// scan (mm), as a landmark placed by hand says.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Constraint {
    /// The template's point.
    pub template: SurfacePoint,
    /// Where it lies on the scan, mm.
    pub target_mm: Vec3,
}

/// What the fit may be told besides the scan.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FitOptions {
    /// Landmarks placed by hand; the fit passes through them.
    pub constraints: Vec<Constraint>,
}

/// How far to trust a fit.
#[derive(Clone, Debug, PartialEq)]
pub struct FitQuality {
    /// The share of the template's face (its outer face vertices) whose closest scan
    /// point is within 2 mm at the end.
    pub coverage: f32,
    /// RMS distance of those to the scan, mm.
    pub rms_mm: f32,
    /// The template's scale on the scan (the face's size against the template's).
    pub scale: f32,
    /// Whether the fit can be relied on: coverage, residual, scale and the rigid
    /// start's agreement all in their bounds; `notes` says which is not.
    pub reliable: bool,
    /// What is doubtful, in words.
    pub notes: Vec<String>,
}

/// The template registered to a scan.
#[derive(Clone, Debug)]
pub struct FaceFit {
    /// The rigid start (template → scan, mm).
    pub start: Similarity,
    /// How the start was found.
    pub rigid: RigidReport,
    /// The template's vertices after the fit, on the scan (mm, the scan's axes).
    pub fitted_mm: Vec<Vec3>,
    /// Each template vertex's point on the scan's surface, where the scan has one near
    /// (`None` on inner surfaces and where the scan has a hole or ends).
    pub on_scan: Vec<Option<SurfacePoint>>,
    /// Each template vertex's distance to the scan, mm (infinite where `on_scan` is
    /// `None`).
    pub residual_mm: Vec<f32>,
    /// Whether the scan's normals point inward (its triangles wound the other way): the
    /// fit flipped them.
    pub normals_flipped: bool,
    /// How far to trust it.
    pub quality: FitQuality,
}

/// Why a face could not be fitted.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum FitError {
    /// No rigid start.
    #[error(transparent)]
    Rigid(#[from] RigidError),
    /// The equations failed.
    #[error(transparent)]
    Deform(#[from] DeformError),
}

/// The stiffness schedule (α², from stiff to supple) with iterations at each, and the
/// correspondences' reach (mm, before scaling).
const SCHEDULE: [(f64, usize, f32); 8] = [
    (3000.0, 3, 12.0),
    (1000.0, 3, 10.0),
    (300.0, 3, 8.0),
    (100.0, 3, 6.0),
    (30.0, 3, 5.0),
    (10.0, 3, 4.0),
    (3.0, 3, 4.0),
    (1.0, 3, 4.0),
];

/// A rigid runner-up whose inlier share is within this of the winner's is a start as
/// good: the face is fitted from it too.
const AMBIGUOUS_SHARE: f32 = 0.05;

/// Fits from two starts whose landmarks end within this (median, mm at the template's
/// scale) found the same face.
const STARTS_AGREE_MM: f32 = 2.0;

/// The most scan points that pull on the template (a subsample of a dense scan).
const MAX_PULLING_POINTS: usize = 8000;

/// The most scan points the rigid start matches against.
const MAX_RIGID_POINTS: usize = 30_000;

fn deformer() -> Result<&'static Deformer, FitError> {
    static DEFORMER: OnceLock<Result<Deformer, DeformError>> = OnceLock::new();
    DEFORMER
        .get_or_init(|| Deformer::new(Template::get().context().topology()))
        .as_ref()
        .map_err(|e| FitError::Deform(e.clone()))
}

/// The scan's unit vertex normals: its own, or computed where it has none per vertex.
fn scan_normals(context: &MeshContext) -> Vec<Vec3> {
    let mesh = context.mesh();
    if mesh.normals.len() == mesh.positions.len() {
        mesh.normals.clone()
    } else {
        angle_weighted_normals(&context.topology().positions_mm, &mesh.triangles)
    }
}

/// A correspondence's weight at distance `d` within `reach`: Tukey's biweight.
fn biweight(d: f32, reach: f32) -> f32 {
    let x = d / reach;
    if x >= 1.0 {
        0.0
    } else {
        (1.0 - x * x) * (1.0 - x * x)
    }
}

/// Fits the template to `context`'s mesh.
pub fn fit(context: &MeshContext, options: &FitOptions) -> Result<FaceFit, FitError> {
    let template = Template::get();
    let deformer = deformer()?;
    let mut normals = scan_normals(context);
    let cloud = ScanCloud::of(context, &normals, MAX_RIGID_POINTS);
    let (start, rigid) = rigid_start(template, &cloud)?;
    // A scan wound inside out has inward normals: seen against the template's.
    let flipped = {
        let tn = &template.context().mesh().normals;
        let agreement: f32 = template
            .face_vertices()
            .iter()
            .step_by(7)
            .filter_map(|&v| {
                let p = start.apply(template.positions_mm()[v as usize]);
                let (q, d) = context.index().nearest(p)?;
                (d < 4.0).then(|| start.turn(tn[v as usize]).dot(normals[q]))
            })
            .sum();
        agreement < 0.0
    };
    if flipped {
        for n in &mut normals {
            *n = -*n;
        }
    }
    let scan = Scan {
        context,
        surface: Surface::of_positions(context, &context.topology().positions_mm, &normals),
        normals: &normals,
        cloud: &cloud,
    };
    let deform_from = |start: Similarity| deform(&scan, template, deformer, start, options);
    let first = deform_from(start)?;
    // Where another rigid pose fits almost as well, the face is fitted from it too: if
    // both fits end in the same place the start did not matter; if not, the better is
    // kept and the fit says it doubts.
    let ambiguous = rigid
        .runner_up
        .filter(|r| r.inlier_share > rigid.inlier_share - AMBIGUOUS_SHARE);
    let (start, deformed, other_end) = match ambiguous {
        None => (start, first, None),
        Some(other) => {
            let second = deform_from(other.start)?;
            let apart_mm = landmarks_apart_mm(template, &first.fitted_mm, &second.fitted_mm);
            let (kept_start, kept, lost) = if second.better_than(template, &first) {
                (other.start, second, first)
            } else {
                (start, first, second)
            };
            let (coverage, _) = coverage_and_rms(template, &lost.residual_mm);
            (kept_start, kept, Some(OtherEnd { apart_mm, coverage }))
        }
    };
    let quality = assess(template, &deformed.residual_mm, &start, other_end, flipped);
    Ok(FaceFit {
        start,
        rigid,
        fitted_mm: deformed.fitted_mm,
        on_scan: deformed.on_scan,
        residual_mm: deformed.residual_mm,
        normals_flipped: flipped,
        quality,
    })
}

/// Where the fit from the rigid start's runner-up ended, when it was made.
#[derive(Clone, Copy, Debug)]
struct OtherEnd {
    /// The median distance of its landmarks from the kept fit's, mm.
    apart_mm: f32,
    /// Its share of the template's face within 2 mm of the scan.
    coverage: f32,
}

/// The template deformed onto the scan from one rigid start.
struct Deformed {
    fitted_mm: Vec<Vec3>,
    on_scan: Vec<Option<SurfacePoint>>,
    residual_mm: Vec<f32>,
}

impl Deformed {
    /// Whether this fit covers more of the template's face than `other` (by over 1 %
    /// of it), or as much with a lower residual.
    fn better_than(&self, template: &Template, other: &Deformed) -> bool {
        let (c, r) = coverage_and_rms(template, &self.residual_mm);
        let (oc, or) = coverage_and_rms(template, &other.residual_mm);
        if (c - oc).abs() > 0.01 {
            c > oc
        } else {
            r < or
        }
    }
}

/// The median distance between the template's landmarks on two fits, mm: where two
/// starts led (a fit's landmarks are what everything downstream stands on).
fn landmarks_apart_mm(template: &Template, a: &[Vec3], b: &[Vec3]) -> f32 {
    let mut d: Vec<f32> = template
        .landmarks()
        .iter()
        .map(|l| {
            l.at.on(a, template.triangles())
                .distance(l.at.on(b, template.triangles()))
        })
        .collect();
    if d.is_empty() {
        return 0.0;
    }
    let mid = d.len() / 2;
    *d.select_nth_unstable_by(mid, f32::total_cmp).1
}

/// What the template is fitted to: the scan, its surface for closest points, its unit
/// normals (as the fit oriented them) and the subsample the rigid steps match against.
struct Scan<'a> {
    context: &'a MeshContext,
    surface: Surface<'a>,
    normals: &'a [Vec3],
    cloud: &'a ScanCloud,
}

/// The non-rigid fit from `start`: the parts aligned, then from stiff to supple.
fn deform(
    scan: &Scan,
    template: &Template,
    deformer: &Deformer,
    start: Similarity,
    options: &FitOptions,
) -> Result<Deformed, FitError> {
    let &Scan {
        context,
        surface: ref scan,
        normals,
        cloud,
    } = scan;
    let rest: Vec<Vec3> = template
        .positions_mm()
        .iter()
        .map(|p| start.apply(*p))
        .collect();
    let scale = start.scale;
    // The scan points that may pull: near the placed template.
    let pulling: Vec<(Vec3, Vec3)> = {
        let positions = &context.topology().positions_mm;
        let step = positions.len().div_ceil(MAX_PULLING_POINTS * 3).max(1);
        let near = crate::regions::VertexIndex::new(&rest);
        let candidates: Vec<(Vec3, Vec3)> = positions
            .iter()
            .zip(normals)
            .step_by(step)
            .filter(|(p, _)| near.nearest(**p).is_some_and(|(_, d)| d < 25.0 * scale))
            .map(|(p, n)| (*p, *n))
            .collect();
        let keep = candidates.len().div_ceil(MAX_PULLING_POINTS).max(1);
        candidates.into_iter().step_by(keep).collect()
    };
    let triangles = template.triangles();
    let mut x = align_parts(template, deformer, cloud, start)?;
    // Where the template's openings' rims belong: the scan's holes' rims and narrow
    // creases near them.
    let rims: Vec<Vec3> = template
        .rim_vertices()
        .iter()
        .map(|&v| x[v as usize])
        .collect();
    let scan_rims = scan_features(context, normals, &rims, 12.0 * scale);
    let scan_rim_index = crate::regions::VertexIndex::new(&scan_rims);
    for &(alpha2, iterations, reach) in &SCHEDULE {
        let reach = reach * scale;
        for _ in 0..iterations {
            let tn = angle_weighted_normals(&x, triangles);
            let targets: Vec<Option<(Vec3, f32)>> = (0..x.len())
                .into_par_iter()
                .map(|i| {
                    if template.is_inner(i) {
                        return None;
                    }
                    let (q, _) = closest_valid(scan, x[i], tn[i], reach)?;
                    Some((q, biweight(q.distance(x[i]), reach)))
                })
                .collect();
            // The template's rims onto the scan's holes' rims, both ways.
            let mut targets = targets;
            let rim_weight = 2.0;
            if !scan_rims.is_empty() {
                for &v in template.rim_vertices() {
                    if let Some((b, d)) = scan_rim_index.nearest(x[v as usize])
                        && d < reach
                    {
                        targets[v as usize] = Some((scan_rims[b], rim_weight * biweight(d, reach)));
                    }
                }
            }
            let surface = Surface::moved(template.context(), x.clone());
            let mut pulls: Vec<Pull> = pulling
                .par_iter()
                .filter_map(|&(s, n)| {
                    let (q, t) = surface.closest(s)?;
                    let corners = triangles[t as usize];
                    if corners.iter().any(|&k| template.is_inner(k as usize)) {
                        return None;
                    }
                    let d = s - q;
                    let face = surface.normal(t);
                    let off = (d - face * d.dot(face)).length();
                    if off > 1.0 || d.length() > reach || face.dot(n) < 0.5 {
                        return None;
                    }
                    let [a, b, c] = corners.map(|k| x[k as usize]);
                    let w = barycentric(q, a, b, c);
                    Some(Pull {
                        vertices: corners,
                        weights: [w.x, w.y, w.z],
                        target: s,
                        weight: biweight(d.length(), reach)
                            * (template.len() as f32 / pulling.len().max(1) as f32).min(1.0),
                    })
                })
                .collect();
            if !scan_rims.is_empty() {
                let rims: Vec<Vec3> = template
                    .rim_vertices()
                    .iter()
                    .map(|&v| x[v as usize])
                    .collect();
                let rim_index = crate::regions::VertexIndex::new(&rims);
                for s in &scan_rims {
                    if let Some((k, d)) = rim_index.nearest(*s)
                        && d < reach
                    {
                        let v = template.rim_vertices()[k];
                        pulls.push(Pull {
                            vertices: [v, v, v],
                            weights: [1.0, 0.0, 0.0],
                            target: *s,
                            weight: rim_weight * biweight(d, reach),
                        });
                    }
                }
            }
            for c in &options.constraints {
                pulls.push(Pull {
                    vertices: triangles[c.template.triangle as usize],
                    weights: c.template.barycentric.to_array(),
                    target: c.target_mm,
                    weight: 50.0,
                });
            }
            let next = deformer.solve(alpha2, &rest, &targets, &pulls)?;
            let moved = x
                .iter()
                .zip(&next)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0f32, f32::max);
            x = next;
            if moved < 0.02 {
                break;
            }
        }
    }
    // Each template vertex's final place on the scan.
    let tn = angle_weighted_normals(&x, triangles);
    let ends: Vec<(Option<SurfacePoint>, f32)> = (0..x.len())
        .into_par_iter()
        .map(|i| {
            if template.is_inner(i) {
                return (None, f32::INFINITY);
            }
            let Some((q, t)) = closest_valid(scan, x[i], tn[i], 5.0 * scale) else {
                return (None, f32::INFINITY);
            };
            let corners = context.mesh().triangles[t as usize];
            let [a, b, c] = corners.map(|k| context.topology().positions_mm[k as usize]);
            (
                Some(SurfacePoint {
                    triangle: t,
                    barycentric: barycentric(q, a, b, c),
                }),
                q.distance(x[i]),
            )
        })
        .collect();
    let (on_scan, residual_mm): (Vec<_>, Vec<_>) = ends.into_iter().unzip();
    Ok(Deformed {
        fitted_mm: x,
        on_scan,
        residual_mm,
    })
}

/// The scan's feature points within `reach_mm` of `near`: the rims of its holes (border
/// vertices) and its narrow creases (closed lids and lips, the fold where lids meet an
/// eyeball; see [`Creases`]).
fn scan_features(
    context: &MeshContext,
    normals: &[Vec3],
    near: &[Vec3],
    reach_mm: f32,
) -> Vec<Vec3> {
    let positions = &context.topology().positions_mm;
    let creases = Creases::of(context, normals);
    // The searches in parallel, unsorted; the marks do not depend on their order.
    let found: Vec<usize> = near
        .par_iter()
        .flat_map_iter(|p| context.index().within_unsorted(*p, reach_mm))
        .collect();
    let mut candidate = vec![false; positions.len()];
    for v in found {
        candidate[v] = true;
    }
    let candidates: Vec<usize> = (0..positions.len()).filter(|&v| candidate[v]).collect();
    candidates
        .into_par_iter()
        .filter(|&v| creases.border[v] || creases.is_crease(v))
        .map(|v| positions[v])
        .collect()
}

/// Where a surface opens (a hole's rim) or folds into a narrow crease: a vertex lies
/// over 0.3 mm behind the mean of the surface within 2 mm of it (lid lines, lip lines,
/// the fold of a lid over an eyeball). Only a fine mesh (edges under 1.2 mm) shows a
/// crease that narrow; on a coarser one only the rims count.
pub(crate) struct Creases<'a> {
    context: &'a MeshContext,
    normals: &'a [Vec3],
    pub(crate) border: &'a [bool],
    fine: bool,
    /// On a dense mesh, only every `stride`-th vertex is tested (about one per 0.4 mm²),
    /// over every `stride`-th neighbour: a crease is millimetres long.
    stride: usize,
}

/// The radius a crease is measured over, mm.
const CREASE_RADIUS_MM: f32 = 2.0;

impl<'a> Creases<'a> {
    pub(crate) fn of(context: &'a MeshContext, normals: &'a [Vec3]) -> Creases<'a> {
        let mesh = context.mesh();
        let p = &context.topology().positions_mm;
        let step = (mesh.triangles.len() / 2000).max(1);
        let mut edges: Vec<f32> = mesh
            .triangles
            .iter()
            .step_by(step)
            .map(|t| p[t[0] as usize].distance(p[t[1] as usize]))
            .collect();
        let mid = edges.len() / 2;
        let edge_mm = if edges.is_empty() {
            f32::INFINITY
        } else {
            *edges.select_nth_unstable_by(mid, f32::total_cmp).1
        };
        Creases {
            context,
            normals,
            border: context.border(),
            fine: edge_mm <= 1.2,
            stride: ((0.6 / edge_mm.max(0.01)).powi(2).round() as usize).max(1),
        }
    }

    /// How far vertex `v` lies behind the mean of the surface around it, mm.
    pub(crate) fn depth_mm(&self, v: usize) -> f32 {
        let p = &self.context.topology().positions_mm;
        let offset = self.context.surface_offset(v, || {
            let around = self.context.index().within_unsorted(p[v], CREASE_RADIUS_MM);
            if around.len() < 4 {
                return None;
            }
            let (sum, count) = around
                .iter()
                .step_by(self.stride)
                .fold((Vec3::ZERO, 0usize), |(s, c), &u| (s + p[u], c + 1));
            Some(sum / count.max(1) as f32 - p[v])
        });
        match (offset, self.normals.get(v)) {
            (Some(offset), Some(n)) => n.dot(offset),
            _ => 0.0,
        }
    }

    /// Whether vertex `v` lies in a narrow crease.
    pub(crate) fn is_crease(&self, v: usize) -> bool {
        self.fine && v.is_multiple_of(self.stride) && self.depth_mm(v) > 0.3
    }
}

/// The scan point closest to `p` (a template vertex with normal `n`) and its triangle,
/// unless it is farther than `reach`, its normal turns from `n` by over 60°, or it lies
/// on the scan's border with `p` beyond it (a hole, an open edge).
fn closest_valid(scan: &Surface, p: Vec3, n: Vec3, reach: f32) -> Option<(Vec3, u32)> {
    let (q, t) = scan.closest(p)?;
    let d = p - q;
    if d.length() > reach {
        return None;
    }
    let nq = scan.normal_at(q, t);
    if nq.dot(n) < 0.5 {
        return None;
    }
    // The closest point off the plane's foot: p is beyond the surface's edge.
    let face = scan.normal(t);
    let off = (d - face * d.dot(face)).length();
    (off < 1.0).then_some((q, t))
}

/// The share of the template's face within 2 mm of the scan, and those vertices' RMS
/// distance (mm).
fn coverage_and_rms(template: &Template, residual_mm: &[f32]) -> (f32, f32) {
    let face = template.face_vertices();
    let near: Vec<f32> = face
        .iter()
        .map(|&v| residual_mm[v as usize])
        .filter(|d| *d <= 2.0)
        .collect();
    let coverage = near.len() as f32 / face.len().max(1) as f32;
    let rms_mm = if near.is_empty() {
        f32::INFINITY
    } else {
        (near.iter().map(|d| d * d).sum::<f32>() / near.len() as f32).sqrt()
    };
    (coverage, rms_mm)
}

/// The fit's quality figures and what is doubtful; `other_end` is where the fit from
/// the rigid start's runner-up ended, where it was made.
fn assess(
    template: &Template,
    residual_mm: &[f32],
    start: &Similarity,
    other_end: Option<OtherEnd>,
    flipped: bool,
) -> FitQuality {
    let (coverage, rms_mm) = coverage_and_rms(template, residual_mm);
    let mut notes = Vec::new();
    if coverage < 0.6 {
        notes.push(format!(
            "only {:.0} % of the template's face lies on the scan",
            coverage * 100.0
        ));
    }
    if rms_mm > 1.0 {
        notes.push(format!("the fit's residual is {rms_mm:.2} mm RMS"));
    }
    if !(0.75..=1.35).contains(&start.scale) {
        notes.push(format!(
            "the face is {:.2} times the template's size: is the mesh's unit right?",
            start.scale
        ));
    }
    // Another start is a doubt where the fit from it ended elsewhere and covers the
    // face almost as well.
    if let Some(other) = other_end
        && other.apart_mm > STARTS_AGREE_MM * start.scale
        && other.coverage > coverage - AMBIGUOUS_SHARE
    {
        notes.push(format!(
            "another start fits almost as well: fitted from it, {:.0} % of the face lies on the scan against {:.0} %, its landmarks {:.0} mm away",
            other.coverage * 100.0,
            coverage * 100.0,
            other.apart_mm,
        ));
    }
    if flipped {
        notes.push("the scan's normals point inward; they were flipped".to_string());
    }
    // A flipped scan is fitted as well as any: only the others make it unreliable.
    let reliable = notes.len() == usize::from(flipped);
    FitQuality {
        coverage,
        rms_mm,
        scale: start.scale,
        reliable,
        notes,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Residuals that put `share` of the template's face within 2 mm of the scan.
    fn residuals(share: f32) -> Vec<f32> {
        let template = Template::get();
        let mut r = vec![f32::INFINITY; template.len()];
        let face = template.face_vertices();
        let near = (face.len() as f32 * share) as usize;
        for &v in &face[..near] {
            r[v as usize] = 0.5;
        }
        r
    }

    fn notes(other_end: Option<OtherEnd>) -> Vec<String> {
        assess(
            Template::get(),
            &residuals(0.9),
            &Similarity::IDENTITY,
            other_end,
            false,
        )
        .notes
    }

    #[test]
    fn a_second_start_is_a_doubt_only_where_its_fit_ends_elsewhere_as_well_covered() {
        assert!(notes(None).is_empty());
        // Both starts led to the same face.
        let same = OtherEnd {
            apart_mm: 0.8,
            coverage: 0.9,
        };
        assert!(notes(Some(same)).is_empty());
        // Elsewhere, but covering far less of the face: the kept fit is clearly better.
        let worse = OtherEnd {
            apart_mm: 30.0,
            coverage: 0.6,
        };
        assert!(notes(Some(worse)).is_empty());
        // Elsewhere and as well covered: which is right, the scan does not say.
        let rival = OtherEnd {
            apart_mm: 30.0,
            coverage: 0.88,
        };
        let said = notes(Some(rival));
        assert_eq!(said.len(), 1, "{said:?}");
        assert!(said[0].contains("30 mm away"), "{said:?}");
    }

    #[test]
    fn the_fit_covering_more_of_the_face_is_better() {
        let of = |share: f32| Deformed {
            fitted_mm: Vec::new(),
            on_scan: Vec::new(),
            residual_mm: residuals(share),
        };
        let template = Template::get();
        assert!(of(0.9).better_than(template, &of(0.8)));
        assert!(!of(0.8).better_than(template, &of(0.9)));
    }
}
