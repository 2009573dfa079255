//! Rendering off the UI thread: the viewport sends what it wants drawn, a worker thread
//! draws the view's picture with the CPU core through the renderer interface (the mode,
//! exact Phong, whatever the view needs), measures it and sends the set back. The newest
//! request wins; exports are never skipped. A screenshot of a view is drawn by the
//! renderer that shows it, through the same interface ([`view_picture`]).

use std::path::PathBuf;
use std::sync::Arc;

use image::RgbImage;
use visage_face::anthropometry::Asymmetry;
use visage_face::regions::Region;
use visage_face::sculpt::EditSnapshot;
use visage_render::backend::{CpuRenderer, DrawnPicture, FrameRenderer};
use visage_render::frame_metrics::error_histogram;
use visage_render::heatmap::{
    DISPLACEMENT_LEGEND_PX, HeatmapScale, LEGEND_PX, displacement_scale_mm,
    draw_displacement_legend, draw_legend, scale_max,
};
use visage_render::picture::{EditInputs, Picture, signed_map_picture};
use visage_render::shading::OpCounts;
use visage_render::{Frame, Renderer, Scene, Shading, ShadingMode};
use visage_report::{REPORT_PICTURE_PX, ReportSource, report_pdf};

use super::scan_worker::ScanResult;
use super::view::{Metrics, ViewKind};
use super::worker::{Answer, Job, JobToken, Queued};

/// What to render.
pub struct RenderRequest {
    /// Increases with every request; replies carry it back.
    pub seq: u64,
    /// The edited face as shown.
    pub scene: Scene,
    /// The edit, when the view shows before/after or displacement or the face is
    /// edited.
    pub edit: Option<EditSnapshot>,
    /// The face is edited: the metrics carry the edit's volume change.
    pub edited: bool,
    /// Shading of the selected mode.
    pub shading: Shading,
    /// Pixel size.
    pub width: u32,
    /// Pixel size.
    pub height: u32,
    /// The view, for exports and to know what else to render.
    pub view: ViewKind,
    /// Split position of split views, 0–1.
    pub split: f32,
    /// Regions the region view leaves untinted, by id.
    pub hidden: [bool; 8],
    /// Save a picture instead of replying with the set.
    pub export: Option<Export>,
    /// The renderers of an older set, to reuse their buffers.
    pub recycled: CpuRenderer,
    /// A reduced-resolution frame while the camera moves.
    pub preview: bool,
    /// The signed per-vertex field the asymmetry or distance-to-scan view maps (`None`
    /// while it is being measured, and in other views).
    pub signed_map: Option<SignedMap>,
}

/// A signed per-vertex field in mm and the range its map is drawn on.
#[derive(Clone, Debug)]
pub struct SignedMap {
    /// The field.
    pub field: SignedField,
    /// The map's range, ± mm.
    pub range_mm: f32,
}

/// Where a mapped field comes from.
#[derive(Clone, Debug)]
pub enum SignedField {
    /// The edited face's asymmetry.
    Asymmetry(Arc<Asymmetry>),
    /// The face's distance to a registered scan.
    Scan(Arc<ScanResult>),
}

impl SignedField {
    /// Its values per vertex, mm (NaN: not measured).
    pub fn values_mm(&self) -> &[f32] {
        match self {
            SignedField::Asymmetry(a) => &a.signed_mm,
            SignedField::Scan(s) => &s.comparison.signed_mm,
        }
    }
}

/// A picture to save as PNG.
#[derive(Clone, Debug)]
pub struct Export {
    /// Where.
    pub path: PathBuf,
    /// What.
    pub kind: ExportKind,
    /// Burn the timing overlay and the simulation label in.
    pub overlays: bool,
}

/// What an export saves.
#[derive(Clone, Debug)]
pub enum ExportKind {
    /// The view, as the viewport shows it, at the request's size.
    View,
    /// Original, edited and displacement heatmap side by side, this many pixels each.
    BeforeAfter(u32),
    /// The clinical PDF report of this face and edit.
    Pdf(Box<ReportSource>),
}

