// The G-buffer pass: every mesh triangle, its corners pulled from storage buffers by
// `vertex_index` (so an edit rewrites only the changed vertices), rasterised with the
// core's matrices (`clip_from_model`, clip z zero to one) into
//   normal: the interpolated, unnormalised world normal (perspective-correct), w = 1;
//   bary:   the perspective-correct barycentrics b1, b2 of the pixel centre (texture
//           coordinates and Gouraud's intensities are blended from them, as the core
//           blends its own);
//   id:     triangle | region << 25 | front << 28, or 0xffffffff where nothing is;
// and depth. Triangles are drawn in mesh order with a strict depth test, so on equal
// depth the first one stays, as in the core.

struct Frame {
    clip_from_model: mat4x4<f32>,
    // The inverse transpose of world_from_model's 3×3 part.
    normal_from_model: mat3x3<f32>,
    cull_backfaces: u32,
}

@group(0) @binding(0) var<uniform> frame: Frame;
// x, y, z per vertex.
@group(0) @binding(1) var<storage, read> positions: array<f32>;
@group(0) @binding(2) var<storage, read> normals: array<f32>;
// Three per triangle.
@group(0) @binding(3) var<storage, read> indices: array<u32>;
// Region label per vertex.
@group(0) @binding(4) var<storage, read> labels: array<u32>;

struct Corner {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) bary: vec2<f32>,
    @location(2) @interpolate(flat) id: u32,
}

struct Texels {
    @location(0) normal: vec4<f32>,
    @location(1) bary: vec2<f32>,
    @location(2) id: u32,
}

fn position_of(v: u32) -> vec3<f32> {
    return vec3<f32>(positions[3u * v], positions[3u * v + 1u], positions[3u * v + 2u]);
}

fn normal_of(v: u32) -> vec3<f32> {
    return vec3<f32>(normals[3u * v], normals[3u * v + 1u], normals[3u * v + 2u]);
}

// As glam's `normalize_or_zero`: the vector times its reciprocal length, or zero.
fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let rcp = 1.0 / sqrt(dot(v, v));
    if rcp > 0.0 && rcp < 3.4e38 {
        return v * rcp;
    }
    return vec3<f32>(0.0);
}

@vertex
fn vs_main(@builtin(vertex_index) corner: u32) -> Corner {
    let t = corner / 3u;
    let v = indices[corner];
    var out: Corner;
    out.clip = frame.clip_from_model * vec4<f32>(position_of(v), 1.0);
    out.normal = normalize_or_zero(frame.normal_from_model * normal_of(v));
    let k = corner % 3u;
    out.bary = vec2<f32>(f32(k == 1u), f32(k == 2u));
    // The triangle's region: the majority label of its corners, the first corner's when
    // all three differ (the core's `triangle_region`).
    let a = labels[indices[3u * t]];
    let b = labels[indices[3u * t + 1u]];
    let c = labels[indices[3u * t + 2u]];
    let region = select(a, b, b == c);
    out.id = t | ((region & 7u) << 25u);
    return out;
}

@fragment
fn fs_main(in: Corner, @builtin(front_facing) front: bool) -> Texels {
    if frame.cull_backfaces != 0u && !front {
        discard;
    }
    var out: Texels;
    out.normal = vec4<f32>(in.normal, 1.0);
    out.bary = in.bary;
    out.id = in.id | (u32(front) << 28u);
    return out;
}
