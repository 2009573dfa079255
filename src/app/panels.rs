//! The side panels: regions and procedures on the left, shading and metrics on the
//! right.

use eframe::egui;
use visage_core::ShadingMode;
use visage_core::regions::Region;
use visage_core::sculpt::ProcedureKind;
use visage_core::shading::{Degree, Eval, NodeSet};

use super::viewport::ViewKind;
use super::{ToolKind, VisageApp};

/// Tools, regions (colour, degree, NMSE) and procedure sliders.
pub fn left_panel_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    ui.heading("Tools");
    ui.horizontal(|ui| {
        ui.radio_value(&mut app.settings.tool, ToolKind::Orbit, "Orbit");
        ui.radio_value(
            &mut app.settings.tool,
            ToolKind::PaintRegion,
            "Paint regions",
        );
    });
    if app.settings.tool == ToolKind::PaintRegion {
        egui::ComboBox::from_label("paint")
            .selected_text(app.settings.paint_region.name())
            .show_ui(ui, |ui| {
                for region in Region::ALL {
                    ui.selectable_value(&mut app.settings.paint_region, region, region.name());
                }
            });
        ui.add(
            egui::Slider::new(&mut app.settings.brush_radius_mm, 1.0..=60.0).text("radius (mm)"),
        );
        ui.checkbox(&mut app.settings.mirror, "mirror");
    }
    ui.separator();
    ui.heading("Regions");
    let nmse: Vec<(Region, f64)> = app.metrics().map(|m| m.regions.clone()).unwrap_or_default();
    let mut changed = false;
    egui::Grid::new("regions")
        .num_columns(4)
        .striped(true)
        .show(ui, |ui| {
            ui.label("");
            ui.label("region");
            ui.label("degree");
            ui.label("NMSE");
            ui.end_row();
            for region in Region::ALL.into_iter().skip(1) {
                let [r, g, b] = region.colour();
                let (rect, _) =
                    ui.allocate_exact_size(egui::vec2(12.0, 12.0), egui::Sense::hover());
                ui.painter()
                    .rect_filled(rect, 2.0, egui::Color32::from_rgb(r, g, b));
                let name = ui.label(format!("{} {}", region.id(), region.name()));
                let slot = &mut app.settings.shading.policy.0[region.id() as usize];
                egui::ComboBox::from_id_salt(("degree", region.id()))
                    .width(54.0)
                    .selected_text(degree_label(*slot))
                    .show_ui(ui, |ui| {
                        for d in [Degree::One, Degree::Two, Degree::Three, Degree::Auto] {
                            changed |= ui.selectable_value(slot, d, degree_label(d)).changed();
                        }
                    })
                    .response
                    .labelled_by(name.id);
                match nmse.iter().find(|(r, _)| *r == region) {
                    Some((_, v)) => ui.label(format!("{v:.1e}")),
                    None => ui.label("–"),
                };
                ui.end_row();
            }
        });
    ui.separator();
    ui.heading("Procedures");
    for kind in ProcedureKind::ALL {
        egui::CollapsingHeader::new(kind.key())
            .default_open(kind == ProcedureKind::Rhinoplasty)
            .show(ui, |ui| {
                for spec in kind.params() {
                    let mut value = app.doc.procedure_value(kind, spec.key);
                    let slider = egui::Slider::new(&mut value, spec.min..=spec.max)
                        .text(format!("{} ({})", spec.key, spec.unit))
                        .step_by(0.1);
                    let response = ui.add(slider).on_hover_text(spec.what);
                    if response.changed() {
                        match app.doc.set_procedure_value(kind, spec.key, value) {
                            Ok(()) => changed = true,
                            Err(e) => app.error = Some(e.to_string()),
                        }
                    }
                }
            });
    }
    if let Some(m) = app.metrics().and_then(|m| m.edit) {
        ui.label(format!(
            "volume change {:+.2} ml · max displacement {:.2} mm",
            m.0, m.1
        ));
    }
    if changed {
        app.invalidate();
    }
}

fn degree_label(d: Degree) -> &'static str {
    match d {
        Degree::One => "1",
        Degree::Two => "2",
        Degree::Three => "3",
        Degree::Auto => "auto",
    }
}

/// Shading settings and the metrics read-out.
pub fn right_panel_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    ui.heading("Shading");
    let mut changed = false;
    let shading = &mut app.settings.shading;
    egui::ComboBox::from_label("mode")
        .selected_text(shading.mode.name())
        .show_ui(ui, |ui| {
            for mode in ShadingMode::ALL {
                changed |= ui
                    .selectable_value(&mut shading.mode, mode, mode.name())
                    .changed();
            }
        });
    egui::ComboBox::from_label("interval")
        .selected_text(shading.interval.to_string())
        .show_ui(ui, |ui| {
            for w in [4, 8, 16, 32, 64] {
                changed |= ui
                    .selectable_value(&mut shading.interval, w, w.to_string())
                    .changed();
            }
        });
    egui::ComboBox::from_label("nodes")
        .selected_text(shading.nodes.to_string())
        .show_ui(ui, |ui| {
            for n in [NodeSet::Set1, NodeSet::Set2, NodeSet::Equispaced] {
                changed |= ui
                    .selectable_value(&mut shading.nodes, n, n.to_string())
                    .changed();
            }
        });
    egui::ComboBox::from_label("evaluation")
        .selected_text(format!("{:?}", shading.eval))
        .show_ui(ui, |ui| {
            for e in [Eval::Fd, Eval::Horner] {
                changed |= ui
                    .selectable_value(&mut shading.eval, e, format!("{e:?}"))
                    .changed();
            }
        });
    changed |= ui
        .add(egui::Slider::new(&mut shading.tolerance_lsb, 0.1..=4.0).text("tolerance (LSB)"))
        .changed();
    let material = &mut app.doc.scene.material;
    changed |= ui
        .add(egui::Slider::new(&mut material.n, 1.0..=128.0).text("shininess"))
        .changed();
    changed |= ui
        .add(egui::Slider::new(&mut material.kd, 0.0..=1.0).text("kd"))
        .changed();
    changed |= ui
        .add(egui::Slider::new(&mut material.ks, 0.0..=1.0).text("ks"))
        .changed();
    ui.separator();
    ui.heading("View");
    for view in ViewKind::ALL {
        ui.radio_value(&mut app.settings.view, view, view.label());
    }
    ui.separator();
    ui.heading("Metrics");
    match app.metrics() {
        Some(m) => {
            egui::Grid::new("metrics").num_columns(2).show(ui, |ui| {
                ui.label("NMSE");
                ui.label(format!("{:.3e}", m.nmse));
                ui.end_row();
                ui.label("PSNR");
                ui.label(format!("{:.1} dB", m.psnr_db));
                ui.end_row();
                ui.label("max error");
                ui.label(format!("{:.2} LSB", m.max_err_lsb));
                ui.end_row();
                ui.label("> 1 LSB");
                ui.label(format!("{:.3} %", 100.0 * m.over_1lsb_frac));
                ui.end_row();
            });
        }
        None => {
            ui.label("rendering…");
        }
    }
    if changed {
        app.invalidate();
    }
}
