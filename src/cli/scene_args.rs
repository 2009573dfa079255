//! Scene options shared by every rendering subcommand.

use std::path::PathBuf;
use std::sync::Arc;

use anyhow::{Context, bail};
use clap::Args;
use glam::Vec3;
use visage_face::regions::{LabelFile, Labels, MeshContext, regions_of};
use visage_mesh::Mesh;
use visage_mesh::default_face::default_face;
use visage_render::{Lighting, Scene, View};

/// Mesh, camera, lights and material of a picture.
#[derive(Debug, Args, Clone)]
pub struct SceneArgs {
    /// Mesh file (OBJ, glTF, GLB, PLY, STL); the embedded default face when absent.
    #[arg(long)]
    pub mesh: Option<PathBuf>,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "1024x1024", value_parser = parse_size)]
    pub size: (u32, u32),
    /// Camera direction: front, left, right, three-quarter-left, three-quarter-right, or YAW,PITCH in degrees.
    #[arg(long, default_value = "front")]
    pub view: View,
    /// Light rig: two-point (key + fill) or three-point (key + fill + rim).
    #[arg(long, default_value = "two-point", value_parser = parse_lighting)]
    pub lighting: Lighting,
    /// Move the camera this many times closer to the surface under the image centre.
    #[arg(long, default_value_t = 1.0)]
    pub zoom: f32,
    /// Direction toward the key light, X,Y,Z in world space.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub light: Option<Vec3>,
    /// Shininess exponent n.
    #[arg(long)]
    pub shininess: Option<f32>,
    /// Ignore the mesh's albedo and specular maps (constant albedo).
    #[arg(long)]
    pub no_textures: bool,
    /// Constant albedo, linear R,G,B in [0, 1].
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub albedo: Option<Vec3>,
    /// Material coefficients KA,KD,KS.
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub material: Option<Vec3>,
    /// Background colour, linear R,G,B in [0, 1].
    #[arg(long, value_parser = parse_vec3, allow_hyphen_values = true)]
    pub background: Option<Vec3>,
    /// Orthographic instead of perspective projection.
    #[arg(long)]
    pub orthographic: bool,
    /// Skip triangles facing away from the camera.
    #[arg(long)]
    pub cull: bool,
    /// Millimetres per mesh unit (overrides the guess from the head's size).
    #[arg(long)]
    pub unit_mm: Option<f32>,
    /// Region labels (`*.regions.json`); without it the default face uses its
    /// committed labels and other meshes are segmented automatically.
    #[arg(long)]
    pub regions: Option<std::path::PathBuf>,
    /// Worker threads (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
}

impl SceneArgs {
    /// Loads the mesh and builds the scene the options describe, labelled by the
    /// regions the options give.
    pub fn scene(&self) -> anyhow::Result<Scene> {
        let context = self.context()?;
        let labels = self.labels(&context)?;
        self.scene_of(Arc::clone(context.mesh()), labels)
    }

    /// Loads the mesh (with `--unit-mm`) and builds its topology and index, once for
    /// everything the command does with it.
    pub fn context(&self) -> anyhow::Result<Arc<MeshContext>> {
        let mut mesh = match &self.mesh {
            Some(path) => Mesh::load(path)?,
            None => default_face(),
        };
        for warning in &mesh.stats.warnings {
            eprintln!("warning: {}: {warning}", mesh.source);
        }
        if let Some(unit) = self.unit_mm {
            if !(unit.is_finite() && unit > 0.0) {
                bail!("--unit-mm must be a positive number, got {unit}");
            }
            mesh.unit_mm = unit;
        }
        Ok(MeshContext::new(Arc::new(mesh)))
    }

    /// The regions of `context`'s mesh: `--regions`, else the committed labels of the
    /// default face or an automatic segmentation (`None`, with a warning, when there is
    /// no face to segment).
    pub fn labels(&self, context: &MeshContext) -> anyhow::Result<Option<Labels>> {
        Ok(match &self.regions {
            Some(path) => Some(LabelFile::load(path, context.mesh())?.0),
            None => match regions_of(context) {
                Ok((labels, _)) => Some(labels),
                Err(e) => {
                    eprintln!(
                        "warning: {}: no facial regions ({e}); every pixel counts as outside",
                        context.mesh().source
                    );
                    None
                }
            },
        })
    }

