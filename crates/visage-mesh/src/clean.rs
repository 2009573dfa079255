//! Scan clean-up: what a clinician removes from a raw scan before analysis. Loose
//! islands (hair strands, scanner noise), triangles outside a region (the shoulders),
//! small holes (eyes, nostrils), and more triangles than the analysis needs
//! (simplified by meshoptimizer). Each step returns a new mesh and says what it changed.

use std::collections::HashMap;

use glam::{Vec2, Vec3};

use super::{Mesh, MeshGroup, angle_weighted_normal};

/// What one clean-up step did to a mesh.
#[derive(Clone, Debug, PartialEq)]
pub struct StepReport {
    /// The step's name ("islands", "crop", "holes", "simplify").
    pub step: &'static str,
    /// Vertices and triangles before the step.
    pub before: (usize, usize),
    /// Vertices and triangles after it.
    pub after: (usize, usize),
    /// What it found and changed, in a line.
    pub summary: String,
}

impl StepReport {
    fn new(step: &'static str, before: &Mesh, after: &Mesh, summary: String) -> StepReport {
        StepReport {
            step,
            before: (before.vertex_count(), before.triangle_count()),
            after: (after.vertex_count(), after.triangle_count()),
            summary,
        }
    }
}

/// The mesh of the triangles of `mesh` that `keep` marks, without the vertices no kept
/// triangle uses; `None` when it would keep no triangle. Per-vertex data (normals,
/// colours) and per-triangle data (corner UVs, materials, groups) follow.
pub fn keep_triangles(mesh: &Mesh, keep: &[bool]) -> Option<Mesh> {
    let kept: Vec<usize> = (0..mesh.triangle_count())
        .filter(|&t| keep.get(t).copied().unwrap_or(false))
        .collect();
    if kept.is_empty() {
        return None;
    }
    let triangles: Vec<[u32; 3]> = kept.iter().map(|&t| mesh.triangles[t]).collect();
    let corner_uvs = mesh
        .corner_uvs
        .as_ref()
        .map(|uvs| kept.iter().map(|&t| uvs[t]).collect());
    let triangle_material: Vec<u32> = kept
        .iter()
        .map(|&t| mesh.triangle_material.get(t).copied().unwrap_or(0))
        .collect();
    let groups = mesh
        .groups
        .iter()
        .filter_map(|g| {
            let range = g.first_triangle as usize..(g.first_triangle + g.triangle_count) as usize;
            let first = kept.partition_point(|&t| t < range.start);
            let end = kept.partition_point(|&t| t < range.end);
            (end > first).then(|| MeshGroup {
                name: g.name.clone(),
                first_triangle: first as u32,
                triangle_count: (end - first) as u32,
            })
        })
        .collect();
    Some(compact(
        mesh,
        triangles,
        corner_uvs,
        triangle_material,
        groups,
    ))
}

/// `mesh` with new triangles (over its vertices), dropping the vertices they do not
/// use and renumbering the rest in order.
fn compact(
    mesh: &Mesh,
    mut triangles: Vec<[u32; 3]>,
    corner_uvs: Option<Vec<[Vec2; 3]>>,
    triangle_material: Vec<u32>,
    groups: Vec<MeshGroup>,
) -> Mesh {
    let mut new_index = vec![u32::MAX; mesh.vertex_count()];
    let mut order = Vec::new();
    for v in triangles.iter().flatten() {
        if new_index[*v as usize] == u32::MAX {
            new_index[*v as usize] = 0;
        }
    }
    for (v, slot) in new_index.iter_mut().enumerate() {
        if *slot == 0 {
            *slot = order.len() as u32;
            order.push(v);
        }
    }
    for t in &mut triangles {
        *t = t.map(|v| new_index[v as usize]);
    }
    Mesh {
        source: mesh.source.clone(),
        positions: order.iter().map(|&v| mesh.positions[v]).collect(),
        normals: order.iter().map(|&v| mesh.normals[v]).collect(),
        vertex_colours: mesh
            .vertex_colours
            .as_ref()
            .map(|c| order.iter().map(|&v| c[v]).collect()),
        triangles: triangles.into(),
        corner_uvs: corner_uvs.map(Into::into),
        materials: mesh.materials.clone(),
        triangle_material: triangle_material.into(),
        groups,
        unit_mm: mesh.unit_mm,
        stats: mesh.stats.clone(),
    }
}

