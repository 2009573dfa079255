//! The paper's interval polynomials: node sets, coefficients (the checked forms of
//! `paper.md` §3) and their evaluation by Horner's rule or forward differences.

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Serialize};

/// Where a polynomial is exact on its interval `t ∈ [0, 1]`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum NodeSet {
    /// Degree 1: `t = 0, 1`.
    Linear,
    /// Degree 2: `t = 0, 1/2, 1`.
    Quadratic,
    /// Degree 3, the paper's set 1: `t = 0, 1/4, 1/2, 1` (most power-of-two factors).
    Set1,
    /// Degree 3, the paper's set 2: `t = 0, 1/2, 3/4, 1`.
    Set2,
    /// Degree 3, equispaced: `t = 0, 1/3, 2/3, 1` (smaller interpolation error).
    Equispaced,
}

impl NodeSet {
    /// Node positions in increasing `t`; the first is 0 and the last 1.
    pub fn nodes(self) -> &'static [f32] {
        match self {
            NodeSet::Linear => &[0.0, 1.0],
            NodeSet::Quadratic => &[0.0, 0.5, 1.0],
            NodeSet::Set1 => &[0.0, 0.25, 0.5, 1.0],
            NodeSet::Set2 => &[0.0, 0.5, 0.75, 1.0],
            NodeSet::Equispaced => &[0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0],
        }
    }

    /// Polynomial degree.
    pub fn degree(self) -> usize {
        self.nodes().len() - 1
    }

    /// The cubic node set chosen by `--nodes` (1, 2 or equi).
    pub fn cubic(choice: &str) -> Result<NodeSet, String> {
        match choice {
            "1" => Ok(NodeSet::Set1),
            "2" => Ok(NodeSet::Set2),
            "equi" => Ok(NodeSet::Equispaced),
            other => Err(format!(
                "unknown node set '{other}' (expected 1, 2 or equi)"
            )),
        }
    }

    /// Coefficients `[A, B, C, D]` of `p(t) = A t³ + B t² + C t + D` through `values`,
    /// given at [`nodes`](Self::nodes) in order (missing high terms are zero).
    #[inline(always)]
    pub fn coefficients(self, v: &[f32]) -> [f32; 4] {
        match self {
            NodeSet::Linear => [0.0, 0.0, v[1] - v[0], v[0]],
            NodeSet::Quadratic => {
                // I1 = I(0), I3 = I(1/2), I2 = I(1).
                let (i1, i3, i2) = (v[0], v[1], v[2]);
                [
                    0.0,
                    2.0 * (i1 + i2 - 2.0 * i3),
                    4.0 * i3 - 3.0 * i1 - i2,
                    i1,
                ]
            }
            NodeSet::Set1 => {
                // I1 = I(0), I4 = I(1/4), I3 = I(1/2), I2 = I(1); the corrected A and C.
                let (i1, i4, i3, i2) = (v[0], v[1], v[2], v[3]);
                [
                    -(8.0 / 3.0) * (3.0 * i1 - i2 + 6.0 * i3 - 8.0 * i4),
                    2.0 * (7.0 * i1 - i2 + 10.0 * i3 - 16.0 * i4),
                    -(21.0 * i1 - i2 + 12.0 * i3 - 32.0 * i4) / 3.0,
                    i1,
                ]
            }
            NodeSet::Set2 => {
                // I1 = I(0), I3 = I(1/2), I4 = I(3/4), I2 = I(1).
                let (i1, i3, i4, i2) = (v[0], v[1], v[2], v[3]);
                [
                    -(8.0 / 3.0) * (i1 - 3.0 * i2 - 6.0 * i3 + 8.0 * i4),
                    2.0 * (3.0 * i1 - 5.0 * i2 - 14.0 * i3 + 16.0 * i4),
                    -(13.0 * i1 - 9.0 * i2 - 36.0 * i3 + 32.0 * i4) / 3.0,
                    i1,
                ]
            }
            NodeSet::Equispaced => [
                4.5 * (-v[0] + 3.0 * v[1] - 3.0 * v[2] + v[3]),
                4.5 * (2.0 * v[0] - 5.0 * v[1] + 4.0 * v[2] - v[3]),
                -5.5 * v[0] + 9.0 * v[1] - 4.5 * v[2] + v[3],
                v[0],
            ],
        }
    }
}

impl fmt::Display for NodeSet {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NodeSet::Linear => "linear",
            NodeSet::Quadratic => "quadratic",
            NodeSet::Set1 => "1",
            NodeSet::Set2 => "2",
            NodeSet::Equispaced => "equi",
        })
    }
}

impl FromStr for NodeSet {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        NodeSet::cubic(s)
    }
}

/// How a polynomial is evaluated along its interval.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum Eval {
    /// Horner's rule per pixel: `t·(t·(A·t + B) + C) + D`, three multiply-adds.
    Horner,
    /// Forward differences: `I += d1; d1 += d2; d2 += d3`, three adds per pixel.
    #[default]
    Fd,
}

impl FromStr for Eval {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "horner" => Ok(Eval::Horner),
            "fd" => Ok(Eval::Fd),
            other => Err(format!(
                "unknown evaluation '{other}' (expected horner or fd)"
            )),
        }
    }
}

/// `p(t)` by Horner's rule.
#[inline(always)]
pub fn horner(c: [f32; 4], t: f32) -> f32 {
    ((c[0] * t + c[1]) * t + c[2]) * t + c[3]
}

