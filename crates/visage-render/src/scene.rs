//! What is drawn and how it is seen: mesh placement, orbit camera, lights, material.
//!
//! Conventions (see `design.md`): right-handed, +Y up, the face looks toward +Z; world
//! units are millimetres; lights are directional and the viewer is at infinity for
//! shading, so `H = normalize(L + V)` is constant per light and frame.

use std::fmt;
use std::str::FromStr;
use std::sync::Arc;

use glam::{Mat3, Mat4, Vec3, Vec4};
use serde::{Deserialize, Serialize};

use visage_mesh::Mesh;

/// Perspective or orthographic projection of the geometry.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Projection {
    /// Pinhole camera with a vertical field of view.
    #[default]
    Perspective,
    /// Parallel projection; the view height matches the perspective view at the target.
    Orthographic,
}

/// An orbit camera around a target point, in world millimetres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// The point the camera looks at and orbits around.
    pub target: Vec3,
    /// Rotation about +Y, degrees; 0 looks at the face from the front (+Z).
    pub yaw_deg: f32,
    /// Elevation, degrees; positive looks from above.
    pub pitch_deg: f32,
    /// Distance from the target, mm.
    pub distance_mm: f32,
    /// Vertical field of view, degrees.
    pub fov_y_deg: f32,
    /// Projection kind.
    pub projection: Projection,
    /// Radius of the scene around the target, mm; sets the near and far planes.
    pub scene_radius_mm: f32,
}

impl Camera {
    /// A front-view camera that frames a sphere of `radius_mm` around `center`.
    pub fn framing(center: Vec3, radius_mm: f32) -> Camera {
        let fov_y_deg: f32 = 30.0;
        let half = (fov_y_deg.to_radians() * 0.5).sin();
        Camera {
            target: center,
            yaw_deg: 0.0,
            pitch_deg: 0.0,
            distance_mm: radius_mm * 1.05 / half,
            fov_y_deg,
            projection: Projection::Perspective,
            scene_radius_mm: radius_mm,
        }
    }

    /// Unit vector from the target toward the camera.
    pub fn view_dir(&self) -> Vec3 {
        let (yaw, pitch) = (self.yaw_deg.to_radians(), self.pitch_deg.to_radians());
        Vec3::new(
            yaw.sin() * pitch.cos(),
            pitch.sin(),
            yaw.cos() * pitch.cos(),
        )
    }

    /// The camera position in world space.
    pub fn eye(&self) -> Vec3 {
        self.target + self.view_dir() * self.distance_mm
    }

    /// World to camera (view) transform.
    pub fn camera_from_world(&self) -> Mat4 {
        let forward = -self.view_dir();
        let up = if forward.cross(Vec3::Y).length_squared() < 1e-8 {
            Vec3::Z
        } else {
            Vec3::Y
        };
        look_at(self.eye(), self.target, up)
    }

    /// Height of the view at the target's distance, mm (what a pixel row spans there:
    /// this over the image height in pixels is mm per pixel).
    pub fn view_height_mm(&self) -> f32 {
        2.0 * self.distance_mm * (self.fov_y_deg.to_radians() * 0.5).tan()
    }

    /// Camera to clip transform, clip z in [0, 1] (`zero_to_one`).
    pub fn clip_from_camera(&self, aspect: f32) -> Mat4 {
        let radius = self.scene_radius_mm.max(1e-3);
        let near = (self.distance_mm - 2.0 * radius)
            .max(self.distance_mm * 0.02)
            .max(1e-3);
        let far = self.distance_mm + 4.0 * radius;
        match self.projection {
            Projection::Perspective => perspective(self.fov_y_deg.to_radians(), aspect, near, far),
            Projection::Orthographic => {
                let half_h = 0.5 * self.view_height_mm();
                let half_w = half_h * aspect;
                orthographic(half_w, half_h, near, far)
            }
        }
    }

    /// World to clip transform for an image of the given aspect ratio (width / height).
    pub fn clip_from_world(&self, aspect: f32) -> Mat4 {
        self.clip_from_camera(aspect) * self.camera_from_world()
    }

    /// Turns the camera to a named view, keeping target and distance.
    pub fn set_view(&mut self, view: View) {
        let (yaw, pitch) = view.yaw_pitch_deg();
        self.yaw_deg = yaw;
        self.pitch_deg = pitch;
    }
}

