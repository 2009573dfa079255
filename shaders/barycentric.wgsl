// Perspective-correct barycentrics of a pixel position in a triangle, from the
// triangle's clip-space corners: how the passes that know a pixel's triangle (its id in
// the visibility buffer) find where in it the pixel lies. Homogeneous 2D interpolation
// (Olano and Greer): the corners' (x, y, w) columns solved against the pixel's (x, y, 1)
// in NDC, so no corner's w is divided by and a triangle crossing the eye plane rebuilds
// as the rasteriser drew it. Prepended to `setup.wgsl` (which solves each triangle once
// a frame), the shading shaders and `compose.wgsl`.

// The rows of the solve for the triangle with clip-space corners `c0`, `c1`, `c2`: a
// pixel's (x, y, 1) in NDC dotted with each gives its barycentrics times one factor.
fn barycentric_rows(c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>) -> array<vec3<f32>, 3> {
    let a = vec3<f32>(c0.x, c0.y, c0.w);
    let b = vec3<f32>(c1.x, c1.y, c1.w);
    let c = vec3<f32>(c2.x, c2.y, c2.w);
    return array<vec3<f32>, 3>(cross(b, c), cross(c, a), cross(a, b));
}

// The barycentrics of `p` (in pixels, row 0 at the top, of a `size` frame) from a
// triangle's rows, in `xyz`; `w` is 1, or 0 where the triangle is seen edge-on.
fn barycentrics_from_rows(r0: vec3<f32>, r1: vec3<f32>, r2: vec3<f32>, p: vec2<f32>, size: vec2<f32>) -> vec4<f32> {
    let q = vec3<f32>(2.0 * p.x / size.x - 1.0, 1.0 - 2.0 * p.y / size.y, 1.0);
    let l = vec3<f32>(dot(r0, q), dot(r1, q), dot(r2, q));
    let sum = l.x + l.y + l.z;
    if sum == 0.0 {
        return vec4<f32>(0.0);
    }
    return vec4<f32>(l / sum, 1.0);
}

// The barycentrics of `p` in the triangle with clip-space corners `c0`, `c1`, `c2`.
fn perspective_barycentrics(c0: vec4<f32>, c1: vec4<f32>, c2: vec4<f32>, p: vec2<f32>, size: vec2<f32>) -> vec4<f32> {
    let r = barycentric_rows(c0, c1, c2);
    return barycentrics_from_rows(r[0], r[1], r[2], p, size);
}
