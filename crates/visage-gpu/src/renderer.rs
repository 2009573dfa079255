//! The GPU renderer: a scene and a shading mode in, the core's [`Frame`] (or its error
//! metrics against the GPU's own Phong) out.

use std::collections::VecDeque;
use std::time::Instant;

use image::{Rgb, RgbImage};
use visage_render::backend::FrameSync;
use visage_render::heatmap::{self, HeatmapScale};
use visage_render::raster::NO_TRIANGLE;
use visage_render::shading::{Lobe, MAX_LIGHTS, PlanCosts};
use visage_render::{Frame, FramePlanes, Scene, Shading, ShadingMode};

use visage_render::picture::{EditInputs, Picture};

use crate::compose::{ComposePass, Sources};
use crate::gbuffer::{GBufferPass, GTargets};
use crate::gouraud::GouraudPass;
use crate::mesh_buffers::{MeshBuffers, MeshUpload};
use crate::metrics::{GpuMetrics, MetricsPass, RegionSums, sums_of};
use crate::pass::{GpuScene, PassContext, UniformArena};
use crate::poly::{
    GpuInterval, Layout, Planning, PolyPass, ROW_CHUNK_PX, decode_plan, in_rows, layout_of,
    row_lanes, row_subgroups,
};
use crate::readback::{self, InFlight, Mapped, Readback, ReadbackBelt};
use crate::setup::SetupPass;
use crate::shade::{
    PIXEL_TILE, ShadeLayout, ShadePipeline, ShadeRun, ShadeTargets, ShadeUniform, pixel_workgroups,
};
use crate::timing::{PassTimer, PassTimes, TimedPass, span_writes};
use crate::{Gpu, GpuError};

/// The largest frame side the renderer draws (a screenshot's limit).
pub const MAX_SIDE: u32 = 8192;

/// The most pixels one pass draws unless told otherwise ([`GpuRenderer::set_pass_pixels`]):
/// a larger frame is drawn in strips of full rows, which keeps its buffers within every
/// device's binding limits and about 0.5 GB.
pub const PASS_PIXELS: u64 = 2048 * 2048;

/// A frame drawn on the GPU and read back, with the time it took.
#[derive(Clone, Debug)]
pub struct GpuFrame {
    /// The frame, as the core's renderer fills it.
    pub frame: Frame,
    /// Wall time from recording to the frame read back, in milliseconds.
    pub frame_ms: f64,
    /// GPU time of the G-buffer pass, from timestamp queries (`None` without them).
    pub raster_ms: Option<f64>,
    /// GPU time of the shading pass, likewise (a polynomial mode's intervals).
    pub shade_ms: Option<f64>,
    /// GPU time of a polynomial mode's planning (its layout of intervals), likewise.
    pub plan_ms: Option<f64>,
    /// GPU time from the first timed pass's begin to the last's end, per strip summed.
    pub span_ms: Option<f64>,
    /// Pixel slots the shading dispatch's lanes walked (`None` for the pass over the
    /// frame's intervals, whose lanes each take an interval): against the pixels
    /// covered, the share of the lanes that had a pixel to shade.
    pub shade_pixel_slots: Option<u64>,
    /// The frame's submissions, waits and bytes read back.
    pub sync: FrameSync,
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
    /// GPU time of the mode's shading (a polynomial mode's intervals).
    pub shade_ms: Option<f64>,
    /// GPU time of a polynomial mode's planning.
    pub plan_ms: Option<f64>,
    /// GPU time of the reference's shading, exact Phong (`None` where the mode is it).
    pub reference_ms: Option<f64>,
    /// GPU time of the reductions and the heatmap.
    pub metrics_ms: Option<f64>,
    /// GPU time of the heatmap alone, where one was painted.
    pub heatmap_ms: Option<f64>,
    /// GPU time of the viewport's picture, where one was composed.
    pub compose_ms: Option<f64>,
    /// GPU time from the first timed pass's begin to the last's end, per strip summed.
    pub span_ms: Option<f64>,
    /// The frame's submissions, waits and bytes read back.
    pub sync: FrameSync,
}

impl GpuViewFrame {
    /// The figures of `sums`, the passes' `times` and the wall time since `started`.
    fn of(
        sums: &RegionSums,
        times: Option<PassTimes>,
        started: Instant,
        sync: FrameSync,
    ) -> GpuViewFrame {
        GpuViewFrame {
            metrics: GpuMetrics::of(sums),
            frame_ms: started.elapsed().as_secs_f64() * 1e3,
            raster_ms: pass_ms(times, TimedPass::Raster),
            shade_ms: pass_ms(times, TimedPass::Shade),
            plan_ms: pass_ms(times, TimedPass::Plan),
            reference_ms: pass_ms(times, TimedPass::Reference),
            metrics_ms: metrics_ms(times),
            heatmap_ms: pass_ms(times, TimedPass::Heatmap),
            compose_ms: pass_ms(times, TimedPass::Compose),
            span_ms: times.and_then(|t| t.span_ms),
            sync,
        }
    }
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

/// The targets of one pass: the G-buffer, the shaded frame and, for metrics, the
/// reference Phong frame; for the edit's views, the second frame they show.
struct Targets {
    g: GTargets,
    out: ShadeTargets,
    reference: Option<ShadeTargets>,
    /// The face before the edit (before | after) or the grey base (displacement).
    aux: Option<ShadeTargets>,
}

/// The shading passes, apart from the targets they write (so both can be borrowed).
struct Passes {
    setup: SetupPass,
    shade: ShadeLayout,
    exact: ShadePipeline,
    gouraud: GouraudPass,
    poly: PolyPass,
}

/// The mesh slot of the scene drawn.
const EDITED: usize = 0;
/// The mesh slot of the face before the edit (before | after).
const BEFORE: usize = 1;

/// What a measured draw reads back beside the figures.
#[derive(Clone, Copy, Default)]
struct Reads {
    frame: bool,
    heat: bool,
}

/// What a measured draw makes beside the figures, and what it reads back.
#[derive(Clone, Copy, Default)]
struct Outputs<'a> {
    /// The error heatmap's scale, where one is painted.
    heatmap: Option<HeatmapScale>,
    /// The picture composed, where one is.
    view: Option<Picture>,
    /// The edit's inputs of the before | after and displacement views.
    edit: Option<EditInputs<'a>>,
    /// What is read back beside the figures.
    reads: Reads,
    /// Whether a frame of one pass leaves its figures in flight (read by
    /// [`GpuRenderer::poll_view`]) instead of waiting for them.
    deferred: bool,
}

