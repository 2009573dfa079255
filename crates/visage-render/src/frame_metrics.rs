//! Error metrics of a frame against a reference frame of the same scene: NMSE (colour,
//! diffuse and specular intensities), PSNR, maximum error in 8-bit LSB and the share
//! of pixels more than one LSB off, overall and per region.
//!
//! All on linear values over the reference's covered pixels; one LSB is 1/255 of
//! linear intensity.

use serde::Serialize;

use crate::frame::Frame;

/// Errors of a frame against a reference.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Pixels compared.
    pub pixels: usize,
    /// `Σ(X − R)² / ΣR²` over the RGB channels.
    pub nmse: f64,
    /// NMSE of the diffuse intensity alone (NaN unless both frames recorded their
    /// intensities, see `Shading::record_intensities`).
    pub nmse_diffuse: f64,
    /// NMSE of the specular intensity alone.
    pub nmse_specular: f64,
    /// `10·log10(1 / MSE)`, peak 1 (linear); infinite for identical frames.
    pub psnr_db: f64,
    /// Largest channel error, in 8-bit LSB.
    pub max_err_lsb: f64,
    /// Share of pixels whose largest channel error exceeds one LSB.
    pub over_1lsb_frac: f64,
}

/// Running sums behind [`ErrorStats`]; public so a renderer that reduces on its own
/// (the GPU's) turns its sums into the same figures.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ErrorSums {
    /// Pixels summed.
    pub pixels: usize,
    /// `Σ(X − R)²` over the RGB channels.
    pub err: f64,
    /// `ΣR²` over the RGB channels.
    pub energy: f64,
    /// Diffuse intensity: `Σ(X − R)²`.
    pub err_d: f64,
    /// Diffuse intensity: `ΣR²`.
    pub energy_d: f64,
    /// Specular intensity: `Σ(X − R)²`.
    pub err_s: f64,
    /// Specular intensity: `ΣR²`.
    pub energy_s: f64,
    /// Largest channel error (linear, not LSB).
    pub max_err: f64,
    /// Pixels whose largest channel error exceeds one LSB.
    pub over: usize,
    /// Some pixel lacked recorded intensities: their NMSE is NaN.
    pub intensities_missing: bool,
}

impl ErrorSums {
    /// Pixel `i` of a frame against itself: no error, so only the count and whether
    /// its intensities are recorded (what [`add`](Self::add) would find).
    fn add_identical(&mut self, frame: &Frame, i: usize) {
        self.pixels += 1;
        if i >= frame.diffuse.len() || i >= frame.specular.len() {
            self.intensities_missing = true;
        }
    }

    fn add(&mut self, test: &Frame, reference: &Frame, i: usize) {
        self.pixels += 1;
        let mut worst = 0.0f64;
        for (x, r) in [
            (test.r[i], reference.r[i]),
            (test.g[i], reference.g[i]),
            (test.b[i], reference.b[i]),
        ] {
            let (x, r) = (f64::from(x), f64::from(r));
            self.err += (x - r) * (x - r);
            self.energy += r * r;
            worst = worst.max((x - r).abs());
        }
        if let (Some(xd), Some(rd), Some(xs), Some(rs)) = (
            test.diffuse.get(i),
            reference.diffuse.get(i),
            test.specular.get(i),
            reference.specular.get(i),
        ) {
            let (xd, rd, xs, rs) = (
                f64::from(*xd),
                f64::from(*rd),
                f64::from(*xs),
                f64::from(*rs),
            );
            self.err_d += (xd - rd) * (xd - rd);
            self.energy_d += rd * rd;
            self.err_s += (xs - rs) * (xs - rs);
            self.energy_s += rs * rs;
        } else {
            self.intensities_missing = true;
        }
        self.max_err = self.max_err.max(worst);
        self.over += usize::from(worst * 255.0 > 1.0);
    }

    /// Adds `other`'s sums (another part of the same frame) to these.
    pub fn merge(&mut self, other: &ErrorSums) {
        self.pixels += other.pixels;
        self.err += other.err;
        self.energy += other.energy;
        self.err_d += other.err_d;
        self.energy_d += other.energy_d;
        self.err_s += other.err_s;
        self.energy_s += other.energy_s;
        self.max_err = self.max_err.max(other.max_err);
        self.over += other.over;
        self.intensities_missing |= other.intensities_missing;
    }

