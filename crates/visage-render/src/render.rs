//! One frame end to end: rasterise the scene and shade each band of rows while its
//! G-buffer is still in cache, timing both stages.

use std::time::{Duration, Instant};

use crate::frame::Frame;
use crate::raster::{Raster, band_rows};
use crate::scene::Scene;
use crate::shading::{OpCounts, ShadeContext, Shading, shade, shade_band};

/// Renders frames, keeping its buffers between them (fresh memory costs more than
/// rasterising), with the timings and operation counts of the last frame.
#[derive(Clone, Debug)]
pub struct Renderer {
    /// The last shaded image.
    pub frame: Frame,
    /// The G-buffer and triangle setups it was shaded from.
    pub raster: Raster,
    /// Wall time of the last frame, ms.
    pub frame_ms: f64,
    /// CPU time spent shading the last frame, summed over threads, ms.
    pub shade_cpu_ms: f64,
    /// Threads that rendered the last frame.
    pub threads: usize,
    /// Operations the last shading did.
    pub counts: OpCounts,
    /// Covered pixels of the last frame.
    pub covered_px: usize,
}

impl Default for Renderer {
    fn default() -> Self {
        Renderer {
            frame: Frame::new(0, 0, glam::Vec3::ZERO),
            raster: Raster::default(),
            frame_ms: 0.0,
            shade_cpu_ms: 0.0,
            threads: 1,
            counts: OpCounts::default(),
            covered_px: 0,
        }
    }
}

impl Renderer {
    /// Renders `scene` at `width × height` with `mode`, on the current rayon pool.
    pub fn render(&mut self, scene: &Scene, width: u32, height: u32, shading: &Shading) -> &Frame {
        let t0 = Instant::now();
        self.frame.resize(width, height, shading.record_intensities);
        let bands = self.frame.bands_mut(band_rows(width), scene.background);
        let mut context_time = Duration::ZERO;
        let results = self.raster.rasterize_with(
            scene,
            width,
            height,
            bands,
            |world_normals| {
                let t = Instant::now();
                let ctx = ShadeContext::new(scene, shading, world_normals);
                context_time = t.elapsed();
                ctx
            },
            |ctx, done, mut band| {
                band.prepare(&done.rows, scene.background);
                let t = Instant::now();
                let counts = shade_band(ctx, done, &mut band);
                (counts, t.elapsed())
            },
        );
        self.finish(&results, context_time);
        self.frame_ms = t0.elapsed().as_secs_f64() * 1e3;
        &self.frame
    }

    /// Rasterises `scene` at `width × height` without shading it: the raster two
    /// modes then shade from memory alike ([`shade_raster`](Self::shade_raster),
    /// [`reshade`](Self::reshade)). Returns its wall time, ms.
    pub fn rasterize(&mut self, scene: &Scene, width: u32, height: u32) -> f64 {
        let t0 = Instant::now();
        let bands = height.div_ceil(band_rows(width)) as usize;
        self.raster
            .rasterize_with(scene, width, height, vec![(); bands], |_| (), |_, _, _| ());
        self.covered_px = self.raster.gbuffer.covered_px();
        t0.elapsed().as_secs_f64() * 1e3
    }

    /// Shades the stored raster again, e.g. with another mode or light; slower per
    /// pixel than [`render`](Self::render) because the G-buffer comes from memory.
    pub fn reshade(&mut self, scene: &Scene, shading: &Shading) -> &Frame {
        let raster = std::mem::take(&mut self.raster);
        self.shade_raster(&raster, scene, shading);
        self.raster = raster;
        &self.frame
    }

    /// Shades another renderer's raster of `scene` into this renderer's frame, so two
    /// modes of one view share one rasterisation; this renderer's own raster is left
    /// as it was. The timings are the shading's alone (`frame_ms` is its wall time).
    pub fn shade_raster(&mut self, raster: &Raster, scene: &Scene, shading: &Shading) -> &Frame {
        let t0 = Instant::now();
        let (counts, shade_time) = shade(raster, scene, shading, &mut self.frame);
        self.counts = counts;
        self.frame_ms = t0.elapsed().as_secs_f64() * 1e3;
        self.shade_cpu_ms = shade_time.as_secs_f64() * 1e3;
        self.threads = rayon::current_num_threads();
        self.covered_px = raster.gbuffer.covered_px();
        &self.frame
    }

    /// Gathers the bands' counts and shading times (plus the context set-up, e.g.
    /// Gouraud's vertex lighting, which is shading work too).
    fn finish(&mut self, results: &[(OpCounts, Duration)], context_time: Duration) {
        self.threads = rayon::current_num_threads();
        let mut counts = OpCounts::default();
        let mut shade = context_time;
        for (c, d) in results {
            counts.accumulate(c);
            shade += *d;
        }
        self.counts = counts;
        self.shade_cpu_ms = shade.as_secs_f64() * 1e3;
        self.covered_px = self.raster.gbuffer.covered_px();
    }

    /// Shading's share of the last frame's wall time, ms: its CPU time spread over the
    /// threads (exact on one thread).
    pub fn shade_ms(&self) -> f64 {
        (self.shade_cpu_ms / self.threads.max(1) as f64).min(self.frame_ms)
    }

    /// The rest of the last frame's wall time: setup, visibility, G-buffer, background.
    pub fn raster_ms(&self) -> f64 {
        self.frame_ms - self.shade_ms()
    }

    /// Shading CPU time per covered pixel of the last frame, ns (the cost on one core).
    pub fn shade_ns_per_px(&self) -> f64 {
        self.shade_cpu_ms * 1e6 / self.covered_px.max(1) as f64
    }
}

/// Renders one frame with a fresh [`Renderer`].
pub fn render(scene: &Scene, width: u32, height: u32, shading: impl Into<Shading>) -> Renderer {
    let mut renderer = Renderer::default();
    renderer.render(scene, width, height, &shading.into());
    renderer
}
