//! Shading modes: fill a [`Frame`](crate::frame::Frame) from a rasterised G-buffer.
//!
//! Every mode produces per-pixel diffuse and specular intensities (all lights summed),
//! combined with the albedo and specular map sampled per pixel, so only the
//! intensities are approximated. The exact modes fuse both steps in one loop; the
//! polynomial modes (`interp`) shade interval nodes exactly and fill the pixels between.
//!
//! The settings (`settings`: the modes and what each reads) are apart from the
//! executors (`execute`: a band, a stored raster, a frame reported to an interval
//! sink) and the frame-constant lighting terms (`terms`).

mod auto;
mod counters;
mod exact;
mod execute;
pub mod fastmath;
mod gouraud;
pub mod inspect;
mod interp;
mod nodes;
mod plan;
mod planner;
mod settings;
mod terms;

pub use crate::interval::{Eval, NodeSet};
pub use auto::{AutoCost, EXACT_RUN_PX, PlanCosts, interval_error};
pub use counters::{CostModel, OpCounts};
pub use exact::Lobe;
pub use execute::{IntervalSink, ShadeContext, shade, shade_band, shade_with_sink};
pub use plan::Fill;
pub use planner::fixed_set;
pub use settings::{
    AutoParams, Degree, DegreePolicy, ExactMode, Family, FixedDegree, Polynomial, Shading,
    ShadingMode, ShadingParams,
};
pub use terms::{LightTerm, MAX_LIGHTS, SurfaceTerms, phong_unit};
