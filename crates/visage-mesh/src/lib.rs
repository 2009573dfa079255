//! Triangle meshes: the validated model every other Visage crate works on, its loaders
//! (OBJ, glTF/GLB, PLY, STL) and exports, clean-up steps (islands, crop, holes,
//! simplification), the embedded default face, and the colour transfer functions its
//! textures are decoded with.
//!
//! Vertices are the file's positions (welded where they coincide), so labels, sculpt
//! displacements and vertex counts refer to the surface, not to UV-seam copies; UVs are
//! kept per triangle corner.

mod error;
mod external;
mod gltf_loader;
/// Vertex normals computed from positions (angle-weighted).
mod normals;
mod obj_loader;
/// The parallel OBJ geometry parser that reproduces tobj's result.
mod obj_parse;
mod ply_loader;
mod stl_loader;
mod texture;
mod units;
mod validate;
mod vertex_index;
mod volume;

pub mod clean;
pub mod color;
pub mod default_face;
pub mod export;
pub mod shapes;
pub mod subdivide;

use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec3};

pub use error::{MeshError, MeshErrorKind};
pub use normals::{angle_weighted_normal, angle_weighted_normals};
pub use texture::Texture;
pub use units::guess_unit_mm;
pub use vertex_index::VertexIndex;
pub use volume::prism_volume_mm3;

/// A surface's texture maps; each is optional and sampled per pixel in every mode.
#[derive(Clone, Debug, Default)]
pub struct SurfaceMaps {
    /// Material name from the file, if any.
    pub name: String,
    /// Base colour (albedo) map, linear RGB.
    pub albedo: Option<Arc<Texture>>,
    /// Specular intensity map, linear; its red channel scales `ks`.
    pub specular: Option<Arc<Texture>>,
    /// Constant base-colour factor from the file (linear RGB), multiplied into the map.
    pub albedo_factor: Vec3,
}

/// A contiguous range of triangles that the file named (OBJ group or object, glTF mesh).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MeshGroup {
    /// The group's name in the file.
    pub name: String,
    /// First triangle of the group.
    pub first_triangle: u32,
    /// Number of triangles in the group.
    pub triangle_count: u32,
}

/// What the loader had to repair or compute, reported with the mesh.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LoadStats {
    /// Zero-area or repeated-index triangles that were dropped.
    pub dropped_degenerate: usize,
    /// True when the file had no usable normals and they were computed.
    pub normals_computed: bool,
    /// Number of file vertices merged into others because they had the same position.
    pub welded_vertices: usize,
    /// Problems that did not stop loading, e.g. a texture file that is missing.
    pub warnings: Vec<String>,
}

/// The most vertices a mesh may have: 16.8M (2²⁴), past the densest clinical scans
/// (1–2M) with room to subdivide one twice; about 1 GB of vertex data.
pub const MAX_VERTICES: usize = 1 << 24;
/// The most triangles a mesh may have: 33.5M (2²⁵).
pub const MAX_TRIANGLES: usize = 1 << 25;
/// The largest texture side in pixels (a 16384² map is 800 MB of linear texels).
pub const MAX_TEXTURE_SIDE: u32 = 16384;

/// A validated triangle mesh in its file's coordinates.
#[derive(Clone, Debug)]
pub struct Mesh {
    /// Where the mesh came from (a path, or a name for built-in meshes).
    pub source: String,
    /// Vertex positions in mesh units.
    pub positions: Vec<Vec3>,
    /// Unit-length vertex normals.
    pub normals: Vec<Vec3>,
    /// Counter-clockwise triangles (seen from outside), as vertex indices. Shared, like
    /// the other per-triangle data: an edited mesh moves vertices, not its topology.
    pub triangles: Arc<[[u32; 3]]>,
    /// Texture coordinates per triangle corner (image row 0 at v = 0), when the file has them.
    pub corner_uvs: Option<Arc<[[Vec2; 3]]>>,
    /// Per-vertex colour, linear RGB, when the file has it (a scanner's PLY, glTF
    /// `COLOR_0`, OBJ's `v x y z r g b`): the albedo, times the maps and factor.
    pub vertex_colours: Option<Arc<[Vec3]>>,
    /// Texture maps; `triangle_material` indexes into this.
    pub materials: Vec<SurfaceMaps>,
    /// Material index per triangle.
    pub triangle_material: Arc<[u32]>,
    /// Named triangle groups, in triangle order.
    pub groups: Vec<MeshGroup>,
    /// Millimetres per mesh unit.
    pub unit_mm: f32,
    /// What loading repaired.
    pub stats: LoadStats,
}

