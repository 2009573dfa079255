//! The WGSL sources, from the top-level `shaders/`: each shading shader is compiled
//! with `common.wgsl` prepended, and the passes that locate a pixel in its triangle
//! with `barycentric.wgsl` (WGSL has no include).

/// The G-buffer pass (vertex and fragment).
pub const GBUFFER: &str = include_str!("../../../shaders/gbuffer.wgsl");

/// The exact modes' compute pass.
pub const SHADE_EXACT: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/shade_exact.wgsl")
);

/// `gouraud`'s vertex and pixel passes.
pub const SHADE_GOURAUD: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/shade_gouraud.wgsl")
);

/// The polynomial modes' planning and interval passes.
pub const SHADE_POLY: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/shade_poly.wgsl")
);

/// The error metrics' reductions and the heatmap.
pub const METRICS: &str = include_str!("../../../shaders/metrics.wgsl");

/// The viewport's picture from a shaded frame.
pub const COMPOSE: &str = concat!(
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/compose.wgsl")
);

/// Every shader module the renderer builds, by name, as it builds it.
pub const ALL: [(&str, &str); 6] = [
    ("compose", COMPOSE),
    ("metrics", METRICS),
    ("gbuffer", GBUFFER),
    ("shade_exact", SHADE_EXACT),
    ("shade_gouraud", SHADE_GOURAUD),
    ("shade_poly", SHADE_POLY),
];

#[cfg(test)]
mod tests {
    use wgpu::naga;

    /// The size naga lays the WGSL struct `name` of `source` out at.
    fn wgsl_size(source: &str, name: &str) -> u32 {
        let module = naga::front::wgsl::parse_str(source).expect("parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("lays out");
        let (handle, _) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        layouter[handle].size
    }

    #[test]
    fn the_rust_mirrors_of_the_shaders_structs_have_their_sizes() {
        use std::mem::size_of;
        for (source, name, rust) in [
            (
                super::GBUFFER,
                "Frame",
                size_of::<crate::gbuffer::FrameUniform>(),
            ),
            (
                super::SHADE_EXACT,
                "Shade",
                size_of::<crate::shade::ShadeUniform>(),
            ),
            (
                super::SHADE_EXACT,
                "Light",
                size_of::<crate::shade::LightEntry>(),
            ),
            (
                super::SHADE_EXACT,
                "Material",
                size_of::<crate::mesh_buffers::MaterialEntry>(),
            ),
            (
                super::SHADE_GOURAUD,
                "Vertices",
                size_of::<crate::gouraud::VerticesUniform>(),
            ),
            (
                super::COMPOSE,
                "Compose",
                size_of::<crate::compose::ComposeUniform>(),
            ),
            (
                super::SHADE_POLY,
                "Poly",
                size_of::<crate::poly::PolyUniform>(),
            ),
        ] {
            assert_eq!(wgsl_size(source, name) as usize, rust, "{name}");
        }
    }
}
