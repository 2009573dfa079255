//! GPU time per pass from timestamp queries, where the adapter has them.

use crate::pass::PassContext;
use crate::readback::{Mapped, Readback, ReadbackBelt};

/// Passes timed per frame: the G-buffer, the polynomial modes' planning, the mode's
/// shading, the reference's, the metrics' reductions, the heatmap and the picture.
pub(crate) const PASSES: usize = 7;

/// A timed pass of a frame; each has a begin and an end timestamp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum TimedPass {
    /// The G-buffer.
    Raster,
    /// The polynomial modes' layout of runs and intervals (and their numbering).
    Plan,
    /// The mode's shading (for a polynomial mode, its intervals).
    Shade,
    /// Exact Phong, the reference of a comparison.
    Reference,
    /// The error reductions, per row and for the frame.
    Reduce,
    /// The error heatmap.
    Heatmap,
    /// The viewport's picture.
    Compose,
}

/// GPU milliseconds per [`TimedPass`], by its index; `None` for a pass not timed.
/// GPU milliseconds per [`TimedPass`] (by its index; `None` for a pass not timed), and
/// the span from the first pass's begin to the last's end.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct PassTimes {
    pub(crate) ms: [Option<f64>; PASSES],
    pub(crate) span_ms: Option<f64>,
}

impl TimedPass {
    /// The query index of the pass's begin timestamp (its end is the next one).
    fn begin(self) -> u32 {
        2 * self as u32
    }

    /// Where the pass's resolved timestamps lie in the resolve buffer (resolves land on
    /// 256-byte boundaries).
    fn resolved_at(self) -> u64 {
        self as u64 * wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT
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
                count: 2 * PASSES as u32,
            }),
            resolved: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("pass timestamps"),
                size: PASSES as u64 * wgpu::QUERY_RESOLVE_BUFFER_ALIGNMENT,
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

    /// Resolves the timestamps of `passes` at the end of `encoder`'s work: the passes
    /// the submission wrote, and no others (a query never written has no value).
    pub(crate) fn resolve(&self, encoder: &mut wgpu::CommandEncoder, passes: &[TimedPass]) {
        for &pass in passes {
            let first = pass.begin();
            encoder.resolve_query_set(
                &self.set,
                first..first + 2,
                &self.resolved,
                pass.resolved_at(),
            );
        }
    }

    /// Records the copy of the resolved timestamps onto `belt` (after
    /// [`resolve`](Self::resolve)).
    pub(crate) fn copy(&self, belt: &mut ReadbackBelt, ctx: &mut PassContext<'_>) -> Readback {
        belt.copy_buffer(ctx.device, &mut ctx.encoder, &self.resolved, None)
    }

    /// The times of `passes` from the copy `stamps` (what [`copy`](Self::copy)
    /// recorded) where there is a timer.
    pub(crate) fn read(
        timer: Option<&PassTimer>,
        queue: &wgpu::Queue,
        mapped: &Mapped<'_>,
        stamps: Option<Readback>,
        passes: &[TimedPass],
    ) -> Option<PassTimes> {
        timer
            .zip(stamps)
            .map(|(timer, s)| timer.times(queue, mapped.bytes(s), passes))
    }

    /// Milliseconds of each of `passes` from their copied timestamps.
    fn times(&self, queue: &wgpu::Queue, bytes: &[u8], passes: &[TimedPass]) -> PassTimes {
        let ticks: &[u64] = bytemuck::cast_slice(bytes);
        let ms_per_tick = f64::from(queue.get_timestamp_period()) * 1e-6;
        let mut times = PassTimes {
            span_ms: self.span_ms(queue, bytes, passes),
            ..PassTimes::default()
        };
        for &pass in passes {
            let at = pass.resolved_at() as usize / 8;
            if let (Some(begin), Some(end)) = (ticks.get(at), ticks.get(at + 1)) {
                times.ms[pass as usize] = Some(end.saturating_sub(*begin) as f64 * ms_per_tick);
            }
        }
        times
    }

    /// The GPU span of `passes`: from the earliest begin to the latest end (what the
    /// passes' sum is set against: gaps between them, or overlap).
    fn span_ms(&self, queue: &wgpu::Queue, bytes: &[u8], passes: &[TimedPass]) -> Option<f64> {
        let ticks: &[u64] = bytemuck::cast_slice(bytes);
        let ends = passes.iter().filter_map(|pass| {
            let at = pass.resolved_at() as usize / 8;
            Some((*ticks.get(at)?, *ticks.get(at + 1)?))
        });
        let (begin, end) = ends.fold(None, |span: Option<(u64, u64)>, (b, e)| {
            Some(span.map_or((b, e), |(sb, se)| (sb.min(b), se.max(e))))
        })?;
        Some(end.saturating_sub(begin) as f64 * f64::from(queue.get_timestamp_period()) * 1e-6)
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
