//! Error metrics and the error heatmap on the GPU (`shaders/metrics.wgsl`): a frame
//! against the exact Phong frame of the same G-buffer, reduced to per-region sums the
//! core's [`ErrorSums`] turns into figures, and the heatmap coloured on the GPU.

use bytemuck::{Pod, Zeroable};
use image::Rgb;
use visage_render::frame_metrics::{ErrorStats, ErrorSums};
use visage_render::heatmap::{self, HeatmapScale};

use crate::GpuError;
use crate::gbuffer::{entry, view_entry};
use crate::pass::PassContext;
use crate::readback::{Readback, ReadbackBelt};
use crate::shade::{
    READ, ShadeTargets, WRITE, buffer_entry, compute_pipeline, dispatch, shader_module,
    texture_entry, tiles,
};
use crate::timing::{TimedPass, span_writes};

/// Region labels the reduction keeps apart.
const REGIONS: usize = 8;
/// Words per region (`QUANTITIES` in `metrics.wgsl`).
const QUANTITIES: usize = 9;

/// `Params` in `metrics.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct MetricsUniform {
    width: u32,
    height: u32,
    max_lsb: f32,
    log_scale: u32,
}

/// The errors of a GPU frame against the GPU's exact Phong of the same G-buffer.
#[derive(Clone, Debug, PartialEq)]
pub struct GpuMetrics {
    /// Over every covered pixel.
    pub overall: ErrorStats,
    /// Per region label that has pixels, as the core's `error_stats_by_region` lists them.
    pub regions: Vec<(u8, ErrorStats)>,
}

impl GpuMetrics {
    /// The figures of per-region sums, as the core's `error_stats` and
    /// `error_stats_by_region` give them.
    pub(crate) fn of(sums: &RegionSums) -> GpuMetrics {
        let mut overall = ErrorSums::default();
        let mut regions = Vec::new();
        for (region, sums) in sums.iter().enumerate() {
            if sums.pixels == 0 {
                continue;
            }
            overall.merge(sums);
            regions.push((region as u8, sums.stats()));
        }
        GpuMetrics {
            overall: overall.stats(),
            regions,
        }
    }
}

/// A frame's (or a strip's) error sums per region label.
pub(crate) type RegionSums = [ErrorSums; REGIONS];

/// The sums of the reduction's words: per region, pixels, the six sums, the largest
/// channel error and the pixels over one LSB.
pub(crate) fn sums_of(words: &[u32]) -> RegionSums {
    let mut out = RegionSums::default();
    for (sums, q) in out.iter_mut().zip(words.chunks_exact(QUANTITIES)) {
        let f = |k: usize| f64::from(f32::from_bits(q[k]));
        *sums = ErrorSums {
            pixels: q[0] as usize,
            err: f(1),
            energy: f(2),
            err_d: f(3),
            energy_d: f(4),
            err_s: f(5),
            energy_s: f(6),
            max_err: f(7),
            over: q[8] as usize,
            intensities_missing: false,
        };
    }
    out
}

/// The three pipelines, the colour map and the reduction's buffers.
pub(crate) struct MetricsPass {
    layout: wgpu::BindGroupLayout,
    rows_pass: wgpu::ComputePipeline,
    frame_pass: wgpu::ComputePipeline,
    heat_pass: wgpu::ComputePipeline,
    colour_map: wgpu::Buffer,
    totals: wgpu::Buffer,
    /// Sized for the last frame: per-row sums and the heatmap.
    sized: Option<(u32, u32, wgpu::Buffer, wgpu::Buffer)>,
}

