//! Editing labels: paint, flood fill, mirror, grow and shrink, each an undoable edit.

use serde::{Deserialize, Serialize};

use super::segment::SymmetryPlane;
use super::{Labels, Region, Topology};
use visage_mesh::VertexIndex;

/// How a paint radius is measured.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum PaintDistance {
    /// Along the surface (shortest paths over edges): does not jump across a gap such
    /// as between the lips.
    #[default]
    Geodesic,
    /// Straight-line distance.
    Euclidean,
}

/// One edit: the vertices it changes, with their regions before and after.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LabelEdit {
    /// What the edit was, for the undo menu.
    pub name: String,
    changes: Vec<(u32, u8, u8)>,
}

impl LabelEdit {
    fn from_targets(
        name: String,
        labels: &Labels,
        targets: impl IntoIterator<Item = (usize, Region)>,
    ) -> LabelEdit {
        let mut changes: Vec<(u32, u8, u8)> = targets
            .into_iter()
            .filter(|&(v, r)| v < labels.len() && labels.get(v) != r)
            .map(|(v, r)| (v as u32, labels.get(v).id(), r.id()))
            .collect();
        // Stable: of several targets for one vertex, the first one given stays.
        changes.sort_by_key(|c| c.0);
        changes.dedup_by_key(|c| c.0);
        LabelEdit { name, changes }
    }

    /// The edit that turns `labels` into `target` (e.g. a re-segmentation).
    pub fn replace(name: String, labels: &Labels, target: &Labels) -> LabelEdit {
        LabelEdit::from_targets(name, labels, (0..target.len()).map(|v| (v, target.get(v))))
    }

    /// This edit followed by `next` as one edit (each vertex's first old and last new
    /// region; vertices that end where they began drop out).
    pub fn then(self, next: LabelEdit) -> LabelEdit {
        let mut merged: std::collections::BTreeMap<u32, (u8, u8)> =
            std::collections::BTreeMap::new();
        for (v, old, new) in self.changes.into_iter().chain(next.changes) {
            merged
                .entry(v)
                .and_modify(|e| e.1 = new)
                .or_insert((old, new));
        }
        LabelEdit {
            name: self.name,
            changes: merged
                .into_iter()
                .filter(|(_, (old, new))| old != new)
                .map(|(v, (old, new))| (v, old, new))
                .collect(),
        }
    }

    /// Number of vertices it changes.
    pub fn len(&self) -> usize {
        self.changes.len()
    }

    /// True when it changes nothing.
    pub fn is_empty(&self) -> bool {
        self.changes.is_empty()
    }

