//! Rendering off the UI thread: the viewport sends what it wants drawn, a worker thread
//! renders exact Phong, the selected mode and whatever the view needs, measures them and
//! sends the set back. The newest request wins; exports are never skipped.

use std::path::PathBuf;
use std::sync::Arc;

use image::RgbImage;
use visage_face::anthropometry::Asymmetry;
use visage_face::regions::Region;
use visage_face::sculpt::{
    DISPLACEMENT_LEGEND_PX, EditSnapshot, displacement_picture, displacement_scale_mm,
    draw_displacement_legend, signed_map_picture,
};
use visage_render::backend::frame_errors;
use visage_render::frame_metrics::error_histogram;
use visage_render::heatmap::{HeatmapScale, heatmap};
use visage_render::{Renderer, Scene, Shading, ShadingMode};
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
    /// Renderers of an older set, to reuse their buffers.
    pub recycled: Vec<Renderer>,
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
    /// Exact Phong.
    pub phong: Renderer,
    /// The selected mode (`None` when it is exact Phong: `phong` serves).
    pub mode: Option<Renderer>,
    /// The original face with the mode's shading (before/after view).
    pub original: Option<Renderer>,
    /// The displacement heatmap (displacement view).
    pub displacement: Option<RgbImage>,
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
        self.mode.as_ref().unwrap_or(&self.phong)
    }

    /// The raster both Phong and the mode were shaded from.
    pub fn raster(&self) -> &visage_render::raster::Raster {
        &self.phong.raster
    }

    /// Its renderers, for reuse.
    pub fn into_renderers(self) -> Vec<Renderer> {
        let mut v = vec![self.phong];
        v.extend(self.mode);
        v.extend(self.original);
        v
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
            None => Reply::Rendered(Box::new(render_set(self))),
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
pub fn export(request: RenderRequest, export: Export) -> Result<PathBuf, String> {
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
            let (view, split, hidden) = (request.view, request.split, request.hidden);
            let set = render_set(request);
            let mut img = compose(&set, view, split, hidden);
            if overlays {
                burn_in(&mut img, &overlay_lines(&set));
            }
            img
        }
    };
    save_png(&img, path)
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
pub fn render_set(request: RenderRequest) -> RenderSet {
    let RenderRequest {
        seq,
        scene,
        edit,
        shading,
        width: w,
        height: h,
        view,
        edited,
        mut recycled,
        preview,
        signed_map,
        ..
    } = request;
    let started = std::time::Instant::now();
    let mut next = || recycled.pop().unwrap_or_default();
    let mut phong = next();
    let exact = Shading::new(ShadingMode::Phong);
    phong.render(&scene, w, h, &exact);
    let mut frame_ms = phong.frame_ms;
    // Exact Phong is shown as it is. Another mode shades Phong's raster (one
    // rasterisation for both), and Phong is shaded again from it too, so the two
    // shading times compare like with like.
    let mode = (shading.mode() != ShadingMode::Phong).then(|| {
        let mut r = next();
        r.shade_raster(&phong.raster, &scene, &shading);
        frame_ms = phong.raster_ms() + r.frame_ms;
        phong.reshade(&scene, &exact);
        r
    });
    let original = match (&edit, view) {
        (Some(e), ViewKind::BeforeAfter) => {
            let mut r = next();
            r.render(&e.original, w, h, &shading);
            Some(r)
        }
        _ => None,
    };
    let displacement = match (&edit, view) {
        (Some(e), ViewKind::Displacement) => {
            let mut map = displacement_picture(e, w, h);
            if h > 2 * DISPLACEMENT_LEGEND_PX {
                let scale = displacement_scale_mm(&e.measurements.signed_mm);
                draw_displacement_legend(&mut map, h - DISPLACEMENT_LEGEND_PX, scale);
            }
            Some(map)
        }
        _ => None,
    };
    let signed_map = signed_map.filter(|_| view.is_signed_map()).map(|m| {
        let mut map = signed_map_picture(&scene, m.field.values_mm(), m.range_mm, w, h);
        if h > 2 * DISPLACEMENT_LEGEND_PX {
            draw_displacement_legend(&mut map, h - DISPLACEMENT_LEGEND_PX, m.range_mm);
        }
        map
    });
    let metrics = measure(
        &phong,
        mode.as_ref().unwrap_or(&phong),
        frame_ms,
        &shading,
        edit.as_ref().filter(|_| edited),
    );
    RenderSet {
        render_ms: started.elapsed().as_secs_f64() * 1e3,
        seq,
        scene,
        shading,
        phong,
        mode,
        original,
        displacement,
        signed_map,
        metrics,
        preview,
    }
}

