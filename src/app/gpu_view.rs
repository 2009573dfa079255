//! The viewport drawn by the GPU renderer on eframe's own device: the picture is
//! composed on the GPU into a texture registered with egui's renderer, at the
//! viewport's full pixel size, with the GPU's own metrics and pass times. The CPU
//! core keeps drawing the reference set the tools, the inspector and exports use.

use eframe::egui;
use eframe::egui_wgpu;
use visage_core::{Scene, Shading, ShadingMode};
use visage_gpu::{Gpu, GpuRenderer, GpuView, GpuViewFrame};

use super::settings::RendererChoice;
use super::viewport::ViewKind;

/// The device descriptor the app's window asks for: the adapter's own limits (the
/// GPU renderer's passes bind more storage buffers than wgpu's defaults allow) and
/// timestamp queries where the adapter has them.
pub fn wgpu_setup() -> egui_wgpu::WgpuSetup {
    egui_wgpu::WgpuSetup::CreateNew(egui_wgpu::WgpuSetupCreateNew {
        device_descriptor: std::sync::Arc::new(Gpu::device_descriptor),
        ..egui_wgpu::WgpuSetupCreateNew::without_display_handle()
    })
}

/// What the viewport shows and who draws it.
#[derive(Clone, Debug, PartialEq)]
pub enum Drawn {
    /// The GPU renderer, on this adapter.
    Gpu(String),
    /// The CPU core, and why.
    Cpu(String),
}

/// The GPU renderer of the window's device and the texture it draws into.
pub struct GpuViewport {
    render_state: egui_wgpu::RenderState,
    /// `Err` when the device cannot run the renderer.
    renderer: Result<GpuRenderer, String>,
    software: bool,
    texture: Option<egui::TextureId>,
    /// What the texture shows: the request it was drawn for.
    shown: Option<Key>,
    /// The last picture's figures and times.
    pub last: Option<GpuViewFrame>,
    /// The last picture's pixel size.
    pub size: [u32; 2],
    /// Why the last picture failed, if it did.
    pub error: Option<String>,
}

/// What a picture was drawn for, beside the scene and shading (whose changes the
/// viewport reports).
#[derive(Clone, Debug, PartialEq)]
struct Key {
    size: [u32; 2],
    view: GpuView,
}

impl GpuViewport {
    /// The GPU renderer on the window's device.
    pub fn new(render_state: egui_wgpu::RenderState) -> GpuViewport {
        let gpu = Gpu {
            device: render_state.device.clone(),
            queue: render_state.queue.clone(),
            info: render_state.adapter.get_info(),
        };
        let software = gpu.is_software();
        GpuViewport {
            renderer: GpuRenderer::try_new(gpu).map_err(|e| e.to_string()),
            render_state,
            software,
            texture: None,
            shown: None,
            last: None,
            size: [0, 0],
            error: None,
        }
    }

    /// The adapter as a user reads it.
    pub fn adapter(&self) -> String {
        match &self.renderer {
            Ok(r) => r.gpu().describe(),
            Err(_) => self.render_state.adapter.get_info().name,
        }
    }

    /// Who draws `view` in `mode` with `choice`, and why.
    pub fn who_draws(&self, choice: RendererChoice, view: ViewKind, mode: ShadingMode) -> Drawn {
        let cpu = |why: &str| Drawn::Cpu(why.to_string());
        match (&self.renderer, choice) {
            (_, RendererChoice::Cpu) => cpu("chosen"),
            (Err(e), _) => Drawn::Cpu(format!("the GPU renderer cannot run here: {e}")),
            (Ok(_), RendererChoice::Auto) if self.software => {
                cpu("Auto: the adapter is a CPU, where the core is faster")
            }
            _ if mode == ShadingMode::Datapath => cpu("the datapath mode is the CPU's"),
            _ if gpu_view(view, 0.5, [false; 8]).is_none() => cpu("this view is the CPU's"),
            _ => Drawn::Gpu(self.adapter()),
        }
    }

    /// Draws the picture for `scene` at `size` when the scene or shading `changed` or
    /// it shows another size or view; returns the texture to paint.
    #[allow(clippy::too_many_arguments)]
    pub fn draw(
        &mut self,
        scene: &Scene,
        shading: &Shading,
        changed: bool,
        size: [u32; 2],
        view: ViewKind,
        split: f32,
        hidden: [bool; 8],
    ) -> Option<egui::TextureId> {
        let renderer = self.renderer.as_mut().ok()?;
        let view = gpu_view(view, split, hidden)?;
        let key = Key { size, view };
        if changed || self.shown.as_ref() != Some(&key) {
            match renderer.render_view(scene, size[0], size[1], shading, view) {
                Ok(frame) => {
                    self.last = Some(frame);
                    self.size = size;
                    self.error = None;
                }
                Err(e) => {
                    self.error = Some(e.to_string());
                    self.shown = None;
                    return None;
                }
            }
            let picture = renderer.picture()?;
            let device = &self.render_state.device;
            let mut egui_renderer = self.render_state.renderer.write();
            let filter = eframe::wgpu::FilterMode::Linear;
            self.texture = Some(match self.texture {
                Some(id) => {
                    egui_renderer
                        .update_egui_texture_from_wgpu_texture(device, picture, filter, id);
                    id
                }
                None => egui_renderer.register_native_texture(device, picture, filter),
            });
            self.shown = Some(key);
        }
        self.texture
    }

    /// The overlay's lines for the last picture.
    pub fn overlay_lines(&self, mode: ShadingMode) -> Vec<String> {
        let Some(f) = &self.last else {
            return vec![format!("GPU · {}", self.adapter())];
        };
        let timed = match (f.raster_ms, f.shade_ms, f.metrics_ms) {
            (Some(r), Some(s), Some(m)) => {
                format!("GPU raster {r:.2} ms · shade {s:.2} ms · metrics {m:.2} ms (timestamps)")
            }
            _ => format!(
                "GPU frame {:.1} ms (submit to done, no timestamps)",
                f.frame_ms
            ),
        };
        let m = &f.metrics.overall;
        vec![
            format!(
                "GPU · {} · {}×{} · {mode}",
                self.adapter(),
                self.size[0],
                self.size[1]
            ),
            timed,
            format!(
                "NMSE {:.2e} · max {:.1} LSB · PSNR {:.1} dB (GPU)",
                m.nmse, m.max_err_lsb, m.psnr_db
            ),
        ]
    }
}

/// The GPU's picture of an app view, or `None` for the views the CPU composes
/// (before/after and displacement, which need the edit's second frame and its map).
fn gpu_view(view: ViewKind, split: f32, hidden: [bool; 8]) -> Option<GpuView> {
    match view {
        ViewKind::Image => Some(GpuView::Image),
        ViewKind::Heatmap => Some(GpuView::Heatmap),
        ViewKind::Split => Some(GpuView::Split { at: split }),
        ViewKind::Regions => Some(GpuView::Regions { hidden }),
        ViewKind::BeforeAfter | ViewKind::Displacement => None,
    }
}
