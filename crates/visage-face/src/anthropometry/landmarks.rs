//! Farkas's anthropometric landmarks on a face mesh: the template's, carried over by
//! its dense fit (`crate::correspondence`) and refined by their definitions, each on the vertex
//! nearest it and marked found, estimated or placed by hand.
//!
//! Names and definitions: L. G. Farkas, *Anthropometry of the Head and Face*, 2nd ed.
//! (Raven Press, 1994), ch. 2; abbreviations as there (c′ written `c'`).

use std::collections::BTreeMap;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::regions::{MeshContext, SegmentError};
use visage_mesh::Mesh;

/// A Farkas landmark, midline or paired.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Point {
    /// Glabella: the most prominent midline point between the eyebrows.
    Glabella,
    /// Nasion: the deepest point of the nasofrontal angle.
    Nasion,
    /// Pronasale: the most protruded point of the nasal tip.
    Pronasale,
    /// Columella point: where the columella's crest turns into the tip lobule.
    Columella,
    /// Subnasale: where the columella meets the upper lip.
    Subnasale,
    /// Labiale superius: the upper lip's vermilion line on the midline.
    LabialeSuperius,
    /// Stomion: where the lips meet on the midline.
    Stomion,
    /// Labiale inferius: the lower lip's vermilion line on the midline.
    LabialeInferius,
    /// Sublabiale (mentolabial sulcus): the deepest point below the lower lip.
    Sublabiale,
    /// Pogonion: the most anterior point of the chin.
    Pogonion,
    /// Gnathion: the most anterior-inferior point of the chin.
    Gnathion,
    /// Menton: the lowest point of the chin.
    Menton,
    /// Endocanthion: the inner corner of the eye (paired).
    Endocanthion,
    /// Exocanthion: the outer corner of the eye (paired).
    Exocanthion,
    /// Alare: the most lateral point of the alar wing (paired).
    Alare,
    /// Alar crease (subalare region): the deepest point of the alar base (paired).
    AlarCrease,
    /// Cheilion: the corner of the mouth (paired).
    Cheilion,
    /// Zygion: the most lateral point of the zygomatic arch (paired).
    Zygion,
    /// Gonion: the most lateral point of the mandibular angle (paired).
    Gonion,
    /// Tragion: the notch above the tragus of the ear (paired).
    Tragion,
}

impl Point {
    /// Every landmark, midline first, top to bottom.
    pub const ALL: [Point; 20] = [
        Point::Glabella,
        Point::Nasion,
        Point::Pronasale,
        Point::Columella,
        Point::Subnasale,
        Point::LabialeSuperius,
        Point::Stomion,
        Point::LabialeInferius,
        Point::Sublabiale,
        Point::Pogonion,
        Point::Gnathion,
        Point::Menton,
        Point::Endocanthion,
        Point::Exocanthion,
        Point::Alare,
        Point::AlarCrease,
        Point::Cheilion,
        Point::Zygion,
        Point::Gonion,
        Point::Tragion,
    ];

    /// Farkas's abbreviation.
    pub fn abbreviation(self) -> &'static str {
        match self {
            Point::Glabella => "g",
            Point::Nasion => "n",
            Point::Pronasale => "prn",
            Point::Columella => "c'",
            Point::Subnasale => "sn",
            Point::LabialeSuperius => "ls",
            Point::Stomion => "sto",
            Point::LabialeInferius => "li",
            Point::Sublabiale => "sm",
            Point::Pogonion => "pg",
            Point::Gnathion => "gn",
            Point::Menton => "me",
            Point::Endocanthion => "en",
            Point::Exocanthion => "ex",
            Point::Alare => "al",
            Point::AlarCrease => "ac",
            Point::Cheilion => "ch",
            Point::Zygion => "zy",
            Point::Gonion => "go",
            Point::Tragion => "t",
        }
    }

    /// Its full name.
    pub fn name(self) -> &'static str {
        match self {
            Point::Glabella => "glabella",
            Point::Nasion => "nasion",
            Point::Pronasale => "pronasale",
            Point::Columella => "columella",
            Point::Subnasale => "subnasale",
            Point::LabialeSuperius => "labiale superius",
            Point::Stomion => "stomion",
            Point::LabialeInferius => "labiale inferius",
            Point::Sublabiale => "sublabiale",
            Point::Pogonion => "pogonion",
            Point::Gnathion => "gnathion",
            Point::Menton => "menton",
            Point::Endocanthion => "endocanthion",
            Point::Exocanthion => "exocanthion",
            Point::Alare => "alare",
            Point::AlarCrease => "alar crease",
            Point::Cheilion => "cheilion",
            Point::Zygion => "zygion",
            Point::Gonion => "gonion",
            Point::Tragion => "tragion",
        }
    }

    /// Whether it comes in a left and a right.
    pub fn is_paired(self) -> bool {
        self >= Point::Endocanthion
    }
}

