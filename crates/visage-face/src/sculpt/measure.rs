//! Measurements between the original and the edited surface: signed displacement,
//! volume change per region, distances and angles; their CSV and heatmap.

use std::fmt::Write as _;
use std::sync::Arc;

use glam::Vec3;
use image::{Rgb, RgbImage};
use rayon::prelude::*;
use serde::Serialize;

use super::Sculpt;
use crate::regions::Region;
use visage_mesh::{Mesh, prism_volume_mm3};
use visage_render::heatmap::{
    DISPLACEMENT_LEGEND_PX, displacement_scale_mm, draw_displacement_legend,
};
use visage_render::picture::signed_map_picture;
use visage_render::scene::Scene;
use visage_render::shading::ShadingMode;

/// One region's change.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RegionChange {
    /// Region id.
    pub id: u8,
    /// Its name.
    pub name: &'static str,
    /// Volume added (negative: removed), millilitres.
    pub volume_change_ml: f64,
    /// Largest displacement of its vertices, mm.
    pub max_displacement_mm: f32,
}

/// Everything measured between the original and the edited face.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Measurements {
    /// Per vertex: displacement along the original normal, mm (+ added, − removed).
    #[serde(skip)]
    pub signed_mm: Vec<f32>,
    /// Largest displacement length, mm.
    pub max_displacement_mm: f32,
    /// Total volume change, ml.
    pub volume_change_ml: f64,
    /// Per region.
    pub regions: Vec<RegionChange>,
}

/// Measures `sculpt` against its original. Volume change per triangle is the volume
/// of the prism between the original and the edited triangle ([`prism_volume_mm3`]:
/// the prisms tile the space between the surfaces exactly); a triangle counts for its
/// majority region.
pub fn measure(sculpt: &Sculpt) -> Measurements {
    let (orig, now) = (sculpt.original_mm(), sculpt.current_mm());
    let normals = &sculpt.original().normals;
    let signed_mm: Vec<f32> = (0..orig.len())
        .into_par_iter()
        .map(|v| (now[v] - orig[v]).dot(normals.get(v).copied().unwrap_or(Vec3::ZERO)))
        .collect();
    // A vertex that did not move adds 0 to every maximum and a triangle none of whose
    // corners moved adds 0 to every volume: only the moved ones are measured (in
    // parallel), and their volumes summed in triangle order, as over all of them.
    let moved = |v: u32| now[v as usize] != orig[v as usize];
    let mut max_by_region = [0.0f32; 8];
    let mut max_displacement_mm = 0.0f32;
    for v in (0..orig.len() as u32).filter(|&v| moved(v)) {
        let d = (now[v as usize] - orig[v as usize]).length();
        max_displacement_mm = max_displacement_mm.max(d);
        let r = sculpt.region(v as usize).id() as usize;
        max_by_region[r] = max_by_region[r].max(d);
    }
    let changes: Vec<(usize, f64)> = sculpt
        .original()
        .triangles
        .par_iter()
        .filter(|t| t.iter().any(|&v| moved(v)))
        .map(|t| {
            let region = sculpt.labels().triangle(*t).id() as usize;
            let volume = prism_volume_mm3(t.map(|v| orig[v as usize]), t.map(|v| now[v as usize]));
            (region, volume)
        })
        .collect();
    let mut volume = [0.0f64; 8];
    for (region, v) in changes {
        volume[region] += v;
    }
    let regions = Region::ALL
        .into_iter()
        .map(|r| RegionChange {
            id: r.id(),
            name: r.name(),
            volume_change_ml: volume[r.id() as usize] / 1000.0,
            max_displacement_mm: max_by_region[r.id() as usize],
        })
        .collect();
    Measurements {
        signed_mm,
        max_displacement_mm,
        volume_change_ml: volume.iter().sum::<f64>() / 1000.0,
        regions,
    }
}

/// The distance between two points, mm.
pub fn distance_mm(a: Vec3, b: Vec3) -> f32 {
    a.distance(b)
}

/// The angle at `vertex` between the rays to `a` and `b`, degrees (e.g. the
/// nasolabial angle: columella, subnasale, upper lip).
pub fn angle_deg(a: Vec3, vertex: Vec3, b: Vec3) -> f32 {
    (a - vertex).angle_between(b - vertex).to_degrees()
}

/// The measurements as CSV (`kind,name,value,unit`), with extra rows such as
/// distances and angles.
pub fn measurements_csv(m: &Measurements, extra: &[(&str, &str, f64, &str)]) -> String {
    let mut s = String::from("kind,name,value,unit\n");
    let _ = writeln!(s, "max_displacement,all,{},mm", m.max_displacement_mm);
    let _ = writeln!(s, "volume_change,all,{},ml", m.volume_change_ml);
    for r in &m.regions {
        let _ = writeln!(s, "volume_change,{},{},ml", r.name, r.volume_change_ml);
        let _ = writeln!(
            s,
            "max_displacement,{},{},mm",
            r.name, r.max_displacement_mm
        );
    }
    for (kind, name, value, unit) in extra {
        let _ = writeln!(s, "{kind},{name},{value},{unit}");
    }
    s
}

