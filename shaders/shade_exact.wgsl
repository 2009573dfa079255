// The exact modes, `phong` and `phong-reflect`: every covered pixel shaded from its
// interpolated normal, one invocation per pixel. (`common.wgsl` is prepended.)

@compute @workgroup_size(8, 8)
fn shade_exact(@builtin(global_invocation_id) at: vec3<u32>) {
    let px = covered_pixel(at);
    if px.id == NO_TRIANGLE {
        return;
    }
    let i = exact(textureLoad(g_normal, px.xy, 0).xyz, shade.lobe);
    let s = surface_at(triangle_of(px.id), textureLoad(g_bary, px.xy, 0).xy);
    put(px.index, combine(s, i), i);
}
