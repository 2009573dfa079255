//! PLY meshes (what Artec, EinScan, Shining3D and most phone scanners write): ASCII and
//! binary of either byte order, by `ply-rs-bw` (a maintained PLY parser whose typed
//! element interface reads a million vertices without a map each). Vertex position,
//! normal, colour (any numeric type, as sRGB) and texture coordinate, faces as index lists (polygons fanned), MeshLab's
//! per-face `texcoord` lists; other elements and properties are skipped.

use std::path::Path;

use glam::{Vec2, Vec3};
use ply_rs_bw::parser::{Parser, Reader};
use ply_rs_bw::ply::{
    BeginList, ElementDef, Encoding, Header, PropertyAccess, PropertyAccessResult, PropertyType,
    ScalarType,
};

use super::RawMesh;
use super::color::srgb_to_linear;
use super::error::MeshError;

/// A `vertex` element's properties that a mesh uses.
#[derive(Clone, Copy, Default)]
struct PlyVertex {
    position: [f32; 3],
    normal: [f32; 3],
    /// Which of nx, ny, nz were given.
    normal_parts: u8,
    uv: [f32; 2],
    uv_parts: u8,
    /// Red, green, blue as display (sRGB) values in [0, 1].
    colour: [f32; 3],
    /// Which of red, green, blue were given.
    colour_parts: u8,
}

impl PlyVertex {
    /// Sets property `name` to `value`; a colour component is divided by `full_scale`,
    /// the value that means full intensity in the property's type (255 for uchar, 1 for
    /// float).
    fn set(&mut self, name: &str, value: f32, full_scale: f32) -> PropertyAccessResult {
        match name {
            "x" => self.position[0] = value,
            "y" => self.position[1] = value,
            "z" => self.position[2] = value,
            "nx" | "normal_x" => self.set_normal(0, value),
            "ny" | "normal_y" => self.set_normal(1, value),
            "nz" | "normal_z" => self.set_normal(2, value),
            "u" | "s" | "texture_u" | "texture_s" => self.set_uv(0, value),
            "v" | "t" | "texture_v" | "texture_t" => self.set_uv(1, value),
            "red" | "diffuse_red" | "r" => self.set_colour(0, value / full_scale),
            "green" | "diffuse_green" | "g" => self.set_colour(1, value / full_scale),
            "blue" | "diffuse_blue" | "b" => self.set_colour(2, value / full_scale),
            _ => return PropertyAccessResult::Ignored,
        }
        PropertyAccessResult::Set
    }

    fn set_normal(&mut self, axis: usize, value: f32) {
        self.normal[axis] = value;
        self.normal_parts |= 1 << axis;
    }

    fn set_colour(&mut self, channel: usize, value: f32) {
        self.colour[channel] = value;
        self.colour_parts |= 1 << channel;
    }

    fn set_uv(&mut self, axis: usize, value: f32) {
        self.uv[axis] = value;
        self.uv_parts |= 1 << axis;
    }
}

/// Every scalar type a vertex property may have, as f32 (doubles rounded, as the mesh
/// keeps f32 positions).
impl PropertyAccess for PlyVertex {
    fn new() -> Self {
        PlyVertex::default()
    }
    fn set_char(&mut self, name: &str, value: i8) -> PropertyAccessResult {
        self.set(name, f32::from(value), 127.0)
    }
    fn set_uchar(&mut self, name: &str, value: u8) -> PropertyAccessResult {
        self.set(name, f32::from(value), 255.0)
    }
    fn set_short(&mut self, name: &str, value: i16) -> PropertyAccessResult {
        self.set(name, f32::from(value), 32767.0)
    }
    fn set_ushort(&mut self, name: &str, value: u16) -> PropertyAccessResult {
        self.set(name, f32::from(value), 65535.0)
    }
    fn set_int(&mut self, name: &str, value: i32) -> PropertyAccessResult {
        self.set(name, value as f32, 255.0)
    }
    fn set_uint(&mut self, name: &str, value: u32) -> PropertyAccessResult {
        self.set(name, value as f32, 255.0)
    }
    fn set_float(&mut self, name: &str, value: f32) -> PropertyAccessResult {
        self.set(name, value, 1.0)
    }
    fn set_double(&mut self, name: &str, value: f64) -> PropertyAccessResult {
        self.set(name, value as f32, 1.0)
    }
}

/// A `face` element: its vertex indices (any integer type, negative ones kept to be
/// refused) and MeshLab's per-corner texture coordinates.
#[derive(Default)]
struct PlyFace {
    indices: Vec<i64>,
    texcoord: Vec<f32>,
}

