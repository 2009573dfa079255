//! Error metrics between a frame and a reference frame.

use crate::frame::Frame;

/// Normalised mean squared error over the reference's covered pixels, on linear RGB:
/// `Σ(X − R)² / ΣR²`.
pub fn nmse(test: &Frame, reference: &Frame) -> f64 {
    let (mut err, mut energy) = (0.0f64, 0.0f64);
    for i in 0..reference.r.len().min(test.r.len()) {
        if !reference.covered(i) {
            continue;
        }
        for (x, r) in [
            (test.r[i], reference.r[i]),
            (test.g[i], reference.g[i]),
            (test.b[i], reference.b[i]),
        ] {
            let d = f64::from(x) - f64::from(r);
            err += d * d;
            energy += f64::from(r) * f64::from(r);
        }
    }
    if energy > 0.0 { err / energy } else { 0.0 }
}
