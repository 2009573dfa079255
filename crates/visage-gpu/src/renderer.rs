//! The GPU renderer: a scene and a shading mode in, the core's [`Frame`] (or its error
//! metrics against the GPU's own Phong) out.

use std::time::Instant;

use image::RgbImage;
use visage_core::heatmap::HeatmapScale;
use visage_core::raster::NO_TRIANGLE;
use visage_core::shading::{Lobe, MAX_LIGHTS, PlanCosts};
use visage_core::{Frame, Scene, Shading, ShadingMode};

use crate::compose::{ComposePass, GpuView};
use crate::gbuffer::{GBufferPass, GTargets};
use crate::gouraud::GouraudPass;
use crate::mesh_buffers::{MeshBuffers, MeshUpload};
use crate::metrics::{GpuMetrics, MetricsPass};
use crate::poly::{GpuInterval, Layout, PolyPass, decode_plan, layout_of};
use crate::readback;
use crate::shade::{ShadeLayout, ShadePipeline, ShadeTargets, ShadeUniform, pixel_workgroups};
use crate::timing::{PassTimer, span_writes};
use crate::{Gpu, GpuError};

/// The largest frame side the renderer draws (a screenshot's limit).
pub const MAX_SIDE: u32 = 8192;

/// A frame drawn on the GPU and read back, with the time it took.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    /// The frame, as the core's renderer fills it.
    pub frame: Frame,
    /// Wall time from recording to the frame read back, in milliseconds.
    pub frame_ms: f64,
    /// GPU time of the G-buffer pass, from timestamp queries (`None` without them).
    pub raster_ms: Option<f64>,
    /// GPU time of the shading pass, likewise.
    pub shade_ms: Option<f64>,
}

/// A frame's errors against the GPU's exact Phong of the same G-buffer, measured on the
/// GPU, with what else was asked for.
#[derive(Clone, Debug)]
pub struct GpuComparison {
    /// The figures, overall and per region, and the time each part took.
    pub measured: GpuViewFrame,
    /// The error heatmap with its legend, where asked for.
    pub heatmap: Option<RgbImage>,
    /// The frame itself, where asked for.
    pub frame: Option<Frame>,
}

/// A frame measured on the GPU (`compare`) or a picture drawn by
/// [`GpuRenderer::render_view`]: the mode's errors and the time each part took.
#[derive(Clone, Debug)]
pub struct GpuViewFrame {
    /// The mode against the GPU's exact Phong.
    pub metrics: GpuMetrics,
    /// Wall time from recording to the figures read back, ms.
    pub frame_ms: f64,
    /// GPU time of the G-buffer pass (timestamp queries; `None` without them).
    pub raster_ms: Option<f64>,
    /// GPU time of the mode's shading.
    pub shade_ms: Option<f64>,
    /// GPU time of the reductions (and heatmap).
    pub metrics_ms: Option<f64>,
}

/// The interval layout of the last polynomial frame, with the ids and depth it was
/// laid out from (what the core's planner is checked against).
#[derive(Clone, Debug)]
pub struct GpuPlan {
    /// Frame width.
    pub width: u32,
    /// Frame height.
    pub height: u32,
    /// Each row's intervals, left to right.
    pub rows: Vec<Vec<GpuInterval>>,
    /// The G-buffer's id per pixel: `triangle | region << 25 | front << 28`, or
    /// `u32::MAX` where nothing is drawn.
    pub ids: Vec<u32>,
    /// The G-buffer's depth per pixel (clip z over w; 1 where nothing is drawn).
    pub depth: Vec<f32>,
}

/// The targets of one frame size: the G-buffer, the shaded frame and, for metrics,
/// the reference Phong frame.
struct Targets {
    g: GTargets,
    out: ShadeTargets,
    reference: Option<ShadeTargets>,
}

/// The shading passes, apart from the targets they write (so both can be borrowed).
struct Passes {
    shade: ShadeLayout,
    exact: ShadePipeline,
    gouraud: GouraudPass,
    poly: PolyPass,
}