impl Mesh {
    /// Loads an OBJ, glTF, GLB, PLY or STL file, chosen by extension (and the GLB and
    /// PLY magic).
    pub fn load(path: &Path) -> Result<Mesh, MeshError> {
        // An OBJ is parsed while it is read, without the whole file in memory.
        if extension(path) == "obj"
            && let Some(raw) = contain_panics(path, "OBJ", || obj_loader::load_file(path))?
        {
            return validate::finish(path, raw);
        }
        let bytes = std::fs::read(path).map_err(|e| MeshError::io(path, e))?;
        Self::from_bytes(path, &bytes)
    }

    /// Parses a mesh from bytes already read from `path`; `path` names the format and
    /// the folder that external resources (MTL, textures, glTF buffers) are read from.
    pub fn from_bytes(path: &Path, bytes: &[u8]) -> Result<Mesh, MeshError> {
        let ext = extension(path);
        let raw = if bytes.starts_with(b"glTF") || ext == "glb" || ext == "gltf" {
            contain_panics(path, "glTF", || gltf_loader::load(path, bytes))?
        } else if ext == "obj" {
            contain_panics(path, "OBJ", || obj_loader::load(path, bytes))?
        } else if ext == "ply" || bytes.starts_with(b"ply\n") || bytes.starts_with(b"ply\r") {
            contain_panics(path, "PLY", || ply_loader::load(path, bytes))?
        } else if ext == "stl" {
            contain_panics(path, "STL", || stl_loader::load(path, bytes))?
        } else {
            return Err(MeshError::new(
                path,
                format!(
                    "unsupported file type '.{ext}' (expected .obj, .gltf, .glb, .ply or .stl)"
                ),
            ));
        };
        validate::finish(path, raw)
    }

    /// A mesh of `triangles` over `positions` (in units of `unit_mm` millimetres), with
    /// angle-weighted vertex normals and one plain material: for meshes made in code.
    pub fn from_triangles(
        name: &str,
        positions: Vec<Vec3>,
        triangles: Vec<[u32; 3]>,
        unit_mm: f32,
    ) -> Mesh {
        let normals = angle_weighted_normals(&positions, &triangles);
        let mut mesh = shapes::assemble(name, positions, normals, triangles);
        mesh.unit_mm = unit_mm;
        mesh
    }

    /// Number of vertices.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }

    /// Axis-aligned bounds of the positions, `(min, max)`.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        self.positions.iter().fold(
            (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
            |(lo, hi), p| (lo.min(*p), hi.max(*p)),
        )
    }
}

/// Runs a `format` reader, turning a panic inside it (a parsing crate's, which the
/// checks before it missed) into a malformed-file error: the last line of defence, so a
/// hostile file can never take the app or the CLI down.
fn contain_panics<T>(
    path: &Path,
    format: &str,
    read: impl FnOnce() -> Result<T, MeshError>,
) -> Result<T, MeshError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(read)).unwrap_or_else(|panic| {
        let why = panic
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| panic.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "no message".into());
        Err(MeshError::new(
            path,
            format!("the {format} reader failed on this file ({why})"),
        ))
    })
}

/// The file's extension in lower case; empty when it has none.
fn extension(path: &Path) -> String {
    path.extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default()
}

/// A mesh as a loader produced it, before validation, welding and normals.
#[derive(Debug, Default)]
pub(crate) struct RawMesh {
    pub warnings: Vec<String>,
    pub positions: Vec<Vec3>,
    /// Per-vertex normals from the file; empty when it had none.
    pub normals: Vec<Vec3>,
    /// Triangles; indices are not yet checked.
    pub triangles: Vec<[u32; 3]>,
    pub corner_uvs: Option<Vec<[Vec2; 3]>>,
    /// Per-vertex linear RGB colours from the file; empty when it had none.
    pub colours: Vec<Vec3>,
    pub materials: Vec<SurfaceMaps>,
    pub triangle_material: Vec<u32>,
    pub groups: Vec<MeshGroup>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panicking_reader_becomes_an_error_naming_the_file() {
        let path = Path::new("hostile.glb");
        let err = contain_panics::<()>(path, "glTF", || panic!("unreachable code"))
            .expect_err("an error");
        let text = err.to_string();
        assert!(text.contains("hostile.glb"), "{text}");
        assert!(
            text.contains("glTF reader failed") && text.contains("unreachable code"),
            "{text}"
        );
        let formatted = contain_panics::<()>(path, "OBJ", || panic!("index {} out of range", 7));
        assert!(
            formatted
                .expect_err("an error")
                .to_string()
                .contains("index 7 out of range")
        );
        assert_eq!(contain_panics(path, "OBJ", || Ok(3)).ok(), Some(3));
    }
}
