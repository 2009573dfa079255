//! Writing meshes: OBJ, glTF 2.0 with its buffer embedded as a data URI, binary PLY
//! and binary STL; vertex colours go wherever the format carries them (not STL).

use std::fmt::Write as _;
use std::io;
use std::path::Path;

use base64::Engine as _;
use glam::Vec3;
use serde_json::json;

use super::Mesh;
use super::color::{Srgb8Table, linear_to_srgb};

/// A linear colour as the display (sRGB) values in [0, 1] that files store.
fn display_rgb(c: Vec3) -> [f32; 3] {
    c.to_array().map(linear_to_srgb)
}

/// The mesh as OBJ text: positions (with MeshLab's `r g b` after them when the mesh has
/// vertex colours), normals, corner UVs when present, triangles.
pub fn obj_text(mesh: &Mesh) -> String {
    let mut s = String::with_capacity(mesh.vertex_count() * 80);
    let _ = writeln!(
        s,
        "# written by Visage; units: {} mm per unit",
        mesh.unit_mm
    );
    if let Some(colours) = &mesh.vertex_colours {
        for (p, c) in mesh.positions.iter().zip(colours.iter()) {
            let [r, g, b] = display_rgb(*c);
            let _ = writeln!(s, "v {} {} {} {r} {g} {b}", p.x, p.y, p.z);
        }
    } else {
        for p in &mesh.positions {
            let _ = writeln!(s, "v {} {} {}", p.x, p.y, p.z);
        }
    }
    for n in &mesh.normals {
        let _ = writeln!(s, "vn {} {} {}", n.x, n.y, n.z);
    }
    if let Some(uvs) = &mesh.corner_uvs {
        for c in uvs.iter().flatten() {
            let _ = writeln!(s, "vt {} {}", c.x, 1.0 - c.y);
        }
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = tri.map(|v| v + 1);
        if mesh.corner_uvs.is_some() {
            let k = 3 * t as u32 + 1;
            let _ = writeln!(s, "f {a}/{k}/{a} {b}/{}/{b} {c}/{}/{c}", k + 1, k + 2);
        } else {
            let _ = writeln!(s, "f {a}//{a} {b}//{b} {c}//{c}");
        }
    }
    s
}

/// The mesh as a self-contained glTF 2.0 document (one buffer, as a base64 data URI).
pub fn gltf_text(mesh: &Mesh) -> String {
    let (mut doc, bytes) = gltf_document(mesh);
    doc["buffers"][0]["uri"] = json!(format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(&bytes)
    ));
    doc.to_string()
}

/// The mesh as binary glTF (GLB): a JSON chunk and a BIN chunk.
pub fn glb_bytes(mesh: &Mesh) -> Vec<u8> {
    let (doc, mut bin) = gltf_document(mesh);
    let mut json_chunk = doc.to_string().into_bytes();
    while json_chunk.len() % 4 != 0 {
        json_chunk.push(b' ');
    }
    while bin.len() % 4 != 0 {
        bin.push(0);
    }
    let total = 12 + 8 + json_chunk.len() + 8 + bin.len();
    let mut out = Vec::with_capacity(total);
    out.extend_from_slice(b"glTF");
    out.extend_from_slice(&2u32.to_le_bytes());
    out.extend_from_slice(&(total as u32).to_le_bytes());
    out.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
    out.extend_from_slice(b"JSON");
    out.extend_from_slice(&json_chunk);
    out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
    out.extend_from_slice(b"BIN\0");
    out.extend_from_slice(&bin);
    out
}