/// Right-handed view matrix: camera at `eye` looking at `target`.
fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Mat4 {
    let f = (target - eye).normalize();
    let s = f.cross(up).normalize();
    let u = s.cross(f);
    Mat4::from_cols(
        Vec4::new(s.x, u.x, -f.x, 0.0),
        Vec4::new(s.y, u.y, -f.y, 0.0),
        Vec4::new(s.z, u.z, -f.z, 0.0),
        Vec4::new(-s.dot(eye), -u.dot(eye), f.dot(eye), 1.0),
    )
}

/// Right-handed perspective projection with clip z in [0, 1] (near → 0, far → 1).
fn perspective(fov_y: f32, aspect: f32, near: f32, far: f32) -> Mat4 {
    let f = 1.0 / (0.5 * fov_y).tan();
    let r = far / (near - far);
    Mat4::from_cols(
        Vec4::new(f / aspect, 0.0, 0.0, 0.0),
        Vec4::new(0.0, f, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, -1.0),
        Vec4::new(0.0, 0.0, r * near, 0.0),
    )
}

/// Right-handed symmetric orthographic projection with clip z in [0, 1].
fn orthographic(half_w: f32, half_h: f32, near: f32, far: f32) -> Mat4 {
    let r = 1.0 / (near - far);
    Mat4::from_cols(
        Vec4::new(1.0 / half_w, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 1.0 / half_h, 0.0, 0.0),
        Vec4::new(0.0, 0.0, r, 0.0),
        Vec4::new(0.0, 0.0, r * near, 1.0),
    )
}

/// Named camera directions, or any yaw and pitch in degrees.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum View {
    /// Facing the face.
    Front,
    /// The subject's left profile (camera at +X).
    Left,
    /// The subject's right profile (camera at −X).
    Right,
    /// Halfway between front and left.
    ThreeQuarterLeft,
    /// Halfway between front and right.
    ThreeQuarterRight,
    /// Any direction: yaw and pitch in degrees.
    Custom {
        /// Degrees about +Y.
        yaw: f32,
        /// Degrees of elevation.
        pitch: f32,
    },
}

impl View {
    /// The named views, in menu order.
    pub const NAMED: [View; 5] = [
        View::Front,
        View::Left,
        View::Right,
        View::ThreeQuarterLeft,
        View::ThreeQuarterRight,
    ];

    /// Yaw and pitch of this view, degrees.
    pub fn yaw_pitch_deg(self) -> (f32, f32) {
        match self {
            View::Front => (0.0, 0.0),
            View::Left => (90.0, 0.0),
            View::Right => (-90.0, 0.0),
            View::ThreeQuarterLeft => (45.0, 0.0),
            View::ThreeQuarterRight => (-45.0, 0.0),
            View::Custom { yaw, pitch } => (yaw, pitch),
        }
    }
}

impl fmt::Display for View {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            View::Front => f.write_str("front"),
            View::Left => f.write_str("left"),
            View::Right => f.write_str("right"),
            View::ThreeQuarterLeft => f.write_str("three-quarter-left"),
            View::ThreeQuarterRight => f.write_str("three-quarter-right"),
            View::Custom { yaw, pitch } => write!(f, "{yaw},{pitch}"),
        }
    }
}

impl FromStr for View {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match s {
            "front" => View::Front,
            "left" => View::Left,
            "right" => View::Right,
            "three-quarter-left" => View::ThreeQuarterLeft,
            "three-quarter-right" => View::ThreeQuarterRight,
            other => {
                let parts: Vec<&str> = other.split(',').collect();
                let angles: Option<Vec<f32>> = (parts.len() == 2)
                    .then(|| parts.iter().map(|p| p.trim().parse::<f32>().ok()).collect())
                    .flatten();
                match angles.as_deref() {
                    Some([yaw, pitch]) if yaw.is_finite() && pitch.is_finite() => View::Custom {
                        yaw: *yaw,
                        pitch: pitch.clamp(-89.0, 89.0),
                    },
                    _ => {
                        return Err(format!(
                            "unknown view '{other}': use front, left, right, three-quarter-left, three-quarter-right or YAW,PITCH in degrees"
                        ));
                    }
                }
            }
        })
    }
}

/// A directional light.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Light {
    /// Unit vector toward the light, world space.
    pub dir: Vec3,
    /// Linear RGB intensity.
    pub color: Vec3,
}

impl Light {
    /// A light from direction `toward_light` (normalised here) with grey intensity.
    pub fn new(toward_light: Vec3, intensity: f32) -> Light {
        Light {
            dir: toward_light.normalize_or(Vec3::Z),
            color: Vec3::splat(intensity),
        }
    }
}

/// Standard light rigs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Lighting {
    /// Key light from the upper left front and a weak fill from the right.
    #[default]
    TwoPoint,
    /// Key, fill and a rim light from behind.
    ThreePoint,
}

