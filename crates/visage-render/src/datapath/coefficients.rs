//! The coefficient unit (`paper.md` §4, Fig. 3): A, B, C and D of the interval cubic
//! from the node intensities, with shifts and adds only (`10·I = 8·I + 2·I`) and the
//! divide-by-3 unit where a coefficient needs a third.

use serde::Serialize;

use super::div3::Div3;
use super::fixed::{Alu, ShiftAdd};
use crate::interval::NodeSet;

/// Raw coefficients of `p(t) = A t³ + B t² + C t + D` in the datapath's internal word.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct Coefficients {
    /// `A` (zero for the quadratic).
    pub a: i128,
    /// `B`.
    pub b: i128,
    /// `C`.
    pub c: i128,
    /// `D = I(0)`.
    pub d: i128,
}

/// `k·x` for a small constant `k ≥ 1` by wiring shifts and adds, one term per set bit
/// of `k` (`10·I = 8·I + 2·I`), as Fig. 3 does it.
#[inline(always)]
fn times<O: ShiftAdd>(alu: &mut O, x: O::V, k: i128) -> O::V {
    let mut acc: Option<O::V> = None;
    // The set bits of the low 16, lowest first.
    let mut bits = k & 0xffff;
    while bits != 0 {
        let bit = bits.trailing_zeros();
        bits &= bits - 1;
        let term = if bit == 0 { x } else { alu.shl(x, bit) };
        acc = Some(match acc {
            None => term,
            Some(a) => alu.add(a, term),
        });
    }
    acc.unwrap_or_else(|| alu.zero())
}

/// `Σ kᵢ·xᵢ` of signed small multiples, left to right.
#[inline(always)]
fn sum<O: ShiftAdd>(alu: &mut O, terms: &[(i128, O::V)]) -> O::V {
    let mut acc: Option<O::V> = None;
    for &(k, x) in terms {
        let v = times(alu, x, k.abs());
        acc = Some(match (acc, k < 0) {
            (None, false) => v,
            (None, true) => alu.neg(v),
            (Some(a), false) => alu.add(a, v),
            (Some(a), true) => alu.sub(a, v),
        });
    }
    acc.unwrap_or_else(|| alu.zero())
}

/// The coefficients through `nodes` (raw, internal word; in node order, t ascending).
/// Node sets 1 and 2 and the quadratic are the paper's; linear and equispaced nodes
/// are wired the same way for comparison (equispaced needs halves, not thirds).
pub fn coefficient_unit(
    set: NodeSet,
    div3: Div3,
    alu: &mut Alu<'_>,
    nodes: &[i128],
) -> Coefficients {
    let [a, b, c, d] = coefficients_of(set, div3, alu, nodes);
    Coefficients { a, b, c, d }
}

