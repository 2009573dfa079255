// What every shading pass shares: the frame-constant terms, the visibility buffer and
// the mesh it indexes (a pixel's barycentrics and normal rebuilt from its triangle), the surface
// (albedo and specular maps, sampled as the core's `Texture::sample` does), the exact
// Blinn-Phong and reflection lobes with the core's power functions (`fastmath`), and
// the colour combine. Prepended to each shading shader.

const NO_TRIANGLE: u32 = 0xffffffffu;
const MAX_LIGHTS: u32 = 4u;
const LOBE_BLINN: u32 = 0u;
const LOBE_REFLECT: u32 = 1u;

struct Light {
    // Unit vector toward the light; w = L·V.
    dir: vec4<f32>,
    // Blinn half vector.
    half_vec: vec4<f32>,
    // Linear RGB intensity.
    color: vec4<f32>,
}

struct Shade {
    lights: array<Light, 4>,
    // Unit vector toward the viewer.
    view: vec4<f32>,
    background: vec4<f32>,
    // The material's albedo (times each material's factor where maps are in use).
    albedo: vec4<f32>,
    ka: f32,
    kd: f32,
    ks: f32,
    shininess: f32,
    light_count: u32,
    lobe: u32,
    // 1 where the shininess is a whole number up to 255 (powers by squaring).
    int_power: u32,
    use_maps: u32,
    width: u32,
    height: u32,
    record: u32,
    has_uvs: u32,
    // 1 where the mesh has vertex colours (`vertex_colours`).
    has_colours: u32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

struct Material {
    // The albedo factor (rgb).
    factor: vec4<f32>,
    // First texel, width, height, and 1 where the map exists.
    albedo_map: vec4<u32>,
    specular_map: vec4<u32>,
}

@group(0) @binding(0) var<uniform> shade: Shade;
// The frame's set-up (`setup.wgsl`): per triangle three barycentric rows and its
// corners' unit world normals, a unit world normal per vertex.
@group(0) @binding(1) var<storage, read> triangle_rows: array<vec4<f32>>;
@group(0) @binding(2) var<storage, read> vertex_normals: array<vec4<f32>>;
@group(0) @binding(3) var g_id: texture_2d<u32>;
@group(0) @binding(4) var<storage, read> materials: array<Material>;
@group(0) @binding(5) var<storage, read> triangle_material: array<u32>;
// sRGB texels of every map, r | g << 8 | b << 16.
@group(0) @binding(6) var<storage, read> texels: array<u32>;
// sRGB code to linear value.
@group(0) @binding(7) var<storage, read> srgb_to_linear: array<f32, 256>;
// Linear RGB colour per pixel, row-major, row 0 at the top; w is the pixel's triangle
// (`pixel_word`), so a frame's read-back needs no copy of the visibility buffer.
@group(0) @binding(8) var<storage, read_write> colour: array<vec4<f32>>;
// Mean diffuse and specular intensity per pixel, where `shade.record` is set.
@group(0) @binding(9) var<storage, read_write> intensity: array<vec2<f32>>;
// Texture coordinates, three per triangle, where `shade.has_uvs` is set.
@group(0) @binding(10) var<storage, read> corner_uvs: array<vec2<f32>>;
// Three per triangle.
@group(0) @binding(11) var<storage, read> indices: array<u32>;
// Linear RGB per vertex (three floats each), where `shade.has_colours` is set.
@group(0) @binding(12) var<storage, read> vertex_colours: array<f32>;

fn triangle_of(id: u32) -> u32 {
    return id & 0x01ffffffu;
}

// --- The core's power functions (`shading::fastmath`) ---

fn fast_log2(x: f32) -> f32 {
    let bits = bitcast<u32>(x);
    let exponent = i32((bits >> 23u) & 0xffu) - 127;
    let mantissa = bitcast<f32>((bits & 0x007fffffu) | 0x3f800000u);
    let big = mantissa > 1.4142135;
    let m = select(mantissa, mantissa * 0.5, big);
    let e = exponent + select(0, 1, big);
    let t = m - 1.0;
    var p = 0.16337394;
    p = fma(p, t, -0.27025317);
    p = fma(p, t, 0.2984942);
    p = fma(p, t, -0.3592715);
    p = fma(p, t, 0.48039292);
    p = fma(p, t, -0.72136813);
    p = fma(p, t, 1.4427011);
    return fma(p, t, f32(e));
}

fn fast_exp2(y: f32) -> f32 {
    let clamped = max(y, -64.0);
    let magic = 12582912.0;
    let shifted = clamped + magic;
    let whole = shifted - magic;
    let whole_int = i32(bitcast<u32>(shifted) - bitcast<u32>(magic));
    let f = clamped - whole;
    var p = 0.0013390863;
    p = fma(p, f, 0.009676032);
    p = fma(p, f, 0.05550357);
    p = fma(p, f, 0.24022107);
    p = fma(p, f, 0.6931472);
    p = fma(p, f, 1.0000001);
    let scale = bitcast<f32>(u32(whole_int + 127) << 23u);
    return select(p * scale, 0.0, y < -64.0);
}

// x^n for x in [0, 1] with the material's shininess n.
fn power(x: f32) -> f32 {
    return power_of(x, shade.shininess, shade.int_power != 0u);
}

// x^n for x in [0, 1]: by squaring for whole exponents up to 255 (`whole`), else
// through exp2 and log2 (the core's `fastmath::Power`).
fn power_of(x: f32, n: f32, whole: bool) -> f32 {
    if whole {
        let bits = u32(n);
        var base = max(x, 0.0);
        var result = 1.0;
        for (var bit = 0u; bit < 8u; bit++) {
            if (bits & (1u << bit)) != 0u {
                result *= base;
            }
            base *= base;
        }
        return result;
    }
    let safe = max(x, 1.17549435e-38);
    let r = fast_exp2(n * fast_log2(safe));
    return select(0.0, min(r, 1.0), x > 0.0);
}

// --- Exact shading ---

struct Intensities {
    diffuse: vec3<f32>,
    specular: vec3<f32>,
}

// Diffuse and specular intensities, every light summed, of the unnormalised normal `n`,
// with the arithmetic of the core's exact kernel.
fn exact(n: vec3<f32>, lobe: u32) -> Intensities {
    return exact_lights(n, lobe, 0u, shade.light_count);
}

// `exact` over lights `first .. end` only (the per-light polynomials' nodes).
fn exact_lights(n: vec3<f32>, lobe: u32, first: u32, end: u32) -> Intensities {
    let inv = 1.0 / sqrt(fma(n.x, n.x, fma(n.y, n.y, n.z * n.z)));
    let u = n * inv;
    let view = shade.view.xyz;
    let ndv = fma(u.x, view.x, fma(u.y, view.y, u.z * view.z));
    var out: Intensities;
    out.diffuse = vec3<f32>(0.0);
    out.specular = vec3<f32>(0.0);
    for (var i = first; i < end; i++) {
        let light = shade.lights[i];
        let l = light.dir.xyz;
        let ndl = fma(u.x, l.x, fma(u.y, l.y, u.z * l.z));
        var lobe_cos: f32;
        if lobe == LOBE_REFLECT {
            lobe_cos = fma(2.0 * ndl, ndv, -light.dir.w);
        } else {
            let h = light.half_vec.xyz;
            lobe_cos = fma(u.x, h.x, fma(u.y, h.y, u.z * h.z));
        }
        let spec_i = select(0.0, power(lobe_cos), ndl > 0.0);
        let diff_i = max(ndl, 0.0);
        out.diffuse = fma(vec3<f32>(diff_i), light.color.xyz, out.diffuse);
        out.specular = fma(vec3<f32>(spec_i), light.color.xyz, out.specular);
    }
    return out;
}

// --- The surface ---

// Bilinear sample of the map `map` at `uv`, wrapping, texel centres at +0.5, in linear
// light (the core's `Texture::sample`).
fn sample_map(map: vec4<u32>, uv: vec2<f32>) -> vec3<f32> {
    let w = i32(map.y);
    let h = i32(map.z);
    if w == 0 || h == 0 || any(uv != uv) || any(abs(uv) > vec2<f32>(3.4e38)) {
        return vec3<f32>(1.0);
    }
    let x = uv.x * f32(map.y) - 0.5;
    let y = uv.y * f32(map.z) - 0.5;
    let fx = i32(floor(x));
    let fy = i32(floor(y));
    let tx = x - f32(fx);
    let ty = y - f32(fy);
    let x0 = ((fx % w) + w) % w;
    let y0 = ((fy % h) + h) % h;
    let x1 = select(x0 + 1, 0, x0 + 1 == w);
    let y1 = select(y0 + 1, 0, y0 + 1 == h);
    let c00 = texel(map, x0, y0);
    let c10 = texel(map, x1, y0);
    let c01 = texel(map, x0, y1);
    let c11 = texel(map, x1, y1);
    let top = mix(c00, c10, tx);
    let bottom = mix(c01, c11, tx);
    return mix(top, bottom, ty);
}

fn texel(map: vec4<u32>, x: i32, y: i32) -> vec3<f32> {
    let packed = texels[map.x + u32(y) * map.y + u32(x)];
    return vec3<f32>(
        srgb_to_linear[packed & 0xffu],
        srgb_to_linear[(packed >> 8u) & 0xffu],
        srgb_to_linear[(packed >> 16u) & 0xffu],
    );
}

fn vertex_colour(v: u32) -> vec3<f32> {
    return vec3<f32>(vertex_colours[3u * v], vertex_colours[3u * v + 1u], vertex_colours[3u * v + 2u]);
}

struct Surface {
    albedo: vec3<f32>,
    spec: f32,
}

// The albedo and specular scale at a pixel showing triangle `t` with barycentrics
// `b` (b1, b2): maps are sampled at the texture coordinate blended as the core does.
fn surface_at(t: u32, b: vec2<f32>) -> Surface {
    var s: Surface;
    s.albedo = shade.albedo.xyz;
    s.spec = 1.0;
    if shade.use_maps == 0u {
        return s;
    }
    let m = materials[triangle_material[t]];
    s.albedo = shade.albedo.xyz * m.factor.xyz;
    if (m.albedo_map.w | m.specular_map.w | shade.has_colours) == 0u {
        return s;
    }
    let b0 = 1.0 - b.x - b.y;
    var uv = vec2<f32>(0.0);
    if shade.has_uvs != 0u {
        uv = corner_uvs[3u * t] * b0 + corner_uvs[3u * t + 1u] * b.x + corner_uvs[3u * t + 2u] * b.y;
    }
    var base = m.factor.xyz;
    if m.albedo_map.w != 0u {
        base = sample_map(m.albedo_map, uv) * m.factor.xyz;
        s.albedo = base;
    }
    if shade.has_colours != 0u {
        s.albedo = base * (vertex_colour(indices[3u * t]) * b0 + vertex_colour(indices[3u * t + 1u]) * b.x
            + vertex_colour(indices[3u * t + 2u]) * b.y);
    }
    if m.specular_map.w != 0u {
        s.spec = sample_map(m.specular_map, uv).x;
    }
    return s;
}

// `albedo·(ka + kd·Id) + ks·spec·Is`, clamped to [0, 1] (the core's `ColourSink`).
fn combine(s: Surface, i: Intensities) -> vec3<f32> {
    let ks_i = shade.ks * s.spec;
    return clamp(
        fma(s.albedo, fma(vec3<f32>(shade.kd), i.diffuse, vec3<f32>(shade.ka)), ks_i * i.specular),
        vec3<f32>(0.0),
        vec3<f32>(1.0),
    );
}

// The mean over the channels of the diffuse and specular intensities, as a frame
// records them.
fn mean_intensities(i: Intensities) -> vec2<f32> {
    return vec2<f32>(
        (i.diffuse.x + i.diffuse.y + i.diffuse.z) * (1.0 / 3.0),
        (i.specular.x + i.specular.y + i.specular.z) * (1.0 / 3.0),
    );
}

// A pixel's colour word: its colour and, in w, its triangle as a float (exact below
// 2^24 triangles; the renderer copies the visibility buffer for larger meshes), −1
// where the pixel shows none.
fn pixel_word(c: vec3<f32>, id: u32) -> vec4<f32> {
    return vec4<f32>(c, select(f32(triangle_of(id)), -1.0, id == NO_TRIANGLE));
}

// Writes pixel `p`'s colour (it shows visibility id `id`) and, where recorded, its
// mean intensities.
fn put(p: u32, c: vec3<f32>, i: Intensities, id: u32) {
    colour[p] = pixel_word(c, id);
    if shade.record != 0u {
        intensity[p] = mean_intensities(i);
    }
}

// A pixel of the frame and what the G-buffer shows there.
struct Pixel {
    index: u32,
    xy: vec2<i32>,
    id: u32,
}

// The pixel of invocation `at`. Where it shows no triangle, its background is written
// and `id` is NO_TRIANGLE, as it is for invocations past the frame: callers shade the
// pixel only when `id` names a triangle.
fn covered_pixel(at: vec3<u32>) -> Pixel {
    var px: Pixel;
    px.id = NO_TRIANGLE;
    if at.x >= shade.width || at.y >= shade.height {
        return px;
    }
    px.index = at.y * shade.width + at.x;
    px.xy = vec2<i32>(at.xy);
    px.id = textureLoad(g_id, px.xy, 0).x;
    if px.id == NO_TRIANGLE {
        put_background(px.index);
    }
    return px;
}

fn put_background(p: u32) {
    colour[p] = pixel_word(shade.background.xyz, NO_TRIANGLE);
    if shade.record != 0u {
        intensity[p] = vec2<f32>(0.0);
    }
}

// --- The surface under a pixel, rebuilt from its triangle ---

// Vertex `v`'s world normal, unit length (zero where it has none), as the core's.
fn world_normal(v: u32) -> vec3<f32> {
    return vertex_normals[v].xyz;
}

// The barycentrics (xyz) of position `p` (pixels of the targets) in triangle `t`; w is
// 0 where the triangle is edge-on.
fn barycentrics_at(t: u32, p: vec2<f32>) -> vec4<f32> {
    let size = vec2<f32>(f32(shade.width), f32(shade.height));
    return barycentrics_from_rows(triangle_rows[6u * t].xyz, triangle_rows[6u * t + 1u].xyz, triangle_rows[6u * t + 2u].xyz, p, size);
}

// The barycentrics of the centre of pixel `xy` in its triangle `t` (the first corner's
// where the triangle is edge-on).
fn pixel_barycentrics(t: u32, xy: vec2<i32>) -> vec3<f32> {
    let b = barycentrics_at(t, vec2<f32>(xy) + 0.5);
    return select(vec3<f32>(1.0, 0.0, 0.0), b.xyz, b.w != 0.0);
}

// The interpolated, unnormalised world normal at barycentrics `b` of triangle `t`.
fn normal_in(t: u32, b: vec3<f32>) -> vec3<f32> {
    return triangle_rows[6u * t + 3u].xyz * b.x + triangle_rows[6u * t + 4u].xyz * b.y
        + triangle_rows[6u * t + 5u].xyz * b.z;
}

