//! The side panels: regions and procedures on the left, shading and metrics on the
//! right.

use eframe::egui;
use visage_face::regions::Region;
use visage_face::sculpt::ProcedureKind;
use visage_render::ShadingMode;
use visage_render::datapath::Div3;
use visage_render::raster::RunKind;
use visage_render::shading::{Degree, Eval, NodeSet};

use super::settings::LandmarkSet;
use super::view::ViewKind;
use super::{ToolKind, VisageApp};
use visage_face::anthropometry::Status;
use visage_face::sculpt::{Falloff, RegionMask, Tool};

/// The active tool's settings.
fn tool_settings_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    let settings = &mut app.settings;
    match settings.tool {
        ToolKind::Orbit => {
            ui.weak("drag: orbit · right-drag: pan · wheel: zoom");
        }
        ToolKind::PaintRegion => {
            egui::ComboBox::from_label("paint")
                .selected_text(settings.paint_region.name())
                .show_ui(ui, |ui| {
                    for region in Region::ALL {
                        ui.selectable_value(&mut settings.paint_region, region, region.name());
                    }
                });
            ui.add(
                egui::Slider::new(&mut settings.brush_radius_mm, 1.0..=60.0).text("radius (mm)"),
            );
            ui.horizontal(|ui| {
                ui.checkbox(&mut settings.mirror, "mirror");
                ui.checkbox(&mut settings.paint_fill, "fill")
                    .on_hover_text("a click relabels the whole connected patch");
            });
            ui.weak("keys 1–7 pick the region, [ and ] the size; Alt+drag orbits");
        }
        ToolKind::Sculpt => {
            let brush = &mut settings.brush;
            egui::ComboBox::from_label("brush")
                .selected_text(brush.tool.to_string())
                .show_ui(ui, |ui| {
                    for tool in [
                        Tool::Grab,
                        Tool::Inflate,
                        Tool::Deflate,
                        Tool::Smooth {
                            preserve_volume: false,
                        },
                        Tool::Smooth {
                            preserve_volume: true,
                        },
                        Tool::Flatten,
                        Tool::Pinch,
                    ] {
                        ui.selectable_value(&mut brush.tool, tool, tool.to_string());
                    }
                });
            ui.add(egui::Slider::new(&mut brush.radius_mm, 1.0..=60.0).text("radius (mm)"));
            let (range, unit) = match brush.tool {
                Tool::Inflate | Tool::Deflate => (0.01..=2.0, "strength (mm/dab)"),
                _ => (0.01..=1.0, "strength"),
            };
            brush.strength = brush.strength.clamp(*range.start(), *range.end());
            ui.add(egui::Slider::new(&mut brush.strength, range).text(unit));
            egui::ComboBox::from_label("falloff")
                .selected_text(format!("{:?}", brush.falloff))
                .show_ui(ui, |ui| {
                    for f in [Falloff::Smooth, Falloff::Linear, Falloff::Sharp] {
                        ui.selectable_value(&mut brush.falloff, f, format!("{f:?}"));
                    }
                });
            ui.checkbox(&mut brush.mirror, "mirror across the symmetry plane");
            let mut masked = brush.mask.is_some();
            if ui
                .checkbox(
                    &mut masked,
                    format!("only the {}", settings.paint_region.name()),
                )
                .on_hover_text(
                    "the brush moves only this region (feathered 5 mm); pick it with 1–7",
                )
                .changed()
                || masked
            {
                brush.mask = masked.then(|| RegionMask::only(&[settings.paint_region], 5.0));
            }
            ui.weak("drag on the face; one drag is one undo step; Alt+drag orbits");
        }
        ToolKind::Measure => {
            let m = &app.doc.measurement;
            let (distances, angle) = m.read_out(app.doc.sculpt());
            let (before, angle_before) = m.read_out_original(app.doc.sculpt());
            if distances.is_empty() {
                ui.weak("click two points for a distance, three for an angle");
            }
            // With an edit, each value with the original face's beside it.
            let versus = |now: f32, then: Option<f32>, unit: &str| match then {
                Some(t) if (now - t).abs() >= 0.05 => {
                    format!("{now:.1}{unit} (original {t:.1}{unit}, {:+.1})", now - t)
                }
                _ => format!("{now:.1}{unit}"),
            };
            for (k, d) in distances.iter().enumerate() {
                ui.label(format!(
                    "distance {}–{}: {}",
                    k + 1,
                    k + 2,
                    versus(*d, before.get(k).copied(), " mm")
                ));
            }
            if let Some(a) = angle {
                ui.label(format!(
                    "angle at point 2: {}",
                    versus(a, angle_before, "°")
                ));
            }
            if !app.doc.measurement.points.is_empty() && ui.button("Clear").clicked() {
                app.doc.measurement.points.clear();
            }
        }
        ToolKind::Landmarks => {
            ui.horizontal(|ui| {
                ui.radio_value(&mut settings.landmark_set, LandmarkSet::Regions, "regions'");
                ui.radio_value(
                    &mut settings.landmark_set,
                    LandmarkSet::Farkas,
                    "anthropometric",
                );
            });
            match settings.landmark_set {
                LandmarkSet::Regions => {
                    ui.weak("drag a dot onto the face: the regions are segmented again from the moved landmarks (one undo step)");
                    ui.label(format!("{} landmarks", app.doc.sculpt().landmarks().len()));
                }
                LandmarkSet::Farkas => {
                    ui.weak("drag a Farkas landmark onto the face: it is placed there by hand (one undo step); the measurements follow (N)");
                    ui.horizontal(|ui| {
                        for status in [Status::Found, Status::Estimated, Status::Placed] {
                            ui.colored_label(super::tools::status_colour(status), status.word());
                        }
                    });
                }
            }
        }
        ToolKind::Inspect => {
            ui.weak("click a pixel: its interval, nodes, coefficients and micro-steps show on the right");
        }
    }
}

