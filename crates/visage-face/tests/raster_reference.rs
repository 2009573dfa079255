//! The rasteriser against a frozen copy of the one it replaced (`reference/`): the
//! same coverage, depth, triangle ids and attributes (the normals as the shader
//! interpolates them), pixel for pixel and bit for bit, on the default face and a
//! subdivided one, from several views, at several sizes.
//! One rasteriser draws each mesh's frames in turn, as the app's does, so what a frame
//! leaves in the reused buffers is checked too.

#[path = "reference/raster_a6dedf4.rs"]
mod reference;

use std::sync::Arc;

use visage_face::regions::default_face_regions;
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;
use visage_mesh::shapes::dense_face;
use visage_render::raster::{NO_TRIANGLE, Raster};
use visage_render::{Projection, Scene, View};

fn assert_same(got: &mut Raster, scene: &Scene, width: u32, height: u32, what: &str) -> usize {
    let want = reference::rasterize(scene, width, height);
    got.rasterize(scene, width, height);
    let g = &got.gbuffer;
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let mut covered = 0;
    for i in 0..(width * height) as usize {
        let (x, y) = (i as u32 % width, i as u32 / width);
        let at = || format!("{what}: pixel ({x}, {y})");
        assert_eq!(g.triangle[i], want.triangle[i], "{} triangle", at());
        assert_eq!(
            g.depth[i].to_bits(),
            want.depth[i].to_bits(),
            "{} depth",
            at()
        );
        if want.triangle[i] == NO_TRIANGLE {
            assert_eq!(g.setup[i], NO_TRIANGLE, "{} setup", at());
            continue;
        }
        covered += 1;
        let setup = got
            .setups
            .get(g.setup[i])
            .expect("a covered pixel has a setup");
        assert_eq!(setup.triangle, want.setups[want.setup[i] as usize].triangle);
        assert_eq!(g.region[i], want.region[i], "{} region", at());
        assert_eq!(g.spec[i].to_bits(), want.spec[i].to_bits(), "{} spec", at());
    }
    // The normals the shader reads, interpolated where it needs them, against the
    // reference's stored planes.
    let band = got.band(&scene.mesh, 0, height);
    let n = (0..(width * height) as usize)
        .map(|i| band.normal(i))
        .collect::<Vec<_>>();
    let [nx, ny, nz] = [0, 1, 2].map(|k| n.iter().map(|v| v[k]).collect::<Vec<_>>());
    for (name, a, b) in [
        ("nx", &nx, &want.nx),
        ("ny", &ny, &want.ny),
        ("nz", &nz, &want.nz),
        ("b1", &g.b1, &want.b1),
        ("b2", &g.b2, &want.b2),
        ("albedo r", &g.albedo_r, &want.albedo[0]),
        ("albedo g", &g.albedo_g, &want.albedo[1]),
        ("albedo b", &g.albedo_b, &want.albedo[2]),
    ] {
        let (a, b) = (bits(a), bits(b));
        for i in 0..a.len() {
            if want.triangle[i] != NO_TRIANGLE {
                assert_eq!(a[i], b[i], "{what}: {name} at pixel {i}");
            }
        }
    }
    assert_eq!(g.row_covered, want.row_covered, "{what}: covered extents");
    assert_eq!(g.row_spans, want.row_spans, "{what}: spans per row");
    covered
}

fn views() -> Vec<(&'static str, View, Projection, f32)> {
    vec![
        ("front", View::Front, Projection::Perspective, 1.0),
        (
            "three-quarter",
            View::ThreeQuarterLeft,
            Projection::Perspective,
            1.0,
        ),
        ("left ortho", View::Left, Projection::Orthographic, 1.0),
        (
            "close-up",
            View::Custom {
                yaw: 20.0,
                pitch: 10.0,
            },
            Projection::Perspective,
            6.0,
        ),
        (
            "from behind",
            View::Custom {
                yaw: 180.0,
                pitch: -30.0,
            },
            Projection::Perspective,
            1.0,
        ),
    ]
}

fn check_mesh(mesh: Mesh, labels: Option<Vec<u8>>, sizes: &[(u32, u32)]) {
    let mut scene = Scene::new(Arc::new(mesh));
    if let Some(labels) = labels {
        scene.labels = Arc::new(labels);
    }
    let mut checked = 0;
    let mut raster = Raster::default();
    for &(w, h) in sizes {
        for cull in [false, true] {
            for (name, view, projection, zoom) in views() {
                scene.camera.set_view(view);
                scene.camera.projection = projection;
                scene.cull_backfaces = cull;
                let mut s = scene.clone();
                if zoom > 1.0 {
                    // Close enough that triangles reach past the guard band and get clipped.
                    s.zoom_to_centre(zoom);
                }
                let what = format!("{name} {w}×{h} cull {cull}");
                checked += assert_same(&mut raster, &s, w, h, &what);
            }
        }
    }
    assert!(checked > 10_000, "only {checked} covered pixels compared");
}

#[test]
fn matches_the_reference_on_the_default_face() {
    let mesh = default_face();
    let labels = default_face_regions(&mesh).map(|(l, _)| l.into_ids());
    check_mesh(mesh, labels, &[(256, 256), (640, 480), (97, 301)]);
}

#[test]
fn matches_the_reference_on_a_subdivided_face() {
    // 135k triangles: at 384² most are a pixel or smaller, the dense-scan case.
    check_mesh(dense_face(2), None, &[(384, 384), (1024, 200)]);
}

#[test]
fn matches_the_reference_when_clipped_at_the_near_plane() {
    let mut scene = Scene::new(Arc::new(default_face()));
    // The camera inside the head: many triangles cross the near plane.
    scene.camera.distance_mm *= 0.05;
    let covered = assert_same(
        &mut Raster::default(),
        &scene,
        200,
        150,
        "camera inside the head",
    );
    assert!(covered > 0);
}

#[test]
fn matches_the_reference_between_textured_and_plain_surfaces() {
    // One rasteriser, as in the app: a plain face, whose albedo and specular planes it
    // fills once and then leaves, a textured scan that writes them per pixel, the scan
    // without its maps, the plain face again.
    let assets = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/assets");
    let lps = assets.join("scans/leeperrysmith/LeePerrySmith.obj");
    if !lps.exists() {
        eprintln!(
            "skipped: the textured Lee Perry-Smith scan is not at {}",
            lps.display()
        );
        return;
    }
    let scan = Mesh::load(&lps).expect("the scan loads");
    assert!(
        scan.materials.iter().any(|m| m.albedo.is_some()),
        "the scan has an albedo map"
    );
    let face = Scene::new(Arc::new(default_face()));
    let textured = Scene::new(Arc::new(scan));
    let mut plain = textured.clone();
    plain.material.use_maps = false;
    let mut raster = Raster::default();
    for (what, scene) in [
        ("plain face", &face),
        ("textured scan", &textured),
        ("scan without maps", &plain),
        ("plain face again", &face),
        ("textured scan again", &textured),
    ] {
        assert!(assert_same(&mut raster, scene, 320, 320, what) > 10_000);
    }
}