/// The face's side of a paired landmark (the subject's own left and right).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Side {
    /// The subject's left.
    Left,
    /// The subject's right.
    Right,
}

impl Side {
    /// Its word in tables and files.
    pub fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
}

/// A landmark: a point, with its side where it is paired.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct LandmarkId {
    /// Which landmark.
    pub point: Point,
    /// Its side, for a paired one.
    pub side: Option<Side>,
}

impl LandmarkId {
    /// Every landmark: the midline ones, then each paired one left and right.
    pub fn all() -> Vec<LandmarkId> {
        Point::ALL
            .into_iter()
            .flat_map(|point| {
                let sides: &[Option<Side>] = if point.is_paired() {
                    &[Some(Side::Left), Some(Side::Right)]
                } else {
                    &[None]
                };
                sides.iter().map(move |&side| LandmarkId { point, side })
            })
            .collect()
    }

    /// Its label in files and tables: the abbreviation, with `_l` or `_r` for a side
    /// (`prn`, `en_l`).
    pub fn label(self) -> String {
        let a = self.point.abbreviation();
        match self.side {
            None => a.to_string(),
            Some(Side::Left) => format!("{a}_l"),
            Some(Side::Right) => format!("{a}_r"),
        }
    }

    /// The landmark of a label (`prn`, `en_l`; the case is ignored).
    pub fn from_label(label: &str) -> Option<LandmarkId> {
        let label = label.trim().to_ascii_lowercase();
        LandmarkId::all().into_iter().find(|id| id.label() == label)
    }
}

/// How a landmark's position was had.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Status {
    /// The surface shows it: a local extreme, a hole's end, a lateral-most point.
    Found,
    /// Placed by a typical offset from landmarks that were found: the surface shows no
    /// feature there (a flat fold, closed eyelids).
    Estimated,
    /// Moved by hand or read from a file.
    Placed,
}

impl Status {
    /// Its word in tables and files.
    pub fn word(self) -> &'static str {
        match self {
            Status::Found => "found",
            Status::Estimated => "estimated",
            Status::Placed => "placed",
        }
    }
}

/// A located landmark.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Located {
    /// Its position, model coordinates (on a vertex when found or estimated).
    pub position: Vec3,
    /// How it was had.
    pub status: Status,
    /// The vertex it lies on, which carries it through an edit.
    pub vertex: Option<u32>,
}

/// The landmarks of one face: those the mesh shows (found or estimated); a landmark
/// the mesh does not cover (no ears on a face mask) is absent, "not found".
#[derive(Clone, Debug, Default, PartialEq)]
pub struct AnthroLandmarks {
    /// The located landmarks.
    pub points: BTreeMap<LandmarkId, Located>,
    /// Millimetres per model unit of the mesh they lie on.
    pub unit_mm: f32,
}

impl AnthroLandmarks {
    /// The landmark's position in millimetres (model axes), if located.
    pub fn mm(&self, id: LandmarkId) -> Option<Vec3> {
        self.points.get(&id).map(|l| l.position * self.unit_mm)
    }

    /// The midline landmark `point`'s position in millimetres.
    pub fn midline_mm(&self, point: Point) -> Option<Vec3> {
        self.mm(LandmarkId { point, side: None })
    }

    /// Moves landmark `id` to `position_mm` (model axes, mm), marked placed by hand.
    pub fn place_mm(&mut self, id: LandmarkId, position_mm: Vec3) {
        let position = position_mm / self.unit_mm.max(f32::MIN_POSITIVE);
        self.points.insert(
            id,
            Located {
                position,
                status: Status::Placed,
                vertex: None,
            },
        );
    }

    /// The same landmarks on `edited`, an edit of `original` (the mesh they were located
    /// on): each on a vertex moves as that vertex moved, the others stay.
    pub fn on_mesh(&self, original: &Mesh, edited: &Mesh) -> AnthroLandmarks {
        let mut out = self.clone();
        for l in out.points.values_mut() {
            let moved = l.vertex.and_then(|v| {
                Some(*edited.positions.get(v as usize)? - *original.positions.get(v as usize)?)
            });
            if let Some(d) = moved {
                l.position += d;
            }
        }
        out
    }
}

/// The landmarks of `context`'s face: the template's, carried over by its fit and each
/// refined by its definition (see `crate::correspondence`); found where the scan shows the
/// feature, estimated where it does not (bony points under the skin, what the scan
/// does not cover).
pub fn locate(context: &MeshContext) -> Result<AnthroLandmarks, SegmentError> {
    let model = context.face().map_err(|e| SegmentError::Fit(e.clone()))?;
    Ok(model.landmarks.clone())
}
