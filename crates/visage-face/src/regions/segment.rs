//! Segmentation of a face mesh into the seven regions, by the template's dense
//! correspondence (`crate::correspondence`): its labels carried over, its landmarks refined, the
//! symmetry plane of the mirrored correspondences; landmarks moved by hand re-fit the
//! template through them. Also the symmetry plane of a mesh that is no face.

use glam::Vec3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::landmarks::{Landmarks, REQUIRED_LANDMARKS, StandsFor};
use super::{Labels, MeshContext, Region, Topology};
use crate::anthropometry::{LandmarkId, Point};
use crate::correspondence::{Constraint, FitError, FitOptions, FitQuality, Template, understand};
use visage_mesh::VertexIndex;

/// Landmarks are this close to the surface, or refused (mm).
pub const MAX_LANDMARK_OFFSET_MM: f32 = 15.0;

/// Why a face could not be segmented.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum SegmentError {
    /// Too small or flat to be a face.
    #[error("the mesh has no face to segment ({0})")]
    NoFace(String),
    /// The template could not be fitted to it.
    #[error(transparent)]
    Fit(#[from] FitError),
    /// A landmark file lacks a required landmark.
    #[error("landmark '{0}' is missing")]
    MissingLandmark(String),
    /// A landmark is far from the mesh.
    #[error(
        "landmark '{name}' is {distance_mm:.1} mm off the surface (at most {MAX_LANDMARK_OFFSET_MM} mm)"
    )]
    OffSurface {
        /// Which.
        name: String,
        /// How far, mm.
        distance_mm: f32,
    },
    /// A landmark coordinate is not a finite number.
    #[error("landmark '{0}' is not a finite point")]
    NotFinite(String),
}

/// The plane the face is mirror-symmetric about, in millimetres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SymmetryPlane {
    /// Unit normal, pointing to the face's left (+X for a mesh facing +Z).
    pub normal: Vec3,
    /// `normal · p` of points on the plane.
    pub offset: f32,
}

impl SymmetryPlane {
    /// Signed distance of `p` (mm) from the plane.
    pub fn distance(&self, p: Vec3) -> f32 {
        self.normal.dot(p) - self.offset
    }

    /// The mirror image of `p`.
    pub fn mirror(&self, p: Vec3) -> Vec3 {
        p - 2.0 * self.distance(p) * self.normal
    }

    /// Fits the plane to `positions_mm` by mirrored nearest neighbours (a symmetric ICP):
    /// start from x = median, mirror, pair each point with the vertex nearest its
    /// image, and refit the plane through the pairs' midpoints, normal along their
    /// differences.
    /// `points` are the ones fitted; `index` indexes `vertices`, where images are matched.
    pub fn fit(points: &[Vec3], vertices: &[Vec3], index: &VertexIndex) -> SymmetryPlane {
        let positions_mm = points;
        let mut xs: Vec<f32> = positions_mm.iter().map(|p| p.x).collect();
        xs.sort_by(f32::total_cmp);
        let mut plane = SymmetryPlane {
            normal: Vec3::X,
            offset: xs.get(xs.len() / 2).copied().unwrap_or(0.0),
        };
        let step = (positions_mm.len() / 4000).max(1);
        for _ in 0..12 {
            let mut pairs: Vec<(Vec3, Vec3, f32)> = positions_mm
                .par_iter()
                .step_by(step)
                .filter_map(|&p| {
                    let image = plane.mirror(p);
                    index.nearest(image).map(|(q, d)| (p, vertices[q], d))
                })
                .collect();
            if pairs.is_empty() {
                break;
            }
            let mut d: Vec<f32> = pairs.iter().map(|p| p.2).collect();
            d.sort_by(f32::total_cmp);
            let keep = 2.5 * d[d.len() / 2] + 0.5;
            pairs.retain(|p| p.2 <= keep && p.0.distance(p.1) > 1.0);
            if pairs.len() < 16 {
                break;
            }
            let mut normal = Vec3::ZERO;
            for (p, q, _) in &pairs {
                let dir = *p - *q;
                normal += if dir.dot(plane.normal) >= 0.0 {
                    dir
                } else {
                    -dir
                };
            }
            let normal = normal.normalize_or(Vec3::X);
            // Keep the plane near-sagittal: the meshes face +Z with +Y up.
            let normal = if normal.dot(Vec3::X) < 0.9 {
                plane.normal
            } else {
                normal
            };
            let offset = pairs
                .iter()
                .map(|(p, q, _)| normal.dot((*p + *q) * 0.5))
                .sum::<f32>()
                / pairs.len() as f32;
            plane = SymmetryPlane { normal, offset };
        }
        plane
    }
}

/// The result of segmenting a face.
#[derive(Clone, Debug)]
pub struct Segmentation {
    /// Per-vertex regions.
    pub labels: Labels,
    /// The landmarks used (model coordinates): the required seven and `nasion`,
    /// `brow`, `stomion`, `mentolabial`, `pogonion`.
    pub landmarks: Landmarks,
    /// The symmetry plane (mm).
    pub plane: SymmetryPlane,
    /// How far to trust the template's fit that gave them.
    pub quality: FitQuality,
}

