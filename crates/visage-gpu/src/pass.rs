//! What every GPU pass records with: the device and queue, the submission's command
//! encoder, the frame's timestamp queries and the strip's G-buffer, in one context so
//! a pass's `record` takes only its own inputs.

use visage_render::Scene;

use crate::Gpu;
use crate::device::SyncCounts;
use crate::gbuffer::GTargets;
use crate::mesh_buffers::MeshBuffers;
use crate::timing::{PassTimer, TimedPass};

/// One submission's recording: the passes of a strip recorded into its encoder, then
/// submitted together.
pub(crate) struct PassContext<'a> {
    /// The device the passes make their buffers and bind groups on.
    pub(crate) device: &'a wgpu::Device,
    /// The queue their uniforms are written to and the encoder is submitted to.
    pub(crate) queue: &'a wgpu::Queue,
    /// The encoder the passes are recorded into.
    pub(crate) encoder: wgpu::CommandEncoder,
    /// The strip's G-buffer: the targets the G-buffer pass draws and the others read,
    /// with the strip's size and place in the frame.
    pub(crate) g: &'a GTargets,
    /// The frame's timestamp queries, where the device has them.
    timer: Option<&'a PassTimer>,
    sync: &'a SyncCounts,
}

impl<'a> PassContext<'a> {
    /// A new encoder on `gpu` for passes over `g`, timed by `timer` where given.
    pub(crate) fn new(gpu: &'a Gpu, g: &'a GTargets, timer: Option<&'a PassTimer>) -> Self {
        PassContext {
            device: &gpu.device,
            queue: &gpu.queue,
            encoder: gpu.device.create_command_encoder(&Default::default()),
            g,
            timer,
            sync: &gpu.sync,
        }
    }

    /// The timestamp writes of a render pass timed as `timed` (`None`: untimed, or no
    /// timestamp queries).
    pub(crate) fn render_writes(
        &self,
        timed: Option<TimedPass>,
    ) -> Option<wgpu::RenderPassTimestampWrites<'a>> {
        self.timer
            .zip(timed)
            .map(|(timer, pass)| timer.render(pass))
    }

    /// The query set and begin index of a span of compute passes timed as `timed`
    /// (what [`crate::timing::span_writes`] takes).
    pub(crate) fn span(&self, timed: Option<TimedPass>) -> Option<(&'a wgpu::QuerySet, u32)> {
        self.timer.zip(timed).map(|(timer, pass)| timer.slot(pass))
    }

    /// Resolves the timestamps of `passes`, the ones this submission wrote, at the end
    /// of the encoder's work (the last submission of a strip).
    pub(crate) fn resolve_timestamps(&mut self, passes: &[TimedPass]) {
        if let Some(timer) = self.timer {
            timer.resolve(&mut self.encoder, passes);
        }
    }

    /// Submits what was recorded.
    pub(crate) fn submit(self) {
        self.sync.submitted();
        self.queue.submit([self.encoder.finish()]);
    }
}

/// A scene with the device's buffers of its mesh: what a pass draws or shades.
#[derive(Clone, Copy)]
pub(crate) struct GpuScene<'a> {
    /// The scene: camera, lights, material and the mesh on the host.
    pub(crate) scene: &'a Scene,
    /// Its mesh and labels on the device.
    pub(crate) mesh: &'a MeshBuffers,
}
