//! The polynomial modes on the GPU (`shaders/shade_poly.wgsl`): a pass laying out every
//! row's intervals as the core's planner does, then one shading each interval from its
//! exact nodes.

use bytemuck::{Pod, Zeroable};
use visage_render::shading::fastmath::Power;
use visage_render::shading::{EXACT_RUN_PX, Eval, NodeSet, PlanCosts, SurfaceTerms, fixed_set};
use visage_render::{Shading, ShadingMode};

use crate::gbuffer::entry;
use crate::pass::{GpuScene, PassContext};
use crate::shade::{ShadeLayout, ShadePipeline, ShadeRun, WRITE, buffer_entry};
use crate::timing::{TimedPass, span_writes};

/// `Poly` in `shade_poly.wgsl`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Pod, Zeroable)]
pub(crate) struct PolyUniform {
    region_set: [u32; 8],
    interval: u32,
    eval_fd: u32,
    surface_runs: u32,
    per_light: u32,
    cubic_set: u32,
    max_interval: u32,
    tolerance_lsb: f32,
    light_sum: f32,
    exact_px: f32,
    poly_px: f32,
    node_cost: f32,
    interval_cost: f32,
    plan_px: f32,
    slope_power: f32,
    slope_power_whole: u32,
    exact_run_px: u32,
    reference: u32,
    keep_plan: u32,
    /// To WGSL's size (a multiple of the `vec4` alignment).
    pad: [u32; 2],
}

crate::shaders::wgsl_mirror!(
    PolyUniform,
    "Poly",
    [
        region_set,
        interval,
        eval_fd,
        surface_runs,
        per_light,
        cubic_set,
        max_interval,
        tolerance_lsb,
        light_sum,
        exact_px,
        poly_px,
        node_cost,
        interval_cost,
        plan_px,
        slope_power,
        slope_power_whole,
        exact_run_px,
        reference,
        keep_plan
    ]
);

/// A node set's code in `shade_poly.wgsl` (`SET_*`).
fn set_code(set: NodeSet) -> u32 {
    match set {
        NodeSet::Linear => 0,
        NodeSet::Quadratic => 1,
        NodeSet::Set1 => 2,
        NodeSet::Set2 => 3,
        NodeSet::Equispaced => 4,
    }
}

/// The node set of a plan record's code.
fn set_of(code: u32) -> Option<NodeSet> {
    Some(match code {
        0 => NodeSet::Linear,
        1 => NodeSet::Quadratic,
        2 => NodeSet::Set1,
        3 => NodeSet::Set2,
        4 => NodeSet::Equispaced,
        _ => return None,
    })
}

/// The region code of `shade_poly.wgsl` for a region of degree "auto", whose runs
/// `adaptive-auto`'s planner cuts.
const SET_AUTO: u32 = 7;

/// How the GPU lays out a polynomial mode's intervals.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Layout {
    /// Fixed lengths, the node set per region label (`None`: degree auto there).
    Fixed([Option<NodeSet>; 8]),
    /// `adaptive-auto`'s error-bounded plan everywhere.
    Auto,
}

/// The layout of `shading` on the GPU, or `None` for the modes without intervals and
/// for `datapath`, which is the CPU's.
pub(crate) fn layout_of(shading: &Shading) -> Option<Layout> {
    match shading.mode() {
        ShadingMode::AdaptiveAuto => Some(Layout::Auto),
        ShadingMode::Linear
        | ShadingMode::Quadratic
        | ShadingMode::Cubic
        | ShadingMode::Adaptive => Some(Layout::Fixed(std::array::from_fn(|region| {
            fixed_set(shading, region as u8)
        }))),
        _ => None,
    }
}

/// One interval of the GPU's plan, as its plan buffer holds it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct GpuInterval {
    /// Pixel column of t = 0.
    pub start: u32,
    /// Pixel column of t = 1.
    pub end: u32,
    /// The node set, or `None` for a run of one pixel shaded exactly.
    pub set: Option<NodeSet>,
    /// The interval also writes its end pixel (its run's last).
    pub closes_run: bool,
}