/// A measured draw: the figures, and what was read back.
struct Measured {
    view: GpuViewFrame,
    frame: Option<Frame>,
    /// The heatmap, RGBA8 per pixel of the whole frame.
    heat: Option<Vec<u8>>,
}

/// Draws scenes on one device, keeping its pipelines, the mesh's buffers and the
/// targets between frames.
pub struct GpuRenderer {
    gpu: Gpu,
    gbuffer: GBufferPass,
    passes: Passes,
    metrics: MetricsPass,
    compose: ComposePass,
    /// How the last frame laid out intervals, where it did.
    planning: Option<Planning>,
    /// Strips the last frame was drawn in.
    strips: u32,
    /// The most pixels one pass draws.
    pass_pixels: u64,
    /// The most triangles whose indices a frame's colour words carry back (the rest
    /// read them from the visibility buffer).
    triangles_in_colour: u32,
    /// The scene's mesh, and the face before the edit.
    meshes: [Option<MeshBuffers>; 2],
    /// What the last change of mesh or labels uploaded.
    last_upload: Option<MeshUpload>,
    targets: Option<Targets>,
    timer: Option<PassTimer>,
    /// Staging buffers of the frames' copies back to the host.
    belt: ReadbackBelt,
    /// The passes' uniforms of a submission.
    uniforms: UniformArena,
    /// Viewport frames submitted whose figures have not been read, oldest first.
    in_flight: VecDeque<PendingView>,
}

/// A viewport frame submitted without waiting: its figures' copies in flight.
struct PendingView {
    copies: InFlight,
    sums: Readback,
    stamps: Option<Readback>,
    timed: Vec<TimedPass>,
    started: Instant,
    /// The frame's submissions and waits up to its submission.
    sync: FrameSync,
}

/// Viewport frames in flight at most; one more waits for the oldest.
const FRAMES_IN_FLIGHT: usize = 3;

