//! What every GPU pass records with: the device and queue, the submission's command
//! encoder, the frame's timestamp queries and the strip's G-buffer, in one context so
//! a pass's `record` takes only its own inputs.

use std::cell::RefCell;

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
    /// The submission's uniforms, each pass's at its own offset.
    uniforms: &'a UniformArena,
    /// Bytes of the uniforms recorded so far, written at submission.
    staged: RefCell<Vec<u8>>,
}

impl<'a> PassContext<'a> {
    /// A new encoder on `gpu` for passes over `g` with their uniforms in `uniforms`,
    /// timed by `timer` where given.
    pub(crate) fn new(
        gpu: &'a Gpu,
        g: &'a GTargets,
        uniforms: &'a UniformArena,
        timer: Option<&'a PassTimer>,
    ) -> Self {
        PassContext {
            device: &gpu.device,
            queue: &gpu.queue,
            encoder: gpu.device.create_command_encoder(&Default::default()),
            g,
            timer,
            sync: &gpu.sync,
            uniforms,
            staged: RefCell::new(Vec::new()),
        }
    }

    /// A uniform of `value` for one pass of this submission: a slot of the arena (or,
    /// past its end, a buffer of its own), so passes recorded together with different
    /// terms each read their own.
    pub(crate) fn uniform<T: bytemuck::Pod>(&self, value: &T) -> UniformSlot {
        let bytes = bytemuck::bytes_of(value);
        let mut staged = self.staged.borrow_mut();
        let offset = staged.len() as u64;
        let size = bytes.len() as u64;
        if offset + size <= self.uniforms.buffer.size() {
            staged.extend_from_slice(bytes);
            let end = staged.len().next_multiple_of(self.uniforms.align as usize);
            staged.resize(end, 0);
            return UniformSlot {
                buffer: self.uniforms.buffer.clone(),
                offset,
                size,
            };
        }
        let buffer = self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("uniform past the arena"),
            size: size.next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT),
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        self.queue.write_buffer(&buffer, 0, bytes);
        UniformSlot {
            buffer,
            offset: 0,
            size,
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

    /// Writes the uniforms and submits what was recorded.
    pub(crate) fn submit(self) {
        let staged = self.staged.into_inner();
        if !staged.is_empty() {
            self.queue.write_buffer(&self.uniforms.buffer, 0, &staged);
        }
        self.sync.submitted();
        self.queue.submit([self.encoder.finish()]);
    }
}

/// One buffer of the uniforms of a submission's passes, each at an offset aligned as
/// the device requires: a `write_buffer` lands before the whole submission runs, so a
/// buffer per pass rewritten for a second run would hold only its last terms.
pub(crate) struct UniformArena {
    buffer: wgpu::Buffer,
    align: u64,
}

impl UniformArena {
    /// Bytes of the arena: far more than a frame's passes write (about a dozen uniforms
    /// of at most a few hundred bytes); any past it get buffers of their own.
    const BYTES: u64 = 64 * 1024;

    pub(crate) fn new(device: &wgpu::Device) -> UniformArena {
        UniformArena {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("uniforms"),
                size: Self::BYTES,
                usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            align: u64::from(device.limits().min_uniform_buffer_offset_alignment).max(16),
        }
    }
}

/// A pass's uniform: where in which buffer its terms lie.
pub(crate) struct UniformSlot {
    buffer: wgpu::Buffer,
    offset: u64,
    size: u64,
}

impl UniformSlot {
    /// The binding `binding` of this uniform.
    pub(crate) fn entry(&self, binding: u32) -> wgpu::BindGroupEntry<'_> {
        wgpu::BindGroupEntry {
            binding,
            resource: wgpu::BindingResource::Buffer(wgpu::BufferBinding {
                buffer: &self.buffer,
                offset: self.offset,
                size: std::num::NonZeroU64::new(self.size),
            }),
        }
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
