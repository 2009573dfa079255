//! The shading passes: compute shaders over the G-buffer writing colour (and, where
//! recorded, intensity) buffers.

use bytemuck::{Pod, Zeroable};
use visage_render::shading::fastmath::Power;
use visage_render::shading::{Lobe, MAX_LIGHTS, SurfaceTerms};
use visage_render::{Scene, Shading};

use crate::gbuffer::{GTargets, entry, view_entry};
use crate::mesh_buffers::MeshBuffers;
use crate::pass::PassContext;
use crate::timing::TimedPass;

/// `Light` in `common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, Pod, Zeroable)]
pub(crate) struct LightEntry {
    dir: [f32; 4],
    half_vec: [f32; 4],
    color: [f32; 4],
}

crate::shaders::wgsl_mirror!(LightEntry, "Light", [dir, half_vec, color]);

/// `Shade` in `common.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct ShadeUniform {
    lights: [LightEntry; MAX_LIGHTS],
    view: [f32; 4],
    background: [f32; 4],
    albedo: [f32; 4],
    ka: f32,
    kd: f32,
    ks: f32,
    shininess: f32,
    light_count: u32,
    lobe: u32,
    int_power: u32,
    use_maps: u32,
    width: u32,
    height: u32,
    record: u32,
    has_uvs: u32,
    has_colours: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

crate::shaders::wgsl_mirror!(
    ShadeUniform,
    "Shade",
    [
        lights,
        view,
        background,
        albedo,
        ka,
        kd,
        ks,
        shininess,
        light_count,
        lobe,
        int_power,
        use_maps,
        width,
        height,
        record,
        has_uvs,
        has_colours,
        pad0,
        pad1,
        pad2,
    ]
);

impl ShadeUniform {
    /// The frame-constant terms of `scene` at `width × height`.
    pub(crate) fn of(scene: &Scene, lobe: Lobe, width: u32, height: u32, record: bool) -> Self {
        let has_uvs = scene.mesh.corner_uvs.is_some();
        let terms = SurfaceTerms::of(scene);
        let mut lights = [LightEntry::default(); MAX_LIGHTS];
        for (entry, l) in lights.iter_mut().zip(&terms.lights) {
            *entry = LightEntry {
                dir: l.dir.extend(l.l_dot_v).to_array(),
                half_vec: l.half.extend(0.0).to_array(),
                color: l.color.extend(0.0).to_array(),
            };
        }
        ShadeUniform {
            lights,
            view: scene.view_dir().extend(0.0).to_array(),
            background: scene.background.extend(1.0).to_array(),
            albedo: scene.material.albedo.extend(1.0).to_array(),
            ka: terms.ka,
            kd: terms.kd,
            ks: terms.ks,
            shininess: terms.shininess,
            light_count: terms.lights.len() as u32,
            lobe: match lobe {
                Lobe::Blinn => 0,
                Lobe::Reflect => 1,
            },
            int_power: u32::from(matches!(Power::of(terms.shininess), Power::Int(_))),
            use_maps: u32::from(scene.material.use_maps),
            width,
            height,
            record: u32::from(record),
            has_uvs: u32::from(has_uvs),
            has_colours: u32::from(scene.mesh.vertex_colours.is_some()),
            pad0: 0,
            pad1: 0,
            pad2: 0,
        }
    }
}

/// The per-pixel outputs of shading at one size.
pub(crate) struct ShadeTargets {
    pub(crate) colour: wgpu::Buffer,
    pub(crate) intensity: wgpu::Buffer,
}

impl ShadeTargets {
    pub(crate) fn new(device: &wgpu::Device, width: u32, height: u32) -> ShadeTargets {
        let px = u64::from(width) * u64::from(height);
        let buffer = |label, size| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            })
        };
        ShadeTargets {
            colour: buffer("colour", px * 16),
            intensity: buffer("intensity", px * 8),
        }
    }
}

