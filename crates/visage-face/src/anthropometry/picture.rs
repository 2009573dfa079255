//! The landmarks drawn on the face: front, left profile and three-quarter views, each
//! landmark a dot coloured by how it was had and labelled with its abbreviation, where
//! the view shows it.

use glam::Vec3;
use image::{Rgb, RgbImage};

use super::landmarks::{AnthroLandmarks, Point, Status};
use super::measurements::{Measure, Value, measurements};
use crate::regions::SymmetryPlane;
use visage_render::bitmap_font::{draw_text, draw_text_scaled};
use visage_render::scene::{Scene, View};
use visage_render::shading::ShadingMode;

/// Dot colours: found, estimated, placed by hand.
const FOUND: Rgb<u8> = Rgb([60, 220, 90]);
const ESTIMATED: Rgb<u8> = Rgb([255, 190, 40]);
const PLACED: Rgb<u8> = Rgb([90, 170, 255]);

/// The face of `scene` in front, left-profile and three-quarter-left views, `size`
/// pixels square each, side by side, closed in on the face, with `landmarks` drawn
/// where each view sees them (a landmark more than 3 mm behind the surface seen at its
/// pixel is hidden), and a key.
pub fn landmark_picture(scene: &Scene, landmarks: &AnthroLandmarks, size: u32) -> RgbImage {
    let views = [View::Front, View::Left, View::ThreeQuarterLeft];
    let key_px = 24;
    let mut out = RgbImage::from_pixel(size * views.len() as u32, size + key_px, Rgb([24, 26, 30]));
    for (i, view) in views.into_iter().enumerate() {
        let mut s = scene.clone();
        s.camera.set_view(view);
        s.material.use_maps = false;
        s.material.albedo = Vec3::splat(0.75);
        frame_face(&mut s, landmarks);
        let r = visage_render::render(&s, size, size, ShadingMode::Phong);
        let mut img = r.frame.to_srgb8();
        let world_from_clip = s.camera.clip_from_world(1.0).inverse();
        let centre_x = size as f32 / 2.0;
        for (id, l) in &landmarks.points {
            let Some([x, y]) = s.pixel_of(l.position, size, size) else {
                continue;
            };
            let (px, py) = (x as i64, y as i64);
            if px < 0 || py < 0 || px >= i64::from(size) || py >= i64::from(size) {
                continue;
            }
            let depth = r.raster.gbuffer.depth[py as usize * size as usize + px as usize];
            let ndc = Vec3::new(
                2.0 * x / size as f32 - 1.0,
                1.0 - 2.0 * y / size as f32,
                depth,
            );
            let seen = world_from_clip.project_point3(ndc);
            let at = s.world_from_model.transform_point3(l.position);
            // World units are millimetres.
            if !depth.is_finite() || (seen - at).length() > 3.0 {
                continue;
            }
            let ink = match l.status {
                Status::Found => FOUND,
                Status::Estimated => ESTIMATED,
                Status::Placed => PLACED,
            };
            dot(&mut img, px, py, ink);
            let label = id.label();
            let width = 6 * label.len() as i64;
            let lx = if x >= centre_x {
                px + 5
            } else {
                px - 5 - width
            };
            if lx >= 0 && lx + width < i64::from(size) && py >= 3 {
                draw_text(
                    &mut img,
                    &label,
                    lx as u32,
                    (py - 3) as u32,
                    Rgb([240, 240, 240]),
                );
            }
        }
        image::imageops::overlay(&mut out, &img, i64::from(i as u32 * size), 0);
    }
    let y = size + 8;
    let mut x = 8;
    for (ink, word) in [
        (FOUND, "FOUND"),
        (ESTIMATED, "ESTIMATED"),
        (PLACED, "PLACED BY HAND"),
    ] {
        dot(&mut out, i64::from(x) + 3, i64::from(y) + 3, ink);
        draw_text(&mut out, word, x + 10, y, Rgb([230, 230, 230]));
        x += 10 + 6 * word.len() as u32 + 24;
    }
    out
}

/// Aims `scene`'s camera at the middle of the midline landmarks, near enough that
/// glabella to menton fills about 80 % of the picture's height.
pub fn frame_face(scene: &mut Scene, landmarks: &AnthroLandmarks) {
    let mid: Vec<Vec3> = landmarks
        .points
        .iter()
        .filter(|(id, _)| id.side.is_none())
        .map(|(_, l)| scene.world_from_model.transform_point3(l.position))
        .collect();
    if mid.len() < 2 {
        return;
    }
    let centre = mid.iter().fold(Vec3::ZERO, |a, p| a + *p) / mid.len() as f32;
    let (lo, hi) = mid
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
    let height_mm = (hi - lo).max(40.0) / 0.8;
    let half_fov = (scene.camera.fov_y_deg.to_radians() * 0.5).tan().max(1e-3);
    scene.camera.target = centre;
    scene.camera.distance_mm = 0.5 * height_mm / half_fov;
}

