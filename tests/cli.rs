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
fn render_on_the_gpu_draws_the_cpus_picture_and_falls_back_with_a_note() {
    let dir = tempfile::tempdir().expect("temp dir");
    let args = |extra: &[&'static str]| {
        let mut a = vec!["render", "--size", "128x96", "--mode", "phong-reflect"];
        a.extend_from_slice(extra);
        a
    };
    let gpu = visage(
        &args(&[
            "--gpu", "--out", "g.png", "--json", "g.json", "--repeat", "2",
        ]),
        dir.path(),
    );
    assert!(gpu.status.success(), "{}", stderr(&gpu));
    let stdout = String::from_utf8_lossy(&gpu.stdout);
    assert!(stdout.contains("on the GPU"), "{stdout}");
    let report = read_json(dir.path(), "g.json");
    assert!(
        report["renderer"]
            .as_str()
            .is_some_and(|r| r.starts_with("gpu: ")),
        "{report}"
    );
    let cpu = visage(&args(&["--out", "c.png", "--json", "c.json"]), dir.path());
    assert!(cpu.status.success(), "{}", stderr(&cpu));
    assert_eq!(read_json(dir.path(), "c.json")["renderer"], "cpu");
    // The same picture to within a level of 8-bit rounding on a few pixels.
    let (g, c) = (
        image::open(dir.path().join("g.png"))
            .expect("GPU PNG")
            .to_rgb8(),
        image::open(dir.path().join("c.png"))
            .expect("CPU PNG")
            .to_rgb8(),
    );
    let worst = g
        .as_raw()
        .iter()
        .zip(c.as_raw())
        .map(|(a, b)| a.abs_diff(*b))
        .max();
    assert!(worst.is_some_and(|w| w <= 2), "worst difference {worst:?}");
    // The datapath is the CPU's: a note, and the CPU's picture.
    let datapath = visage(
        &[
            "render", "--gpu", "--size", "32x32", "--mode", "datapath", "--out", "d.png",
        ],
        dir.path(),
    );
    assert!(datapath.status.success(), "{}", stderr(&datapath));
    assert!(
        stderr(&datapath).contains("does not draw the datapath mode"),
        "{}",
        stderr(&datapath)
    );
}

#[test]
fn on_an_opengl_adapter_the_gpu_commands_draw_the_cpus_picture_or_fall_back_cleanly() {
    // Mesa's llvmpipe GL where it is installed (CI has it); whatever the GL adapter
    // lacks, the renderer says so at creation and the CPU draws: never a panic.
    let dir = tempfile::tempdir().expect("temp dir");
    let gl = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_visage"))
            .args(args)
            .current_dir(dir.path())
            .env("WGPU_BACKEND", "gl")
            .output()
            .expect("visage runs")
    };
    let render = gl(&[
        "render", "--gpu", "--size", "128x128", "--out", "g.png", "--json", "g.json",
    ]);
    let note = stderr(&render);
    assert!(render.status.success(), "{note}");
    assert!(!note.contains("panicked"), "{note}");
    let cpu = visage(
        &["render", "--size", "128x128", "--out", "c.png"],
        dir.path(),
    );
    assert!(cpu.status.success(), "{}", stderr(&cpu));
    let picture = |name: &str| image::open(dir.path().join(name)).expect(name).to_rgb8();
    let worst = picture("g.png")
        .as_raw()
        .iter()
        .zip(picture("c.png").as_raw())
        .map(|(a, b)| a.abs_diff(*b))
        .max();
    match read_json(dir.path(), "g.json")["renderer"].as_str() {
        Some(r) if r.starts_with("gpu: ") => {
            assert!(worst.is_some_and(|w| w <= 2), "{r}: worst {worst:?}")
        }
        renderer => {
            assert_eq!(renderer, Some("cpu"));
            assert!(
                note.contains("the CPU renderer draws instead"),
                "a one-line note says why: {note}"
            );
            assert_eq!(worst, Some(0), "the CPU's own picture");
        }
    }
    let compare = gl(&[
        "compare", "--gpu", "--size", "64x64", "--modes", "cubic", "--repeat", "1",
    ]);
    assert!(compare.status.success(), "{}", stderr(&compare));
    assert!(
        !stderr(&compare).contains("panicked"),
        "{}",
        stderr(&compare)
    );
}

