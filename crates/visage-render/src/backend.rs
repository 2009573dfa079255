//! The renderer interface every front end draws through, whichever renderer draws: the
//! CPU core ([`CpuRenderer`]) or a GPU (`visage-gpu` implements it). One timings type,
//! and the "mode against its reference" service ([`FrameRenderer::compare`]): the
//! mode's frame, exact Phong of the same view, the errors overall and per region, and
//! the heatmap; and the pictures of a view ([`FrameRenderer::draw_picture`]) the app's
//! viewport and its screenshots show.

use image::RgbImage;

use crate::frame::Frame;
use crate::frame_metrics::{ErrorStats, error_stats, error_stats_by_region};
use crate::heatmap::{HeatmapScale, heatmap, heatmap_picture};
use crate::picture::{EditInputs, Picture, signed_map_picture, split, tint_regions};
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
    /// The mode's shading, ms of wall time (a GPU's polynomial mode: its intervals).
    pub shade_ms: Option<f64>,
    /// A polynomial mode's planning (its layout of intervals), ms, where the renderer
    /// times it apart from the shading (a GPU).
    pub plan_ms: Option<f64>,
    /// The reference's shading in a comparison, ms, where the renderer times it within
    /// the mode's frame (a GPU; the CPU core's reference is a frame of its own).
    pub reference_ms: Option<f64>,
    /// The shading's CPU time summed over threads, ms (the CPU core only).
    pub shade_cpu_ms: Option<f64>,
    /// The error reductions and the heatmap of a comparison, ms (a GPU only: the CPU
    /// core's metrics are not part of its frame).
    pub metrics_ms: Option<f64>,
    /// Pixels the frame covers.
    pub covered_px: usize,
    /// The viewport's picture composed from the frames, ms (a GPU only).
    pub compose_ms: Option<f64>,
    /// The GPU's span from its first timed pass's begin to the last's end, ms: against
    /// the sum of the passes, what lies between them.
    pub gpu_span_ms: Option<f64>,
    /// Pixel slots a GPU's shading dispatch walked, where its lanes each take a pixel:
    /// against `covered_px`, the share of its lanes with a pixel to shade.
    pub shade_pixel_slots: Option<u64>,
    /// How a GPU frame synchronised with its device (`None` on the CPU core).
    pub sync: Option<FrameSync>,
}

/// How one GPU frame synchronised with the device: what `visage bench --gpu` reports
/// beside the pass times.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize)]
pub struct FrameSync {
    /// Command buffers submitted.
    pub submits: u32,
    /// Blocking waits for the device.
    pub waits: u32,
    /// Bytes copied back to the host.
    pub readback_bytes: u64,
}

impl FrameSync {
    /// The counts from `before` to `self`.
    pub fn since(self, before: FrameSync) -> FrameSync {
        FrameSync {
            submits: self.submits - before.submits,
            waits: self.waits - before.waits,
            readback_bytes: self.readback_bytes - before.readback_bytes,
        }
    }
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

/// A view's picture drawn and measured ([`FrameRenderer::draw_picture`]): what a
/// viewport reports beside it.
#[derive(Clone, Debug)]
pub struct DrawnPicture {
    /// The mode's errors against exact Phong of the same view (the heatmap, where the
    /// picture is one, is the picture itself).
    pub errors: FrameErrors,
    /// The mode's frame timings.
    pub timings: FrameTimings,
    /// The reference's, where the renderer shaded it as a frame of its own.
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

    /// Draws `picture` of `scene` at `width × height` in `shading`'s mode: the mode's
    /// frame, exact Phong of the same view (which the mode is measured against) and
    /// what the picture needs of `edit` (a picture that needs an edit shows the mode's
    /// frame without one). The picture stays with the renderer: read it with
    /// [`read_picture`](Self::read_picture) (a GPU also keeps it as a texture).
    fn draw_picture(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        picture: Picture,
        edit: Option<EditInputs>,
    ) -> Result<DrawnPicture, RenderError>;