/// Draws scenes on one device, keeping its pipelines, the mesh's buffers and the
/// targets between frames.
pub struct GpuRenderer {
    gpu: Gpu,
    gbuffer: GBufferPass,
    passes: Passes,
    metrics: MetricsPass,
    compose: ComposePass,
    /// The last frame laid out intervals.
    planned: bool,
    mesh: Option<MeshBuffers>,
    /// What the last change of mesh or labels uploaded.
    last_upload: Option<MeshUpload>,
    targets: Option<Targets>,
    timer: Option<PassTimer>,
}

impl GpuRenderer {
    /// Storage buffers one shading stage binds at most (the polynomial passes).
    pub const STORAGE_BUFFERS_PER_STAGE: u32 = 11;

    /// Builds the pipelines on `gpu`'s device, or says why the device cannot run them
    /// (a device made with default limits, such as a window's, may bind too few
    /// storage buffers; [`Gpu::device_descriptor`] asks for enough).
    pub fn try_new(gpu: Gpu) -> Result<GpuRenderer, GpuError> {
        let limits = gpu.device.limits();
        if limits.max_storage_buffers_per_shader_stage < Self::STORAGE_BUFFERS_PER_STAGE
            || limits.max_bind_groups < 2
            || limits.max_storage_textures_per_shader_stage < 1
        {
            return Err(GpuError::NoDevice {
                adapter: gpu.info.name.clone(),
                reason: format!(
                    "the device binds {} storage buffers per shader stage, {} are needed",
                    limits.max_storage_buffers_per_shader_stage,
                    Self::STORAGE_BUFFERS_PER_STAGE
                ),
            });
        }
        Ok(GpuRenderer::new(gpu))
    }

    /// Builds the pipelines on `gpu`'s device (made with [`Gpu::device_descriptor`]).
    pub fn new(gpu: Gpu) -> GpuRenderer {
        let device = &gpu.device;
        let shade = ShadeLayout::new(device);
        GpuRenderer {
            gbuffer: GBufferPass::new(device),
            passes: Passes {
                exact: ShadePipeline::new(
                    device,
                    &shade,
                    None,
                    ("shade_exact", crate::shaders::SHADE_EXACT),
                    "shade_exact",
                ),
                gouraud: GouraudPass::new(device, &shade),
                poly: PolyPass::new(device, &shade),
                shade,
            },
            metrics: MetricsPass::new(device),
            compose: ComposePass::new(device),
            planned: false,
            mesh: None,
            last_upload: None,
            targets: None,
            timer: PassTimer::new(device),
            gpu,
        }
    }

    /// The device drawn on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// What the last change of mesh or labels uploaded: after an edit of the same
    /// surface, only the vertices it changed.
    pub fn last_upload(&self) -> Option<MeshUpload> {
        self.last_upload
    }

    /// Whether the renderer draws `shading`: every mode but `datapath`, which is the
    /// CPU's.
    pub fn draws(shading: &Shading) -> bool {
        matches!(
            shading.mode,
            ShadingMode::Phong
                | ShadingMode::PhongScalar
                | ShadingMode::PhongReflect
                | ShadingMode::Gouraud
        ) || layout_of(shading).is_some()
    }

    /// Checks `shading` and the size, and makes the mesh's buffers and the targets.
    fn prepare(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        reference: bool,
    ) -> Result<(), GpuError> {
        if !Self::draws(shading) {
            return Err(GpuError::Unsupported(shading.mode.name()));
        }
        shading.validate().map_err(GpuError::Device)?;
        let side = width.max(height);
        if width == 0 || height == 0 || side > MAX_SIDE {
            return Err(GpuError::TooLarge {
                what: "the frame side",
                size: u64::from(side),
                limit: u64::from(MAX_SIDE),
            });
        }
        self.sync_mesh(scene)?;
        let device = &self.gpu.device;
        if self
            .targets
            .as_ref()
            .is_none_or(|t| (t.g.width, t.g.height) != (width, height))
        {
            self.targets = None;
            self.targets = Some(Targets {
                g: GTargets::new(device, width, height),
                out: ShadeTargets::new(device, width, height),
                reference: None,
            });
        }
        if let Some(t) = self
            .targets
            .as_mut()
            .filter(|t| reference && t.reference.is_none())
        {
            t.reference = Some(ShadeTargets::new(device, width, height));
        }
        Ok(())
    }

