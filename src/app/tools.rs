//! What the tools act on: points of the face picked through the last render's
//! G-buffer, and the measuring tool's points and read-outs.

use glam::{Vec3, Vec4Swizzles};
use visage_core::sculpt::{Sculpt, angle_deg, distance_mm};
use visage_core::{Renderer, Scene};

/// A point on the face: a triangle and barycentric weights, so it stays on the
/// surface as the surface is edited.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    /// Mesh triangle.
    pub triangle: u32,
    /// Weights of its three corners.
    pub weights: Vec3,
}

impl SurfacePoint {
    /// The point under pixel `(x, y)` of `renderer`'s last frame, if the face covers it.
    pub fn at_pixel(renderer: &Renderer, x: u32, y: u32) -> Option<SurfacePoint> {
        let g = &renderer.raster.gbuffer;
        if x >= g.width || y >= g.height {
            return None;
        }
        let i = (y * g.width + x) as usize;
        let setup = renderer.raster.setups.get(*g.setup.get(i)? as usize)?;
        Some(SurfacePoint {
            triangle: setup.triangle,
            weights: setup.barycentrics(x as f32 + 0.5, y as f32 + 0.5),
        })
    }

    /// Its corner with the largest weight.
    pub fn nearest_vertex(&self, sculpt: &Sculpt) -> Option<usize> {
        let t = sculpt.original.triangles.get(self.triangle as usize)?;
        let w = self.weights;
        let k = if w.x >= w.y && w.x >= w.z {
            0
        } else if w.y >= w.z {
            1
        } else {
            2
        };
        Some(t[k] as usize)
    }

    /// Its position on the edited surface, mm (the sculpt's frame).
    pub fn position_mm(&self, sculpt: &Sculpt) -> Option<Vec3> {
        let t = sculpt.original.triangles.get(self.triangle as usize)?;
        let p = sculpt.current_mm();
        let [a, b, c] = [
            p.get(t[0] as usize)?,
            p.get(t[1] as usize)?,
            p.get(t[2] as usize)?,
        ];
        Some(*a * self.weights.x + *b * self.weights.y + *c * self.weights.z)
    }
}

/// Where a model-space point lands in a `width × height` frame of `scene`, in pixels
/// (row 0 at the top), if it is in front of the camera.
pub fn project(scene: &Scene, width: u32, height: u32, model: Vec3) -> Option<[f32; 2]> {
    let clip = scene.clip_from_model(width, height) * model.extend(1.0);
    if clip.w <= 1e-6 {
        return None;
    }
    let ndc = clip.xyz() / clip.w;
    Some([
        (ndc.x * 0.5 + 0.5) * width as f32,
        (0.5 - ndc.y * 0.5) * height as f32,
    ])
}

/// The measuring tool: up to three points; two give a distance, three an angle at the
/// middle one.
#[derive(Clone, Debug, Default)]
pub struct Measurement {
    /// The picked points, in order.
    pub points: Vec<SurfacePoint>,
}

impl Measurement {
    /// Adds a point; a fourth starts a new measurement.
    pub fn add(&mut self, p: SurfacePoint) {
        if self.points.len() >= 3 {
            self.points.clear();
        }
        self.points.push(p);
    }

    /// The read-out: distances between consecutive points (mm) and, with three, the
    /// angle at the second (degrees).
    pub fn read_out(&self, sculpt: &Sculpt) -> (Vec<f32>, Option<f32>) {
        let p: Vec<Vec3> = self
            .points
            .iter()
            .filter_map(|s| s.position_mm(sculpt))
            .collect();
        let distances = p.windows(2).map(|w| distance_mm(w[0], w[1])).collect();
        let angle = (p.len() == 3).then(|| angle_deg(p[0], p[1], p[2]));
        (distances, angle)
    }
}
