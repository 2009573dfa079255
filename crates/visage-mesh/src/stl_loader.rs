//! STL meshes, ASCII and binary, by `stl_io`. Every facet has its own three corners in
//! the file; the loader's weld (`validate::finish`) joins those at equal positions, so
//! normals and regions see one surface. Facet normals are not used: vertex normals are
//! computed from the welded surface.

use std::io::Cursor;
use std::path::Path;

use glam::Vec3;

use super::RawMesh;
use super::error::MeshError;

/// Bytes of a binary STL's header and of each of its facets.
const HEADER_BYTES: usize = 84;
const FACET_BYTES: usize = 50;

pub(crate) fn load(path: &Path, bytes: &[u8]) -> Result<RawMesh, MeshError> {
    let err = |message: String| MeshError::new(path, message);
    let binary_facets = bytes
        .get(80..HEADER_BYTES)
        .map(|count| u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as usize);
    let ascii = bytes.starts_with(b"solid ")
        && binary_facets.is_none_or(|n| {
            Some(bytes.len()) != n.checked_mul(FACET_BYTES).map(|b| b + HEADER_BYTES)
        });
    let mut copy;
    let source: &[u8] = if ascii {
        bytes
    } else {
        let facets = binary_facets.ok_or_else(|| {
            err(format!(
                "too short for an STL ({} bytes; a binary STL has an {HEADER_BYTES}-byte header)",
                bytes.len()
            ))
        })?;
        let expected = facets
            .saturating_mul(FACET_BYTES)
            .saturating_add(HEADER_BYTES);
        if bytes.len() < expected {
            return Err(err(format!(
                "the binary STL declares {facets} facets ({expected} bytes) but has {} bytes (truncated)",
                bytes.len()
            )));
        }
        if bytes.starts_with(b"solid ") {
            // A binary file whose header begins like an ASCII one (some CAD exporters
            // write so): stl_io would read it as ASCII, so its header is blanked.
            copy = bytes.to_vec();
            copy[..6].fill(b' ');
            &copy
        } else {
            bytes
        }
    };
    let mesh =
        stl_io::read_stl(&mut Cursor::new(source)).map_err(|e| err(format!("bad STL: {e}")))?;
    let mut triangles = Vec::with_capacity(mesh.faces.len());
    for face in &mesh.faces {
        let [a, b, c] = face.vertices;
        // Indices into the vertices stl_io returned with them.
        triangles.push([a as u32, b as u32, c as u32]);
    }
    Ok(RawMesh {
        warnings: Vec::new(),
        positions: mesh.vertices.iter().map(|v| Vec3::from(v.0)).collect(),
        normals: Vec::new(),
        triangle_material: vec![0; triangles.len()],
        triangles,
        corner_uvs: None,
        materials: Vec::new(),
        groups: Vec::new(),
    })
}
