//! Visage core: meshes, the software rasteriser, every shading mode and the
//! bit-accurate model of the paper's hardware datapath. No GUI dependency: the app and
//! the CLI are thin layers.
//!
//! One way through: file → [`mesh::Mesh`] → [`scene::Scene`] → [`raster`] (G-buffer)
//! → [`shading`] → [`frame::Frame`] → PNG, metrics.

pub mod anthropometry;
pub mod bitmap_font;
pub mod color;
pub mod datapath;
pub mod face;
pub mod frame;
pub mod frame_metrics;
pub mod heatmap;
pub mod interval;
pub mod mesh;
pub mod raster;
pub mod region;
pub mod regions;
pub mod registration;
pub mod render;
pub mod scan_compare;
pub mod scene;
pub mod sculpt;
pub mod session;
pub mod shading;

pub use frame::Frame;
pub use mesh::{Mesh, MeshError};
pub use render::{Renderer, render};
pub use scene::{Camera, Light, Lighting, Material, Projection, Scene, View};
pub use shading::{Shading, ShadingMode};