/// An edit detached from its [`Sculpt`]: everything the before/after pictures need,
/// cheap to send to a render thread.
#[derive(Clone, Debug)]
pub struct EditSnapshot {
    /// The scene with the original mesh (its camera frames the pictures).
    pub original: Scene,
    /// The edited mesh.
    pub edited: Arc<visage_mesh::Mesh>,
    /// The measurements of the edit.
    pub measurements: Measurements,
    /// Original positions (mm) of the vertices the edit moved by more than 0.05 mm.
    pub moved_mm: Vec<Vec3>,
}

impl EditSnapshot {
    /// The edit of `sculpt`, seen through `scene`'s camera, lights and material.
    pub fn of(scene: &Scene, sculpt: &Sculpt) -> EditSnapshot {
        EditSnapshot::with_edited(scene, Arc::new(sculpt.edited_mesh()), sculpt)
    }

    /// [`EditSnapshot::of`] with the edited mesh already built (`sculpt.edited_mesh()`,
    /// as a viewer keeps it for rendering), so it is not built twice.
    pub fn with_edited(scene: &Scene, edited: Arc<Mesh>, sculpt: &Sculpt) -> EditSnapshot {
        let mut original = scene.clone();
        original.mesh = Arc::clone(sculpt.original());
        let moved_mm = (0..sculpt.vertex_count())
            .into_par_iter()
            .filter(|&v| (sculpt.current_mm()[v] - sculpt.original_mm()[v]).length() > 0.05)
            .map(|v| sculpt.original_mm()[v])
            .collect();
        EditSnapshot {
            original,
            edited,
            measurements: measure(sculpt),
            moved_mm,
        }
    }

    /// The same edit seen with the camera framing the moved area (the whole face when
    /// nothing moved).
    pub fn framed(&self) -> EditSnapshot {
        let mut framed = self.clone();
        if !self.moved_mm.is_empty() {
            let (lo, hi) = self.original.mesh.bounds();
            let centre_mm = (lo + hi) * 0.5 * self.original.mesh.unit_mm;
            let mean =
                self.moved_mm.iter().fold(Vec3::ZERO, |a, p| a + *p) / self.moved_mm.len() as f32;
            let extent = self
                .moved_mm
                .iter()
                .map(|p| p.distance(mean))
                .fold(0.0f32, f32::max);
            framed.original.camera.target = mean - centre_mm;
            framed.original.camera.distance_mm = (extent * 9.0).max(200.0);
        }
        framed
    }
}

/// Original, edited and displacement heatmap side by side (each `size` square, the
/// heatmap with its legend below), framed on the moved area.
pub fn before_after(edit: &EditSnapshot, size: u32) -> RgbImage {
    let framed = edit.framed();
    let heat = displacement_heatmap(&framed, size);
    let (_, h) = heat.dimensions();
    let mut out = RgbImage::from_pixel(3 * size, h, Rgb([24, 26, 30]));
    let mut edited = framed.original.clone();
    edited.mesh = Arc::clone(&framed.edited);
    for (i, s) in [&framed.original, &edited].into_iter().enumerate() {
        let img = visage_render::render(s, size, size, ShadingMode::Phong)
            .frame
            .to_srgb8();
        image::imageops::overlay(&mut out, &img, i as i64 * i64::from(size), 0);
    }
    image::imageops::overlay(&mut out, &heat, 2 * i64::from(size), 0);
    out
}

/// The edited face shaded and tinted by signed displacement (red added, blue
/// removed, white unchanged), with a legend strip in mm, `size` square, seen through
/// the edit's camera.
pub fn displacement_heatmap(edit: &EditSnapshot, size: u32) -> RgbImage {
    let mut img = RgbImage::from_pixel(size, size + DISPLACEMENT_LEGEND_PX, Rgb([24, 26, 30]));
    image::imageops::overlay(&mut img, &displacement_picture(edit, size, size), 0, 0);
    let scale = displacement_scale_mm(&edit.measurements.signed_mm);
    draw_displacement_legend(&mut img, size, scale);
    img
}

/// The displacement map of [`displacement_heatmap`] at `width × height`, without its
/// legend.
pub fn displacement_picture(edit: &EditSnapshot, width: u32, height: u32) -> RgbImage {
    let m = &edit.measurements;
    let mut scene = edit.original.clone();
    scene.mesh = Arc::clone(&edit.edited);
    let scale = displacement_scale_mm(&m.signed_mm);
    signed_map_picture(&scene, &m.signed_mm, scale, width, height)
}
