//! File → Export report: the current frame's metrics, the edit's measurements, the
//! anthropometric measurements before and after it against their bands, and the
//! measuring tool's read-out, as JSON or CSV.

use visage_face::sculpt::{measure, measurements_csv};

use super::VisageApp;

/// The report text (`csv`: the core's measurement CSV with the metric rows added).
pub fn report(app: &VisageApp, csv: bool) -> Result<String, String> {
    let m = app
        .metrics()
        .ok_or("nothing rendered yet: wait for the frame and export again")?;
    let edit = measure(app.doc.sculpt());
    let (distances, angle) = app.doc.measurement.read_out(app.doc.sculpt());
    let (original, original_angle) = app.doc.measurement.read_out_original(app.doc.sculpt());
    let shading = &app.settings.shading;
    let anthro = app.doc.anthro_changes();
    if csv {
        let mode = shading.mode.name();
        let mut extra: Vec<(&str, String, f64, &str)> = vec![
            ("nmse", mode.to_string(), m.nmse, ""),
            ("psnr", mode.to_string(), m.psnr_db, "dB"),
            ("max_error", mode.to_string(), m.max_err_lsb, "LSB"),
            ("over_1lsb", mode.to_string(), m.over_1lsb_frac, "fraction"),
            ("shade", mode.to_string(), m.shade_ns_per_px, "ns/px"),
            ("exact_evals", mode.to_string(), m.exact_per_px, "per px"),
        ];
        extra.extend(
            m.regions
                .iter()
                .map(|(r, v)| ("nmse", r.name().to_string(), *v, "")),
        );
        extra.extend(distances.iter().enumerate().map(|(k, d)| {
            (
                "distance",
                format!("points {}-{}", k + 1, k + 2),
                f64::from(*d),
                "mm",
            )
        }));
        extra.extend(original.iter().enumerate().map(|(k, d)| {
            (
                "distance",
                format!("points {}-{} original", k + 1, k + 2),
                f64::from(*d),
                "mm",
            )
        }));
        for c in &anthro {
            let unit = c.measure.quantity().unit();
            let unit = if unit == "°" { "deg" } else { unit };
            for (kind, v) in [
                ("anthropometry_before", c.before),
                ("anthropometry_after", c.after),
            ] {
                if let Some(v) = v {
                    extra.push((kind, c.measure.key().to_string(), v, unit));
                }
            }
        }
        if let Some(a) = angle {
            extra.push(("angle", "at point 2".into(), f64::from(a), "deg"));
        }
        if let Some(a) = original_angle {
            extra.push(("angle", "at point 2 original".into(), f64::from(a), "deg"));
        }
        let rows: Vec<(&str, &str, f64, &str)> = extra
            .iter()
            .map(|(k, n, v, u)| (*k, n.as_str(), *v, *u))
            .collect();
        return Ok(measurements_csv(&edit, &rows));
    }
    let report = serde_json::json!({
        "mesh": app.doc.scene.mesh.source,
        "vertices": app.doc.scene.mesh.vertex_count(),
        "shading": shading,
        "metrics": {
            "nmse": m.nmse,
            "psnr_db": m.psnr_db,
            "max_err_lsb": m.max_err_lsb,
            "over_1lsb_frac": m.over_1lsb_frac,
            "regions": m.regions.iter().map(|(r, v)| serde_json::json!({"region": r.name(), "nmse": v})).collect::<Vec<_>>(),
            "frame_ms": m.frame_ms,
            "shade_ms": m.shade_ms,
            "phong_shade_ms": m.phong_shade_ms,
            "shade_ns_per_px": m.shade_ns_per_px,
            "exact_per_px": m.exact_per_px,
            "datapath_cycles_per_px": m.cycles_per_px,
        },
        "edit": edit,
        "procedures": app.doc.sculpt().procedures(),
        "measurement": {
            "distances_mm": distances,
            "angle_deg": angle,
            "original_distances_mm": original,
            "original_angle_deg": original_angle,
        },
        "anthropometry": anthro.iter().map(|c| {
            let (lo, hi, source) = c.measure.band();
            let inside = |v: Option<f64>| v.map(|v| (lo..=hi).contains(&v));
            serde_json::json!({
                "key": c.measure.key(),
                "name": c.measure.name(),
                "unit": c.measure.quantity().unit(),
                "before": c.before,
                "after": c.after,
                "change": c.delta(),
                "band": [lo, hi],
                "before_in_band": inside(c.before),
                "after_in_band": inside(c.after),
                "source": source,
            })
        }).collect::<Vec<_>>(),
        "note": super::render_worker::SIMULATION_LABEL,
    });
    serde_json::to_string_pretty(&report).map_err(|e| e.to_string())
}