    /// The figures of these sums.
    pub fn stats(&self) -> ErrorStats {
        let ratio = |e: f64, r: f64| if r > 0.0 { e / r } else { 0.0 };
        let intensity_ratio = |e: f64, r: f64| {
            if self.intensities_missing {
                f64::NAN
            } else {
                ratio(e, r)
            }
        };
        let mse = self.err / (3 * self.pixels.max(1)) as f64;
        ErrorStats {
            pixels: self.pixels,
            nmse: ratio(self.err, self.energy),
            nmse_diffuse: intensity_ratio(self.err_d, self.energy_d),
            nmse_specular: intensity_ratio(self.err_s, self.energy_s),
            psnr_db: if mse > 0.0 {
                -10.0 * mse.log10()
            } else {
                f64::INFINITY
            },
            max_err_lsb: self.max_err * 255.0,
            over_1lsb_frac: self.over as f64 / self.pixels.max(1) as f64,
        }
    }
}

/// Errors of `test` against `reference` over the reference's covered pixels.
pub fn error_stats(test: &Frame, reference: &Frame) -> ErrorStats {
    let n = reference.r.len().min(test.r.len());
    // Exact Phong measured against itself (the app's Phong view) has no error to sum.
    let same = std::ptr::eq(test, reference);
    chunked_sums(n, |range, sums: &mut ErrorSums| {
        for i in range {
            if !reference.covered(i) {
                continue;
            }
            if same {
                sums.add_identical(reference, i);
            } else {
                sums.add(test, reference, i);
            }
        }
    })
    .stats()
}

/// Pixels per chunk of the parallel sums: fixed, so the sums (added chunk by chunk in
/// order) are the same for any thread count.
const SUM_CHUNK_PX: usize = 1 << 14;

/// `add`'s sums over `0..n` in chunks of [`SUM_CHUNK_PX`] on the rayon pool, merged in
/// chunk order.
fn chunked_sums<S: Default + Send + Merge>(
    n: usize,
    add: impl Fn(std::ops::Range<usize>, &mut S) + Sync,
) -> S {
    use rayon::prelude::*;
    let parts: Vec<S> = (0..n.div_ceil(SUM_CHUNK_PX))
        .into_par_iter()
        .map(|c| {
            let mut sums = S::default();
            add(c * SUM_CHUNK_PX..((c + 1) * SUM_CHUNK_PX).min(n), &mut sums);
            sums
        })
        .collect();
    let mut total = S::default();
    for part in &parts {
        total.merge_from(part);
    }
    total
}

/// Sums that parts of a frame add up separately.
trait Merge {
    fn merge_from(&mut self, other: &Self);
}

impl Merge for ErrorSums {
    fn merge_from(&mut self, other: &Self) {
        self.merge(other);
    }
}

/// One [`ErrorSums`] per region label 0–7.
#[derive(Default)]
struct RegionSums([ErrorSums; 8]);

impl Merge for RegionSums {
    fn merge_from(&mut self, other: &Self) {
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            a.merge(b);
        }
    }
}

/// Errors per region label (`regions` per pixel, as in the G-buffer), for every label
/// 0–7 that has pixels.
pub fn error_stats_by_region(
    test: &Frame,
    reference: &Frame,
    regions: &[u8],
) -> Vec<(u8, ErrorStats)> {
    let n = reference.r.len().min(test.r.len()).min(regions.len());
    let same = std::ptr::eq(test, reference);
    let sums = chunked_sums(n, |range, sums: &mut RegionSums| {
        for i in range {
            if !reference.covered(i) {
                continue;
            }
            let region = &mut sums.0[(regions[i] as usize).min(7)];
            if same {
                region.add_identical(reference, i);
            } else {
                region.add(test, reference, i);
            }
        }
    });
    sums.0
        .iter()
        .enumerate()
        .filter(|(_, s)| s.pixels > 0)
        .map(|(id, s)| (id as u8, s.stats()))
        .collect()
}

/// How many covered pixels have their largest channel error (8-bit LSB) in each of
/// `bins` equal bins from 0 to `max_lsb`; errors beyond go to the last bin.
pub fn error_histogram(test: &Frame, reference: &Frame, bins: usize, max_lsb: f64) -> Vec<u64> {
    let n = reference.r.len().min(test.r.len());
    let bins = bins.max(1);
    chunked_sums(n, |range, counts: &mut Histogram| {
        counts.0.resize(bins, 0);
        if std::ptr::eq(test, reference) {
            counts.0[0] += range.filter(|&i| reference.covered(i)).count() as u64;
            return;
        }
        for i in range {
            if !reference.covered(i) {
                continue;
            }
            let worst = [
                (test.r[i], reference.r[i]),
                (test.g[i], reference.g[i]),
                (test.b[i], reference.b[i]),
            ]
            .iter()
            .map(|(x, r)| (f64::from(*x) - f64::from(*r)).abs() * 255.0)
            .fold(0.0, f64::max);
            let bin = (worst / max_lsb.max(1e-9) * bins as f64) as usize;
            counts.0[bin.min(bins - 1)] += 1;
        }
    })
    .0
    .into_iter()
    .chain(std::iter::repeat(0))
    .take(bins)
    .collect()
}

