// The polynomial modes, `linear`, `quadratic`, `cubic`, `adaptive` and `adaptive-auto`:
// the core's interval layout and float evaluation on the GPU.
//
// `plan_rows` (one invocation per row) walks the row's ids as the core's planner does:
// runs (triangle spans, or surface runs across shared vertices and smooth depth,
// stopping at folds), runs of one pixel shaded exactly, the others cut into intervals
// of `poly.interval` pixels with the node set of the run's region (or, for a region of
// degree auto, by `adaptive-auto`'s error-bounded planner). `plan_rows_auto` plans as
// `adaptive-auto` does, the row's cost first. Both write each row's intervals to `plan`
// and the background of its uncovered pixels.
// `index_records` (one workgroup) numbers the frame's records in row order (an
// exclusive scan of the rows' counts) and sizes the interval pass's dispatch to them,
// for `dispatch_workgroups_indirect`: rows hold a few dozen records in `width` slots,
// and a dispatch over every slot ran mostly empty workgroups.
// `shade_intervals` (one invocation per interval) shades the interval's nodes exactly
// (node normals as the core's `nodes::node_normal`), fits the node set's polynomials per
// colour channel (per light with `per_light`) and evaluates them at every pixel by
// Horner's rule or by the core's eight-lane forward differences, then combines them
// with the pixel's surface. (`common.wgsl` is prepended.)

const SET_LINEAR: u32 = 0u;
const SET_QUADRATIC: u32 = 1u;
const SET_1: u32 = 2u;
const SET_2: u32 = 3u;
const SET_EQUI: u32 = 4u;
// A region of degree "auto" (`adaptive --degrees REGION=auto`): its runs are cut by
// `adaptive-auto`'s planner.
const SET_AUTO: u32 = 7u;
// Record flags beside the node set: the interval writes its end pixel (the run's last),
// and the record is a run of one pixel, shaded exactly.
const CLOSES_RUN: u32 = 8u;
const EXACT_RUN: u32 = 16u;
// Pixels per forward-difference step (the core's `interval::LANES`).
const LANES: u32 = 8u;

struct Poly {
    // Node set per region label 0–7.
    region_set: array<vec4<u32>, 2>,
    interval: u32,
    eval_fd: u32,
    surface_runs: u32,
    per_light: u32,
    // `adaptive-auto` (`plan_rows_auto`): the cubic node set, the longest interval, the
    // tolerance in LSB, the sum of the lights' brightest channels, the planner's costs
    // (the core's `PlanCosts`) and the exponent of the specular slope, n − 1.
    cubic_set: u32,
    max_interval: u32,
    tolerance_lsb: f32,
    light_sum: f32,
    exact_px: f32,
    poly_px: f32,
    node_cost: f32,
    interval_cost: f32,
    plan_px: f32,
    slope_power: f32,
    slope_power_whole: u32,
    exact_run_px: u32,
    // 1 where `shade_rows` also shades exact Phong into `reference_colour` (the
    // reference of a comparison).
    reference: u32,
    // 1 where `shade_rows` writes its records to `plan` (`plan_rows` always does:
    // `shade_intervals` reads them).
    keep_plan: u32,
}

@group(1) @binding(0) var<uniform> poly: Poly;
// Interval count per row (`height` words), then per row `width` records of two words:
// start | end << 16, and node set | flags; then `index_records`' words (`row_firsts`).
@group(1) @binding(1) var<storage, read_write> plan: array<u32>;
// Exact Phong's colour and intensities, where `poly.reference` is set.
@group(1) @binding(2) var<storage, read_write> reference_colour: array<vec4<f32>>;
@group(1) @binding(3) var<storage, read_write> reference_intensity: array<vec2<f32>>;

fn id_at(x: u32, y: u32) -> u32 {
    return textureLoad(g_id, vec2<i32>(i32(x), i32(y)), 0).x;
}

fn record_at(y: u32, i: u32) -> u32 {
    return shade.height + 2u * (y * shade.width + i);
}

// --- Runs (the core's `raster::row_runs`) ---

fn shares_vertex(a: u32, b: u32) -> bool {
    for (var i = 0u; i < 3u; i++) {
        let v = indices[3u * a + i];
        if v == indices[3u * b] || v == indices[3u * b + 1u] || v == indices[3u * b + 2u] {
            return true;
        }
    }
    return false;
}

fn depth_step(x: u32, y: u32) -> f32 {
    let z1 = bitcast<f32>(textureLoad(g_id, vec2<i32>(i32(x), i32(y)), 0).y);
    let z0 = bitcast<f32>(textureLoad(g_id, vec2<i32>(i32(x) - 1, i32(y)), 0).y);
    return abs(z1 - z0);
}

// True where the depth steps from pixel x − 1 to x by far more than on either side.
fn depth_jump(x: u32, y: u32) -> bool {
    var around = 0.0;
    var known = false;
    if x >= 2u && id_at(x - 2u, y) != NO_TRIANGLE {
        around = max(around, depth_step(x - 1u, y));
        known = true;
    }
    if x + 1u < shade.width && id_at(x + 1u, y) != NO_TRIANGLE {
        around = max(around, depth_step(x + 1u, y));
        known = true;
    }
    return !known || depth_step(x, y) > 4.0 * around + 1e-6;
}

// Whether covered pixel x continues the run of pixel x − 1 (also covered).
fn continues(x: u32, y: u32, before: u32, here: u32) -> bool {
    let a = triangle_of(before);
    let b = triangle_of(here);
    if a == b {
        return true;
    }
    if poly.surface_runs == 0u || ((before ^ here) & (1u << 28u)) != 0u {
        return false;
    }
    return shares_vertex(a, b) || !depth_jump(x, y);
}

fn push(y: u32, i: u32, start: u32, end: u32, flags: u32) {
    let at = record_at(y, i);
    plan[at] = start | (end << 16u);
    plan[at + 1u] = flags;
}

// The end (one past the last pixel) of the run starting at covered pixel `start`.
fn run_end(start: u32, y: u32) -> u32 {
    var before = id_at(start, y);
    var x = start + 1u;
    loop {
        if x >= shade.width {
            break;
        }
        let here = id_at(x, y);
        if here == NO_TRIANGLE || !continues(x, y, before, here) {
            break;
        }
        before = here;
        x++;
    }
    return x;
}

