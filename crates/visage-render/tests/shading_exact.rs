//! Exact shading against closed forms, Gouraud's lost highlight, determinism.

use std::sync::Arc;

use glam::Vec3;
use visage_mesh::default_face::default_face;
use visage_mesh::shapes::icosphere;
use visage_render::frame_metrics::nmse;
use visage_render::{Frame, Light, Lighting, Projection, Scene, ShadingMode, render};

const SIZE: u32 = 256;
const RADIUS_PX: f32 = 100.0;

/// An orthographic front view of a unit sphere, `RADIUS_PX` pixels in radius.
fn sphere_scene(subdivisions: u32, lights: Vec<Light>, n: f32) -> Scene {
    let mut scene = Scene::new(Arc::new(icosphere(1.0, subdivisions)));
    scene.camera.projection = Projection::Orthographic;
    let half_height = SIZE as f32 * 0.5 / RADIUS_PX;
    scene.camera.distance_mm = half_height / (scene.camera.fov_y_deg.to_radians() * 0.5).tan();
    scene.lights = lights;
    scene.material.n = n;
    scene.material.use_maps = false;
    scene
}

/// The closed-form picture of a perfect unit sphere seen head-on, with the Blinn lobe
/// `(N·H)^n` or the reflection lobe `(R·V)^n`.
fn closed_form_sphere(scene: &Scene, reflect: bool) -> Frame {
    let mut frame = Frame::new(SIZE, SIZE, scene.background);
    let m = scene.material;
    let view = Vec3::Z;
    for y in 0..SIZE {
        for x in 0..SIZE {
            let px = (x as f32 + 0.5 - SIZE as f32 * 0.5) / RADIUS_PX;
            let py = (SIZE as f32 * 0.5 - (y as f32 + 0.5)) / RADIUS_PX;
            let r2 = px * px + py * py;
            if r2 >= 1.0 {
                continue;
            }
            let normal = Vec3::new(px, py, (1.0 - r2).sqrt());
            let (mut diffuse, mut specular) = (Vec3::ZERO, Vec3::ZERO);
            for light in &scene.lights {
                let ndl = normal.dot(light.dir);
                if ndl > 0.0 {
                    diffuse += light.color * ndl;
                    let lobe = if reflect {
                        (2.0 * ndl * normal - light.dir).dot(view)
                    } else {
                        normal.dot((light.dir + view).normalize())
                    };
                    specular += light.color * lobe.max(0.0).powf(m.n);
                }
            }
            let c = (m.albedo * (Vec3::splat(m.ka) + m.kd * diffuse) + m.ks * specular)
                .clamp(Vec3::ZERO, Vec3::ONE);
            let i = (y * SIZE + x) as usize;
            (frame.r[i], frame.g[i], frame.b[i]) = (c.x, c.y, c.z);
            frame.triangle[i] = 0;
        }
    }
    frame
}

/// Keeps only pixels well inside the silhouette in both frames (the polygonal outline
/// differs from the circle by construction).
fn interior_only(mut frame: Frame, inner_fraction: f32) -> Frame {
    for y in 0..SIZE {
        for x in 0..SIZE {
            let px = (x as f32 + 0.5 - SIZE as f32 * 0.5) / RADIUS_PX;
            let py = (SIZE as f32 * 0.5 - (y as f32 + 0.5)) / RADIUS_PX;
            if px * px + py * py > inner_fraction * inner_fraction {
                frame.triangle[(y * SIZE + x) as usize] = visage_render::raster::NO_TRIANGLE;
            }
        }
    }
    frame
}

#[test]
fn fine_sphere_matches_closed_form_lambert_and_blinn() {
    let lights = vec![
        Light::new(Vec3::new(-0.4, 0.5, 1.0), 0.9),
        Light::new(Vec3::new(0.7, -0.2, 0.6), 0.35),
    ];
    for (mode, reflect) in [
        (ShadingMode::Phong, false),
        (ShadingMode::PhongReflect, true),
    ] {
        // Integer and non-integer exponents take different power paths.
        for n in [10.0, 30.0, 37.5, 60.0] {
            let scene = sphere_scene(6, lights.clone(), n);
            let rendered = render(&scene, SIZE, SIZE, mode);
            let reference = interior_only(closed_form_sphere(&scene, reflect), 0.97);
            let e = nmse(&rendered.frame, &reference);
            eprintln!("{mode} n = {n}: NMSE against the closed form {e:.2e}");
            assert!(
                e <= 1e-5,
                "{mode} n = {n}: NMSE {e:e} against the closed form"
            );
            assert!(rendered.frame.covered_px() > 30_000);
        }
    }
    // A coarse sphere must fail the same bound, or the test could not fail.
    let coarse = sphere_scene(2, lights, 30.0);
    let e = nmse(
        &render(&coarse, SIZE, SIZE, ShadingMode::Phong).frame,
        &interior_only(closed_form_sphere(&coarse, false), 0.97),
    );
    assert!(e > 1e-5, "a 320-triangle sphere should not pass ({e:e})");
}

