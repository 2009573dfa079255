//! The interval-polynomial modes: node counts, the error bound of `adaptive-auto`, and
//! the accuracy order of the fixed degrees.

use std::sync::Arc;

use glam::{Vec2, Vec3};
use visage_mesh::shapes::icosphere;
use visage_mesh::{LoadStats, Mesh, MeshGroup, SurfaceMaps};
use visage_render::frame_metrics::error_stats;
use visage_render::shading::AutoCost;
use visage_render::shading::ShadingParams;
use visage_render::{Light, Projection, Scene, Shading, ShadingMode, render};

/// A square facing +Z made of two triangles, with a gently curved normal field.
fn curved_quad() -> Mesh {
    let positions = vec![
        Vec3::new(-1.0, -1.0, 0.0),
        Vec3::new(1.0, -1.0, 0.0),
        Vec3::new(1.0, 1.0, 0.0),
        Vec3::new(-1.0, 1.0, 0.0),
    ];
    let normals = positions
        .iter()
        .map(|p| (Vec3::Z + *p * 0.3).normalize())
        .collect();
    Mesh {
        source: "quad".into(),
        positions,
        normals,
        triangles: vec![[0, 1, 2], [0, 2, 3]].into(),
        corner_uvs: Some(vec![[Vec2::ZERO; 3]; 2].into()),
        vertex_colours: None,
        materials: vec![SurfaceMaps {
            albedo_factor: Vec3::ONE,
            ..Default::default()
        }],
        triangle_material: vec![0, 0].into(),
        groups: vec![MeshGroup {
            name: "quad".into(),
            first_triangle: 0,
            triangle_count: 2,
        }],
        unit_mm: 1.0,
        stats: LoadStats::default(),
    }
}

/// Orthographic head-on view filling most of the frame.
fn ortho(mesh: Mesh, half_height: f32) -> Scene {
    let mut scene = Scene::new(Arc::new(mesh));
    scene.camera.projection = Projection::Orthographic;
    scene.camera.distance_mm = half_height / (scene.camera.fov_y_deg.to_radians() * 0.5).tan();
    scene.material.use_maps = false;
    scene
}

#[test]
fn cubic_on_long_spans_costs_three_sixteenths_of_an_evaluation_per_pixel() {
    let scene = ortho(curved_quad(), 1.2);
    let r = render(&scene, 512, 512, ShadingMode::Cubic);
    let per_px = r.counts.exact_evals as f64 / r.covered_px as f64;
    // Three new nodes per 16-pixel interval, plus each span's first node and the ends
    // of spans cut by the diagonal.
    assert!(
        (per_px - 3.0 / 16.0).abs() < 0.02,
        "{per_px} exact evaluations per pixel"
    );
    let linear = render(&scene, 512, 512, ShadingMode::Linear);
    let per_px = linear.counts.exact_evals as f64 / linear.covered_px as f64;
    assert!((per_px - 1.0 / 16.0).abs() < 0.02, "linear: {per_px}");
}

#[test]
fn higher_degrees_are_more_accurate_and_shorter_intervals_too() {
    let scene = ortho(icosphere(1.0, 5), 1.1);
    let phong = render(&scene, 400, 400, ShadingMode::Phong);
    let nmse = |mode, interval| {
        let shading = ShadingParams {
            interval,
            ..ShadingParams::new(mode)
        };
        error_stats(&render(&scene, 400, 400, shading).frame, &phong.frame).nmse
    };
    let (d1, d2, d3) = (
        nmse(ShadingMode::Linear, 16),
        nmse(ShadingMode::Quadratic, 16),
        nmse(ShadingMode::Cubic, 16),
    );
    assert!(d1 > d2 && d2 > d3 && d3 > 0.0, "{d1:e} {d2:e} {d3:e}");
    assert!(nmse(ShadingMode::Linear, 4) < d1);
}

