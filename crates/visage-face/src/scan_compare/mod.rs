//! Scan-to-scan registration and comparison: a second mesh of the same face (a later
//! scan, or the real outcome of a simulated edit) registered to the first: started from
//! the two faces' dense correspondences with the template (Procrustes on the template
//! points of the stable mask as they lie on both), refined by trimmed point-to-plane
//! ICP on that mask, and checked from several other starts; then, per vertex of the
//! first, the signed distance along its normal to the second surface, summed up per
//! region (mean, RMS, peak, the share within 1 and 2 mm, the volume between the
//! surfaces in ml). A registration whose starts disagree, or whose residual or overlap
//! is poor, says it is unreliable.

mod distance;
mod mask;
mod picture;
mod recovery;

use glam::{Mat3, Mat4, Vec3};
use rayon::prelude::*;

pub use distance::{RegionDistance, ScanComparison, compare_surfaces, per_vertex_csv};
pub use mask::{MaskPart, mask_vertices};
pub use picture::{distance_picture, distance_scale_mm};
pub use recovery::{PoseCase, PoseRecovery, recover_pose};

use crate::anthropometry::{AnthroLandmarks, LandmarkId, Status};
use crate::correspondence::Template;
use crate::regions::MeshContext;
use crate::registration::{IcpResult, Surface, icp_point_to_plane, similarity_fit};

/// A face to register or compare: its mesh context, its millimetre positions and unit
/// normals (the context's own, or an edit's), and its anthropometric landmarks.
#[derive(Clone, Copy)]
pub struct Face<'a> {
    /// The mesh, its topology and index.
    pub context: &'a MeshContext,
    /// Vertex positions, mm (an edit moves them).
    pub positions_mm: &'a [Vec3],
    /// Unit vertex normals.
    pub normals: &'a [Vec3],
    /// Its landmarks (model units of the mesh).
    pub landmarks: &'a AnthroLandmarks,
}

impl<'a> Face<'a> {
    /// `context`'s mesh as it is, with `landmarks`.
    pub fn of(context: &'a MeshContext, landmarks: &'a AnthroLandmarks) -> Face<'a> {
        Face {
            context,
            positions_mm: &context.topology().positions_mm,
            normals: &context.mesh().normals,
            landmarks,
        }
    }
}

/// How the registration is done.
#[derive(Clone, Debug, PartialEq)]
pub struct RegisterOptions {
    /// Start from the meshes as they lie (scans already in one frame): no start from
    /// the template's correspondences or the landmarks.
    pub as_they_lie: bool,
    /// Also start from the landmarks both faces have (found or placed, not
    /// estimated), and from them alone where a face has no fit.
    pub use_landmarks: bool,
    /// Let the landmark fit scale the second mesh uniformly (reported).
    pub with_scale: bool,
    /// ICP's iteration limit.
    pub max_iterations: u32,
}

impl Default for RegisterOptions {
    fn default() -> Self {
        RegisterOptions {
            as_they_lie: false,
            use_landmarks: true,
            with_scale: false,
            max_iterations: 100,
        }
    }
}

/// The landmark fit that starts a registration.
#[derive(Clone, Debug, PartialEq)]
pub struct LandmarkFit {
    /// The landmarks both faces have, by label.
    pub labels: Vec<String>,
    /// RMS distance of the fitted landmark pairs, mm.
    pub rms_mm: f32,
    /// The fit's uniform scale (1 without scaling).
    pub scale: f32,
}

/// A registration of a scan to a reference face.
#[derive(Clone, Debug, PartialEq)]
pub struct ScanRegistration {
    /// Maps the scan's millimetre positions onto the reference's.
    pub reference_from_scan: Mat4,
    /// The landmark fit it started from, if any.
    pub landmarks: Option<LandmarkFit>,
    /// The ICP refinement on the mask (its transform maps the reference onto the scan).
    pub icp: IcpResult,
    /// Vertices of the mask.
    pub mask_vertices: usize,
    /// The share of the mask within 2 mm of the scan at the end.
    pub overlap: f32,
    /// The uniform scale the scan was given (1 without scaling).
    pub scale: f32,
    /// Where it started, and whether it can be relied on.
    pub reliability: Reliability,
}