impl GpuRenderer {
    /// Storage buffers one shading stage binds at most (the polynomial passes: the
    /// shared group's 11 and the mode's 3).
    pub const STORAGE_BUFFERS_PER_STAGE: u32 = 14;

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
        // Whatever else the pipelines need (a renderable format, compute shaders, a
        // storage texture format) wgpu's validation names: caught, not a panic.
        let device = gpu.device.clone();
        let adapter = gpu.info.name.clone();
        let internal = device.push_error_scope(wgpu::ErrorFilter::Internal);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let renderer = GpuRenderer::build(gpu);
        let invalid = pollster::block_on(validation.pop());
        match invalid.or(pollster::block_on(internal.pop())) {
            Some(error) => Err(GpuError::Incapable {
                adapter,
                reason: one_line(&error.to_string()),
            }),
            None => Ok(renderer),
        }
    }

    /// The renderer on a headless device ([`Gpu::headless`]), or why there is none.
    pub fn headless() -> Result<GpuRenderer, GpuError> {
        GpuRenderer::try_new(Gpu::headless()?)
    }

    /// Builds the pipelines on `gpu`'s device (made with [`Gpu::device_descriptor`]);
    /// [`try_new`](Self::try_new) catches what the device lacks.
    fn build(gpu: Gpu) -> GpuRenderer {
        let device = &gpu.device;
        let shade = ShadeLayout::new(device);
        GpuRenderer {
            gbuffer: GBufferPass::new(device),
            passes: Passes {
                setup: SetupPass::new(device),
                exact: ShadePipeline::new(
                    device,
                    &shade,
                    None,
                    ("shade_exact", crate::shaders::SHADE_EXACT),
                    "shade_exact",
                ),
                gouraud: GouraudPass::new(device, &shade),
                // Ballots pay where lanes load neighbouring texels together; on a CPU
                // adapter (lavapipe) the lanes' segments are faster.
                poly: PolyPass::new(
                    device,
                    &shade,
                    row_lanes(&gpu.info),
                    (row_subgroups(&gpu), !gpu.is_software()),
                ),
                shade,
            },
            metrics: MetricsPass::new(device),
            compose: ComposePass::new(device),
            planning: None,
            strips: 0,
            pass_pixels: PASS_PIXELS,
            triangles_in_colour: EXACT_TRIANGLES,
            meshes: [None, None],
            last_upload: None,
            targets: None,
            timer: PassTimer::new(device),
            belt: ReadbackBelt::default(),
            uniforms: UniformArena::new(device),
            in_flight: VecDeque::new(),
            gpu,
        }
    }

    /// The device drawn on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Sets the most pixels one pass draws (at least a row): a frame of more is drawn
    /// in strips of full rows. Rows are rasterised, planned and shaded as in one pass.
    pub fn set_pass_pixels(&mut self, pixels: u64) {
        self.pass_pixels = pixels.max(1);
    }

    /// Meshes of more triangles than this have a frame's triangles read back from the
    /// visibility buffer rather than from its colour words: 2^24 by default, the most a
    /// float numbers exactly (tests lower it to check that both ways agree).
    pub fn set_triangles_in_colour(&mut self, triangles: u32) {
        self.triangles_in_colour = triangles.min(EXACT_TRIANGLES);
    }

    /// Lanes of the row kernel's workgroups on this adapter (its subgroup where known).
    pub fn row_lanes(&self) -> u32 {
        row_lanes(&self.gpu.info)
    }

    /// The most pixels one pass draws on this device (larger frames go in strips):
    /// [`set_pass_pixels`](Self::set_pass_pixels)' cap, or what the device's largest
    /// storage binding holds of the frame's colour (16 bytes a pixel).
    pub fn pass_pixels(&self) -> u64 {
        let limits = self.gpu.device.limits();
        let binding = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        (binding / 16).min(self.pass_pixels)
    }

    /// The strips the last frame was drawn in (1 when it fit one pass).
    pub fn last_strips(&self) -> u32 {
        self.strips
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
            shading.mode(),
            ShadingMode::Phong
                | ShadingMode::PhongScalar
                | ShadingMode::PhongReflect
                | ShadingMode::Gouraud
        ) || layout_of(shading).is_some()
    }

    /// Rows per strip of a `width × height` frame: as many as one pass holds
    /// ([`GpuRenderer::pass_pixels`]).
    fn strip_rows(&self, width: u32, height: u32) -> u32 {
        let rows = (self.pass_pixels() / u64::from(width)).clamp(1, u64::from(height)) as u32;
        rows.min(self.gpu.device.limits().max_texture_dimension_2d)
    }

    /// Checks `shading` and the size, makes the mesh's buffers and the targets of one
    /// strip; returns the rows per strip.
    fn prepare(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        reference: bool,
        aux: bool,
    ) -> Result<u32, GpuError> {
        if !Self::draws(shading) {
            return Err(GpuError::Unsupported(shading.mode().name()));
        }
        shading.validate().map_err(GpuError::Device)?;
        let side = width.max(height);
        let limit = MAX_SIDE.min(self.gpu.device.limits().max_texture_dimension_2d);
        if width == 0 || height == 0 || side > limit {
            return Err(GpuError::TooLarge {
                what: "the frame side",
                size: u64::from(side),
                limit: u64::from(limit),
            });
        }
        let rows = self.strip_rows(width, height);
        self.sync_mesh(EDITED, scene)?;
        let device = &self.gpu.device;
        if self
            .targets
            .as_ref()
            .is_none_or(|t| (t.g.width, t.g.height) != (width, rows))
        {
            self.targets = None;
            self.targets = Some(Targets {
                g: GTargets::new(device, width, rows),
                out: ShadeTargets::new(device, width, rows),
                reference: None,
                aux: None,
            });
        }
        if let Some(t) = self.targets.as_mut() {
            if reference && t.reference.is_none() {
                t.reference = Some(ShadeTargets::new(device, width, rows));
            }
            if aux && t.aux.is_none() {
                t.aux = Some(ShadeTargets::new(device, width, rows));
            }
        }
        self.strips = height.div_ceil(rows);
        Ok(rows)
    }

    /// Makes mesh slot `slot` hold `scene`'s mesh and labels: an edit of the same
    /// surface rewrites only the vertices it changed, anything else is uploaded anew.
    fn sync_mesh(&mut self, slot: usize, scene: &Scene) -> Result<(), GpuError> {
        let device = &self.gpu.device;
        let held = &mut self.meshes[slot];
        if held
            .as_ref()
            .is_some_and(|m| m.holds(&scene.mesh, &scene.labels))
        {
            return Ok(());
        }
        let started = Instant::now();
        let edit = held
            .as_mut()
            .and_then(|m| m.update(&self.gpu.queue, &scene.mesh, &scene.labels));
        let upload = match edit {
            Some(upload) => upload,
            None => {
                *held = None;
                *held = Some(MeshBuffers::new(device, &scene.mesh, &scene.labels)?);
                let n = scene.mesh.vertex_count();
                MeshUpload {
                    vertices: n,
                    bytes: (n * 28) as u64,
                    writes: 1,
                    whole: true,
                    ms: started.elapsed().as_secs_f64() * 1e3,
                }
            }
        };
        if slot == EDITED {
            self.last_upload = Some(upload);
        }
        Ok(())
    }

    /// Uploads `scene`'s mesh and labels as the next frame would, and waits until the
    /// GPU has them: what an edit costs before its frame is drawn.
    pub fn upload(&mut self, scene: &Scene) -> Result<MeshUpload, GpuError> {
        let started = Instant::now();
        self.last_upload = None;
        self.checked(|r| {
            r.sync_mesh(EDITED, scene)?;
            r.gpu.queue.submit([]);
            readback::wait(&r.gpu)
        })?;
        let mut upload = self.last_upload.unwrap_or_default();
        upload.ms = started.elapsed().as_secs_f64() * 1e3;
        Ok(upload)
    }

    /// Runs `work` with the device's validation and out-of-memory errors caught: a
    /// failure is an error for the caller, never a panic of wgpu's default handler.
    fn checked<T>(
        &mut self,
        work: impl FnOnce(&mut GpuRenderer) -> Result<T, GpuError>,
    ) -> Result<T, GpuError> {
        let device = self.gpu.device.clone();
        let memory = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = work(self);
        let invalid = pollster::block_on(validation.pop());
        let out_of_memory = pollster::block_on(memory.pop());
        match (invalid.or(out_of_memory), result) {
            (Some(error), _) => {
                // Whatever was made may be broken: make it anew next time.
                self.targets = None;
                self.meshes = [None, None];
                Err(GpuError::Device(error.to_string()))
            }
            (None, result) => result,
        }
    }

    /// Draws `scene` at `width × height` in `shading`'s mode and reads the frame back.
    pub fn render(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
    ) -> Result<GpuFrame, GpuError> {
        self.checked(|r| r.render_strips(scene, width, height, shading))
    }

    /// Shades `scene` at `width × height` in `shading`'s mode from the visibility buffer
    /// `visible` (per pixel, row by row, two words as the G-buffer pass writes them: the
    /// id `triangle | region << 25 | front << 28` or `u32::MAX`, and the depth's bits)
    /// instead of rasterising, and reads the frame back: how the parity tests shade the
    /// core's own raster, so the colours compare without the rasterisers' differences.
    /// The frame must fit one pass.
    pub fn shade_visibility(
        &mut self,
        scene: &Scene,
        (width, height): (u32, u32),
        shading: &Shading,
        visible: &[u32],
    ) -> Result<Frame, GpuError> {
        self.checked(|r| {
            let rows = r.prepare(scene, width, height, shading, false, false)?;
            let pixels = width as usize * height as usize;
            if rows < height || visible.len() != 2 * pixels {
                return Err(GpuError::Device(format!(
                    "a visibility buffer of {} words for {width}×{height} in one pass of {rows} rows",
                    visible.len()
                )));
            }
            let GpuRenderer {
                gpu,
                passes,
                meshes,
                targets,
                planning,
                belt,
                uniforms,
                triangles_in_colour,
                ..
            } = r;
            let (Some(mesh), Some(t)) = (&meshes[EDITED], targets.as_mut()) else {
                return Err(GpuError::Device("the mesh or targets were not made".into()));
            };
            let from_visibility = mesh.triangle_count > *triangles_in_colour;
            t.g.place(0, height);
            gpu.queue.write_texture(
                t.g.id_texture.as_image_copy(),
                bytemuck::cast_slice(visible),
                wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(width * 8),
                    rows_per_image: Some(height),
                },
                t.g.id_texture.size(),
            );
            let mut ctx = PassContext::new(gpu, &t.g, uniforms, None);
            let run = ShadeRun {
                shading,
                out: &t.out,
                intensities: false,
                timed: None,
                reference: None,
            };
            *planning = passes.record(&mut ctx, GpuScene { scene, mesh }, run);
            let copies = FrameCopies::record(belt, &mut ctx, &t.out, from_visibility, false);
            ctx.submit();
            let mut planes = FramePlanes::with_capacity(pixels, false);
            belt.read(gpu, |mapped| copies.fill(mapped, &mut planes))?;
            Ok(Frame::from_planes(width, height, scene.background, planes))
        })
    }

    fn render_strips(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
    ) -> Result<GpuFrame, GpuError> {
        let rows = self.prepare(scene, width, height, shading, false, false)?;
        let started = Instant::now();
        let GpuRenderer {
            gpu,
            gbuffer,
            passes,
            meshes,
            targets,
            timer,
            planning,
            belt,
            uniforms,
            triangles_in_colour,
            ..
        } = self;
        let synced = gpu.sync.now();
        let (Some(mesh), Some(t)) = (&meshes[EDITED], targets.as_mut()) else {
            return Err(GpuError::Device("the mesh or targets were not made".into()));
        };
        let from_visibility = mesh.triangle_count > *triangles_in_colour;
        let timer = timer.as_ref();
        let drawn = GpuScene { scene, mesh };
        let mut planes =
            FramePlanes::with_capacity(pixels(width, height), shading.record_intensities);
        let mut times = timer.map(|_| PassTimes::default());
        let mut slots = Some(0);
        for y0 in (0..height).step_by(rows as usize) {
            t.g.place(y0, height);
            let mut ctx = PassContext::new(gpu, &t.g, uniforms, timer);
            gbuffer.record(&mut ctx, drawn, Some(TimedPass::Raster));
            let run = ShadeRun {
                shading,
                out: &t.out,
                intensities: shading.record_intensities,
                timed: Some(TimedPass::Shade),
                reference: None,
            };
            *planning = passes.record(&mut ctx, drawn, run);
            slots = slots
                .zip(shade_pixel_slots(*planning, &t.g))
                .map(|(a, b)| a + b);
            let timed = timed_passes(*planning, None);
            ctx.resolve_timestamps(&timed);
            let copies = FrameCopies::record(
                belt,
                &mut ctx,
                &t.out,
                from_visibility,
                shading.record_intensities,
            );
            let stamps = timer.map(|timer| timer.copy(belt, &mut ctx));
            ctx.submit();
            let strip_times = belt.read(gpu, |mapped| {
                copies.fill(mapped, &mut planes);
                PassTimer::read(timer, &gpu.queue, mapped, stamps, &timed)
            })?;
            add_times(&mut times, strip_times);
        }
        Ok(GpuFrame {
            frame: Frame::from_planes(width, height, scene.background, planes),
            frame_ms: started.elapsed().as_secs_f64() * 1e3,
            raster_ms: pass_ms(times, TimedPass::Raster),
            shade_ms: pass_ms(times, TimedPass::Shade),
            plan_ms: pass_ms(times, TimedPass::Plan),
            span_ms: times.and_then(|t| t.span_ms),
            shade_pixel_slots: slots,
            sync: gpu.sync.now().since(synced),
        })
    }

    /// Draws `scene` in `shading`'s mode and in exact Phong from one G-buffer and
    /// measures the mode's errors on the GPU: the figures of the core's
    /// `frame_metrics::error_stats` and `error_stats_by_region`, and with `heatmap` the
    /// core's error heatmap. The frame is read back only with `want_frame`.
    pub fn compare(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        heatmap: Option<HeatmapScale>,
        want_frame: bool,
    ) -> Result<GpuComparison, GpuError> {
        let reads = Reads {
            frame: want_frame,
            heat: heatmap.is_some(),
        };
        let outputs = Outputs {
            heatmap,
            reads,
            ..Outputs::default()
        };
        let measured = done(self.checked(|r| r.measure(scene, width, height, shading, outputs))?)?;
        let heatmap = match (heatmap, measured.heat) {
            (Some(scale), Some(rgba)) => {
                let mut img =
                    RgbImage::from_pixel(width, height + heatmap::LEGEND_PX, heatmap::BACKGROUND);
                for (i, px) in rgba.chunks_exact(4).enumerate() {
                    img.put_pixel(
                        i as u32 % width,
                        i as u32 / width,
                        Rgb([px[0], px[1], px[2]]),
                    );
                }
                let largest = measured.view.metrics.overall.max_err_lsb as f32;
                heatmap::draw_legend(
                    &mut img,
                    height,
                    heatmap::scale_max(scale, largest),
                    scale.log,
                );
                Some(img)
            }
            _ => None,
        };
        Ok(GpuComparison {
            measured: measured.view,
            heatmap,
            frame: measured.frame,
        })
    }

    /// Draws the viewport's picture of `view` for `scene` in `shading`'s mode into a
    /// texture ([`GpuRenderer::picture`]), with the mode's errors against the GPU's
    /// exact Phong: nothing but the figures is read back. The edit's views take `edit`
    /// (without it they show the mode's frame).
    pub fn render_view(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        view: Picture,
        edit: Option<EditInputs>,
    ) -> Result<GpuViewFrame, GpuError> {
        let outputs = view_outputs(view, edit);
        let measured = done(self.checked(|r| r.measure(scene, width, height, shading, outputs))?)?;
        Ok(measured.view)
    }

    /// [`render_view`](Self::render_view) without waiting for the figures where the
    /// frame is one pass (a read-back ring: a UI reads a frame's figures a frame later
    /// from [`poll_view`](Self::poll_view), and its frame loop never waits for the
    /// device). A frame drawn in strips waits as `render_view` does and its figures come
    /// back here; so do they when [`FRAMES_IN_FLIGHT`] frames are waiting already, after
    /// the oldest's arrive.
    pub fn submit_view(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        view: Picture,
        edit: Option<EditInputs>,
    ) -> Result<Option<GpuViewFrame>, GpuError> {
        if self.in_flight.len() >= FRAMES_IN_FLIGHT {
            readback::wait(&self.gpu)?;
            while self.in_flight.len() >= FRAMES_IN_FLIGHT {
                if let Some(oldest) = self.in_flight.pop_front() {
                    self.read_pending(oldest)?;
                }
            }
        }
        let outputs = Outputs {
            deferred: true,
            ..view_outputs(view, edit)
        };
        let measured = self.checked(|r| r.measure(scene, width, height, shading, outputs))?;
        Ok(measured.map(|m| m.view))
    }

    /// The figures of the latest [`submit_view`](Self::submit_view) frame that has
    /// arrived, without waiting (older arrived frames are read and passed over);
    /// `None` while none has.
    pub fn poll_view(&mut self) -> Option<Result<GpuViewFrame, GpuError>> {
        if self.in_flight.is_empty() {
            return None;
        }
        if let Err(e) = self.gpu.device.poll(wgpu::PollType::Poll) {
            return Some(Err(GpuError::Device(e.to_string())));
        }
        let mut latest = None;
        while self.in_flight.front().is_some_and(|p| p.copies.ready()) {
            let pending = self.in_flight.pop_front()?;
            latest = Some(self.read_pending(pending));
        }
        latest
    }

    /// Viewport frames submitted whose figures have not been read yet.
    pub fn views_in_flight(&self) -> usize {
        self.in_flight.len()
    }

    /// Reads an arrived viewport frame's figures.
    fn read_pending(&mut self, pending: PendingView) -> Result<GpuViewFrame, GpuError> {
        let GpuRenderer {
            gpu, belt, timer, ..
        } = self;
        let before = gpu.sync.now();
        let PendingView {
            copies,
            sums,
            stamps,
            timed,
            started,
            sync,
        } = pending;
        let (sums, times) = copies.read(belt, gpu, |mapped| {
            let sums = sums_of(bytemuck::cast_slice(mapped.bytes(sums)));
            let times = PassTimer::read(timer.as_ref(), &gpu.queue, mapped, stamps, &timed);
            (sums, times)
        })?;
        let sync = FrameSync {
            readback_bytes: gpu.sync.now().since(before).readback_bytes,
            ..sync
        };
        Ok(GpuViewFrame::of(&sums, times, started, sync))
    }

    /// The texture of the last [`GpuRenderer::render_view`], as a UI samples it: an
    /// `Rgba8Unorm` view of sRGB codes (what egui's renderer takes).
    pub fn picture(&self) -> Option<&wgpu::TextureView> {
        self.compose.picture.as_ref().map(|p| &p.sampled)
    }

    /// The last picture read back (screenshots and tests), a strip of rows at a time.
    pub fn read_picture(&self) -> Result<RgbImage, GpuError> {
        let Some(picture) = &self.compose.picture else {
            return Err(GpuError::Device("no picture was drawn".into()));
        };
        let (w, h) = (picture.texture.width(), picture.texture.height());
        let rows = self.strip_rows(w, h);
        let mut img = RgbImage::new(w, h);
        for y0 in (0..h).step_by(rows as usize) {
            let n = rows.min(h - y0);
            let texels = readback::read_texture_rows(&self.gpu, &picture.texture, y0, n)?;
            for (i, t) in texels.iter().enumerate() {
                let (x, y) = (i as u32 % w, y0 + i as u32 / w);
                img.put_pixel(
                    x,
                    y,
                    Rgb([
                        (t & 0xff) as u8,
                        (t >> 8 & 0xff) as u8,
                        (t >> 16 & 0xff) as u8,
                    ]),
                );
            }
        }
        Ok(img)
    }

    /// The mode and exact Phong from one G-buffer, the mode's errors reduced, and with
    /// `view` its picture composed; strip by strip where the frame is larger than a
    /// pass. A heatmap scaled to the frame's largest error, drawn in strips, takes a
    /// first run for that error.
    fn measure(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        mut outputs: Outputs,
    ) -> Result<Option<Measured>, GpuError> {
        let (view, edit) = (outputs.view, outputs.edit);
        let rows = self.prepare(scene, width, height, shading, true, edit.is_some())?;
        if let Some(e) = edit.filter(|_| matches!(view, Some(Picture::BeforeAfter { .. }))) {
            self.sync_mesh(BEFORE, e.before)?;
        }
        if let Some(e) = edit.filter(|_| matches!(view, Some(Picture::Displacement { .. }))) {
            self.compose
                .set_displacement(&self.gpu.device, &self.gpu.queue, e.signed_mm);
        }
        if let Some(scale) = outputs
            .heatmap
            .filter(|s| s.max_lsb.is_none() && rows < height)
        {
            let first =
                done(self.measure_strips(scene, height, rows, shading, Outputs::default())?)?;
            let largest = first.view.metrics.overall.max_err_lsb as f32;
            outputs.heatmap = Some(HeatmapScale {
                max_lsb: Some(heatmap::scale_max(scale, largest)),
                ..scale
            });
        }
        self.measure_strips(scene, height, rows, shading, outputs)
    }

    /// Draws and measures [`GpuRenderer::measure`]'s frame, `height` high, strip by
    /// strip of `rows` into the targets [`GpuRenderer::prepare`] made.
    fn measure_strips(
        &mut self,
        scene: &Scene,
        height: u32,
        rows: u32,
        shading: &Shading,
        outputs: Outputs,
    ) -> Result<Option<Measured>, GpuError> {
        let Outputs {
            heatmap,
            view,
            edit,
            reads,
            deferred,
        } = outputs;
        let started = Instant::now();
        let GpuRenderer {
            gpu,
            gbuffer,
            passes,
            metrics,
            compose,
            meshes,
            targets,
            timer,
            planning,
            belt,
            uniforms,
            in_flight,
            triangles_in_colour,
            ..
        } = self;
        let synced = gpu.sync.now();
        let (Some(mesh), Some(t)) = (&meshes[EDITED], targets.as_mut()) else {
            return Err(GpuError::Device("the mesh or targets were not made".into()));
        };
        let from_visibility = mesh.triangle_count > *triangles_in_colour;
        let width = t.g.width;
        let deferred = deferred && rows >= height && !reads.frame && !reads.heat;
        let timer = timer.as_ref();
        let phong = Shading::new(ShadingMode::Phong);
        let base = match (view, edit) {
            (Some(Picture::Displacement { .. }), Some(_)) => {
                Some(visage_render::heatmap::displacement_base(scene))
            }
            _ => None,
        };
        let before = match (view, edit) {
            (Some(Picture::BeforeAfter { .. }), Some(e)) => {
                meshes[BEFORE].as_ref().map(|mesh| GpuScene {
                    scene: e.before,
                    mesh,
                })
            }
            _ => None,
        };
        let drawn = GpuScene { scene, mesh };
        // Exact Phong is its own reference: shaded once. A mode planned row by row
        // shades the reference in the same kernel.
        let phong_itself = shading.mode() == ShadingMode::Phong;
        let fused = !phong_itself && passes.shades_reference(scene, shading);
        let mut sums = RegionSums::default();
        let mut times = timer.map(|_| PassTimes::default());
        let mut planes = reads
            .frame
            .then(|| FramePlanes::with_capacity(pixels(width, height), true));
        let mut heat = reads.heat.then(Vec::new);
        for y0 in (0..height).step_by(rows as usize) {
            t.g.place(y0, height);
            // The strip's passes in one submission, each with its uniforms in the arena.
            let mut ctx = PassContext::new(gpu, &t.g, uniforms, timer);
            if let (Some(before), Some(aux)) = (before, &t.aux) {
                gbuffer.record(&mut ctx, before, None);
                let run = ShadeRun {
                    shading,
                    out: aux,
                    intensities: false,
                    timed: None,
                    reference: None,
                };
                passes.record(&mut ctx, before, run);
            }
            let Some(reference) = &t.reference else {
                return Err(GpuError::Device(
                    "the reference targets were not made".into(),
                ));
            };
            gbuffer.record(&mut ctx, drawn, Some(TimedPass::Raster));
            if !fused {
                let run = ShadeRun {
                    shading: &phong,
                    out: reference,
                    intensities: true,
                    timed: Some(if phong_itself {
                        TimedPass::Shade
                    } else {
                        TimedPass::Reference
                    }),
                    reference: None,
                };
                passes.record(&mut ctx, drawn, run);
            }
            if let (Some(base), Some(aux)) = (&base, &t.aux) {
                let run = ShadeRun {
                    shading: &phong,
                    out: aux,
                    intensities: false,
                    timed: None,
                    reference: None,
                };
                passes.record(&mut ctx, GpuScene { scene: base, mesh }, run);
            }
            let test = if phong_itself {
                *planning = None;
                reference
            } else {
                let run = ShadeRun {
                    shading,
                    out: &t.out,
                    intensities: true,
                    timed: Some(TimedPass::Shade),
                    reference: fused.then_some(reference),
                };
                *planning = passes.record(&mut ctx, drawn, run);
                &t.out
            };
            metrics.record(&mut ctx, test, reference, heatmap, true);
            if let (Some(view), Some(heat)) = (view, metrics.heat_buffer()) {
                let left = match (view, &t.aux) {
                    (Picture::BeforeAfter { .. } | Picture::Displacement { .. }, Some(aux)) => aux,
                    _ => reference,
                };
                let sources = Sources {
                    test,
                    left,
                    heat,
                    mesh,
                };
                compose.record(&mut ctx, scene, &sources, view);
            }
            let timed = timed_passes(
                *planning,
                Some(Compared {
                    reference: !phong_itself && !fused,
                    heatmap: heatmap.is_some(),
                    composed: view.is_some(),
                }),
            );
            ctx.resolve_timestamps(&timed);
            let sums_copy = metrics.copy_sums(belt, &mut ctx);
            let stamps = timer.map(|timer| timer.copy(belt, &mut ctx));
            let frame_copies = planes
                .is_some()
                .then(|| FrameCopies::record(belt, &mut ctx, test, from_visibility, true));
            let heat_copy = heat
                .is_some()
                .then(|| metrics.copy_heat_rows(belt, &mut ctx, t.g.rows()))
                .transpose()?;
            ctx.submit();
            if deferred {
                in_flight.push_back(PendingView {
                    copies: belt.map_submitted(),
                    sums: sums_copy,
                    stamps,
                    timed,
                    started,
                    sync: gpu.sync.now().since(synced),
                });
                return Ok(None);
            }
            let strip_times = belt.read(gpu, |mapped| {
                let strip = sums_of(bytemuck::cast_slice(mapped.bytes(sums_copy)));
                for (all, strip) in sums.iter_mut().zip(strip) {
                    all.merge(&strip);
                }
                if let (Some(planes), Some(copies)) = (&mut planes, &frame_copies) {
                    copies.fill(mapped, planes);
                }
                if let (Some(heat), Some(copy)) = (&mut heat, heat_copy) {
                    heat.extend_from_slice(mapped.bytes(copy));
                }
                PassTimer::read(timer, &gpu.queue, mapped, stamps, &timed)
            })?;
            add_times(&mut times, strip_times);
        }
        Ok(Some(Measured {
            view: GpuViewFrame::of(&sums, times, started, gpu.sync.now().since(synced)),
            frame: planes.map(|planes| Frame::from_planes(width, height, scene.background, planes)),
            heat,
        }))
    }

    /// Whether the row kernel takes its bit phases by subgroup ballots, where the device
    /// can ([`row_subgroups`](Self::row_subgroups)); by default on a GPU, off on a CPU
    /// adapter, where the lanes' segments are faster (the tests check both).
    pub fn use_subgroups(&mut self, on: bool) {
        self.passes.poly.use_subgroups = on;
    }

    /// Whether the row kernel can use subgroup ballots on this device.
    pub fn row_subgroups(&self) -> bool {
        row_subgroups(&self.gpu)
    }

    /// Whether the frames from now on keep their interval layout for
    /// [`read_plan`](Self::read_plan) (off by default: a layout planned and shaded row
    /// by row is not written out unless asked for).
    pub fn keep_plans(&mut self, keep: bool) {
        self.passes.poly.keep_plan = keep;
    }

    /// Reads back the interval layout of the last frame, which must have been drawn in
    /// a polynomial mode and in one pass, and kept ([`keep_plans`](Self::keep_plans))
    /// where it was planned row by row.
    pub fn read_plan(&self) -> Result<GpuPlan, GpuError> {
        let (Some(plan), Some(t), Some(planning)) =
            (&self.passes.poly.plan, &self.targets, self.planning)
        else {
            return Err(GpuError::Device(
                "no frame was drawn in a polynomial mode".into(),
            ));
        };
        if planning == Planning::InRows && !self.passes.poly.keep_plan {
            return Err(GpuError::Device(
                "the last frame's layout was not kept (GpuRenderer::keep_plans)".into(),
            ));
        }
        if self.strips != 1 {
            return Err(GpuError::Device(format!(
                "the last frame was drawn in {} strips; its layout is read from one pass",
                self.strips
            )));
        }
        let words = readback::read_buffer(&self.gpu, plan)?;
        let words: &[u32] = bytemuck::cast_slice(&words);
        let visible = readback::read_texture_u32(&self.gpu, &t.g.id_texture)?;
        Ok(GpuPlan {
            width: t.g.width,
            height: t.g.height,
            rows: decode_plan(words, t.g.width, t.g.height),
            ids: visible.iter().step_by(2).copied().collect(),
            depth: visible
                .iter()
                .skip(1)
                .step_by(2)
                .map(|&d| f32::from_bits(d))
                .collect(),
        })
    }
}

