//! Operation counts per frame, gathered in the code paths that do the work.

use serde::Serialize;

/// How much arithmetic a frame's shading did.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct OpCounts {
    /// Exact lighting evaluations (one per pixel or node, all lights).
    pub exact_evals: u64,
    /// Pixels produced by evaluating a polynomial.
    pub poly_evals: u64,
    /// Additions and subtractions.
    pub add: u64,
    /// Multiplications.
    pub mul: u64,
    /// Divisions.
    pub div: u64,
    /// Square roots.
    pub sqrt: u64,
    /// Powers (the specular exponent).
    pub pow: u64,
    /// `datapath`: cycles of the simulated polynomial datapath (nodes, intervals and
    /// exactly shaded pixels on its Phong unit).
    pub datapath_cycles: u64,
    /// `datapath`: results that overflowed their word.
    pub datapath_overflows: u64,
}

impl OpCounts {
    /// Adds another count into this one.
    pub fn accumulate(&mut self, other: &OpCounts) {
        self.exact_evals += other.exact_evals;
        self.poly_evals += other.poly_evals;
        self.add += other.add;
        self.mul += other.mul;
        self.div += other.div;
        self.sqrt += other.sqrt;
        self.pow += other.pow;
        self.datapath_cycles += other.datapath_cycles;
        self.datapath_overflows += other.datapath_overflows;
    }

    /// This count scaled: `k` repetitions of it.
    pub fn times(&self, k: u64) -> OpCounts {
        OpCounts {
            exact_evals: self.exact_evals * k,
            poly_evals: self.poly_evals * k,
            add: self.add * k,
            mul: self.mul * k,
            div: self.div * k,
            sqrt: self.sqrt * k,
            pow: self.pow * k,
            datapath_cycles: self.datapath_cycles * k,
            datapath_overflows: self.datapath_overflows * k,
        }
    }
}

/// Latencies per operation, for a modelled cost of a frame's arithmetic.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CostModel {
    /// Cost of an addition.
    pub add: f64,
    /// Cost of a multiplication.
    pub mul: f64,
    /// Cost of a division.
    pub div: f64,
    /// Cost of a square root.
    pub sqrt: f64,
    /// Cost of a power.
    pub pow: f64,
}

impl Default for CostModel {
    /// add 1, mul 3, div 12, sqrt 12, pow 20.
    fn default() -> Self {
        CostModel {
            add: 1.0,
            mul: 3.0,
            div: 12.0,
            sqrt: 12.0,
            pow: 20.0,
        }
    }
}

impl CostModel {
    /// The modelled cost of `ops`.
    pub fn cost(&self, ops: &OpCounts) -> f64 {
        self.add * ops.add as f64
            + self.mul * ops.mul as f64
            + self.div * ops.div as f64
            + self.sqrt * ops.sqrt as f64
            + self.pow * ops.pow as f64
    }
}
