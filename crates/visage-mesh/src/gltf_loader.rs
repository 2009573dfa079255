use std::path::Path;
use std::sync::Arc;

use base64::Engine as _;
use glam::{Mat3, Mat4, Vec2, Vec3};
use gltf::mesh::Mode;

use super::error::MeshError;
use super::external::read_inside;
use super::{MeshGroup, RawMesh, SurfaceMaps, Texture};

/// Loads every triangle primitive of the default scene (or the first scene), with its
/// node transforms applied. Buffers and images come from the GLB chunk, data URIs, or
/// files inside the glTF's folder.
pub(crate) fn load(path: &Path, bytes: &[u8]) -> Result<RawMesh, MeshError> {
    let parse_error = |e: gltf::Error| MeshError::new(path, format!("glTF parse error: {e}"));
    // Parsed unvalidated first: gltf 1.4's validation indexes a primitive's POSITION
    // accessor unchecked (a panic on a bad index), so the indices it trusts are checked
    // here before it runs.
    let unchecked = gltf::Gltf::from_slice_without_validation(bytes).map_err(parse_error)?;
    check_unvalidated(path, unchecked.document.as_json())?;
    let gltf = gltf::Gltf {
        document: gltf::Document::from_json(unchecked.document.into_json()).map_err(parse_error)?,
        blob: unchecked.blob,
    };
    let buffers = load_buffers(path, &gltf)?;
    let document = &gltf.document;
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next())
        .ok_or_else(|| MeshError::new(path, "the glTF has no scene"))?;

    let mut raw = RawMesh::default();
    let mut materials = MaterialTable::default();
    let mut has_normals = true;
    let mut uvs = Vec::new();
    let mut has_uvs = true;
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    let mut depth_guard = 0usize;
    while let Some((node, parent)) = stack.pop() {
        depth_guard += 1;
        if depth_guard > 1_000_000 {
            return Err(MeshError::new(
                path,
                "the node hierarchy is too deep or cyclic",
            ));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        for child in node.children() {
            stack.push((child, world));
        }
        let Some(mesh) = node.mesh() else { continue };
        let normal_from_model = Mat3::from_mat4(world).inverse().transpose();
        let flips = world.determinant() < 0.0;
        let first_triangle = raw.triangles.len() as u32;
        for primitive in mesh.primitives() {
            let base = raw.positions.len() as u32;
            for (semantic, accessor) in primitive.attributes() {
                check_accessor(path, &accessor, &buffers)?;
                check_layout(path, &accessor, Role::of(&semantic))?;
            }
            if let Some(accessor) = primitive.indices() {
                check_accessor(path, &accessor, &buffers)?;
                check_layout(path, &accessor, Role::Indices)?;
            }
            let reader = primitive.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
            let positions: Vec<Vec3> = reader
                .read_positions()
                .ok_or_else(|| MeshError::new(path, "a primitive has no POSITION attribute"))?
                .map(|p| world.transform_point3(Vec3::from(p)))
                .collect();
            let count = positions.len();
            raw.positions.extend(positions);
            match reader.read_normals() {
                Some(normals) if has_normals => raw.normals.extend(
                    normals.map(|n| (normal_from_model * Vec3::from(n)).normalize_or_zero()),
                ),
                _ => has_normals = false,
            }
            // COLOR_0 is linear RGB(A) by the specification; primitives without it white.
            match reader.read_colors(0) {
                Some(colours) => {
                    raw.colours.resize(base as usize, Vec3::ONE);
                    raw.colours
                        .extend(colours.into_rgb_f32().take(count).map(Vec3::from));
                    raw.colours.resize(raw.positions.len(), Vec3::ONE);
                }
                None if !raw.colours.is_empty() => {
                    raw.colours.resize(raw.positions.len(), Vec3::ONE);
                }
                None => {}
            }
            let prim_uvs: Option<Vec<Vec2>> = reader
                .read_tex_coords(0)
                .map(|t| t.into_f32().map(Vec2::from).collect());
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..count as u32).collect(),
            };
            let mut triangles = assemble(primitive.mode(), &indices);
            if flips {
                for t in &mut triangles {
                    t.swap(1, 2);
                }
            }
            let material = materials.index_of(path, &primitive.material(), &buffers)?;
            for t in &triangles {
                if let Some(prim_uvs) = &prim_uvs {
                    let at = |i: u32| prim_uvs.get(i as usize).copied().unwrap_or(Vec2::ZERO);
                    uvs.push([at(t[0]), at(t[1]), at(t[2])]);
                } else {
                    has_uvs = false;
                }
                raw.triangles.push(t.map(|i| base.saturating_add(i)));
                raw.triangle_material.push(material);
            }
        }
        raw.groups.push(MeshGroup {
            name: mesh.name().unwrap_or("mesh").to_string(),
            first_triangle,
            triangle_count: raw.triangles.len() as u32 - first_triangle,
        });
    }
    if !has_normals || raw.normals.len() != raw.positions.len() {
        raw.normals.clear();
    }
    if has_uvs && uvs.len() == raw.triangles.len() && !uvs.is_empty() {
        raw.corner_uvs = Some(uvs);
    }
    raw.materials = materials.maps;
    Ok(raw)
}

