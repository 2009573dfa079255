// The viewport's picture from a shaded frame, on the GPU: the views of the app's
// `render_worker::compose` (image, error heatmap, split Phong | mode, regions tinted)
// written as sRGB bytes into a texture the UI samples.

const NO_TRIANGLE: u32 = 0xffffffffu;
const VIEW_IMAGE: u32 = 0u;
const VIEW_HEATMAP: u32 = 1u;
const VIEW_SPLIT: u32 = 2u;
const VIEW_REGIONS: u32 = 3u;

struct Compose {
    width: u32,
    height: u32,
    view: u32,
    // Split views: columns left of this show the reference.
    split_x: u32,
    // Regions view: bit r set where region r stays untinted.
    hidden: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
    // Region colours (the core's `Region::colour`), rgb per region.
    region_colour: array<vec4<u32>, 8>,
}

@group(0) @binding(0) var<uniform> compose: Compose;
@group(0) @binding(1) var<storage, read> test_colour: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> reference_colour: array<vec4<f32>>;
// The heatmap, RGBA8 per pixel (`metrics.wgsl`).
@group(0) @binding(3) var<storage, read> heat: array<u32>;
@group(0) @binding(4) var g_id: texture_2d<u32>;
@group(0) @binding(5) var picture: texture_storage_2d<rgba8unorm, write>;

// The core's `linear_to_srgb`, as an 8-bit code (`Frame::to_srgb8`).
fn srgb8(v: f32) -> u32 {
    var c = clamp(v, 0.0, 1.0);
    if v != v {
        c = 0.0;
    }
    var s: f32;
    if c <= 0.0031308 {
        s = c * 12.92;
    } else {
        s = 1.055 * pow(c, 1.0 / 2.4) - 0.055;
    }
    return u32(s * 255.0 + 0.5);
}

fn codes(c: vec4<f32>) -> vec3<u32> {
    return vec3<u32>(srgb8(c.x), srgb8(c.y), srgb8(c.z));
}

@compute @workgroup_size(8, 8)
fn compose_view(@builtin(global_invocation_id) at: vec3<u32>) {
    if at.x >= compose.width || at.y >= compose.height {
        return;
    }
    let p = at.y * compose.width + at.x;
    var rgb: vec3<u32>;
    switch compose.view {
        case VIEW_HEATMAP: {
            let packed = heat[p];
            rgb = vec3<u32>(packed & 0xffu, (packed >> 8u) & 0xffu, (packed >> 16u) & 0xffu);
        }
        case VIEW_SPLIT: {
            rgb = codes(select(test_colour[p], reference_colour[p], at.x < compose.split_x));
        }
        case VIEW_REGIONS: {
            rgb = codes(test_colour[p]);
            let id = textureLoad(g_id, vec2<i32>(at.xy), 0).x;
            let region = (id >> 25u) & 7u;
            if id != NO_TRIANGLE && (compose.hidden & (1u << region)) == 0u {
                rgb = min((rgb * (60u + compose.region_colour[region].xyz)) / 255u, vec3<u32>(255u));
            }
        }
        default: {
            rgb = codes(test_colour[p]);
        }
    }
    textureStore(picture, vec2<i32>(at.xy), vec4<f32>(vec3<f32>(rgb) / 255.0, 1.0));
}
