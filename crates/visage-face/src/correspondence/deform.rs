//! The template's non-rigid step: the positions `x` that minimise
//!
//! ```text
//! Σ_i w_i |x_i − c_i|²  +  Σ_k w_k |Σ_j β_kj x_j − s_k|²  +  α² |L (x − x₀)|²  +  ε |x − x₀|²
//! ```
//!
//! where `c_i` are the template vertices' closest scan points, `s_k` scan points pulling
//! the template points `Σ_j β_kj x_j` they are closest to (the symmetric half of the
//! correspondences, and hand-placed landmarks), `L` the template's graph Laplacian and
//! `x₀` the template after the rigid start. The Laplacian term is the bending energy of
//! the displacement `x − x₀`: a displacement that is locally affine costs nothing, so
//! the template scales and shears region by region, as Amberg et al.'s optimal-step
//! non-rigid ICP (CVPR 2007) lets it with per-vertex affine transforms, at a third of
//! the unknowns (the three coordinates share one matrix). A falling `α` runs the fit
//! from stiff to supple.
//!
//! The normal equations are solved by faer's sparse Cholesky factorisation: the
//! pattern (the Laplacian's two-ring) never changes, so its symbolic analysis and
//! fill-reducing ordering are made once per template and only the numbers are
//! factorised each iteration, sequentially (the same result for any thread count).

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::linalg::cholesky::llt::factor::LltRegularization;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymmetricOrdering, factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{Conj, Mat, Par, Side};
use glam::Vec3;

use crate::regions::Topology;

/// A pull on the template: a point of one of its triangles (the triangle's vertices
/// and their weights) toward `target`, with `weight`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Pull {
    pub(crate) vertices: [u32; 3],
    pub(crate) weights: [f32; 3],
    pub(crate) target: Vec3,
    pub(crate) weight: f32,
}

/// The fixed part of the template's normal equations: the pattern, its symbolic
/// Cholesky factorisation and the Laplacian's share of the values.
pub(crate) struct Deformer {
    n: usize,
    pattern: SymbolicSparseColMat<usize>,
    symbolic: SymbolicCholesky<usize>,
    /// `LᵀL` in the pattern's order.
    ltl: Vec<f64>,
    /// Where each diagonal entry is.
    diagonal: Vec<usize>,
}

/// Why a deformation step failed.
#[derive(Clone, Debug, thiserror::Error, PartialEq)]
pub enum DeformError {
    /// The factorisation could not be set up.
    #[error("the template's equations could not be factorised: {0}")]
    Factorisation(String),
}

