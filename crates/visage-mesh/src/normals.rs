use glam::Vec3;

/// Angle-weighted vertex normals (Thürmer and Wüthrich): each triangle adds its unit
/// normal weighted by its angle at the vertex, so the result does not depend on how
/// a surface is triangulated. A vertex whose triangles are all degenerate gets +Z.
pub fn angle_weighted_normals(positions: &[Vec3], triangles: &[[u32; 3]]) -> Vec<Vec3> {
    let mut sums = vec![Vec3::ZERO; positions.len()];
    for tri in triangles {
        let p = tri.map(|i| positions[i as usize]);
        let Some(unit) = face_unit(p) else {
            continue;
        };
        for corner in 0..3 {
            if let Some(angle) = corner_angle(p, corner) {
                sums[tri[corner] as usize] += unit * angle;
            }
        }
    }
    sums.into_iter().map(finish).collect()
}

/// The angle-weighted normal of vertex `v` alone, from the triangles `around` it
/// (indices into `triangles`, ascending): the same rule and the same arithmetic as
/// [`angle_weighted_normals`], bit for bit, for updating a few vertices of an edit.
pub fn angle_weighted_normal(
    positions: &[Vec3],
    triangles: &[[u32; 3]],
    around: &[u32],
    v: u32,
) -> Vec3 {
    let mut sum = Vec3::ZERO;
    for &t in around {
        let tri = triangles[t as usize];
        let p = tri.map(|i| positions[i as usize]);
        let Some(unit) = face_unit(p) else {
            continue;
        };
        for corner in (0..3).filter(|&k| tri[k] == v) {
            if let Some(angle) = corner_angle(p, corner) {
                sum += unit * angle;
            }
        }
    }
    finish(sum)
}

/// A triangle's unit normal, `None` when it is degenerate.
fn face_unit(p: [Vec3; 3]) -> Option<Vec3> {
    (p[1] - p[0]).cross(p[2] - p[0]).try_normalize()
}

/// A triangle's angle at `corner`, when it is a number.
fn corner_angle(p: [Vec3; 3], corner: usize) -> Option<f32> {
    let a = p[(corner + 1) % 3] - p[corner];
    let b = p[(corner + 2) % 3] - p[corner];
    Some(a.angle_between(b)).filter(|angle| angle.is_finite())
}

fn finish(sum: Vec3) -> Vec3 {
    sum.try_normalize().unwrap_or(Vec3::Z)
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

    #[test]
    fn one_vertex_alone_gets_the_same_normal_bit_for_bit_even_on_a_degenerate_fan() {
        // A fan around vertex 0 and, at vertex 5, two triangles of zero area only.
        let positions = vec![
            Vec3::ZERO,
            Vec3::new(1.0, 0.1, 0.2),
            Vec3::new(0.3, 1.0, -0.1),
            Vec3::new(-1.0, 0.2, 0.3),
            Vec3::new(0.1, -1.0, 0.2),
            Vec3::new(5.0, 5.0, 5.0),
            Vec3::new(6.0, 6.0, 6.0),
            Vec3::new(7.0, 7.0, 7.0),
        ];
        let triangles = vec![
            [0, 1, 2],
            [0, 2, 3],
            [0, 3, 4],
            [0, 4, 1],
            [5, 6, 7],
            [7, 6, 5],
        ];
        let all = angle_weighted_normals(&positions, &triangles);
        for v in 0..positions.len() as u32 {
            let around: Vec<u32> = (0..triangles.len() as u32)
                .filter(|&t| triangles[t as usize].contains(&v))
                .collect();
            let one = angle_weighted_normal(&positions, &triangles, &around, v);
            assert_eq!(one.to_array(), all[v as usize].to_array(), "vertex {v}");
        }
        assert_eq!(all[5], Vec3::Z, "an all-degenerate fan points along +Z");
    }
}
