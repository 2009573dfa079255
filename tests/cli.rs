//! The command line as a user runs it: outputs, reports, and bad input.

use std::path::Path;
use std::process::{Command, Output};

fn visage(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_visage"))
        .args(args)
        .current_dir(dir)
        .output()
        .expect("visage runs")
}

/// The JSON file `name` that a run wrote into `dir`.
fn read_json(dir: &Path, name: &str) -> serde_json::Value {
    let text = std::fs::read_to_string(dir.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn render_writes_a_png_and_a_complete_report() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "render",
            "--size",
            "160x120",
            "--view",
            "three-quarter-left",
            "--mode",
            "gouraud",
            "--out",
            "f.png",
            "--json",
            "r.json",
            "--repeat",
            "3",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let png = image::open(dir.path().join("f.png")).expect("a PNG");
    assert_eq!((png.width(), png.height()), (160, 120));
    let report: serde_json::Value = read_json(dir.path(), "r.json");
    assert_eq!(report["size"], serde_json::json!([160, 120]));
    assert_eq!(report["mode"], "gouraud");
    assert!(report["covered_px"].as_u64().is_some_and(|c| c > 1000));
    assert!(
        report["mesh"]["vertices"]
            .as_u64()
            .is_some_and(|v| v > 4000)
    );
    assert_eq!(report["mesh"]["dropped"], 0);
    for key in ["raster_ms", "shade_ms", "shade_ns_per_px"] {
        assert!(report[key].as_f64().is_some_and(|v| v >= 0.0), "{key}");
    }
    let scene = &report["scene"];
    assert_eq!(scene["clip_z"], "zero_to_one");
    assert_eq!(scene["clip_from_world"].as_array().map(Vec::len), Some(4));
    assert_eq!(
        scene["world_from_model"][0].as_array().map(Vec::len),
        Some(4)
    );
    assert_eq!(scene["lights"].as_array().map(Vec::len), Some(2));
    for key in ["view_dir", "background"] {
        assert_eq!(scene[key].as_array().map(Vec::len), Some(3), "{key}");
    }
    for key in ["ka", "kd", "ks", "n"] {
        assert!(scene["material"][key].is_number(), "{key}");
    }
}

#[test]
fn compare_reports_every_mode() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "compare",
            "--size",
            "128x128",
            "--modes",
            "phong,cubic,adaptive-auto",
            "--repeat",
            "1",
            "--json",
            "c.json",
            "--csv",
            "c.csv",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("| cubic |") && text.contains("| adaptive-auto |"),
        "{text}"
    );
    let report: serde_json::Value = read_json(dir.path(), "c.json");
    let modes = report["modes"].as_array().expect("modes");
    assert_eq!(modes.len(), 3);
    for m in modes {
        for key in [
            "interval",
            "nmse",
            "nmse_diffuse",
            "nmse_specular",
            "psnr_db",
            "max_err_lsb",
            "over_1lsb_frac",
            "exact_evals_per_px",
            "shade_ns_per_px",
            "speedup_vs_phong",
            "modelled_speedup",
            "mean_run_px",
        ] {
            assert!(m[key].is_number() || m[key].is_null(), "{key} in {m}");
        }
        for key in ["add", "mul", "div", "sqrt", "pow"] {
            assert!(m["ops_per_px"][key].is_number(), "{key}");
        }
        assert!(m["regions"].as_array().is_some_and(|r| !r.is_empty()));
    }
    assert_eq!(modes[0]["nmse"], 0.0);
    // A cheaper power makes the polynomial mode's modelled speedup smaller.
    let modelled = |json: &str, latencies: &[&str]| {
        let mut args = vec![
            "compare",
            "--size",
            "64x64",
            "--modes",
            "phong,cubic",
            "--repeat",
            "1",
            "--json",
            json,
        ];
        args.extend_from_slice(latencies);
        let out = visage(&args, dir.path());
        assert!(out.status.success(), "{}", stderr(&out));
        read_json(dir.path(), json)["modes"][1]["modelled_speedup"]
            .as_f64()
            .unwrap_or(f64::NAN)
    };
    let (cheap, default) = (
        modelled("d.json", &["--latencies", "pow=1"]),
        modelled("e.json", &[]),
    );
    assert!(cheap < default, "{cheap} vs {default}");
    assert!(
        modes[1]["nmse"]
            .as_f64()
            .is_some_and(|v| v > 0.0 && v < 1e-4)
    );
    let csv = std::fs::read_to_string(dir.path().join("c.csv")).expect("csv");
    assert_eq!(csv.lines().count(), 4);
}