@compute @workgroup_size(64)
fn plan_rows(@builtin(global_invocation_id) at: vec3<u32>) {
    let y = at.x;
    if y >= shade.height {
        return;
    }
    let w = shade.width;
    var count = 0u;
    var x = 0u;
    loop {
        if x >= w {
            break;
        }
        let first = id_at(x, y);
        if first == NO_TRIANGLE {
            put_background(y * w + x);
            x++;
            continue;
        }
        let start = x;
        x = run_end(start, y);
        if x - start < 2u {
            push(y, count, start, start, EXACT_RUN | CLOSES_RUN);
            count++;
            continue;
        }
        let region = (first >> 25u) & 7u;
        let region_set = poly.region_set[region / 4u][region % 4u];
        let last = x - 1u;
        if region_set == SET_AUTO {
            if last - start < poly.exact_run_px {
                push(y, count, start, last, EXACT_RUN | CLOSES_RUN);
                count++;
            } else {
                count = cut_run(y, start, last, count);
            }
            continue;
        }
        var s = start;
        while s < last {
            let e = min(s + poly.interval, last);
            push(y, count, s, e, region_set | select(0u, CLOSES_RUN, e == last));
            count++;
            s = e;
        }
    }
    plan[y] = count;
}

// --- Nodes (the core's `shading::nodes`) ---

// The normal of triangle `t` at pixel position `p`, from its perspective-correct
// barycentrics; `fallback` where the triangle is edge-on.
fn triangle_normal_at(t: u32, p: vec2<f32>, fallback: vec3<f32>) -> vec3<f32> {
    let b = barycentrics_at(t, p);
    if b.w == 0.0 {
        return fallback;
    }
    return normal_in(t, b.xyz);
}

// The interpolated normal at the centre of pixel `(x, y)`, rebuilt from its triangle
// (zero where nothing is drawn).
fn pixel_normal(x: u32, y: u32) -> vec3<f32> {
    let id = id_at(x, y);
    if id == NO_TRIANGLE {
        return vec3<f32>(0.0);
    }
    let t = triangle_of(id);
    return normal_in(t, pixel_barycentrics(t, vec2<i32>(i32(x), i32(y))));
}

// The interpolated normal at pixel-index position `x` of row `y`: the pixel's at whole
// positions, blended between two pixels of one triangle, else the nearest pixel's
// triangle evaluated at the position.
fn node_normal(x: f32, y: u32) -> vec3<f32> {
    let left = u32(x);
    let f = x - f32(left);
    let here = pixel_normal(left, y);
    if f == 0.0 {
        return here;
    }
    let a = id_at(left, y);
    let b = id_at(left + 1u, y);
    if triangle_of(a) == triangle_of(b) {
        return here + (pixel_normal(left + 1u, y) - here) * f;
    }
    let nearest = select(left + 1u, left, f < 0.5);
    let t = triangle_of(select(b, a, f < 0.5));
    return triangle_normal_at(t, vec2<f32>(x + 0.5, f32(y) + 0.5), pixel_normal(nearest, y));
}

// --- Polynomials (the core's `interval`) ---

fn node_t(node_set: u32, k: u32) -> f32 {
    var set_1 = array<f32, 4>(0.0, 0.25, 0.5, 1.0);
    var set_2 = array<f32, 4>(0.0, 0.5, 0.75, 1.0);
    var equi = array<f32, 4>(0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0);
    switch node_set {
        case SET_LINEAR: {
            return f32(k);
        }
        case SET_QUADRATIC: {
            return 0.5 * f32(k);
        }
        case SET_1: {
            return set_1[k];
        }
        case SET_2: {
            return set_2[k];
        }
        default: {
            return equi[k];
        }
    }
}

fn node_count(node_set: u32) -> u32 {
    return select(4u, node_set + 2u, node_set < SET_1);
}

struct Cubic {
    a: vec3<f32>,
    b: vec3<f32>,
    c: vec3<f32>,
    d: vec3<f32>,
}

// Coefficients of `A t³ + B t² + C t + D` through `v` at the set's nodes, per channel,
// in the core's order of operations (`NodeSet::coefficients`).
fn coefficients(node_set: u32, v: array<vec3<f32>, 4>) -> Cubic {
    var p: Cubic;
    p.a = vec3<f32>(0.0);
    p.b = vec3<f32>(0.0);
    p.d = v[0];
    switch node_set {
        case SET_LINEAR: {
            p.c = v[1] - v[0];
        }
        case SET_QUADRATIC: {
            let i1 = v[0];
            let i3 = v[1];
            let i2 = v[2];
            p.b = 2.0 * (i1 + i2 - 2.0 * i3);
            p.c = 4.0 * i3 - 3.0 * i1 - i2;
        }
        case SET_1: {
            let i1 = v[0];
            let i4 = v[1];
            let i3 = v[2];
            let i2 = v[3];
            p.a = -(8.0 / 3.0) * (3.0 * i1 - i2 + 6.0 * i3 - 8.0 * i4);
            p.b = 2.0 * (7.0 * i1 - i2 + 10.0 * i3 - 16.0 * i4);
            p.c = -(21.0 * i1 - i2 + 12.0 * i3 - 32.0 * i4) * (1.0 / 3.0);
        }
        case SET_2: {
            let i1 = v[0];
            let i3 = v[1];
            let i4 = v[2];
            let i2 = v[3];
            p.a = -(8.0 / 3.0) * (i1 - 3.0 * i2 - 6.0 * i3 + 8.0 * i4);
            p.b = 2.0 * (3.0 * i1 - 5.0 * i2 - 14.0 * i3 + 16.0 * i4);
            p.c = -(13.0 * i1 - 9.0 * i2 - 36.0 * i3 + 32.0 * i4) * (1.0 / 3.0);
        }
        default: {
            p.a = 4.5 * (-v[0] + 3.0 * v[1] - 3.0 * v[2] + v[3]);
            p.b = 4.5 * (2.0 * v[0] - 5.0 * v[1] + 4.0 * v[2] - v[3]);
            p.c = -5.5 * v[0] + 9.0 * v[1] - 4.5 * v[2] + v[3];
        }
    }
    return p;
}

fn horner(p: Cubic, t: f32) -> vec3<f32> {
    return ((p.a * t + p.b) * t + p.c) * t + p.d;
}

// One lane of the core's forward differences: the value at the lane's next pixel and
// its three differences at a step of `LANES` pixels.
struct Lane {
    value: vec3<f32>,
    d1: vec3<f32>,
    d2: vec3<f32>,
    d3: vec3<f32>,
}