impl Passes {
    /// Whether `shading`'s pass over `scene` also shades a comparison's reference (exact
    /// Phong of the same pixels), so that no pass of its own is needed.
    fn shades_reference(&self, scene: &Scene, shading: &Shading) -> bool {
        layout_of(shading)
            .is_some_and(|layout| in_rows(layout, shading, scene.lights.len().min(MAX_LIGHTS)))
    }

    /// Records `run` of `drawn` over the context's G-buffer; how it laid out intervals,
    /// where it did.
    fn record(
        &mut self,
        ctx: &mut PassContext,
        drawn: GpuScene,
        run: ShadeRun,
    ) -> Option<Planning> {
        let GpuScene { scene, mesh } = drawn;
        let (shading, g) = (run.shading, ctx.g);
        let lobe = match shading.mode() {
            ShadingMode::PhongReflect => Lobe::Reflect,
            _ => Lobe::Blinn,
        };
        let terms = ShadeUniform::of(scene, lobe, g.width, g.height, run.intensities);
        let setup = self.setup.record(ctx, drawn)?;
        let shared = self.shade.bind(ctx, &terms, mesh, setup, run.out);
        let layout = layout_of(shading).filter(|layout| {
            // `adaptive-auto` whose costs say nodes cannot pay anywhere is `phong`, as
            // in the core.
            *layout != Layout::Auto
                || PlanCosts::of(
                    shading.auto_or_default().cost,
                    scene.lights.len().min(MAX_LIGHTS),
                    shading.polynomial_or_default().eval,
                )
                .can_pay()
        });
        if let Some(layout) = layout {
            return Some(self.poly.record(ctx, drawn, run, layout, &shared));
        }
        if shading.mode() == ShadingMode::Gouraud {
            self.gouraud.record(ctx, drawn, &shared, run.timed);
        } else {
            let writes = span_writes(ctx.span(run.timed), true, true);
            self.exact
                .record(&mut ctx.encoder, &[&shared], pixel_workgroups(g), writes);
        }
        None
    }
}

