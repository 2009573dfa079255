//! The GPU renderer behind the renderer interface of `visage-render`
//! ([`FrameRenderer`]), so the front ends draw and compare on it as on the CPU core.

use image::RgbImage;
use visage_render::backend::{
    CompareRequest, DrawnPicture, FrameErrors, FrameRenderer, FrameTimings, ModeComparison,
    RenderError,
};
use visage_render::picture::{EditInputs, Picture};
use visage_render::{Frame, Scene, Shading};

use crate::{GpuError, GpuRenderer, GpuViewFrame};

/// A [`GpuRenderer`] with the last frame it read back.
pub struct GpuFrameRenderer {
    renderer: GpuRenderer,
    frame: Frame,
}

impl GpuFrameRenderer {
    /// Draws through `renderer`.
    pub fn new(renderer: GpuRenderer) -> GpuFrameRenderer {
        GpuFrameRenderer {
            renderer,
            frame: Frame::new(0, 0, glam::Vec3::ZERO),
        }
    }

    /// The renderer, for what only the GPU has (its device, plans).
    pub fn renderer(&self) -> &GpuRenderer {
        &self.renderer
    }

    /// The renderer, for what only the GPU does (its views, plans, uploads).
    pub fn renderer_mut(&mut self) -> &mut GpuRenderer {
        &mut self.renderer
    }

    /// [`FrameRenderer::draw_picture`] without waiting for its figures
    /// ([`GpuRenderer::submit_view`]): `None` when they are in flight, for
    /// [`poll_picture`](Self::poll_picture); the figures where the frame had to wait.
    pub fn submit_picture(
        &mut self,
        scene: &Scene,
        (width, height): (u32, u32),
        shading: &Shading,
        picture: Picture,
        edit: Option<EditInputs>,
    ) -> Result<Option<DrawnPicture>, RenderError> {
        self.renderer
            .submit_view(scene, width, height, shading, picture, edit)
            .map(|drawn| drawn.map(drawn_picture))
            .map_err(|e| self.failed(e))
    }

    /// The figures of the latest submitted picture that have arrived, without waiting.
    pub fn poll_picture(&mut self) -> Option<Result<DrawnPicture, RenderError>> {
        let polled = self.renderer.poll_view()?;
        Some(polled.map(drawn_picture).map_err(|e| self.failed(e)))
    }

    /// The texture of the last [`draw_picture`](FrameRenderer::draw_picture), as a UI
    /// samples it (sRGB codes in `Rgba8Unorm`), so a picture reaches the screen without
    /// a trip through the host.
    pub fn texture(&self) -> Option<&wgpu::TextureView> {
        self.renderer.picture()
    }

    fn failed(&self, error: GpuError) -> RenderError {
        RenderError {
            renderer: self.describe(),
            message: error.to_string(),
        }
    }
}

impl FrameRenderer for GpuFrameRenderer {
    fn describe(&self) -> String {
        self.renderer.gpu().describe()
    }

    fn draws(&self, shading: &Shading) -> bool {
        GpuRenderer::draws(shading)
    }

    fn draw(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
    ) -> Result<FrameTimings, RenderError> {
        let drawn = self
            .renderer
            .render(scene, width, height, shading)
            .map_err(|e| self.failed(e))?;
        self.frame = drawn.frame;
        Ok(FrameTimings {
            frame_ms: drawn.frame_ms,
            raster_ms: drawn.raster_ms,
            shade_ms: drawn.shade_ms,
            plan_ms: drawn.plan_ms,
            reference_ms: None,
            shade_cpu_ms: None,
            metrics_ms: None,
            covered_px: self.frame.covered_px(),
            compose_ms: None,
            gpu_span_ms: drawn.span_ms,
            shade_pixel_slots: drawn.shade_pixel_slots,
            sync: Some(drawn.sync),
        })
    }

    fn frame(&self) -> &Frame {
        &self.frame
    }

    /// Both drawn from one G-buffer and measured on the GPU; only the figures (and
    /// what `request` asks for) are read back.
    fn compare(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        request: CompareRequest,
    ) -> Result<ModeComparison, RenderError> {
        let compared = self
            .renderer
            .compare(
                scene,
                width,
                height,
                shading,
                request.heatmap,
                request.frame,
            )
            .map_err(|e| self.failed(e))?;
        let m = compared.measured;
        Ok(ModeComparison {
            timings: FrameTimings {
                frame_ms: m.frame_ms,
                raster_ms: m.raster_ms,
                shade_ms: m.shade_ms,
                plan_ms: m.plan_ms,
                reference_ms: m.reference_ms,
                shade_cpu_ms: None,
                metrics_ms: m.metrics_ms,
                covered_px: m.metrics.overall.pixels,
                compose_ms: m.compose_ms,
                gpu_span_ms: m.span_ms,
                shade_pixel_slots: None,
                sync: Some(m.sync),
            },
            errors: FrameErrors {
                overall: m.metrics.overall,
                regions: m.metrics.regions,
                heatmap: compared.heatmap,
            },
            frame: compared.frame,
            reference_timings: None,
        })
    }

    /// The picture composed on the GPU from one G-buffer and measured there; only the
    /// figures are read back (the picture stays a texture until it is read).
    fn draw_picture(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        picture: Picture,
        edit: Option<EditInputs>,
    ) -> Result<DrawnPicture, RenderError> {
        let drawn = self
            .renderer
            .render_view(scene, width, height, shading, picture, edit)
            .map_err(|e| self.failed(e))?;
        Ok(drawn_picture(drawn))
    }

    fn read_picture(&self) -> Result<RgbImage, RenderError> {
        self.renderer.read_picture().map_err(|e| self.failed(e))
    }
}

/// A viewport frame's figures as the renderer interface gives them.
fn drawn_picture(drawn: GpuViewFrame) -> DrawnPicture {
    DrawnPicture {
        timings: FrameTimings {
            frame_ms: drawn.frame_ms,
            raster_ms: drawn.raster_ms,
            shade_ms: drawn.shade_ms,
            plan_ms: drawn.plan_ms,
            reference_ms: drawn.reference_ms,
            shade_cpu_ms: None,
            metrics_ms: drawn.metrics_ms,
            covered_px: drawn.metrics.overall.pixels,
            compose_ms: drawn.compose_ms,
            gpu_span_ms: drawn.span_ms,
            shade_pixel_slots: None,
            sync: Some(drawn.sync),
        },
        errors: FrameErrors {
            overall: drawn.metrics.overall,
            regions: drawn.metrics.regions,
            heatmap: None,
        },
        reference_timings: None,
    }
}
