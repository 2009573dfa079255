//! GPU time per pass from timestamp queries, where the adapter has them.

use crate::GpuError;
use crate::readback;

/// Passes timed per frame: the G-buffer, the shading and (when measured) the metrics.
pub(crate) const PASSES: u32 = 3;

/// A timed pass of a frame, in the order of its timestamps.
#[derive(Clone, Copy, Debug)]
pub(crate) enum TimedPass {
    /// The G-buffer.
    Raster,
    /// The mode's shading.
    Shade,
    /// The reductions (and heatmap).
    Metrics,
}

impl TimedPass {
    /// The query index of the pass's begin timestamp (its end is the next one).
    fn begin(self) -> u32 {
        2 * self as u32
    }
}

/// A query set with a begin and end timestamp per pass, and its resolve buffer.
pub(crate) struct PassTimer {
    set: wgpu::QuerySet,
    resolved: wgpu::Buffer,
}

impl PassTimer {
    /// A timer, or `None` where the device has no timestamp queries.
    pub(crate) fn new(device: &wgpu::Device) -> Option<PassTimer> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        Some(PassTimer {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2 * PASSES,
            }),
            resolved: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass timestamps"),
                size: u64::from(2 * PASSES) * 8,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
        })
    }

    /// The timestamp writes of render pass `pass`.
    pub(crate) fn render(&self, pass: TimedPass) -> wgpu::RenderPassTimestampWrites<'_> {
        wgpu::RenderPassTimestampWrites {
            query_set: &self.set,
            beginning_of_pass_write_index: Some(pass.begin()),
            end_of_pass_write_index: Some(pass.begin() + 1),
        }
    }

    /// The query set and the begin index of pass `pass` (its end is the next one).
    pub(crate) fn slot(&self, pass: TimedPass) -> (&wgpu::QuerySet, u32) {
        (&self.set, pass.begin())
    }

    /// Resolves the timestamps of the first `passes` passes at the end of `encoder`'s
    /// work (the passes the frame wrote).
    pub(crate) fn resolve(&self, encoder: &mut wgpu::CommandEncoder, passes: u32) {
        let passes = passes.min(PASSES);
        encoder.resolve_query_set(&self.set, 0..2 * passes, &self.resolved, 0);
    }

    /// Milliseconds of each of the first `passes` passes of the last frame.
    pub(crate) fn read(
        &self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        passes: u32,
    ) -> Result<Vec<f64>, GpuError> {
        let bytes = readback::read_buffer(device, queue, &self.resolved)?;
        let ticks: &[u64] = bytemuck::cast_slice(&bytes);
        let ms_per_tick = f64::from(queue.get_timestamp_period()) * 1e-6;
        Ok((0..passes.min(PASSES) as usize)
            .map(|p| ticks[2 * p + 1].saturating_sub(ticks[2 * p]) as f64 * ms_per_tick)
            .collect())
    }
}

/// The timestamp writes of one compute pass of a timed span (`span`: the query set and
/// the span's begin index): its first pass writes the begin, its last the end, a pass
/// between writes none (wgpu refuses writes with neither).
pub(crate) fn span_writes(
    span: Option<(&wgpu::QuerySet, u32)>,
    begins: bool,
    ends: bool,
) -> Option<wgpu::ComputePassTimestampWrites<'_>> {
    span.filter(|_| begins || ends)
        .map(|(query_set, first)| wgpu::ComputePassTimestampWrites {
            query_set,
            beginning_of_pass_write_index: begins.then_some(first),
            end_of_pass_write_index: ends.then_some(first + 1),
        })
}