/// Tools, regions (colour, degree, NMSE) and procedure sliders.
pub fn left_panel_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    ui.heading("Tools");
    ui.horizontal_wrapped(|ui| {
        for tool in ToolKind::ALL {
            ui.selectable_value(&mut app.settings.tool, tool, tool.label());
        }
    });
    tool_settings_ui(app, ui);
    ui.separator();
    ui.heading("Regions");
    let nmse: Vec<(Region, f64)> = app.metrics().map(|m| m.regions.clone()).unwrap_or_default();
    let mut changed = false;
    egui::Grid::new("regions")
        .num_columns(5)
        .striped(true)
        .show(ui, |ui| {
            ui.label("");
            ui.label("shown");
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
                let hidden = &mut app.settings.hidden_regions[region.id() as usize];
                let mut shown = !*hidden;
                if ui
                    .checkbox(&mut shown, "")
                    .on_hover_text("tint this region in the region view")
                    .changed()
                {
                    *hidden = !shown;
                }
                let name = ui.label(format!("{} {}", region.id(), region.name()));
                let slot = &mut app.settings.shading.policy.0[region.id() as usize];
                egui::ComboBox::from_id_salt(("degree", region.id()))
                    .width(54.0)
                    .selected_text(slot.key())
                    .show_ui(ui, |ui| {
                        for d in Degree::ALL {
                            changed |= ui.selectable_value(slot, d, d.key()).changed();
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
                    let mut value = app.procedure_value(kind, spec.key);
                    let slider = egui::Slider::new(&mut value, spec.min..=spec.max)
                        .text(format!("{} ({})", spec.key, spec.unit))
                        .step_by(0.1);
                    let response = ui.add(slider).on_hover_text(spec.what);
                    if response.changed() {
                        app.set_procedure(kind, spec.key, value);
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

/// A small shaded sphere; dragging on it points `dir` (toward the light) at the
/// dragged spot of the front hemisphere. Returns whether it changed.
fn light_sphere_ui(ui: &mut egui::Ui, dir: &mut glam::Vec3) -> bool {
    let size = 64.0;
    let (rect, response) =
        ui.allocate_exact_size(egui::vec2(size, size), egui::Sense::click_and_drag());
    response
        .widget_info(|| egui::WidgetInfo::labeled(egui::Role::Slider, true, "key light direction"));
    let response = response.on_hover_text("key light direction");
    let c = rect.center();
    let r = size * 0.5 - 2.0;
    let painter = ui.painter_at(rect);
    // Shade the sphere by the current light, coarsely, so the drag is visible.
    let steps = 16;
    for iy in 0..steps {
        for ix in 0..steps {
            let (x, y) = (
                (ix as f32 + 0.5) / steps as f32 * 2.0 - 1.0,
                (iy as f32 + 0.5) / steps as f32 * 2.0 - 1.0,
            );
            let z2 = 1.0 - x * x - y * y;
            if z2 <= 0.0 {
                continue;
            }
            let n = glam::Vec3::new(x, -y, z2.sqrt());
            let v = (n.dot(dir.normalize_or(glam::Vec3::Z)).max(0.0) * 220.0 + 25.0) as u8;
            let cell = egui::Rect::from_min_size(
                egui::pos2(
                    c.x + x * r - r / steps as f32,
                    c.y + y * r - r / steps as f32,
                ),
                egui::vec2(2.0 * r / steps as f32 + 0.5, 2.0 * r / steps as f32 + 0.5),
            );
            painter.rect_filled(cell, 0.0, egui::Color32::from_gray(v));
        }
    }
    painter.circle_stroke(c, r, egui::Stroke::new(1.0, egui::Color32::GRAY));
    if let Some(p) = response
        .interact_pointer_pos()
        .filter(|_| response.dragged() || response.clicked())
    {
        let (x, y) = (
            ((p.x - c.x) / r).clamp(-1.0, 1.0),
            ((p.y - c.y) / r).clamp(-1.0, 1.0),
        );
        let len = (x * x + y * y).sqrt();
        let (x, y) = if len > 0.99 {
            (x / len * 0.99, y / len * 0.99)
        } else {
            (x, y)
        };
        *dir = glam::Vec3::new(x, -y, (1.0 - x * x - y * y).max(0.0).sqrt())
            .normalize_or(glam::Vec3::Z);
        return true;
    }
    false
}

/// Bars of the error histogram, heights on a log scale (most pixels have tiny errors).
fn histogram_ui(ui: &mut egui::Ui, counts: &[u64], max_lsb: f64) {
    ui.label(format!("error histogram, 0–{max_lsb:.0} LSB (log count)"));
    let (rect, _) = ui.allocate_exact_size(
        egui::vec2(ui.available_width().min(240.0), 70.0),
        egui::Sense::hover(),
    );
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 2.0, egui::Color32::from_gray(30));
    let top = counts
        .iter()
        .map(|&c| ((c + 1) as f32).ln())
        .fold(1.0f32, f32::max);
    let w = rect.width() / counts.len().max(1) as f32;
    for (i, &c) in counts.iter().enumerate() {
        if c == 0 {
            continue;
        }
        let h = ((c + 1) as f32).ln() / top * rect.height();
        let x = rect.left() + i as f32 * w;
        let bar = egui::Rect::from_min_max(
            egui::pos2(x + 0.5, rect.bottom() - h),
            egui::pos2(x + w - 0.5, rect.bottom()),
        );
        painter.rect_filled(bar, 0.0, egui::Color32::from_rgb(230, 120, 50));
    }
}

/// Shading settings and the metrics read-out.
pub fn right_panel_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    ui.heading("Shading");
    let mut changed = false;
    let shading = &mut app.settings.shading;
    let mut mode_changed = false;
    egui::ComboBox::from_label("mode")
        .selected_text(shading.mode.name())
        .show_ui(ui, |ui| {
            for mode in ShadingMode::ALL {
                mode_changed |= ui
                    .selectable_value(&mut shading.mode, mode, mode.name())
                    .changed();
            }
        });
    if mode_changed {
        shading.runs = shading.mode.default_runs();
        changed = true;
    }
    egui::ComboBox::from_label("runs")
        .selected_text(run_kind_name(shading.runs))
        .show_ui(ui, |ui| {
            for kind in [RunKind::Triangle, RunKind::Surface] {
                changed |= ui
                    .selectable_value(&mut shading.runs, kind, run_kind_name(kind))
                    .on_hover_text(match kind {
                        RunKind::Triangle => "the paper's spans: one triangle's pixels of a row",
                        RunKind::Surface => "across triangle edges, split at folds",
                    })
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
    if shading.mode == ShadingMode::Datapath {
        let d = &mut shading.datapath;
        egui::ComboBox::from_label("/3 unit")
            .selected_text(d.div3.to_string())
            .show_ui(ui, |ui| {
                for v in Div3::ALL {
                    changed |= ui.selectable_value(&mut d.div3, v, v.to_string()).changed();
                }
            });
        changed |= ui
            .add(egui::Slider::new(&mut d.in_bits, 4..=24).text("input bits"))
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut d.frac_bits, 4..=40).text("internal fraction bits"))
            .changed();
        changed |= ui
            .add(egui::Slider::new(&mut d.out_bits, 4..=24).text("output bits"))
            .changed();
    }
    if let Some(key) = app.doc.scene.lights.first_mut() {
        ui.horizontal(|ui| {
            changed |= light_sphere_ui(ui, &mut key.dir);
            ui.label("key light\n(drag the sphere)");
        });
    }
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
    egui::ComboBox::from_label("renderer")
        .selected_text(app.settings.renderer.label())
        .show_ui(ui, |ui| {
            for choice in super::RendererChoice::ALL {
                ui.selectable_value(&mut app.settings.renderer, choice, choice.label());
            }
        });
    match app.renderer_in_use() {
        Ok(adapter) => ui.small(format!("GPU: {adapter}")),
        Err(why) => ui.small(format!("CPU core: {why}")),
    };
    if app.settings.view == ViewKind::BeforeAfter {
        ui.horizontal(|ui| {
            use super::Compare;
            ui.label("   ");
            ui.selectable_value(&mut app.settings.compare, Compare::Split, "split");
            ui.selectable_value(&mut app.settings.compare, Compare::Before, "before");
            ui.selectable_value(&mut app.settings.compare, Compare::After, "after");
        })
        .response
        .on_hover_text("B toggles before and after");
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
    if let Some(m) = app.metrics() {
        egui::CollapsingHeader::new("per region")
            .default_open(false)
            .show(ui, |ui| {
                egui::Grid::new("region metrics")
                    .striped(true)
                    .show(ui, |ui| {
                        ui.strong("region");
                        ui.strong("NMSE");
                        ui.end_row();
                        for (region, nmse) in &m.regions {
                            ui.label(region.name());
                            ui.monospace(format!("{nmse:.2e}"));
                            ui.end_row();
                        }
                    });
            });
        histogram_ui(ui, &m.histogram, m.histogram_max_lsb);
    }
    if let Some(set) = app.rendered() {
        ui.separator();
        // The row under the cursor, else the inspected pixel's, else the middle.
        let y = app
            .tools
            .hover_px
            .or(app.tools.inspected_px)
            .map_or(set.size()[1] / 2, |p| p[1]);
        // Collapsible: folding the profile brings the inspector up.
        egui::CollapsingHeader::new("Scanline profile")
            .default_open(true)
            .show(ui, |ui| super::inspector::profile_ui(ui, set, y));
        egui::CollapsingHeader::new("Datapath inspector")
            .default_open(true)
            .show(ui, |ui| {
                super::inspector::inspector_ui(ui, set, app.tools.inspected_px)
            });
    }
    if changed {
        app.invalidate();
    }
}

fn run_kind_name(kind: RunKind) -> &'static str {
    match kind {
        RunKind::Triangle => "triangle",
        RunKind::Surface => "surface",
    }
}
