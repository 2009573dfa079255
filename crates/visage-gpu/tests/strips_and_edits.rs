//! Frames larger than one pass, drawn in strips of full rows, against the same frames in
//! one pass; and the edit's views (before | after, displacement) against the core's
//! pictures. On Mesa's Vulkan driver in CI (lavapipe) or whatever adapter there is.

use std::sync::Arc;

use image::RgbImage;
use visage_face::regions::Region;
use visage_face::sculpt::{EditSnapshot, Measurements, displacement_heatmap};
use visage_render::heatmap::{HeatmapScale, displacement_scale_mm};
use visage_render::picture::{EditInputs, Picture};
use visage_render::raster::NO_TRIANGLE;
use visage_render::{Frame, Scene, Shading, ShadingMode, View};

mod common;
use common::{default_face_scene, renderer};

/// Share of the pixels either frame covers that both cover with the same triangle, and
/// the colour NMSE of `a` against `b` where both cover.
fn agreement(a: &Frame, b: &Frame) -> (f64, f64) {
    let (mut either, mut same) = (0u64, 0u64);
    let (mut err, mut energy) = (0.0f64, 0.0f64);
    for i in 0..b.triangle.len() {
        let (s, t) = (a.triangle[i], b.triangle[i]);
        if s == NO_TRIANGLE && t == NO_TRIANGLE {
            continue;
        }
        either += 1;
        if s == NO_TRIANGLE || t == NO_TRIANGLE {
            continue;
        }
        same += u64::from(s == t);
        for (x, y) in [(a.r[i], b.r[i]), (a.g[i], b.g[i]), (a.b[i], b.b[i])] {
            err += f64::from(x - y).powi(2);
            energy += f64::from(y).powi(2);
        }
    }
    (
        same as f64 / either.max(1) as f64,
        err / energy.max(f64::MIN_POSITIVE),
    )
}

/// Share of pixels whose channels differ by more than `levels`, and the worst difference.
fn pixels_off(a: &RgbImage, b: &RgbImage, levels: u8) -> (f64, u8) {
    assert_eq!(a.dimensions(), b.dimensions());
    let (mut off, mut worst) = (0u64, 0u8);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let d =
            p.0.iter()
                .zip(q.0)
                .map(|(x, y)| x.abs_diff(y))
                .max()
                .unwrap_or(0);
        off += u64::from(d > levels);
        worst = worst.max(d);
    }
    (off as f64 / f64::from(a.width() * a.height()), worst)
}

