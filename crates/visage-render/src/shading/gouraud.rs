//! Gouraud shading: exact lighting at the vertices, interpolated across each triangle.

use glam::Vec3;
use rayon::prelude::*;

use super::SurfaceTerms;
use super::fastmath::Power;

/// Per-vertex diffuse and specular intensities (RGB, all lights summed).
pub(crate) fn vertex_intensities(normals: &[Vec3], surface: &SurfaceTerms) -> Vec<(Vec3, Vec3)> {
    normals
        .par_iter()
        .map(|n| {
            let mut diffuse = Vec3::ZERO;
            let mut specular = Vec3::ZERO;
            for light in &surface.lights {
                let ndl = n.dot(light.dir);
                if ndl > 0.0 {
                    diffuse += light.color * ndl;
                    specular += light.color
                        * Power::of(surface.shininess).apply::<false>(n.dot(light.half));
                }
            }
            (diffuse, specular)
        })
        .collect()
}
