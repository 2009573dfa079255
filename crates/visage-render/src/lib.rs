//! Visage's renderer: the scene, the software rasteriser, every shading mode and the
//! bit-accurate model of the paper's hardware datapath, with the frame metrics and
//! heatmaps that compare them. It knows meshes (`visage-mesh`) but no faces: region ids
//! are plain numbers here, given meaning by `visage-face`.
//!
//! One way through: [`visage_mesh::Mesh`] → [`scene::Scene`] → [`raster`] (G-buffer)
//! → [`shading`] → [`frame::Frame`] → PNG, metrics.

pub mod backend;
pub mod bitmap_font;
pub mod datapath;
pub mod frame;
pub mod frame_metrics;
pub mod heatmap;
pub mod interval;
pub mod picture;
pub mod raster;
pub mod region;
pub mod render;
pub mod scene;
pub mod shading;

pub use frame::{Frame, FramePlanes};
pub use render::{Renderer, render};
pub use scene::{Camera, Light, Lighting, Material, Projection, Scene, View};
pub use shading::{Shading, ShadingMode};
