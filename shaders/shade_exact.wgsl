// The exact modes, `phong` and `phong-reflect`: every covered pixel shaded from its
// interpolated normal, one invocation per pixel. (`common.wgsl` is prepended.)

@compute @workgroup_size(32, 8)
fn shade_exact(@builtin(global_invocation_id) at: vec3<u32>) {
    let px = covered_pixel(at);
    if px.id == NO_TRIANGLE {
        return;
    }
    let t = triangle_of(px.id);
    let b = pixel_barycentrics(t, px.xy);
    let i = exact(normal_in(t, b), shade.lobe);
    let s = surface_at(t, b.yz);
    put(px.index, combine(s, i), i, px.id);
}
