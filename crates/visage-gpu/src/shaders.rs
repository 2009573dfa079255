//! The WGSL sources, from the top-level `shaders/`: each shading shader is compiled
//! with `common.wgsl` prepended (WGSL has no include).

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

/// Every shader module the renderer builds, by name, as it builds it.
pub const ALL: [(&str, &str); 3] = [
    ("gbuffer", GBUFFER),
    ("shade_exact", SHADE_EXACT),
    ("shade_gouraud", SHADE_GOURAUD),
];
