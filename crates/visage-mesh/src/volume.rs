//! The volume between two surfaces of the same triangulation: one triangle's prism.

use glam::{DVec3, Vec3};

/// The signed volume, mm³, of the prism between triangle `bottom` and the same
/// triangle moved to `top` (corner by corner), positive where `top` lies on the side
/// `bottom`'s counter-clockwise normal points to. Its closed surface is the two
/// triangles and three side quads, each quad split about its centroid into four
/// triangles, so a side shared by two prisms is split the same way from both: the
/// prisms of a mesh tile the space between the surfaces exactly (divergence theorem,
/// in f64 about the first corner).
pub fn prism_volume_mm3(bottom: [Vec3; 3], top: [Vec3; 3]) -> f64 {
    let origin = bottom[0].as_dvec3();
    let b = bottom.map(|p| p.as_dvec3() - origin);
    let t = top.map(|p| p.as_dvec3() - origin);
    let tri = |a: DVec3, b: DVec3, c: DVec3| a.dot(b.cross(c));
    // Top as the bottom's orientation (outward when top lies outside), bottom reversed.
    let mut six = tri(t[0], t[1], t[2]) - tri(b[0], b[1], b[2]);
    for (i, j) in [(0, 1), (1, 2), (2, 0)] {
        let m = (b[i] + b[j] + t[i] + t[j]) * 0.25;
        six += tri(b[i], b[j], m) + tri(b[j], t[j], m) + tri(t[j], t[i], m) + tri(t[i], b[i], m);
    }
    six / 6.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_right_prism_is_its_base_times_its_height() {
        let bottom = [Vec3::ZERO, Vec3::X * 2.0, Vec3::Y * 3.0];
        let moved = bottom.map(|p| p + Vec3::new(100.0, 0.0, 0.0));
        let lifted = moved.map(|p| p + Vec3::Z * 1.5);
        assert!((prism_volume_mm3(moved, lifted) - 4.5).abs() < 1e-9);
        assert!((prism_volume_mm3(moved, moved.map(|p| p - Vec3::Z)) + 3.0).abs() < 1e-9);
        // A slanted prism has the same volume (Cavalieri).
        let sheared = bottom.map(|p| p + Vec3::new(0.7, -0.4, 1.5));
        assert!((prism_volume_mm3(bottom, sheared) - 4.5).abs() < 1e-9);
        // A tent: one corner lifted by h is a tetrahedron of base × h / 3.
        let mut tent = bottom;
        tent[2].z = 2.0;
        assert!((prism_volume_mm3(bottom, tent) - 2.0).abs() < 1e-9);
    }
}
