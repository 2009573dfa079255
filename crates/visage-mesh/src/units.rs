use glam::Vec3;

/// Typical adult head breadth above the ears, in millimetres.
const HEAD_BREADTH_MM: f32 = 150.0;

/// Guesses millimetres per mesh unit from the head's breadth: the width of the mesh at a
/// slice half a head-breadth below its top (the temples, above the ears, so shoulders
/// and ears do not count). Snaps to mm, cm, dm, m or inch when within 20 %.
pub fn guess_unit_mm(positions: &[Vec3]) -> f32 {
    let top = positions
        .iter()
        .map(|p| p.y)
        .fold(f32::NEG_INFINITY, f32::max);
    if !top.is_finite() {
        return 1.0;
    }
    // Find depth d below the top with d = width(d) / 2, by fixed-point iteration.
    let width_at = |depth: f32| {
        let band = (depth * 0.1).max(f32::EPSILON);
        let (lo, hi) = positions
            .iter()
            .filter(|p| (p.y - (top - depth)).abs() <= band)
            .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.x), hi.max(p.x))
            });
        if hi > lo { hi - lo } else { 0.0 }
    };
    let (min_y, max_y) = positions
        .iter()
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.y), hi.max(p.y))
        });
    let mut depth = (max_y - min_y) * 0.1;
    for _ in 0..12 {
        let w = width_at(depth);
        if w <= 0.0 {
            break;
        }
        depth = 0.5 * w;
    }
    let breadth = width_at(depth);
    if breadth <= 0.0 || !breadth.is_finite() {
        return 1.0;
    }
    let guess = HEAD_BREADTH_MM / breadth;
    for unit in [1.0, 10.0, 100.0, 1000.0, 25.4] {
        if (guess / unit - 1.0).abs() < 0.2 {
            return unit;
        }
    }
    guess
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An ellipsoidal "head" 150 wide and 220 tall, in the given unit.
    fn head(unit_mm: f32) -> Vec<Vec3> {
        let mut v = Vec::new();
        for i in 0..40 {
            for j in 0..40 {
                let th = std::f32::consts::PI * i as f32 / 39.0;
                let ph = std::f32::consts::TAU * j as f32 / 40.0;
                v.push(
                    Vec3::new(
                        75.0 * th.sin() * ph.cos(),
                        110.0 * th.cos(),
                        90.0 * th.sin() * ph.sin(),
                    ) / unit_mm,
                );
            }
        }
        v
    }

    #[test]
    fn guesses_standard_units() {
        for unit in [1.0, 10.0, 100.0, 1000.0] {
            assert_eq!(guess_unit_mm(&head(unit)), unit);
        }
    }
}
