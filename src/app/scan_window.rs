//! The distance-to-scan window: how the scan was registered, the distance per region
//! (mean, RMS, peak, within 1 and 2 mm, volume) and the map's range.

use eframe::egui;
use visage_face::scan_compare::{RegionDistance, Start, signed_text};

use super::VisageApp;
use super::view::ViewKind;

/// The window (File → Compare with scan…), while a comparison is shown.
pub fn scan_window_ui(app: &mut VisageApp, ctx: &egui::Context) {
    let Some(result) = app.scan.clone() else {
        return;
    };
    let mut open = app.settings.show_scan;
    egui::Window::new("Distance to scan")
        .open(&mut open)
        .default_pos(egui::pos2(8.0, 420.0))
        .show(ctx, |ui| {
            let r = &result.registration;
            let rel = &r.reliability;
            ui.label(format!("{}", result.path.display()));
            let start = match rel.start {
                Start::Correspondence => format!(
                    "the faces' correspondences with the template ({} points)",
                    rel.correspondences
                ),
                Start::Landmarks => format!(
                    "{} landmarks",
                    r.landmarks.as_ref().map_or(0, |l| l.labels.len())
                ),
                Start::AsTheyLie => "the meshes as they lie".to_string(),
            };
            ui.weak(format!(
                "registered on the forehead, nose bridge and temples ({} vertices): from {start}, then ICP in {} iterations, RMS {:.3} mm, {:.0} % within 2 mm; {} other starts end within {:.2} mm",
                r.mask_vertices,
                r.icp.iterations,
                r.icp.rms_mm,
                r.overlap * 100.0,
                rel.starts - 1,
                rel.spread_mm
            ));
            if !rel.reliable {
                ui.colored_label(
                    ui.visuals().warn_fg_color,
                    format!("Unreliable registration: {}", rel.notes.join("; ")),
                );
            }
            ui.label(if result.edited {
                "the simulated face against the scan (+: the scan stands out of the simulation)"
            } else {
                "the face against the scan (+: the scan stands out of the face)"
            });
            let c = &result.comparison;
            egui::Grid::new("scan-regions")
                .striped(true)
                .num_columns(7)
                .show(ui, |ui| {
                    for head in ["region", "mean mm", "RMS mm", "peak mm", "within 1 mm", "within 2 mm", "volume ml"] {
                        ui.strong(head);
                    }
                    ui.end_row();
                    let row = |ui: &mut egui::Ui, name: &str, d: &RegionDistance| {
                        ui.label(name);
                        ui.label(signed_text(f64::from(d.mean_mm)));
                        ui.label(format!("{:.2}", d.rms_mm));
                        ui.label(signed_text(f64::from(d.peak_mm)));
                        ui.label(format!("{:.0} %", d.within_1mm * 100.0));
                        ui.label(format!("{:.0} %", d.within_2mm * 100.0));
                        ui.label(signed_text(d.volume_ml));
                        ui.end_row();
                    };
                    for d in &c.regions {
                        row(ui, d.region.name(), d);
                    }
                    row(ui, "whole face", &c.face);
                });
            ui.horizontal(|ui| {
                let label = ui.label("distance map range ±");
                ui.add(
                    egui::DragValue::new(&mut app.settings.scan_range_mm)
                        .range(0.5..=50.0)
                        .speed(0.1)
                        .suffix(" mm"),
                )
                .labelled_by(label.id);
                let mut shown = app.settings.view == ViewKind::DistanceToScan;
                if ui.checkbox(&mut shown, "show the map").changed() {
                    app.settings.view = if shown {
                        ViewKind::DistanceToScan
                    } else {
                        ViewKind::Image
                    };
                }
            });
        });
    app.settings.show_scan = open;
}
