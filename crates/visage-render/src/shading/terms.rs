//! The frame-constant lighting terms the shading loops and the Phong unit read.

use glam::Vec3;

use crate::scene::Scene;

/// Most lights a scene may have: the shading loops are specialised per light count.
pub const MAX_LIGHTS: usize = 4;

/// One light as the shading loops need it: constant over the frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LightTerm {
    /// Unit vector toward the light.
    pub dir: Vec3,
    /// Blinn half vector `normalize(L + V)`.
    pub half: Vec3,
    /// Unit vector toward the viewer.
    pub view: Vec3,
    /// `L·V`, for the reflection form.
    pub l_dot_v: f32,
    /// Linear RGB intensity.
    pub color: Vec3,
}

impl LightTerm {
    /// Channel `channel` (0 red, 1 green, 2 blue) of the light as the bit-accurate
    /// Phong unit holds it.
    pub fn phong_light(&self, channel: usize) -> crate::datapath::PhongLight {
        let v = |v: Vec3| v.to_array().map(f64::from);
        crate::datapath::PhongLight {
            dir: v(self.dir),
            half: v(self.half),
            intensity: f64::from(self.color[channel.min(2)]),
        }
    }
}

/// The bit-accurate Phong unit that shades channel `channel` of `lights` (a frame's,
/// or some of them) with shininess `shininess`.
pub fn phong_unit(
    config: &crate::datapath::Config,
    lights: &[LightTerm],
    shininess: f32,
    channel: usize,
) -> crate::datapath::PhongDatapath {
    let lights: Vec<_> = lights.iter().map(|l| l.phong_light(channel)).collect();
    crate::datapath::PhongDatapath::new(config, &lights, f64::from(shininess))
}

/// The frame-constant inputs of shading.
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceTerms {
    /// The lights.
    pub lights: Vec<LightTerm>,
    /// Ambient coefficient.
    pub ka: f32,
    /// Diffuse coefficient.
    pub kd: f32,
    /// Specular coefficient.
    pub ks: f32,
    /// Shininess exponent.
    pub shininess: f32,
    /// Every light is grey (r = g = b): one intensity channel serves all three.
    pub grey: bool,
}

impl SurfaceTerms {
    /// Sum over lights of the brightest channel: what error estimates in LSB scale by.
    pub fn light_sum(&self) -> f32 {
        self.lights.iter().map(|l| l.color.max_element()).sum()
    }

    /// The shading constants of a scene.
    pub fn of(scene: &Scene) -> SurfaceTerms {
        let view = scene.view_dir();
        SurfaceTerms {
            lights: scene
                .lights
                .iter()
                .take(MAX_LIGHTS)
                .map(|l| LightTerm {
                    dir: l.dir,
                    half: (l.dir + view).normalize_or(view),
                    view,
                    l_dot_v: l.dir.dot(view),
                    color: l.color,
                })
                .collect(),
            ka: scene.material.ka,
            kd: scene.material.kd,
            ks: scene.material.ks,
            shininess: scene.material.n,
            grey: scene
                .lights
                .iter()
                .all(|l| l.color.x == l.color.y && l.color.y == l.color.z),
        }
    }
}
