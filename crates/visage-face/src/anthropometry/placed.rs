//! Landmarks placed or moved by hand: each on a vertex of the face (so it rides through
//! an edit as the located ones do), laid over the located landmarks, and kept in the
//! session file by label and position in mm.

use std::collections::BTreeMap;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::landmarks::{AnthroLandmarks, LandmarkId, Located, Status};
use crate::regions::MeshContext;

/// A hand-placed landmark as a session file keeps it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlacedLandmark {
    /// Its label (`prn`, `en_l`).
    pub label: String,
    /// Its position on the original face, mm (model axes).
    pub mm: [f32; 3],
    /// How it was had (placed, for one moved by hand).
    pub status: Status,
}

/// The landmarks the user placed or moved by hand, by landmark; they override the
/// located ones.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Placements(pub BTreeMap<LandmarkId, Located>);

impl Placements {
    /// Places landmark `id` on vertex `vertex` of `context`'s mesh (the original face),
    /// marked placed; `false` (and nothing placed) when the mesh has no such vertex.
    pub fn place(&mut self, id: LandmarkId, context: &MeshContext, vertex: usize) -> bool {
        let Some(&position) = context.mesh().positions.get(vertex) else {
            return false;
        };
        self.0.insert(
            id,
            Located {
                position,
                status: Status::Placed,
                vertex: Some(vertex as u32),
            },
        );
        true
    }

    /// `located` with these landmarks in place of the located ones.
    pub fn over(&self, located: &AnthroLandmarks) -> AnthroLandmarks {
        let mut out = located.clone();
        out.points.extend(self.0.iter().map(|(id, l)| (*id, *l)));
        out
    }

    /// The placements as a session keeps them (`unit_mm`: millimetres per model unit).
    pub fn to_saved(&self, unit_mm: f32) -> Vec<PlacedLandmark> {
        self.0
            .iter()
            .map(|(id, l)| PlacedLandmark {
                label: id.label(),
                mm: (l.position * unit_mm).to_array(),
                status: l.status,
            })
            .collect()
    }

    /// The placements a session kept, on `context`'s mesh (the original face): each on
    /// the vertex nearest its position. An unknown label or a position that is not a
    /// finite point is an error naming the landmark.
    pub fn from_saved(
        saved: &[PlacedLandmark],
        context: &MeshContext,
    ) -> Result<Placements, String> {
        let mut out = Placements::default();
        for p in saved {
            let id = LandmarkId::from_label(&p.label)
                .ok_or_else(|| format!("unknown anthropometric landmark '{}'", p.label))?;
            let mm = Vec3::from_array(p.mm);
            if !mm.is_finite() {
                return Err(format!("landmark {} is not at a finite point", p.label));
            }
            let (vertex, _) = context
                .index()
                .nearest(mm)
                .ok_or_else(|| format!("landmark {}: the mesh has no vertices", p.label))?;
            let mesh = context.mesh();
            out.0.insert(
                id,
                Located {
                    position: mesh.positions[vertex],
                    status: p.status,
                    vertex: Some(vertex as u32),
                },
            );
        }
        Ok(out)
    }
}
