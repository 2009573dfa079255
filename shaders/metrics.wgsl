// Error metrics and the error heatmap on the GPU: a frame (`test`) against the exact
// Phong frame of the same G-buffer (`reference`), as the core's `metrics` and
// `heatmap` measure them, read back as a few numbers.
//
// `reduce_rows` (one invocation per row) sums each region's quantities along its row
// with compensated f32 sums; `reduce_frame` (one invocation per region and quantity)
// sums the rows in order; `paint_heatmap` (one per pixel) colours each pixel's largest
// channel error on the inferno map, scaled to the frame's largest error or a fixed top.
// Every order of summation is fixed, so the numbers repeat exactly.

const NO_TRIANGLE: u32 = 0xffffffffu;
const REGIONS: u32 = 8u;
// Per region: pixels (u32), colour error and energy, diffuse error and energy,
// specular error and energy, the largest channel error, pixels over one LSB (u32).
const QUANTITIES: u32 = 9u;
const PIXELS: u32 = 0u;
const MAX_ERR: u32 = 7u;
const OVER: u32 = 8u;

struct Params {
    width: u32,
    height: u32,
    // The heatmap's fixed top in LSB, or negative for the frame's largest error.
    max_lsb: f32,
    log_scale: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> test_colour: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> reference_colour: array<vec4<f32>>;
@group(0) @binding(3) var<storage, read> test_intensity: array<vec2<f32>>;
@group(0) @binding(4) var<storage, read> reference_intensity: array<vec2<f32>>;
@group(0) @binding(5) var g_id: texture_2d<u32>;
// Per row, per region, per quantity (f32 bits, or u32 for counts).
@group(0) @binding(6) var<storage, read_write> rows: array<u32>;
// Per region, per quantity: the frame's sums.
@group(0) @binding(7) var<storage, read_write> totals: array<u32>;
// The heatmap, RGBA8 per pixel.
@group(0) @binding(8) var<storage, read_write> heat: array<u32>;
// The inferno map at 256 evenly spaced positions.
@group(0) @binding(9) var<storage, read> colour_map: array<vec4<f32>, 256>;

fn is_count(q: u32) -> bool {
    return q == PIXELS || q == OVER;
}

fn is_max(q: u32) -> bool {
    return q == MAX_ERR;
}

// The largest channel difference of pixel `p`.
fn channel_error(p: u32) -> f32 {
    let d = abs(test_colour[p].xyz - reference_colour[p].xyz);
    return max(d.x, max(d.y, d.z));
}

@compute @workgroup_size(64)
fn reduce_rows(@builtin(global_invocation_id) at: vec3<u32>) {
    let y = at.x;
    if y >= params.height {
        return;
    }
    var sum: array<f32, 72>;
    var carry: array<f32, 72>;
    var count: array<u32, 72>;
    for (var x = 0u; x < params.width; x++) {
        let id = textureLoad(g_id, vec2<i32>(i32(x), i32(y)), 0).x;
        if id == NO_TRIANGLE {
            continue;
        }
        let p = y * params.width + x;
        let base = ((id >> 25u) & 7u) * QUANTITIES;
        let t = test_colour[p].xyz;
        let r = reference_colour[p].xyz;
        let e = t - r;
        let ti = test_intensity[p];
        let ri = reference_intensity[p];
        let de = ti - ri;
        var add: array<f32, 6>;
        add[0] = dot(e, e);
        add[1] = dot(r, r);
        add[2] = de.x * de.x;
        add[3] = ri.x * ri.x;
        add[4] = de.y * de.y;
        add[5] = ri.y * ri.y;
        for (var k = 0u; k < 6u; k++) {
            // Kahan's compensated sum.
            let i = base + 1u + k;
            let v = add[k] - carry[i];
            let next = sum[i] + v;
            carry[i] = (next - sum[i]) - v;
            sum[i] = next;
        }
        let worst = channel_error(p);
        sum[base + MAX_ERR] = max(sum[base + MAX_ERR], worst);
        count[base + PIXELS] += 1u;
        count[base + OVER] += u32(worst * 255.0 > 1.0);
    }
    let out = y * REGIONS * QUANTITIES;
    for (var i = 0u; i < REGIONS * QUANTITIES; i++) {
        rows[out + i] = select(bitcast<u32>(sum[i]), count[i], is_count(i % QUANTITIES));
    }
}

@compute @workgroup_size(72)
fn reduce_frame(@builtin(local_invocation_index) i: u32) {
    let q = i % QUANTITIES;
    var sum = 0.0;
    var carry = 0.0;
    var count = 0u;
    for (var y = 0u; y < params.height; y++) {
        let word = rows[y * REGIONS * QUANTITIES + i];
        if is_count(q) {
            count += word;
        } else if is_max(q) {
            sum = max(sum, bitcast<f32>(word));
        } else {
            let v = bitcast<f32>(word) - carry;
            let next = sum + v;
            carry = (next - sum) - v;
            sum = next;
        }
    }
    totals[i] = select(bitcast<u32>(sum), count, is_count(q));
}

@compute @workgroup_size(32, 8)
fn paint_heatmap(@builtin(global_invocation_id) at: vec3<u32>) {
    if at.x >= params.width || at.y >= params.height {
        return;
    }
    let p = at.y * params.width + at.x;
    let id = textureLoad(g_id, vec2<i32>(at.xy), 0).x;
    if id == NO_TRIANGLE {
        // The core's heatmap background.
        heat[p] = 24u | (26u << 8u) | (30u << 16u) | (255u << 24u);
        return;
    }
    var top = params.max_lsb;
    if top < 0.0 {
        for (var r = 0u; r < REGIONS; r++) {
            top = max(top, bitcast<f32>(totals[r * QUANTITIES + MAX_ERR]) * 255.0);
        }
    }
    top = max(top, 1e-3);
    let e = clamp(channel_error(p) * 255.0, 0.0, top);
    var t = e / top;
    if params.log_scale != 0u {
        t = log(1.0 + e) / log(1.0 + top);
    }
    let f = clamp(t, 0.0, 1.0) * 255.0;
    let k = min(u32(f), 254u);
    let c = mix(colour_map[k], colour_map[k + 1u], f - f32(k));
    let rgb = vec3<u32>(round(clamp(c.xyz, vec3<f32>(0.0), vec3<f32>(255.0))));
    heat[p] = rgb.x | (rgb.y << 8u) | (rgb.z << 16u) | (255u << 24u);
}