/// Each triangle's connected component (triangles sharing a vertex), numbered by size,
/// largest first (ties by first triangle), and each component's triangle count.
pub fn components(mesh: &Mesh) -> (Vec<u32>, Vec<usize>) {
    // Union-find over vertices; hand-written as it is a dozen lines on the mesh's own
    // arrays (a graph crate would need the edges copied into its own structure).
    let mut parent: Vec<u32> = (0..mesh.vertex_count() as u32).collect();
    fn root(parent: &mut [u32], mut v: u32) -> u32 {
        while parent[v as usize] != v {
            let up = parent[parent[v as usize] as usize];
            parent[v as usize] = up;
            v = up;
        }
        v
    }
    for &[a, b, c] in mesh.triangles.iter() {
        for (x, y) in [(a, b), (b, c)] {
            let (rx, ry) = (root(&mut parent, x), root(&mut parent, y));
            if rx != ry {
                parent[rx.max(ry) as usize] = rx.min(ry);
            }
        }
    }
    let mut id_of_root: HashMap<u32, usize> = HashMap::new();
    let mut sizes: Vec<usize> = Vec::new();
    let raw: Vec<usize> = mesh
        .triangles
        .iter()
        .map(|t| {
            let r = root(&mut parent, t[0]);
            let id = *id_of_root.entry(r).or_insert_with(|| {
                sizes.push(0);
                sizes.len() - 1
            });
            sizes[id] += 1;
            id
        })
        .collect();
    // Renumber largest first; a stable sort keeps first-seen order among equals.
    let mut by_size: Vec<usize> = (0..sizes.len()).collect();
    by_size.sort_by(|&a, &b| sizes[b].cmp(&sizes[a]));
    let mut rank = vec![0u32; sizes.len()];
    for (r, &c) in by_size.iter().enumerate() {
        rank[c] = r as u32;
    }
    let sorted_sizes = by_size.iter().map(|&c| sizes[c]).collect();
    (raw.into_iter().map(|c| rank[c]).collect(), sorted_sizes)
}

/// Drops the connected components smaller than `min_share` of the largest's triangles
/// (hair strands, loose scan noise); the largest always stays.
pub fn drop_islands(mesh: &Mesh, min_share: f32) -> (Mesh, StepReport) {
    let (component, sizes) = components(mesh);
    let largest = sizes.first().copied().unwrap_or(0);
    let keep_component: Vec<bool> = sizes
        .iter()
        .enumerate()
        .map(|(c, &n)| c == 0 || n as f32 >= min_share * largest as f32)
        .collect();
    let keep: Vec<bool> = component
        .iter()
        .map(|&c| keep_component[c as usize])
        .collect();
    let dropped = keep_component.iter().filter(|k| !**k).count();
    let out = keep_triangles(mesh, &keep).unwrap_or_else(|| mesh.clone());
    let summary = format!(
        "{} component{}; dropped {dropped} smaller than {:.1} % of the largest ({} triangles)",
        sizes.len(),
        if sizes.len() == 1 { "" } else { "s" },
        100.0 * min_share,
        mesh.triangle_count() - out.triangle_count()
    );
    let report = StepReport::new("islands", mesh, &out, summary);
    (out, report)
}

