//! `gouraud` on the GPU: a pass lighting every vertex, then one blending the
//! triangle's vertex intensities at each pixel (`shaders/shade_gouraud.wgsl`).

use bytemuck::{Pod, Zeroable};

use crate::gbuffer::entry;
use crate::pass::{GpuScene, PassContext};
use crate::shade::{ShadeLayout, ShadePipeline, WRITE, buffer_entry, pixel_workgroups};
use crate::timing::{TimedPass, span_writes};

/// `Vertices` in `shade_gouraud.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct VerticesUniform {
    count: u32,
}

crate::shaders::wgsl_mirror!(VerticesUniform, "Vertices", [count]);

/// Vertices lit per workgroup of the vertex pass.
const VERTEX_GROUP: u32 = 64;
/// Workgroups per row of the vertex pass's dispatch (the API's limit per dimension).
const MAX_GROUPS: u32 = 65535;

/// The two pipelines and the per-vertex intensity buffer.
pub(crate) struct GouraudPass {
    layout: wgpu::BindGroupLayout,
    vertex_pass: ShadePipeline,
    shade_pass: ShadePipeline,
    /// Per vertex, diffuse then specular (two `vec4`s), sized for the last mesh.
    vertex_light: Option<wgpu::Buffer>,
}

impl GouraudPass {
    pub(crate) fn new(device: &wgpu::Device, shared: &ShadeLayout) -> GouraudPass {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("gouraud"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform),
                buffer_entry(1, WRITE),
            ],
        });
        let source = ("shade_gouraud", crate::shaders::SHADE_GOURAUD);
        GouraudPass {
            vertex_pass: ShadePipeline::new(
                device,
                shared,
                Some(&layout),
                source,
                "vertex_light_pass",
            ),
            shade_pass: ShadePipeline::new(device, shared, Some(&layout), source, "shade_gouraud"),
            layout,
            vertex_light: None,
        }
    }

    /// Records both passes over the context's G-buffer, timed together as `timed`;
    /// `shared` is the frame's group 0.
    pub(crate) fn record(
        &mut self,
        ctx: &mut PassContext,
        drawn: GpuScene,
        shared: &wgpu::BindGroup,
        timed: Option<TimedPass>,
    ) {
        let scene = drawn.scene;
        let count = scene.mesh.vertex_count() as u32;
        let size = u64::from(count.max(1)) * 32;
        if self.vertex_light.as_ref().is_none_or(|b| b.size() != size) {
            self.vertex_light = Some(ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("vertex light"),
                size,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            }));
        }
        let Some(vertex_light) = &self.vertex_light else {
            return;
        };
        let uniform = ctx.uniform(&VerticesUniform { count });
        let own = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("gouraud"),
            layout: &self.layout,
            entries: &[uniform.entry(0), entry(1, vertex_light)],
        });
        let groups = count.div_ceil(VERTEX_GROUP);
        let vertex_groups = [groups.min(MAX_GROUPS), groups.div_ceil(MAX_GROUPS)];
        // The shading's time runs from the vertex pass's start to the pixel pass's end.
        let span = ctx.span(timed);
        let writes = |begin: bool| span_writes(span, begin, !begin);
        let encoder = &mut ctx.encoder;
        self.vertex_pass
            .record(encoder, &[shared, &own], vertex_groups, writes(true));
        self.shade_pass.record(
            encoder,
            &[shared, &own],
            pixel_workgroups(ctx.g),
            writes(false),
        );
    }
}