/// One run of shading over a G-buffer: the mode, the targets it writes, whether it
/// records the intensities beside the colour, and how it is timed.
#[derive(Clone, Copy)]
pub(crate) struct ShadeRun<'a> {
    /// The mode and its parameters.
    pub(crate) shading: &'a Shading,
    /// The colour (and intensity) buffers written.
    pub(crate) out: &'a ShadeTargets,
    /// Whether the mean intensities are recorded (`Shade.record` in `common.wgsl`).
    pub(crate) intensities: bool,
    /// The frame's pass the run's time counts as (`None`: untimed).
    pub(crate) timed: Option<TimedPass>,
    /// Where exact Phong of the same pixels is also shaded, as a comparison's reference,
    /// when the mode's pass does it (see `Passes::shades_reference`).
    pub(crate) reference: Option<&'a ShadeTargets>,
}

/// The bind group every shading pass shares (group 0 of `common.wgsl`).
pub(crate) struct ShadeLayout {
    layout: wgpu::BindGroupLayout,
}

/// A compute-stage buffer binding.
pub(crate) fn buffer_entry(
    binding: u32,
    ty: wgpu::BufferBindingType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Buffer {
            ty,
            has_dynamic_offset: false,
            min_binding_size: None,
        },
        count: None,
    }
}

/// A compute-stage 2D texture binding.
pub(crate) fn texture_entry(
    binding: u32,
    sample_type: wgpu::TextureSampleType,
) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::Texture {
            sample_type,
            view_dimension: wgpu::TextureViewDimension::D2,
            multisampled: false,
        },
        count: None,
    }
}

/// The WGSL module `source`.
pub(crate) fn shader_module(
    device: &wgpu::Device,
    label: &'static str,
    source: &'static str,
) -> wgpu::ShaderModule {
    device.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some(label),
        source: wgpu::ShaderSource::Wgsl(source.into()),
    })
}

/// The compute pipeline of `entry_point` in `module`, its bind groups laid out as
/// `layouts` in group order.
pub(crate) fn compute_pipeline(
    device: &wgpu::Device,
    module: &wgpu::ShaderModule,
    layouts: &[Option<&wgpu::BindGroupLayout>],
    entry_point: &'static str,
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
        label: Some(entry_point),
        bind_group_layouts: layouts,
        immediate_size: 0,
    });
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(entry_point),
        layout: Some(&pipeline_layout),
        module,
        entry_point: Some(entry_point),
        compilation_options: wgpu::PipelineCompilationOptions {
            constants,
            ..Default::default()
        },
        cache: None,
    })
}

pub(crate) const READ: wgpu::BufferBindingType =
    wgpu::BufferBindingType::Storage { read_only: true };
pub(crate) const WRITE: wgpu::BufferBindingType =
    wgpu::BufferBindingType::Storage { read_only: false };

impl ShadeLayout {
    pub(crate) fn new(device: &wgpu::Device) -> ShadeLayout {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shade"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform),
                buffer_entry(1, READ),
                buffer_entry(2, READ),
                texture_entry(3, wgpu::TextureSampleType::Uint),
                buffer_entry(4, READ),
                buffer_entry(5, READ),
                buffer_entry(6, READ),
                buffer_entry(7, READ),
                buffer_entry(8, WRITE),
                buffer_entry(9, WRITE),
                buffer_entry(10, READ),
                buffer_entry(11, READ),
                buffer_entry(12, READ),
            ],
        });
        ShadeLayout { layout }
    }

    /// Writes the frame's terms and binds the mesh, its set-up (triangle rows and
    /// vertex normals), the context's visibility buffer and the outputs.
    pub(crate) fn bind(
        &self,
        ctx: &PassContext,
        terms: &ShadeUniform,
        mesh: &MeshBuffers,
        (triangle_rows, vertex_normals): (&wgpu::Buffer, &wgpu::Buffer),
        out: &ShadeTargets,
    ) -> wgpu::BindGroup {
        let g = ctx.g;
        let uniform = ctx.uniform(terms);
        ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shade"),
            layout: &self.layout,
            entries: &[
                uniform.entry(0),
                entry(1, triangle_rows),
                entry(2, vertex_normals),
                view_entry(3, &g.id),
                entry(4, &mesh.materials),
                entry(5, &mesh.triangle_material),
                entry(6, &mesh.texels),
                entry(7, &mesh.srgb_to_linear),
                entry(8, &out.colour),
                entry(9, &out.intensity),
                entry(10, &mesh.corner_uvs),
                entry(11, &mesh.indices),
                entry(12, &mesh.vertex_colours),
            ],
        })
    }
}

