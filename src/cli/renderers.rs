//! The renderers a subcommand draws with: the CPU core always, and the GPU renderer
//! where `--gpu` asks for it and an adapter can be had (else a one-line note says the
//! CPU draws). Every subcommand draws through `visage_render::backend::FrameRenderer`,
//! so none has a GPU twin.

use std::io::Write as _;
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

use visage_gpu::{GpuFrameRenderer, GpuRenderer};
use visage_render::Shading;
use visage_render::backend::{CpuRenderer, FrameRenderer};

/// The CPU core and, where asked for and available, the GPU renderer.
pub struct Renderers {
    gpu: Option<GpuFrameRenderer>,
    cpu: CpuRenderer,
}

impl Renderers {
    /// The CPU core, with the GPU renderer when `want_gpu` (after a note if there is no
    /// adapter).
    pub fn new(want_gpu: bool) -> Renderers {
        Renderers {
            gpu: want_gpu
                .then(gpu_renderer)
                .flatten()
                .map(GpuFrameRenderer::new),
            cpu: CpuRenderer::default(),
        }
    }

    /// True where the GPU renderer draws.
    pub fn has_gpu(&self) -> bool {
        self.gpu.is_some()
    }

    /// The GPU's adapter, where the GPU renderer draws.
    pub fn gpu_description(&self) -> Option<String> {
        self.gpu.as_ref().map(FrameRenderer::describe)
    }

    /// The renderer asked for, if it draws `shading`'s mode: `None` where the GPU was
    /// asked for and does not (the caller says so and draws on [`Renderers::cpu`]).
    pub fn drawing(&mut self, shading: &Shading) -> Option<&mut dyn FrameRenderer> {
        match &mut self.gpu {
            Some(gpu) if gpu.draws(shading) => Some(gpu),
            Some(_) => None,
            None => Some(&mut self.cpu),
        }
    }

    /// The GPU renderer and the CPU core together, where the GPU draws `shading`'s
    /// mode (a table of the one beside the other).
    pub fn gpu_beside_cpu(
        &mut self,
        shading: &Shading,
    ) -> Option<(&mut dyn FrameRenderer, &mut CpuRenderer)> {
        match &mut self.gpu {
            Some(gpu) if gpu.draws(shading) => Some((gpu, &mut self.cpu)),
            _ => None,
        }
    }

    /// The GPU renderer itself, for what only it does (the app's views).
    pub fn gpu_renderer_mut(&mut self) -> Option<&mut GpuRenderer> {
        self.gpu.as_mut().map(GpuFrameRenderer::renderer_mut)
    }

    /// The CPU core.
    pub fn cpu(&mut self) -> &mut CpuRenderer {
        &mut self.cpu
    }
}

/// Whether this run drew on an OpenGL adapter ([`exit`]).
static DREW_ON_GL: AtomicBool = AtomicBool::new(false);

/// The GPU renderer on a headless device, or `None` after a one-line note when there is
/// no adapter or it cannot run the renderer.
pub fn gpu_renderer() -> Option<GpuRenderer> {
    match GpuRenderer::headless() {
        Ok(gpu) => {
            if gpu.gpu().info.backend == eframe::wgpu::Backend::Gl {
                DREW_ON_GL.store(true, Ordering::Relaxed);
            }
            Some(gpu)
        }
        Err(e) => {
            eprintln!("note: {e}; the CPU renderer draws instead");
            None
        }
    }
}

/// Ends the process with `code`. After a run on an OpenGL adapter it leaves without
/// the C library's exit handlers: Mesa's EGL (through libglvnd) can free its thread
/// state twice while the process tears down (wgpu issue 4285), aborting a run whose
/// output is already written. Everything is flushed and closed by then.
pub fn exit(code: ExitCode) -> ExitCode {
    if !DREW_ON_GL.load(Ordering::Relaxed) {
        return code;
    }
    let _ = std::io::stdout().flush();
    let _ = std::io::stderr().flush();
    let status = if code == ExitCode::SUCCESS { 0 } else { 2 };
    // SAFETY: `_exit` ends the process at once; nothing of this process runs after it,
    // and its files are closed and its streams flushed above.
    #[allow(unsafe_code)]
    unsafe {
        libc::_exit(status)
    }
}

/// Median of a list (the mean of the middle two for even lengths; NaN when empty).
pub fn median(mut v: Vec<f64>) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let m = v.len() / 2;
    if v.len().is_multiple_of(2) {
        0.5 * (v[m - 1] + v[m])
    } else {
        v[m]
    }
}
