//! Mirror partners: each vertex's nearest vertex to its mirror image across a symmetry
//! plane, searched for when first asked about and kept, so a caller pays only for the
//! vertices it needs.

use std::sync::atomic::{AtomicU64, Ordering};

use super::{MeshContext, SymmetryPlane};

/// A slot not searched yet.
const UNKNOWN: u64 = u64::MAX;

/// The mirror partners of a mesh's vertices across `plane`, found on first use (by any
/// thread: the answer is the same) and kept.
#[derive(Debug)]
pub struct MirrorPartners {
    plane: SymmetryPlane,
    /// Per vertex: the partner in the high 32 bits and its distance from the image
    /// (`f32` bits) in the low 32, or [`UNKNOWN`].
    found: Vec<AtomicU64>,
}

impl MirrorPartners {
    /// Partners across `plane` for a mesh of `vertices` vertices, none searched yet.
    pub fn new(plane: SymmetryPlane, vertices: usize) -> MirrorPartners {
        MirrorPartners {
            plane,
            found: (0..vertices).map(|_| AtomicU64::new(UNKNOWN)).collect(),
        }
    }

    /// The plane.
    pub fn plane(&self) -> SymmetryPlane {
        self.plane
    }

    /// The vertex of `context`'s mesh nearest the mirror image of vertex `v`, and its
    /// distance from the image, mm.
    pub fn of(&self, context: &MeshContext, v: usize) -> Option<(usize, f32)> {
        let slot = self.found.get(v)?;
        let known = slot.load(Ordering::Relaxed);
        if known != UNKNOWN {
            return Some(((known >> 32) as usize, f32::from_bits(known as u32)));
        }
        let image = self.plane.mirror(*context.topology().positions_mm.get(v)?);
        let (m, d) = context.index().nearest(image)?;
        slot.store(
            ((m as u64) << 32) | u64::from(d.to_bits()),
            Ordering::Relaxed,
        );
        Some((m, d))
    }
}
