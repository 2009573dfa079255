//! Runs: the stretches of a G-buffer row that shading intervals live in.

use super::NO_TRIANGLE;

/// What a run follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunKind {
    /// The paper's spans: the visible pixels of one triangle on one row.
    #[default]
    Triangle,
    /// Contiguous covered pixels of one continuous surface, crossing triangle edges
    /// wherever neighbouring pixels' triangles share a vertex and face the same way
    /// (a connected surface is continuous in depth except where it folds away from
    /// the camera, at a silhouette, and the facing changes there).
    Surface,
}

/// Pixels `start .. start + len` of a row.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Run {
    /// First pixel column.
    pub start: u32,
    /// Number of pixels.
    pub len: u32,
}

/// Appends the runs of one G-buffer row to `out` (cleared first), from its triangle
/// ids and facing (the G-buffer's `triangle` and `front` planes).
pub fn row_runs(
    kind: RunKind,
    row_triangles: &[u32],
    row_front: &[bool],
    mesh_triangles: &[[u32; 3]],
    out: &mut Vec<Run>,
) {
    out.clear();
    let continues = |x: usize| {
        let (a, b) = (row_triangles[x - 1], row_triangles[x]);
        match kind {
            RunKind::Triangle => a == b,
            RunKind::Surface => {
                a == b || {
                    let (ta, tb) = (mesh_triangles[a as usize], mesh_triangles[b as usize]);
                    ta.iter().any(|v| tb.contains(v)) && row_front[x - 1] == row_front[x]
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
    let w = gbuffer.width as usize;
    for y in 0..gbuffer.height as usize {
        let row = y * w..(y + 1) * w;
        row_runs(
            kind,
            &gbuffer.triangle[row.clone()],
            &gbuffer.front[row],
            mesh_triangles,
            &mut scratch,
        );
        runs += scratch.len();
        pixels += scratch.iter().map(|r| r.len as usize).sum::<usize>();
    }
    pixels as f64 / runs.max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn triangle_runs_split_at_every_triangle_and_surface_runs_at_gaps_and_folds() {
        const N: u32 = NO_TRIANGLE;
        // Triangles 0 and 1 share vertex 1; triangle 2 is elsewhere on the mesh;
        // triangle 3 shares vertex 5 with triangle 2 but faces away (a silhouette).
        let mesh = [[0, 1, 2], [1, 3, 4], [5, 6, 7], [5, 8, 9]];
        let row = [N, 0, 0, 1, 1, 1, 2, 2, N, 2, 3, 3];
        let front = [
            true, true, true, true, true, true, true, true, true, true, false, false,
        ];
        let mut runs = Vec::new();
        row_runs(RunKind::Triangle, &row, &front, &mesh, &mut runs);
        let lens: Vec<_> = runs.iter().map(|r| (r.start, r.len)).collect();
        assert_eq!(lens, vec![(1, 2), (3, 3), (6, 2), (9, 1), (10, 2)]);
        row_runs(RunKind::Surface, &row, &front, &mesh, &mut runs);
        let lens: Vec<_> = runs.iter().map(|r| (r.start, r.len)).collect();
        assert_eq!(lens, vec![(1, 5), (6, 2), (9, 1), (10, 2)]);
        // Facing the same way, triangles 2 and 3 are one surface.
        row_runs(RunKind::Surface, &row, &[true; 12], &mesh, &mut runs);
        let lens: Vec<_> = runs.iter().map(|r| (r.start, r.len)).collect();
        assert_eq!(lens, vec![(1, 5), (6, 2), (9, 3)]);
    }
}
