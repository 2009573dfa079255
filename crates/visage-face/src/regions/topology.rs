//! Vertex neighbourhoods of a triangle mesh, for painting, rings and curvature.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use glam::Vec3;
use rayon::prelude::*;

use visage_mesh::Mesh;

/// Per vertex, whether it lies on the mesh's open border: an edge of only one of
/// `triangles` (the rim of a scan, of eye and mouth openings). Sorted, so the same for
/// any thread count.
pub fn border_vertices(triangles: &[[u32; 3]], vertices: usize) -> Vec<bool> {
    let mut edges: Vec<(u32, u32)> = triangles
        .iter()
        .flat_map(|t| (0..3).map(move |k| (t[k].min(t[(k + 1) % 3]), t[k].max(t[(k + 1) % 3]))))
        .collect();
    edges.par_sort_unstable();
    let mut border = vec![false; vertices];
    for run in edges.chunk_by(|a, b| a == b) {
        if let [(a, b)] = run {
            for v in [*a, *b] {
                if let Some(slot) = border.get_mut(v as usize) {
                    *slot = true;
                }
            }
        }
    }
    border
}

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
    /// The topology of `mesh`, scaled by its unit (built in parallel, the same for any
    /// thread count).
    pub fn of(mesh: &Mesh) -> Topology {
        let n = mesh.positions.len();
        let positions_mm: Vec<Vec3> = mesh
            .positions
            .par_iter()
            .map(|p| *p * mesh.unit_mm)
            .collect();
        // The triangles around each vertex, in triangle order (a counting sort).
        let mut triangle_offsets = vec![0u32; n + 1];
        for t in mesh.triangles.iter() {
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
        let around =
            |v: usize| &triangles[triangle_offsets[v] as usize..triangle_offsets[v + 1] as usize];
        // Each vertex's area, summed over its triangles in triangle order.
        let vertex_area_mm2: Vec<f32> = (0..n)
            .into_par_iter()
            .map(|v| {
                around(v).iter().fold(0.0f32, |sum, &t| {
                    let [pa, pb, pc] = mesh.triangles[t as usize].map(|u| positions_mm[u as usize]);
                    sum + 0.5 * (pb - pa).cross(pc - pa).length() / 3.0
                })
            })
            .collect();
        // Neighbours: the other corners of the triangles around a vertex, ascending,
        // gathered in fixed chunks of vertices and joined in order.
        const CHUNK: usize = 4096;
        let rows: Vec<(Vec<u32>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (mut flat, mut counts) = (Vec::new(), Vec::with_capacity(CHUNK));
                let mut row: Vec<u32> = Vec::new();
                for v in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    row.clear();
                    for &t in around(v) {
                        row.extend(
                            mesh.triangles[t as usize]
                                .iter()
                                .filter(|&&u| u as usize != v),
                        );
                    }
                    row.sort_unstable();
                    row.dedup();
                    counts.push(row.len() as u32);
                    flat.extend_from_slice(&row);
                }
                (flat, counts)
            })
            .collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0u32);
        let mut neighbours = Vec::with_capacity(rows.iter().map(|r| r.0.len()).sum());
        for (flat, counts) in rows {
            neighbours.extend_from_slice(&flat);
            for c in counts {
                offsets.push(offsets[offsets.len() - 1] + c);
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

#[cfg(test)]
mod tests {
    use super::*;
    use visage_mesh::shapes::icosphere;

    #[test]
    fn neighbours_triangles_and_areas_match_a_plain_construction() {
        let mut mesh = icosphere(1.0, 3);
        mesh.unit_mm = 40.0;
        let t = Topology::of(&mesh);
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        let mut area = vec![0.0f32; mesh.positions.len()];
        for tri in mesh.triangles.iter() {
            for k in 0..3 {
                let (u, v) = (tri[k], tri[(k + 1) % 3]);
                pairs.extend([(u, v), (v, u)]);
            }
            let [a, b, c] = tri.map(|v| mesh.positions[v as usize] * 40.0);
            for v in tri {
                area[*v as usize] += 0.5 * (b - a).cross(c - a).length() / 3.0;
            }
        }
        pairs.sort_unstable();
        pairs.dedup();
        for v in 0..t.len() {
            let expected: Vec<u32> = pairs
                .iter()
                .filter(|p| p.0 as usize == v)
                .map(|p| p.1)
                .collect();
            assert_eq!(t.neighbours(v), &expected[..], "vertex {v}");
            assert!(t.triangles_around(v).windows(2).all(|w| w[0] < w[1]));
            assert!(
                t.triangles_around(v)
                    .iter()
                    .all(|&i| mesh.triangles[i as usize].contains(&(v as u32)))
            );
        }
        assert_eq!(t.vertex_area_mm2, area, "bit for bit, in triangle order");
    }
}