    /// The last picture [`draw_picture`](Self::draw_picture) drew, as sRGB pixels.
    fn read_picture(&self) -> Result<RgbImage, RenderError>;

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

/// The CPU core behind the renderer interface: a renderer for the mode, one for its
/// reference and one for the face before an edit, each keeping its buffers between
/// frames.
#[derive(Clone, Debug, Default)]
pub struct CpuRenderer {
    /// Draws the mode (and [`draw`](FrameRenderer::draw)'s frames).
    pub mode: Renderer,
    /// Draws the reference of a comparison or a picture.
    pub reference: Renderer,
    /// Draws the face before the edit (before | after pictures).
    pub before: Renderer,
    /// What the last picture drew beside the mode's frame.
    drawn: DrawnFrames,
}

/// What [`CpuRenderer::draw_picture`] drew beside the mode's frame.
#[derive(Clone, Debug, Default)]
struct DrawnFrames {
    /// The picture, until a plain frame or comparison is drawn.
    picture: Option<Picture>,
    /// The mode is exact Phong, so its frame is the reference too (else the mode was
    /// shaded from the reference's raster and has none of its own).
    mode_is_reference: bool,
    /// The face before the edit is in `before`.
    before: bool,
    /// The displacement map.
    displacement: Option<RgbImage>,
}

impl CpuRenderer {
    /// The frame the mode was measured against: exact Phong of the same view.
    pub fn reference_frame(&self) -> &Frame {
        if self.drawn.mode_is_reference {
            &self.mode.frame
        } else {
            &self.reference.frame
        }
    }

    /// The raster the last frame was shaded from.
    pub fn frame_raster(&self) -> &Raster {
        if self.drawn.picture.is_some() && !self.drawn.mode_is_reference {
            &self.reference.raster
        } else {
            &self.mode.raster
        }
    }

    /// `picture` composed from the frames the last
    /// [`draw_picture`](FrameRenderer::draw_picture) drew: cheap, so a moved divider or
    /// hidden regions need no new frames. What those frames lack (the face before an
    /// edit, the displacement map) shows as the mode's frame.
    pub fn compose(&self, picture: Picture) -> RgbImage {
        let mode = || self.mode.frame.to_srgb8();
        match picture {
            Picture::Image => mode(),
            Picture::Heatmap => {
                heatmap_picture(
                    &self.mode.frame,
                    self.reference_frame(),
                    HeatmapScale::VIEWPORT,
                )
                .0
            }
            Picture::Split { at } => split(&self.reference_frame().to_srgb8(), &mode(), at),
            Picture::Regions { hidden } => {
                let mut img = mode();
                let region = &self.frame_raster().gbuffer.region;
                tint_regions(&mut img, &self.mode.frame.triangle, region, hidden);
                img
            }
            Picture::BeforeAfter { at } if self.drawn.before => {
                split(&self.before.frame.to_srgb8(), &mode(), at)
            }
            Picture::BeforeAfter { .. } => mode(),
            Picture::Displacement { .. } => self.drawn.displacement.clone().unwrap_or_else(mode),
        }
    }