/// The glTF JSON (buffer 0 without a URI) and the bytes of buffer 0. Vertices are
/// written per triangle corner when the mesh has UVs, as glTF has no separate UV
/// indices.
fn gltf_document(mesh: &Mesh) -> (serde_json::Value, Vec<u8>) {
    let corner = |t: usize, k: usize| mesh.triangles[t][k] as usize;
    let split = mesh.corner_uvs.is_some();
    let (positions, normals): (Vec<Vec3>, Vec<Vec3>) = if split {
        (0..mesh.triangle_count())
            .flat_map(|t| (0..3).map(move |k| corner(t, k)))
            .map(|v| (mesh.positions[v], mesh.normals[v]))
            .unzip()
    } else {
        (mesh.positions.clone(), mesh.normals.clone())
    };
    let colours: Option<Vec<Vec3>> = mesh.vertex_colours.as_ref().map(|c| {
        if split {
            (0..mesh.triangle_count())
                .flat_map(|t| (0..3).map(move |k| corner(t, k)))
                .map(|v| c[v])
                .collect()
        } else {
            c.to_vec()
        }
    });
    let indices: Vec<u32> = if split {
        (0..3 * mesh.triangle_count() as u32).collect()
    } else {
        mesh.triangles.iter().flatten().copied().collect()
    };
    let mut bytes: Vec<u8> = Vec::new();
    let push_f32 = |v: f32, bytes: &mut Vec<u8>| bytes.extend_from_slice(&v.to_le_bytes());
    for p in &positions {
        for c in p.to_array() {
            push_f32(c, &mut bytes);
        }
    }
    let normals_offset = bytes.len();
    for n in &normals {
        for c in n.to_array() {
            push_f32(c, &mut bytes);
        }
    }
    let uv_offset = bytes.len();
    if let Some(uvs) = &mesh.corner_uvs {
        for c in uvs.iter().flatten() {
            push_f32(c.x, &mut bytes);
            push_f32(c.y, &mut bytes);
        }
    }
    let colour_offset = bytes.len();
    for c in colours.iter().flatten() {
        for v in c.to_array() {
            push_f32(v, &mut bytes);
        }
    }
    let index_offset = bytes.len();
    for i in &indices {
        bytes.extend_from_slice(&i.to_le_bytes());
    }
    let (lo, hi) = positions.iter().fold(
        (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    );
    let n = positions.len();
    let mut views = vec![
        json!({"buffer": 0, "byteOffset": 0, "byteLength": normals_offset, "target": 34962}),
        json!({"buffer": 0, "byteOffset": normals_offset, "byteLength": uv_offset - normals_offset, "target": 34962}),
    ];
    let mut accessors = vec![
        json!({"bufferView": 0, "componentType": 5126, "count": n, "type": "VEC3",
               "min": lo.to_array(), "max": hi.to_array()}),
        json!({"bufferView": 1, "componentType": 5126, "count": n, "type": "VEC3"}),
    ];
    let mut attributes = json!({"POSITION": 0, "NORMAL": 1});
    if split {
        views.push(json!({"buffer": 0, "byteOffset": uv_offset, "byteLength": colour_offset - uv_offset, "target": 34962}));
        accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5126, "count": n, "type": "VEC2"}));
        attributes["TEXCOORD_0"] = json!(accessors.len() - 1);
    }
    if colours.is_some() {
        // COLOR_0 is linear by the specification, as the mesh keeps it.
        views.push(json!({"buffer": 0, "byteOffset": colour_offset, "byteLength": index_offset - colour_offset, "target": 34962}));
        accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5126, "count": n, "type": "VEC3"}));
        attributes["COLOR_0"] = json!(accessors.len() - 1);
    }
    views.push(json!({"buffer": 0, "byteOffset": index_offset, "byteLength": bytes.len() - index_offset, "target": 34963}));
    accessors.push(json!({"bufferView": views.len() - 1, "componentType": 5125, "count": indices.len(), "type": "SCALAR"}));
    let doc = json!({
        "asset": {"version": "2.0", "generator": "Visage"},
        "scene": 0,
        "scenes": [{"nodes": [0]}],
        "nodes": [{"mesh": 0, "name": "face"}],
        "meshes": [{"name": "face", "primitives": [{"attributes": attributes, "indices": accessors.len() - 1, "mode": 4}]}],
        "buffers": [{"byteLength": bytes.len()}],
        "bufferViews": views,
        "accessors": accessors,
    });
    (doc, bytes)
}