/// Pixel counts per bin.
#[derive(Default)]
struct Histogram(Vec<u64>);

impl Merge for Histogram {
    fn merge_from(&mut self, other: &Self) {
        if self.0.len() < other.0.len() {
            self.0.resize(other.0.len(), 0);
        }
        for (a, b) in self.0.iter_mut().zip(&other.0) {
            *a += b;
        }
    }
}

/// NMSE of `test` against `reference` (see [`error_stats`]).
pub fn nmse(test: &Frame, reference: &Frame) -> f64 {
    error_stats(test, reference).nmse
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    fn frame(values: &[f32]) -> Frame {
        let mut f = Frame::new(values.len() as u32, 1, Vec3::ZERO);
        for (i, v) in values.iter().enumerate() {
            (f.r[i], f.g[i], f.b[i]) = (*v, *v, *v);
            f.diffuse[i] = *v;
            f.specular[i] = *v * 0.5;
            f.triangle[i] = 0;
        }
        f
    }

    #[test]
    fn sums_over_chunks_are_the_same_on_any_thread_count() {
        // Several chunks' worth of pixels with errors that do not add up exactly.
        let n = 3 * SUM_CHUNK_PX + 77;
        let values: Vec<f32> = (0..n).map(|i| ((i * 7919) % 1000) as f32 / 997.0).collect();
        let reference = frame(&values);
        let test = frame(&values.iter().map(|v| v * 1.001 + 1e-4).collect::<Vec<_>>());
        let regions: Vec<u8> = (0..n).map(|i| (i % 5) as u8).collect();
        let on = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("a pool")
                .install(|| {
                    (
                        error_stats(&test, &reference),
                        error_stats_by_region(&test, &reference, &regions),
                        error_histogram(&test, &reference, 16, 2.0),
                    )
                })
        };
        let one = on(1);
        assert_eq!(one, on(2));
        // A frame against itself takes the shortcut and gives what the sums give for
        // an identical copy.
        let copy = reference.clone();
        assert_eq!(
            error_stats(&reference, &reference),
            error_stats(&copy, &reference)
        );
        assert_eq!(
            error_stats_by_region(&reference, &reference, &regions),
            error_stats_by_region(&copy, &reference, &regions)
        );
        assert_eq!(
            error_histogram(&reference, &reference, 16, 2.0),
            error_histogram(&copy, &reference, 16, 2.0)
        );
        assert_eq!(one, on(5));
        assert_eq!(one.2.iter().sum::<u64>(), n as u64);
        assert_eq!(one.1.iter().map(|(_, s)| s.pixels).sum::<usize>(), n);
    }

    #[test]
    fn hand_computed_values() {
        let reference = frame(&[0.5, 0.25, 1.0, 0.0]);
        let test = frame(&[0.5, 0.25 + 2.0 / 255.0, 1.0 - 0.5 / 255.0, 0.0]);
        let s = error_stats(&test, &reference);
        // Errors per channel: 0, 2/255, 0.5/255, 0 (three channels each).
        let err = 3.0 * ((2.0f64 / 255.0).powi(2) + (0.5f64 / 255.0).powi(2));
        let energy = 3.0 * (0.25 + 0.0625 + 1.0);
        // The test values pass through f32, hence relative tolerances.
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-4 * b.abs();
        assert!(close(s.nmse, err / energy), "{}", s.nmse);
        let mse = err / 12.0;
        assert!(close(s.psnr_db, -10.0 * mse.log10()));
        assert!(close(s.max_err_lsb, 2.0));
        // Largest channel errors 0, 2, 0.5 and 0 LSB, in 1.5-LSB bins up to 6 LSB.
        assert_eq!(error_histogram(&test, &reference, 4, 6.0), vec![3, 1, 0, 0]);
        // Beyond the range (0.6-LSB bins up to 1.2): the 2-LSB pixel in the last bin.
        assert_eq!(error_histogram(&test, &reference, 2, 1.2), vec![3, 1]);
        assert_eq!(s.over_1lsb_frac, 0.25);
        assert!(close(s.nmse_diffuse, err / energy));
        assert!(close(s.nmse_specular, err / energy));
        assert_eq!(error_stats(&reference, &reference).psnr_db, f64::INFINITY);
        let per_region = error_stats_by_region(&test, &reference, &[1, 1, 2, 2]);
        assert_eq!(per_region.len(), 2);
        assert!(close(per_region[1].1.max_err_lsb, 0.5));
    }
}
