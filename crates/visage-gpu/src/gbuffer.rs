//! The G-buffer pass, a visibility buffer: the mesh rasterised by the GPU into a
//! triangle id and a depth target, 8 bytes a pixel (`shaders/gbuffer.wgsl`); the
//! shading passes rebuild each pixel's barycentrics and normal from its triangle.

use bytemuck::{Pod, Zeroable};
use glam::{Mat3, Mat4, Vec4};
use visage_render::Scene;

use crate::pass::{GpuScene, PassContext};
use crate::timing::TimedPass;

/// `Frame` in `gbuffer.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct FrameUniform {
    clip_from_model: [[f32; 4]; 4],
}

crate::shaders::wgsl_mirror!(FrameUniform, "Frame", [clip_from_model]);

/// The id and the depth's bits per pixel (`gbuffer.wgsl`).
pub(crate) const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Uint;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// The G-buffer's targets at one size: a whole frame, or a strip of its full rows
/// (frames larger than one pass holds are drawn strip by strip).
pub(crate) struct GTargets {
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// The frame's height: the strip's rows are the frame's `y0..y0 + height`.
    pub(crate) frame_height: u32,
    /// The frame row of the targets' first row.
    pub(crate) y0: u32,
    /// Per pixel the id and the depth's bits.
    pub(crate) id_texture: wgpu::Texture,
    pub(crate) id: wgpu::TextureView,
    /// The depth test's attachment, not kept after the pass.
    depth: wgpu::TextureView,
}

impl GTargets {
    pub(crate) fn new(device: &wgpu::Device, width: u32, height: u32) -> GTargets {
        let target = |label, format| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width,
                    height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::COPY_DST,
                view_formats: &[],
            })
        };
        let view = |t: &wgpu::Texture| t.create_view(&wgpu::TextureViewDescriptor::default());
        let id_texture = target("g-buffer id", ID_FORMAT);
        let depth_texture = target("g-buffer depth", DEPTH_FORMAT);
        GTargets {
            width,
            height,
            frame_height: height,
            y0: 0,
            id: view(&id_texture),
            id_texture,
            depth: view(&depth_texture),
        }
    }
}

impl GTargets {
    /// Places the targets on the frame's rows `y0..` of a frame `frame_height` high.
    pub(crate) fn place(&mut self, y0: u32, frame_height: u32) {
        (self.y0, self.frame_height) = (y0, frame_height);
    }

    /// The frame's rows these targets hold that are inside the frame (a last strip may
    /// reach past its bottom).
    pub(crate) fn rows(&self) -> u32 {
        self.height.min(self.frame_height.saturating_sub(self.y0))
    }

    /// `scene`'s clip-from-model transform for these targets: the frame's, moved and
    /// stretched in y so that the frame's rows `y0..y0 + height` fill them. Pixel
    /// centres land where the whole frame's do, so a row is rasterised and planned as
    /// in one pass.
    pub(crate) fn clip_from_model(&self, scene: &Scene) -> Mat4 {
        let frame = scene.clip_from_model(self.width, self.frame_height);
        if (self.y0, self.frame_height) == (0, self.height) {
            return frame;
        }
        let stretch = self.frame_height as f32 / self.height as f32;
        let shift = 1.0 - stretch + 2.0 * self.y0 as f32 / self.height as f32;
        let strip_from_frame = Mat4::from_cols(
            Vec4::X,
            Vec4::new(0.0, stretch, 0.0, 0.0),
            Vec4::Z,
            Vec4::new(0.0, shift, 0.0, 1.0),
        );
        strip_from_frame * frame
    }
}

/// The G-buffer pipelines: one drawing every triangle, one culling back faces.
pub(crate) struct GBufferPass {
    pipeline: wgpu::RenderPipeline,
    culling: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
}

