// `gouraud`: exact lighting at the vertices (`vertex_light`, one invocation per vertex),
// blended across each triangle by the pixel's barycentrics (`shade_gouraud`), with the
// arithmetic of the core's `gouraud` module. (`common.wgsl` is prepended.)

struct Vertices {
    count: u32,
}

@group(1) @binding(0) var<uniform> vertices: Vertices;
// Per vertex: diffuse (rgb) then specular (rgb), all lights summed.
@group(1) @binding(1) var<storage, read_write> vertex_light: array<vec4<f32>>;

fn plain_dot(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

@compute @workgroup_size(64)
fn vertex_light_pass(
    @builtin(global_invocation_id) at: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    // Rows of workgroups past the dispatch limit of one dimension.
    let v = at.x + at.y * groups.x * 64u;
    if v >= vertices.count {
        return;
    }
    let n = world_normal(v);
    var diffuse = vec3<f32>(0.0);
    var specular = vec3<f32>(0.0);
    for (var i = 0u; i < shade.light_count; i++) {
        let light = shade.lights[i];
        let ndl = plain_dot(n, light.dir.xyz);
        if ndl > 0.0 {
            diffuse += light.color.xyz * ndl;
            specular += light.color.xyz * power(plain_dot(n, light.half_vec.xyz));
        }
    }
    vertex_light[2u * v] = vec4<f32>(diffuse, 0.0);
    vertex_light[2u * v + 1u] = vec4<f32>(specular, 0.0);
}

@compute @workgroup_size(32, 8)
fn shade_gouraud(@builtin(global_invocation_id) at: vec3<u32>) {
    let px = covered_pixel(at);
    if px.id == NO_TRIANGLE {
        return;
    }
    let t = triangle_of(px.id);
    let b = pixel_barycentrics(t, px.xy).yz;
    let v0 = indices[3u * t];
    let v1 = indices[3u * t + 1u];
    let v2 = indices[3u * t + 2u];
    let d0 = vertex_light[2u * v0].xyz;
    let s0 = vertex_light[2u * v0 + 1u].xyz;
    var i: Intensities;
    i.diffuse = d0 + (vertex_light[2u * v1].xyz - d0) * b.x + (vertex_light[2u * v2].xyz - d0) * b.y;
    i.specular = s0 + (vertex_light[2u * v1 + 1u].xyz - s0) * b.x + (vertex_light[2u * v2 + 1u].xyz - s0) * b.y;
    let s = surface_at(t, b);
    let lit = vec3<f32>(shade.ka) + shade.kd * i.diffuse;
    let c = clamp(s.albedo * lit + i.specular * (shade.ks * s.spec), vec3<f32>(0.0), vec3<f32>(1.0));
    put(px.index, c, i, px.id);
}
