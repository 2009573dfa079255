//! The stable mask of a scan-to-scan registration: the parts of the face surgery does
//! not change (by default the forehead, the nose bridge and the temples), as regions
//! or the parts of regions the face frame and the landmarks bound.

use crate::anthropometry::{AnthroLandmarks, LandmarkId, Point, Side};
use crate::regions::{FaceFrame, Labels, Region, SymmetryPlane};

/// A part of the face a registration may rest on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MaskPart {
    /// A whole region.
    Region(Region),
    /// The nose's upper third, from the nasion a third of the way to the pronasale
    /// (the bony vault; a dorsal hump reduction changes it, so leave it out then).
    NoseBridge,
    /// The jaw-and-temples region above the endocanthia.
    Temples,
}

impl MaskPart {
    /// The default stable mask: forehead, nose bridge and temples.
    pub const DEFAULT: [MaskPart; 3] = [
        MaskPart::Region(Region::Forehead),
        MaskPart::NoseBridge,
        MaskPart::Temples,
    ];

    /// The part's key on the command line: a region's key, `nose-bridge` or
    /// `temples`.
    pub fn key(self) -> &'static str {
        match self {
            MaskPart::Region(r) => r.key(),
            MaskPart::NoseBridge => "nose-bridge",
            MaskPart::Temples => "temples",
        }
    }

    /// The part of `key`, or `None`.
    pub fn parse(key: &str) -> Option<MaskPart> {
        match key.trim() {
            "nose-bridge" | "nose_bridge" | "bridge" => Some(MaskPart::NoseBridge),
            "temples" => Some(MaskPart::Temples),
            other => Region::parse(other)
                .filter(|r| *r != Region::Outside)
                .map(MaskPart::Region),
        }
    }

    /// Every key [`MaskPart::parse`] takes, for error messages.
    pub fn keys() -> String {
        let mut keys: Vec<&str> = Region::ALL
            .into_iter()
            .filter(|r| *r != Region::Outside)
            .map(Region::key)
            .collect();
        keys.extend(["nose-bridge", "temples"]);
        keys.join(", ")
    }
}

/// The vertices of `parts` on a face with `labels`, millimetre `positions_mm`,
/// `landmarks` and symmetry `plane`, in vertex order. The nose bridge needs the nasion
/// and the pronasale, the temples the endocanthia (or the nasion): without them those
/// parts are empty.
pub fn mask_vertices(
    positions_mm: &[glam::Vec3],
    labels: &Labels,
    landmarks: &AnthroLandmarks,
    plane: SymmetryPlane,
    parts: &[MaskPart],
) -> Vec<u32> {
    let up = FaceFrame::axes(plane).up;
    let height = |id: LandmarkId| landmarks.mm(id).map(|p| p.dot(up));
    let midline = |point| height(LandmarkId { point, side: None });
    let bridge_floor = match (midline(Point::Nasion), midline(Point::Pronasale)) {
        (Some(n), Some(prn)) if n > prn => Some(n - (n - prn) / 2.0),
        _ => None,
    };
    let eye = |side| {
        height(LandmarkId {
            point: Point::Endocanthion,
            side: Some(side),
        })
    };
    let temple_floor = match (eye(Side::Left), eye(Side::Right)) {
        (Some(l), Some(r)) => Some(0.5 * (l + r)),
        _ => midline(Point::Nasion).map(|n| n - 10.0),
    };
    (0..positions_mm.len() as u32)
        .filter(|&v| {
            let (region, h) = (labels.get(v as usize), positions_mm[v as usize].dot(up));
            parts.iter().any(|part| match *part {
                MaskPart::Region(r) => region == r,
                MaskPart::NoseBridge => {
                    region == Region::Nose && bridge_floor.is_some_and(|f| h >= f)
                }
                MaskPart::Temples => {
                    region == Region::JawTemples && temple_floor.is_some_and(|f| h >= f)
                }
            })
        })
        .collect()
}