/// A 5 px dot with a dark rim at `(x, y)`.
fn dot(img: &mut RgbImage, x: i64, y: i64, ink: Rgb<u8>) {
    for dy in -3i64..=3 {
        for dx in -3i64..=3 {
            let (px, py) = (x + dx, y + dy);
            if px < 0 || py < 0 || px >= i64::from(img.width()) || py >= i64::from(img.height()) {
                continue;
            }
            let rim = dx.abs() == 3 || dy.abs() == 3;
            if dx * dx + dy * dy > 12 {
                continue;
            }
            img.put_pixel(px as u32, py as u32, if rim { Rgb([0, 0, 0]) } else { ink });
        }
    }
}

/// In band and out of it, for the profile picture's lines and captions.
const IN_BAND: Rgb<u8> = Rgb([60, 220, 90]);
const OUT_OF_BAND: Rgb<u8> = Rgb([255, 90, 70]);

/// The profile measurements and the landmark chains that construct them.
const PROFILE_MEASURES: [(Measure, &[&[Point]]); 5] = [
    (
        Measure::Nasofrontal,
        &[&[Point::Glabella, Point::Nasion, Point::Pronasale]],
    ),
    (
        Measure::Nasolabial,
        &[&[Point::Columella, Point::Subnasale, Point::LabialeSuperius]],
    ),
    (
        Measure::Nasomental,
        &[&[Point::Nasion, Point::Pronasale, Point::Pogonion]],
    ),
    (
        Measure::FacialConvexity,
        &[&[Point::Glabella, Point::Subnasale, Point::Pogonion]],
    ),
    (
        Measure::LowerLipELine,
        &[
            &[Point::Pronasale, Point::Pogonion],
            &[Point::LabialeSuperius],
            &[Point::LabialeInferius],
        ],
    ),
];

/// The left profile of `scene`'s face once per profile measurement (`size` pixels
/// square each, side by side), its construction drawn on the mid-sagittal plane
/// `plane` (the landmarks projected onto it, as the measurement takes them) in green
/// where the value is in its normal band and red where not, with the value and the
/// band: so a picture shows whether the face or a landmark puts a value out of band.
pub fn profile_measures_picture(
    scene: &Scene,
    landmarks: &AnthroLandmarks,
    plane: SymmetryPlane,
    size: u32,
) -> RgbImage {
    let values = measurements(landmarks, plane);
    let mut out = RgbImage::from_pixel(
        size * PROFILE_MEASURES.len() as u32,
        size,
        Rgb([24, 26, 30]),
    );
    let mut s = scene.clone();
    s.camera.set_view(View::Left);
    s.material.use_maps = false;
    s.material.albedo = Vec3::splat(0.75);
    frame_face(&mut s, landmarks);
    // A little farther back than the landmark picture: the glabella and the menton
    // with room around them.
    s.camera.distance_mm *= 1.3;
    let base = visage_render::render(&s, size, size, ShadingMode::Phong)
        .frame
        .to_srgb8();
    let unit = landmarks.unit_mm.max(f32::MIN_POSITIVE);
    let pixel = |point: Point| {
        let p = landmarks.midline_mm(point)?;
        let on_plane = p - plane.distance(p) * plane.normal;
        s.pixel_of(on_plane / unit, size, size)
    };
    for (i, (measure, chains)) in PROFILE_MEASURES.iter().enumerate() {
        let mut img = base.clone();
        let value = values.iter().find(|v| v.measure == *measure);
        let ink = match value.and_then(Value::in_band) {
            Some(true) => IN_BAND,
            Some(false) => OUT_OF_BAND,
            None => Rgb([200, 200, 200]),
        };
        for chain in chains.iter() {
            let points: Vec<[f32; 2]> = chain.iter().filter_map(|&p| pixel(p)).collect();
            for w in points.windows(2) {
                line(&mut img, w[0], w[1], ink);
            }
            for p in &points {
                dot(&mut img, p[0] as i64, p[1] as i64, ink);
            }
        }
        let (lo, hi, _) = measure.band();
        let unit_word = measure.quantity().unit();
        let caption = match value.and_then(|v| v.value) {
            Some(v) => format!("{v:.1}{unit_word}  BAND {lo}–{hi}{unit_word}"),
            None => "NOT MEASURED".to_string(),
        };
        draw_text_scaled(&mut img, measure.name(), 8, 8, 2, Rgb([240, 240, 240]));
        draw_text_scaled(&mut img, &caption, 8, 28, 2, ink);
        image::imageops::overlay(&mut out, &img, i64::from(i as u32 * size), 0);
    }
    out
}

/// A 2 px line from `a` to `b` (pixels).
fn line(img: &mut RgbImage, a: [f32; 2], b: [f32; 2], ink: Rgb<u8>) {
    let steps = (b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil().max(1.0) as usize;
    for k in 0..=steps {
        let t = k as f32 / steps as f32;
        let (x, y) = (a[0] + (b[0] - a[0]) * t, a[1] + (b[1] - a[1]) * t);
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            let (px, py) = (x as i64 + dx, y as i64 + dy);
            if px >= 0 && py >= 0 && px < i64::from(img.width()) && py < i64::from(img.height()) {
                img.put_pixel(px as u32, py as u32, ink);
            }
        }
    }
}