fn is_indices(name: &str) -> bool {
    matches!(name, "vertex_indices" | "vertex_index")
}

impl PlyFace {
    fn set_indices(
        &mut self,
        name: &str,
        values: impl Iterator<Item = i64>,
    ) -> PropertyAccessResult {
        if !is_indices(name) {
            return PropertyAccessResult::Ignored;
        }
        self.indices.clear();
        self.indices.extend(values);
        PropertyAccessResult::Set
    }

    fn set_texcoord(
        &mut self,
        name: &str,
        values: impl Iterator<Item = f32>,
    ) -> PropertyAccessResult {
        if name != "texcoord" {
            return PropertyAccessResult::Ignored;
        }
        self.texcoord.clear();
        self.texcoord.extend(values);
        PropertyAccessResult::Set
    }
}

impl PropertyAccess for PlyFace {
    fn new() -> Self {
        PlyFace::default()
    }
    fn set_list_char(&mut self, name: &str, value: Vec<i8>) -> PropertyAccessResult {
        self.set_indices(name, value.into_iter().map(i64::from))
    }
    fn set_list_uchar(&mut self, name: &str, value: Vec<u8>) -> PropertyAccessResult {
        self.set_indices(name, value.into_iter().map(i64::from))
    }
    fn set_list_short(&mut self, name: &str, value: Vec<i16>) -> PropertyAccessResult {
        self.set_indices(name, value.into_iter().map(i64::from))
    }
    fn set_list_ushort(&mut self, name: &str, value: Vec<u16>) -> PropertyAccessResult {
        self.set_indices(name, value.into_iter().map(i64::from))
    }
    fn set_list_int(&mut self, name: &str, value: Vec<i32>) -> PropertyAccessResult {
        self.set_indices(name, value.into_iter().map(i64::from))
    }
    fn set_list_uint(&mut self, name: &str, value: Vec<u32>) -> PropertyAccessResult {
        self.set_indices(name, value.into_iter().map(i64::from))
    }
    fn set_list_float(&mut self, name: &str, value: Vec<f32>) -> PropertyAccessResult {
        self.set_texcoord(name, value.into_iter())
    }
    fn set_list_double(&mut self, name: &str, value: Vec<f64>) -> PropertyAccessResult {
        self.set_texcoord(name, value.into_iter().map(|v| v as f32))
    }
    // Texture coordinates straight into the face's list.
    fn begin_list_float(&mut self, name: &str, _len: usize) -> BeginList<'_, f32> {
        if name == "texcoord" {
            BeginList::Fill(&mut self.texcoord)
        } else {
            BeginList::UseSetter
        }
    }
}

/// An element neither a vertex nor a face: read past, nothing kept.
struct Skipped;

impl PropertyAccess for Skipped {
    fn new() -> Self {
        Skipped
    }
}

/// Bytes of one scalar of `kind` in a binary body.
fn scalar_bytes(kind: &ScalarType) -> usize {
    match kind {
        ScalarType::Char | ScalarType::UChar => 1,
        ScalarType::Short | ScalarType::UShort => 2,
        ScalarType::Int | ScalarType::UInt | ScalarType::Float => 4,
        ScalarType::Double => 8,
    }
}

/// The fewest bytes one `element` takes in a body of `encoding`: each scalar's size
/// (binary) or a digit and a separator (ASCII); a list at least its count.
fn min_element_bytes(element: &ElementDef, encoding: &Encoding) -> usize {
    element
        .properties
        .values()
        .map(|p| match (encoding, &p.data_type) {
            (Encoding::Ascii, _) => 2,
            (_, PropertyType::Scalar(kind)) => scalar_bytes(kind),
            (_, PropertyType::List(count, _)) => scalar_bytes(count),
        })
        .sum::<usize>()
        .max(1)
}

/// The length of the header, through `end_header` and its line break.
fn header_len(bytes: &[u8]) -> Option<usize> {
    let marker = b"end_header";
    let at = bytes.windows(marker.len()).position(|w| w == marker)? + marker.len();
    let rest = &bytes[at..];
    let newline = if rest.starts_with(b"\r\n") {
        2
    } else {
        usize::from(rest.starts_with(b"\n") || rest.starts_with(b"\r"))
    };
    Some(at + newline)
}

