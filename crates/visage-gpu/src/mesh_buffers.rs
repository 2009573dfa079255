//! A mesh in GPU storage buffers: positions, normals, indices, region labels, corner
//! texture coordinates, and the materials with their maps' texels.

use std::sync::{Arc, Weak};

use bytemuck::{Pod, Zeroable};
use visage_core::Mesh;
use visage_core::color::srgb_to_linear;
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

/// The buffers of one mesh and the labels they were made from.
pub(crate) struct MeshBuffers {
    pub(crate) positions: wgpu::Buffer,
    pub(crate) normals: wgpu::Buffer,
    pub(crate) indices: wgpu::Buffer,
    pub(crate) labels: wgpu::Buffer,
    pub(crate) corner_uvs: wgpu::Buffer,
    pub(crate) triangle_material: wgpu::Buffer,
    pub(crate) materials: wgpu::Buffer,
    pub(crate) texels: wgpu::Buffer,
    pub(crate) srgb_to_linear: wgpu::Buffer,
    pub(crate) triangle_count: u32,
    /// What the buffers hold: while both are alive and the same, they are reused.
    of: (Weak<Mesh>, Weak<Vec<u8>>),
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
        let mut map_entry = |map: Option<&visage_core::mesh::Texture>| match map {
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
        })
    }

    /// True while these buffers hold `mesh` and `labels`.
    pub(crate) fn holds(&self, mesh: &Arc<Mesh>, labels: &Arc<Vec<u8>>) -> bool {
        self.of.0.upgrade().is_some_and(|m| Arc::ptr_eq(&m, mesh))
            && self.of.1.upgrade().is_some_and(|l| Arc::ptr_eq(&l, labels))
    }
}
