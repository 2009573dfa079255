//! The measurement window: every standard anthropometric measurement before and after
//! the edit against its normal band and source, the face's asymmetry before and after,
//! and the asymmetry map's range.

use eframe::egui;
use visage_face::anthropometry::{Asymmetry, Change, PairedDifference, Status, paired_differences};

use super::VisageApp;
use super::asymmetry_worker::Measured;
use super::tools::status_colour;
use super::view::ViewKind;

/// In the band.
const IN_BAND: egui::Color32 = egui::Color32::from_rgb(90, 220, 120);
/// Out of the band.
const OUT_OF_BAND: egui::Color32 = egui::Color32::from_rgb(255, 110, 90);

/// A measurement's value as the table shows it: ratios to three places, angles and
/// distances to one, with the unit.
fn value_text(v: Option<f64>, unit: &str) -> String {
    let digits = if unit.is_empty() { 3 } else { 1 };
    let space = if unit == "mm" { " " } else { "" };
    v.map_or("–".to_string(), |v| format!("{v:.digits$}{space}{unit}"))
}

/// A measurement's name as the window shows it: egui's fonts have no prime (c′), an
/// apostrophe stands for it.
pub fn shown_name(name: &str) -> String {
    name.replace('′', "'")
}

/// A value coloured by whether it lies in the measurement's band.
fn banded_value_ui(ui: &mut egui::Ui, c: &Change, v: Option<f64>) {
    let (lo, hi, _) = c.measure.band();
    let text = value_text(v, c.measure.quantity().unit());
    match v.map(|v| (lo..=hi).contains(&v)) {
        Some(true) => ui.colored_label(IN_BAND, text),
        Some(false) => ui.colored_label(OUT_OF_BAND, text),
        None => ui.weak(text),
    };
}

/// The measurement window (View → Measurements, N).
pub fn measurements_window_ui(app: &mut VisageApp, ctx: &egui::Context) {
    let mut open = app.settings.show_measurements;
    egui::Window::new("Measurements")
        .open(&mut open)
        // Over the left panel's lower half, clear of most of the face.
        .default_pos(egui::pos2(8.0, 300.0))
        .show(ctx, |ui| measurements_ui(app, ui));
    app.settings.show_measurements = open;
}

fn measurements_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    match (&app.doc.located, app.doc.anthro_before()) {
        (Err(why), _) => {
            ui.colored_label(
                OUT_OF_BAND,
                format!("the anthropometric landmarks could not be located: {why}"),
            );
        }
        (Ok(_), Some(landmarks)) => {
            ui.horizontal_wrapped(|ui| {
                ui.label("landmarks:");
                for status in [Status::Found, Status::Estimated, Status::Placed] {
                    let n = landmarks
                        .points
                        .values()
                        .filter(|l| l.status == status)
                        .count();
                    ui.colored_label(status_colour(status), format!("{n} {}", status.word()));
                }
            });
        }
        (Ok(_), None) => {}
    }
    // (Where the landmarks could not be located at all, that line above says why.)
    let doubts = app.doc.fit_doubts();
    if app.doc.located.is_ok() && !doubts.is_empty() {
        ui.colored_label(
            OUT_OF_BAND,
            format!(
                "the landmarks and regions may be wrong (the face's fit to the template is doubtful): {}",
                doubts.join("; ")
            ),
        );
    }
    let changes = app.doc.anthro_changes();
    if !changes.is_empty() {
        measurement_table_ui(ui, &changes);
    }
    ui.separator();
    asymmetry_ui(app, ui);
    if let (Some(before), Some(after)) = (app.doc.anthro_before(), app.doc.anthro_after()) {
        let plane = app.doc.sculpt().plane;
        paired_ui(
            ui,
            &paired_differences(&before, plane),
            &paired_differences(&after, plane),
        );
    }
}