    /// Makes the mesh buffers hold `scene`'s mesh and labels: an edit of the same
    /// surface rewrites only the vertices it changed, anything else is uploaded anew.
    fn sync_mesh(&mut self, scene: &Scene) -> Result<(), GpuError> {
        let device = &self.gpu.device;
        if self
            .mesh
            .as_ref()
            .is_none_or(|m| !m.holds(&scene.mesh, &scene.labels))
        {
            let started = Instant::now();
            let edit = self
                .mesh
                .as_mut()
                .and_then(|m| m.update(&self.gpu.queue, &scene.mesh, &scene.labels));
            self.last_upload = match edit {
                Some(upload) => Some(upload),
                None => {
                    self.mesh = None;
                    let buffers = MeshBuffers::new(device, &scene.mesh, &scene.labels)?;
                    self.mesh = Some(buffers);
                    let n = scene.mesh.vertex_count();
                    Some(MeshUpload {
                        vertices: n,
                        bytes: (n * 28) as u64,
                        writes: 1,
                        whole: true,
                        ms: started.elapsed().as_secs_f64() * 1e3,
                    })
                }
            };
        }
        Ok(())
    }

    /// Uploads `scene`'s mesh and labels as the next frame would, and waits until the
    /// GPU has them: what an edit costs before its frame is drawn.
    pub fn upload(&mut self, scene: &Scene) -> Result<MeshUpload, GpuError> {
        let started = Instant::now();
        self.last_upload = None;
        self.sync_mesh(scene)?;
        self.gpu.queue.submit([]);
        readback::wait(&self.gpu.device)?;
        let mut upload = self.last_upload.unwrap_or_default();
        upload.ms = started.elapsed().as_secs_f64() * 1e3;
        Ok(upload)
    }

    /// Draws `scene` at `width × height` in `shading`'s mode and reads the frame back.
    pub fn render(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
    ) -> Result<GpuFrame, GpuError> {
        self.prepare(scene, width, height, shading, false)?;
        let started = Instant::now();
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let (Some(mesh), Some(t)) = (&self.mesh, &self.targets) else {
            return Err(GpuError::Device("the mesh or targets were not made".into()));
        };
        let timer = self.timer.as_ref();
        let mut encoder = device.create_command_encoder(&Default::default());
        self.gbuffer.record(
            device,
            queue,
            &mut encoder,
            scene,
            mesh,
            &t.g,
            timer.map(|t| t.render(0)),
        );
        self.planned = self.passes.record(
            device,
            queue,
            &mut encoder,
            scene,
            shading,
            mesh,
            &t.g,
            &t.out,
            shading.record_intensities,
            timer.map(|t| t.slot(1)),
        );
        if let Some(timer) = timer {
            timer.resolve(&mut encoder, 2);
        }
        queue.submit([encoder.finish()]);
        let frame = read_frame(device, queue, scene, t, shading.record_intensities)?;
        let frame_ms = started.elapsed().as_secs_f64() * 1e3;
        let passes = timer.map(|t| t.read(device, queue, 2)).transpose()?;
        Ok(GpuFrame {
            frame,
            frame_ms,
            raster_ms: passes.as_ref().map(|p| p[0]),
            shade_ms: passes.as_ref().map(|p| p[1]),
        })
    }

    /// Draws `scene` in `shading`'s mode and in exact Phong from one G-buffer and
    /// measures the mode's errors on the GPU: the figures of the core's
    /// `metrics::compare` and `compare_regions`, and with `heatmap` the core's error
    /// heatmap. The frame is read back only with `want_frame`.
    pub fn compare(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        heatmap: Option<HeatmapScale>,
        want_frame: bool,
    ) -> Result<GpuComparison, GpuError> {
        let measured = self.measure(scene, width, height, shading, heatmap, None)?;
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let heatmap = heatmap
            .map(|scale| {
                let largest = measured.metrics.overall.max_err_lsb as f32;
                self.metrics.read_heatmap(device, queue, scale, largest)
            })
            .transpose()?;
        let frame = match (&self.targets, want_frame) {
            (Some(t), true) => Some(read_frame(device, queue, scene, t, true)?),
            _ => None,
        };
        Ok(GpuComparison {
            measured,
            heatmap,
            frame,
        })
    }

