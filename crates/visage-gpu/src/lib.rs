//! Visage's GPU renderer: the core's scenes drawn with wgpu, every shading mode the
//! GPU reproduces computed in WGSL (the top-level `shaders/`), the frames read back as
//! the core's [`visage_render::Frame`] so they are measured the same way.
//!
//! The CPU core stays the reference; this crate has no GUI dependency, runs headless
//! ([`Gpu::headless`]) or on a device it is given (the app's), and says clearly when
//! there is no adapter so callers fall back to the CPU.

mod compose;
mod device;
mod frame_renderer;
mod gbuffer;
mod gouraud;
mod mesh_buffers;
mod metrics;
mod pass;
mod poly;
mod readback;
mod renderer;
mod setup;
mod shade;
pub mod shaders;
mod timing;

pub use device::{Gpu, GpuError};
pub use frame_renderer::GpuFrameRenderer;
pub use mesh_buffers::MeshUpload;
pub use metrics::GpuMetrics;
pub use poly::GpuInterval;
pub use renderer::{
    GpuComparison, GpuFrame, GpuPlan, GpuRenderer, GpuViewFrame, MAX_SIDE, PASS_PIXELS,
};