/// Keeps the triangles whose three corners `inside` accepts (positions in mesh units);
/// `None` when none would be kept.
pub fn crop(mesh: &Mesh, inside: impl Fn(Vec3) -> bool, why: &str) -> Option<(Mesh, StepReport)> {
    let inside_vertex: Vec<bool> = mesh.positions.iter().map(|p| inside(*p)).collect();
    let keep: Vec<bool> = mesh
        .triangles
        .iter()
        .map(|t| t.iter().all(|&v| inside_vertex[v as usize]))
        .collect();
    let out = keep_triangles(mesh, &keep)?;
    let summary = format!(
        "{why}: dropped {} triangles",
        mesh.triangle_count() - out.triangle_count()
    );
    let report = StepReport::new("crop", mesh, &out, summary);
    Some((out, report))
}

/// The mesh's boundary loops: chains of edges that only one triangle has, each as its
/// vertices in the order of those triangles' half-edges (so a triangle `(b, a, x)`
/// closes edge `a → b` with the mesh's winding). Vertices where the boundary meets
/// itself (more than one boundary edge leaves them) end the loops through them.
pub fn boundary_loops(mesh: &Mesh) -> Vec<Vec<u32>> {
    let mut half: HashMap<(u32, u32), u32> = HashMap::with_capacity(3 * mesh.triangle_count());
    for &[a, b, c] in mesh.triangles.iter() {
        for e in [(a, b), (b, c), (c, a)] {
            *half.entry(e).or_insert(0) += 1;
        }
    }
    let mut next: HashMap<u32, u32> = HashMap::new();
    let mut pinched: Vec<u32> = Vec::new();
    let mut border: Vec<(u32, u32)> = half
        .iter()
        .filter(|((a, b), n)| **n == 1 && !half.contains_key(&(*b, *a)))
        .map(|(e, _)| *e)
        .collect();
    // The map's order is random: the loops are found in vertex order.
    border.sort_unstable();
    for &(a, b) in &border {
        if next.insert(a, b).is_some() {
            pinched.push(a);
        }
    }
    pinched.sort_unstable();
    let mut seen: HashMap<u32, ()> = HashMap::new();
    let mut loops = Vec::new();
    for &(start, _) in &border {
        if seen.contains_key(&start) || pinched.binary_search(&start).is_ok() {
            continue;
        }
        let mut chain = vec![start];
        seen.insert(start, ());
        let mut v = start;
        let closed = loop {
            let Some(&n) = next.get(&v) else { break false };
            if n == start {
                break true;
            }
            if seen.contains_key(&n) || pinched.binary_search(&n).is_ok() {
                break false;
            }
            seen.insert(n, ());
            chain.push(n);
            v = n;
        };
        if closed && chain.len() >= 3 {
            loops.push(chain);
        }
    }
    loops
}

