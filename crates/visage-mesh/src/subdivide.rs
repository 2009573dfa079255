//! Loop subdivision: each step splits every triangle into four and smooths the
//! positions, so a coarse face becomes a dense one whose surface and normals get
//! smoother, as a real dense scan's do. Benchmarks and tests use it to make faces of
//! 34k to 2.2M triangles from the embedded one.

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::{Mesh, MeshGroup, angle_weighted_normals};

/// One step of Loop subdivision (Loop 1987, with Warren's weights).
///
/// Vertex `v` of the input stays vertex `v` of the output (moved by the vertex rule), so
/// per-vertex data such as region labels carries over; each edge adds one vertex. Triangle
/// `t` becomes triangles `4t .. 4t + 4`, so groups and materials carry over too. Edges
/// with one triangle, or more than two, are creases: boundary rules keep the cut of a
/// face mask where it is. Corner UVs are split linearly; normals are recomputed.
pub fn loop_subdivide(mesh: &Mesh) -> Mesh {
    let edges = Edges::of(&mesh.triangles);
    let old = &mesh.positions;
    let n_old = old.len();

    // Edge points: 3/8 of each end and 1/8 of each opposite corner; midpoints on creases.
    let edge_points: Vec<Vec3> = (0..edges.count())
        .into_par_iter()
        .map(|e| {
            let [a, b] = edges.ends[e].map(|v| old[v as usize]);
            match edges.opposite[e] {
                [Some(c), Some(d)] => (a + b) * 0.375 + (old[c as usize] + old[d as usize]) * 0.125,
                _ => (a + b) * 0.5,
            }
        })
        .collect();

    // Vertex points from the neighbour sums; crease vertices follow their two crease
    // neighbours, and corners (any other number of crease edges) stay put.
    let mut ring_sum = vec![Vec3::ZERO; n_old];
    let mut valence = vec![0u32; n_old];
    let mut crease_sum = vec![Vec3::ZERO; n_old];
    let mut creases = vec![0u32; n_old];
    for (e, &[a, b]) in edges.ends.iter().enumerate() {
        let (a, b) = (a as usize, b as usize);
        ring_sum[a] += old[b];
        ring_sum[b] += old[a];
        valence[a] += 1;
        valence[b] += 1;
        if !matches!(edges.opposite[e], [Some(_), Some(_)]) {
            crease_sum[a] += old[b];
            crease_sum[b] += old[a];
            creases[a] += 1;
            creases[b] += 1;
        }
    }
    let mut positions: Vec<Vec3> = (0..n_old)
        .into_par_iter()
        .map(|v| match (creases[v], valence[v]) {
            (0, n) if n >= 3 => {
                let n = n as f32;
                let beta = if n > 3.0 { 3.0 / (8.0 * n) } else { 3.0 / 16.0 };
                old[v] * (1.0 - n * beta) + ring_sum[v] * beta
            }
            (2, _) => old[v] * 0.75 + crease_sum[v] * 0.125,
            _ => old[v],
        })
        .collect();
    positions.extend_from_slice(&edge_points);

    // Triangle t's corners and its edges' new vertices, in corner order.
    let edge_vertex = |t: usize, k: usize| n_old as u32 + edges.of_corner[3 * t + k];
    let triangles: Vec<[u32; 3]> = mesh
        .triangles
        .par_iter()
        .enumerate()
        .flat_map_iter(|(t, &[a, b, c])| {
            let (ab, bc, ca) = (edge_vertex(t, 0), edge_vertex(t, 1), edge_vertex(t, 2));
            [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
        })
        .collect();
    let corner_uvs = mesh.corner_uvs.as_ref().map(|uvs| {
        uvs.par_iter()
            .flat_map_iter(|&[a, b, c]| {
                let mid = |p: Vec2, q: Vec2| (p + q) * 0.5;
                let (ab, bc, ca) = (mid(a, b), mid(b, c), mid(c, a));
                [[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]
            })
            .collect::<Vec<_>>()
    });
    // An edge's new vertex takes the mean of its ends' colours.
    let vertex_colours = mesh.vertex_colours.as_ref().map(|colours| {
        let mut out = colours.to_vec();
        out.extend(
            edges
                .ends
                .iter()
                .map(|&[a, b]| (colours[a as usize] + colours[b as usize]) * 0.5),
        );
        out.into()
    });
    let normals = angle_weighted_normals(&positions, &triangles);
    Mesh {
        source: mesh.source.clone(),
        positions,
        normals,
        triangle_material: mesh
            .triangle_material
            .iter()
            .flat_map(|&m| [m; 4])
            .collect(),
        groups: mesh
            .groups
            .iter()
            .map(|g| MeshGroup {
                name: g.name.clone(),
                first_triangle: g.first_triangle * 4,
                triangle_count: g.triangle_count * 4,
            })
            .collect(),
        triangles: triangles.into(),
        corner_uvs: corner_uvs.map(Into::into),
        vertex_colours,
        materials: mesh.materials.clone(),
        unit_mm: mesh.unit_mm,
        stats: mesh.stats.clone(),
    }
}

/// Per-vertex data of a subdivided mesh from the coarse mesh's: old vertices keep their
/// value, and each edge's new vertex takes the value of the edge's lower-numbered end
/// (so region labels stay a partition of the surface).
pub fn subdivide_vertex_data<T: Copy>(mesh: &Mesh, data: &[T]) -> Vec<T> {
    let edges = Edges::of(&mesh.triangles);
    let mut out = data.to_vec();
    out.extend(edges.ends.iter().map(|&[a, _]| data[a as usize]));
    out
}

/// The undirected edges of a triangle list, found by sorting its half-edges (no hash
/// map, so the numbering is deterministic and the pass scales to millions of edges).
struct Edges {
    /// Both ends of each edge, lower index first.
    ends: Vec<[u32; 2]>,
    /// The corner opposite the edge in its first two triangles.
    opposite: Vec<[Option<u32>; 2]>,
    /// The edge of each triangle corner `3t + k`: the edge from corner k to k + 1.
    of_corner: Vec<u32>,
}

impl Edges {
    fn of(triangles: &[[u32; 3]]) -> Edges {
        let mut half: Vec<(u64, u32)> = triangles
            .par_iter()
            .enumerate()
            .flat_map_iter(|(t, tri)| {
                (0..3).map(move |k| {
                    let (a, b) = (tri[k], tri[(k + 1) % 3]);
                    let key = (u64::from(a.min(b)) << 32) | u64::from(a.max(b));
                    (key, (3 * t + k) as u32)
                })
            })
            .collect();
        half.par_sort_unstable();
        let mut ends = Vec::new();
        let mut opposite = Vec::new();
        let mut of_corner = vec![0u32; half.len()];
        let mut i = 0;
        while i < half.len() {
            let key = half[i].0;
            let id = ends.len() as u32;
            ends.push([(key >> 32) as u32, key as u32]);
            let mut opp = [None, None];
            let mut j = i;
            while j < half.len() && half[j].0 == key {
                let corner = half[j].1 as usize;
                of_corner[corner] = id;
                let (t, k) = (corner / 3, corner % 3);
                if j - i < 2 {
                    opp[j - i] = Some(triangles[t][(k + 2) % 3]);
                }
                j += 1;
            }
            // More than two triangles on one edge: a crease, like a boundary.
            if j - i > 2 {
                opp[1] = None;
            }
            opposite.push(opp);
            i = j;
        }
        Edges {
            ends,
            opposite,
            of_corner,
        }
    }

    fn count(&self) -> usize {
        self.ends.len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shapes::{fan, icosphere};

    #[test]
    fn a_closed_sphere_quadruples_and_stays_round() {
        let coarse = icosphere(1.0, 1);
        let fine = loop_subdivide(&coarse);
        assert_eq!(fine.triangle_count(), 4 * coarse.triangle_count());
        // V − E + F = 2 for a closed sphere, before and after.
        let e = fine.triangle_count() * 3 / 2;
        assert_eq!(fine.vertex_count() + fine.triangle_count() - e, 2);
        // Loop subdivision shrinks a convex mesh toward its limit surface, evenly.
        let radii: Vec<f32> = fine.positions.iter().map(|p| p.length()).collect();
        let (lo, hi) = radii
            .iter()
            .fold((f32::MAX, 0.0f32), |(lo, hi), &r| (lo.min(r), hi.max(r)));
        assert!(lo > 0.8 && hi <= 1.0 && hi - lo < 0.05, "radii {lo}..{hi}");
        for (p, n) in fine.positions.iter().zip(&fine.normals) {
            assert!(p.normalize().dot(*n) > 0.99);
        }
    }

    #[test]
    fn a_flat_fan_stays_flat_with_its_rim_on_the_rim() {
        let coarse = fan(1.0, 12);
        let fine = loop_subdivide(&loop_subdivide(&coarse));
        assert_eq!(fine.triangle_count(), 16 * 12);
        assert!(fine.positions.iter().all(|p| p.z == 0.0));
        assert!(fine.normals.iter().all(|n| (*n - Vec3::Z).length() < 1e-6));
        // The rim's own vertices move along the rim (crease rule): still within it.
        assert!(fine.positions.iter().all(|p| p.length() <= 1.0 + 1e-6));
        let uvs = fine.corner_uvs.as_ref().expect("fan has uvs");
        assert_eq!(uvs.len(), fine.triangle_count());
        assert_eq!(fine.groups[0].triangle_count, 16 * 12);
    }

    #[test]
    fn vertex_data_follows_the_vertices() {
        let coarse = icosphere(1.0, 0);
        let labels: Vec<u8> = (0..coarse.vertex_count() as u8).collect();
        let fine = loop_subdivide(&coarse);
        let fine_labels = subdivide_vertex_data(&coarse, &labels);
        assert_eq!(fine_labels.len(), fine.vertex_count());
        assert_eq!(&fine_labels[..12], &labels[..]);
        // Every new vertex's label is one of its edge's ends.
        for (t, tri) in coarse.triangles.iter().enumerate() {
            let child = fine.triangles[4 * t];
            let ab = child[1] as usize;
            let l = fine_labels[ab];
            assert!(l == labels[tri[0] as usize] || l == labels[tri[1] as usize]);
        }
    }
}
