// The frame's set-up that the shading passes rebuild a pixel from (the visibility buffer
// holds only its triangle): per triangle the rows of its barycentric solve in the
// targets' clip space and its corners' unit world normals, per vertex its unit world
// normal (zero where it has none, as glam's `normalize_or_zero`). One invocation per
// triangle and per vertex.
// (`barycentric.wgsl` is prepended.)

struct Setup {
    // The targets' clip-from-model transform (a strip's, for frames drawn in strips).
    clip_from_model: mat4x4<f32>,
    // The inverse transpose of world_from_model's 3×3 part.
    normal_from_model: mat3x3<f32>,
    triangles: u32,
    vertices: u32,
}

@group(0) @binding(0) var<uniform> setup: Setup;
// x, y, z per vertex.
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> normals: array<f32>;
// Three per triangle.
@group(0) @binding(3) var<storage, read> indices: array<u32>;
// Six per triangle (w unused): the three rows, then the three corners' normals.
@group(0) @binding(4) var<storage, read_write> triangle_rows: array<vec4<f32>>;
@group(0) @binding(5) var<storage, read_write> vertex_normals: array<vec4<f32>>;

fn world_normal_of(v: u32) -> vec3<f32> {
    let m = setup.normal_from_model * vec3<f32>(normals[3u * v], normals[3u * v + 1u], normals[3u * v + 2u]);
    let rcp = 1.0 / sqrt(dot(m, m));
    if rcp > 0.0 && rcp < 3.4e38 {
        return m * rcp;
    }
    return vec3<f32>(0.0);
}

fn clip_of(v: u32) -> vec4<f32> {
    return setup.clip_from_model * vec4<f32>(positions[3u * v], positions[3u * v + 1u], positions[3u * v + 2u], 1.0);
}

@compute @workgroup_size(64)
fn setup_pass(
    @builtin(global_invocation_id) at: vec3<u32>,
    @builtin(num_workgroups) groups: vec3<u32>,
) {
    // Rows of workgroups past the dispatch limit of one dimension.
    let i = at.x + at.y * groups.x * 64u;
    if i < setup.triangles {
        let r = barycentric_rows(clip_of(indices[3u * i]), clip_of(indices[3u * i + 1u]), clip_of(indices[3u * i + 2u]));
        for (var k = 0u; k < 3u; k++) {
            triangle_rows[6u * i + k] = vec4<f32>(r[k], 0.0);
            triangle_rows[6u * i + 3u + k] = vec4<f32>(world_normal_of(indices[3u * i + k]), 0.0);
        }
    }
    if i < setup.vertices {
        vertex_normals[i] = vec4<f32>(world_normal_of(i), 0.0);
    }
}