/// The mesh as binary little-endian PLY: positions and normals per vertex (and uchar
/// sRGB `red green blue` when the mesh has vertex colours), faces as index lists with
/// MeshLab's per-corner `texcoord` list when the mesh has UVs.
pub fn ply_bytes(mesh: &Mesh) -> Vec<u8> {
    let uvs = mesh.corner_uvs.as_deref();
    let colours = mesh.vertex_colours.as_deref();
    let mut header = format!(
        "ply\nformat binary_little_endian 1.0\ncomment written by Visage; units: {} mm per unit\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\nproperty float nz\n",
        mesh.unit_mm,
        mesh.vertex_count(),
    );
    if colours.is_some() {
        header.push_str("property uchar red\nproperty uchar green\nproperty uchar blue\n");
    }
    header.push_str(&format!(
        "element face {}\nproperty list uchar int vertex_indices\n",
        mesh.triangle_count()
    ));
    if uvs.is_some() {
        header.push_str("property list uchar float texcoord\n");
    }
    header.push_str("end_header\n");
    let face_bytes = 13 + if uvs.is_some() { 25 } else { 0 };
    let mut bytes = Vec::with_capacity(
        header.len() + mesh.vertex_count() * 24 + mesh.triangle_count() * face_bytes,
    );
    bytes.extend_from_slice(header.as_bytes());
    let table = Srgb8Table::get();
    for (i, (p, n)) in mesh.positions.iter().zip(&mesh.normals).enumerate() {
        for v in [p.x, p.y, p.z, n.x, n.y, n.z] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        if let Some(c) = colours.and_then(|c| c.get(i)) {
            bytes.extend(c.to_array().map(|v| table.code(v)));
        }
    }
    for (t, tri) in mesh.triangles.iter().enumerate() {
        bytes.push(3);
        for &v in tri {
            // Vertex counts are capped at 2^24 (`MAX_VERTICES`), well inside an int.
            bytes.extend_from_slice(&(v as i32).to_le_bytes());
        }
        if let Some(uvs) = uvs {
            bytes.push(6);
            for c in &uvs[t] {
                bytes.extend_from_slice(&c.x.to_le_bytes());
                bytes.extend_from_slice(&(1.0 - c.y).to_le_bytes());
            }
        }
    }
    bytes
}

/// The mesh as binary STL: each triangle with its geometric normal (STL keeps no vertex
/// normals, texture coordinates or materials). Written here rather than by
/// `stl_io::write_stl`, which takes its own triangle structs: a facet is 50 bytes.
pub fn stl_bytes(mesh: &Mesh) -> Vec<u8> {
    let mut bytes = Vec::with_capacity(84 + mesh.triangle_count() * 50);
    let mut title = [b' '; 80];
    let text = b"binary STL written by Visage";
    title[..text.len()].copy_from_slice(text);
    bytes.extend_from_slice(&title);
    // Triangle counts are capped at 2^25 (`MAX_TRIANGLES`).
    bytes.extend_from_slice(&(mesh.triangle_count() as u32).to_le_bytes());
    for tri in mesh.triangles.iter() {
        let [a, b, c] = tri.map(|v| mesh.positions[v as usize]);
        let normal = (b - a).cross(c - a).normalize_or_zero();
        for p in [normal, a, b, c] {
            for v in p.to_array() {
                bytes.extend_from_slice(&v.to_le_bytes());
            }
        }
        bytes.extend_from_slice(&[0, 0]);
    }
    bytes
}

/// Writes the mesh as OBJ, glTF, GLB, PLY or STL, chosen by the extension of `path`.
pub fn save(mesh: &Mesh, path: &Path) -> io::Result<()> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = match ext.as_deref() {
        Some("obj") => obj_text(mesh).into_bytes(),
        Some("gltf") => gltf_text(mesh).into_bytes(),
        Some("glb") => glb_bytes(mesh),
        Some("ply") => ply_bytes(mesh),
        Some("stl") => stl_bytes(mesh),
        _ => {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "{}: meshes are exported as .obj, .gltf, .glb, .ply or .stl",
                    path.display()
                ),
            ));
        }
    };
    std::fs::write(path, bytes)
}