/// Everything rendered for one request.
pub struct RenderSet {
    /// The request's number.
    pub seq: u64,
    /// The scene as rendered (inspection replays its rows).
    pub scene: Scene,
    /// The mode's shading as rendered.
    pub shading: Shading,
    /// The frames drawn for the view: the mode, exact Phong, what the view needs.
    pub frames: CpuRenderer,
    /// The picture as drawn and measured.
    pub drawn: DrawnPicture,
    /// The asymmetry or distance-to-scan map with its legend.
    pub signed_map: Option<RgbImage>,
    /// The mode against Phong.
    pub metrics: Metrics,
    /// Rendered at reduced resolution while the camera moved.
    pub preview: bool,
    /// Wall time of rendering the whole set, ms.
    pub render_ms: f64,
}

impl RenderSet {
    /// The renderer of the selected mode.
    pub fn mode(&self) -> &Renderer {
        &self.frames.mode
    }

    /// Exact Phong of the same view.
    pub fn reference(&self) -> &Frame {
        self.frames.reference_frame()
    }

    /// The raster both Phong and the mode were shaded from.
    pub fn raster(&self) -> &visage_render::raster::Raster {
        self.frames.frame_raster()
    }

    /// The frames' pixel size.
    pub fn size(&self) -> [u32; 2] {
        [self.frames.mode.frame.width, self.frames.mode.frame.height]
    }
}

/// A reply of the worker.
pub enum Reply {
    /// A rendered set for the viewport.
    Rendered(Box<RenderSet>),
    /// Export request `seq` finished: the file, or what went wrong.
    Exported {
        /// The request's number.
        seq: u64,
        /// The file written, or why not.
        result: Result<PathBuf, String>,
    },
    /// Rendering request `seq` failed (a bug in the renderer): what it said.
    Failed {
        /// The request's number.
        seq: u64,
        /// The panic's message.
        message: String,
    },
}

impl Job for RenderRequest {
    const THREAD: &'static str = "visage-render";
    type Tag = u64;
    type Output = Reply;

    fn tag(&self) -> u64 {
        self.seq
    }

    fn run(self, _: &JobToken) -> Reply {
        match self.export.clone() {
            Some(e) => Reply::Exported {
                seq: self.seq,
                result: export(self, e),
            },
            None => {
                let seq = self.seq;
                match render_set(self) {
                    Ok(set) => Reply::Rendered(Box::new(set)),
                    Err(message) => Reply::Failed { seq, message },
                }
            }
        }
    }

    /// Exports all run, in order; of the viewport's requests only the newest.
    fn coalesce(queued: Vec<Queued<Self>>) -> Vec<Queued<Self>> {
        let (mut exports, mut view) = (Vec::new(), None);
        for request in queued {
            if request.export.is_some() {
                exports.push(request);
            } else {
                view = Some(request);
            }
        }
        exports.extend(view);
        exports
    }
}

/// The reply an answer of the render worker (or the GPU's screenshot worker) gives:
/// `Failed` when the request panicked, a bug in the renderer that the app lives through
/// (the viewport keeps its last picture and says what went wrong).
pub fn reply<J: Job<Tag = u64, Output = Reply>>(answer: Answer<J>) -> Reply {
    answer.outcome.unwrap_or_else(|message| Reply::Failed {
        seq: answer.tag,
        message,
    })
}

/// Renders `request`'s export and saves it.
pub fn export(mut request: RenderRequest, export: Export) -> Result<PathBuf, String> {
    let Export {
        path,
        kind,
        overlays,
    } = export;
    let img = match (kind, &request.edit) {
        (ExportKind::Pdf(source), _) => return save_pdf(&source, path),
        (ExportKind::BeforeAfter(size), Some(edit)) => {
            visage_face::sculpt::before_after(edit, size)
        }
        (ExportKind::BeforeAfter(_), None) => return Err("there is no edit to compare".into()),
        (ExportKind::View, _) => {
            let mut renderer = std::mem::take(&mut request.recycled);
            view_picture(&mut renderer, &request, overlays)?
        }
    };
    save_png(&img, path)
}

