//! The frame's set-up of the mesh (`shaders/setup.wgsl`): per triangle the rows of its
//! barycentric solve in the targets' clip space and its corners' unit world normals,
//! per vertex its unit world normal (Gouraud lights the vertices). The
//! visibility buffer holds only a pixel's triangle; the shading passes rebuild the
//! pixel's barycentrics and normal from these, at a few multiply-adds a pixel.

use bytemuck::{Pod, Zeroable};

use crate::gbuffer::{entry, mat3_columns};
use crate::pass::{GpuScene, PassContext};
use crate::shade::{READ, WRITE, buffer_entry, compute_pipeline, dispatch, shader_module};

/// `Setup` in `setup.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct SetupUniform {
    clip_from_model: [[f32; 4]; 4],
    normal_from_model: [[f32; 4]; 3],
    triangles: u32,
    vertices: u32,
    pad: [u32; 2],
}

crate::shaders::wgsl_mirror!(
    SetupUniform,
    "Setup",
    [clip_from_model, normal_from_model, triangles, vertices]
);

/// Invocations per workgroup of the pass.
const GROUP: u32 = 64;
/// Workgroups per row of the dispatch (the API's limit per dimension).
const MAX_GROUPS: u32 = 65535;

/// The set-up pipeline and the buffers it writes, sized for the last mesh.
pub(crate) struct SetupPass {
    pipeline: wgpu::ComputePipeline,
    layout: wgpu::BindGroupLayout,
    /// Six `vec4`s (w unused) per triangle: the rows, then the corners' normals.
    pub(crate) triangle_rows: Option<wgpu::Buffer>,
    /// One `vec4` per vertex.
    pub(crate) vertex_normals: Option<wgpu::Buffer>,
}

impl SetupPass {
    pub(crate) fn new(device: &wgpu::Device) -> SetupPass {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("setup"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform),
                buffer_entry(1, READ),
                buffer_entry(2, READ),
                buffer_entry(3, READ),
                buffer_entry(4, WRITE),
                buffer_entry(5, WRITE),
            ],
        });
        let module = shader_module(device, "setup", crate::shaders::SETUP);
        SetupPass {
            pipeline: compute_pipeline(device, &module, &[Some(&layout)], "setup_pass", &[]),
            layout,
            triangle_rows: None,
            vertex_normals: None,
        }
    }

    /// Records the set-up of `drawn` for the context's targets (untimed: a pass over
    /// the mesh, not the pixels); returns the buffers the shading passes bind.
    pub(crate) fn record(
        &mut self,
        ctx: &mut PassContext,
        drawn: GpuScene,
    ) -> Option<(&wgpu::Buffer, &wgpu::Buffer)> {
        let GpuScene { scene, mesh } = drawn;
        let triangles = mesh.triangle_count;
        let vertices = scene.mesh.vertex_count() as u32;
        let sized = |slot: &mut Option<wgpu::Buffer>, label, size: u64| {
            let size = size.max(16);
            if slot.as_ref().is_none_or(|b| b.size() < size) {
                *slot = Some(ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size,
                    usage: wgpu::BufferUsages::STORAGE,
                    mapped_at_creation: false,
                }));
            }
        };
        sized(
            &mut self.triangle_rows,
            "triangle rows",
            u64::from(triangles) * 96,
        );
        sized(
            &mut self.vertex_normals,
            "vertex normals",
            u64::from(vertices) * 16,
        );
        let (rows, normals) = (self.triangle_rows.as_ref()?, self.vertex_normals.as_ref()?);
        let uniform = SetupUniform {
            clip_from_model: ctx.g.clip_from_model(scene).to_cols_array_2d(),
            normal_from_model: mat3_columns(scene.normal_from_model()),
            triangles,
            vertices,
            pad: [0; 2],
        };
        let uniform = ctx.uniform(&uniform);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("setup"),
            layout: &self.layout,
            entries: &[
                uniform.entry(0),
                entry(1, &mesh.positions),
                entry(2, &mesh.normals),
                entry(3, &mesh.indices),
                entry(4, rows),
                entry(5, normals),
            ],
        });
        let groups = triangles.max(vertices).div_ceil(GROUP).max(1);
        dispatch(
            &mut ctx.encoder,
            &self.pipeline,
            &[&group],
            [groups.min(MAX_GROUPS), groups.div_ceil(MAX_GROUPS)],
            None,
        );
        Some((rows, normals))
    }
}
