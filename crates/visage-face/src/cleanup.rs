//! A raw scan made ready for analysis: loose islands dropped, the bust cropped to the
//! face and neck by the face's own frame, small holes filled, and the triangle count
//! brought down, each step reported (`visage clean`, the app's Mesh → Clean up…).

use std::sync::Arc;

use glam::Vec3;
use visage_mesh::Mesh;
use visage_mesh::clean::{StepReport, crop, drop_islands, fill_holes, simplify};

use crate::anthropometry::{LandmarkId, Point, Side};
use crate::regions::MeshContext;

/// Which clean-up steps run, and their sizes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CleanOptions {
    /// Drop components with fewer triangles than this share of the largest's.
    pub min_island_share: Option<f32>,
    /// Crop to the face and neck by the face frame.
    pub crop_to_face: bool,
    /// Fill holes whose rim is at most this long, mm.
    pub max_hole_mm: Option<f32>,
    /// Simplify to about this many triangles.
    pub target_triangles: Option<usize>,
}

impl Default for CleanOptions {
    /// Islands under 5 % of the face's size go, the bust is cropped, holes up to 40 mm
    /// of rim (an eye, a nostril) are filled; no simplification.
    fn default() -> Self {
        CleanOptions {
            min_island_share: Some(0.05),
            crop_to_face: true,
            max_hole_mm: Some(40.0),
            target_triangles: None,
        }
    }
}

/// Why a clean-up could not run.
#[derive(Debug, thiserror::Error)]
pub enum CleanError {
    /// Cropping needs the face, and no face was found on the mesh.
    #[error("cannot crop to the face: {0}")]
    NoFace(String),
    /// A step would have left nothing.
    #[error("the {0} step would leave no triangles")]
    NothingLeft(&'static str),
}

/// The face-and-neck box of `mesh` in its own units: above the chin by half the face's
/// height (nasion to menton) for the neck, in front of the ears' tragion by 0.3 of it,
/// and as wide as the tragions plus a quarter of it for the ears. Proportions of the
/// face, so a child's head and an adult's, in any unit, crop alike. The note says when
/// the face's fit doubts itself.
pub fn face_box(
    mesh: &Mesh,
) -> Result<(impl Fn(Vec3) -> bool + use<>, Option<String>), CleanError> {
    let context = MeshContext::new(Arc::new(mesh.clone()));
    let model = context
        .face()
        .map_err(|e| CleanError::NoFace(e.to_string()))?;
    let l = &model.landmarks;
    let need = |point: Point, side: Option<Side>| {
        l.mm(LandmarkId { point, side })
            .ok_or_else(|| CleanError::NoFace(format!("no {} on the face", point.name())))
    };
    let (menton, nasion) = (need(Point::Menton, None)?, need(Point::Nasion, None)?);
    let ears = [
        need(Point::Tragion, Some(Side::Left))?,
        need(Point::Tragion, Some(Side::Right))?,
    ];
    let (up, forward, plane) = (model.axes.up, model.axes.forward, model.plane);
    let height_mm = (nasion - menton).dot(up).abs().max(1.0);
    let lowest = menton.dot(up) - 0.5 * height_mm;
    let back = ears.iter().map(|e| e.dot(forward)).sum::<f32>() / 2.0 - 0.3 * height_mm;
    let half_width = ears
        .iter()
        .map(|e| plane.distance(*e).abs())
        .fold(0.0f32, f32::max)
        + 0.25 * height_mm;
    let unit = mesh.unit_mm;
    let note = (!model.fit.quality.reliable).then(|| {
        format!(
            "the face's fit doubts itself ({}): check the crop",
            model.fit.quality.notes.join("; ")
        )
    });
    Ok((
        move |p: Vec3| {
            let q = p * unit;
            q.dot(up) >= lowest && q.dot(forward) >= back && plane.distance(q).abs() <= half_width
        },
        note,
    ))
}

/// Runs the steps `options` asks for, in order (islands, crop, holes, simplify),
/// telling `progress` each step's name before it runs.
pub fn clean(
    mesh: &Mesh,
    options: &CleanOptions,
    mut progress: impl FnMut(&'static str),
) -> Result<(Mesh, Vec<StepReport>), CleanError> {
    let mut now = mesh.clone();
    let mut reports = Vec::new();
    if let Some(share) = options.min_island_share {
        progress("islands");
        let (next, report) = drop_islands(&now, share);
        reports.push(report);
        now = next;
    }
    if options.crop_to_face {
        progress("crop");
        let (inside, note) = face_box(&now)?;
        let why = match &note {
            Some(note) => format!("to the face and neck by the face frame ({note})"),
            None => "to the face and neck by the face frame".to_string(),
        };
        let (next, report) = crop(&now, inside, &why).ok_or(CleanError::NothingLeft("crop"))?;
        reports.push(report);
        now = next;
    }
    if let Some(mm) = options.max_hole_mm {
        progress("holes");
        let (next, report) = fill_holes(&now, mm);
        reports.push(report);
        now = next;
    }
    if let Some(target) = options.target_triangles {
        progress("simplify");
        let (next, report) = simplify(&now, target);
        reports.push(report);
        now = next;
    }
    now.stats.warnings.clear();
    Ok((now, reports))
}