    /// The vertices it changes.
    pub fn vertices(&self) -> impl Iterator<Item = usize> + '_ {
        self.changes.iter().map(|c| c.0 as usize)
    }

    /// The regions it takes vertices from or gives them to, by id.
    pub fn regions(&self) -> [bool; 8] {
        let mut touched = [false; 8];
        for &(_, old, new) in &self.changes {
            for id in [old, new] {
                if let Some(t) = touched.get_mut(id as usize) {
                    *t = true;
                }
            }
        }
        touched
    }

    /// Applies the edit to `labels` (`forward`) or reverts it.
    pub fn apply_to(&self, labels: &mut Labels, forward: bool) {
        for &(v, old, new) in &self.changes {
            let id = if forward { new } else { old };
            labels.set(v as usize, Region::from_id(id).unwrap_or(Region::Outside));
        }
    }

    /// Paints every vertex within `radius_mm` of vertex `centre` with `region`.
    pub fn paint(
        topology: &Topology,
        labels: &Labels,
        centre: usize,
        radius_mm: f32,
        distance: PaintDistance,
        region: Region,
    ) -> LabelEdit {
        let name = format!("paint {}", region.name());
        if centre >= topology.len() {
            return LabelEdit::from_targets(name, labels, []);
        }
        let inside: Vec<usize> = match distance {
            PaintDistance::Euclidean => {
                let c = topology.positions_mm[centre];
                (0..topology.len())
                    .filter(|&v| topology.positions_mm[v].distance(c) <= radius_mm)
                    .collect()
            }
            PaintDistance::Geodesic => geodesic_ball(topology, centre, radius_mm),
        };
        LabelEdit::from_targets(name, labels, inside.into_iter().map(|v| (v, region)))
    }

    /// Relabels the connected patch of `seed`'s region that contains `seed`.
    pub fn flood_fill(
        topology: &Topology,
        labels: &Labels,
        seed: usize,
        region: Region,
    ) -> LabelEdit {
        let name = format!("fill {}", region.name());
        if seed >= topology.len() {
            return LabelEdit::from_targets(name, labels, []);
        }
        let from = labels.get(seed);
        let mut seen = vec![false; topology.len()];
        let mut stack = vec![seed];
        seen[seed] = true;
        let mut patch = Vec::new();
        while let Some(v) = stack.pop() {
            patch.push(v);
            for &n in topology.neighbours(v) {
                let n = n as usize;
                if !seen[n] && labels.get(n) == from {
                    seen[n] = true;
                    stack.push(n);
                }
            }
        }
        LabelEdit::from_targets(name, labels, patch.into_iter().map(|v| (v, region)))
    }

    /// `edit`'s new regions also at the mirror images of its vertices across `plane`
    /// (each mirrored point takes its nearest vertex): the edit and its reflection.
    pub fn mirrored(
        &self,
        topology: &Topology,
        index: &VertexIndex,
        plane: &SymmetryPlane,
        labels: &Labels,
    ) -> LabelEdit {
        let mut targets: Vec<(usize, Region)> = self
            .changes
            .iter()
            .map(|&(v, _, new)| (v as usize, Region::from_id(new).unwrap_or(Region::Outside)))
            .collect();
        for &(v, _, new) in &self.changes {
            let image = plane.mirror(topology.positions_mm[v as usize]);
            if let Some((m, _)) = index.nearest(image) {
                targets.push((m, Region::from_id(new).unwrap_or(Region::Outside)));
            }
        }
        LabelEdit::from_targets(format!("{} (mirrored)", self.name), labels, targets)
    }

    /// Grows `region` by one ring: every vertex next to it joins.
    pub fn grow(topology: &Topology, labels: &Labels, region: Region) -> LabelEdit {
        let ring = (0..topology.len()).filter(|&v| {
            labels.get(v) != region
                && topology
                    .neighbours(v)
                    .iter()
                    .any(|&n| labels.get(n as usize) == region)
        });
        let ring: Vec<usize> = ring.collect();
        LabelEdit::from_targets(
            format!("grow {}", region.name()),
            labels,
            ring.into_iter().map(|v| (v, region)),
        )
    }

    /// Shrinks `region` by one ring: each of its vertices next to another region takes
    /// the most common other region among its neighbours.
    pub fn shrink(topology: &Topology, labels: &Labels, region: Region) -> LabelEdit {
        let mut targets = Vec::new();
        for v in 0..topology.len() {
            if labels.get(v) != region {
                continue;
            }
            let mut votes = [0u32; 8];
            for &n in topology.neighbours(v) {
                let r = labels.get(n as usize);
                if r != region {
                    votes[r.id() as usize] += 1;
                }
            }
            let best = (0..8).max_by_key(|&i| (votes[i], std::cmp::Reverse(i)));
            if let Some(i) = best.filter(|&i| votes[i] > 0) {
                targets.push((v, Region::from_id(i as u8).unwrap_or(Region::Outside)));
            }
        }
        LabelEdit::from_targets(format!("shrink {}", region.name()), labels, targets)
    }
}

/// Vertices within `radius` of `centre` along the edges.
fn geodesic_ball(topology: &Topology, centre: usize, radius: f32) -> Vec<usize> {
    let dist = topology.surface_distance(&[centre], radius);
    (0..dist.len()).filter(|&v| dist[v] <= radius).collect()
}

/// Undo and redo of label edits.
#[derive(Clone, Debug, Default)]
pub struct LabelHistory {
    undo: Vec<LabelEdit>,
    redo: Vec<LabelEdit>,
}

impl LabelHistory {
    /// Applies `edit` to `labels` and records it (an empty edit is not recorded).
    pub fn apply(&mut self, labels: &mut Labels, edit: LabelEdit) {
        if edit.is_empty() {
            return;
        }
        edit.apply_to(labels, true);
        self.undo.push(edit);
        self.redo.clear();
    }

    /// Reverts the last edit; returns its name.
    pub fn undo(&mut self, labels: &mut Labels) -> Option<String> {
        let edit = self.undo.pop()?;
        edit.apply_to(labels, false);
        let name = edit.name.clone();
        self.redo.push(edit);
        Some(name)
    }

    /// Re-applies the last undone edit; returns its name.
    pub fn redo(&mut self, labels: &mut Labels) -> Option<String> {
        let edit = self.redo.pop()?;
        edit.apply_to(labels, true);
        let name = edit.name.clone();
        self.undo.push(edit);
        Some(name)
    }

    /// Whether there is something to undo / redo.
    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty()
    }

    /// Whether there is something to redo.
    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}