/// Words of the plan buffer: a count per row, then two words per possible interval.
fn plan_words(width: u32, height: u32) -> u64 {
    u64::from(height) * (1 + 2 * u64::from(width))
}

/// Decodes the plan buffer's words into each row's intervals.
pub(crate) fn decode_plan(words: &[u32], width: u32, height: u32) -> Vec<Vec<GpuInterval>> {
    let (w, h) = (width as usize, height as usize);
    (0..h)
        .map(|y| {
            let count = words.get(y).copied().unwrap_or(0) as usize;
            (0..count.min(w))
                .filter_map(|i| {
                    let at = h + 2 * (y * w + i);
                    let (span, flags) = (*words.get(at)?, *words.get(at + 1)?);
                    Some(GpuInterval {
                        start: span & 0xffff,
                        end: span >> 16,
                        set: if flags & 16 != 0 {
                            None
                        } else {
                            set_of(flags & 7)
                        },
                        closes_run: flags & 8 != 0,
                    })
                })
                .collect()
        })
        .collect()
}

/// The planning and interval-shading pipelines and the plan buffer.
pub(crate) struct PolyPass {
    layout: wgpu::BindGroupLayout,
    plan_pass: ShadePipeline,
    plan_auto_pass: ShadePipeline,
    index_pass: ShadePipeline,
    shade_pass: ShadePipeline,
    rows_pass: ShadePipeline,
    /// `shade_rows` with its bit phases by subgroup ballots, where the device can.
    rows_ballot_pass: Option<ShadePipeline>,
    /// Whether frames use [`rows_ballot_pass`](Self::rows_ballot_pass) where it exists.
    pub(crate) use_subgroups: bool,
    /// Sized for the last frame.
    pub(crate) plan: Option<wgpu::Buffer>,
    /// The interval pass's dispatch, copied from the plan's end (a buffer the pass binds
    /// for storage cannot also be its indirect argument).
    dispatch: wgpu::Buffer,
    /// Bound as the reference's colour and intensities where none is shaded.
    no_reference: wgpu::Buffer,
    /// Whether `shade_rows` writes its layout to `plan` (for [`decode_plan`]).
    pub(crate) keep_plan: bool,
}

/// Rows planned per workgroup, intervals shaded per workgroup (`shade_poly.wgsl`).
const GROUP: u32 = 64;

/// The pixels of a row `shade_rows` takes at once (its `CHUNK`).
pub(crate) const ROW_CHUNK_PX: u32 = 256;

/// The longest interval `shade_rows` lays out: half its chunk.
const ROW_CHUNK: u32 = ROW_CHUNK_PX / 2;

/// Lanes of `shade_rows`' workgroups on `adapter`: its subgroup (from 8 to 64), so that
/// a workgroup's barriers cost little (on a CPU adapter such as lavapipe, a workgroup
/// wider than its vector runs its lanes' groups as coroutines switched at every barrier).
/// Where the backend does not know its subgroup (OpenGL reports wgpu's whole range), a
/// CPU adapter takes 8 (a 256-bit vector of f32) and any other 32.
pub(crate) fn row_lanes(adapter: &wgpu::AdapterInfo) -> u32 {
    let unknown = adapter.subgroup_min_size <= wgpu::MINIMUM_SUBGROUP_MIN_SIZE
        && adapter.subgroup_max_size >= wgpu::MAXIMUM_SUBGROUP_MAX_SIZE;
    let lanes = match (unknown, adapter.device_type) {
        (true, wgpu::DeviceType::Cpu) => 8,
        (true, _) => 32,
        (false, _) => adapter.subgroup_max_size,
    };
    lanes.clamp(8, 64).next_power_of_two()
}

/// Whether `shade_rows` can take its bit phases by subgroup ballots on `gpu`: the device
/// has subgroups, and a row's workgroup is exactly one subgroup of at most 32 lanes (its
/// size fixed: the adapter's least and largest subgroup agree).
pub(crate) fn row_subgroups(gpu: &crate::Gpu) -> bool {
    let info = &gpu.info;
    gpu.device.features().contains(wgpu::Features::SUBGROUP)
        && info.subgroup_min_size == info.subgroup_max_size
        && row_lanes(info) == info.subgroup_max_size
        && info.subgroup_max_size <= 32
}

