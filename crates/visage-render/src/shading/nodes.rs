//! The surface normal at a node position of a row, as the shader evaluates it: shared
//! by the executor (which shades the nodes) and `adaptive-auto`'s error bound (which
//! must see the same node normals the polynomials go through).

use glam::Vec3;

use crate::raster::BandDone;

/// The interpolated (unnormalised) normal at pixel-index position `x` of the band row
/// starting at G-buffer index `row_start` (pixel centre row `yc`). At a pixel position
/// it is the pixel's ([`BandDone::normal`]); between two pixels of the same triangle it
/// is interpolated linearly between theirs (the perspective-correct normal is a ratio
/// of linear functions of x, so across one pixel the linear blend differs from it by
/// about 1e-7 on a face: far below one LSB, and it needs no triangle set-up);
/// otherwise the nearest pixel's triangle is evaluated at the node's exact position.
#[inline]
pub(crate) fn node_normal(done: &BandDone<'_>, row_start: usize, yc: f32, x: f32) -> Vec3 {
    let g = &done.rows;
    let left = x as usize;
    let f = x - left as f32;
    let p = row_start + left;
    if f == 0.0 {
        return done.normal(p);
    }
    if g.triangle[p] == g.triangle[p + 1] {
        let (a, b) = done.normal_pair(p);
        return a + (b - a) * f;
    }
    let nearest = if f < 0.5 { p } else { p + 1 };
    match done.setups.get(g.setup[nearest]) {
        Some(setup) => {
            let b = setup.barycentrics(x + 0.5, yc);
            let [i0, i1, i2] =
                done.triangles[setup.triangle as usize].map(|v| done.world_normals[v as usize]);
            i0 * b.x + i1 * b.y + i2 * b.z
        }
        None => done.normal(nearest),
    }
}
