//! The viewport's picture on the GPU (`shaders/compose.wgsl`): a shaded frame as the
//! app shows it (image, error heatmap, split, regions), in an RGBA8 texture of sRGB
//! codes (what egui's renderer samples: gamma-encoded `Rgba8Unorm`), so a frame
//! reaches the screen without a trip through the host.

use bytemuck::{Pod, Zeroable};
use visage_core::regions::Region;

use crate::gbuffer::{GTargets, entry};
use crate::shade::{
    READ, ShadeTargets, buffer_entry, compute_pipeline, dispatch, shader_module, texture_entry,
    uniform_buffer,
};

/// What the picture shows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GpuView {
    /// The mode's frame.
    Image,
    /// Its error against the GPU's exact Phong, on a log scale to the frame's largest
    /// error (the app's heatmap view).
    Heatmap,
    /// Phong left of `at` (0–1 of the width), the mode right of it.
    Split {
        /// Where the divider is, 0–1 of the width.
        at: f32,
    },
    /// The frame tinted by region; `hidden` regions (by id) stay untinted.
    Regions {
        /// Regions left untinted, by id.
        hidden: [bool; 8],
    },
}

/// `Compose` in `compose.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct ComposeUniform {
    width: u32,
    height: u32,
    view: u32,
    split_x: u32,
    hidden: u32,
    pad: [u32; 3],
    region_colour: [[u32; 4]; 8],
}

/// The picture's texture: written as RGBA8 (storage), sampled by the UI.
pub(crate) struct Picture {
    pub(crate) texture: wgpu::Texture,
    storage: wgpu::TextureView,
    /// The view the UI samples: the bytes are sRGB codes, as egui's own textures.
    pub(crate) sampled: wgpu::TextureView,
}

/// The compose pipeline and the picture.
pub(crate) struct ComposePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    uniform: wgpu::Buffer,
    pub(crate) picture: Option<Picture>,
}

impl ComposePass {
    pub(crate) fn new(device: &wgpu::Device) -> ComposePass {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("compose"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform),
                buffer_entry(1, READ),
                buffer_entry(2, READ),
                buffer_entry(3, READ),
                texture_entry(4, wgpu::TextureSampleType::Uint),
                wgpu::BindGroupLayoutEntry {
                    binding: 5,
                    visibility: wgpu::ShaderStages::COMPUTE,
                    ty: wgpu::BindingType::StorageTexture {
                        access: wgpu::StorageTextureAccess::WriteOnly,
                        format: wgpu::TextureFormat::Rgba8Unorm,
                        view_dimension: wgpu::TextureViewDimension::D2,
                    },
                    count: None,
                },
            ],
        });
        let module = shader_module(device, "compose", crate::shaders::COMPOSE);
        let pipeline = compute_pipeline(device, &module, &[Some(&layout)], "compose_view");
        ComposePass {
            layout,
            pipeline,
            uniform: uniform_buffer::<ComposeUniform>(device, "compose terms"),
            picture: None,
        }
    }

    /// Records the picture of `view` from `test` (the mode), `reference` (Phong) and
    /// the heatmap buffer `heat`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        g: &GTargets,
        test: &ShadeTargets,
        reference: &ShadeTargets,
        heat: &wgpu::Buffer,
        view: GpuView,
    ) {
        let (w, h) = (g.width, g.height);
        if self
            .picture
            .as_ref()
            .is_none_or(|p| (p.texture.width(), p.texture.height()) != (w, h))
        {
            let texture = device.create_texture(&wgpu::TextureDescriptor {
                label: Some("viewport picture"),
                size: wgpu::Extent3d {
                    width: w,
                    height: h,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: wgpu::TextureFormat::Rgba8Unorm,
                usage: wgpu::TextureUsages::STORAGE_BINDING
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_SRC,
                view_formats: &[],
            });
            let storage = texture.create_view(&Default::default());
            let sampled = texture.create_view(&wgpu::TextureViewDescriptor {
                usage: Some(wgpu::TextureUsages::TEXTURE_BINDING),
                ..Default::default()
            });
            self.picture = Some(Picture {
                texture,
                storage,
                sampled,
            });
        }
        let Some(picture) = &self.picture else {
            return;
        };
        let (kind, split_x, hidden) = match view {
            GpuView::Image => (0, 0, 0),
            GpuView::Heatmap => (1, 0, 0),
            GpuView::Split { at } => (2, (at.clamp(0.0, 1.0) * w as f32) as u32, 0),
            GpuView::Regions { hidden } => (
                3,
                0,
                hidden
                    .iter()
                    .enumerate()
                    .map(|(r, &h)| u32::from(h) << r)
                    .sum(),
            ),
        };
        let terms = ComposeUniform {
            width: w,
            height: h,
            view: kind,
            split_x,
            hidden,
            pad: [0; 3],
            region_colour: std::array::from_fn(|r| {
                let [red, green, blue] =
                    Region::from_id(r as u8).unwrap_or(Region::Outside).colour();
                [u32::from(red), u32::from(green), u32::from(blue), 0]
            }),
        };
        queue.write_buffer(&self.uniform, 0, bytemuck::bytes_of(&terms));
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("compose"),
            layout: &self.layout,
            entries: &[
                entry(0, &self.uniform),
                entry(1, &test.colour),
                entry(2, &reference.colour),
                entry(3, heat),
                wgpu::BindGroupEntry {
                    binding: 4,
                    resource: wgpu::BindingResource::TextureView(&g.id),
                },
                wgpu::BindGroupEntry {
                    binding: 5,
                    resource: wgpu::BindingResource::TextureView(&picture.storage),
                },
            ],
        });
        dispatch(
            encoder,
            &self.pipeline,
            &[&group],
            [w.div_ceil(8), h.div_ceil(8)],
            None,
        );
    }
}
