//! Scan-to-scan registration and comparison: a second mesh of the same face (a later
//! scan, or the real outcome of a simulated edit) registered to the first on matching
//! landmarks (Procrustes, optionally with a uniform scale) and then by trimmed
//! point-to-plane ICP on a stable mask; then, per vertex of the first, the signed
//! distance along its normal to the second surface, summed up per region (mean, RMS,
//! peak, the share within 1 and 2 mm, the volume between the surfaces in ml).

mod distance;
mod mask;
mod picture;

use glam::{Mat3, Mat4, Vec3};

pub use distance::{RegionDistance, ScanComparison, compare_surfaces, per_vertex_csv};
pub use mask::{MaskPart, mask_vertices};
pub use picture::{distance_picture, distance_scale_mm};

use crate::anthropometry::{AnthroLandmarks, LandmarkId, Status};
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
    /// Start from the landmarks both faces have (found or placed, not estimated);
    /// without, ICP starts from the meshes as they lie.
    pub use_landmarks: bool,
    /// Let the landmark fit scale the second mesh uniformly (reported).
    pub with_scale: bool,
    /// ICP's iteration limit.
    pub max_iterations: u32,
}

impl Default for RegisterOptions {
    fn default() -> Self {
        RegisterOptions {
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
}

impl ScanRegistration {
    /// The uniform scale the scan was given (1 without scaling).
    pub fn scale(&self) -> f32 {
        self.landmarks.as_ref().map_or(1.0, |l| l.scale)
    }

    /// The rotation angle of `reference_from_scan`, degrees.
    pub fn rotation_deg(&self) -> f32 {
        let m = Mat3::from_mat4(self.reference_from_scan) / self.scale();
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

/// Registers `scan` to `reference`, resting on the reference's vertices `mask`:
/// Procrustes on the landmarks both have, then trimmed point-to-plane ICP of the mask
/// onto the scan's triangles. Fails, saying why, on an empty mask, too few
/// landmarks, scans that do not overlap, or ICP that does not converge.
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
    let (initial, landmarks) = if options.use_landmarks {
        let common = common_landmarks(reference.landmarks, scan.landmarks);
        let labels: Vec<String> = common.iter().map(|(id, ..)| id.label()).collect();
        let (from, to): (Vec<Vec3>, Vec<Vec3>) = common.iter().map(|(_, a, b)| (*a, *b)).unzip();
        if common.len() < 3 || !spans_a_plane(&from) {
            return Err(CompareError::TooFewLandmarks {
                found: common.len(),
                labels: labels.join(", "),
            });
        }
        let (fit, scale) = similarity_fit(&from, &to, options.with_scale);
        let rms = (from
            .iter()
            .zip(&to)
            .map(|(a, b)| fit.transform_point3(*a).distance_squared(*b))
            .sum::<f32>()
            / from.len() as f32)
            .sqrt();
        (
            fit,
            Some(LandmarkFit {
                labels,
                rms_mm: rms,
                scale: 1.0 / scale,
            }),
        )
    } else {
        (Mat4::IDENTITY, None)
    };
    let target = Surface::of_positions(scan.context, scan.positions_mm, scan.normals);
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
    Ok(ScanRegistration {
        reference_from_scan: icp.transform.inverse(),
        landmarks,
        icp,
        mask_vertices: mask.len(),
        overlap,
    })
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
