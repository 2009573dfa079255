//! The segmentation's landmarks: one typed id per landmark, each standing for a Farkas
//! landmark (`crate::anthropometry::LandmarkId`) or an eye's fissure, and their names in
//! landmark files, label files and sessions (`{"name": [x, y, z], ...}`).

use std::collections::BTreeMap;
use std::fmt;

use glam::Vec3;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::anthropometry::{LandmarkId, Point, Side};

/// A landmark of the segmentation. Declared in the order of their names, so a map keyed
/// by it iterates, and files list it, as a map keyed by the names does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Landmark {
    /// The glabella.
    Brow,
    /// The menton.
    Chin,
    /// The middle of the left eye's fissure.
    LeftEye,
    /// The left cheilion.
    LeftMouthCorner,
    /// The sublabiale.
    Mentolabial,
    /// The nasion.
    Nasion,
    /// The pronasale.
    NoseTip,
    /// The pogonion.
    Pogonion,
    /// The middle of the right eye's fissure.
    RightEye,
    /// The right cheilion.
    RightMouthCorner,
    /// The stomion.
    Stomion,
    /// The subnasale.
    Subnasale,
}

/// What a segmentation landmark is on the face.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum StandsFor {
    /// A Farkas landmark.
    Farkas(LandmarkId),
    /// The middle of an eye's fissure, between its canthi.
    FissureMiddle(Side),
}

const fn farkas(point: Point, side: Option<Side>) -> StandsFor {
    StandsFor::Farkas(LandmarkId { point, side })
}

/// Every segmentation landmark with its name in files and what it stands for, in the
/// order of [`Landmark`].
const TABLE: [(Landmark, &str, StandsFor); 12] = [
    (Landmark::Brow, "brow", farkas(Point::Glabella, None)),
    (Landmark::Chin, "chin", farkas(Point::Menton, None)),
    (
        Landmark::LeftEye,
        "left_eye",
        StandsFor::FissureMiddle(Side::Left),
    ),
    (
        Landmark::LeftMouthCorner,
        "left_mouth_corner",
        farkas(Point::Cheilion, Some(Side::Left)),
    ),
    (
        Landmark::Mentolabial,
        "mentolabial",
        farkas(Point::Sublabiale, None),
    ),
    (Landmark::Nasion, "nasion", farkas(Point::Nasion, None)),
    (
        Landmark::NoseTip,
        "nose_tip",
        farkas(Point::Pronasale, None),
    ),
    (
        Landmark::Pogonion,
        "pogonion",
        farkas(Point::Pogonion, None),
    ),
    (
        Landmark::RightEye,
        "right_eye",
        StandsFor::FissureMiddle(Side::Right),
    ),
    (
        Landmark::RightMouthCorner,
        "right_mouth_corner",
        farkas(Point::Cheilion, Some(Side::Right)),
    ),
    (Landmark::Stomion, "stomion", farkas(Point::Stomion, None)),
    (
        Landmark::Subnasale,
        "subnasale",
        farkas(Point::Subnasale, None),
    ),
];

/// The landmarks every label file carries, and a landmark file must give.
pub const REQUIRED_LANDMARKS: [Landmark; 7] = [
    Landmark::NoseTip,
    Landmark::Subnasale,
    Landmark::LeftEye,
    Landmark::RightEye,
    Landmark::LeftMouthCorner,
    Landmark::RightMouthCorner,
    Landmark::Chin,
];

impl Landmark {
    /// Every segmentation landmark, in the order of their names.
    pub const ALL: [Landmark; 12] = [
        Landmark::Brow,
        Landmark::Chin,
        Landmark::LeftEye,
        Landmark::LeftMouthCorner,
        Landmark::Mentolabial,
        Landmark::Nasion,
        Landmark::NoseTip,
        Landmark::Pogonion,
        Landmark::RightEye,
        Landmark::RightMouthCorner,
        Landmark::Stomion,
        Landmark::Subnasale,
    ];