/// One compute pipeline of the shading shaders: group 0 is [`ShadeLayout`]'s, group 1
/// the mode's own resources where it has any.
pub(crate) struct ShadePipeline {
    pipeline: wgpu::ComputePipeline,
}

impl ShadePipeline {
    /// The pipeline of `entry_point` in `source` (which has `common.wgsl` prepended).
    pub(crate) fn new(
        device: &wgpu::Device,
        shared: &ShadeLayout,
        own: Option<&wgpu::BindGroupLayout>,
        (label, source): (&'static str, &'static str),
        entry_point: &'static str,
    ) -> ShadePipeline {
        ShadePipeline::with_constants(device, shared, own, (label, source), entry_point, &[])
    }

    /// [`new`](Self::new) with the shader's `override` constants set.
    pub(crate) fn with_constants(
        device: &wgpu::Device,
        shared: &ShadeLayout,
        own: Option<&wgpu::BindGroupLayout>,
        (label, source): (&'static str, &'static str),
        entry_point: &'static str,
        constants: &[(&str, f64)],
    ) -> ShadePipeline {
        let module = shader_module(device, label, source);
        let layouts = [Some(&shared.layout), own];
        let groups = if own.is_some() { 2 } else { 1 };
        let pipeline =
            compute_pipeline(device, &module, &layouts[..groups], entry_point, constants);
        ShadePipeline { pipeline }
    }

    /// Records one dispatch of `workgroups` with `groups` bound in order.
    pub(crate) fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        groups: &[&wgpu::BindGroup],
        workgroups: [u32; 2],
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        dispatch(encoder, &self.pipeline, groups, workgroups, timestamps);
    }

    /// Records one dispatch sized by the GPU at `args` ([`dispatch_indirect`]).
    pub(crate) fn record_indirect(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        groups: &[&wgpu::BindGroup],
        args: (&wgpu::Buffer, u64),
        timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
    ) {
        dispatch_indirect(encoder, &self.pipeline, groups, args, timestamps);
    }
}

/// Records one compute pass: `pipeline` over `workgroups` with `groups` bound in order.
pub(crate) fn dispatch(
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    groups: &[&wgpu::BindGroup],
    workgroups: [u32; 2],
    timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
) {
    begin_pass(encoder, pipeline, groups, timestamps).dispatch_workgroups(
        workgroups[0],
        workgroups[1],
        1,
    );
}

/// Records one dispatch whose workgroup counts the GPU wrote at `args` (a buffer and
/// the byte offset of its three words), with `groups` bound in order.
pub(crate) fn dispatch_indirect(
    encoder: &mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    groups: &[&wgpu::BindGroup],
    (buffer, offset): (&wgpu::Buffer, u64),
    timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
) {
    begin_pass(encoder, pipeline, groups, timestamps).dispatch_workgroups_indirect(buffer, offset);
}

/// A compute pass with `pipeline` set and `groups` bound in order.
fn begin_pass<'e>(
    encoder: &'e mut wgpu::CommandEncoder,
    pipeline: &wgpu::ComputePipeline,
    groups: &[&wgpu::BindGroup],
    timestamps: Option<wgpu::ComputePassTimestampWrites<'_>>,
) -> wgpu::ComputePass<'e> {
    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
        label: Some("compute"),
        timestamp_writes: timestamps,
    });
    pass.set_pipeline(pipeline);
    for (i, group) in groups.iter().enumerate() {
        pass.set_bind_group(i as u32, *group, &[]);
    }
    pass
}

/// The pixels of one workgroup of the per-pixel passes (their `@workgroup_size(32, 8)`):
/// rows of 32 so that a warp's loads and stores are neighbouring pixels, and 256
/// invocations a group, which on lavapipe costs 7 % less than 8 × 8 in one A/B.
pub(crate) const PIXEL_TILE: [u32; 2] = [32, 8];

/// Workgroups of [`PIXEL_TILE`] covering `width × rows` pixels.
pub(crate) fn tiles(width: u32, rows: u32) -> [u32; 2] {
    [width.div_ceil(PIXEL_TILE[0]), rows.div_ceil(PIXEL_TILE[1])]
}

/// Workgroups of [`PIXEL_TILE`] covering the G-buffer.
pub(crate) fn pixel_workgroups(g: &GTargets) -> [u32; 2] {
    tiles(g.width, g.height)
}
