//! Every WGSL shader parses and validates with naga, so a broken shader fails
//! `cargo test` even where no adapter exists; and every file in `shaders/` is built.

use wgpu::naga;

#[test]
fn every_shader_parses_and_validates() {
    for (name, source) in visage_gpu::shaders::ALL {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
    }
}

#[test]
fn every_file_in_shaders_is_built() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shaders");
    let mut files = 0;
    for entry in std::fs::read_dir(&dir).expect("the shaders folder") {
        let path = entry.expect("a folder entry").path();
        if path.extension().is_some_and(|e| e == "wgsl") {
            let text = std::fs::read_to_string(&path).expect("a shader");
            assert!(
                visage_gpu::shaders::ALL
                    .iter()
                    .any(|(_, s)| s.contains(&text)),
                "{} is in no built shader",
                path.display()
            );
            files += 1;
        }
    }
    assert!(files >= 3, "only {files} shaders in {}", dir.display());
}

#[test]
fn a_broken_shader_fails_validation() {
    // What the first test guards against: a type error the parser alone would pass.
    let broken = visage_gpu::shaders::SHADE_EXACT.replace(
        "px.index = at.y * shade.width + at.x;",
        "px.index = at.y * shade.width + 1.0;",
    );
    assert_ne!(broken, visage_gpu::shaders::SHADE_EXACT);
    let parsed = naga::front::wgsl::parse_str(&broken);
    let valid = parsed.map(|m| {
        naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::default(),
        )
        .validate(&m)
        .is_ok()
    });
    assert!(!matches!(valid, Ok(true)));
}
