//! Procedural meshes with known geometry, for tests, benchmarks and demos.

use glam::{Vec2, Vec3};

use super::{LoadStats, Mesh, MeshGroup, SurfaceMaps};

/// A mesh of the given parts with one plain material, in millimetres.
pub(crate) fn assemble(
    name: &str,
    positions: Vec<Vec3>,
    normals: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
) -> Mesh {
    let count = triangles.len();
    Mesh {
        source: name.to_string(),
        positions,
        normals,
        triangle_material: vec![0; count].into(),
        groups: vec![MeshGroup {
            name: name.to_string(),
            first_triangle: 0,
            triangle_count: count as u32,
        }],
        triangles: triangles.into(),
        corner_uvs: None,
        vertex_colours: None,
        materials: vec![SurfaceMaps {
            albedo_factor: Vec3::ONE,
            ..Default::default()
        }],
        unit_mm: 1.0,
        stats: LoadStats::default(),
    }
}

/// A unit-radius icosphere with `subdivisions` levels (20·4ⁿ triangles) and exact
/// sphere normals at the vertices; `radius` scales it.
pub fn icosphere(radius: f32, subdivisions: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut positions: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut triangles: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..subdivisions {
        let mut midpoint = std::collections::HashMap::new();
        let mut mid = |a: u32, b: u32, positions: &mut Vec<Vec3>| -> u32 {
            *midpoint.entry((a.min(b), a.max(b))).or_insert_with(|| {
                positions.push(((positions[a as usize] + positions[b as usize]) * 0.5).normalize());
                positions.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(triangles.len() * 4);
        for [a, b, c] in triangles {
            let ab = mid(a, b, &mut positions);
            let bc = mid(b, c, &mut positions);
            let ca = mid(c, a, &mut positions);
            next.extend([[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        triangles = next;
    }
    let normals = positions.clone();
    let positions = positions.into_iter().map(|p| p * radius).collect();
    assemble("icosphere", positions, normals, triangles)
}

/// A flat regular polygon in the z = 0 plane, facing +Z, split into a fan of
/// `segments` triangles around its centre.
pub fn fan(radius: f32, segments: u32) -> Mesh {
    let mut positions = vec![Vec3::ZERO];
    for i in 0..segments {
        let a = std::f32::consts::TAU * i as f32 / segments as f32;
        positions.push(Vec3::new(a.cos(), a.sin(), 0.0) * radius);
    }
    let triangles = (0..segments)
        .map(|i| [0, 1 + i, 1 + (i + 1) % segments])
        .collect();
    let normals = vec![Vec3::Z; positions.len()];
    let mut mesh = assemble("fan", positions, normals, triangles);
    mesh.corner_uvs = Some(
        mesh.triangles
            .iter()
            .map(|t| {
                t.map(|v| {
                    Vec2::new(mesh.positions[v as usize].x, mesh.positions[v as usize].y)
                        / (2.0 * radius)
                        + 0.5
                })
            })
            .collect(),
    );
    mesh
}

/// The embedded default face after `steps` Loop subdivisions: 8,448·4ⁿ triangles (34k,
/// 135k, 540k, 2.2M), a stand-in for a dense clinical scan in tests and benchmarks.
pub fn dense_face(steps: u32) -> Mesh {
    let mut mesh = super::default_face::default_face();
    for _ in 0..steps {
        mesh = super::subdivide::loop_subdivide(&mesh);
    }
    if steps > 0 {
        mesh.source = format!("{} subdivided ×{}", mesh.source, 4u32.pow(steps));
    }
    mesh
}
