//! A mesh in GPU storage buffers: positions, normals, indices, region labels, corner
//! texture coordinates, vertex colours, and the materials with their maps' texels. An edit of the same
//! surface (the core's edited meshes share the original's triangles, coordinates and
//! materials) rewrites only the stretches of vertices it changed.

use std::sync::{Arc, Weak};

use bytemuck::{Pod, Zeroable};
use visage_mesh::Mesh;
use visage_mesh::color::srgb_to_linear;
use wgpu::util::DeviceExt;

use crate::GpuError;

/// One material as the shading shaders read it (`Material` in `common.wgsl`).
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct MaterialEntry {
    factor: [f32; 4],
    albedo_map: [u32; 4],
    specular_map: [u32; 4],
}

crate::shaders::wgsl_mirror!(
    MaterialEntry,
    "Material",
    [factor, albedo_map, specular_map]
);

/// The buffers of one mesh and the labels they were made from.
pub(crate) struct MeshBuffers {
    pub(crate) positions: wgpu::Buffer,
    pub(crate) normals: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) labels: wgpu::Buffer,
    pub(crate) corner_uvs: wgpu::Buffer,
    pub(crate) vertex_colours: wgpu::Buffer,
    pub(crate) triangle_material: wgpu::Buffer,
    pub(crate) materials: wgpu::Buffer,
    pub(crate) texels: wgpu::Buffer,
    pub(crate) srgb_to_linear: wgpu::Buffer,
    pub(crate) triangle_count: u32,
    /// What the buffers hold: while both are alive and the same, they are reused.
    of: (Weak<Mesh>, Weak<Vec<u8>>),
    /// The surface the buffers were made for (an edit keeps it).
    surface: Surface,
    /// What the vertex buffers hold, to find what an edit changed.
    positions_now: Vec<glam::Vec3>,
    normals_now: Vec<glam::Vec3>,
    labels_now: Vec<u32>,
}

/// A texture map the buffers hold, not kept alive by them.
type WeakMap = Weak<visage_mesh::Texture>;

/// What an edited mesh shares with the original: triangles, texture coordinates, vertex
/// colours, the material per triangle and the maps.
#[derive(Clone)]
struct Surface {
    triangles: Weak<[[u32; 3]]>,
    triangle_material: Weak<[u32]>,
    corner_uvs: Option<Weak<[[glam::Vec2; 3]]>>,
    vertex_colours: Option<Weak<[glam::Vec3]>>,
    /// Per material: its albedo factor and its albedo and specular maps.
    materials: Vec<(glam::Vec3, Option<WeakMap>, Option<WeakMap>)>,
}

impl Surface {
    fn of(mesh: &Mesh) -> Surface {
        Surface {
            triangles: Arc::downgrade(&mesh.triangles),
            triangle_material: Arc::downgrade(&mesh.triangle_material),
            corner_uvs: mesh.corner_uvs.as_ref().map(Arc::downgrade),
            vertex_colours: mesh.vertex_colours.as_ref().map(Arc::downgrade),
            materials: mesh
                .materials
                .iter()
                .map(|m| {
                    (
                        m.albedo_factor,
                        m.albedo.as_ref().map(Arc::downgrade),
                        m.specular.as_ref().map(Arc::downgrade),
                    )
                })
                .collect(),
        }
    }

    /// True when `mesh` has this very surface (the same shared data, not a copy).
    fn is(&self, mesh: &Mesh) -> bool {
        fn same<T: ?Sized>(weak: &Weak<T>, arc: &Arc<T>) -> bool {
            std::ptr::addr_eq(weak.as_ptr(), Arc::as_ptr(arc)) && weak.strong_count() > 0
        }
        let maps = |w: &Option<WeakMap>, a: &Option<Arc<visage_mesh::Texture>>| match (w, a) {
            (None, None) => true,
            (Some(w), Some(a)) => same(w, a),
            _ => false,
        };
        same(&self.triangles, &mesh.triangles)
            && same(&self.triangle_material, &mesh.triangle_material)
            && match (&self.corner_uvs, &mesh.corner_uvs) {
                (None, None) => true,
                (Some(w), Some(a)) => same(w, a),
                _ => false,
            }
            && match (&self.vertex_colours, &mesh.vertex_colours) {
                (None, None) => true,
                (Some(w), Some(a)) => same(w, a),
                _ => false,
            }
            && self.materials.len() == mesh.materials.len()
            && self.materials.iter().zip(&mesh.materials).all(|(s, m)| {
                s.0 == m.albedo_factor && maps(&s.1, &m.albedo) && maps(&s.2, &m.specular)
            })
    }
}

