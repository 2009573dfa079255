//! Points on the face and the measuring tool: a triangle and barycentric weights stay
//! on the surface as it is edited, so a measurement can be read on the edited and on
//! the original face.

use glam::Vec3;
use serde::{Deserialize, Serialize};

use super::{Sculpt, angle_deg, distance_mm};
use visage_render::raster::Raster;

/// A point on the face: a triangle and barycentric weights, so it stays on the
/// surface as the surface is edited.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct FacePoint {
    /// Mesh triangle.
    pub triangle: u32,
    /// Weights of its three corners.
    pub weights: Vec3,
}

impl FacePoint {
    /// The point under pixel `(x, y)` of a rasterised frame, if the face covers it.
    pub fn at_pixel(raster: &Raster, x: u32, y: u32) -> Option<FacePoint> {
        let g = &raster.gbuffer;
        if x >= g.width || y >= g.height {
            return None;
        }
        let i = (y * g.width + x) as usize;
        let setup = raster.setups.get(*g.setup.get(i)?)?;
        Some(FacePoint {
            triangle: setup.triangle,
            weights: setup.barycentrics(x as f32 + 0.5, y as f32 + 0.5),
        })
    }

    /// The point at vertex `v` (a corner of its first triangle), if `v` is on a
    /// triangle.
    pub fn at_vertex(sculpt: &Sculpt, v: usize) -> Option<FacePoint> {
        if v >= sculpt.vertex_count() {
            return None;
        }
        let &triangle = sculpt.topology().triangles_around(v).first()?;
        let corners = sculpt.original().triangles.get(triangle as usize)?;
        let mut weights = Vec3::ZERO;
        weights[corners.iter().position(|&u| u as usize == v)?] = 1.0;
        Some(FacePoint { triangle, weights })
    }

    /// Its corner with the largest weight.
    pub fn nearest_vertex(&self, sculpt: &Sculpt) -> Option<usize> {
        let t = sculpt.original().triangles.get(self.triangle as usize)?;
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
        self.on(sculpt.current_mm(), sculpt)
    }

    /// Its position on the original surface, mm.
    pub fn original_mm(&self, sculpt: &Sculpt) -> Option<Vec3> {
        self.on(sculpt.original_mm(), sculpt)
    }

    fn on(&self, p: &[Vec3], sculpt: &Sculpt) -> Option<Vec3> {
        let t = sculpt.original().triangles.get(self.triangle as usize)?;
        let [a, b, c] = [
            p.get(t[0] as usize)?,
            p.get(t[1] as usize)?,
            p.get(t[2] as usize)?,
        ];
        Some(*a * self.weights.x + *b * self.weights.y + *c * self.weights.z)
    }
}

/// The measuring tool: up to three points; two give a distance, three an angle at the
/// middle one.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Measurement {
    /// The picked points, in order.
    pub points: Vec<FacePoint>,
}

impl FacePoint {
    /// Whether it names a triangle of `sculpt`'s mesh with finite weights (a point read
    /// from a file may not).
    pub fn fits(&self, sculpt: &Sculpt) -> bool {
        (self.triangle as usize) < sculpt.original().triangles.len() && self.weights.is_finite()
    }
}

impl Measurement {
    /// Adds a point; a fourth starts a new measurement.
    pub fn add(&mut self, p: FacePoint) {
        if self.points.len() >= 3 {
            self.points.clear();
        }
        self.points.push(p);
    }

    /// The read-out on the edited face: distances between consecutive points (mm) and,
    /// with three, the angle at the second (degrees).
    pub fn read_out(&self, sculpt: &Sculpt) -> (Vec<f32>, Option<f32>) {
        self.read_out_with(|s| s.position_mm(sculpt))
    }

    /// The same read-out on the original face (before the edit).
    pub fn read_out_original(&self, sculpt: &Sculpt) -> (Vec<f32>, Option<f32>) {
        self.read_out_with(|s| s.original_mm(sculpt))
    }

    fn read_out_with(
        &self,
        position: impl Fn(&FacePoint) -> Option<Vec3>,
    ) -> (Vec<f32>, Option<f32>) {
        let p: Vec<Vec3> = self.points.iter().filter_map(position).collect();
        let distances = p.windows(2).map(|w| distance_mm(w[0], w[1])).collect();
        let angle = (p.len() == 3).then(|| angle_deg(p[0], p[1], p[2]));
        (distances, angle)
    }
}
