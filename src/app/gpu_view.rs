//! The viewport drawn by the GPU renderer on eframe's own device: the picture is
//! composed on the GPU into a texture registered with egui's renderer, at the
//! viewport's full pixel size, with the GPU's own metrics and pass times. The CPU
//! core keeps drawing the reference set the tools and the inspector use.

use std::path::PathBuf;

use eframe::egui;
use eframe::egui_wgpu;
use visage_face::sculpt::{EditSnapshot, displacement_scale_mm};
use visage_gpu::{EditViews, Gpu, GpuRenderer, GpuView, GpuViewFrame};
use visage_render::{Scene, Shading, ShadingMode};

use super::render_worker::{RenderRequest, Reply, burn_in, save_png};
use super::settings::RendererChoice;
use super::view::{ViewKind, plated_text};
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

    /// Draws the picture for `scene` at `size` when the scene or shading `changed` or
    /// it shows another size or view; returns the texture to paint. `edit` serves the
    /// before | after and displacement views.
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
        edit: Option<&EditSnapshot>,
    ) -> Option<egui::TextureId> {
        let renderer = self.renderer.as_mut().ok()?;
        let view = gpu_view(view, split, hidden, edit);
        let key = Key { size, view };
        if changed || self.shown.as_ref() != Some(&key) {
            let before = edit.map(|e| before_scene(scene, e));
            let inputs = edit.zip(before.as_ref()).map(|(e, before)| EditViews {
                before,
                signed_mm: &e.measurements.signed_mm,
            });
            match renderer.render_view(scene, size[0], size[1], shading, view, inputs) {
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

    /// The device, for a second renderer off the UI thread (screenshots).
    pub fn device(&self) -> Option<Gpu> {
        self.renderer.as_ref().ok().map(|r| r.gpu().clone())
    }

    /// The overlay's lines for the last picture.
    pub fn overlay_lines(&self, mode: ShadingMode) -> Vec<String> {
        let Some(f) = &self.last else {
            return vec![format!("GPU · {}", self.adapter())];
        };
        frame_lines(&self.adapter(), self.size, mode, f)
    }

    /// Draws the legend of the heatmap or displacement view along the bottom of `rect`
    /// (the CPU composes its legend into the picture; the GPU's picture is the frame).
    pub fn legend_ui(
        &self,
        painter: &egui::Painter,
        rect: egui::Rect,
        view: ViewKind,
        edit: Option<&EditSnapshot>,
    ) {
        let (colour, labels): (ColourMap, [String; 3]) = match (view, &self.last, edit) {
            (ViewKind::Heatmap, Some(f), _) => {
                let max = visage_render::heatmap::scale_max(
                    visage_render::heatmap::HeatmapScale::VIEWPORT,
                    f.metrics.overall.max_err_lsb as f32,
                );
                let colour: ColourMap = |t| visage_render::heatmap::colour_at(t).0;
                (
                    colour,
                    ["0".into(), "log scale".into(), format!("{max:.1} LSB")],
                )
            }
            (ViewKind::Displacement, _, Some(e)) => {
                let scale = displacement_scale_mm(&e.measurements.signed_mm);
                // Left to right from −scale (blue) to +scale (red).
                let colour: ColourMap = |t| visage_render::heatmap::displacement_colour(1.0 - t);
                (
                    colour,
                    [
                        format!("−{scale:.1} mm"),
                        "0".into(),
                        format!("+{scale:.1} mm"),
                    ],
                )
            }
            _ => return,
        };
        let bar = egui::Rect::from_min_size(
            egui::pos2(rect.left() + rect.width() / 8.0, rect.bottom() - 34.0),
            egui::vec2(rect.width() * 0.75, 10.0),
        );
        let steps = 64;
        for k in 0..steps {
            let [r, g, b] = colour((f64::from(k) + 0.5) / f64::from(steps));
            let x0 = bar.left() + bar.width() * k as f32 / steps as f32;
            let x1 = bar.left() + bar.width() * (k + 1) as f32 / steps as f32;
            painter.rect_filled(
                egui::Rect::from_x_y_ranges(x0..=x1, bar.y_range()),
                0.0,
                egui::Color32::from_rgb(r, g, b),
            );
        }
        let font = egui::FontId::monospace(11.0);
        let ink = egui::Color32::from_gray(230);
        for (label, at, anchor) in [
            (&labels[0], bar.left_bottom(), egui::Align2::LEFT_TOP),
            (&labels[1], bar.center_bottom(), egui::Align2::CENTER_TOP),
            (&labels[2], bar.right_bottom(), egui::Align2::RIGHT_TOP),
        ] {
            plated_text(
                painter,
                at + egui::vec2(0.0, 4.0),
                anchor,
                label.clone(),
                font.clone(),
                ink,
            );
        }
    }
}

/// A colour map over its scale's positions 0–1.
type ColourMap = fn(f64) -> [u8; 3];

/// The overlay's lines for a GPU picture of `size` drawn on `adapter`.
fn frame_lines(adapter: &str, size: [u32; 2], mode: ShadingMode, f: &GpuViewFrame) -> Vec<String> {
    let timed = match (f.raster_ms, f.shade_ms, f.metrics_ms) {
        (Some(r), Some(s), Some(m)) => format!(
            "GPU raster {r:.2} · shade {s:.2} · metrics {m:.2} ms (timestamps) · frame {:.1} ms",
            f.frame_ms
        ),
        _ => format!(
            "GPU frame {:.1} ms (submit to done, no timestamps)",
            f.frame_ms
        ),
    };
    let m = &f.metrics.overall;
    vec![
        format!("GPU · {adapter} · {}×{} · {mode}", size[0], size[1]),
        timed,
        format!(
            "NMSE {:.2e} · max {:.1} LSB · PSNR {:.1} dB (GPU)",
            m.nmse, m.max_err_lsb, m.psnr_db
        ),
    ]
}

/// Draws the view `shot` asks for with a renderer of its own on `gpu` (the window's device, off the UI
/// thread): the picture in strips where it is larger than a pass, the view's legend
/// along its bottom, the overlay burnt in when asked.
pub fn gpu_screenshot(
    gpu: Gpu,
    shot: &RenderRequest,
    overlays: bool,
) -> Result<image::RgbImage, String> {
    let adapter = gpu.describe();
    let mut renderer = GpuRenderer::try_new(gpu).map_err(|e| e.to_string())?;
    let view = gpu_view(shot.view, shot.split, shot.hidden, shot.edit.as_ref());
    let before = shot.edit.as_ref().map(|e| before_scene(&shot.scene, e));
    let inputs = shot
        .edit
        .as_ref()
        .zip(before.as_ref())
        .map(|(e, before)| EditViews {
            before,
            signed_mm: &e.measurements.signed_mm,
        });
    let (w, h) = (shot.width, shot.height);
    let frame = renderer
        .render_view(&shot.scene, w, h, &shot.shading, view, inputs)
        .map_err(|e| e.to_string())?;
    let mut img = renderer.read_picture().map_err(|e| e.to_string())?;
    match (shot.view, &shot.edit) {
        (ViewKind::Heatmap, _) if h > 2 * visage_render::heatmap::LEGEND_PX => {
            let max = visage_render::heatmap::scale_max(
                visage_render::heatmap::HeatmapScale::VIEWPORT,
                frame.metrics.overall.max_err_lsb as f32,
            );
            visage_render::heatmap::draw_legend(
                &mut img,
                h - visage_render::heatmap::LEGEND_PX,
                max,
                true,
            );
        }
        (ViewKind::Displacement, Some(e))
            if h > 2 * visage_face::sculpt::DISPLACEMENT_LEGEND_PX =>
        {
            let scale = displacement_scale_mm(&e.measurements.signed_mm);
            visage_face::sculpt::draw_displacement_legend(
                &mut img,
                h - visage_face::sculpt::DISPLACEMENT_LEGEND_PX,
                scale,
            );
        }
        _ => {}
    }
    if overlays {
        burn_in(
            &mut img,
            &frame_lines(&adapter, [w, h], shot.shading.mode(), &frame),
        );
    }
    Ok(img)
}

/// A screenshot of a view the GPU draws on screen, drawn by [`gpu_screenshot`] off the
/// UI thread and saved as PNG.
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
        Reply::Exported {
            seq: self.request.seq,
            result: gpu_screenshot(self.gpu, &self.request, self.overlays)
                .and_then(|img| save_png(&img, self.path)),
        }
    }
}

/// The GPU's picture of an app view.
fn gpu_view(view: ViewKind, split: f32, hidden: [bool; 8], edit: Option<&EditSnapshot>) -> GpuView {
    match view {
        ViewKind::Image => GpuView::Image,
        ViewKind::Heatmap => GpuView::Heatmap,
        ViewKind::Split => GpuView::Split { at: split },
        ViewKind::Regions => GpuView::Regions { hidden },
        ViewKind::BeforeAfter => GpuView::BeforeAfter { at: split },
        ViewKind::Displacement => GpuView::Displacement {
            scale_mm: edit.map_or(0.1, |e| displacement_scale_mm(&e.measurements.signed_mm)),
        },
        // Never drawn by the GPU (`Viewport::drawn` gives it to the CPU core).
        ViewKind::Asymmetry | ViewKind::DistanceToScan => GpuView::Image,
    }
}

/// The face before the edit as `scene` shows the edited one now: its camera, lights and
/// labels, the original mesh.
pub fn before_scene(scene: &Scene, edit: &EditSnapshot) -> Scene {
    let mut before = scene.clone();
    before.mesh = std::sync::Arc::clone(&edit.original.mesh);
    before
}
