use rustc_hash::FxHashMap;
use std::path::Path;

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
    let key = |p: Vec3| (p + Vec3::ZERO).to_array().map(f32::to_bits);
    // Fx rather than SipHash, which is slower on these small integer keys: the keys
    // come from the file, but a crafted one can only slow its own weld.
    let mut first_at: FxHashMap<[u32; 3], u32> =
        FxHashMap::with_capacity_and_hasher(vertex_count, Default::default());
    let mut remap = Vec::with_capacity(vertex_count);
    let mut welded_positions = Vec::with_capacity(vertex_count);
    let file_normals = normals.len() == vertex_count && normals.iter().all(|n| n.is_finite());
    let mut normal_sums = Vec::with_capacity(vertex_count);
    for (i, p) in positions.iter().enumerate() {
        let next = welded_positions.len() as u32;
        let id = *first_at.entry(key(*p)).or_insert(next);
        if id == next {
            welded_positions.push(*p);
            normal_sums.push(Vec3::ZERO);
        }
        if file_normals {
            normal_sums[id as usize] += normals[i];
        }
        remap.push(id);
    }
    let welded_vertices = vertex_count - welded_positions.len();

    // Drop degenerate triangles, keeping UVs, materials and groups aligned.
    let mut kept = Vec::with_capacity(triangles.len());
    let mut kept_uvs = corner_uvs
        .as_ref()
        .map(|_| Vec::with_capacity(triangles.len()));
    let mut kept_material = Vec::with_capacity(triangles.len());
    let mut new_groups = groups.clone();
    let mut dropped_degenerate = 0;
    let mut group_iter = 0usize;
    for (t, tri) in triangles.iter().enumerate() {
        while group_iter < groups.len()
            && t as u32 >= groups[group_iter].first_triangle + groups[group_iter].triangle_count
        {
            group_iter += 1;
        }
        let w = tri.map(|i| remap[i as usize]);
        let p = w.map(|i| welded_positions[i as usize]);
        let area2 = (p[1] - p[0]).cross(p[2] - p[0]).length_squared();
        if w[0] == w[1] || w[1] == w[2] || w[0] == w[2] || area2 == 0.0 || !area2.is_finite() {
            dropped_degenerate += 1;
            if let Some(g) = new_groups.get_mut(group_iter) {
                g.triangle_count -= 1;
            }
            continue;
        }
        kept.push(w);
        if let (Some(out), Some(uvs)) = (kept_uvs.as_mut(), corner_uvs.as_ref()) {
            out.push(uvs[t]);
        }
        kept_material.push(triangle_material.get(t).copied().unwrap_or(0));
    }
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
        .then(|| normal_sums.iter().map(|n| n.try_normalize()).collect())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::{MAX_TRIANGLES, MAX_VERTICES};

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
}
