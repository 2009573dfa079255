//! The per-mesh structures every analysis of a face needs, built once when the mesh is
//! opened and shared (segmentation, the symmetry plane, the sculpt state).

use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::{Arc, OnceLock};

use glam::Vec3;

use super::{MirrorPartners, Topology, VertexIndex, default_face_regions};
use crate::correspondence::{FaceModel, FitError, FitOptions, understand};
use visage_mesh::Mesh;

/// A mesh with its millimetre topology and nearest-vertex index, built once and shared
/// behind an `Arc` by everything that works on the mesh; and, found on first use, the
/// face understood (the template fitted to it: regions, plane, landmarks) and the
/// symmetry plane of the front of its head with the mirror partners across it (for a
/// mesh that is no face).
pub struct MeshContext {
    mesh: Arc<Mesh>,
    topology: Topology,
    index: VertexIndex,
    head: OnceLock<MirrorPartners>,
    face: OnceLock<Result<FaceModel, FitError>>,
    border: OnceLock<Vec<bool>>,
    surface_offsets: OnceLock<Vec<[AtomicU32; 4]>>,
}

impl MeshContext {
    /// Builds the topology and the index of `mesh` (side by side, in parallel), shared
    /// from the start.
    pub fn new(mesh: Arc<Mesh>) -> Arc<MeshContext> {
        let (topology, index) = rayon::join(
            || Topology::of(&mesh),
            || {
                let positions_mm: Vec<Vec3> =
                    mesh.positions.iter().map(|p| *p * mesh.unit_mm).collect();
                VertexIndex::new(&positions_mm)
            },
        );
        Arc::new(MeshContext {
            mesh,
            topology,
            index,
            head: OnceLock::new(),
            face: OnceLock::new(),
            border: OnceLock::new(),
            surface_offsets: OnceLock::new(),
        })
    }

    /// The mesh (model units).
    pub fn mesh(&self) -> &Arc<Mesh> {
        &self.mesh
    }

    /// Its topology and millimetre positions.
    pub fn topology(&self) -> &Topology {
        &self.topology
    }

    /// Nearest-vertex queries over its millimetre positions.
    pub fn index(&self) -> &VertexIndex {
        &self.index
    }

    /// Per vertex, whether it lies on the mesh's open border (found on first use).
    pub fn border(&self) -> &[bool] {
        self.border
            .get_or_init(|| super::border_vertices(&self.mesh.triangles, self.topology.len()))
    }

    /// Vertex `v`'s offset to the mean of the surface around it, as `measure` gives it
    /// (`None`: too little surface to tell), measured once per vertex and kept: the
    /// template fit and the landmark refinement test many of the same vertices for a
    /// crease, and on a dense scan each test is a radius search.
    pub(crate) fn surface_offset(
        &self,
        v: usize,
        measure: impl FnOnce() -> Option<Vec3>,
    ) -> Option<Vec3> {
        // x, y, z bits and whether they are known (NaN x: measured, none).
        let slots = self.surface_offsets.get_or_init(|| {
            (0..self.topology.len())
                .map(|_| std::array::from_fn(|_| AtomicU32::new(0)))
                .collect()
        });
        let Some(slot) = slots.get(v) else {
            return measure();
        };
        if slot[3].load(Ordering::Acquire) == 1 {
            let offset = Vec3::from_array(std::array::from_fn(|k| {
                f32::from_bits(slot[k].load(Ordering::Relaxed))
            }));
            return (!offset.x.is_nan()).then_some(offset);
        }
        let measured = measure();
        let bits = measured.unwrap_or(Vec3::NAN).to_array().map(f32::to_bits);
        for (k, b) in bits.into_iter().enumerate() {
            slot[k].store(b, Ordering::Relaxed);
        }
        slot[3].store(1, Ordering::Release);
        measured
    }

    /// The face understood: the template fitted to the mesh, its regions, symmetry plane
    /// and landmarks (found on first use, then kept). The default face is its own
    /// template, with its committed labels.
    pub fn face(&self) -> Result<&FaceModel, &FitError> {
        self.face
            .get_or_init(|| match default_face_regions(&self.mesh) {
                Some((labels, _)) => Ok(FaceModel::of_template(self, labels)),
                None => understand(self, &FitOptions::default()),
            })
            .as_ref()
    }

    /// The symmetry plane of the front of the head and the mirror partners across it.
    pub(crate) fn head(&self) -> &MirrorPartners {
        self.head.get_or_init(|| {
            let plane = super::segment::head_plane(&self.topology, &self.index);
            MirrorPartners::new(plane, self.topology.len())
        })
    }
}

impl std::fmt::Debug for MeshContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MeshContext")
            .field("mesh", &self.mesh.source)
            .field("vertices", &self.topology.len())
            .finish_non_exhaustive()
    }
}