fn measure(
    phong: &Renderer,
    mode: &Renderer,
    frame_ms: f64,
    shading: &Shading,
    edit: Option<&EditSnapshot>,
) -> Metrics {
    let errors = frame_errors(
        &mode.frame,
        &phong.frame,
        &phong.raster.gbuffer.region,
        None,
    );
    let stats = errors.overall;
    let regions = errors
        .regions
        .into_iter()
        .filter_map(|(id, s)| Region::from_id(id).map(|r| (r, s.nmse)))
        .collect();
    let covered = mode.covered_px.max(1) as f64;
    let histogram_max_lsb = stats.max_err_lsb.ceil().max(1.0);
    Metrics {
        nmse: stats.nmse,
        psnr_db: stats.psnr_db,
        max_err_lsb: stats.max_err_lsb,
        over_1lsb_frac: stats.over_1lsb_frac,
        regions,
        frame_ms,
        shade_ms: mode.shade_cpu_ms,
        phong_shade_ms: phong.shade_cpu_ms,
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
        histogram: error_histogram(&mode.frame, &phong.frame, 32, histogram_max_lsb),
        histogram_max_lsb,
    }
}

/// The timing overlay's lines for a rendered set.
pub fn overlay_lines(set: &RenderSet) -> Vec<String> {
    let m = &set.metrics;
    let mut lines = vec![
        format!("{} · frame {:.1} ms", set.shading.mode(), m.frame_ms),
        format!(
            "shade {:.1} ms · phong {:.1} ms · {:.2} ns/px",
            m.shade_ms, m.phong_shade_ms, m.shade_ns_per_px
        ),
        format!(
            "speedup {:.2}× · exact evals {:.3}/px",
            m.phong_shade_ms / m.shade_ms.max(1e-9),
            m.exact_per_px
        ),
        format!("NMSE {:.2e} · max {:.1} LSB", m.nmse, m.max_err_lsb),
    ];
    if let Some(c) = m.cycles_per_px {
        lines.push(format!("datapath {c:.1} cycles/px"));
    }
    if set.preview {
        lines.push("preview at ½ resolution while the camera moves".into());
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

/// The picture of `view` from a rendered set.
/// (`hidden`: regions the region view leaves untinted.)
pub fn compose(set: &RenderSet, view: ViewKind, split_at: f32, hidden: [bool; 8]) -> RgbImage {
    let mode = set.mode();
    match view {
        ViewKind::Image => mode.frame.to_srgb8(),
        ViewKind::Heatmap => {
            let map = heatmap(&mode.frame, &set.phong.frame, HeatmapScale::VIEWPORT);
            image::imageops::resize(
                &map,
                mode.frame.width,
                mode.frame.height,
                image::imageops::FilterType::Triangle,
            )
        }
        ViewKind::Split => split(
            &set.phong.frame.to_srgb8(),
            &mode.frame.to_srgb8(),
            split_at,
        ),
        ViewKind::Regions => {
            let mut img = mode.frame.to_srgb8();
            visage_face::regions::tint(
                &mut img,
                &mode.frame.triangle,
                &set.raster().gbuffer.region,
                hidden,
            );
            img
        }
        ViewKind::BeforeAfter => match &set.original {
            Some(original) => split(&original.frame.to_srgb8(), &mode.frame.to_srgb8(), split_at),
            // No edit: before and after are the same face.
            None => mode.frame.to_srgb8(),
        },
        ViewKind::Displacement => match &set.displacement {
            Some(map) => map.clone(),
            None => mode.frame.to_srgb8(),
        },
        // The face as it is until its field is measured.
        ViewKind::Asymmetry | ViewKind::DistanceToScan => match &set.signed_map {
            Some(map) => map.clone(),
            None => mode.frame.to_srgb8(),
        },
    }
}

/// `left` up to `at` (0–1 of the width), `right` beyond.
fn split(left: &RgbImage, right: &RgbImage, at: f32) -> RgbImage {
    let mut out = right.clone();
    let cut = (at.clamp(0.0, 1.0) * left.width() as f32) as u32;
    for y in 0..left.height().min(out.height()) {
        for x in 0..cut.min(out.width()) {
            out.put_pixel(x, y, *left.get_pixel(x, y));
        }
    }
    out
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
            recycled: Vec::new(),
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
        let recycled = render_set(old).into_renderers();
        let mut r = request(1, None);
        r.recycled = recycled;
        let scene = r.scene.clone();
        let set = render_set(r);
        let fused = visage_render::render(&scene, 48, 40, ShadingMode::Cubic);
        assert_eq!(set.mode().frame, fused.frame);
        let phong = visage_render::render(&scene, 48, 40, ShadingMode::Phong);
        assert_eq!(set.phong.frame, phong.frame);
        assert_eq!(set.raster().gbuffer, phong.raster.gbuffer);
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
                    assert_eq!(set.phong.frame.width, 48);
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
