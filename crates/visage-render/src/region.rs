//! The seven facial regions' ids, names and colours: a leaf the renderer's degree
//! policy and the face analysis share (per-vertex labels and segmentation are in
//! [`visage_face::regions`]).

use serde::{Deserialize, Serialize};

/// A facial region, numbered so that the paper's degree rule (2 in regions 2, 4 and 7,
/// the flattest) holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum Region {
    /// Scalp, ears, neck: not part of the face.
    Outside = 0,
    /// Nose.
    Nose = 1,
    /// Forehead.
    Forehead = 2,
    /// Eyes and brows (periorbital).
    Eyes = 3,
    /// Cheeks.
    Cheeks = 4,
    /// Lips (perioral).
    Lips = 5,
    /// Chin.
    Chin = 6,
    /// Jaw and temples (the lateral face).
    JawTemples = 7,
}

impl Region {
    /// Every region, by id.
    pub const ALL: [Region; 8] = [
        Region::Outside,
        Region::Nose,
        Region::Forehead,
        Region::Eyes,
        Region::Cheeks,
        Region::Lips,
        Region::Chin,
        Region::JawTemples,
    ];

    /// The region with id `id`, if there is one.
    pub fn from_id(id: u8) -> Option<Region> {
        Region::ALL.get(id as usize).copied()
    }

    /// Its id (0–7).
    pub fn id(self) -> u8 {
        self as u8
    }

    /// Its name, as the CLI and reports print it.
    pub fn name(self) -> &'static str {
        match self {
            Region::Outside => "outside",
            Region::Nose => "nose",
            Region::Forehead => "forehead",
            Region::Eyes => "eyes and brows",
            Region::Cheeks => "cheeks",
            Region::Lips => "lips",
            Region::Chin => "chin",
            Region::JawTemples => "jaw and temples",
        }
    }

    /// A short key for command lines (`nose`, `forehead`, `eyes`, `cheeks`, `lips`,
    /// `chin`, `jaw`, `outside`).
    pub fn key(self) -> &'static str {
        match self {
            Region::Outside => "outside",
            Region::Nose => "nose",
            Region::Forehead => "forehead",
            Region::Eyes => "eyes",
            Region::Cheeks => "cheeks",
            Region::Lips => "lips",
            Region::Chin => "chin",
            Region::JawTemples => "jaw",
        }
    }

    /// The region named by `s`: its key, its name or its id.
    pub fn parse(s: &str) -> Option<Region> {
        let s = s.trim();
        Region::ALL
            .into_iter()
            .find(|r| r.key() == s || r.name() == s || r.id().to_string() == s)
    }

    /// Display colour, sRGB (distinct hues; outside is grey).
    pub fn colour(self) -> [u8; 3] {
        match self {
            Region::Outside => [128, 128, 128],
            Region::Nose => [230, 85, 60],
            Region::Forehead => [70, 150, 220],
            Region::Eyes => [150, 90, 200],
            Region::Cheeks => [240, 170, 50],
            Region::Lips => [220, 60, 150],
            Region::Chin => [60, 190, 120],
            Region::JawTemples => [40, 190, 200],
        }
    }
}