fn load_buffers(path: &Path, gltf: &gltf::Gltf) -> Result<Vec<Vec<u8>>, MeshError> {
    gltf.document
        .buffers()
        .map(|buffer| {
            let data = match buffer.source() {
                gltf::buffer::Source::Bin => gltf
                    .blob
                    .clone()
                    .ok_or_else(|| MeshError::new(path, "the GLB binary chunk is missing"))?,
                gltf::buffer::Source::Uri(uri) => read_uri(path, uri)?,
            };
            if data.len() < buffer.length() {
                return Err(MeshError::new(
                    path,
                    format!(
                        "buffer {} holds {} bytes but declares {} (truncated file?)",
                        buffer.index(),
                        data.len(),
                        buffer.length()
                    ),
                ));
            }
            Ok(data)
        })
        .collect()
}

/// Reads a buffer or image URI: a base64 data URI or a file inside the glTF's folder.
fn read_uri(path: &Path, uri: &str) -> Result<Vec<u8>, MeshError> {
    if let Some(rest) = uri.strip_prefix("data:") {
        let (meta, payload) = rest
            .split_once(',')
            .ok_or_else(|| MeshError::new(path, "a data URI has no ',' separator"))?;
        if !meta.ends_with(";base64") {
            return Err(MeshError::new(path, "only base64 data URIs are supported"));
        }
        return base64::engine::general_purpose::STANDARD
            .decode(payload)
            .map_err(|e| MeshError::new(path, format!("a data URI is not valid base64: {e}")));
    }
    read_inside(path, uri)
}

/// Checks that an accessor's bytes lie inside its buffer view and buffer, so that
/// reading it cannot index out of bounds.
/// What gltf 1.4 trusts without checking: every accessor index a mesh primitive names
/// (its attributes and indices) exists, and every image has a source (a URI, or a
/// buffer view with a MIME type), which `Image::source` unwraps.
fn check_unvalidated(path: &Path, json: &gltf::json::Root) -> Result<(), MeshError> {
    for (i, image) in json.images.iter().enumerate() {
        let sourced = match image.buffer_view {
            Some(_) => image.mime_type.is_some(),
            None => image.uri.is_some(),
        };
        if !sourced {
            return Err(MeshError::new(
                path,
                format!("image {i} has neither a URI nor a buffer view with a MIME type"),
            ));
        }
    }
    let count = json.accessors.len();
    for (m, mesh) in json.meshes.iter().enumerate() {
        for (p, primitive) in mesh.primitives.iter().enumerate() {
            let named = primitive.attributes.values().chain(&primitive.indices);
            if let Some(bad) = named.map(|i| i.value()).find(|&i| i >= count) {
                return Err(MeshError::new(
                    path,
                    format!("mesh {m} primitive {p} names accessor {bad}, but there are {count}"),
                ));
            }
        }
    }
    Ok(())
}

/// What the loader reads an accessor as, which fixes the layouts it accepts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Indices,
    /// POSITION or NORMAL: three floats.
    Vec3,
    /// TEXCOORD_0: two floats or normalised unsigned integers.
    TexCoord,
    /// COLOR_0: three or four floats or normalised unsigned integers.
    Colour,
    /// An attribute the loader does not read.
    Unread,
}

impl Role {
    fn of(semantic: &gltf::Semantic) -> Role {
        match semantic {
            gltf::Semantic::Positions | gltf::Semantic::Normals => Role::Vec3,
            gltf::Semantic::TexCoords(0) => Role::TexCoord,
            gltf::Semantic::Colors(0) => Role::Colour,
            _ => Role::Unread,
        }
    }
}

/// The accessor's element type and component type are ones the reader for `role`
/// handles (the gltf crate's readers assume them, and reach `unreachable!` otherwise).
fn check_layout(path: &Path, accessor: &gltf::Accessor, role: Role) -> Result<(), MeshError> {
    use gltf::accessor::{DataType as C, Dimensions as D};
    let (dims, data, normalized) = (
        accessor.dimensions(),
        accessor.data_type(),
        accessor.normalized(),
    );
    let problem = match role {
        Role::Indices
            if !(dims == D::Scalar && matches!(data, C::U8 | C::U16 | C::U32) && !normalized) =>
        {
            "triangle indices must be unsigned integer scalars"
        }
        Role::Vec3 if !(dims == D::Vec3 && data == C::F32) => {
            "positions and normals must be three floats"
        }
        Role::TexCoord
            if !(dims == D::Vec2
                && (data == C::F32 || (matches!(data, C::U8 | C::U16) && normalized))) =>
        {
            "texture coordinates must be two floats or normalised integers"
        }
        Role::Colour
            if !(matches!(dims, D::Vec3 | D::Vec4)
                && (data == C::F32 || (matches!(data, C::U8 | C::U16) && normalized))) =>
        {
            "vertex colours must be three or four floats or normalised integers"
        }
        _ => return Ok(()),
    };
    Err(MeshError::new(
        path,
        format!(
            "accessor {}: {problem}, not {dims:?} of {data:?}{}",
            accessor.index(),
            if normalized { " (normalised)" } else { "" }
        ),
    ))
}

