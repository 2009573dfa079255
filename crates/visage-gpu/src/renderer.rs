//! The GPU renderer: a scene and a shading mode in, the core's [`Frame`] out.

use std::time::Instant;

use visage_core::raster::NO_TRIANGLE;
use visage_core::shading::Lobe;
use visage_core::{Frame, Scene, Shading, ShadingMode};

use crate::gbuffer::{GBufferPass, GTargets};
use crate::gouraud::GouraudPass;
use crate::mesh_buffers::MeshBuffers;
use crate::poly::{GpuInterval, PolyPass, decode_plan, region_sets};
use crate::readback;
use crate::shade::{ShadeLayout, ShadePipeline, ShadeTargets, ShadeUniform, pixel_workgroups};
use crate::timing::PassTimer;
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

/// Draws scenes on one device, keeping its pipelines, the mesh's buffers and the
/// targets between frames.
pub struct GpuRenderer {
    gpu: Gpu,
    gbuffer: GBufferPass,
    shade: ShadeLayout,
    exact: ShadePipeline,
    gouraud: GouraudPass,
    poly: PolyPass,
    /// The last frame laid out intervals.
    planned: bool,
    mesh: Option<MeshBuffers>,
    targets: Option<(GTargets, ShadeTargets)>,
    timer: Option<PassTimer>,
}

impl GpuRenderer {
    /// Builds the pipelines on `gpu`'s device.
    pub fn new(gpu: Gpu) -> GpuRenderer {
        let device = &gpu.device;
        let shade = ShadeLayout::new(device);
        GpuRenderer {
            gbuffer: GBufferPass::new(device),
            exact: ShadePipeline::new(
                device,
                &shade,
                None,
                ("shade_exact", crate::shaders::SHADE_EXACT),
                "shade_exact",
            ),
            gouraud: GouraudPass::new(device, &shade),
            poly: PolyPass::new(device, &shade),
            planned: false,
            shade,
            mesh: None,
            targets: None,
            timer: PassTimer::new(device),
            gpu,
        }
    }

    /// The device drawn on.
    pub fn gpu(&self) -> &Gpu {
        &self.gpu
    }

    /// Whether the renderer draws `shading`: every mode but `datapath` and
    /// `adaptive-auto`, and `adaptive` unless a region's degree is auto.
    pub fn draws(shading: &Shading) -> bool {
        matches!(
            shading.mode,
            ShadingMode::Phong
                | ShadingMode::PhongScalar
                | ShadingMode::PhongReflect
                | ShadingMode::Gouraud
        ) || region_sets(shading).is_some()
    }

    /// Draws `scene` at `width × height` in `shading`'s mode and reads the frame back.
    pub fn render(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
    ) -> Result<GpuFrame, GpuError> {
        if !Self::draws(shading) {
            return Err(GpuError::Unsupported(shading.mode.name()));
        }
        shading.validate().map_err(GpuError::Device)?;
        let lobe = match shading.mode {
            ShadingMode::PhongReflect => Lobe::Reflect,
            _ => Lobe::Blinn,
        };
        let side = width.max(height);
        if width == 0 || height == 0 || side > MAX_SIDE {
            return Err(GpuError::TooLarge {
                what: "the frame side",
                size: u64::from(side),
                limit: u64::from(MAX_SIDE),
            });
        }
        let started = Instant::now();
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        if self
            .mesh
            .as_ref()
            .is_none_or(|m| !m.holds(&scene.mesh, &scene.labels))
        {
            self.mesh = None;
            self.mesh = Some(MeshBuffers::new(device, &scene.mesh, &scene.labels)?);
        }
        if self
            .targets
            .as_ref()
            .is_none_or(|(g, _)| (g.width, g.height) != (width, height))
        {
            self.targets = Some((
                GTargets::new(device, width, height),
                ShadeTargets::new(device, width, height),
            ));
        }
        let (Some(mesh), Some((g, out))) = (&self.mesh, &self.targets) else {
            return Err(GpuError::Device("the mesh or targets were not made".into()));
        };
        let mut encoder = device.create_command_encoder(&Default::default());
        let timer = self.timer.as_ref();
        let raster_writes = timer.map(|t| t.render(0));
        self.gbuffer
            .record(device, queue, &mut encoder, scene, mesh, g, raster_writes);
        let terms = ShadeUniform::of(scene, lobe, width, height, shading.record_intensities);
        let shared = self.shade.bind(device, queue, &terms, mesh, g, out);
        let sets = region_sets(shading);
        self.planned = sets.is_some();
        if let Some(sets) = sets {
            let slot = timer.map(|t| t.slot(1));
            self.poly.record(
                device,
                queue,
                &mut encoder,
                scene,
                shading,
                sets,
                mesh,
                g,
                &shared,
                slot,
            );
        } else if shading.mode == ShadingMode::Gouraud {
            let slot = timer.map(|t| t.slot(1));
            self.gouraud.record(
                device,
                queue,
                &mut encoder,
                scene,
                mesh,
                &shared,
                pixel_workgroups(g),
                slot,
            );
        } else {
            let writes = timer.map(|t| t.compute(1));
            self.exact
                .record(&mut encoder, &[&shared], pixel_workgroups(g), writes);
        }
        if let Some(timer) = timer {
            timer.resolve(&mut encoder);
        }
        queue.submit([encoder.finish()]);
        let colour = readback::read_buffer(device, queue, &out.colour)?;
        let ids = readback::read_texture_u32(device, queue, &g.id_texture)?;
        let intensity = if shading.record_intensities {
            Some(readback::read_buffer(device, queue, &out.intensity)?)
        } else {
            None
        };
        let frame_ms = started.elapsed().as_secs_f64() * 1e3;
        let passes = timer.map(|t| t.read(device, queue)).transpose()?;
        let mut frame = Frame::new(width, height, scene.background);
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
        match intensity {
            Some(bytes) => {
                let pairs: &[[f32; 2]] = bytemuck::cast_slice(&bytes);
                frame.diffuse = pairs.iter().map(|p| p[0]).collect();
                frame.specular = pairs.iter().map(|p| p[1]).collect();
            }
            None => {
                frame.diffuse.clear();
                frame.specular.clear();
            }
        }
        Ok(GpuFrame {
            frame,
            frame_ms,
            raster_ms: passes.map(|p| p[0]),
            shade_ms: passes.map(|p| p[1]),
        })
    }

    /// Reads back the interval layout of the last frame, which must have been drawn in
    /// a polynomial mode.
    pub fn read_plan(&self) -> Result<GpuPlan, GpuError> {
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let (Some(plan), Some((g, _)), true) = (&self.poly.plan, &self.targets, self.planned)
        else {
            return Err(GpuError::Device(
                "no frame was drawn in a polynomial mode".into(),
            ));
        };
        let words = readback::read_buffer(device, queue, plan)?;
        let words: &[u32] = bytemuck::cast_slice(&words);
        Ok(GpuPlan {
            width: g.width,
            height: g.height,
            rows: decode_plan(words, g.width, g.height),
            ids: readback::read_texture_u32(device, queue, &g.id_texture)?,
            depth: readback::read_texture_u32(device, queue, &g.depth_texture)?
                .into_iter()
                .map(f32::from_bits)
                .collect(),
        })
    }
}
