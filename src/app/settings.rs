//! The settings that persist between runs: shading, view, tools and export choices.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use visage_render::ShadingMode;
use visage_render::shading::ShadingParams;

use super::ViewKind;

/// What a left drag in the viewport does.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ToolKind {
    /// Orbit the camera.
    Orbit,
    /// Paint the selected region.
    PaintRegion,
    /// Sculpt with the brush.
    Sculpt,
    /// Measure distances and angles between picked points.
    Measure,
    /// Drag the landmarks: the segmentation's (the regions follow) or the
    /// anthropometric ones (placed by hand).
    Landmarks,
    /// Click a pixel to inspect its interval and the datapath.
    Inspect,
}

impl ToolKind {
    /// Every tool, in panel order.
    pub const ALL: [ToolKind; 6] = [
        ToolKind::Orbit,
        ToolKind::PaintRegion,
        ToolKind::Sculpt,
        ToolKind::Measure,
        ToolKind::Landmarks,
        ToolKind::Inspect,
    ];

    /// Its label.
    pub fn label(self) -> &'static str {
        match self {
            ToolKind::Orbit => "Orbit",
            ToolKind::PaintRegion => "Paint regions",
            ToolKind::Sculpt => "Sculpt",
            ToolKind::Measure => "Measure",
            ToolKind::Landmarks => "Landmarks",
            ToolKind::Inspect => "Inspect pixel",
        }
    }
}

/// Which landmarks the landmark tool drags.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum LandmarkSet {
    /// The segmentation's: the regions are segmented again from them.
    Regions,
    /// Farkas's anthropometric ones: a dragged one is placed by hand.
    Farkas,
}

/// How the before/after view compares.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Compare {
    /// Original left of the divider, edited right.
    Split,
    /// The original only (B toggles).
    Before,
    /// The edited face only (B toggles).
    After,
}

/// Which renderer draws the viewport.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
pub enum RendererChoice {
    /// The GPU renderer on a real GPU, the core's CPU renderer on a CPU adapter
    /// (lavapipe, llvmpipe, WARP), where the core is the faster.
    #[default]
    Auto,
    /// The GPU renderer whatever the adapter.
    Gpu,
    /// The core's CPU renderer, the reference.
    Cpu,
}

impl RendererChoice {
    /// Every choice, in menu order.
    pub const ALL: [RendererChoice; 3] = [
        RendererChoice::Auto,
        RendererChoice::Gpu,
        RendererChoice::Cpu,
    ];

    /// Its label.
    pub fn label(self) -> &'static str {
        match self {
            RendererChoice::Auto => "Auto",
            RendererChoice::Gpu => "GPU",
            RendererChoice::Cpu => "CPU reference",
        }
    }
}

/// Settings that persist between runs.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The shading mode and its parameters.
    pub shading: ShadingParams,
    /// What the viewport shows.
    pub view: ViewKind,
    /// Split position, 0–1 from the left.
    pub split: f32,
    /// Recently opened files, newest first.
    pub recent: Vec<PathBuf>,
    /// The active tool.
    pub tool: ToolKind,
    /// The region the paint tool paints.
    pub paint_region: visage_face::regions::Region,
    /// Brush radius, mm.
    pub brush_radius_mm: f32,
    /// Paint the mirror image too.
    pub mirror: bool,
    /// A click fills the connected patch instead of painting a disc.
    pub paint_fill: bool,
    /// The sculpt brush.
    pub brush: visage_face::sculpt::Brush,
    /// Regions the region view leaves untinted, by id.
    pub hidden_regions: [bool; 8],
    /// Screenshot size (`None`: the viewport's own).
    pub export_size: Option<[u32; 2]>,
    /// Burn the timing overlay and the simulation label into screenshots.
    pub export_overlays: bool,
    /// Show the timing overlay in the viewport.
    pub show_timing: bool,
    /// Split or toggle in the before/after view.
    pub compare: Compare,
    /// The mode M toggles with exact Phong: the last other mode chosen.
    pub toggle_mode: ShadingMode,
    /// Which renderer draws the viewport.
    pub renderer: RendererChoice,
    /// Show the anthropometric landmarks over the face.
    pub show_anthro: bool,
    /// Which landmarks the landmark tool drags.
    pub landmark_set: LandmarkSet,
    /// Show the measurement window.
    pub show_measurements: bool,
    /// The asymmetry map's range, ± mm.
    pub asymmetry_range_mm: f32,
    /// Show the distance-to-scan window (while a comparison is loaded).
    pub show_scan: bool,
    /// The distance-to-scan map's range, ± mm.
    pub scan_range_mm: f32,
}

impl Settings {
    /// The split position the view is composed with: the divider's, or all before / all
    /// after when the before/after view toggles.
    pub fn effective_split(&self) -> f32 {
        match (self.view, self.compare) {
            (ViewKind::BeforeAfter, Compare::Before) => 1.0,
            (ViewKind::BeforeAfter, Compare::After) => 0.0,
            _ => self.split,
        }
    }

    /// Whether the view has a split divider: the split view, and the before/after view
    /// when it splits.
    pub fn has_divider(&self) -> bool {
        self.view == ViewKind::Split
            || (self.view == ViewKind::BeforeAfter && self.compare == Compare::Split)
    }
}

impl Default for Settings {
    fn default() -> Settings {
        Settings {
            shading: ShadingParams::new(ShadingMode::Cubic),
            view: ViewKind::Image,
            split: 0.5,
            recent: Vec::new(),
            tool: ToolKind::Orbit,
            paint_region: visage_face::regions::Region::Nose,
            brush_radius_mm: 8.0,
            mirror: true,
            paint_fill: false,
            brush: visage_face::sculpt::Brush {
                strength: 0.3,
                mirror: true,
                ..visage_face::sculpt::Brush::new(visage_face::sculpt::Tool::Inflate)
            },
            hidden_regions: [false; 8],
            export_size: None,
            export_overlays: true,
            show_timing: true,
            compare: Compare::Split,
            toggle_mode: ShadingMode::Cubic,
            renderer: RendererChoice::Auto,
            show_anthro: false,
            landmark_set: LandmarkSet::Regions,
            show_measurements: false,
            asymmetry_range_mm: 5.0,
            show_scan: false,
            scan_range_mm: 5.0,
        }
    }
}
