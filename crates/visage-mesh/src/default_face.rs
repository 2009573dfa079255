//! The embedded default face, so Visage runs with no files at all.
//!
//! Derived from the CC0 MakeHuman hm08 base mesh by `tools/make_default_face.py`: head
//! and neck of the body group, eyeballs, teeth and helpers removed, eye openings
//! closed, a clean planar cut below the neck, quads triangulated. Units: decimetres.

use std::path::Path;
use std::sync::OnceLock;

use super::Mesh;

/// The OBJ text of the default face.
pub const DEFAULT_FACE_OBJ: &str = include_str!("../../../assets/default_face.obj");

/// Millimetres per unit of the default face (MakeHuman works in decimetres).
pub const DEFAULT_FACE_UNIT_MM: f32 = 100.0;

/// Name shown for the default face where a path would be.
pub const DEFAULT_FACE_NAME: &str = "default face (MakeHuman, CC0)";

/// For each vertex of the default face's OBJ text, in file order, the vertex of the
/// loaded mesh at its position: the loader numbers vertices as the faces first use
/// them, while data made from the file itself (the template's inner surfaces, the
/// benchmark faces' morph targets) is indexed in file order.
pub fn file_vertex_order() -> &'static [u32] {
    static ORDER: OnceLock<Vec<u32>> = OnceLock::new();
    ORDER.get_or_init(|| {
        let mesh = default_face();
        let index = super::VertexIndex::new(&mesh.positions);
        obj_file_positions(DEFAULT_FACE_OBJ)
            .into_iter()
            .map(|p| index.nearest(p).map_or(u32::MAX, |(v, _)| v as u32))
            .collect()
    })
}

/// The `v` lines of an OBJ text in file order (a coordinate that does not parse is NaN):
/// where data is indexed by the file's own vertex order, which loaders renumber.
pub fn obj_file_positions(text: &str) -> Vec<glam::Vec3> {
    text.lines()
        .filter_map(|l| l.strip_prefix("v "))
        .map(|l| {
            let mut c = l
                .split_whitespace()
                .map(|x| x.parse::<f32>().unwrap_or(f32::NAN));
            glam::Vec3::new(
                c.next().unwrap_or(f32::NAN),
                c.next().unwrap_or(f32::NAN),
                c.next().unwrap_or(f32::NAN),
            )
        })
        .collect()
}

/// The default face mesh, parsed once and cloned.
pub fn default_face() -> Mesh {
    static FACE: OnceLock<Mesh> = OnceLock::new();
    FACE.get_or_init(|| {
        let path = Path::new("default_face.obj");
        let mut mesh = Mesh::from_bytes(path, DEFAULT_FACE_OBJ.as_bytes())
            .unwrap_or_else(|e| panic!("the embedded default face is broken: {e}"));
        mesh.source = DEFAULT_FACE_NAME.to_string();
        mesh.unit_mm = DEFAULT_FACE_UNIT_MM;
        mesh
    })
    .clone()
}
