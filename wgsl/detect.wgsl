// Detect pass, per vertex (src/detect/mod.rs): the local fold test (eq 31-32), twin of
// `fold_measure` in `src/detect/local.rs`, and the axial winding count, twin of `winding` in
// `src/detect/winding.rs` (read that file's docs for the criterion). Writes one u32 a vertex:
// bit 0 = fold, bit 1 = overlap. Dilation and the exact face pass follow on the CPU.

@group(0) @binding(0) var<uniform> params: DetectParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> samples: array<Sample>;
@group(0) @binding(3) var<storage, read> keys: array<Key>;
@group(0) @binding(4) var<storage, read> states: array<CurveState>;
@group(0) @binding(5) var<storage, read> bindings: array<Binding>;
@group(0) @binding(6) var<storage, read> deformed: array<f32>;
// Sections (KNOTS radii per sample, f32 bits), caps, and the pose's broad phase (see params).
@group(0) @binding(7) var<storage, read> detect_data: array<u32>;
@group(0) @binding(8) var<storage, read_write> flags: array<u32>;

const WG_SIZE: u32 = 64u;
const FLAG_FOLD: u32 = 1u;
const FLAG_OVERLAP: u32 = 2u;
const KNOTS: u32 = 16u;
// `INSIDE_MARGIN` in src/detect/winding.rs.
const INSIDE_MARGIN: f32 = 0.015;
const TAU: f32 = 6.28318530717959;

fn radius_knot(ci: u32, k: u32, j: u32) -> f32 {
    return bitcast<f32>(detect_data[(ci * (params.segments_per_curve + 1u) + k) * KNOTS + j]);
}

// `Sections::radius_at`.
fn radius_at(ci: u32, k: u32, s: f32, angle: f32) -> f32 {
    var x = angle / TAU;
    x = (x - floor(x)) * f32(KNOTS);
    let j = min(u32(floor(x)), KNOTS - 1u);
    let f = x - f32(j);
    let j1 = (j + 1u) % KNOTS;
    let ra = radius_knot(ci, k, j) * (1.0 - f) + radius_knot(ci, k, j1) * f;
    let rb = radius_knot(ci, k + 1u, j) * (1.0 - f) + radius_knot(ci, k + 1u, j1) * f;
    return ra * (1.0 - s) + rb * s;
}

fn cap_height(ci: u32, end: u32) -> f32 {
    return bitcast<f32>(detect_data[params.caps_offset + 2u * ci + end]);
}

// `inside_section`: p inside curve ci's section at t (samples k, k+1, fraction s)?
fn inside_section(ci: u32, k: u32, s: f32, t: f32, p: vec3<f32>) -> bool {
    let l = lcf_at(ci, t);
    if abs(l.scale) < 1e-12 {
        return false;
    }
    let o = p - l.origin;
    let x = dot(o, l.frame.x) / l.scale;
    let y = dot(o, l.frame.y) / l.scale;
    return length(vec2<f32>(x, y)) < radius_at(ci, k, s, atan2(y, x)) * (1.0 - INSIDE_MARGIN);
}

// `inside_cap`: p inside the cap past end `end` of open curve ci?
fn inside_cap(ci: u32, end: u32, p: vec3<f32>) -> bool {
    let height = cap_height(ci, end);
    if height <= 0.0 {
        return false;
    }
    let l = lcf_at(ci, f32(end));
    if abs(l.scale) < 1e-12 {
        return false;
    }
    let o = p - l.origin;
    var along = dot(o, l.frame.z);
    if end == 0u {
        along = -along;
    }
    if along <= 0.0 {
        return false;
    }
    let x = dot(o, l.frame.x) / l.scale;
    let y = dot(o, l.frame.y) / l.scale;
    var k = 0u;
    if end == 1u {
        k = params.segments_per_curve - 1u;
    }
    let base = radius_at(ci, k, f32(end), atan2(y, x)) * (1.0 - INSIDE_MARGIN);
    if base <= 0.0 {
        return false;
    }
    let a = length(vec2<f32>(x, y)) / base;
    let b = along / (height * (1.0 - INSIDE_MARGIN));
    return a * a + b * b < 1.0;
}

