use std::path::Path;

use rayon::prelude::*;

use glam::Vec3;

use super::error::{MeshError, MeshErrorKind};
use super::{LoadStats, Mesh, RawMesh, angle_weighted_normals, guess_unit_mm};

/// Validates a loaded mesh and brings it to the form the renderer expects: finite
/// coordinates, indices in range, coincident vertices welded, degenerate triangles
/// dropped (and counted), unit normals, and a guessed unit scale.
pub(crate) fn finish(path: &Path, raw: RawMesh) -> Result<Mesh, MeshError> {
    let RawMesh {
        warnings,
        positions,
        normals,
        triangles,
        corner_uvs,
        colours,
        materials,
        triangle_material,
        groups,
    } = raw;
    for (what, count, limit) in [
        ("vertices", positions.len(), super::MAX_VERTICES),
        ("triangles", triangles.len(), super::MAX_TRIANGLES),
    ] {
        if count > limit {
            return Err(MeshError::kind(
                path,
                MeshErrorKind::TooLarge { what, count, limit },
            ));
        }
    }
    if let Some(vertex) = positions.iter().position(|p| !p.is_finite()) {
        return Err(MeshError::kind(path, MeshErrorKind::NonFinite { vertex }));
    }
    if !colours.is_empty() && colours.len() != positions.len() {
        return Err(MeshError::new(
            path,
            format!(
                "the file gives {} vertex colours for {} vertices",
                colours.len(),
                positions.len()
            ),
        ));
    }
    if let Some(vertex) = colours.iter().position(|c| !c.is_finite()) {
        return Err(MeshError::new(
            path,
            format!("vertex {vertex} has a colour that is not a finite number"),
        ));
    }
    let vertex_count = positions.len();
    if let Some(&index) = triangles
        .iter()
        .flatten()
        .find(|&&i| i as usize >= vertex_count)
    {
        return Err(MeshError::kind(
            path,
            MeshErrorKind::IndexOutOfRange {
                index: u64::from(index),
                vertex_count,
            },
        ));
    }
    if triangles.is_empty() {
        return Err(MeshError::kind(path, MeshErrorKind::Empty));
    }

    // Weld vertices with bit-identical positions (loaders split them per group or UV seam).
    let file_normals = normals.len() == vertex_count && normals.iter().all(|n| n.is_finite());
    let Weld {
        remap,
        originals,
        twins,
    } = weld(&positions);
    let welded_positions: Vec<Vec3> = originals
        .par_iter()
        .map(|&i| positions[i as usize])
        .collect();
    let welded_vertices = vertex_count - welded_positions.len();
    // A welded vertex keeps the colour of its first copy (scanners colour per position,
    // so the copies agree), clamped to [0, 1] as an albedo must be.
    let vertex_colours: Option<Vec<Vec3>> = (!colours.is_empty()).then(|| {
        originals
            .par_iter()
            .map(|&i| colours[i as usize].clamp(Vec3::ZERO, Vec3::ONE))
            .collect()
    });
    // The file's normals summed per welded vertex, in vertex order.
    let mut normal_sums: Vec<Vec3> = if file_normals {
        originals
            .par_iter()
            .map(|&i| Vec3::ZERO + normals[i as usize])
            .collect()
    } else {
        vec![Vec3::ZERO; welded_positions.len()]
    };
    if file_normals {
        for &i in &twins {
            normal_sums[remap[i as usize] as usize] += normals[i as usize];
        }
    }

    // Drop degenerate triangles, keeping UVs, materials and groups aligned.
    let welded: Vec<Option<[u32; 3]>> = triangles
        .par_iter()
        .map(|tri| {
            let w = tri.map(|i| remap[i as usize]);
            let p = w.map(|i| welded_positions[i as usize]);
            let area2 = (p[1] - p[0]).cross(p[2] - p[0]).length_squared();
            let degenerate =
                w[0] == w[1] || w[1] == w[2] || w[0] == w[2] || area2 == 0.0 || !area2.is_finite();
            (!degenerate).then_some(w)
        })
        .collect();
    let mut new_groups = groups.clone();
    let mut dropped_degenerate = 0;
    let mut group_iter = 0usize;
    let dropped = welded.iter().enumerate().filter(|(_, w)| w.is_none());
    for (t, _) in dropped {
        while group_iter < groups.len()
            && t as u32 >= groups[group_iter].first_triangle + groups[group_iter].triangle_count
        {
            group_iter += 1;
        }
        dropped_degenerate += 1;
        if let Some(g) = new_groups.get_mut(group_iter) {
            g.triangle_count -= 1;
        }
    }
    let kept: Vec<[u32; 3]> = welded.par_iter().filter_map(|w| *w).collect();
    let kept_uvs: Option<Vec<[glam::Vec2; 3]>> = corner_uvs.as_ref().map(|uvs| {
        uvs.par_iter()
            .zip(&welded)
            .filter_map(|(uv, w)| w.map(|_| *uv))
            .collect()
    });
    let mut kept_material: Vec<u32> = welded
        .par_iter()
        .enumerate()
        .filter_map(|(t, w)| w.map(|_| triangle_material.get(t).copied().unwrap_or(0)))
        .collect();
    if kept.is_empty() {
        return Err(MeshError::kind(path, MeshErrorKind::Empty));
    }
    // Group ranges shift by the triangles dropped before them.
    let mut first = 0;
    for g in &mut new_groups {
        g.first_triangle = first;
        first += g.triangle_count;
    }
    new_groups.retain(|g| g.triangle_count > 0);

    let mut materials = materials;
    if materials.is_empty() {
        materials.push(super::SurfaceMaps {
            albedo_factor: Vec3::ONE,
            ..Default::default()
        });
    }
    let last_material = materials.len() as u32 - 1;
    for m in &mut kept_material {
        *m = (*m).min(last_material);
    }

    let normals_computed = !file_normals;
    // The file's normals where they are usable: computed ones only where they are not.
    let usable: Option<Vec<Vec3>> = file_normals
        .then(|| normal_sums.par_iter().map(|n| n.try_normalize()).collect())
        .flatten();
    let normals = if let Some(normals) = usable {
        normals
    } else if file_normals {
        let computed = angle_weighted_normals(&welded_positions, &kept);
        normal_sums
            .iter()
            .zip(&computed)
            .map(|(n, fallback)| n.try_normalize().unwrap_or(*fallback))
            .collect()
    } else {
        angle_weighted_normals(&welded_positions, &kept)
    };
    let unit_mm = guess_unit_mm(&welded_positions);
    Ok(Mesh {
        source: path.display().to_string(),
        positions: welded_positions,
        normals,
        triangles: kept.into(),
        corner_uvs: kept_uvs.map(Into::into),
        vertex_colours: vertex_colours.map(Into::into),
        materials,
        triangle_material: kept_material.into(),
        groups: new_groups,
        unit_mm,
        stats: LoadStats {
            dropped_degenerate,
            normals_computed,
            welded_vertices,
            warnings,
        },
    })
}

