// The exact modes, `phong` and `phong-reflect`: every covered pixel shaded from its
// interpolated normal, one invocation per pixel. (`common.wgsl` is prepended.)

@compute @workgroup_size(8, 8)
fn shade_exact(@builtin(global_invocation_id) at: vec3<u32>) {
    if at.x >= shade.width || at.y >= shade.height {
        return;
    }
    let p = at.y * shade.width + at.x;
    let xy = vec2<i32>(at.xy);
    let id = textureLoad(g_id, xy, 0).x;
    if id == NO_TRIANGLE {
        put_background(p);
        return;
    }
    let i = exact(textureLoad(g_normal, xy, 0).xyz, shade.lobe);
    let s = surface_at(triangle_of(id), textureLoad(g_bary, xy, 0).xy);
    put(p, combine(s, i), i);
}