/// Where a registration started.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Start {
    /// The two faces' correspondences with the template.
    Correspondence,
    /// Their common landmarks.
    Landmarks,
    /// The meshes as they lie (no fit, landmarks not asked for).
    AsTheyLie,
}

/// Whether a registration can be relied on, and why not.
#[derive(Clone, Debug, PartialEq)]
pub struct Reliability {
    /// The start the result came from.
    pub start: Start,
    /// Template points the correspondence start rested on.
    pub correspondences: usize,
    /// Starts tried (the correspondence start, the landmarks, and turns and shifts of
    /// the first) and how many of them converged.
    pub starts: usize,
    /// How many converged.
    pub converged: usize,
    /// How far apart the converged starts put the mask at most, mm.
    pub spread_mm: f32,
    /// All within bounds: converged, starts within 0.5 mm of each other, residual under
    /// 1 mm, 90 % of the mask on the scan, both faces' fits reliable.
    pub reliable: bool,
    /// What is doubtful, in words.
    pub notes: Vec<String>,
}

impl ScanRegistration {
    /// The rotation angle of `reference_from_scan`, degrees.
    pub fn rotation_deg(&self) -> f32 {
        let m = Mat3::from_mat4(self.reference_from_scan) / self.scale;
        let cos = ((m.x_axis.x + m.y_axis.y + m.z_axis.z - 1.0) * 0.5).clamp(-1.0, 1.0);
        cos.acos().to_degrees()
    }

    /// The translation of `reference_from_scan`, mm.
    pub fn translation_mm(&self) -> Vec3 {
        self.reference_from_scan.w_axis.truncate()
    }
}

/// Why two scans cannot be registered or compared.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CompareError {
    /// A face could not be understood (no fit, no landmarks).
    #[error("{0}")]
    NoFace(String),
    /// The mask holds no vertex of the reference.
    #[error(
        "the registration mask ({mask}) holds no vertex of the reference face; pick regions it has"
    )]
    EmptyMask {
        /// The mask's parts.
        mask: String,
    },
    /// Too few landmarks on both faces to start from.
    #[error(
        "only {found} landmark(s) found on both faces ({labels}); the landmark fit needs 3 not on one line (give landmark files, or register without landmarks)"
    )]
    TooFewLandmarks {
        /// How many both have.
        found: usize,
        /// Their labels.
        labels: String,
    },
    /// After registration, too little of the mask lies on the scan.
    #[error(
        "the scans do not overlap: after registration only {:.0} % of the mask lies within 2 mm of the second surface (RMS {rms_mm:.2} mm); are they the same face?",
        share * 100.0
    )]
    NoOverlap {
        /// The share of the mask within 2 mm.
        share: f32,
        /// ICP's residual, mm.
        rms_mm: f32,
    },
    /// ICP ran out of iterations.
    #[error(
        "the registration did not converge in {iterations} iterations (RMS residual {rms_mm:.3} mm on the mask); no distance map is made from it (allow more iterations, or start from landmarks)"
    )]
    NotConverged {
        /// Iterations run.
        iterations: u32,
        /// The residual at the end, mm.
        rms_mm: f32,
    },
}

/// A signed value to two places, with its sign; one that rounds to zero reads
/// `+0.00`, not `-0.00`.
pub fn signed_text(v: f64) -> String {
    let v = if (v * 100.0).round() == 0.0 { 0.0 } else { v };
    format!("{v:+.2}")
}

