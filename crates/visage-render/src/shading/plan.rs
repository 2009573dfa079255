//! A row's shading plan: its runs, which of them are shaded directly, and the
//! intervals and node positions of the others. Planners (`planner`, `auto`) write
//! plans; the executor (`interp`) and the inspector (`crate::shading::inspect`) read them.

use serde::Serialize;

use crate::interval::NodeSet;
use crate::raster::Run;

/// How one interval's pixels are produced.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
pub enum Fill {
    /// A polynomial through exact intensities at the node set's nodes.
    Poly(NodeSet),
    /// Every pixel shaded exactly (each pixel is a node).
    Exact,
}

/// Pixels `start .. end` of a row and how they are filled; `first_node` indexes the
/// plan's node list (the first node is shared with the previous interval of the run).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Interval {
    pub(crate) start: u32,
    pub(crate) end: u32,
    /// Length in pixels from the first node to the last (t = 1).
    pub(crate) len: f32,
    pub(crate) first_node: u32,
    pub(crate) fill: Fill,
    /// The run's last interval also writes its end pixel (the t = 1 node).
    pub(crate) closes_run: bool,
}

impl Interval {
    /// Number of nodes the interval reads from the plan's node list.
    pub(crate) fn node_count(&self) -> usize {
        match self.fill {
            Fill::Poly(set) => set.nodes().len(),
            Fill::Exact => (self.end - self.start) as usize + 1,
        }
    }
}

/// What the planner decided for one row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum RowPlanKind {
    /// No covered pixel.
    Empty,
    /// Nodes cannot pay on this row: every run is direct (shaded exactly) and there
    /// are no intervals.
    Exact,
    /// Runs, intervals and nodes are planned.
    Planned,
}

/// One row's plan, reused row after row.
#[derive(Debug, Default)]
pub(crate) struct RowPlan {
    /// The row's runs, relative to the start of its covered extent.
    pub(crate) runs: Vec<Run>,
    /// Per run: shaded exactly by the fused kernel, with its direct neighbours.
    pub(crate) run_direct: Vec<bool>,
    /// The intervals of the runs not shaded directly, in row order.
    pub(crate) intervals: Vec<Interval>,
    /// Node positions in pixel-index space (pixel centres at whole numbers).
    pub(crate) node_x: Vec<f32>,
}

impl RowPlan {
    /// Empties the plan for the next row.
    pub(crate) fn clear(&mut self) {
        self.runs.clear();
        self.run_direct.clear();
        self.intervals.clear();
        self.node_x.clear();
    }

    /// Starts a planned run at pixel `a`: its first node.
    pub(crate) fn start_run(&mut self, a: u32) {
        self.node_x.push(a as f32);
    }

    /// Appends a polynomial interval from pixel `start` to `end` (t = 1), whose t = 0
    /// node is already the last node pushed.
    pub(crate) fn push_poly(&mut self, start: u32, end: u32, set: NodeSet, closes_run: bool) {
        let first_node = self.node_x.len() as u32 - 1;
        let len = (end - start) as f32;
        for &t in &set.nodes()[1..] {
            self.node_x.push(start as f32 + t * len);
        }
        self.intervals.push(Interval {
            start,
            end,
            len,
            first_node,
            fill: Fill::Poly(set),
            closes_run,
        });
    }

    /// Appends pixels `start .. end` shaded exactly, each pixel a node; the node at
    /// `start` is already the last node pushed, and `end` gets one (the next
    /// interval's t = 0).
    pub(crate) fn push_exact(&mut self, start: u32, end: u32, closes_run: bool) {
        let first_node = self.node_x.len() as u32 - 1;
        self.node_x.extend((start + 1..=end).map(|x| x as f32));
        self.intervals.push(Interval {
            start,
            end,
            len: (end - start) as f32,
            first_node,
            fill: Fill::Exact,
            closes_run,
        });
    }

    /// The node positions of interval `iv`.
    pub(crate) fn nodes_of(&self, iv: &Interval) -> &[f32] {
        let k = iv.first_node as usize;
        self.node_x.get(k..k + iv.node_count()).unwrap_or_default()
    }
}
