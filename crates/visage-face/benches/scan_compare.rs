//! Scan-to-scan registration and comparison, whole (landmark fit, ICP on the stable
//! mask, the distance map and its per-region summary), on the recovery experiment at
//! 17k, 68k, 270k and 1.08M vertices (the default face subdivided 1–4 times); each
//! size's accuracy against the truth and one timed run are printed, and criterion
//! times the sizes up to 300k vertices (at 1M ten samples would take minutes).

#[path = "../tests/support/recovery.rs"]
mod recovery;

use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use recovery::{Scan, default_mask, recover, register, second_scan};
use visage_face::scan_compare::compare_surfaces;
use visage_mesh::shapes::dense_face;

fn compare(c: &mut Criterion) {
    let steps: Vec<u32> = std::env::var("VISAGE_COMPARE_STEPS")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![1, 2, 3, 4]);
    let mut group = c.benchmark_group("compare_scans");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    for step in steps {
        let a = Scan::of(dense_face(step));
        let (mesh, truth) = second_scan(&a, 0.2);
        let b = Scan::of(mesh);
        let n = a.context.topology().len();
        let r = recover(&a, &b, &truth);
        eprintln!(
            "{n} vertices: mask {} · {} ICP iterations · RMS {:.3} mm · recovered to {:.4}° and {:.4} mm · chin RMS vs truth {:.3} mm, peak {:.2} mm, volume {:.3} ml (procedure {:.3} ml) · forehead mean {:+.3} mm · coverage {:.3} · register {:.2} s, compare {:.2} s",
            r.registration.mask_vertices,
            r.registration.icp.iterations,
            r.registration.icp.rms_mm,
            r.angle_deg,
            r.shift_mm,
            r.chin_rms_mm,
            r.chin.peak_mm,
            r.chin.volume_ml,
            truth.chin_volume_ml,
            r.forehead.mean_mm,
            r.comparison.coverage,
            r.register_s,
            r.compare_s
        );
        if n > 300_000 {
            continue;
        }
        let mask = default_mask(&a);
        group.bench_function(format!("register_and_compare/{n}"), |bench| {
            bench.iter(|| {
                let registration = register(&a, &b, &mask);
                compare_surfaces(
                    &a.face(),
                    &a.seg.labels,
                    &b.face(),
                    registration.reference_from_scan,
                )
            })
        });
    }
    group.finish();
}

criterion_group!(benches, compare);
criterion_main!(benches);