/// The paired landmarks' differences per axis, left minus the right one mirrored,
/// before → after.
fn paired_ui(ui: &mut egui::Ui, before: &[PairedDifference], after: &[PairedDifference]) {
    egui::CollapsingHeader::new("paired landmarks, left − right mirrored (mm)")
        .default_open(false)
        .show(ui, |ui| {
            egui::Grid::new("paired landmark differences")
                .striped(true)
                .num_columns(5)
                .show(ui, |ui| {
                    for head in ["pair", "lateral", "vertical", "forward", "distance"] {
                        ui.strong(head);
                    }
                    ui.end_row();
                    for d in before {
                        let e = after.iter().find(|e| e.point == d.point).unwrap_or(d);
                        let name =
                            ui.label(format!("{} ({})", d.point.name(), d.point.abbreviation()));
                        if d.estimated {
                            name.on_hover_text("a side of this pair was estimated: read with care");
                        }
                        for (v, w) in [
                            (d.lateral_mm, e.lateral_mm),
                            (d.vertical_mm, e.vertical_mm),
                            (d.forward_mm, e.forward_mm),
                            (d.distance_mm, e.distance_mm),
                        ] {
                            if (v - w).abs() < 0.005 {
                                ui.monospace(format!("{v:+.2}"));
                            } else {
                                ui.monospace(format!("{v:+.2} → {w:+.2}"));
                            }
                        }
                        ui.end_row();
                    }
                });
            ui.weak("lateral: farther from the midline · vertical: higher · forward: more forward");
        });
}

/// Every measurement: before, after, change, band, the after value's mark and source.
fn measurement_table_ui(ui: &mut egui::Ui, changes: &[Change]) {
    egui::Grid::new("anthropometric measurements")
        .striped(true)
        .num_columns(7)
        .show(ui, |ui| {
            for head in [
                "measurement",
                "before",
                "after",
                "change",
                "normal band",
                "",
                "source",
            ] {
                ui.strong(head);
            }
            ui.end_row();
            for c in changes {
                let (lo, hi, source) = c.measure.band();
                let unit = c.measure.quantity().unit();
                ui.label(shown_name(c.measure.name()));
                banded_value_ui(ui, c, c.before);
                banded_value_ui(ui, c, c.after);
                match c.delta() {
                    Some(d) if d.abs() > 0.0 => {
                        ui.monospace(format!("{d:+.2}"));
                    }
                    Some(_) => {
                        ui.weak("0");
                    }
                    None => {
                        ui.weak("–");
                    }
                }
                ui.label(format!("{lo} to {hi}{unit}"));
                match c.after.map(|v| (lo..=hi).contains(&v)) {
                    Some(true) => ui.colored_label(IN_BAND, "in band"),
                    Some(false) => ui.colored_label(OUT_OF_BAND, "OUT"),
                    None => ui.weak("not measured"),
                };
                // The tag ([PH], [FI]…); the band's note on hover.
                let tag = source.split_whitespace().next().unwrap_or(source);
                ui.weak(tag).on_hover_text(source);
                ui.end_row();
            }
        });
}

/// A figure of a measured asymmetry, two places (`…` while it is being measured).
fn figure(measured: Option<&Measured>, pick: fn(&Asymmetry) -> f32) -> String {
    match measured {
        Some(Ok(a)) => format!("{:.2}", pick(a)),
        Some(Err(_)) => "failed".to_string(),
        None => "…".to_string(),
    }
}

/// The asymmetry before and after, and the map's range.
fn asymmetry_ui(app: &mut VisageApp, ui: &mut egui::Ui) {
    let measured = app.asymmetries.of(&app.doc);
    let (before, after) = (measured.before.as_ref(), measured.after.as_ref());
    ui.label(format!(
        "asymmetry against the mirror image: RMS {} / {} mm · p95 {} / {} mm (before / after)",
        figure(before, |a| a.rms_mm),
        figure(after, |a| a.rms_mm),
        figure(before, |a| a.p95_mm),
        figure(after, |a| a.p95_mm),
    ));
    if let Some(Err(why)) = measured.after.as_ref().or(measured.before.as_ref()) {
        ui.colored_label(OUT_OF_BAND, format!("cannot measure the asymmetry: {why}"));
    }
    ui.horizontal(|ui| {
        let label = ui.label("asymmetry map range ±");
        let range = ui
            .add(
                egui::DragValue::new(&mut app.settings.asymmetry_range_mm)
                    .range(0.5..=50.0)
                    .speed(0.1)
                    .suffix(" mm"),
            )
            .labelled_by(label.id);
        if range.changed() {
            app.invalidate();
        }
        let mut shown = app.settings.view == ViewKind::Asymmetry;
        if ui.checkbox(&mut shown, "show the map  (A)").changed() {
            app.settings.view = if shown {
                ViewKind::Asymmetry
            } else {
                ViewKind::Image
            };
        }
    });
}