// The lane starting at pixel `j` of an interval with pixel step `h` (the core's
// `Stepper::new`).
fn lane(p: Cubic, j: u32, h: f32) -> Lane {
    let step = f32(LANES) * h;
    let s2 = step * step;
    let s3 = step * step * step;
    let e2 = 3.0 * p.a * step;
    let e1 = 3.0 * p.a * s2 + 2.0 * p.b * step;
    let e0 = p.a * s3 + p.b * s2 + p.c * step;
    let f1 = 6.0 * p.a * s2;
    let f0 = 6.0 * p.a * s3 + 2.0 * p.b * s2;
    let t = f32(j) * h;
    var l: Lane;
    l.value = horner(p, t);
    l.d1 = (e2 * t + e1) * t + e0;
    l.d2 = f1 * t + f0;
    l.d3 = 6.0 * p.a * s3;
    return l;
}

fn advance(l: Lane) -> Lane {
    var next = l;
    next.value += l.d1;
    next.d1 += l.d2;
    next.d2 += l.d3;
    return next;
}

fn shade_pixel(x: u32, y: u32, i: Intensities) {
    let id = id_at(x, y);
    let t = triangle_of(id);
    let s = surface_at(t, pixel_barycentrics(t, vec2<i32>(i32(x), i32(y))).yz);
    put(y * shade.width + x, combine(s, i), i, id);
}

// Each lane's rows' record count, scanned across the workgroup.
var<workgroup> lane_records: array<u32, 256>;

// The word after the records: each row's first record in the frame's order (`height`
// words), then the interval pass's dispatch (x, y, z) and the frame's record count.
fn row_firsts() -> u32 {
    return shade.height + 2u * shade.width * shade.height;
}

@compute @workgroup_size(256)
fn index_records(@builtin(local_invocation_index) lane: u32) {
    let h = shade.height;
    let per = (h + 255u) / 256u;
    let first = lane * per;
    var sum = 0u;
    for (var k = 0u; k < per; k++) {
        if first + k < h {
            sum += plan[first + k];
        }
    }
    lane_records[lane] = sum;
    workgroupBarrier();
    // An inclusive scan of the lanes' sums (Hillis and Steele).
    for (var step = 1u; step < 256u; step <<= 1u) {
        var add = 0u;
        if lane >= step {
            add = lane_records[lane - step];
        }
        workgroupBarrier();
        lane_records[lane] += add;
        workgroupBarrier();
    }
    let firsts = row_firsts();
    var at = lane_records[lane] - sum;
    for (var k = 0u; k < per; k++) {
        if first + k < h {
            plan[firsts + first + k] = at;
            at += plan[first + k];
        }
    }
    if lane == 255u {
        let total = lane_records[255];
        let groups = (total + 63u) / 64u;
        plan[firsts + h] = min(groups, 65535u);
        plan[firsts + h + 1u] = (groups + 65534u) / 65535u;
        plan[firsts + h + 2u] = 1u;
        plan[firsts + h + 3u] = total;
    }
}

@compute @workgroup_size(64)
fn shade_intervals(
    @builtin(global_invocation_id) at: vec3<u32>,
    @builtin(num_workgroups) dispatched: vec3<u32>,
) {
    let firsts = row_firsts();
    let f = at.x + at.y * dispatched.x * 64u;
    if f >= plan[firsts + shade.height + 3u] {
        return;
    }
    // The row holding record f: the last whose first record is at most f.
    var y = 0u;
    var hi = shade.height - 1u;
    while y < hi {
        let mid = (y + hi + 1u) / 2u;
        if plan[firsts + mid] <= f {
            y = mid;
        } else {
            hi = mid - 1u;
        }
    }
    let rec = record_at(y, f - plan[firsts + y]);
    let start = plan[rec] & 0xffffu;
    let end = plan[rec] >> 16u;
    let flags = plan[rec + 1u];
    if (flags & EXACT_RUN) != 0u {
        // Pixels start .. end, and end itself where the record closes its run.
        let stop = end + select(0u, 1u, (flags & CLOSES_RUN) != 0u);
        for (var x = start; x < stop; x++) {
            shade_pixel(x, y, exact(pixel_normal(x, y), LOBE_BLINN));
        }
        return;
    }
    let set_code = flags & 7u;
    let len = f32(end - start);
    let count = end - start + select(0u, 1u, (flags & CLOSES_RUN) != 0u);
    let m = node_count(set_code);
    var n: array<vec3<f32>, 4>;
    for (var k = 0u; k < m; k++) {
        let x = select(f32(start) + node_t(set_code, k) * len, f32(start), k == 0u);
        n[k] = node_normal(x, y);
    }
    // One polynomial pair per light with `per_light`, else one through the summed nodes.
    let groups = select(1u, shade.light_count, poly.per_light != 0u);
    var fit_d: array<Cubic, 4>;
    var fit_s: array<Cubic, 4>;
    for (var g = 0u; g < groups; g++) {
        let first = select(0u, g, poly.per_light != 0u);
        let end_light = select(shade.light_count, g + 1u, poly.per_light != 0u);
        var vd: array<vec3<f32>, 4>;
        var vs: array<vec3<f32>, 4>;
        for (var k = 0u; k < m; k++) {
            let i = exact_lights(n[k], LOBE_BLINN, first, end_light);
            vd[k] = i.diffuse;
            vs[k] = i.specular;
        }
        fit_d[g] = coefficients(set_code, vd);
        fit_s[g] = coefficients(set_code, vs);
    }
    let h = 1.0 / len;
    if poly.eval_fd == 0u {
        for (var k = 0u; k < count; k++) {
            let t = f32(k) * h;
            var i: Intensities;
            i.diffuse = vec3<f32>(0.0);
            i.specular = vec3<f32>(0.0);
            for (var g = 0u; g < groups; g++) {
                i.diffuse += horner(fit_d[g], t);
                i.specular += horner(fit_s[g], t);
            }
            shade_pixel(start + k, y, i);
        }
        return;
    }
    for (var j = 0u; j < min(LANES, count); j++) {
        var lanes_d: array<Lane, 4>;
        var lanes_s: array<Lane, 4>;
        for (var g = 0u; g < groups; g++) {
            lanes_d[g] = lane(fit_d[g], j, h);
            lanes_s[g] = lane(fit_s[g], j, h);
        }
        for (var k = j; k < count; k += LANES) {
            var i: Intensities;
            i.diffuse = vec3<f32>(0.0);
            i.specular = vec3<f32>(0.0);
            for (var g = 0u; g < groups; g++) {
                i.diffuse += lanes_d[g].value;
                i.specular += lanes_s[g].value;
                lanes_d[g] = advance(lanes_d[g]);
                lanes_s[g] = advance(lanes_s[g]);
            }
            shade_pixel(start + k, y, i);
        }
    }
}