impl MetricsPass {
    pub(crate) fn new(device: &wgpu::Device) -> MetricsPass {
        use wgpu::util::DeviceExt;
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("metrics"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform),
                buffer_entry(1, READ),
                buffer_entry(2, READ),
                buffer_entry(3, READ),
                buffer_entry(4, READ),
                texture_entry(5, wgpu::TextureSampleType::Uint),
                buffer_entry(6, WRITE),
                buffer_entry(7, WRITE),
                buffer_entry(8, WRITE),
                buffer_entry(9, READ),
            ],
        });
        let module = shader_module(device, "metrics", crate::shaders::METRICS);
        let pipeline =
            |entry_point| compute_pipeline(device, &module, &[Some(&layout)], entry_point, &[]);
        // The core's colour map at 256 positions, interpolated between on the GPU.
        let map: Vec<[f32; 4]> = (0..256)
            .map(|i| {
                let Rgb([r, g, b]) = heatmap::colour_at(f64::from(i) / 255.0);
                [f32::from(r), f32::from(g), f32::from(b), 255.0]
            })
            .collect();
        MetricsPass {
            rows_pass: pipeline("reduce_rows"),
            frame_pass: pipeline("reduce_frame"),
            heat_pass: pipeline("paint_heatmap"),
            colour_map: device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some("inferno"),
                contents: bytemuck::cast_slice(&map),
                usage: wgpu::BufferUsages::STORAGE,
            }),
            totals: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("metric totals"),
                size: (REGIONS * QUANTITIES * 4) as u64,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            layout,
            sized: None,
        }
    }

    /// Records the reduction of `test` against `reference` over the context's
    /// G-buffer (and the heatmap with `scale`), the reductions timed as
    /// [`TimedPass::Reduce`] and the heatmap as [`TimedPass::Heatmap`] where `timed`.
    pub(crate) fn record(
        &mut self,
        ctx: &mut PassContext,
        test: &ShadeTargets,
        reference: &ShadeTargets,
        scale: Option<HeatmapScale>,
        timed: bool,
    ) {
        let g = ctx.g;
        let (w, h) = (g.width, g.height);
        if self.sized.as_ref().is_none_or(|s| (s.0, s.1) != (w, h)) {
            let buffer = |label, size| {
                ctx.device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some(label),
                    size,
                    usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                    mapped_at_creation: false,
                })
            };
            self.sized = Some((
                w,
                h,
                buffer(
                    "metric rows",
                    u64::from(h) * (REGIONS * QUANTITIES * 4) as u64,
                ),
                buffer("heatmap", u64::from(w) * u64::from(h) * 4),
            ));
        }
        let Some((_, _, rows, heat)) = &self.sized else {
            return;
        };
        let params = MetricsUniform {
            width: w,
            height: g.rows(),
            max_lsb: scale.and_then(|s| s.max_lsb).unwrap_or(-1.0),
            log_scale: u32::from(scale.is_some_and(|s| s.log)),
        };
        let uniform = ctx.uniform(&params);
        let group = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("metrics"),
            layout: &self.layout,
            entries: &[
                uniform.entry(0),
                entry(1, &test.colour),
                entry(2, &reference.colour),
                entry(3, &test.intensity),
                entry(4, &reference.intensity),
                view_entry(5, &g.id),
                entry(6, rows),
                entry(7, &self.totals),
                entry(8, heat),
                entry(9, &self.colour_map),
            ],
        });
        let mut passes: Vec<(&wgpu::ComputePipeline, [u32; 2])> = vec![
            (&self.rows_pass, [g.rows().div_ceil(64), 1]),
            (&self.frame_pass, [1, 1]),
        ];
        if scale.is_some() {
            passes.push((&self.heat_pass, tiles(w, g.rows())));
        }
        // The reductions (rows, then the frame) one span, the heatmap another.
        let reduce = ctx.span(timed.then_some(TimedPass::Reduce));
        let heat = ctx.span(timed.then_some(TimedPass::Heatmap));
        for (i, (pipeline, groups)) in passes.into_iter().enumerate() {
            let writes = match i {
                0 => span_writes(reduce, true, false),
                1 => span_writes(reduce, false, true),
                _ => span_writes(heat, true, true),
            };
            dispatch(&mut ctx.encoder, pipeline, &[&group], groups, writes);
        }
    }

    /// The heatmap buffer of the last reduction (RGBA8 per pixel).
    pub(crate) fn heat_buffer(&self) -> Option<&wgpu::Buffer> {
        self.sized.as_ref().map(|s| &s.3)
    }

    /// Records the copy of the last reduction's sums onto `belt`.
    pub(crate) fn copy_sums(&self, belt: &mut ReadbackBelt, ctx: &mut PassContext<'_>) -> Readback {
        belt.copy_buffer(ctx.device, &mut ctx.encoder, &self.totals, None)
    }

    /// Records the copy of the last heatmap's first `rows` rows (RGBA8 per pixel) onto
    /// `belt`.
    pub(crate) fn copy_heat_rows(
        &self,
        belt: &mut ReadbackBelt,
        ctx: &mut PassContext<'_>,
        rows: u32,
    ) -> Result<Readback, GpuError> {
        let Some((w, _, _, heat)) = &self.sized else {
            return Err(GpuError::Device("no heatmap was painted".into()));
        };
        let bytes = u64::from(*w) * u64::from(rows) * 4;
        Ok(belt.copy_buffer(ctx.device, &mut ctx.encoder, heat, Some(bytes)))
    }
}
