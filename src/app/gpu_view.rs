//! The viewport drawn by the GPU renderer on eframe's own device, through the renderer
//! interface: the picture is composed on the GPU into a texture registered with egui's
//! renderer, at the viewport's full pixel size, with the GPU's own metrics and pass
//! times. The CPU core keeps drawing the reference set the tools and the inspector use.

use std::path::PathBuf;

use eframe::egui;
use eframe::egui_wgpu;
use visage_gpu::{Gpu, GpuFrameRenderer, GpuRenderer};
use visage_render::backend::{DrawnPicture, FrameRenderer};
use visage_render::picture::{EditInputs, Picture};
use visage_render::{Scene, Shading, ShadingMode};

use super::render_worker::{RenderRequest, Reply, picture_lines, save_png, view_picture};
use super::settings::RendererChoice;
use super::worker::{Job, JobToken};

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
    renderer: Result<GpuFrameRenderer, String>,
    software: bool,
    texture: Option<egui::TextureId>,
    /// What the texture shows: the request it was drawn for.
    shown: Option<Key>,
    /// The last picture's figures and times.
    pub last: Option<DrawnPicture>,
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
    picture: Picture,
}

impl GpuViewport {
    /// The GPU renderer on the window's device.
    pub fn new(render_state: egui_wgpu::RenderState) -> GpuViewport {
        let gpu = Gpu::new(
            render_state.device.clone(),
            render_state.queue.clone(),
            render_state.adapter.get_info(),
        );
        let software = gpu.is_software();
        GpuViewport {
            renderer: GpuRenderer::try_new(gpu)
                .map(GpuFrameRenderer::new)
                .map_err(|e| e.to_string()),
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
            Ok(r) => r.describe(),
            Err(_) => self.render_state.adapter.get_info().name,
        }
    }

    /// Who draws `view` in `mode` with `choice`, and why.
    pub fn who_draws(&self, choice: RendererChoice, mode: ShadingMode) -> Drawn {
        let cpu = |why: &str| Drawn::Cpu(why.to_string());
        match (&self.renderer, choice) {
            (_, RendererChoice::Cpu) => cpu("chosen"),
            (Err(e), _) => Drawn::Cpu(format!("the GPU renderer cannot run here: {e}")),
            (Ok(_), RendererChoice::Auto) if self.software => {
                cpu("Auto: the adapter is a CPU, where the core is faster")
            }
            _ if mode == ShadingMode::Datapath => cpu("the datapath mode is the CPU's"),
            _ => Drawn::Gpu(self.adapter()),
        }
    }

    /// Draws `picture` of `scene` at `size` when the scene or shading `changed` or it
    /// shows another size or picture; returns the texture to paint. `edit` serves the
    /// before | after and displacement pictures.
    pub fn draw(
        &mut self,
        scene: &Scene,
        shading: &Shading,
        changed: bool,
        size: [u32; 2],
        picture: Picture,
        edit: Option<EditInputs>,
    ) -> Option<egui::TextureId> {
        let renderer = self.renderer.as_mut().ok()?;
        let key = Key { size, picture };
        // The figures of a frame submitted before, where they have arrived: the frame
        // loop never waits for them.
        match renderer.poll_picture() {
            Some(Ok(drawn)) => self.last = Some(drawn),
            Some(Err(e)) => self.error = Some(e.to_string()),
            None => {}
        }
        if changed || self.shown.as_ref() != Some(&key) {
            match renderer.submit_picture(scene, (size[0], size[1]), shading, picture, edit) {
                Ok(drawn) => {
                    if drawn.is_some() {
                        self.last = drawn;
                    }
                    self.size = size;
                    self.error = None;
                }
                Err(e) => {
                    self.error = Some(e.to_string());
                    self.shown = None;
                    return None;
                }
            }
            let texture = renderer.texture()?;
            let device = &self.render_state.device;
            let mut egui_renderer = self.render_state.renderer.write();
            let filter = eframe::wgpu::FilterMode::Linear;
            self.texture = Some(match self.texture {
                Some(id) => {
                    egui_renderer
                        .update_egui_texture_from_wgpu_texture(device, texture, filter, id);
                    id
                }
                None => egui_renderer.register_native_texture(device, texture, filter),
            });
            self.shown = Some(key);
        }
        self.texture
    }

    /// Whether a drawn picture's figures are still on their way (the UI repaints until
    /// they arrive).
    pub fn figures_pending(&self) -> bool {
        self.renderer
            .as_ref()
            .is_ok_and(|r| r.renderer().views_in_flight() > 0)
    }

    /// The device, for a second renderer off the UI thread (screenshots).
    pub fn device(&self) -> Option<Gpu> {
        self.renderer
            .as_ref()
            .ok()
            .map(|r| r.renderer().gpu().clone())
    }

    /// The overlay's lines for the last picture.
    pub fn overlay_lines(&self, shading: &Shading) -> Vec<String> {
        match &self.last {
            Some(drawn) => picture_lines(&self.adapter(), self.size, shading, drawn, None),
            None => vec![format!("GPU · {}", self.adapter())],
        }
    }
}

/// A screenshot of a view the GPU draws on screen, drawn off the UI thread by a GPU
/// renderer of its own on the window's device (in strips where it is larger than a
/// pass) and saved as PNG.
pub struct GpuExport {
    /// The window's device.
    pub gpu: Gpu,
    /// The view, its size and what it shows.
    pub request: RenderRequest,
    /// Where the PNG goes.
    pub path: PathBuf,
    /// Burn the overlay in.
    pub overlays: bool,
}

impl Job for GpuExport {
    const THREAD: &'static str = "visage-gpu-export";
    type Tag = u64;
    type Output = Reply;

    fn tag(&self) -> u64 {
        self.request.seq
    }

    fn run(self, _: &JobToken) -> Reply {
        let drawn = GpuRenderer::try_new(self.gpu)
            .map(GpuFrameRenderer::new)
            .map_err(|e| e.to_string())
            .and_then(|mut renderer| view_picture(&mut renderer, &self.request, self.overlays));
        Reply::Exported {
            seq: self.request.seq,
            result: drawn.and_then(|img| save_png(&img, self.path)),
        }
    }
}
