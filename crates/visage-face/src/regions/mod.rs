//! The seven facial regions of `design.md`: per-vertex labels, automatic segmentation
//! from landmarks, painting operations with undo, statistics and label files.

mod context;
mod curvature;
mod edit;
mod file;
mod frame;
mod landmarks;
mod mirror;
mod overlay;
mod segment;
mod topology;

use serde::{Deserialize, Serialize};

pub use context::MeshContext;
pub use curvature::{RegionStats, mean_curvature, region_stats};
pub use edit::{LabelEdit, LabelHistory, PaintDistance};
pub use file::{LabelFile, LabelFileError, fingerprint, rle_decode, rle_encode};
pub use frame::FaceFrame;
pub use landmarks::{Landmark, LandmarkFileError, Landmarks, StandsFor};
pub use mirror::MirrorPartners;
pub use overlay::overlay;
pub use segment::{SegmentError, Segmentation, SymmetryPlane, segment, symmetry_plane};
pub use topology::{Topology, border_vertices};
pub use visage_mesh::VertexIndex;

pub use visage_render::region::Region;

/// The committed label file of the embedded default face.
pub const DEFAULT_FACE_REGIONS: &str = include_str!("../../../../assets/default_face.regions.json");

/// The default face's committed labels and landmarks, for `mesh` if it is the
/// default face (its fingerprint matches), else `None`.
pub fn default_face_regions(mesh: &visage_mesh::Mesh) -> Option<(Labels, Landmarks)> {
    // A mesh with another vertex count is not the default face: answered without the
    // fingerprint, which costs a dense scan 50 ms on one thread.
    static VERTICES: std::sync::OnceLock<Option<u64>> = std::sync::OnceLock::new();
    let vertices = VERTICES.get_or_init(|| {
        let file: LabelFile = serde_json::from_str(DEFAULT_FACE_REGIONS).ok()?;
        Some(file.labels_rle.iter().map(|&[_, n]| u64::from(n)).sum())
    });
    if *vertices != Some(mesh.vertex_count() as u64) {
        return None;
    }
    LabelFile::parse(
        std::path::Path::new("default_face.regions.json"),
        DEFAULT_FACE_REGIONS,
        mesh,
    )
    .ok()
}

/// The regions of `context`'s mesh as the tools use them when no label file is given:
/// the committed labels of the default face, otherwise an automatic segmentation.
pub fn regions_of(context: &MeshContext) -> Result<(Labels, Landmarks), SegmentError> {
    if let Some(found) = default_face_regions(context.mesh()) {
        return Ok(found);
    }
    segment(context, None).map(|s| (s.labels, s.landmarks))
}

/// Per-vertex region labels of one mesh.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Labels(Vec<u8>);

/// Why a label vector is not valid for a mesh.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum LabelsError {
    /// Not one label per vertex.
    #[error("{got} labels for a mesh of {expected} vertices")]
    Length {
        /// Vertices of the mesh.
        expected: usize,
        /// Labels given.
        got: usize,
    },
    /// An id that is no region.
    #[error("unknown region id {id} at vertex {vertex} (ids are 0 to 7)")]
    UnknownId {
        /// The id.
        id: u8,
        /// Where.
        vertex: usize,
    },
}

impl Labels {
    /// Every vertex outside.
    pub fn outside(vertices: usize) -> Labels {
        Labels(vec![0; vertices])
    }

    /// Checks `ids` against a mesh of `vertices` vertices.
    pub fn new(ids: Vec<u8>, vertices: usize) -> Result<Labels, LabelsError> {
        if ids.len() != vertices {
            return Err(LabelsError::Length {
                expected: vertices,
                got: ids.len(),
            });
        }
        if let Some(vertex) = ids.iter().position(|&id| Region::from_id(id).is_none()) {
            return Err(LabelsError::UnknownId {
                id: ids[vertex],
                vertex,
            });
        }
        Ok(Labels(ids))
    }

    /// The ids, one per vertex.
    pub fn ids(&self) -> &[u8] {
        &self.0
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// True for a mesh without vertices.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Vertex `v`'s region.
    pub fn get(&self, v: usize) -> Region {
        self.0
            .get(v)
            .and_then(|&id| Region::from_id(id))
            .unwrap_or(Region::Outside)
    }

    /// Sets vertex `v`'s region; returns the previous one.
    pub(crate) fn set(&mut self, v: usize, region: Region) -> Region {
        let old = self.get(v);
        if let Some(slot) = self.0.get_mut(v) {
            *slot = region.id();
        }
        old
    }

    /// A triangle's region: the majority of its vertices' (the first vertex's when all
    /// three differ).
    pub fn triangle(&self, t: [u32; 3]) -> Region {
        let [a, b, c] = t.map(|v| self.get(v as usize));
        if b == c { b } else { a }
    }

    /// The region triangle `t` would have were vertex `v` in `region` (for trying a
    /// relabelling without making it).
    pub(crate) fn triangle_with(&self, t: [u32; 3], v: u32, region: Region) -> Region {
        let [a, b, c] = t.map(|u| if u == v { region } else { self.get(u as usize) });
        if b == c { b } else { a }
    }

    /// Vertices per region, by id.
    pub fn counts(&self) -> [usize; 8] {
        let mut n = [0; 8];
        for &id in &self.0 {
            if let Some(c) = n.get_mut(id as usize) {
                *c += 1;
            }
        }
        n
    }

    /// Consumes the labels, giving the ids.
    pub fn into_ids(self) -> Vec<u8> {
        self.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_round_trip_through_ids_keys_and_names() {
        for r in Region::ALL {
            assert_eq!(Region::from_id(r.id()), Some(r));
            assert_eq!(Region::parse(r.key()), Some(r));
            assert_eq!(Region::parse(r.name()), Some(r));
        }
        assert_eq!(Region::from_id(8), None);
        assert_eq!(Region::parse("ears"), None);
    }

    #[test]
    fn labels_are_checked_and_triangles_take_the_majority() {
        assert_eq!(
            Labels::new(vec![0, 1], 3),
            Err(LabelsError::Length {
                expected: 3,
                got: 2
            })
        );
        assert_eq!(
            Labels::new(vec![0, 9, 1], 3),
            Err(LabelsError::UnknownId { id: 9, vertex: 1 })
        );
        let labels = Labels::new(vec![1, 2, 2, 5], 4).expect("valid");
        assert_eq!(labels.triangle([0, 1, 2]), Region::Forehead);
        assert_eq!(labels.triangle([1, 0, 2]), Region::Forehead);
        assert_eq!(labels.triangle([0, 1, 3]), Region::Nose);
        assert_eq!(labels.counts()[2], 2);
    }
}
