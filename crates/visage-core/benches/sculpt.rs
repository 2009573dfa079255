//! A brush dab on a 100k-vertex mesh (target ≤ 5 ms), for each tool.

use std::sync::Arc;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use visage_core::mesh::shapes::icosphere;
use visage_core::regions::{Labels, Landmarks, Region, SymmetryPlane};
use visage_core::sculpt::{Brush, RegionMask, Sculpt, Tool};

fn dabs(c: &mut Criterion) {
    // Subdivision 7 of an icosahedron: 163,842 vertices; radius 100 mm.
    let mut mesh = icosphere(1.0, 7);
    mesh.unit_mm = 100.0;
    let n = mesh.positions.len();
    // The front cap is "nose", the rest "cheeks": the masked brush feathers at the edge.
    let labels: Vec<u8> = mesh
        .positions
        .iter()
        .map(|p| if p.z > 0.9 { 1 } else { 4 })
        .collect();
    let labels = Labels::new(labels, n).expect("labels");
    let plane = SymmetryPlane {
        normal: Vec3::X,
        offset: 0.0,
    };
    let mut sculpt = Sculpt::new(Arc::new(mesh), labels, Landmarks::default(), plane);
    let centre = Vec3::new(0.0, 0.0, 100.0);
    let mut group = c.benchmark_group("dab/164k-vertices/r10mm");
    for tool in [
        Tool::Grab,
        Tool::Inflate,
        Tool::Smooth {
            preserve_volume: true,
        },
        Tool::Flatten,
        Tool::Pinch,
    ] {
        let brush = Brush {
            radius_mm: 10.0,
            strength: 0.01,
            ..Brush::new(tool)
        };
        group.bench_function(tool.to_string(), |b| {
            b.iter(|| sculpt.dab(&brush, centre, Vec3::new(0.01, 0.0, 0.0)))
        });
    }
    let mirrored = Brush {
        radius_mm: 10.0,
        strength: 0.01,
        mirror: true,
        ..Brush::new(Tool::Inflate)
    };
    group.bench_function("inflate-mirrored", |b| {
        b.iter(|| sculpt.dab(&mirrored, Vec3::new(30.0, 0.0, 95.0), Vec3::ZERO))
    });
    let masked = Brush {
        radius_mm: 10.0,
        strength: 0.01,
        mask: Some(RegionMask::only(&[Region::Nose], 5.0)),
        ..Brush::new(Tool::Inflate)
    };
    group.bench_function("inflate-masked", |b| {
        b.iter(|| sculpt.dab(&masked, centre, Vec3::ZERO))
    });
    group.finish();
}

criterion_group!(benches, dabs);
criterion_main!(benches);