/// Evaluates two polynomials over the same interval into `out_a` and `out_b` (e.g. the
/// diffuse and specular intensities): with forward differences the two addition chains
/// run interleaved, so each hides the other's latency.
#[inline(always)]
pub fn evaluate_pair(
    eval: Eval,
    ca: [f32; 4],
    cb: [f32; 4],
    len: f32,
    out_a: &mut [f32],
    out_b: &mut [f32],
) {
    let n = out_a.len().min(out_b.len());
    let (out_a, out_b) = (&mut out_a[..n], &mut out_b[..n]);
    let h = 1.0 / len;
    match eval {
        Eval::Horner => {
            for k in 0..n {
                let t = k as f32 * h;
                out_a[k] = horner(ca, t);
                out_b[k] = horner(cb, t);
            }
        }
        Eval::Fd => {
            let (h2, h3) = (h * h, h * h * h);
            let start = |[a, b, c, d]: [f32; 4]| {
                (
                    d,
                    a * h3 + b * h2 + c * h,
                    6.0 * a * h3 + 2.0 * b * h2,
                    6.0 * a * h3,
                )
            };
            let (mut va, mut d1a, mut d2a, d3a) = start(ca);
            let (mut vb, mut d1b, mut d2b, d3b) = start(cb);
            for k in 0..n {
                out_a[k] = va;
                out_b[k] = vb;
                va += d1a;
                d1a += d2a;
                d2a += d3a;
                vb += d1b;
                d1b += d2b;
                d2b += d3b;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const ALL: [NodeSet; 5] = [
        NodeSet::Linear,
        NodeSet::Quadratic,
        NodeSet::Set1,
        NodeSet::Set2,
        NodeSet::Equispaced,
    ];

    #[test]
    fn every_polynomial_passes_through_its_nodes() {
        let samples = [
            [0.3, 0.9, 0.55, 0.41],
            [0.0, 1.0, 0.0, 1.0],
            [0.7, 0.2, 0.9, 0.05],
        ];
        for set in ALL {
            for s in samples {
                let values = &s[..set.nodes().len()];
                let c = set.coefficients(values);
                for (t, v) in set.nodes().iter().zip(values) {
                    assert!(
                        (horner(c, *t) - v).abs() < 1e-5,
                        "{set}: p({t}) = {} ≠ {v}",
                        horner(c, *t)
                    );
                }
            }
        }
    }

    #[test]
    fn printed_set1_formulas_fail_and_corrected_ones_reproduce_any_cubic() {
        // The paper's printed A and C (the fraction bar over the whole numerator).
        let (i1, i2, i3, i4) = (0.3f64, 0.9, 0.55, 0.41);
        let a = (8.0 * (i2 + 8.0 * i4) - 8.0 * (i1 + 2.0 * i3)) / 3.0;
        let b = 2.0 * (7.0 * i1 - i2 + 10.0 * i3 - 16.0 * i4);
        let c = (i2 + 32.0 * i4 - 7.0 * i1 - 4.0 * i3) / 3.0;
        let p1 = a + b + c + i1;
        assert!((p1 - 11.2333).abs() < 1e-3, "printed p(1) = {p1}");

        // Sampling a cubic at the nodes gives back its coefficients.
        for cubic in [
            [1.5f32, -2.0, 0.25, 0.1],
            [-0.7, 0.3, 1.1, 0.0],
            [0.0, 0.0, 0.0, 0.5],
        ] {
            for set in [NodeSet::Set1, NodeSet::Set2, NodeSet::Equispaced] {
                let values: Vec<f32> = set.nodes().iter().map(|&t| horner(cubic, t)).collect();
                let back = set.coefficients(&values);
                for k in 0..4 {
                    assert!(
                        (back[k] - cubic[k]).abs() < 1e-5,
                        "{set}: {back:?} vs {cubic:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn paired_evaluation_equals_each_polynomial_alone() {
        let ca = NodeSet::Set1.coefficients(&[0.3, 0.41, 0.55, 0.9]);
        let cb = NodeSet::Quadratic.coefficients(&[0.1, 0.7, 0.2]);
        for eval in [Eval::Horner, Eval::Fd] {
            let (mut a, mut b, mut a1, mut b1, mut scratch) =
                ([0.0; 23], [0.0; 23], [0.0; 23], [0.0; 23], [0.0; 23]);
            evaluate_pair(eval, ca, cb, 22.0, &mut a, &mut b);
            evaluate_pair(eval, ca, ca, 22.0, &mut a1, &mut scratch);
            evaluate_pair(eval, cb, cb, 22.0, &mut b1, &mut scratch);
            assert_eq!((a, b), (a1, b1));
        }
    }

    #[test]
    fn forward_differences_equal_horner_over_64_pixels() {
        let c = NodeSet::Set1.coefficients(&[0.3, 0.41, 0.55, 0.9]);
        let (mut fd, mut ho, mut scratch) = ([0.0; 64], [0.0; 64], [0.0; 64]);
        evaluate_pair(Eval::Fd, c, c, 64.0, &mut fd, &mut scratch);
        evaluate_pair(Eval::Horner, c, c, 64.0, &mut ho, &mut scratch);
        for k in 0..64 {
            assert!(
                (fd[k] - ho[k]).abs() < 1e-5,
                "pixel {k}: {} vs {}",
                fd[k],
                ho[k]
            );
        }
    }
}