// --- `adaptive-auto`: the core's error-bounded planner (`shading::auto`) ---

fn unit_or_zero(v: vec3<f32>) -> vec3<f32> {
    let rcp = 1.0 / sqrt(dot(v, v));
    if rcp > 0.0 && rcp < 3.4e38 {
        return v * rcp;
    }
    return vec3<f32>(0.0);
}

fn plain_dot3(a: vec3<f32>, b: vec3<f32>) -> f32 {
    return a.x * b.x + a.y * b.y + a.z * b.z;
}

fn pixel_unit(x: u32, y: u32) -> vec3<f32> {
    return unit_or_zero(pixel_normal(x, y));
}

// Which lights face the normal, one bit each.
fn lit_bits(u: vec3<f32>) -> u32 {
    var lit = 0u;
    for (var i = 0u; i < shade.light_count; i++) {
        lit = (lit << 1u) | u32(plain_dot3(u, shade.lights[i].dir.xyz) > 0.0);
    }
    return lit;
}

fn max_half(u: vec3<f32>) -> f32 {
    var half = 0.0;
    for (var i = 0u; i < shade.light_count; i++) {
        half = max(half, plain_dot3(u, shade.lights[i].half_vec.xyz));
    }
    return half;
}

// Whether any light's terminator lies between pixels start and end.
fn crosses_terminator(start: u32, end: u32, y: u32) -> bool {
    let first = lit_bits(pixel_unit(start, y));
    for (var x = start + 1u; x <= end; x++) {
        if lit_bits(pixel_unit(x, y)) != first {
            return true;
        }
    }
    return false;
}

fn node_unit(x: f32, y: u32) -> vec3<f32> {
    if fract(x) == 0.0 {
        return pixel_unit(u32(x), y);
    }
    return unit_or_zero(node_normal(x, y));
}

fn turn_angle(a: vec3<f32>, b: vec3<f32>) -> f32 {
    let c = length(a - b);
    return c * (1.0 + c * c / 24.0);
}

// The core's `interval_error` in 8-bit LSB of the colour (`error_lsb`).
fn error_lsb(node_set: u32, theta: f32) -> f32 {
    let n = shade.shininess;
    let t2 = theta * theta;
    var d: f32;
    var s: f32;
    switch node_set {
        case SET_LINEAR: {
            d = t2 / 8.0;
            s = n * t2 / 8.0;
        }
        case SET_QUADRATIC: {
            d = 0.008 * t2 * theta;
            s = 0.011 * n * sqrt(n) * t2 * theta;
        }
        case SET_1, SET_2: {
            d = 0.0011 * t2 * t2;
            s = 0.0037 * n * n * t2 * t2;
        }
        default: {
            d = 0.0005 * t2 * t2;
            s = 0.0017 * n * n * t2 * t2;
        }
    }
    return 255.0 * poly.light_sum * (shade.kd * d + shade.ks * s);
}

// Whether interval start ..= start + len with `node_set` stays within the tolerance
// (the core's `within_bound`).
fn within_bound(node_set: u32, start: u32, len: u32, y: u32) -> bool {
    let tolerance = poly.tolerance_lsb;
    let m = node_count(node_set);
    var n: array<vec3<f32>, 4>;
    for (var k = 0u; k < m; k++) {
        n[k] = node_unit(f32(start) + node_t(node_set, k) * f32(len), y);
    }
    var turn = 0.0;
    for (var k = 0u; k + 1u < m; k++) {
        turn = max(turn, turn_angle(n[k], n[k + 1u]) / (node_t(node_set, k + 1u) - node_t(node_set, k)));
    }
    let smooth_lsb = error_lsb(node_set, turn);
    if smooth_lsb > tolerance {
        return false;
    }
    let c = coefficients(node_set, n);
    let budget = (tolerance - smooth_lsb) / (255.0 * poly.light_sum);
    let inv_len = 1.0 / f32(len);
    for (var k = 1u; k < len; k++) {
        let u = pixel_unit(start + k, y);
        let q = unit_or_zero(horner(c, f32(k) * inv_len));
        let residual = length(u - q);
        let cosine = clamp(max_half(u) + residual, 0.0, 1.0);
        let slope = shade.kd + shade.ks * shade.shininess * power_of(cosine, poly.slope_power, poly.slope_power_whole != 0u);
        if slope * residual > budget {
            return false;
        }
    }
    return true;
}

fn interval_px(degree: f32, len: f32) -> f32 {
    return ((degree * poly.node_cost + poly.interval_cost) / len + poly.poly_px) / poly.exact_px;
}

fn row_pays(spans: u32, covered: u32) -> bool {
    if spans == 0u {
        return false;
    }
    let mean_run = f32(covered) / f32(spans);
    let len = max(min(mean_run, f32(poly.max_interval)), 1.0);
    let best = poly.poly_px + poly.plan_px + (3.0 * poly.node_cost + poly.interval_cost) / len
        + poly.node_cost / mean_run;
    return best < poly.exact_px;
}

// The choice among an interval start's candidate lengths, as the core's `cut_run`
// makes it: the longest first, at each the first node set within the bound, kept where
// it costs less.
struct AutoPick {
    found: bool,
    cost: f32,
    len: u32,
    node_set: u32,
}

// Whether no length from `len` down can beat `pick`.
fn pick_settled(pick: AutoPick, len: u32) -> bool {
    return pick.found && pick.cost <= interval_px(1.0, f32(len));
}

// Folds length `len`'s tests into `pick`: bit i where node set i stays within the
// bound, bit 3 where a light's terminator crosses the interval.
fn consider(pick: ptr<function, AutoPick>, len: u32, tests: u32) {
    if (tests & 8u) != 0u {
        return;
    }
    let sets = array<u32, 3>(SET_LINEAR, SET_QUADRATIC, poly.cubic_set);
    for (var i = 0u; i < 3u; i++) {
        if ((tests >> i) & 1u) != 0u {
            let cost = interval_px(f32(node_count(sets[i]) - 1u), f32(len));
            if !(*pick).found || cost < (*pick).cost {
                *pick = AutoPick(true, cost, len, sets[i]);
            }
            return;
        }
    }
}

// Whether `pick` found an interval cheaper than exact shading.
fn pick_pays(pick: AutoPick) -> bool {
    return pick.found && pick.cost < 1.0;
}

