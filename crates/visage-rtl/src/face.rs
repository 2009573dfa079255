//! The intervals of the default face through the `datapath` shading mode, logged as
//! the mode hands them to
//! [`IntervalDatapath::shade`](visage_render::datapath::IntervalDatapath::shade): the
//! top's vectors of a real picture.

use std::sync::{Arc, Mutex};

use visage_face::regions::{MeshContext, regions_of};
use visage_mesh::default_face::default_face;
use visage_render::datapath::Config;
use visage_render::interval::{Eval, NodeSet};
use visage_render::render::Renderer;
use visage_render::shading::{IntervalSink, ShadingMode, ShadingParams, shade_with_sink};
use visage_render::{Frame, Scene};

/// One interval of the `datapath` mode: its node intensities (node order), `k`
/// (`2^k` pixels) and whether it also writes its `t = 1` pixel.
#[derive(Clone, Debug, PartialEq)]
pub struct FaceInterval {
    /// The node set.
    pub set: NodeSet,
    /// Node intensities, as the Phong unit gave them.
    pub nodes: Vec<f32>,
    /// `log2` of the width.
    pub k: u32,
    /// Whether the interval closes its run (writes `2^k + 1` pixels).
    pub closes: bool,
}

/// The `datapath` mode's intervals as it shades them, diffuse and specular each logged
/// as one [`FaceInterval`] (in the threads' order: sort before comparing).
#[derive(Debug, Default)]
pub struct IntervalLog(Mutex<Vec<FaceInterval>>);

impl IntervalLog {
    /// The intervals logged.
    pub fn into_intervals(self) -> Vec<FaceInterval> {
        self.0.into_inner().unwrap_or_default()
    }
}

impl IntervalSink for IntervalLog {
    fn interval(&self, set: NodeSet, nodes: [&[f32]; 2], k: u32, count: usize) {
        let closes = count > 1 << k;
        if let Ok(mut log) = self.0.lock() {
            for n in nodes {
                log.push(FaceInterval {
                    set,
                    nodes: n.to_vec(),
                    k,
                    closes,
                });
            }
        }
    }
}

/// Every interval of the default face (front view, two-point lighting, its committed
/// regions) rendered at `size_px`² in the `datapath` mode with `config`, node set
/// `set` for cubic intervals and `eval` ([`scene_intervals`]).
pub fn face_intervals(
    config: &Config,
    set: NodeSet,
    eval: Eval,
    size_px: u32,
) -> Vec<FaceInterval> {
    let mesh = Arc::new(default_face());
    let mut scene = Scene::new(Arc::clone(&mesh));
    if let Ok((labels, _)) = regions_of(&MeshContext::new(mesh)) {
        scene.labels = Arc::new(labels.into_ids());
    }
    scene_intervals(&scene, config, set, eval, size_px)
}

/// Every interval of `scene` rendered at `size_px`² in the `datapath` mode with
/// `config`, node set `set` for cubic intervals and `eval`; sorted, so the order does
/// not depend on the threads.
pub fn scene_intervals(
    scene: &Scene,
    config: &Config,
    set: NodeSet,
    eval: Eval,
    size_px: u32,
) -> Vec<FaceInterval> {
    let shading = ShadingParams {
        datapath: *config,
        nodes: set,
        eval,
        ..ShadingParams::new(ShadingMode::Datapath)
    }
    .shading();
    let mut renderer = Renderer::default();
    renderer.render(scene, size_px, size_px, &shading);
    let log = IntervalLog::default();
    let mut frame = Frame::new(0, 0, glam::Vec3::ZERO);
    shade_with_sink(&renderer.raster, scene, &shading, &mut frame, Some(&log));
    let mut intervals = log.into_intervals();
    intervals.sort_by(|a, b| {
        let key = |i: &FaceInterval| (i.set as u8, i.k, i.closes);
        key(a).cmp(&key(b)).then_with(|| {
            let bits = |i: &FaceInterval| i.nodes.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            bits(a).cmp(&bits(b))
        })
    });
    intervals
}
