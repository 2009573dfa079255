//! The scanline profile plot and the datapath inspector: what the core's `inspect`
//! module says about the row under the cursor and the clicked pixel.

use eframe::egui;
use egui_plot::{Legend, Line, Plot, PlotPoints, Points, VLine};
use visage_render::shading::inspect::{
    PixelInspection, PlannedFill, inspect_pixel, plan_row, row_profile,
};

use super::render_worker::RenderSet;

/// Exact vs approximated luminance along row `y`, with the interval nodes marked.
pub fn profile_ui(ui: &mut egui::Ui, set: &RenderSet, y: u32) {
    let mode = set.mode();
    let points = row_profile(set.reference(), &mode.frame, y);
    ui.label(format!(
        "scanline profile, row {y} ({} px covered)",
        points.len()
    ));
    if points.is_empty() {
        ui.weak("the row misses the face: hover over it");
        return;
    }
    let plan = plan_row(&set.scene, set.raster(), &set.shading, y);
    let exact: Vec<[f64; 2]> = points
        .iter()
        .map(|p| [f64::from(p.x), f64::from(p.exact)])
        .collect();
    let approx: Vec<[f64; 2]> = points
        .iter()
        .map(|p| [f64::from(p.x), f64::from(p.approx)])
        .collect();
    // Nodes at the approximation's value of their nearest pixel.
    let at = |x: f32| {
        let px = x.round() as u32;
        points
            .binary_search_by_key(&px, |p| p.x)
            .ok()
            .map(|i| f64::from(points[i].approx))
    };
    let nodes: Vec<[f64; 2]> = plan
        .intervals
        .iter()
        .filter(|i| matches!(i.fill, PlannedFill::Poly(_)))
        .flat_map(|i| i.node_x.iter().copied())
        .filter_map(|x| at(x).map(|v| [f64::from(x), v]))
        .collect();
    let boundaries: Vec<f64> = plan
        .intervals
        .iter()
        .filter(|i| matches!(i.fill, PlannedFill::Poly(_)))
        .map(|i| f64::from(i.start))
        .collect();
    ui.label(format!(
        "{} intervals ({:?}) · {} nodes",
        plan.intervals.len(),
        plan.shading,
        nodes.len()
    ));
    let response = Plot::new("scanline profile")
        .height(150.0)
        .legend(Legend::default())
        .x_axis_label("x (px)")
        .allow_scroll(false)
        .show(ui, |plot| {
            // Interval boundaries only when they are few enough to read.
            if boundaries.len() <= 64 {
                for x in boundaries {
                    plot.vline(
                        VLine::new("interval starts", x)
                            .color(egui::Color32::from_gray(70))
                            .width(0.5),
                    );
                }
            }
            // Nodes under the curves, small: a row has hundreds.
            plot.points(
                Points::new("nodes", PlotPoints::new(nodes))
                    .radius(1.2)
                    .color(egui::Color32::from_rgba_unmultiplied(80, 255, 120, 160)),
            );
            plot.line(
                Line::new("exact Phong", PlotPoints::new(exact))
                    .width(2.0)
                    .color(egui::Color32::from_gray(235)),
            );
            plot.line(
                Line::new(set.shading.mode().name(), PlotPoints::new(approx))
                    .width(1.0)
                    .color(egui::Color32::from_rgb(255, 140, 40)),
            );
        });
    response
        .response
        .widget_info(|| egui::WidgetInfo::labeled(egui::Role::Figure, true, "scanline profile"));
}

/// Interval, nodes, coefficients and micro-steps of the clicked pixel.
pub fn inspector_ui(ui: &mut egui::Ui, set: &RenderSet, px: Option<[u32; 2]>) {
    let Some([x, y]) = px else {
        ui.weak("choose the Inspect pixel tool and click the face");
        return;
    };
    let Some(p) = inspect_pixel(&set.scene, set.raster(), &set.shading, x, y) else {
        ui.label(format!("pixel ({x}, {y}) is not on the face"));
        return;
    };
    pixel_ui(ui, &p);
}