#[test]
fn bench_prints_the_table_and_writes_json_and_plot() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "bench",
            "--sizes",
            "64,96",
            "--modes",
            "phong,cubic",
            "--repeat",
            "1",
            "--no-crossover",
            "--json",
            "b.json",
            "--plot",
            "b.png",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("| cubic | 96² |"), "{text}");
    let report: serde_json::Value = read_json(dir.path(), "b.json");
    assert_eq!(report["table"].as_array().map(Vec::len), Some(2));
    assert!(image::open(dir.path().join("b.png")).is_ok());
    let out = visage(&["bench", "--sizes", "0"], dir.path());
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn heatmaps_are_written_with_a_legend() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "render",
            "--size",
            "96x80",
            "--mode",
            "linear",
            "--out",
            "r.png",
            "--heatmap",
            "h.png",
            "--heatmap-log",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let h = image::open(dir.path().join("h.png"))
        .expect("heatmap")
        .to_rgb8();
    assert_eq!(h.dimensions(), (96, 80 + visage_core::heatmap::LEGEND_PX));
    let out = visage(
        &[
            "compare",
            "--size",
            "64x64",
            "--modes",
            "cubic,linear",
            "--repeat",
            "1",
            "--heatmap-dir",
            "maps",
            "--heatmap-max",
            "8",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    for mode in ["cubic", "linear"] {
        assert!(
            dir.path().join("maps").join(format!("{mode}.png")).exists(),
            "{mode}"
        );
    }
    let out = visage(
        &[
            "render",
            "--heatmap",
            "x.png",
            "--heatmap-max",
            "-1",
            "--size",
            "8x8",
        ],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn sixteen_bit_output() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &["render", "--size", "64x64", "--out", "d.png", "--depth16"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let png = image::open(dir.path().join("d.png")).expect("a PNG");
    assert_eq!(png.color(), image::ColorType::Rgb16);
}

#[test]
fn bad_input_exits_2_with_one_clear_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::write(
        dir.path().join("broken.obj"),
        b"v 0 0 0\nv 1 0 0\nv 0 nan 0\nf 1 2 3\n",
    )
    .expect("write");
    let cases: &[(&[&str], &str)] = &[
        (&["render", "--mesh", "missing.obj"], "missing.obj"),
        (&["render", "--mesh", "broken.obj"], "broken.obj"),
        (&["render", "--size", "0x10"], "size"),
        (&["render", "--size", "big"], "size"),
        (&["render", "--mode", "fancy"], "fancy"),
        (&["render", "--view", "sideways"], "sideways"),
        (&["render", "--light", "1,2"], "three"),
        (&["render", "--light", "0,0,0"], "zero"),
        (&["render", "--shininess", "-3"], "shininess"),
        (&["render", "--albedo", "2,0,0"], "albedo"),
        (&["render", "--albedo", "-1,0,0"], "albedo"),
        (&["render", "--threads", "0"], "threads"),
        (
            &["render", "--out", "no/such/dir/x.png", "--size", "8x8"],
            "no/such/dir",
        ),
    ];
    for (args, needle) in cases {
        let out = visage(args, dir.path());
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(
            err.trim_end().lines().count(),
            1,
            "{args:?}: one line, got {err}"
        );
        assert!(
            err.contains(needle),
            "{args:?}: '{err}' should mention {needle}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}