// `cap_end`: the cap a vertex belongs to (0 or 1), or 2 for none.
fn cap_end(b: Binding, closed: bool) -> u32 {
    if closed || abs(b.w) <= 1e-6 * length(vec2<f32>(b.u, b.v)) + 1e-12 {
        return 2u;
    }
    if b.t <= 0.0 && b.w < 0.0 {
        return 0u;
    }
    if b.t >= 1.0 && b.w > 0.0 {
        return 1u;
    }
    return 2u;
}

fn cyclic_distance(a: f32, b: f32, closed: bool) -> f32 {
    var d = abs(a - b);
    if closed {
        d = min(d, 1.0 - d);
    }
    return d;
}

// `winding(...).overlaps()` for vertex i bound by b at posed position p; `folded` by the
// principal-normal fold measure.
fn overlaps(b: Binding, p: vec3<f32>, folded: bool) -> bool {
    if b.weight < 1.0 {
        return false;
    }
    let own = b.curve;
    let oc = curves[own];
    let ks = table_interval(oc, b.t);
    let k_own = u32(ks.x);
    var t_own = clamp(b.t, 0.0, 1.0);
    if oc.closed == 1u {
        t_own = b.t - floor(b.t);
    }
    let per_curve = params.segments_per_curve;
    let g_own = own * per_curve + k_own;
    let first = detect_data[params.offsets_offset + g_own];
    let last = detect_data[params.offsets_offset + g_own + 1u];
    if first == last {
        return false;
    }
    let h = 1.0 / f32(per_curve);
    let own_cap = cap_end(b, oc.closed == 1u);
    var best = 2.0;
    var best_value = 0;
    var count = 0;
    var sheets = 0;
    for (var n = first; n < last; n++) {
        let g = detect_data[params.candidates_offset + n];
        let ci = g / per_curve;
        let k = g % per_curve;
        let c = curves[ci];
        let a = samples[c.sample_offset + k];
        let bs = samples[c.sample_offset + k + 1u];
        let fa = dot(a.frame_z, p - a.position);
        let fb = dot(bs.frame_z, p - bs.position);
        if (fa >= 0.0) != (fb >= 0.0) {
            let s = fa / (fa - fb);
            let t = (f32(k) + s) * h;
            var value = 0;
            if inside_section(ci, k, s, t, p) {
                value = select(-1, 1, fa > fb);
            }
            count += value;
            sheets += abs(value);
            if ci == own {
                let d = cyclic_distance(t, t_own, c.closed == 1u);
                if d < 1.5 * h && d < best {
                    best = d;
                    best_value = value;
                }
            }
        }
        if c.closed == 0u {
            for (var end = 0u; end < 2u; end++) {
                let at_end = select(k == 0u, k + 1u == per_curve, end == 1u);
                let is_own = ci == own && own_cap == end;
                if at_end && !is_own && cap_height(ci, end) > 0.0 && inside_cap(ci, end, p) {
                    count += 1;
                    sheets += 1;
                }
            }
        }
    }
    if best < 2.0 {
        count -= best_value;
        sheets -= abs(best_value);
    }
    count += select(1, -1, folded);
    sheets += 1;
    return count >= 2 || sheets >= 3;
}

@compute @workgroup_size(WG_SIZE)
fn main(
    @builtin(workgroup_id) wid: vec3<u32>,
    @builtin(num_workgroups) nwg: vec3<u32>,
    @builtin(local_invocation_index) lid: u32,
) {
    let i = per_vertex_index(wid, nwg, lid);
    if i >= params.vertex_count {
        return;
    }
    let b = bindings[i];
    let l = lcf_at(b.curve, b.t);
    let o = (l.frame.x * b.u + l.frame.y * b.v) * l.scale + l.frame.z * b.w;
    let principal = l.curvature * dot(o, l.normal);
    var measure = principal;
    if params.criterion == CRITERION_CONSERVATIVE {
        measure = l.curvature * length(o);
    }
    var bits = 0u;
    if params.local_enabled == 1u && measure >= 1.0 {
        bits |= FLAG_FOLD;
    }
    if params.global_enabled == 1u {
        let p = vec3<f32>(deformed[3u * i], deformed[3u * i + 1u], deformed[3u * i + 2u]);
        if overlaps(b, p, principal >= 1.0) {
            bits |= FLAG_OVERLAP;
        }
    }
    flags[i] = bits;
}
