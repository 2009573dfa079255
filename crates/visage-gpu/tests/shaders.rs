//! Every WGSL shader parses, validates and translates to SPIR-V with naga, so a broken
//! shader fails `cargo test` even where no adapter exists; and every file in `shaders/`
//! is built.

use wgpu::naga;

#[test]
fn every_shader_parses_and_validates() {
    for (name, source) in visage_gpu::shaders::ALL {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        // The subgroup variant needs the device's subgroups and SPIR-V 1.3; no other
        // shader may use them.
        let subgroups = name.ends_with("_subgroups");
        let capabilities = if subgroups {
            naga::valid::Capabilities::SUBGROUP
        } else {
            naga::valid::Capabilities::default()
        };
        let info = naga::valid::Validator::new(naga::valid::ValidationFlags::all(), capabilities)
            .subgroup_stages(naga::valid::ShaderStages::COMPUTE)
            .subgroup_operations(naga::valid::SubgroupOperationSet::all())
            .validate(&module)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        let spv_options = naga::back::spv::Options {
            lang_version: if subgroups { (1, 3) } else { (1, 0) },
            ..naga::back::spv::Options::default()
        };
        // Overrides take the values pipelines give them: their defaults, and each row
        // width the renderer may pick for the row kernel.
        let mut constant_sets = vec![naga::back::PipelineConstants::default()];
        if module
            .overrides
            .iter()
            .any(|(_, o)| o.name.as_deref() == Some("row_lanes"))
        {
            for lanes in [8.0, 64.0] {
                let mut constants = naga::back::PipelineConstants::default();
                constants.insert("row_lanes".to_owned(), lanes);
                constant_sets.push(constants);
            }
        }
        for constants in &constant_sets {
            let (module, info) =
                naga::back::pipeline_constants::process_overrides(&module, &info, None, constants)
                    .unwrap_or_else(|e| panic!("{name} with {constants:?}: {e}"));
            // Vulkan's backend, which CI's lavapipe runs: naga's SPIR-V writer has failed
            // on shaders that validate.
            let spirv = std::panic::catch_unwind(|| {
                naga::back::spv::write_vec(&module, &info, &spv_options, None)
            });
            match spirv {
                Ok(Ok(words)) => assert!(!words.is_empty(), "{name}: empty SPIR-V"),
                Ok(Err(e)) => panic!("{name} with {constants:?}: SPIR-V: {e}"),
                Err(_) => panic!("{name} with {constants:?}: naga's SPIR-V writer panicked"),
            }
        }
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