// Pushes record `count` of run ..= `last` for the interval `pick` chooses at `start`, or
// a few pixels shaded exactly where nothing meets the tolerance cheaply; its end.
fn push_pick(y: u32, count: u32, start: u32, last: u32, pick: AutoPick) -> u32 {
    if pick_pays(pick) {
        let end = start + pick.len;
        push(y, count, start, end, pick.node_set | select(0u, CLOSES_RUN, end == last));
        return end;
    }
    let end = min(start + 2u, last);
    push(y, count, start, end, EXACT_RUN | select(0u, CLOSES_RUN, end == last));
    return end;
}

// Length `len`'s tests at `start`, in `consider`'s bits, as far as the core takes them:
// the terminator first, then the node sets up to the first within the bound.
fn length_tests(start: u32, len: u32, y: u32) -> u32 {
    if crosses_terminator(start, start + len, y) {
        return 8u;
    }
    let sets = array<u32, 3>(SET_LINEAR, SET_QUADRATIC, poly.cubic_set);
    for (var i = 0u; i < 3u; i++) {
        if within_bound(sets[i], start, len, y) {
            return 1u << i;
        }
    }
    return 0u;
}

// Cuts run a ..= last into error-bounded intervals from record `count` on, one lane
// alone; returns the next record (the core's `cut_run`).
fn cut_run(y: u32, a: u32, last: u32, first_record: u32) -> u32 {
    var count = first_record;
    var start = a;
    var previous = poly.max_interval;
    while start < last {
        var pick = AutoPick(false, 0.0, 0u, 0u);
        var len = min(min(2u * previous, poly.max_interval), last - start);
        while len >= 2u && !pick_settled(pick, len) {
            consider(&pick, len, length_tests(start, len, y));
            len /= 2u;
        }
        let end = push_pick(y, count, start, last, pick);
        if pick_pays(pick) {
            previous = pick.len;
        }
        start = end;
        count++;
    }
    return count;
}

// --- `adaptive-auto`'s planner: a workgroup per row ---
//
// One lane walks the row's runs, as `plan_rows` does; at each interval start the lanes
// test the candidates in the core's order a batch at a time (lengths from the longest
// allowed down to 2, a lane each for a length's terminator test and its three node sets'
// bounds; a batch of a quarter as many lengths as lanes), and the one lane picks among
// the results as the core's `cut_run` does, testing the next batch only where the pick
// needs it; so the plan is the serial planner's.

// Interval lengths tested at one start at most (max_interval ≤ 2^15).
const AUTO_LENGTHS: u32 = 16u;
// Per length tested: bit i where node set i stays within the bound, bit 3 where a
// light's terminator crosses the interval.
var<workgroup> auto_tests: array<atomic<u32>, AUTO_LENGTHS>;
// The interval start to test next, or NO_PIXEL at the row's end.
var<workgroup> auto_start: u32;
// The lengths of the start tested so far, or NO_PIXEL once its interval is chosen.
var<workgroup> auto_tested: u32;
// The walk: the next pixel to look for a run from, the run's last pixel, the previous
// interval's length, the records so far and whether the row's runs are planned.
var<workgroup> auto_walk: array<u32, 5>;

// Lane 0: from the walk's place, the next interval start to test, pushing the runs that
// are shaded exactly on the way; NO_PIXEL at the row's end.
fn auto_next(y: u32) {
    let w = shade.width;
    if auto_start != NO_PIXEL && auto_start < auto_walk[1] {
        return;
    }
    var x = auto_walk[0];
    loop {
        loop {
            if x >= w || id_at(x, y) != NO_TRIANGLE {
                break;
            }
            x++;
        }
        if x >= w {
            auto_walk[0] = w;
            auto_start = NO_PIXEL;
            return;
        }
        let end = run_end(x, y);
        let last = end - 1u;
        if auto_walk[4] == 0u || !row_pays(1u, end - x) || last - x < poly.exact_run_px {
            push(y, auto_walk[3], x, last, EXACT_RUN | CLOSES_RUN);
            auto_walk[3]++;
            x = end;
            continue;
        }
        auto_walk[0] = end;
        auto_walk[1] = last;
        auto_walk[2] = poly.max_interval;
        auto_start = x;
        return;
    }
}

// The lengths tested from a start: len0, len0 / 2, … down to 2.
fn auto_lengths(len0: u32) -> u32 {
    var n = 0u;
    var len = len0;
    loop {
        if len < 2u {
            break;
        }
        n++;
        len /= 2u;
    }
    return min(n, AUTO_LENGTHS);
}

// Candidate `c` of the start: length len0 >> (c / 4), and the terminator test (c % 4
// = 0) or node set c % 4 − 1's bound.
fn auto_test(c: u32, start: u32, len0: u32, y: u32) {
    let len = len0 >> (c / 4u);
    let k = c % 4u;
    var passed = false;
    if k == 0u {
        passed = crosses_terminator(start, start + len, y);
    } else {
        let sets = array<u32, 3>(SET_LINEAR, SET_QUADRATIC, poly.cubic_set);
        passed = within_bound(sets[k - 1u], start, len, y);
    }
    if passed {
        atomicOr(&auto_tests[c / 4u], 1u << ((k + 3u) % 4u));
    }
}

// Lane 0: the interval at `start` from the tests of its first `tested` lengths, chosen
// as the core's `cut_run` does and pushed (the walk moves past it); false where the
// choice needs a length not tested yet.
fn auto_choose(y: u32, start: u32, len0: u32, lengths: u32, tested: u32) -> bool {
    var pick = AutoPick(false, 0.0, 0u, 0u);
    for (var li = 0u; li < lengths && !pick_settled(pick, len0 >> li); li++) {
        if li >= tested {
            return false;
        }
        consider(&pick, len0 >> li, atomicLoad(&auto_tests[li]));
    }
    let end = push_pick(y, auto_walk[3], start, auto_walk[1], pick);
    if pick_pays(pick) {
        auto_walk[2] = pick.len;
    }
    auto_walk[3]++;
    auto_start = end;
    for (var li = 0u; li < lengths; li++) {
        atomicStore(&auto_tests[li], 0u);
    }
    return true;
}