/// The planner weighing a scalar shader's operations (`--auto-cost ops`), where nodes
/// pay: the error bound is what is under test.
fn auto_by_ops() -> ShadingParams {
    ShadingParams {
        auto_cost: AutoCost::Ops,
        ..ShadingParams::new(ShadingMode::AdaptiveAuto)
    }
}

#[test]
fn adaptive_auto_keeps_to_its_tolerance_on_a_sphere() {
    for n in [5.0, 20.0, 60.0] {
        // Coarse enough that triangle spans are long and polynomials are used.
        let mut scene = ortho(icosphere(1.0, 2), 1.1);
        scene.material.n = n;
        scene.material.ks = 0.5;
        scene.lights = vec![
            Light::new(Vec3::new(-0.3, 0.4, 1.0), 0.9),
            Light::new(Vec3::new(0.8, -0.1, 0.5), 0.4),
        ];
        let phong = render(&scene, 1024, 1024, ShadingMode::Phong);
        let auto = render(&scene, 1024, 1024, auto_by_ops());
        let stats = error_stats(&auto.frame, &phong.frame);
        let evals = auto.counts.exact_evals as f64 / auto.covered_px as f64;
        eprintln!(
            "n = {n}: max {:.3} LSB, NMSE {:.2e}, {evals:.3} exact evaluations per pixel",
            stats.max_err_lsb, stats.nmse
        );
        assert!(
            stats.max_err_lsb <= 0.5,
            "n = {n}: max error {} LSB",
            stats.max_err_lsb
        );
        assert!(
            evals < 0.6,
            "n = {n}: polynomials should replace most exact evaluations"
        );
    }
}

/// With the measured cost model, a scene where nodes cannot beat the vectorised exact
/// shader is shaded exactly: the very image of `phong`, with one evaluation per pixel.
#[test]
fn adaptive_auto_by_measured_cost_falls_back_to_the_exact_image() {
    let mut scene = ortho(icosphere(1.0, 2), 1.1);
    scene.material.n = 20.0;
    let phong = render(&scene, 512, 512, ShadingMode::Phong);
    let auto = render(&scene, 512, 512, ShadingMode::AdaptiveAuto);
    assert_eq!(auto.counts.exact_evals, auto.covered_px as u64);
    assert_eq!(auto.counts.poly_evals, 0);
    assert_eq!(error_stats(&auto.frame, &phong.frame).max_err_lsb, 0.0);
    assert!(auto.frame.r == phong.frame.r && auto.frame.b == phong.frame.b);
}

/// `paper.md` §5: NMSE of the specular intensity (n = 60) on a 512² sphere of radius
/// 240 px, for degree 1/2/3 (set 1) at w = 8, 16, 32. The sphere is a 327k-triangle
/// icosphere with surface runs, so intervals span whole scanlines as on the paper's
/// analytic sphere; the key light comes from the upper left front.
#[test]
fn sphere_specular_nmse_is_within_a_factor_of_three_of_the_paper_table() {
    const PAPER: [(u32, [f64; 3]); 3] = [
        (8, [3.2e-5, 2.2e-8, 4.9e-11]),
        (16, [5.0e-4, 1.4e-6, 1.3e-8]),
        (32, [7.4e-3, 8.0e-5, 3.3e-6]),
    ];
    let mut scene = ortho(icosphere(1.0, 7), 256.0 / 240.0);
    scene.lights = vec![Light::new(Vec3::new(-0.4, 0.5, 1.0), 1.0)];
    scene.material.n = 60.0;
    let shading = |mode, interval| {
        ShadingParams {
            interval,
            record_intensities: true,
            runs: visage_render::raster::RunKind::Surface,
            ..ShadingParams::new(mode)
        }
        .shading()
    };
    let phong = render(&scene, 512, 512, shading(ShadingMode::Phong, 16));
    for (w, paper) in PAPER {
        for (k, mode) in [
            ShadingMode::Linear,
            ShadingMode::Quadratic,
            ShadingMode::Cubic,
        ]
        .into_iter()
        .enumerate()
        {
            let ours = error_stats(
                &render(&scene, 512, 512, shading(mode, w)).frame,
                &phong.frame,
            )
            .nmse_specular;
            eprintln!(
                "w {w} {mode}: specular NMSE {ours:.2e}, paper {:.1e}",
                paper[k]
            );
            if (w, mode) == (8, ShadingMode::Cubic) {
                // 4.9e-11 is below what a tessellated sphere in f32 reaches (~7e-10).
                assert!(ours < 1e-8, "w {w} {mode}: {ours:e}");
                continue;
            }
            let ratio = ours / paper[k];
            assert!(
                (1.0 / 3.0..=3.0).contains(&ratio),
                "w {w} {mode}: {ours:.2e} vs paper {:.1e}",
                paper[k]
            );
        }
    }
}