#[test]
fn gouraud_loses_the_highlight_that_phong_keeps() {
    // Aim the highlight at the middle of a triangle of a coarse sphere: the half vector
    // equals that triangle's centroid direction, which no vertex has.
    let coarse = icosphere(1.0, 1);
    let front_tri = coarse
        .triangles
        .iter()
        .map(|t| t.map(|v| coarse.positions[v as usize]))
        .max_by(|a, b| {
            let za = (a[0] + a[1] + a[2]).normalize().z;
            let zb = (b[0] + b[1] + b[2]).normalize().z;
            za.total_cmp(&zb)
        })
        .expect("the sphere has triangles");
    let centroid = (front_tri[0] + front_tri[1] + front_tri[2]).normalize();
    let view = Vec3::Z;
    let toward_light = (2.0 * centroid.dot(view) * centroid - view).normalize();
    let mut scene = sphere_scene(1, vec![Light::new(toward_light, 1.0)], 80.0);
    scene.material.ks = 0.6;
    let brightest = |mode| {
        let f = render(&scene, SIZE, SIZE, mode).frame;
        (0..f.r.len())
            .filter(|&i| f.covered(i))
            .map(|i| f.r[i] + f.g[i] + f.b[i])
            .fold(0.0f32, f32::max)
    };
    let (phong, gouraud) = (
        brightest(ShadingMode::Phong),
        brightest(ShadingMode::Gouraud),
    );
    eprintln!("peak brightness: phong {phong:.3}, gouraud {gouraud:.3}");
    assert!(
        phong > gouraud + 0.5,
        "phong peak {phong}, gouraud peak {gouraud}"
    );
    let p = render(&scene, SIZE, SIZE, ShadingMode::Phong).frame;
    let g = render(&scene, SIZE, SIZE, ShadingMode::Gouraud).frame;
    assert!(
        nmse(&g, &p) > 1e-3,
        "gouraud should differ visibly from phong"
    );
}

#[test]
fn reshading_a_stored_raster_equals_the_fused_frame() {
    let scene = Scene::new(Arc::new(default_face()));
    let mut renderer = visage_render::Renderer::default();
    for mode in ShadingMode::ALL {
        let fused = renderer.render(&scene, 300, 200, &mode.into()).clone();
        assert_eq!(
            renderer.covered_px,
            fused.covered_px(),
            "per-row counts match the image"
        );
        let other = if mode == ShadingMode::Phong {
            ShadingMode::Gouraud
        } else {
            ShadingMode::Phong
        };
        renderer.reshade(&scene, &other.into());
        assert_eq!(renderer.reshade(&scene, &mode.into()), &fused, "{mode}");
        // Another renderer shading this one's raster (as the app shades a mode from
        // Phong's) draws the same frame, over whatever its last frame was.
        let mut sharer = visage_render::Renderer::default();
        sharer.render(&scene, 300, 200, &other.into());
        assert_eq!(
            sharer.shade_raster(&renderer.raster, &scene, &mode.into()),
            &fused,
            "{mode} from a shared raster"
        );
        assert_eq!(sharer.covered_px, renderer.covered_px);
    }
}