@compute @workgroup_size(row_lanes)
fn plan_rows_auto(
    @builtin(workgroup_id) group: vec3<u32>,
    @builtin(local_invocation_index) p: u32,
) {
    let y = group.x;
    let w = shade.width;
    for (var x = p; x < w; x += row_lanes) {
        if id_at(x, y) == NO_TRIANGLE {
            put_background(y * w + x);
        }
    }
    for (var i = p; i < AUTO_LENGTHS; i += row_lanes) {
        atomicStore(&auto_tests[i], 0u);
    }
    if p == 0u {
        // Runs too short for nodes to pay, or every run of a row where nodes cannot
        // pay, are shaded exactly.
        var spans = 0u;
        var covered = 0u;
        var x = 0u;
        loop {
            if x >= w {
                break;
            }
            if id_at(x, y) == NO_TRIANGLE {
                x++;
                continue;
            }
            let end = run_end(x, y);
            spans++;
            covered += end - x;
            x = end;
        }
        auto_walk = array<u32, 5>(0u, 0u, poly.max_interval, 0u, u32(row_pays(spans, covered)));
        auto_start = NO_PIXEL;
    }
    workgroupBarrier();
    let batch = max(row_lanes / 4u, 1u);
    loop {
        if p == 0u {
            auto_next(y);
            auto_tested = 0u;
        }
        let start = workgroupUniformLoad(&auto_start);
        if start == NO_PIXEL {
            break;
        }
        let len0 = min(min(2u * auto_walk[2], poly.max_interval), auto_walk[1] - start);
        let lengths = auto_lengths(len0);
        loop {
            let tested = workgroupUniformLoad(&auto_tested);
            if tested == NO_PIXEL {
                break;
            }
            let to = min(tested + batch, lengths);
            for (var c = 4u * tested + p; c < 4u * to; c += row_lanes) {
                auto_test(c, start, len0, y);
            }
            workgroupBarrier();
            if p == 0u {
                auto_tested = select(to, NO_PIXEL, auto_choose(y, start, len0, lengths, to));
            }
        }
    }
    if p == 0u {
        plan[y] = auto_walk[3];
    }
}

// --- The fused row kernel: one workgroup per row plans and shades a fixed layout ---
//
// `shade_rows` walks its row in chunks of `CHUNK` pixels with `row_lanes` lanes (the
// adapter's subgroup, so that a barrier is cheap), carrying the run and the interval
// open at a chunk's end into the next. Lanes mark each pixel covered or not and whether
// it starts a run (the core's continuation test, as `plan_rows`), and so whether the
// pixel before ends one, as bits. A pixel's run start is the nearest start bit at or
// before it (a max-scan over the bit words), its interval's head lies in closed form
// at `start + k·interval`, and a head finds its end as the first run end in the next
// `interval` pixels (a min-scan over the words). Heads are compacted into slots by a
// prefix count of their bits; a lane per slot shades its nodes exactly and fits its
// polynomials; then every pixel evaluates its slot's by Horner's rule, or replays the
// core's forward differences to it, and (in a comparison) shades exact Phong from the
// same barycentrics as the reference. The records are written in `plan`'s layout, as
// `plan_rows` writes them. Regions of degree auto and per-light polynomials take
// `plan_rows` and `shade_intervals`.

// Lanes of a row's workgroup.
override row_lanes: u32 = 32u;
const CHUNK: u32 = 256u;
// u32 words of one chunk's bits.
const CHUNK_WORDS: u32 = 8u;
// Chunks whose bits and ids are kept: the current and the next.
const KEPT: u32 = 2u;
// Interval heads are never adjacent (a head is not its run's last pixel), so a chunk
// has at most CHUNK / 2.
const SLOTS: u32 = 128u;
// Pixels of `pixel_values`: a chunk and the longest interval reaching past it.
const VALUE_RING: u32 = 384u;
const NO_PIXEL: u32 = 0xffffffffu;

// Covered and run-start bits of the kept chunks, chunk c at c mod KEPT. Each lane
// writes the bits of its own segment of pixels (`segment_px`), so a word is set by one
// atomic AND and one OR per lane rather than an atomic per pixel.
var<workgroup> covered_bits: array<atomic<u32>, 16>;
var<workgroup> start_bits: array<atomic<u32>, 16>;
// The kept chunks' triangle ids (`g_id`'s first channel), loaded once.
var<workgroup> chunk_ids: array<u32, 512>;
// The current chunk's records (runs of one pixel and interval heads), and its interval
// heads alone.
var<workgroup> record_bits: array<atomic<u32>, 8>;
var<workgroup> head_bits: array<atomic<u32>, 8>;
// Per slot: start | end << 16, and node set | flags.
var<workgroup> slot_span: array<u32, SLOTS>;
var<workgroup> slot_flags: array<u32, SLOTS>;
// The polynomials' diffuse and specular intensities at pixel x, at x mod VALUE_RING:
// an interval evaluated in one chunk reaches into the next.
var<workgroup> pixel_values: array<f32, 2304>;
// Per pixel of the chunk: its run's start | covered << 16 | ends << 17 | single << 18 |
// head << 19 (`RunPixel`).
var<workgroup> pixel_state: array<u32, CHUNK>;
// The start of the run open at a chunk's end, by chunk parity, and the row's records
// before the current chunk.
var<workgroup> open_run: array<u32, 2>;
var<workgroup> row_records: u32;

fn has_bit(bits: u32, q: u32) -> bool {
    return (bits & (1u << (q % 32u))) != 0u;
}

// Pixels of a chunk each lane takes in the bit phases: a run of one word or less.
fn segment_px() -> u32 {
    return CHUNK / row_lanes;
}

// Sets bits `mask` of kept word `word` to `covered` and `starts` (other lanes own the
// word's other bits). Naga takes no pointers to workgroup memory as arguments.
fn put_run_bits(word: u32, mask: u32, covered: u32, starts: u32) {
    atomicAnd(&covered_bits[word], ~mask);
    atomicOr(&covered_bits[word], covered);
    atomicAnd(&start_bits[word], ~mask);
    atomicOr(&start_bits[word], starts);
}

// Sets bits `mask` of the current chunk's word `word` to `records` and `heads`.
fn put_record_bits(word: u32, mask: u32, records: u32, heads: u32) {
    atomicAnd(&record_bits[word], ~mask);
    atomicOr(&record_bits[word], records);
    atomicAnd(&head_bits[word], ~mask);
    atomicOr(&head_bits[word], heads);
}

fn segment_mask(first: u32) -> u32 {
    let seg = segment_px();
    return select(((1u << seg) - 1u) << (first % 32u), 0xffffffffu, seg >= 32u);
}

