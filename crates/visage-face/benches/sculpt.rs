//! A brush dab on a 100k-vertex mesh (target ≤ 5 ms), for each tool; and the edits of a
//! 1M-class face (targets: slider step ≤ 30 ms, dab ≤ 5 ms, landmark move with
//! re-segmentation ≤ 0.5 s, undo and redo ≤ 30 ms, regions ≤ 2 s): the default face
//! subdivided to 540k triangles, and the Lee Perry-Smith scan subdivided to 1.13M when
//! `../shared/assets` has it.

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::Vec3;
use visage_face::regions::{
    Labels, Landmark, Landmarks, MeshContext, Region, SymmetryPlane, segment, symmetry_plane,
};
use visage_face::sculpt::{Brush, History, Procedure, ProcedureKind, RegionMask, Sculpt, Tool};
use visage_mesh::Mesh;
use visage_mesh::shapes::{dense_face, icosphere};
use visage_mesh::subdivide::loop_subdivide;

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
    let mut sculpt = Sculpt::new(
        MeshContext::new(Arc::new(mesh)),
        labels,
        Landmarks::default(),
        plane,
    );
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

/// The dense faces: the default face ×64 and, when present, the scan ×64.
fn dense_meshes() -> Vec<(&'static str, Mesh)> {
    let mut meshes = vec![("face-540k", dense_face(3))];
    let scan = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/assets/scans/leeperrysmith/LeePerrySmith.obj");
    match Mesh::load(&scan) {
        Ok(mut mesh) => {
            for _ in 0..3 {
                mesh = loop_subdivide(&mesh);
            }
            meshes.push(("lps-1.13m", mesh));
        }
        Err(e) => eprintln!("SKIPPED the 1.13M-triangle scan: {e}"),
    }
    meshes
}

fn chin(projection_mm: f32) -> Vec<Procedure> {
    let mut p = Procedure::new(ProcedureKind::Chin);
    p.set("projection", projection_mm).expect("in range");
    vec![p]
}

fn dense_edits(c: &mut Criterion) {
    for (name, mesh) in dense_meshes() {
        let mut group = c.benchmark_group(format!("dense/{name}"));
        group
            .sample_size(10)
            .warm_up_time(Duration::from_secs(1))
            .measurement_time(Duration::from_secs(4));
        let mesh = Arc::new(mesh);
        group.bench_function("open (context, regions, plane, sculpt)", |b| {
            b.iter(|| {
                let context = MeshContext::new(Arc::clone(&mesh));
                let seg = segment(&context, None).expect("a face");
                let plane = symmetry_plane(&context, &seg.labels);
                Sculpt::new(context, seg.labels, seg.landmarks, plane)
            })
        });
        let context = MeshContext::new(Arc::clone(&mesh));
        group.bench_function("regions (segment)", |b| {
            b.iter(|| segment(&context, None).expect("a face"))
        });
        let seg = segment(&context, None).expect("a face");
        let plane = symmetry_plane(&context, &seg.labels);
        let mut sculpt = Sculpt::new(context, seg.labels, seg.landmarks.clone(), plane);
        let mut history = History::default();
        history.set_procedures(&mut sculpt, "chin", chin(3.0));
        let mut step = 0;
        group.bench_function("slider step (chin.projection)", |b| {
            b.iter(|| {
                step += 1;
                history.set_procedures(&mut sculpt, "chin", chin(3.0 + 0.1 * (step % 2) as f32));
            })
        });
        group.bench_function("undo + redo of a slider step", |b| {
            b.iter(|| {
                history.undo(&mut sculpt);
                history.redo(&mut sculpt);
            })
        });
        let unit = mesh.unit_mm;
        let cheek = seg.landmarks.get(Landmark::LeftEye).expect("eye") * unit - Vec3::Y * 25.0;
        let (v, _) = sculpt.vertex_index().nearest(cheek).expect("a vertex");
        let brush = Brush {
            radius_mm: 10.0,
            strength: 0.01,
            ..Brush::new(Tool::Inflate)
        };
        group.bench_function("dab (inflate, r 10 mm)", |b| {
            b.iter(|| sculpt.dab(&brush, sculpt.current_mm()[v], Vec3::ZERO))
        });
        let masked = Brush {
            mirror: true,
            mask: Some(RegionMask::only(&[Region::Cheeks], 5.0)),
            ..brush
        };
        group.bench_function("dab (inflate, mirrored, masked)", |b| {
            b.iter(|| sculpt.dab(&masked, sculpt.current_mm()[v], Vec3::ZERO))
        });
        let corner = seg
            .landmarks
            .get(Landmark::LeftMouthCorner)
            .expect("corner");
        let mut moved = 0;
        group.bench_function("landmark move + re-segmentation", |b| {
            b.iter(|| {
                moved += 1;
                let mut landmarks = sculpt.landmarks().clone();
                let to = corner + Vec3::X * (1.0 + (moved % 2) as f32) / unit;
                landmarks.insert(Landmark::LeftMouthCorner, to);
                let command = sculpt
                    .move_landmarks("move left_mouth_corner", &landmarks)
                    .expect("segments");
                history.apply(&mut sculpt, command);
            })
        });
        group.bench_function("undo + redo of a landmark move", |b| {
            b.iter(|| {
                history.undo(&mut sculpt);
                history.redo(&mut sculpt);
            })
        });
        group.finish();
    }
}

criterion_group!(benches, dabs, dense_edits);
criterion_main!(benches);
