//! The WGSL sources, from the top-level `shaders/`: each shading shader is compiled
//! with `common.wgsl` and `barycentric.wgsl` prepended (a pixel is located in its
//! triangle from the visibility buffer), `compose.wgsl` with the latter (WGSL has no
//! include).

/// The G-buffer pass (vertex and fragment).
pub const GBUFFER: &str = include_str!("../../../shaders/gbuffer.wgsl");

/// The frame's set-up of triangles and vertices the shading passes read.
pub const SETUP: &str = concat!(
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/setup.wgsl")
);

/// The exact modes' compute pass.
pub const SHADE_EXACT: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/shade_exact.wgsl")
);

/// `gouraud`'s vertex and pixel passes.
pub const SHADE_GOURAUD: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/shade_gouraud.wgsl")
);

/// The polynomial modes' planning and interval passes, and the row kernel's bit phases
/// lane by segment.
pub const SHADE_POLY: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/shade_poly.wgsl"),
    include_str!("../../../shaders/rows_segments.wgsl")
);

/// [`SHADE_POLY`] with the row kernel's bit phases by subgroup ballots (for devices with
/// `Features::SUBGROUP`; naga takes subgroup operations without an `enable`).
pub const SHADE_POLY_SUBGROUPS: &str = concat!(
    include_str!("../../../shaders/common.wgsl"),
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/shade_poly.wgsl"),
    include_str!("../../../shaders/rows_ballot.wgsl")
);

/// The error metrics' reductions and the heatmap.
pub const METRICS: &str = include_str!("../../../shaders/metrics.wgsl");

/// The viewport's picture from a shaded frame.
pub const COMPOSE: &str = concat!(
    include_str!("../../../shaders/barycentric.wgsl"),
    include_str!("../../../shaders/compose.wgsl")
);

/// Every shader module the renderer builds, by name, as it builds it.
pub const ALL: [(&str, &str); 8] = [
    ("compose", COMPOSE),
    ("metrics", METRICS),
    ("gbuffer", GBUFFER),
    ("setup", SETUP),
    ("shade_exact", SHADE_EXACT),
    ("shade_gouraud", SHADE_GOURAUD),
    ("shade_poly", SHADE_POLY),
    ("shade_poly_subgroups", SHADE_POLY_SUBGROUPS),
];

/// A Rust struct that mirrors a WGSL struct member by member: the same names in the
/// same order at the same byte offsets (padding fields left out), which the tests check
/// against naga's layout of the shader.
#[cfg(test)]
pub(crate) trait WgslMirror {
    /// The struct's name in WGSL.
    const WGSL: &'static str;
    /// Each member's name and byte offset, in order.
    fn members() -> Vec<(&'static str, usize)>;
}

/// Declares `$rust` the mirror of WGSL struct `$wgsl` with members `$field`s (invoked
/// beside the struct, where its fields are visible).
macro_rules! wgsl_mirror {
    ($rust:ty, $wgsl:literal, [$($field:ident),* $(,)?]) => {
        #[cfg(test)]
        impl crate::shaders::WgslMirror for $rust {
            const WGSL: &'static str = $wgsl;
            fn members() -> Vec<(&'static str, usize)> {
                vec![$((stringify!($field), std::mem::offset_of!($rust, $field))),*]
            }
        }
    };
}
pub(crate) use wgsl_mirror;

#[cfg(test)]
mod tests {
    use wgpu::naga;

    use super::WgslMirror;

    /// The size naga lays WGSL struct `name` of `source` out at, and each member's name
    /// and offset.
    fn wgsl_layout(source: &str, name: &str) -> (usize, Vec<(String, usize)>) {
        let module = naga::front::wgsl::parse_str(source).expect("parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("lays out");
        let (handle, ty) = module
            .types
            .iter()
            .find(|(_, t)| t.name.as_deref() == Some(name))
            .unwrap_or_else(|| panic!("no struct {name}"));
        let naga::TypeInner::Struct { members, .. } = &ty.inner else {
            panic!("{name} is not a struct");
        };
        let members = members
            .iter()
            .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
            .collect();
        (layouter[handle].size as usize, members)
    }

    /// `T` has the size and the members (names, order, offsets) of its WGSL struct.
    fn check<T: WgslMirror>(source: &str) {
        let (size, wgsl) = wgsl_layout(source, T::WGSL);
        let rust: Vec<(String, usize)> = T::members()
            .into_iter()
            .map(|(n, o)| (n.to_owned(), o))
            .collect();
        assert_eq!(wgsl, rust, "{}'s members", T::WGSL);
        assert_eq!(size, std::mem::size_of::<T>(), "{}'s size", T::WGSL);
    }

    #[test]
    fn the_rust_mirrors_of_the_shaders_structs_have_their_layouts() {
        check::<crate::gbuffer::FrameUniform>(super::GBUFFER);
        check::<crate::shade::ShadeUniform>(super::SHADE_EXACT);
        check::<crate::shade::LightEntry>(super::SHADE_EXACT);
        check::<crate::mesh_buffers::MaterialEntry>(super::SHADE_EXACT);
        check::<crate::gouraud::VerticesUniform>(super::SHADE_GOURAUD);
        check::<crate::compose::ComposeUniform>(super::COMPOSE);
        check::<crate::poly::PolyUniform>(super::SHADE_POLY);
        check::<crate::setup::SetupUniform>(super::SETUP);
    }

    #[test]
    fn a_member_out_of_place_is_seen() {
        // A Light whose Rust mirror swapped two members: same size, other offsets.
        struct Swapped;
        impl WgslMirror for Swapped {
            const WGSL: &'static str = "Light";
            fn members() -> Vec<(&'static str, usize)> {
                vec![("dir", 0), ("color", 16), ("half_vec", 32)]
            }
        }
        let (_, wgsl) = wgsl_layout(super::SHADE_EXACT, "Light");
        let swapped: Vec<(String, usize)> = Swapped::members()
            .into_iter()
            .map(|(n, o)| (n.to_owned(), o))
            .collect();
        assert_ne!(wgsl, swapped);
    }
}
