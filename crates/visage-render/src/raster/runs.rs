//! Runs: the stretches of a G-buffer row that shading intervals live in.

use super::NO_TRIANGLE;

/// What a run follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunKind {
    /// The paper's spans: the visible pixels of one triangle on one row.
    #[default]
    Triangle,
    /// Contiguous covered pixels of one continuous surface, crossing triangle edges:
    /// neighbouring pixels continue a run when they face the same way (a connected
    /// surface folds away from the camera at a silhouette, and the facing changes
    /// there) and their triangles share a vertex or, where triangles are smaller than
    /// a pixel and neighbours' triangles need not touch, their depth continues without
    /// a jump.
    Surface,
}

/// The G-buffer planes of one row that runs follow.
#[derive(Clone, Copy, Debug)]
pub struct RowIds<'a> {
    /// Visible triangle per pixel, or [`NO_TRIANGLE`].
    pub triangle: &'a [u32],
    /// Whether it faces the camera.
    pub front: &'a [bool],
    /// Its depth.
    pub depth: &'a [f32],
}

impl RowIds<'_> {
    /// True where the depth steps from pixel `x − 1` to `x` by far more than it does
    /// on either side: two surfaces, not one.
    fn depth_jump(&self, x: usize) -> bool {
        let z = self.depth;
        let step = |i: usize| (z[i] - z[i - 1]).abs();
        let covered = |i: usize| self.triangle.get(i).is_some_and(|&t| t != NO_TRIANGLE);
        let mut around = 0.0f32;
        let mut known = false;
        if x >= 2 && covered(x - 2) {
            around = around.max(step(x - 1));
            known = true;
        }
        if covered(x + 1) {
            around = around.max(step(x + 1));
            known = true;
        }
        !known || step(x) > 4.0 * around + 1e-6
    }
}

/// Pixels `start .. start + len` of a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// First pixel column.
    pub start: u32,
    /// Number of pixels.
    pub len: u32,
}

/// Appends the runs of one G-buffer row to `out` (cleared first).
pub fn row_runs(kind: RunKind, row: RowIds<'_>, mesh_triangles: &[[u32; 3]], out: &mut Vec<Run>) {
    out.clear();
    let row_triangles = row.triangle;
    let continues = |x: usize| {
        let (a, b) = (row_triangles[x - 1], row_triangles[x]);
        match kind {
            RunKind::Triangle => a == b,
            RunKind::Surface => {
                a == b
                    || row.front[x - 1] == row.front[x] && {
                        let (ta, tb) = (mesh_triangles[a as usize], mesh_triangles[b as usize]);
                        ta.iter().any(|v| tb.contains(v)) || !row.depth_jump(x)
                    }
            }
        }
    };
    let mut x = 0;
    while x < row_triangles.len() {
        let t = row_triangles[x];
        if t == NO_TRIANGLE {
            x += 1;
            continue;
        }
        let start = x;
        x += 1;
        while x < row_triangles.len() && row_triangles[x] != NO_TRIANGLE && continues(x) {
            x += 1;
        }
        out.push(Run {
            start: start as u32,
            len: (x - start) as u32,
        });
    }
}

/// Mean run length in pixels over a G-buffer, for runs of `kind`.
pub fn mean_run_px(gbuffer: &super::GBuffer, mesh_triangles: &[[u32; 3]], kind: RunKind) -> f64 {
    let (mut runs, mut pixels) = (0usize, 0usize);
    let mut scratch = Vec::new();
    for y in 0..gbuffer.height {
        row_runs(kind, gbuffer.row_ids(y), mesh_triangles, &mut scratch);
        runs += scratch.len();
        pixels += scratch.iter().map(|r| r.len as usize).sum::<usize>();
    }
    pixels as f64 / runs.max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_runs_split_at_every_triangle_and_surface_runs_at_gaps_folds_and_jumps() {
        const N: u32 = NO_TRIANGLE;
        // Triangles 0 and 1 share vertex 1; triangle 2 is elsewhere on the mesh, and a
        // step behind; triangle 3 shares vertex 5 with triangle 2 but faces away (a
        // silhouette); triangle 4 touches nothing but continues 3's depth smoothly.
        let mesh = [[0, 1, 2], [1, 3, 4], [5, 6, 7], [5, 8, 9], [10, 11, 12]];
        let triangle = [N, 0, 0, 1, 1, 1, 2, 2, N, 2, 3, 3, 4, 4];
        let mut front = [true; 14];
        front[10..].fill(false);
        let depth = [
            1.0, 0.50, 0.51, 0.52, 0.53, 0.54, 0.80, 0.81, 1.0, 0.82, 0.83, 0.84, 0.85, 0.86,
        ];
        let row = RowIds {
            triangle: &triangle,
            front: &front,
            depth: &depth,
        };
        let lens = |kind, row| {
            let mut runs = Vec::new();
            row_runs(kind, row, &mesh, &mut runs);
            runs.iter().map(|r| (r.start, r.len)).collect::<Vec<_>>()
        };
        assert_eq!(
            lens(RunKind::Triangle, row),
            vec![(1, 2), (3, 3), (6, 2), (9, 1), (10, 2), (12, 2)]
        );
        assert_eq!(
            lens(RunKind::Surface, row),
            vec![(1, 5), (6, 2), (9, 1), (10, 4)]
        );
        // Facing the same way, triangles 2 and 3 are one surface.
        let all_front = [true; 14];
        let row = RowIds {
            front: &all_front,
            ..row
        };
        assert_eq!(lens(RunKind::Surface, row), vec![(1, 5), (6, 2), (9, 5)]);
    }
}
