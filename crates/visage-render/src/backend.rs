//! The renderer interface every front end draws through, whichever renderer draws: the
//! CPU core ([`CpuRenderer`]) or a GPU (`visage-gpu` implements it). One timings type,
//! and the "mode against its reference" service ([`FrameRenderer::compare`]): the
//! mode's frame, exact Phong of the same view, the errors overall and per region, and
//! the heatmap.

use image::RgbImage;

use crate::frame::Frame;
use crate::frame_metrics::{ErrorStats, error_stats, error_stats_by_region};
use crate::heatmap::{HeatmapScale, heatmap};
use crate::raster::Raster;
use crate::render::Renderer;
use crate::scene::Scene;
use crate::shading::{OpCounts, Shading, ShadingMode};

/// What a renderer could not do (the CPU core never fails; a GPU can lose its device).
#[derive(Debug, thiserror::Error)]
#[error("{renderer}: {message}")]
pub struct RenderError {
    /// Who failed, as [`FrameRenderer::describe`] names it.
    pub renderer: String,
    /// What went wrong.
    pub message: String,
}

/// The time one frame took, as the renderer measured it. Wall time always; the parts
/// where the renderer times them (the CPU by its clocks, a GPU by timestamp queries).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameTimings {
    /// Wall time of the whole frame, ms (a GPU's: recording to the results read back).
    pub frame_ms: f64,
    /// Rasterisation (the G-buffer), ms.
    pub raster_ms: Option<f64>,
    /// The mode's shading, ms of wall time.
    pub shade_ms: Option<f64>,
    /// The shading's CPU time summed over threads, ms (the CPU core only).
    pub shade_cpu_ms: Option<f64>,
    /// The error reductions and the heatmap of a comparison, ms (a GPU only: the CPU
    /// core's metrics are not part of its frame).
    pub metrics_ms: Option<f64>,
    /// Pixels the frame covers.
    pub covered_px: usize,
}

impl FrameTimings {
    /// Shading CPU time per covered pixel, ns (the cost on one core), where known.
    pub fn shade_ns_per_px(&self) -> Option<f64> {
        self.shade_cpu_ms
            .map(|ms| ms * 1e6 / self.covered_px.max(1) as f64)
    }
}

/// What a comparison should hand back beside its figures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CompareRequest {
    /// The error heatmap (with its legend) on this scale.
    pub heatmap: Option<HeatmapScale>,
    /// The mode's frame itself.
    pub frame: bool,
}

/// A frame's errors against its reference: what `render`, `compare`, `bench`,
/// `screenshot` and the viewport report.
#[derive(Clone, Debug)]
pub struct FrameErrors {
    /// Errors over every covered pixel.
    pub overall: ErrorStats,
    /// Errors per region label that has pixels (as `error_stats_by_region` lists them).
    pub regions: Vec<(u8, ErrorStats)>,
    /// The heatmap with its legend, where asked for.
    pub heatmap: Option<RgbImage>,
}

/// The errors of `test` against `reference` (two frames of one view), per region by
/// the reference's G-buffer labels `regions`, with the heatmap on `scale` if given:
/// the one place a CPU frame is measured against its reference.
pub fn frame_errors(
    test: &Frame,
    reference: &Frame,
    regions: &[u8],
    scale: Option<HeatmapScale>,
) -> FrameErrors {
    FrameErrors {
        overall: error_stats(test, reference),
        regions: error_stats_by_region(test, reference, regions),
        heatmap: scale.map(|scale| heatmap(test, reference, scale)),
    }
}

/// A mode against its reference, exact Phong of the same view.
#[derive(Clone, Debug)]
pub struct ModeComparison {
    /// The mode's errors.
    pub errors: FrameErrors,
    /// The mode's frame, where asked for.
    pub frame: Option<Frame>,
    /// The mode's frame timings.
    pub timings: FrameTimings,
    /// The reference's, where the renderer drew it as a frame of its own.
    pub reference_timings: Option<FrameTimings>,
}

/// A renderer of frames: the CPU core or a GPU, behind one interface.
pub trait FrameRenderer: Send {
    /// Who draws, for reports and notes: "CPU core (2 threads)" or the GPU's adapter.
    fn describe(&self) -> String;

    /// True for the CPU core: the renderer whose frames keep a raster in memory (and
    /// carry operation counts).
    fn is_cpu(&self) -> bool {
        self.raster().is_some()
    }

    /// Whether this renderer draws `shading`'s mode (a GPU does not draw every mode).
    fn draws(&self, shading: &Shading) -> bool;

    /// Draws `scene` at `width × height` in `shading`'s mode; the frame is
    /// [`frame`](Self::frame) until the next call.
    fn draw(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
    ) -> Result<FrameTimings, RenderError>;

    /// The last frame drawn.
    fn frame(&self) -> &Frame;

    /// Draws `scene` in `shading`'s mode and in exact Phong of the same view and
    /// measures the mode against it (the frame metrics, per region, the heatmap).
    fn compare(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        request: CompareRequest,
    ) -> Result<ModeComparison, RenderError>;