#[test]
fn compare_and_bench_on_the_gpu_report_gpu_figures_beside_the_cpus() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "compare",
            "--gpu",
            "--size",
            "160x160",
            "--modes",
            "phong,cubic,adaptive,adaptive-auto,datapath",
            "--repeat",
            "2",
            "--json",
            "c.json",
            "--csv",
            "c.csv",
            "--heatmap-dir",
            "maps",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("GPU vs CPU"), "{stdout}");
    assert!(
        stderr(&out).contains("does not draw datapath"),
        "{}",
        stderr(&out)
    );
    let report = read_json(dir.path(), "c.json");
    assert!(report["adapter"].as_str().is_some_and(|a| !a.is_empty()));
    let modes = report["modes"].as_array().expect("rows");
    assert_eq!(modes.len(), 5);
    for row in modes {
        let mode = row["mode"].as_str().unwrap_or_default();
        let nmse = row["nmse"].as_f64().unwrap_or(f64::NAN);
        let cpu = row["cpu_nmse"].as_f64().unwrap_or(f64::NAN);
        match mode {
            "phong" => assert_eq!(nmse, 0.0, "phong against itself"),
            "datapath" => assert_eq!(row["renderer"], "cpu"),
            _ => {
                assert_eq!(row["renderer"], "gpu", "{mode}");
                // The GPU's error against its Phong is the CPU's against its own.
                assert!(
                    (nmse - cpu).abs() <= 0.05 * cpu + 1e-9,
                    "{mode}: GPU {nmse} vs CPU {cpu}"
                );
                assert!(
                    row["nmse_vs_cpu"].as_f64().is_some_and(|v| v < 1e-5),
                    "{mode}"
                );
                assert!(row["regions"].as_array().is_some_and(|r| !r.is_empty()));
            }
        }
        assert!(
            dir.path().join("maps").join(format!("{mode}.png")).exists(),
            "{mode}'s heatmap"
        );
    }
    let csv = std::fs::read_to_string(dir.path().join("c.csv")).expect("CSV");
    assert_eq!(csv.lines().count(), 6);
    let bench = visage(
        &[
            "bench",
            "--gpu",
            "--sizes",
            "64",
            "--gpu-sizes",
            "96,128",
            "--modes",
            "phong,adaptive,adaptive-auto",
            "--auto-cost",
            "ops",
            "--repeat",
            "1",
            "--no-crossover",
            "--json",
            "b.json",
        ],
        dir.path(),
    );
    assert!(bench.status.success(), "{}", stderr(&bench));
    let stdout = String::from_utf8_lossy(&bench.stdout);
    assert!(stdout.contains("GPU renderer on"), "{stdout}");
    let report = read_json(dir.path(), "b.json");
    assert!(report["gpu"]["row_lanes"].as_u64().is_some_and(|l| l >= 8));
    let rows = report["gpu"]["rows"].as_array().expect("GPU rows");
    assert_eq!(rows.len(), 6);
    for row in rows {
        for key in ["frame_ms", "cpu_frame_ms"] {
            assert!(row[key].as_f64().is_some_and(|v| v > 0.0), "{key}: {row}");
        }
        assert!(
            row["nmse_vs_cpu"].as_f64().is_some_and(|v| v < 1e-5),
            "{row}"
        );
        // A frame drawn is one submission and one wait, and so is a comparison.
        for key in ["draw_sync", "compare_sync"] {
            assert_eq!(row[key]["submits"], 1, "{key}: {row}");
            assert_eq!(row[key]["waits"], 1, "{key}: {row}");
        }
        // With timestamp queries, each pass a mode runs is timed and none it does not:
        // `adaptive-auto` plans and shades the reference in passes of their own;
        // `adaptive` does both in its row kernel, and `phong` is its own reference.
        if row["raster_ms"].as_f64().is_some() {
            let separate = row["mode"] == "adaptive-auto";
            for key in ["plan_ms", "reference_ms"] {
                assert_eq!(
                    row[key].as_f64().is_some_and(|v| v > 0.0),
                    separate,
                    "{key}: {row}"
                );
            }
            // The share of the shading's lanes with a covered pixel, where its lanes
            // each take a pixel (not the pass over `adaptive-auto`'s intervals).
            let share = row["shade_lane_share"].as_f64();
            assert_eq!(share.is_some(), !separate, "share: {row}");
            assert!(share.is_none_or(|s| s > 0.0 && s <= 1.0), "share: {row}");
            // The span holds the passes: no less than the shading alone.
            let (span, shade) = (row["span_ms"].as_f64(), row["shade_ms"].as_f64());
            assert!(span.zip(shade).is_some_and(|(a, b)| a >= b), "span: {row}");
        }
    }
}

#[test]
fn bench_app_times_the_viewport_frame_on_both_renderers() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "bench",
            "--only",
            "--app",
            "1600x300",
            "--app-modes",
            "phong,cubic",
            "--repeat",
            "1",
            "--json",
            "a.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("App viewport frame"), "{stdout}");
    assert!(
        !stdout.contains("crossover"),
        "--only skips the other tables: {stdout}"
    );
    let report = read_json(dir.path(), "a.json");
    let rows = report["app"]["rows"].as_array().expect("viewport rows");
    assert_eq!(rows.len(), 2);
    for row in rows {
        assert!(
            row["gpu_frame_ms"].as_f64().is_some_and(|v| v > 0.0),
            "{row}"
        );
        assert!(
            row["cpu_frame_ms"].as_f64().is_some_and(|v| v > 0.0),
            "{row}"
        );
        // The CPU draws at the viewport's 1024 cap, the GPU at the full size.
        assert_eq!(row["cpu_size"], serde_json::json!([1024, 192]), "{row}");
        assert_eq!(row["viewport"], serde_json::json!([1600, 300]), "{row}");
    }
}