fn pixel_ui(ui: &mut egui::Ui, p: &PixelInspection) {
    let i = &p.interval;
    let fill = match i.fill {
        PlannedFill::Poly(set) => format!("polynomial, nodes {set}"),
        PlannedFill::Exact => "every pixel exact".to_string(),
    };
    ui.label(format!(
        "pixel ({}, {}) · interval x {}–{} ({} px) · {fill} · t = {:.3} · region {}",
        p.x,
        p.y,
        i.start,
        i.end,
        i.width(),
        p.t,
        visage_face::regions::Region::from_id(i.region).map_or("?", |r| r.name())
    ));
    egui::Grid::new("nodes").striped(true).show(ui, |ui| {
        ui.strong("node x");
        ui.strong("Id");
        ui.strong("Is");
        ui.end_row();
        for (k, x) in i.node_x.iter().enumerate() {
            ui.monospace(format!("{x:.2}"));
            ui.monospace(format!(
                "{:.5}",
                p.node_diffuse.get(k).copied().unwrap_or(f32::NAN)
            ));
            ui.monospace(format!(
                "{:.5}",
                p.node_specular.get(k).copied().unwrap_or(f32::NAN)
            ));
            ui.end_row();
        }
    });
    ui.monospace(format!(
        "exact here: Id {:.5}, Is {:.5}",
        p.exact[0], p.exact[1]
    ));
    if let Some(fit) = &p.poly {
        ui.monospace(format!(
            "float A B C D (Id): {:+.4} {:+.4} {:+.4} {:+.4}",
            fit.diffuse[0], fit.diffuse[1], fit.diffuse[2], fit.diffuse[3]
        ));
        ui.monospace(format!(
            "polynomial here: Id {:.5}, Is {:.5}",
            fit.at_pixel[0], fit.at_pixel[1]
        ));
    }
    let Some(runs) = &p.datapath else {
        ui.weak(match i.fill {
            PlannedFill::Exact => "every pixel of this interval is shaded exactly: no datapath run",
            PlannedFill::Poly(_) => {
                "no datapath run: the interval is not a power of two of 2–1024 px (the datapath mode cuts them so)"
            }
        });
        return;
    };
    ui.separator();
    // Which intensity's run to show, remembered across clicks.
    let id = egui::Id::unique("inspector channel");
    let mut specular = ui.data_mut(|d| *d.get_persisted_mut_or(id, false));
    ui.horizontal(|ui| {
        ui.strong("datapath,");
        ui.selectable_value(&mut specular, false, "diffuse Id");
        ui.selectable_value(&mut specular, true, "specular Is");
    });
    ui.data_mut(|d| d.insert_persisted(id, specular));
    let run = if specular {
        &runs.specular
    } else {
        &runs.diffuse
    };
    ui.monospace(format!(
        "inputs (raw): {}",
        run.inputs
            .iter()
            .map(i128::to_string)
            .collect::<Vec<_>>()
            .join(" ")
    ));
    let c = &run.coefficients;
    ui.monospace(format!("A B C D raw: {} {} {} {}", c.a, c.b, c.c, c.d));
    ui.monospace(format!(
        "A B C D    : {:+.5} {:+.5} {:+.5} {:+.5}",
        run.decoded[0], run.decoded[1], run.decoded[2], run.decoded[3]
    ));
    if let Some([d, s]) = runs.value_at(p.index) {
        ui.monospace(format!("hardware here: Id {d:.5}, Is {s:.5}"));
    }
    ui.monospace(format!(
        "{} cycles for {} px · {:?} evaluation",
        run.cycles,
        run.width + 1,
        run.eval
    ));
    let steps: Vec<_> = run.steps.iter().filter(|s| s.pixel == p.index).collect();
    if steps.is_empty() {
        if let Some(fd) = run.fd_states.get(p.index as usize) {
            ui.label(format!(
                "forward-difference registers before pixel {}",
                p.index
            ));
            ui.monospace(format!(
                "v {} · Δ1 {} · Δ2 {} · Δ3 {}\n(raw, {} guard bits)",
                fd.v, fd.d1, fd.d2, fd.d3, fd.guard
            ));
        }
        return;
    }
    ui.label(format!("Horner micro-steps of pixel {}", p.index));
    egui::Grid::new("micro-steps").striped(true).show(ui, |ui| {
        for h in ["step", "MX1", "MX2", "BK", "mul", "Sm", "RG"] {
            ui.strong(h);
        }
        ui.end_row();
        for s in steps {
            ui.monospace(s.step.to_string());
            ui.monospace(format!("{:?}", s.mx1));
            ui.monospace(format!("{:?}", s.mx2));
            ui.monospace(format!("{:?}", s.bk));
            ui.monospace(s.mul.to_string());
            ui.monospace(s.sm.to_string());
            ui.monospace(s.rg.to_string());
            ui.end_row();
        }
    });
}