/// The picture of the view `shot` asks for, drawn by `renderer` (the CPU core, or the
/// GPU that shows the view) as the viewport shows it, with the view's legend along its
/// bottom and, when asked, the overlay burnt in: what a screenshot of the view saves.
pub fn view_picture(
    renderer: &mut dyn FrameRenderer,
    shot: &RenderRequest,
    overlays: bool,
) -> Result<RgbImage, String> {
    let (w, h) = (shot.width, shot.height);
    let picture = picture_of(shot.view, shot.split, shot.hidden, shot.edit.as_ref());
    let drawn = renderer
        .draw_picture(
            &shot.scene,
            w,
            h,
            &shot.shading,
            picture,
            shot.edit.as_ref().map(edit_inputs),
        )
        .map_err(|e| e.to_string())?;
    let mut img = match &shot.signed_map {
        Some(map) if shot.view.is_signed_map() => signed_map(&shot.scene, map, w, h),
        _ => renderer.read_picture().map_err(|e| e.to_string())?,
    };
    let max_err_lsb = drawn.errors.overall.max_err_lsb as f32;
    match (shot.view, &shot.edit) {
        (ViewKind::Heatmap, _) if h > 2 * LEGEND_PX => {
            let max = scale_max(HeatmapScale::VIEWPORT, max_err_lsb);
            draw_legend(&mut img, h - LEGEND_PX, max, true);
        }
        (ViewKind::Displacement, Some(e)) if h > 2 * DISPLACEMENT_LEGEND_PX => {
            let scale = displacement_scale_mm(&e.measurements.signed_mm);
            draw_displacement_legend(&mut img, h - DISPLACEMENT_LEGEND_PX, scale);
        }
        _ => {}
    }
    if overlays {
        let counts = renderer.counts();
        let lines = picture_lines(&renderer.describe(), [w, h], &shot.shading, &drawn, counts);
        burn_in(&mut img, &lines);
    }
    Ok(img)
}

/// The picture of an app view for the renderer interface (the signed maps, which only
/// the CPU core draws, over the mode's frame).
pub fn picture_of(
    view: ViewKind,
    split: f32,
    hidden: [bool; 8],
    edit: Option<&EditSnapshot>,
) -> Picture {
    match view {
        ViewKind::Image | ViewKind::Asymmetry | ViewKind::DistanceToScan => Picture::Image,
        ViewKind::Heatmap => Picture::Heatmap,
        ViewKind::Split => Picture::Split { at: split },
        ViewKind::Regions => Picture::Regions { hidden },
        ViewKind::BeforeAfter => Picture::BeforeAfter { at: split },
        ViewKind::Displacement => Picture::Displacement {
            scale_mm: edit.map_or(0.1, |e| displacement_scale_mm(&e.measurements.signed_mm)),
        },
    }
}

/// What the before | after and displacement pictures take of an edit snapshot (whose
/// scene before is seen with the camera of now: `Viewport::edit_snapshot`).
pub fn edit_inputs(edit: &EditSnapshot) -> EditInputs<'_> {
    EditInputs {
        before: &edit.original,
        signed_mm: &edit.measurements.signed_mm,
    }
}

/// The asymmetry or distance-to-scan map of `scene` with its legend.
fn signed_map(scene: &Scene, map: &SignedMap, w: u32, h: u32) -> RgbImage {
    let mut img = signed_map_picture(scene, map.field.values_mm(), map.range_mm, w, h);
    if h > 2 * DISPLACEMENT_LEGEND_PX {
        draw_displacement_legend(&mut img, h - DISPLACEMENT_LEGEND_PX, map.range_mm);
    }
    img
}

