use std::io::BufReader;
use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec3};
use rayon::prelude::*;

use super::color::srgb_to_linear;
use super::error::{MeshError, MeshErrorKind};
use super::external::{read_inside, resolve_inside};
use super::obj_parse::{self, Parsed};
use super::{MeshGroup, RawMesh, SurfaceMaps, Texture};

/// Reads an OBJ: polygons triangulated, every group kept, materials and their colour
/// and specular maps read from the OBJ's folder when present. The geometry is parsed in
/// parallel by [`obj_parse`], which gives tobj's result exactly; files it declines
/// (malformed ones among them) are parsed by tobj itself, whose errors are reported.
pub(crate) fn load(path: &Path, bytes: &[u8]) -> Result<RawMesh, MeshError> {
    let parsed = match obj_parse::parse(bytes, |mtl| load_mtl(path, mtl)) {
        Some(parsed) => parsed,
        None => parse_with_tobj(path, bytes)?,
    };
    build(path, parsed)
}

/// Reads and parses an OBJ file block by block (see [`obj_parse::parse_reader`]);
/// `Ok(None)` when the file must be read whole instead: it needs tobj, or it starts
/// like a GLB (which [`super::Mesh::from_bytes`] reads as one whatever its name).
pub(crate) fn load_file(path: &Path) -> Result<Option<RawMesh>, MeshError> {
    let mut file = std::fs::File::open(path).map_err(|e| MeshError::io(path, e))?;
    // The buffer fits a small file (a 1 KB OBJ does not take a 16 MB one).
    let len_hint = file.metadata().map_or(u64::MAX, |m| m.len());
    let mut magic = [0u8; 4];
    let magic_len = read_up_to(&mut file, &mut magic).map_err(|e| MeshError::io(path, e))?;
    if magic[..magic_len] == *b"glTF" {
        return Ok(None);
    }
    let mut reader = std::io::Read::chain(&magic[..magic_len], file);
    match obj_parse::parse_reader(&mut reader, len_hint, |mtl| load_mtl(path, mtl)) {
        Ok(Some(parsed)) => build(path, parsed).map(Some),
        Ok(None) => Ok(None),
        Err(e) => Err(MeshError::io(path, e)),
    }
}

/// Reads until `buffer` is full or the file ends; the bytes read.
pub(super) fn read_up_to(
    reader: &mut impl std::io::Read,
    buffer: &mut [u8],
) -> std::io::Result<usize> {
    let mut filled = 0;
    while filled < buffer.len() {
        match reader.read(&mut buffer[filled..]) {
            Ok(0) => break,
            Ok(n) => filled += n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
            Err(e) => return Err(e),
        }
    }
    Ok(filled)
}

/// Parses an OBJ through `tobj` (single-threaded), its errors made into mesh errors.
pub(super) fn parse_with_tobj(path: &Path, bytes: &[u8]) -> Result<Parsed, MeshError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = BufReader::new(bytes);
    // tobj indexes with unchecked arithmetic in a few places; a hostile file must not
    // take the application down, so a panic inside the parser becomes an error.
    let parsed = std::panic::catch_unwind(move || {
        tobj::load_obj_buf(&mut reader, &options, |mtl| load_mtl(path, mtl))
    })
    .map_err(|_| MeshError::new(path, "the OBJ parser failed on this file"))?;
    parsed.map_err(|e| match e {
        tobj::LoadError::FaceVertexOutOfBounds => first_bad_index(path, bytes),
        e => MeshError::new(path, format!("OBJ parse error: {e}")),
    })
}

