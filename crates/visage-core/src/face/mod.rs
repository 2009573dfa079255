//! Face understanding by dense correspondence: the template (the default face with its
//! regions and Farkas landmarks) registered to any face scan, rigidly without landmarks
//! and then non-rigidly, so every template point knows where it lies on the scan.
//! Regions, the symmetry plane and the landmarks are carried over from it, and each
//! landmark is then refined in its own neighbourhood by its definition.

mod deform;
mod fit;
mod parts;
pub mod refine;
mod rigid;
pub mod synthetic;
mod template;
mod transfer;

use std::collections::BTreeMap;

use glam::Vec3;

pub use deform::DeformError;
pub use fit::{DEBUG_TRUTH, FaceFit, FitError, FitOptions, FitQuality, fit};
pub use rigid::{RigidError, RigidReport, Similarity};
pub use template::{SurfacePoint, Template, TemplateLandmark};
pub use transfer::{FaceAxes, Transferred, face_axes, fitted_plane, scan_labels, transferred_landmarks};

use crate::anthropometry::{AnthroLandmarks, LandmarkId, Located, Point, Status};
use crate::regions::{Labels, MeshContext, SymmetryPlane};

/// A face understood: the template's fit, every scan vertex's region, the symmetry
/// plane, the face's axes and the Farkas landmarks.
#[derive(Clone, Debug)]
pub struct FaceModel {
    /// The template registered to the scan.
    pub fit: FaceFit,
    /// Per scan vertex, its region.
    pub labels: Labels,
    /// The symmetry plane (mm).
    pub plane: SymmetryPlane,
    /// The face's axes.
    pub axes: FaceAxes,
    /// The landmarks, each refined by its definition where the scan shows its feature.
    pub landmarks: AnthroLandmarks,
    /// The landmarks where the fit alone put them, before refinement (mm).
    pub transferred_mm: BTreeMap<LandmarkId, Vec3>,
}

/// Points that skin only approximates: bony landmarks (zygion, gonion) and the tragion,
/// which the fit places and no surface feature defines.
fn is_bony(point: Point) -> bool {
    matches!(point, Point::Zygion | Point::Gonion | Point::Tragion)
}

/// Fits the template to `context`'s mesh and carries everything over.
pub fn understand(context: &MeshContext, options: &FitOptions) -> Result<FaceModel, FitError> {
    let fit = fit(context, options)?;
    let labels = scan_labels(&fit, context);
    let plane = fitted_plane(&fit);
    let axes = face_axes(&fit, &plane);
    let transferred = transferred_landmarks(&fit, context);
    let transferred_mm: BTreeMap<LandmarkId, Vec3> =
        transferred.iter().map(|t| (t.id, t.position_mm)).collect();
    let mut normals = context.mesh().normals.clone();
    if fit.normals_flipped {
        for n in &mut normals {
            *n = -*n;
        }
    }
    let refined = refine::refine(context, &normals, &plane, &axes, &transferred_mm);
    let mesh = context.mesh();
    let unit = mesh.unit_mm.max(f32::MIN_POSITIVE);
    let mut landmarks = AnthroLandmarks {
        points: BTreeMap::new(),
        unit_mm: mesh.unit_mm,
    };
    let placed: BTreeMap<LandmarkId, Vec3> = options.constraints.iter().copied().collect();
    for t in &transferred {
        let (position_mm, status) = if let Some(p) = placed.get(&t.id) {
            (*p, Status::Placed)
        } else if let Some(r) = refined.get(&t.id) {
            (r.position_mm, if r.found { Status::Found } else { Status::Estimated })
        } else if t.on_surface && !is_bony(t.id.point) {
            (t.position_mm, Status::Found)
        } else {
            (t.position_mm, Status::Estimated)
        };
        let vertex = context.index().nearest(position_mm).map(|(v, _)| v as u32);
        landmarks.points.insert(
            t.id,
            Located {
                position: position_mm / unit,
                status,
                vertex,
            },
        );
    }
    Ok(FaceModel {
        fit,
        labels,
        plane,
        axes,
        landmarks,
        transferred_mm,
    })
}