    fn timings(r: &Renderer) -> FrameTimings {
        FrameTimings {
            frame_ms: r.frame_ms,
            raster_ms: Some(r.raster_ms()),
            shade_ms: Some(r.shade_ms()),
            plan_ms: None,
            reference_ms: None,
            shade_cpu_ms: Some(r.shade_cpu_ms),
            metrics_ms: None,
            covered_px: r.covered_px,
            compose_ms: None,
            gpu_span_ms: None,
            shade_pixel_slots: None,
            sync: None,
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
        self.drawn = DrawnFrames::default();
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
        self.drawn = DrawnFrames::default();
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

    /// The view rasterised once, then the mode (unless it is exact Phong) and exact
    /// Phong both shaded from that raster in memory: one rasterisation serves both and
    /// their shading times compare like with like.
    fn draw_picture(
        &mut self,
        scene: &Scene,
        width: u32,
        height: u32,
        shading: &Shading,
        picture: Picture,
        edit: Option<EditInputs>,
    ) -> Result<DrawnPicture, RenderError> {
        let exact = reference_shading(shading);
        let mode_is_reference = shading.mode() == ShadingMode::Phong;
        let (timings, reference_timings) = if mode_is_reference {
            self.mode.render(scene, width, height, shading);
            let timings = Self::timings(&self.mode);
            (timings, timings)
        } else {
            // One raster, both shaded from memory: like for like, and Phong once.
            let raster_ms = self.reference.rasterize(scene, width, height);
            self.mode
                .shade_raster(&self.reference.raster, scene, shading);
            self.reference.reshade(scene, &exact);
            let shaded = |r: &Renderer| FrameTimings {
                frame_ms: raster_ms + r.frame_ms,
                raster_ms: Some(raster_ms),
                ..Self::timings(r)
            };
            (shaded(&self.mode), shaded(&self.reference))
        };
        let before = match (picture, edit) {
            (Picture::BeforeAfter { .. }, Some(e)) => {
                self.before.render(e.before, width, height, shading);
                true
            }
            _ => false,
        };
        let displacement = match (picture, edit) {
            (Picture::Displacement { scale_mm }, Some(e)) => Some(signed_map_picture(
                scene,
                e.signed_mm,
                scale_mm,
                width,
                height,
            )),
            _ => None,
        };
        self.drawn = DrawnFrames {
            picture: Some(picture),
            mode_is_reference,
            before,
            displacement,
        };
        Ok(DrawnPicture {
            errors: frame_errors(
                &self.mode.frame,
                self.reference_frame(),
                &self.frame_raster().gbuffer.region,
                None,
            ),
            timings,
            reference_timings: Some(reference_timings),
        })
    }

    fn read_picture(&self) -> Result<RgbImage, RenderError> {
        match self.drawn.picture {
            Some(picture) => Ok(self.compose(picture)),
            None => Err(RenderError {
                renderer: self.describe(),
                message: "no picture was drawn".into(),
            }),
        }
    }

    fn counts(&self) -> Option<&OpCounts> {
        Some(&self.mode.counts)
    }

    fn raster(&self) -> Option<&Raster> {
        Some(self.frame_raster())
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

    #[test]
    fn a_cpu_picture_is_the_mode_against_phong_of_one_raster_composed_as_asked() {
        let scene = Scene::new(Arc::new(default_face()));
        let (w, h) = (64, 56);
        let mut cpu = CpuRenderer::default();
        assert!(cpu.read_picture().is_err(), "no picture drawn yet");
        let cubic = Shading::new(ShadingMode::Cubic).with_intensities();
        let drawn = cpu
            .draw_picture(&scene, w, h, &cubic, Picture::Split { at: 0.5 }, None)
            .expect("CPU");
        // The frames are those of two whole renders, and so are the errors.
        let mode = crate::render(&scene, w, h, cubic.clone());
        let phong = crate::render(&scene, w, h, reference_shading(&cubic));
        assert_eq!(cpu.frame(), &mode.frame);
        assert_eq!(cpu.reference_frame(), &phong.frame);
        assert_eq!(drawn.errors.overall, error_stats(&mode.frame, &phong.frame));
        assert!(drawn.errors.overall.nmse > 0.0);
        let (t, r) = (drawn.timings, drawn.reference_timings.expect("CPU"));
        assert_eq!(t.raster_ms, r.raster_ms, "one rasterisation");
        assert!(t.frame_ms >= t.raster_ms.unwrap_or_default());
        // Split: Phong left, the mode right.
        let picture = cpu.read_picture().expect("drawn");
        let (phong_px, mode_px) = (phong.frame.to_srgb8(), mode.frame.to_srgb8());
        for y in 0..h {
            assert_eq!(picture.get_pixel(3, y), phong_px.get_pixel(3, y));
            assert_eq!(picture.get_pixel(w - 3, y), mode_px.get_pixel(w - 3, y));
        }
        // Recomposing needs no new frames; the heatmap is the frame's size, and a
        // picture that needs an edit shows the mode's frame without one.
        let (heat, _) = heatmap_picture(&mode.frame, &phong.frame, HeatmapScale::VIEWPORT);
        assert_eq!(cpu.compose(Picture::Heatmap), heat);
        assert_eq!(cpu.compose(Picture::BeforeAfter { at: 0.5 }), mode_px);
        let regions = cpu.compose(Picture::Regions { hidden: [true; 8] });
        assert_eq!(regions, mode_px, "every region hidden: untinted");
        // Before | after draws the face before; exact Phong is its own reference.
        let mut before = scene.clone();
        before.camera.yaw_deg += 30.0;
        let edit = EditInputs {
            before: &before,
            signed_mm: &[],
        };
        let phong_shading = Shading::new(ShadingMode::Phong);
        let drawn = cpu
            .draw_picture(
                &scene,
                w,
                h,
                &phong_shading,
                Picture::BeforeAfter { at: 1.0 },
                Some(edit),
            )
            .expect("CPU");
        assert_eq!(drawn.errors.overall.nmse, 0.0);
        let turned = crate::render(&before, w, h, ShadingMode::Phong)
            .frame
            .to_srgb8();
        assert_eq!(cpu.read_picture().expect("drawn"), turned);
        // A plain frame forgets the picture.
        cpu.draw(&scene, w, h, &cubic).expect("CPU");
        assert!(cpu.read_picture().is_err());
    }
}