#[test]
fn a_frame_drawn_in_strips_is_the_frame_drawn_in_one_pass() {
    let mut gpu = renderer();
    let scene = default_face_scene(View::ThreeQuarterLeft);
    let (w, h) = (384, 300);
    let scale = HeatmapScale {
        max_lsb: None,
        log: true,
    };
    for mode in [
        ShadingMode::Phong,
        ShadingMode::Cubic,
        ShadingMode::AdaptiveAuto,
    ] {
        let shading = Shading {
            record_intensities: true,
            ..Shading::new(mode)
        };
        gpu.set_pass_pixels(u64::MAX);
        let whole = gpu.render(&scene, w, h, &shading).expect("one pass");
        assert_eq!(gpu.last_strips(), 1);
        // One submission and one wait for the frame, its copies back included: colour
        // with each pixel's triangle (16 B/px) and the intensities (8); no copy of the
        // visibility buffer.
        let px = u64::from(w * h);
        assert_eq!((whole.sync.submits, whole.sync.waits), (1, 1), "{mode}");
        assert!(
            whole.sync.readback_bytes >= 24 * px && whole.sync.readback_bytes < 25 * px,
            "{mode}: {} bytes read back",
            whole.sync.readback_bytes
        );
        let one = gpu
            .compare(&scene, w, h, &shading, Some(scale), false)
            .expect("one pass measured");
        // A comparison (the mode, its reference, the metrics and the heatmap) is one
        // submission and reads back its figures and heatmap (4 B/px), waiting once.
        let sync = one.measured.sync;
        assert_eq!((sync.submits, sync.waits), (1, 1), "{mode}: {sync:?}");
        assert!(sync.readback_bytes < 5 * px, "{mode}: {sync:?}");
        let heat_view = gpu
            .render_view(&scene, w, h, &shading, Picture::Heatmap, None)
            .expect("one pass picture");
        let one_picture = gpu.read_picture().expect("the picture");
        // With timestamps, each pass the view ran is timed apart and the span holds
        // them: the heatmap and the picture here, no heatmap for the image.
        if heat_view.raster_ms.is_some() {
            let image_view = gpu
                .render_view(&scene, w, h, &shading, Picture::Image, None)
                .expect("the image");
            let (heat_ms, metrics_ms) = (heat_view.heatmap_ms, heat_view.metrics_ms);
            assert!(
                heat_ms
                    .zip(metrics_ms)
                    .is_some_and(|(h, m)| h > 0.0 && m >= h)
            );
            assert!(heat_view.compose_ms.is_some_and(|c| c > 0.0));
            assert!(
                heat_view
                    .span_ms
                    .zip(heat_view.shade_ms)
                    .is_some_and(|(s, p)| s >= p),
                "{mode}: span {:?}, shade {:?}",
                heat_view.span_ms,
                heat_view.shade_ms
            );
            assert!(image_view.heatmap_ms.is_none() && image_view.compose_ms.is_some());
        }
        // 23 rows a pass: 14 strips, the last one reaching past the bottom.
        gpu.set_pass_pixels(u64::from(w) * 23);
        let strips = gpu.render(&scene, w, h, &shading).expect("strips");
        assert_eq!(gpu.last_strips(), h.div_ceil(23));
        assert_eq!(
            strips.sync.waits,
            h.div_ceil(23),
            "{mode}: a wait per strip"
        );
        assert!(gpu.read_plan().is_err(), "a layout is read from one pass");
        let (same, nmse) = agreement(&strips.frame, &whole.frame);
        eprintln!("{mode}: strips vs one pass: {same:.5} alike, NMSE {nmse:.2e}");
        assert!(same >= 0.999, "{mode}: {same} of the covered pixels alike");
        assert!(
            nmse <= 1e-6,
            "{mode}: NMSE {nmse:e} between strips and one pass"
        );
        assert_eq!(strips.frame.diffuse.len(), (w * h) as usize);
        let measured = gpu
            .compare(&scene, w, h, &shading, Some(scale), false)
            .expect("strips measured");
        let (a, b) = (
            &measured.measured.metrics.overall,
            &one.measured.metrics.overall,
        );
        assert!(
            (a.pixels as f64 - b.pixels as f64).abs() <= 0.001 * b.pixels as f64,
            "{mode}: {} pixels in strips, {} in one pass",
            a.pixels,
            b.pixels
        );
        if b.nmse > 0.0 {
            assert!(
                (a.nmse / b.nmse - 1.0).abs() < 0.05,
                "{mode}: NMSE {} in strips, {} in one pass",
                a.nmse,
                b.nmse
            );
        }
        let (strip_heat, one_heat) = (
            measured.heatmap.expect("a heatmap"),
            one.heatmap.expect("a heatmap"),
        );
        let (off, worst) = pixels_off(&strip_heat, &one_heat, 2);
        eprintln!("{mode}: heatmap {off:.5} off, worst {worst}");
        assert!(off <= 0.002, "{mode}: heatmap {off} of pixels off");
        gpu.render_view(&scene, w, h, &shading, Picture::Heatmap, None)
            .expect("strip picture");
        let picture = gpu.read_picture().expect("the picture");
        let (off, _) = pixels_off(&picture, &one_picture, 2);
        assert!(off <= 0.002, "{mode}: picture {off} of pixels off");
    }
}

#[test]
fn a_screenshot_8192_wide_is_drawn_in_strips() {
    // 8192 × 2048 (16.8 Mpx, four default passes): the widest side there is, a quarter
    // of the 8192² pixels so CI stays quick (`visage render --gpu --size 8192x8192`
    // draws the square).
    let mut gpu = renderer();
    let scene = default_face_scene(View::Front);
    let shading = Shading::new(ShadingMode::Phong);
    let frame = gpu
        .render_view(&scene, 8192, 2048, &shading, Picture::Image, None)
        .expect("an 8192 × 2048 picture");
    assert!(gpu.last_strips() > 1, "more than one pass holds");
    assert!(frame.metrics.overall.pixels > 1_000_000);
    let picture = gpu.read_picture().expect("the picture");
    assert_eq!(picture.dimensions(), (8192, 2048));
    // The face fills the middle, the background the corner.
    let (centre, corner) = (picture.get_pixel(4096, 1024), picture.get_pixel(4, 4));
    assert_ne!(centre, corner);
    let past = gpu.render_view(&scene, 8193, 64, &shading, Picture::Image, None);
    assert!(
        past.is_err_and(|e| e.to_string().contains("8192")),
        "a side past the limit is refused with it"
    );
}

