//! STL meshes, ASCII and binary, by `stl_io`. Every facet has its own three corners in
//! the file; stl_io's indexing joins those at equal positions, so normals and regions
//! see one surface and `MAX_VERTICES` counts the surface's vertices, not three a facet
//! (handing the loader's weld the raw corners instead was 0.1 s faster on a 2.2M-facet
//! head but took 70 MB more and would refuse heads past 5.6M facets). Facet normals are
//! not used: vertex normals are computed from the welded surface.

use std::io::Cursor;
use std::path::Path;

use glam::Vec3;

use super::RawMesh;
use super::error::MeshError;

/// Bytes of a binary STL's header and of each of its facets.
const HEADER_BYTES: usize = 84;
const FACET_BYTES: usize = 50;

/// How stl_io is to read `bytes`: as they are, or a copy whose first line it takes.
enum Source {
    AsIs,
    /// A binary file whose header begins like an ASCII one (some CAD exporters write
    /// so), blanked; or an ASCII one whose `solid` line has no name, given one space.
    Copy(Vec<u8>),
}

pub(crate) fn load(path: &Path, bytes: &[u8]) -> Result<RawMesh, MeshError> {
    let err = |message: String| MeshError::new(path, message);
    let binary_facets = bytes
        .get(80..HEADER_BYTES)
        .map(|count| u32::from_le_bytes([count[0], count[1], count[2], count[3]]) as usize);
    let binary_len = binary_facets
        .and_then(|n| n.checked_mul(FACET_BYTES))
        .and_then(|b| b.checked_add(HEADER_BYTES));
    let solid = bytes.starts_with(b"solid") && bytes.get(5).is_none_or(|c| c.is_ascii_whitespace());
    let source = if solid && binary_len != Some(bytes.len()) {
        if bytes.get(5) == Some(&b' ') {
            Source::AsIs
        } else {
            Source::Copy([b"solid ", &bytes[5.min(bytes.len())..]].concat())
        }
    } else {
        let facets = binary_facets.ok_or_else(|| {
            err(format!(
                "too short for an STL ({} bytes; a binary STL has an {HEADER_BYTES}-byte header)",
                bytes.len()
            ))
        })?;
        let expected = binary_len.unwrap_or(usize::MAX);
        if bytes.len() < expected {
            return Err(err(format!(
                "the binary STL declares {facets} facets ({expected} bytes) but has {} bytes (truncated)",
                bytes.len()
            )));
        }
        if solid {
            let mut copy = bytes.to_vec();
            copy[..5].fill(b' ');
            Source::Copy(copy)
        } else {
            Source::AsIs
        }
    };
    let mut cursor = Cursor::new(match &source {
        Source::AsIs => bytes,
        Source::Copy(copy) => copy.as_slice(),
    });
    let mesh = stl_io::read_stl(&mut cursor).map_err(|e| err(format!("bad STL: {e}")))?;
    // Indices into the vertices stl_io returned with them; counts are bounded by the
    // file's size and checked against the limits by the loader.
    let triangles: Vec<[u32; 3]> = mesh
        .faces
        .iter()
        .map(|face| face.vertices.map(|v| v as u32))
        .collect();
    Ok(RawMesh {
        warnings: Vec::new(),
        positions: mesh.vertices.iter().map(|v| Vec3::from(v.0)).collect(),
        normals: Vec::new(),
        triangle_material: vec![0; triangles.len()],
        triangles,
        corner_uvs: None,
        colours: Vec::new(),
        materials: Vec::new(),
        groups: Vec::new(),
    })
}