    /// Draws the viewport's picture of `view` for `scene` in `shading`'s mode into a
    /// texture ([`GpuRenderer::picture`]), with the mode's errors against the GPU's
    /// exact Phong: nothing but the figures is read back.
    pub fn render_view(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        view: GpuView,
    ) -> Result<GpuViewFrame, GpuError> {
        let heatmap = (view == GpuView::Heatmap).then_some(HeatmapScale {
            max_lsb: None,
            log: true,
        });
        self.measure(scene, width, height, shading, heatmap, Some(view))
    }

    /// The texture of the last [`GpuRenderer::render_view`], as a UI samples it: an
    /// `Rgba8Unorm` view of sRGB codes (what egui's renderer takes).
    pub fn picture(&self) -> Option<&wgpu::TextureView> {
        self.compose.picture.as_ref().map(|p| &p.sampled)
    }

    /// The last picture read back (screenshots and tests).
    pub fn read_picture(&self) -> Result<RgbImage, GpuError> {
        let Some(picture) = &self.compose.picture else {
            return Err(GpuError::Device("no picture was drawn".into()));
        };
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let texels = readback::read_texture_u32(device, queue, &picture.texture)?;
        let (w, h) = (picture.texture.width(), picture.texture.height());
        let bytes = texels
            .iter()
            .flat_map(|t| {
                [
                    (t & 0xff) as u8,
                    (t >> 8 & 0xff) as u8,
                    (t >> 16 & 0xff) as u8,
                ]
            })
            .collect();
        RgbImage::from_raw(w, h, bytes)
            .ok_or_else(|| GpuError::Device("the picture's size does not fit its texels".into()))
    }

    /// The mode and exact Phong from one G-buffer, the mode's errors reduced, and with
    /// `view` its picture composed.
    fn measure(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        heatmap: Option<HeatmapScale>,
        view: Option<GpuView>,
    ) -> Result<GpuViewFrame, GpuError> {
        self.prepare(scene, width, height, shading, true)?;
        let started = Instant::now();
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let (Some(mesh), Some(t)) = (&self.mesh, &self.targets) else {
            return Err(GpuError::Device("the mesh or targets were not made".into()));
        };
        let Some(reference) = &t.reference else {
            return Err(GpuError::Device(
                "the reference targets were not made".into(),
            ));
        };
        let timer = self.timer.as_ref();
        // The reference first, in its own submission: the shading terms are one
        // uniform, written once per submission.
        let mut encoder = device.create_command_encoder(&Default::default());
        self.gbuffer.record(
            device,
            queue,
            &mut encoder,
            scene,
            mesh,
            &t.g,
            timer.map(|t| t.render(0)),
        );
        self.passes.record(
            device,
            queue,
            &mut encoder,
            scene,
            &Shading::new(ShadingMode::Phong),
            mesh,
            &t.g,
            reference,
            true,
            None,
        );
        queue.submit([encoder.finish()]);
        let mut encoder = device.create_command_encoder(&Default::default());
        self.planned = self.passes.record(
            device,
            queue,
            &mut encoder,
            scene,
            shading,
            mesh,
            &t.g,
            &t.out,
            true,
            timer.map(|t| t.slot(1)),
        );
        self.metrics.record(
            device,
            queue,
            &mut encoder,
            &t.g,
            &t.out,
            reference,
            heatmap,
            timer.map(|t| t.slot(2)),
        );
        if let (Some(view), Some(heat)) = (view, self.metrics.heat_buffer()) {
            self.compose.record(
                device,
                queue,
                &mut encoder,
                &t.g,
                &t.out,
                reference,
                heat,
                view,
            );
        }
        if let Some(timer) = timer {
            timer.resolve(&mut encoder, 3);
        }
        queue.submit([encoder.finish()]);
        let metrics = self.metrics.read(device, queue)?;
        let frame_ms = started.elapsed().as_secs_f64() * 1e3;
        let passes = timer.map(|t| t.read(device, queue, 3)).transpose()?;
        Ok(GpuViewFrame {
            metrics,
            frame_ms,
            raster_ms: passes.as_ref().map(|p| p[0]),
            shade_ms: passes.as_ref().map(|p| p[1]),
            metrics_ms: passes.as_ref().map(|p| p[2]),
        })
    }