/// Fills each hole whose rim is at most `max_perimeter_mm` long with a fan from a new
/// vertex at the rim's centroid (its normal, colour and texture coordinate the rim's
/// mean): eyes and nostrils left open by a scanner, not the scan's outer edge.
pub fn fill_holes(mesh: &Mesh, max_perimeter_mm: f32) -> (Mesh, StepReport) {
    let loops = boundary_loops(mesh);
    let unit = mesh.unit_mm.max(f32::MIN_POSITIVE);
    let perimeter_mm = |l: &[u32]| -> f32 {
        (0..l.len())
            .map(|k| {
                let (a, b) = (l[k], l[(k + 1) % l.len()]);
                mesh.positions[a as usize].distance(mesh.positions[b as usize]) * unit
            })
            .sum()
    };
    let small: Vec<&Vec<u32>> = loops
        .iter()
        .filter(|l| perimeter_mm(l) <= max_perimeter_mm)
        .collect();
    let mut out = mesh.clone();
    if small.is_empty() {
        let summary = format!(
            "{} hole{} or open edge{}, none with a rim up to {max_perimeter_mm} mm",
            loops.len(),
            if loops.len() == 1 { "" } else { "s" },
            if loops.len() == 1 { "" } else { "s" }
        );
        let report = StepReport::new("holes", mesh, &out, summary);
        return (out, report);
    }
    // The corner UV and material of each rim edge, from the triangle that has it.
    let mut edge_of: HashMap<(u32, u32), (usize, usize)> = HashMap::new();
    for (t, tri) in mesh.triangles.iter().enumerate() {
        for k in 0..3 {
            edge_of.insert((tri[k], tri[(k + 1) % 3]), (t, k));
        }
    }
    let mut triangles = mesh.triangles.to_vec();
    let mut uvs = mesh.corner_uvs.as_ref().map(|u| u.to_vec());
    let mut materials = mesh.triangle_material.to_vec();
    let mut positions = std::mem::take(&mut out.positions);
    let mut normals = std::mem::take(&mut out.normals);
    let mut colours = out.vertex_colours.as_ref().map(|c| c.to_vec());
    let mut filled_mm = Vec::new();
    for rim in &small {
        let n = rim.len() as f32;
        let centre = rim.iter().map(|&v| positions[v as usize]).sum::<Vec3>() / n;
        let c = positions.len() as u32;
        positions.push(centre);
        let rim_normal = rim.iter().map(|&v| normals[v as usize]).sum::<Vec3>();
        normals.push(rim_normal.try_normalize().unwrap_or(Vec3::Z));
        if let Some(colours) = colours.as_mut() {
            let mean = rim.iter().map(|&v| colours[v as usize]).sum::<Vec3>() / n;
            colours.push(mean);
        }
        // Each rim edge a → b is closed by (b, a, c), with b's and a's UVs from the
        // triangle across the edge.
        let mut corner_uv: Vec<[Vec2; 3]> = Vec::new();
        let mut material = 0;
        for k in 0..rim.len() {
            let (a, b) = (rim[k], rim[(k + 1) % rim.len()]);
            triangles.push([b, a, c]);
            if let Some(&(t, j)) = edge_of.get(&(a, b)) {
                material = mesh.triangle_material.get(t).copied().unwrap_or(0);
                if let Some(u) = mesh.corner_uvs.as_ref() {
                    corner_uv.push([u[t][(j + 1) % 3], u[t][j], Vec2::ZERO]);
                }
            }
            materials.push(material);
        }
        if let Some(uvs) = uvs.as_mut() {
            let mean = corner_uv.iter().map(|c| c[0] + c[1]).sum::<Vec2>()
                / (2.0 * corner_uv.len().max(1) as f32);
            for c in &mut corner_uv {
                c[2] = mean;
            }
            corner_uv.resize(rim.len(), [mean; 3]);
            uvs.extend(corner_uv);
        }
        filled_mm.push(perimeter_mm(rim));
    }
    // The rim vertices' normals see their new triangles too: only theirs are
    // recomputed, from the triangles around each.
    let mut around: HashMap<u32, Vec<u32>> = small
        .iter()
        .flat_map(|l| l.iter().map(|&v| (v, Vec::new())))
        .collect();
    for (t, tri) in triangles.iter().enumerate() {
        for v in tri {
            if let Some(list) = around.get_mut(v) {
                list.push(t as u32);
            }
        }
    }
    for (v, list) in &around {
        normals[*v as usize] = angle_weighted_normal(&positions, &triangles, list, *v);
    }
    let added = triangles.len() - mesh.triangle_count();
    if let Some(last) = out.groups.last_mut() {
        last.triangle_count += added as u32;
    }
    out.positions = positions;
    out.normals = normals;
    out.vertex_colours = colours.map(Into::into);
    out.triangles = triangles.into();
    out.corner_uvs = uvs.map(Into::into);
    out.triangle_material = materials.into();
    filled_mm.sort_by(f32::total_cmp);
    let summary = format!(
        "filled {} of {} holes (rims {}–{} mm, up to {max_perimeter_mm} mm) with {added} triangles",
        small.len(),
        loops.len(),
        filled_mm.first().map_or(0.0, |m| m.round()),
        filled_mm.last().map_or(0.0, |m| m.round()),
    );
    let report = StepReport::new("holes", mesh, &out, summary);
    (out, report)
}