// Lane `p` marks its segment of chunk `c`: each pixel's id, whether it is covered and
// whether it starts a run (the core's continuation test).
fn mark_segment(c: u32, p: u32, y: u32) {
    let w = shade.width;
    let first = p * segment_px();
    let x0 = c * CHUNK + first;
    var before = NO_TRIANGLE;
    if x0 > 0u && x0 - 1u < w {
        before = id_at(x0 - 1u, y);
    }
    var covered = 0u;
    var starts = 0u;
    for (var k = 0u; k < segment_px(); k++) {
        let x = x0 + k;
        var here = NO_TRIANGLE;
        if x < w {
            here = id_at(x, y);
        }
        chunk_ids[(c % KEPT) * CHUNK + first + k] = here;
        let bit = 1u << ((first + k) % 32u);
        if here != NO_TRIANGLE {
            covered |= bit;
            if before == NO_TRIANGLE || !continues(x, y, before, here) {
                starts |= bit;
            }
        }
        before = here;
    }
    let word = (c % KEPT) * CHUNK_WORDS + first / 32u;
    let mask = segment_mask(first);
    put_run_bits(word, mask, covered, starts);
}

// Pixel `q` of chunk `c` (`q` < 2·CHUNK reaches into the next): its triangle id.
fn kept_id(c: u32, q: u32) -> u32 {
    return chunk_ids[((c + q / CHUNK) % KEPT) * CHUNK + q % CHUNK];
}

// Word `k` (< 2·CHUNK_WORDS) of the pixels from chunk `c`'s start where a run is
// broken: not covered, or the start of another run. A run's last pixel is the one
// before a break.
fn break_word(c: u32, k: u32) -> u32 {
    let word = ((c + k / CHUNK_WORDS) % KEPT) * CHUNK_WORDS + k % CHUNK_WORDS;
    return ~atomicLoad(&covered_bits[word]) | atomicLoad(&start_bits[word]);
}

// The nearest run start at or before pixel `q` of chunk `c`, as a pixel of the chunk,
// or NO_PIXEL where the run began in an earlier chunk.
fn run_start_in_chunk(c: u32, q: u32) -> u32 {
    var word = q / 32u;
    var mask = 0xffffffffu >> (31u - q % 32u);
    loop {
        let bits = atomicLoad(&start_bits[(c % KEPT) * CHUNK_WORDS + word]) & mask;
        if bits != 0u {
            return word * 32u + firstLeadingBit(bits);
        }
        if word == 0u {
            return NO_PIXEL;
        }
        word--;
        mask = 0xffffffffu;
    }
    return NO_PIXEL;
}

// The last pixel of the run through head `q` of chunk `c` (counted from the chunk's
// start) if it lies in q + 1 ..= q + len (len ≤ CHUNK / 2), or NO_PIXEL.
fn run_end_after(c: u32, q: u32, len: u32) -> u32 {
    let stop = q + len + 1u;
    var at = q + 1u;
    loop {
        if at > stop {
            return NO_PIXEL;
        }
        let bit = at % 32u;
        let bits = break_word(c, at / 32u) >> bit;
        if bits != 0u {
            let hit = at + firstTrailingBit(bits);
            return select(NO_PIXEL, hit - 1u, hit <= stop);
        }
        at += 32u - bit;
    }
    return NO_PIXEL;
}

// Set bits of `words` (the current chunk's) before its pixel `q`.
fn count_before(words: array<u32, 8>, q: u32) -> u32 {
    var count = 0u;
    for (var word = 0u; word < CHUNK_WORDS; word++) {
        if word < q / 32u {
            count += countOneBits(words[word]);
        } else if word == q / 32u {
            count += countOneBits(words[word] & ((1u << (q % 32u)) - 1u));
        }
    }
    return count;
}

fn load_records() -> array<u32, 8> {
    var words: array<u32, 8>;
    for (var word = 0u; word < CHUNK_WORDS; word++) {
        words[word] = atomicLoad(&record_bits[word]);
    }
    return words;
}

fn load_heads() -> array<u32, 8> {
    var words: array<u32, 8>;
    for (var word = 0u; word < CHUNK_WORDS; word++) {
        words[word] = atomicLoad(&head_bits[word]);
    }
    return words;
}

// Pixel q of chunk c in its run.
struct RunPixel {
    covered: bool,
    // The run's last pixel.
    ends: bool,
    // The run's first pixel.
    run: u32,
    // A run of this pixel alone, shaded exactly.
    single: bool,
    // The head of an interval.
    head: bool,
}

fn pack_run(r: RunPixel) -> u32 {
    return r.run | (u32(r.covered) << 16u) | (u32(r.ends) << 17u) | (u32(r.single) << 18u)
        | (u32(r.head) << 19u);
}

fn unpack_run(state: u32) -> RunPixel {
    var r: RunPixel;
    r.run = state & 0xffffu;
    r.covered = (state & (1u << 16u)) != 0u;
    r.ends = (state & (1u << 17u)) != 0u;
    r.single = (state & (1u << 18u)) != 0u;
    r.head = (state & (1u << 19u)) != 0u;
    return r;
}

// Lane `p` places each pixel of its segment of chunk `c` in its run (`pixel_state`),
// walking from the run open at the segment's start, and sets the segment's record and
// head bits.
fn place_segment(c: u32, p: u32) {
    let base = c * CHUNK;
    let first = p * segment_px();
    var run = open_run[c & 1u];
    if first > 0u {
        let at = run_start_in_chunk(c, first - 1u);
        if at != NO_PIXEL {
            run = base + at;
        }
    }
    let word = first / 32u;
    let covered = atomicLoad(&covered_bits[(c % KEPT) * CHUNK_WORDS + word]);
    let starts = atomicLoad(&start_bits[(c % KEPT) * CHUNK_WORDS + word]);
    // Breaks from pixel `first` + 1 on, 32 of them (into the next word or chunk).
    let shift = (first + 1u) % 32u;
    var breaks = break_word(c, (first + 1u) / 32u) >> shift;
    if shift != 0u {
        breaks |= break_word(c, (first + 1u) / 32u + 1u) << (32u - shift);
    }
    var records = 0u;
    var heads = 0u;
    for (var k = 0u; k < segment_px(); k++) {
        let q = first + k;
        let x = base + q;
        var r: RunPixel;
        r.covered = has_bit(covered, q);
        r.ends = r.covered && (breaks & (1u << k)) != 0u;
        if has_bit(starts, q) {
            run = x;
        }
        r.run = select(0u, run, r.covered);
        r.single = r.covered && run == x && r.ends;
        r.head = r.covered && !r.ends && ((x - run) % poly.interval) == 0u;
        pixel_state[q] = pack_run(r);
        let bit = 1u << (q % 32u);
        if r.single || r.head {
            records |= bit;
        }
        if r.head {
            heads |= bit;
        }
    }
    let mask = segment_mask(first);
    put_record_bits(word, mask, records, heads);
}