    /// The operation counts of the last frame, where the renderer counts them.
    fn counts(&self) -> Option<&OpCounts> {
        None
    }

    /// The raster of the last frame, where the renderer keeps one on the CPU.
    fn raster(&self) -> Option<&Raster> {
        None
    }
}

/// Exact Phong with `shading`'s intensity recording: the reference every mode is
/// measured against.
pub fn reference_shading(shading: &Shading) -> Shading {
    Shading {
        record_intensities: shading.record_intensities,
        ..Shading::new(ShadingMode::Phong)
    }
}

/// The CPU core behind the renderer interface: a renderer for the mode and one for its
/// reference, each keeping its buffers between frames.
#[derive(Clone, Debug, Default)]
pub struct CpuRenderer {
    /// Draws the mode (and [`draw`](FrameRenderer::draw)'s frames).
    pub mode: Renderer,
    /// Draws the reference of a comparison.
    pub reference: Renderer,
}

impl CpuRenderer {
    fn timings(r: &Renderer) -> FrameTimings {
        FrameTimings {
            frame_ms: r.frame_ms,
            raster_ms: Some(r.raster_ms()),
            shade_ms: Some(r.shade_ms()),
            shade_cpu_ms: Some(r.shade_cpu_ms),
            metrics_ms: None,
            covered_px: r.covered_px,
        }
    }
}

impl FrameRenderer for CpuRenderer {
    fn describe(&self) -> String {
        format!("CPU core ({} threads)", rayon::current_num_threads())
    }

    fn draws(&self, _: &Shading) -> bool {
        true
    }

    fn draw(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
    ) -> Result<FrameTimings, RenderError> {
        self.mode.render(scene, width, height, shading);
        Ok(Self::timings(&self.mode))
    }

    fn frame(&self) -> &Frame {
        &self.mode.frame
    }

    /// Both as whole frames (raster and shading each), the reference first, so their
    /// shading times compare like with like.
    fn compare(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        request: CompareRequest,
    ) -> Result<ModeComparison, RenderError> {
        self.reference
            .render(scene, width, height, &reference_shading(shading));
        self.mode.render(scene, width, height, shading);
        let (test, reference) = (&self.mode.frame, &self.reference.frame);
        Ok(ModeComparison {
            errors: frame_errors(
                test,
                reference,
                &self.reference.raster.gbuffer.region,
                request.heatmap,
            ),
            frame: request.frame.then(|| test.clone()),
            timings: Self::timings(&self.mode),
            reference_timings: Some(Self::timings(&self.reference)),
        })
    }

    fn counts(&self) -> Option<&OpCounts> {
        Some(&self.mode.counts)
    }

    fn raster(&self) -> Option<&Raster> {
        Some(&self.mode.raster)
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use visage_mesh::default_face::default_face;

    use super::*;

    #[test]
    fn the_cpu_comparison_measures_the_mode_against_phong_of_the_same_view() {
        let scene = Scene::new(Arc::new(default_face()));
        let mut cpu = CpuRenderer::default();
        assert!(cpu.is_cpu() && cpu.draws(&Shading::new(ShadingMode::Datapath)));
        let request = CompareRequest {
            heatmap: Some(HeatmapScale::default()),
            frame: true,
        };
        let cubic = Shading::new(ShadingMode::Cubic).with_intensities();
        let compared = cpu.compare(&scene, 96, 80, &cubic, request).expect("CPU");
        // The errors are the frame metrics of the two frames, per region too.
        let reference = crate::render(&scene, 96, 80, reference_shading(&cubic));
        let frame = compared.frame.as_ref().expect("asked for");
        assert_eq!(
            compared.errors.overall,
            error_stats(frame, &reference.frame)
        );
        assert!(compared.errors.overall.nmse > 0.0 && compared.errors.overall.nmse < 1e-4);
        assert!(
            compared.errors.overall.nmse_diffuse.is_finite(),
            "intensities recorded"
        );
        assert!(!compared.errors.regions.is_empty());
        let heat = compared.errors.heatmap.as_ref().expect("asked for");
        assert_eq!(heat.dimensions(), (96, 80 + crate::heatmap::LEGEND_PX));
        // Both timed as whole frames, over the same covered pixels.
        let (t, r) = (compared.timings, compared.reference_timings.expect("CPU"));
        assert_eq!(t.covered_px, frame.covered_px());
        assert_eq!(t.covered_px, r.covered_px);
        assert!(t.shade_ns_per_px().is_some_and(|ns| ns > 0.0));
        // Phong against itself has no error; nothing unasked for is handed back.
        let phong = cpu
            .compare(
                &scene,
                96,
                80,
                &Shading::new(ShadingMode::Phong),
                CompareRequest::default(),
            )
            .expect("CPU");
        assert_eq!(phong.errors.overall.nmse, 0.0);
        assert!(phong.frame.is_none() && phong.errors.heatmap.is_none());
    }
}
