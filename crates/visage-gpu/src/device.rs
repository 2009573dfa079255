//! The wgpu device the renderer draws with: one of its own (headless, for the CLI and
//! tests) or the one the app's window already has.

use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};

use visage_render::backend::FrameSync;

/// Why the GPU renderer cannot draw; callers fall back to the CPU renderer.
#[derive(Debug, thiserror::Error)]
pub enum GpuError {
    /// No adapter (no Vulkan, Metal or DX12 driver, or none that works).
    #[error("no GPU adapter is available: {0}")]
    NoAdapter(String),
    /// The adapter refused a device with the limits the renderer needs.
    #[error("the GPU adapter '{adapter}' refused a device: {reason}")]
    NoDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        reason: String,
    },
    /// The device lacks a format, limit or feature the renderer's pipelines need.
    #[error("the GPU adapter '{adapter}' cannot run the GPU renderer: {reason}")]
    Incapable {
        /// The adapter's name.
        adapter: String,
        /// What is missing, as wgpu's validation says it.
        reason: String,
    },
    /// A mode the GPU renderer does not reproduce.
    #[error("the GPU renderer does not draw the '{0}' mode (the CPU renderer does)")]
    Unsupported(&'static str),
    /// A frame or mesh past what the device can hold.
    #[error("{what} is past the GPU's limit: {size} against {limit}")]
    TooLarge {
        /// What was too large.
        what: &'static str,
        /// Its size.
        size: u64,
        /// The device's limit.
        limit: u64,
    },
    /// The device failed while drawing or reading back.
    #[error("the GPU failed: {0}")]
    Device(String),
}

/// A device and queue with the adapter they came from.
#[derive(Clone, Debug)]
pub struct Gpu {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter.
    pub info: wgpu::AdapterInfo,
    /// The renderer's submissions, waits and bytes read back on this device.
    pub(crate) sync: Arc<SyncCounts>,
}

impl Gpu {
    /// The renderer's device from a device and queue made elsewhere (a window's).
    pub fn new(device: wgpu::Device, queue: wgpu::Queue, info: wgpu::AdapterInfo) -> Gpu {
        Gpu {
            device,
            queue,
            info,
            sync: Arc::default(),
        }
    }

    /// A device of its own, with no window: the first Vulkan, Metal or DX12 adapter,
    /// high performance preferred, else any other (OpenGL); `WGPU_BACKEND` picks.
    pub fn headless() -> Result<Gpu, GpuError> {
        let request = |backends| {
            let mut desc = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
            desc.backends = backends;
            let instance = wgpu::Instance::new(desc);
            pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
                power_preference: wgpu::PowerPreference::HighPerformance,
                ..Default::default()
            }))
        };
        let adapter = match wgpu::Backends::from_env() {
            Some(backends) => request(backends),
            None => request(wgpu::Backends::PRIMARY).or_else(|_| request(wgpu::Backends::all())),
        }
        .map_err(|e| GpuError::NoAdapter(e.to_string()))?;
        let info = adapter.get_info();
        let (device, queue) = pollster::block_on(
            adapter.request_device(&Gpu::device_descriptor(&adapter)),
        )
        .map_err(|e| GpuError::NoDevice {
            adapter: info.name.clone(),
            reason: e.to_string(),
        })?;
        Ok(Gpu::new(device, queue, info))
    }

    /// The device the renderer asks of `adapter`: the adapter's own limits, so dense
    /// meshes fit its storage buffers, and timestamp queries and subgroups where it has
    /// them.
    pub fn device_descriptor(adapter: &wgpu::Adapter) -> wgpu::DeviceDescriptor<'static> {
        wgpu::DeviceDescriptor {
            label: Some("visage"),
            required_features: adapter.features()
                & (wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::SUBGROUP),
            required_limits: adapter.limits(),
            experimental_features: wgpu::ExperimentalFeatures::disabled(),
            memory_hints: wgpu::MemoryHints::Performance,
            trace: wgpu::Trace::Off,
        }
    }

    /// True for a CPU adapter (lavapipe, llvmpipe, WARP), where the core's CPU
    /// renderer is faster.
    pub fn is_software(&self) -> bool {
        self.info.device_type == wgpu::DeviceType::Cpu
    }

    /// The adapter as a user reads it: name, backend and driver.
    pub fn describe(&self) -> String {
        let driver = if self.info.driver.is_empty() {
            String::new()
        } else {
            format!(", {}", self.info.driver)
        };
        format!("{} ({}{driver})", self.info.name, self.info.backend)
    }
}

/// Counts of how the renderer synchronised with the device: submissions, blocking
/// waits and bytes copied back to the host, read per frame as [`FrameSync`].
#[derive(Debug, Default)]
pub(crate) struct SyncCounts {
    submits: AtomicU32,
    waits: AtomicU32,
    readback_bytes: AtomicU64,
}

impl SyncCounts {
    pub(crate) fn submitted(&self) {
        self.submits.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn waited(&self) {
        self.waits.fetch_add(1, Ordering::Relaxed);
    }

    pub(crate) fn read_back(&self, bytes: u64) {
        self.readback_bytes.fetch_add(bytes, Ordering::Relaxed);
    }

    /// The counts so far; a frame's are the difference of two.
    pub(crate) fn now(&self) -> FrameSync {
        FrameSync {
            submits: self.submits.load(Ordering::Relaxed),
            waits: self.waits.load(Ordering::Relaxed),
            readback_bytes: self.readback_bytes.load(Ordering::Relaxed),
        }
    }
}
