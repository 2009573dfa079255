//! Paired-landmark asymmetry: each left landmark against its right partner mirrored
//! across the symmetry plane, per axis of the face frame (the way Farkas's bilateral
//! differences and the 3dMD/VECTRA asymmetry tables report them).

use crate::regions::{FaceFrame, SymmetryPlane};

use super::landmarks::{AnthroLandmarks, LandmarkId, Point, Side, Status};

/// How a left landmark differs from its right partner, in the face frame, mm.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairedDifference {
    /// Which pair.
    pub point: Point,
    /// Left's distance from the midline minus right's: positive where the left one
    /// lies farther out.
    pub lateral_mm: f32,
    /// Left's height minus right's: positive where the left one is higher.
    pub vertical_mm: f32,
    /// Left's forward position minus right's: positive where the left one stands
    /// further forward.
    pub forward_mm: f32,
    /// The distance between the left landmark and the right one's mirror image.
    pub distance_mm: f32,
    /// Whether either side was estimated rather than found or placed (read with care).
    pub estimated: bool,
}

/// The differences of every pair whose two sides `landmarks` has, in the frame of
/// `plane` (lateral along its normal, up as near the model's +Y as the plane allows).
pub fn paired_differences(
    landmarks: &AnthroLandmarks,
    plane: SymmetryPlane,
) -> Vec<PairedDifference> {
    let frame = FaceFrame::axes(plane);
    Point::ALL
        .into_iter()
        .filter(|p| p.is_paired())
        .filter_map(|point| {
            let side = |side| {
                let id = LandmarkId {
                    point,
                    side: Some(side),
                };
                Some((landmarks.mm(id)?, landmarks.points.get(&id)?.status))
            };
            let (left, left_status) = side(Side::Left)?;
            let (right, right_status) = side(Side::Right)?;
            let mirrored = plane.mirror(right);
            let d = left - mirrored;
            Some(PairedDifference {
                point,
                lateral_mm: plane.distance(left) - (-plane.distance(right)),
                vertical_mm: d.dot(frame.up),
                forward_mm: d.dot(frame.forward),
                distance_mm: d.length(),
                estimated: left_status == Status::Estimated || right_status == Status::Estimated,
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::anthropometry::Located;

    fn at(landmarks: &mut AnthroLandmarks, point: Point, side: Side, p: Vec3, status: Status) {
        landmarks.points.insert(
            LandmarkId {
                point,
                side: Some(side),
            },
            Located {
                position: p,
                status,
                vertex: None,
            },
        );
    }

    #[test]
    fn a_pair_reads_its_offsets_per_axis_and_a_lone_side_is_no_pair() {
        // A face facing +Z, its left at +X, the midline at x = 1 mm; the model unit is
        // half a millimetre.
        let plane = SymmetryPlane {
            normal: Vec3::X,
            offset: 1.0,
        };
        let mut l = AnthroLandmarks {
            points: Default::default(),
            unit_mm: 0.5,
        };
        // Left canthus 33 mm out, 2 mm higher and 1 mm forward of the right one at
        // 31 mm out.
        at(
            &mut l,
            Point::Endocanthion,
            Side::Left,
            Vec3::new(34.0, 42.0, 12.0) / 0.5,
            Status::Found,
        );
        at(
            &mut l,
            Point::Endocanthion,
            Side::Right,
            Vec3::new(-30.0, 40.0, 11.0) / 0.5,
            Status::Estimated,
        );
        at(
            &mut l,
            Point::Cheilion,
            Side::Left,
            Vec3::new(26.0, 0.0, 0.0),
            Status::Found,
        );
        let d = paired_differences(&l, plane);
        assert_eq!(d.len(), 1, "{d:?}");
        let en = d[0];
        assert_eq!(en.point, Point::Endocanthion);
        assert!((en.lateral_mm - 2.0).abs() < 1e-4, "{en:?}");
        assert!((en.vertical_mm - 2.0).abs() < 1e-4, "{en:?}");
        assert!((en.forward_mm - 1.0).abs() < 1e-4, "{en:?}");
        assert!((en.distance_mm - 3.0).abs() < 1e-4, "{en:?}");
        assert!(en.estimated);
    }
}
