//! Feathered region masks, one implementation for brushes and procedures: 1 in the
//! chosen regions, a smoothstep to 0 over a margin along the surface, evened across the
//! symmetry plane; cached until the labels of their regions change.

use std::sync::Arc;

use rayon::prelude::*;

use super::RegionMask;
use crate::regions::{LabelEdit, Labels, Topology};

/// A mask's weight per vertex and the vertices where it is not 0.
#[derive(Debug)]
pub(crate) struct Mask {
    /// Per vertex, 0–1.
    pub(crate) weights: Arc<[f32]>,
    /// The vertices with a weight above 0, ascending.
    pub(crate) support: Vec<u32>,
}

impl Mask {
    /// `mask` over `labels`: a smoothstep of the distance along the edges from the
    /// masked regions, averaged with each vertex's mirror partner (`partner`) when the
    /// two are each other's partners (a triangulation need not be symmetric, so neither
    /// are its edge distances). Only vertices with a weight and their partners are
    /// looked at: elsewhere both weights are 0.
    fn compute(
        topology: &Topology,
        labels: &Labels,
        mask: &RegionMask,
        partner: &(dyn Fn(usize) -> usize + Sync),
    ) -> Mask {
        let seeds: Vec<usize> = (0..topology.len())
            .filter(|&v| mask.regions[labels.get(v).id() as usize])
            .collect();
        let dist = topology.surface_distance(&seeds, mask.feather_mm);
        let feather: Vec<f32> = dist
            .par_iter()
            .map(|&d| {
                if d.is_finite() {
                    let s = 1.0 - (d / mask.feather_mm.max(1e-3)).clamp(0.0, 1.0);
                    s * s * (3.0 - 2.0 * s)
                } else {
                    0.0
                }
            })
            .collect();
        let feathered: Vec<usize> = (0..feather.len()).filter(|&v| feather[v] > 0.0).collect();
        let mutual: Vec<Option<usize>> = feathered
            .par_iter()
            .map(|&v| {
                let m = partner(v);
                (partner(m) == v).then_some(m)
            })
            .collect();
        let mut weights = feather.clone();
        for (&v, m) in feathered.iter().zip(mutual) {
            if let Some(m) = m {
                weights[v] = 0.5 * (feather[v] + feather[m]);
                weights[m] = 0.5 * (feather[m] + feather[v]);
            }
        }
        let support = (0..weights.len() as u32)
            .filter(|&v| weights[v as usize] > 0.0)
            .collect();
        Mask {
            weights: weights.into(),
            support,
        }
    }
}

/// The masks computed for the current labels, by [`RegionMask`]; a few are kept.
#[derive(Clone, Debug, Default)]
pub(crate) struct MaskCache {
    entries: Vec<(RegionMask, Arc<Mask>)>,
}

impl MaskCache {
    /// At most this many masks are kept (six procedures and a brush or two).
    const KEPT: usize = 8;

    /// The mask `mask` over `labels` (with the mirror partners `partner`), computed once
    /// until its regions' labels change.
    pub(crate) fn get(
        &mut self,
        topology: &Topology,
        labels: &Labels,
        mask: &RegionMask,
        partner: &(dyn Fn(usize) -> usize + Sync),
    ) -> Arc<Mask> {
        if let Some((_, found)) = self.entries.iter().find(|(m, _)| m == mask) {
            return Arc::clone(found);
        }
        let computed = Arc::new(Mask::compute(topology, labels, mask, partner));
        if self.entries.len() >= Self::KEPT {
            self.entries.remove(0);
        }
        self.entries.push((*mask, Arc::clone(&computed)));
        computed
    }

    /// Forgets the masks that `edit` changes: those of a region it takes vertices from or
    /// gives them to.
    pub(crate) fn forget(&mut self, edit: &LabelEdit) {
        let touched = edit.regions();
        self.entries
            .retain(|(m, _)| !(0..8).any(|r| touched[r] && m.regions[r]));
    }
}