/// The landmarks `a` and `b` both have (not estimated), by label, in mm.
fn common_landmarks(a: &AnthroLandmarks, b: &AnthroLandmarks) -> Vec<(LandmarkId, Vec3, Vec3)> {
    a.points
        .iter()
        .filter(|(_, l)| l.status != Status::Estimated)
        .filter_map(|(id, l)| {
            let m = b.points.get(id).filter(|m| m.status != Status::Estimated)?;
            Some((*id, l.position * a.unit_mm, m.position * b.unit_mm))
        })
        .collect()
}

/// Whether `points` span a plane: not all (nearly) on one line.
fn spans_a_plane(points: &[Vec3]) -> bool {
    let Some(&first) = points.first() else {
        return false;
    };
    let Some(far) = points
        .iter()
        .copied()
        .max_by(|a, b| a.distance(first).total_cmp(&b.distance(first)))
    else {
        return false;
    };
    let axis = (far - first).normalize_or_zero();
    points
        .iter()
        .any(|p| (*p - first - axis * (*p - first).dot(axis)).length() > 5.0)
}

/// The template points both faces' fits put on their surfaces where `mask` (the
/// reference's vertices) lies: pairs (reference mm, scan mm).
fn correspondences(reference: &Face, scan: &Face, mask: &[u32]) -> Vec<(Vec3, Vec3)> {
    let (Ok(a), Ok(b)) = (reference.context.face(), scan.context.face()) else {
        return Vec::new();
    };
    let template = Template::get();
    let in_mask = {
        let mut m = vec![false; reference.positions_mm.len()];
        for &v in mask {
            if let Some(slot) = m.get_mut(v as usize) {
                *slot = true;
            }
        }
        m
    };
    let (ta, tb) = (
        &reference.context.mesh().triangles,
        &scan.context.mesh().triangles,
    );
    (0..template.len())
        .filter_map(|i| {
            let (pa, pb) = (
                a.fit.on_scan.get(i)?.as_ref()?,
                b.fit.on_scan.get(i)?.as_ref()?,
            );
            let corners = ta.get(pa.triangle as usize)?;
            let k = (0..3).max_by(|&x, &y| pa.barycentric[x].total_cmp(&pa.barycentric[y]))?;
            if !in_mask[corners[k] as usize] {
                return None;
            }
            Some((
                pa.on(reference.positions_mm, ta),
                pb.on(scan.positions_mm, tb),
            ))
        })
        .collect()
}

/// The landmark start: Procrustes on the landmarks both faces have.
fn landmark_start(
    reference: &Face,
    scan: &Face,
    with_scale: bool,
) -> Result<(Mat4, LandmarkFit), CompareError> {
    let common = common_landmarks(reference.landmarks, scan.landmarks);
    let labels: Vec<String> = common.iter().map(|(id, ..)| id.label()).collect();
    let (from, to): (Vec<Vec3>, Vec<Vec3>) = common.iter().map(|(_, a, b)| (*a, *b)).unzip();
    if common.len() < 3 || !spans_a_plane(&from) {
        return Err(CompareError::TooFewLandmarks {
            found: common.len(),
            labels: labels.join(", "),
        });
    }
    let (fit, scale) = similarity_fit(&from, &to, with_scale);
    let rms = (from
        .iter()
        .zip(&to)
        .map(|(a, b)| fit.transform_point3(*a).distance_squared(*b))
        .sum::<f32>()
        / from.len() as f32)
        .sqrt();
    Ok((
        fit,
        LandmarkFit {
            labels,
            rms_mm: rms,
            scale: 1.0 / scale,
        },
    ))
}

/// The largest distance between where `a` and `b` put `points`, mm.
fn apart_mm(points: &[Vec3], a: Mat4, b: Mat4) -> f32 {
    points
        .iter()
        .map(|p| a.transform_point3(*p).distance(b.transform_point3(*p)))
        .fold(0.0f32, f32::max)
}

