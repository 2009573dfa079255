// The G-buffer pass, a visibility buffer: every mesh triangle, its corners pulled from
// storage buffers by `vertex_index` (so an edit rewrites only the changed vertices),
// rasterised with the core's matrices (`clip_from_model`, clip z zero to one) into
//   x: the id, triangle | region << 25 | front << 28, or 0xffffffff where nothing is;
//   y: the depth's bits, as the depth test kept it (what surface runs read: GLSL cannot
//      load a depth texture);
// beside the depth attachment: 12 bytes a pixel. The shading passes rebuild a pixel's
// barycentrics and normal from its triangle (`common.wgsl`). Triangles are drawn in mesh order with a
// strict depth test, so on equal depth the first one stays, as in the core; culling
// back faces is the pipeline's (`cull_mode`), not a discard.

struct Frame {
    clip_from_model: mat4x4<f32>,
}

@group(0) @binding(0) var<uniform> frame: Frame;
// x, y, z per vertex.
@group(0) @binding(1) var<storage, read> positions: array<f32>;
// Three per triangle.
@group(0) @binding(2) var<storage, read> indices: array<u32>;
// Region label per vertex.
@group(0) @binding(3) var<storage, read> labels: array<u32>;

struct Corner {
    @builtin(position) clip: vec4<f32>,
    @location(0) @interpolate(flat) id: u32,
}

fn position_of(v: u32) -> vec3<f32> {
    return vec3<f32>(positions[3u * v], positions[3u * v + 1u], positions[3u * v + 2u]);
}

@vertex
fn vs_main(@builtin(vertex_index) corner: u32) -> Corner {
    let t = corner / 3u;
    let v = indices[corner];
    var out: Corner;
    out.clip = frame.clip_from_model * vec4<f32>(position_of(v), 1.0);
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
fn fs_main(in: Corner, @builtin(front_facing) front: bool) -> @location(0) vec2<u32> {
    return vec2<u32>(in.id | (u32(front) << 28u), bitcast<u32>(in.clip.z));
}