impl GBufferPass {
    pub(crate) fn new(device: &wgpu::Device) -> GBufferPass {
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("gbuffer.wgsl"),
            source: wgpu::ShaderSource::Wgsl(crate::shaders::GBUFFER.into()),
        });
        let storage = |binding| wgpu::BindGroupLayoutEntry {
            binding,
            visibility: wgpu::ShaderStages::VERTEX,
            ty: wgpu::BindingType::Buffer {
                ty: wgpu::BufferBindingType::Storage { read_only: true },
                has_dynamic_offset: false,
                min_binding_size: None,
            },
            count: None,
        };
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("g-buffer"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                    ty: wgpu::BindingType::Buffer {
                        ty: wgpu::BufferBindingType::Uniform,
                        has_dynamic_offset: false,
                        min_binding_size: None,
                    },
                    count: None,
                },
                storage(1),
                storage(2),
                storage(3),
            ],
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("g-buffer"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let id_target = [Some(wgpu::ColorTargetState {
            format: ID_FORMAT,
            blend: None,
            write_mask: wgpu::ColorWrites::ALL,
        })];
        let pipeline_culling = |cull_mode| {
            device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("g-buffer"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: wgpu::PrimitiveState {
                    topology: wgpu::PrimitiveTopology::TriangleList,
                    front_face: wgpu::FrontFace::Ccw,
                    cull_mode,
                    ..Default::default()
                },
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &id_target,
                }),
                multiview_mask: None,
                cache: None,
            })
        };
        let pipeline = pipeline_culling(None);
        let culling = pipeline_culling(Some(wgpu::Face::Back));
        GBufferPass {
            pipeline,
            culling,
            layout,
        }
    }

    /// Records the pass drawing `drawn` into the context's G-buffer, timed as `timed`.
    pub(crate) fn record(&self, ctx: &mut PassContext, drawn: GpuScene, timed: Option<TimedPass>) {
        let GpuScene { scene, mesh } = drawn;
        let targets = ctx.g;
        let frame = FrameUniform {
            clip_from_model: targets.clip_from_model(scene).to_cols_array_2d(),
        };
        let uniform = ctx.uniform(&frame);
        let bind_group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("g-buffer"),
            layout: &self.layout,
            entries: &[
                uniform.entry(0),
                entry(1, &mesh.positions),
                entry(2, &mesh.indices),
                entry(3, &mesh.labels),
            ],
        });
        let id = Some(wgpu::RenderPassColorAttachment {
            view: &targets.id,
            depth_slice: None,
            resolve_target: None,
            ops: wgpu::Operations {
                // NO_TRIANGLE.
                load: wgpu::LoadOp::Clear(wgpu::Color {
                    r: f64::from(u32::MAX),
                    // The bits of the cleared depth, 1.0.
                    g: f64::from(1.0f32.to_bits()),
                    b: 0.0,
                    a: 0.0,
                }),
                store: wgpu::StoreOp::Store,
            },
        });
        let timestamp_writes = ctx.render_writes(timed);
        let mut pass = ctx.encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("g-buffer"),
            color_attachments: &[id],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &targets.depth,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    // The id target keeps the depth the surface runs read.
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(if scene.cull_backfaces {
            &self.culling
        } else {
            &self.pipeline
        });
        pass.set_bind_group(0, &bind_group, &[]);
        pass.draw(0..3 * mesh.triangle_count, 0..1);
    }
}

/// A 3×3 matrix as WGSL's `mat3x3<f32>` holds it: three columns padded to 16 bytes.
pub(crate) fn mat3_columns(m: Mat3) -> [[f32; 4]; 3] {
    [m.x_axis, m.y_axis, m.z_axis].map(|c| c.extend(0.0).to_array())
}

/// A texture view's binding.
pub(crate) fn view_entry(binding: u32, view: &wgpu::TextureView) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: wgpu::BindingResource::TextureView(view),
    }
}

/// A whole-buffer binding.
pub(crate) fn entry(binding: u32, buffer: &wgpu::Buffer) -> wgpu::BindGroupEntry<'_> {
    wgpu::BindGroupEntry {
        binding,
        resource: buffer.as_entire_binding(),
    }
}
