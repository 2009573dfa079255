// Perspective-correct barycentrics of a pixel position in a triangle, from the
// triangle's clip-space corners: for passes that know a pixel's triangle (its id) but
// not where in it the pixel lies. Prepended to `shade_poly.wgsl` and `compose.wgsl`.

fn cross2(a: vec2<f32>, b: vec2<f32>) -> f32 {
    return a.x * b.y - a.y * b.x;
}

// The barycentrics of `p` (in pixels, row 0 at the top, of a `size` frame) in the
// triangle with clip-space corners `c0`, `c1`, `c2`, in `xyz`; `w` is 1, or 0 where the
// triangle has no screen set-up (a corner behind the eye, or no area).
fn perspective_barycentrics(c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>, p: vec2<f32>, size: vec2<f32>) -> vec4<f32> {
    if c0.w <= 0.0 || c1.w <= 0.0 || c2.w <= 0.0 {
        return vec4<f32>(0.0);
    }
    let inv_w = vec3<f32>(1.0 / c0.w, 1.0 / c1.w, 1.0 / c2.w);
    let s0 = vec2<f32>(c0.x * inv_w.x * 0.5 + 0.5, 0.5 - c0.y * inv_w.x * 0.5) * size;
    let s1 = vec2<f32>(c1.x * inv_w.y * 0.5 + 0.5, 0.5 - c1.y * inv_w.y * 0.5) * size;
    let s2 = vec2<f32>(c2.x * inv_w.z * 0.5 + 0.5, 0.5 - c2.y * inv_w.z * 0.5) * size;
    let e1 = s1 - s0;
    let e2 = s2 - s0;
    let area = cross2(e1, e2);
    if area == 0.0 {
        return vec4<f32>(0.0);
    }
    let d = p - s0;
    let l1 = cross2(d, e2) / area;
    let l2 = cross2(e1, d) / area;
    let q = vec3<f32>((1.0 - l1 - l2) * inv_w.x, l1 * inv_w.y, l2 * inv_w.z);
    return vec4<f32>(q / (q.x + q.y + q.z), 1.0);
}