/// Registers `scan` to `reference`, resting on the reference's vertices `mask`: from
/// the faces' correspondences with the template (or their landmarks, where a face has no
/// fit), then trimmed point-to-plane ICP of the mask onto the scan's triangles; then
/// from the landmarks and from turns of 5° and shifts of 5 mm of the first start, on a
/// subsample of the mask, to see that they end where it did. Fails, saying why, on an
/// empty mask, no start (no fit and too few landmarks), scans that do not overlap from
/// any start, or ICP that does not converge; otherwise the result says whether it can
/// be relied on.
pub fn register_scan(
    reference: &Face,
    scan: &Face,
    mask: &[u32],
    mask_name: &str,
    options: &RegisterOptions,
) -> Result<ScanRegistration, CompareError> {
    if mask.is_empty() {
        return Err(CompareError::EmptyMask {
            mask: mask_name.to_string(),
        });
    }
    // Reference → scan, as ICP moves the reference's mask onto the scan.
    let pairs = if options.as_they_lie {
        Vec::new()
    } else {
        correspondences(reference, scan, mask)
    };
    let landmarks = (options.use_landmarks && !options.as_they_lie)
        .then(|| landmark_start(reference, scan, options.with_scale));
    let (initial, start, landmark_fit, scale) = if pairs.len() >= 12 {
        let (from, to): (Vec<Vec3>, Vec<Vec3>) = pairs.iter().copied().unzip();
        let (fit, scale) = similarity_fit(&from, &to, options.with_scale);
        let landmark_fit = landmarks.and_then(Result::ok);
        (fit, Start::Correspondence, landmark_fit, 1.0 / scale)
    } else {
        match landmarks {
            Some(Ok((fit, landmark_fit))) => {
                let scale = landmark_fit.scale;
                (fit, Start::Landmarks, Some((fit, landmark_fit)), scale)
            }
            Some(Err(e)) => return Err(e),
            None => (Mat4::IDENTITY, Start::AsTheyLie, None, 1.0),
        }
    };
    // The scan's normals smoothed over 2 mm: a noisy scan's own vertex normals tilt
    // the point-to-plane pairs at random, which biases the fit.
    let normals = smoothed_normals(scan, 2.0);
    let target = Surface::of_positions(scan.context, scan.positions_mm, &normals);
    let points: Vec<Vec3> = mask
        .iter()
        .map(|&v| reference.positions_mm[v as usize])
        .collect();
    let icp = icp_point_to_plane(&points, &target, initial, options.max_iterations);
    let overlap = share_within(&points, &target, icp.transform, 2.0);
    if overlap < 0.5 || icp.iterations == 0 {
        return Err(CompareError::NoOverlap {
            share: overlap,
            rms_mm: icp.rms_mm,
        });
    }
    if !icp.converged {
        return Err(CompareError::NotConverged {
            iterations: icp.iterations,
            rms_mm: icp.rms_mm,
        });
    }
    // The other starts, on at most 3000 of the mask's points: the landmarks' (where the
    // correspondences started it), and turns and shifts of the start.
    let step = points.len().div_ceil(3000).max(1);
    let sample: Vec<Vec3> = points.iter().copied().step_by(step).collect();
    let centre = sample.iter().fold(Vec3::ZERO, |s, p| s + *p) / sample.len().max(1) as f32;
    let about = |r: Mat4| Mat4::from_translation(centre) * r * Mat4::from_translation(-centre);
    let mut others: Vec<Mat4> = Vec::new();
    if start == Start::Correspondence
        && let Some((fit, _)) = &landmark_fit
    {
        others.push(*fit);
    }
    let turn = 5f32.to_radians();
    for r in [
        Mat4::from_rotation_y(turn),
        Mat4::from_rotation_y(-turn),
        Mat4::from_rotation_x(turn),
        Mat4::from_rotation_x(-turn),
    ] {
        others.push(initial * about(r));
    }
    for shift in [Vec3::X * 5.0, Vec3::Y * -5.0] {
        others.push(initial * Mat4::from_translation(shift));
    }
    let runs: Vec<IcpResult> = others
        .par_iter()
        .map(|s| icp_point_to_plane(&sample, &target, *s, options.max_iterations))
        .collect();
    let best = icp.transform;
    let agreeing: Vec<f32> = runs
        .iter()
        .filter(|r| r.converged)
        .map(|r| apart_mm(&sample, r.transform, best))
        .collect();
    let spread_mm = agreeing.iter().copied().fold(0.0f32, f32::max);
    let mut notes = Vec::new();
    if spread_mm > 0.5 {
        notes.push(format!(
            "registrations from other starts end up to {spread_mm:.1} mm away"
        ));
    }
    let diverged = runs.len() - agreeing.len();
    if diverged > 0 {
        notes.push(format!(
            "{diverged} of {} other starts did not converge",
            runs.len()
        ));
    }
    if icp.rms_mm > 1.0 {
        notes.push(format!(
            "the residual on the mask is {:.2} mm RMS",
            icp.rms_mm
        ));
    }
    if overlap < 0.9 {
        notes.push(format!(
            "only {:.0} % of the mask lies within 2 mm of the scan",
            overlap * 100.0
        ));
    }
    for (face, which) in [(reference, "reference"), (scan, "scan")] {
        match face.context.face() {
            Ok(m) if !m.fit.quality.reliable => notes.push(format!(
                "the template's fit to the {which} is unreliable ({})",
                m.fit.quality.notes.join("; ")
            )),
            Ok(_) => {}
            Err(e) => notes.push(format!("the {which} has no template fit ({e})")),
        }
    }
    match start {
        Start::Landmarks => notes.push("started from landmarks only".to_string()),
        Start::AsTheyLie => notes.push("started from the meshes as they lie".to_string()),
        Start::Correspondence => {}
    }
    let reliability = Reliability {
        start,
        correspondences: pairs.len(),
        starts: runs.len() + 1,
        converged: agreeing.len() + 1,
        spread_mm,
        reliable: notes.is_empty(),
        notes,
    };
    Ok(ScanRegistration {
        reference_from_scan: icp.transform.inverse(),
        landmarks: landmark_fit.map(|(_, f)| f),
        icp,
        mask_vertices: mask.len(),
        overlap,
        scale,
        reliability,
    })
}

