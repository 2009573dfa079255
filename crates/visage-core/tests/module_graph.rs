//! The core's module graph: the rendering layer does not use the face layer (until
//! they are crates of their own), and the hardware model (`datapath`) and the shared
//! interval vocabulary (`interval`) must not use the shading modes, so `shading →
//! datapath → interval` has no cycle. Read from the sources, as a compiler would not
//! object.

use std::path::{Path, PathBuf};

/// Every `.rs` file under `dir`, recursively.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).expect("a source folder").flatten() {
        let path = entry.path();
        if path.is_dir() {
            files.extend(sources(&path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            files.push(path);
        }
    }
    files
}

/// The code lines of `path` (comments dropped) that name module `module`.
fn uses_of(path: &Path, module: &str) -> Vec<String> {
    let text = std::fs::read_to_string(path).expect("a readable source");
    let pattern = format!("{module}::");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or_default())
        .filter(|code| {
            code.match_indices(&pattern).any(|(at, _)| {
                // A path segment, not the end of a longer name.
                code[..at]
                    .chars()
                    .last()
                    .is_none_or(|c| !(c.is_alphanumeric() || c == '_'))
            })
        })
        .map(|code| format!("{}: {}", path.display(), code.trim()))
        .collect()
}

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn the_datapath_and_the_interval_maths_do_not_use_the_shading_modes() {
    let mut files = sources(&src().join("datapath"));
    assert!(files.len() >= 5, "the datapath's sources are found");
    files.push(src().join("interval.rs"));
    let offending: Vec<String> = files.iter().flat_map(|f| uses_of(f, "shading")).collect();
    assert!(
        offending.is_empty(),
        "a cycle back into shading: {offending:#?}"
    );
    let interval_uses_datapath = uses_of(&src().join("interval.rs"), "datapath");
    assert!(
        interval_uses_datapath.is_empty(),
        "{interval_uses_datapath:#?}"
    );
}

#[test]
fn the_check_sees_a_use_of_shading() {
    // The check itself: shading's own sources name the datapath and the interval
    // maths, which the same scan must find.
    let shading = sources(&src().join("shading"));
    let found = |module: &str| shading.iter().any(|f| !uses_of(f, module).is_empty());
    assert!(found("datapath") && found("interval"));
}

/// The core's rendering layer: what a renderer of any mesh needs.
fn render_layer() -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = ["mesh", "raster", "shading", "datapath"]
        .iter()
        .flat_map(|d| sources(&src().join(d)))
        .collect();
    for file in [
        "scene.rs",
        "render.rs",
        "interval.rs",
        "frame.rs",
        "frame_metrics.rs",
        "heatmap.rs",
        "color.rs",
        "bitmap_font.rs",
        "region.rs",
    ] {
        files.push(src().join(file));
    }
    files
}

/// The modules that understand and edit a face.
const FACE_LAYER: [&str; 7] = [
    "regions",
    "face",
    "anthropometry",
    "sculpt",
    "session",
    "scan_compare",
    "registration",
];

#[test]
fn the_rendering_layer_does_not_use_the_face_layer() {
    let files = render_layer();
    assert!(files.len() >= 40, "the rendering layer's sources are found");
    let offending: Vec<String> = files
        .iter()
        .flat_map(|f| FACE_LAYER.iter().flat_map(move |m| uses_of(f, m)))
        .collect();
    assert!(
        offending.is_empty(),
        "the renderer reaches into the face layer: {offending:#?}"
    );
}

#[test]
fn the_layer_check_sees_a_use_of_the_face_layer() {
    // The face layer's own sources name each other, which the same scan must find.
    let sculpt = sources(&src().join("sculpt"));
    assert!(sculpt.iter().any(|f| !uses_of(f, "regions").is_empty()));
}