/// Builds the mesh from tobj's models: one group per model, its material, its normals
/// summed per vertex and its UVs per corner.
fn build(path: &Path, (models, materials): Parsed) -> Result<RawMesh, MeshError> {
    let mut warnings = Vec::new();
    let materials = match materials {
        Ok(materials) => materials
            .iter()
            .map(|m| surface_maps(path, m, &mut warnings))
            .collect::<Result<_, _>>()?,
        // Only an `mtllib` line can make the materials fail.
        Err(e) => {
            warnings.push(format!(
                "its material library could not be read ({e}); using the constant albedo"
            ));
            Vec::new()
        }
    };
    let mut raw = RawMesh {
        materials,
        warnings,
        ..RawMesh::default()
    };
    let default_material = raw.materials.len() as u32;
    raw.materials.push(SurfaceMaps {
        albedo_factor: Vec3::ONE,
        ..Default::default()
    });

    let mut normal_sums: Vec<Vec3> = Vec::new();
    let mut has_normals = true;
    let mut uvs: Vec<[Vec2; 3]> = Vec::new();
    let mut has_uvs = true;
    for model in &models {
        let m = &model.mesh;
        let base = raw.positions.len() as u32;
        raw.positions.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        normal_sums.resize(raw.positions.len(), Vec3::ZERO);
        // MeshLab's `v x y z r g b`: display (sRGB) values in [0, 1].
        if m.vertex_color.len() == m.positions.len() && !m.vertex_color.is_empty() {
            raw.colours.resize(base as usize, Vec3::ONE);
            raw.colours.extend(m.vertex_color.chunks_exact(3).map(|c| {
                Vec3::new(
                    srgb_to_linear(c[0]),
                    srgb_to_linear(c[1]),
                    srgb_to_linear(c[2]),
                )
            }));
        } else if !raw.colours.is_empty() {
            raw.colours.resize(raw.positions.len(), Vec3::ONE);
        }
        let first_triangle = raw.triangles.len() as u32;
        let material = m
            .material_id
            .filter(|&id| id < default_material as usize)
            .map_or(default_material, |id| id as u32);
        let model_has_normals = !m.normals.is_empty() && m.normal_indices.len() == m.indices.len();
        let model_has_uvs = !m.texcoords.is_empty() && m.texcoord_indices.len() == m.indices.len();
        has_normals &= model_has_normals;
        has_uvs &= model_has_uvs;
        raw.triangles.par_extend(
            m.indices
                .par_chunks_exact(3)
                .map(|tri| [base + tri[0], base + tri[1], base + tri[2]]),
        );
        raw.triangle_material.resize(raw.triangles.len(), material);
        if model_has_uvs {
            let corner = |k: usize| {
                let i = m.texcoord_indices[k] as usize * 2;
                match m.texcoords.get(i..i + 2) {
                    Some(uv) => Vec2::new(uv[0], 1.0 - uv[1]),
                    None => Vec2::ZERO,
                }
            };
            uvs.par_extend(
                (0..m.indices.len() / 3)
                    .into_par_iter()
                    .map(|t| [corner(3 * t), corner(3 * t + 1), corner(3 * t + 2)]),
            );
        }
        if model_has_normals {
            // In corner order, one thread: the sums are the same for any thread count.
            let whole = m.indices.len() / 3 * 3;
            for (k, &v) in m.indices[..whole].iter().enumerate() {
                let i = m.normal_indices[k] as usize * 3;
                if let Some(n) = m.normals.get(i..i + 3) {
                    normal_sums[(base + v) as usize] += Vec3::new(n[0], n[1], n[2]);
                }
            }
        }
        raw.groups.push(MeshGroup {
            name: model.name.clone(),
            first_triangle,
            triangle_count: raw.triangles.len() as u32 - first_triangle,
        });
    }
    if has_normals && !models.is_empty() {
        raw.normals = normal_sums;
    }
    if has_uvs && !uvs.is_empty() {
        raw.corner_uvs = Some(uvs);
    }
    Ok(raw)
}

/// Names the first face index that refers past the last vertex (tobj only says that
/// one does).
fn first_bad_index(path: &Path, bytes: &[u8]) -> MeshError {
    let text = String::from_utf8_lossy(bytes);
    let mut vertex_count = 0usize;
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("v") => vertex_count += 1,
            Some("f") => {
                for word in words {
                    let index = word.split('/').next().and_then(|i| i.parse::<i64>().ok());
                    if let Some(i) =
                        index.filter(|&i| i > vertex_count as i64 || -i > vertex_count as i64)
                    {
                        return MeshError::kind(
                            path,
                            MeshErrorKind::IndexOutOfRange {
                                index: i.unsigned_abs(),
                                vertex_count,
                            },
                        );
                    }
                }
            }
            _ => {}
        }
    }
    MeshError::new(path, "a face refers to a vertex that does not exist")
}

/// Loads a material library named by the OBJ, only from inside the OBJ's folder.
pub(super) fn load_mtl(obj_path: &Path, mtl: &Path) -> tobj::MTLLoadResult {
    let reference = mtl.to_string_lossy();
    let file = resolve_inside(obj_path, &reference).map_err(|_| tobj::LoadError::OpenFileFailed)?;
    let bytes = std::fs::read(file).map_err(|_| tobj::LoadError::OpenFileFailed)?;
    if !colours_have_three_values(&bytes) {
        return Err(tobj::LoadError::MaterialParseError);
    }
    tobj::load_mtl_buf(&mut BufReader::new(bytes.as_slice()))
}

/// Whether every colour line of an MTL (`Ka`, `Kd`, `Ks`, `Ke`) has at least three
/// values: tobj 4 unwraps a shorter one into a panic (found by `tests/fuzz.rs`).
fn colours_have_three_values(mtl: &[u8]) -> bool {
    String::from_utf8_lossy(mtl).lines().all(|line| {
        let mut words = line.split_whitespace();
        !matches!(words.next(), Some("Ka" | "Kd" | "Ks" | "Ke")) || words.count() >= 3
    })
}

/// The colour and specular maps of an MTL material. A map that is missing or cannot be
/// decoded becomes a warning (the mesh still loads); one outside the folder is an error.
fn surface_maps(
    obj_path: &Path,
    material: &tobj::Material,
    warnings: &mut Vec<String>,
) -> Result<SurfaceMaps, MeshError> {
    let mut texture = |name: &Option<String>| -> Result<Option<Arc<Texture>>, MeshError> {
        let Some(name) = name.as_deref().map(str::trim).filter(|n| !n.is_empty()) else {
            return Ok(None);
        };
        let bytes = match read_inside(obj_path, name) {
            Ok(bytes) => bytes,
            Err(e) if matches!(e.kind, MeshErrorKind::Io(_)) => {
                warnings.push(format!(
                    "texture '{name}' is missing; using the constant albedo"
                ));
                return Ok(None);
            }
            Err(e) => return Err(e),
        };
        match Texture::decode_srgb(&bytes) {
            Ok(texture) => Ok(Some(Arc::new(texture))),
            Err(e) => {
                warnings.push(format!("texture '{name}' cannot be decoded ({e}); ignored"));
                Ok(None)
            }
        }
    };
    Ok(SurfaceMaps {
        name: material.name.clone(),
        albedo: texture(&material.diffuse_texture)?,
        specular: texture(&material.specular_texture)?,
        albedo_factor: Vec3::ONE,
    })
}
