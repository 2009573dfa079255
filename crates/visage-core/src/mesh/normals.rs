use glam::Vec3;

/// Angle-weighted vertex normals (Thürmer and Wüthrich): each triangle adds its unit
/// normal weighted by its angle at the vertex, so the result does not depend on how
/// a surface is triangulated.
pub fn angle_weighted_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for tri in triangles {
        let p = tri.map(|i| positions[i as usize]);
        let face = (p[1] - p[0]).cross(p[2] - p[0]);
        let Some(unit) = face.try_normalize() else {
            continue;
        };
        for corner in 0..3 {
            let a = p[(corner + 1) % 3] - p[corner];
            let b = p[(corner + 2) % 3] - p[corner];
            let angle = a.angle_between(b);
            if angle.is_finite() {
                sums[tri[corner] as usize] += unit * angle;
            }
        }
    }
    sums.into_iter()
        .map(|n| n.try_normalize().unwrap_or(Vec3::Z))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cube_corner_normal_points_along_the_diagonal() {
        // Three faces of a cube meeting at the origin, two triangles per face for one
        // face and one for the others: angle weighting must still give the diagonal.
        let positions = vec![
            Vec3::ZERO,
            Vec3::new(-1.0, 0.0, 0.0),
            Vec3::new(0.0, -1.0, 0.0),
            Vec3::new(0.0, 0.0, -1.0),
            Vec3::new(-1.0, -1.0, 0.0),
        ];
        let triangles = vec![[0, 4, 2], [0, 1, 4], [0, 2, 3], [0, 3, 1]];
        let n = angle_weighted_normals(&positions, &triangles)[0];
        let diagonal = Vec3::ONE.normalize();
        assert!(n.dot(diagonal) > 0.9999, "{n:?}");
    }
}
