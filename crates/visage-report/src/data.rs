//! What the report shows, gathered from the edit: pictures rendered by the core
//! renderer and the tables, before any layout.

use std::sync::Arc;

use image::RgbImage;

use super::ReportError;
use visage_face::anthropometry::{
    AnthroLandmarks, Asymmetry, Change, PairedDifference, asymmetry, compare_measurements,
    frame_face, locate, paired_differences,
};
use visage_face::regions::{MeshContext, Region, fingerprint};
use visage_face::sculpt::{RegionChange, Sculpt, measure};
use visage_render::heatmap::displacement_scale_mm;
use visage_render::picture::signed_map_picture;
use visage_render::scene::{Scene, View};
use visage_render::shading::ShadingMode;

/// The note every page carries.
pub const SIMULATION_NOTE: &str = "This is a simulation, not a prediction of the surgical outcome.";

/// The asymmetry map's scale, ± mm: a clinically visible asymmetry is a few mm.
pub const ASYMMETRY_SCALE_MM: f32 = 5.0;

/// Everything a report is made from, owned, so it can be sent to a worker thread.
#[derive(Clone)]
pub struct ReportSource {
    /// Camera, lights and material of the pictures (its mesh is replaced by the
    /// original and the edited one; each view is framed on the face).
    pub scene: Scene,
    /// The original face and its edit (regions, symmetry plane, procedures).
    pub sculpt: Sculpt,
    /// The anthropometric landmarks on the original face; `None`: located on it, with
    /// the sculpt's hand-placed ones over them.
    pub landmarks: Option<AnthroLandmarks>,
    /// The mesh's name as the report shows it (its file, or "embedded default face").
    pub mesh_name: String,
    /// The report's date, `YYYY-MM-DD` ([`super::today_utc`]).
    pub date: String,
}

impl std::fmt::Debug for ReportSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ReportSource")
            .field("mesh_name", &self.mesh_name)
            .field("date", &self.date)
            .field("vertices", &self.sculpt.vertex_count())
            .finish_non_exhaustive()
    }
}

/// One view of the face before and after the edit.
#[derive(Clone, Debug)]
pub struct ViewPair {
    /// The view's name as a caption ("front").
    pub name: &'static str,
    /// The original face.
    pub before: RgbImage,
    /// The edited face.
    pub after: RgbImage,
}

