//! Peak memory of the app with a dense mesh open and 50 edits in the undo history:
//! the real `VisageApp` in a kittest harness, rendering as on screen.
//! `cargo run --release --example app_memory -- MESH.obj`, under `/usr/bin/time -v`.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use anyhow::Context;
use eframe::egui;
use egui_kittest::Harness;
use glam::Vec3;
use visage::app::{Edit, Settings, VisageApp};
use visage_face::regions::Landmark;
use visage_face::sculpt::{Brush, FacePoint, ProcedureKind, Tool};

fn settle(h: &mut Harness<'_, VisageApp>) {
    let start = Instant::now();
    loop {
        h.step();
        if !h.state().is_busy() && h.try_run().is_ok() && !h.state().is_busy() {
            return;
        }
        assert!(start.elapsed() < Duration::from_secs(600), "still busy");
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<f64>().ok())
        })
        .map_or(0.0, |kb| kb / 1024.0)
}

/// The surface point at the face's vertex nearest `near_mm`.
fn surface_near(app: &VisageApp, near_mm: Vec3) -> anyhow::Result<FacePoint> {
    let sculpt = app.doc.sculpt();
    let v = sculpt.vertex_index().nearest(near_mm).map_or(0, |n| n.0);
    FacePoint::at_vertex(sculpt, v).context("a vertex")
}

fn main() -> anyhow::Result<()> {
    let path = PathBuf::from(std::env::args().nth(1).context("usage: app_memory MESH")?);
    let mut h = Harness::builder()
        .with_size(egui::vec2(1280.0, 820.0))
        .build_eframe(|_cc| VisageApp::with_settings(Settings::default()));
    settle(&mut h);
    let t = Instant::now();
    h.state_mut().open(path.clone());
    settle(&mut h);
    anyhow::ensure!(h.state().error.is_none(), "{:?}", h.state().error);
    println!(
        "opened {} and rendered in {:.1} s; peak {:.0} MB",
        path.display(),
        t.elapsed().as_secs_f64(),
        peak_rss_mb()
    );
    let unit = h.state().doc.sculpt().original().unit_mm;
    let eye = h
        .state()
        .doc
        .sculpt()
        .landmarks()
        .get(Landmark::LeftEye)
        .context("eye")?
        * unit;
    let corner = h
        .state()
        .doc
        .sculpt()
        .landmarks()
        .get(Landmark::LeftMouthCorner)
        .context("corner")?
        * unit;
    let brush = Brush {
        radius_mm: 10.0,
        strength: 0.05,
        ..Brush::new(Tool::Inflate)
    };
    let t = Instant::now();
    for i in 0..50 {
        let app = h.state_mut();
        match i % 5 {
            0 | 1 => app.set_procedure(ProcedureKind::Chin, "projection", 0.2 * (i + 1) as f32),
            2 => app.set_procedure(ProcedureKind::Rhinoplasty, "hump", 0.1 * (i + 1) as f32),
            3 => {
                // A stroke of ten dabs across the cheek, queued as the brush queues them.
                for k in 0..10 {
                    let at = surface_near(app, eye - Vec3::Y * 25.0 + Vec3::X * k as f32)?;
                    app.queue(Edit::Dab {
                        brush,
                        at,
                        drag_mm: Vec3::ZERO,
                    });
                }
                app.queue(Edit::EndStroke {
                    name: "inflate stroke".into(),
                });
            }
            _ => {
                let to = surface_near(app, corner + Vec3::X * ((i % 3) as f32 + 1.0))?;
                app.queue(Edit::MoveLandmark {
                    landmark: Landmark::LeftMouthCorner,
                    to,
                });
            }
        }
        settle(&mut h);
    }
    println!(
        "50 edits in {:.1} s: {} in the undo history, {:.1} MB held; peak {:.0} MB",
        t.elapsed().as_secs_f64(),
        h.state().doc.history().undo_len(),
        h.state().doc.history().bytes() as f64 / 1e6,
        peak_rss_mb()
    );
    Ok(())
}
