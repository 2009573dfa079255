//! The fill rule: closed meshes and fans, from many views, cover no pixel twice on a
//! shared edge and miss none.

use std::sync::Arc;

use glam::Vec2;
use visage_mesh::shapes::{fan, icosphere};
use visage_render::raster::setup_triangles;
use visage_render::{Projection, Scene, View};

const W: u32 = 97;
const H: u32 = 83;

/// Per-pixel counts of front- and back-facing coverage.
fn coverage(scene: &Scene) -> (Vec<u32>, Vec<u32>) {
    let mut front = vec![0; (W * H) as usize];
    let mut back = vec![0; (W * H) as usize];
    for s in setup_triangles(scene, W, H) {
        for y in s.y_first..=s.y_last {
            if let Some((x0, x1)) = s.span(y, W) {
                for x in x0..=x1 {
                    let i = (y as u32 * W + x) as usize;
                    if s.front_facing {
                        front[i] += 1;
                    } else {
                        back[i] += 1;
                    }
                }
            }
        }
    }
    (front, back)
}

fn views() -> Vec<(View, Projection)> {
    let mut v = Vec::new();
    for yaw in [0.0, 13.7, 45.0, 90.0, 151.3, -77.1] {
        for pitch in [-61.0, -5.3, 0.0, 22.2, 74.9] {
            for projection in [Projection::Perspective, Projection::Orthographic] {
                v.push((View::Custom { yaw, pitch }, projection));
            }
        }
    }
    v
}

#[test]
fn closed_sphere_is_covered_exactly_once_from_front_and_back() {
    let mut scene = Scene::new(Arc::new(icosphere(1.0, 3)));
    let mut checked = 0;
    for (view, projection) in views() {
        scene.camera.set_view(view);
        scene.camera.projection = projection;
        let (front, back) = coverage(&scene);
        for i in 0..front.len() {
            // A convex closed surface: every ray through it enters once and leaves once.
            assert!(
                front[i] <= 1,
                "{view} {projection:?}: pixel {i} drawn {} times",
                front[i]
            );
            assert_eq!(
                front[i], back[i],
                "{view} {projection:?}: pixel {i} has a hole or overlap"
            );
            checked += usize::from(front[i] == 1);
        }
    }
    assert!(checked > 1000, "the sphere should cover pixels ({checked})");
}

#[test]
fn fan_covers_its_polygon_exactly() {
    let mesh = fan(1.0, 37);
    let mut scene = Scene::new(Arc::new(mesh.clone()));
    for (view, projection) in views() {
        scene.camera.set_view(view);
        scene.camera.projection = projection;
        let (front, back) = coverage(&scene);
        // The polygon's corners on screen.
        let clip_from_model = scene.clip_from_model(W, H);
        let corners: Vec<Option<Vec2>> = mesh.positions[1..]
            .iter()
            .map(|p| {
                let c = clip_from_model * p.extend(1.0);
                (c.w > 0.0).then(|| {
                    Vec2::new(
                        (c.x / c.w * 0.5 + 0.5) * W as f32,
                        (0.5 - c.y / c.w * 0.5) * H as f32,
                    )
                })
            })
            .collect();
        let Some(corners) = corners.into_iter().collect::<Option<Vec<Vec2>>>() else {
            continue;
        };
        let n = corners.len();
        let area: f32 = (0..n)
            .map(|i| corners[i].perp_dot(corners[(i + 1) % n]))
            .sum();
        for y in 0..H {
            for x in 0..W {
                let i = (y * W + x) as usize;
                let total = front[i] + back[i];
                assert!(total <= 1, "{view}: pixel ({x},{y}) drawn {total} times");
                let p = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                // Signed distance to each edge, positive inside (for either winding).
                let inside_margin = (0..n)
                    .map(|k| {
                        let (a, b) = (corners[k], corners[(k + 1) % n]);
                        (b - a).perp_dot(p - a) * area.signum() / (b - a).length()
                    })
                    .fold(f32::INFINITY, f32::min);
                if inside_margin > 0.01 {
                    assert_eq!(
                        total, 1,
                        "{view}: pixel ({x},{y}) inside the fan was missed"
                    );
                } else if inside_margin < -0.01 {
                    assert_eq!(
                        total, 0,
                        "{view}: pixel ({x},{y}) outside the fan was drawn"
                    );
                }
            }
        }
    }
}