pub(crate) fn load(path: &Path, bytes: &[u8]) -> Result<RawMesh, MeshError> {
    let err = |message: String| MeshError::new(path, message);
    if !bytes.starts_with(b"ply") {
        return Err(err("not a PLY file (it does not begin with 'ply')".into()));
    }
    let body_len = header_len(bytes)
        .map(|at| bytes.len() - at)
        .ok_or_else(|| err("the PLY header has no 'end_header'".into()))?;
    let mut reader = Reader::new(bytes);
    let header: Header = Parser::<Skipped>::new()
        .read_header(&mut reader)
        .map_err(|e| err(format!("bad PLY header: {e}")))?;
    if !header.elements.contains_key("face") {
        return Err(err(
            "the PLY has no faces (a point cloud?): Visage shades triangle meshes".into(),
        ));
    }
    // Refuse counts the body cannot hold before anything is allocated for them.
    let mut needed = 0usize;
    for element in header.elements.values() {
        let least = element
            .count
            .saturating_mul(min_element_bytes(element, &header.encoding));
        needed = needed.saturating_add(least);
        if needed > body_len {
            return Err(err(format!(
                "the header declares {} '{}' elements, more than the {body_len} bytes after it can hold (truncated or corrupt)",
                element.count, element.name
            )));
        }
    }
    let (mut vertices, mut faces) = (Vec::new(), Vec::new());
    for element in header.elements.values() {
        let read =
            |e: ply_rs_bw::parser::ParseError| err(format!("bad PLY '{}' data: {e}", element.name));
        match element.name.as_str() {
            "vertex" => {
                vertices = Parser::<PlyVertex>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(read)?;
            }
            "face" => {
                faces = Parser::<PlyFace>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(read)?;
            }
            _ => {
                Parser::<Skipped>::new()
                    .read_payload_for_element(&mut reader, element, &header)
                    .map_err(read)?;
            }
        }
    }
    assemble(path, &vertices, &faces)
}

/// The raw mesh of a PLY's vertices and faces: polygons fanned from their first
/// corner, corner texture coordinates from MeshLab's `texcoord` or the vertices' own.
fn assemble(path: &Path, vertices: &[PlyVertex], faces: &[PlyFace]) -> Result<RawMesh, MeshError> {
    let mut warnings = Vec::new();
    let vertex_count = vertices.len() as i64;
    let mut triangles = Vec::new();
    let face_uvs = faces.iter().any(|f| !f.texcoord.is_empty());
    let vertex_uvs = !face_uvs && vertices.first().is_some_and(|v| v.uv_parts == 3);
    let mut corner_uvs = (face_uvs || vertex_uvs).then(Vec::new);
    let mut small_faces = 0usize;
    for (f, face) in faces.iter().enumerate() {
        if let Some(&bad) = face.indices.iter().find(|&&i| i < 0 || i >= vertex_count) {
            return Err(MeshError::new(
                path,
                format!("face {f} names vertex {bad}, but the file has {vertex_count} vertices"),
            ));
        }
        if face.indices.len() < 3 {
            small_faces += 1;
            continue;
        }
        // In range of a u32: checked against the vertex count above.
        let corner = |k: usize| face.indices[k] as u32;
        let uv = |k: usize| -> Vec2 {
            if face_uvs {
                match face.texcoord.get(2 * k..2 * k + 2) {
                    Some(&[u, v]) => Vec2::new(u, 1.0 - v),
                    _ => Vec2::ZERO,
                }
            } else {
                let [u, v] = vertices[face.indices[k] as usize].uv;
                Vec2::new(u, 1.0 - v)
            }
        };
        for k in 1..face.indices.len() - 1 {
            triangles.push([corner(0), corner(k), corner(k + 1)]);
            if let Some(uvs) = corner_uvs.as_mut() {
                uvs.push([uv(0), uv(k), uv(k + 1)]);
            }
        }
    }
    if small_faces > 0 {
        warnings.push(format!(
            "{small_faces} faces with fewer than 3 corners skipped"
        ));
    }
    let colours = if vertices.first().is_some_and(|v| v.colour_parts == 7) {
        vertices
            .iter()
            .map(|v| Vec3::from(v.colour.map(srgb_to_linear)))
            .collect()
    } else {
        Vec::new()
    };
    let normals = if vertices.first().is_some_and(|v| v.normal_parts == 7) {
        vertices.iter().map(|v| Vec3::from(v.normal)).collect()
    } else {
        Vec::new()
    };
    Ok(RawMesh {
        warnings,
        positions: vertices.iter().map(|v| Vec3::from(v.position)).collect(),
        normals,
        triangle_material: vec![0; triangles.len()],
        triangles,
        corner_uvs,
        colours,
        materials: Vec::new(),
        groups: Vec::new(),
    })
}
