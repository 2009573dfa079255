//! Copies from the GPU to the host. A frame's copies go through a [`ReadbackBelt`]:
//! recorded into the frame's own encoder and mapped together after one wait. The free
//! functions read one thing at a time (layouts, pictures), each with its own wait.

use std::sync::{Arc, Mutex};

use crate::{Gpu, GpuError};

/// Waits for the device to finish its queued work.
pub(crate) fn wait(gpu: &Gpu) -> Result<(), GpuError> {
    gpu.sync.waited();
    gpu.device
        .poll(wgpu::PollType::wait_indefinitely())
        .map(|_| ())
        .map_err(|e| GpuError::Device(e.to_string()))
}

/// A copy recorded on a [`ReadbackBelt`], to be read once the belt is mapped.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Readback(usize);

/// One copy's staging buffer and layout.
struct Pending {
    staging: wgpu::Buffer,
    /// Bytes copied (the staging buffer may be larger).
    bytes: u64,
    /// A texture's rows: bytes of a row without and with wgpu's padding.
    rows: Option<(usize, usize)>,
}

/// Staging buffers a belt keeps at most: a frame's copies (colour, visibility buffer,
/// intensities, sums, heatmap, timestamps) with room for a second size.
const KEPT_STAGING: usize = 12;

/// Staging buffers for copies from the device, kept from frame to frame (re_renderer's
/// read-back belt): a frame records its copies into its own encoder instead of one
/// submission each, maps them all after one wait and reads them in place, with no
/// fresh allocation or copy to a `Vec` per frame.
#[derive(Default)]
pub(crate) struct ReadbackBelt {
    free: Vec<wgpu::Buffer>,
    pending: Vec<Pending>,
}

impl ReadbackBelt {
    /// A free staging buffer of at least `bytes` (and less than twice, so a small copy
    /// does not hold a large buffer), or a new one.
    fn staging(&mut self, device: &wgpu::Device, bytes: u64) -> wgpu::Buffer {
        let fits = |b: &wgpu::Buffer| b.size() >= bytes && b.size() < bytes.max(256) * 2;
        match self.free.iter().position(fits) {
            Some(i) => self.free.remove(i),
            None => device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("readback belt"),
                size: bytes.next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT),
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
        }
    }

    /// Keeps `staging` for a later copy; past [`KEPT_STAGING`] buffers the oldest kept
    /// goes, so frames of ever new sizes do not pile up memory.
    fn keep(&mut self, staging: wgpu::Buffer) {
        if self.free.len() >= KEPT_STAGING {
            self.free.remove(0);
        }
        self.free.push(staging);
    }

    /// Records a copy of `buffer`'s first `bytes` (all of it with `None`) into
    /// `encoder`.
    pub(crate) fn copy_buffer(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        buffer: &wgpu::Buffer,
        bytes: Option<u64>,
    ) -> Readback {
        let bytes = bytes
            .unwrap_or(buffer.size())
            .next_multiple_of(wgpu::COPY_BUFFER_ALIGNMENT)
            .min(buffer.size());
        let staging = self.staging(device, bytes);
        encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, bytes);
        self.pending.push(Pending {
            staging,
            bytes,
            rows: None,
        });
        Readback(self.pending.len() - 1)
    }

    /// Records a copy of rows `y0..y0 + height` of `texture` into `encoder`.
    pub(crate) fn copy_texture_rows(
        &mut self,
        device: &wgpu::Device,
        encoder: &mut wgpu::CommandEncoder,
        texture: &wgpu::Texture,
        y0: u32,
        height: u32,
    ) -> Readback {
        let (row_bytes, padded) = texture_row_bytes(texture);
        let bytes = u64::from(padded) * u64::from(height);
        let staging = self.staging(device, bytes);
        record_texture_copy(encoder, texture, &staging, y0, height, padded);
        self.pending.push(Pending {
            staging,
            bytes,
            rows: Some((row_bytes as usize, padded as usize)),
        });
        Readback(self.pending.len() - 1)
    }

    /// Starts mapping the copies recorded so far (their submission made), without
    /// waiting: the frame's results arrive when the device is polled.
    pub(crate) fn map_submitted(&mut self) -> InFlight {
        let pending = std::mem::take(&mut self.pending);
        let arrived: Arrivals = Arc::new(Mutex::new(vec![None; pending.len()]));
        for (i, p) in pending.iter().enumerate() {
            let arrived = Arc::clone(&arrived);
            p.staging
                .slice(..p.bytes)
                .map_async(wgpu::MapMode::Read, move |result| {
                    if let Ok(mut arrived) = arrived.lock() {
                        arrived[i] = Some(result.map_err(|e| e.to_string()));
                    }
                });
        }
        InFlight { pending, arrived }
    }

    /// Waits once for the submitted copies, maps them and hands them to `read`; then
    /// unmaps them and keeps their buffers for the next frame.
    pub(crate) fn read<R>(
        &mut self,
        gpu: &Gpu,
        read: impl FnOnce(&Mapped<'_>) -> R,
    ) -> Result<R, GpuError> {
        let in_flight = self.map_submitted();
        let waited = wait(gpu);
        let result = in_flight.read(self, gpu, read);
        waited.and(result)
    }
}

