//! Timings of the app's edit paths on a dense mesh, through the calls the app makes:
//! opening (load, regions, editable face), then per edit the core's work (what the edit
//! worker applies) and the rest of the worker's job (the edited mesh and the edit
//! snapshot the viewport shows). `cargo run --release --example dense_edits -- MESH.obj`

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context;
use glam::Vec3;
use visage::app::{Document, Edit, Edited, Steps};
use visage_face::regions::Landmark;
use visage_face::sculpt::{Brush, FacePoint, ProcedureKind, Tool};

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn ms<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let t = Instant::now();
    let r = f();
    (r, t.elapsed().as_secs_f64() * 1e3)
}

/// Applies `edit` as the edit worker does; returns (core ms, mesh and snapshot ms).
fn timed(doc: &mut Document, edit: &Edit) -> anyhow::Result<(f64, f64)> {
    let mut state = doc.editable();
    let (note, core) = ms(|| state.apply(edit));
    note?;
    let (edited, finish) = ms(|| Edited::of(state, &doc.scene));
    doc.take(edited);
    Ok((core, finish))
}

fn report(what: &str, times: &[(f64, f64)]) {
    let core: Vec<f64> = times.iter().map(|t| t.0).collect();
    let rest: Vec<f64> = times.iter().map(|t| t.1).collect();
    println!(
        "{what}: core median {:.2} ms, + mesh and snapshot {:.1} ms ({} runs)",
        median(core),
        median(rest),
        times.len()
    );
}

fn main() -> anyhow::Result<()> {
    let path = PathBuf::from(std::env::args().nth(1).context("usage: dense_edits MESH")?);
    let (doc, open_ms) = ms(|| Document::open(&path, &Steps::unobserved()));
    let (mut doc, _) = doc?;
    println!(
        "{}: {} vertices, {} triangles; {} threads",
        path.display(),
        doc.sculpt().vertex_count(),
        doc.sculpt().original().triangle_count(),
        rayon::current_num_threads()
    );
    println!("open (load + regions + editable face): {open_ms:.0} ms");
    let mut slider = Vec::new();
    for i in 1..=8 {
        let edit = Edit::Procedure {
            kind: ProcedureKind::Chin,
            key: "projection".into(),
            value: 0.5 * i as f32,
        };
        slider.push(timed(&mut doc, &edit)?);
    }
    report("slider step (chin.projection)", &slider);
    let unit = doc.sculpt().original().unit_mm;
    let cheek = doc
        .sculpt()
        .landmarks()
        .get(Landmark::LeftEye)
        .context("eye")?
        * unit
        - Vec3::Y * 25.0;
    let brush = Brush {
        radius_mm: 10.0,
        strength: 0.05,
        ..Brush::new(Tool::Inflate)
    };
    let mut dabs = Vec::new();
    for i in 0..20 {
        let near = cheek + Vec3::X * i as f32 * 0.5;
        let v = doc.sculpt().vertex_index().nearest(near).map_or(0, |n| n.0);
        let edit = Edit::Dab {
            brush,
            at: FacePoint::at_vertex(doc.sculpt(), v).context("a vertex")?,
            drag_mm: Vec3::ZERO,
        };
        dabs.push(timed(&mut doc, &edit)?);
    }
    report("dab (inflate, r 10 mm)", &dabs);
    timed(
        &mut doc,
        &Edit::EndStroke {
            name: "inflate stroke".into(),
        },
    )?;
    let corner = doc
        .sculpt()
        .landmarks()
        .get(Landmark::LeftMouthCorner)
        .context("corner")?
        * unit;
    let mut moves = Vec::new();
    for i in 1..=3 {
        let near = corner + Vec3::X * 2.0 * i as f32;
        let v = doc.sculpt().vertex_index().nearest(near).map_or(0, |n| n.0);
        let edit = Edit::MoveLandmark {
            landmark: Landmark::LeftMouthCorner,
            to: FacePoint::at_vertex(doc.sculpt(), v).context("a vertex")?,
        };
        moves.push(timed(&mut doc, &edit)?);
    }
    report("landmark move + re-segmentation", &moves);
    let (mut undo, mut redo) = (Vec::new(), Vec::new());
    for _ in 0..5 {
        undo.push(timed(&mut doc, &Edit::Undo)?);
    }
    for _ in 0..5 {
        redo.push(timed(&mut doc, &Edit::Redo)?);
    }
    let each = |t: &[(f64, f64)]| {
        t.iter()
            .map(|(c, r)| format!("{c:.1}+{r:.0}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    println!(
        "undo (landmark ×3, stroke, slider): {} ms\nredo (slider, stroke, landmark ×3): {} ms",
        each(&undo),
        each(&redo)
    );
    Ok(())
}
