//! The rasteriser on dense faces: the default face and the default face Loop-subdivided
//! to about 135k, 540k and 2.2M triangles (a dense clinical scan's density), at 256²,
//! 1024² and 2048², on all cores. `raster/*` is the raster alone (setup, visibility,
//! G-buffer); `frame/*` the whole frame with exact Phong. Throughput is mesh triangles,
//! so criterion's time per element is the cost per triangle.

use std::sync::Arc;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use visage_mesh::shapes::dense_face;
use visage_render::raster::Raster;
use visage_render::{Renderer, Scene, Shading, ShadingMode};

fn raster(c: &mut Criterion) {
    for steps in 0..=4u32 {
        if steps == 1 {
            continue;
        }
        let scene = Scene::new(Arc::new(dense_face(steps)));
        let triangles = scene.mesh.triangle_count();
        let label = format!("{}k", triangles.div_ceil(1000));
        let mut group = c.benchmark_group(format!("raster/{label}"));
        group.throughput(Throughput::Elements(triangles as u64));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(2));
        let mut raster = Raster::default();
        for size in [256u32, 1024, 2048] {
            group.bench_function(BenchmarkId::from_parameter(size), |b| {
                b.iter(|| raster.rasterize(&scene, size, size))
            });
        }
        group.finish();
        let mut group = c.benchmark_group(format!("frame/{label}"));
        group.throughput(Throughput::Elements(triangles as u64));
        group.sample_size(10);
        group.warm_up_time(Duration::from_millis(500));
        group.measurement_time(Duration::from_secs(2));
        let mut renderer = Renderer::default();
        let phong = Shading::new(ShadingMode::Phong);
        for size in [256u32, 1024, 2048] {
            group.bench_function(BenchmarkId::from_parameter(size), |b| {
                b.iter(|| renderer.render(&scene, size, size, &phong).width)
            });
        }
        group.finish();
    }
}

criterion_group!(benches, raster);
criterion_main!(benches);
