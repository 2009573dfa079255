//! Discrete mean curvature (cotangent Laplacian) and per-region statistics.

use glam::Vec3;
use serde::Serialize;

use super::{Labels, Region, Topology};
use visage_mesh::Mesh;

/// Mean curvature `H` per vertex, in 1/mm, from the cotangent Laplacian
/// `Δx = −2H·n` over a third of the surrounding area; `None` on the mesh's border,
/// where the estimate is meaningless.
pub fn mean_curvature(mesh: &Mesh, topology: &Topology) -> Vec<Option<f32>> {
    let p = &topology.positions_mm;
    let mut laplace = vec![Vec3::ZERO; p.len()];
    // Mixed Voronoi areas (Meyer et al. 2003): the Voronoi cell where the triangle is
    // not obtuse, half or a quarter of the triangle where it is.
    let mut area = vec![0.0f32; p.len()];
    for t in mesh.triangles.iter() {
        let [a, b, c] = t.map(|v| p[v as usize]);
        let whole = 0.5 * (b - a).cross(c - a).length();
        if whole <= f32::EPSILON {
            continue;
        }
        let corners = [(a, b, c), (b, c, a), (c, a, b)];
        let obtuse = corners
            .iter()
            .position(|&(o, u, v)| (u - o).dot(v - o) < 0.0);
        for (k, &(o, u, v)) in corners.iter().enumerate() {
            let share = match obtuse {
                Some(i) if i == k => whole / 2.0,
                Some(_) => whole / 4.0,
                None => {
                    // |ou|² cot(angle at v) + |ov|² cot(angle at u), over 8.
                    let cot = |x: Vec3, y: Vec3, z: Vec3| {
                        let (e, f) = (y - x, z - x);
                        e.dot(f) / e.cross(f).length().max(f32::EPSILON)
                    };
                    ((u - o).length_squared() * cot(v, o, u)
                        + (v - o).length_squared() * cot(u, o, v))
                        / 8.0
                }
            };
            area[t[k] as usize] += share;
        }
    }
    for t in mesh.triangles.iter() {
        for k in 0..3 {
            let (i, j, o) = (t[(k + 1) % 3], t[(k + 2) % 3], t[k]);
            let (pi, pj, po) = (p[i as usize], p[j as usize], p[o as usize]);
            let (u, v) = (pi - po, pj - po);
            let sin = u.cross(v).length();
            if sin <= f32::EPSILON {
                continue;
            }
            let cot = u.dot(v) / sin;
            laplace[i as usize] += cot * (pi - pj);
            laplace[j as usize] += cot * (pj - pi);
        }
    }
    let border = super::topology::border_vertices(&mesh.triangles, p.len());
    laplace
        .iter()
        .zip(&area)
        .zip(&border)
        .map(|((l, &a), &b)| (!b && a > 0.0).then(|| l.length() / (4.0 * a)))
        .collect()
}

/// One region's size and shape.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RegionStats {
    /// The region.
    pub region: Region,
    /// Vertices labelled with it.
    pub vertices: usize,
    /// Area of its triangles (majority label), cm².
    pub area_cm2: f64,
    /// Area-weighted mean of the mean curvature, 1/m.
    pub mean_curvature_per_m: f64,
    /// 95th percentile of the mean curvature, 1/m (robust "high" value).
    pub p95_curvature_per_m: f64,
    /// Largest mean curvature, 1/m.
    pub max_curvature_per_m: f64,
}

/// Statistics of every region (id order), from labels and per-vertex curvature.
pub fn region_stats(
    mesh: &Mesh,
    topology: &Topology,
    labels: &Labels,
    curvature: &[Option<f32>],
) -> Vec<RegionStats> {
    let mut area = [0.0f64; 8];
    for t in mesh.triangles.iter() {
        let [a, b, c] = t.map(|v| topology.positions_mm[v as usize]);
        area[labels.triangle(*t).id() as usize] += f64::from(0.5 * (b - a).cross(c - a).length());
    }
    let counts = labels.counts();
    Region::ALL
        .into_iter()
        .map(|region| {
            let mut values: Vec<(f32, f32)> = (0..labels.len())
                .filter(|&v| labels.get(v) == region)
                .filter_map(|v| {
                    curvature
                        .get(v)
                        .copied()
                        .flatten()
                        .map(|h| (h, topology.vertex_area_mm2[v]))
                })
                .collect();
            let weight: f64 = values.iter().map(|v| f64::from(v.1)).sum();
            let mean = if weight > 0.0 {
                values
                    .iter()
                    .map(|v| f64::from(v.0) * f64::from(v.1))
                    .sum::<f64>()
                    / weight
            } else {
                0.0
            };
            values.sort_by(|a, b| a.0.total_cmp(&b.0));
            let pick = |q: f64| {
                values
                    .get(((values.len() as f64 - 1.0) * q).round().max(0.0) as usize)
                    .map_or(0.0, |v| f64::from(v.0))
            };
            RegionStats {
                region,
                vertices: counts[region.id() as usize],
                area_cm2: area[region.id() as usize] / 100.0,
                mean_curvature_per_m: mean * 1000.0,
                p95_curvature_per_m: pick(0.95) * 1000.0,
                max_curvature_per_m: pick(1.0) * 1000.0,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use visage_mesh::shapes::icosphere;

    #[test]
    fn a_sphere_has_the_curvature_of_its_radius() {
        // Radius 1 unit of 50 mm: H = 1/50 mm = 20 per metre.
        let mut mesh = icosphere(1.0, 4);
        mesh.unit_mm = 50.0;
        let topology = Topology::of(&mesh);
        let h = mean_curvature(&mesh, &topology);
        for v in h.iter().flatten() {
            assert!((v * 1000.0 - 20.0).abs() < 0.4, "{}", v * 1000.0);
        }
        let labels =
            Labels::new(vec![2; mesh.positions.len()], mesh.positions.len()).expect("valid");
        let stats = region_stats(&mesh, &topology, &labels, &h);
        let forehead = stats[2];
        assert!((forehead.mean_curvature_per_m - 20.0).abs() < 0.3);
        // 4πr² = 314.16 cm² (a little less for the polyhedron).
        assert!(
            (forehead.area_cm2 - 314.16).abs() < 3.0,
            "{}",
            forehead.area_cm2
        );
        assert_eq!(stats[0].vertices, 0);
    }
}