/// The report's contents, ready to be laid out.
#[derive(Clone, Debug)]
pub struct ReportData {
    /// The mesh's name.
    pub mesh_name: String,
    /// SHA-256 of the original mesh's positions and indices (as sessions record it).
    pub fingerprint: String,
    /// Vertices and triangles of the mesh.
    pub size: (usize, usize),
    /// The date, `YYYY-MM-DD`.
    pub date: String,
    /// The edit in words, one line per procedure (and one for brush work).
    pub procedures: Vec<String>,
    /// Front, left profile and three-quarter left, before and after.
    pub views: Vec<ViewPair>,
    /// The displacement map (after − before along the original normal), front and
    /// profile, on ± [`ReportData::displacement_scale_mm`].
    pub displacement: Vec<(&'static str, RgbImage)>,
    /// The displacement map's scale, ± mm.
    pub displacement_scale_mm: f32,
    /// The edited face's asymmetry map (front), on ± [`ASYMMETRY_SCALE_MM`].
    pub asymmetry_picture: RgbImage,
    /// The asymmetry of the original face.
    pub asymmetry_before: Asymmetry,
    /// The asymmetry of the edited face.
    pub asymmetry_after: Asymmetry,
    /// Each paired landmark against its partner mirrored, before the edit.
    pub paired_before: Vec<PairedDifference>,
    /// The same after the edit.
    pub paired_after: Vec<PairedDifference>,
    /// The measurements before and after.
    pub measurements: Vec<Change>,
    /// The volume change of each face region (not the outside).
    pub volumes: Vec<RegionChange>,
    /// The total volume change, ml.
    pub volume_change_ml: f64,
    /// The largest displacement, mm.
    pub max_displacement_mm: f32,
    /// Why the landmarks and regions may be wrong (the template's fit doubted itself or
    /// failed); empty when the fit is reliable.
    pub fit_doubts: Vec<String>,
}

/// The three views of the report and their captions.
const VIEWS: [(View, &str); 3] = [
    (View::Front, "front"),
    (View::Left, "left profile"),
    (View::ThreeQuarterLeft, "three-quarter left"),
];

/// The edit of `sculpt` in words: each procedure's non-zero parameters, and whether
/// the brush moved the surface.
pub fn procedure_lines(sculpt: &Sculpt) -> Vec<String> {
    let mut lines: Vec<String> = sculpt
        .procedures()
        .iter()
        .filter_map(|p| {
            let params: Vec<String> = p
                .kind
                .params()
                .iter()
                .filter(|spec| p.get(spec.key) != 0.0)
                .map(|spec| {
                    let unit = if spec.unit == "deg" { "°" } else { " mm" };
                    format!(
                        "{} {:+.1}{unit}",
                        spec.key.replace('_', " "),
                        p.get(spec.key)
                    )
                })
                .collect();
            (!params.is_empty()).then(|| format!("{}: {}", p.kind, params.join(", ")))
        })
        .collect();
    if sculpt
        .displacement_mm()
        .iter()
        .any(|d| *d != glam::Vec3::ZERO)
    {
        lines.push("brush sculpting".into());
    }
    lines
}

/// `scene` seen from `view`, framed on the face by its landmarks.
fn viewed(scene: &Scene, view: View, landmarks: &AnthroLandmarks) -> Scene {
    let mut s = scene.clone();
    s.camera.set_view(view);
    frame_face(&mut s, landmarks);
    s
}

/// Gathers the report of `source`: renders its pictures (`picture_px` square) and
/// measures the edit.
pub fn gather(source: &ReportSource, picture_px: u32) -> Result<ReportData, ReportError> {
    let sculpt = &source.sculpt;
    let original = Arc::clone(sculpt.original());
    let edited = Arc::new(sculpt.edited_mesh());
    let landmarks = match &source.landmarks {
        Some(l) => l.clone(),
        None => sculpt
            .placements()
            .over(
                &locate(sculpt.context()).map_err(|e| ReportError::Landmarks {
                    mesh: source.mesh_name.clone(),
                    source: e,
                })?,
            ),
    };
    let after_landmarks = landmarks.on_mesh(&original, &edited);
    let mut before_scene = source.scene.clone();
    before_scene.mesh = Arc::clone(&original);
    let mut after_scene = source.scene.clone();
    after_scene.mesh = Arc::clone(&edited);
    let px = picture_px.max(16);
    let render = |scene: &Scene| {
        visage_render::render(scene, px, px, ShadingMode::Phong)
            .frame
            .to_srgb8()
    };
    let views = VIEWS
        .iter()
        .map(|&(view, name)| ViewPair {
            name,
            before: render(&viewed(&before_scene, view, &landmarks)),
            after: render(&viewed(&after_scene, view, &landmarks)),
        })
        .collect();
    let m = measure(sculpt);
    let scale = displacement_scale_mm(&m.signed_mm);
    let displacement = VIEWS[..2]
        .iter()
        .map(|&(view, name)| {
            let s = viewed(&after_scene, view, &landmarks);
            (name, signed_map_picture(&s, &m.signed_mm, scale, px, px))
        })
        .collect();
    let asymmetry_before = asymmetry(sculpt.context(), sculpt.labels(), sculpt.plane);
    let edited_context = MeshContext::new(Arc::clone(&edited));
    let asymmetry_after = asymmetry(&edited_context, sculpt.labels(), sculpt.plane);
    let asymmetry_picture = signed_map_picture(
        &viewed(&after_scene, View::Front, &landmarks),
        &asymmetry_after.signed_mm,
        ASYMMETRY_SCALE_MM,
        px,
        px,
    );
    Ok(ReportData {
        mesh_name: source.mesh_name.clone(),
        fingerprint: fingerprint(&original),
        size: (original.vertex_count(), original.triangle_count()),
        date: source.date.clone(),
        procedures: procedure_lines(sculpt),
        views,
        displacement,
        displacement_scale_mm: scale,
        asymmetry_picture,
        asymmetry_before,
        asymmetry_after,
        paired_before: paired_differences(&landmarks, sculpt.plane),
        paired_after: paired_differences(&after_landmarks, sculpt.plane),
        measurements: compare_measurements(&landmarks, &after_landmarks, sculpt.plane),
        volumes: m
            .regions
            .iter()
            .filter(|r| r.id != Region::Outside.id())
            .copied()
            .collect(),
        volume_change_ml: m.volume_change_ml,
        max_displacement_mm: m.max_displacement_mm,
        fit_doubts: visage_face::correspondence::fit_doubts(sculpt.context()),
    })
}