fn check_accessor(
    path: &Path,
    accessor: &gltf::Accessor,
    buffers: &[Vec<u8>],
) -> Result<(), MeshError> {
    let bad = |what: &str| MeshError::new(path, format!("accessor {}: {what}", accessor.index()));
    if accessor.sparse().is_some() {
        return Err(bad("sparse accessors are not supported"));
    }
    let view = accessor.view().ok_or_else(|| bad("has no buffer view"))?;
    let buffer_len = buffers.get(view.buffer().index()).map_or(0, Vec::len);
    let view_end = view
        .offset()
        .checked_add(view.length())
        .ok_or_else(|| bad("buffer view range overflows"))?;
    if view_end > buffer_len {
        return Err(bad("buffer view extends past the end of its buffer"));
    }
    let count = accessor.count();
    if count == 0 {
        return Ok(());
    }
    let elem = accessor.size();
    let stride = view.stride().unwrap_or(elem).max(elem);
    let needed = (count - 1)
        .checked_mul(stride)
        .and_then(|n| n.checked_add(elem))
        .and_then(|n| n.checked_add(accessor.offset()))
        .ok_or_else(|| bad("element range overflows"))?;
    if needed > view.length() {
        return Err(bad("elements extend past the end of the buffer view"));
    }
    Ok(())
}

fn assemble(mode: Mode, indices: &[u32]) -> Vec<[u32; 3]> {
    match mode {
        Mode::Triangles => indices
            .chunks_exact(3)
            .map(|t| [t[0], t[1], t[2]])
            .collect(),
        Mode::TriangleStrip => indices
            .windows(3)
            .enumerate()
            .map(|(i, t)| {
                if i % 2 == 0 {
                    [t[0], t[1], t[2]]
                } else {
                    [t[1], t[0], t[2]]
                }
            })
            .collect(),
        Mode::TriangleFan => indices
            .get(1..)
            .unwrap_or_default()
            .windows(2)
            .map(|w| [indices[0], w[0], w[1]])
            .collect(),
        Mode::Points | Mode::Lines | Mode::LineLoop | Mode::LineStrip => Vec::new(),
    }
}

/// glTF materials turned into surface maps, decoded once each.
#[derive(Default)]
struct MaterialTable {
    maps: Vec<SurfaceMaps>,
    by_gltf_index: Vec<(Option<usize>, u32)>,
}

impl MaterialTable {
    fn index_of(
        &mut self,
        path: &Path,
        material: &gltf::Material,
        buffers: &[Vec<u8>],
    ) -> Result<u32, MeshError> {
        if let Some(&(_, i)) = self
            .by_gltf_index
            .iter()
            .find(|(k, _)| *k == material.index())
        {
            return Ok(i);
        }
        let pbr = material.pbr_metallic_roughness();
        let factor = pbr.base_color_factor();
        let albedo = pbr
            .base_color_texture()
            .map(|info| decode_image(path, &info.texture(), buffers))
            .transpose()?;
        let specular = material
            .specular()
            .and_then(|s| s.specular_color_texture().or_else(|| s.specular_texture()))
            .map(|info| decode_image(path, &info.texture(), buffers))
            .transpose()?;
        let index = self.maps.len() as u32;
        self.maps.push(SurfaceMaps {
            name: material.name().unwrap_or_default().to_string(),
            albedo,
            specular,
            albedo_factor: Vec3::new(factor[0], factor[1], factor[2]),
        });
        self.by_gltf_index.push((material.index(), index));
        Ok(index)
    }
}

fn decode_image(
    path: &Path,
    texture: &gltf::Texture,
    buffers: &[Vec<u8>],
) -> Result<Arc<Texture>, MeshError> {
    let bytes = match texture.source().source() {
        gltf::image::Source::View { view, .. } => {
            let data = buffers
                .get(view.buffer().index())
                .map_or(&[][..], Vec::as_slice);
            data.get(view.offset()..view.offset().saturating_add(view.length()))
                .ok_or_else(|| MeshError::new(path, "an image's buffer view is out of range"))?
                .to_vec()
        }
        gltf::image::Source::Uri { uri, .. } => read_uri(path, uri)?,
    };
    Texture::decode_srgb(&bytes)
        .map(Arc::new)
        .map_err(|e| MeshError::new(path, format!("an image cannot be decoded: {e}")))
}