/// Whether `shade_rows` plans and shades `layout` of `shading` with `lights` lights: a
/// fixed layout (no region of degree auto) of intervals up to [`ROW_CHUNK`], one
/// polynomial per channel (its workgroup holds each interval's one fit).
pub(crate) fn in_rows(layout: Layout, shading: &Shading, lights: usize) -> bool {
    match layout {
        Layout::Fixed(sets) => {
            sets.iter().all(Option::is_some)
                && shading.interval_or_default() <= ROW_CHUNK
                && (!shading.polynomial_or_default().per_light || lights <= 1)
        }
        Layout::Auto => false,
    }
}

/// How a frame's intervals were laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Planning {
    /// Laid out and shaded in one kernel per row, timed as the shading.
    InRows,
    /// Laid out by a planning pass of its own, timed as [`TimedPass::Plan`].
    Separate,
}

impl PolyPass {
    /// The pipelines, `shade_rows` with workgroups of `row_lanes`, and by subgroup
    /// ballots too where `subgroups` (used by default where `prefer_subgroups`).
    pub(crate) fn new(
        device: &wgpu::Device,
        shared: &ShadeLayout,
        row_lanes: u32,
        (subgroups, prefer_subgroups): (bool, bool),
    ) -> PolyPass {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("poly"),
            entries: &[
                buffer_entry(0, wgpu::BufferBindingType::Uniform),
                buffer_entry(1, WRITE),
                buffer_entry(2, WRITE),
                buffer_entry(3, WRITE),
            ],
        });
        let source = ("shade_poly", crate::shaders::SHADE_POLY);
        PolyPass {
            plan_pass: ShadePipeline::new(device, shared, Some(&layout), source, "plan_rows"),
            plan_auto_pass: ShadePipeline::with_constants(
                device,
                shared,
                Some(&layout),
                source,
                "plan_rows_auto",
                &[("row_lanes", f64::from(row_lanes))],
            ),
            index_pass: ShadePipeline::new(device, shared, Some(&layout), source, "index_records"),
            shade_pass: ShadePipeline::new(
                device,
                shared,
                Some(&layout),
                source,
                "shade_intervals",
            ),
            rows_pass: ShadePipeline::with_constants(
                device,
                shared,
                Some(&layout),
                source,
                "shade_rows",
                &[("row_lanes", f64::from(row_lanes))],
            ),
            rows_ballot_pass: subgroups.then(|| {
                ShadePipeline::with_constants(
                    device,
                    shared,
                    Some(&layout),
                    ("shade_poly_subgroups", crate::shaders::SHADE_POLY_SUBGROUPS),
                    "shade_rows",
                    &[("row_lanes", f64::from(row_lanes))],
                )
            }),
            use_subgroups: prefer_subgroups,
            layout,
            plan: None,
            dispatch: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("interval dispatch"),
                size: 12,
                usage: wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            no_reference: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("no reference"),
                size: 16,
                usage: wgpu::BufferUsages::STORAGE,
                mapped_at_creation: false,
            }),
            keep_plan: false,
        }
    }

    /// Records `run` over the context's G-buffer, laid out as `layout`; `shared` is the
    /// frame's group 0. A layout [`in_rows`] is planned and shaded row by row in one
    /// kernel (`shade_rows`), with the run's reference where it asks for one; the others
    /// are planned by a pass of their own and shaded interval by interval.
    pub(crate) fn record(
        &mut self,
        ctx: &mut PassContext,
        drawn: GpuScene,
        run: ShadeRun,
        layout: Layout,
        shared: &wgpu::BindGroup,
    ) -> Planning {
        let scene = drawn.scene;
        let (shading, g) = (run.shading, ctx.g);
        // The records, then each row's first record in the frame, the interval pass's
        // dispatch and the record count (`index_records`).
        let firsts_at = plan_words(g.width, g.height) * 4;
        let dispatch_at = firsts_at + u64::from(g.height) * 4;
        let size = dispatch_at + 16;
        if self.plan.as_ref().is_none_or(|b| b.size() != size) {
            self.plan = Some(ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("interval plan"),
                size,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }));
        }
        let Some(plan) = &self.plan else {
            return Planning::Separate;
        };
        let terms = SurfaceTerms::of(scene);
        let (poly, auto) = (shading.polynomial_or_default(), shading.auto_or_default());
        let costs = PlanCosts::of(auto.cost, terms.lights.len(), poly.eval);
        let slope_power = (terms.shininess - 1.0).max(0.0);
        let codes = match layout {
            Layout::Fixed(sets) => sets.map(|set| set.map_or(SET_AUTO, set_code)),
            Layout::Auto => [SET_AUTO; 8],
        };
        let uniform = PolyUniform {
            region_set: codes,
            interval: shading.interval_or_default(),
            eval_fd: u32::from(poly.eval == Eval::Fd),
            surface_runs: u32::from(poly.runs == visage_render::raster::RunKind::Surface),
            per_light: u32::from(poly.per_light),
            cubic_set: set_code(poly.nodes),
            max_interval: auto.max_interval,
            tolerance_lsb: auto.tolerance_lsb,
            light_sum: terms.light_sum(),
            exact_px: costs.exact_px,
            poly_px: costs.poly_px,
            node_cost: costs.node,
            interval_cost: costs.interval,
            plan_px: costs.plan_px,
            slope_power,
            slope_power_whole: u32::from(matches!(Power::of(slope_power), Power::Int(_))),
            exact_run_px: EXACT_RUN_PX,
            reference: 0,
            keep_plan: u32::from(self.keep_plan),
            pad: [0; 2],
        };
        let in_rows = in_rows(layout, shading, terms.lights.len());
        let reference = run.reference.filter(|_| in_rows);
        let uniform = PolyUniform {
            reference: u32::from(reference.is_some()),
            ..uniform
        };
        let uniform = ctx.uniform(&uniform);
        let own = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("poly"),
            layout: &self.layout,
            entries: &[
                uniform.entry(0),
                entry(1, plan),
                entry(2, reference.map_or(&self.no_reference, |r| &r.colour)),
                entry(3, reference.map_or(&self.no_reference, |r| &r.intensity)),
            ],
        });
        if in_rows {
            let span = ctx.span(run.timed);
            let rows_pass = match &self.rows_ballot_pass {
                Some(ballot) if self.use_subgroups => ballot,
                _ => &self.rows_pass,
            };
            rows_pass.record(
                &mut ctx.encoder,
                &[shared, &own],
                [g.height, 1],
                span_writes(span, true, true),
            );
            return Planning::InRows;
        }
        // A timed run's planning (the layout and its numbering) is timed as `Plan`, its
        // intervals as the run's own pass.
        let planning = ctx.span(run.timed.map(|_| TimedPass::Plan));
        let shading_span = ctx.span(run.timed);
        let plan_pass = match layout {
            Layout::Fixed(_) => &self.plan_pass,
            Layout::Auto => &self.plan_auto_pass,
        };
        // `plan_rows` takes a row a lane, `plan_rows_auto` a row a workgroup.
        let groups = match layout {
            Layout::Fixed(_) => g.height.div_ceil(GROUP),
            Layout::Auto => g.height,
        };
        plan_pass.record(
            &mut ctx.encoder,
            &[shared, &own],
            [groups, 1],
            span_writes(planning, true, false),
        );
        self.index_pass.record(
            &mut ctx.encoder,
            &[shared, &own],
            [1, 1],
            span_writes(planning, false, true),
        );
        ctx.encoder
            .copy_buffer_to_buffer(plan, dispatch_at, &self.dispatch, 0, 12);
        self.shade_pass.record_indirect(
            &mut ctx.encoder,
            &[shared, &own],
            (&self.dispatch, 0),
            span_writes(shading_span, true, true),
        );
        Planning::Separate
    }
}
