// Spans pass, per sample interval, after the scan: the interval's Hermite interpolants in the
// power basis, and what else the deform pass needs of its two samples, in one `Span`. Twin of
// `Span::between` in `src/frames/spans.rs`.

@group(0) @binding(0) var<uniform> params: FramesParams;
@group(0) @binding(1) var<storage, read> curves: array<Curve>;
@group(0) @binding(2) var<storage, read> samples: array<Sample>;
@group(0) @binding(3) var<storage, read_write> spans: array<Span>;


// Power-basis coefficients of the cubic Hermite interpolant from v0 (slope m0 per unit s) to
// v0 + delta (slope m1): c0..c3.
fn cubic3(v0: vec3<f32>, delta: vec3<f32>, m0: vec3<f32>, m1: vec3<f32>) -> array<vec3<f32>, 4> {
    return array<vec3<f32>, 4>(v0, m0, 3.0 * delta - 2.0 * m0 - m1, -2.0 * delta + m0 + m1);
}

fn cubic1(v0: f32, delta: f32, m0: f32, m1: f32) -> vec4<f32> {
    return vec4<f32>(v0, m0, 3.0 * delta - 2.0 * m0 - m1, -2.0 * delta + m0 + m1);
}

@compute @workgroup_size(WG_SIZE)
fn main(@builtin(global_invocation_id) gid: vec3<u32>) {
    let count = params.samples_per_curve;
    let ci = gid.x / count;
    let k = gid.x % count;
    // The last sample starts no interval.
    if ci >= params.curve_count || k + 1u >= count {
        return;
    }
    let c = curves[ci];
    let j = c.sample_offset + k;
    let a = samples[j];
    let b = samples[j + 1u];
    let h = 1.0 / f32(count - 1u);
    let m0 = a.d1 * h;
    let m1 = b.d1 * h;
    let pos = cubic3(a.position, b.position - a.position, m0, m1);
    let by_chord = cubic3(a.position, a.chord, m0, m1);
    let theta = cubic1(a.theta, b.theta - a.theta, a.dtheta * h, b.dtheta * h);
    let scale = cubic1(a.scale, b.scale - a.scale, a.dscale * h, b.dscale * h);
    var axis = a.frame_x;
    if c.method == METHOD_NORMAL_PROJECTION {
        axis = c.up.xyz;
    }
    spans[j] = Span(
        vec4<f32>(pos[0], theta.x),
        vec4<f32>(pos[1], theta.y),
        vec4<f32>(pos[2], theta.z),
        vec4<f32>(pos[3], theta.w),
        vec4<f32>(2.0 * by_chord[2], scale.x),
        vec4<f32>(3.0 * by_chord[3], scale.y),
        vec4<f32>(scale.z, scale.w, a.cos_theta, a.sin_theta),
        vec4<f32>(axis, 0.0),
        vec4<f32>(a.frame_z, 0.0),
        vec4<f32>(a.normal, a.curvature),
        vec4<f32>(b.normal, b.curvature),
        vec4<u32>(c.method, ci, 0u, 0u),
    );
}