#[test]
fn per_light_and_coloured_light_polynomials_agree_with_the_summed_fit() {
    let mut scene = ortho(icosphere(1.0, 4), 1.1);
    let phong = render(&scene, 384, 384, ShadingMode::Phong);
    let summed = render(&scene, 384, 384, ShadingMode::Cubic);
    let per_light = render(
        &scene,
        384,
        384,
        ShadingParams {
            per_light: true,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
    );
    let horner = render(
        &scene,
        384,
        384,
        ShadingParams {
            eval: visage_render::shading::Eval::Horner,
            ..ShadingParams::new(ShadingMode::Cubic)
        }
        .shading(),
    );
    assert!(
        error_stats(&horner.frame, &summed.frame).nmse < 1e-10,
        "Horner and forward differences agree"
    );
    let (e_summed, e_per_light) = (
        error_stats(&summed.frame, &phong.frame).nmse,
        error_stats(&per_light.frame, &phong.frame).nmse,
    );
    // A polynomial through summed nodes is the sum of the per-light polynomials.
    assert!(
        error_stats(&per_light.frame, &summed.frame).nmse < 1e-10,
        "{e_summed:e} vs {e_per_light:e}"
    );
    assert!(e_summed > 0.0 && e_summed < 1e-5);
    // Coloured lights fit each channel separately.
    scene.lights = vec![
        Light {
            dir: Vec3::new(-0.4, 0.5, 1.0).normalize(),
            color: Vec3::new(1.0, 0.6, 0.3),
        },
        Light {
            dir: Vec3::new(0.7, 0.1, 0.7).normalize(),
            color: Vec3::new(0.2, 0.3, 0.9),
        },
    ];
    let phong = render(&scene, 384, 384, ShadingMode::Phong);
    let cubic = render(&scene, 384, 384, ShadingMode::Cubic);
    let e = error_stats(&cubic.frame, &phong.frame);
    assert!(
        e.nmse > 0.0 && e.nmse < 1e-5,
        "coloured lights: NMSE {:e}",
        e.nmse
    );
    // Channels differ, so a grey fit would be visibly wrong: the frame is not grey.
    let i = (192 * 384 + 192) as usize;
    assert!((cubic.frame.r[i] - cubic.frame.b[i]).abs() > 0.01);
}

#[test]
fn every_mode_and_option_renders_finite_frames() {
    use visage_render::raster::RunKind;
    use visage_render::shading::{Eval, NodeSet};
    let mut scene = Scene::new(Arc::new(visage_mesh::default_face::default_face()));
    for lights in [1usize, 3, 4] {
        scene.lights = visage_render::Lighting::ThreePoint.lights(None);
        scene.lights.push(Light {
            dir: Vec3::new(0.1, -0.9, 0.4).normalize(),
            color: Vec3::new(0.3, 0.2, 0.1),
        });
        scene.lights.truncate(lights);
        for mode in ShadingMode::ALL {
            for (runs, eval, nodes, per_light, record) in [
                (RunKind::Triangle, Eval::Fd, NodeSet::Set1, false, false),
                (RunKind::Surface, Eval::Horner, NodeSet::Set2, true, true),
                (RunKind::Surface, Eval::Fd, NodeSet::Equispaced, false, true),
                (RunKind::Triangle, Eval::Horner, NodeSet::Set1, true, false),
            ] {
                let shading = ShadingParams {
                    runs,
                    eval,
                    nodes,
                    per_light,
                    record_intensities: record,
                    interval: 4,
                    max_interval: 8,
                    ..ShadingParams::new(mode)
                }
                .shading();
                let r = render(&scene, 61, 47, shading.clone());
                let f = &r.frame;
                assert!(
                    f.r.iter()
                        .chain(&f.g)
                        .chain(&f.b)
                        .all(|v| v.is_finite() && (0.0..=1.0).contains(v)),
                    "{mode} {lights} lights"
                );
                assert!(r.covered_px > 500);
                // The camera inside the head: every triangle is near-clipped or culled.
                let mut inside = scene.clone();
                inside.camera.distance_mm = 5.0;
                let f = render(&inside, 61, 47, shading).frame;
                assert!(f.r.iter().all(|v| v.is_finite()), "{mode} inside the head");
            }
        }
    }
}

/// `adaptive` follows the degree policy per region: cheeks are quadratic by the
/// paper's rule, cubic when overridden.
#[test]
fn adaptive_uses_the_degree_of_each_region() {
    let mut scene = ortho(icosphere(1.0, 3), 1.1);
    scene.labels = Arc::new(vec![4; scene.mesh.vertex_count()]);
    let frame = |s: Shading| render(&scene, 256, 256, s).frame;
    let adaptive = frame(Shading::new(ShadingMode::Adaptive));
    assert!(adaptive.r == frame(Shading::new(ShadingMode::Quadratic)).r);
    let policy = visage_render::shading::DegreePolicy::PAPER
        .with_overrides("cheeks=3")
        .expect("valid");
    let cubic_cheeks = frame(
        ShadingParams {
            policy,
            ..ShadingParams::new(ShadingMode::Adaptive)
        }
        .shading(),
    );
    assert!(cubic_cheeks.r == frame(Shading::new(ShadingMode::Cubic)).r);
    assert!(cubic_cheeks.r != adaptive.r);
}

#[test]
fn on_a_dense_face_surface_runs_keep_the_bound_where_triangle_spans_collapse() {
    // The default face subdivided to 135k triangles: at 1024² a triangle's span is
    // about a pixel, so the paper's intervals collapse; surface runs cross the
    // triangle edges, and the residual of the normals against the node polynomial
    // keeps the error bounded where the normal field kinks at those edges.
    let scene = Scene::new(Arc::new(visage_mesh::shapes::dense_face(2)));
    let phong = render(&scene, 1024, 1024, ShadingMode::Phong);
    let per_px = |r: &visage_render::Renderer| r.counts.exact_evals as f64 / r.covered_px as f64;
    let surface = render(&scene, 1024, 1024, auto_by_ops());
    let triangle = render(
        &scene,
        1024,
        1024,
        ShadingParams {
            runs: visage_render::raster::RunKind::Triangle,
            ..auto_by_ops()
        },
    );
    let stats = error_stats(&surface.frame, &phong.frame);
    let tolerance = auto_by_ops().tolerance_lsb;
    eprintln!(
        "surface runs: max {:.3} LSB, {:.3} exact/px; triangle spans: {:.3} exact/px",
        stats.max_err_lsb,
        per_px(&surface),
        per_px(&triangle)
    );
    // The bound's constants are estimates (`paper.md` §5): a little slack.
    assert!(
        stats.max_err_lsb <= 1.2 * tolerance as f64,
        "max {}",
        stats.max_err_lsb
    );
    assert!(per_px(&surface) < 0.6, "{}", per_px(&surface));
    assert!(per_px(&surface) < 0.6 * per_px(&triangle));
}
