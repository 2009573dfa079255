//! One frame end to end: rasterise the scene, shade it, and time both stages.

use std::time::Instant;

use crate::frame::Frame;
use crate::raster::Raster;
use crate::scene::Scene;
use crate::shading::{OpCounts, ShadingMode, shade};

/// Renders frames, keeping its buffers between them (fresh memory costs more than
/// rasterising), with the timings and operation counts of the last frame.
#[derive(Clone, Debug)]
pub struct Renderer {
    /// The last shaded image.
    pub frame: Frame,
    /// The G-buffer and triangle setups it was shaded from.
    pub raster: Raster,
    /// Wall time of the last rasterisation (setup, depth, G-buffer), ms.
    pub raster_ms: f64,
    /// Wall time of the last shading, ms.
    pub shade_ms: f64,
    /// Operations the last shading did.
    pub counts: OpCounts,
}

impl Default for Renderer {
    fn default() -> Self {
        Renderer {
            frame: Frame::new(0, 0, glam::Vec3::ZERO),
            raster: Raster::default(),
            raster_ms: 0.0,
            shade_ms: 0.0,
            counts: OpCounts::default(),
        }
    }
}

impl Renderer {
    /// Renders `scene` at `width × height` with `mode`, on the current rayon pool.
    /// `raster_ms` covers setup, visibility, the G-buffer and the background;
    /// `shade_ms` only the shading of covered pixels.
    pub fn render(&mut self, scene: &Scene, width: u32, height: u32, mode: ShadingMode) -> &Frame {
        let t0 = Instant::now();
        self.raster.rasterize(scene, width, height);
        self.frame.prepare(&self.raster.gbuffer, scene.background);
        let t1 = Instant::now();
        self.reshade(scene, mode);
        self.raster_ms = (t1 - t0).as_secs_f64() * 1e3;
        &self.frame
    }

    /// Shades the last raster again, e.g. with another mode or light (the background
    /// and coverage stay those of the last `render`).
    pub fn reshade(&mut self, scene: &Scene, mode: ShadingMode) -> &Frame {
        let t0 = Instant::now();
        self.counts = shade(&self.raster, scene, mode, &mut self.frame);
        self.shade_ms = t0.elapsed().as_secs_f64() * 1e3;
        &self.frame
    }

    /// Shading time of the last frame per covered pixel, ns.
    pub fn shade_ns_per_px(&self) -> f64 {
        self.shade_ms * 1e6 / self.frame.covered_px().max(1) as f64
    }
}

/// Renders one frame with a fresh [`Renderer`].
pub fn render(scene: &Scene, width: u32, height: u32, mode: ShadingMode) -> Renderer {
    let mut renderer = Renderer::default();
    renderer.render(scene, width, height, mode);
    renderer
}