/// What bringing the buffers up to an edited mesh wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeshUpload {
    /// Vertices whose position, normal or label changed.
    pub vertices: usize,
    /// Bytes written to the GPU.
    pub bytes: u64,
    /// Buffer writes (stretches of changed vertices, merged across short gaps).
    pub writes: usize,
    /// The whole mesh was uploaded anew (a new surface, or the first mesh).
    pub whole: bool,
    /// Host time to find the changes and queue the writes, ms.
    pub ms: f64,
}

/// A vertex attribute compared bit for bit.
trait Bits {
    type Of: PartialEq;
    fn bits(&self) -> Self::Of;
}

impl Bits for glam::Vec3 {
    type Of = [u32; 3];
    fn bits(&self) -> [u32; 3] {
        self.to_array().map(f32::to_bits)
    }
}

impl Bits for u32 {
    type Of = u32;
    fn bits(&self) -> u32 {
        *self
    }
}

/// Stretches of the elements where `now` and `next` differ bit for bit (a changed -0.0
/// counts), merged across gaps shorter than `GAP` elements: fewer, larger writes.
fn changed_stretches<T: Bits>(now: &[T], next: &[T]) -> Vec<std::ops::Range<usize>> {
    const GAP: usize = 32;
    let mut out: Vec<std::ops::Range<usize>> = Vec::new();
    for (e, (a, b)) in now.iter().zip(next).enumerate() {
        if a.bits() != b.bits() {
            match out.last_mut() {
                Some(last) if e - last.end < GAP => last.end = e + 1,
                _ => out.push(e..e + 1),
            }
        }
    }
    out
}

/// A storage buffer of `data`, at least 16 bytes (an empty binding is invalid), within
/// the device's binding limit.
fn storage(
    device: &wgpu::Device,
    label: &'static str,
    data: &[u8],
    copy_dst: bool,
) -> Result<wgpu::Buffer, GpuError> {
    let limit = device.limits().max_storage_buffer_binding_size;
    if data.len() as u64 > limit {
        return Err(GpuError::TooLarge {
            what: label,
            size: data.len() as u64,
            limit,
        });
    }
    let mut bytes = data.to_vec();
    bytes.resize(data.len().max(16).next_multiple_of(4), 0);
    let mut usage = wgpu::BufferUsages::STORAGE;
    if copy_dst {
        usage |= wgpu::BufferUsages::COPY_DST;
    }
    Ok(
        device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some(label),
            contents: &bytes,
            usage,
        }),
    )
}

fn flatten(v: &[glam::Vec3]) -> Vec<f32> {
    v.iter().flat_map(|p| p.to_array()).collect()
}

