//! Vertex neighbourhoods of a triangle mesh, for painting, rings and curvature.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::Vec3;

use crate::mesh::Mesh;

/// Vertex adjacency (compressed rows) and per-vertex areas of a mesh, in millimetres.
#[derive(Clone, Debug)]
pub struct Topology {
    /// Vertex positions in millimetres.
    pub positions_mm: Vec<Vec3>,
    offsets: Vec<u32>,
    neighbours: Vec<u32>,
    triangle_offsets: Vec<u32>,
    triangles: Vec<u32>,
    /// A third of the area of every triangle around each vertex, mm².
    pub vertex_area_mm2: Vec<f32>,
}

impl Topology {
    /// The topology of `mesh`, scaled by its unit.
    pub fn of(mesh: &Mesh) -> Topology {
        let n = mesh.positions.len();
        let positions_mm: Vec<Vec3> = mesh.positions.iter().map(|p| *p * mesh.unit_mm).collect();
        let mut pairs: Vec<(u32, u32)> = Vec::with_capacity(mesh.triangles.len() * 6);
        let mut vertex_area_mm2 = vec![0.0f32; n];
        for t in &mesh.triangles {
            let [a, b, c] = *t;
            for (u, v) in [(a, b), (b, c), (c, a)] {
                pairs.push((u, v));
                pairs.push((v, u));
            }
            let [pa, pb, pc] = t.map(|v| positions_mm[v as usize]);
            let area = 0.5 * (pb - pa).cross(pc - pa).length();
            for v in t {
                vertex_area_mm2[*v as usize] += area / 3.0;
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        let mut offsets = vec![0u32; n + 1];
        for &(u, _) in &pairs {
            offsets[u as usize + 1] += 1;
        }
        for i in 0..n {
            offsets[i + 1] += offsets[i];
        }
        let neighbours = pairs.into_iter().map(|(_, v)| v).collect();
        let mut triangle_offsets = vec![0u32; n + 1];
        for t in &mesh.triangles {
            for &v in t {
                triangle_offsets[v as usize + 1] += 1;
            }
        }
        for i in 0..n {
            triangle_offsets[i + 1] += triangle_offsets[i];
        }
        let mut fill = triangle_offsets.clone();
        let mut triangles = vec![0u32; triangle_offsets[n] as usize];
        for (ti, t) in mesh.triangles.iter().enumerate() {
            for &v in t {
                triangles[fill[v as usize] as usize] = ti as u32;
                fill[v as usize] += 1;
            }
        }
        Topology {
            positions_mm,
            offsets,
            neighbours,
            triangle_offsets,
            triangles,
            vertex_area_mm2,
        }
    }

    /// The triangles (indices into the mesh's list) that have `v` as a corner.
    pub fn triangles_around(&self, v: usize) -> &[u32] {
        let (a, b) = (
            self.triangle_offsets[v] as usize,
            self.triangle_offsets[v + 1] as usize,
        );
        &self.triangles[a..b]
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.positions_mm.len()
    }

    /// True for a mesh without vertices.
    pub fn is_empty(&self) -> bool {
        self.positions_mm.is_empty()
    }

    /// The vertices sharing an edge with `v`.
    pub fn neighbours(&self, v: usize) -> &[u32] {
        let (a, b) = (self.offsets[v] as usize, self.offsets[v + 1] as usize);
        &self.neighbours[a..b]
    }

    /// Distance along the edges (mm) from the nearest of `seeds` (0 at the seeds), up
    /// to `limit_mm`; infinite beyond (Dijkstra).
    pub fn surface_distance(&self, seeds: &[usize], limit_mm: f32) -> Vec<f32> {
        #[derive(PartialEq)]
        struct Item(f32, usize);
        impl Eq for Item {}
        impl Ord for Item {
            fn cmp(&self, other: &Self) -> Ordering {
                other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
            }
        }
        impl PartialOrd for Item {
            fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
                Some(self.cmp(other))
            }
        }
        let mut dist = vec![f32::INFINITY; self.len()];
        let mut heap = BinaryHeap::new();
        for &s in seeds {
            if s < dist.len() {
                dist[s] = 0.0;
                heap.push(Item(0.0, s));
            }
        }
        while let Some(Item(d, v)) = heap.pop() {
            if d > dist[v] {
                continue;
            }
            for &n in self.neighbours(v) {
                let n = n as usize;
                let nd = d + self.positions_mm[v].distance(self.positions_mm[n]);
                if nd <= limit_mm && nd < dist[n] {
                    dist[n] = nd;
                    heap.push(Item(nd, n));
                }
            }
        }
        dist
    }
}

/// Nearest-vertex queries over millimetre positions (a k-d tree from `kiddo`).
pub struct VertexIndex {
    tree: kiddo::KdTree<f32, 3>,
}

impl VertexIndex {
    /// Indexes `positions_mm`.
    pub fn new(positions_mm: &[Vec3]) -> VertexIndex {
        let mut tree = kiddo::KdTree::with_capacity(positions_mm.len().max(1));
        for (i, p) in positions_mm.iter().enumerate() {
            tree.add(&p.to_array(), i as u64);
        }
        VertexIndex { tree }
    }

    /// The nearest vertex to `p` and its distance, mm.
    pub fn nearest(&self, p: Vec3) -> Option<(usize, f32)> {
        if self.tree.size() == 0 {
            return None;
        }
        let n = self
            .tree
            .nearest_one::<kiddo::SquaredEuclidean>(&p.to_array());
        Some((n.item as usize, n.distance.sqrt()))
    }

    /// Every vertex within `radius` mm of `p`.
    pub fn within(&self, p: Vec3, radius: f32) -> Vec<usize> {
        self.tree
            .within_unsorted::<kiddo::SquaredEuclidean>(&p.to_array(), radius * radius)
            .into_iter()
            .map(|n| n.item as usize)
            .collect()
    }
}