/// `[A, B, C, D]` through `nodes` by `alu`'s operations: [`coefficient_unit`]'s wiring,
/// shared with the Verilog generator. Inlined, so that its wiring's constants fold into
/// each caller's arithmetic.
#[inline(always)]
pub fn coefficients_of<O: ShiftAdd>(
    set: NodeSet,
    div3: Div3,
    alu: &mut O,
    nodes: &[O::V],
) -> [O::V; 4] {
    match set {
        NodeSet::Quadratic => {
            // I1 = I(0), I3 = I(1/2), I2 = I(1).
            let (i1, i3, i2) = (nodes[0], nodes[1], nodes[2]);
            let s = sum(alu, &[(1, i1), (1, i2), (-2, i3)]);
            let b = alu.shl(s, 1);
            let c = sum(alu, &[(4, i3), (-3, i1), (-1, i2)]);
            [alu.zero(), b, c, i1]
        }
        NodeSet::Set1 => {
            // I1 = I(0), I4 = I(1/4), I3 = I(1/2), I2 = I(1).
            let (i1, i4, i3, i2) = (nodes[0], nodes[1], nodes[2], nodes[3]);
            let s = sum(alu, &[(7, i1), (-1, i2), (10, i3), (-16, i4)]);
            let b = alu.shl(s, 1);
            let (a, c) = if div3.per_group() {
                // Printed: A = 8(I2 + 8·I4)/3 − 8(I1 + 2·I3), C = (I2 + 32·I4)/3 − (7·I1 + 4·I3).
                let g = sum(alu, &[(1, i2), (8, i4)]);
                let g = div3.apply(alu, g);
                let h = sum(alu, &[(1, i1), (2, i3)]);
                let a = alu.sub(g, h);
                let a = alu.shl(a, 3);
                let g = sum(alu, &[(1, i2), (32, i4)]);
                let g = div3.apply(alu, g);
                let h = sum(alu, &[(7, i1), (4, i3)]);
                (a, alu.sub(g, h))
            } else {
                // A = −(8/3)(3·I1 − I2 + 6·I3 − 8·I4), C = −(21·I1 − I2 + 12·I3 − 32·I4)/3.
                let n = sum(alu, &[(-3, i1), (1, i2), (-6, i3), (8, i4)]);
                let q = div3.apply(alu, n);
                let a = alu.shl(q, 3);
                let n = sum(alu, &[(-21, i1), (1, i2), (-12, i3), (32, i4)]);
                (a, div3.apply(alu, n))
            };
            [a, b, c, i1]
        }
        NodeSet::Set2 => {
            // I1 = I(0), I3 = I(1/2), I4 = I(3/4), I2 = I(1).
            let (i1, i3, i4, i2) = (nodes[0], nodes[1], nodes[2], nodes[3]);
            let s = sum(alu, &[(3, i1), (-5, i2), (-14, i3), (16, i4)]);
            let b = alu.shl(s, 1);
            let (a, c) = if div3.per_group() {
                // Printed: A = 8(I2 + 2·I3) − 8(8·I4 + I1)/3, C = 3(I2 + 4·I3) − (13·I1 + 32·I4)/3.
                let h = sum(alu, &[(1, i2), (2, i3)]);
                let g = sum(alu, &[(8, i4), (1, i1)]);
                let g = div3.apply(alu, g);
                let a = alu.sub(h, g);
                let a = alu.shl(a, 3);
                let h = sum(alu, &[(3, i2), (12, i3)]);
                let g = sum(alu, &[(13, i1), (32, i4)]);
                let g = div3.apply(alu, g);
                (a, alu.sub(h, g))
            } else {
                // A = −(8/3)(I1 − 3·I2 − 6·I3 + 8·I4), C = −(13·I1 − 9·I2 − 36·I3 + 32·I4)/3.
                let n = sum(alu, &[(-1, i1), (3, i2), (6, i3), (-8, i4)]);
                let q = div3.apply(alu, n);
                let a = alu.shl(q, 3);
                let n = sum(alu, &[(-13, i1), (9, i2), (36, i3), (-32, i4)]);
                (a, div3.apply(alu, n))
            };
            [a, b, c, i1]
        }
        NodeSet::Linear => {
            let c = alu.sub(nodes[1], nodes[0]);
            let zero = alu.zero();
            [zero, zero, c, nodes[0]]
        }
        NodeSet::Equispaced => {
            // Nodes {0, 1/3, 2/3, 1}: halves instead of thirds (A = 4.5(−v0 + 3v1 − 3v2
            // + v3), B = 4.5(2v0 − 5v1 + 4v2 − v3), C = −5.5v0 + 9v1 − 4.5v2 + v3).
            let (v0, v1, v2, v3) = (nodes[0], nodes[1], nodes[2], nodes[3]);
            let n = sum(alu, &[(-9, v0), (27, v1), (-27, v2), (9, v3)]);
            let a = alu.shr(n, 1);
            let n = sum(alu, &[(18, v0), (-45, v1), (36, v2), (-9, v3)]);
            let b = alu.shr(n, 1);
            let n = sum(alu, &[(-11, v0), (18, v1), (-9, v2), (2, v3)]);
            let c = alu.shr(n, 1);
            [a, b, c, v0]
        }
    }
}

/// The coefficient unit as a block: its inputs, its outputs, and the adders and
/// shifters it is wired from (counted while it computed them).
#[derive(Clone, Debug, Serialize)]
pub struct CoefficientUnit {
    /// Node set it is wired for.
    pub set: NodeSet,
    /// Its divide-by-3 variant.
    pub div3: Div3,
    /// Node intensities in (internal word, raw).
    pub inputs: Vec<i128>,
    /// `A, B, C, D` out.
    pub outputs: Coefficients,
    /// Adders (and subtracters), including the /3 units'.
    pub adders: u64,
    /// Shifts (wiring).
    pub shifters: u64,
}

impl CoefficientUnit {
    /// Cycles per interval: combinational shift-and-add logic, registered once, so it
    /// works on the next interval while the evaluation unit runs this one.
    pub const CYCLES: u64 = 1;

    /// Computes the coefficients of `nodes` through the unit.
    pub fn run(set: NodeSet, div3: Div3, alu: &mut Alu<'_>, nodes: &[i128]) -> CoefficientUnit {
        let before = *alu.tally;
        let outputs = coefficient_unit(set, div3, alu, nodes);
        CoefficientUnit {
            set,
            div3,
            inputs: nodes.to_vec(),
            outputs,
            adders: alu.tally.adds - before.adds,
            shifters: alu.tally.shifts - before.shifts,
        }
    }
}