/// The default face with its nose pushed out along the normals by up to 3 mm, and the
/// edit's snapshot as the core takes it.
fn nose_edit(scene: &Scene) -> (Scene, EditSnapshot) {
    let mut mesh = (*scene.mesh).clone();
    let nose = Region::Nose.id();
    let mut signed_mm = vec![0.0f32; mesh.positions.len()];
    for (v, s) in signed_mm.iter_mut().enumerate() {
        if scene.labels.get(v) == Some(&nose) {
            *s = 3.0 * (0.5 + 0.5 * (v as f32 * 0.37).sin());
            mesh.positions[v] += mesh.normals[v] * (*s / mesh.unit_mm);
        }
    }
    let mut after = scene.clone();
    after.mesh = Arc::new(mesh);
    let snapshot = EditSnapshot {
        original: scene.clone(),
        edited: Arc::clone(&after.mesh),
        measurements: Measurements {
            max_displacement_mm: displacement_scale_mm(&signed_mm),
            signed_mm,
            volume_change_ml: 0.0,
            regions: Vec::new(),
        },
        moved_mm: Vec::new(),
    };
    (after, snapshot)
}

#[test]
fn before_after_and_displacement_views_are_the_cores_pictures() {
    let mut gpu = renderer();
    let before = default_face_scene(View::ThreeQuarterLeft);
    let (after, edit) = nose_edit(&before);
    let inputs = EditInputs {
        before: &before,
        signed_mm: &edit.measurements.signed_mm,
    };
    let shading = Shading::new(ShadingMode::Cubic);
    let size = 320;
    // Before | after: the GPU's own frames of each face, split at 0.6.
    let left = gpu
        .render(&before, size, size, &shading)
        .expect("before")
        .frame;
    let right = gpu
        .render(&after, size, size, &shading)
        .expect("after")
        .frame;
    let mut expected = right.to_srgb8();
    let cut = (0.6 * size as f32) as u32;
    let left_img = left.to_srgb8();
    for y in 0..size {
        for x in 0..cut {
            expected.put_pixel(x, y, *left_img.get_pixel(x, y));
        }
    }
    for strip_px in [u64::MAX, u64::from(size) * 40] {
        gpu.set_pass_pixels(strip_px);
        let view = Picture::BeforeAfter { at: 0.6 };
        let drawn = gpu
            .render_view(&after, size, size, &shading, view, Some(inputs))
            .expect("before | after");
        // The face before and after, the reference, the metrics and the composition:
        // one submission and one wait per strip.
        let strips = gpu.last_strips();
        assert_eq!((drawn.sync.submits, drawn.sync.waits), (strips, strips));
        let picture = gpu.read_picture().expect("the picture");
        let (off, worst) = pixels_off(&picture, &expected, 2);
        eprintln!(
            "before | after in {} strips: {off:.5} off, worst {worst}",
            gpu.last_strips()
        );
        assert!(off <= 0.002, "before | after: {off} of pixels off");
        let (shows_before, _) = pixels_off(&picture, &right.to_srgb8(), 2);
        let (edit_left, _) = pixels_off(&expected, &right.to_srgb8(), 2);
        eprintln!("{shows_before:.5} of pixels show the face before, {edit_left:.5} expected");
        assert!(
            edit_left > 0.001 && shows_before >= 0.9 * edit_left,
            "the left part shows the face before the edit"
        );
    }
    // Displacement: the core's map of the same edit (its top `size` rows; the legend
    // strip below is the caller's on the GPU).
    let core = displacement_heatmap(&edit, size);
    let core = image::imageops::crop_imm(&core, 0, 0, size, size).to_image();
    let view = Picture::Displacement {
        scale_mm: displacement_scale_mm(&edit.measurements.signed_mm),
    };
    gpu.set_pass_pixels(u64::MAX);
    gpu.render_view(&after, size, size, &shading, view, Some(inputs))
        .expect("displacement");
    let picture = gpu.read_picture().expect("the picture");
    let (off, worst) = pixels_off(&picture, &core, 3);
    eprintln!("displacement: {off:.5} of pixels more than 3 levels off the core's, worst {worst}");
    assert!(
        off <= 0.01,
        "displacement: {off} of pixels off the core's map"
    );
    // The tint shows: the nose is redder than the grey base.
    let tinted = picture
        .pixels()
        .filter(|p| i32::from(p.0[0]) - i32::from(p.0[2]) > 20)
        .count();
    assert!(tinted > 500, "only {tinted} pixels tinted red");
    // Without the edit's inputs the edit's views are the mode's image.
    gpu.render_view(&after, size, size, &shading, view, None)
        .expect("no edit");
    let plain = gpu.read_picture().expect("the picture");
    assert!(pixels_off(&plain, &right.to_srgb8(), 2).0 <= 0.002);
}