    /// The scene of `mesh` with `labels` (`None`: every vertex outside), camera, lights
    /// and material as the options describe.
    pub fn scene_of(&self, mesh: Arc<Mesh>, labels: Option<Labels>) -> anyhow::Result<Scene> {
        let mut scene = Scene::new(mesh);
        if let Some(labels) = labels {
            scene.labels = Arc::new(labels.into_ids());
        }
        scene.camera.set_view(self.view);
        if self.orthographic {
            scene.camera.projection = visage_render::Projection::Orthographic;
        }
        if self.light.is_some_and(|dir| dir.length_squared() == 0.0) {
            bail!("--light must not be the zero vector");
        }
        scene.lights = self.lighting.lights(self.light);
        if !(self.zoom.is_finite() && (1.0..=64.0).contains(&self.zoom)) {
            bail!("--zoom must be between 1 and 64, got {}", self.zoom);
        }
        if self.zoom != 1.0 {
            scene.zoom_to_centre(self.zoom);
        }
        if let Some(n) = self.shininess {
            if !(n.is_finite() && n >= 0.0) {
                bail!("--shininess must be a non-negative number, got {n}");
            }
            scene.material.n = n;
        }
        if self.no_textures {
            scene.material.use_maps = false;
        }
        if let Some(albedo) = self.albedo {
            check_unit_range("--albedo", albedo)?;
            scene.material.albedo = albedo;
        }
        if let Some(k) = self.material {
            check_unit_range("--material", k)?;
            (scene.material.ka, scene.material.kd, scene.material.ks) = (k.x, k.y, k.z);
        }
        if let Some(bg) = self.background {
            check_unit_range("--background", bg)?;
            scene.background = bg;
        }
        scene.cull_backfaces = self.cull;
        Ok(scene)
    }

    /// A thread pool of the requested size.
    pub fn thread_pool(&self) -> anyhow::Result<rayon::ThreadPool> {
        if self.threads == Some(0) {
            bail!("--threads must be at least 1");
        }
        rayon::ThreadPoolBuilder::new()
            .num_threads(self.threads.unwrap_or(0))
            .build()
            .context("cannot start worker threads")
    }
}

fn check_unit_range(flag: &str, v: Vec3) -> anyhow::Result<()> {
    if v.to_array().iter().all(|c| (0.0..=1.0).contains(c)) {
        Ok(())
    } else {
        bail!(
            "{flag} values must lie in [0, 1], got {},{},{}",
            v.x,
            v.y,
            v.z
        )
    }
}

pub(super) fn parse_lighting(s: &str) -> Result<Lighting, String> {
    match s {
        "two-point" => Ok(Lighting::TwoPoint),
        "three-point" => Ok(Lighting::ThreePoint),
        other => Err(format!(
            "unknown lighting '{other}' (expected two-point or three-point)"
        )),
    }
}

/// Parses `WIDTHxHEIGHT`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let err =
        || format!("size '{s}' must be WIDTHxHEIGHT with each between 1 and 16384, e.g. 1024x1024");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(err)?;
    let w: u32 = w.trim().parse().map_err(|_| err())?;
    let h: u32 = h.trim().parse().map_err(|_| err())?;
    if (1..=16384).contains(&w) && (1..=16384).contains(&h) {
        Ok((w, h))
    } else {
        Err(err())
    }
}

/// Parses `X,Y,Z`.
pub fn parse_vec3(s: &str) -> Result<Vec3, String> {
    let parts: Vec<f32> = s
        .split(',')
        .map(|p| p.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("'{s}' must be three comma-separated numbers, e.g. 0.3,0.5,1"))?;
    match parts.as_slice() {
        [x, y, z] if parts.iter().all(|v| v.is_finite()) => Ok(Vec3::new(*x, *y, *z)),
        _ => Err(format!(
            "'{s}' must be three comma-separated numbers, e.g. 0.3,0.5,1"
        )),
    }
}