/// The passes a strip's submissions timed: the G-buffer and the shading, the planning
/// where a pass of its own laid out intervals, the reference and the metrics in a
/// comparison.
fn timed_passes(planning: Option<Planning>, compared: Option<Compared>) -> Vec<TimedPass> {
    let mut passes = vec![TimedPass::Raster, TimedPass::Shade];
    if planning == Some(Planning::Separate) {
        passes.push(TimedPass::Plan);
    }
    if let Some(compared) = compared {
        passes.push(TimedPass::Reduce);
        for (pass, ran) in [
            (TimedPass::Reference, compared.reference),
            (TimedPass::Heatmap, compared.heatmap),
            (TimedPass::Compose, compared.composed),
        ] {
            if ran {
                passes.push(pass);
            }
        }
    }
    passes
}

/// Which of a comparison's passes ran besides the reductions.
#[derive(Clone, Copy)]
struct Compared {
    /// The reference's own exact Phong (not the mode itself, nor shaded in its kernel).
    reference: bool,
    heatmap: bool,
    /// The viewport's picture.
    composed: bool,
}

/// Adds a strip's pass times to the frame's.
fn add_times(times: &mut Option<PassTimes>, strip: Option<PassTimes>) {
    let add = |a: Option<f64>, b: Option<f64>| match (a, b) {
        (Some(a), Some(b)) => Some(a + b),
        (a, b) => a.or(b),
    };
    if let (Some(times), Some(strip)) = (times, strip) {
        for (t, s) in times.ms.iter_mut().zip(strip.ms) {
            *t = add(*t, s);
        }
        times.span_ms = add(times.span_ms, strip.span_ms);
    }
}

