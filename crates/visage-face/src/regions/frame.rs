//! The face frame: the symmetry plane's axes and the landmarks measured along them,
//! with one set of defaults for the landmarks a file leaves out. The segmentation's
//! template and the procedures both work in it.

use glam::Vec3;

use super::landmarks::{Landmark, Landmarks};
use super::segment::SymmetryPlane;

/// The face's axes and its landmarks in them, in millimetres: lateral `x` (signed, + to
/// the face's left), up `y`, forward `z` (toward the viewer).
///
/// Landmarks a file leaves out take these defaults: the subnasale 15 mm below the nose
/// tip, the chin 50 mm below the subnasale, the stomion 1 mm below the mouth corners
/// (where the landmark finder puts it), the nasion 3 and the brow 14 face-scale units
/// above the eyes, the mentolabial fold 0.4 of the way from the stomion to the chin;
/// eyes and mouth corners at the frame's origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FaceFrame {
    pub(crate) plane: SymmetryPlane,
    /// Unit vector to the face's left (the plane's normal).
    pub lateral: Vec3,
    /// Unit vector up.
    pub up: Vec3,
    /// Unit vector forward.
    pub forward: Vec3,
    /// The face's scale: its eye distance over 63 mm, within 0.5–2.
    pub(crate) k: f32,
    pub(crate) tip: Vec3,
    pub(crate) subnasale: Vec3,
    pub(crate) nasion: Vec3,
    pub(crate) brow: Vec3,
    pub(crate) stomion: Vec3,
    pub(crate) mentolabial: Vec3,
    pub(crate) chin: Vec3,
    pub(crate) pogonion: Option<Vec3>,
    /// Half the eye distance, mm.
    pub(crate) eye_half_mm: f32,
    /// Height of the eyes, mm.
    pub(crate) eye_u_mm: f32,
    /// Half the mouth's width, mm.
    pub(crate) mouth_half_mm: f32,
}

impl FaceFrame {
    /// The axes of `plane` alone (no landmarks yet: the landmark finder works in them).
    pub(crate) fn axes(plane: SymmetryPlane) -> FaceFrame {
        let lateral = plane.normal;
        let up = (Vec3::Y - lateral * lateral.dot(Vec3::Y)).normalize_or(Vec3::Y);
        let forward = lateral.cross(up).normalize_or(Vec3::Z);
        FaceFrame {
            plane,
            lateral,
            up,
            forward,
            k: 1.0,
            tip: Vec3::ZERO,
            subnasale: Vec3::ZERO,
            nasion: Vec3::ZERO,
            brow: Vec3::ZERO,
            stomion: Vec3::ZERO,
            mentolabial: Vec3::ZERO,
            chin: Vec3::ZERO,
            pogonion: None,
            eye_half_mm: 31.5,
            eye_u_mm: 0.0,
            mouth_half_mm: 25.0,
        }
    }

    /// The frame of `landmarks` (model units × `unit_mm`) about `plane`.
    pub fn new(landmarks: &Landmarks, plane: SymmetryPlane, unit_mm: f32) -> FaceFrame {
        let mut f = FaceFrame::axes(plane);
        let probe = f;
        let at = |landmark| landmarks.get(landmark).map(|p| probe.local(p * unit_mm));
        let tip = at(Landmark::NoseTip).unwrap_or_default();
        let sn = at(Landmark::Subnasale).unwrap_or(tip - Vec3::Y * 15.0);
        let (le, re) = (
            at(Landmark::LeftEye).unwrap_or_default(),
            at(Landmark::RightEye).unwrap_or_default(),
        );
        let (lm, rm) = (
            at(Landmark::LeftMouthCorner).unwrap_or_default(),
            at(Landmark::RightMouthCorner).unwrap_or_default(),
        );
        let chin = at(Landmark::Chin).unwrap_or(sn - Vec3::Y * 50.0);
        let eye_u = 0.5 * (le.y + re.y);
        f.k = ((le.x - re.x).abs() / 63.0).clamp(0.5, 2.0);
        let stomion =
            at(Landmark::Stomion).unwrap_or(Vec3::new(0.0, 0.5 * (lm.y + rm.y) - 1.0, sn.z));
        f.tip = tip;
        f.subnasale = sn;
        f.nasion = at(Landmark::Nasion).unwrap_or(Vec3::new(0.0, eye_u + 3.0 * f.k, tip.z - 20.0));
        f.brow = at(Landmark::Brow).unwrap_or(Vec3::new(0.0, eye_u + 14.0 * f.k, f.nasion.z));
        f.stomion = stomion;
        f.mentolabial =
            at(Landmark::Mentolabial).unwrap_or(stomion - Vec3::Y * 0.4 * (stomion.y - chin.y));
        f.chin = chin;
        f.pogonion = at(Landmark::Pogonion);
        f.eye_half_mm = 0.5 * (le.x - re.x).abs();
        f.eye_u_mm = eye_u;
        f.mouth_half_mm = 0.5 * (lm.x - rm.x).abs();
        f
    }

    /// `p` (mm) in frame coordinates: lateral distance from the plane, height, depth.
    pub fn local(&self, p: Vec3) -> Vec3 {
        Vec3::new(self.plane.distance(p), self.up.dot(p), self.forward.dot(p))
    }

    /// Height of the pogonion (the chin's most prominent point), mm: the landmark where
    /// the face has it, else 0.45 of the way from the mentolabial fold to the chin.
    pub(crate) fn pogonion_u(&self) -> f32 {
        self.pogonion.map_or(
            self.mentolabial.y - 0.45 * (self.mentolabial.y - self.chin.y),
            |p| p.y,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn missing_landmarks_take_the_documented_defaults() {
        let plane = SymmetryPlane {
            normal: Vec3::X,
            offset: 0.0,
        };
        let mut l = Landmarks::default();
        for (landmark, p) in [
            (Landmark::NoseTip, [0.0, 0.0, 20.0]),
            (Landmark::LeftEye, [32.0, 40.0, 0.0]),
            (Landmark::RightEye, [-32.0, 40.0, 0.0]),
            (Landmark::LeftMouthCorner, [25.0, -30.0, 5.0]),
            (Landmark::RightMouthCorner, [-25.0, -30.0, 5.0]),
        ] {
            l.insert(landmark, Vec3::from_array(p));
        }
        let f = FaceFrame::new(&l, plane, 1.0);
        assert_eq!(f.subnasale.y, -15.0);
        assert_eq!(f.chin.y, -65.0);
        assert_eq!(f.stomion.y, -31.0, "1 mm below the mouth corners");
        assert!((f.k - 64.0 / 63.0).abs() < 1e-6);
        assert!((f.nasion.y - (40.0 + 3.0 * f.k)).abs() < 1e-5);
        assert!((f.brow.y - (40.0 + 14.0 * f.k)).abs() < 1e-5);
        assert!((f.mentolabial.y - (-31.0 - 0.4 * 34.0)).abs() < 1e-5);
        assert_eq!((f.eye_half_mm, f.mouth_half_mm), (32.0, 25.0));
    }
}