impl Lighting {
    /// The lights of this rig; `key_dir` replaces the key light's direction when given.
    pub fn lights(self, key_dir: Option<Vec3>) -> Vec<Light> {
        let key = Light::new(key_dir.unwrap_or(Vec3::new(-0.45, 0.5, 1.0)), 0.95);
        let fill = Light::new(Vec3::new(0.8, 0.05, 0.6), 0.3);
        match self {
            Lighting::TwoPoint => vec![key, fill],
            Lighting::ThreePoint => vec![key, fill, Light::new(Vec3::new(0.3, 0.7, -1.0), 0.45)],
        }
    }
}

/// Phong material constants; albedo and specular maps multiply `albedo` and `ks`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    /// Ambient coefficient.
    pub ka: f32,
    /// Diffuse coefficient.
    pub kd: f32,
    /// Specular coefficient.
    pub ks: f32,
    /// Shininess exponent n.
    pub n: f32,
    /// Constant albedo, linear RGB (used where the mesh has no colour map).
    pub albedo: Vec3,
    /// Sample the mesh's albedo and specular maps when it has them.
    pub use_maps: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            ka: 0.08,
            kd: 0.85,
            ks: 0.25,
            n: 30.0,
            albedo: Vec3::new(0.745, 0.412, 0.305),
            use_maps: true,
        }
    }
}

/// Everything needed to draw one picture of a mesh.
#[derive(Clone, Debug)]
pub struct Scene {
    /// The mesh, shared with the app and the sculpt history.
    pub mesh: Arc<Mesh>,
    /// Per-vertex region labels (0 = outside, 1–7 the facial regions; see
    /// [`visage_face::regions`]).
    pub labels: Arc<Vec<u8>>,
    /// File coordinates to world millimetres: centres the mesh and applies its unit.
    pub world_from_model: Mat4,
    /// The camera.
    pub camera: Camera,
    /// Directional lights; shading uses the first [`crate::shading::MAX_LIGHTS`].
    pub lights: Vec<Light>,
    /// Surface material.
    pub material: Material,
    /// Background colour, linear RGB.
    pub background: Vec3,
    /// Skip triangles that face away from the camera.
    pub cull_backfaces: bool,
}

impl Scene {
    /// A scene with the default camera (front view, framing the mesh), two-point
    /// lighting and the default material; all region labels 0.
    pub fn new(mesh: Arc<Mesh>) -> Scene {
        let (lo, hi) = mesh.bounds();
        let center = (lo + hi) * 0.5;
        let world_from_model =
            Mat4::from_scale(Vec3::splat(mesh.unit_mm)) * Mat4::from_translation(-center);
        let radius_mm = mesh
            .positions
            .iter()
            .map(|p| (*p - center).length())
            .fold(0.0f32, f32::max)
            * mesh.unit_mm;
        let labels = Arc::new(vec![0; mesh.vertex_count()]);
        Scene {
            mesh,
            labels,
            world_from_model,
            camera: Camera::framing(Vec3::ZERO, radius_mm.max(1e-3)),
            lights: Lighting::TwoPoint.lights(None),
            material: Material::default(),
            background: Vec3::new(0.02, 0.022, 0.026),
            cull_backfaces: false,
        }
    }

    /// Model to world transform of normals: the inverse transpose of
    /// `world_from_model`'s 3×3 part (every renderer lights world-space normals).
    pub fn normal_from_model(&self) -> Mat3 {
        Mat3::from_mat4(self.world_from_model).inverse().transpose()
    }

    /// Model to clip transform for an image of the given size.
    pub fn clip_from_model(&self, width: u32, height: u32) -> Mat4 {
        self.camera
            .clip_from_world(width as f32 / height.max(1) as f32)
            * self.world_from_model
    }

    /// Where a model-space point lands in a `width × height` image, in pixels (row 0 at
    /// the top, the rasteriser's convention), if it is in front of the camera.
    pub fn pixel_of(&self, model: Vec3, width: u32, height: u32) -> Option<[f32; 2]> {
        let clip = self.clip_from_model(width, height) * model.extend(1.0);
        if clip.w <= 1e-6 {
            return None;
        }
        Some([
            (clip.x / clip.w * 0.5 + 0.5) * width as f32,
            (0.5 - clip.y / clip.w * 0.5) * height as f32,
        ])
    }

    /// Unit vector toward the viewer, constant over the image (viewer at infinity).
    pub fn view_dir(&self) -> Vec3 {
        self.camera.view_dir()
    }