    fn entry(self) -> &'static (Landmark, &'static str, StandsFor) {
        &TABLE[self as usize]
    }

    /// Its name in files (`nose_tip`, `left_eye`).
    pub fn name(self) -> &'static str {
        self.entry().1
    }

    /// The landmark a file's name stands for (exactly as written), if any.
    pub fn from_name(name: &str) -> Option<Landmark> {
        TABLE.iter().find(|e| e.1 == name).map(|e| e.0)
    }

    /// What it is on the face.
    pub fn stands_for(self) -> StandsFor {
        self.entry().2
    }
}

impl fmt::Display for Landmark {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The segmentation's landmarks in model coordinates (the mesh file's units). A file's
/// names no [`Landmark`] has are kept as they are, checked and written back with the rest.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Landmarks {
    known: BTreeMap<Landmark, Vec3>,
    unknown: BTreeMap<String, Vec3>,
}

impl Landmarks {
    /// Landmark `landmark`, if present.
    pub fn get(&self, landmark: Landmark) -> Option<Vec3> {
        self.known.get(&landmark).copied()
    }

    /// Sets landmark `landmark` to `position` (model units).
    pub fn insert(&mut self, landmark: Landmark, position: Vec3) {
        self.known.insert(landmark, position);
    }

    /// Takes landmark `landmark` out, returning where it was.
    pub fn remove(&mut self, landmark: Landmark) -> Option<Vec3> {
        self.known.remove(&landmark)
    }

    /// The landmarks present, in the order of their names.
    pub fn iter(&self) -> impl Iterator<Item = (Landmark, Vec3)> + '_ {
        self.known.iter().map(|(&l, &p)| (l, p))
    }

    /// Every landmark with its name, known or kept from a file, in the order of the names.
    pub fn named(&self) -> BTreeMap<&str, Vec3> {
        let known = self.known.iter().map(|(l, &p)| (l.name(), p));
        let unknown = self.unknown.iter().map(|(n, &p)| (n.as_str(), p));
        known.chain(unknown).collect()
    }

    /// How many landmarks, known or kept from a file.
    pub fn len(&self) -> usize {
        self.known.len() + self.unknown.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// These landmarks with `given`'s over them.
    pub(crate) fn overlaid(mut self, given: &Landmarks) -> Landmarks {
        self.known.extend(&given.known);
        self.unknown
            .extend(given.unknown.iter().map(|(n, &p)| (n.clone(), p)));
        self
    }

    /// Landmarks from a landmark file's text: a `{"name": [x, y, z], ...}` map, or a
    /// label file, whose landmarks are under `"landmarks"`.
    pub fn from_json(text: &str) -> Result<Landmarks, LandmarkFileError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| LandmarkFileError::NotJson(e.to_string()))?;
        let map = value.get("landmarks").cloned().unwrap_or(value);
        serde_json::from_value(map).map_err(|_| LandmarkFileError::Shape)
    }
}

impl FromIterator<(Landmark, Vec3)> for Landmarks {
    fn from_iter<I: IntoIterator<Item = (Landmark, Vec3)>>(iter: I) -> Landmarks {
        Landmarks {
            known: iter.into_iter().collect(),
            unknown: BTreeMap::new(),
        }
    }
}

impl Serialize for Landmarks {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.collect_map(self.named().into_iter().map(|(n, p)| (n, p.to_array())))
    }
}

impl<'de> Deserialize<'de> for Landmarks {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Landmarks, D::Error> {
        let named = BTreeMap::<String, [f32; 3]>::deserialize(deserializer)?;
        let mut landmarks = Landmarks::default();
        for (name, p) in named {
            let p = Vec3::from_array(p);
            match Landmark::from_name(&name) {
                Some(l) => landmarks.insert(l, p),
                None => {
                    landmarks.unknown.insert(name, p);
                }
            }
        }
        Ok(landmarks)
    }
}

/// Why a landmark file's text gave no landmarks.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LandmarkFileError {
    /// The text is not JSON.
    #[error("not JSON: {0}")]
    NotJson(String),
    /// JSON of another shape.
    #[error("landmarks must be {{\"name\": [x, y, z], ...}}")]
    Shape,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_follows_the_enum_and_the_names_order() {
        for (i, (l, _, _)) in TABLE.iter().enumerate() {
            assert_eq!(*l as usize, i);
            assert_eq!(Landmark::ALL[i], *l);
        }
        assert!(TABLE.windows(2).all(|w| w[0].1 < w[1].1));
    }
}