fn put_value(x: u32, d: vec3<f32>, s: vec3<f32>) {
    let at = (x % VALUE_RING) * 6u;
    pixel_values[at] = d.x;
    pixel_values[at + 1u] = d.y;
    pixel_values[at + 2u] = d.z;
    pixel_values[at + 3u] = s.x;
    pixel_values[at + 4u] = s.y;
    pixel_values[at + 5u] = s.z;
}

fn value_at(x: u32) -> Intensities {
    let at = (x % VALUE_RING) * 6u;
    var i: Intensities;
    i.diffuse = vec3<f32>(pixel_values[at], pixel_values[at + 1u], pixel_values[at + 2u]);
    i.specular = vec3<f32>(pixel_values[at + 3u], pixel_values[at + 4u], pixel_values[at + 5u]);
    return i;
}

// Shades slot `slot`'s nodes exactly (node normals as the core's), fits its polynomials
// and evaluates them at each of its pixels into `pixel_values`: Horner's rule at
// t = j / len, or the core's forward differences (lane j mod LANES advanced j / LANES
// times from Horner's value at its first pixel).
fn fit_slot(slot: u32, y: u32) {
    let flags = slot_flags[slot];
    let set_code = flags & 7u;
    let span = slot_span[slot];
    let start = span & 0xffffu;
    let length = (span >> 16u) - start;
    var vd: array<vec3<f32>, 4>;
    var vs: array<vec3<f32>, 4>;
    for (var k = 0u; k < node_count(set_code); k++) {
        let x = select(f32(start) + node_t(set_code, k) * f32(length), f32(start), k == 0u);
        let i = exact(node_normal(x, y), LOBE_BLINN);
        vd[k] = i.diffuse;
        vs[k] = i.specular;
    }
    let fit_d = coefficients(set_code, vd);
    let fit_s = coefficients(set_code, vs);
    // The interval's pixels: its end too where it closes its run.
    let count = length + select(0u, 1u, (flags & CLOSES_RUN) != 0u);
    let h = 1.0 / f32(length);
    let horner_px = select(LANES, count, poly.eval_fd == 0u);
    for (var j = 0u; j < min(horner_px, count); j++) {
        let t = f32(j) * h;
        put_value(start + j, horner(fit_d, t), horner(fit_s, t));
    }
    if poly.eval_fd == 0u {
        return;
    }
    for (var l = 0u; l < min(LANES, count); l++) {
        var d = lane(fit_d, l, h);
        var s = lane(fit_s, l, h);
        for (var j = l + LANES; j < count; j += LANES) {
            d = advance(d);
            s = advance(s);
            put_value(start + j, d.value, s.value);
        }
    }
}

// Writes pixel `p`'s exact Phong as the reference's.
fn put_reference(p: u32, c: vec3<f32>, i: Intensities, id: u32) {
    reference_colour[p] = pixel_word(c, id);
    if shade.record != 0u {
        reference_intensity[p] = mean_intensities(i);
    }
}

@compute @workgroup_size(row_lanes)
fn shade_rows(@builtin(workgroup_id) group: vec3<u32>, @builtin(local_invocation_index) p: u32) {
    let y = group.x;
    let w = shade.width;
    let len = poly.interval;
    let chunks = (w + CHUNK - 1u) / CHUNK;
    if p == 0u {
        open_run[0] = 0u;
        row_records = 0u;
    }
    mark_chunk(0u, p, y);
    for (var c = 0u; c < chunks; c++) {
        // Mark the next chunk (over the one before).
        mark_chunk(c + 1u, p, y);
        workgroupBarrier();
        // Which pixels start a record and which an interval.
        place_chunk(c, p);
        workgroupBarrier();
        let base = c * CHUNK;
        let heads_now = load_heads();
        let heads = count_before(heads_now, CHUNK);
        let records_now = load_records();
        // The records and the slots' intervals, by the set bits of the lane's segment.
        let first = p * segment_px();
        var mine = (records_now[first / 32u] & segment_mask(first)) >> (first % 32u);
        loop {
            if mine == 0u {
                break;
            }
            let q = first + firstTrailingBit(mine);
            mine &= mine - 1u;
            let r = unpack_run(pixel_state[q]);
            let x = base + q;
            var end = x;
            var flags = EXACT_RUN | CLOSES_RUN;
            if r.head {
                let last = run_end_after(c, q, len);
                end = select(base + last, x + len, last == NO_PIXEL);
                var run_id = 0u;
                if r.run >= base {
                    run_id = kept_id(c, r.run - base);
                } else {
                    run_id = id_at(r.run, y);
                }
                let region = (run_id >> 25u) & 7u;
                flags = poly.region_set[region / 4u][region % 4u]
                    | select(CLOSES_RUN, 0u, last == NO_PIXEL);
                let slot = count_before(heads_now, q);
                slot_span[slot] = x | (end << 16u);
                slot_flags[slot] = flags;
            }
            if poly.keep_plan != 0u {
                push(y, row_records + count_before(records_now, q), x, end, flags);
            }
        }
        workgroupBarrier();
        // Each slot's nodes, polynomials and values.
        for (var slot = p; slot < heads; slot += row_lanes) {
            fit_slot(slot, y);
        }
        if p == 0u {
            row_records += count_before(records_now, CHUNK);
            open_run[(c + 1u) & 1u] = pixel_state[CHUNK - 1u] & 0xffffu;
        }
        workgroupBarrier();
        // Every pixel: exact where it is a run of its own (and where the reference is
        // shaded too), else its interval's polynomials.
        for (var q = p; q < CHUNK; q += row_lanes) {
            let x = base + q;
            if x >= w {
                break;
            }
            let at = y * w + x;
            let r = unpack_run(pixel_state[q]);
            if !r.covered {
                put_background(at);
                if poly.reference != 0u {
                    let none = Intensities(vec3<f32>(0.0), vec3<f32>(0.0));
                    put_reference(at, shade.background.xyz, none, NO_TRIANGLE);
                }
                continue;
            }
            let id = kept_id(c, q);
            let t = triangle_of(id);
            let b = pixel_barycentrics(t, vec2<i32>(i32(x), i32(y)));
            let surface = surface_at(t, b.yz);
            var i: Intensities;
            if r.single || poly.reference != 0u {
                i = exact(normal_in(t, b), LOBE_BLINN);
                if poly.reference != 0u {
                    put_reference(at, combine(surface, i), i, id);
                }
            }
            if !r.single {
                i = value_at(x);
            }
            put(at, combine(surface, i), i, id);
        }
        workgroupBarrier();
    }
    if p == 0u && poly.keep_plan != 0u {
        plan[y] = row_records;
    }
}