#[test]
fn a_reused_renderer_draws_what_a_fresh_one_does() {
    // The renderer rewrites only what its last frame and the new one cover: frames
    // after a close-up, a view from behind, a new background, recorded intensities
    // and a new size must still be the fresh renderer's, pixel for pixel.
    let face = Scene::new(Arc::new(default_face()));
    let mut close_up = face.clone();
    close_up.zoom_to_centre(5.0);
    let mut behind = face.clone();
    behind.camera.set_view(visage_render::View::Custom {
        yaw: 180.0,
        pitch: -20.0,
    });
    let mut new_background = face.clone();
    new_background.background = Vec3::new(0.3, 0.1, 0.6);
    let phong: visage_render::Shading = ShadingMode::Phong.into();
    let mut recording = phong.clone();
    recording.record_intensities = true;
    let mut renderer = visage_render::Renderer::default();
    let mut frames = vec![
        ("front", &face, phong.clone(), 240),
        ("close-up", &close_up, recording.clone(), 240),
        ("front after the close-up", &face, recording, 240),
        ("from behind", &behind, phong.clone(), 240),
        ("new background", &new_background, phong.clone(), 240),
        ("front again", &face, phong.clone(), 240),
        ("new size", &face, phong, 200),
    ];
    // Every mode writes every covered pixel: the frame before holds another picture.
    for mode in ShadingMode::ALL {
        frames.push((mode.name(), &face, mode.into(), 200));
    }
    for (what, scene, shading, size) in &frames {
        let (what, size) = (*what, *size);
        let fresh = visage_render::Renderer::default()
            .render(scene, size, size, shading)
            .clone();
        let uncovered = fresh.triangle.iter().filter(|&&t| t == u32::MAX).count();
        assert!(
            uncovered > 1000 || what == "close-up",
            "{what}: background in view"
        );
        assert_eq!(
            renderer.render(scene, size, size, shading),
            &fresh,
            "{what}"
        );
    }
}

#[test]
fn colour_and_specular_maps_are_sampled() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/scans/leeperrysmith/LeePerrySmith.obj");
    if !path.exists() {
        eprintln!("SKIPPED: {} is absent", path.display());
        return;
    }
    let mut scene = Scene::new(Arc::new(visage_mesh::Mesh::load(&path).expect("LPS loads")));
    let textured = render(&scene, 256, 256, ShadingMode::Phong);
    scene.material.use_maps = false;
    let plain = render(&scene, 256, 256, ShadingMode::Phong);
    let g = &textured.raster.gbuffer;
    let covered: Vec<usize> = (0..g.triangle.len())
        .filter(|&i| g.triangle[i] != visage_render::raster::NO_TRIANGLE)
        .collect();
    let spread = |plane: &[f32]| {
        let (lo, hi) = covered.iter().fold((f32::MAX, f32::MIN), |(lo, hi), &i| {
            (lo.min(plane[i]), hi.max(plane[i]))
        });
        hi - lo
    };
    assert!(
        spread(&g.albedo_r) > 0.2,
        "the colour map varies over the face"
    );
    assert!(
        spread(&g.spec) > 0.2,
        "the specular map varies over the face"
    );
    assert_eq!(
        spread(&plain.raster.gbuffer.albedo_r),
        0.0,
        "constant albedo without maps"
    );
    assert!(nmse(&plain.frame, &textured.frame) > 1e-3);
}

#[test]
fn frames_are_bitwise_identical_for_any_thread_count() {
    let scene = Scene::new(Arc::new(default_face()));
    let frames: Vec<Frame> = [1, 2, 7]
        .iter()
        .flat_map(|&threads| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("thread pool");
            pool.install(|| {
                let mut modes = Vec::new();
                for mode in ShadingMode::ALL {
                    modes.push(render(&scene, 333, 517, mode).frame);
                }
                modes
            })
        })
        .collect();
    let per_run = ShadingMode::ALL.len();
    for (k, f) in frames.iter().enumerate() {
        let first = &frames[k % per_run];
        assert!(
            f.r.iter()
                .zip(&first.r)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert!(
            f.g.iter()
                .zip(&first.g)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert!(
            f.b.iter()
                .zip(&first.b)
                .all(|(a, b)| a.to_bits() == b.to_bits())
        );
        assert_eq!(f.triangle, first.triangle);
    }
}

#[test]
fn scalar_phong_is_phong_one_pixel_at_a_time() {
    // The paper's baseline runs the vector kernel's arithmetic and power method, so it
    // draws the same image bit for bit (only its speed differs), for integer and
    // non-integer shininess and any number of lights.
    let mut scene = Scene::new(Arc::new(default_face()));
    for (n, lights) in [(30.0, 2), (17.5, 1), (64.0, 3)] {
        scene.material.n = n;
        scene.lights = Lighting::ThreePoint.lights(None);
        scene.lights.truncate(lights);
        let phong = render(&scene, 320, 240, ShadingMode::Phong);
        let scalar = render(&scene, 320, 240, ShadingMode::PhongScalar);
        let bits = |f: &Frame| {
            f.r.iter()
                .chain(&f.g)
                .chain(&f.b)
                .map(|v| v.to_bits())
                .collect::<Vec<_>>()
        };
        assert!(phong.covered_px > 10_000);
        assert_eq!(
            bits(&phong.frame),
            bits(&scalar.frame),
            "n = {n}, {lights} lights"
        );
        assert_eq!(phong.counts, scalar.counts, "n = {n}");
    }
}
