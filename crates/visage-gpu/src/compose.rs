//! The viewport's picture on the GPU (`shaders/compose.wgsl`): a shaded frame as the
//! app shows it (image, error heatmap, split, regions, before | after, displacement),
//! in an RGBA8 texture of sRGB
//! codes (what egui's renderer samples: gamma-encoded `Rgba8Unorm`), so a frame
//! reaches the screen without a trip through the host.

use bytemuck::{Pod, Zeroable};
use visage_mesh::color::Srgb8Table;
use visage_render::Scene;
use visage_render::picture::Picture;
use visage_render::region::Region;

use crate::gbuffer::{entry, view_entry};
use crate::mesh_buffers::MeshBuffers;
use crate::pass::PassContext;
use crate::shade::{
    READ, ShadeTargets, buffer_entry, compute_pipeline, dispatch, shader_module, texture_entry,
    tiles,
};
use crate::timing::{TimedPass, span_writes};

/// `Compose` in `compose.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct ComposeUniform {
    clip_from_model: [[f32; 4]; 4],
    width: u32,
    height: u32,
    view: u32,
    split_x: u32,
    hidden: u32,
    y0: u32,
    rows: u32,
    scale_mm: f32,
    region_colour: [[u32; 4]; 8],
}

crate::shaders::wgsl_mirror!(
    ComposeUniform,
    "Compose",
    [
        clip_from_model,
        width,
        height,
        view,
        split_x,
        hidden,
        y0,
        rows,
        scale_mm,
        region_colour
    ]
);

/// The picture's texture: written as RGBA8 (storage), sampled by the UI.
pub(crate) struct PictureTexture {
    pub(crate) texture: wgpu::Texture,
    storage: wgpu::TextureView,
    /// The view the UI samples: the bytes are sRGB codes, as egui's own textures.
    pub(crate) sampled: wgpu::TextureView,
}

/// The compose pipeline and the picture.
pub(crate) struct ComposePass {
    layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    /// The displacement view's red–blue map (`visage_render::heatmap::displacement_colour`).
    diverging: wgpu::Buffer,
    /// Each vertex's signed displacement, mm; one word when there is none.
    signed_mm: wgpu::Buffer,
    /// The core's sRGB code table ([`srgb_code_words`]).
    srgb_codes: wgpu::Buffer,
    pub(crate) picture: Option<PictureTexture>,
}