#[test]
fn a_viewport_frame_submitted_without_waiting_brings_the_figures_of_a_waited_one() {
    use std::time::{Duration, Instant};
    let mut gpu = renderer();
    let scene = default_face_scene(View::ThreeQuarterLeft);
    let shading = Shading::new(ShadingMode::Cubic);
    let (w, h) = (320, 240);
    let waited = gpu
        .render_view(&scene, w, h, &shading, Picture::Heatmap, None)
        .expect("a waited frame");
    let picture = gpu.read_picture().expect("its picture");
    let submitted = gpu
        .submit_view(&scene, w, h, &shading, Picture::Heatmap, None)
        .expect("a submitted frame");
    assert!(
        submitted.is_none(),
        "a frame of one pass leaves its figures in flight"
    );
    assert_eq!(gpu.views_in_flight(), 1);
    let started = Instant::now();
    let polled = loop {
        if let Some(figures) = gpu.poll_view() {
            break figures.expect("the figures");
        }
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the figures never arrived"
        );
        std::thread::sleep(Duration::from_millis(1));
    };
    assert_eq!(gpu.views_in_flight(), 0);
    let (a, b) = (&polled.metrics.overall, &waited.metrics.overall);
    assert_eq!(
        (a.pixels, a.nmse, a.max_err_lsb),
        (b.pixels, b.nmse, b.max_err_lsb)
    );
    // One submission, no wait, and only the figures read back.
    assert_eq!((polled.sync.submits, polled.sync.waits), (1, 0));
    assert!(polled.sync.readback_bytes > 0 && polled.sync.readback_bytes < 64 * 1024);
    assert_eq!(gpu.read_picture().expect("the picture"), picture);
    // Frames submitted faster than they arrive: a few in flight at most, the latest's
    // figures read last.
    for _ in 0..6 {
        gpu.submit_view(&scene, w, h, &shading, Picture::Image, None)
            .expect("submitted");
        assert!(gpu.views_in_flight() <= 3);
    }
    let started = Instant::now();
    while gpu.views_in_flight() > 0 {
        if let Some(figures) = gpu.poll_view() {
            assert_eq!(figures.expect("figures").metrics.overall.pixels, b.pixels);
        }
        assert!(started.elapsed() < Duration::from_secs(60));
        std::thread::sleep(Duration::from_millis(1));
    }
}

#[test]
fn triangles_read_from_the_colour_words_are_the_visibility_buffers() {
    // A mesh past 2^24 triangles reads each pixel's triangle from the visibility
    // buffer; every other from the w of its colour. Both ways give the same frames.
    let mut gpu = renderer();
    let scene = default_face_scene(View::ThreeQuarterLeft);
    let (w, h) = (200, 160);
    let px = u64::from(w * h);
    for mode in [ShadingMode::Phong, ShadingMode::Cubic] {
        let shading = Shading::new(mode);
        gpu.set_triangles_in_colour(u32::MAX);
        let in_colour = gpu.render(&scene, w, h, &shading).expect("ids in colour");
        let compared = gpu
            .compare(&scene, w, h, &shading, None, true)
            .expect("compared")
            .frame
            .expect("frame");
        gpu.set_triangles_in_colour(0);
        let visible = gpu
            .render(&scene, w, h, &shading)
            .expect("ids from visibility");
        let compared_visible = gpu
            .compare(&scene, w, h, &shading, None, true)
            .expect("compared")
            .frame
            .expect("frame");
        assert!(in_colour.frame.covered_px() > 0, "{mode}");
        assert_eq!(in_colour.frame.triangle, visible.frame.triangle, "{mode}");
        assert_eq!(in_colour.frame, visible.frame, "{mode}");
        assert_eq!(compared.triangle, compared_visible.triangle, "{mode}");
        // The visibility buffer costs its 8 B/px more (rows padded to 256 bytes).
        let more = visible.sync.readback_bytes - in_colour.sync.readback_bytes;
        assert!(
            more >= 8 * px && more < 8 * px + 256 * u64::from(h),
            "{mode}: {more}"
        );
    }
}