    /// Moves the camera `factor`× closer to the surface point under the image centre
    /// (found by rasterising a small probe image), for close-ups. Returns that point, or
    /// `None` (and only scales the distance) when the centre shows background.
    pub fn zoom_to_centre(&mut self, factor: f32) -> Option<Vec3> {
        const PROBE: u32 = 65;
        let raster = crate::raster::rasterize(self, PROBE, PROBE);
        let centre = (PROBE / 2 * PROBE + PROBE / 2) as usize;
        let depth = raster.gbuffer.depth[centre];
        let hit = depth.is_finite().then(|| {
            let world_from_clip = self.camera.clip_from_world(1.0).inverse();
            world_from_clip.project_point3(Vec3::new(0.0, 0.0, depth))
        });
        if let Some(point) = hit {
            self.camera.distance_mm = (self.camera.eye() - point).length();
            self.camera.target = point;
        }
        self.camera.distance_mm /= factor.max(1e-3);
        hit
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_parse_and_print() {
        for v in View::NAMED {
            assert_eq!(v.to_string().parse::<View>(), Ok(v));
        }
        assert_eq!(
            "30,-10".parse::<View>(),
            Ok(View::Custom {
                yaw: 30.0,
                pitch: -10.0
            })
        );
        assert!("sideways".parse::<View>().is_err());
        assert!("1,2,3".parse::<View>().is_err());
    }

    #[test]
    fn left_view_looks_at_the_subjects_left_side() {
        let mut cam = Camera::framing(Vec3::ZERO, 100.0);
        cam.set_view(View::Left);
        assert!(cam.eye().x > 0.0 && cam.eye().z.abs() < 1e-3);
    }

    #[test]
    fn projections_map_near_to_zero_and_far_to_one() {
        for m in [
            perspective(0.5, 1.5, 2.0, 50.0),
            orthographic(3.0, 2.0, 2.0, 50.0),
        ] {
            let near = m * Vec4::new(0.0, 0.0, -2.0, 1.0);
            let far = m * Vec4::new(0.0, 0.0, -50.0, 1.0);
            assert!((near.z / near.w).abs() < 1e-6);
            assert!((far.z / far.w - 1.0).abs() < 1e-6);
        }
        let view = look_at(Vec3::new(0.0, 0.0, 10.0), Vec3::ZERO, Vec3::Y);
        let p = view * Vec4::new(1.0, 2.0, 0.0, 1.0);
        assert!((p - Vec4::new(1.0, 2.0, -10.0, 1.0)).length() < 1e-6);
    }
}

/// Enough of a scene for another renderer to draw the same picture (the `scene`
/// object of the JSON reports). Matrices are row-major: `clip = M · [x, y, z, 1]`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SceneDescription {
    /// World to clip, row-major.
    pub clip_from_world: [[f32; 4]; 4],
    /// Clip-space depth convention: `"zero_to_one"`.
    pub clip_z: &'static str,
    /// File coordinates to world millimetres, row-major.
    pub world_from_model: [[f32; 4]; 4],
    /// Directional lights, `dir` toward the light in world space.
    pub lights: Vec<Light>,
    /// Unit vector toward the viewer (viewer at infinity for shading).
    pub view_dir: Vec3,
    /// Material constants.
    pub material: MaterialDescription,
    /// Background, linear RGB.
    pub background: Vec3,
    /// Image row 0 is the top, pixel centres at +0.5.
    pub pixel_convention: &'static str,
}

/// The material part of a [`SceneDescription`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct MaterialDescription {
    /// Ambient coefficient.
    pub ka: f32,
    /// Diffuse coefficient.
    pub kd: f32,
    /// Specular coefficient.
    pub ks: f32,
    /// Shininess exponent.
    pub n: f32,
    /// Constant albedo, linear RGB.
    pub albedo: Vec3,
}

impl Scene {
    /// Describes the scene as drawn at `width × height`.
    pub fn describe(&self, width: u32, height: u32) -> SceneDescription {
        let row_major = |m: Mat4| m.transpose().to_cols_array_2d();
        SceneDescription {
            clip_from_world: row_major(
                self.camera
                    .clip_from_world(width as f32 / height.max(1) as f32),
            ),
            clip_z: "zero_to_one",
            world_from_model: row_major(self.world_from_model),
            lights: self.lights.clone(),
            view_dir: self.view_dir(),
            material: MaterialDescription {
                ka: self.material.ka,
                kd: self.material.kd,
                ks: self.material.ks,
                n: self.material.n,
                albedo: self.material.albedo,
            },
            background: self.background,
            pixel_convention: "row 0 is the top; pixel centres at +0.5",
        }
    }
}