/// Pixel slots the shading dispatch over `g` walks where each lane's work is a pixel:
/// the row kernel's chunks of its rows, or the per-pixel passes' 8×8 tiles.
fn shade_pixel_slots(planning: Option<Planning>, g: &GTargets) -> Option<u64> {
    match planning {
        Some(Planning::InRows) => {
            Some(u64::from(g.height) * u64::from(g.width.div_ceil(ROW_CHUNK_PX) * ROW_CHUNK_PX))
        }
        None => {
            let ([x, y], [tile_x, tile_y]) = (pixel_workgroups(g), PIXEL_TILE);
            Some(u64::from(x * tile_x) * u64::from(y * tile_y))
        }
        Some(Planning::Separate) => None,
    }
}

/// A measured draw that did not defer its figures (only a viewport's may).
fn done(measured: Option<Measured>) -> Result<Measured, GpuError> {
    measured.ok_or_else(|| GpuError::Device("a frame's figures are still in flight".into()))
}

/// What the viewport's picture of `view` draws and reads back (the edit's views take
/// `edit`; without it they show the mode's frame).
fn view_outputs(view: Picture, edit: Option<EditInputs<'_>>) -> Outputs<'_> {
    let (view, edit) = match edit {
        Some(e) if view.needs_edit() => (view, Some(e)),
        _ if view.needs_edit() => (Picture::Image, None),
        _ => (view, None),
    };
    Outputs {
        heatmap: (view == Picture::Heatmap).then_some(HeatmapScale::VIEWPORT),
        view: Some(view),
        edit,
        reads: Reads::default(),
        deferred: false,
    }
}

/// A frame's time of `pass`, where it was timed.
fn pass_ms(times: Option<PassTimes>, pass: TimedPass) -> Option<f64> {
    times.and_then(|t| t.ms[pass as usize])
}

/// A comparison's metrics time: its reductions and, where painted, the heatmap.
fn metrics_ms(times: Option<PassTimes>) -> Option<f64> {
    let reduce = pass_ms(times, TimedPass::Reduce)?;
    Some(reduce + pass_ms(times, TimedPass::Heatmap).unwrap_or(0.0))
}

/// Pixels of a `width × height` frame.
fn pixels(width: u32, height: u32) -> usize {
    width as usize * height as usize
}

/// Triangles whose index a colour word's w holds exactly (`pixel_word` in
/// `common.wgsl`): a float's integers.
const EXACT_TRIANGLES: u32 = 1 << 24;

/// The copies of a strip's shaded rows recorded onto the belt: colour (with each
/// pixel's triangle in w), the visibility buffer's ids only for meshes too large for
/// that, and, where asked, the mean intensities.
struct FrameCopies {
    colour: Readback,
    visible: Option<Readback>,
    intensity: Option<Readback>,
}

impl FrameCopies {
    /// Records the copies of the rows of `out` shaded over the context's G-buffer, the
    /// visibility buffer's too `from_visibility` (a mesh of more triangles than the
    /// colour words number).
    fn record(
        belt: &mut ReadbackBelt,
        ctx: &mut PassContext<'_>,
        out: &ShadeTargets,
        from_visibility: bool,
        intensities: bool,
    ) -> FrameCopies {
        let g = ctx.g;
        let n = u64::from(g.width) * u64::from(g.rows());
        FrameCopies {
            colour: belt.copy_buffer(ctx.device, &mut ctx.encoder, &out.colour, Some(n * 16)),
            visible: from_visibility.then(|| {
                belt.copy_texture_rows(ctx.device, &mut ctx.encoder, &g.id_texture, 0, g.rows())
            }),
            intensity: intensities.then(|| {
                belt.copy_buffer(ctx.device, &mut ctx.encoder, &out.intensity, Some(n * 8))
            }),
        }
    }

    /// Appends the copied rows (the next strip's) to `planes`.
    fn fill(&self, mapped: &Mapped<'_>, planes: &mut FramePlanes) {
        let colour: &[[f32; 4]] = bytemuck::cast_slice(mapped.bytes(self.colour));
        planes.r.extend(colour.iter().map(|c| c[0]));
        planes.g.extend(colour.iter().map(|c| c[1]));
        planes.b.extend(colour.iter().map(|c| c[2]));
        match self.visible {
            Some(visible) => planes.triangle.extend(mapped.rows(visible).flat_map(|row| {
                bytemuck::cast_slice::<u8, [u32; 2]>(row)
                    .iter()
                    .map(|&[id, _]| {
                        if id == NO_TRIANGLE {
                            NO_TRIANGLE
                        } else {
                            id & 0x01ff_ffff
                        }
                    })
            })),
            None => planes.triangle.extend(
                colour
                    .iter()
                    .map(|c| if c[3] < 0.0 { NO_TRIANGLE } else { c[3] as u32 }),
            ),
        }
        if let Some(intensity) = self.intensity {
            let pairs: &[[f32; 2]] = bytemuck::cast_slice(mapped.bytes(intensity));
            planes.diffuse.extend(pairs.iter().map(|p| p[0]));
            planes.specular.extend(pairs.iter().map(|p| p[1]));
        }
    }
}

/// A wgpu error's chain of causes on one line ("Validation Error … Caused by: In
/// create_render_pipeline … Format Rgba32Float is not renderable" → its causes joined).
fn one_line(error: &str) -> String {
    let causes = error.split_once("Caused by:").map_or(error, |(_, c)| c);
    causes
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect::<Vec<_>>()
        .join(": ")
}