/// Makes the PDF report of `source` and writes it to `path`.
fn save_pdf(source: &ReportSource, path: PathBuf) -> Result<PathBuf, String> {
    let pdf = report_pdf(source, REPORT_PICTURE_PX).map_err(|e| e.to_string())?;
    std::fs::write(&path, pdf).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

/// Writes `img` to `path` as PNG.
pub fn save_png(img: &RgbImage, path: PathBuf) -> Result<PathBuf, String> {
    img.save_with_format(&path, image::ImageFormat::Png)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

/// Renders a request (on the calling thread).
pub fn render_set(request: RenderRequest) -> Result<RenderSet, String> {
    let started = std::time::Instant::now();
    let RenderRequest {
        seq,
        scene,
        edit,
        shading,
        width: w,
        height: h,
        view,
        split,
        hidden,
        edited,
        recycled: mut frames,
        preview,
        signed_map: map,
        ..
    } = request;
    let picture = picture_of(view, split, hidden, edit.as_ref());
    let inputs = edit.as_ref().map(edit_inputs);
    let drawn = frames
        .draw_picture(&scene, w, h, &shading, picture, inputs)
        .map_err(|e| e.to_string())?;
    let signed_map = map
        .filter(|_| view.is_signed_map())
        .map(|m| signed_map(&scene, &m, w, h));
    let metrics = measure(&frames, &drawn, &shading, edit.as_ref().filter(|_| edited));
    Ok(RenderSet {
        render_ms: started.elapsed().as_secs_f64() * 1e3,
        seq,
        scene,
        shading,
        frames,
        drawn,
        signed_map,
        metrics,
        preview,
    })
}

fn measure(
    frames: &CpuRenderer,
    drawn: &DrawnPicture,
    shading: &Shading,
    edit: Option<&EditSnapshot>,
) -> Metrics {
    let stats = drawn.errors.overall;
    let regions = drawn
        .errors
        .regions
        .iter()
        .filter_map(|&(id, s)| Region::from_id(id).map(|r| (r, s.nmse)))
        .collect();
    let mode = &frames.mode;
    let covered = mode.covered_px.max(1) as f64;
    let histogram_max_lsb = stats.max_err_lsb.ceil().max(1.0);
    Metrics {
        nmse: stats.nmse,
        psnr_db: stats.psnr_db,
        max_err_lsb: stats.max_err_lsb,
        over_1lsb_frac: stats.over_1lsb_frac,
        regions,
        frame_ms: drawn.timings.frame_ms,
        shade_ms: mode.shade_cpu_ms,
        phong_shade_ms: drawn
            .reference_timings
            .and_then(|t| t.shade_cpu_ms)
            .unwrap_or(mode.shade_cpu_ms),
        shade_ns_per_px: mode.shade_ns_per_px(),
        exact_per_px: mode.counts.exact_evals as f64 / covered,
        cycles_per_px: (shading.mode() == ShadingMode::Datapath)
            .then(|| mode.counts.datapath_cycles as f64 / covered),
        edit: edit.map(|e| {
            (
                e.measurements.volume_change_ml,
                e.measurements.max_displacement_mm,
            )
        }),
        histogram: error_histogram(&mode.frame, frames.reference_frame(), 32, histogram_max_lsb),
        histogram_max_lsb,
    }
}

/// The timing overlay's lines for a rendered set (the CPU core's figures).
pub fn overlay_lines(set: &RenderSet) -> Vec<String> {
    let counts = Some(&set.frames.mode.counts);
    let mut lines = picture_lines("CPU core", set.size(), &set.shading, &set.drawn, counts);
    if set.preview {
        lines.push("preview at ½ resolution while the camera moves".into());
    }
    lines
}

/// The overlay's lines for a picture `drawn` by `renderer` at `size`: the CPU core's
/// figures where it drew it (it times its shading on its clocks and counts its
/// operations), the GPU's passes and its own measurement otherwise.
pub fn picture_lines(
    renderer: &str,
    size: [u32; 2],
    shading: &Shading,
    drawn: &DrawnPicture,
    counts: Option<&OpCounts>,
) -> Vec<String> {
    let t = &drawn.timings;
    let m = &drawn.errors.overall;
    let (Some(shade_ms), Some(counts)) = (t.shade_cpu_ms, counts) else {
        let mut lines = vec![format!(
            "GPU · {renderer} · {}×{} · {}",
            size[0],
            size[1],
            shading.mode()
        )];
        // The passes and the frame on lines of their own: together they outrun a
        // narrow viewport.
        if let (Some(r), Some(s), Some(reduce)) = (t.raster_ms, t.shade_ms, t.metrics_ms) {
            let part = |name: &str, ms: Option<f64>| {
                ms.map_or(String::new(), |ms| format!(" · {name} {ms:.2}"))
            };
            lines.push(format!(
                "GPU raster {r:.2}{} · shade {s:.2}{} · metrics {reduce:.2}{} ms (timestamps)",
                part("plan", t.plan_ms),
                part("reference", t.reference_ms),
                part("compose", t.compose_ms),
            ));
            // A viewport frame's figures arrive a UI frame later: their age says when
            // they were read, not how long the GPU took (its span says that).
            let span = t
                .gpu_span_ms
                .map_or(String::new(), |ms| format!("GPU span {ms:.1} ms · "));
            lines.push(match t.sync {
                Some(sync) if sync.waits == 0 => format!(
                    "{span}not waited for: figures read {:.1} ms after submit",
                    t.frame_ms
                ),
                _ => format!("{span}frame {:.1} ms", t.frame_ms),
            });
        } else {
            lines.push(format!(
                "GPU frame {:.1} ms (submit to done, no timestamps)",
                t.frame_ms
            ));
        }
        lines.push(format!(
            "NMSE {:.2e} · max {:.1} LSB · PSNR {:.1} dB (GPU)",
            m.nmse, m.max_err_lsb, m.psnr_db
        ));
        return lines;
    };
    let covered = t.covered_px.max(1) as f64;
    let phong_ms = drawn
        .reference_timings
        .and_then(|r| r.shade_cpu_ms)
        .unwrap_or(shade_ms);
    let mut lines = vec![
        format!("{} · frame {:.1} ms", shading.mode(), t.frame_ms),
        format!(
            "shade {shade_ms:.1} ms · phong {phong_ms:.1} ms · {:.2} ns/px",
            t.shade_ns_per_px().unwrap_or_default()
        ),
        format!(
            "speedup {:.2}× · exact evals {:.3}/px",
            phong_ms / shade_ms.max(1e-9),
            counts.exact_evals as f64 / covered
        ),
        format!("NMSE {:.2e} · max {:.1} LSB", m.nmse, m.max_err_lsb),
    ];
    if shading.mode() == ShadingMode::Datapath {
        let cycles = counts.datapath_cycles as f64 / covered;
        lines.push(format!("datapath {cycles:.1} cycles/px"));
    }
    lines
}

/// Writes the overlay lines top left and the simulation label top right, scaled to
/// the picture.
pub(super) fn burn_in(img: &mut RgbImage, lines: &[String]) {
    use visage_render::bitmap_font::draw_text_scaled;
    let scale = (img.height() / 400).max(1);
    let ink = image::Rgb([230, 230, 230]);
    for (k, line) in lines.iter().enumerate() {
        draw_text_scaled(
            img,
            line,
            8 * scale,
            (8 + 10 * k as u32) * scale,
            scale,
            ink,
        );
    }
    let label = SIMULATION_LABEL;
    let width = 6 * scale * label.chars().count() as u32;
    let x = img.width().saturating_sub(width + 8 * scale);
    draw_text_scaled(img, label, x, 8 * scale, scale, image::Rgb([255, 210, 120]));
}

/// The label every picture of an edited face carries.
pub const SIMULATION_LABEL: &str = "Simulation — not a prediction of the surgical result";

/// The picture of `view` from a rendered set, without a legend (the viewport draws
/// it). (`hidden`: regions the region view leaves untinted.)
pub fn compose(set: &RenderSet, view: ViewKind, split_at: f32, hidden: [bool; 8]) -> RgbImage {
    match &set.signed_map {
        Some(map) if view.is_signed_map() => map.clone(),
        // The face as it is until its field is measured.
        _ => set.frames.compose(picture_of(view, split_at, hidden, None)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(seq: u64, export: Option<Export>) -> RenderRequest {
        let mesh = std::sync::Arc::new(visage_mesh::default_face::default_face());
        RenderRequest {
            seq,
            scene: Scene::new(mesh),
            edit: None,
            edited: false,
            shading: Shading::new(ShadingMode::Cubic),
            width: 48,
            height: 40,
            view: ViewKind::Image,
            split: 0.5,
            hidden: [false; 8],
            export,
            recycled: CpuRenderer::default(),
            preview: false,
            signed_map: None,
        }
    }

    #[test]
    fn a_mode_is_shaded_from_phongs_raster_as_a_fused_render_draws_it() {
        // Recycled renderers that last drew another view of another size.
        let mut old = request(0, None);
        old.scene.camera.set_view(visage_render::View::Left);
        old.width = 64;
        let recycled = render_set(old).expect("a set").frames;
        let mut r = request(1, None);
        r.recycled = recycled;
        let scene = r.scene.clone();
        let set = render_set(r).expect("a set");
        let fused = visage_render::render(&scene, 48, 40, ShadingMode::Cubic);
        assert_eq!(set.mode().frame, fused.frame);
        let phong = visage_render::render(&scene, 48, 40, ShadingMode::Phong);
        assert_eq!(*set.reference(), phong.frame);
        // The raster the two were shaded from is the view's (a reused G-buffer keeps
        // stale values where nothing is drawn, which nothing reads).
        let (g, fresh) = (&set.raster().gbuffer, &phong.raster.gbuffer);
        assert_eq!((&g.depth, &g.triangle), (&fresh.depth, &fresh.triangle));
        assert_eq!(g.covered_px(), fresh.covered_px());
        assert!(set.metrics.frame_ms >= set.mode().frame_ms);
        assert!(set.render_ms >= set.metrics.frame_ms);
    }

    #[test]
    fn the_worker_answers_every_export_and_the_newest_view_request() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut worker = crate::app::worker::Worker::default();
        let png = |name: &str| Export {
            path: dir.path().join(name),
            kind: ExportKind::View,
            overlays: true,
        };
        for r in [
            request(1, None),
            request(2, Some(png("a.png"))),
            request(3, None),
            request(4, Some(png("b.png"))),
            request(5, None),
        ] {
            worker.submit(r);
        }
        let (mut exported, mut rendered) = (Vec::new(), Vec::new());
        let start = std::time::Instant::now();
        while !(exported.len() == 2 && rendered.last() == Some(&5)) {
            assert!(start.elapsed().as_secs() < 60, "{exported:?} {rendered:?}");
            match worker.try_recv().ok().flatten().map(reply) {
                Some(Reply::Exported { seq, result }) => {
                    assert!(result.is_ok(), "{result:?}");
                    exported.push(seq);
                }
                Some(Reply::Rendered(set)) => {
                    assert_eq!(set.size(), [48, 40]);
                    rendered.push(set.seq);
                }
                Some(Reply::Failed { message, .. }) => panic!("{message}"),
                None => std::thread::sleep(std::time::Duration::from_millis(2)),
            }
        }
        assert_eq!(exported, [2, 4], "exports run in order");
        assert!(rendered.windows(2).all(|w| w[0] < w[1]), "{rendered:?}");
        let img = image::open(dir.path().join("b.png")).expect("a PNG");
        assert_eq!((img.width(), img.height()), (48, 40));
    }

    #[test]
    fn a_panicking_request_is_answered_as_failed_with_its_number_and_message() {
        let panicked = Answer::<RenderRequest> {
            tag: 7,
            outcome: Err("index out of bounds: the len is 3".into()),
        };
        match reply(panicked) {
            Reply::Failed { seq, message } => {
                assert_eq!(seq, 7);
                assert!(message.contains("index out of bounds"), "{message}");
            }
            _ => panic!("expected a failure"),
        }
        let fine = Answer::<RenderRequest> {
            tag: 9,
            outcome: Ok(Reply::Exported {
                seq: 9,
                result: Ok(PathBuf::from("x.png")),
            }),
        };
        assert!(matches!(reply(fine), Reply::Exported { seq: 9, .. }));
    }
}