/// The symmetry plane of the front of the head (mm), for a mesh that is no face (a
/// sphere, a test shape): a bust's shoulders need not be symmetric with the face.
pub(super) fn head_plane(topology: &Topology, index: &VertexIndex) -> SymmetryPlane {
    let top = topology
        .positions_mm
        .iter()
        .map(|p| p.y)
        .fold(f32::NEG_INFINITY, f32::max);
    let head: Vec<Vec3> = topology
        .positions_mm
        .iter()
        .copied()
        .filter(|p| p.y > top - 240.0)
        .collect();
    let mid_z = head.iter().map(|p| p.z).sum::<f32>() / head.len().max(1) as f32;
    let face: Vec<Vec3> = head.into_iter().filter(|p| p.z > mid_z).collect();
    let fitted = if face.len() > 100 {
        &face[..]
    } else {
        &topology.positions_mm[..]
    };
    SymmetryPlane::fit(fitted, &topology.positions_mm, index)
}

/// The symmetry plane of `context`'s face (mm): the template fit's (the mirrored
/// correspondences). A mesh the template does not fit (no face) is mirrored across the
/// plane its `labels`' vertices (or the front of its head) fit.
pub fn symmetry_plane(context: &MeshContext, labels: &Labels) -> SymmetryPlane {
    if let Ok(model) = context.face() {
        return model.plane;
    }
    let (topology, index) = (context.topology(), context.index());
    let face: Vec<Vec3> = (0..topology.len())
        .filter(|&v| labels.get(v) != Region::Outside)
        .map(|v| topology.positions_mm[v])
        .collect();
    if face.len() < 100 {
        return context.head().plane();
    }
    SymmetryPlane::fit(&face, &topology.positions_mm, index)
}

/// Segments `context`'s mesh by the template's fit: the context's own fit, or with
/// `landmarks` (checked against the surface) a fit through them; the landmarks given
/// are kept as they are.
pub fn segment(
    context: &MeshContext,
    landmarks: Option<&Landmarks>,
) -> Result<Segmentation, SegmentError> {
    let (mesh, topology, index) = (context.mesh(), context.topology(), context.index());
    if topology.len() < 100 {
        return Err(SegmentError::NoFace(format!(
            "only {} vertices",
            topology.len()
        )));
    }
    let Some(given) = landmarks else {
        let model = context.face().map_err(|e| SegmentError::Fit(e.clone()))?;
        return Ok(Segmentation {
            labels: model.labels.clone(),
            landmarks: model.segmentation_landmarks(context),
            plane: model.plane,
            quality: model.fit.quality.clone(),
        });
    };
    for (name, p) in given.named() {
        if !p.is_finite() {
            return Err(SegmentError::NotFinite(name.to_string()));
        }
        let distance_mm = index
            .nearest(p * mesh.unit_mm)
            .map_or(f32::INFINITY, |(_, d)| d);
        if distance_mm > MAX_LANDMARK_OFFSET_MM {
            return Err(SegmentError::OffSurface {
                name: name.to_string(),
                distance_mm,
            });
        }
    }
    for landmark in REQUIRED_LANDMARKS {
        if given.get(landmark).is_none() {
            return Err(SegmentError::MissingLandmark(landmark.to_string()));
        }
    }
    // Only the landmarks moved from where the face's own fit puts them constrain the
    // new fit (the same landmarks give the same regions); a moved eye moves its canthi.
    let own = context.face().map_err(|e| SegmentError::Fit(e.clone()))?;
    let derived = own.segmentation_landmarks(context);
    let template = Template::get();
    let mut constraints = Vec::new();
    for (landmark, p) in given.iter() {
        let Some(was) = derived.get(landmark) else {
            continue;
        };
        let shift_mm = (p - was) * mesh.unit_mm;
        if shift_mm.length() < 0.5 {
            continue;
        }
        match landmark.stands_for() {
            StandsFor::FissureMiddle(side) => {
                for point in [Point::Endocanthion, Point::Exocanthion] {
                    let id = LandmarkId {
                        point,
                        side: Some(side),
                    };
                    if let (Some(at), Some(now)) = (template.landmark(id), own.landmarks.mm(id)) {
                        constraints.push(Constraint {
                            template: at,
                            target_mm: now + shift_mm,
                        });
                    }
                }
            }
            StandsFor::Farkas(_) => {
                if let Some(at) = template.segmentation_point(landmark) {
                    constraints.push(Constraint {
                        template: at,
                        target_mm: p * mesh.unit_mm,
                    });
                }
            }
        }
    }
    if constraints.is_empty() {
        return Ok(Segmentation {
            labels: own.labels.clone(),
            landmarks: derived.overlaid(given),
            plane: own.plane,
            quality: own.fit.quality.clone(),
        });
    }
    let model = understand(context, &FitOptions { constraints })?;
    Ok(Segmentation {
        landmarks: model.segmentation_landmarks(context).overlaid(given),
        labels: model.labels,
        plane: model.plane,
        quality: model.fit.quality,
    })
}