/// Vertices with bit-identical positions welded into one.
struct Weld {
    /// Per vertex, its welded vertex (numbered in order of first occurrence).
    remap: Vec<u32>,
    /// Per welded vertex, its first vertex.
    originals: Vec<u32>,
    /// The vertices that are not the first at their position, ascending.
    twins: Vec<u32>,
}

/// Welds `positions` by sorting their bit patterns in parallel rather than hashing
/// them: a hash map's random accesses were 130 ms of a 565k-vertex scan's load on one
/// thread, the sort a fraction of that on two.
fn weld(positions: &[Vec3]) -> Weld {
    let key = |p: Vec3| (p + Vec3::ZERO).to_array().map(f32::to_bits);
    let mut keyed: Vec<([u32; 3], u32)> = positions
        .par_iter()
        .enumerate()
        .map(|(i, p)| (key(*p), i as u32))
        .collect();
    keyed.par_sort_unstable();
    // Each vertex's first twin at its position (itself where it is the first).
    let mut first: Vec<u32> = (0..positions.len() as u32).into_par_iter().collect();
    let mut twins = Vec::new();
    for run in keyed.chunk_by(|a, b| a.0 == b.0) {
        for &(_, i) in &run[1..] {
            first[i as usize] = run[0].1;
            twins.push(i);
        }
    }
    twins.sort_unstable();
    let mut remap = Vec::with_capacity(positions.len());
    let mut originals = Vec::with_capacity(positions.len() - twins.len());
    for (i, &f) in first.iter().enumerate() {
        if f as usize == i {
            remap.push(originals.len() as u32);
            originals.push(f);
        } else {
            // Its first twin comes before it, so is numbered already.
            remap.push(remap[f as usize]);
        }
    }
    Weld {
        remap,
        originals,
        twins,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{MAX_TRIANGLES, MAX_VERTICES, MeshGroup};
    use glam::Vec2;

    #[test]
    fn meshes_past_the_bounds_are_refused_naming_the_count() {
        let path = Path::new("huge.obj");
        let too_many = |positions: usize, triangles: usize| {
            let raw = RawMesh {
                // Zeroed vectors are allocated lazily: no memory is touched.
                positions: vec![Vec3::ZERO; positions],
                triangles: vec![[0, 0, 0]; triangles],
                ..RawMesh::default()
            };
            finish(path, raw).expect_err("refused").to_string()
        };
        let vertices = too_many(MAX_VERTICES + 1, 1);
        assert!(
            vertices.contains("huge.obj")
                && vertices.contains(&format!("{} vertices", MAX_VERTICES + 1)),
            "{vertices}"
        );
        let triangles = too_many(3, MAX_TRIANGLES + 1);
        assert!(
            triangles.contains(&format!("more than the {MAX_TRIANGLES} Visage opens")),
            "{triangles}"
        );
    }

    #[test]
    fn coincident_vertices_weld_in_order_of_first_occurrence() {
        let (a, b, c, d) = (
            Vec3::new(0.0, 0.0, 0.0),
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.0, 1.0, 0.0),
            Vec3::new(0.0, 0.0, 1.0),
        );
        // Vertex 6 is b with a negative zero: the same point.
        let positions = vec![a, b, a, c, b, d, Vec3::new(1.0, -0.0, 0.0)];
        let normals = vec![
            Vec3::X,
            Vec3::Y,
            Vec3::Y,
            Vec3::Z,
            Vec3::Z,
            Vec3::X,
            Vec3::X,
        ];
        let raw = RawMesh {
            positions,
            normals,
            // The third becomes a-a-b once welded, so it is dropped.
            triangles: vec![[0, 1, 3], [2, 4, 5], [0, 2, 6], [6, 3, 5]],
            corner_uvs: Some((0..4).map(|t| [Vec2::splat(t as f32); 3]).collect()),
            triangle_material: vec![0, 0, 0, 0],
            groups: vec![
                MeshGroup {
                    name: "first".into(),
                    first_triangle: 0,
                    triangle_count: 3,
                },
                MeshGroup {
                    name: "second".into(),
                    first_triangle: 3,
                    triangle_count: 1,
                },
            ],
            ..RawMesh::default()
        };
        let mesh = finish(Path::new("twins.obj"), raw).expect("a mesh");
        assert_eq!(mesh.positions, vec![a, b, c, d]);
        assert_eq!(&*mesh.triangles, &[[0, 1, 2], [0, 1, 3], [1, 2, 3]]);
        let uvs: Vec<f32> = mesh
            .corner_uvs
            .expect("uvs")
            .iter()
            .map(|t| t[0].x)
            .collect();
        assert_eq!(uvs, vec![0.0, 1.0, 3.0]);
        assert_eq!(
            (mesh.stats.welded_vertices, mesh.stats.dropped_degenerate),
            (3, 1)
        );
        let counts: Vec<u32> = mesh.groups.iter().map(|g| g.triangle_count).collect();
        assert_eq!(counts, vec![2, 1]);
        // Each welded vertex's normal is the sum of its twins' normals, normalised.
        let expected = [
            (Vec3::X + Vec3::Y).normalize(),
            (Vec3::Y + Vec3::Z + Vec3::X).normalize(),
            Vec3::Z,
            Vec3::X,
        ];
        for (n, e) in mesh.normals.iter().zip(expected) {
            assert!(n.distance(e) < 1e-6, "{n} vs {e}");
        }
    }

    proptest::proptest! {
        #[test]
        fn welding_matches_a_hash_map_of_first_occurrences(
            picks in proptest::collection::vec(0usize..12, 3..200),
        ) {
            // Few distinct points, so most vertices have twins.
            let grid: Vec<Vec3> = (0..12)
                .map(|i| Vec3::new((i % 3) as f32, (i / 3 % 2) as f32, (i / 6) as f32))
                .collect();
            let positions: Vec<Vec3> = picks.iter().map(|&i| grid[i]).collect();
            let weld = weld(&positions);
            let mut first_at = std::collections::HashMap::new();
            let mut originals = Vec::new();
            let remap: Vec<u32> = positions
                .iter()
                .enumerate()
                .map(|(i, p)| {
                    *first_at.entry(p.to_array().map(f32::to_bits)).or_insert_with(|| {
                        originals.push(i as u32);
                        originals.len() as u32 - 1
                    })
                })
                .collect();
            let twins: Vec<u32> = (0..positions.len() as u32)
                .filter(|i| !originals.contains(i))
                .collect();
            proptest::prop_assert_eq!(weld.remap, remap);
            proptest::prop_assert_eq!(weld.originals, originals);
            proptest::prop_assert_eq!(weld.twins, twins);
        }
    }
}
