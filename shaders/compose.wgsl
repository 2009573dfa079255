// The viewport's picture from a shaded frame, on the GPU: the views of the app's
// `render_worker::compose` (image, error heatmap, split Phong | mode, regions tinted,
// before | after, the edit's signed displacement) written as sRGB bytes into a texture
// the UI samples. A frame drawn in strips writes each strip's rows in place.

const NO_TRIANGLE: u32 = 0xffffffffu;
const VIEW_IMAGE: u32 = 0u;
const VIEW_HEATMAP: u32 = 1u;
const VIEW_SPLIT: u32 = 2u;
const VIEW_REGIONS: u32 = 3u;
const VIEW_BEFORE_AFTER: u32 = 4u;
const VIEW_DISPLACEMENT: u32 = 5u;

struct Compose {
    // The strip's transform (displacement: where a pixel lies in its triangle).
    clip_from_model: mat4x4<f32>,
    width: u32,
    height: u32,
    view: u32,
    // Split views: columns left of this show `left_colour`.
    split_x: u32,
    // Regions view: bit r set where region r stays untinted.
    hidden: u32,
    // The frame row of the strip's first row, and the strip's rows inside the frame.
    y0: u32,
    rows: u32,
    // Displacement view: the colour scale's ends, ± this many mm.
    scale_mm: f32,
    // Region colours (the core's `Region::colour`), rgb per region.
    region_colour: array<vec4<u32>, 8>,
}

@group(0) @binding(0) var<uniform> compose: Compose;
@group(0) @binding(1) var<storage, read> test_colour: array<vec4<f32>>;
// Split: the reference Phong; before | after: the face before the edit; displacement:
// the grey base it is tinted over.
@group(0) @binding(2) var<storage, read> left_colour: array<vec4<f32>>;
// The heatmap, RGBA8 per pixel (`metrics.wgsl`).
@group(0) @binding(3) var<storage, read> heat: array<u32>;
@group(0) @binding(4) var g_id: texture_2d<u32>;
@group(0) @binding(5) var picture: texture_storage_2d<rgba8unorm, write>;
@group(0) @binding(6) var<storage, read> positions: array<f32>;
@group(0) @binding(7) var<storage, read> indices: array<u32>;
// Each vertex's signed displacement, mm (displacement view).
@group(0) @binding(8) var<storage, read> signed_mm: array<f32>;
// The diverging map at 256 evenly spaced positions, 0–255 per channel.
@group(0) @binding(9) var<storage, read> diverging: array<vec4<f32>, 256>;

// The core's sRGB code table (`visage_mesh::color::Srgb8Table`): 256 words, the linear
// value where each code begins (as bits), then per bucket of values (bits >> 16) its
// first value's code, four codes a word.
@group(0) @binding(10) var<storage, read> srgb_codes: array<u32>;

// The core's `Srgb8Table::code`: linear light to its 8-bit sRGB code, exactly as the
// core encodes (`Frame::to_srgb8`), by the bucket's code and at most one step past it.
fn srgb8(v: f32) -> u32 {
    // NaN fails the test, as values at or below 0.
    if !(v > 0.0) {
        return 0u;
    }
    if v >= 1.0 {
        return 255u;
    }
    let bucket = bitcast<u32>(v) >> 16u;
    let code = (srgb_codes[256u + bucket / 4u] >> (8u * (bucket % 4u))) & 0xffu;
    // No bucket spans more than one step (the core's test checks it).
    return code + select(0u, 1u, v >= bitcast<f32>(srgb_codes[code]));
}

fn codes(c: vec4<f32>) -> vec3<u32> {
    return vec3<u32>(srgb8(c.x), srgb8(c.y), srgb8(c.z));
}

// The vertex's position in the strip's clip space.
fn clip_of(v: u32) -> vec4<f32> {
    return compose.clip_from_model * vec4<f32>(positions[3u * v], positions[3u * v + 1u], positions[3u * v + 2u], 1.0);
}

// The core's `displacement_heatmap` pixel: the grey base tinted by the signed
// displacement at the pixel, red outward, blue inward.
fn displacement(at: vec2<u32>, p: u32, id: u32) -> vec3<u32> {
    let base = codes(left_colour[p]);
    if id == NO_TRIANGLE {
        return base;
    }
    let t = id & 0x01ffffffu;
    let v = vec3<u32>(indices[3u * t], indices[3u * t + 1u], indices[3u * t + 2u]);
    let size = vec2<f32>(f32(compose.width), f32(compose.height));
    let b = perspective_barycentrics(clip_of(v.x), clip_of(v.y), clip_of(v.z), vec2<f32>(at) + 0.5, size);
    if b.w == 0.0 {
        return base;
    }
    let d = b.x * signed_mm[v.x] + b.y * signed_mm[v.y] + b.z * signed_mm[v.z];
    let f = clamp(0.5 - 0.5 * d / compose.scale_mm, 0.0, 1.0) * 255.0;
    let k = min(u32(f), 254u);
    let c = vec3<u32>(round(clamp(mix(diverging[k], diverging[k + 1u], f - f32(k)).xyz, vec3<f32>(0.0), vec3<f32>(255.0))));
    return min((base * (40u + c)) / 295u, vec3<u32>(255u));
}

@compute @workgroup_size(32, 8)
fn compose_view(@builtin(global_invocation_id) at: vec3<u32>) {
    if at.x >= compose.width || at.y >= compose.rows {
        return;
    }
    let p = at.y * compose.width + at.x;
    let id = textureLoad(g_id, vec2<i32>(at.xy), 0).x;
    var rgb: vec3<u32>;
    switch compose.view {
        case VIEW_HEATMAP: {
            let packed = heat[p];
            rgb = vec3<u32>(packed & 0xffu, (packed >> 8u) & 0xffu, (packed >> 16u) & 0xffu);
        }
        case VIEW_SPLIT, VIEW_BEFORE_AFTER: {
            rgb = codes(select(test_colour[p], left_colour[p], at.x < compose.split_x));
        }
        case VIEW_REGIONS: {
            rgb = codes(test_colour[p]);
            let region = (id >> 25u) & 7u;
            if id != NO_TRIANGLE && (compose.hidden & (1u << region)) == 0u {
                rgb = min((rgb * (60u + compose.region_colour[region].xyz)) / 255u, vec3<u32>(255u));
            }
        }
        case VIEW_DISPLACEMENT: {
            rgb = displacement(at.xy, p, id);
        }
        default: {
            rgb = codes(test_colour[p]);
        }
    }
    textureStore(picture, vec2<i32>(i32(at.x), i32(compose.y0 + at.y)), vec4<f32>(vec3<f32>(rgb) / 255.0, 1.0));
}