impl Deformer {
    /// The equations of the template with `topology`.
    pub(crate) fn new(topology: &Topology) -> Result<Deformer, DeformError> {
        let n = topology.len();
        // The Laplacian's rows: 1 on the vertex, −1/degree on each neighbour.
        let rows: Vec<Vec<(usize, f64)>> = (0..n)
            .map(|i| {
                let ring = topology.neighbours(i);
                let w = if ring.is_empty() {
                    0.0
                } else {
                    1.0 / ring.len() as f64
                };
                std::iter::once((i, 1.0))
                    .chain(ring.iter().map(|&j| (j as usize, -w)))
                    .collect()
            })
            .collect();
        // The lower triangle of LᵀL's pattern: every pair in some row's support.
        let mut columns: Vec<Vec<usize>> = vec![Vec::new(); n];
        for row in &rows {
            for &(a, _) in row {
                for &(b, _) in row {
                    if a >= b {
                        columns[b].push(a);
                    }
                }
            }
        }
        for (c, col) in columns.iter_mut().enumerate() {
            col.push(c);
            col.sort_unstable();
            col.dedup();
        }
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0usize);
        for col in &columns {
            row_idx.extend_from_slice(col);
            col_ptr.push(row_idx.len());
        }
        let pattern = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let position = |r: usize, c: usize| -> usize {
            let (r, c) = if r >= c { (r, c) } else { (c, r) };
            let start = pattern.col_ptr()[c];
            let rows = &pattern.row_idx()[start..pattern.col_ptr()[c + 1]];
            start + rows.binary_search(&r).unwrap_or(0)
        };
        let mut ltl = vec![0.0f64; pattern.row_idx().len()];
        for row in &rows {
            for &(a, wa) in row {
                for &(b, wb) in row {
                    if a >= b {
                        ltl[position(a, b)] += wa * wb;
                    }
                }
            }
        }
        let diagonal = (0..n).map(|i| position(i, i)).collect();
        let symbolic = factorize_symbolic_cholesky(
            pattern.as_ref(),
            Side::Lower,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| DeformError::Factorisation(format!("{e:?}")))?;
        Ok(Deformer {
            n,
            pattern,
            symbolic,
            ltl,
            diagonal,
        })
    }

    /// Where entry (r, c) of the pattern is (the lower triangle's).
    fn position(&self, r: usize, c: usize) -> Option<usize> {
        let (r, c) = if r >= c { (r, c) } else { (c, r) };
        let start = self.pattern.col_ptr()[c];
        let rows = &self.pattern.row_idx()[start..self.pattern.col_ptr()[c + 1]];
        rows.binary_search(&r).ok().map(|k| start + k)
    }

    /// `LᵀL y` for per-vertex values `y`.
    fn ltl_times(&self, y: &[Vec3]) -> Vec<[f64; 3]> {
        let mut out = vec![[0.0f64; 3]; self.n];
        let (col_ptr, row_idx) = (self.pattern.col_ptr(), self.pattern.row_idx());
        for c in 0..self.n {
            for k in col_ptr[c]..col_ptr[c + 1] {
                let (r, v) = (row_idx[k], self.ltl[k]);
                let (yc, yr) = (y[c].to_array(), y[r].to_array());
                for d in 0..3 {
                    out[r][d] += v * f64::from(yc[d]);
                    if r != c {
                        out[c][d] += v * f64::from(yr[d]);
                    }
                }
            }
        }
        out
    }

    /// The positions that minimise the energy (see the module) for stiffness
    /// `alpha2` (α²), rest positions `rest`, vertex targets `targets` (`(target,
    /// weight)` per vertex, `None` for no data) and `pulls`.
    pub(crate) fn solve(
        &self,
        alpha2: f64,
        rest: &[Vec3],
        targets: &[Option<(Vec3, f32)>],
        pulls: &[Pull],
    ) -> Result<Vec<Vec3>, DeformError> {
        const EPSILON: f64 = 1e-3;
        let n = self.n;
        let mut values: Vec<f64> = self.ltl.iter().map(|v| v * alpha2).collect();
        let rest_ltl = self.ltl_times(rest);
        let mut rhs = Mat::<f64>::zeros(n, 3);
        for i in 0..n {
            values[self.diagonal[i]] += EPSILON;
            let r = rest[i].to_array();
            for d in 0..3 {
                rhs[(i, d)] = alpha2 * rest_ltl[i][d] + EPSILON * f64::from(r[d]);
            }
            if let Some((c, w)) = targets[i] {
                let w = f64::from(w);
                values[self.diagonal[i]] += w;
                let c = c.to_array();
                for d in 0..3 {
                    rhs[(i, d)] += w * f64::from(c[d]);
                }
            }
        }
        for pull in pulls {
            let w = f64::from(pull.weight);
            let t = pull.target.to_array();
            for (a, &va) in pull.vertices.iter().enumerate() {
                let (va, ba) = (va as usize, f64::from(pull.weights[a]));
                for d in 0..3 {
                    rhs[(va, d)] += w * ba * f64::from(t[d]);
                }
                for (b, &vb) in pull.vertices.iter().enumerate() {
                    let (vb, bb) = (vb as usize, f64::from(pull.weights[b]));
                    if va >= vb
                        && let Some(k) = self.position(va, vb)
                    {
                        // Off the diagonal one stored entry stands for (a, b) and (b, a).
                        values[k] += w * ba * bb;
                    }
                }
            }
        }
        let matrix = SparseColMatRef::new(self.pattern.as_ref(), &values);
        let mut factor = vec![0.0f64; self.symbolic.len_val()];
        let mut stack = MemBuffer::new(
            self.symbolic
                .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
        );
        let llt = self
            .symbolic
            .factorize_numeric_llt(
                &mut factor,
                matrix,
                Side::Lower,
                LltRegularization::default(),
                Par::Seq,
                MemStack::new(&mut stack),
                Default::default(),
            )
            .map_err(|e| DeformError::Factorisation(format!("{e:?}")))?;
        let mut solve_stack =
            MemBuffer::new(self.symbolic.solve_in_place_scratch::<f64>(3, Par::Seq));
        llt.solve_in_place_with_conj(
            Conj::No,
            rhs.as_mut(),
            Par::Seq,
            MemStack::new(&mut solve_stack),
        );
        Ok((0..n)
            .map(|i| Vec3::new(rhs[(i, 0)] as f32, rhs[(i, 1)] as f32, rhs[(i, 2)] as f32))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use visage_mesh::shapes::icosphere;

    #[test]
    fn a_pulled_sphere_follows_its_targets_and_stays_smooth_where_it_has_none() {
        let mut mesh = icosphere(1.0, 3);
        mesh.unit_mm = 50.0;
        let topology = Topology::of(&mesh);
        let rest = topology.positions_mm.clone();
        let deformer = Deformer::new(&topology).expect("factorises");
        // A uniform shift of the targets moves the whole sphere (an affine
        // displacement costs no bending).
        let shift = Vec3::new(3.0, -2.0, 1.0);
        let targets: Vec<Option<(Vec3, f32)>> = rest
            .iter()
            .enumerate()
            .map(|(i, p)| (i % 4 == 0).then_some((*p + shift, 1.0)))
            .collect();
        let moved = deformer.solve(10.0, &rest, &targets, &[]).expect("solves");
        for (p, q) in rest.iter().zip(&moved) {
            assert!((*q - *p - shift).length() < 0.05, "{}", (*q - *p - shift));
        }
        // Stiffer is smoother: a single pulled vertex moves less, its neighbours more
        // like it.
        let mut one = vec![None; rest.len()];
        one[0] = Some((rest[0] + rest[0].normalize() * 5.0, 1.0));
        let soft = deformer.solve(0.1, &rest, &one, &[]).expect("solves");
        let stiff = deformer.solve(100.0, &rest, &one, &[]).expect("solves");
        let moved_by = |x: &[Vec3]| (x[0] - rest[0]).length();
        assert!(moved_by(&soft) > moved_by(&stiff));
        assert!(moved_by(&soft) > 2.0 && moved_by(&soft) <= 5.0 + 1e-3);
        // A pull on a triangle's centre moves its corners alike.
        let t = mesh.triangles[7];
        let centre = t.iter().fold(Vec3::ZERO, |s, &k| s + rest[k as usize]) / 3.0;
        let pull = Pull {
            vertices: t,
            weights: [1.0 / 3.0; 3],
            target: centre + Vec3::Y * 2.0,
            weight: 3.0,
        };
        let pulled = deformer
            .solve(1.0, &rest, &vec![None; rest.len()], &[pull])
            .expect("solves");
        let corner_moves: Vec<f32> = t
            .iter()
            .map(|&k| (pulled[k as usize] - rest[k as usize]).y)
            .collect();
        assert!(corner_moves.iter().all(|m| *m > 0.3), "{corner_moves:?}");
    }
}