#[test]
fn bench_measures_the_landmarks_of_a_face_given_with_its_truth() {
    let dir = tempfile::tempdir().expect("temp dir");
    // A face the default face is not (its chin brought forward) and the landmarks
    // Visage places on it: measured against themselves, the error is nil.
    let out = visage(
        &[
            "sculpt",
            "--procedure",
            "chin.projection=4mm",
            "--out",
            "face.obj",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out = visage(
        &[
            "analyze",
            "--mesh",
            "face.obj",
            "--landmarks-out",
            "face.csv",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out = visage(
        &[
            "bench",
            "--only",
            "--truth",
            "face.obj=face.csv",
            "--json",
            "b.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("Landmark error against the truth"),
        "{stdout}"
    );
    assert!(stdout.contains("| face.obj |"), "{stdout}");
    let report = read_json(dir.path(), "b.json");
    let faces = report["landmarks"]["faces"].as_array().expect("faces");
    assert_eq!(faces.len(), 1, "only the face given: {faces:?}");
    let errors = faces[0]["errors_mm"].as_object().expect("errors");
    for label in ["prn", "en_l", "ex_r", "ch_l", "sn", "pg"] {
        let e = errors[label].as_f64().expect("measured");
        assert!(e < 0.05, "{label}: {e} mm");
    }
    // A --truth that is not MESH=LANDMARKS, and a landmark file that is absent.
    for (args, says) in [
        (
            vec!["bench", "--only", "--truth", "face.obj"],
            "MESH=LANDMARKS",
        ),
        (
            vec!["bench", "--only", "--truth", "face.obj=none.csv"],
            "none.csv",
        ),
    ] {
        let out = visage(&args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn analyze_locates_writes_and_reads_the_anthropometric_landmarks() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "analyze",
            "--landmarks-out",
            "l.csv",
            "--landmarks-out",
            "l.fcsv",
            "--landmarks-out",
            "l.pp",
            "--json",
            "l.json",
            "--png",
            "l.png",
            "--profile-png",
            "p.png",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let profile = image::open(dir.path().join("p.png"))
        .expect("the profile picture")
        .to_rgb8();
    assert_eq!(profile.dimensions(), (5 * 480, 480));
    // The constructions are drawn: red (out of band) or green (in band) pixels.
    let drawn = profile
        .pixels()
        .filter(|p| (p.0 == [255, 90, 70]) || (p.0 == [60, 220, 90]))
        .count();
    assert!(drawn > 500, "{drawn} construction pixels");
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("| prn | pronasale | found |"), "{table}");
    assert!(table.contains("| en_l | endocanthion (left) |"), "{table}");
    let report = read_json(dir.path(), "l.json");
    let rows = &report["landmarks"];
    assert!(rows.as_array().is_some_and(|r| r.len() >= 26), "{rows}");
    let measured = report["measurements"].as_array().expect("measurements");
    assert_eq!(measured.len(), 13);
    assert!(
        measured.iter().all(|m| m["before"].as_f64().is_some()),
        "{measured:?}"
    );
    assert!(table.contains("| nasofrontal angle (g–n–prn) |"), "{table}");
    let picture = image::open(dir.path().join("l.png")).expect("the picture");
    assert_eq!(picture.width(), 3 * 640);
    // A file read back: the tip moved by hand, the rest as located.
    let csv = std::fs::read_to_string(dir.path().join("l.csv")).expect("the CSV");
    let moved: String = csv
        .lines()
        .map(|l| match l.strip_prefix("prn,") {
            Some(_) => "prn,1,2,3".to_string(),
            None => l.to_string(),
        })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.path().join("moved.csv"), moved).expect("writes");
    let out = visage(
        &["analyze", "--landmarks", "moved.csv", "--asymmetry"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("Asymmetry against the mirror image"),
        "{table}"
    );
    assert!(table.contains("| cheeks |"), "{table}");
    assert!(
        table.contains("| prn | pronasale | placed | 1.0 | 2.0 | 3.0 |"),
        "{table}"
    );
    // A session: before and after its edit, the chin's measures changed, the eyes' not.
    let out = visage(
        &[
            "sculpt",
            "--procedure",
            "chin.projection=4mm",
            "--out",
            "chin.obj",
            "--session",
            "chin.visage.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out = visage(
        &["analyze", "--session", "chin.visage.json", "--csv", "m.csv"],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("| measurement | before | after | change |"),
        "{table}"
    );
    let csv = std::fs::read_to_string(dir.path().join("m.csv")).expect("the CSV");
    let change = |key: &str| -> f64 {
        let row = csv
            .lines()
            .find(|l| l.starts_with(&format!("{key},")))
            .unwrap_or_else(|| panic!("{key} in {csv}"));
        row.split(',')
            .nth(5)
            .and_then(|v| v.parse().ok())
            .unwrap_or(f64::NAN)
    };
    assert!(change("facial_convexity").abs() > 0.5, "{csv}");
    assert_eq!(change("intercanthal_width"), 0.0, "{csv}");
    // Bad input: exit 2, the file and the problem named.
    std::fs::write(dir.path().join("bad.csv"), "name,x,y,z\nnose,1,2,3\n").expect("writes");
    let out = visage(&["analyze", "--landmarks", "bad.csv"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(
        err.contains("bad.csv") && err.contains("line 2") && err.contains("nose"),
        "{err}"
    );
    let out = visage(&["analyze", "--landmarks-out", "l.txt"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains(".fcsv"), "{}", stderr(&out));
}

#[test]
fn analyze_a_session_measures_asymmetry_before_and_after_with_its_placed_landmarks() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "sculpt",
            "--procedure",
            "chin.projection=4mm",
            "--out",
            "chin.obj",
            "--session",
            "chin.visage.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let analyze = |json: &str| {
        let out = visage(
            &[
                "analyze",
                "--session",
                "chin.visage.json",
                "--asymmetry",
                "--json",
                json,
            ],
            dir.path(),
        );
        assert!(out.status.success(), "{}", stderr(&out));
        (
            String::from_utf8_lossy(&out.stdout).into_owned(),
            read_json(dir.path(), json),
        )
    };
    let (table, report) = analyze("a.json");
    assert!(
        table.contains("Before: RMS") && table.contains("After:  RMS"),
        "{table}"
    );
    assert!(
        table.contains("| region | RMS mm before | after |"),
        "{table}"
    );
    assert!(table.contains("| endocanthion (en)"), "{table}");
    let asymmetry = &report["asymmetry"];
    assert!(
        asymmetry["after"]["rms_mm"].as_f64().is_some(),
        "{asymmetry}"
    );
    let en_vertical = |report: &serde_json::Value, which: &str| -> f64 {
        report["asymmetry"][which]
            .as_array()
            .and_then(|rows| rows.iter().find(|r| r["pair"] == "en"))
            .and_then(|r| r["vertical_mm"].as_f64())
            .unwrap_or_else(|| panic!("en in {which}: {report}"))
    };
    // The chin's edit does not move the canthi: the same difference before and after.
    let before = en_vertical(&report, "paired_before");
    assert!((en_vertical(&report, "paired_after") - before).abs() < 1e-3);
    // The left canthus placed 4 mm higher by hand, kept in the session: analyze reads
    // it, marks it placed and the pair's vertical difference grows by about that.
    let en_l = report["landmarks"]
        .as_array()
        .and_then(|rows| rows.iter().find(|r| r["label"] == "en_l"))
        .map(|r| r["mm"].clone())
        .expect("en_l");
    let mm = |k: usize| en_l[k].as_f64().expect("a number");
    let path = dir.path().join("chin.visage.json");
    let mut session: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("the session")).expect("JSON");
    session["anthro_landmarks"] = serde_json::json!([
        {"label": "en_l", "mm": [mm(0), mm(1) + 4.0, mm(2)], "status": "placed"}
    ]);
    std::fs::write(&path, session.to_string()).expect("writes");
    let (table, report) = analyze("b.json");
    assert!(
        table.contains("| en_l | endocanthion (left) | placed |"),
        "{table}"
    );
    // It lies on the vertex nearest where it was placed: the pair's difference grows by
    // as much as that vertex is higher (the face's up is the mesh's +Y).
    let placed_y = report["landmarks"]
        .as_array()
        .and_then(|rows| rows.iter().find(|r| r["label"] == "en_l"))
        .and_then(|r| r["mm"][1].as_f64())
        .expect("en_l");
    let raised = placed_y - mm(1);
    let grown = en_vertical(&report, "paired_before") - before;
    assert!(raised > 1.0, "raised by {raised} mm");
    assert!(
        (grown - raised).abs() < 0.1,
        "grew by {grown} mm, raised by {raised}"
    );
}

#[test]
fn analyze_writes_the_pdf_report_of_a_session_and_names_a_bad_path() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "sculpt",
            "--procedure",
            "chin.projection=4mm",
            "--out",
            "chin.obj",
            "--session",
            "chin.visage.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out = visage(
        &[
            "analyze",
            "--session",
            "chin.visage.json",
            "--pdf",
            "chin.pdf",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let pdf = std::fs::read(dir.path().join("chin.pdf")).expect("the PDF");
    assert!(
        pdf.starts_with(b"%PDF-") && pdf.len() > 20_000,
        "{} bytes",
        pdf.len()
    );
    // Where poppler-utils is installed, its text carries the edit and the note.
    match Command::new("pdftotext")
        .args(["-enc", "UTF-8", "chin.pdf", "-"])
        .current_dir(dir.path())
        .output()
    {
        Ok(text) => {
            let text = String::from_utf8_lossy(&text.stdout);
            assert!(text.contains("chin: projection +4.0 mm"), "{text}");
            assert!(
                text.contains("not a prediction of the surgical outcome"),
                "{text}"
            );
        }
        Err(_) => eprintln!("pdftotext (poppler-utils) not installed: the PDF's text not read"),
    }
    // An output path in a folder that does not exist: exit 2, the file named.
    let out = visage(&["analyze", "--pdf", "no-such-folder/r.pdf"], dir.path());
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("no-such-folder/r.pdf"), "{err}");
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
fn bench_studies_mesh_density_on_subdivided_faces() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "bench",
            "--sizes",
            "64",
            "--modes",
            "phong",
            "--repeat",
            "1",
            "--no-crossover",
            "--density",
            "1",
            "--json",
            "d.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("against mesh density"), "{text}");
    let report: serde_json::Value = read_json(dir.path(), "d.json");
    let density = report["density"].as_array().expect("density rows");
    assert_eq!(density.len(), 2);
    assert_eq!(density[0]["triangles"], 8448);
    assert_eq!(density[1]["triangles"], 4 * 8448);
    // Surface runs are longer than the paper's triangle spans, and need fewer exact
    // evaluations, at every density.
    for d in density {
        let run = |k: &str| d[k]["mean_run_px"].as_f64().unwrap_or(0.0);
        let evals = |k: &str| d[k]["exact_evals_per_px"].as_f64().unwrap_or(0.0);
        assert!(run("surface") > 2.0 * run("triangle"), "{d}");
        assert!(evals("surface") < evals("triangle"), "{d}");
    }
    let out = visage(&["bench", "--density", "9"], dir.path());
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
    assert_eq!(h.dimensions(), (96, 80 + visage_render::heatmap::LEGEND_PX));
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
        (&["datapath", "--samples", "0.1,0.2,0.3"], "4 samples"),
        (
            &[
                "datapath",
                "--samples",
                "0.1,0.2,0.3,0.4",
                "--bits",
                "in=40",
            ],
            "in=40",
        ),
        (
            &[
                "datapath",
                "--samples",
                "0.1,0.2,0.3,0.4",
                "--bits",
                "frac=2",
            ],
            "frac=2",
        ),
        (
            &["datapath", "--samples", "0.1,0.2,0.3,0.4", "--bits", "x=2"],
            "'x'",
        ),
        (
            &["datapath", "--samples", "0.1,0.2,0.3,0.4", "--div3", "half"],
            "half",
        ),
        (
            &["datapath", "--samples", "0.1,0.2,0.3,0.4", "--width", "12"],
            "power of two",
        ),
        (
            &["datapath", "--samples", "0.1,0.2,0.3,0.4", "--nodes", "7"],
            "node set",
        ),
        (
            &[
                "render", "--mode", "datapath", "--bits", "out=99", "--size", "8x8",
            ],
            "out=99",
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

#[test]
fn datapath_prints_every_register_transfer_and_writes_json_and_vcd() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "datapath",
            "--samples",
            "0.3,0.9,0.55,0.41",
            "--nodes",
            "1",
            "--width",
            "16",
            "--div3",
            "cascade",
            "--bits",
            "in=12,frac=16",
            "--json",
            "dp.json",
            "--vcd",
            "dp.vcd",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "coefficients",
        "| A |",
        "micro-steps",
        "| 16 | 6 | - | D | pass |",
        "cycles: 103",
    ] {
        assert!(text.contains(needle), "missing {needle} in\n{text}");
    }
    let json = read_json(dir.path(), "dp.json");
    let pixels = json["pixels"].as_array().expect("pixels");
    assert_eq!(pixels.len(), 17);
    // The nodes come back: I(0) = 0.3, I(1/4) = 0.41, I(1/2) = 0.55, I(1) = 0.9.
    for (x, want) in [(0, 0.3), (4, 0.41), (8, 0.55), (16, 0.9)] {
        let v = pixels[x]["value"].as_f64().expect("value");
        assert!((v - want).abs() < 2e-3, "pixel {x}: {v}");
    }
    for key in ["A", "B", "C", "D"] {
        assert!(json["coefficients"][key].is_f64(), "{key}");
    }
    assert_eq!(json["cycles"], 103);
    assert_eq!(json["div3"]["variant"], "cascade");
    assert_eq!(
        json["div3"]["relative_error"].as_f64(),
        Some(-(2f64.powi(-16)))
    );
    let vcd = std::fs::read_to_string(dir.path().join("dp.vcd")).expect("vcd written");
    assert!(
        vcd.contains("$var wire 26") && vcd.contains("RG"),
        "{}",
        &vcd[..300.min(vcd.len())]
    );
}

#[test]
fn the_datapath_mode_renders_reports_cycles_and_sweeps_the_div3_variants() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "render", "--mode", "datapath", "--size", "128x128", "--json", "r.json", "--out",
            "r.png",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let report = read_json(dir.path(), "r.json");
    let dp = &report["datapath"];
    assert!(dp["cycles_per_px"].as_f64().expect("cycles") > 0.0);
    assert!(dp["modelled_speedup"].as_f64().expect("speedup") > 0.0);
    assert_eq!(dp["overflows"], 0);
    let out = visage(
        &[
            "compare", "--modes", "datapath", "--sweep", "--size", "128x128", "--repeat", "1",
            "--json", "c.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("simulated hardware"), "{text}");
    let rows = read_json(dir.path(), "c.json")["modes"]
        .as_array()
        .expect("modes")
        .clone();
    assert_eq!(rows.len(), 15, "five variants × three widths");
    let nmse = |div3: &str, bits: u64| {
        rows.iter()
            .find(|r| r["datapath"]["div3"] == div3 && r["datapath"]["in_bits"] == bits)
            .and_then(|r| r["nmse"].as_f64())
            .expect("row")
    };
    assert!(nmse("paper-groups", 12) > 100.0 * nmse("paper-combined", 12));
    assert!(nmse("exact", 16) < nmse("exact", 8));
}

#[test]
fn regions_writes_labels_and_an_overlay_and_render_reads_them_back() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "regions",
            "--out",
            "face.regions.json",
            "--png",
            "overlay.png",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("| 1 | nose |") && text.contains("paper's rule"),
        "{text}"
    );
    let overlay = image::open(dir.path().join("overlay.png"))
        .expect("overlay")
        .to_rgb8();
    assert_eq!(
        overlay.dimensions(),
        (1024, 512),
        "front and profile side by side"
    );
    let labels = read_json(dir.path(), "face.regions.json");
    for key in ["version", "mesh_fingerprint", "labels_rle", "landmarks"] {
        assert!(labels.get(key).is_some(), "{key}");
    }
    for name in [
        "nose_tip",
        "subnasale",
        "left_eye",
        "right_eye",
        "left_mouth_corner",
        "right_mouth_corner",
        "chin",
    ] {
        assert_eq!(
            labels["landmarks"][name].as_array().map(Vec::len),
            Some(3),
            "{name}"
        );
    }
    // Render with the label file; compare reports every region.
    let out = visage(
        &[
            "compare",
            "--modes",
            "adaptive",
            "--regions",
            "face.regions.json",
            "--size",
            "128x128",
            "--repeat",
            "1",
            "--json",
            "c.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(String::from_utf8_lossy(&out.stdout).contains("NMSE per region"));
    let regions = read_json(dir.path(), "c.json")["modes"][0]["regions"]
        .as_array()
        .expect("regions")
        .len();
    assert!(regions >= 7, "{regions} regions in the image");
    // Moved landmarks re-segment; far-off ones are refused.
    let mut moved = labels["landmarks"].clone();
    moved["nose_tip"] = serde_json::json!([0.0, 0.0, 40.0]);
    std::fs::write(dir.path().join("off.json"), moved.to_string()).expect("write");
    let out = visage(
        &["regions", "--landmarks", "off.json", "--out", "x.json"],
        dir.path(),
    );
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("off the surface"), "{}", stderr(&out));
    let out = visage(
        &[
            "regions",
            "--landmarks",
            "face.regions.json",
            "--out",
            "again.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    assert_eq!(
        read_json(dir.path(), "again.json")["labels_rle"],
        labels["labels_rle"]
    );
}

#[test]
fn sculpt_applies_procedures_and_writes_mesh_report_csv_session_and_pictures() {
    let dir = tempfile::tempdir().expect("temp dir");
    let list = visage(&["sculpt", "--list"], dir.path());
    assert!(list.status.success());
    let text = String::from_utf8_lossy(&list.stdout);
    for needle in [
        "rhinoplasty.hump",
        "rhinoplasty.tip_rotation",
        "chin.projection",
        "lips.upper",
        "cheek.augmentation",
        "jawline.reduction",
        "brow.lift",
    ] {
        assert!(text.contains(needle), "--list lacks {needle}");
    }
    let out = visage(
        &[
            "sculpt",
            "--procedure",
            "rhinoplasty.hump=2mm",
            "--procedure",
            "chin.projection=3mm",
            "--out",
            "edited.obj",
            "--json",
            "r.json",
            "--csv",
            "m.csv",
            "--session",
            "s.visage.json",
            "--png",
            "ba.png",
            "--size",
            "128x128",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let report = read_json(dir.path(), "r.json");
    let max = report["max_displacement_mm"].as_f64().expect("max");
    assert!((max - 3.0).abs() < 0.3, "{max}");
    let regions = report["regions"].as_array().expect("regions");
    assert_eq!(regions.len(), 8);
    let nose = regions.iter().find(|r| r["name"] == "nose").expect("nose");
    assert!(nose["volume_change_ml"].as_f64().expect("ml") < 0.0);
    assert!((nose["max_displacement_mm"].as_f64().expect("mm") - 2.0).abs() < 0.2);
    let chin = regions.iter().find(|r| r["name"] == "chin").expect("chin");
    assert!(chin["volume_change_ml"].as_f64().expect("ml") > 0.0);
    assert_eq!(report["procedures"].as_array().map(Vec::len), Some(2));
    let edited =
        visage_mesh::Mesh::load(&dir.path().join("edited.obj")).expect("edited mesh loads");
    assert_eq!(
        edited.vertex_count(),
        visage_mesh::default_face::default_face().vertex_count()
    );
    let csv = std::fs::read_to_string(dir.path().join("m.csv")).expect("csv");
    assert!(
        csv.starts_with("kind,name,value,unit") && csv.contains("volume_change,nose,"),
        "{csv}"
    );
    assert!(csv.contains("angle,nasolabial"));
    let session = read_json(dir.path(), "s.visage.json");
    assert_eq!(session["version"], 1);
    assert_eq!(session["procedures"].as_array().map(Vec::len), Some(2));
    let picture = image::open(dir.path().join("ba.png"))
        .expect("picture")
        .to_rgb8();
    assert_eq!(picture.width(), 3 * 512);
}

#[test]
fn screenshot_regenerates_the_readme_pictures() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(&["screenshot", "--out", "shots"], dir.path());
    assert!(out.status.success(), "{}", stderr(&out));
    for name in [
        "default-face.png",
        "heatmaps.png",
        "regions-default-face.png",
        "sculpt-rhinoplasty.png",
        "sculpt-chin.png",
        "unseen-faces.png",
        "template-landmarks.png",
    ] {
        let img = image::open(dir.path().join("shots").join(name))
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .to_rgb8();
        assert!(img.width() >= 512 && img.height() >= 512, "{name}");
    }
}

#[test]
fn compare_scans_registers_a_second_scan_and_maps_the_simulation_against_the_outcome() {
    let dir = tempfile::tempdir().expect("temp dir");
    // The "outcome": the default face with its chin brought forward 4 mm; the
    // session simulates the same edit.
    let out = visage(
        &[
            "sculpt",
            "--procedure",
            "chin.projection=4mm",
            "--out",
            "after.obj",
            "--session",
            "plan.visage.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let out = visage(
        &[
            "compare-scans",
            "after.obj",
            "--json",
            "c.json",
            "--csv",
            "c.csv",
            "--png",
            "c.png",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(
        table.contains("ICP, point-to-plane, on forehead, nose-bridge, temples"),
        "{table}"
    );
    let report = read_json(dir.path(), "c.json");
    let region = |report: &serde_json::Value, part: &str, key: &str, name: &str| {
        report[part]["regions"]
            .as_array()
            .and_then(|rs| rs.iter().find(|r| r["region"] == key))
            .and_then(|r| r[name].as_f64())
            .unwrap_or_else(|| panic!("{part}.{key}.{name} in {report}"))
    };
    let chin_peak = region(&report, "comparison", "chin", "peak_mm");
    assert!((3.3..=4.3).contains(&chin_peak), "chin peak {chin_peak}");
    let forehead = region(&report, "comparison", "forehead", "mean_mm");
    assert!(forehead.abs() < 0.05, "forehead {forehead}");
    assert!(region(&report, "comparison", "chin", "volume_ml") > 0.5);
    assert_eq!(report["registration"]["converged"], true);
    let csv = std::fs::read_to_string(dir.path().join("c.csv")).expect("the CSV");
    assert!(csv.starts_with("id,x_mm,y_mm,z_mm,distance_mm,region\n"));
    assert!(csv.lines().skip(1).all(|l| l.split(',').count() == 6));
    let picture = image::open(dir.path().join("c.png")).expect("the map");
    assert_eq!(picture.width(), 1024);
    // With the session: the simulated face against the outcome misses by nothing,
    // while the real change is the chin's.
    let out = visage(
        &[
            "compare-scans",
            "after.obj",
            "--session",
            "plan.visage.json",
            "--json",
            "m.json",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let table = String::from_utf8_lossy(&out.stdout);
    assert!(table.contains("Where the simulation missed"), "{table}");
    assert!(
        table.contains("| region | simulated | real | missed |"),
        "{table}"
    );
    let report = read_json(dir.path(), "m.json");
    let missed = region(&report, "comparison", "chin", "rms_mm");
    assert!(
        missed < 0.05,
        "the simulation missed the chin by {missed} mm RMS"
    );
    let real = region(&report, "outcome", "chin", "peak_mm");
    assert!((3.3..=4.3).contains(&real), "the real change {real}");
    // Bad input: one clear line, exit 2.
    let far: String = std::fs::read_to_string(dir.path().join("after.obj"))
        .expect("the OBJ")
        .lines()
        .map(|l| match l.strip_prefix("v ") {
            Some(rest) => {
                let v: Vec<f32> = rest
                    .split_whitespace()
                    .filter_map(|x| x.parse().ok())
                    .collect();
                format!("v {} {} {}\n", v[0], v[1], v[2] + 40.0)
            }
            None => format!("{l}\n"),
        })
        .collect();
    std::fs::write(dir.path().join("far.obj"), far).expect("write");
    for (args, says) in [
        (
            vec!["compare-scans", "after.obj", "--mask", "scalp"],
            "unknown part 'scalp'",
        ),
        (
            vec!["compare-scans", "after.obj", "--max-iterations", "1"],
            "did not converge in 1 iterations",
        ),
        (
            vec!["compare-scans", "far.obj", "--as-they-lie"],
            "do not overlap",
        ),
        (vec!["compare-scans", "missing.obj"], "missing.obj"),
    ] {
        let out = visage(&args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(says), "{args:?}: {}", stderr(&out));
    }
}

#[test]
fn rtl_writes_the_verilog_and_vectors_and_co_simulates() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = visage(
        &[
            "rtl",
            "--out",
            "hw",
            "--bits",
            "in=8,frac=10",
            "--nodes",
            "2",
            "--eval",
            "fd",
        ],
        dir.path(),
    );
    assert!(out.status.success(), "{}", stderr(&out));
    let hw = dir.path().join("hw");
    for name in [
        "coef_logic.v",
        "coef_unit.v",
        "horner_unit.v",
        "fd_unit.v",
        "poly_top.v",
        "poly_top.in.hex",
        "poly_top.out.hex",
        "tb_poly_top.v",
        "coef_unit.in.hex",
        "fd_unit.out.hex",
        "phong_seq.v",
        "phong_pipe.v",
        "phong_pipe.in.hex",
        "tb_phong_seq.v",
    ] {
        let text = std::fs::read_to_string(hw.join(name)).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(!text.is_empty(), "{name} is empty");
    }
    let top = std::fs::read_to_string(hw.join("poly_top.v")).expect("top");
    assert!(
        top.contains("fd_unit eval_"),
        "the top instantiates the chosen evaluator"
    );
    // Bad input: one clear line, exit 2.
    std::fs::write(dir.path().join("file"), b"x").expect("write");
    for (args, needle) in [
        (&["rtl", "--out", "file/sub"][..], "file/sub"),
        (&["rtl", "--out", "hw", "--bits", "frac=99"][..], "frac=99"),
    ] {
        let bad = visage(args, dir.path());
        assert_eq!(bad.status.code(), Some(2), "{args:?}");
        let err = stderr(&bad);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(needle), "{err}");
    }
    let tools = ["iverilog", "verilator"]
        .iter()
        .all(|t| Command::new(t).arg("--version").output().is_ok());
    if !tools {
        println!("skipped the co-simulation: iverilog or verilator not installed");
        return;
    }
    let cosim = visage(
        &[
            "rtl",
            "--out",
            "hw",
            "--nodes",
            "quadratic",
            "--cosim",
            "--vectors",
            "2000",
        ],
        dir.path(),
    );
    assert!(cosim.status.success(), "{}", stderr(&cosim));
    let table = String::from_utf8_lossy(&cosim.stdout);
    for unit in [
        "coef_unit",
        "horner_unit",
        "fd_unit",
        "poly_top",
        "phong_seq",
        "phong_pipe",
    ] {
        for sim in ["icarus", "verilator"] {
            let row = format!("| {unit} | {sim} |");
            assert!(table.contains(&row), "{row} missing from\n{table}");
        }
    }
    assert!(
        table.lines().filter(|l| l.ends_with("|")).count() >= 14,
        "{table}"
    );
}

#[test]
fn rtl_synth_names_a_cell_library_it_cannot_read() {
    let dir = tempfile::tempdir().expect("temp dir");
    let lib = dir.path().join("cells.lib");
    std::fs::write(&lib, "library (broken) {").expect("write");
    let out = Command::new(env!("CARGO_BIN_EXE_visage"))
        .current_dir(dir.path())
        .env("VISAGE_LIBERTY", &lib)
        .args(["rtl", "--out", "hw", "--synth"])
        .output()
        .expect("run visage");
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert!(stderr(&out).contains("cells.lib"), "{}", stderr(&out));
    assert!(
        dir.path().join("hw/phong_pipe.v").exists(),
        "the Verilog is written before synthesis"
    );
}

#[test]
fn clean_drops_islands_crops_and_fills_holes_and_refuses_bad_input() {
    use visage_mesh::clean::{boundary_loops, components, keep_triangles};
    let dir = tempfile::tempdir().expect("temp dir");
    // The default face with a hole at the nose tip and a speck of noise above the head.
    let face = visage_mesh::default_face::default_face();
    let tip = face
        .positions
        .iter()
        .copied()
        .max_by(|a, b| a.z.total_cmp(&b.z))
        .expect("vertices");
    let radius = 3.0 / face.unit_mm;
    let keep: Vec<bool> = face
        .triangles
        .iter()
        .map(|t| {
            t.iter()
                .all(|&v| face.positions[v as usize].distance(tip) > radius)
        })
        .collect();
    let holed = keep_triangles(&face, &keep).expect("the face");
    let (lo, hi) = holed.bounds();
    let mut speck = visage_mesh::shapes::icosphere(1.0 / face.unit_mm, 1);
    let above = glam::Vec3::new(
        (lo.x + hi.x) / 2.0,
        hi.y + 20.0 / face.unit_mm,
        (lo.z + hi.z) / 2.0,
    );
    for p in &mut speck.positions {
        *p += above;
    }
    let offset = holed.vertex_count() as u32;
    let mut positions = holed.positions.clone();
    positions.extend(&speck.positions);
    let mut triangles = holed.triangles.to_vec();
    triangles.extend(speck.triangles.iter().map(|t| t.map(|v| v + offset)));
    let dirty = visage_mesh::Mesh::from_triangles("dirty", positions, triangles, face.unit_mm);
    let holes_before = boundary_loops(&dirty).len();
    visage_mesh::export::save(&dirty, &dir.path().join("dirty.ply")).expect("write");

    let out = visage(&["clean", "dirty.ply", "--out", "clean.ply"], dir.path());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "{}{text}", stderr(&out));
    for step in ["| islands |", "| crop |", "| holes |"] {
        assert!(text.contains(step), "no {step} row in\n{text}");
    }
    let cleaned = visage_mesh::Mesh::load(&dir.path().join("clean.ply")).expect("the cleaned mesh");
    let (_, sizes) = components(&cleaned);
    assert_eq!(sizes.len(), 1, "the speck is dropped");
    assert!(
        boundary_loops(&cleaned).len() < holes_before,
        "the nose tip's hole is filled"
    );
    assert!(
        cleaned.triangle_count() < dirty.triangle_count(),
        "the crop drops the back"
    );

    for (args, why) in [
        (
            &["clean", "missing.ply", "--out", "x.ply"][..],
            "missing.ply",
        ),
        (
            &[
                "clean",
                "dirty.ply",
                "--out",
                "x.ply",
                "--islands-percent",
                "200",
            ][..],
            "--islands-percent",
        ),
        (
            &["clean", "dirty.ply", "--out", "x.ply", "--triangles", "0"][..],
            "--triangles",
        ),
        (&["clean", "dirty.ply", "--out", "x.xyz"][..], "x.xyz"),
    ] {
        let out = visage(args, dir.path());
        assert_eq!(out.status.code(), Some(2), "{args:?}: {}", stderr(&out));
        assert!(stderr(&out).contains(why), "{args:?}: {}", stderr(&out));
    }
}