/// The shaded frames a picture is composed from.
pub(crate) struct Sources<'a> {
    /// The mode's frame.
    pub(crate) test: &'a ShadeTargets,
    /// Phong of the same G-buffer (split), the face before the edit (before | after) or
    /// the grey base (displacement).
    pub(crate) left: &'a ShadeTargets,
    /// The heatmap (RGBA8 per pixel).
    pub(crate) heat: &'a wgpu::Buffer,
    /// The edited mesh.
    pub(crate) mesh: &'a MeshBuffers,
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
                buffer_entry(6, READ),
                buffer_entry(7, READ),
                buffer_entry(8, READ),
                buffer_entry(9, READ),
                buffer_entry(10, READ),
            ],
        });
        use wgpu::util::DeviceExt;
        let map: Vec<[f32; 4]> = (0..256u32)
            .map(|k| {
                let [r, g, b] = visage_render::heatmap::displacement_colour(f64::from(k) / 255.0);
                [f32::from(r), f32::from(g), f32::from(b), 0.0]
            })
            .collect();
        let storage = |label, contents: &[u8]| {
            device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            })
        };
        let module = shader_module(device, "compose", crate::shaders::COMPOSE);
        let pipeline = compute_pipeline(device, &module, &[Some(&layout)], "compose_view", &[]);
        ComposePass {
            layout,
            pipeline,
            diverging: storage("red-blue", bytemuck::cast_slice(&map)),
            signed_mm: storage("signed displacement", &[0; 4]),
            srgb_codes: storage("sRGB codes", bytemuck::cast_slice(&srgb_code_words())),
            picture: None,
        }
    }

    /// Holds `signed_mm` for the displacement view (an empty slice: none).
    pub(crate) fn set_displacement(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        signed_mm: &[f32],
    ) {
        let bytes: &[u8] = bytemuck::cast_slice(signed_mm);
        if bytes.is_empty() {
            return;
        }
        if self.signed_mm.size() != bytes.len() as u64 {
            self.signed_mm = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("signed displacement"),
                size: bytes.len() as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
        }
        queue.write_buffer(&self.signed_mm, 0, bytes);
    }

    /// Records the rows of `view` that the context's G-buffer holds into the frame's
    /// picture, from `sources`.
    pub(crate) fn record(
        &mut self,
        ctx: &mut PassContext,
        scene: &Scene,
        sources: &Sources,
        view: Picture,
    ) {
        let g = ctx.g;
        let (w, h) = (g.width, g.frame_height);
        if self
            .picture
            .as_ref()
            .is_none_or(|p| (p.texture.width(), p.texture.height()) != (w, h))
        {
            let texture = ctx.device.create_texture(&wgpu::TextureDescriptor {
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
            self.picture = Some(PictureTexture {
                texture,
                storage,
                sampled,
            });
        }
        let Some(picture) = &self.picture else {
            return;
        };
        let split_x = |at: f32| (at.clamp(0.0, 1.0) * w as f32) as u32;
        let (kind, split_x, hidden, scale_mm) = match view {
            Picture::Image => (0, 0, 0, 1.0),
            Picture::Heatmap => (1, 0, 0, 1.0),
            Picture::Split { at } => (2, split_x(at), 0, 1.0),
            Picture::Regions { hidden } => (
                3,
                0,
                hidden
                    .iter()
                    .enumerate()
                    .map(|(r, &h)| u32::from(h) << r)
                    .sum(),
                1.0,
            ),
            Picture::BeforeAfter { at } => (4, split_x(at), 0, 1.0),
            Picture::Displacement { scale_mm } => (5, 0, 0, scale_mm.max(1e-3)),
        };
        let terms = ComposeUniform {
            clip_from_model: g.clip_from_model(scene).to_cols_array_2d(),
            width: w,
            height: g.height,
            view: kind,
            split_x,
            hidden,
            y0: g.y0,
            rows: g.rows(),
            scale_mm,
            region_colour: std::array::from_fn(|r| {
                let [red, green, blue] =
                    Region::from_id(r as u8).unwrap_or(Region::Outside).colour();
                [u32::from(red), u32::from(green), u32::from(blue), 0]
            }),
        };
        let uniform = ctx.uniform(&terms);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("compose"),
            layout: &self.layout,
            entries: &[
                uniform.entry(0),
                entry(1, &sources.test.colour),
                entry(2, &sources.left.colour),
                entry(3, sources.heat),
                view_entry(4, &g.id),
                view_entry(5, &picture.storage),
                entry(6, &sources.mesh.positions),
                entry(7, &sources.mesh.indices),
                entry(8, &self.signed_mm),
                entry(9, &self.diverging),
                entry(10, &self.srgb_codes),
            ],
        });
        let span = ctx.span(Some(TimedPass::Compose));
        dispatch(
            &mut ctx.encoder,
            &self.pipeline,
            &[&group],
            tiles(w, g.rows()),
            span_writes(span, true, true),
        );
    }
}

/// `compose.wgsl`'s `srgb_codes`: the core's [`Srgb8Table`] as words, each code's first
/// linear value (256 words, the last past every value), then the buckets' codes four a
/// word, so the picture encodes a colour exactly as the core's `Frame::to_srgb8` does.
fn srgb_code_words() -> Vec<u32> {
    let table = Srgb8Table::get();
    let starts = table.starts.iter().chain([&2.0]).map(|v| v.to_bits());
    let buckets = table.buckets.chunks(4).map(|four| {
        four.iter()
            .enumerate()
            .fold(0, |word, (i, &code)| word | u32::from(code) << (8 * i))
    });
    starts.chain(buckets).collect()
}
