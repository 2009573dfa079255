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
pub use fit::{Constraint, FaceFit, FitError, FitOptions, FitQuality, fit};
pub use rigid::{RigidError, RigidReport, RunnerUp, Similarity};
pub use template::{SurfacePoint, Template, TemplateLandmark};
pub use transfer::{
    FaceAxes, Transferred, face_axes, fitted_plane, scan_labels, transferred_landmarks,
};

use crate::anthropometry::{AnthroLandmarks, LandmarkId, Located, Point, Status};
use crate::regions::{Labels, Landmark, Landmarks, MeshContext, StandsFor, SymmetryPlane};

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

/// Why the face's landmarks and regions may be wrong: the template fit's doubts, or why
/// it failed; none when it is reliable.
pub fn fit_doubts(context: &MeshContext) -> Vec<String> {
    match context.face() {
        Ok(model) if model.fit.quality.reliable => Vec::new(),
        Ok(model) => model.fit.quality.notes.clone(),
        Err(e) => vec![format!("the template could not be fitted: {e}")],
    }
}

/// Points that skin only approximates: bony landmarks (zygion, gonion) and the tragion,
/// which the fit places and no surface feature defines.
fn is_bony(point: Point) -> bool {
    matches!(point, Point::Zygion | Point::Gonion | Point::Tragion)
}

/// Fits the template to `context`'s mesh and carries everything over.
pub fn understand(context: &MeshContext, options: &FitOptions) -> Result<FaceModel, FitError> {
    let fit = fit(context, options)?;
    let plane = fitted_plane(&fit);
    let labels = scan_labels(&fit, context, &plane);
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
    for t in &transferred {
        let (position_mm, status) = if let Some(r) = refined.get(&t.id) {
            (
                r.position_mm,
                if r.found {
                    Status::Found
                } else {
                    Status::Estimated
                },
            )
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

impl FaceModel {
    /// The template as its own model: the default face, fitted by the identity, with
    /// its committed `labels` (the context's mesh must be the default face).
    pub fn of_template(context: &MeshContext, labels: Labels) -> FaceModel {
        let template = Template::get();
        let positions = template.positions_mm();
        let triangles = template.triangles();
        let topology = template.context().topology();
        let on_scan = (0..template.len())
            .map(|v| {
                let t = *topology.triangles_around(v).first()?;
                let k = triangles[t as usize]
                    .iter()
                    .position(|&c| c as usize == v)?;
                let mut barycentric = Vec3::ZERO;
                barycentric[k] = 1.0;
                Some(SurfacePoint {
                    triangle: t,
                    barycentric,
                })
            })
            .collect();
        let fit = FaceFit {
            start: Similarity::IDENTITY,
            rigid: RigidReport {
                starts: 0,
                inlier_share: 1.0,
                rms_mm: 0.0,
                runner_up: None,
            },
            fitted_mm: positions.to_vec(),
            on_scan,
            residual_mm: vec![0.0; template.len()],
            normals_flipped: false,
            quality: FitQuality {
                coverage: 1.0,
                rms_mm: 0.0,
                scale: 1.0,
                reliable: true,
                notes: Vec::new(),
            },
        };
        let plane = SymmetryPlane {
            normal: Vec3::X,
            offset: 0.0,
        };
        let axes = FaceAxes {
            lateral: Vec3::X,
            up: Vec3::Y,
            forward: Vec3::Z,
        };
        let unit = context.mesh().unit_mm.max(f32::MIN_POSITIVE);
        let mut landmarks = AnthroLandmarks {
            points: BTreeMap::new(),
            unit_mm: context.mesh().unit_mm,
        };
        let mut transferred_mm = BTreeMap::new();
        for l in template.landmarks() {
            let p = l.at.on(positions, triangles);
            transferred_mm.insert(l.id, p);
            let vertex = context.index().nearest(p).map(|(v, _)| v as u32);
            let status = if is_bony(l.id.point) {
                Status::Estimated
            } else {
                Status::Found
            };
            landmarks.points.insert(
                l.id,
                Located {
                    position: p / unit,
                    status,
                    vertex,
                },
            );
        }
        FaceModel {
            fit,
            labels,
            plane,
            axes,
            landmarks,
            transferred_mm,
        }
    }

    /// The segmentation's landmarks (model units): the Farkas landmarks they stand for,
    /// and each eye the middle of its fissure (between its canthi).
    pub fn segmentation_landmarks(&self, context: &MeshContext) -> Landmarks {
        let unit = context.mesh().unit_mm.max(f32::MIN_POSITIVE);
        let mm = |landmark: Landmark| match landmark.stands_for() {
            StandsFor::Farkas(id) => self.landmarks.mm(id),
            StandsFor::FissureMiddle(side) => {
                let at = |point| {
                    self.landmarks.mm(LandmarkId {
                        point,
                        side: Some(side),
                    })
                };
                Some((at(Point::Endocanthion)? + at(Point::Exocanthion)?) * 0.5)
            }
        };
        Landmark::ALL
            .into_iter()
            .filter_map(|l| Some((l, mm(l)? / unit)))
            .collect()
    }
}