impl MeshBuffers {
    /// Uploads `mesh` with its per-vertex region `labels` (missing labels count as 0).
    pub(crate) fn new(
        device: &wgpu::Device,
        mesh: &Arc<Mesh>,
        labels: &Arc<Vec<u8>>,
    ) -> Result<MeshBuffers, GpuError> {
        let vertex_labels: Vec<u32> = (0..mesh.positions.len())
            .map(|v| u32::from(labels.get(v).copied().unwrap_or(0)))
            .collect();
        let indices: Vec<u32> = mesh.triangles.iter().flatten().copied().collect();
        let uvs: Vec<f32> = mesh
            .corner_uvs
            .as_ref()
            .map(|uvs| uvs.iter().flatten().flat_map(|uv| uv.to_array()).collect())
            .unwrap_or_default();
        let mut texels: Vec<u32> = Vec::new();
        let mut map_entry = |map: Option<&visage_mesh::Texture>| match map {
            Some(t) if t.width > 0 && t.height > 0 => {
                let first = texels.len() as u32;
                texels.extend(
                    t.texels
                        .iter()
                        .map(|[r, g, b]| u32::from(*r) | u32::from(*g) << 8 | u32::from(*b) << 16),
                );
                [first, t.width, t.height, 1]
            }
            _ => [0; 4],
        };
        let materials: Vec<MaterialEntry> = mesh
            .materials
            .iter()
            .map(|m| MaterialEntry {
                factor: m.albedo_factor.extend(1.0).to_array(),
                albedo_map: map_entry(m.albedo.as_deref()),
                specular_map: map_entry(m.specular.as_deref()),
            })
            .collect();
        let lut: Vec<f32> = (0..256).map(|v| srgb_to_linear(v as f32 / 255.0)).collect();
        let cast = bytemuck::cast_slice::<f32, u8>;
        Ok(MeshBuffers {
            positions: storage(device, "positions", cast(&flatten(&mesh.positions)), true)?,
            normals: storage(device, "normals", cast(&flatten(&mesh.normals)), true)?,
            indices: storage(device, "indices", bytemuck::cast_slice(&indices), false)?,
            labels: storage(device, "labels", bytemuck::cast_slice(&vertex_labels), true)?,
            corner_uvs: storage(device, "corner uvs", cast(&uvs), false)?,
            vertex_colours: storage(
                device,
                "vertex colours",
                cast(
                    &mesh
                        .vertex_colours
                        .as_deref()
                        .map(flatten)
                        .unwrap_or_default(),
                ),
                false,
            )?,
            triangle_material: storage(
                device,
                "triangle materials",
                bytemuck::cast_slice(&mesh.triangle_material),
                false,
            )?,
            materials: storage(device, "materials", bytemuck::cast_slice(&materials), false)?,
            texels: storage(device, "texels", bytemuck::cast_slice(&texels), false)?,
            srgb_to_linear: storage(device, "sRGB table", cast(&lut), false)?,
            triangle_count: mesh.triangles.len() as u32,
            of: (Arc::downgrade(mesh), Arc::downgrade(labels)),
            surface: Surface::of(mesh),
            positions_now: mesh.positions.clone(),
            normals_now: mesh.normals.clone(),
            labels_now: vertex_labels,
        })
    }

    /// Brings the buffers up to `mesh` and `labels` when `mesh` is an edit of the same
    /// surface with as many vertices: only the stretches of vertices whose position,
    /// normal or label changed are written. `None` when it is another surface.
    pub(crate) fn update(
        &mut self,
        queue: &wgpu::Queue,
        mesh: &Arc<Mesh>,
        labels: &Arc<Vec<u8>>,
    ) -> Option<MeshUpload> {
        let started = std::time::Instant::now();
        let n = mesh.positions.len();
        if !self.surface.is(mesh) || n != self.positions_now.len() || mesh.normals.len() != n {
            return None;
        }
        let vertex_labels: Vec<u32> = (0..n)
            .map(|v| u32::from(labels.get(v).copied().unwrap_or(0)))
            .collect();
        let mut upload = MeshUpload::default();
        let mut touched = vec![false; n];
        let stretches = [
            changed_stretches(&self.positions_now, &mesh.positions),
            changed_stretches(&self.normals_now, &mesh.normals),
        ];
        for ((buffer, now, next), stretches) in [
            (&self.positions, &mut self.positions_now, &mesh.positions),
            (&self.normals, &mut self.normals_now, &mesh.normals),
        ]
        .into_iter()
        .zip(&stretches)
        {
            for r in stretches {
                let words = flatten(&next[r.clone()]);
                let bytes = bytemuck::cast_slice::<f32, u8>(&words);
                queue.write_buffer(buffer, (r.start * 12) as u64, bytes);
                now[r.clone()].copy_from_slice(&next[r.clone()]);
                upload.bytes += bytes.len() as u64;
                upload.writes += 1;
                touched[r.clone()].fill(true);
            }
        }
        for r in changed_stretches(&self.labels_now, &vertex_labels) {
            let bytes = bytemuck::cast_slice::<u32, u8>(&vertex_labels[r.clone()]);
            queue.write_buffer(&self.labels, (r.start * 4) as u64, bytes);
            upload.bytes += bytes.len() as u64;
            upload.writes += 1;
            touched[r].fill(true);
        }
        upload.vertices = touched.iter().filter(|t| **t).count();
        self.labels_now = vertex_labels;
        self.of = (Arc::downgrade(mesh), Arc::downgrade(labels));
        upload.ms = started.elapsed().as_secs_f64() * 1e3;
        Some(upload)
    }

    /// True while these buffers hold `mesh` and `labels`.
    pub(crate) fn holds(&self, mesh: &Arc<Mesh>, labels: &Arc<Vec<u8>>) -> bool {
        self.of.0.upgrade().is_some_and(|m| Arc::ptr_eq(&m, mesh))
            && self.of.1.upgrade().is_some_and(|l| Arc::ptr_eq(&l, labels))
    }
}