/// Per copy of an [`InFlight`]: `None` until its mapping's callback ran, then whether
/// it mapped (or wgpu's reason why not).
type Arrivals = Arc<Mutex<Vec<Option<Result<(), String>>>>>;

/// Copies being mapped, read once they have all arrived (a read-back ring's slot).
pub(crate) struct InFlight {
    pending: Vec<Pending>,
    arrived: Arrivals,
}

impl InFlight {
    /// Whether every copy has arrived (or failed), so [`read`](Self::read) does not
    /// wait. The device must be polled for the mapping callbacks to run.
    pub(crate) fn ready(&self) -> bool {
        self.arrived
            .lock()
            .map(|arrived| arrived.iter().all(Option::is_some))
            .unwrap_or(true)
    }

    /// Hands the arrived copies to `read`, then unmaps them and gives their buffers back
    /// to `belt`; an error where a copy failed or had not arrived.
    pub(crate) fn read<R>(
        self,
        belt: &mut ReadbackBelt,
        gpu: &Gpu,
        read: impl FnOnce(&Mapped<'_>) -> R,
    ) -> Result<R, GpuError> {
        let arrived = self
            .arrived
            .lock()
            .map(|a| a.clone())
            .unwrap_or_else(|_| vec![None; self.pending.len()]);
        let mapped: Vec<bool> = arrived.iter().map(|a| matches!(a, Some(Ok(())))).collect();
        let failed = arrived.iter().find_map(|a| match a {
            Some(Err(e)) => Some(GpuError::Device(e.clone())),
            None => Some(GpuError::Device("a read-back had not arrived".into())),
            Some(Ok(())) => None,
        });
        let pending = self.pending;
        let result = match failed {
            Some(e) => Err(e),
            None => {
                let views: Result<Vec<_>, _> = pending
                    .iter()
                    .map(|p| p.staging.slice(..p.bytes).get_mapped_range())
                    .collect();
                match views {
                    Ok(views) => {
                        gpu.sync.read_back(pending.iter().map(|p| p.bytes).sum());
                        let result = read(&Mapped {
                            views: &views,
                            pending: &pending,
                        });
                        drop(views);
                        Ok(result)
                    }
                    Err(e) => Err(GpuError::Device(e.to_string())),
                }
            }
        };
        // A buffer whose mapping failed or never came is dropped, not kept.
        for (p, mapped) in pending.into_iter().zip(mapped) {
            if mapped {
                p.staging.unmap();
                belt.keep(p.staging);
            }
        }
        result
    }
}

/// The belt's copies, mapped.
pub(crate) struct Mapped<'a> {
    views: &'a [wgpu::BufferView],
    pending: &'a [Pending],
}

impl Mapped<'_> {
    /// A buffer's bytes.
    pub(crate) fn bytes(&self, readback: Readback) -> &[u8] {
        &self.views[readback.0]
    }

    /// A texture's rows of bytes, without wgpu's padding.
    pub(crate) fn rows(&self, readback: Readback) -> impl Iterator<Item = &[u8]> {
        let bytes: &[u8] = &self.views[readback.0];
        let (row, padded) = self.pending[readback.0]
            .rows
            .unwrap_or((bytes.len(), bytes.len().max(1)));
        bytes.chunks_exact(padded).map(move |r| &r[..row])
    }
}

/// Bytes of one of `texture`'s rows, without and with the padding a copy to a buffer
/// needs.
fn texture_row_bytes(texture: &wgpu::Texture) -> (u32, u32) {
    let texel_bytes = texture
        .format()
        .block_copy_size(Some(copy_aspect(texture)))
        .unwrap_or(4);
    let row_bytes = texture.width() * texel_bytes;
    (
        row_bytes,
        row_bytes.next_multiple_of(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT),
    )
}

