//! The render crate's module graph: the hardware model (`datapath`) and the shared
//! interval vocabulary (`interval`) must not use the shading modes, so `shading →
//! datapath → interval` has no cycle. Read from the sources, as a compiler would not
//! object. (That the renderer knows no faces and no Verilog, Cargo enforces: it does not
//! depend on `visage-face` or `visage-rtl`.)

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