/// `face`'s unit vertex normals averaged over about `radius_mm`: as many passes of
/// one-ring averaging as the radius spans mean edges (one to eight).
fn smoothed_normals(face: &Face, radius_mm: f32) -> Vec<Vec3> {
    use rayon::prelude::*;
    let topology = face.context.topology();
    let n = face.normals.len().min(face.positions_mm.len());
    let step = (n / 1000).max(1);
    let (sum, count) = (0..n)
        .step_by(step)
        .flat_map(|v| {
            topology
                .neighbours(v)
                .iter()
                .map(move |&u| face.positions_mm[v].distance(face.positions_mm[u as usize]))
        })
        .fold((0.0f32, 0u32), |(s, c), d| (s + d, c + 1));
    let edge_mm = if count > 0 {
        sum / count as f32
    } else {
        radius_mm
    };
    let passes = (radius_mm / edge_mm.max(1e-3)).ceil().clamp(1.0, 8.0) as usize;
    let mut normals = face.normals[..n].to_vec();
    for _ in 0..passes {
        normals = (0..n)
            .into_par_iter()
            .map(|v| {
                let ring = topology
                    .neighbours(v)
                    .iter()
                    .filter_map(|&u| normals.get(u as usize))
                    .fold(normals[v], |s, m| s + *m);
                ring.normalize_or(normals[v])
            })
            .collect();
    }
    normals
}

/// The share of `points`, moved by `transform`, within `reach_mm` of `target`.
fn share_within(points: &[Vec3], target: &Surface, transform: Mat4, reach_mm: f32) -> f32 {
    use rayon::prelude::*;
    let near = points
        .par_iter()
        .filter(|p| {
            let p = transform.transform_point3(**p);
            target
                .closest(p)
                .is_some_and(|(q, _)| q.distance(p) <= reach_mm)
        })
        .count();
    near as f32 / points.len().max(1) as f32
}