    /// Reads back the interval layout of the last frame, which must have been drawn in
    /// a polynomial mode.
    pub fn read_plan(&self) -> Result<GpuPlan, GpuError> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let (Some(plan), Some(t), true) = (&self.passes.poly.plan, &self.targets, self.planned)
        else {
            return Err(GpuError::Device(
                "no frame was drawn in a polynomial mode".into(),
            ));
        };
        let words = readback::read_buffer(device, queue, plan)?;
        let words: &[u32] = bytemuck::cast_slice(&words);
        Ok(GpuPlan {
            width: t.g.width,
            height: t.g.height,
            rows: decode_plan(words, t.g.width, t.g.height),
            ids: readback::read_texture_u32(device, queue, &t.g.id_texture)?,
            depth: readback::read_texture_u32(device, queue, &t.g.depth_texture)?
                .into_iter()
                .map(f32::from_bits)
                .collect(),
        })
    }
}

impl Passes {
    /// Records the shading of `shading` into `out`; true where it laid out intervals.
    #[allow(clippy::too_many_arguments)]
    fn record(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        encoder: &mut wgpu::CommandEncoder,
        scene: &Scene,
        shading: &Shading,
        mesh: &MeshBuffers,
        g: &GTargets,
        out: &ShadeTargets,
        record: bool,
        timestamps: Option<(&wgpu::QuerySet, u32)>,
    ) -> bool {
        let lobe = match shading.mode {
            ShadingMode::PhongReflect => Lobe::Reflect,
            _ => Lobe::Blinn,
        };
        let terms = ShadeUniform::of(scene, lobe, g.width, g.height, record);
        let shared = self.shade.bind(device, queue, &terms, mesh, g, out);
        let layout = layout_of(shading).filter(|layout| {
            // `adaptive-auto` whose costs say nodes cannot pay anywhere is `phong`, as
            // in the core.
            *layout != Layout::Auto
                || PlanCosts::of(
                    shading.auto_cost,
                    scene.lights.len().min(MAX_LIGHTS),
                    shading.eval,
                )
                .can_pay()
        });
        if let Some(layout) = layout {
            self.poly.record(
                device, queue, encoder, scene, shading, layout, mesh, g, &shared, timestamps,
            );
            return true;
        }
        if shading.mode == ShadingMode::Gouraud {
            self.gouraud.record(
                device,
                queue,
                encoder,
                scene,
                mesh,
                &shared,
                pixel_workgroups(g),
                timestamps,
            );
        } else {
            let writes = span_writes(timestamps, true, true);
            self.exact
                .record(encoder, &[&shared], pixel_workgroups(g), writes);
        }
        false
    }
}

/// The shaded frame of `t` read back as the core's frame.
fn read_frame(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    scene: &Scene,
    t: &Targets,
    intensities: bool,
) -> Result<Frame, GpuError> {
    let colour = readback::read_buffer(device, queue, &t.out.colour)?;
    let ids = readback::read_texture_u32(device, queue, &t.g.id_texture)?;
    let mut frame = Frame::new(t.g.width, t.g.height, scene.background);
    let colour: &[[f32; 4]] = bytemuck::cast_slice(&colour);
    for (i, c) in colour.iter().enumerate() {
        (frame.r[i], frame.g[i], frame.b[i]) = (c[0], c[1], c[2]);
    }
    for (t, id) in frame.triangle.iter_mut().zip(ids) {
        *t = if id == NO_TRIANGLE {
            NO_TRIANGLE
        } else {
            id & 0x01ff_ffff
        };
    }
    if intensities {
        let bytes = readback::read_buffer(device, queue, &t.out.intensity)?;
        let pairs: &[[f32; 2]] = bytemuck::cast_slice(&bytes);
        frame.diffuse = pairs.iter().map(|p| p[0]).collect();
        frame.specular = pairs.iter().map(|p| p[1]).collect();
    } else {
        frame.diffuse.clear();
        frame.specular.clear();
    }
    Ok(frame)
}
