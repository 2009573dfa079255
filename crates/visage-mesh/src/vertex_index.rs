//! Nearest-vertex queries over a mesh's positions: what the sculpt, the regions, the
//! face fit and the default face's own vertex order all search with.

use glam::Vec3;

/// Nearest-vertex queries over millimetre positions (a balanced, immutable k-d tree
/// from `kiddo`).
pub struct VertexIndex {
    tree: Option<kiddo::immutable::float::kdtree::ImmutableKdTree<f32, u32, 3, 32>>,
}

impl VertexIndex {
    /// Indexes `positions_mm`.
    pub fn new(positions_mm: &[Vec3]) -> VertexIndex {
        let points: Vec<[f32; 3]> = positions_mm.iter().map(|p| p.to_array()).collect();
        VertexIndex {
            tree: (!points.is_empty())
                .then(|| kiddo::immutable::float::kdtree::ImmutableKdTree::new_from_slice(&points)),
        }
    }

    /// The nearest vertex to `p` and its distance, mm.
    pub fn nearest(&self, p: Vec3) -> Option<(usize, f32)> {
        let n = self
            .tree
            .as_ref()?
            .nearest_one::<kiddo::SquaredEuclidean>(&p.to_array());
        Some((n.item as usize, n.distance.sqrt()))
    }

    /// Every vertex within `radius` mm of `p`, in the tree's order (the same for the same
    /// positions): for sums and counts, which need no order and a dense neighbourhood
    /// should not pay a sort for.
    pub fn within_unsorted(&self, p: Vec3, radius: f32) -> Vec<usize> {
        let Some(tree) = &self.tree else {
            return Vec::new();
        };
        tree.within_unsorted::<kiddo::SquaredEuclidean>(&p.to_array(), radius * radius)
            .into_iter()
            .map(|n| n.item as usize)
            .collect()
    }

    /// Every vertex within `radius` mm of `p`, ascending (the same whatever the tree's
    /// layout).
    pub fn within(&self, p: Vec3, radius: f32) -> Vec<usize> {
        let Some(tree) = &self.tree else {
            return Vec::new();
        };
        let mut found: Vec<usize> = tree
            .within_unsorted::<kiddo::SquaredEuclidean>(&p.to_array(), radius * radius)
            .into_iter()
            .map(|n| n.item as usize)
            .collect();
        found.sort_unstable();
        found
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::icosphere;

    #[test]
    fn the_index_finds_the_nearest_vertex_and_everything_within_in_order() {
        let mesh = icosphere(10.0, 2);
        let index = VertexIndex::new(&mesh.positions);
        let q = Vec3::new(3.0, 9.0, 1.0);
        let brute = (0..mesh.positions.len())
            .min_by(|&a, &b| {
                mesh.positions[a]
                    .distance(q)
                    .total_cmp(&mesh.positions[b].distance(q))
            })
            .expect("vertices");
        assert_eq!(index.nearest(q).map(|n| n.0), Some(brute));
        let within = index.within(q, 6.0);
        let expected: Vec<usize> = (0..mesh.positions.len())
            .filter(|&v| mesh.positions[v].distance(q) <= 6.0)
            .collect();
        assert_eq!(within, expected);
        assert_eq!(VertexIndex::new(&[]).nearest(q), None);
    }
}
