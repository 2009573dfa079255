//! The paper's interval polynomials: node sets, coefficients (the checked forms of
//! `paper.md` §3) and their evaluation by Horner's rule or forward differences.
//!
//! The vocabulary the float shading modes and the hardware model share: `shading` and
//! `datapath` both depend on it, and `datapath` on nothing of `shading`.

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
                    -(21.0 * i1 - i2 + 12.0 * i3 - 32.0 * i4) * (1.0 / 3.0),
                    i1,
                ]
            }
            NodeSet::Set2 => {
                // I1 = I(0), I3 = I(1/2), I4 = I(3/4), I2 = I(1).
                let (i1, i3, i4, i2) = (v[0], v[1], v[2], v[3]);
                [
                    -(8.0 / 3.0) * (i1 - 3.0 * i2 - 6.0 * i3 + 8.0 * i4),
                    2.0 * (3.0 * i1 - 5.0 * i2 - 14.0 * i3 + 16.0 * i4),
                    -(13.0 * i1 - 9.0 * i2 - 36.0 * i3 + 32.0 * i4) * (1.0 / 3.0),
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

/// Pixels evaluated per step: lane `j` of a step holds pixel `8·k + j`.
pub const LANES: usize = 8;

/// One polynomial advanced eight pixels at a time. With forward differences each lane
/// is an ordinary third-order difference recurrence with step `8/len`, so the adds of
/// all lanes go into one vector instruction instead of a serial chain.
#[derive(Clone, Copy)]
struct Stepper {
    value: [f32; LANES],
    d1: [f32; LANES],
    d2: [f32; LANES],
    d3: [f32; LANES],
    /// Horner only: the coefficients and the pixel step `h = 1/len`.
    c: [f32; 4],
    h: f32,
    eval: Eval,
}

impl Stepper {
    #[inline(always)]
    fn new(eval: Eval, c: [f32; 4], h: f32) -> Stepper {
        let [a, b, cc, _] = c;
        // S: the step of each lane, eight pixels.
        let step = LANES as f32 * h;
        let (s2, s3) = (step * step, step * step * step);
        let mut st = Stepper {
            value: [0.0; LANES],
            d1: [0.0; LANES],
            d2: [0.0; LANES],
            d3: [6.0 * a * s3; LANES],
            c,
            h,
            eval,
        };
        if eval == Eval::Fd {
            // The differences as polynomials in t, so each lane costs three multiply-adds:
            // Δ¹(t) = 3aS·t² + (3aS² + 2bS)·t + (aS³ + bS² + cS), Δ²(t) = 6aS²·t + 6aS³ + 2bS².
            let (e2, e1, e0) = (
                3.0 * a * step,
                3.0 * a * s2 + 2.0 * b * step,
                a * s3 + b * s2 + cc * step,
            );
            let (f1, f0) = (6.0 * a * s2, 6.0 * a * s3 + 2.0 * b * s2);
            for j in 0..LANES {
                let t = j as f32 * h;
                st.value[j] = horner(c, t);
                st.d1[j] = (e2 * t + e1) * t + e0;
                st.d2[j] = f1 * t + f0;
            }
        }
        st
    }

    /// The next eight values (pixels `8·k .. 8·k + 8` at step `k`).
    #[inline(always)]
    fn step(&mut self, k: usize, out: &mut [f32; LANES]) {
        match self.eval {
            Eval::Horner => {
                let base = (k * LANES) as f32;
                for (j, o) in out.iter_mut().enumerate() {
                    *o = horner(self.c, (base + j as f32) * self.h);
                }
            }
            Eval::Fd => {
                *out = self.value;
                for j in 0..LANES {
                    self.value[j] += self.d1[j];
                    self.d1[j] += self.d2[j];
                    self.d2[j] += self.d3[j];
                }
            }
        }
    }
}

/// Evaluates two polynomials over the same interval of length `len` into `out_a` and
/// `out_b` (e.g. the diffuse and specular intensities), pixel `k` at `t = k/len`.
/// Slices of a multiple of [`LANES`] are written with no scalar tail.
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
    let h = 1.0 / len;
    let (mut pa, mut pb) = (Stepper::new(eval, ca, h), Stepper::new(eval, cb, h));
    let (chunks_a, rest_a) = out_a[..n].as_chunks_mut::<LANES>();
    let (chunks_b, rest_b) = out_b[..n].as_chunks_mut::<LANES>();
    let mut k = 0;
    for (a, b) in chunks_a.iter_mut().zip(chunks_b.iter_mut()) {
        pa.step(k, a);
        pb.step(k, b);
        k += 1;
    }
    if !rest_a.is_empty() {
        let (mut a, mut b) = ([0.0; LANES], [0.0; LANES]);
        pa.step(k, &mut a);
        pb.step(k, &mut b);
        rest_a.copy_from_slice(&a[..rest_a.len()]);
        rest_b.copy_from_slice(&b[..rest_b.len()]);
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

    #[test]
    fn every_length_matches_the_polynomial_at_each_pixel_including_partial_lane_steps() {
        let c = NodeSet::Equispaced.coefficients(&[0.8, 0.2, 0.65, 0.1]);
        for len in 1..=70usize {
            for eval in [Eval::Horner, Eval::Fd] {
                // One more pixel than the interval: the t = 1 end node.
                let (mut out, mut scratch) = (vec![0.0; len + 1], vec![0.0; len + 1]);
                evaluate_pair(eval, c, c, len as f32, &mut out, &mut scratch);
                for (k, v) in out.iter().enumerate() {
                    let exact = horner(c, k as f32 / len as f32);
                    assert!(
                        (v - exact).abs() < 1e-5,
                        "{eval:?} len {len} px {k}: {v} vs {exact}"
                    );
                }
            }
        }
    }
}
