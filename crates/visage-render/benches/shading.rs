//! Shading cost per covered pixel on the default face, one thread, every mode side by
//! side in one run: criterion's throughput is covered pixels, so its time per element
//! is ns/px. `shade/*` times only the shading inside real frames (each band is shaded
//! right after it is rasterised, from cache); `frame/*` is the whole frame.

use std::sync::Arc;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use rayon::ThreadPool;
use visage_mesh::default_face::default_face;
use visage_render::{Renderer, Scene, Shading, ShadingMode};

/// Shading CPU time of `iters` frames.
fn shading_time(
    pool: &ThreadPool,
    renderer: &mut Renderer,
    scene: &Scene,
    size: u32,
    mode: ShadingMode,
    iters: u64,
) -> Duration {
    (0..iters)
        .map(|_| {
            pool.install(|| renderer.render(scene, size, size, &Shading::new(mode)));
            Duration::from_secs_f64(renderer.shade_cpu_ms * 1e-3)
        })
        .sum()
}

fn shading(c: &mut Criterion) {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .expect("a one-thread pool");
    let scene = Scene::new(Arc::new(default_face()));
    // Exact Phong with the key light alone, for comparison with single-light figures.
    let mut key_only = scene.clone();
    key_only.lights.truncate(1);
    for size in [512u32, 1024] {
        let mut renderer = Renderer::default();
        pool.install(|| renderer.render(&scene, size, size, &Shading::new(ShadingMode::Phong)));
        let covered = renderer.frame.covered_px() as u64;
        let mut group = c.benchmark_group(format!("shade/{size}"));
        group.throughput(Throughput::Elements(covered));
        for mode in ShadingMode::ALL {
            group.bench_function(BenchmarkId::from_parameter(mode), |b| {
                b.iter_custom(|iters| shading_time(&pool, &mut renderer, &scene, size, mode, iters))
            });
        }
        group.bench_function(BenchmarkId::from_parameter("phong-1-light"), |b| {
            b.iter_custom(|iters| {
                shading_time(
                    &pool,
                    &mut renderer,
                    &key_only,
                    size,
                    ShadingMode::Phong,
                    iters,
                )
            })
        });
        group.finish();
        let mut group = c.benchmark_group(format!("frame/{size}"));
        group.throughput(Throughput::Elements(covered));
        for mode in [ShadingMode::Phong, ShadingMode::Gouraud] {
            group.bench_function(BenchmarkId::from_parameter(mode), |b| {
                b.iter(|| {
                    pool.install(|| {
                        renderer
                            .render(&scene, size, size, &Shading::new(mode))
                            .width
                    })
                })
            });
        }
        group.finish();
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(20).measurement_time(Duration::from_secs(3));
    targets = shading
}
criterion_main!(benches);