fn copy_aspect(texture: &wgpu::Texture) -> wgpu::TextureAspect {
    if texture.format().is_depth_stencil_format() {
        wgpu::TextureAspect::DepthOnly
    } else {
        wgpu::TextureAspect::All
    }
}

fn record_texture_copy(
    encoder: &mut wgpu::CommandEncoder,
    texture: &wgpu::Texture,
    staging: &wgpu::Buffer,
    y0: u32,
    height: u32,
    padded: u32,
) {
    encoder.copy_texture_to_buffer(
        wgpu::TexelCopyTextureInfo {
            aspect: copy_aspect(texture),
            origin: wgpu::Origin3d { x: 0, y: y0, z: 0 },
            ..texture.as_image_copy()
        },
        wgpu::TexelCopyBufferInfo {
            buffer: staging,
            layout: wgpu::TexelCopyBufferLayout {
                offset: 0,
                bytes_per_row: Some(padded),
                rows_per_image: Some(height),
            },
        },
        wgpu::Extent3d {
            width: texture.width(),
            height,
            depth_or_array_layers: 1,
        },
    );
}

/// The bytes of `buffer` (which has `COPY_SRC`), in a submission and a wait of their
/// own.
pub(crate) fn read_buffer(gpu: &Gpu, buffer: &wgpu::Buffer) -> Result<Vec<u8>, GpuError> {
    let mut belt = ReadbackBelt::default();
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    let copy = belt.copy_buffer(&gpu.device, &mut encoder, buffer, None);
    gpu.sync.submitted();
    gpu.queue.submit([encoder.finish()]);
    belt.read(gpu, |mapped| mapped.bytes(copy).to_vec())
}

/// The words of `texture`'s texels (one per 4-byte texel, two per 8-byte one), row by
/// row without padding.
pub(crate) fn read_texture_u32(gpu: &Gpu, texture: &wgpu::Texture) -> Result<Vec<u32>, GpuError> {
    read_texture_rows(gpu, texture, 0, texture.height())
}

/// The words of rows `y0..y0 + height` of `texture`, without padding, in a submission
/// and a wait of their own.
pub(crate) fn read_texture_rows(
    gpu: &Gpu,
    texture: &wgpu::Texture,
    y0: u32,
    height: u32,
) -> Result<Vec<u32>, GpuError> {
    let mut belt = ReadbackBelt::default();
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    let copy = belt.copy_texture_rows(&gpu.device, &mut encoder, texture, y0, height);
    gpu.sync.submitted();
    gpu.queue.submit([encoder.finish()]);
    belt.read(gpu, |mapped| {
        mapped
            .rows(copy)
            .flat_map(|row| bytemuck::cast_slice::<u8, u32>(row).iter().copied())
            .collect()
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_belt_reads_what_was_copied_and_keeps_few_buffers_over_many_sizes() {
        let gpu = match Gpu::headless() {
            Ok(gpu) => gpu,
            Err(e) => panic!("{e}: the GPU tests need an adapter (mesa-vulkan-drivers)"),
        };
        let mut belt = ReadbackBelt::default();
        for words in (1..=40u32).map(|k| k * 1000) {
            let data: Vec<u32> = (0..words).map(|i| i ^ words).collect();
            let buffer = gpu.device.create_buffer(&wgpu::BufferDescriptor {
                label: None,
                size: u64::from(words) * 4,
                usage: wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            gpu.queue
                .write_buffer(&buffer, 0, bytemuck::cast_slice(&data));
            let mut encoder = gpu.device.create_command_encoder(&Default::default());
            let copy = belt.copy_buffer(&gpu.device, &mut encoder, &buffer, None);
            gpu.queue.submit([encoder.finish()]);
            let back: Vec<u32> = belt
                .read(&gpu, |mapped| {
                    bytemuck::cast_slice(mapped.bytes(copy)).to_vec()
                })
                .expect("read back");
            assert_eq!(back, data, "{words} words");
            assert!(belt.free.len() <= KEPT_STAGING, "{} kept", belt.free.len());
        }
        let counts = gpu.sync.now();
        assert_eq!((counts.waits, counts.readback_bytes), (40, 4000 * 41 * 20));
    }
}