/// Simplifies `mesh` to about `target_triangles` by meshoptimizer's edge collapses
/// (a maintained C++ simplifier, through the `meshopt` crate), the scan's open edges
/// locked; texture seams stay seams, as the mesh is split at them for the collapse.
/// Vertices are a subset of the original's, so normals and colours are kept as they are.
pub fn simplify(mesh: &Mesh, target_triangles: usize) -> (Mesh, StepReport) {
    if target_triangles >= mesh.triangle_count() {
        let out = mesh.clone();
        let summary = format!(
            "already {} triangles, not above the target {target_triangles}",
            mesh.triangle_count()
        );
        let report = StepReport::new("simplify", mesh, &out, summary);
        return (out, report);
    }
    // Corners split by (vertex, UV): meshoptimizer keeps seams between split vertices
    // that share a position.
    let mut corner_vertex: HashMap<(u32, [u32; 2]), u32> = HashMap::new();
    let mut split: Vec<(u32, Vec2)> = Vec::new();
    let material_count = mesh.materials.len().max(1);
    let mut per_material: Vec<Vec<u32>> = vec![Vec::new(); material_count];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let m =
            (mesh.triangle_material.get(t).copied().unwrap_or(0) as usize).min(material_count - 1);
        for (k, &v) in tri.iter().enumerate() {
            let uv = mesh.corner_uvs.as_ref().map_or(Vec2::ZERO, |u| u[t][k]);
            let key = (v, uv.to_array().map(f32::to_bits));
            let index = *corner_vertex.entry(key).or_insert_with(|| {
                split.push((v, uv));
                split.len() as u32 - 1
            });
            per_material[m].push(index);
        }
    }
    let positions: Vec<[f32; 3]> = split
        .iter()
        .map(|(v, _)| mesh.positions[*v as usize].to_array())
        .collect();
    let mut triangles = Vec::new();
    let mut uvs = mesh.corner_uvs.as_ref().map(|_| Vec::new());
    let mut materials = Vec::new();
    let mut groups = Vec::new();
    let mut error = 0.0f32;
    for (m, part) in per_material.iter().enumerate() {
        if part.is_empty() {
            continue;
        }
        // Each material keeps its share of the target.
        let share = part.len() as f64 / (3.0 * mesh.triangle_count() as f64);
        let target = ((target_triangles as f64 * share).round() as usize).max(1) * 3;
        let mut part_error = 0.0f32;
        let kept = meshopt::simplify_decoder(
            part,
            &positions,
            target,
            f32::MAX,
            meshopt::SimplifyOptions::LockBorder,
            Some(&mut part_error),
        );
        error = error.max(part_error);
        let first = triangles.len() as u32;
        for c in kept.chunks_exact(3) {
            let corners = [c[0], c[1], c[2]].map(|i| split[i as usize]);
            let tri = corners.map(|(v, _)| v);
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] {
                continue;
            }
            triangles.push(tri);
            if let Some(uvs) = uvs.as_mut() {
                uvs.push(corners.map(|(_, uv)| uv));
            }
            materials.push(m as u32);
        }
        let name = mesh
            .materials
            .get(m)
            .map(|s| s.name.clone())
            .filter(|n| !n.is_empty())
            .unwrap_or_else(|| format!("material {m}"));
        groups.push(MeshGroup {
            name,
            first_triangle: first,
            triangle_count: triangles.len() as u32 - first,
        });
    }
    let (lo, hi) = mesh.bounds();
    let extent_mm = (hi - lo).max_element() * mesh.unit_mm;
    let out = compact(mesh, triangles, uvs, materials, groups);
    let summary = format!(
        "{} → {} triangles (target {target_triangles}), deviation up to {:.2} mm",
        mesh.triangle_count(),
        out.triangle_count(),
        error * extent_mm
    );
    let report = StepReport::new("simplify", mesh, &out, summary);
    (out, report)
}
